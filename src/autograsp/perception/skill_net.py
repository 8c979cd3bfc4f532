"""Learned skill detection and skill location (seed 004 ch. 6) as one network over the
top-down height map (``perception.heightmap``: height and colour in one image, the one
model on both that seed 004's future work asks for).

A small U-Net predicts per cell: an object's foreground, instance boundaries (touching
objects are split along them: the instance masks), the skill that works on the object the
cell shows (``skills`` of the weights, ``behaviors.skill_select.SKILLS``) and where to apply
it (a heat map peaking where the hand first touched the object when the skill worked).
Per perceived object, ``Prediction.for_object`` pools the cells under its points: the
skill with the highest mean probability and that probability (the confidence), and the
location's peak.

The weights ship in ``perception/weights/skill_net.pt``; ``autograsp train skills``
reproduces them from scenes the auto-labeller generates (``learning.skill_data``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from scipy import ndimage
from torch import nn

from autograsp.errors import ConfigError
from autograsp.perception.heightmap import CHANNELS, Grid, HeightMap, height_map

WEIGHTS = Path(__file__).parent / "weights" / "skill_net.pt"
ARCH = "skill_unet/1"
TRAIN_COMMAND = "autograsp train skills"
HEIGHT_SCALE = 0.1  # [m] the height channel is divided by this


def _block(a: int, b: int) -> nn.Sequential:
    return nn.Sequential(nn.Conv2d(a, b, 3, padding=1, bias=False), nn.BatchNorm2d(b), nn.ReLU(inplace=True),
                         nn.Conv2d(b, b, 3, padding=1, bias=False), nn.BatchNorm2d(b), nn.ReLU(inplace=True))


class SkillUNet(nn.Module):
    """Three halvings down, three up with skips; out: foreground, boundary, ``n_skills``
    skill logits, location (logits, per cell)."""

    def __init__(self, n_skills: int, width: int = 16, in_ch: int = len(CHANNELS)) -> None:
        super().__init__()
        w = [width, 2 * width, 4 * width, 6 * width]
        self.n_skills = n_skills
        self.down = nn.ModuleList([_block(in_ch, w[0]), _block(w[0], w[1]), _block(w[1], w[2]), _block(w[2], w[3])])
        self.up = nn.ModuleList([_block(w[3] + w[2], w[2]), _block(w[2] + w[1], w[1]), _block(w[1] + w[0], w[0])])
        self.head = nn.Conv2d(w[0], 3 + n_skills, 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        skips = []
        for k, blk in enumerate(self.down):
            x = blk(x if k == 0 else nn.functional.max_pool2d(x, 2))
            skips.append(x)
        for blk, s in zip(self.up, reversed(skips[:-1])):
            x = blk(torch.cat([nn.functional.interpolate(x, size=s.shape[-2:], mode="nearest"), s], dim=1))
        return self.head(x)


def to_input(image: np.ndarray) -> np.ndarray:
    """(H, W, C) height map image -> (C, H, W) network input."""
    x = np.asarray(image, dtype=np.float32).transpose(2, 0, 1).copy()
    x[0] /= HEIGHT_SCALE
    x[1:4] -= 0.5
    return x


@dataclass(frozen=True)
class ObjectSkill:
    """The network's verdict on one object: the skills in order of probability (with
    their probabilities), and where to apply the first (world xy [m]) or None."""

    skills: tuple[str, ...]
    probs: tuple[float, ...]
    location: np.ndarray | None

    @property
    def skill(self) -> str:
        return self.skills[0]

    @property
    def confidence(self) -> float:
        return self.probs[0]


@dataclass(frozen=True)
class Prediction:
    """The network's maps over one height map: ``foreground``, ``boundary``,
    ``location`` (H, W) in 0-1, ``skill`` (S, H, W) probabilities."""

    grid: Grid
    skills: tuple[str, ...]
    foreground: np.ndarray
    boundary: np.ndarray
    skill: np.ndarray
    location: np.ndarray

    def cells_of(self, points: np.ndarray) -> np.ndarray:
        """A boolean (H, W) mask of the cells ``points`` (N, 3) [m] fall in."""
        mask = np.zeros(self.grid.shape, dtype=bool)
        cells, inside = self.grid.cells(np.asarray(points, dtype=float))
        mask.ravel()[cells[inside]] = True
        return mask

    def for_mask(self, mask: np.ndarray) -> ObjectSkill | None:
        """The verdict pooled over the cells of ``mask``; None if it is empty."""
        if not mask.any():
            return None
        w = self.foreground[mask] + 1e-3
        p = (self.skill[:, mask] * w).sum(axis=1) / w.sum()
        order = np.argsort(-p)
        near = ndimage.binary_dilation(mask, iterations=3)
        loc = np.where(near, self.location, -1.0)
        k = int(np.argmax(loc))
        location = self.grid.centres().reshape(-1, 2)[k] if loc.ravel()[k] > 0.01 else None
        return ObjectSkill(tuple(self.skills[i] for i in order), tuple(float(p[i]) for i in order), location)

    def for_object(self, obj) -> ObjectSkill | None:
        """The verdict on a perceived object (``ObjectEstimate``), from the cells under its
        points (its centre where it has none)."""
        pts = np.asarray(obj.points, dtype=float)
        return self.for_mask(self.cells_of(pts if len(pts) else obj.pose.pos[None]))

    def instances(self, min_cells: int = 4) -> tuple[np.ndarray, list[float]]:
        """The instance masks: an (H, W) label map (0 background, 1..n) and each one's
        score (its mean foreground probability). Cores are the foreground cells off the
        boundaries; each foreground cell then joins its nearest core."""
        fg = self.foreground > 0.5
        cores, n = ndimage.label(fg & (self.boundary < 0.5))
        sizes = ndimage.sum(np.ones_like(cores), cores, index=np.arange(1, n + 1)) if n else np.zeros(0)
        keep = np.flatnonzero(sizes >= min_cells) + 1
        cores = np.where(np.isin(cores, keep), cores, 0)
        if not keep.size:
            return np.zeros(self.grid.shape, dtype=np.int32), []
        _, (ii, jj) = ndimage.distance_transform_edt(cores == 0, return_indices=True)
        labels = np.where(fg, cores[ii, jj], 0)
        out = np.zeros_like(labels, dtype=np.int32)
        scores = []
        for new, old in enumerate(keep, start=1):
            m = labels == old
            out[m] = new
            scores.append(float(self.foreground[m].mean()))
        return out, scores


class SkillModel:
    """The shipped (or a given) network, ready to run on views."""

    def __init__(self, path: str | Path | None = None, threads: int | None = None) -> None:
        self.path = Path(path) if path is not None else WEIGHTS
        if not self.path.exists():
            raise ConfigError(f"skill model: no weights at {self.path}; make them with `{TRAIN_COMMAND}`")
        try:
            blob = torch.load(self.path, map_location="cpu", weights_only=True)
        except Exception as err:  # noqa: BLE001 - an unreadable file is named, whatever torch raised
            raise ConfigError(f"skill model: {self.path} is not a weights file ({type(err).__name__}); make it "
                              f"with `{TRAIN_COMMAND}`") from None
        if not isinstance(blob, dict) or blob.get("arch") != ARCH:
            got = blob.get("arch") if isinstance(blob, dict) else type(blob).__name__
            raise ConfigError(f"skill model: {self.path} holds {got!r}, not {ARCH!r}; make it with `{TRAIN_COMMAND}`")
        self.skills = tuple(blob["skills"])
        self.res = float(blob["res"])
        self.net = SkillUNet(len(self.skills), int(blob["width"]))
        try:
            self.net.load_state_dict(blob["state"])
        except RuntimeError:
            raise ConfigError(f"skill model: {self.path}'s weights do not fit {ARCH}; make them with "
                              f"`{TRAIN_COMMAND}`") from None
        self.net.eval()
        self.meta = dict(blob.get("meta", {}))
        if threads:
            torch.set_num_threads(threads)

    def grid(self, scene) -> Grid:
        """The grid the model reads over ``scene``'s table."""
        lo, hi = scene.table.xy_bounds()
        return Grid.over(lo, hi, res=self.res)

    def predict_map(self, hm: HeightMap) -> Prediction:
        return self.predict_input(hm.grid, to_input(hm.image))

    def predict_input(self, grid: Grid, x: np.ndarray) -> Prediction:
        """The maps over ``grid`` from a network input ``x`` (``to_input``)."""
        with torch.no_grad():
            y = self.net(torch.from_numpy(x)[None])[0].numpy()
        sig = 1.0 / (1.0 + np.exp(-y[[0, 1, -1]]))
        logits = y[2:-1]
        e = np.exp(logits - logits.max(axis=0, keepdims=True))
        return Prediction(grid, self.skills, sig[0], sig[1], e / e.sum(axis=0, keepdims=True), sig[2])

    def predict(self, views, scene, table_z: float) -> Prediction:
        """The maps over ``scene``'s table from ``views`` (``ParseResult.views``)."""
        return self.predict_map(height_map(views, self.grid(scene), table_z))
