"""``autograsp bench calibration``: seed 003's calibration of its cell (§5.2), each fit with
its residual.

- **Vision to robot** (eqs. 11-13, Figs. 13-15, Table 8): ``n`` matt black 20 mm discs lie
  in a pattern at the robot's grasp spot on the belt. The robot touches each one (jogged
  over it, as an operator jogs a robot to a calibration pattern; it comes down with its
  fingers closed until its wrist feels the touch) and records where its kinematics put
  the tool (its sensed joints, not ground truth). The belt carries the pattern into the
  vision space, the top camera finds the discs (the depth mask's blobs, their centroids),
  and the seed's linear models are fitted: robot x = a I[v] + b, robot y = c I[u] - d
  (the image's u runs along the belt); the rotation offset e from a full 2-D affine fit.
  ``vision_robot_residual_mm``: the largest distance between a touch and the fit.
- **Pixel to mm** (eqs. 9-10): sqrt(pi D^2 / 4 / A_px) per disc, against the camera's
  true scale at the belt (its focal length and height), ``mm_per_px_error``.
- **Conveyor bed height** (Figs. 11-12): the robot touches the belt at ``n`` points across
  it and a second-degree polynomial in robot x is fitted; its residual.
- **Load-cell centre of gravity** (eqs. 5-8, Figs. 9-10, Tables 6-7): a 133.63 g disc at
  each pattern spot in the vision space, weighed by the four cells and imaged; the linear
  models I[u] = a coeff_y - b, I[v] = c coeff_x - d are fitted (this cell's image u runs
  along the belt, which is load-cell y); their residual in pixels and mm, and the weighing
  error.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

DEFAULT_N = 5
DISC_D = 0.02  # [m] seed 003's calibration discs: 20 mm, matt black, rubber bottoms
DISC_H = 0.005
WEIGHT_DISC = 0.13363  # [kg] seed 003's load-cell calibration disc
GOALS = {"vision_robot_residual_mm": "<= 0.5", "cog_residual_mm": "<= 0.6", "weight_error_g": "<= 0.1"}


def pattern(n: int, centre: tuple[float, float]) -> np.ndarray:
    """(n, 2) disc spots [m] around ``centre``: the centre, then a ring (seed 003 Fig. 13's
    five: the centre and four corners)."""
    pts = [centre]
    for k in range(n - 1):
        a = np.pi / 4 + 2 * np.pi * k / max(n - 1, 1)
        pts.append((centre[0] + 0.06 * np.cos(a), centre[1] + 0.08 * np.sin(a)))
    return np.array(pts[:n])


def _discs(spots: np.ndarray, mass: float) -> list:
    from autograsp.world.objects import ObjectSpec, PlacementHint

    return [ObjectSpec("cylinder", name=f"disc{i}", size=(DISC_D / 2, DISC_H), mass=mass, friction=1.2,
                       rgba=(0.05, 0.05, 0.05, 1.0), place=PlacementHint(x=float(x), y=float(y), yaw=0.0))
            for i, (x, y) in enumerate(spots)]


def blobs(mask_img: np.ndarray, min_px: int = 20) -> list[tuple[float, float, int]]:
    """The mask's blobs as (u, v) centroids [px] and areas [px], largest first."""
    from scipy import ndimage

    labels, n = ndimage.label(mask_img)
    out = []
    for k in range(1, n + 1):
        vv, uu = np.nonzero(labels == k)
        if len(uu) >= min_px:
            out.append((float(uu.mean()), float(vv.mean()), len(uu)))
    return sorted(out, key=lambda b: -b[2])


def vision_mask(sim, rng: np.random.Generator) -> np.ndarray:
    """Every blob over the belt (``scores.object_mask`` keeps the biggest only)."""
    from autograsp.bench.scores import object_mask

    scene = sim.world.scene
    noise = 0.0 if scene.sensors.exact else scene.sensors.depth_std_1m
    return object_mask(sim, scene.table.top_z, noise, rng, keep_all=True)


