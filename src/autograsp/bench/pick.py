"""``autograsp bench pick``: the autonomous pick-and-place protocol (seed 001 §4.1-4.2).

Each trial is a fresh scene with one object drawn in turn from the object set (library
presets at a random pose and size, seeded per trial; a user's ``--objects`` YAML list, or a
generated series (``--series``, ``world.generate``), placed at random, meshes in one of
their stable resting poses drawn per trial unless the list says ``rest: file``), the
robot at home, a bin of 34 x 28 cm (``BENCH_BIN``, which the
longest library object fits). ``PickPlace`` runs from the first image
until the table is clear or it gives up. Ground truth grades it, and only here: whether
the object ended in the bin, and whether the held-object detector told the truth after
each lift.

Metrics: ``success_rate`` (object in the bin at the end; goal >= 0.99, seed 001 47/48),
``first_attempt_success_rate``, ``mean_cycle_s`` (simulated time from the first image to
the release over the bin, successful trials; goal <= 6), ``wall_s_per_trial`` (the same
span in wall-clock time, goal <= 2; scene building and settling not counted),
``flat_object_success_rate`` (screwdriver, hammer, book; goal >= 0.95),
``false_success_rate`` / ``false_failure_rate`` (the detector after the lift against the
truth: the object up off the table, touching the hand and nothing else; goals <= 0.01 /
0.02), ``success_rate_in_stroke`` (over the objects the hand's opening takes across their
narrowest side from above; the others counted apart), ``setup_failure_rate`` (scenes
that could not be placed or settled: no trial, no wall time), ``failure_reasons``
(counts by reason, every failed attempt), ``per_object_success``, ``per_category_success``
(objects that carry a category) and ``import_s_total`` (mesh decompositions and stable
poses made in this run rather than read from the cache, apart from the trials). Sensors are
realistic unless ``sensors="exact"``.
"""

from __future__ import annotations

import time
from collections import Counter
from dataclasses import replace
from pathlib import Path

import numpy as np

from autograsp.behaviors.oracle_pick import object_in_bin
from autograsp.behaviors.pick_place import PickConfig, PickPlace
from autograsp.bench.parallel import map_cases
from autograsp.errors import AutograspError, ConfigError
from autograsp.grasping.parametric import GraspKind
from autograsp.sim.robot import SimRobot
from autograsp.sim.settle import settle
from autograsp.sim.simulator import Simulator
from autograsp.world.build import build_world
from autograsp.world.objects import PRESETS, ObjectSpec
from autograsp.world.scene import HAND_KINDS, BinSpec, RandomObjects, RobotSpec, SceneSpec, SensorSpec, load_robot

DEFAULT_N = 100
GOALS = {"success_rate": ">= 0.99", "mean_cycle_s": "<= 6", "wall_s_per_trial": "<= 2",
         "flat_object_success_rate": ">= 0.95", "false_success_rate": "<= 0.01", "false_failure_rate": "<= 0.02"}
# The goals over a generated series (issue 16); ``goals_for`` picks them.
SERIES_GOALS = {"success_rate": ">= 0.97", "first_attempt_success_rate": ">= 0.93", "false_success_rate": "<= 0.01",
                "setup_failure_rate": "<= 0.01", "wall_s_per_trial": "<= 2"}
MISC_GOALS = {**SERIES_GOALS, "success_rate": ">= 0.95"}
FLAT_KINDS = ("screwdriver", "hammer", "book")
# Library objects a hand of this size can take from above; the plate (22 cm) and the coin
# (2 mm thick) need the dexterous skills of seed 004 and are left to that issue.
BENCH_KINDS = tuple(k for k in sorted(PRESETS) if k not in ("plate", "coin"))
# A bin that the library's longest object (a hammer, 30 cm +-15 %) fits in diagonally.
BENCH_BIN = BinSpec(center=(0.43, -0.3), size=(0.34, 0.28, 0.08))


