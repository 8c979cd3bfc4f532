"""The ``oracle`` pick-and-drop: object poses read from the simulator's ground truth.

This is the foundation's end-to-end slice and the named ``oracle`` baseline: a top-down
grasp across the object's narrower horizontal side, IK for pre-grasp, grasp, lift and the
drop pose above the bin, minimum-jerk joint motions tracked by the inverse-dynamics + PD
controller, close with the hand's force limit, lift, carry, open. Later issues replace the
ground-truth read with perception and the fixed sequence with force-controlled primitives.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from autograsp.control.joint import JointPD
from autograsp.control.trajectory import JointTrajectory
from autograsp.grasping.tabletop import grasp_height
from autograsp.kinematics.ik import IKSolver
from autograsp.outcome import Outcome
from autograsp.spatial import Pose

APPROACH_HEIGHT = 0.15  # pre-grasp above the grasp [m]
LIFT_HEIGHT = 0.15  # seed 003's lift [m]
MAX_VEL = 1.0  # joint speed limit for planned motions [rad/s]


@dataclass(frozen=True)
class TopDownGrasp:
    X_WG: Pose  # grasp frame: z down (approach), y the closing direction
    width: float  # object width across the closing direction [m]


def top_down_grasp(sim, name: str) -> TopDownGrasp:
    """Grasp across the narrower horizontal side, from the ground-truth pose (oracle)."""
    model = next(o for o in sim.world.objects if o.name == name)
    X_WO = sim.object_pose(name)
    R = X_WO.rotation
    hx, hy, hz = model.half_extents
    # Closing across the object's narrower horizontal extent.
    axis = R[:, 0] if hx <= hy else R[:, 1]
    width = 2 * min(hx, hy)
    c = np.array([axis[0], axis[1], 0.0])
    if np.linalg.norm(c) < 1e-6:
        c = np.array([0.0, 1.0, 0.0])
    c /= np.linalg.norm(c)
    # Of the two opposite closing directions pick the one whose wrist yaw is nearer the
    # hand's current yaw, keeping the last joint away from its limits.
    y_now = sim.tcp_pose().rotation[:, 1]
    if np.dot(c, y_now) < 0:
        c = -c
    z = np.array([0.0, 0.0, -1.0])
    x = np.cross(c, z)
    top = X_WO.pos[2] + hz
    table = sim.world.scene.table.top_z
    # The hand's grasp depth, without the palm limit the autonomous path keeps.
    hand = replace(sim.world.robot.hand, palm_depth=None)
    gz = grasp_height(hand, float(X_WO.pos[2]), float(top), table)
    pos = np.array([X_WO.pos[0], X_WO.pos[1], gz])
    return TopDownGrasp(Pose.from_pos_mat(pos, np.column_stack([x, c, z])), width)


class OraclePicker:
    """Picks objects and drops them in the bin, reading object poses from the simulator."""

    def __init__(self, sim, rng: np.random.Generator, on_step=None) -> None:
        self.sim, self.rng, self.on_step = sim, rng, on_step
        self.ctl = JointPD(sim)
        self.ctl.hold(sim.arm_q())
        self.ik = IKSolver(sim.world)
        self.ik.set_base(sim.data.qpos)
        self.label = ""

    def _down(self, pos: np.ndarray, like: Pose | None = None) -> Pose:
        R = like.rotation if like is not None else np.array([[1.0, 0, 0], [0, -1.0, 0], [0, 0, -1.0]])
        return Pose.from_pos_mat(pos, R)

    def _solve(self, target: Pose, q0: np.ndarray):
        return self.ik.solve(target, q0, self.rng, restarts=20, base_qpos=self.sim.data.qpos)

    def move(self, waypoints: list[np.ndarray], max_vel: float = MAX_VEL) -> None:
        q = self.sim.arm_q()
        traj = JointTrajectory.through(np.array([q, *waypoints]), max_vel=max_vel)
        self.ctl.follow(traj, self.sim.t)
        self.sim.run(self.ctl, traj.duration + 0.15, on_step=self.on_step)
        self.ctl.hold(traj.waypoints[-1])

    def wait(self, duration: float) -> None:
        self.sim.run(self.ctl, duration, on_step=self.on_step)

    def ready_q(self) -> np.ndarray | None:
        t = self.sim.world.scene.table
        res = self._solve(self._down(np.array([t.center[0] - 0.05, 0.0, t.top_z + 0.4])), np.array(
            [0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785]))
        return res.q if res.success else None

    def drop_q(self, q0: np.ndarray, like: Pose | None = None) -> np.ndarray | None:
        b = self.sim.world.scene.bin
        if b is None:
            return None
        pos = np.array([b.center[0], b.center[1], self.sim.world.scene.table.top_z + b.size[2] + 0.15])
        res = self._solve(self._down(pos, like), q0)
        return res.q if res.success else None

    def _plan(self, g: TopDownGrasp, q_seed: np.ndarray):
        """IK for pre-grasp, grasp and lift; (solutions, "") or (None, reason)."""
        r_pre = self._solve(Pose(g.X_WG.pos + [0, 0, APPROACH_HEIGHT], g.X_WG.quat), q_seed)
        if not r_pre.success:
            return None, f"unreachable: pre-grasp ({r_pre.reason})"
        r_grasp = self._solve(g.X_WG, r_pre.q)
        r_lift = self._solve(Pose(g.X_WG.pos + [0, 0, LIFT_HEIGHT], g.X_WG.quat), r_grasp.q)
        if not (r_grasp.success and r_lift.success):
            return None, "unreachable: grasp or lift pose"
        return (r_pre.q, r_grasp.q, r_lift.q), ""

    def grasp_and_lift(self, name: str) -> Outcome:
        """Grasp ``name`` from above and lift it ``LIFT_HEIGHT``; success = it rose with the hand.

        On success the telemetry holds the grasp (``grasp``), the lift configuration
        (``q_lift``) and the ready configuration (``q_ready``) for what comes next.
        """
        sim = self.sim
        hand = sim.world.robot.hand
        g = top_down_grasp(sim, name)
        if g.width > hand.max_opening - 0.01:
            return Outcome.fail(f"too_wide: object is {g.width * 1000:.0f} mm across; the hand opens "
                                f"{hand.max_opening * 1000:.0f} mm", object=name)
        q_ready = self.ready_q()
        if q_ready is None:
            return Outcome.fail("unreachable: ready pose above the table", object=name)
        plan, reason = self._plan(g, q_ready)
        if plan is None:
            return Outcome.fail(reason, object=name)
        self.label = f"pick {name}"
        sim.open_hand()
        self.move([q_ready, plan[0]])
        # The swing may have nudged the object: look again (oracle) and correct the grasp.
        g2 = top_down_grasp(sim, name)
        if np.linalg.norm(g2.X_WG.pos - g.X_WG.pos) > 0.003:
            g = g2
            plan, reason = self._plan(g, plan[0])
            if plan is None:
                return Outcome.fail(f"{reason} (corrected grasp)", object=name)
            self.move([plan[0]], max_vel=0.6)
        self.move([plan[1]], max_vel=0.5)
        # Something in the way (a bin wall, another object) stops the hand short of the
        # grasp: try anyway, and name it if the grasp then fails.
        short = float(np.linalg.norm(sim.tcp_pose().pos - g.X_WG.pos))
        blocked = ""
        if short > 0.01:
            hits = sorted({c.geom2 if c.body1 in sim.hand_body_names else c.geom1 for c in sim.hand_contacts()})
            blocked = f" (the hand stopped {short * 1000:.0f} mm short of the grasp, touching {', '.join(hits) or 'nothing'})"
        z_before = sim.object_pose(name).pos[2]
        sim.close_hand()
        self.wait(0.8)
        self.move([plan[2]], max_vel=0.6)
        lifted = float(sim.object_pose(name).pos[2] - z_before)
        tel = dict(object=name, lift_dz_m=lifted, grasp=g, q_lift=plan[2], q_ready=q_ready)
        if lifted < 0.5 * LIFT_HEIGHT:
            return Outcome.fail(f"slipped: object rose {lifted * 1000:.0f} mm of {LIFT_HEIGHT * 1000:.0f}{blocked}", **tel)
        return Outcome.ok(**tel)

    def pick(self, name: str) -> Outcome:
        """Pick ``name`` and drop it in the bin; success = the object ends in the bin."""
        sim = self.sim
        t_start = sim.t
        lift = self.grasp_and_lift(name)
        public = {k: v for k, v in lift.telemetry.items() if k in ("object", "lift_dz_m")}
        if not lift.success:
            if "q_ready" in lift.telemetry:
                sim.open_hand()
                self.move([lift.telemetry["q_ready"]])
            return Outcome.fail(lift.reason, sim_time_s=sim.t - t_start, **public)
        g, q_ready = lift.telemetry["grasp"], lift.telemetry["q_ready"]
        q_drop = self.drop_q(lift.telemetry["q_lift"], g.X_WG)
        if q_drop is None:
            return Outcome.fail("unreachable: bin drop pose (or no bin)", **public)
        self.move([q_drop])
        sim.release_hand()
        self.wait(0.6)
        # Retreat straight up before swinging away, so that nothing caught on a finger
        # (a mug's handle) is carried off.
        r_up = self._solve(Pose(self.ik.fk(q_drop).pos + [0, 0, 0.12], g.X_WG.quat), q_drop)
        if r_up.success:
            self.move([r_up.q], max_vel=0.6)
        self.move([q_ready])
        tel = dict(sim_time_s=sim.t - t_start, **public)
        if object_in_bin(sim, name):
            return Outcome.ok(**tel)
        return Outcome.fail("missed_bin: object dropped during transport or outside the bin", **tel)

    def go_home(self) -> None:
        self.move([np.array(self.sim.world.robot.home)])


def object_in_bin(sim, name: str) -> bool:
    """Ground truth: is the object's centre inside the bin's walls, and no higher above
    their top than an object resting on others in the bin could be (not in the air)?"""
    b = sim.world.scene.bin
    if b is None:
        return False
    p = sim.object_pose(name).pos
    lo = np.array(b.center) - np.array(b.size[:2]) / 2 + b.wall
    hi = np.array(b.center) + np.array(b.size[:2]) / 2 - b.wall
    top = sim.world.scene.table.top_z + b.size[2]
    return bool(np.all(p[:2] > lo) and np.all(p[:2] < hi) and p[2] < top + 0.1)
