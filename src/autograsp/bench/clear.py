"""``autograsp bench clear``: clear tables of 2-7 library objects into the bin.

Each scene draws 2-7 objects from every kind in the library, the plate and the coin
included (seeded per scene, some placed touching); every third scene has a wall on the
table's far (+x) or left (+y) edge with half of its objects placed against it (seed
004's context-aware clearing). ``PickPlace.clear`` runs, with slide-to-edge on, until the
table looks empty or it gives up; ground truth grades the end state. Metrics (seed 004:
36 of 45 scenes, 0.80, fully cleared; goals >= 0.95 of scenes and >= 0.99 of objects):
``cleared_fraction_objects`` (objects in the bin over all objects placed),
``cleared_fraction_mean`` (the same per scene, averaged over scenes),
``scenes_fully_cleared`` (fraction), ``scenes_fully_cleared_by_count`` (by the number of
objects placed, seed 004 Table 8.2), ``scenes_fully_cleared_wall`` (the scenes with a
wall), ``per_kind_cleared``, ``attempts_per_object``, ``sim_s_per_object``,
``wall_s_per_object``, ``setup_failure_rate``, ``failure_reasons`` and ``objects_left``
(where the objects not in the bin ended, by ground truth: ``where``). Sensors are
realistic unless ``sensors="exact"``.
"""

from __future__ import annotations

import time
from collections import Counter
from dataclasses import replace

import numpy as np

from autograsp.behaviors.oracle_pick import object_in_bin
from autograsp.behaviors.pick_place import PickConfig, PickPlace
from autograsp.bench.parallel import map_cases
from autograsp.bench.pick import BENCH_BIN, bench_robot, robot_settings
from autograsp.errors import AutograspError
from autograsp.sim.robot import SimRobot
from autograsp.sim.settle import settle
from autograsp.sim.simulator import Simulator
from autograsp.world.build import build_world
from autograsp.world.objects import PRESETS
from autograsp.world.scene import Edge, RandomObjects, RobotSpec, SceneSpec, SensorSpec, WallSpec

DEFAULT_N = 50
GOALS = {"scenes_fully_cleared": ">= 0.95 (seed 004: 0.80)", "cleared_fraction_objects": ">= 0.99"}
CLEAR_KINDS = tuple(sorted(PRESETS))
WALL_EVERY = 3  # every third scene has a wall
WALL_EDGES: tuple[Edge, ...] = ("+x", "+y")  # (the -y edge holds the bin)


