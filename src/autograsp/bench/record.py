"""The benchmark record: ``make bench`` runs every benchmark at the size the README quotes
into ``benchmarks/results/``, and the README's figure tables are rendered from those
files, never typed.

``RECORD`` lists the runs (a result file each); ``TABLES`` which files and metrics each
README table shows. A table in the README stands between ``<!-- figures: KEY -->`` and
``<!-- /figures -->``; ``render_readme`` replaces what is between them and leaves the
rest of the text alone.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path

from autograsp.errors import ConfigError

RESULTS_DIR = Path("benchmarks/results")


@dataclass(frozen=True)
class Run:
    """One recorded run: ``autograsp bench NAME --n N --seed 0 ARGS``, written as ``FILE.json``."""

    file: str
    name: str
    n: int
    args: tuple[str, ...] = ()

    def argv(self, out: str | Path) -> list[str]:
        tag = self.file[len(self.name) + 1:] if self.file != self.name else ""
        return ["bench", self.name, "--n", str(self.n), "--seed", "0", "--out", str(out), *self.args,
                *(("--tag", tag) if tag else ())]

    def command(self) -> str:
        extra = " ".join(a for a in self.args)
        return f"autograsp bench {self.name} --n {self.n} --seed 0" + (f" {extra}" if extra else "")


RECORD = (
    Run("sim", "sim", 100),
    Run("control", "control", 20),
    Run("ik", "ik", 10_000),
    Run("plan", "plan", 200),
    Run("perception", "perception", 100),
    Run("perception-exact", "perception", 100, ("--sensors", "exact")),
    Run("grasps", "grasps", 1000),
    Run("pick", "pick", 100),
    Run("pick-exact", "pick", 100, ("--sensors", "exact")),
    Run("pick-parallel", "pick", 100, ("--hand", "parallel")),
    Run("clear", "clear", 50),
    # Seed 004's skills (issue 19), parallel gripper: 40 cases each of those built so far.
    Run("skills", "skills", 200),
    Run("skills-three_finger", "skills", 200, ("--hand", "three_finger")),
    # The learned skill selector (issue 19): offline on held-out scenes, then clearing with it.
    Run("skill-models", "skill-models", 60, ("--workers", "2")),
    Run("clear-learned", "clear", 50, ("--config", "benchmarks/configs/learned_selector.yaml")),
    # Public arms of other makers (benchmarks/arms/get_robosuite_arms.sh fetches them).
    Run("pick-ur5e", "pick", 100, ("--robot", "benchmarks/arms/ur5e.yaml")),
    Run("pick-iiwa", "pick", 100, ("--robot", "benchmarks/arms/iiwa.yaml")),
    Run("clear-ur5e", "clear", 50, ("--robot", "benchmarks/arms/ur5e.yaml")),
    Run("clear-iiwa", "clear", 50, ("--robot", "benchmarks/arms/iiwa.yaml")),
    # Each arm's reachability map, built fresh (and cached), against IK.
    Run("reach", "reach", 500),
    Run("reach-ur5e", "reach", 500, ("--robot", "benchmarks/arms/ur5e.yaml")),
    Run("reach-iiwa", "reach", 500, ("--robot", "benchmarks/arms/iiwa.yaml")),
    # Generated objects never seen by any part of autograsp (issue 16): 5 trials per object.
    Run("pick-unknown", "pick", 225, ("--series", "unknown")),
    Run("pick-misc", "pick", 200, ("--series", "misc")),
    Run("pick-unknown_parallel", "pick", 225, ("--series", "unknown", "--hand", "parallel")),
    Run("pick-misc_parallel", "pick", 200, ("--series", "misc", "--hand", "parallel")),
    # Seed 003's protocol (issue 17) over the three generated series: 2 trials per object.
    Run("protocol", "protocol", 200, ("--series", "known,unknown,misc", "--workers", "2")),
    Run("protocol-three_finger", "protocol", 200, ("--series", "known,unknown,misc", "--workers", "2", "--hand",
                                                   "three_finger")),
    Run("protocol-desktop", "protocol", 200, ("--series", "known,unknown,misc", "--workers", "2", "--robot", "desktop")),
    # The cell's own measurement error (seed 003 Table 9) and its calibration (§5.2).
    Run("protocol-error", "protocol-error", 20, ("--workers", "2")),
    Run("calibration", "calibration", 5),
)


@dataclass(frozen=True)
class Table:
    """A README table: one column per result file, one row per metric (None: every
    metric of the first file that is a number)."""

    columns: tuple[tuple[str, str], ...]  # (heading, file)
    metrics: tuple[str, ...] | None = None
    goals: dict[str, str] | None = None  # instead of the first file's benchmark's GOALS


TABLES = {
    "sim": Table((("measured", "sim"),)),
    "control": Table((("measured", "control"),)),
    "ik": Table((("measured", "ik"),)),
    "plan": Table((("measured", "plan"),)),
    "perception": Table((("realistic sensors", "perception"), ("exact sensors", "perception-exact")), (
        "detection_recall", "false_objects_per_scene", "shape_class_accuracy", "center_error_mm_median",
        "dimension_error_mm_median", "axis_error_deg_median", "ms_per_scene_median", "icp_model_accuracy",
        "icp_position_error_mm_median", "icp_yaw_error_deg_median", "fragments_per_scene")),
    "grasps": Table((("measured", "grasps"),)),
    "pick": Table((("three-finger", "pick"), ("parallel", "pick-parallel"), ("three-finger, exact sensors", "pick-exact")), (
        "success_rate", "success_rate_in_stroke", "first_attempt_success_rate", "mean_cycle_s", "wall_s_per_trial",
        "flat_object_success_rate", "false_success_rate", "false_failure_rate", "mean_attempts",
        "setup_failure_rate")),
    "pick_objects": Table((("three-finger", "pick"), ("parallel", "pick-parallel"), ("three-finger, exact sensors", "pick-exact")),
                          ("per_object_success",)),
    "clear": Table((("Panda, three-finger", "clear"), ("UR5e, three-finger", "clear-ur5e"),
                    ("iiwa 14, three-finger", "clear-iiwa"), ("Panda, learned skill selector", "clear-learned")), (
        "cleared_fraction_objects", "cleared_fraction_mean", "scenes_fully_cleared", "scenes_fully_cleared_wall",
        "scenes_fully_cleared_by_count", "objects_total", "attempts_per_object", "sim_s_per_object",
        "wall_s_per_object", "setup_failure_rate", "failure_reasons", "objects_left")),
    "skills": Table((("Panda, parallel gripper", "skills"), ("Panda, three-finger", "skills-three_finger")), (
        "success_slide_to_edge", "failures_slide_to_edge", "success_push_to_vertical", "failures_push_to_vertical",
        "skills_push_to_vertical", "success_push_to_horizontal", "failures_push_to_horizontal",
        "skills_push_to_horizontal", "success_flip", "failures_flip", "skills_flip", "success_simple_pick",
        "failures_simple_pick", "slid_fraction", "attempts_slide_to_edge", "false_success_rate", "wall_s_per_trial"),
        {"success_slide_to_edge": ">= 0.95 (seed 004: 0.667)", "success_simple_pick": ">= 0.95 (seed 004: 0.925)",
         "success_push_to_vertical": ">= 0.95 (seed 004: 0.92)",
         "success_push_to_horizontal": ">= 0.95 (seed 004: 0.853)",
         "success_flip": ">= 0.95 (seed 004: 0.719; the flip is not built: the pinch)"}),
    "skill_models": Table((("held-out scenes", "skill-models"),), (
        "skill_accuracy", "skill_accuracy_balanced", "rules_skill_accuracy", "confusion", "label_counts", "unlabelled_attempts", "labelled_objects", "mask_map", "mask_ap50", "mask_ap75",
        "location_mae", "location_error_cm", "inference_ms", "height_map_ms"),
        {"skill_accuracy": ">= 0.95", "mask_map": "reported (seed 004, real data: 76)",
         "location_mae": "<= 0.027 (seed 004's U2-Net: 0.027)", "inference_ms": "<= 50"}),
    "reach": Table((("Panda (built in)", "reach"), ("UR5e", "reach-ur5e"), ("iiwa 14", "reach-iiwa"))),
    "arms": Table((("Panda (built in)", "pick"), ("UR5e", "pick-ur5e"), ("iiwa 14", "pick-iiwa")), (
        "success_rate", "first_attempt_success_rate", "mean_cycle_s", "wall_s_per_trial", "false_success_rate",
        "false_failure_rate", "failure_reasons"),
        {"success_rate": ">= 0.97 (each arm)", "mean_cycle_s": "<= 6", "wall_s_per_trial": "<= 2",
         "false_success_rate": "<= 0.01", "false_failure_rate": "<= 0.02"}),
    "series": Table((("three-finger, unknown", "pick-unknown"), ("three-finger, misc", "pick-misc"),
                     ("parallel, unknown", "pick-unknown_parallel"), ("parallel, misc", "pick-misc_parallel")), (
        "success_rate", "first_attempt_success_rate", "per_category_success", "false_success_rate",
        "false_failure_rate", "setup_failure_rate", "mean_cycle_s", "wall_s_per_trial", "mean_attempts",
        "failure_reasons", "import_s_total"),
        {"success_rate": ">= 0.97 (misc >= 0.95)", "first_attempt_success_rate": ">= 0.93",
         "per_category_success.components": ">= 0.95", "per_category_success.household": ">= 0.95",
         "per_category_success.tools": ">= 0.95", "false_success_rate": "<= 0.01", "setup_failure_rate": "<= 0.01",
         "wall_s_per_trial": "<= 2"}),
    "protocol": Table((("Panda, parallel gripper", "protocol"), ("Panda, three-finger", "protocol-three_finger"),
                       ("desktop arm, 27.5 mm gripper", "protocol-desktop")), (
        "pass_rate", "pass_rate_in_stroke", "trials_in_stroke", "os_mean", "oe_mean", "os_mean_pass", "oe_mean_pass", "os_mean_fail", "oe_mean_fail",
        "oe_undefined", "pass_rate_by_series", "os_mean_by_series", "oe_mean_by_series", "per_category", "failure_reasons", "setup_failure_rate", "crashed_trials",
        "mask_at_image_edge", "centring_error_mm", "weight_error_g", "wall_s_per_trial", "trials_per_hour"),
        {"pass_rate": ">= 0.99 (seed 003: 0.990)", "os_mean": ">= 0.75 (seed 003: 0.63)",
         "oe_mean": ">= 0.99 (seed 003: 0.98)", "trials_per_hour": ">= 1,000 (--workers 2)"}),
    "protocol_error": Table((("Panda, parallel gripper", "protocol-error"),), (
        "os_error_vision", "oe_error_vision", "os_error_belt", "oe_error_belt", "os_error_robot", "oe_error_robot",
        "os_error_vision_max", "os_error_belt_max", "os_error_robot_max", "centring_error_mm", "centring_error_mm_max",
        "weight_error_g", "robot_pass_rate", "resume_identical", "wall_s_per_measurement"),
        {"os_error_vision": "<= 0.0012 (seed 003 Table 9)", "oe_error_vision": "<= 0.0001 (seed 003)",
         "os_error_belt": "reported (seed 003: 0.0204)", "oe_error_belt": "reported (seed 003: 0.0007)",
         "os_error_robot": "reported (seed 003: 0.0545)", "oe_error_robot": "reported (seed 003: 0.0033)",
         "resume_identical": "1"}),
    "calibration": Table((("measured", "calibration"),), (
        "vision_robot_residual_mm", "vision_robot_rms_mm", "rotation_offset_deg", "mm_per_px", "mm_per_px_true",
        "mm_per_px_error", "bed_height_residual_mm", "cog_residual_px", "cog_residual_mm", "weight_error_g", "wall_s"),
        {"vision_robot_residual_mm": "<= 0.5 (seed 003 Table 8: 0.24)", "cog_residual_mm": "<= 0.6 (seed 003 Table 7)",
         "weight_error_g": "<= 0.1 (seed 003 Table 6)"}),
}


def _fmt(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return str(v).lower()
    if isinstance(v, int):
        return f"{v:,}"
    if isinstance(v, float):
        if v != 0 and (abs(v) >= 1e5 or abs(v) < 1e-3):
            return f"{v:.3g}"
        return f"{v:.4g}" if abs(v) < 1000 else f"{v:,.0f}"
    return str(v)


def load_results(results: str | Path) -> dict[str, dict]:
    d = Path(results)
    if not d.is_dir():
        raise ConfigError(f"results: {str(d)!r} is not a folder of benchmark results (run `make bench`)")
    return {p.stem: json.loads(p.read_text()) for p in sorted(d.glob("*.json"))}


def _goals(name: str) -> dict[str, str]:
    import importlib

    return dict(getattr(importlib.import_module(f"autograsp.bench.{name.replace('-', '_')}"), "GOALS", {}))


def render_table(key: str, docs: dict[str, dict]) -> str:
    """The markdown of table ``key`` from the loaded result documents."""
    table = TABLES[key]
    missing = [f for _, f in table.columns if f not in docs]
    if missing:
        raise ConfigError(f"figures {key!r}: no result {', '.join(m + '.json' for m in missing)} (run `make bench`)")
    cols = [(h, docs[f]) for h, f in table.columns]
    first = cols[0][1]
    goals = table.goals if table.goals is not None else _goals(first["benchmark"])
    names = table.metrics or tuple(k for k, v in first["metrics"].items() if isinstance(v, int | float))
    rows: list[tuple[str, list]] = []
    for m in names:
        vals = [d["metrics"].get(m) for _, d in cols]
        if all(isinstance(v, dict) for v in vals if v is not None) and any(isinstance(v, dict) for v in vals):
            keys = sorted({k for v in vals if v for k in v})
            rows += [(f"{m}.{k}", [(v or {}).get(k) for v in vals]) for k in keys]
        elif any(v is not None for v in vals):
            rows.append((m, vals))
    head = "| metric | " + " | ".join(h for h, _ in cols) + " | goal |"
    lines = [head, "|" + "---|" * (len(cols) + 2)]
    for m, vals in rows:
        lines.append(f"| `{m}` | " + " | ".join(_fmt(v) for v in vals) + f" | {goals.get(m, '')} |")
    runs = {r.file: r for r in RECORD}
    src = "; ".join(f"`{runs[f].command() if f in runs else f}` ("
                    + (f"{d['config']['sensors']} sensors, " if "sensors" in d["config"] else "")
                    + f"commit {d['git_commit']}, {d['wall_s']:.0f} s)" for (_, f), (_, d) in zip(table.columns, cols))
    return "\n".join(lines) + f"\n\nFrom `benchmarks/results/`: {src}."


BLOCK = re.compile(r"(<!-- figures: (\w+) -->\n)(.*?)(<!-- /figures -->)", re.S)


def render_readme(text: str, docs: dict[str, dict]) -> str:
    """``text`` with every figure block re-rendered from ``docs``."""
    def sub(m: re.Match) -> str:
        key = m.group(2)
        if key not in TABLES:
            raise ConfigError(f"README: unknown figure block {key!r}; known: {', '.join(TABLES)}")
        return f"{m.group(1)}{render_table(key, docs)}\n{m.group(4)}"

    return BLOCK.sub(sub, text)
