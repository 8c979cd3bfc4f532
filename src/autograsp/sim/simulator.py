"""The ``Simulator``: steps a built world at a fixed timestep and reads its sensors.

The autonomous path reads only what a robot would: joint positions, velocities and
torques, the wrist wrench, the knuckle torques, contacts of the hand, and camera images.
Object poses (``object_pose``) are simulator ground truth, for metrics, labels and the
named ``oracle`` baseline only.

Control runs inside the step: ``mj_step1`` computes the state-dependent quantities
(positions, velocities, bias forces, inertia), the controller writes the command, and
``mj_step2`` integrates, so a controller sees the current state, not last step's.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from autograsp.errors import CommandError, ConfigError
from autograsp.robots.config import hand_posture_qadr
from autograsp.robots.coupling import coupling
from autograsp.sim.camera import Camera
from autograsp.sim.sliding import SlidingNormal
from autograsp.spatial import Pose, as_slice
from autograsp.world.build import World, head_aim

if TYPE_CHECKING:
    from autograsp.sim.conveyor import Conveyor

ArmController = Callable[["Simulator"], np.ndarray]


@dataclass(frozen=True)
class Contact:
    """A contact between two bodies, with its normal force [N] and position [m]."""

    body1: str
    body2: str
    geom1: str
    geom2: str
    pos: np.ndarray
    normal_force: float


def _ids(model, obj, names) -> np.ndarray:
    return np.array([mujoco.mj_name2id(model, obj, n) for n in names], dtype=int)


class Simulator:
    """A running world.

    Args:
        world: a built world (``autograsp.world.build.build_world``).
        seed: seeds the cameras' own depth noise; default: the scene's seed.

    Its sensor reads are exact; ``autograsp.sim.robot.SimRobot`` is the robot's view of
    it, with the scene's sensor noise.
    """

    def __init__(self, world: World, seed: int | None = None) -> None:
        self.world = world
        self.model = world.model
        self.data = mujoco.MjData(self.model)
        m, r = self.model, world.robot
        J, A, S = mujoco.mjtObj.mjOBJ_JOINT, mujoco.mjtObj.mjOBJ_ACTUATOR, mujoco.mjtObj.mjOBJ_SENSOR
        jid = _ids(m, J, r.arm_joints)
        self.arm_qadr = as_slice(m.jnt_qposadr[jid])
        self.arm_dadr = as_slice(m.jnt_dofadr[jid])
        self.arm_act = as_slice(_ids(m, A, r.arm_actuators))
        self.arm_limits = m.jnt_range[jid].copy()
        # A parallel linkage's passive joints (robots.coupling): MuJoCo holds them to the
        # arm's by their equalities; the arm's torques and inertia fold theirs in.
        cp = coupling(m, r.arm_joints, int(m.site_bodyid[m.site(r.tcp_site).id]))
        self._coupled = (cp.dofadr(m), cp.C) if cp.coupled else None
        self.torque_limits = m.actuator_ctrlrange[self.arm_act].copy()
        self.hand_act = _ids(m, A, r.hand.actuators)
        self.hand_qadr = m.jnt_qposadr[_ids(m, J, r.hand.joints)].copy()
        self.hand_posture_qadr = hand_posture_qadr(m, r)
        self.hand_open = np.array(r.hand.open_ctrl)
        self.hand_close = np.array(r.hand.close_ctrl)
        self.hand_release = np.array(r.hand.release_ctrl or r.hand.open_ctrl)
        self.hand_speed = r.hand.ctrl_speed  # the hand's commands move at most this fast (None: at once)
        self._hand_goal: np.ndarray | None = None
        sp = r.hand.spread_actuator
        self.spread_act = mujoco.mj_name2id(m, A, sp) if sp else None
        self.head_act = _ids(m, A, r.head_actuators)
        self.base_act = _ids(m, A, r.base_actuators)
        self.tcp_id = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, r.tcp_site)
        self._ft = None
        if r.ft_force and r.ft_torque:
            fid, tid = _ids(m, S, (r.ft_force, r.ft_torque))
            self._ft = (m.sensor_adr[fid], m.sensor_adr[tid])
        self.knuckle_adr = np.array([m.sensor_adr[i] for i in _ids(m, S, r.hand.knuckle_sensors)], dtype=int)
        self.touch_adr = [np.array([m.sensor_adr[i] for i in _ids(m, S, names)], dtype=int) for names in r.hand.touch_sensors]
        self.object_names = tuple(o.name for o in world.objects)
        self.object_body = {n: m.body(n).id for n in self.object_names}
        self.hand_body_names = frozenset(m.body(b).name for b in self._subtree_bodies(["hand/hand"]))
        seed = world.scene.seed if seed is None else seed
        self.rng = np.random.default_rng(seed)
        self._renderers: dict[tuple[int, int], mujoco.Renderer] = {}
        # physics.decoupled_sliding: sliding contacts' normal force without the convex
        # model's friction term (sim.sliding).
        self.sliding = SlidingNormal() if world.scene.physics.decoupled_sliding else None
        self._cameras: dict[str, Camera] = {}
        self.scene_option = mujoco.MjvOption()
        self.scene_option.geomgroup[3] = 0  # collision-only geoms of meshes and the robot stay hidden
        self.scene_option.sitegroup[:] = 0  # sites are frames, not things a camera sees
        self.hand_controller: Callable[[Simulator], None] | None = None  # runs every step
        self.observers: list[Callable[[Simulator], None]] = []  # called after every step (a video)
        self.conveyor: Conveyor | None = None  # the benchmarking cell's belt, beam and load cells (sim.conveyor)
        if world.scene.conveyor is not None:
            from autograsp.sim.conveyor import Conveyor

            self.conveyor = Conveyor(self)
        self._mulM_out = np.zeros(m.nv)
        self._acc_buf = np.zeros(m.nv)
        self.reset()

    def belt(self) -> Conveyor:
        """The benchmarking cell's conveyor.

        Raises:
            ConfigError: the scene has none (``conveyor:`` in the scene, or
                ``world.scene.benchmark_cell``)."""
        if self.conveyor is None:
            raise ConfigError("this scene has no conveyor (scene key 'conveyor'; the cell: world.scene.benchmark_cell)")
        return self.conveyor

    def _subtree_bodies(self, roots: list[str]) -> set[int]:
        m = self.model
        ids = {m.body(r).id for r in roots if mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, r) >= 0}
        out = set()
        for b in range(m.nbody):
            a = b
            while a > 0:
                if a in ids:
                    out.add(b)
                    break
                a = m.body_parentid[a]
        return out

    # --- time and state -------------------------------------------------------------
    def reset(self) -> None:
        """Robot at home, hand open, head aimed at the table, objects where placed."""
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        d.qpos[:] = self.world.home_qpos
        d.ctrl[:] = 0.0
        d.ctrl[self.hand_act] = self.hand_open
        self._hand_goal = None
        if len(self.head_act):
            d.ctrl[self.head_act] = head_aim(self.world.scene)
        mujoco.mj_forward(m, d)

    @property
    def t(self) -> float:
        return float(self.data.time)

    @property
    def dt(self) -> float:
        return float(self.model.opt.timestep)

    def arm_q(self) -> np.ndarray:
        return self.data.qpos[self.arm_qadr].copy()

    def arm_qd(self) -> np.ndarray:
        return self.data.qvel[self.arm_dadr].copy()

    def arm_tau(self) -> np.ndarray:
        """Torques the arm's actuators apply [N m]."""
        return self.data.actuator_force[self.arm_act].copy()

    def hand_q(self) -> np.ndarray:
        return self.data.qpos[self.hand_qadr].copy()

    def hand_posture(self) -> np.ndarray:
        """Positions of every hand joint (``hand_posture_qadr``: the fingers', then the spread)."""
        return self.data.qpos[self.hand_posture_qadr].copy()

    def tcp_pose(self) -> Pose:
        """Pose of the hand's grasp frame in the world, from the robot's own kinematics."""
        d = self.data
        return Pose.from_pos_mat(d.site_xpos[self.tcp_id], d.site_xmat[self.tcp_id].reshape(3, 3))

    def wrench(self) -> np.ndarray:
        """(6,) wrist force [N] and torque [N m] in the sensor frame (exact)."""
        if self._ft is None:
            raise CommandError("this robot has no wrist force/torque sensor (robot.external_arm.ft_force)")
        f, tq = self._ft
        true = np.concatenate([self.data.sensordata[f:f + 3], self.data.sensordata[tq:tq + 3]])
        return true

    def knuckle_torques(self) -> np.ndarray:
        """Flexion torque at each knuckle [N m] (the strain gauges); empty for a parallel gripper."""
        return self.data.sensordata[self.knuckle_adr].copy()

    def finger_touch(self) -> np.ndarray:
        """Normal force [N] each finger's tactile pads sense (all phalanges summed); empty
        for a hand without them."""
        d = self.data.sensordata
        return np.array([d[a].sum() for a in self.touch_adr])

    def hand_contacts(self) -> list[Contact]:
        """Contacts between the hand and anything else."""
        names = self.hand_body_names
        return [c for c in self.contacts() if c.body1 in names or c.body2 in names]

    def normal_force(self, body: str, geom_prefix: str = "") -> float:
        """Total normal force [N] of the contacts that involve ``body`` (and, if given, a
        geom whose name starts with ``geom_prefix``)."""
        m, d = self.model, self.data
        bid = m.body(body).id
        f6 = np.zeros(6)
        total = 0.0
        for i in range(d.ncon):
            c = d.contact[i]
            if bid not in (m.geom_bodyid[c.geom1], m.geom_bodyid[c.geom2]):
                continue
            if geom_prefix and not (m.geom(c.geom1).name.startswith(geom_prefix)
                                    or m.geom(c.geom2).name.startswith(geom_prefix)):
                continue
            mujoco.mj_contactForce(m, d, i, f6)
            total += f6[0]
        return total

    def contacts(self) -> list[Contact]:
        m, d = self.model, self.data
        out = []
        f6 = np.zeros(6)
        for i in range(d.ncon):
            c = d.contact[i]
            mujoco.mj_contactForce(m, d, i, f6)
            b1, b2 = m.geom_bodyid[c.geom1], m.geom_bodyid[c.geom2]
            out.append(Contact(m.body(b1).name, m.body(b2).name, m.geom(c.geom1).name, m.geom(c.geom2).name,
                               c.pos.copy(), float(f6[0])))
        return out

    # --- ground truth (metrics, labels, oracle) -----------------------------------------
    def object_pose(self, name: str) -> Pose:
        """Ground-truth pose ``X_WO`` of an object. Not for the autonomous path."""
        b = self.object_body[name]
        return Pose.from_pos_quat(self.data.xpos[b], self.data.xquat[b])

    def object_speed(self, name: str) -> tuple[float, float]:
        """Ground-truth linear [m/s] and angular [rad/s] speed of an object."""
        v = np.zeros(6)
        mujoco.mj_objectVelocity(self.model, self.data, mujoco.mjtObj.mjOBJ_BODY, self.object_body[name], v, 0)
        return float(np.linalg.norm(v[3:])), float(np.linalg.norm(v[:3]))

    # --- commands ----------------------------------------------------------------------
    def set_arm_torque(self, tau: np.ndarray) -> None:
        """Command arm torques [N m]; clipped to the torque limits by the actuators."""
        tau = np.asarray(tau, dtype=float)
        n = len(self.arm_limits)
        if tau.shape != (n,):
            raise CommandError(f"arm torque: shape {tau.shape}; expected ({n},)")
        if not np.all(np.isfinite(tau)):
            raise CommandError(f"arm torque: non-finite command {tau.tolist()}; every entry must be finite")
        self.data.ctrl[self.arm_act] = tau

    def set_hand(self, ctrl: np.ndarray) -> None:
        """Command the hand's actuators (see ``HandConfig`` for their meaning); with a
        ``ctrl_speed``, the command moves there at that speed."""
        ctrl = np.asarray(ctrl, dtype=float).reshape(-1)
        if ctrl.shape != (len(self.hand_act),) or not np.all(np.isfinite(ctrl)):
            raise CommandError(f"hand command: got {ctrl.tolist()}; expected {len(self.hand_act)} finite values")
        self._command_hand(ctrl)

    def _command_hand(self, ctrl: np.ndarray) -> None:
        if self.hand_speed is None:
            self.data.ctrl[self.hand_act] = ctrl
        else:
            self._hand_goal = np.array(ctrl, dtype=float)

    def _ramp_hand(self) -> None:
        d, goal = self.data, self._hand_goal
        assert goal is not None and self.hand_speed is not None
        now = d.ctrl[self.hand_act]
        step = self.hand_speed * self.dt
        d.ctrl[self.hand_act] = now + np.clip(goal - now, -step, step)
        if np.all(np.abs(goal - d.ctrl[self.hand_act]) < 1e-12):
            self._hand_goal = None

    def open_hand(self) -> None:
        self._command_hand(self.hand_open)
        if self.spread_act is not None:
            self.data.ctrl[self.spread_act] = 0.0

    def release_hand(self) -> None:
        """Open wide to let go; a three-finger hand also spreads, freeing an object wedged
        between its two side-by-side fingers."""
        self._command_hand(self.hand_release)
        if self.spread_act is not None:
            self.data.ctrl[self.spread_act] = self.world.robot.hand.release_spread

    def close_hand(self) -> None:
        self._command_hand(self.hand_close)

    def set_head(self, pan: float, tilt: float) -> None:
        if not len(self.head_act):
            raise CommandError("this robot has no head (robot.head: false)")
        if not (np.isfinite(pan) and np.isfinite(tilt)):
            raise CommandError(f"head command: got pan={pan}, tilt={tilt}; expected finite angles [rad]")
        self.data.ctrl[self.head_act] = (pan, tilt)

    def set_base(self, x: float, y: float, yaw: float) -> None:
        """Command the mobile base to (x, y, yaw) relative to its start [m, rad]."""
        if not len(self.base_act):
            raise CommandError("this robot has a fixed base (robot.base: fixed)")
        cmd = np.array([x, y, yaw], dtype=float)
        if not np.all(np.isfinite(cmd)):
            raise CommandError(f"base command: got {cmd.tolist()}; expected finite values")
        self.data.ctrl[self.base_act] = cmd

    # --- stepping ----------------------------------------------------------------------
    def step(self, controller: ArmController | None = None, n: int = 1) -> None:
        """Advance ``n`` steps; ``controller(sim)`` returns arm torques before each."""
        m, d = self.model, self.data
        hand = self.hand_controller
        belt = self.conveyor
        seen = self.observers
        sliding = self.sliding
        if controller is None and hand is None and belt is None and self._hand_goal is None and not seen and sliding is None:
            mujoco.mj_step(m, d, n)
            return
        act = self.arm_act
        for _ in range(n):
            mujoco.mj_step1(m, d)
            if self._hand_goal is not None:
                self._ramp_hand()
            if hand is not None:
                hand(self)
            if controller is not None:
                tau = controller(self)
                if type(tau) is not np.ndarray:
                    tau = np.asarray(tau, dtype=float)
                if not math.isfinite(tau @ tau):  # one dot product: NaN or inf anywhere
                    raise CommandError(f"arm torque: controller returned a non-finite command {np.asarray(tau).tolist()}")
                d.ctrl[act] = tau
            if sliding is not None:
                sliding(m, d)
            mujoco.mj_step2(m, d)
            if belt is not None:
                belt.after_step()
            for f in seen:
                f(self)

    def run(self, controller: ArmController | None, duration: float,
            until: Callable[[Simulator], bool] | None = None,
            on_step: Callable[[Simulator], None] | None = None) -> bool:
        """Step for ``duration`` [s] or until ``until(sim)`` is true; returns whether it was."""
        n = int(round(duration / self.dt))
        for _ in range(n):
            self.step(controller)
            if on_step is not None:
                on_step(self)
            if until is not None and until(self):
                return True
        return False

    def sensed_qpos(self) -> np.ndarray:
        """The whole state vector, exact (a controller run on the simulator directly, as
        the control benchmarks do; the autonomous path reads ``SimRobot.sensed_qpos``)."""
        return self.data.qpos.copy()

    def sensed_qvel(self) -> np.ndarray:
        return self.data.qvel.copy()

    def bias_torques(self) -> np.ndarray:
        """The arm's gravity and Coriolis torques [N m] (after ``mj_step1``), exact (a
        passive joint's, through the linkage, on the motors that drive it)."""
        if self._coupled is not None:
            v, C = self._coupled
            return C.T @ self.data.qfrc_bias[v]
        return self.data.qfrc_bias[self.arm_dadr].copy()

    def inertia_times(self, qdd: np.ndarray) -> np.ndarray:
        """The arm's ``M(q) qdd`` [N m] (after ``mj_step1``), exact."""
        self._acc_buf[:] = 0.0
        if self._coupled is not None:
            v, C = self._coupled
            self._acc_buf[v] = C @ qdd
            return C.T @ self.mass_matrix_times(self._acc_buf)[v]
        self._acc_buf[self.arm_dadr] = qdd
        return self.mass_matrix_times(self._acc_buf)[self.arm_dadr].copy()

    def mass_matrix_times(self, v: np.ndarray) -> np.ndarray:
        """``M(q) v`` for a full-size velocity vector (current state, after ``mj_step1``)."""
        mujoco.mj_mulM(self.model, self.data, self._mulM_out, v)
        return self._mulM_out

    # --- rendering ---------------------------------------------------------------------
    def renderer(self, width: int, height: int) -> mujoco.Renderer:
        key = (width, height)
        if key not in self._renderers:
            r = mujoco.Renderer(self.model, height, width)
            r.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
            r.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
            r.scene.flags[mujoco.mjtRndFlag.mjRND_SKYBOX] = 0
            self._renderers[key] = r
        return self._renderers[key]

    def camera(self, name: str) -> Camera:
        """The scene's camera ``name`` at its configured size and noise."""
        if name not in self._cameras:
            specs = {c.name: c for c in self.world.scene.cameras}
            c = specs.get(name)
            if c is None:
                return Camera(self, name, 640, 480, None, 0.0, self.rng)  # raises, naming the cameras
            self._cameras[name] = Camera(self, name, c.width, c.height, c.fovy, c.depth_noise or 0.0,
                                         np.random.default_rng([self.world.scene.seed, 2, len(self._cameras)]))
        return self._cameras[name]

    def close(self) -> None:
        for r in self._renderers.values():
            r.close()
        self._renderers.clear()

    def __enter__(self) -> Simulator:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
