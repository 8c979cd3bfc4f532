"""Build a compiled MuJoCo world from a ``SceneSpec``.

``build_world`` expands random objects, places them, assembles an ``MjSpec`` (table, walls,
bin, robot with hand and head, cameras, objects) and compiles it. The result is a
``World``: the model plus the names the rest of autograsp uses.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import mujoco
import numpy as np

from autograsp.errors import ConfigError
from autograsp.robots.config import (
    ASSETS,
    CONAFFINITY_OBJECT,
    CONAFFINITY_STATIC,
    CONTYPE_OBJECT,
    CONTYPE_STATIC,
    HAND_CONFIGS,
    HAND_FILES,
    RobotConfig,
)
from autograsp.robots.coupling import coupling
from autograsp.spatial import quat_from_yaw
from autograsp.world import arms
from autograsp.world.conveyor import add_conveyor, table_pieces, vision_cameras
from autograsp.world.objects import PRESETS, ObjectModel, ObjectSpec, build_object
from autograsp.world.placement import Placement, place_objects
from autograsp.world.scene import SceneSpec

G = mujoco.mjtGeom


@dataclass(frozen=True)
class World:
    """A compiled scene.

    Attributes:
        scene: the spec it was built from.
        model: the compiled MuJoCo model.
        robot: names of the robot's joints, actuators, sites and sensors.
        objects: the objects, in order, with their body names (``ObjectModel.name``).
        placements: where each object was put before settling.
        cameras: scene camera name -> MuJoCo camera name.
        home_qpos: the model's initial qpos (robot at home, objects placed).
    """

    scene: SceneSpec
    model: mujoco.MjModel
    robot: RobotConfig
    objects: tuple[ObjectModel, ...]
    placements: tuple[Placement, ...]
    cameras: dict[str, str]
    home_qpos: np.ndarray


def expand_objects(scene: SceneSpec, rng: np.random.Generator) -> list[ObjectSpec]:
    """The listed objects plus the random ones, with names and jittered sizes."""
    specs = list(scene.objects)
    r = scene.random_objects
    if r is not None:
        n = int(rng.integers(r.count[0], r.count[1] + 1))
        for _ in range(n):
            kind = str(rng.choice(r.kinds))
            p = PRESETS[kind]
            scale = rng.uniform(1 - r.size_jitter, 1 + r.size_jitter)
            specs.append(ObjectSpec(kind=kind, size=tuple(float(s * scale) for s in p.size)))
    named: list[ObjectSpec] = []
    counts: dict[str, int] = {}
    taken = {s.name for s in specs if s.name}
    for s in specs:
        if s.name is None:
            i = counts.get(s.kind, 0)
            while f"{s.kind}_{i}" in taken:
                i += 1
            counts[s.kind] = i + 1
            taken.add(f"{s.kind}_{i}")
            s = replace(s, name=f"{s.kind}_{i}")
        named.append(s)
    return named


def _look_at_xyaxes(pos: np.ndarray, target: np.ndarray) -> list[float]:
    f = target - pos
    f = f / np.linalg.norm(f)
    up = np.array([0.0, 0.0, 1.0])
    x = np.cross(f, up)
    if np.linalg.norm(x) < 1e-6:  # looking straight down: image up is +x
        x = np.array([0.0, -1.0, 0.0])
    x /= np.linalg.norm(x)
    y = np.cross(-f, x)
    return [*x, *y]


def _add_box(body, name, half, pos, rgba, friction=0.8, contype=CONTYPE_STATIC, conaffinity=CONAFFINITY_STATIC):
    return body.add_geom(
        name=name, type=G.mjGEOM_BOX, size=list(half), pos=list(pos), rgba=list(rgba),
        friction=[friction, 0.005, 0.0001], contype=contype, conaffinity=conaffinity,
    )


def _add_static(spec: mujoco.MjSpec, scene: SceneSpec) -> None:
    wb = spec.worldbody
    spec.add_texture(name="grid", type=mujoco.mjtTexture.mjTEXTURE_2D, builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
                     rgb1=[0.32, 0.34, 0.36], rgb2=[0.28, 0.3, 0.32], width=256, height=256)
    spec.add_material(name="grid", textures=["", "grid"], texrepeat=[8, 8])
    wb.add_geom(name="floor", type=G.mjGEOM_PLANE, size=[4, 4, 0.05], material="grid",
                contype=CONTYPE_STATIC, conaffinity=CONAFFINITY_STATIC)
    sun = 0.7 if scene.conveyor is None else 0.3  # the vision enclosure keeps most of it out
    wb.add_light(name="sun", pos=[0.4, 0, 3.0], dir=[0, 0, -1], diffuse=[sun, sun, sun],
                 specular=[0.1, 0.1, 0.1], castshadow=False, type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL)
    t = scene.table
    top = t.top_z
    thick = 0.04
    table = wb.add_body(name="table", pos=[*t.center, top])
    if scene.conveyor is None:
        _add_box(table, "table_top", (t.size[0] / 2, t.size[1] / 2, thick / 2), (0, 0, -thick / 2),
                 (0.78, 0.7, 0.58, 1), friction=t.friction)
    else:  # cut along the belt, which fills the cut flush with the top
        for i, (px, py, hx, hy) in enumerate(table_pieces(t.center, t.size, scene.conveyor)):
            _add_box(table, f"table_top{i}", (hx, hy, thick / 2), (px, py, -thick / 2), (0.78, 0.7, 0.58, 1),
                     friction=t.friction)
        add_conveyor(spec, scene.conveyor, top, CONTYPE_STATIC, CONAFFINITY_STATIC)
    for i, (lx, ly) in enumerate([(1, 1), (1, -1), (-1, 1), (-1, -1)]):
        table.add_geom(name=f"table_leg{i}", type=G.mjGEOM_BOX, size=[0.025, 0.025, (top - thick) / 2],
                       pos=[lx * (t.size[0] / 2 - 0.04), ly * (t.size[1] / 2 - 0.04), -thick - (top - thick) / 2],
                       rgba=[0.4, 0.35, 0.3, 1], contype=0, conaffinity=0)
    for w in scene.walls:
        axis = 0 if w.edge[1] == "x" else 1
        sign = 1.0 if w.edge[0] == "+" else -1.0
        half = [0.0, 0.0, w.height / 2]
        half[axis] = w.thickness / 2
        half[1 - axis] = t.size[1 - axis] / 2
        pos = [0.0, 0.0, w.height / 2]
        pos[axis] = sign * (t.size[axis] / 2 - w.thickness / 2)
        _add_box(table, f"wall{w.edge}", half, pos, (0.8, 0.72, 0.55, 1))
    for o in scene.obstacles:
        body = wb.add_body(name=f"obstacle_{o.name}", pos=list(o.pos), quat=[np.cos(o.yaw / 2), 0, 0, np.sin(o.yaw / 2)])
        _add_box(body, f"obstacle_{o.name}", tuple(v / 2 for v in o.size), (0, 0, 0), (0.55, 0.6, 0.5, 1))
    if scene.bin is not None:
        b = scene.bin
        sx, sy, sz = (float(s) / 2 for s in b.size)
        tw = b.wall / 2
        body = wb.add_body(name="bin", pos=[*b.center, top])
        c = (0.35, 0.45, 0.6, 1)
        _add_box(body, "bin_floor", (sx, sy, tw), (0, 0, tw), c)
        _add_box(body, "bin_wall+x", (tw, sy, sz), (sx - tw, 0, sz), c)
        _add_box(body, "bin_wall-x", (tw, sy, sz), (-sx + tw, 0, sz), c)
        _add_box(body, "bin_wall+y", (sx, tw, sz), (0, sy - tw, sz), c)
        _add_box(body, "bin_wall-y", (sx, tw, sz), (0, -sy + tw, sz), c)


def _resolve_path(scene: SceneSpec, path: str) -> Path:
    p = Path(path)
    if not p.is_absolute() and scene.base_dir:
        p = Path(scene.base_dir) / p
    return p


def add_robot(spec: mujoco.MjSpec, scene: SceneSpec) -> RobotConfig:
    """Add the scene's robot (base, arm, hand, optional head) to ``spec``; returns its names."""
    r = scene.robot
    mount_z = r.mount_height if r.mount_height is not None else scene.table.height
    bx, by, byaw = r.base_pose
    base = spec.worldbody.add_body(name="base", pos=[bx, by, 0.0], quat=list(quat_from_yaw(byaw)))
    base_joints: tuple[str, ...] = ()
    base_acts: tuple[str, ...] = ()
    if r.base == "mobile":
        base.mass, base.inertia, base.ipos = 30.0, [2.0, 2.0, 2.0], [0, 0, mount_z / 2]
        base.explicitinertial = True
        for name, jtype, axis in (("base_x", mujoco.mjtJoint.mjJNT_SLIDE, [1, 0, 0]),
                                  ("base_y", mujoco.mjtJoint.mjJNT_SLIDE, [0, 1, 0]),
                                  ("base_yaw", mujoco.mjtJoint.mjJNT_HINGE, [0, 0, 1])):
            base.add_joint(name=name, type=jtype, axis=axis, damping=200.0, armature=1.0)
            act = spec.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
            act.set_to_position(kp=4000.0, kv=800.0)
        base_joints = base_acts = ("base_x", "base_y", "base_yaw")
    if r.arm != "desktop" or r.external_arm is not None:  # the desktop arm stands on the table
        base.add_geom(name="pedestal", type=G.mjGEOM_BOX, size=[0.1, 0.1, mount_z / 2], pos=[-0.02, 0, mount_z / 2],
                      rgba=[0.25, 0.25, 0.3, 1], contype=0, conaffinity=0)
    mount = base.add_site(name="arm_mount", pos=[0, 0, mount_z])

    if r.external_arm:
        a = arms.external(r.external_arm, _resolve_path(scene, r.external_arm.mjcf))
    else:
        a = arms.desktop() if r.arm == "desktop" else arms.panda()
    arm = a.spec
    spec.attach(arm, prefix="arm/", site=mount)

    hand_spec = mujoco.MjSpec.from_file(str(HAND_FILES[r.hand]))
    if r.grip_force is not None:
        for act in hand_spec.actuators:
            if act.name != "spread":
                act.forcerange = [-r.grip_force, r.grip_force]
    spec.attach(hand_spec, prefix="hand/", site=spec.site(f"arm/{a.flange}"))
    hand = HAND_CONFIGS[r.hand]("hand/")

    head_joints: tuple[str, ...] = ()
    head_acts: tuple[str, ...] = ()
    head_cam = None
    if r.head:
        head = mujoco.MjSpec.from_file(str(ASSETS / "head.xml"))
        head_site = spec.worldbody.add_site(name="head_mount", pos=list(r.head_pose))
        spec.attach(head, prefix="head/", site=head_site)
        head_joints = head_acts = ("head/head_pan", "head/head_tilt")
        head_cam = "head/head"
    def arm_name(n: str | None) -> str | None:
        return f"arm/{n}" if n else None

    return RobotConfig(
        arm_joints=tuple(f"arm/{j}" for j in a.joints), arm_actuators=tuple(f"arm/{x}" for x in a.actuators),
        home=a.home, hand=hand, ft_force=arm_name(a.ft_force), ft_torque=arm_name(a.ft_torque),
        base_joints=base_joints, base_actuators=base_acts, head_joints=head_joints, head_actuators=head_acts,
        head_camera=head_cam, ft_site=arm_name(a.ft_site), max_vel=a.max_vel, max_acc=a.max_acc, ready=a.ready,
        builtin_arm=a.builtin,
    )


