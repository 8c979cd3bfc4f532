"""The sliding contacts' normal force (autograsp.sim.sliding): what it fixes, and that
Coulomb's law holds with it."""

import mujoco
import numpy as np
import pytest

from autograsp.sim.simulator import Simulator
from autograsp.sim.sliding import SlidingNormal
from autograsp.world.build import build_world
from autograsp.world.scene import PhysicsSpec, SceneSpec


def _spec(mu: float) -> mujoco.MjSpec:
    spec = mujoco.MjSpec()
    o = spec.option
    o.timestep, o.cone, o.impratio, o.noslip_iterations = 0.002, mujoco.mjtCone.mjCONE_ELLIPTIC, 10.0, 3
    o.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.5, 0.5, 0.02], pos=[0, 0, -0.02],
                            friction=[mu, 0.005, 0.0001])
    return spec


def _step(m, d, fix: SlidingNormal | None) -> None:
    mujoco.mj_step1(m, d)
    if fix is not None:
        fix(m, d)
    mujoco.mj_step2(m, d)


def _drag(mass: float, fix: SlidingNormal | None, mu: float = 1.2) -> float:
    """RMS error [N] of the normal force of a 2 cm block pressed on the table with 10 N
    (its weight cancelled) and dragged at 5 cm/s by a stiff velocity servo."""
    spec = _spec(mu)
    b = spec.worldbody.add_body(pos=[0, 0, 0.01])
    b.add_joint(type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1, 0, 0], name="x")
    b.add_joint(type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 0, 1])
    b.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.01, 0.01, 0.01], mass=mass, friction=[mu, 0.005, 0.0001])
    spec.add_actuator(target="x", trntype=mujoco.mjtTrn.mjTRN_JOINT).set_to_velocity(kv=3000.0)
    m = spec.compile()
    d = mujoco.MjData(m)
    forces, friction = [], []
    f6 = np.zeros(6)
    for i in range(1000):
        d.ctrl[0] = 0.05 if i >= 300 else 0.0
        d.qfrc_applied[:] = [0.0, mass * 9.81 - 10.0]
        _step(m, d, fix)
        if i >= 400:
            fn = ft = 0.0
            for c in range(d.ncon):
                mujoco.mj_contactForce(m, d, c, f6)
                fn, ft = fn + f6[0], ft + np.linalg.norm(f6[1:3])
            forces.append(fn)
            friction.append(ft)
    if fix is not None:  # Coulomb: the friction force is mu times the normal force
        assert np.mean(friction) == pytest.approx(mu * np.mean(forces), rel=0.01)
        assert d.qvel[0] > 0.04  # it slides
    return float(np.sqrt(np.mean((np.array(forces) - 10.0) ** 2)))


@pytest.mark.parametrize("mass", [0.05, 2.0])
def test_a_dragged_block_keeps_its_normal_force_whatever_the_mass_behind_it(mass):
    assert _drag(mass, SlidingNormal()) < 0.05
    if mass > 1:  # MuJoCo's convex model pushes the heavy one off the table
        assert _drag(mass, None) > 5.0


def _free_box(spec: mujoco.MjSpec, mu: float, pos, quat=(1.0, 0, 0, 0)) -> None:
    b = spec.worldbody.add_body(pos=list(pos), quat=list(quat))
    b.add_freejoint()
    b.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.02, 0.02, 0.02], mass=0.2, friction=[mu, 0.005, 0.0001])


def test_a_sliding_puck_stops_where_coulomb_puts_it():
    mu, v0 = 0.5, 0.5
    spec = _spec(mu)
    _free_box(spec, mu, (0, 0, 0.02))
    m = spec.compile()
    d = mujoco.MjData(m)
    fix = SlidingNormal()
    for _ in range(200):
        _step(m, d, fix)
    d.qvel[0] = v0
    x0 = d.qpos[0]
    for _ in range(500):
        _step(m, d, fix)
    assert d.qpos[0] - x0 == pytest.approx(v0**2 / (2 * mu * 9.81), rel=0.03)
    assert abs(d.qvel[0]) < 1e-3


@pytest.mark.parametrize("deg,mu,slides", [(30, 1.0, False), (45, 0.5, True)])
def test_a_block_on_a_slope_sticks_or_slides_as_coulomb_says(deg, mu, slides):
    th = np.radians(deg)
    spec = mujoco.MjSpec()
    o = spec.option
    o.timestep, o.cone, o.impratio, o.noslip_iterations = 0.002, mujoco.mjtCone.mjCONE_ELLIPTIC, 10.0, 3
    q = (np.cos(th / 2), 0.0, np.sin(th / 2), 0.0)
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[3, 3, 0.1], friction=[mu, 0.005, 0.0001], quat=list(q))
    _free_box(spec, mu, 0.0199 * np.array([np.sin(th), 0, np.cos(th)]), q)
    m = spec.compile()
    d = mujoco.MjData(m)
    fix = SlidingNormal()
    for _ in range(100):
        _step(m, d, fix)
    p0, v0 = d.qpos[:3].copy(), np.linalg.norm(d.qvel[:3])
    for _ in range(250):
        _step(m, d, fix)
    moved = np.linalg.norm(d.qpos[:3] - p0)
    if slides:
        a = 9.81 * (np.sin(th) - mu * np.cos(th))
        assert moved == pytest.approx(v0 * 0.5 + 0.5 * a * 0.5**2, rel=0.03)
    else:
        assert moved < 1e-4


def test_an_object_slipping_in_a_pinch_stops_when_the_pull_ends():
    # Two pads squeeze a 0.5 kg box with 10 N each (friction 1.2: it holds 24 N); a 30 N
    # pull for 50 ms makes it slip; after it, the pinch must catch it again.
    spec = _spec(1.2)
    for side in (-1, 1):
        p = spec.worldbody.add_body(pos=[0.03 * side, 0, 0.5])
        p.add_joint(type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1, 0, 0])
        p.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.005, 0.01, 0.01], mass=0.1, friction=[1.2, 0.005, 0.0001])
    b = spec.worldbody.add_body(pos=[0, 0, 0.5], name="obj")
    b.add_freejoint()
    b.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.025, 0.02, 0.04], mass=0.5, friction=[1.2, 0.005, 0.0001])
    m = spec.compile()
    d = mujoco.MjData(m)
    fix = SlidingNormal()
    obj = m.body("obj").id
    z = []
    for i in range(600):
        mujoco.mj_step1(m, d)
        d.qfrc_applied[:2] = [10.0, -10.0]
        d.xfrc_applied[obj, 2] = -30.0 if 250 <= i < 275 else 0.0
        fix(m, d)
        mujoco.mj_step2(m, d)
        z.append(d.xpos[obj, 2])
    assert z[249] - z[275] > 0.01  # it slipped
    assert z[275] - z[-1] < 0.03 and abs(d.qvel[2 + 2]) < 1e-3  # and was caught


def test_the_simulator_decouples_sliding_unless_the_scene_says_not_to():
    assert Simulator(build_world(SceneSpec(objects=[], cameras=[]))).sliding is not None
    off = SceneSpec(objects=[], cameras=[], physics=PhysicsSpec(decoupled_sliding=False))
    assert Simulator(build_world(off)).sliding is None
