"""Every library object builds, rests on the table and stays put; placement rules."""

import pytest

from autograsp.errors import PlacementError
from autograsp.world.build import build_world
from autograsp.world.objects import PRESETS, ObjectSpec, PlacementHint, build_object
from autograsp.world.scene import RandomObjects, RobotSpec, SceneSpec, WallSpec
from conftest import settled


def one_object_scene(spec):
    return SceneSpec(objects=[spec], robot=RobotSpec(head=False), cameras=[])


@pytest.mark.parametrize("kind", sorted(PRESETS))
def test_library_object_builds_and_settles(kind):
    sim, _ = settled(one_object_scene(ObjectSpec(kind=kind, place=PlacementHint(x=0.45, y=0.1, yaw=0.3))))
    name = sim.object_names[0]
    pose = sim.object_pose(name)
    model = sim.world.objects[0]
    # Resting on the table: the bounding box bottom touches the top, within contact softness.
    assert abs(pose.pos[2] - model.rest_half_height - sim.world.scene.table.top_z) < 0.004
    v, w = sim.object_speed(name)
    assert v < 0.005 and w < 0.05
    assert model.mass > 0


def test_mass_overrides_density():
    m = build_object(ObjectSpec(kind="box", size=(0.1, 0.1, 0.1), mass=2.0), "b")
    assert m.mass == 2.0
    m = build_object(ObjectSpec(kind="box", size=(0.1, 0.1, 0.1), density=1000.0), "b")
    assert m.mass == pytest.approx(1.0)


def test_compiled_body_mass_matches_spec():
    sim, _ = settled(one_object_scene(ObjectSpec(kind="mug", mass=0.35, place=PlacementHint(x=0.45, y=0.0))))
    assert sim.model.body(sim.object_names[0]).mass[0] == pytest.approx(0.35, rel=1e-6)


def test_object_too_large_for_table_names_it():
    big = ObjectSpec(kind="box", size=(0.8, 0.8, 0.1), name="crate")
    with pytest.raises(PlacementError, match="'crate'.*cannot fit on the table"):
        build_world(one_object_scene(big))


def test_too_many_objects_names_the_one_left_over():
    scene = SceneSpec(random_objects=RandomObjects(count=(40, 40), kinds=("book",)), robot=RobotSpec(head=False))
    with pytest.raises(PlacementError, match="could not be placed"):
        build_world(scene)


def test_fixed_pose_off_table_is_error():
    with pytest.raises(PlacementError, match="off the free table top"):
        build_world(one_object_scene(ObjectSpec(kind="can", place=PlacementHint(x=2.0, y=0.0))))


def test_placement_is_seeded():
    scene = SceneSpec(random_objects=RandomObjects(count=(2, 7)), seed=11)
    a, b = build_world(scene), build_world(scene)
    assert [o.name for o in a.objects] == [o.name for o in b.objects]
    assert a.placements == b.placements


def test_no_footprints_overlap_in_clutter():
    from autograsp.world.placement import _corners, _overlap

    scene = SceneSpec(walls=[WallSpec(edge="+y")], random_objects=RandomObjects(
        count=(7, 7), kinds=tuple(sorted(PRESETS)), clutter=0.6, near_wall=0.3), seed=5)
    w = build_world(scene)
    quads = [_corners(p.x, p.y, p.yaw, *o.half_extents[:2]) for o, p in zip(w.objects, w.placements)]
    for i in range(len(quads)):
        for j in range(i):
            assert not _overlap(quads[i], quads[j], 0.0)
    assert {"clutter", "wall"} & {p.how for p in w.placements}


def test_wall_placement_touches_wall():
    wall = WallSpec(edge="+y", thickness=0.02)
    scene = SceneSpec(walls=[wall], objects=[ObjectSpec(kind="box", place=PlacementHint(near="wall", yaw=0.0))],
                      robot=RobotSpec(head=False), cameras=[])
    sim, _ = settled(scene)
    o = sim.world.objects[0]
    y_wall = sim.world.scene.table.xy_bounds()[1][1] - wall.thickness
    gap = y_wall - (sim.object_pose(o.name).pos[1] + o.half_extents[1])
    assert 0 <= gap < 0.004


def test_near_wall_without_wall_is_error():
    scene = one_object_scene(ObjectSpec(kind="box", place=PlacementHint(near="wall")))
    with pytest.raises(PlacementError, match="no walls"):
        build_world(scene)


def test_settle_reports_object_that_falls_off():
    from autograsp.sim.settle import settle

    sim, ctl = settled(one_object_scene(ObjectSpec(kind="ball", place=PlacementHint(x=0.45, y=0.0))))
    name = sim.object_names[0]
    qadr = sim.model.jnt_qposadr[sim.model.joint(name).id]
    sim.data.qpos[qadr:qadr + 3] = [0.45, 2.0, 0.5]  # off the table, in the air
    with pytest.raises(PlacementError, match=f"'{name}' fell off the table"):
        settle(sim, ctl)


@pytest.mark.parametrize("kind", ["ball", "banana"])
def test_a_nudged_roller_stops_on_the_table(kind):
    """Objects resist rolling (``ObjectSpec.rolling_friction``): a ball or a capsule on its
    side set rolling at 5 cm/s stops within a few centimetres; without the resistance it
    rolls on at that speed (a banana nudged by a grasp beside it crossed the table and fell
    off)."""
    import numpy as np

    travelled = {}
    for rolling in (0.0002, 0.0):
        sim, ctl = settled(one_object_scene(ObjectSpec(kind=kind, rolling_friction=rolling,
                                                       place=PlacementHint(x=0.45, y=0.1, yaw=0.0))))
        name = sim.object_names[0]
        p0 = sim.object_pose(name).pos.copy()
        model = sim.world.objects[0]
        radius = model.rest_half_height
        dof = sim.model.jnt_dofadr[sim.model.joint(name).id]
        w = sim.object_pose(name).rotation.T @ np.array([0.0, 0.05 / radius, 0.0])  # (a free joint's is local)
        sim.data.qvel[dof:dof + 6] = [0.05, 0.0, 0.0, *w]  # rolling along +x
        sim.run(ctl, 2.0)
        travelled[rolling] = float(sim.object_pose(name).pos[0] - p0[0])
    assert travelled[0.0002] < 0.04, travelled
    assert travelled[0.0] > 0.06, travelled


def test_rolling_friction_out_of_range_is_named():
    from autograsp.errors import ConfigError

    with pytest.raises(ConfigError, match="rolling_friction"):
        ObjectSpec(kind="ball", rolling_friction=-0.001)
