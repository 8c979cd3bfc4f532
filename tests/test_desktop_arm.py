"""Seed 003's 4-DOF desktop arm: a parallel linkage's passive joints in the kinematics,
the IK of an arm whose tool always points down, the controller through the linkage, and
a protocol trial in the cell."""

from dataclasses import replace

import mujoco
import numpy as np
import pytest

from autograsp.errors import ConfigError
from autograsp.kinematics.ik import IKSolver
from autograsp.robots.coupling import coupling
from autograsp.spatial import Pose
from autograsp.world.build import build_world
from autograsp.world.scene import RobotSpec, SceneSpec, benchmark_cell

DOWN = np.array([[1.0, 0, 0], [0, -1.0, 0], [0, 0, -1.0]])


@pytest.fixture(scope="module")
def world():
    return build_world(benchmark_cell("desktop_gripper", 0, "desktop"))


def test_the_linkage_joints_follow_the_shoulder_and_elbow_and_the_chain_matches_mujoco(world):
    m = world.model
    cp = coupling(m, world.robot.arm_joints, int(m.site_bodyid[m.site(world.robot.tcp_site).id]))
    names = [m.joint(j).name for j in cp.path]
    assert names == ["arm/j1", "arm/j2", "arm/j3", "arm/w2", "arm/w3", "arm/j4"]
    assert [m.joint(j).name for j in cp.passive] == ["arm/w2", "arm/w3"]
    np.testing.assert_array_equal(cp.C[3], [0, -1, 0, 0])  # w2 = -j2
    np.testing.assert_array_equal(cp.C[4], [0, 0, -1, 0])  # w3 = -j3
    ik = IKSolver(world)
    assert ik.chain.n == 4 and ik.tool_axis is not None
    np.testing.assert_allclose(ik.tool_axis, [0, 0, -1], atol=1e-9)
    d = mujoco.MjData(m)
    sid = m.site(world.robot.tcp_site).id
    rng = np.random.default_rng(0)
    for q in ik.chain.random(rng, 5):
        cp.set_qpos(m, d.qpos, q)
        mujoco.mj_kinematics(m, d)
        f = ik.chain.fk(q)
        np.testing.assert_allclose(f.p[0], d.site_xpos[sid], atol=1e-9)
        np.testing.assert_allclose(f.R[0], d.site_xmat[sid].reshape(3, 3), atol=1e-9)
        np.testing.assert_allclose(f.R[0][:, 2], [0, 0, -1], atol=1e-9)  # the tool points down, always
        # The Jacobian over the 4 actuated joints, against finite differences.
        J = f.jacobian()[0]
        assert J.shape == (6, 4)
        for k in range(4):
            dq = np.zeros(4)
            dq[k] = 1e-6
            dp = (ik.chain.fk(q + dq).p[0] - ik.chain.fk(q - dq).p[0]) / 2e-6
            np.testing.assert_allclose(J[:3, k], dp, atol=1e-6)
        np.testing.assert_allclose(J[3:, :3].T @ [1, 0, 0], 0, atol=1e-9)  # no tilt from any joint


def test_ik_reaches_vertical_grasps_at_any_yaw_and_names_a_tilted_one(world):
    ik = IKSolver(world)
    rng = np.random.default_rng(1)
    belt = world.scene.conveyor
    for yaw in (0.0, 0.8, -1.2):
        c, s = np.cos(yaw), np.sin(yaw)
        R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ DOWN
        target = Pose.from_pos_mat(np.array([belt.x, belt.robot_y + 0.03, world.scene.table.top_z + 0.05]), R)
        r = ik.solve(target, ik.ready_q(), rng, restarts=8)
        assert r.success, r.reason
        X = ik.fk(r.q)
        assert np.linalg.norm(X.pos - target.pos) < 1e-4 and np.abs(X.rotation - R).max() < 1e-3
    # A perceived table's tilt (0.5 deg) is taken as straight down; 20 deg is out of reach.
    lean = lambda a: np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]]) @ DOWN  # noqa: E731
    p = np.array([belt.x, belt.robot_y, world.scene.table.top_z + 0.05])
    assert ik.solve(Pose.from_pos_mat(p, lean(np.radians(0.5))), ik.ready_q(), rng).success
    r = ik.solve(Pose.from_pos_mat(p, lean(np.radians(20.0))), ik.ready_q(), rng)
    assert not r.success and "always points" in r.reason and "20.0 deg" in r.reason
    # Out of its 32 cm: the far side of a Panda's table.
    far = ik.solve(Pose.from_pos_mat(np.array([belt.x + 0.3, 0.0, world.scene.table.top_z + 0.05]), DOWN),
                   ik.ready_q(), rng, restarts=8)
    assert not far.success


