"""Autonomous pick-and-place (seed 001 §3.6-3.7): look, find the objects, plan grasps on
their primitives, keep the reachable and collision-free ones, plan the motion, execute
the grasp's recipe, verify with the wrist and the fingers, carry to the bin, let go,
verify; on a failure look again and take the next grasp.

Everything here reads the robot's sensors only, through its ``RobotInterface``: the head
camera's depth image, joint encoders, the wrist F/T sensor, finger tendons and tactile
pads. The world model it plans against is the cell's fixed furniture (table, walls, bin,
static obstacles) plus what the camera saw. ``observer`` is the one door out: benchmarks
pass a callback that grades each event against ground truth, which the behaviour never
sees.

``PickPlace`` is the state machine of one attempt (``attempt``: open, to the pre-grasp,
approach, close, lift and check, carry and place). The parts live beside it: the recipes
(``recipes``: how each ``GraspKind`` approaches and closes), grasp ranking and
feasibility (``grasping.ranking``, ``grasping.feasibility``), transfers (``transfer``),
placing (``placing``), recovery (``recovery``), the clearing loop (``clear_table``) and
the rule-based skill selector (``skill_select``: which skill an attempt runs).
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from autograsp.behaviors import clear_table, placing, skill_select
from autograsp.behaviors.detectors import LIGHT_MASS, THIN_MASS, object_in_hand
from autograsp.behaviors.fsm import Sequence
from autograsp.behaviors.pick_config import Attempt, GraspPlan, PickConfig
from autograsp.behaviors.recipes import preshape, recipe_for, squeeze
from autograsp.behaviors.recovery import go_home
from autograsp.behaviors.transfer import Transfer
from autograsp.errors import ConfigError
from autograsp.grasping.cloud import cloud_grasps, needs_cloud, section_grasps, wall_grasps
from autograsp.grasping.collision import HandSpheres, collision_free, lands_on, obstacle_facing, opens_into
from autograsp.grasping.feasibility import CHECKS, Executable, first_executable, lift_for
from autograsp.grasping.methods import GraspMethod, MethodError, Observation, order, validate
from autograsp.grasping.parametric import Grasp, GraspKind, HandSpec, ParametricPlanner
from autograsp.grasping.ranking import rank
from autograsp.grasping.tabletop import candidates, turned_to
from autograsp.outcome import Failure, Outcome
from autograsp.perception.pipeline import Perceiver
from autograsp.perception.scene import ObjectEstimate, ParseResult
from autograsp.primitives import Robot, lift
from autograsp.skills import slide_to_edge
from autograsp.spatial import Pose

__all__ = ["Attempt", "GraspPlan", "PickConfig", "PickPlace"]


def _describe(obj: ObjectEstimate) -> dict:
    return {"shape": obj.shape, "position": np.round(obj.pose.pos, 4).tolist(),
            "extents": np.round(obj.extents, 4).tolist(),
            "params": {k: np.round(np.asarray(v, dtype=float), 4).tolist() for k, v in obj.params.items()}}


IK_RETRY_RESTARTS = 40  # random IK restarts per grasp where none was executable with the first pass's few
SCAN_PAN = 0.3  # [rad] the head turns to either side to look again before the table is called clear



def _key(g: Grasp) -> tuple:
    """A grasp's pose, rounded: the same grasp planned twice has the same key."""
    return tuple(np.round(g.X_WG.pos, 4)) + tuple(np.round(g.X_WG.rotation.ravel(), 4))


SQUEEZE_SETTLE_S = 0.2  # [s] a squeeze after the lift settles this long before the grip is held


