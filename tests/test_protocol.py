"""Seed 003's protocol: the OS and OE scores, the study store and its resume, one trial's
pass label against a scripted drop, and the command's bad input."""

from __future__ import annotations

import importlib.util
import sqlite3
import subprocess
import sys

import numpy as np
import pytest

from autograsp.bench import protocol, scores, store
from autograsp.errors import ConfigError
from autograsp.grasping import methods


def _rect(shape, u0, v0, w, h):
    m = np.zeros(shape, bool)
    m[v0:v0 + h, u0:u0 + w] = True
    return m


def _ellipse(shape, c, a, b, theta_deg):
    v, u = np.mgrid[:shape[0], :shape[1]].astype(float)
    t = np.radians(theta_deg)
    du, dv = u - c[0], -(v - c[1])  # counter-clockwise as seen: v points down
    x, y = du * np.cos(t) + dv * np.sin(t), -du * np.sin(t) + dv * np.cos(t)
    return (x / a) ** 2 + (y / b) ** 2 <= 1.0


def test_overlap_score_is_the_intersection_over_union():
    pre = _rect((100, 100), 10, 10, 40, 20)  # 800 px
    post = _rect((100, 100), 20, 10, 40, 20)  # shifted 10 px: 600 px shared, 1000 in the union
    assert scores.overlap_score(pre, pre) == 1.0
    assert scores.overlap_score(pre, post) == pytest.approx(600 / 1000)
    assert scores.overlap_score(pre, _rect((100, 100), 60, 60, 10, 10)) == 0.0
    assert scores.overlap_score(np.zeros((5, 5), bool), np.zeros((5, 5), bool)) is None
    with pytest.raises(ValueError):
        scores.overlap_score(pre, pre[:50])


@pytest.mark.parametrize("theta, turn", [(20.0, 30.0), (100.0, -45.0), (170.0, 20.0)])
def test_orientation_score_follows_the_turn_of_the_major_axis(theta, turn):
    pre = _ellipse((200, 240), (120, 100), 60, 15, theta)
    post = _ellipse((200, 240), (110, 95), 60, 15, theta + turn)
    assert scores.major_axis_deg(pre) == pytest.approx(theta % 180, abs=0.5)
    # (170 + 20 = 190 = 10 deg: across the 0/180 seam the axes are 20 deg apart, not 160.)
    assert scores.orientation_score(pre, post) == pytest.approx(1 - abs(turn) / 180, abs=0.005)
    assert scores.orientation_score(pre, pre) == pytest.approx(1.0)


def test_a_circle_has_no_major_axis_and_no_orientation_score():
    disc = _ellipse((100, 100), (50, 50), 30, 30, 0.0)
    bar = _ellipse((100, 100), (50, 50), 30, 8, 10.0)
    assert scores.major_axis_deg(disc) is None
    assert scores.orientation_score(disc, bar) is None and scores.orientation_score(bar, disc) is None
    assert scores.major_axis_deg(np.zeros((4, 4), bool)) is None


def test_the_study_store_resumes_and_refuses_another_study(tmp_path):
    db = tmp_path / "s.sqlite"
    study = {"method": "parametric", "seed": 0}
    st = store.open_study(db, study)
    st.add({"case": 0, "pass": True, "os": 0.8, "oe": 0.99, "reason": "", "object": "box"})
    st.add({"case": 1, "pass": False, "os": 0.1, "oe": None, "reason": "slipped: x", "object": "can"})
    st.close()
    with pytest.raises(ConfigError, match="2 trials of this study already; --resume"):
        store.open_study(db, study)
    with pytest.raises(ConfigError, match="another study"):
        store.open_study(db, {"method": "random", "seed": 0}, resume=True)
    st = store.open_study(db, study, resume=True)
    done = st.done()
    assert sorted(done) == [0, 1] and done[1]["reason"] == "slipped: x" and done[1]["oe"] is None
    st.close()
    assert sqlite3.connect(db).execute("SELECT SUM(pass) FROM trials").fetchone()[0] == 1
    with pytest.raises(ConfigError, match="is a folder"):
        store.open_study(tmp_path, study)


