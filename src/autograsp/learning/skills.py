"""Training and evaluating the skill network (``perception.skill_net``) on scenes the
auto-labeller generated (``learning.skill_data``): ``autograsp train skills`` and the
offline half of ``autograsp bench skill-models``.

Losses per height map: foreground and boundary (binary cross-entropy over every cell,
every object: the instance map is ground truth for all of them), the skill (cross-entropy
over the attempted object's cells, where its attempt got a label; a rarer skill's samples
drawn more often, by the inverse square root of its frequency. The skill an unlabelled
attempt failed with is kept in the data (``skill_data.failed``), not learned from: as -log(1 - p) it pushed coins and
cylinders, whose picks fail now and then, to a slide to the edge) and the location (binary cross-entropy against a
Gaussian of ``LOCATION_SIGMA`` round where the hand first touched it). Augmentation: the
map mirrored across the world's x axis, height noise of the sensor's order, colour gain.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import torch
from scipy import ndimage

from autograsp.perception.heightmap import Grid
from autograsp.perception.skill_net import ARCH, SkillModel, SkillUNet, to_input

LOCATION_SIGMA = 0.015  # [m]
CROP = 80  # [cells] training squares (48 cm at 6 mm: the walls and edges round an object in view)
IGNORE = -100


@dataclass
class Samples:
    """Stacked training arrays: inputs (N, C, H, W), instance maps (N, H, W), the labelled
    object of each (1 + index; 0 none), its skill label (-1 none), where it was touched
    (N, 2; NaN none), and the scene seed each came from."""

    x: np.ndarray
    instances: np.ndarray
    target: np.ndarray
    label: np.ndarray
    touch: np.ndarray
    scene: np.ndarray
    chosen: np.ndarray  # the rule-based selector's skill for each attempt (-1: none ran)
    grid: Grid
    skills: tuple[str, ...]


def stack(scenes: list[dict]) -> Samples:
    """One sample per attempt of the scenes ``learning.skill_data.load`` read."""
    xs, inst, tgt, lab, touch, seeds, chosen = [], [], [], [], [], [], []
    grid, skills = None, None
    for sc in scenes:
        meta = sc["meta"]
        g = meta["grid"]
        grid = grid or Grid(tuple(g["lo"]), g["res"], tuple(g["shape"]))
        skills = skills or tuple(meta["skills"])
        for s in meta["samples"]:
            xs.append(to_input(sc["maps"][s["capture"]]))
            inst.append(sc["instances"][s["capture"]])
            tgt.append(s["target"])
            lab.append(s["label"])
            touch.append(s["touch"][:2] if s["touch"] else [np.nan, np.nan])
            seeds.append(meta["scene_seed"])
            chosen.append(meta["skills"].index(s["skill"]) if s["skill"] else -1)
    if grid is None or skills is None:
        raise ValueError("no labelled scenes")
    return Samples(np.stack(xs), np.stack(inst), np.array(tgt), np.array(lab), np.array(touch, dtype=float),
                   np.array(seeds), np.array(chosen), grid, skills)


def boundaries(instances: np.ndarray) -> np.ndarray:
    """Cells of an object with a cell of another object (or of the background) beside
    them, in an (H, W) instance map."""
    grow = ndimage.grey_dilation(instances, size=3)
    shrink = ndimage.grey_erosion(instances, size=3)
    return (instances > 0) & ((grow != instances) | (shrink != instances))


def targets(s: Samples, k: int) -> dict[str, np.ndarray]:
    """Sample ``k``'s per-cell targets."""
    inst = s.instances[k]
    skill = np.full(inst.shape, IGNORE, dtype=np.int64)
    if s.label[k] >= 0:
        skill[inst == s.target[k]] = s.label[k]
    loc = np.zeros(inst.shape, dtype=np.float32)
    has_loc = bool(s.label[k] >= 0 and np.all(np.isfinite(s.touch[k])))
    if has_loc:
        c = s.grid.centres()
        loc = np.exp(-np.sum((c - s.touch[k]) ** 2, axis=-1) / (2 * LOCATION_SIGMA**2)).astype(np.float32)
    return {"fg": (inst > 0).astype(np.float32), "boundary": boundaries(inst).astype(np.float32),
            "skill": skill, "location": loc, "has_location": np.float32(has_loc)}


