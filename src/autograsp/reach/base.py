"""Optimal base placement (seed 002 §IV, Algorithm 1).

Candidate stances are SE(2) poses (x, y, yaw) of the arm's base, e.g. a ring around the
table (the stored semantic information). For each stance and each grasp, the grasping
region is a cube around the grasp position, sized by how precisely the base reaches a
commanded pose; over its voxels the reachability map gives r_i, the number of voxels
reachable with the grasp's approach direction, and the capability map c_i, their average
capability index. The base dexterity is d = sum_i r_i * c_i (eqs. 1-2); the stances are
returned best first.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from autograsp.errors import ConfigError


@dataclass(frozen=True)
class Stance:
    x: float
    y: float
    yaw: float
    dexterity: float = 0.0


def ring(center_xy, radius: float, n: int = 36) -> np.ndarray:
    """``n`` stances on a circle around ``center_xy``, each facing the centre: (n, 3)."""
    if n < 1 or not radius > 0:
        raise ConfigError(f"stance ring: got n={n}, radius={radius}; expected n >= 1 and radius > 0 m")
    a = 2 * np.pi * np.arange(n) / n
    c = np.asarray(center_xy, dtype=float)
    return np.column_stack([c[0] + radius * np.cos(a), c[1] + radius * np.sin(a), np.mod(a + np.pi + np.pi, 2 * np.pi) - np.pi])


def dexterity(reach_map, stances: np.ndarray, base_z: float, positions: np.ndarray, approaches: np.ndarray,
              cube: float = 0.1) -> np.ndarray:
    """Base dexterity (M,) of stances (M, 3) for grasps at world ``positions`` (N, 3) with
    world ``approaches`` (N, 3); ``cube``: side of each grasping region [m]."""
    S = np.atleast_2d(np.asarray(stances, dtype=float))
    P, A = np.atleast_2d(positions), np.atleast_2d(approaches)
    if len(S) == 0:
        raise ConfigError("base placement: the candidate set of stances is empty")
    if len(P) == 0:
        return np.zeros(len(S))
    v = reach_map.voxel
    k = max(1, int(round(cube / v)))
    off = (np.arange(k) - (k - 1) / 2) * v
    region = np.stack(np.meshgrid(off, off, off, indexing="ij"), -1).reshape(-1, 3)  # (K, 3) cube offsets
    c, s = np.cos(S[:, 2]), np.sin(S[:, 2])
    # World -> base frame of each stance (rotation about z by -yaw, then the offset).
    d = P[None, :, :2] - S[:, None, :2]  # (M, N, 2)
    px = c[:, None] * d[..., 0] + s[:, None] * d[..., 1]
    py = -s[:, None] * d[..., 0] + c[:, None] * d[..., 1]
    pz = np.broadcast_to(P[None, :, 2] - base_z, px.shape)
    ax = c[:, None] * A[None, :, 0] + s[:, None] * A[None, :, 1]
    ay = -s[:, None] * A[None, :, 0] + c[:, None] * A[None, :, 1]
    az = np.broadcast_to(A[None, :, 2], ax.shape)
    pB = np.stack([px, py, pz], -1)[:, :, None, :] + region[None, None]  # (M, N, K, 3)
    aB = np.broadcast_to(np.stack([ax, ay, az], -1)[:, :, None, :], pB.shape)
    reach, cap = reach_map.query(pB.reshape(-1, 3), aB.reshape(-1, 3))
    reach = reach.reshape(len(S), len(P), -1)
    cap = cap.reshape(len(S), len(P), -1)
    r = reach.sum(2)  # r_i: reachable voxels of the region with the grasp's approach
    c_avg = cap.mean(2)  # c_i: the region's average capability index
    return (r * c_avg).sum(1)


def best_stances(reach_map, stances: np.ndarray, base_z: float, positions: np.ndarray, approaches: np.ndarray,
                 cube: float = 0.1) -> list[Stance]:
    """Algorithm 1: the stances sorted by base dexterity, best first."""
    d = dexterity(reach_map, stances, base_z, positions, approaches, cube)
    order = np.argsort(-d, kind="stable")
    S = np.atleast_2d(stances)
    return [Stance(float(S[i, 0]), float(S[i, 1]), float(S[i, 2]), float(d[i])) for i in order]


def table_stances(lo_xy, hi_xy, offset: float = 0.1, spacing: float = 0.1) -> np.ndarray:
    """Stances (n, 3) along the edges of a rectangular table (corners ``lo_xy``, ``hi_xy``),
    ``offset`` outside its edge, every ``spacing`` metres, each facing the table
    (perpendicular to its edge): the semantic information a ring stands for around a
    round table."""
    lo, hi = np.asarray(lo_xy, dtype=float), np.asarray(hi_xy, dtype=float)
    if not (np.all(hi > lo) and offset >= 0 and spacing > 0):
        raise ConfigError(f"table stances: got lo {lo.tolist()}, hi {hi.tolist()}, offset {offset}, spacing {spacing}; "
                          "expected hi > lo, offset >= 0, spacing > 0")
    out = []
    for axis, side, yaw in ((0, lo[0] - offset, 0.0), (0, hi[0] + offset, np.pi), (1, lo[1] - offset, np.pi / 2),
                            (1, hi[1] + offset, -np.pi / 2)):
        other = 1 - axis
        n = max(1, int(np.floor((hi[other] - lo[other]) / spacing)) + 1)
        ts = np.linspace(lo[other], hi[other], n + 2)[1:-1]  # not at the corners
        for t in ts:
            xy = [side, t] if axis == 0 else [t, side]
            out.append((xy[0], xy[1], yaw))
    return np.array(out)
