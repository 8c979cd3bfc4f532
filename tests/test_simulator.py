"""Simulator: commands, sensors (F/T weight, knuckles), determinism, robots."""

import numpy as np
import pytest

from autograsp.behaviors.oracle_pick import OraclePicker
from autograsp.control.joint import JointPD
from autograsp.control.trajectory import JointTrajectory
from autograsp.errors import CommandError, ConfigError, UnknownNameError
from autograsp.sim.robot import SimRobot
from autograsp.sim.sensors import WrenchNoise
from autograsp.sim.simulator import Simulator
from autograsp.world.build import build_world
from autograsp.world.objects import ObjectSpec, PlacementHint
from autograsp.world.scene import ExternalArm, RobotSpec, SceneSpec, default_scene
from conftest import settled


def test_panda_kinematics_and_limits():
    sim = Simulator(build_world(SceneSpec(robot=RobotSpec(head=False), cameras=[])))
    np.testing.assert_allclose(sim.torque_limits[:, 1], [87, 87, 87, 87, 12, 12, 12])
    np.testing.assert_allclose(sim.arm_limits[3], [-3.0718, -0.0698])
    # Zero configuration: flange straight above the base at d1 + d3 + d5 - ... (DH chain).
    sim.data.qpos[sim.arm_qadr] = 0.0
    import mujoco

    mujoco.mj_kinematics(sim.model, sim.data)
    flange = sim.data.site("arm/flange").xpos - sim.data.site("arm_mount").xpos
    np.testing.assert_allclose(flange, [0.088, 0.0, 0.333 + 0.316 + 0.384 - 0.107 - 0.012], atol=1e-9)


def test_non_finite_arm_command_is_rejected():
    sim = Simulator(build_world(SceneSpec(robot=RobotSpec(head=False), cameras=[])))
    with pytest.raises(CommandError, match="non-finite"):
        sim.set_arm_torque(np.array([0, 0, np.nan, 0, 0, 0, 0]))
    with pytest.raises(CommandError, match=r"expected \(7,\)"):
        sim.set_arm_torque(np.zeros(3))
    with pytest.raises(CommandError, match="non-finite"):
        sim.step(lambda s: np.full(7, np.inf))
    with pytest.raises(CommandError, match="finite"):
        sim.set_hand([np.nan, 0, 0])


def test_hold_with_exact_feedforward_stays_put():
    sim, ctl = settled(SceneSpec(robot=RobotSpec(head=False), cameras=[]))
    q0 = sim.arm_q()
    sim.run(ctl, 1.0)
    assert np.abs(sim.arm_q() - q0).max() < 1e-3


def test_same_seed_same_trajectory():
    def run():
        sim = Simulator(build_world(default_scene(seed=3, n_objects=4)))
        ctl = JointPD(sim)
        q0 = sim.arm_q()
        ctl.follow(JointTrajectory.through(np.array([q0, q0 + [0.3, 0.2, -0.2, 0.3, 0.2, -0.3, 0.4]])), sim.t)
        out = []
        sim.run(ctl, 0.6, on_step=lambda s: out.append(s.data.qpos.copy()))
        return np.array(out)

    a, b = run(), run()
    assert np.array_equal(a, b)
    assert np.abs(a[-1] - a[0]).max() > 0.1  # it did move


@pytest.fixture(scope="module", params=["parallel", "three_finger"])
def held(request):
    """A 0.5 kg box grasped and lifted 15 cm by each hand (oracle pick steps)."""
    box = ObjectSpec(kind="box", size=(0.05, 0.05, 0.08), mass=0.5, name="payload",
                     place=PlacementHint(x=0.45, y=0.05, yaw=0.0))
    sim, _ = settled(SceneSpec(objects=[box], robot=RobotSpec(hand=request.param, head=False), cameras=[]))
    p = OraclePicker(sim, np.random.default_rng(0))
    p.wait(0.3)
    before = {"wrench": sim.wrench(), "knuckle": sim.knuckle_torques()}
    assert p.grasp_and_lift("payload").success
    p.wait(0.5)
    return sim, p, before


