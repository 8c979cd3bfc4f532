"""Reachability and capability maps (Zacharias et al.; seed 002 §III.C), in the arm's base frame.

Built offline by forward sampling: many seeded random configurations within the joint
limits go through the batched kinematics. Each tool pose marks a voxel (default 5 cm) and
the bin of its approach direction (the tool's z, binned on a Fibonacci sphere); the voxel
is that of the *wrist point*, the point on the approach axis nearest the last joint's
origin (``p - wrist * a``), not of the tool point. The roll about the approach does not
move the wrist point, and a direction bin 25 deg wide, which smears the tool point of a
22 cm tool over 9 cm, does not smear it either.

A pose is reachable when the wrist voxel was hit in each of the bins nearest its approach
(``ReachMap.NEAREST``), and so were the neighbouring voxels on the sides of the half-voxel
the wrist point lies in: the hits mark every voxel the reachable set touches, and the
neighbours' test erodes that dilation back by half a voxel. The queries use these rules
baked into a grid of half-size voxels. A tool voxel's capability index is the share of the
bins' directions reachable from its centre. Maps are versioned ``.npz`` files of the hits
that carry a hash of the arm's description, so a map of another arm is refused; queries
are batched.
"""

from __future__ import annotations

import hashlib
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from autograsp.errors import AutograspError, ConfigError
from autograsp.spatial import Pose

VERSION = 2
DEFAULT_SAMPLES = 64_000_000


class MapError(AutograspError):
    """A reachability map file that does not fit the arm or the format."""


def fibonacci_sphere(n: int) -> np.ndarray:
    """``n`` nearly uniform unit vectors."""
    i = np.arange(n) + 0.5
    phi = np.arccos(1 - 2 * i / n)
    theta = np.pi * (1 + 5**0.5) * i
    return np.stack([np.cos(theta) * np.sin(phi), np.sin(theta) * np.sin(phi), np.cos(phi)], 1)


def arm_hash(chain) -> str:
    """Hash of what the map depends on: the chain's geometry, axes, limits and tool."""
    h = hashlib.sha256()
    for a in (*chain.R_fix, *chain.p_fix, chain.axis, chain.jpos, chain.limits, chain.R_tip, chain.p_tip):
        h.update(np.ascontiguousarray(np.round(np.asarray(a, dtype=float), 9)).tobytes())
    return h.hexdigest()[:16]


