"""Skills: where each plans to act (the executions run in tests/test_pick.py)."""

from dataclasses import replace

import numpy as np

from autograsp.perception.plane import plane_frame
from autograsp.perception.types import ObjectEstimate, ParseResult, Plane
from autograsp.planning.sdf import SignedDistanceField
from autograsp.skills.slide_away import plan_slide
from autograsp.spatial import Pose

TABLE = 0.75


def _scene(wall_x: float | None, brick_xy=(0.40, 0.0), table=((0.0, -0.45), (0.8, 0.45))):
    """A brick on a table and, optionally, a wall (8 cm high, along y) at ``wall_x``."""
    brick = ObjectEstimate("box", {"size": (0.028, 0.014, 0.01)}, Pose(np.array([*brick_xy, TABLE + 0.005]), np.array([1.0, 0, 0, 0])),
                           np.array([0.028, 0.014, 0.01]), np.zeros((0, 3)), np.zeros(0, dtype=int), 0.001, {})
    (x0, y0), (x1, y1) = table
    corners = np.array([[x0, y0, TABLE], [x1, y0, TABLE], [x1, y1, TABLE], [x0, y1, TABLE]])
    n = np.array([0.0, 0.0, 1.0])
    plane = Plane(n, -TABLE, 1000, corners @ plane_frame(n)[:, :2])
    lo, res = np.array([0.0, -0.5, TABLE - 0.05]), 0.01
    occ = np.zeros((90, 100, 40), dtype=bool)
    if wall_x is not None:
        i = int((wall_x - lo[0]) / res)
        occ[i:i + 1, :, 5:13] = True  # from the table to 8 cm over it
    return brick, ParseResult(plane, [brick], np.zeros((0, 3))), SignedDistanceField.from_occupancy(occ, lo + res / 2, res)


def test_slide_goes_away_from_a_near_wall_far_enough_to_clear_it():
    brick, view, sdf = _scene(wall_x=0.46)
    plan = plan_slide(brick, view, sdf)
    assert plan is not None
    np.testing.assert_allclose(plan.away, [-1.0, 0.0, 0.0], atol=0.05)
    assert plan.direction[0] < -0.45 and abs(plan.direction[2]) < 1e-9  # within 60 deg of away, level
    assert 0.04 < plan.clearance < 0.07 and 0.03 <= plan.distance <= 0.10
    assert abs(plan.clearance + plan.distance - 0.14) < 0.01 or plan.distance == 0.10


def test_no_slide_with_nothing_near_or_no_table_to_slide_onto():
    brick, view, sdf = _scene(wall_x=None)
    assert plan_slide(brick, view, sdf) is None  # nothing to slide away from
    # A wall on one side and the table's edge 3 cm away on every other: nowhere to go.
    brick, view, sdf = _scene(wall_x=0.43, table=((0.37, -0.03), (0.45, 0.03)))
    assert plan_slide(brick, view, sdf) is None


def _plate(xy, radius=0.11, thick=0.015):
    """A plate seen as a cylinder, its rim's points round it."""
    a = np.linspace(0, 2 * np.pi, 72, endpoint=False)
    rim = np.column_stack([xy[0] + radius * np.cos(a), xy[1] + radius * np.sin(a), np.full(72, TABLE + thick)])
    return ObjectEstimate("cylinder", {"radius": radius, "height": thick}, Pose(np.array([*xy, TABLE + thick / 2]), np.array([1.0, 0, 0, 0])),
                          np.array([2 * radius, 2 * radius, thick]), rim, np.zeros(0, dtype=int), 0.001, {})


def test_the_free_edges_are_the_table_sides_without_a_wall():
    from autograsp.skills.slide_to_edge import free_edges
    from autograsp.world.scene import SceneSpec, WallSpec

    edges = {e.name: e for e in free_edges(SceneSpec(objects=[], walls=[WallSpec(edge="+y")]))}
    assert set(edges) == {"+x", "-x", "-y"}
    # The default table: x 0.145-0.755, y -0.45-0.45.
    assert abs(edges["+x"].offset - 0.755) < 1e-9 and abs(edges["-x"].offset + 0.145) < 1e-9
    assert abs(edges["-y"].offset - 0.45) < 1e-9 and edges["-y"].axis == 0


