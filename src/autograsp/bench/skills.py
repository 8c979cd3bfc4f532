"""``autograsp bench skills``: seed 004's skills, each on the objects and contexts it is for.

Built so far (the others of the dexterous-skills issue are not yet, and have no metric):
- ``slide_to_edge``: the library's plate and book, one alone in the open, anywhere on the
  table (``skills.slide_to_edge``: slid over the nearest free edge the arm can work at,
  grasped by the overhang);
- ``simple_pick``: one ordinary library object in the open (the kinds ``bench pick``
  uses but the book), picked by the regular, flat, pinch and span recipes.

Case ``i`` is skill ``i mod 2``, its object drawn from that skill's kinds in turn, the
scene seeded from ``seed`` and ``i``. Each runs ``PickPlace.clear`` with the skills on,
and ground truth grades it: success is the object in the bin. Metrics:
``success_slide_to_edge``, ``success_simple_pick`` (seed 004, real three-finger gripper:
0.667 and 0.925; goal 0.95 each), ``slid_fraction`` (of the slide-to-edge cases, those
where a slide ran), ``attempts_slide_to_edge``, ``per_object_success``,
``failure_reasons`` (by skill), ``false_success_rate`` and ``wall_s_per_trial``.
Realistic sensors unless ``sensors="exact"``; the parallel gripper unless ``hand``.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import replace

import numpy as np

from autograsp.behaviors.pick_place import PickConfig
from autograsp.bench.pick import BENCH_BIN, BENCH_KINDS, bench_robot, rates_by, robot_settings, trial
from autograsp.errors import AutograspError
from autograsp.world.scene import RandomObjects, SceneSpec, SensorSpec

DEFAULT_N = 40
GOALS = {"success_slide_to_edge": ">= 0.95", "success_simple_pick": ">= 0.95"}
SLIDE_KINDS = ("plate", "book")
SKILLS = {"slide_to_edge": SLIDE_KINDS, "simple_pick": tuple(k for k in BENCH_KINDS if k not in SLIDE_KINDS)}


def case(i: int, seed: int) -> tuple[str, str, int]:
    """Case ``i``'s skill, object kind and scene seed."""
    names = list(SKILLS)
    skill = names[i % len(names)]
    kinds = SKILLS[skill]
    return skill, kinds[(i // len(names)) % len(kinds)], seed * 100_003 + i


def run(n: int = DEFAULT_N, seed: int = 0, workers: int = 1, hand: str | None = None, progress: bool = True,
        sensors: str = "realistic", config: PickConfig | None = None,
        robot: str | None = None) -> tuple[dict, dict, list[dict]]:
    rspec = bench_robot(hand or "parallel", robot)
    sens = SensorSpec.named(sensors)
    cfg = replace(config or PickConfig(), slide_to_edge=True)
    from tqdm import tqdm

    rows = []
    for i in tqdm(range(n), desc=f"skills ({rspec.hand})", disable=not progress):
        skill, kind, s = case(i, seed)
        scene = SceneSpec(random_objects=RandomObjects(count=(1, 1), kinds=(kind,)), bin=BENCH_BIN, robot=rspec,
                          seed=s, sensors=sens)
        try:
            row = trial(scene, cfg)
        except AutograspError as err:
            row = {"success": False, "attempts": 0, "reasons": [f"setup: {err}"], "detector": [], "wall_s": None,
                   "setup_failed": True}
        rows.append(dict(row, case=i, skill=skill, object=kind, scene_seed=s))
    return summarise(rows), {**robot_settings(rspec, robot), "skills": {k: list(v) for k, v in SKILLS.items()},
                             "bin": {"center": list(BENCH_BIN.center), "size": list(BENCH_BIN.size)},
                             "sensors": sensors, "pick": cfg.to_dict()}, rows


def summarise(rows: list[dict]) -> dict:
    m: dict = {}
    for skill in SKILLS:
        mine = [r for r in rows if r["skill"] == skill]
        m[f"success_{skill}"] = (sum(r["success"] for r in mine) / len(mine)) if mine else None
        m[f"failures_{skill}"] = dict(Counter(x.split(":")[0] for r in mine if not r["success"] for x in r["reasons"][-1:]))
    slides = [r for r in rows if r["skill"] == "slide_to_edge"]
    m["slid_fraction"] = (sum(any("over the table's" in x for x in r["reasons"]) for r in slides) / len(slides)) \
        if slides else None
    m["attempts_slide_to_edge"] = float(np.mean([r["attempts"] for r in slides])) if slides else None
    det = [d for r in rows for d in r["detector"]]
    m["false_success_rate"] = (sum(h and not t for h, t in det) / len(det)) if det else None
    walls = [r["wall_s"] for r in rows if r.get("wall_s") is not None]
    m["wall_s_per_trial"] = float(np.mean(walls)) if walls else None
    m["per_object_success"] = rates_by(rows, "object", "success")
    return m
