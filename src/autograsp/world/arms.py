"""The arm of a scene: the built-in Panda, or a user's MJCF arm checked and prepared.

A user's arm is its MJCF plus the names the scene gives (``ExternalArm``): the joints,
base to tip, their torque actuators, and the mount (a site at the flange, or a body whose
frame is the flange). What the stack needs beyond that is read from the model (joint
ranges, torque limits) or given in the scene with documented defaults (joint speed and
acceleration limits). An arm without a wrist force/torque sensor gets one: autograsp adds
a 100 g sensor body between the flange and the hand, as the hardware is mounted, with a
force and a torque sensor at its site. Every problem is one line that names it and what
the file has instead.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from autograsp.errors import ConfigError, UnknownNameError
from autograsp.robots.config import (
    ASSETS,
    CONAFFINITY_ROBOT,
    CONTYPE_ROBOT,
    DESKTOP_ACTUATORS,
    DESKTOP_HOME,
    DESKTOP_JOINTS,
    DESKTOP_MAX_ACC,
    DESKTOP_MAX_VEL,
    DESKTOP_READY,
    PANDA_HOME,
    PANDA_JOINTS,
    PANDA_MAX_ACC,
    PANDA_MAX_VEL,
    PANDA_READY,
)
from autograsp.world.scene import ExternalArm

# The sensor body autograsp mounts on an arm without its own: 100 g, 12 mm thick.
FT_MASS, FT_THICKNESS = 0.1, 0.012


@dataclass(frozen=True)
class ArmNames:
    """An arm prepared for attaching (names without the ``arm/`` prefix)."""

    spec: mujoco.MjSpec
    joints: tuple[str, ...]
    actuators: tuple[str, ...]
    home: tuple[float, ...]
    flange: str  # the site the hand attaches to
    ft_force: str | None
    ft_torque: str | None
    ft_site: str | None
    max_vel: tuple[float, ...]
    max_acc: tuple[float, ...]
    ready: tuple[float, ...] | None  # None: computed by IK for the arm (``IKSolver.ready_q``)
    builtin: bool = False


def panda() -> ArmNames:
    spec = mujoco.MjSpec.from_file(str(ASSETS / "panda.xml"))
    j = tuple(n.removeprefix("arm/") for n in PANDA_JOINTS)
    return ArmNames(spec, j, j, PANDA_HOME, "flange", "ft_force", "ft_torque", "ft_site",
                    PANDA_MAX_VEL, PANDA_MAX_ACC, PANDA_READY, builtin=True)


def desktop() -> ArmNames:
    """Seed 003's 4-DOF desktop arm, prepared as a user's arm is (a wrist sensor mounted
    at its flange)."""
    ext = ExternalArm(mjcf=str(ASSETS / "desktop_arm.xml"), joints=DESKTOP_JOINTS, actuators=DESKTOP_ACTUATORS,
                      mount_site="flange", home=DESKTOP_HOME, max_velocity=DESKTOP_MAX_VEL,
                      max_acceleration=DESKTOP_MAX_ACC, ready=DESKTOP_READY)
    return external(ext, ASSETS / "desktop_arm.xml")


def _per_joint(value: float | tuple[float, ...], n: int, where: str) -> tuple[float, ...]:
    v = np.broadcast_to(np.asarray(value, dtype=float), (n,)) if np.ndim(value) == 0 else np.asarray(value, dtype=float)
    if v.shape != (n,) or not np.all(np.isfinite(v)) or np.any(v <= 0):
        raise ConfigError(f"{where}: got {value!r}; expected one positive number or {n} (one per joint)")
    return tuple(float(x) for x in v)


def external(ext: ExternalArm, path: Path) -> ArmNames:
    """Load, check and prepare a user's arm (``ExternalArm``) from ``path``."""
    if not path.is_file():
        raise ConfigError(f"robot.external_arm.mjcf: {path}: no such file")
    try:
        spec = mujoco.MjSpec.from_file(str(path))
        if ext.ranges is not None:
            have = {j.name: j for j in spec.joints}
            for name, (lo, hi) in zip(ext.joints, ext.ranges):
                if name in have:
                    have[name].range = [lo, hi]
                    have[name].limited = mujoco.mjtLimited.mjLIMITED_TRUE
        model = spec.compile()
    except Exception as err:
        first = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        raise ConfigError(f"robot.external_arm.mjcf: {path}: not loadable MJCF ({first})") from None
    joints = [model.joint(i).name for i in range(model.njnt)]
    actuators = [model.actuator(i).name for i in range(model.nu)]
    for name in ext.joints:
        if name not in joints:
            raise UnknownNameError(f"robot.external_arm.joints: no joint named {name!r} in {path.name}; "
                                   f"it has {', '.join(joints) or 'none'}")
    for name in ext.actuators:
        if name not in actuators:
            raise UnknownNameError(f"robot.external_arm.actuators: no actuator named {name!r} in {path.name}; "
                                   f"it has {', '.join(actuators) or 'none'}")
    for jn, an in zip(ext.joints, ext.actuators):
        j, a = model.joint(jn), model.actuator(an)
        if int(model.jnt_type[j.id]) not in (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE):
            raise ConfigError(f"robot.external_arm.joints: {jn!r} is not a hinge or slide joint")
        if not model.jnt_limited[j.id]:
            raise ConfigError(f"robot.external_arm.joints: joint {jn!r} has no limits; give it a range in the MJCF "
                              "or in robot.external_arm.ranges (the planners and IK keep to them)")
        if int(model.actuator_trntype[a.id]) != mujoco.mjtTrn.mjTRN_JOINT or int(model.actuator_trnid[a.id, 0]) != j.id:
            target = model.joint(int(model.actuator_trnid[a.id, 0])).name \
                if int(model.actuator_trntype[a.id]) == mujoco.mjtTrn.mjTRN_JOINT else "no joint"
            raise ConfigError(f"robot.external_arm.actuators: {an!r} drives {target!r}, not joint {jn!r} "
                              "(give the actuators in the joints' order)")
        if int(model.actuator_biastype[a.id]) != mujoco.mjtBias.mjBIAS_NONE \
                or int(model.actuator_gaintype[a.id]) != mujoco.mjtGain.mjGAIN_FIXED:
            raise ConfigError(f"robot.external_arm.actuators: {an!r} is a servo (position or velocity), not a torque "
                              "motor; autograsp's controllers command joint torques (use <motor> actuators)")
    mount = _mount(spec, ext, path)
    ft_force, ft_torque, ft_site = ext.ft_force, ext.ft_torque, None
    flange: str
    sensors = {s.name: s for s in spec.sensors}
    for sensor in (ft_force, ft_torque):
        if sensor is not None and sensor not in sensors:
            raise UnknownNameError(f"robot.external_arm.ft_force/ft_torque: no sensor named {sensor!r} in "
                                   f"{path.name}; it has {', '.join(sensors) or 'none'}")
    if ft_force is not None:
        if (ft_torque is None or sensors[ft_force].objname != sensors[ft_torque].objname
                or sensors[ft_force].type != mujoco.mjtSensor.mjSENS_FORCE):
            raise ConfigError("robot.external_arm.ft_force/ft_torque: give a force and a torque sensor at the same "
                              "site, or neither (autograsp then mounts its own)")
        ft_site, flange = sensors[ft_force].objname, mount
    else:
        ft_force, ft_torque, ft_site, flange = _mount_ft_sensor(spec, mount)
    for g in spec.geoms:  # the arm collides as the robot does (with the world and objects, not the hand)
        if g.contype or g.conaffinity:
            g.contype, g.conaffinity = CONTYPE_ROBOT, CONAFFINITY_ROBOT
    n = len(ext.joints)
    home = ext.home or (0.0,) * n
    for jn, v in zip(ext.joints, home):
        lo, hi = model.jnt_range[model.joint(jn).id]
        if not lo - 1e-9 <= v <= hi + 1e-9:
            raise ConfigError(f"robot.external_arm.home: {jn} = {v} is outside its range [{lo:.4g}, {hi:.4g}]")
    return ArmNames(spec, tuple(ext.joints), tuple(ext.actuators), tuple(home), flange, ft_force, ft_torque, ft_site,
                    _per_joint(ext.max_velocity, n, "robot.external_arm.max_velocity"),
                    _per_joint(ext.max_acceleration, n, "robot.external_arm.max_acceleration"), ext.ready)


