"""``autograsp bench plan``: STOMP and RRT-Connect on seeded tabletop problems.

Each problem is a table with fixed obstacles (1-3 boxes, a shelf over the table, or a
partition wall across it; the kind cycles with the problem index) and a start and goal
configuration: top-down hand poses on either side of the obstacles, solved by IK, both
collision-free. Metrics (issue: kinematics and planning):
- ``stomp_success``, ``stomp_median_ms``, ``rrt_success``, ``rrt_median_ms`` (goals:
  success >= 0.99, median <= 100 ms each; 5 s timeout each, MoveIt's default);
- ``path_length_ratio_stomp_vs_rrt`` (median over problems both solved; joint-space
  length), ``jerk_rms_stomp``, ``jerk_rms_rrt`` (RMS third difference of the path
  resampled to 50 points by arc length);
- ``collisions_in_returned_paths``: returned paths that a dense check (1 degree per
  joint, 1 cm of link motion) finds in collision; must be 0;
- ``straight_line_blocked``: share of problems whose straight joint-space line collides
  (how many really need a planner).
"""

from __future__ import annotations

import numpy as np

from autograsp.planning.planner import MotionPlanner
from autograsp.planning.stomp import jerk_rms, path_length
from autograsp.spatial import Pose
from autograsp.world.build import build_world
from autograsp.world.scene import ObstacleSpec, RobotSpec, SceneSpec

DEFAULT_N = 200
GOALS = {"stomp_success": ">= 0.99", "stomp_median_ms": "<= 100", "rrt_success": ">= 0.99", "rrt_median_ms": "<= 100",
         "collisions_in_returned_paths": "<= 0"}
KINDS = ("boxes", "shelf", "wall")


def problem_scene(kind: str, rng: np.random.Generator) -> SceneSpec:
    top = 0.75
    obstacles = []
    if kind == "boxes":
        for i in range(int(rng.integers(1, 4))):
            sx, sy, sz = rng.uniform(0.05, 0.15), rng.uniform(0.04, 0.12), rng.uniform(0.1, 0.35)
            obstacles.append(ObstacleSpec(f"box{i}", (sx, sy, sz), (rng.uniform(0.35, 0.6), rng.uniform(-0.08, 0.08), top + sz / 2),
                                          float(rng.uniform(-0.5, 0.5))))
    elif kind == "shelf":
        h = rng.uniform(0.45, 0.55)
        x = rng.uniform(0.5, 0.6)
        obstacles += [ObstacleSpec("board", (0.3, 0.8, 0.02), (x, 0.0, top + h)),
                      ObstacleSpec("post_a", (0.3, 0.02, h), (x, 0.39, top + h / 2)),
                      ObstacleSpec("post_b", (0.3, 0.02, h), (x, -0.39, top + h / 2))]
    else:
        h = rng.uniform(0.2, 0.35)
        obstacles.append(ObstacleSpec("partition", (0.5, 0.02, h), (0.45, rng.uniform(-0.03, 0.03), top + h / 2)))
    return SceneSpec(objects=[], bin=None, robot=RobotSpec(head=False), cameras=[], obstacles=obstacles, seed=0)


DOWN = np.array([[1.0, 0, 0], [0, -1.0, 0], [0, 0, -1.0]])


def _endpoints(planner: MotionPlanner, rng: np.random.Generator, kind: str) -> tuple[np.ndarray, np.ndarray] | None:
    """Start and goal hand poses on either side (y < 0, y > 0), solved and collision-free."""
    qs = []
    for side in (-1.0, 1.0):
        for _ in range(100):
            z = 0.75 + (rng.uniform(0.12, 0.22) if kind == "shelf" else rng.uniform(0.1, 0.3))
            p = np.array([rng.uniform(0.35, 0.6), side * rng.uniform(0.15, 0.3), z])
            yaw = rng.uniform(-np.pi / 2, np.pi / 2)
            Rz = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]])
            r = planner.ik.solve(Pose.from_pos_mat(p, Rz @ DOWN), rng=rng, restarts=20)
            if r.success and planner.checker.collision(r.q) is None:
                qs.append(r.q)
                break
        else:
            return None
    return qs[0], qs[1]


def run(n: int = DEFAULT_N, seed: int = 0, workers: int = 1, progress: bool = True,
        timeout: float = 5.0) -> tuple[dict, dict, list[dict]]:
    from tqdm import tqdm

    rows = []
    for i in tqdm(range(n), desc="plan", disable=not progress):
        rng = np.random.default_rng([seed, i])
        kind = KINDS[i % len(KINDS)]
        scene = problem_scene(kind, rng)
        planner = MotionPlanner(build_world(scene))
        ends = _endpoints(planner, rng, kind)
        if ends is None:
            rows.append({"problem": i, "kind": kind, "skipped": "no collision-free start/goal"})
            continue
        start, goal = ends
        row = {"problem": i, "kind": kind, "straight_free": planner.checker.segment(start, goal) is None}
        for name in ("stomp", "rrt"):
            r = planner.plan(start, goal, method=name, timeout=timeout)
            row[f"{name}_success"] = r.success
            row[f"{name}_ms"] = r.planning_ms
            row[f"{name}_reason"] = r.reason
            if r.success:
                row[f"{name}_length"] = path_length(r.path)
                row[f"{name}_jerk"] = jerk_rms(r.path)
                row[f"{name}_collides"] = planner.checker.path(r.path, chain=planner.chain) is not None
        rows.append(row)
    done = [r for r in rows if "skipped" not in r]
    m: dict = {}
    for name in ("stomp", "rrt"):
        m[f"{name}_success"] = float(np.mean([r[f"{name}_success"] for r in done]))
        m[f"{name}_median_ms"] = float(np.median([r[f"{name}_ms"] for r in done]))
        m[f"{name}_p95_ms"] = float(np.percentile([r[f"{name}_ms"] for r in done], 95))
    both = [r for r in done if r["stomp_success"] and r["rrt_success"]]
    m["path_length_ratio_stomp_vs_rrt"] = float(np.median([r["stomp_length"] / r["rrt_length"] for r in both])) if both else float("nan")
    m["jerk_rms_stomp"] = float(np.mean([r["stomp_jerk"] for r in both])) if both else float("nan")
    m["jerk_rms_rrt"] = float(np.mean([r["rrt_jerk"] for r in both])) if both else float("nan")
    m["collisions_in_returned_paths"] = float(sum(r.get("stomp_collides", False) + r.get("rrt_collides", False) for r in done))
    m["straight_line_blocked"] = float(np.mean([not r["straight_free"] for r in done]))
    m["problems_skipped"] = float(len(rows) - len(done))
    config = {"problems": n, "kinds": list(KINDS), "timeout_s": timeout, "stomp": "40 waypoints, 8 rollouts, 100 iterations per start, up to 9 starts",
              "rrt": "OMPL 2.0.1 RRTConnect, 1 degree motion checks, 30 ms simplification, dense re-check", "workers": 1,
              "dense_check": "1 degree per joint, 1 cm of link motion"}
    return m, config, rows
