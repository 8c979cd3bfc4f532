"""Change task frame: where, relative to the tcp, the Cartesian primitives move, servo
forces and measure errors (a drill tip, a tool's edge, the fingertips)."""

from __future__ import annotations

from autograsp.control.cartesian import task_frame
from autograsp.outcome import Outcome


def set_task_frame(robot, pos=(0.0, 0.0, 0.0), quat=(1.0, 0.0, 0.0, 0.0)) -> Outcome:
    """Use ``X_ET`` = (pos, quat) relative to the tcp for the following primitives."""
    robot.frame = task_frame(pos, quat)
    return Outcome.ok(pos=list(map(float, pos)), quat=list(map(float, quat)))
