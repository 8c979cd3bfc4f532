"""Known-model pose estimation (seed 001 §3.3): register object models to clusters.

Each model is a point sample of the object's surface with its stable resting poses
(trimesh's quasi-static analysis of the convex hull). For a cluster and a model, ICP runs in
(x, y, yaw) on the table for every resting pose, from several initial yaws (the coarse
search that keeps ICP out of local minima); correspondences go from the observed points to
the model, since a view sees only part of an object. A fit is scored by the share of the
cluster's points within ``inlier_distance`` of the model, then by their RMS; the
assignment of models to clusters takes the best scores first. Where ICP ends in a poor
fit, a coarse-to-fine depth-template search on orthographic height maps
(``template_search``) gives it new starts.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import trimesh
from scipy.spatial import cKDTree

from autograsp.perception.scene import ObjectEstimate, Plane, plane_frame
from autograsp.spatial import Pose, quat_to_mat
from autograsp.world.objects import ObjectModel


def part_mesh(p) -> trimesh.Trimesh:
    if p.type == "box":
        m = trimesh.creation.box(extents=2 * np.asarray(p.size))
    elif p.type == "sphere":
        m = trimesh.creation.icosphere(subdivisions=3, radius=p.size[0])
    elif p.type == "cylinder":
        m = trimesh.creation.cylinder(radius=p.size[0], height=2 * p.size[1], sections=32)
    elif p.type == "capsule":
        m = trimesh.creation.capsule(radius=p.size[0], height=2 * p.size[1], count=[16, 16])
    elif p.type == "mesh" and p.vertices is not None:
        m = trimesh.convex.convex_hull(p.vertices)
        return m  # mesh vertices are already in the object frame
    else:
        raise ValueError(f"part type {p.type!r}")
    T = np.eye(4)
    T[:3, :3] = quat_to_mat(np.asarray(p.quat, dtype=float))
    T[:3, 3] = p.pos
    m.apply_transform(T)
    return m


@dataclass
class ObjectCloud:
    """A model's surface points (object frame) and its resting poses (4x4, object to a
    frame on the support plane, z up, bottom at z = 0), most probable first."""

    name: str
    points: np.ndarray
    rests: list[np.ndarray]
    probabilities: list[float]

    @classmethod
    def from_model(cls, model: ObjectModel, n: int = 1500, seed: int = 0, min_probability: float = 0.05) -> ObjectCloud:
        mesh = trimesh.util.concatenate([part_mesh(p) for p in model.parts])
        pts, _ = trimesh.sample.sample_surface(mesh, n, seed=seed)
        # A library object rests as its kind says (a mug upright); a mesh in any of its
        # stable poses (trimesh's, from the hull).
        T, prob = [np.eye(4)], [1.0]
        if model.spec.kind == "mesh":
            T, prob = trimesh.poses.compute_stable_poses(mesh.convex_hull, seed=seed)  # type: ignore[attr-defined]
        rests: list = []
        probs: list = []
        for t, pr in zip(T, prob):
            if pr < min_probability and rests:
                continue
            t = np.array(t, dtype=float)
            z = (pts @ t[:3, :3].T + t[:3, 3])[:, 2]
            t[2, 3] -= z.min()  # bottom on the plane
            rests.append(t)
            probs.append(float(pr))
        return cls(model.spec.kind, np.asarray(pts), rests, probs)

    @functools.cached_property
    def resting(self) -> list[tuple[np.ndarray, cKDTree]]:
        """The points in each resting pose (on the plane, model xy origin) with their tree."""
        out = []
        for T in self.rests:
            M = self.points @ T[:3, :3].T + T[:3, 3]
            out.append((M, cKDTree(M)))
        return out


@dataclass(frozen=True)
class ModelFit:
    name: str
    pose: Pose  # X_WO of the model (object frame)
    inlier_ratio: float
    rms: float  # of the inliers [m]
    rest: int  # index of the resting pose


def _plane_points(obs: ObjectEstimate, plane: Plane, max_points: int) -> np.ndarray:
    R_p = plane_frame(plane.normal)
    Q = np.column_stack([obs.points @ R_p[:, :2], obs.points @ plane.normal + plane.offset])  # plane frame
    if len(Q) > max_points:
        Q = Q[np.random.default_rng(0).choice(len(Q), max_points, replace=False)]
    return Q


def _icp(Q: np.ndarray, M: np.ndarray, tree: cKDTree, th: float, t: np.ndarray, iterations: int,
         inlier_distance: float) -> tuple[float, float, float, np.ndarray]:
    """Planar ICP of the observed points ``Q`` (plane frame) to a resting model ``M`` from
    yaw ``th`` and shift ``t``; returns (inlier ratio, inlier RMS, yaw, shift)."""
    for _ in range(iterations):
        c, s = np.cos(th), np.sin(th)
        # Observed points into the model's resting frame: q' = R^T (q - t).
        qx, qy = Q[:, 0] - t[0], Q[:, 1] - t[1]
        local = np.column_stack([c * qx + s * qy, -s * qx + c * qy, Q[:, 2]])
        dist, nn = tree.query(local, distance_upper_bound=0.05)
        ok = np.isfinite(dist)
        if ok.sum() < 6:
            break
        m, q = M[nn[ok], :2], Q[ok, :2]
        mm, qm = m.mean(0), q.mean(0)
        a, b = m - mm, q - qm
        th_new = np.arctan2(np.sum(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]), np.sum(a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1]))
        t_new = qm - _rot2(th_new) @ mm
        done = abs(th_new - th) < 1e-4 and np.linalg.norm(t_new - t) < 1e-5
        th, t = th_new, t_new
        if done:
            break
    c, s = np.cos(th), np.sin(th)
    qx, qy = Q[:, 0] - t[0], Q[:, 1] - t[1]
    local = np.column_stack([c * qx + s * qy, -s * qx + c * qy, Q[:, 2]])
    dist, _ = tree.query(local)
    inl = dist < inlier_distance
    rms = float(np.sqrt(np.mean(dist[inl] ** 2))) if inl.any() else np.inf
    return float(inl.mean()), rms, float(th), np.asarray(t, dtype=float).copy()


def _height_map(xy: np.ndarray, h: np.ndarray, lo: np.ndarray, shape: tuple[int, int], cell: float) -> np.ndarray:
    """Highest point per cell (0 where none); points outside the grid are dropped."""
    ij = np.floor((xy - lo) / cell).astype(np.int64)
    ok = np.all((ij >= 0) & (ij < shape), 1)
    H = np.zeros(shape)
    np.maximum.at(H, (ij[ok, 0], ij[ok, 1]), np.maximum(h[ok], 1e-6))
    return H


def template_search(cloud: ObjectCloud, obs: ObjectEstimate, plane: Plane, cell: float = 0.004,
                    coarse_deg: float = 15.0, fine_deg: float = 3.0, top: int = 3, margin: float = 0.03,
                    max_points: int = 2000) -> list[tuple[float, int, float, np.ndarray]]:
    """Coarse-to-fine depth-template search of a model over a cluster (seed 001 §3.3's
    fallback where ICP has local minima), on orthographic height maps of the table.

    The cluster becomes a height map in the plane frame (highest point per cell); the
    model, for each resting pose and yaw, a template of the same kind. Every shift of a
    template over the map (its origin within ``margin`` of the cluster) is scored at once
    by the sum of squared height differences on the observed cells, expanded into two FFT
    correlations and a constant. The coarse pass takes yaws in ``coarse_deg`` steps on
    cells twice ``cell``; the fine pass ``fine_deg`` steps round the best ``top`` on
    ``cell``. Returns the ``top`` candidates as (mean squared height error [m^2], rest
    index, yaw, shift of the model's origin in the plane frame), best first.
    """
    from scipy.signal import fftconvolve

    Q = _plane_points(obs, plane, max_points)
    if len(Q) < 6:
        return []
    rests = [M for M, _ in cloud.resting]
    reach = max(float(np.max(np.linalg.norm(M[:, :2], axis=1))) for M in rests)
    lo = Q[:, :2].min(0) - margin

    def scores(r: int, yaws: np.ndarray, c: float) -> list[tuple[float, int, float, np.ndarray]]:
        shape = tuple(np.ceil((Q[:, :2].max(0) + margin - lo) / c).astype(int))
        H = _height_map(Q[:, :2], Q[:, 2], lo, shape, c)
        seen = (H > 0).astype(float)
        base, n_obs = float(np.sum(seen * H**2)), seen.sum()
        m = int(np.ceil(reach / c)) + 1  # template half size [cells]; the model origin at its centre
        out, M = [], rests[r]
        for th in yaws:
            xy = M[:, :2] @ _rot2(th).T
            Tm = _height_map(xy, M[:, 2], np.array([-(m + 0.5) * c] * 2), (2 * m + 1, 2 * m + 1), c)
            # SSD(s) = sum S H^2 - 2 (S H) x T + S x T^2 (S: seen cells; 'x' a correlation over shifts s).
            flip = Tm[::-1, ::-1]
            ssd = base - 2 * fftconvolve(seen * H, flip, mode="same") + fftconvolve(seen, flip**2, mode="same")
            k = np.unravel_index(int(np.argmin(ssd)), ssd.shape)
            out.append((max(float(ssd[k]), 0.0) / n_obs, r, float(th), lo + (np.asarray(k) + 0.5) * c))
        return out

    coarse = [c for r in range(len(rests)) for c in scores(r, np.radians(np.arange(0.0, 360.0, coarse_deg)), 2 * cell)]
    coarse.sort(key=lambda c: c[0])
    fine = []
    for _, r, th, _ in coarse[:top]:
        fine += scores(r, th + np.radians(np.arange(-coarse_deg / 2, coarse_deg / 2 + 1e-9, fine_deg)), cell)
    fine.sort(key=lambda c: c[0])
    return fine[:top]


def register(cloud: ObjectCloud, obs: ObjectEstimate, plane: Plane, inlier_distance: float = 0.005,
             yaws: int = 8, iterations: int = 25, max_points: int = 300, fallback_below: float = 0.95) -> ModelFit:
    """ICP of a model to one cluster, in (x, y, yaw) on the plane, over resting poses,
    from ``yaws`` initial yaws each. Where the best fit keeps fewer than
    ``fallback_below`` of the points as inliers (a local minimum, or the wrong model), ICP
    runs again from the depth-template search's best candidates (``template_search``)."""
    R_p = plane_frame(plane.normal)
    Q = _plane_points(obs, plane, max_points)
    centre = Q[:, :2].mean(0)
    best = None
    models = cloud.resting
    for r, (M, tree) in enumerate(models):
        mc = M[:, :2].mean(0)
        for k in range(yaws):
            th = 2 * np.pi * k / yaws
            ratio, rms, th, t = _icp(Q, M, tree, th, centre - _rot2(th) @ mc, iterations, inlier_distance)
            if best is None or (ratio, -rms) > (best[0], -best[1]):
                best = (ratio, rms, r, th, t)
    if best is None or best[0] < fallback_below:
        for _, r, th, t in template_search(cloud, obs, plane):
            ratio, rms, th, t = _icp(Q, *models[r], th, t, iterations, inlier_distance)
            if best is None or (ratio, -rms) > (best[0], -best[1]):
                best = (ratio, rms, r, th, t)
    if best is None:
        return ModelFit(cloud.name, obs.pose, 0.0, np.inf, 0)
    ratio, rms, r, th, t = best
    # World pose of the object frame: plane frame (rotation about z by th, shift t) x rest.
    T = cloud.rests[r]
    Rz = np.eye(3)
    Rz[:2, :2] = _rot2(th)
    R_plane_O = Rz @ T[:3, :3]
    p_plane_O = Rz @ T[:3, 3] + np.array([t[0], t[1], 0.0])
    R_W = R_p @ R_plane_O
    p_W = R_p[:, 0] * p_plane_O[0] + R_p[:, 1] * p_plane_O[1] + plane.normal * (p_plane_O[2] - plane.offset)
    return ModelFit(cloud.name, Pose.from_pos_mat(p_W, R_W), ratio, rms, r)


def _rot2(th: float) -> np.ndarray:
    c, s = np.cos(th), np.sin(th)
    return np.array([[c, -s], [s, c]])


def assign(clouds: list[ObjectCloud], objects: list[ObjectEstimate], plane: Plane,
           min_inliers: float = 0.6) -> dict[int, ModelFit]:
    """Best model per cluster (greedy on the inlier ratio; a model may serve several
    clusters, as a scene may hold two of one object); clusters no model explains are left out."""
    out = {}
    for i, obs in enumerate(objects):
        if len(obs.points) < 20:
            continue
        fits = [register(c, obs, plane) for c in clouds]
        f = max(fits, key=lambda f: (f.inlier_ratio, -f.rms))
        if f.inlier_ratio >= min_inliers:
            out[i] = f
    return out
