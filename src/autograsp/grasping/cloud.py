"""Grasps on an object's segmented points, for shapes no primitive explains (issue 16's
"grasps for any shape"): antipodal contact pairs (``grasping.antipodal``) on the seen
cloud, as candidates beside the parametric ones on its bounding box. They go through the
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
from autograsp.grasping.parametric import Grasp, HandSpec
from autograsp.perception.clouds import estimate_normals, voxel_downsample
from autograsp.perception.scene import ObjectEstimate

POOR_FIT = 0.004  # [m] RMS of a primitive's fit above which the cloud's grasps join its own
VOXEL = 0.003  # [m] the cloud is thinned to one point per voxel
FRICTION = 0.4  # the cone the pairs must lie in (narrower than the pads' 0.8: seen normals are noisy)


def needs_cloud(obj: ObjectEstimate) -> bool:
    """Whether the estimate's own grasps should be joined by the cloud's."""
    return obj.shape == "unknown" or obj.source != "segment" or not np.isfinite(obj.fit_rms) \
        or obj.fit_rms > POOR_FIT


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
