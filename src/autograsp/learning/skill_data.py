"""The skill auto-labeller (seed 004 ch. 6's dataset, labelled in simulation instead of by
hand): clear generated tables with the rule-based selector and label each object, in the
view it was attempted from, with the skill whose execution succeeded on it there.

For every attempt the labeller keeps the view's top-down height map
(``perception.heightmap``, from the robot's noisy RGB-D as the autonomous path sees it),
the ground-truth instance map of the same cells (the camera's segmentation rendering,
through the same pixels), which object was attempted, the skill run and where the hand
first touched the object (the location label), and, by ground truth, where the object was
before and after the attempt and whether it ended in the bin. An attempt's label
(``label``) is the skill it ran where that skill did its part:
- ``simple_pick``: the grasp's recipe put the object in the bin;
- ``slide_to_edge``: the slide ran to its end and the object was still on the table (over
  its edge: what the slide is for; the overhang grasp after it is a simple pick's, judged
  as one);
- ``slide_away``: the slide ran to its end and the object ended in the bin (a slide away
  is for the pick after it);
- otherwise the label of the next attempt on the same object from where it lay (moved
  under ``SAME_PLACE``): the retry's skill worked there; else none (-1, left out of the
  skill loss). The skill an attempt ran and failed with is kept as a negative (``failed``).
The same scene and seed give the same samples (the clearing is seeded).
"""

from __future__ import annotations

import json
import multiprocessing
import time
from pathlib import Path

import mujoco
import numpy as np

from autograsp.behaviors.oracle_pick import object_in_bin
from autograsp.behaviors.pick_place import PickConfig, PickPlace
from autograsp.behaviors.skill_select import SIMPLE_PICK, SKILLS, SLIDE_AWAY, SLIDE_TO_EDGE
from autograsp.errors import AutograspError
from autograsp.perception.heightmap import Grid, HeightMap, height_map
from autograsp.sim.robot import SimRobot
from autograsp.sim.settle import settle
from autograsp.sim.simulator import Simulator
from autograsp.world.build import build_world

SAME_PLACE = 0.02  # [m] an object moved less than this between two attempts lay in the same place
OFF_TABLE = 0.05  # [m] an object this far under the table's top is off it
TOUCH_EVERY = 5  # control steps between looks for the hand's first touch
FORMAT = 2


def table_grid(scene) -> Grid:
    """The height map's grid over the cell's table (and 4 cm round it: walls, the edge)."""
    lo, hi = scene.table.xy_bounds()
    return Grid.over(lo, hi)


