"""Control: the robot model's inverse dynamics, joint, Cartesian/force and finger control."""

import mujoco
import numpy as np
import pytest

from autograsp.bench.control import DOWN, finger_force
from autograsp.control.base import Payload
from autograsp.control.cartesian import CartesianController, CartesianGains, GainSchedule, dls_pinv, task_frame
from autograsp.control.joint import JointPD, low_gains
from autograsp.control.model import RobotModel
from autograsp.errors import CommandError, ConfigError
from autograsp.sim.robot import SimRobot
from autograsp.sim.simulator import Simulator
from autograsp.spatial import Pose
from autograsp.world.build import build_world
from autograsp.world.scene import RobotSpec, SceneSpec, TableSpec
from conftest import settled


@pytest.fixture(scope="module")
def free_world():
    return build_world(SceneSpec(table=TableSpec(center=(3.0, 3.0)), bin=None, robot=RobotSpec(head=False), cameras=[]))


def test_feedforward_matches_mujoco_inverse_dynamics(free_world):
    sim, model = Simulator(free_world), RobotModel(free_world)
    m, d = sim.model, sim.data
    rng = np.random.default_rng(0)
    M = np.zeros((m.nv, m.nv))
    for _ in range(5):
        d.qpos[sim.arm_qadr] = rng.uniform(sim.arm_limits[:, 0], sim.arm_limits[:, 1])
        d.qvel[sim.arm_dadr] = rng.normal(size=7)
        qdd = rng.normal(size=7)
        mujoco.mj_forward(m, d)
        mujoco.mj_fullM(m, d, M)
        a = np.zeros(m.nv)
        a[sim.arm_dadr] = qdd
        expected = (M @ a + d.qfrc_bias - d.qfrc_passive)[sim.arm_dadr]
        model.set_state(d.qpos, d.qvel)
        np.testing.assert_allclose(model.inverse(qdd), expected, atol=1e-9)


def test_mass_scale_scales_link_masses(free_world):
    exact, heavy = RobotModel(free_world), RobotModel(free_world, mass_scale=1.1)
    b = exact.model.joint("arm/joint4").bodyid[0]
    assert heavy.model.body_mass[b] == pytest.approx(1.1 * exact.model.body_mass[b])
    with pytest.raises(ConfigError, match="mass_scale"):
        RobotModel(free_world, mass_scale=-1.0)


def test_gravity_only_hold_drifts_less_than_a_millimetre(free_world):
    sim = Simulator(free_world)
    ctl = JointPD(sim, kp=0.0, kd=0.0, model=RobotModel(free_world))
    ctl.hold(sim.arm_q())
    p0 = sim.tcp_pose().pos
    sim.run(ctl, 2.0)
    assert np.linalg.norm(sim.tcp_pose().pos - p0) < 1e-3


def test_low_gains_give_the_asked_rise_time(free_world):
    sim = Simulator(free_world)
    model = RobotModel(free_world)
    q0 = sim.arm_q()
    kp, kd = low_gains(model, q0, rise_time=0.25)
    ctl = JointPD(sim, kp, kd, model=model)
    step = q0.copy()
    step[3] += 0.1
    ctl.hold(step)
    t0, out = sim.t, []
    sim.run(ctl, 0.6, on_step=lambda s: out.append((s.t - t0, s.arm_q()[3] - q0[3])))
    t, x = np.array(out).T
    rise = t[np.argmax(x >= 0.09)] - t[np.argmax(x >= 0.01)]
    assert 0.15 < rise < 0.35
    assert x.max() < 0.1 * 1.05  # at most a few percent overshoot: (over)critically damped


def test_dls_pinv_is_finite_at_a_singularity():
    J = np.array([[1.0, 0, 0], [0, 0, 0], [0, 0, 1e-12]])
    P = dls_pinv(J)
    assert np.all(np.isfinite(P)) and np.abs(P).max() < 1e3


def test_cartesian_command_finite_in_singular_configuration(free_world):
    sim = Simulator(free_world)
    sim.data.qpos[sim.arm_qadr] = [0.0, 0.0, 0.0, -0.0698, 0.0, 0.0, 0.0]  # arm stretched out
    mujoco.mj_forward(sim.model, sim.data)
    model = RobotModel(free_world)
    cc = CartesianController(sim, JointPD(sim, *low_gains(model, sim.arm_q()), model=model), model)
    X = cc.pose()
    cc.set_target(Pose(X.pos + [0.05, 0.05, -0.05], X.quat))
    for _ in range(50):
        sim.step(cc)
    assert np.all(np.isfinite(cc.last_tau)) and np.all(np.isfinite(sim.arm_q()))


@pytest.fixture(scope="module")
def pressing():
    sim, ctl = settled(SceneSpec(bin=None, robot=RobotSpec(hand="parallel", head=False), cameras=[]))
    from autograsp.behaviors.oracle_pick import OraclePicker

    p = OraclePicker(sim, np.random.default_rng(0))
    top = sim.world.scene.table.top_z
    r = p._solve(Pose.from_pos_mat(np.array([0.4, 0.0, top + 0.025]), DOWN), p.ready_q())
    p.move([r.q])
    sim.close_hand()
    p.wait(0.5)
    model = RobotModel(sim.world)
    cc = CartesianController(sim, JointPD(sim, *low_gains(model, sim.arm_q()), model=model), model,
                             gains=CartesianGains(force=(False, False, True, False, False, False)))
    return sim, cc


