"""Objects from a user's mesh file (OBJ or STL) via trimesh.

Import repairs what scanned and exported meshes get wrong, and says so in its notes:
duplicate vertices are merged, degenerate and duplicate faces dropped, normals made
consistent and small holes filled; a mesh still open takes its convex hull for volume and
collision (an open scan has no inside to decompose). A mesh whose size makes sense only in
millimetres or centimetres, and that sets no ``scale``, is scaled so and noted. The frame is
moved to the centre of the bounding box, wherever the file's origin was.

A convex mesh becomes one collision part; a concave one is decomposed into convex parts
with CoACD, whose quality is checked (the parts must hold the mesh's volume and lie on its
surface) and, when poor, redone finer. Parts and stable poses are cached on disk (keyed by
the file's content, the scale and the settings) so that a scene builds fast the second
time; the time a decomposition took is reported (``MeshObject.import_s``) apart from any
trial's.

Resting poses (``rest: stable``): the mesh's stable poses on a plane (trimesh, from its
convex hull and centre of mass), one drawn per build with the scene's generator in
proportion to its probability, among those at least ``MIN_POSE_PROBABILITY`` likely.
"""

from __future__ import annotations

import hashlib
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from autograsp.errors import MeshImportError
from autograsp.world.objects import GeomPart, ObjectSpec

MESH_SUFFIXES = (".obj", ".stl")
COACD_THRESHOLD = 0.05
COACD_FINE = 0.03  # the threshold of the second try when the first is poor
MAX_EXTENT = 1.0  # [m] larger than this is no object for a table
MIN_EXTENT = 0.003  # [m]
MIN_POSE_PROBABILITY = 0.05
QUALITY_VOLUME = 0.9  # the parts must hold this share of the mesh's volume
QUALITY_SURFACE = 0.03  # and 95 % of the mesh's surface lie this close to theirs (of the extent)
_CACHE_VERSION = 2


def cache_dir() -> Path:
    """Folder for cached decompositions: ``$AUTOGRASP_CACHE`` or ``~/.cache/autograsp``."""
    root = os.environ.get("AUTOGRASP_CACHE") or Path.home() / ".cache" / "autograsp"
    return Path(root) / "coacd"


@dataclass(frozen=True)
class MeshObject:
    vertices: np.ndarray  # (V, 3) visual mesh, object frame [m]
    faces: np.ndarray  # (F, 3)
    parts: tuple[GeomPart, ...]
    volume: float  # [m^3]
    notes: tuple[str, ...] = ()  # what import repaired or assumed
    import_s: float = 0.0  # time spent decomposing and finding poses now (0 when cached) [s]
    quality: dict | None = None  # the decomposition's volume share and surface distance
    poses: np.ndarray | None = None  # (K, 3, 3) stable resting rotations, most likely first
    pose_probability: np.ndarray | None = None  # (K,)
    pose_index: int | None = None  # the pose drawn (``rest: stable``)


def _resolve(spec: ObjectSpec, base_dir: Path | None) -> Path:
    path = Path(spec.mesh_file)  # type: ignore[arg-type]
    if not path.is_absolute() and base_dir is not None:
        path = base_dir / path
    if path.suffix.lower() not in MESH_SUFFIXES:
        raise MeshImportError(
            f"mesh_file: {path} has suffix {path.suffix!r}; allowed are {', '.join(MESH_SUFFIXES)}"
        )
    if not path.is_file():
        raise MeshImportError(f"mesh_file: {path}: no such file")
    if path.stat().st_size == 0:
        raise MeshImportError(f"mesh_file: {path}: the file is empty")
    return path


def _units(extent: float, scale: float | None, path: Path) -> tuple[float, str | None]:
    """The scale to apply, and a note when it was guessed from the size: a mesh that sets no
    scale and spans 10-1000 units, no object in metres, is taken as in millimetres (CAD's
    and many scanners' unit)."""
    if scale is not None:
        return scale, None
    if extent > MAX_EXTENT and 0.01 <= extent * 0.001 <= MAX_EXTENT:
        return 0.001, (f"{path.name}: largest extent {extent:.4g} is no object in metres; taken as millimetres "
                       "(scale 0.001; set 'scale' to override)")
    return 1.0, None


