"""Seed 003's benchmarking cell (§3): a conveyor through the table, a vision enclosure over
it, a through-beam sensor at the enclosure's entrance and four load cells under the belt.

Layout (world frame): the belt runs along y at ``x``, its top flush with the table top, the
table split on either side of it so that an object on the belt touches the belt alone.
Objects are dropped on its far end (+y), between two guard rails, and travel toward the
robot (-y): through the beam at the enclosure's entrance, to the vision centre
(``vision_y``) where the enclosure's top camera images them, and on to the robot's grasp
spot (``robot_y``), a fixed ``transfer`` away (seed 003 Fig. 8b). The enclosure is
460 x 430 x 420 mm, matt white inside, lit from the top; its two end walls leave an
``opening`` over the belt. The beam is a short light curtain: beams across the belt at
``beam_heights`` over it (seed 003 has one; a single low beam misses the part of an
object that rests on another part, a brush's raised handle, and misplaces it by the
handle's length).

``add_conveyor`` writes it into an ``MjSpec``; ``sim.conveyor`` drives it.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from autograsp.config import positive
from autograsp.errors import ConfigError

BELT_BODY = "conveyor"
BELT_JOINT = "conveyor_belt"
BELT_GEOM = "conveyor_belt"
ENCLOSURE_WALL = 0.01  # [m] panel thickness
RAIL = (0.01, 0.03)  # [m] guard rail thickness, height
WHITE = (0.76, 0.76, 0.75, 1.0)  # matt white (under the enclosure light, not saturated)


@dataclass(frozen=True)
class ConveyorSpec:
    """The cell's conveyor (seed 003: 1600 x 210 x 60 mm, a stepper of 0.096 mm a step).

    Attributes:
        x: the belt's centre line [m] (the belt runs along y).
        y_range: (start, end) of the belt along y [m]; objects are dropped near the end.
        width: belt width [m].
        vision_y: y of the vision enclosure's centre and of its top camera [m].
        robot_y: y of the robot's grasp spot on the belt [m].
        enclosure: (length along the belt, width, height) of the vision enclosure [m].
        opening: height of the passage through the enclosure's end walls [m].
        beam_heights: the through-beams' heights over the belt [m].
        rail_gap: the free width between the two guard rails of the drop zone [m].
        step: belt travel per motor step [m]; speed [m/s] and accel [m/s^2] of its moves.
        friction: the belt's sliding friction; rolling_friction its rolling resistance [m]
            (a rubber belt's: a ball or a lying can rides with the belt instead of rolling
            back on it as it starts, up to accel r / g of this).
        camera_height: the top camera over the belt [m]; camera_fovy [deg].
        load_cell_noise: std of one load cell's reading [g] (seed 003 Table 6: the four
            together within +-0.1 g).
    """

    x: float = 0.5
    y_range: tuple[float, float] = (-0.45, 1.15)
    width: float = 0.21
    vision_y: float = 0.55
    robot_y: float = 0.0
    enclosure: tuple[float, float, float] = (0.46, 0.43, 0.42)
    opening: float = 0.28
    beam_heights: tuple[float, ...] = (0.002, 0.008, 0.02, 0.04)
    rail_gap: float = 0.19
    step: float = 0.096e-3
    speed: float = 0.25
    accel: float = 0.4
    friction: float = 1.0
    rolling_friction: float = 0.003
    camera_height: float = 0.40
    camera_fovy: float = 50.0
    load_cell_noise: float = 0.05

    def __post_init__(self) -> None:
        lo, hi = self.y_range
        if not (np.isfinite(lo) and np.isfinite(hi) and hi - lo > 0.5):
            raise ConfigError(f"conveyor.y_range: got {self.y_range!r}; expected (start, end) at least 0.5 m apart")
        if not self.beam_heights or not all(0 < h < self.opening for h in self.beam_heights):
            raise ConfigError(f"conveyor.beam_heights: got {self.beam_heights!r}; expected heights between 0 and the opening")
        for name in ("width", "opening", "rail_gap", "step", "speed", "accel", "friction",
                     "camera_height", "camera_fovy"):
            positive(f"conveyor.{name}", getattr(self, name), "")
        if not all(v > 0 for v in self.enclosure):
            raise ConfigError(f"conveyor.enclosure: got {self.enclosure!r}; expected three extents > 0 m")
        if self.rail_gap > self.width:
            raise ConfigError(f"conveyor.rail_gap: got {self.rail_gap}; must be at most the belt's width {self.width}")
        half = self.enclosure[0] / 2
        if not (lo < self.robot_y < self.vision_y - half and self.vision_y + half < hi - 0.1):
            raise ConfigError("conveyor: expected y_range start < robot_y < the enclosure < 10 cm before the belt's end "
                              f"(robot_y {self.robot_y}, vision_y {self.vision_y} +- {half}, y_range {self.y_range})")
        if self.load_cell_noise < 0:
            raise ConfigError(f"conveyor.load_cell_noise: got {self.load_cell_noise!r}; expected >= 0 g")

    @property
    def transfer(self) -> float:
        """The belt travel from the vision centre to the robot's grasp spot [m]."""
        return self.vision_y - self.robot_y

    @property
    def beam_y(self) -> float:
        """Where the beam crosses the belt: the enclosure's entrance (its +y end wall)."""
        return self.vision_y + self.enclosure[0] / 2

    @property
    def load_cells(self) -> np.ndarray:
        """(4, 2) x, y of the load cells under the belt's corners: RF, RR, LF, LR (seed 003's
        names: right = +x, front = +y)."""
        hw, (lo, hi) = self.width / 2, self.y_range
        return np.array([[self.x + hw, hi], [self.x + hw, lo], [self.x - hw, hi], [self.x - hw, lo]])

    def drop_zone(self) -> tuple[float, float]:
        """y range [m] of where objects are dropped: past the beam, before the belt's end."""
        return self.beam_y + 0.01, self.y_range[1] - 0.02


