"""``autograsp bench perception``: scene parsing from the head camera against ground truth.

Seeded scenes of 2-7 library objects (every kind at least 2 cm tall; some touching, some
against a wall on the +y edge; the realistic depth sensor by default, `--sensors exact` without it),
one 640x480 head-camera view each. Ground truth is used here for scoring only. Metrics
(issue: perception):
- ``detection_recall``: objects matched by an estimate (centre within 3 cm or inside its
  footprint) / objects present (goal >= 0.98); ``false_objects_per_scene``: estimates that
  match no object, are not the wall and lie outside every object (goal <= 0.05);
  ``fragments_per_scene``: extra estimates inside an object's footprint (over-segmentation);
- ``shape_class_accuracy`` over objects whose true shape is a sphere, upright cylinder or
  box (goal >= 0.95); ``center_error_mm_median``, ``dimension_error_mm_median`` (sphere
  diameter; cylinder diameter and height; box footprint sides and height) and
  ``axis_error_deg_median`` (cylinder axis; box yaw modulo its symmetry) over those
  objects classified correctly (goals <= 5, <= 5, <= 3);
- ``icp_position_error_mm_median`` (goal <= 3), ``icp_yaw_error_deg_median`` (goal <= 2,
  modulo each object's symmetry; rotationally symmetric objects left out) for the found
  objects whose own model wins the registration against the scene's other models
  (``icp_model_accuracy``: how often it does);
- ``modelable_fraction``: share of the library's presets that, alone on the table, get a
  primitive fit within its RMS bound (seed 002: 41 of 72 YCB objects);
- ``ms_per_scene_median``: parse and fit of one view, small objects refitted on every
  pixel included (goal <= 50 ms, one core), and
  ``ms_per_scene_with_render_median`` including rendering and back-projection.
"""

from __future__ import annotations

import numpy as np

from autograsp.control.joint import JointPD
from autograsp.errors import PlacementError
from autograsp.perception.models import ObjectCloud, register
from autograsp.perception.pipeline import Perceiver
from autograsp.sim.robot import SimRobot
from autograsp.sim.settle import settle
from autograsp.sim.simulator import Simulator
from autograsp.world.build import build_world
from autograsp.world.objects import PRESETS, ObjectKind, ObjectSpec, PlacementHint
from autograsp.world.scene import CameraSpec, RandomObjects, RobotSpec, SceneSpec, SensorSpec, WallSpec

DEFAULT_N = 100
GOALS = {"icp_position_error_mm_median": "<= 3", "icp_yaw_error_deg_median": "<= 2", "detection_recall": ">= 0.98", "false_objects_per_scene": "<= 0.05", "shape_class_accuracy": ">= 0.95",
         "center_error_mm_median": "<= 5", "dimension_error_mm_median": "<= 5", "axis_error_deg_median": "<= 3",
         "ms_per_scene_median": "<= 50"}
KINDS = ("box", "cracker_box", "cylinder", "can", "sphere", "ball", "plum", "orange", "book", "bottle", "mug",
         "banana", "capsule", "tape_roll")


def _yaw_period(spec: ObjectSpec) -> float | None:
    """Yaw symmetry of an object on the table [deg]; None for rotationally symmetric ones."""
    k = spec.base_kind
    if k in (ObjectKind.CYLINDER, ObjectKind.SPHERE, ObjectKind.PLATE, ObjectKind.TAPE_ROLL, ObjectKind.BOTTLE):
        return None
    if k is ObjectKind.BOX and abs(spec.size[0] - spec.size[1]) < 1e-6:
        return 90.0
    if k in (ObjectKind.BOX, ObjectKind.BOOK, ObjectKind.FLAT_BRICK, ObjectKind.CAPSULE):
        return 180.0
    return 360.0


def _icp_rows(world, sim, result, rows) -> None:
    """Register every scene object's model to each found object's cluster; score the best."""
    clouds = {ob.name: ObjectCloud.from_model(ob) for ob in world.objects}
    for row in rows:
        if not row["found"] or row.get("index") is None:
            continue
        obs = result.objects[row["index"]]
        fits = {name: register(c, obs, result.plane) for name, c in clouds.items()}
        name = max(fits, key=lambda k: (fits[k].inlier_ratio, -fits[k].rms))
        f = fits[name]
        row["icp_model_correct"] = name == row["object"]
        if name != row["object"]:
            continue
        X = sim.object_pose(name)
        row["icp_pos_mm"] = 1000 * float(np.linalg.norm(f.pose.pos - X.pos))
        spec = next(ob.spec for ob in world.objects if ob.name == name)
        period = _yaw_period(spec)
        if period is not None:
            # Yaw of the object's x axis about the table normal.
            def yaw(R):
                return np.degrees(np.arctan2(R[1, 0], R[0, 0]))
            e = (yaw(f.pose.rotation) - yaw(X.rotation)) % period
            row["icp_yaw_deg"] = float(min(e, period - e))


