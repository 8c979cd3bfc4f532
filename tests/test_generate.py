"""Generated object series and the robust import of meshes that are not clean."""

import numpy as np
import pytest
import trimesh

from autograsp.cli import main
from autograsp.errors import MeshImportError, UnknownNameError
from autograsp.world.generate import CATEGORIES, MAKERS, MASS_RANGE, MAX_SIZE, generate, write_series
from autograsp.world.mesh import load_mesh_object
from autograsp.world.objects import ObjectSpec, PlacementHint
from autograsp.world.scene import RobotSpec, SceneSpec
from conftest import settled


def test_series_are_deterministic_per_seed_byte_for_byte(tmp_path):
    a = write_series(generate("unknown", n=4, seed=3), tmp_path / "a")
    b = write_series(generate("unknown", n=4, seed=3), tmp_path / "b")
    c = write_series(generate("unknown", n=4, seed=4), tmp_path / "c")
    files = sorted(p.name for p in a.parent.iterdir())
    assert files == sorted(p.name for p in b.parent.iterdir()) and len(files) == 5
    assert all((a.parent / f).read_bytes() == (b.parent / f).read_bytes() for f in files)
    # Another seed, other objects: no mesh of seed 4 is one of seed 3's.
    meshes_a = {f.read_bytes() for f in a.parent.glob("*.obj")}
    assert not meshes_a & {f.read_bytes() for f in c.parent.glob("*.obj")}
    # The first objects of a series do not depend on how many are asked for.
    assert generate("known", n=2)[1].name == generate("known")[1].name
    assert np.array_equal(generate("known", n=2)[1].vertices, generate("known")[1].vertices)


def test_every_maker_gives_a_closed_mesh_in_the_series_ranges():
    rng = np.random.default_rng(0)
    for category in CATEGORIES:
        for make in MAKERS[category]:
            for _ in range(2):
                mesh, subtype, density = make(rng)
                mesh.merge_vertices()
                assert mesh.is_watertight and mesh.volume > 0, subtype
                assert 0.004 <= float(np.max(mesh.extents)) <= 0.3, (subtype, mesh.extents)
    for series, n in (("known", 15), ("misc", 40)):
        objs = generate(series)
        assert len(objs) == n and {g.category for g in objs} == set(CATEGORIES)
        for g in objs:
            assert MASS_RANGE[0] <= g.mass <= MASS_RANGE[1] and 0.01 <= float(np.max(g.extents)) <= MAX_SIZE + 1e-9
    assert len({g.name for g in generate("unknown")} & {g.name for g in generate("known")}) == 0


def test_generated_objects_import_decompose_and_settle_in_stable_poses(tmp_path):
    objs = generate("known", n=6)  # two of each category
    path = write_series(objs, tmp_path / "known")
    from autograsp.bench.pick import load_objects

    specs = load_objects(path)
    assert all(s.rest == "stable" and s.category in CATEGORIES for s in specs)
    concave = 0
    for spec in specs:
        mesh = load_mesh_object(spec, rng=np.random.default_rng(1))
        assert mesh.pose_probability is not None and mesh.pose_probability.sum() == pytest.approx(1.0)
        assert mesh.pose_index is not None and np.allclose(mesh.poses[mesh.pose_index] @ mesh.poses[mesh.pose_index].T,
                                                           np.eye(3), atol=1e-9)
        if len(mesh.parts) > 1:
            concave += 1
            assert mesh.quality["volume_held"] >= 0.9 and mesh.quality["surface_p95"] <= 0.03
    assert concave >= 2
    for seed in (0, 1):  # two drawn poses each: every one stays put
        sim, _ = settled(SceneSpec(objects=specs, robot=RobotSpec(head=False), cameras=[], bin=None, seed=seed))
        for name in sim.object_names:
            v, w = sim.object_speed(name)
            assert v < 0.005 and w < 0.05


def test_open_mesh_is_repaired_or_hulled_with_a_note(tmp_path):
    box = trimesh.creation.box((0.05, 0.04, 0.06))
    open_box = trimesh.Trimesh(box.vertices, box.faces[2:])  # one side's two triangles gone: a hole
    p = tmp_path / "open_box.obj"
    open_box.export(p)
    assert not trimesh.load(p, force="mesh").is_watertight
    obj = load_mesh_object(ObjectSpec(kind="mesh", mesh_file=str(p)))
    assert obj.volume == pytest.approx(0.05 * 0.04 * 0.06, rel=1e-3)
    assert any("open" in n for n in obj.notes)
    # A scan open over a large part (the top and a side gone): its hull stands in for it.
    scan = trimesh.creation.icosphere(subdivisions=2, radius=0.03)
    keep = scan.triangles_center[:, 2] < 0.012
    p2 = tmp_path / "open_scan.obj"
    trimesh.Trimesh(scan.vertices, scan.faces[keep]).export(p2)
    spec = ObjectSpec(kind="mesh", mesh_file=str(p2), mass=0.1, place=PlacementHint(x=0.45, y=0.0, yaw=0.0))
    obj = load_mesh_object(spec)
    assert any("convex hull" in n for n in obj.notes) and len(obj.parts) == 1
    sim, _ = settled(SceneSpec(objects=[spec], robot=RobotSpec(head=False), cameras=[], bin=None))
    assert sim.object_speed(sim.object_names[0])[0] < 0.005


