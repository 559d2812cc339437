"""The ground laws (7)-(9), value and Jacobian side by side.

- (7)-(8) energy: M_B = -P_E (E - E0) s12, M_C = -P_E (E - E0) s23 with the sign state
  (s12, s23) = (sgn th12', sgn th23') of the stance mode (explicit discrete state, switched
  by events, never evaluated from the velocity): power -P_E (E - E0)(|th12'| + |th23'|)
  drives E toward E0. Reading ``energy_law = 'extension_only'``: act only while the joint
  extends (th12' > 0, th23' < 0), zero while it flexes. A sign 0 (stuck joint) gives no
  law torque: the hybrid system adds the torque that holds the joint, within
  :meth:`GroundController.holding_bound`.
- (9) wheel: M_D = -P_r th_r - D_r th_r' with th_r the absolute wheel angle, or (reading
  ``stance_wheel_angle = 'hip'``) the hip angle between wheel and thigh relative to its
  standing value.
- Reading ``stance_dampers = true``: the flight dampers (3)-(4), -D_B th12' and -D_C th23',
  act in the ground phase too (added to (7)-(8); the paper's introduction speaks of an
  "active spring-damper system" in the ground phase).
"""

from __future__ import annotations

import numpy as np

from ..body.coords import ANKLE, DTH12, DTH23, HIP, KNEE, NQ, NX, THR, T_PIN, to_pin
from ..body.energy import Energy

__all__ = ["GroundController", "hip_rest_angle"]


def hip_rest_angle(leg) -> float:
    """The Pinocchio hip angle of the standing configuration (zero of the 'hip' reading)."""
    return float(to_pin(leg.standing_configuration())[HIP])


class GroundController:
    """The ground laws for one parameter set; E from ``energy``."""

    def __init__(self, control, readings, energy: Energy, hip_rest: float = 0.0):
        c = control
        self.PE, self.E0 = float(c.PE), float(c.E0)
        self.Pr, self.Dr = float(c.Pr), float(c.Dr)
        self.extension_only = readings.energy_law == "extension_only"
        self.wheel_angle_is_hip = readings.stance_wheel_angle == "hip"
        # the flight dampers (3)-(4) in the ground phase too (0: the paper's (7)-(8))
        self.DB, self.DC = (float(c.DB), float(c.DC)) if readings.stance_dampers else (0.0, 0.0)
        self.hip_rest = float(hip_rest)
        self.energy = energy
        # (9): d th_r / dq (= d th_r' / dv), constant
        row = T_PIN[HIP].copy() if self.wheel_angle_is_hip else np.eye(NQ)[THR]
        J = np.zeros((6, NX))     # d tau / dx, a workspace: the hip row is constant
        J[HIP, :NQ] = -self.Pr * row
        J[HIP, NQ:] = -self.Dr * row
        self._J = J
        self._signs: dict = {}

    def wheel_angle(self, x: np.ndarray, qp=None, vp=None) -> tuple[float, float]:
        """(th_r, th_r') as law (9) reads them [rad, rad/s]."""
        if self.wheel_angle_is_hip:
            if qp is None:
                qp, vp = to_pin(x[:NQ], x[NQ:])
            return float(qp[HIP]) - self.hip_rest, float(vp[HIP])
        return x.item(THR), x.item(NQ + THR)

    def law_signs(self, s12: int, s23: int) -> tuple[int, int]:
        """The signs the energy law acts with in the sign state (s12, s23)."""
        if self.extension_only:  # act only while the joint extends: th12' > 0, th23' < 0
            return (s12 if s12 > 0 else 0), (s23 if s23 < 0 else 0)
        return s12, s23

    def holding_bound(self, x: np.ndarray) -> float:
        """P_E (E - E0): the largest torque the sgn() law can hold a joint with [N m]
        (negative when E < E0: then it pushes and never holds)."""
        return self.PE * (self.energy.value(x) - self.E0)

    def _mode_signs(self, mode) -> tuple[int, int]:
        s = self._signs.get(mode)
        if s is None:
            s = self._signs[mode] = self.law_signs(mode[1], mode[2])
        return s

    def values(self, x: np.ndarray, mode, qp=None, vp=None, E: float | None = None,
               xl: list | None = None) -> tuple[float, float, float]:
        """(M_B, M_C, M_D) in the stance mode ``mode`` at x [N m] (``E``: the energy at x,
        ``xl``: x.tolist(), if the caller has them)."""
        if E is None:
            E = self.energy.value(x, qp, vp, xl)
        s12, s23 = self._mode_signs(mode)
        a = -self.PE * (E - self.E0)
        th, thd = self.wheel_angle(x, qp, vp)
        MB, MC = a * s12, a * s23
        if self.DB or self.DC:
            MB -= self.DB * x.item(DTH12)
            MC -= self.DC * x.item(DTH23)
        return MB, MC, -self.Pr * th - self.Dr * thd

    def energy_torque_column(self, mode) -> np.ndarray:
        """d tau / d E (6,), Pinocchio joint order [N m / J]: the derivative of
        :meth:`values` in the E it is given (-P_E s12, -P_E s23 on ankle and knee). A held E
        (reading ``law_energy_hold``, leg/hybrid/held_energy.py) is a state of its own; this is
        its column in the Jacobian."""
        s12, s23 = self._mode_signs(mode)
        col = np.zeros(6)
        col[ANKLE], col[KNEE] = -self.PE * s12, -self.PE * s23
        return col

    def torques(self, x: np.ndarray, mode, qp=None, vp=None) -> np.ndarray:
        """Control torques in the stance mode ``mode`` at x, Pinocchio joint order [N m]."""
        return np.array([0.0, 0.0, 0.0, *self.values(x, mode, qp, vp)])

    def values_jacobian(self, x: np.ndarray, mode, qp=None, vp=None, xl=None):
        """((M_B, M_C, M_D), d torques / dx (6 x 12)); the matrix is this controller's
        workspace (valid until its next call; copy it to keep it)."""
        E, dE = self.energy.value_and_gradient(x, qp, vp)
        s12, s23 = self._mode_signs(mode)
        J = self._J
        PE = self.PE
        np.multiply(dE, -PE * s12, out=J[ANKLE])   # s = 0 (stuck or not acting): a zero row
        np.multiply(dE, -PE * s23, out=J[KNEE])
        J[ANKLE, DTH12] -= self.DB
        J[KNEE, DTH23] -= self.DC
        return self.values(x, mode, qp, vp, E), J

    def torques_jacobian(self, x: np.ndarray, mode, qp=None,
                         vp=None) -> tuple[np.ndarray, np.ndarray]:
        """(torques, d torques / dx (6 x 12)); the matrix as in :meth:`values_jacobian`."""
        law, J = self.values_jacobian(x, mode, qp, vp)
        return np.array([0.0, 0.0, 0.0, *law]), J
