"""``autograsp objects check FILE``: import every object of a YAML list as a scene would,
and say what import repaired or assumed, how well the decomposition stands for the mesh,
its stable poses, and whether it comes to rest on the table in each pose tried."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from autograsp.errors import AutograspError
from autograsp.world.objects import ObjectSpec, build_object


def check(spec: ObjectSpec, trials: int = 1) -> dict:
    from autograsp.control.joint import JointPD
    from autograsp.sim.settle import settle
    from autograsp.sim.simulator import Simulator
    from autograsp.world.build import build_world
    from autograsp.world.scene import RobotSpec, SceneSpec

    t0 = time.perf_counter()
    model = build_object(spec, spec.name or "object", None, np.random.default_rng(0))
    row: dict = {"name": spec.name, "category": spec.category, "ok": True, "notes": list(model.notes),
                 "extents_m": np.round(2 * model.half_extents, 4).tolist(), "mass_kg": round(model.mass, 4),
                 "parts": len(model.parts), "import_s": round(time.perf_counter() - t0, 2), "settled": []}
    if spec.base_kind.value == "mesh":
        from autograsp.world.mesh import load_mesh_object

        mesh = load_mesh_object(spec)
        row["decomposition"] = mesh.quality
        row["stable_poses"] = [round(float(p), 3) for p in mesh.pose_probability] if mesh.pose_probability is not None else None
    for k in range(trials):
        scene = SceneSpec(objects=[spec], bin=None, robot=RobotSpec(head=False), cameras=[], seed=k)
        sim = Simulator(build_world(scene))
        try:
            ctl = JointPD(sim)
            ctl.hold(sim.arm_q())
            try:
                rep = settle(sim, ctl)
                row["settled"].append({"seed": k, "ok": True, "s": round(rep.sim_time, 2)})
            except AutograspError as err:
                row["ok"] = False
                row["settled"].append({"seed": k, "ok": False, "why": str(err)})
        finally:
            sim.close()
    return row


def main(path: str | Path, trials: int = 1) -> int:
    from autograsp.bench.pick import load_objects
    from autograsp.errors import ConfigError

    if trials < 1:
        raise ConfigError(f"--trials: got {trials}; expected >= 1")
    rows = [check(s, trials) for s in load_objects(path)]
    print(json.dumps(rows, indent=1))
    bad = [r["name"] for r in rows if not r["ok"]]
    print(f"{len(rows) - len(bad)}/{len(rows)} objects import and settle" + (f"; not: {', '.join(bad)}" if bad else ""))
    return 1 if bad else 0
