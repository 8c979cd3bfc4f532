"""The scene description: ``SceneSpec`` and its parts, loadable from YAML (the robot's
part in ``world.robot_spec``).

A scene holds a table (size, height, friction), optional walls at chosen table edges, an
optional bin, an optional conveyor with its vision enclosure (seed 003's cell), the objects (listed, or drawn at random from the library), the robot, the
cameras and a seed. World frame W: z up, origin on the floor under the robot's base; the
robot faces +x, the table lies in front of it.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Literal

import numpy as np

from autograsp.config import from_dict, load_yaml, positive
from autograsp.errors import ConfigError, UnknownNameError
from autograsp.world.conveyor import ConveyorSpec
from autograsp.world.objects import PRESETS, ObjectSpec
from autograsp.world.robot_spec import ARM_KINDS as ARM_KINDS  # re-exported: a scene's robot block
from autograsp.world.robot_spec import HAND_KINDS as HAND_KINDS
from autograsp.world.robot_spec import ExternalArm as ExternalArm
from autograsp.world.robot_spec import RobotSpec as RobotSpec
from autograsp.world.robot_spec import load_robot as load_robot
from autograsp.world.sensors import SensorSpec

Edge = Literal["+x", "-x", "+y", "-y"]
CAMERA_MOUNTS = ("head", "wrist", "top", "fixed")

# Library objects a top-down grasp can take with either hand (at most 60 mm across before
# size jitter); the demo draws from these.
PICKABLE_KINDS = ("box", "cylinder", "ball", "plum", "capsule", "banana")


@dataclass(frozen=True)
class TableSpec:
    """A table in front of the robot.

    Attributes:
        size: (x, y) extents of the top [m]; x points away from the robot.
        height: height of the top above the floor [m].
        center: (x, y) of the top's centre in the world [m].
        friction: sliding friction of the top.
        margin: keep-out band along the edges for random placement [m].
    """

    size: tuple[float, float] = (0.61, 0.9)
    height: float = 0.75
    center: tuple[float, float] = (0.45, 0.0)
    friction: float = 0.8
    margin: float = 0.02

    def __post_init__(self) -> None:
        positive("table.size[0]", self.size[0], "m")
        positive("table.size[1]", self.size[1], "m")
        positive("table.height", self.height, "m")
        positive("table.friction", self.friction, "")
        if self.margin < 0:
            raise ConfigError(f"table.margin: got {self.margin!r}; expected a value >= 0 m")

    @property
    def top_z(self) -> float:
        return self.height

    def xy_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        c, h = np.array(self.center), np.array(self.size) / 2
        return c - h, c + h


@dataclass(frozen=True)
class WallSpec:
    """A vertical wall standing on the table along one edge (seed 004's cardboard wall)."""

    edge: Edge = "+y"
    height: float = 0.25
    thickness: float = 0.02

    def __post_init__(self) -> None:
        if self.edge not in ("+x", "-x", "+y", "-y"):
            raise ConfigError(f"walls.edge: got {self.edge!r}; expected one of '+x', '-x', '+y', '-y'")
        positive("walls.height", self.height, "m")
        positive("walls.thickness", self.thickness, "m")


@dataclass(frozen=True)
class ObstacleSpec:
    """A fixed box in the world (a shelf board, a block, a partition) that planning must avoid.

    Attributes:
        size: full extents (x, y, z) [m] before the yaw.
        pos: centre in the world [m].
        yaw: rotation about z [rad].
    """

    name: str
    size: tuple[float, float, float]
    pos: tuple[float, float, float]
    yaw: float = 0.0

    def __post_init__(self) -> None:
        if not self.name or not all(c.isalnum() or c in "_-" for c in self.name):
            raise ConfigError(f"obstacles.name: got {self.name!r}; expected letters, digits, '_' or '-'")
        if len(self.size) != 3 or not all(np.isfinite(v) and v > 0 for v in self.size):
            raise ConfigError(f"obstacles.size: got {self.size!r}; expected three extents > 0 m")
        if len(self.pos) != 3 or not all(np.isfinite(v) for v in self.pos):
            raise ConfigError(f"obstacles.pos: got {self.pos!r}; expected three finite coordinates [m]")
        if not np.isfinite(self.yaw):
            raise ConfigError(f"obstacles.yaw: got {self.yaw!r}; expected a finite angle [rad]")


@dataclass(frozen=True)
class BinSpec:
    """An open box on the table that picked objects are dropped into.

    Attributes:
        center: (x, y) of the bin in the world [m].
        size: outer (x, y, z) extents [m].
        wall: wall thickness [m].
    """

    center: tuple[float, float] = (0.42, -0.32)
    size: tuple[float, float, float] = (0.22, 0.2, 0.08)
    wall: float = 0.01

    def __post_init__(self) -> None:
        for i, s in enumerate(self.size):
            positive(f"bin.size[{i}]", s, "m")
        positive("bin.wall", self.wall, "m")
        if 2 * self.wall >= min(self.size[:2]):
            raise ConfigError(f"bin.wall: got {self.wall!r}; must be less than half the bin's width")


@dataclass(frozen=True)
class RandomObjects:
    """Objects drawn from the library with the scene's seed.

    Attributes:
        count: (min, max) number of objects, inclusive.
        kinds: library kinds to draw from.
        size_jitter: relative size variation, uniform in [1 - j, 1 + j].
        clutter: probability that an object is placed touching an earlier one.
        near_wall: probability that an object is placed against a wall (if any).
        near_edge: probability that an object is placed at a table edge.
    """

    count: tuple[int, int] = (3, 3)
    kinds: tuple[str, ...] = PICKABLE_KINDS
    size_jitter: float = 0.15
    clutter: float = 0.0
    near_wall: float = 0.0
    near_edge: float = 0.0

    def __post_init__(self) -> None:
        lo, hi = self.count
        if lo < 0 or hi < lo:
            raise ConfigError(f"random_objects.count: got {list(self.count)}; expected [min, max] with 0 <= min <= max")
        for k in self.kinds:
            if k not in PRESETS:
                raise UnknownNameError(
                    f"random_objects.kinds: unknown object kind {k!r}; known kinds are {', '.join(sorted(PRESETS))}"
                )
        if not 0 <= self.size_jitter < 1:
            raise ConfigError(f"random_objects.size_jitter: got {self.size_jitter!r}; expected 0 <= j < 1")
        for name in ("clutter", "near_wall", "near_edge"):
            v = getattr(self, name)
            if not 0 <= v <= 1:
                raise ConfigError(f"random_objects.{name}: got {v!r}; expected a probability in [0, 1]")


@dataclass(frozen=True)
class CameraSpec:
    """A camera: one of the robot's ("head", "wrist"), the fixed top-down one ("top"), or a
    user's fixed camera.

    Attributes:
        name: camera name (unique).
        mount: "head", "wrist", "top" or "fixed".
        width, height: image size [px].
        fovy: vertical field of view [deg]; default per mount.
        pos: camera position for a fixed camera [m].
        lookat: point it looks at [m].
        depth_noise: depth noise std at 1 m [m], growing with depth squared; None: the
            scene's ``sensors`` (0 with exact sensors).
    """

    name: str
    mount: str = "fixed"
    width: int = 640
    height: int = 480
    fovy: float | None = None
    pos: tuple[float, float, float] | None = None
    lookat: tuple[float, float, float] | None = None
    depth_noise: float | None = None

    def __post_init__(self) -> None:
        if self.mount not in CAMERA_MOUNTS:
            raise UnknownNameError(f"cameras.mount: unknown mount {self.mount!r}; known mounts are {', '.join(CAMERA_MOUNTS)}")
        if not (16 <= self.width <= 4096 and 16 <= self.height <= 4096):
            raise ConfigError(f"cameras.{self.name}: size {self.width}x{self.height}; allowed is 16-4096 px per side")
        if self.fovy is not None and not 1 <= self.fovy <= 170:
            raise ConfigError(f"cameras.{self.name}.fovy: got {self.fovy!r}; allowed is 1-170 deg")
        if self.mount == "fixed" and (self.pos is None or self.lookat is None):
            raise ConfigError(f"cameras.{self.name}: a fixed camera needs pos and lookat")
        if self.depth_noise is not None and not self.depth_noise >= 0:
            raise ConfigError(f"cameras.{self.name}.depth_noise: got {self.depth_noise!r}; expected >= 0 m")


@dataclass(frozen=True)
class PhysicsSpec:
    """Simulation settings.

    Attributes:
        timestep: physics step [s]; allowed 0.0005-0.002.
        impratio: ratio of frictional to normal constraint impedance (elliptic cones).
        noslip_iterations: post-solve iterations that remove slip at contacts; these keep
            a held object from creeping out of the hand (0 turns them off).
        settle_time: longest time given to objects to come to rest after placement [s].
        decoupled_sliding: a sliding contact's normal force as that of a contact at rest
            (``autograsp.sim.sliding``); False leaves MuJoCo's convex model, which
            pushes a sliding contact apart the harder the more mass stands behind it
            (an arm pressing its pads down, or an object, while it slides).
    """

    timestep: float = 0.002
    impratio: float = 10.0
    noslip_iterations: int = 3
    settle_time: float = 2.0
    decoupled_sliding: bool = True

    def __post_init__(self) -> None:
        if not 0.0005 <= self.timestep <= 0.002:
            raise ConfigError(f"physics.timestep: got {self.timestep!r}; allowed is 0.0005-0.002 s")
        positive("physics.impratio", self.impratio, "")
        if not 0 <= self.noslip_iterations <= 100:
            raise ConfigError(f"physics.noslip_iterations: got {self.noslip_iterations!r}; allowed is 0-100")
        positive("physics.settle_time", self.settle_time, "s")


DEFAULT_CAMERAS = (
    CameraSpec(name="head", mount="head"),
    CameraSpec(name="wrist", mount="wrist"),
    CameraSpec(name="top", mount="top"),
    CameraSpec(name="overview", mount="fixed", pos=(1.4, -1.0, 1.6), lookat=(0.3, 0.0, 0.95)),
)


@dataclass(frozen=True)
class SceneSpec:
    """Everything that defines a scene. Build it in Python or load it with ``load_scene``."""

    table: TableSpec = field(default_factory=TableSpec)
    walls: list[WallSpec] = field(default_factory=list)
    obstacles: list[ObstacleSpec] = field(default_factory=list)
    bin: BinSpec | None = field(default_factory=BinSpec)
    conveyor: ConveyorSpec | None = None  # seed 003's cell: a belt through the table (world.conveyor)
    objects: list[ObjectSpec] = field(default_factory=list)
    random_objects: RandomObjects | None = None
    robot: RobotSpec = field(default_factory=RobotSpec)
    cameras: list[CameraSpec] = field(default_factory=lambda: list(DEFAULT_CAMERAS))
    physics: PhysicsSpec = field(default_factory=PhysicsSpec)
    sensors: SensorSpec = field(default_factory=SensorSpec)
    seed: int = 0
    base_dir: str | None = None  # folder of the YAML file; relative paths resolve here

    def __post_init__(self) -> None:
        names = [c.name for c in self.cameras]
        if len(set(names)) != len(names):
            raise ConfigError(f"cameras: names must be unique; got {names}")
        edges = [w.edge for w in self.walls]
        if len(set(edges)) != len(edges):
            raise ConfigError(f"walls: at most one wall per edge; got {edges}")
        obs = [o.name for o in self.obstacles]
        if len(set(obs)) != len(obs):
            raise ConfigError(f"obstacles: names must be unique; got {obs}")
        obj_names = [o.name for o in self.objects if o.name]
        if len(set(obj_names)) != len(obj_names):
            raise ConfigError(f"objects: names must be unique; got {obj_names}")
        if self.seed < 0:
            raise ConfigError(f"seed: got {self.seed!r}; expected an integer >= 0")

    def with_hand(self, hand: str) -> SceneSpec:
        return replace(self, robot=replace(self.robot, hand=hand))

    def with_sensors(self, mode: str) -> SceneSpec:
        """The same scene with ``realistic`` or ``exact`` sensors (other settings kept)."""
        return replace(self, sensors=replace(self.sensors, mode=SensorSpec.named(mode).mode))


def scene_from_dict(data: dict, base_dir: str | Path | None = None) -> SceneSpec:
    """Validate a parsed YAML document into a ``SceneSpec``."""
    if data is None:
        data = {}
    spec = from_dict(SceneSpec, data)
    if base_dir is not None:
        spec = replace(spec, base_dir=str(base_dir))
    return spec


def load_scene(path: str | Path) -> SceneSpec:
    """Load and validate a scene YAML file."""
    p = Path(path)
    try:
        return scene_from_dict(load_yaml(p), base_dir=p.resolve().parent)
    except ConfigError as err:
        raise type(err)(f"{p}: {err}") from None


def default_scene(seed: int = 0, hand: str = "three_finger", n_objects: int = 3) -> SceneSpec:
    """The demo's scene: ``n_objects`` random pickable library objects and a bin."""
    return SceneSpec(
        random_objects=RandomObjects(count=(n_objects, n_objects)),
        robot=RobotSpec(hand=hand),
        seed=seed,
    )



DESKTOP_BELT_DISTANCE = 0.2  # [m] the desktop arm's base axis from the belt's middle (its reach: 32 cm)


def benchmark_cell(hand: str = "parallel", seed: int = 0, arm: str = "panda") -> SceneSpec:
    """Seed 003's benchmarking cell (``scenes/benchmark_cell.yaml``): the conveyor through a
    table stretched along it, its vision enclosure, no bin, no objects yet. ``arm``: the
    Panda beside the belt's near end, or the desktop arm on the table beside the belt
    (``DESKTOP_BELT_DISTANCE`` from its middle)."""
    belt = ConveyorSpec()
    robot = RobotSpec(hand=hand)
    if arm == "desktop":
        robot = RobotSpec(arm="desktop", hand=hand, base_pose=(belt.x - DESKTOP_BELT_DISTANCE, belt.robot_y, 0.0))
    elif arm != "panda":
        raise UnknownNameError(f"arm: unknown arm {arm!r} for the cell; known arms are panda, desktop")
    return SceneSpec(table=TableSpec(size=(0.61, 1.6), center=(0.45, 0.35)), bin=None, conveyor=belt,
                     robot=robot, seed=seed)
