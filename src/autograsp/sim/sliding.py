"""The normal force of sliding contacts, decoupled from their friction.

MuJoCo solves each contact with an elliptic friction cone as one convex cost. In the
cone's middle zone, where a contact slides, its normal force is

    f_n = D_0 / (1 + mu^2) * (mu_f ||jar_t|| - jar_n)

(``mj_constraintUpdate``: ``D_0`` the normal row's impedance, ``mu`` the cone's scaled
friction, ``mu_f`` the friction coefficient, ``jar`` the constraint's acceleration minus
its reference). Beside the contact's own penetration it carries ``mu_f ||jar_t||``, the
tangential residual, which on a sliding contact is the friction rows' reference damping
times the slip speed. The term pushes the two bodies apart: on a block dragged at
5 cm/s with friction 1.2 it lifts a 2 kg body pressed down with 10 N off the table every
few steps (10 N RMS error), while a 50 g one stays on it (0.001 N), because ``D_0``
grows with the mass behind the contact. A force-controlled arm sliding its pads over a
surface, or pressing an object while sliding it, is that heavy body.

``SlidingNormal`` takes the term out. Before the step's final solve, the contacts that
slide (the cone's middle zone) have their normal reference lowered by
``delta = mu_f ||jar_t||``, so that their normal force is that of a frictionless contact
at the same penetration, and the solve is repeated until ``delta`` agrees with the
solution's tangential residual (a fixed point, warm-started from the last step's
contacts between the same two geoms). The friction force is unchanged in kind: on the
cone it is ``mu_f f_n``. Contacts at rest, separating, or sticking are not touched, and
steps with nothing sliding cost nothing extra.

Checked (``tests/test_sliding.py``): the dragged block's normal force error falls from
9.6 N to under 0.01 N at 0.05 and 2 kg; a sliding puck stops where Coulomb's law puts
it; a block stays put on a 30 deg slope with friction 1 and slides down a 45 deg one with
friction 0.5 at Coulomb's acceleration; an object slipping in a pinch stops slipping
when the pull ends. On the arm (``bench control``) the pads slid under 10 N at friction
1.2 read 0.45 N RMS (10 N with MuJoCo's model as it is). The arm's own dynamics still
matter there: in that pose its inverse inertia at the pad couples the friction force
into the pad's normal acceleration more strongly than the normal force itself above
friction 0.76 (Painleve's regime), and with the seed's low force gain (0.1) the pads
dragged away from the base still chattered (10 N RMS; 0.9 N towards it).
"""

from __future__ import annotations

import mujoco
import numpy as np

CONE = int(mujoco.mjtConstraintState.mjCNSTRSTATE_CONE)


class SlidingNormal:
    """Call after ``mj_step1`` and the controls, before ``mj_step2``.

    Args:
        iterations: solves per step at most (the first one finds the sliding contacts).
        tol: fixed-point tolerance on ``delta`` [m/s^2].
        slip: tangential speed below which no contact is taken to slide [m/s]; a step
            where none does and none slid last step is left alone.
    """

    def __init__(self, iterations: int = 3, tol: float = 0.01, slip: float = 1e-3) -> None:
        self.iterations, self.tol, self.slip = iterations, tol, slip
        self._last: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = {}
        self.solves = 0  # extra constraint solves made (diagnostics)
        self.unconverged = 0  # steps whose fixed point was not reached in ``iterations``

    def __call__(self, m: mujoco.MjModel, d: mujoco.MjData) -> None:
        n = d.ncon
        if n == 0:
            self._last = {}
            return
        adr, dim = d.contact.efc_address[:n], d.contact.dim[:n]
        idx = np.nonzero((adr >= 0) & (dim > 1))[0]
        if not len(idx):
            self._last = {}
            return
        a = adr[idx]
        slipping = np.hypot(d.efc_vel[a + 1], d.efc_vel[a + 2]) > self.slip
        if not slipping.any() and not self._last:
            return
        noslip = m.opt.noslip_iterations
        m.opt.noslip_iterations = 0  # the zones are those of the main solve
        try:
            delta = self._solve(m, d, idx, a)
        finally:
            m.opt.noslip_iterations = noslip
        self._remember(d, idx, delta)

    def _solve(self, m: mujoco.MjModel, d: mujoco.MjData, idx: np.ndarray, a: np.ndarray) -> np.ndarray:
        geom, pos, dim = d.contact.geom, d.contact.pos, d.contact.dim
        base = d.efc_aref[a].copy()
        delta = np.zeros(len(idx))
        for i, c in enumerate(idx):  # warm start: last step's contact nearest this one
            last = self._last.get((int(geom[c, 0]), int(geom[c, 1])))
            if last is not None:
                P, D = last
                j = int(np.argmin(np.sum((P - pos[c]) ** 2, axis=1)))
                if np.sum((P[j] - pos[c]) ** 2) < 0.005**2:
                    delta[i] = D[j]
        d.efc_aref[a] = base - delta
        ja = np.zeros(d.nefc)
        h = np.zeros(len(idx))
        for it in range(self.iterations):
            mujoco.mj_fwdActuation(m, d)
            mujoco.mj_fwdAcceleration(m, d)
            mujoco.mj_fwdConstraint(m, d)
            self.solves += 1
            cone = d.efc_state[a] == CONE
            if not cone.any() and not delta.any():
                break
            mujoco.mj_mulJacVec(m, d, ja, d.qacc)
            h[:] = 0.0
            for j in np.nonzero(cone)[0].tolist():
                r, k = int(a[j]), int(dim[idx[j]])
                t = slice(r + 1, r + k)
                h[j] = np.linalg.norm(d.contact.friction[idx[j], :k - 1] * (ja[t] - d.efc_aref[t]))
            if np.all(np.abs(h - delta) < self.tol):
                break
            if it == self.iterations - 1:
                self.unconverged += 1
                break
            delta = h.copy()  # contacts off the cone get no shift
            d.efc_aref[a] = base - delta
        return delta

    def _remember(self, d: mujoco.MjData, idx: np.ndarray, delta: np.ndarray) -> None:
        last: dict[tuple[int, int], tuple[list, list]] = {}
        for i, c in enumerate(idx):
            if delta[i] > 0:
                key = (int(d.contact.geom[c, 0]), int(d.contact.geom[c, 1]))
                P, D = last.setdefault(key, ([], []))
                P.append(d.contact.pos[c].copy())
                D.append(delta[i])
        self._last = {k: (np.array(P), np.array(D)) for k, (P, D) in last.items()}
