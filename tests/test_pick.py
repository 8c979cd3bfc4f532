"""Primitives, detectors, the state-machine toolkit and the autonomous pick-and-place."""

from __future__ import annotations

import json
import subprocess
import sys
from contextlib import contextmanager

import numpy as np
import pytest

from autograsp.behaviors.detectors import object_in_hand
from autograsp.behaviors.fsm import Fallback, Retry, Sequence
from autograsp.control.trajectory import JointTrajectory
from autograsp.outcome import Failure, Outcome
from autograsp.primitives import Robot, follow, force_grasp, lift, poke
from autograsp.sim.robot import SimRobot
from autograsp.sim.settle import settle
from autograsp.sim.simulator import Simulator
from autograsp.spatial import Pose
from autograsp.world.build import build_world
from autograsp.world.objects import ObjectSpec, PlacementHint
from autograsp.world.scene import RobotSpec, SceneSpec, SensorSpec, WallSpec
from conftest import no_ground_truth

DOWN = np.array([[1.0, 0, 0], [0, -1.0, 0], [0, 0, -1.0]])


def _one_box(hand: str, x=0.55, y=0.1, sensors: str = "realistic"):
    scene = SceneSpec(objects=[ObjectSpec("box", name="b", place=PlacementHint(x=x, y=y, yaw=0.0))],
                      robot=RobotSpec(hand=hand), seed=3, sensors=SensorSpec(mode=sensors))
    sim = Simulator(build_world(scene))
    robot = Robot(SimRobot(sim))
    settle(sim, robot.joint)
    return sim, robot


def _picker(obj: ObjectSpec, hand: str, seed: int):
    """A settled one-object scene and its autonomous pick behaviour."""
    from autograsp.behaviors.pick_place import PickPlace

    sim = Simulator(build_world(SceneSpec(objects=[obj], robot=RobotSpec(hand=hand), seed=seed)))
    pp = PickPlace(SimRobot(sim), rng=np.random.default_rng(0))
    settle(sim, pp.robot.joint)
    return sim, pp


def _above(robot, sim, xyz):
    res = robot.ik.solve(Pose.from_pos_mat(np.asarray(xyz), DOWN), np.array([0.0, -0.3, 0, -2.2, 0, 1.9, 0.785]),
                         np.random.default_rng(0), restarts=20)
    assert res.success
    traj = JointTrajectory.through(np.array([sim.arm_q(), res.q]), max_vel=1.5)
    out = follow(robot, traj)
    assert out.success, out.reason


def test_a_straight_move_ends_on_its_target_and_stays_there():
    from autograsp.primitives.cartesian_motion import move_straight

    sim, robot = _one_box("parallel", x=0.55, y=-0.1)
    table = sim.world.scene.table.top_z
    _above(robot, sim, [0.45, 0.15, table + 0.12])
    X = robot.tcp()
    goal = Pose(X.pos + [0.0, 0.0, -0.03], X.quat)  # a fast 3 cm approach
    assert move_straight(robot, goal, speed=0.25).success
    errs = []
    for _ in range(4):  # held there: the spline's end acceleration no longer pushes it off
        robot.run(0.05)
        errs.append(float(np.linalg.norm(robot.tcp().pos - goal.pos)))
    assert max(errs) < 0.001, errs


def test_poke_stops_on_the_table_within_millimetres():
    sim, robot = _one_box("parallel", x=0.55, y=-0.1)
    table = sim.world.scene.table.top_z
    _above(robot, sim, [0.45, 0.15, table + 0.12])
    out = poke(robot, [0, 0, -1], 0.2, speed=0.05, threshold=3.0)
    assert out.success, out.reason
    # The pads' lower ends (22.5 mm below the tcp) touch the table: the tcp stops there.
    gap = robot.tcp().pos[2] - table - 0.0225
    assert -0.004 < gap < 0.004, gap
    assert out.telemetry["force_n"] > 3.0  # the impact peak (rigid contact) is larger
    # Without anything below, the same poke runs out of distance and says so.
    _above(robot, sim, [0.45, 0.15, table + 0.25])
    out = poke(robot, [0, 0, -1], 0.05, speed=0.05)
    assert not out.success and out.reason.startswith("no_contact")


def test_force_grasp_closes_with_the_set_force_and_detects_a_held_object():
    sim, robot = _one_box("three_finger")
    X = sim.object_pose("b")  # test setup only: where to put the hand
    _above(robot, sim, X.pos + [0, 0, 0.1])
    robot.tare()
    from autograsp.primitives import move_linear

    assert move_linear(robot, Pose.from_pos_mat(X.pos, DOWN), speed=0.1).success
    out = force_grasp(robot, 6.0)
    assert out.success, out.reason
    robot.run(0.8)  # the tactile trim's integral (3 /s) settles the forces
    touch = sim.finger_touch()
    # The thumb presses with its set force (1.5 x 6 N); statics then has the two fingers it
    # opposes share that force equally.
    assert abs(touch[2] - 9.0) < 0.15 * 9.0, touch
    assert abs(touch[0] - touch[1]) < 0.15 * touch[0], touch
    assert abs(touch[0] + touch[1] - touch[2]) < 0.2 * touch[2], touch
    cleared: list[float] = []  # the box's height each time the lift says it is off the table
    assert lift(robot, 0.1, on_clear=lambda: cleared.append(sim.object_pose("b").pos[2])).success
    assert len(cleared) == 1 and X.pos[2] + 0.015 < cleared[0] < X.pos[2] + 0.05, (cleared, X.pos[2])
    robot.run(0.2)
    chk = object_in_hand(robot)
    assert chk.held, chk.reason
    assert abs(chk.mass_kg - sim.world.objects[0].mass) < 0.01
    assert sim.object_pose("b").pos[2] > X.pos[2] + 0.08


