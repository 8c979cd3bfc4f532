"""Shape primitives fitted to a cluster of points in the plane frame: a sphere resting
on the plane, an upright cylinder, a box; the estimate built from the best fit, or an
``unknown`` bounding box where no primitive explains the points."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from autograsp.perception.plane import plane_frame
from autograsp.perception.types import ObjectEstimate, Plane, SceneDescription
from autograsp.spatial import Pose


def _circle(xy: np.ndarray) -> tuple[np.ndarray, float]:
    """Circle fit: algebraic (Kasa) start, then Gauss-Newton on the geometric distances
    (the algebraic fit shrinks the radius on a partial arc). Both by their 3x3 normal
    equations written out: the clusters are small and numpy's per-call cost dominates."""
    x, y = xy[:, 0], xy[:, 1]
    n = len(xy)
    sx, sy = x.sum(), y.sum()
    z = x * x + y * y
    A = np.array([[4 * (x @ x), 4 * (x @ y), 2 * sx], [4 * (x @ y), 4 * (y @ y), 2 * sy], [2 * sx, 2 * sy, n]])
    b = np.array([2 * (x @ z), 2 * (y @ z), z.sum()])
    sol, *_ = np.linalg.lstsq(A, b, rcond=None)
    cx, cy = float(sol[0]), float(sol[1])
    r = float(np.sqrt(max(sol[2] + cx * cx + cy * cy, 0.0)))
    for _ in range(6):
        dx, dy = x - cx, y - cy
        dist = np.sqrt(dx * dx + dy * dy) + 1e-12
        ux, uy = dx / dist, dy / dist
        res = dist - r
        sux, suy, uxy = ux.sum(), uy.sum(), ux @ uy
        JTJ = np.array([[ux @ ux + 1e-12, uxy, sux], [uxy, uy @ uy + 1e-12, suy], [sux, suy, n + 1e-12]])
        try:  # J = -[u, 1]: (c, r) += (J^T J)^-1 [sum u res, sum res]
            step = np.linalg.solve(JTJ, np.array([ux @ res, uy @ res, res.sum()]))
        except np.linalg.LinAlgError:
            break
        cx, cy, r = cx + step[0], cy + step[1], r + step[2]
        if np.abs(step).max() < 1e-5:
            break
    return np.array([cx, cy]), abs(float(r))


