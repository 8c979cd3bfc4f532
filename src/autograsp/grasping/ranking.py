"""Ranking grasp candidates for a pick: how vertical, how centred on the object's seen
mass, how narrow for the hand, how comfortable for the wrist; fallbacks last."""

from __future__ import annotations

import numpy as np

from autograsp.grasping.parametric import Grasp
from autograsp.perception.scene import ObjectEstimate


def mass_centre(obj: ObjectEstimate) -> np.ndarray:
    """Where the object's mass is, from what the camera saw: the seen points weighted by
    their height above the object's base (seen from above, each stands for a column of
    its height). A screwdriver's is 4-5 cm from its box's centre, towards the handle;
    pinched at the box's centre, on the shaft, it turned out of the fingertips."""
    P = np.asarray(obj.points, dtype=float)
    if len(P) < 10:
        return obj.pose.pos
    up = obj.pose.rotation[:, 2]
    h = (P - obj.pose.pos) @ up + obj.extents[2] / 2
    w = np.clip(h, 0.0, None)
    if w.sum() <= 0:
        return obj.pose.pos
    c = (w @ P) / w.sum()
    return c - ((c - obj.pose.pos) @ up) * up  # at the box centre's height


def score(g: Grasp, mass_centre_W: np.ndarray, away: np.ndarray, max_opening: float,
          centre_scale: float = 0.04) -> float:
    """Higher is better: 0.4 verticality^4 + 0.25 centring on ``mass_centre_W`` (nothing
    beyond ``centre_scale``) + 0.2 narrowness + 0.15 the wrist's x pointing ``away``
    from the robot (joint 7 mid-range); a fallback loses 0.2."""
    vertical = -g.approach[2]
    centre = g.closes_at
    centred = 1.0 - min(1.0, float(np.linalg.norm(centre[:2] - mass_centre_W[:2])) / centre_scale)
    narrow = 1.0 - g.width / max_opening
    yaw = float(g.X_WG.rotation[:, 0] @ away)
    return 0.4 * vertical**4 + 0.25 * centred + 0.2 * narrow + 0.15 * yaw - (0.2 if g.fallback else 0.0)


def rank(grasps: list[Grasp], obj: ObjectEstimate, base_W: np.ndarray, max_opening: float,
         centre_scale: float = 0.04) -> list[Grasp]:
    """``grasps`` best first for the object ``obj`` seen from a robot based at ``base_W``."""
    away = np.array([*(obj.pose.pos[:2] - base_W[:2]), 0.0])
    away /= max(float(np.linalg.norm(away)), 1e-9)
    c = mass_centre(obj)
    return sorted(grasps, key=lambda g: -score(g, c, away, max_opening, centre_scale))