@pytest.mark.parametrize("sensors", ["exact", "realistic"])
def test_object_in_hand_tells_an_empty_closed_hand(sensors):
    sim, robot = _one_box("parallel", sensors=sensors)
    table = sim.world.scene.table.top_z
    _above(robot, sim, [0.45, -0.2, table + 0.2])
    robot.tare()
    out = force_grasp(robot, 20.0)
    assert not out.success and out.reason.startswith("empty")
    chk = object_in_hand(robot)
    assert not chk.held and chk.reason.startswith("empty")
    if sensors == "exact":  # a noisy wrist drifts by several grams since its tare
        assert abs(chk.mass_kg) < 0.005


def test_state_machine_toolkit():
    log = []

    def step(name, ok):
        return name, lambda: (log.append(name), Outcome(ok, "" if ok else f"timed_out: {name}", {"x": 1}))[1]

    out = Sequence(step("a", True), step("b", False), step("c", True))()
    assert not out.success and out.reason == "timed_out: b" and out.telemetry["failed_step"] == "b"
    assert out.failure is Failure.TIMED_OUT
    assert log == ["a", "b"]
    out = Fallback(step("p", False), step("q", True))()
    assert out.success and out.telemetry["chosen"] == "q"
    out = Fallback(step("p", False), step("q", False))()
    assert not out.success and out.failure is Failure.TIMED_OUT and out.reason == "p: timed_out: p; q: timed_out: q"
    seen, recovered = [], []
    out = Retry(lambda k: (seen.append(k), Outcome(k == 2, "" if k == 2 else f"slipped: {k}"))[1], 5, recovered.append)()
    assert out.success and seen == [0, 1, 2] and len(recovered) == 2 and out.telemetry["attempts"] == 3
    out = Retry(lambda k: Outcome.fail(Failure.EMPTY, "the fingers closed on nothing"), 2)()
    assert not out.success and out.telemetry["attempts"] == 2 and out.reason.startswith("empty: the fingers")
    with pytest.raises(ValueError, match="does not start with a Failure"):
        Outcome.fail("it went wrong")


@pytest.fixture(scope="module")
def cleared():
    """One autonomous run on a fixed two-object scene, with ground-truth reads forbidden."""
    from autograsp.behaviors.pick_place import PickPlace

    scene = SceneSpec(objects=[ObjectSpec("box", name="box_a", place=PlacementHint(x=0.55, y=0.15, yaw=0.3)),
                               ObjectSpec("cylinder", name="cyl_a", place=PlacementHint(x=0.5, y=-0.05, yaw=0.0))],
                      robot=RobotSpec(hand="three_finger"), seed=11)
    sim = Simulator(build_world(scene))
    pp = PickPlace(SimRobot(sim), rng=np.random.default_rng(0))
    settle(sim, pp.robot.joint)

    with no_ground_truth(sim):
        attempts = pp.clear()
    yield sim, pp, attempts
    sim.close()


def test_autonomous_clear_puts_both_objects_in_the_bin(cleared):
    from autograsp.behaviors.oracle_pick import object_in_bin

    sim, pp, attempts = cleared
    assert all(object_in_bin(sim, n) for n in sim.object_names), [a.to_json() for a in attempts]
    ok = [a for a in attempts if a.success]
    assert len(ok) == 2
    for a in ok:
        rec = a.to_json()
        json.dumps(rec)
        assert rec["grasp"]["provenance"].startswith("parametric/")
        assert rec["timings"]["perception_ms"] > 0 and rec["timings"]["execution_sim_s"] > 1.0
        assert rec["detector"]["held"] and rec["detector"]["released"]


def test_retry_takes_the_next_grasp_after_an_injected_failure():
    from autograsp.behaviors import recipes

    sim, pp = _picker(ObjectSpec("box", name="b", place=PlacementHint(x=0.55, y=0.1, yaw=0.0)), "parallel", seed=5)
    real = recipes.force_grasp
    calls = []

    def flaky(robot, force, press=0.0, timeout=2.0, pinch=False):
        calls.append(1)
        if len(calls) == 1:  # the first close "misses"
            robot.hand.close_with_force(force, pinch=pinch)
            robot.run(0.3)
            return Outcome.fail("stuck: injected failure")
        return real(robot, force, press=press, timeout=timeout, pinch=pinch)

    recipes.force_grasp = flaky
    try:
        attempts = pp.clear()
    finally:
        recipes.force_grasp = real
    sim.close()
    assert attempts[0].reason == "stuck: injected failure"
    assert attempts[1].success, attempts[1].reason
    assert attempts[0].grasp["position"] != attempts[1].grasp["position"] or \
        attempts[0].grasp["quat"] != attempts[1].grasp["quat"]


def test_nothing_graspable_and_no_bin_end_with_reasons(tmp_path):
    from autograsp.behaviors.demo import run_demo

    empty = SceneSpec(objects=[], robot=RobotSpec(hand="parallel"), seed=1)
    res = run_demo(tmp_path / "empty", scene=empty, video=False)
    assert not res.summary["success"] and "nothing to pick" in res.summary["reason"]
    no_bin = SceneSpec(objects=[ObjectSpec("box", name="b", place=PlacementHint(x=0.55, y=0.1, yaw=0.0))], bin=None,
                       robot=RobotSpec(hand="parallel"), seed=2)
    res = run_demo(tmp_path / "nobin", scene=no_bin, video=False)
    s = res.summary
    assert not s["success"] and "no_bin" in s["reason"], s["reason"]
    lines = (tmp_path / "nobin" / "trials.jsonl").read_text().splitlines()
    assert json.loads(lines[-1])["reason"].startswith("no_bin")


