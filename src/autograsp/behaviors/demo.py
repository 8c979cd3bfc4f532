"""Pick every object of a scene into the bin and record it: the main job behind
``autograsp demo`` and ``autograsp pick``.

Writes ``video.mp4``, ``scene.png``, ``summary.json`` and ``trials.jsonl`` (one line per
attempt) into the output folder. Files are written under temporary names and renamed at
the end, so a failed run leaves nothing half-written behind.

``perception="autonomous"`` runs ``PickPlace`` (camera, wrist and fingers only);
``"oracle"`` the ground-truth baseline ``OraclePicker``. Ground truth is read here only
to grade the run (which objects ended in the bin).
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from autograsp.behaviors.oracle_pick import OraclePicker, object_in_bin
from autograsp.errors import ConfigError
from autograsp.sim.settle import settle
from autograsp.sim.simulator import Simulator
from autograsp.sim.video import VideoRecorder
from autograsp.world.build import build_world
from autograsp.world.scene import SceneSpec, default_scene

PERCEPTION = ("autonomous", "oracle")


@dataclass(frozen=True)
class DemoResult:
    summary: dict
    out_dir: Path


def _label_overlay(picker, attempts: list):
    """Marks attempts in the video: a blue bar while one runs, one white tick per attempt."""

    def overlay(frame: np.ndarray, sim) -> np.ndarray:
        if picker.label:
            frame = frame.copy()
            frame[:10, :] = (40, 160, 255)
            n = len(attempts) + (0 if attempts is getattr(picker, "attempts", None) else 1)
            for k in range(min(n, frame.shape[1] // 40)):
                frame[10:16, 40 * k + 4: 40 * k + 36] = (255, 255, 255)
        return frame

    return overlay


def run_demo(out_dir: str | Path, seed: int = 0, hand: str = "three_finger", scene: SceneSpec | None = None,
             video: bool = True, progress: bool = False, perception: str = "autonomous", config=None) -> DemoResult:
    """Pick every object of ``scene`` (default: the demo scene) into the bin, recording
    the run into ``out_dir``."""
    if perception not in PERCEPTION:
        raise ConfigError(f"perception: got {perception!r}; allowed: {', '.join(PERCEPTION)}")
    t_wall = time.perf_counter()
    out = Path(out_dir)
    scene = scene or default_scene(seed=seed, hand=hand)
    world = build_world(scene)
    sim = Simulator(world)
    rng = np.random.default_rng(scene.seed)
    picker: Any  # OraclePicker or PickPlace: the two share the demo's recording, not an interface
    if perception == "oracle":
        picker = OraclePicker(sim, rng)
        ctl = picker.ctl
        attempts: list[dict] = []
    else:
        from autograsp.behaviors.pick_place import PickConfig, PickPlace
        from autograsp.sim.robot import SimRobot

        picker = PickPlace(SimRobot(sim), config or PickConfig(), rng)
        ctl = picker.robot.joint
        attempts = picker.attempts
    settle(sim, ctl)
    out.mkdir(parents=True, exist_ok=True)
    staged: list[tuple[Path, Path]] = []
    rec = None
    try:
        import imageio.v3 as iio

        cam = "overview" if "overview" in world.cameras else next(iter(world.cameras))
        png = out / ".scene.png.part.png"
        iio.imwrite(png, sim.camera(cam).rgb())
        staged.append((png, out / "scene.png"))
        if video:
            rec = VideoRecorder(sim, out / "video.mp4", camera=cam, fps=20, width=480, height=360,
                                overlay=_label_overlay(picker, attempts))
            if perception == "oracle":
                picker.on_step = rec.on_step
            else:
                picker.robot.on_step = rec.on_step
        names = list(sim.object_names)
        if perception == "oracle":
            _oracle_run(picker, names, attempts, progress)
            trials = attempts
        else:
            picker.clear(on_attempt=_printer() if progress else None)
            trials = [a.to_json() for a in picker.attempts]
        in_bin = sum(object_in_bin(sim, n) for n in names)
        summary = {
            "success": in_bin == len(names) and len(names) > 0,
            "objects_total": len(names),
            "objects_in_bin": int(in_bin),
            "reason": _why(in_bin, names, trials),
            "sim_time_s": round(sim.t, 3),
            "wall_s": round(time.perf_counter() - t_wall, 3),
            "perception": perception,
            "sensors": scene.sensors.mode,
            "hand": scene.robot.hand,
            "seed": scene.seed,
            "attempts": trials,
        }
        if rec is not None:
            rec.close(keep=True)
            rec = None
        js = out / ".summary.json.part"
        js.write_text(json.dumps(summary, indent=2) + "\n")
        staged.append((js, out / "summary.json"))
        jl = out / ".trials.jsonl.part"
        jl.write_text("".join(json.dumps(t) + "\n" for t in trials))
        staged.append((jl, out / "trials.jsonl"))
        for tmp, final in staged:
            tmp.replace(final)
        staged.clear()
    finally:
        if rec is not None:
            rec.close(keep=False)
        for tmp, _ in staged:
            tmp.unlink(missing_ok=True)
        sim.close()
    return DemoResult(summary, out)


def _oracle_run(picker: OraclePicker, names: list[str], attempts: list[dict], progress: bool) -> None:
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(names), desc="picking", unit="object")
    for name in names:
        outcome = picker.pick(name)
        picker.label = ""
        attempts.append({"object": name, "success": outcome.success, "reason": outcome.reason,
                         **{k: v for k, v in outcome.telemetry.items() if k != "object"}})
        if bar is not None:
            bar.update(1)
            bar.set_postfix_str(f"{name}: {'ok' if outcome.success else outcome.reason.split(':')[0]}")
    if bar is not None:
        bar.close()


def _printer():
    def show(a) -> None:
        what = a.target.get("shape", "-")
        print(f"  attempt {a.index + 1}: {what} -> {'ok' if a.success else a.reason}", flush=True)

    return show


def _why(in_bin: int, names: list[str], trials: list[dict]) -> str:
    """Why the run did not clear the table ("" when it did)."""
    if not names:
        return "nothing to pick: the scene has no objects"
    if in_bin == len(names):
        return ""
    failed = [t["reason"] for t in trials if not t.get("success")]
    if not trials:
        return "nothing graspable: perception found no objects on the table"
    left = len(names) - in_bin
    last = failed[-1] if failed else "no attempt failed, but objects were not seen or not in the bin"
    return f"{left} object(s) not in the bin; last failure: {last}"
