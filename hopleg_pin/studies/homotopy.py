"""Finding the first orbit: from an easy start to the requested parameters.

A *route* starts where the orbit is easy to find, converges it, and then moves the
parameters to the requested ones in stages, each converged orbit the guess for the next
(natural continuation with a secant predictor and step halving, every step checkpointed).
``first_orbit`` tries ``DEFAULT_ROUTES`` in order:

- ``SIM_ROUTE``: no stages. Under the default reading (Pi_A without the wheel's spin) the
  orbits of cases A, B and C are attractors: 60 hops simulated from the default touchdown
  state at the target parameters land on them and Newton polishes the last touchdown.
- ``PPI_ROUTE``: with a small foot-placement gain P_Pi = 0.002 and K_v = 0 the hopping leg
  has a stable orbit also under the reading with the wheel's spin in Pi_A (reached by
  simulating a few hundred hops); then P_Pi goes to the target's, then K_v. Under that
  reading simulating at the paper's gains does not settle (MODEL_NOTES: the flight hip loop
  is unstable in early ascent).
- ``HOLD_ROUTE``: the wheel held stiffly (stance P_r = 400, D_r = 30, a flight hold of
  40 N m/rad — a departure from the paper used only as a start); Newton converges from a
  short simulation; then the holds are relaxed. With the wheel's spin in Pi_A this branch
  folds back near P_r ~ 270 (found by pseudo-arclength), so it does not reach the paper's
  gains.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from ..analysis import ShootingResult, ShootingStatus, continuation, newton_solve
from ..body.leg import Leg
from ..hybrid.simulate import default_touchdown_state, simulate
from ..params import Params, get_path, replace_path
from .cache import params_digest
from .orbit import SCALE, OrbitProblem, OrbitResult, find_orbit, unknowns_of

__all__ = ["Route", "SIM_ROUTE", "PPI_ROUTE", "HOLD_ROUTE", "KV_ROUTE", "DEFAULT_ROUTES",
           "HOLD_START", "first_orbit", "start_guess", "HomotopyStep", "HomotopyResult",
           "homotopy_orbit", "params_at", "default_checkpoint"]


@dataclass(frozen=True)
class Route:
    """Start values ``stages[k] = ((path, start value), ...)``, moved to the target's values
    stage by stage; ``start_hops`` hops are simulated at the start to get Newton's guess."""

    name: str
    stages: tuple[tuple[tuple[str, float], ...], ...]
    start_hops: int
    steps_per_stage: int = 40
    start_must_settle: bool = True  # all start hops must complete (the start is an attractor)


#: the default reading's orbits at the paper's gains are attractors: simulate at the
#: target parameters themselves, then Newton (no stages)
SIM_ROUTE = Route("simulate", (), 60)
PPI_ROUTE = Route("ppi", ((("control.P_Pi", 0.002),), (("control.Kv", 0.0),)), 450)
HOLD_ROUTE = Route("hold", ((("control.Pr", 400.0), ("control.Dr", 30.0)),
                            (("control.flight_wheel_hold", 40.0),)), 12,
                   start_must_settle=False)
HOLD_START = HOLD_ROUTE.stages
#: from a converged orbit of case B to another K_v (A, C): one stage
KV_ROUTE = Route("kv", ((("control.Kv", 0.0),),), 0)
#: tried in this order by ``first_orbit`` (and ``hopleg orbit`` without a cached guess)
DEFAULT_ROUTES = (SIM_ROUTE, PPI_ROUTE)


def _interp(v0: float, v1: float, s: float) -> float:
    # stiffnesses and dampings spanning decades: geometric when both ends are positive
    if v0 > 0 and v1 > 0 and max(v0, v1) / min(v0, v1) > 10:
        return v0 * (v1 / v0) ** s
    return (1 - s) * v0 + s * v1


def params_at(target: Params, stage: int, s: float,
              start: Sequence = PPI_ROUTE.stages) -> Params:
    """Parameters in stage ``stage`` at s in [0, 1]: earlier stages at the target, this one
    interpolated, later ones still at their start values."""
    p = target
    for k, group in enumerate(start):
        for path, v0 in group:
            v1 = get_path(target, path)
            w = 1.0 if k < stage else (s if k == stage else 0.0)
            p = replace_path(p, path, float(_interp(v0, v1, w)))
    return p


@dataclass(frozen=True)
class HomotopyStep:
    stage: int
    s: float
    converged: bool
    iterations: int
    residual_norm: float


@dataclass(frozen=True)
class HomotopyResult:
    status: str                 # 'converged', 'homotopy step failed at ...', 'no start'
    orbit: OrbitResult | None
    steps: tuple[HomotopyStep, ...] = field(default_factory=tuple)
    message: str = ""


def default_checkpoint(target: Params) -> Path:
    """Where an interrupted homotopy for ``target`` is resumed from."""
    root = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "hopleg"
    return root / f"homotopy-{params_digest(target)}.json"


def _load_checkpoint(path: Path | None, target: Params, route: Route):
    if path is None or not path.exists():
        return None
    try:
        d = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    if d.get("params_digest") != params_digest(target) or d.get("route") != route.name:
        return None
    return int(d["stage"]), float(d["s"]), np.array(d["u"])


def _save_checkpoint(path: Path | None, target: Params, route: Route, stage: int, s: float,
                     u: np.ndarray) -> None:
    if path is None:
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".part")
    tmp.write_text(json.dumps(dict(params_digest=params_digest(target), route=route.name,
                                   stage=stage, s=s, u=[float(v) for v in u])))
    tmp.replace(path)