def scene(i: int, seed: int, robot: RobotSpec, sensors: SensorSpec) -> SceneSpec:
    """Case ``i``'s scene."""
    s = seed * 100_003 + i
    walls = [WallSpec(WALL_EDGES[(i // WALL_EVERY) % len(WALL_EDGES)])] if i % WALL_EVERY == WALL_EVERY - 1 else []
    return SceneSpec(random_objects=RandomObjects(count=(2, 7), clutter=0.3, kinds=CLEAR_KINDS,
                                                  near_wall=0.5 if walls else 0.0),
                     walls=walls, bin=BENCH_BIN, robot=robot, seed=s, sensors=sensors)


def _case(i: int, seed: int, rspec, sens: SensorSpec, cfg: PickConfig) -> dict:
    """Clear case ``i``'s scene; its row."""
    spec = scene(i, seed, rspec, sens)
    s = spec.seed
    setup = {"case": i, "scene_seed": s, "in_bin": 0, "attempts": 0, "sim_s": 0.0, "wall_s": 0.0,
             "setup_failed": True, "kinds": {}}
    try:
        world = build_world(spec)
    except AutograspError as err:
        return dict(setup, objects=0, reasons=[f"setup: {err}"])
    sim = Simulator(world)
    try:
        pp = PickPlace(SimRobot(sim), cfg, np.random.default_rng(s))
        settle(sim, pp.robot.joint)
        t0, w0 = sim.t, time.perf_counter()
        attempts = pp.clear()
        names = sim.object_names
        kinds: dict[str, list[int]] = {}
        for o in world.objects:
            kinds.setdefault(o.spec.kind, [0, 0])
            kinds[o.spec.kind][0] += 1
            kinds[o.spec.kind][1] += int(object_in_bin(sim, o.name))
        left = {k: where(sim, k) for k in names if not object_in_bin(sim, k)}
        return {"case": i, "scene_seed": s, "objects": len(names), "kinds": kinds, "wall": bool(spec.walls),
                "in_bin": int(sum(object_in_bin(sim, k) for k in names)), "left": left,
                "attempts": len(attempts), "reasons": [a.reason for a in attempts if not a.success],
                "sim_s": sim.t - t0, "wall_s": time.perf_counter() - w0}
    except AutograspError as err:
        return dict(setup, objects=len(world.objects), reasons=[f"setup: {err}"])
    finally:
        sim.close()


def run(n: int = DEFAULT_N, seed: int = 0, workers: int = 1, hand: str | None = None,
        progress: bool = True, sensors: str = "realistic",
        config: PickConfig | None = None, robot: str | None = None) -> tuple[dict, dict, list[dict]]:
    rspec = bench_robot(hand, robot)
    hand = rspec.hand
    sens = SensorSpec.named(sensors)
    cfg = replace(config or PickConfig(), slide_to_edge=True, push_skills=True)
    rows = map_cases(_case, [(i, seed, rspec, sens, cfg) for i in range(n)], workers, f"clear ({hand})", progress)
    ran = [r for r in rows if not r.get("setup_failed")]
    total = sum(r["objects"] for r in ran)
    per_kind: dict[str, list[int]] = {}
    for r in ran:
        for k, (placed, cleared) in r["kinds"].items():
            acc = per_kind.setdefault(k, [0, 0])
            acc[0] += placed
            acc[1] += cleared
    metrics = {
        "cleared_fraction_objects": sum(r["in_bin"] for r in ran) / max(total, 1),
        "cleared_fraction_mean": float(np.mean([r["in_bin"] / r["objects"] for r in ran if r["objects"]])),
        "scenes_fully_cleared": _cleared(ran),
        "scenes_fully_cleared_by_count": {str(k): _cleared([r for r in ran if r["objects"] == k])
                                          for k in sorted({r["objects"] for r in ran})},
        "scenes_fully_cleared_wall": _cleared([r for r in ran if r.get("wall")]),
        "objects_total": total,
        "attempts_per_object": sum(r["attempts"] for r in ran) / max(total, 1),
        "sim_s_per_object": sum(r["sim_s"] for r in ran) / max(total, 1),
        "wall_s_per_object": sum(r["wall_s"] for r in ran) / max(total, 1),
        "setup_failure_rate": (len(rows) - len(ran)) / max(len(rows), 1),
        "per_kind_cleared": {k: c / p for k, (p, c) in sorted(per_kind.items())},
        "objects_left": dict(Counter(w for r in ran for w in r.get("left", {}).values()).most_common()),
        "failure_reasons": dict(Counter(x.split(":")[0] for r in rows for x in r["reasons"]).most_common()),
    }
    return metrics, {**robot_settings(rspec, robot), "objects_per_scene": [2, 7], "clutter": 0.3, "kinds": list(CLEAR_KINDS),
                     "walls": {"every": WALL_EVERY, "edges": list(WALL_EDGES), "near_wall": 0.5},
                     "bin": {"center": list(BENCH_BIN.center), "size": list(BENCH_BIN.size)}, "sensors": sensors,
                     "pick": cfg.to_dict()}, rows


def where(sim, name: str) -> str:
    """Ground truth, for an object not in the bin at the end: ``table`` (on it: given up,
    or never seen), ``floor`` (knocked or dropped off it, or thrown out of the bin),
    ``hand`` (touching the robot and nothing else) or ``elsewhere`` (on the bin's rim, on
    a wall, in the air)."""
    p = sim.object_pose(name).pos
    t = sim.world.scene.table
    touching = {c.body2 if c.body1 == name else c.body1 for c in sim.contacts() if name in (c.body1, c.body2)}
    if touching and touching <= sim.hand_body_names:
        return "hand"
    half = np.array(t.size) / 2
    if p[2] < t.top_z - 0.05:
        return "floor"
    if np.all(np.abs(p[:2] - np.array(t.center)) <= half) and p[2] < t.top_z + 0.3:
        return "table"
    return "elsewhere"


def _cleared(rows: list[dict]) -> float | None:
    """The fraction of ``rows``' scenes left with every object in the bin."""
    return float(np.mean([r["objects"] > 0 and r["in_bin"] == r["objects"] for r in rows])) if rows else None
