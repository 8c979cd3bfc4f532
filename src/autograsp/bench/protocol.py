"""``autograsp bench protocol``: seed 003's grasp benchmarking protocol (§4.2) in its cell.

One trial, in the benchmarking cell (``world.conveyor``, ``scenes/benchmark_cell.yaml``):
the object is dropped on the conveyor's far end between the guard rails, at a random spot
and yaw and, for a mesh, in one of its stable resting poses; the belt carries it through
the beam at the vision enclosure's entrance and stops it at the image centre (seed 003
eq. 14, ``sim.conveyor.feed``); the load cells weigh it; the enclosure's top camera images
the pre-grasp mask; the belt carries it a fixed ``transfer`` on into the robot's space;
the pick behaviour perceives it with the robot's own sensors, plans and executes its best
grasp, lifts it 15 cm and holds it 10 s, puts it back down where it grasped it, lets go
and backs off (``behaviors.put_back``); the robot goes home, the belt carries the object
back to the vision space and the post-grasp mask is imaged.

Pass: the object never fell and was held by the hand alone for the whole hold, off the
table (ground truth, sampled through the hold: never lower than ``HELD_ABOVE`` over
where it stood, never touching anything but the hand), and the hand's own check after
the hold found it still held. OS and OE (``bench.scores``) from the two
masks, which the enclosure's top camera (40 cm over the belt, looking straight down,
its depth noise that of the scene's sensors) measures as the pixels higher than
``MASK_HEIGHT`` over the belt, averaged over ``MASK_FRAMES`` frames.
A trial that plans no grasp, or whose grasp fails before the hold, fails with its reason;
its OS and OE still say how much the attempt disturbed the object. OE is None where the
object's mask has no major axis (a ball, a can standing), and such trials are left out of
``oe_mean``.

Metrics: ``pass_rate`` (goal >= 0.99; seed 003's best strategy 0.990), ``os_mean``
(>= 0.75; seed 003: 0.63), ``oe_mean`` (>= 0.99; 0.98), the same over passed and failed
trials (``os_mean_pass`` ...; seed 003 Figs. 18-19), ``oe_undefined`` (trials without a
major axis), ``failure_reasons``, ``per_object``, ``per_category``, ``centring_error_mm``
(the beam's: the object's centre from the image centre along the belt, ground truth),
``weight_error_g`` (the load cells' against the object's mass), ``trials_per_hour``
(wall clock, this process). Results go to an SQLite study (``--db``, ``bench.store``) that
an interrupted run resumes (``--resume``).
"""

from __future__ import annotations

import time
from collections import Counter
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from autograsp.bench.scores import MASK_FRAMES, MASK_HEIGHT, object_mask
from autograsp.errors import AutograspError, ConfigError

DEFAULT_N = 40
GOALS = {"pass_rate": ">= 0.99", "os_mean": ">= 0.75", "oe_mean": ">= 0.99"}
HOLD_S = 10.0  # [s] seed 003: held 10 s
LIFT_M = 0.15  # [m] seed 003: lifted 15 cm
HELD_ABOVE = 0.05  # [m] held means off the table by at least this, touching the hand only
REST_S = 0.2  # [s] the belt stopped, what lies on it comes to rest before it is imaged


def _scene(i: int, seed: int, hand: str, specs, sensors: str, arm: str = "panda"):
    """Trial ``i``'s scene: the benchmarking cell with one object dropped on the belt's far
    end (its spot, yaw and, for a mesh, resting pose drawn from the trial's seed)."""
    from autograsp.bench.pick import BENCH_KINDS
    from autograsp.world.objects import ObjectSpec, PlacementHint
    from autograsp.world.scene import SensorSpec, benchmark_cell

    place = PlacementHint(near="belt")
    if specs is None:
        kind = BENCH_KINDS[i % len(BENCH_KINDS)]
        spec, label = ObjectSpec(kind, name=kind), kind
    else:
        spec = specs[i % len(specs)]
        label = spec.name or (Path(spec.mesh_file).stem if spec.mesh_file else spec.kind)
        if spec.kind == "mesh" and spec.rest is None:
            spec = replace(spec, rest="stable")
    scene = replace(benchmark_cell(hand, seed * 100_003 + i, arm), objects=[replace(spec, place=place)],
                    sensors=SensorSpec.named(sensors))
    return scene, label


