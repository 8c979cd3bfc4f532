"""``RobotConfig``: which joints, actuators, sites and sensors make up the robot.

Everything downstream (simulator, controllers, IK) addresses the robot through this
value, so a user's own MJCF arm or hand works once its names are given here.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import mujoco
import numpy as np

ASSETS = Path(__file__).parent / "assets"

# Collision bits: static world 1, robot 2, objects 4. The robot does not collide with
# itself (self-collision is the planner's job) nor the static world with itself.
CONTYPE_STATIC, CONAFFINITY_STATIC = 1, 6
CONTYPE_ROBOT, CONAFFINITY_ROBOT = 2, 5
CONTYPE_OBJECT, CONAFFINITY_OBJECT = 4, 7


@dataclass(frozen=True)
class HandConfig:
    """A hand's names and its open/closed commands.

    Attributes:
        kind: "parallel", "three_finger" or "external".
        actuators: actuators that open and close the fingers.
        joints: finger joints, reported as the finger state.
        tcp_site: the grasp centre; z is the approach direction, y the closing direction.
        open_ctrl, close_ctrl: actuator commands for open (pre-grasp) and for closing with
            the force limit.
        release_ctrl: commands for letting go (default: ``open_ctrl``).
        release_spread: spread angle while letting go [rad].
        knuckle_sensors: torque sensors at the knuckles (x component = flexion torque).
        touch_sensors: tactile pads, one tuple of touch sensors per finger (normal force).
        max_opening: largest distance between opposing contact surfaces [m].
        spread_actuator: the three-finger hand's spread actuator.
        camera: the wrist camera's MuJoCo name.
        pinch_spread: the spread that turns the two side-by-side fingers to face each other
            (a two-finger pinch, the thumb left open); None: the hand has no pinch.
        pinch_offset: where the pinching fingertips meet, along the tcp's y [m].
        span_ctrl: finger commands of the span preshape (the fingers bent back as far as
            they go, to close on a low object wider than ``max_opening`` from the table up,
            a book); None: the hand has none.
        span_opening: the distance between opposing fingertip pads in the span preshape [m].
        thumb: index of the thumb's actuator (the finger opposing the others).
        pinch_thumb: the thumb's command while pinching: curled away, 1.7 cm above the
            fingertips [rad of tendon]; None: no pinch.
        pinch_narrow_ctrl: the pinching fingers' command in the narrow pinch (their pads 4
            cm apart instead of 8) [rad of tendon].
        pinch_narrow_width: objects at most this across take the narrow pinch [m] (1 cm of
            room each side).
        driver: "gripper" (width with a force limit) or "tendon" (force-controlled
            underactuated fingers with knuckle gauges).
        grip_force: closing force of a grasp [N] (a tendon hand's: per finger, the thumb
            pressing ``thumb_ratio`` times as hard).
        max_grip_force: the firmest grip asked for [N] (a grasp far from the object's
            centre of mass: ``Recipe.force``); None: ``grip_force``.
        thumb_ratio: the thumb's force over the other fingers' (1: no thumb).
        press_force: downward force while closing on a flat object [N]: a tendon hand's
            fingertips must slide along the table as they curl (6 and 15 N held them
            back); a gripper's pads slide freely (4 N let them lift the hand).
        clearance: the preshape's opening beyond the object, each side [m] (perception is
            good to about 1 mm; 1 cm would leave the 8 cm gripper nothing over 7 cm).
        slips_by_closure: closing onto nothing while carrying means a slip (a gripper's
            width holds still while it holds; force-closed fingers keep wrapping).
        finger_depth: how far the contact surfaces reach along the approach beyond the tcp
            towards the palm [m].
        depth_below_top: a grasp from above puts the tcp this far under the object's top
            [m] (a gripper's pads centred 2 cm below it); None: at the object's middle (a
            tendon hand's fingertip pads).
        tip_clearance: the tcp's least height over the table in a grasp from above [m]
            (the finger ends clear of it while they close).
        palm_depth: the palm's distance behind the tcp [m] (kept above the object's top);
            None: not a limit.
        paired_fingers: two side-by-side fingers oppose the thumb (both must be on the
            object; the antipodal sampler needs a contact under each).
        ctrl_speed: the fastest the hand's commands move [their unit per s]; None: at
            once. A gripper's firmware closes at a set speed (the parallel gripper's
            width: 0.15 m/s, as industrial 2-finger grippers; at once, its pads hit a
            7 mm wrench handle at 1 m/s, sank 6 mm into its edge and rode over it).
    """

    kind: str
    actuators: tuple[str, ...]
    joints: tuple[str, ...]
    tcp_site: str
    open_ctrl: tuple[float, ...]
    close_ctrl: tuple[float, ...]
    knuckle_sensors: tuple[str, ...] = ()
    touch_sensors: tuple[tuple[str, ...], ...] = ()
    max_opening: float = 0.08
    spread_actuator: str | None = None
    camera: str | None = None
    release_ctrl: tuple[float, ...] | None = None
    release_spread: float = 0.0
    pinch_spread: float | None = None
    pinch_offset: float = 0.0
    span_ctrl: tuple[float, ...] | None = None
    span_opening: float = 0.0
    thumb: int = 0
    driver: str = "gripper"
    grip_force: float = 20.0
    max_grip_force: float | None = None
    thumb_ratio: float = 1.0
    press_force: float = 15.0
    clearance: float = 0.004
    slips_by_closure: bool = True
    finger_depth: float = 0.02
    depth_below_top: float | None = 0.02
    tip_clearance: float = 0.026
    palm_depth: float | None = None
    paired_fingers: bool = False
    pinch_thumb: float | None = None
    pinch_narrow_ctrl: float = 0.0
    pinch_narrow_width: float = 0.0
    ctrl_speed: float | None = None


@dataclass(frozen=True)
class RobotConfig:
    """The names that make up a robot in a compiled scene."""

    arm_joints: tuple[str, ...]
    arm_actuators: tuple[str, ...]
    home: tuple[float, ...]
    hand: HandConfig
    ft_force: str | None
    ft_torque: str | None
    base_joints: tuple[str, ...] = ()
    base_actuators: tuple[str, ...] = ()
    head_joints: tuple[str, ...] = ()
    head_actuators: tuple[str, ...] = ()
    head_camera: str | None = None
    ft_site: str | None = None  # the site of the wrist force/torque sensor
    max_vel: tuple[float, ...] = ()  # joint speed limits the planners time to [rad/s]
    max_acc: tuple[float, ...] = ()  # and acceleration limits [rad/s^2]
    ready: tuple[float, ...] | None = None  # the IK seed over the table; None: found by IK
    builtin_arm: bool = False  # the Panda (its tuned joint gains apply)

    @property
    def tcp_site(self) -> str:
        return self.hand.tcp_site


# Home: arm tucked to the +y side so that the head camera sees the whole table.
PANDA_HOME = (1.75, -0.5, 0.0, -2.6, 0.0, 2.0, 0.785398)
PANDA_JOINTS = tuple(f"arm/joint{i}" for i in range(1, 8))
PANDA_MAX_VEL = (2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61)  # [rad/s], Franka's datasheet
PANDA_MAX_ACC = (15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0)  # [rad/s^2]
PANDA_READY = (0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785)  # the hand over the table: the IK seed


def joint_limits(robot: RobotConfig) -> tuple[np.ndarray, np.ndarray]:
    """The arm's joint speed and acceleration limits [rad/s, rad/s^2], one per joint."""
    n = len(robot.arm_joints)
    if len(robot.max_vel) != n or len(robot.max_acc) != n:
        raise ValueError(f"RobotConfig: {len(robot.max_vel)} speed and {len(robot.max_acc)} acceleration limits "
                         f"for {n} joints")
    return np.array(robot.max_vel, dtype=float), np.array(robot.max_acc, dtype=float)