def start_guess(p: Params, hops: int, must_settle: bool = True, *,
                progress: Callable[[str], None] | None = None) -> np.ndarray:
    """The last touchdown state of ``hops`` hops simulated from the default touchdown
    (``must_settle``: all of them must complete, else a good-enough last hop will do)."""
    leg = Leg(p)

    def hop_done(k: int, n: int) -> None:
        if progress is not None and k % max(1, n // 10) == 0:
            progress(f"homotopy: start simulation, hop {k}/{n}")

    res = simulate(leg, hops=hops, x0=default_touchdown_state(leg), sample_dt=0.05,
                   progress=hop_done)
    if not res.hops or (must_settle and len(res.hops) < hops):
        raise RuntimeError(f"the start simulation ended after {len(res.hops)} of {hops} hops "
                           f"({res.status.value}: {res.message}); the route's start is not "
                           f"an attractor here")
    x = np.array(res.hops[-1].touchdown_state)
    x[0] = 0.0
    if p.readings.stance_wheel_angle == "absolute":
        # a start that swung the leg over has th1 wound by 2 pi; with the absolute wheel
        # angle no law depends on th1 but through sin/cos, so report the same configuration
        x[2] = math.remainder(x[2], 2 * math.pi)
    return x


def first_orbit(target: Params, *, routes: Sequence[Route] = DEFAULT_ROUTES,
                checkpoint: Path | None = None,
                progress: Callable[[str], None] | None = None) -> HomotopyResult:
    """The first route of ``routes`` that converges at ``target`` (its result), else the
    last route's failure, its message listing why each route failed."""
    say = progress or (lambda msg: None)
    failures = []
    res = None
    for route in routes:
        say(f"orbit: route {route.name!r}")
        res = homotopy_orbit(target, route=route, checkpoint=checkpoint, progress=say)
        if res.status == "converged":
            return res
        failures.append(f"route {route.name!r}: {res.status}"
                        + (f" ({res.message})" if res.message else ""))
        say(failures[-1])
    return dataclasses.replace(res, message="; ".join(failures))


def homotopy_orbit(target: Params, *, route: Route = PPI_ROUTE,
                   guess: np.ndarray | None = None, checkpoint: Path | None = None,
                   progress: Callable[[str], None] | None = None) -> HomotopyResult:
    """Converge the orbit at the route's start, then move stage by stage to ``target``.

    With ``checkpoint`` every converged step is saved there and a later call for the same
    target and route resumes from the last one (an interruption loses at most one step).
    """
    say = progress or (lambda msg: None)
    steps: list[HomotopyStep] = []
    resume = _load_checkpoint(checkpoint, target, route) if guess is None else None
    first_stage, s_from = 0, 0.0
    if resume is not None:
        first_stage, s_from, u = resume
        say(f"homotopy: resuming from {checkpoint} (stage {first_stage + 1}, s={s_from:.4f})")
    else:
        p0 = params_at(target, 0, 0.0, route.stages)
        try:
            if guess is None:
                say(f"homotopy: simulating {route.start_hops} hops at the start of route "
                    f"{route.name!r}")
            g = start_guess(p0, route.start_hops, route.start_must_settle,
                            progress=say) if guess is None \
                else np.asarray(guess, dtype=float)
        except RuntimeError as e:
            return HomotopyResult("no start", None, (), str(e))
        u = unknowns_of(g) if g.size == 12 else g
    for stage in range(first_stage, len(route.stages)):
        def solve_at(s: float, guess_u: np.ndarray, stage=stage) -> ShootingResult:
            prob = OrbitProblem(params_at(target, stage, s, route.stages))
            sol = newton_solve(prob.residual, guess_u, jacobian=prob.jacobian, scale=SCALE,
                               tol=1e-9, max_iter=12)
            ok = sol.status == ShootingStatus.CONVERGED
            steps.append(HomotopyStep(stage, s, ok, sol.iterations, float(sol.residual_norm)))
            if ok:
                _save_checkpoint(checkpoint, target, route, stage, s, sol.u)
            say(f"homotopy stage {stage + 1}/{len(route.stages)} s={s:.4f}: "
                f"{sol.status.value}, |r|={sol.residual_norm:.2e}, {sol.iterations} it")
            return sol

        s0 = s_from if stage == first_stage else 0.0
        grid = np.linspace(0.0, 1.0, route.steps_per_stage + 1)
        grid = np.concatenate([[s0], grid[grid > s0]])
        cont = continuation(solve_at, grid, u, secant=True,
                            min_step=1.0 / (64 * route.steps_per_stage))
        if cont.status.value != "completed":
            orbit = None
            if cont.points:
                last = cont.points[-1]
                orbit = find_orbit(params_at(target, stage, last.p, route.stages), last.u)
            return HomotopyResult(f"homotopy step failed at stage {stage + 1}, "
                                  f"s={cont.failed_at:.4g}", orbit, tuple(steps), cont.message)
        u = cont.points[-1].u
        if stage + 1 < len(route.stages):
            _save_checkpoint(checkpoint, target, route, stage + 1, 0.0, u)
    orbit = find_orbit(target, u)
    return HomotopyResult("converged" if orbit.converged else orbit.status, orbit,
                          tuple(steps), "")
