"""Continuation of leg orbits with the one walker (:func:`..analysis.pseudo_arclength`).

:class:`OrbitBranch` is the leg's side of the walker: ``F(u, p)`` is the shooting residual
and its Jacobian from ONE variational period, ``F_p`` a forward difference in ``p`` costing
one plain (non-variational) period, and ``info(u, p)`` the point's multipliers, event
signature and hop, read from the variational run the corrector has just made (no extra
period). It counts the periods it ran.

``continue_orbit(params, "control.Kv", 0.4, guess)`` follows the orbit through ``guess`` to
``control.Kv = 0.4``; ``line_walk(start, target, u0, name)`` follows an orbit converged at
``start`` to ``target`` along the straight line in parameter space (every differing number
interpolated together, s from 0 to 1); the start policy (:mod:`.start`) uses it to reach a
named case's orbit at other parameters.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..analysis import (MAX_EXTRA, MAX_JUMPS, ArclengthResult, ArclengthStatus, PointInfo,
                        SectionBranch, jump_beyond, pseudo_arclength, stopped_short)
from ..leg.hybrid.simulate import Hop, hops_of_run
from ..config import get_path, replace_path
from ..leg.params import Params
from .orbit import SCALE, OrbitProblem, OrbitResult, find_orbit, state_of, unknowns_of

__all__ = ["OrbitBranch", "OrbitData", "ContinuedOrbit", "continue_orbit", "get_path",
           "interpolate_params", "parameter_distance", "differing_numbers",
           "LineWalk", "line_walk", "jump_beyond", "stopped_short", "MAX_JUMPS", "MAX_EXTRA"]


@dataclass(frozen=True)
class OrbitData:
    """The leg's part of a point's :class:`PointInfo`."""

    touchdown_state: np.ndarray
    floquet: object
    hop: Hop | None


class OrbitBranch(SectionBranch):
    """The orbit of ``params_of(p)`` as a problem for the walker (see the module doc)."""

    def __init__(self, params_of: Callable[[float], Params], *, fp_step: float = 1e-5,
                 keep: int = 4):
        self.params_of = params_of
        super().__init__(lambda p: OrbitProblem(params_of(p)), fp_step=fp_step, keep=keep)

    def point_info(self, prob, u, M, DP, run) -> PointInfo:
        x0 = state_of(u)
        fl = prob.floquet(M, x0)
        hops, _ = hops_of_run(prob.system, run, x0)
        return PointInfo(tuple(complex(z) for z in fl.nontrivial),
                         tuple(e.label for e in run.events),
                         OrbitData(x0, fl, hops[0] if hops else None),
                         tuple(float(e.t) for e in run.events))


@dataclass(frozen=True)
class ContinuedOrbit:
    branch: ArclengthResult
    orbit: OrbitResult | None   # analysed orbit at the target (None if not reached)
    params: Params

    @property
    def reached(self) -> bool:
        return self.orbit is not None and self.orbit.converged


def _walk(params_of, u_start, p0: float, p1: float, *, ds, ds_max, max_steps, progress,
          on_point, label) -> tuple[ArclengthResult, OrbitBranch]:
    orbit = OrbitBranch(params_of)
    start = orbit.solve(u_start, p0)
    if not start.converged:
        return ArclengthResult(ArclengthStatus.START_FAILED, (),
                               f"start: {start.status.value} {start.message}"), orbit
    say = None if progress is None else (lambda m: progress(f"{label}: {m}"))
    branch = pseudo_arclength(
        orbit.F, start.u, p0, p_end=p1, scale=SCALE, p_scale=None, ds=ds * abs(p1 - p0),
        ds_min=1e-3 * ds * abs(p1 - p0), ds_max=ds_max * abs(p1 - p0), max_steps=max_steps,
        F_p=orbit.F_p, progress=say,
        on_point=on_point)
    return branch, orbit


def continue_orbit(params: Params, path: str, target: float, guess: np.ndarray, *,
                   ds: float = 0.1, ds_max: float = 0.3, max_steps: int = 120,
                   progress: Callable[[str], None] | None = None,
                   on_point: Callable | None = None) -> ContinuedOrbit:
    """Follow the orbit from ``params`` (``guess`` converged there or close) to
    ``path = target``; arclength is measured with the parameter scaled by the distance to
    go, so ``ds`` means the same fraction of the way in every continuation."""
    p0 = get_path(params, path)
    g = np.asarray(guess, dtype=float)
    u0 = unknowns_of(g) if g.size == 12 else g
    branch, _ = _walk(lambda v: replace_path(params, path, v), u0, p0, float(target), ds=ds,
                      ds_max=ds_max, max_steps=max_steps, progress=progress,
                      on_point=on_point, label=path)
    target_params = replace_path(params, path, target)
    if branch.status is not ArclengthStatus.COMPLETED:
        return ContinuedOrbit(branch, None, target_params)
    return ContinuedOrbit(branch, find_orbit(target_params, branch.end.u), target_params)


# ------------------------------------------------------------------ far from the cache

def _numbers(p: Params, prefix="") -> dict:
    """{dotted path: value} of every numeric leaf (SI units), and the other leaves."""
    out = {}
    for f in dataclasses.fields(p):
        if f.name in ("cases", "source"):
            continue
        v = getattr(p, f.name)
        key = f"{prefix}{f.name}"
        if dataclasses.is_dataclass(v):
            out.update(_numbers(v, key + "."))
        else:
            out[key] = v
    return out


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def differing_numbers(a: Params, b: Params) -> dict:
    """{dotted path: (value in a, value in b)} of the numbers that differ (SI units)."""
    na, nb = _numbers(a), _numbers(b)
    return {k: (na[k], nb[k]) for k in _differences(a, b)[0]}


def _differences(a: Params, b: Params):
    """(numeric paths that differ, other paths that differ, except the body's name)."""
    na, nb = _numbers(a), _numbers(b)
    num = [k for k in na if _is_number(na[k]) and na[k] != nb[k]]
    other = [k for k in na if not _is_number(na[k]) and na[k] != nb[k] and k != "body.name"]
    return num, other


def interpolate_params(a: Params, b: Params, s: float) -> Params:
    """``a`` with every numeric field moved to ``(1 - s) a + s b`` (all together, so that
    constraints such as the body's fractions summing to 1 hold on the way); the other
    fields must agree (the body's name and the cases are ``b``'s)."""
    num, other = _differences(a, b)
    if other:
        raise ValueError(f"cannot interpolate: {', '.join(other)} differ")

    def rec(x, y, prefix):
        changes = {}
        for f in dataclasses.fields(x):
            if f.name in ("cases", "source"):
                continue
            vx, vy = getattr(x, f.name), getattr(y, f.name)
            key = f"{prefix}{f.name}"
            if dataclasses.is_dataclass(vx):
                sub = rec(vx, vy, key + ".")
                if sub is not vx:
                    changes[f.name] = sub
            elif key in num:
                changes[f.name] = float((1.0 - s) * vx + s * vy)
            elif key == "body.name" and vx != vy:
                changes[f.name] = vy
        return dataclasses.replace(x, **changes) if changes else x

    return dataclasses.replace(rec(a, b, ""), cases=b.cases, source=b.source)


def parameter_distance(a: Params, b: Params) -> float:
    """The relative distance of two parameter sets: the root of the sum of squared
    relative differences of their numbers (inf when a non-numeric field differs, as no
    straight line joins them)."""
    na, nb = _numbers(a), _numbers(b)
    num, other = _differences(a, b)
    if other:
        return math.inf
    return math.sqrt(sum(((na[k] - nb[k]) / max(abs(na[k]), abs(nb[k]))) ** 2 for k in num))


@dataclass(frozen=True)
class LineWalk:
    """A walk along the straight line in parameter space from ``start`` (s = 0) to
    ``target`` (s = 1): the last walk's branch and the jumps made on the way, each
    (s where the walk stopped, s where Newton beyond it converged). After a jump the
    orbit may lie on another branch than the start's."""

    branch: ArclengthResult
    jumps: tuple[tuple[float, float], ...] = ()
    points: int = 0                      # converged points of all the walks

    @property
    def arrived(self) -> bool:
        return self.branch.status is ArclengthStatus.COMPLETED


def line_walk(start: Params, target: Params, u0, name: str, *, ds: float = 0.1,
              ds_max: float = 0.34, max_steps: int = 40,
              say: Callable[[str], None] | None = None) -> LineWalk:
    """The walk from the orbit ``u0`` converged at ``start`` to ``target`` along the
    straight line in parameter space (every differing number interpolated together, s from
    0 to 1); where the walk stops short (a fold, an event change, a crawl) Newton jumps past
    it (:func:`jump_beyond`), at most ``MAX_JUMPS`` times."""
    say = say or (lambda m: None)
    num, _ = _differences(start, target)
    say(f"continuing cached orbit {name!r} to the target along s in [0, 1] "
        f"({len(num)} parameters: {', '.join(num[:6])}{', ...' if len(num) > 6 else ''})")
    s0, u, jumps, points = 0.0, u0, [], 0
    for n_jumps in range(MAX_JUMPS + 1):
        branch, orbit = _walk(lambda s, a=start: interpolate_params(a, target, s), u, s0,
                              1.0, ds=ds, ds_max=ds_max, max_steps=max_steps, progress=say,
                              on_point=None, label=f"from {name}")
        points += len(branch.points)
        if n_jumps == MAX_JUMPS or not stopped_short(branch):
            break
        jump = jump_beyond(orbit, branch, ds * (1.0 - s0))
        if jump is None:
            break
        far = max(q.p for q in branch.points)
        s0, u = jump
        jumps.append((far, s0))
        say(f"from {name}: the walk stopped at s={far:.4g} ({branch.status.value}); Newton "
            f"beyond it converged at s={s0:.4g} (possibly another branch): walking on")
    if branch.status is not ArclengthStatus.COMPLETED:
        say(f"from {name}: {branch.status.value} ({branch.message})")
    return LineWalk(branch, tuple(jumps), points)