def parallel_hand(prefix: str = "hand/") -> HandConfig:
    return HandConfig(
        kind="parallel",
        actuators=(f"{prefix}gripper",),
        joints=(f"{prefix}finger_left", f"{prefix}finger_right"),
        tcp_site=f"{prefix}tcp",
        open_ctrl=(0.08,),
        close_ctrl=(0.0,),
        max_opening=0.08,
        camera=f"{prefix}wrist",
        palm_depth=0.036,  # the palm's face 3.8 cm behind the tcp in parallel_gripper.xml
        ctrl_speed=0.15,
        max_grip_force=38.0,  # under the 40 N force range of its actuator, so that the limit governs
    )


def desktop_gripper(prefix: str = "hand/") -> HandConfig:
    """The desktop arm's small gripper (``desktop_gripper.xml``: the parallel gripper's
    names, 0-27.5 mm, 8 N)."""
    return replace(parallel_hand(prefix), kind="desktop_gripper", open_ctrl=(0.0275,), max_opening=0.0275,
                   grip_force=8.0, max_grip_force=None, clearance=0.003, finger_depth=0.012,
                   depth_below_top=0.012,  # the 24 mm pads centred 12 mm under the top
                   tip_clearance=0.014,
                   palm_depth=0.022,  # the palm's face 2.2 cm behind the tcp
                   ctrl_speed=0.1)


