"""The flight laws (3)-(6), value and Jacobian side by side.

- (3)-(4) damping: M_B = -D_B th12', M_C = -D_C th23' (they dissipate);
- (5)-(6) hip: M_D = P (x_A - (x_G + x_Delta)) + D (x_A' - x_G'), x_Delta = P_Pi Pi_A - K_v;
  a tiptoe ahead of its target gives M_D > 0, which turns the thigh back and so swings the
  foot back (tests/test_control.py); minus the optional wheel hold ``flight_wheel_hold``
  th_r (0 in the paper; a homotopy start).

Torques are in Pinocchio joint order ``[x_A, z_A, foot, ankle, knee, hip]`` (+M_D on the
wheel, -M_D on the thigh); Jacobians are d tau / dx (6 x 12) in paper coordinates.
"""

from __future__ import annotations

import numpy as np

from ..body.coords import ANKLE, DTH12, DTH23, DXA, HIP, KNEE, NX, THR, XA
from ..body.momentum import TiptoeMomentum

__all__ = ["FlightController"]


class FlightController:
    """The flight laws for one parameter set, measuring through ``momentum``."""

    def __init__(self, control, momentum: TiptoeMomentum):
        c = control
        self.DB, self.DC, self.P, self.D = float(c.DB), float(c.DC), float(c.P), float(c.D)
        self.P_Pi, self.Kv = float(c.P_Pi), float(c.Kv)
        self.hold = float(c.flight_wheel_hold)
        self.momentum = momentum
        # d tau / dx: a workspace whose constant rows are set once (ankle, knee) and the
        # constant part of the hip row (the terms in x_A, x_A', th_r)
        J = np.zeros((6, NX))
        J[ANKLE, DTH12] = -self.DB
        J[KNEE, DTH23] = -self.DC
        self._J = J
        self._hip_const = np.zeros(NX)
        self._hip_const[XA] = self.P
        self._hip_const[DXA] = self.D
        self._hip_const[THR] = -self.hold
        # d M_D / d(x_G, x_G', Pi_A)
        self._dMD_dsig = np.array([-self.P, -self.D, -self.P * self.P_Pi])

    def hip_torque(self, xA: float, xA_dot: float, xG: float, xG_dot: float, Pi_A: float,
                   thr: float) -> float:
        """M_D in flight, (5)-(6) [N m] (plus the optional wheel hold)."""
        x_delta = self.P_Pi * Pi_A - self.Kv
        MD = self.P * (xA - (xG + x_delta)) + self.D * (xA_dot - xG_dot)
        return MD - self.hold * thr

    def values(self, x: np.ndarray, mode=None, qp=None, vp=None, xl=None,
               sig=None) -> tuple[float, float, float]:
        """(M_B, M_C, M_D) at x [N m] (``xl`` = x.tolist(), ``sig`` the measured signals,
        if the caller has them)."""
        if xl is None:
            xl = x.tolist()
        if sig is None:
            sig = self.momentum.signals(x, qp, vp, xl)
        return (-self.DB * xl[DTH12], -self.DC * xl[DTH23],
                self.hip_torque(xl[XA], xl[DXA], sig[0], sig[1], sig[2], xl[THR]))

    def torques(self, x: np.ndarray, mode=None, qp=None, vp=None) -> np.ndarray:
        """Control torques in flight at x, Pinocchio joint order [N m]."""
        return np.array([0.0, 0.0, 0.0, *self.values(x, mode, qp, vp)])

    def values_jacobian(self, x: np.ndarray, mode=None, qp=None, vp=None, xl=None):
        """((M_B, M_C, M_D), d torques / dx (6 x 12)); the matrix is this controller's
        workspace (valid until its next call; copy it to keep it)."""
        if xl is None:
            xl = x.tolist()
        sig, G = self.momentum.signals_jacobian(x, qp, vp, xl)
        J = self._J
        hip = J[HIP]
        np.dot(self._dMD_dsig, G, out=hip)
        hip += self._hip_const
        return self.values(x, mode, qp, vp, xl, sig), J

    def torques_jacobian(self, x: np.ndarray, mode=None, qp=None,
                         vp=None) -> tuple[np.ndarray, np.ndarray]:
        """(torques, d torques / dx (6 x 12)); the matrix as in :meth:`values_jacobian`."""
        law, J = self.values_jacobian(x, mode, qp, vp)
        return np.array([0.0, 0.0, 0.0, *law]), J
