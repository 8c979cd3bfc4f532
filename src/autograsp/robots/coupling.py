"""Joints of an arm that follow others: a parallel linkage's, read from the MJCF.

A desktop arm keeps its tool vertical with a parallelogram linkage: its wrist turns by as
much as the shoulder and elbow together, the other way, without a motor of its own. In
MJCF such a passive joint is a hinge on the arm's chain of bodies, tied to other joints by
``<equality><joint joint1="passive" joint2="driving" polycoef="c0 c1 0 0 0"/>`` (``q1 =
c0 + c1 q2``, from the joints' reference positions), which the simulator enforces.
Everything that computes the arm's kinematics from its actuated joints (the chain, the
IK, the collision checker, the controller's model) asks a ``Coupling`` where the passive
joints are: ``q_path = C q + c0`` over the hinge joints of the chain, base to tool.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from autograsp.errors import ConfigError


@dataclass(frozen=True)
class Coupling:
    """The hinge joints on the arm's chain (``path``, base to tool: the actuated ones and
    those that follow them) and how they follow: ``q_path = C @ q_arm + c0``."""

    path: tuple[int, ...]  # joint ids
    C: np.ndarray  # (len(path), n_arm)
    c0: np.ndarray  # (len(path),)
    passive: tuple[int, ...]  # joint ids of the path that no actuator drives

    @property
    def coupled(self) -> bool:
        return bool(self.passive)

    def path_q(self, q: np.ndarray) -> np.ndarray:
        """(..., len(path)) positions of the path's joints for (..., n_arm) arm positions."""
        return np.asarray(q, dtype=float) @ self.C.T + self.c0

    def qadr(self, m: mujoco.MjModel) -> np.ndarray:
        return m.jnt_qposadr[list(self.path)].astype(int)

    def dofadr(self, m: mujoco.MjModel) -> np.ndarray:
        return m.jnt_dofadr[list(self.path)].astype(int)

    def set_qpos(self, m: mujoco.MjModel, qpos: np.ndarray, q: np.ndarray) -> None:
        """Write the arm's positions ``q`` and its passive joints' into a qpos vector."""
        qpos[self.qadr(m)] = self.path_q(q)


def coupling(m: mujoco.MjModel, arm_joints: tuple[str, ...], tip_body: int) -> Coupling:
    """The coupling of the arm whose actuated hinges are ``arm_joints`` (base to tip) and
    whose chain ends at body ``tip_body`` (the tool site's). Hinges on the chain that are
    not in ``arm_joints`` must be tied to them by joint equalities; anything else on it
    (a slide, a free hinge) is named in a ``ConfigError``."""
    arm = [m.joint(j).id for j in arm_joints]
    first = int(m.jnt_bodyid[arm[0]])
    bodies = []
    b = tip_body
    while True:
        bodies.append(b)
        if b == first:
            break
        if b == 0:
            raise ConfigError(f"the tool's body {m.body(tip_body).name!r} is not below the first arm joint's body "
                              f"{m.body(first).name!r}")
        b = int(m.body_parentid[b])
    path = [j for b in reversed(bodies) for j in range(m.body_jntadr[b], m.body_jntadr[b] + m.body_jntnum[b])]
    missing = [m.joint(j).name for j in arm if j not in path]
    if missing:
        raise ConfigError(f"arm joints {', '.join(missing)} are not on the chain from {m.body(first).name!r} to the tool")
    # Equalities y = c0 + c1 x between joints (each side relative to its reference qpos0).
    rel: dict[int, tuple[int, float, float]] = {}
    for e in range(m.neq):
        if m.eq_type[e] != mujoco.mjtEq.mjEQ_JOINT or not m.eq_active0[e]:
            continue
        y, x = int(m.eq_obj1id[e]), int(m.eq_obj2id[e])
        if y not in path:
            continue
        c = m.eq_data[e]
        if np.any(np.abs(c[2:5]) > 1e-12):
            raise ConfigError(f"joint {m.joint(y).name!r} follows {m.joint(x).name if x >= 0 else 'nothing'!r} "
                              "non-linearly (polycoef beyond its first two terms): only linear couplings are handled")
        y0 = float(m.qpos0[m.jnt_qposadr[y]])
        x0 = float(m.qpos0[m.jnt_qposadr[x]]) if x >= 0 else 0.0
        # y - y0 = c0 + c1 (x - x0)  ->  y = (y0 + c0 - c1 x0) + c1 x
        rel[y] = (x, float(c[1]) if x >= 0 else 0.0, y0 + float(c[0]) - (float(c[1]) * x0 if x >= 0 else 0.0))
    n = len(arm)
    rows: dict[int, tuple[np.ndarray, float]] = {j: (np.eye(n)[k], 0.0) for k, j in enumerate(arm)}

    def row(j: int, seen: tuple[int, ...] = ()) -> tuple[np.ndarray, float]:
        if j in rows:
            return rows[j]
        if m.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE:
            raise ConfigError(f"joint {m.joint(j).name!r} on the arm's chain is not a hinge; the chain handles revolute "
                              "arms")
        if j not in rel or j in seen:
            raise ConfigError(f"joint {m.joint(j).name!r} on the arm's chain is neither an arm joint nor tied to one by a "
                              "joint equality (a parallel linkage's passive joint)")
        x, c1, c0 = rel[j]
        if x < 0:
            rows[j] = (np.zeros(n), c0)
        else:
            rx, bx = row(x, seen + (j,))
            rows[j] = (c1 * rx, c0 + c1 * bx)
        return rows[j]

    C = np.array([row(j)[0] for j in path]).reshape(len(path), n)
    c0 = np.array([row(j)[1] for j in path])
    for a in (C, c0):
        a.flags.writeable = False
    return Coupling(tuple(path), C, c0, tuple(j for j in path if j not in arm))
