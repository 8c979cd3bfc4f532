"""Transfers: joint-space motions planned around the cell's furniture (exact, kept
``CLEARANCE`` off) and what the camera saw (a distance field of the view), timed within
the joint limits, checked again where the spline strays from the checked path, and
followed."""

from __future__ import annotations

import numpy as np

from autograsp.outcome import Failure, Outcome
from autograsp.perception.scene import ParseResult, obstacle_field
from autograsp.planning.collision import CollisionChecker, FieldChecker
from autograsp.planning.planner import MotionPlanner
from autograsp.planning.sdf import SignedDistanceField
from autograsp.primitives import Robot, follow
from autograsp.robots.config import hand_posture_qadr
from autograsp.world.furniture import furniture_boxes

# [m] a transfer's clearance from the furniture: planned at none, a transfer grazed the
# protocol cell's enclosure between two checked configurations (0.2 mm into it) and the
# finger struck it at 2 rad/s (38 N).
CLEARANCE = 0.005


def densify(path: np.ndarray, step_rad: float) -> np.ndarray:
    """The same piecewise-linear joint path with waypoints at most ``step_rad`` apart."""
    out = [path[0]]
    for a, b in zip(path[:-1], path[1:]):
        n = max(1, int(np.ceil(float(np.max(np.abs(b - a))) / step_rad)))
        out += [a + (b - a) * (k / n) for k in range(1, n + 1)]
    return np.array(out)


FURNITURE_STEP = 0.005  # [m] between the points on the furniture's faces in the obstacle fields


class Transfer:
    """Args:
        robot: the primitives' ``Robot``.
        speed: fraction of the joint limits.
    """

    def __init__(self, robot: Robot, speed: float = 1.0) -> None:
        cell = robot.io.cell
        self.robot, self.speed = robot, speed
        # Transfers keep CLEARANCE off the furniture (the cell holds no objects); the
        # furniture's exact checker (no clearance) judges poses that touch it: grasps, ends.
        self.planner = MotionPlanner(cell, margin=CLEARANCE)
        self.furniture = CollisionChecker(cell)
        self.posture_qadr = hand_posture_qadr(cell.model, cell.robot)
        # The walls and obstacles on the table, as points on their faces: the perception
        # leaves them out of what it saw; the fields round a grasp get them back exactly.
        boxes = furniture_boxes(cell.model)
        self.furniture_points = np.concatenate([b.surface(FURNITURE_STEP) for b in boxes]) if boxes \
            else np.zeros((0, 3))

    def hand_at(self, posture: np.ndarray) -> None:
        """Put the exact checkers' hand in ``posture`` (its model's reference is closed, and
        an open gripper pad clipped the table unseen)."""
        self.furniture.data.qpos[self.posture_qadr] = posture
        self.planner.world_checker.data.qpos[self.posture_qadr] = posture

    def field(self, view: ParseResult, exclude: tuple[int, ...] = (), table: bool = True,
              around: np.ndarray | None = None, seen: bool = True) -> SignedDistanceField:
        """The obstacle field of a view: bounded to the arm's reach over the table at 2 cm,
        or, ``around`` a point, 25 cm round it at 1 cm (the hand's reach from a grasp);
        ``seen`` False: the fixed furniture alone (walls, the bin), nothing the camera saw."""
        base = self.planner.chain.base_p
        z = view.table_z if view.plane is not None else base[2]
        v = ParseResult(view.plane if table else None, view.objects if seen else [],
                        view.obstacles if seen else np.zeros((0, 3)))
        fixed = self.furniture_points
        if around is not None:
            lo = (around[0] - 0.25, around[1] - 0.25, z - 0.06)
            hi = (around[0] + 0.25, around[1] + 0.25, z + 0.4)
            return obstacle_field(v, exclude=exclude, lo=lo, hi=hi, resolution=0.01, fixed=fixed)
        lo = (base[0] - 0.2, base[1] - 0.9, z - 0.06)
        hi = (base[0] + 1.0, base[1] + 0.9, z + 0.7)
        return obstacle_field(v, exclude=exclude, lo=lo, hi=hi, fixed=fixed)

    def around(self, sdf: SignedDistanceField) -> None:
        """Plan the next transfers against the furniture (exact) and ``sdf`` (what was seen)."""
        p = self.planner
        p.with_obstacles(sdf, FieldChecker(p.world_checker, p.chain, p.spheres, sdf, margin=0.0))

    def goto(self, q_goal: np.ndarray, guard=None, hand_q: np.ndarray | None = None) -> Outcome:
        """Plan, time, check and follow a transfer to ``q_goal`` (the hand's posture now,
        or ``hand_q`` as it will be there)."""
        self.hand_at(self.robot.io.hand_posture() if hand_q is None else hand_q)
        plan = self.planner.plan(self.robot.q(), q_goal, method="auto", timeout=1.5)
        if not plan.success and plan.reason.startswith(("start in collision", "goal in collision")):
            # An end inside a voxel of what the hand touches there (the target it leaves, the
            # bin's rim it reaches over at 2 cm resolution), or nearer the furniture than
            # the clearance: against the furniture alone, whose exact geometry the checker
            # knows, without the clearance.
            self.planner.with_checker(self.furniture)
            plan = self.planner.plan(self.robot.q(), q_goal, method="auto", timeout=1.5)
        if not plan.success:
            return Outcome.fail(Failure.NO_PATH, plan.reason, planning_ms=plan.planning_ms)
        traj = self.planner.timed(plan.path, speed=self.speed)
        hit = self.planner.check_trajectory(traj, after_s=_escaped_s(traj, plan))
        if hit:
            # The spline cut a corner between checked waypoints (into the bin's wall, past
            # a near-base posture): through a dense copy of the path it keeps to it.
            traj = self.planner.timed(densify(plan.path, 0.05), speed=self.speed)
            hit = self.planner.check_trajectory(traj, after_s=_escaped_s(traj, plan))
            if hit:
                return Outcome.fail(Failure.NO_PATH, f"the timed trajectory collides ({hit})",
                                    planning_ms=plan.planning_ms)
        out = follow(self.robot, traj, guard=guard)
        return Outcome(out.success, out.reason, dict(out.telemetry, planning_ms=plan.planning_ms))


def _escaped_s(traj, plan) -> float:
    """When ``traj`` through ``plan``'s path is out of the collision it started in (the
    time of the path's second waypoint; 0 for a start that was free)."""
    if "escape_rad" not in plan.info:
        return 0.0
    w = np.asarray(traj.waypoints)
    return float(traj.times[int(np.argmin(np.linalg.norm(w - plan.path[1], axis=1)))])
