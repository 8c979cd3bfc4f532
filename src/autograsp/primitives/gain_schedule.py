"""Gain scheduling: the gains (and force/position selection) the next Cartesian sequence
switches through over time, e.g. stiffening the wrist once a grasp has closed."""

from __future__ import annotations

from autograsp.control.cartesian import CartesianGains, GainSchedule
from autograsp.outcome import Outcome


def schedule_gains(robot, steps: list[tuple[float, CartesianGains, float]] | None) -> Outcome:
    """Set ``(t [s], gains, ramp [s])`` steps for the next Cartesian controller (None clears).
    Times count from that controller's start."""
    if steps is None:
        robot.schedule = None
        return Outcome.ok(steps=0)
    sched = GainSchedule()
    for t, g, ramp in steps:
        sched.add(t, g, ramp)
    robot.schedule = sched
    return Outcome.ok(steps=len(steps))
