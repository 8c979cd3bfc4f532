"""The learned skill selector: the top-down height map, the auto-labeller, the skill
network's weights, its metrics, and how its verdict drives the skill an attempt runs."""

from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

from autograsp.errors import ConfigError
from autograsp.perception.clouds import View
from autograsp.perception.heightmap import UNSEEN_HEIGHT, Grid, height_map
from autograsp.sim.camera import Intrinsics
from autograsp.spatial import Pose

TABLE = 0.75


def _top_view(box_lo=(0.40, -0.02), box_hi=(0.44, 0.02), box_h=0.05, cam_z=1.5) -> View:
    """A camera looking straight down from ``cam_z`` at a table with one box on it."""
    K = Intrinsics.from_fovy(320, 240, 45.0)
    # OpenCV camera frame looking down: z down, x along world x, y along world -y.
    R = np.array([[1.0, 0, 0], [0, -1.0, 0], [0, 0, -1.0]])
    X = Pose.from_pos_mat(np.array([0.45, 0.0, cam_z]), R)
    v, u = np.mgrid[0:240, 0:320]
    # The ray of each pixel meets the table (or the box's top) at depth z.
    dx, dy = (u - K.cx) / K.fx, (v - K.cy) / K.fy
    z = np.full((240, 320), cam_z - TABLE, dtype=np.float32)
    zb = cam_z - TABLE - box_h
    x, y = 0.45 + dx * zb, 0.0 - dy * zb
    on_box = (x >= box_lo[0]) & (x <= box_hi[0]) & (y >= box_lo[1]) & (y <= box_hi[1])
    z[on_box] = zb
    rgb = np.full((240, 320, 3), 200, dtype=np.uint8)
    rgb[on_box] = (255, 0, 0)
    return View("top", z, K, X, rgb=rgb)


def test_the_height_map_keeps_each_cells_highest_point_its_colour_and_marks_what_was_not_seen():
    grid = Grid.over((0.2, -0.4), (0.7, 0.4), res=0.01, margin=0.0)
    assert grid.shape[0] % 8 == 0 and grid.shape[1] % 8 == 0 and grid.shape[0] >= 50
    hm = height_map([_top_view()], grid, TABLE)
    i, j = divmod(int(grid.cells(np.array([[0.42, 0.0]]))[0][0]), grid.shape[1])
    assert hm.image[i, j, 0] == pytest.approx(0.05, abs=1e-3)  # the box's top, not the table under its edge
    assert tuple(np.round(hm.image[i, j, 1:4], 2)) == (1.0, 0.0, 0.0) and hm.image[i, j, 4] == 1.0
    (k,), _ = grid.cells(np.array([[0.3, 0.2]]))
    assert hm.image.reshape(-1, 5)[k, 0] == pytest.approx(0.0, abs=1e-3)  # the table
    # The camera sees 31 cm to either side in y: unseen beyond.
    far = grid.cells(np.array([[0.5, 0.38]]))[0][0]
    assert hm.image.reshape(-1, 5)[far, 0] == UNSEEN_HEIGHT and hm.source.ravel()[far] == -1
    # Each seen cell names the pixel its point came from.
    src = hm.source[i, j]
    assert src >= 0 and _top_view().depth.ravel()[src] == pytest.approx(1.5 - TABLE - 0.05)


def test_the_labeller_labels_an_attempt_with_the_skill_that_worked_where_the_object_lay():
    from autograsp.learning.skill_data import failed, label

    here, near, far = [0.4, 0.0, TABLE], [0.4, 0.005, TABLE], [0.5, 0.3, TABLE]
    floor = [0.9, 0.0, 0.02]

    def smp(target, skill, before, after, success=False, ran=False, in_bin=True):
        return {"target": target, "skill": skill, "success": success, "ran": ran, "before": before, "after": after,
                "in_bin": in_bin}

    s = [
        smp(1, "simple_pick", here, near),  # slipped
        smp(1, "slide_away", near, far, ran=True),  # 5 mm on: slid away, picked after (in the bin at the end)
        smp(1, "simple_pick", far, far, success=True),
        smp(2, "slide_to_edge", far, far, ran=True, in_bin=False),  # over the edge: its part done
        smp(3, "slide_to_edge", here, floor, ran=True, in_bin=False),  # slid off the table
    ]
    assert label(s, TABLE) == [2, 2, 0, 1, -1]
    assert [failed(x) for x in s] == [0, -1, -1, -1, -1]
    # A retry from somewhere else says nothing of where the object lay before.
    assert label([s[0], s[2]], TABLE) == [-1, 0]
    # A slide away is for the pick after it: the object not in the bin, no label.
    assert label([dict(s[1], in_bin=False)], TABLE) == [-1]
    assert failed(smp(1, "slide_away", here, here)) == 2 and failed(smp(1, None, here, here)) == -1


