"""``autograsp bench clear``: clear tables of 2-7 library objects into the bin.

Each scene draws 2-7 of the demo's pickable kinds (seeded per scene, some placed touching),
and ``PickPlace.clear`` runs until the table looks empty or it gives up. Ground truth
grades the end state. Metrics (reported; the dexterous-skills issue sets goals):
``cleared_fraction_mean`` (objects in the bin over objects placed), ``scenes_fully_cleared``
(fraction), ``attempts_per_object``, ``sim_s_per_object``, ``wall_s_per_object`` and
``failure_reasons``.
"""

from __future__ import annotations

import time
from collections import Counter

import numpy as np

from autograsp.behaviors.oracle_pick import object_in_bin
from autograsp.behaviors.pick_place import PickConfig, PickPlace
from autograsp.bench.pick import BENCH_BIN
from autograsp.errors import AutograspError, ConfigError
from autograsp.sim.simulator import Simulator, settle
from autograsp.world.build import build_world
from autograsp.world.scene import HAND_KINDS, RandomObjects, RobotSpec, SceneSpec

DEFAULT_N = 50
GOALS: dict[str, str] = {}


def run(n: int = DEFAULT_N, seed: int = 0, workers: int = 1, hand: str = "three_finger",
        progress: bool = True) -> tuple[dict, dict, list[dict]]:
    if hand not in HAND_KINDS:
        raise ConfigError(f"--hand: unknown hand {hand!r}; known hands are {', '.join(HAND_KINDS)}")
    from tqdm import tqdm

    rows = []
    for i in tqdm(range(n), desc=f"clear ({hand})", disable=not progress):
        s = seed * 100_003 + i
        scene = SceneSpec(random_objects=RandomObjects(count=(2, 7), clutter=0.3), bin=BENCH_BIN,
                          robot=RobotSpec(hand=hand), seed=s)
        try:
            world = build_world(scene)
        except AutograspError as err:
            rows.append({"case": i, "scene_seed": s, "objects": 0, "in_bin": 0, "reasons": [f"setup: {err}"],
                         "attempts": 0, "sim_s": 0.0, "wall_s": 0.0})
            continue
        sim = Simulator(world)
        try:
            pp = PickPlace(sim, PickConfig(), np.random.default_rng(s))
            settle(sim, pp.robot.joint)
            t0, w0 = sim.t, time.perf_counter()
            attempts = pp.clear()
            names = sim.object_names
            rows.append({"case": i, "scene_seed": s, "objects": len(names),
                         "in_bin": int(sum(object_in_bin(sim, k) for k in names)),
                         "attempts": len(attempts), "reasons": [a.reason for a in attempts if not a.success],
                         "sim_s": sim.t - t0, "wall_s": time.perf_counter() - w0})
        except AutograspError as err:
            rows.append({"case": i, "scene_seed": s, "objects": len(world.objects), "in_bin": 0,
                         "reasons": [f"setup: {err}"], "attempts": 0, "sim_s": 0.0, "wall_s": 0.0})
        finally:
            sim.close()
    total = sum(r["objects"] for r in rows)
    metrics = {
        "cleared_fraction_mean": float(np.mean([r["in_bin"] / r["objects"] for r in rows if r["objects"]])),
        "scenes_fully_cleared": float(np.mean([r["objects"] > 0 and r["in_bin"] == r["objects"] for r in rows])),
        "objects_total": total,
        "attempts_per_object": sum(r["attempts"] for r in rows) / max(total, 1),
        "sim_s_per_object": sum(r["sim_s"] for r in rows) / max(total, 1),
        "wall_s_per_object": sum(r["wall_s"] for r in rows) / max(total, 1),
        "failure_reasons": dict(Counter(x.split(":")[0] for r in rows for x in r["reasons"]).most_common()),
    }
    return metrics, {"hand": hand, "objects_per_scene": [2, 7], "clutter": 0.3,
                     "bin": {"center": list(BENCH_BIN.center), "size": list(BENCH_BIN.size)}}, rows