def test_cli_pick_bad_input_is_one_line(tmp_path):
    r = subprocess.run([sys.executable, "-m", "autograsp.cli", "pick", "--scene", str(tmp_path / "missing.yaml"),
                        "--out", str(tmp_path / "o")], capture_output=True, text=True)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "Traceback" not in r.stderr
    r = subprocess.run([sys.executable, "-m", "autograsp.cli", "demo", "--perception", "psychic",
                        "--out", str(tmp_path / "o")], capture_output=True, text=True)
    assert r.returncode == 2 and "autonomous, oracle" in r.stderr
    assert not (tmp_path / "o").exists()


def test_an_object_too_heavy_for_the_grip_is_named():
    from autograsp.behaviors.pick_place import PickConfig, PickPlace

    heavy = SceneSpec(objects=[ObjectSpec("box", name="b", mass=8.0, place=PlacementHint(x=0.55, y=0.1, yaw=0.0))],
                      robot=RobotSpec(hand="parallel"), seed=4)
    sim = Simulator(build_world(heavy))
    pp = PickPlace(SimRobot(sim), PickConfig(attempts_per_object=1), np.random.default_rng(0))
    settle(sim, pp.robot.joint)
    attempts = pp.clear()
    sim.close()
    assert len(attempts) == 1 and attempts[0].reason.startswith("too_heavy"), attempts[0].reason


def test_bench_object_file_resolves_meshes_and_rejects_bad_input(tmp_path):
    from autograsp.bench.pick import _scene, load_objects
    from autograsp.errors import ConfigError

    (tmp_path / "meshes").mkdir()
    f = tmp_path / "objs.yaml"
    f.write_text("- {kind: box, size: [0.04, 0.05, 0.06]}\n- {kind: mesh, mesh_file: meshes/cup.obj, name: cup}\n")
    specs = load_objects(f)
    assert specs[0].kind == "box" and specs[1].mesh_file == str(tmp_path / "meshes" / "cup.obj")
    scene, label = _scene(1, 0, "parallel", specs)
    assert label == "cup" and scene.objects[0].name == "cup" and scene.robot.hand == "parallel"
    f.write_text("{kind: box}\n")
    with pytest.raises(ConfigError, match="expected a non-empty YAML list"):
        load_objects(f)
    f.write_text("- {kind: anvil}\n")
    with pytest.raises(ConfigError, match="object 0: .*unknown object kind 'anvil'"):
        load_objects(f)


def test_cartesian_force_primitive_presses_with_the_set_force():
    from autograsp.primitives import apply_force

    sim, robot = _one_box("parallel", x=0.55, y=-0.1)
    table = sim.world.scene.table.top_z
    _above(robot, sim, [0.45, 0.15, table + 0.06])
    robot.tare(settle=0.2, average=0.05)
    assert poke(robot, [0, 0, -1], 0.1, speed=0.04, tare=False).success
    out = apply_force(robot, "z", 8.0, 1.5)  # the tcp's z points down, into the table
    assert out.success
    assert abs(out.telemetry["force_n"] - 8.0) < 1.5, out.telemetry
    assert abs(sim.normal_force("table") - 8.0) < 2.0


def test_task_frame_and_gain_schedule_reach_the_next_cartesian_controller():
    from autograsp.control.cartesian import CartesianGains
    from autograsp.primitives import schedule_gains, set_task_frame

    sim, robot = _one_box("parallel")
    assert set_task_frame(robot, pos=(0.0, 0.0, 0.1)).success
    soft = CartesianGains(k_pp=(100.0,) * 3 + (5.0,) * 3)
    assert schedule_gains(robot, [(0.5, soft, 0.0)]).success
    cc = robot.cartesian()
    X = robot.tcp()
    assert np.allclose(cc.pose().pos, X.pos + X.rotation @ [0.0, 0.0, 0.1], atol=1e-9)
    assert cc.schedule.at(1.0, cc.gains)[1][0] == 100.0 and cc.schedule.at(0.0, cc.gains)[1][0] == 800.0
    assert schedule_gains(robot, None).success and robot.cartesian().schedule.steps == []


@contextmanager
def _picked(obj: ObjectSpec, hand: str, seed: int):
    """Clear a one-object scene with every ground-truth door raising (``no_ground_truth``),
    assert the object ended in the bin, and yield the pick behaviour and its successful
    attempts (the simulator closed after)."""
    from autograsp.behaviors.oracle_pick import object_in_bin

    sim, pp = _picker(obj, hand, seed)
    try:
        with no_ground_truth(sim):
            attempts = pp.clear()
        assert object_in_bin(sim, obj.name), [a.to_json() for a in attempts]
        yield pp, [a for a in attempts if a.success]
    finally:
        sim.close()


def test_a_small_brick_is_pinched_and_judged_by_the_finger_pads():
    # A 4 g brick: below the wrist's resolution, and narrow enough to slip between the
    # three-finger hand's side fingers when the thumb pushes it.
    brick = ObjectSpec("flat_brick", name="brick", place=PlacementHint(x=0.55, y=0.12, yaw=0.5))
    with _picked(brick, "three_finger", seed=4) as (pp, ok):
        assert ok and ok[0].grasp["provenance"].endswith("/pinch") and ok[0].detector["light"]
        # The same check on the empty hand, lifted: the pads say nothing is held.
        pp.robot.hand.open(pinch=True)
        pp.robot.run(0.5)
        force_grasp(pp.robot, 8.0, pinch=True)
        chk = object_in_hand(pp.robot, light=True)
        assert not chk.held and chk.reason.startswith(("empty", "no_touch")), chk.reason


