"""The other commands: demo, render, scene check, objects generate/check, robot check,
reach build."""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from autograsp.errors import AutograspError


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


def _pick_config(path: str):
    from autograsp.behaviors.pick_place import PickConfig

    return PickConfig.load(path)


def _cmd_render(args: argparse.Namespace) -> int:
    import imageio.v3 as iio
    import numpy as np

    from autograsp.control.joint import JointPD
    from autograsp.sim.settle import settle
    from autograsp.sim.simulator import Simulator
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
    from autograsp.sim.settle import settle
    from autograsp.sim.simulator import Simulator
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
