"""Perception: plane, clusters and primitive fits from rendered depth; bad input."""

import mujoco
import numpy as np
import pytest

from autograsp.control.joint import JointPD
from autograsp.errors import ConfigError
from autograsp.perception.pipeline import Perceiver
from autograsp.perception.scene import SceneDescription, ShapeSpec, load_description, parse
from autograsp.sim.robot import SimRobot
from autograsp.sim.settle import settle
from autograsp.sim.simulator import Simulator
from autograsp.world.build import build_world
from autograsp.world.objects import ObjectSpec, PlacementHint
from autograsp.world.scene import CameraSpec, RobotSpec, SceneSpec, SensorSpec


def _view(objects, noise=0.0015, sensors="realistic"):
    """A settled scene and its perceiver; ``sensors="exact"``: Gaussian depth noise alone
    (no missing pixels, quantisation or calibration error)."""
    scene = SceneSpec(objects=objects, bin=None, robot=RobotSpec(hand="parallel"),
                      cameras=[CameraSpec(name="head", mount="head", depth_noise=noise)],
                      sensors=SensorSpec(mode=sensors))
    sim = Simulator(build_world(scene))
    ctl = JointPD(sim)
    ctl.hold(np.array(sim.world.robot.home))
    settle(sim, ctl)
    return sim, Perceiver(SimRobot(sim))


def _nearest(result, xy):
    return min(result.objects, key=lambda e: np.linalg.norm(e.pose.pos[:2] - np.asarray(xy)))


@pytest.fixture(scope="module")
def three():
    objs = [ObjectSpec(kind="box", size=(0.06, 0.04, 0.08), name="b", place=PlacementHint(x=0.45, y=0.12, yaw=0.3)),
            ObjectSpec(kind="cylinder", size=(0.03, 0.10), name="c", place=PlacementHint(x=0.5, y=-0.12)),
            ObjectSpec(kind="ball", size=(0.03,), name="s", place=PlacementHint(x=0.35, y=-0.02))]
    sim, per = _view(objs)
    res, depth = per.look()
    return sim, per, res, depth


def test_plane_is_the_table_top(three):
    _, _, res, _ = three
    assert res.plane is not None
    assert res.plane.normal[2] > 0.9999
    assert abs(-res.plane.offset - 0.75) < 0.002


def test_sphere_cylinder_and_box_are_classified_and_measured(three):
    sim, _, res, _ = three
    assert len(res.objects) == 3
    b, c, s = (_nearest(res, sim.object_pose(n).pos[:2]) for n in ("b", "c", "s"))
    assert (b.shape, c.shape, s.shape) == ("box", "cylinder", "sphere")
    assert abs(s.params["radius"] - 0.03) < 0.003
    assert abs(c.params["radius"] - 0.03) < 0.003 and abs(c.params["height"] - 0.10) < 0.004
    assert np.allclose(sorted(b.params["size"][:2]), [0.04, 0.06], atol=0.004) and abs(b.params["size"][2] - 0.08) < 0.004
    for e, n in ((b, "b"), (c, "c"), (s, "s")):
        assert np.linalg.norm(e.pose.pos - sim.object_pose(n).pos) < 0.005
    # The box's yaw, modulo its symmetry.
    yaw = np.arctan2(b.pose.rotation[1, 0], b.pose.rotation[0, 0])
    assert abs(((yaw - 0.3) + np.pi / 4) % (np.pi / 2) - np.pi / 4) < np.radians(3)


def test_estimates_come_from_the_image_not_the_simulator(three):
    sim, per, res, depth = three
    before = [e.pose.pos.copy() for e in res.objects]
    # Move every object in the simulator without rendering again: the same depth image
    # must give the same estimates.
    for n in ("b", "c", "s"):
        j = sim.model.body(n).jntadr[0]
        sim.data.qpos[sim.model.jnt_qposadr[j]:sim.model.jnt_qposadr[j] + 3] += [0.1, 0.1, 0.0]
    mujoco.mj_forward(sim.model, sim.data)
    again, _ = per.look(depth)
    assert len(again.objects) == len(before)
    for e, p in zip(again.objects, before):
        np.testing.assert_allclose(e.pose.pos, p, atol=1e-9)


