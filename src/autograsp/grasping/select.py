"""Grasp selection (seed 002 §III.C): filter candidates by reachability and collision,
score them by ``w_cap * capability + w_dist * closeness to the current hand pose``
(default 0.7 / 0.3), and order them with a named strategy.

A strategy is any object with ``order(grasps, scores, rng) -> indices``; ``random`` and
``highest_score`` are built in, and ``STRATEGIES`` is where others register.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Protocol

import numpy as np

from autograsp.errors import ConfigError
from autograsp.spatial import Pose


class Strategy(Protocol):
    def order(self, grasps: list, scores: np.ndarray, rng: np.random.Generator) -> np.ndarray: ...


class HighestScore:
    def order(self, grasps, scores, rng):
        return np.argsort(-scores, kind="stable")


class RandomOrder:
    def order(self, grasps, scores, rng):
        return rng.permutation(len(grasps))


STRATEGIES: dict[str, Strategy] = {"highest_score": HighestScore(), "random": RandomOrder()}


@dataclass(frozen=True)
class Selection:
    grasps: list  # reachable, collision-free, ordered by the strategy, scores set
    candidates: int
    reachable: int
    collision_free: int
    reason: str = ""  # why none is left, if so


def select(grasps: list, reach_map, X_WB: Pose, current: Pose, strategy: str = "highest_score",
           w_cap: float = 0.7, w_dist: float = 0.3, hand=None, sdf=None, margin: float = 0.003,
           rng: np.random.Generator | None = None) -> Selection:
    """Reachable (map, base at ``X_WB``) and, with ``hand`` and ``sdf``, collision-free
    grasps, scored and ordered."""
    if strategy not in STRATEGIES:
        raise ConfigError(f"grasp strategy: got {strategy!r}; known: {', '.join(STRATEGIES)}")
    if w_cap < 0 or w_dist < 0 or w_cap + w_dist == 0:
        raise ConfigError(f"grasp score weights: got {w_cap}, {w_dist}; expected >= 0, not both 0")
    n = len(grasps)
    if n == 0:
        return Selection([], 0, 0, 0, "no grasp candidates")
    P = np.array([g.X_WG.pos for g in grasps])
    A = np.array([g.approach for g in grasps])
    reach, cap = reach_map.query_world(X_WB, P, A)
    free = np.ones(n, dtype=bool)
    if hand is not None and sdf is not None:
        from autograsp.grasping.collision import collision_free

        ok = {id(g) for g in collision_free(grasps, hand, sdf, margin)}
        free = np.array([id(g) in ok for g in grasps])
    keep = np.flatnonzero(reach & free)
    if len(keep) == 0:
        why = "no reachable grasp" if not reach.any() else "every reachable grasp collides"
        return Selection([], n, int(reach.sum()), int(free.sum()), why)
    dist = np.linalg.norm(P[keep] - current.pos, axis=1)
    close = 1.0 - dist / max(float(dist.max()), 1e-9)
    scores = (w_cap * cap[keep] + w_dist * close) / (w_cap + w_dist)
    kept = [grasps[i] for i in keep]
    order = STRATEGIES[strategy].order(kept, scores, rng or np.random.default_rng(0))
    out = [replace(kept[i], score=float(scores[i])) for i in order]
    return Selection(out, n, int(reach.sum()), int(free.sum()))
