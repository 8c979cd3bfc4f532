"""``autograsp bench protocol-error``: the error of the protocol's own measurement of OS
and OE (seed 003 Table 9), in its cell, three ways, ``n`` measurements each:

- ``vision``: the object centred under the enclosure's camera and imaged twice, nothing
  moved in between (two masks, each of ``MASK_FRAMES`` noisy frames);
- ``belt``: imaged, carried out to the robot's grasp spot and back by the belt, imaged;
- ``robot``: a whole protocol trial (``bench.protocol.Trial``) whose grasp is a scripted
  exact one: from straight above, at the object's true centre of mass, closing across its
  long principal axis of inertia, at the centre's height (ground truth: it measures the
  cell, not a grasp method), held, put back, carried back and imaged.

The error of one measurement is 1 - OS and 1 - OE (a perfect measurement of an object that
did not move scores 1 on both); ``*_error_*`` are their means, ``*_error_*_max`` the
largest. The objects are library objects with a major axis (OE is defined for them), one
after the other. Seed 003: vision +-0.0012 / +-0.0001, with the conveyor +-0.0204 / +-0.0007,
with the robot +-0.0545 / +-0.0033. Also reported: the centring error of the beam
(``centring_error_mm``: the object's centre from the image centre along the belt), the
load cells' weighing error (``weight_error_g``), the robot trials' pass rate, and whether
a protocol study killed at a random trial and resumed holds the trials of one run through
(``resume_identical``, ``resume_check``).
"""

from __future__ import annotations

import time

import numpy as np

from autograsp.grasping.methods import Observation
from autograsp.grasping.parametric import Grasp
from autograsp.spatial import Pose

DEFAULT_N = 20
OBJECTS = ("flat_brick", "lego_brick", "capsule", "screwdriver", "banana")
GOALS = {"os_error_vision": "<= 0.0012", "oe_error_vision": "<= 0.0001"}
KINDS = ("vision", "belt", "robot")


class ExactGrasp:
    """The scripted exact grasp (ground truth, for measuring the cell only): from straight
    above at the object's centre of mass, the fingers closing across its long principal
    axis of inertia, the tcp at the centre's height (at least the hand's tip clearance over
    the table), the hand's full opening; and the same turned half a turn."""

    name = "exact"

    def __init__(self, sim, body: str) -> None:
        self.sim, self.body = sim, body

    def propose(self, obs: Observation) -> list[Grasp]:
        m, d = self.sim.model, self.sim.data
        b = m.body(self.body).id
        R = d.xmat[b].reshape(3, 3) @ _quat_mat(m.body_iquat[b])
        long = R[:, int(np.argmin(m.body_inertia[b]))]
        across = np.array([-long[1], long[0], 0.0])
        if np.linalg.norm(across) < 1e-6:  # standing on its long axis: any direction
            across = np.array([0.0, 1.0, 0.0])
        across /= np.linalg.norm(across)
        approach = np.array([0.0, 0.0, -1.0])
        c = d.xipos[b].copy()
        c[2] = max(c[2], obs.table_z + obs.hand.tip_clearance)
        out = []
        for y in (across, -across):  # the same grasp turned half a turn: the wrist reaches one
            X_WG = Pose.from_pos_mat(c, np.column_stack([np.cross(y, approach), y, approach]))
            out.append(Grasp(X_OG=obs.target.pose.inverse() @ X_WG, X_WG=X_WG, approach=approach,
                             width=obs.hand.max_opening * 0.95, hand=obs.hand.kind, score=1.0, provenance="exact"))
        return out


def _quat_mat(q) -> np.ndarray:
    from autograsp.spatial import quat_to_mat

    return quat_to_mat(np.asarray(q, dtype=float))


def _scores(pre: np.ndarray, post: np.ndarray) -> tuple[float | None, float | None]:
    from autograsp.bench.scores import orientation_score, overlap_score

    return overlap_score(pre, post), orientation_score(pre, post)


