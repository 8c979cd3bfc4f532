"""``Outcome`` and ``Failure``: how a routine that can fail ended, and why.

A failure is a value: ``Outcome.failure`` is a ``Failure`` (what went wrong, one of a
fixed set a caller can branch on), and ``Outcome.reason`` the sentence for a person,
``"<failure>: <details>"``. Every routine below the behaviours (primitives, detectors,
skills) reports this way; a failure to grasp is an ``Outcome``, never an exception.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any


class Failure(StrEnum):
    """Why a routine failed (the value is the reason's first word)."""

    UNREACHABLE = "unreachable"  # no arm configuration reaches the target
    NO_GRASP = "no_grasp"  # no grasp could be planned on what was seen
    NO_PATH = "no_path"  # no collision-free motion was found
    NO_PLACE = "no_place"  # no pose above the bin to let go from
    NO_BIN = "no_bin"  # the scene has nowhere to place
    CONTACT = "contact"  # a guarded motion stopped on a touch
    COLLISION = "collision"  # an unexpected force during a free motion
    BLOCKED = "blocked"  # every grasp collides with what is around the object
    NO_CONTACT = "no_contact"  # a guarded motion ran its distance without a touch
    TIMED_OUT = "timed_out"  # a closed loop did not finish in its time
    EMPTY = "empty"  # the fingers closed on nothing
    NO_WEIGHT = "no_weight"  # the fingers stopped, but the wrist carries nothing
    NO_TOUCH = "no_touch"  # the finger pads sense nothing held
    NO_LIFT = "no_lift"  # the lift never left the table
    SLIPPED = "slipped"  # the object was lost after the lift
    TOO_HEAVY = "too_heavy"  # the object pulled out of the grip while lifting
    TOO_WIDE = "too_wide"  # the object does not fit the hand's opening
    STUCK = "stuck"  # the object stayed in the hand after letting go
    MISSED_BIN = "missed_bin"  # let go, but not into the bin
    GONE = "gone"  # the target is no longer seen
    ATTEMPT_LIMIT = "attempt_limit"  # the attempt budget is spent
    PERCEPTION = "perception"  # the camera gave nothing to work with
    METHOD_ERROR = "method_error"  # a grasp method returned something that is not a grasp

    @classmethod
    def of(cls, reason: str) -> Failure:
        """The failure a reason sentence names by its first word."""
        word = reason.split(":", 1)[0].strip()
        try:
            return cls(word)
        except ValueError:
            raise ValueError(f"failure reason {reason!r} does not start with a Failure "
                             f"({', '.join(f.value for f in cls)})") from None


@dataclass(frozen=True)
class Outcome:
    """The result of a routine that can fail.

    Attributes:
        success: whether it did what it was asked.
        reason: "" on success; otherwise ``"<failure>: <details>"``.
        telemetry: numbers worth logging (timings, errors, forces).
        failure: what went wrong (None on success).
    """

    success: bool
    reason: str = ""
    telemetry: dict[str, Any] = field(default_factory=dict)
    failure: Failure | None = None

    def __post_init__(self) -> None:
        if not self.success and self.failure is None:
            object.__setattr__(self, "failure", Failure.of(self.reason))

    @classmethod
    def ok(cls, **telemetry: Any) -> Outcome:
        return cls(True, "", telemetry)

    @classmethod
    def fail(cls, reason: str | Failure, detail: str = "", **telemetry: Any) -> Outcome:
        """``fail(Failure.SLIPPED, "the wrist carries 1 g")`` or ``fail("slipped: ...")``."""
        if isinstance(reason, Failure):
            return cls(False, f"{reason.value}: {detail}" if detail else reason.value, telemetry, reason)
        return cls(False, reason, telemetry)

    def is_(self, *failures: Failure) -> bool:
        """Whether it failed with one of ``failures``."""
        return self.failure in failures
