"""``SimRobot``: the simulator behind a ``RobotInterface``, with the sensors of a real robot.

The scene's ``SensorSpec`` sets the noise (``realistic`` by default, ``exact`` for the
simulation as it is): encoder quantisation, noise on the finger tendons, knuckle gauges
and tactile pads, the wrist F/T sensor's noise, bias and drift, odometry that drifts with
the distance the base drives, a camera calibration error, and a structured-light depth
model. Every draw is seeded by the scene's seed (or ``seed``).

It holds the ``Simulator``; what it hands out is sensor readings and the ``cell`` (the
robot and the furniture without the objects). Only benchmarks, the oracle baseline and
tests hold the simulator itself.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import mujoco
import numpy as np

from autograsp.errors import CommandError, ConfigError, UnknownNameError
from autograsp.robots.coupling import coupling
from autograsp.robots.interface import ArmController, HandController, RobotInterface
from autograsp.sim.camera import MJ_TO_CV, Camera
from autograsp.sim.sensors import WrenchNoise, WrenchSensor, noisy_depth, wrench_noise
from autograsp.sim.simulator import Simulator
from autograsp.spatial import Pose
from autograsp.world.build import World, workcell
from autograsp.world.scene import SensorSpec


def _rot(axis_angle: np.ndarray) -> np.ndarray:
    q = np.zeros(4)
    mujoco.mju_axisAngle2Quat(q, axis_angle / max(np.linalg.norm(axis_angle), 1e-12), float(np.linalg.norm(axis_angle)))
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, q)
    return R.reshape(3, 3)


class RobotCamera:
    """A camera as the robot has it: a structured-light depth reading and the pose its
    kinematics and calibration give."""

    def __init__(self, robot: SimRobot, cam: Camera, spec: SensorSpec, rng: np.random.Generator) -> None:
        self._robot, self._cam, self._spec, self._rng = robot, cam, spec, rng
        self.name = cam.name
        self.intrinsics = cam.intrinsics
        self.max_depth = cam.max_depth
        self.width, self.height = cam.width, cam.height
        # A camera's own depth_noise sets the noise level of its realistic model.
        self._model = spec if cam.depth_noise is None else replace(spec, depth_std_1m=cam.depth_noise)
        if spec.exact:
            self._calib = Pose(np.zeros(3), np.array([1.0, 0, 0, 0]))
        else:
            dp = rng.normal(0, spec.camera_pos_std, 3)
            R = _rot(np.radians(rng.normal(0, spec.camera_rot_std_deg, 3)))
            self._calib = Pose.from_pos_mat(dp, R)

    def depth(self, frames: int = 1) -> np.ndarray:
        """The depth image; ``frames`` > 1: the camera's temporal filter, the mean of that
        many consecutive frames where at least half of them read (the scene held still
        meanwhile: one render, fresh sensor noise in each frame)."""
        if frames < 1:
            raise ConfigError(f"frames: got {frames}; expected an integer >= 1")
        if self._spec.exact:
            return self._cam.depth()  # the camera's own Gaussian noise, where it has one
        K = self.intrinsics
        z = self._cam.depth(exact=True)
        if frames == 1:
            return noisy_depth(z, K.fx, K.fy, K.cx, K.cy, self._model, self._rng)
        total = np.zeros(z.shape, np.float32)
        count = np.zeros(z.shape, np.int16)
        for _ in range(frames):
            f = noisy_depth(z, K.fx, K.fy, K.cx, K.cy, self._model, self._rng)
            total += f
            count += f > 0
        return np.where(2 * count >= frames, total / np.maximum(count, 1), 0.0).astype(np.float32)

    def rgb(self) -> np.ndarray:
        """The colour image, with the sensor's per-channel noise unless exact."""
        img = self._cam.rgb()
        if self._spec.exact or not self._spec.rgb_std:
            return img
        noisy = img + self._rng.standard_normal(img.shape, dtype=np.float32) * np.float32(self._spec.rgb_std)
        return np.clip(np.rint(noisy), 0, 255).astype(np.uint8)

    def X_WC(self) -> Pose:
        return self._robot._camera_pose(self._cam.cam_id) @ self._calib