def test_an_interrupted_study_resumes_with_exactly_the_trials_of_an_uninterrupted_one(tmp_path, monkeypatch):
    def fake_trial(scene, **_):
        # Deterministic in the trial's own seed, as a real trial is.
        rng = np.random.default_rng(scene.seed)
        return {"pass": bool(rng.uniform() < 0.8), "reason": "", "os": float(rng.uniform()), "oe": None,
                "wall_s": 0.0, "category": None}

    calls = []

    def crashing(scene, **_):
        calls.append(scene.seed)
        if len(calls) == 4:
            raise KeyboardInterrupt  # killed in the middle of the fourth trial
        return fake_trial(scene)

    monkeypatch.setattr(protocol, "trial", fake_trial)
    whole, _, _ = protocol.run(n=6, db=str(tmp_path / "whole.sqlite"), progress=False)
    monkeypatch.setattr(protocol, "trial", crashing)
    with pytest.raises(KeyboardInterrupt):
        protocol.run(n=6, db=str(tmp_path / "cut.sqlite"), progress=False)
    monkeypatch.setattr(protocol, "trial", fake_trial)
    resumed, cfg, rows = protocol.run(n=6, db=str(tmp_path / "cut.sqlite"), resume=True, progress=False)
    assert cfg["resumed_trials"] == 3 and [r["case"] for r in rows] == list(range(6))
    for k in ("pass_rate", "os_mean", "per_object"):
        assert resumed[k] == whole[k]
    # A trial that crashes is recorded with its reason, and the study goes on.
    monkeypatch.setattr(protocol, "trial", lambda scene, **_: 1 / 0 if scene.seed % 2 else fake_trial(scene))
    m, _, rows = protocol.run(n=4, db=str(tmp_path / "crash.sqlite"), progress=False)
    assert m["crashed_trials"] == 2 and rows[1]["reason"] == "crash: ZeroDivisionError: division by zero"


def test_a_dropped_object_fails_the_trial_and_a_held_one_passes():
    scene, label = protocol._scene(6, 0, "parallel", None, "realistic")  # the capsule, lying
    assert label == "capsule"
    held = protocol.trial(scene)
    assert held["pass"] and held["reason"] == "" and held["held_share"] == 1.0
    assert held["os"] > 0.6 and held["oe"] > 0.97 and not held["edge"]
    dropped = protocol.trial(scene, during_hold=lambda pp: pp.robot.hand.open(wide=True))
    assert not dropped["pass"] and dropped["held_share"] < 0.5, dropped
    assert dropped["reason"].startswith(("slipped:", "dropped:")), dropped  # sensed, or by ground truth
    # (Where a dropped capsule lands is chaotic: it may roll away or fall back where it
    # lay, so its OS is not compared with the held one's.)


@pytest.mark.parametrize("args, says", [
    (["--method", "magic"], "--method: unknown method 'magic'; known methods are antipodal, parametric, random"),
    (["--strategy", "best"], "--strategy: unknown strategy 'best'; known strategies are ranked, score, random"),
    (["--series", "nope"], "unknown series 'nope'; known series are known, unknown, misc"),
    (["--trials-per-object", "0"], "--trials-per-object: got 0; expected >= 1"),
])
def test_cli_protocol_bad_input_is_one_line(tmp_path, args, says):
    r = subprocess.run([sys.executable, "-m", "autograsp.cli", "bench", "protocol", "--n", "1", "--out", str(tmp_path),
                        *args], capture_output=True, text=True)
    assert r.returncode == 2 and says in r.stderr and r.stderr.count("\n") == 1 and "Traceback" not in r.stderr, r.stderr
    assert not any(tmp_path.iterdir())


def test_cli_protocol_db_that_cannot_be_written_is_one_line(tmp_path):
    r = subprocess.run([sys.executable, "-m", "autograsp.cli", "bench", "protocol", "--n", "1", "--out", str(tmp_path),
                        "--db", str(tmp_path)], capture_output=True, text=True)
    assert r.returncode == 2 and "is a folder" in r.stderr and "Traceback" not in r.stderr, r.stderr


