"""Joint-space control: inverse-dynamics feedforward plus compliant PD (seed 001 eqs. 3-5).

``tau = M(q) qdd_des + h(q, qd) + Kp (q_des - q) + Kd (qd_des - qd) [+ tau_obj]``.

The feedforward comes from the controller's own ``RobotModel`` (which may differ from the
simulated robot), or, without one, from the simulated model itself (exact, and cheaper:
the bias forces MuJoCo has already computed). ``low_gains`` tunes the PD for seed 001's
200-300 ms rise time with a little more than critical damping.
"""

from __future__ import annotations

import numpy as np

from autograsp.control.base import ControlStatus, Payload, finite, gains, saturation
from autograsp.control.model import GRAVITY, RobotModel
from autograsp.control.trajectory import JointTrajectory
from autograsp.errors import ConfigError

# Stiff gains for the built-in 7-DOF arm [N m/rad, N m s/rad].
DEFAULT_KP = np.array([400.0, 400.0, 400.0, 400.0, 120.0, 120.0, 60.0])
DEFAULT_KD = np.array([40.0, 40.0, 40.0, 40.0, 8.0, 8.0, 4.0])


def low_gains(model: RobotModel, q: np.ndarray, rise_time: float = 0.25, zeta: float = 1.1) -> tuple[np.ndarray, np.ndarray]:
    """PD gains for a given 10-90 % rise time [s] and damping ratio, per joint.

    Each joint is treated as its own inertia ``M_ii(q)`` (armature included), closed
    by the feedforward into ``M_ii e'' + Kd e' + Kp e = 0``.
    """
    if not 0.01 <= rise_time <= 5.0:
        raise ConfigError(f"rise_time: got {rise_time!r}; allowed is 0.01-5 s")
    if not zeta > 0:
        raise ConfigError(f"zeta: got {zeta!r}; expected > 0")
    inertia = model.arm_inertia(q)
    # Rise time of a (near) critically damped second-order system: t_r ~ 3.36 / w_n.
    wn = 3.36 / rise_time
    return inertia * wn**2, 2 * zeta * inertia * wn


# Another arm's default gains, per joint, on the inertia it moves when the others are free
# (m_i = 1 / (M^-1)_ii at home; on their own inertias the iiwa's nearly coaxial joints 1
# and 3 rang against each other at 400 N m): at least ARM_WN, stiffened towards
# ARM_STIFFNESS times the joint's torque limit per radian (the Panda's 5-10; a light wrist
# at ARM_WN alone held a 0.7 kg book 0.02 rad off its path), never beyond ARM_WN_MAX
# (stable at a 2 ms step); critically damped.
ARM_WN, ARM_WN_MAX = 40.0, 120.0  # [rad/s]
ARM_STIFFNESS = 5.0  # [N m/rad per N m of torque limit]


def _builtin(robot) -> bool:
    world = getattr(robot, "cell", None) or robot.world
    return bool(world.robot.builtin_arm)


def arm_gains(robot) -> tuple[np.ndarray, np.ndarray]:
    """Default PD gains of a user's arm (``ARM_WN`` and the notes above it)."""
    world = getattr(robot, "cell", None) or robot.world
    model = RobotModel(world)
    model.set_arm(np.array(world.robot.home))
    model.kinematics()
    m = 1.0 / np.diag(np.linalg.inv(model.mass_matrix()))
    limit = np.abs(np.asarray(robot.torque_limits, dtype=float)).reshape(len(m), -1).max(axis=1)
    kp = np.clip(ARM_STIFFNESS * limit, m * ARM_WN**2, m * ARM_WN_MAX**2)
    return kp, 2.0 * np.sqrt(kp * m)