def test_far_origin_and_flipped_faces_are_fixed(tmp_path):
    box = trimesh.creation.box((0.04, 0.04, 0.04))
    box.apply_translation((3.0, -2.0, 1.0))
    box.invert()
    p = tmp_path / "far.obj"
    box.export(p)
    obj = load_mesh_object(ObjectSpec(kind="mesh", mesh_file=str(p)))
    assert np.allclose((obj.vertices.max(0) + obj.vertices.min(0)) / 2, 0, atol=1e-9)
    assert obj.volume == pytest.approx(0.04**3, rel=1e-6)
    assert any("origin" in n for n in obj.notes) and any("flipped" in n for n in obj.notes)


@pytest.mark.parametrize("content, why", [
    (None, "no such file"), ("", "the file is empty"), ("not a mesh at all\n", "cannot be read|holds no triangles"),
    ("plane", "flat"), ("huge", "largest extent"),
])
def test_bad_mesh_files_fail_with_one_line_and_write_nothing(tmp_path, capsys, content, why):
    p = tmp_path / "thing.obj"
    if content == "plane":
        trimesh.Trimesh([[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0], [0.1, 0.1, 0]], [[0, 1, 2], [1, 3, 2]]).export(p)
    elif content == "huge":
        trimesh.creation.box((3.0, 2.0, 1.0)).export(p)  # metres: larger than any table
    elif content is not None:
        p.write_text(content)
    (tmp_path / "objects.yaml").write_text(f"- {{kind: mesh, mesh_file: {p.name}}}\n")
    before = sorted(tmp_path.iterdir())
    rc = main(["objects", "check", str(tmp_path / "objects.yaml")])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and "thing.obj" in err
    import re

    assert re.search(why, err), err
    assert sorted(tmp_path.iterdir()) == before
    with pytest.raises(MeshImportError):
        load_mesh_object(ObjectSpec(kind="mesh", mesh_file=str(p)))


def test_objects_generate_cli_and_unknown_series(tmp_path, capsys):
    assert main(["objects", "generate", "--series", "known", "--n", "3", "--out", str(tmp_path / "k")]) == 0
    assert len(list((tmp_path / "k").glob("*.obj"))) == 3 and (tmp_path / "k" / "objects.yaml").is_file()
    capsys.readouterr()
    assert main(["objects", "generate", "--series", "novel", "--out", str(tmp_path / "n")]) == 2
    err = capsys.readouterr().err
    assert "unknown series 'novel'" in err and "known, unknown, misc" in err and not (tmp_path / "n").exists()
    with pytest.raises(UnknownNameError):
        generate("novel")


def test_settle_names_an_object_still_moving():
    from autograsp.errors import PlacementError
    from autograsp.world.scene import PhysicsSpec

    spec = ObjectSpec(kind="box", size=(0.04, 0.04, 0.04), name="cube", place=PlacementHint(x=0.45, y=0.0, yaw=0.0))
    scene = SceneSpec(objects=[spec], robot=RobotSpec(head=False), cameras=[], bin=None,
                      physics=PhysicsSpec(settle_time=0.004))
    with pytest.raises(PlacementError, match=r"'cube' (rocks|slides): still moving after 0.004 s .*at rest is under"):
        settled(scene)


def test_bench_pick_over_a_series_reports_categories_and_rejects_two_object_sets(tmp_path, capsys):
    import json

    assert main(["bench", "pick", "--series", "known", "--n", "2", "--out", str(tmp_path)]) == 0
    doc = json.loads((tmp_path / "pick.json").read_text())
    m = doc["metrics"]
    assert doc["config"]["objects"] == "series known"
    assert set(m["per_category_success"]) <= set(CATEGORIES) and len(m["per_category_success"]) == 2
    assert set(m["per_object_success"]) == {g.name for g in generate("known", n=2)}
    assert m["setup_failure_rate"] == 0 and isinstance(m["import_s_total"], float)
    capsys.readouterr()
    assert main(["bench", "pick", "--series", "known", "--objects", "x.yaml", "--n", "1", "--out", str(tmp_path / "b")]) == 2
    assert "give one of them" in capsys.readouterr().err and not (tmp_path / "b").exists()
    assert main(["bench", "pick", "--series", "novel", "--n", "1", "--out", str(tmp_path / "c")]) == 2
    assert "known series are known, unknown, misc" in capsys.readouterr().err