def test_the_process_pool_and_ray_give_the_trials_of_one_process():
    one, _, rows1 = protocol.run(n=2, workers=1, progress=False)
    runs = [protocol.run(n=2, workers=2, progress=False)]
    if importlib.util.find_spec("ray") is not None:  # (the dev install has it: CI runs this)
        runs.append(protocol.run(n=2, workers=2, executor="ray", progress=False))
    for m, cfg, rows in runs:
        for a, b in zip(rows1, rows):
            # The same masks, pixel for pixel; the ellipse fit's last digit may differ (Ray's
            # workers run NumPy on one thread).
            assert (a["case"], a["pass"], a["reason"], a["mask_px_pre"], a["mask_px_post"]) == \
                (b["case"], b["pass"], b["reason"], b["mask_px_pre"], b["mask_px_post"]), cfg["executor"]
            for k in ("os", "oe"):
                assert (a[k] is None) == (b[k] is None) and (a[k] is None or a[k] == pytest.approx(b[k], rel=1e-12)), k
        assert m["pass_rate"] == one["pass_rate"] and m["os_mean"] == pytest.approx(one["os_mean"], rel=1e-12)

class _EntryPoint:
    def __init__(self, name, factory):
        self.name, self._factory = name, factory

    def load(self):
        return self._factory


def _nan_method():
    from dataclasses import replace as _replace

    class NaNs:
        name = "nans"

        def propose(self, obs):
            g = methods.top_view_grasp(obs, obs.depth.shape[1] / 2, obs.depth.shape[0] / 2, 0.0, 20.0)
            bad = methods.Pose(np.array([np.nan, 0.0, 0.8]), g.X_WG.quat)
            return [_replace(g, X_WG=bad)]

    return NaNs()


def test_a_plug_in_method_is_found_by_its_entry_point_and_its_malformed_grasps_are_a_method_error(monkeypatch):
    monkeypatch.setattr(methods, "_entry_points", lambda: {"nans": _EntryPoint("nans", _nan_method),
                                                           "broken": _EntryPoint("broken", lambda: 1 / 0)})
    assert "nans" in methods.known_methods() and methods.get_method("nans").name == "nans"
    with pytest.raises(methods.MethodError, match="broken: the plug-in did not load"):
        methods.get_method("broken")
    scene, _ = protocol._scene(4, 0, "parallel", None, "realistic")  # a box
    row = protocol.trial(scene, method="nans")
    assert not row["pass"] and row["reason"].startswith("method_error: grasp 0: pose is not finite"), row["reason"]
    assert row["os"] > 0.9  # nothing touched it


def test_validate_names_what_is_wrong_with_a_grasp():
    from dataclasses import replace as _replace

    from autograsp.grasping.parametric import HandSpec
    from autograsp.perception.scene import ObjectEstimate
    from autograsp.sim.camera import Intrinsics
    from autograsp.spatial import Pose

    K = Intrinsics.from_fovy(64, 48, 50.0)
    down = np.diag([1.0, -1.0, -1.0])
    X_WC = Pose.from_pos_mat(np.array([0.5, 0.0, 1.2]), down)  # looking straight down
    target = ObjectEstimate("box", {}, Pose.from_pos_mat(np.array([0.5, 0.0, 0.77]), np.eye(3)), np.full(3, 0.05),
                            np.array([[0.5, 0.0, 0.79]]), np.zeros(1, int), 0.0)
    hand = HandSpec(kind="parallel", max_opening=0.08)
    obs = methods.Observation(np.full((48, 64), 0.41), None, K, X_WC, 0.75, target, hand)
    g = methods.top_view_grasp(obs, 32, 24, 0.0, 5.0)
    assert g.X_WG.pos[:2] == pytest.approx([0.5, 0.0], abs=0.01) and g.approach @ [0, 0, -1] == pytest.approx(1)
    assert methods.validate([g], obs)[0].width == pytest.approx(g.width)
    for bad, says in [("nope", "expected a list"), ([1], "is int; expected a Grasp"),
                      ([_replace(g, width=0.5)], "width 0.5 m is outside"),
                      ([_replace(g, X_WG=Pose.from_pos_mat(np.array([3.0, 0, 0.8]), g.X_WG.rotation))], "outside the camera")]:
        with pytest.raises(methods.MethodError, match=says):
            methods.validate(bad, obs)
    with pytest.raises(methods.MethodError, match="outside the 64 x 48 image"):
        methods.top_view_grasp(obs, 99, 5, 0.0, 5.0)


