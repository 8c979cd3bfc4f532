"""What planners and people see of a parse: the obstacle field of what was seen (the
table slab, the objects' points, the unexplained ones; the target left out) and a debug
image tinting each estimate on the RGB frame."""

from __future__ import annotations

import numpy as np
from scipy import ndimage
from scipy.spatial import ConvexHull

from autograsp.perception.plane import plane_frame
from autograsp.perception.types import ParseResult


def obstacle_field(result: ParseResult, exclude: tuple[int, ...] = (), resolution: float = 0.02,
                   lo=(-0.3, -0.9, 0.3), hi=(1.2, 0.9, 1.9), table_thickness: float = 0.04,
                   fixed: np.ndarray | None = None):
    """Signed distance field of what the camera saw, for planning: every object's points
    except ``exclude`` (the target, with the unexplained points inside its footprint), the
    other unexplained obstacle points, and the table as a slab under its contour; and
    ``fixed`` points, never excluded (the cell's walls, known exactly). Returns a
    ``planning.sdf.SignedDistanceField``."""
    from autograsp.planning.sdf import SignedDistanceField

    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    shape = np.maximum(2, np.ceil((hi - lo) / resolution).astype(int))
    occ = np.zeros(shape, dtype=bool)
    obstacles = result.obstacles

    if exclude:
        # What lies over an excluded object's footprint is its own: unexplained points (a
        # bottle's neck, a handle, a rim) and estimates centred there (a second fit of it).
        if len(obstacles):
            keep = np.ones(len(obstacles), dtype=bool)
            for k in exclude:
                keep &= ~result.in_footprint(k, obstacles)
            obstacles = obstacles[keep]
        exclude = tuple(exclude) + tuple(i for k in exclude for i in result.own_parts(k) if i not in exclude)
    clouds = [o.points for i, o in enumerate(result.objects) if i not in exclude] + [obstacles]
    if fixed is not None:
        clouds.append(np.asarray(fixed, dtype=float).reshape(-1, 3))
    pts = np.concatenate([c for c in clouds if len(c)]) if any(len(c) for c in clouds) else np.zeros((0, 3))
    if result.plane is not None:
        # The table: a slab below the plane, inside its contour.
        n, d = result.plane.normal, result.plane.offset
        R = plane_frame(n)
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
