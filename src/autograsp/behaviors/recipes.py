"""Grasp recipes: the primitive sequence that executes a grasp, one class per
``GraspKind`` (seed 001 §3.6's force grasp and its flat-object variant, the pinch and
the span). A recipe forms the preshape, approaches from the pre-grasp and closes; the
pick behaviour plans, lifts, carries and checks around it. A new kind of grasp is a new
recipe registered in ``RECIPES``; the pick loop does not change.

  regular: tare, approach along the grasp's axis until the grasp pose or a touch, close
    with force.
  flat (lower than ``flat_height``; screwdrivers, hammers): tare, quickly to 2 cm short,
    poke until the fingers touch the table, close while servoing a downward force; on a
    sheet thinner than ``SHEET`` (a 2 mm coin) back off half its height and close gently
    without pressing.
  pinch (flat objects at most 4.5 cm across): the two side fingers facing each other, the
    thumb curled away; poke to the table, back off 1.5 mm, close the two fingers; on an
    object thinner than 1.2 cm (plates, pins, rings) gently (3 N), and from the narrow
    pinch pressing down; on a sheet, a tendon hand's fingertips creep shut on its rim
    from the table, held level over it (``primitives.creep_pinch``).
  span (low objects wider than the opening: books): the fingers bent back as far as they
    go; poke to the table, back off 1 cm, close on the object's sides from the table up.
  push_to_vertical (seed 004's skill: an object against a wall): approach from the open
    side towards the wall, push on until the object is pinned or the hand is as far as the
    wall allows, close (``skills.push_to_vertical``).
  push_to_horizontal (seed 004's skill: a round object): poke down until the fingertips
    are on the table, close pressing down, the fingertips swept along the table under it
    (``skills.push_to_horizontal``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from autograsp.errors import CommandError
from autograsp.grasping.parametric import Grasp, GraspKind
from autograsp.grasping.tabletop import THIN_HEIGHT
from autograsp.outcome import Failure, Outcome
from autograsp.primitives import force_grasp, poke
from autograsp.primitives.cartesian_motion import move_straight
from autograsp.primitives.creep_pinch import creep_pinch
from autograsp.primitives.robot import ContactDetector
from autograsp.robots.config import HandConfig
from autograsp.skills import push_to_vertical
from autograsp.spatial import Pose

if TYPE_CHECKING:
    from autograsp.behaviors.pick_config import GraspPlan, PickConfig
    from autograsp.primitives import Robot


def preshape(g: Grasp, hand: HandConfig) -> str:
    """The hand's preshape for a grasp (``robots.hands.PRESHAPES``)."""
    if g.kind is GraspKind.SPAN or g.info.get("span"):
        return "span"
    if g.kind is GraspKind.PINCH:
        return "pinch_narrow" if g.width <= hand.pinch_narrow_width else "pinch"
    return "open"


SHEET = 0.005  # [m] a flat object thinner than this is a sheet: a coin, a washer, a card


def sheet(gp: GraspPlan) -> bool:
    """Whether the target is a sheet (``SHEET``): pads closed on it from the table with
    their lower edges on the table, pressed down, tilt a 2 mm coin up between them (it
    dropped out on the lift, 2 of 16 coins); from half its height up, gently, they hold it
    flat by its rim."""
    return float(gp.target.extents[2]) < SHEET


def thin(gp: GraspPlan) -> bool:
    """Whether the target is thinner than ``grasping.tabletop.THIN_HEIGHT`` (plates,
    pins, rings: their edges below the fingertip pads' lower end)."""
    return float(gp.target.extents[2]) < THIN_HEIGHT


