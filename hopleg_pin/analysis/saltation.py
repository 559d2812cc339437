"""The saltation matrix: how a perturbation jumps across a guard crossing.

A perturbation ``dx-`` of the state just before a guard ``h(x) = 0`` is crossed becomes, after
the reset ``x+ = g(x-)``, the perturbation ``dx+ = S dx-`` *at the same nominal time*:

    S = g_x + (f+ - g_x f-) h_x^T / (h_x . f-)            (Zelei et al. 2019, eq. 27)

The second term accounts for the perturbed trajectory reaching the guard earlier or later
(``dt = -h_x . dx- / (h_x . f-)``) and spending that time in the other vector field. It is not
zero even when the reset is the identity (``g_x = I``) if the vector field jumps (``f+ != f-``),
e.g. a friction or control law that switches with the sign of a velocity.

This module works on plain arrays; it knows nothing about legs or Pinocchio.
"""

from __future__ import annotations

import numpy as np

__all__ = ["GrazingError", "saltation_matrix"]


class GrazingError(ValueError):
    """The trajectory meets the guard tangentially (``h_x . f- ~ 0``): the crossing time is not
    a differentiable function of the state, so no saltation matrix exists."""


def saltation_matrix(f_minus, f_plus, g_x, h_x, *, rel_tol: float = 1e-9) -> np.ndarray:
    """Saltation matrix ``S`` (n x n) of one guard crossing.

    Parameters
    ----------
    f_minus, f_plus
        Vector field (state units per second) just before the crossing, at ``x-``, and just
        after it, at ``x+ = g(x-)`` in the new mode.
    g_x
        Reset Jacobian ``dg/dx`` at ``x-`` (n x n); the identity for a pure switch of the
        vector field.
    h_x
        Gradient of the guard function at ``x-`` (n,).
    rel_tol
        Grazing threshold on the cosine of the angle between ``h_x`` and ``f-``:
        ``|h_x . f-| <= rel_tol |h_x| |f-|`` raises :class:`GrazingError`.
    """
    f_minus = np.asarray(f_minus, dtype=float).reshape(-1)
    f_plus = np.asarray(f_plus, dtype=float).reshape(-1)
    h_x = np.asarray(h_x, dtype=float).reshape(-1)
    g_x = np.asarray(g_x, dtype=float)
    n = f_minus.size
    if f_plus.size != n or h_x.size != n or g_x.shape != (n, n):
        raise ValueError(f"saltation_matrix: inconsistent shapes f-={f_minus.shape}, "
                         f"f+={f_plus.shape}, g_x={g_x.shape}, h_x={h_x.shape}")
    rate = float(h_x @ f_minus)  # dh/dt at the crossing
    scale = float(np.linalg.norm(h_x) * np.linalg.norm(f_minus))
    if not np.isfinite(rate) or scale == 0.0 or abs(rate) <= rel_tol * scale:
        raise GrazingError(f"grazing crossing: h_x . f- = {rate:.3e} with |h_x||f-| = "
                           f"{scale:.3e}; the crossing time is not differentiable here")
    return g_x + np.outer(f_plus - g_x @ f_minus, h_x) / rate
