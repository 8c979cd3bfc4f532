"""``autograsp bench grasps``: grasp generation, reachability maps and base placement.

Metrics (issue: grasps and reachability; what is built so far):
- ``parametric_ms_per_200``: median time per 200 generated grasps over sphere, cylinder and
  box primitives of seeded sizes (goal <= 2 ms; seed 002: 10 ms);
- ``reach_queries_per_ms``: batched map queries (goal >= 10,000; seed 002: 2,000);
- ``reach_map_agreement``: share of ``n`` random hand poses (position in the arm's
  workspace box, random approach) where the map's verdict matches an IK check with the
  roll about the approach free (goal >= 0.97);
- ``base_placement_ms``: median of Algorithm 1 for 10 grasps x 36 stances (goal <= 10);
- ``candidates_reachable_fraction``: parametric
  grasps on objects placed at random on the table, from the fixed base (report).
Not measured yet: ``antipodal_ms_per_200`` and ``base_placement_success`` (the antipodal
sampler and the repositioning behaviour are not built).
"""

from __future__ import annotations

import time

import numpy as np

from autograsp.grasping.parametric import HandSpec, ParametricPlanner
from autograsp.kinematics.ik import IKSolver
from autograsp.reach.base import dexterity, ring
from autograsp.reach.maps import load_or_build
from autograsp.spatial import Pose
from autograsp.world.build import build_world
from autograsp.world.scene import RobotSpec, SceneSpec

DEFAULT_N = 1000
GOALS = {"parametric_ms_per_200": "<= 2", "reach_queries_per_ms": ">= 10000", "reach_map_agreement": ">= 0.97",
         "base_placement_ms": "<= 10"}


def run(n: int = DEFAULT_N, seed: int = 0, workers: int = 1, progress: bool = True) -> tuple[dict, dict, list[dict]]:
    from tqdm import tqdm

    rng = np.random.default_rng(seed)
    world = build_world(SceneSpec(objects=[], bin=None, robot=RobotSpec(hand="parallel", head=False), cameras=[]))
    ik = IKSolver(world)
    rmap = load_or_build(ik.chain, progress=progress)
    X_WB = Pose.from_pos_mat(ik.chain.base_p, ik.chain.base_R)
    planner = ParametricPlanner(HandSpec.for_world(world))
    m: dict = {}
    # Grasp generation.
    per200, reach_frac, counts = [], [], []
    for _ in range(50):
        for shape, params in (("sphere", {"radius": rng.uniform(0.02, 0.035)}),
                              ("cylinder", {"radius": rng.uniform(0.02, 0.035), "height": rng.uniform(0.06, 0.2)}),
                              ("box", {"size": tuple(rng.uniform(0.03, 0.07, 2)) + (rng.uniform(0.04, 0.2),)})):
            X = Pose(np.array([rng.uniform(0.3, 0.6), rng.uniform(-0.3, 0.3), 0.8]), (1.0, 0.0, 0.0, 0.0))
            t0 = time.perf_counter()
            g = planner.plan(shape, params, X)
            dt = time.perf_counter() - t0
            if g:
                per200.append(1000 * dt * 200 / len(g))
                counts.append(len(g))
                r, _ = rmap.query_world(X_WB, np.array([x.X_WG.pos for x in g]), np.array([x.approach for x in g]))
                reach_frac.append(float(r.mean()))
    m["parametric_ms_per_200"] = float(np.median(per200))
    m["grasps_per_primitive_median"] = float(np.median(counts))
    m["candidates_reachable_fraction"] = float(np.mean(reach_frac))
    # Map queries.
    P = rng.uniform(-1.0, 1.0, (200_000, 3))
    A = rng.normal(size=(200_000, 3))
    A /= np.linalg.norm(A, axis=1)[:, None]
    t0 = time.perf_counter()
    rmap.query(P, A)
    m["reach_queries_per_ms"] = 200_000 / (1000 * (time.perf_counter() - t0))
    # Map verdict against IK.
    agree, rows = 0, []
    for i in tqdm(range(n), desc="map vs IK", disable=not progress):
        p = rng.uniform([-0.3, -0.9, -0.4], [0.95, 0.9, 1.1])
        a = rng.normal(size=3)
        a /= np.linalg.norm(a)
        verdict = bool(rmap.query(p[None], a[None])[0][0])
        x = np.cross([0.0, 0.0, 1.0], a) if abs(a[2]) < 0.99 else np.array([1.0, 0.0, 0.0])
        x /= np.linalg.norm(x)
        X_W = X_WB @ Pose.from_pos_mat(p, np.stack([x, np.cross(a, x), a], 1))
        solved = ik.solve(X_W, rng=rng, restarts=30, free="rz", pos_tol=1e-3, rot_tol=1e-2).success
        agree += verdict == solved
        rows.append({"pose": i, "map": verdict, "ik": bool(solved)})
    m["reach_map_agreement"] = agree / n
    m["map_says_reachable_ik_fails"] = float(np.mean([r["map"] and not r["ik"] for r in rows]))
    m["map_says_unreachable_ik_solves"] = float(np.mean([r["ik"] and not r["map"] for r in rows]))
    # Algorithm 1.
    G = rng.uniform([0.3, -0.2, 0.8], [0.6, 0.2, 0.9], (10, 3))
    D = np.tile([0.0, 0.0, -1.0], (10, 1))
    S = ring((0.45, 0.0), 0.6, 36)
    ts = []
    for _ in range(30):
        t0 = time.perf_counter()
        dexterity(rmap, S, float(ik.chain.base_p[2]), G, D)
        ts.append(time.perf_counter() - t0)
    m["base_placement_ms"] = 1000 * float(np.median(ts))
    config = {"map": f"{rmap.voxel} m voxels x {len(rmap.dirs)} directions, {rmap.samples} forward samples",
              "ik_check": "fast IK, 30 restarts, roll about the approach free, 1 mm / 0.01 rad",
              "poses": n, "workers": 1,
              "not_measured": "antipodal_ms_per_200, base_placement_success, candidates_collision_free_fraction"}
    return m, config, rows
