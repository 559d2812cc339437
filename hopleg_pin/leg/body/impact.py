"""Closed-form impact quantities of the inelastic tiptoe collision, (15)-(18).

These are the paper's formulas, written from H and the constraint gradient gamma_q alone;
the simulation uses Pinocchio's ``impulseDynamics`` and the tests check the two agree.
"""

from __future__ import annotations

import numpy as np

from ...ground import impact_projection
from .leg import GAMMA_Q

__all__ = ["projection_matrix", "post_impact_velocity", "cmske", "effective_mass",
           "friction_needed"]


def projection_matrix(H: np.ndarray, gamma_q: np.ndarray = GAMMA_Q) -> np.ndarray:
    """P_c = H^-1 g^T (g H^-1 g^T)^-1 g (17): projection onto the constrained motion."""
    return impact_projection(H, gamma_q)


def post_impact_velocity(H: np.ndarray, v_minus: np.ndarray,
                         gamma_q: np.ndarray = GAMMA_Q) -> np.ndarray:
    """v+ = (I - P_c) v- (16)."""
    return v_minus - projection_matrix(H, gamma_q) @ v_minus


def effective_mass(H: np.ndarray, gamma_q: np.ndarray = GAMMA_Q) -> np.ndarray:
    """H_e = P_c^T H P_c, the effective mass matrix of the collision [kg, kg m, kg m^2]."""
    P = projection_matrix(H, gamma_q)
    return P.T @ H @ P


def cmske(H: np.ndarray, v_minus: np.ndarray, gamma_q: np.ndarray = GAMMA_Q) -> float:
    """T_c = 1/2 v^T P_c^T H P_c v (18): the kinetic energy the impact absorbs [J]."""
    return 0.5 * float(v_minus @ effective_mass(H, gamma_q) @ v_minus)


def friction_needed(H: np.ndarray, gamma_q: np.ndarray = GAMMA_Q) -> float:
    """The friction bound (15): |g_n H^-1 g_t^T / (g_n H^-1 g_n^T)| (no slip if mu_C >= it)."""
    gt, gn = gamma_q[0], gamma_q[1]
    return abs(float(gn @ np.linalg.solve(H, gt)) / float(gn @ np.linalg.solve(H, gn)))
