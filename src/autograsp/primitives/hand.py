"""``Hand``: one driver for both hands, for the finger primitives and the detectors.

Three-finger hand: position moves through the tendon servos; force closing through
``FingerController`` (seed 001 eq. 2, torque at the knuckle strain gauges, tactile trim).
Parallel gripper: width with a force limit. ``closure()`` is 0 open and 1 fully closed on
nothing, from the finger sensing alone.
"""

from __future__ import annotations

import numpy as np

from autograsp.control.fingers import FingerController, GripperController
from autograsp.errors import CommandError

# Tendon (proximal + distal) positions of the three-finger hand, measured: open -0.29 rad,
# closed on nothing 2.96 rad.
TF_OPEN, TF_CLOSED = -0.29, 2.96
HOLD_STIFFNESS = 1.0  # [N m/rad] of a held pinch (about 100 N/m at the fingertip)
PINCH_THUMB = 1.2  # [rad] the thumb's tendon while pinching: curled 1.7 cm above the fingertips
PINCH_NARROW = 0.0  # [rad] the side fingers' tendons in the narrow pinch: pads 4 cm apart (-0.29 open: 8 cm)
PINCH_NARROW_WIDTH = 0.02  # [m] objects at most this across take the narrow pinch (1 cm of room each side)
EMPTY_CLOSURE = 0.985  # closure above this: the fingers met nothing (a 1.6 cm brick leaves 0.96)
RELEASE_MARGIN = 0.3  # [rad] letting go opens the tendons at least this far beyond where they are


class Hand:
    def __init__(self, robot) -> None:
        self.io = robot
        self.config = robot.cell.robot.hand
        self.kind = self.config.kind
        self.max_opening = float(self.config.max_opening)
        if self.kind == "three_finger":
            self.fingers = FingerController(robot, kp=0.0, kd=0.05, lp=0.3)
            self.gripper = None
        else:
            self.fingers = None
            self.gripper = GripperController(robot)
        self.force = 0.0
        m = robot.cell.model
        self._ctrl_lo = m.actuator_ctrlrange[[m.actuator(a).id for a in self.config.actuators], 0].copy()
        self._release = np.array(self.config.release_ctrl or self.config.open_ctrl)

    # --- commands ------------------------------------------------------------------------
    def open(self, wide: bool = False, pinch: bool = False, span: bool = False, narrow: bool = False) -> None:
        """Position-controlled open: the preshape, or ``wide`` to let go (a three-finger
        hand then also spreads, freeing an object wedged between its side fingers, and
        opens at least ``RELEASE_MARGIN`` beyond where its fingers are), or the ``pinch``
        preshape (the two side fingers turned to face each other; ``narrow``: their pads
        4 cm apart instead of 8, for objects at most ``PINCH_NARROW_WIDTH`` across, beside
        a wall), or the ``span`` preshape (the fingers bent back as far as they go)."""
        self.force = 0.0
        self.io.hand_controller = None
        if self.gripper is not None:
            self.gripper.set(self.gripper.max_width, self.gripper.max_force)
            return
        self.fingers.kp = np.zeros(3)
        if wide:
            # Beyond where the fingers are: a spanned book is held at the release opening.
            at = self.fingers.position()
            self.io.release_hand()
            self.io.set_hand(np.maximum(self._ctrl_lo, np.minimum(self._release, at - RELEASE_MARGIN)))
            return
        self.io.open_hand()
        if span:
            ctrl = self.config.span_ctrl
            if ctrl is None:
                raise CommandError("span: this hand has no span preshape (HandConfig.span_ctrl)")
            self.io.set_hand(np.array(ctrl))
        if pinch:
            spread = self.config.pinch_spread
            if spread is None or self.config.spread_actuator is None:
                raise CommandError("pinch: this hand has no pinch (HandConfig.pinch_spread)")
            self.io.set_spread(spread)
            # The thumb curls up out of the way: open, its tip is the lowest point of a
            # slightly tilted hand, and the poke stopped on it short of the table.
            self.io.set_hand_ctrl(2, PINCH_THUMB)
            if narrow:
                self.io.set_hand_ctrl(slice(0, 2), PINCH_NARROW)

    def close_with_force(self, force: float, pinch: bool = False) -> None:
        """Close until the fingers press with ``force`` [N] each (the contact force);
        ``pinch``: the two side fingers against each other, the thumb held curled away."""
        self.force = float(force)
        if self.gripper is not None:
            self.gripper.set(0.0, min(force, self.gripper.max_force))
        elif pinch:
            self.fingers.kp = np.array([0.0, 0.0, HOLD_STIFFNESS])  # the thumb held curled
            self.fingers.set_position(np.array([0.0, 0.0, PINCH_THUMB]))
            self.fingers.set_force(np.array([force, force, 0.0]))
            self.io.hand_controller = self.fingers
        else:
            # The thumb (f3) opposes two fingers. Pressing with their sum would balance
            # the forces on a wide object, but on a thin one it wraps over the top and
            # squeezes the object out upwards; 1.5x holds both (measured on the library).
            # At rest statics has the two fingers share the thumb's force.
            self.fingers.kp = np.zeros(3)
            self.fingers.set_force(np.array([force, force, 1.5 * force]))
            self.io.hand_controller = self.fingers

    def hold_grip(self, stiffness: float = HOLD_STIFFNESS) -> None:
        """Keep the force and add a position stiffness [N m/rad] about where the fingers
        stopped. Two force-controlled fingers pinching have none of their own: the object
        and both fingers drift together along the closing axis under the arm's motion until
        one finger runs out of travel and the object drops (a 4 g brick 11 mm in 0.6 s)."""
        if self.fingers is not None:
            self.fingers.kp = np.full(3, float(stiffness))
            self.fingers.set_position(self.fingers.position())

    # --- sensing -------------------------------------------------------------------------
    def position(self) -> np.ndarray:
        if self.gripper is not None:
            return np.array([self.gripper.width()])
        return self.fingers.position()

    def velocity(self) -> np.ndarray:
        qd = self.io.hand_qd()
        if self.gripper is not None:
            return np.array([qd.sum()])
        return qd

    def closure(self) -> float:
        """0 = open, 1 = closed on nothing (the most closed finger)."""
        if self.gripper is not None:
            return float(1.0 - self.gripper.width() / self.gripper.max_width)
        return float(np.max((self.fingers.position() - TF_OPEN) / (TF_CLOSED - TF_OPEN)))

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