@pytest.mark.parametrize("hand", ["three_finger"])
def test_the_auto_labeller_gives_the_same_samples_for_the_same_scene_and_seed(hand):
    from autograsp.bench.pick import BENCH_BIN
    from autograsp.learning.skill_data import label_scene
    from autograsp.world.scene import RandomObjects, RobotSpec, SceneSpec

    spec = SceneSpec(random_objects=RandomObjects(count=(1, 1), kinds=("box",)), robot=RobotSpec(hand=hand),
                     bin=BENCH_BIN, seed=3)
    a, b = label_scene(spec), label_scene(spec)
    assert a is not None and b is not None
    assert a["meta"]["samples"] == b["meta"]["samples"] and np.array_equal(a["instances"], b["instances"])
    (s,) = a["meta"]["samples"][:1]
    assert s["skill"] == "simple_pick" and s["success"] and s["label"] == 0 and s["target"] == 1
    # The attempted box is where the map shows it, and it was touched there.
    inst = a["instances"][s["capture"]]
    g = a["meta"]["grid"]
    ij = np.argwhere(inst == 1).mean(axis=0)
    centre = np.array(g["lo"]) + (ij + 0.5) * g["res"]
    assert s["touch"] is not None and np.linalg.norm(np.array(s["touch"][:2]) - centre) < 0.05
    assert a["maps"].shape[1:3] == inst.shape and (a["maps"][s["capture"]][inst == 1, 0] > 0.01).mean() > 0.8


def _samples(n=6, seed=0):
    """Synthetic height maps: one raised square object each, labelled by its height (low:
    ``slide_to_edge``, tall: ``simple_pick``)."""
    from autograsp.learning.skills import Samples
    from autograsp.perception.skill_net import to_input

    rng = np.random.default_rng(seed)
    grid = Grid((0.0, 0.0), 0.01, (32, 32))
    xs, inst, labels, touch = [], [], [], []
    for k in range(n):
        img = np.zeros((32, 32, 5), np.float32)
        img[..., 1:4], img[..., 4] = 0.8, 1.0
        m = np.zeros((32, 32), np.uint8)
        i, j = rng.integers(4, 20, 2)
        m[i:i + 8, j:j + 8] = 1
        tall = k % 2 == 0
        img[m == 1, 0] = 0.1 if tall else 0.01
        xs.append(to_input(img))
        inst.append(m)
        labels.append(0 if tall else 1)
        touch.append([(i + 4) * 0.01, (j + 4) * 0.01])
    return Samples(np.stack(xs), np.stack(inst), np.ones(n, int), np.array(labels), np.array(touch), np.zeros(n, int), np.array(labels), grid, ("simple_pick", "slide_to_edge", "slide_away"))


def test_trained_weights_load_back_and_predict_a_skill_per_object(tmp_path):
    import torch

    from autograsp.learning.skills import train
    from autograsp.perception.heightmap import HeightMap
    from autograsp.perception.skill_net import SkillModel

    s = _samples()
    blob, hist = train(s, epochs=2, batch=3, width=4, crop=None, progress=False)
    assert len(hist["loss"]) == 2 and all(np.isfinite(hist["loss"]))
    path = tmp_path / "w.pt"
    torch.save(blob, path)
    model = SkillModel(path)
    assert model.skills == s.skills and model.res == 0.01
    img = s.x[0].transpose(1, 2, 0).copy()
    img[..., 0] *= 0.1
    img[..., 1:4] += 0.5
    pred = model.predict_map(HeightMap(s.grid, img, np.zeros((32, 32), int)))
    assert pred.skill.shape == (3, 32, 32) and np.allclose(pred.skill.sum(axis=0), 1.0, atol=1e-5)
    v = pred.for_mask(s.instances[0] == 1)
    assert v is not None and set(v.skills) == set(s.skills) and np.isclose(sum(v.probs), 1.0, atol=1e-5)
    assert list(v.probs) == sorted(v.probs, reverse=True) and v.skill == v.skills[0]
    assert pred.for_mask(np.zeros((32, 32), bool)) is None
    # The offline metrics on the same maps: each in its range, the rules' choice (here the
    # label itself) scored against the same labels.
    from autograsp.learning.skills import evaluate

    m = evaluate(model, s)
    assert m["labelled_objects"] == 6 and 0 <= m["skill_accuracy"] <= 1 and m["rules_skill_accuracy"] == 1.0
    assert sum(m["confusion"].values()) == 6 and 0 <= m["mask_map"] <= 100 and 0 <= m["location_mae"] <= 1
    assert m["images"] == 6 and m["inference_ms"] > 0


