"""Detectors (seed 001 §3.7): contact, object in hand, slip, place success, from the
robot's sensors alone (wrist F/T after a tare, finger positions).

The wrist sensor drifts, so each force-controlled sequence starts with a tare while the
hand is free, and every threshold sits well above the sensor's noise.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from autograsp.primitives.hand import EMPTY_CLOSURE
from autograsp.primitives.robot import ContactDetector

__all__ = ["ContactDetector", "EMPTY_CLOSURE"]  # (the primitives' own, used here too)

MIN_MASS = 0.003  # [kg] below this the wrist cannot tell a held object from noise
THIN_MASS = 0.03  # [kg] with the fingers closed as on nothing, only this much weight says held
LIGHT_MASS = 0.012  # [kg] an object expected to weigh less is judged by the finger pads
# [kg] lighter than this, a weight the wrist reads seconds after its tare may be mostly
# drift (0.05 N per sqrt(s): 3 sigma is 27 g after 3 s): the fingers' own sensing decides
# where the weight is ambiguous, and a release is not weighed.
DRIFT_MASS = 0.05
LIGHT_TOUCH = 0.33  # share of its commanded force each closing finger's pads must sense
LIGHT_GAP = 0.0015  # [m] a force-closed gripper held this far apart holds something (on nothing: < 0.4 mm;
# a brick caught at its corners by the pad ends: 2-3 mm)
CREEP = 1.0  # [rad/s] fingers closing slower than this are wrapping, not flying shut
STEADY_MASS = 0.002  # [kg] the wrist reading's range over 50 ms that counts as steady


def _gap_held(robot) -> bool:
    return robot.hand.force > 0 and robot.hand.gripper.width() > LIGHT_GAP


def _hand_holds(robot) -> bool:
    """The hand's own sensing says it closes on something: the tactile pads press with a
    share of the force (three-finger hand), or the force-closed gripper is held apart."""
    if robot.hand.gripper is not None:
        return _gap_held(robot)
    return robot.hand.touching(LIGHT_TOUCH)


def _touch_text(robot) -> str:
    return "/".join(f"{f:.1f}" for f in robot.io.finger_touch())


@dataclass(frozen=True)
class HeldCheck:
    held: bool
    reason: str
    closure: float
    mass_kg: float


def _steady(readings: list[float]) -> bool:
    """The reading's mean no longer moves: its two halves agree to ``STEADY_MASS`` beyond
    what the sensor's own noise explains (two standard errors; a real wrist sensor's
    samples scatter by 10 g, the arm's ringing swings them by 30)."""
    a, b = np.array_split(np.asarray(readings), 2)
    se = float(np.sqrt(a.var() / len(a) + b.var() / len(b)))
    return abs(float(a.mean() - b.mean())) < STEADY_MASS + 2 * se


def object_in_hand(robot, min_mass: float = MIN_MASS, empty_closure: float = EMPTY_CLOSURE,
                   average: float = 0.1, light: bool = False) -> HeldCheck:
    """Held = the fingers are stopped short of closing on nothing and the wrist carries a
    mass above the noise (the tare was taken with the hand empty; the reading is averaged
    over ``average`` [s] of holding still). Either alone is not enough: fingers can jam
    on the table, and a light object weighs little. ``light``: the object is expected to
    weigh less than the wrist can tell (a 4 g brick reads between -7 and 2 g) and the
    hand is lifted clear of the table: then the tactile pads tell, each closing finger
    pressing with at least a third of its force (fingers freed from the table after a
    press also stop short for a moment, on nothing); a gripper, which has no pads, by
    its force-closed fingers held more than ``LIGHT_GAP`` apart."""
    # Fingers still closing (freed from the table they pressed on) shake the wrist reading
    # by tens of grams, and so does the arm ringing after the lift: wait until the fingers
    # stop, or creep no faster than ``CREEP`` (force-closed fingers keep wrapping round what
    # they hold at 0.4 rad/s) while the reading holds steady, at most 0.3 s.
    still = [0]
    recent: list[float] = []
    t0 = robot.io.t

    def stopped(sim) -> bool:
        still[0] = still[0] + 1 if robot.hand.stalled() else 0
        recent.append(float(robot.wrench()[2]) / 9.81)
        n = max(2, int(round(0.05 / sim.dt)))
        del recent[:-n]
        creeping = robot.hand.stalled(CREEP)
        steady = len(recent) == n and sim.t - t0 >= 0.1 and _steady(recent)
        return still[0] * sim.dt >= 0.05 or (creeping and steady)

    robot.run(0.3, until=stopped)
    m = robot.payload_mass(average)
    c = robot.hand.closure()
    if c > empty_closure and m < THIN_MASS:
        # (A thin handle also closes the fingers fully: then a clear weight tells.)
        return HeldCheck(False, f"empty: the fingers closed on nothing (closure {c:.2f})", c, m)
    if light and robot.hand.fingers is not None and robot.hand.fingers.has_touch:
        if not robot.hand.touching(LIGHT_TOUCH):
            return HeldCheck(False, f"no_touch: the finger pads sense {_touch_text(robot)} N, the wrist "
                             f"{1000 * m:.0f} g (fingers at closure {c:.2f})", c, m)
        return HeldCheck(True, "", c, m)
    if light and robot.hand.gripper is not None:
        # No pads: lifted clear of the table, a force-closed gripper held apart by more
        # than ``LIGHT_GAP`` has something between its fingers.
        if not _gap_held(robot):
            return HeldCheck(False, f"empty: the gripper closed to {1000 * robot.hand.gripper.width():.1f} mm, "
                             f"the wrist {1000 * m:.0f} g", c, m)
        return HeldCheck(True, "", c, m)
    if m < min_mass:
        # Lifted clear of the table with the fingers stopped short, and the pads (or the
        # gripper's gap) say they close on something: held, with a weight the wrist's
        # drift since its tare hides (a 13 g ball read as -3 g).
        if _hand_holds(robot):
            return HeldCheck(True, "", c, m)
        return HeldCheck(False, f"no_weight: the wrist senses {1000 * m:.0f} g (fingers at closure {c:.2f})", c, m)
    if m < THIN_MASS and robot.hand.fingers is not None and robot.hand.fingers.has_touch \
            and not robot.hand.touching(LIGHT_TOUCH):
        # A weight the wrist's drift can make, and pads that feel nothing: not held (a
        # 3 cm profile left on the table read 10 g).
        return HeldCheck(False, f"no_touch: the finger pads sense {_touch_text(robot)} N, the wrist "
                         f"{1000 * m:.0f} g (fingers at closure {c:.2f})", c, m)
    return HeldCheck(True, "", c, m)


