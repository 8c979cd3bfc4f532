"""The ``autograsp`` command line: demo, pick, bench, report, render, reach build, scene check.

User errors (bad scene files, unknown names, impossible values) print one line and exit
with status 2; no traceback.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import sys
import time
from pathlib import Path

from autograsp.errors import AutograspError

BENCHMARKS = ("sim", "control", "ik", "plan", "perception", "grasps", "reach", "pick", "clear", "skills", "protocol",
              "protocol-error", "calibration", "skill-models")


def _cmd_demo(args: argparse.Namespace) -> int:
    from autograsp.behaviors.demo import PERCEPTION, run_demo
    from autograsp.world.scene import HAND_KINDS, default_scene, load_scene

    if args.hand is not None and args.hand not in HAND_KINDS:
        raise AutograspError(f"--hand: unknown hand {args.hand!r}; known hands are {', '.join(HAND_KINDS)}")
    if args.perception not in PERCEPTION:
        raise AutograspError(f"--perception: got {args.perception!r}; allowed: {', '.join(PERCEPTION)}")
    config = _pick_config(args.config) if args.config else None
    if args.scene:
        scene = load_scene(args.scene)
        scene = scene.with_hand(args.hand) if args.hand else scene
    else:
        scene = default_scene(args.seed, args.hand or "parallel")
    if args.sensors is not None:
        scene = scene.with_sensors(args.sensors)
    res = run_demo(args.out, scene=scene, video=not args.no_video, progress=True, perception=args.perception,
                   config=config)
    s = res.summary
    print(f"objects in bin: {s['objects_in_bin']}/{s['objects_total']}  sim {s['sim_time_s']:.1f} s  "
          f"wall {s['wall_s']:.1f} s  perception: {s['perception']}  hand: {s['hand']}  sensors: {s['sensors']}")
    if s["perception"] == "oracle":
        for a in s["attempts"]:
            print(f"  {a['object']}: {'ok' if a['success'] else a['reason']}")
    if s["reason"]:
        print(f"not cleared: {s['reason']}")
    out = Path(args.out)
    files = [out / f for f in ("video.mp4", "scene.png", "summary.json", "trials.jsonl") if (out / f).exists()]
    print("wrote " + ", ".join(str(f) for f in files))
    return 0 if s["success"] else 1


def _cmd_compare(args: argparse.Namespace) -> int:
    from autograsp.bench.compare import compare_dirs

    if len(args.dirs) != 2:
        raise AutograspError(f"bench compare: expected OLD_DIR NEW_DIR, got {len(args.dirs)} folder(s)")
    changes, notes = compare_dirs(*args.dirs)
    for note in notes:
        print(f"note: {note}")
    worse = [c for c in changes if c.worse]
    for c in worse:
        print(f"worse: {c.line()}")
    print(f"{len(worse)} of {len(changes)} judged metrics got worse beyond their noise band")
    return 1 if worse else 0


def _cmd_readme(args: argparse.Namespace) -> int:
    from autograsp.bench.record import load_results, render_readme

    if args.dirs:
        raise AutograspError("bench readme: takes no folders (use --results DIR)")
    path = Path(args.readme)
    if not path.is_file():
        raise AutograspError(f"--readme: {str(path)!r} is not a file")
    text = path.read_text()
    new = render_readme(text, load_results(args.results))
    if args.check:
        if new != text:
            print(f"{path}: figure tables differ from {args.results} (run `autograsp bench readme`)")
            return 1
        print(f"{path}: figure tables match {args.results}")
        return 0
    tmp = path.with_name(f".{path.name}.part")
    tmp.write_text(new)
    tmp.replace(path)
    print(f"{path}: figure tables rendered from {args.results}")
    return 0


def _cmd_record(args: argparse.Namespace) -> int:
    from autograsp.bench.record import RECORD

    only = set(args.dirs)
    unknown = only - {r.file for r in RECORD}
    if unknown:
        raise AutograspError(f"bench record: unknown run(s) {', '.join(sorted(unknown))}; "
                             f"known: {', '.join(r.file for r in RECORD)}")
    out = args.results
    for run in RECORD:
        if only and run.file not in only:
            continue
        print(f"== {run.command()}", flush=True)
        rc = main(run.argv(out))
        if rc:
            return rc
    return 0


def _pick_config(path: str):
    from autograsp.behaviors.pick_place import PickConfig

    return PickConfig.load(path)


def _cmd_bench(args: argparse.Namespace) -> int:
    from autograsp.bench.report import print_table, write_result

    special = {"compare": _cmd_compare, "readme": _cmd_readme, "record": _cmd_record}
    if args.name in special:
        return special[args.name](args)
    if args.dirs:
        raise AutograspError(f"bench {args.name}: unexpected argument(s) {' '.join(args.dirs)}")
    if args.name not in BENCHMARKS:
        raise AutograspError(f"bench: unknown benchmark {args.name!r}; known benchmarks are "
                             f"{', '.join(BENCHMARKS)} (and compare, readme, record)")
    if args.n is not None and args.n < 1:
        raise AutograspError(f"--n: got {args.n}; expected >= 1")
    if args.workers < 1:
        raise AutograspError(f"--workers: got {args.workers}; expected >= 1")
    t = time.perf_counter()
    import importlib

    bench = importlib.import_module(f"autograsp.bench.{args.name.replace('-', '_')}")
    n = args.n if args.n is not None else bench.DEFAULT_N
    import inspect

    extra = {}
    params = inspect.signature(bench.run).parameters
    for opt in ("hand", "objects", "series", "sensors", "config", "robot", "method", "strategy", "trials_per_object",
                "db", "resume", "executor", "address", "video_trials"):
        value = getattr(args, opt)
        if value is not None and value is not False:
            if opt not in params:
                takers = [b for b in BENCHMARKS
                          if opt in inspect.signature(importlib.import_module(f"autograsp.bench.{b.replace('-', '_')}").run).parameters]
                raise AutograspError(f"--{opt.replace('_', '-')}: benchmark {args.name!r} does not take it "
                                     f"({', '.join(takers)} do)")
            extra[opt] = _pick_config(value) if opt == "config" else value
    if "video_trials" in extra:
        extra["out_dir"] = args.out  # the videos go beside the result
    if "sensors" in extra:
        from autograsp.world.scene import SensorSpec

        SensorSpec.named(extra["sensors"])
    if args.tag is not None and not re.fullmatch(r"[a-z0-9_]+", args.tag):
        raise AutograspError(f"--tag: got {args.tag!r}; expected lower-case letters, digits and '_'")
    metrics, config, rows = bench.run(n=n, seed=args.seed, workers=args.workers, **extra)
    n = int(config.get("n", n))  # (one that sets its own number of cases: protocol's --trials-per-object)
    file = f"{args.name}-{args.tag}" if args.tag else args.name
    path = write_result(args.out, file, seed=args.seed, n=n, wall_s=time.perf_counter() - t,
                        config=config, metrics=metrics, rows=rows, benchmark=args.name)
    goals = bench.goals_for(**extra) if hasattr(bench, "goals_for") else bench.GOALS
    print_table(args.name, metrics, goals)
    failed = [r for r in rows if r.get("case") == "placement" and not r["ok"]]
    for r in failed[:5]:
        print(f"  placement seed {r['seed']}: {r['reason']}")
    print(f"wrote {path}")
    return 0


def _cmd_report(args: argparse.Namespace) -> int:
    from autograsp.bench.study_report import write_report

    print(f"wrote {write_report(args.db, args.out)}")
    return 0


def _cmd_render(args: argparse.Namespace) -> int:
    import imageio.v3 as iio
    import numpy as np

    from autograsp.control.joint import JointPD
    from autograsp.sim.simulator import Simulator, settle
    from autograsp.world.build import build_world
    from autograsp.world.scene import default_scene, load_scene

    out = Path(args.out)
    if out.suffix.lower() != ".png":
        raise AutograspError(f"--out: got {str(out)!r}; expected a .png file")
    scene = load_scene(args.scene) if args.scene else default_scene(args.seed)
    sim = Simulator(build_world(scene))
    ctl = JointPD(sim)
    ctl.hold(sim.arm_q())
    settle(sim, ctl)
    cam = sim.camera(args.camera)
    if args.depth:
        d = cam.depth()
        valid = d > 0
        img: np.ndarray = np.zeros(d.shape, np.uint8)
        if valid.any():
            lo, hi = d[valid].min(), d[valid].max()
            img[valid] = (255 * (1 - (d[valid] - lo) / max(hi - lo, 1e-6))).astype(np.uint8)
    else:
        img = cam.rgb()
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.part.png")
    iio.imwrite(tmp, img)
    tmp.replace(out)
    h, w = int(img.shape[0]), int(img.shape[1])
    print(f"wrote {out} ({args.camera}, {'depth' if args.depth else 'rgb'}, {w}x{h})")
    return 0


def _cmd_scene_check(args: argparse.Namespace) -> int:
    from autograsp.control.joint import JointPD
    from autograsp.sim.simulator import Simulator, settle
    from autograsp.world.build import build_world
    from autograsp.world.scene import load_scene

    scene = load_scene(args.file)
    world = build_world(scene)
    sim = Simulator(world)
    ctl = JointPD(sim)
    ctl.hold(sim.arm_q())
    rep = settle(sim, ctl)
    info = {
        "file": str(args.file), "ok": True, "hand": scene.robot.hand, "base": scene.robot.base,
        "cameras": list(world.cameras), "settle_s": round(rep.sim_time, 3),
        "objects": [{"name": o.name, "kind": o.spec.kind, "mass_kg": round(o.mass, 4),
                     "x": round(p.x, 3), "y": round(p.y, 3), "placed": p.how}
                    for o, p in zip(world.objects, world.placements)],
    }
    print(json.dumps(info, indent=2))
    return 0


def _cmd_objects_generate(args: argparse.Namespace) -> int:
    from autograsp.world.generate import generate, write_series

    objs = generate(args.series, args.n, args.seed)
    path = write_series(objs, args.out)
    cats = {c: sum(g.category == c for g in objs) for c in sorted({g.category for g in objs})}
    print(f"wrote {len(objs)} objects of series {args.series!r} (seed {args.seed}; "
          f"{', '.join(f'{k} {v}' for k, v in cats.items())}) and {path}")
    return 0


def _cmd_objects_check(args: argparse.Namespace) -> int:
    from autograsp.bench.objects_check import main as check

    return check(args.file, args.trials)


def _skill_scenes(args: argparse.Namespace) -> set[tuple[str, int]]:
    """Label ``--scenes`` clearing scenes and ``--skill-scenes`` skills-bench scenes of
    ``--data-seed`` into ``--data`` (resumes); the (source, scene seed) of each."""
    from autograsp.bench import clear, skills
    from autograsp.bench.pick import bench_robot
    from autograsp.learning.skill_data import generate
    from autograsp.world.scene import SensorSpec

    for name in ("scenes", "workers"):
        if getattr(args, name) < 1:
            raise AutograspError(f"--{name.replace('_', '-')}: got {getattr(args, name)}; expected >= 1")
    if args.skill_scenes < 0:
        raise AutograspError(f"--skill-scenes: got {args.skill_scenes}; expected >= 0")
    robot, sensors = bench_robot(None, None), SensorSpec.named("realistic")
    want = set()
    for source, bench, n in (("clear", clear, args.scenes), ("skills", skills, args.skill_scenes)):
        specs = [bench.scene(i, args.data_seed, robot, sensors) for i in range(n)]
        generate(specs, args.data, workers=args.workers, source=source)
        want |= {(source, s.seed) for s in specs}
    return want


def _cmd_data_skills(args: argparse.Namespace) -> int:
    from autograsp.learning.skill_data import load

    want = _skill_scenes(args)
    scenes = [sc for sc in load(args.data) if (sc["source"], sc["meta"]["scene_seed"]) in want]
    n = sum(len(sc["meta"]["samples"]) for sc in scenes)
    print(f"{len(scenes)} scenes labelled in {args.data} ({n} attempts)")
    return 0


def _cmd_train_skills(args: argparse.Namespace) -> int:
    import torch

    from autograsp.learning import skill_data, skills
    from autograsp.perception.skill_net import WEIGHTS

    if args.epochs < 1:
        raise AutograspError(f"--epochs: got {args.epochs}; expected >= 1")
    want = _skill_scenes(args)
    scenes = [sc for sc in skill_data.load(args.data) if (sc["source"], sc["meta"]["scene_seed"]) in want]
    torch.set_num_threads(max(1, args.workers))
    blob, _ = skills.train(skills.stack(scenes), epochs=args.epochs, seed=args.seed)
    blob["meta"].update(data_seed=args.data_seed, scenes=len(scenes), command=" ".join(sys.argv[1:]) or "train skills")
    out = Path(args.out) if args.out else WEIGHTS
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}")
    torch.save(blob, tmp)
    tmp.replace(out)
    print(f"wrote {out} ({blob['meta']['samples']} attempts, {blob['meta']['labelled']} labelled, "
          f"{blob['meta']['train_s']:.0f} s)")
    return 0


def _cmd_robot_check(args: argparse.Namespace) -> int:
    from autograsp.bench.robot_check import main as check

    return check(args.file, search=args.place)


def _cmd_reach_build(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from autograsp.kinematics.chain import Chain
    from autograsp.reach.maps import build, cache_path
    from autograsp.world.build import build_world
    from autograsp.world.scene import RobotSpec, SceneSpec, load_robot

    robot = load_robot(args.robot) if args.robot else RobotSpec(hand=args.hand or "parallel")
    robot = replace(robot, hand=args.hand or robot.hand, head=False)
    world = build_world(SceneSpec(objects=[], bin=None, robot=robot, cameras=[]))
    chain = Chain(world.model, world.robot.arm_joints, world.robot.tcp_site)
    t0 = time.perf_counter()
    m = build(chain, args.voxel, args.dirs, args.samples, progress=True)
    path = m.save(args.out or cache_path(chain, args.voxel, args.dirs, args.samples))
    print(f"reach map ({args.robot or 'panda'}, {robot.hand} hand): {m.hits.shape[:3]} voxels of {args.voxel} m x "
          f"{args.dirs} directions, {100 * m.hits.any(axis=3).mean():.1f} % of wrist voxels hit, arm {m.arm}; "
          f"built in {time.perf_counter() - t0:.0f} s; wrote {path}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="autograsp", description="Autonomous grasping in MuJoCo simulation.")
    sub = p.add_subparsers(dest="command", required=True)

    for name, helptext, scene_help in (
            ("demo", "the demo: clear the default scene into the bin; write video, image, summary, trial log",
             "scene YAML instead of the default scene"),
            ("pick", "pick every object of a scene into the bin, one by one, looking again after each",
             "scene YAML (required)")):
        d = sub.add_parser(name, help=helptext)
        d.add_argument("--scene", default=None, required=name == "pick", help=scene_help)
        d.add_argument("--seed", type=int, default=0, help="seed of the default scene (default 0)")
        d.add_argument("--hand", default=None, help="parallel | three_finger (default: the scene's; parallel for the default scene)")
        d.add_argument("--perception", default="autonomous",
                       help="autonomous (camera, wrist and fingers only; default) | oracle (ground-truth poses, the baseline)")
        d.add_argument("--out", default=f"runs/{name}", help=f"output folder (default runs/{name})")
        d.add_argument("--no-video", action="store_true", help="skip video.mp4 (faster)")
        d.add_argument("--sensors", default=None, help="realistic (noisy; the scene's default) | exact")
        d.add_argument("--config", default=None, help="YAML file of PickConfig settings (the autonomous path)")
        d.set_defaults(func=_cmd_demo)

    b = sub.add_parser("bench", help="run a benchmark protocol and write NAME.json")
    b.add_argument("name", help=f"benchmark: {', '.join(BENCHMARKS)}; or compare OLD_DIR NEW_DIR (the metrics that "
                   "got worse), record [RUN ...] (every recorded run into --results), readme (render the README's "
                   "figure tables from --results)")
    b.add_argument("dirs", nargs="*", help=argparse.SUPPRESS)
    b.add_argument("--tag", default=None, help="write NAME-TAG.json instead of NAME.json (a variant of a run)")
    b.add_argument("--results", default="benchmarks/results", help="record, readme: the results folder "
                   "(default benchmarks/results)")
    b.add_argument("--readme", default="README.md", help="readme: the file to render (default README.md)")
    b.add_argument("--check", action="store_true", help="readme: only check that the tables match; exit 1 if not")
    b.add_argument("--n", type=int, default=None, help="number of cases (default per benchmark: sim 100, control 20, ik 10000, plan 200, perception 100, grasps 1000, reach 500, pick 100, clear 50)")
    b.add_argument("--seed", type=int, default=0, help="seed (default 0)")
    b.add_argument("--out", default="runs/bench", help="output folder (default runs/bench)")
    b.add_argument("--workers", type=int, default=1, help="worker processes (default 1)")
    b.add_argument("--hand", default=None, help="pick, clear, protocol: parallel | three_finger (default three_finger, "
                   "or the robot file's; protocol: parallel)")
    b.add_argument("--robot", default=None, help="pick, clear, reach: robot YAML (a scene's robot: block, e.g. your own "
                   "MJCF arm as external_arm; default the built-in Panda); protocol: the cell's built-in arm, panda "
                   "(default) or desktop (seed 003's 4-DOF desktop arm and its 27.5 mm gripper)")
    b.add_argument("--objects", default=None, help="pick, clear, protocol: YAML list of object specs to use instead of "
                   "the library")
    b.add_argument("--series", default=None, help="pick, protocol: a generated series instead of the library: known | unknown | "
                   "misc (made with the bench's seed)")
    b.add_argument("--sensors", default=None, help="realistic (noisy, the default) | exact: the robot's sensors "
                   "(pick, clear, perception, grasps)")
    b.add_argument("--config", default=None, help="pick, clear: YAML file of PickConfig settings")
    b.add_argument("--method", default=None, help="protocol: the grasp method under test: parametric (default), "
                   "antipodal, random, or an installed plug-in's")
    b.add_argument("--strategy", default=None, help="protocol: the order the method's grasps are tried in: "
                   "ranked (default), score, random")
    b.add_argument("--trials-per-object", type=int, default=None, help="protocol: trials per object (sets --n)")
    b.add_argument("--db", default=None, help="protocol: the study's SQLite file (one row per trial)")
    b.add_argument("--resume", action="store_true", help="protocol: go on with the study in --db")
    b.add_argument("--video-trials", default=None, help="protocol: film these trials (e.g. 0,7) to "
                   "OUT/protocol-videos/trial-NNNN.mp4 (the cell's front camera)")
    b.add_argument("--executor", default=None, help="protocol: pool (local processes, the default) | ray")
    b.add_argument("--address", default=None, help="protocol: the Ray cluster's address (default: a local Ray "
                   "instance of --workers CPUs)")
    b.set_defaults(func=_cmd_bench)

    rp = sub.add_parser("report", help="an HTML page of a protocol study (seed 003's figures)")
    rp.add_argument("db", help="the study's SQLite file (bench protocol --db)")
    rp.add_argument("--out", default="runs/report", help="folder to write index.html and its figures to")
    rp.set_defaults(func=_cmd_report)

    r = sub.add_parser("render", help="render one camera of a scene to PNG")
    r.add_argument("--scene", default=None, help="scene YAML (default: the demo scene)")
    r.add_argument("--seed", type=int, default=0, help="seed of the default scene")
    r.add_argument("--camera", default="overview", help="camera name (default overview)")
    r.add_argument("--depth", action="store_true", help="render depth instead of RGB")
    r.add_argument("--out", default="runs/render.png", help="PNG to write")
    r.set_defaults(func=_cmd_render)

    m = sub.add_parser("reach", help="reachability and capability maps")
    msub = m.add_subparsers(dest="reach_command", required=True)
    mb = msub.add_parser("build", help="build and cache the arm's map (forward sampling, progress bar)")
    mb.add_argument("--voxel", type=float, default=0.05, help="voxel edge [m] (default 0.05)")
    mb.add_argument("--dirs", type=int, default=64, help="approach-direction bins (default 64)")
    mb.add_argument("--samples", type=int, default=64_000_000, help="random configurations (default 64,000,000)")
    mb.add_argument("--hand", default=None, help="parallel | three_finger: the tool the map is of (default parallel, "
                    "or the robot file's)")
    mb.add_argument("--robot", default=None, help="robot YAML (a scene's robot: block; default the built-in Panda)")
    mb.add_argument("--out", default=None, help="map file (default: the cache, where planners look)")
    mb.set_defaults(func=_cmd_reach_build)

    rb = sub.add_parser("robot", help="robot files")
    rsub = rb.add_subparsers(dest="robot_command", required=True)
    rc = rsub.add_parser("check", help="load a robot YAML (a scene's robot: block); report its joints, limits, "
                         "wrist sensor, reach over the table and the bin, and what to change")
    rc.add_argument("file", help="robot YAML")
    rc.add_argument("--place", action="store_true", help="search for a mount (the base moved along x, up or down) "
                    "that reaches most of the table, and print the best ones")
    rc.set_defaults(func=_cmd_robot_check)

    ob = sub.add_parser("objects", help="object sets: generate a series, check a YAML list of objects")
    osub = ob.add_subparsers(dest="objects_command", required=True)
    og = osub.add_parser("generate", help="write a seeded series of generated meshes and its objects.yaml")
    og.add_argument("--series", required=True, help="known (15 objects) | unknown (45) | misc (40)")
    og.add_argument("--n", type=int, default=None, help="number of objects (default: the series' size)")
    og.add_argument("--seed", type=int, default=0, help="seed (default 0)")
    og.add_argument("--out", required=True, help="folder to write the OBJ files and objects.yaml into")
    og.set_defaults(func=_cmd_objects_generate)
    oc = osub.add_parser("check", help="import every object of a YAML list: repairs, decomposition quality, "
                         "stable poses, and whether each settles on the table")
    oc.add_argument("file", help="YAML list of object specs (e.g. a generated objects.yaml)")
    oc.add_argument("--trials", type=int, default=1, help="resting poses settled per object (default 1)")
    oc.set_defaults(func=_cmd_objects_check)

    def skill_data_args(q: argparse.ArgumentParser) -> None:
        q.add_argument("--data", default="runs/data/skills", help="folder of labelled scenes (default "
                       "runs/data/skills; a run resumes there)")
        q.add_argument("--scenes", type=int, default=200, help="clearing scenes to label (default 200)")
        q.add_argument("--skill-scenes", type=int, default=200, help="and scenes of the skills bench (one object in "
                       "each skill's context: plates, walls, coins; default 200)")
        q.add_argument("--data-seed", type=int, default=1, help="the scenes' seed (default 1; the benches use 0)")
        q.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")

    da = sub.add_parser("data", help="datasets labelled in simulation")
    dsub = da.add_subparsers(dest="data_command", required=True)
    dsk = dsub.add_parser("skills", help="clear generated tables and label each attempted object with the skill "
                          "that worked on it (learning.skill_data)")
    skill_data_args(dsk)
    dsk.set_defaults(func=_cmd_data_skills)
    tr = sub.add_parser("train", help="train the learned parts on data autograsp labels itself")
    tsub = tr.add_subparsers(dest="train_command", required=True)
    tsk = tsub.add_parser("skills", help="the skill network: label the scenes (as data skills), train, write weights")
    skill_data_args(tsk)
    tsk.add_argument("--epochs", type=int, default=20, help="epochs (default 20)")
    tsk.add_argument("--seed", type=int, default=0, help="training seed (default 0)")
    tsk.add_argument("--out", default=None, help="weights file (default: the package's, perception/weights/"
                     "skill_net.pt)")
    tsk.set_defaults(func=_cmd_train_skills)

    s = sub.add_parser("scene", help="scene files")
    ssub = s.add_subparsers(dest="scene_command", required=True)
    c = ssub.add_parser("check", help="validate, build and settle a scene YAML; print what it holds")
    c.add_argument("file", help="scene YAML")
    c.set_defaults(func=_cmd_scene_check)
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except AutograspError as err:
        print(f"autograsp: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("autograsp: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into `head` and closed early
        sys.stderr.close()
        return 0


def entry() -> None:
    """Console entry point. OMPL's nanobind bindings report their module objects as leaked
    when the interpreter shuts down (noise on stderr, nothing is lost); after a command that
    used OMPL the process ends without that teardown, output flushed."""
    rc = main()
    if "ompl" in sys.modules:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(rc)
    sys.exit(rc)


if __name__ == "__main__":
    entry()