@pytest.mark.parametrize("obj, seed", [
    # A 7 mm pin: from the narrow pinch, gently and pressing down (the fingertips rise as
    # they close and, left to rise, meet it above its middle: it squirts out).
    (ObjectSpec("capsule", name="pin", size=(0.0035, 0.06), mass=0.014,
                place=PlacementHint(x=0.45, y=0.1, yaw=0.3)), 2),
    # A 5 mm plate 2.7 cm across: from the wide pinch, gently (at 8 N the distal
    # phalanges curl and ride up over its edge).
    (ObjectSpec("box", name="plate", size=(0.074, 0.027, 0.005), mass=0.027,
                place=PlacementHint(x=0.55, y=0.1, yaw=-0.4)), 3),
])
def test_an_object_thinner_than_a_fingertip_pad_is_pinched_gently_first_time(obj, seed):
    with _picked(obj, "three_finger", seed=seed) as (pp, ok):
        assert len(pp.attempts) == 1 and ok and ok[0].grasp["recipe"] == "pinch", [a.to_json() for a in pp.attempts]
        assert ok[0].detector["held"] and ok[0].grasp["force_n"] == pp.cfg.pinch_narrow_force
        assert ok[0].grasp["press"] is (obj.name == "pin")


def test_a_coin_is_crept_on_by_its_rim_with_the_fingertips_level_over_the_table():
    # A 2 mm coin, 7 g: force-closed, the tendons curl the fingertips up over its rim. The
    # fingertips creep shut from the table in position and hold it by its rim.
    coin = ObjectSpec("coin", name="coin", place=PlacementHint(x=0.5, y=0.15, yaw=0.0))
    with _picked(coin, "three_finger", seed=1) as (pp, ok):
        assert len(pp.attempts) == 1 and ok and ok[0].grasp["recipe"] == "pinch", [a.to_json() for a in pp.attempts]
        assert ok[0].detector["held"] and ok[0].detector["light"]


def test_the_fingertip_pads_are_where_the_encoders_and_the_hands_kinematics_put_them():
    from autograsp.robots.hands import tip_pad_corners
    from autograsp.spatial import box_corners

    sim, robot = _one_box("three_finger")
    try:
        robot.hand.open(pinch=True)
        robot.run(1.0)
        robot.hand.creep(0.4, (0, 1))
        robot.run(0.5)
        X = robot.tcp()
        W = X.pos + tip_pad_corners(robot.hand.config, robot.io.hand_posture()) @ X.rotation.T
        m, d = sim.model, sim.data
        for k, f in enumerate(("f1", "f2", "f3")):
            g = m.geom(f"hand/{f}_tip_pad").id
            true = box_corners(d.geom_xpos[g], d.geom_xmat[g].reshape(3, 3), m.geom_size[g])
            # Within what the encoders' and the arm's calibration errors allow.
            assert np.max(np.linalg.norm(W[k] - true, axis=1)) < 0.003, f
        # The pads wrap the fingertips: a straight finger reaches furthest along the
        # approach with its pad (set down on the table, the pad touches it).
        robot.hand.open(narrow=True, pinch=True)
        robot.run(1.0)
        z = robot.tcp().rotation[:, 2]
        for f in ("f1", "f2"):
            cap = m.geom(f"hand/{f}_dist").id
            tip = d.geom_xpos[cap] + d.geom_xmat[cap].reshape(3, 3)[:, 2] * m.geom_size[cap][1]
            cap_reach = float(tip @ z) + m.geom_size[cap][0]
            g = m.geom(f"hand/{f}_tip_pad").id
            pad_reach = float(np.max(box_corners(d.geom_xpos[g], d.geom_xmat[g].reshape(3, 3), m.geom_size[g]) @ z))
            assert pad_reach > cap_reach + 0.0005, f
    finally:
        sim.close()


def test_a_screwdriver_lower_than_the_flat_height_takes_the_flat_recipe():
    # Lower than 3 cm: poked down to the table, closed with a downward press.
    tool = ObjectSpec("screwdriver", name="screwdriver", place=PlacementHint(x=0.5, y=0.05, yaw=0.6))
    with _picked(tool, "parallel", seed=7) as (_, ok):
        assert ok and ok[0].grasp["recipe"] == "flat" and ok[0].detector["held"]


def test_a_book_wider_than_the_hand_opens_is_spanned_into_the_bin():
    # 16 cm across, 0.7 kg: beyond the 12 cm regular opening; the fingers bent back to
    # 20 cm close on its sides from the table up.
    book = ObjectSpec("book", name="book", size=(0.16, 0.235, 0.032), place=PlacementHint(x=0.53, y=0.03, yaw=0.4))
    with _picked(book, "three_finger", seed=5) as (_, ok):
        assert ok and ok[0].grasp["recipe"] == "span" and ok[0].detector["mass_kg"] > 0.5


def test_a_fallen_cracker_box_six_centimetres_thick_is_spanned_into_the_bin():
    # Knocked over in clutter, a cracker box lies 16 x 21 cm, 6 cm thick: too wide for the
    # 12 cm opening every way, and once too thick for the span (5 cm): no grasp at all.
    box = ObjectSpec("box", name="box", size=(0.21, 0.16, 0.06), mass=0.36, place=PlacementHint(x=0.5, y=0.1, yaw=0.7))
    with _picked(box, "three_finger", seed=3) as (_, ok):
        assert ok and ok[0].grasp["recipe"] == "span"


