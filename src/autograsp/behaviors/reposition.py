"""Base repositioning (seed 002 §IV): when no grasp is reachable from where the mobile
base stands, choose a better stance by Algorithm 1 over all candidate grasps, drive
there (the base ends up with a positioning error), look again, and repeat if still none.

Reachability from a stance is decided by the reachability map (Algorithm 1, fast) and
confirmed by IK at the base pose odometry reports after the drive (it drifts with the
distance driven); collisions by the open hand's spheres against the perceived obstacle
field. The base drives round the table along its stance path (never across it), holding
the arm at home.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from autograsp.errors import ConfigError
from autograsp.grasping.parametric import Grasp
from autograsp.reach.base import best_stances, table_stances
from autograsp.spatial import Pose


@dataclass(frozen=True)
class RepositionConfig:
    """Args:
        offset: stance distance outside the table's edge [m].
        spacing: distance between candidate stances along the edges [m].
        position_noise: std of the base's final position error [m] (simulated).
        yaw_noise_deg: std of its final heading error [deg].
        cube: side of each grasp's region in Algorithm 1 [m] (covers the positioning error).
        max_moves: drives before giving up.
        speed: base speed along its path [m/s].
        ik_restarts: random restarts of the IK confirmation per grasp.
    """

    offset: float = 0.12
    spacing: float = 0.1
    position_noise: float = 0.02
    yaw_noise_deg: float = 2.0
    cube: float = 0.1
    max_moves: int = 3
    speed: float = 0.5
    ik_restarts: int = 8
    max_checked: int = 40  # grasps confirmed by IK per look, best map capability first

    def __post_init__(self) -> None:
        if self.offset < 0 or not self.spacing > 0 or self.position_noise < 0 or self.yaw_noise_deg < 0:
            raise ConfigError("reposition: offset, position_noise and yaw_noise_deg must be >= 0, spacing > 0")
        if self.max_moves < 0 or not self.speed > 0 or self.ik_restarts < 0 or self.max_checked < 1:
            raise ConfigError("reposition: max_moves and ik_restarts >= 0, speed > 0, max_checked >= 1")


@dataclass
class RepositionResult:
    success: bool
    reason: str  # "" on success; else why (e.g. "unreachable after 3 moves")
    moves: int
    grasp: Grasp | None = None  # the confirmed grasp
    q: np.ndarray | None = None  # its IK solution
    stances: list = field(default_factory=list)  # (commanded, reached) per move, (x, y, yaw)
    log: list = field(default_factory=list)


class BaseRepositioner:
    """Args:
        robot: the ``RobotInterface`` of a mobile-base robot.
        reach_map: the arm's ``ReachMap``.
        ik: an ``IKSolver`` of the robot's cell.
        grasps_for: callable(robot) -> (grasps, hand_spheres_or_None, sdf_or_None): perceives
            and plans the candidate grasps (world frame) with what the collision filter needs.
        controller: holds the arm while the base drives (e.g. ``JointPD`` holding home).
    """

    def __init__(self, robot, reach_map, ik, grasps_for, controller, config: RepositionConfig | None = None,
                 rng: np.random.Generator | None = None) -> None:
        cell = robot.cell
        if not cell.robot.base_joints:
            raise ConfigError("base repositioning needs a mobile base (robot.base: mobile)")
        self.robot, self.map, self.ik, self.grasps_for, self.controller = robot, reach_map, ik, grasps_for, controller
        self.cfg = config or RepositionConfig()
        self.rng = rng or np.random.default_rng(0)
        self._start = np.array(cell.scene.robot.base_pose, dtype=float)
        lo, hi = cell.scene.table.xy_bounds()
        self.stances = table_stances(lo, hi, self.cfg.offset, self.cfg.spacing)
        self._mount_z = float(cell.scene.robot.mount_height or cell.scene.table.height)

    # --- base pose -----------------------------------------------------------------------
    def base_pose(self) -> np.ndarray:
        """The base's (x, y, yaw) in the world as odometry reports it."""
        return self.robot.base_pose()

    def _command(self, pose: np.ndarray) -> None:
        d = np.asarray(pose[:2]) - self._start[:2]
        c, s = np.cos(self._start[2]), np.sin(self._start[2])
        self.robot.set_base(c * d[0] + s * d[1], -s * d[0] + c * d[1], pose[2] - self._start[2])

    def X_WB(self) -> Pose:
        """The arm's mount in the world, where odometry puts the base."""
        self.ik.set_base(self.robot.sensed_qpos())
        return Pose.from_pos_mat(self.ik.chain.base_p, self.ik.chain.base_R)

    # --- the behaviour -------------------------------------------------------------------
    def run(self) -> RepositionResult:
        res = RepositionResult(False, "", 0)
        for move in range(self.cfg.max_moves + 1):
            grasps, hand, sdf = self.grasps_for(self.robot)
            if not grasps:
                res.reason = "no grasp: perception found nothing graspable"
                return res
            if hand is not None and sdf is not None:
                from autograsp.grasping.collision import collision_free

                free = collision_free(grasps, hand, sdf)
                if not free:
                    res.reason = "no grasp: every candidate collides"
                    return res
                grasps = free
            found = self.confirm(grasps)
            res.log.append({"move": move, "base": self.base_pose().tolist(), "candidates": len(grasps),
                            "confirmed": found is not None})
            if found is not None:
                res.success, res.grasp, res.q, res.moves = True, found[0], found[1], move
                return res
            if move == self.cfg.max_moves:
                break
            P = np.array([g.X_WG.pos for g in grasps])
            A = np.array([g.approach for g in grasps])
            ranked = best_stances(self.map, self.stances, self._mount_z, P, A, self.cfg.cube)
            here = self.base_pose()
            target = next((s for s in ranked if np.hypot(s.x - here[0], s.y - here[1]) > 0.05), None)
            if target is None or target.dexterity <= 0:
                res.reason = "unreachable: no stance around the table reaches any grasp"
                return res
            commanded = np.array([target.x, target.y, target.yaw])
            reached = self.drive(commanded)
            res.stances.append((commanded.tolist(), reached.tolist()))
            res.moves = move + 1
        res.reason = f"unreachable after {res.moves} moves"
        return res

    def confirm(self, grasps: list):
        """The first grasp (by the map's capability at the measured base pose) that IK
        reaches, with its solution; None when none does."""
        X_WB = self.X_WB()
        P = np.array([g.X_WG.pos for g in grasps])
        A = np.array([g.approach for g in grasps])
        reach, cap = self.map.query_world(X_WB, P, A)
        order = np.argsort(-(cap + reach), kind="stable")[: self.cfg.max_checked]
        self.ik.set_base(self.robot.sensed_qpos())
        for i in order:
            r = self.ik.solve(grasps[i].X_WG, rng=self.rng, restarts=self.cfg.ik_restarts)
            if r.success:
                return grasps[i], r.q
        return None

    def drive(self, target: np.ndarray) -> np.ndarray:
        """Drive round the table to ``target`` (x, y, yaw); the base ends up off by the
        simulated positioning error. Returns the measured final pose."""
        robot, cfg = self.robot, self.cfg
        end = target + np.array([*self.rng.normal(0, cfg.position_noise, 2), np.radians(self.rng.normal(0, cfg.yaw_noise_deg))])
        path = self._path(self.base_pose(), end)
        dt = robot.dt
        for a, b in zip(path[:-1], path[1:]):
            n = max(1, int(np.ceil(np.hypot(*(b[:2] - a[:2])) / (cfg.speed * dt))))
            dyaw = (b[2] - a[2] + np.pi) % (2 * np.pi) - np.pi
            for k in range(1, n + 1):
                u = k / n
                p = a + u * np.array([b[0] - a[0], b[1] - a[1], dyaw])
                self._command(p)
                robot.step(self.controller)
        self._command(end)
        robot.run(self.controller, 1.5, until=lambda r: r.base_speed() < 1e-3)  # settle
        return self.base_pose()

    def _path(self, start: np.ndarray, end: np.ndarray) -> list[np.ndarray]:
        """Waypoints round the table: out to the stance path's rectangle, along it the
        shorter way, in to the target."""
        lo, hi = self.robot.cell.scene.table.xy_bounds()
        lo, hi = lo - self.cfg.offset, hi + self.cfg.offset
        corners = np.array([[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]])

        def perim(xy):  # position along the rectangle's perimeter [m] of the nearest point
            w, h = hi - lo
            x, y = np.clip(xy, lo, hi)
            d = [abs(y - lo[1]), abs(x - hi[0]), abs(y - hi[1]), abs(x - lo[0])]
            side = int(np.argmin(d))
            return [x - lo[0], w + (y - lo[1]), w + h + (hi[0] - x), 2 * w + h + (hi[1] - y)][side], 2 * (w + h)

        s0, L = perim(start[:2])
        s1, _ = perim(end[:2])
        fwd = (s1 - s0) % L
        step = fwd if fwd <= L / 2 else fwd - L  # signed: the shorter way round
        at = np.cumsum([0, *np.linalg.norm(np.diff(np.vstack([corners, corners[:1]]), axis=0), axis=1)])[:-1]
        ahead = (at - s0) % L if step >= 0 else (s0 - at) % L  # each corner's distance along the way
        passed = [k for k in np.argsort(ahead) if 0 < ahead[k] < abs(step)]
        # The heading stays the start's until the last leg, which turns to the target's.
        return [start] + [np.array([*corners[k], start[2]]) for k in passed] + [end]
