"""Kinematics: the NumPy chain against MuJoCo, fast and optimal IK, partial poses, bad input."""

import mujoco
import numpy as np
import pytest

from autograsp.errors import ConfigError
from autograsp.kinematics.ik import IKCosts, IKSolver
from autograsp.spatial import Pose, rotation_error
from autograsp.world.build import build_world
from autograsp.world.scene import RobotSpec, SceneSpec


@pytest.fixture(scope="module")
def ik():
    return IKSolver(build_world(SceneSpec(objects=[], bin=None, robot=RobotSpec(head=False), cameras=[])))


def _poses(ik, n, seed=0):
    Q = ik.chain.random(np.random.default_rng(seed), n)
    f = ik.chain.fk(Q)
    return Q, [Pose.from_pos_mat(f.p[i], f.R[i]) for i in range(n)]


def test_chain_matches_mujoco_kinematics_and_jacobian(ik):
    m, d = ik.model, mujoco.MjData(ik.model)
    Q = ik.chain.random(np.random.default_rng(1), 20)
    f = ik.chain.fk(Q)
    J = f.jacobian()
    jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    for k, q in enumerate(Q):
        d.qpos[ik.qadr] = q
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        np.testing.assert_allclose(f.p[k], d.site_xpos[ik.site], atol=1e-12)
        np.testing.assert_allclose(f.R[k], d.site_xmat[ik.site].reshape(3, 3), atol=1e-12)
        mujoco.mj_jacSite(m, d, jp, jr, ik.site)
        np.testing.assert_allclose(J[k], np.vstack([jp[:, ik.dadr], jr[:, ik.dadr]]), atol=1e-12)


def test_fast_ik_reaches_poses_from_forward_kinematics(ik):
    _, targets = _poses(ik, 30)
    rng = np.random.default_rng(2)
    solved = 0
    for X in targets:
        r = ik.solve(X, rng=rng, restarts=50)
        if r.success:
            solved += 1
            got = ik.fk(r.q)
            assert np.linalg.norm(got.pos - X.pos) < 1e-5
            assert np.linalg.norm(rotation_error(X.rotation, got.rotation)) < 1e-4
            assert np.all(r.q >= ik.limits[:, 0]) and np.all(r.q <= ik.limits[:, 1])
    assert solved >= 29


def test_restarts_are_seeded_and_reproducible(ik):
    _, targets = _poses(ik, 5, seed=3)
    a = [ik.solve(X, rng=np.random.default_rng(7)).q for X in targets]
    b = [ik.solve(X, rng=np.random.default_rng(7)).q for X in targets]
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)


def test_free_rotation_about_the_axis_is_left_free(ik):
    _, (X,) = _poses(ik, 1, seed=4)
    # Turn the target about its own z: with rz free, position and z axis still match.
    spin = np.array([[np.cos(1.0), -np.sin(1.0), 0], [np.sin(1.0), np.cos(1.0), 0], [0, 0, 1]])
    target = Pose.from_pos_mat(X.pos, X.rotation @ spin)
    r = ik.solve(target, rng=np.random.default_rng(0), free="rz")
    assert r.success, r.reason
    got = ik.fk(r.q)
    assert np.linalg.norm(got.pos - target.pos) < 1e-5
    assert np.degrees(np.arccos(np.clip(got.rotation[:, 2] @ target.rotation[:, 2], -1, 1))) < 0.01
    # Position only: any orientation.
    r = ik.solve(Pose(X.pos, (1.0, 0, 0, 0)), rng=np.random.default_rng(0), free="rx ry rz")
    assert r.success and np.linalg.norm(ik.fk(r.q).pos - X.pos) < 1e-5


def _check_gradient(ik, q, costs, atol):
    _, g = ik.cost(ik.chain.fk(q), q, costs)
    h = 1e-6
    for i in range(7):
        dq = np.zeros(7)
        dq[i] = h
        cp, _ = ik.cost(ik.chain.fk(q + dq), q + dq, costs)
        cm, _ = ik.cost(ik.chain.fk(q - dq), q - dq, costs)
        np.testing.assert_allclose(g[:, i], (cp - cm) / (2 * h), atol=atol)


def test_manipulability_gradient_matches_finite_differences(ik):
    q = ik.chain.random(np.random.default_rng(5), 3)
    _check_gradient(ik, q, IKCosts(clearance=0.0, joint_limits=0.0, manipulability=1.0), 1e-6)


def test_clearance_and_sight_gradients_match_finite_differences(ik):
    q = ik.chain.random(np.random.default_rng(6), 4)
    costs = IKCosts(clearance=1.0, clearance_m=0.6, joint_limits=0.0, manipulability=0.0,
                    line_of_sight=1.0, camera=(0.1, 0.0, 1.85), sight_radius_m=0.3)
    _check_gradient(ik, q, costs, 1e-5)


