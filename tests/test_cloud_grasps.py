"""Objects the primitives do not explain: low objects found under min_height, grasps on
cross sections of a cloud, antipodal pairs where two faces are seen."""

import numpy as np
import pytest
import trimesh

from autograsp.behaviors.oracle_pick import object_in_bin
from autograsp.behaviors.pick_place import PickPlace
from autograsp.grasping.antipodal import AntipodalSampler
from autograsp.grasping.cloud import cloud_grasps, needs_cloud, section_grasps
from autograsp.grasping.parametric import HandSpec, ParametricPlanner
from autograsp.perception.pipeline import Perceiver
from autograsp.perception.scene import ObjectEstimate
from autograsp.sim.robot import SimRobot
from autograsp.spatial import Pose
from autograsp.world.objects import ObjectSpec, PlacementHint
from autograsp.world.scene import RobotSpec, SceneSpec
from conftest import settled


def _pick(objects, hand="three_finger", seed=0):
    sim, _ = settled(SceneSpec(objects=objects, robot=RobotSpec(hand=hand), seed=seed))
    return sim, PickPlace(SimRobot(sim), rng=np.random.default_rng(0))


def test_a_plate_four_millimetres_thin_is_found_and_an_empty_table_has_none():
    plate = ObjectSpec(kind="box", size=(0.06, 0.04, 0.004), mass=0.03, name="plate",
                       place=PlacementHint(x=0.5, y=0.15, yaw=0.4))
    sim, pp = _pick([plate])
    objs, view, _ = pp.perceive()
    low = [o for o in objs if o.source == "low"]
    assert len(low) == 1, [(o.shape, o.source, o.pose.pos) for o in objs]
    truth = sim.object_pose("plate").pos
    assert np.linalg.norm(low[0].pose.pos[:2] - truth[:2]) < 0.008
    assert 0.002 <= low[0].extents[2] <= 0.008 and 0.05 <= max(low[0].extents[:2]) <= 0.075
    sim.close()
    for seed in (0, 1):  # realistic noise on an empty table: no low object anywhere
        sim, pp = _pick([], seed=seed)
        objs, view, _ = pp.perceive()
        assert not [o for o in objs if o.source == "low"], [(o.pose.pos, o.extents) for o in objs]
        sim.close()


def test_a_two_millimetre_coin_is_found_by_its_colour_where_depth_cannot_see_it():
    # 2 mm is under the head camera's depth noise 1.1 m away: the depth pass alone misses
    # it; the colour pass finds it, and only it (the bin's floor between its walls and the
    # table's border are not on the open table).
    coin = ObjectSpec(kind="coin", name="coin", place=PlacementHint(x=0.62, y=0.25))
    for colour, found in ((False, 0), (True, 1)):
        sim, _ = settled(SceneSpec(objects=[coin], robot=RobotSpec(hand="parallel"), seed=5))
        per = Perceiver(SimRobot(sim), colour=colour)
        res, _ = per.look()
        low = [o for o in res.objects if o.source == "low"]
        assert len(low) == found, (colour, [(o.pose.pos, o.extents) for o in low])
        if found:
            truth = sim.object_pose("coin").pos
            assert np.linalg.norm(low[0].pose.pos[:2] - truth[:2]) < 0.005, (low[0].pose.pos, truth)
            assert low[0].extents[2] < 0.005 and 0.015 <= max(low[0].extents[:2]) <= 0.03, low[0].extents
        sim.close()


def test_a_coloured_low_part_touching_an_object_is_a_part_of_it():
    # A screwdriver's 8 mm shaft is under min_height and stands out from the table by its
    # colour: it is one estimate with the handle, not a separate object whose tip is
    # grasped. (Placed as bench pick's case 33, where the regression was seen; this scene
    # passes with that regression too, so it guards the merge, not that case.)
    sd = ObjectSpec(kind="screwdriver", name="sd", size=(0.197, 0.0118), place=PlacementHint(x=0.354, y=0.065, yaw=2.56))
    sim, pp = _pick([sd], seed=33)
    objs, view, _ = pp.perceive()
    truth = sim.object_pose("sd").pos
    near = [o for o in objs if np.linalg.norm(o.pose.pos[:2] - truth[:2]) < 0.15]
    assert len(near) == 1 and max(near[0].extents[:2]) > 0.15, [(o.source, o.pose.pos, o.extents) for o in near]
    sim.close()


