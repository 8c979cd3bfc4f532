"""Recovering after a failed attempt: let go, back up, go home (the looking pose)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from autograsp.control.trajectory import JointTrajectory
from autograsp.outcome import Outcome
from autograsp.primitives import follow, open_fingers, retreat

if TYPE_CHECKING:
    from autograsp.behaviors.pick_place import PickPlace


def go_home(pp: PickPlace) -> Outcome:
    """To the looking pose around what was last seen; where the model says the way is
    blocked, straight there, slowly, stopping on a collision."""
    if np.max(np.abs(pp.io.arm_q() - pp.home)) < 0.02:
        return Outcome.ok()
    out = pp.transfer.goto(pp.home)
    if not out.success:
        traj = JointTrajectory.through(np.array([pp.robot.q(), pp.home]), max_vel=0.5)
        out = follow(pp.robot, traj, collision_force=60.0)
    return out


def recover(pp: PickPlace) -> None:
    """After a failure: open wide (let go of what the hand may hold), back up if low over
    the table, go home. A hand closed on nothing (after a slide, which presses through
    the closed fingers) stays closed until home: opened wide low over the table near the
    arm's base, where the straight line up is out of reach, its fingertips rested on the
    table and the way home dragged them over it (61 N)."""
    r = pp.robot
    empty = r.hand.closure(least=True) >= EMPTY_CLOSURE
    if not empty:
        open_fingers(r, timeout=0.8, wide=True)
    if r.tcp().pos[2] < pp.scene.table.top_z + 0.25:
        retreat(r, 0.08, direction=np.array([0.0, 0.0, 1.0]))
    go_home(pp)
    if empty:
        open_fingers(r, timeout=0.8, wide=True)


EMPTY_CLOSURE = 0.95  # every finger this far shut: the hand holds nothing