def _touch(robot, xy, top_z: float, above: float = 0.03) -> float:
    """Jog the closed hand over ``xy``, come down until the wrist feels the touch; the
    tool's z there [m] (its sensed kinematics). Back up after."""
    from autograsp.errors import AutograspError
    from autograsp.primitives.cartesian_motion import move_linear
    from autograsp.primitives.robot import ContactDetector
    from autograsp.spatial import Pose

    R = np.array([[-1.0, 0, 0], [0, 1, 0], [0, 0, -1]])  # straight down
    over = Pose.from_pos_mat(np.array([xy[0], xy[1], top_z + above]), R)
    out = move_linear(robot, over, speed=0.25)
    if not out.success:
        raise AutograspError(f"calibration: could not reach over ({xy[0]:.3f}, {xy[1]:.3f}): {out.reason}")
    robot.tare(settle=0.2, average=0.1)
    down = Pose.from_pos_mat(np.array([xy[0], xy[1], top_z - 0.05]), R)
    out = move_linear(robot, down, speed=0.02, guard=ContactDetector(robot, threshold=2.0), timeout=4.0)
    if out.success or not out.reason.startswith("contact"):
        raise AutograspError(f"calibration: no touch at ({xy[0]:.3f}, {xy[1]:.3f}): {out.reason or 'reached the target'}")
    z = float(robot.tcp().pos[2])
    move_linear(robot, over, speed=0.1)
    return z


