"""Skills: where each plans to act (the executions run in tests/test_pick.py)."""

import numpy as np

from autograsp.perception.plane import plane_frame
from autograsp.perception.types import ObjectEstimate, ParseResult, Plane
from autograsp.planning.sdf import SignedDistanceField
from autograsp.skills.slide_away import plan_slide
from autograsp.spatial import Pose

TABLE = 0.75


def _scene(wall_x: float | None, brick_xy=(0.40, 0.0), table=((0.0, -0.45), (0.8, 0.45))):
    """A brick on a table and, optionally, a wall (8 cm high, along y) at ``wall_x``."""
    brick = ObjectEstimate("box", {"size": (0.028, 0.014, 0.01)}, Pose(np.array([*brick_xy, TABLE + 0.005]), np.array([1.0, 0, 0, 0])),
                           np.array([0.028, 0.014, 0.01]), np.zeros((0, 3)), np.zeros(0, dtype=int), 0.001, {})
    (x0, y0), (x1, y1) = table
    corners = np.array([[x0, y0, TABLE], [x1, y0, TABLE], [x1, y1, TABLE], [x0, y1, TABLE]])
    n = np.array([0.0, 0.0, 1.0])
    plane = Plane(n, -TABLE, 1000, corners @ plane_frame(n)[:, :2])
    lo, res = np.array([0.0, -0.5, TABLE - 0.05]), 0.01
    occ = np.zeros((90, 100, 40), dtype=bool)
    if wall_x is not None:
        i = int((wall_x - lo[0]) / res)
        occ[i:i + 1, :, 5:13] = True  # from the table to 8 cm over it
    return brick, ParseResult(plane, [brick], np.zeros((0, 3))), SignedDistanceField.from_occupancy(occ, lo + res / 2, res)


def test_slide_goes_away_from_a_near_wall_far_enough_to_clear_it():
    brick, view, sdf = _scene(wall_x=0.46)
    plan = plan_slide(brick, view, sdf)
    assert plan is not None
    np.testing.assert_allclose(plan.away, [-1.0, 0.0, 0.0], atol=0.05)
    assert plan.direction[0] < -0.45 and abs(plan.direction[2]) < 1e-9  # within 60 deg of away, level
    assert 0.04 < plan.clearance < 0.07 and 0.03 <= plan.distance <= 0.10
    assert abs(plan.clearance + plan.distance - 0.14) < 0.01 or plan.distance == 0.10


def test_no_slide_with_nothing_near_or_no_table_to_slide_onto():
    brick, view, sdf = _scene(wall_x=None)
    assert plan_slide(brick, view, sdf) is None  # nothing to slide away from
    # A wall on one side and the table's edge 3 cm away on every other: nowhere to go.
    brick, view, sdf = _scene(wall_x=0.43, table=((0.37, -0.03), (0.45, 0.03)))
    assert plan_slide(brick, view, sdf) is None
