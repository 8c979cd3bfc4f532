"""Slide to edge (seed 004 §3.1, §7.2): a flat object wider than the hand opens (a plate, a
book, a tray) is pressed onto the table through the closed hand and slid until its rim
overhangs the table's nearest free edge that the arm can work at; the next look finds the
overhang and grasps it from the side, one finger under it (``overhang_grasps``).

Which edge: each side of the cell's table that no wall stands on, nearest first (one
whose overhang would lie within ``NEAR_BASE`` of the arm's base after the others), where
the object's swept footprint meets nothing seen or fixed on the way, and where the arm
reaches both the press over the object's end position and the grasp on its overhang
(``plan_edge_slide``). Not the seed's fixed edge: its future work asks for the nearest.

The steps (``slide_to_edge``): close the hand; transfer to above the object's centre;
poke down onto its top; slide with ``PRESS_N`` servoed down through the wrist and the
other directions held in position; lift off (the hand left closed). Fails ``no_path`` (no free edge the
arm can work at, or no way to the start), ``unreachable``, ``no_contact`` (nothing under
the hand) or ``blocked`` (the hand did not move along). Works with any hand whose
closed fingertips press on the object's top; the grasp after it needs fingers that close
across the object's thickness (the parallel gripper and the three-finger hand).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from autograsp.grasping.parametric import Grasp, GraspKind, HandSpec, rolls
from autograsp.outcome import Failure, Outcome
from autograsp.skills.slide_away import close_to_press, press_down_and_slide
from autograsp.spatial import Pose

if TYPE_CHECKING:
    from autograsp.behaviors.pick_place import PickPlace
    from autograsp.perception.scene import ObjectEstimate, ParseResult
    from autograsp.planning.sdf import SignedDistanceField
    from autograsp.world.scene import SceneSpec

OVERHANG = 0.06  # [m] how far the rim is slid past the edge
MIN_OVERHANG = 0.03  # [m] the least overhang an overhang grasp is planned on
FLAT_MAX = 0.04  # [m] the tallest object slid (a book lying down, a tray)
PRESS_N = 40.0  # [N] down through the hand while sliding (a 0.7 kg plate follows pads of friction 1.2 on a table of 0.8 from 14 N)
TIP_GAP = 0.01  # [m] the fingertips stop this far outside the table's edge
# [m] back along the approach: clear of the rim, or (ranked after) straddling it already where 8 cm
# back is out of the arm's reach (at the table's sides)
PREGRASPS = (0.08, 0.04)
SPEED = 0.06  # [m/s] slide speed
# [m] an edge whose overhang would lie this close to the arm's base (horizontally) is tried last: 8
# of the 9 plates the three-finger hand did not clear at seed 0 had been slid over the table's near
# edge, 10-15 cm from the Panda's base, where the arm folded meets itself (link0 and the hand) and
# its joint limits on the lift and the carry (each of 16 and 40 was cleared from the +y edge)
NEAR_BASE = 0.30
EDGES = {"+x": np.array([1.0, 0.0]), "-x": np.array([-1.0, 0.0]), "+y": np.array([0.0, 1.0]), "-y": np.array([0.0, -1.0])}


@dataclass(frozen=True)
class Edge:
    name: str  # "+x", "-x", "+y", "-y" of the table
    normal: np.ndarray  # outward, horizontal unit (world, 2-D)
    offset: float  # the edge line: normal . p = offset
    span: tuple[float, float]  # along the edge: the world coordinate (x or y) it runs along [m]
    axis: int  # which: 0 (x) or 1 (y)

    @property
    def tangent(self) -> np.ndarray:
        return np.array([-self.normal[1], self.normal[0]])


@dataclass(frozen=True)
class EdgePlan:
    edge: Edge
    distance: float  # [m] the slide
    start: np.ndarray  # the object's centre before (world, 3-D)
    end: np.ndarray  # and after
    press_R: np.ndarray  # the hand's orientation pressing (down, a yaw the arm reaches along the slide)


def free_edges(scene: SceneSpec) -> list[Edge]:
    """The sides of the cell's table with no wall on them."""
    lo, hi = scene.table.xy_bounds()
    walls = {w.edge for w in scene.walls}
    out = []
    for name, n in EDGES.items():
        if name in walls:
            continue
        offset = float(hi @ np.abs(n)) if n.sum() > 0 else -float(lo @ np.abs(n))
        k = 1 if n[0] != 0 else 0  # the tangent's axis
        out.append(Edge(name, n, offset, (float(lo[k]), float(hi[k])), k))
    return out


