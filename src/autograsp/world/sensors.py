"""The robot's sensors as a scene sets them: ``realistic`` (the default: the noise of
real ones, modelled in ``autograsp.sim.sensors`` and ``autograsp.sim.robot``) or ``exact``."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from autograsp.errors import ConfigError

__all__ = ["SENSOR_MODES", "SensorSpec"]

SENSOR_MODES = ("realistic", "exact")


@dataclass(frozen=True)
class SensorSpec:
    """The robot's sensors: ``realistic`` (the default) adds the noise of real ones,
    ``exact`` reads the simulation as it is. Each level is the standard deviation of one
    reading unless it says otherwise; every draw is seeded by the scene's seed.

    Attributes:
        mode: "realistic" or "exact" (every level below is then ignored: all zero).
        depth_std_1m: axial depth noise at 1 m [m], growing with depth squared (a
            structured-light or stereo sensor's disparity error; about 2 mm at 1 m).
        depth_step_1m: depth quantisation at 1 m [m], growing with depth squared (the
            disparity's sub-pixel step).
        depth_edge_jump: pixels beside a depth jump larger than this [m] read nothing
            (the projector's shadow and mixed pixels at object edges).
        depth_grazing_deg: pixels of a surface seen at more than this angle from its
            normal [deg] read nothing.
        rgb_std: the colour image's noise per channel [levels of 255] (a colour camera's
            shot and read noise at indoor light).
        ft_force_std, ft_torque_std: the wrist sensor's white noise [N, N m].
        ft_bias_force, ft_bias_torque: spread of its bias, drawn once per run [N, N m].
        ft_drift_force, ft_drift_torque: its random-walk drift [N/sqrt(s), N m/sqrt(s)].
        encoder_resolution: the joint encoders' step [rad] (arm, head, base wheels).
        tendon_std: noise of the finger tendon positions [rad] (gripper: finger joint [m] x 0.01).
        knuckle_std: noise of the knuckle torque gauges [N m].
        touch_std: noise of the tactile pads [N] (they read no less than 0).
        odometry_drift: base position error per metre driven [m/m].
        odometry_yaw_drift_deg: base heading error per metre driven [deg/m].
        camera_pos_std, camera_rot_std_deg: the extrinsic calibration's error, drawn once
            per run [m, deg] (the camera's pose comes from the kinematics and this calibration).
    """

    mode: str = "realistic"
    depth_std_1m: float = 0.002
    depth_step_1m: float = 0.0005
    depth_edge_jump: float = 0.03
    depth_grazing_deg: float = 85.0
    rgb_std: float = 3.0
    ft_force_std: float = 0.1
    ft_torque_std: float = 0.005
    ft_bias_force: float = 0.5
    ft_bias_torque: float = 0.02
    ft_drift_force: float = 0.05
    ft_drift_torque: float = 0.0025
    encoder_resolution: float = 2.4e-5
    tendon_std: float = 0.002
    knuckle_std: float = 0.002
    touch_std: float = 0.02
    odometry_drift: float = 0.01
    odometry_yaw_drift_deg: float = 0.5
    camera_pos_std: float = 0.0005
    camera_rot_std_deg: float = 0.05

    def __post_init__(self) -> None:
        if self.mode not in SENSOR_MODES:
            raise ConfigError(f"sensors.mode: got {self.mode!r}; allowed: {', '.join(SENSOR_MODES)}")
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if f.name != "mode" and not (isinstance(v, int | float) and math.isfinite(v) and v >= 0):
                raise ConfigError(f"sensors.{f.name}: got {v!r}; expected a number >= 0")
        if self.depth_grazing_deg > 90:
            raise ConfigError(f"sensors.depth_grazing_deg: got {self.depth_grazing_deg!r}; allowed is 0-90 deg")

    @property
    def exact(self) -> bool:
        return self.mode == "exact"

    @classmethod
    def named(cls, mode: str) -> SensorSpec:
        """The default realistic sensors, or exact ones; a bad name lists the allowed."""
        if mode not in SENSOR_MODES:
            raise ConfigError(f"--sensors: got {mode!r}; allowed: {', '.join(SENSOR_MODES)}")
        return cls(mode=mode)
