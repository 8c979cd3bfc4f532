"""Cartesian control in a task frame: damped-least-squares differential IK feeding the
joint controller, plus hybrid force/position feedback through ``J^T`` (seed 001 §3.4.3,
fig. 5b and the two PI laws after eq. 4).

Per step: the desired pose and twist of the task frame T become joint velocities by
DLS IK (SVD of the Jacobian, singular values damped near zero); integrated, they are
the joint position targets, and differentiated, the acceleration feedforward. In the
directions the selection marks as force-controlled the IK reference follows the measured
pose (the joint PD does not fight the force loop) and

    tau_force = J^T (F_des + K_FP (F_des - F) + K_FI int_dT (F_des - F))

acts instead; in the position directions

    tau_pose = J^T (K_PP (x_des - x) + K_PI int_dT (x_des - x)).

Errors are integrated over a sliding window ``dT``. Forces are those the hand applies to
the environment, in the task frame, from the wrist F/T sensor after ``tare``. Gains and
the selection can be scheduled (ramped) over time with ``GainSchedule``.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import numpy as np

from autograsp.control.base import ControlStatus, finite, gains, saturation
from autograsp.control.joint import JointPD
from autograsp.control.model import GRAVITY, RobotModel
from autograsp.errors import ConfigError
from autograsp.spatial import Pose, rotation_error


def task_frame(pos=(0.0, 0.0, 0.0), quat=(1.0, 0.0, 0.0, 0.0)) -> Pose:
    """A task frame ``X_ET`` relative to the hand's tcp; the quaternion must be unit."""
    p, q = np.asarray(pos, dtype=float), np.asarray(quat, dtype=float)
    if p.shape != (3,) or q.shape != (4,) or not (np.all(np.isfinite(p)) and np.all(np.isfinite(q))):
        raise ConfigError(f"task frame: got pos={p.tolist()}, quat={q.tolist()}; expected 3 + 4 finite numbers")
    if abs(np.linalg.norm(q) - 1.0) > 1e-6:
        raise ConfigError(f"task frame: quaternion {q.tolist()} has norm {np.linalg.norm(q):.6f}; "
                          "a rigid transform needs a unit quaternion (wxyz)")
    return Pose(p, q)


def dls_pinv(J: np.ndarray, sigma_min: float = 0.05, damping: float = 0.05) -> np.ndarray:
    """Damped pseudo-inverse via SVD: singular values below ``sigma_min`` are damped.

    Each 1/s becomes s / (s^2 + l^2) with l^2 = damping^2 (1 - (s/sigma_min)^2) for
    s < sigma_min (Chiaverini 1997), so the inverse stays finite through singularities.
    """
    U, s, Vt = np.linalg.svd(J, full_matrices=False)
    lam2 = np.where(s < sigma_min, damping**2 * (1 - (s / sigma_min) ** 2), 0.0)
    inv = s / (s**2 + lam2)
    return (Vt.T * inv) @ U.T


@dataclass(frozen=True)
class CartesianGains:
    """Per-direction gains in the task frame (x, y, z, rx, ry, rz).

    Attributes:
        force: True where the direction is force-controlled.
        k_pp, k_pi: position P [N/m, N m/rad] and I [N/(m s)] gains.
        k_fp, k_fi: force P [-] and I [1/s] gains. (P at 1.0, not 0.1: sliding the pads
            under force away from the arm's base, where the arm's inertia couples the
            friction into the normal direction, chattered at 0.1: 10 N RMS against 0.45 N,
            ``bench control``.)
        k_fd: velocity damping in the force directions [N s/m, N m s/rad]; the seed's PI
            law alone rings against a stiff surface, so the force loop damps motion.
    """

    force: tuple[bool, ...] = (False,) * 6
    k_pp: tuple[float, ...] = (800.0, 800.0, 800.0, 20.0, 20.0, 20.0)
    k_pi: tuple[float, ...] = (8000.0, 8000.0, 8000.0, 100.0, 100.0, 100.0)
    k_fp: tuple[float, ...] = (1.0,) * 6
    k_fi: tuple[float, ...] = (5.0,) * 6
    k_fd: tuple[float, ...] = (150.0, 150.0, 150.0, 2.0, 2.0, 2.0)

    def __post_init__(self) -> None:
        if len(self.force) != 6:
            raise ConfigError(f"force: got {len(self.force)} flags; expected 6 (x, y, z, rx, ry, rz)")
        for name in ("k_pp", "k_pi", "k_fp", "k_fi", "k_fd"):
            gains(name, getattr(self, name), 6)

    def arrays(self) -> tuple[np.ndarray, ...]:
        return (np.array(self.force, dtype=bool), np.array(self.k_pp), np.array(self.k_pi),
                np.array(self.k_fp), np.array(self.k_fi), np.array(self.k_fd))


