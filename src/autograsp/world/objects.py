"""Graspable objects: the ``ObjectSpec`` value and the procedural object library.

Every object is a rigid body made of MuJoCo primitives (or convex mesh parts for a user's
mesh). Its frame O sits at the centre of its bounding box in the resting orientation, so
that placing it on a table only needs the half height ``rest_half_height``.

Sizes are full extents in metres unless a kind says otherwise (see ``SIZE_DOC``).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from autograsp.errors import ConfigError, UnknownNameError
from autograsp.spatial import quat_from_axis_angle, quat_to_mat


class ObjectKind(enum.Enum):
    BOX = "box"
    CYLINDER = "cylinder"
    SPHERE = "sphere"
    CAPSULE = "capsule"
    PLATE = "plate"
    FLAT_BRICK = "flat_brick"
    MUG = "mug"
    TAPE_ROLL = "tape_roll"
    HAMMER = "hammer"
    SCREWDRIVER = "screwdriver"
    BOOK = "book"
    BOTTLE = "bottle"
    MESH = "mesh"


SIZE_DOC = {
    ObjectKind.BOX: "[x, y, z] full extents",
    ObjectKind.CYLINDER: "[radius, height]",
    ObjectKind.SPHERE: "[radius]",
    ObjectKind.CAPSULE: "[radius, total_length]",
    ObjectKind.PLATE: "[radius, thickness]",
    ObjectKind.FLAT_BRICK: "[x, y, z] full extents (z is the thin side)",
    ObjectKind.MUG: "[radius, height]",
    ObjectKind.TAPE_ROLL: "[outer_radius, inner_radius, height]",
    ObjectKind.HAMMER: "[length, handle_radius]",
    ObjectKind.SCREWDRIVER: "[length, handle_radius]",
    ObjectKind.BOOK: "[x, y, z] full extents (z is the thickness)",
    ObjectKind.BOTTLE: "[radius, height]",
    ObjectKind.MESH: "[] (size comes from the mesh file and 'scale')",
}
_SIZE_LEN = {
    ObjectKind.BOX: 3, ObjectKind.CYLINDER: 2, ObjectKind.SPHERE: 1, ObjectKind.CAPSULE: 2,
    ObjectKind.PLATE: 2, ObjectKind.FLAT_BRICK: 3, ObjectKind.MUG: 2, ObjectKind.TAPE_ROLL: 3,
    ObjectKind.HAMMER: 2, ObjectKind.SCREWDRIVER: 2, ObjectKind.BOOK: 3, ObjectKind.BOTTLE: 2,
    ObjectKind.MESH: 0,
}


@dataclass(frozen=True)
class Preset:
    """A named library object: a kind, a nominal size, a density [kg/m^3], a colour."""

    kind: ObjectKind
    size: tuple[float, ...]
    density: float
    rgba: tuple[float, float, float, float]
    lying: bool = False


PRESETS: dict[str, Preset] = {
    "box": Preset(ObjectKind.BOX, (0.05, 0.05, 0.05), 400.0, (0.85, 0.35, 0.2, 1)),
    "cracker_box": Preset(ObjectKind.BOX, (0.06, 0.16, 0.21), 180.0, (0.8, 0.15, 0.1, 1)),
    "cylinder": Preset(ObjectKind.CYLINDER, (0.03, 0.10), 400.0, (0.2, 0.5, 0.85, 1)),
    "can": Preset(ObjectKind.CYLINDER, (0.033, 0.12), 800.0, (0.75, 0.75, 0.8, 1)),
    "bottle": Preset(ObjectKind.BOTTLE, (0.032, 0.2), 300.0, (0.3, 0.75, 0.4, 1)),
    "sphere": Preset(ObjectKind.SPHERE, (0.035,), 300.0, (0.9, 0.8, 0.2, 1)),
    "ball": Preset(ObjectKind.SPHERE, (0.03,), 150.0, (0.9, 0.2, 0.25, 1)),
    "plum": Preset(ObjectKind.SPHERE, (0.025,), 900.0, (0.45, 0.1, 0.4, 1)),
    "orange": Preset(ObjectKind.SPHERE, (0.038,), 800.0, (1.0, 0.55, 0.05, 1)),
    "capsule": Preset(ObjectKind.CAPSULE, (0.02, 0.14), 400.0, (0.6, 0.4, 0.8, 1), lying=True),
    "banana": Preset(ObjectKind.CAPSULE, (0.018, 0.18), 600.0, (0.95, 0.85, 0.2, 1), lying=True),
    "plate": Preset(ObjectKind.PLATE, (0.11, 0.015), 1200.0, (0.95, 0.95, 0.92, 1)),
    "flat_brick": Preset(ObjectKind.FLAT_BRICK, (0.032, 0.016, 0.0115), 700.0, (0.1, 0.4, 0.9, 1)),
    "lego_brick": Preset(ObjectKind.FLAT_BRICK, (0.032, 0.016, 0.0115), 700.0, (0.9, 0.1, 0.1, 1)),
    "coin": Preset(ObjectKind.PLATE, (0.012, 0.002), 8000.0, (0.8, 0.65, 0.2, 1)),
    "mug": Preset(ObjectKind.MUG, (0.04, 0.095), 700.0, (0.95, 0.95, 0.95, 1)),
    "tape_roll": Preset(ObjectKind.TAPE_ROLL, (0.05, 0.035, 0.05), 900.0, (0.7, 0.6, 0.45, 1)),
    "hammer": Preset(ObjectKind.HAMMER, (0.3, 0.015), 700.0, (0.55, 0.35, 0.2, 1)),
    "screwdriver": Preset(ObjectKind.SCREWDRIVER, (0.2, 0.012), 700.0, (0.9, 0.75, 0.1, 1)),
    "book": Preset(ObjectKind.BOOK, (0.15, 0.22, 0.03), 600.0, (0.2, 0.3, 0.6, 1)),
}


@dataclass(frozen=True)
class PlacementHint:
    """Where a randomly placed object should go: anywhere, against a wall, at an edge, or
    dropped on the conveyor's far end between its guard rails (``belt``)."""

    near: str = "none"
    x: float | None = None
    y: float | None = None
    yaw: float | None = None

    def __post_init__(self) -> None:
        if self.near not in ("none", "wall", "edge", "belt"):
            raise ConfigError(f"near: got {self.near!r}; expected one of 'none', 'wall', 'edge', 'belt'")


