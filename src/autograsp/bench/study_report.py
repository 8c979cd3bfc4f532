"""``autograsp report STUDY.sqlite --out DIR``: a static HTML page of a protocol study (seed
003's figures): the pass rate, OS and OE by series, by category and by method/strategy
with 95 % confidence intervals (Fig. 17), OS and OE by pass and fail (Figs. 18-19), the
failure reasons, a per-object table, and the pre/post masks of the trials that moved
their object most (lowest OS; red: before, green: after, yellow: both).

The page and its figures (PNG, matplotlib) are written to a temporary folder beside DIR
and moved into place at the end: an interrupted report leaves nothing half-written.
"""

from __future__ import annotations

import html
import shutil
import tempfile
from collections import Counter
from pathlib import Path

import numpy as np

from autograsp.bench.store import open_existing

WORST = 8  # thumbnails of this many trials


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """The Wilson score interval of a rate k/n."""
    if n == 0:
        return 0.0, 0.0
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return float(c - h), float(c + h)


def mean_ci(xs) -> tuple[float, float, int]:
    """Mean and 95 % half-width (normal approximation) of the values that are not None."""
    v = np.array([x for x in xs if x is not None], dtype=float)
    if len(v) == 0:
        return float("nan"), 0.0, 0
    return float(v.mean()), float(1.96 * v.std(ddof=1) / np.sqrt(len(v))) if len(v) > 1 else 0.0, len(v)


def _groups(rows: list[dict], key: str) -> dict[str, list[dict]]:
    out: dict[str, list[dict]] = {}
    for r in rows:
        out.setdefault(str(r.get(key) or "-"), []).append(r)
    return dict(sorted(out.items()))


def _bar(ax, labels, values, errs, title, ylim=(0, 1.05)):
    x = np.arange(len(labels))
    ax.bar(x, values, yerr=errs, capsize=4, color="#4c78a8")
    ax.set_xticks(x, labels, rotation=30, ha="right")
    ax.set_ylim(*ylim)
    ax.set_title(title)
    ax.grid(axis="y", alpha=0.3)


def _figures(rows: list[dict], out: Path) -> list[tuple[str, str]]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figs = []
    for key, name in (("series", "series"), ("category", "category"), ("method", "method"), ("strategy", "strategy")):
        g = _groups(rows, key)
        if len(g) <= 1 and key != "series":
            continue  # one method, one strategy: the series figure says it all
        if len(g) <= 1:
            g = {"all": rows}
        labels = list(g)
        fig, axes = plt.subplots(1, 3, figsize=(12, 3.6))
        rates = [sum(r["pass"] for r in v) / len(v) for v in g.values()]
        cis = [wilson(sum(r["pass"] for r in v), len(v)) for v in g.values()]
        _bar(axes[0], labels, rates, np.clip([[r - lo for r, (lo, _) in zip(rates, cis)],
                                              [hi - r for r, (_, hi) in zip(rates, cis)]], 0.0, None), "pass rate")
        for ax, score in zip(axes[1:], ("os", "oe")):
            m = [mean_ci(r[score] for r in v) for v in g.values()]
            _bar(ax, labels, [a for a, _, _ in m], [b for _, b, _ in m], f"{score.upper()} mean")
        fig.suptitle(f"by {name} (95 % confidence intervals)")
        fig.tight_layout()
        file = f"by_{name}.png"
        fig.savefig(out / file, dpi=90)
        plt.close(fig)
        figs.append((file, f"Pass rate, OS and OE by {name}"))
    fig, axes = plt.subplots(1, 2, figsize=(8, 3.6))
    split = {"pass": [r for r in rows if r["pass"]], "fail": [r for r in rows if not r["pass"]]}
    for ax, score in zip(axes, ("os", "oe")):
        m = [mean_ci(r[score] for r in v) for v in split.values()]
        _bar(ax, list(split), [a for a, _, _ in m], [b for _, b, _ in m], f"{score.upper()} by label")
    fig.tight_layout()
    fig.savefig(out / "by_label.png", dpi=90)
    plt.close(fig)
    figs.append(("by_label.png", "OS and OE by pass/fail (seed 003 Figs. 18-19)"))
    return figs


def _thumb(study, case: int, out: Path) -> str | None:
    got = study.masks(case)
    if got is None:
        return None
    import imageio.v3 as iio

    _, pre, post = got
    img = np.zeros(pre.shape + (3,), np.uint8)
    img[..., 0] = pre * 230
    img[..., 1] = post * 200
    file = f"trial_{case}.png"
    iio.imwrite(out / file, img)
    return file