@dataclass
class GainSchedule:
    """Gains that change over time: at ``t`` [s] switch to ``gains`` (ramping the P and I
    gains linearly over ``ramp`` [s]; the selection switches at ``t``)."""

    steps: list[tuple[float, CartesianGains, float]] = field(default_factory=list)

    def add(self, t: float, gains: CartesianGains, ramp: float = 0.0) -> GainSchedule:
        if self.steps and t < self.steps[-1][0]:
            raise ConfigError(f"schedule: time {t} is before the previous step at {self.steps[-1][0]}")
        if ramp < 0:
            raise ConfigError(f"schedule: ramp {ramp} must be >= 0 s")
        self.steps.append((t, gains, ramp))
        return self

    def at(self, t: float, base: CartesianGains) -> tuple[np.ndarray, ...]:
        prev = base.arrays()
        for t_k, g, ramp in self.steps:
            if t < t_k:
                break
            new = g.arrays()
            a = 1.0 if ramp == 0 else min(1.0, (t - t_k) / ramp)
            prev = (new[0],) + tuple((1 - a) * p + a * q for p, q in zip(prev[1:], new[1:]))
        return prev


def hand_wrench_W(robot, model: RobotModel, sensed: bool = False, bias_S: np.ndarray | None = None) -> np.ndarray:
    """(6,) wrench the hand applies to its surroundings, world frame: the wrist F/T
    reading less ``bias_S`` (its zero, in the sensor's own frame), rotated by the sensor's
    pose (from the joint encoders through ``model``), less the hand's own weight.
    ``sensed``: the model already holds the current joint state."""
    R_WS = sensor_rotation(robot, model, sensed)
    w = robot.wrench()
    if bias_S is not None:
        w = w - bias_S
    # The sensor carries the hand's weight; what is left is the contact wrench, which the
    # hand applies to the environment with the opposite sign.
    f = R_WS @ w[:3] + model.hand_mass() * GRAVITY
    return np.concatenate([f, R_WS @ w[3:]])


def sensor_rotation(robot, model: RobotModel, sensed: bool = False) -> np.ndarray:
    """``R_WS``: the wrist sensor's orientation from the joint encoders."""
    if not sensed:
        model.set_state(robot.sensed_qpos())
        model.kinematics()
    return model.data.site_xmat[model.ft_site].reshape(3, 3).copy()


def to_sensor_frame(wrench_W: np.ndarray, R_WS: np.ndarray) -> np.ndarray:
    """A world-frame wrench in the sensor's frame. A sensor's offset lives in its own frame
    and turns with the hand: zeroed in the world frame, a 0.5 N offset reads as up to 1 N
    (100 g) once the wrist has turned."""
    return np.concatenate([R_WS.T @ wrench_W[:3], R_WS.T @ wrench_W[3:]])