REST_MODES = ("file", "stable")
ROLLING_FRICTION = 0.0002  # [m] (``ObjectSpec.rolling_friction``)


@dataclass(frozen=True)
class ObjectSpec:
    """A graspable object.

    Attributes:
        kind: a library preset name (``PRESETS``) or a base kind (``ObjectKind``).
        size: kind-specific dimensions [m] (``SIZE_DOC``); empty means the preset's.
        mass: total mass [kg]; if unset, ``density`` [kg/m^3] (or the preset's) decides.
        friction: sliding friction coefficient against the table and the hand.
        rolling_friction: rolling resistance [m]: the lever of the normal force that
            resists rolling (MuJoCo's third friction coefficient; the resistance is this
            over the radius: 0.0002 m is 0.007 for a 3 cm ball, a hard ball on wood). Without
            it a ball, a capsule or a cylinder on its side nudged at 5 cm/s rolls on at
            that speed until it leaves the table.
        rgba: colour; unset means the preset's.
        name: body name in the scene; unset means ``kind`` with an index.
        mesh_file: for kind ``mesh``: an OBJ or STL file.
        scale: uniform scale applied to a mesh [-]; unset means metres, unless the
            mesh's size says millimetres or centimetres (a note says so).
        lying: rest a cylinder, bottle or capsule on its side.
        place: placement hint (fixed x, y, yaw [m, rad], or near a wall or an edge).
        category: a label for benchmarks (household, tools, components, ...).
        rest: a mesh's resting pose: ``file`` (as the file has it, z up) or ``stable``
            (one of its stable poses on a plane, drawn with the scene's seed); unset
            means ``file`` in a scene, ``stable`` in ``bench pick``'s trials.
    """

    kind: str
    size: tuple[float, ...] = ()
    mass: float | None = None
    density: float | None = None
    friction: float = 0.8
    rolling_friction: float = ROLLING_FRICTION
    rgba: tuple[float, float, float, float] | None = None
    name: str | None = None
    mesh_file: str | None = None
    scale: float | None = None
    lying: bool | None = None
    place: PlacementHint = field(default_factory=PlacementHint)
    category: str | None = None
    rest: str | None = None

    def __post_init__(self) -> None:
        kinds = sorted(PRESETS) + ["mesh"]
        if self.kind not in PRESETS and self.kind != "mesh":
            raise UnknownNameError(
                f"kind: unknown object kind {self.kind!r}; known kinds are {', '.join(kinds)}"
            )
        base = self.base_kind
        if self.size:
            if len(self.size) != _SIZE_LEN[base]:
                raise ConfigError(
                    f"size: got {list(self.size)} for kind {self.kind!r}; expected "
                    f"{SIZE_DOC[base]}"
                )
            if any(not np.isfinite(s) or s <= 0 for s in self.size):
                raise ConfigError(f"size: got {list(self.size)}; every size must be > 0 m")
        if base is ObjectKind.TAPE_ROLL and self.size and self.size[1] >= self.size[0]:
            raise ConfigError(
                f"size: got {list(self.size)}; a tape roll needs inner_radius < outer_radius"
            )
        if self.mass is not None and not self.mass > 0:
            raise ConfigError(f"mass: got {self.mass!r}; expected a mass > 0 kg")
        if self.density is not None and not self.density > 0:
            raise ConfigError(f"density: got {self.density!r}; expected a density > 0 kg/m^3")
        if not self.friction > 0:
            raise ConfigError(f"friction: got {self.friction!r}; expected a coefficient > 0")
        if not 0 <= self.rolling_friction < 0.01:
            raise ConfigError(f"rolling_friction: got {self.rolling_friction!r}; expected a lever in [0, 0.01) m")
        if self.scale is not None and not self.scale > 0:
            raise ConfigError(f"scale: got {self.scale!r}; expected a scale > 0")
        if self.rest is not None and self.rest not in REST_MODES:
            raise ConfigError(f"rest: got {self.rest!r}; expected one of {', '.join(REST_MODES)}")
        if self.rest == "stable" and base is not ObjectKind.MESH:
            raise ConfigError("rest: 'stable' is for kind 'mesh' (library objects rest as their kind says)")
        if base is ObjectKind.MESH and not self.mesh_file:
            raise ConfigError("mesh_file: kind 'mesh' needs mesh_file (an OBJ or STL file)")
        if self.rgba is not None and any(not 0 <= c <= 1 for c in self.rgba):
            raise ConfigError(f"rgba: got {list(self.rgba)}; each component must be in [0, 1]")

    @property
    def base_kind(self) -> ObjectKind:
        return ObjectKind.MESH if self.kind == "mesh" else PRESETS[self.kind].kind

    def resolved(self) -> ObjectSpec:
        """The same object with every preset default filled in."""
        if self.kind == "mesh":
            return self
        p = PRESETS[self.kind]
        return replace(
            self,
            size=self.size or p.size,
            density=self.density if self.density is not None else p.density,
            rgba=self.rgba or p.rgba,
            lying=p.lying if self.lying is None else self.lying,
        )