def with_overhang(obj: ObjectEstimate, beyond: np.ndarray | None) -> np.ndarray:
    """``obj``'s points and those of ``beyond`` (``ParseResult.beyond``: seen over the
    table's edge, left out of every object) that join them within 2 cm across, no further
    than ``BEYOND_JOIN`` beyond the object's own reach from its centre."""
    from scipy.spatial import cKDTree

    P = np.asarray(obj.points, dtype=float)
    if beyond is None or not len(beyond) or not len(P):
        return P
    B = np.asarray(beyond, dtype=float)
    # Within reach of the object: a chain of points along the table's whole contour joins nothing.
    c = np.asarray(obj.pose.pos[:2], dtype=float)
    B = B[np.linalg.norm(B[:, :2] - c, axis=1) <= float(np.max(np.linalg.norm(P[:, :2] - c, axis=1))) + BEYOND_JOIN]
    if not len(B):
        return P
    tree = cKDTree(B[:, :2])
    taken = np.zeros(len(B), dtype=bool)
    front = P[:, :2]
    while len(front):
        near = {j for js in tree.query_ball_point(front, 0.02) for j in js}
        new = [j for j in near if not taken[j]]
        if not new:
            break
        taken[new] = True
        front = B[new, :2]
    return np.vstack([P, B[taken]])


@dataclass(frozen=True)
class Slid:
    """What a slide left: the object's footprint before it [m], the edge it went to and
    how far the hand went along [m]."""

    points: np.ndarray
    edge: Edge
    slid_m: float


def footprint(obj: ObjectEstimate, beyond: np.ndarray | None = None, slid: list[Slid] | None = None) -> np.ndarray:
    """``obj``'s points, with those seen over the table's edge that join them
    (``with_overhang``) and, where ``obj`` is an object slid to an edge before (its side
    away from the edge within 5 cm of where the hand took it), its footprint from before
    the slide moved on by as much as that side moved (and not sideways, by 5 cm or more):
    the head camera does not see past the table's edge."""
    P = with_overhang(obj, beyond)
    if not slid or not len(P):
        return P
    for m in reversed(slid):  # the latest slide first
        n, t = m.edge.normal, m.edge.tangent
        inner, before = float(np.min(P[:, :2] @ n)), float(np.min(m.points[:, :2] @ n))
        side = abs(float(np.median(P[:, :2] @ t)) - float(np.median(m.points[:, :2] @ t)))
        if abs(inner - before - m.slid_m) < 0.05 and side < 0.05:
            shift = np.append((inner - before) * n, 0.0)
            return np.vstack([P, m.points + shift])
    return P


def radius_along(obj: ObjectEstimate, n: np.ndarray, points: np.ndarray | None = None) -> float:
    """How far ``obj``'s footprint (``points``, default its own) reaches from its centre
    along horizontal ``n`` [m]."""
    P = np.asarray(obj.points if points is None else points, dtype=float)
    if len(P):
        return float(np.max((P[:, :2] - obj.pose.pos[:2]) @ n))
    return float(np.max(obj.extents[:2]) / 2)


def applies(obj: ObjectEstimate, view: ParseResult, hand: HandSpec, clearance: float) -> bool:
    """A low object wider than the hand opens every way across."""
    height = float(obj.pose.pos[2] + obj.extents[2] / 2 - view.table_z)
    return height < FLAT_MAX and float(np.min(obj.extents[:2])) > hand.max_opening - 2 * clearance


BEYOND_JOIN = 0.1  # [m]
PITCHES = np.radians([0.0, 25.0, 45.0])  # the approach tilted down from horizontal
YAWS = np.radians([0.0, 30.0, -30.0])  # and turned from square to the edge