def test_the_edge_nearest_the_object_goes_first_unless_its_overhang_lies_by_the_arms_base():
    from autograsp.skills.slide_to_edge import edge_order, free_edges
    from autograsp.world.scene import SceneSpec

    edges = free_edges(SceneSpec(objects=[]))
    base = np.zeros(3)  # the Panda's, 14.5 cm behind the table's near (-x) edge
    # 5 cm from the near edge: its overhang would lie 15 cm from the base, tried last.
    order = [e.name for e in edge_order(edges, np.array([0.2, 0.1, TABLE]), base)]
    assert order == ["+y", "-y", "+x", "-x"]
    # 35 cm to the side, the near edge's overhang is 38 cm from the base: nearest, first.
    assert edge_order(edges, np.array([0.2, 0.35, TABLE]), base)[0].name == "-x"
    # The far edge is nearest and far from the base: first.
    assert edge_order(edges, np.array([0.7, 0.0, TABLE]), base)[0].name == "+x"
    # With the base elsewhere the near edge is just the nearest.
    assert edge_order(edges, np.array([0.2, 0.1, TABLE]), np.array([-1.0, 0.0, 0.0]))[0].name == "-x"


def test_overhang_grasps_take_only_an_overhanging_rim_from_outside_the_table():
    from autograsp.grasping.parametric import HandSpec
    from autograsp.skills.slide_to_edge import MIN_OVERHANG, TIP_GAP, overhang_grasps
    from autograsp.world.scene import SceneSpec

    hand = HandSpec("parallel", max_opening=0.08, finger_depth=0.03, tip_clearance=0.022)
    scene = SceneSpec(objects=[])
    assert overhang_grasps(hand, _plate((0.40, 0.10)), TABLE, scene) == []  # in the open
    assert overhang_grasps(hand, _plate((0.40, 0.45 - 0.11 + MIN_OVERHANG - 0.01)), TABLE, scene) == []
    over = _plate((0.40, 0.45 - 0.11 + 0.05))  # 5 cm over the +y edge
    gs = overhang_grasps(hand, over, TABLE, scene)
    assert gs and all(g.info["edge"] == "+y" for g in gs)
    for g in gs:
        z, y = g.X_WG.rotation[:, 2], g.X_WG.rotation[:, 1]
        assert z[1] < -0.5 and z[2] <= 1e-9  # in towards the table, level or down
        assert abs(y @ z) < 1e-9 and abs(y[0]) < 0.6  # closing across the plate's thickness
        assert 0.45 + TIP_GAP <= g.X_WG.pos[1] < 0.45 + 0.05  # the tcp over the overhang, outside the edge
        assert abs(g.X_WG.pos[2] - (TABLE + 0.0075)) < 1e-9 and abs(g.width - 0.015) < 1e-9
    level = [g for g in gs if abs(g.approach[2]) < 1e-9]
    assert max(gs, key=lambda g: g.score) in level
    # Too tall to slide and grasp this way.
    assert overhang_grasps(hand, _plate((0.40, 0.45 - 0.11 + 0.05), thick=0.06), TABLE, scene) == []


def test_a_rim_grasp_on_the_overhang_grips_with_the_hands_firmest_force():
    from types import SimpleNamespace

    from autograsp.behaviors.pick_config import PickConfig
    from autograsp.behaviors.recipes import recipe_for
    from autograsp.grasping.parametric import HandSpec
    from autograsp.robots.config import desktop_gripper, parallel_hand
    from autograsp.skills.slide_to_edge import overhang_grasps
    from autograsp.world.scene import SceneSpec

    hand = HandSpec("parallel", max_opening=0.08, finger_depth=0.03, tip_clearance=0.022)
    rim = overhang_grasps(hand, _plate((0.40, 0.45 - 0.11 + 0.05)), TABLE, SceneSpec(objects=[]))[0]
    plain = replace(rim, info={})
    for cfg_hand, firm in ((parallel_hand(), 38.0), (desktop_gripper(), 8.0)):
        robot = SimpleNamespace(hand=SimpleNamespace(config=cfg_hand))
        force = recipe_for(rim).force
        assert force(robot, SimpleNamespace(grasp=rim), PickConfig()) == firm
        assert force(robot, SimpleNamespace(grasp=plain), PickConfig()) == cfg_hand.grip_force
        # A configured grip force is the user's: it wins.
        assert force(robot, SimpleNamespace(grasp=rim), PickConfig(grip_force=12.0)) == 12.0


