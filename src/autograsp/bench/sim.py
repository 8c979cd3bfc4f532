"""``autograsp bench sim``: simulator speed, rendering speed, grasp hold, placement, determinism.

Metrics (issue: foundation):
- ``steps_per_s``: physics steps per wall second with a controller computing a command
  every step, default scene, 3-finger hand, 5 objects (goal >= 20,000);
- ``render_rgb_ms``, ``render_depth_ms``: median per 640x480 head-camera frame (goal <= 15);
- ``hold_drift_mm_three_finger``, ``hold_drift_mm_parallel``: a 0.5 kg box lifted 15 cm and
  held 10 s (seed 003's protocol); its motion relative to the hand (goal <= 2 mm);
- ``placement_success``: share of ``n`` seeded scenes of 2-7 library objects (clutter,
  walls, edges) that place and settle without error (goal 1.0);
- ``determinism``: 1.0 when two runs with the same seed give identical joint trajectories.
"""

from __future__ import annotations

import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from autograsp.behaviors.oracle_pick import OraclePicker
from autograsp.control.joint import JointPD
from autograsp.control.trajectory import JointTrajectory
from autograsp.errors import AutograspError
from autograsp.sim.settle import settle
from autograsp.sim.simulator import Simulator
from autograsp.world.build import build_world
from autograsp.world.objects import PRESETS, ObjectSpec, PlacementHint
from autograsp.world.scene import RandomObjects, RobotSpec, SceneSpec, WallSpec, default_scene

DEFAULT_N = 100
GOALS = {"steps_per_s": ">= 20000", "render_rgb_ms": "<= 15", "render_depth_ms": "<= 15",
         "hold_drift_mm_three_finger": "<= 2", "hold_drift_mm_parallel": "<= 2", "placement_success": "1.0",
         "determinism": "1.0"}


def measure_steps_per_s(seed: int, steps: int = 5000) -> float:
    world = build_world(default_scene(seed=seed, n_objects=5))
    sim = Simulator(world)
    ctl = JointPD(sim)
    ctl.hold(sim.arm_q())
    settle(sim, ctl)  # the scene as the robot finds it: objects at rest
    sim.step(ctl, 200)  # warm up
    t = time.perf_counter()
    sim.step(ctl, steps)
    return steps / (time.perf_counter() - t)


def measure_render_ms(seed: int, frames: int = 30) -> tuple[float, float]:
    sim = Simulator(build_world(default_scene(seed=seed, n_objects=5)))
    cam = sim.camera("head")
    cam.rgb(), cam.depth()  # warm up (context creation)
    rgb, depth = [], []
    for _ in range(frames):
        t = time.perf_counter()
        cam.rgb()
        rgb.append(time.perf_counter() - t)
        t = time.perf_counter()
        cam.depth()
        depth.append(time.perf_counter() - t)
    sim.close()
    return 1000 * float(np.median(rgb)), 1000 * float(np.median(depth))


def measure_hold_drift(hand: str, seed: int, mass: float = 0.5, hold_s: float = 10.0) -> dict:
    """Grasp a 0.5 kg box, lift it 15 cm, hold 10 s; drift of the box in the hand frame."""
    box = ObjectSpec(kind="box", size=(0.05, 0.05, 0.08), mass=mass, name="payload",
                     place=PlacementHint(x=0.45, y=0.05, yaw=0.0))
    scene = SceneSpec(objects=[box], robot=RobotSpec(hand=hand), seed=seed)
    sim = Simulator(build_world(scene))
    picker = OraclePicker(sim, np.random.default_rng(seed))
    settle(sim, picker.ctl)
    lift = picker.grasp_and_lift("payload")
    if not lift.success:
        return {"hand": hand, "drift_mm": float("nan"), "reason": lift.reason}
    picker.wait(0.5)

    def rel() -> np.ndarray:
        return (sim.tcp_pose().inverse() @ sim.object_pose("payload")).pos

    p0 = rel()
    z0 = sim.object_pose("payload").pos[2]
    picker.wait(hold_s)
    p1 = rel()
    lifted = z0 - sim.world.scene.table.top_z - sim.world.objects[0].rest_half_height
    return {"hand": hand, "drift_mm": 1000 * float(np.linalg.norm(p1 - p0)), "lifted_m": float(lifted),
            "held": bool(sim.object_pose("payload").pos[2] > sim.world.scene.table.top_z + 0.1)}


