"""``autograsp data skills`` and ``autograsp train skills``: label skill attempts in
generated scenes, train the skill network on them."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from autograsp.errors import AutograspError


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
