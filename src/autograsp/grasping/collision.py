"""Collision filter for grasp candidates: the hand, open at its preshape, against the
obstacle distance field (table, walls, other objects; the target left out of the field).

The hand is a set of spheres in its tcp frame, taken from its collision geoms with the
hand settled in its preshape (``robots.hands.hand_spheres``: the hand alone, once).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from autograsp.planning.sdf import SignedDistanceField
from autograsp.robots.hands import hand_spheres
from autograsp.spatial import Pose


@dataclass(frozen=True)
class HandSpheres:
    centres: np.ndarray  # (S, 3) in the tcp frame [m]
    radii: np.ndarray  # (S,)
    open_q: np.ndarray = field(default_factory=lambda: np.zeros(0))  # the hand's posture in the preshape

    @classmethod
    def open_hand(cls, world, settle_s: float = 3.0, preshape: str = "open") -> HandSpheres:
        """Spheres of the hand's geoms in ``preshape`` ("open", or the three-finger hand's
        "span", "pinch" or "pinch_narrow"; ``robots.hands``), in the tcp frame."""
        shape = hand_spheres(world.robot.hand, preshape, settle_s)
        return cls(shape.centres, shape.radii, shape.posture)

    def clearance(self, X_WG: Pose, sdf: SignedDistanceField) -> float:
        """Smallest distance [m] between the hand's spheres and the obstacles (< 0: collision)."""
        c = self.centres @ X_WG.rotation.T + X_WG.pos
        d, _ = sdf.query(c, gradient=False)
        return float(np.min(d - self.radii))


def swept_clearance(g, hand: HandSpheres, sdf: SignedDistanceField, beyond: float = 0.0, along=None,
                    n: int = 6) -> float:
    """The hand's least clearance [m] at ``n`` poses on the line from the pre-grasp of
    ``g`` to its grasp pose and on ``beyond`` past it along ``along`` (default the
    approach): a side approach sweeps the open hand over what stands beside its path (a
    bin's wall under a finger), which the two ends alone miss."""
    a = np.asarray(g.approach if along is None else along, dtype=float)
    start, end = g.pregrasp().pos, g.X_WG.pos + beyond * a
    return min(hand.clearance(Pose(start + s * (end - start), g.X_WG.quat), sdf) for s in np.linspace(0.0, 1.0, n))


def collision_free(grasps: list, hand: HandSpheres, sdf: SignedDistanceField, margin: float = 0.003) -> list:
    """The grasps whose hand, at the grasp and at the pre-grasp, stays ``margin`` clear."""
    out = []
    for g in grasps:
        c = min(hand.clearance(g.X_WG, sdf), hand.clearance(g.pregrasp(), sdf))
        if c >= margin:
            out.append(g)
    return out


def obstacle_facing(obj, table_z: float, sdf: SignedDistanceField, reach: float = 0.06) -> np.ndarray | None:
    """The horizontal unit direction from the estimate ``obj`` to the nearest obstacle of
    ``sdf`` (a field without the target) over the heights of its side, where that obstacle
    is within ``reach`` of its footprint (a wall, the bin, another object a hand's width
    away); None where nothing is."""
    c = np.asarray(obj.pose.pos, dtype=float)
    top = float(c[2] + obj.extents[2] / 2)
    hs = np.linspace(table_z + 0.01, max(top, table_z + 0.02), 4)
    d, grad = sdf.query(np.column_stack([np.full(4, c[0]), np.full(4, c[1]), hs]))
    assert grad is not None
    k = int(np.argmin(d))
    g = -np.asarray(grad[k][:2], dtype=float)
    if float(d[k]) - 0.5 * float(np.max(obj.extents[:2])) > reach or float(np.linalg.norm(g)) < 1e-6:
        return None
    return np.array([g[0], g[1], 0.0]) / float(np.linalg.norm(g))


FINGERTIP_BAND = 0.015  # [m] spheres whose bottom is this close to the lowest one are the fingertips


def lands_on(g, hand: HandSpheres, points: np.ndarray, table_z: float, tol: float = 0.004,
             margin: float = 0.002) -> bool:
    """Whether the open hand's fingertips, at grasp ``g`` (poked down to the table: a
    pinch), would come down on the target's own ``points`` higher than ``tol`` over the
    table: a section of an object pinched where the object goes on beside it (a tilted
    flange's upper edge). The collision check leaves the target out; this is its test
    for the fingertips alone."""
    P = np.asarray(points, dtype=float)
    P = P[P[:, 2] > table_z + tol]
    if len(P) == 0:
        return False
    c = hand.centres @ g.X_WG.rotation.T + g.X_WG.pos
    bottom = c[:, 2] - hand.radii
    tips = bottom <= bottom.min() + FINGERTIP_BAND
    d = np.linalg.norm(P[:, None, :] - c[None, tips, :], axis=2) - hand.radii[tips][None, :]
    return bool(np.min(d) < margin)


def opens_into(g, hand: HandSpheres, points: np.ndarray, table_z: float, depth: float = 0.002,
               step: float = 0.005) -> bool:
    """Whether the open hand reaches ``depth`` or more into the target's own ``points``
    (those over the table) at grasp ``g`` or on its straight approach from the pre-grasp
    (every ``step``): the object is wider, somewhere the fingers reach down to, than they
    open (an upturned bowl taken by its narrow top, its flared rim lower down wedged
    between a gripper's open pads: still held after opening), or a pad comes down on a
    part of it on the way (a section of a tape roll whose pad, beside the roll where it
    stops, lands on the ring's top 4 cm higher). The collision check leaves the target
    out; this is its test for the open hand."""
    from scipy.spatial import cKDTree

    P = np.asarray(points, dtype=float)
    P = P[P[:, 2] > table_z + 0.004]
    if len(P) == 0:
        return False
    c = hand.centres @ g.X_WG.rotation.T + g.X_WG.pos
    back = np.arange(0.0, float(g.pregrasp_offset) + 1e-9, step)
    C = c[None, :, :] - back[:, None, None] * np.asarray(g.approach, dtype=float)
    d, _ = cKDTree(P).query(C.reshape(-1, 3))
    return bool(np.any(d - np.tile(hand.radii, len(back)) < -depth))
