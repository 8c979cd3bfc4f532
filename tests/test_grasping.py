"""Parametric grasps on primitives (seed 002 §III.B)."""

import numpy as np
import pytest

from autograsp.errors import ConfigError
from autograsp.grasping.parametric import GraspKind, HandSpec, ParametricPlanner
from autograsp.spatial import Pose

X_WO = Pose(np.array([0.45, 0.0, 0.8]), (np.cos(0.2), 0.0, 0.0, np.sin(0.2)))  # yawed 0.4 rad


def _planner(opening=0.08, **kw):
    return ParametricPlanner(HandSpec("parallel", opening), **kw)


def test_grasp_frames_are_rigid_and_follow_the_object_pose():
    for shape, params in (("sphere", {"radius": 0.03}), ("cylinder", {"radius": 0.03, "height": 0.1}),
                          ("box", {"size": (0.05, 0.06, 0.08)})):
        grasps = _planner().plan(shape, params, X_WO)
        assert len(grasps) > 10
        for g in grasps:
            R = g.X_WG.rotation
            np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-9)
            np.testing.assert_allclose((X_WO @ g.X_OG).pos, g.X_WG.pos, atol=1e-12)
            np.testing.assert_allclose(g.approach, R[:, 2], atol=1e-12)
            assert g.approach[2] <= 1e-9  # never from below the table
            assert np.linalg.norm(g.pregrasp().pos - g.X_WG.pos) == pytest.approx(g.pregrasp_offset)


def test_sphere_and_cylinder_side_grasps_point_at_the_axis():
    for g in _planner().plan("sphere", {"radius": 0.03}, X_WO):
        np.testing.assert_allclose(g.X_WG.pos, X_WO.pos, atol=1e-12)  # closes around the centre
    for g in _planner().plan("cylinder", {"radius": 0.03, "height": 0.1}, X_WO):
        if g.provenance.endswith("side"):
            axis_point = X_WO.pos + (g.X_WG.pos - X_WO.pos) @ X_WO.rotation[:, 2] * X_WO.rotation[:, 2]
            np.testing.assert_allclose(g.X_WG.pos, axis_point, atol=1e-12)
            assert abs(g.approach @ X_WO.rotation[:, 2]) < 1e-9  # horizontal approach
            assert abs(g.X_WG.rotation[:, 1] @ X_WO.rotation[:, 2]) < 1e-9  # closes across the diameter


def test_maximum_opening_and_safe_edge_distance():
    box = {"size": (0.05, 0.12, 0.08)}  # 12 cm is too wide for an 8 cm gripper
    grasps = _planner().plan("box", box, X_WO)
    assert grasps and all(g.width + 0.01 <= 0.08 for g in grasps)
    assert not any("closey" in g.provenance for g in grasps)
    # Contacts stay safe_edge from the edges along the free axis.
    for g in _planner(safe_edge=0.015).plan("box", box, X_WO):
        p = g.X_OG.pos
        assert np.all(np.abs(p) <= np.array(box["size"]) / 2 + 1e-9)
    assert _planner(opening=0.05).plan("sphere", {"radius": 0.03}, X_WO) == []


def test_count_or_spacing():
    cyl = {"radius": 0.03, "height": 0.2}
    by_count = _planner(count=3, angles=8).plan("cylinder", cyl, X_WO)
    assert sum(g.provenance.endswith("side") for g in by_count) == 3 * 8
    by_spacing = _planner(count=None, spacing=0.045, angles=8, safe_edge=0.01).plan("cylinder", cyl, X_WO)
    heights = sorted({round(float(g.X_OG.pos[2]), 6) for g in by_spacing if g.provenance.endswith("side")})
    assert np.allclose(np.diff(heights), 0.045)


def test_bad_shape_and_parameters_are_named():
    with pytest.raises(ConfigError, match="shape 'torus'"):
        _planner().plan("torus", {}, X_WO)
    with pytest.raises(ConfigError, match="count"):
        _planner(count=0)
    # A hand is described by its geometry, not its name: a user's "claw" plans grasps.
    assert _planner().hand.kind == "parallel" and HandSpec("claw", 0.08).max_opening == 0.08
    with pytest.raises(ConfigError, match="max_opening"):
        HandSpec("parallel", 0.0)