def test_torque_control_holds_the_arm_through_its_linkage(world):
    from autograsp.primitives import Robot
    from autograsp.sim.robot import SimRobot
    from autograsp.sim.simulator import Simulator

    sim = Simulator(world)
    try:
        robot = Robot(SimRobot(sim))
        goal = robot.ik.ready_q()
        robot.hold(goal)
        robot.run(2.0)
        q = sim.arm_q()
        assert np.abs(q - goal).max() < 0.01, q - goal
        R = sim.data.site_xmat[sim.model.site(world.robot.tcp_site).id].reshape(3, 3)
        assert float(np.degrees(np.arccos(-R[2, 2]))) < 0.5  # the linkage keeps the tool down
        # Gravity through the linkage, on the motors: what the arm's model predicts.
        tau = robot.model
        tau.set_state(sim.data.qpos, np.zeros(sim.model.nv))
        tau.kinematics()
        np.testing.assert_allclose(tau.inverse(np.zeros(4)), sim.arm_tau(), atol=0.05)
    finally:
        sim.close()


def test_a_hinge_on_the_chain_tied_to_nothing_is_named(tmp_path):
    xml = ("<mujoco><worldbody><body name='a'><joint name='j1' axis='0 0 1' range='-1 1'/>"
           "<geom size='0.02'/><body name='b' pos='0.1 0 0'><joint name='loose' axis='0 1 0' range='-1 1'/>"
           "<geom size='0.02'/><site name='tip' pos='0.1 0 0'/></body></body></worldbody></mujoco>")
    m = mujoco.MjModel.from_xml_string(xml)
    with pytest.raises(ConfigError, match="'loose'.*neither an arm joint nor tied"):
        coupling(m, ("j1",), int(m.site_bodyid[m.site("tip").id]))


def test_a_protocol_trial_with_the_desktop_arm_picks_a_small_part_and_puts_it_back():
    from autograsp.bench import protocol

    scene, label = protocol._scene(0, 0, "desktop_gripper", None, "realistic", "desktop")
    from autograsp.world.objects import ObjectSpec, PlacementHint

    scene = replace(scene, objects=[ObjectSpec("lego_brick", name="lego_brick", place=PlacementHint(near="belt"))])
    row = protocol.trial(scene)
    assert row["pass"], row["reason"]
    assert row["os"] > 0.5 and row["oe"] > 0.95
    # The desktop arm's gripper opens 27.5 mm: a plum is named too big, not tried.
    plum = replace(scene, objects=[ObjectSpec("plum", name="plum", place=PlacementHint(near="belt"))])
    row = protocol.trial(plum)
    assert not row["pass"] and row["reason"].startswith("no_grasp")


def test_the_protocol_names_an_arm_the_cell_has_not():
    from autograsp.bench import protocol

    with pytest.raises(ConfigError, match="built-in arms panda, desktop"):
        protocol.run(n=1, robot="ur5e", progress=False)
    with pytest.raises(ConfigError, match="unknown arm"):
        benchmark_cell("parallel", 0, "kuka")
    assert RobotSpec(arm="desktop", hand="desktop_gripper").arm == "desktop"
    assert SceneSpec(objects=[], robot=RobotSpec(arm="desktop", hand="desktop_gripper")).robot.hand == "desktop_gripper"