def head_aim(scene: SceneSpec) -> tuple[float, float]:
    """Pan and tilt [rad] that point the head camera at the table's centre (in the
    benchmarking cell: at the robot's grasp spot on the belt)."""
    hx, hy, hz = scene.robot.head_pose
    c = scene.conveyor
    tx, ty = scene.table.center if c is None else (c.x, c.robot_y)
    d = np.array([tx - hx, ty - hy])
    return float(np.arctan2(d[1], d[0])), float(np.arctan2(hz + 0.08 - scene.table.top_z, np.linalg.norm(d)))


def _add_cameras(spec: mujoco.MjSpec, scene: SceneSpec, robot: RobotConfig) -> dict[str, str]:
    names = {}
    t = scene.table
    for cam in scene.cameras:
        if cam.mount == "head":
            if robot.head_camera is None:
                raise ConfigError(f"cameras.{cam.name}: mount 'head' needs robot.head: true")
            mj_name = robot.head_camera
        elif cam.mount == "wrist":
            if robot.hand.camera is None:
                raise ConfigError(f"cameras.{cam.name}: the hand has no wrist camera")
            mj_name = robot.hand.camera
        else:
            if cam.mount == "top":
                pos = np.array([*t.center, t.top_z + 1.0]) if cam.pos is None else np.array(cam.pos)
                target = np.array([*t.center, t.top_z]) if cam.lookat is None else np.array(cam.lookat)
            else:
                pos, target = np.array(cam.pos), np.array(cam.lookat)
            mj_name = f"cam/{cam.name}"
            spec.worldbody.add_camera(name=mj_name, pos=list(pos), xyaxes=_look_at_xyaxes(pos, target),
                                      fovy=cam.fovy or 50.0)
        if cam.fovy is not None and cam.mount in ("head", "wrist"):
            spec.camera(mj_name).fovy = cam.fovy
        names[cam.name] = mj_name
    return names


