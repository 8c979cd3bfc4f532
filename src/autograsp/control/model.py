"""The controller's own model of the robot, for inverse dynamics (seed 001 §3.2.2, §3.4.3).

The simulated robot and the controller's model are separate MuJoCo models built from the
same description; ``mass_scale`` injects the kind of error a CAD model or a poor
calibration has, so that benchmarks can show how much the PD part carries.
"""

from __future__ import annotations

from dataclasses import replace

import mujoco
import numpy as np

from autograsp.errors import ConfigError
from autograsp.robots.coupling import coupling
from autograsp.spatial import Pose
from autograsp.world.build import World, add_robot

GRAVITY = np.array([0.0, 0.0, -9.81])


class RobotModel:
    """Robot-only model: kinematics, Jacobians and inverse dynamics from joint sensing.

    Args:
        world: the built world whose robot is modelled (objects, table, head left out).
        mass_scale: factor on the mass and inertia of every arm link (scalar or one per
            link), e.g. 1.1 for a model 10 % too heavy.
    """

    def __init__(self, world: World, mass_scale: float | np.ndarray = 1.0) -> None:
        scene = replace(world.scene, robot=replace(world.scene.robot, head=False))
        spec = mujoco.MjSpec()
        spec.option.timestep = world.model.opt.timestep
        spec.option.gravity = list(GRAVITY)
        # Inverse dynamics of the free robot: no contacts or other constraints.
        spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
        self.config = add_robot(spec, scene)
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        m, sm = self.model, world.model
        links = [m.joint(j).bodyid[0] for j in self.config.arm_joints]
        scale = np.broadcast_to(np.asarray(mass_scale, dtype=float), (len(links),))
        if np.any(scale <= 0) or not np.all(np.isfinite(scale)):
            raise ConfigError(f"mass_scale: got {np.asarray(mass_scale).tolist()}; expected factors > 0")
        for b, s in zip(links, scale):
            m.body_mass[b] *= s
            m.body_inertia[b] *= s
        # Where each of the model's joints lives in the simulation's qpos / qvel.
        q_model: list[int] = []
        q_sim: list[int] = []
        v_model: list[int] = []
        v_sim: list[int] = []
        for j in range(m.njnt):
            name = m.joint(j).name
            sj = sm.joint(name)
            n = {0: 7, 1: 4, 2: 1, 3: 1}[int(m.jnt_type[j])]
            nv = {0: 6, 1: 3, 2: 1, 3: 1}[int(m.jnt_type[j])]
            q_model += range(m.jnt_qposadr[j], m.jnt_qposadr[j] + n)
            q_sim += range(sm.jnt_qposadr[sj.id], sm.jnt_qposadr[sj.id] + n)
            v_model += range(m.jnt_dofadr[j], m.jnt_dofadr[j] + nv)
            v_sim += range(sm.jnt_dofadr[sj.id], sm.jnt_dofadr[sj.id] + nv)
        self._q_model, self._q_sim = np.array(q_model), np.array(q_sim)
        self._v_model, self._v_sim = np.array(v_model), np.array(v_sim)
        jid = [m.joint(j).id for j in self.config.arm_joints]
        self.arm_dof = m.jnt_dofadr[jid].copy()
        self.arm_qadr = m.jnt_qposadr[jid].copy()
        self.tcp = m.site(self.config.tcp_site).id
        # A parallel linkage's passive joints follow the arm's (robots.coupling): the
        # arm's Jacobian, torques and inertia are over its actuated joints.
        self.coupling = coupling(m, self.config.arm_joints, int(m.site_bodyid[self.tcp]))
        self._path_q, self._path_v = self.coupling.qadr(m), self.coupling.dofadr(m)
        self.ft_site = m.site(self.config.ft_site).id if self.config.ft_force and self.config.ft_site else -1
        self.ft_body = m.site_bodyid[self.ft_site] if self.ft_site >= 0 else -1
        self._jp = np.zeros((3, m.nv))
        self._jr = np.zeros((3, m.nv))

    def set_state(self, sim_qpos: np.ndarray, sim_qvel: np.ndarray | None = None) -> None:
        """Copy the robot's sensed joint state (from the simulation's vectors) into the model."""
        d = self.data
        d.qpos[self._q_model] = sim_qpos[self._q_sim]
        if sim_qvel is not None:
            d.qvel[self._v_model] = sim_qvel[self._v_sim]
        else:
            d.qvel[:] = 0.0

    def set_arm(self, q: np.ndarray) -> None:
        """Overwrite the arm's joints, and the passive ones that follow them (for
        kinematics of a reference configuration)."""
        if self.coupling.coupled:
            self.data.qpos[self._path_q] = self.coupling.path_q(q)
        else:
            self.data.qpos[self.arm_qadr] = q

    def kinematics(self) -> None:
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_comPos(self.model, self.data)

    def tcp_pose(self) -> Pose:
        d = self.data
        return Pose.from_pos_mat(d.site_xpos[self.tcp], d.site_xmat[self.tcp].reshape(3, 3))

    def jacobian(self, point: np.ndarray) -> np.ndarray:
        """(6, n_arm) geometric Jacobian (linear; angular) of a point fixed to the hand [world]."""
        mujoco.mj_jac(self.model, self.data, self._jp, self._jr, point, self.model.site_bodyid[self.tcp])
        if self.coupling.coupled:
            C, v = self.coupling.C, self._path_v
            return np.vstack([self._jp[:, v] @ C, self._jr[:, v] @ C])
        return np.vstack([self._jp[:, self.arm_dof], self._jr[:, self.arm_dof]])

    def inverse(self, qdd_arm: np.ndarray) -> np.ndarray:
        """Arm torques ``M(q) qdd + h(q, qd)`` [N m] at the state set by ``set_state``.

        ``h`` holds gravity, Coriolis and centrifugal forces and the modelled joint
        friction (viscous damping); the hand's joints are held (zero acceleration).
        """
        d = self.data
        d.qacc[:] = 0.0
        if self.coupling.coupled:  # the passive joints move with the arm's; their torques go back to its motors
            C, v = self.coupling.C, self._path_v
            d.qvel[v] = C @ d.qvel[self.arm_dof]
            d.qacc[v] = C @ qdd_arm
            mujoco.mj_inverse(self.model, d)
            return C.T @ d.qfrc_inverse[v]
        d.qacc[self.arm_dof] = qdd_arm
        mujoco.mj_inverse(self.model, d)
        return d.qfrc_inverse[self.arm_dof].copy()

    def mass_matrix(self) -> np.ndarray:
        """(n_arm, n_arm) joint-space inertia ``M(q)`` (armature included) [kg m^2] at the
        configuration of the last ``kinematics()``."""
        mujoco.mj_crb(self.model, self.data)
        M = np.zeros((self.model.nv, self.model.nv))
        mujoco.mj_fullM(self.model, self.data, M)
        if self.coupling.coupled:
            C, v = self.coupling.C, self._path_v
            return C.T @ M[np.ix_(v, v)] @ C
        return M[np.ix_(self.arm_dof, self.arm_dof)]

    def arm_inertia(self, q: np.ndarray) -> np.ndarray:
        """Diagonal of the arm's joint-space inertia ``M_ii(q)`` [kg m^2]."""
        self.set_arm(q)
        self.kinematics()
        return np.diag(self.mass_matrix()).copy()

    def hand_mass(self) -> float:
        """Mass below the wrist F/T sensor (sensor body and hand) [kg]."""
        return float(self.model.body_subtreemass[self.ft_body])
