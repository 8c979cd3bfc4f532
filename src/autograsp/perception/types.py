"""The values of scene parsing: what to look for (``SceneDescription``, loadable from YAML
like seed 002's Listing 1, with its ``ShapeSpec``s), and what was found (``Plane``,
``ObjectEstimate``, ``ParseResult``)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from autograsp.config import from_dict
from autograsp.errors import ConfigError
from autograsp.spatial import Pose

SHAPES = ("sphere", "cylinder", "box")


@dataclass(frozen=True)
class ShapeSpec:
    """A shape the parser may fit, with its constraints [m]: ``max_diameter`` bounds the
    bounding-sphere diameter, ``min_extent``/``max_extent`` every dimension."""

    kind: str
    max_diameter: float = 0.4
    min_extent: float = 0.01
    max_extent: float = 0.35
    max_rms: float = 0.004  # largest RMS point-to-surface distance of an accepted fit

    def __post_init__(self) -> None:
        if self.kind not in SHAPES:
            raise ConfigError(f"shapes.kind: got {self.kind!r}; allowed: {', '.join(SHAPES)}")
        if not (0 < self.min_extent < self.max_extent):
            raise ConfigError(f"shapes.{self.kind}: min_extent {self.min_extent} must be > 0 and below "
                              f"max_extent {self.max_extent}")
        if not (self.max_diameter > self.min_extent and self.max_rms > 0):
            raise ConfigError(f"shapes.{self.kind}: max_diameter must exceed min_extent and max_rms be > 0")


@dataclass(frozen=True)
class SceneDescription:
    """What to look for (seed 002 Listing 1).

    Attributes:
        volume_lo, volume_hi: working volume in the world [m]; points outside are ignored.
        plane_distance: RANSAC inlier distance [m]; plane_up: expected plane normal.
        min_height, max_height: the tabletop volume above the plane [m].
        cluster_distance: pre-cluster distance [m]; min_points: smallest cluster.
        voxel: clusters are averaged over voxels of this size before fitting [m] (depth
            noise drops by the square root of the points per voxel).
        plane_samples: points the plane RANSAC draws from.
        shapes: the shapes to fit, in order of preference for ties.
    """

    volume_lo: tuple[float, float, float] = (0.0, -0.9, 0.3)
    volume_hi: tuple[float, float, float] = (1.3, 0.9, 1.7)
    plane_distance: float = 0.006
    plane_up: tuple[float, float, float] = (0.0, 0.0, 1.0)
    plane_max_tilt_deg: float = 20.0
    min_height: float = 0.008
    max_height: float = 0.45
    cluster_distance: float = 0.01
    min_points: int = 20
    voxel: float = 0.005
    plane_samples: int = 4000
    wall_min_points: int = 1500
    wall_min_span: float = 0.25
    flat_slope: float = 0.6  # height-map slope [m/m] under which a cell is part of a top
    min_top_cells: int = 4  # smallest top (in voxel cells) that seeds an object
    noise_points: int = 3  # clusters with fewer points are depth noise, dropped
    noise_height: float = 0.015  # and too-small clusters lower than this [m]
    # A box or a cylinder is as thin as what stands above min_height (a 1 cm brick is
    # seen by its top alone); a sphere that small is noise.
    shapes: list[ShapeSpec] = field(default_factory=lambda: [ShapeSpec("sphere"), ShapeSpec("cylinder", min_extent=0.008),
                                                             ShapeSpec("box", min_extent=0.008)])

    def __post_init__(self) -> None:
        if not (len(self.volume_lo) == len(self.volume_hi) == 3
                and np.all(np.isfinite(self.volume_lo)) and np.all(np.isfinite(self.volume_hi))):
            raise ConfigError(f"volume: volume_lo {self.volume_lo} and volume_hi {self.volume_hi} must be 3 finite "
                              "numbers each [m]")
        if any(h <= lo for lo, h in zip(self.volume_lo, self.volume_hi)):
            raise ConfigError(f"volume: volume_lo {self.volume_lo} must be below volume_hi {self.volume_hi} on every axis")
        if not (0 < self.min_height < self.max_height):
            raise ConfigError(f"min_height {self.min_height} must be > 0 and below max_height {self.max_height}")
        for name in ("plane_distance", "cluster_distance", "voxel"):
            if not getattr(self, name) > 0:
                raise ConfigError(f"{name}: got {getattr(self, name)!r}; expected > 0 m")
        if self.min_points < 4:
            raise ConfigError(f"min_points: got {self.min_points}; a shape needs at least 4 points")
        if not 1 <= self.noise_points <= self.min_points:
            raise ConfigError(f"noise_points: got {self.noise_points}; expected 1 to min_points ({self.min_points})")
        if not self.shapes:
            raise ConfigError("shapes: empty; list at least one of sphere, cylinder, box")


def load_description(data: dict | None) -> SceneDescription:
    return from_dict(SceneDescription, data or {})


@dataclass(frozen=True)
class Plane:
    normal: np.ndarray  # unit, pointing up
    offset: float  # normal . x + offset = 0 on the plane
    inliers: int
    hull: np.ndarray  # (K, 2) contour in plane coordinates

    def height(self, p: np.ndarray) -> np.ndarray:
        return p @ self.normal + self.offset


@dataclass
class ObjectEstimate:
    """One object found in the view.

    Attributes:
        shape: "sphere", "cylinder", "box", or "unknown" (no primitive fits: an obstacle).
        params: radius / radius, height / size (x, y, z), in metres.
        pose: ``X_WO`` at the shape's centre (z along the plane normal; x along a box's
            first side).
        extents: full extents along the pose axes [m].
        points: the cluster's points (world) [m]; pixels: their flat indices in the image.
        fit_rms: RMS distance of the points to the fitted surface [m].
        group: the connected cluster the estimate was cut from (parts of one cluster touch:
            two objects side by side, or one object seen as parts, a hammer's head and
            handle); -1 when unknown.
        source: what found it: the segmentation, or the low-object pass (``perception.low``:
            objects thinner than ``min_height``, found on the averaged height map).
    """

    shape: str
    params: dict
    pose: Pose
    extents: np.ndarray
    points: np.ndarray
    pixels: np.ndarray
    fit_rms: float
    fits: dict = field(default_factory=dict)  # every tried shape's RMS
    group: int = -1
    source: str = "segment"  # "segment" (above min_height), "low" or "merged" (``perception.low``)


@dataclass
class ParseResult:
    plane: Plane | None
    objects: list[ObjectEstimate]
    obstacles: np.ndarray  # points above the plane no shape explains [m]
    reason: str = ""  # why nothing was found, if so
    timings_ms: dict = field(default_factory=dict)
    rejected: list[str] = field(default_factory=list)  # clusters too small to fit, and why
    views: list = field(default_factory=list)  # the ``clouds.View``s parsed, with their pixel offsets
    # Points as high over the plane as objects are, up to ``BEYOND`` outside its seen
    # contour [m]: an object's part over the table's edge (``skills.slide_to_edge``).
    beyond: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))

    @property
    def table_z(self) -> float:
        """Height of the table plane under the origin of x, y [m] (the plane is level to
        within its tilt)."""
        if self.plane is None:
            raise ConfigError(f"table_z: no table plane was found ({self.reason or 'no reason given'})")
        return -self.plane.offset / float(self.plane.normal[2])

    def in_footprint(self, index: int, P: np.ndarray, margin: float = 0.015) -> np.ndarray:
        """Which points ``P`` lie over object ``index``'s footprint (``margin`` wider)."""
        o = self.objects[index]
        local = (np.atleast_2d(P) - o.pose.pos) @ o.pose.rotation
        return np.all(np.abs(local[:, :2]) <= np.asarray(o.extents[:2]) / 2 + margin, axis=1)

    def own_parts(self, index: int) -> list[int]:
        """The other estimates centred over object ``index``'s footprint: second fits of
        parts of it (a bottle's neck over its body)."""
        return [i for i, e in enumerate(self.objects) if i != index and self.in_footprint(index, e.pose.pos)[0]]

    def crown(self, index: int) -> float:
        """The height of the highest point that is object ``index``'s own [m]: its top, its
        parts', and the unexplained points over its footprint (a neck, a handle, a rim
        that no primitive explains). A hand from above keeps its palm over it."""
        o = self.objects[index]
        top = float(o.pose.pos[2] + o.extents[2] / 2)
        for i in self.own_parts(index):
            e = self.objects[i]
            top = max(top, float(e.pose.pos[2] + e.extents[2] / 2))
        if len(self.obstacles):
            over = self.obstacles[self.in_footprint(index, self.obstacles)]
            if len(over):
                top = max(top, float(np.max(over[:, 2])))
        return top

    def mask(self, index: int, shape: tuple[int, int] | None = None, view: int = 0) -> np.ndarray:
        """(H, W) mask of object ``index`` in the ``view``-th image (``shape`` is needed
        only for results of ``parse`` called on raw points, which have no views)."""
        pixels = self.objects[index].pixels
        if self.views:
            return self.views[view].mask(pixels)
        if shape is None:
            raise ConfigError("mask: this result has no views; pass the image shape (H, W)")
        m = np.zeros(shape[0] * shape[1], dtype=bool)
        m[pixels[pixels < m.size]] = True
        return m.reshape(shape)