class PickPlace:
    """The autonomous pick-and-place behaviour of one robot.

    Args:
        robot: the ``RobotInterface`` (cameras, the robot's sensors, its actuators, the
            cell's furniture); never a simulator.
        config: ``PickConfig``.
        rng: seeds IK restarts and the planners.
        on_step: per-step hook (video).
        observer: ``observer(event, info)`` for benchmarks; events "lifted" (the
            detector's verdict after the lift), "opened" (the hand let go over the bin),
            "released" (the verdict after backing off); ``place_step``'s own.
        place_step: ``f(pick, grasp_plan, held) -> Outcome``, what happens with the object
            once lifted and judged held: ``placing.carry_and_place`` (into the bin, the
            default) or ``put_back.hold_and_put_back`` (seed 003's protocol).
        grasp_method: where the candidates come from (``grasping.methods``); None: the
            built-in ones (``candidates``).
        strategy: how the collision-free candidates are ordered for the IK check
            (``grasping.methods.order``: ranked, score, random).
    """

    def __init__(self, robot, config: PickConfig | None = None, rng: np.random.Generator | None = None,
                 on_step=None, observer=None, camera: str = "head", place_step=None,
                 grasp_method: GraspMethod | None = None, strategy: str = "ranked") -> None:
        self.io = robot
        self.place_step = place_step or placing.carry_and_place
        self.grasp_method, self.strategy = grasp_method, strategy
        self.cfg = config or PickConfig()
        self.rng = rng or np.random.default_rng(0)
        self.robot = Robot(robot, on_step=on_step)
        self.observer = observer or (lambda event, info: None)
        world = robot.cell
        self.scene = world.scene
        self.hand = world.robot.hand
        if camera not in world.cameras:
            raise ConfigError(f"camera: {camera!r} is not in this scene; it has {', '.join(world.cameras) or 'none'}")
        self.perceiver = Perceiver(robot, camera=camera)
        self.hand_spec = HandSpec.for_world(world)
        self.grasp_planner = ParametricPlanner(self.hand_spec, clearance=self.hand.clearance)
        self._spheres_by_preshape: dict[str, HandSpheres] = {}
        self.transfer = Transfer(self.robot, speed=self.cfg.speed)
        self.planner = self.transfer.planner
        self.home = np.array(world.robot.home)
        self.attempts: list[Attempt] = []
        self.label = ""
        self.last_view: ParseResult | None = None
        self.on_attempt = None
        self.slid: list[slide_to_edge.Slid] = []  # what was slid to an edge (``skills.slide_to_edge``)
        self.slide_failed: list[tuple[np.ndarray, str]] = []  # and where a slide to which edge did not go
        self.dropped: list[np.ndarray] = []  # where in the bin objects were carried to (``placing.drop_spot``)
        self.skill_view: tuple | None = None  # (view, the skill network's prediction on it), ``skill_select.learned``

    # --- perception ----------------------------------------------------------------------
    def _in_bin(self, obj: ObjectEstimate) -> bool:
        """In the bin, or a piece of its wall: the estimate's centre within 1 cm of the
        bin's footprint, or most of its points within 2.5 cm of it (under depth noise the
        outer face of a wall is fitted as a shape standing beside the bin)."""
        b = self.scene.bin
        if b is None:
            return False
        c, half = np.array(b.center), np.array(b.size[:2]) / 2
        if np.all(np.abs(obj.pose.pos[:2] - c) < half + 0.01):
            return True
        P = np.asarray(obj.points, dtype=float)
        return bool(len(P) and np.mean(np.all(np.abs(P[:, :2] - c) < half + 0.025, axis=1)) > 0.5)

    def perceive(self, scan: bool = False) -> tuple[list[ObjectEstimate], ParseResult, float]:
        """Objects on the table (the bin's contents and unexplained fragments left out),
        in the order to pick them (``clear_table.pick_order``; with the learned selector, the objects
        it is surest of first: ``skill_select.by_confidence``). ``scan``: the head turned to either
        side too, the views fused (what the arm or another object hides from one view)."""
        t0 = time.perf_counter()
        if scan and self.io.cell.robot.head_joints:
            pan, tilt = self.io.head_command()
            aims = [(pan, tilt), (pan + SCAN_PAN, tilt), (pan - SCAN_PAN, tilt)]
            result = self.perceiver.look_views(self.perceiver.scan(aims, self.robot.joint), _t0=t0)
        else:
            result, _ = self.perceiver.look()
        ms = 1000 * (time.perf_counter() - t0)
        self.last_view = result
        objs = [o for o in result.objects if not self._in_bin(o)
                and (o.shape != "unknown" or o.source == "low" or float(np.max(o.extents)) > 0.02)]
        objs = clear_table.pick_order(objs, result, self.planner.chain.base_p)
        if self.cfg.selector == "learned" and result.plane is not None and objs:
            objs = skill_select.by_confidence(self, objs, result)
        return objs, result, ms

    def view(self) -> ParseResult:
        """The last view parsed (an attempt always starts with one)."""
        if self.last_view is None:
            raise RuntimeError("PickPlace: no view yet (perceive() first)")
        return self.last_view

    # --- grasp planning ------------------------------------------------------------------
    def spheres(self, g: Grasp) -> HandSpheres:
        """The open hand's spheres for grasp ``g``, in its preshape."""
        key = preshape(g, self.hand)
        if key not in self._spheres_by_preshape:
            self._spheres_by_preshape[key] = HandSpheres.open_hand(self.io.cell, preshape=key)
        return self._spheres_by_preshape[key]

    def candidates(self, obj: ObjectEstimate, view: ParseResult, parametric: bool = True,
                   cloud: bool | None = None, pitched: bool = False,
                   facing: np.ndarray | None = None) -> tuple[list[Grasp], bool]:
        """The built-in candidates on ``obj`` and whether it is flat: parametric ones on its
        primitive (``parametric``), with cross sections and antipodal pairs on its cloud
        where the primitive explains it poorly (``cloud`` None), always (True) or never;
        ``pitched``: straight-down ones tilted too (``grasping.tabletop.candidates``);
        ``facing``: the direction to an obstacle beside it, where a round footprint is
        also grasped as a box square to it (``grasping.tabletop.turned_to``)."""
        c = self.cfg
        k = next(i for i, o in enumerate(view.objects) if o is obj)
        extra = []
        if cloud or (cloud is None and needs_cloud(obj, self.hand_spec.max_opening - self.grasp_planner.clearance)):
            extra = cloud_grasps(self.hand_spec, obj, self.perceiver.camera.X_WC().pos, seed=len(self.attempts))
            if parametric:
                extra = section_grasps(self.grasp_planner, obj) + wall_grasps(self.grasp_planner, obj) + extra
        grasps, flat = candidates(self.grasp_planner, obj, view.table_z, c.max_tilt, c.side_grasp_height, c.flat_height,
                                  crown=view.crown(k), extra=extra, parametric=parametric, pitched=pitched)
        turned = turned_to(obj, facing) if facing is not None and parametric else None
        if turned is not None:
            grasps += [replace(g, provenance=g.provenance + "/facing") for g in candidates(
                self.grasp_planner, turned, view.table_z, c.max_tilt, c.side_grasp_height, c.flat_height,
                crown=view.crown(k), pitched=pitched)[0]]
        over = slide_to_edge.overhang_grasps(self.hand_spec, obj, view.table_z, self.scene, view.beyond, self.slid) \
            if parametric and c.slide_to_edge else []
        if over:  # a flat object over the table's edge (slid there): grasped there, not fitted as a part of itself
            grasps = over
        # A pinch's fingertips go down to the table: where the target goes on beside the
        # part pinched, they would land on it (ranked last).
        grasps = [replace(g, fallback=True) if g.kind is GraspKind.PINCH and not g.fallback
                  and lands_on(g, self.spheres(g), obj.points, view.table_z) else g for g in grasps]
        # The open hand of any other must not reach into the target where it is wider than
        # the hand opens (ranked last).
        grasps = [replace(g, fallback=True) if g.kind in (GraspKind.REGULAR, GraspKind.FLAT) and not g.fallback
                  and opens_into(g, self.spheres(g), obj.points, view.table_z) else g for g in grasps]
        return grasps, flat

    def observation(self, obj: ObjectEstimate, view: ParseResult) -> Observation:
        """What a grasp method sees (``grasping.methods``): the last depth image the
        perception parsed, its camera, the table and the target."""
        v = view.views[0]
        return Observation(depth=np.asarray(v.depth), rgb=None, intrinsics=v.intrinsics, X_WC=v.X_WC,
                           table_z=view.table_z, target=obj, hand=self.hand_spec, rng=self.rng,
                           extra={"builtin": lambda o, parametric=True, cloud=None:
                                  self.candidates(o, view, parametric, cloud)[0], "view": view, "config": self.cfg})

    def plan_grasp(self, obj: ObjectEstimate, view: ParseResult, skip: list[Pose]) -> tuple[GraspPlan | None, str, float]:
        """The best grasp on ``obj`` that is collision-free and executable; skips grasps
        near the ones in ``skip`` (tried and failed). Returns the plan (or None), why
        there is none, and the planning time [ms]."""
        t0 = time.perf_counter()
        c = self.cfg
        flat = float(obj.pose.pos[2] + obj.extents[2] / 2 - view.table_z) < c.flat_height
        # Other objects as obstacles; the table is touched on purpose (force control). At
        # 1 cm round the target: at 2 cm a brick 3 cm from the bin's wall has no
        # collision-free grasp (every finger "in" the wall).
        k = next(i for i, o in enumerate(view.objects) if o is obj)
        sdf = self.transfer.field(view, exclude=(k,), table=False, around=obj.pose.pos)
        facing = obstacle_facing(obj, view.table_z, sdf)
        pushed = skill_select.push_grasps(self, obj, view, sdf)
        if pushed:  # a push skill's grasps first, in their own order
            found, _, n_free, _ = self._first_executable(obj, sdf, pushed, skip, ranked=False)
            if found is not None:
                return GraspPlan(obj, found.grasp, flat, found.q_pre, found.q_grasp, found.X_pre, len(pushed),
                                 n_free, found.checked), "", 1000 * (time.perf_counter() - t0)
        if self.grasp_method is None:
            grasps, flat = self.candidates(obj, view, facing=facing)
        else:
            obs = self.observation(obj, view)
            try:
                grasps = validate(self.grasp_method.propose(obs), obs)
            except Exception as err:  # noqa: BLE001 - whatever a plug-in raises is its error, named
                why = str(err) if isinstance(err, MethodError) else f"{self.grasp_method.name} raised " \
                    f"{type(err).__name__}: {err}"
                return None, f"{Failure.METHOD_ERROR}: {why}", 1000 * (time.perf_counter() - t0)
        n_cand = len(grasps)
        if not grasps:
            return None, "no_grasp: the object is too big for the hand from above", 1000 * (time.perf_counter() - t0)
        found, lost, n_free, checked = self._first_executable(obj, sdf, grasps, skip)
        if found is None and self.grasp_method is None:
            # None of them: the straight-down ones pitched too (near the base of an arm that
            # cannot point its tool down there; a box's are pitched from the start).
            seen = {_key(g) for g in grasps}
            more = [g for g in self.candidates(obj, view, pitched=True, facing=facing)[0] if _key(g) not in seen]
            if more:
                n_cand += len(more)
                found, lost2, n_free2, checked2 = self._first_executable(obj, sdf, more, skip)
                lost = {k: v + lost2[k] for k, v in lost.items()}
                n_free, checked = n_free + n_free2, checked + checked2
                grasps = grasps + more
        if found is None and lost[CHECKS[0]]:
            # Lost to IK from a few starts: near the arm's base the folded solutions lie far
            # from the ready pose, and six random restarts miss them for most yaws (with 40
            # every yaw of a pre-grasp 20 cm from a Panda's base is solved). Once more with
            # many, only when nothing else can be executed.
            found, lost, n_free, checked = self._first_executable(obj, sdf, grasps, skip,
                                                                  restarts=IK_RETRY_RESTARTS)
        ms = 1000 * (time.perf_counter() - t0)
        if found is None:
            why = ", ".join(f"{k} ({v})" for k, v in lost.items() if v)
            return None, f"unreachable: none of {checked} collision-checked grasps (of {n_cand}) can be executed: {why}", ms
        return GraspPlan(obj, found.grasp, flat, found.q_pre, found.q_grasp, found.X_pre, n_cand, n_free,
                         found.checked), "", ms

    def _first_executable(self, obj: ObjectEstimate, sdf, grasps: list[Grasp], skip: list[Pose],
                          restarts: int = 6, ranked: bool = True) -> tuple[Executable | None, dict[str, int], int, int]:
        """The best of ``grasps`` that is collision-free in ``sdf`` (the obstacles round the
        target) and executable (or None), the grasps lost to each check, how many were
        collision-free and how many were checked. ``ranked`` False: best by their own
        ``score`` (a skill's), not by the pick's ranking."""
        c = self.cfg
        free: list[Grasp] = []
        for key in sorted({preshape(g, self.hand) for g in grasps}):
            some = [g for g in grasps if preshape(g, self.hand) == key]
            free += collision_free(some, self.spheres(some[0]), sdf, margin=0.0)
        n_free = len(free)
        if not free:  # in clutter: the least-colliding ones
            free = sorted(grasps, key=lambda g: -self.spheres(g).clearance(g.X_WG, sdf))[:8]
        if skip:
            far = [g for g in free if all(np.linalg.norm(g.X_WG.pos - s.pos) > 0.01
                                          or abs(g.X_WG.rotation[:, 1] @ s.rotation[:, 1]) < 0.9 for s in skip)]
            free = far or free
        if ranked:
            free = order(free, self.strategy, lambda gs: rank(gs, obj, self.planner.chain.base_p,
                                                              self.hand_spec.max_opening, c.centre_scale), self.rng)
        else:
            free = sorted(free, key=lambda g: -g.score)

        def hand_at(g: Grasp) -> None:  # pre-grasps are checked with the hand open as it will be there
            self.transfer.hand_at(self.spheres(g).open_q)

        found, lost = first_executable(free, self.robot.ik, self.transfer.furniture, hand_at, self.rng,
                                       c.lift_height, c.ik_checks, restarts)
        return found, lost, n_free, min(len(free), c.ik_checks)

    # --- the steps of an attempt ---------------------------------------------------------
    def _to_pregrasp(self, gp: GraspPlan, view: ParseResult) -> Outcome:
        """Transfer around everything seen, the target included; if the pre-grasp itself is
        too close to the target's voxels for that, around the others only."""
        self.transfer.around(self.transfer.field(view))
        open_q = self.spheres(gp.grasp).open_q
        out = self.transfer.goto(gp.q_pre, hand_q=open_q)
        if out.is_(Failure.NO_PATH) and out.reason.startswith("no_path: goal"):
            k = next(i for i, o in enumerate(view.objects) if o is gp.target)
            self.transfer.around(self.transfer.field(view, exclude=(k,)))
            out = self.transfer.goto(gp.q_pre, hand_q=open_q)
        return out

    def _lift_and_check(self, gp: GraspPlan, held: dict) -> Outcome:
        # Where the hand closed [m] (a guarded approach may end off the plan).
        held["closed_at"] = [round(float(v), 5) for v in self.robot.tcp().pos]
        # Squeezed (``recipes.squeeze``): a regular grasp once off the table, held where
        # the fingers settled by the end of the lift; a flat grasp or a pinch after the
        # lift, the arm still (squeezed while lifting, by force alone, the two fingers of a
        # pinch drifted with the arm and long spatulas slipped out).
        length = float(np.max(gp.target.extents[:2]))
        during = gp.grasp.kind is GraspKind.REGULAR
        squeezed = [False]

        def clear() -> None:
            squeezed[0] = during and squeeze(self.robot, gp.grasp, length)

        out = lift(self.robot, lift_for(gp.grasp, self.cfg.lift_height), speed=self.cfg.lift_speed, on_clear=clear)
        if squeezed[0]:
            self.robot.hand.hold_grip()
        if not out.success and out.telemetry.get("moved_m", 0.0) < 0.01:
            # Never left the table: nothing to judge.
            return Outcome.fail(Failure.NO_LIFT, out.reason, **out.telemetry)
        # Expected to weigh less than the wrist can tell: as much as its box of water.
        light = float(np.prod(gp.target.extents)) * 1000.0 < LIGHT_MASS
        chk = object_in_hand(self.robot, light=light)
        peak = out.telemetry.get("peak_mass_kg", 0.0)
        verdict, why = chk.held, chk.reason
        # Pulled hard, then lost: too heavy to hold. (A light object lifted briskly also
        # peaks at several times its weight, so a clear weight left in the hand is held;
        # one too light to weigh is judged by the hand, and a hand that holds it wins: a
        # flat grasp's press on the table lets go with a jolt as the lift starts.)
        if peak > 0.2 and chk.mass_kg < min(0.3 * peak, THIN_MASS) and not (light and chk.held):
            verdict = False
            grip = recipe_for(gp.grasp).force(self.robot, gp, self.cfg) * self.hand.thumb_ratio
            why = (f"too_heavy: the wrist carried up to {peak:.2f} kg while lifting, then the object slipped "
                   f"out of a {grip:.0f} N grip")
        held.update(closure=round(chk.closure, 3), mass_kg=round(chk.mass_kg, 4), held=verdict, light=light)
        self.observer("lifted", dict(held=verdict, mass_kg=chk.mass_kg))
        if not verdict:
            return Outcome.fail(why, **out.telemetry)
        # Weighed: its weight compensated from now to the release, at the centre planned
        # (a lift that sagged under it, short of its end, reaches it now).
        self.robot.carry(chk.mass_kg, gp.grasp.X_WG.inverse().rotation @ (gp.target.pose.pos - gp.grasp.X_WG.pos))
        if not out.success and not (out.reason.startswith(Failure.TIMED_OUT) and self.robot.settled()):
            return Outcome.fail(out.reason, **out.telemetry)
        if not during and squeeze(self.robot, gp.grasp, length):
            self.robot.run(SQUEEZE_SETTLE_S)
            self.robot.hand.hold_grip()
        return Outcome.ok(**out.telemetry)

    def attempt(self, obj: ObjectEstimate, view: ParseResult, perception_ms: float, skip: list[Pose]) -> Attempt:
        """One grasp attempt on ``obj``: plan, grasp, lift, verify, carry, place, verify."""
        rec = Attempt(len(self.attempts), _describe(obj), t_start=self.io.t)
        rec.timings["perception_ms"] = perception_ms
        self.attempts.append(rec)
        gp, why, ms = self.plan_grasp(obj, view, skip)
        rec.timings["grasp_planning_ms"] = ms
        skill = skill_select.choose(self, obj, view, gp, rec)
        if skill == skill_select.SLIDE_TO_EDGE and skill_select.run_slide_to_edge(  # to grasp the overhang
                self, rec, obj, view, why or "the skill network chose a slide to the edge", fallback=gp is not None):
            return rec
        if skill == skill_select.SLIDE_AWAY and skill_select.run_slide_away(
                self, rec, obj, view, why or "every grasp collides with what is round it", fallback=gp is not None):
            return rec
        if gp is None:
            rec.reason, rec.t_end = why, self.io.t
            self.report(rec)
            return rec
        g = gp.grasp
        recipe = recipe_for(g)
        rec.grasp = {"provenance": g.provenance, "recipe": str(g.kind),
                     "position": np.round(g.X_WG.pos, 4).tolist(), "quat": np.round(g.X_WG.quat, 4).tolist(),
                     "width": round(g.width, 4), "candidates": gp.candidates, "collision_free": gp.collision_free,
                     "ik_checked": gp.ik_checked, "force_n": round(recipe.force(self.robot, gp, self.cfg), 2),
                     "press": recipe.presses(gp, self.hand)}
        skip.append(g.X_WG)
        self.label = f"attempt {rec.index + 1}"
        held: dict = {}
        t_exec = self.io.t
        wall = time.perf_counter()
        steps = Sequence(
            ("open", lambda: recipe.open(self.robot, g)),
            ("to_pregrasp", lambda: self._to_pregrasp(gp, view)),
            ("approach", lambda: recipe.approach(self.robot, gp, self.cfg)),
            ("close", lambda: recipe.close(self.robot, gp, self.cfg)),
            ("lift", lambda: self._lift_and_check(gp, held)),
            ("place", lambda: self.place_step(self, gp, held)),
        )
        out = steps()
        self.robot.carry(0.0)  # (let go, or lost on the way)
        rec.timings["motion_planning_ms"] = sum(v for k, v in out.telemetry.items() if k.endswith("planning_ms"))
        rec.timings["execution_sim_s"] = self.io.t - t_exec
        rec.timings["execution_wall_s"] = time.perf_counter() - wall
        rec.detector = held
        rec.success, rec.reason = out.success, out.reason
        if not out.success:
            rec.detector["failed_step"] = out.telemetry.get("failed_step", "")
        rec.t_end = self.io.t
        self.label = ""
        self.report(rec)
        return rec

    def report(self, rec: Attempt) -> None:
        if self.on_attempt is not None:
            self.on_attempt(rec)

    # --- behaviours ----------------------------------------------------------------------
    def go_home(self) -> Outcome:
        return go_home(self)

    def clear(self, max_objects: int | None = None, on_attempt=None) -> list[Attempt]:
        """Pick every object seen on the table into the bin, one by one, looking again after
        each (``clear_table.clear``); ``on_attempt(attempt)`` is called as each ends."""
        self.on_attempt = on_attempt
        return clear_table.clear(self, max_objects)
