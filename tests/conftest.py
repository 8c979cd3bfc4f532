import os
from contextlib import contextmanager

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
import pytest

from autograsp.control.joint import JointPD
from autograsp.sim.settle import settle
from autograsp.sim.simulator import Simulator
from autograsp.world.build import build_world


@pytest.fixture(autouse=True)
def _cache_dir(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("AUTOGRASP_CACHE", str(tmp_path_factory.getbasetemp() / "cache"))


def settled(scene):
    """Build, simulate and settle a scene with the arm held at home."""
    sim = Simulator(build_world(scene))
    ctl = JointPD(sim)
    ctl.hold(np.array(sim.world.robot.home))
    settle(sim, ctl)
    return sim, ctl


GROUND_TRUTH_DOORS = ("object_pose", "object_speed", "contacts", "hand_contacts", "normal_force")


@contextmanager
def no_ground_truth(sim):
    """Every door of ``sim`` to ground truth (object poses and speeds, contacts, contact
    forces) raises while the block runs: the autonomous path must not need them."""
    def door(name):
        def forbidden(*a, **k):
            raise AssertionError(f"the autonomous path read simulator ground truth: Simulator.{name}")
        return forbidden

    saved = {name: getattr(sim, name) for name in GROUND_TRUTH_DOORS}
    for name in GROUND_TRUTH_DOORS:
        setattr(sim, name, door(name))
    try:
        yield
    finally:
        for name, f in saved.items():
            setattr(sim, name, f)
