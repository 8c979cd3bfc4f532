"""The value types of inverse kinematics: results, the optimal mode's cost weights
(seed 001 §3.5.1), the task rows a ``free`` string keeps, and the checks of targets and
tolerances (``kinematics.ik`` solves)."""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from autograsp.errors import ConfigError
from autograsp.spatial import Pose

DIRECTIONS = ("x", "y", "z", "rx", "ry", "rz")
POS_TOL, ROT_TOL = 1e-5, 1e-4
DROP_SCHEDULE = ((3, 0.15), (6, 1e-3))  # (iteration, position error [m] a start must be under to go on)


@dataclass(frozen=True)
class IKResult:
    success: bool
    q: np.ndarray
    position_error: float  # [m]
    rotation_error: float  # [rad]
    iterations: int
    reason: str  # "" on success, else why it failed
    cost: float = 0.0  # null-space cost of the solution (optimal mode)
    starts: int = 1  # initial configurations tried


@dataclass(frozen=True)
class IKCosts:
    """Weights and parameters of the null-space cost ``C(q)`` (seed 001 §3.5.1).

    Attributes:
        clearance: weight of keeping the arm's joints ``clearance_m`` above the table top
            (``table_z``) and away from obstacles (``sdf``: points (P, 3) -> (distance (P,),
            gradient (P, 3))).
        joint_limits: weight of the squared normalised distance from the joint centres.
        manipulability: weight of ``-sqrt(det(J J^T))`` (higher manipulability is cheaper).
        line_of_sight: weight of keeping the arm's joints ``sight_radius_m`` away from the
            segment from ``camera`` to the tool.
        posture: weight of ``||q - preferred||^2``.
    """

    clearance: float = 1.0
    clearance_m: float = 0.05
    table_z: float | None = None
    sdf: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]] | None = None
    joint_limits: float = 0.1
    manipulability: float = 1.0
    line_of_sight: float = 0.0
    camera: tuple[float, float, float] | None = None
    sight_radius_m: float = 0.08
    posture: float = 0.0
    preferred: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        for name in ("clearance", "joint_limits", "manipulability", "line_of_sight", "posture", "clearance_m", "sight_radius_m"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0):
                raise ConfigError(f"IKCosts.{name}: got {v!r}; expected a finite value >= 0")
        if self.posture > 0 and self.preferred is None:
            raise ConfigError("IKCosts.posture: a posture weight needs a preferred configuration")
        if self.line_of_sight > 0 and self.camera is None:
            raise ConfigError("IKCosts.line_of_sight: a line-of-sight weight needs the camera position")


@functools.lru_cache(maxsize=64)
def task_mask(free: str) -> np.ndarray:
    """Kept task rows (x y z rx ry rz) for a string of free directions (read-only)."""
    words = free.replace(",", " ").split()
    bad = [w for w in words if w not in DIRECTIONS]
    if bad:
        raise ConfigError(f"free: unknown direction(s) {bad}; allowed: {' '.join(DIRECTIONS)}")
    keep = np.array([d not in words for d in DIRECTIONS])
    if not keep.any():
        raise ConfigError("free: every direction is free; nothing to solve")
    keep.flags.writeable = False
    return keep


@functools.lru_cache(maxsize=64)
def mask_info(free: str) -> tuple[np.ndarray, int, bool, int]:
    keep = task_mask(free)
    return keep, int(keep[:3].sum()), not bool(keep.all()), int(keep.sum())


def check_target(target: Pose) -> None:
    p, q = np.asarray(target.pos, dtype=float), np.asarray(target.quat, dtype=float)
    if p.shape != (3,) or q.shape != (4,) or not math.isfinite(p @ p + q @ q):
        raise ConfigError(f"IK target: got pos={p.tolist()}, quat={q.tolist()}; expected 3 + 4 finite numbers")
    if abs(math.sqrt(q @ q) - 1.0) > 1e-6:
        raise ConfigError(f"IK target: quaternion {q.tolist()} has norm {np.linalg.norm(q):.6f}; expected a unit quaternion (wxyz)")


def check_tol(pos_tol: float, rot_tol: float) -> None:
    if not (np.isfinite(pos_tol) and pos_tol >= 1e-9) or not (np.isfinite(rot_tol) and rot_tol >= 1e-8):
        raise ConfigError(f"IK tolerance: got {pos_tol} m, {rot_tol} rad; the solver reaches 1e-9 m and 1e-8 rad at best")