def test_ft_sensor_reads_the_weight_of_a_held_object(held):
    sim, _, before = held
    assert sim.object_pose("payload").pos[2] > sim.world.scene.table.top_z + 0.12  # lifted
    # At rest the sensor carries the weight of everything below it: hand (+ object).
    # Norms, because the hand's orientation differs between the two readings.
    hand_mass = sim.model.body_subtreemass[sim.model.body("arm/ft_sensor").id]
    assert np.linalg.norm(before["wrench"][:3]) == pytest.approx(hand_mass * 9.81, rel=0.02)
    assert np.linalg.norm(sim.wrench()[:3]) - np.linalg.norm(before["wrench"][:3]) == pytest.approx(0.5 * 9.81, rel=0.05)


def test_knuckle_torques_show_the_grasp(held):
    sim, _, before = held
    if sim.world.robot.hand.kind != "three_finger":
        assert sim.knuckle_torques().shape == (0,)
        return
    assert np.all(np.abs(before["knuckle"]) < 0.02)
    assert np.all(np.abs(sim.knuckle_torques()) > 0.05)


def test_wrench_noise_bias_and_drift_are_seeded():
    noise = WrenchNoise(force_std=0.2, torque_std=0.01, bias=(1.0, 0, 0, 0, 0, 0), drift_std=0.5)
    sims = [SimRobot(Simulator(build_world(SceneSpec(robot=RobotSpec(head=False), cameras=[]))), ft_noise=noise)
            for _ in range(2)]
    readings = []
    for s in sims:
        r = []
        for _ in range(50):
            s.step(n=10)
            r.append(s.wrench())
        readings.append(np.array(r))
    assert np.array_equal(readings[0], readings[1])
    exact = Simulator(build_world(SceneSpec(robot=RobotSpec(head=False), cameras=[])))
    exact.step(n=500)
    assert not np.allclose(readings[0][-1], exact.wrench())


def test_unknown_hand_is_named():
    with pytest.raises(UnknownNameError, match="unknown hand 'claw'; known hands are three_finger, parallel"):
        RobotSpec(hand="claw")


def test_mobile_base_moves():
    sim, ctl = settled(SceneSpec(robot=RobotSpec(base="mobile", head=False), cameras=[]))
    sim.set_base(0.1, 0.05, 0.0)
    sim.run(ctl, 2.0)
    p = sim.data.body("base").xpos
    np.testing.assert_allclose(p[:2], [0.1, 0.05], atol=0.01)


def test_external_arm_from_mjcf(tmp_path, request):
    src = (request.config.rootpath / "src/autograsp/robots/assets/panda.xml").read_text()
    (tmp_path / "my_arm.xml").write_text(src.replace('"joint', '"j'))
    ext = ExternalArm(mjcf="my_arm.xml", joints=tuple(f"j{i}" for i in range(1, 8)),
                      actuators=tuple(f"j{i}" for i in range(1, 8)), mount_site="flange",
                      home=(0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.78), ft_force="ft_force", ft_torque="ft_torque")
    scene = SceneSpec(robot=RobotSpec(external_arm=ext, head=False), cameras=[], base_dir=str(tmp_path))
    sim, ctl = settled(scene)
    assert sim.world.robot.arm_joints[0] == "arm/j1"
    np.testing.assert_allclose(sim.arm_q(), ext.home, atol=2e-3)
    bad = ExternalArm(mjcf="my_arm.xml", joints=("elbow",), actuators=("j1",), mount_site="flange")
    with pytest.raises(UnknownNameError, match="no joint named 'elbow'"):
        build_world(SceneSpec(robot=RobotSpec(external_arm=bad, head=False), cameras=[], base_dir=str(tmp_path)))
    with pytest.raises(ConfigError, match="no such file"):
        build_world(SceneSpec(robot=RobotSpec(external_arm=ExternalArm(mjcf="nope.xml", joints=("a",), actuators=("a",),
                                                                          mount_site="x"), head=False)))