@dataclass(frozen=True)
class GeomPart:
    """One collision primitive of an object, in the object frame O."""

    type: str  # "box" | "sphere" | "capsule" | "cylinder" | "mesh"
    size: tuple[float, ...]  # MuJoCo size (half extents, radius, half length)
    pos: tuple[float, float, float] = (0.0, 0.0, 0.0)
    quat: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    mesh: str | None = None  # mesh asset name for type "mesh"
    vertices: np.ndarray | None = None  # (V, 3) for a mesh part, object frame [m]


def _rot(axis: tuple[float, float, float], angle: float) -> tuple[float, float, float, float]:
    return tuple(quat_from_axis_angle(np.array(axis), angle))  # type: ignore[return-value]


_LIE = _rot((1, 0, 0), np.pi / 2)  # z axis onto -y: lying along y


def primitive_parts(spec: ObjectSpec) -> list[GeomPart]:
    """Collision primitives of a resolved library object, in its resting orientation."""
    s = spec.size
    k = spec.base_kind
    if k in (ObjectKind.BOX, ObjectKind.FLAT_BRICK, ObjectKind.BOOK):
        return [GeomPart("box", (s[0] / 2, s[1] / 2, s[2] / 2))]
    if k in (ObjectKind.CYLINDER, ObjectKind.PLATE):
        return [GeomPart("cylinder", (s[0], s[1] / 2), quat=_LIE if spec.lying else (1, 0, 0, 0))]
    if k is ObjectKind.SPHERE:
        return [GeomPart("sphere", (s[0],))]
    if k is ObjectKind.CAPSULE:
        r, length = s
        half = max(length / 2 - r, 1e-4)
        return [GeomPart("capsule", (r, half), quat=_LIE if spec.lying else (1, 0, 0, 0))]
    if k is ObjectKind.BOTTLE:
        r, h = s
        body_h, neck_h = 0.72 * h, 0.28 * h
        parts = [
            GeomPart("cylinder", (r, body_h / 2), pos=(0, 0, -h / 2 + body_h / 2)),
            GeomPart("cylinder", (0.4 * r, neck_h / 2), pos=(0, 0, h / 2 - neck_h / 2)),
        ]
        if spec.lying:
            R = quat_to_mat(np.array(_LIE))
            parts = [
                GeomPart(p.type, p.size, tuple(R @ np.array(p.pos)), _LIE) for p in parts
            ]
        return parts
    if k is ObjectKind.MUG:
        r, h = s
        hr = 0.008  # handle bar radius
        parts = [GeomPart("cylinder", (r, h / 2))]
        x0, x1 = r - 0.004, r + 0.028
        parts += [
            GeomPart("capsule", (hr, (x1 - x0) / 2), pos=((x0 + x1) / 2, 0, 0.3 * h),
                     quat=_rot((0, 1, 0), np.pi / 2)),
            GeomPart("capsule", (hr, (x1 - x0) / 2), pos=((x0 + x1) / 2, 0, -0.25 * h),
                     quat=_rot((0, 1, 0), np.pi / 2)),
            GeomPart("capsule", (hr, 0.275 * h), pos=(x1, 0, 0.025 * h)),
        ]
        return parts
    if k is ObjectKind.TAPE_ROLL:
        r_out, r_in, h = s
        n = 16
        rm, t = (r_out + r_in) / 2, (r_out - r_in) / 2
        half_w = rm * np.tan(np.pi / n) + 1e-4
        parts = []
        for i in range(n):
            a = 2 * np.pi * i / n
            parts.append(GeomPart("box", (t, half_w, h / 2), pos=(rm * np.cos(a), rm * np.sin(a), 0),
                                  quat=_rot((0, 0, 1), a)))
        return parts
    if k in (ObjectKind.HAMMER, ObjectKind.SCREWDRIVER):
        length, hr = s
        # Lying along x; the handle and the head rest on the table together.
        if k is ObjectKind.HAMMER:
            head_len, head_w = 0.35 * length, 2.2 * hr
            handle_half = (length - head_w) / 2
            z_handle = -head_w / 2 + hr
            return [
                GeomPart("capsule", (hr, handle_half - hr), pos=(-head_w / 2, 0, z_handle),
                         quat=_rot((0, 1, 0), np.pi / 2)),
                GeomPart("box", (head_w / 2, head_len / 2, head_w / 2), pos=(length / 2 - head_w / 2, 0, 0)),
            ]
        shaft_r = 0.35 * hr
        handle_len = 0.45 * length
        shaft_len = length - handle_len
        return [
            GeomPart("capsule", (hr, handle_len / 2 - hr), pos=(-length / 2 + handle_len / 2, 0, 0),
                     quat=_rot((0, 1, 0), np.pi / 2)),
            GeomPart("capsule", (shaft_r, shaft_len / 2 - shaft_r),
                     pos=(length / 2 - shaft_len / 2, 0, -hr + shaft_r), quat=_rot((0, 1, 0), np.pi / 2)),
        ]
    raise UnknownNameError(f"kind: no primitive geometry for {k.value!r}")


