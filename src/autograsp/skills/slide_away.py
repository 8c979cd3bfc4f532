"""Slide away: press a low object onto the table through the closed hand and slide it away
from what blocks every grasp on it (a brick beside the bin's wall, where the gripper's
20 cm palm lands on the wall's top), so that the next look finds a grasp (seed 004 §7's
slide, pressing through a finger pad, to free space instead of an edge).

The steps: close the hand; transfer to above the object's top, the hand turned so that
it is narrow towards the obstacle; poke down onto the top; slide with a downward force servoed
through the wrist and the other directions held in position; lift off (the hand left closed). Fails
``no_path`` (nowhere to slide to, or no way there), ``no_contact`` (nothing under the
hand) or ``blocked`` (the hand did not move along). The caller looks again: only
the camera tells whether the object followed.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from autograsp.outcome import Failure, Outcome
from autograsp.primitives import poke, retreat
from autograsp.primitives.cartesian_force import force_gains
from autograsp.primitives.cartesian_motion import min_jerk
from autograsp.spatial import Pose

if TYPE_CHECKING:
    from autograsp.behaviors.pick_place import PickPlace
    from autograsp.perception.scene import ObjectEstimate, ParseResult
    from autograsp.planning.sdf import SignedDistanceField


@dataclass(frozen=True)
class SlidePlan:
    direction: np.ndarray  # unit, horizontal (world)
    distance: float  # [m]
    away: np.ndarray  # unit, horizontal: straight away from the nearest obstacle
    clearance: float  # the obstacles' distance from the object's centre before [m]


def plan_slide(obj: ObjectEstimate, view: ParseResult, sdf: SignedDistanceField, want: float = 0.14,
               table_margin: float = 0.03) -> SlidePlan | None:
    """Where to slide ``obj``: away from what is nearest (the obstacle field's slope over
    the heights a hand reaches down to, or up to 60 degrees off it), until it is ``want``
    [m] clear (at least 3 cm, at most 10 cm), ending ``table_margin`` inside the contour
    of the table seen; the direction that leaves it clearest. None if nothing is near or
    there is no room."""
    c = np.asarray(obj.pose.pos, dtype=float)
    probes = np.array([[c[0], c[1], view.table_z + h] for h in (0.02, 0.04, 0.06, 0.08)])
    dist, grad = sdf.query(probes)
    assert grad is not None
    d = float(np.min(dist))
    g = grad.sum(0)[:2]
    if d >= want or np.linalg.norm(g) < 1e-6 or view.plane is None:
        return None
    s = float(np.clip(want - d, 0.03, 0.10))
    a0 = float(np.arctan2(g[1], g[0]))
    best: tuple[float, float, np.ndarray] | None = None
    for off in np.radians([0.0, 30.0, -30.0, 60.0, -60.0]):
        u = np.array([np.cos(a0 + off), np.sin(a0 + off), 0.0])
        if not _on_table(view, c + s * u, table_margin):
            continue
        after = float(np.min(sdf.query(probes + s * u, gradient=False)[0]))
        if after > d + 0.02 and (best is None or after > best[0] + 0.01):
            best = (after, off, u)
    if best is None:
        return None
    return SlidePlan(direction=best[2], distance=s, away=np.array([np.cos(a0), np.sin(a0), 0.0]), clearance=d)


def _on_table(view: ParseResult, p: np.ndarray, margin: float) -> bool:
    from scipy.spatial import ConvexHull

    from autograsp.perception.plane import plane_frame

    assert view.plane is not None
    hull = ConvexHull(view.plane.hull)
    uv = p @ plane_frame(view.plane.normal)[:, :2]
    return bool(np.all(hull.equations[:, :2] @ uv + hull.equations[:, 2] <= -margin))


PRESS_OFFSETS = (0.3, 0.6)  # of the object's narrow half width: the press moved off its middle, away from the obstacle


def slide_away(pp: PickPlace, obj: ObjectEstimate, view: ParseResult, plan: SlidePlan,
               press: float = 6.0, speed: float = 0.05) -> Outcome:
    """Execute ``plan`` on ``obj`` (module docstring); telemetry ``slid_m`` (how far the
    hand went along) and ``drag_n`` (the mean horizontal force it felt doing so)."""
    r = pp.robot
    top = float(obj.pose.pos[2] + obj.extents[2] / 2)
    x = plan.direction
    # The hand narrow towards the obstacle: its long side (the gripper's palm, 20 cm along
    # the closing direction y) along the obstacle's face.
    a = plan.away
    R = np.column_stack([a, np.cross([0.0, 0.0, -1.0], a), [0.0, 0.0, -1.0]])
    close_to_press(r)
    pp.transfer.hand_at(r.io.hand_posture())  # the checks below with the fingers as they closed
    # Above the top by the open fingers' reach below the tcp and 4 cm (a closed hand that
    # ends higher: the poke goes on down to the table).
    reach = float(pp.hand.finger_depth + (pp.hand.depth_below_top or 0.0))
    q = None
    # Narrow towards the obstacle first (a gripper is symmetric about its approach); then
    # turned a quarter, where the fingers of another hand may clear the obstacle's top.
    # Over the object's middle, or off it away from the obstacle (a banana 3 cm from a wall:
    # over its middle the Panda's wrist is in the wall), the press still on its top.
    half = 0.5 * float(np.min(obj.extents[:2]))
    for off in (0.0, *(f * half for f in PRESS_OFFSETS)):
        for yaw in (0.0, np.pi, np.pi / 2, -np.pi / 2):
            Rz = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]])
            p = np.array([obj.pose.pos[0], obj.pose.pos[1], top + reach + 0.04]) + off * a
            res = r.ik.solve(Pose.from_pos_mat(p, R @ Rz), r.q(), pp.rng, restarts=6)
            if res.success and not pp.transfer.furniture.in_collision(res.q):
                q = res.q
                break
        if q is not None:
            break
    if q is None:
        return Outcome.fail(Failure.UNREACHABLE, "no arm configuration above the object to slide it")
    return press_down_and_slide(pp, view, q, x, plan.distance, press, speed, poke_m=0.08, least=0.5)


def close_to_press(robot, settle_s: float = 2.0) -> None:
    """Close the empty hand to press with, and wait (at most ``settle_s``) until its fingers
    stop: the three-finger hand's go on curling up past the tcp for seconds, 3 cm more
    after 0.4 s, and a poke placed by their reach then stopped short of a plate."""
    robot.hand.close_with_force(robot.hand.config.grip_force)
    robot.run(0.2)
    robot.run(settle_s, until=lambda io: float(np.max(np.abs(robot.hand.velocity()))) < 0.05)


def press_down_and_slide(pp: PickPlace, view: ParseResult, q: np.ndarray, direction: np.ndarray, distance: float,
                         press: float, speed: float, poke_m: float, least: float, arrive: float | None = None,
                         **tel: Any) -> Outcome:
    """The steps both slides share: transfer (around everything ``view`` saw) to ``q``
    over the object, the hand already closed; poke down onto it (at most ``poke_m``, and
as much more as the closed hand ends higher than the open one, down to the table);
    ``press_and_slide``; lift off 5 cm, the hand still closed. Fails ``blocked`` when the hand went less
    than ``least`` of ``distance``; telemetry ``slid_m``, ``drag_n``, ``planned_m`` and
    ``tel``."""
    r = pp.robot
    pp.transfer.around(pp.transfer.field(view))
    out = pp.transfer.goto(q)
    if not out.success:
        return out
    # The start was placed by the open fingers' reach below the tcp; a closed hand that
    # ends more than 2 cm higher (the three-finger hand's curl up 7 cm past the tcp) pokes
    # that much further, down to the table at most.
    short = float(pp.hand.finger_depth + (pp.hand.depth_below_top or 0.0)) - r.hand_reach()
    if short > 0.02:
        poke_m = min(poke_m + short, float(r.tcp().pos[2] - r.hand_reach() - view.table_z))
    out = poke(r, np.array([0.0, 0.0, -1.0]), poke_m, speed=pp.cfg.poke_speed, threshold=pp.cfg.contact_threshold)
    if not out.success:
        return out
    X0, drag, stop = press_and_slide(r, direction, distance, press, speed, arrive=arrive)
    moved = float((r.tcp().pos - X0.pos)[:2] @ direction[:2])
    r.hold()
    retreat(r, 0.05, direction=np.array([0.0, 0.0, 1.0]))  # (the hand left closed: ``recovery.recover`` opens it)
    tel = dict(slid_m=moved, drag_n=float(np.mean(drag)) if drag else 0.0, planned_m=distance, stopped=stop, **tel)
    if moved < least * distance:
        why = f" ({stop})" if stop else ""
        return Outcome.fail(Failure.BLOCKED, f"the hand slid {moved * 100:.1f} of {distance * 100:.1f} cm{why}", **tel)
    return Outcome.ok(**tel)


STALL_LAG = 0.03  # the hand this far behind its target [m] ...
STALL_S = 0.3  # ... and this long without moving on 2 mm has stalled [s]
PRESS_MARGIN = 60.0  # pressing this much harder than asked ends the slide [N]
DRAG_LIMIT = 2.5  # ... as does dragging with this many times the press sideways (friction 1.2
# on the press and the object's weight stays under it)


def press_and_slide(robot, direction: np.ndarray, distance: float, press: float, speed: float,
                    arrive: float | None = None, wait_s: float = 2.0):
    """Servo ``press`` [N] down the task frame's z while the target slides ``distance``
    [m] along ``direction`` (world) on a minimum-jerk profile; the start pose and the
    horizontal force felt at each step. ``arrive`` [m]: after the profile, hold its end
    up to ``wait_s`` more until the hand is that close to it (a hand dragging a heavy
    object lags its target by centimetres); else 0.2 s.

    The slide ends where the hand is, early, once it has stalled (``STALL_LAG`` behind
    its target and no progress for ``STALL_S``: the object or the arm is blocked) or the
    contact force exceeds the press by ``PRESS_MARGIN`` or ``DRAG_LIMIT`` times it
    sideways: pushing on would only wind the controller up (it pressed a blocked plate
    with 500 N and flung it). The third value says which ("stalled", "force limit", or
    "" when the slide ran its course)."""
    cc = robot.cartesian(force_gains("z"))
    X0 = cc.pose()
    T = distance / speed
    t0 = robot.t
    drag: list[float] = []
    track: deque[tuple[float, float]] = deque()  # (time, progress along direction), the last STALL_S
    state: dict[str, Any] = {"target": 0.0, "over": False, "frozen": None, "stop": ""}

    class _Slide:
        def __call__(self, sim):
            frozen = state["frozen"]
            if frozen is None:
                s, _ = min_jerk(min(1.0, (sim.t - t0) / T))
                state["target"] = s * distance
                cc.set_target(Pose(X0.pos + s * distance * direction, X0.quat), force=np.array([0, 0, press, 0, 0, 0.0]))
            tau = cc(sim)
            f = cc.measured_force(X0)
            drag.append(float(np.linalg.norm(f[:2])))
            state["over"] = f[2] > press + PRESS_MARGIN or drag[-1] > DRAG_LIMIT * press
            return tau

        def status(self):
            return cc.status()

    def progress() -> float:
        return float((robot.tcp().pos - X0.pos) @ direction)

    def stuck(io) -> bool:
        p, now = progress(), robot.t
        track.append((now, p))
        while len(track) > 1 and track[1][0] <= now - STALL_S:
            track.popleft()
        if state["over"]:
            state["stop"] = "force limit"
            return True
        if state["target"] - p > STALL_LAG and track[0][0] <= now - STALL_S and p - track[0][1] < 0.002:
            state["stop"] = "stalled"
            return True
        return False

    def freeze() -> None:  # hold the press where the hand is
        X = cc.pose()
        state["frozen"] = X
        cc.set_target(Pose(X.pos, X0.quat), force=np.array([0, 0, press, 0, 0, 0.0]))

    robot.arm = _Slide()
    ended = robot.run(T + 0.2, until=stuck)
    if not ended and arrive is not None:
        end = X0.pos + distance * direction
        robot.run(wait_s, until=lambda io: stuck(io) or float(np.linalg.norm((robot.tcp().pos - end)[:2])) < arrive)
    freeze()
    robot.run(0.1)
    return X0, drag, state["stop"]