def test_mass_centre_leans_towards_the_bulk_of_what_was_seen():
    from autograsp.grasping.ranking import mass_centre
    from autograsp.perception.scene import ObjectEstimate

    # A screwdriver seen from above, 22 cm along x: a 2.8 cm handle over x < 0 (45 %), a
    # 1 cm shaft beyond; points on a 5 mm grid at their tops.
    table = 0.75
    xs = np.arange(-0.11, 0.11, 0.005)
    ys = np.arange(-0.006, 0.0061, 0.003)
    pts = np.array([[x, y, table + (0.028 if x < -0.11 + 0.099 else 0.01)] for x in xs for y in ys])
    box = ObjectEstimate("unknown", {}, Pose.from_pos_mat(np.array([0.0, 0.0, table + 0.014]), np.eye(3)),
                         np.array([0.22, 0.012, 0.028]), pts, np.zeros(len(pts), dtype=int), float("nan"))
    c = mass_centre(box)
    assert -0.06 < c[0] < -0.02 and abs(c[1]) < 1e-3 and abs(c[2] - box.pose.pos[2]) < 1e-9
    # Flat on top everywhere: the middle.
    flat = ObjectEstimate("box", {}, box.pose, box.extents, np.column_stack([pts[:, :2], np.full(len(pts), table + 0.028)]),
                          box.pixels, 0.001)
    assert np.linalg.norm(mass_centre(flat)[:2] - np.mean(pts[:, :2], axis=0)) < 1e-9


def test_the_gripper_judges_a_brick_too_light_to_weigh_by_its_finger_gap():
    brick = ObjectSpec("flat_brick", name="brick", place=PlacementHint(x=0.5, y=0.15, yaw=0.5))
    with _picked(brick, "parallel", seed=3) as (pp, ok):
        # Held by the gap: a 4 g brick is below what the wrist tells from its noise.
        assert ok and ok[0].detector["light"] and ok[0].detector["held"]
        assert not ok[0].detector["release_weighed"]
        # The empty gripper, force-closed and lifted: not held.
        force_grasp(pp.robot, 20.0)
        chk = object_in_hand(pp.robot, light=True)
        assert not chk.held and chk.reason.startswith("empty"), chk.reason


def test_a_brick_whose_every_grasp_hits_the_bin_wall_is_slid_away_first():
    # 6 cm from the bin's wall: the gripper's 20 cm palm lands on the wall's top in every
    # grasp (across either side of the brick), so it is pressed onto the table and slid
    # away (skills.slide_away), then picked from where the next look finds it.
    from autograsp.behaviors.oracle_pick import object_in_bin
    from autograsp.behaviors.pick_place import PickPlace
    from autograsp.bench.pick import BENCH_BIN

    brick = ObjectSpec("box", size=(0.028, 0.014, 0.0102), mass=0.016, name="brick",
                       place=PlacementHint(x=0.40, y=-0.10, yaw=0.6))
    sim = Simulator(build_world(SceneSpec(objects=[brick], bin=BENCH_BIN, robot=RobotSpec(hand="parallel"), seed=11)))
    try:
        pp = PickPlace(SimRobot(sim), rng=np.random.default_rng(0))
        settle(sim, pp.robot.joint)
        start = sim.object_pose("brick").pos.copy()
        with no_ground_truth(sim):
            attempts = pp.clear()
        log = [a.to_json() for a in attempts]
        assert attempts[0].grasp["recipe"] == "slide_away" and attempts[0].reason.startswith("blocked"), log
        assert attempts[0].detector["slid_m"] > 0.03, log
        assert object_in_bin(sim, "brick"), log
        assert attempts[-1].success and attempts[-1].grasp["recipe"] == "flat", log
        assert start[1] < -0.09  # it was placed where the test says
    finally:
        sim.close()


def test_parts_of_a_cluster_are_picked_uncovered_and_largest_first():
    from autograsp.behaviors.clear_table import pick_order
    from autograsp.perception.scene import ObjectEstimate, ParseResult

    def part(size, pos, group=0):
        return ObjectEstimate("box", {"size": size}, Pose(np.array(pos, dtype=float), np.array([1.0, 0, 0, 0])),
                              np.array(size, dtype=float), np.zeros((0, 3)), np.zeros(0, dtype=int), 0.001, group=group)

    t = 0.75
    # A drill standing on its handle: the body (5 x 5 x 20 cm) rises over the handle's
    # footprint (8 x 6 cm, 4 cm high): the body first, though the handle's is larger.
    handle, body = part((0.08, 0.06, 0.04), (0.40, 0.0, t + 0.02)), part((0.05, 0.05, 0.2), (0.41, 0.0, t + 0.1))
    # A hammer seen as head and handle side by side: the handle's larger footprint first.
    shaft, head = part((0.2, 0.03, 0.03), (0.5, 0.3, t + 0.015), 1), part((0.03, 0.1, 0.035), (0.62, 0.3, t + 0.0175), 1)
    # A lone box nearer the base than both clusters comes before them.
    near = part((0.05, 0.05, 0.05), (0.2, -0.1, t + 0.025), 2)
    objs = [handle, body, shaft, head, near]
    view = ParseResult(None, objs, np.zeros((0, 3)))
    order = pick_order(objs, view, np.array([0.0, 0.0, t]))
    assert [id(o) for o in order] == [id(o) for o in (near, body, handle, shaft, head)]