def overhang_grasps(hand: HandSpec, obj: ObjectEstimate, table_z: float, scene: SceneSpec,
                    beyond: np.ndarray | None = None, slid: list[Slid] | None = None) -> list[Grasp]:
    """Grasps on the part of a low ``obj`` that overhangs a side of the table by
    ``MIN_OVERHANG`` or more: the approach towards the table, level or tilted down
    (``PITCHES``), square to the edge or turned (``YAWS``), the fingers closing across the
    object's thickness, the fingertips ``TIP_GAP`` outside the edge; at the overhang's
    middle and 2 cm to either side of it, with the hand either way up, held with the
    hand's firmest grip (``info["firm"]``). The level, square, middle ones score
    highest. ``beyond``, ``slid``: as ``footprint``'s."""
    top = float(obj.pose.pos[2] + obj.extents[2] / 2)
    if top - table_z > FLAT_MAX:
        return []
    c = np.asarray(obj.pose.pos[:2], dtype=float)
    P = footprint(obj, beyond, slid)
    thick = max(top - table_z, 0.004)
    half_open = 0.5 * min(hand.max_opening, thick + 0.03)
    up = np.array([0.0, 0.0, 1.0])
    out: list[Grasp] = []
    for e in free_edges(scene):
        rim = float(c @ e.normal) + radius_along(obj, e.normal, P)
        over = rim - e.offset
        if over < MIN_OVERHANG:
            continue
        n = np.append(e.normal, 0.0)
        # The footprint's middle: where the object's centre is (the estimate's is that of
        # the part seen on the table).
        un, ut = P[:, :2] @ e.normal, P[:, :2] @ e.tangent
        mid = 0.5 * (un.min() + un.max()) * e.normal + 0.5 * (ut.min() + ut.max()) * e.tangent
        centre = [round(float(v), 4) for v in (*mid, obj.pose.pos[2])]
        # And its extents (along the estimate's axes): the part seen and the part over the edge.
        local = (P[:, :2] - mid) @ obj.pose.rotation[:2, :2]
        size = [round(float(2 * np.max(np.abs(local[:, k]))), 4) for k in (0, 1)] + [round(float(obj.extents[2]), 4)]
        out_of = P[P[:, :2] @ e.normal > e.offset + 0.005, :2] if len(P) else np.zeros((0, 2))
        t0 = float(np.median(out_of @ e.tangent)) if len(out_of) else float(c @ e.tangent)
        for pitch in PITCHES:
            for yaw in YAWS:
                # The approach: inwards (-n) turned by yaw about the vertical, then down by pitch.
                h = -(np.cos(yaw) * n + np.sin(yaw) * np.append(e.tangent, 0.0))
                z = np.cos(pitch) * h - np.sin(pitch) * up
                y0 = np.cos(pitch) * up + np.sin(pitch) * h  # across the thickness, normal to z
                # The lower fingertip (tcp + tip along z, half the opening down y0) stays
                # TIP_GAP outside the edge; the tcp on the overhang.
                reach = float(hand.tip_clearance * (z[:2] @ -e.normal[:2]) - half_open * (y0[:2] @ e.normal[:2]))
                s = e.offset + TIP_GAP + max(reach, 0.0)
                if s > rim - 0.005:
                    continue
                for dt in (0.0, 0.02, -0.02):
                    p = np.append(s * e.normal + (t0 + dt) * e.tangent, table_z + thick / 2)
                    # Closed, the fingers turn the object into the pads' plane: tilted down
                    # as far as the approach, its far side hangs that much lower.
                    far = float(np.max((P[:, :2] - p[:2]) @ h[:2])) if len(P) else 0.0
                    hang_m = round(thick / 2 + max(far, 0.0) * float(np.sin(pitch)), 4)
                    for sign in (1.0, -1.0):
                        y = sign * y0
                        R = np.column_stack([np.cross(y, z), y, z])
                        if hand.roll:
                            R = rolls(R[None], np.array([hand.roll]))[0]
                        X_WG = Pose.from_pos_mat(p, R)
                        score = 1.0 - abs(dt) * 5 - 0.3 * float(pitch) - 0.3 * abs(float(yaw))
                        for back in PREGRASPS:
                            out.append(Grasp(X_OG=obj.pose.inverse() @ X_WG, X_WG=X_WG, approach=z, width=thick,
                                             hand=hand.kind, pregrasp_offset=back, score=score - (back < 0.08),
                                             kind=GraspKind.REGULAR, provenance=f"skill/slide_to_edge/overhang{e.name}",
                                             info={"overhang_m": round(over, 4), "edge": e.name,
                                                   "object_centre": centre, "object_extents": size,
                                                   "hang_m": hang_m, "firm": True}))
    return out


def edge_order(edges: list[Edge], c: np.ndarray, base: np.ndarray) -> list[Edge]:
    """``edges`` nearest the object's centre ``c`` first, those where it would overhang
    within ``NEAR_BASE`` of the arm's ``base`` (horizontally: the edge line in front of
    the object) after the others."""
    def near_base(e: Edge) -> bool:
        p = c[:2] + (e.offset - float(c[:2] @ e.normal)) * e.normal
        return float(np.linalg.norm(p - base[:2])) < NEAR_BASE

    return sorted(edges, key=lambda e: (near_base(e), e.offset - float(c[:2] @ e.normal)))


