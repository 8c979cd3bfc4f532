"""The ``autograsp`` command line: demo, pick, bench, report, render, reach build, scene check.

User errors (bad scene files, unknown names, impossible values) print one line and exit
with status 2; no traceback.
"""

from __future__ import annotations

import argparse
import os
import sys

from autograsp.cli.bench import BENCHMARKS, _cmd_bench, _cmd_report
from autograsp.cli.commands import (
    _cmd_demo,
    _cmd_objects_check,
    _cmd_objects_generate,
    _cmd_reach_build,
    _cmd_render,
    _cmd_robot_check,
    _cmd_scene_check,
)
from autograsp.cli.learning import _cmd_data_skills, _cmd_train_skills
from autograsp.errors import AutograspError

__all__ = ["BENCHMARKS", "build_parser", "entry", "main"]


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