def test_a_tendon_hand_squeezes_regular_grasps_and_long_objects_after_the_lift():
    from types import SimpleNamespace

    from autograsp.behaviors.recipes import HOLD_SQUEEZE, LONG, squeeze
    from autograsp.errors import CommandError
    from autograsp.grasping.parametric import GraspKind

    class Hand:
        gripper = None

        def __init__(self):
            self.force, self.calls = 8.0, []

        def force_limit(self, pinch=False):
            return 10.0 if pinch else 30.0

        def close_with_force(self, f, pinch=False):
            self.calls.append((f, pinch))
            self.force = f

        def hold_grip(self):
            pass

    def squeezed(kind, length, gripper=None):
        hand = Hand()
        hand.gripper = gripper
        did = squeeze(SimpleNamespace(hand=hand), SimpleNamespace(kind=kind), length)
        assert did == bool(hand.calls)
        return hand.calls

    assert squeezed(GraspKind.REGULAR, 0.05) == [(HOLD_SQUEEZE * 8.0, False)]
    assert squeezed(GraspKind.FLAT, LONG - 0.01) == [] and squeezed(GraspKind.PINCH, LONG - 0.01) == []
    assert squeezed(GraspKind.FLAT, LONG + 0.05) == [(HOLD_SQUEEZE * 8.0, False)]
    assert squeezed(GraspKind.PINCH, LONG + 0.05) == [(0.95 * 10.0, True)]  # within what the tendons give
    assert squeezed(GraspKind.SPAN, 0.3) == [] and squeezed(GraspKind.REGULAR, 0.05, gripper=object()) == []

    class Noisy(Hand):  # the tendons' check finds the force over their limit (its lever's noise)
        def close_with_force(self, f, pinch=False):
            self.calls.append((f, pinch))
            self.force = f
            if f > self.ok:
                raise CommandError(f"finger force: {f} N over the tendons' limit")

    hand = Noisy()
    hand.ok = 26.0  # 0.95 x 30 N is refused, 0.85 x 30 N goes through
    hand.force = 20.0
    assert squeeze(SimpleNamespace(hand=hand), SimpleNamespace(kind=GraspKind.REGULAR), 0.05)
    assert hand.calls == [(min(HOLD_SQUEEZE * 20.0, 0.95 * 30.0), False), (0.85 * 30.0, False)] and hand.force == 0.85 * 30.0
    hand = Noisy()
    hand.ok, hand.force = 20.0, 20.0  # refused both times: back at the grasp force, not squeezed
    assert not squeeze(SimpleNamespace(hand=hand), SimpleNamespace(kind=GraspKind.REGULAR), 0.05)
    assert hand.calls[-1] == (20.0, False) and hand.force == 20.0


def test_transfers_keep_a_clearance_from_the_furniture_that_grasps_do_not_need():
    from autograsp.behaviors.transfer import CLEARANCE, Transfer

    sim, robot = _one_box("parallel", x=0.55, y=-0.1)
    tr = Transfer(robot)
    tr.hand_at(sim.hand_posture())
    table = sim.world.scene.table.top_z
    seed = np.array([0.0, -0.3, 0, -2.2, 0, 1.9, 0.785])

    def at(z):
        res = robot.ik.solve(Pose.from_pos_mat(np.array([0.45, 0.15, z]), DOWN), seed, np.random.default_rng(0), restarts=20)
        assert res.success
        return res

    # Lowered 1 mm at a time until the hand touches the table, then raised 3 mm off it.
    z = table + 0.06
    while tr.furniture.collision(at(z).q) is None:
        z -= 0.001
    res = at(z + 0.001 + 0.6 * CLEARANCE)
    assert tr.furniture.collision(res.q) is None  # a grasp there is allowed
    hit = tr.planner.world_checker.collision(res.q)  # a transfer does not pass there
    assert hit is not None and "table" in hit, hit
    # The planner goes there all the same when asked to (an end within the clearance).
    q0 = robot.q()
    tr.around(tr.planner.sdf)
    assert tr.goto(res.q).success
    assert np.max(np.abs(robot.q() - res.q)) < 0.02 and np.max(np.abs(q0 - res.q)) > 0.1


@pytest.mark.parametrize("hand", ["parallel", "three_finger"])
def test_a_plate_wider_than_the_gripper_is_slid_over_the_table_edge_and_grasped_there(hand):
    # A 22 cm plate: no grasp fits across it, so it is pressed onto the table and slid over
    # its nearest free edge the arm can work at (skills.slide_to_edge), then grasped on
    # the overhang from the side and carried to the bin. The gripper holds it tilted with
    # the hand; in the three-finger hand's pads it turns to hang below them, and is stood
    # at one end of the bin and tipped along it.
    from autograsp.behaviors.oracle_pick import object_in_bin
    from autograsp.behaviors.pick_place import PickConfig, PickPlace
    from autograsp.bench.pick import BENCH_BIN
    from autograsp.world.scene import RandomObjects

    scene = SceneSpec(random_objects=RandomObjects(count=(1, 1), kinds=("plate",)), bin=BENCH_BIN,
                      robot=RobotSpec(hand=hand), seed=5)
    sim = Simulator(build_world(scene))
    try:
        name = sim.object_names[0]
        pp = PickPlace(SimRobot(sim), PickConfig(slide_to_edge=True), rng=np.random.default_rng(5))
        settle(sim, pp.robot.joint)
        start = sim.object_pose(name).pos.copy()
        with no_ground_truth(sim):
            attempts = pp.clear(max_objects=1)
        log = [a.to_json() for a in attempts]
        assert attempts[0].grasp["recipe"] == "slide_to_edge" and attempts[0].reason.startswith("blocked"), log
        assert attempts[0].detector["slid_m"] > 0.2, log
        assert attempts[-1].success and attempts[-1].grasp["provenance"].startswith("skill/slide_to_edge/overhang"), log
        assert object_in_bin(sim, name), log
        assert start[0] > 0.5  # placed mid-table, 37 cm from the edge it went to
        det = attempts[-1].detector
        X = sim.object_pose(name)
        if hand == "parallel":
            # Held tilted with the hand, turned with its fall along the bin's length: inside
            # its walls, not resting on one (before, 35 degrees over the wall's top).
            assert X.pos[2] < scene.table.top_z + BENCH_BIN.size[2] and "stood" not in det, (X.pos, log)
        else:
            # Turned in the pads to hang below them (as the wrist's moment tells): stood on
            # the bin's floor and tipped over before it was let go.
            assert det["stood"] and det["tipped_m"] > 0.05, log
    finally:
        sim.close()


