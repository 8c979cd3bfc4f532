"""Bring your own arm: a 6-DOF and a 7-DOF MJCF arm load, get a wrist F/T sensor at the
mount, plan and time trajectories within their own limits, and pick; bad arm files are
one line each."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from arms import ARM6, scene_arm
from autograsp.errors import ConfigError, UnknownNameError
from autograsp.sim.robot import SimRobot
from autograsp.sim.settle import settle
from autograsp.sim.simulator import Simulator
from autograsp.world.build import build_world
from autograsp.world.objects import ObjectSpec, PlacementHint
from autograsp.world.scene import ExternalArm, RobotSpec, SceneSpec
from conftest import no_ground_truth, settled


def _scene(tmp_path, kind: str, objects=(), bare: bool = False, **robot) -> SceneSpec:
    """A scene with arm ``kind``; ``bare``: no head, no cameras."""
    ext = scene_arm(tmp_path, kind)
    extra = dict(cameras=[]) if bare else {}
    return SceneSpec(objects=list(objects), robot=RobotSpec(external_arm=ext, head=not bare, **robot),
                     base_dir=str(tmp_path), seed=1, **extra)


@pytest.mark.parametrize("kind", ["arm6", "arm7"])
def test_an_arm_without_a_wrist_sensor_gets_one_at_the_mount(tmp_path, kind):
    sim, _ = settled(_scene(tmp_path, kind, hand="parallel", bare=True))
    cfg = sim.world.robot
    assert len(cfg.arm_joints) == (6 if kind == "arm6" else 7)
    assert cfg.ft_force and cfg.ft_torque and cfg.ft_site and not cfg.builtin_arm
    # Between the flange and the hand: at rest it carries the hand's weight (0.73 kg
    # gripper, two 50 g fingers) and its own far half's (the 100 g sensor body).
    robot = SimRobot(sim)
    f = sim.wrench()[:3]
    m = sim.model
    sensor_body = int(m.site_bodyid[m.site(cfg.ft_site).id])
    assert m.body_parentid[m.body("hand/hand").id] == sensor_body
    below = float(m.body_subtreemass[sensor_body])
    assert below == pytest.approx(float(m.body_subtreemass[m.body("hand/hand").id]) + 0.1)
    assert np.linalg.norm(f) == pytest.approx(9.81 * below, rel=0.02), (f, below)
    assert robot.cell.robot.ft_site == cfg.ft_site


@pytest.mark.parametrize("kind", ["arm6", "arm7"])
def test_plans_are_timed_to_the_arms_own_limits(tmp_path, kind):
    from autograsp.planning.planner import MotionPlanner

    sim, _ = settled(_scene(tmp_path, kind, hand="parallel", bare=True))
    planner = MotionPlanner(sim.world)
    n = len(sim.world.robot.arm_joints)
    assert planner.max_vel.shape == (n,)
    q0 = np.array(sim.world.robot.home)
    q1 = planner.ik.ready_q()
    assert q1.shape == (n,)
    ready = planner.ik.fk(q1).pos  # over the table, 25 cm up
    assert ready[2] == pytest.approx(sim.world.scene.table.top_z + 0.25, abs=0.005)
    plan = planner.plan(q0, q1, method="auto", timeout=3.0)
    assert plan.success, plan.reason
    traj = planner.timed(plan.path)
    t = np.linspace(0, traj.duration, 400)
    qd = np.array([traj.sample(x)[1] for x in t])
    assert np.all(np.abs(qd) <= planner.max_vel * 1.02), (np.abs(qd).max(0), planner.max_vel)


@pytest.mark.parametrize("kind,hand", [("arm6", "parallel"), ("arm7", "three_finger")])
def test_another_arm_picks_a_box_into_the_bin_from_sensors_alone(tmp_path, kind, hand):
    from autograsp.behaviors.oracle_pick import object_in_bin
    from autograsp.behaviors.pick_place import PickPlace

    box = ObjectSpec("box", name="b", place=PlacementHint(x=0.5, y=0.1, yaw=0.3))
    sim = Simulator(build_world(_scene(tmp_path, kind, [box], hand=hand)))
    try:
        pp = PickPlace(SimRobot(sim), rng=np.random.default_rng(0))
        settle(sim, pp.robot.joint)
        with no_ground_truth(sim):
            attempts = pp.clear()
        assert object_in_bin(sim, "b"), [a.to_json() for a in attempts]
        assert attempts[0].success, attempts[0].reason
    finally:
        sim.close()


def _bad(tmp_path, xml: str | None = None, **change) -> str:
    ext = scene_arm(tmp_path, "arm6")
    if xml is not None:
        (tmp_path / ext.mjcf).write_text(xml)
    ext = dataclasses.replace(ext, **change)
    with pytest.raises((ConfigError, UnknownNameError)) as err:
        build_world(SceneSpec(robot=RobotSpec(external_arm=ext, head=False), cameras=[], base_dir=str(tmp_path)))
    msg = str(err.value)
    assert "\n" not in msg
    return msg


def test_a_bad_arm_file_is_one_line_naming_the_problem(tmp_path):
    assert "no such file" in _bad(tmp_path, mjcf="nope.xml")
    assert "not loadable MJCF" in _bad(tmp_path, xml="<mujoco><worldbody><body></mujoco>")
    msg = _bad(tmp_path, joints=("shoulder_pan", "shoulder_lift", "elbow", "wrist_1", "wrist_2", "wrist_9"))
    assert "no joint named 'wrist_9'" in msg and "wrist_3" in msg  # what the file has
    assert "no actuator named 'm_w9'" in _bad(tmp_path, actuators=("m_pan", "m_lift", "m_elbow", "m_w1", "m_w2", "m_w9"))
    assert "no site named 'hand'" in _bad(tmp_path, mount_site="hand")
    assert "no body named 'hand'" in _bad(tmp_path, mount_site=None, mount_body="hand")
    assert "not a torque motor" in _bad(tmp_path, xml=ARM6.replace('<motor name="m_w3" joint="wrist_3" ctrlrange="-28 28"/>',
                                                                    '<position name="m_w3" joint="wrist_3" kp="50"/>'))
    assert "'wrist_3' has no limits" in _bad(tmp_path, xml=ARM6.replace(
        '<joint name="wrist_3" axis="0 1 0" range="-3.14 3.14"/>', '<joint name="wrist_3" axis="0 1 0" limited="false"/>'))
    assert "drives 'wrist_3', not joint 'wrist_2'" in _bad(
        tmp_path, actuators=("m_pan", "m_lift", "m_elbow", "m_w1", "m_w3", "m_w2"))
    assert "outside its range" in _bad(tmp_path, home=(0.0, 0.0, 3.1, 0.0, 0.0, 0.0))
    assert "max_velocity" in _bad(tmp_path, max_velocity=(1.0, 2.0))
    with pytest.raises(ConfigError, match="mount_site .* or mount_body"):
        ExternalArm(mjcf="a.xml", joints=("a",), actuators=("a",))


def test_ranges_in_the_robot_file_bound_joints_the_model_leaves_unlimited(tmp_path):
    ext = scene_arm(tmp_path, "arm6")
    (tmp_path / ext.mjcf).write_text(ARM6.replace('<joint name="wrist_3" axis="0 1 0" range="-3.14 3.14"/>',
                                                  '<joint name="wrist_3" axis="0 1 0" limited="false"/>'))
    ranges = ((-3.14, 3.14),) * 5 + ((-6.28, 6.28),)
    world = build_world(SceneSpec(robot=RobotSpec(external_arm=dataclasses.replace(ext, ranges=ranges), head=False),
                                  cameras=[], base_dir=str(tmp_path)))
    m = world.model
    np.testing.assert_allclose(m.jnt_range[m.joint("arm/wrist_3").id], (-6.28, 6.28))
    assert m.jnt_limited[m.joint("arm/wrist_3").id]
    with pytest.raises(ConfigError, match="ranges"):
        dataclasses.replace(ext, ranges=((1.0, -1.0),) * 6)


def test_an_arm_mounted_by_a_body_frame(tmp_path):
    ext = scene_arm(tmp_path, "arm6")
    xml = ARM6.replace('<site name="tool0" pos="0 0.1 0" quat="0.7071068 -0.7071068 0 0"/>',
                       '<body name="tool_body" pos="0 0.1 0" quat="0.7071068 -0.7071068 0 0"/>')
    (tmp_path / ext.mjcf).write_text(xml)
    by_body = dataclasses.replace(ext, mount_site=None, mount_body="tool_body")
    a, _ = settled(SceneSpec(robot=RobotSpec(external_arm=by_body, head=False), cameras=[], base_dir=str(tmp_path)))
    scene_arm(tmp_path, "arm6")
    b, _ = settled(SceneSpec(robot=RobotSpec(external_arm=ext, head=False), cameras=[], base_dir=str(tmp_path)))
    site = a.world.robot.tcp_site
    np.testing.assert_allclose(a.data.site(site).xpos, b.data.site(site).xpos, atol=1e-6)


def test_before_the_table_is_called_clear_the_head_looks_to_either_side(tmp_path):
    from autograsp.behaviors.pick_place import PickPlace

    box = ObjectSpec("box", name="b", place=PlacementHint(x=0.5, y=0.1, yaw=0.3))
    sim = Simulator(build_world(_scene(tmp_path, "arm7", [box], hand="parallel")))
    try:
        robot = SimRobot(sim)
        pp = PickPlace(robot, rng=np.random.default_rng(0))
        settle(sim, pp.robot.joint)
        aim = robot.head_command().copy()
        objs, view, _ = pp.perceive(scan=True)
        assert len(view.views) == 3 and len(objs) == 1 and objs[0].shape == "box"
        np.testing.assert_allclose(robot.head_command(), aim)  # back where it looked from
        np.testing.assert_allclose(robot.head_q(), aim, atol=5e-3)
    finally:
        sim.close()


def _robot_yaml(tmp_path, kind: str, **change) -> str:
    import yaml

    ext = dataclasses.replace(scene_arm(tmp_path, kind), **change)
    d = {k: (list(v) if isinstance(v, tuple) else v) for k, v in dataclasses.asdict(ext).items() if v is not None}
    path = tmp_path / f"{kind}.yaml"
    path.write_text(yaml.safe_dump({"robot": {"hand": "parallel", "external_arm": d}}))
    return str(path)


def test_robot_check_reports_limits_sensor_reach_and_problems(tmp_path):
    from autograsp.bench.robot_check import check

    rep = check(_robot_yaml(tmp_path, "arm6"))
    text = "\n".join(rep.lines)
    assert "6 joints" in text and "mounted by autograsp" in text and "speed 3.14 rad/s" in text
    assert rep.numbers["table_reach"] > 0.8 and rep.numbers["hidden_at_home"] < 0.05, text
    assert not rep.problems, rep.problems
    # Home with the arm stretched over the table: it hides the table from the head.
    bad = check(_robot_yaml(tmp_path, "arm6", home=(0.0, 1.0, 0.6, 0.0, 0.0, 0.0)))
    assert any("hides" in p or "collision" in p for p in bad.problems), bad.problems


def test_robot_check_flags_a_mount_out_of_reach_and_place_finds_a_better_one(tmp_path, monkeypatch):
    import yaml

    from autograsp.bench import robot_check

    path = _robot_yaml(tmp_path, "arm6")
    d = yaml.safe_load(open(path))
    d["robot"]["mount_height"] = 1.65  # 90 cm over the table's top: much of it out of reach
    high = tmp_path / "high.yaml"
    high.write_text(yaml.safe_dump(d))
    rep = robot_check.check(str(high))
    assert rep.numbers["table_reach"] < robot_check.MIN_REACH, rep.lines
    assert any("--place" in p for p in rep.problems), rep.problems
    monkeypatch.setattr(robot_check, "PLACE_DX", (0.0,))
    monkeypatch.setattr(robot_check, "PLACE_DZ", (-0.9, 0.0))
    mounts = robot_check.place(str(high))
    assert [m.mount_height for m in mounts] == [0.75, 1.65]  # back at the table's height: best
    assert mounts[0].reach > rep.numbers["table_reach"] + 0.1 and mounts[0].bin
    assert mounts[1].reach == pytest.approx(rep.numbers["table_reach"])  # the same measure as check's


def test_bench_reach_builds_the_arms_map_and_checks_it_against_ik(tmp_path, monkeypatch):
    from autograsp.bench import reach

    monkeypatch.setenv("AUTOGRASP_CACHE", str(tmp_path / "cache"))
    monkeypatch.setattr(reach, "SAMPLES", 400_000)
    m, config, rows = reach.run(n=30, progress=False, robot=_robot_yaml(tmp_path, "arm6"))
    assert config["arm_joints"] == 6 and m["build_s"] > 0
    assert len(list((tmp_path / "cache" / "reach").glob("*.npz"))) == 1  # cached where the planners look
    poses = [r for r in rows if "pose" in r and "table_point" not in r]
    assert len(poses) == 30 and m["reach_map_agreement"] == pytest.approx(np.mean([r["map"] == r["ik"] for r in poses]))
    table = [r for r in rows if "table_point" in r]
    assert m["table_agreement"] == pytest.approx(np.mean([r["map"] == r["ik"] for r in table]))
    # Over the table the arm reaches nearly everywhere by IK; a map of so few samples is
    # sparse, and its eroded verdicts err on the side of "unreachable", never the other.
    assert m["table_reach_ik"] > 0.8 and m["table_reach_map"] < m["table_reach_ik"], m
    assert m["map_says_reachable_ik_fails"] <= 0.05 and not any(r["map"] and not r["ik"] for r in table), m


def test_bench_takes_a_robot_file_and_bad_ones_are_one_line(tmp_path):
    import subprocess
    import sys

    from autograsp.bench.pick import bench_robot

    path = _robot_yaml(tmp_path, "arm7")
    spec = bench_robot(None, path)
    assert spec.hand == "parallel" and spec.external_arm is not None and spec.external_arm.mjcf.startswith("/")
    assert bench_robot("three_finger", path).hand == "three_finger"
    (tmp_path / "bad.yaml").write_text("robot:\n  external_arm:\n    mjcf: arm7.xml\n    joints: [A1]\n    "
                                       "actuators: [t1]\n    mount_site: nowhere\n")
    for args in (["bench", "pick", "--n", "1", "--robot", str(tmp_path / "missing.yaml")],
                 ["bench", "pick", "--n", "1", "--robot", str(tmp_path / "bad.yaml"), "--out", str(tmp_path / "out")],
                 ["robot", "check", str(tmp_path / "bad.yaml")]):
        p = subprocess.run([sys.executable, "-m", "autograsp.cli", *args], capture_output=True, text=True)
        assert p.returncode == 2 and "Traceback" not in p.stderr, p.stderr
        assert len(p.stderr.strip().splitlines()) == 1, p.stderr
    assert not (tmp_path / "out").exists()


def test_optimal_ik_on_a_six_joint_arm_has_no_null_space_to_spend(tmp_path):
    from autograsp.kinematics.ik import IKCosts, IKSolver
    from autograsp.spatial import Pose

    world = build_world(_scene(tmp_path, "arm6", hand="parallel", bare=True))
    ik = IKSolver(world)
    target = Pose.from_pos_mat(np.array([0.5, 0.1, 0.95]), np.array([[1.0, 0, 0], [0, -1.0, 0], [0, 0, -1.0]]))
    r = ik.solve_optimal(target, np.random.default_rng(0), n=20, costs=IKCosts(manipulability=1.0, joint_limits=1.0))
    assert r.success, r
    X = ik.fk(r.q)
    assert np.linalg.norm(X.pos - target.pos) < 1e-3 and np.abs(X.rotation - target.rotation).max() < 1e-2
