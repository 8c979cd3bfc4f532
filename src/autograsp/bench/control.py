"""``autograsp bench control``: the control stack of seed 001 §3.4 measured.

Metrics (issue: control):
- ``joint_tracking_rms_rad``: RMS joint error on ``n`` seeded minimum-jerk trajectories of
  1.0 s between random configurations (each joint moves up to 1 rad, arm carrying
  nothing), low PD gains (250 ms rise time) + the model's feedforward (goal <= 0.002);
  ``joint_tracking_rms_rad_pd_only`` with the feedforward off, and
  ``model_error_tracking_rms_rad`` with the controller's link masses 10 % too high;
- ``compliance_mm_per_20n``: hand deflection under a 20 N horizontal push while holding
  still (goal >= 10 mm);
- ``force_rms_error_n``: pressing the closed hand down with 10 N while moving 10 cm along
  +x, away from the arm's base, at 5 cm/s (0.1 s ramps; force in z, position in x/y), the
  pads (friction 1.2) on the table (0.8); the normal force as the wrist sensor puts it
  out through its electronics' low-pass (``ft_filter``, 73 Hz) (goal <= 0.5);
  ``_unfiltered`` the same reading unfiltered, ``_contact`` the simulator's contact
  force; ``force_lateral_error_mm``: RMS x/y error against the moving target (goal <= 2).
  ``_toward_base`` slides the other way; ``_mu*`` set the pads' and the table's friction
  to that value; ``_convex`` runs MuJoCo's contact model as it is, without
  ``physics.decoupled_sliding`` (``autograsp.sim.sliding``: its sliding contacts' normal
  force carries a friction term that pushes a heavy body off the surface).
  ``force_painleve_friction``: the friction above which sliding away from the base is in
  Painleve's regime in that pose (the arm's inverse operational inertia at the pad
  couples a tangential force into the normal acceleration more strongly than the normal
  force itself): the force loop has to hold the pad on (with a force gain of 0.1 it
  chattered there, 10 N RMS at friction 1.2; with the default 1.0 it does not).
  ``force_rms_error_n_pads_alone`` drags the pads alone on ideal joints (2 kg, no
  rotation) with exactly 10 N (``_convex``: MuJoCo's model as it is);
- ``mass_comp_sag_mm``: sag of the hand holding a 1 kg object with eq. 5 on (goal <= 1),
  ``mass_comp_sag_mm_off`` without it;
- ``finger_force_error_n``: largest steady-state error of the three fingers closing on a
  6 cm cylinder with 5 N each, read after 5 s (goal <= 0.3); ``fingers_stopped_on_object``:
  1.0 when every finger ends in contact with the object; ``finger_force_error_n_knuckle_only`` without
  the tactile trim (eq. 2 on the knuckle torque alone).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from autograsp.behaviors.oracle_pick import OraclePicker, top_down_grasp
from autograsp.control.base import Payload
from autograsp.control.cartesian import CartesianController
from autograsp.control.fingers import FingerController
from autograsp.control.joint import JointPD, low_gains
from autograsp.control.model import RobotModel
from autograsp.control.trajectory import JointTrajectory
from autograsp.primitives.cartesian_force import force_gains
from autograsp.sim.robot import SimRobot
from autograsp.sim.settle import settle
from autograsp.sim.simulator import Simulator
from autograsp.sim.sliding import SlidingNormal
from autograsp.spatial import Pose
from autograsp.world.build import build_world
from autograsp.world.objects import ObjectSpec, PlacementHint
from autograsp.world.scene import PhysicsSpec, RobotSpec, SceneSpec, SensorSpec, TableSpec

DEFAULT_N = 20
GOALS = {"joint_tracking_rms_rad": "<= 0.002", "compliance_mm_per_20n": ">= 10", "force_rms_error_n": "<= 0.5",
         "force_lateral_error_mm": "<= 2", "mass_comp_sag_mm": "<= 1", "finger_force_error_n": "<= 0.3"}
FRICTION_SWEEP = (0.3, 0.8, 1.0, 1.2)
FT_CUTOFF_HZ = 73.0
DOWN = np.array([[1.0, 0, 0], [0, -1.0, 0], [0, 0, -1.0]])


def _free_arm_world():
    """The arm alone: table and bin out of reach, so random motions hit nothing."""
    return build_world(SceneSpec(table=TableSpec(center=(3.0, 3.0)), bin=None,
                                 robot=RobotSpec(head=False), cameras=[]))


def _random_pairs(world, n: int, rng: np.random.Generator) -> list[tuple[np.ndarray, np.ndarray]]:
    """Start/goal pairs whose straight joint-space path keeps the arm above z = 0.25 m."""
    model = RobotModel(world)
    limits = np.array([world.model.jnt_range[world.model.joint(j).id] for j in world.robot.arm_joints])
    rng_lo, rng_hi = limits[:, 0], limits[:, 1]
    links = [model.model.joint(j).bodyid[0] for j in model.config.arm_joints]
    pairs: list[tuple[np.ndarray, np.ndarray]] = []
    while len(pairs) < n:
        a = rng.uniform(rng_lo + 0.1, rng_hi - 0.1)
        b = np.clip(a + rng.uniform(-1.0, 1.0, size=a.shape), rng_lo + 0.05, rng_hi - 0.05)
        ok = True
        for s in np.linspace(0, 1, 6):
            model.set_arm(a + s * (b - a))
            model.kinematics()
            if model.data.xpos[links, 2].min() < 0.25 or model.tcp_pose().pos[2] < 0.25:
                ok = False
                break
        if ok:
            pairs.append((a, b))
    return pairs


def joint_tracking(n: int, seed: int, feedforward: bool = True, mass_scale: float = 1.0) -> float:
    world = _free_arm_world()
    pairs = _random_pairs(world, n, np.random.default_rng(seed))
    errs = []
    for a, b in pairs:
        sim = Simulator(world)
        sim.data.qpos[sim.arm_qadr] = a
        mujoco.mj_forward(sim.model, sim.data)
        kp, kd = low_gains(RobotModel(world), a)
        ctl = JointPD(sim, kp, kd, feedforward=feedforward, model=RobotModel(world, mass_scale=mass_scale))
        ctl.follow(JointTrajectory(np.array([0.0, 1.0]), np.array([a, b])), sim.t)
        def log(s, c=ctl) -> None:
            errs.append(c.last_error.copy())

        sim.run(ctl, 1.0, on_step=log)
    return float(np.sqrt(np.mean(np.square(errs))))


def _ready(hand: str, objects=(), z=0.12, decoupled: bool = True):
    world = build_world(SceneSpec(objects=list(objects), bin=None, robot=RobotSpec(hand=hand, head=False), cameras=[],
                                  physics=PhysicsSpec(decoupled_sliding=decoupled)))
    sim = Simulator(world)
    picker = OraclePicker(sim, np.random.default_rng(0))
    settle(sim, picker.ctl)
    return world, sim, picker


def compliance(seed: int) -> float:
    world, sim, picker = _ready("three_finger")
    top = world.scene.table.top_z
    r = picker._solve(Pose.from_pos_mat(np.array([0.45, 0.0, top + 0.25]), DOWN), picker.ready_q())
    picker.move([r.q])
    rm = RobotModel(world)
    kp, kd = low_gains(rm, r.q)
    ctl = JointPD(sim, kp, kd, model=rm)
    ctl.hold(r.q)
    sim.run(ctl, 0.5)
    p0 = sim.tcp_pose().pos
    hand = sim.model.body("hand/hand").id
    sim.data.xfrc_applied[hand, :3] = [20.0, 0.0, 0.0]
    sim.run(ctl, 2.0)
    sim.data.xfrc_applied[hand] = 0.0
    return 1000 * float(np.linalg.norm(sim.tcp_pose().pos - p0))


def _slide(t: float, dist: float = 0.1, speed: float = 0.05, ramp: float = 0.1) -> tuple[float, float]:
    """Trapezoidal profile: position and velocity along the slide at time ``t``."""
    acc = speed / ramp
    cruise = dist / speed - ramp  # duration at full speed
    if t < ramp:
        return 0.5 * acc * t * t, acc * t
    if t < ramp + cruise:
        return 0.5 * speed * ramp + speed * (t - ramp), speed
    t3 = min(t - ramp - cruise, ramp)
    return dist - 0.5 * acc * (ramp - t3) ** 2, acc * (ramp - t3)


def _set_friction(model: mujoco.MjModel, geoms: list[int], mu: float) -> None:
    # MuJoCo takes the larger friction of two touching geoms, so both sides are set.
    for g in geoms:
        model.geom_friction[g, 0] = mu


def _pad_and_table(model: mujoco.MjModel) -> list[int]:
    return [g for g in range(model.ngeom) if "pad" in model.geom(g).name or model.geom(g).name == "table_top"]


def ft_filter(x: np.ndarray, dt: float, cutoff_hz: float = FT_CUTOFF_HZ) -> np.ndarray:
    """What a wrist F/T sensor's electronics put out for the true signal ``x`` sampled
    every ``dt`` [s]: a causal second-order Butterworth low-pass at ``cutoff_hz``
    (ATI's Net F/T offers 838, 326, 152, 73, 35, 18 and 8 Hz; 73 Hz is the one nearest a
    fifth of a 500 Hz control rate)."""
    from scipy.signal import butter, lfilter, lfilter_zi

    b, a = butter(2, cutoff_hz, fs=1.0 / dt)
    return lfilter(b, a, x, zi=lfilter_zi(b, a) * x[0])[0]


@dataclass(frozen=True)
class ForceRun:
    """One press-and-slide: RMS errors of the normal force [N] as the wrist sensor reads
    it through its filter, as it reads it unfiltered, and in the simulator's contacts; the
    RMS position error along the surface [mm]."""

    wrist: float
    unfiltered: float
    contact: float
    lateral_mm: float


def force_tracking(hand: str = "parallel", friction: float | None = None, direction: float = 1.0,
                   decoupled: bool = True) -> ForceRun:
    """Press the closed hand on the table with 10 N and slide it 10 cm at 5 cm/s along
    ``direction`` * x (+1: away from the arm's base); ``friction`` sets the pads' and the
    table's; ``decoupled``: ``physics.decoupled_sliding``."""
    world, sim, picker = _ready(hand, decoupled=decoupled)
    if friction is not None:
        _set_friction(sim.model, _pad_and_table(sim.model), friction)
    top = world.scene.table.top_z
    # Pads just above the table, hand closed.
    r = picker._solve(Pose.from_pos_mat(np.array([0.4, 0.0, top + 0.025]), DOWN), picker.ready_q())
    picker.move([r.q])
    sim.close_hand()
    picker.wait(0.5)
    rm = RobotModel(world)
    kp, kd = low_gains(rm, sim.arm_q())
    cc = CartesianController(sim, JointPD(sim, kp, kd, model=rm), rm, gains=force_gains("z"))
    X0 = cc.pose()
    F = np.array([0.0, 0.0, 10.0, 0.0, 0.0, 0.0])  # task z points down: press on the table
    cc.set_target(X0, force=F)
    sim.run(cc, 1.0)
    forces, lateral, sensed = [], [], []
    t0 = sim.t

    def on_step(s) -> None:
        x, v = _slide(s.t - t0)
        target = X0.pos + direction * np.array([x, 0.0, 0.0])
        cc.set_target(Pose(target, X0.quat), twist=direction * np.array([v, 0, 0, 0, 0, 0]), force=F)
        forces.append(s.normal_force("table"))
        sensed.append(cc.measured_force()[2])
        lateral.append(s.tcp_pose().pos[:2] - target[:2])

    sim.run(cc, 2.2, on_step=on_step)

    def rms(f) -> float:
        return float(np.sqrt(np.mean((np.asarray(f) - 10.0) ** 2)))

    return ForceRun(rms(ft_filter(np.array(sensed), sim.dt)), rms(sensed), rms(forces),
                    1000 * float(np.sqrt(np.mean(np.sum(np.square(lateral), 1)))))


def painleve_friction(hand: str = "parallel") -> float:
    """The friction above which dragging the pads away from the arm's base, in
    ``force_tracking``'s pose, is in Painleve's regime: ``(A^-1)_zz / (A^-1)_zx`` of the
    arm's inverse operational-space inertia at a pad's face. Above it the friction force
    accelerates the pad into the table faster than the normal force pushes it out; for
    the rigid arm alone no contact force is then consistent with Coulomb friction, and
    the force controller's feedback is what keeps the pad on the surface."""
    world, sim, picker = _ready(hand)
    top = world.scene.table.top_z
    r = picker._solve(Pose.from_pos_mat(np.array([0.4, 0.0, top + 0.025]), DOWN), picker.ready_q())
    picker.move([r.q])
    sim.close_hand()
    picker.wait(0.5)
    m, d = sim.model, sim.data
    pad = next(g for g in range(m.ngeom) if "pad" in m.geom(g).name)
    touch = d.geom_xpos[pad] - np.array([0.0, 0.0, m.geom_size[pad, 2]])  # the pad's face
    J = np.zeros((3, m.nv))
    mujoco.mj_jac(m, d, J, None, touch, m.geom_bodyid[pad])
    MinvJT = np.zeros((3, m.nv))
    mujoco.mj_solveM(m, d, MinvJT, J)
    A = J @ MinvJT.T
    return float(A[2, 2] / abs(A[0, 2]))


def pads_alone(friction: float | None = None, decoupled: bool = True) -> float:
    """Normal-force RMS error [N] of the gripper's closed pads alone, held upright by ideal
    joints (slide x, slide z, no rotation; 2 kg behind them), pressed down with exactly
    10 N and dragged along the same profile: the error the simulator's contact model has
    with no robot and no controller in the loop (``decoupled``: ``sim.sliding`` on)."""
    world = build_world(SceneSpec(objects=[], bin=None, robot=RobotSpec(hand="parallel", head=False), cameras=[]))
    m = world.model
    pads = [g for g in range(m.ngeom) if "pad" in m.geom(g).name]
    table = m.geom("table_top")
    top = world.scene.table.top_z
    spec = mujoco.MjSpec()
    spec.option.timestep = m.opt.timestep
    spec.option.cone, spec.option.impratio = int(m.opt.cone), float(m.opt.impratio)
    spec.option.noslip_iterations = int(m.opt.noslip_iterations)
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=table.size, pos=[0, 0, top - table.size[2]],
                            friction=table.friction if friction is None else [friction, *table.friction[1:]])
    h = float(m.geom_size[pads[0], 2])
    body = spec.worldbody.add_body(pos=[0, 0, top + h])
    body.add_joint(name="x", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1, 0, 0])
    body.add_joint(name="z", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 0, 1])
    mass = 2.0
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.005], mass=mass, contype=0, conaffinity=0)
    for g in pads:
        fr = m.geom_friction[g] if friction is None else [friction, *m.geom_friction[g, 1:]]
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=m.geom_size[g], pos=[0, 0.004 * np.sign(m.geom_pos[g, 1]), 0],
                      friction=fr, condim=int(m.geom_condim[g]), solref=m.geom_solref[g], solimp=m.geom_solimp[g],
                      mass=1e-6)
    model = spec.compile()
    d = mujoco.MjData(model)
    sliding = SlidingNormal() if decoupled else None
    kx, dx = 800.0, 2 * np.sqrt(800.0 * mass)
    forces = []
    n_settle = int(1.0 / model.opt.timestep)
    for i in range(n_settle + int(2.2 / model.opt.timestep)):
        t = max(0.0, d.time - 1.0)
        x, v = _slide(t) if i >= n_settle else (0.0, 0.0)
        mujoco.mj_step1(model, d)
        # Weight cancelled, 10 N down, x dragged by a stiff spring to the profile.
        d.qfrc_applied[:] = [kx * (x - d.qpos[0]) + dx * (v - d.qvel[0]), mass * 9.81 - 10.0]
        if sliding is not None:
            sliding(model, d)
        mujoco.mj_step2(model, d)
        if i >= n_settle:
            total, f6 = 0.0, np.zeros(6)
            for c in range(d.ncon):
                mujoco.mj_contactForce(model, d, c, f6)
                total += f6[0]
            forces.append(total)
    return float(np.sqrt(np.mean((np.array(forces) - 10.0) ** 2)))


