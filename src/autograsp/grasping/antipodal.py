"""Antipodal grasps on point clouds, for objects no primitive fits.

A pair of cloud points (p1, p2) is an antipodal grasp when the line between them lies
inside the friction cone of both contacts: the angle between p2 - p1 and the inward
normal at p1, and between p1 - p2 and the inward normal at p2, are both below
atan(mu); and the hand opens wider than their distance. The parallel gripper closes
its two pads along that line. The three-finger hand puts its thumb on p1 and its two
fingers on either side of p2, ``finger_spacing`` apart across the closing line, so the
cloud must offer a contact inside the cone near each of the two finger tips as well.

For each pair, hand frames are made about the closing line at several approach angles
(the approach points down, never up from under the table), tcp at the pair's midpoint,
y the closing direction, as in ``grasping.parametric``. Normals come from
``perception.clouds.estimate_normals`` (oriented towards the camera: outwards) unless given.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from autograsp.errors import ConfigError
from autograsp.grasping.parametric import Grasp, GraspBatch, HandSpec, rolls


class AntipodalSampler:
    """Args:
        hand: the hand's ``HandSpec``.
        friction: friction coefficient mu of the cone (half angle atan(mu)).
        samples: first contacts drawn from the cloud per call.
        approaches: approach angles tried about each closing line (spread over the
            lower half circle, the vertical one first).
        clearance: how far the preshape opens beyond the pair's distance [m].
        min_width: smallest pair distance [m] (the pads need something to hold).
        finger_spacing: distance between the three-finger hand's two fingers [m].
        seed: the sampling seed (the result is deterministic for a seed).
    """

    def __init__(self, hand: HandSpec, friction: float = 0.5, samples: int = 400, approaches: int = 5,
                 clearance: float = 0.005, min_width: float = 0.005, finger_spacing: float = 0.04,
                 seed: int = 0) -> None:
        if not friction > 0 or samples < 1 or approaches < 1 or clearance < 0 or min_width < 0 or finger_spacing < 0:
            raise ConfigError("antipodal grasps: friction must be > 0, samples and approaches >= 1, "
                              "clearance, min_width and finger_spacing >= 0")
        self.hand, self.mu, self.samples, self.approaches = hand, float(friction), int(samples), int(approaches)
        self.clearance, self.min_width, self.finger_spacing, self.seed = clearance, min_width, finger_spacing, seed

    @property
    def cone_half_angle(self) -> float:
        return float(np.arctan(self.mu))

    def plan(self, points: np.ndarray, normals: np.ndarray | None = None, viewpoint=None, count: int = 200,
             up=(0.0, 0.0, 1.0)) -> list[Grasp]:
        """Up to ``count`` grasps on a world-frame cloud, best first; ``Grasp.info`` holds
        the contacts and their normals."""
        b, contacts, nrm, quality = self._sample(points, normals, viewpoint, count, up)
        out = []
        for g, c, n, q in zip(b.grasps(), contacts, nrm, quality):
            out.append(Grasp(g.X_OG, g.X_WG, g.approach, g.width, g.hand, score=float(q), provenance=g.provenance,
                             info={"contacts": c, "normals": n}))
        return out

    def plan_batch(self, points: np.ndarray, normals: np.ndarray | None = None, viewpoint=None, count: int = 200,
                   up=(0.0, 0.0, 1.0)) -> GraspBatch:
        """The same as arrays (grasp frames in the world; the object frame is the world)."""
        return self._sample(points, normals, viewpoint, count, up)[0]

    def _sample(self, points, normals, viewpoint, count, up):
        P = np.asarray(points, dtype=float)
        if P.ndim != 2 or P.shape[1] != 3 or len(P) < 2:
            raise ConfigError(f"antipodal grasps: points shape {P.shape}; expected (N >= 2, 3)")
        if normals is None:
            from autograsp.perception.clouds import estimate_normals

            normals = estimate_normals(P, viewpoint=viewpoint)
        N = np.asarray(normals, dtype=float)
        if N.shape != P.shape:
            raise ConfigError(f"antipodal grasps: normals shape {N.shape}; expected {P.shape}")
        ok = np.all(np.isfinite(N), 1)
        P, N = P[ok], N[ok]
        up = np.asarray(up, dtype=float) / np.linalg.norm(up)
        empty = (GraspBatch(np.zeros((0, 3, 3)), np.zeros((0, 3)), np.zeros((0, 3, 3)), np.zeros((0, 3)), np.zeros(0), [],
                            self.hand.kind), np.zeros((0, 2, 3)), np.zeros((0, 2, 3)), np.zeros(0))
        if len(P) < 2:
            return empty
        cos_cone = np.cos(self.cone_half_angle)
        reach = self.hand.max_opening - self.clearance
        rng = np.random.default_rng(self.seed)
        order = rng.permutation(len(P))[: self.samples]
        tree = cKDTree(P)
        # First contacts in chunks, each against the whole cloud at once; stop once the pairs
        # give enough grasps (each pair gives up to ``approaches``, some lost to the fingers).
        need = 2 * int(np.ceil(count / self.approaches))
        found_i, found_j, found_q = [], [], []
        for start in range(0, len(order), 64):
            first = order[start:start + 64]
            d = P[None, :, :] - P[first][:, None, :]  # (S, N, 3): contact 1 to each candidate contact 2
            w = np.sqrt(np.einsum("snk,snk->sn", d, d))
            w_safe = np.maximum(w, 1e-12)
            # Inside both cones: the inward normal at 1 (-n1) along d, the inward normal at 2 (-n2) along -d.
            c1 = -np.einsum("sk,snk->sn", N[first], d) / w_safe
            c2 = np.einsum("nk,snk->sn", N, d) / w_safe
            q = np.minimum(c1, c2)
            q[(w < max(self.min_width, 1e-9)) | (w > reach) | (q < cos_cone)] = -np.inf
            best = np.argmax(q, axis=1)  # the most antipodal partner of each first contact
            qb = q[np.arange(len(first)), best]
            ok = np.isfinite(qb)
            found_i.append(first[ok])
            found_j.append(best[ok])
            found_q.append(qb[ok])
            if sum(len(x) for x in found_i) >= need:
                break
        i, j, q = np.concatenate(found_i), np.concatenate(found_j), np.concatenate(found_q)
        if len(i) == 0:
            return empty
        u = P[j] - P[i]
        w = np.linalg.norm(u, axis=1)
        u /= w[:, None]  # closing line, from contact 1 to contact 2
        # Hand frames about each closing line: y = u; z from straight down, turned about y.
        down = -up
        z0 = down - (u @ down)[:, None] * u
        vertical = np.linalg.norm(z0, axis=1) < 1e-6  # a vertical closing line: a horizontal approach
        side = np.array([1.0, 0.0, 0.0]) if abs(up[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        z0[vertical] = np.cross(u[vertical], side)
        z0 /= np.linalg.norm(z0, axis=1, keepdims=True)
        x0 = np.cross(u, z0)  # horizontal: turning z towards it keeps the approach from above
        phis = np.concatenate([[0.0], np.repeat(np.linspace(0, np.pi / 2, self.approaches // 2 + 1)[1:], 2)
                               * np.tile([1, -1], self.approaches // 2)])[: self.approaches]
        k = len(i)
        phi = np.tile(phis, k)
        ii = np.repeat(np.arange(k), len(phis))
        z = np.cos(phi)[:, None] * z0[ii] + np.sin(phi)[:, None] * x0[ii]
        y = u[ii]
        R = np.stack([np.cross(y, z), y, z], axis=2)
        p = 0.5 * (P[i] + P[j])[ii]
        width, quality = w[ii], q[ii] + 0.1 * np.cos(phi)  # antipodal first, then the more vertical
        contacts = np.stack([P[i], P[j]], 1)[ii]
        normals = np.stack([N[i], N[j]], 1)[ii]
        if self.hand.paired_fingers and len(R):
            # Two fingers at contact 2 +- spacing/2 along x: each needs a contact inside the cone.
            ok = np.ones(len(R), dtype=bool)
            for sgn in (1.0, -1.0):
                tips = contacts[:, 1] + sgn * 0.5 * self.finger_spacing * R[:, :, 0]
                dist, nn = tree.query(tips, distance_upper_bound=0.006)
                hit = np.isfinite(dist)
                nn = np.where(hit, nn, 0)
                ok &= hit & (np.einsum("ij,ij->i", N[nn], R[:, :, 1]) >= cos_cone)
            R, p, width, quality, contacts, normals = R[ok], p[ok], width[ok], quality[ok], contacts[ok], normals[ok]
        if self.hand.roll:
            R = rolls(R, np.full(len(R), self.hand.roll))
        best = np.argsort(-quality, kind="stable")[:count]
        R, p = R[best], p[best]
        batch = GraspBatch(R, p, R, p, width[best], [f"antipodal/{self.hand.kind}"] * len(best), self.hand.kind)
        return batch, contacts[best], normals[best], quality[best]