class DirectionTable:
    """Nearest of a set of unit directions, exactly as ``argmax(a @ dirs.T)``, through a
    table over the octahedral map of the sphere: a direction scaled to ``|a|_1 = 1`` lies on
    the octahedron ``|x| + |y| + |z| = 1``, and its (x, y) falls in a cell of an ``n`` x
    ``n`` grid, one grid per hemisphere. On each face of the octahedron (a plane) each
    direction's region, a convex cone, is a convex polygon, and the axes are grid lines, so
    a cell whose four corners, taken on the plane of its face, fall in one region lies
    inside it; only the queries in cells that a boundary crosses take the dot products.
    With ``k`` > 1 (at most 64 directions) a second table gives, per cell, the set of the
    ``k`` nearest directions as a bit mask where that set is the same over the whole cell
    (its region is a convex cone too), else ``AMBIGUOUS``. The tables are small (2 n^2
    entries), so the lookups stay in the cache."""

    AMBIGUOUS = np.uint64(0)  # no set is empty

    def __init__(self, dirs: np.ndarray, n: int = 512, k: int = 1) -> None:
        if n % 2:
            raise ConfigError(f"direction table: the grid size must be even (the axes are grid lines); got {n}")
        self.dirs = np.asarray(dirs, dtype=float)
        self.k = k
        self._build_lut(n)

    def _cells(self, a: np.ndarray) -> np.ndarray:
        n = self._lut_res
        scale = (n / 2) / (np.abs(a) @ np.ones(3))
        x = a[:, 0] * scale
        x += n / 2  # in [0, n]
        y = a[:, 1] * scale
        y += n / 2
        np.minimum(x, n - 1, out=x)
        np.minimum(y, n - 1, out=y)
        idx = x.astype(np.int64)  # >= 0: truncation is the floor
        idx *= n
        idx += y.astype(np.int64)
        idx += (a[:, 2] < 0) * (n * n)  # the lower hemisphere's grid
        return idx

    def _bins(self, a: np.ndarray, idx: np.ndarray) -> np.ndarray:
        d = self._lut[idx].astype(np.int64)
        amb = np.flatnonzero(d == self._AMBIGUOUS)
        if len(amb):
            d[amb] = np.argmax(a[amb] @ self.dirs.T, axis=1)
        return d

    def __call__(self, a: np.ndarray) -> np.ndarray:
        return self._bins(a, self._cells(a))

    def lookup(self, a: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The k-nearest sets' masks (N,) (``AMBIGUOUS`` where the table cannot say), and
        for those rows (indices, second array) their nearest bins (third)."""
        idx = self._cells(a)
        sets = self._set_masks[self._set_lut[idx]]
        rows = np.flatnonzero(sets == self.AMBIGUOUS)
        return sets, rows, self._bins(a[rows], idx[rows])

    def _build_lut(self, n: int) -> None:
        """Per hemisphere and quadrant, the bin (and the k-nearest set) at the corners of
        the quadrant's cells on its face's plane, and whether a cell's corners disagree."""
        h = n // 2
        D = len(self.dirs)
        dtype = np.uint8 if D < 255 else np.uint16
        self._AMBIGUOUS = np.iinfo(dtype).max
        lut = np.zeros((2, n, n), dtype=dtype)
        sets = np.zeros((2, n, n), dtype=np.uint64)
        weights = np.left_shift(np.uint64(1), np.arange(min(D, 64), dtype=np.uint64))
        g = np.linspace(0.0, 1.0, h + 1)  # |x| or |y| at a quadrant's corners
        X, Y = np.meshgrid(g, g, indexing="ij")
        for hemi, sz in ((0, 1.0), (1, -1.0)):
            for sx in (1.0, -1.0):
                for sy in (1.0, -1.0):
                    C = np.stack([sx * X, sy * Y, sz * (1.0 - X - Y)], -1).reshape(-1, 3)
                    dots = C @ self.dirs.T
                    B = np.argmax(dots, axis=1).reshape(h + 1, h + 1)
                    amb = np.zeros((h, h), dtype=bool)
                    for di in (0, 1):
                        for dj in (0, 1):
                            amb |= B[di:h + di, dj:h + dj] != B[:h, :h]
                    cells = np.where(amb, self._AMBIGUOUS, B[:h, :h]).astype(dtype)
                    if self.k > 1:
                        top = np.argpartition(-dots, self.k - 1, axis=1)[:, : self.k]
                        S = weights[top].sum(1, dtype=np.uint64).reshape(h + 1, h + 1)
                        same = np.ones((h, h), dtype=bool)
                        for di in (0, 1):
                            for dj in (0, 1):
                                same &= S[di:h + di, dj:h + dj] == S[:h, :h]
                        cell_sets = np.where(same, S[:h, :h], np.uint64(0))
                    # Cell (i, j) of the quadrant: |x| from g[i] to g[i + 1]; on the grid,
                    # x = sx |x| counts from the centre column outwards.
                    rows = slice(h, n) if sx > 0 else slice(h - 1, None, -1)
                    cols = slice(h, n) if sy > 0 else slice(h - 1, None, -1)
                    lut[hemi, rows, cols] = cells
                    if self.k > 1:
                        sets[hemi, rows, cols] = cell_sets
        self._lut_res, self._lut = n, lut.reshape(-1)
        self._set_masks = np.zeros(1, dtype=np.uint64)
        self._set_lut = np.zeros(lut.size, dtype=np.uint16)
        if self.k > 1:
            masks, inv = np.unique(sets.reshape(-1), return_inverse=True)
            if masks[0] != 0:  # index 0 is the ambiguous marker
                masks, inv = np.r_[np.uint64(0), masks], inv + 1
            self._set_masks, self._set_lut = masks.astype(np.uint64), inv.astype(np.uint16)

    @property
    def _lut_ambiguous(self) -> np.ndarray:
        return self._lut == self._AMBIGUOUS


class _Grid:
    """A padded voxel grid's index arithmetic: voxel (0, 0, 0)'s corner at ``origin``, edge
    ``h``, ``shape`` voxels; the border voxels hold nothing, so an index clipped into the
    grid needs no separate test. Where the origin is a whole number of voxels and the grid
    a cube (as built), ``floor(p / h)`` is clipped to one scalar range."""

    def __init__(self, origin: np.ndarray, h: float, shape) -> None:
        shape = np.asarray(shape, dtype=float)
        self.origin, self.inv = origin, 1.0 / h
        k = np.round(origin / h)
        self.top = shape - 1
        self.strides = np.array([shape[1] * shape[2], shape[2], 1.0])
        self.cube = bool(np.allclose(origin / h, k, atol=1e-9) and np.all(k == k[0]) and np.all(shape == shape[0]))
        self.lo, self.hi = float(k[0]), float(k[0] + self.top[0])
        self.shift = float(k[0] * self.strides.sum())


@dataclass
class ReachMap:
    """A pose (tool position p, approach a) is reachable when the voxel of its wrist point
    ``w = p - wrist * a`` was hit by the samples in each of the ``NEAREST`` direction bins
    nearest to a, and so was each neighbouring voxel across the faces nearest to w (one per
    axis: the side of the voxel's centre that w lies on). A bin is hit when some sampled
    pose in the voxel had its approach anywhere in the bin, so one bin and one voxel alone
    say "reachable" for a whole 5 cm x 25 deg cell that is reachable only in part; asking
    for the neighbouring bins and voxels too erodes that back (on random poses against IK,
    agreement 0.91 for the tool point and one bin, 0.96 with three bins, 0.97 for the wrist
    point, eroded). The capability index of a tool voxel is the share of the bins' own
    directions reachable by that rule from its centre."""

    origin: np.ndarray  # base-frame position of voxel (0, 0, 0)'s corner [m]
    voxel: float
    hits: np.ndarray  # (nx, ny, nz, D) bool: some sample's wrist point hit direction bin d in the voxel
    dirs: np.ndarray  # (D, 3) approach-direction bins (base frame)
    arm: str  # arm_hash
    samples: int
    wrist: float = 0.0  # the tool point's distance from the wrist point along the approach [m]
    NEAREST = 3

    @property
    def capability(self) -> np.ndarray:
        """Capability index (nx, ny, nz) of the tool voxels of the hits' grid."""
        return self._capability()[1]

    def query(self, positions_B: np.ndarray, approaches_B: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Reachable (N,) and the tool voxel's capability index (N,) for tool positions and
        approach directions in the base frame."""
        p = np.atleast_2d(np.asarray(positions_B, dtype=float))
        a = np.atleast_2d(np.asarray(approaches_B, dtype=float))
        reach = self._reachable(p, a)
        counts = self._capability()[0]  # per tool voxel, the number of bins reachable: small to gather
        return reach, counts[self._cells(p, self._cap_grid)] * (1.0 / len(self.dirs))

    @staticmethod
    def _cells(p, grid):
        """Flat indices of the voxels of points (N, 3) in a padded grid (``_Grid``)."""
        if grid.cube:  # one scalar range for every axis: no broadcasting over the 3 columns
            f = p * grid.inv
            np.floor(f, out=f)
            np.clip(f, grid.lo, grid.hi, out=f)
            return (f @ grid.strides - grid.shift).astype(np.int64)
        f = (p - grid.origin) * grid.inv
        np.floor(f, out=f)
        np.clip(f, 0.0, grid.top, out=f)
        return (f @ grid.strides).astype(np.int64)

    def _reachable(self, p: np.ndarray, a: np.ndarray) -> np.ndarray:
        w = p - self.wrist * a if self.wrist else p
        cell = self._cells(w, self._grid)
        if self._bits is None:  # more than 64 directions: the exact nearest bins, by dot products
            near = np.argpartition(-(a @ self.dirs.T), self.NEAREST - 1, axis=1)[:, : self.NEAREST]
            byte = self._bytes[cell[:, None], near >> 3]
            return np.all((byte >> (near & 7).astype(np.uint8)) & 1, axis=1)
        sets, rows, d = self._table.lookup(a)
        # One 64-bit word per voxel, direction bin d its bit d. The table gives the nearest
        # bins' set for most directions; for the rest: every bin in the ring round the
        # nearest one hit, reachable (the next nearest lie in the ring); the nearest one not
        # hit, not; in between, the dot products decide.
        word = self._bits[cell]
        reach = (word & sets) == sets
        if len(rows):
            w = word[rows]
            ring = self._ring_mask[d]
            sure = (w & ring) == ring
            reach[rows] = sure
            unsure = rows[~sure & ((w >> d.astype(np.uint64)) & np.uint64(1)).astype(bool)]
            if len(unsure):
                # The nearest bins are all hit when at least NEAREST bins lie nearer than the
                # nearest bin that is not hit.
                dots = a[unsure] @ self.dirs.T
                unhit = ((word[unsure, None] >> self._shifts) & np.uint64(1)) == 0
                closest_unhit = np.where(unhit, dots, -np.inf).max(axis=1)
                reach[unsure] = (dots > closest_unhit[:, None]).sum(axis=1) >= self.NEAREST
        return reach

    def direction_bins(self, a: np.ndarray) -> np.ndarray:
        """The nearest direction bin (N,) of each approach (N, 3): ``argmax(a @ dirs.T)``."""
        return self._table(a)

    def query_world(self, X_WB: Pose, positions_W: np.ndarray, approaches_W: np.ndarray):
        """The same for world-frame poses, the base at ``X_WB``."""
        R = X_WB.rotation
        return self.query((np.atleast_2d(positions_W) - X_WB.pos) @ R, np.atleast_2d(approaches_W) @ R)

    def __post_init__(self) -> None:
        D = len(self.dirs)
        n = np.array(self.hits.shape[:3])
        # The query grid: half-size voxels, each the AND of its voxel's hits and those of
        # the three neighbours across the faces it touches (bits packed, bin d bit d), with
        # a border of nothing, so that a clipped index of a position outside the map needs
        # no separate test.
        packed = np.packbits(self.hits, axis=3, bitorder="little")
        P = np.pad(packed, ((1, 1), (1, 1), (1, 1), (0, 0)))
        inner = P[1:-1, 1:-1, 1:-1]
        fine = np.zeros((*(2 * n + 2), packed.shape[3]), dtype=np.uint8)
        for sx in (0, 1):
            for sy in (0, 1):
                for sz in (0, 1):
                    fine[1 + sx:-1:2, 1 + sy:-1:2, 1 + sz:-1:2] = (
                        inner & P[2 * sx:2 * sx + n[0], 1:-1, 1:-1] & P[1:-1, 2 * sy:2 * sy + n[1], 1:-1]
                        & P[1:-1, 1:-1, 2 * sz:2 * sz + n[2]])
        self._grid = _Grid(np.asarray(self.origin, dtype=float) - self.voxel / 2, self.voxel / 2, fine.shape[:3])
        self._cap_grid = _Grid(np.asarray(self.origin, dtype=float) - self.voxel, self.voxel, tuple(n + 2))
        self._cap: tuple[np.ndarray, np.ndarray] | None = None
        self._bits = None
        self._bytes = fine.reshape(-1, fine.shape[3])
        if D <= 64:
            words = np.zeros((len(self._bytes), 8), dtype=np.uint8)
            words[:, : self._bytes.shape[1]] = self._bytes
            self._bits = words.view("<u8").reshape(-1).astype(np.uint64)
            weights = np.left_shift(np.uint64(1), np.arange(D, dtype=np.uint64))
            self._shifts = np.arange(D, dtype=np.uint64)
            # The ring round each bin that holds the next nearest bins of every direction in
            # it: its neighbours' neighbours (the k-th nearest site neighbours one of the
            # nearer ones). Neighbours: the bins whose cells touch, found by sampling.
            probe = fibonacci_sphere(1000 * D)
            near2 = np.argsort(-(probe @ self.dirs.T), axis=1)[:, :2]
            adj = np.zeros((D, D), dtype=bool)
            adj[near2[:, 0], near2[:, 1]] = adj[near2[:, 1], near2[:, 0]] = True
            adj |= np.eye(D, dtype=bool)
            two = (adj.astype(int) @ adj.astype(int)) > 0
            self._ring_mask = (two.astype(np.uint64) * weights).sum(1, dtype=np.uint64)
        self._table = DirectionTable(self.dirs, k=self.NEAREST if D <= 64 else 1)

    def _capability(self) -> tuple[np.ndarray, np.ndarray]:
        """Per tool voxel, the number of the bins' own directions reachable from its centre
        by the query's rule, flat with a border of zeros, and the capability index as a
        grid; computed the first time it is asked for."""
        if self._cap is None:
            n = self.hits.shape[:3]
            idx = np.stack(np.meshgrid(*(np.arange(k) for k in n), indexing="ij"), -1).reshape(-1, 3)
            centres = np.asarray(self.origin, dtype=float) + (idx + 0.5) * self.voxel
            D = len(self.dirs)
            count: np.ndarray = np.zeros(len(centres), dtype=np.uint8 if D < 256 else np.uint16)
            for d in range(D):
                count += self._reachable(centres, np.broadcast_to(self.dirs[d], centres.shape))
            grid = count.reshape(n)
            self._cap = (np.pad(grid, 1).reshape(-1), grid / D)
        return self._cap

    # --- files ----------------------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(".part.npz")
        np.savez_compressed(tmp, version=VERSION, origin=self.origin, voxel=self.voxel, hits=np.packbits(self.hits, axis=3),
                            n_dirs=self.dirs.shape[0], dirs=self.dirs, arm=self.arm, samples=self.samples,
                            wrist=self.wrist)
        os.replace(tmp, path)
        return path

    @classmethod
    def load(cls, path: str | Path, expected_arm: str | None = None) -> ReachMap:
        try:
            f = np.load(path, allow_pickle=False)
        except (OSError, ValueError) as err:
            raise MapError(f"reachability map {path}: cannot read it ({err})") from None
        if int(f["version"]) != VERSION:
            raise MapError(f"reachability map {path}: format version {int(f['version'])}; this autograsp reads {VERSION}")
        arm = str(f["arm"])
        if expected_arm is not None and arm != expected_arm:
            raise MapError(f"reachability map {path} was built for arm {arm}, not this arm ({expected_arm}); "
                           "rebuild it with `autograsp reach build`")
        n = int(f["n_dirs"])
        hits = np.unpackbits(f["hits"], axis=3, count=n).astype(bool)
        return cls(f["origin"], float(f["voxel"]), hits, f["dirs"], arm, int(f["samples"]), float(f["wrist"]))


def wrist_offset(chain) -> float:
    """Distance along the tool's approach from the wrist point (the point of the approach
    axis nearest the last joint's origin) to the tool point: the projection of the tool's
    offset in the last link onto the approach. For a tool on the last joint's axis the
    wrist point stays put as that joint turns."""
    return float(np.asarray(chain.p_tip, dtype=float) @ np.asarray(chain.R_tip, dtype=float)[:, 2])


def build(chain, voxel: float = 0.05, n_dirs: int = 64, samples: int = DEFAULT_SAMPLES, seed: int = 0,
          batch: int = 50_000, progress: bool = False) -> ReachMap:
    """Forward-sample a map of ``chain`` in its base frame (the chain's base set to identity)."""
    if not voxel > 0 or n_dirs < 6 or samples < batch // 10:
        raise ConfigError(f"reach map: voxel > 0 m, at least 6 directions and enough samples are needed; "
                          f"got voxel={voxel}, n_dirs={n_dirs}, samples={samples}")
    from tqdm import tqdm

    base = Pose.from_pos_mat(chain.base_p, chain.base_R)
    chain.set_base(Pose(np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0])))
    try:
        reach = sum(np.linalg.norm(p) for p in chain.p_fix) + np.linalg.norm(chain.p_tip)
        origin = -np.full(3, np.ceil(reach / voxel) * voxel)
        shape = (int(2 * np.ceil(reach / voxel)),) * 3
        dirs = fibonacci_sphere(n_dirs)
        table = DirectionTable(dirs)
        wrist = wrist_offset(chain)
        hits = np.zeros(shape + (n_dirs,), dtype=bool)
        rng = np.random.default_rng(seed)
        for _ in tqdm(range(max(1, samples // batch)), desc="reach map", disable=not progress):
            f = chain.fk(chain.random(rng, batch))
            a = f.R[:, :, 2]
            ijk = np.floor((f.p - wrist * a - origin) / voxel).astype(np.int64)
            ok = np.all((ijk >= 0) & (ijk < np.array(shape)), 1)
            d = table(a)
            i, j, k = ijk[ok].T
            hits[i, j, k, d[ok]] = True
    finally:
        chain.set_base(base)
    return ReachMap(origin, voxel, hits, dirs, arm_hash(chain), samples, wrist)


def cache_path(chain, voxel: float, n_dirs: int, samples: int = DEFAULT_SAMPLES) -> Path:
    root = Path(os.environ.get("AUTOGRASP_CACHE", Path.home() / ".cache" / "autograsp"))
    name = f"{arm_hash(chain)}_v{int(round(voxel * 1000))}mm_d{n_dirs}_s{samples // 1000}k_f{VERSION}.npz"
    return root / "reach" / name


def load_or_build(chain, voxel: float = 0.05, n_dirs: int = 64, samples: int = DEFAULT_SAMPLES,
                  progress: bool = False) -> ReachMap:
    """The cached map of this arm, built (and cached) the first time."""
    path = cache_path(chain, voxel, n_dirs, samples)
    if path.exists():
        return ReachMap.load(path, arm_hash(chain))
    m = build(chain, voxel, n_dirs, samples, progress=progress)
    m.save(path)
    return m