@pytest.mark.filterwarnings("ignore:.*symmetric and normalized")
def test_the_gymnasium_environment_passes_the_checker_and_scores_a_grasp():
    import gymnasium
    from gymnasium.utils.env_checker import check_env

    import autograsp.envs  # noqa: F401 - registers autograsp/GraspTrial-v0

    env = gymnasium.make("autograsp/GraspTrial-v0", hand="parallel", hold_s=1.0)
    check_env(env.unwrapped, skip_render_check=True)
    obs, info = env.reset(seed=3)
    assert obs["depth"].shape == env.observation_space["depth"].shape and info["objects_seen"] >= 1
    # A rectangle in the corner of the image, on the table: nothing is lifted.
    obs, reward, terminated, truncated, info = env.step(np.array([5.0, 5.0, 0.0, 40.0], np.float32))
    assert terminated and not truncated and reward == 0.0 and info["reason"], info
    env.close()


def _study(path):
    st = store.open_study(path, {"method": "parametric", "seed": 0})
    rng = np.random.default_rng(0)
    for i in range(12):
        pre = _rect((120, 160), 40, 40, 50, 20)
        post = _rect((120, 160), 40 + int(rng.integers(0, 20)), 42, 50, 20)
        ok = i % 4 != 0
        st.add({"case": i, "pass": ok, "os": scores.overlap_score(pre, post), "oe": 1.0, "reason": "" if ok else
                "slipped: the wrist carries 3 g", "object": f"obj{i % 3}", "series": ["known", "unknown"][i % 2],
                "category": "tools", "method": "parametric", "strategy": "ranked"}, store.encode_masks(pre, post))
    st.close()


def test_the_report_page_renders_its_figures_in_headless_chromium(tmp_path):
    import shutil as sh

    from autograsp.bench.study_report import write_report

    _study(tmp_path / "s.sqlite")
    page = write_report(tmp_path / "s.sqlite", tmp_path / "report")
    text = page.read_text()
    assert "0.750" in text and "slipped" in text and "obj2" in text  # pass rate 9/12, the reason, the objects
    chromium = sh.which("chromium") or sh.which("chromium-browser")
    if chromium is None:
        pytest.skip("Debian's chromium is not installed (.ci/run installs it)")
    shot = tmp_path / "shot.png"
    r = subprocess.run([chromium, "--headless", "--no-sandbox", "--disable-gpu", f"--screenshot={shot}",
                        "--window-size=1200,3000", page.as_uri()], capture_output=True, text=True, timeout=120)
    assert shot.exists(), r.stderr[-500:]
    import imageio.v3 as iio

    img = iio.imread(shot)[..., :3].astype(int)
    bars = np.all(np.abs(img - [0x4C, 0x78, 0xA8]) < 12, axis=-1)  # the figures' bar colour
    thumbs = (img[..., 0] > 180) & (img[..., 1] > 150) & (img[..., 2] < 60)  # yellow: pre and post overlap
    assert bars.sum() > 5000 and thumbs.sum() > 100, (bars.sum(), thumbs.sum())


def test_report_of_a_missing_or_foreign_file_is_one_line(tmp_path):
    for bad, says in [(tmp_path / "none.sqlite", "no such study file"), (tmp_path, "no such study file")]:
        r = subprocess.run([sys.executable, "-m", "autograsp.cli", "report", str(bad), "--out", str(tmp_path / "o")],
                           capture_output=True, text=True)
        assert r.returncode == 2 and says in r.stderr and "Traceback" not in r.stderr, r.stderr
    (tmp_path / "junk.sqlite").write_text("not a database")
    r = subprocess.run([sys.executable, "-m", "autograsp.cli", "report", str(tmp_path / "junk.sqlite"), "--out",
                        str(tmp_path / "o")], capture_output=True, text=True)
    assert r.returncode == 2 and "not a study file" in r.stderr and not (tmp_path / "o").exists(), r.stderr