def goals_for(series: str | None = None, **_) -> dict[str, str]:
    """The goals a run is held to: the library's, or a generated series' (every category
    of ``unknown`` at >= 0.95 too, which the table of categories shows)."""
    if series is None:
        return GOALS
    return MISC_GOALS if series == "misc" else SERIES_GOALS


def load_objects(path: str | Path) -> list[ObjectSpec]:
    """A YAML list of object specs (mesh paths relative to the file)."""
    from autograsp.config import from_dict, load_yaml

    p = Path(path)
    data = load_yaml(p)
    if not isinstance(data, list) or not data:
        raise ConfigError(f"{p}: expected a non-empty YAML list of object specs (kind, size, mesh_file, ...)")
    specs = []
    for i, d in enumerate(data):
        try:
            spec = from_dict(ObjectSpec, d)
        except ConfigError as err:
            raise type(err)(f"{p}: object {i}: {err}") from None
        if spec.mesh_file and not Path(spec.mesh_file).is_absolute():
            spec = replace(spec, mesh_file=str(p.resolve().parent / spec.mesh_file))
        specs.append(spec)
    return specs


def series_objects(series: str, seed: int) -> tuple[list[ObjectSpec], Path]:
    """The generated ``series`` for ``seed``, written (again: generation is deterministic,
    so the decomposition cache, keyed by the files' bytes, still holds) under the cache."""
    from autograsp.world.generate import generate, write_series
    from autograsp.world.mesh import cache_dir

    path = write_series(generate(series, seed=seed), cache_dir().parent / "series" / f"{series}-seed{seed}")
    return load_objects(path), path


def bench_robot(hand: str | None, robot: str | None) -> RobotSpec:
    """The benchmark's robot: the built-in arm with ``hand``, or a robot file (``--robot``;
    ``hand`` replaces its hand when given)."""
    if hand is not None and hand not in HAND_KINDS:
        raise ConfigError(f"--hand: unknown hand {hand!r}; known hands are {', '.join(HAND_KINDS)}")
    spec = load_robot(robot) if robot else RobotSpec(hand=hand or "three_finger")
    spec = replace(spec, hand=hand) if hand else spec
    if robot:  # a bad arm file is the user's error, not a setup failure of every trial
        try:
            build_world(SceneSpec(objects=[], robot=spec))
        except ConfigError as err:
            raise type(err)(f"--robot {robot}: {err}") from None
    return spec


def robot_settings(spec: RobotSpec, robot: str | None) -> dict:
    ext = spec.external_arm
    return {"hand": spec.hand, "robot": robot or "panda",
            "arm": Path(ext.mjcf).name if ext else spec.arm, "arm_joints": len(ext.joints) if ext else 7}


def _scene(i: int, seed: int, robot: RobotSpec | str, objects: list[ObjectSpec] | None,
           sensors: str = "realistic") -> tuple[SceneSpec, str]:
    s = seed * 100_003 + i
    sens = SensorSpec.named(sensors)
    if isinstance(robot, str):  # a hand's name
        robot = RobotSpec(hand=robot)
    if objects is None:
        kind = BENCH_KINDS[i % len(BENCH_KINDS)]
        return SceneSpec(random_objects=RandomObjects(count=(1, 1), kinds=(kind,)), bin=BENCH_BIN,
                         robot=robot, seed=s, sensors=sens), kind
    spec = objects[i % len(objects)]
    label = spec.name or (Path(spec.mesh_file).stem if spec.mesh_file else spec.kind)
    if spec.kind == "mesh" and spec.rest is None:  # a mesh of the user's: a stable pose per trial
        spec = replace(spec, rest="stable")
    return SceneSpec(objects=[spec], bin=BENCH_BIN, robot=robot, seed=s, sensors=sens), label


