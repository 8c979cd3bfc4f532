"""STOMP: stochastic trajectory optimisation (Kalakrishnan et al. 2011; seed 001 §3.5.2).

The trajectory is ``N`` joint-space waypoints between a fixed start and goal, initialised
on the straight line. Each iteration draws ``K`` noisy rollouts from N(0, R^-1), where
R = A^T A is the acceleration metric (so the noise is smooth), scores every waypoint of
every rollout, and moves the trajectory by the probability-weighted noise, smoothed by
M (R^-1 with columns scaled to 1/N): no gradients and no smoothing afterwards. The cost
per waypoint is

    w_obs * sum_s max(0, eps + r_s - d(x_s)) * (1 + |v_s| / v_ref)
  + w_lin * |v_tool| + w_ang * |omega_tool|

with d the signed distance field of the obstacles, x_s and r_s the arm's spheres, v their
workspace speeds; plus the control cost 1/2 theta^T R theta (joint accelerations) and a
jerk term in the trajectory's total cost. A trajectory is *valid* when its obstacle cost is
under ``valid_cost`` (a clearance violation, not any penalty, invalidates it) and a dense
MuJoCo check (1 degree per joint) finds no collision.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from autograsp.errors import ConfigError
from autograsp.planning.collision import CollisionChecker
from autograsp.planning.sdf import ArmSpheres, SignedDistanceField


@dataclass(frozen=True)
class StompConfig:
    waypoints: int = 40  # including start and goal
    rollouts: int = 8
    iterations: int = 100  # per start
    restarts: int = 8  # further starts through a via configuration when one fails
    via_spread: float = 0.8  # [rad] spread of the via candidates about the middle
    noise: float = 2.0  # initial noise [rad], the standard deviation at the middle waypoint
    noise_decay: float = 0.9
    noise_min: float = 0.05  # floor of the decay [rad]
    h: float = 10.0  # sensitivity of the probabilities to cost
    clearance: float = 0.02  # eps [m]
    w_obstacle: float = 1000.0
    w_linear: float = 0.5
    w_angular: float = 0.05
    w_control: float = 1e-3
    valid_cost: float = 1e-6  # penetration [m] under which a trajectory is checked exactly
    exact_check_below: float = 0.03  # ... and, once it stops shrinking, under this
    extra_iterations: int = 3  # keep smoothing this long after the first valid trajectory
    seed: int = 0

    def __post_init__(self) -> None:
        if self.waypoints < 3 or self.rollouts < 2 or self.iterations < 1:
            raise ConfigError(f"STOMP: waypoints >= 3, rollouts >= 2 and iterations >= 1 are needed; "
                              f"got {self.waypoints}, {self.rollouts}, {self.iterations}")


@dataclass
class PlanResult:
    success: bool
    path: np.ndarray  # (W, n) joint waypoints, start to goal
    reason: str  # "" on success
    planning_ms: float
    iterations: int = 0
    cost: float = 0.0
    info: dict = field(default_factory=dict)


def endpoint_failure(planner: str, start: np.ndarray, goal: np.ndarray, limits: np.ndarray,
                     checker: CollisionChecker, t0: float) -> PlanResult | None:
    """The failure for a start or goal outside the joint limits or in collision (a malformed
    one raises ``ConfigError``); None when both are fine."""
    lo, hi = limits[:, 0], limits[:, 1]
    for name, q in (("start", start), ("goal", goal)):
        if q.shape != (len(limits),) or not np.all(np.isfinite(q)):
            raise ConfigError(f"{planner} {name}: got {q.tolist()}; expected {len(limits)} finite joint angles")
        if np.any(q < lo - 1e-9) or np.any(q > hi + 1e-9):
            i = int(np.argmax((q < lo) | (q > hi)))
            return PlanResult(False, np.stack([start, goal]), f"{name} outside joint limits: joint {i + 1} at "
                              f"{q[i]:.3f} rad, range [{lo[i]:.3f}, {hi[i]:.3f}]", 0.0)
        hit = checker.collision(q)
        if hit:
            return PlanResult(False, np.stack([start, goal]), f"{name} in collision: {hit}",
                              1000 * (time.perf_counter() - t0))
    return None


def _smoothness(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """R = A^T A for the second differences of n interior points with fixed ends, its
    inverse's Cholesky factor (to sample) and M (R^-1, columns scaled to max 1/n)."""
    A = np.zeros((n + 2, n))
    for i in range(n + 2):
        for j, c in ((i - 2, 1.0), (i - 1, -2.0), (i, 1.0)):
            if 0 <= j < n:
                A[i, j] = c
    R = A.T @ A
    Rinv = np.linalg.inv(R)
    L = np.linalg.cholesky(Rinv)
    L /= np.sqrt(np.max(np.diag(Rinv)))  # unit standard deviation at the middle waypoint
    M = Rinv / (np.max(Rinv, axis=0, keepdims=True) * n)
    return R, L, M