class _Labelling(PickPlace):
    """``PickPlace`` that keeps, at each look and each attempt, what the labeller needs."""

    def __init__(self, sim: Simulator, cfg: PickConfig, rng: np.random.Generator) -> None:
        self.sim = sim
        super().__init__(SimRobot(sim), cfg, rng, on_step=self._step)
        self.grid = table_grid(self.scene)
        m = sim.model
        self._obj_of_body = np.zeros(m.nbody, dtype=np.int16)  # 1 + object index, 0: not an object
        for k, name in enumerate(sim.object_names):
            b = sim.object_body[name]
            self._obj_of_body[(m.body_rootid == b) | (np.arange(m.nbody) == b)] = k + 1
        self._hand = np.zeros(m.nbody, dtype=bool)
        self._hand[[m.body(n).id for n in sim.hand_body_names]] = True
        self.captures: list[dict] = []
        self.samples: list[dict] = []
        self._target = 0
        self._touch: np.ndarray | None = None
        self._steps = 0

    def _instances(self, views) -> np.ndarray:
        """The object (1 + index, 0 none) each pixel of ``views`` shows, stacked as the
        height map's ``source`` counts them (rendered from the true camera: the same rays)."""
        out = []
        m = self.sim.model
        for v in views:
            cam = self.sim.camera(v.camera)
            h, w = v.depth.shape
            r = self.sim.renderer(w, h)
            r.enable_segmentation_rendering()
            r.update_scene(self.sim.data, cam.cam_id, scene_option=self.sim.scene_option)
            seg = r.render().copy()
            r.disable_segmentation_rendering()
            geom = seg[..., 0].astype(np.int64)
            is_geom = (seg[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM)) & (geom >= 0)
            body = m.geom_bodyid[np.clip(geom, 0, m.ngeom - 1)]
            out.append(np.where(is_geom, self._obj_of_body[body], 0).ravel())
        return np.concatenate(out) if out else np.zeros(0, dtype=np.int16)

    def perceive(self, scan: bool = False):
        objs, view, ms = super().perceive(scan)
        if view.plane is not None and view.views:
            t0 = time.perf_counter()
            hm = height_map(view.views, self.grid, view.table_z)
            map_ms = 1000 * (time.perf_counter() - t0)
            inst = self._instances(view.views)
            gt = np.where(hm.source >= 0, inst[np.clip(hm.source, 0, None)], 0).astype(np.uint8)
            self.captures.append({"view": view, "map": hm, "instances": gt, "map_ms": map_ms,
                                  "poses": {k + 1: self.sim.object_pose(n).pos.copy()
                                            for k, n in enumerate(self.sim.object_names)}})
        return objs, view, ms

    def _step(self, io) -> None:
        self._steps += 1
        if not self._target or self._touch is not None or self._steps % TOUCH_EVERY:
            return
        d, m = self.sim.data, self.sim.model
        if not d.ncon:
            return
        b1 = m.geom_bodyid[d.contact.geom1]
        b2 = m.geom_bodyid[d.contact.geom2]
        o1, o2 = self._obj_of_body[b1] == self._target, self._obj_of_body[b2] == self._target
        hit = (o1 & self._hand[b2]) | (o2 & self._hand[b1])
        if hit.any():
            self._touch = d.contact.pos[hit].mean(axis=0).copy()

    def attempt(self, obj, view, perception_ms, skip):
        cap = next((k for k in range(len(self.captures) - 1, -1, -1) if self.captures[k]["view"] is view), None)
        self._target = _target_of(self.captures[cap], obj) if cap is not None else 0
        self._touch = None
        rec = super().attempt(obj, view, perception_ms, skip)
        if cap is not None and self._target:
            recipe = rec.grasp.get("recipe") if rec.grasp else None
            skill = recipe if recipe in SKILLS else (SIMPLE_PICK if recipe else None)
            name = self.sim.object_names[self._target - 1]
            self.samples.append({"capture": cap, "target": int(self._target), "skill": skill,
                                 "success": bool(rec.success), "ran": bool(rec.reason.startswith("blocked")),
                                 "reason": rec.reason.split(":")[0],
                                 "before": _r(self.captures[cap]["poses"][self._target]),
                                 "after": _r(self.sim.object_pose(name).pos),
                                 "touch": None if self._touch is None else _r(self._touch)})
        self._target = 0
        return rec


def _r(v) -> list[float]:
    return [round(float(x), 4) for x in v]


def _target_of(cap: dict, obj) -> int:
    """The object an estimate is of: the instance most of its points' cells show."""
    hm: HeightMap = cap["map"]
    cells, inside = hm.grid.cells(np.asarray(obj.points, dtype=float)) if len(obj.points) else \
        hm.grid.cells(obj.pose.pos[None])
    ids = cap["instances"].ravel()[cells[inside]]
    ids = ids[ids > 0]
    return int(np.bincount(ids).argmax()) if len(ids) else 0


def label(samples: list[dict], table_z: float) -> list[int]:
    """Each sample's skill index in ``SKILLS`` (-1: none), by the rules of the module doc,
    from its facts (``skill``, ``success``, ``ran``, ``before``, ``after``, ``in_bin``) and
    the table's height [m]."""
    def own(s: dict) -> int:
        k = s["skill"]
        if k == SIMPLE_PICK and s["success"]:
            return SKILLS.index(k)
        if k == SLIDE_TO_EDGE and s["ran"] and s["after"][2] > table_z - OFF_TABLE:
            return SKILLS.index(k)
        if k == SLIDE_AWAY and s["ran"] and s["in_bin"]:
            return SKILLS.index(k)
        return -1

    mine = [own(s) for s in samples]
    out = list(mine)
    for i, s in enumerate(samples):
        if out[i] >= 0:
            continue
        for j in range(i + 1, len(samples)):
            t = samples[j]
            if t["target"] != s["target"]:
                continue
            if np.linalg.norm(np.subtract(t["before"], s["before"])) > SAME_PLACE:
                break
            if mine[j] >= 0:
                out[i] = mine[j]
                break
    return out


