"""RRT-Connect through OMPL's Python bindings, with OMPL's shortcutting and smoothing: the
sampling baseline and a fallback for STOMP."""

from __future__ import annotations

import hashlib
import itertools
import math
import time

import numpy as np

from autograsp.planning.collision import CollisionChecker
from autograsp.planning.stomp import PlanResult, endpoint_failure


def _reseed(seed: int) -> None:
    """Seed OMPL's generator of the seeds its samplers take (one per process). Seeded anew
    for each query, a query's path depends on the query alone, not on how many queries the
    process planned before (seeded once, a clearing scene's outcome changed with the scenes
    run before it in the same process). OMPL reports re-seeding as an error, and does it."""
    from ompl import util as ou

    ou.setLogLevel(ou.LOG_NONE)
    try:
        ou.RNG.setSeed(seed)
    finally:
        ou.setLogLevel(ou.LOG_WARN)


def query_seed(seed: int, start: np.ndarray, goal: np.ndarray) -> int:
    """A seed (1 .. 2^31 - 1, OMPL takes no 0) from ``seed`` and the query's two ends."""
    h = hashlib.blake2b(np.ascontiguousarray(np.round(np.concatenate([start, goal]), 9)).tobytes(),
                        digest_size=4, key=int(seed).to_bytes(8, "little", signed=True))
    return int.from_bytes(h.digest(), "little") % (2**31 - 1) + 1


class RRTConnect:
    """Args:
        checker: the collision checker (states and, at ``resolution`` rad, motions).
        limits: (n, 2) joint limits.
        resolution: joint-space step [rad] of OMPL's motion checks (default 1 degree); the
            returned path is then checked densely (1 degree per joint, 1 cm of link motion)
            and planned again while time is left if that check fails.
        seed: the seed each query's sampling is seeded from, with the query's ends
            (``query_seed``); None: OMPL's own, as it runs on.
    """

    def __init__(self, checker: CollisionChecker, limits: np.ndarray, resolution: float = math.radians(1.0),
                 seed: int | None = 0, chain=None) -> None:
        from ompl import base as ob
        from ompl import util as ou

        ou.setLogLevel(ou.LOG_WARN)
        self.seed = seed
        self.checker, self.limits, self.chain = checker, np.asarray(limits, dtype=float), chain
        n = len(self.limits)
        self.n = n
        self.space = ob.RealVectorStateSpace(n)
        b = ob.RealVectorBounds(n)
        for i, (lo, hi) in enumerate(self.limits):
            b.setLow(i, float(lo))
            b.setHigh(i, float(hi))
        self.space.setBounds(b)
        # OMPL's resolution is a fraction of the space's extent (its longest diagonal).
        self.resolution = resolution / self.space.getMaximumExtent()

    def _valid(self, state) -> bool:
        q = np.fromiter((state[i] for i in range(self.n)), float, self.n)
        return not self.checker.in_collision(q)

    def plan(self, start: np.ndarray, goal: np.ndarray, timeout: float = 1.0, simplify: float = 0.03) -> PlanResult:
        """Plan, then shortcut and smooth the path until that gains nothing (``simplify`` > 0;
        OMPL's ``simplifyMax``: a time budget, as ``simplifySolution`` takes, would make the
        path depend on the machine's load)."""
        from ompl import geometric as og

        t0 = time.perf_counter()
        start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
        bad = endpoint_failure("RRT", start, goal, self.limits, self.checker, t0)
        if bad is not None:
            return bad
        reason = ""
        for k in itertools.count():
            left = timeout - (time.perf_counter() - t0)
            if left <= 0:
                break
            path = self._solve(og, start, goal, left, simplify, k)
            if path is None:
                reason = f"no path found in {timeout:.1f} s"
                break
            hit = self.checker.path(path, chain=self.chain)
            if hit is None:
                return PlanResult(True, path, "", 1000 * (time.perf_counter() - t0), 0, 0.0)
            reason = f"returned path failed the dense check ({hit})"
        return PlanResult(False, np.stack([start, goal]), reason or f"timed out after {timeout:.1f} s",
                          1000 * (time.perf_counter() - t0))

    def _solve(self, og, start: np.ndarray, goal: np.ndarray, timeout: float, simplify: float,
               k: int = 0) -> np.ndarray | None:
        if self.seed is not None:
            _reseed(query_seed(self.seed + 7919 * k, start, goal))  # (the k-th try at the query)
        ss = og.SimpleSetup(self.space)
        ss.setStateValidityChecker(self._valid)
        ss.getSpaceInformation().setStateValidityCheckingResolution(self.resolution)
        s, g = self.space.allocState(), self.space.allocState()
        for i in range(self.n):
            s[i], g[i] = float(start[i]), float(goal[i])
        ss.setStartAndGoalStates(s, g)
        ss.setPlanner(og.RRTConnect(ss.getSpaceInformation()))
        solved = ss.solve(float(timeout))
        if not solved or not ss.haveExactSolutionPath():
            return None
        p = ss.getSolutionPath()
        if simplify > 0:  # to the end, not for a time: the same seed gives the same path on any machine load
            ss.getPathSimplifier().simplifyMax(p)
        return np.array([[p.getState(k)[i] for i in range(self.n)] for k in range(p.getStateCount())])
