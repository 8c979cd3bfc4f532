"""``Robot``: what the primitives drive and read, for one ``RobotInterface``.

It owns the arm's controllers (the joint controller that holds and follows planned
paths, and a Cartesian hybrid force/position controller made fresh for each Cartesian
sequence), the hand's driver, the wrist force reading with its tare, and the step hook
(video, logging). Everything here reads the robot's own sensors: joint encoders, the
wrist F/T sensor, finger tendons and knuckle/tactile sensing. Nothing reads object state.
"""

from __future__ import annotations

from collections import deque

import mujoco
import numpy as np

from autograsp.control.base import Payload
from autograsp.control.cartesian import (
    CartesianController,
    CartesianGains,
    hand_wrench_W,
    sensor_rotation,
    to_sensor_frame,
)
from autograsp.control.joint import JointPD
from autograsp.control.model import RobotModel
from autograsp.kinematics.ik import IKSolver
from autograsp.primitives.hand import Hand
from autograsp.spatial import Pose

G = 9.81


class Robot:
    """Args:
        io: the robot's interface (sensors, commands, clock; ``autograsp.sim.robot.SimRobot``).
        on_step: called after every control step (a video recorder's ``on_step``).
    """

    def __init__(self, io, on_step=None) -> None:
        self.io = io
        self.on_step = on_step
        self.model = RobotModel(io.cell)
        self.joint = JointPD(io)
        self.joint.hold(io.arm_q())
        self.arm: JointPD | CartesianController = self.joint  # the controller that drives the arm now
        self.hand = Hand(io)
        self.ik = IKSolver.for_robot(io)
        # No tare yet (a robot is often made before its scene has settled): the reading is
        # the contact wrench with the hand's modelled weight removed until the first tare.
        self._bias = np.zeros(6)
        self.frame = Pose(np.zeros(3), np.array([1.0, 0, 0, 0]))  # task frame X_ET
        self.schedule = None  # GainSchedule for the next Cartesian sequence

    # --- time ----------------------------------------------------------------------------
    @property
    def t(self) -> float:
        return self.io.t

    def run(self, duration: float, until=None) -> bool:
        """Step the arm's active controller for ``duration`` [s] or until ``until(io)``."""
        return self.io.run(self.arm, duration, until=until, on_step=self.on_step)

    def hold(self, q: np.ndarray | None = None) -> None:
        """Hand the arm back to the joint controller, holding ``q`` (default: where it is)."""
        q = self.io.arm_q() if q is None else q
        self.joint.hold(np.clip(q, self.io.arm_limits[:, 0], self.io.arm_limits[:, 1]))
        self.arm = self.joint

    def carry(self, mass: float, com_E: np.ndarray | None = None) -> None:
        """Compensate a held object's weight in the joint controller (seed 001 eq. 5):
        ``mass`` [kg] as weighed, its centre ``com_E`` in the tcp frame (default the tcp);
        0 stops (let go). Uncompensated, 0.9 kg held 9 cm off the tcp sags the arm 0.02
        rad from where it was sent."""
        if mass <= 0:
            self.joint.set_payload(None)
            return
        x, y, z = (0.0, 0.0, 0.0) if com_E is None else (float(v) for v in com_E)
        self.joint.set_payload(Payload(float(mass), (x, y, z)), self.model)

    def hand_reach(self) -> float:
        """How far the hand reaches below the tcp along its approach (z) now [m]; < 0: it
        ends above the tcp (the three-finger hand's fingers closed curl up past it, its
        open fingertips reach 1.7 cm below it). From the measured finger joints and the
        hand's collision geometry."""
        m = self.model
        m.set_state(self.io.sensed_qpos())
        m.kinematics()
        mm, d = m.model, m.data
        X = m.tcp_pose()
        reach = -np.inf
        for g in range(mm.ngeom):
            if not mm.geom_contype[g] or not mm.body(mm.geom_bodyid[g]).name.startswith("hand/"):
                continue
            R = X.rotation.T @ d.geom_xmat[g].reshape(3, 3)
            z = float(X.rotation[:, 2] @ (d.geom_xpos[g] - X.pos))
            t, size = int(mm.geom_type[g]), mm.geom_size[g]
            a = abs(R[2])  # the geom's axes against the tcp's z
            if t == mujoco.mjtGeom.mjGEOM_BOX:
                z += float(a @ size)
            elif t == mujoco.mjtGeom.mjGEOM_CAPSULE:
                z += a[2] * size[1] + size[0]
            elif t == mujoco.mjtGeom.mjGEOM_CYLINDER:
                z += a[2] * size[1] + size[0] * float(np.sqrt(max(0.0, 1.0 - a[2] ** 2)))
            else:  # spheres; meshes by their bounding sphere
                z += float(mm.geom_rbound[g]) if t != mujoco.mjtGeom.mjGEOM_SPHERE else size[0]
            reach = max(reach, z)
        return float(reach)

    def settled(self, tol: float = 0.02, duration: float = 0.3) -> bool:
        """Whether the arm, held by the joint controller, comes within ``tol`` [rad] of
        its hold target in ``duration`` [s] (run meanwhile)."""
        self.run(duration)
        return float(np.max(np.abs(self.io.arm_q() - self.joint.q_hold))) <= tol

    def cartesian(self, gains: CartesianGains | None = None) -> CartesianController:
        """A fresh Cartesian controller in the current task frame (with the robot's tare) driving the arm."""
        cc = CartesianController(self.io, self.joint, self.model, frame=self.frame, gains=gains, bias=self._bias)
        if self.schedule is not None:
            cc.schedule = self.schedule
        self.arm = cc
        return cc

    # --- sensing -------------------------------------------------------------------------
    def q(self) -> np.ndarray:
        """Joint encoder reading, clipped into the joint ranges (an arm pushed against a
        limit reads a hair beyond it, which planners and trajectories refuse)."""
        lim = self.io.arm_limits
        return np.clip(self.io.arm_q(), lim[:, 0], lim[:, 1])

    def tcp(self) -> Pose:
        """The tcp's pose from the joint encoders."""
        return self.io.tcp_pose()

    def tare(self, settle: float = 0.0, average: float = 0.0) -> None:
        """Zero the wrist force reading (with the hand's own weight removed), after holding
        still for ``settle`` [s] and averaged over ``average`` [s]: an arm that has just
        stopped still rings for a while, enough to read as 30 g, and a tare taken then
        carries that offset into every later reading."""
        if settle > 0:
            self.run(settle)
        if average <= 0:
            self._bias = to_sensor_frame(hand_wrench_W(self.io, self.model), sensor_rotation(self.io, self.model))
            return
        # With the hand's inertia taken out, as the readings against this zero will be.
        m_hand = self.model.hand_mass()
        p: deque[np.ndarray] = deque(maxlen=ContactForce.WINDOW + 1)
        readings = []

        def read(io) -> bool:
            p.append(self.tcp().pos)
            w = hand_wrench_W(io, self.model).copy()
            if len(p) == ContactForce.WINDOW + 1:
                w[:3] -= m_hand * (p[6] - 2 * p[3] + p[0]) / (3 * io.dt) ** 2
                readings.append(to_sensor_frame(w, sensor_rotation(io, self.model, sensed=True)))
            return False

        self.run(average + ContactForce.WINDOW * self.io.dt, until=read)
        self._bias = np.mean(readings, axis=0)

    def wrench(self) -> np.ndarray:
        """(6,) force [N] and torque [N m] the hand applies to its surroundings, world
        frame, since the last ``tare`` (whose zero is the sensor's, in its own frame)."""
        return hand_wrench_W(self.io, self.model, bias_S=self._bias)

    def contact_force(self) -> ContactForce:
        """A per-step reader of the contact force at the wrist with the hand's own inertia
        taken out (see ``ContactForce``)."""
        return ContactForce(self)

    def payload_mass(self, average: float = 0.0) -> float:
        """Mass [kg] hanging from the hand since the last tare (from the vertical force),
        averaged over ``average`` [s] of holding still (the arm keeps its controller), with
        the hand's inertia taken out (``ContactForce``): after a lift the compliant arm
        sways for half a second, and the raw force read an empty gripper as 16-30 g."""
        if average <= 0:
            return float(self.wrench()[2] / G)
        force = self.contact_force()
        readings = []
        def read(io) -> bool:
            readings.append(force(io)[2])
            return False

        self.run(average, until=read)
        valid = readings[ContactForce.WINDOW:] or readings
        return float(np.mean(valid) / G)


