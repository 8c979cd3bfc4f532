"""Forward kinematics and geometric Jacobians of a serial arm, vectorised in NumPy.

A ``Chain`` is read from a compiled MuJoCo model (the arm's hinge joints, the fixed
transforms between them and the tool site), so it describes exactly the robot the
simulator runs; tests check it against MuJoCo. It evaluates many configurations at once
(restarts of the optimal IK, reachability maps, trajectory costs), where a per-pose call
into MuJoCo would be dominated by Python overhead.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from autograsp.errors import ConfigError
from autograsp.robots.coupling import coupling
from autograsp.spatial import Pose


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product over the last axis (broadcasting), without ``np.cross``'s overhead."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def quat_mat(q: np.ndarray) -> np.ndarray:
    m = np.zeros(9)
    mujoco.mju_quat2Mat(m, np.asarray(q, dtype=float))
    return m.reshape(3, 3)


def body_chain(model: mujoco.MjModel, child: int, ancestor: int, joints_at_zero: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Fixed transform (R, p) of ``child`` in ``ancestor``'s frame; no joints in between
    (or, with ``joints_at_zero``, those joints at their reference position)."""
    R, p = np.eye(3), np.zeros(3)
    b = child
    path = []
    while b != ancestor:
        if b == 0:
            raise ConfigError(f"body {model.body(child).name!r} is not below {model.body(ancestor).name!r}")
        path.append(b)
        b = int(model.body_parentid[b])
    for b in reversed(path):
        if b != child and model.body_jntnum[b] > 0 and not joints_at_zero:
            raise ConfigError(f"body {model.body(b).name!r} between two arm joints has its own joint")
        Rb = quat_mat(model.body_quat[b])
        p = p + R @ model.body_pos[b]
        R = R @ Rb
    return R, p


@dataclass
class FK:
    """Batched kinematics result for B configurations (the per-joint arrays over the
    chain's path: a parallel linkage's passive joints included)."""

    R: np.ndarray  # (B, 3, 3) tip orientation
    p: np.ndarray  # (B, 3) tip position
    axes: np.ndarray  # (B, n, 3) joint axes in the world
    origins: np.ndarray  # (B, n, 3) points on the joint axes
    link_points: np.ndarray  # (B, n + 1, 3) joint origins and the tip (for clearance costs)
    frames_R: np.ndarray | None = None  # (B, n, 3, 3) each joint's body frame, after the joint
    frames_p: np.ndarray | None = None  # (B, n, 3)
    C: np.ndarray | None = None  # (path joints, n): how the path's joints follow the arm's (None: they are the arm's)
    _J: np.ndarray | None = None  # cached Jacobian

    def jacobian(self) -> np.ndarray:
        """(B, 6, n) geometric Jacobian of the tip (linear; angular) over the actuated
        joints, world frame."""
        if self._J is None:
            a, r = self.axes, self.p[:, None, :] - self.origins
            J = np.concatenate([cross(a, r), a], axis=2).transpose(0, 2, 1)
            self._J = J if self.C is None else J @ self.C
        return self._J


