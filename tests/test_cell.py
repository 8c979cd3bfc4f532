"""Seed 003's benchmarking cell: the conveyor's moves, the beam's length, the load cells'
weight and centre of gravity, the preset."""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from autograsp.errors import ConfigError, PlacementError
from autograsp.sim.conveyor import Conveyor
from autograsp.sim.settle import settle
from autograsp.sim.simulator import Simulator
from autograsp.world.build import build_world
from autograsp.world.conveyor import ConveyorSpec
from autograsp.world.objects import ObjectSpec, PlacementHint
from autograsp.world.scene import benchmark_cell, load_scene

ROOT = Path(__file__).resolve().parents[1]


def _cell(*objects, **conveyor):
    scene = benchmark_cell()
    scene = replace(scene, objects=list(objects), conveyor=replace(scene.conveyor, **conveyor))
    sim = Simulator(build_world(scene))
    settle(sim, None)
    return sim


def test_the_preset_file_is_the_cell():
    assert replace(load_scene(ROOT / "scenes" / "benchmark_cell.yaml"), base_dir=None) == benchmark_cell()


def test_the_beam_measures_a_box_and_the_belt_stops_it_at_the_image_centre():
    # 7 cm along the belt, 4 cm across, 3 cm high, dropped square on the far end.
    box = ObjectSpec("box", name="b", size=(0.04, 0.07, 0.03), mass=0.2, place=PlacementHint(x=0.5, y=1.0, yaw=0.0))
    sim = _cell(box)
    c = sim.conveyor
    feed = c.feed()
    assert feed.length == pytest.approx(0.07, abs=0.001)  # the beam's steps, not the box's size
    assert feed.n_s - feed.n_i == pytest.approx(0.07 / c.spec.step, abs=12)
    y = sim.object_pose("b").pos[1]
    assert abs(y - c.spec.vision_y) < 0.004  # seed 003 Table 5: +-0.5 mm; the belt's start lags it
    # Out to the robot and back: the same spot.
    c.move(-c.spec.transfer)
    assert sim.object_pose("b").pos[1] == pytest.approx(y - c.spec.transfer, abs=0.001)
    c.move(c.spec.transfer)
    assert sim.object_pose("b").pos[1] == pytest.approx(y, abs=0.0005)
    # The belt stopped where the beam said, in whole motor steps: N_s + N_step past the start.
    assert c.steps == -(feed.n_s + feed.n_step)


def test_a_ball_rides_with_the_belt_instead_of_rolling_back_on_it():
    ball = ObjectSpec("ball", name="o", size=(0.035,), mass=0.1, place=PlacementHint(x=0.5, y=1.0, yaw=0.0))
    sim = _cell(ball)
    y0 = sim.object_pose("o").pos[1]
    sim.conveyor.move(-0.3)
    assert sim.object_pose("o").pos[1] == pytest.approx(y0 - 0.3, abs=0.005)


def test_the_load_cells_weigh_a_mass_and_find_its_centre_of_gravity():
    at = (0.53, 0.4)
    box = ObjectSpec("box", name="b", size=(0.05, 0.05, 0.05), mass=0.13363, place=PlacementHint(x=at[0], y=at[1], yaw=0.0))
    sim = _cell(box)
    c = sim.conveyor
    w = c.weights(samples=20)
    assert w.sum() == pytest.approx(133.63, abs=0.3)  # seed 003 Table 6: +-0.1 g
    cx, cy = c.coefficients(w)
    cells = c.spec.load_cells
    # coeff x = (RF + RR) / total grows linearly from the left cells to the right ones.
    x = cells[2, 0] + cx * (cells[0, 0] - cells[2, 0])
    y = cells[1, 1] + cy * (cells[0, 1] - cells[1, 1])
    assert abs(x - at[0]) < 0.002 and abs(y - at[1]) < 0.002
    assert np.all(w > 0)
    # Nothing on the belt: a total that cannot give a centre of gravity.
    with pytest.raises(ValueError, match="nothing on the belt"):
        Conveyor.coefficients(np.zeros(4))


