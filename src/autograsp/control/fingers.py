"""Finger control (seed 001 eq. 2) and the parallel gripper's equivalent.

Three-finger hand, per finger, in tendon coordinates (q = proximal + distal angle):

    tau = tau_des + Kp (q_des - q) + Kd (qd_des - qd) + Lp (tau_des - tau_knuckle)

with ``tau_knuckle`` the strain-gauge (knuckle torque sensor) reading. Kp large and Lp zero
is stiff position control; Kp zero and Lp large is force control, and the finger then
closes with the desired force until it stalls on the object. (The ``tau_des`` feedforward
is added to eq. 2 so that the force loop has no steady-state error.) The torque is
realised through the tendon's position servo: ``ctrl = q + tau / kp_servo``.

A desired fingertip force becomes ``tau_des = F_des * lever`` at the touch point. The
knuckle torque also carries the moments of friction at the contacts and of the distal
spring, so ``F_des * lever`` alone leaves the normal force some 10 % off; where the hand
has tactile pads, a slow integral on their normal force (``ki_touch``) trims ``tau_des``
until the sensed force matches (an outer loop around eq. 2; 0 turns it off).

Parallel gripper: width control with a force limit (the actuator's force range).
"""

from __future__ import annotations

import mujoco
import numpy as np

from autograsp.control.base import finite, gains
from autograsp.errors import CommandError, ConfigError


class FingerController:
    """Eq. 2 on each finger of the three-finger hand; call once per step (``robot.hand_controller``).

    Args:
        robot: a ``RobotInterface`` with the built-in three-finger hand.
        kp, kd, lp: per-finger gains [N m/rad, N m s/rad, -], scalars or (3,).
        ki_touch: integral gain [1/s] of the tactile force trim (ignored without pads).
    """

    def __init__(self, robot, kp=0.0, kd=0.02, lp=2.0, ki_touch: float = 3.0) -> None:
        hand = robot.cell.robot.hand
        if hand.driver != "tendon":
            raise ConfigError(f"FingerController: the hand is {hand.kind!r}; it drives the three_finger hand "
                              "(use GripperController for the parallel gripper)")
        m = robot.cell.model
        self.robot = robot
        self.kp, self.kd, self.lp = gains("kp", kp, 3), gains("kd", kd, 3), gains("lp", lp, 3)
        self.ki_touch = float(gains("ki_touch", ki_touch, 1)[0])
        self.has_touch = len(hand.touch_sensors) == 3
        self._trim = np.zeros(3)
        act = [m.actuator(a).id for a in hand.actuators]
        self.kp_servo = m.actuator_gainprm[act, 0].copy()
        self.torque_limit = m.actuator_forcerange[act, 1].copy()
        self.q_des = np.full(3, -0.3)
        self.qd_des = np.zeros(3)
        self.tau_des = np.zeros(3)
        self._levers = _PadLevers(m, hand)
        self.force_des = np.zeros(3)
        self.last_tau = np.zeros(3)

    def position(self) -> np.ndarray:
        """Finger positions: tendon lengths = proximal + distal angles [rad]."""
        return self.robot.hand_q()

    def knuckle_torque(self) -> np.ndarray:
        """Flexion torque at each knuckle [N m], positive when the finger presses closed."""
        return self.robot.knuckle_torques()

    def fingertip_lever(self) -> np.ndarray:
        """Lever from each knuckle axis to where that finger touches [m]: each pad's centre
        of pressure (its tactile reading, placed by the finger's joint encoders) weighted
        by the force the pad senses, or the fingertip pad's middle when the finger touches
        nothing."""
        pads = self.robot.pad_contacts() if self.has_touch else None
        return self._levers(self.robot.hand_posture(), pads)

    def set_position(self, q_des, qd_des=None) -> None:
        self.q_des = finite("finger position target", np.broadcast_to(q_des, (3,)), (3,)).copy()
        self.qd_des = finite("finger velocity target", np.zeros(3) if qd_des is None else np.broadcast_to(qd_des, (3,)), (3,)).copy()

    def set_force(self, force_N) -> None:
        """Desired fingertip force per finger [N], converted to knuckle torque at the tip lever."""
        f = finite("finger force", np.broadcast_to(force_N, (3,)), (3,))
        if np.any(f < 0):
            raise CommandError(f"finger force: got {f.tolist()}; expected forces >= 0 N (0 opens compliantly)")
        self.force_des = f.copy()
        self._trim[:] = 0.0
        self.tau_des = f * self.fingertip_lever()
        if np.any(self.tau_des > self.torque_limit):
            i = int(np.argmax(self.tau_des - self.torque_limit))
            raise CommandError(f"finger force: {f[i]:.1f} N needs {self.tau_des[i]:.2f} N m at finger {i + 1}; "
                               f"the tendon gives at most {self.torque_limit[i]:.2f} N m")

    def __call__(self, robot) -> None:
        qd = robot.hand_qd()
        if self.force_des.any():  # keep the torque matched to where the finger touches
            lever = self.fingertip_lever()
            if self.has_touch and self.ki_touch > 0:
                touch = robot.finger_touch()
                # Trim only once the finger has stalled on the object (the impact and the
                # closing transient are not the steady force), bounded to +-30 %.
                stalled = (touch > 0.05 * self.force_des) & (np.abs(qd) < 0.1)
                err = np.where(stalled, self.force_des - touch, 0.0)
                self._trim = np.clip(self._trim + self.ki_touch * err * lever * robot.dt,
                                     -0.3 * self.force_des * lever, 0.3 * self.force_des * lever)
            self.tau_des = np.minimum(self.force_des * lever + self._trim, self.torque_limit)
        q = robot.hand_q()
        tau = (self.tau_des + self.kp * (self.q_des - q) + self.kd * (self.qd_des - qd)
               + self.lp * (self.tau_des - self.knuckle_torque()))
        tau = np.clip(tau, -self.torque_limit, self.torque_limit)
        self.last_tau = tau
        robot.set_hand(q + tau / self.kp_servo)


