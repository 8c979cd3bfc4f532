"""Reachability and capability maps: queries, files, the arm hash."""

import numpy as np
import pytest

from autograsp.kinematics.ik import IKSolver
from autograsp.reach.maps import MapError, ReachMap, arm_hash, build
from autograsp.world.build import build_world
from autograsp.world.scene import RobotSpec, SceneSpec


@pytest.fixture(scope="module")
def small_map():
    ik = IKSolver(build_world(SceneSpec(objects=[], bin=None, robot=RobotSpec(head=False), cameras=[])))
    return ik, build(ik.chain, voxel=0.1, n_dirs=16, samples=100_000, batch=50_000)


# One 64-bit word per voxel, or the general path; a built map's grid (a cube a whole number
# of voxels from the base), or one moved off it.
@pytest.mark.parametrize("dirs,shift", [(16, 0.0), (80, 0.0), (16, 0.013)])
def test_queries_agree_with_a_slow_lookup(small_map, dirs, shift):
    ik, m = small_map
    if dirs != len(m.dirs):
        m = build(ik.chain, voxel=0.15, n_dirs=dirs, samples=60_000, batch=30_000)
    if shift:
        m = ReachMap(m.origin + [shift, -2 * shift, 0.5 * shift], m.voxel, m.hits, m.dirs, m.arm, m.samples, m.wrist)
        assert not m._grid.cube
    rng = np.random.default_rng(0)
    P = np.concatenate([rng.uniform(-1.0, 1.0, (300, 3)), rng.uniform(-0.5, 0.5, (700, 3))])
    A = rng.normal(size=(1000, 3))
    A /= np.linalg.norm(A, axis=1)[:, None]
    reach, cap = m.query(P, A)
    n = np.array(m.hits.shape[:3])

    def hit(ijk, bins):
        return bool(np.all(ijk >= 0) and np.all(ijk < n) and all(m.hits[tuple(ijk)][bins]))

    def reachable(p, a):
        # The wrist voxel's hits in each of the 3 bins nearest to the approach, and those
        # of the neighbour across each face nearest to the wrist point.
        f = (p - m.wrist * a - m.origin) / m.voxel
        ijk = np.floor(f).astype(int)
        near = np.argsort([-(a @ v) for v in m.dirs])[: m.NEAREST]
        side = np.where(f - ijk >= 0.5, 1, -1)
        return hit(ijk, near) and all(hit(ijk + side[k] * np.eye(3, dtype=int)[k], near) for k in range(3))

    # The hand's tool point lies on the flange axis: its distance from the wrist point.
    assert m.wrist == pytest.approx(np.linalg.norm(ik.chain.p_tip)) and m.wrist > 0.2
    for i, (p, a, r, c) in enumerate(zip(P, A, reach, cap)):
        assert r == reachable(p, a)
        if i % 4:
            continue  # the capability (every direction) of a quarter of them
        ijk = np.floor((p - m.origin) / m.voxel).astype(int)
        if np.any(ijk < 0) or np.any(ijk >= n):
            assert c == 0.0
            continue
        centre = m.origin + (ijk + 0.5) * m.voxel
        assert c == pytest.approx(np.mean([reachable(centre, u) for u in m.dirs]))
    assert reach.any() and not reach.all()


def test_direction_bins_match_the_exact_nearest_direction(small_map):
    _, m = small_map
    rng = np.random.default_rng(1)
    A = rng.normal(size=(200_000, 3))
    A[:1000] = np.round(A[:1000])  # on the octahedral map's edges and corners, and axis-aligned
    A = A[np.linalg.norm(A, axis=1) > 0]
    A = A / np.linalg.norm(A, axis=1)[:, None] * rng.uniform(0.5, 2.0, (len(A), 1))  # any length
    exact = np.argmax(A @ m.dirs.T, axis=1)
    np.testing.assert_array_equal(m.direction_bins(A), exact)
    t = m._table  # the table alone answers most queries
    assert t._lut_ambiguous[t._cells(A)].mean() < 0.1


def test_sampled_poses_are_reachable_in_the_map(small_map):
    ik, m = small_map
    # Poses the arm really reaches (forward kinematics) fall in reachable cells far more
    # often than random poses do, once the map is dense enough.
    Q = ik.chain.random(np.random.default_rng(5), 2000)
    base = ik.chain.base_p
    f = ik.chain.fk(Q)
    P, A = (f.p - base) @ ik.chain.base_R, f.R[:, :, 2] @ ik.chain.base_R
    dense = build(ik.chain, voxel=0.1, n_dirs=16, samples=800_000, batch=50_000)
    reach, _ = dense.query(P, A)
    rng = np.random.default_rng(6)
    U = rng.normal(size=(2000, 3))
    random, _ = dense.query(rng.uniform(-1.0, 1.0, (2000, 3)), U / np.linalg.norm(U, axis=1)[:, None])
    assert reach.mean() > 0.85 and reach.mean() > 4 * random.mean()
    # The rule asks for a pose's three nearest direction bins in four voxels: a sparse map
    # has holes that the denser one fills (the default map takes 64 million samples).
    sparse, _ = m.query(P, A)
    assert reach.mean() > sparse.mean() + 0.2


def test_file_round_trip_and_a_changed_arm_is_refused(small_map, tmp_path):
    ik, m = small_map
    path = m.save(tmp_path / "map.npz")
    again = ReachMap.load(path, arm_hash(ik.chain))
    np.testing.assert_array_equal(again.hits, m.hits)
    with pytest.raises(MapError, match="built for arm"):
        ReachMap.load(path, "0" * 16)
    (tmp_path / "bad.npz").write_bytes(b"not a map")
    with pytest.raises(MapError, match="cannot read"):
        ReachMap.load(tmp_path / "bad.npz")
    # Moving a joint limit changes the hash.
    ik.chain.limits[0, 1] -= 0.1
    try:
        assert arm_hash(ik.chain) != m.arm
    finally:
        ik.chain.limits[0, 1] += 0.1


def test_algorithm_1_picks_the_obviously_best_stance(small_map):
    from autograsp.errors import ConfigError
    from autograsp.reach.base import best_stances, ring

    ik, m = small_map
    z = float(ik.chain.base_p[2])
    target = np.array([[2.0, 1.0, z + 0.1]])
    down = np.array([[0.0, 0.0, -1.0]])
    stances = np.array([[2.9, 1.0, np.pi],     # 0.9 m away: the edge of the workspace
                        [4.0, 1.0, np.pi],     # 2 m away: out of reach
                        [2.5, 1.0, np.pi]])    # 0.5 m away, facing it
    best = best_stances(m, stances, z, target, down)
    assert (best[0].x, best[0].yaw) == (2.5, np.pi) and best[0].dexterity > best[1].dexterity
    assert best[-1].dexterity == 0.0 and best[-1].x == 4.0
    # A ring around the target faces it from every side.
    r = ring((2.0, 1.0), 0.5, 8)
    assert np.allclose(np.hypot(r[:, 0] - 2.0, r[:, 1] - 1.0), 0.5)
    heading = np.stack([np.cos(r[:, 2]), np.sin(r[:, 2])], 1)
    assert np.allclose(np.sum(heading * (np.array([2.0, 1.0]) - r[:, :2]), 1), 0.5)
    with pytest.raises(ConfigError, match="empty"):
        best_stances(m, np.zeros((0, 3)), z, target, down)
