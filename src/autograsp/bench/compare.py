"""``autograsp bench compare OLD_DIR NEW_DIR``: the metrics that got worse beyond their noise.

Each ``*.json`` result in both folders (matched by file name) is compared metric by
metric; nested mappings (``per_object_success``) are compared entry by entry. Which way
is better comes from the benchmark's goal where it has one (``>= 0.99``), else from the
metric's name (``*_rate``, ``*success*``, ``*recall*``: higher; ``*_ms``, ``*_s``,
``*error*``, ``false_*``: lower); metrics whose direction says nothing (counts, reasons)
are not judged.

The noise band of a fraction measured on ``n`` cases is two binomial standard errors of
the difference (both runs' ``n``), at least one case in ``n``; of a time, 30 % of the old
value (wall times on a shared 2-core VM move by 20-30 %); of anything else, 10 %.
"""

from __future__ import annotations

import json
import math
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

from autograsp.errors import ConfigError

# Name parts (split at "_") that say which way is better.
HIGHER = {"success", "recall", "accuracy", "agreement", "determinism", "cleared", "compliance", "reachable", "free",
          "stopped", "gain"}
LOWER = {"ms", "s", "error", "drift", "sag", "attempts", "jerk", "collisions", "fragments", "moves", "rms", "vs"}
TIME = {"ms", "s"}


@dataclass(frozen=True)
class Change:
    """One metric of one result file, old against new."""

    file: str
    metric: str
    old: float
    new: float
    band: float
    better: str  # "higher" | "lower"

    @property
    def worse(self) -> bool:
        delta = self.new - self.old if self.better == "higher" else self.old - self.new
        return delta < -self.band

    def line(self) -> str:
        return (f"{self.file}: {self.metric} {self.old:.4g} -> {self.new:.4g} "
                f"({self.better} is better; noise band {self.band:.3g})")


def _parts(metric: str) -> list[str]:
    return metric.split(".")[0].lower().split("_")


def _throughput(parts: list[str]) -> bool:
    """``steps_per_s``, ``queries_per_ms``: work per unit time."""
    return any(a == "per" and b in TIME for a, b in zip(parts, parts[1:]))


def direction(metric: str, goal: str | None = None) -> str | None:
    """"higher", "lower" or None (not judged) for a metric name and its goal string."""
    if goal and goal.strip()[:1] in "<>":
        return "higher" if goal.strip().startswith(">") else "lower"
    parts = _parts(metric)
    if parts[0] == "false":
        return "lower"
    if _throughput(parts) or HIGHER & set(parts):
        return "higher"
    if LOWER & set(parts):
        return "lower"
    return None


def noise_band(metric: str, old: float, new: float, n_old: int, n_new: int) -> float:
    """How far a metric may move between two runs before it counts as a change."""
    parts = _parts(metric)
    fraction = 0.0 <= old <= 1.0 and 0.0 <= new <= 1.0 and not TIME & set(parts) and not _throughput(parts) \
        and (HIGHER & set(parts) or parts[0] == "false" or "rate" in parts)
    if fraction:
        p = (old + new) / 2
        se = math.sqrt(p * (1 - p) * (1 / max(n_old, 1) + 1 / max(n_new, 1)))
        return max(2 * se, 1.0 / max(min(n_old, n_new), 1))
    rel = 0.3 if TIME & set(parts) or _throughput(parts) else 0.1
    return rel * abs(old) + 1e-12


def _flatten(metrics: dict, prefix: str = "") -> dict[str, float]:
    out: dict[str, float] = {}
    for k, v in metrics.items():
        key = f"{prefix}{k}"
        if isinstance(v, bool):
            out[key] = float(v)
        elif isinstance(v, int | float) and math.isfinite(v):
            out[key] = float(v)
        elif isinstance(v, dict) and not k.endswith("reasons"):
            out.update(_flatten(v, prefix=f"{key}."))
    return out


def _load(path: Path) -> dict:
    try:
        doc = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as err:
        raise ConfigError(f"{path}: not a readable benchmark result ({err})") from None
    if not isinstance(doc, dict) or "metrics" not in doc:
        raise ConfigError(f"{path}: not a benchmark result (no 'metrics' key)")
    return doc


def _goals(benchmark: str) -> dict[str, str]:
    import importlib

    try:
        return dict(getattr(importlib.import_module(f"autograsp.bench.{benchmark}"), "GOALS", {}))
    except ImportError:
        return {}


def compare_docs(name: str, old: dict, new: dict) -> list[Change]:
    """Every judged metric present in both result documents."""
    goals = _goals(str(new.get("benchmark", "")))
    a, b = _flatten(old["metrics"]), _flatten(new["metrics"])
    # An entry of a mapping (per object, per category) is measured on its share of the cases.
    shares = Counter(k.rsplit(".", 1)[0] for k in b if "." in k)
    out = []
    for k in sorted(set(a) & set(b)):
        better = direction(k, goals.get(k))
        if better is None:
            continue
        share = shares[k.rsplit(".", 1)[0]] if "." in k else 1
        band = noise_band(k, a[k], b[k], int(old.get("n", 1)) // share, int(new.get("n", 1)) // share)
        out.append(Change(name, k, a[k], b[k], band, better))
    return out


def compare_dirs(old_dir: str | Path, new_dir: str | Path) -> tuple[list[Change], list[str]]:
    """The changes of every result file in both folders, and notes on files in only one."""
    old_dir, new_dir = Path(old_dir), Path(new_dir)
    for d in (old_dir, new_dir):
        if not d.is_dir():
            raise ConfigError(f"bench compare: {str(d)!r} is not a folder of benchmark results")
    old = {p.name: p for p in old_dir.glob("*.json")}
    new = {p.name: p for p in new_dir.glob("*.json")}
    if not old or not new:
        empty = old_dir if not old else new_dir
        raise ConfigError(f"bench compare: {str(empty)!r} holds no NAME.json results")
    changes: list[Change] = []
    notes = []
    for name in sorted(set(old) | set(new)):
        if name not in new or name not in old:
            notes.append(f"{name}: only in {new_dir if name in new else old_dir}")
            continue
        o, n = _load(old[name]), _load(new[name])
        if o.get("seed") != n.get("seed") or o.get("config", {}).get("sensors") != n.get("config", {}).get("sensors"):
            notes.append(f"{name}: seed or sensors differ ({o.get('seed')}/{o.get('config', {}).get('sensors')} vs "
                         f"{n.get('seed')}/{n.get('config', {}).get('sensors')}); compared anyway")
        changes += compare_docs(name, o, n)
    return changes, notes
