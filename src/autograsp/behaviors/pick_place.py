"""Autonomous pick-and-place (seed 001 §3.6-3.7): look, find the objects, plan grasps on
their primitives, keep the reachable and collision-free ones, plan the motion, execute
the grasp's primitive sequence, verify with the wrist and the fingers, carry to the bin,
let go, verify; on a failure look again and take the next grasp.

Everything here reads the robot's sensors only: the head camera's depth image, joint
encoders, the wrist F/T sensor, finger tendons and tactile pads. The world model it
plans against is the workcell's fixed furniture (table, walls, bin, static obstacles)
plus what the camera saw; object poses never come from the simulator. ``observer`` is
the one door out: benchmarks pass a callback that grades each event against ground
truth, which the behaviour never sees.

Grasp recipes (one per grasp, chosen by the object's estimated height):
  regular: open, move to the pre-grasp, tare, approach along the grasp's axis until the
    grasp pose or a touch, close with force, lift, check held.
  flat (lower than ``flat_height``, the screwdriver/hammer/book recipe): open, pre-grasp,
    tare, poke down until the fingers touch the table, servo a downward force while the
    fingers close around the object, lift, check held.
  pinch (a flat object at most 4.5 cm across, a brick or a screwdriver, with the
    three-finger hand): the two side fingers turned to face each other and the thumb
    curled away, poke down to the table, back off 1.5 mm, close the two fingers across
    the object's narrow side, hold them stiffly where they stopped, lift; an object
    lighter than the wrist can weigh is judged by the finger pads.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from autograsp.behaviors.detectors import (
    DRIFT_MASS,
    LIGHT_MASS,
    THIN_MASS,
    ContactDetector,
    SlipMonitor,
    object_in_hand,
    place_success,
    still_held,
)
from autograsp.behaviors.fsm import Retry, Sequence
from autograsp.errors import ConfigError
from autograsp.grasping.collision import HandSpheres, collision_free
from autograsp.grasping.parametric import Grasp, HandSpec, ParametricPlanner
from autograsp.grasping.tabletop import candidates
from autograsp.outcome import Failure, Outcome
from autograsp.perception.pipeline import Perceiver
from autograsp.perception.scene import ObjectEstimate, ParseResult, obstacle_field
from autograsp.planning.cartesian import cartesian_path
from autograsp.planning.collision import FieldChecker
from autograsp.planning.planner import MotionPlanner
from autograsp.primitives import Robot, follow, force_grasp, lift, open_fingers, place, poke, retreat
from autograsp.primitives.cartesian_motion import move_straight
from autograsp.robots.config import HandConfig, hand_posture_qadr
from autograsp.spatial import Pose

PINCH_LIFT = 0.0015  # [m] the pinch's back-off from the table before closing
SPAN_LIFT = 0.01  # [m] the span's back-off from the table (its fingertips sink 1 cm as they close)
# [m] a grasp this far off the object's centre scores nothing for centring: 1.8 cm off a
# 5.6 cm box, the three-finger hand's two side fingers (5.2 cm apart) straddle its edge,
# and the thumb turns the box out against the one finger on it.
CENTRE_SCALE = 0.04
# [N] the narrow pinch's finger force: closing with 8 N, the tendons pull fast enough to
# curl the distal phalanges, the fingertips rise 4 mm before they reach the object and
# meet a 1 cm brick on its top edge, and it tips out (lego bricks 1/5 -> 3/5).
PINCH_NARROW_FORCE = 3.0
READY_Q = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785])  # IK seed: the arm over the table


@dataclass(frozen=True)
class PickConfig:
    """Settings of the pick-and-place behaviour.

    Attributes:
        finger_force: contact force per finger of the three-finger hand [N] (the thumb
            presses with the sum of the two it opposes).
        gripper_force: closing force of the parallel gripper [N].
        approach_speed: peak speed of the final approach [m/s].
        poke_speed: peak speed of the last 2 cm down onto the table (flat recipe) [m/s].
        lift_height: lift after the grasp [m] (seed 003's 15 cm).
        lift_speed: peak speed of the lift [m/s].
        lower_speed: peak speed of the descent into the bin [m/s].
        contact_threshold: wrist force that counts as a touch [N].
        flat_height: objects lower than this use the flat recipe [m] (a screwdriver with a
            1.4 cm handle is 2.8 cm high: at 2.6 cm it was grasped as a box, 0/3).
        press_force: downward force while closing on a flat object [N]; None: per hand,
            2 N for the three-finger hand (its fingertips must slide along the table as they
            curl; 6 and 15 N held them back: screwdrivers 4/5 at 2 N, 0/5 at 15 N) and
            15 N for the gripper (its pads slide freely; 4 N let them lift the hand).
        attempts_per_object: grasps tried on one object before giving up on it.
        max_attempts: attempts in one clearing run, at most.
        speed: fraction of the joint velocity / acceleration limits for transfers.
        max_tilt: largest angle of a grasp's approach from straight down [rad].
        side_grasp_height: objects taller than this [m] may also be grasped from the side.
        ik_checks: candidates checked with IK per attempt, at most.
    """

    finger_force: float = 8.0
    gripper_force: float = 20.0
    approach_speed: float = 0.3
    poke_speed: float = 0.04
    lift_height: float = 0.15
    lift_speed: float = 0.5
    lower_speed: float = 0.5
    contact_threshold: float = 4.0
    flat_height: float = 0.03
    press_force: float | None = None
    attempts_per_object: int = 3
    max_attempts: int = 30
    speed: float = 1.0
    max_tilt: float = np.radians(35.0)
    side_grasp_height: float = 0.12
    ik_checks: int = 40

    def __post_init__(self) -> None:
        for name in ("finger_force", "gripper_force", "approach_speed", "poke_speed", "lift_height", "lift_speed",
                     "lower_speed", "contact_threshold",
                     "flat_height", "speed", "max_tilt", "side_grasp_height"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise ConfigError(f"pick.{name}: got {v!r}; expected a number > 0")
        if self.press_force is not None and not (np.isfinite(self.press_force) and self.press_force > 0):
            raise ConfigError(f"pick.press_force: got {self.press_force!r}; expected a force > 0 N or None (per hand)")
        if self.speed > 1:
            raise ConfigError(f"pick.speed: got {self.speed}; expected a fraction in (0, 1] of the joint limits")
        for name in ("attempts_per_object", "max_attempts", "ik_checks"):
            v = getattr(self, name)
            if v < 1:
                raise ConfigError(f"pick.{name}: got {v!r}; expected an integer >= 1")

    def to_dict(self) -> dict:
        """The settings as plain values (the bench record's ``config.pick``)."""
        return {f.name: (float(v) if isinstance(v, float) else v)
                for f in fields(self) for v in [getattr(self, f.name)]}

    @classmethod
    def load(cls, path) -> PickConfig:
        """Settings from a YAML mapping of field names (unknown keys, wrong types and
        out-of-range values name the key, the value and what is allowed)."""
        from autograsp.config import from_dict, load_yaml

        data = load_yaml(path)
        try:
            return from_dict(cls, {} if data is None else data, "pick")
        except ConfigError as err:
            raise type(err)(f"{path}: {err}") from None


@dataclass
class GraspPlan:
    target: ObjectEstimate
    grasp: Grasp
    flat: bool
    q_pre: np.ndarray
    q_grasp: np.ndarray
    X_pre: Pose
    candidates: int = 0
    collision_free: int = 0
    ik_checked: int = 0


@dataclass
class Attempt:
    """One attempt's record (a line of the trial log)."""

    index: int
    target: dict
    success: bool = False
    reason: str = ""
    grasp: dict = field(default_factory=dict)
    timings: dict = field(default_factory=dict)
    detector: dict = field(default_factory=dict)
    t_start: float = 0.0
    t_end: float = 0.0

    def to_json(self) -> dict:
        return {"attempt": self.index, "success": self.success, "reason": self.reason, "target": self.target,
                "grasp": self.grasp, "timings": {k: round(v, 4) for k, v in self.timings.items()},
                "detector": self.detector, "sim_t_start": round(self.t_start, 3), "sim_t_end": round(self.t_end, 3)}


def _mass_centre(obj: ObjectEstimate) -> np.ndarray:
    """Where the object's mass is, from what the camera saw: the seen points weighted by
    their height above the object's base (seen from above, each stands for a column of
    its height). A screwdriver's is 4-5 cm from its box's centre, towards the handle;
    pinched at the box's centre, on the shaft, it turned out of the fingertips."""
    P = np.asarray(obj.points, dtype=float)
    if len(P) < 10:
        return obj.pose.pos
    up = obj.pose.rotation[:, 2]
    h = (P - obj.pose.pos) @ up + obj.extents[2] / 2
    w = np.clip(h, 0.0, None)
    if w.sum() <= 0:
        return obj.pose.pos
    c = (w @ P) / w.sum()
    return c - ((c - obj.pose.pos) @ up) * up  # at the box centre's height


def _densify(path: np.ndarray, step_rad: float) -> np.ndarray:
    """The same piecewise-linear joint path with waypoints at most ``step_rad`` apart."""
    out = [path[0]]
    for a, b in zip(path[:-1], path[1:]):
        n = max(1, int(np.ceil(float(np.max(np.abs(b - a))) / step_rad)))
        out += [a + (b - a) * (k / n) for k in range(1, n + 1)]
    return np.array(out)


def _preshape(g: Grasp, hand: HandConfig) -> str:
    """The hand's preshape for a grasp (``robots.hands.PRESHAPES``)."""
    if g.info.get("span"):
        return "span"
    if g.info.get("pinch"):
        return "pinch_narrow" if g.width <= hand.pinch_narrow_width else "pinch"
    return "open"


def _describe(obj: ObjectEstimate) -> dict:
    return {"shape": obj.shape, "position": np.round(obj.pose.pos, 4).tolist(),
            "extents": np.round(obj.extents, 4).tolist(),
            "params": {k: np.round(np.asarray(v, dtype=float), 4).tolist() for k, v in obj.params.items()}}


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
            "released" (the verdict after backing off).
    """

    def __init__(self, robot, config: PickConfig | None = None, rng: np.random.Generator | None = None,
                 on_step=None, observer=None, camera: str = "head") -> None:
        self.io = robot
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
        # The preshape opens 1 cm beyond the object; the parallel gripper's 8 cm would
        # then leave out every object over 7 cm, so it takes 4 mm (perception is good to
        # about 1 mm).
        self.grasp_planner = ParametricPlanner(self.hand_spec, clearance=0.004 if self.hand_spec.kind == "parallel" else 0.01)
        self.hand_spheres = HandSpheres.open_hand(world)
        self._preshape_spheres = {"open": self.hand_spheres}
        # Plans against the furniture (the cell holds no objects) and the perceived
        # obstacle field (set per look).
        self.planner = MotionPlanner(world)
        self._posture_qadr = hand_posture_qadr(world.model, world.robot)
        self._furniture = self.planner.checker
        self.home = np.array(world.robot.home)
        self.attempts: list[Attempt] = []
        self.label = ""
        self.last_view: ParseResult | None = None
        self.on_attempt = None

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

    def perceive(self) -> tuple[list[ObjectEstimate], ParseResult, float]:
        """Objects on the table (the bin's contents and unexplained fragments left out),
        the nearest cluster of touching parts first, and in a cluster the part with the
        largest footprint (a hammer seen as head and handle: the handle, across the
        hammer's middle; the head alone is held 15 cm off its centre of mass and turns
        out of the grip)."""
        t0 = time.perf_counter()
        result, _ = self.perceiver.look()
        ms = 1000 * (time.perf_counter() - t0)
        self.last_view = result
        base = self.planner.chain.base_p
        objs = [o for o in result.objects if not self._in_bin(o)
                and (o.shape != "unknown" or float(np.max(o.extents)) > 0.02)]
        dist: dict[int, float] = {}
        for o in objs:
            d = float(np.linalg.norm(o.pose.pos[:2] - base[:2]))
            dist[o.group] = min(dist.get(o.group, d), d)
        objs.sort(key=lambda o: (float(np.linalg.norm(o.pose.pos[:2] - base[:2])) if o.group < 0 else dist[o.group],
                                 o.group, -float(o.extents[0] * o.extents[1])))
        return objs, result, ms

    def _view(self) -> ParseResult:
        """The last view parsed (an attempt always starts with one)."""
        if self.last_view is None:
            raise RuntimeError("PickPlace: no view yet (perceive() first)")
        return self.last_view

    # --- grasp planning ------------------------------------------------------------------
    def _candidates(self, obj: ObjectEstimate, table_z: float) -> tuple[list[Grasp], bool]:
        c = self.cfg
        return candidates(self.grasp_planner, obj, table_z, c.max_tilt, c.side_grasp_height, c.flat_height)

    def _score(self, g: Grasp, mass_centre: np.ndarray, q_now_yaw: np.ndarray) -> float:
        vertical = -g.approach[2]
        centre = g.info.get("centre_W", g.X_WG.pos)  # where the fingers close (a pinch: off the tcp)
        centred = 1.0 - min(1.0, float(np.linalg.norm(centre[:2] - mass_centre[:2])) / CENTRE_SCALE)
        narrow = 1.0 - g.width / self.hand_spec.max_opening
        # Prefer the wrist's x axis pointing away from the robot (joint 7 mid-range).
        yaw = float(g.X_WG.rotation[:, 0] @ q_now_yaw)
        fallback = 0.2 if g.info.get("fallback") else 0.0  # taken when the others collide
        return 0.4 * vertical**4 + 0.25 * centred + 0.2 * narrow + 0.15 * yaw - fallback

    def plan_grasp(self, obj: ObjectEstimate, view: ParseResult, skip: list[Pose]) -> tuple[GraspPlan | None, str, float]:
        """The best grasp on ``obj`` that is collision-free and reachable; skips grasps near
        the ones in ``skip`` (tried and failed)."""
        t0 = time.perf_counter()
        table_z = view.table_z
        grasps, flat = self._candidates(obj, table_z)
        n_cand = len(grasps)
        if not grasps:
            return None, "no_grasp: the object is too big for the hand from above", 1000 * (time.perf_counter() - t0)
        k = next(i for i, o in enumerate(view.objects) if o is obj)
        # Other objects as obstacles; the table is touched on purpose (force control). At
        # 1 cm round the target: at the planner's 2 cm a brick 3 cm from the bin's wall has
        # no collision-free grasp (every finger "in" the wall).
        sdf = self._field(view, exclude=(k,), table=False, around=obj.pose.pos)
        free = []
        for key in sorted({_preshape(g, self.hand) for g in grasps}):
            some = [g for g in grasps if _preshape(g, self.hand) == key]
            free += collision_free(some, self._spheres(some[0]), sdf, margin=0.0)
        n_free = len(free)
        if not free:  # in clutter: the least-colliding ones
            free = sorted(grasps, key=lambda g: -self._spheres(g).clearance(g.X_WG, sdf))[:8]
        if skip:
            far = [g for g in free if all(np.linalg.norm(g.X_WG.pos - s.pos) > 0.01
                                          or abs(g.X_WG.rotation[:, 1] @ s.rotation[:, 1]) < 0.9 for s in skip)]
            free = far or free
        base = self.planner.chain.base_p
        away = np.array([*(obj.pose.pos[:2] - base[:2]), 0.0])
        away /= max(np.linalg.norm(away), 1e-9)
        mass_centre = _mass_centre(obj)
        free.sort(key=lambda g: -self._score(g, mass_centre, away))
        ik, rng = self.robot.ik, self.rng
        checked = 0
        # Why each checked grasp was given up, for the reason of an empty result.
        lost = {"no IK solution for the pre-grasp": 0, "no straight lift": 0,
                "the arm in the furniture at the pre-grasp": 0, "no straight approach in joint space": 0}
        keys = list(lost)
        for g in free[: self.cfg.ik_checks]:
            checked += 1
            # Pre-grasps are checked with the hand open as it will be there, whatever posture
            # the checker's fingers were last given.
            self._furniture.data.qpos[self._posture_qadr] = self._spheres(g).open_q
            X_pre = g.pregrasp()
            # (Seed 001's optimal IK here, best manipulability and clearance, put the arm in
            # poses that rang longer after the transfer: the 5 g bricks fell below the
            # wrist's resolution, 2/5 against 5/5. The first solution from a fixed seed.)
            r_pre = ik.solve(X_pre, READY_Q, rng, restarts=6)
            if not r_pre.success:
                lost[keys[0]] += 1
                continue
            if self._furniture.in_collision(r_pre.q):
                lost[keys[2]] += 1
                continue
            # The approach must be a continuous straight line in joint space too; the grasp
            # configuration is where that line ends (solved on its own from the pre-grasp,
            # IK near a folded arm's limits lands on another branch, a false "no").
            line = cartesian_path(ik, r_pre.q, g.X_WG, step_m=0.01)
            if not line.success:
                lost[keys[3]] += 1
                continue
            q_g = line.path[-1]
            # The lift is a straight line too (from a folded arm near the robot, one yaw's
            # jumps branches 4 cm up and another's does not).
            up = cartesian_path(ik, q_g, Pose(g.X_WG.pos + [0, 0, self.cfg.lift_height], g.X_WG.quat), step_m=0.01)
            if not up.success:
                lost[keys[1]] += 1
                continue
            plan = GraspPlan(obj, g, flat or bool(g.info.get("span")), r_pre.q, q_g, X_pre, n_cand, n_free, checked)
            return plan, "", 1000 * (time.perf_counter() - t0)
        why = ", ".join(f"{k} ({v})" for k, v in lost.items() if v)
        return None, (f"unreachable: none of {checked} collision-checked grasps (of {n_cand}) can be executed: {why}"), \
            1000 * (time.perf_counter() - t0)

    def _spheres(self, g: Grasp) -> HandSpheres:
        """The open hand's spheres for grasp ``g``, in its preshape (built when first needed)."""
        key = _preshape(g, self.hand)
        if key not in self._preshape_spheres:
            self._preshape_spheres[key] = HandSpheres.open_hand(self.io.cell, preshape=key)
        return self._preshape_spheres[key]

    def _field(self, view: ParseResult, exclude: tuple[int, ...] = (), table: bool = True,
               around: np.ndarray | None = None):
        """The obstacle field of a view: bounded to the arm's reach over the table at 2 cm,
        or, ``around`` a point, 25 cm round it at 1 cm (the hand's reach from a grasp)."""
        base = self.planner.chain.base_p
        z = view.table_z if view.plane is not None else base[2]
        v = ParseResult(view.plane if table else None, view.objects, view.obstacles)
        if around is not None:
            lo = (around[0] - 0.25, around[1] - 0.25, z - 0.06)
            hi = (around[0] + 0.25, around[1] + 0.25, z + 0.4)
            return obstacle_field(v, exclude=exclude, lo=lo, hi=hi, resolution=0.01)
        lo = (base[0] - 0.2, base[1] - 0.9, z - 0.06)
        hi = (base[0] + 1.0, base[1] + 0.9, z + 0.7)
        return obstacle_field(v, exclude=exclude, lo=lo, hi=hi)

    def _plan_with(self, sdf) -> None:
        """Plan transfers against the furniture (exact) and ``sdf`` (what was seen)."""
        p = self.planner
        chk = FieldChecker(self._furniture, p.chain, p.spheres, sdf, margin=0.0)
        p.sdf = p.stomp.sdf = sdf
        p.checker = p.stomp.checker = chk
        p.rrt.checker = chk

    # --- execution -----------------------------------------------------------------------
    def _goto(self, q_goal: np.ndarray, guard=None, hand_q: np.ndarray | None = None) -> Outcome:
        # The checker's fingers where the hand's are (or will be: open for the pre-grasp);
        # its model's reference posture is closed, and an open gripper pad clipped the table.
        self._furniture.data.qpos[self._posture_qadr] = self.io.hand_posture() if hand_q is None else hand_q
        plan = self.planner.plan(self.robot.q(), q_goal, method="auto", timeout=1.5)
        if not plan.success and plan.reason.startswith(("start in collision", "goal in collision")) \
                and "seen obstacle" in plan.reason:
            # An end inside a voxel of what the hand touches there (the target it leaves, the
            # bin's rim it reaches over at 2 cm resolution): plan against the furniture
            # alone, whose exact geometry the checker knows.
            p = self.planner
            p.checker = p.stomp.checker = p.rrt.checker = self._furniture
            plan = self.planner.plan(self.robot.q(), q_goal, method="auto", timeout=1.5)
        if not plan.success:
            return Outcome.fail(f"no_path: {plan.reason}", planning_ms=plan.planning_ms)
        traj = self.planner.timed(plan.path, speed=self.cfg.speed)
        hit = self.planner.check_trajectory(traj)
        if hit:
            # The spline cut a corner between checked waypoints (into the bin's wall, past
            # a near-base posture): through a dense copy of the path it keeps to it.
            traj = self.planner.timed(_densify(plan.path, 0.05), speed=self.cfg.speed)
            hit = self.planner.check_trajectory(traj)
            if hit:
                return Outcome.fail(f"no_path: the timed trajectory collides ({hit})", planning_ms=plan.planning_ms)
        out = follow(self.robot, traj, guard=guard)
        return Outcome(out.success, out.reason, dict(out.telemetry, planning_ms=plan.planning_ms))

    def _to_pregrasp(self, gp: GraspPlan, view: ParseResult) -> Outcome:
        """Transfer around everything seen, the target included; if the pre-grasp itself is
        too close to the target's voxels for that, around the others only."""
        self._plan_with(self._field(view))
        open_q = self._spheres(gp.grasp).open_q
        out = self._goto(gp.q_pre, hand_q=open_q)
        if out.is_(Failure.NO_PATH) and out.reason.startswith("no_path: goal"):
            k = next(i for i, o in enumerate(view.objects) if o is gp.target)
            self._plan_with(self._field(view, exclude=(k,)))
            out = self._goto(gp.q_pre, hand_q=open_q)
        return out

    def _preshape(self, gp: GraspPlan) -> Outcome:
        """Open the hand (for a pinch, turn the side fingers to face each other); the
        fingers move while the arm goes to the pre-grasp."""
        key = _preshape(gp.grasp, self.hand)
        self.robot.hand.open(pinch=key.startswith("pinch"), span=key == "span", narrow=key == "pinch_narrow")
        return Outcome.ok()

    def _approach(self, gp: GraspPlan) -> Outcome:
        r = self.robot
        # The hand is free at the pre-grasp. After the transfer the free approach reads at
        # most 0.7 N off this zero (10 kinds; the touch threshold is 4 N) whether it settles
        # 0.1 s and averages 0.05 s or 0.04 and 0.03.
        r.tare(settle=0.04, average=0.03)
        touch = ContactDetector(r, self.cfg.contact_threshold)
        if gp.flat:
            # Quickly to 2 cm short of the grasp, then poke slowly along the approach until
            # the fingers touch the table (or the object): a fast touch bounces off.
            X = gp.grasp.X_WG
            near = Pose(X.pos - 0.02 * gp.grasp.approach, X.quat)
            out = move_straight(r, near, speed=self.cfg.approach_speed, guard=touch)
            if not out.success and not out.is_(Failure.CONTACT, Failure.TIMED_OUT):
                return out
            if not out.is_(Failure.CONTACT):
                # (Stopped a little short, "timed_out", is held against something too: poke on.)
                out = poke(r, gp.grasp.approach, 0.05, speed=self.cfg.poke_speed, threshold=self.cfg.contact_threshold,
                           tare=False)
                if not out.success:
                    return out
            back = PINCH_LIFT if gp.grasp.info.get("pinch") else SPAN_LIFT if gp.grasp.info.get("span") else 0.0
            if back:
                # Back off so that the fingertips sweep just over the table instead of
                # dragging on it. Pinching, they dip 1 mm, then rise as they close (dragged,
                # the distal phalanges curl and flick the object up); spanning, bent back,
                # they sink 1 cm as they close the first 1 cm (dragged, they stall on the
                # table short of the object).
                up = r.tcp()
                move_straight(r, Pose(up.pos - back * gp.grasp.approach, up.quat), speed=0.05)
            return Outcome.ok(touched=True, **out.telemetry)
        out = move_straight(r, gp.grasp.X_WG, speed=self.cfg.approach_speed, guard=touch)
        if out.is_(Failure.CONTACT, Failure.TIMED_OUT):
            # Touched the object (or the table) early, or held a little short against it:
            # grasp from here, as seed 001 does.
            return Outcome.ok(touched=str(out.failure), **out.telemetry)
        return out

    def _close(self, gp: GraspPlan) -> Outcome:
        force = self.cfg.finger_force if self.hand_spec.kind == "three_finger" else self.cfg.gripper_force
        press = self.cfg.press_force or (2.0 if self.hand_spec.kind == "three_finger" else 15.0)
        press = press if gp.flat and not (gp.grasp.info.get("pinch") or gp.grasp.info.get("span")) else 0.0
        if _preshape(gp.grasp, self.hand) == "pinch_narrow":
            force = min(force, PINCH_NARROW_FORCE)
        out = force_grasp(self.robot, force, press=press, pinch=bool(gp.grasp.info.get("pinch")))
        if out.is_(Failure.TIMED_OUT, Failure.EMPTY):
            # Still creeping round the object, or closed as far as on nothing (which a thin
            # handle allows too): the lift and the wrist's weight decide.
            return Outcome.ok(closed=str(out.failure), **out.telemetry)
        return out

    def _lift_and_check(self, gp: GraspPlan, held: dict) -> Outcome:
        out = lift(self.robot, self.cfg.lift_height, speed=self.cfg.lift_speed)
        if not out.success and out.telemetry.get("moved_m", 0.0) < 0.01:
            # Never left the table: nothing to judge.
            return Outcome.fail(f"no_lift: {out.reason}", **out.telemetry)
        # Expected to weigh less than the wrist can tell: as much as its box of water.
        light = float(np.prod(gp.target.extents)) * 1000.0 < LIGHT_MASS
        chk = object_in_hand(self.robot, light=light)
        peak = out.telemetry.get("peak_mass_kg", 0.0)
        verdict, why = chk.held, chk.reason
        # Pulled hard, then lost: too heavy to hold. (A light object lifted briskly also
        # peaks at several times its weight, so a clear weight left in the hand is held.)
        if peak > 0.2 and chk.mass_kg < min(0.3 * peak, THIN_MASS):
            verdict = False
            why = (f"too_heavy: the wrist carried up to {peak:.2f} kg while lifting, then the object slipped "
                   f"out of a {self._grip_n():.0f} N grip")
        held.update(closure=round(chk.closure, 3), mass_kg=round(chk.mass_kg, 4), held=verdict, light=light)
        self.observer("lifted", dict(held=verdict, mass_kg=chk.mass_kg))
        if not verdict:
            return Outcome.fail(why, **out.telemetry)
        if not out.success:
            return Outcome.fail(out.reason, **out.telemetry)
        return Outcome.ok(**out.telemetry)

    def _grip_n(self) -> float:
        """The closing force of the grasp [N] (the three-finger thumb's)."""
        return self.cfg.gripper_force if self.hand_spec.kind == "parallel" else 1.5 * self.cfg.finger_force

    def _hang(self, gp: GraspPlan) -> float:
        """How far the held object reaches below the tcp [m]: as far as the grasp was above
        the table it stood on."""
        return float(gp.grasp.X_WG.pos[2] - self._view().table_z)

    def _drop_q(self, gp: GraspPlan) -> np.ndarray | None:
        """A configuration above the bin that puts the held object's centre over a drop
        spot, its long axis along the bin's longer side, high enough that what hangs below
        the hand clears the rim."""
        b = self.scene.bin
        if b is None:
            return None
        top = self.scene.table.top_z + b.size[2]
        obj, X_WG = gp.target, gp.grasp.X_WG
        R_now = self.robot.tcp().rotation
        # Where the object is in the hand (from the estimate and the grasp it was taken by).
        c_G = X_WG.rotation.T @ (obj.pose.pos - X_WG.pos)
        ext = np.asarray(obj.extents, dtype=float)
        a_G = X_WG.rotation.T @ obj.pose.rotation[:, int(np.argmax(ext[:2]))]
        size = np.array(b.size[:2]) - 2 * b.wall
        long_side = np.eye(3)[int(np.argmax(size))]
        # Small objects take turns over the bin's quarters (they spread out instead of
        # stacking); long ones go to the middle.
        k = sum(a.success for a in self.attempts)
        # The open hand, lowered in, stays off the walls (a gripper opened against one
        # wedged a finger 4 mm into it).
        room = np.maximum(size / 2 - (self.hand_spec.max_opening / 2 + 0.035), 0.0)
        spread = np.array([(1, 1), (-1, -1), (1, -1), (-1, 1)][k % 4]) * np.minimum(
            np.maximum(size / 4 - ext.max() / 2, 0.0), room)
        spot = np.array(b.center) + spread
        z = top + max(0.12, self._hang(gp) + 0.05)

        def rz(yaw):
            c, s = np.cos(yaw), np.sin(yaw)
            return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])

        yaws = np.radians(np.arange(0, 360, 45))
        yaws = np.where(yaws > np.pi, yaws - 2 * np.pi, yaws)
        # Long axis along the bin's longer side first, then the least wrist turn.
        order = sorted(yaws, key=lambda y: (-round(abs((rz(y) @ R_now @ a_G) @ long_side), 1), abs(y)))
        q0 = self.robot.q()
        for yaw in order:
            R = rz(yaw) @ R_now
            xy = spot - (R @ c_G)[:2]
            r = self.robot.ik.solve(Pose.from_pos_mat(np.array([xy[0], xy[1], z]), R), q0, self.rng, restarts=6)
            if r.success and not self._furniture.in_collision(r.q):
                return r.q
        return None

    def _carry_and_place(self, gp: GraspPlan, held: dict) -> Outcome:
        r = self.robot
        q_drop = self._drop_q(gp)
        if q_drop is None:
            return Outcome.fail("no_place: no pose above the bin reaches it" if self.scene.bin is not None
                                else "no_bin: the scene has no bin to place into", final=True)
        # Around everything seen except the object now in the hand.
        view = self._view()
        k = next(i for i, o in enumerate(view.objects) if o is gp.target)
        self._plan_with(self._field(view, exclude=(k,)))
        out = self._goto(q_drop, guard=SlipMonitor(r))
        if not out.success:
            return out
        ok, why, loaded = still_held(r, held["mass_kg"], light=held["light"])
        if not ok:
            return Outcome.fail(why, **out.telemetry)
        mass = held["mass_kg"]
        if mass < DRIFT_MASS:
            loaded = None  # lighter than the wrist's drift over the release: not weighed
        # (Lowered, the object may rest on the bin's floor: the reading before lowering is
        # the loaded one.)
        self._lower(gp)
        place(r, on_open=lambda: self.observer("opened", {}))
        # Judged with the hand free in the air again: an object caught on a finger comes
        # up with it. Straight up out of the bin, brushing its wall if a finger opened
        # against it (a gripper lowered by a wall read 26 N of friction and stopped there).
        retreat(r, 0.1, direction=np.array([0.0, 0.0, 1.0]), collision_force=60.0)
        ok, why = place_success(r, mass, loaded)
        held["released"] = ok
        held["release_weighed"] = loaded is not None
        self.observer("released", dict(released=ok))
        if not ok:
            return Outcome.fail(why, **out.telemetry)
        return Outcome.ok(**out.telemetry)

    def _lower(self, gp: GraspPlan) -> Outcome:
        """Lower the object into the bin until it nearly touches the floor (the object
        hangs as far below the tcp as the grasp was above the table) or touches anything
        first, so that it is set down rather than dropped and bounces out."""
        r = self.robot
        table_z = self._view().table_z
        hang = self._hang(gp)
        X = r.tcp()
        z = table_z + hang + 0.03
        if X.pos[2] - z < 0.01:
            return Outcome.ok()
        w0 = r.wrench()[:3].copy()

        def touched(sim) -> str:
            f = float(np.linalg.norm(r.wrench()[:3] - w0))
            return f"contact: {f:.1f} N" if f > self.cfg.contact_threshold else ""

        return move_straight(r, Pose(np.array([X.pos[0], X.pos[1], z]), X.quat), speed=self.cfg.lower_speed, guard=touched)

    def _recover(self) -> None:
        """After a failure: let go, back up, return to the looking pose."""
        r = self.robot
        open_fingers(r, timeout=0.8, wide=True)
        if r.tcp().pos[2] < self.scene.table.top_z + 0.25:
            retreat(r, 0.08, direction=np.array([0.0, 0.0, 1.0]))
        self.go_home()

    def go_home(self) -> Outcome:
        if np.max(np.abs(self.io.arm_q() - self.home)) < 0.02:
            return Outcome.ok()
        out = self._goto(self.home)
        if not out.success:  # the way home is blocked in the model: go straight, slowly
            from autograsp.control.trajectory import JointTrajectory

            traj = JointTrajectory.through(np.array([self.robot.q(), self.home]), max_vel=0.5)
            out = follow(self.robot, traj, collision_force=60.0)
        return out

    def attempt(self, obj: ObjectEstimate, view: ParseResult, perception_ms: float, skip: list[Pose]) -> Attempt:
        """One grasp attempt on ``obj``: plan, grasp, lift, verify, carry, place, verify."""
        rec = Attempt(len(self.attempts), _describe(obj), t_start=self.io.t)
        rec.timings["perception_ms"] = perception_ms
        self.attempts.append(rec)
        gp, why, ms = self.plan_grasp(obj, view, skip)
        rec.timings["grasp_planning_ms"] = ms
        if gp is None:
            rec.reason, rec.t_end = why, self.io.t
            self._report(rec)
            return rec
        g = gp.grasp
        recipe = "span" if g.info.get("span") else "pinch" if g.info.get("pinch") else "flat" if gp.flat else "regular"
        rec.grasp = {"provenance": g.provenance, "recipe": recipe,
                     "position": np.round(g.X_WG.pos, 4).tolist(), "quat": np.round(g.X_WG.quat, 4).tolist(),
                     "width": round(g.width, 4), "candidates": gp.candidates, "collision_free": gp.collision_free,
                     "ik_checked": gp.ik_checked}
        skip.append(g.X_WG)
        self.label = f"attempt {rec.index + 1}"
        held: dict = {}
        t_exec = self.io.t
        wall = time.perf_counter()
        steps = Sequence(
            ("open", lambda: self._preshape(gp)),
            ("to_pregrasp", lambda: self._to_pregrasp(gp, view)),
            ("approach", lambda: self._approach(gp)),
            ("close", lambda: self._close(gp)),
            ("lift", lambda: self._lift_and_check(gp, held)),
            ("carry_and_place", lambda: self._carry_and_place(gp, held)),
        )
        out = steps()
        rec.timings["motion_planning_ms"] = sum(v for k, v in out.telemetry.items() if k.endswith("planning_ms"))
        rec.timings["execution_sim_s"] = self.io.t - t_exec
        rec.timings["execution_wall_s"] = time.perf_counter() - wall
        rec.detector = held
        rec.success, rec.reason = out.success, out.reason
        if not out.success:
            rec.detector["failed_step"] = out.telemetry.get("failed_step", "")
        rec.t_end = self.io.t
        self.label = ""
        self._report(rec)
        return rec

    def _report(self, rec: Attempt) -> None:
        if self.on_attempt is not None:
            self.on_attempt(rec)

    # --- behaviours ----------------------------------------------------------------------
    def pick_one(self, objs: list[ObjectEstimate], view: ParseResult, perception_ms: float) -> Outcome:
        """Pick the first object (retrying with the next grasp, re-perceiving between)."""
        state: dict[str, Any] = {"objs": objs, "view": view, "ms": perception_ms, "target": objs[0].pose.pos.copy()}
        skip: list[Pose] = []

        def step(k: int) -> Outcome:
            if len(self.attempts) >= self.cfg.max_attempts:
                return Outcome.fail(f"attempt_limit: {self.cfg.max_attempts} attempts used", final=True)
            objs = state["objs"]
            if not objs:
                return Outcome.fail("gone: the object is no longer seen on the table", final=True)
            # The same object again: the estimate nearest where it was.
            obj = min(objs, key=lambda o: float(np.linalg.norm(o.pose.pos - state["target"])))
            if np.linalg.norm(obj.pose.pos[:2] - state["target"][:2]) > 0.15:
                return Outcome.fail("gone: the object is no longer seen where it was", final=True)
            state["target"] = obj.pose.pos.copy()
            rec = self.attempt(obj, state["view"], state["ms"], skip)
            if rec.success:
                return Outcome.ok(attempt=rec.index)
            # No grasp planned on an unchanged view: trying again would plan the same; the
            # caller takes another object first.
            planned = bool(rec.grasp)
            return Outcome.fail(rec.reason, planned=planned,
                                final=not planned or Failure.of(rec.reason) in (Failure.NO_BIN, Failure.NO_PLACE))

        def between(out: Outcome) -> None:
            self._recover()
            state["objs"], state["view"], state["ms"] = self.perceive()

        out = Retry(step, self.cfg.attempts_per_object, between)()
        # Where the object was last seen: a failed grasp may have pushed it along.
        return Outcome(out.success, out.reason, dict(out.telemetry, last_seen=state["target"]))

    def clear(self, max_objects: int | None = None, on_attempt=None) -> list[Attempt]:
        """Pick every object seen on the table into the bin, one by one, looking again after
        each; an object that defeats ``attempts_per_object`` grasps is left.
        ``on_attempt(attempt)`` is called as each attempt ends."""
        self.on_attempt = on_attempt
        self.go_home()
        given_up: list[np.ndarray] = []
        deferred: list[np.ndarray] = []  # no grasp planned on them since the scene last changed

        def near(o, places, radius: float = 0.06) -> bool:
            return any(np.linalg.norm(o.pose.pos[:2] - p[:2]) < radius for p in places)

        picked = 0
        while len(self.attempts) < self.cfg.max_attempts:
            objs, view, ms = self.perceive()
            if view.plane is None:
                rec = Attempt(len(self.attempts), {}, reason=f"perception: {view.reason or 'no table plane found'}",
                              t_start=self.io.t, t_end=self.io.t)
                rec.timings["perception_ms"] = ms
                self.attempts.append(rec)
                self._report(rec)
                break
            objs = [o for o in objs if not near(o, given_up)]
            if not objs or (max_objects is not None and picked >= max_objects):
                break
            fresh = [o for o in objs if not near(o, deferred)]
            if not fresh:  # every object left defeated the planner in this same scene
                break
            order = fresh + [o for o in objs if near(o, deferred)]
            out = self.pick_one(order, view, ms)
            if out.success:
                picked += 1
                deferred.clear()  # the scene changed: worth planning on those again
            elif not out.telemetry.get("planned", True):
                deferred.append(order[0].pose.pos.copy())
            else:
                given_up.append(out.telemetry.get("last_seen", order[0].pose.pos).copy())
                if out.is_(Failure.NO_BIN, Failure.NO_PLACE):
                    self._recover()
                    break
            self._recover() if not out.success else self.go_home()
        self.robot.hold()
        return self.attempts
