"""Pre-grasp database (seed 001 §3.6): demonstrated hand poses relative to known objects.

Seed 001 stored, for each known object, a few hand poses relative to the object's frame
and the primitive sequence that executes each; at run time the object's detected pose
(model registration, ``perception.models``) places them in the world, and each is
checked for feasibility there. The database is a YAML file the user can edit (the
package ships ``grasping/pregrasps.yaml``); positions can be given in metres or as
fractions of the model's half extents, so one entry serves the object at any size.

Feasibility at the detected pose: the hand opens wide enough, the approach comes from
above the table (within ``max_tilt_deg`` of straight down, or horizontal at most), and
the tcp is above the table plane. Each rejected entry says why.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from autograsp.config import load_yaml
from autograsp.errors import ConfigError
from autograsp.grasping.parametric import Grasp, HandSpec
from autograsp.spatial import Pose

SEQUENCES = ("regular", "flat")
HANDS = ("parallel", "three_finger", "any")
_KEYS = ("name", "hand", "pos", "pos_rel", "approach", "closing", "width", "width_rel", "sequence")


@dataclass(frozen=True)
class Pregrasp:
    """One stored hand pose relative to a model (see the module's YAML format)."""

    model: str
    name: str
    hand: str
    approach: np.ndarray
    closing: np.ndarray
    sequence: str
    pos: np.ndarray | None = None
    pos_rel: np.ndarray | None = None
    width: float | None = None
    width_rel: float | None = None

    def X_OG(self, half_extents: np.ndarray) -> Pose:
        p = self.pos if self.pos is not None else self.pos_rel * np.asarray(half_extents, dtype=float)
        z = self.approach / np.linalg.norm(self.approach)
        y = self.closing / np.linalg.norm(self.closing)
        return Pose.from_pos_mat(p, np.stack([np.cross(y, z), y, z], axis=1))

    def grasp_width(self, half_extents: np.ndarray) -> float:
        if self.width is not None:
            return float(self.width)
        # The full extent along the closing direction (in the object frame, axis-aligned here).
        y = np.abs(self.closing) / np.linalg.norm(self.closing)
        return float((self.width_rel or 0.0) * 2 * (y @ np.asarray(half_extents, dtype=float)))


def _vec(entry: dict, key: str, where: str) -> np.ndarray | None:
    v = entry.get(key)
    if v is None:
        return None
    a = np.asarray(v, dtype=float) if isinstance(v, (list, tuple)) and len(v) == 3 else None
    if a is None or not np.all(np.isfinite(a)):
        raise ConfigError(f"{where}.{key}: got {v!r}; expected 3 finite numbers")
    return a


class PregraspDB:
    """Pre-grasps per model kind (``ObjectSpec.kind``, e.g. "mug")."""

    def __init__(self, entries: dict[str, list[Pregrasp]]) -> None:
        self.entries = entries

    @classmethod
    def default(cls) -> PregraspDB:
        return cls.load(Path(str(resources.files("autograsp.grasping") / "pregrasps.yaml")))

    @classmethod
    def load(cls, path: str | Path) -> PregraspDB:
        data = load_yaml(path)
        return cls.from_dict(data if data is not None else {}, str(path))

    @classmethod
    def from_dict(cls, data: dict, where: str = "pregrasps") -> PregraspDB:
        if not isinstance(data, dict):
            raise ConfigError(f"{where}: expected a mapping of model name -> list of pre-grasps")
        out: dict[str, list[Pregrasp]] = {}
        for model, items in data.items():
            if not isinstance(items, list):
                raise ConfigError(f"{where}.{model}: expected a list of pre-grasps")
            seen = set()
            for k, e in enumerate(items):
                at = f"{where}.{model}[{k}]"
                if not isinstance(e, dict):
                    raise ConfigError(f"{at}: expected a mapping with keys {', '.join(_KEYS)}")
                unknown = sorted(set(e) - set(_KEYS))
                if unknown:
                    raise ConfigError(f"{at}: unknown key {unknown[0]!r}; allowed keys are {', '.join(_KEYS)}")
                name = str(e.get("name", ""))
                if not name or name in seen:
                    raise ConfigError(f"{at}.name: got {e.get('name')!r}; expected a name unique within {model!r}")
                seen.add(name)
                hand = e.get("hand", "any")
                if hand not in HANDS:
                    raise ConfigError(f"{at}.hand: unknown hand {hand!r}; allowed: {', '.join(HANDS)}")
                seq = e.get("sequence")
                if seq not in SEQUENCES:
                    raise ConfigError(f"{at}.sequence: unknown sequence {seq!r}; allowed: {', '.join(SEQUENCES)}")
                pos, rel = _vec(e, "pos", at), _vec(e, "pos_rel", at)
                if (pos is None) == (rel is None):
                    raise ConfigError(f"{at}: give exactly one of pos [m] or pos_rel (fractions of the half extents)")
                a, c = _vec(e, "approach", at), _vec(e, "closing", at)
                if a is None or c is None or np.linalg.norm(a) < 1e-9 or np.linalg.norm(c) < 1e-9:
                    raise ConfigError(f"{at}: approach and closing are required non-zero vectors")
                if abs(a @ c) > 1e-6 * np.linalg.norm(a) * np.linalg.norm(c):
                    raise ConfigError(f"{at}: closing {c.tolist()} must be perpendicular to approach {a.tolist()}")
                w, wr = e.get("width"), e.get("width_rel")
                given = w if w is not None else wr
                if (w is None) == (wr is None) or not (isinstance(given, int | float) and given > 0):
                    raise ConfigError(f"{at}: give exactly one of width [m] or width_rel, a positive number")
                out.setdefault(str(model), []).append(
                    Pregrasp(str(model), name, hand, a, c, seq, pos, rel,
                             None if w is None else float(w), None if wr is None else float(wr)))
        return cls(out)

    def grasps(self, model: str, X_WO: Pose, half_extents: np.ndarray, hand: HandSpec,
               plane_height: float | None = None, up=(0.0, 0.0, 1.0), max_tilt_deg: float = 90.0,
               clearance: float = 0.005) -> tuple[list[Grasp], list[str]]:
        """The model's pre-grasps for ``hand`` placed at the detected pose ``X_WO``: the
        feasible ones as ``Grasp`` values (``info["sequence"]`` names the primitive
        sequence), and one line per rejected entry saying why."""
        if model not in self.entries:
            return [], [f"{model}: no pre-grasps stored (models with pre-grasps: {', '.join(self.entries) or 'none'})"]
        up = np.asarray(up, dtype=float) / np.linalg.norm(up)
        ok, why = [], []
        for e in self.entries[model]:
            if e.hand not in ("any", hand.kind):
                continue
            width = e.grasp_width(half_extents)
            X_OG = e.X_OG(half_extents)
            X_WG = X_WO @ X_OG
            a = X_WG.rotation[:, 2]
            tilt = np.degrees(np.arccos(np.clip(-a @ up, -1.0, 1.0)))
            if width + clearance > hand.max_opening:
                why.append(f"{model}/{e.name}: needs {100 * (width + clearance):.1f} cm of opening; "
                           f"the {hand.kind} hand opens {100 * hand.max_opening:.1f} cm")
            elif tilt > max_tilt_deg + 1e-6:
                why.append(f"{model}/{e.name}: approach {tilt:.0f} deg from straight down at this pose "
                           f"(allowed up to {max_tilt_deg:g}): the object lies differently than stored")
            elif plane_height is not None and X_WG.pos @ up < plane_height:
                why.append(f"{model}/{e.name}: the tcp would be {100 * (plane_height - X_WG.pos @ up):.1f} cm "
                           "under the table at this pose")
            else:
                ok.append(Grasp(X_OG, X_WG, a.copy(), width, hand.kind, provenance=f"database/{model}/{e.name}",
                                info={"sequence": e.sequence}))
        return ok, why
