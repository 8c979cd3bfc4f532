"""The table plane (seed 002 §III.A): a seeded RANSAC near the expected up direction,
refined by least squares on a shrinking band; walls standing on the table, found as large
vertical planes."""

from __future__ import annotations

import numpy as np

from autograsp.perception.types import SceneDescription


def find_plane(points: np.ndarray, desc: SceneDescription, rng_seed: int = 0,
               hypotheses: int = 128) -> tuple[np.ndarray, float] | None:
    """RANSAC plane near ``plane_up``: (unit normal pointing up, offset) or None.

    Deterministic (a seeded sample and seeded hypotheses, all scored at once); Open3D's
    ``segment_plane`` runs its iterations on several threads and is not repeatable.
    """
    rng = np.random.default_rng(rng_seed)
    if len(points) > desc.plane_samples:
        points = points[rng.choice(len(points), desc.plane_samples, replace=False)]
    if len(points) < 50:
        return None
    up = np.asarray(desc.plane_up, dtype=float)
    up /= np.linalg.norm(up)
    cos_tilt = np.cos(np.radians(desc.plane_max_tilt_deg))
    tri = points[rng.integers(0, len(points), (hypotheses, 3))]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    norm = np.linalg.norm(n, axis=1)
    ok = norm > 1e-9
    n = n[ok] / norm[ok, None]
    n *= np.where(n @ up < 0, -1.0, 1.0)[:, None]
    d = -np.einsum("ij,ij->i", n, tri[ok, 0])
    near_up = n @ up >= cos_tilt  # only planes the description allows
    if not near_up.any():
        return None
    n, d = n[near_up], d[near_up]
    counts = (np.abs(points @ n.T + d) < desc.plane_distance).sum(0)
    k = int(np.argmax(counts))
    if counts[k] < 50:
        return None
    return n[k], float(d[k])


def find_walls(points: np.ndarray, up: np.ndarray, desc: SceneDescription, rng_seed: int = 1) -> np.ndarray:
    """Mask of the points on large vertical planes (walls, partitions, box sides of a bin)
    standing above the table: at least ``wall_min_points`` inliers spanning
    ``wall_min_span`` metres. Up to two walls."""
    rng = np.random.default_rng(rng_seed)
    on_wall = np.zeros(len(points), dtype=bool)
    for _ in range(2):
        rest = np.flatnonzero(~on_wall)
        if len(rest) < desc.wall_min_points:
            break
        sample = points[rest[rng.choice(len(rest), min(len(rest), 2000), replace=False)]]
        tri = sample[rng.integers(0, len(sample), (64, 3))]
        n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        norm = np.linalg.norm(n, axis=1)
        ok = norm > 1e-9
        n = n[ok] / norm[ok, None]
        vertical = np.abs(n @ up) < np.sin(np.radians(10))
        if not vertical.any():
            break
        n, d = n[vertical], -np.einsum("ij,ij->i", n[vertical], tri[ok][vertical, 0])
        counts = (np.abs(sample @ n.T + d) < desc.plane_distance).sum(0)
        k = int(np.argmax(counts))
        inl = rest[np.abs(points[rest] @ n[k] + d[k]) < desc.plane_distance]
        if len(inl) < desc.wall_min_points:
            break
        span = np.ptp(points[inl] - (points[inl] @ n[k])[:, None] * n[k], axis=0).max()
        if span < desc.wall_min_span:
            break
        on_wall[inl] = True
    return on_wall


def plane_frame(n: np.ndarray) -> np.ndarray:
    """Rotation whose z is ``n`` (columns x, y, z)."""
    x = np.cross([0.0, 1.0, 0.0], n)
    if np.linalg.norm(x) < 1e-6:
        x = np.cross([1.0, 0.0, 0.0], n)
    x /= np.linalg.norm(x)
    return np.stack([x, np.cross(n, x), n], axis=1)


def refine_plane(pts: np.ndarray, n: np.ndarray, d: float, band: float, iterations: int = 5) -> tuple[np.ndarray, float]:
    """Least-squares refinement of RANSAC's plane (from three points), a few times over,
    each time on the points within 2.5 robust standard deviations of the last fit (at
    most ``band``, at least 1.5 mm). RANSAC's most-inliers plane in a 6 mm band leans
    towards what stands a few millimetres above the table (a bin's floor: 0.5 deg with
    2 mm of depth noise, 5 mm of height lost at a 1 cm brick); one fit of its band keeps
    most of that lean."""
    for _ in range(iterations):
        r = pts @ n + d
        Q = pts[np.abs(r) < band]
        if len(Q) < 3:
            break
        centroid = np.ones(len(Q)) @ Q / len(Q)  # matrix products: numpy's axis-0 mean and cov are slower
        _, V = np.linalg.eigh(Q.T @ Q / len(Q) - np.outer(centroid, centroid))
        n = V[:, 0] if V[:, 0] @ n > 0 else -V[:, 0]
        d = float(-n @ centroid)
        res = Q @ n + d
        band = float(np.clip(2.5 * 1.4826 * np.median(np.abs(res)), 0.0015, band))
    return n, d
