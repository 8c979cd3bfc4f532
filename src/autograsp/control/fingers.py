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
    """Eq. 2 on each finger of the three-finger hand; call once per step (``sim.hand_controller``).

    Args:
        sim: a simulator with the built-in three-finger hand.
        kp, kd, lp: per-finger gains [N m/rad, N m s/rad, -], scalars or (3,).
        ki_touch: integral gain [1/s] of the tactile force trim (ignored without pads).
    """

    def __init__(self, sim, kp=0.0, kd=0.02, lp=2.0, ki_touch: float = 3.0) -> None:
        hand = sim.world.robot.hand
        if hand.kind != "three_finger":
            raise ConfigError(f"FingerController: the hand is {hand.kind!r}; it drives the three_finger hand "
                              "(use GripperController for the parallel gripper)")
        m = sim.model
        self.sim = sim
        self.kp, self.kd, self.lp = gains("kp", kp, 3), gains("kd", kd, 3), gains("lp", lp, 3)
        self.ki_touch = float(gains("ki_touch", ki_touch, 1)[0])
        self.has_touch = len(sim.touch_adr) == 3
        self._trim = np.zeros(3)
        self.act = sim.hand_act
        self.kp_servo = m.actuator_gainprm[self.act, 0].copy()
        self.torque_limit = m.actuator_forcerange[self.act, 1].copy()
        self.tendon = np.array([m.actuator_trnid[a, 0] for a in self.act])
        self.q_des = np.full(3, -0.3)
        self.qd_des = np.zeros(3)
        self.tau_des = np.zeros(3)
        fingers = ("f1", "f2", "f3")
        self._tip = [m.geom(f"hand/{f}_tip_pad").id for f in fingers]
        self._knuckle = [m.site(f"hand/{f}_knuckle").id for f in fingers]
        self._finger_of_body = {m.body(f"hand/{f}_{p}").id: k for k, f in enumerate(fingers) for p in ("prox", "dist")}
        self.force_des = np.zeros(3)
        self.last_tau = np.zeros(3)

    def position(self) -> np.ndarray:
        """Finger positions: tendon lengths = proximal + distal angles [rad]."""
        return self.sim.data.ten_length[self.tendon].copy()

    def knuckle_torque(self) -> np.ndarray:
        """Flexion torque at each knuckle [N m], positive when the finger presses closed."""
        return self.sim.knuckle_torques()

    def fingertip_lever(self) -> np.ndarray:
        """Lever from each knuckle axis to where that finger touches [m]: the force-weighted
        contact point (the hand's touch sensing), or the fingertip pad when free."""
        d, m = self.sim.data, self.sim.model
        points = [[] for _ in range(3)]
        f6 = np.zeros(6)
        for i in range(d.ncon):
            c = d.contact[i]
            for g in (c.geom1, c.geom2):
                k = self._finger_of_body.get(int(m.geom_bodyid[g]))
                if k is not None:
                    mujoco.mj_contactForce(m, d, i, f6)
                    points[k].append((f6[0], c.pos.copy()))
        out = np.empty(3)
        for k, (g, s) in enumerate(zip(self._tip, self._knuckle)):
            axis = d.site_xmat[s].reshape(3, 3)[:, 0]
            total = sum(f for f, _ in points[k])
            p = sum(f * x for f, x in points[k]) / total if total > 1e-6 else d.geom_xpos[g]
            r = p - d.site_xpos[s]
            out[k] = np.linalg.norm(r - axis * (axis @ r))
        return out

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

    def __call__(self, sim) -> None:
        d = sim.data
        if self.force_des.any():  # keep the torque matched to where the finger touches
            lever = self.fingertip_lever()
            if self.has_touch and self.ki_touch > 0:
                touch = sim.finger_touch()
                # Trim only once the finger has stalled on the object (the impact and the
                # closing transient are not the steady force), bounded to +-30 %.
                stalled = (touch > 0.05 * self.force_des) & (np.abs(sim.data.ten_velocity[self.tendon]) < 0.1)
                err = np.where(stalled, self.force_des - touch, 0.0)
                self._trim = np.clip(self._trim + self.ki_touch * err * lever * sim.dt,
                                     -0.3 * self.force_des * lever, 0.3 * self.force_des * lever)
            self.tau_des = np.minimum(self.force_des * lever + self._trim, self.torque_limit)
        q = d.ten_length[self.tendon]
        qd = d.ten_velocity[self.tendon]
        tau = (self.tau_des + self.kp * (self.q_des - q) + self.kd * (self.qd_des - qd)
               + self.lp * (self.tau_des - self.knuckle_torque()))
        tau = np.clip(tau, -self.torque_limit, self.torque_limit)
        self.last_tau = tau
        d.ctrl[self.act] = q + tau / self.kp_servo


class GripperController:
    """Parallel gripper: width target [m] with a closing force limit [N]."""

    def __init__(self, sim) -> None:
        hand = sim.world.robot.hand
        if hand.kind != "parallel":
            raise ConfigError(f"GripperController: the hand is {hand.kind!r}; it drives the parallel gripper")
        self.sim = sim
        self.act = int(sim.hand_act[0])
        self.max_force = float(sim.model.actuator_forcerange[self.act, 1])
        self.max_width = float(sim.model.actuator_ctrlrange[self.act, 1])

    def set(self, width: float, force_limit: float) -> None:
        if not (np.isfinite(width) and 0 <= width <= self.max_width):
            raise CommandError(f"gripper width: got {width!r}; allowed is 0-{self.max_width} m")
        if not (np.isfinite(force_limit) and 0 < force_limit <= self.max_force):
            raise CommandError(f"gripper force limit: got {force_limit!r}; allowed is (0, {self.max_force}] N")
        m = self.sim.model
        m.actuator_forcerange[self.act] = (-force_limit, force_limit)
        self.sim.data.ctrl[self.act] = width

    def width(self) -> float:
        return float(self.sim.hand_q().sum())