class ContactForce:
    """The tared wrist force less the hand's inertia, m_hand a, with the tcp's acceleration
    from the encoders (a second difference over 6 steps): in a fast motion the inertia
    alone reads 10 N and more, a touch that is not there. Call once per step."""

    def __init__(self, robot: Robot) -> None:
        self.robot = robot
        self.m_hand = robot.model.hand_mass()
        self._p: deque = deque(maxlen=self.WINDOW + 1)

    WINDOW = 6  # steps of the second difference; the first readings are uncompensated

    def __call__(self, io) -> np.ndarray:
        self._p.append(self.robot.tcp().pos)
        w = self.robot.wrench()[:3]
        p = self._p
        if len(p) == self.WINDOW + 1:
            w = w - self.m_hand * (p[6] - 2 * p[3] + p[0]) / (3 * io.dt) ** 2
        return w


class ContactDetector:
    """Contact when the tared wrist force, the hand's inertia taken out, exceeds
    ``threshold`` [N]; call once per step (returns a reason, "" while free). ``peak``
    keeps the largest force seen."""

    def __init__(self, robot, threshold: float = 3.0) -> None:
        self.robot, self.threshold, self.peak = robot, float(threshold), 0.0
        self.force = robot.contact_force()  # the hand's own inertia taken out

    def __call__(self, sim) -> str:
        f = float(np.linalg.norm(self.force(sim)))
        self.peak = max(self.peak, f)
        if f > self.threshold:
            return f"contact: {f:.1f} N at the wrist"
        return ""
