"""The energy E = T + U the ground law (7)-(8) regulates, beside its gradient.

T includes the wheel's spin; U is gravity plus, by the reading
``energy_includes_springs``, the spring energy. ``kinetic_factor`` 2 gives the E of the reading
``law_kinetic_energy = '2T'`` (E = 2 T + U, the kinetic energy without its 1/2).
:meth:`Energy.value` and :meth:`Energy.value_and_gradient` are the calc / calcDiff pair: the
sum that makes E out of its parts is written once (:meth:`Energy._total`); the parts come
from Pinocchio.

The zero of gravity is the ground beneath the tiptoe A: z = 0 on the flat ground; on an
inclined ground the plane's height at x_A (U = m g (z_G - z_ground(x_A))), so that E is
invariant under the translation along the plane (the symmetry of a relative periodic orbit
on a slope) and the ground law (7)-(8) regulates the energy relative to the ground the leg
stands on, not to a fixed world height (which would drain or pump energy hop by hop).
In stance x_A is constant: the datum is a constant, the dynamics are unchanged.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .coords import K_PIN, NQ, XA, state_to_pin
from .springs import JointSprings

__all__ = ["Energy"]

_ZERO6 = np.zeros(6)


class Energy:
    """E(x) and dE/dx in paper coordinates for one model (its own gravity-free copy for
    dT/dq; ``data`` is the caller's workspace)."""

    def __init__(self, model: pin.Model, data: pin.Data, springs: JointSprings,
                 springs_in_energy: bool, ground=None, kinetic_factor: float = 1.0):
        self.model, self.data = model, data
        self.kinetic_factor = float(kinetic_factor)
        self.springs = springs
        self.springs_in_energy = bool(springs_in_energy)
        # gravity-free copy: its RNEA derivative at (q, 0, w) is exactly d(M(q) w)/dq
        self.model0 = pin.Model(model)
        self.model0.gravity = pin.Motion.Zero()
        self.data0 = self.model0.createData()
        mass = float(sum(I.mass for I in model.inertias))
        self.mgrav = mass * np.array(model.gravity.linear, dtype=float)
        self._z_gravity = self.mgrav[0] == 0.0 and self.mgrav[1] == 0.0
        self._mgz = float(self.mgrav[2])
        self._dEp = np.empty(2 * NQ)
        # the datum z_ground(x_A) = height + tan(slope) x_A (None: z = 0, the flat ground)
        self._datum = None if ground is None or (ground.slope == 0.0 and
                                                 ground.height == 0.0) else \
            (float(ground.height), float(np.tan(ground.slope)))

    def _total(self, kinetic: float, gravity: float, x: np.ndarray) -> float:
        """E = k T + U_gravity (+ the springs by reading), k = kinetic_factor."""
        E = self.kinetic_factor * kinetic + gravity
        if self._datum is not None:
            E += self._mgz * (self._datum[0] + self._datum[1] * x[XA])
        if self.springs_in_energy:
            E += self.springs.energy(x)
        return E

    def value(self, x: np.ndarray, qp: np.ndarray | None = None,
              vp: np.ndarray | None = None, xl: list | None = None) -> float:
        """E at x [J] (qp, vp: x in Pinocchio coordinates, xl: x.tolist(), if the caller
        has them)."""
        if qp is None:
            qp, vp = state_to_pin(x)
        return self._total(pin.computeKineticEnergy(self.model, self.data, qp, vp),
                           pin.computePotentialEnergy(self.model, self.data, qp),
                           x if xl is None else xl)

    def value_and_gradient(self, x: np.ndarray, qp: np.ndarray | None = None,
                           vp: np.ndarray | None = None) -> tuple[float, np.ndarray]:
        """(E, dE/dx (12,)). dT/dv_pin = M v_pin, dT/dq_pin = 1/2 v^T d(M v)/dq from the RNEA
        derivative of the gravity-free model at (q, 0, v/2); dU/dq_pin = -m g^T J_com."""
        if qp is None:
            qp, vp = state_to_pin(x)
        vh = 0.5 * vp
        dMv_dq = pin.computeRNEADerivatives(self.model0, self.data0, qp, _ZERO6, vh)[0]
        dEp = self._dEp
        Mv = dEp[NQ:]
        np.dot(self.data0.M, vp, out=Mv)
        Jc = pin.jacobianCenterOfMass(self.model, self.data, qp, False)
        c = self.data.com[0]
        T = float(vh.dot(Mv))
        k = self.kinetic_factor
        if k != 1.0:
            Mv *= k       # dE/dv_pin = k M v
        if self._z_gravity:
            dEp[:NQ] = k * vp.dot(dMv_dq) - self._mgz * Jc[2]
            U = -self._mgz * float(c[2])
        else:
            dEp[:NQ] = k * vp.dot(dMv_dq) - self.mgrav.dot(Jc)
            U = -float(self.mgrav.dot(c))
        E = self._total(T, U, x)
        dE = dEp.dot(K_PIN)
        if self._datum is not None:
            dE[XA] += self._mgz * self._datum[1]
        if self.springs_in_energy:
            self.springs.add_energy_gradient(x, dE)
        return E, dE
