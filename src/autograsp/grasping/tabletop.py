"""Grasp candidates for an object resting on a table: the parametric grasps on its
estimated primitive (an unknown shape's oriented bounding box), both finger sides,
approaches within ``max_tilt`` of straight down (tall objects also from the side), each
placed at the hand's grasp depth against the table. Shared by the pick behaviour and
the benchmarks, so both judge the same candidates.

Flat objects slip between the three-finger hand's two side-by-side fingers when the thumb
pushes them (a brick: their inner edges are 3 cm apart) or out from under its curling
fingertips (a screwdriver): for flat objects with a narrow side the hand pinches instead,
the two fingers turned to face each other (``pinch``).

Low objects wider than the hand opens (a book, 13-17 cm) are spanned: the three-finger
hand's fingers bent back as far as they go (``span``, 20 cm between the fingertip pads)
with the fingertips at the table either side (poked down to it, then backed off 1 cm),
closing on the object's sides from the table up.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from autograsp.grasping.parametric import Grasp, GraspKind, ParametricPlanner
from autograsp.grasping.ranking import mass_centre
from autograsp.spatial import Pose, quat_from_yaw


def flip(g: Grasp) -> Grasp:
    """The same grasp rotated half a turn about its approach (fingers swapped)."""
    F = np.diag([-1.0, -1.0, 1.0])
    return replace(g, X_WG=Pose.from_pos_mat(g.X_WG.pos, g.X_WG.rotation @ F),
                   X_OG=Pose.from_pos_mat(g.X_OG.pos, g.X_OG.rotation @ F), provenance=g.provenance + "/flipped")


PINCH_MAX_NARROW = 0.045  # [m] flat objects at most this wide on their narrow side are pinched
# Thinner than ``THIN_HEIGHT``, up to ``PINCH_MAX_NARROW_THIN``: a 4 mm plate or ring 5-6 cm
# across, taken with the regular flat grasp, has the curling fingertips pass over its edge.
THIN_HEIGHT = 0.012  # [m]
PINCH_MAX_NARROW_THIN = 0.062  # [m]
PINCH_MAX_WIDTH = 0.06  # [m] the pinching fingertips open about 8 cm apart
PINCH_ENDS_MAX_WIDTH = 0.04  # [m] end to end: bricks only
# The three-finger hand's two side fingers: their inner edges 1.5 cm either side of the
# tcp's y-z plane (three_finger.xml). Off the object's centre along the tcp's x, one of
# them leaves the object and the thumb turns it into the gap between them; each must
# overlap it by ``PAIR_OVERLAP``.
PAIR_INNER = 0.015
PAIR_OVERLAP = 0.005
# Each side finger must reach this far onto the object for the hand's regular grasp to
# hold it (a 29 mm T profile, both fingers beside it: closed on nothing; a 38 mm U
# profile, each 4 mm on it: held).
STRADDLE_OVERLAP = 0.002
SPAN_MAX_HEIGHT = 0.075  # [m] objects at most this high may be spanned from the table up (a fallen cracker box, 6 cm,
# and a 7 cm box 15 cm wide: 6 of 6 each, where at 5 cm they had no grasp)
SPAN_MAX_TILT = np.radians(10.0)  # spanned from straight above: every fingertip on the table
SPAN_CLEARANCE = 0.02  # [m] the span preshape opens this much wider than the object


SMALL_YAWS = np.radians([30.0, -30.0])  # [rad] a small object's pinches also turned this much
PITCHES = np.radians([20.0, 35.0])  # [rad] the tilts of a box grasp's pitched variants


def pitch(g: Grasp, angle: float) -> Grasp:
    """The grasp turned ``angle`` about its closing axis (the tcp's y) at the same tcp."""
    c, s = np.cos(angle), np.sin(angle)
    Ry = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    R_W, R_O = g.X_WG.rotation @ Ry, g.X_OG.rotation @ Ry
    return replace(g, X_WG=Pose.from_pos_mat(g.X_WG.pos, R_W), X_OG=Pose.from_pos_mat(g.X_OG.pos, R_O),
                   approach=R_W[:, 2], provenance=g.provenance + f"/pitch{np.degrees(angle):+.0f}")


def pinch(g: Grasp, offset: float) -> Grasp:
    """The two-finger pinch of a grasp: the hand turned a quarter about the approach, so
    the pinching fingers (which close along the tcp's x) close across the grasp's closing
    direction, and moved so that they meet (``offset`` along the tcp's y) where the grasp
    centre was."""
    Q = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # new x = old y
    R_W, R_O = g.X_WG.rotation @ Q, g.X_OG.rotation @ Q
    return replace(g, X_WG=Pose.from_pos_mat(g.X_WG.pos - offset * R_W[:, 1], R_W),
                   X_OG=Pose.from_pos_mat(g.X_OG.pos - offset * R_O[:, 1], R_O),
                   provenance=g.provenance + "/pinch", kind=GraspKind.PINCH, centre_W=g.X_WG.pos)


def candidates(planner: ParametricPlanner, obj, table_z: float, max_tilt: float = np.radians(35),
               side_grasp_height: float = 0.12, flat_height: float = 0.03,
               crown: float | None = None, extra: list[Grasp] | None = None,
               parametric: bool = True, pitched: bool = False) -> tuple[list[Grasp], bool]:
    """Candidates on the estimate ``obj`` (``perception.scene.ObjectEstimate``) and whether
    it is flat (lower than ``flat_height``: the flat-tool recipe). A hand with a pinch
    pinches flat objects (at most ``PINCH_MAX_NARROW`` across their narrow side), from
    above, across that side. ``crown``: the height of the highest part of the object over
    its footprint that the estimate leaves out (a bottle's neck; ``ParseResult.crown``),
    which the palm and the pre-grasp stay above. ``extra``: more raw grasps (tcp where the
    fingers meet, as the parametric planner gives them: antipodal ones on the cloud,
    ``grasping.cloud``), placed by the same rules; ``parametric`` False: those alone.
    ``pitched``: every shape's straight-down grasps also tilted 20 and 35 deg about their
    closing axis (a box's always are)."""
    shape, params = obj.shape, obj.params
    if shape == "unknown":  # no primitive fits: grasp its bounding box
        shape, params = "box", {"size": np.asarray(obj.extents, dtype=float)}
    grasps = planner.plan(shape, params, obj.pose) if parametric else []
    grasps = grasps + [flip(g) for g in grasps]
    if shape == "box":
        grasps = grasps + at_mass_centre(grasps, obj)
    grasps = grasps + list(extra or [])
    if (shape == "box" or pitched) and shape != "sphere" and float(obj.extents[2]) >= flat_height:
        # A box's top is grasped from straight above only; tilted about the closing axis
        # too, the fingers stay on the same faces and a box near the robot's base, where
        # the straight-down pre-grasps have no IK, is in reach. Other shapes' straight-down
        # grasps are pitched on request (``pitched``: where none of the others can be
        # executed; an iiwa's joint 4 turns 120 deg, and straight down it reaches nothing
        # within 35 cm of its base). A sphere's grasps come at latitudes of their own.
        grasps = grasps + [p for g in grasps if g.approach[2] < -0.99 for a in PITCHES for p in (pitch(g, a), pitch(g, -a))]
    height = float(obj.pose.pos[2] + obj.extents[2] / 2 - table_z)
    top = obj.pose.pos[2] + obj.extents[2] / 2
    crown = max(top, crown if crown is not None else top)
    out = []
    cos_max = np.cos(max_tilt)
    tall = height > side_grasp_height
    flat = height < flat_height
    narrow_max = PINCH_MAX_NARROW_THIN if height < THIN_HEIGHT else PINCH_MAX_NARROW
    pinching = (planner.hand.pinch_offset is not None and flat
                and float(np.min(obj.extents[:2])) <= narrow_max)
    # Spanned only when the regular opening takes neither side: a part of a long object
    # (a hammer seen as its 12 cm head) spanned end to end swings out of the span.
    too_wide = float(np.min(obj.extents[:2])) + planner.clearance > planner.hand.max_opening
    if parametric and planner.hand.span_opening is not None and height <= SPAN_MAX_HEIGHT and too_wide:
        grasps = grasps + spans(planner, shape, params, obj.pose, table_z, top)
    for g in grasps:
        if g.kind is GraspKind.SPAN:
            out.append(g)
            continue
        side = abs(g.approach[2]) < 0.1
        if -g.approach[2] < cos_max and not (tall and side):
            continue
        if side:
            # From the side (tall objects): the fingers at the middle, above the table.
            z = max(obj.pose.pos[2], table_z + 0.06)
            out.append(replace(g, X_WG=Pose(np.array([g.X_WG.pos[0], g.X_WG.pos[1], z]), g.X_WG.quat),
                               pregrasp_offset=0.08))
            continue
        # The hand's grasp depth (its closure signature against the table): a gripper's
        # pads under the top, their ends clear of the table; a tendon hand's fingertip pads
        # at the object's middle, the finger ends clear while they sweep closed, the palm
        # above the top. Flat objects: the poke finds the table.
        if "depth_below_top" in g.info:  # a wall's pinch under its rim (``grasping.cloud.wall_grasps``)
            z = float(g.info["top_z"]) - float(g.info["depth_below_top"])
        else:
            z = grasp_height(planner.hand, float(obj.pose.pos[2]), float(top), table_z, float(crown))
        pos = g.X_WG.pos + g.approach * ((z - g.X_WG.pos[2]) / g.approach[2])
        g = replace(g, X_WG=Pose(pos, g.X_WG.quat), pregrasp_offset=0.05 + max(0.0, crown - z))
        if pinching:
            # Across the object's narrow side; at its ends only as a fallback (pinched
            # there, a brick pivots up out of the fingertips more often), for a brick whose
            # narrow side faces a wall the fingers cannot reach behind.
            offset = float(planner.hand.pinch_offset or 0.0)
            if g.width <= min(PINCH_MAX_WIDTH, 1.25 * float(np.min(obj.extents[:2])) + 0.002):
                out.append(pinch(g, offset))
            elif g.width <= PINCH_ENDS_MAX_WIDTH:
                out.append(replace(pinch(g, offset), fallback=True))
            if g.approach[2] < -0.99 and float(np.max(obj.extents[:2])) <= PINCH_ENDS_MAX_WIDTH:
                # Small all round (a nut): pinched from any side, so also turned 30 deg
                # either way, as fallbacks; near the arm's base, where the pinch's wrist
                # (4 cm beside the fingers) must be, one of four yaws had no straight lift.
                out += [replace(pinch(y, offset), fallback=True) for a in SMALL_YAWS for y in (_yawed(g, obj, a),)
                        if y.width <= PINCH_ENDS_MAX_WIDTH]
            continue
        # Where the object is narrower along the tcp's x than the three-finger hand's side
        # fingers reach, both pass beside it and the thumb pushes it into the gap between
        # them (a T profile 15 mm across closed end to end, or one 29 x 16 mm either way:
        # closed on nothing): that grasp after the others, and its pinch first.
        straddled = planner.hand.paired_fingers and not flat and _straddled(g, obj)
        out.append(replace(g, kind=GraspKind.FLAT) if flat else replace(g, fallback=True) if straddled else g)
        if planner.hand.pinch_offset is not None and g.approach[2] < -0.99 and g.width <= PINCH_MAX_WIDTH:
            # The pinch as a fallback for small objects against a wall: its fingers close
            # in one line, the palm on the open side, where the regular grasp puts a
            # finger or the thumb into the wall.
            out.append(replace(pinch(g, planner.hand.pinch_offset), fallback=not straddled))
    if planner.hand.paired_fingers:
        out = [g for g in out if g.kind in (GraspKind.PINCH, GraspKind.SPAN) or _pair_on(g, obj)]
    return out, flat


# A round footprint's box turned to an obstacle is at most this much larger (a bottle's
# seen cloud: 1.16); any rectangle's, turned by t, is at least 1 + sin(2 t) (1.34 at 10 deg).
TURN_SLACK = 1.25
# Smaller across than this, nothing is re-boxed (a 2.7 cm brick's few points say little of its
# footprint's shape, and its pinches are turned 30 deg either way already).
TURN_MIN_SIZE = 0.04  # [m]
TURN_MIN = np.radians(10.0)  # [rad] turned less than this from the estimate's own sides: nothing new


def turned_to(obj, facing: np.ndarray, slack: float = TURN_SLACK):
    """The estimate ``obj`` (a box or an unknown shape, upright) boxed anew with its x axis
    along the horizontal ``facing`` (the direction to an obstacle beside it): the bounding
    box of its points in that frame, about the same centre, scaled as the fitted box is to
    its points in its own. Only where that box's footprint is at most ``slack`` times as
    large as the fitted box's (a round footprint, a bottle's, whose fitted box's yaw is the
    noise's): a box turned to the obstacle's face, the hand's narrow side towards it, has
    grasps across it that fit beside the obstacle. None where it is larger (a box not square
    to the obstacle: closed across its corners it turns), or turned less than ``TURN_MIN``
    from the fitted box's sides."""
    if obj.shape not in ("box", "unknown") or abs(float(obj.pose.rotation[2, 2])) < 0.99 \
            or float(np.max(obj.extents[:2])) < TURN_MIN_SIZE:
        return None
    P = np.asarray(obj.points, dtype=float)
    if len(P) < 10:
        return None
    yaw = float(np.arctan2(facing[1], facing[0]))
    x0 = obj.pose.rotation[:, 0]
    turn = (yaw - float(np.arctan2(x0[1], x0[0]))) % (np.pi / 2)
    if min(turn, np.pi / 2 - turn) < TURN_MIN:
        return None
    own = np.ptp((P - obj.pose.pos) @ obj.pose.rotation[:, :2], axis=0)
    R = Pose(obj.pose.pos, quat_from_yaw(yaw)).rotation
    new = np.ptp((P - obj.pose.pos) @ R[:, :2], axis=0)
    if float(np.prod(new)) > slack * float(np.prod(own)) or float(np.min(own)) <= 0.0:
        return None
    ext_xy = new * (float(np.sum(obj.extents[:2])) / float(np.sum(own)))
    ext = np.array([ext_xy[0], ext_xy[1], float(obj.extents[2])])
    return replace(obj, shape="box", params={"size": ext}, pose=Pose(obj.pose.pos, quat_from_yaw(yaw)), extents=ext)


MASS_OFFSET = 0.01  # [m] a box whose seen mass lies this far from its centre is also grasped over it


def at_mass_centre(grasps: list[Grasp], obj) -> list[Grasp]:
    """The straight-down ones of a box's ``grasps`` moved over the object's seen mass
    centre (``ranking.mass_centre``) where it lies ``MASS_OFFSET`` or more from the box's
    centre: a spatula's, 4-5 cm towards its blade; grasped flat at the box's centre, it
    turned out of the grip on the way to the bin."""
    off = mass_centre(obj)[:2] - obj.pose.pos[:2]
    if float(np.linalg.norm(off)) < MASS_OFFSET:
        return []
    d = np.array([off[0], off[1], 0.0])
    out = []
    for g in grasps:
        if g.approach[2] < -0.99:
            X = Pose(g.X_WG.pos + d, g.X_WG.quat)
            out.append(replace(g, X_WG=X, X_OG=obj.pose.inverse() @ X, provenance=g.provenance + "/at_mass"))
    return out


def grasp_height(hand, middle: float, top: float, table_z: float, crown: float | None = None) -> float:
    """The tcp's height in a grasp from above of an object with its middle and top at
    these heights [m] (``HandSpec`` or ``HandConfig``: ``depth_below_top``,
    ``tip_clearance``, ``palm_depth``); the palm stays above ``crown`` (default: the top)."""
    z = top - hand.depth_below_top if hand.depth_below_top is not None else middle
    z = max(z, table_z + hand.tip_clearance)
    return max(z, max(top, crown or top) - hand.palm_depth) if hand.palm_depth is not None else z


def _pair_on(g: Grasp, obj) -> bool:
    """Both of the three-finger hand's side fingers on the object: the grasp's offset from
    the object's centre along the tcp's x leaves each of them ``PAIR_OVERLAP`` on it (or
    the grasp is within that of the centre, on an object narrower than the pair)."""
    x = g.X_WG.rotation[:, 0]
    half = 0.5 * float(np.abs(obj.pose.rotation.T @ x) @ np.asarray(obj.extents, dtype=float))
    off = abs(float((g.X_WG.pos - obj.pose.pos) @ x))
    return off <= max(PAIR_OVERLAP, half - PAIR_INNER - PAIR_OVERLAP)


def _yawed(g: Grasp, obj, angle: float) -> Grasp:
    """Grasp ``g`` from above turned ``angle`` about the vertical through the object's
    centre, its width the object's extent across the new closing direction."""
    c, s = np.cos(angle), np.sin(angle)
    Rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    X_WG = Pose.from_pos_mat(obj.pose.pos + Rz @ (g.X_WG.pos - obj.pose.pos), Rz @ g.X_WG.rotation)
    y = obj.pose.rotation[:, :2].T @ X_WG.rotation[:, 1]
    X_OG = Pose.from_pos_mat(obj.pose.rotation.T @ (X_WG.pos - obj.pose.pos), obj.pose.rotation.T @ X_WG.rotation)
    return replace(g, X_WG=X_WG, X_OG=X_OG, width=float(np.abs(y) @ np.asarray(obj.extents[:2], dtype=float)),
                   provenance=g.provenance + f"/yaw{np.degrees(angle):+.0f}")


def _straddled(g: Grasp, obj) -> bool:
    """The three-finger hand's side fingers pass either side of the object: along the
    tcp's x, seen from above (a pitched grasp's fingers are as far apart over the table
    as its x leans), it is too short for each to overlap it by ``STRADDLE_OVERLAP``."""
    x = obj.pose.rotation[:, :2].T @ g.X_WG.rotation[:, 0]  # along the object's sides
    ext = float(np.abs(x) @ np.asarray(obj.extents[:2], dtype=float))
    return bool(ext < 2 * (PAIR_INNER + STRADDLE_OVERLAP) * float(np.linalg.norm(x)))


def spans(planner: ParametricPlanner, shape: str, params: dict, pose: Pose, table_z: float, top: float) -> list[Grasp]:
    """Span grasps on a low object too wide for the hand's regular opening: from straight
    above, the tcp at the table (the fingertips reach it there in the span preshape; the
    poke finds it), across widths up to the span opening."""
    hand = planner.hand
    wide = ParametricPlanner(replace(hand, max_opening=float(hand.span_opening or 0.0)), planner.count, planner.spacing,
                             planner.safe_edge, planner.angles, clearance=SPAN_CLEARANCE)
    grasps = wide.plan(shape, params, pose)
    out = []
    for g in grasps + [flip(g) for g in grasps]:
        if g.width + planner.clearance <= hand.max_opening or -g.approach[2] < np.cos(SPAN_MAX_TILT):
            continue
        pos = g.X_WG.pos + g.approach * ((table_z + 0.005 - g.X_WG.pos[2]) / g.approach[2])
        out.append(replace(g, X_WG=Pose(pos, g.X_WG.quat), pregrasp_offset=0.05 + max(0.0, top - pos[2]),
                           provenance=g.provenance + "/span", kind=GraspKind.SPAN))
    return out