def test_the_shipped_skill_weights_load_with_no_network_and_bad_files_name_the_command(tmp_path):
    import torch

    from autograsp.perception.skill_net import ARCH, WEIGHTS, SkillModel

    model = SkillModel()  # the package's own file: nothing is fetched
    assert model.path == WEIGHTS and "simple_pick" in model.skills and model.meta["data_seed"] != 0
    with pytest.raises(ConfigError, match="no weights at .*autograsp train skills"):
        SkillModel(tmp_path / "none.pt")
    (tmp_path / "junk.pt").write_text("not a weights file")
    with pytest.raises(ConfigError, match="not a weights file.*autograsp train skills"):
        SkillModel(tmp_path / "junk.pt")
    torch.save({"arch": "gg_cnn/2", "state": {}}, tmp_path / "other.pt")
    with pytest.raises(ConfigError, match=f"holds 'gg_cnn/2', not '{ARCH}'"):
        SkillModel(tmp_path / "other.pt")
    from autograsp.bench import skill_models

    with pytest.raises(ConfigError, match="trained on that seed's scenes"):  # never scored on its own data
        skill_models.run(n=1, seed=model.meta["data_seed"], progress=False)
    blob = torch.load(WEIGHTS, weights_only=True)
    torch.save(dict(blob, width=blob["width"] * 2), tmp_path / "wide.pt")
    with pytest.raises(ConfigError, match="do not fit"):
        SkillModel(tmp_path / "wide.pt")


def test_mask_ap_is_100_for_the_true_instances_and_falls_with_a_merged_pair():
    from autograsp.learning.skills import _ap, average_precision

    truth = np.zeros((20, 20), int)
    truth[2:8, 2:8], truth[2:8, 8:14] = 1, 2
    m, n = average_precision(truth, [0.9, 0.8], truth, 0.75)
    assert _ap(m, n) == pytest.approx(1.0)
    merged = (truth > 0).astype(int)
    m, n = average_precision(merged, [0.9], truth, 0.75)
    assert n == 2 and _ap(m, n) == 0.0  # one mask over two objects: IoU 0.5 with either
    m, n = average_precision(merged, [0.9], truth, 0.4)
    assert _ap(m, n) == pytest.approx(0.5, abs=0.01)  # one of two found at full precision


class _Fake:
    """A skill model whose verdict on every object is ``skill`` at ``p``."""

    def __init__(self, skill, p):
        from autograsp.perception.skill_net import Prediction

        skills = ("simple_pick", "slide_to_edge", "slide_away")
        probs = np.full((3, 16, 16), (1 - p) / 2, np.float32)
        probs[skills.index(skill)] = p
        ones = np.ones((16, 16), np.float32)
        self.pred = Prediction(Grid((0.0, -0.5), 0.0625, (16, 16)), skills, ones, ones * 0, probs, ones * 0)

    def predict(self, views, scene, table_z):
        return self.pred


