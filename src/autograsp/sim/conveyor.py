"""The benchmarking cell's conveyor at run time (seed 003 §3, §5.2): the belt's stepper
moves, the through-beam and the four load cells.

The belt is a body on a slide joint whose speed is set after every physics step (0 while
stopped: a stepper's holding torque) and its position put back, so that its top stays where it is while what lies on it
is carried by friction (an endless belt). Its travel is counted in motor steps
(``ConveyorSpec.step``), as the seed's microcontroller counts them: a move is a
trapezoidal speed profile to a whole number of steps. An object that slips on the belt
(starting, stopping) ends where friction left it: that is the conveyor's own
translational error (seed 003 Table 5).

``feed`` is the seed's centring (eq. 14): run the belt toward the robot until the beams
(a light curtain: any of them) are interrupted (step ``N_i``) and then resumes (``N_s``), and stop it after
``N_mid - (N_s - N_i) / 2`` more steps, ``N_mid`` the steps from the beam to the image
centre. ``weights`` reads the load cells (grams, each with its own noise), and ``cog``
turns four readings into the seed's ratio coefficients (eqs. 7-8).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from autograsp.errors import PlacementError
from autograsp.world.conveyor import BELT_BODY, BELT_JOINT, ConveyorSpec

G = 9.81


@dataclass(frozen=True)
class Feed:
    """What the beam saw while centring: the steps where it was interrupted and resumed,
    the object's length along the belt they give [m], and the steps moved after."""

    n_i: int
    n_s: int
    length: float
    n_step: int