def test_release_opens_wider_than_open_and_spreads():
    sim, ctl = settled(SceneSpec(robot=RobotSpec(hand="three_finger", head=False), cameras=[]))
    sim.open_hand()
    sim.run(ctl, 0.8)
    q_open = sim.hand_q()[0::2]  # proximal joints
    sim.release_hand()
    sim.run(ctl, 0.8)
    assert np.all(sim.hand_q()[0::2] < q_open - 0.2)
    spread = sim.data.joint("hand/f1_spread").qpos[0]
    assert spread == pytest.approx(sim.world.robot.hand.release_spread, abs=0.05)


def test_a_light_object_pressed_hard_sinks_no_deeper_than_a_heavy_one():
    # MuJoCo's soft contact is stiff per unit of mass: with one time constant for every
    # object, a 16 g brick pressed at 15 N sank 8 mm into the table.
    import mujoco

    bricks = [ObjectSpec(kind="box", size=(0.028, 0.014, 0.01), mass=m, name=f"b{i}",
                         place=PlacementHint(x=0.4, y=-0.2 + 0.1 * i, yaw=0.0)) for i, m in enumerate((0.016, 0.5))]
    sim, _ = settled(SceneSpec(objects=bricks, bin=None, robot=RobotSpec(hand="parallel", head=False), cameras=[]))
    rest = {b.name: sim.object_pose(b.name).pos[2] for b in bricks}
    for b in bricks:
        bid = mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_BODY, b.name)
        sim.data.xfrc_applied[bid, 2] = -15.0
    for _ in range(250):
        sim.step()
    sink = {b.name: rest[b.name] - sim.object_pose(b.name).pos[2] for b in bricks}
    assert 0 < sink["b0"] < 0.0015 and 0 < sink["b1"] < 0.0015, sink
    assert sink["b0"] < 2.5 * sink["b1"], sink


def test_the_parallel_gripper_moves_at_its_firmware_speed():
    sim = Simulator(build_world(SceneSpec(bin=None, robot=RobotSpec(hand="parallel"))))
    ctl = JointPD(sim)
    ctl.hold(sim.arm_q())
    speed = sim.world.robot.hand.ctrl_speed
    assert speed == pytest.approx(0.15)
    sim.close_hand()
    sim.step(ctl, 100)  # 0.2 s: the command has moved 3 cm of the 8, the fingers follow it
    cmd = float(sim.data.ctrl[sim.hand_act][0])
    assert cmd == pytest.approx(0.08 - speed * 100 * sim.dt, abs=1e-9)
    width = float(sim.hand_q().sum())
    assert 0.045 < width < 0.06
    sim.step(ctl, 500)  # then it reaches the command and stays
    assert float(sim.data.ctrl[sim.hand_act][0]) == 0.0 and float(sim.hand_q().sum()) < 0.002
    sim.open_hand()
    sim.step(ctl, 50)
    assert float(sim.data.ctrl[sim.hand_act][0]) == pytest.approx(speed * 50 * sim.dt, abs=1e-9)


def test_a_tendon_hand_names_the_largest_force_its_tendons_give():
    from autograsp.primitives.robot import Robot

    sim = Simulator(build_world(SceneSpec(bin=None, robot=RobotSpec(hand="three_finger"))))
    hand = Robot(SimRobot(sim)).hand
    lim = hand.force_limit()
    assert 5 < lim < 40
    hand.close_with_force(0.99 * lim)  # within: accepted
    with pytest.raises(CommandError, match="tendon gives at most"):
        hand.close_with_force(1.02 * lim)
    assert hand.force_limit(pinch=True) >= lim  # the thumb, pressing hardest, left out