def test_a_fake_skill_detector_drives_the_skill_an_attempt_runs_where_it_is_sure(monkeypatch):
    from autograsp.behaviors import skill_select
    from autograsp.behaviors.pick_config import PickConfig
    from autograsp.behaviors.skill_select import SIMPLE_PICK, SLIDE_AWAY, SLIDE_TO_EDGE, choose
    from autograsp.grasping.parametric import HandSpec
    from autograsp.perception.types import ObjectEstimate, ParseResult, Plane

    can = ObjectEstimate("cylinder", {}, Pose(np.array([0.4, 0.0, TABLE + 0.06]), np.array([1.0, 0, 0, 0])),
                         np.array([0.066, 0.066, 0.12]), np.array([[0.4, 0.0, TABLE + 0.12]]), np.zeros(1, dtype=int),
                         0.001, {})
    view = ParseResult(Plane(np.array([0.0, 0, 1]), -TABLE, 1000, np.zeros((0, 2))), [can], np.zeros((0, 3)))
    plan = SimpleNamespace(collision_free=3, flat=False)
    pp = SimpleNamespace(grasp_method=None, scene=SimpleNamespace(conveyor=None), skill_view=None, attempts=[],
                         cfg=PickConfig(slide_to_edge=True, selector="learned"), hand_spec=HandSpec("parallel", 0.08),
                         grasp_planner=SimpleNamespace(clearance=0.01))
    rec = SimpleNamespace(timings={}, target={})
    monkeypatch.setattr(skill_select, "_MODEL", _Fake(SLIDE_TO_EDGE, 0.9))
    assert choose(pp, can, view, plan, rec) == SLIDE_TO_EDGE  # the rules would pick it
    assert rec.target["skill_net"] == {"skill": SLIDE_TO_EDGE, "confidence": 0.9, "rules": SIMPLE_PICK}
    monkeypatch.setattr(skill_select, "_MODEL", _Fake(SLIDE_AWAY, 0.5))
    pp.skill_view = None
    assert choose(pp, can, view, plan, rec) == SIMPLE_PICK  # unsure: the rules
    monkeypatch.setattr(skill_select, "_MODEL", _Fake(SIMPLE_PICK, 0.95))
    pp.skill_view = None
    assert choose(pp, can, view, None, rec) == SIMPLE_PICK  # sure, but no plan: the rules (nothing applies)
    # Its skill failed on the can where it lies: its next (slide_away at 0.3 here), once.
    from autograsp.behaviors.pick_config import Attempt

    where = {"position": [0.4, 0.01, TABLE + 0.06]}
    failed = Attempt(0, where, reason="slipped: ...", grasp={"recipe": SLIDE_TO_EDGE})
    pp.attempts = [failed, Attempt(1, where)]
    monkeypatch.setattr(skill_select, "_MODEL", _Fake(SLIDE_TO_EDGE, 0.4))  # 0.3 for each other
    pp.skill_view = None
    assert choose(pp, can, view, plan, rec) in (SIMPLE_PICK, SLIDE_AWAY)
    pp.attempts = [Attempt(0, {"position": [0.6, 0.2, TABLE]}, reason="slipped: ...", grasp={"recipe": SLIDE_TO_EDGE}),
                   Attempt(1, where)]  # on something else: no retry
    pp.skill_view = None
    assert choose(pp, can, view, plan, rec) == SIMPLE_PICK  # 0.4 < 0.6: the rules
    pp.attempts = []
    # Slide-to-edge off, or the rules selector: the network is not asked.
    pp2 = SimpleNamespace(**{**vars(pp), "cfg": replace(pp.cfg, selector="rules"), "skill_view": None})
    monkeypatch.setattr(skill_select, "_MODEL", _Fake(SLIDE_TO_EDGE, 0.99))
    assert choose(pp2, can, view, plan) == SIMPLE_PICK and pp2.skill_view is None
    pp3 = SimpleNamespace(**{**vars(pp), "cfg": replace(pp.cfg, slide_to_edge=False), "skill_view": None})
    assert choose(pp3, can, view, plan) == SIMPLE_PICK


def test_bad_selector_settings_are_named():
    from autograsp.behaviors.pick_config import PickConfig

    with pytest.raises(ConfigError, match="pick.selector: got 'neural'; expected one of rules, learned"):
        PickConfig(selector="neural")
    with pytest.raises(ConfigError, match="pick.skill_confidence"):
        PickConfig(skill_confidence=1.5)


def test_a_fake_skill_detector_drives_the_clearing_order_surest_first(monkeypatch):
    from autograsp.behaviors.skill_select import by_confidence
    from autograsp.perception.skill_net import Prediction
    from autograsp.perception.types import ObjectEstimate

    grid = Grid((0.0, -0.5), 0.05, (16, 20))
    probs = np.full((3, 16, 20), 0.2, np.float32)
    probs[0] = 0.6
    probs[0, :, 10:], probs[1, :, 10:] = 0.95, 0.025  # surer of what lies at y > 0
    probs[2] = 1 - probs[0] - probs[1]
    ones = np.ones((16, 20), np.float32)
    fake = SimpleNamespace(predict=lambda views, scene, table_z: Prediction(grid, ("simple_pick", "slide_to_edge",
                                                                                    "slide_away"), ones, ones * 0,
                                                                             probs, ones * 0))

    def obj(y):
        p = np.array([0.4, y, TABLE + 0.02])
        return ObjectEstimate("box", {}, Pose(p, np.array([1.0, 0, 0, 0])), np.array([0.04, 0.04, 0.04]), p[None],
                              np.zeros(1, dtype=int), 0.001, {})

    a, b, c = obj(-0.2), obj(0.2), obj(-0.1)
    from autograsp.behaviors import skill_select

    pp = SimpleNamespace(skill_view=None, scene=None)
    monkeypatch.setattr(skill_select, "_MODEL", fake)
    view = SimpleNamespace(views=[], table_z=TABLE)
    assert by_confidence(pp, [a, b, c], view) == [b, a, c]  # 0.95 first; a before c as given (both 0.6)
