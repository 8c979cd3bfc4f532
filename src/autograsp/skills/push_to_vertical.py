"""Push to vertical (seed 004 §3.2, §7.1): an object standing against, or near, a vertical
surface of the cell (a wall, the bin's side) is pushed against it and grasped there, the
surface holding it while the fingers close. Closed on where it stands, a finger that
reaches behind it meets the wall, and one that touches it first pushes it along; pinned,
it cannot move but into the hand.

``surface`` finds the surface: the nearest fixed obstacle over the heights of the object's
side (the furniture alone: another object is no wall, it would be pushed along), within
``MAX_GAP`` of the object's side. ``applies`` says whether the skill is for an estimate:
such a surface, the object at least ``MIN_HEIGHT`` tall (the hand, coming from the side,
closes above the table) and no wider along the surface than the hand opens, or than its
span preshape opens (``spanned``: a box's broad face against the wall, closed on at its
free ends). ``grasps`` gives its candidates: from the open side straight towards the
surface (the tcp's z along its normal, level or tilted down ``PITCHES``), closing along
it, at the side grasps' height over the table, both finger sides, ``GraspKind.PUSH`` with
``info["push_m"]``: how far past the object's centre the hand pushes (the gap to the
surface and ``OVERPUSH``, the open fingertips kept off it).

The steps (``push``, run by ``behaviors.recipes``): approach until the hand touches the
object; push on along the same line, guarded by the wrist at ``PUSH_N``, until the
object is pinned (the force rises) or the hand has gone ``push_m``; then the grasp
closes and lifts as any other (a hand whose palm lies deeper than the object, the
three-finger hand's 7 cm behind the tcp, pins it only by its closing fingers). Fails
``no_path`` (no straight line to push along) or as the grasp it ends in (``empty``,
``slipped``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from autograsp.grasping.parametric import Grasp, GraspKind, HandSpec
from autograsp.outcome import Failure, Outcome
from autograsp.primitives.cartesian_motion import move_straight
from autograsp.primitives.robot import ContactDetector
from autograsp.spatial import Pose

MAX_GAP = 0.04  # [m] the object's side at most this far from the surface
MIN_HEIGHT = 0.08  # [m] the hand closes at least 6 cm over the table, 2 cm under the top
SIDE_Z = (0.06, 0.12)  # [m] the tcp's height over the table: the object's middle, within these
OVERPUSH = 0.01  # [m] pushed this far past where the object meets the surface
PUSH_N = 10.0  # [N] the wrist feels this much along the push: pinned
PUSH_SPEED = 0.04  # [m/s]
SPAN_CLEARANCE = 0.015  # [m] the span preshape opens at least this much wider than the object
PITCHES = np.radians([0.0, 25.0, 45.0])  # [rad] the approach tilted down towards the surface (a level hand's
# wrist, close over the table, is in it)


@dataclass(frozen=True)
class Surface:
    normal: np.ndarray  # horizontal unit, from the object towards the surface
    gap: float  # [m] the object's side to the surface
    half: float  # [m] the object's centre to its side facing the surface


def surface(obj, table_z: float, sdf) -> Surface | None:
    """The vertical surface beside ``obj`` in ``sdf`` (a field of the fixed furniture,
    without the table): its direction and gap, or None where none is within ``MAX_GAP``."""
    c = np.asarray(obj.pose.pos, dtype=float)
    top = float(c[2] + obj.extents[2] / 2)
    hs = np.linspace(table_z + 0.02, max(top - 0.01, table_z + 0.03), 4)
    d, grad = sdf.query(np.column_stack([np.full(4, c[0]), np.full(4, c[1]), hs]))
    assert grad is not None
    k = int(np.argmin(d))
    g = -np.asarray(grad[k][:2], dtype=float)
    if float(np.linalg.norm(g)) < 1e-6:
        return None
    n = np.array([g[0], g[1], 0.0]) / float(np.linalg.norm(g))
    P = np.asarray(obj.points, dtype=float)
    half = float(np.max((P[:, :2] - c[:2]) @ n[:2])) if len(P) else 0.5 * float(np.min(obj.extents[:2]))
    gap = float(d[k]) - half
    return Surface(n, max(gap, 0.0), half) if gap <= MAX_GAP else None


def width_along(obj, n: np.ndarray) -> float:
    """The object's width along the surface (across ``n``) [m], from its points (the 1st
    to the 99th percentile)."""
    t = np.array([-n[1], n[0]])
    P = np.asarray(obj.points, dtype=float)
    if len(P) < 3:
        return float(np.max(obj.extents[:2]))
    u = P[:, :2] @ t
    return float(np.percentile(u, 99) - np.percentile(u, 1))  # (the depth noise's outliers left out)


def spanned(obj, hand: HandSpec, clearance: float, s: Surface) -> bool:
    """Whether the hand takes ``obj`` along the surface only in its span preshape (a
    cracker box's broad face against the wall: 18 cm along it, the three-finger hand's
    fingers bent back 20 cm apart)."""
    w = width_along(obj, s.normal)
    return bool(w + 2 * clearance > hand.max_opening and hand.span_opening is not None
                and w + SPAN_CLEARANCE <= hand.span_opening)


def applies(obj, table_z: float, hand: HandSpec, clearance: float, s: Surface | None) -> bool:
    """Whether the skill is for the estimate ``obj`` beside surface ``s`` (the module's doc)."""
    if s is None:
        return False
    height = float(obj.pose.pos[2] + obj.extents[2] / 2 - table_z)
    fits = width_along(obj, s.normal) + 2 * clearance <= hand.max_opening or spanned(obj, hand, clearance, s)
    return bool(height >= MIN_HEIGHT and fits)


def grasps(obj, table_z: float, hand: HandSpec, s: Surface, clearance: float) -> list[Grasp]:
    """The pushes on ``obj`` towards ``s`` (the module's doc): both finger sides."""
    c = np.asarray(obj.pose.pos, dtype=float)
    height = float(c[2] + obj.extents[2] / 2 - table_z)
    z = table_z + float(np.clip(0.5 * height, *SIDE_Z))
    a = s.normal
    # Past the centre by the gap and ``OVERPUSH``, the open fingertips (``tip_clearance``
    # beyond the tcp) kept off the surface.
    push_m = max(0.0, min(s.gap + OVERPUSH, s.half + s.gap - hand.tip_clearance))
    span = spanned(obj, hand, clearance, s)
    out = []
    for p in PITCHES:
        # (The push stays level: the approach tilted down by ``p`` about the closing axis.)
        z_ = np.array([np.cos(p) * a[0], np.cos(p) * a[1], -np.sin(p)])
        for side in (1.0, -1.0):
            y = side * np.array([-a[1], a[0], 0.0])
            R = np.column_stack([np.cross(y, z_), y, z_])
            X_WG = Pose.from_pos_mat(np.array([c[0], c[1], z]), R)
            out.append(Grasp(X_OG=obj.pose.inverse() @ X_WG, X_WG=X_WG, approach=z_, width=width_along(obj, a),
                             hand=hand.kind, pregrasp_offset=0.08 + 0.06 * float(np.sin(p)), score=1.0 - float(p),
                             provenance=f"skill/push_to_vertical/pitch{np.degrees(p):.0f}"
                             + ("" if side > 0 else "/flipped"),
                             kind=GraspKind.PUSH, info={"push_m": push_m, "push_dir": a.copy(), "span": span, "firm": span}))
    return out


def push(robot, g: Grasp, speed: float, threshold: float) -> Outcome:
    """Approach along ``g`` until the hand touches the object (``threshold`` [N]), then
    push on ``g.info["push_m"]`` past the grasp pose, guarded at ``PUSH_N`` (the module's
    doc). Telemetry: ``pushed_m`` (how far the push went past the touch) and ``pinned``."""
    robot.tare(settle=0.04, average=0.03)
    touch = ContactDetector(robot, threshold)
    out = move_straight(robot, g.X_WG, speed=speed, guard=touch)
    if not (out.success or out.is_(Failure.CONTACT, Failure.TIMED_OUT)):
        return out
    start = robot.tcp()
    along = np.asarray(g.info.get("push_dir", g.approach), dtype=float)
    end = Pose(g.X_WG.pos + float(g.info.get("push_m", OVERPUSH)) * along, g.X_WG.quat)
    pin = ContactDetector(robot, PUSH_N)
    out2 = move_straight(robot, end, speed=PUSH_SPEED, guard=pin)
    pushed = float((robot.tcp().pos - start.pos) @ along)
    pinned = out2.is_(Failure.CONTACT)
    if not (out2.success or pinned or out2.is_(Failure.TIMED_OUT)):
        return Outcome(False, out2.reason, dict(out2.telemetry, pushed_m=pushed, pinned=False))
    return Outcome.ok(pushed_m=pushed, pinned=pinned, push_peak_n=round(pin.peak, 2))
