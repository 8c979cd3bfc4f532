"""Sensor models: depth cameras, the wrist force/torque sensor, encoders.

Seed 001 §3.2.3 reports a wrist F/T sensor with drift and hysteresis strong enough that
it was zeroed before every force-controlled sequence; ``WrenchNoise`` reproduces that:
white noise, a bias and a random-walk drift. ``noisy_depth`` is a structured-light /
stereo depth model: noise and quantisation growing with depth squared (the disparity's
error and step), and pixels missing beside depth jumps and on surfaces seen at grazing
angles. The levels come from the scene's ``SensorSpec``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from autograsp.errors import ConfigError


@dataclass(frozen=True)
class WrenchNoise:
    """Noise on the wrist wrench (force [N], torque [N m], in the sensor frame).

    Attributes:
        force_std, torque_std: white-noise standard deviation per reading.
        bias: constant offset (fx, fy, fz, tx, ty, tz).
        drift_std: random-walk intensity per sqrt(second), same units per second**0.5.
    """

    force_std: float = 0.0
    torque_std: float = 0.0
    bias: tuple[float, float, float, float, float, float] = (0.0,) * 6
    drift_std: float = 0.0
    drift_torque_std: float | None = None  # None: drift_std for the torques too

    def __post_init__(self) -> None:
        if self.drift_torque_std is not None and self.drift_torque_std < 0:
            raise ConfigError(f"ft_noise.drift_torque_std: got {self.drift_torque_std!r}; expected >= 0")
        for name in ("force_std", "torque_std", "drift_std"):
            if getattr(self, name) < 0:
                raise ConfigError(f"ft_noise.{name}: got {getattr(self, name)!r}; expected >= 0")


@dataclass
class WrenchSensor:
    """Stateful F/T sensor model: call ``read`` with the true wrench and the time."""

    noise: WrenchNoise
    rng: np.random.Generator
    _drift: np.ndarray = field(default_factory=lambda: np.zeros(6))
    _t_last: float = 0.0

    def reset(self) -> None:
        self._drift[:] = 0.0
        self._t_last = 0.0

    def read(self, true_wrench: np.ndarray, t: float) -> np.ndarray:
        n = self.noise
        out = true_wrench + np.asarray(n.bias)
        if (n.drift_std > 0 or n.drift_torque_std) and t > self._t_last:
            tq = n.drift_std if n.drift_torque_std is None else n.drift_torque_std
            scale = np.array([n.drift_std] * 3 + [tq] * 3)
            self._drift += scale * np.sqrt(t - self._t_last) * self.rng.standard_normal(6)
            self._t_last = t
        out = out + self._drift
        if n.force_std > 0 or n.torque_std > 0:
            std = np.array([n.force_std] * 3 + [n.torque_std] * 3)
            out = out + std * self.rng.standard_normal(6)
        return out


def wrench_noise(spec, rng: np.random.Generator) -> WrenchNoise:
    """The wrist sensor's noise for a ``SensorSpec`` (its bias drawn from ``rng``)."""
    if spec.exact:
        return WrenchNoise()
    bias = np.concatenate([rng.normal(0, spec.ft_bias_force, 3), rng.normal(0, spec.ft_bias_torque, 3)])
    b6 = tuple(float(b) for b in bias)
    return WrenchNoise(spec.ft_force_std, spec.ft_torque_std, (b6[0], b6[1], b6[2], b6[3], b6[4], b6[5]),
                       spec.ft_drift_force,
                       spec.ft_drift_torque)


def noisy_depth(z: np.ndarray, fx: float, fy: float, cx: float, cy: float, spec,
                rng: np.random.Generator) -> np.ndarray:
    """A structured-light / stereo reading of the exact depth image ``z`` [m] (0 = nothing).

    Pixels on the far side of a depth jump over ``depth_edge_jump`` read nothing (the
    projector's shadow, mixed pixels), as do surfaces seen more than ``depth_grazing_deg``
    off their normal; the rest get noise of ``depth_std_1m * z^2`` and are quantised in
    disparity, to levels ``depth_step_1m * z^2`` apart.
    """
    z = z.astype(np.float32, copy=True)
    valid = z > 0
    missing = np.zeros_like(valid)
    at_jump = np.zeros_like(valid)  # beside a jump: its normal is not the surface's
    if spec.depth_edge_jump > 0:
        big = np.where(valid, z, np.float32(np.inf))
        for axis in (0, 1):
            with np.errstate(invalid="ignore"):  # inf - inf between two empty pixels
                d = np.diff(big, axis=axis)
            jump = np.abs(np.nan_to_num(d, nan=np.inf, posinf=np.inf, neginf=np.inf)) > spec.depth_edge_jump
            # The farther pixel of each jump is the one in the shadow.
            far_hi = jump & (d > 0)  # the later pixel is farther
            far_lo = jump & (d < 0)
            if axis == 0:
                missing[1:] |= far_hi
                missing[:-1] |= far_lo
                at_jump[1:] |= jump
                at_jump[:-1] |= jump
            else:
                missing[:, 1:] |= far_hi
                missing[:, :-1] |= far_lo
                at_jump[:, 1:] |= jump
                at_jump[:, :-1] |= jump
    if spec.depth_grazing_deg < 90:
        # The angle between the surface normal and the viewing ray from the depth
        # gradients: with P = z r(u, v), a = z / fx, b = z / fy and z_u, z_v the central
        # differences, n = (-z_u b, -a z_v, z_u b r_x + a z_v r_y + a b) and n . r = a b.
        h, w = z.shape
        rx = ((np.arange(w, dtype=np.float32) - cx) / fx)[None, :]
        ry = ((np.arange(h, dtype=np.float32) - cy) / fy)[:, None]
        zu = np.zeros_like(z)
        zv = np.zeros_like(z)
        zu[:, 1:-1] = 0.5 * (z[:, 2:] - z[:, :-2])
        zv[1:-1] = 0.5 * (z[2:] - z[:-2])
        a, b = z / np.float32(fx), z / np.float32(fy)
        nx, ny = zu * b, a * zv
        nz = nx * rx + ny * ry + a * b
        cos2 = (a * b) ** 2 / ((nx * nx + ny * ny + nz * nz) * (rx * rx + ry * ry + 1) + np.float32(1e-30))
        inner = np.zeros_like(valid)
        inner[1:-1, 1:-1] = True
        missing |= inner & ~at_jump & (cos2 < np.float32(np.cos(np.radians(spec.depth_grazing_deg)) ** 2))
    if spec.depth_std_1m > 0:
        z = z + rng.standard_normal(z.shape, dtype=np.float32) * np.float32(spec.depth_std_1m) * z * z
    if spec.depth_step_1m > 0:
        # Disparity (f b / z) in steps of the sub-pixel resolution: 1 / (step_1m z) steps,
        # rounded; the depth levels are then step_1m z^2 apart.
        k = np.float32(spec.depth_step_1m)
        steps = np.round(1.0 / (k * np.maximum(z, np.float32(1e-6))))
        z = np.where(steps > 0, 1.0 / (k * np.maximum(steps, 1.0)), 0.0)
    return np.where(valid & ~missing, z, 0.0).astype(np.float32)
