"""``autograsp bench``: run a benchmark, compare two result folders, record them all, render
the README's figure tables; ``autograsp report``."""

from __future__ import annotations

import argparse
import re
import time
from pathlib import Path

from autograsp.cli.commands import _pick_config
from autograsp.errors import AutograspError

BENCHMARKS = ("sim", "control", "ik", "plan", "perception", "grasps", "reach", "pick", "clear", "skills", "protocol",
              "protocol-error", "calibration", "skill-models")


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
    from autograsp.cli import main

    out = args.results
    for run in RECORD:
        if only and run.file not in only:
            continue
        print(f"== {run.command()}", flush=True)
        rc = main(run.argv(out))
        if rc:
            return rc
    return 0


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