def plan_edge_slide(pp: PickPlace, obj: ObjectEstimate, view: ParseResult, sdf: SignedDistanceField,
                    overhang: float = OVERHANG, slid: list[Slid] | None = None,
                    failed: list[tuple[np.ndarray, str]] | None = None) -> tuple[EdgePlan | None, str]:
    """The nearest free edge ``obj`` can be slid to and grasped at (module docstring), or
    None and why not. ``slid``: as ``footprint``'s; ``failed``: (centre, edge) of slides
    that did not go, skipped for an object within 5 cm of that centre."""
    c = np.asarray(obj.pose.pos, dtype=float)
    P = footprint(obj, view.beyond, slid)
    tried: list[str] = []
    edges = edge_order(free_edges(pp.scene), c, np.asarray(pp.planner.chain.base_p, dtype=float))
    for e in edges:
        if any(name == e.name and np.linalg.norm(np.asarray(at)[:2] - c[:2]) < 0.05 for at, name in failed or []):
            tried.append(f"{e.name}: a slide there did not go")
            continue
        r = radius_along(obj, e.normal, P)
        if r - (e.offset - float(c[:2] @ e.normal)) >= MIN_OVERHANG:
            # Already over this edge (slid there before): the grasp on it is what failed.
            tried.append(f"{e.name}: it overhangs this edge already")
            continue
        d = e.offset - float(c[:2] @ e.normal) - r + overhang
        end = c.copy()
        end[:2] += d * e.normal
        if not e.span[0] + 0.05 < float(end[e.axis]) < e.span[1] - 0.05:
            tried.append(f"{e.name}: the object would leave the table's corner")
            continue
        if _swept_hits(obj, c, end, view.table_z, sdf, pp.scene):
            tried.append(f"{e.name}: something stands in the way")
            continue
        press_R = _press_R(pp, obj, c, end)
        if press_R is None:
            tried.append(f"{e.name}: the arm cannot press there")
            continue
        grasps = overhang_grasps(pp.hand_spec, _moved(obj, end), view.table_z, pp.scene)
        if not _executable(pp, grasps):
            tried.append(f"{e.name}: the arm cannot grasp the overhang there")
            continue
        return EdgePlan(e, d, c, end, press_R), ""
    return None, "no_path: no free table edge to slide it to (" + "; ".join(tried) + ")"


def _moved(obj: ObjectEstimate, end: np.ndarray) -> ObjectEstimate:
    """``obj`` as it would be seen with its centre at ``end``."""
    shift = end - obj.pose.pos
    return replace(obj, pose=Pose(end, obj.pose.quat), points=np.asarray(obj.points, dtype=float) + shift)


def furniture_boxes(scene: SceneSpec) -> list[tuple[np.ndarray, np.ndarray]]:
    """The footprints (lo, hi in x, y) of what is fixed on the table: the bin, the walls,
    the obstacles (their bounding boxes)."""
    boxes = []
    if scene.bin is not None:
        c, h = np.array(scene.bin.center), np.array(scene.bin.size[:2]) / 2
        boxes.append((c - h, c + h))
    lo, hi = scene.table.xy_bounds()
    for w in scene.walls:
        n = EDGES[w.edge]
        a, b = lo.copy(), hi.copy()
        k = 0 if n[0] else 1
        if n[k] > 0:
            a[k] = hi[k] - w.thickness
        else:
            b[k] = lo[k] + w.thickness
        boxes.append((a, b))
    for o in scene.obstacles:
        r = 0.5 * float(np.hypot(o.size[0], o.size[1]))
        boxes.append((np.array(o.pos[:2]) - r, np.array(o.pos[:2]) + r))
    return boxes


def _swept_hits(obj: ObjectEstimate, start: np.ndarray, end: np.ndarray, table_z: float,
                sdf: SignedDistanceField, scene: SceneSpec) -> bool:
    """Whether the footprint of ``obj`` slid from ``start`` to ``end`` meets, within 1 cm,
    anything in ``sdf`` (what else was seen) or the cell's furniture."""
    P = np.asarray(obj.points, dtype=float)
    if not len(P):
        return False
    P = P[:: max(1, len(P) // 200)]
    boxes = furniture_boxes(scene)
    steps = max(2, int(np.linalg.norm(end - start) / 0.02) + 1)
    for s in np.linspace(0.0, 1.0, steps):
        Q = P + s * (end - start)
        Q[:, 2] = np.clip(Q[:, 2], table_z + 0.01, None)
        if float(np.min(sdf.query(Q, gradient=False)[0])) < 0.01:
            return True
        for lo, hi in boxes:
            if np.any(np.all((Q[:, :2] > lo - 0.01) & (Q[:, :2] < hi + 0.01), axis=1)):
                return True
    return False


def _down(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, s, 0.0], [s, -c, 0.0], [0.0, 0.0, -1.0]])


