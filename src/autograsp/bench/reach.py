"""``autograsp bench reach [--robot FILE]``: an arm's reachability map, built fresh.

Metrics:
- ``build_s``: forward-sampling the map (64 million configurations, 5 cm voxels x 64
  approach directions, as ``autograsp reach build``); it is then cached, so the planners
  that use it find it (report);
- ``wrist_voxels_hit``: share of the map's wrist voxels hit by some sample (report);
- ``reach_map_agreement``: share of ``n`` random tool poses (position in a box the arm's
  reach wide round its base, approach at random) where the map's verdict matches IK with
  the roll about the approach free (goal >= 0.97);
- ``table_agreement``: the same over the table, 5 cm apart and 8 cm over its top, the tool
  straight down (the pick's poses) (goal >= 0.95);
- ``table_reach_map`` / ``table_reach_ik``: the share of those table points the map and IK
  each call reachable (report);
- ``poses_ik_reachable``: the share of the random poses IK reaches (the base rate: most
  are out of reach, and the map agrees on those easily); ``map_recall`` and
  ``table_map_recall``: the share of IK's reachable poses the map calls reachable.
"""

from __future__ import annotations

import time

import numpy as np

from autograsp.spatial import Pose

DEFAULT_N = 500
SAMPLES = 64_000_000  # as ``reach build``'s default (``reach.maps.DEFAULT_SAMPLES``)
GOALS = {"reach_map_agreement": ">= 0.97", "table_agreement": ">= 0.95"}


def agreement(rmap, ik, X_WB: Pose, P_B: np.ndarray, A_B: np.ndarray, rng: np.random.Generator,
              progress: bool = False, desc: str = "map vs IK") -> list[dict]:
    """Per base-frame tool pose (positions ``P_B``, approaches ``A_B``): the map's verdict
    and IK's (30 restarts, the roll about the approach free, 1 mm / 0.01 rad)."""
    from tqdm import tqdm

    rows = []
    verdicts = rmap.query(P_B, A_B)[0]
    for i in tqdm(range(len(P_B)), desc=desc, disable=not progress):
        a = A_B[i]
        x = np.cross([0.0, 0.0, 1.0], a) if abs(a[2]) < 0.99 else np.array([1.0, 0.0, 0.0])
        x /= np.linalg.norm(x)
        X_W = X_WB @ Pose.from_pos_mat(P_B[i], np.stack([x, np.cross(a, x), a], 1))
        solved = ik.solve(X_W, rng=rng, restarts=30, free="rz", pos_tol=1e-3, rot_tol=1e-2).success
        rows.append({"pose": i, "map": bool(verdicts[i]), "ik": bool(solved)})
    return rows


def _recall(rows: list[dict]) -> float | None:
    hit = [x["map"] for x in rows if x["ik"]]
    return float(np.mean(hit)) if hit else None


def run(n: int = DEFAULT_N, seed: int = 0, workers: int = 1, progress: bool = True,
        robot: str | None = None) -> tuple[dict, dict, list[dict]]:
    from dataclasses import replace

    from autograsp.bench.pick import bench_robot, robot_settings
    from autograsp.kinematics.ik import IKSolver
    from autograsp.reach.maps import build, cache_path
    from autograsp.world.build import build_world
    from autograsp.world.scene import SceneSpec

    spec = bench_robot("parallel", robot)
    world = build_world(SceneSpec(objects=[], bin=None, robot=replace(spec, head=False), cameras=[]))
    ik = IKSolver(world)
    chain = ik.chain
    t0 = time.perf_counter()
    rmap = build(chain, samples=SAMPLES, progress=progress)
    build_s = time.perf_counter() - t0
    rmap.save(cache_path(chain, rmap.voxel, len(rmap.dirs), SAMPLES))
    X_WB = Pose.from_pos_mat(chain.base_p, chain.base_R)
    rng = np.random.default_rng(seed)
    r = sum(np.linalg.norm(p) for p in chain.p_fix) + np.linalg.norm(chain.p_tip)
    P = rng.uniform([-r, -r, -0.5 * r], [r, r, r], (n, 3))
    A = rng.normal(size=(n, 3))
    A /= np.linalg.norm(A, axis=1)[:, None]
    rows = agreement(rmap, ik, X_WB, P, A, rng, progress)
    t = world.scene.table
    xs = np.arange(t.center[0] - t.size[0] / 2 + 0.03, t.center[0] + t.size[0] / 2 - 0.03 + 1e-9, 0.05)
    ys = np.arange(t.center[1] - t.size[1] / 2 + 0.03, t.center[1] + t.size[1] / 2 - 0.03 + 1e-9, 0.05)
    T_W = np.array([[x, y, t.top_z + 0.08] for x in xs for y in ys])
    R = X_WB.rotation
    T_B = (T_W - X_WB.pos) @ R
    D_B = np.tile([0.0, 0.0, -1.0], (len(T_B), 1)) @ R
    table = agreement(rmap, ik, X_WB, T_B, D_B, rng, progress, desc="table: map vs IK")
    m = {
        "build_s": build_s,
        "wrist_voxels_hit": float(rmap.hits.any(axis=3).mean()),
        "reach_map_agreement": float(np.mean([x["map"] == x["ik"] for x in rows])),
        # The base rate: most random poses round an arm are out of its reach, and the map
        # agrees on those easily; its recall is the share of IK's reachable poses it
        # calls reachable.
        "poses_ik_reachable": float(np.mean([x["ik"] for x in rows])),
        "map_recall": _recall(rows),
        "map_says_reachable_ik_fails": float(np.mean([x["map"] and not x["ik"] for x in rows])),
        "map_says_unreachable_ik_solves": float(np.mean([x["ik"] and not x["map"] for x in rows])),
        "table_agreement": float(np.mean([x["map"] == x["ik"] for x in table])),
        "table_reach_map": float(np.mean([x["map"] for x in table])),
        "table_reach_ik": float(np.mean([x["ik"] for x in table])),
        "table_map_recall": _recall(table),
    }
    config = {**robot_settings(spec, robot), "map": f"{rmap.voxel} m voxels x {len(rmap.dirs)} directions, "
              f"{rmap.samples} forward samples", "workspace_box_m": [[-r, -r, -0.5 * r], [r, r, r]],
              "table_points": len(table), "ik_check": "fast IK, 30 restarts, roll about the approach free, 1 mm / 0.01 rad"}
    return m, config, rows + [{"table_point": i, **x} for i, x in enumerate(table)]