def test_a_plate_slid_past_the_cameras_view_keeps_its_footprint_from_before_the_slide():
    from dataclasses import replace

    from autograsp.grasping.parametric import HandSpec
    from autograsp.skills.slide_to_edge import Slid, footprint, free_edges, overhang_grasps
    from autograsp.world.scene import SceneSpec

    hand = HandSpec("parallel", max_opening=0.08, finger_depth=0.03, tip_clearance=0.022)
    scene = SceneSpec(objects=[])
    edge = next(e for e in free_edges(scene) if e.name == "+y")
    before, after = _plate((0.40, 0.20)), _plate((0.40, 0.39))  # slid 19 cm: 5 cm over the edge
    seen = replace(after, points=after.points[after.points[:, 1] <= 0.45])  # the head sees the table only
    assert overhang_grasps(hand, seen, TABLE, scene) == []
    slid = [Slid(np.asarray(before.points), edge, 0.19)]
    assert abs(footprint(seen, None, slid)[:, 1].max() - 0.50) < 0.005
    gs = overhang_grasps(hand, seen, TABLE, scene, slid=slid)
    assert gs and all(abs(g.info["overhang_m"] - 0.05) < 0.005 for g in gs)
    np.testing.assert_allclose(gs[0].info["object_centre"][:2], [0.40, 0.39], atol=0.005)
    # And its whole extent (the part seen is 16 cm across y): the carry plans with all of it.
    np.testing.assert_allclose(gs[0].info["object_extents"][:2], [0.22, 0.22], atol=0.006)
    from autograsp.behaviors.placing import held_spheres

    P = seen.points
    lo, hi = P.min(axis=0), P.max(axis=0)
    half = replace(seen, pose=Pose((lo + hi) / 2, np.array([1.0, 0, 0, 0])), extents=np.maximum(hi - lo, 0.015))

    def covered(info):  # the plate's rim points inside the held spheres
        centres, radius = held_spheres(half, np.zeros(3), info)
        d = np.linalg.norm(after.points[:, None, :] - centres[None], axis=2).min(axis=1)
        return float(np.mean(d <= radius + 1e-9))

    assert covered({}) < 0.8 and covered(gs[0].info) == 1.0
    # Another object, whose near side is not where the hand took the plate: its own points.
    other = _plate((0.40, 0.30))
    assert len(footprint(other, None, slid)) == len(other.points)
    # Points seen beyond the table's contour that join the object count too.
    beyond = after.points[after.points[:, 1] > 0.45]
    assert abs(footprint(seen, beyond)[:, 1].max() - 0.50) < 0.005
    assert len(footprint(seen, beyond + [0.0, 0.05, 0.0])) == len(seen.points)  # 5 cm off: not joined


def test_the_skills_bench_alternates_its_contexts_and_grades_each_apart():
    from autograsp.bench.skills import SKILLS, WALL_EDGES, case, scene, summarise
    from autograsp.world.scene import RobotSpec, SensorSpec

    names = ["slide_to_edge", "push_to_vertical", "push_to_horizontal", "flip", "simple_pick"]
    cases = [case(i, 0) for i in range(20)]
    assert list(SKILLS) == names and [c[0] for c in cases[:10]] == names * 2
    assert [c[1] for c in cases if c[0] == "slide_to_edge"] == ["plate", "book"] * 2
    assert [c[1] for c in cases if c[0] == "flip"] == ["coin", "lego_brick", "flat_brick", "coin"]
    assert [c[1] for c in cases if c[0] == "push_to_horizontal"] == ["ball", "plum", "orange", "sphere"]
    # Each kind in one context only, but the wall's (the same can is pushed at a wall and
    # picked in the open).
    assert not set(SKILLS["simple_pick"]) & set(SKILLS["slide_to_edge"] + SKILLS["push_to_horizontal"] + SKILLS["flip"])
    assert len({c[2] for c in cases}) == 20  # a scene seed each
    walls = [scene(i, 0, RobotSpec(hand="parallel"), SensorSpec()) for i in (1, 6, 2)]
    assert [w.edge for sc in walls[:2] for w in sc.walls] == list(WALL_EDGES) and not walls[2].walls
    assert walls[0].random_objects.near_wall == 1.0  # flush against it
    slid = "blocked: no_grasp: too big; slid it 12.0 cm over the table's +y edge"
    rows = [dict(skill="slide_to_edge", object="plate", success=True, attempts=2, reasons=[slid], detector=[(True, True)],
                 wall_s=3.0, ran="slide_to_edge+regular"),
            dict(skill="slide_to_edge", object="book", success=False, attempts=1, reasons=["unreachable: no IK"], detector=[],
                 wall_s=1.0, ran=None),
            dict(skill="push_to_vertical", object="can", success=True, attempts=1, reasons=[], detector=[(True, False)],
                 wall_s=2.0, ran="push_to_vertical")]
    m = summarise(rows)
    assert m["success_slide_to_edge"] == 0.5 and m["success_push_to_vertical"] == 1.0 and m["success_flip"] is None
    assert m["failures_slide_to_edge"] == {"unreachable": 1} and m["slid_fraction"] == 0.5
    assert m["skills_slide_to_edge"] == {"slide_to_edge+regular": 1} and m["skills_push_to_vertical"] == {"push_to_vertical": 1}
    assert m["false_success_rate"] == 0.5 and m["attempts_slide_to_edge"] == 1.5 and m["wall_s_per_trial"] == 2.0


