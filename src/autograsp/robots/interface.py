"""``RobotInterface``: all that the autonomous stack receives of a robot.

Sensors in, commands out, and a clock: camera frames with the camera's pose as the
robot's kinematics and calibration estimate it, joint encoders, the wrist wrench, finger
tendons, knuckle torques and tactile pads, the base pose as odometry reports it, and the
robot's own dynamics model (as a torque-controlled arm's controller reports gravity,
Coriolis and inertia). Perception, grasping, planning, primitives, behaviours and skills
take this interface, never a simulator: nothing here answers where an object is or what
touches what. ``autograsp.sim.robot.SimRobot`` is the simulator behind it; a real robot
or another simulator could stand there instead.

``cell`` is what the robot knows before it looks: itself and the workcell's fixed
furniture (table, walls, bin, static obstacles), as a ``World`` with no objects in it.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

from autograsp.spatial import Pose

if TYPE_CHECKING:
    from autograsp.world.build import World

# A controller: called once per control step with the interface, returns arm torques [N m].
ArmController = Callable[["RobotInterface"], np.ndarray]
HandController = Callable[["RobotInterface"], None]


class Intrinsics(Protocol):
    """Pinhole intrinsics [px]."""

    @property
    def width(self) -> int: ...
    @property
    def height(self) -> int: ...
    @property
    def fx(self) -> float: ...
    @property
    def fy(self) -> float: ...
    @property
    def cx(self) -> float: ...
    @property
    def cy(self) -> float: ...


@runtime_checkable
class CameraSensor(Protocol):
    """An RGB-D camera of the robot or the cell."""

    @property
    def name(self) -> str: ...

    @property
    def intrinsics(self) -> Intrinsics: ...

    @property
    def max_depth(self) -> float:
        """Largest depth the camera reads [m]."""
        ...

    def depth(self, frames: int = 1) -> np.ndarray:
        """(H, W) float32 depth along the optical axis [m]; 0 where nothing was read;
        ``frames``: the mean of that many consecutive frames (a temporal filter)."""
        ...

    def rgb(self) -> np.ndarray:
        """(H, W, 3) uint8 image."""
        ...

    def X_WC(self) -> Pose:
        """The (OpenCV) camera frame's pose in the world as the robot estimates it: its
        kinematics from the encoders and odometry, and its extrinsic calibration."""
        ...


@runtime_checkable
class RobotInterface(Protocol):
    """A robot: its sensors, its actuators and its clock."""

    @property
    def cell(self) -> World: ...

    # --- clock -----------------------------------------------------------------------
    @property
    def t(self) -> float:
        """The robot's clock [s]."""
        ...

    @property
    def dt(self) -> float:
        """The control period [s]."""
        ...

    def step(self, controller: ArmController | None = None, n: int = 1) -> None:
        """Advance ``n`` control periods; ``controller(robot)`` gives the arm's torques."""
        ...

    def run(self, controller: ArmController | None, duration: float,
            until: Callable[[RobotInterface], bool] | None = None,
            on_step: Callable[[RobotInterface], None] | None = None) -> bool:
        """Step for ``duration`` [s] or until ``until(robot)``; returns whether it was."""
        ...

    hand_controller: HandController | None

    # --- the arm ---------------------------------------------------------------------
    @property
    def arm_limits(self) -> np.ndarray:
        """(n, 2) joint ranges [rad]."""
        ...

    @property
    def torque_limits(self) -> np.ndarray:
        """(n, 2) actuator torque ranges [N m]."""
        ...

    def arm_q(self) -> np.ndarray:
        """(n,) joint encoder positions [rad]."""
        ...

    def arm_qd(self) -> np.ndarray:
        """(n,) joint velocities [rad/s]."""
        ...

    def arm_tau(self) -> np.ndarray:
        """(n,) torques the actuators apply [N m]."""
        ...

    def bias_torques(self) -> np.ndarray:
        """(n,) gravity and Coriolis torques of the robot's own model at the sensed state [N m]."""
        ...

    def inertia_times(self, qdd: np.ndarray) -> np.ndarray:
        """(n,) ``M(q) qdd`` of the robot's own model at the sensed state [N m]."""
        ...

    def wrench(self) -> np.ndarray:
        """(6,) wrist force [N] and torque [N m] in the sensor frame."""
        ...

    def sensed_qpos(self) -> np.ndarray:
        """The cell model's qpos with the robot's joints as its sensors read them (arm and
        head encoders, the base by odometry, the hand's joints)."""
        ...

    def sensed_qvel(self) -> np.ndarray:
        """The cell model's qvel with the robot's joint velocities as sensed."""
        ...

    def tcp_pose(self) -> Pose:
        """The tcp's pose in the world from the sensed joints (the robot's kinematics)."""
        ...

    # --- the hand --------------------------------------------------------------------
    def hand_q(self) -> np.ndarray:
        """The hand's driven joints or tendons: finger tendon positions [rad] (three-finger),
        finger slide positions [m] (gripper)."""
        ...

    def hand_qd(self) -> np.ndarray:
        """Their velocities."""
        ...

    def hand_posture(self) -> np.ndarray:
        """Every hand joint's position (the fingers', then the spread), for collision checks."""
        ...

    def knuckle_torques(self) -> np.ndarray:
        """Flexion torque at each knuckle [N m]; empty without knuckle gauges."""
        ...

    def finger_touch(self) -> np.ndarray:
        """Normal force [N] each finger's tactile pads sense; empty without pads."""
        ...

    def phalanx_touch(self) -> np.ndarray:
        """(fingers, pads) normal force [N] per tactile pad (proximal, distal); empty without."""
        ...

    def pad_contacts(self) -> tuple[np.ndarray, np.ndarray]:
        """Each tactile pad's normal force [N] and centre of pressure in the pad's own frame
        [m]: ((fingers, pads), (fingers, pads, 3))."""
        ...

    def set_hand(self, ctrl: np.ndarray) -> None: ...

    def set_hand_ctrl(self, index, value) -> None:
        """Set some of the hand's actuator commands (``index`` into ``set_hand``'s vector)."""
        ...

    def hand_ctrl(self) -> np.ndarray:
        """The hand's actuator commands now."""
        ...

    def set_spread(self, spread: float) -> None: ...

    def set_grip_force_limit(self, force: float) -> None:
        """The parallel gripper's closing force limit [N]."""
        ...

    def open_hand(self) -> None: ...

    def release_hand(self) -> None: ...

    def close_hand(self) -> None: ...

    # --- the rest of the body --------------------------------------------------------
    def set_arm_torque(self, tau: np.ndarray) -> None: ...

    def head_q(self) -> np.ndarray:
        """(pan, tilt) head encoders [rad]; empty without a head."""
        ...

    def head_qd(self) -> np.ndarray: ...

    def head_command(self) -> np.ndarray:
        """The (pan, tilt) the head was last commanded to."""
        ...

    def set_head(self, pan: float, tilt: float) -> None: ...

    def base_pose(self) -> np.ndarray:
        """(x, y, yaw) of the mobile base in the world by odometry [m, m, rad] (drifts
        with the distance driven); the fixed base's configured pose otherwise."""
        ...

    def base_speed(self) -> float:
        """The base's wheel speed [m/s + rad/s] (odometry)."""
        ...

    def set_base(self, x: float, y: float, yaw: float) -> None:
        """Command the mobile base to (x, y, yaw) relative to its start [m, rad]."""
        ...

    def camera(self, name: str) -> CameraSensor: ...