def test_touching_objects_of_different_heights_are_two_objects():
    objs = [ObjectSpec(kind="box", size=(0.06, 0.06, 0.04), name="low", place=PlacementHint(x=0.45, y=0.0, yaw=0.0)),
            ObjectSpec(kind="box", size=(0.05, 0.05, 0.09), name="high", place=PlacementHint(x=0.45, y=0.057, yaw=0.0))]
    sim, per = _view(objs)
    res, _ = per.look()
    boxes = [e for e in res.objects if e.shape == "box"]
    assert len(boxes) == 2, [(e.shape, e.extents.round(3).tolist()) for e in res.objects]
    heights = sorted(e.params["size"][2] for e in boxes)
    assert abs(heights[0] - 0.04) < 0.005 and abs(heights[1] - 0.09) < 0.005


def test_a_brick_under_a_centimetre_tall_is_a_box_not_a_ball():
    # Seen by its top alone (the sides lie under min_height), a 1 cm brick once fitted a
    # 1.5 cm ball resting on the table better than a box under 1 cm tall was allowed.
    objs = [ObjectSpec(kind="box", size=(0.028, 0.014, 0.0099), name="lego", place=PlacementHint(x=0.4, y=-0.1, yaw=3.0)),
            ObjectSpec(kind="box", size=(0.03, 0.015, 0.0095), name="lego2", place=PlacementHint(x=0.3, y=0.37, yaw=0.8))]
    sim, per = _view(objs)
    res, _ = per.look()
    for name, size in (("lego", (0.028, 0.014, 0.0099)), ("lego2", (0.03, 0.015, 0.0095))):
        est = _nearest(res, sim.object_pose(name).pos[:2])
        assert est.shape == "box", (name, est.shape, est.fits)
        assert np.allclose(np.sort(est.extents[:2]), np.sort(size[:2]), atol=0.004), (name, est.extents)
        assert abs(est.extents[2] - size[2]) < 0.002, (name, est.extents)


def test_crown_is_the_highest_part_of_the_object_an_estimate_leaves_out():
    from autograsp.perception.types import ObjectEstimate, ParseResult
    from autograsp.spatial import Pose

    body = ObjectEstimate("cylinder", {"radius": 0.03, "height": 0.15}, Pose(np.array([0.4, 0.0, 0.825]), np.array([1.0, 0, 0, 0])),
                          np.array([0.06, 0.06, 0.15]), np.zeros((0, 3)), np.zeros(0, dtype=int), 0.001, {})
    far = ObjectEstimate("box", {"size": (0.05, 0.05, 0.3)}, Pose(np.array([0.6, 0.0, 0.9]), np.array([1.0, 0, 0, 0])),
                         np.array([0.05, 0.05, 0.3]), np.zeros((0, 3)), np.zeros(0, dtype=int), 0.001, {})
    neck = np.array([[0.401, 0.002, 0.95], [0.399, -0.003, 0.96]])  # unexplained points over the body
    beside = np.array([[0.5, 0.0, 1.2]])  # and some that are not
    res = ParseResult(None, [body, far], np.vstack([neck, beside]))
    assert res.crown(0) == pytest.approx(0.96)
    assert res.own_parts(0) == [] and res.crown(1) == pytest.approx(1.05)
    assert res.crown(0) > 0.9  # above the body's own top


def test_bad_depth_and_descriptions_are_explained(three):
    _, per, _, depth = three
    res, _ = per.look(np.zeros_like(depth))
    assert res.objects == [] and "no valid pixels" in res.reason
    res, _ = per.look(np.full_like(depth, np.nan))
    assert "no valid pixels" in res.reason
    # Points with no horizontal plane: a vertical wall of points.
    rng = np.random.default_rng(0)
    wall = np.column_stack([np.full(5000, 0.6), rng.uniform(-0.3, 0.3, 5000), rng.uniform(0.8, 1.2, 5000)])
    res = parse(wall, np.arange(5000))
    assert res.plane is None and res.reason.startswith("no plane")
    with pytest.raises(ConfigError, match="shapes.kind"):
        load_description({"shapes": [{"kind": "torus"}]})
    with pytest.raises(ConfigError, match="min_extent"):
        ShapeSpec("box", min_extent=0.2, max_extent=0.1)
    with pytest.raises(ConfigError, match="volume_lo"):
        SceneDescription(volume_lo=(1.0, 0.0, 0.0), volume_hi=(0.0, 1.0, 1.0))
    with pytest.raises(ConfigError, match="expected \\(N, 3\\)"):
        parse(np.zeros((10, 2)), np.arange(10))