def _measure(k: int, seed: int, hand: str, sensors: str) -> list[dict]:
    """Measurement ``k`` of each kind (``vision`` and ``belt`` on one drop, ``robot`` on a
    trial of the same drop)."""
    from autograsp.bench.protocol import REST_S, Trial, _scene
    from autograsp.bench.scores import object_mask
    from autograsp.primitives.robot import Robot
    from autograsp.sim.robot import SimRobot
    from autograsp.sim.settle import settle
    from autograsp.sim.simulator import Simulator
    from autograsp.world.build import build_world
    from autograsp.world.objects import ObjectSpec

    kind = OBJECTS[k % len(OBJECTS)]
    scene, _ = _scene(k, seed, hand, [ObjectSpec(kind, name=kind)], sensors)
    noise = 0.0 if scene.sensors.exact else scene.sensors.depth_std_1m
    rng = np.random.default_rng([scene.seed, 11])
    rows = []
    sim = Simulator(build_world(scene))
    try:
        ctl = Robot(SimRobot(sim)).joint
        settle(sim, ctl)
        belt = sim.belt()
        belt.feed(ctl)
        sim.run(ctl, REST_S)
        name = sim.object_names[0]
        y = sim.object_pose(name).pos[1]
        w = float(belt.weights(controller=ctl).sum())
        mass = float(sim.model.body_subtreemass[sim.object_body[name]] * 1000)
        a = object_mask(sim, scene.table.top_z, noise, rng)
        b = object_mask(sim, scene.table.top_z, noise, rng)
        rows.append({"kind": "vision", "k": k, "object": kind, "scores": _scores(a, b),
                     "centring_error_mm": 1000 * (y - belt.spec.vision_y), "weight_error_g": w - mass})
        belt.move(-belt.spec.transfer, ctl)
        sim.run(ctl, REST_S)
        belt.move(belt.spec.transfer, ctl)
        sim.run(ctl, REST_S)
        rows.append({"kind": "belt", "k": k, "object": kind,
                     "scores": _scores(a, object_mask(sim, scene.table.top_z, noise, rng))})
    finally:
        sim.close()
    t = Trial(scene)
    try:
        t.look()
        row = t.grasp(ExactGrasp(t.sim, t.name))
    finally:
        t.close()
    rows.append({"kind": "robot", "k": k, "object": kind, "scores": (row["os"], row["oe"]), "pass": row["pass"],
                 "reason": row["reason"]})
    return rows


RESUME_TRIALS = 4