def _mount(spec: mujoco.MjSpec, ext: ExternalArm, path: Path) -> str:
    """The flange site's name (a site added at ``mount_body``'s frame if that is given)."""
    if ext.mount_site is not None:
        sites = [s.name for s in spec.sites]
        if ext.mount_site not in sites:
            raise UnknownNameError(f"robot.external_arm.mount_site: no site named {ext.mount_site!r} in {path.name}; "
                                   f"it has {', '.join(sites) or 'none'} (or give mount_body)")
        return ext.mount_site
    bodies = [b.name for b in spec.bodies]
    if ext.mount_body not in bodies:
        raise UnknownNameError(f"robot.external_arm.mount_body: no body named {ext.mount_body!r} in {path.name}; "
                               f"it has {', '.join(bodies)}")
    spec.body(ext.mount_body).add_site(name="autograsp_mount", pos=[0, 0, 0], quat=[1, 0, 0, 0])
    return "autograsp_mount"


def _mount_ft_sensor(spec: mujoco.MjSpec, mount: str) -> tuple[str, str, str, str]:
    """A sensor body at the mount site, its site and the force/torque sensors; the hand
    goes on its far face. Returns (force, torque, sensor site, new flange site)."""
    site = spec.site(mount)
    parent = site.parent
    body = parent.add_body(name="autograsp_ft", pos=list(site.pos), quat=list(site.quat))
    body.mass, body.inertia, body.ipos = FT_MASS, [5e-5, 5e-5, 8e-5], [0, 0, FT_THICKNESS / 2]
    body.explicitinertial = True
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[0.035, FT_THICKNESS / 2, 0], pos=[0, 0, FT_THICKNESS / 2],
                  rgba=[0.2, 0.2, 0.2, 1], contype=0, conaffinity=0, group=1)
    body.add_site(name="autograsp_ft_site", pos=[0, 0, 0], size=[0.01, 0, 0])
    body.add_site(name="autograsp_flange", pos=[0, 0, FT_THICKNESS], size=[0.005, 0, 0])
    for name, kind in (("autograsp_ft_force", mujoco.mjtSensor.mjSENS_FORCE),
                       ("autograsp_ft_torque", mujoco.mjtSensor.mjSENS_TORQUE)):
        spec.add_sensor(name=name, type=kind, objtype=mujoco.mjtObj.mjOBJ_SITE, objname="autograsp_ft_site")
    return "autograsp_ft_force", "autograsp_ft_torque", "autograsp_ft_site", "autograsp_flange"
