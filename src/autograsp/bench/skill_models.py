"""``autograsp bench skill-models``: the skill network (``perception.skill_net``) on held-out
generated scenes, offline.

The scenes are the clearing bench's generator (``bench.clear.scene``) at the bench's seed,
labelled by executing the skills (``learning.skill_data``); the shipped weights were
trained on another seed's scenes (their ``meta.data_seed``; the bench refuses to score a
model on its own training seed). Metrics (issue 19's goals; seed 004's figures in
brackets): ``skill_accuracy`` (the network's skill for each attempted object, pooled over
its true mask, against the skill that worked there; >= 0.95), ``skill_accuracy_balanced``
(the mean of each skill's recall: most attempts are simple picks), ``rules_skill_accuracy``
and ``rules_skill_accuracy_balanced`` (the rule-based selector's choice against the same
labels: the labels come from its choices and their retries, so this baseline is
favoured), ``confusion`` ("label as chosen": count), ``label_counts``, ``mask_map`` (COCO mAP over IoU 0.5-0.95 of the network's instance masks against
the true ones, every object of every map; seed 004's real data: 76), ``mask_ap50``,
``mask_ap75``, ``location_mae`` (the location map against a Gaussian of 1.5 cm round the
hand's first touch, mean absolute error per cell, seed 004's U2-Net measure: 0.027; <=
0.027), ``location_error_cm`` (median distance from the map's peak on the object to the
touch), ``inference_ms`` (the network on one core, median per map; <= 50) and
``height_map_ms`` (building the map from the views, median).
"""

from __future__ import annotations

import tempfile

import numpy as np

from autograsp.bench.clear import scene
from autograsp.bench.pick import bench_robot
from autograsp.errors import ConfigError
from autograsp.world.scene import SensorSpec

DEFAULT_N = 60
GOALS = {"skill_accuracy": ">= 0.95", "location_mae": "<= 0.027", "inference_ms": "<= 50"}


def run(n: int = DEFAULT_N, seed: int = 0, workers: int = 1, weights: str | None = None,
        progress: bool = True) -> tuple[dict, dict, list[dict]]:
    from autograsp.learning import skill_data, skills
    from autograsp.perception.skill_net import SkillModel

    model = SkillModel(weights)
    if model.meta.get("data_seed") == seed:
        raise ConfigError(f"--seed {seed}: the skill network was trained on that seed's scenes; score it on another")
    rspec = bench_robot(None, None)
    specs = [scene(i, seed, rspec, SensorSpec.named("realistic")) for i in range(n)]
    with tempfile.TemporaryDirectory(prefix="skill-models-") as tmp:
        skill_data.generate(specs, tmp, workers=workers, progress=progress)
        scenes = skill_data.load(tmp)
    s = skills.stack(scenes)
    metrics = skills.evaluate(model, s)
    metrics["height_map_ms"] = float(np.median([v for sc in scenes for v in sc["meta"]["map_ms"]]))
    metrics["label_counts"] = {k: int((s.label == i).sum()) for i, k in enumerate(s.skills)}
    metrics["unlabelled_attempts"] = int((s.label < 0).sum())
    rows = [{"case": i, "scene_seed": sc["meta"]["scene_seed"], "kinds": sc["meta"]["kinds"],
             "samples": [{k: v for k, v in smp.items() if k != "capture"} for smp in sc["meta"]["samples"]]}
            for i, sc in enumerate(scenes)]
    config = {"weights": str(model.path), "weights_meta": model.meta, "scenes": "bench.clear.scene", "sensors": "realistic",
              "hand": rspec.hand}
    return metrics, config, rows
