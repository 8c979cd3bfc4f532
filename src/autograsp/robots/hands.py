"""What a hand is like, asked of the hand: its preshapes and the shape it takes in each.

``preshape_command`` is the one place that says how a hand forms a preshape ("open",
"span", "pinch", "pinch_narrow"): the finger commands and the spread. ``hand_spheres``
settles the hand alone (its own MJCF, no arm, gravity off) into a preshape and returns
its collision geometry as spheres in the tcp frame with the posture it took; it is
computed once per hand and preshape. Nothing here needs a simulator of the world.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import mujoco
import numpy as np

from autograsp.errors import ConfigError
from autograsp.robots.config import HAND_FILES, HandConfig
from autograsp.spatial import box_corners, solid_spheres

PRESHAPES = ("open", "span", "pinch", "pinch_narrow")


@dataclass(frozen=True)
class Preshape:
    """Finger actuator commands and the spread (None: the hand has no spread)."""

    ctrl: tuple[float, ...]
    spread: float | None


def preshape_command(hand: HandConfig, name: str) -> Preshape:
    """How ``hand`` forms preshape ``name``.

    open: the fingers open for a grasp; span: bent back as far as they go (a low object
    wider than the opening); pinch: the two side fingers turned to face each other, the
    thumb curled away; pinch_narrow: the same with their pads closer.
    """
    if name not in PRESHAPES:
        raise ConfigError(f"preshape: got {name!r}; allowed: {', '.join(PRESHAPES)}")
    spread = 0.0 if hand.spread_actuator else None
    if name == "open":
        return Preshape(tuple(hand.open_ctrl), spread)
    if name == "span":
        if hand.span_ctrl is None:
            raise ConfigError(f"span: the {hand.kind} hand has no span preshape (HandConfig.span_ctrl)")
        return Preshape(tuple(hand.span_ctrl), spread)
    if hand.pinch_spread is None or hand.spread_actuator is None or hand.pinch_thumb is None:
        raise ConfigError(f"{name}: the {hand.kind} hand has no pinch (HandConfig.pinch_spread)")
    ctrl = list(hand.open_ctrl)
    # The thumb curls up out of the way: open, its tip is the lowest point of a slightly
    # tilted hand, and a poke stopped on it short of the table.
    ctrl[hand.thumb] = hand.pinch_thumb
    if name == "pinch_narrow":
        for k in range(len(ctrl)):
            if k != hand.thumb:
                ctrl[k] = hand.pinch_narrow_ctrl
    return Preshape(tuple(ctrl), hand.pinch_spread)


@dataclass(frozen=True)
class HandShape:
    """The hand in a preshape: spheres covering its collision geoms, in the tcp frame, and
    its posture (``HandConfig.joints``, then the spread)."""

    centres: np.ndarray  # (S, 3) [m]
    radii: np.ndarray  # (S,) [m]
    posture: np.ndarray


def _local(name: str) -> str:
    """A robot name without the prefix the hand was attached under ("hand/f1" -> "f1")."""
    return name.split("/", 1)[1] if "/" in name else name


def _posture_adr(m: mujoco.MjModel, hand: HandConfig) -> np.ndarray:
    """qpos addresses of the hand's posture in its own model: ``HandConfig.joints``, then
    its other joints (the spread), as ``RobotInterface.hand_posture`` orders them."""
    fingers = [m.joint(_local(j)).qposadr[0] for j in hand.joints]
    others = [m.jnt_qposadr[j] for j in range(m.njnt) if m.jnt_qposadr[j] not in fingers]
    return np.array(fingers + others, dtype=int)


@functools.lru_cache(maxsize=32)
def hand_spheres(hand: HandConfig, preshape: str = "open", settle_s: float = 3.0) -> HandShape:
    """The hand alone settled into ``preshape`` (at most ``settle_s``: the spread takes
    1.5 s to turn the fingers for a pinch, and spheres of a half-turned hand missed a
    finger in a bin's wall), as spheres in the tcp frame."""
    if hand.kind not in HAND_FILES:
        raise ConfigError(f"hand: no model of a {hand.kind!r} hand; known: {', '.join(HAND_FILES)}")
    cmd = preshape_command(hand, preshape)
    spec = mujoco.MjSpec.from_file(str(HAND_FILES[hand.kind]))
    spec.option.gravity = [0.0, 0.0, 0.0]
    m = spec.compile()
    d = mujoco.MjData(m)
    acts = [m.actuator(_local(a)).id for a in hand.actuators]
    d.ctrl[acts] = cmd.ctrl
    if cmd.spread is not None and hand.spread_actuator:
        d.ctrl[m.actuator(_local(hand.spread_actuator)).id] = cmd.spread
    adr = _posture_adr(m, hand)
    last = d.qpos[adr].copy()
    block = max(1, int(round(0.05 / m.opt.timestep)))
    for _ in range(int(settle_s / (block * m.opt.timestep))):
        mujoco.mj_step(m, d, block)
        q = d.qpos[adr].copy()
        if d.time > 0.2 and float(np.max(np.abs(q - last))) < 1e-3:
            break
        last = q
    mujoco.mj_kinematics(m, d)
    tcp = m.site(_local(hand.tcp_site)).id
    R_WT, p_WT = d.site_xmat[tcp].reshape(3, 3), d.site_xpos[tcp]
    centres, radii = [], []
    for g in range(m.ngeom):
        if int(m.geom_bodyid[g]) == 0 or not m.geom_contype[g]:
            continue
        R, p = d.geom_xmat[g].reshape(3, 3), d.geom_xpos[g]
        t, size = int(m.geom_type[g]), m.geom_size[g]
        if t == mujoco.mjtGeom.mjGEOM_SPHERE:
            pts, r = [p], size[0]
        elif t == mujoco.mjtGeom.mjGEOM_CAPSULE:
            n = max(2, int(np.ceil(2 * size[1] / size[0])) + 1)
            pts, r = [p + R[:, 2] * s for s in np.linspace(-size[1], size[1], n)], size[0]
        else:  # boxes, cylinders: cut across their largest extents (``spatial.solid_spheres``)
            kind = "box" if t == mujoco.mjtGeom.mjGEOM_BOX else "cylinder"
            local, r = solid_spheres(kind, size if kind == "box" else size[:2])
            pts = list(p + local @ R.T)
        for q in pts:
            centres.append(R_WT.T @ (q - p_WT))
            radii.append(float(r))
    shape = HandShape(np.array(centres), np.array(radii), d.qpos[adr].copy())
    for a in (shape.centres, shape.radii, shape.posture):
        a.flags.writeable = False
    return shape


@functools.lru_cache(maxsize=8)
def _hand_alone(hand: HandConfig) -> tuple[mujoco.MjModel, mujoco.MjData, np.ndarray, tuple[tuple[int, ...], ...], int]:
    """The hand's own MJCF compiled alone; the qpos addresses of its posture (as
    ``hand_spheres``'s); per finger, the box geoms on the body of its distal tactile site
    (its fingertip pads); the tcp site."""
    m = mujoco.MjSpec.from_file(str(HAND_FILES[hand.kind])).compile()
    pads = []
    for _, tip in hand.touch_sensors:
        body = int(m.site(_local(tip)).bodyid[0])
        pads.append(tuple(g for g in range(m.ngeom) if int(m.geom_bodyid[g]) == body
                          and int(m.geom_type[g]) == mujoco.mjtGeom.mjGEOM_BOX and m.geom_contype[g]))
    return m, mujoco.MjData(m), _posture_adr(m, hand), tuple(pads), m.site(_local(hand.tcp_site)).id


def tip_pad_corners(hand: HandConfig, posture: np.ndarray) -> np.ndarray:
    """The corners of each finger's fingertip pads (the boxes beside its distal tactile
    site) in the tcp frame, with the hand in ``posture`` (``RobotInterface.hand_posture``:
    the encoders): (fingers, 8 x pads, 3) [m]. The hand's kinematics from its MJCF, as the
    hand's own controller would have them."""
    if hand.kind not in HAND_FILES or not hand.touch_sensors:
        raise ConfigError(f"hand: the {hand.kind!r} hand has no fingertip pads (HandConfig.touch_sensors)")
    m, d, adr, pads, tcp = _hand_alone(hand)
    d.qpos[:] = 0.0
    d.qpos[adr[:len(posture)]] = posture
    mujoco.mj_kinematics(m, d)
    R_WT, p_WT = d.site_xmat[tcp].reshape(3, 3), d.site_xpos[tcp]
    out = []
    for geoms in pads:
        pts = [box_corners(d.geom_xpos[g], d.geom_xmat[g].reshape(3, 3), m.geom_size[g]) for g in geoms]
        out.append((np.vstack(pts) - p_WT) @ R_WT)
    return np.array(out)
