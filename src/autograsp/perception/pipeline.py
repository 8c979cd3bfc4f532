"""``Perceiver``: one call from the robot's sensors to a parsed scene.

It reads the camera's depth image, back-projects it with the calibrated intrinsics and
the pose the robot's kinematics give the camera, removes the points on the robot (its
sphere model placed by the measured joint angles, a margin wider) and on the cell's
fixed furniture that stands on the table (its walls and obstacles, as the cell's model
has them, ``furniture_margin`` wider), and parses the rest. It holds a
``RobotInterface``: nothing here can read object state.
"""

from __future__ import annotations

import time
from dataclasses import replace

import mujoco
import numpy as np

from autograsp.kinematics.chain import Chain
from autograsp.perception.clouds import View, depth_to_world, fuse
from autograsp.perception.low import find_low
from autograsp.perception.scene import ParseResult, SceneDescription, parse, refit
from autograsp.planning.sdf import ArmSpheres
from autograsp.world.furniture import furniture_boxes


class Perceiver:
    """Args:
        robot: the ``RobotInterface`` (its cameras and joint sensing).
        camera: the scene camera to look with.
        desc: the scene description.
        robot_margin: extra radius around the robot's spheres whose points are dropped [m].
        stride: use every ``stride``-th pixel in each direction (2: a quarter of the points,
            still ~2 mm apart on the table from the head camera).
        frames: depth frames averaged per view (the camera's temporal filter): noise of
            2.9 mm at the head camera's 1.2 m leaves a 1 cm brick 3 sigma above the
            table, and 4 frames halve it.
        furniture_margin: points this close to the cell's walls and obstacles are theirs
            [m] (the camera's calibration error and the mixed pixels along a wall's top:
            left in, a wall's top was the "crown" of a can against it, and the can was
            grasped above the wall).
        colour: read the colour image with each depth view too: flat objects that stand
            out from the table by colour are found where the depth cannot see them (a
            2 mm coin is under the head camera's depth noise; ``perception.low``).
    """

    def __init__(self, robot, camera: str = "head", desc: SceneDescription | None = None, robot_margin: float = 0.02,
                 stride: int = 2, frames: int = 4, colour: bool = True, furniture_margin: float = 0.01) -> None:
        self.robot, self.camera = robot, robot.camera(camera)
        self.desc = desc or SceneDescription()
        m = robot.cell.model
        cfg = robot.cell.robot
        self._kin = mujoco.MjData(m)
        self.chain = Chain(m, cfg.arm_joints, cfg.tcp_site)
        robot = {b for b in range(m.nbody) if m.body(b).name.startswith(("arm/", "hand/"))}
        self.spheres = ArmSpheres.from_model(m, self.chain, robot, min_radius=0.0, cover=True)
        self._base_local, self._base_radius = ArmSpheres.base_from_model(m, self.chain, robot, min_radius=0.0, cover=True)
        self.robot_margin = robot_margin
        if stride < 1:
            from autograsp.errors import ConfigError

            raise ConfigError(f"stride: got {stride}; expected an integer >= 1")
        self.stride = int(stride)
        self.refine_below = 400  # objects with fewer strided points are fitted on every pixel
        # ``min_points`` counts pixels: on every ``stride``-th one a cluster has 1/stride^2
        # of them (a 1 cm brick 1.2 m away, 18 strided points, was dropped as noise); the
        # small ones found are fitted again on every pixel (``_refine``).
        self._strided = replace(self.desc, min_points=max(4, -(-self.desc.min_points // self.stride**2)),
                                noise_points=min(self.desc.noise_points, max(4, -(-self.desc.min_points // self.stride**2))))
        if frames < 1:
            from autograsp.errors import ConfigError

            raise ConfigError(f"frames: got {frames}; expected an integer >= 1")
        self.frames = int(frames)
        self.colour = bool(colour)
        self.furniture_margin = float(furniture_margin)
        self._furniture = furniture_boxes(m)
        self._robot_now: tuple[np.ndarray, np.ndarray] | None = None

    def capture(self, camera: str | None = None) -> View:
        """Render one depth view from ``camera`` (default: the perceiver's) at the current state."""
        cam = self.camera if camera is None else self.robot.camera(camera)
        return View(cam.name, cam.depth(frames=self.frames), cam.intrinsics, cam.X_WC(), cam.max_depth,
                    rgb=cam.rgb() if self.colour else None)

    def scan(self, aims: list[tuple[float, float]], controller, settle_s: float = 1.0,
             camera: str | None = None) -> list[View]:
        """Point the head at each (pan, tilt) [rad] in turn, wait for it to come to rest
        (``controller`` holds the arm meanwhile), and capture a view; the head goes back
        to where it was. Feed the views to ``look_views``."""
        robot = self.robot
        if not robot.cell.robot.head_joints:
            from autograsp.errors import CommandError

            raise CommandError("scan: this robot has no head (robot.head: false)")
        start = robot.head_command()

        def turn(target) -> None:
            robot.set_head(*target)
            target = np.asarray(target, dtype=float)
            robot.run(controller, settle_s, until=lambda r: np.abs(r.head_q() - target).max() < 2e-3
                      and np.abs(r.head_qd()).max() < 1e-2)

        views = []
        for aim in aims:
            turn(aim)
            views.append(self.capture(camera))
        turn(start)
        return views

    def look(self, depth: np.ndarray | None = None) -> tuple[ParseResult, np.ndarray]:
        """Parse the current view (or a given depth image); returns the result and the depth."""
        t0 = time.perf_counter()
        if depth is None:
            view = self.capture()
        else:
            view = View(self.camera.name, np.asarray(depth), self.camera.intrinsics, self.camera.X_WC(),
                        self.camera.max_depth)
        if view.depth.ndim != 2:
            return ParseResult(None, [], np.zeros((0, 3)), f"depth image: shape {view.depth.shape}; expected (H, W)"), \
                view.depth
        result = self.look_views([view], _t0=t0)
        return result, view.depth

    def look_views(self, views: list[View], voxel: float | None = None, _t0: float | None = None) -> ParseResult:
        """Parse several depth views fused into one cloud (the head at several pan/tilt
        angles, the wrist camera, fixed cameras): each view is back-projected with the
        pose it was taken from, points on the robot are dropped, and overlaps are thinned
        to one point per ``voxel`` (default: 2 mm when there is more than one view).
        ``result.views`` holds the views with their pixel offsets (``View.mask`` gives an
        estimate's mask in each image)."""
        t0 = time.perf_counter() if _t0 is None else _t0
        if voxel is None and len(views) > 1:
            voxel = 0.002
        pts, pixels, placed = fuse(views, self.stride, voxel)
        if len(pts) == 0:
            return ParseResult(None, [], np.zeros((0, 3)), "depth image has no valid pixels (all zero or NaN)",
                               views=placed)
        self._robot_now = self._robot_spheres()  # (one reading for the whole parse: the refits and the low pass)
        try:
            return self._parse_views(pts, pixels, placed, t0)
        finally:
            self._robot_now = None

    def _parse_views(self, pts: np.ndarray, pixels: np.ndarray, placed: list[View], t0: float) -> ParseResult:
        keep = self._off_robot(pts) & self._off_furniture(pts)
        t_parse = time.perf_counter()
        result = parse(pts[keep], pixels[keep], self._strided)
        result.views = placed
        if self.stride > 1 and result.plane is not None:
            self._refine(result, placed)
        if result.plane is not None:  # what is too low for the segmentation's min_height
            # (may merge result's objects)
            low = find_low(result, placed, self.desc, keep=lambda p: self._off_robot(p) & self._off_furniture(p))
            result.objects = result.objects + low
        result.timings_ms["parse_and_fit"] = 1000 * (time.perf_counter() - t_parse)
        result.timings_ms["total_with_render"] = 1000 * (time.perf_counter() - t0)
        return result

    def _refine(self, result: ParseResult, views: list[View]) -> None:
        """Small objects have few strided pixels: fit them again on every pixel of their
        image region, in every view that saw them."""
        for k, obj in enumerate(result.objects):
            if len(obj.pixels) > self.refine_below:
                continue
            pts, pix = [], []
            for view in views:
                own = obj.pixels[view.owns(obj.pixels)] - view.offset
                if len(own) == 0:
                    continue
                H, W = view.shape
                v, u = np.divmod(own, W)
                v0, v1 = max(0, v.min() - self.stride), min(H, v.max() + self.stride + 1)
                u0, u1 = max(0, u.min() - self.stride), min(W, u.max() + self.stride + 1)
                p, px = depth_to_world(view, region=(v0, v1, u0, u1))
                on = self._off_robot(p) & self._off_furniture(p)
                pts.append(p[on])
                pix.append(px[on])
            if sum(len(p) for p in pts):
                plane = result.plane
                assert plane is not None  # _refine runs on results with a plane
                result.objects[k] = refit(obj, np.concatenate(pts), np.concatenate(pix), plane, self.desc)
        # What is still smaller than ``min_points`` pixels is no object: an obstacle.
        small = [o for o in result.objects if len(o.points) < self.desc.min_points]
        if small:
            result.objects = [o for o in result.objects if len(o.points) >= self.desc.min_points]
            result.obstacles = np.concatenate([result.obstacles.reshape(-1, 3), *(o.points for o in small)])
            result.rejected += [f"object of {len(o.points)} pixels at {np.round(o.pose.pos[:2], 3).tolist()}: "
                                f"below min_points {self.desc.min_points} (kept as obstacle)" for o in small]

    def _off_furniture(self, pts: np.ndarray) -> np.ndarray:
        """Points outside every wall and obstacle box of the cell, the margin wider."""
        keep = np.ones(len(pts), dtype=bool)
        for box in self._furniture:
            keep &= ~box.inside(pts, self.furniture_margin)
        return keep

    def _robot_spheres(self) -> tuple[np.ndarray, np.ndarray]:
        """The robot's spheres where its sensors have it now: centres and radii, the margin
        wider (its base where odometry has it: a mobile base moves)."""
        self.chain.set_base_from(self.robot.cell.model, self.robot.sensed_qpos(), self._kin)
        f = self.chain.fk(self.robot.arm_q(), frames=True)
        centres = np.concatenate([self.spheres.centres(f)[0], self._base_local @ self.chain.base_R.T + self.chain.base_p])
        return centres, np.concatenate([self.spheres.radius, self._base_radius]) + self.robot_margin

    def _off_robot(self, pts: np.ndarray) -> np.ndarray:
        """Points farther than the margin from every sphere of the robot (placed by the
        measured joint angles; its base link where the base is)."""
        centres, radius = self._robot_now if self._robot_now is not None else self._robot_spheres()
        keep = np.ones(len(pts), dtype=bool)
        lo, hi = centres.min(0) - radius.max(), centres.max(0) + radius.max()
        near = np.flatnonzero(np.all((pts > lo) & (pts < hi), 1))
        for chunk in np.array_split(near, max(1, len(near) // 20000)):
            d2 = np.sum((pts[chunk, None, :] - centres[None]) ** 2, axis=2)
            keep[chunk[np.any(d2 < radius**2, axis=1)]] = False
        return keep