def test_a_coin_is_picked_by_its_rim_from_half_its_height_without_pressing():
    coin = ObjectSpec(kind="coin", name="coin", place=PlacementHint(x=0.5, y=0.15))
    sim, pp = _pick([coin], hand="parallel")
    attempts = pp.clear()
    assert object_in_bin(sim, "coin"), [a.reason for a in attempts]
    g = attempts[0].grasp
    assert g["recipe"] == "flat" and not g["press"] and g["force_n"] <= pp.cfg.pinch_narrow_force, g
    sim.close()


def test_a_can_flush_against_a_wall_is_grasped_below_its_top_not_above_the_wall():
    # The wall's top, seen beside the can, was taken for the can's crown: the grasp went
    # above the wall and closed on nothing. The wall is the cell's: its points are left
    # out of what was seen, and the grasp collision field has it back exactly.
    from autograsp.world.scene import WallSpec

    can = ObjectSpec(kind="can", name="can", place=PlacementHint(near="wall"))
    scene = SceneSpec(objects=[can], walls=[WallSpec("+y")], robot=RobotSpec(hand="parallel"), seed=2)
    sim, _ = settled(scene)
    pp = PickPlace(SimRobot(sim), rng=np.random.default_rng(0))
    objs, view, _ = pp.perceive()
    truth = sim.object_pose("can").pos
    (est,) = [o for o in objs if np.linalg.norm(o.pose.pos[:2] - truth[:2]) < 0.05]
    k = next(i for i, o in enumerate(view.objects) if o is est)
    top = truth[2] + 0.06
    assert abs(view.crown(k) - top) < 0.012, (view.crown(k), top)
    wall_face = np.array([truth[0], sim.world.scene.table.xy_bounds()[1][1] - 0.03, truth[2]])
    d, _ = pp.transfer.field(view, exclude=(k,), table=False, around=est.pose.pos).query(wall_face[None], gradient=False)
    assert d[0] < 0.01, d  # the wall is in the field round the grasp
    attempts = pp.clear()
    assert object_in_bin(sim, "can"), [a.reason for a in attempts]
    sim.close()


def test_a_ramps_low_end_under_min_height_is_part_of_it(tmp_path):
    # A wedge 3.5 cm long rising from the table to 2.3 cm (a T-profile's tilted flange):
    # the segmentation sees its upper 2.3 cm; its lower end, 2 to 8 mm high and 1 cm wide,
    # lies mostly within the rim the low pass keeps clear of what was found, and is merged
    # in across it.
    L, W, H = 0.035, 0.045, 0.023
    pts = np.array([[0, 0, 0], [L, 0, 0], [0, W, 0], [L, W, 0], [L, 0, H], [L, W, H]])
    trimesh.convex.convex_hull(pts - [L / 2, W / 2, 0.0]).export(tmp_path / "wedge.obj")
    spec = ObjectSpec(kind="mesh", mesh_file=str(tmp_path / "wedge.obj"), mass=0.05, name="wedge", rest="file",
                      place=PlacementHint(x=0.5, y=0.12, yaw=0.3))
    sim, pp = _pick([spec])
    objs, view, _ = pp.perceive()
    truth = sim.object_pose("wedge")
    near = [o for o in objs if np.linalg.norm(o.pose.pos[:2] - truth.pos[:2]) < 0.05]
    assert len(near) == 1, [(o.source, o.pose.pos, o.extents) for o in objs]
    assert near[0].source == "merged" and min(near[0].extents[:2]) >= 0.03, (near[0].source, near[0].extents)
    sim.close()


def _hammer(path):
    """A hammer 25 cm long whose head is 13 cm across: wider than any hand opens."""
    handle = trimesh.creation.box((0.22, 0.026, 0.026))
    head = trimesh.creation.box((0.03, 0.13, 0.03))
    head.apply_translation((0.11, 0.0, 0.0))
    trimesh.boolean.union([handle, head], engine="manifold").export(path)


