"""Objects lower than the segmentation's ``min_height``: plates, wrenches, rings, nuts a few
millimetres thick, which per-pixel depth noise hides (the head camera's 1.5 mm after frame
averaging leaves a 4 mm plate under 3 sigma off the table).

Averaged over a small image window the noise falls with the window's side, while a flat
object's height does not: the height above the table plane of every pixel of a view,
box-filtered, is compared with a threshold set from the table's own measured noise (the
spread of the plane's inliers, divided by the window's side, times ``SIGMAS``). Connected
image regions above it, away from what the segmentation already found (whose edges blur
into the window) and from the robot, are new clusters unless they touch what was found
(an L's flat leg beside its upright one) or lie over it (a bowl's floor); their points are fitted as any
other cluster (``fitting.refit``) and kept as "unknown" boxes where no shape fits.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from autograsp.perception.clouds import View
from autograsp.perception.fitting import refit
from autograsp.perception.types import ObjectEstimate, ParseResult, SceneDescription

WINDOW = 5  # [px] side of the averaging window
SIGMAS = 6.0  # the threshold, in standard deviations of the averaged table height
MIN_LOW = 0.002  # [m] never lower than this (the table's own unevenness under calibration error)
KEEP_OUT = 4  # [px] around pixels already explained (an object's blurred edge)
MIN_PIXELS = 30  # [px] the smallest region taken for an object
DUPLICATE = 0.015  # [m] a low region centred this close to one found in another view is that one
JOIN_HEIGHT = 0.03  # [m] low parts up to this high that one low region touches are joined
TOUCH = 0.02  # [m] a low region this close to an object found already is a part of it (KEEP_OUT px and a few mm)


def find_low(result: ParseResult, views: list[View], desc: SceneDescription, keep=None) -> list[ObjectEstimate]:
    """Low objects in ``views`` that ``result`` has not found; ``keep(points)`` says which
    points are off the robot."""
    plane = result.plane
    if plane is None:
        return []
    explained = np.concatenate([o.pixels for o in result.objects]) if result.objects else np.zeros(0, np.int64)
    from scipy.spatial import cKDTree

    tree = cKDTree(np.concatenate([o.points[:, :2] for o in result.objects])) if result.objects else None
    alias: dict[int, int] = {}  # objects merged into another: where they went
    gone: set[int] = set()
    owner = np.concatenate([np.full(len(o.points), k) for k, o in enumerate(result.objects)]) if result.objects \
        else np.zeros(0, np.int64)
    out: list[ObjectEstimate] = []
    for view in views:
        H, W = view.shape
        height_map = _heights(view, plane)
        valid = np.isfinite(height_map)
        if valid.sum() < 100:
            continue
        table = valid & (np.abs(np.where(valid, height_map, 1.0)) < desc.plane_distance)
        if table.sum() < 100:
            continue
        # The table's noise, robustly: the inliers' median absolute deviation.
        h_table = height_map[table]
        sigma = 1.4826 * float(np.median(np.abs(h_table - np.median(h_table))))
        threshold = max(MIN_LOW, SIGMAS * sigma / WINDOW)
        filled = np.where(valid, height_map, 0.0)
        cnt = ndimage.uniform_filter(valid.astype(float), WINDOW, mode="constant")
        mean = ndimage.uniform_filter(filled, WINDOW, mode="constant") / np.maximum(cnt, 1e-9)
        low = valid & (cnt > 0.6) & (mean > threshold) & (height_map < desc.min_height + 0.01)
        # Pixels already explained, and tall ones (an object's, the bin's, a wall's, the
        # robot's), with the rims their heights blur into: no low object.
        block = valid & (height_map >= desc.min_height)
        own = explained[view.owns(explained)] - view.offset
        if len(own):
            block.ravel()[own] = True
        low &= ~ndimage.maximum_filter(block, size=2 * KEEP_OUT + 1)
        if keep is not None and low.any():  # and the robot's own low parts (a fingertip)
            idx = np.flatnonzero(low)
            P_low, _ = _back_project(view, idx)
            low.ravel()[idx[~keep(P_low)]] = False
        labels, count = ndimage.label(low)
        if count == 0:
            continue
        sizes = np.bincount(labels.ravel(), minlength=count + 1)
        for k in np.flatnonzero(sizes >= MIN_PIXELS):
            if k == 0:
                continue
            region = np.flatnonzero(labels.ravel() == k)
            P, px = _back_project(view, region)
            c = P.mean(0)
            seed = ObjectEstimate("unknown", {}, _pose_at(c), np.full(3, 0.1), P, px, float("nan"))
            est = refit(seed, P, px, plane, _low_desc(desc, threshold))
            if est.shape == "unknown":  # its top is the points' highest: noise, on a low object
                top = float(np.percentile(P @ plane.normal + plane.offset, 90))
                est.extents = np.array([est.extents[0], est.extents[1], top])
                est.pose = type(est.pose)(est.pose.pos - plane.normal * (est.pose.pos @ plane.normal + plane.offset
                                                                           - top / 2), est.pose.quat)
            est.source = "low"
            if any(np.linalg.norm(e.pose.pos[:2] - est.pose.pos[:2]) < DUPLICATE for e in out):
                continue  # seen in an earlier view already
            if any(_over(o, est) for o in result.objects):
                continue  # the floor of something found already (a bowl's, a channel's)
            if tree is not None:
                d, j = tree.query(P[:, :2], distance_upper_bound=TOUCH)
                near = [int(owner[jj]) for jj in j[d < TOUCH]]
                if near:  # a low part of something found already: an L's flat leg
                    _absorb(result, near[int(np.argmin(d[d < TOUCH]))], near, P, px, plane, alias, gone)
                    continue
            out.append(est)
    if gone:
        result.objects = [o for i, o in enumerate(result.objects) if i not in gone]
    return out


def _heights(view: View, plane) -> np.ndarray:
    """(H, W) height of every pixel's point above the plane [m], NaN where the depth is
    invalid: n . (C + R z ray) + d, one multiply-add per pixel."""
    d = np.asarray(view.depth, dtype=float)
    H, W = d.shape
    K = view.intrinsics
    X = view.X_WC
    m = X.rotation.T @ plane.normal  # the normal in the camera frame
    u = (np.arange(W) - K.cx) / K.fx
    v = (np.arange(H) - K.cy) / K.fy
    ray = m[0] * u[None, :] + m[1] * v[:, None] + m[2]
    ok = np.isfinite(d) & (d > 0) & (d < view.max_depth)
    return np.where(ok, d * ray + float(plane.normal @ X.pos + plane.offset), np.nan)


def _back_project(view: View, flat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World points and global pixel indices of the view's pixels ``flat`` (valid ones)."""
    H, W = view.shape
    v, u = np.divmod(flat, W)
    z = np.asarray(view.depth, dtype=float)[v, u]
    K = view.intrinsics
    pts_C = np.stack([(u - K.cx) * z / K.fx, (v - K.cy) * z / K.fy, z], axis=1)
    return pts_C @ view.X_WC.rotation.T + view.X_WC.pos, view.offset + flat


