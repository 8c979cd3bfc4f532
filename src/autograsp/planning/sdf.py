"""Signed Euclidean distance fields of voxel occupancy (seed 001 §3.5.2's obstacle cost),
and the sphere model of the arm that queries them.

``SignedDistanceField.from_occupancy`` takes any boolean voxel grid: perception builds one
from the cloud; ``occupancy_from_world`` rasterises the world's fixed geometry (table,
walls, obstacles, bin) and objects for planning with known geometry.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from scipy import ndimage

from autograsp.errors import ConfigError
from autograsp.kinematics.chain import Chain, body_chain, quat_mat
from autograsp.spatial import solid_spheres


@dataclass
class SignedDistanceField:
    """Distances [m] on a voxel grid: positive outside obstacles, negative inside.

    Attributes:
        origin: world position of voxel (0, 0, 0)'s centre [m].
        resolution: voxel edge [m].
        distance: (nx, ny, nz) signed distances.
    """

    origin: np.ndarray
    resolution: float
    distance: np.ndarray

    def __post_init__(self) -> None:
        if min(self.distance.shape) < 2:
            raise ConfigError(f"distance field: shape {self.distance.shape}; needs at least 2 voxels per axis")
        self._flat = np.ascontiguousarray(self.distance).reshape(-1)
        self._grad_flat = np.stack(np.gradient(self.distance, self.resolution), axis=0).reshape(3, -1)

    @classmethod
    def from_occupancy(cls, occupied: np.ndarray, origin, resolution: float) -> SignedDistanceField:
        occ = np.asarray(occupied, dtype=bool)
        if occ.ndim != 3:
            raise ConfigError(f"occupancy: got shape {occ.shape}; expected a 3-D voxel grid")
        if not resolution > 0:
            raise ConfigError(f"occupancy resolution: got {resolution!r}; expected > 0 m")
        if occ.all():
            raise ConfigError("occupancy: every voxel is occupied; there is no free space to plan in")
        outside = ndimage.distance_transform_edt(~occ) * resolution
        inside = ndimage.distance_transform_edt(occ) * resolution if occ.any() else np.zeros(occ.shape)
        # Voxel centres: a free voxel next to an obstacle is half a voxel from its surface.
        dist = np.where(occ, -inside + 0.5 * resolution, outside - 0.5 * resolution)
        return cls(np.asarray(origin, dtype=float), float(resolution), dist)

    def query(self, points: np.ndarray, gradient: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
        """Trilinear distance (P,) and, if asked, gradient (P, 3) at world points (P, 3);
        outside the grid the distance grows with the distance to it (free space)."""
        u = (np.asarray(points, dtype=float) - self.origin) / self.resolution
        shape = np.array(self.distance.shape)
        uc = np.clip(u, 0, shape - 1 - 1e-9)
        off = u - uc
        beyond = np.sqrt(np.einsum("ij,ij->i", off, off)) * self.resolution
        i0 = np.minimum(uc.astype(np.int64), shape - 2)
        t = uc - i0
        sx, sy = shape[1] * shape[2], shape[2]
        base = i0[:, 0] * sx + i0[:, 1] * sy + i0[:, 2]
        tx, ty, tz = t[:, 0], t[:, 1], t[:, 2]

        def trilinear(flat: np.ndarray) -> np.ndarray:
            c = [flat[base + dx * sx + dy * sy + dz] for dx in (0, 1) for dy in (0, 1) for dz in (0, 1)]
            c00 = c[0] + (c[1] - c[0]) * tz
            c01 = c[2] + (c[3] - c[2]) * tz
            c10 = c[4] + (c[5] - c[4]) * tz
            c11 = c[6] + (c[7] - c[6]) * tz
            return (c00 + (c01 - c00) * ty) + ((c10 + (c11 - c10) * ty) - (c00 + (c01 - c00) * ty)) * tx

        d = trilinear(self._flat) + beyond
        if not gradient:
            return d, None
        g = np.stack([trilinear(self._grad_flat[k]) for k in range(3)], 1)
        return d, g


def occupancy_from_world(model: mujoco.MjModel, data: mujoco.MjData, lo, hi, resolution: float = 0.02,
                         skip_bodies: set[int] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Rasterise every colliding geom outside ``skip_bodies`` (the robot) into a grid over
    the box ``lo``-``hi``; boxes, spheres, cylinders and capsules exactly, meshes by their
    bounding box. Returns (occupied grid, origin)."""
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    shape = np.maximum(1, np.ceil((hi - lo) / resolution).astype(int))
    axes = [lo[k] + resolution * (np.arange(shape[k]) + 0.5) for k in range(3)]
    P = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
    occ = np.zeros(len(P), dtype=bool)
    skip = skip_bodies or set()
    G = mujoco.mjtGeom
    for g in range(model.ngeom):
        if int(model.geom_bodyid[g]) in skip or not (model.geom_contype[g] or model.geom_conaffinity[g]):
            continue
        t = int(model.geom_type[g])
        if t == G.mjGEOM_PLANE:
            continue
        R, c, size = data.geom_xmat[g].reshape(3, 3), data.geom_xpos[g], model.geom_size[g]
        if t == G.mjGEOM_MESH:
            c = c + R @ model.geom_aabb[g, :3]
            size, t = model.geom_aabb[g, 3:], G.mjGEOM_BOX
        local = (P - c) @ R
        if t == G.mjGEOM_BOX:
            inside = np.all(np.abs(local) <= size + 0.5 * resolution, 1)
        elif t == G.mjGEOM_SPHERE:
            inside = np.linalg.norm(local, axis=1) <= size[0] + 0.5 * resolution
        elif t == G.mjGEOM_CYLINDER:
            inside = (np.hypot(local[:, 0], local[:, 1]) <= size[0] + 0.5 * resolution) & (np.abs(local[:, 2]) <= size[1] + 0.5 * resolution)
        elif t == G.mjGEOM_CAPSULE:
            z = np.clip(local[:, 2], -size[1], size[1])
            inside = np.linalg.norm(local - np.stack([0 * z, 0 * z, z], 1), axis=1) <= size[0] + 0.5 * resolution
        else:  # ellipsoids and others: their bounding sphere
            inside = np.linalg.norm(local, axis=1) <= model.geom_rbound[g] + 0.5 * resolution
        occ |= inside
    return occ.reshape(shape), lo + 0.5 * resolution


