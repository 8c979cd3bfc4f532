"""Inverse kinematics: a fast first-solution solver and seed 001's optimal IK (eq. 6).

Fast mode (``IKSolver.solve``): damped Newton (Levenberg-Marquardt, damping from the
error, Sugihara 2011) on MuJoCo's kinematics of the robot alone, from the given guess and
then from seeded random configurations until one converges.

Optimal mode (``IKSolver.solve_optimal``): eq. 6 iterated on ``n`` random configurations
at once (vectorised ``Chain``):

    q <- q + J^+ (x_des - f(q)) - (I - J^+ J) dC/dq

with ``C`` a weighted sum of the seed's features (``IKCosts``): clearance of the arm's
joints from the table and from obstacles (any signed-distance function), joint-limit
avoidance, manipulability ``sqrt(det(J J^T))`` (analytic gradient from the kinematic
Hessian), line of sight from a camera to the tool, and distance to a preferred posture.
Of the starts that meet every constraint the lowest cost wins. ``free`` drops task rows
(in the target frame): ``"rz"`` leaves the rotation about the target's z free (a
cylinder's axis), ``"rx ry rz"`` asks for the position only. ``solve_pair`` solves a pick
and a place pose jointly with a cost on the configuration distance between them.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from autograsp.errors import ConfigError
from autograsp.kinematics.chain import FK, Chain, cross
from autograsp.kinematics.ik_types import (
    DROP_SCHEDULE,
    POS_TOL,
    ROT_TOL,
    IKCosts,
    IKResult,
    check_target,
    check_tol,
    mask_info,
    task_mask,
)
from autograsp.spatial import Pose, as_slice

__all__ = ["IKCosts", "IKResult", "IKSolver"]

TILT_TOL = np.radians(2.0)  # [rad] how far a target may lean from a fixed tool direction


def _fixed_tool_axis(chain: Chain) -> np.ndarray | None:
    """The tool's z in the world when every configuration leaves it the same (an arm that
    keeps its tool vertical with a parallel linkage), else None."""
    q = chain.random(np.random.default_rng(0), 16)
    z = chain.fk(q).R[:, :, 2]
    return z[0].copy() if float(np.max(np.abs(z - z[0]))) < 1e-6 else None


def _turn_onto(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The smallest rotation taking unit vector ``a`` onto unit vector ``b``."""
    v, c = np.cross(a, b), float(a @ b)
    if c < -0.999999:
        raise ValueError("opposite directions")
    K = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
    return np.eye(3) + K + K @ K / (1.0 + c)