def part_volume(p: GeomPart) -> float:
    """Volume of a primitive [m^3] (meshes carry their own)."""
    if p.type == "box":
        return 8 * p.size[0] * p.size[1] * p.size[2]
    if p.type == "sphere":
        return 4 / 3 * np.pi * p.size[0] ** 3
    if p.type == "cylinder":
        return np.pi * p.size[0] ** 2 * 2 * p.size[1]
    if p.type == "capsule":
        r, h = p.size
        return np.pi * r**2 * 2 * h + 4 / 3 * np.pi * r**3
    raise ValueError(f"no analytic volume for {p.type}")


def part_aabb(p: GeomPart) -> tuple[np.ndarray, np.ndarray]:
    """Axis-aligned bounds (lo, hi) of a part in the object frame [m]."""
    R = quat_to_mat(np.array(p.quat))
    c = np.array(p.pos)
    if p.type == "mesh":
        v = p.vertices @ R.T + c
        return v.min(axis=0), v.max(axis=0)
    if p.type == "box":
        half = np.abs(R) @ np.array(p.size)
    elif p.type == "sphere":
        half = np.full(3, p.size[0])
    elif p.type == "capsule":
        half = np.abs(R[:, 2]) * p.size[1] + p.size[0]
    elif p.type == "cylinder":
        a = R[:, 2]
        half = np.abs(a) * p.size[1] + p.size[0] * np.sqrt(np.clip(1 - a**2, 0, 1))
    else:
        raise ValueError(p.type)
    return c - half, c + half