# MuJoCo's soft contacts are stiff per unit of the body's mass (the force at a given
# penetration grows with the effective mass): a 16 g brick squeezed at 20 N sank 8 mm
# into the table and the pads sank into it until they met over it. Lighter objects get
# a shorter time constant (the force ~ m / timeconst^2), so that a given force presses
# every object about as deep as a 250 g one at MuJoCo's default 0.02 s; and their solref
# dominates the mix with the pads' and the table's. Heavier objects keep MuJoCo's defaults
# (dominating the mix, a 0.5 kg box held by the pads drifted 0.55 mm instead of 0.22).
CONTACT_MASS = 0.25  # [kg]
OBJECT_SOLMIX = 10.0


def contact_timeconst(mass: float, timestep: float) -> float:
    """The contact time constant [s] of an object of ``mass`` [kg]: 0.02 s from
    ``CONTACT_MASS`` up, shorter below (never under two physics steps, MuJoCo's floor)."""
    return float(max(2 * timestep, 0.02 * min(1.0, np.sqrt(mass / CONTACT_MASS))))


def _add_object(spec: mujoco.MjSpec, model: ObjectModel, place: Placement, table_z: float) -> None:
    s = model.spec
    z = table_z + model.rest_half_height + 0.001
    body = spec.worldbody.add_body(name=model.name, pos=[place.x, place.y, z], quat=list(quat_from_yaw(place.yaw)))
    body.add_freejoint(name=model.name)
    types = {"box": G.mjGEOM_BOX, "sphere": G.mjGEOM_SPHERE, "capsule": G.mjGEOM_CAPSULE,
             "cylinder": G.mjGEOM_CYLINDER, "mesh": G.mjGEOM_MESH}
    density = model.mass / model.collision_volume  # uniform: the compiled mass is the spec's
    rgba = list(s.rgba) if s.rgba else [0.6, 0.6, 0.6, 1]
    light = model.mass < CONTACT_MASS
    contact = dict(solref=[contact_timeconst(model.mass, spec.option.timestep), 1.0], solmix=OBJECT_SOLMIX) if light else {}
    for i, p in enumerate(model.parts):
        kw = dict(name=f"{model.name}/g{i}", type=types[p.type], pos=list(p.pos), quat=list(p.quat),
                  friction=[s.friction, 0.005, s.rolling_friction], density=density, rgba=rgba,
                  contype=CONTYPE_OBJECT, conaffinity=CONAFFINITY_OBJECT, condim=6 if s.rolling_friction > 0 else 4,
                  **contact)
        if p.type == "mesh":
            mesh_name = f"{model.name}/m{i}"
            assert p.vertices is not None  # a mesh part carries its vertices
            spec.add_mesh(name=mesh_name, uservert=p.vertices.astype(float).ravel().tolist())
            kw["meshname"] = mesh_name
            if model.visual_mesh is not None:
                kw["group"] = 3
        else:
            kw["size"] = list(p.size) + [0.0] * (3 - len(p.size))
        body.add_geom(**kw)
    if model.visual_mesh is not None:
        v, f = model.visual_mesh
        spec.add_mesh(name=f"{model.name}/visual", uservert=v.astype(float).ravel().tolist(),
                      userface=f.astype(int).ravel().tolist())
        body.add_geom(name=f"{model.name}/visual", type=G.mjGEOM_MESH, meshname=f"{model.name}/visual",
                      contype=0, conaffinity=0, density=0, rgba=rgba, group=2)


