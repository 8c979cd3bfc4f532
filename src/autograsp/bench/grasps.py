"""``autograsp bench grasps``: grasp generation, reachability maps and base placement.

Metrics (issue: grasps and reachability):
- ``parametric_ms_per_200``: median time per 200 generated grasps over sphere, cylinder and
  box primitives of seeded sizes, as arrays (``plan_batch``; goal <= 2 ms; seed 002:
  10 ms); ``parametric_objects_ms_per_200``: the same made into ``Grasp`` values;
- ``antipodal_ms_per_200``: median time per 200 antipodal grasps on 1500-point clouds of
  library objects (surface samples with their normals) (report);
- ``candidates_reachable_fraction`` (the map, from the fixed base) and
  ``candidates_collision_free_fraction`` (the open hand against the table and a
  neighbouring object's voxels) of parametric grasps on objects placed at random (report);
- ``reach_queries_per_ms``: batched map queries, median of 5 batches of 200,000 (goal
  >= 10,000; seed 002: 2,000);
- ``reach_map_agreement``: share of ``n`` random hand poses (position in the arm's
  workspace box, random approach) where the map's verdict matches an IK check with the
  roll about the approach free (goal >= 0.97);
- ``base_placement_ms``: median of Algorithm 1 for 10 grasps x 36 stances (goal <= 10);
- ``base_placement_success``: over seeded scenes where one object lies out of reach of the
  mobile base's starting stance (a 1 x 1.4 m table), the share in which the repositioning
  behaviour (perception from the head camera, Algorithm 1 over the table's stances, a
  drive with 2 cm / 2 deg positioning noise, looking again) ends with an IK-confirmed
  grasp on the object, collision-free as the pick behaviour judges it (the open hand
  against the other objects' voxels, at the hand's grasp depth over the table) (goal
  >= 0.98); ``base_moves_mean``.
"""

from __future__ import annotations

import time

import numpy as np

from autograsp.grasping.collision import HandSpheres, collision_free
from autograsp.grasping.parametric import HandSpec, ParametricPlanner
from autograsp.kinematics.ik import IKSolver
from autograsp.reach.base import dexterity, ring
from autograsp.reach.maps import load_or_build
from autograsp.spatial import Pose
from autograsp.world.build import build_world
from autograsp.world.scene import RobotSpec, SceneSpec

DEFAULT_N = 1000
GOALS = {"parametric_ms_per_200": "<= 2", "reach_queries_per_ms": ">= 10000", "reach_map_agreement": ">= 0.97",
         "base_placement_ms": "<= 10", "base_placement_success": ">= 0.98"}
PLACEMENT_SCENES = 100


