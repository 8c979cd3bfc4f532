"""Push to horizontal (seed 004 §3.4, §7.3): a mid-size round object (a ball, a plum, an
orange, a tape roll) is taken with the table's help. Closed on at its middle, a finger
that touches first may roll it away (seed 004's reason for the skill); instead the hand
comes down over it until the fingertips are on the table, then closes while pressing down, so that the fingertips sweep along the table together and
meet under the object's widest part, lifting it slightly onto all of them.

``applies`` says whether the skill is for an estimate: a round footprint (a sphere, or an
upright cylinder no taller than it is wide) that fits in the opening, taller than the
flat objects, and low enough that the palm stays over its top with the fingertips on the
table (``max_height``: 8.4 cm for the three-finger hand, 5.4 cm for the parallel
gripper, whose short fingers take only a plum or a small ball).
``grasps`` gives its candidates: straight down over the centre at the rolls a round
footprint allows, the tcp at the hand's grasp height over the table, ``GraspKind.SWEEP``
(executed by ``behaviors.recipes``: poke down to the table, close servoing
``HandConfig.press_force`` down through the wrist). Fails as the grasp it ends in:
``empty`` (swept shut on nothing), ``slipped``, ``no_contact`` (the poke found nothing).
"""

from __future__ import annotations

import numpy as np

from autograsp.grasping.parametric import Grasp, GraspKind, HandSpec
from autograsp.spatial import Pose

YAWS = 8  # rolls about the vertical (a round footprint: any)
PALM_MARGIN = 0.008  # [m] the palm stays this far over the object's top
MIN_HEIGHT = 0.03  # [m] lower than this it is flat: the flat recipe's (``PickConfig.flat_height``)
ROUND = 1.25  # a footprint this much longer than wide is not round


def max_height(hand: HandSpec) -> float:
    """The tallest object swept: the palm ``PALM_MARGIN`` over its top with the fingertips
    on the table [m]; 0 for a hand whose palm is not known (no sweep)."""
    if hand.palm_depth is None:
        return 0.0
    return float(hand.tip_clearance + hand.palm_depth - PALM_MARGIN)


def applies(obj, table_z: float, hand: HandSpec, clearance: float) -> bool:
    """Whether the skill is for the estimate ``obj`` (the module's doc)."""
    ex = np.asarray(obj.extents, dtype=float)
    height = float(obj.pose.pos[2] + ex[2] / 2 - table_z)
    if obj.shape == "sphere":
        round_ = True
    elif obj.shape == "cylinder":
        upright = abs(float(obj.pose.rotation[2, 2])) > 0.9
        round_ = upright and ex[2] <= 1.1 * float(np.min(ex[:2]))
    else:
        round_ = False
    if not round_ or float(np.max(ex[:2])) > ROUND * float(np.min(ex[:2])):
        return False
    return bool(MIN_HEIGHT <= height <= max_height(hand) and float(np.max(ex[:2])) + 2 * clearance <= hand.max_opening)


def grasps(obj, table_z: float, hand: HandSpec) -> list[Grasp]:
    """Straight-down sweeps over the centre of ``obj`` (the module's doc), ``YAWS`` rolls."""
    c = np.asarray(obj.pose.pos, dtype=float)
    top = float(c[2] + obj.extents[2] / 2)
    z = table_z + hand.tip_clearance
    width = float(np.max(obj.extents[:2]))
    out = []
    for k in range(YAWS):
        yaw = 2 * np.pi * k / YAWS
        # z down (the approach), y the closing direction turned by the yaw.
        y = np.array([-np.sin(yaw), np.cos(yaw), 0.0])
        R = np.column_stack([np.cross(y, [0.0, 0.0, -1.0]), y, [0.0, 0.0, -1.0]])
        X_WG = Pose.from_pos_mat(np.array([c[0], c[1], z]), R)
        out.append(Grasp(X_OG=obj.pose.inverse() @ X_WG, X_WG=X_WG, approach=R[:, 2], width=width, hand=hand.kind,
                         pregrasp_offset=0.05 + max(0.0, top - z), score=1.0, provenance="skill/push_to_horizontal",
                         kind=GraspKind.SWEEP))
    return out