def _batch(s: Samples, idx: np.ndarray, rng: np.random.Generator | None, crop: int | None = None
           ) -> tuple[torch.Tensor, dict]:
    xs, ts = [], []
    H, W = s.x.shape[-2:]
    for k in idx:
        x, t = s.x[k], targets(s, int(k))
        if crop is not None and crop < min(H, W):  # round the labelled object, shifted at random
            cells = np.argwhere(s.instances[k] == s.target[k]) if s.target[k] else np.zeros((0, 2))
            c = cells.mean(axis=0) if len(cells) else np.array([H / 2, W / 2])
            c = c + (rng.uniform(-crop / 4, crop / 4, 2) if rng is not None else 0.0)
            i0 = int(np.clip(round(c[0] - crop / 2), 0, H - crop))
            j0 = int(np.clip(round(c[1] - crop / 2), 0, W - crop))
            x = x[:, i0:i0 + crop, j0:j0 + crop]
            t = {n: (v[i0:i0 + crop, j0:j0 + crop] if np.ndim(v) == 2 else v) for n, v in t.items()}
        x = x.copy()
        if rng is not None:
            if rng.random() < 0.5:  # mirrored across the world's x axis (columns run along y)
                x, t = x[:, :, ::-1].copy(), {n: (v[:, ::-1].copy() if np.ndim(v) == 2 else v) for n, v in t.items()}
            x[0] += (rng.standard_normal(x[0].shape) * 0.002 / 0.1).astype(np.float32) * x[4]
            x[1:4] = (x[1:4] + 0.5) * rng.uniform(0.85, 1.15) - 0.5
        xs.append(x)
        ts.append({n: (np.ascontiguousarray(v) if np.ndim(v) == 2 else v) for n, v in t.items()})
    out = {n: torch.from_numpy(np.stack([t[n] for t in ts])) for n in ts[0]}
    return torch.from_numpy(np.stack(xs)), out


def loss(y: torch.Tensor, t: dict, n: int) -> torch.Tensor:
    """The training loss of outputs ``y`` (``n`` skills) against targets ``t``."""
    bce = torch.nn.functional.binary_cross_entropy_with_logits
    fg = bce(y[:, 0], t["fg"], pos_weight=torch.tensor(4.0))
    bd = bce(y[:, 1], t["boundary"], pos_weight=torch.tensor(4.0))
    sk_t = t["skill"]
    sk = torch.nn.functional.cross_entropy(y[:, 2:2 + n], sk_t, ignore_index=IGNORE) \
        if (sk_t != IGNORE).any() else y.sum() * 0.0
    has = t["has_location"] > 0
    lc = bce(y[has, -1], t["location"][has]) if has.any() else y.sum() * 0.0
    return fg + bd + sk + lc


def train(s: Samples, epochs: int = 20, batch: int = 16, width: int = 16, lr: float = 2e-3, seed: int = 0,
          crop: int = CROP, progress: bool = True, log=print) -> tuple[dict, dict]:
    """Train on ``s`` (``crop``-cell squares round each labelled object; an epoch draws
    as many samples as there are, the labelled ones of a rarer skill more often: by the
    inverse square root of its frequency); returns the weights
    blob (``SkillModel`` reads it) and a history."""
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    net = SkillUNet(len(s.skills), width)
    counts = np.bincount(s.label[s.label >= 0], minlength=len(s.skills)).astype(float)
    w = 1.0 / np.sqrt(np.maximum(counts, 1.0))
    draw = np.where(s.label >= 0, w[np.clip(s.label, 0, None)], w.min())
    draw = draw / draw.sum()
    opt = torch.optim.Adam(net.parameters(), lr=lr)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, T_max=epochs)
    history = []
    t0 = time.perf_counter()
    for ep in range(epochs):
        net.train()
        perm = rng.choice(len(s.x), size=len(s.x), p=draw)
        total = 0.0
        for b in range(0, len(perm), batch):
            x, t = _batch(s, perm[b:b + batch], rng, crop)
            opt.zero_grad()
            lo = loss(net(x), t, len(s.skills))
            lo.backward()
            opt.step()
            total += lo.item() * len(x)
        sched.step()
        history.append(total / len(perm))
        if progress:
            log(f"epoch {ep + 1}/{epochs}: loss {history[-1]:.4f} ({time.perf_counter() - t0:.0f} s)")
    blob = {"arch": ARCH, "skills": list(s.skills), "width": width, "res": s.grid.res,
            "state": {k: v.detach().clone() for k, v in net.state_dict().items()},
            "meta": {"samples": len(s.x), "labelled": int((s.label >= 0).sum()), "label_counts": counts.tolist(),
                     "epochs": epochs, "seed": seed, "crop": crop, "scene_seeds": [int(s.scene.min()), int(s.scene.max())],
                     "train_s": round(time.perf_counter() - t0, 1)}}
    return blob, {"loss": history}