def run(n: int = DEFAULT_N, seed: int = 0, workers: int = 1, progress: bool = True,
        sensors: str = "realistic") -> tuple[dict, dict, list[dict]]:
    from tqdm import tqdm

    rng = np.random.default_rng(seed)
    world = build_world(SceneSpec(objects=[], bin=None, robot=RobotSpec(hand="parallel", head=False), cameras=[]))
    ik = IKSolver(world)
    rmap = load_or_build(ik.chain, progress=progress)
    X_WB = Pose.from_pos_mat(ik.chain.base_p, ik.chain.base_R)
    planner = ParametricPlanner(HandSpec.for_world(world))
    m: dict = {}
    # Grasp generation.
    hand = HandSpheres.open_hand(world)
    per200, obj200, reach_frac, free_frac, counts = [], [], [], [], []
    for _ in range(50):
        for shape, params in (("sphere", {"radius": rng.uniform(0.02, 0.035)}),
                              ("cylinder", {"radius": rng.uniform(0.02, 0.035), "height": rng.uniform(0.06, 0.2)}),
                              ("box", {"size": tuple(rng.uniform(0.03, 0.07, 2)) + (rng.uniform(0.04, 0.2),)})):
            dims: dict = params
            h = float({"sphere": 2 * dims.get("radius", 0), "cylinder": dims.get("height", 0)}.get(shape)
                      or dims["size"][2])
            X = Pose(np.array([rng.uniform(0.3, 0.6), rng.uniform(-0.3, 0.3), 0.75 + h / 2]), np.array([1.0, 0.0, 0.0, 0.0]))
            t0 = time.perf_counter()
            b = planner.plan_batch(shape, params, X)
            t1 = time.perf_counter()
            g = b.grasps()
            t2 = time.perf_counter()
            if g:
                per200.append(1000 * (t1 - t0) * 200 / len(g))
                obj200.append(1000 * (t2 - t0) * 200 / len(g))
                counts.append(len(g))
                r, _ = rmap.query_world(X_WB, b.p_WG, b.approach)
                reach_frac.append(float(r.mean()))
                free_frac.append(len(collision_free(g, hand, _field_with_neighbour(X, params, shape, rng))) / len(g))
    m["parametric_ms_per_200"] = float(np.median(per200))
    m["parametric_objects_ms_per_200"] = float(np.median(obj200))
    m["grasps_per_primitive_median"] = float(np.median(counts))
    m["candidates_reachable_fraction"] = float(np.mean(reach_frac))
    m["candidates_collision_free_fraction"] = float(np.mean(free_frac))
    m["antipodal_ms_per_200"] = _antipodal_ms(HandSpec.for_world(world))
    # Map queries.
    P = rng.uniform(-1.0, 1.0, (200_000, 3))
    A = rng.normal(size=(200_000, 3))
    A /= np.linalg.norm(A, axis=1)[:, None]
    rates = []
    for _ in range(5):
        t0 = time.perf_counter()
        rmap.query(P, A)
        rates.append(200_000 / (1000 * (time.perf_counter() - t0)))
    m["reach_queries_per_ms"] = float(np.median(rates))
    # Map verdict against IK.
    agree, rows = 0, []
    for i in tqdm(range(n), desc="map vs IK", disable=not progress):
        p = rng.uniform([-0.3, -0.9, -0.4], [0.95, 0.9, 1.1])
        a = rng.normal(size=3)
        a /= np.linalg.norm(a)
        verdict = bool(rmap.query(p[None], a[None])[0][0])
        x = np.cross([0.0, 0.0, 1.0], a) if abs(a[2]) < 0.99 else np.array([1.0, 0.0, 0.0])
        x /= np.linalg.norm(x)
        X_W = X_WB @ Pose.from_pos_mat(p, np.stack([x, np.cross(a, x), a], 1))
        solved = ik.solve(X_W, rng=rng, restarts=30, free="rz", pos_tol=1e-3, rot_tol=1e-2).success
        agree += verdict == solved
        rows.append({"pose": i, "map": verdict, "ik": bool(solved)})
    m["reach_map_agreement"] = agree / n
    m["map_says_reachable_ik_fails"] = float(np.mean([r["map"] and not r["ik"] for r in rows]))
    m["map_says_unreachable_ik_solves"] = float(np.mean([r["ik"] and not r["map"] for r in rows]))
    # Algorithm 1.
    G = rng.uniform([0.3, -0.2, 0.8], [0.6, 0.2, 0.9], (10, 3))
    D = np.tile([0.0, 0.0, -1.0], (10, 1))
    S = ring((0.45, 0.0), 0.6, 36)
    ts = []
    for _ in range(30):
        t0 = time.perf_counter()
        dexterity(rmap, S, float(ik.chain.base_p[2]), G, D)
        ts.append(time.perf_counter() - t0)
    m["base_placement_ms"] = 1000 * float(np.median(ts))
    # Repositioning the mobile base.
    placed = _base_placement(rmap, min(PLACEMENT_SCENES, n), seed, progress, sensors)
    m["base_placement_success"] = float(np.mean([r["success"] for r in placed]))
    m["base_moves_mean"] = float(np.mean([r["moves"] for r in placed]))
    m["base_placement_failures"] = {k: sum(r["reason"] == k for r in placed)
                                   for k in sorted({r["reason"] for r in placed if r["reason"]})}
    rows += [{"placement": i, **r} for i, r in enumerate(placed)]
    config = {"map": f"{rmap.voxel} m voxels x {len(rmap.dirs)} directions, {rmap.samples} forward samples",
              "ik_check": "fast IK, 30 restarts, roll about the approach free, 1 mm / 0.01 rad",
              "poses": n, "workers": 1,
              "placement_scenes": min(PLACEMENT_SCENES, n), "placement_noise": "2 cm, 2 deg", "sensors": sensors}
    return m, config, rows