class Trial:
    """One protocol trial, step by step (``trial`` runs it whole; the Gymnasium environment
    ``autograsp.envs`` stops between ``look`` and ``grasp`` for its agent's action).

    Built: the scene settled, the pre-grasp mask imaged. ``look()``: the robot perceives
    the table (its own camera and noise). ``grasp(method)``: it plans with ``method``
    (default the trial's), executes, holds, puts back and goes home; the post-grasp
    mask is imaged and the row returned. ``close()`` frees the simulator."""

    def __init__(self, scene, hold_s: float = HOLD_S, method: str = "parametric", strategy: str = "ranked",
                 during_hold=None, video: str | Path | None = None) -> None:
        from autograsp.behaviors.pick_place import PickConfig, PickPlace
        from autograsp.behaviors.put_back import hold_and_put_back
        from autograsp.grasping.methods import get_method
        from autograsp.sim.robot import SimRobot
        from autograsp.sim.settle import settle
        from autograsp.sim.simulator import Simulator
        from autograsp.world.build import build_world

        self.scene, self.during_hold = scene, during_hold
        self.world = build_world(scene)
        self.sim = sim = Simulator(self.world)
        self.video = None
        if video is not None:  # the whole trial, belt and robot, from the front of the cell
            from autograsp.sim.video import VideoRecorder

            self.video = VideoRecorder(sim, video, camera="cell")
            sim.observers.append(self.video.on_step)
        self.name = sim.object_names[0]
        self.table_z = scene.table.top_z
        self._noise = 0.0 if scene.sensors.exact else scene.sensors.depth_std_1m
        self._mrng = np.random.default_rng([scene.seed, 5])
        self.hold: dict = {"samples": 0, "held": 0, "on": False}
        try:
            cfg = PickConfig(lift_height=LIFT_M, attempts_per_object=1, max_attempts=1)
            self.pick = PickPlace(SimRobot(sim), cfg, np.random.default_rng(scene.seed), observer=self._observer,
                                  on_step=self._on_step,
                                  place_step=lambda p, gp, held: hold_and_put_back(p, gp, held, hold_s=hold_s),
                                  grasp_method=get_method(method), strategy=strategy)
            ctl = self.pick.robot.joint
            settle(sim, ctl)
            self.belt = belt = sim.belt()
            self.feed = belt.feed(ctl)  # to the image centre with the beam
            sim.run(ctl, REST_S)
            self.weights = belt.weights(controller=ctl)
            self.at_vision = sim.object_pose(self.name).pos.copy()  # ground truth: the centring's error
            self.hold["z0"] = self.at_vision[2]
            self.pre = object_mask(sim, self.table_z, self._noise, self._mrng)
            belt.move(-belt.spec.transfer, ctl)  # into the robot's space
            sim.run(ctl, REST_S)
        except BaseException:
            self.close()
            raise
        self.objs: list = []
        self.view: Any = None  # the ParseResult of ``look``
        self._ms = 0.0
        self._w0 = time.perf_counter()

    def _held_now(self) -> bool:
        """Up off the table and touching nothing but the hand. (Touching nothing at all is
        an object shifting in the grip, a few steps without a contact while the fingers
        catch it again: held, unless it falls below ``HELD_ABOVE`` or ends up out of the
        hand, which the height and the attempt's own held check tell.)"""
        sim, name = self.sim, self.name
        z = sim.object_pose(name).pos[2]
        touching = {c.body2 if c.body1 == name else c.body1 for c in sim.contacts() if name in (c.body1, c.body2)}
        return bool(z - self.hold["z0"] > HELD_ABOVE and touching <= sim.hand_body_names)

    def _observer(self, event: str, info: dict) -> None:  # ground truth, for grading only
        if event == "hold_start":
            self.hold["on"] = True
            if self.during_hold is not None:
                self.during_hold(self.pick)
        elif event == "hold_end":
            self.hold["on"] = False

    def _on_step(self, _robot) -> None:
        if self.hold["on"]:
            self.hold["samples"] += 1
            self.hold["held"] += self._held_now()

    def look(self) -> list:
        """Perceive the table; the estimates, nearest cluster first."""
        self._w0 = time.perf_counter()
        self.objs, self.view, self._ms = self.pick.perceive()
        return self.objs

    def grasp(self, method=None) -> dict:
        """Grasp the first estimate (``method``: a ``GraspMethod`` for this grasp only),
        hold, put back, go home; the trial's row."""
        from autograsp.behaviors.recovery import go_home
        from autograsp.bench.scores import major_axis_deg, orientation_score, overlap_score
        from autograsp.bench.store import encode_masks

        pp = self.pick
        if method is not None:
            pp.grasp_method = method
        crashed = ""
        try:
            attempt = pp.attempt(self.objs[0], self.view, self._ms, []) if self.objs else None
            go_home(pp)
        except AutograspError as err:  # a command the behaviour should not have sent
            attempt, crashed = None, f"error: {err}"
        ctl = pp.robot.joint
        self.belt.move(self.belt.spec.transfer, ctl)  # back into the vision space
        self.sim.run(ctl, REST_S)
        post = object_mask(self.sim, self.table_z, self._noise, self._mrng)
        wall = time.perf_counter() - self._w0
        hold, pre = self.hold, self.pre
        held_whole = hold["samples"] > 0 and hold["held"] == hold["samples"]
        ok = bool(held_whole and attempt is not None and attempt.success)
        if crashed:
            reason = crashed
        elif attempt is None:
            reason = "perception: the object was never found"
        elif not held_whole and attempt.success:
            reason = "dropped: the object was not held by the hand alone for the whole hold (ground truth)"
        else:
            reason = attempt.reason
        from autograsp.bench.pick import in_stroke

        return {
            "pass": ok, "reason": "" if ok else reason, "os": overlap_score(pre, post),
            "oe": orientation_score(pre, post), "theta_pre": major_axis_deg(pre), "theta_post": major_axis_deg(post),
            "mask_px_pre": int(pre.sum()), "mask_px_post": int(post.sum()),
            "held_share": hold["held"] / hold["samples"] if hold["samples"] else 0.0,
            "wall_s": wall, "sim_s": self.sim.t,
            "grasp": attempt.grasp if attempt is not None else None,
            "category": self.world.objects[0].spec.category,
            "beam_length_m": self.feed.length, "feed_steps": self.feed.n_step, "weight_g": float(self.weights.sum()),
            "mass_g": float(self.sim.model.body_subtreemass[self.sim.object_body[self.name]] * 1000),
            "centring_error_m": float(self.at_vision[1] - self.belt.spec.vision_y),
            "edge": bool(pre[0].any() or pre[-1].any() or pre[:, 0].any() or pre[:, -1].any()),
            "in_stroke": in_stroke(self.world),
            "_masks": encode_masks(pre, post),
        }

    def close(self) -> None:
        if self.video is not None:
            self.video.close()
        self.sim.close()


