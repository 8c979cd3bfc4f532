"""Seeded random placement of objects on the table, without interpenetration.

Footprints are the objects' oriented bounding rectangles in their resting pose; two
footprints may not overlap (separating-axis test). Placement can put an object touching an
earlier one (clutter), against a wall, or at a free table edge. Settling and the final
at-rest check happen in the simulator (``autograsp.sim.settle.settle``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from autograsp.errors import PlacementError
from autograsp.world.objects import ObjectModel
from autograsp.world.scene import SceneSpec

CLEARANCE = 0.003  # gap between footprints placed at random [m]
TOUCH_GAP = 0.0005  # gap between footprints placed "touching" [m]
MAX_TRIES = 400


@dataclass(frozen=True)
class Placement:
    x: float
    y: float
    yaw: float
    how: str  # "random" | "fixed" | "clutter" | "wall" | "edge"


def _corners(cx: float, cy: float, yaw: float, hx: float, hy: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    R = np.array([[c, -s], [s, c]])
    local = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
    return local @ R.T + [cx, cy]


def _overlap(a: np.ndarray, b: np.ndarray, gap: float) -> bool:
    """Separating-axis test of two convex quads, inflated by ``gap``."""
    for poly in (a, b):
        for i in range(4):
            edge = poly[(i + 1) % 4] - poly[i]
            axis = np.array([-edge[1], edge[0]])
            axis /= np.linalg.norm(axis)
            pa, pb = a @ axis, b @ axis
            if pa.max() + gap <= pb.min() or pb.max() + gap <= pa.min():
                return False
    return True


def _extent(hx: float, hy: float, yaw: float) -> tuple[float, float]:
    c, s = abs(np.cos(yaw)), abs(np.sin(yaw))
    return hx * c + hy * s, hx * s + hy * c


class _Table:
    """The free rectangle of the table top and the keep-out footprints on it."""

    def __init__(self, scene: SceneSpec) -> None:
        lo, hi = scene.table.xy_bounds()
        m = scene.table.margin
        self.lo, self.hi = lo + m, hi - m
        self.walls = {w.edge: w for w in scene.walls}
        for edge, w in self.walls.items():
            axis = 0 if edge[1] == "x" else 1
            if edge[0] == "+":
                self.hi[axis] = hi[axis] - w.thickness
            else:
                self.lo[axis] = lo[axis] + w.thickness
        self.blocked: list[np.ndarray] = []
        if scene.bin is not None:
            b = scene.bin
            self.blocked.append(_corners(*b.center, 0.0, b.size[0] / 2 + 0.01, b.size[1] / 2 + 0.01))

    def inside(self, quad: np.ndarray) -> bool:
        return bool(np.all(quad >= self.lo - 1e-9) and np.all(quad <= self.hi + 1e-9))

    def free(self, quad: np.ndarray, placed: list[np.ndarray], gap: float) -> bool:
        return self.inside(quad) and not any(_overlap(quad, q, gap) for q in self.blocked + placed)

    def against(self, edge: str, hx: float, hy: float, yaw: float, rng: np.random.Generator) -> tuple[float, float]:
        """A spot whose footprint touches ``edge`` of the free rectangle."""
        ex, ey = _extent(hx, hy, yaw)
        axis = 0 if edge[1] == "x" else 1
        ext = (ex, ey)
        p = np.empty(2)
        p[axis] = self.hi[axis] - ext[axis] - TOUCH_GAP if edge[0] == "+" else self.lo[axis] + ext[axis] + TOUCH_GAP
        other = 1 - axis
        p[other] = rng.uniform(self.lo[other] + ext[other], self.hi[other] - ext[other])
        return float(p[0]), float(p[1])


def place_objects(scene: SceneSpec, models: list[ObjectModel], rng: np.random.Generator) -> list[Placement]:
    """Choose a resting (x, y, yaw) for every object, in order.

    Raises:
        PlacementError: an object is larger than the free table top, a fixed pose is
            off the table or overlaps, or no free spot was found; the message names it.
    """
    table = _Table(scene)
    free_size = table.hi - table.lo
    placed: list[np.ndarray] = []
    out: list[Placement | None] = [None] * len(models)
    # Fixed poses first, then the largest footprints, which are the hardest to fit.
    order = sorted(range(len(models)), key=lambda i: (models[i].spec.place.x is None, -models[i].footprint_radius))
    rnd = scene.random_objects
    free_edges = [e for e in ("+x", "-x", "+y", "-y") if e not in table.walls and e != "-x"]
    for idx in order:
        model = models[idx]
        hx, hy = float(model.half_extents[0]), float(model.half_extents[1])
        hint = model.spec.place
        label = f"object {model.name!r} ({model.spec.kind}, footprint {2 * hx:.3f} x {2 * hy:.3f} m)"
        if min(hx, hy) * 2 > free_size.min() or max(hx, hy) * 2 > free_size.max():
            raise PlacementError(
                f"{label} cannot fit on the table's free top of {free_size[0]:.3f} x {free_size[1]:.3f} m; "
                "use a smaller object or a larger table"
            )
        if hint.x is not None and hint.y is not None:
            yaw = hint.yaw if hint.yaw is not None else 0.0
            quad = _corners(hint.x, hint.y, yaw, hx, hy)
            if not table.free(quad, placed, CLEARANCE / 2):
                raise PlacementError(
                    f"{label} at fixed (x={hint.x}, y={hint.y}) is off the free table top or overlaps another object or the bin"
                )
            placed.append(quad)
            out[idx] = Placement(hint.x, hint.y, yaw, "fixed")
            continue
        mode = hint.near
        if mode == "none" and rnd is not None:
            u = rng.uniform()
            if table.walls and u < rnd.near_wall:
                mode = "wall"
            elif u < rnd.near_wall + rnd.near_edge:
                mode = "edge"
            elif placed and rng.uniform() < rnd.clutter:
                mode = "clutter"
        if mode == "wall" and not table.walls:
            raise PlacementError(f"{label} asks to be near a wall, but the scene has no walls")
        if mode == "belt":
            out[idx] = _on_belt(scene, hx, hy, hint.yaw, rng, label)
            placed.append(_corners(out[idx].x, out[idx].y, out[idx].yaw, hx, hy))  # type: ignore[union-attr]
            continue
        done = False
        for _ in range(MAX_TRIES):
            yaw = hint.yaw if hint.yaw is not None else float(rng.uniform(-np.pi, np.pi))
            gap = CLEARANCE
            if mode == "wall":
                x, y = table.against(str(rng.choice(sorted(table.walls))), hx, hy, yaw, rng)
                gap = TOUCH_GAP
            elif mode == "edge":
                x, y = table.against(str(rng.choice(free_edges)), hx, hy, yaw, rng)
                gap = TOUCH_GAP
            elif mode == "clutter" and placed:
                x, y = _touching(placed[int(rng.integers(len(placed)))], hx, hy, yaw, rng)
                gap = TOUCH_GAP / 2
            else:
                ex, ey = _extent(hx, hy, yaw)
                if table.lo[0] + ex > table.hi[0] - ex or table.lo[1] + ey > table.hi[1] - ey:
                    continue
                x = float(rng.uniform(table.lo[0] + ex, table.hi[0] - ex))
                y = float(rng.uniform(table.lo[1] + ey, table.hi[1] - ey))
            quad = _corners(x, y, yaw, hx, hy)
            if table.free(quad, placed, gap):
                placed.append(quad)
                out[idx] = Placement(x, y, yaw, "random" if mode == "none" else mode)
                done = True
                break
        if not done:
            raise PlacementError(
                f"{label} could not be placed ({mode}): no free spot after {MAX_TRIES} tries; "
                "use fewer or smaller objects or a larger table"
            )
    return out  # type: ignore[return-value]


def _on_belt(scene: SceneSpec, hx: float, hy: float, yaw: float | None, rng: np.random.Generator,
             label: str) -> Placement:
    """Dropped haphazardly on the conveyor's far end: a random yaw at which the footprint
    fits between the guard rails (the rails turn what does not), a random spot there."""
    c = scene.conveyor
    if c is None:
        raise PlacementError(f"{label} asks to be dropped on the belt, but the scene has no conveyor")
    room = c.rail_gap / 2 - 0.002
    y0, y1 = c.drop_zone()
    for k in range(MAX_TRIES):
        th = yaw if yaw is not None else float(rng.uniform(-np.pi, np.pi))
        if k == MAX_TRIES - 1 and yaw is None:  # the narrowest way across
            th = 0.0 if hx < hy else np.pi / 2
        ex, ey = _extent(hx, hy, th)
        if ex <= room and y0 + ey <= y1 - ey:
            return Placement(float(c.x + rng.uniform(-1, 1) * (room - ex)), float(rng.uniform(y0 + ey, y1 - ey)),
                             th, "belt")
    raise PlacementError(f"{label} does not fit between the conveyor's guard rails ({c.rail_gap:.3f} m apart) "
                         f"within its drop zone (y {y0:.3f}..{y1:.3f} m)")


def _touching(other: np.ndarray, hx: float, hy: float, yaw: float, rng: np.random.Generator) -> tuple[float, float]:
    """A spot where the new footprint just touches ``other`` (bisection along a ray)."""
    centre = other.mean(axis=0)
    theta = rng.uniform(-np.pi, np.pi)
    d = np.array([np.cos(theta), np.sin(theta)])
    lo, hi = 0.0, 1.0
    for _ in range(30):
        mid = (lo + hi) / 2
        c = centre + mid * d
        if _overlap(_corners(c[0], c[1], yaw, hx, hy), other, TOUCH_GAP):
            lo = mid
        else:
            hi = mid
    c = centre + hi * d
    return float(c[0]), float(c[1])
