"""Creep pinch: two fingertips closed slowly on the rim of a sheet lying on the table (a
2 mm coin), their pads held level just over the table by the arm.

A tendon finger closing on a rim this low fails two ways: force-closed, the tendon curls
the distal phalanx before the proximal one stops, and the pads' lower corners rise 3 mm
and pass over the rim; set down on the table, a pad's corner a little above the rim's
middle meets the coin's top face, and the contact pushes the pad up over it. So the
fingers creep shut in position, slowly (``CREEP``), while the arm holds the pads'
lowest corners ``LEVEL`` over where they touched the table at the poke, and levels the
two fingertips against each other (a roll of a degree puts one 1 mm higher than the
other): both are read from the joint encoders through the hand's and the arm's
kinematics (``robots.hands.tip_pad_corners``, ``Robot.tcp``). The fingers stop as soon
as both pads press on the rim with ``TOUCH_N`` and are held there in position.

Fails ``empty`` (the tendons closed ``MAX_CREEP`` without both pads touching: nothing
between them, or they passed over it).
"""

from __future__ import annotations

import numpy as np

from autograsp.outcome import Failure, Outcome
from autograsp.robots.hands import tip_pad_corners
from autograsp.spatial import Pose, quat_from_axis_angle, quat_to_mat

LEVEL = 0.0005  # [m] the pads' lowest corners over where they touched the table
CREEP = 0.1  # [rad/s] the tendons' closing
TOUCH_N = 1.0  # [N] each pinching finger's pads sense this: on the rim
ARMED_N = 0.3  # [N] (and first less than this: off the table they were set down on)
MAX_CREEP = 0.6  # [rad] of tendon closing without both touching: empty
STEP_S = 0.01  # [s] the loop's period
GAIN = 0.5  # of the height and roll errors corrected each period


def creep_pinch(robot, fingers: tuple[int, ...]) -> Outcome:
    """Close ``fingers`` (two tendon fingers facing each other) on a sheet's rim from
    where a poke set their pads down on the table (module docstring). Telemetry: the
    tendon travel, the pads' touch at the stop, and the pads' height over the table."""
    hand = robot.hand
    cfg = hand.config
    cc = robot.cartesian()
    robot.arm = cc
    X0 = cc.pose()
    z, R = float(X0.pos[2]), X0.rotation.copy()

    def lows() -> tuple[np.ndarray, np.ndarray]:
        """Each pinching fingertip's lowest pad corner and its pads' middle (world)."""
        X = robot.tcp()
        C = tip_pad_corners(cfg, robot.io.hand_posture())[list(fingers)]
        W = X.pos + C @ X.rotation.T
        return np.array([w[np.argmin(w[:, 2])] for w in W]), W.mean(axis=1)

    low, _ = lows()
    table = float(low[:, 2].min())  # the poke set them down on it
    armed, travel = False, 0.0
    touch = np.zeros(2)
    while travel < MAX_CREEP:
        low, mid = lows()
        h = low[:, 2]
        z -= GAIN * (float(h.max()) - (table + LEVEL))
        u = mid[0] - mid[1]
        u[2] = 0.0
        span = float(np.linalg.norm(u))
        if span > 1e-3:
            # Roll about the horizontal normal to the pinch line (u x z): finger 0, half
            # the span along u, rises by span / 2 per radian.
            axis = np.cross(u / span, [0.0, 0.0, 1.0])
            R = quat_to_mat(quat_from_axis_angle(axis, -GAIN * float(h[0] - h[1]) / span)) @ R
        cc.set_target(Pose.from_pos_mat(np.array([X0.pos[0], X0.pos[1], z]), R))
        touch = np.asarray(robot.io.finger_touch(), dtype=float)[list(fingers)]
        armed = armed or bool(np.all(touch < ARMED_N))
        if armed and np.all(touch >= TOUCH_N):
            break
        hand.creep(CREEP * STEP_S, fingers)
        travel += CREEP * STEP_S
        robot.run(STEP_S)
    tel: dict = dict(creep_rad=round(travel, 3), touch_n=[round(float(t), 2) for t in touch],
                     pad_height_mm=round(1000 * (float(lows()[0][:, 2].max()) - table), 2))
    if travel >= MAX_CREEP:
        return Outcome.fail(f"{Failure.EMPTY}: the fingertips crept {travel:.2f} rad shut along the table and "
                            f"their pads sense {touch[0]:.1f}/{touch[1]:.1f} N", **tel)
    hand.holding_with(float(touch.min()), fingers)
    return Outcome.ok(**tel)
