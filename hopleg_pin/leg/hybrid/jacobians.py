"""Analytic Jacobians of the leg's hybrid system: the chain rule through Pinocchio's
derivatives, nothing else.

The laws are not written here: the joint torques and their Jacobians come from the same
objects the right-hand sides call (``system.springs``, ``system.flight_controller``,
``system.ground_controller``, which measure through leg/body/momentum.py and
leg/body/energy.py).
With ``q_pin = T q + c``, ``v_pin = T v`` (T constant, leg/body/coords.py)::

    qdd = T^-1 a(q_pin, v_pin, tau(x))
    d qdd/dx = T^-1 ([da/dq_pin, da/dv_pin] K + da/dtau dtau/dx),   K = blockdiag(T, T)

computed as one product ``T^-1 [da/dq_pin, da/dv_pin, da/dtau] [K; dtau/dx]``.

- :meth:`LegJacobians.flight_rhs_jacobian` -- ABA derivatives;
- :meth:`LegJacobians.stance_rhs_jacobian` -- constraint-dynamics derivatives of the mode's
  contact set (the pinned coordinates' rows zero, as ``stance_rhs`` has them);
- :meth:`LegJacobians.liftoff_gradient` -- d F_n / dx of a contact's normal force (the
  lift-off guard), from the contact-force derivatives;
- :meth:`LegJacobians.impact_jacobian` -- the touchdown reset (16), from the impulse
  derivatives (``data.ddq_dq = dv+/dq``, ``data.ddq_dv = dv+/dv- - I``; pin 4.1's stale
  ``dvc_dq`` columns are reset in leg/body/contact.py).

Every Jacobian is checked against central differences of the function it differentiates in
tests/test_jacobians.py, for every reading.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..body.coords import K_PIN, NQ, NX, T_INV, state_to_pin
from ..control.modes import FLIGHT

__all__ = ["LegJacobians", "flight_jacobian", "flight_rhs_jacobian", "stance_jacobian",
           "stance_rhs_jacobian", "liftoff_gradient", "impact_jacobian", "jacobians_for"]


class LegJacobians:
    """Workspace of the chain rule for one :class:`LegHybridSystem` (``system.jacobians``).

    Buffers are preallocated; results are fresh arrays. Written for few numpy calls (each
    costs about 1 us, as much as a Pinocchio pass)."""

    def __init__(self, system):
        self.system = system
        self.model, self.data = system.model, system.data
        self.springs = system.springs
        self.flight = system.flight_controller
        self.ground = system.ground_controller
        self._dtau_springs = np.ascontiguousarray(system.springs.torques_jacobian())
        # [da/dq_pin, da/dv_pin, da/dtau] (6 x 18) times R = [K; dtau/dx] (18 x 12)
        self._B = np.empty((NQ, 3 * NQ))
        self._R = np.zeros((3 * NQ, NX))
        self._R[:NX] = K_PIN
        self._dtau = self._R[NX:]                      # view
        self._J_flight = np.zeros((NX, NX))
        self._J_flight[:NQ, NQ:] = np.eye(NQ)
        self._J_stance: dict[tuple, np.ndarray] = {}
        self._J_impact = np.zeros((NX, NX))
        self._J_impact[:NQ, :NQ] = np.eye(NQ)
        self._D = np.empty((NQ, NX))

    # ------------------------------------------------------------------ flight
    def flight_rhs_jacobian(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(flight_rhs(x), d flight_rhs/dx)."""
        qp, vp = state_to_pin(x)
        xl = x.tolist()
        law, dtau = self.flight.values_jacobian(x, FLIGHT, qp, vp, xl)
        tau = self.system._joint_torques(law, xl)
        np.add(dtau, self._dtau_springs, out=self._dtau)
        B = np.concatenate(pin.computeABADerivatives(self.model, self.data, qp, vp, tau),
                           axis=1)
        J = self._J_flight.copy()
        np.dot(T_INV, B.dot(self._R), out=J[NQ:])
        return np.concatenate((x[NQ:], T_INV.dot(self.data.ddq))), J

    def flight_jacobian(self, x: np.ndarray) -> np.ndarray:
        """d flight_rhs / dx (12 x 12)."""
        return self.flight_rhs_jacobian(x)[1]

    # ------------------------------------------------------------------ stance
    def _stance_core(self, x: np.ndarray, key):
        """constraintDynamics at x in stance ``key`` and its derivatives (R's dtau rows
        filled): (contact set, a_pin, the six derivative matrices)."""
        cs = self.system.contact_set_of(key)
        qp, vp = state_to_pin(x)
        xl = x.tolist()
        law, dtau = self.ground.values_jacobian(x, key, qp, vp, xl)
        tau = self.system._joint_torques(law, xl)
        np.add(dtau, self._dtau_springs, out=self._dtau)
        acc = cs.accel(qp, vp, tau)
        return cs, acc, cs.derivatives()

    def stance_rhs_jacobian(self, x: np.ndarray, key) -> tuple[np.ndarray, np.ndarray]:
        """(stance_rhs(x, key), d stance_rhs/dx)."""
        return self._stance_rhs_jacobian(x, key)[:2]

    def stance_rhs_torque_derivative(self, x: np.ndarray, key, dtau: np.ndarray):
        """(stance_rhs(x, key), d stance_rhs/dx, d stance_rhs/ds (12,)) for a scalar s the
        joint torques depend on as d tau/ds = ``dtau`` (6,, Pinocchio joint order): the
        held law energy of leg/hybrid/held_energy.py, whose column is
        ``GroundController.energy_torque_column``."""
        f, J, ders = self._stance_rhs_jacobian(x, key)
        cs = self.system.contact_set_of(key)
        col = np.zeros(NX)
        col[NQ:] = cs.tinv.dot(ders[2].dot(dtau))
        return f, J, col

    def _stance_rhs_jacobian(self, x: np.ndarray, key):
        cs, acc, ders = self._stance_core(x, key)
        B = np.concatenate(ders[:3], axis=1)
        J0 = self._J_stance.get(cs.names)
        if J0 is None:
            J0 = np.zeros((NX, NX))
            J0[:NQ, NQ:] = cs.v_select
            self._J_stance[cs.names] = J0
        J = J0.copy()
        np.dot(cs.tinv, B.dot(self._R), out=J[NQ:])
        f = np.empty(NX)
        f[:NQ] = x[NQ:]
        for i in cs.pinned:
            f[i] = 0.0
        f[NQ:] = cs.tinv.dot(acc)
        return f, J, ders

    def stance_jacobian(self, x: np.ndarray, key) -> np.ndarray:
        """d stance_rhs / dx (12 x 12)."""
        return self.stance_rhs_jacobian(x, key)[1]

    def liftoff_gradient(self, x: np.ndarray, key, k: int = 0,
                         dtau: np.ndarray | None = None) -> np.ndarray:
        """d F_n / dx (12,) of the k-th active contact's normal force in stance ``key``;
        with ``dtau`` (d tau/ds, see :meth:`stance_rhs_torque_derivative`) d F_n / ds is
        appended (13,)."""
        cs, _, (_, _, _, dl_dq, dl_dv, dl_dtau) = self._stance_core(x, key)
        c = cs.contacts[k]
        b = self._B[0]
        b[:NQ] = c.normal_row(dl_dq, k)
        b[NQ:NX] = c.normal_row(dl_dv, k)
        b[NX:] = c.normal_row(dl_dtau, k)
        g = b.dot(self._R)
        if dtau is None:
            return g
        return np.append(g, b[NX:].dot(dtau))

    # ------------------------------------------------------------------ impact
    def impact_jacobian(self, x: np.ndarray, names: tuple[str, ...] | None = None) -> np.ndarray:
        """d impact(x) / dx (12 x 12): [[I, 0], [dv+/dq, dv+/dv-]], pinned rows of v+ zero."""
        s = self.system
        cs = s.contact_set(names or s.primary)
        qp, vp = state_to_pin(x)
        dv_dq, dv_dv = cs.impulse_derivatives(qp, vp)
        Dm = self._D
        Dm[:, :NQ] = dv_dq
        Dm[:, NQ:] = dv_dv
        J = self._J_impact.copy()
        np.dot(cs.tinv, Dm.dot(K_PIN), out=J[NQ:])
        return J