def mass_comp_sag(compensate: bool) -> float:
    box = ObjectSpec(kind="box", size=(0.05, 0.05, 0.08), mass=1.0, name="payload", place=PlacementHint(x=0.45, y=0.05, yaw=0.0))
    world, sim, picker = _ready("parallel", [box])
    lift = picker.grasp_and_lift("payload")
    if not lift.success:
        return float("nan")
    q = sim.arm_q()
    rm = RobotModel(world)
    kp, kd = low_gains(rm, q)
    X = sim.tcp_pose()
    com_E = (X.inverse() @ sim.object_pose("payload")).pos  # the object model's offset
    ctl = JointPD(sim, kp, kd, model=rm, payload=Payload(1.0, tuple(com_E)) if compensate else None)
    ctl.hold(q)
    # The commanded pose: forward kinematics of the held configuration.
    rm.set_arm(q)
    rm.kinematics()
    target = rm.tcp_pose().pos
    sim.run(ctl, 3.0)
    return 1000 * float(np.linalg.norm(sim.tcp_pose().pos - target))


def finger_force(force: float = 5.0, ki_touch: float = 3.0) -> tuple[float, bool, list[float], list[float]]:
    """(largest error [N], every finger on the object, contact normal force per finger [N],
    what the tactile pads read [N])."""
    cyl = ObjectSpec(kind="cylinder", size=(0.03, 0.12), mass=1.5, name="cyl", place=PlacementHint(x=0.45, y=0.0, yaw=0.0))
    world, sim, picker = _ready("three_finger", [cyl])
    g = top_down_grasp(sim, "cyl")
    plan, _ = picker._plan(g, picker.ready_q())
    picker.move([picker.ready_q(), plan[0]])
    picker.move([plan[1]], max_vel=0.5)
    robot = SimRobot(sim, sensors=SensorSpec(mode="exact"))
    fc = FingerController(robot, kp=0.0, kd=0.05, lp=0.3, ki_touch=ki_touch)
    fc.set_position(fc.position())
    robot.hand_controller = fc
    fc.set_force(force)
    picker.wait(5.0)
    f = [sim.normal_force("cyl", f"hand/{n}") for n in ("f1", "f2", "f3")]
    return float(max(abs(x - force) for x in f)), all(x > 0.5 for x in f), f, sim.finger_touch().tolist()


