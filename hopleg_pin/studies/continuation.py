"""Continuation of a leg orbit in one parameter (dotted path), by pseudo-arclength.

``continue_orbit(params, "control.Kv", 0.4, guess)`` follows the orbit through ``guess``
(converged at ``params``) until the parameter reaches the target value; folds are passed.
Every converged point is reported to ``on_point`` (progress, checkpoints), and the walk
returns the branch with each point's parameter value and unknowns.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..analysis import ArclengthResult, pseudo_arclength
from ..params import Params, get_path, replace_path
from .orbit import SCALE, OrbitProblem, OrbitResult, find_orbit, unknowns_of

__all__ = ["ContinuedOrbit", "continue_orbit"]


@dataclass(frozen=True)
class ContinuedOrbit:
    branch: ArclengthResult
    orbit: OrbitResult | None   # analysed orbit at the target value (None if not reached)
    params: Params


def continue_orbit(params: Params, path: str, target: float, guess: np.ndarray, *,
                   ds: float = 0.05, ds_max: float = 0.3, max_steps: int = 120,
                   scale_p: float | None = None,
                   progress: Callable[[str], None] | None = None,
                   on_point: Callable[[float, np.ndarray], None] | None = None
                   ) -> ContinuedOrbit:
    """Follow the orbit from ``params`` (where ``guess`` is converged or close) to
    ``path = target``. The parameter is scaled by ``scale_p`` (default: the distance to go)
    so that arclength steps mean the same in every continuation."""
    p0 = get_path(params, path)
    span = scale_p or abs(target - p0) or 1.0
    problems: dict[float, OrbitProblem] = {}

    def prob(s: float) -> OrbitProblem:
        if s not in problems:
            if len(problems) > 8:
                problems.clear()
            problems[s] = OrbitProblem(replace_path(params, path, p0 + s * span *
                                                    np.sign(target - p0 or 1.0)))
        return problems[s]

    g = np.asarray(guess, dtype=float)
    u0 = unknowns_of(g) if g.size == 12 else g
    start = find_orbit(prob(0.0).params, u0, analyse=False)
    if not start.converged:
        return ContinuedOrbit(ArclengthResult("start_failed", (), start.message), None, params)
    s_end = abs(target - p0) / span

    def value(s):
        return p0 + s * span * np.sign(target - p0 or 1.0)

    branch = pseudo_arclength(
        lambda u, s: prob(s).residual(u), lambda u, s: prob(s).jacobian(u),
        unknowns_of(start.touchdown_state), 0.0, s_end, scale=SCALE, ds=ds, ds_max=ds_max,
        max_steps=max_steps, p_range=(-0.05 * s_end - 1e-9, 1.05 * s_end + 1e-9),
        progress=(None if progress is None else
                  (lambda m: progress(f"{path}: {m}"))),
        on_point=(None if on_point is None else (lambda s, u: on_point(value(s), u))))
    target_params = replace_path(params, path, target)
    if branch.status != "completed":
        return ContinuedOrbit(branch, None, target_params)
    return ContinuedOrbit(branch, find_orbit(target_params, branch.end.u), target_params)
