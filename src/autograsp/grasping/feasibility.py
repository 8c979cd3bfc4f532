"""Which grasp can the arm execute: the first of a ranked list with an IK solution for
the pre-grasp clear of the furniture, a continuous straight approach in joint space and a
straight lift, the arm's links clear of the furniture along both. Why each checked grasp
was given up is counted, so an empty answer says which check every grasp failed."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from autograsp.grasping.parametric import Grasp
from autograsp.planning.cartesian import cartesian_path
from autograsp.spatial import Pose

CHECKS = ("no IK solution for the pre-grasp", "the arm in the furniture at the pre-grasp",
          "no straight approach in joint space", "no straight lift",
          "the arm's links in the furniture on the way in or up")


@dataclass(frozen=True)
class Executable:
    """A grasp with its pre-grasp and grasp configurations; ``checked``: grasps tried."""

    grasp: Grasp
    q_pre: np.ndarray
    q_grasp: np.ndarray
    X_pre: Pose
    checked: int


def lift_for(g: Grasp, lift_height: float) -> float:
    """How far grasp ``g`` lifts [m]: ``lift_height``, or higher where the grasp knows its
    object hangs lower below the hand (``Grasp.info["hang_m"]``: a flat object taken by its
    rim with the hand tilted down) so that it clears the table by 5 cm."""
    return max(lift_height, float(g.info.get("hang_m", 0.0)) + 0.05)


def first_executable(grasps: list[Grasp], ik, furniture, hand_at: Callable[[Grasp], None], rng: np.random.Generator,
                     lift_height: float, max_checks: int,
                     restarts: int = 6) -> tuple[Executable | None, dict[str, int]]:
    """The first of ``grasps`` (best first) the arm can execute, or None, and how many
    were lost to each check (``CHECKS``). ``furniture`` is an exact collision checker of
    the cell; ``hand_at(g)`` puts its hand in ``g``'s preshape; ``restarts``: the random
    restarts of each IK solve (few: most grasps are solved from the ready pose at once)."""
    lost = dict.fromkeys(CHECKS, 0)
    for checked, g in enumerate(grasps[:max_checks], start=1):
        hand_at(g)
        X_pre = g.pregrasp()
        # (Seed 001's optimal IK here, best manipulability and clearance, put the arm in
        # poses that rang longer after the transfer and light bricks fell below the
        # wrist's resolution: the first solution from a fixed seed, the arm over the table.)
        r_pre = ik.solve(X_pre, ik.ready_q(), rng, restarts=restarts)
        if not r_pre.success:
            lost[CHECKS[0]] += 1
            continue
        if furniture.in_collision(r_pre.q):
            lost[CHECKS[1]] += 1
            continue
        # The approach must be a continuous straight line in joint space too; the grasp
        # configuration is where that line ends (solved on its own from the pre-grasp,
        # IK near a folded arm's limits lands on another branch, a false "no").
        line = cartesian_path(ik, r_pre.q, g.X_WG, step_m=0.01)
        q_pre = r_pre.q
        if line.success:
            q_g = line.path[-1]
            way_in = line.path[:-1]
        else:
            # The pre-grasp's solution may be on a branch the line cannot leave (near the
            # base, a folded arm): solve the grasp itself and draw the line back up from it.
            r_g = ik.solve(g.X_WG, ik.ready_q(), rng, restarts=restarts)
            back = cartesian_path(ik, r_g.q, X_pre, step_m=0.01) if r_g.success else None
            if back is None or not back.success or furniture.in_collision(back.path[-1]):
                lost[CHECKS[2]] += 1
                continue
            q_pre, q_g = back.path[-1], r_g.q
            way_in = back.path[1:]
        # The lift is a straight line too (from a folded arm near the robot, one yaw's
        # jumps branches 4 cm up and another's does not).
        up = cartesian_path(ik, q_g, Pose(g.X_WG.pos + [0, 0, lift_for(g, lift_height)], g.X_WG.quat), step_m=0.01)
        if not up.success:
            lost[CHECKS[3]] += 1
            continue
        # The arm's links clear of the furniture on the way in and up (lifting a spatula
        # from the protocol's belt, one branch's elbow rose into the vision enclosure's
        # lintel); the hand's own contacts near the target are the collision filter's.
        on_way = [*way_in, *up.path[1:]]
        if any(furniture.in_collision(q, hand=False) for q in on_way):
            lost[CHECKS[4]] += 1
            continue
        return Executable(g, q_pre, q_g, X_pre, checked), lost
    return None, lost
