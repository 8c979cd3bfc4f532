"""Objects from a user's mesh file: convex and concave (CoACD, cached), and bad files."""

import numpy as np
import pytest
import trimesh

from autograsp.errors import MeshImportError
from autograsp.world.mesh import cache_dir, load_mesh_object
from autograsp.world.objects import ObjectSpec, PlacementHint
from autograsp.world.scene import RobotSpec, SceneSpec
from conftest import settled


def write_l_shape(path):
    """An L-shaped (concave) block, 8 x 6 x 4 cm, written as OBJ."""
    a = trimesh.creation.box((0.08, 0.03, 0.04), trimesh.transformations.translation_matrix((0, -0.015, 0)))
    b = trimesh.creation.box((0.03, 0.03, 0.04), trimesh.transformations.translation_matrix((-0.025, 0.015, 0)))
    mesh = trimesh.boolean.union([a, b], engine="manifold") if trimesh.boolean.engines_available else None
    if mesh is None:
        mesh = trimesh.util.concatenate([a, b])
    mesh.export(path)
    return mesh


def test_convex_obj_imports_with_density(tmp_path):
    p = tmp_path / "cube.obj"
    trimesh.creation.box((0.04, 0.04, 0.04)).export(p)
    obj = load_mesh_object(ObjectSpec(kind="mesh", mesh_file=str(p)))
    assert len(obj.parts) == 1
    assert obj.volume == pytest.approx(0.04**3, rel=1e-6)


def test_concave_obj_is_decomposed_cached_and_settles(tmp_path):
    p = tmp_path / "ell.obj"
    write_l_shape(p)
    spec = ObjectSpec(kind="mesh", mesh_file=str(p), density=800.0, place=PlacementHint(x=0.45, y=0.0, yaw=0.0))
    before = set(cache_dir().glob("*.npz"))
    obj = load_mesh_object(spec)
    assert len(obj.parts) >= 2  # concave: more than one convex part
    assert len(set(cache_dir().glob("*.npz")) - before) == 1 and obj.import_s > 0
    again = load_mesh_object(spec)  # from the cache
    assert len(again.parts) == len(obj.parts) and again.import_s == 0
    assert all(np.array_equal(a.vertices, b.vertices) for a, b in zip(obj.parts, again.parts))
    sim, _ = settled(SceneSpec(objects=[spec], robot=RobotSpec(head=False), cameras=[]))
    name = sim.object_names[0]
    assert sim.model.body(name).mass[0] == pytest.approx(800.0 * obj.volume, rel=0.05)
    z = sim.object_pose(name).pos[2] - sim.world.scene.table.top_z
    assert z == pytest.approx(0.02, abs=0.004)  # resting on its 4 cm side


def test_relative_mesh_path_resolves_against_scene_file(tmp_path):
    trimesh.creation.cylinder(radius=0.03, height=0.05).export(tmp_path / "puck.stl")
    (tmp_path / "scene.yaml").write_text(
        "objects:\n  - kind: mesh\n    mesh_file: puck.stl\n    mass: 0.1\n    place: {x: 0.45, y: 0.0}\n"
        "robot: {head: false}\ncameras: []\n")
    from autograsp.world.scene import load_scene

    sim, _ = settled(load_scene(tmp_path / "scene.yaml"))
    assert sim.model.body(sim.object_names[0]).mass[0] == pytest.approx(0.1)


def test_missing_mesh_file(tmp_path):
    with pytest.raises(MeshImportError, match="no such file"):
        load_mesh_object(ObjectSpec(kind="mesh", mesh_file=str(tmp_path / "gone.obj")))


def test_unreadable_mesh_file(tmp_path):
    p = tmp_path / "junk.obj"
    p.write_text("this is not a mesh\n")
    with pytest.raises(MeshImportError, match="junk.obj"):
        load_mesh_object(ObjectSpec(kind="mesh", mesh_file=str(p)))


def test_wrong_suffix(tmp_path):
    p = tmp_path / "thing.ply"
    p.write_text("")
    with pytest.raises(MeshImportError, match="allowed are .obj, .stl"):
        load_mesh_object(ObjectSpec(kind="mesh", mesh_file=str(p)))


def test_mesh_in_millimetres_is_scaled_with_a_note(tmp_path):
    p = tmp_path / "big.stl"
    trimesh.creation.box((40.0, 40.0, 40.0)).export(p)
    obj = load_mesh_object(ObjectSpec(kind="mesh", mesh_file=str(p)))
    assert obj.volume == pytest.approx(0.04**3, rel=1e-6)
    assert any("taken as millimetres" in n for n in obj.notes)
    obj = load_mesh_object(ObjectSpec(kind="mesh", mesh_file=str(p), scale=0.001))  # said: no guess, no note
    assert obj.volume == pytest.approx(0.04**3, rel=1e-6) and not obj.notes
    with pytest.raises(MeshImportError, match="set 'scale'"):  # a scale given is taken as given
        load_mesh_object(ObjectSpec(kind="mesh", mesh_file=str(p), scale=1.0))