def test_a_tall_box_is_laid_down_in_the_bin_rather_than_left_standing():
    # A 21 cm cracker box taken from above: stood by one end wall of the bin and turned
    # about its lower edge before it is let go, it lies on its broad face inside the bin
    # (left standing, the next object put in knocked it over the wall: clear case 33).
    from autograsp.behaviors.oracle_pick import object_in_bin
    from autograsp.behaviors.pick_place import PickPlace
    from autograsp.bench.pick import BENCH_BIN

    box = ObjectSpec("cracker_box", name="cb", place=PlacementHint(x=0.55, y=0.1, yaw=0.4))
    scene = SceneSpec(objects=[box], bin=BENCH_BIN, robot=RobotSpec(hand="three_finger"), seed=2)
    sim = Simulator(build_world(scene))
    try:
        pp = PickPlace(SimRobot(sim), rng=np.random.default_rng(2))
        settle(sim, pp.robot.joint)
        with no_ground_truth(sim):
            attempts = pp.clear(max_objects=1)
        log = [a.to_json() for a in attempts]
        assert attempts[-1].success and attempts[-1].detector.get("stood"), log
        assert attempts[-1].detector["tipped_m"] > 0.05 and attempts[-1].detector["tip"] == "", log
        X = sim.object_pose("cb")
        assert object_in_bin(sim, "cb"), (X.pos, log)
        assert abs(X.rotation[2, 2]) < 0.5, (X.rotation, log)  # its long (21 cm) axis no longer upright
    finally:
        sim.close()


def test_a_slide_into_a_wall_stops_where_the_hand_stalls_instead_of_pushing_on():
    # A 1 kg box 3 cm from a wall, pressed with 40 N and slid 10 cm towards it: the slide
    # ends once the hand stops making progress (pushing on to the end of the profile
    # wound the controller up to 142 N against the wall).
    from autograsp.behaviors.pick_place import PickPlace
    from autograsp.skills.slide_away import press_and_slide
    from autograsp.skills.slide_to_edge import _down

    box = ObjectSpec("box", size=(0.08, 0.08, 0.04), mass=1.0, name="box", place=PlacementHint(x=0.5, y=0.37, yaw=0.0))
    sim = Simulator(build_world(SceneSpec(objects=[box], walls=[WallSpec(edge="+y")], bin=None,
                                          robot=RobotSpec(hand="parallel"), seed=3)))
    try:
        pp = PickPlace(SimRobot(sim), rng=np.random.default_rng(0))
        settle(sim, pp.robot.joint)
        r = pp.robot
        z = sim.object_pose("box").pos[2] + 0.02 + pp.hand.finger_depth + (pp.hand.depth_below_top or 0.0) + 0.09
        res = r.ik.solve(Pose.from_pos_mat(np.array([0.5, 0.37, z]), _down(np.pi / 2)), r.q(), pp.rng, restarts=12)
        assert res.success
        r.hand.close_with_force(r.hand.config.grip_force)
        r.run(1.0)
        assert pp.transfer.goto(res.q).success
        assert poke(r, np.array([0.0, 0.0, -1.0]), 0.14, speed=pp.cfg.poke_speed, threshold=pp.cfg.contact_threshold).success
        peak = [0.0]
        sim.observers.append(lambda s: peak.__setitem__(0, max(peak[0], float(np.linalg.norm(s.wrench()[:3])))))
        X0, drag, stop = press_and_slide(r, np.array([0.0, 1.0, 0.0]), 0.10, 40.0, 0.06)
        moved = float((r.tcp().pos - X0.pos) @ np.array([0.0, 1.0, 0.0]))
        assert stop in ("stalled", "force limit") and moved < 0.03, (stop, moved)
        assert peak[0] < 100.0, peak
        assert sim.object_pose("box").pos[1] > 0.375  # it did slide until the wall stopped it
    finally:
        sim.close()


def test_each_object_is_dropped_where_none_was_dropped_before():
    """The drop spots spread over the bin (a cylinder sent to the middle after a can stood
    there balanced on it, and fell out at the next drop): each small object on the
    quarter farthest from all the earlier spots, within the hand's room; a large one in
    the middle."""
    from autograsp.behaviors.placing import drop_spot

    centre, size, room = np.array([0.43, -0.3]), np.array([0.30, 0.24]), np.array([0.055, 0.025])
    dropped: list[np.ndarray] = []
    for _ in range(4):
        dropped.append(drop_spot(centre, size, 0.04, room, dropped))
    assert all(np.all(np.abs(p - centre) <= room + 1e-9) and np.linalg.norm(p - centre) > 0.02 for p in dropped)
    gaps = [min(np.linalg.norm(p - q) for q in dropped[:i]) for i, p in enumerate(dropped) if i]
    assert min(gaps) > 0.05  # four quarters, none used twice
    assert np.linalg.norm(dropped[1] - dropped[0]) > 0.1  # the second diagonally across from the first
    # A book (20 cm) has no room off the middle: it lands over the others.
    np.testing.assert_allclose(drop_spot(centre, size, 0.20, room, dropped), centre)


