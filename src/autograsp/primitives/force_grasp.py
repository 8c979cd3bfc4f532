"""Force grasp: the stereotypical close (seed 001 §3.6). The fingers close with a desired
contact force and stop wherever the object stops them, so no finger position is planned;
optionally the arm servos a downward force meanwhile, keeping the fingertips on the table
under a flat object (the screwdriver and hammer recipe)."""

from __future__ import annotations

import numpy as np

from autograsp.outcome import Outcome
from autograsp.primitives.cartesian_force import force_gains
from autograsp.primitives.fingers import wait_stalled
from autograsp.primitives.hand import EMPTY_CLOSURE


def force_grasp(robot, force: float, press: float = 0.0, timeout: float = 1.3, pinch: bool = False) -> Outcome:
    """Close with ``force`` [N] per finger (``pinch``: the three-finger hand's two-finger
    pinch); with ``press`` > 0 [N], push the hand down the task frame's z (the approach)
    with that force while closing.

    Fails ``empty``: the fingers closed on nothing; ``timed_out``: still moving.
    Telemetry: closure (0 open, 1 closed on nothing) and the mean pressing force.
    """
    pressed = []
    if press > 0:
        cc = robot.cartesian(force_gains("z"))
        X = cc.pose()
        cc.set_target(X, force=np.array([0, 0, press, 0, 0, 0.0]))

        class _Press:
            def __call__(self, sim):
                tau = cc(sim)
                pressed.append(cc.measured_force(X)[2])
                return tau

            def status(self):
                return cc.status()

        robot.arm = _Press()
        robot.run(0.15)  # the press builds up before the fingers move
    robot.hand.close_with_force(force, pinch=pinch)
    ok = wait_stalled(robot, timeout)
    closure = robot.hand.closure()
    if pinch and ok:
        robot.hand.hold_grip()
    tel = dict(closure=closure, finger_force_n=force)
    if pressed:
        tel["press_n"] = float(np.mean(pressed[len(pressed) // 2:]))
        robot.hold()
    if closure > EMPTY_CLOSURE:
        return Outcome.fail(f"empty: the fingers closed on nothing (closure {closure:.2f})", **tel)
    if not ok:
        return Outcome.fail(f"timed_out: the fingers still moved after {timeout:.1f} s", **tel)
    return Outcome.ok(**tel)
