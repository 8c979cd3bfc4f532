"""Poke: move in a direction until the wrist senses contact, at most ``max_distance``
(seed 001 §3.5.3: "move the hand until it touches the object or the table")."""

from __future__ import annotations

import numpy as np

from autograsp.outcome import Failure, Outcome
from autograsp.primitives.cartesian_motion import move_straight
from autograsp.primitives.robot import ContactDetector
from autograsp.spatial import Pose


def poke(robot, direction: np.ndarray, max_distance: float, speed: float = 0.05, threshold: float = 3.0,
         tare: bool = True) -> Outcome:
    """Move the task frame along ``direction`` (world) until contact or ``max_distance`` [m].

    Succeeds on contact (telemetry: ``moved_m``, ``force_n``); fails ``no_contact`` when the
    full distance passes without touching. The sensor is zeroed first (seed 001's answer
    to its drift; ``tare=False`` keeps a zero the caller just took), so the hand must be
    free when it starts.
    """
    d = np.asarray(direction, dtype=float)
    d = d / np.linalg.norm(d)
    if tare:
        robot.tare(settle=0.1, average=0.05)
    detector = ContactDetector(robot, threshold)
    X0 = robot.tcp()
    out = move_straight(robot, Pose(X0.pos + max_distance * d, X0.quat), speed=speed, guard=detector,
                        collision_force=float("inf"))
    tel = dict(out.telemetry, force_n=detector.peak)
    if out.is_(Failure.CONTACT):
        return Outcome.ok(**tel)
    if out.success:
        return Outcome.fail(f"no_contact: moved {max_distance * 1000:.0f} mm without touching", **tel)
    return Outcome.fail(out.reason, **tel)
