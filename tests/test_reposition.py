"""Base repositioning: Algorithm 1 picks a stance, the base drives there with a
positioning error, and a grasp that was out of reach is reachable (IK) afterwards."""

import numpy as np
import pytest

from autograsp.behaviors.reposition import BaseRepositioner, RepositionConfig
from autograsp.control.joint import JointPD
from autograsp.errors import ConfigError
from autograsp.grasping.parametric import HandSpec, ParametricPlanner
from autograsp.grasping.tabletop import candidates
from autograsp.kinematics.ik import IKSolver
from autograsp.perception.pipeline import Perceiver
from autograsp.reach.base import table_stances
from autograsp.reach.maps import build
from autograsp.sim.robot import SimRobot
from autograsp.sim.settle import settle
from autograsp.sim.simulator import Simulator
from autograsp.world.build import build_world
from autograsp.world.objects import ObjectSpec, PlacementHint
from autograsp.world.scene import CameraSpec, RobotSpec, SceneSpec, TableSpec
from conftest import no_ground_truth


def _setup(base="mobile"):
    scene = SceneSpec(objects=[ObjectSpec(kind="box", size=(0.05, 0.05, 0.08), name="o",
                                          place=PlacementHint(x=1.15, y=0.5))], bin=None,
                      table=TableSpec(size=(1.0, 1.4), center=(0.75, 0.0)),
                      robot=RobotSpec(hand="parallel", base=base, base_pose=(-0.1, 0.0, 0.0)),
                      cameras=[CameraSpec(name="head", mount="head")])
    sim = Simulator(build_world(scene))
    ctl = JointPD(sim)
    ctl.hold(np.array(sim.world.robot.home))
    settle(sim, ctl)
    return sim, ctl


def _base_truth(sim) -> np.ndarray:
    """The base's true (x, y, yaw), from the simulator (for grading only)."""
    q = sim.data.qpos[[sim.model.joint(j).qposadr[0] for j in sim.world.robot.base_joints]]
    x0, y0, yaw0 = sim.world.scene.robot.base_pose
    c, s = np.cos(yaw0), np.sin(yaw0)
    return np.array([x0 + c * q[0] - s * q[1], y0 + s * q[0] + c * q[1], yaw0 + q[2]])


def test_the_base_moves_to_where_the_out_of_reach_object_can_be_grasped():
    sim, ctl = _setup()
    robot = SimRobot(sim)
    ik = IKSolver(robot.cell)
    rmap = build(ik.chain, voxel=0.1, n_dirs=32, samples=400_000)
    per, planner = Perceiver(robot), ParametricPlanner(HandSpec.for_world(robot.cell))

    def grasps_for(robot):  # sensors only: the head camera; the pick behaviour's candidates
        res, _ = per.look()
        table_z = -res.plane.offset / res.plane.normal[2]
        return [g for o in res.objects for g in candidates(planner, o, table_z)[0]], None, None

    rep = BaseRepositioner(robot, rmap, ik, grasps_for, ctl, RepositionConfig(position_noise=0.02),
                           rng=np.random.default_rng(0))
    assert rep.confirm(grasps_for(robot)[0]) is None  # out of reach where it stands
    start_obj = sim.object_pose("o").pos.copy()
    with no_ground_truth(sim):
        r = rep.run()
    assert r.success and r.reason == "" and r.moves >= 1
    commanded, reached = r.stances[-1]
    assert np.hypot(reached[0] - commanded[0], reached[1] - commanded[1]) < 0.12  # noise and tracking
    assert np.allclose(rep.base_pose(), reached)
    # Odometry drifts with the distance driven (1 % a metre at 1 sigma): within 4 sigma of
    # the truth over the way round the table.
    path = robot._odo_path
    assert path > 0.5
    truth = _base_truth(sim)
    assert np.hypot(*(truth[:2] - reached[:2])) < 4 * 0.01 * np.sqrt(2) * path + 1e-3
    assert not np.allclose(truth, reached)  # the base pose is odometry's, not the simulator's
    # The confirmed solution reaches the grasp from where odometry puts the base, and the
    # grasp is on the object.
    ik.set_base(robot.sensed_qpos())
    X = ik.fk(r.q)
    assert np.linalg.norm(X.pos - r.grasp.X_WG.pos) < 2e-3
    assert np.linalg.norm(r.grasp.X_WG.pos[:2] - start_obj[:2]) < 0.05
    assert np.linalg.norm(sim.object_pose("o").pos - start_obj) < 1e-3  # the drive went round the table


def test_reposition_bad_input_and_giving_up():
    sim, ctl = _setup(base="fixed")
    ik = IKSolver(sim.world)
    with pytest.raises(ConfigError, match="mobile base"):
        BaseRepositioner(SimRobot(sim), None, ik, lambda s: ([], None, None), ctl)
    sim, ctl = _setup()
    ik = IKSolver(sim.world)
    rmap = build(ik.chain, voxel=0.1, n_dirs=16, samples=100_000)
    r = BaseRepositioner(SimRobot(sim), rmap, ik, lambda s: ([], None, None), ctl).run()
    assert not r.success and r.reason.startswith("no grasp")
    with pytest.raises(ConfigError, match="spacing"):
        RepositionConfig(spacing=0.0)
    with pytest.raises(ConfigError, match="table stances"):
        table_stances((1, 1), (0, 0))
    S = table_stances((0.0, -0.5), (1.0, 0.5), offset=0.1, spacing=0.25)
    assert np.all((S[:, 0] < 0) | (S[:, 0] > 1) | (S[:, 1] < -0.5) | (S[:, 1] > 0.5))  # all outside the table
    for x, y, yaw in S:  # each faces the table
        to_table = np.clip([x, y], [0.0, -0.5], [1.0, 0.5]) - [x, y]
        assert np.dot([np.cos(yaw), np.sin(yaw)], to_table) > 0


def test_the_drive_goes_round_the_table_never_across():
    sim, ctl = _setup()
    ik = IKSolver(sim.world)
    rep = BaseRepositioner(SimRobot(sim), None, ik, lambda s: ([], None, None), ctl)
    lo, hi = sim.world.scene.table.xy_bounds()
    for start, end in (((-0.1, 0.0, 0.0), (1.37, 0.5, np.pi)), ((0.5, -0.82, np.pi / 2), (0.6, 0.82, -np.pi / 2)),
                       ((1.37, -0.3, np.pi), (0.1, -0.82, np.pi / 2))):
        way = rep._path(np.array(start), np.array(end))
        assert np.allclose(way[0], start) and np.allclose(way[-1], end)
        for a, b in zip(way[:-1], way[1:]):
            for u in np.linspace(0, 1, 50):
                x, y = (1 - u) * a[:2] + u * b[:2]
                assert not (lo[0] + 1e-6 < x < hi[0] - 1e-6 and lo[1] + 1e-6 < y < hi[1] - 1e-6), (start, end, x, y)
