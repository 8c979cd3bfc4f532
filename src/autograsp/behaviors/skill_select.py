"""The rule-based skill selector (seed 004 ch. 5's context-aware choice, from the geometry
of what was seen): which skill an attempt on an object runs, and running the ones that
move the object for the next look. The baseline a learned selector must beat.

The rules, in order:
- no grasp can be planned and the object is low and wider than the hand opens every way
  (a plate, a book): ``slide_to_edge``, with the option on (``PickConfig.slide_to_edge``);
- no grasp can be executed where a low object lies (``AWAY_MAX_HEIGHT``: a banana against a
  wall, where every grasp puts the gripper's palm or the wrist into it), or every grasp on
  a flat one collides with what is round it (a brick beside the bin's wall): ``slide_away``
  from the nearest obstacle, when there is room (``skills.slide_away.plan_slide``);
- otherwise ``simple_pick``: the grasp's own recipe (regular, flat, pinch, span).
Before the grasp plan, with ``PickConfig.push_skills`` on (``push_grasps``): an object
beside a wall or the bin that stands tall enough to be closed on from the side gets
``push_to_vertical``'s grasps, a mid-size round one ``push_to_horizontal``'s, tried
before the others (``skills.push_to_vertical``, ``skills.push_to_horizontal``).
A grasp method plugged in (``grasping.methods``) and the protocol's conveyor get the simple
pick only: the skills slide on a table.

With ``PickConfig.selector`` ``learned`` the skill network (``perception.skill_net``) chooses
from the top-down height map of the view, where it is at least ``skill_confidence`` sure
and what it chooses can run (a simple pick needs a grasp plan, a slide to the edge the
option on); the rules choose elsewhere. Where its skill already failed on the object as
it lies, its next skill is taken (at ``RETRY_MIN`` or more), else the rules'. A slide it
chose that cannot be planned falls back to the grasp plan, where there is one.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING

import numpy as np

from autograsp.grasping.collision import swept_clearance
from autograsp.outcome import Failure, Outcome
from autograsp.skills import push_to_horizontal, push_to_vertical, slide_to_edge
from autograsp.skills.slide_away import plan_slide, slide_away

if TYPE_CHECKING:
    from autograsp.behaviors.pick_config import Attempt, GraspPlan
    from autograsp.behaviors.pick_place import PickPlace
    from autograsp.grasping.parametric import Grasp
    from autograsp.perception.scene import ObjectEstimate, ParseResult
    from autograsp.perception.skill_net import Prediction, SkillModel

SIMPLE_PICK, SLIDE_TO_EDGE, SLIDE_AWAY = "simple_pick", "slide_to_edge", "slide_away"
SKILLS = (SIMPLE_PICK, SLIDE_TO_EDGE, SLIDE_AWAY)  # the skill network's classes
AWAY_MAX_HEIGHT = 0.05  # [m] an object this low with no executable grasp is slid away from what blocks it
CONFIDENCE_STEP = 0.1  # the learned selector's clearing order: surest first, in steps of this
RETRY_MIN = 0.2  # the learned selector's next skill after its first failed is taken at this probability or more


def choose(pp: PickPlace, obj: ObjectEstimate, view: ParseResult, gp: GraspPlan | None,
           rec: Attempt | None = None) -> str:
    """The skill for an attempt on ``obj`` given its grasp plan ``gp`` (None: none was
    found); ``SIMPLE_PICK`` with ``gp`` None means nothing applies (the plan's failure).
    The learned selector's verdict goes on ``rec``."""
    if pp.grasp_method is not None or pp.scene.conveyor is not None:
        return SIMPLE_PICK
    rules = choose_by_rules(pp, obj, view, gp)
    if pp.cfg.selector != "learned":
        return rules
    t0 = time.perf_counter()
    verdict = learned(pp, view).for_object(obj)
    if rec is not None:
        rec.timings["skill_net_ms"] = 1000 * (time.perf_counter() - t0)
        rec.target["skill_net"] = None if verdict is None else {
            "skill": verdict.skill, "confidence": round(verdict.confidence, 3), "rules": rules}
    if verdict is None:
        return rules

    def runs(skill: str) -> bool:
        return not (skill == SIMPLE_PICK and gp is None or skill == SLIDE_TO_EDGE and not pp.cfg.slide_to_edge)

    failed = failed_here(pp, obj)
    if verdict.skill in failed:  # its first choice failed here: its next that can run, if it thinks it may
        return next((k for k, p in zip(verdict.skills[1:], verdict.probs[1:])
                     if k not in failed and runs(k) and p >= RETRY_MIN), rules)
    if verdict.confidence < pp.cfg.skill_confidence or not runs(verdict.skill):
        return rules
    return verdict.skill


def by_confidence(pp: PickPlace, objs: list[ObjectEstimate], view: ParseResult,
                  step: float = CONFIDENCE_STEP) -> list[ObjectEstimate]:
    """``objs`` with the ones the skill network is surest of first (seed 004 ch. 3: the
    priority from the confidence), in steps of ``step``; the given order within a step."""
    pred = learned(pp, view)

    def conf(o: ObjectEstimate) -> float:
        v = pred.for_object(o)
        return 0.0 if v is None else float(np.floor(v.confidence / step))

    return sorted(objs, key=lambda o: -conf(o))


def failed_here(pp: PickPlace, obj: ObjectEstimate, radius: float = 0.03) -> set[str]:
    """The skills the attempts before this one (back to one on something else) ran and
    failed on ``obj`` where it lies now (within ``radius`` [m])."""
    out = set()
    for a in reversed(pp.attempts[:-1]):
        pos = a.target.get("position")
        if pos is None or np.linalg.norm(np.asarray(pos[:2]) - obj.pose.pos[:2]) > radius:
            break
        recipe = a.grasp.get("recipe") if a.grasp else None
        if recipe and not a.success and not a.reason.startswith("blocked"):
            out.add(recipe if recipe in SKILLS else SIMPLE_PICK)
    return out


def learned(pp: PickPlace, view: ParseResult) -> Prediction:
    """The skill network's prediction on ``view`` (once per view; the model once per
    process)."""
    if pp.skill_view is None or pp.skill_view[0] is not view:
        global _MODEL
        from autograsp.perception import skill_net

        if _MODEL is None:
            _MODEL = skill_net.SkillModel()
        pp.skill_view = (view, _MODEL.predict(view.views, pp.scene, view.table_z))
    return pp.skill_view[1]


_MODEL: SkillModel | None = None


def push_grasps(pp: PickPlace, obj: ObjectEstimate, view: ParseResult, sdf) -> list[Grasp]:
    """The rules' push skill's candidates on ``obj`` (the module's doc; their ``kind`` says
    which), none where neither applies. ``sdf``: the obstacles round it, itself left out."""
    if not pp.cfg.push_skills or pp.grasp_method is not None or pp.scene.conveyor is not None:
        return []
    hand, clearance = pp.hand_spec, pp.grasp_planner.clearance
    s = push_to_vertical.surface(obj, view.table_z, pp.transfer.field(view, table=False, seen=False,
                                                                      around=obj.pose.pos))
    if push_to_vertical.applies(obj, view.table_z, hand, clearance, s):
        assert s is not None
        # The open hand swept from the pre-grasp to the push's end clear of everything
        # beside its path (the bin's wall, under a finger that spans a can beside it).
        return [g for g in push_to_vertical.grasps(obj, view.table_z, hand, s, clearance)
                if swept_clearance(g, pp.spheres(g), sdf, g.info["push_m"], g.info["push_dir"]) >= 0.0]
    if push_to_horizontal.applies(obj, view.table_z, hand, clearance):
        return push_to_horizontal.grasps(obj, view.table_z, hand)
    return []


def choose_by_rules(pp: PickPlace, obj: ObjectEstimate, view: ParseResult, gp: GraspPlan | None) -> str:
    """The rules' skill (the module's doc)."""
    height = float(obj.pose.pos[2] + obj.extents[2] / 2 - view.table_z)
    if gp is None:
        if slide_to_edge.applies(obj, view, pp.hand_spec, pp.grasp_planner.clearance):  # slid away, still too wide
            return SLIDE_TO_EDGE if pp.cfg.slide_to_edge else SIMPLE_PICK
        return SLIDE_AWAY if height < AWAY_MAX_HEIGHT else SIMPLE_PICK
    return SLIDE_AWAY if gp.collision_free == 0 and gp.flat else SIMPLE_PICK


def run_slide_away(pp: PickPlace, rec: Attempt, obj: ObjectEstimate, view: ParseResult, why: str,
                   fallback: bool) -> bool:
    """Slide ``obj`` away from what blocks its grasps (``why``: in words), for the next look
    to plan again (``skills.slide_away``). False if there is nowhere to slide it to, or,
    with a ``fallback`` (a grasp the caller goes on with), if the slide could not start
    (no arm configuration over the object, or no way there)."""
    k = next(i for i, o in enumerate(view.objects) if o is obj)
    sdf = pp.transfer.field(view, exclude=(k,), table=False, around=obj.pose.pos)
    plan = plan_slide(obj, view, sdf)
    if plan is None:
        return False
    rec.grasp = {"provenance": "skill/slide_away", "recipe": SLIDE_AWAY,
                 "direction": [round(float(v), 3) for v in plan.direction], "distance": round(plan.distance, 3)}
    out = run_skill(pp, rec, "slide", lambda: slide_away(pp, obj, view, plan))
    if fallback and out.is_(Failure.UNREACHABLE, Failure.NO_PATH):
        rec.grasp, rec.detector = {}, {}
        return False
    if out.success:
        rec.reason = (f"blocked: {why}; slid it {100 * out.telemetry['slid_m']:.1f} cm away from what stands "
                      f"{100 * plan.clearance:.1f} cm from it")
    pp.report(rec)
    return True


def run_slide_to_edge(pp: PickPlace, rec: Attempt, obj: ObjectEstimate, view: ParseResult, why: str,
                      fallback: bool = False) -> bool:
    """No grasp fits across ``obj`` (``why``): slide it over the table's nearest free edge
    (``skills.slide_to_edge``); the next look grasps the overhang. False (nothing done)
    where no slide can be planned and there is a ``fallback`` (a grasp plan) to go on with."""
    k = next(i for i, o in enumerate(view.objects) if o is obj)
    sdf = pp.transfer.field(view, exclude=(k,), table=False)
    plan, no = slide_to_edge.plan_edge_slide(pp, obj, view, sdf, slid=pp.slid, failed=pp.slide_failed)
    if plan is None:
        if fallback:
            return False
        rec.reason, rec.t_end = f"{why}; {no}", pp.io.t
        pp.report(rec)
        return True
    rec.grasp = {"provenance": "skill/slide_to_edge", "recipe": SLIDE_TO_EDGE, "edge": plan.edge.name,
                 "distance": round(plan.distance, 3)}
    out = run_skill(pp, rec, "slide to edge", lambda: slide_to_edge.slide_to_edge(pp, obj, view, plan))
    if out.success:
        pp.slid.append(slide_to_edge.Slid(slide_to_edge.footprint(obj, view.beyond, pp.slid), plan.edge,
                                          out.telemetry["slid_m"]))
        rec.reason = f"blocked: {why}; slid it {100 * out.telemetry['slid_m']:.1f} cm over the table's {plan.edge.name} edge"
    else:
        pp.slide_failed.append((plan.start.copy(), plan.edge.name))
    pp.report(rec)
    return True


def run_skill(pp: PickPlace, rec: Attempt, label: str, run) -> Outcome:
    """Run a skill that moves the object for the next look; its timings, telemetry and
    failure go on ``rec``."""
    pp.label = f"attempt {rec.index + 1}: {label}"
    t_exec, wall = pp.io.t, time.perf_counter()
    out = run()
    rec.timings["execution_sim_s"] = pp.io.t - t_exec
    rec.timings["execution_wall_s"] = time.perf_counter() - wall
    rec.detector = dict(out.telemetry)
    rec.reason = out.reason
    rec.t_end = pp.io.t
    pp.label = ""
    return out
