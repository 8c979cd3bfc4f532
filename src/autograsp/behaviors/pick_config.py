"""The pick behaviour's settings (``PickConfig``, loadable from YAML with ``--config``) and
its records: the plan of one grasp and the log line of one attempt."""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np

from autograsp.errors import ConfigError
from autograsp.grasping.parametric import Grasp
from autograsp.perception.scene import ObjectEstimate
from autograsp.spatial import Pose

SELECTORS = ("rules", "learned")


@dataclass(frozen=True)
class PickConfig:
    """Settings of the pick-and-place behaviour.

    Attributes:
        grip_force: closing force [N] (a tendon hand's: per finger); None: the hand's own
            (``HandConfig.grip_force``: 8 N a finger for the three-finger hand, 20 N for
            the gripper).
        approach_speed: peak speed of the final approach [m/s].
        poke_speed: peak speed of the last 2 cm down onto the table (flat recipes) [m/s].
        lift_height: lift after the grasp [m] (seed 003's 15 cm).
        lift_speed: peak speed of the lift [m/s].
        lower_speed: peak speed of the descent into the bin [m/s].
        contact_threshold: wrist force that counts as a touch [N].
        flat_height: objects lower than this use the flat recipes [m] (a screwdriver with a
            1.4 cm handle is 2.8 cm high: at 2.6 cm it was grasped as a box).
        press_force: downward force while closing on a flat object [N]; None: the hand's
            (``HandConfig.press_force``).
        pinch_back_off: the pinch's back-off from the table before closing [m].
        span_back_off: the span's back-off from the table before closing [m] (its
            fingertips sink 1 cm as they close).
        pinch_narrow_force: the finger force [N] of the narrow pinch, of a pinch on an object
            thinner than 1.2 cm (the tendons curl the distal phalanges when pulled harder,
            and the fingertips rise over a 1 cm brick) and of a flat grasp on a sheet
            (``recipes.SHEET``: a coin).
        centre_scale: a grasp this far off the object's seen mass centre scores nothing for
            centring [m] (1.8 cm off a 5.6 cm box, the three-finger hand's side fingers
            straddle its edge and the thumb turns it out).
        attempts_per_object: grasps tried on one object before giving up on it.
        max_attempts: attempts in one clearing run, at most.
        speed: fraction of the joint velocity / acceleration limits for transfers.
        max_tilt: largest angle of a grasp's approach from straight down [rad].
        side_grasp_height: objects taller than this [m] may also be grasped from the side.
        ik_checks: candidates checked with IK per attempt, at most.
        slide_to_edge: slide a flat object wider than the hand opens over the table's
            edge and grasp the overhang (``skills.slide_to_edge``); off by default until it
            meets its goal (``bench skills``, which turns it on).
        push_skills: where the rules find them for the object, grasp it with seed 004's
            push to vertical (against the wall beside it, ``skills.push_to_vertical``) or
            push to horizontal (a round object, the fingertips swept along the table,
            ``skills.push_to_horizontal``) before the other grasps; off by default, on in
            ``bench skills`` and ``bench clear``.
        selector: which skill an attempt runs: ``rules`` (``skill_select.choose``, from the
            perceived geometry and the grasp plan) or ``learned`` (the skill network on the
            top-down height map, ``perception.skill_net``; the rules where it is unsure).
        skill_confidence: the learned selector's skill is taken at this probability or
            more (``learned`` only).
    """

    grip_force: float | None = None
    approach_speed: float = 0.3
    poke_speed: float = 0.04
    lift_height: float = 0.15
    lift_speed: float = 0.5
    lower_speed: float = 0.5
    contact_threshold: float = 4.0
    flat_height: float = 0.03
    press_force: float | None = None
    pinch_back_off: float = 0.0015
    span_back_off: float = 0.01
    pinch_narrow_force: float = 3.0
    centre_scale: float = 0.04
    attempts_per_object: int = 3
    max_attempts: int = 30
    speed: float = 1.0
    max_tilt: float = float(np.radians(35.0))
    side_grasp_height: float = 0.12
    ik_checks: int = 40
    slide_to_edge: bool = False
    push_skills: bool = False
    selector: str = "rules"
    skill_confidence: float = 0.6

    def __post_init__(self) -> None:
        if self.selector not in SELECTORS:
            raise ConfigError(f"pick.selector: got {self.selector!r}; expected one of {', '.join(SELECTORS)}")
        if not 0 <= self.skill_confidence <= 1:
            raise ConfigError(f"pick.skill_confidence: got {self.skill_confidence!r}; expected a probability in [0, 1]")
        for name in ("approach_speed", "poke_speed", "lift_height", "lift_speed", "lower_speed", "contact_threshold",
                     "flat_height", "pinch_back_off", "span_back_off", "pinch_narrow_force", "centre_scale", "speed",
                     "max_tilt", "side_grasp_height"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise ConfigError(f"pick.{name}: got {v!r}; expected a number > 0")
        for name in ("grip_force", "press_force"):
            v = getattr(self, name)
            if v is not None and not (np.isfinite(v) and v > 0):
                raise ConfigError(f"pick.{name}: got {v!r}; expected a force > 0 N, or null for the hand's own")
        if self.speed > 1:
            raise ConfigError(f"pick.speed: got {self.speed}; expected a fraction in (0, 1] of the joint limits")
        for name in ("attempts_per_object", "max_attempts", "ik_checks"):
            v = getattr(self, name)
            if v < 1:
                raise ConfigError(f"pick.{name}: got {v!r}; expected an integer >= 1")

    def to_dict(self) -> dict:
        """The settings as plain values (the bench record's ``config.pick``)."""
        return {f.name: (float(v) if isinstance(v, float) else v)
                for f in fields(self) for v in [getattr(self, f.name)]}

    @classmethod
    def load(cls, path: str | Path) -> PickConfig:
        """Settings from a YAML mapping of field names (unknown keys, wrong types and
        out-of-range values name the key, the value and what is allowed)."""
        from autograsp.config import from_dict, load_yaml

        data = load_yaml(path)
        try:
            return from_dict(cls, {} if data is None else data, "pick")
        except ConfigError as err:
            raise type(err)(f"{path}: {err}") from None


@dataclass
class GraspPlan:
    """A grasp checked to be executable: its IK solutions and how it was chosen.
    ``flat``: the object is lower than ``flat_height`` (the approach pokes to the table)."""

    target: ObjectEstimate
    grasp: Grasp
    flat: bool
    q_pre: np.ndarray
    q_grasp: np.ndarray
    X_pre: Pose
    candidates: int = 0
    collision_free: int = 0
    ik_checked: int = 0


@dataclass
class Attempt:
    """One attempt's record (a line of the trial log)."""

    index: int
    target: dict
    success: bool = False
    reason: str = ""
    grasp: dict = field(default_factory=dict)
    timings: dict = field(default_factory=dict)
    detector: dict = field(default_factory=dict)
    t_start: float = 0.0
    t_end: float = 0.0

    @property
    def failure(self) -> str | None:
        """The failure's name (``outcome.Failure``), None on success."""
        return None if self.success or not self.reason else self.reason.split(":", 1)[0]

    def to_json(self) -> dict:
        return {"attempt": self.index, "success": self.success, "reason": self.reason, "failure": self.failure,
                "target": self.target, "grasp": self.grasp, "timings": {k: round(v, 4) for k, v in self.timings.items()},
                "detector": self.detector, "sim_t_start": round(self.t_start, 3), "sim_t_end": round(self.t_end, 3)}
