"""``autograsp bench skills``: seed 004's skills, each on the objects and contexts it is for.

The contexts (seed 004 ch. 3), and what autograsp runs in each:
- ``slide_to_edge``: the library's plate and book, one alone in the open, anywhere on the
  table (``skills.slide_to_edge``: slid over the nearest free edge the arm can work at,
  grasped by the overhang);
- ``push_to_vertical``: a can, bottle, box, cracker box, cylinder or banana flush against
  a wall on the table's far (+x) or left (+y) edge (the -y edge holds the bin):
  ``skills.push_to_vertical`` where it stands tall enough to be closed on from the side
  (pushed against the wall, then grasped), else the simple pick or a slide away from the
  wall; the wall is left out of what is seen (the cell's model has it);
- ``push_to_horizontal``: a ball, plum, orange, sphere or tape roll in the open
  (``skills.push_to_horizontal``: the fingertips poked to the table and swept shut along
  it, where the hand's palm clears the object's top; else the simple pick);
- ``flip``: a coin (2 mm), a lego brick or a flat brick in the open: the context of seed
  004's flip, which is not built; found by colour where depth cannot see them, and
  pinched from the table (a coin by its rim, from half its height);
- ``simple_pick``: one of the other library objects in the open, picked by the regular,
  flat, pinch and span recipes.

Case ``i`` is context ``i mod 5``, its object drawn from that context's kinds in turn, the
scene seeded from ``seed`` and ``i``. Each runs ``PickPlace.clear`` with the slide to the
edge and the push skills on, and ground truth grades it: success is the object in the bin.
Metrics: ``success_<context>`` (seed 004, real three-finger gripper: slide-to-edge 0.667,
push-to-vertical 0.92, push-to-horizontal 0.853, flip 0.719, simple-pick 0.925; goal 0.95
each), ``failures_<context>`` (by reason), ``skills_<context>`` (what the successful
attempts ran: a recipe or a skill), ``slid_fraction`` (of the slide-to-edge cases, those
where a slide ran), ``attempts_slide_to_edge``, ``per_object_success``,
``false_success_rate`` and ``wall_s_per_trial``. Realistic sensors unless
``sensors="exact"``; the parallel gripper unless ``hand``.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import replace

import numpy as np

from autograsp.behaviors.pick_place import PickConfig
from autograsp.bench.parallel import map_cases
from autograsp.bench.pick import BENCH_BIN, BENCH_KINDS, bench_robot, rates_by, robot_settings, trial
from autograsp.errors import AutograspError
from autograsp.world.scene import Edge, RandomObjects, SceneSpec, SensorSpec, WallSpec

DEFAULT_N = 40
SLIDE_KINDS = ("plate", "book")
WALL_KINDS = ("can", "bottle", "box", "cracker_box", "cylinder", "banana")
ROUND_KINDS = ("ball", "plum", "orange", "sphere", "tape_roll")
FLIP_KINDS = ("coin", "lego_brick", "flat_brick")
SKILLS = {"slide_to_edge": SLIDE_KINDS, "push_to_vertical": WALL_KINDS, "push_to_horizontal": ROUND_KINDS,
          "flip": FLIP_KINDS,
          "simple_pick": tuple(k for k in BENCH_KINDS if k not in SLIDE_KINDS + ROUND_KINDS + FLIP_KINDS)}
GOALS = {f"success_{k}": ">= 0.95" for k in SKILLS}
WALL_EDGES: tuple[Edge, ...] = ("+x", "+y")  # (the -y edge holds the bin)


def case(i: int, seed: int) -> tuple[str, str, int]:
    """Case ``i``'s context, object kind and scene seed."""
    names = list(SKILLS)
    skill = names[i % len(names)]
    kinds = SKILLS[skill]
    return skill, kinds[(i // len(names)) % len(kinds)], seed * 100_003 + i


def scene(i: int, seed: int, robot, sensors: SensorSpec) -> SceneSpec:
    """Case ``i``'s scene: one object of its kind, against a wall in the ``push_to_vertical``
    context."""
    skill, kind, s = case(i, seed)
    walls = [WallSpec(WALL_EDGES[(i // len(SKILLS)) % len(WALL_EDGES)])] if skill == "push_to_vertical" else []
    return SceneSpec(random_objects=RandomObjects(count=(1, 1), kinds=(kind,), near_wall=1.0 if walls else 0.0),
                     walls=walls, bin=BENCH_BIN, robot=robot, seed=s, sensors=sensors)


def _case(i: int, seed: int, rspec, sens: SensorSpec, cfg: PickConfig) -> dict:
    """Run case ``i``; its row."""
    skill, kind, s = case(i, seed)
    try:
        row = trial(scene(i, seed, rspec, sens), cfg)
    except AutograspError as err:
        row = {"success": False, "attempts": 0, "reasons": [f"setup: {err}"], "detector": [], "wall_s": None,
               "setup_failed": True}
    return dict(row, case=i, skill=skill, object=kind, scene_seed=s)


def run(n: int = DEFAULT_N, seed: int = 0, workers: int = 1, hand: str | None = None, progress: bool = True,
        sensors: str = "realistic", config: PickConfig | None = None,
        robot: str | None = None) -> tuple[dict, dict, list[dict]]:
    rspec = bench_robot(hand or "parallel", robot)
    sens = SensorSpec.named(sensors)
    cfg = replace(config or PickConfig(), slide_to_edge=True, push_skills=True)
    rows = map_cases(_case, [(i, seed, rspec, sens, cfg) for i in range(n)], workers, f"skills ({rspec.hand})",
                     progress)
    return summarise(rows), {**robot_settings(rspec, robot), "skills": {k: list(v) for k, v in SKILLS.items()},
                             "bin": {"center": list(BENCH_BIN.center), "size": list(BENCH_BIN.size)},
                             "wall_edges": list(WALL_EDGES),
                             "sensors": sensors, "pick": cfg.to_dict()}, rows


def summarise(rows: list[dict]) -> dict:
    m: dict = {}
    for skill in SKILLS:
        mine = [r for r in rows if r["skill"] == skill]
        m[f"success_{skill}"] = (sum(r["success"] for r in mine) / len(mine)) if mine else None
        m[f"failures_{skill}"] = dict(Counter(x.split(":")[0] for r in mine if not r["success"] for x in r["reasons"][-1:]))
        m[f"skills_{skill}"] = dict(Counter(r["ran"] for r in mine if r["success"] and r.get("ran")))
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