class JointPD:
    """Tracks a ``JointTrajectory`` (or holds a configuration) with feedforward + PD.

    Args:
        robot: the ``RobotInterface`` (joint limits, encoders, the robot's dynamics model).
        kp, kd: per-joint gains (scalar or (n,)), >= 0.
        feedforward: add ``M qdd_des + h``; off gives plain PD.
        model: the controller's robot model; None uses the simulated model (exact).
        payload: grasped point mass to compensate (eq. 5); needs ``model``.
    """

    def __init__(self, robot, kp=None, kd=None, feedforward: bool = True, model: RobotModel | None = None,
                 payload: Payload | None = None) -> None:
        n = len(robot.arm_limits)
        self.n = n
        if kp is None and kd is None and not _builtin(robot):
            kp, kd = arm_gains(robot)
        self.kp = gains("kp", kp, n, DEFAULT_KP if n == len(DEFAULT_KP) else None)
        self.kd = gains("kd", kd, n, DEFAULT_KD if n == len(DEFAULT_KD) else None)
        self.feedforward = feedforward
        self.model = model
        if payload is not None and model is None:
            raise ConfigError("payload: object mass compensation needs the controller's model (model=RobotModel(...))")
        self.payload = payload
        self._payload_model: RobotModel | None = model
        self.limits = robot.arm_limits
        self.torque_limits = robot.torque_limits
        self.traj: JointTrajectory | None = None
        self.t0 = 0.0
        self.q_hold = robot.arm_q()
        self.last_error = np.zeros(n)
        self.last_tau = np.zeros(n)

    def _check_limits(self, q: np.ndarray, what: str) -> None:
        lo, hi = self.limits[:, 0], self.limits[:, 1]
        bad = np.nonzero((q < lo - 1e-9) | (q > hi + 1e-9))[0]
        if len(bad):
            i = int(bad[0])
            raise ConfigError(f"{what}: joint {i + 1} target {q[i]:.4f} rad is outside its range "
                              f"[{lo[i]:.4f}, {hi[i]:.4f}] rad")

    def hold(self, q: np.ndarray) -> None:
        q = finite("hold target", q, (self.n,))
        self._check_limits(q, "hold target")
        self.traj = None
        self.q_hold = q.copy()

    def follow(self, traj: JointTrajectory, t0: float) -> None:
        w = finite("trajectory waypoints", traj.waypoints, traj.waypoints.shape)
        for k, q in enumerate(w):
            self._check_limits(q, f"trajectory waypoint {k}")
        self.traj, self.t0 = traj, t0

    def done(self, t: float) -> bool:
        return self.traj is None or t - self.t0 >= self.traj.duration

    def set_payload(self, payload: Payload | None, model: RobotModel | None = None) -> None:
        """Compensate ``payload`` from now on (None: stop). Without a controller model
        (the robot's own dynamics), ``model`` gives its Jacobian."""
        if payload is not None and self.model is None and model is None:
            raise ConfigError("payload: object mass compensation needs a robot model (model=RobotModel(...))")
        self.payload = payload
        self._payload_model = self.model or model

    def payload_torque(self, robot) -> np.ndarray:
        """Eq. 5: J^T of the force that holds the payload's point mass up (its moment about
        the tcp included through the Jacobian at the mass's position)."""
        if self.payload is None or self.payload.mass <= 0:
            return np.zeros(self.n)
        m = self._payload_model
        assert m is not None  # (set_payload needs one)
        if m is not self.model:  # (the controller's own ran its inverse dynamics at this state)
            m.set_state(robot.sensed_qpos())
            m.kinematics()
        X = m.tcp_pose()
        J = m.jacobian(X.pos + X.rotation @ np.asarray(self.payload.com_E))
        return J[:3].T @ (-self.payload.mass * GRAVITY)

    def status(self) -> ControlStatus:
        return ControlStatus(float(np.linalg.norm(self.last_error)), saturation(self.last_tau, self.torque_limits))

    def __call__(self, robot) -> np.ndarray:
        q = robot.arm_q()
        qd = robot.arm_qd()
        if self.traj is None and self.model is None:
            # Holding with the exact model: in-place arithmetic, as this runs every step.
            err = np.subtract(self.q_hold, q, out=self.last_error)
            tau = self.kp * err
            tau -= self.kd * qd
            if self.feedforward:
                tau += robot.bias_torques()
                if self.payload is not None:
                    tau += self.payload_torque(robot)
            self.last_tau = tau
            return tau
        if self.traj is None:
            q_des, qd_des, qdd_des = self.q_hold, np.zeros(self.n), np.zeros(self.n)
        else:
            q_des, qd_des, qdd_des = self.traj.sample(robot.t - self.t0)
        err = np.subtract(q_des, q, out=self.last_error)
        tau = self.kp * err + self.kd * (qd_des - qd)
        if self.feedforward:
            tau += self.feedforward_torque(robot, qdd_des)
        self.last_tau = tau
        return tau

    def feedforward_torque(self, robot, qdd_des: np.ndarray) -> np.ndarray:
        """``M(q) qdd_des + h(q, qd)`` (+ eq. 5) from the controller's model at the sensed
        state (without one, the robot's own model, as a torque-controlled arm reports it)."""
        if self.model is None:
            tau = robot.bias_torques() + robot.inertia_times(qdd_des)
        else:
            self.model.set_state(robot.sensed_qpos(), robot.sensed_qvel())
            tau = self.model.inverse(qdd_des)
        if self.payload is not None:
            tau = tau + self.payload_torque(robot)
        return tau