def _min_area_rect(hull: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """Yaw, centre and full size of the smallest rectangle holding the convex polygon ``hull``."""
    edges = np.diff(np.vstack([hull, hull[:1]]), axis=0)
    a = np.unique(np.mod(np.arctan2(edges[:, 1], edges[:, 0]), np.pi / 2))
    c, s = np.cos(a), np.sin(a)
    # Every candidate orientation at once: hull points in each rotated frame.
    px = hull[:, 0, None] * c + hull[:, 1, None] * s  # (H, A)
    py = -hull[:, 0, None] * s + hull[:, 1, None] * c
    lo = np.stack([px.min(0), py.min(0)], 1)
    hi = np.stack([px.max(0), py.max(0)], 1)
    k = int(np.argmin(np.prod(hi - lo, axis=1)))
    R = np.array([[c[k], s[k]], [-s[k], c[k]]])
    return float(a[k]), R.T @ ((lo[k] + hi[k]) / 2), hi[k] - lo[k]


_HULL_DIRS = np.stack([np.cos(np.arange(128) * np.pi / 64), np.sin(np.arange(128) * np.pi / 64)], axis=1)


def _outline(xy: np.ndarray) -> np.ndarray:
    """Convex outline of 2-D points, counter-clockwise: the extreme point in each of 128
    directions. Those are hull vertices in angular order, so no hull algorithm is needed;
    the polygon lies inside the exact hull by at most r (1 - cos(pi / 128)) (0.01 mm at
    r = 3 cm), and a box's corners, extreme over a range of directions, are all on it.
    Qhull's call overhead alone was a fifth of a shape fit."""
    k = np.argmax(_HULL_DIRS @ xy.T, axis=1)
    k = k[np.r_[True, k[1:] != k[:-1]]]
    if len(k) > 1 and k[0] == k[-1]:
        k = k[:-1]
    return xy[k]


def _percentiles(x: np.ndarray, qs: tuple[float, ...]) -> np.ndarray:
    """``np.percentile(x, qs, axis=0)`` (linear interpolation) by one partial sort; numpy's
    general version costs more than the fits it serves on clusters this small."""
    n = len(x)
    pos = np.asarray(qs, dtype=float) / 100.0 * (n - 1)
    lo = np.floor(pos).astype(np.int64)
    hi = np.minimum(lo + 1, n - 1)
    part = np.partition(x, np.unique(np.concatenate([lo, hi])), axis=0)
    w = (pos - lo).reshape((-1,) + (1,) * (x.ndim - 1))
    return part[lo] + w * (part[hi] - part[lo])


_DIRS8 = np.stack([np.cos(np.arange(8) * np.pi / 8), np.sin(np.arange(8) * np.pi / 8)], 1)  # for a 2-D spread


def _sphere_on_plane(P: np.ndarray, steps: int = 4) -> tuple[np.ndarray, float]:
    """The sphere resting on the plane (centre (x, y, r) in the plane frame) nearest the
    points: the algebraic solution of |p|^2 = 2 x p_x + 2 y p_y + 2 r p_z + k, then
    Gauss-Newton on the geometric distances. A free algebraic fit of the cap a camera
    sees, with its rim lost at grazing angles, grew a 3 cm ball by 4.5 mm and sank its
    centre 5 mm under 2 mm of depth noise."""
    A = np.empty((len(P), 4))
    A[:, :3], A[:, 3] = 2 * P, 1.0
    try:
        sol = np.linalg.solve(A.T @ A, A.T @ np.einsum("ij,ij->i", P, P))
    except np.linalg.LinAlgError:  # coplanar points: no sphere
        return np.full(3, np.nan), float("nan")
    x, y, r = sol[0], sol[1], max(float(sol[2]), 1e-4)
    for _ in range(steps):
        D = P - np.array([x, y, r])
        dist = np.sqrt(np.einsum("ij,ij->i", D, D)) + 1e-12
        res = dist - r
        # d(res)/d(x, y, r): -(D_x, D_y, D_z + dist) / dist.
        J = -np.column_stack([D[:, 0], D[:, 1], D[:, 2] + dist]) / dist[:, None]
        try:
            delta = np.linalg.solve(J.T @ J, -J.T @ res)
        except np.linalg.LinAlgError:
            break
        x, y, r = x + delta[0], y + delta[1], max(r + delta[2], 1e-4)
    return np.array([x, y, r]), float(r)


def fit_shapes(P: np.ndarray, desc: SceneDescription) -> list[tuple[str, float, dict, np.ndarray, float, np.ndarray]]:
    """Fit every allowed shape to points ``P`` in the plane frame (z = height above the
    plane). Returns (shape, rms, params, centre (plane frame), yaw, extents) per shape that
    meets its constraints, best first."""
    out: list[tuple[str, float, dict, np.ndarray, float, np.ndarray]] = []
    h = P[:, 2]
    # The top: the median of the highest layer (a high percentile would carry the noise).
    p99 = float(_percentiles(h, (99.0,))[0])
    hmax = float(_percentiles(h[h > p99 - 0.006], (50.0,))[0])
    specs = {s.kind: s for s in desc.shapes}
    if "sphere" in specs:
        s = specs["sphere"]
        c, r = _sphere_on_plane(P)
        D = P - c
        rms = float(np.sqrt(np.mean((np.sqrt(np.einsum("ij,ij->i", D, D)) - r) ** 2)))
        # Physically plausible: it rests on the plane (its bottom at height 0) and its top
        # is the points' (a flat top fits a wider, lower cap: a 1 cm brick as a 1.5 cm ball).
        if s.min_extent <= 2 * r <= min(s.max_extent, s.max_diameter) and abs(c[2] - r) < 0.2 * r + 0.005 \
                and abs(hmax - 2 * r) < 0.3 * r + 0.002:
            out.append(("sphere", rms, {"radius": r}, c, 0.0, np.full(3, 2 * r)))
    side = (h < hmax - 0.006) & (h > 0.2 * hmax)
    outline = _outline(P[:, :2])
    if "cylinder" in specs and len(P) >= 10:
        s = specs["cylinder"]
        # The side wall's points when the wall is in view, else the footprint's outline.
        c, r = _circle(P[side, :2] if side.sum() >= max(10, 0.2 * len(P)) else outline)
        D = P[:, :2] - c
        radial = np.sqrt(np.einsum("ij,ij->i", D, D))
        # Distance to the nearest surface: the wall, or the top disc for points over it.
        d = np.minimum(np.abs(radial - r), np.where(radial <= r, np.abs(h - hmax), np.inf))
        rms = float(np.sqrt(np.mean(d**2)))
        dims = (2 * r, hmax)
        # The points must span an arc of the circle (a chord of at least r, 60 deg): a flat
        # face fits a circle of any large radius (a box's side seen alone).
        span = float(np.max(np.ptp(outline @ _DIRS8.T, axis=0))) if len(outline) > 1 else 0.0
        if all(s.min_extent <= v <= s.max_extent for v in dims) and np.hypot(2 * r, hmax) <= s.max_diameter \
                and span >= r:
            out.append(("cylinder", rms, {"radius": r, "height": hmax}, np.array([c[0], c[1], hmax / 2]), 0.0,
                        np.array([2 * r, 2 * r, hmax])))
    if "box" in specs:
        s = specs["box"]
        yaw, c2, size = _min_area_rect(outline)
        cy, sy = np.cos(yaw), np.sin(yaw)
        Rb = np.array([[cy, -sy], [sy, cy]])
        local = (P[:, :2] - c2) @ Rb
        # Robust sides: the extreme points carry the depth noise, so take near-extreme quantiles.
        lo_q, hi_q = _percentiles(local, (0.5, 99.5))
        c2 = c2 + Rb @ ((lo_q + hi_q) / 2)
        size = hi_q - lo_q
        local = (P[:, :2] - c2) @ Rb
        half = size / 2
        # Distance to the nearest face: a side, or the top (every point lies in the footprint).
        d = np.minimum(np.min(np.abs(np.abs(local) - half), axis=1), np.abs(h - hmax))
        rms = float(np.sqrt(np.mean(d**2)))
        box = (float(size[0]), float(size[1]), hmax)
        if all(s.min_extent <= v <= s.max_extent for v in box) and np.linalg.norm(box) <= s.max_diameter:
            out.append(("box", rms, {"size": box}, np.array([c2[0], c2[1], hmax / 2]),
                        yaw, np.array(box)))
    order = {k: i for i, k in enumerate(specs)}
    out = [o for o in out if o[1] <= specs[o[0]].max_rms]
    return sorted(out, key=lambda o: (o[1], order[o[0]]))


def voxel_mean(P: np.ndarray, voxel: float) -> np.ndarray:
    """Mean of the points in each occupied voxel."""
    keys = np.floor((P - P.min(0)) / voxel).astype(np.int64)
    dims = keys.max(0) + 1
    flat = (keys[:, 0] * dims[1] + keys[:, 1]) * dims[2] + keys[:, 2]
    _, inv, counts = np.unique(flat, return_inverse=True, return_counts=True)
    out = np.empty((len(counts), 3))
    for k in range(3):
        out[:, k] = np.bincount(inv, P[:, k], len(counts)) / counts
    return out


def refit(obj: ObjectEstimate, points: np.ndarray, pixels: np.ndarray, plane: Plane,
          desc: SceneDescription) -> ObjectEstimate:
    """Fit one object again on denser points (e.g. every pixel of its image region): the
    points within 5 mm of its first estimate's box, above the plane."""
    R = plane_frame(plane.normal)
    n, d = plane.normal, plane.offset
    h = points @ n + d
    local = (points - obj.pose.pos) @ obj.pose.rotation
    inside = np.all(np.abs(local) <= obj.extents / 2 + 0.005, 1) & (h > desc.min_height)
    if inside.sum() < desc.min_points:
        return obj
    P_full = np.column_stack([points[inside] @ R[:, :2], h[inside]])
    voxel = desc.voxel if len(P_full) > 2000 else desc.voxel / 2  # small objects keep more detail
    fits = fit_shapes(voxel_mean(P_full, voxel), desc)
    world, px = points[inside], pixels[inside]
    if not fits:
        return replace(unknown_estimate(P_full, R, n, d, world, px), group=obj.group)
    shape, rms, params, c, yaw, ext = fits[0]
    return estimate(shape, params, c, yaw, ext, R, n, d, world, px, rms, {f[0]: f[1] for f in fits}, obj.group)


def to_world(c: np.ndarray, R: np.ndarray, n: np.ndarray, d: float) -> np.ndarray:
    """Plane-frame point (u, v, height) to the world."""
    return R[:, 0] * c[0] + R[:, 1] * c[1] + n * (c[2] - d)


def estimate(shape, params, c, yaw, ext, R, n, d, world, pixels, rms, fits, group: int = -1) -> ObjectEstimate:
    cy, sy = np.cos(yaw), np.sin(yaw)
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return ObjectEstimate(shape, params, Pose.from_pos_mat(to_world(c, R, n, d), R @ Rz), ext, world, pixels, rms, fits,
                          group)


def unknown_estimate(P, R, n, d, world, pixels) -> ObjectEstimate:
    """No primitive fits: the oriented bounding box (the smallest rectangle round the
    footprint, up to the highest point), which grasps and obstacles can still use; an
    axis-aligned one made a diagonal screwdriver 12 x 17 cm wide."""
    top = float(P[:, 2].max())
    yaw, c2, size = 0.0, (P[:, :2].min(0) + P[:, :2].max(0)) / 2, P[:, :2].max(0) - P[:, :2].min(0)
    if len(P) >= 3 and len(outline := _outline(P[:, :2])) >= 3:  # else collinear: keep the axis-aligned box
        yaw, c2, size = _min_area_rect(outline)
    c = np.array([c2[0], c2[1], top / 2])
    ext = np.array([size[0], size[1], top])
    return estimate("unknown", {}, c, yaw, ext, R, n, d, world, pixels, float("nan"), {})