def test_the_clear_bench_draws_every_kind_puts_a_wall_in_every_third_scene_and_counts_by_size():
    from autograsp.bench.clear import CLEAR_KINDS, WALL_EDGES, WALL_EVERY, _cleared, scene
    from autograsp.world.build import build_world
    from autograsp.world.scene import RobotSpec, SensorSpec

    assert {"plate", "coin", "book"} <= set(CLEAR_KINDS)
    specs = [scene(i, 0, RobotSpec(), SensorSpec()) for i in range(2 * WALL_EVERY)]
    assert [bool(s.walls) for s in specs] == [False, False, True] * 2
    assert [w.edge for s in specs for w in s.walls] == list(WALL_EDGES)
    assert specs[2].random_objects.near_wall == 0.5 and specs[0].random_objects.near_wall == 0.0
    assert scene(4, 0, RobotSpec(), SensorSpec()) == specs[4]  # seeded
    world = build_world(specs[2])
    assert 2 <= len(world.objects) <= 7
    rows = [dict(objects=2, in_bin=2), dict(objects=3, in_bin=2), dict(objects=0, in_bin=0)]
    assert _cleared(rows) == 1 / 3 and _cleared([]) is None
    # Where an object not in the bin ended, by ground truth.
    import mujoco

    from autograsp.bench.clear import where
    from autograsp.sim.simulator import Simulator

    sim = Simulator(world)
    a, b = sim.object_names[:2]
    assert where(sim, a) == "table"
    adr = sim.model.jnt_qposadr[sim.model.body(sim.object_body[b]).jntadr[0]]
    sim.data.qpos[adr:adr + 3] = [1.5, 0.0, 0.05]  # off the table, on the floor
    mujoco.mj_forward(sim.model, sim.data)
    assert where(sim, b) == "floor" and where(sim, a) == "table"
    sim.close()


def test_a_tilted_rim_grasp_knows_its_object_hangs_lower_and_lifts_higher_for_it():
    from autograsp.grasping.feasibility import lift_for
    from autograsp.grasping.parametric import HandSpec
    from autograsp.skills.slide_to_edge import overhang_grasps
    from autograsp.world.scene import SceneSpec

    hand = HandSpec("parallel", max_opening=0.08, finger_depth=0.03, tip_clearance=0.022)
    gs = overhang_grasps(hand, _plate((0.40, 0.45 - 0.11 + 0.05)), TABLE, SceneSpec(objects=[]))
    level = [g for g in gs if abs(g.approach[2]) < 1e-9]
    steep = [g for g in gs if g.approach[2] < -0.7]
    assert level and steep
    assert all(abs(g.info["hang_m"] - 0.0075) < 1e-4 and lift_for(g, 0.15) == 0.15 for g in level)
    # 45 deg down, the far rim ~19 cm along the pads: ~13 cm below the hand.
    assert all(0.10 < g.info["hang_m"] < 0.16 and abs(lift_for(g, 0.15) - (g.info["hang_m"] + 0.05)) < 1e-9
               for g in steep)
    np.testing.assert_allclose(level[0].info["object_centre"][:2], [0.40, 0.39], atol=0.005)


