"""``Perceiver``: one call from the robot's sensors to a parsed scene.

It renders the camera's depth image, back-projects it with the calibrated intrinsics and
pose, removes the points on the robot (its sphere model placed by the measured joint
angles, a margin wider) and parses the rest. Nothing here reads object state from the
simulator.
"""

from __future__ import annotations

import time

import numpy as np

from autograsp.kinematics.chain import Chain
from autograsp.perception.scene import ParseResult, SceneDescription, parse, refit
from autograsp.planning.sdf import ArmSpheres
from autograsp.sim.camera import depth_to_points
from autograsp.spatial import Pose


class Perceiver:
    """Args:
        sim: the simulator (its cameras and the robot's joint sensing).
        camera: the scene camera to look with.
        desc: the scene description.
        robot_margin: extra radius around the robot's spheres whose points are dropped [m].
        stride: use every ``stride``-th pixel in each direction (2: a quarter of the points,
            still ~2 mm apart on the table from the head camera).
    """

    def __init__(self, sim, camera: str = "head", desc: SceneDescription | None = None, robot_margin: float = 0.02,
                 stride: int = 2) -> None:
        self.sim, self.camera = sim, sim.camera(camera)
        self.desc = desc or SceneDescription()
        m = sim.model
        cfg = sim.world.robot
        self.chain = Chain(m, cfg.arm_joints, cfg.tcp_site, sim.data)
        robot = {b for b in range(m.nbody) if m.body(b).name.startswith(("arm/", "hand/"))}
        self.spheres = ArmSpheres.from_model(m, self.chain, robot, min_radius=0.0)
        self.robot_margin = robot_margin
        if stride < 1:
            from autograsp.errors import ConfigError

            raise ConfigError(f"stride: got {stride}; expected an integer >= 1")
        self.stride = int(stride)
        self.refine_below = 400  # objects with fewer strided points are fitted on every pixel

    def look(self, depth: np.ndarray | None = None) -> tuple[ParseResult, np.ndarray]:
        """Parse the current view (or a given depth image); returns the result and the depth."""
        t0 = time.perf_counter()
        depth = self.camera.depth() if depth is None else np.asarray(depth)
        if depth.ndim != 2:
            return ParseResult(None, [], np.zeros((0, 3)), f"depth image: shape {depth.shape}; expected (H, W)"), depth
        t_render = time.perf_counter()
        sub = np.zeros_like(depth)
        sub[:: self.stride, :: self.stride] = depth[:: self.stride, :: self.stride]
        pts_C, valid = depth_to_points(sub, self.camera.intrinsics, self.camera.max_depth)
        if len(pts_C) == 0:
            return ParseResult(None, [], np.zeros((0, 3)), "depth image has no valid pixels (all zero or NaN)"), depth
        X = self.camera.X_WC()
        pts = pts_C @ X.rotation.T + X.pos
        pixels = np.flatnonzero(valid.reshape(-1))
        keep = self._off_robot(pts)
        t_parse = time.perf_counter()
        result = parse(pts[keep], pixels[keep], self.desc)
        if self.stride > 1 and result.plane is not None:
            self._refine(result, depth, X)
        result.timings_ms["parse_and_fit"] = 1000 * (time.perf_counter() - t_parse)
        result.timings_ms["render"] = 1000 * (t_render - t0)
        result.timings_ms["total_with_render"] = 1000 * (time.perf_counter() - t0)
        return result, depth

    def _refine(self, result: ParseResult, depth: np.ndarray, X) -> None:
        """Small objects have few strided pixels: fit them again on every pixel of their
        image region."""
        H, W = depth.shape
        K = self.camera.intrinsics
        for k, obj in enumerate(result.objects):
            if obj.shape == "unknown" or len(obj.pixels) > self.refine_below:
                continue
            v, u = np.divmod(obj.pixels, W)
            v0, v1 = max(0, v.min() - self.stride), min(H, v.max() + self.stride + 1)
            u0, u1 = max(0, u.min() - self.stride), min(W, u.max() + self.stride + 1)
            z = depth[v0:v1, u0:u1]
            vv, uu = np.nonzero((z > 0) & np.isfinite(z))
            if len(vv) == 0:
                continue
            zz = z[vv, uu]
            pc = np.stack([(uu + u0 - K.cx) * zz / K.fx, (vv + v0 - K.cy) * zz / K.fy, zz], 1)
            pw = pc @ X.rotation.T + X.pos
            result.objects[k] = refit(obj, pw, (vv + v0) * W + uu + u0, result.plane, self.desc)

    def _off_robot(self, pts: np.ndarray) -> np.ndarray:
        """Points farther than the margin from every sphere of the robot (placed by the
        measured joint angles)."""
        d, b = self.sim.data, self.chain._base_body  # the base may have moved (mobile base)
        self.chain.set_base(Pose.from_pos_mat(d.xpos[b], d.xmat[b].reshape(3, 3)))
        f = self.chain.fk(self.sim.arm_q(), frames=True)
        centres = self.spheres.centres(f)[0]
        radius = self.spheres.radius + self.robot_margin
        keep = np.ones(len(pts), dtype=bool)
        lo, hi = centres.min(0) - radius.max(), centres.max(0) + radius.max()
        near = np.flatnonzero(np.all((pts > lo) & (pts < hi), 1))
        for chunk in np.array_split(near, max(1, len(near) // 20000)):
            d2 = np.sum((pts[chunk, None, :] - centres[None]) ** 2, axis=2)
            keep[chunk[np.any(d2 < radius**2, axis=1)]] = False
        return keep