def test_force_control_reaches_the_set_force_on_a_flat_surface(pressing):
    sim, cc = pressing
    X0 = cc.pose()
    cc.set_target(X0, force=np.array([0, 0, 10.0, 0, 0, 0]))
    log = []

    def on_step(s):
        log.append(s.normal_force("table"))

    sim.run(cc, 2.0, on_step=on_step)
    late = np.array(log[-250:])
    assert late.mean() == pytest.approx(10.0, abs=0.5)  # contact force, from the simulator
    assert cc.measured_force()[2] == pytest.approx(10.0, abs=1.0)  # what the wrist sensor says
    assert np.linalg.norm(cc.last_pose_error[:2]) < 0.002  # x, y stay put


def test_gain_schedule_switches_selection_at_its_time():
    base = CartesianGains()
    press = CartesianGains(force=(False, False, True, False, False, False), k_pp=(100.0,) * 6)
    sched = GainSchedule().add(1.0, press, ramp=0.5)
    sel, k_pp, *_ = sched.at(0.99, base)
    assert not sel.any() and k_pp[0] == 800.0
    sel, k_pp, *_ = sched.at(1.25, base)
    assert sel[2] and not sel[0] and k_pp[0] == pytest.approx(450.0)  # halfway through the ramp
    sel, k_pp, *_ = sched.at(2.0, base)
    assert k_pp[0] == pytest.approx(100.0)
    with pytest.raises(ConfigError, match="before the previous step"):
        sched.add(0.5, base)


def test_fingers_close_with_force_and_stop_on_the_object():
    err, stopped, forces, touch = finger_force(5.0)
    assert stopped
    # The tactile trim brings every finger to the set force (eq. 2 alone is ~0.3 N off).
    assert err < 0.3, forces


    # The pads read what the fingers press with.
    np.testing.assert_allclose(touch, forces, atol=1e-6)


def test_parallel_gripper_has_no_tactile_pads():
    world = build_world(SceneSpec(bin=None, robot=RobotSpec(hand="parallel", head=False), cameras=[]))
    assert Simulator(world).finger_touch().shape == (0,)


def test_a_weighed_payload_is_compensated_by_the_robots_own_joint_controller(free_world):
    # 2 kg hung at the hand (an external force at its body's centre, off the tcp):
    # uncompensated, the arm sags 0.02 rad from where it holds; told the mass and its centre
    # (``Robot.carry``), it holds within a milliradian, and let go (0 kg) it sags again.
    from autograsp.primitives.robot import Robot

    sim = Simulator(free_world)
    robot = Robot(SimRobot(sim))
    body = sim.model.site_bodyid[sim.model.site(sim.world.robot.tcp_site).id]
    mujoco.mj_forward(sim.model, sim.data)
    q0 = sim.arm_q().copy()
    X = robot.tcp()
    com_E = X.rotation.T @ (sim.data.xipos[body] - X.pos)

    def sag(mass: float) -> float:
        robot.carry(mass, com_E)
        robot.hold(q0)
        sim.data.xfrc_applied[body, 2] = -2.0 * 9.81
        robot.run(1.5)
        return float(np.max(np.abs(sim.arm_q() - q0)))

    loose = sag(0.0)
    held = sag(2.0)
    assert loose > 0.01, loose
    assert held < 1e-3, held
    assert sag(0.0) > 0.01


def test_bad_gains_and_targets_are_named(free_world):
    sim = Simulator(free_world)
    with pytest.raises(ConfigError, match=r"kp: shape \(3,\)"):
        JointPD(sim, kp=np.ones(3))
    with pytest.raises(ConfigError, match="gains must be finite and >= 0"):
        JointPD(sim, kd=-1.0)
    ctl = JointPD(sim)
    with pytest.raises(CommandError, match="every entry must be finite"):
        ctl.hold(np.full(7, np.nan))
    bad = sim.arm_q()
    bad[3] = 0.5
    with pytest.raises(ConfigError, match=r"joint 4 target 0.5000 rad is outside its range \[-3.0718, -0.0698\]"):
        ctl.hold(bad)
    with pytest.raises(ConfigError, match="unit quaternion"):
        task_frame(quat=(1.0, 1.0, 0.0, 0.0))
    with pytest.raises(ConfigError, match="needs the controller's model"):
        JointPD(sim, payload=Payload(1.0))
    with pytest.raises(ConfigError, match="payload.mass"):
        Payload(-1.0)
    with pytest.raises(ConfigError, match="expected 6"):
        CartesianGains(force=(True,))


def test_finger_controller_rejects_wrong_hand_and_impossible_force(free_world):
    from autograsp.control.fingers import FingerController, GripperController

    with pytest.raises(ConfigError, match="drives the three_finger hand"):
        FingerController(SimRobot(Simulator(build_world(SceneSpec(robot=RobotSpec(hand="parallel", head=False),
                                                                  cameras=[])))))
    sim = SimRobot(Simulator(free_world))
    fc = FingerController(sim)
    with pytest.raises(CommandError, match="the tendon gives at most"):
        fc.set_force(100.0)
    with pytest.raises(CommandError, match=">= 0 N"):
        fc.set_force(-1.0)
    with pytest.raises(ConfigError, match="drives the parallel gripper"):
        GripperController(sim)


def test_the_hand_knows_how_far_below_its_tcp_it_reaches_open_and_closed():
    # From the finger encoders and the hand's geometry: the three-finger hand open reaches
    # 1-3 cm below its tcp; closed, its fingers curl up past it (the slides poke further).
    from autograsp.primitives.robot import Robot
    from autograsp.skills.slide_away import close_to_press

    sim = Simulator(build_world(SceneSpec(table=TableSpec(center=(3.0, 3.0)), bin=None,
                                          robot=RobotSpec(hand="three_finger", head=False), cameras=[])))
    robot = Robot(SimRobot(sim))
    robot.hand.open()
    robot.run(1.0)
    opened = robot.hand_reach()
    close_to_press(robot)
    closed = robot.hand_reach()
    assert 0.01 < opened < 0.03, opened
    assert closed < -0.03, closed