def _load_trimesh(path: Path, scale: float | None):
    import trimesh

    try:
        mesh = trimesh.load(path, force="mesh", process=True)
    except Exception as err:  # trimesh raises many kinds; the user needs the file name
        raise MeshImportError(f"mesh_file: {path}: cannot be read as a mesh ({type(err).__name__}: {err})") from err
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise MeshImportError(f"mesh_file: {path}: holds no triangles")
    notes = []
    s, note = _units(float(np.max(mesh.extents)), scale, path)
    if note:
        notes.append(note)
    mesh.apply_scale(s)
    extent = float(np.max(mesh.extents))
    if not MIN_EXTENT <= extent <= MAX_EXTENT:
        raise MeshImportError(
            f"mesh_file: {path}: largest extent is {extent:.4g} m after scale {s}; "
            f"allowed is {MIN_EXTENT}-{MAX_EXTENT} m (set 'scale', e.g. 0.001 for a file in millimetres)"
        )
    if float(np.min(mesh.extents)) < 1e-4:
        raise MeshImportError(f"mesh_file: {path}: is flat (extents {np.round(mesh.extents, 5).tolist()} m); "
                              "a graspable object needs a volume")
    notes += _repair(mesh, path)
    return mesh, s, notes


def _repair(mesh, path: Path) -> list[str]:
    """Merge, drop degenerate faces, orient, fill holes; notes for what changed."""
    import trimesh

    notes = []
    f0 = len(mesh.faces)
    mesh.merge_vertices()
    mesh.update_faces(mesh.nondegenerate_faces(height=1e-9))
    mesh.update_faces(mesh.unique_faces())
    mesh.remove_unreferenced_vertices()
    if len(mesh.faces) < f0:
        notes.append(f"{path.name}: dropped {f0 - len(mesh.faces)} degenerate or duplicate faces")
    if not mesh.is_watertight:
        trimesh.repair.fill_holes(mesh)
        notes.append(f"{path.name}: was open; holes filled" if mesh.is_watertight else
                     f"{path.name}: is open (not watertight); its convex hull gives volume and collision")
    if mesh.is_watertight and not mesh.is_winding_consistent or (mesh.is_watertight and mesh.volume < 0):
        trimesh.repair.fix_normals(mesh)
        notes.append(f"{path.name}: faces flipped to point outwards")
    return notes


def _decompose(mesh, threshold: float) -> list[np.ndarray]:
    import coacd

    coacd.set_log_level("error")
    parts = coacd.run_coacd(coacd.Mesh(np.asarray(mesh.vertices), np.asarray(mesh.faces)), threshold=threshold, seed=0)
    return [np.asarray(v, dtype=float) for v, _ in parts]


def decomposition_quality(mesh, hulls: list[np.ndarray], samples: int = 2000) -> dict:
    """How well convex parts stand for a closed mesh: the share of the mesh's volume they
    hold (Monte Carlo over points inside the mesh) and the 95th percentile of the mesh
    surface's distance to the parts' surface, over the mesh's largest extent."""
    from scipy.spatial import ConvexHull

    eqs = [ConvexHull(h).equations for h in hulls]
    rng = np.random.default_rng(0)

    def sdf(P: np.ndarray) -> np.ndarray:  # the union's signed distance (a bound outside)
        return np.min([np.max(P @ E[:, :3].T + E[:, 3], axis=1) for E in eqs], axis=0)

    area = mesh.area_faces / mesh.area_faces.sum()
    f = rng.choice(len(area), size=samples, p=area)
    u = rng.uniform(size=(samples, 2))
    flip = u.sum(1) > 1
    u[flip] = 1 - u[flip]
    tri = mesh.triangles[f]
    S = tri[:, 0] + u[:, :1] * (tri[:, 1] - tri[:, 0]) + u[:, 1:] * (tri[:, 2] - tri[:, 0])
    extent = float(np.max(mesh.extents))
    surface = float(np.percentile(np.abs(sdf(S)), 95)) / extent
    # Points inside the mesh: surface points pushed in along the inward normal a little.
    inner = S - mesh.face_normals[f] * 0.01 * extent * rng.uniform(0.2, 1.0, size=(samples, 1))
    held = float(np.mean(sdf(inner) <= 1e-4))
    return {"volume_held": round(held, 4), "surface_p95": round(surface, 4)}


def _poses(mesh) -> tuple[np.ndarray, np.ndarray]:
    import trimesh

    centre = mesh.center_mass if mesh.is_watertight else mesh.convex_hull.center_mass
    T, p = trimesh.poses.compute_stable_poses(mesh, center_mass=centre, sigma=0.0, n_samples=1)
    R = np.asarray(T, dtype=float)[:, :3, :3]
    p = np.asarray(p, dtype=float)
    keep = p >= MIN_POSE_PROBABILITY
    if not keep.any():
        keep = p == p.max()
    R, p = R[keep], p[keep]
    return R, p / p.sum()


