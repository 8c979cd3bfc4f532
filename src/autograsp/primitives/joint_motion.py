"""Joint-trajectory execution of a planned path: the joint controller follows the timed
trajectory; a guard on the wrist force stops it on an unexpected collision."""

from __future__ import annotations

import numpy as np

from autograsp.outcome import Outcome


def follow(robot, traj, collision_force: float = 25.0, tol: float = 0.02, settle: float = 0.15,
           guard=None) -> Outcome:
    """Follow ``traj`` (a ``SplineTrajectory`` or ``JointTrajectory``) then hold its end.

    Stops and holds where it is when the wrist force (the hand's inertia taken out) grows by
    more than ``collision_force`` [N] over its value at the start (``collision``) or ``guard(sim)``
    returns a reason (a slip monitor), and fails ``timed_out`` when the arm is not within
    ``tol`` [rad] of the end after ``settle`` [s].
    """
    robot.hold()
    f0 = float(np.linalg.norm(robot.wrench()[:3]))
    peak = [0.0]
    why = [""]
    contact = robot.contact_force()  # the hand's own inertia taken out

    def hit(sim) -> bool:
        w = contact(sim)
        # The force may fall (leaving a surface the hand pressed on); a collision raises it.
        f = float(np.linalg.norm(w)) - f0
        peak[0] = max(peak[0], f)
        # The caller's guard first: a touch it expects (a poke) is not a collision.
        if guard is not None:
            why[0] = guard(sim)
        if not why[0] and f > collision_force:
            why[0] = f"collision: the wrist sensed {f:.0f} N during the motion"
        return bool(why[0])

    robot.joint.follow(traj, robot.t)
    t0 = robot.t
    stopped = robot.run(traj.duration + settle, until=hit)
    q = robot.io.arm_q()
    err = float(np.max(np.abs(q - traj.waypoints[-1])))
    tel = dict(duration_s=robot.t - t0, end_error_rad=err, peak_force_n=peak[0])
    if stopped:
        robot.hold(q)
        return Outcome.fail(why[0], **tel)
    robot.hold(traj.waypoints[-1])
    if err > tol:
        return Outcome.fail(f"timed_out: the arm ended {err:.3f} rad from the path's end", **tel)
    return Outcome.ok(**tel)