class IKSolver:
    """IK of the arm to the tool site, on a robot-only copy of the model.

    Args:
        world: the built world (its robot is modelled; the simulation is untouched).
    """

    def __init__(self, world) -> None:
        from autograsp.control.model import RobotModel

        self.robot = RobotModel(world)
        self.model, self.data = self.robot.model, self.robot.data
        cfg = world.robot
        self.qadr, self.dadr = self.robot.arm_qadr, self.robot.arm_dof
        self._qslice, self._dslice = as_slice(self.qadr), as_slice(self.dadr)
        # Scratch arrays of the fast loop (an IKSolver is not for concurrent use).
        self._work = (np.zeros(4), np.zeros(6), np.zeros(3), np.zeros((6, len(self.qadr))))
        self.site = self.robot.tcp
        cp = self.robot.coupling  # passive joints placed from the arm's, their Jacobian columns folded in
        self._coupled = (cp.qadr(self.model), cp.dofadr(self.model), cp.C, cp.c0) if cp.coupled else None
        mujoco.mj_kinematics(self.model, self.data)
        self.chain = Chain(self.model, cfg.arm_joints, cfg.tcp_site, self.data)
        self.limits = self.chain.limits
        self._lo, self._hi = self.limits[:, 0].copy(), self.limits[:, 1].copy()
        self._centre = 0.5 * (self._lo + self._hi)
        self._jp = np.zeros((3, self.model.nv))
        self._jr = np.zeros((3, self.model.nv))
        self.table_z = world.scene.table.top_z
        self.world = world
        self._ready: np.ndarray | None = None
        self.tool_axis = _fixed_tool_axis(self.chain)  # None, or the one way a linkage keeps the tool pointing
        self.lm_damping = 0.03  # Levenberg-Marquardt damping per squared error
        self.max_step = 2.5  # largest joint change per iteration [rad]

    def ready_q(self, rng: np.random.Generator | None = None) -> np.ndarray:
        """The IK seed for grasps: the robot's ``ready`` configuration, or one found by IK
        from home with the tool pointing down 25 cm over the table, 45 cm from the arm's
        base towards the table's middle (cached)."""
        if self._ready is None:
            cfg = self.world.robot
            if cfg.ready is not None:
                self._ready = np.array(cfg.ready, dtype=float)
            else:
                base = self.chain.base_p
                to = np.array([*self.world.scene.table.center, 0.0]) - np.array([base[0], base[1], 0.0])
                to = to / max(float(np.linalg.norm(to)), 1e-9)
                p = np.array([base[0], base[1], self.table_z + 0.25]) + 0.45 * to
                down = np.array([0.0, 0.0, -1.0])
                R = np.column_stack([to, np.cross(down, to), down])
                home = np.array(cfg.home, dtype=float)
                r = self.solve(Pose.from_pos_mat(p, R), home, rng or np.random.default_rng(0), restarts=20)
                self._ready = r.q.copy() if r.success else home
        return self._ready.copy()

    @classmethod
    def for_robot(cls, robot) -> IKSolver:
        """A solver of a ``RobotInterface``'s cell, its base where the robot senses it."""
        ik = cls(robot.cell)
        ik.set_base(robot.sensed_qpos())
        return ik

    def set_base(self, qpos: np.ndarray) -> None:
        """Take the base's pose (mobile base joints) from a state vector of the world's
        layout (``RobotInterface.sensed_qpos``: odometry for a mobile base)."""
        self.robot.set_state(qpos)
        mujoco.mj_kinematics(self.model, self.data)
        b = self.chain._base_body
        self.chain.set_base(Pose.from_pos_mat(self.data.xpos[b], self.data.xmat[b].reshape(3, 3)))

    def fk(self, q: np.ndarray) -> Pose:
        d = self.data
        self.robot.set_arm(q)
        mujoco.mj_kinematics(self.model, d)
        return Pose.from_pos_mat(d.site_xpos[self.site], d.site_xmat[self.site].reshape(3, 3))

    # --- fast mode -------------------------------------------------------------------------
    def solve(self, target: Pose, q0: np.ndarray | None = None, rng: np.random.Generator | None = None,
              restarts: int = 20, free: str = "", pos_tol: float = POS_TOL, rot_tol: float = ROT_TOL,
              max_iter: int = 40, base_qpos: np.ndarray | None = None) -> IKResult:
        """First solution: from ``q0`` (default: the joint centres), then from up to
        ``restarts`` random configurations drawn from ``rng``.

        An arm whose tool keeps its direction (``tool_axis``: a desktop arm's parallel
        linkage) goes to the target turned to point that way, when it leans at most
        ``TILT_TOL`` from it (a perceived table's tilt); a target leaning more is out of
        its reach."""
        check_target(target)
        if self.tool_axis is not None:
            z = target.rotation[:, 2]
            lean = float(np.arccos(np.clip(z @ self.tool_axis, -1.0, 1.0)))
            if lean > TILT_TOL:
                q = np.asarray(q0 if q0 is not None else self._centre, dtype=float)
                return IKResult(False, q, np.inf, lean, 0,
                                f"unreachable: the arm's tool always points {np.round(self.tool_axis, 3).tolist()}; "
                                f"the target leans {np.degrees(lean):.1f} deg from it")
            target = Pose.from_pos_mat(target.pos, _turn_onto(z, self.tool_axis) @ target.rotation)
        return self._solve(target, q0, rng, restarts, free, pos_tol, rot_tol, max_iter, base_qpos)

    def _solve(self, target: Pose, q0: np.ndarray | None, rng: np.random.Generator | None, restarts: int,
               free: str, pos_tol: float, rot_tol: float, max_iter: int, base_qpos: np.ndarray | None) -> IKResult:
        check_tol(pos_tol, rot_tol)
        keep, n_pos, masked, n_rows = mask_info(free)
        if base_qpos is not None:
            self.set_base(base_qpos)
        lo, hi = self._lo, self._hi
        if q0 is None:
            q0 = self._centre
        q0 = np.asarray(q0, dtype=float)
        if q0.shape != (self.chain.n,) or not np.all(np.isfinite(q0)):
            raise ConfigError(f"IK initial guess: got {q0.tolist()}; expected {self.chain.n} finite joint angles")
        p_t = target.pos
        R_t = target.rotation if masked else np.eye(3)
        quat_t = np.asarray(target.quat, dtype=float)
        d, m = self.data, self.model
        site, qadr, dadr = self.site, self._qslice, self._dslice
        jp, jr = self._jp, self._jr
        quat, e, r_loc, J = self._work
        max_step = self.max_step
        A = np.zeros((n_rows, n_rows))
        rhs = np.zeros(n_rows)
        diag = A.reshape(-1)[:: n_rows + 1]  # a view on A's diagonal
        lm = self.lm_damping
        coupled = self._coupled
        best: tuple[float, np.ndarray, float, float] | None = None
        n_starts = 1 + (restarts if rng is not None else 0)
        total_it = 0
        for k in range(n_starts):
            q = np.clip(q0, lo, hi) if k == 0 or rng is None else rng.uniform(lo, hi)
            prev = np.inf
            for it in range(max_iter):
                total_it += 1
                if coupled is None:
                    d.qpos[qadr] = q
                else:
                    d.qpos[coupled[0]] = coupled[2] @ q + coupled[3]
                mujoco.mj_kinematics(m, d)
                xmat = d.site_xmat[site]
                np.subtract(p_t, d.site_xpos[site], out=e[:3])
                mujoco.mju_mat2Quat(quat, xmat)
                mujoco.mju_subQuat(r_loc, quat_t, quat)  # rotation taking quat to quat_t, local frame
                mujoco.mju_mulMatVec3(e[3:], xmat, r_loc)  # ... in the world
                if masked:  # drop rows in the target frame
                    e_k = np.concatenate([R_t.T @ e[:3], R_t.T @ e[3:]])[keep]
                else:
                    e_k = e
                e_pos, e_rot = e_k[:n_pos], e_k[n_pos:]
                ep = math.sqrt(e_pos @ e_pos)
                er = math.sqrt(e_rot @ e_rot)
                if ep < pos_tol and er < rot_tol:
                    return IKResult(True, q, ep, er, total_it, "", starts=k + 1)
                err = ep * ep + er * er
                if it >= 8 and err > 0.9 * prev:  # stalled (a joint limit or a local minimum): restart
                    break
                if it % 4 == 0:
                    prev = err
                mujoco.mj_comPos(m, d)  # the Jacobian needs the com-based dof frames
                mujoco.mj_jacSite(m, d, jp, jr, site)
                if coupled is None:
                    J[:3] = jp[:, dadr]
                    J[3:] = jr[:, dadr]
                else:
                    J[:3] = jp[:, coupled[1]] @ coupled[2]
                    J[3:] = jr[:, coupled[1]] @ coupled[2]
                J_k = np.vstack([R_t.T @ J[:3], R_t.T @ J[3:]])[keep] if masked else J
                np.matmul(J_k, J_k.T, out=A)
                diag += err * lm + 1e-9
                mujoco.mju_cholFactor(A, 0.0)
                mujoco.mju_cholSolve(rhs, A, e_k)
                dq = J_k.T @ rhs
                step2 = dq @ dq  # limit the step's norm
                if step2 > max_step * max_step:
                    dq *= max_step / math.sqrt(step2)
                q += dq
                np.minimum(np.maximum(q, lo, out=q), hi, out=q)
            score = ep + 0.1 * er
            if best is None or score < best[0]:
                best = (score, q.copy(), ep, er)
        assert best is not None
        return IKResult(False, best[1], best[2], best[3], total_it,
                        f"unreachable: no solution within {pos_tol:g} m / {rot_tol:g} rad from {n_starts} starts "
                        f"(best {best[2] * 1000:.2f} mm, {np.rad2deg(best[3]):.2f} deg off)", starts=n_starts)

    # --- optimal mode (eq. 6) ----------------------------------------------------------------
    def cost(self, f: FK, q: np.ndarray, costs: IKCosts) -> tuple[np.ndarray, np.ndarray]:
        """Null-space cost (B,) and its gradient (B, n) at configurations ``q``."""
        B, n = q.shape
        C = np.zeros(B)
        g = np.zeros((B, n))
        lo, hi = self.limits[:, 0], self.limits[:, 1]
        if costs.joint_limits > 0:
            mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
            u = (q - mid) / half
            C += costs.joint_limits * np.sum(u**2, 1) / n
            g += costs.joint_limits * 2 * u / half / n
        if costs.posture > 0:
            dq = q - np.asarray(costs.preferred)
            C += costs.posture * np.sum(dq**2, 1)
            g += costs.posture * 2 * dq
        J = f.jacobian()
        if costs.manipulability > 0:
            A = J @ J.transpose(0, 2, 1)
            w = np.sqrt(np.clip(np.linalg.det(A), 0, None))
            C -= costs.manipulability * w
            g -= costs.manipulability * (w[:, None] * self._dlog_manipulability(f, J, A))
        pts = f.link_points  # joint origins + tip
        Jp = self._point_jacobians(f)  # (B, P, 3, n)
        if costs.clearance > 0:
            z0 = costs.table_z if costs.table_z is not None else self.table_z
            pen = np.clip(costs.clearance_m - (pts[..., 2] - z0), 0, None)
            pen[:, :2] = 0.0  # the base joints sit on the table mount
            C += costs.clearance * np.sum(pen**2, 1)
            g += costs.clearance * np.einsum("bp,bpn->bn", -2 * pen, Jp[:, :, 2, :])
            if costs.sdf is not None:
                dist, grad = costs.sdf(pts.reshape(-1, 3))
                pen = np.clip(costs.clearance_m - dist.reshape(B, -1), 0, None)
                C += costs.clearance * np.sum(pen**2, 1)
                g += costs.clearance * np.einsum("bp,bpk,bpkn->bn", -2 * pen, grad.reshape(B, -1, 3), Jp)
        if costs.line_of_sight > 0:
            c = np.asarray(costs.camera, dtype=float)
            tool = pts[:, -1]
            seg = tool - c
            L2 = np.sum(seg**2, 1, keepdims=True) + 1e-12
            inner = pts[:, 2:-1]  # the forearm and wrist, not the tool itself
            t = np.clip(np.sum((inner - c) * seg[:, None], 2) / L2, 0, 1)
            closest = c + t[..., None] * seg[:, None]
            v = inner - closest
            dist = np.linalg.norm(v, axis=2) + 1e-12
            pen = np.clip(costs.sight_radius_m - dist, 0, None)
            C += costs.line_of_sight * np.sum(pen**2, 1)
            # d dist / d point = v / |v|; d dist / d tool = -t v / |v| (the closest point's
            # own motion along the segment does not change the distance to first order).
            dd = v / dist[..., None]
            g += costs.line_of_sight * np.einsum("bp,bpk,bpkn->bn", -2 * pen, dd, Jp[:, 2:-1])
            g += costs.line_of_sight * np.einsum("bp,bpk,bkn->bn", -2 * pen, -t[..., None] * dd, Jp[:, -1])
        return C, g

    @staticmethod
    def _dlog_manipulability(f: FK, J: np.ndarray, A: np.ndarray) -> np.ndarray:
        """(B, n) gradient of log sqrt(det(J J^T)): trace(A^-1 dJ/dq_i J^T) = sum_j dJ_i[:, j] . W[:, j]
        with W = A^-1 J. For revolute joints (a_k axes, Jl_k linear columns) the kinematic
        Hessian is d(Jl_j)/dq_i = a_i x Jl_j (i < j) or a_j x Jl_i (i >= j) and
        d(a_j)/dq_i = a_i x a_j (i < j), so by the triple product the sum is
            a_i . sum_{j > i} (Jl_j x Wl_j + a_j x Wa_j) + Jl_i . sum_{j <= i} (Wl_j x a_j),
        a suffix and a prefix sum: O(n) cross products instead of O(n^2)."""
        W = np.linalg.solve(A + 1e-12 * np.eye(6), J)  # (B, 6, n)
        a = f.axes  # (B, n, 3)
        Jl = J[:, :3, :].transpose(0, 2, 1)
        Wl, Wa = W[:, :3, :].transpose(0, 2, 1), W[:, 3:, :].transpose(0, 2, 1)
        u = cross(Jl, Wl) + cross(a, Wa)  # (B, n, 3)
        suffix = np.cumsum(u[:, ::-1], axis=1)[:, ::-1]  # sum_{j >= i}
        suffix = np.concatenate([suffix[:, 1:], np.zeros_like(suffix[:, :1])], axis=1)  # sum_{j > i}
        prefix = np.cumsum(cross(Wl, a), axis=1)  # sum_{j <= i}
        return np.sum(a * suffix, 2) + np.sum(Jl * prefix, 2)

    @staticmethod
    def _point_jacobians(f: FK) -> np.ndarray:
        """(B, P, 3, n) position Jacobians of the link points: joint i moves point k
        (origin of joint k, or the tip) by a_i x (p_k - o_i) when i < k."""
        pts = f.link_points
        B, P, _ = pts.shape
        n = f.axes.shape[1]
        J = cross(f.axes[:, None, :, :], pts[:, :, None, :] - f.origins[:, None, :, :])  # (B, P, n, 3)
        k = np.arange(P)[:, None]
        i = np.arange(n)[None, :]
        J = J * (i < k)[None, :, :, None]
        return J.transpose(0, 1, 3, 2)

    def _task_error(self, f: FK, target: Pose, keep: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Errors (B, m) and Jacobians (B, m, n) in the target frame, kept rows only; plus
        (B, 2) position and rotation error norms."""
        R_t = target.rotation
        e_p = target.pos - f.p
        R_err = R_t[None] @ f.R.transpose(0, 2, 1)
        e_r = _log_so3(R_err)
        e = np.concatenate([e_p @ R_t, e_r @ R_t], 1)
        J = f.jacobian()
        Jt = np.concatenate([R_t.T @ J[:, :3], R_t.T @ J[:, 3:]], 1)
        e, Jt = e[:, keep], Jt[:, keep]
        npos = int(keep[:3].sum())
        norms = np.stack([np.linalg.norm(e[:, :npos], axis=1), np.linalg.norm(e[:, npos:], axis=1)], 1)
        return e, Jt, norms

    def solve_optimal(self, target: Pose, rng: np.random.Generator, n: int = 100, costs: IKCosts | None = None,
                      free: str = "", pos_tol: float = POS_TOL, rot_tol: float = ROT_TOL, max_iter: int = 16,
                      step: float = 2.0, starts: np.ndarray | None = None) -> IKResult:
        """Eq. 6 on ``n`` random starts; the lowest-cost start that meets the constraints."""
        res = self._optimal_batch(target, rng, n, costs or IKCosts(), free, pos_tol, rot_tol, max_iter, step, starts)
        q, ok, C, norms = res
        if not ok.any():
            i = int(np.argmin(norms[:, 0] + 0.1 * norms[:, 1]))
            return IKResult(False, q[i], float(norms[i, 0]), float(norms[i, 1]), max_iter,
                            f"unreachable: none of {n} starts met {pos_tol:g} m / {rot_tol:g} rad "
                            f"(best {norms[i, 0] * 1000:.2f} mm, {np.rad2deg(norms[i, 1]):.2f} deg off)",
                            float(C[i]), n)
        i = int(np.flatnonzero(ok)[np.argmin(C[ok])])
        return IKResult(True, q[i], float(norms[i, 0]), float(norms[i, 1]), max_iter, "", float(C[i]), n)

    def _optimal_batch(self, target, rng, n, costs, free, pos_tol, rot_tol, max_iter, step, starts=None):
        check_target(target)
        check_tol(pos_tol, rot_tol)
        if n < 1:
            raise ConfigError(f"IK restarts: got {n}; expected at least 1")
        keep = task_mask(free)
        lo, hi = self.limits[:, 0], self.limits[:, 1]
        if starts is None:  # the joint centres and n - 1 random configurations
            q = np.vstack([0.5 * (lo + hi), self.chain.random(rng, n - 1)])
        else:
            q = np.clip(np.atleast_2d(np.asarray(starts, dtype=float)), lo, hi)
        eye = np.eye(self.chain.n)
        # Phase 1 converges the task (damped Newton); phase 2 descends C in the task's null
        # space (eq. 6) on the starts that converged; the last iterations polish the task.
        polish = 4
        for it in range(max_iter):
            f = self.chain.fk(q)
            e, J, norms = self._task_error(f, target, keep)
            m = e.shape[1]
            lam = self.lm_damping * np.sum(e**2, 1)[:, None, None] + 1e-9
            Jpinv = J.transpose(0, 2, 1) @ np.linalg.inv(J @ J.transpose(0, 2, 1) + lam * np.eye(m))  # (B, n, m)
            dq = np.einsum("bnm,bm->bn", Jpinv, e)
            # Drop the starts that are not converging (a joint limit, a far local minimum).
            for at, radius in DROP_SCHEDULE:
                alive = norms[:, 0] < radius
                if it == at and alive.any() and not alive.all():
                    q, dq, Jpinv, J, f, norms = q[alive], dq[alive], Jpinv[alive], J[alive], _take(f, alive), norms[alive]
            near = norms[:, 0] < 1e-3
            if it < max_iter - polish and near.any():
                idx = np.flatnonzero(near)
                _, g = self.cost(_take(f, idx), q[idx], costs)
                N = eye - Jpinv[idx] @ J[idx]
                dq[idx] -= step * np.einsum("bij,bj->bi", N, g)
            elif it >= max_iter - polish and np.all((norms[:, 0] < pos_tol) | ~near):
                break
            big = np.max(np.abs(dq), 1, keepdims=True)
            dq *= np.minimum(1.0, self.max_step / np.maximum(big, 1e-12))
            q = np.clip(q + dq, lo, hi)
        f = self.chain.fk(q)
        _, _, norms = self._task_error(f, target, keep)
        C, _ = self.cost(f, q, costs)
        ok = (norms[:, 0] < pos_tol) & (norms[:, 1] < rot_tol)
        return q, ok, C, norms

    def solve_pair(self, pick: Pose, place: Pose, rng: np.random.Generator, n: int = 100,
                   costs: IKCosts | None = None, distance_weight: float = 1.0, free_pick: str = "",
                   free_place: str = "", pos_tol: float = POS_TOL, rot_tol: float = ROT_TOL) -> tuple[IKResult, IKResult]:
        """Pick and place configurations solved jointly: the pair of converged starts with
        the lowest ``C(q_pick) + C(q_place) + w ||q_pick - q_place||^2``."""
        costs = costs or IKCosts()
        qa, oka, Ca, na = self._optimal_batch(pick, rng, n, costs, free_pick, pos_tol, rot_tol, 16, 2.0)
        qb, okb, Cb, nb = self._optimal_batch(place, rng, n, costs, free_place, pos_tol, rot_tol, 16, 2.0)
        if not oka.any() or not okb.any():
            which = "pick" if not oka.any() else "place"
            fail = IKResult(False, np.zeros(self.chain.n), np.inf, np.inf, 60, f"unreachable: no {which} configuration", 0.0, n)
            return fail, fail
        ia, ib = np.flatnonzero(oka), np.flatnonzero(okb)
        D = np.sum((qa[ia, None] - qb[None, ib]) ** 2, 2)
        total = Ca[ia, None] + Cb[None, ib] + distance_weight * D
        a, b = np.unravel_index(np.argmin(total), total.shape)
        i, j = ia[a], ib[b]
        return (IKResult(True, qa[i], float(na[i, 0]), float(na[i, 1]), 60, "", float(Ca[i]), n),
                IKResult(True, qb[j], float(nb[j, 0]), float(nb[j, 1]), 60, "", float(Cb[j]), n))


def _take(f: FK, idx: np.ndarray) -> FK:
    return FK(f.R[idx], f.p[idx], f.axes[idx], f.origins[idx], f.link_points[idx])


def _log_so3(R: np.ndarray) -> np.ndarray:
    """(B, 3) axis-angle vectors of (B, 3, 3) rotations."""
    tr = np.clip((np.trace(R, axis1=1, axis2=2) - 1) / 2, -1.0, 1.0)
    theta = np.arccos(tr)
    v = np.stack([R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0], R[:, 1, 0] - R[:, 0, 1]], 1)
    s = np.sin(theta)
    small = s < 1e-6
    out = np.where(small[:, None], 0.5 * v, v * (theta / np.where(small, 1.0, 2 * s))[:, None])
    # Near pi the vee of the antisymmetric part vanishes: take the axis from R + I.
    near_pi = (theta > np.pi - 1e-3)
    if near_pi.any():
        for b in np.flatnonzero(near_pi):
            M = R[b] + np.eye(3)
            k = int(np.argmax(np.linalg.norm(M, axis=0)))
            axis = M[:, k] / np.linalg.norm(M[:, k])
            out[b] = axis * theta[b]
    return out
