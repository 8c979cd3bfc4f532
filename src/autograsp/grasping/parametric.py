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

from dataclasses import dataclass, field

import numpy as np

from autograsp.errors import ConfigError
from autograsp.spatial import Pose


@dataclass(frozen=True)
class HandSpec:
    """What the planner needs of a hand.

    Attributes:
        kind: "parallel" or "three_finger".
        max_opening: largest distance between opposing contact surfaces [m].
        finger_depth: how far the contact surfaces reach along the approach beyond the tcp
            towards the palm [m] (the depth a grasp can take before the palm touches).
        roll: extra roll of the hand about the approach axis in its closure signature [rad]
            (the three-finger hand closes its thumb against two fingers along y).
    """

    kind: str
    max_opening: float
    finger_depth: float = 0.02
    roll: float = 0.0

    @classmethod
    def for_world(cls, world) -> HandSpec:
        h = world.robot.hand
        return cls(h.kind, float(h.max_opening), 0.02 if h.kind == "parallel" else 0.03)


@dataclass(frozen=True)
class Grasp:
    """A candidate grasp.

    Attributes:
        X_OG: tcp pose relative to the object; X_WG: in the world.
        approach: unit approach direction in the world (the tcp's z).
        pregrasp_offset: distance [m] to back off along -approach before the final motion.
        width: the object's extent across the closing direction [m] (preshape = width + margin).
        hand: hand kind; score: higher is better; provenance: who made it and how.
    """

    X_OG: Pose
    X_WG: Pose
    approach: np.ndarray
    width: float
    hand: str
    pregrasp_offset: float = 0.08
    score: float = 0.0
    provenance: str = ""
    info: dict = field(default_factory=dict)

    def pregrasp(self) -> Pose:
        return Pose(self.X_WG.pos - self.pregrasp_offset * self.approach, self.X_WG.quat)


def _frame(z: np.ndarray, y: np.ndarray) -> np.ndarray:
    z = z / np.linalg.norm(z)
    y = y - (y @ z) * z
    y /= np.linalg.norm(y)
    return np.stack([np.cross(y, z), y, z], axis=1)


def _roll(R: np.ndarray, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return R @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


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
        if shape == "sphere":
            g = self._sphere(params["radius"])
        elif shape == "cylinder":
            g = self._cylinder(params["radius"], params["height"])
        elif shape == "box":
            g = self._box(*params["size"])
        else:
            raise ConfigError(f"parametric grasps: shape {shape!r} has no parametrisation; allowed: sphere, cylinder, box")
        out = []
        for R_OG, p_OG, width, name in g:
            if width + self.clearance > self.hand.max_opening:
                continue  # too big for the hand across this direction
            R_OG = _roll(R_OG, self.hand.roll)
            X_OG = Pose.from_pos_mat(p_OG, R_OG)
            X_WG = X_WO @ X_OG
            out.append(Grasp(X_OG, X_WG, X_WG.rotation[:, 2].copy(), float(width), self.hand.kind,
                             provenance=f"parametric/{shape}/{name}"))
        return out

    # Object frame: origin at the primitive's centre, z up. Each entry: (R_OG, p_OG, width, name).
    def _sphere(self, r: float):
        """From the pole and two latitudes of the upper half, tcp at the centre."""
        out = []
        for lat in (np.pi / 2, np.pi / 3, np.pi / 6):
            pole = lat == np.pi / 2
            for k in range(1 if pole else self.angles):
                az = 2 * np.pi * k / self.angles
                normal = np.array([np.cos(lat) * np.cos(az), np.cos(lat) * np.sin(az), np.sin(lat)])
                base = np.array([1.0, 0.0, 0.0]) if pole else np.cross([0.0, 0.0, 1.0], normal)
                rolls = np.pi * np.arange(max(1, self.angles // 2)) / max(1, self.angles // 2) if pole else (0.0, np.pi / 2)
                for roll in rolls:
                    R = _roll(_frame(-normal, base), roll)
                    out.append((R, np.zeros(3), 2 * r, f"lat{np.degrees(lat):.0f}"))
        return out

    def _cylinder(self, r: float, h: float):
        """Around the side (approach towards the axis, close across the diameter) at heights
        along the axis, and from the top at several yaws."""
        out = []
        up = np.array([0.0, 0.0, 1.0])
        for z in self._linear(h / 2):
            for k in range(self.angles):
                az = 2 * np.pi * k / self.angles
                normal = np.array([np.cos(az), np.sin(az), 0.0])
                out.append((_frame(-normal, np.cross(up, normal)), np.array([0.0, 0.0, z]), 2 * r, "side"))
        depth = min(self.hand.finger_depth, h / 2)
        for k in range(max(1, self.angles // 2)):
            az = np.pi * k / max(1, self.angles // 2)
            R = _frame(-up, np.array([np.cos(az), np.sin(az), 0.0]))
            out.append((R, np.array([0.0, 0.0, h / 2 - depth]), 2 * r, "top"))
        return out

    def _box(self, sx: float, sy: float, sz: float):
        out = []
        half = np.array([sx, sy, sz]) / 2
        axes = np.eye(3)
        # Approach along -n for each face normal n except the bottom (on the table).
        for f, n in ((0, 1), (0, -1), (1, 1), (1, -1), (2, 1)):
            normal = n * axes[f]
            others = [a for a in range(3) if a != f]
            depth = min(self.hand.finger_depth, half[f])
            for close in others:  # close across one of the two other axes
                along = [a for a in others if a != close][0]
                width = 2 * half[close]
                for t in self._linear(half[along]):
                    p = normal * (half[f] - depth)
                    p = p + axes[along] * t
                    R = _frame(-normal, axes[close])
                    out.append((R, p, width, f"face{'xyz'[f]}{'+' if n > 0 else '-'}/close{'xyz'[close]}"))
        return out
