"""Finding the first orbit: from an easy start to the requested parameters.

A *route* starts where the orbit is easy to find, converges it, and then moves the
parameters to the requested ones in stages, each stage walked by the continuation walker
(pseudo-arclength in the stage's s from 0 to 1, every converged point checkpointed).
``first_orbit`` tries ``DEFAULT_ROUTES`` in order (the start policy, :mod:`.start`, calls
it when no cached orbit leads to the target). Where a stage's walk stops short of the stage's end (its branch folds back, or an
event change ends the smooth branch), the stage jumps past it by Newton at a fixed s just
beyond (:func:`.continuation.jump_beyond`, onto another branch, as natural continuation
would) and walks on from there, at most ``MAX_JUMPS`` times; the jump is in the result's steps.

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
from enum import Enum
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from ..analysis import ArclengthStatus, pseudo_arclength
from ..leg.body.leg import Leg
from ..files import write_atomic
from ..leg.hybrid.simulate import default_touchdown_state, simulate
from ..config import get_path, replace_path
from ..leg.params import Params
from ..leg.cache import params_digest
from .continuation import MAX_EXTRA, MAX_JUMPS, OrbitBranch, jump_beyond, stopped_short
from .orbit import SCALE, OrbitResult, find_orbit, unknowns_of

__all__ = ["Route", "SIM_ROUTE", "PPI_ROUTE", "HOLD_ROUTE", "KV_ROUTE", "DEFAULT_ROUTES",
           "HOLD_START", "first_orbit", "start_guess", "HomotopyStep", "HomotopyResult",
           "HomotopyStatus",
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
    """A converged point of a stage's walk (what the walker spent on it)."""

    stage: int
    s: float
    converged: bool
    iterations: int
    residual_norm: float
    periods: int = 0
    failed_steps: int = 0
    jumped: bool = False     # reached by Newton past where the stage's walk stopped short


class HomotopyStatus(Enum):
    CONVERGED = "converged"
    STEP_FAILED = "homotopy step failed"   # a stage's walk ended before s = 1
    NO_START = "no start"                  # the route's start could not be converged
    NOT_CONVERGED = "not converged"        # Newton at the target itself failed


@dataclass(frozen=True)
class HomotopyResult:
    """``orbit``: at the target when converged; after a failed stage, the last converged
    point of the path (at *other* parameters: ``orbit.params``). ``failed_stage`` (1-based)
    and ``failed_at`` (its s) say where a walk ended."""

    status: HomotopyStatus
    orbit: OrbitResult | None
    steps: tuple[HomotopyStep, ...] = field(default_factory=tuple)
    message: str = ""
    failed_stage: int | None = None
    failed_at: float | None = None
    route: str = ""

    @property
    def converged(self) -> bool:
        return self.status is HomotopyStatus.CONVERGED

    def describe(self) -> str:
        """One line: the status and, after a failed stage, where."""
        if self.status is HomotopyStatus.STEP_FAILED:
            return (f"{self.status.value} at stage {self.failed_stage}, "
                    f"s={self.failed_at:.4g}")
        return self.status.value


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
    write_atomic(path, json.dumps(dict(params_digest=params_digest(target), route=route.name,
                                       stage=stage, s=s, u=[float(v) for v in u])))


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
    """The orbit at ``target`` without any cached orbit: the first route of ``routes`` that
    converges; else the last route's failure, its message listing why each try failed."""
    say = progress or (lambda msg: None)
    failures = []
    res = None
    for route in routes:
        say(f"orbit: route {route.name!r}")
        res = homotopy_orbit(target, route=route, checkpoint=checkpoint, progress=say)
        if res.converged:
            return res
        failures.append(f"route {route.name!r}: {res.describe()}"
                        + (f" ({res.message})" if res.message else ""))
        say(failures[-1])
    if res is None:
        return HomotopyResult(HomotopyStatus.NO_START, None, (), "; ".join(failures))
    return dataclasses.replace(res, message="; ".join(failures))


