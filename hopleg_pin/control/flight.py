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
        # the parts of d tau / dx that do not depend on x
        J0 = np.zeros((6, NX))
        J0[ANKLE, DTH12] = -self.DB
        J0[KNEE, DTH23] = -self.DC
        J0[HIP, XA] = self.P
        J0[HIP, DXA] = self.D
        J0[HIP, THR] = -self.hold
        self._J0 = J0
        # d M_D / d(x_G, x_G', Pi_A)
        self._dMD_dsig = np.array([-self.P, -self.D, -self.P * self.P_Pi])

    def hip_torque(self, xA: float, xA_dot: float, xG: float, xG_dot: float, Pi_A: float,
                   thr: float) -> float:
        """M_D in flight, (5)-(6) [N m] (plus the optional wheel hold)."""
        x_delta = self.P_Pi * Pi_A - self.Kv
        MD = self.P * (xA - (xG + x_delta)) + self.D * (xA_dot - xG_dot)
        return MD - self.hold * thr

    def _tau(self, x, sig) -> np.ndarray:
        xl = x.tolist()
        return np.array([0.0, 0.0, 0.0, -self.DB * xl[DTH12], -self.DC * xl[DTH23],
                         self.hip_torque(xl[XA], xl[DXA], sig[0], sig[1], sig[2], xl[THR])])

    def torques(self, x: np.ndarray, mode=None, qp=None, vp=None) -> np.ndarray:
        """Control torques in flight at x, Pinocchio joint order [N m]."""
        return self._tau(x, self.momentum.signals(x, qp, vp))

    def torques_jacobian(self, x: np.ndarray, mode=None, qp=None,
                         vp=None) -> tuple[np.ndarray, np.ndarray]:
        """(torques, d torques / dx (6 x 12))."""
        sig, G = self.momentum.signals_jacobian(x, qp, vp)
        J = self._J0.copy()
        J[HIP] += self._dMD_dsig.dot(G)
        return self._tau(x, sig), J