def run(n: int = 20, seed: int = 0, workers: int = 1, progress: bool = True) -> tuple[dict, dict, list[dict]]:
    from tqdm import tqdm

    steps = ["tracking", "pd_only", "model_error", "compliance", "force", "mass_comp", "fingers"]
    bar = tqdm(total=len(steps), desc="control", disable=not progress)
    m: dict = {}
    m["joint_tracking_rms_rad"] = joint_tracking(n, seed)
    bar.update()
    m["joint_tracking_rms_rad_pd_only"] = joint_tracking(n, seed, feedforward=False)
    bar.update()
    m["model_error_tracking_rms_rad"] = joint_tracking(n, seed, mass_scale=1.1)
    bar.update()
    m["compliance_mm_per_20n"] = compliance(seed)
    bar.update()
    f = force_tracking()
    m["force_rms_error_n"], m["force_rms_error_n_unfiltered"] = f.wrist, f.unfiltered
    m["force_rms_error_n_contact"], m["force_lateral_error_mm"] = f.contact, f.lateral_mm
    m["force_rms_error_n_toward_base"] = force_tracking(direction=-1.0).wrist
    m["force_rms_error_n_convex"] = force_tracking(decoupled=False).wrist
    m["force_rms_error_n_convex_toward_base"] = force_tracking(direction=-1.0, decoupled=False).wrist
    m["force_painleve_friction"] = painleve_friction()
    m["force_rms_error_n_pads_alone"] = pads_alone()
    m["force_rms_error_n_pads_alone_convex"] = pads_alone(decoupled=False)
    for mu in FRICTION_SWEEP:
        tag = f"mu{mu:g}".replace(".", "")
        m[f"force_rms_error_n_{tag}"] = force_tracking(friction=mu).wrist
        m[f"force_rms_error_n_{tag}_toward_base"] = force_tracking(friction=mu, direction=-1.0).wrist
    bar.update()
    m["mass_comp_sag_mm"] = mass_comp_sag(True)
    m["mass_comp_sag_mm_off"] = mass_comp_sag(False)
    bar.update()
    err, stopped, forces, _ = finger_force()
    m["finger_force_error_n"], m["fingers_stopped_on_object"] = err, 1.0 if stopped else 0.0
    m["finger_force_error_n_knuckle_only"] = finger_force(ki_touch=0.0)[0]
    bar.update()
    bar.close()
    config = {"trajectories": n, "trajectory": "min-jerk, 1.0 s, each joint up to 1 rad", "gains": "rise 0.25 s, zeta 1.1",
              "force_task": "parallel gripper, 10 N down, 10 cm along +x (away from the base) at 5 cm/s, table friction 0.8 "
                            "(pads 1.2: contact 1.2); wrist sensor through a 2nd-order 73 Hz low-pass",
              "model_error": "link masses and inertias x1.1", "finger_task": "6 cm cylinder, 5 N per finger, read after 5 s; knuckle-torque loop (eq. 2) with tactile trim ki 3/s",
              "workers": 1}
    rows = [{"case": "fingers", "forces_n": forces}]
    return m, config, rows
