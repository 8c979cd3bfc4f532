"""Reachability and capability maps (Zacharias et al.; seed 002 §III.C), in the arm's base frame.

Built offline by forward sampling: many seeded random configurations within the joint
limits go through the batched kinematics; each tool pose marks its voxel (default 5 cm)
and the bin of its approach direction (the tool's z, binned on a Fibonacci sphere). A
pose is reachable when its voxel was hit in each of the bins nearest its approach
(``ReachMap.NEAREST``); a voxel's capability index is the share of the bins' directions
reachable there. Maps are versioned ``.npz`` files of the hits that carry a hash of the
arm's description, so a map of another arm is refused; queries are batched.
"""

from __future__ import annotations

import hashlib
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from autograsp.errors import AutograspError, ConfigError
from autograsp.spatial import Pose

VERSION = 1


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
    table over a grid of the cube [-1, 1]^3: each direction's region is a convex cone, so
    a grid cell whose eight corners fall in one region lies inside it; only the queries in
    cells that a boundary crosses take the dot products. With ``k`` > 1 (at most 64
    directions) a second table gives, per cell, the set of the ``k`` nearest directions as
    a bit mask where that set is the same over the whole cell (its region is a convex cone
    too), else ``AMBIGUOUS``."""

    AMBIGUOUS = np.uint64(0)  # no set is empty

    def __init__(self, dirs: np.ndarray, n: int = 192, k: int = 1) -> None:
        self.dirs = np.asarray(dirs, dtype=float)
        self.k = k
        self._build_lut(n)

    def _cells(self, a: np.ndarray) -> np.ndarray:
        n = self._lut_res
        u = a * (1.0 / np.sqrt(np.einsum("ij,ij->i", a, a)))[:, None]
        c = np.floor((u + 1.0) * (n / 2))
        np.minimum(c, n - 1, out=c)
        return (c @ np.array([n * n, n, 1.0])).astype(np.int64)  # flat cell index (exact: small integers)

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
        """The tables: the bin (and the k-nearest set) at each grid cell's corner (0, 0, 0),
        and whether the cell's corners disagree. Only the corners near the unit sphere are
        computed (those of every cell a unit vector can fall in); the other cells are
        marked ambiguous, so a query there still gets the exact answer."""
        h = 2.0 / n
        g = np.linspace(-1.0, 1.0, n + 1)
        B = np.full((n + 1,) * 3, -1, dtype=np.int16)
        S = np.zeros((n + 1,) * 3, dtype=np.uint64) if self.k > 1 else None
        weights = np.left_shift(np.uint64(1), np.arange(min(len(self.dirs), 64), dtype=np.uint64))
        for a in range(n + 1):  # one slab of corners at a time
            Y, Z = np.meshgrid(g, g, indexing="ij")
            r = np.sqrt(g[a] ** 2 + Y**2 + Z**2)
            near = np.abs(r - 1.0) <= 1.8 * h
            if near.any():
                C = np.stack([np.full(near.sum(), g[a]), Y[near], Z[near]], 1)
                dots = C @ self.dirs.T
                B[a][near] = np.argmax(dots, axis=1)
                if S is not None:
                    top = np.argsort(-dots, axis=1)[:, : self.k]
                    S[a][near] = weights[top].sum(1, dtype=np.uint64)
        c = B[:-1, :-1, :-1]
        amb = c < 0
        for dx in (0, 1):
            for dy in (0, 1):
                for dz in (0, 1):
                    amb |= B[dx:n + dx, dy:n + dy, dz:n + dz] != c
        # One small table (cache-friendly): the bin, or the marker where the corners disagree.
        dtype = np.uint8 if len(self.dirs) < 255 else np.uint16
        self._AMBIGUOUS = np.iinfo(dtype).max
        lut = np.where(amb, self._AMBIGUOUS, np.maximum(c, 0)).astype(dtype)
        self._lut_res, self._lut = n, lut.reshape(-1)
        self._set_masks = np.zeros(1, dtype=np.uint64)
        self._set_lut = np.zeros(lut.size, dtype=np.uint16)
        if S is not None:
            cs = S[:-1, :-1, :-1]
            same = cs != 0
            for dx in (0, 1):
                for dy in (0, 1):
                    for dz in (0, 1):
                        same &= S[dx:n + dx, dy:n + dy, dz:n + dz] == cs
            masks, inv = np.unique(np.where(same, cs, 0).reshape(-1), return_inverse=True)
            if masks[0] != 0:  # index 0 is the ambiguous marker
                masks, inv = np.r_[np.uint64(0), masks], inv + 1
            self._set_masks, self._set_lut = masks.astype(np.uint64), inv.astype(np.uint16)

    @property
    def _lut_ambiguous(self) -> np.ndarray:
        return self._lut == self._AMBIGUOUS


@dataclass
class ReachMap:
    """A pose (position p, approach a) is reachable when the voxel of p was hit by the
    samples in each of the ``NEAREST`` direction bins nearest to a. A bin is hit when
    some sampled pose in the voxel had its approach anywhere in the bin, so one bin alone
    says "reachable" for a whole 5 cm x 25 deg cell that is reachable only in part;
    asking for the neighbouring bins too erodes that back (on random poses against IK,
    agreement 0.91 with one bin, 0.95 with three). The capability index of a voxel is the
    share of the bins' own directions that are reachable by that rule."""

    origin: np.ndarray  # base-frame position of voxel (0, 0, 0)'s corner [m]
    voxel: float
    hits: np.ndarray  # (nx, ny, nz, D) bool: some sample hit direction bin d in the voxel
    dirs: np.ndarray  # (D, 3) approach-direction bins (base frame)
    arm: str  # arm_hash
    samples: int
    NEAREST = 3

    @property
    def capability(self) -> np.ndarray:
        return self._cap

    def query(self, positions_B: np.ndarray, approaches_B: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Reachable (N,) and the voxel's capability index (N,) for tool positions and
        approach directions in the base frame."""
        p = np.atleast_2d(np.asarray(positions_B, dtype=float))
        a = np.atleast_2d(np.asarray(approaches_B, dtype=float))
        # Voxel coordinates in the padded grid; anything outside lands on its empty border.
        f = np.floor((p - self._pad_origin) * (1.0 / self.voxel))
        np.maximum(f, 0.0, out=f)
        np.minimum(f, self._pad_max, out=f)
        cell = (f @ self._pad_strides).astype(np.int64)
        if self._bits is None:  # more than 64 directions: the exact nearest bins, by dot products
            near = np.argpartition(-(a @ self.dirs.T), self.NEAREST - 1, axis=1)[:, : self.NEAREST]
            reach = np.all(self._hits_flat[cell[:, None] * self.hits.shape[3] + near], axis=1)
            return reach, self._cap_flat[cell]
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
        return reach, self._cap_flat[cell]

    def direction_bins(self, a: np.ndarray) -> np.ndarray:
        """The nearest direction bin (N,) of each approach (N, 3): ``argmax(a @ dirs.T)``."""
        return self._table(a)

    def query_world(self, X_WB: Pose, positions_W: np.ndarray, approaches_W: np.ndarray):
        """The same for world-frame poses, the base at ``X_WB``."""
        R = X_WB.rotation
        return self.query((np.atleast_2d(positions_W) - X_WB.pos) @ R, np.atleast_2d(approaches_W) @ R)

    def __post_init__(self) -> None:
        D = len(self.dirs)
        cos = self.dirs @ self.dirs.T
        order = np.argsort(-cos, axis=1, kind="stable")  # each bin's bins, nearest first (itself)
        own = order[:, : self.NEAREST]  # the bins nearest to each bin's own direction
        # The query tables carry a one-voxel border of nothing, so that a clipped index of
        # a position outside the map needs no separate test.
        padded = np.pad(self.hits, ((1, 1), (1, 1), (1, 1), (0, 0)))
        self._pad_origin = np.asarray(self.origin, dtype=float) - self.voxel
        self._pad_max = np.array(padded.shape[:3], dtype=float) - 1
        self._pad_strides = np.array([padded.shape[1] * padded.shape[2], padded.shape[2], 1.0])
        self._hits_flat = padded.reshape(-1)
        flat = padded.reshape(-1, D)
        cap = np.mean(np.all(flat[:, own], axis=2), axis=1)
        self._cap_flat = cap
        self._cap = cap.reshape(padded.shape[:3])[1:-1, 1:-1, 1:-1]
        self._bits = None
        if D <= 64:
            weights = np.left_shift(np.uint64(1), np.arange(D, dtype=np.uint64))
            self._bits = (flat.astype(np.uint64) * weights).sum(1, dtype=np.uint64)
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

    # --- files ----------------------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(".part.npz")
        np.savez_compressed(tmp, version=VERSION, origin=self.origin, voxel=self.voxel, hits=np.packbits(self.hits, axis=3),
                            n_dirs=self.dirs.shape[0], dirs=self.dirs, arm=self.arm, samples=self.samples)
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
        return cls(f["origin"], float(f["voxel"]), hits, f["dirs"], arm, int(f["samples"]))


def build(chain, voxel: float = 0.05, n_dirs: int = 64, samples: int = 32_000_000, seed: int = 0,
          batch: int = 50_000, progress: bool = False) -> ReachMap:
    """Forward-sample a map of ``chain`` in its base frame (the chain's base set to identity)."""
    if not voxel > 0 or n_dirs < 6 or samples < batch // 10:
        raise ConfigError(f"reach map: voxel > 0 m, at least 6 directions and enough samples are needed; "
                          f"got voxel={voxel}, n_dirs={n_dirs}, samples={samples}")
    from tqdm import tqdm

    base = Pose.from_pos_mat(chain.base_p, chain.base_R)
    chain.set_base(Pose(np.zeros(3), (1.0, 0.0, 0.0, 0.0)))
    try:
        reach = sum(np.linalg.norm(p) for p in chain.p_fix) + np.linalg.norm(chain.p_tip)
        origin = -np.full(3, np.ceil(reach / voxel) * voxel)
        shape = (int(2 * np.ceil(reach / voxel)),) * 3
        dirs = fibonacci_sphere(n_dirs)
        table = DirectionTable(dirs)
        hits = np.zeros(shape + (n_dirs,), dtype=bool)
        rng = np.random.default_rng(seed)
        for _ in tqdm(range(max(1, samples // batch)), desc="reach map", disable=not progress):
            f = chain.fk(chain.random(rng, batch))
            ijk = np.floor((f.p - origin) / voxel).astype(np.int64)
            ok = np.all((ijk >= 0) & (ijk < np.array(shape)), 1)
            d = table(f.R[:, :, 2])
            i, j, k = ijk[ok].T
            hits[i, j, k, d[ok]] = True
    finally:
        chain.set_base(base)
    return ReachMap(origin, voxel, hits, dirs, arm_hash(chain), samples)


def cache_path(chain, voxel: float, n_dirs: int, samples: int = 32_000_000) -> Path:
    root = Path(os.environ.get("AUTOGRASP_CACHE", Path.home() / ".cache" / "autograsp"))
    return root / "reach" / f"{arm_hash(chain)}_v{int(round(voxel * 1000))}mm_d{n_dirs}_s{samples // 1000}k.npz"


def load_or_build(chain, voxel: float = 0.05, n_dirs: int = 64, samples: int = 32_000_000,
                  progress: bool = False) -> ReachMap:
    """The cached map of this arm, built (and cached) the first time."""
    path = cache_path(chain, voxel, n_dirs, samples)
    if path.exists():
        return ReachMap.load(path, arm_hash(chain))
    m = build(chain, voxel, n_dirs, samples, progress=progress)
    m.save(path)
    return m
