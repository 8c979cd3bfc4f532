"""``Hand``: one driver for both hands, for the finger primitives and the detectors.

Three-finger hand: position moves through the tendon servos; force closing through
``FingerController`` (seed 001 eq. 2, torque at the knuckle strain gauges, tactile trim).
Parallel gripper: width with a force limit. ``closure()`` is 0 open and 1 fully closed on
nothing, from the finger sensing alone.
"""

from __future__ import annotations

import numpy as np

from autograsp.control.fingers import FingerController, GripperController

# Tendon (proximal + distal) positions of the three-finger hand, measured: open -0.29 rad,
# closed on nothing 2.96 rad.
TF_OPEN, TF_CLOSED = -0.29, 2.96


class Hand:
    def __init__(self, sim) -> None:
        self.sim = sim
        self.kind = sim.world.robot.hand.kind
        self.max_opening = float(sim.world.robot.hand.max_opening)
        if self.kind == "three_finger":
            self.fingers = FingerController(sim, kp=0.0, kd=0.05, lp=0.3)
            self.gripper = None
        else:
            self.fingers = None
            self.gripper = GripperController(sim)
        self.force = 0.0
        m = sim.model
        self._dof = np.array([m.jnt_dofadr[m.joint(j).id] for j in sim.world.robot.hand.joints])

    # --- commands ------------------------------------------------------------------------
    def open(self, wide: bool = False) -> None:
        """Position-controlled open: the preshape, or ``wide`` to let go (a three-finger
        hand then also spreads, freeing an object wedged between its side fingers)."""
        self.force = 0.0
        self.sim.hand_controller = None
        if self.gripper is not None:
            self.gripper.set(self.gripper.max_width, self.gripper.max_force)
        else:
            (self.sim.release_hand if wide else self.sim.open_hand)()

    def close_with_force(self, force: float) -> None:
        """Close until the fingers press with ``force`` [N] each (the contact force)."""
        self.force = float(force)
        if self.gripper is not None:
            self.gripper.set(0.0, min(force, self.gripper.max_force))
        else:
            # The thumb (f3) opposes two fingers. Pressing with their sum would balance
            # the forces on a wide object, but on a thin one it wraps over the top and
            # squeezes the object out upwards; 1.5x holds both (measured on the library).
            # At rest statics has the two fingers share the thumb's force.
            self.fingers.set_force(np.array([force, force, 1.5 * force]))
            self.sim.hand_controller = self.fingers

    # --- sensing -------------------------------------------------------------------------
    def position(self) -> np.ndarray:
        if self.gripper is not None:
            return np.array([self.gripper.width()])
        return self.fingers.position()

    def velocity(self) -> np.ndarray:
        d = self.sim.data
        if self.gripper is not None:
            return np.array([d.qvel[self._dof].sum()])
        return d.ten_velocity[self.fingers.tendon].copy()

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
        return bool(np.all(self.sim.finger_touch() >= share * self.fingers.force_des))

    def stalled(self, tol: float = 0.05) -> bool:
        """Fingers no longer moving [rad/s or m/s x 20]."""
        v = self.velocity()
        scale = 20.0 if self.gripper is not None else 1.0
        return bool(np.all(np.abs(v) * scale < tol))
