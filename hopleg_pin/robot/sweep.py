"""Continuation of a walker's gait in one parameter with the one walker of the analysis
layer (:func:`..analysis.pseudo_arclength`) and its bifurcation locator
(:func:`..analysis.locate_bifurcations`): this module is only the robot's side of the
problem, ``F(u, p)`` (the shooting residual and its Jacobian from one variational step),
``F_p`` (a forward difference in p) and ``info`` (the step's multipliers and events), as the
leg's :class:`~hopleg_pin.studies.continuation.OrbitBranch` is the leg's.

``sweep_gait(params, "ground.slope_deg", -5, -3, 0.25, guess)`` walks from the parameter's
own value both ways over the grid ``value0 + k step`` within [lo, hi], going on past a
bifurcation (the period-one gait after its first period doubling is unstable, and the walk
follows it), and locates every stability change on the branch, and every crossing of a
bound of the description's ``model.feasible`` (:mod:`.feasibility`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..analysis import (MAX_EXTRA, MAX_JUMPS, ArclengthPoint, ArclengthStatus, BranchPoint,
                        BranchSolver, PointInfo, PointKind, SectionBranch, SimulationFailed,
                        grid_values, locate_bifurcations, locate_limit_crossings,
                        pseudo_arclength, stopped_short)
from ..config import get_path, replace_path
from .description import RobotParams
from .feasibility import is_feasible, shifted_margins
from .indicators import indicator_function
from .orbit import WalkerOrbitProblem, nontrivial_of, orbit_problem, section_multipliers

__all__ = ["GaitBranch", "GaitPoint", "GaitSweep", "sweep_gait"]


class GaitBranch(SectionBranch):
    """The gait of ``params`` with ``path`` at p, as a problem for the walker; the chart's
    solved coordinate is carried from point to point (its Newton's warm start)."""

    def __init__(self, params: RobotParams, path: str, fp_step: float = 1e-6):
        self.params, self.path = params, path
        self._solved = None
        super().__init__(lambda p: orbit_problem(replace_path(params, path, p)),
                         fp_step=fp_step)

    def problem(self, p: float) -> WalkerOrbitProblem:
        prob = super().problem(p)
        prob._q_solved = self._solved
        return prob

    def _period(self, u, p):
        out = super()._period(u, p)
        self._solved = self._problems[float(p)]._q_solved
        return out

    def point_info(self, prob, u, M, DP, run) -> PointInfo:
        nontrivial = nontrivial_of(section_multipliers(DP))
        x0 = prob.state_of(u)
        record = indicator_function(prob.params.model.indicators, prob.params.source)
        rec = record(prob.system, run, prob.system.reset(x0))
        return PointInfo(tuple(complex(z) for z in nontrivial),
                         tuple(e.name for e in run.events), (x0, rec),
                         tuple(float(e.t) for e in run.events))


@dataclass(frozen=True)
class GaitPoint:
    value: float
    stable: bool
    spectral_radius: float
    multipliers: tuple[complex, ...]
    step: dict
    state: tuple
    kind: str = "grid"
    feasible: bool | None = None     # by the description's model.feasible (None: no rule)

    def to_dict(self) -> dict:
        return dict(value=self.value, stable=self.stable, feasible=self.feasible,
                    spectral_radius=self.spectral_radius,
                    multipliers=[[z.real, z.imag] for z in self.multipliers],
                    state=list(self.state), kind=self.kind, **self.step)


@dataclass(frozen=True)
class GaitSweep:
    path: str
    start_value: float
    points: tuple[GaitPoint, ...]
    ends: dict
    bifurcations: tuple[dict, ...] = field(default_factory=tuple)
    feasibility_limits: tuple[dict, ...] = field(default_factory=tuple)

    def summary(self) -> dict:
        return dict(parameter=self.path, start_value=self.start_value,
                    points=[p.to_dict() for p in self.points], ends=dict(self.ends),
                    bifurcations=list(self.bifurcations),
                    stable_values=[p.value for p in self.points if p.stable],
                    feasibility_limits=list(self.feasibility_limits),
                    feasible_stable_values=None if all(p.feasible is None for p in
                                                       self.points) else
                    [p.value for p in self.points if p.stable and p.feasible])


def _point(pt, kind, params: RobotParams) -> GaitPoint:
    state, rec = pt.info.data
    r = pt.info.spectral_radius
    return GaitPoint(float(pt.p), r < 1.0, float(r), tuple(pt.info.multipliers), rec,
                     tuple(float(v) for v in state), kind, is_feasible(params, rec))


def sweep_gait(params: RobotParams, path: str, lo: float, hi: float, step: float, guess, *,
               progress: Callable[[str], None] | None = None,
               counts: Callable[[int, int], None] | None = None) -> GaitSweep:
    """The gait through ``guess`` (a pre-strike state at ``params``) continued over the
    grid ``value0 + k step`` within [lo, hi] (values in TOML units: ``ground.slope_deg``
    in degrees); ``counts(done, total)`` after every grid value reached (a progress bar)."""
    say = progress or (lambda m: None)
    v0 = get_path(params, path)
    grid = grid_values(v0, lo, hi, step)
    branch = GaitBranch(params, path)
    prob = branch.problem(v0)
    u0 = prob.unknowns_of(np.asarray(guess, dtype=float))
    branch._solved = prob._q_solved
    start = branch.F(u0, v0)
    if np.linalg.norm(start[0]) > 1e-8:
        raise SimulationFailed(f"the guess is no gait at {path} = {v0:g} (|residual| = "
                               f"{np.linalg.norm(start[0]):.2e})")
    points: dict[str, list] = {"down": [], "up": []}
    done = [1]                       # the start is the first grid value

    def count():
        if counts is not None:
            counts(min(done[0], len(grid)), len(grid))
    count()                          # the bar knows its total (and ETA) from the start
    ends, bifs, limits = {}, [], []
    start_pt = None
    for name, sign in (("down", -1), ("up", +1)):
        eps = 1e-9 * max(1.0, abs(v0))
        if (sign < 0 and v0 <= lo + eps) or (sign > 0 and v0 >= hi - eps):
            continue
        branch._solved = prob._q_solved
        t0 = time.perf_counter()
        walked = []

        def on_point(apt, walked=walked, name=name):
            walked.append(apt)
            if apt.kind is PointKind.TARGET:
                done[0] += 1
                count()
            if apt.info is not None:
                say(f"{path} = {apt.p:g}: radius "
                    f"{max(abs(z) for z in apt.info.multipliers):.4f} ({name})")

        pts, jumps, u_from, p_from = [], [], u0, v0
        while True:
            res = pseudo_arclength(branch.F, u_from, p_from, direction=sign, bounds=(lo, hi),
                                   targets=grid, scale=prob.scale, p_scale=None, ds=step,
                                   ds_min=step / 64, ds_max=4 * step,
                                   max_steps=8 * len(grid) + 40, F_p=branch.F_p,
                                   hook=branch.info, on_point=on_point, tangent_by_fit=True,
                                   max_extra=MAX_EXTRA)
            got = [q for q in res.points if q.info is not None]
            pts += got if not pts else got[1:]
            if len(jumps) == MAX_JUMPS or not stopped_short(res) or \
                    res.status is ArclengthStatus.LEFT_RANGE:
                break
            # an event change ends the smooth branch: Newton at the next grid value from the
            # furthest point, as natural continuation would, and walk on (another branch)
            far = (max if sign > 0 else min)(pts, key=lambda q: q.p)
            ahead = [g for g in grid if sign * (g - far.p) > 1e-9 * max(1.0, abs(g))]
            if not ahead:
                break
            target = min(ahead) if sign > 0 else max(ahead)
            sol = branch.solve(far.u, target, max_iter=8, fd_fallback=False)
            if not sol.converged:
                break
            jumped = ArclengthPoint(target, sol.u, PointKind.TARGET, None, sol.iterations, 0,
                                    0, 0, info=branch.info(sol.u, target))
            on_point(jumped)
            pts.append(jumped)
            jumps.append(f"{far.p:g} -> {target:g}")
            say(f"{path}: {name}: jumped from {far.p:g} ({res.status.value}) to {target:g}")
            u_from, p_from = sol.u, target
        ends[name] = (res.message if res.status is ArclengthStatus.COMPLETED else
                      f"{res.status.value}: {res.message}") + \
            f" ({time.perf_counter() - t0:.1f} s)" + (
                f"; jumped past the end of a smooth branch: {', '.join(jumps)}" if jumps
                else "")
        if start_pt is None and pts:
            start_pt = pts[0]
        points[name] = [q for q in pts[1:]]
        solver = BranchSolver(branch.F, F_p=branch.F_p, scale=prob.scale,
                              p_scale=res.p_scale, tol=1e-9, hook=branch.info)
        for b in locate_bifurcations([BranchPoint.of(q) for q in pts], solver):
            d = b.to_dict()
            d["direction"] = name
            bifs.append(d)
            say(f"{path}: {name}: {b.type.value} at {b.value:.7g}")
        if params.model.feasible:
            for c in locate_limit_crossings([BranchPoint.of(q) for q in pts], solver,
                                            lambda data: shifted_margins(params, data[1])):
                limits.append(dict(c.to_dict(), direction=name))
                say(f"{path}: {name}: {c.name} through its bound at {c.value:.7g}")
    ordered = [_point(q, q.kind.value, params) for q in reversed(points["down"])]
    if start_pt is not None:
        ordered.append(_point(start_pt, "start", params))
    ordered += [_point(q, q.kind.value, params) for q in points["up"]]
    return GaitSweep(path, v0, tuple(ordered), ends, tuple(bifs), tuple(limits))
