"""Floquet multipliers of a monodromy matrix, with the trivial ones identified by matching.

A periodic orbit's monodromy always has some multipliers that say nothing about stability:

* ``'time shift'``: 1, eigenvector the flow direction ``f(x0)`` (a shifted start is the same
  orbit);
* ``'symmetry'``: 1, eigenvector the generator of a continuous symmetry (e.g. a horizontal
  position that no equation depends on);
* ``'projection/zero'``: 0, from the rank deficiency of an impact that removes velocity
  components, or of a Poincare projection.

They are found by *matching*: an eigenvalue near 1 is trivial only if its eigenvector lies in
the span of the given known directions, and the given directions are assigned to such
eigenvalues by an optimal assignment on eigenvector overlap; the eigenvalue merely closest to 1
may be a physical one at a bifurcation.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
from scipy.optimize import linear_sum_assignment

__all__ = ["TrivialMultiplier", "FloquetResult", "floquet", "match_multipliers"]


@dataclass(frozen=True)
class TrivialMultiplier:
    """One multiplier identified as trivial: its index in ``FloquetResult.multipliers``, its
    value, why it is trivial, and how well it matched (|lambda - 1| or |lambda|, and the sine
    of the angle between its eigenvector and the known direction; 0 for zeros)."""

    index: int
    value: complex
    reason: str
    distance: float
    angle: float


@dataclass(frozen=True)
class FloquetResult:
    """Floquet multipliers of a monodromy matrix.

    ``multipliers``: all eigenvalues (complex). ``trivial``: those identified as trivial.
    ``nontrivial``: the rest, by decreasing modulus. ``spectral_radius``: largest modulus of
    the nontrivial ones (0 if none). ``stable``: ``spectral_radius < 1``. ``unmatched``: the
    reasons of expected trivial multipliers that were not found (empty when all matched) —
    then ``stable`` is computed with the unmatched ones among the nontrivial multipliers.
    """

    multipliers: np.ndarray
    trivial: tuple[TrivialMultiplier, ...]
    nontrivial: np.ndarray
    spectral_radius: float
    stable: bool
    unmatched: tuple[str, ...] = ()

    @property
    def trivial_indices(self) -> tuple[int, ...]:
        return tuple(t.index for t in self.trivial)


def floquet(M, trivial_vectors: Sequence[tuple[str, np.ndarray]] = (), *,
            n_zero: int | None = 0, tol: float = 1e-6, angle_tol: float = 1e-3,
            zero_tol: float = 1e-8) -> FloquetResult:
    """Eigenvalues of the monodromy ``M`` split into trivial and nontrivial multipliers.

    Parameters
    ----------
    trivial_vectors
        Known directions with multiplier 1, as ``(reason, vector)`` pairs with reason
        ``'time shift'`` (vector: ``f(x0)``) or ``'symmetry'`` (vector: the symmetry's
        generator, e.g. a unit vector). Each is matched to one eigenvalue with
        ``|lambda - 1| <= tol`` whose eigenvector lies in the span of all given vectors
        (sine of the angle ``<= angle_tol``).
    n_zero
        Number of multipliers expected at 0 (impact projection, Poincare projection); they
        are the smallest in modulus among the rest and must satisfy
        ``|lambda| <= zero_tol * max(1, ||M||)``. ``None``: every such eigenvalue is trivial.
    """
    M = np.asarray(M, dtype=float)
    if M.ndim != 2 or M.shape[0] != M.shape[1]:
        raise ValueError(f"floquet: monodromy must be square, got shape {M.shape}")
    n = M.shape[0]
    w, U = np.linalg.eig(M)
    U = U / np.linalg.norm(U, axis=0)
    trivial: list[TrivialMultiplier] = []
    unmatched: list[str] = []
    taken: set[int] = set()

    if trivial_vectors:
        reasons, V = _directions(trivial_vectors, n)
        # orthonormal basis of all known directions: with a repeated multiplier 1 the
        # eigenvectors are any basis of the eigenspace, so test membership of the span
        Q, _ = np.linalg.qr(V)
        off_span = np.linalg.norm(U - Q @ (Q.conj().T @ U), axis=0)
        eligible = (np.abs(w - 1.0) <= tol) & (off_span <= angle_tol)
        # cost: 1 - |cos| between direction j and eigenvector i; ineligible pairs never chosen
        overlap = np.abs((V / np.linalg.norm(V, axis=0)).T @ U)
        big = 10.0
        cost = np.where(eligible[None, :], 1.0 - overlap, big)
        rows, cols = linear_sum_assignment(cost)
        for j, i in zip(rows, cols):
            if cost[j, i] >= big:
                unmatched.append(reasons[j])
                continue
            taken.add(int(i))
            trivial.append(TrivialMultiplier(int(i), complex(w[i]), reasons[j],
                                             float(abs(w[i] - 1.0)), float(off_span[i])))
        unmatched.extend(reasons[j] for j in range(len(reasons)) if j not in set(rows))

    rest = [i for i in range(n) if i not in taken]
    zero_bound = zero_tol * max(1.0, float(np.linalg.norm(M, 2)))
    by_modulus = sorted(rest, key=lambda i: abs(w[i]))
    if n_zero is None:
        zeros = [i for i in by_modulus if abs(w[i]) <= zero_bound]
    else:
        if n_zero < 0:
            raise ValueError(f"floquet: n_zero must be >= 0 or None, got {n_zero}")
        zeros = [i for i in by_modulus[:n_zero] if abs(w[i]) <= zero_bound]
        unmatched.extend(["projection/zero"] * (min(n_zero, len(rest)) - len(zeros)))
    for i in zeros:
        taken.add(i)
        trivial.append(TrivialMultiplier(i, complex(w[i]), "projection/zero",
                                         float(abs(w[i])), 0.0))

    nontrivial = np.array(sorted((w[i] for i in range(n) if i not in taken),
                                 key=lambda z: -abs(z)), dtype=complex)
    radius = float(np.max(np.abs(nontrivial))) if nontrivial.size else 0.0
    return FloquetResult(multipliers=w.astype(complex), trivial=tuple(trivial),
                         nontrivial=nontrivial, spectral_radius=radius, stable=radius < 1.0,
                         unmatched=tuple(unmatched))


def _directions(trivial_vectors, n):
    reasons, cols = [], []
    for item in trivial_vectors:
        try:
            reason, v = item
        except (TypeError, ValueError):
            raise ValueError("floquet: trivial_vectors are (reason, vector) pairs, e.g. "
                             "('time shift', f0)") from None
        if reason not in ("time shift", "symmetry"):
            raise ValueError(f"floquet: reason {reason!r} for a unit multiplier; allowed: "
                             f"'time shift', 'symmetry'")
        v = np.asarray(v, dtype=float).reshape(-1)
        if v.size != n or not np.all(np.isfinite(v)) or np.linalg.norm(v) == 0.0:
            raise ValueError(f"floquet: {reason!r} direction must be a finite nonzero vector "
                             f"of length {n}")
        reasons.append(reason)
        cols.append(v)
    return reasons, np.column_stack(cols)


def match_multipliers(a, b) -> float:
    """Largest distance ``|a_i - b_pi(i)|`` under the assignment ``pi`` of the multipliers
    ``a`` to ``b`` that minimises the total distance (e.g. variational vs finite-difference
    multipliers, whose eigenvalue order differs)."""
    a = np.asarray(a, dtype=complex).reshape(-1)
    b = np.asarray(b, dtype=complex).reshape(-1)
    if a.size != b.size:
        raise ValueError(f"match_multipliers: {a.size} vs {b.size} multipliers")
    if a.size == 0:
        return 0.0
    d = np.abs(a[:, None] - b[None, :])
    rows, cols = linear_sum_assignment(d)
    return float(np.max(d[rows, cols]))