class Conveyor:
    def __init__(self, sim) -> None:
        m = sim.model
        self.sim = sim
        self.spec: ConveyorSpec = sim.world.scene.conveyor
        jid = m.joint(BELT_JOINT).id
        self.qadr, self.dadr = int(m.jnt_qposadr[jid]), int(m.jnt_dofadr[jid])
        self.body = m.body(BELT_BODY).id
        frame = m.body("conveyor_frame").id
        self.geoms = frozenset(g for g in range(m.ngeom) if m.geom_bodyid[g] in (self.body, frame))
        self._beams = []
        for k in range(len(self.spec.beam_heights)):
            e, r = m.site(f"beam_emitter{k}").pos.copy(), m.site(f"beam_receiver{k}").pos.copy()
            self._beams.append((e, (r - e) / np.linalg.norm(r - e), float(np.linalg.norm(r - e))))
        self._gid = np.array([-1], dtype=np.int32)
        self.travel = 0.0  # [m] the belt's travel so far (+: toward +y)
        self.v = 0.0  # [m/s] its speed now
        self.rng = np.random.default_rng([sim.world.scene.seed, 7])

    # --- the belt ------------------------------------------------------------------------
    def after_step(self) -> None:
        """Called by the simulator after every physics step: the belt's top back where it
        was, its speed the commanded one (0: held still whatever pushes on it)."""
        d = self.sim.data
        self.travel += self.v * self.sim.dt
        d.qpos[self.qadr] = 0.0
        d.qvel[self.dadr] = self.v

    def _set(self, v: float) -> None:
        self.v = v
        self.sim.data.qvel[self.dadr] = v

    @property
    def steps(self) -> int:
        """The belt's position in motor steps."""
        return round(self.travel / self.spec.step)

    def move(self, distance: float, controller=None) -> None:
        """Move the belt ``distance`` [m] (rounded to whole steps; +: toward +y) with the
        spec's speed and acceleration, the robot held by ``controller``."""
        self._run(self.travel + round(distance / self.spec.step) * self.spec.step, controller)

    def _run(self, target: float, controller, watch: Callable[[], float | None] | None = None,
             max_s: float = 30.0) -> bool:
        """Drive the belt to the travel ``target`` [m] on a trapezoidal profile; ``watch()``,
        called after every step, may return a new target. Whether it got there."""
        c, sim = self.spec, self.sim
        dt, a = sim.dt, c.accel
        arrived = False
        for _ in range(int(max_s / dt)):
            rem = target - self.travel
            if abs(rem) < 1e-9 and abs(self.v) <= a * dt:
                arrived = True
                break
            vmax = min(c.speed, math.sqrt(2 * a * abs(rem)), abs(rem) / dt)
            self._set(float(np.clip(math.copysign(vmax, rem), self.v - a * dt, self.v + a * dt)))
            sim.step(controller)
            if watch is not None:
                new = watch()
                if new is not None:
                    target = new
        self._set(0.0)
        self.sim.data.qpos[self.qadr] = 0.0
        return arrived

    # --- the beam ------------------------------------------------------------------------
    def beam_broken(self) -> bool:
        """Whether anything but the belt and the cell's fixed parts interrupts a beam."""
        m, d = self.sim.model, self.sim.data
        for p, u, n in self._beams:
            dist = mujoco.mj_ray(m, d, p, u, None, 0, self.body, self._gid)
            if 0 <= dist <= n:
                return True
        return False

    def feed(self, controller=None) -> Feed:
        """Centre the object under the vision camera with the beam (seed 003 eq. 14), the
        belt running toward the robot.

        Raises:
            PlacementError: the beam never saw the object, or never saw it pass."""
        c = self.spec
        if self.beam_broken():
            raise PlacementError("conveyor: the beam is interrupted before the belt moved (an object lies across it)")
        start, step = self.travel, c.step
        n_mid = round((c.beam_y - c.vision_y) / step)
        seen: dict[str, int] = {}

        def watch() -> float | None:
            n = round((start - self.travel) / step)
            broken = self.beam_broken()
            if "n_i" not in seen:
                if broken:
                    seen["n_i"] = n
            elif "n_s" not in seen and not broken:
                seen["n_s"] = n
                seen["n_step"] = n_mid - (n - seen["n_i"]) // 2
                return start - (n + seen["n_step"]) * step
            return None

        far = c.y_range[1] - c.vision_y + 0.3
        self._run(start - round(far / step) * step, controller, watch)
        if "n_i" not in seen:
            raise PlacementError(f"conveyor: the beam never saw the object in {far:.2f} m of belt travel "
                                 f"(it is lower than the lowest beam, {min(c.beam_heights) * 1000:.0f} mm, or not on the belt)")
        if "n_s" not in seen:
            raise PlacementError("conveyor: the beam stayed interrupted; the object did not pass it")
        return Feed(seen["n_i"], seen["n_s"], (seen["n_s"] - seen["n_i"]) * step, seen["n_step"])

    # --- the load cells --------------------------------------------------------------------
    def weights(self, samples: int = 10, controller=None) -> np.ndarray:
        """The four load cells' readings [g] (RF, RR, LF, LR), each the mean of ``samples``
        readings one physics step apart, each reading with the cell's own noise. The belt
        rests on them as a rigid plate on four equal springs: a load F at (x, y) puts
        F/4 (1 + dx x_i / a^2 + dy y_i / b^2) on cell i at (x_i, y_i) from the plate's
        centre, a and b its half sizes. Tared: the belt's own weight is not in them."""
        c, sim = self.spec, self.sim
        cells = c.load_cells
        mid = cells.mean(axis=0)
        half = np.abs(cells[0] - mid)
        acc = np.zeros(4)
        for k in range(samples):
            if k:
                sim.step(controller)
            acc += self._load(cells - mid, mid, half) + self.rng.standard_normal(4) * c.load_cell_noise
        return acc / samples

    def _load(self, rel: np.ndarray, mid: np.ndarray, half: np.ndarray) -> np.ndarray:
        m, d = self.sim.model, self.sim.data
        out = np.zeros(4)
        f6 = np.zeros(6)
        for i in range(d.ncon):
            con = d.contact[i]
            if con.geom1 not in self.geoms and con.geom2 not in self.geoms:
                continue
            mujoco.mj_contactForce(m, d, i, f6)
            fz = abs(float(con.frame.reshape(3, 3).T[2] @ f6[:3]))
            dx, dy = con.pos[:2] - mid
            out += fz / 4 * (1 + dx * rel[:, 0] / half[0] ** 2 + dy * rel[:, 1] / half[1] ** 2)
        return out / G * 1000.0

    @staticmethod
    def coefficients(w: np.ndarray) -> tuple[float, float]:
        """Seed 003's ratio coefficients (eqs. 7-8): coeffx = (RF + RR) / total, coeffy =
        (RF + LF) / total, from the readings (RF, RR, LF, LR)."""
        total = float(np.sum(w))
        if total <= 0:
            raise ValueError("load cells: nothing on the belt (total weight <= 0)")
        return float((w[0] + w[1]) / total), float((w[0] + w[2]) / total)