def placement_scene(seed: int) -> SceneSpec:
    rng = np.random.default_rng([seed, 7])
    walls = [WallSpec(edge="+y")] if rng.uniform() < 0.5 else []
    kinds = tuple(sorted(PRESETS))
    return SceneSpec(walls=walls, random_objects=RandomObjects(count=(2, 7), kinds=kinds, clutter=0.3,
                                                               near_wall=0.3 if walls else 0.0, near_edge=0.15),
                     robot=RobotSpec(head=False), cameras=[], seed=seed)


def run_placement_case(seed: int) -> dict:
    scene = placement_scene(seed)
    t = time.perf_counter()
    try:
        world = build_world(scene)
        sim = Simulator(world)
        ctl = JointPD(sim)
        ctl.hold(sim.arm_q())
        rep = settle(sim, ctl)
        return {"seed": seed, "ok": True, "objects": len(world.objects),
                "kinds": [o.spec.kind for o in world.objects], "how": [p.how for p in world.placements],
                "settle_s": round(rep.sim_time, 3), "wall_s": round(time.perf_counter() - t, 3), "reason": ""}
    except AutograspError as err:
        return {"seed": seed, "ok": False, "reason": str(err), "wall_s": round(time.perf_counter() - t, 3)}


def measure_determinism(seed: int) -> float:
    def run() -> np.ndarray:
        sim = Simulator(build_world(default_scene(seed=seed, n_objects=5)))
        ctl = JointPD(sim)
        q0 = sim.arm_q()
        rng = np.random.default_rng(seed)
        lo, hi = sim.arm_limits[:, 0], sim.arm_limits[:, 1]
        goal = q0 + 0.3 * rng.uniform(-1, 1, size=q0.shape)
        ctl.follow(JointTrajectory.through(np.array([q0, np.clip(goal, lo, hi)])), sim.t)
        traj = []
        sim.run(ctl, 1.0, on_step=lambda s: traj.append(s.data.qpos.copy()))
        return np.array(traj)

    return 1.0 if np.array_equal(run(), run()) else 0.0


def run(n: int = 100, seed: int = 0, workers: int = 1, progress: bool = True) -> tuple[dict, dict, list[dict]]:
    """Run the protocol; returns (metrics, config, per-case rows)."""
    from tqdm import tqdm

    metrics: dict = {}
    steps = [measure_steps_per_s(seed) for _ in range(3)]
    metrics["steps_per_s"] = float(np.median(steps))
    rgb, depth = measure_render_ms(seed)
    metrics["render_rgb_ms"], metrics["render_depth_ms"] = rgb, depth
    holds = {h: measure_hold_drift(h, seed) for h in ("three_finger", "parallel")}
    metrics["hold_drift_mm_three_finger"] = holds["three_finger"]["drift_mm"]
    metrics["hold_drift_mm_parallel"] = holds["parallel"]["drift_mm"]
    seeds = [seed * 100000 + i for i in range(n)]
    if workers > 1:
        with ProcessPoolExecutor(workers) as pool:
            rows = list(tqdm(pool.map(run_placement_case, seeds), total=n, desc="placement", disable=not progress))
    else:
        rows = [run_placement_case(s) for s in tqdm(seeds, desc="placement", disable=not progress)]
    metrics["placement_success"] = sum(r["ok"] for r in rows) / max(n, 1)
    metrics["determinism"] = measure_determinism(seed)
    for r in rows:
        r["case"] = "placement"
    rows += [{"case": "hold", **h} for h in holds.values()]
    config = {"steps_scene": "default, three_finger, 5 objects", "render": "head camera 640x480",
              "hold": "box 0.05x0.05x0.08 m, 0.5 kg, lift 0.15 m, hold 10 s", "placement_scenes": n,
              "timestep_s": default_scene().physics.timestep, "workers": workers}
    return metrics, config, rows
