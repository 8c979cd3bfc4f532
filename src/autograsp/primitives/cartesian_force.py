"""Cartesian force: a force trajectory along a direction of the task frame, the other
five directions held in position (seed 001 §3.4.3, the hybrid controller)."""

from __future__ import annotations

import numpy as np

from autograsp.control.cartesian import CartesianGains
from autograsp.outcome import Outcome

AXES = {"x": 0, "y": 1, "z": 2}


# The other two translations of a force primitive carry the friction of whatever the hand
# presses on as it moves: twice the default stiffness and its integral, so that sliding
# the pads under 10 N (friction 1.2, 12 N) lags the target by under 2 mm RMS
# (``bench control``'s force_lateral_error_mm: 2.2 mm with the defaults).
SLIDE_K_PP, SLIDE_K_PI = 1600.0, 16000.0


def force_gains(axis: str) -> CartesianGains:
    """Hybrid gains with ``axis`` ("x", "y" or "z" of the task frame) force-controlled,
    the other translations stiffened to carry friction (``SLIDE_K_PP``, ``SLIDE_K_PI``)."""
    i = AXES[axis]
    sel = [False] * 6
    sel[i] = True
    base = CartesianGains()
    k_pp = tuple(SLIDE_K_PP if j < 3 and j != i else k for j, k in enumerate(base.k_pp))
    k_pi = tuple(SLIDE_K_PI if j < 3 and j != i else k for j, k in enumerate(base.k_pi))
    return CartesianGains(force=tuple(sel), k_pp=k_pp, k_pi=k_pi)


def apply_force(robot, axis: str, force, duration: float, until=None) -> Outcome:
    """Push along task axis ``axis`` with ``force(t)`` [N] (a callable of the time since
    the start, or a constant) for ``duration`` [s], or until ``until(sim)`` is true.

    The sensor keeps the tare taken before the sequence (the caller zeroes it while the
    hand is free). Telemetry: the mean force error over the last half and the final force.
    """
    f = force if callable(force) else (lambda t, v=float(force): v)
    cc = robot.cartesian(force_gains(axis))
    X = cc.pose()
    k = AXES[axis]
    t0 = robot.t
    errs = []

    class _Servo:
        def __call__(self, sim):
            F = np.zeros(6)
            F[k] = f(sim.t - t0)
            cc.set_target(X, force=F)
            tau = cc(sim)
            errs.append(cc.last_force_error[k])
            return tau

        def status(self):
            return cc.status()

    robot.arm = _Servo()
    stopped = robot.run(duration, until=until)
    half = errs[len(errs) // 2:] or [0.0]
    tel = dict(duration_s=robot.t - t0, force_rms_error_n=float(np.sqrt(np.mean(np.square(half)))),
               force_n=float(cc.measured_force()[k]), stopped=bool(stopped))
    return Outcome.ok(**tel)