class CartesianController:
    """Hybrid force/position control of a task frame on the hand.

    Args:
        robot: the simulator.
        joint: the joint controller underneath (gains, model, payload).
        model: the controller's robot model (kinematics, Jacobians, sensor frame).
        frame: ``X_ET``, the task frame relative to the tcp (``task_frame``).
        gains: the initial ``CartesianGains``.
        window: integration window dT [s].
        ik_gain: gain pulling the IK reference onto the target [1/s].
        bias: the force sensor's zero from an earlier ``tare``, in the sensor frame
            (default: tare now).
    """

    def __init__(self, robot, joint: JointPD, model: RobotModel, frame: Pose | None = None,
                 gains: CartesianGains | None = None, window: float = 0.5, ik_gain: float = 20.0,
                 bias: np.ndarray | None = None) -> None:
        if not window > 0:
            raise ConfigError(f"window: got {window!r}; expected a window > 0 s")
        self.robot, self.joint, self.model = robot, joint, model
        self.frame = frame if frame is not None else task_frame()
        self.gains = gains or CartesianGains()
        self.schedule = GainSchedule()
        self.t_start = robot.t
        self.ik_gain = ik_gain
        self.n_window = max(1, int(round(window / robot.dt)))
        self._ex: deque[np.ndarray] = deque(maxlen=self.n_window)
        self._ef: deque[np.ndarray] = deque(maxlen=self.n_window)
        self._sum_x = np.zeros(6)
        self._sum_f = np.zeros(6)
        self.q_ref = robot.arm_q()
        self.qd_ref = np.zeros(len(self.q_ref))
        self.target = self.pose()
        self.twist = np.zeros(6)
        self.force = np.zeros(6)
        self._bias = np.zeros(6)
        self.last_pose_error = np.zeros(6)
        self.last_force_error = np.zeros(6)
        self.last_tau = np.zeros(len(self.q_ref))
        if bias is None:
            self.tare()
        else:  # a tare taken earlier (before the hand touched anything)
            self._bias = finite("force bias", bias, (6,)).copy()

    # --- sensing -------------------------------------------------------------------------
    def _sense(self) -> Pose:
        self.model.set_state(self.robot.sensed_qpos(), self.robot.sensed_qvel())
        self.model.kinematics()
        return self.model.tcp_pose() @ self.frame

    def pose(self) -> Pose:
        """Measured pose ``X_WT`` of the task frame (from joint sensing)."""
        return self._sense()

    def _raw_force_W(self) -> np.ndarray:
        return hand_wrench_W(self.robot, self.model, sensed=True, bias_S=self._bias)

    def tare(self) -> None:
        """Zero the force sensor (seed 001 zeroes before every force-controlled sequence)."""
        self._sense()
        self._bias = np.zeros(6)
        self._bias = to_sensor_frame(self._raw_force_W(), sensor_rotation(self.robot, self.model, sensed=True))

    def measured_force(self, X: Pose | None = None) -> np.ndarray:
        """(6,) force [N] and torque [N m] the hand applies, in the task frame ``X`` (default:
        measured now)."""
        R = (X if X is not None else self.pose()).rotation
        fw = self._raw_force_W()
        return np.concatenate([R.T @ fw[:3], R.T @ fw[3:]])

    # --- targets -------------------------------------------------------------------------
    def set_target(self, X_WT: Pose, twist: np.ndarray | None = None, force: np.ndarray | None = None) -> None:
        """Desired task-frame pose, twist (world, linear; angular) and force (task frame)."""
        finite("target position", X_WT.pos, (3,))
        finite("target quaternion", X_WT.quat, (4,))
        self.target = X_WT
        self.twist = finite("target twist", twist if twist is not None else np.zeros(6), (6,))
        self.force = finite("target force", force if force is not None else np.zeros(6), (6,))

    def status(self) -> ControlStatus:
        err = float(np.linalg.norm(self.last_pose_error[:3]))
        return ControlStatus(err, saturation(self.last_tau, self.robot.torque_limits))

    # --- control law ---------------------------------------------------------------------
    def __call__(self, robot) -> np.ndarray:
        dt = robot.dt
        sel, k_pp, k_pi, k_fp, k_fi, k_fd = self.schedule.at(robot.t - self.t_start, self.gains)
        X = self._sense()
        R = X.rotation
        J = self.model.jacobian(X.pos)
        # Task-frame errors (pose: target minus measured).
        e_W = np.concatenate([self.target.pos - X.pos, rotation_error(self.target.rotation, X.rotation)])
        e_T = np.concatenate([R.T @ e_W[:3], R.T @ e_W[3:]])
        F = self.measured_force(X)
        ef = self.force - F
        pos_dir = ~sel
        # Sliding-window integrals.
        self._push(self._ex, e_T * pos_dir, "_sum_x")
        self._push(self._ef, ef * sel, "_sum_f")
        # IK reference: track the target in the position directions (twist feedforward plus
        # a pull onto the target), integrated to joint positions, differentiated to
        # accelerations.
        tw_T = np.concatenate([R.T @ self.twist[:3], R.T @ self.twist[3:]])
        v_T = (tw_T + self.ik_gain * self._ref_error(R)) * pos_dir
        J_pinv = dls_pinv(J)
        qd_new = J_pinv @ np.concatenate([R @ v_T[:3], R @ v_T[3:]])
        q = robot.arm_q()
        q_ref = self.q_ref + qd_new * dt
        # In the force directions the reference follows the measured pose, so that the
        # joint PD does not fight the force loop: drop the task-space part of q_ref - q there.
        dx = J @ (q_ref - q)
        dx_T = np.concatenate([R.T @ dx[:3], R.T @ dx[3:]]) * sel
        q_ref -= J_pinv @ np.concatenate([R @ dx_T[:3], R @ dx_T[3:]])
        qdd = (qd_new - self.qd_ref) / dt
        self.q_ref = np.clip(q_ref, robot.arm_limits[:, 0], robot.arm_limits[:, 1])
        self.qd_ref = qd_new
        # Joint layer: feedforward at the reference acceleration + low-gain PD.
        qd = robot.arm_qd()
        v_W = J @ qd
        v_T = np.concatenate([R.T @ v_W[:3], R.T @ v_W[3:]])
        tau = self.joint.kp * (self.q_ref - q) + self.joint.kd * (qd_new - qd)
        if sel.any():
            # The joint PD may not push in the force directions: remove the end-effector
            # wrench it would exert there (F = pinv(J^T) tau), leaving the force loop alone.
            F_pd = np.linalg.lstsq(J.T, tau, rcond=None)[0]
            F_pd_T = np.concatenate([R.T @ F_pd[:3], R.T @ F_pd[3:]]) * sel
            tau -= J.T @ np.concatenate([R @ F_pd_T[:3], R @ F_pd_T[3:]])
        tau += self.joint.feedforward_torque(robot, np.clip(qdd, -50, 50))
        # Hybrid feedback at the end effector, mapped by J^T (task frame -> world).
        w_pose_T = (k_pp * e_T + k_pi * self._sum_x * dt) * pos_dir
        # The integral is clamped to half the set force (anti-windup: a free approach
        # would otherwise charge it and the hand would slam into the surface).
        limit = 0.5 * np.maximum(np.abs(self.force), 1.0)
        f_int = np.clip(k_fi * self._sum_f * dt, -limit, limit)
        w_force_T = (self.force + k_fp * ef + f_int - k_fd * v_T) * sel
        w_T = w_pose_T + w_force_T
        w_W = np.concatenate([R @ w_T[:3], R @ w_T[3:]])
        tau += J.T @ w_W
        self.last_pose_error, self.last_force_error, self.last_tau = e_T, ef, tau
        return tau

    def _ref_error(self, R: np.ndarray) -> np.ndarray:
        """Target minus the IK reference's pose, in the task frame. Leaves the model at
        ``q_ref``: call after every use of the measured kinematics in a step."""
        m = self.model
        m.set_arm(self.q_ref)
        m.kinematics()
        X_ref = m.tcp_pose() @ self.frame
        e = np.concatenate([self.target.pos - X_ref.pos, rotation_error(self.target.rotation, X_ref.rotation)])
        return np.concatenate([R.T @ e[:3], R.T @ e[3:]])

    def _push(self, buf: deque, value: np.ndarray, attr: str) -> None:
        total = getattr(self, attr)
        if len(buf) == buf.maxlen:
            total -= buf[0]
        buf.append(value.copy())
        total += value
