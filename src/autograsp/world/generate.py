"""Seeded, procedurally generated object series (seed 003's known / unknown / misc sets).

Every object is one closed (watertight) triangle mesh, written as an OBJ, with a mass, a
friction coefficient, a colour and a category, listed in an ``objects.yaml`` that
``--objects`` reads. The meshes go through the same import as a user's (``world.mesh``):
concave ones are decomposed by CoACD there, resting poses come from the mesh's stable
poses. Composites are unions of primitives (manifold3d via trimesh), so a hammer is one
surface, not overlapping parts.

Categories and what they hold (sizes 1-25 cm, masses 5 g-1.5 kg):
- household: bottles, cups (with and without a handle), jars, bowls (solids of revolution
  from random profiles), boxes with rounded edges, convex and concave blobs;
- tools: a handle (round, square, oval or hexagonal section) with a head: hammers,
  spatulas, wrenches, drills, brushes, screwdrivers;
- components: nuts, L, T and U profiles, thin plates, pins, rings.

Series: ``known`` (15 objects, the only ones a learned part may train on), ``unknown``
(45) and ``misc`` (40). A series is a function of its name and the seed: the same seed
gives the same files, byte for byte. ``known`` and ``unknown`` take the categories in turn;
``misc`` draws them at random and its objects from wider ranges (blobs and random
composites more often).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from autograsp.errors import ConfigError, UnknownNameError
from autograsp.spatial import BOX_SIGNS

SERIES = {"known": 15, "unknown": 45, "misc": 40}
_SERIES_ID = {"known": 1, "unknown": 2, "misc": 3}
CATEGORIES = ("household", "tools", "components")
MASS_RANGE = (0.005, 1.5)  # [kg]
MAX_SIZE = 0.25  # [m] the largest extent of any object
SECTIONS = 20  # facets round a solid of revolution


@dataclass(frozen=True)
class Generated:
    """One generated object: its mesh (object frame, z up as generated) and properties."""

    name: str
    category: str
    subtype: str
    vertices: np.ndarray  # (V, 3) [m]
    faces: np.ndarray  # (F, 3)
    mass: float  # [kg]
    friction: float
    rgba: tuple[float, float, float, float]

    @property
    def extents(self) -> np.ndarray:
        return self.vertices.max(0) - self.vertices.min(0)


# --- mesh helpers ------------------------------------------------------------------------
def _tm():
    import trimesh

    return trimesh


def _union(meshes: list):
    if len(meshes) == 1:
        return meshes[0]
    return _tm().boolean.union(meshes, engine="manifold")


def _difference(a, b):
    return _tm().boolean.difference([a, b], engine="manifold")


def _box(extents, pos=(0.0, 0.0, 0.0)):
    m = _tm().creation.box(extents=list(extents))
    m.apply_translation(pos)
    return m


def _cyl(radius: float, height: float, pos=(0.0, 0.0, 0.0), axis: str = "z", sections: int = SECTIONS):
    m = _tm().creation.cylinder(radius=radius, height=height, sections=sections)
    if axis != "z":
        R = np.eye(4)
        R[:3, :3] = {"x": [[0, 0, 1], [0, 1, 0], [-1, 0, 0]], "y": [[1, 0, 0], [0, 0, 1], [0, -1, 0]]}[axis]
        m.apply_transform(R)
    m.apply_translation(pos)
    return m


def _revolve(profile: list[tuple[float, float]]):
    """A solid of revolution about z from a closed (r, z) profile that starts and ends on
    the axis."""
    return _tm().creation.revolve(np.array(profile, dtype=float), sections=SECTIONS)


def _hull(points: np.ndarray):
    return _tm().convex.convex_hull(points)


def _rounded_box(extents, radius: float):
    """The convex hull of spheres at the corners of a box shrunk by ``radius``."""
    half = np.maximum(np.asarray(extents, dtype=float) / 2 - radius, 1e-4)
    ball = _tm().creation.icosphere(subdivisions=1, radius=radius).vertices
    corners = BOX_SIGNS * half
    return _hull((corners[:, None, :] + ball[None]).reshape(-1, 3))


def _blob(rng: np.random.Generator, half_axes: np.ndarray, pos=(0.0, 0.0, 0.0)):
    d = rng.normal(size=(48, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    P = d * half_axes * rng.uniform(0.8, 1.0, size=(48, 1)) + np.asarray(pos)
    return _hull(P)


def _handle(rng: np.random.Generator, length: float, width: float, pos=(0.0, 0.0, 0.0)):
    """A handle along x of a random section: round, square, oval or hexagonal."""
    kind = str(rng.choice(["round", "square", "oval", "hex"]))
    if kind == "square":
        return _box((length, width, width), pos), kind
    if kind == "hex":
        return _cyl(width / 2, length, pos, axis="x", sections=6), kind
    m = _cyl(width / 2, length, axis="x", sections=16)
    if kind == "oval":
        m.apply_scale([1.0, 1.0, rng.uniform(0.6, 0.8)])
    m.apply_translation(pos)
    return m, kind


# --- household ---------------------------------------------------------------------------
def bottle(rng: np.random.Generator, k: float = 1.0):
    R, H = rng.uniform(0.025, 0.042) * k, rng.uniform(0.12, 0.24) * k
    rn = R * rng.uniform(0.35, 0.5)
    zs = H * rng.uniform(0.5, 0.68)
    zn = min(zs + (R - rn) * rng.uniform(0.8, 1.6), 0.9 * H)
    return _revolve([(0, 0), (R, 0), (R, zs), (rn, zn), (rn, H), (0, H)]), "bottle", 700.0


def cup(rng: np.random.Generator, k: float = 1.0):
    R, H = rng.uniform(0.03, 0.045) * k, rng.uniform(0.07, 0.12) * k
    wall, base = rng.uniform(0.003, 0.005), 0.006
    flare = rng.uniform(1.0, 1.15)
    body = _revolve([(0, 0), (R, 0), (R * flare, H), (R * flare - wall, H), (R - wall, base), (0, base)])
    if rng.uniform() < 0.5:
        return body, "cup", 2000.0
    t = rng.uniform(0.008, 0.012)  # the handle's section
    reach = rng.uniform(0.02, 0.03)
    x0 = R - 0.004
    z_lo, z_hi = 0.2 * H, 0.8 * H
    bars = [_box((reach + 0.004, t, t), (x0 + (reach + 0.004) / 2, 0, z)) for z in (z_lo, z_hi)]
    bars.append(_box((t, t, z_hi - z_lo + t), (x0 + reach, 0, (z_lo + z_hi) / 2)))
    return _union([body] + bars), "mug", 2000.0


def jar(rng: np.random.Generator, k: float = 1.0):
    R, H = rng.uniform(0.028, 0.045) * k, rng.uniform(0.06, 0.14) * k
    lid = rng.uniform(0.012, 0.02)
    return _revolve([(0, 0), (R, 0), (R, H - lid), (R * 1.04, H - lid), (R * 1.04, H), (0, H)]), "jar", 600.0


def bowl(rng: np.random.Generator, k: float = 1.0):
    R, H = rng.uniform(0.04, 0.06) * k, rng.uniform(0.03, 0.05) * k
    rb, wall = R * rng.uniform(0.5, 0.7), 0.004
    return _revolve([(0, 0), (rb, 0), (R, H), (R - wall, H), (rb - wall, wall), (0, wall)]), "bowl", 2000.0


def rounded_box(rng: np.random.Generator, k: float = 1.0):
    ext = np.array([rng.uniform(0.03, 0.09), rng.uniform(0.04, 0.2), rng.uniform(0.03, 0.18)]) * k
    r = min(rng.uniform(0.003, 0.012), 0.3 * float(ext.min()))
    return _rounded_box(ext, r), "rounded_box", 300.0


def blob(rng: np.random.Generator, k: float = 1.0):
    half = rng.uniform(0.015, 0.045, size=3) * k
    return _blob(rng, half), "convex_blob", 800.0


def concave_blob(rng: np.random.Generator, k: float = 1.0):
    n = int(rng.integers(2, 4))
    parts = []
    for i in range(n):
        half = rng.uniform(0.012, 0.03, size=3) * k
        pos = np.array([i * rng.uniform(0.025, 0.04), rng.uniform(-0.01, 0.01), 0.0]) * k
        parts.append(_blob(rng, half, pos))
    return _union(parts), "concave_blob", 800.0


# --- tools -------------------------------------------------------------------------------
def hammer(rng: np.random.Generator, k: float = 1.0):
    L, w = rng.uniform(0.18, 0.28) * k, rng.uniform(0.022, 0.032)
    h, _ = _handle(rng, L, w)
    head_len, sec = rng.uniform(0.08, 0.12) * k, rng.uniform(0.022, 0.032)
    head = _box((sec, head_len, sec), (L / 2, 0, 0)) if rng.uniform() < 0.5 else _cyl(sec / 2, head_len, (L / 2, 0, 0), "y")
    return _union([h, head]), "hammer", 1500.0


def spatula(rng: np.random.Generator, k: float = 1.0):
    L, w = rng.uniform(0.12, 0.2) * k, rng.uniform(0.018, 0.026)
    h, _ = _handle(rng, L, w)
    hl, hw, t = rng.uniform(0.05, 0.08) * k, rng.uniform(0.05, 0.08) * k, rng.uniform(0.003, 0.005)
    head = _box((hl, hw, t), (L / 2 + hl / 2 - 0.005, 0, -w / 2 + t / 2))
    return _union([h, head]), "spatula", 900.0


def wrench(rng: np.random.Generator, k: float = 1.0):
    L, w, t = rng.uniform(0.12, 0.22) * k, rng.uniform(0.012, 0.02), rng.uniform(0.005, 0.008)
    r = rng.uniform(0.014, 0.02)
    body = _union([_box((L, w, t)), _cyl(r, t, (L / 2, 0, 0)), _cyl(r * 0.9, t, (-L / 2, 0, 0))])
    jaw = _box((r * 1.6, r * 0.9, 3 * t), (L / 2 + r * 0.6, 0, 0))
    return _difference(body, jaw), "wrench", 7800.0


def drill(rng: np.random.Generator, k: float = 1.0):
    L, r = rng.uniform(0.15, 0.21) * k, rng.uniform(0.025, 0.033)
    hw, hd, hh = rng.uniform(0.028, 0.036), rng.uniform(0.035, 0.045), rng.uniform(0.08, 0.11) * k
    x_h = -L / 2 + hd / 2 + rng.uniform(0.01, 0.04)
    parts = [_cyl(r, L, axis="x"), _box((hd, hw, hh), (x_h, 0, -hh / 2)),
             _box((hd * 1.5, hw * 1.6, 0.03), (x_h, 0, -hh - 0.012)),
             _cyl(r * 0.35, 0.04, (L / 2 + 0.02, 0, 0), "x", sections=12)]
    return _union(parts), "drill", 900.0


def brush(rng: np.random.Generator, k: float = 1.0):
    L, w = rng.uniform(0.1, 0.18) * k, rng.uniform(0.016, 0.024)
    h, _ = _handle(rng, L, w)
    bl, bw, bh = rng.uniform(0.04, 0.08) * k, rng.uniform(0.03, 0.05), rng.uniform(0.012, 0.02)
    head = _box((bl, bw, bh), (L / 2 + bl / 2 - 0.005, 0, 0))
    bristles = _box((bl * 0.9, bw * 0.85, rng.uniform(0.01, 0.02)), (L / 2 + bl / 2 - 0.005, 0, -bh / 2 - 0.007))
    return _union([h, head, bristles]), "brush", 700.0


def screwdriver(rng: np.random.Generator, k: float = 1.0):
    Lh, w = rng.uniform(0.08, 0.12) * k, rng.uniform(0.022, 0.032)
    h, _ = _handle(rng, Lh, w)
    Ls, rs = rng.uniform(0.06, 0.12) * k, rng.uniform(0.003, 0.005)
    return _union([h, _cyl(rs, Ls + 0.01, (Lh / 2 + Ls / 2, 0, 0), "x", sections=10)]), "screwdriver", 1100.0


# --- components --------------------------------------------------------------------------
def nut(rng: np.random.Generator, k: float = 1.0):
    r = rng.uniform(0.007, 0.02) * k
    h = r * rng.uniform(0.6, 0.9)
    return _difference(_cyl(r, h, sections=6), _cyl(r * 0.5, 2 * h, sections=16)), "nut", 7800.0


def _profile(rng: np.random.Generator, shape: str, k: float):
    length = rng.uniform(0.02, 0.1) * k
    a, b = rng.uniform(0.015, 0.045) * k, rng.uniform(0.015, 0.045) * k
    t = rng.uniform(0.003, 0.007)
    if shape == "L":
        parts = [_box((length, a, t), (0, a / 2, t / 2)), _box((length, t, b), (0, t / 2, b / 2))]
    elif shape == "T":
        parts = [_box((length, a, t), (0, 0, b - t / 2)), _box((length, t, b), (0, 0, b / 2))]
    else:  # U
        parts = [_box((length, a, t), (0, 0, t / 2)), _box((length, t, b), (0, -a / 2 + t / 2, b / 2)),
                 _box((length, t, b), (0, a / 2 - t / 2, b / 2))]
    return _union(parts), f"{shape}_profile", 2700.0


def l_profile(rng, k=1.0):
    return _profile(rng, "L", k)


def t_profile(rng, k=1.0):
    return _profile(rng, "T", k)


def u_profile(rng, k=1.0):
    return _profile(rng, "U", k)


def plate(rng: np.random.Generator, k: float = 1.0):
    ext = (rng.uniform(0.03, 0.1) * k, rng.uniform(0.02, 0.07) * k, rng.uniform(0.004, 0.008))
    return _box(ext), "plate", 2700.0


def pin(rng: np.random.Generator, k: float = 1.0):
    r, L = rng.uniform(0.003, 0.006), rng.uniform(0.025, 0.08) * k
    parts = [_cyl(r, L, axis="x", sections=12)]
    if rng.uniform() < 0.5:  # a head
        parts.append(_cyl(r * 1.8, 0.004, (-L / 2, 0, 0), "x", sections=12))
    return _union(parts), "pin", 7800.0


def ring(rng: np.random.Generator, k: float = 1.0):
    R = rng.uniform(0.01, 0.035) * k
    h = rng.uniform(0.004, 0.015)
    return _difference(_cyl(R, h), _cyl(R * rng.uniform(0.5, 0.75), 2 * h)), "ring", 2700.0


def composite(rng: np.random.Generator, k: float = 1.0):
    """Two to four random primitives stuck together: objects of no kind."""
    parts = []
    for _ in range(int(rng.integers(2, 5))):
        pos = rng.uniform(-0.025, 0.025, size=3) * k
        pos[2] = abs(pos[2])
        e = rng.uniform(0.015, 0.05, size=3) * k
        parts.append(_box(e, pos) if rng.uniform() < 0.5 else _cyl(e[0] / 2, e[2], pos, str(rng.choice(["x", "y", "z"]))))
    return _union(parts), "composite", 900.0


Maker = Callable[..., tuple]
MAKERS: dict[str, tuple[Maker, ...]] = {
    "household": (bottle, cup, jar, bowl, rounded_box, blob, concave_blob),
    "tools": (hammer, spatula, wrench, drill, brush, screwdriver),
    "components": (nut, l_profile, t_profile, u_profile, plate, pin, ring),
}
_MISC_EXTRA = {"household": (blob, concave_blob, composite), "tools": (composite,), "components": (composite,)}
DENSITY_JITTER = (0.6, 1.4)


def _one(rng: np.random.Generator, series: str, index: int) -> Generated:
    if series == "misc":
        category = str(rng.choice(CATEGORIES))
        makers = MAKERS[category] + _MISC_EXTRA[category] * 2
        k = float(rng.uniform(0.8, 1.25))
    else:
        category = CATEGORIES[index % len(CATEGORIES)]
        makers = MAKERS[category]
        k = float(rng.uniform(0.9, 1.1))
    make = makers[int(rng.integers(len(makers)))]
    mesh, subtype, density = make(rng, k)
    mesh.merge_vertices()
    if not mesh.is_watertight:
        raise RuntimeError(f"generated {subtype} is not watertight")  # a generator bug, not the user's
    lo, hi = mesh.bounds
    mesh.apply_translation(-(lo + hi) / 2)
    largest = float(np.max(hi - lo))
    if largest > MAX_SIZE:  # misc's wider ranges: kept within the series' sizes
        mesh.apply_scale(MAX_SIZE / largest)
    mass = float(np.clip(abs(mesh.volume) * density * rng.uniform(*DENSITY_JITTER), *MASS_RANGE))
    hue = rng.uniform(0.15, 0.95, size=3)
    return Generated(f"{series}_{index:03d}_{subtype}", category, subtype, np.asarray(mesh.vertices, dtype=float),
                     np.asarray(mesh.faces, dtype=np.int64), round(mass, 4), round(float(rng.uniform(0.5, 1.0)), 3),
                     (round(float(hue[0]), 3), round(float(hue[1]), 3), round(float(hue[2]), 3), 1.0))


def generate(series: str, n: int | None = None, seed: int = 0) -> list[Generated]:
    """The first ``n`` objects (default: the series' size) of ``series`` for ``seed``."""
    if series not in SERIES:
        raise UnknownNameError(f"--series: unknown series {series!r}; known series are {', '.join(SERIES)}")
    n = SERIES[series] if n is None else n
    if n < 1:
        raise ConfigError(f"--n: got {n}; expected at least 1 object")
    out = []
    for i in range(n):
        # One stream per object: the first k objects do not depend on n.
        out.append(_one(np.random.default_rng([_SERIES_ID[series], seed, i]), series, i))
    return out


def write_obj(path: Path, vertices: np.ndarray, faces: np.ndarray) -> None:
    lines = [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in vertices]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in faces]
    path.write_text("\n".join(lines) + "\n")


def write_series(objects: list[Generated], out: str | Path) -> Path:
    """Write every object's OBJ and the ``objects.yaml`` that lists them; returns the YAML's
    path. Written into a fresh temporary folder first, then moved into place, so that an
    error leaves nothing half-written."""
    import shutil
    import tempfile

    import yaml

    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out: {out} exists and is not a folder")
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=".generate-", dir=out.parent))
    try:
        rows = []
        for g in objects:
            write_obj(tmp / f"{g.name}.obj", g.vertices, g.faces)
            rows.append({"kind": "mesh", "name": g.name, "mesh_file": f"{g.name}.obj", "mass": g.mass,
                         "friction": g.friction, "rgba": list(g.rgba), "category": g.category, "rest": "stable"})
        (tmp / "objects.yaml").write_text(yaml.safe_dump(rows, sort_keys=False))
        out.mkdir(exist_ok=True)
        for f in sorted(tmp.iterdir()):
            f.replace(out / f.name)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return out / "objects.yaml"
