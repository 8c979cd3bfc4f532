"""Grasp candidates for an object resting on a table: the parametric grasps on its
estimated primitive (an unknown shape's oriented bounding box), both finger sides,
approaches within ``max_tilt`` of straight down (tall objects also from the side), each
placed at the hand's grasp depth against the table. Shared by the pick behaviour and
the benchmarks, so both judge the same candidates.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from autograsp.grasping.parametric import Grasp, ParametricPlanner
from autograsp.spatial import Pose


def flip(g: Grasp) -> Grasp:
    """The same grasp rotated half a turn about its approach (fingers swapped)."""
    F = np.diag([-1.0, -1.0, 1.0])
    return replace(g, X_WG=Pose.from_pos_mat(g.X_WG.pos, g.X_WG.rotation @ F),
                   X_OG=Pose.from_pos_mat(g.X_OG.pos, g.X_OG.rotation @ F), provenance=g.provenance + "/flipped")


def candidates(planner: ParametricPlanner, obj, table_z: float, max_tilt: float = np.radians(35),
               side_grasp_height: float = 0.12, flat_height: float = 0.026) -> tuple[list[Grasp], bool]:
    """Candidates on the estimate ``obj`` (``perception.scene.ObjectEstimate``) and whether
    it is flat (lower than ``flat_height``: the flat-tool recipe)."""
    shape, params = obj.shape, obj.params
    if shape == "unknown":  # no primitive fits: grasp its bounding box
        shape, params = "box", {"size": np.asarray(obj.extents, dtype=float)}
    grasps = planner.plan(shape, params, obj.pose)
    grasps = grasps + [flip(g) for g in grasps]
    height = float(obj.pose.pos[2] + obj.extents[2] / 2 - table_z)
    top = obj.pose.pos[2] + obj.extents[2] / 2
    out = []
    cos_max = np.cos(max_tilt)
    tall = height > side_grasp_height
    for g in grasps:
        side = abs(g.approach[2]) < 0.1
        if -g.approach[2] < cos_max and not (tall and side):
            continue
        if side:
            # From the side (tall objects): the fingers at the middle, above the table.
            z = max(obj.pose.pos[2], table_z + 0.06)
            out.append(replace(g, X_WG=Pose(np.array([g.X_WG.pos[0], g.X_WG.pos[1], z]), g.X_WG.quat),
                               pregrasp_offset=0.08))
            continue
        # The hand's grasp depth (its closure signature against the table): a parallel
        # gripper's pads centred 2 cm under the top, their ends clear of the table; the
        # three-finger hand's fingertip pads at the object's middle, the finger ends clear
        # while they sweep closed, and the palm (8.3 cm behind the tcp) above the top.
        # Flat objects: the poke finds the table.
        if planner.hand.kind == "parallel":
            z = max(top - 0.02, table_z + 0.026)
        else:
            z = max(obj.pose.pos[2], table_z + 0.022, top - 0.07)
        pos = g.X_WG.pos + g.approach * ((z - g.X_WG.pos[2]) / g.approach[2])
        out.append(replace(g, X_WG=Pose(pos, g.X_WG.quat), pregrasp_offset=0.05 + max(0.0, top - z)))
    return out, height < flat_height