class Chain:
    """A serial chain of hinge joints from a base frame to a tool site.

    The chain's configuration is that of the arm's actuated joints (``n`` of them); hinges
    on the chain that follow them (a parallel linkage's passive joints,
    ``robots.coupling``) are placed from them, and the Jacobian is the actuated joints'.

    Args:
        model: compiled MuJoCo model holding the arm.
        joints: the arm's actuated hinge joint names, base to tip.
        site: the tool site (the tcp).
        data: optional data whose current state fixes the base's world pose (mobile base);
            default: the model's reference configuration.
    """

    def __init__(self, model: mujoco.MjModel, joints: tuple[str, ...], site: str, data: mujoco.MjData | None = None) -> None:
        for name in joints:
            if model.jnt_type[model.joint(name).id] != mujoco.mjtJoint.mjJNT_HINGE:
                raise ConfigError(f"joint {name!r} is not a hinge; the chain handles revolute arms")
        sid = model.site(site).id
        self.coupling = coupling(model, tuple(joints), int(model.site_bodyid[sid]))
        ids = list(self.coupling.path)
        bodies = [int(model.jnt_bodyid[j]) for j in ids]
        if len(set(bodies)) < len(bodies):
            raise ConfigError("two joints of the arm's chain share a body; the chain handles one hinge per body")
        self.bodies = bodies  # the path's bodies, passive joints' included
        self.n = len(joints)
        self.names = tuple(joints)
        self.limits = model.jnt_range[[model.joint(j).id for j in joints]].copy()
        self.axis = model.jnt_axis[ids].copy()
        self.jpos = model.jnt_pos[ids].copy()
        self._m = len(ids)
        self._C = None if not self.coupling.coupled else self.coupling.C
        self.R_fix, self.p_fix = [], []
        self._base_body = int(model.body_parentid[bodies[0]])
        R, p = body_chain(model, bodies[0], self._base_body)
        self.R_fix.append(R)
        self.p_fix.append(p)
        for a, b in zip(bodies[:-1], bodies[1:]):
            R, p = body_chain(model, b, a)
            self.R_fix.append(R)
            self.p_fix.append(p)
        R, p = body_chain(model, int(model.site_bodyid[sid]), bodies[-1]) if model.site_bodyid[sid] != bodies[-1] else (np.eye(3), np.zeros(3))
        self.R_tip = R @ quat_mat(model.site_quat[sid])
        self.p_tip = p + R @ model.site_pos[sid]
        # Skew matrices of the axes for Rodrigues' formula.
        self._K = np.array([[[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]] for a in self.axis])
        self._K2 = np.einsum("nij,njk->nik", self._K, self._K)
        self._z_axis = [bool(np.allclose(a, (0, 0, 1)) and not jp.any()) for a, jp in zip(self.axis, self.jpos)]
        d = data if data is not None else mujoco.MjData(model)
        if data is None:
            mujoco.mj_kinematics(model, d)
        self.set_base(Pose.from_pos_mat(d.xpos[self._base_body], d.xmat[self._base_body].reshape(3, 3)))

    def set_base(self, X_WB: Pose) -> None:
        """World pose of the frame the first joint's body hangs from (e.g. after the base moved)."""
        self.base_R, self.base_p = X_WB.rotation.copy(), X_WB.pos.copy()

    @property
    def base_body(self) -> int:
        """The body the first joint's body hangs from (the arm's mount)."""
        return self._base_body

    def set_base_from(self, model: mujoco.MjModel, qpos: np.ndarray, data: mujoco.MjData | None = None) -> Pose:
        """Place the base where ``model``'s kinematics at ``qpos`` put it (a mobile base's
        joints as odometry reads them); returns ``X_WB``."""
        d = data if data is not None else mujoco.MjData(model)
        d.qpos[:] = qpos[: model.nq]
        mujoco.mj_kinematics(model, d)
        b = self._base_body
        X = Pose.from_pos_mat(d.xpos[b].copy(), d.xmat[b].reshape(3, 3).copy())
        self.set_base(X)
        return X

    def fk(self, q: np.ndarray, frames: bool = False) -> FK:
        """Kinematics of (B, n) or (n,) configurations (``frames``: also every link's frame)."""
        q = np.atleast_2d(np.asarray(q, dtype=float))
        if self._C is not None:  # the passive joints placed from the actuated ones
            q = self.coupling.path_q(q)
        B, n = q.shape[0], self._m
        R = np.broadcast_to(self.base_R, (B, 3, 3))
        p = np.broadcast_to(self.base_p, (B, 3))
        s, c = np.sin(q), np.cos(q)
        axes = np.empty((B, n, 3))
        origins = np.empty((B, n, 3))
        fR = np.empty((B, n, 3, 3)) if frames else np.empty((0, n, 3, 3))
        fp = np.empty((B, n, 3)) if frames else np.empty((0, n, 3))
        eye = np.eye(3)
        R = np.ascontiguousarray(R)

        def rot(R: np.ndarray, M: np.ndarray) -> np.ndarray:  # R @ M for every b, as one 2-D product
            return (R.reshape(-1, 3) @ M).reshape(B, 3, 3)

        def vec(R: np.ndarray, v: np.ndarray) -> np.ndarray:  # R @ v for every b
            return (R.reshape(-1, 3) @ v).reshape(B, 3)

        for i in range(n):
            p = p + vec(R, self.p_fix[i])
            R = rot(R, self.R_fix[i])
            origins[:, i] = p + vec(R, self.jpos[i]) if self.jpos[i].any() else p
            axes[:, i] = vec(R, self.axis[i])
            if self._z_axis[i]:  # rotation about the body's z through its origin: mix two columns
                si, ci = s[:, i, None], c[:, i, None]
                x, y = R[:, :, 0], R[:, :, 1]
                R = np.stack([x * ci + y * si, y * ci - x * si, R[:, :, 2]], axis=2)
                if frames:
                    fR[:, i], fp[:, i] = R, p
                continue
            Rj = eye + s[:, i, None, None] * self._K[i] + (1 - c[:, i])[:, None, None] * self._K2[i]
            if self.jpos[i].any():  # rotation about an axis through jpos
                p = p + R @ (self.jpos[i] - np.einsum("bij,j->bi", Rj, self.jpos[i]))
            R = R @ Rj
            if frames:
                fR[:, i], fp[:, i] = R, p
        p_tip = p + vec(R, self.p_tip)
        R_tip = rot(R, self.R_tip)
        return FK(R_tip, p_tip, axes, origins, np.concatenate([origins, p_tip[:, None]], axis=1), fR, fp,
                  C=self._C)

    def pose(self, q: np.ndarray) -> Pose:
        f = self.fk(q)
        return Pose.from_pos_mat(f.p[0], f.R[0])

    def random(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` configurations uniform within the joint limits."""
        return rng.uniform(self.limits[:, 0], self.limits[:, 1], size=(n, self.n))
