"""Segmentation (seed 002 §III.A): the points above the plane and inside its contour,
walls taken out, pre-clustered on voxels; touching objects of different heights split
by a watershed of the cluster's height map seeded at flat tops, and parts one primitive
explains as well together merged back; each part fitted (``fitting``)."""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np
from scipy import ndimage
from scipy.spatial import ConvexHull, QhullError

from autograsp.errors import ConfigError
from autograsp.perception.fitting import estimate, fit_shapes, unknown_estimate, voxel_mean
from autograsp.perception.plane import find_plane, find_walls, plane_frame, refine_plane
from autograsp.perception.types import ParseResult, Plane, SceneDescription

BEYOND = 0.15  # [m] points over the plane this far outside its contour are kept apart (``ParseResult.beyond``)


def parse(points: np.ndarray, pixels: np.ndarray, desc: SceneDescription | None = None) -> ParseResult:
    """Plane, objects and obstacles from world points (N, 3) with their pixel indices (N,)."""
    desc = desc or SceneDescription()
    t0 = time.perf_counter()
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise ConfigError(f"points: shape {pts.shape}; expected (N, 3)")
    lo, hi = np.asarray(desc.volume_lo), np.asarray(desc.volume_hi)
    # Inside the volume (a NaN fails every comparison); column by column, several times
    # faster than a reduction over the short axis of an (N, 3) array.
    ok = np.ones(len(pts), dtype=bool)
    for k in range(3):
        ok &= (pts[:, k] >= lo[k]) & (pts[:, k] <= hi[k])
    pts, pixels = pts[ok], np.asarray(pixels)[ok]
    if len(pts) < 50:
        return ParseResult(None, [], np.zeros((0, 3)), "no valid depth in the working volume")
    found = find_plane(pts, desc)
    t_plane = time.perf_counter()
    if found is None:
        return ParseResult(None, [], np.zeros((0, 3)), "no plane within "
                           f"{desc.plane_max_tilt_deg:g} deg of {desc.plane_up} in the view")
    n, d = refine_plane(pts, *found, desc.plane_distance)
    R = plane_frame(n)
    height = pts @ n + d
    inlier = np.abs(height) < desc.plane_distance
    uv = pts @ R[:, :2]
    try:
        hull = ConvexHull(uv[inlier][:: max(1, inlier.sum() // 5000)])
    except (QhullError, ValueError):
        return ParseResult(None, [], np.zeros((0, 3)), "the plane has no area (too few inliers)")
    eq = hull.equations
    above = (height > desc.min_height) & (height < desc.max_height)
    out = np.max(uv[above] @ eq[:, :2].T + eq[:, 2], 1)  # how far outside the contour (a lower bound)
    inside = out <= 0.0
    idx = np.flatnonzero(above)[inside]
    beyond = pts[np.flatnonzero(above)[(out > 0.0) & (out <= BEYOND)]]
    plane = Plane(n, d, int(inlier.sum()), hull.points[hull.vertices])
    # Walls standing on the table are obstacles, not objects: take them out before the
    # objects that lean on them are clustered with them.
    walls = find_walls(pts[idx], n, desc)
    wall_points = pts[idx[walls]]
    idx = idx[~walls]
    P_all = np.column_stack([uv[idx], height[idx]])  # plane frame: (u, v, height)
    # Pre-cluster: connected voxels of the pre-cluster size (26-neighbourhood), taller than
    # wide: a side face seen at a grazing angle has its pixel rows centimetres apart in
    # height, and objects here stand side by side, not above one another.
    res = np.array([desc.cluster_distance, desc.cluster_distance, 3 * desc.cluster_distance])
    keys = np.floor((P_all - P_all.min(0)) / res).astype(np.int64) if len(P_all) else np.zeros((0, 3), np.int64)
    objects, obstacles, rejected = [], [wall_points] if len(wall_points) else [], []
    if len(keys):
        grid = np.zeros(keys.max(0) + 1, dtype=bool)
        grid[tuple(keys.T)] = True
        labels, count = ndimage.label(grid, structure=np.ones((3, 3, 3)))
        lab = labels[tuple(keys.T)]
        segments: list = []
        cache: dict = {}
        for k in range(1, count + 1):
            sel = np.flatnonzero(lab == k)
            if len(sel) < desc.noise_points or (len(sel) < desc.min_points and P_all[sel, 2].max() < desc.noise_height):
                continue  # depth noise off the table (far from the camera it passes min_height)
            if len(sel) < desc.min_points:
                c = P_all[sel].mean(0)
                rejected.append(f"cluster of {len(sel)} points at height {100 * c[2]:.1f} cm: below min_points "
                                f"{desc.min_points}, too small to fit (kept as obstacle)")
                obstacles.append(pts[idx[sel]])
                continue
            parts = [sel[part] for part in split_touching(P_all[sel], desc) if len(part) >= 4]
            merged = [m for m in _merge_parts(P_all, parts, desc, cache) if len(m) >= desc.min_points]
            if not merged:
                # The split left nothing big enough to fit (a far, sparsely seen object cut
                # into crumbs by its noisy height map): the cluster is one object.
                parts = merged = [sel]
            rest = np.setdiff1d(sel, np.concatenate(merged))
            if len(rest):
                obstacles.append(pts[idx[rest]])
            segments += [(m, k) for m in merged]
        for sel, group in segments:
            P = voxel_mean(P_all[sel], desc.voxel)
            fits = _fits(P_all, sel, desc, cache)
            world = pts[idx[sel]]
            if not fits:
                obstacles.append(world)
                objects.append(replace(unknown_estimate(P, R, n, d, world, pixels[idx[sel]]), group=group))
                continue
            shape, rms, params, c, yaw, ext = fits[0]
            objects.append(estimate(shape, params, c, yaw, ext, R, n, d, world, pixels[idx[sel]], rms,
                                     {f[0]: f[1] for f in fits}, group))
    t_end = time.perf_counter()
    return ParseResult(plane, objects, np.concatenate(obstacles) if obstacles else np.zeros((0, 3)), "",
                       {"plane": 1000 * (t_plane - t0), "total": 1000 * (t_end - t0)},
                       rejected, beyond=beyond)


def split_touching(P: np.ndarray, desc: SceneDescription) -> list[np.ndarray]:
    """Split a cluster of touching objects at the foot of their tops.

    On a height map of the cluster (plane frame, cell = ``voxel``), the flat regions (the
    tops of boxes, cylinders, books, the crown of a ball) are the markers, and a
    marker-based watershed of the height gradient assigns the slopes between them. Objects
    of different heights that touch come apart; two of the same height remain one.
    Returns index arrays into ``P``.
    """
    cell = desc.voxel
    ij = np.floor((P[:, :2] - P[:, :2].min(0)) / cell).astype(np.int64)
    shape = tuple(ij.max(0) + 1)
    if min(shape) < 3:
        return [np.arange(len(P))]
    hmap = np.full(shape, -1.0)
    np.maximum.at(hmap, (ij[:, 0], ij[:, 1]), P[:, 2])
    filled = hmap >= 0
    # Fill holes of the map for the filters, then smooth the sensor noise.
    hm = np.where(filled, hmap, 0.0)
    hm = ndimage.median_filter(hm, size=3)
    gy, gx = np.gradient(hm, cell)
    grad = np.hypot(gx, gy)
    flat = filled & (grad < desc.flat_slope)
    flat = ndimage.binary_opening(flat, structure=np.ones((2, 2)))
    markers, nm = ndimage.label(flat)
    if nm <= 1:
        return [np.arange(len(P))]
    sizes = ndimage.sum_labels(np.ones(shape), markers, index=np.arange(1, nm + 1))
    # Markers too small to be an object's top are dropped (noise plateaus on slopes).
    small = np.flatnonzero(sizes < desc.min_top_cells) + 1
    markers[np.isin(markers, small)] = 0
    keep = np.unique(markers[markers > 0])
    if len(keep) <= 1:
        return [np.arange(len(P))]
    markers = (np.searchsorted(keep, markers) + 1) * (markers > 0)
    markers = markers.astype(np.int16)
    markers[~filled] = -1  # empty cells are background: no flood crosses a gap
    cost = np.clip(grad / max(grad.max(), 1e-9) * 65535, 0, 65535).astype(np.uint16)
    seg = ndimage.watershed_ift(cost, markers)
    # Cells the background takes (steep rims far from any top, e.g. a wall's face) belong
    # to no part; the caller keeps their points as obstacles.
    lab = seg[ij[:, 0], ij[:, 1]]
    return [np.flatnonzero(lab == k) for k in range(1, len(keep) + 1) if np.any(lab == k)]


def _fits(P_all: np.ndarray, idx: np.ndarray, desc: SceneDescription, cache: dict) -> list:
    """``fit_shapes`` of a set of points, memoised (merging tries the same sets again)."""
    key = (len(idx), int(idx.sum()), int(idx[0]))
    if key not in cache:
        cache[key] = fit_shapes(voxel_mean(P_all[idx], desc.voxel), desc)
    return cache[key]


def _merge_parts(P_all: np.ndarray, parts: list[np.ndarray], desc: SceneDescription, cache: dict) -> list[np.ndarray]:
    """Undo over-splitting: two touching parts become one when one primitive explains their
    union about as well as the better part alone (a ball split at a noisy plateau), and
    stay apart when it does not (a box beside a book). "About as well": within 25 % of
    the part's RMS, or within half the shape's accepted RMS (a far object's few points cut
    into plateaus by the noise fit each part to a fraction of a millimetre)."""
    floor = {s.kind: 0.5 * s.max_rms for s in desc.shapes}

    def best(idx):
        f = _fits(P_all, idx, desc, cache)
        return f[0][1] if f else np.inf

    parts = list(parts)
    changed = True
    while changed and len(parts) > 1:
        changed = False
        scores = [best(p) for p in parts]
        for a in range(len(parts)):
            for b in range(a + 1, len(parts)):
                pa, pb = P_all[parts[a], :2], P_all[parts[b], :2]
                gap = np.max(np.maximum(pa.min(0) - pb.max(0), pb.min(0) - pa.max(0)))
                if gap > 2 * desc.cluster_distance:
                    continue
                union = np.concatenate([parts[a], parts[b]])
                small = min(len(parts[a]), len(parts[b])) < desc.min_points
                # A part standing within another's footprint is the same object (a bottle's
                # neck, the inside of a mug): objects here rest on the plane side by side.
                inner, outer = (pa, pb) if len(pa) < len(pb) else (pb, pa)
                within = _inside_share(inner, outer) > 0.8
                f = [] if within else _fits(P_all, union, desc, cache)  # the union's fit only where it decides
                good = bool(f) and f[0][1] <= max(1.25 * min(scores[a], scores[b]), floor[f[0][0]])
                if within or (f and small) or good:
                    parts[a] = union
                    del parts[b]
                    changed = True
                    break
            if changed:
                break
    return parts


def _inside_share(inner: np.ndarray, outer: np.ndarray, margin: float = 0.003) -> float:
    """Share of the 2-D points ``inner`` inside the convex hull of ``outer`` (grown by ``margin``)."""
    try:
        eq = ConvexHull(outer).equations
    except (QhullError, ValueError):
        return 0.0
    return float(np.mean(np.all(inner @ eq[:, :2].T + eq[:, 2] <= margin, 1)))
