"""Small rigid-transform helpers. Quaternions are wxyz, as MuJoCo has them.

Poses are named for their frames: ``X_WG`` is the pose of frame G in frame W.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np


def quat_from_axis_angle(axis: np.ndarray, angle: float) -> np.ndarray:
    """Unit quaternion (wxyz) for a rotation of ``angle`` [rad] about ``axis``."""
    axis = np.asarray(axis, dtype=float)
    axis = axis / np.linalg.norm(axis)
    return np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * axis])


def quat_from_yaw(yaw: float) -> np.ndarray:
    """Rotation about world z by ``yaw`` [rad]."""
    return np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])


def quat_to_mat(quat: np.ndarray) -> np.ndarray:
    """3x3 rotation matrix of a wxyz quaternion."""
    mat = np.empty(9)
    mujoco.mju_quat2Mat(mat, np.asarray(quat, dtype=float))
    return mat.reshape(3, 3)


def mat_to_quat(mat: np.ndarray) -> np.ndarray:
    """wxyz quaternion of a 3x3 rotation matrix."""
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, np.asarray(mat, dtype=float).reshape(9))
    return quat


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product ``a * b`` of two wxyz quaternions."""
    out = np.empty(4)
    mujoco.mju_mulQuat(out, np.asarray(a, dtype=float), np.asarray(b, dtype=float))
    return out


def slerp(q0: np.ndarray, q1: np.ndarray, u: float) -> np.ndarray:
    """Spherical interpolation from unit quaternion ``q0`` (u = 0) to ``q1`` (u = 1), the
    short way round."""
    q0, q1 = np.asarray(q0, dtype=float), np.asarray(q1, dtype=float)
    d = float(q0 @ q1)
    if d < 0:
        q1, d = -q1, -d
    if d > 0.9995:
        q = q0 + u * (q1 - q0)
        return q / np.linalg.norm(q)
    th = np.arccos(d)
    return (np.sin((1 - u) * th) * q0 + np.sin(u * th) * q1) / np.sin(th)


