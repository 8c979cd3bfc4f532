"""Collision checking of arm configurations and swept segments, with MuJoCo's collision
detection on a private copy of the world model.

The copy also lets the robot collide with itself (the simulation leaves that off): link
pairs that always touch by construction (neighbours along the chain, the hand's own parts
and the wrist they hang from) are ignored. A configuration is in collision when any
robot geom penetrates, or comes closer than ``margin`` to, the table, a wall, an
obstacle, an object that is not allowed, or a non-adjacent robot link.
"""

from __future__ import annotations

import copy
import math

import mujoco
import numpy as np

from autograsp.robots.coupling import coupling
from autograsp.world.build import World

ADJACENT = 2  # links this close along the chain may touch (joint housings overlap)


# Geom types grown by a checker's margin, and which of their sizes grow.
GROWN = {int(mujoco.mjtGeom.mjGEOM_SPHERE): [0], int(mujoco.mjtGeom.mjGEOM_CAPSULE): [0],
         int(mujoco.mjtGeom.mjGEOM_CYLINDER): [0], int(mujoco.mjtGeom.mjGEOM_ELLIPSOID): [0, 1, 2],
         int(mujoco.mjtGeom.mjGEOM_BOX): [0, 1, 2]}


class CollisionChecker:
    """Args:
        world: the built world.
        margin: clearance [m] below which robot geoms count as colliding.
        allow: body names the robot may touch (e.g. the object being grasped).
        hand_q: finger joint positions to check with (default: the model's reference).
    """

    def __init__(self, world: World, margin: float = 0.0, allow: tuple[str, ...] = (), hand_q: np.ndarray | None = None) -> None:
        m = copy.deepcopy(world.model)
        self.model, self.data = m, mujoco.MjData(m)
        cfg = world.robot
        self.qadr = np.array([m.joint(j).qposadr[0] for j in cfg.arm_joints])
        cp = coupling(m, cfg.arm_joints, int(m.site_bodyid[m.site(cfg.tcp_site).id]))
        self._coupled = (cp.qadr(m), cp.C, cp.c0) if cp.coupled else None  # a parallel linkage's joints follow
        self.limits = np.array([m.joint(j).range for j in cfg.arm_joints])
        arm_bodies = [int(m.joint(j).bodyid[0]) for j in cfg.arm_joints]
        root = int(m.body_parentid[arm_bodies[0]])
        robot = self._subtree(m, root)
        self.robot_bodies = robot
        # Chain index of every robot body: the arm link it rides on (hand parts ride on the last).
        self._chain = {}
        for b in robot:
            c = b
            while c not in arm_bodies and c != root:
                c = int(m.body_parentid[c])
            self._chain[b] = arm_bodies.index(c) + 1 if c in arm_bodies else 0
        self.hand_bodies = self._subtree(m, int(m.site(cfg.tcp_site).bodyid[0]))
        for b in self.hand_bodies:  # the hand counts as one more link past the wrist
            self._chain[b] = len(arm_bodies) + 1
        self.margin = float(margin)
        # Robot primitives are grown by the margin and count as colliding at contact
        # (MuJoCo's box-box collider does not report boxes within a margin: a finger box
        # 4 mm over the table box went unseen); meshes keep the geom margin.
        self._grown = np.zeros(m.ngeom, dtype=bool)
        self.allowed = {int(m.body(n).id) for n in allow}
        # Collision bits of the copy: the environment is bit 0 and collides with the robot
        # only; robot link i is bit 8 + i and collides with the environment and with the
        # links more than ADJACENT away along the chain (the hand is one link past the
        # wrist, so its own parts never pair). MuJoCo then reports exactly the contacts
        # that count, and a check is one collision pass.
        env_bit = 1
        m.body_contype[:] = 0
        m.body_conaffinity[:] = 0
        for g in range(m.ngeom):
            b = int(m.geom_bodyid[g])
            if not (m.geom_contype[g] or m.geom_conaffinity[g]) or b in self.allowed:
                m.geom_contype[g] = m.geom_conaffinity[g] = 0
            elif b in robot:
                c = self._chain[b]
                m.geom_contype[g] = 1 << (8 + c)
                m.geom_conaffinity[g] = env_bit | sum(1 << (8 + k) for k in range(len(arm_bodies) + 2) if abs(k - c) > ADJACENT)
                if self.margin > 0 and m.geom_type[g] in GROWN:
                    m.geom_size[g, GROWN[int(m.geom_type[g])]] += self.margin
                    m.geom_rbound[g] += self.margin
                    m.geom_aabb[g, 3:] += self.margin  # the broad phase's box
                    self._grown[g] = True
                else:
                    m.geom_margin[g] = max(m.geom_margin[g], self.margin)
            else:
                m.geom_contype[g], m.geom_conaffinity[g] = env_bit, 0
            m.body_contype[b] |= m.geom_contype[g]
            m.body_conaffinity[b] |= m.geom_conaffinity[g]
        if self._grown.any():  # the mid phase's compiled bounding boxes do not grow
            m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_MIDPHASE)
        if hand_q is not None:
            self.data.qpos[[m.joint(j).qposadr[0] for j in cfg.hand.joints]] = hand_q
        self.checks = 0

    @staticmethod
    def _subtree(m: mujoco.MjModel, root: int) -> set[int]:
        out = {root}
        for b in range(m.nbody):
            c = b
            while c > 0 and c not in out:
                c = int(m.body_parentid[c])
            if c in out:
                out.add(b)
        return out

    def set_state(self, sim_qpos: np.ndarray) -> None:
        """Take the rest of the world (base, fingers, objects) from a simulation state."""
        self.data.qpos[:] = sim_qpos

    def collision(self, q: np.ndarray, hand: bool = True) -> str | None:
        """The first colliding pair at arm configuration ``q`` ("link - thing"), or None;
        ``hand`` False: the arm's links only."""
        m, d = self.model, self.data
        if self._coupled is None:
            d.qpos[self.qadr] = q
        else:
            d.qpos[self._coupled[0]] = self._coupled[1] @ q + self._coupled[2]
        mujoco.mj_kinematics(m, d)
        mujoco.mj_collision(m, d)
        self.checks += 1
        for i in range(d.ncon):
            c = d.contact[i]
            grown = self._grown[c.geom1] or self._grown[c.geom2]
            if c.dist < (0.0 if grown else self.margin):
                b1, b2 = int(m.geom_bodyid[c.geom1]), int(m.geom_bodyid[c.geom2])
                if not hand and (b1 in self.hand_bodies or b2 in self.hand_bodies):
                    continue
                dist = c.dist + self.margin if grown else c.dist  # between the true surfaces
                return f"{m.body(b1).name} - {m.body(b2).name} ({1000 * dist:.1f} mm)"
        return None

    def in_collision(self, q: np.ndarray, hand: bool = True) -> bool:
        return self.collision(q, hand) is not None

    def segment(self, qa: np.ndarray, qb: np.ndarray, step_rad: float = math.radians(1.0)) -> str | None:
        """Dense check of the straight joint-space segment: every joint moves at most
        ``step_rad`` between checks. Returns the first collision found, or None."""
        n = max(1, math.ceil(float(np.max(np.abs(qb - qa))) / step_rad))
        for k in range(1, n + 1):
            hit = self.collision(qa + (qb - qa) * (k / n))
            if hit:
                return hit
        return None

    def path(self, qs: np.ndarray, step_rad: float = math.radians(1.0), chain=None, step_m: float = 0.01) -> str | None:
        """Dense check of a path of waypoints: 1 degree per joint and, with ``chain``, at
        most ``step_m`` of motion of any link point between checks."""
        qs = np.atleast_2d(qs)
        hit = self.collision(qs[0])
        if hit:
            return f"waypoint 0: {hit}"
        for i, (qa, qb) in enumerate(zip(qs[:-1], qs[1:])):
            n = max(1, math.ceil(float(np.max(np.abs(qb - qa))) / step_rad))
            if chain is not None:
                pa, pb = chain.fk(np.stack([qa, qb])).link_points
                n = max(n, math.ceil(float(np.max(np.linalg.norm(pb - pa, axis=1))) / step_m))
            for k in range(1, n + 1):
                hit = self.collision(qa + (qb - qa) * (k / n))
                if hit:
                    return f"segment {i}: {hit}"
        return None


class FieldChecker(CollisionChecker):
    """The exact checker plus the robot's spheres against an obstacle field: for worlds
    whose objects are known only through perception (the field holds what the camera
    saw; the exact part keeps the furniture). Shares the wrapped checker's model."""

    def __init__(self, checker: CollisionChecker, chain, spheres, sdf, margin: float = 0.0) -> None:
        self.__dict__.update(checker.__dict__)
        self.exact, self.chain, self.spheres, self.sdf, self.field_margin = checker, chain, spheres, sdf, margin

    def collision(self, q: np.ndarray, hand: bool = True) -> str | None:
        c = self.spheres.centres(self.chain.fk(np.asarray(q)[None], frames=True))[0]
        d, _ = self.sdf.query(c, gradient=False)
        gap = d - self.spheres.radius
        i = int(np.argmin(gap))
        if gap[i] < self.field_margin:
            self.checks += 1
            return f"robot sphere {i} - seen obstacle ({1000 * gap[i]:.0f} mm)"
        return CollisionChecker.collision(self, q, hand)