def failed(s: dict) -> int:
    """The skill (index in ``SKILLS``) a sample ran and failed with, -1 if none."""
    k = s["skill"]
    if k is None or (s["success"] if k == SIMPLE_PICK else s["ran"]):
        return -1
    return SKILLS.index(k)


def label_scene(spec, cfg: PickConfig | None = None) -> dict | None:
    """Clear ``spec``'s table and return its labelled samples (arrays, ready to save), or
    None when the scene could not be set up."""
    try:
        world = build_world(spec)
    except AutograspError:
        return None
    sim = Simulator(world)
    try:
        from dataclasses import replace

        pp = _Labelling(sim, replace(cfg or PickConfig(), slide_to_edge=True), np.random.default_rng(spec.seed))
        settle(sim, pp.robot.joint)
        pp.clear()
        in_bin = {k + 1: bool(object_in_bin(sim, n)) for k, n in enumerate(sim.object_names)}
        for smp in pp.samples:
            smp["in_bin"] = in_bin[smp["target"]]
        labels = label(pp.samples, world.scene.table.top_z)
        kinds = [o.spec.kind for o in world.objects]
        used = sorted({s["capture"] for s in pp.samples})
        index = {c: i for i, c in enumerate(used)}
        return {
            "maps": np.stack([pp.captures[c]["map"].image for c in used]).astype(np.float16) if used else
            np.zeros((0, *pp.grid.shape, 5), np.float16),
            "instances": np.stack([pp.captures[c]["instances"] for c in used]) if used else
            np.zeros((0, *pp.grid.shape), np.uint8),
            "meta": {"format": FORMAT, "scene_seed": spec.seed, "grid": {"lo": pp.grid.lo, "res": pp.grid.res,
                                                                        "shape": pp.grid.shape},
                     "kinds": kinds, "skills": list(SKILLS), "wall": bool(spec.walls),
                     "map_ms": [round(pp.captures[c]["map_ms"], 2) for c in used],
                     "table_z": world.scene.table.top_z,
                     "samples": [dict(s, capture=index[s["capture"]], label=lab, failed=failed(s))
                                 for s, lab in zip(pp.samples, labels)]},
        }
    except AutograspError:
        return None
    finally:
        sim.close()


def _write(args) -> str:
    spec, path = args
    out = label_scene(spec)
    if out is None:
        Path(path).with_suffix(".failed").write_text("setup failed\n")
        return "failed"
    tmp = Path(path).parent / f".{Path(path).name}"
    np.savez_compressed(tmp, maps=out["maps"], instances=out["instances"], meta=json.dumps(out["meta"]))
    tmp.replace(path)
    return "ok"


def generate(specs: list, out: str | Path, workers: int = 1, progress: bool = True, source: str = "clear") -> Path:
    """Label ``specs``' scenes into ``out`` (one ``<source>_<seed>.npz`` each: ``source``
    names the generator, the clearing bench's or the skills bench's); scenes already there
    are kept (a run resumes)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    todo = [(s, out / f"{source}_{s.seed}.npz") for s in specs]
    todo = [(s, p) for s, p in todo if not p.exists() and not p.with_suffix(".failed").exists()]
    from tqdm import tqdm

    bar = tqdm(total=len(todo), desc="labelling scenes", disable=not progress)
    if workers <= 1:
        for t in todo:
            _write(t)
            bar.update()
    else:
        with multiprocessing.get_context("spawn").Pool(workers) as pool:
            for _ in pool.imap_unordered(_write, todo):
                bar.update()
    bar.close()
    return out


def load(path: str | Path, source: str | None = None) -> list[dict]:
    """The scenes labelled in ``path`` (``generate``), of one ``source`` or all: maps,
    instances, meta and source of each."""
    scenes = []
    for f in sorted(Path(path).glob(f"{source or '*'}_*.npz")):
        if f.name.startswith("."):
            continue
        with np.load(f) as z:
            scenes.append({"maps": z["maps"], "instances": z["instances"], "meta": json.loads(str(z["meta"])),
                           "source": f.name.rsplit("_", 1)[0]})
    return scenes
