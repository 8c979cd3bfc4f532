"""Seed 003's similarity scores of one grasp trial, from top-down object masks taken before
and after it (§4.1).

OS (eq. 1), the overlap score: the intersection over union of the pre- and post-grasp
masks, 1 when the object was put back exactly where it was, falling with translation and
rotation alike. OE (eq. 2), the orientation score: 1 - |theta_post - theta_pre| / 180,
theta the angle [deg] between the image's horizontal axis and the major axis of the
ellipse with the mask's second moments. A major axis is a line, not a direction: the
change between two axes is taken as the smaller of the two angles between them (a turn
from 179 deg to 1 deg is 2 deg, not 178), so OE lies in [0.5, 1]. A mask whose ellipse is
a circle (axis ratio under ``MIN_ELONGATION``: a ball, a can standing) has no major axis,
and its OE is undefined (None), as seed 003 §6 notes.
"""

from __future__ import annotations

import numpy as np

MIN_ELONGATION = 1.15  # the ellipse's major over minor axis below which it has no major axis
MASK_HEIGHT = 0.0015  # [m] a pixel this far above the belt is the object's
MASK_FRAMES = 4


def overlap_score(pre: np.ndarray, post: np.ndarray) -> float | None:
    """OS: |pre & post| / |pre | post| of two boolean masks of one shape; None when both
    are empty (nothing was seen either time)."""
    a, b = np.asarray(pre, dtype=bool), np.asarray(post, dtype=bool)
    if a.shape != b.shape:
        raise ValueError(f"masks: shapes {a.shape} and {b.shape} differ")
    union = int(np.count_nonzero(a | b))
    if union == 0:
        return None
    return int(np.count_nonzero(a & b)) / union


def ellipse(mask: np.ndarray) -> tuple[np.ndarray, float, float] | None:
    """The ellipse of the mask's second moments: centre (u, v) [px], the major axis's angle
    theta [deg, 0..180) from the image's horizontal axis (counter-clockwise as seen, the
    image's v pointing down), and the axis ratio; None for an empty mask."""
    v, u = np.nonzero(np.asarray(mask, dtype=bool))
    if len(u) == 0:
        return None
    c = np.array([u.mean(), v.mean()])
    du, dv = u - c[0], v - c[1]
    # Each pixel a unit square: its own second moment (1/12) keeps a one-pixel line finite.
    cov = np.array([[du @ du, du @ dv], [du @ dv, dv @ dv]]) / len(u) + np.eye(2) / 12.0
    w, vec = np.linalg.eigh(cov)
    major = vec[:, 1]
    theta = float(np.degrees(np.arctan2(-major[1], major[0]))) % 180.0  # v down: flip for counter-clockwise
    return c, theta, float(np.sqrt(w[1] / max(w[0], 1e-12)))


def major_axis_deg(mask: np.ndarray, min_elongation: float = MIN_ELONGATION) -> float | None:
    """theta [deg, 0..180) of the mask's major axis; None where it has none (empty, or an
    ellipse rounder than ``min_elongation``)."""
    e = ellipse(mask)
    if e is None or e[2] < min_elongation:
        return None
    return e[1]


def axis_change_deg(theta_pre: float, theta_post: float) -> float:
    """The smaller angle [deg, 0..90] between two undirected axes."""
    d = abs(theta_post - theta_pre) % 180.0
    return min(d, 180.0 - d)


def orientation_score(pre: np.ndarray, post: np.ndarray, min_elongation: float = MIN_ELONGATION) -> float | None:
    """OE of two masks; None where either has no major axis."""
    a, b = major_axis_deg(pre, min_elongation), major_axis_deg(post, min_elongation)
    if a is None or b is None:
        return None
    return 1.0 - axis_change_deg(a, b) / 180.0


def object_mask(sim, table_z: float, noise_std_1m: float, rng: np.random.Generator,
                frames: int = MASK_FRAMES, keep_all: bool = False) -> np.ndarray:
    """The enclosure's top camera's mask of what lies on the belt: the pixels whose depth,
    averaged over ``frames`` noisy frames, puts them over the belt by ``MASK_HEIGHT`` (and
    below the enclosure's opening: not its lintels), within the belt's width (not the
    enclosure's walls); the biggest blob of them (``keep_all``: all of them)."""
    cam = sim.camera("vision")
    c = sim.belt().spec
    z = cam.depth(exact=True).astype(float)
    acc = np.zeros_like(z)
    for _ in range(frames):
        acc += z + rng.standard_normal(z.shape) * noise_std_1m * z * z
    z = acc / frames
    X = cam.X_WC()
    K = cam.intrinsics
    H, W = z.shape
    u, v = np.meshgrid(np.arange(W), np.arange(H))
    ray = np.stack([(u - K.cx) / K.fx, (v - K.cy) / K.fy, np.ones_like(z, dtype=float)], -1)
    p = (ray @ X.rotation.T) * z[..., None] + X.pos
    height = p[..., 2] - table_z
    from scipy import ndimage

    mask = (z > 0) & (height > MASK_HEIGHT) & (height < c.opening) & (np.abs(p[..., 0] - c.x) < c.width / 2)
    mask = ndimage.binary_opening(mask, iterations=1)
    labels, n = ndimage.label(mask)
    if n > 1 and not keep_all:  # the object: the biggest blob (speckle is smaller)
        sizes = np.bincount(labels.ravel())
        sizes[0] = 0
        mask = labels == int(np.argmax(sizes))
    return mask