def _over(o: ObjectEstimate, low: ObjectEstimate, margin: float = 0.01) -> bool:
    """Whether the low region's centre lies over object ``o``'s footprint (``margin`` wider)."""
    local = (low.pose.pos - o.pose.pos) @ o.pose.rotation
    return bool(np.all(np.abs(local[:2]) <= np.asarray(o.extents[:2]) / 2 + margin))


def _absorb(result: ParseResult, nearest: int, near: list[int], P: np.ndarray, px: np.ndarray, plane,
            alias: dict[int, int], gone: set[int]) -> None:
    """Merge a low region into the object it is nearest to; other low parts it touches
    are the same object (a U-channel's two walls, joined by its base) and are merged too;
    tall neighbours stay apart."""
    k = alias.get(nearest, nearest)
    merged = _merged(result.objects[k], P, px, plane)
    for m in sorted({alias.get(i, i) for i in near} - {k}):
        o = result.objects[m]
        if float(o.extents[2]) <= JOIN_HEIGHT and float(result.objects[k].extents[2]) <= JOIN_HEIGHT:
            merged = _merged(merged, o.points, o.pixels, plane)
            gone.add(m)
            for a, b in list(alias.items()):
                if b == m:
                    alias[a] = k
            alias[m] = k
    result.objects[k] = merged


def _merged(o: ObjectEstimate, P: np.ndarray, px: np.ndarray, plane) -> ObjectEstimate:
    """Object ``o`` with a low region's points added: the bounding box of both, as no
    single primitive explains them."""
    from dataclasses import replace

    from autograsp.perception.fitting import unknown_estimate
    from autograsp.perception.plane import plane_frame

    world = np.concatenate([o.points, P])
    pixels = np.concatenate([o.pixels, px])
    R = plane_frame(plane.normal)
    h = world @ plane.normal + plane.offset
    return replace(unknown_estimate(np.column_stack([world @ R[:, :2], h]), R, plane.normal, plane.offset, world,
                                    pixels), group=o.group, source="merged")


def _pose_at(c: np.ndarray):
    from autograsp.spatial import Pose

    return Pose.from_pos_mat(c, np.eye(3))


def _low_desc(desc: SceneDescription, threshold: float) -> SceneDescription:
    """The description a low region is fitted with: points above half the threshold (the
    region's own, without the table round it)."""
    from dataclasses import replace

    return replace(desc, min_height=0.5 * threshold)
