"""Grasps on an object's segmented points, for shapes no primitive explains (issue 16's
"grasps for any shape"), as candidates beside the parametric ones on its bounding box:

- cross sections (``section_grasps``): the footprint cut into slabs across each axis of
  its bounding box, each slab's own width, centre and height measured from the points in
  it, and the box grasps across that slab alone. A hammer lying on the table, whose box
  is its 13 cm head, gets grasps on its 3 cm handle, where the ranking's centring on the
  seen mass centre prefers them; a drill on its side, on its body and its grip.
- walls (``wall_grasps``): a container's wall pinched near its rim, one finger inside.
- antipodal contact pairs (``grasping.antipodal``) on the seen cloud: where the view
  shows two opposing faces (from one camera, seldom: normals face the camera). They go through the
same placement (the hand's grasp depth, the pinch of flat objects), collision check,
ranking (verticality, centring on the seen mass centre, width, wrist comfort) and
executability check as every other grasp.

Taken where the estimate is "unknown" (no primitive fits), was put together from a
low region (``perception.low``), or where its primitive explains the points poorly
(``POOR_FIT``): an L-profile's upright leg, a bowl's rim, a composite's widest part.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from autograsp.grasping.antipodal import AntipodalSampler
from autograsp.grasping.parametric import Grasp, HandSpec, ParametricPlanner
from autograsp.perception.clouds import estimate_normals, voxel_downsample
from autograsp.perception.scene import ObjectEstimate
from autograsp.spatial import Pose

POOR_FIT = 0.004  # [m] RMS of a primitive's fit above which the cloud's grasps join its own
VOXEL = 0.003  # [m] the cloud is thinned to one point per voxel
FRICTION = 0.4  # the cone the pairs must lie in (narrower than the pads' 0.8: seen normals are noisy)


def needs_cloud(obj: ObjectEstimate, max_opening: float | None = None) -> bool:
    """Whether the estimate's own grasps should be joined by the cloud's: no primitive
    fits it, or poorly, or (given the hand's ``max_opening``) it is wider than the hand
    opens on its narrow side."""
    if max_opening is not None and float(np.min(obj.extents[:2])) >= max_opening:
        return True
    return obj.shape == "unknown" or obj.source != "segment" or not np.isfinite(obj.fit_rms) \
        or obj.fit_rms > POOR_FIT


SLAB = 0.02  # [m] thickness of a cross section
SLAB_STEP = 0.012  # [m] between section centres
MIN_SLAB_POINTS = 12


def section_grasps(planner: ParametricPlanner, obj: ObjectEstimate) -> list[Grasp]:
    """Box grasps on the object's cross sections (see the module's text), from above,
    closing across the section; relative to the estimate's pose."""
    P = np.asarray(obj.points, dtype=float)
    if len(P) < 2 * MIN_SLAB_POINTS:
        return []
    R, c0 = obj.pose.rotation, obj.pose.pos
    local = (P - c0) @ R  # the estimate's frame: x, y along the box's sides, z up
    base = -float(obj.extents[2]) / 2
    out = _sections(planner, obj, local, base, "")
    # And on the upper part alone: an L-profile's upright leg, above its flat one.
    upper = local[local[:, 2] > base + UPPER * float(obj.extents[2])]
    if MIN_SLAB_POINTS <= len(upper) < 0.8 * len(local):
        out += _sections(planner, obj, upper, base, "upper/")
    return out


UPPER = 0.6  # the upper part: above this share of the object's height

# A container's wall (a bowl's, a cup's): in a slab through it, the points within
# ``WALL_BAND`` of the top fall apart along the slab into pieces with a cavity between
# them, ``WALL_GAP`` wide at least (room for a finger), the cavity deeper than
# ``WALL_CAVITY`` somewhere (not a step).
WALL_BAND = 0.015  # [m]
WALL_GAP = 0.014  # [m]
WALL_CAVITY = 0.02  # [m]