def _cached(mesh, key: str, closed: bool) -> tuple[list[np.ndarray], dict | None, np.ndarray, np.ndarray, float, list[str]]:
    """Parts, quality, stable poses and their probabilities, from the cache or made now
    (with the seconds spent and notes)."""
    cache = cache_dir() / f"{key}.npz"
    if cache.is_file():
        with np.load(cache, allow_pickle=False) as data:
            hulls = [data[k] for k in sorted((k for k in data.files if k.startswith("part")), key=lambda s: int(s[4:]))]
            quality = {"volume_held": float(data["q"][0]), "surface_p95": float(data["q"][1])} if "q" in data.files else None
            said = [str(s) for s in data["notes"]] if "notes" in data.files else []
            return hulls, quality, data["R"], data["prob"], 0.0, said
    t0 = time.perf_counter()
    notes: list[str] = []
    quality = None
    if not closed:
        hulls = [np.asarray(mesh.convex_hull.vertices)]
    elif mesh.is_convex:
        hulls = [np.asarray(mesh.vertices)]
    else:
        hulls = _decompose(mesh, COACD_THRESHOLD)
        quality = decomposition_quality(mesh, hulls)
        if quality["volume_held"] < QUALITY_VOLUME or quality["surface_p95"] > QUALITY_SURFACE:
            fine = _decompose(mesh, COACD_FINE)
            q2 = decomposition_quality(mesh, fine)
            notes.append(f"decomposition at threshold {COACD_THRESHOLD} was poor ({quality}); "
                         f"redone at {COACD_FINE} ({q2})")
            if q2["surface_p95"] <= quality["surface_p95"]:
                hulls, quality = fine, q2
    R, prob = _poses(mesh if closed else mesh.convex_hull)
    seconds = time.perf_counter() - t0
    cache.parent.mkdir(parents=True, exist_ok=True)
    tmp = cache.with_suffix(".tmp.npz")
    extra = {"q": np.array([quality["volume_held"], quality["surface_p95"]])} if quality else {}
    np.savez(tmp, R=R, prob=prob, notes=np.array(notes, dtype=str), **extra,  # type: ignore[arg-type]
             **{f"part{i}": v for i, v in enumerate(hulls)})
    tmp.replace(cache)
    return hulls, quality, R, prob, seconds, notes


def load_mesh_object(spec: ObjectSpec, base_dir: Path | None = None,
                     rng: np.random.Generator | None = None) -> MeshObject:
    """Load, repair, scale, centre and (if concave) decompose the mesh of ``spec``; with
    ``rest: stable``, turn it into a stable resting pose drawn with ``rng``."""
    path = _resolve(spec, base_dir)
    mesh, scale, notes = _load_trimesh(path, spec.scale)
    lo, hi = mesh.bounds
    if np.linalg.norm((lo + hi) / 2) > float(np.max(hi - lo)):
        notes.append(f"{path.name}: origin {np.linalg.norm((lo + hi) / 2):.3g} m from the geometry; moved to its centre")
    mesh.apply_translation(-(lo + hi) / 2)
    closed = bool(mesh.is_watertight)
    volume = float(abs(mesh.volume)) if closed else float(mesh.convex_hull.volume)
    if not volume > 0:
        raise MeshImportError(f"mesh_file: {path}: encloses no volume")
    digest = hashlib.sha256(path.read_bytes()).hexdigest()[:16]
    key = f"v{_CACHE_VERSION}_{digest}_s{scale:g}_t{COACD_THRESHOLD:g}"
    hulls, quality, R_all, prob, seconds, more = _cached(mesh, key, closed)
    notes += more
    V = np.asarray(mesh.vertices)
    index = None
    if spec.rest == "stable":
        gen = rng if rng is not None else np.random.default_rng(0)
        index = int(gen.choice(len(prob), p=prob))
        R = R_all[index]
        V = V @ R.T
        hulls = [h @ R.T for h in hulls]
        lo, hi = V.min(0), V.max(0)
        c = (lo + hi) / 2
        V = V - c
        hulls = [h - c for h in hulls]
    parts = tuple(GeomPart("mesh", (), vertices=v) for v in hulls)
    return MeshObject(V, np.asarray(mesh.faces), parts, volume, tuple(notes), seconds, quality, R_all, prob, index)
