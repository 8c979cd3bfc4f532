"""Cameras: intrinsics, depth of the table, planar table cloud, depth noise."""

import numpy as np
import pytest

from autograsp.sim.camera import Intrinsics, depth_to_points
from autograsp.world.objects import ObjectSpec, PlacementHint
from autograsp.world.scene import CameraSpec, RobotSpec, SceneSpec
from conftest import settled


@pytest.fixture(scope="module")
def sim():
    scene = SceneSpec(objects=[ObjectSpec(kind="box", size=(0.04, 0.04, 0.04), place=PlacementHint(x=0.3, y=0.2))],
                      bin=None, robot=RobotSpec(head=True),
                      cameras=[CameraSpec(name="top", mount="top"), CameraSpec(name="head", mount="head"),
                               CameraSpec(name="noisy", mount="top", depth_noise=0.003)])
    s, _ = settled(scene)
    return s


def test_intrinsics_from_fovy():
    K = Intrinsics.from_fovy(640, 480, 90.0)
    assert K.fy == pytest.approx(240.0) and K.fx == pytest.approx(240.0)
    assert (K.cx, K.cy) == (319.5, 239.5)


def test_known_point_projects_to_expected_pixel(sim):
    cam = sim.camera("head")
    X = cam.X_WC()
    box = sim.object_pose(sim.object_names[0]).pos + [0, 0, 0.02]  # centre of the top face
    p_C = X.rotation.T @ (box - X.pos)
    u, v = cam.intrinsics.project(p_C[None])[0]
    depth = cam.depth()
    # The pixel the box top projects to sees a surface at the box top's depth.
    assert depth[int(round(v)), int(round(u))] == pytest.approx(p_C[2], abs=0.004)
    # And the rendered image has the box's colour there.
    rgb = cam.rgb()
    r, g, b = rgb[int(round(v)), int(round(u))].astype(int)
    assert r > g and r > b


def test_table_depth_matches_its_height(sim):
    cam = sim.camera("top")
    d = cam.depth()
    # The top camera hangs 1.0 m above the table's centre, looking straight down.
    assert d[240, 320] == pytest.approx(1.0, abs=1e-3)


def test_table_point_cloud_is_planar_at_table_height(sim):
    cam = sim.camera("top")
    pts = cam.point_cloud()
    t = sim.world.scene.table
    lo, hi = t.xy_bounds()
    on_table = pts[(pts[:, 0] > lo[0] + 0.05) & (pts[:, 0] < hi[0] - 0.05) &
                   (pts[:, 1] > lo[1] + 0.05) & (pts[:, 1] < hi[1] - 0.05) & (np.abs(pts[:, 2] - t.top_z) < 0.01)]
    assert len(on_table) > 10000
    A = np.c_[on_table[:, :2], np.ones(len(on_table))]
    coef, *_ = np.linalg.lstsq(A, on_table[:, 2], rcond=None)
    resid = on_table[:, 2] - A @ coef
    assert np.abs(coef[:2]).max() < 1e-3  # horizontal
    assert coef[2] == pytest.approx(t.top_z, abs=1e-3)
    assert resid.std() < 5e-4


def test_depth_noise_grows_with_depth_and_is_seeded(sim):
    clean = sim.camera("top").depth()
    noisy = sim.camera("noisy").depth()
    valid = clean > 0
    err = (noisy - clean)[valid]
    scaled = err / clean[valid] ** 2  # the model: std = depth_noise * depth^2
    assert scaled.std() == pytest.approx(0.003, rel=0.05)
    assert abs(scaled.mean()) < 1e-4
    assert np.array_equal(noisy, sim.camera("noisy").depth()) is False  # fresh noise each frame


def test_depth_to_points_skips_invalid():
    K = Intrinsics.from_fovy(4, 4, 90.0)
    d = np.ones((4, 4), np.float32)
    d[0, 0] = 0
    d[1, 1] = np.nan
    pts, valid = depth_to_points(d, K)
    assert len(pts) == 14 and not valid[0, 0] and not valid[1, 1]


def test_unknown_camera_lists_known(sim):
    from autograsp.errors import UnknownNameError

    with pytest.raises(UnknownNameError, match="it has top, head, noisy"):
        sim.camera("side")


def test_a_video_that_caught_no_frame_writes_nothing_and_says_nothing(sim, tmp_path, capfd):
    from autograsp.sim.video import VideoRecorder

    rec = VideoRecorder(sim, tmp_path / "v.mp4", camera="top", fps=20, width=64, height=48)
    rec.close(keep=True)  # a run that failed before its first frame
    assert not list(tmp_path.iterdir())
    assert "No frames" not in capfd.readouterr().out
    rec = VideoRecorder(sim, tmp_path / "v.mp4", camera="top", fps=20, width=64, height=48)
    rec.capture()
    rec.close(keep=True)
    assert [p.name for p in tmp_path.iterdir()] == ["v.mp4"]
