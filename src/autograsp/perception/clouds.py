"""Point clouds from depth views: back-projection, multi-view fusion, voxel
downsampling and normals.

A ``View`` is one depth image with the camera's intrinsics and its pose when the image
was taken (the head's pan/tilt or the arm's joints move the cameras between views). Fused
clouds keep, for every point, a global pixel index: ``view.offset + v * W + u``, so that a
cluster's pixels can be split back into a mask per image (``View.mask``).

Open3D has these primitives too; they are written here with NumPy/SciPy because they are
a few lines each, must be deterministic (Open3D's multi-threaded normal estimation is
not bit-repeatable) and are called on every perception step, where Open3D's conversion
of arrays to its own types costs as much as the work.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from autograsp.errors import ConfigError
from autograsp.sim.camera import Intrinsics
from autograsp.spatial import Pose


@dataclass(frozen=True)
class View:
    """One depth image (with the colour image registered to it, where there is one) and
    where it was taken from.

    Attributes:
        camera: the scene camera's name.
        depth: (H, W) depth along the optical axis [m]; 0 or NaN invalid.
        intrinsics: the camera's pinhole intrinsics.
        X_WC: the camera's pose (OpenCV frame) when the image was taken.
        max_depth: largest valid depth [m].
        offset: first global pixel index of this view in a fused cloud.
        rgb: (H, W, 3) uint8 colour image of the same pixels, or None.
    """

    camera: str
    depth: np.ndarray
    intrinsics: Intrinsics
    X_WC: Pose
    max_depth: float = np.inf
    offset: int = 0
    rgb: np.ndarray | None = None

    @property
    def shape(self) -> tuple[int, int]:
        return self.depth.shape

    @property
    def size(self) -> int:
        return int(self.depth.shape[0] * self.depth.shape[1])

    def owns(self, pixels: np.ndarray) -> np.ndarray:
        """Which of the global pixel indices belong to this view."""
        return (pixels >= self.offset) & (pixels < self.offset + self.size)

    def mask(self, pixels: np.ndarray) -> np.ndarray:
        """(H, W) mask of the global pixel indices that fall in this view."""
        m = np.zeros(self.size, dtype=bool)
        p = pixels[self.owns(pixels)] - self.offset
        m[p] = True
        return m.reshape(self.shape)


def depth_to_world(view: View, stride: int = 1, region: tuple[int, int, int, int] | None = None
                   ) -> tuple[np.ndarray, np.ndarray]:
    """World points (N, 3) [m] and global pixel indices (N,) of a view's valid pixels
    (every ``stride``-th pixel in each direction; only rows v0:v1 and columns u0:u1 for
    ``region`` = (v0, v1, u0, u1))."""
    d = np.asarray(view.depth)
    if d.ndim != 2:
        raise ConfigError(f"view {view.camera!r}: depth shape {d.shape}; expected (H, W)")
    H, W = d.shape
    v0, v1, u0, u1 = region if region is not None else (0, H, 0, W)
    K = view.intrinsics
    sub = d[v0:v1:stride, u0:u1:stride]
    valid = np.isfinite(sub) & (sub > 0) & (sub < view.max_depth)
    vs, us = np.nonzero(valid)
    z = sub[vs, us].astype(float)
    v, u = v0 + vs * stride, u0 + us * stride
    pts_C = np.stack([(u - K.cx) * z / K.fx, (v - K.cy) * z / K.fy, z], axis=1)
    X = view.X_WC
    return pts_C @ X.rotation.T + X.pos, view.offset + v * W + u


def fuse(views: list[View], stride: int = 1, voxel: float | None = None) -> tuple[np.ndarray, np.ndarray, list[View]]:
    """One cloud from several views: the views get consecutive pixel offsets, their
    points are concatenated in the world frame and, with ``voxel``, downsampled so that
    overlapping views do not double the density. Returns (points, pixels, views with
    their offsets)."""
    if not views:
        raise ConfigError("views: empty; fuse needs at least one depth view")
    placed, offset = [], 0
    for v in views:
        placed.append(View(v.camera, v.depth, v.intrinsics, v.X_WC, v.max_depth, offset, v.rgb))
        offset += placed[-1].size
    clouds = [depth_to_world(v, stride) for v in placed]
    pts = np.concatenate([c[0] for c in clouds])
    pix = np.concatenate([c[1] for c in clouds])
    if voxel is not None and len(pts):
        keep = voxel_downsample(pts, voxel)
        pts, pix = pts[keep], pix[keep]
    return pts, pix, placed


def voxel_downsample(points: np.ndarray, voxel: float) -> np.ndarray:
    """Indices of one point per occupied voxel (the first in input order), sorted, so that
    the kept points are real samples and keep their pixel indices."""
    if not voxel > 0:
        raise ConfigError(f"voxel: got {voxel!r}; expected > 0 m")
    if len(points) == 0:
        return np.zeros(0, dtype=np.int64)
    keys = np.floor((points - points.min(0)) / voxel).astype(np.int64)
    dims = keys.max(0) + 1
    flat = (keys[:, 0] * dims[1] + keys[:, 1]) * dims[2] + keys[:, 2]
    _, first = np.unique(flat, return_index=True)
    return np.sort(first)


def estimate_normals(points: np.ndarray, k: int = 16, viewpoint: np.ndarray | None = None,
                     radius: float | None = None) -> np.ndarray:
    """Unit normals (N, 3) by PCA of each point's ``k`` nearest neighbours (within
    ``radius`` if given), oriented towards ``viewpoint`` (a camera centre) when given.
    Points with fewer than 3 neighbours get a NaN normal."""
    P = np.asarray(points, dtype=float)
    if P.ndim != 2 or P.shape[1] != 3:
        raise ConfigError(f"points: shape {P.shape}; expected (N, 3)")
    if k < 3:
        raise ConfigError(f"k: got {k}; a normal needs at least 3 neighbours")
    n = len(P)
    if n == 0:
        return np.zeros((0, 3))
    k = min(k, n)
    dist, nn = cKDTree(P).query(P, k=k, distance_upper_bound=np.inf if radius is None else radius)
    nn = nn.reshape(n, k)
    ok = np.isfinite(dist.reshape(n, k))
    nn = np.where(ok, nn, np.arange(n)[:, None])  # missing neighbours: the point itself, weight 0
    w = ok.astype(float)
    cnt = w.sum(1)
    Q = P[nn]  # (N, k, 3)
    mean = np.einsum("nk,nkd->nd", w, Q) / cnt[:, None]
    D = (Q - mean[:, None]) * w[..., None]
    C = np.einsum("nki,nkj->nij", D, D)
    _, V = np.linalg.eigh(C)
    normals = V[:, :, 0]
    normals[cnt < 3] = np.nan
    if viewpoint is not None:
        flip = np.einsum("nd,nd->n", normals, np.asarray(viewpoint, dtype=float) - P) < 0
        normals[flip] *= -1
    return normals