def trial(scene, hold_s: float = HOLD_S, during_hold=None, method: str = "parametric",
          strategy: str = "ranked", video: str | Path | None = None) -> dict:
    """One protocol trial; its row (``pass``, ``os``, ``oe``, ``reason``, timings, the grasp).
    ``method``, ``strategy``: where the candidates come from and how one is chosen
    (``grasping.methods``). ``during_hold(pick)``: called as the hold starts (a test's
    scripted drop). ``video``: an MP4 of the whole trial (the cell's front camera)."""
    t = Trial(scene, hold_s, method, strategy, during_hold, video)
    try:
        t.look()
        return t.grasp()
    finally:
        t.close()


EXECUTORS = ("pool", "ray")
ARMS = ("panda", "desktop")  # the built-in arms the cell is laid out for


def _run_ray(todo: list[int], job: dict, workers: int, address: str | None, finished) -> None:
    """The trials as Ray tasks: on the cluster at ``address``, or on a local Ray instance of
    ``workers`` CPUs started (and stopped) here. Each trial is seeded by its index, so the
    rows are those of the process pool."""
    import os

    try:
        import ray
    except ImportError:
        raise ConfigError("--executor ray: Ray is not installed (pip install 'autograsp[ray]')") from None
    started = not ray.is_initialized()
    if started:
        env = {"env_vars": {"MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}}
        try:
            if address:
                ray.init(address=address, runtime_env=env, log_to_driver=False)
            else:
                ray.init(num_cpus=workers, include_dashboard=False, runtime_env=env, log_to_driver=False)
        except Exception as err:  # noqa: BLE001 - a cluster that cannot be reached is named
            raise ConfigError(f"--executor ray: could not start or reach Ray ({type(err).__name__}: {err})") from None
    try:
        task = ray.remote(num_cpus=1)(_case)
        pending = [task.remote(i, **job) for i in todo]
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            finished(ray.get(ready[0]))
    finally:
        if started:
            ray.shutdown()


def _case(i: int, seed: int, hand: str, specs, sensors: str, method: str, strategy: str,
          of_series: list, commit: str = "", videos: dict | None = None, arm: str = "panda") -> dict:
    """Trial ``i`` of a study, as a row: a scene that cannot be built or settled is a setup
    failure, any other exception a crash, recorded with its reason (the study goes on)."""
    scene, label = _scene(i, seed, hand, specs, sensors, arm)
    try:
        row = trial(scene, method=method, strategy=strategy, video=(videos or {}).get(i))
    except Exception as err:  # noqa: BLE001 - a study records a crashed trial and goes on
        setup = isinstance(err, AutograspError)
        why = f"setup: {err}" if setup else f"crash: {type(err).__name__}: {err}"
        row = {"pass": False, "reason": why, "os": None, "oe": None, "setup_failed": setup, "crashed": not setup,
               "category": specs[i % len(specs)].category if specs else None}
    if videos and i in videos and Path(videos[i]).exists():
        row["video"] = videos[i]
    return dict(row, case=i, object=label, scene_seed=scene.seed, method=method, strategy=strategy,
                series=of_series[i % len(of_series)] if of_series else None, git_commit=commit)


def run(n: int = DEFAULT_N, seed: int = 0, workers: int = 1, hand: str | None = None,
        series: str | None = None, objects: str | None = None, sensors: str = "realistic",
        method: str | None = None, strategy: str | None = None, trials_per_object: int | None = None,
        db: str | None = None, resume: bool = False, progress: bool = True, executor: str | None = None,
        address: str | None = None, video_trials: str | None = None,
        out_dir: str | Path = "runs/bench", robot: str | None = None) -> tuple[dict, dict, list[dict]]:
    from autograsp.bench import store
    from autograsp.bench.pick import BENCH_KINDS, load_objects, series_objects
    from autograsp.grasping.methods import STRATEGIES, get_method

    method = method or "parametric"
    strategy = strategy or "ranked"
    executor = executor or "pool"
    if executor not in EXECUTORS:
        raise ConfigError(f"--executor: unknown executor {executor!r}; known executors are {', '.join(EXECUTORS)}")
    if address is not None and executor != "ray":
        raise ConfigError("--address: only with --executor ray (the Ray cluster to run the trials on)")
    get_method(method)  # an unknown one (or a plug-in that does not load) is named here
    if strategy not in STRATEGIES:
        raise ConfigError(f"--strategy: unknown strategy {strategy!r}; known strategies are {', '.join(STRATEGIES)}")
    if objects and series:
        raise ConfigError("--objects and --series: give one of them (a YAML list, or a generated series)")
    arm = robot or "panda"
    if arm not in ARMS:
        raise ConfigError(f"--robot: the protocol's cell has the built-in arms {', '.join(ARMS)}; got {arm!r}")
    hand = hand or ("desktop_gripper" if arm == "desktop" else "parallel")
    from autograsp.world.scene import HAND_KINDS, SensorSpec

    if hand not in HAND_KINDS:
        raise ConfigError(f"--hand: unknown hand {hand!r}; known hands are {', '.join(HAND_KINDS)}")
    SensorSpec.named(sensors)
    specs = load_objects(objects) if objects else None
    of_series: list[str | None] = []
    if series:  # "known,unknown,misc": the series one after the other
        names = [x.strip() for x in series.split(",")]
        specs, of_series = [], []
        for name in names:
            got = series_objects(name, seed)[0]
            specs += got
            of_series += [name] * len(got)
    if trials_per_object is not None:
        if trials_per_object < 1:
            raise ConfigError(f"--trials-per-object: got {trials_per_object}; expected >= 1")
        n = trials_per_object * (len(specs) if specs is not None else len(BENCH_KINDS))
    study = {"benchmark": "protocol", "method": method, "strategy": strategy, "seed": seed, "hand": hand,
             **({"arm": arm} if arm != "panda" else {}),
             "objects": objects or (f"series {series}" if series else "library"), "sensors": sensors}
    st = store.open_study(db, study, resume) if db else None
    from tqdm import tqdm

    done = st.done() if st else {}
    todo = [i for i in range(n) if i not in done]
    from autograsp.bench.report import git_commit

    videos = _video_paths(video_trials, n, out_dir)
    job: dict[str, Any] = dict(seed=seed, hand=hand, specs=specs, sensors=sensors, method=method,
                               strategy=strategy, of_series=of_series, commit=git_commit(), videos=videos, arm=arm)
    out: dict[int, dict] = {}
    t0 = time.perf_counter()
    bar = tqdm(total=len(todo), desc=f"protocol ({hand}, {executor})", disable=not progress)

    def finished(row: dict) -> None:  # every trial is stored as soon as it ends
        masks = row.pop("_masks", None)
        out[row["case"]] = row
        if st:
            st.add(row, masks)
        bar.update()

    if executor == "ray":
        _run_ray(todo, job, workers, address, finished)
    elif workers > 1 and len(todo) > 1:
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor, as_completed

        # Spawned, not forked: each worker opens its own rendering context.
        with ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn")) as ex:
            for f in as_completed([ex.submit(_case, i, **job) for i in todo]):
                finished(f.result())
    else:
        for i in todo:
            finished(_case(i, **job))
    bar.close()
    ran = len(todo)
    rows = [done[i] if i in done else out[i] for i in range(n)]
    elapsed = time.perf_counter() - t0
    metrics = summarise(rows)
    metrics["trials_per_hour"] = 3600.0 * ran / elapsed if ran and elapsed > 0 else None
    settings = {**study, "n": n, "workers": workers, "executor": executor, "hold_s": HOLD_S, "lift_m": LIFT_M,
                "cell": "benchmark_cell (conveyor 1600 x 210 mm, enclosure 460 x 430 x 420 mm, camera 400 mm over the belt)",
                "mask_height_m": MASK_HEIGHT, "mask_frames": MASK_FRAMES,
                "db": str(db) if db else None, "resumed_trials": len(done)}
    if st:
        st.close()
    return metrics, settings, rows


def _video_paths(trials: str | None, n: int, out: str | Path) -> dict[int, str]:
    """``--video-trials 0,7``: trial index -> the MP4 it is filmed to (``OUT/protocol-videos``)."""
    if not trials:
        return {}
    try:
        idx = sorted({int(x) for x in trials.split(",") if x.strip()})
    except ValueError:
        raise ConfigError(f"--video-trials: got {trials!r}; expected trial indices like 0,7,12") from None
    bad = [i for i in idx if not 0 <= i < n]
    if bad:
        raise ConfigError(f"--video-trials: trial(s) {bad} outside the study's 0-{n - 1}")
    d = Path(out) / "protocol-videos"
    d.mkdir(parents=True, exist_ok=True)
    return {i: str(d / f"trial-{i:04d}.mp4") for i in idx}


def _mean(xs) -> float | None:
    xs = [x for x in xs if x is not None]
    return float(np.mean(xs)) if xs else None


def summarise(rows: list[dict]) -> dict:
    n = len(rows)
    ok = [r for r in rows if r["pass"]]
    bad = [r for r in rows if not r["pass"]]
    reasons = Counter(r["reason"].split(":")[0] for r in bad)
    from autograsp.bench.pick import rates_by

    by_series: dict[str, list[dict]] = {}
    for r in rows:
        if r.get("series"):
            by_series.setdefault(r["series"], []).append(r)
    return {
        "pass_rate": len(ok) / n,
        # The objects the hand's opening takes across their narrowest side from above
        # (ground truth): a 27.5 mm gripper's share of a series drawn for 8 cm hands.
        "trials_in_stroke": sum(bool(r.get("in_stroke")) for r in rows),
        "pass_rate_in_stroke": _mean(float(r["pass"]) for r in rows if r.get("in_stroke")),
        "os_mean": _mean(r["os"] for r in rows), "oe_mean": _mean(r["oe"] for r in rows),
        "os_mean_pass": _mean(r["os"] for r in ok), "oe_mean_pass": _mean(r["oe"] for r in ok),
        "os_mean_fail": _mean(r["os"] for r in bad), "oe_mean_fail": _mean(r["oe"] for r in bad),
        "oe_undefined": sum(r["oe"] is None and not r.get("setup_failed") for r in rows),
        "setup_failure_rate": sum(bool(r.get("setup_failed")) for r in rows) / n,
        "crashed_trials": sum(bool(r.get("crashed")) for r in rows),
        "mask_at_image_edge": sum(bool(r.get("edge")) for r in rows),
        "wall_s_per_trial": _mean(r.get("wall_s") for r in rows),
        "centring_error_mm": _mean(1000 * abs(r["centring_error_m"]) for r in rows if r.get("centring_error_m") is not None),
        "weight_error_g": _mean(abs(r["weight_g"] - r["mass_g"]) for r in rows if r.get("weight_g") is not None),
        "failure_reasons": dict(sorted(reasons.items(), key=lambda kv: -kv[1])),
        "per_object": rates_by(rows, "object", "pass"),
        "per_category": rates_by(rows, "category", "pass") or None,
        "pass_rate_by_series": rates_by(rows, "series", "pass") or None,
        "os_mean_by_series": {k: _mean(r["os"] for r in v) for k, v in sorted(by_series.items())} or None,
        "oe_mean_by_series": {k: _mean(r["oe"] for r in v) for k, v in sorted(by_series.items())} or None,
    }