class SimRobot:
    """The ``RobotInterface`` of a simulated robot.

    Args:
        sim: the simulator.
        sensors: the sensor settings (default: the scene's ``sensors``).
        ft_noise: override of the wrist sensor's noise (default: from ``sensors``).
        seed: seeds every sensor draw (default: the scene's seed).
    """

    def __init__(self, sim: Simulator, sensors: SensorSpec | None = None, ft_noise: WrenchNoise | None = None,
                 seed: int | None = None) -> None:
        self._sim = sim
        world = sim.world
        self.sensors = sensors or world.scene.sensors
        self._cell = workcell(world)
        seed = world.scene.seed if seed is None else seed
        self._seed = seed
        rng = np.random.default_rng([seed, 11])
        self._rng = rng
        s = self.sensors
        exact = s.exact
        self._enc = 0.0 if exact else s.encoder_resolution
        self._tendon_std = 0.0 if exact else s.tendon_std
        self._knuckle_std = 0.0 if exact else s.knuckle_std
        self._touch_std = 0.0 if exact else s.touch_std
        noise = ft_noise if ft_noise is not None else wrench_noise(s, np.random.default_rng([seed, 12]))
        self._wrench = WrenchSensor(noise, np.random.default_rng([seed, 13]))
        m = sim.model
        self._d = sim.data
        cfg = world.robot
        self._hand_dadr = m.jnt_dofadr[[m.joint(j).id for j in cfg.hand.joints]].astype(int)
        self._tendon = np.array([m.actuator_trnid[a, 0] for a in sim.hand_act]) if cfg.hand.driver == "tendon" \
            else None
        hj = [m.joint(j).id for j in cfg.head_joints]
        self._head_qadr, self._head_dadr = m.jnt_qposadr[hj].astype(int), m.jnt_dofadr[hj].astype(int)
        bj = [m.joint(j).id for j in cfg.base_joints]
        self._base_qadr, self._base_dadr = m.jnt_qposadr[bj].astype(int), m.jnt_dofadr[bj].astype(int)
        self._base_start = np.array(world.scene.robot.base_pose, dtype=float)
        # Odometry: a scale error per axis and a heading drift per metre, drawn once.
        self._odo_scale = 1.0 + (0.0 if exact else 1.0) * rng.normal(0, s.odometry_drift, 3)
        self._odo_yaw_per_m = 0.0 if exact else np.radians(rng.normal(0, s.odometry_yaw_drift_deg))
        self._odo = np.zeros(3)  # base joints by odometry
        self._odo_true = np.zeros(3)
        self._odo_path = 0.0
        # The robot's own joints in the cell model's state vectors (objects come after them).
        self._nq, self._nv = self._cell.model.nq, self._cell.model.nv
        self._qpos = self._cell.home_qpos.copy()
        m = sim.model
        self._coupling = coupling(m, world.robot.arm_joints, int(m.site_bodyid[m.site(world.robot.tcp_site).id]))
        self._kin = mujoco.MjData(self._cell.model)
        self._kin_t = -1.0
        self._cameras: dict[str, RobotCamera] = {}
        self._hand_ctl: HandController | None = None
        self._head_cmd = sim.data.ctrl[sim.head_act].copy() if len(sim.head_act) else np.zeros(0)
        self._update_odometry()

    # --- what the robot knows ----------------------------------------------------------
    @property
    def cell(self) -> World:
        return self._cell

    # --- clock -------------------------------------------------------------------------
    @property
    def t(self) -> float:
        return float(self._d.time)

    @property
    def dt(self) -> float:
        return self._sim.dt

    def _wrap(self, controller: ArmController | None):
        return None if controller is None else (lambda _sim: controller(self))

    def step(self, controller: ArmController | None = None, n: int = 1) -> None:
        ctl = self._wrap(controller)
        if not len(self._base_qadr):
            self._sim.step(ctl, n)
            return
        for _ in range(n):
            self._sim.step(ctl)
            self._update_odometry()

    def run(self, controller: ArmController | None, duration: float,
            until: Callable[[RobotInterface], bool] | None = None,
            on_step: Callable[[RobotInterface], None] | None = None) -> bool:
        n = int(round(duration / self.dt))
        ctl = self._wrap(controller)
        mobile = len(self._base_qadr) > 0
        sim = self._sim
        for _ in range(n):
            sim.step(ctl)
            if mobile:
                self._update_odometry()
            if on_step is not None:
                on_step(self)
            if until is not None and until(self):
                return True
        return False

    @property
    def hand_controller(self) -> HandController | None:
        return self._hand_ctl

    @hand_controller.setter
    def hand_controller(self, ctl: HandController | None) -> None:
        self._hand_ctl = ctl
        self._sim.hand_controller = None if ctl is None else (lambda _sim: ctl(self))

    # --- the arm -----------------------------------------------------------------------
    @property
    def arm_limits(self) -> np.ndarray:
        return self._sim.arm_limits

    @property
    def torque_limits(self) -> np.ndarray:
        return self._sim.torque_limits

    def arm_q(self) -> np.ndarray:
        q = self._d.qpos[self._sim.arm_qadr]
        if self._enc:
            return np.round(q / self._enc) * self._enc
        return q.copy()

    def arm_qd(self) -> np.ndarray:
        return self._d.qvel[self._sim.arm_dadr].copy()

    def arm_tau(self) -> np.ndarray:
        return self._sim.arm_tau()

    def bias_torques(self) -> np.ndarray:
        return self._sim.bias_torques()

    def inertia_times(self, qdd: np.ndarray) -> np.ndarray:
        return self._sim.inertia_times(qdd)

    def wrench(self) -> np.ndarray:
        return self._wrench.read(self._sim.wrench(), self.t)

    def sensed_qpos(self) -> np.ndarray:
        q = self._qpos
        sim = self._sim
        self._coupling.set_qpos(sim.model, q, self.arm_q())  # a linkage's passive joints from the encoders
        if len(self._head_qadr):
            q[self._head_qadr] = self.head_q()
        q[sim.hand_posture_qadr] = self._d.qpos[sim.hand_posture_qadr]
        if len(self._base_qadr):
            q[self._base_qadr] = self._odo
        return q.copy()

    def sensed_qvel(self) -> np.ndarray:
        v = np.zeros(self._nv)
        sim = self._sim
        v[sim.arm_dadr] = self._d.qvel[sim.arm_dadr]
        if len(self._head_dadr):
            v[self._head_dadr] = self._d.qvel[self._head_dadr]
        if len(self._base_dadr):
            v[self._base_dadr] = self._d.qvel[self._base_dadr]
        return v

    def _kinematics(self) -> mujoco.MjData:
        """The cell model's kinematics at the sensed state (once per time step)."""
        if self._kin_t != self.t:
            self._kin.qpos[:] = self.sensed_qpos()
            mujoco.mj_kinematics(self._cell.model, self._kin)
            mujoco.mj_camlight(self._cell.model, self._kin)
            self._kin_t = self.t
        return self._kin

    def tcp_pose(self) -> Pose:
        d = self._kinematics()
        i = self._sim.tcp_id
        return Pose.from_pos_mat(d.site_xpos[i].copy(), d.site_xmat[i].reshape(3, 3).copy())

    def _camera_pose(self, cam_id: int) -> Pose:
        d = self._kinematics()
        return Pose.from_pos_mat(d.cam_xpos[cam_id].copy(), d.cam_xmat[cam_id].reshape(3, 3) @ MJ_TO_CV)

    # --- the hand ----------------------------------------------------------------------
    def hand_q(self) -> np.ndarray:
        if self._tendon is not None:
            q = self._d.ten_length[self._tendon]
        else:
            q = self._d.qpos[self._sim.hand_qadr]
        if self._tendon_std:
            scale = 1.0 if self._tendon is not None else 0.01
            return q + self._rng.normal(0, scale * self._tendon_std, q.shape)
        return q.copy()

    def hand_qd(self) -> np.ndarray:
        if self._tendon is not None:
            return self._d.ten_velocity[self._tendon].copy()
        return self._d.qvel[self._hand_dadr].copy()

    def hand_posture(self) -> np.ndarray:
        q = self._sim.hand_posture()
        return np.round(q / self._enc) * self._enc if self._enc else q

    def knuckle_torques(self) -> np.ndarray:
        t = np.nan_to_num(self._sim.knuckle_torques(), nan=0.0)
        if self._knuckle_std and len(t):
            t = t + self._rng.normal(0, self._knuckle_std, t.shape)
        return t

    def phalanx_touch(self) -> np.ndarray:
        d = self._d.sensordata
        adr = self._sim.touch_adr
        if not adr:
            return np.zeros((0, 0))
        f = np.nan_to_num(np.array([d[a] for a in adr], dtype=float), nan=0.0)
        if self._touch_std:
            f = np.maximum(f + self._rng.normal(0, self._touch_std, f.shape), 0.0)
        return f

    def pad_contacts(self) -> tuple[np.ndarray, np.ndarray]:
        """Each tactile pad's normal force [N] and centre of pressure in the pad's own frame
        [m] (a taxel array's reading): ((fingers, pads), (fingers, pads, 3)); the centre
        is the pad's middle where it senses nothing."""
        pads = self._pads()
        n_f, n_p = self._pad_shape
        force = np.zeros((n_f, n_p))
        centre = np.zeros((n_f, n_p, 3))
        if not pads:
            return force, centre
        m, d = self._sim.model, self._d
        if d.ncon == 0:
            return force, centre
        # The contacts on a pad, found over the contact arrays at once (a Python loop over
        # every contact, each step the fingers are force-controlled, cost a quarter of a
        # clearing run); in the margin, not in the solver, a contact has no force.
        geoms = d.contact.geom
        on_pad = self._is_pad[geoms] & (d.contact.efc_address >= 0)[:, None]
        f6 = np.zeros(6)
        for i, side in zip(*np.nonzero(on_pad)):
            g = int(geoms[i, side])
            mujoco.mj_contactForce(m, d, int(i), f6)
            if not np.isfinite(f6[0]):  # the solver left this contact without a force
                continue
            fp = pads[g]
            R = d.geom_xmat[g].reshape(3, 3)
            force[fp] += f6[0]
            centre[fp] += f6[0] * (R.T @ (d.contact.pos[i] - d.geom_xpos[g]))
        touched = force > 1e-9
        centre[touched] /= force[touched][:, None]
        if self._touch_std:
            centre[touched] += self._rng.normal(0, 0.001, centre[touched].shape)
        return force, centre

    def _pads(self) -> dict[int, tuple[int, int]]:
        """Geom id of each tactile pad -> (finger, pad)."""
        if not hasattr(self, "_pad_geoms"):
            m = self._sim.model
            hand = self._cell.robot.hand
            self._pad_geoms = {}
            for k, names in enumerate(hand.touch_sensors):
                for j, sname in enumerate(names):
                    site = m.sensor(sname).objid[0]
                    body = m.site_bodyid[site]
                    pads = [g for g in range(m.ngeom) if m.geom_bodyid[g] == body and m.geom(g).name.endswith("_pad")]
                    for g in pads:
                        self._pad_geoms[int(g)] = (k, j)
            self._pad_shape = (len(hand.touch_sensors), max((len(t) for t in hand.touch_sensors), default=0))
            self._is_pad = np.zeros(m.ngeom, dtype=bool)
            self._is_pad[list(self._pad_geoms)] = True
        return self._pad_geoms

    def finger_touch(self) -> np.ndarray:
        f = self.phalanx_touch()
        return f.sum(axis=1) if f.size else np.zeros(0)

    def hand_ctrl(self) -> np.ndarray:
        return self._d.ctrl[self._sim.hand_act].copy()

    def set_hand(self, ctrl: np.ndarray) -> None:
        self._sim.set_hand(ctrl)

    def set_hand_ctrl(self, index, value) -> None:
        ctrl = self.hand_ctrl()
        ctrl[index] = value
        self._sim.set_hand(ctrl)

    def set_spread(self, spread: float) -> None:
        if self._sim.spread_act is None:
            raise CommandError("spread: this hand has no spread actuator")
        if not np.isfinite(spread):
            raise CommandError(f"spread: got {spread!r}; expected a finite angle [rad]")
        self._d.ctrl[self._sim.spread_act] = spread

    def set_grip_force_limit(self, force: float) -> None:
        act = int(self._sim.hand_act[0])
        self._sim.model.actuator_forcerange[act] = (-force, force)

    def open_hand(self) -> None:
        self._sim.open_hand()

    def release_hand(self) -> None:
        self._sim.release_hand()

    def close_hand(self) -> None:
        self._sim.close_hand()

    # --- the rest of the body ----------------------------------------------------------
    def set_arm_torque(self, tau: np.ndarray) -> None:
        self._sim.set_arm_torque(tau)

    def head_q(self) -> np.ndarray:
        q = self._d.qpos[self._head_qadr]
        return np.round(q / self._enc) * self._enc if self._enc else q.copy()

    def head_qd(self) -> np.ndarray:
        return self._d.qvel[self._head_dadr].copy()

    def head_command(self) -> np.ndarray:
        return self._d.ctrl[self._sim.head_act].copy()

    def set_head(self, pan: float, tilt: float) -> None:
        self._sim.set_head(pan, tilt)

    def _update_odometry(self) -> None:
        if not len(self._base_qadr):
            return
        q = self._d.qpos[self._base_qadr]
        dq = q - self._odo_true
        self._odo_true = q.copy()
        dist = float(np.hypot(dq[0], dq[1]))
        self._odo_path += dist
        self._odo = self._odo + dq * self._odo_scale
        self._odo[2] += self._odo_yaw_per_m * dist

    def base_pose(self) -> np.ndarray:
        q, s = self._odo, self._base_start
        if not len(self._base_qadr):
            return s.copy()
        c, sn = np.cos(s[2]), np.sin(s[2])
        return np.array([s[0] + c * q[0] - sn * q[1], s[1] + sn * q[0] + c * q[1], s[2] + q[2]])

    def base_speed(self) -> float:
        if not len(self._base_dadr):
            return 0.0
        return float(np.abs(self._d.qvel[self._base_dadr]).max())

    def set_base(self, x: float, y: float, yaw: float) -> None:
        self._sim.set_base(x, y, yaw)

    def camera(self, name: str) -> RobotCamera:
        if name not in self._cameras:
            if name not in self._cell.cameras:
                raise UnknownNameError(f"camera {name!r} is not in the scene; it has "
                                       f"{', '.join(self._cell.cameras) or 'none'}")
            k = len(self._cameras)
            self._cameras[name] = RobotCamera(self, self._sim.camera(name), self.sensors,
                                              np.random.default_rng([self._seed, 14, k]))
        return self._cameras[name]
