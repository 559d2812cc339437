"""Finding the first orbit: a homotopy from a held wheel to the requested parameters.

Simulating from a guess does not find the paper's orbits (MODEL_NOTES: the flight hip loop is
unstable in early ascent). With the wheel held stiffly (stance P_r, D_r large and a flight
hold on the wheel angle, a departure from the paper used only here) the hop is tame and
Newton converges from a simulated guess; the path then relaxes the hold step by step to the
requested parameters, each converged orbit the guess for the next.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..analysis import ContinuationStatus, ShootingResult, ShootingStatus, continuation
from ..hybrid.simulate import default_touchdown_state, simulate
from ..body.leg import Leg
from ..params import Params, replace_path
from .orbit import OrbitProblem, OrbitResult, find_orbit, unknowns_of

__all__ = ["HOLD_START", "HomotopyStep", "HomotopyResult", "homotopy_orbit", "params_at"]

#: the held-wheel start: (dotted path, start value); the end value is the target's own
HOLD_START = (("control.flight_wheel_hold", 40.0), ("control.Pr", 400.0), ("control.Dr", 30.0))


def params_at(target: Params, s: float, start=HOLD_START) -> Params:
    """Parameters at homotopy parameter s in [0, 1] (0: held wheel, 1: target); stiffnesses
    and dampings are interpolated geometrically when both ends are positive."""
    p = target
    for path, v0 in start:
        sec, name = path.split(".")
        v1 = getattr(getattr(target, sec), name)
        if v0 > 0 and v1 > 0:
            v = v0 * (v1 / v0) ** s
        else:
            v = (1 - s) * v0 + s * v1
        p = replace_path(p, path, float(v))
    return p


@dataclass(frozen=True)
class HomotopyStep:
    s: float
    converged: bool
    iterations: int
    residual_norm: float
    mean_velocity: float | None = None
    theta_r_range: float | None = None


@dataclass(frozen=True)
class HomotopyResult:
    status: str                 # 'converged' or 'homotopy step failed at s=...' or 'no start'
    orbit: OrbitResult | None
    steps: tuple[HomotopyStep, ...] = field(default_factory=tuple)
    message: str = ""


def _start_guess(p: Params, hops: int = 12) -> np.ndarray:
    leg = Leg(p)
    res = simulate(leg, hops=hops, x0=default_touchdown_state(leg))
    if not res.hops:
        raise RuntimeError(f"the start simulation did not complete a hop ({res.status.value})")
    return np.array(res.hops[-1].touchdown_state)


def homotopy_orbit(target: Params, *, guess: np.ndarray | None = None, n_steps: int = 12,
                   start=HOLD_START,
                   progress: Callable[[str], None] | None = None) -> HomotopyResult:
    """Converge the held-wheel orbit, then continue in s from 0 to 1 to ``target``."""
    say = progress or (lambda msg: None)
    p0 = params_at(target, 0.0, start)
    try:
        g = _start_guess(p0) if guess is None else np.asarray(guess, dtype=float)
    except RuntimeError as e:
        return HomotopyResult("no start", None, (), str(e))
    steps: list[HomotopyStep] = []

    def solve_at(s: float, u: np.ndarray) -> ShootingResult:
        from ..analysis import newton_solve
        from .orbit import SCALE
        prob = OrbitProblem(params_at(target, s, start))
        sol = newton_solve(prob.residual, u, jacobian=prob.jacobian, scale=SCALE, tol=1e-9,
                           max_iter=15)
        steps.append(HomotopyStep(s, sol.status == ShootingStatus.CONVERGED, sol.iterations,
                                  float(sol.residual_norm)))
        say(f"homotopy s={s:.4f}: {sol.status.value}, |r|={sol.residual_norm:.2e}, "
            f"{sol.iterations} iterations")
        return sol

    u0 = unknowns_of(g) if g.size == 12 else g
    cont = continuation(solve_at, np.linspace(0.0, 1.0, n_steps + 1), u0,
                        min_step=1.0 / (64 * n_steps), secant=True)
    if cont.status != ContinuationStatus.COMPLETED:
        last = cont.points[-1].u if cont.points else None
        orbit = None
        if last is not None:
            orbit = find_orbit(params_at(target, cont.points[-1].p, start), last)
        return HomotopyResult(f"homotopy step failed at s={cont.failed_at:.4g}", orbit,
                              tuple(steps), cont.message)
    orbit = find_orbit(target, cont.points[-1].u)
    return HomotopyResult("converged" if orbit.converged else orbit.status, orbit,
                          tuple(steps), cont.message)
