"""Cartesian motion: the task frame along a straight line (slerped orientation) with a
minimum-jerk time law, tracked by the hybrid controller in pure position mode, optionally
stopped by a guard (a detector), with a timeout."""

from __future__ import annotations

import numpy as np

from autograsp.control.cartesian import CartesianGains
from autograsp.outcome import Failure, Outcome
from autograsp.spatial import Pose, rotation_error, slerp


def min_jerk(tau: float) -> tuple[float, float]:
    """s(tau) and ds/dtau of the minimum-jerk law on [0, 1]."""
    tau = min(max(tau, 0.0), 1.0)
    return 10 * tau**3 - 15 * tau**4 + 6 * tau**5, 30 * tau**2 - 60 * tau**3 + 30 * tau**4


class LinearMotion:
    """Controller wrapper: moves the Cartesian controller's target from ``X0`` to ``X1`` in
    ``duration`` [s] starting at ``t0`` (force targets pass through unchanged)."""

    def __init__(self, cc, X0: Pose, X1: Pose, t0: float, duration: float, force: np.ndarray | None = None) -> None:
        self.cc, self.X0, self.X1, self.t0, self.T = cc, X0, X1, t0, max(duration, 1e-3)
        self.force = np.zeros(6) if force is None else np.asarray(force, dtype=float)
        self.axis = rotation_error(X1.rotation, X0.rotation)  # world rotation vector X0 -> X1

    def target(self, t: float) -> tuple[Pose, np.ndarray]:
        s, ds = min_jerk((t - self.t0) / self.T)
        p = self.X0.pos + s * (self.X1.pos - self.X0.pos)
        q = slerp(self.X0.quat, self.X1.quat, s)
        twist = np.concatenate([(self.X1.pos - self.X0.pos), self.axis]) * ds / self.T
        return Pose(p, q), twist

    def __call__(self, sim) -> np.ndarray:
        X, twist = self.target(sim.t)
        self.cc.set_target(X, twist=twist, force=self.force)
        return self.cc(sim)

    def status(self):
        return self.cc.status()


def duration_for(X0: Pose, X1: Pose, speed: float, ang_speed: float = 1.0) -> float:
    """Minimum-jerk duration with peak speed ``speed`` [m/s] (and ``ang_speed`` [rad/s])."""
    dist = float(np.linalg.norm(X1.pos - X0.pos))
    ang = float(np.linalg.norm(rotation_error(X1.rotation, X0.rotation)))
    return max(1.875 * max(dist / speed, ang / ang_speed), 0.05)


def move_linear(robot, X_target: Pose, speed: float = 0.15, guard=None, timeout: float | None = None,
                tol: float = 0.002, gains: CartesianGains | None = None, force: np.ndarray | None = None) -> Outcome:
    """Move the task frame to ``X_target`` in a straight line.

    ``guard(sim) -> str`` stops the motion when it returns a non-empty reason (contact);
    the outcome then fails with that reason. Fails ``timed_out`` when the pose is not
    within ``tol`` [m] by ``timeout`` (default: the motion's duration + 1 s).
    """
    cc = robot.cartesian(gains)
    X0 = cc.pose()
    T = duration_for(X0, X_target, speed)
    motion = LinearMotion(cc, X0, X_target, robot.t, T, force)
    robot.arm = motion
    t0 = robot.t
    why = [""]

    def until(sim) -> bool:
        if guard is not None:
            why[0] = guard(sim)
            if why[0]:
                return True
        if sim.t - t0 < T:
            return False
        return float(np.linalg.norm(cc.pose().pos - X_target.pos)) < tol

    limit = T + 1.0 if timeout is None else timeout
    robot.run(limit, until=until)
    X = cc.pose()
    tel = dict(duration_s=robot.t - t0, moved_m=float(np.linalg.norm(X.pos - X0.pos)),
               error_mm=1000 * float(np.linalg.norm(X.pos - X_target.pos)))
    # Hold where the hand is now (a guard stop must not keep pushing).
    hold_here(robot, cc)
    if why[0]:
        return Outcome.fail(why[0], **tel)
    if tel["error_mm"] > 1000 * tol:
        return Outcome.fail(f"timed_out: the hand is {tel['error_mm']:.1f} mm from the target after {limit:.1f} s", **tel)
    return Outcome.ok(**tel)


def hold_here(robot, cc) -> None:
    """Keep the Cartesian controller holding the measured pose (no force targets)."""
    X = cc.pose()
    cc.set_target(X)
    cc.q_ref = robot.io.arm_q()
    robot.arm = cc





def move_straight(robot, X_target: Pose, speed: float = 0.15, guard=None, step_m: float = 0.01,
                  collision_force: float = 25.0) -> Outcome:
    """The same straight line as ``move_linear``, executed as a joint trajectory: IK along
    the line (``planning.cartesian``), a spline through the solutions with a minimum-jerk
    law of peak tool speed ``speed`` [m/s], followed by the joint controller. Several
    times cheaper per step than the Cartesian controller; for motions that servo no force.
    ``guard(sim) -> str`` stops it as in ``move_linear``."""
    from autograsp.control.trajectory import SplineTrajectory
    from autograsp.planning.cartesian import cartesian_path
    from autograsp.primitives.joint_motion import follow
    from autograsp.robots.config import joint_limits

    q0 = robot.q()
    X0 = robot.ik.fk(q0)
    plan = cartesian_path(robot.ik, q0, X_target, step_m=step_m)
    if not plan.success:
        return Outcome.fail(Failure.NO_PATH, plan.reason, moved_m=0.0)  # no straight line in joint space
    max_vel, max_acc = joint_limits(robot.io.cell.robot)
    traj = SplineTrajectory.fit(plan.path, 0.8 * max_vel, 0.8 * max_acc)
    T = max(traj.duration, duration_for(X0, X_target, speed))
    traj = SplineTrajectory(traj.times * (T / traj.duration), traj.waypoints)
    out = follow(robot, traj, collision_force=collision_force, guard=guard)
    X = robot.tcp()
    tel = dict(out.telemetry, moved_m=float(np.linalg.norm(X.pos - X0.pos)),
               error_mm=1000 * float(np.linalg.norm(X.pos - X_target.pos)))
    return Outcome(out.success, out.reason, tel)
