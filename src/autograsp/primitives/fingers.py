"""Finger motion and finger force: open (preshape), release, close with a desired force,
each waiting until the fingers have stopped (or a timeout)."""

from __future__ import annotations

from autograsp.outcome import Outcome


def wait_stalled(robot, timeout: float, settle: float = 0.1) -> bool:
    """Run until the fingers have been still, or (force closing, tactile hand) every finger
    has pressed with its force, for ``settle`` [s]; False on timeout."""
    still = [0]
    n_settle = max(1, int(settle / robot.io.dt))

    def until(sim):
        done = robot.hand.stalled() or robot.hand.touching()
        still[0] = still[0] + 1 if done else 0
        return still[0] >= n_settle

    robot.run(0.05)  # let the command take hold before judging stillness
    return robot.run(timeout, until=until)


def open_fingers(robot, timeout: float = 1.0, wide: bool = False) -> Outcome:
    """Open the hand (``wide``: the release opening, spread for the three-finger hand)."""
    robot.hand.open(wide=wide)
    ok = wait_stalled(robot, timeout)
    tel = dict(closure=robot.hand.closure())
    if not ok:
        return Outcome.fail(f"timed_out: the fingers still moved after {timeout:.1f} s", **tel)
    return Outcome.ok(**tel)


def finger_force(robot, force: float, timeout: float = 2.0) -> Outcome:
    """Close every finger until it presses with ``force`` [N] (or closes on nothing)."""
    robot.hand.close_with_force(force)
    ok = wait_stalled(robot, timeout)
    tel = dict(closure=robot.hand.closure(), force_n=force)
    if not ok:
        return Outcome.fail(f"timed_out: the fingers still moved after {timeout:.1f} s", **tel)
    return Outcome.ok(**tel)