def test_collision_filter_drops_grasps_into_the_table_and_neighbours():
    from autograsp.grasping.collision import HandSpheres, collision_free
    from autograsp.planning.sdf import SignedDistanceField
    from autograsp.world.build import build_world
    from autograsp.world.scene import RobotSpec, SceneSpec

    world = build_world(SceneSpec(objects=[], bin=None, robot=RobotSpec(hand="parallel", head=False), cameras=[]))
    hand = HandSpheres.open_hand(world)
    assert len(hand.radii) > 3
    # An obstacle field with the table top (z < 0.75) and a block at y in [0.06, 0.2].
    res = 0.01
    lo = np.array([0.2, -0.3, 0.6])
    shape = (50, 60, 50)
    ax = [lo[k] + res * (np.arange(shape[k]) + 0.5) for k in range(3)]
    P = np.stack(np.meshgrid(*ax, indexing="ij"), -1)
    occ = (P[..., 2] < 0.75) | ((P[..., 1] > 0.06) & (P[..., 1] < 0.2) & (P[..., 2] < 0.9) & (np.abs(P[..., 0] - 0.45) < 0.1))
    sdf = SignedDistanceField.from_occupancy(occ, lo + 0.5 * res, res)
    X = Pose(np.array([0.45, 0.0, 0.8]), (1.0, 0.0, 0.0, 0.0))
    grasps = _planner().plan("box", {"size": (0.04, 0.04, 0.1)}, X)
    kept = collision_free(grasps, hand, sdf)
    assert 0 < len(kept) < len(grasps)
    for g in kept:  # nothing approaches from the block's side (+y) or closes into it
        assert g.approach[1] > -0.5
        assert hand.clearance(g.X_WG, sdf) >= 0.003
    dropped = [g for g in grasps if all(g is not k for k in kept)]
    assert any(g.approach[1] < -0.5 for g in dropped)