def table_pieces(center: tuple[float, float], size: tuple[float, float], c: ConveyorSpec) -> list[tuple]:
    """The table top cut along the belt: (centre x, y, half x, half y) of the pieces beside it,
    in the table body's frame."""
    x0, x1 = center[0] - size[0] / 2, center[0] + size[0] / 2
    b0, b1 = c.x - c.width / 2, c.x + c.width / 2
    if not (x0 < b0 and b1 < x1):
        raise ConfigError(f"conveyor: the belt (x {b0:.3f}..{b1:.3f} m) must lie inside the table (x {x0:.3f}..{x1:.3f} m)")
    return [((lo + hi) / 2 - center[0], 0.0, (hi - lo) / 2, size[1] / 2) for lo, hi in ((x0, b0), (b1, x1))]


def add_conveyor(spec: mujoco.MjSpec, c: ConveyorSpec, top: float, contype: int, conaffinity: int) -> None:
    """The belt (a body on a slide joint along y, driven by ``sim.conveyor``), its frame, the
    guard rails, the enclosure with its light, and the beam's emitter and receiver sites."""
    G = mujoco.mjtGeom
    wb = spec.worldbody
    lo, hi = c.y_range
    L, thick = hi - lo, 0.06
    belt = wb.add_body(name=BELT_BODY, pos=[c.x, (lo + hi) / 2, top])
    # Never asleep: what lies on it stays awake too, so that its weight is in the contact
    # forces the load cells read, and the belt's start carries it at once.
    belt.sleep = mujoco.mjtSleepPolicy.mjSLEEP_NEVER
    # A slide whose speed sim.conveyor sets after every physics step (0 when stopped: the
    # stepper's holding torque); 100 kg, so that nothing on it moves it within a step.
    belt.add_joint(name=BELT_JOINT, type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 1, 0], armature=100.0, damping=0.0)
    belt.add_geom(name=BELT_GEOM, type=G.mjGEOM_BOX, size=[c.width / 2, L / 2, 0.004], pos=[0, 0, -0.004],
                  rgba=list(WHITE), friction=[c.friction, 0.005, c.rolling_friction], condim=6,
                  contype=contype, conaffinity=conaffinity)
    frame = wb.add_body(name="conveyor_frame", pos=[c.x, (lo + hi) / 2, top])
    frame.add_geom(name="conveyor_bed", type=G.mjGEOM_BOX, size=[c.width / 2 + 0.01, L / 2 + 0.03, thick / 2],
                   pos=[0, 0, -0.008 - thick / 2], rgba=[0.6, 0.62, 0.65, 1], contype=0, conaffinity=0)
    rt, rh = RAIL
    y0, y1 = c.beam_y + 0.01, hi
    for side in (-1, 1):
        frame.add_geom(name=f"conveyor_rail{'+' if side > 0 else '-'}", type=G.mjGEOM_BOX,
                       size=[rt / 2, (y1 - y0) / 2, rh / 2], pos=[side * (c.rail_gap + rt) / 2, (y0 + y1) / 2 - (lo + hi) / 2, rh / 2],
                       rgba=[0.85, 0.85, 0.8, 1], friction=[0.3, 0.005, 0.0001], contype=contype, conaffinity=conaffinity)
    el, ew, eh = c.enclosure
    t = ENCLOSURE_WALL
    box = wb.add_body(name="enclosure", pos=[c.x, c.vision_y, top])

    def panel(name, half, pos):
        box.add_geom(name=f"enclosure_{name}", type=G.mjGEOM_BOX, size=list(half), pos=list(pos), rgba=list(WHITE),
                     contype=contype, conaffinity=conaffinity)

    for side in (-1, 1):
        panel(f"side{side:+d}", (t / 2, el / 2, eh / 2), (side * (ew - t) / 2, 0, eh / 2))
    panel("lid", (ew / 2, el / 2, t / 2), (0, 0, eh + t / 2))
    jamb = (ew / 2 - t) - (c.width / 2 + 0.01)
    for end in (-1, 1):
        y = end * (el - t) / 2
        panel(f"lintel{end:+d}", (ew / 2 - t, t / 2, (eh - c.opening) / 2), (0, y, c.opening + (eh - c.opening) / 2))
        for side in (-1, 1):
            panel(f"jamb{end:+d}{side:+d}", (jamb / 2, t / 2, c.opening / 2),
                  (side * (c.width / 2 + 0.01 + jamb / 2), y, c.opening / 2))
    box.add_light(name="enclosure_light", pos=[0, 0, eh - 0.02], dir=[0, 0, -1], diffuse=[0.2, 0.2, 0.2],
                  specular=[0, 0, 0], castshadow=False, type=mujoco.mjtLightType.mjLIGHT_SPOT, cutoff=80)
    for k, h in enumerate(c.beam_heights):
        for name, x in (("beam_emitter", c.x - c.width / 2 - 0.005), ("beam_receiver", c.x + c.width / 2 + 0.005)):
            wb.add_site(name=f"{name}{k}", pos=[x, c.beam_y, top + h], size=[0.003, 0, 0], rgba=[1, 0.2, 0.1, 1])


def vision_cameras(c: ConveyorSpec, top: float) -> list:
    """The enclosure's cameras: ``vision`` (top-down, its image x along the belt) and
    ``vision_side`` (level with the belt, across it); and ``cell``, the whole cell seen
    from the front (trial videos)."""
    from autograsp.world.scene import CameraSpec

    z = top + c.camera_height
    return [CameraSpec(name="vision", mount="fixed", width=640, height=480, fovy=c.camera_fovy,
                       pos=(c.x, c.vision_y, z), lookat=(c.x - 1e-4, c.vision_y, top)),
            CameraSpec(name="vision_side", mount="fixed", width=640, height=480, fovy=40.0,
                       pos=(c.x - c.enclosure[1] / 2 + 0.02, c.vision_y, top + 0.06),
                       lookat=(c.x, c.vision_y, top + 0.03)),
            CameraSpec(name="cell", mount="fixed", width=640, height=480, fovy=55.0,
                       pos=(c.x + 1.25, c.robot_y - 0.45, top + 0.85),
                       lookat=(c.x - 0.05, (c.y_range[0] + c.y_range[1]) / 2 + 0.1, top))]