# ---------------------------------------------------------------------- module functions
def _stance(system, s12, s23):
    return system._key(s12, s23, system.primary)


def jacobians_for(system) -> LegJacobians:
    """The :class:`LegJacobians` of ``system`` (created on first use)."""
    return system.jacobians


def flight_jacobian(system, x: np.ndarray) -> np.ndarray:
    """d system.flight_rhs(x) / dx, (12, 12), paper coordinates."""
    return system.jacobians.flight_rhs_jacobian(x)[1]


def flight_rhs_jacobian(system, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(system.flight_rhs(x), its Jacobian) from one evaluation."""
    return system.jacobians.flight_rhs_jacobian(x)


def stance_jacobian(system, x: np.ndarray, s12: int, s23: int) -> np.ndarray:
    """d system.stance_rhs(x, s12, s23) / dx, (12, 12), paper coordinates."""
    return system.jacobians.stance_rhs_jacobian(x, _stance(system, s12, s23))[1]


def stance_rhs_jacobian(system, x: np.ndarray, s12: int,
                        s23: int) -> tuple[np.ndarray, np.ndarray]:
    """(system.stance_rhs(x, s12, s23), its Jacobian) from one evaluation."""
    return system.jacobians.stance_rhs_jacobian(x, _stance(system, s12, s23))


def liftoff_gradient(system, x: np.ndarray, s12: int, s23: int) -> np.ndarray:
    """Gradient (12,) of the lift-off guard F_z = system.stance_accel(x, s12, s23)[1][1]."""
    return system.jacobians.liftoff_gradient(x, _stance(system, s12, s23))


def impact_jacobian(system, x: np.ndarray) -> np.ndarray:
    """d system.impact(x) / dx, (12, 12), paper coordinates (x = pre-impact state)."""
    return system.jacobians.impact_jacobian(x)
