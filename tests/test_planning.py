"""Planning: collision checking, the distance field, STOMP, RRT-Connect, Cartesian paths,
time parametrisation, and their failures."""

import math

import numpy as np
import pytest

from autograsp.control.trajectory import SplineTrajectory
from autograsp.errors import ConfigError
from autograsp.planning.cartesian import cartesian_path
from autograsp.planning.planner import MotionPlanner
from autograsp.planning.sdf import SignedDistanceField
from autograsp.planning.stomp import jerk_rms
from autograsp.spatial import Pose
from autograsp.world.build import build_world
from autograsp.world.scene import ObstacleSpec, RobotSpec, SceneSpec

DOWN = np.array([[1.0, 0, 0], [0, -1.0, 0], [0, 0, -1.0]])


@pytest.fixture(scope="module")
def blocked():
    """A partition across the table between two top-down hand poses."""
    scene = SceneSpec(objects=[], bin=None, robot=RobotSpec(head=False), cameras=[],
                      obstacles=[ObstacleSpec("block", (0.3, 0.06, 0.35), (0.5, 0.0, 0.925))])
    planner = MotionPlanner(build_world(scene))
    rng = np.random.default_rng(0)
    a = planner.ik.solve(Pose.from_pos_mat(np.array([0.5, 0.2, 0.85]), DOWN), rng=rng)
    b = planner.ik.solve(Pose.from_pos_mat(np.array([0.5, -0.2, 0.85]), DOWN), rng=rng)
    assert a.success and b.success
    return planner, a.q, b.q


def test_checker_finds_obstacle_table_and_self_collisions(blocked):
    planner, a, b = blocked
    cc = planner.checker
    assert cc.collision(a) is None and cc.collision(b) is None
    hit = cc.segment(a, b)
    assert hit is not None and "obstacle_block" in hit
    # Elbow folded into the base: a self-collision the simulation itself would ignore.
    rng = np.random.default_rng(0)
    kinds = set()
    for _ in range(400):
        h = cc.collision(rng.uniform(cc.limits[:, 0], cc.limits[:, 1]))
        if h:
            b1, b2 = h.split(" (")[0].split(" - ")
            kinds.add("self" if b1.startswith(("arm/", "hand/")) and b2.startswith(("arm/", "hand/")) else "world")
    assert kinds == {"self", "world"}


def test_distance_field_is_signed_and_matches_a_box():
    occ = np.zeros((40, 40, 40), dtype=bool)
    occ[15:25, 15:25, 15:25] = True  # a 20 cm cube at 1 cm voxels
    sdf = SignedDistanceField.from_occupancy(occ, (0.0, 0.0, 0.0), 0.01)
    centre = np.array([0.195, 0.195, 0.195])
    d, g = sdf.query(np.array([centre, centre + [0.2, 0, 0], [0.195, 0.195, 0.5]]))
    assert d[0] < -0.04  # deep inside
    assert abs(d[1] - (0.2 - 0.05)) < 0.011  # 15 cm from the face
    assert d[2] > 0.25  # beyond the grid: still free, and farther
    assert g[1, 0] > 0.9  # the gradient points away from the cube


def test_stomp_clears_an_obstacle_the_straight_line_hits(blocked):
    planner, a, b = blocked
    r = planner.plan(a, b, method="stomp", timeout=5.0)
    assert r.success, r.reason
    np.testing.assert_allclose(r.path[0], a)
    np.testing.assert_allclose(r.path[-1], b)
    assert planner.checker.path(r.path, chain=planner.chain) is None
    assert np.all(r.path >= planner.chain.limits[:, 0]) and np.all(r.path <= planner.chain.limits[:, 1])


def test_stomp_is_reproducible(blocked):
    planner, a, b = blocked
    p1 = planner.plan(a, b, method="stomp", timeout=5.0).path
    p2 = planner.plan(a, b, method="stomp", timeout=5.0).path
    np.testing.assert_array_equal(p1, p2)


def test_an_rrt_query_gives_the_same_path_whatever_was_planned_before(blocked):
    # OMPL has one seed generator per process: seeded once, a query's path depended on
    # how many queries came before it (a clearing scene's outcome on the scenes run first).
    planner, a, b = blocked
    first = planner.plan(a, b, method="rrt", timeout=5.0).path
    planner.plan(b, a, method="rrt", timeout=5.0)
    planner.plan(a, 0.5 * (a + b), method="rrt", timeout=5.0)
    np.testing.assert_array_equal(planner.plan(a, b, method="rrt", timeout=5.0).path, first)


def test_rrt_connect_finds_a_collision_free_path(blocked):
    planner, a, b = blocked
    r = planner.plan(a, b, method="rrt", timeout=5.0)
    assert r.success, r.reason
    assert planner.checker.path(r.path, chain=planner.chain) is None
    # STOMP's trajectory is the smoother of the two.
    s = planner.plan(a, b, method="stomp", timeout=5.0)
    assert jerk_rms(s.path) < jerk_rms(r.path)


