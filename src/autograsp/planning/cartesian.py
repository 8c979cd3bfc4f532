"""Straight-line Cartesian paths (approach, retreat): the tool moves on a line with the
orientation slerped, IK solved along the way from the previous solution so the joints
move continuously; an unreachable waypoint or a jump fails the path cleanly."""

from __future__ import annotations

import math
import time

import numpy as np

from autograsp.kinematics.ik import IKSolver
from autograsp.planning.stomp import PlanResult
from autograsp.spatial import Pose, rotation_error, slerp

WAYPOINT_POS_TOL = 2e-4  # [m]
WAYPOINT_ROT_TOL = 1e-3  # [rad]


def cartesian_path(ik: IKSolver, q_start: np.ndarray, goal: Pose, step_m: float = 0.005,
                   step_rad: float = math.radians(2.0), max_jump: float = 0.25, checker=None) -> PlanResult:
    """Joint waypoints that move the tool from ``fk(q_start)`` to ``goal`` on a straight
    line. Fails with the waypoint that could not be reached, a joint jump over
    ``max_jump`` rad between waypoints (a branch switch), or a collision."""
    t0 = time.perf_counter()
    q = np.asarray(q_start, dtype=float).copy()
    X0 = ik.fk(q)
    dist = float(np.linalg.norm(goal.pos - X0.pos))
    ang = float(np.linalg.norm(rotation_error(goal.rotation, X0.rotation)))
    n = max(1, math.ceil(dist / step_m), math.ceil(ang / step_rad))
    path = [q.copy()]
    for k in range(1, n + 1):
        u = k / n
        X = Pose(X0.pos + u * (goal.pos - X0.pos), slerp(X0.quat, goal.quat, u))
        r = ik.solve(X, q0=q, rng=None, restarts=0)
        if not r.success:
            # Near a joint limit the damped steps stall a few hundredths of a millimetre
            # short (a lift from a grasp by the robot's base: 0.05 mm): a waypoint is good
            # to 0.2 mm / 0.06 deg.
            r = ik.solve(X, q0=q, rng=None, restarts=0, max_iter=100, pos_tol=WAYPOINT_POS_TOL, rot_tol=WAYPOINT_ROT_TOL)
        if not r.success:
            return PlanResult(False, np.array(path), f"unreachable: waypoint {k} of {n} at "
                              f"{np.round(X.pos, 3).tolist()} ({r.reason})", 1000 * (time.perf_counter() - t0))
        jump = float(np.max(np.abs(r.q - q)))
        if jump > max_jump:
            return PlanResult(False, np.array(path), f"discontinuous: joints jump {jump:.2f} rad at waypoint {k} of {n}",
                              1000 * (time.perf_counter() - t0))
        if checker is not None:
            hit = checker.segment(q, r.q)
            if hit:
                return PlanResult(False, np.array(path), f"collision at waypoint {k} of {n}: {hit}",
                                  1000 * (time.perf_counter() - t0))
        q = r.q
        path.append(q.copy())
    return PlanResult(True, np.array(path), "", 1000 * (time.perf_counter() - t0))
