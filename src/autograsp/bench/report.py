"""Writing benchmark results: ``NAME.json`` (the contract) and ``NAME.jsonl`` (per case)."""

from __future__ import annotations

import json
import os
import platform
import subprocess
from pathlib import Path
from typing import Any

import mujoco

from autograsp import __version__


def git_commit() -> str:
    try:
        out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, timeout=5,
                             cwd=Path(__file__).parent)
        return out.stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def machine() -> dict[str, Any]:
    return {"cpus": os.cpu_count(), "python": platform.python_version(), "mujoco": mujoco.__version__,
            "platform": platform.platform()}


def write_result(out_dir: str | Path, name: str, *, seed: int, n: int, wall_s: float, config: dict,
                 metrics: dict, rows: list[dict] | None = None, benchmark: str | None = None) -> Path:
    """Write ``out_dir/name.json`` (and ``name.jsonl`` if ``rows``) atomically; ``benchmark``
    names the protocol where the file is a variant (``pick-parallel``)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    doc = {
        "benchmark": benchmark or name, "autograsp_version": __version__, "git_commit": git_commit(), "seed": seed, "n": n,
        "wall_s": round(wall_s, 3), "machine": machine(), "config": config, "metrics": metrics,
    }
    path = out / f"{name}.json"
    tmp = out / f".{name}.json.part"
    tmp.write_text(json.dumps(doc, indent=2) + "\n")
    if rows is not None:
        tmp_rows = out / f".{name}.jsonl.part"
        tmp_rows.write_text("".join(json.dumps(r) + "\n" for r in rows))
        tmp_rows.replace(out / f"{name}.jsonl")
    tmp.replace(path)
    return path


def print_table(name: str, metrics: dict, goals: dict[str, str] | None = None) -> None:
    goals = goals or {}
    print(f"{name}:")
    width = max(len(k) for k in metrics)
    for k, v in metrics.items():
        val = f"{v:.4g}" if isinstance(v, float) else str(v)
        goal = f"   (goal {goals[k]})" if k in goals else ""
        print(f"  {k:<{width}}  {val}{goal}")