def test_start_or_goal_in_collision_or_out_of_limits_is_explained(blocked):
    planner, a, b = blocked
    inside = planner.ik.solve(Pose.from_pos_mat(np.array([0.5, 0.0, 0.95]), DOWN), rng=np.random.default_rng(0))
    assert inside.success
    for method in ("stomp", "rrt"):
        r = planner.plan(a, inside.q, method=method)
        assert not r.success and r.reason.startswith("goal in collision") and "obstacle_block" in r.reason
        bad = a.copy()
        bad[3] = 0.5
        r = planner.plan(bad, b, method=method)
        assert not r.success and r.reason.startswith("start outside joint limits: joint 4")
    with pytest.raises(ConfigError, match="finite joint angles"):
        planner.plan(np.full(7, np.nan), b)
    with pytest.raises(ConfigError, match="plan method"):
        planner.plan(a, b, method="chomp")


def test_a_start_just_in_collision_escapes_to_the_nearest_free_configuration(blocked):
    planner, a, b = blocked
    inside = planner.ik.solve(Pose.from_pos_mat(np.array([0.5, 0.0, 0.95]), DOWN), rng=np.random.default_rng(0))
    # Just into the block: the first configuration in collision from a towards inside.
    cc = planner.checker
    s = next(a + (inside.q - a) * u for u in np.linspace(0, 1, 400) if cc.in_collision(a + (inside.q - a) * u))
    assert "obstacle_block" in cc.collision(s)
    for method in ("auto", "rrt"):
        r = planner.plan(s, b, method=method)
        assert r.success, r.reason
        assert np.array_equal(r.path[0], s) and 0 < r.info["escape_rad"] <= 0.08
        assert cc.path(r.path[1:]) is None  # free from the way out on
        assert np.allclose(r.path[-1], b)
        traj = planner.timed(r.path)
        assert planner.check_trajectory(traj, after_s=float(traj.times[1])) is None
    # Deep inside: nothing free near, and it says so.
    r = planner.plan(inside.q, b)
    assert not r.success and r.reason.startswith("start in collision") and "no free configuration within" in r.reason


def test_timed_trajectory_respects_velocity_and_acceleration_limits(blocked):
    planner, a, b = blocked
    path = planner.plan(a, b, method="stomp", timeout=5.0).path
    traj = planner.timed(path, speed=0.5)
    t = np.linspace(0, traj.duration, 2000)
    qd = np.array([traj.sample(x)[1] for x in t])
    qdd = np.array([traj.sample(x)[2] for x in t])
    assert np.all(np.abs(qd) <= 0.5 * planner.max_vel * 1.01)
    assert np.all(np.abs(qdd) <= 0.5 * planner.max_acc * 1.01)
    np.testing.assert_allclose(traj.sample(0.0)[0], a, atol=1e-9)
    np.testing.assert_allclose(traj.sample(traj.duration)[0], b, atol=1e-9)
    np.testing.assert_allclose(traj.sample(traj.duration)[1], 0.0, atol=1e-9)
    # Past its end it is at rest there: no acceleration left for the feedforward to apply.
    for q_, qd_, qdd_ in (traj.sample(traj.duration + 0.01), traj.sample(traj.duration + 1.0)):
        np.testing.assert_allclose(q_, b, atol=1e-9)
        assert not np.any(qd_) and not np.any(qdd_)
    assert planner.check_trajectory(traj) is None
    with pytest.raises(ConfigError, match="speed"):
        planner.timed(path, speed=2.0)
    with pytest.raises(ConfigError, match="limits > 0"):
        SplineTrajectory.fit(path, 0.0, 1.0)


def test_cartesian_line_and_its_unreachable_end(blocked):
    planner, a, _ = blocked
    X = planner.ik.fk(a)
    up = Pose(X.pos + np.array([0.0, 0.0, 0.1]), X.quat)
    r = cartesian_path(planner.ik, a, up, checker=planner.checker)
    assert r.success, r.reason
    tips = np.array([planner.ik.fk(q).pos for q in r.path])
    # Every waypoint on the vertical line through the start, 5 mm apart at most.
    assert np.max(np.linalg.norm(tips[:, :2] - X.pos[:2], axis=1)) < 1e-4
    assert np.max(np.linalg.norm(np.diff(tips, axis=0), axis=1)) <= 0.0051
    far = Pose(X.pos + np.array([1.5, 0.0, 0.0]), X.quat)
    r = cartesian_path(planner.ik, a, far)
    assert not r.success and r.reason.startswith("unreachable: waypoint")
    into = Pose(X.pos + np.array([0.0, -0.2, 0.0]), X.quat)  # through the partition
    r = cartesian_path(planner.ik, a, into, checker=planner.checker)
    assert not r.success and "collision" in r.reason and math.isfinite(r.planning_ms)