def test_optimal_ik_meets_the_task_and_costs_less_than_first_solutions(ik):
    _, targets = _poses(ik, 6, seed=8)
    costs = IKCosts()
    c_fast, c_opt = [], []
    for X in targets:
        fast = ik.solve(X, rng=np.random.default_rng(0))
        opt = ik.solve_optimal(X, np.random.default_rng(1), n=100, costs=costs)
        assert opt.success, opt.reason
        assert opt.position_error < 1e-5 and opt.rotation_error < 1e-4
        c_fast.append(ik.cost(ik.chain.fk(fast.q[None]), fast.q[None], costs)[0][0])
        c_opt.append(opt.cost)
    assert np.mean(c_opt) < np.mean(c_fast)


def test_pick_and_place_are_solved_jointly_and_close(ik):
    _, (a, b) = _poses(ik, 2, seed=9)
    pa, pb = ik.solve_pair(a, b, np.random.default_rng(0), n=60, distance_weight=1.0)
    assert pa.success and pb.success
    # The joint pick is no farther from its place than the independently cheapest pair.
    ia = ik.solve_optimal(a, np.random.default_rng(0), n=60)
    ib = ik.solve_optimal(b, np.random.default_rng(0), n=60)
    assert np.linalg.norm(pa.q - pb.q) <= np.linalg.norm(ia.q - ib.q) + 1e-9


def test_unreachable_pose_is_an_explained_failure(ik):
    far = Pose(np.array([3.0, 0.0, 1.0]), (1.0, 0, 0, 0))
    r = ik.solve(far, rng=np.random.default_rng(0), restarts=3)
    assert not r.success and r.reason.startswith("unreachable") and "mm" in r.reason
    r = ik.solve_optimal(far, np.random.default_rng(0), n=10)
    assert not r.success and r.reason.startswith("unreachable")


def test_bad_targets_and_options_are_named(ik):
    with pytest.raises(ConfigError, match="unit quaternion"):
        ik.solve(Pose(np.zeros(3), np.array([1.0, 1.0, 0.0, 0.0])))
    with pytest.raises(ConfigError, match="finite"):
        ik.solve(Pose(np.array([np.nan, 0.0, 0.0]), (1.0, 0, 0, 0)))
    with pytest.raises(ConfigError, match="unknown direction"):
        ik.solve(Pose(np.zeros(3), (1.0, 0, 0, 0)), free="yaw")
    with pytest.raises(ConfigError, match="1e-9 m"):
        ik.solve(Pose(np.zeros(3), (1.0, 0, 0, 0)), pos_tol=0.0)
    with pytest.raises(ConfigError, match="initial guess"):
        ik.solve(Pose(np.zeros(3), (1.0, 0, 0, 0)), q0=np.zeros(3))
    with pytest.raises(ConfigError, match="preferred configuration"):
        IKCosts(posture=1.0)


def test_many_restarts_reach_the_folded_poses_by_the_base():
    # The pick's second pass: 20 cm in front of a Panda's base, 6 cm over the table, the
    # tool straight down, every yaw has a solution with 40 random restarts (the first
    # pass's 6 miss most of them: the folded solutions lie far from the ready pose).
    ik = IKSolver(build_world(SceneSpec(objects=[], bin=None, robot=RobotSpec(hand="three_finger", head=False), cameras=[])))
    rng = np.random.default_rng(0)
    ready = ik.ready_q()
    for yaw in np.radians(np.arange(0, 360, 30)):
        c, s = np.cos(yaw), np.sin(yaw)
        X = Pose.from_pos_mat(np.array([0.188, -0.09, 0.81]), np.array([[c, s, 0], [s, -c, 0], [0, 0, -1.0]]))
        r = ik.solve(X, ready, rng, restarts=40)
        assert r.success, (np.degrees(yaw), r.reason)
        np.testing.assert_allclose(ik.fk(r.q).pos, X.pos, atol=1e-4)


def test_a_grasp_whose_lift_passes_through_the_furniture_is_not_executable():
    from autograsp.grasping.feasibility import CHECKS, first_executable
    from autograsp.grasping.parametric import Grasp

    ik = IKSolver(build_world(SceneSpec(objects=[], bin=None, robot=RobotSpec(hand="parallel", head=False), cameras=[])))
    X = Pose.from_pos_mat(np.array([0.5, 0.0, 0.8]), np.array([[1.0, 0, 0], [0, -1.0, 0], [0, 0, -1.0]]))
    g = Grasp(X_OG=X, X_WG=X, approach=np.array([0.0, 0.0, -1.0]), width=0.03, hand="parallel", pregrasp_offset=0.05)

    class Furniture:  # something 8 cm over the grasp: clear of the pre-grasp (5 cm), across the lift (15 cm)
        def __init__(self, above):
            self.above = above

        def in_collision(self, q, hand=True):
            z = ik.fk(q).pos[2]
            return z > X.pos[2] + self.above

    blocked = Furniture(0.08)
    found, lost = first_executable([g], ik, blocked, lambda _g: None, np.random.default_rng(0), 0.15, 5)
    assert found is None and lost[CHECKS[4]] == 1, lost
    found, lost = first_executable([g], ik, Furniture(1.0), lambda _g: None, np.random.default_rng(0), 0.15, 5)
    assert found is not None and found.grasp is g and not any(lost.values())