def build_world(scene: SceneSpec) -> World:
    """Expand, place and compile ``scene`` into a ``World`` (objects not yet settled).

    Raises:
        ConfigError, MeshImportError, PlacementError: the scene cannot be built; the
            message names what and why.
    """
    rng = np.random.default_rng(scene.seed)
    specs = expand_objects(scene, rng)
    base_dir = Path(scene.base_dir) if scene.base_dir else None
    models = [build_object(s, s.name, base_dir, rng) for s in specs]  # type: ignore[arg-type]
    placements = place_objects(scene, models, rng)
    return _compile(scene, models, placements)


def workcell(world: World) -> World:
    """What the robot knows before it looks: the same robot, furniture and cameras with
    no objects (compiled from the scene without them, so nothing in it tells where an
    object is, how big or how heavy). The robot's and furniture's indices (qpos, qvel,
    bodies, geoms, actuators, sensors, cameras) are the world's: objects come last."""
    key = repr(_cell_scene(world.scene))
    cell = _CELLS.get(key)
    if cell is None:
        cell = _compile(_cell_scene(world.scene), [], [])
        if len(_CELLS) >= 8:
            _CELLS.pop(next(iter(_CELLS)))
        _CELLS[key] = cell
    if world.model.nq < cell.model.nq or world.model.nu != cell.model.nu:
        raise ConfigError("workcell: the world's robot and furniture do not come first in its model")
    return cell