def _press_R(pp: PickPlace, obj: ObjectEstimate, start: np.ndarray, end: np.ndarray) -> np.ndarray | None:
    """A hand orientation, pointing down, from which the arm reaches 4 cm above the closed
    fingertips' touch on the object's top where the slide starts (with the poke down from
    there continuous, ``_above``) and where it ends. (Also asking for a continuous straight
    line between the two chose longer slides to edges the grasp then failed at: 1 of 8
    plates instead of 3.)"""
    r = pp.robot
    z = _press_z(pp, obj)
    for yaw in np.radians([0.0, 90.0, 45.0, -45.0, 180.0, -90.0]):
        R = _down(float(yaw))
        if _above(pp, Pose.from_pos_mat(np.array([start[0], start[1], z]), R)) is None:
            continue
        # (Near the arm's base, where a slide towards it ends, the folded solutions lie far
        # from the ready pose: many restarts.)
        res = r.ik.solve(Pose.from_pos_mat(np.array([end[0], end[1], z]), R), r.q(), pp.rng, restarts=24)
        if res.success and not pp.transfer.furniture.in_collision(res.q):
            return R
    return None


def _press_z(pp: PickPlace, obj: ObjectEstimate) -> float:
    """The tcp's height 4 cm above the open fingertips' touch on ``obj``'s top [m] (a
    closed three-finger hand ends higher: the poke goes on down to the table)."""
    top = float(obj.pose.pos[2] + obj.extents[2] / 2)
    return top + float(pp.hand.finger_depth + (pp.hand.depth_below_top or 0.0)) + 0.04


def _executable(pp: PickPlace, grasps: list[Grasp]) -> bool:
    """Whether the arm can execute one of ``grasps`` (``grasping.feasibility``: the IK of
    the pre-grasp, the grasp and the straight approach and lift, clear of the furniture)."""
    from autograsp.grasping.feasibility import first_executable

    def hand_at(g: Grasp) -> None:
        pp.transfer.hand_at(pp.spheres(g).open_q)

    best = sorted(grasps, key=lambda g: -g.score)
    found, _ = first_executable(best, pp.robot.ik, pp.transfer.furniture, hand_at, pp.rng, pp.cfg.lift_height,
                                len(best))
    return found is not None


def _above(pp: PickPlace, X: Pose) -> np.ndarray | None:
    """An arm configuration at ``X``, clear of the furniture, from which the straight poke
    6 cm down is continuous (of a few IK solutions)."""
    from autograsp.planning.cartesian import cartesian_path

    r = pp.robot
    for k in range(4):
        res = r.ik.solve(X, r.q(), pp.rng, restarts=6 + 6 * k)
        if not res.success or pp.transfer.furniture.in_collision(res.q):
            continue
        if cartesian_path(r.ik, res.q, Pose(X.pos - [0.0, 0.0, 0.06], X.quat), step_m=0.01).success:
            return res.q
    return None


def slide_to_edge(pp: PickPlace, obj: ObjectEstimate, view: ParseResult, plan: EdgePlan,
                  press: float = PRESS_N, speed: float = SPEED) -> Outcome:
    """Execute ``plan`` (module docstring); telemetry ``slid_m`` (how far the hand went
    along), ``planned_m``, ``drag_n`` (the mean horizontal force it felt) and ``edge``."""
    r = pp.robot
    close_to_press(r)
    pp.transfer.hand_at(r.io.hand_posture())  # the checks below with the fingers as they closed
    X = Pose.from_pos_mat(np.array([plan.start[0], plan.start[1], _press_z(pp, obj)]), plan.press_R)
    q = _above(pp, X)
    if q is None:
        return Outcome.fail(Failure.UNREACHABLE, "no arm configuration above the object to press down on it from")
    return press_down_and_slide(pp, view, q, np.append(plan.edge.normal, 0.0), plan.distance, press, speed,
                                poke_m=0.06, least=0.7, arrive=0.01, edge=plan.edge.name)
