"""Seed 003's grasp trial as a Gymnasium environment, for learned and RL grasp methods:
``import autograsp.envs`` registers ``autograsp/GraspTrial-v0``.

One episode is one trial of ``bench.protocol``: ``reset`` sets an object down at the
vision camera's centre (the library's kinds, or a generated series: ``series=``) and
returns what the robot's head camera sees and its calibration; ``step(action)`` grasps
where the action says, lifts 15 cm, holds 10 s and puts the object back, and the episode
ends. The action is a grasp rectangle in the head camera's image, from straight above:
``(u, v, theta, width)``, the centre [px], the closing direction [rad] from the image's
x axis, the opening across the fingers [px]. The reward is 1 for a pass, else 0; ``info``
holds OS, OE and the failure reason (``method_error`` for a rectangle that is no grasp:
off the image, no depth there).

    import gymnasium, autograsp.envs
    env = gymnasium.make("autograsp/GraspTrial-v0", hand="parallel")
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from autograsp.grasping.methods import MethodError, Observation, top_view_grasp

ENV_ID = "autograsp/GraspTrial-v0"


class _Fixed:
    """A grasp method that returns the one grasp the agent chose."""

    name = "agent"

    def __init__(self, action: np.ndarray) -> None:
        self.action = action

    def propose(self, obs: Observation) -> list:
        u, v, theta, width = (float(x) for x in self.action)
        return [top_view_grasp(obs, u, v, theta, width, provenance="agent")]


class GraspTrialEnv(gym.Env):
    """See the module's text. ``hand``: parallel | three_finger; ``series``: a generated
    series (known, unknown, misc) instead of the library; ``sensors``: realistic | exact."""

    metadata = {"render_modes": []}

    def __init__(self, hand: str = "parallel", series: str | None = None, sensors: str = "realistic",
                 hold_s: float | None = None) -> None:
        from autograsp.bench import protocol
        from autograsp.bench.pick import series_objects

        self._protocol = protocol
        self.hand, self.sensors = hand, sensors
        self.hold_s = protocol.HOLD_S if hold_s is None else float(hold_s)
        self.specs = series_objects(series, 0)[0] if series else None
        scene, _ = protocol._scene(0, 0, hand, self.specs, sensors)
        head = next(c for c in scene.cameras if c.name == "head")
        H, W = head.height, head.width
        self.observation_space = spaces.Dict({
            "depth": spaces.Box(0.0, 20.0, (H, W), np.float32),
            "rgb": spaces.Box(0, 255, (H, W, 3), np.uint8),
            "intrinsics": spaces.Box(0.0, 1e5, (4,), np.float64),  # fx, fy, cx, cy
            "camera_pose": spaces.Box(-1e3, 1e3, (4, 4), np.float64),  # X_WC, OpenCV frame
            "table_z": spaces.Box(-1e3, 1e3, (1,), np.float64),
        })
        self.action_space = spaces.Box(np.array([0.0, 0.0, -np.pi, 1.0], np.float32),
                                       np.array([W - 1, H - 1, np.pi, W / 2], np.float32), dtype=np.float32)
        self._trial: Any = None  # the trial of the episode (``bench.protocol.Trial``)
        self._obs: dict | None = None

    def _close_trial(self) -> None:
        if self._trial is not None:
            self._trial.close()
            self._trial = None

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self._close_trial()
        i = int(self.np_random.integers(0, 2**31 - 1))
        scene, label = self._protocol._scene(i, 0, self.hand, self.specs, self.sensors)
        self._trial = t = self._protocol.Trial(scene, hold_s=self.hold_s)
        t.look()
        view = t.view.views[0]
        K = view.intrinsics
        rgb = t.pick.perceiver.camera.rgb() if hasattr(t.pick.perceiver.camera, "rgb") else None
        H, W = np.asarray(view.depth).shape
        self._obs = {
            "depth": np.asarray(view.depth, dtype=np.float32),
            "rgb": np.asarray(rgb, dtype=np.uint8) if rgb is not None else np.zeros((H, W, 3), np.uint8),
            "intrinsics": np.array([K.fx, K.fy, K.cx, K.cy], dtype=np.float64),
            "camera_pose": view.X_WC.matrix().astype(np.float64),
            "table_z": np.array([float(t.view.table_z)], dtype=np.float64),
        }
        return {k: v.copy() for k, v in self._obs.items()}, {"object": label, "objects_seen": len(t.objs)}

    def step(self, action):
        if self._trial is None:
            raise RuntimeError("step() before reset()")
        t = self._trial
        action = np.asarray(action, dtype=np.float64)
        if action.shape != (4,) or not np.all(np.isfinite(action)):
            raise MethodError(f"action: got shape {action.shape} {action.tolist()}; expected (u, v, theta, width), finite")
        row = t.grasp(method=_Fixed(action))
        self._close_trial()
        info = {k: row[k] for k in ("os", "oe", "reason", "held_share")}
        assert self._obs is not None  # the scene before the grasp: the episode has ended
        return {k: v.copy() for k, v in self._obs.items()}, float(row["pass"]), True, False, info

    def close(self) -> None:
        self._close_trial()


if ENV_ID not in gym.registry:
    gym.register(id=ENV_ID, entry_point="autograsp.envs:GraspTrialEnv")
