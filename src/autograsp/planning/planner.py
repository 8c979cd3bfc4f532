"""``MotionPlanner``: everything planning needs for one world, built once.

    planner = MotionPlanner(world)
    result = planner.plan(q_start, q_goal)             # STOMP, RRT-Connect as the fallback
    traj = planner.timed(result.path)                  # SplineTrajectory within the limits

The obstacle field comes from the world's geometry (``occupancy_from_world``) or from a
given ``SignedDistanceField`` (perception's voxels minus the target object).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from autograsp.control.trajectory import SplineTrajectory
from autograsp.errors import ConfigError
from autograsp.kinematics.ik import IKSolver
from autograsp.planning.collision import CollisionChecker, FieldChecker
from autograsp.planning.rrt import RRTConnect
from autograsp.planning.sdf import ArmSpheres, SignedDistanceField, occupancy_from_world
from autograsp.planning.stomp import PlanResult, Stomp, StompConfig
from autograsp.robots.config import joint_limits

# Panda joint speed limits [rad/s] (datasheet) and a conservative acceleration limit.
METHODS = ("stomp", "rrt", "auto")
ESCAPE_RADII = (0.01, 0.02, 0.04, 0.08)  # [rad] (max over the joints) where ``escape`` looks, nearest first
ESCAPE_SAMPLES = 24  # directions at each


class MotionPlanner:
    """Args:
        world: the built world.
        sdf: obstacle field (default: rasterised from the world at ``resolution``).
        allow: bodies the arm may touch (the object being grasped).
        margin: clearance the exact checker demands [m].
        stomp: STOMP settings.
    """

    def __init__(self, world, sdf: SignedDistanceField | None = None, allow: tuple[str, ...] = (),
                 margin: float = 0.0, resolution: float = 0.02, stomp: StompConfig | None = None,
                 bounds: tuple[tuple[float, float, float], tuple[float, float, float]] | None = None) -> None:
        self.world = world
        self.ik = IKSolver(world)
        self.chain = self.ik.chain
        self._world_checker = CollisionChecker(world, margin=margin, allow=allow)
        self.checker: CollisionChecker | FieldChecker = self._world_checker
        rm = self.ik.model
        robot = {b for b in range(rm.nbody) if rm.body(b).name.startswith(("arm/", "hand/"))}
        self.spheres = self._own_spheres = ArmSpheres.from_model(rm, self.chain, robot)
        if sdf is None:
            d = mujoco.MjData(world.model)
            mujoco.mj_kinematics(world.model, d)
            base = self.chain.base_p
            lo, hi = bounds or ((base[0] - 0.6, base[1] - 0.95, base[2] - 0.45), (base[0] + 1.05, base[1] + 0.95, base[2] + 1.15))
            skip = self._world_checker.robot_bodies | {int(world.model.body(n).id) for n in allow}
            occ, origin = occupancy_from_world(world.model, d, lo, hi, resolution, skip)
            sdf = SignedDistanceField.from_occupancy(occ, origin, resolution)
        self.sdf = sdf
        self.stomp = Stomp(self.chain, self.spheres, sdf, self.checker, stomp)
        self._rrt: RRTConnect | None = None
        self.max_vel, self.max_acc = joint_limits(world.robot)

    def with_obstacles(self, sdf: SignedDistanceField, checker: CollisionChecker | FieldChecker | None = None) -> None:
        """Plan from now on around ``sdf`` (what the camera saw), with ``checker`` for the
        exact checks (a ``FieldChecker`` of the furniture and ``sdf``; default: the
        world's own checker). STOMP and RRT-Connect both use them."""
        self.sdf = self.stomp.sdf = sdf
        chk = checker if checker is not None else self._world_checker
        self.checker = self.stomp.checker = chk
        if self._rrt is not None:
            self._rrt.checker = chk

    def holding(self, centres: np.ndarray | None, radius: float = 0.0, q: np.ndarray | None = None) -> None:
        """Plan from now on with a held object: spheres of ``radius`` at world ``centres``
        with the arm at ``q`` ride on its last link from then on (MoveIt's attached
        object), checked against the obstacle field with the arm's own (in STOMP and in a
        ``FieldChecker`` made after this call); None: nothing held."""
        own = self._own_spheres
        if centres is None or not len(centres):
            self.spheres = self.stomp.spheres = own
            return
        last = len(self.chain.bodies) - 1
        fk = self.chain.fk(np.asarray(q, dtype=float)[None], frames=True)
        assert fk.frames_R is not None and fk.frames_p is not None
        R, p = fk.frames_R[0, last], fk.frames_p[0, last]
        local = (np.asarray(centres, dtype=float) - p) @ R
        self.spheres = self.stomp.spheres = ArmSpheres(
            np.concatenate([own.link, np.full(len(local), last)]), np.vstack([own.local, local]),
            np.concatenate([own.radius, np.full(len(local), float(radius))]))

    def with_checker(self, checker: CollisionChecker | FieldChecker) -> None:
        """Exact checks by ``checker`` alone (the distance field kept)."""
        self.checker = self.stomp.checker = checker
        if self._rrt is not None:
            self._rrt.checker = checker

    @property
    def world_checker(self) -> CollisionChecker:
        """The exact checker of the world's own geometry (the furniture)."""
        return self._world_checker

    @property
    def rrt(self) -> RRTConnect:
        if self._rrt is None:
            self._rrt = RRTConnect(self.checker, self.chain.limits, chain=self.chain)
        return self._rrt

    def plan(self, start: np.ndarray, goal: np.ndarray, method: str = "auto", timeout: float = 2.0) -> PlanResult:
        """A collision-free joint path; ``auto`` runs STOMP and falls back to RRT-Connect."""
        if method not in METHODS:
            raise ConfigError(f"plan method: got {method!r}; allowed: {', '.join(METHODS)}")
        r = self.rrt.plan(start, goal, timeout) if method == "rrt" else self.stomp.plan(start, goal, timeout)
        if r.reason.startswith("start in collision"):
            return self._escaping(start, goal, method, timeout, r)
        if r.success or method != "auto" or r.reason.startswith(("start", "goal")):
            return r
        fallback = self.rrt.plan(start, goal, timeout)
        fallback.info["stomp_failure"] = r.reason
        fallback.planning_ms += r.planning_ms
        return fallback

    def escape(self, start: np.ndarray) -> np.ndarray | None:
        """The nearest configuration the checker finds free within ``ESCAPE_RADII`` (at
        most 0.08 rad) of a ``start`` in collision (a contact pushed the arm a few
        millimetres into the furniture or into itself, and every plan from there fails),
        or None: random directions at growing radii, seeded by nothing but ``start``
        (MoveIt's start-state fixing does the same)."""
        lo, hi = self.chain.limits[:, 0], self.chain.limits[:, 1]
        rng = np.random.default_rng(np.frombuffer(np.round(start, 6).tobytes(), dtype=np.uint32))
        for radius in ESCAPE_RADII:
            u = rng.normal(size=(ESCAPE_SAMPLES, len(start)))
            u /= np.max(np.abs(u), axis=1, keepdims=True)
            for q in np.clip(start + radius * u, lo, hi):
                if not self.checker.in_collision(q):
                    return q
        return None

    def _escaping(self, start: np.ndarray, goal: np.ndarray, method: str, timeout: float,
                  failed: PlanResult) -> PlanResult:
        """``plan`` from a start in collision: straight out to ``escape``'s configuration,
        then on from there; the result's ``info["escape_rad"]`` says how far the way out
        went (its first segment, from inside the collision, the only one unchecked)."""
        q1 = self.escape(start)
        if q1 is None:
            failed.reason += f" (no free configuration within {ESCAPE_RADII[-1]:.2f} rad)"
            return failed
        r = self.plan(q1, goal, method, timeout)
        r.path = np.vstack([start, r.path])
        r.planning_ms += failed.planning_ms
        r.info["escape_rad"] = round(float(np.max(np.abs(q1 - start))), 4)
        return r

    def timed(self, path: np.ndarray, speed: float = 1.0) -> SplineTrajectory:
        """A trajectory through ``path`` within ``speed`` x the joint limits."""
        if not 0 < speed <= 1:
            raise ConfigError(f"speed: got {speed!r}; expected a fraction in (0, 1] of the joint limits")
        return SplineTrajectory.fit(path, speed * self.max_vel, speed * self.max_acc)

    def check_trajectory(self, traj, step_rad: float = math.radians(1.0), stray_rad: float = 0.01,
                         after_s: float = 0.0) -> str | None:
        """Collision check of a timed spline through a checked path: the samples (every
        ``step_rad``) where it strays more than ``stray_rad`` from the straight segments
        between its waypoints (those the planner checked; a cubic spline bulges out
        between widely spaced waypoints), from ``after_s`` on (the way out of a start in
        collision, ``plan``'s ``escape_rad``, is not)."""
        w, times = traj.waypoints, traj.times
        n = max(2, math.ceil(float(np.max(np.abs(np.diff(w, axis=0)).sum(0))) / step_rad) * 2)
        t = np.linspace(0, traj.duration, n)
        qs = np.array([traj.sample(x)[0] for x in t])
        k = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 2)
        d = w[k + 1] - w[k]
        u = np.clip(np.einsum("ij,ij->i", qs - w[k], d) / np.maximum(np.einsum("ij,ij->i", d, d), 1e-12), 0, 1)
        line = w[k] + u[:, None] * d  # the nearest point of the segment the sample is on
        for i in np.flatnonzero((np.max(np.abs(qs - line), axis=1) > stray_rad) & (t > after_s)):
            hit = self.checker.collision(qs[i])
            if hit:
                return f"at {t[i]:.2f} s of {traj.duration:.2f} s: {hit}"
        return None