def wall_grasps(planner: ParametricPlanner, obj: ObjectEstimate) -> list[Grasp]:
    """Pinches across a container's wall near its rim, one finger inside (see the
    constants), for a bowl or a cup too wide for the hand across (closed across an
    off-centre chord instead, the fingers pushed it out sideways). Only for a gripper (``HandSpec.depth_below_top``
    set: its pads close straight); the pads reach ``WALL_BAND`` under the rim, no deeper
    (``Grasp.info["depth_below_top"]``: the inner wall slopes in below it)."""
    hand = planner.hand
    P = np.asarray(obj.points, dtype=float)
    if hand.depth_below_top is None or len(P) < 2 * MIN_SLAB_POINTS:
        return []
    if float(np.min(obj.extents[:2])) + planner.clearance <= hand.max_opening:
        return []  # the hand takes it across: held at its middle it stays level (a higher OS)
    R, c0 = obj.pose.rotation, obj.pose.pos
    local = (P - c0) @ R
    depth = WALL_BAND - hand.tip_clearance  # the tcp over the band's bottom as over a table
    out: list[Grasp] = []
    for along in (0, 1):
        across = 1 - along
        # Slabs through the middle only: the pinch faces the object's centre (a round
        # bowl's wall radially), its weight hanging straight below the closing line.
        for s in (-SLAB_STEP, 0.0, SLAB_STEP):
            slab = local[np.abs(local[:, along] - s) <= SLAB / 2]
            if len(slab) < MIN_SLAB_POINTS:
                continue
            top = float(np.percentile(slab[:, 2], 95))
            band = np.sort(slab[slab[:, 2] > top - WALL_BAND, across])
            cut = np.flatnonzero(np.diff(band) > WALL_GAP)
            if len(cut) == 0:
                continue
            pieces = np.split(band, cut + 1)
            for k, piece in ((0, pieces[0]), (len(pieces) - 1, pieces[-1])):  # the outer walls
                gap = (piece[-1], pieces[1][0]) if k == 0 else (pieces[-2][-1], piece[0])
                inside = slab[(slab[:, across] > gap[0] + 0.003) & (slab[:, across] < gap[1] - 0.003), 2]
                if not len(inside) or float(inside.min()) > top - WALL_CAVITY:
                    continue  # no cavity beside it: a step, not a wall
                a0, a1 = float(piece[0]), float(piece[-1])
                width = max(a1 - a0, 0.002)
                if width + planner.clearance > hand.max_opening or len(piece) < 3:
                    continue
                top_z = float((c0 + R @ np.array([0, 0, top]))[2])
                out += [replace(g, info={**g.info, "depth_below_top": depth, "top_z": top_z})
                        for g in _slab_grasps(planner, obj, along, s, 0.5 * (a0 + a1), width, top - WALL_BAND / 2,
                                              WALL_BAND, 0.99, "wall/")]
    return out


def _sections(planner: ParametricPlanner, obj: ObjectEstimate, local: np.ndarray, base: float, tag: str) -> list[Grasp]:
    out: list[Grasp] = []
    for along in (0, 1):
        across = 1 - along
        lo, hi = float(local[:, along].min()), float(local[:, along].max())
        if hi - lo < 2 * SLAB:  # short this way: the box's own grasps cover it
            continue
        for s in np.arange(lo + SLAB / 2, hi - SLAB / 2 + 1e-9, SLAB_STEP):
            slab = local[np.abs(local[:, along] - s) <= SLAB / 2]
            if len(slab) < MIN_SLAB_POINTS:
                continue
            a0, a1 = np.percentile(slab[:, across], (2, 98))
            top = float(np.percentile(slab[:, 2], 95))
            width, height = float(a1 - a0), top - base
            if width + planner.clearance > planner.hand.max_opening or height < 0.003:
                continue
            out += _slab_grasps(planner, obj, along, s, 0.5 * (a0 + a1), width, base + height / 2, height, 0.8,
                                f"section/{tag}")
    return out


def _slab_grasps(planner: ParametricPlanner, obj: ObjectEstimate, along: int, s: float, mid: float, width: float,
                 z: float, height: float, down: float, tag: str) -> list[Grasp]:
    """Box grasps closing across a piece of the slab at ``s`` along axis ``along`` of the
    estimate's frame: ``width`` wide about ``mid`` across it, ``height`` tall about ``z``;
    their approach at least ``down`` downwards; provenance ``tag`` + the slab."""
    R, c0 = obj.pose.rotation, obj.pose.pos
    across = 1 - along
    centre = np.zeros(3)
    centre[along], centre[across], centre[2] = s, mid, z
    size = [0.0, 0.0, height]
    size[along], size[across] = SLAB, width
    X_WS = Pose.from_pos_mat(c0 + R @ centre, R)
    return [replace(g, X_OG=obj.pose.inverse() @ g.X_WG,
                    provenance=g.provenance.replace("parametric/box", f"{tag}{'xy'[along]}{s:+.3f}"))
            for g in planner.plan("box", {"size": tuple(size)}, X_WS)
            if abs(g.X_WG.rotation[:, 1] @ R[:, across]) > 0.9 and g.approach[2] < -down]


def cloud_grasps(hand: HandSpec, obj: ObjectEstimate, viewpoint: np.ndarray, count: int = 80,
                 seed: int = 0) -> list[Grasp]:
    """Antipodal grasps on ``obj``'s points (normals oriented towards ``viewpoint``, the
    camera), in the world and relative to the estimate's pose; ``Grasp.info`` holds the
    contacts."""
    P = np.asarray(obj.points, dtype=float)
    if len(P) < 10:
        return []
    P = P[voxel_downsample(P, VOXEL)]
    N = estimate_normals(P, k=12, viewpoint=viewpoint)
    sampler = AntipodalSampler(hand, friction=FRICTION, samples=600, approaches=5, clearance=0.01,
                               min_width=0.003, seed=seed)
    X_OW = obj.pose.inverse()
    return [replace(g, X_OG=X_OW @ g.X_WG) for g in sampler.plan(P, N, count=count)]