class Recipe:
    """Regular: approach until the grasp pose or a touch, close with the hand's force."""

    kind = GraspKind.REGULAR
    back_off = 0.0  # [m] off the table after the poke, before closing

    def open(self, robot: Robot, g: Grasp) -> Outcome:
        """Form the preshape; the fingers move while the arm goes to the pre-grasp."""
        key = preshape(g, robot.hand.config)
        robot.hand.open(pinch=key.startswith("pinch"), span=key == "span", narrow=key == "pinch_narrow")
        return Outcome.ok()

    def pokes(self, gp: GraspPlan) -> bool:
        """Whether the approach ends with a poke down to the table (flat objects, from above:
        a grasp on a flat object's overhang goes straight in, level or tilted down: there
        is no table under the fingers to poke for)."""
        return gp.flat and float(gp.grasp.approach[2]) < -0.5 and "overhang" not in gp.grasp.provenance

    def approach(self, robot: Robot, gp: GraspPlan, cfg: PickConfig) -> Outcome:
        # The hand is free at the pre-grasp. After the transfer the free approach reads at
        # most 0.7 N off this zero (the touch threshold is 4 N).
        robot.tare(settle=0.04, average=0.03)
        touch = ContactDetector(robot, cfg.contact_threshold)
        g = gp.grasp
        if not self.pokes(gp):
            out = move_straight(robot, g.X_WG, speed=cfg.approach_speed, guard=touch)
            if out.is_(Failure.CONTACT, Failure.TIMED_OUT):
                # Touched the object (or the table) early, or held a little short against
                # it: grasp from here, as seed 001 does.
                return Outcome.ok(touched=str(out.failure), **out.telemetry)
            return out
        # Quickly to 2 cm short of the grasp, then poke slowly along the approach until the
        # fingers touch the table (or the object): a fast touch bounces off.
        near = Pose(g.X_WG.pos - 0.02 * g.approach, g.X_WG.quat)
        out = move_straight(robot, near, speed=cfg.approach_speed, guard=touch)
        if not out.success and not out.is_(Failure.CONTACT, Failure.TIMED_OUT):
            return out
        if not out.is_(Failure.CONTACT):
            # (Stopped a little short, "timed_out", is held against something too: poke on.)
            out = poke(robot, g.approach, 0.05, speed=cfg.poke_speed, threshold=cfg.contact_threshold, tare=False)
            if not out.success:
                return out
        back = self.back_off_m(gp, cfg, robot.hand.config)
        if back:
            # Back off so that the fingertips sweep just over the table instead of dragging
            # on it.
            up = robot.tcp()
            move_straight(robot, Pose(up.pos - back * g.approach, up.quat), speed=0.05)
        return Outcome.ok(touched=True, **out.telemetry)

    def back_off_m(self, gp: GraspPlan, cfg: PickConfig, hand: HandConfig) -> float:
        return 0.0

    def force(self, robot: Robot, gp: GraspPlan, cfg: PickConfig) -> float:
        """The closing force [N] (per finger for a tendon hand): the configured one, or
        the hand's firmest for a grasp that says it holds the object far from its centre
        of mass (``info["firm"]``: a rim grasp on the overhang of a slid book, whose weight
        turned it out of the 20 N grip while carrying)."""
        if cfg.grip_force is not None:
            return cfg.grip_force
        hand = robot.hand.config
        if gp.grasp.info.get("firm") and hand.max_grip_force is not None:
            return hand.max_grip_force
        return hand.grip_force

    def presses(self, gp: GraspPlan, hand: HandConfig) -> bool:
        """Whether the hand servos a downward force while it closes."""
        return False

    def close(self, robot: Robot, gp: GraspPlan, cfg: PickConfig) -> Outcome:
        hand = robot.hand.config
        press = (cfg.press_force or hand.press_force) if self.presses(gp, hand) else 0.0
        out = force_grasp(robot, self.force(robot, gp, cfg), press=press, pinch=self.kind is GraspKind.PINCH)
        if out.is_(Failure.TIMED_OUT, Failure.EMPTY):
            # Still creeping round the object, or closed as far as on nothing (which a thin
            # handle allows too): the lift and the wrist's weight decide.
            return Outcome.ok(closed=str(out.failure), **out.telemetry)
        return out


class Flat(Recipe):
    """Flat: poke to the table, close while pressing down (seed 001 §3.6)."""

    kind = GraspKind.FLAT

    def presses(self, gp: GraspPlan, hand: HandConfig) -> bool:
        return gp.flat and not sheet(gp)

    def back_off_m(self, gp: GraspPlan, cfg: PickConfig, hand: HandConfig) -> float:
        return float(np.clip(0.5 * gp.target.extents[2], 0.0005, cfg.pinch_back_off)) if sheet(gp) else 0.0

    def force(self, robot: Robot, gp: GraspPlan, cfg: PickConfig) -> float:
        f = super().force(robot, gp, cfg)
        return min(f, cfg.pinch_narrow_force) if sheet(gp) else f


