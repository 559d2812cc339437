"""Finding the first orbit: a homotopy from a held wheel to the requested parameters.

Simulating from a guess does not find the paper's orbits (MODEL_NOTES: the flight hip loop is
unstable in early ascent). With the wheel held stiffly (stance P_r, D_r large and a flight
hold on the wheel angle, a departure from the paper used only here) the hop is tame and
Newton converges from a simulated guess; the path then relaxes the hold step by step to the
requested parameters, each converged orbit the guess for the next.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from ..analysis import ShootingStatus, pseudo_arclength
from ..hybrid.simulate import default_touchdown_state, simulate
from ..body.leg import Leg
from ..params import Params, replace_path
from .cache import params_digest
from .orbit import OrbitProblem, OrbitResult, find_orbit, unknowns_of

__all__ = ["HOLD_START", "HomotopyStep", "HomotopyResult", "homotopy_orbit", "params_at"]

#: the held-wheel start, relaxed in stages: (dotted path, start value) pairs; the end value
#: of each is the target's own. Stage 1 softens the stance wheel law, stage 2 removes the
#: flight hold (MODEL_NOTES: relaxing the stance hold first keeps Newton on the family).
HOLD_START = ((("control.Pr", 400.0), ("control.Dr", 30.0)),
              (("control.flight_wheel_hold", 40.0),))


def _interp(v0: float, v1: float, s: float) -> float:
    # stiffnesses and dampings: geometric when both ends are positive
    if v0 > 0 and v1 > 0:
        return v0 * (v1 / v0) ** s
    return (1 - s) * v0 + s * v1


def params_at(target: Params, stage: int, s: float, start=HOLD_START) -> Params:
    """Parameters in stage ``stage`` at s in [0, 1]: earlier stages at the target, this one
    interpolated, later ones still at their start values."""
    p = target
    for k, group in enumerate(start):
        for path, v0 in group:
            sec, name = path.split(".")
            v1 = getattr(getattr(target, sec), name)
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


def default_checkpoint(target: Params) -> Path:
    """Where an interrupted homotopy for ``target`` is resumed from."""
    root = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "hopleg"
    return root / f"homotopy-{params_digest(target)}.json"


def _load_checkpoint(path: Path | None, target: Params):
    if path is None or not path.exists():
        return None
    try:
        d = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    if d.get("params_digest") != params_digest(target):
        return None
    return int(d["stage"]), float(d["s"]), np.array(d["u"])


def _save_checkpoint(path: Path | None, target: Params, stage: int, s: float,
                     u: np.ndarray) -> None:
    if path is None:
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".part")
    tmp.write_text(json.dumps(dict(params_digest=params_digest(target), stage=stage, s=s,
                                   u=[float(v) for v in u])))
    tmp.replace(path)


def homotopy_orbit(target: Params, *, guess: np.ndarray | None = None, ds: float = 0.05,
                   start=HOLD_START, checkpoint: Path | None = None,
                   progress: Callable[[str], None] | None = None) -> HomotopyResult:
    """Converge the held-wheel orbit, then relax each stage in s from 0 to 1 by
    pseudo-arclength continuation (folds of the branch are passed, not stopped at).

    With ``checkpoint`` every converged step is saved there, and a later call with the same
    target resumes from the last saved step (an interrupted run loses at most one step).
    """
    from ..analysis import newton_solve
    from .orbit import SCALE

    say = progress or (lambda msg: None)
    steps: list[HomotopyStep] = []
    resume = _load_checkpoint(checkpoint, target) if guess is None else None
    first_stage, s_from = 0, 0.0
    if resume is not None:
        first_stage, s_from, u = resume
        say(f"homotopy: resuming from {checkpoint} (stage {first_stage + 1}, s={s_from:.4f})")
    else:
        try:
            g = _start_guess(params_at(target, 0, 0.0, start)) if guess is None \
                else np.asarray(guess, dtype=float)
        except RuntimeError as e:
            return HomotopyResult("no start", None, (), str(e))
        u = unknowns_of(g) if g.size == 12 else g
    for stage in range(first_stage, len(start)):
        problems: dict[float, OrbitProblem] = {}

        def prob_at(s: float, stage=stage) -> OrbitProblem:
            if s not in problems:
                if len(problems) > 8:
                    problems.clear()
                problems[s] = OrbitProblem(params_at(target, stage, s, start))
            return problems[s]

        s0 = s_from if stage == first_stage else 0.0
        sol = newton_solve(prob_at(s0).residual, u, jacobian=prob_at(s0).jacobian,
                           scale=SCALE, tol=1e-9, max_iter=12)
        steps.append(HomotopyStep(stage, s0, sol.status == ShootingStatus.CONVERGED,
                                  sol.iterations, float(sol.residual_norm)))
        if sol.status != ShootingStatus.CONVERGED:
            return HomotopyResult(f"homotopy start failed at stage {stage + 1}, s={s0:.4g}",
                                  None, tuple(steps), sol.message)
        say(f"homotopy stage {stage + 1}/{len(start)}: converged at s={s0:.4f}")

        def on_point(s: float, uu: np.ndarray, stage=stage) -> None:
            steps.append(HomotopyStep(stage, s, True, 0, 0.0))
            _save_checkpoint(checkpoint, target, stage, s, uu)

        arc = pseudo_arclength(lambda uu, s: prob_at(s).residual(uu),
                               lambda uu, s: prob_at(s).jacobian(uu), sol.u, s0, 1.0,
                               scale=SCALE, ds=ds, ds_min=1e-4, ds_max=0.3, max_steps=80,
                               p_range=(-0.05, 1.05),
                               progress=lambda m, k=stage: say(f"stage {k + 1}: {m}"),
                               on_point=on_point)
        if arc.status != "completed":
            orbit = None
            if arc.end is not None:
                orbit = find_orbit(params_at(target, stage, arc.end.p, start), arc.end.u)
            return HomotopyResult(f"homotopy step failed at stage {stage + 1}, "
                                  f"s={arc.end.p if arc.end else s0:.4g}", orbit,
                                  tuple(steps), arc.message)
        u = arc.end.u
        if stage + 1 < len(start):
            _save_checkpoint(checkpoint, target, stage + 1, 0.0, u)
    orbit = find_orbit(target, u)
    return HomotopyResult("converged" if orbit.converged else orbit.status, orbit,
                          tuple(steps), "")