def _geom_spheres(model: mujoco.MjModel, g: int, R_b: np.ndarray, p_b: np.ndarray, min_radius: float,
                  spacing: float, cover: bool = False) -> list[tuple[np.ndarray, float]]:
    """Geom ``g`` as spheres (centre in its body's parent frame ``R_b, p_b``, radius);
    ``cover``: boxes and cylinders wholly inside them (``spatial.solid_spheres``)."""
    R_g = R_b @ quat_mat(model.geom_quat[g])
    p_g = p_b + R_b @ model.geom_pos[g]
    t, size = int(model.geom_type[g]), model.geom_size[g]
    if model.geom_rbound[g] < min_radius:  # small parts (finger pads): one bounding sphere
        return [(p_g, float(model.geom_rbound[g]))]
    if t == mujoco.mjtGeom.mjGEOM_CAPSULE:
        r, half, axis = size[0], size[1], R_g[:, 2]
    elif t == mujoco.mjtGeom.mjGEOM_SPHERE:
        r, half, axis = size[0], 0.0, R_g[:, 2]
    elif t in (mujoco.mjtGeom.mjGEOM_BOX, mujoco.mjtGeom.mjGEOM_CYLINDER):  # cut across their largest extents
        local, r = solid_spheres("box" if t == mujoco.mjtGeom.mjGEOM_BOX else "cylinder",
                                 size if t == mujoco.mjtGeom.mjGEOM_BOX else size[:2], cover=cover)
        return [(p_g + R_g @ c, float(r)) for c in local]
    else:  # meshes (an arm's links): spheres along the longest extent of their box
        p_g = p_g + R_g @ model.geom_aabb[g, :3]
        ext = model.geom_aabb[g, 3:]
        j = int(np.argmax(ext))
        others = np.delete(ext, j)
        r, half, axis = float(np.linalg.norm(others)), max(0.0, ext[j] - float(np.linalg.norm(others))), R_g[:, j]
    n = max(1, int(np.ceil(2 * half / max(spacing * r, 1e-3))) + 1)
    return [(p_g + s * axis, float(r)) for s in np.linspace(-half, half, n)]