def test_the_rule_based_selector_picks_the_skill_from_the_plan_and_the_geometry():
    from types import SimpleNamespace

    from autograsp.behaviors.pick_config import PickConfig
    from autograsp.behaviors.skill_select import SIMPLE_PICK, SLIDE_AWAY, SLIDE_TO_EDGE, choose
    from autograsp.grasping.parametric import HandSpec

    brick, view, _ = _scene(wall_x=0.46)
    plate = _plate((0.4, 0.0))
    can = replace(brick, shape="cylinder", extents=np.array([0.066, 0.066, 0.12]),
                  pose=Pose(np.array([0.4, 0.0, TABLE + 0.06]), np.array([1.0, 0, 0, 0])))
    pp = SimpleNamespace(grasp_method=None, scene=SimpleNamespace(conveyor=None), cfg=PickConfig(slide_to_edge=True),
                         hand_spec=HandSpec("parallel", 0.08), grasp_planner=SimpleNamespace(clearance=0.01))
    plan = SimpleNamespace(collision_free=3, flat=True)
    blocked = SimpleNamespace(collision_free=0, flat=True)
    assert choose(pp, plate, view, None) == SLIDE_TO_EDGE  # no grasp across a 22 cm plate
    assert choose(pp, brick, view, None) == SLIDE_AWAY  # low, no executable grasp: away from what blocks it
    assert choose(pp, can, view, None) == SIMPLE_PICK  # 12 cm tall: not slid (nothing applies)
    assert choose(pp, brick, view, blocked) == SLIDE_AWAY and choose(pp, brick, view, plan) == SIMPLE_PICK
    # Slide-to-edge off: a plate has no skill; a plugged-in grasp method gets the simple pick only.
    assert choose(replace_ns(pp, cfg=PickConfig(slide_to_edge=False)), plate, view, None) == SIMPLE_PICK
    assert choose(replace_ns(pp, grasp_method=object()), brick, view, blocked) == SIMPLE_PICK


def replace_ns(ns, **kw):
    from types import SimpleNamespace

    return SimpleNamespace(**{**vars(ns), **kw})


def _can(xy=(0.40, 0.0), d=0.066, h=0.12, shape="cylinder", n=400):
    """An upright can's estimate with points on its side."""
    rng = np.random.default_rng(0)
    a, z = rng.uniform(0, 2 * np.pi, n), rng.uniform(0, h, n)
    P = np.column_stack([xy[0] + d / 2 * np.cos(a), xy[1] + d / 2 * np.sin(a), TABLE + z])
    return ObjectEstimate(shape, {"radius": d / 2, "height": h}, Pose(np.array([*xy, TABLE + h / 2]), np.array([1.0, 0, 0, 0])),
                          np.array([d, d, h]), P, np.zeros(n, dtype=int), 0.001, {})


def test_push_to_vertical_finds_the_wall_beside_a_can_and_pushes_straight_at_it():
    from autograsp.grasping.parametric import GraspKind, HandSpec
    from autograsp.skills import push_to_vertical as ptv

    _, _, sdf = _scene(wall_x=0.45)  # the wall's face ~1 cm past the can's side
    can = _can((0.40, 0.0))
    s = ptv.surface(can, TABLE, sdf)
    assert s is not None and np.allclose(s.normal, [1.0, 0.0, 0.0], atol=0.05) and 0.0 <= s.gap < 0.03
    three = HandSpec("three_finger", 0.12, tip_clearance=0.022, span_opening=0.2)
    assert ptv.applies(can, TABLE, three, 0.01, s)
    gs = ptv.grasps(can, TABLE, three, s, 0.01)
    assert gs and all(g.kind is GraspKind.PUSH for g in gs)
    # Towards the wall (level or tilted down), closing along it, the push level, ending
    # with the open fingertips off the wall.
    assert all(g.approach[0] > 0.7 and g.approach[2] <= 1e-9 and abs(g.X_WG.rotation[0, 1]) < 1e-9 for g in gs)
    assert all(np.allclose(g.info["push_dir"], s.normal) and 0 < g.info["push_m"] <= s.gap + ptv.OVERPUSH + 1e-9
               for g in gs)
    assert any(abs(g.approach[2]) < 1e-9 for g in gs)  # a level one (seed 004: fingers parallel to the table)
    assert ptv.surface(can, TABLE, _scene(wall_x=None)[2]) is None  # nothing near: no skill
    assert ptv.surface(_can((0.30, 0.0)), TABLE, sdf) is None  # 11 cm from the wall: too far
    # A brick 1 cm high is not closed on from the side; a 17 cm wide box only by a hand
    # with a span that takes it.
    low = _can((0.40, 0.0), h=0.03)
    assert not ptv.applies(low, TABLE, three, 0.01, ptv.surface(low, TABLE, sdf))
    wide = _can((0.40, 0.0), d=0.17, h=0.2)
    ws = ptv.surface(_can((0.35, 0.0), d=0.17, h=0.2), TABLE, sdf)
    assert ws is not None and ptv.applies(_can((0.35, 0.0), d=0.17, h=0.2), TABLE, three, 0.01, ws)
    assert not ptv.applies(_can((0.35, 0.0), d=0.17, h=0.2), TABLE, HandSpec("parallel", 0.08), 0.004, ws)
    assert all(g.info["span"] for g in ptv.grasps(wide, TABLE, three, ws, 0.01))