class _PadLevers:
    """Levers [m] from each finger's knuckle axis to points on its tactile pads, from the
    finger's joint angles: the proximal pad turns with the knuckle, the distal one with
    the distal joint too."""

    def __init__(self, m, hand) -> None:
        fingers = [a.split("/")[-1] for a in hand.actuators]
        prefix = hand.actuators[0][: -len(fingers[0])]
        self._fingers = []
        for f in fingers:
            s = m.site(f"{prefix}{f}_knuckle")
            R = np.zeros(9)
            mujoco.mju_quat2Mat(R, s.quat)
            ax = R.reshape(3, 3)[:, 0]
            o = s.pos.copy()
            prox = m.geom(f"{prefix}{f}_prox_pad").pos - o
            dist = m.body(f"{prefix}{f}_dist").pos - o
            tip = m.geom(f"{prefix}{f}_tip_pad").pos.copy()
            self._fingers.append((ax, prox, dist, tip, m.joint(f"{prefix}{f}_dist").axis.copy()))
        joints = list(hand.joints)
        self._dist_index = [joints.index(f"{prefix}{f}_dist") for f in fingers]

    def __call__(self, posture: np.ndarray, pads: tuple[np.ndarray, np.ndarray] | None) -> np.ndarray:
        out = np.empty(len(self._fingers))
        axg = np.empty(3)
        for k, (ax, prox, dist, tip, a) in enumerate(self._fingers):
            th = float(posture[self._dist_index[k]])
            force, centre = pads if pads is not None else (np.zeros((k + 1, 2)), np.zeros((k + 1, 2, 3)))
            p_prox = prox + centre[k, 0]
            g = tip + centre[k, 1]
            # Rodrigues: the point on the tip pad turned about the distal axis (mju_cross:
            # np.cross on two 3-vectors, every control step, was a tenth of a clearing run).
            mujoco.mju_cross(axg, a, g)
            c, sn = np.cos(th), np.sin(th)
            p_tip = dist + g * c + axg * sn + a * (a @ g) * (1 - c)
            lp, lt = (float(np.linalg.norm(p - ax * (ax @ p))) for p in (p_prox, p_tip))
            total = float(force[k].sum())
            out[k] = (force[k, 0] * lp + force[k, 1] * lt) / total if total > 0.1 else lt
        return out


class GripperController:
    """Parallel gripper: width target [m] with a closing force limit [N]."""

    def __init__(self, robot) -> None:
        hand = robot.cell.robot.hand
        if hand.driver != "gripper":
            raise ConfigError(f"GripperController: the hand is {hand.kind!r}; it drives the parallel gripper")
        m = robot.cell.model
        self.robot = robot
        act = m.actuator(hand.actuators[0]).id
        self.max_force = float(m.actuator_forcerange[act, 1])
        self.max_width = float(m.actuator_ctrlrange[act, 1])

    def set(self, width: float, force_limit: float) -> None:
        if not (np.isfinite(width) and 0 <= width <= self.max_width):
            raise CommandError(f"gripper width: got {width!r}; allowed is 0-{self.max_width} m")
        if not (np.isfinite(force_limit) and 0 < force_limit <= self.max_force):
            raise CommandError(f"gripper force limit: got {force_limit!r}; allowed is (0, {self.max_force}] N")
        self.robot.set_grip_force_limit(force_limit)
        self.robot.set_hand(np.array([width]))

    def width(self) -> float:
        return float(self.robot.hand_q().sum())