@dataclass(frozen=True)
class ArmSpheres:
    """The arm and hand as spheres fixed to the chain's links, from their collision geoms
    (capsules split into overlapping spheres, other shapes by spheres along their longest
    axis). ``centres(fk)`` places them for batched configurations."""

    link: np.ndarray  # (S,) chain link index each sphere rides on
    local: np.ndarray  # (S, 3) centre in that link's frame
    radius: np.ndarray  # (S,)

    @classmethod
    def from_model(cls, model: mujoco.MjModel, chain: Chain, robot_bodies: set[int], min_radius: float = 0.03,
                   spacing: float = 1.5, cover: bool = False) -> ArmSpheres:
        """``spacing``: centre distance in radii along a capsule; geoms whose bounding sphere
        is under ``min_radius`` become that one sphere; ``cover``: boxes and cylinders
        wholly inside their spheres, edges and corners too (for taking the robot out of
        what the camera sees), not read true at their faces (for collision checks)."""
        links, local, radius = [], [], []
        last = chain.bodies[-1]
        for g in range(model.ngeom):
            b = int(model.geom_bodyid[g])
            if b not in robot_bodies or not model.geom_contype[g]:
                continue
            if b in chain.bodies:
                k, R_b, p_b = chain.bodies.index(b), np.eye(3), np.zeros(3)
            else:
                c = b
                while c not in chain.bodies and c > 0:
                    c = int(model.body_parentid[c])
                if c not in chain.bodies:
                    continue  # the base, below the first joint
                k = chain.bodies.index(c)
                R_b, p_b = body_chain(model, b, c, joints_at_zero=True) if c == last else (np.eye(3), np.zeros(3))
            for centre, r in _geom_spheres(model, g, R_b, p_b, min_radius, spacing, cover):
                links.append(k)
                local.append(centre)
                radius.append(r)
        return cls(np.array(links), np.array(local), np.array(radius))

    @staticmethod
    def base_from_model(model: mujoco.MjModel, chain: Chain, robot_bodies: set[int], min_radius: float = 0.03,
                        spacing: float = 1.5, cover: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """The robot's fixed parts below the first joint (an arm's base link) as spheres in
        the chain's base frame: (S, 3) centres and (S,) radii."""
        base = chain.base_body
        local, radius = [], []
        for g in range(model.ngeom):
            b = int(model.geom_bodyid[g])
            if b not in robot_bodies or not model.geom_contype[g] or b in chain.bodies:
                continue
            c = b
            while c not in chain.bodies and c != base and c > 0:
                c = int(model.body_parentid[c])
            if c != base:
                continue  # on a link (placed by ``from_model``), or not under the base
            R_b, p_b = body_chain(model, b, base, joints_at_zero=True) if b != base else (np.eye(3), np.zeros(3))
            for p, r in _geom_spheres(model, g, R_b, p_b, min_radius, spacing, cover):
                local.append(p)
                radius.append(r)
        return np.array(local).reshape(-1, 3), np.array(radius)

    def centres(self, fk) -> np.ndarray:
        """(B, S, 3) sphere centres for an ``FK`` computed with ``frames=True``."""
        R = fk.frames_R[:, self.link]  # (B, S, 3, 3)
        return fk.frames_p[:, self.link] + np.einsum("bsij,sj->bsi", R, self.local)