class Pinch(Recipe):
    """Pinch: poke to the table (flat objects), back off, close two fingers; the narrow
    pinch closes gently (at 8 N the tendons curl the distal phalanges and a 1 cm brick
    is met on its top edge and tips out)."""

    kind = GraspKind.PINCH

    @staticmethod
    def creeps(gp: GraspPlan, hand: HandConfig) -> bool:
        """A sheet pinched by a tendon hand with tactile pads: its fingertips creep shut on
        the rim from where the poke set them down (``primitives.creep_pinch``;
        force-closed, the pads rose over a 2 mm coin's rim in every one of 29 trials)."""
        return sheet(gp) and hand.driver == "tendon" and len(hand.touch_sensors) > 0

    def presses(self, gp: GraspPlan, hand: HandConfig) -> bool:
        # Narrow and thinner than ``THIN_HEIGHT`` (a 7 mm pin), the fingertips rise off the
        # table as they close and their pads meet it above its middle: it squirts out from
        # under them unless the hand follows them down. (From the wide pinch the fingertips
        # drag over the table for 5 cm pressed down, and ride up over a 5 mm plate's edge.)
        return thin(gp) and preshape(gp.grasp, hand) == "pinch_narrow"

    def back_off_m(self, gp: GraspPlan, cfg: PickConfig, hand: HandConfig) -> float:
        # Pinching, the fingertips dip 1 mm, then rise as they close (dragged, the distal
        # phalanges curl and flick the object up). Creeping, they start on the table.
        return 0.0 if self.creeps(gp, hand) else cfg.pinch_back_off

    def force(self, robot: Robot, gp: GraspPlan, cfg: PickConfig) -> float:
        f = super().force(robot, gp, cfg)
        # Thinner than ``THIN_HEIGHT`` (a 5 mm plate), the fingertips' pads reach only the
        # top of its edge: at the full force the distal phalanges curl and ride up over it.
        if thin(gp) or preshape(gp.grasp, robot.hand.config) == "pinch_narrow":
            f = min(f, cfg.pinch_narrow_force)
        return f

    def close(self, robot: Robot, gp: GraspPlan, cfg: PickConfig) -> Outcome:
        if self.creeps(gp, robot.hand.config):
            hand = robot.hand.config
            return creep_pinch(robot, tuple(k for k in range(len(hand.actuators)) if k != hand.thumb))
        return super().close(robot, gp, cfg)


class Span(Recipe):
    """Span: fingers bent back, poke to the table, back off, close from the table up."""

    kind = GraspKind.SPAN

    def pokes(self, gp: GraspPlan) -> bool:
        return True

    def back_off_m(self, gp: GraspPlan, cfg: PickConfig, hand: HandConfig) -> float:
        # Bent back, the fingertips sink 1 cm as they close the first 1 cm (dragged, they
        # stall on the table short of the object).
        return cfg.span_back_off


class PushToVertical(Recipe):
    """Push to vertical: touch, push on against the wall, close (``skills.push_to_vertical``)."""

    kind = GraspKind.PUSH

    def approach(self, robot: Robot, gp: GraspPlan, cfg: PickConfig) -> Outcome:
        return push_to_vertical.push(robot, gp.grasp, cfg.approach_speed, cfg.contact_threshold)


class PushToHorizontal(Flat):
    """Push to horizontal: poke to the table, close pressing down (``skills.push_to_horizontal``)."""

    kind = GraspKind.SWEEP

    def pokes(self, gp: GraspPlan) -> bool:
        return True

    def presses(self, gp: GraspPlan, hand: HandConfig) -> bool:
        return True  # (not a sheet: ``push_to_horizontal.MIN_HEIGHT``; the flat recipe's force, no back-off)


RECIPES: dict[GraspKind, Recipe] = {r.kind: r for r in (Recipe(), Flat(), Pinch(), Span(), PushToVertical(),
                                                        PushToHorizontal())}


def recipe_for(g: Grasp) -> Recipe:
    return RECIPES[g.kind]


# A tendon hand squeezes this much harder once the object is off the table (within what
# its tendons give): at its grasp force (8 N a finger) a hammer held off its centre of
# mass turned out of the thumb within a second of seed 003's 10 s hold, seven of eight
# times, and wrenches and spatulas slipped out on the way to the bin.
HOLD_SQUEEZE = 1.4


LONG = 0.10  # [m] a flat grasp's or a pinch's object this long is squeezed too (its weight turns it in the grip;
# the shortest that slipped unsqueezed, a wrench's handle, was seen 11 cm long; the longest
# hooked on squeezed fingertips, a T profile, 9 cm)


def squeeze(robot: Robot, grasp: Grasp, length: float) -> bool:
    """Start squeezing an object lifted by a regular grasp ``HOLD_SQUEEZE`` times harder
    (a tendon hand; a gripper's force is its own), and one ``length`` [m] long or longer
    than ``LONG`` lifted by a flat grasp or a pinch (a wrench, a spatula, a hammer: held
    off their centre of mass, they turned out of the grip). Not a shorter one's: the
    fingertips, under a low object or facing across a small one, curl round it harder and
    it stayed hooked on them when the hand opened over the bin. Returns whether it
    squeezed: the caller holds the grip (``hold_grip``) once the fingers have settled
    (``PickPlace``: a regular grasp's by the end of the lift it started in)."""
    hand = robot.hand
    if hand.gripper is not None or hand.force <= 0:
        return False
    if grasp.kind is not GraspKind.REGULAR and (grasp.kind is GraspKind.SPAN or length < LONG):
        return False
    pinch = grasp.kind is GraspKind.PINCH
    base = hand.force
    for margin in (0.95, 0.85):  # the limit's lever moves with the tactile reading's noise
        f = min(HOLD_SQUEEZE * base, margin * hand.force_limit(pinch))
        if f <= base:
            return False
        try:
            hand.close_with_force(f, pinch=pinch)
            return True
        except CommandError:
            continue
    hand.close_with_force(base, pinch=pinch)
    return False
