"""Parametric grasps on shape primitives (seed 002 §III.B).

Grasps are generated perpendicular to a discrete set of surface normals of the estimated
sphere, cylinder or box, distributed linearly along and angularly about the symmetry axis,
with the hand's closure signature: the fixed transform the hand keeps to the surface
normal (approach along the inward normal, fingers closing across the object). The hand's
maximum opening rules out dimensions too big to span, and a safe edge distance keeps the
fingers off the edges. Either a fixed count per direction or a fixed spacing.

Frames: a grasp is the tcp pose ``X_OG`` in the object frame (and ``X_WG`` in the
world): z is the approach direction, y the closing direction (the fingers move along
+-y), as the hands' tcp sites define them.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np

from autograsp.errors import ConfigError
from autograsp.spatial import Pose


@dataclass(frozen=True)
class HandSpec:
    """What the planner needs of a hand.

    Attributes:
        kind: the hand's name ("parallel", "three_finger", ...); nothing here depends on it.
        max_opening: largest distance between opposing contact surfaces [m].
        finger_depth: how far the contact surfaces reach along the approach beyond the tcp
            towards the palm [m] (the depth a grasp can take before the palm touches).
        roll: extra roll of the hand about the approach axis in its closure signature [rad]
            (the three-finger hand closes its thumb against two fingers along y).
        pinch_offset: where a two-finger pinch closes, along the tcp's y [m]; None: the
            hand has no pinch (``HandConfig.pinch_spread``).
        span_opening: the opening of the span preshape [m] (``HandConfig.span_ctrl``);
            None: the hand has none.
        depth_below_top, tip_clearance, palm_depth, paired_fingers: as ``HandConfig``'s.
    """

    kind: str
    max_opening: float
    finger_depth: float = 0.02
    roll: float = 0.0
    pinch_offset: float | None = None
    span_opening: float | None = None
    depth_below_top: float | None = 0.02
    tip_clearance: float = 0.026
    palm_depth: float | None = None
    paired_fingers: bool = False

    def __post_init__(self) -> None:
        if not (self.max_opening > 0 and self.finger_depth >= 0 and np.isfinite(self.roll)):
            raise ConfigError(f"hand: max_opening {self.max_opening!r} must be > 0 m, finger_depth "
                              f"{self.finger_depth!r} >= 0 m and roll finite")

    @classmethod
    def for_world(cls, world) -> HandSpec:
        return cls.from_config(world.robot.hand)

    @classmethod
    def from_config(cls, h) -> HandSpec:
        """The spec of a ``robots.config.HandConfig``."""
        pinch = float(h.pinch_offset) if h.pinch_spread is not None else None
        span = float(h.span_opening) if h.span_ctrl is not None else None
        return cls(h.kind, float(h.max_opening), h.finger_depth, pinch_offset=pinch, span_opening=span,
                   depth_below_top=h.depth_below_top, tip_clearance=h.tip_clearance, palm_depth=h.palm_depth,
                   paired_fingers=h.paired_fingers)


class GraspKind(StrEnum):
    """How a grasp is executed (``behaviors.recipes``): ``regular`` approach and close;
    ``flat``: poke to the table, close pressing down; ``pinch``: two fingers facing, across
    a small flat object's narrow side; ``span``: fingers bent back, closing on a low object
    wider than the opening from the table up; the grasps of seed 004's skills (``skills``):
    ``push_to_vertical``: pushed against a wall, then closed; ``push_to_horizontal``: the
    fingertips poked to the table, swept shut along it under a round object."""

    REGULAR = "regular"
    FLAT = "flat"
    PINCH = "pinch"
    SPAN = "span"
    PUSH = "push_to_vertical"
    SWEEP = "push_to_horizontal"


@dataclass(frozen=True)
class Grasp:
    """A candidate grasp.

    Attributes:
        X_OG: tcp pose relative to the object; X_WG: in the world.
        approach: unit approach direction in the world (the tcp's z).
        pregrasp_offset: distance [m] to back off along -approach before the final motion.
        width: the object's extent across the closing direction [m] (preshape = width + margin).
        hand: hand kind; score: higher is better; provenance: who made it and how.
        kind: the primitive sequence that executes it (``behaviors.recipes``).
        fallback: taken only where the others collide (ranked last).
        centre_W: where the fingers close, if not at the tcp (a pinch's, off to the side).
        info: what the sampler knows of it (contacts, normals, a database entry).
    """

    X_OG: Pose
    X_WG: Pose
    approach: np.ndarray
    width: float
    hand: str
    pregrasp_offset: float = 0.08
    score: float = 0.0
    provenance: str = ""
    kind: GraspKind = GraspKind.REGULAR
    fallback: bool = False
    centre_W: np.ndarray | None = None
    info: dict = field(default_factory=dict)

    @property
    def closes_at(self) -> np.ndarray:
        """Where the fingers close on the object, in the world [m]."""
        return self.X_WG.pos if self.centre_W is None else self.centre_W

    def pregrasp(self) -> Pose:
        return Pose(self.X_WG.pos - self.pregrasp_offset * self.approach, self.X_WG.quat)


def _frames(z: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Rotations (N, 3, 3) with columns (y x z, y, z): z the approach, y orthogonalised."""
    z = z / np.linalg.norm(z, axis=1, keepdims=True)
    y = y - np.einsum("ij,ij->i", y, z)[:, None] * z
    y = y / np.linalg.norm(y, axis=1, keepdims=True)
    return np.stack([np.cross(y, z), y, z], axis=2)


def rolls(R: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Each R (N, 3, 3) rolled about its own z by angles (N,)."""
    c, s = np.cos(angles), np.sin(angles)
    out = R.copy()
    out[:, :, 0] = c[:, None] * R[:, :, 0] + s[:, None] * R[:, :, 1]
    out[:, :, 1] = -s[:, None] * R[:, :, 0] + c[:, None] * R[:, :, 1]
    return out


def _quats(R: np.ndarray) -> np.ndarray:
    """wxyz unit quaternions (N, 4) of rotations (N, 3, 3), w >= 0 (Shepperd's method)."""
    m = R
    t = np.stack([m[:, 0, 0] + m[:, 1, 1] + m[:, 2, 2], m[:, 0, 0], m[:, 1, 1], m[:, 2, 2]], 1)
    k = np.argmax(t, axis=1)
    q = np.empty((len(R), 4))
    for case in range(4):
        sel = k == case
        if not sel.any():
            continue
        a = m[sel]
        if case == 0:
            r = np.sqrt(1.0 + t[sel, 0]) * 2
            q[sel] = np.stack([0.25 * r, (a[:, 2, 1] - a[:, 1, 2]) / r, (a[:, 0, 2] - a[:, 2, 0]) / r,
                               (a[:, 1, 0] - a[:, 0, 1]) / r], 1)
        elif case == 1:
            r = np.sqrt(1.0 + a[:, 0, 0] - a[:, 1, 1] - a[:, 2, 2]) * 2
            q[sel] = np.stack([(a[:, 2, 1] - a[:, 1, 2]) / r, 0.25 * r, (a[:, 0, 1] + a[:, 1, 0]) / r,
                               (a[:, 0, 2] + a[:, 2, 0]) / r], 1)
        elif case == 2:
            r = np.sqrt(1.0 + a[:, 1, 1] - a[:, 0, 0] - a[:, 2, 2]) * 2
            q[sel] = np.stack([(a[:, 0, 2] - a[:, 2, 0]) / r, (a[:, 0, 1] + a[:, 1, 0]) / r, 0.25 * r,
                               (a[:, 1, 2] + a[:, 2, 1]) / r], 1)
        else:
            r = np.sqrt(1.0 + a[:, 2, 2] - a[:, 0, 0] - a[:, 1, 1]) * 2
            q[sel] = np.stack([(a[:, 1, 0] - a[:, 0, 1]) / r, (a[:, 0, 2] + a[:, 2, 0]) / r,
                               (a[:, 1, 2] + a[:, 2, 1]) / r, 0.25 * r], 1)
    q *= np.where(q[:, :1] < 0, -1.0, 1.0)
    return q / np.linalg.norm(q, axis=1, keepdims=True)


@dataclass(frozen=True)
class GraspBatch:
    """Grasps as arrays (what the planner computes; ``grasps()`` makes the values).

    Attributes:
        R_OG, p_OG: (N, 3, 3), (N, 3) tcp poses in the object frame; R_WG, p_WG: in the world.
        width: (N,) the object's extent across the closing direction [m].
        names: (N,) provenance of each.
    """

    R_OG: np.ndarray
    p_OG: np.ndarray
    R_WG: np.ndarray
    p_WG: np.ndarray
    width: np.ndarray
    names: list
    hand: str

    def __len__(self) -> int:
        return len(self.width)

    @property
    def approach(self) -> np.ndarray:
        return self.R_WG[:, :, 2]

    def grasps(self) -> list[Grasp]:
        q_O, q_W = _quats(self.R_OG), _quats(self.R_WG)
        A = self.R_WG[:, :, 2].copy()
        return [Grasp(Pose(self.p_OG[i], q_O[i]), Pose(self.p_WG[i], q_W[i]), A[i], float(self.width[i]), self.hand,
                      provenance=self.names[i]) for i in range(len(self.width))]


class ParametricPlanner:
    """Args:
        hand: the hand's ``HandSpec``.
        count: grasps per direction (linear x angular), or None to use ``spacing``.
        spacing: distance between grasps along an axis [m] / about it [rad] when count is None.
        safe_edge: smallest distance of the contact from an edge [m].
        angles: grasps about the symmetry axis (cylinder sides, sphere).
        clearance: how far the fingers' preshape opens beyond the object [m].
    """

    def __init__(self, hand: HandSpec, count: int | None = 5, spacing: float = 0.02, safe_edge: float = 0.01,
                 angles: int = 12, clearance: float = 0.01) -> None:
        if count is not None and count < 1:
            raise ConfigError(f"count: got {count}; expected >= 1 or None (use spacing)")
        if not spacing > 0 or safe_edge < 0 or angles < 1 or clearance < 0:
            raise ConfigError("spacing must be > 0, safe_edge and clearance >= 0, angles >= 1")
        self.hand, self.count, self.spacing, self.safe_edge = hand, count, spacing, safe_edge
        self.angles, self.clearance = angles, clearance

    def _linear(self, half_length: float) -> np.ndarray:
        """Offsets along an axis of half length ``half_length`` that keep ``safe_edge``."""
        free = half_length - self.safe_edge
        if free <= 0:
            return np.zeros(1)
        if self.count is not None:
            return np.linspace(-free, free, self.count) if self.count > 1 else np.zeros(1)
        n = int(np.floor(2 * free / self.spacing)) + 1
        return (np.arange(n) - (n - 1) / 2) * self.spacing

    def plan(self, shape: str, params: dict, X_WO: Pose) -> list[Grasp]:
        """Grasps on a primitive (``shape``, ``params`` as perception estimates them), in the
        object frame ``X_WO`` (z up along the plane normal)."""
        return self.plan_batch(shape, params, X_WO).grasps()

    def plan_batch(self, shape: str, params: dict, X_WO: Pose) -> GraspBatch:
        """The same grasps as arrays (no per-grasp objects)."""
        if shape == "sphere":
            R, p, w, names = self._sphere(params["radius"])
        elif shape == "cylinder":
            R, p, w, names = self._cylinder(params["radius"], params["height"])
        elif shape == "box":
            R, p, w, names = self._box(*params["size"])
        else:
            raise ConfigError(f"parametric grasps: shape {shape!r} has no parametrisation; allowed: sphere, cylinder, box")
        keep = w + self.clearance <= self.hand.max_opening  # else too big for the hand across this direction
        R, p, w = R[keep], p[keep], w[keep]
        if self.hand.roll:
            R = rolls(R, np.full(len(R), self.hand.roll))
        R_WO = X_WO.rotation
        R_W = np.einsum("ij,njk->nik", R_WO, R)
        p_W = p @ R_WO.T + X_WO.pos
        prefix = f"parametric/{shape}/"
        return GraspBatch(R, p, R_W, p_W, w, [prefix + names[k] for k in np.flatnonzero(keep)], self.hand.kind)

    # Object frame: origin at the primitive's centre, z up. Each returns (R_OG, p_OG, width, names).
    # The rotations depend on the planner's settings only, so they are made once.
    @functools.cached_property
    def _sphere_frames(self) -> tuple[np.ndarray, list]:
        n_roll = max(1, self.angles // 2)
        roll_sets = [np.pi * np.arange(n_roll) / n_roll]
        normals, bases, names = [np.tile([0.0, 0.0, 1.0], (n_roll, 1))], [np.tile([1.0, 0.0, 0.0], (n_roll, 1))], []
        names += ["lat90"] * n_roll
        az = 2 * np.pi * np.arange(self.angles) / self.angles
        for lat in (np.pi / 3, np.pi / 6):
            nrm = np.column_stack([np.cos(lat) * np.cos(az), np.cos(lat) * np.sin(az), np.full(len(az), np.sin(lat))])
            nrm = np.repeat(nrm, 2, axis=0)  # rolls 0 and pi/2 at each azimuth
            normals.append(nrm)
            bases.append(np.cross([0.0, 0.0, 1.0], nrm))
            roll_sets.append(np.tile([0.0, np.pi / 2], len(az)))
            names += [f"lat{np.degrees(lat):.0f}"] * len(nrm)
        return rolls(_frames(-np.concatenate(normals), np.concatenate(bases)), np.concatenate(roll_sets)), names

    @functools.cached_property
    def _cylinder_frames(self) -> tuple[np.ndarray, np.ndarray]:
        az = 2 * np.pi * np.arange(self.angles) / self.angles
        nrm = np.column_stack([np.cos(az), np.sin(az), np.zeros(len(az))])
        side = _frames(-nrm, np.cross([0.0, 0.0, 1.0], nrm))
        n_top = max(1, self.angles // 2)
        yaw = np.pi * np.arange(n_top) / n_top
        top = _frames(np.tile([0.0, 0.0, -1.0], (n_top, 1)), np.column_stack([np.cos(yaw), np.sin(yaw), np.zeros(n_top)]))
        return side, top

    @functools.cached_property
    def _box_frames(self) -> list[tuple[int, int, int, int, np.ndarray, str]]:
        """(face axis, sign, closing axis, axis along, R_OG, name) for each face but the
        bottom (on the table) and each of the two closing directions across it."""
        axes = np.eye(3)
        out = []
        for f, n in ((0, 1), (0, -1), (1, 1), (1, -1), (2, 1)):
            others = [a for a in range(3) if a != f]
            for close in others:
                along = [a for a in others if a != close][0]
                R = _frames(-n * axes[f][None], axes[close][None])[0]
                out.append((f, n, close, along, R, f"face{'xyz'[f]}{'+' if n > 0 else '-'}/close{'xyz'[close]}"))
        return out

    def _sphere(self, r: float):
        """From the pole and two latitudes of the upper half, tcp at the centre."""
        R, names = self._sphere_frames
        return R, np.zeros((len(R), 3)), np.full(len(R), 2 * r), names

    def _cylinder(self, r: float, h: float):
        """Around the side (approach towards the axis, close across the diameter) at heights
        along the axis, and from the top at several yaws."""
        side, top = self._cylinder_frames
        zs = self._linear(h / 2)
        R = np.concatenate([np.tile(side, (len(zs), 1, 1)), top])
        p = np.zeros((len(R), 3))
        p[: len(zs) * len(side), 2] = np.repeat(zs, len(side))
        p[len(zs) * len(side):, 2] = h / 2 - min(self.hand.finger_depth, h / 2)
        return R, p, np.full(len(R), 2 * r), ["side"] * (len(zs) * len(side)) + ["top"] * len(top)

    def _box(self, sx: float, sy: float, sz: float):
        half = np.array([sx, sy, sz]) / 2
        Rs, ps, ws, names = [], [], [], []
        for f, n, close, along, R, name in self._box_frames:
            t = self._linear(half[along])
            p = np.zeros((len(t), 3))
            p[:, f] = n * (half[f] - min(self.hand.finger_depth, half[f]))
            p[:, along] = t
            ps.append(p)
            Rs.append(np.broadcast_to(R, (len(t), 3, 3)))
            ws.append(np.full(len(t), 2 * half[close]))
            names += [name] * len(t)
        return np.concatenate(Rs), np.concatenate(ps), np.concatenate(ws), names