def recentre(parts: list[GeomPart]) -> list[GeomPart]:
    """Shift parts so that the origin is the centre of their bounding box."""
    lo, hi = bounds(parts)
    centre = (lo + hi) / 2
    return [replace(p, pos=tuple(np.array(p.pos) - centre)) for p in parts]


def bounds(parts: list[GeomPart]) -> tuple[np.ndarray, np.ndarray]:
    boxes = [part_aabb(p) for p in parts]
    return np.min([b[0] for b in boxes], axis=0), np.max([b[1] for b in boxes], axis=0)


@dataclass(frozen=True)
class ObjectModel:
    """A built object: its collision parts (centred), mass and footprint."""

    spec: ObjectSpec
    name: str
    parts: tuple[GeomPart, ...]
    mass: float
    collision_volume: float  # summed volume of the collision parts [m^3]; sets their density
    half_extents: np.ndarray  # bounding-box half extents in the resting pose [m]
    visual_mesh: tuple[np.ndarray, np.ndarray] | None = None  # (V, F) for meshes
    notes: tuple[str, ...] = ()  # what a mesh's import repaired or assumed
    import_s: float = 0.0  # seconds a mesh's decomposition took now (0 when cached)

    @property
    def rest_half_height(self) -> float:
        return float(self.half_extents[2])

    @property
    def footprint_radius(self) -> float:
        """Radius of the circle that holds the object's footprint at any yaw [m]."""
        return float(np.hypot(self.half_extents[0], self.half_extents[1]))


def build_object(spec: ObjectSpec, name: str, base_dir: Path | None = None,
                 rng: np.random.Generator | None = None) -> ObjectModel:
    """Resolve a spec into collision parts and a mass.

    Args:
        spec: the object's description.
        name: its unique body name in the scene.
        base_dir: folder that relative ``mesh_file`` paths are resolved against.
        rng: draws a mesh's stable resting pose (``rest: stable``).
    """
    spec = spec.resolved()
    visual = None
    notes: tuple[str, ...] = ()
    seconds = 0.0
    if spec.base_kind is ObjectKind.MESH:
        from autograsp.world.mesh import load_mesh_object

        mesh = load_mesh_object(spec, base_dir, rng)
        notes, seconds = mesh.notes, mesh.import_s
        parts = list(mesh.parts)
        volume = mesh.volume  # of the closed mesh, not of its (overlapping) convex parts
        collision_volume = float(sum(_hull_volume(p.vertices) for p in parts if p.vertices is not None))
        visual = (mesh.vertices, mesh.faces)
        density = spec.density if spec.density is not None else 500.0
    else:
        parts = recentre(primitive_parts(spec))
        volume = collision_volume = float(sum(part_volume(p) for p in parts))
        density = spec.density if spec.density is not None else 500.0  # (resolved specs carry the preset's)
    mass = spec.mass if spec.mass is not None else density * volume
    lo, hi = bounds(parts)
    return ObjectModel(spec, name, tuple(parts), float(mass), float(collision_volume), (hi - lo) / 2, visual,
                       notes, seconds)


def _hull_volume(vertices: np.ndarray) -> float:
    from scipy.spatial import ConvexHull

    return float(ConvexHull(vertices).volume)