class SlipMonitor:
    """Slip while carrying, from the gripper's fingers: they close onto nothing (not judged
    for the three-finger hand or a thin object, round which fingers may wrap on to full
    closure while holding). Call once per step.
    (A force-closed three-finger hand keeps wrapping round what it holds, so a smaller
    closing is no sign of slip; and the wrist mass is checked once the arm is still again,
    since during a fast motion the hand's own inertia swings the reading by more than a
    light object weighs.)"""

    def __init__(self, robot) -> None:
        self.robot = robot
        self.closure0 = robot.hand.closure()

    def __call__(self, sim) -> str:
        # A force-closed three-finger hand keeps wrapping round a thin object until it reads
        # as closed (a screwdriver from 0.65 to 0.99, still held); the gripper's width does
        # not move while it holds.
        if not self.robot.hand.config.slips_by_closure or self.closure0 > 0.8:
            return ""
        c = self.robot.hand.closure()
        if c > EMPTY_CLOSURE:
            return f"slipped: the fingers closed from {self.closure0:.2f} to {c:.2f} while carrying"
        return ""


def still_held(robot, mass: float, keep: float = 0.3, average: float = 0.1,
               light: bool = False) -> tuple[bool, str, float | None]:
    """With the arm at rest: does the wrist still carry at least ``keep`` of ``mass``?
    (``light``, an object too light to weigh: do the closing fingers' pads still press
    on it?) Returns the verdict, its reason and the mass the wrist read (None for a light
    object), which ``place_success`` compares against."""
    if light and robot.hand.fingers is not None and robot.hand.fingers.has_touch:
        if not robot.hand.touching(LIGHT_TOUCH):
            return False, f"slipped: the finger pads sense {_touch_text(robot)} N after carrying", None
        return True, "", None
    if light and robot.hand.gripper is not None:
        if not _gap_held(robot):
            return False, f"slipped: the gripper closed to {1000 * robot.hand.gripper.width():.1f} mm while carrying", None
        return True, "", None
    m = robot.payload_mass(average)
    if m < max(MIN_MASS, keep * mass):
        if mass < DRIFT_MASS and _hand_holds(robot):
            return True, "", m  # a light object the hand still closes on: the wrist drifted
        return False, f"slipped: the wrist carries {1000 * m:.0f} g of the {1000 * mass:.0f} g it lifted", m
    return True, "", m


def place_success(robot, mass_before: float, loaded: float | None = None, tol: float = 0.5, average: float = 0.15,
                  settle: float = 0.2) -> tuple[bool, str]:
    """After letting go and backing off: the wrist no longer carries the object.

    ``loaded`` is the wrist's reading with the object still held, taken a moment before
    (``still_held``): the object is gone when the reading fell by more than ``1 - tol`` of
    the ``mass_before`` it held, averaged over ``average`` [s] after ``settle`` [s] (the
    arm rings for a while after a motion, enough to read as 30 g). Against the tare taken
    before the grasp instead, seconds earlier, a drifting wrist sensor reads a released
    16 g brick as still there. ``loaded`` None (an object too light to weigh): nothing the
    wrist reads tells, and the verdict is "released", unverified."""
    if loaded is None:
        return True, ""
    robot.run(settle)
    m = robot.payload_mass(average)
    if loaded - m < (1 - tol) * min(mass_before, loaded):
        return False, f"stuck: the hand still carries {1000 * m:.0f} g after opening ({1000 * loaded:.0f} g before)"
    return True, ""
