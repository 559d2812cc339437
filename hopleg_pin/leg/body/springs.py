"""The torsional springs at the ankle and knee, (2): torques and energy, each beside its
derivative."""

from __future__ import annotations

import numpy as np

from .coords import ANKLE, KNEE, NX, TH12, TH23

__all__ = ["JointSprings"]


class JointSprings:
    """M_B = -k_B (th12 - alpha12), M_C = -k_C (th23 - alpha23) (Pinocchio joint order: the
    ankle and knee rows of the coordinate map are unit vectors, so these are also the
    generalized forces on th12, th23)."""

    def __init__(self, kB: float, kC: float, alpha12: float, alpha23: float):
        self.kB, self.kC = float(kB), float(kC)
        self.alpha12, self.alpha23 = float(alpha12), float(alpha23)
        J = np.zeros((6, NX))
        J[ANKLE, TH12] = -self.kB
        J[KNEE, TH23] = -self.kC
        J.flags.writeable = False
        self._jac = J

    @classmethod
    def of(cls, params) -> "JointSprings":
        return cls(params.kB, params.kC, params.springs.alpha12, params.springs.alpha23)

    def values(self, xl) -> tuple[float, float]:
        """(M_B, M_C) of the springs [N m] (``xl``: the state or q as a list)."""
        return -self.kB * (xl[TH12] - self.alpha12), -self.kC * (xl[TH23] - self.alpha23)

    def torques(self, x: np.ndarray) -> np.ndarray:
        """Spring torques in Pinocchio joint order [N m] (x: state or q)."""
        MB, MC = self.values(x.tolist())
        return np.array([0.0, 0.0, 0.0, MB, MC, 0.0])

    def torques_jacobian(self) -> np.ndarray:
        """d torques / dx (6 x 12), constant (read-only)."""
        return self._jac

    def energy(self, x: np.ndarray) -> float:
        """1/2 k_B (th12 - alpha12)^2 + 1/2 k_C (th23 - alpha23)^2 [J]."""
        e12, e23 = x[TH12] - self.alpha12, x[TH23] - self.alpha23   # x: array or list
        return float(0.5 * (self.kB * e12 * e12 + self.kC * e23 * e23))

    def add_energy_gradient(self, x: np.ndarray, g: np.ndarray) -> np.ndarray:
        """g += d energy / dx; returns g."""
        g[TH12] += self.kB * (x.item(TH12) - self.alpha12)
        g[TH23] += self.kC * (x.item(TH23) - self.alpha23)
        return g

    def energy_gradient(self, x: np.ndarray) -> np.ndarray:
        """d energy / dx (12,) = -torques on th12, th23."""
        return self.add_energy_gradient(x, np.zeros(NX))