def _settled(world) -> Simulator | None:
    """The scene simulated to rest with the arm held at home; None if an object would not
    stay where it was placed."""
    sim = Simulator(world)
    ctl = JointPD(sim)
    ctl.hold(np.array(world.robot.home))
    try:
        settle(sim, ctl)
    except PlacementError:
        sim.close()
        return None
    return sim


def true_shape(spec: ObjectSpec) -> str | None:
    k = spec.base_kind
    if k in (ObjectKind.BOX, ObjectKind.BOOK, ObjectKind.FLAT_BRICK):
        return "box"
    if k is ObjectKind.CYLINDER and not spec.lying:
        return "cylinder"
    if k is ObjectKind.SPHERE:
        return "sphere"
    return None


def _dims(shape: str, spec: ObjectSpec) -> np.ndarray:
    s = spec.size
    if shape == "sphere":
        return np.array([2 * s[0]])
    if shape == "cylinder":
        return np.array([2 * s[0], s[1]])
    return np.array([*sorted(s[:2]), s[2]])


def _est_dims(e) -> np.ndarray:
    if e.shape == "sphere":
        return np.array([2 * e.params["radius"]])
    if e.shape == "cylinder":
        return np.array([2 * e.params["radius"], e.params["height"]])
    return np.array([*sorted(e.params["size"][:2]), e.params["size"][2]])


def _scene(seed: int, wall: bool, sensors: str = "realistic") -> SceneSpec:
    return SceneSpec(seed=seed, bin=None, walls=[WallSpec("+y")] if wall else [],
                     random_objects=RandomObjects(count=(2, 7), kinds=KINDS, clutter=0.3, near_wall=0.4 if wall else 0.0),
                     robot=RobotSpec(hand="parallel"), cameras=[CameraSpec(name="head", mount="head")],
                     sensors=SensorSpec.named(sensors))


def _score(world, sim, result) -> tuple[dict, list[dict]]:
    est = result.objects
    used = set()
    rows = []
    for ob in world.objects:
        X = sim.object_pose(ob.name)  # ground truth, for scoring
        spec = ob.spec
        best, best_d = None, np.inf
        for i, e in enumerate(est):
            if i in used:
                continue
            d = float(np.linalg.norm(e.pose.pos[:2] - X.pos[:2]))
            if d < best_d:
                best, best_d = i, d
        foot = float(np.min(ob.half_extents[:2]))
        row = {"object": ob.name, "kind": spec.kind, "true_shape": true_shape(spec), "found": False}
        if best is not None and best_d < max(0.03, foot):
            used.add(best)
            e = est[best]
            row.update(found=True, index=best, shape=e.shape, centre_mm=1000 * float(np.linalg.norm(e.pose.pos - X.pos)),
                       fit_rms_mm=1000 * e.fit_rms)
            ts = row["true_shape"]
            if ts is not None and e.shape == ts:
                row["dim_err_mm"] = (1000 * np.abs(_est_dims(e) - _dims(ts, spec))).tolist()
                z_true, z_est = X.rotation[:, 2], e.pose.rotation[:, 2]
                tilt = float(np.degrees(np.arccos(np.clip(abs(z_true @ z_est), -1, 1))))
                if ts == "box":
                    x_true, x_est = X.rotation[:, 0], e.pose.rotation[:, 0]
                    yaw = np.degrees(np.arctan2(np.cross(x_est, x_true) @ z_true, x_est @ x_true))
                    yaw = abs((yaw + 45) % 90 - 45)
                    row["axis_err_deg"] = max(tilt, float(yaw))
                elif ts == "cylinder":
                    row["axis_err_deg"] = tilt
        rows.append(row)
    walls = [w for w in world.scene.walls]
    false = fragments = 0
    boxes = []
    for ob in world.objects:
        X = sim.object_pose(ob.name)
        r = float(np.hypot(*ob.half_extents[:2]))
        boxes.append((X.pos[:2], r + 0.01))
    for i, e in enumerate(est):
        if i in used:
            continue
        if walls and e.shape == "unknown" and e.pose.pos[1] > world.scene.table.center[1] + world.scene.table.size[1] / 2 - 0.06:
            continue  # the wall itself
        if any(np.linalg.norm(e.pose.pos[:2] - c) < r for c, r in boxes):
            fragments += 1  # a second piece of an object that was found
            continue
        false += 1
    return {"false": false, "fragments": fragments}, rows