def three_finger_hand(prefix: str = "hand/") -> HandConfig:
    fingers = ("f1", "f2", "f3")
    return HandConfig(
        kind="three_finger",
        actuators=tuple(f"{prefix}{f}" for f in fingers),
        joints=tuple(f"{prefix}{f}_{p}" for f in fingers for p in ("prox", "dist")),
        tcp_site=f"{prefix}tcp",
        open_ctrl=(-0.3, -0.3, -0.3),
        close_ctrl=(3.0, 3.0, 3.0),
        knuckle_sensors=tuple(f"{prefix}{f}_knuckle" for f in fingers),
        touch_sensors=tuple((f"{prefix}{f}_prox_touch", f"{prefix}{f}_tip_touch") for f in fingers),
        max_opening=0.12,
        spread_actuator=f"{prefix}spread",
        camera=f"{prefix}wrist",
        release_ctrl=(-0.6, -0.6, -0.6),
        release_spread=0.7,
        pinch_spread=1.5708,
        pinch_offset=0.042,  # the finger bases' y in three_finger.xml
        span_ctrl=(-0.9, -0.9, -0.9),
        span_opening=0.20,  # measured: the fingertip pads' inner faces at -0.9 rad
        thumb=2,
        driver="tendon",
        # The thumb opposes two fingers. Pressing with their sum would balance the forces
        # on a wide object, but on a thin one it wraps over the top and squeezes the
        # object out upwards; 1.5x holds both (measured on the library).
        grip_force=8.0,
        thumb_ratio=1.5,
        press_force=2.0,
        clearance=0.01,
        slips_by_closure=False,
        finger_depth=0.03,
        depth_below_top=None,
        tip_clearance=0.022,
        palm_depth=0.07,
        paired_fingers=True,
        pinch_thumb=1.2,
        pinch_narrow_ctrl=0.0,
        pinch_narrow_width=0.02,
    )


HAND_FILES = {"parallel": ASSETS / "parallel_gripper.xml", "three_finger": ASSETS / "three_finger.xml",
              "desktop_gripper": ASSETS / "desktop_gripper.xml"}
HAND_CONFIGS = {"parallel": parallel_hand, "three_finger": three_finger_hand, "desktop_gripper": desktop_gripper}

# Seed 003's desktop arm (``desktop_arm.xml``): its motors' speed limits (the Dobot
# Magician's 320 deg/s base and arm joints, 480 deg/s the roll, kept to half).
DESKTOP_JOINTS = ("j1", "j2", "j3", "j4")
DESKTOP_ACTUATORS = ("m1", "m2", "m3", "m4")
DESKTOP_HOME = (1.2, 0.0, 0.9, 0.0)  # the forearm turned to the robot's left, off the belt
DESKTOP_READY = (0.0, 0.2, 0.4, 0.0)  # the tool 9 cm over the belt's middle: the IK seed
DESKTOP_MAX_VEL = (2.8, 2.8, 2.8, 4.2)
DESKTOP_MAX_ACC = (10.0, 10.0, 10.0, 20.0)


def hand_posture_qadr(m: mujoco.MjModel, robot) -> np.ndarray:
    """qpos addresses of every hand joint (the fingers' of ``HandConfig.joints``, then the
    spread's): the hand's posture for collision checks."""
    fingers = m.jnt_qposadr[[m.joint(j).id for j in robot.hand.joints]]
    extra = [j for j in range(m.njnt) if _in_hand(m, int(m.jnt_bodyid[j]), robot.tcp_site)
             and m.jnt_qposadr[j] not in fingers]
    return np.concatenate([fingers, m.jnt_qposadr[extra]]).astype(int)


def _in_hand(m, body: int, tcp_site: str) -> bool:
    """Whether ``body`` is the hand's root (the tcp site's body) or below it."""
    root = int(m.site(tcp_site).bodyid[0])
    while body > 0:
        if body == root:
            return True
        body = int(m.body_parentid[body])
    return False
