"""The cell's fixed furniture that stands on the table, as its model holds it: the walls
and obstacles ``world.build`` adds (box geoms named "wall..." and "obstacle_..."). The
perception leaves their points out (what it sees there is theirs, not an object's) and
the grasp collision filter gets them back exactly, as points on their faces."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np


@dataclass(frozen=True)
class Box:
    centre: np.ndarray  # (3,) [m]
    rotation: np.ndarray  # (3, 3) box frame in the world
    half: np.ndarray  # (3,) half extents [m]

    def inside(self, P: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """Which points lie in the box, ``margin`` wider on every side."""
        local = np.abs((np.atleast_2d(P) - self.centre) @ self.rotation)
        return np.all(local <= self.half + margin, axis=1)

    def surface(self, step: float) -> np.ndarray:
        """Points on the box's faces about ``step`` apart [m] (its edges and corners included)."""
        axes = [np.linspace(-h, h, max(2, int(np.ceil(2 * h / step)) + 1)) for h in self.half]
        faces = []
        for k in range(3):
            i, j = [a for a in range(3) if a != k]
            u, v = np.meshgrid(axes[i], axes[j], indexing="ij")
            for s in (-1.0, 1.0):
                F = np.zeros((u.size, 3))
                F[:, i], F[:, j], F[:, k] = u.ravel(), v.ravel(), s * self.half[k]
                faces.append(F)
        return np.concatenate(faces) @ self.rotation.T + self.centre


def furniture_boxes(model: mujoco.MjModel) -> list[Box]:
    """The walls and obstacles of a compiled cell (fixed: their pose is the model's)."""
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    out = []
    for g in range(model.ngeom):
        if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX and model.geom(g).name.startswith(("wall", "obstacle_")):
            out.append(Box(data.geom_xpos[g].copy(), data.geom_xmat[g].reshape(3, 3).copy(), model.geom_size[g].copy()))
    return out
