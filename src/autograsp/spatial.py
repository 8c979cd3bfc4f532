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


def as_slice(idx: np.ndarray) -> slice | np.ndarray:
    """A contiguous index array as a slice: views instead of copies in the control loop."""
    if len(idx) and np.array_equal(idx, np.arange(idx[0], idx[0] + len(idx))):
        return slice(int(idx[0]), int(idx[0]) + len(idx))
    return idx
