"""``autograsp bench clear``: clear tables of 2-7 library objects into the bin.

Each scene draws 2-7 objects from every kind ``bench pick`` uses (seeded per scene, some
placed touching), and ``PickPlace.clear`` runs until the table looks empty or it gives
up. Ground truth grades the end state. Metrics (reported; the dexterous-skills issue sets
goals): ``cleared_fraction_objects`` (objects in the bin over all objects placed),
``cleared_fraction_mean`` (the same per scene, averaged over scenes),
``scenes_fully_cleared`` (fraction), ``per_kind_cleared``, ``attempts_per_object``,
``sim_s_per_object``, ``wall_s_per_object``, ``setup_failure_rate`` and
``failure_reasons``. Sensors are realistic unless ``sensors="exact"``.
"""

from __future__ import annotations

import time
from collections import Counter

import numpy as np

from autograsp.behaviors.oracle_pick import object_in_bin
from autograsp.behaviors.pick_place import PickConfig, PickPlace
from autograsp.bench.pick import BENCH_BIN, BENCH_KINDS, bench_robot, robot_settings
from autograsp.errors import AutograspError
from autograsp.sim.robot import SimRobot
from autograsp.sim.simulator import Simulator, settle
from autograsp.world.build import build_world
from autograsp.world.scene import RandomObjects, SceneSpec, SensorSpec

DEFAULT_N = 50
GOALS: dict[str, str] = {}


def run(n: int = DEFAULT_N, seed: int = 0, workers: int = 1, hand: str | None = None,
        progress: bool = True, sensors: str = "realistic",
        config: PickConfig | None = None, robot: str | None = None) -> tuple[dict, dict, list[dict]]:
    rspec = bench_robot(hand, robot)
    hand = rspec.hand
    sens = SensorSpec.named(sensors)
    cfg = config or PickConfig()
    from tqdm import tqdm

    rows = []
    for i in tqdm(range(n), desc=f"clear ({hand})", disable=not progress):
        s = seed * 100_003 + i
        scene = SceneSpec(random_objects=RandomObjects(count=(2, 7), clutter=0.3, kinds=BENCH_KINDS), bin=BENCH_BIN,
                          robot=rspec, seed=s, sensors=sens)
        try:
            world = build_world(scene)
        except AutograspError as err:
            rows.append({"case": i, "scene_seed": s, "objects": 0, "in_bin": 0, "reasons": [f"setup: {err}"],
                         "attempts": 0, "sim_s": 0.0, "wall_s": 0.0, "setup_failed": True, "kinds": {}})
            continue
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
            rows.append({"case": i, "scene_seed": s, "objects": len(names), "kinds": kinds,
                         "in_bin": int(sum(object_in_bin(sim, k) for k in names)),
                         "attempts": len(attempts), "reasons": [a.reason for a in attempts if not a.success],
                         "sim_s": sim.t - t0, "wall_s": time.perf_counter() - w0})
        except AutograspError as err:
            rows.append({"case": i, "scene_seed": s, "objects": len(world.objects), "in_bin": 0,
                         "reasons": [f"setup: {err}"], "attempts": 0, "sim_s": 0.0, "wall_s": 0.0,
                         "setup_failed": True, "kinds": {}})
        finally:
            sim.close()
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
        "scenes_fully_cleared": float(np.mean([r["objects"] > 0 and r["in_bin"] == r["objects"] for r in ran])),
        "objects_total": total,
        "attempts_per_object": sum(r["attempts"] for r in ran) / max(total, 1),
        "sim_s_per_object": sum(r["sim_s"] for r in ran) / max(total, 1),
        "wall_s_per_object": sum(r["wall_s"] for r in ran) / max(total, 1),
        "setup_failure_rate": (len(rows) - len(ran)) / max(len(rows), 1),
        "per_kind_cleared": {k: c / p for k, (p, c) in sorted(per_kind.items())},
        "failure_reasons": dict(Counter(x.split(":")[0] for r in rows for x in r["reasons"]).most_common()),
    }
    return metrics, {**robot_settings(rspec, robot), "objects_per_scene": [2, 7], "clutter": 0.3, "kinds": list(BENCH_KINDS),
                     "bin": {"center": list(BENCH_BIN.center), "size": list(BENCH_BIN.size)}, "sensors": sensors,
                     "pick": cfg.to_dict()}, rows
