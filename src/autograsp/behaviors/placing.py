"""Carrying a held object to the bin and letting go: a drop pose over a free spot of the
bin, the transfer around what was seen (a slip watched on the way), the held check at
rest, a guarded descent, the release and its check."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from autograsp.behaviors.detectors import DRIFT_MASS, SlipMonitor, place_success, still_held
from autograsp.outcome import Failure, Outcome
from autograsp.primitives import place, retreat
from autograsp.primitives.cartesian_motion import move_straight
from autograsp.primitives.robot import G
from autograsp.spatial import Pose, quat_from_axis_angle, quat_to_mat, solid_spheres

if TYPE_CHECKING:
    from autograsp.behaviors.pick_config import GraspPlan
    from autograsp.behaviors.pick_place import PickPlace
    from autograsp.perception.scene import ObjectEstimate, ParseResult
    from autograsp.world.scene import BinSpec


def hang(pp: PickPlace, gp: GraspPlan) -> float:
    """How far the held object reaches below the tcp [m]: as far as the grasp was above
    the table it stood on, or as the grasp knows (``Grasp.info["hang_m"]``: a flat object
    taken by its rim with the hand tilted down turns into the pads' plane)."""
    return float(gp.grasp.info.get("hang_m", gp.grasp.X_WG.pos[2] - pp.view().table_z))


def _rz(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def drop_q(pp: PickPlace, gp: GraspPlan, offset: np.ndarray | None = None,
           stand: Stand | None = None) -> np.ndarray | None:
    """A configuration above the bin that puts the held object's centre over a drop spot,
    its long axis along the bin's longer side, high enough that what hangs below the hand
    clears the rim; None without a bin or an IK solution clear of the furniture.
    ``offset``: where the held object's weight acts from the tcp, horizontally (world)
    [m], as measured (``held_offset``), rather than where the estimate and the grasp put
    it; ``stand``: the object is to be stood at one end of the bin's longer side and
    tipped along it (``standing``)."""
    b = pp.scene.bin
    if b is None:
        return None
    top = pp.scene.table.top_z + b.size[2]
    obj, X_WG = gp.target, gp.grasp.X_WG
    R_now = pp.robot.tcp().rotation
    # Where the object is in the hand (from the estimate and the grasp it was taken by).
    centre, ext = held_box(obj, gp.grasp.info)
    c_G = X_WG.rotation.T @ (centre - X_WG.pos)
    a_G = X_WG.rotation.T @ obj.pose.rotation[:, int(np.argmax(ext[:2]))]
    if offset is not None:
        c_G = R_now.T @ np.append(offset, 0.0)
        # Held by its rim and tilted with the hand, it falls flat along the approach when
        # let go: the approach along the bin's longer side.
        a_G = R_now.T @ np.append(R_now[:2, 2], 0.0)
    size = np.array(b.size[:2]) - 2 * b.wall
    long_side = np.eye(3)[int(np.argmax(size))]
    # The open hand, lowered in, stays off the walls (a gripper opened against one wedged
    # a finger 4 mm into it).
    room = np.maximum(size / 2 - (pp.hand.max_opening / 2 + 0.035), 0.0)
    view = pp.view()
    seen = seen_in_bin(view, b, view.table_z, exclude=obj)
    centre_b = np.array(b.center[:2], dtype=float)
    across = float(np.max(ext[:2]))
    q0 = pp.robot.q()
    targets = []
    if stand is not None:
        # Stood at one end of the bin's longer side, to fall along it to the other when
        # tipped (``lay_down``; stood in the middle, a 22 cm plate fell onto the wall and
        # rested on it, over the rim; a cracker box left standing was knocked out of the
        # bin by the next object put in).
        z = top + max(0.12, stand.height, hang(pp, gp)) + 0.05
        f = R_now @ stand.fall_T
        for sign in (1.0, -1.0):
            d = sign * long_side[:2]
            R = _rz(float(np.arctan2(d[1], d[0]) - np.arctan2(f[1], f[0]))) @ R_now
            # Where it lies once fallen (its extent along the fall, then its height) is
            # centred along the bin: stood with its centre half its height before the middle.
            xy = centre_b - d * stand.height / 2 - (R @ c_G)[:2]
            targets.append(Pose.from_pos_mat(np.array([xy[0], xy[1], z]), R))
        pp.dropped.append(centre_b)
    else:
        spot = drop_spot(centre_b, size, across, room, pp.dropped, seen)
        pp.dropped.append(spot)
        z = top + max(0.12, hang(pp, gp) + 0.05)
        yaws = np.radians(np.arange(0, 360, 45))
        if offset is not None:  # (and those that turn it exactly along)
            a_W = R_now @ a_G
            turn = float(np.arctan2(long_side[1], long_side[0]) - np.arctan2(a_W[1], a_W[0]))
            yaws = np.concatenate([np.mod([turn, turn + np.pi], 2 * np.pi), yaws])
        yaws = np.where(yaws > np.pi, yaws - 2 * np.pi, yaws)
        # Long axis along the bin's longer side first, then the least wrist turn.
        order = sorted(yaws, key=lambda y: (-round(abs((_rz(y) @ R_now @ a_G) @ long_side), 1), abs(y)))
        for yaw in order:
            R = _rz(yaw) @ R_now
            xy = spot - (R @ c_G)[:2]
            targets.append(Pose.from_pos_mat(np.array([xy[0], xy[1], z]), R))
    first = None
    for X in targets:
        r = pp.robot.ik.solve(X, q0, pp.rng, restarts=6)
        if r.success and not pp.transfer.furniture.in_collision(r.q):
            first = r.q
            break
    if first is None or branch_jump(first, q0) <= BRANCH_JUMP:
        return first
    # A random restart's solution on another branch: the arm swung up over itself on the
    # way (an iiwa's shoulder and elbow turned 2 rad, and the object flew off). From the
    # current configuration alone, given the iterations to get there, it stays on its branch.
    for X in targets:
        r = pp.robot.ik.solve(X, q0, None, max_iter=300)
        if r.success and branch_jump(r.q, q0) <= BRANCH_JUMP and not pp.transfer.furniture.in_collision(r.q):
            return r.q
    return first


HANGS = 0.3  # of its width: a rim-held object's weight acting this close to the tcp, it hangs below the hand


def hangs(gp: GraspPlan, offset: np.ndarray) -> bool:
    """Whether a rim-held object hangs below the hand (its weight acting within ``HANGS``
    of its width of the tcp, ``offset`` from ``held_offset``) rather than held out level
    or tilted with the hand."""
    return float(np.linalg.norm(offset)) < HANGS * float(np.max(held_box(gp.target, gp.grasp.info)[1][:2]))


def held_offset(r, average: float = 0.2) -> np.ndarray | None:
    """Where the held object's weight acts from the tcp, horizontally (world x, y) [m]:
    the wrist's moment about its sensor over the vertical force, averaged over
    ``average`` [s] held still; None where the wrist carries less than ``MIN_WEIGHED``
    (nothing to tell by)."""
    readings: list[np.ndarray] = []

    def read(io) -> bool:
        readings.append(r.wrench())
        return False

    r.run(average, until=read)
    w = np.mean(readings, axis=0)
    if w[2] < MIN_WEIGHED * G:
        return None
    m = r.model
    m.set_state(r.io.sensed_qpos())
    m.kinematics()
    p_S = m.data.site_xpos[m.ft_site]
    # The hand holds the weight up (0, 0, F) at the centre: the moment about the sensor
    # is r x F = (r_y F, -r_x F, 0).
    return np.array([p_S[0] - w[4] / w[2], p_S[1] + w[3] / w[2]]) - r.tcp().pos[:2]


MIN_WEIGHED = 0.05  # [kg]


def rim_held(gp: GraspPlan) -> bool:
    """Whether the grasp holds a flat object by its rim (a slid plate's or book's overhang,
    ``Grasp.info["hang_m"]``): it turns in the pads about the rim's tangent and hangs below
    the hand, as far as it is wide (a 0.77 kg plate did, at the hand's firmest grip)."""
    return "hang_m" in gp.grasp.info


@dataclass(frozen=True)
class Stand:
    """How a held object is stood on the bin's floor to be tipped over (``standing``)."""

    height: float  # [m] it stands this tall
    narrow: float  # [m] its extent along its fall
    fall_T: np.ndarray  # the way it falls, in the tcp frame (horizontal)
    grip: float  # [m] the tcp over its lower end


ROUND = 1.2  # its footprint no longer one way than this over the other, an object falls any way
TALL = 2.0  # of the bin's depth: an object taken from above standing taller than this is laid down
STAND_MARGIN = 0.015  # [m] at least, each end, between the bin's walls and where a stood object lies once fallen


def standing(pp: PickPlace, gp: GraspPlan, offset: np.ndarray | None) -> Stand | None:
    """Whether the held object is stood in the bin and tipped over rather than set down
    as it hangs: a rim-held one that hangs below the hand (``hangs``, from the measured
    ``offset``), which falls across the approach; or one taken from above that stands
    taller than ``TALL`` of the bin's depth (a cracker box: left standing, the next
    object put in knocked it over the wall), which falls across its narrower side. Either
    where it fits lying along the bin's longer side; else None."""
    b = pp.scene.bin
    if b is None:
        return None
    R = pp.robot.tcp().rotation
    obj, g = gp.target, gp.grasp
    ext = held_box(obj, g.info)[1]
    # Stood by one wall, it falls about its far edge: its extent along the fall and its
    # height lie between the walls.
    length = float(np.max(np.array(b.size[:2]) - 2 * b.wall)) - 2 * STAND_MARGIN
    if offset is not None:
        across = float(np.max(ext[:2]))
        if not hangs(gp, offset) or across > length:
            return None
        return Stand(across, 0.0, R.T @ np.append(R[:2, 0], 0.0), across)
    height = float(np.abs(obj.pose.rotation[2]) @ ext)
    k = int(np.argmin(ext[:2]))
    narrow = float(ext[k])
    if float(g.approach[2]) > -0.7 or height < TALL * b.size[2] or height + narrow > length:
        return None
    fall = obj.pose.rotation[:, k]
    if float(ext[1 - k]) < ROUND * narrow:
        # Round (a bottle): it falls any way; the way the wrist need not turn for (turned
        # to the estimate's arbitrary axis, a gripper's bottle slipped on the swing).
        long_side = np.eye(3)[int(np.argmax(np.array(b.size[:2])))]
        return Stand(height, narrow, R.T @ long_side, hang(pp, gp))
    return Stand(height, narrow, g.X_WG.rotation.T @ fall, hang(pp, gp))


TIP_DEG = 25.0  # [deg] the hand turns what it stood on the bin's floor about its far lower edge
UNLOAD_M = 0.004  # [m] the hand rises before tipping what it set down
STANDS = 0.5  # set down with the tcp less than this much of its grip height over the floor, it did not stand


def lay_down(pp: PickPlace, stand: Stand, floor_z: float) -> Outcome:
    """Tip an object set down standing on the bin's floor (``standing``; the tcp more
    than ``STANDS`` of its grip over ``floor_z``: a box taken at its middle is held 10 cm
    over its lower end) along the bin's longer side towards its middle, so that it falls
    flat when let go rather than back onto a wall or stays standing to be knocked out:
    the hand turns ``TIP_DEG`` about the object's lower edge on that side (a box held
    firmly, pushed over by the hand moving along, was held upright and dragged on the
    floor, 2.6 cm and 12 N). Nothing where it was set down lower (held level)."""
    r = pp.robot
    b = pp.scene.bin
    X = r.tcp()
    if b is None or X.pos[2] - floor_z < STANDS * stand.grip:
        return Outcome.ok(stood=False)
    size = np.array(b.size[:2]) - 2 * b.wall
    h = np.append(np.eye(2)[int(np.argmax(size))], 0.0)
    if float((np.asarray(b.center[:2]) - X.pos[:2]) @ h[:2]) < 0:
        h = -h
    # Off the floor it was set down on to just resting on it (pressed, its rim dragged
    # on the floor and the push stopped at once), then turned over its edge.
    move_straight(r, Pose(X.pos + np.array([0.0, 0.0, UNLOAD_M]), X.quat), speed=pp.cfg.lower_speed)
    X = r.tcp()
    w0 = r.wrench()[:3].copy()

    def pushed(io) -> str:
        f = float(np.linalg.norm(r.wrench()[:3] - w0))
        return f"contact: {f:.1f} N" if f > 3 * pp.cfg.contact_threshold else ""

    pivot = np.append(X.pos[:2] + 0.5 * stand.narrow * h[:2], floor_z)
    axis = np.cross(np.array([0.0, 0.0, 1.0]), h)  # turning about it takes the top along h
    out = Outcome.ok()
    for k in range(1, TIP_STEPS + 1):
        Rk = quat_to_mat(quat_from_axis_angle(axis, np.radians(TIP_DEG) * k / TIP_STEPS))
        out = move_straight(r, Pose.from_pos_mat(pivot + Rk @ (X.pos - pivot), Rk @ X.rotation),
                            speed=pp.cfg.lower_speed, guard=pushed)
        if not out.success:
            break
    return Outcome.ok(stood=True, tipped_m=round(float(np.linalg.norm(r.tcp().pos - X.pos)), 3),
                      tip=str(out.failure or ""))


TIP_STEPS = 5


def seen_in_bin(view: ParseResult, b: BinSpec, table_z: float, exclude: ObjectEstimate | None = None) -> np.ndarray:
    """What the last look saw in the bin (the estimates of what lies there and the points
    no shape explains) more than ``IN_BIN_MIN`` above its floor and 1 cm or more inside its
    walls (not their tops): (x, y, height above the table) [m]. ``exclude``: the object in
    the hand, seen where it lay."""
    parts = [np.asarray(o.points, dtype=float).reshape(-1, 3) for o in view.objects if o is not exclude]
    P = np.vstack(parts + [np.asarray(view.obstacles, dtype=float).reshape(-1, 3)])
    half = np.array(b.size[:2]) / 2 - b.wall - 0.01
    inside = np.all(np.abs(P[:, :2] - np.array(b.center)) < half, axis=1) & (P[:, 2] - table_z > b.wall + IN_BIN_MIN)
    out = P[inside].copy()
    out[:, 2] -= table_z
    return out


IN_BIN_MIN = 0.01  # [m] lower than this over the bin's floor is the floor (under depth noise)
SURFACE_STEP = 0.02  # [m] surfaces under a drop spot are compared in steps of this


def drop_spot(centre: np.ndarray, size: np.ndarray, footprint: float, room: np.ndarray,
              dropped: list[np.ndarray], seen: np.ndarray | None = None) -> np.ndarray:
    """Where in the bin (inner ``size``, round ``centre``) the next object's centre goes: of
    its quarters' middles (then its sides'), the one over the lowest surface seen there
    (``seen``: points in the bin, (x, y, height), ``seen_in_bin``; the highest within the
    object's ``footprint`` and 1.5 cm round it, compared in ``SURFACE_STEP``s), of those
    the spot farthest from every spot dropped on before (``dropped``, this behaviour's
    own), as far off the middle as half a quarter less half the ``footprint`` (its largest
    extent across; a large one goes to the middle, where it lands over the others rather
    than tipping them over the rim) and the hand's ``room`` (how far off the middle it may
    be lowered) allow. (Taking turns over the quarters by the count of successes, with the
    spread bounded by the object's height, a standing can went to the middle, a cylinder
    after it too, stood balanced on the can, and fell out of the bin at the next drop. By
    the earlier drops alone, a sphere went onto a book that lay tilted higher than the
    bin's rim, and rolled off it over the wall.)"""
    reach = np.minimum(np.maximum(size / 4 - footprint / 2, 0.0), room)
    spots = [centre + reach * np.array(d) for d in ((1, 1), (-1, -1), (1, -1), (-1, 1), (1, 0), (-1, 0), (0, 1), (0, -1))]
    far = [min((float(np.linalg.norm(p - d)) for d in dropped), default=0.0) for p in spots]
    under = [0.0] * len(spots)
    if seen is not None and len(seen):
        S = np.asarray(seen, dtype=float)
        for i, p in enumerate(spots):
            near = np.linalg.norm(S[:, :2] - p, axis=1) <= footprint / 2 + 0.015
            under[i] = float(np.max(S[near, 2])) if np.any(near) else 0.0
    key = [(round(u / SURFACE_STEP), -round(f, 4)) for u, f in zip(under, far)]
    return spots[min(range(len(spots)), key=lambda i: key[i])]  # (the first of equals)


BRANCH_JUMP = 1.5  # [rad] the most a joint between the first and the last may turn on the way to the bin


def branch_jump(q: np.ndarray, q0: np.ndarray) -> float:
    """The largest turn of the joints between the first (which turns the arm towards the
    bin) and the last (the tool's roll) from ``q0`` to ``q``: large when ``q`` is on
    another branch of the arm's inverse kinematics."""
    return float(np.max(np.abs(np.asarray(q)[1:-1] - np.asarray(q0)[1:-1])))


def lower(pp: PickPlace, gp: GraspPlan, down_to: float = 0.03) -> Outcome:
    """Lower the object into the bin until it is ``down_to`` [m] over the table (the
    object hangs as far below the tcp as the grasp was above the table; the floor is
    the bin's wall thick: nearly touching it) or touches anything first, so that it is
    set down rather than dropped and bounces out; ``down_to`` < 0: until it touches."""
    r = pp.robot
    X = r.tcp()
    z = pp.view().table_z + hang(pp, gp) + down_to
    if X.pos[2] - z < 0.01:
        return Outcome.ok()
    w0 = r.wrench()[:3].copy()

    def touched(io) -> str:
        f = float(np.linalg.norm(r.wrench()[:3] - w0))
        return f"contact: {f:.1f} N" if f > pp.cfg.contact_threshold else ""

    return move_straight(r, Pose(np.array([X.pos[0], X.pos[1], z]), X.quat), speed=pp.cfg.lower_speed, guard=touched)


def held_box(obj: ObjectEstimate, info: dict | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The held object's centre (world) and extents (along ``obj``'s axes) [m]: the
    estimate's, or the grasp's ``info`` where it knows them better (``object_centre``,
    ``object_extents``: a plate slid over the table's edge, half of it out of the head
    camera's sight, caught the bin's wall on the carry planned with the half seen)."""
    info = info or {}
    centre = np.asarray(info.get("object_centre", obj.pose.pos), dtype=float)
    extents = np.maximum(np.asarray(info.get("object_extents", obj.extents), dtype=float), obj.extents)
    return centre, extents


def held_spheres(obj: ObjectEstimate, moved: np.ndarray, info: dict | None = None) -> tuple[np.ndarray, float]:
    """Spheres that hold all of the held object's box (``held_box``; world centres, one
    radius), moved by ``moved`` [m] with the hand since it closed (the lift)."""
    centre, extents = held_box(obj, info)
    local, radius = solid_spheres("box", 0.5 * extents, cover=True)
    return centre + local @ obj.pose.rotation.T + np.asarray(moved, dtype=float), radius


def carry_and_place(pp: PickPlace, gp: GraspPlan, held: dict) -> Outcome:
    """Carry the held object over the bin, check it is still held, set it down, let go,
    back off and check it let go (``held`` gains ``released`` and ``release_weighed``)."""
    r = pp.robot
    offset = held_offset(r) if rim_held(gp) else None
    stand = standing(pp, gp, offset)
    q = drop_q(pp, gp, offset, stand)
    if q is None and stand is not None:  # no way to stand it by a wall: set down as it hangs
        pp.dropped.pop()
        stand = None
        q = drop_q(pp, gp, offset)
    if q is None:
        if pp.scene.bin is None:
            return Outcome.fail(Failure.NO_BIN, "the scene has no bin to place into", final=True)
        return Outcome.fail(Failure.NO_PLACE, "no pose above the bin reaches it", final=True)
    # Around everything seen except the object now in the hand, which the planner carries
    # as spheres on the hand (a book held by its end sweeps 20 cm round the fingers); where
    # no way is found with it (its seen box larger than it is), without it.
    view = pp.view()
    k = next(i for i, o in enumerate(view.objects) if o is gp.target)
    field = pp.transfer.field(view, exclude=(k,))
    planner = pp.transfer.planner
    centres, radius = held_spheres(gp.target, r.tcp().pos - np.asarray(held["closed_at"], dtype=float), gp.grasp.info)
    planner.holding(centres, radius, r.q())
    try:
        pp.transfer.around(field)
        out = pp.transfer.goto(q, guard=SlipMonitor(r))
    finally:
        planner.holding(None)
    if out.is_(Failure.NO_PATH):
        pp.transfer.around(field)
        out = pp.transfer.goto(q, guard=SlipMonitor(r))
    if not out.success:
        return out
    ok, why, loaded = still_held(r, held["mass_kg"], light=held["light"])
    if not ok:
        return Outcome.fail(why, **out.telemetry)
    mass = held["mass_kg"]
    if mass < DRIFT_MASS:
        loaded = None  # lighter than the wrist's drift over the release: not weighed
    # (Lowered, the object may rest on the bin's floor: the reading before lowering is the
    # loaded one.)
    lower(pp, gp, 0.03 if stand is None else -0.03)
    if stand is not None:
        held.update(lay_down(pp, stand, pp.view().table_z + pp.scene.bin.wall).telemetry)
    place(r, on_open=lambda: pp.observer("opened", {}))
    # Judged with the hand free in the air again: an object caught on a finger comes up
    # with it. Straight up out of the bin, brushing its wall if a finger opened against it
    # (a gripper lowered by a wall read 26 N of friction and stopped there).
    retreat(r, 0.1, direction=np.array([0.0, 0.0, 1.0]), collision_force=60.0)
    ok, why = place_success(r, mass, loaded)
    held["released"] = ok
    held["release_weighed"] = loaded is not None
    pp.observer("released", dict(released=ok))
    if not ok:
        return Outcome.fail(why, **out.telemetry)
    return Outcome.ok(**out.telemetry)
