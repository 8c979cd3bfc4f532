"""Grasp synthesis methods behind one interface, so that a benchmark (seed 003's protocol)
runs any of them the same way: a ``GraspMethod`` takes an ``Observation`` (the RGB-D
image, the camera's intrinsics and pose, the table, and the segmented target the robot's
perception found) and returns candidate grasps (``Grasp``: a tcp pose, the width across
the fingers, the approach, a score). The robot's side does the rest for every method
alike: the collision check against everything else seen, the choice among the candidates
(the strategy), IK and the execution.

Built in: ``parametric`` (grasps on the fitted primitive, cross sections and antipodal
pairs where the primitive explains the cloud poorly: the pick behaviour's own),
``antipodal`` (antipodal pairs on the target's points alone) and ``random`` (from
straight above, at a random point of the target's cloud, a random yaw, the hand fully
open: the baseline). A separately installed package adds one through the entry point
group ``autograsp.grasp_methods`` (``name = "package.module:factory"``, the factory
called with no arguments). An image-space method (a grasp rectangle x, y, theta, width
in pixels) converts its rectangles with ``top_view_grasp``.

What a method returns is checked (``validate``): a list of ``Grasp``, finite poses with
rotation matrices, widths within the hand's opening, positions the camera could see.
Anything else raises ``MethodError`` with the reason, which a benchmark records as the
trial's ``method_error``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Protocol, runtime_checkable

import numpy as np

from autograsp.errors import AutograspError, UnknownNameError
from autograsp.grasping.parametric import Grasp, GraspKind, HandSpec
from autograsp.perception.scene import ObjectEstimate
from autograsp.spatial import Pose

ENTRY_POINTS = "autograsp.grasp_methods"


class MethodError(AutograspError):
    """A grasp method returned something that is not a valid grasp."""


@dataclass
class Observation:
    """What a method sees of one trial.

    Attributes:
        depth: (H, W) metric depth [m] (0: no reading); rgb: (H, W, 3) uint8 or None.
        intrinsics: the camera's (``sim.camera.Intrinsics``: fx, fy, cx, cy, width, height).
        X_WC: the camera's pose in the world (OpenCV frame: z forward, y down).
        table_z: the table's height [m]; target: the segmented object to grasp (its
            points, pixels, fitted shape and box); hand: the hand's geometry.
        extra: what the robot's own pipeline adds (the built-in methods: the planner,
            the view, the configuration).
    """

    depth: np.ndarray
    rgb: np.ndarray | None
    intrinsics: object
    X_WC: Pose
    table_z: float
    target: ObjectEstimate
    hand: HandSpec
    rng: np.random.Generator = field(default_factory=lambda: np.random.default_rng(0))
    extra: dict = field(default_factory=dict)


@runtime_checkable
class GraspMethod(Protocol):
    """A grasp synthesis method: ``propose(observation)`` -> candidate grasps."""

    name: str

    def propose(self, obs: Observation) -> list[Grasp]: ...


def top_view_grasp(obs: Observation, u: float, v: float, theta: float, width_px: float,
                   depth_below: float = 0.02, score: float = 0.0, provenance: str = "top_view") -> Grasp:
    """A grasp rectangle in the image (centre ``u, v`` [px], ``theta`` [rad] of the closing
    direction from the image's x axis, ``width_px`` across the fingers) as a grasp from
    straight above: the centre back-projected at its depth, the tcp ``depth_below`` under
    the seen surface (and above the table), the width in metres at that depth."""
    K = obs.intrinsics
    H, W = obs.depth.shape
    iu, iv = int(round(u)), int(round(v))
    if not (0 <= iu < W and 0 <= iv < H):
        raise MethodError(f"grasp rectangle at ({u:.1f}, {v:.1f}) px is outside the {W} x {H} image")
    z = float(np.median(_window(obs.depth, iv, iu)))
    if not z > 0:
        raise MethodError(f"grasp rectangle at ({u:.1f}, {v:.1f}) px has no depth")
    X = obs.X_WC
    p_C = np.array([(u - K.cx) * z / K.fx, (v - K.cy) * z / K.fy, z])  # type: ignore[attr-defined]
    p = X.rotation @ p_C + X.pos
    d_C = np.array([np.cos(theta), np.sin(theta), 0.0])
    closing = X.rotation @ d_C
    closing[2] = 0.0
    closing /= max(float(np.linalg.norm(closing)), 1e-9)
    approach = np.array([0.0, 0.0, -1.0])
    R = np.column_stack([np.cross(closing, approach), closing, approach])
    pos = np.array([p[0], p[1], max(p[2] - depth_below, obs.table_z + obs.hand.tip_clearance)])
    width = float(width_px) * z / float(K.fx)  # type: ignore[attr-defined]
    X_WG = Pose.from_pos_mat(pos, R)
    return Grasp(X_OG=obs.target.pose.inverse() @ X_WG, X_WG=X_WG, approach=approach, width=width,
                 hand=obs.hand.kind, score=score, provenance=provenance)


def _window(depth: np.ndarray, v: int, u: int, r: int = 2) -> np.ndarray:
    w = depth[max(0, v - r):v + r + 1, max(0, u - r):u + r + 1]
    w = w[np.isfinite(w) & (w > 0)]
    return w if len(w) else np.zeros(1)


class Parametric:
    """The pick behaviour's own grasps (``behaviors.pick_place``: parametric on the fitted
    primitive, and the cloud's where it fits poorly)."""

    name = "parametric"

    def propose(self, obs: Observation) -> list[Grasp]:
        return obs.extra["builtin"](obs.target, parametric=True, cloud=None)


class Antipodal:
    """Antipodal pairs on the target's points alone (``grasping.cloud.cloud_grasps``)."""

    name = "antipodal"

    def propose(self, obs: Observation) -> list[Grasp]:
        return obs.extra["builtin"](obs.target, parametric=False, cloud=True)


class Random:
    """The baseline: from straight above at a random point of the target's cloud, at a
    random yaw, with the hand's full opening; ``count`` of them, unscored."""

    name = "random"

    def __init__(self, count: int = 20) -> None:
        self.count = count

    def propose(self, obs: Observation) -> list[Grasp]:
        from autograsp.grasping.tabletop import grasp_height

        P = np.asarray(obs.target.points, dtype=float)
        if len(P) == 0:
            return []
        top = float(np.percentile(P[:, 2], 95))
        out = []
        for _ in range(self.count):
            p = P[obs.rng.integers(len(P))]
            yaw = obs.rng.uniform(-np.pi, np.pi)
            y = np.array([np.cos(yaw), np.sin(yaw), 0.0])
            z = np.array([0.0, 0.0, -1.0])
            R = np.column_stack([np.cross(y, z), y, z])
            h = grasp_height(obs.hand, 0.5 * (top + obs.table_z), top, obs.table_z)
            X_WG = Pose.from_pos_mat(np.array([p[0], p[1], h]), R)
            out.append(Grasp(X_OG=obs.target.pose.inverse() @ X_WG, X_WG=X_WG, approach=z,
                             width=obs.hand.max_opening * 0.9, hand=obs.hand.kind, pregrasp_offset=0.05 + max(0, top - h),
                             provenance="random"))
        return out


BUILTIN: dict[str, Callable[[], GraspMethod]] = {"parametric": Parametric, "antipodal": Antipodal, "random": Random}


def _entry_points() -> dict[str, object]:
    from importlib.metadata import entry_points

    return {ep.name: ep for ep in entry_points(group=ENTRY_POINTS)}


def known_methods() -> list[str]:
    return sorted(set(BUILTIN) | set(_entry_points()))


def get_method(name: str) -> GraspMethod:
    """The method ``name``: a built-in one or an installed plug-in's."""
    if name in BUILTIN:
        return BUILTIN[name]()
    eps = _entry_points()
    if name not in eps:
        raise UnknownNameError(f"--method: unknown method {name!r}; known methods are {', '.join(known_methods())}")
    try:
        factory = eps[name].load()  # type: ignore[attr-defined]
        method = factory()
    except Exception as err:  # noqa: BLE001 - a broken plug-in is named, not a traceback
        raise MethodError(f"--method {name}: the plug-in did not load ({type(err).__name__}: {err})") from None
    if not isinstance(method, GraspMethod):
        raise MethodError(f"--method {name}: the plug-in's factory gave {type(method).__name__}, "
                          "which has no name and propose(observation)")
    return method


def validate(grasps, obs: Observation) -> list[Grasp]:
    """The method's output, checked; ``MethodError`` naming the first thing wrong."""
    if not isinstance(grasps, list | tuple):
        raise MethodError(f"method returned {type(grasps).__name__}; expected a list of Grasp")
    out = []
    for i, g in enumerate(grasps):
        if not isinstance(g, Grasp):
            raise MethodError(f"grasp {i}: is {type(g).__name__}; expected a Grasp")
        R, p = np.asarray(g.X_WG.rotation, dtype=float), np.asarray(g.X_WG.pos, dtype=float)
        if R.shape != (3, 3) or p.shape != (3,) or not (np.all(np.isfinite(R)) and np.all(np.isfinite(p))):
            raise MethodError(f"grasp {i}: pose is not finite (position {p.tolist()})")
        if np.abs(R.T @ R - np.eye(3)).max() > 1e-4 or np.linalg.det(R) < 0:
            raise MethodError(f"grasp {i}: orientation is not a rotation")
        widest = max(obs.hand.max_opening, obs.hand.span_opening or 0.0)  # (bent back, the span)
        if not (np.isfinite(g.width) and 0 <= g.width <= widest):
            raise MethodError(f"grasp {i}: width {g.width!r} m is outside the hand's 0-{widest:g} m")
        p_C = obs.X_WC.rotation.T @ (p - obs.X_WC.pos)
        K = obs.intrinsics
        if p_C[2] <= 0:
            raise MethodError(f"grasp {i}: at {np.round(p, 3).tolist()}, behind the camera")
        u = K.fx * p_C[0] / p_C[2] + K.cx  # type: ignore[attr-defined]
        v = K.fy * p_C[1] / p_C[2] + K.cy  # type: ignore[attr-defined]
        H, W = obs.depth.shape
        if not (-0.5 <= u <= W - 0.5 and -0.5 <= v <= H - 0.5):
            raise MethodError(f"grasp {i}: at {np.round(p, 3).tolist()}, outside the camera's image")
        approach = R[:, 2]
        out.append(replace(g, approach=approach, kind=g.kind if isinstance(g.kind, GraspKind) else GraspKind.REGULAR))
    return out


STRATEGIES = ("ranked", "score", "random")


def order(grasps: list[Grasp], strategy: str, ranked: Callable[[list[Grasp]], list[Grasp]],
          rng: np.random.Generator) -> list[Grasp]:
    """The candidates in the order they are tried: ``ranked`` (the pick behaviour's ranking:
    vertical, centred on the seen mass, narrow, wrist comfortable), ``score`` (the method's
    own score, highest first), ``random`` (a uniform draw: seed 003's random strategy)."""
    if strategy == "ranked":
        return ranked(grasps)
    if strategy == "score":
        return sorted(grasps, key=lambda g: (g.fallback, -g.score))
    if strategy == "random":
        return [grasps[i] for i in rng.permutation(len(grasps))]
    raise UnknownNameError(f"--strategy: unknown strategy {strategy!r}; known strategies are {', '.join(STRATEGIES)}")
