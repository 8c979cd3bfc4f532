"""Objects lower than the segmentation's ``min_height``: plates, wrenches, rings, nuts a few
millimetres thick, which per-pixel depth noise hides (the head camera's 1.5 mm after frame
averaging leaves a 4 mm plate under 3 sigma off the table).

Averaged over a small image window the noise falls with the window's side, while a flat
object's height does not. Every pixel's height above the table plane (straight from the
depth image), averaged in 2 x 2 blocks and box-filtered over 3 x 3 blocks, is compared
with a threshold set from the table's own measured noise (the spread of the plane's
inliers, over the 6 px window's side, times ``SIGMAS``). Connected regions above it, away
from what the segmentation found and from anything tall (whose edges blur into the
window) and off the robot, are new clusters, unless they lie over an object found (a
bowl's floor) or touch one (an L's flat leg beside its upright one: merged into it, with
the other low parts the region touches, a U-channel's two walls). Their points are
fitted as any other cluster (``fitting.refit``), kept as "unknown" boxes where no shape
fits.

Where a view has a colour image, colour is a second cue (seed 004 found its coins and
bricks in RGB, as depth could not): a block whose chromaticity, or whose brightness
against the table's round it, stands out from the table's own by ``SIGMAS`` of the
table's spread (and at least ``MIN_CHROMA`` / ``MIN_BRIGHTNESS``) is low whatever its
height, if it is not below the table and the table surrounds it (``TABLE_RING``: so a
bin's floor between its walls, the table's border against the floor or a conveyor's bed
beside its belt is not), if it covers under ``MAX_SHARE`` of the table (a belt of another
colour is a surface) and if depth did not find it already (colour's regions are labelled
apart from depth's, which stay as they were). One that touches an object found is a part of it, as a low region
found by depth is (a screwdriver's 8 mm shaft, yellow on the table: left apart, the hand
took its tip and the screwdriver fell on the way to the bin). A 2 mm coin 1.2 m from the head camera is
found that way. What is the table's colour is not found by it: an honest limit.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from autograsp.perception.clouds import View
from autograsp.perception.fitting import refit
from autograsp.perception.types import ObjectEstimate, ParseResult, SceneDescription

WINDOW2 = 3  # [blocks of 2 x 2 px] side of the averaging window (6 px)
SIGMAS = 6.0  # the threshold, in standard deviations of the averaged table height
MIN_LOW = 0.002  # [m] never lower than this (the table's own unevenness under calibration error)
KEEP_OUT2 = 1  # [blocks] around pixels already explained (the blocks that straddle its edge)
MIN_PIXELS = 30  # [px] the smallest region taken for an object
MIN_BLOCKS = 4  # [blocks] and this many blocks
_r = np.arange(-KEEP_OUT2, KEEP_OUT2 + 1)
_DIAMOND = np.abs(_r)[:, None] + np.abs(_r)[None, :] <= KEEP_OUT2  # the keep-out's footprint
DUPLICATE = 0.015  # [m] a low region centred this close to one found in another view is that one
JOIN_HEIGHT = 0.03  # [m] low parts up to this high that one low region touches are joined
TOUCH = 0.02  # [m] a low region this close to an object found already is a part of it (the keep-out and a few mm)
MIN_CHROMA = 0.02  # the smallest chromaticity difference (r/(r+g+b), g/(r+g+b)) taken for an object
MIN_BRIGHTNESS = 0.25  # the smallest |log| brightness ratio to the table round it taken for an object
SHADING = 31  # [blocks] side of the window the table's local brightness is averaged over
MAX_SHARE = 0.15  # a colour region larger than this share of the table's blocks is a surface, not an object
TABLE_RING = 0.6  # share of a colour region's surrounding blocks (2 blocks out) that must be table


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
        H2, W2 = H // 2, W // 2
        full = _heights(view, plane)
        valid_full = np.isfinite(full)
        if valid_full.sum() < 100:
            continue
        # 2 x 2 blocks: their valid pixels' mean height (a quarter of the pixels to filter).
        f = np.where(valid_full, full, np.float32(0.0))[:2 * H2, :2 * W2]
        vf = valid_full[:2 * H2, :2 * W2]
        quads = ((slice(0, None, 2), slice(0, None, 2)), (slice(1, None, 2), slice(0, None, 2)),
                 (slice(0, None, 2), slice(1, None, 2)), (slice(1, None, 2), slice(1, None, 2)))
        blk_sum = sum(f[q] for q in quads)
        n_blk = sum(vf[q].astype(np.float32) for q in quads)
        valid = n_blk > 0
        height_map = np.where(valid, blk_sum / np.maximum(n_blk, 1.0), np.float32(np.nan))
        table = valid_full & (np.abs(np.where(valid_full, full, 1.0)) < desc.plane_distance)
        if table.sum() < 100:
            continue
        # The table's noise, robustly (per pixel): the inliers' median absolute deviation.
        h_table = full[table][::4]
        sigma = 1.4826 * float(np.median(np.abs(h_table - np.median(h_table))))
        threshold = max(MIN_LOW, SIGMAS * sigma / (2 * WINDOW2))
        # The window's mean over its valid pixels above the threshold, tall blocks left out
        # (beside a tall object every window reaches over its edge).
        tall = valid & (height_map >= desc.min_height)
        n_low = np.where(tall, np.float32(0.0), n_blk)
        cnt = ndimage.uniform_filter(n_low, WINDOW2, mode="constant")
        total = ndimage.uniform_filter(np.where(tall, np.float32(0.0), blk_sum), WINDOW2, mode="constant")
        low = valid & ~tall & (cnt > 0.6 * 4) & (total > threshold * cnt)
        colour = None
        if view.rgb is not None:
            table_blk = valid & (np.abs(height_map) < desc.plane_distance)
            colour, plain = _colour_blocks(view.rgb, table_blk, H2, W2)
            on_table = ndimage.minimum_filter(valid & (height_map > -desc.plane_distance), size=5)
            colour &= on_table & ~tall & (height_map > -threshold)  # (a conveyor's bed 8 mm under its belt is not)
        # Pixels already explained, and tall ones (an object's, the bin's, a wall's, the
        # robot's), with the rims their heights blur into: no low object.
        expl = np.zeros_like(tall)
        own = explained[view.owns(explained)] - view.offset
        if len(own):
            ov, ou = np.divmod(own, W)
            inside = (ov < 2 * H2) & (ou < 2 * W2)
            expl[ov[inside] // 2, ou[inside] // 2] = True
        block = tall | expl
        ring = ndimage.maximum_filter(block, footprint=_DIAMOND)
        # The rims of what was found and of the rest (tall and unexplained).
        found_rim = ndimage.maximum_filter(expl, footprint=_DIAMOND) & ~ndimage.maximum_filter(
            tall & ~expl, footprint=_DIAMOND)
        low &= ~block
        # Depth's regions first, as they were; then colour's, labelled apart (a white plate
        # on a belt of another colour than the table's is found by depth, not lost in the
        # belt's region), each left out where depth's took most of it already.
        passes = [(*ndimage.label(low), False)]
        if colour is not None:
            passes.append((*ndimage.label(colour & ~block), True))
        taken = np.zeros_like(low)
        # A region is what lies beyond the rims. One that reaches in through the rim of
        # an object found (a T's tilted flange: its lower half under min_height, beside
        # its upper half) keeps its pixels there too: a low part of that object, merged
        # into it below (cut at the rim, what is left of a 2 cm band is a sliver).
        regions = []
        for labels, count, coloured in passes:
            beyond = np.bincount(labels[~ring].ravel(), minlength=count + 1)
            regions += [(labels, int(k), coloured) for k in np.flatnonzero(beyond >= MIN_BLOCKS) if k]
        for labels, k, coloured in regions:
            region = labels == k
            region &= ~ring | found_rim
            if coloured and (region & taken).sum() > 0.3 * region.sum():
                continue  # depth found it
            bv, bu = np.nonzero(region)
            # The region's full-resolution pixels: every valid one of its blocks, off the robot.
            fv = (2 * bv[:, None] + np.array([0, 0, 1, 1])).ravel()
            fu = (2 * bu[:, None] + np.array([0, 1, 0, 1])).ravel()
            ok = valid_full[fv, fu]
            P, px = _back_project(view, fv[ok] * W + fu[ok])
            if keep is not None:
                on = keep(P)
                P, px = P[on], px[on]
            if len(P) < MIN_PIXELS:
                continue
            if coloured:
                assert colour is not None
                if region.sum() > MAX_SHARE * max(1, int(table_blk.sum())):
                    continue  # a surface of another colour at the table's height: a conveyor's belt
                around = ndimage.binary_dilation(region, iterations=2) & ~region
                if not (plain[around].mean() >= TABLE_RING if around.any() else False):
                    continue  # not on the open table (a bin's floor, the table's border)
                if float(np.median(P @ plane.normal + plane.offset)) < -0.5 * threshold:
                    continue  # below the table: a frame round it seen beside it
            elif float(np.median(P @ plane.normal + plane.offset)) < threshold:
                continue  # its windows were lifted by what stands beside it (a face's foot), not by it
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
                    taken |= region
                    continue
            out.append(est)
            taken |= region
    if gone:
        result.objects = [o for i, o in enumerate(result.objects) if i not in gone]
    return out


def _colour_blocks(rgb: np.ndarray, table: np.ndarray, H2: int, W2: int) -> tuple[np.ndarray, np.ndarray]:
    """(H2, W2) masks of the 2 x 2 blocks whose colour stands out from the table's, and of
    the table's blocks of its plain colour; ``table`` marks the blocks at the table's height."""
    img = np.asarray(rgb, dtype=np.float32)[:2 * H2, :2 * W2]
    blk = 0.25 * (img[0::2, 0::2] + img[1::2, 0::2] + img[0::2, 1::2] + img[1::2, 1::2])
    s = blk.sum(-1) + np.float32(3.0)  # (3 levels: a black pixel's chromaticity stays defined)
    chroma = blk[..., :2] / s[..., None]
    # The table's brightness round each block (its shading changes slowly), from table blocks only.
    w = ndimage.uniform_filter(table.astype(np.float32), SHADING, mode="constant")
    local = ndimage.uniform_filter(np.where(table, s, np.float32(0.0)), SHADING, mode="constant") / np.maximum(w, 1e-6)
    bright = np.log(s / np.maximum(local, np.float32(1.0)))
    if table.sum() < 100:
        return np.zeros(table.shape, bool), np.zeros(table.shape, bool)
    distinct = np.zeros(table.shape, bool)
    for c, floor in ((chroma[..., 0], MIN_CHROMA), (chroma[..., 1], MIN_CHROMA), (bright, MIN_BRIGHTNESS)):
        ref = c[table][::16]
        med = float(np.median(ref))
        sigma = 1.4826 * float(np.median(np.abs(ref - med)))
        distinct |= np.abs(c - med) > max(floor, SIGMAS * sigma)
    distinct &= w > 0.05  # table round it to compare with
    return distinct, table & ~distinct


def _heights(view: View, plane) -> np.ndarray:
    """(H, W) height of every pixel's point above the plane [m], NaN where the depth is
    invalid: n . (C + R z ray) + d, one multiply-add per pixel."""
    d = np.asarray(view.depth, dtype=np.float32)
    H, W = d.shape
    K = view.intrinsics
    X = view.X_WC
    m = X.rotation.T @ plane.normal  # the normal in the camera frame
    u = ((np.arange(W) - K.cx) / K.fx).astype(np.float32)
    v = ((np.arange(H) - K.cy) / K.fy).astype(np.float32)
    ray = np.float32(m[0]) * u[None, :] + np.float32(m[1]) * v[:, None] + np.float32(m[2])
    ok = np.isfinite(d) & (d > 0) & (d < view.max_depth)
    return np.where(ok, d * ray + np.float32(plane.normal @ X.pos + plane.offset), np.float32(np.nan))


def _back_project(view: View, flat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World points and global pixel indices of the view's pixels ``flat`` (valid ones)."""
    H, W = view.shape
    v, u = np.divmod(flat, W)
    z = np.asarray(view.depth, dtype=float)[v, u]
    K = view.intrinsics
    pts_C = np.stack([(u - K.cx) * z / K.fx, (v - K.cy) * z / K.fy, z], axis=1)
    return pts_C @ view.X_WC.rotation.T + view.X_WC.pos, view.offset + flat


def _over(o: ObjectEstimate, low: ObjectEstimate, margin: float = 0.003) -> bool:
    """Whether most of the low region lies over object ``o``'s footprint (``margin`` wider):
    a bowl's floor, a channel's (a band along its edge, a tilted flange's lower half, does
    not)."""
    local = (low.points - o.pose.pos) @ o.pose.rotation
    inside = np.all(np.abs(local[:, :2]) <= np.asarray(o.extents[:2]) / 2 + margin, axis=1)
    return bool(inside.mean() > 0.5)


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
