"""The robot's sensors: each noise model reproduces its configured statistics, is seeded,
and ``exact`` reads the simulation as it is."""

import numpy as np
import pytest

from autograsp.errors import ConfigError
from autograsp.sim.robot import SimRobot
from autograsp.sim.sensors import noisy_depth
from autograsp.sim.simulator import Simulator
from autograsp.world.build import build_world
from autograsp.world.scene import CameraSpec, RobotSpec, SceneSpec, SensorSpec, TableSpec

F = 500.0  # focal length of the synthetic depth images [px]


def _depth(z, spec, seed=0):
    h, w = z.shape
    return noisy_depth(z, F, F, (w - 1) / 2, (h - 1) / 2, spec, np.random.default_rng(seed))


@pytest.mark.parametrize("z0", [0.8, 1.0, 1.5])
def test_depth_noise_grows_with_depth_squared(z0):
    spec = SensorSpec(depth_step_1m=0.0, depth_edge_jump=0.0, depth_grazing_deg=90.0)
    z = _depth(np.full((200, 200), z0, np.float32), spec)
    assert np.all(z > 0)
    assert abs(float(z.mean()) - z0) < 1e-4
    assert float(z.std()) == pytest.approx(spec.depth_std_1m * z0**2, rel=0.03)


def test_depth_is_quantised_to_the_disparity_step():
    spec = SensorSpec(depth_std_1m=0.0, depth_step_1m=0.001, depth_edge_jump=0.0, depth_grazing_deg=90.0)
    z0 = np.linspace(0.9, 1.1, 4000, dtype=np.float32).reshape(40, 100)
    z = _depth(z0, spec).astype(np.float64)
    levels = np.unique(z)
    # About 200 levels between 0.9 and 1.1 m, 1 mm x z^2 apart (disparity steps).
    gaps = np.diff(levels)
    mid = 0.5 * (levels[1:] + levels[:-1])
    assert np.allclose(gaps, 0.001 * mid**2, rtol=0.01)
    assert np.max(np.abs(z - z0)) <= 0.5 * 0.001 * 1.1**2 + 1e-6


def test_pixels_beyond_a_depth_jump_and_at_grazing_angles_read_nothing():
    spec = SensorSpec(depth_std_1m=0.0, depth_step_1m=0.0)
    z = np.full((60, 80), 1.0, np.float32)
    z[:, 40:] = 1.2  # a step away from the camera at column 40
    out = _depth(z, spec)
    assert np.all(out[1:-1, 40] == 0)  # the far side of the jump: the projector's shadow
    assert np.all(out[1:-1, 39] > 0) and np.all(out[1:-1, 41] > 0)
    # A plane seen nearly edge-on reads nothing; the same plane at 45 deg reads.
    h, w = 60, 80
    u = (np.arange(w) - (w - 1) / 2) / F
    for angle, seen in ((45.0, True), (88.0, False)):
        t = np.tan(np.radians(angle))  # z = 1 + t x along the image rows' x
        zz = np.tile((1.0 / (1.0 - t * u)).astype(np.float32), (h, 1))
        zz[zz <= 0] = 0
        inner = _depth(zz, spec)[5:-5, 5:-5]
        assert (np.mean(inner > 0) > 0.99) == seen, angle


def test_sensor_spec_rejects_negative_levels_and_unknown_modes():
    with pytest.raises(ConfigError, match=r"sensors.depth_std_1m: got -0.1; expected a number >= 0"):
        SensorSpec(depth_std_1m=-0.1)
    with pytest.raises(ConfigError, match="sensors.mode: got 'noisy'; allowed: realistic, exact"):
        SensorSpec(mode="noisy")


def _still_robot(mode: str, seed: int = 0, base: str = "fixed") -> tuple[Simulator, SimRobot]:
    scene = SceneSpec(objects=[], bin=None, robot=RobotSpec(head=False, base=base), cameras=[], seed=seed,
                      table=TableSpec(center=(3.0, 3.0)) if base == "mobile" else TableSpec(),
                      sensors=SensorSpec(mode=mode))
    sim = Simulator(build_world(scene))
    return sim, SimRobot(sim)


def _wrench_series(robot, sim, seconds: float) -> np.ndarray:
    out = []
    for _ in range(int(seconds / sim.dt)):
        robot.step()
        out.append(robot.wrench() - sim.wrench())  # the sensor's error
    return np.array(out)


