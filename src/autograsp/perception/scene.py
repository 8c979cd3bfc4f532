"""Scene parsing (seed 002 §III.A): from an RGB-D view to the table plane and the objects on
it as shape primitives.

The dominant plane is found by RANSAC inside the working volume; the points above
it and inside its contour are clustered (connected voxels at the pre-cluster distance);
each cluster is fitted with every allowed shape (sphere, upright cylinder, box resting on
the plane) and the best fit that meets the shape's constraints and rests on the plane
wins. Clusters no primitive explains stay as obstacles. A ``SceneDescription`` (YAML, like
the seed's Listing 1) sets the plane, the volume and the shapes with their constraints.

Only sensor data enter: the depth image, the camera's calibrated pose, and the robot's own
joint positions (to drop the points on the robot itself).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np
from scipy import ndimage
from scipy.spatial import ConvexHull, QhullError

from autograsp.config import from_dict
from autograsp.errors import ConfigError
from autograsp.spatial import Pose

SHAPES = ("sphere", "cylinder", "box")


@dataclass(frozen=True)
class ShapeSpec:
    """A shape the parser may fit, with its constraints [m]: ``max_diameter`` bounds the
    bounding-sphere diameter, ``min_extent``/``max_extent`` every dimension."""

    kind: str
    max_diameter: float = 0.4
    min_extent: float = 0.01
    max_extent: float = 0.35
    max_rms: float = 0.004  # largest RMS point-to-surface distance of an accepted fit

    def __post_init__(self) -> None:
        if self.kind not in SHAPES:
            raise ConfigError(f"shapes.kind: got {self.kind!r}; allowed: {', '.join(SHAPES)}")
        if not (0 < self.min_extent < self.max_extent):
            raise ConfigError(f"shapes.{self.kind}: min_extent {self.min_extent} must be > 0 and below "
                              f"max_extent {self.max_extent}")
        if not (self.max_diameter > self.min_extent and self.max_rms > 0):
            raise ConfigError(f"shapes.{self.kind}: max_diameter must exceed min_extent and max_rms be > 0")


@dataclass(frozen=True)
class SceneDescription:
    """What to look for (seed 002 Listing 1).

    Attributes:
        volume_lo, volume_hi: working volume in the world [m]; points outside are ignored.
        plane_distance: RANSAC inlier distance [m]; plane_up: expected plane normal.
        min_height, max_height: the tabletop volume above the plane [m].
        cluster_distance: pre-cluster distance [m]; min_points: smallest cluster.
        voxel: clusters are averaged over voxels of this size before fitting [m] (depth
            noise drops by the square root of the points per voxel).
        plane_samples: points the plane RANSAC draws from.
        shapes: the shapes to fit, in order of preference for ties.
    """

    volume_lo: tuple[float, float, float] = (0.0, -0.9, 0.3)
    volume_hi: tuple[float, float, float] = (1.3, 0.9, 1.7)
    plane_distance: float = 0.006
    plane_up: tuple[float, float, float] = (0.0, 0.0, 1.0)
    plane_max_tilt_deg: float = 20.0
    min_height: float = 0.008
    max_height: float = 0.45
    cluster_distance: float = 0.01
    min_points: int = 20
    voxel: float = 0.005
    plane_samples: int = 4000
    wall_min_points: int = 1500
    wall_min_span: float = 0.25
    flat_slope: float = 0.6  # height-map slope [m/m] under which a cell is part of a top
    min_top_cells: int = 4  # smallest top (in voxel cells) that seeds an object
    noise_points: int = 3  # clusters with fewer points are depth noise, dropped
    noise_height: float = 0.015  # and too-small clusters lower than this [m]
    shapes: list[ShapeSpec] = field(default_factory=lambda: [ShapeSpec("sphere"), ShapeSpec("cylinder"), ShapeSpec("box")])

    def __post_init__(self) -> None:
        if not (len(self.volume_lo) == len(self.volume_hi) == 3
                and np.all(np.isfinite(self.volume_lo)) and np.all(np.isfinite(self.volume_hi))):
            raise ConfigError(f"volume: volume_lo {self.volume_lo} and volume_hi {self.volume_hi} must be 3 finite "
                              "numbers each [m]")
        if any(h <= lo for lo, h in zip(self.volume_lo, self.volume_hi)):
            raise ConfigError(f"volume: volume_lo {self.volume_lo} must be below volume_hi {self.volume_hi} on every axis")
        if not (0 < self.min_height < self.max_height):
            raise ConfigError(f"min_height {self.min_height} must be > 0 and below max_height {self.max_height}")
        for name in ("plane_distance", "cluster_distance", "voxel"):
            if not getattr(self, name) > 0:
                raise ConfigError(f"{name}: got {getattr(self, name)!r}; expected > 0 m")
        if self.min_points < 4:
            raise ConfigError(f"min_points: got {self.min_points}; a shape needs at least 4 points")
        if not 1 <= self.noise_points <= self.min_points:
            raise ConfigError(f"noise_points: got {self.noise_points}; expected 1 to min_points ({self.min_points})")
        if not self.shapes:
            raise ConfigError("shapes: empty; list at least one of sphere, cylinder, box")


def load_description(data: dict | None) -> SceneDescription:
    return from_dict(SceneDescription, data or {})


@dataclass(frozen=True)
class Plane:
    normal: np.ndarray  # unit, pointing up
    offset: float  # normal . x + offset = 0 on the plane
    inliers: int
    hull: np.ndarray  # (K, 2) contour in plane coordinates

    def height(self, p: np.ndarray) -> np.ndarray:
        return p @ self.normal + self.offset


@dataclass
class ObjectEstimate:
    """One object found in the view.

    Attributes:
        shape: "sphere", "cylinder", "box", or "unknown" (no primitive fits: an obstacle).
        params: radius / radius, height / size (x, y, z), in metres.
        pose: ``X_WO`` at the shape's centre (z along the plane normal; x along a box's
            first side).
        extents: full extents along the pose axes [m].
        points: the cluster's points (world) [m]; pixels: their flat indices in the image.
        fit_rms: RMS distance of the points to the fitted surface [m].
        group: the connected cluster the estimate was cut from (parts of one cluster touch:
            two objects side by side, or one object seen as parts, a hammer's head and
            handle); -1 when unknown.
    """

    shape: str
    params: dict
    pose: Pose
    extents: np.ndarray
    points: np.ndarray
    pixels: np.ndarray
    fit_rms: float
    fits: dict = field(default_factory=dict)  # every tried shape's RMS
    group: int = -1


@dataclass
class ParseResult:
    plane: Plane | None
    objects: list[ObjectEstimate]
    obstacles: np.ndarray  # points above the plane no shape explains [m]
    reason: str = ""  # why nothing was found, if so
    timings_ms: dict = field(default_factory=dict)
    rejected: list[str] = field(default_factory=list)  # clusters too small to fit, and why
    views: list = field(default_factory=list)  # the ``clouds.View``s parsed, with their pixel offsets

    @property
    def table_z(self) -> float:
        """Height of the table plane under the origin of x, y [m] (the plane is level to
        within its tilt)."""
        if self.plane is None:
            raise ConfigError(f"table_z: no table plane was found ({self.reason or 'no reason given'})")
        return -self.plane.offset / float(self.plane.normal[2])

    def mask(self, index: int, shape: tuple[int, int] | None = None, view: int = 0) -> np.ndarray:
        """(H, W) mask of object ``index`` in the ``view``-th image (``shape`` is needed
        only for results of ``parse`` called on raw points, which have no views)."""
        pixels = self.objects[index].pixels
        if self.views:
            return self.views[view].mask(pixels)
        if shape is None:
            raise ConfigError("mask: this result has no views; pass the image shape (H, W)")
        m = np.zeros(shape[0] * shape[1], dtype=bool)
        m[pixels[pixels < m.size]] = True
        return m.reshape(shape)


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


def _plane_frame(n: np.ndarray) -> np.ndarray:
    """Rotation whose z is ``n`` (columns x, y, z)."""
    x = np.cross([0.0, 1.0, 0.0], n)
    if np.linalg.norm(x) < 1e-6:
        x = np.cross([1.0, 0.0, 0.0], n)
    x /= np.linalg.norm(x)
    return np.stack([x, np.cross(n, x), n], axis=1)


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
        # Physically plausible: it rests on the plane (its bottom at height 0).
        if s.min_extent <= 2 * r <= min(s.max_extent, s.max_diameter) and abs(c[2] - r) < 0.2 * r + 0.005:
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
    R = _plane_frame(n)
    height = pts @ n + d
    inlier = np.abs(height) < desc.plane_distance
    uv = pts @ R[:, :2]
    try:
        hull = ConvexHull(uv[inlier][:: max(1, inlier.sum() // 5000)])
    except (QhullError, ValueError):
        return ParseResult(None, [], np.zeros((0, 3)), "the plane has no area (too few inliers)")
    eq = hull.equations
    above = (height > desc.min_height) & (height < desc.max_height)
    inside = np.all(uv[above] @ eq[:, :2].T + eq[:, 2] <= 0.0, 1)
    idx = np.flatnonzero(above)[inside]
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
            P = _voxel_mean(P_all[sel], desc.voxel)
            fits = _fits(P_all, sel, desc, cache)
            world = pts[idx[sel]]
            if not fits:
                obstacles.append(world)
                objects.append(replace(_unknown(P, R, n, d, world, pixels[idx[sel]]), group=group))
                continue
            shape, rms, params, c, yaw, ext = fits[0]
            objects.append(_estimate(shape, params, c, yaw, ext, R, n, d, world, pixels[idx[sel]], rms,
                                     {f[0]: f[1] for f in fits}, group))
    t_end = time.perf_counter()
    return ParseResult(plane, objects, np.concatenate(obstacles) if obstacles else np.zeros((0, 3)), "",
                       {"plane": 1000 * (t_plane - t0), "total": 1000 * (t_end - t0)},
                       rejected)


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
        cache[key] = fit_shapes(_voxel_mean(P_all[idx], desc.voxel), desc)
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


def _voxel_mean(P: np.ndarray, voxel: float) -> np.ndarray:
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
    R = _plane_frame(plane.normal)
    n, d = plane.normal, plane.offset
    h = points @ n + d
    local = (points - obj.pose.pos) @ obj.pose.rotation
    inside = np.all(np.abs(local) <= obj.extents / 2 + 0.005, 1) & (h > desc.min_height)
    if inside.sum() < desc.min_points:
        return obj
    P_full = np.column_stack([points[inside] @ R[:, :2], h[inside]])
    voxel = desc.voxel if len(P_full) > 2000 else desc.voxel / 2  # small objects keep more detail
    fits = fit_shapes(_voxel_mean(P_full, voxel), desc)
    world, px = points[inside], pixels[inside]
    if not fits:
        return replace(_unknown(P_full, R, n, d, world, px), group=obj.group)
    shape, rms, params, c, yaw, ext = fits[0]
    return _estimate(shape, params, c, yaw, ext, R, n, d, world, px, rms, {f[0]: f[1] for f in fits}, obj.group)


def _to_world(c: np.ndarray, R: np.ndarray, n: np.ndarray, d: float) -> np.ndarray:
    """Plane-frame point (u, v, height) to the world."""
    return R[:, 0] * c[0] + R[:, 1] * c[1] + n * (c[2] - d)


def _estimate(shape, params, c, yaw, ext, R, n, d, world, pixels, rms, fits, group: int = -1) -> ObjectEstimate:
    cy, sy = np.cos(yaw), np.sin(yaw)
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return ObjectEstimate(shape, params, Pose.from_pos_mat(_to_world(c, R, n, d), R @ Rz), ext, world, pixels, rms, fits,
                          group)


def _unknown(P, R, n, d, world, pixels) -> ObjectEstimate:
    """No primitive fits: the oriented bounding box (the smallest rectangle round the
    footprint, up to the highest point), which grasps and obstacles can still use; an
    axis-aligned one made a diagonal screwdriver 12 x 17 cm wide."""
    top = float(P[:, 2].max())
    yaw, c2, size = 0.0, (P[:, :2].min(0) + P[:, :2].max(0)) / 2, P[:, :2].max(0) - P[:, :2].min(0)
    if len(P) >= 3 and len(outline := _outline(P[:, :2])) >= 3:  # else collinear: keep the axis-aligned box
        yaw, c2, size = _min_area_rect(outline)
    c = np.array([c2[0], c2[1], top / 2])
    ext = np.array([size[0], size[1], top])
    return _estimate("unknown", {}, c, yaw, ext, R, n, d, world, pixels, float("nan"), {})


def obstacle_field(result: ParseResult, exclude: tuple[int, ...] = (), resolution: float = 0.02,
                   lo=(-0.3, -0.9, 0.3), hi=(1.2, 0.9, 1.9), table_thickness: float = 0.04):
    """Signed distance field of what the camera saw, for planning: every object's points
    except ``exclude`` (the target, with the unexplained points inside its footprint), the
    other unexplained obstacle points, and the table as a slab under its contour. Returns
    a ``planning.sdf.SignedDistanceField``."""
    from autograsp.planning.sdf import SignedDistanceField

    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    shape = np.maximum(2, np.ceil((hi - lo) / resolution).astype(int))
    occ = np.zeros(shape, dtype=bool)
    obstacles = result.obstacles

    def inside(P, k):  # points within an excluded object's footprint (1.5 cm wider)
        o = result.objects[k]
        local = (np.atleast_2d(P) - o.pose.pos) @ o.pose.rotation
        return np.all(np.abs(local[:, :2]) <= np.asarray(o.extents[:2]) / 2 + 0.015, axis=1)

    if exclude:
        # What lies inside an excluded object's footprint is its own: unexplained points (a
        # bottle's neck, a handle, a rim) and estimates centred there (a second fit of it).
        if len(obstacles):
            keep = np.ones(len(obstacles), dtype=bool)
            for k in exclude:
                keep &= ~inside(obstacles, k)
            obstacles = obstacles[keep]
        exclude = tuple(exclude) + tuple(i for i, o in enumerate(result.objects) if i not in exclude
                                         and any(inside(o.pose.pos, k)[0] for k in exclude))
    clouds = [o.points for i, o in enumerate(result.objects) if i not in exclude] + [obstacles]
    pts = np.concatenate([c for c in clouds if len(c)]) if any(len(c) for c in clouds) else np.zeros((0, 3))
    if result.plane is not None:
        # The table: a slab below the plane, inside its contour.
        n, d = result.plane.normal, result.plane.offset
        R = _plane_frame(n)
        axes = [lo[k] + resolution * (np.arange(shape[k]) + 0.5) for k in range(3)]
        P = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
        h = P @ n + d
        slab = (h <= 0.5 * resolution) & (h > -table_thickness)
        hull = ConvexHull(result.plane.hull)
        uv = P[slab] @ R[:, :2]
        in_hull = np.all(uv @ hull.equations[:, :2].T + hull.equations[:, 2] <= 0.5 * resolution, 1)
        occ.reshape(-1)[np.flatnonzero(slab)[in_hull]] = True
    if len(pts):
        ijk = np.floor((pts - lo) / resolution).astype(int)
        ok = np.all((ijk >= 0) & (ijk < shape), 1)
        ijk = ijk[ok]
        occ[tuple(ijk.T)] = True
        # A camera sees only the near surface: fill each column under a seen point down to
        # the table (objects rest on it), so the hidden inside counts as occupied.
        col = ijk[:, 0] * shape[1] + ijk[:, 1]
        top = np.zeros(shape[0] * shape[1], dtype=int) - 1
        np.maximum.at(top, col, ijk[:, 2])
        z0 = 0
        if result.plane is not None:
            n, d = result.plane.normal, result.plane.offset
            z0 = int(np.clip(np.floor((-d / n[2] - lo[2]) / resolution), 0, shape[2] - 1))
        for c in np.flatnonzero(top >= 0):
            occ[c // shape[1], c % shape[1], z0: top[c] + 1] = True
    return SignedDistanceField.from_occupancy(occ, lo + 0.5 * resolution, resolution)


def debug_image(rgb: np.ndarray, result: ParseResult, stride: int = 2, view: int = 0) -> np.ndarray:
    """The RGB frame of the ``view``-th image with each estimate's pixels tinted by its
    shape (sphere red, cylinder green, box blue, unknown yellow) and the plane's inliers
    left as they are."""
    colours = {"sphere": (230, 40, 40), "cylinder": (40, 200, 60), "box": (50, 90, 230), "unknown": (240, 220, 40)}
    out = rgb.copy()
    H, W = rgb.shape[:2]
    for i, o in enumerate(result.objects):
        m = result.mask(i, (H, W), view)
        m = ndimage.binary_dilation(m, iterations=max(1, stride // 2))  # strided pixels to a solid mask
        out[m] = (0.35 * out[m] + 0.65 * np.array(colours.get(o.shape, (255, 255, 255)))).astype(np.uint8)
    return out
