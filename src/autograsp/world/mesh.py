"""Objects from a user's mesh file (OBJ or STL) via trimesh.

A convex mesh becomes one collision part; a concave one is decomposed into convex parts
with CoACD, and the parts are cached on disk (keyed by the file's content and the
decomposition settings) so that a scene builds fast the second time.
"""

from __future__ import annotations

import hashlib
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from autograsp.errors import MeshImportError
from autograsp.world.objects import GeomPart, ObjectSpec

MESH_SUFFIXES = (".obj", ".stl")
COACD_THRESHOLD = 0.05
_CACHE_VERSION = 1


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
    return path


def _load_trimesh(path: Path, scale: float):
    import trimesh

    try:
        mesh = trimesh.load(path, force="mesh", process=True)
    except Exception as err:  # trimesh raises many kinds; the user needs the file name
        raise MeshImportError(f"mesh_file: {path}: cannot be read as a mesh ({err})") from err
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise MeshImportError(f"mesh_file: {path}: holds no triangles")
    mesh.apply_scale(scale)
    extent = float(np.max(mesh.extents))
    if not 0.003 <= extent <= 1.0:
        raise MeshImportError(
            f"mesh_file: {path}: largest extent is {extent:.4g} m after scale {scale}; "
            "allowed is 0.003-1.0 m (set 'scale', e.g. 0.001 for a file in millimetres)"
        )
    return mesh


def _decompose(mesh, key: str) -> list[np.ndarray]:
    """Convex parts (vertex arrays) of a concave mesh, cached by ``key``."""
    cache = cache_dir() / f"{key}.npz"
    if cache.is_file():
        with np.load(cache) as data:
            return [data[k] for k in sorted(data.files, key=lambda s: int(s[1:]))]
    import coacd

    coacd.set_log_level("error")
    parts = coacd.run_coacd(
        coacd.Mesh(np.asarray(mesh.vertices), np.asarray(mesh.faces)),
        threshold=COACD_THRESHOLD,
        seed=0,
    )
    verts = [np.asarray(v, dtype=float) for v, _ in parts]
    cache.parent.mkdir(parents=True, exist_ok=True)
    tmp = cache.with_suffix(".tmp.npz")
    np.savez(tmp, **{f"p{i}": v for i, v in enumerate(verts)})  # type: ignore[arg-type]  # (numpy's stub)
    tmp.replace(cache)
    return verts


def load_mesh_object(spec: ObjectSpec, base_dir: Path | None = None) -> MeshObject:
    """Load, scale, centre and (if concave) decompose the mesh of ``spec``."""
    path = _resolve(spec, base_dir)
    mesh = _load_trimesh(path, spec.scale)
    lo, hi = mesh.bounds
    mesh.apply_translation(-(lo + hi) / 2)
    volume = float(abs(mesh.volume)) if mesh.is_watertight else float(mesh.convex_hull.volume)
    if volume <= 0:
        raise MeshImportError(f"mesh_file: {path}: encloses no volume")
    if mesh.is_convex:
        hulls = [np.asarray(mesh.vertices)]
    else:
        digest = hashlib.sha256(path.read_bytes()).hexdigest()[:16]
        key = f"v{_CACHE_VERSION}_{digest}_s{spec.scale:g}_t{COACD_THRESHOLD:g}"
        hulls = _decompose(mesh, key)
    parts = tuple(GeomPart("mesh", (), vertices=v) for v in hulls)
    return MeshObject(np.asarray(mesh.vertices), np.asarray(mesh.faces), parts, volume)
