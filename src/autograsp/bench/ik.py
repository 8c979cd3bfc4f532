"""``autograsp bench ik``: inverse kinematics on random reachable poses.

Poses are the forward kinematics of ``n`` seeded random configurations within the joint
limits; a solve succeeds within 1e-5 m and 1e-4 rad. Metrics (issue: kinematics):
- ``solve_rate``, ``median_ms``, ``p95_ms``: first-solution mode from the joint centres,
  then up to 50 seeded random restarts (goals >= 0.997, <= 0.4 ms median; TRAC-IK reports
  99.70 % at 0.38 ms on a Panda);
- ``optimal_solve_rate``, ``optimal_median_ms``: eq. 6 with 100 restarts and the cost
  terms on (clearance from the table, joint limits, manipulability), on the first
  ``optimal_n`` poses (goal <= 20 ms); ``optimal_cost_gain``: mean cost of the
  first-solution answers minus that of the optimal ones (positive: eq. 6 finds better);
- ``mink_solve_rate``, ``mink_median_ms``, ``median_vs_mink``: the same poses (the first
  ``mink_n``) solved by mink 1.3 (differential IK with the daqp QP solver, configuration
  limits, iterated to the same tolerance from the same start), as a peer reference.
"""

from __future__ import annotations

import time

import numpy as np

from autograsp.kinematics.ik import IKCosts, IKSolver
from autograsp.spatial import Pose
from autograsp.world.build import build_world
from autograsp.world.scene import RobotSpec, SceneSpec

DEFAULT_N = 10_000
GOALS = {"solve_rate": ">= 0.997", "median_ms": "<= 0.4", "optimal_median_ms": "<= 20"}


def _targets(ik: IKSolver, n: int, seed: int) -> tuple[np.ndarray, list[Pose]]:
    Q = ik.chain.random(np.random.default_rng(seed), n)
    f = ik.chain.fk(Q)
    return Q, [Pose.from_pos_mat(f.p[i], f.R[i]) for i in range(n)]


def _mink(ik: IKSolver, targets: list[Pose], q0: np.ndarray, pos_tol: float, rot_tol: float) -> tuple[list[float], list[bool]]:
    import mink

    model = ik.model
    config = mink.Configuration(model)
    site = model.site(ik.site).name
    task = mink.FrameTask(site, "site", position_cost=1.0, orientation_cost=1.0, lm_damping=1e-6)
    limits = [mink.ConfigurationLimit(model)]
    times, ok = [], []
    q_init = model.qpos0.copy()
    q_init[ik.qadr] = q0
    for X in targets:
        t0 = time.perf_counter()
        config.update(q_init)
        task.set_target(mink.SE3.from_rotation_and_translation(mink.SO3(np.asarray(X.quat)), X.pos))
        success = False
        for _ in range(200):
            err = task.compute_error(config)
            if np.linalg.norm(err[:3]) < pos_tol and np.linalg.norm(err[3:]) < rot_tol:
                success = True
                break
            vel = mink.solve_ik(config, [task], 1.0, "daqp", 1e-6, limits=limits)
            config.integrate_inplace(vel, 1.0)
        times.append(time.perf_counter() - t0)
        ok.append(success)
    return times, ok


def run(n: int = DEFAULT_N, seed: int = 0, workers: int = 1, progress: bool = True,
        optimal_n: int = 100, mink_n: int = 500) -> tuple[dict, dict, list[dict]]:
    from tqdm import tqdm

    world = build_world(SceneSpec(objects=[], bin=None, robot=RobotSpec(head=False), cameras=[]))
    ik = IKSolver(world)
    _, targets = _targets(ik, n, seed)
    rng = np.random.default_rng([seed, 1])
    lo, hi = ik.limits[:, 0], ik.limits[:, 1]
    q0 = 0.5 * (lo + hi)
    times, ok, qs = [], [], []
    reasons: dict[str, int] = {}
    for X in tqdm(targets, desc="ik fast", disable=not progress):
        t0 = time.perf_counter()
        r = ik.solve(X, q0, rng, restarts=50)
        times.append(time.perf_counter() - t0)
        ok.append(r.success)
        qs.append(r.q)
        if not r.success:
            reasons[r.reason.split(":")[0]] = reasons.get(r.reason.split(":")[0], 0) + 1
    times_ms = 1000 * np.array(times)
    m = {"solve_rate": float(np.mean(ok)), "median_ms": float(np.median(times_ms)),
         "p95_ms": float(np.percentile(times_ms, 95)), "mean_ms": float(np.mean(times_ms))}
    k = min(optimal_n, n)
    costs = IKCosts()
    opt_t, opt_ok, gain = [], [], []
    for i in tqdm(range(k), desc="ik optimal", disable=not progress):
        t0 = time.perf_counter()
        r = ik.solve_optimal(targets[i], rng, n=100, costs=costs)
        opt_t.append(time.perf_counter() - t0)
        opt_ok.append(r.success)
        if r.success and ok[i]:
            f = ik.chain.fk(qs[i][None])
            gain.append(float(ik.cost(f, qs[i][None], costs)[0][0]) - r.cost)
    m["optimal_solve_rate"] = float(np.mean(opt_ok))
    m["optimal_median_ms"] = 1000 * float(np.median(opt_t))
    m["optimal_cost_gain"] = float(np.mean(gain)) if gain else float("nan")
    j = min(mink_n, n)
    mt, mok = _mink(ik, targets[:j], q0, 1e-5, 1e-4)
    m["mink_solve_rate"] = float(np.mean(mok))
    m["mink_median_ms"] = 1000 * float(np.median(mt))
    m["median_vs_mink"] = m["median_ms"] / m["mink_median_ms"]
    config = {"poses": n, "tolerance": "1e-5 m, 1e-4 rad", "fast": "LM from joint centres + up to 50 restarts",
              "optimal": f"eq. 6, 100 restarts, first {k} poses, costs {costs.__class__.__name__} defaults",
              "mink": f"mink 1.3 + daqp, first {j} poses, <= 200 iterations", "workers": 1,
              "failures": reasons}
    rows = [{"pose": i, "ms": float(times_ms[i]), "success": bool(ok[i])} for i in range(n)]
    return m, config, rows
