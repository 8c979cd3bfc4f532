"""Letting a built world's objects come to rest after placement, and checking that they
did: on the table, where they were put, no longer moving."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from autograsp.errors import PlacementError
from autograsp.sim.simulator import ArmController, Simulator


@dataclass(frozen=True)
class SettleReport:
    """How the objects came to rest after placement."""

    settled: bool
    sim_time: float
    max_speed: float  # [m/s] at the end
    displacement: dict[str, float]  # per object, from its placement [m]


def settle(sim: Simulator, controller: ArmController | None, speed_tol: float = 0.005,
           ang_tol: float = 0.05, displacement_tol: float = 0.03) -> SettleReport:
    """Let placed objects come to rest, then check each is at rest and on the table.

    Raises:
        PlacementError: an object fell off the table, tipped away from its spot, or is
            still moving after ``physics.settle_time``; the message names it.
    """
    scene = sim.world.scene
    start = {n: sim.object_pose(n).pos.copy() for n in sim.object_names}
    max_steps = int(scene.physics.settle_time / sim.dt)
    calm = 0
    speeds = (0.0, 0.0)
    for i in range(max_steps):
        sim.step(controller)
        if i % 10:
            continue
        now = [sim.object_speed(n) for n in sim.object_names]
        speeds = max(now, default=(0.0, 0.0), key=lambda s: s[0])
        moving = any(v > speed_tol or w > ang_tol for v, w in now)
        calm = 0 if moving else calm + 1
        if calm >= 5:
            break
    lo, hi = scene.table.xy_bounds()
    disp = {}
    for n, p0 in start.items():
        p = sim.object_pose(n).pos
        disp[n] = float(np.linalg.norm(p[:2] - p0[:2]))
        v, w = sim.object_speed(n)
        if p[2] < scene.table.top_z - 0.005 or np.any(p[:2] < lo) or np.any(p[:2] > hi):
            raise PlacementError(f"object {n!r} fell off the table while settling (now at {np.round(p, 3).tolist()})")
        if disp[n] > displacement_tol:
            raise PlacementError(f"object {n!r} slid or rolled {disp[n]:.3f} m from its spot while settling "
                                 f"(allowed {displacement_tol} m); it is not stable where it was placed")
        if v > speed_tol or w > ang_tol:
            # Turning more than its centre moves: it rocks (or rolls) on its base; else it slides.
            how = "rocks" if w * max(float(np.max(sim.world.objects[sim.object_names.index(n)].half_extents)), 1e-3) > v \
                else "slides"
            raise PlacementError(f"object {n!r} {how}: still moving after {scene.physics.settle_time} s "
                                 f"({v:.3f} m/s, {w:.2f} rad/s; at rest is under {speed_tol} m/s and {ang_tol} rad/s)")
    return SettleReport(True, sim.t, speeds[0], disp)