_CELLS: dict[str, World] = {}


def _cell_scene(scene: SceneSpec) -> SceneSpec:
    return replace(scene, objects=[], random_objects=None)


def _compile(scene: SceneSpec, models: list[ObjectModel], placements: list[Placement]) -> World:
    if scene.conveyor is not None:  # the cell's own cameras, unless the scene names its own
        have = {c.name for c in scene.cameras}
        extra = [c for c in vision_cameras(scene.conveyor, scene.table.top_z) if c.name not in have]
        scene = replace(scene, cameras=[*scene.cameras, *extra])
    spec = mujoco.MjSpec()
    spec.modelname = "autograsp"
    o = spec.option
    o.timestep = scene.physics.timestep
    o.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    o.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    o.impratio = scene.physics.impratio
    o.noslip_iterations = scene.physics.noslip_iterations
    o.solver = mujoco.mjtSolver.mjSOL_NEWTON
    o.iterations = 50
    o.ls_iterations = 20
    # Objects at rest sleep (no contact solving) until something touches them: twice the
    # physics speed on a table of resting objects.
    o.enableflags |= mujoco.mjtEnableBit.mjENBL_SLEEP
    spec.visual.quality.offsamples = 0
    spec.visual.quality.shadowsize = 0
    spec.visual.map.znear = 0.01
    spec.visual.map.zfar = 20.0
    spec.visual.headlight.ambient = [0.35, 0.35, 0.35]
    spec.visual.headlight.diffuse = [0.4, 0.4, 0.4]
    spec.visual.headlight.specular = [0.0, 0.0, 0.0]
    spec.visual.global_.offwidth = max([c.width for c in scene.cameras] + [640])
    spec.visual.global_.offheight = max([c.height for c in scene.cameras] + [480])

    _add_static(spec, scene)
    robot = add_robot(spec, scene)
    cameras = _add_cameras(spec, scene, robot)
    for m, p in zip(models, placements):
        _add_object(spec, m, p, scene.table.top_z)
    try:
        model = spec.compile()
    except ValueError as err:
        raise ConfigError(f"scene does not compile: {err}") from err

    data = mujoco.MjData(model)
    cp = coupling(model, robot.arm_joints, int(model.site_bodyid[model.site(robot.tcp_site).id]))
    cp.set_qpos(model, data.qpos, np.asarray(robot.home, dtype=float))  # a linkage's passive joints with them
    if robot.head_joints:
        pan, tilt = head_aim(scene)
        data.joint(robot.head_joints[0]).qpos[0] = pan
        data.joint(robot.head_joints[1]).qpos[0] = tilt
    return World(scene, model, robot, tuple(models), tuple(placements), cameras, data.qpos.copy())
