"""A small state-machine toolkit over steps that return an ``Outcome``.

A step is a callable with no arguments. ``Sequence`` runs steps until one fails;
``Fallback`` tries alternatives until one succeeds; ``Retry`` repeats a step (which may
look at the attempt number) up to a bound. Each names the step that ended it.
"""

from __future__ import annotations

from collections.abc import Callable

from autograsp.outcome import Outcome

Step = Callable[[], Outcome]


class Sequence:
    def __init__(self, *steps: tuple[str, Step]) -> None:
        self.steps = steps

    def __call__(self) -> Outcome:
        tel: dict = {"steps": []}
        for name, step in self.steps:
            out = step()
            tel["steps"].append(name)
            tel.update({f"{name}.{k}": v for k, v in out.telemetry.items()})
            if not out.success:
                return Outcome(False, out.reason, dict(tel, failed_step=name))
        return Outcome(True, "", tel)


class Fallback:
    def __init__(self, *options: tuple[str, Step]) -> None:
        self.options = options

    def __call__(self) -> Outcome:
        reasons, last = [], None
        for name, option in self.options:
            out = option()
            if out.success:
                return Outcome(True, "", dict(out.telemetry, chosen=name))
            reasons.append(f"{name}: {out.reason}")
            last = out.failure
        if last is None:
            raise ValueError("Fallback: no options to try")
        # Every option failed: the last one's failure, every option's reason.
        return Outcome(False, "; ".join(reasons), {}, failure=last)


class Retry:
    """``step(attempt)`` for attempt = 0, 1, ... until success or ``limit`` attempts;
    ``between(outcome)`` runs after each failure (recovery: back off, look again)."""

    def __init__(self, step: Callable[[int], Outcome], limit: int, between: Callable[[Outcome], None] | None = None) -> None:
        if limit < 1:
            from autograsp.errors import ConfigError

            raise ConfigError(f"retry limit: got {limit}; expected >= 1")
        self.step, self.limit, self.between = step, limit, between
        self.outcomes: list[Outcome] = []

    def __call__(self) -> Outcome:
        for k in range(self.limit):
            out = self.step(k)
            self.outcomes.append(out)
            if out.success:
                return Outcome(True, "", dict(out.telemetry, attempts=k + 1))
            if out.telemetry.get("final"):
                break
            if self.between is not None and k + 1 < self.limit:
                self.between(out)
        last = self.outcomes[-1]
        return Outcome(False, last.reason, dict(last.telemetry, attempts=len(self.outcomes)))