def _field_with_neighbour(X: Pose, params: dict, shape: str, rng):
    """Obstacle field of the table and a 6 cm block beside the object (a random side)."""
    from autograsp.planning.sdf import SignedDistanceField

    res, lo = 0.01, np.array([0.0, -0.6, 0.5])
    occ = np.zeros((90, 120, 60), dtype=bool)
    occ[:, :, : int((0.75 - lo[2]) / res)] = True  # the table
    r = params.get("radius", max(params.get("size", (0.05, 0.05))[:2]) / 2)
    a = rng.uniform(0, 2 * np.pi)
    c = X.pos[:2] + (r + 0.045 + 0.03) * np.array([np.cos(a), np.sin(a)])  # 4.5 cm gap
    i0, j0 = ((c - 0.03 - lo[:2]) / res).astype(int)
    occ[max(i0, 0): i0 + 6, max(j0, 0): j0 + 6, int((0.75 - lo[2]) / res): int((0.83 - lo[2]) / res)] = True
    return SignedDistanceField.from_occupancy(occ, lo + res / 2, res)


def _antipodal_ms(spec: HandSpec) -> float:
    import trimesh

    from autograsp.grasping.antipodal import AntipodalSampler
    from autograsp.perception.models import part_mesh
    from autograsp.world.objects import ObjectSpec, build_object

    sampler = AntipodalSampler(spec)
    ts = []
    for k, kind in enumerate(("mug", "banana", "hammer", "bottle", "cracker_box", "tape_roll")):
        model = build_object(ObjectSpec(kind=kind), kind)
        mesh = trimesh.util.concatenate([part_mesh(p) for p in model.parts])
        pts, face = trimesh.sample.sample_surface(mesh, 1500, seed=k)
        normals = np.asarray(mesh.face_normals)[face]  # type: ignore[attr-defined]  # (trimesh's stub: a Trimesh here)
        sampler.plan_batch(pts, normals)  # warm
        t0 = time.perf_counter()
        b = sampler.plan_batch(pts, normals)
        if len(b):
            ts.append(1000 * (time.perf_counter() - t0) * 200 / len(b))
    return float(np.median(ts))