def test_push_to_horizontal_is_for_round_objects_under_the_palm_swept_from_the_table():
    from autograsp.grasping.parametric import GraspKind, HandSpec
    from autograsp.skills import push_to_horizontal as pth

    three = HandSpec("three_finger", 0.12, tip_clearance=0.022, palm_depth=0.07)
    gripper = HandSpec("parallel", 0.08, tip_clearance=0.026, palm_depth=0.036)
    ball = replace(_can(d=0.07, h=0.07), shape="sphere")
    plum = replace(_can(d=0.05, h=0.05), shape="sphere")
    assert pth.applies(ball, TABLE, three, 0.01) and not pth.applies(ball, TABLE, gripper, 0.004)  # its palm on the ball
    assert pth.applies(plum, TABLE, gripper, 0.004)
    tape = _can(d=0.09, h=0.05)  # an upright cylinder no taller than wide: a tape roll
    assert pth.applies(tape, TABLE, three, 0.01)
    assert not pth.applies(_can(d=0.066, h=0.12), TABLE, three, 0.01)  # a standing can
    assert not pth.applies(replace(ball, shape="box"), TABLE, three, 0.01)
    assert not pth.applies(replace(_can(d=0.13, h=0.07), shape="sphere"), TABLE, three, 0.01)  # wider than the opening
    gs = pth.grasps(ball, TABLE, three)
    assert len(gs) == pth.YAWS and all(g.kind is GraspKind.SWEEP for g in gs)
    # Straight down over the centre, the tcp at the hand's height over the table.
    assert all(np.allclose(g.approach, [0, 0, -1]) and np.allclose(g.X_WG.pos, [0.40, 0.0, TABLE + 0.022]) for g in gs)
    assert all(g.pregrasp().pos[2] > TABLE + 0.07 for g in gs)  # from over its top


def test_a_side_approach_swept_over_a_wall_is_caught_where_its_ends_are_clear():
    from autograsp.grasping.collision import HandSpheres, swept_clearance
    from autograsp.grasping.parametric import Grasp

    _, _, sdf = _scene(wall_x=0.40)  # a wall 8 cm high across the path
    hand = HandSpheres(np.zeros((1, 3)), np.array([0.01]), np.zeros(0))
    R = np.array([[0.0, 0, 1], [0, 1, 0], [-1, 0, 0]])  # the tcp's z along +x, level
    g = Grasp(Pose.from_pos_mat(np.zeros(3), R), Pose.from_pos_mat(np.array([0.45, 0.0, TABLE + 0.04]), R),
              np.array([1.0, 0, 0]), 0.05, "parallel", pregrasp_offset=0.10)
    assert hand.clearance(g.X_WG, sdf) > 0 and hand.clearance(g.pregrasp(), sdf) > 0  # both ends clear
    assert swept_clearance(g, hand, sdf) < 0  # the path through the wall
    over = replace(g, X_WG=Pose.from_pos_mat(np.array([0.45, 0.0, TABLE + 0.12]), R))
    assert swept_clearance(over, hand, sdf) > 0
