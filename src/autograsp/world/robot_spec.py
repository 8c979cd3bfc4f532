"""The robot's part of a scene: ``RobotSpec`` (arm, hand, base, head) and ``ExternalArm``
(a user's MJCF arm), and ``load_robot`` for a robot file of its own (``--robot``)."""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Literal

from autograsp.config import from_dict, load_yaml, positive
from autograsp.errors import ConfigError, UnknownNameError

HAND_KINDS = ("three_finger", "parallel", "desktop_gripper")
ARM_KINDS = ("panda", "desktop")


@dataclass(frozen=True)
class ExternalArm:
    """A user's arm in MJCF, used instead of the built-in Panda.

    Attributes:
        mjcf: path to the MJCF file (relative to the scene file).
        joints: the arm's joint names, base to tip.
        actuators: torque actuators of those joints, same order.
        mount_site: site at the flange where the hand is attached, its z pointing out of
            the flange; or
        mount_body: a body whose frame is that (a site is added there).
        home: joint configuration the arm starts in [rad]; default all zeros.
        ft_force, ft_torque: the arm's own wrist force and torque sensors, at one site;
            without them autograsp mounts a 6-axis sensor between the flange and the hand.
        max_velocity, max_acceleration: joint speed [rad/s] and acceleration [rad/s^2]
            limits the planners time trajectories to: one value or one per joint (MJCF
            has no field for them; default 2 rad/s and 8 rad/s^2).
        ready: a configuration with the hand over the table, the IK seed for grasps [rad];
            default: found by IK from ``home`` (``IKSolver.ready_q``).
        ranges: one [low, high] per joint [rad or m] replacing the model's ranges (for a
            model whose continuous joints have none); default the model's.
    """

    mjcf: str
    joints: tuple[str, ...]
    actuators: tuple[str, ...]
    mount_site: str | None = None
    mount_body: str | None = None
    home: tuple[float, ...] | None = None
    ft_force: str | None = None
    ft_torque: str | None = None
    max_velocity: float | tuple[float, ...] = 2.0
    max_acceleration: float | tuple[float, ...] = 8.0
    ready: tuple[float, ...] | None = None
    ranges: tuple[tuple[float, float], ...] | None = None

    def __post_init__(self) -> None:
        if self.ranges is not None and (len(self.ranges) != len(self.joints)
                                        or any(not lo < hi for lo, hi in self.ranges)):
            raise ConfigError(f"robot.external_arm.ranges: got {self.ranges!r}; expected one [low, high] with low < "
                              f"high per joint ({len(self.joints)})")
        if (self.mount_site is None) == (self.mount_body is None):
            raise ConfigError("robot.external_arm: give mount_site (a site at the flange) or mount_body, one of them")
        if not self.joints:
            raise ConfigError("robot.external_arm.joints: empty; name the arm's joints, base to tip")
        if self.ready is not None and len(self.ready) != len(self.joints):
            raise ConfigError(f"robot.external_arm.ready: got {len(self.ready)} values; expected {len(self.joints)}")
        if len(self.joints) != len(self.actuators):
            raise ConfigError(
                f"robot.external_arm: {len(self.joints)} joints but {len(self.actuators)} actuators; "
                "give one torque actuator per joint"
            )
        if self.home is not None and len(self.home) != len(self.joints):
            raise ConfigError(f"robot.external_arm.home: got {len(self.home)} values; expected {len(self.joints)}")


@dataclass(frozen=True)
class RobotSpec:
    """The robot: arm, hand, base and head.

    Attributes:
        arm: built-in arm: "panda", or "desktop" (seed 003's 4-DOF desktop arm, the tool
            kept vertical by a parallel linkage; 320 mm reach); ignored when
            ``external_arm`` is given.
        hand: "three_finger", "parallel" or "desktop_gripper" (the desktop arm's 0-27.5 mm
            gripper).
        base: "fixed" (pedestal) or "mobile" (planar x, y, yaw base).
        base_pose: (x, y, yaw) of the base in the world [m, m, rad].
        mount_height: height of the arm's base above the floor [m]; default: table height.
        grip_force: the hand's force limit [N] (parallel) or tendon force [N m] (3-finger).
        head: add the pan/tilt head with its RGB-D camera.
        head_pose: (x, y, z) of the pan/tilt unit [m].
        external_arm: a user's MJCF arm.
    """

    arm: str = "panda"
    hand: str = "three_finger"
    base: Literal["fixed", "mobile"] = "fixed"
    base_pose: tuple[float, float, float] = (0.0, 0.0, 0.0)
    mount_height: float | None = None
    grip_force: float | None = None
    head: bool = True
    head_pose: tuple[float, float, float] = (0.1, 0.0, 1.85)
    external_arm: ExternalArm | None = None

    def __post_init__(self) -> None:
        if self.hand not in HAND_KINDS:
            raise UnknownNameError(f"robot.hand: unknown hand {self.hand!r}; known hands are {', '.join(HAND_KINDS)}")
        if self.external_arm is None and self.arm not in ARM_KINDS:
            raise UnknownNameError(
                f"robot.arm: unknown arm {self.arm!r}; known arms are {', '.join(ARM_KINDS)} "
                "(or give robot.external_arm for your own MJCF)"
            )
        if self.base not in ("fixed", "mobile"):
            raise ConfigError(f"robot.base: got {self.base!r}; expected 'fixed' or 'mobile'")
        if self.mount_height is not None:
            positive("robot.mount_height", self.mount_height, "m")
        if self.grip_force is not None:
            positive("robot.grip_force", self.grip_force, "")



def load_robot(path: str | Path) -> RobotSpec:
    """A robot YAML file: the ``robot:`` block of a scene (with or without that key); an
    external arm's MJCF path is taken relative to the file."""
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"--robot: {p}: no such file")
    data = load_yaml(p)
    if isinstance(data, dict) and set(data) == {"robot"}:
        data = data["robot"]
    if not isinstance(data, dict):
        raise ConfigError(f"{p}: expected a mapping (a scene's robot: block: arm, hand, external_arm, ...)")
    try:
        spec = from_dict(RobotSpec, data)
    except ConfigError as err:
        raise type(err)(f"{p}: {err}") from None
    ext = spec.external_arm
    if ext is not None and not Path(ext.mjcf).is_absolute():
        spec = replace(spec, external_arm=replace(ext, mjcf=str(p.resolve().parent / ext.mjcf)))
    return spec