def test_trajectory_check_looks_where_the_spline_leaves_the_checked_segments(blocked):
    planner, a, _ = blocked

    class Everywhere:  # a checker that calls every configuration a collision
        calls = 0

        def collision(self, q):
            Everywhere.calls += 1
            return "arm - wall"

    real = planner.checker
    planner.checker = Everywhere()
    try:
        # Collinear waypoints: the spline keeps to the segments, nothing is re-checked.
        line = np.array([a, a + 0.3, a + 0.6])
        assert planner.check_trajectory(planner.timed(line)) is None and Everywhere.calls == 0
        # A right-angle corner: the spline cuts it, and the cut is checked.
        corner = np.array([a, a + np.eye(7)[0] * 0.8, a + np.eye(7)[0] * 0.8 + np.eye(7)[1] * 0.8])
        hit = planner.check_trajectory(planner.timed(corner))
        assert hit is not None and "arm - wall" in hit and Everywhere.calls == 1
    finally:
        planner.checker = real


@pytest.mark.parametrize("kind,size", [("box", (0.025, 0.1, 0.03)), ("box", (0.009, 0.003, 0.016)),
                                       ("cylinder", (0.055, 0.022)), ("cylinder", (0.01, 0.1))])
def test_solid_spheres_read_the_faces_true_and_cover_the_solid_when_asked(kind, size):
    # Collision checks: every point on the solid's faces is within 15 % / 3 mm of the
    # spheres' outside, and nothing of them reaches further; cover: every point inside.
    from autograsp.spatial import solid_spheres

    rng = np.random.default_rng(0)
    half = np.array(size if kind == "box" else (size[0], size[0], size[1]))
    P = rng.uniform(-1, 1, (30000, 3)) * half
    if kind == "cylinder":
        P = P[np.hypot(P[:, 0], P[:, 1]) <= size[0]]
    c, r = solid_spheres(kind, np.array(size))
    thin = float(min(size))
    reach = np.abs(c).max(0) + r
    assert np.all(reach <= half + max(0.15 * thin, 0.003) + 1e-9), reach
    # The middle of each face (a thin 5 x 20 cm palm's broad face) is inside.
    for k in range(3):
        for s in (-1, 1):
            p = np.zeros(3)
            p[k] = s * half[k] * 0.999
            assert np.min(np.linalg.norm(c - p, axis=1)) <= r, (k, s)
    cc, rc = solid_spheres(kind, np.array(size), cover=True)
    d = np.min(np.linalg.norm(P[:, None] - cc[None], axis=2), axis=1)
    assert np.all(d <= rc + 1e-9)
    assert len(c) <= 24 and len(cc) <= 24


def test_a_held_object_rides_on_the_hand_in_the_planners_checks(blocked):
    """Spheres attached with ``holding`` move with the last link (MoveIt's attached
    object): a box hung 15 cm under the hand collides with an obstacle the arm alone
    clears, wherever the arm takes it; ``holding(None)`` drops it."""
    from autograsp.planning.collision import FieldChecker

    planner, a, _ = blocked
    tcp = planner.ik.fk(a).pos
    res, lo = 0.01, np.array([tcp[0] - 0.3, tcp[1] - 0.3, 0.5])
    ax = [lo[k] + res * (np.arange(60) + 0.5) for k in range(3)]
    G = np.stack(np.meshgrid(*ax, indexing="ij"), -1)
    # A slab 12-18 cm under the hand's tcp, 20 cm round it.
    occ = (np.abs(G[..., 2] - (tcp[2] - 0.15)) < 0.03) & (np.linalg.norm(G[..., :2] - tcp[:2], axis=-1) < 0.1)
    sdf = SignedDistanceField.from_occupancy(occ, lo + 0.5 * res, res)

    def hit(q):
        return FieldChecker(planner.world_checker, planner.chain, planner.spheres, sdf).collision(q)

    assert hit(a) is None
    planner.holding(np.array([tcp - [0.0, 0.0, 0.15]]), 0.02, a)
    try:
        assert hit(a) is not None and "robot sphere" in hit(a)
        # Moved with the arm: the same arm 10 cm higher carries it clear of the slab.
        up = planner.ik.solve(Pose.from_pos_mat(tcp + [0.0, 0.0, 0.1], DOWN), a, np.random.default_rng(0))
        assert up.success and hit(up.q) is None
        assert planner.stomp.spheres is planner.spheres
    finally:
        planner.holding(None)
    assert hit(a) is None and len(planner.spheres.radius) == len(planner.stomp.spheres.radius)
