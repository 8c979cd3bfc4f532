"""A top-down height map of the table from any camera's RGB-D views (what seed 004's
top-down camera sees, from an oblique head camera too): the views' points in a grid over
the table's top, each cell keeping its highest point's height over the table and colour.

The channels (``CHANNELS``): height over the table [m] (clipped to ``MAX_HEIGHT``; cells
no point fell in read ``UNSEEN_HEIGHT``), red, green, blue (0-1) and seen (1 where a point
fell in the cell). Rows run along the world's x (away from the robot), columns along y.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from autograsp.sim.camera import depth_to_points

CHANNELS = ("height", "red", "green", "blue", "seen")
MAX_HEIGHT = 0.3  # [m] taller (the arm over the table) reads this
UNSEEN_HEIGHT = -0.05  # [m] what a cell nothing fell in reads: beyond the table's edge, or hidden
MULTIPLE = 8  # grid sides are padded to a multiple of this (three halvings of a U-Net)


@dataclass(frozen=True)
class Grid:
    """Cells of ``res`` [m] over a rectangle of the world's xy plane from ``lo`` [m]:
    ``shape`` (rows along x, columns along y)."""

    lo: tuple[float, float]
    res: float
    shape: tuple[int, int]

    @classmethod
    def over(cls, lo, hi, res: float = 0.006, margin: float = 0.04) -> Grid:
        """The grid over the box ``lo``-``hi`` (xy [m]) and ``margin`` beyond it, each
        side padded to a multiple of ``MULTIPLE`` cells."""
        lo, hi = np.asarray(lo, dtype=float) - margin, np.asarray(hi, dtype=float) + margin
        n = np.ceil((hi - lo) / res / MULTIPLE).astype(int) * MULTIPLE
        return cls((float(lo[0]), float(lo[1])), float(res), (int(n[0]), int(n[1])))

    def cells(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Row-major cell indices of points ``xy`` (N, 2+) [m], and which fall inside."""
        ij = np.floor((np.atleast_2d(xy)[:, :2] - np.array(self.lo)) / self.res).astype(int)
        inside = (ij[:, 0] >= 0) & (ij[:, 0] < self.shape[0]) & (ij[:, 1] >= 0) & (ij[:, 1] < self.shape[1])
        return np.where(inside, ij[:, 0] * self.shape[1] + ij[:, 1], -1), inside

    def centres(self) -> np.ndarray:
        """(H, W, 2) xy of every cell's centre [m]."""
        i, j = np.meshgrid(np.arange(self.shape[0]), np.arange(self.shape[1]), indexing="ij")
        return np.stack([self.lo[0] + (i + 0.5) * self.res, self.lo[1] + (j + 0.5) * self.res], axis=-1)


@dataclass(frozen=True)
class HeightMap:
    """``image``: (H, W, len(CHANNELS)) float32; ``source``: (H, W) int, the index of the
    pixel each cell's point came from in the views stacked (``views[k]`` pixel (v, u) is
    ``sum(sizes before k) + v * width + u``), -1 for unseen cells."""

    grid: Grid
    image: np.ndarray
    source: np.ndarray


def height_map(views, grid: Grid, table_z: float) -> HeightMap:
    """The height map of ``views`` (``perception.clouds.View``s: depth, intrinsics, the
    camera's pose, colour where there is one) over ``grid``, heights over ``table_z``."""
    H, W = grid.shape
    xyz, pix, rgb = [], [], []
    offset = 0
    for v in views:
        depth = np.nan_to_num(np.asarray(v.depth, dtype=np.float32), nan=0.0)
        pts, valid = depth_to_points(depth, v.intrinsics, v.max_depth)
        xyz.append(pts @ v.X_WC.rotation.T + v.X_WC.pos)
        flat = np.flatnonzero(valid.ravel())
        pix.append(offset + flat)
        col = np.full((len(flat), 3), 0.5, dtype=np.float32) if v.rgb is None else \
            np.asarray(v.rgb, dtype=np.float32).reshape(-1, 3)[flat] / 255.0
        rgb.append(col)
        offset += depth.size
    image = np.zeros((H * W, len(CHANNELS)), dtype=np.float32)
    image[:, 0] = UNSEEN_HEIGHT
    source = np.full(H * W, -1, dtype=np.int64)
    if xyz:
        P, S, C = np.concatenate(xyz), np.concatenate(pix), np.concatenate(rgb)
        cell, inside = grid.cells(P)
        P, S, C, cell = P[inside], S[inside], C[inside], cell[inside]
        h = np.clip(P[:, 2] - table_z, -MAX_HEIGHT, MAX_HEIGHT)
        # The highest point of each cell: sorted by cell, then by height, the last of each run.
        order = np.lexsort((h, cell))
        cell, h, S, C = cell[order], h[order], S[order], C[order]
        last = np.flatnonzero(np.r_[cell[1:] != cell[:-1], True])
        c = cell[last]
        image[c, 0] = h[last]
        image[c, 1:4] = C[last]
        image[c, 4] = 1.0
        source[c] = S[last]
    return HeightMap(grid, image.reshape(H, W, -1), source.reshape(H, W))