def average_precision(pred: np.ndarray, scores: list[float], truth: np.ndarray, iou: float) -> tuple[list, int]:
    """Matches of one image's predicted instances (label map ``pred``, ``scores``) to the
    true ones (``truth``) at ``iou``: (score, matched) per prediction, and the number of
    true instances."""
    true_ids = [i for i in np.unique(truth) if i > 0]
    taken: set[int] = set()
    out = []
    for k in np.argsort(-np.asarray(scores)):
        m = pred == k + 1
        best, best_iou = None, iou
        for t in true_ids:
            if t in taken:
                continue
            tm = truth == t
            inter = np.logical_and(m, tm).sum()
            if not inter:
                continue
            v = inter / np.logical_or(m, tm).sum()
            if v >= best_iou:
                best, best_iou = t, v
        if best is not None:
            taken.add(best)
        out.append((scores[k], best is not None))
    return out, len(true_ids)


def _ap(matches: list, n_true: int) -> float:
    """Area under the precision-recall curve (COCO's 101-point interpolation)."""
    if not n_true:
        return float("nan")
    m = sorted(matches, key=lambda t: -t[0])
    tp = np.cumsum([x[1] for x in m])
    fp = np.cumsum([not x[1] for x in m])
    rec = tp / n_true if len(m) else np.zeros(0)
    prec = tp / np.maximum(tp + fp, 1) if len(m) else np.zeros(0)
    ap = 0.0
    for r in np.linspace(0, 1, 101):
        p = prec[rec >= r]
        ap += float(p.max()) if len(p) else 0.0
    return ap / 101


def evaluate(model: SkillModel, s: Samples) -> dict:
    """The offline metrics of ``model`` on held-out samples ``s`` (see
    ``bench.skill_models``)."""
    torch.set_num_threads(1)
    correct, rules_correct, n = 0, 0, 0
    confusion = np.zeros((len(s.skills), len(s.skills)), dtype=int)
    rules = np.zeros_like(confusion)
    rules_seen = np.zeros(len(s.skills), dtype=int)
    mae, loc_err, ms = [], [], []
    thresholds = np.linspace(0.5, 0.95, 10)
    matches: dict[float, list] = {float(t): [] for t in thresholds}
    n_true = 0
    seen_maps: set[tuple] = set()
    for k in range(len(s.x)):
        t0 = time.perf_counter()
        p = model.predict_input(s.grid, s.x[k])
        ms.append(1000 * (time.perf_counter() - t0))
        key = (int(s.scene[k]), s.x[k].tobytes().__hash__())
        if key not in seen_maps:  # each map's instances once
            seen_maps.add(key)
            pred, scores = p.instances()
            for th in thresholds:
                mt, nt = average_precision(pred, scores, s.instances[k], float(th))
                matches[float(th)] += mt
            n_true += nt
        if s.label[k] < 0:
            continue
        verdict = p.for_mask(s.instances[k] == s.target[k])
        if verdict is None:
            continue
        n += 1
        guess = s.skills.index(verdict.skill)
        confusion[s.label[k], guess] += 1
        correct += int(guess == s.label[k])
        rules_correct += int(s.chosen[k] == s.label[k])
        rules_seen[s.label[k]] += 1  # (a column per chosen skill; none chosen is a miss too)
        if s.chosen[k] >= 0:
            rules[s.label[k], s.chosen[k]] += 1
        t = targets(s, k)
        if t["has_location"]:
            mae.append(float(np.abs(p.location - t["location"]).mean()))
            if verdict.location is not None:
                loc_err.append(float(np.linalg.norm(verdict.location - s.touch[k])))
    ap = [_ap(matches[float(t)], n_true) for t in thresholds]
    def balanced(c: np.ndarray, rows: np.ndarray | None = None) -> float | None:
        rows = c.sum(axis=1) if rows is None else rows
        return float(np.mean(np.diag(c)[rows > 0] / rows[rows > 0])) if rows.any() else None

    return {"skill_accuracy": correct / max(n, 1), "skill_accuracy_balanced": balanced(confusion),
            "labelled_objects": n,
            "confusion": {f"{s.skills[i]} as {s.skills[j]}": int(confusion[i, j]) for i in range(len(s.skills))
                          for j in range(len(s.skills)) if confusion[i, j]},
            "mask_map": float(np.mean(ap)) * 100, "mask_ap50": ap[0] * 100, "mask_ap75": ap[5] * 100,
            "location_mae": float(np.mean(mae)) if mae else None,
            "location_error_cm": float(np.median(loc_err)) * 100 if loc_err else None,
            "inference_ms": float(np.median(ms)), "images": len(seen_maps),
            "rules_skill_accuracy": rules_correct / max(n, 1), "rules_skill_accuracy_balanced": balanced(rules, rules_seen)}