def trial(scene: SceneSpec, config: PickConfig | None = None) -> dict:
    """Run one trial; the row of the per-trial log."""
    world = build_world(scene)
    sim = Simulator(world)
    robot = SimRobot(sim)
    name = sim.object_names[0]
    z0: dict = {}
    done: dict = {}
    events: list[dict] = []

    def observer(event: str, info: dict) -> None:  # ground truth, for grading only
        row = dict(event=event, t=sim.t, **info)
        if event == "lifted":
            # Held, in truth: up off the table, touching the hand and nothing else.
            z = sim.object_pose(name).pos[2]
            touching = {c.body2 if c.body1 == name else c.body1 for c in sim.contacts() if name in (c.body1, c.body2)}
            row["truly_held"] = bool(z - z0["z"] > 0.05 and touching and touching <= sim.hand_body_names)
        if event == "opened" and "t" not in done:  # the cycle ends when the hand lets go in the bin
            done["t"], done["wall"] = sim.t, time.perf_counter()
        if event == "released":
            row["in_bin"] = object_in_bin(sim, name)
            if not row["in_bin"]:
                done.clear()
        events.append(row)

    try:
        pp = PickPlace(robot, config or PickConfig(), np.random.default_rng(scene.seed), observer=observer)
        settle(sim, pp.robot.joint)
        z0["z"] = sim.object_pose(name).pos[2]
        t0, w0 = sim.t, time.perf_counter()
        try:
            attempts = pp.clear()
            crashed = []
        except AutograspError as err:  # a command the behaviour should not have sent
            attempts, crashed = pp.attempts, [f"error: {err}"]
        ok = object_in_bin(sim, name)
        if not ok and not attempts and not crashed:  # the table looked clear from the start
            crashed = ["perception: the object was never found (the table looked clear)"]
        row = {
            "success": bool(ok), "attempts": len(attempts),
            "first_attempt": bool(ok and attempts and attempts[0].success),
            "cycle_s": (done["t"] - t0) if ok and done else None,
            "wall_s": (done["wall"] - w0) if ok and done else time.perf_counter() - w0,
            "reasons": [a.reason for a in attempts if not a.success] + crashed,
            "detector": [(e["held"], e["truly_held"]) for e in events if e["event"] == "lifted"],
            "mass_kg": world.objects[0].mass,
            "in_stroke": in_stroke(world),
            "category": world.objects[0].spec.category,
            "import_s": round(world.objects[0].import_s, 3),
            "notes": list(world.objects[0].notes),
            "ran": _ran(attempts) if ok else None,
        }
    finally:
        sim.close()
    return row


def _ran(attempts) -> str:
    """What a successful trial ran: the skills tried first (a slide), then the recipe that held."""
    skills = [a.grasp["recipe"] for a in attempts if str(a.grasp.get("provenance", "")).startswith("skill/")
              and not a.success and a.grasp.get("recipe") not in {str(k) for k in GraspKind}]
    held = [a.grasp.get("recipe", "?") for a in attempts if a.success]
    return "+".join([*dict.fromkeys(skills), *held[-1:]])


def in_stroke(world) -> bool:
    """Whether the hand's opening takes the object across its narrowest side from above
    (with the 4 mm of clearance each side the grasp planner keeps); ground truth, for
    grading."""
    o = world.objects[0]
    return bool(2 * float(np.min(o.half_extents[:2])) <= world.robot.hand.max_opening - 0.008)


def _case(i: int, seed: int, rspec, specs, sensors: str, cfg: PickConfig) -> dict:
    """Run case ``i``; its row."""
    scene, label = _scene(i, seed, rspec, specs, sensors)
    try:
        row = trial(scene, cfg)
    except AutograspError as err:  # a scene that cannot be built or settled is a setup failure
        row = {"success": False, "attempts": 0, "first_attempt": False, "cycle_s": None, "wall_s": None,
               "reasons": [f"setup: {err}"], "detector": [], "mass_kg": None, "setup_failed": True,
               "category": specs[i % len(specs)].category if specs else None}
    return dict(row, case=i, object=label, scene_seed=scene.seed)


