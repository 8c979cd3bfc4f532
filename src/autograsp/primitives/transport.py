"""Lift, transport, place, retreat, open: the motions around a grasp."""

from __future__ import annotations

import numpy as np

from autograsp.outcome import Outcome
from autograsp.primitives.cartesian_motion import move_straight
from autograsp.primitives.fingers import open_fingers
from autograsp.primitives.joint_motion import follow
from autograsp.primitives.robot import G
from autograsp.spatial import Pose


def lift(robot, height: float = 0.15, speed: float = 0.3, on_clear=None, clear: float = 0.02) -> Outcome:
    """Raise the tcp ``height`` [m] straight up, orientation kept; ``on_clear()`` is called
    once the tcp has risen ``clear`` [m] (the object off the table). Telemetry
    ``peak_mass_kg``: the most the wrist carried on the way, the hand's own inertia taken
    out (a load too heavy for the grip pulls hard and then slips out)."""
    X = robot.tcp()
    peak = [0.0]
    contact = robot.contact_force()  # the hand's own inertia taken out
    pending = [on_clear]

    def watch(sim) -> str:
        peak[0] = max(peak[0], float(contact(sim)[2]) / G)
        if pending[0] is not None and robot.tcp().pos[2] - X.pos[2] >= clear:
            pending[0], call = None, pending[0]
            call()
        return ""

    # A load is expected here: no collision stop on the wrist force (its weight would trip it).
    out = move_straight(robot, Pose(X.pos + [0.0, 0.0, height], X.quat), speed=speed, guard=watch,
                        collision_force=float("inf"))
    return Outcome(out.success, out.reason, dict(out.telemetry, peak_mass_kg=peak[0]))


def retreat(robot, distance: float = 0.1, direction: np.ndarray | None = None, speed: float = 0.3,
            collision_force: float = 25.0) -> Outcome:
    """Back the tcp off ``distance`` [m] along ``direction`` (default: against its approach,
    the tcp's -z), stopping on a wrist force over ``collision_force`` [N]."""
    X = robot.tcp()
    d = -X.rotation[:, 2] if direction is None else np.asarray(direction, dtype=float) / np.linalg.norm(direction)
    return move_straight(robot, Pose(X.pos + distance * d, X.quat), speed=speed, collision_force=collision_force)


def transport(robot, planner, q_goal: np.ndarray, speed: float = 0.6, method: str = "auto",
              collision_force: float = 25.0, guard=None) -> Outcome:
    """Plan a collision-free joint path to ``q_goal`` and follow it (``guard``: see
    ``follow``)."""
    q0 = robot.q()
    plan = planner.plan(q0, q_goal, method=method)
    tel = dict(planning_ms=plan.planning_ms)
    if not plan.success:
        return Outcome.fail(f"no_path: {plan.reason}", **tel)
    traj = planner.timed(plan.path, speed=speed)
    out = follow(robot, traj, collision_force=collision_force, guard=guard)
    return Outcome(out.success, out.reason, dict(out.telemetry, **tel))


LET_GO = 0.08  # closure the fingers open by before what they held is free


def place(robot, settle: float = 0.3, on_open=None) -> Outcome:
    """Let go: open wide; ``on_open()`` once the fingers have opened off what they held
    (``LET_GO`` of their travel: the wide open takes a second more, and the object falls
    free from the start of it), its weight no longer compensated; then finish opening and wait ``settle`` [s] for what was
    held to fall clear."""
    c0 = robot.hand.closure()
    robot.hand.open(wide=True)
    robot.run(1.0, until=lambda sim: robot.hand.closure() < c0 - LET_GO)
    robot.carry(0.0)  # its weight no longer compensated (``Robot.carry``)
    if on_open is not None:
        on_open()
    out = open_fingers(robot, timeout=1.0, wide=True)
    robot.run(settle)
    return out