def test_an_object_too_low_for_the_beam_is_named():
    plate = ObjectSpec("box", name="p", size=(0.06, 0.06, 0.0015), mass=0.02, place=PlacementHint(x=0.5, y=1.0, yaw=0.0))
    sim = _cell(plate, beam_heights=(0.004,))
    with pytest.raises(PlacementError, match="never saw the object"):
        sim.conveyor.feed()


def test_an_object_too_wide_for_the_rails_is_not_dropped():
    wide = ObjectSpec("box", name="w", size=(0.22, 0.22, 0.02), mass=0.2, place=PlacementHint(near="belt"))
    with pytest.raises(PlacementError, match="guard rails"):
        build_world(replace(benchmark_cell(), objects=[wide]))


def test_bad_conveyor_settings_are_named():
    with pytest.raises(ConfigError, match="rail_gap"):
        ConveyorSpec(rail_gap=0.3)
    with pytest.raises(ConfigError, match="y_range"):
        ConveyorSpec(y_range=(0.0, 0.2))
    with pytest.raises(ConfigError, match="beam_heights"):
        ConveyorSpec(beam_heights=(0.5,))
    with pytest.raises(ConfigError, match="robot_y"):
        ConveyorSpec(robot_y=0.5)
    with pytest.raises(ConfigError, match="inside the table"):
        build_world(replace(benchmark_cell(), conveyor=ConveyorSpec(x=0.8)))


def test_the_measurement_error_of_vision_and_belt_is_small_and_an_exact_grasp_passes():
    from autograsp.bench import protocol_error

    rows = {r["kind"]: r for r in protocol_error._measure(2, 0, "parallel", "realistic")}  # the capsule
    assert rows["vision"]["object"] == "capsule"
    os_v, oe_v = rows["vision"]["scores"]
    assert 1 - os_v < 0.005 and 1 - oe_v < 0.001
    assert 1 - rows["belt"]["scores"][0] < 0.01
    assert abs(rows["vision"]["centring_error_mm"]) < 4 and abs(rows["vision"]["weight_error_g"]) < 0.5
    robot = rows["robot"]
    assert robot["pass"], robot["reason"]
    assert 0.5 < robot["scores"][0] <= 1.0


def test_the_cell_calibration_fits_vision_to_robot_and_the_load_cells():
    from autograsp.bench import calibration

    m, cfg, rows = calibration.run(n=4, progress=False)
    assert m["vision_robot_residual_mm"] < 0.5  # seed 003 Table 8: +-0.24 mm
    assert abs(m["rotation_offset_deg"]) < 1.0  # the camera's image u runs along the belt
    assert abs(m["mm_per_px"] - m["mm_per_px_true"]) < 0.03 * m["mm_per_px_true"]
    assert m["cog_residual_mm"] < 1.5 and m["weight_error_g"] < 0.3  # seed 003 Tables 6-7: 0.6 mm, 0.1 g
    assert m["bed_height_residual_mm"] < 0.5
    assert len([r for r in rows if r["case"].startswith("disc")]) == 4
    with pytest.raises(ConfigError, match="at least 4 discs"):
        calibration.run(n=3)


def test_a_trial_is_filmed_on_request_and_bad_trial_lists_are_named(tmp_path):
    from autograsp.bench import protocol

    scene, _ = protocol._scene(4, 0, "parallel", None, "realistic")  # a box
    path = tmp_path / "t.mp4"
    filmed = protocol.trial(scene, hold_s=0.5, video=path)
    plain = protocol.trial(scene, hold_s=0.5)
    assert path.stat().st_size > 10_000
    # Filming does not change the trial.
    assert (filmed["pass"], filmed["os"], filmed["mask_px_post"]) == (plain["pass"], plain["os"], plain["mask_px_post"])
    assert not list(tmp_path.glob(".*part*"))  # no half-written file left
    with pytest.raises(ConfigError, match="trial indices"):
        protocol._video_paths("a,b", 4, tmp_path)
    with pytest.raises(ConfigError, match="outside the study"):
        protocol._video_paths("0,9", 4, tmp_path)
    assert protocol._video_paths("2", 4, tmp_path) == {2: str(tmp_path / "protocol-videos" / "trial-0002.mp4")}
