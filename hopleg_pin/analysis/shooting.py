"""Damped Newton shooting, independent of the physics.

``newton_solve`` finds ``u`` with ``residual(u) = 0`` (a periodic-orbit shooting residual, or
any algebraic system). A residual evaluation may fail — a simulated leg falls, a run times out
— by returning ``None``, raising :class:`SimulationFailed` or returning non-finite values; the
line search then backs off towards the last good point. Results are frozen records with a
status and an iteration trace; nothing is printed.

Continuation (one walker for every use) is :mod:`.arclength`.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from typing import Callable, NamedTuple

import numpy as np

from .saltation import GrazingError

__all__ = ["SimulationFailed", "ShootingStatus", "NewtonStep", "ShootingResult",
           "newton_solve"]


class SimulationFailed(RuntimeError):
    """Raised by a residual whose simulation failed (fall, timeout, non-finite state)."""


class ShootingStatus(str, Enum):
    """How :func:`newton_solve` ended."""

    CONVERGED = "converged"                    # ||r|| <= tol
    MAX_ITERATIONS = "max_iterations"          # max_iter Newton steps without convergence
    SIMULATION_FAILED = "simulation_failed"    # residual failed at u0 or for the Jacobian
    LINE_SEARCH_FAILED = "line_search_failed"  # no step length decreased ||r||
    SINGULAR = "singular"                      # Jacobian singular or not finite


class NewtonStep(NamedTuple):
    """One entry of the trace: after ``iteration`` steps the residual norm is
    ``residual_norm``; ``step_length`` is the line-search fraction of the Newton step taken
    (0 for the initial point), ``step_norm`` the norm of the step actually taken in scaled
    unknowns, ``jacobian`` 'analytic' or 'fd' (the Jacobian used for that step)."""

    iteration: int
    residual_norm: float
    step_length: float
    step_norm: float = 0.0
    jacobian: str = ""


@dataclass(frozen=True)
class ShootingResult:
    """Outcome of :func:`newton_solve`: the last accepted ``u`` and its residual norm (2-norm),
    the number of Newton steps, the trace and a message (empty when converged)."""

    status: ShootingStatus
    u: np.ndarray
    residual_norm: float
    iterations: int
    trace: tuple[NewtonStep, ...]
    message: str = ""
    n_residual_evals: int = 0

    @property
    def converged(self) -> bool:
        return self.status is ShootingStatus.CONVERGED


def _evaluate(residual, u):
    """Residual at ``u`` as a finite float array, or ``None`` if the evaluation failed (a
    grazing event too: a variational residual is not differentiable there, so the trial is
    refused and the line search steps back)."""
    try:
        r = residual(u)
    except (SimulationFailed, GrazingError):
        return None
    if r is None:
        return None
    r = np.asarray(r, dtype=float).reshape(-1)
    return r if np.all(np.isfinite(r)) else None


def _fd_jacobian(residual, u, r0, steps):
    """Central-difference Jacobian; a one-sided difference if one side fails, ``None`` if
    both do. Returns (J, number of residual evaluations)."""
    J = np.empty((r0.size, u.size))
    evals = 0
    for i in range(u.size):
        up, um = u.copy(), u.copy()
        up[i] += steps[i]
        um[i] -= steps[i]
        rp, rm = _evaluate(residual, up), _evaluate(residual, um)
        evals += 2
        if rp is not None and rm is not None and rp.shape == rm.shape == r0.shape:
            J[:, i] = (rp - rm) / (2.0 * steps[i])
        elif rp is not None and rp.shape == r0.shape:
            J[:, i] = (rp - r0) / steps[i]
        elif rm is not None and rm.shape == r0.shape:
            J[:, i] = (r0 - rm) / steps[i]
        else:
            return None, evals
    return J, evals


def newton_solve(residual: Callable[[np.ndarray], np.ndarray | None], u0, *,
                 jacobian: Callable[[np.ndarray], np.ndarray] | None = None, scale=None,
                 tol: float = 1e-9, max_iter: int = 50, fd_step: float = 1e-7,
                 min_step_length: float = 2.0 ** -12, armijo: float = 1e-4,
                 rcond: float = 1e-13, fd_fallback: bool = True) -> ShootingResult:
    """Solve ``residual(u) = 0`` by damped Newton (Gauss-Newton if non-square).

    Parameters
    ----------
    residual
        ``u -> r`` (any length). Failure: return ``None``, raise :class:`SimulationFailed`,
        or return non-finite values. Other exceptions propagate (they are bugs).
    jacobian
        ``u -> dr/du``. If absent, or if it raises, is non-finite, or its step finds no
        decrease of ``||r||``, a finite-difference Jacobian is used for that step.
    scale
        Typical magnitude of each unknown (default 1). Newton works in ``v = u / scale``, and
        finite-difference steps are ``fd_step * max(|u_i|, scale_i)``.
    tol
        Convergence when ``||r||_2 <= tol``.
    min_step_length
        The line search halves the step from 1 down to this fraction; a trial point is
        accepted when ``||r_new|| <= (1 - armijo * alpha) ||r||``.
    rcond
        The Jacobian (in scaled unknowns) is singular when its smallest singular value is
        ``<= rcond`` times its largest.
    fd_fallback
        With ``jacobian`` given: fall back to finite differences where its step fails (a
        try that may fail anyway, such as a jump past a branch's end, passes False: a
        finite-difference Jacobian costs one residual per unknown).
    """
    u = np.array(u0, dtype=float).reshape(-1)
    s = np.ones_like(u) if scale is None else np.broadcast_to(
        np.asarray(scale, dtype=float), u.shape).copy()
    if np.any(s <= 0) or not np.all(np.isfinite(s)):
        raise ValueError("newton_solve: scale must be positive and finite")
    evals = 1
    r = _evaluate(residual, u)
    if r is None:
        return ShootingResult(ShootingStatus.SIMULATION_FAILED, u, float("nan"), 0, (),
                              "residual failed at the initial guess", evals)
    norm = float(np.linalg.norm(r))
    trace = [NewtonStep(0, norm, 0.0)]

    def result(status, k, message=""):
        return ShootingResult(status, u.copy(), norm, k, tuple(trace), message, evals)

    for k in range(1, max_iter + 1):
        if norm <= tol:
            return result(ShootingStatus.CONVERGED, k - 1)
        kinds = (("analytic", "fd") if fd_fallback else ("analytic",)) \
            if jacobian is not None else ("fd",)
        last_failure = None
        for kind in kinds:
            if kind == "analytic":
                try:
                    J = jacobian(u)
                except (SimulationFailed, GrazingError):
                    J = None
                J = None if J is None else np.asarray(J, dtype=float)
                if J is None or J.shape != (r.size, u.size) or not np.all(np.isfinite(J)):
                    last_failure = (ShootingStatus.SINGULAR,
                                    f"analytic Jacobian failed or not finite (iter {k})")
                    continue
            else:
                J, n_ev = _fd_jacobian(residual, u, r, fd_step * np.maximum(np.abs(u), s))
                evals += n_ev
                if J is None:
                    last_failure = (ShootingStatus.SIMULATION_FAILED,
                                    f"residual failed around u for the FD Jacobian (iter {k})")
                    continue
            Js = J * s[None, :]  # d r / d v with u = s * v
            sv = np.linalg.svd(Js, compute_uv=False)
            if sv.size == 0 or sv[-1] <= rcond * sv[0] or min(Js.shape) < u.size:
                last_failure = ShootingStatus.SINGULAR, f"{kind} Jacobian singular (iter {k})"
                continue
            dv = np.linalg.lstsq(Js, -r, rcond=None)[0]
            step = s * dv
            alpha, accepted = 1.0, None
            while alpha >= min_step_length:
                trial = u + alpha * step
                evals += 1
                r_trial = _evaluate(residual, trial)
                if r_trial is not None and r_trial.shape == r.shape:
                    n_trial = float(np.linalg.norm(r_trial))
                    if n_trial <= (1.0 - armijo * alpha) * norm:
                        accepted = trial, r_trial, n_trial
                        break
                alpha *= 0.5
            if accepted is None:
                last_failure = (ShootingStatus.LINE_SEARCH_FAILED,
                                f"no decrease of ||r|| = {norm:.3e} along the {kind} Newton "
                                f"step down to step length {min_step_length:g} (iter {k})")
                continue
            u, r, norm = accepted
            trace.append(NewtonStep(k, norm, alpha, float(alpha * np.linalg.norm(dv)), kind))
            break
        else:
            status, message = last_failure
            return result(status, k - 1, message)
    if norm <= tol:
        return result(ShootingStatus.CONVERGED, max_iter)
    return result(ShootingStatus.MAX_ITERATIONS, max_iter,
                  f"||r|| = {norm:.3e} > tol = {tol:g} after {max_iter} iterations")