def test_distance_transform_matches_brute_force():
    from autograsp.planning.sdf import SignedDistanceField

    rng = np.random.default_rng(0)
    occ = rng.random((9, 8, 7)) < 0.08
    res = 0.01
    sdf = SignedDistanceField.from_occupancy(occ, (0.0, 0.0, 0.0), res)
    cells = np.argwhere(np.ones_like(occ))
    filled = np.argwhere(occ)
    empty = np.argwhere(~occ)
    for c in cells[::7]:
        if occ[tuple(c)]:
            want = -np.min(np.linalg.norm(empty - c, axis=1)) * res + 0.5 * res
        else:
            want = np.min(np.linalg.norm(filled - c, axis=1)) * res - 0.5 * res
        assert abs(sdf.distance[tuple(c)] - want) < 1e-9


def test_obstacle_field_holds_the_table_and_other_objects_not_the_target(three):
    from autograsp.perception.scene import debug_image, obstacle_field

    sim, per, res, depth = three
    target = 0
    sdf = obstacle_field(res, exclude=(target,))
    d_target, _ = sdf.query(res.objects[target].pose.pos[None])
    d_other, _ = sdf.query(res.objects[1].pose.pos[None])
    d_table, _ = sdf.query(np.array([[0.45, 0.3, 0.74]]))
    assert d_target[0] > 0.0 and d_other[0] < 0.01 and d_table[0] < 0.0
    img = debug_image(per.camera.rgb(), res)
    assert img.shape == (depth.shape[0], depth.shape[1], 3) and img.dtype == np.uint8
    assert np.count_nonzero(np.any(img != per.camera.rgb(), axis=2)) > 500


def test_icp_recovers_a_known_pose():
    from autograsp.perception.models import ObjectCloud, assign

    objs = [ObjectSpec(kind="cracker_box", name="cb", place=PlacementHint(x=0.45, y=-0.1, yaw=0.3)),
            ObjectSpec(kind="mug", name="mug", place=PlacementHint(x=0.45, y=0.12, yaw=0.7))]
    # ICP's accuracy on a view without the depth sensor's artefacts (the perception bench
    # measures it with them).
    sim, per = _view(objs, sensors="exact")
    res, _ = per.look()
    clouds = [ObjectCloud.from_model(ob) for ob in sim.world.objects]
    fits = assign(clouds, res.objects, res.plane)
    by_model = {f.name: f for f in fits.values()}
    assert set(by_model) == {"cracker_box", "mug"}
    for name, kind, period in (("cb", "cracker_box", np.pi), ("mug", "mug", 2 * np.pi)):
        f, X = by_model[kind], sim.object_pose(name)
        assert np.linalg.norm(f.pose.pos - X.pos) < 0.004
        yaw = np.arctan2(X.rotation[1, 0], X.rotation[0, 0])  # as it settled
        got = np.arctan2(f.pose.rotation[1, 0], f.pose.rotation[0, 0])
        err = (got - yaw) % period
        assert min(err, period - err) < np.radians(5)


