"""The CLI: the demo on a small scene, and bad input giving one line and a non-zero exit."""

import json
import subprocess
import sys

import pytest

from autograsp.cli import main


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "autograsp.cli", *args], capture_output=True, text=True, timeout=300)


def test_demo_runs_on_a_small_scene(tmp_path):
    scene = tmp_path / "one.yaml"
    scene.write_text("objects:\n  - {kind: box, place: {x: 0.45, y: 0.1, yaw: 0.2}}\nrobot: {hand: parallel}\n")
    out = tmp_path / "out"
    rc = main(["demo", "--scene", str(scene), "--hand", "parallel", "--out", str(out)])
    summary = json.loads((out / "summary.json").read_text())
    assert rc == 0 and summary["success"] is True
    assert summary["objects_total"] == 1 and summary["objects_in_bin"] == 1
    assert summary["perception"] == "autonomous" and summary["sim_time_s"] > 1
    assert (out / "video.mp4").stat().st_size > 1000 and (out / "scene.png").stat().st_size > 1000
    trials = [json.loads(x) for x in (out / "trials.jsonl").read_text().splitlines()]
    assert trials and trials[-1]["success"] and trials[-1]["grasp"]["provenance"].startswith("parametric/")
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # nothing left half-written


def test_oracle_baseline_stays_available(tmp_path):
    scene = tmp_path / "one.yaml"
    scene.write_text("objects:\n  - {kind: box, place: {x: 0.45, y: 0.1, yaw: 0.2}}\nrobot: {hand: parallel}\n")
    out = tmp_path / "out"
    rc = main(["pick", "--scene", str(scene), "--perception", "oracle", "--no-video", "--out", str(out)])
    summary = json.loads((out / "summary.json").read_text())
    assert rc == 0 and summary["perception"] == "oracle" and summary["objects_in_bin"] == 1


@pytest.mark.parametrize(
    "args, needle",
    [
        (["demo", "--hand", "claw"], "unknown hand 'claw'"),
        (["scene", "check", "missing.yaml"], "no such file"),
        (["bench", "nonsense"], "unknown benchmark 'nonsense'"),
        (["render", "--camera", "side", "--out", "x.png"], "camera 'side' is not in the scene"),
        (["train", "skills", "--epochs", "0"], "--epochs: got 0; expected >= 1"),
        (["data", "skills", "--scenes", "0"], "--scenes: got 0; expected >= 1"),
        (["data", "skills", "--skill-scenes", "-1"], "--skill-scenes: got -1; expected >= 0"),
    ],
)
def test_bad_input_one_line_nonzero_exit(args, needle, tmp_path):
    r = subprocess.run([sys.executable, "-m", "autograsp.cli", *args], capture_output=True, text=True,
                       timeout=300, cwd=tmp_path)
    assert r.returncode == 2
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and needle in lines[0] and "Traceback" not in r.stderr


def test_bad_scene_leaves_out_dir_untouched(tmp_path):
    scene = tmp_path / "bad.yaml"
    scene.write_text("objects:\n  - {kind: box, mass: -1}\n")
    out = tmp_path / "out"
    assert main(["demo", "--scene", str(scene), "--out", str(out)]) == 2
    assert not out.exists()


def test_every_subcommand_has_help():
    for args in (["--help"], ["demo", "--help"], ["bench", "--help"], ["render", "--help"], ["scene", "check", "--help"],
                 ["data", "skills", "--help"], ["train", "skills", "--help"]):
        r = run_cli(*args)
        assert r.returncode == 0 and "usage" in r.stdout


@pytest.mark.parametrize("text, message", [
    ("fingerforce: 3\n", "pick: unknown key 'fingerforce'; allowed keys are grip_force"),
    ("grip_force: fast\n", "pick.grip_force: got 'fast'"),
    ("grip_force: -2\n", "pick.grip_force: got -2.0; expected a force > 0 N"),
    ("ik_checks: 0\n", "pick.ik_checks: got 0; expected an integer >= 1"),
])
def test_a_bad_pick_config_is_one_line_exit_2_and_writes_nothing(tmp_path, text, message):
    cfg = tmp_path / "pick.yaml"
    cfg.write_text(text)
    for args in (["demo", "--config", str(cfg), "--out", str(tmp_path / "demo")],
                 ["bench", "pick", "--n", "1", "--config", str(cfg), "--out", str(tmp_path / "bench")]):
        r = subprocess.run([sys.executable, "-m", "autograsp.cli", *args], capture_output=True, text=True)
        assert r.returncode == 2 and r.stderr.count("\n") == 1 and message in r.stderr, r.stderr
        assert "Traceback" not in r.stderr
    assert not (tmp_path / "demo").exists() and not (tmp_path / "bench").exists()


def test_a_bad_sensor_setting_is_named(tmp_path):
    r = subprocess.run([sys.executable, "-m", "autograsp.cli", "bench", "pick", "--n", "1", "--sensors", "noisy",
                        "--out", str(tmp_path / "b")], capture_output=True, text=True)
    assert r.returncode == 2 and "--sensors: got 'noisy'; allowed: realistic, exact" in r.stderr
    r = subprocess.run([sys.executable, "-m", "autograsp.cli", "bench", "ik", "--n", "1", "--sensors", "exact",
                        "--out", str(tmp_path / "b")], capture_output=True, text=True)
    assert r.returncode == 2 and "--sensors: benchmark 'ik' does not take it" in r.stderr
    assert not (tmp_path / "b").exists()