def test_wrist_sensor_noise_bias_and_drift_have_the_configured_size():
    spec = SensorSpec()
    errs, biases, ends = [], [], []
    for seed in range(12):
        sim, robot = _still_robot("realistic", seed)
        e = _wrench_series(robot, sim, 1.0)
        errs.append(e)
        biases.append(e[:20].mean(axis=0))
        ends.append(e[-50:].mean(axis=0) - e[:50].mean(axis=0))
    e = np.concatenate(errs)
    # White noise: the step-to-step difference of the error is sqrt(2) x its std (drift adds
    # 0.05 * sqrt(2 ms) per step, negligible).
    white = np.diff(np.stack(errs), axis=1).reshape(-1, 6).std(axis=0) / np.sqrt(2)
    assert white[:3] == pytest.approx([spec.ft_force_std] * 3, rel=0.05)
    assert white[3:] == pytest.approx([spec.ft_torque_std] * 3, rel=0.05)
    # Bias: drawn once per run with its configured spread (12 runs x 3 axes).
    b = np.array(biases)
    assert 0.5 * spec.ft_bias_force < b[:, :3].std() < 1.6 * spec.ft_bias_force
    # Drift: a random walk, about 0.05 N over a second (12 runs x 3 axes).
    d = np.array(ends)[:, :3].std()
    assert 0.4 * spec.ft_drift_force < d < 1.8 * spec.ft_drift_force
    assert np.isfinite(e).all()


def test_sensor_readings_are_seeded_and_exact_reads_the_simulation():
    runs = []
    for _ in range(2):
        sim, robot = _still_robot("realistic", seed=3)
        runs.append(_wrench_series(robot, sim, 0.1))
    assert np.array_equal(runs[0], runs[1])
    sim, robot = _still_robot("exact")
    assert np.array_equal(_wrench_series(robot, sim, 0.1), np.zeros((50, 6)))
    assert np.array_equal(robot.arm_q(), sim.arm_q())
    sim, robot = _still_robot("realistic")
    q = robot.arm_q()
    res = SensorSpec().encoder_resolution
    assert np.allclose(q / res, np.round(q / res)) and np.max(np.abs(q - sim.arm_q())) <= res / 2 + 1e-12


def test_odometry_drifts_with_the_distance_driven():
    errors = {}
    for mode in ("exact", "realistic"):
        sim, robot = _still_robot(mode, seed=5, base="mobile")
        for k in range(1, 1501):  # 1.5 m along x at 0.5 m/s, then settle
            robot.set_base(min(1.5, k * 0.001), 0.0, 0.0)
            robot.step()
        robot.run(None, 1.5)
        q = sim.data.qpos[[sim.model.joint(j).qposadr[0] for j in sim.world.robot.base_joints]]
        errors[mode] = float(np.hypot(*(robot.base_pose()[:2] - q[:2])))
        assert q[0] > 1.4
    assert errors["exact"] < 1e-9
    # 1 % of the 1.5 m driven at 1 sigma, per axis.
    assert 1e-4 < errors["realistic"] < 4 * 0.01 * 1.5


def test_the_camera_pose_comes_from_the_kinematics_and_its_calibration():
    scene = SceneSpec(objects=[], bin=None, robot=RobotSpec(hand="parallel"), cameras=[CameraSpec("head", "head")])
    sim = Simulator(build_world(scene))
    true = sim.camera("head").X_WC()
    exact = SimRobot(sim, sensors=SensorSpec(mode="exact")).camera("head").X_WC()
    est = SimRobot(sim).camera("head").X_WC()
    assert np.allclose(exact.pos, true.pos, atol=1e-6) and np.allclose(exact.rotation, true.rotation, atol=1e-6)
    off = float(np.linalg.norm(est.pos - true.pos))
    assert 1e-5 < off < 0.005  # the calibration's error: 0.5 mm per axis at 1 sigma, and the encoders'


def test_the_colour_image_has_the_cameras_noise_and_exact_reads_the_render():
    scene = SceneSpec(objects=[], bin=None, robot=RobotSpec(hand="parallel"), cameras=[CameraSpec("head", "head")])
    sim = Simulator(build_world(scene))
    cam = SimRobot(sim).camera("head")
    a, b = cam.rgb().astype(float), cam.rgb().astype(float)
    clean = sim.camera("head").rgb().astype(float)
    mid = (clean > 20) & (clean < 235)  # (clipped at 0 and 255)
    assert abs(float(np.std((a - clean)[mid])) - SensorSpec().rgb_std) < 0.3
    assert not np.array_equal(a, b)
    exact = SimRobot(sim, sensors=SensorSpec(mode="exact")).camera("head")
    assert np.array_equal(exact.rgb(), sim.camera("head").rgb())
