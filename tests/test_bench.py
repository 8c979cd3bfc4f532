"""The benchmark record: ``bench compare`` flags what got worse, the README's figure tables
are rendered from ``benchmarks/results/``."""

import json
import subprocess
import sys
from pathlib import Path

from autograsp.bench.compare import compare_dirs, direction
from autograsp.bench.record import RECORD, TABLES, load_results, render_readme

ROOT = Path(__file__).resolve().parents[1]


def _result(d: Path, name: str, metrics: dict, n: int = 100, benchmark: str = "pick") -> None:
    d.mkdir(parents=True, exist_ok=True)
    doc = {"benchmark": benchmark, "git_commit": "abc", "seed": 0, "n": n, "wall_s": 1.0,
           "config": {"sensors": "realistic"}, "metrics": metrics}
    (d / f"{name}.json").write_text(json.dumps(doc))


BASE = {"success_rate": 0.95, "false_success_rate": 0.01, "mean_cycle_s": 5.9, "wall_s_per_trial": 1.4,
        "per_object_success": {"ball": 1.0, "box": 0.8}, "failure_reasons": {"slipped": 3}, "detector_checks": 98}


def test_compare_passes_an_unchanged_record_and_flags_a_worse_metric(tmp_path):
    _result(tmp_path / "old", "pick", BASE)
    _result(tmp_path / "same", "pick", BASE)
    changes, notes = compare_dirs(tmp_path / "old", tmp_path / "same")
    assert changes and not [c for c in changes if c.worse] and not notes
    worse = dict(BASE, success_rate=0.80, mean_cycle_s=6.0, false_success_rate=0.02)
    _result(tmp_path / "new", "pick", worse)
    flagged = {c.metric for c in compare_dirs(tmp_path / "old", tmp_path / "new")[0] if c.worse}
    # 15 points of success on 100 trials is beyond noise; 0.1 s of cycle and one more
    # false success in 100 are within it.
    assert flagged == {"success_rate"}
    better = dict(BASE, success_rate=0.99, wall_s_per_trial=0.5)
    assert not [c for c in compare_dirs(tmp_path / "old", _write(tmp_path / "better", better))[0] if c.worse]


def _write(d: Path, metrics: dict) -> Path:
    _result(d, "pick", metrics)
    return d


def test_compare_directions_come_from_goals_and_names():
    assert direction("success_rate") == "higher" and direction("false_success_rate") == "lower"
    assert direction("steps_per_s") == "higher" and direction("wall_s_per_trial") == "lower"
    assert direction("reach_queries_per_ms") == "higher" and direction("parametric_ms_per_200") == "lower"
    assert direction("objects_total") is None and direction("failure_reasons") is None
    assert direction("compliance_mm_per_20n", ">= 10") == "higher"


def test_compare_cli_exits_1_on_a_regression_and_2_on_bad_input(tmp_path):
    _result(tmp_path / "old", "pick", BASE)
    _result(tmp_path / "new", "pick", dict(BASE, success_rate=0.5))
    cmd = [sys.executable, "-m", "autograsp.cli", "bench", "compare"]
    out = subprocess.run(cmd + [str(tmp_path / "old"), str(tmp_path / "new")], capture_output=True, text=True)
    assert out.returncode == 1 and "worse: pick.json: success_rate 0.95 -> 0.5" in out.stdout
    out = subprocess.run(cmd + [str(tmp_path / "old"), str(tmp_path / "old")], capture_output=True, text=True)
    assert out.returncode == 0 and "0 of" in out.stdout
    out = subprocess.run(cmd + [str(tmp_path / "old"), str(tmp_path / "missing")], capture_output=True, text=True)
    assert out.returncode == 2 and out.stderr.count("\n") == 1 and "is not a folder" in out.stderr


def test_every_table_names_recorded_runs():
    files = {r.file for r in RECORD}
    for key, table in TABLES.items():
        assert {f for _, f in table.columns} <= files, key
    assert len(files) == len(RECORD)


def test_readme_figure_tables_match_the_recorded_results():
    text = (ROOT / "README.md").read_text()
    assert "<!-- figures: pick -->" in text
    assert render_readme(text, load_results(ROOT / "benchmarks" / "results")) == text, \
        "README figures differ from benchmarks/results/: run `autograsp bench readme`"


def test_cases_run_over_workers_come_back_in_case_order():
    from autograsp.bench.parallel import map_cases

    cases = [(f"k{i}", i) for i in range(5)]
    want = [dict.fromkeys(*c) for c in cases]
    assert map_cases(dict.fromkeys, cases, workers=2, progress=False) == want
    assert map_cases(dict.fromkeys, cases, workers=1, progress=False) == want
