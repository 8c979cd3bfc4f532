"""Seed 003's protocol: the OS and OE scores, the study store and its resume, one trial's
pass label against a scripted drop, and the command's bad input."""

from __future__ import annotations

import sqlite3
import subprocess
import sys

import numpy as np
import pytest

from autograsp.bench import protocol, scores, store
from autograsp.errors import ConfigError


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
    def fake_trial(scene, stop_at=None):
        # Deterministic in the trial's own seed, as a real trial is.
        rng = np.random.default_rng(scene.seed)
        return {"pass": bool(rng.uniform() < 0.8), "reason": "", "os": float(rng.uniform()), "oe": None,
                "wall_s": 0.0, "category": None}

    calls = []

    def crashing(scene):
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
    monkeypatch.setattr(protocol, "trial", lambda scene: 1 / 0 if scene.seed % 2 else fake_trial(scene))
    m, _, rows = protocol.run(n=4, db=str(tmp_path / "crash.sqlite"), progress=False)
    assert m["crashed_trials"] == 2 and rows[1]["reason"] == "crash: ZeroDivisionError: division by zero"


def test_a_dropped_object_fails_the_trial_and_a_held_one_passes():
    scene, label = protocol._scene(6, 0, "parallel", None, "realistic")  # the capsule, lying
    assert label == "capsule"
    held = protocol.trial(scene)
    assert held["pass"] and held["reason"] == "" and held["held_share"] == 1.0
    assert held["os"] > 0.6 and held["oe"] > 0.97 and not held["edge"]
    dropped = protocol.trial(scene, during_hold=lambda pp: pp.robot.hand.open(wide=True))
    assert not dropped["pass"] and dropped["held_share"] < 0.5 and dropped["reason"], dropped
    assert dropped["os"] < held["os"]


@pytest.mark.parametrize("args, says", [
    (["--method", "magic"], "--method: unknown method 'magic'; known methods are parametric"),
    (["--strategy", "best"], "--strategy: unknown strategy 'best'; known strategies are ranked"),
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


def test_the_process_pool_gives_the_trials_of_one_process():
    one, _, rows1 = protocol.run(n=2, workers=1, progress=False)
    two, _, rows2 = protocol.run(n=2, workers=2, progress=False)
    for a, b in zip(rows1, rows2):
        assert (a["case"], a["pass"], a["reason"], a["os"], a["oe"]) == (b["case"], b["pass"], b["reason"], b["os"], b["oe"])
    assert one["pass_rate"] == two["pass_rate"] and one["os_mean"] == two["os_mean"]