def test_depth_template_search_gets_icp_out_of_a_local_minimum():
    from autograsp.perception.models import ObjectCloud, register, template_search

    # A mug turned -146 deg: ICP from 8 initial yaws settles with the handle on the wrong
    # side (9 in 10 of its points still fit); the height-map template search finds the turn.
    # (Not every turn is found: where ICP's wrong fit keeps 0.95 of the points or more, the
    # search is not tried.)
    sim, per = _view([ObjectSpec(kind="mug", name="mug", place=PlacementHint(x=0.45, y=0.0, yaw=-2.55))], sensors="exact")
    res, _ = per.look()
    X = sim.object_pose("mug")
    obs = _nearest(res, X.pos[:2])
    cloud = ObjectCloud.from_model(sim.world.objects[0])

    def yaw_err(R):
        e = (np.arctan2(R[1, 0], R[0, 0]) - np.arctan2(X.rotation[1, 0], X.rotation[0, 0])) % (2 * np.pi)
        return np.degrees(min(e, 2 * np.pi - e))

    stuck = register(cloud, obs, res.plane, fallback_below=0.0)
    assert yaw_err(stuck.pose.rotation) > 20
    best = template_search(cloud, obs, res.plane)[0]
    Rz = np.eye(3)
    Rz[:2, :2] = [[np.cos(best[2]), -np.sin(best[2])], [np.sin(best[2]), np.cos(best[2])]]
    assert yaw_err(Rz @ cloud.rests[best[1]][:3, :3]) < 6
    f = register(cloud, obs, res.plane)
    assert yaw_err(f.pose.rotation) < 5 and np.linalg.norm(f.pose.pos - X.pos) < 0.004
    assert f.inlier_ratio >= stuck.inlier_ratio


@pytest.mark.parametrize("sensors, radius_tol", [("exact", 0.004), ("realistic", 0.005)])
def test_an_object_against_a_wall_is_not_taken_for_the_wall(sensors, radius_tol):
    from autograsp.world.scene import WallSpec

    # Realistic depth loses the sphere's rim at grazing angles: the cap it fits is smaller
    # (5 mm is the perception bench's goal for sizes).
    scene = SceneSpec(objects=[ObjectSpec(kind="ball", size=(0.03,), name="s", place=PlacementHint(x=0.45, y=0.395))],
                      walls=[WallSpec("+y")], bin=None, robot=RobotSpec(hand="parallel"),
                      cameras=[CameraSpec(name="head", mount="head", depth_noise=0.0015)], sensors=SensorSpec(mode=sensors))
    sim = Simulator(build_world(scene))
    ctl = JointPD(sim)
    ctl.hold(np.array(sim.world.robot.home))
    settle(sim, ctl)
    res, _ = Perceiver(SimRobot(sim)).look()
    ball = _nearest(res, sim.object_pose("s").pos[:2])
    assert ball.shape == "sphere" and abs(ball.params["radius"] - 0.03) < radius_tol
    assert np.linalg.norm(ball.pose.pos - sim.object_pose("s").pos) < 0.006
    # What is seen on the wall is the wall's (the cell's model has it): no estimate, no
    # unexplained point there.
    from autograsp.world.furniture import furniture_boxes

    (wall,) = furniture_boxes(sim.model)
    for P in [o.points for o in res.objects] + [res.obstacles.reshape(-1, 3)]:
        assert not wall.inside(P, 0.009).any()


def test_plane_under_heavy_clutter_and_small_clusters_are_explained():
    from autograsp.world.scene import RandomObjects

    scene = SceneSpec(seed=3, bin=None, random_objects=RandomObjects(count=(7, 7), clutter=0.6),
                      robot=RobotSpec(hand="parallel"), cameras=[CameraSpec(name="head", mount="head", depth_noise=0.0015)])
    sim = Simulator(build_world(scene))
    ctl = JointPD(sim)
    ctl.hold(np.array(sim.world.robot.home))
    settle(sim, ctl)
    res, _ = Perceiver(SimRobot(sim)).look()
    assert res.plane is not None and res.plane.normal[2] > 0.999 and abs(-res.plane.offset - 0.75) < 0.003
    # A few stray points above the table are reported, not fitted.
    rng = np.random.default_rng(0)
    table = np.column_stack([rng.uniform(0.2, 0.7, 20000), rng.uniform(-0.4, 0.4, 20000), np.full(20000, 0.75)])
    speck = np.array([0.45, 0.0, 0.78]) + rng.normal(0, 0.002, (8, 3))
    res = parse(np.vstack([table, speck]), np.arange(20008))
    assert res.objects == [] and len(res.rejected) == 1 and "too small to fit" in res.rejected[0]