def _fit(A: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    coef, *_ = np.linalg.lstsq(A, y, rcond=None)
    return coef, y - A @ coef


def run(n: int = DEFAULT_N, seed: int = 0, workers: int = 1, sensors: str = "realistic",
        progress: bool = True) -> tuple[dict, dict, list[dict]]:
    from autograsp.control.trajectory import JointTrajectory
    from autograsp.errors import ConfigError
    from autograsp.primitives.joint_motion import follow
    from autograsp.primitives.robot import Robot
    from autograsp.sim.robot import SimRobot
    from autograsp.sim.settle import settle
    from autograsp.sim.simulator import Simulator
    from autograsp.world.build import build_world
    from autograsp.world.scene import SensorSpec, benchmark_cell

    if n < 4:
        raise ConfigError(f"--n: got {n}; the calibration needs at least 4 discs (the fits have 3 unknowns)")
    t0 = time.perf_counter()
    base = replace(benchmark_cell(seed=seed), sensors=SensorSpec.named(sensors))
    c = base.conveyor
    assert c is not None
    top = base.table.top_z
    rng = np.random.default_rng([seed, 17])
    rows: list[dict] = []

    # Vision to robot, pixel to mm, bed height: the pattern at the robot's spot.
    spots = pattern(n, (c.x, c.robot_y))
    sim = Simulator(build_world(replace(base, objects=_discs(spots, 0.01))))
    try:
        robot = Robot(SimRobot(sim))
        settle(sim, robot.joint)
        robot.hand.close_with_force(10.0)
        robot.run(0.5)
        touched = []
        for xy in spots:
            z = _touch(robot, xy, top + DISC_H)
            p = robot.tcp().pos
            touched.append((float(p[0]), float(p[1]), z))
        bed = []
        for x in np.linspace(c.x - c.width / 2 + 0.03, c.x + c.width / 2 - 0.03, n):
            xy = (float(x), c.robot_y + 0.13)  # beside the pattern, on the bare belt
            bed.append((float(robot.tcp().pos[0]), _touch(robot, xy, top)))
        home = sim.world.home_qpos[sim.arm_qadr]
        follow(robot, JointTrajectory.through(np.array([robot.q(), home]), max_vel=0.8))
        sim.belt().move(c.transfer, robot.arm)
        sim.run(robot.arm, 0.2)
        found = blobs(vision_mask(sim, rng))[:n]
        cam = sim.camera("vision")
        true_scale = 1000 * float(cam.X_WC().pos[2] - top - DISC_H) / float(cam.intrinsics.fx)  # at the discs' tops
    finally:
        sim.close()
    if len(found) < n:
        raise ConfigError(f"calibration: the camera found {len(found)} of the {n} discs")
    # Match the blobs to the discs: the touches shifted by the transfer, in image order
    # (u along the belt = robot y, v across it = robot x); nearest by the rough scale.
    uv = np.array([(b[0], b[1]) for b in found])
    areas = np.array([b[2] for b in found], dtype=float)
    T = np.array(touched)
    order = _match(uv, T[:, :2], true_scale)
    uv, areas = uv[order], areas[order]
    mm_px = np.sqrt(np.pi * (1000 * DISC_D) ** 2 / 4 / areas)
    ones = np.ones(n)
    (a, b), rx = _fit(np.column_stack([uv[:, 1], ones]), T[:, 0])
    (cc, d), ry = _fit(np.column_stack([uv[:, 0], ones]), T[:, 1])
    aff, raff = _fit(np.column_stack([uv, ones]), T[:, :2])
    # The image's u axis in robot coordinates is (aff[0, 0], aff[0, 1]): robot +y turned by e.
    e = float(np.degrees(np.arctan2(-aff[0, 0], aff[0, 1])))
    resid_mm = 1000 * np.hypot(rx, ry)
    bx, bz = np.array(bed).T
    poly = np.polyfit(bx, bz, 2)
    bed_res = 1000 * (bz - np.polyval(poly, bx))
    for i in range(n):
        rows.append({"case": f"disc{i}", "robot_xyz": T[i].tolist(), "uv": uv[i].tolist(), "area_px": float(areas[i]),
                     "residual_mm": float(resid_mm[i])})

    # Load cells: one 133.63 g disc at a time, in the vision space.
    cog = []
    for i, xy in enumerate(pattern(n, (c.x, c.vision_y))):
        sim = Simulator(build_world(replace(base, objects=_discs(np.array([xy]), WEIGHT_DISC)[:1], seed=seed * 101 + i)))
        try:
            settle(sim, None)
            w = sim.belt().weights(samples=20)
            cx, cy = sim.belt().coefficients(w)
            bl = blobs(vision_mask(sim, rng))
        finally:
            sim.close()
        if not bl:
            raise ConfigError(f"calibration: the camera did not find the weight disc at {np.round(xy, 3).tolist()}")
        cog.append((cx, cy, bl[0][0], bl[0][1], float(w.sum())))
        rows.append({"case": f"weight{i}", "coeff_x": cx, "coeff_y": cy, "uv": [bl[0][0], bl[0][1]],
                     "weight_g": float(w.sum())})
    G_ = np.array(cog)
    (ga, gb), ru = _fit(np.column_stack([G_[:, 1], ones]), G_[:, 2])
    (gc, gd), rv = _fit(np.column_stack([G_[:, 0], ones]), G_[:, 3])
    cog_px = np.hypot(ru, rv)
    metrics = {
        "vision_robot_residual_mm": float(resid_mm.max()), "vision_robot_rms_mm": float(np.sqrt(np.mean(resid_mm ** 2))),
        "vision_robot_affine_residual_mm": float(1000 * np.hypot(raff[:, 0], raff[:, 1]).max()),
        "rotation_offset_deg": e,
        "mm_per_px": float(mm_px.mean()), "mm_per_px_true": true_scale,
        "mm_per_px_error": float(abs(mm_px.mean() - true_scale)),
        "bed_height_residual_mm": float(np.abs(bed_res).max()), "bed_height_poly": poly.tolist(),
        "cog_residual_px": float(cog_px.max()), "cog_residual_mm": float(cog_px.max() * mm_px.mean()),
        "weight_error_g": float(np.abs(G_[:, 4] - 1000 * WEIGHT_DISC).max()),
        "fit_vision_robot": {"a": float(a), "b": float(b), "c": float(cc), "d": float(-d)},
        "fit_load_cells": {"a": float(ga), "b": float(-gb), "c": float(gc), "d": float(-gd)},
        "wall_s": time.perf_counter() - t0,
    }
    settings = {"n": n, "seed": seed, "sensors": sensors, "disc_mm": 1000 * DISC_D, "weight_disc_g": 1000 * WEIGHT_DISC,
                "touch": "jogged over each disc, down at 2 cm/s until 2 N at the wrist, fingers closed"}
    return metrics, settings, rows


def _match(uv: np.ndarray, robot_xy: np.ndarray, scale_mm: float) -> np.ndarray:
    """For each touched disc, the index of its blob: the pattern's offsets from its first
    disc (robot x ~ image v, robot y ~ image u), matched greedily by distance."""
    du = (robot_xy[:, 1] - robot_xy[0, 1]) * 1000 / scale_mm
    dv = (robot_xy[:, 0] - robot_xy[0, 0]) * 1000 / scale_mm
    # The centre disc is the blob nearest the blobs' mean.
    c0 = int(np.argmin(np.linalg.norm(uv - uv.mean(axis=0), axis=1)))
    want = uv[c0] + np.column_stack([du, dv])
    left = list(range(len(uv)))
    out = []
    for w in want:
        j = min(left, key=lambda k: float(np.linalg.norm(uv[k] - w)))
        out.append(j)
        left.remove(j)
    return np.array(out)
