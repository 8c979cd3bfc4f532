"""Collision filter for grasp candidates: the hand, open at its preshape, against the
obstacle distance field (table, walls, other objects; the target left out of the field).

The hand is a set of spheres in its tcp frame, taken from its collision geoms after the
simulated hand has opened (so the fingers sit where the preshape puts them).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from autograsp.errors import ConfigError
from autograsp.planning.sdf import SignedDistanceField
from autograsp.spatial import Pose

PRESHAPES = ("open", "span", "pinch", "pinch_narrow")


@dataclass(frozen=True)
class HandSpheres:
    centres: np.ndarray  # (S, 3) in the tcp frame [m]
    radii: np.ndarray  # (S,)
    open_q: np.ndarray | None = None  # the hand's posture when open (``Simulator.hand_posture``)

    @classmethod
    def open_hand(cls, world, settle_s: float = 3.0, preshape: str = "open") -> HandSpheres:
        """Spheres of the hand's geoms with the hand open, in the tcp frame; ``preshape``:
        "open", or the three-finger hand's "span", "pinch" or "pinch_narrow"
        (``primitives.hand.Hand.open``)."""
        import mujoco

        from autograsp.control.joint import JointPD
        from autograsp.primitives.hand import Hand
        from autograsp.sim.robot import SimRobot
        from autograsp.sim.simulator import Simulator
        from autograsp.world.build import workcell
        from autograsp.world.scene import SensorSpec

        if preshape not in PRESHAPES:
            raise ConfigError(f"preshape: got {preshape!r}; allowed: {', '.join(PRESHAPES)}")
        # A private simulation of the robot alone (the cell: no objects), its sensors exact.
        sim = Simulator(workcell(world))
        ctl = JointPD(sim)
        ctl.hold(np.array(world.robot.home))
        Hand(SimRobot(sim, sensors=SensorSpec(mode="exact"))).open(span=preshape == "span", pinch=preshape.startswith("pinch"), narrow=preshape == "pinch_narrow")
        # Until the hand is still (at most ``settle_s``): the spread takes 1.5 s to turn the
        # fingers for a pinch, and spheres of a half-turned hand missed a finger in the bin.
        last = [sim.hand_posture()]
        steps = int(round(0.05 / sim.dt))

        def still(s) -> bool:
            if round(s.t / s.dt) % steps:
                return False
            q = s.hand_posture()
            done = float(np.max(np.abs(q - last[0]))) < 1e-3
            last[0] = q
            return done

        sim.run(ctl, 0.2)
        sim.run(ctl, settle_s, until=still)
        m, d = sim.model, sim.data
        hand_root = int(m.site(world.robot.tcp_site).bodyid[0])
        bodies = {b for b in range(m.nbody) if _below(m, b, hand_root)}
        X_WT = sim.tcp_pose()
        centres, radii = [], []
        for g in range(m.ngeom):
            if int(m.geom_bodyid[g]) not in bodies or not m.geom_contype[g]:
                continue
            R, p = d.geom_xmat[g].reshape(3, 3), d.geom_xpos[g]
            t, size = int(m.geom_type[g]), m.geom_size[g]
            if t == mujoco.mjtGeom.mjGEOM_SPHERE:
                pts, r = [p], size[0]
            elif t == mujoco.mjtGeom.mjGEOM_CAPSULE:
                n = max(2, int(np.ceil(2 * size[1] / size[0])) + 1)
                pts, r = [p + R[:, 2] * s for s in np.linspace(-size[1], size[1], n)], size[0]
            else:  # boxes, cylinders: spheres along the longest half extent
                ext = size if t == mujoco.mjtGeom.mjGEOM_BOX else np.array([size[0], size[0], size[1]])
                j = int(np.argmax(ext))
                r = float(np.linalg.norm(np.delete(ext, j)))
                half = max(0.0, ext[j] - r)
                n = max(1, int(np.ceil(2 * half / max(r, 1e-3))) + 1)
                pts = [p + R[:, j] * s for s in np.linspace(-half, half, n)]
            for q in pts:
                centres.append(X_WT.rotation.T @ (q - X_WT.pos))
                radii.append(r)
        open_q = sim.hand_posture()
        sim.close()
        return cls(np.array(centres), np.array(radii), open_q)

    def clearance(self, X_WG: Pose, sdf: SignedDistanceField) -> float:
        """Smallest distance [m] between the hand's spheres and the obstacles (< 0: collision)."""
        c = self.centres @ X_WG.rotation.T + X_WG.pos
        d, _ = sdf.query(c, gradient=False)
        return float(np.min(d - self.radii))


def _below(m, b: int, root: int) -> bool:
    while b > 0:
        if b == root:
            return True
        b = int(m.body_parentid[b])
    return False


def collision_free(grasps: list, hand: HandSpheres, sdf: SignedDistanceField, margin: float = 0.003) -> list:
    """The grasps whose hand, at the grasp and at the pre-grasp, stays ``margin`` clear."""
    out = []
    for g in grasps:
        c = min(hand.clearance(g.X_WG, sdf), hand.clearance(g.pregrasp(), sdf))
        if c >= margin:
            out.append(g)
    return out