def test_an_object_is_dropped_over_the_lowest_surface_seen_in_the_bin():
    """What the last look saw in the bin decides the spot (a sphere sent by the earlier
    drops alone onto a book that lay tilted above the rim rolled off it over the wall): the
    points in the bin, not the walls' tops, not the floor, not the object in the hand, and
    of the quarters the one over the lowest of them, before the one farthest from the
    earlier drops."""
    from autograsp.behaviors.placing import drop_spot, seen_in_bin
    from autograsp.perception.types import ObjectEstimate, ParseResult, Plane
    from autograsp.world.scene import BinSpec

    b = BinSpec(center=(0.43, -0.3), size=(0.34, 0.28, 0.08))
    table_z = 0.75
    rng = np.random.default_rng(0)

    def est(lo, hi, n=300):
        P = rng.uniform(lo, hi, (n, 3))
        return ObjectEstimate("box", {}, Pose.from_pos_mat(P.mean(axis=0), np.eye(3)), np.asarray(hi) - lo, P, np.zeros(n, int), 0.001)

    book = est([0.45, -0.29, 0.80], [0.58, -0.19, 0.85])  # on the (+x, +y) quarter, above the rim
    held = est([0.40, -0.40, 0.78], [0.42, -0.38, 0.80])  # where the held object lay (in the bin's footprint, for the test)
    outside = est([0.70, 0.10, 0.76], [0.75, 0.15, 0.80])
    wall_top = np.column_stack([np.full(50, 0.595), rng.uniform(-0.4, -0.2, 50), np.full(50, 0.83)])
    floor = np.column_stack([rng.uniform(0.3, 0.5, 50), rng.uniform(-0.4, -0.2, 50), np.full(50, 0.762)])
    view = ParseResult(Plane(np.array([0.0, 0.0, 1.0]), -table_z, 1000, np.zeros((0, 2))), [book, held, outside],
                       np.vstack([wall_top, floor]))
    seen = seen_in_bin(view, b, table_z, exclude=held)
    assert len(seen) == len(book.points)  # the book's points alone
    np.testing.assert_allclose(seen[:, 2], book.points[:, 2] - table_z)

    centre, size, room = np.array(b.center), np.array([0.32, 0.26]), np.array([0.065, 0.035])
    first = drop_spot(centre, size, 0.05, room, [], seen)
    assert first[0] < centre[0] or first[1] < centre[1]  # not the quarter under the book
    assert np.linalg.norm(first - drop_spot(centre, size, 0.05, room, [])) > 0.05  # which it would be, unseen
    # With (-x, -y) dropped on before, the farthest quarter is the book's; a low one goes first.
    then = drop_spot(centre, size, 0.05, room, [centre - room], seen)
    assert not (then[0] > centre[0] and then[1] > centre[1])
    assert np.linalg.norm(then - (centre - room)) > 0.05


def _bench_case(i: int, hand: str):
    """Clear ``bench skills``'s case ``i`` (realistic sensors, the push skills on) with every
    ground-truth door raising; the attempts, the object's start and whether it is in the bin."""
    from autograsp.behaviors.oracle_pick import object_in_bin
    from autograsp.behaviors.pick_place import PickConfig, PickPlace
    from autograsp.bench.pick import bench_robot
    from autograsp.bench.skills import scene

    spec = scene(i, 0, bench_robot(hand, None), SensorSpec())
    sim = Simulator(build_world(spec))
    try:
        name = sim.object_names[0]
        pp = PickPlace(SimRobot(sim), PickConfig(slide_to_edge=True, push_skills=True), rng=np.random.default_rng(spec.seed))
        settle(sim, pp.robot.joint)
        start = sim.object_pose(name).pos.copy()
        with no_ground_truth(sim):
            attempts = pp.clear(max_objects=1)
        return attempts, start, object_in_bin(sim, name)
    finally:
        sim.close()


def test_a_can_against_a_wall_is_pushed_to_it_and_grasped_there():
    # The skills bench's can flush against the far wall (case 1): the hand comes from the
    # open side straight at the wall, pushes, closes along the wall, and carries it off.
    attempts, start, in_bin = _bench_case(1, "three_finger")
    log = [a.to_json() for a in attempts]
    assert in_bin and attempts[0].success, log
    g = attempts[0].grasp
    assert g["recipe"] == "push_to_vertical" and g["provenance"].startswith("skill/push_to_vertical"), log
    R = Pose(np.zeros(3), np.array(g["quat"])).rotation
    assert R[0, 2] > 0.7 and abs(R[2, 1]) < 0.05  # towards the +x wall, closing level along it
    assert start[0] > 0.65  # (the wall's face at 0.735)


def test_a_ball_is_swept_up_from_the_table_by_the_fingertips():
    # The skills bench's ball (case 2): the fingertips poked down to the table beside it
    # and swept shut along it, pressing down, under its widest part.
    attempts, start, in_bin = _bench_case(2, "three_finger")
    log = [a.to_json() for a in attempts]
    assert in_bin and attempts[0].success, log
    assert attempts[0].grasp["recipe"] == "push_to_horizontal" and attempts[0].grasp["press"], log
    closed = np.array(attempts[0].detector["closed_at"])
    assert closed[2] - 0.75 < 0.03 and np.linalg.norm(closed[:2] - start[:2]) < 0.02, log  # at the table, over it