def run(n: int = DEFAULT_N, seed: int = 0, workers: int = 1, hand: str | None = None,
        objects: str | None = None, progress: bool = True, sensors: str = "realistic",
        config: PickConfig | None = None, robot: str | None = None,
        series: str | None = None) -> tuple[dict, dict, list[dict]]:
    if objects and series:
        raise ConfigError("--objects and --series: give one of them (a YAML list, or a generated series)")
    rspec = bench_robot(hand, robot)
    hand = rspec.hand
    SensorSpec.named(sensors)
    cfg = config or PickConfig()
    specs = load_objects(objects) if objects else None
    if series:
        specs, _ = series_objects(series, seed)
    rows = map_cases(_case, [(i, seed, rspec, specs, sensors, cfg) for i in range(n)], workers, f"pick ({hand})",
                     progress)
    metrics = summarise(rows, hand)
    settings = {**robot_settings(rspec, robot), "objects": objects or (f"series {series}" if series else "library"), "kinds": list(BENCH_KINDS) if specs is None else None,
                "bin": {"center": list(BENCH_BIN.center), "size": list(BENCH_BIN.size)}, "sensors": sensors,
                "pick": cfg.to_dict()}
    return metrics, settings, rows


def rates_by(rows: list[dict], key: str, outcome: str) -> dict[str, float]:
    """The share of rows with ``outcome`` true, per value of ``key`` (rows without one left out)."""
    groups: dict[str, list[bool]] = {}
    for r in rows:
        if r.get(key):
            groups.setdefault(r[key], []).append(bool(r[outcome]))
    return {k: sum(v) / len(v) for k, v in sorted(groups.items())}


def summarise(rows: list[dict], hand: str = "three_finger") -> dict:
    n = len(rows)
    ok = [r for r in rows if r["success"]]
    # Objects that reached the bin other than by a release over it (dropped there) have
    # no cycle time.
    cycles = [r["cycle_s"] for r in ok if r["cycle_s"] is not None]
    det = [d for r in rows for d in r["detector"]]
    flat = [r for r in rows if r["object"] in FLAT_KINDS]
    reasons = Counter(x.split(":")[0] for r in rows for x in r["reasons"])
    walls = [r["wall_s"] for r in rows if r["wall_s"] is not None]
    inside = [r for r in rows if r.get("in_stroke", True) and not r.get("setup_failed")]
    outside = [r for r in rows if not r.get("in_stroke", True) and not r.get("setup_failed")]
    return {
        "success_rate": len(ok) / n,
        "first_attempt_success_rate": sum(r["first_attempt"] for r in rows) / n,
        "mean_cycle_s": float(np.mean(cycles)) if cycles else None,
        # Setup failures (a scene that could not be placed or settled) ran no trial.
        "wall_s_per_trial": float(np.mean(walls)) if walls else None,
        "setup_failure_rate": sum(bool(r.get("setup_failed")) for r in rows) / n,
        "flat_object_success_rate": (sum(r["success"] for r in flat) / len(flat)) if flat else None,
        "success_rate_in_stroke": (sum(r["success"] for r in inside) / len(inside)) if inside else None,
        "trials_out_of_stroke": n - len(inside),
        "success_rate_out_of_stroke": (sum(r["success"] for r in outside) / len(outside)) if outside else None,
        "false_success_rate": (sum(h and not t for h, t in det) / len(det)) if det else None,
        "false_failure_rate": (sum(t and not h for h, t in det) / len(det)) if det else None,
        "detector_checks": len(det),
        "mean_attempts": float(np.mean([r["attempts"] for r in rows])),
        "failure_reasons": dict(sorted(reasons.items(), key=lambda kv: -kv[1])),
        "per_object_success": rates_by(rows, "object", "success"),
        "per_category_success": rates_by(rows, "category", "success") or None,
        # Decompositions and stable poses made now (not cached), apart from the trials' wall time.
        "import_s_total": round(sum(r.get("import_s") or 0.0 for r in rows), 2),
    }
