"""``Hand``: one driver for both hands, for the finger primitives and the detectors.

Three-finger hand: position moves through the tendon servos; force closing through
``FingerController`` (seed 001 eq. 2, torque at the knuckle strain gauges, tactile trim).
Parallel gripper: width with a force limit. ``closure()`` is 0 open and 1 fully closed on
nothing, from the finger sensing alone.
"""

from __future__ import annotations

import numpy as np

from autograsp.control.fingers import FingerController, GripperController
from autograsp.errors import CommandError, ConfigError
from autograsp.robots.hands import preshape_command

# Tendon (proximal + distal) positions of the three-finger hand, measured: open -0.29 rad,
# closed on nothing 2.96 rad.
TF_OPEN, TF_CLOSED = -0.29, 2.96
HOLD_STIFFNESS = 1.0  # [N m/rad] of a held pinch (about 100 N/m at the fingertip)
EMPTY_CLOSURE = 0.985  # closure above this: the fingers met nothing (a 1.6 cm brick leaves 0.96)
RELEASE_MARGIN = 0.3  # [rad] letting go opens the tendons at least this far beyond where they are


class Hand:
    def __init__(self, robot) -> None:
        self.io = robot
        self.config = robot.cell.robot.hand
        self.kind = self.config.kind
        self.max_opening = float(self.config.max_opening)
        self.fingers: FingerController | None = None
        self.gripper: GripperController | None = None
        if self.config.driver == "tendon":
            self.fingers = FingerController(robot, kp=0.0, kd=0.05, lp=0.3)
        else:
            self.gripper = GripperController(robot)
        self.force = 0.0
        m = robot.cell.model
        self._ctrl_lo = m.actuator_ctrlrange[[m.actuator(a).id for a in self.config.actuators], 0].copy()
        self._release = np.array(self.config.release_ctrl or self.config.open_ctrl)

    def _tendons(self) -> FingerController:
        """The tendon hand's finger controller (this hand is not a gripper)."""
        if self.fingers is None:
            raise CommandError(f"the {self.kind} hand has no tendon-driven fingers")
        return self.fingers

    # --- commands ------------------------------------------------------------------------
    def open(self, wide: bool = False, pinch: bool = False, span: bool = False, narrow: bool = False) -> None:
        """Position-controlled open: the preshape, or ``wide`` to let go (a three-finger
        hand then also spreads, freeing an object wedged between its side fingers, and
        opens at least ``RELEASE_MARGIN`` beyond where its fingers are), or the ``pinch``
        preshape (the two side fingers turned to face each other; ``narrow``: their pads
        4 cm apart instead of 8, for objects at most ``pinch_narrow_width`` across, beside
        a wall), or the ``span`` preshape (the fingers bent back as far as they go)."""
        self.force = 0.0
        self.io.hand_controller = None
        if self.gripper is not None:
            self.gripper.set(self.gripper.max_width, self.gripper.max_force)
            return
        fingers = self._tendons()
        fingers.kp = np.zeros(3)
        if wide:
            # Beyond where the fingers are: a spanned book is held at the release opening.
            at = fingers.position()
            self.io.release_hand()
            self.io.set_hand(np.maximum(self._ctrl_lo, np.minimum(self._release, at - RELEASE_MARGIN)))
            return
        name = "span" if span else ("pinch_narrow" if narrow else "pinch") if pinch else "open"
        try:
            cmd = preshape_command(self.config, name)
        except ConfigError as err:
            raise CommandError(str(err)) from None
        self.io.open_hand()
        self.io.set_hand(np.array(cmd.ctrl))
        if cmd.spread is not None:
            self.io.set_spread(cmd.spread)

    def close_with_force(self, force: float, pinch: bool = False) -> None:
        """Close until the fingers press with ``force`` [N] each (the contact force);
        ``pinch``: the two side fingers against each other, the thumb held curled away."""
        self.force = float(force)
        if self.gripper is not None:
            self.gripper.set(0.0, min(force, self.gripper.max_force))
            return
        fingers = self._tendons()
        if pinch:
            thumb = self.config.thumb
            held = np.zeros(3)
            held[thumb] = HOLD_STIFFNESS  # the thumb held curled
            fingers.kp = held
            fingers.set_position(np.where(np.arange(3) == thumb, self.config.pinch_thumb, 0.0))
            fingers.set_force(np.where(np.arange(3) == thumb, 0.0, force))
            self.io.hand_controller = fingers
        else:
            # The thumb presses ``thumb_ratio`` times as hard (``HandConfig``); at rest
            # statics has the fingers it opposes share its force.
            fingers.kp = np.zeros(3)
            fingers.set_force(np.where(np.arange(3) == self.config.thumb, self.config.thumb_ratio * force, force))
            self.io.hand_controller = fingers

    def creep(self, step: float, fingers) -> None:
        """Advance the tendon commands of ``fingers`` (indices) by ``step`` [rad], in
        position (the servos, no force control): a slow closing that stops where it is
        told to."""
        self._tendons()
        self.io.hand_controller = None
        ctrl = np.array(self.io.hand_ctrl(), dtype=float)
        ctrl[list(fingers)] += float(step)
        self.io.set_hand(ctrl)

    def holding_with(self, force: float, fingers) -> None:
        """The tendons held where ``creep`` left them press ``fingers`` with about
        ``force`` [N] each (their pads' reading at the stop): what ``touching`` compares
        the pads against from now on."""
        f = self._tendons()
        self.force = float(force)
        f.force_des = np.where(np.isin(np.arange(3), list(fingers)), float(force), 0.0)

    def hold_grip(self, stiffness: float = HOLD_STIFFNESS) -> None:
        """Keep the force and add a position stiffness [N m/rad] about where the fingers
        stopped. Two force-controlled fingers pinching have none of their own: the object
        and both fingers drift together along the closing axis under the arm's motion until
        one finger runs out of travel and the object drops (a 4 g brick 11 mm in 0.6 s)."""
        if self.fingers is not None:
            self.fingers.kp = np.full(3, float(stiffness))
            self.fingers.set_position(self.fingers.position())

    def force_limit(self, pinch: bool = False) -> float:
        """The largest force [N] a finger can be asked for in the fingers' posture now:
        each tendon's torque limit over its fingertip lever, the thumb pressing
        ``thumb_ratio`` times as hard (``pinch``: the thumb held curled, left out); a
        gripper's force limit."""
        if self.gripper is not None:
            return self.gripper.max_force
        f = self._tendons()
        idx = np.arange(3)
        ratio = np.where(idx == self.config.thumb, self.config.thumb_ratio, 1.0)
        per = f.torque_limit / (np.maximum(f.fingertip_lever(), 1e-6) * ratio)
        if pinch:
            per = per[idx != self.config.thumb]
        return float(np.min(per))

    # --- sensing -------------------------------------------------------------------------
    def position(self) -> np.ndarray:
        if self.gripper is not None:
            return np.array([self.gripper.width()])
        return self._tendons().position()

    def velocity(self) -> np.ndarray:
        qd = self.io.hand_qd()
        if self.gripper is not None:
            return np.array([qd.sum()])
        return qd

    def closure(self, least: bool = False) -> float:
        """0 = open, 1 = closed on nothing (the most closed finger; ``least``: the least)."""
        if self.gripper is not None:
            return float(1.0 - self.gripper.width() / self.gripper.max_width)
        c = (self._tendons().position() - TF_OPEN) / (TF_CLOSED - TF_OPEN)
        return float(np.min(c) if least else np.max(c))

    def touching(self, share: float = 0.5) -> bool:
        """Every finger's tactile pads sense at least ``share`` of the commanded force (False
        for a hand without tactile sensing or when no force is commanded)."""
        if self.fingers is None or not self.fingers.has_touch or self.force <= 0:
            return False
        return bool(np.all(self.io.finger_touch() >= share * self.fingers.force_des))

    def stalled(self, tol: float = 0.05) -> bool:
        """Fingers no longer moving [rad/s or m/s x 20]."""
        v = self.velocity()
        scale = 20.0 if self.gripper is not None else 1.0
        return bool(np.all(np.abs(v) * scale < tol))