def _base_placement(rmap, n: int, seed: int, progress: bool, sensors: str) -> list[dict]:
    """Seeded scenes with one object out of reach of the start; the repositioning behaviour."""
    from tqdm import tqdm

    from autograsp.behaviors.reposition import BaseRepositioner
    from autograsp.control.joint import JointPD
    from autograsp.errors import PlacementError
    from autograsp.grasping.tabletop import candidates
    from autograsp.perception.pipeline import Perceiver
    from autograsp.perception.scene import ParseResult, obstacle_field
    from autograsp.sim.robot import SimRobot
    from autograsp.sim.settle import settle
    from autograsp.sim.simulator import Simulator
    from autograsp.world.objects import ObjectSpec, PlacementHint
    from autograsp.world.scene import CameraSpec, SensorSpec, TableSpec

    out: list[dict] = []
    table = TableSpec(size=(1.0, 1.4), center=(0.75, 0.0))
    robot = RobotSpec(hand="parallel", base="mobile", base_pose=(-0.1, 0.0, 0.0))
    empty = build_world(SceneSpec(objects=[], bin=None, table=table, robot=robot, cameras=[]))
    hand_spheres = HandSpheres.open_hand(empty)
    check_ik = IKSolver(empty)
    check_ik.set_base(empty.home_qpos)
    check_planner = ParametricPlanner(HandSpec.for_world(empty), clearance=0.004)
    draws = np.random.default_rng([seed, 7])
    lo, hi = table.xy_bounds()
    bar = tqdm(total=n, desc="base placement", disable=not progress)
    while len(out) < n:
        kind = ("box", "cylinder", "ball")[len(out) % 3]
        size = {"box": (draws.uniform(0.04, 0.06), draws.uniform(0.04, 0.06), draws.uniform(0.05, 0.1)),
                "cylinder": (draws.uniform(0.02, 0.03), draws.uniform(0.06, 0.12)),
                "ball": (draws.uniform(0.025, 0.035),)}[kind]
        xy = (draws.uniform(lo[0] + 0.05, hi[0] - 0.05), draws.uniform(lo[1] + 0.05, hi[1] - 0.05))
        spec = ObjectSpec(kind=kind, size=size, name="target", place=PlacementHint(x=xy[0], y=xy[1], yaw=draws.uniform(0, 3)))
        # Keep only objects out of reach of the start (ground truth labels the scene: the
        # true primitive's grasps, IK from the starting stance).
        params: dict
        if kind == "box":
            shape, params, half_h = "box", {"size": size}, size[2] / 2
        elif kind == "cylinder":
            shape, params, half_h = "cylinder", {"radius": size[0], "height": size[1]}, size[1] / 2
        else:
            shape, params, half_h = "sphere", {"radius": size[0]}, size[0]
        X = Pose(np.array([xy[0], xy[1], table.top_z + half_h]), np.array([1.0, 0.0, 0.0, 0.0]))
        if any(check_ik.solve(g.X_WG, rng=draws, restarts=4).success for g in check_planner.plan(shape, params, X)[::3]):
            continue
        scene = SceneSpec(objects=[spec], bin=None, table=table, seed=int(draws.integers(1 << 30)), robot=robot,
                          cameras=[CameraSpec(name="head", mount="head")], sensors=SensorSpec.named(sensors))
        try:
            world = build_world(scene)
            sim = Simulator(world)
            ctl = JointPD(sim)
            ctl.hold(np.array(world.robot.home))
            settle(sim, ctl)
        except PlacementError:
            continue
        io = SimRobot(sim)
        per = Perceiver(io)
        planner = ParametricPlanner(HandSpec.for_world(world), clearance=0.004)

        seen: list = []

        def grasps_for(robot, per=per, planner=planner, seen=seen):
            res, _ = per.look()
            grasps, planned = [], 0
            for k, o in enumerate(res.objects):  # each object's grasps against the others' voxels
                if o.shape == "unknown" and float(np.max(o.extents)) <= 0.02:
                    continue  # as the pick behaviour: an unknown shape gets its box when big enough
                # As the pick behaviour judges them: the hand against the other objects' voxels;
                # the table is kept clear by the grasp depth (and touched on purpose by the
                # force-controlled approach).
                others = ParseResult(None, res.objects, res.obstacles)
                sdf = obstacle_field(others, exclude=(k,), lo=(lo[0] - 0.3, lo[1] - 0.3, 0.3), hi=(hi[0] + 0.3, hi[1] + 0.3, 1.5))
                g, _ = candidates(planner, o, res.table_z)
                planned += len(g)
                grasps += collision_free(g, hand_spheres, sdf, margin=0.0)
            seen.append({"objects": [(o.shape, np.round(o.pose.pos, 3).tolist()) for o in res.objects],
                         "planned": planned, "collision_free": len(grasps), "reason": res.reason})
            return grasps, None, None

        rep = BaseRepositioner(io, rmap, IKSolver(io.cell), grasps_for, ctl, rng=np.random.default_rng([seed, 11, len(out)]))
        try:
            r = rep.run()
            truth = sim.object_pose("target").pos
        finally:
            sim.close()  # its renderers: GL contexts left to the garbage collector crash the process
        on_object = r.grasp is not None and np.linalg.norm(r.grasp.X_WG.pos[:2] - truth[:2]) < 0.04
        reason = r.reason if not r.success else ("" if on_object else "the confirmed grasp is not on the object")
        out.append({"success": bool(r.success and on_object), "moves": r.moves, "reason": reason, "kind": kind,
                    "size": [float(v) for v in size], "object_xy": [float(xy[0]), float(xy[1])],
                    "object_final": np.round(truth, 4).tolist(), "stances": r.stances,
                    "looks": seen})
        bar.update(1)
    bar.close()
    return out
