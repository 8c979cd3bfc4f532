"""RGB-D cameras: headless rendering, intrinsics, extrinsics, depth noise, point clouds.

Camera frame C follows the OpenCV convention (x right, y down, z forward); MuJoCo's
camera frame (x right, y up, z backward) is converted once in ``X_WC``.
Rendering is headless: ``MUJOCO_GL=egl`` (default here), ``osmesa`` as the fallback.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from autograsp.errors import UnknownNameError
from autograsp.spatial import Pose

MJ_TO_CV = np.diag([1.0, -1.0, -1.0])


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics [px]; pixel centres at integer coordinates."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    @classmethod
    def from_fovy(cls, width: int, height: int, fovy_deg: float) -> Intrinsics:
        fy = (height / 2) / np.tan(np.deg2rad(fovy_deg) / 2)
        return cls(width, height, fy, fy, (width - 1) / 2, (height - 1) / 2)

    @property
    def K(self) -> np.ndarray:
        return np.array([[self.fx, 0, self.cx], [0, self.fy, self.cy], [0, 0, 1.0]])

    def project(self, points_C: np.ndarray) -> np.ndarray:
        """(N, 3) camera-frame points [m] -> (N, 2) pixel coordinates (u, v)."""
        p = np.atleast_2d(points_C)
        return np.stack([self.fx * p[:, 0] / p[:, 2] + self.cx, self.fy * p[:, 1] / p[:, 2] + self.cy], axis=1)


def depth_to_points(depth: np.ndarray, K: Intrinsics, max_depth: float = np.inf) -> tuple[np.ndarray, np.ndarray]:
    """Back-project a metric depth image.

    Args:
        depth: (H, W) depth along the optical axis [m]; 0, NaN or > max_depth are invalid.
        K: the camera's intrinsics.
        max_depth: largest valid depth [m].

    Returns:
        (N, 3) points in the camera frame C [m] and the (H, W) bool mask of valid pixels.
    """
    h, w = depth.shape
    valid = np.isfinite(depth) & (depth > 0) & (depth < max_depth)
    v, u = np.nonzero(valid)
    z = depth[v, u]
    pts = np.stack([(u - K.cx) * z / K.fx, (v - K.cy) * z / K.fy, z], axis=1)
    return pts, valid


class Camera:
    """One named camera of a simulator; renders RGB and metric depth.

    Args:
        sim: the simulator whose state is rendered.
        name: the scene's camera name ("head", "wrist", "top", or a user's).
        depth_noise: axial depth noise std at 1 m [m], scaled by depth squared.
        rng: generator for the depth noise.
    """

    def __init__(self, sim, name: str, width: int, height: int, fovy: float | None,
                 depth_noise: float, rng: np.random.Generator) -> None:
        cams = sim.world.cameras
        if name not in cams:
            raise UnknownNameError(f"camera {name!r} is not in the scene; it has {', '.join(cams) or 'none'}")
        self.sim, self.name, self.mj_name = sim, name, cams[name]
        self.cam_id = mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_CAMERA, self.mj_name)
        self.width, self.height = width, height
        self.depth_noise, self.rng = depth_noise, rng
        fov = float(sim.model.cam_fovy[self.cam_id]) if fovy is None else fovy
        self.intrinsics = Intrinsics.from_fovy(width, height, fov)
        self.max_depth = 0.99 * sim.model.vis.map.zfar * sim.model.stat.extent

    def X_WC(self) -> Pose:
        """Pose of the (OpenCV) camera frame in the world, at the current state."""
        d = self.sim.data
        R = d.cam_xmat[self.cam_id].reshape(3, 3) @ MJ_TO_CV
        return Pose.from_pos_mat(d.cam_xpos[self.cam_id], R)

    def rgb(self) -> np.ndarray:
        """(H, W, 3) uint8 image."""
        r = self.sim.renderer(self.width, self.height)
        r.disable_depth_rendering()
        r.update_scene(self.sim.data, self.cam_id, scene_option=self.sim.scene_option)
        return r.render().copy()

    def depth(self, exact: bool = False) -> np.ndarray:
        """(H, W) float32 depth along the optical axis [m]; invalid pixels are 0. With the
        camera's ``depth_noise`` unless ``exact`` (the robot's sensor model is
        ``sim.robot.RobotCamera``)."""
        r = self.sim.renderer(self.width, self.height)
        r.enable_depth_rendering()
        r.update_scene(self.sim.data, self.cam_id, scene_option=self.sim.scene_option)
        z = r.render().astype(np.float32)
        r.disable_depth_rendering()
        z[z >= self.max_depth] = 0.0
        if self.depth_noise and not exact:
            noise = self.rng.standard_normal(z.shape).astype(np.float32) * (self.depth_noise * z * z)
            z = np.where(z > 0, z + noise, 0.0).astype(np.float32)
        return z

    def point_cloud(self, depth: np.ndarray | None = None, frame: str = "world") -> np.ndarray:
        """(N, 3) points [m] in the world frame ("world") or camera frame ("camera")."""
        depth = self.depth() if depth is None else depth
        pts, _ = depth_to_points(depth, self.intrinsics, self.max_depth)
        if frame == "camera":
            return pts
        if frame != "world":
            raise UnknownNameError(f"frame: unknown frame {frame!r}; known frames are world, camera")
        X = self.X_WC()
        return pts @ X.rotation.T + X.pos