def test_fused_views_find_what_one_view_misses():
    # A tall panel hides a ball from the head camera; the fixed top camera sees it. The two
    # views fused (each back-projected with its own pose) find both, where they are. Exact
    # sensors: this is the geometry of fusion (under realistic depth the panel's top loses
    # its edges to depth shadows, and its face seen from the head is taken for a wall, so
    # its centre is off by 4-6 mm from one noise draw to the next).
    objs = [ObjectSpec(kind="box", size=(0.04, 0.2, 0.3), name="panel", place=PlacementHint(x=0.5, y=0.0)),
            ObjectSpec(kind="ball", size=(0.025,), name="ball", place=PlacementHint(x=0.565, y=0.0))]
    scene = SceneSpec(objects=objs, bin=None, robot=RobotSpec(hand="parallel"), sensors=SensorSpec(mode="exact"),
                      cameras=[CameraSpec(name="head", mount="head"), CameraSpec(name="top", mount="top")])
    sim = Simulator(build_world(scene))
    ctl = JointPD(sim)
    ctl.hold(np.array(sim.world.robot.home))
    settle(sim, ctl)
    per = Perceiver(SimRobot(sim))
    ball = sim.object_pose("ball").pos
    alone, _ = per.look()
    assert all(np.linalg.norm(o.pose.pos[:2] - ball[:2]) > 0.03 for o in alone.objects)
    views = [per.capture("head"), per.capture("top")]
    fused = per.look_views(views)
    assert [v.offset for v in fused.views] == [0, views[0].size]
    found = _nearest(fused, ball[:2])
    assert found.shape == "sphere" and np.linalg.norm(found.pose.pos - ball) < 0.005
    panel = _nearest(fused, sim.object_pose("panel").pos[:2])
    assert panel.shape == "box" and np.linalg.norm(panel.pose.pos - sim.object_pose("panel").pos) < 0.005
    # The ball's pixels lie in the top view only; the panel's in both.
    i_ball, i_panel = fused.objects.index(found), fused.objects.index(panel)
    assert not fused.mask(i_ball, view=0).any() and fused.mask(i_ball, view=1).any()
    assert fused.mask(i_panel, view=0).any() and fused.mask(i_panel, view=1).any()


def test_clouds_voxel_downsample_and_normals():
    from autograsp.perception.clouds import estimate_normals, voxel_downsample

    rng = np.random.default_rng(0)
    # Points on a unit sphere's surface: normals are radial; oriented to a viewpoint outside.
    P = rng.normal(size=(2000, 3))
    P /= np.linalg.norm(P, axis=1, keepdims=True)
    n = estimate_normals(P, k=12, viewpoint=np.array([0.0, 0.0, 10.0]))
    up = P[:, 2] > 0.3
    assert np.all(np.abs(np.sum(n * P, 1)) > 0.99)
    assert np.all(np.sum(n[up] * P[up], 1) > 0.99)  # facing the viewpoint
    # Downsampling keeps exactly one real point per occupied voxel.
    Q = np.concatenate([P, P + 1e-4])
    keep = voxel_downsample(Q, 0.05)
    keys = np.floor((Q[keep] - Q.min(0)) / 0.05).astype(int)
    assert len(np.unique(keys, axis=0)) == len(keep)
    assert len(np.unique(np.floor((Q - Q.min(0)) / 0.05).astype(int), axis=0)) == len(keep)
    with pytest.raises(ConfigError, match="voxel"):
        voxel_downsample(P, 0.0)


def test_head_scan_fuses_views_from_several_pan_angles(three):
    sim, per, single, _ = three
    ctl = JointPD(sim)
    ctl.hold(sim.arm_q())
    pan, tilt = sim.data.ctrl[sim.head_act]
    views = per.scan([(pan + 0.25, tilt), (pan - 0.25, tilt)], ctl)
    assert not np.allclose(views[0].X_WC.rotation, views[1].X_WC.rotation)
    assert np.allclose(sim.data.ctrl[sim.head_act], (pan, tilt))
    fused = per.look_views(views)
    assert len(fused.views) == 2 and len(fused.objects) == 3
    for name, shape in (("b", "box"), ("c", "cylinder"), ("s", "sphere")):
        e = _nearest(fused, sim.object_pose(name).pos[:2])
        assert e.shape == shape and np.linalg.norm(e.pose.pos - sim.object_pose(name).pos) < 0.005
    assert abs(fused.plane.offset - single.plane.offset) < 0.001