def test_a_tool_lying_on_its_side_gets_a_grasp_on_its_handle(tmp_path):
    _hammer(tmp_path / "hammer.obj")
    spec = ObjectSpec(kind="mesh", mesh_file=str(tmp_path / "hammer.obj"), mass=0.4, name="hammer",
                      place=PlacementHint(x=0.5, y=0.05, yaw=0.5))
    sim, pp = _pick([spec])
    objs, view, _ = pp.perceive()
    obj = min(objs, key=lambda o: np.linalg.norm(o.pose.pos[:2] - sim.object_pose("hammer").pos[:2]))
    assert needs_cloud(obj) or min(obj.extents[:2]) > 0.12
    sections = section_grasps(pp.grasp_planner, obj)
    assert sections and all(g.width < 0.045 for g in sections)  # the handle's width, not the head's 13 cm
    plan, why, _ = pp.plan_grasp(obj, view, [])
    assert plan is not None, why
    X = sim.object_pose("hammer")
    at = X.inverse().rotation @ (plan.grasp.closes_at - X.pos)  # in the hammer's frame: x along it
    assert at[0] < 0.08 and plan.grasp.width < 0.045, (at, plan.grasp.provenance)
    sim.close()


def test_an_object_no_primitive_fits_gets_antipodal_grasps_where_both_faces_are_seen():
    # The cloud of an irregular blob seen all round (two views fused): normals outwards.
    rng = np.random.default_rng(0)
    d = rng.normal(size=(3000, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    P = d * np.array([0.035, 0.02, 0.025]) * (1 + 0.15 * np.sin(5 * d[:, :1]))
    P += [0.5, 0.0, 0.8]
    obj = ObjectEstimate("unknown", {}, Pose.from_pos_mat(np.array([0.5, 0.0, 0.8]), np.eye(3)),
                         np.array([0.07, 0.04, 0.05]), P, np.arange(len(P)), float("nan"))
    assert needs_cloud(obj)
    hand = HandSpec(kind="parallel", max_opening=0.08)
    # Normals oriented towards a viewpoint inside the blob come out inwards: flip them by
    # orienting towards the centre and negating, through the sampler directly.
    from autograsp.perception.clouds import estimate_normals

    N = -estimate_normals(P, viewpoint=np.array([0.5, 0.0, 0.8]))
    grasps = AntipodalSampler(hand, friction=0.4, seed=0).plan(P, N, count=20)
    assert grasps
    for g in grasps:
        c = g.info["contacts"]
        assert np.linalg.norm(c[1] - c[0]) <= 0.08 and g.approach[2] < 0.2
    # Through the pick path's entry, with the blob's whole cloud: normals oriented towards
    # a camera overhead point outwards on its top half only, and pairs between the top
    # half's rim points come out within the hand's opening, in the estimate's frame too.
    one_view = cloud_grasps(hand, obj, viewpoint=np.array([0.5, 0.0, 1.6]))
    assert one_view
    for g in one_view:
        assert g.width <= 0.08 - 0.01 + 1e-9
        assert np.allclose((obj.pose @ g.X_OG).pos, g.X_WG.pos)


def test_sections_follow_the_local_width():
    # An L-shaped footprint: 10 cm x 2 cm bar and a 6 cm wide foot at one end.
    xs, ys = np.meshgrid(np.arange(-0.05, 0.05, 0.002), np.arange(-0.01, 0.01, 0.002))
    bar = np.column_stack([xs.ravel(), ys.ravel(), np.full(xs.size, 0.02)])
    fx, fy = np.meshgrid(np.arange(0.03, 0.05, 0.002), np.arange(0.01, 0.05, 0.002))
    foot = np.column_stack([fx.ravel(), fy.ravel(), np.full(fx.size, 0.02)])
    P = np.concatenate([bar, foot]) + [0.5, 0.0, 0.75]
    obj = ObjectEstimate("unknown", {}, Pose.from_pos_mat(np.array([0.5, 0.02, 0.76]), np.eye(3)),
                         np.array([0.1, 0.06, 0.02]), P, np.arange(len(P)), float("nan"))
    planner = ParametricPlanner(HandSpec(kind="parallel", max_opening=0.08))
    gs = section_grasps(planner, obj)
    on_bar = [g for g in gs if g.closes_at[0] < 0.5 + 0.02 and abs(g.X_WG.rotation[:, 1][1]) > 0.9]
    assert on_bar and all(g.width == pytest.approx(0.02, abs=0.004) for g in on_bar)
    assert all(abs(g.closes_at[1]) < 0.005 for g in on_bar)  # at the bar's own centre, not the box's


def test_a_light_profile_left_on_the_table_is_not_taken_for_held(tmp_path):
    # unknown series, case 26: a 32 g T-profile pinched by its stem, which stays on the
    # table while the wrist's drift reads 10 g; the pads feel nothing, so the detector says so.
    from autograsp.bench.pick import _scene, load_objects, trial
    from autograsp.world.generate import generate, write_series

    specs = load_objects(write_series(generate("unknown", n=27)[26:], tmp_path / "t"))
    scene, label = _scene(26, 0, RobotSpec(hand="three_finger"), specs)
    assert label.endswith("T_profile")
    row = trial(scene)
    assert row["detector"] and not any(said and not truth for said, truth in row["detector"]), row["detector"]
    assert row["success"], row["reasons"]


def _bowl_estimate(radius: float, depth: float, centre=(0.5, 0.0), table: float = 0.75, solid: bool = False):
    """What the camera sees of a bowl from above: its 4 mm rim, the inner wall sloping in
    to the floor (or, ``solid``, a flat top: a cylinder)."""
    from autograsp.perception.scene import ObjectEstimate

    rng = np.random.default_rng(0)
    height = depth + 0.006
    pts = []
    for _ in range(3000):
        r, a = radius * np.sqrt(rng.uniform()), rng.uniform(0, 2 * np.pi)
        if solid or r > radius - 0.004:
            z = height
        else:  # the inner wall down to a floor of half the radius
            floor_r = radius / 2
            z = height - depth * min(1.0, (radius - 0.004 - r) / (radius - 0.004 - floor_r))
        pts.append((centre[0] + r * np.cos(a), centre[1] + r * np.sin(a), table + z))
    P = np.array(pts)
    ext = np.array([2 * radius, 2 * radius, height])
    pose = Pose(np.array([centre[0], centre[1], table + height / 2]), np.array([1.0, 0, 0, 0]))
    return ObjectEstimate("unknown", {}, pose, ext, P, np.zeros(len(P), dtype=int), np.nan)


def test_a_bowl_too_wide_for_the_gripper_gets_pinches_across_its_wall():
    from autograsp.grasping.cloud import WALL_BAND, wall_grasps
    from autograsp.grasping.tabletop import candidates
    from autograsp.robots.config import parallel_hand

    par = ParametricPlanner(HandSpec.from_config(parallel_hand()), clearance=0.004)
    bowl = _bowl_estimate(0.05, 0.035)  # 10 cm across: wider than the 8 cm opening
    walls = wall_grasps(par, bowl)
    assert walls, "no wall grasp on a 10 cm bowl"
    top = 0.75 + 0.041
    for g in walls:
        assert g.approach[2] < -0.99 and g.width < 0.02  # across the wall, not the bowl
        c = g.X_WG.pos[:2] - np.array([0.5, 0.0])
        assert 0.035 < np.linalg.norm(c) < 0.052  # on the rim
        assert abs(g.X_WG.rotation[:2, 1] @ (c / np.linalg.norm(c))) > 0.95  # closing (nearly) radially
    placed = [g for g in candidates(par, bowl, 0.75, extra=walls)[0] if g.provenance.startswith("wall/")]
    assert placed
    for g in placed:  # the pads' ends WALL_BAND under the rim, no deeper (the inner wall slopes in)
        pad_end = g.X_WG.pos[2] - par.hand.tip_clearance
        assert pad_end == pytest.approx(top - WALL_BAND, abs=0.003)
    # A bowl the hand takes across, a solid top, and a tendon hand get none.
    assert wall_grasps(par, _bowl_estimate(0.035, 0.03)) == []
    assert wall_grasps(par, _bowl_estimate(0.05, 0.035, solid=True)) == []
    from autograsp.robots.config import three_finger_hand

    tf = ParametricPlanner(HandSpec.from_config(three_finger_hand()), clearance=0.01)
    assert wall_grasps(tf, bowl) == []
