"""Monodromy matrices of hybrid runs, their finite-difference twin, and Poincare projection.

``monodromy_from_run`` composes the arcs' state transition matrices with the saltation
matrices of *every* event of a run made with ``run_hybrid(..., variational=True)``:

    M = S_k Phi_k ... S_2 Phi_2 S_1 Phi_1        (Phi_{k+1} too if the run ends inside an arc)

``M`` is the *fixed-time* sensitivity: it maps a perturbation of the initial state to the
perturbation of the state at the nominal end time (just after the last reset if the run ended
on an event). ``fd_monodromy`` differentiates any user map ``x0 -> x_end`` by central
differences as an independent check, and ``poincare_jacobian`` turns ``M`` into the Jacobian of
a Poincare (event-to-event) map.

Only the run's data (arcs' ``phi``, events' ``f_minus, f_plus, g_x, h_x``) is used: any hybrid
system built on :mod:`hopleg_pin.hybrid.engine` works, with no knowledge of the physics.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Callable

import numpy as np

from .saltation import saltation_matrix

if TYPE_CHECKING:  # only for annotations: analysis needs no more than the run's arrays
    from ..hybrid.engine import HybridRun

__all__ = ["monodromy_from_run", "fd_monodromy", "poincare_jacobian"]


def monodromy_from_run(run: "HybridRun") -> np.ndarray:
    """Monodromy ``M = S_k Phi_k ... S_1 Phi_1`` of a run made with ``variational=True``.

    Every event is included, also pure switches of the vector field with an identity reset:
    their saltation matrix is not the identity when ``f+ != f-``. If the run stopped on an
    event (``stop`` rule), that event's saltation matrix is the last factor, so ``M`` maps to
    the state just *after* its reset (``run.events[-1].x_plus``); if it stopped inside an arc
    (e.g. at ``t_max``), the last factor is that arc's ``phi``.

    Raises ``ValueError`` if the run lacks variational data (not ``variational=True``, or it
    ended on a terminal transition such as a fall) and
    :class:`~hopleg_pin.analysis.saltation.GrazingError` at a grazing event.
    """
    arcs, events = run.arcs, run.events
    if not arcs:
        raise ValueError("monodromy_from_run: the run has no arcs")
    # arcs and events alternate, starting with an arc: a0 e0 a1 e1 ... [a_k]
    if len(arcs) not in (len(events), len(events) + 1):
        raise ValueError(f"monodromy_from_run: {len(arcs)} arcs and {len(events)} events "
                         f"do not alternate")
    n = arcs[0].x.shape[1]
    M = np.eye(n)
    for i, arc in enumerate(arcs):
        if arc.phi is None:
            raise ValueError(f"monodromy_from_run: arc {i} ({arc.mode!r}) has no state "
                             f"transition matrix; run with variational=True")
        M = arc.phi @ M
        if i < len(events):
            ev = events[i]
            if ev.f_minus is None or ev.f_plus is None or ev.g_x is None or ev.h_x is None:
                raise ValueError(f"monodromy_from_run: event {i} ({ev.name!r} at t={ev.t:.6g}) "
                                 f"has no saltation data (terminal transition or "
                                 f"variational=False)")
            M = saltation_matrix(ev.f_minus, ev.f_plus, ev.g_x, ev.h_x) @ M
    return M


def fd_monodromy(flow_map: Callable[[np.ndarray], np.ndarray], x0, eps: float = 1e-6, *,
                 scale=None) -> np.ndarray:
    """Central finite-difference Jacobian of ``flow_map`` at ``x0``.

    ``flow_map(x)`` must return the end state of the hybrid flow from ``x`` after the same
    sequence of events as the nominal run (the caller checks that; a perturbed run that
    crosses a different set of guards is a different map). Which end state defines which
    matrix:

    * state at a fixed end time ``T`` (``run_hybrid(..., t_max=T)``, ``T`` inside the last
      arc or at an event with a continuous flow there): compare with
      :func:`monodromy_from_run`;
    * state at the next crossing of a section (a ``stop`` rule): compare with
      :func:`poincare_jacobian` of the monodromy.

    The step for component ``i`` is ``eps * scale[i]`` (``scale`` defaults to
    ``max(|x0_i|, 1)``), in the state's units. Raises ``ValueError`` if ``flow_map`` returns
    ``None`` or a non-finite state.
    """
    x0 = np.asarray(x0, dtype=float).reshape(-1)
    n = x0.size
    s = np.maximum(np.abs(x0), 1.0) if scale is None else np.broadcast_to(
        np.asarray(scale, dtype=float), (n,))
    columns = []
    for i in range(n):
        h = eps * float(s[i])
        xp, xm = x0.copy(), x0.copy()
        xp[i] += h
        xm[i] -= h
        yp, ym = _checked(flow_map, xp, i, "+"), _checked(flow_map, xm, i, "-")
        columns.append((yp - ym) / (2.0 * h))
    return np.column_stack(columns)


def _checked(flow_map, x, i, sign) -> np.ndarray:
    y = flow_map(x)
    if y is None:
        raise ValueError(f"fd_monodromy: flow_map failed for the {sign} step of component {i}")
    y = np.asarray(y, dtype=float).reshape(-1)
    if not np.all(np.isfinite(y)):
        raise ValueError(f"fd_monodromy: flow_map returned a non-finite state for the {sign} "
                         f"step of component {i}")
    return y


def poincare_jacobian(M, f_end, h_x_section) -> np.ndarray:
    """Jacobian of the Poincare map on the section ``h(x) = 0`` through the end state.

    ``P = (I - f h_x^T / (h_x . f)) M``: a perturbed trajectory is at the nominal end time a
    little off the section; it is carried along the flow ``f`` (the vector field at the end
    state) for the time ``-h_x . dx / (h_x . f)`` it needs to reach the section. ``P`` maps
    into the section's tangent space (``h_x^T P = 0``), so it has an eigenvalue 0 in place of
    ``M``'s time-shift eigenvalue 1; its other eigenvalues are those of the return map.

    Needed whenever the map of interest is *event-to-event* (apex to apex, touchdown to
    touchdown, a shooting residual posed on a section) rather than fixed-time: ``M`` alone
    carries the time-shift direction and, away from a periodic orbit, is not the return map's
    Jacobian. When the run ended right after a reset, ``f_end`` is the post-reset vector field
    (``events[-1].f_plus``) and ``h_x_section`` the normal of the *post-reset* section (the
    image of the guard under the reset) — e.g. for a ball stopped at impact, ``z = 0`` again.
    """
    M = np.asarray(M, dtype=float)
    f = np.asarray(f_end, dtype=float).reshape(-1)
    h = np.asarray(h_x_section, dtype=float).reshape(-1)
    rate = float(h @ f)
    if abs(rate) <= 1e-12 * np.linalg.norm(h) * np.linalg.norm(f) or rate == 0.0:
        raise ValueError(f"poincare_jacobian: the flow is tangent to the section "
                         f"(h_x . f = {rate:.3e}); choose a transversal section")
    return (np.eye(f.size) - np.outer(f, h) / rate) @ M