def homotopy_orbit(target: Params, *, route: Route = PPI_ROUTE,
                   guess: np.ndarray | None = None, checkpoint: Path | None = None,
                   progress: Callable[[str], None] | None = None) -> HomotopyResult:
    """Converge the orbit at the route's start, then walk stage by stage to ``target``.

    With ``checkpoint`` every converged point is saved there and a later call for the same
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
            return HomotopyResult(HomotopyStatus.NO_START, None, (), str(e), route=route.name)
        u = unknowns_of(g) if g.size == 12 else g
    n = len(route.stages)
    for stage in range(first_stage, n):
        s0 = s_from if stage == first_stage else 0.0
        orbit = OrbitBranch(lambda s, stage=stage: params_at(target, stage, s, route.stages))
        start = orbit.solve(u, s0)
        if not start.converged:
            return HomotopyResult(HomotopyStatus.NO_START if stage == 0 and s0 == 0.0 else
                                  HomotopyStatus.STEP_FAILED, None, tuple(steps),
                                  f"Newton at stage {stage + 1}, s={s0:.4g}: "
                                  f"{start.status.value} {start.message}", stage + 1, s0,
                                  route.name)

        def on_point(q, stage=stage):
            steps.append(HomotopyStep(stage, q.p, True, q.iterations,
                                      q.residuals[-1] if q.residuals else 0.0,
                                      q.evaluations, q.failed_steps))
            _save_checkpoint(checkpoint, target, route, stage, q.p, q.u)
            say(f"homotopy stage {stage + 1}/{n} s={q.p:.4f}: {q.iterations} corrector "
                f"steps, {q.evaluations} periods")

        h = 1.0 / route.steps_per_stage
        u_from = start.u
        for _ in range(MAX_JUMPS + 1):
            # the stage's grid of s (steps of h) makes a crawl visible: a walk that makes
            # MAX_EXTRA points in a row without reaching the next one stops short and jumps
            walk = pseudo_arclength(orbit.F, u_from, s0, p_end=1.0, scale=SCALE,
                                    p_scale=None, ds=2 * h, ds_min=h / 64, ds_max=8 * h,
                                    max_steps=20 * route.steps_per_stage, F_p=orbit.F_p,
                                    targets=[k * h for k in range(1, route.steps_per_stage)
                                             if k * h > s0],
                                    max_extra=MAX_EXTRA, on_point=on_point)
            if not stopped_short(walk):
                break
            jump = jump_beyond(orbit, walk, h)
            if jump is None:
                break
            s0, u_from = jump
            steps.append(HomotopyStep(stage, s0, True, 0, 0.0, 0, 0, jumped=True))
            _save_checkpoint(checkpoint, target, route, stage, s0, u_from)
            say(f"homotopy stage {stage + 1}/{n}: the walk stopped at "
                f"s={max(q.p for q in walk.points):.4f} ({walk.status.value}); Newton beyond "
                f"it converged at s={s0:.4f} (another branch): walking on from there")
        if walk.status is not ArclengthStatus.COMPLETED:
            last = walk.end
            orbit_last = None
            if last is not None:
                orbit_last = find_orbit(params_at(target, stage, last.p, route.stages), last.u)
            at = last.p if last is not None else s0
            return HomotopyResult(HomotopyStatus.STEP_FAILED, orbit_last, tuple(steps),
                                  f"{walk.status.value}: {walk.message}", stage + 1, at,
                                  route.name)
        u = walk.end.u
        if stage + 1 < n:
            _save_checkpoint(checkpoint, target, route, stage + 1, 0.0, u)
    orbit = find_orbit(target, u)
    return HomotopyResult(HomotopyStatus.CONVERGED if orbit.converged else
                          HomotopyStatus.NOT_CONVERGED, orbit, tuple(steps),
                          "" if orbit.converged else orbit.message, route=route.name)
