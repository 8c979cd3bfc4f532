"""Clearing the table: pick every object seen into the bin, one by one, looking again after
each; retry an object with its next grasp (``attempts_per_object``), defer one no grasp
could be planned on until the scene changes, give up on one that defeated every grasp
where it lies (not on one that moved away: a slide to the edge moves it on purpose, and
the place given up on was where it had been: a plate dropped back 4 cm from where it was
slid from was never tried again)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from autograsp.behaviors.fsm import Retry
from autograsp.behaviors.pick_config import Attempt
from autograsp.behaviors.recovery import go_home, recover
from autograsp.outcome import Failure, Outcome
from autograsp.perception.scene import ObjectEstimate, ParseResult
from autograsp.spatial import Pose

if TYPE_CHECKING:
    from autograsp.behaviors.pick_place import PickPlace


COVERED_BY = 0.03  # [m] a part another rises this much over is picked after the others of its cluster


def pick_order(objs: list[ObjectEstimate], result: ParseResult, base: np.ndarray) -> list[ObjectEstimate]:
    """``objs`` (of ``result``) in the order to pick them: the cluster of touching parts
    nearest the arm's ``base`` first; in a cluster, the parts no other part rises
    ``COVERED_BY`` over (a drill standing on its handle: the hand's palm stays over the
    body and its fingers close over the handle, on nothing), then the largest footprint
    first (a hammer seen as head and handle: the handle, across the hammer's middle; the
    head alone is held 15 cm off its centre of mass and turns out of the grip)."""
    index = {id(o): i for i, o in enumerate(result.objects)}
    dist: dict[int, float] = {}
    for o in objs:
        d = float(np.linalg.norm(o.pose.pos[:2] - base[:2]))
        dist[o.group] = min(dist.get(o.group, d), d)

    def covered(o: ObjectEstimate) -> bool:
        return result.crown(index[id(o)]) > float(o.pose.pos[2] + o.extents[2] / 2) + COVERED_BY

    return sorted(objs, key=lambda o: (float(np.linalg.norm(o.pose.pos[:2] - base[:2])) if o.group < 0 else dist[o.group],
                                       o.group, covered(o), -float(o.extents[0] * o.extents[1])))


def pick_one(pp: PickPlace, objs: list[ObjectEstimate], view: ParseResult, perception_ms: float) -> Outcome:
    """Pick the first object (retrying with the next grasp, looking again between)."""
    state: dict[str, Any] = {"objs": objs, "view": view, "ms": perception_ms, "target": objs[0].pose.pos.copy()}
    skip: list[Pose] = []

    def step(k: int) -> Outcome:
        if len(pp.attempts) >= pp.cfg.max_attempts:
            return Outcome.fail(Failure.ATTEMPT_LIMIT, f"{pp.cfg.max_attempts} attempts used", final=True)
        if not state["objs"]:
            return Outcome.fail(Failure.GONE, "the object is no longer seen on the table", final=True)
        # The same object again: the estimate nearest where it was.
        obj = min(state["objs"], key=lambda o: float(np.linalg.norm(o.pose.pos - state["target"])))
        if np.linalg.norm(obj.pose.pos[:2] - state["target"][:2]) > 0.15:
            return Outcome.fail(Failure.GONE, "the object is no longer seen where it was", final=True)
        state["target"] = obj.pose.pos.copy()
        rec = pp.attempt(obj, state["view"], state["ms"], skip)
        if rec.success:
            return Outcome.ok(attempt=rec.index)
        # No grasp planned on an unchanged view: trying again would plan the same; the
        # caller takes another object first.
        planned = bool(rec.grasp)
        return Outcome.fail(rec.reason, planned=planned,
                            final=not planned or Failure.of(rec.reason) in (Failure.NO_BIN, Failure.NO_PLACE))

    def between(out: Outcome) -> None:
        recover(pp)
        state["objs"], state["view"], state["ms"] = pp.perceive()

    out = Retry(step, pp.cfg.attempts_per_object, between)()
    # Where the object was last seen: a failed grasp may have pushed it along.
    return Outcome(out.success, out.reason, dict(out.telemetry, last_seen=state["target"]))


def clear(pp: PickPlace, max_objects: int | None = None) -> list[Attempt]:
    """Every object seen on the table into the bin (at most ``max_objects``); the attempts."""
    go_home(pp)
    given_up: list[np.ndarray] = []
    deferred: list[np.ndarray] = []  # no grasp planned on them since the scene last changed

    def near(o: ObjectEstimate, places: list[np.ndarray], radius: float = 0.06) -> bool:
        return any(np.linalg.norm(o.pose.pos[:2] - p[:2]) < radius for p in places)

    picked = 0
    while len(pp.attempts) < pp.cfg.max_attempts:
        objs, view, ms = pp.perceive()
        if view.plane is None:
            rec = Attempt(len(pp.attempts), {}, reason=f"perception: {view.reason or 'no table plane found'}",
                          t_start=pp.io.t, t_end=pp.io.t)
            rec.timings["perception_ms"] = ms
            pp.attempts.append(rec)
            pp.report(rec)
            break
        objs = [o for o in objs if not near(o, given_up)]
        if max_objects is not None and picked >= max_objects:
            break
        if not objs:
            # Before calling it clear, look again with the head turned either way: the
            # arm at home or a taller object may hide what is left from one view.
            objs, view, ms = pp.perceive(scan=True)
            objs = [o for o in objs if not near(o, given_up)]
            if not objs or view.plane is None:
                break
        fresh = [o for o in objs if not near(o, deferred)]
        if not fresh:  # every object left defeated the planner in this same scene
            break
        order = fresh + [o for o in objs if near(o, deferred)]
        out = pick_one(pp, order, view, ms)
        if out.success:
            picked += 1
            deferred.clear()  # the scene changed: worth planning on those again
        elif not out.telemetry.get("planned", True):
            deferred.append(order[0].pose.pos.copy())
        elif out.is_(Failure.GONE):
            # Moved away from where it was tried (slid on purpose, knocked or dropped):
            # nothing to give up on there; the attempt limit bounds the chase.
            pass
        else:
            given_up.append(out.telemetry.get("last_seen", order[0].pose.pos).copy())
            if out.is_(Failure.NO_BIN, Failure.NO_PLACE):
                recover(pp)
                break
        if out.success:
            go_home(pp)
        else:
            recover(pp)
    pp.robot.hold()
    return pp.attempts