def rotation_error(R_target: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Axis-angle vector (world frame) that rotates ``R`` onto ``R_target`` [rad]."""
    q = mat_to_quat(R_target @ R.T)
    if q[0] < 0:
        q = -q
    s = np.linalg.norm(q[1:])
    if s < 1e-12:
        return np.zeros(3)
    return 2.0 * np.arctan2(s, q[0]) * q[1:] / s


@dataclass(frozen=True)
class Pose:
    """A rigid transform: position [m] and wxyz quaternion, e.g. ``X_WO``."""

    pos: np.ndarray
    quat: np.ndarray

    @classmethod
    def from_pos_quat(cls, pos: np.ndarray, quat: np.ndarray) -> Pose:
        q = np.asarray(quat, dtype=float)
        return cls(np.asarray(pos, dtype=float).copy(), q / np.linalg.norm(q))

    @classmethod
    def from_pos_mat(cls, pos: np.ndarray, mat: np.ndarray) -> Pose:
        return cls(np.asarray(pos, dtype=float).copy(), mat_to_quat(mat))

    @property
    def rotation(self) -> np.ndarray:
        return quat_to_mat(self.quat)

    def matrix(self) -> np.ndarray:
        """4x4 homogeneous matrix."""
        T = np.eye(4)
        T[:3, :3] = self.rotation
        T[:3, 3] = self.pos
        return T

    def __matmul__(self, other: Pose) -> Pose:
        return Pose(self.pos + self.rotation @ other.pos, quat_mul(self.quat, other.quat))

    def inverse(self) -> Pose:
        R_inv = self.rotation.T
        return Pose.from_pos_mat(-R_inv @ self.pos, R_inv)


BOX_SIGNS = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)


def box_corners(pos: np.ndarray, R: np.ndarray, half: np.ndarray) -> np.ndarray:
    """The 8 corners (8, 3) of a box at ``pos`` turned by ``R`` with half-sizes ``half``."""
    return np.asarray(pos, dtype=float) + (BOX_SIGNS * np.asarray(half, dtype=float)) @ np.asarray(R, dtype=float).T


def as_slice(idx: np.ndarray) -> slice | np.ndarray:
    """A contiguous index array as a slice: views instead of copies in the control loop."""
    if len(idx) and np.array_equal(idx, np.arange(idx[0], idx[0] + len(idx))):
        return slice(int(idx[0]), int(idx[0]) + len(idx))
    return idx


def solid_spheres(kind: str, size: np.ndarray, cover: bool = False, cap: int = 24, rel: float = 1.15,
                  tol: float = 0.003) -> tuple[np.ndarray, float]:
    """Spheres of one radius that stand for a box (``size``: its half extents) or a
    cylinder (``size``: radius, half length; its axis is z): centres (N, 3) in the
    solid's frame, and the radius.

    The solid is cut into cells across its two largest extents (a flat cylinder across
    its face, a long one along its axis). By default (collision checks) the spheres'
    radius is about the solid's thinnest half extent ``c``, their centres ``c`` in from
    its faces, close enough that the union's dips between them stay outside the faces:
    the faces are read at most ``rel`` times or ``tol`` [m] further out, the edges
    rounded by ``c``. With ``cover`` (what must hold all of it: the robot's points taken
    out of a point cloud) each cell has its bounding sphere, the edges and corners inside.
    The fewest spheres that meet the bound, at most ``cap``. (Spheres along the longest
    axis read a flat 5 x 20 cm palm 3.9 cm thick, and a 11 x 4.4 cm disc as one 5.9 cm
    ball.)"""
    size = np.asarray(size, dtype=float)
    options: list[tuple[float, np.ndarray]] = []

    def grid(d: float, n: int) -> np.ndarray:  # n points over [-d, d]: ends (inset) or cell centres (cover)
        if cover:
            return (2 * np.arange(n) + 1 - n) * d / n
        return np.linspace(-d, d, n) if n > 1 else np.zeros(1)

    def gap(d: float, n: int) -> float:  # the largest distance along an axis to the nearest point
        return d / n if cover else (d / (n - 1) if n > 1 else 0.0)

    if kind == "box":
        thin = int(np.argmin(size))
        c = float(size[thin])
        a, b = (j for j in range(3) if j != thin)
        da, db = (size[a], size[b]) if cover else (size[a] - c, size[b] - c)
        for na in range(1, cap + 1):
            for nb in range(1, cap // na + 1):
                pts = np.zeros((na * nb, 3))
                pts[:, a], pts[:, b] = np.repeat(grid(da, na), nb), np.tile(grid(db, nb), na)
                r = float(np.sqrt(c ** 2 + gap(da, na) ** 2 + gap(db, nb) ** 2))
                if not cover:  # one row: its ends must reach the faces beyond it
                    r = max(r, c + (da if na == 1 else 0.0), c + (db if nb == 1 else 0.0))
                options.append((r, pts))
    elif kind == "cylinder":
        R, L = float(size[0]), float(size[1])
        c = min(R, L)
        if L >= R:  # a rod: along its axis
            d = L if cover else L - R
            for n in range(1, cap + 1):
                pts = np.zeros((n, 3))
                pts[:, 2] = grid(d, n)
                options.append((float(np.hypot(R, gap(d, n))) if cover or n > 1 else R + d, pts))
        else:  # a disc: a square grid over its face (the points off it pulled onto its rim)
            d = R if cover else R - L
            if not cover:
                options.append((L + d, np.zeros((1, 3))))
            for n in range(1 if cover else 2, cap + 1):
                x, y = np.repeat(grid(d, n), n), np.tile(grid(d, n), n)
                h = gap(d, n)
                if cover:  # the cells that meet the disc
                    keep = np.hypot(np.maximum(np.abs(x) - h, 0), np.maximum(np.abs(y) - h, 0)) < R
                else:
                    keep = np.hypot(x, y) <= d + h
                if keep.sum() > cap:
                    break
                rho = np.maximum(np.hypot(x[keep], y[keep]), 1e-12)
                f = np.ones(len(rho)) if cover else np.minimum(1.0, d / rho)
                pts = np.stack([x[keep] * f, y[keep] * f, np.zeros(len(rho))], axis=1)
                options.append((float(np.sqrt(L ** 2 + 2 * h ** 2)), pts))
    else:
        raise ValueError(f"solid_spheres: kind {kind!r}; expected box or cylinder")
    target = max(rel * c, c + tol)
    good = [o for o in options if o[0] <= target]
    r, pts = min(good, key=lambda o: (len(o[1]), o[0])) if good else min(options, key=lambda o: (o[0], len(o[1])))
    return pts, max(r, c)