def _table(header: list[str], body: list[list]) -> str:
    th = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    tr = "".join("<tr>" + "".join(f"<td>{c}</td>" for c in row) + "</tr>" for row in body)
    return f"<table><thead><tr>{th}</tr></thead><tbody>{tr}</tbody></table>"


def _f(x, digits: int = 3) -> str:
    return "-" if x is None or (isinstance(x, float) and not np.isfinite(x)) else f"{x:.{digits}f}"


def write_report(db: str | Path, out: str | Path) -> Path:
    """Render the study ``db`` into ``out``/index.html; returns the page's path."""
    study = open_existing(db)
    try:
        rows = sorted(study.done().values(), key=lambda r: r["case"])
        meta = study.meta()
        out = Path(out)
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
        try:
            body = _page(study, rows, meta, tmp, Path(db).name)
            (tmp / "index.html").write_text(body)
            if out.exists():
                shutil.rmtree(out)
            tmp.rename(out)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
    finally:
        study.close()
    return out / "index.html"


def _page(study, rows: list[dict], meta: dict, out: Path, name: str) -> str:
    n = len(rows)
    passed = sum(r["pass"] for r in rows)
    lo, hi = wilson(passed, n)
    os_m, os_h, _ = mean_ci(r["os"] for r in rows)
    oe_m, oe_h, n_oe = mean_ci(r["oe"] for r in rows)
    parts = [f"<h1>Grasp study {html.escape(name)}</h1>",
             "<p>" + ", ".join(f"{html.escape(str(k))}: <b>{html.escape(str(v))}</b>" for k, v in sorted(meta.items()))
             + "</p>"]
    if n == 0:
        parts.append("<p>No trials yet.</p>")
        return _wrap("".join(parts))
    parts.append(f"<p>{n} trials: pass rate <b>{passed / n:.3f}</b> (95 % CI {lo:.3f}-{hi:.3f}), OS <b>{os_m:.3f}</b> "
                 f"&plusmn; {os_h:.3f}, OE <b>{_f(oe_m)}</b> &plusmn; {oe_h:.3f} ({n - n_oe} trials without a major "
                 "axis).</p>")
    for file, caption in _figures(rows, out):
        parts.append(f'<figure><img src="{file}" alt="{html.escape(caption)}"><figcaption>{html.escape(caption)}'
                     "</figcaption></figure>")
    reasons = Counter((r["reason"] or "").split(":")[0] for r in rows if not r["pass"])
    parts.append("<h2>Failure reasons</h2>" + (_table(["reason", "trials"], [[html.escape(k), v] for k, v in
                                                                            reasons.most_common()]) if reasons else
                                               "<p>None.</p>"))
    per = _groups(rows, "object")
    parts.append("<h2>Per object</h2>" + _table(
        ["object", "series", "category", "trials", "pass rate", "OS", "OE"],
        [[html.escape(k), html.escape(str(v[0].get("series") or "-")), html.escape(str(v[0].get("category") or "-")),
          len(v), _f(sum(r["pass"] for r in v) / len(v)), _f(mean_ci(r["os"] for r in v)[0]),
          _f(mean_ci(r["oe"] for r in v)[0])] for k, v in per.items()]))
    worst = sorted((r for r in rows if r["os"] is not None), key=lambda r: r["os"])[:WORST]
    cells = []
    for r in worst:
        thumb = _thumb(study, r["case"], out)
        img = f'<img class="thumb" src="{thumb}" alt="masks of trial {r["case"]}">' if thumb else "(no masks)"
        cells.append([r["case"], html.escape(r["object"]), "pass" if r["pass"] else "fail", _f(r["os"]), _f(r["oe"]),
                      html.escape(r["reason"] or ""), img])
    parts.append("<h2>The trials that moved their object most</h2><p>Masks before (red) and after (green) the "
                 "grasp; yellow where both cover.</p>"
                 + _table(["trial", "object", "label", "OS", "OE", "reason", "masks"], cells))
    return _wrap("".join(parts))


def _wrap(body: str) -> str:
    return ("<!doctype html><html><head><meta charset='utf-8'><title>autograsp grasp study</title><style>"
            "body{font-family:sans-serif;max-width:1200px;margin:2em auto;color:#222}"
            "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #ccc;padding:3px 8px;text-align:left}"
            "figure{margin:1em 0}img{max-width:100%}.thumb{max-width:160px;image-rendering:pixelated}"
            f"</style></head><body>{body}</body></html>")