class Stomp:
    """Args:
        chain: the arm's kinematics; spheres: its sphere model; sdf: the obstacles;
        checker: the exact collision checker for validation; config: ``StompConfig``.
    """

    def __init__(self, chain, spheres: ArmSpheres, sdf: SignedDistanceField, checker: CollisionChecker,
                 config: StompConfig | None = None) -> None:
        self.chain, self.spheres, self.sdf, self.checker = chain, spheres, sdf, checker
        self.config = config or StompConfig()
        self._R, self._L, self._M = _smoothness(self.config.waypoints - 2)
        self.limits = chain.limits

    def _costs(self, full: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per-waypoint state cost (B, W) and penetration (B, W) of trajectories (B, W, n):
        the sum over spheres of how deep each is inside an obstacle (no clearance), which
        decides validity."""
        c = self.config
        B, W, n = full.shape
        f = self.chain.fk(full.reshape(-1, n), frames=True)
        x = self.spheres.centres(f).reshape(B, W, -1, 3)
        d, _ = self.sdf.query(x.reshape(-1, 3), gradient=False)
        pen = np.clip(c.clearance + self.spheres.radius - d.reshape(B, W, -1), 0, None)
        v = np.zeros(x.shape[:3])
        dx = np.diff(x, axis=1)
        v[:, 1:] = np.sqrt(np.einsum("bwsk,bwsk->bws", dx, dx))
        obstacle = np.sum(pen * (1.0 + v / 0.02), axis=2)
        depth = np.sum(np.clip(pen - c.clearance, 0, None), axis=2)
        tip = f.p.reshape(B, W, 3)
        lin = np.zeros((B, W))
        lin[:, 1:] = np.linalg.norm(np.diff(tip, axis=1), axis=2)
        Rt = f.R.reshape(B, W, 3, 3)
        ang = np.zeros((B, W))
        cosang = (np.einsum("bwij,bwij->bw", Rt[:, 1:], Rt[:, :-1]) - 1) / 2
        ang[:, 1:] = np.arccos(np.clip(cosang, -1, 1))
        return c.w_obstacle * obstacle + c.w_linear * lin + c.w_angular * ang, depth

    def plan(self, start: np.ndarray, goal: np.ndarray, timeout: float = 1.0) -> PlanResult:
        t0 = time.perf_counter()
        c = self.config
        start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
        bad = endpoint_failure("STOMP", start, goal, self.limits, self.checker, t0)
        if bad is not None:
            return bad
        W = c.waypoints
        s = np.linspace(0, 1, W)[:, None]
        theta = (1 - s) * start + s * goal  # (W, n), straight line
        rng = np.random.default_rng(c.seed)
        # A straight line that is already free needs no optimisation.
        if self.checker.segment(start, goal) is None:
            return PlanResult(True, theta, "", 1000 * (time.perf_counter() - t0), 0, 0.0, {"straight": True})
        total_it, pen = 0, np.inf
        for attempt in range(1 + c.restarts):
            if attempt > 0:  # through a via configuration near the middle, the least penetrating
                theta = self._via_start(start, goal, rng)
            left = timeout - (time.perf_counter() - t0)
            if left <= 0:
                break
            found, it, pen, total = self._optimize(theta, rng, left)
            total_it += it
            if found is not None:
                return PlanResult(True, found, "", 1000 * (time.perf_counter() - t0), total_it, total,
                                  {"attempts": attempt + 1})
        ms = 1000 * (time.perf_counter() - t0)
        why = "timed out" if ms > 1000 * timeout else "no collision-free trajectory"
        return PlanResult(False, theta, f"{why} after {total_it} iterations from {attempt + 1} starts "
                          f"(penetration {pen:.3g} m)", ms, total_it)

    def _via_start(self, start: np.ndarray, goal: np.ndarray, rng: np.random.Generator, candidates: int = 24) -> np.ndarray:
        c = self.config
        lo, hi = self.limits[:, 0], self.limits[:, 1]
        mid = 0.5 * (start + goal)
        vias = np.clip(mid + rng.normal(0.0, c.via_spread, (candidates, len(mid))), lo, hi)
        W = c.waypoints
        u = np.linspace(0, 1, W)[:, None]
        # Piecewise-linear start -> via -> goal, waypoints spread by joint-space length.
        lines = []
        for v in vias:
            l1, l2 = float(np.linalg.norm(v - start)), float(np.linalg.norm(goal - v))
            k = l1 / max(l1 + l2, 1e-12)
            first = np.clip(u / max(k, 1e-12), 0, 1)
            second = np.clip((u - k) / max(1 - k, 1e-12), 0, 1)
            lines.append(np.where(u <= k, start + first * (v - start), v + second * (goal - v)))
        paths = np.array(lines)
        _, depth = self._costs(paths)
        return paths[int(np.argmin(depth.sum(1)))].copy()

    def _optimize(self, theta: np.ndarray, rng: np.random.Generator, timeout: float):
        """STOMP iterations from ``theta``; (exactly checked trajectory or None, iterations,
        penetration, total cost)."""
        t0 = time.perf_counter()
        c = self.config
        lo, hi = self.limits[:, 0], self.limits[:, 1]
        W = c.waypoints
        noise = c.noise
        valid_at, valid_theta, valid_total = None, None, np.inf
        candidate, cand_total = None, np.inf
        it, total, pen = 0, np.inf, np.inf
        best_pen, stalled = np.inf, 0
        for it in range(1, c.iterations + 1):
            if time.perf_counter() - t0 > timeout:
                break
            eps = noise * np.einsum("ij,kjd->kid", self._L, rng.standard_normal((c.rollouts, W - 2, self.chain.n)))
            roll = np.repeat(theta[None], c.rollouts, axis=0)
            roll[:, 1:-1] = np.clip(roll[:, 1:-1] + eps, lo, hi)
            eps = roll[:, 1:-1] - theta[None, 1:-1]
            S = self._costs(roll)[0][:, 1:-1]
            smin, smax = S.min(0, keepdims=True), S.max(0, keepdims=True)
            P = np.exp(-c.h * (S - smin) / np.maximum(smax - smin, 1e-12))
            P /= P.sum(0, keepdims=True)
            theta[1:-1] = np.clip(theta[1:-1] + self._M @ np.einsum("kw,kwd->wd", P, eps), lo, hi)
            noise = max(noise * c.noise_decay, c.noise_min)
            state, depth = self._costs(theta[None])
            total = float(state.sum()) + 0.5 * c.w_control * float(np.sum(theta[1:-1] * (self._R @ theta[1:-1]))) * W**3
            pen = float(depth.sum())
            if valid_at is None:
                # The sphere model is conservative (a start or goal pose near an obstacle may
                # overlap it by a centimetre), so a shallow penetration that has stopped
                # shrinking goes to the exact check, which decides.
                stalled = stalled + 1 if pen >= best_pen - 1e-4 else 0
                best_pen = min(best_pen, pen)
                shallow = pen <= c.exact_check_below and stalled >= 10
                if pen <= c.valid_cost or shallow:
                    stalled = 0
                    if self.checker.path(theta, chain=self.chain) is None:
                        valid_at, valid_theta, valid_total = it, theta.copy(), total
            elif pen <= c.valid_cost and total < min(valid_total, cand_total):
                candidate, cand_total = theta.copy(), total  # smoother; checked at the end
            if valid_at is not None and it >= valid_at + c.extra_iterations:
                break
        if valid_at is None:
            return None, it, pen, total
        if candidate is not None and self.checker.path(candidate, chain=self.chain) is None:
            valid_theta, valid_total = candidate, cand_total
        return valid_theta, it, pen, valid_total


def path_length(path: np.ndarray) -> float:
    return float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))


def jerk_rms(path: np.ndarray) -> float:
    """RMS third difference of a path resampled to 50 waypoints by arc length [rad/step^3]."""
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])
    if s[-1] <= 0:
        return 0.0
    u = np.linspace(0, s[-1], 50)
    res = np.stack([np.interp(u, s, path[:, j]) for j in range(path.shape[1])], 1)
    return float(np.sqrt(np.mean(np.sum(np.diff(res, 3, axis=0) ** 2, 1))))


