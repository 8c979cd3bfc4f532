"""Seed 003's trial after the lift (§4.2): hold the object still for ``hold_s``, watched for
a slip, lower it back to where it was grasped, let go and back off, so that the
pre- and post-grasp images compare the object's pose before and after one grasp. The
pick behaviour runs it in place of carrying to the bin (``PickPlace.place_step``)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from autograsp.behaviors.detectors import DRIFT_MASS, SlipMonitor, place_success, still_held
from autograsp.outcome import Outcome
from autograsp.primitives import place, retreat
from autograsp.primitives.cartesian_motion import move_straight
from autograsp.spatial import Pose

if TYPE_CHECKING:
    from autograsp.behaviors.pick_config import GraspPlan
    from autograsp.behaviors.pick_place import PickPlace

PUT_DOWN_BELOW = 0.01  # [m] lowered towards this far below where it grasped, stopping at the touch


def hold_and_put_back(pp: PickPlace, gp: GraspPlan, held: dict, hold_s: float = 10.0) -> Outcome:
    """Hold the lifted object (squeezed harder since the lift: ``recipes.squeeze``) ``hold_s``
    [s] (events "hold_start", "hold_end" for the benchmark's ground truth), check it is
    still held, lower it back down until it touches the table (set down where the hand
    closed on it, ``held["closed_at"]``, not dropped: a capsule dropped from 5 mm rolls a
    centimetre), open, retreat 10 cm straight up, and check the hand let go."""
    r = pp.robot
    r.hold()
    slip = SlipMonitor(r)
    pp.observer("hold_start", {})
    why = [""]

    def watch(io) -> bool:
        why[0] = slip(io)
        return bool(why[0])

    r.run(hold_s, until=watch)
    pp.observer("hold_end", {})
    if why[0]:
        return Outcome.fail(why[0])
    ok, reason, loaded = still_held(r, held["mass_kg"], light=held["light"])
    if not ok:
        return Outcome.fail(reason)
    # Back to where the hand closed, not the planned grasp: a guarded approach stops where
    # it touched, and the object lies where the hand was.
    at = held.get("closed_at", gp.grasp.X_WG.pos)
    down = Pose(np.array([*at[:2], at[2] - PUT_DOWN_BELOW]), r.tcp().quat)
    w0 = r.wrench()[:3].copy()

    def touched(io) -> str:
        f = float(np.linalg.norm(r.wrench()[:3] - w0))
        return f"contact: {f:.1f} N" if f > pp.cfg.contact_threshold else ""

    move_straight(r, down, speed=pp.cfg.lower_speed, guard=touched)
    place(r, on_open=lambda: pp.observer("opened", {}))
    retreat(r, 0.1, direction=np.array([0.0, 0.0, 1.0]), collision_force=60.0)
    ok, reason = place_success(r, held["mass_kg"], loaded if held["mass_kg"] >= DRIFT_MASS else None)
    held["released"] = ok
    pp.observer("released", dict(released=ok))
    return Outcome.ok() if ok else Outcome.fail(reason)