def test_selection_filters_unreachable_and_orders_by_score():
    from autograsp.grasping.select import STRATEGIES, select
    from autograsp.kinematics.ik import IKSolver
    from autograsp.reach.maps import build
    from autograsp.world.build import build_world
    from autograsp.world.scene import RobotSpec, SceneSpec

    ik = IKSolver(build_world(SceneSpec(objects=[], bin=None, robot=RobotSpec(head=False), cameras=[])))
    m = build(ik.chain, voxel=0.05, n_dirs=32, samples=1_000_000)
    X_WB = Pose.from_pos_mat(ik.chain.base_p, ik.chain.base_R)
    near = Pose(np.array([0.45, 0.0, 0.85]), (1.0, 0.0, 0.0, 0.0))
    far = Pose(np.array([2.5, 0.0, 0.85]), (1.0, 0.0, 0.0, 0.0))  # out of the arm's reach
    grasps = _planner().plan("cylinder", {"radius": 0.03, "height": 0.1}, near)
    grasps += _planner().plan("cylinder", {"radius": 0.03, "height": 0.1}, far)
    current = ik.fk(ik.limits.mean(1))
    sel = select(grasps, m, X_WB, current)
    assert sel.candidates == len(grasps) and 0 < sel.reachable <= len(grasps) // 2
    assert all(np.linalg.norm(g.X_WG.pos - near.pos) < 0.1 for g in sel.grasps)
    scores = [g.score for g in sel.grasps]
    assert scores == sorted(scores, reverse=True) and 0 <= min(scores) and max(scores) <= 1
    rand = select(grasps, m, X_WB, current, strategy="random", rng=np.random.default_rng(1))
    assert sorted(g.score for g in rand.grasps) == sorted(scores)
    none = select(grasps[len(grasps) // 2:], m, X_WB, current)
    assert none.grasps == [] and none.reason == "no reachable grasp"
    with pytest.raises(ConfigError, match="known: "):
        select(grasps, m, X_WB, current, strategy="best_guess")
    assert set(STRATEGIES) >= {"random", "highest_score"}


def test_antipodal_pairs_are_inside_the_friction_cone_and_the_opening():
    import trimesh

    from autograsp.grasping.antipodal import AntipodalSampler

    mesh = trimesh.creation.box(extents=(0.05, 0.03, 0.1))
    mesh.apply_translation([0.5, 0.0, 0.8])
    pts, face = trimesh.sample.sample_surface(mesh, 1500, seed=0)
    normals = mesh.face_normals[face]
    for hand in (HandSpec("parallel", 0.08), HandSpec("three_finger", 0.12, 0.03)):
        s = AntipodalSampler(hand, friction=0.4)
        grasps = s.plan(pts, normals)
        assert len(grasps) == 200
        for g in grasps:
            (p1, p2), (n1, n2) = g.info["contacts"], g.info["normals"]
            u = (p2 - p1) / np.linalg.norm(p2 - p1)
            assert -n1 @ u >= np.cos(s.cone_half_angle) - 1e-9 and n2 @ u >= np.cos(s.cone_half_angle) - 1e-9
            assert g.width + s.clearance <= hand.max_opening + 1e-12
            R = g.X_WG.rotation
            np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-9)
            np.testing.assert_allclose(R[:, 1], u, atol=1e-9)  # the fingers close along the pair
            np.testing.assert_allclose(g.X_WG.pos, (p1 + p2) / 2, atol=1e-12)
            assert g.approach[2] <= 1e-9  # from above or the side, never from under the table
        # On a box the pairs span two parallel faces: 3 or 5 cm (10 cm is too wide for the gripper).
        widths = np.array([g.width for g in grasps])
        if hand.kind == "parallel":
            assert np.all((np.abs(widths - 0.03) < 1e-3) | (np.abs(widths - 0.05) < 1e-3))
    # Nothing antipodal fits an opening smaller than every pair.
    assert AntipodalSampler(HandSpec("parallel", 0.02)).plan(pts, normals) == []


def test_pregrasp_database_places_stored_grasps_and_rejects_infeasible_ones(tmp_path):
    from autograsp.grasping.pregrasp import PregraspDB
    from autograsp.world.objects import ObjectSpec, build_object

    db = PregraspDB.default()
    hammer = build_object(ObjectSpec(kind="hammer"), "h")
    X = Pose(np.array([0.5, 0.1, 0.77]), (np.cos(0.4), 0.0, 0.0, np.sin(0.4)))  # yawed 0.8 rad
    grasps, why = db.grasps("hammer", X, hammer.half_extents, HandSpec("parallel", 0.08), plane_height=0.75)
    assert {g.provenance for g in grasps} == {"database/hammer/handle", "database/hammer/handle_by_head"}
    for g in grasps:
        np.testing.assert_allclose((X @ g.X_OG).pos, g.X_WG.pos, atol=1e-12)
        np.testing.assert_allclose(g.approach, [0, 0, -1], atol=1e-9)
        assert g.info["sequence"] == "flat" and g.width == pytest.approx(0.03, abs=1e-3)
    # The handle entry sits on the handle: 53 % of the half length towards -x, yawed with the object.
    h = next(g for g in grasps if g.provenance.endswith("/handle"))
    np.testing.assert_allclose(h.X_WG.pos, X.pos + X.rotation @ np.array([-0.53 * hammer.half_extents[0], 0, 0]),
                               atol=1e-12)
    # A bottle lying on its side: the neck-from-above entry now approaches sideways; the
    # mug is too wide for the gripper.
    bottle = build_object(ObjectSpec(kind="bottle"), "b")
    lying = Pose(np.array([0.5, 0.0, 0.8]), (np.cos(np.pi / 4), np.sin(np.pi / 4), 0.0, 0.0))
    ok, why = db.grasps("bottle", lying, bottle.half_extents, HandSpec("parallel", 0.08), max_tilt_deg=35)
    assert "database/bottle/neck_top" not in {g.provenance for g in ok}
    assert any("neck_top" in w and "deg from straight down" in w for w in why)
    mug = build_object(ObjectSpec(kind="mug"), "m")
    ok, why = db.grasps("mug", X, mug.half_extents, HandSpec("three_finger", 0.07, 0.03))
    assert ok == [] and all("opening" in w for w in why)
    assert db.grasps("plum", X, mug.half_extents, HandSpec("parallel", 0.08))[0] == []
    # A user's file: errors name the entry and what is allowed.
    f = tmp_path / "mine.yaml"
    f.write_text("cup:\n  - {name: a, hand: claw, pos: [0, 0, 0], approach: [0, 0, -1], closing: [0, 1, 0], "
                 "width: 0.03, sequence: regular}\n")
    with pytest.raises(ConfigError, match=r"cup\[0\]\.hand: unknown hand 'claw'"):
        PregraspDB.load(f)
    f.write_text("cup:\n  - {name: a, pos: [0, 0, 0], approach: [0, 0, -1], closing: [0, 0.5, 1], "
                 "width: 0.03, sequence: regular}\n")
    with pytest.raises(ConfigError, match="perpendicular"):
        PregraspDB.load(f)
    f.write_text("cup:\n  - {name: a, pos: [0, 0, 0], approach: [0, 0, -1], closing: [0, 1, 0], "
                 "width: 0.03, sequence: jump}\n")
    with pytest.raises(ConfigError, match="unknown sequence 'jump'"):
        PregraspDB.load(f)


def _box_estimate(size, pos, yaw):
    from autograsp.perception.scene import ObjectEstimate

    c, s = np.cos(yaw), np.sin(yaw)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return ObjectEstimate("box", {"size": tuple(size)}, Pose.from_pos_mat(np.asarray(pos, dtype=float), R),
                          np.asarray(size, dtype=float), np.zeros((0, 3)), np.zeros(0, dtype=int), 0.001)


def test_small_flat_objects_get_the_two_finger_pinch():
    from autograsp.grasping.tabletop import candidates

    table = 0.75
    brick = _box_estimate((0.032, 0.016, 0.0115), (0.5, 0.1, table + 0.00575), 0.4)
    tf = ParametricPlanner(HandSpec("three_finger", 0.12, 0.03, pinch_offset=0.042), clearance=0.01)
    grasps, flat = candidates(tf, brick, table)
    assert flat and grasps and all(g.kind is GraspKind.PINCH for g in grasps)
    short = brick.pose.rotation[:, 1]  # the brick's 1.6 cm side
    assert any(g.fallback for g in grasps) and not all(g.fallback for g in grasps)
    yawed = [g for g in grasps if "/yaw" in g.provenance]
    assert yawed and all(g.fallback for g in yawed)  # small all round: pinched from other sides too
    for g in grasps:
        R = g.X_WG.rotation
        # The pinching fingers close along the tcp's x, across the narrow side (end to end
        # for the fallbacks; 30 deg off either for the turned ones), and meet where the
        # grasp centre is: 4.2 cm along the tcp's y, on the object.
        along = abs(R[:, 0] @ short)
        if "/yaw" in g.provenance:
            assert min(abs(along - np.cos(np.radians(30))), abs(along - np.sin(np.radians(30)))) < 1e-6
        else:
            assert (along < 0.01 if g.fallback else along > 0.99) and g.approach[2] < -0.99
        meet = g.X_WG.pos + 0.042 * R[:, 1]
        np.testing.assert_allclose(meet, g.centre_W, atol=1e-9)
        assert np.linalg.norm(meet[:2] - brick.pose.pos[:2]) < 0.02
    # A flat tool is pinched across its handle too; a flat box wider than the pinch, a
    # tall object and the gripper (no pinch) keep the regular grasps.
    tool = _box_estimate((0.18, 0.025, 0.02), (0.5, 0.1, table + 0.01), 0.0)
    g_tool = candidates(tf, tool, table)[0]
    assert g_tool and all(g.kind is GraspKind.PINCH and abs(g.X_WG.rotation[:, 0] @ [0, 1, 0]) > 0.99 for g in g_tool)
    assert not any(g.fallback for g in g_tool)  # 18 cm: no end-to-end pinch
    wide = _box_estimate((0.10, 0.07, 0.02), (0.5, 0.1, table + 0.01), 0.0)
    tall = _box_estimate((0.03, 0.02, 0.06), (0.5, 0.1, table + 0.03), 0.0)
    par = ParametricPlanner(HandSpec("parallel", 0.08), clearance=0.004)
    for planner, obj in ((tf, wide), (par, brick)):
        g = candidates(planner, obj, table)[0]
        assert g and not any(x.kind is GraspKind.PINCH for x in g)
    # A small object that is not flat: regular grasps, and pinches from above only as
    # fallbacks (for one against a wall).
    g = candidates(tf, tall, table)[0]
    pinches = [x for x in g if x.kind is GraspKind.PINCH]
    assert len(pinches) < len(g) and pinches and all(x.fallback and x.approach[2] < -0.99 for x in pinches)


def test_low_objects_wider_than_the_hand_are_spanned_from_the_table_up():
    from autograsp.grasping.tabletop import candidates

    table = 0.75
    book = _box_estimate((0.16, 0.235, 0.032), (0.5, 0.1, table + 0.016), 0.3)
    tf = ParametricPlanner(HandSpec("three_finger", 0.12, 0.03, pinch_offset=0.042, span_opening=0.20), clearance=0.01)
    grasps, _ = candidates(tf, book, table)
    # Only the 16 cm side fits the 20 cm span (less its 2 cm clearance); none of the
    # regular grasps fit the 12 cm opening.
    assert grasps and all(g.kind is GraspKind.SPAN for g in grasps)
    short = book.pose.rotation[:, 0]
    for g in grasps:
        assert abs(g.X_WG.rotation[:, 1] @ short) > 0.99 and g.approach[2] < -0.98
        assert abs(g.X_WG.pos[2] - (table + 0.005)) < 1e-9 and abs(g.width - 0.16) < 1e-9
    # Not a hand without a span, not a tall object, not what the regular opening takes.
    no_span = ParametricPlanner(HandSpec("three_finger", 0.12, 0.03, pinch_offset=0.042), clearance=0.01)
    assert candidates(no_span, book, table)[0] == []
    tall = _box_estimate((0.16, 0.235, 0.09), (0.5, 0.1, table + 0.045), 0.3)
    assert not any(g.kind is GraspKind.SPAN for g in candidates(tf, tall, table)[0])
    fallen = _box_estimate((0.16, 0.21, 0.06), (0.5, 0.1, table + 0.03), 0.3)  # a cracker box on its side
    assert any(g.kind is GraspKind.SPAN for g in candidates(tf, fallen, table)[0])
    box = _box_estimate((0.09, 0.07, 0.04), (0.5, 0.1, table + 0.02), 0.0)
    g_box = candidates(tf, box, table)[0]
    assert g_box and not any(g.kind is GraspKind.SPAN for g in g_box)
    # An object the regular opening takes across one side is not spanned across the other.
    long_box = _box_estimate((0.037, 0.118, 0.037), (0.5, 0.1, table + 0.0185), 0.0)
    g_long = candidates(tf, long_box, table)[0]
    assert g_long and not any(g.kind is GraspKind.SPAN for g in g_long)


def test_the_palm_stays_above_a_part_the_estimate_leaves_out():
    from autograsp.grasping.tabletop import candidates
    from autograsp.robots.config import parallel_hand

    # A bottle's body fitted as a 15 cm cylinder, its neck (up to 21 cm) unexplained: the
    # gripper's palm, 3.8 cm behind its tcp, came down on the neck.
    table = 0.75
    body = _box_estimate((0.067, 0.067, 0.15), (0.4, 0.0, table + 0.075), 0.0)
    spec = HandSpec.from_config(parallel_hand())
    par = ParametricPlanner(spec, clearance=0.004)
    plain = [g for g in candidates(par, body, table)[0] if g.approach[2] < -0.99]
    necked = [g for g in candidates(par, body, table, crown=table + 0.21)[0] if g.approach[2] < -0.99]
    assert plain and necked
    assert all(abs(g.X_WG.pos[2] - (table + 0.15 - 0.02)) < 1e-6 for g in plain)  # pads 2 cm under the top
    assert all(g.X_WG.pos[2] >= table + 0.21 - spec.palm_depth - 1e-9 for g in necked)
    assert all(g.pregrasp_offset >= 0.05 + table + 0.21 - g.X_WG.pos[2] - 1e-9 for g in necked)
    # A crown under the top changes nothing.
    low = [g for g in candidates(par, body, table, crown=table + 0.1)[0] if g.approach[2] < -0.99]
    assert [g.X_WG.pos[2] for g in low] == [g.X_WG.pos[2] for g in plain]


def test_straight_down_grasps_are_pitched_about_their_closing_axis_on_request():
    from autograsp.grasping.tabletop import PITCHES, candidates
    from autograsp.perception.scene import ObjectEstimate

    table = 0.75
    can = ObjectEstimate("cylinder", {"radius": 0.033, "height": 0.1}, Pose(np.array([0.3, 0.1, table + 0.05]), np.array([1.0, 0, 0, 0])),
                         np.array([0.066, 0.066, 0.1]), np.zeros((0, 3)), np.zeros(0, dtype=int), 0.001)
    par = ParametricPlanner(HandSpec("parallel", 0.08), clearance=0.004)
    plain = candidates(par, can, table)[0]
    pitched = candidates(par, can, table, pitched=True)[0]
    down = [g for g in plain if g.approach[2] < -0.99]
    assert down and all(g.approach[2] < -0.99 or abs(g.approach[2]) < 0.1 for g in plain)  # top or side only
    extra = [g for g in pitched if "/pitch" in g.provenance]
    assert len(extra) == 2 * len(PITCHES) * len(down) and len(pitched) == len(plain) + len(extra)
    tilts = sorted({round(float(np.degrees(np.arccos(-g.approach[2])))) for g in extra})
    assert tilts == [20, 35]
    for g in extra:  # turned about the closing axis: the fingers close along the same line, as wide
        assert any(abs(g.X_WG.rotation[:, 1] @ d.X_WG.rotation[:, 1]) > 0.999 and g.width == d.width for d in down)
    # A box's are pitched anyway; a sphere's never (its grasps come at latitudes).
    box = _box_estimate((0.05, 0.04, 0.08), (0.3, 0.1, table + 0.04), 0.2)
    assert any("/pitch" in g.provenance for g in candidates(par, box, table)[0])
    ball = ObjectEstimate("sphere", {"radius": 0.03}, Pose(np.array([0.3, 0.1, table + 0.03]), np.array([1.0, 0, 0, 0])), np.full(3, 0.06),
                          np.zeros((0, 3)), np.zeros(0, dtype=int), 0.001)
    assert not any("/pitch" in g.provenance for g in candidates(par, ball, table, pitched=True)[0])


def test_three_finger_side_fingers_must_both_reach_the_object():
    from autograsp.grasping.tabletop import candidates

    # Narrower along the tcp's x than the side fingers reach (1.5 cm either side of the
    # tcp, overlapping by 5 mm), both pass beside the object: those grasps go last.
    table = 0.75
    tf = ParametricPlanner(HandSpec("three_finger", 0.12, 0.03, pinch_offset=0.042, paired_fingers=True), clearance=0.01)
    small = _box_estimate((0.029, 0.016, 0.038), (0.5, 0.1, table + 0.019), 0.3)
    g = candidates(tf, small, table)[0]
    regular = [x for x in g if x.kind is GraspKind.REGULAR]
    pinches = [x for x in g if x.kind is GraspKind.PINCH]
    assert regular and all(x.fallback for x in regular)
    assert pinches and any(not x.fallback for x in pinches)
    # A T profile 1.5 cm across and 8 cm long: closed end to end (the tcp's y along its
    # length), last; across (its x along the length), first.
    long_thin = _box_estimate((0.015, 0.08, 0.04), (0.5, 0.1, table + 0.02), 0.3)
    along = long_thin.pose.rotation[:, 1]
    down = [x for x in candidates(tf, long_thin, table)[0] if x.kind is GraspKind.REGULAR and x.approach[2] < -0.99]
    ends = [x for x in down if abs(x.X_WG.rotation[:, 1] @ along) > 0.99]
    across = [x for x in down if abs(x.X_WG.rotation[:, 0] @ along) > 0.99]
    assert ends and across and all(x.fallback for x in ends) and not any(x.fallback for x in across)
    # A hand without paired fingers keeps them all.
    solo = ParametricPlanner(HandSpec("three_finger", 0.12, 0.03, pinch_offset=0.042), clearance=0.01)
    assert not any(x.fallback for x in candidates(solo, long_thin, table)[0] if x.kind is GraspKind.REGULAR)


def test_the_open_hand_must_not_reach_into_the_object():
    from types import SimpleNamespace

    from autograsp.grasping.collision import HandSpheres, opens_into

    # A gripper's open pads 4 cm either side of the tcp, 3 cm deep: over a cylinder 6 cm
    # across they are clear; over an upturned bowl's flared side (10 cm across 2 cm under
    # the tcp) they reach into it. (The tcp's z points down, along the approach.)
    table = 0.75
    pads = HandSpheres(np.array([[0.0, y, z] for y in (-0.045, 0.045) for z in np.arange(0.0, 0.031, 0.0025)]), np.full(26, 0.005))
    g = SimpleNamespace(X_WG=Pose(np.array([0.5, 0.0, table + 0.04]), np.array([0.0, 1.0, 0.0, 0.0])),
                        approach=np.array([0.0, 0.0, -1.0]), pregrasp_offset=0.08)

    def ring(r, z):
        a = np.linspace(0, 2 * np.pi, 90, endpoint=False)
        return np.c_[0.5 + r * np.cos(a), r * np.sin(a), np.full(a.size, z)]

    can = np.vstack([ring(0.03, z) for z in np.linspace(table + 0.005, table + 0.05, 10)])
    bowl = np.vstack([ring(0.03 + 0.6 * (table + 0.05 - z), z) for z in np.linspace(table + 0.005, table + 0.05, 10)])
    assert not opens_into(g, pads, can, table)
    assert opens_into(g, pads, bowl, table)
    assert not opens_into(g, pads, np.zeros((0, 3)), table)
    # A tape roll's top (a ring 5 cm high, 3.5-5 cm in radius) under one pad: where the
    # hand stops, that pad is 1 cm under the top, clear of what the camera sees of it; on
    # the way down from the pre-grasp it comes through the top.
    top = np.vstack([ring(r, table + 0.05) + [0.0, 0.045 + 0.0425, 0.0] for r in np.linspace(0.035, 0.05, 6)])
    assert not opens_into(SimpleNamespace(**{**vars(g), "pregrasp_offset": 0.0}), pads, top, table)
    assert opens_into(g, pads, top, table)


def test_a_box_whose_seen_mass_is_off_its_centre_is_also_grasped_over_the_mass():
    from autograsp.grasping.tabletop import MASS_OFFSET, at_mass_centre
    from autograsp.perception.scene import ObjectEstimate

    # A spatula-like box 23 x 5 x 2 cm: its blade (y < 0) lies flat, its handle half as
    # high; seen from above, each point stands for a column of its height.
    size = np.array([0.05, 0.23, 0.02])
    pose = Pose.from_pos_mat(np.array([0.5, 0.0, 0.76]), np.eye(3))
    xs, ys = np.meshgrid(np.linspace(-0.024, 0.024, 10), np.linspace(-0.114, 0.114, 40))
    top = np.where(ys < 0, 0.01, 0.0)  # the blade's top over the box's middle; the handle's 1 cm lower
    P = np.column_stack([0.5 + xs.ravel(), ys.ravel(), 0.76 + top.ravel()])
    obj = ObjectEstimate("box", {"size": size}, pose, size, P, np.zeros(len(P), dtype=int), float("nan"))
    grasps = _planner().plan("box", {"size": size}, pose)
    moved = at_mass_centre(grasps, obj)
    down = [g for g in grasps if g.approach[2] < -0.99]
    assert moved and len(moved) == len(down)
    shift = {tuple(np.round(g.X_WG.pos - d.X_WG.pos, 9)) for g, d in zip(moved, down)}
    assert len(shift) == 1  # every one moved the same way: towards the blade, along the box
    (dx, dy, dz), = shift
    assert dy < -MASS_OFFSET and abs(dx) < 1e-6 and dz == 0.0
    for g, d in zip(moved, down):
        np.testing.assert_allclose(g.X_WG.quat, d.X_WG.quat)
        np.testing.assert_allclose((pose @ g.X_OG).pos, g.X_WG.pos, atol=1e-9)
        assert g.provenance.endswith("/at_mass")
    # Uniform heights: the mass over the centre, nothing added.
    flat = ObjectEstimate("box", {"size": size}, pose, size, P * [1, 1, 0] + [0, 0, 0.77], np.zeros(len(P), dtype=int),
                          float("nan"))
    assert at_mass_centre(grasps, flat) == []


def test_a_round_object_beside_a_wall_is_also_grasped_square_to_the_wall():
    """A bottle 1.5 cm from a wall, seen as an unknown shape whose box yaw is the noise's
    (40 deg): every straight-down grasp across that box puts the 20 cm palm into the wall;
    boxed square to the wall, the hand closes along it, clear of it. A rectangle turned
    to the wall is not re-boxed (closed across its corners it would turn)."""
    from autograsp.grasping.collision import HandSpheres, collision_free, obstacle_facing
    from autograsp.grasping.tabletop import candidates, turned_to
    from autograsp.perception.scene import ObjectEstimate
    from autograsp.planning.sdf import SignedDistanceField
    from autograsp.world.build import build_world
    from autograsp.world.scene import RobotSpec, SceneSpec

    table, r, wall_y = 0.75, 0.031, 0.43
    c = np.array([0.4, wall_y - r - 0.015, table + 0.1])
    a = np.random.default_rng(0).uniform(0, 2 * np.pi, 400)
    z = np.random.default_rng(1).uniform(table, table + 0.2, 400)
    P = np.column_stack([c[0] + r * np.cos(a), c[1] + r * np.sin(a), z])
    yaw = np.radians(40.0)
    R = Pose(c, (np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2))).rotation
    ext = np.append(np.ptp((P - c) @ R[:, :2], axis=0), 0.2)
    bottle = ObjectEstimate("unknown", {}, Pose.from_pos_mat(c, R), ext, P, np.zeros(len(P), dtype=int), float("nan"))
    res = 0.01
    lo = np.array([c[0] - 0.25, c[1] - 0.25, table - 0.06])
    ax = [lo[k] + res * (np.arange(n) + 0.5) for k, n in enumerate((50, 50, 46))]
    G = np.stack(np.meshgrid(*ax, indexing="ij"), -1)
    sdf = SignedDistanceField.from_occupancy((G[..., 1] > wall_y) & (G[..., 2] < table + 0.25), lo + 0.5 * res, res)

    facing = obstacle_facing(bottle, table, sdf)
    assert facing is not None and facing @ [0.0, 1.0, 0.0] > 0.95
    turned = turned_to(bottle, facing)
    assert turned is not None and turned.shape == "box" and abs(turned.pose.rotation[:, 0] @ facing) > 0.999
    assert np.all(turned.extents[:2] < 0.075)  # a round footprint's box: about as large turned

    world = build_world(SceneSpec(objects=[], bin=None, robot=RobotSpec(hand="parallel", head=False), cameras=[]))
    hand = HandSpheres.open_hand(world)
    planner = _planner(clearance=0.01)
    down = [g for g in candidates(planner, bottle, table)[0] if g.approach[2] < -0.99]
    down_turned = [g for g in candidates(planner, turned, table)[0] if g.approach[2] < -0.99]
    assert down and not collision_free(down, hand, sdf)
    kept = collision_free(down_turned, hand, sdf)
    assert kept and all(abs(g.X_WG.rotation[:, 1] @ facing) < 0.05 for g in kept)  # closing along the wall

    box = _box_estimate((0.06, 0.175, 0.23), c, np.radians(30.0))
    t = np.linspace(-1.0, 1.0, 25)
    rim = np.concatenate([np.column_stack([np.full(25, sx * 0.03), 0.0875 * t]) for sx in (-1, 1)]
                         + [np.column_stack([0.03 * t, np.full(25, sy * 0.0875)]) for sy in (-1, 1)])
    rim = np.column_stack([rim, np.zeros(len(rim))])
    box = ObjectEstimate("box", box.params, box.pose, box.extents, c + rim @ box.pose.rotation.T,
                         np.zeros(len(rim), dtype=int), 0.001)
    assert turned_to(box, facing) is None
    assert obstacle_facing(bottle, table, SignedDistanceField.from_occupancy(
        G[..., 1] > wall_y + 0.2, lo + 0.5 * res, res)) is None  # nothing within a hand's width
