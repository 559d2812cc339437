"""Pi_A, the angular momentum of the whole leg about the tiptoe A, and the CoM signals the
flight hip law (5)-(6) measures, each beside its gradient.

    Pi_A = s (L_G + r_z p_x - r_x p_z + J_spin th_r'),   r = G - A,

with ``L_G`` the angular momentum about the CoM (y component), ``p`` the linear momentum
(``pi_a = 'relative'``: minus m v_A, the momentum seen from the moving tiptoe), ``s`` the
``pi_a_sign`` reading, and ``J_spin = J_r`` when the ``pi_a_wheel_spin`` reading leaves the
wheel's own spin out (it turns by th_r about -y, so its spin adds -J_r th_r' to L_y; without
it Pi_A is dT/d(th1'), the generalized momentum of th1). The formula is :func:`_pi_a`;
:meth:`TiptoeMomentum.signals` (calc) and :meth:`TiptoeMomentum.signals_jacobian` (calcDiff)
take its inputs from Pinocchio's centroidal momentum and its derivatives.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .coords import DTHR, DXA, DZA, K_PIN, NQ, NX, T_INV, T_PIN, THR, XA, ZA, state_to_pin

__all__ = ["TiptoeMomentum", "ComVerticalVelocity"]

_ZERO6 = np.zeros(6)


def _pi_a(sign, m_rel, J_spin, xl, Lg, px, pz, cx, cz):
    """Pi_A and its intermediates (p_x, p_z as Pi_A takes them, r_x, r_z) from L_G, the
    linear momentum p, the CoM c and the state ``xl`` (a list); ``m_rel`` is m for the
    tiptoe-relative reading, else 0."""
    pxr, pzr = px - m_rel * xl[DXA], pz - m_rel * xl[DZA]
    rx, rz = cx - xl[XA], cz - xl[ZA]
    return sign * (Lg + rz * pxr - rx * pzr + J_spin * xl[DTHR]), pxr, pzr, rx, rz


class TiptoeMomentum:
    """(x_G, x_G', Pi_A) and their gradients for one model and one reading of Pi_A."""

    def __init__(self, model: pin.Model, data: pin.Data, *, relative: bool, sign: float,
                 wheel_spin: bool, wheel_inertia: float):
        self.model, self.data = model, data
        self.m = float(sum(I.mass for I in model.inertias))
        self.relative = bool(relative)
        self.sign = float(sign)
        # J_r when Pi_A leaves out the wheel's spin (which contributes -J_r th_r' to L_y)
        self.spin_removed = 0.0 if wheel_spin else float(wheel_inertia)
        self._m_rel = self.m if self.relative else 0.0
        # S = [dh_G/dq_pin; A_g; E] with E the pin-coordinate rows of the paper coordinates
        # x_A, z_A (and their rates) and th_r' in which A's own position enters Pi_A:
        # e0 T = e_xA, e1 T = e_zA, T^-1[5] T = e_thr
        self._E = np.vstack((np.eye(6)[:2], T_INV[THR]))
        self._W = np.zeros((6, 15))       # coefficients of the rows of S
        self._G = np.empty((3, NX))       # the gradients (a workspace, returned)
        self._G6 = self._G.reshape(6, 6)  # view: rows xG/q, xG/v, xG'/q, ... (paper coords)
        W, m, sg = self._W, self.m, self.sign    # the constant coefficients, set once
        W[0, 6] = W[2, 0] = W[3, 6] = 1.0 / m     # x_G: A_g[0]/m; x_G': dh/dq[0]/m, A_g[0]/m
        W[4, 4] = W[5, 10] = sg                   # Pi_A: L_G rows
        W[5, 14] = sg * self.spin_removed         # Pi_A: the wheel spin left out

    @classmethod
    def of(cls, model, data, params, *, relative=None, wheel_spin=None) -> "TiptoeMomentum":
        r = params.readings
        return cls(model, data,
                   relative=(r.pi_a == "relative") if relative is None else relative,
                   sign=r.pi_a_sign,
                   wheel_spin=r.pi_a_wheel_spin if wheel_spin is None else wheel_spin,
                   wheel_inertia=params.body.wheel.inertia)

    def signals(self, x: np.ndarray, qp=None, vp=None,
                xl: list | None = None) -> tuple[float, float, float]:
        """(x_G [m], x_G' [m/s], Pi_A [kg m^2/s]) at x (``xl``: x.tolist(), if at hand)."""
        if qp is None:
            qp, vp = state_to_pin(x)
        hg = pin.computeCentroidalMomentum(self.model, self.data, qp, vp)
        cx, _, cz = self.data.com[0].tolist()
        px, _, pz = hg.linear.tolist()
        Lg = hg.angular.tolist()[1]
        Pi = _pi_a(self.sign, self._m_rel, self.spin_removed, x.tolist() if xl is None else xl,
                   Lg, px, pz, cx, cz)[0]
        return cx, px / self.m, Pi

    def pi_a(self, x: np.ndarray) -> float:
        """Pi_A at x [kg m^2/s]."""
        return self.signals(x)[2]

    def signals_jacobian(self, x: np.ndarray, qp=None, vp=None, xl: list | None = None):
        """((x_G, x_G', Pi_A), G) with G (3 x 12) their gradients in paper coordinates
        (G is this object's workspace: valid until its next call, copy it to keep it).

        h_G = A_g v_pin, dh_G/dq_pin from computeCentroidalDynamicsDerivatives, the CoM
        Jacobian A_g[:3] / m; each gradient is a combination of the rows of
        S = [dh_G/dq_pin; A_g] (times T) plus the terms in which A's own coordinates enter.
        """
        if qp is None:
            qp, vp = state_to_pin(x)
        m = self.m
        dh_dq = pin.computeCentroidalDynamicsDerivatives(self.model, self.data, qp, vp,
                                                         _ZERO6)[0]
        Ag = self.data.Ag
        px, _, pz, _, Lg, _ = Ag.dot(vp).tolist()
        cx, _, cz = self.data.com[0].tolist()
        sg = self.sign
        Pi, pxr, pzr, rx, rz = _pi_a(sg, self._m_rel, self.spin_removed,
                                     x.tolist() if xl is None else xl, Lg, px, pz, cx, cz)
        W = self._W               # rows: xG/q, xG/v, xG'/q, xG'/v, Pi/q, Pi/v
        W[4, 0] = W[5, 6] = sg * rz
        W[4, 2] = W[5, 8] = -sg * rx
        W[4, 6] = -sg * pzr / m
        W[4, 8] = sg * pxr / m
        W[4, 12] = sg * pzr       # r = G - A: d/dx_A, d/dz_A
        W[4, 13] = -sg * pxr
        if self.relative:         # p - m v_A: d/dx_A', d/dz_A'
            W[5, 12] = -sg * m * rz
            W[5, 13] = sg * m * rx
        np.dot(W.dot(np.concatenate((dh_dq, Ag, self._E))), T_PIN, out=self._G6)
        return (cx, px / m, Pi), self._G

    def pi_a_gradient(self, x: np.ndarray) -> np.ndarray:
        """d Pi_A / dx (12,)."""
        return self.signals_jacobian(x)[1][2].copy()


class ComVerticalVelocity:
    """z_G', the CoM's vertical velocity (world z), beside its gradient: the guard of the
    mid-stance instant of the reading ``law_energy_hold = 'midstance'`` (its upward zero
    crossing is the CoM's lowest point).

    z_G' = p_z / m with p = A_g v_pin the linear part of the centroidal momentum;
    d z_G'/dq_pin = (dh_G/dq_pin)[2] / m (computeCentroidalDynamicsDerivatives), d z_G'/dv_pin
    = A_g[2] / m; paper coordinates by K = blockdiag(T, T)."""

    def __init__(self, model: pin.Model, data: pin.Data):
        self.model, self.data = model, data
        self.m = float(sum(I.mass for I in model.inertias))
        self._g = np.empty(NX)

    def value(self, x: np.ndarray) -> float:
        """z_G' at x [m/s]."""
        qp, vp = state_to_pin(x)
        return float(pin.computeCentroidalMomentum(self.model, self.data, qp, vp).linear[2]) \
            / self.m

    def gradient(self, x: np.ndarray) -> np.ndarray:
        """d z_G' / dx (12,) [1/s, 1] (a fresh array)."""
        qp, vp = state_to_pin(x)
        dh_dq = pin.computeCentroidalDynamicsDerivatives(self.model, self.data, qp, vp,
                                                         _ZERO6)[0]
        g = self._g
        g[:NQ] = dh_dq[2]
        g[NQ:] = self.data.Ag[2]
        return g.dot(K_PIN) / self.m