def modelable(desc=None, sensors: str = "realistic") -> tuple[float, dict]:
    """Share of presets that get a primitive fit, each alone on the table."""
    fits = {}
    for name in sorted(PRESETS):
        scene = SceneSpec(objects=[ObjectSpec(kind=name, name="o", place=PlacementHint(x=0.45, y=0.0, yaw=0.4))], bin=None,
                          robot=RobotSpec(hand="parallel"), cameras=[CameraSpec(name="head", mount="head")],
                          sensors=SensorSpec.named(sensors))
        sim = _settled(build_world(scene))
        if sim is None:
            fits[name] = "unstable"
            continue
        res, _ = Perceiver(SimRobot(sim), desc=desc).look()
        shapes = [e.shape for e in res.objects]
        fits[name] = shapes[0] if len(shapes) == 1 else ("none" if not shapes else "+".join(shapes))
        sim.close()
    ok = [k for k, v in fits.items() if v in ("sphere", "cylinder", "box")]
    return len(ok) / len(fits), fits


def run(n: int = DEFAULT_N, seed: int = 0, workers: int = 1, progress: bool = True, icp: bool = True,
        sensors: str = "realistic") -> tuple[dict, dict, list[dict]]:
    from tqdm import tqdm

    rows, false, frags, ms, ms_all, unstable = [], [], [], [], [], 0
    for i in tqdm(range(n), desc="perception", disable=not progress):
        sim = None
        for attempt in range(5):  # a scene that cannot be placed or would not rest is drawn again
            try:
                world = build_world(_scene(seed * 100_000 + i * 10 + attempt, wall=i % 2 == 1, sensors=sensors))
            except PlacementError:
                unstable += 1
                continue
            sim = _settled(world)
            if sim is not None:
                break
            unstable += 1
        if sim is None:
            continue
        per = Perceiver(SimRobot(sim))
        per.look()  # warm the renderer
        res, _ = per.look()
        ms.append(res.timings_ms.get("parse_and_fit", np.nan))
        ms_all.append(res.timings_ms.get("total_with_render", np.nan))
        s, r = _score(world, sim, res)
        if icp:
            _icp_rows(world, sim, res, r)
        false.append(s["false"])
        frags.append(s["fragments"])
        for x in r:
            x["scene"] = i
        rows += r
        sim.close()
    found = [r for r in rows if r["found"]]
    prim = [r for r in rows if r["true_shape"] is not None]
    right = [r for r in prim if r["found"] and r.get("shape") == r["true_shape"]]
    m = {"detection_recall": len(found) / max(1, len(rows)),
         "false_objects_per_scene": float(np.mean(false)),
         "fragments_per_scene": float(np.mean(frags)),
         "shape_class_accuracy": len(right) / max(1, len(prim)),
         "center_error_mm_median": float(np.median([r["centre_mm"] for r in right])) if right else float("nan"),
         "dimension_error_mm_median": float(np.median(np.concatenate([r["dim_err_mm"] for r in right]))) if right else float("nan"),
         "axis_error_deg_median": float(np.median([r["axis_err_deg"] for r in right if "axis_err_deg" in r])) if right else float("nan"),
         "ms_per_scene_median": float(np.median(ms)), "ms_per_scene_with_render_median": float(np.median(ms_all)),
         "objects": float(len(rows)), "scenes_redrawn": float(unstable),
         "scenes": float(len(false))}
    icp_rows = [r for r in rows if "icp_model_correct" in r]
    m["icp_model_accuracy"] = float(np.mean([r["icp_model_correct"] for r in icp_rows])) if icp_rows else float("nan")
    pos = [r["icp_pos_mm"] for r in icp_rows if "icp_pos_mm" in r]
    yaw = [r["icp_yaw_deg"] for r in icp_rows if "icp_yaw_deg" in r]
    m["icp_position_error_mm_median"] = float(np.median(pos)) if pos else float("nan")
    m["icp_yaw_error_deg_median"] = float(np.median(yaw)) if yaw else float("nan")
    frac, fits = modelable(sensors=sensors)
    m["modelable_fraction"] = frac
    config = {"scenes": n, "objects_per_scene": "2-7", "kinds": list(KINDS), "clutter": 0.3,
              "wall": "+y edge on odd scenes, 40 % of objects against it", "sensors": sensors,
              "camera": "head, 640x480, every 2nd pixel", "workers": 1, "modelable": fits,
              "icp": "every scene object's model registered to each found object's cluster (x, y, yaw over resting poses, 8 initial yaws); the best inlier ratio picks the model"}
    return m, config, rows