def resume_check(seed: int, hand: str, sensors: str, trials: int = RESUME_TRIALS) -> dict:
    """A protocol study of ``trials`` trials killed (SIGKILL) after a random number of them
    have been stored and resumed, against the same study run through: ``resume_identical``
    is 1 when the two hold the same trials (case, object, pass, reason, OS, OE, the masks'
    pixel counts), none lost or repeated."""
    import signal
    import subprocess
    import sys
    import tempfile
    from pathlib import Path

    from autograsp.bench import store

    rng = np.random.default_rng([seed, 13])
    kill_after = int(rng.integers(1, trials))
    cmd = [sys.executable, "-m", "autograsp.cli", "bench", "protocol", "--n", str(trials), "--seed", str(seed),
           "--hand", hand, "--sensors", sensors]
    keys = ("object", "pass", "reason", "os", "oe", "mask_px_pre", "mask_px_post")
    with tempfile.TemporaryDirectory() as tmp:
        whole, cut = Path(tmp) / "whole.sqlite", Path(tmp) / "cut.sqlite"
        subprocess.run([*cmd, "--db", str(whole), "--out", tmp], check=True, capture_output=True)
        p = subprocess.Popen([*cmd, "--db", str(cut), "--out", tmp], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        stored = 0
        while p.poll() is None and stored < kill_after:
            time.sleep(0.05)
            if cut.exists():
                try:
                    st = store.open_existing(cut)
                    stored = len(st.done())
                    st.close()
                except Exception:  # noqa: BLE001 - the file is being created: look again
                    stored = 0
        killed = p.poll() is None
        if killed:
            p.send_signal(signal.SIGKILL)
        p.wait()
        subprocess.run([*cmd, "--db", str(cut), "--out", tmp, "--resume"], check=True, capture_output=True)
        sa, sb = store.open_existing(whole), store.open_existing(cut)
        a, b = sa.done(), sb.done()
        sa.close()
        sb.close()
    same = sorted(a) == sorted(b) == list(range(trials)) and all(
        tuple(a[i].get(k) for k in keys) == tuple(b[i].get(k) for k in keys) for i in a)
    return {"resume_identical": float(same), "resume_killed_after": stored if killed else None}


def run(n: int = DEFAULT_N, seed: int = 0, workers: int = 1, hand: str | None = None, sensors: str = "realistic",
        progress: bool = True) -> tuple[dict, dict, list[dict]]:
    from tqdm import tqdm

    from autograsp.errors import ConfigError
    from autograsp.world.scene import HAND_KINDS, SensorSpec

    hand = hand or "parallel"
    if hand not in HAND_KINDS:
        raise ConfigError(f"--hand: unknown hand {hand!r}; known hands are {', '.join(HAND_KINDS)}")
    SensorSpec.named(sensors)
    t0 = time.perf_counter()
    out: list[dict] = []
    bar = tqdm(total=n, desc="protocol-error", disable=not progress)
    if workers > 1 and n > 1:
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn")) as ex:
            for rows in ex.map(_measure, range(n), [seed] * n, [hand] * n, [sensors] * n):
                out += rows
                bar.update()
    else:
        for k in range(n):
            out += _measure(k, seed, hand, sensors)
            bar.update()
    bar.close()
    metrics: dict = {}
    for kind in KINDS:
        rs = [r for r in out if r["kind"] == kind]
        os_err = [1 - r["scores"][0] for r in rs if r["scores"][0] is not None]
        oe_err = [1 - r["scores"][1] for r in rs if r["scores"][1] is not None]
        metrics[f"os_error_{kind}"] = float(np.mean(os_err)) if os_err else None
        metrics[f"oe_error_{kind}"] = float(np.mean(oe_err)) if oe_err else None
        metrics[f"os_error_{kind}_max"] = float(np.max(os_err)) if os_err else None
        metrics[f"oe_error_{kind}_max"] = float(np.max(oe_err)) if oe_err else None
        metrics[f"oe_undefined_{kind}"] = sum(r["scores"][1] is None for r in rs)
    vis = [r for r in out if r["kind"] == "vision"]
    metrics["centring_error_mm"] = float(np.mean([abs(r["centring_error_mm"]) for r in vis]))
    metrics["centring_error_mm_max"] = float(np.max([abs(r["centring_error_mm"]) for r in vis]))
    metrics["weight_error_g"] = float(np.mean([abs(r["weight_error_g"]) for r in vis]))
    robot = [r for r in out if r["kind"] == "robot"]
    metrics["robot_pass_rate"] = sum(bool(r["pass"]) for r in robot) / len(robot)
    metrics["robot_failures"] = sorted({r["reason"].split(":")[0] for r in robot if not r["pass"]})
    metrics["wall_s_per_measurement"] = (time.perf_counter() - t0) / n
    metrics.update(resume_check(seed, hand, sensors))
    for r in out:  # rows as JSON: the two scores by name
        r["os"], r["oe"] = r.pop("scores")
    settings = {"n": n, "seed": seed, "hand": hand, "sensors": sensors, "objects": list(OBJECTS), "workers": workers,
                "measurements": "per kind: vision (imaged twice), belt (out and back), robot (exact grasp, put back)"}
    return metrics, settings, out
