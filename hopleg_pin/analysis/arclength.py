"""Pseudo-arclength continuation of ``F(u, p) = 0``, independent of the physics.

Natural-parameter continuation stops at a fold (the branch turns back in ``p``); following
the branch by arclength in the scaled ``(u, p)`` space passes it. Each step predicts along
the tangent ``t`` (``[F_u F_p] t = 0``, ``|t| = 1``) and corrects with Newton on

    F(u, p) = 0,   t . ((u, p) - (u, p)_predicted) = 0,

growing the step after a success and halving it after a failure. ``F_p`` is taken by a
forward difference. The walk ends when ``p`` reaches ``p_end`` (then the point at exactly
``p_end`` is solved), after ``max_steps``, or when the step falls below ``ds_min``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from .shooting import ShootingStatus, SimulationFailed, newton_solve

__all__ = ["ArclengthPoint", "ArclengthResult", "pseudo_arclength"]


@dataclass(frozen=True)
class ArclengthPoint:
    p: float
    u: np.ndarray
    iterations: int


@dataclass(frozen=True)
class ArclengthResult:
    status: str                      # 'completed', 'step_too_small', 'max_steps', 'left_range'
    points: tuple[ArclengthPoint, ...]
    message: str = ""
    folds: tuple[float, ...] = ()    # parameter values where dp/ds changed sign

    @property
    def end(self) -> ArclengthPoint | None:
        return self.points[-1] if self.points else None


def pseudo_arclength(F: Callable[[np.ndarray, float], np.ndarray],
                     F_u: Callable[[np.ndarray, float], np.ndarray],
                     u0: np.ndarray, p0: float, p_end: float, *, scale=None,
                     ds: float = 0.05, ds_min: float = 1e-4, ds_max: float = 0.25,
                     max_steps: int = 200, tol: float = 1e-9, dp_fd: float = 1e-6,
                     p_range: tuple[float, float] | None = None,
                     progress: Callable[[str], None] | None = None,
                     on_point: Callable[[float, np.ndarray], None] | None = None
                     ) -> ArclengthResult:
    """Follow the branch through the converged ``(u0, p0)`` toward ``p_end``.

    ``F(u, p)`` may raise :class:`SimulationFailed`; ``F_u(u, p)`` is dF/du. ``scale``: the
    typical size of each unknown (arclength is measured in ``u / scale`` and ``p``).
    ``on_point(p, u)`` is called at every converged point (e.g. to write a checkpoint).
    ``p_range``: the walk ends with status ``left_range`` when the branch leaves it (a
    branch that folds back past its start does not lead to ``p_end``).
    """
    say = progress or (lambda m: None)
    u = np.asarray(u0, dtype=float).copy()
    s = np.ones_like(u) if scale is None else np.broadcast_to(np.asarray(scale, float),
                                                                 u.shape).copy()
    direction = 1.0 if p_end >= p0 else -1.0
    p = float(p0)

    def tangent(u, p, prev=None):
        J = np.asarray(F_u(u, p)) * s[None, :]
        Fp = (np.asarray(F(u, p + dp_fd)) - np.asarray(F(u, p))) / dp_fd
        A = np.column_stack([J, Fp])
        if prev is None:
            # the null vector of [J Fp], oriented toward p_end
            _, _, Vt = np.linalg.svd(A)
            t = Vt[-1]
            return t * np.sign(t[-1] * direction or 1.0)
        t = np.linalg.solve(np.vstack([A, prev]), np.concatenate([np.zeros(len(u)), [1.0]]))
        return t / np.linalg.norm(t)

    points = [ArclengthPoint(p, u.copy(), 0)]
    folds: list[float] = []
    try:
        t = tangent(u, p)
    except SimulationFailed as e:
        return ArclengthResult("step_too_small", tuple(points), f"tangent failed: {e}")
    for k in range(max_steps):
        y = np.concatenate([u / s, [p]])
        while True:
            y_pred = y + ds * t

            def G(z):
                uu, pp = z[:-1] * s, float(z[-1])
                return np.concatenate([F(uu, pp), [t @ (z - y_pred)]])

            def GJ(z):
                uu, pp = z[:-1] * s, float(z[-1])
                J = np.asarray(F_u(uu, pp)) * s[None, :]
                Fp = (np.asarray(F(uu, pp + dp_fd)) - np.asarray(F(uu, pp))) / dp_fd
                return np.vstack([np.column_stack([J, Fp]), t])

            sol = newton_solve(G, y_pred, jacobian=GJ, tol=tol, max_iter=8)
            if sol.status == ShootingStatus.CONVERGED:
                break
            ds *= 0.5
            say(f"arclength: corrector failed ({sol.status.value}); ds -> {ds:.3g}")
            if ds < ds_min:
                return ArclengthResult("step_too_small", tuple(points),
                                       f"step below {ds_min} at p={p:.6g}", tuple(folds))
        z = sol.u
        u_new, p_new = z[:-1] * s, float(z[-1])
        try:
            t_new = tangent(u_new, p_new, prev=t)
        except (SimulationFailed, np.linalg.LinAlgError) as e:
            return ArclengthResult("step_too_small", tuple(points), f"tangent failed: {e}",
                                   tuple(folds))
        if np.sign(t_new[-1]) != np.sign(t[-1]):
            # the fold lies between the two points: take the one further out
            fold = max(p, p_new) if t[-1] > 0 else min(p, p_new)
            folds.append(fold)
            say(f"arclength: fold near p={fold:.6g}")
        u, p, t = u_new, p_new, t_new
        points.append(ArclengthPoint(p, u.copy(), sol.iterations))
        if on_point is not None:
            on_point(p, u)
        say(f"arclength: p={p:.6g} ({sol.iterations} corrector iterations, ds={ds:.3g})")
        if p_range is not None and not (p_range[0] <= p <= p_range[1]):
            return ArclengthResult("left_range", tuple(points),
                                   f"the branch left [{p_range[0]}, {p_range[1]}] at "
                                   f"p={p:.6g}" + (f" after folds at {folds}" if folds else ""),
                                   tuple(folds))
        if (p - p_end) * direction >= 0.0:
            # land exactly on p_end from the last point
            sol = newton_solve(lambda v: F(v * s, p_end),
                               u / s, jacobian=lambda v: np.asarray(F_u(v * s, p_end)) * s,
                               tol=tol, max_iter=12)
            if sol.status == ShootingStatus.CONVERGED:
                points.append(ArclengthPoint(p_end, sol.u * s, sol.iterations))
                return ArclengthResult("completed", tuple(points), "", tuple(folds))
            return ArclengthResult("step_too_small", tuple(points),
                                   f"could not land on p_end={p_end}: {sol.message}",
                                   tuple(folds))
        ds = min(ds * 1.5, ds_max)
    return ArclengthResult("max_steps", tuple(points), f"{max_steps} steps", tuple(folds))
