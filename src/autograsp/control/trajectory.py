"""Joint-space trajectories: minimum-jerk segments through waypoints."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class JointTrajectory:
    """Piecewise minimum-jerk trajectory through ``waypoints`` at ``times``.

    Attributes:
        times: (K,) strictly increasing knot times [s], starting at 0.
        waypoints: (K, n) joint positions [rad] at the knots; zero velocity and
            acceleration at every knot.
    """

    times: np.ndarray
    waypoints: np.ndarray

    @classmethod
    def through(cls, waypoints: np.ndarray, max_vel: np.ndarray | float = 1.0,
                min_duration: float = 0.3) -> JointTrajectory:
        """Time each segment so that its peak speed (1.875 x mean) stays under ``max_vel``."""
        w = np.atleast_2d(np.asarray(waypoints, dtype=float))
        times = [0.0]
        for a, b in zip(w[:-1], w[1:]):
            dur = max(min_duration, float(np.max(1.875 * np.abs(b - a) / max_vel)))
            times.append(times[-1] + dur)
        return cls(np.array(times), w)

    @property
    def duration(self) -> float:
        return float(self.times[-1])

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position [rad], velocity [rad/s] and acceleration [rad/s^2] at time ``t`` [s]."""
        if t >= self.times[-1] or len(self.times) == 1:
            n = self.waypoints.shape[1]
            return self.waypoints[-1].copy(), np.zeros(n), np.zeros(n)
        t = max(t, 0.0)
        k = int(np.searchsorted(self.times, t, side="right") - 1)
        t0, t1 = self.times[k], self.times[k + 1]
        T = t1 - t0
        s = (t - t0) / T
        a, b = self.waypoints[k], self.waypoints[k + 1]
        d = b - a
        p = 10 * s**3 - 15 * s**4 + 6 * s**5
        dp = (30 * s**2 - 60 * s**3 + 30 * s**4) / T
        ddp = (60 * s - 180 * s**2 + 120 * s**3) / T**2
        return a + d * p, d * dp, d * ddp


@dataclass(frozen=True)
class SplineTrajectory:
    """A clamped cubic spline through ``waypoints`` (zero velocity at both ends only),
    timed so that no joint exceeds its velocity or acceleration limit.

    Knot times follow the joint-space distance between waypoints (chord length) through a
    minimum-jerk time law; the whole trajectory is then slowed uniformly until the fastest sample of velocity and
    acceleration is within the limits (uniform scaling by k divides velocities by k and
    accelerations by k^2, so one rescale is exact).
    """

    times: np.ndarray
    waypoints: np.ndarray

    @classmethod
    def fit(cls, waypoints: np.ndarray, max_vel: np.ndarray | float, max_acc: np.ndarray | float,
            samples: int = 400) -> SplineTrajectory:
        from autograsp.errors import ConfigError

        w = np.atleast_2d(np.asarray(waypoints, dtype=float))
        vmax = np.broadcast_to(np.asarray(max_vel, dtype=float), (w.shape[1],))
        amax = np.broadcast_to(np.asarray(max_acc, dtype=float), (w.shape[1],))
        if np.any(vmax <= 0) or np.any(amax <= 0) or not np.all(np.isfinite(w)):
            raise ConfigError("spline: needs finite waypoints and velocity and acceleration limits > 0")
        keep = np.concatenate([[True], np.linalg.norm(np.diff(w, axis=0), axis=1) > 1e-9])
        w = w[keep]
        if len(w) < 2:
            return cls(np.array([0.0, 1e-3]), np.stack([w[0], w[0]]))
        s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(w, axis=0), axis=1))])
        # Knot times from a minimum-jerk law along the path (duration 1 s to start with):
        # the arm gathers speed over the first waypoints instead of leaving the first one
        # at cruise speed, which would put an acceleration spike at each end.
        grid = np.linspace(0.0, 1.0, 2001)
        times = np.interp(s / s[-1], grid**3 * (10 - 15 * grid + 6 * grid**2), grid)
        sp = _spline(times, w)
        t = np.linspace(0, 1, samples)
        v = np.max(np.abs(sp(t, 1)) / vmax)
        a = np.max(np.abs(sp(t, 2)) / amax)
        k = max(v, np.sqrt(a), 1e-3) * 1.001
        return cls(times * k, w)

    @property
    def duration(self) -> float:
        return float(self.times[-1])

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and acceleration at ``t`` [s]; past the end, the end at rest
        (the clamped spline's end acceleration is not zero: held on as a feedforward, it
        pushed a Panda 6 mm off a 3 cm approach's end within 0.15 s)."""
        if t >= self.duration:
            n = self.waypoints.shape[1]
            return self.waypoints[-1].copy(), np.zeros(n), np.zeros(n)
        sp = self._sp
        t = max(t, 0.0)
        return sp(t), sp(t, 1), sp(t, 2)

    @property
    def _sp(self):
        sp = self.__dict__.get("_cached")
        if sp is None:
            sp = _spline(self.times, self.waypoints)
            object.__setattr__(self, "_cached", sp)
        return sp


def _spline(times: np.ndarray, waypoints: np.ndarray):
    from scipy.interpolate import CubicSpline

    return CubicSpline(times, waypoints, axis=0, bc_type="clamped")
