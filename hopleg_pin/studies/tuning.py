"""Tuning the controller: minimise a cost of the periodic orbit over some parameters, with the
orbit's stability (and any bound on its indicators) as constraints.

The pieces, each usable alone:

- an *evaluator* ``evaluate(x, grad, history) -> Evaluation``: the values of the orbit at the
  parameter values x (and, with ``grad``, their derivatives). :class:`OrbitEvaluator` solves
  the orbit by Newton from the nearest evaluated orbit (in parameter space scaled by the
  bounds, the guess moved along du*/dp where the sensitivities are known) and takes the
  derivatives from :mod:`.sensitivity`; :class:`StableWidthEvaluator` sweeps K_v; a test
  passes a toy function;
- an :class:`Objective`: a :class:`~.costs.Cost` and :class:`~.costs.Constraint` s on the
  values;
- :class:`EvaluationStore`: every evaluation appended to ``DIR/evaluations.csv`` as it is
  made, so that a rerun of the same command is served from the file up to where it stopped;
- :func:`minimise`: scipy's SLSQP (gradients from the evaluator), COBYLA or Nelder-Mead
  (derivative-free) in the parameters scaled to [0, 1] by their bounds, within a budget of
  evaluations. An evaluation without an orbit (Newton lost it, the analysis failed) is
  infeasible: its cost is worse than every one seen and its constraints are violated, so
  the optimiser steps back; it never raises;
- :func:`pareto_scan`: the non-dominated set of two costs by an epsilon-constraint scan.
"""

from __future__ import annotations

import csv
import io
import json
import math
from dataclasses import dataclass, field, replace
from enum import Enum
from pathlib import Path
from typing import Callable, Mapping, Sequence

import numpy as np
from scipy.optimize import minimize

from ..analysis import SimulationFailed, ShootingStatus, newton_solve
from ..errors import InputError
from ..files import write_atomic
from ..config import replace_path
from ..leg.params import Params
from ..leg.cache import params_digest
from .costs import Constraint, Cost, CostBound
from .orbit import SCALE, OrbitProblem, state_of, unknowns_of
from .parallel import CallTask, SerialRunner, pack_params, unpack_params
from .sensitivity import VALUE_NAMES, orbit_sensitivities, values_at

__all__ = ["EvalStatus", "TuneStatus", "Evaluation", "Objective", "EvaluationStore",
           "OrbitEvaluator", "StableWidthEvaluator", "minimise", "TuneResult", "pareto_scan",
           "ParetoResult", "non_dominated", "stable_width", "stability_limits", "default_bounds", "METHODS"]

METHODS = ("slsqp", "cobyla", "nelder-mead", "pattern")
#: a constraint g >= -FEAS_TOL counts as met (SLSQP ends on active constraints to ~1e-10)
FEAS_TOL = 1e-8
#: the largest first SLSQP step, as a fraction of the bounds box
FIRST_STEP = 0.1


class EvalStatus(str, Enum):
    OK = "ok"              # an orbit at these parameters, with its values
    LOST = "lost"          # Newton found no orbit from the nearest evaluated ones
    FAILED = "failed"      # the analysis of the orbit failed (integration, singular matrix)


class TuneStatus(str, Enum):
    CONVERGED = "converged"                # the optimiser met its tolerance
    BUDGET_EXHAUSTED = "budget_exhausted"  # stopped by the evaluation budget
    STOPPED = "stopped"                    # the optimiser stopped otherwise (see message)
    NO_FEASIBLE = "no_feasible"            # no evaluation satisfied the constraints
    BASELINE_FAILED = "baseline_failed"    # no orbit at the starting parameters


@dataclass(frozen=True)
class Evaluation:
    """One evaluation: parameter values (in the units of ``--set``), the orbit's values, and
    their derivatives ``gradients[name][i] = d value / d x_i`` when asked for."""

    index: int
    x: tuple[float, ...]
    status: EvalStatus
    values: Mapping[str, float] = field(default_factory=dict)
    gradients: Mapping[str, tuple[float, ...]] | None = None
    touchdown_state: tuple[float, ...] | None = None
    message: str = ""
    cached: bool = False          # served from evaluations.csv
    du_dx: tuple | None = field(default=None, repr=False)  # 10 x n, for the next warm start

    @property
    def ok(self) -> bool:
        return self.status is EvalStatus.OK


@dataclass(frozen=True)
class Objective:
    """A cost and constraints (g >= 0 satisfied) on an evaluation's values."""

    cost: Cost
    constraints: tuple[Constraint, ...] = ()

    def value(self, ev: Evaluation) -> float:
        return self.cost(ev.values) if ev.ok else math.nan

    def g(self, ev: Evaluation) -> np.ndarray:
        if not ev.ok:
            return -np.ones(len(self.constraints))
        return np.array([c(ev.values) for c in self.constraints], dtype=float)

    def feasible(self, ev: Evaluation) -> bool:
        if not ev.ok or not math.isfinite(self.value(ev)):
            return False
        g = self.g(ev)
        return bool(np.all(np.isfinite(g)) and np.all(g >= -FEAS_TOL))

    def _dvalues(self, ev: Evaluation, n: int) -> dict:
        if not ev.ok or ev.gradients is None:
            return {}
        return {k: np.asarray(v, dtype=float) for k, v in ev.gradients.items()}

    def cost_gradient(self, ev: Evaluation, n: int) -> np.ndarray:
        d = self._dvalues(ev, n)
        if not d:
            return np.zeros(n)
        return np.nan_to_num(np.asarray(self.cost.gradient(ev.values, d), dtype=float))

    def g_gradient(self, ev: Evaluation, n: int) -> np.ndarray:
        d = self._dvalues(ev, n)
        if not d:
            return np.zeros((len(self.constraints), n))
        return np.nan_to_num(np.array([c.gradient(ev.values, d) for c in self.constraints],
                                      dtype=float).reshape(len(self.constraints), n))


def default_bounds(value: float, path: str) -> tuple[float, float]:
    """Bounds of a varied parameter without ``--bounds``: [v/2, 2v] for a positive value,
    [2v, v/2] for a negative one, v -+ 0.5 for K_v (an offset in m, any sign) or a zero."""
    if path.endswith(".Kv") or value == 0:
        return value - 0.5, value + 0.5
    return (value / 2, 2 * value) if value > 0 else (2 * value, value / 2)


# --------------------------------------------------------------------------- the store
class EvaluationStore:
    """``DIR/evaluations.csv`` (one row per evaluation, appended and flushed as made) and
    ``DIR/tune.json`` (what was evaluated: parameter set, paths, evaluator). The rows hold
    the values and their derivatives, so a rerun with another cost or constraint on the same
    parameters is served from them as well; the ``cost``/``constraints`` columns are those
    of the run that made the row."""

    def __init__(self, directory: Path, meta: dict, paths: Sequence[str],
                 value_names: Sequence[str], state_dim: int = 12):
        self.dir = Path(directory)
        self.state_dim = int(state_dim)      # the leg's 12; a robot's 2 nq
        self.meta = meta
        self.paths = tuple(paths)
        self.value_names = tuple(value_names)
        self.csv = self.dir / "evaluations.csv"
        self.meta_file = self.dir / "tune.json"
        self.fields = ["index", "status", *(f"x:{p}" for p in self.paths), "cost",
                       "feasible", "constraints", *self.value_names,
                       *(f"td{i}" for i in range(self.state_dim)),
                       *(f"d:{v}:{p}" for v in self.value_names for p in self.paths),
                       "message"]

    def check_meta(self) -> None:
        """Refuse a directory that holds evaluations of another problem; record the meta of
        this one in a new directory."""
        self.dir.mkdir(parents=True, exist_ok=True)
        if self.meta_file.exists():
            old = json.loads(self.meta_file.read_text())
            if {k: old.get(k) for k in self.meta} != self.meta:
                raise InputError(f"--out: {str(self.dir)!r} holds evaluations of another "
                                 f"problem ({old.get('evaluator')} over "
                                 f"{', '.join(old.get('paths', []))}, parameters "
                                 f"{old.get('params_digest')}); allowed: a new directory or "
                                 f"the same parameters to resume")
        else:
            write_atomic(self.meta_file, json.dumps(self.meta, indent=2) + "\n")

    def open(self) -> list[Evaluation]:
        """The evaluations stored (a row cut short by a kill dropped), after
        :meth:`check_meta`; a new file with its header when there is none."""
        self.check_meta()
        if not self.csv.exists():
            with self.csv.open("w", newline="") as fh:
                csv.DictWriter(fh, self.fields).writeheader()
            return []
        raw = self.csv.read_bytes()
        if raw and not raw.endswith(b"\n"):
            self.csv.write_bytes(raw[:raw.rfind(b"\n") + 1])   # a row cut short by a kill
        out = []
        with self.csv.open(newline="") as fh:
            for r in csv.DictReader(fh):
                try:
                    out.append(self._from_row(r))
                except (KeyError, TypeError, ValueError):
                    break
        return out

    def _from_row(self, r: dict) -> Evaluation:
        status = EvalStatus(r["status"])
        x = tuple(float(r[f"x:{p}"]) for p in self.paths)
        values = {k: float(r[k]) for k in self.value_names if r.get(k) not in (None, "")}
        grads = None
        if status is EvalStatus.OK and all(r.get(f"d:{v}:{self.paths[0]}") not in (None, "")
                                           for v in self.value_names[:1]):
            grads = {v: tuple(float(r[f"d:{v}:{p}"]) for p in self.paths)
                     for v in self.value_names if r.get(f"d:{v}:{self.paths[0]}") != ""}
        td = tuple(float(r[f"td{i}"]) for i in range(self.state_dim)) if r.get("td0") \
            else None
        return Evaluation(int(r["index"]), x, status, values, grads, td, r.get("message", ""),
                          cached=True)

    def add(self, ev: Evaluation, objective: Objective | None = None) -> None:
        with self.csv.open("a", newline="") as fh:
            fh.write(self.row_text(ev, objective))   # one write: an interrupt cannot split it
            fh.flush()

    def row_text(self, ev: Evaluation, objective: Objective | None = None) -> str:
        """The CSV line of an evaluation."""
        row = {"index": ev.index, "status": ev.status.value, "message": ev.message}
        row.update({f"x:{p}": repr(float(v)) for p, v in zip(self.paths, ev.x)})
        row.update({k: repr(float(v)) for k, v in ev.values.items() if k in self.value_names})
        if ev.touchdown_state is not None:
            row.update({f"td{i}": repr(float(v)) for i, v in enumerate(ev.touchdown_state)})
        if ev.gradients is not None:
            for v, g in ev.gradients.items():
                if v in self.value_names:
                    row.update({f"d:{v}:{p}": repr(float(gi)) for p, gi in zip(self.paths, g)})
        if objective is not None:
            row["cost"] = repr(objective.value(ev))
            row["feasible"] = int(objective.feasible(ev))
            row["constraints"] = ";".join(f"{c.label}:{gi:.6g}" for c, gi in
                                          zip(objective.constraints, objective.g(ev)))
        buf = io.StringIO()
        csv.DictWriter(buf, self.fields).writerow(row)
        return buf.getvalue()

    def header_text(self) -> str:
        buf = io.StringIO()
        csv.DictWriter(buf, self.fields).writeheader()
        return buf.getvalue()


# --------------------------------------------------------------------------- evaluators
def _params_at(params: Params, paths, x) -> Params:
    p = params
    for path, v in zip(paths, x):
        p = replace_path(p, path, float(v))
    return p


def _nearest(history: Sequence[Evaluation], x: np.ndarray, width: np.ndarray):
    """OK evaluations with a touchdown state, nearest first in scaled parameter space."""
    cand = [e for e in history if e.ok and e.touchdown_state is not None]
    return sorted(cand, key=lambda e: float(np.linalg.norm((np.array(e.x) - x) / width)))


def _quiet(msg: str) -> None:
    pass


class _Shippable:
    """An evaluator sent to a worker process: its parameters packed (``Params`` holds
    read-only mappings), its progress callback left behind (the worker is quiet)."""

    def __getstate__(self):
        d = dict(self.__dict__)
        d["params"] = pack_params(self.params)
        d["say"] = _quiet
        return d

    def __setstate__(self, d):
        d = dict(d)
        d["params"] = unpack_params(d["params"])
        self.__dict__.update(d)


def _evaluate(evaluate, x, grad: bool, history) -> Evaluation:
    """One evaluation as a task (:class:`~.parallel.CallTask`)."""
    return evaluate(np.asarray(x, dtype=float), grad, list(history))


class OrbitEvaluator(_Shippable):
    """The periodic orbit at ``params`` with ``paths`` set to x, its values
    (:func:`.sensitivity.values_at`) and, with ``grad``, their derivatives in x."""

    kind = "orbit"
    value_names = VALUE_NAMES

    def __init__(self, params: Params, paths: Sequence[str], start_state: np.ndarray,
                 width: np.ndarray, *, max_iter: int = 8, rel_step: float = 5e-3,
                 progress: Callable[[str], None] | None = None):
        self.params = params
        self.paths = tuple(paths)
        self.start_state = np.asarray(start_state, dtype=float)
        self.width = np.asarray(width, dtype=float)
        self.max_iter = max_iter
        self.rel_step = rel_step
        self.say = progress or (lambda m: None)

    def meta(self) -> dict:
        return dict(evaluator=self.kind, params_digest=params_digest(self.params),
                    paths=list(self.paths))

    def _newton(self, prob, guess):
        try:
            sol = newton_solve(prob.residual, guess, jacobian=prob.jacobian, scale=SCALE,
                               tol=1e-9, max_iter=self.max_iter)
        except (ArithmeticError, RuntimeError, np.linalg.LinAlgError) as e:
            return None, f"{type(e).__name__}: {e}"
        if sol.status == ShootingStatus.CONVERGED:
            return sol, ""
        return None, f"Newton: {sol.status.value}"

    @staticmethod
    def _predict(e: Evaluation, x) -> np.ndarray:
        g = unknowns_of(np.array(e.touchdown_state))
        if e.du_dx is not None:
            g = g + np.array(e.du_dx) @ (np.asarray(x) - np.array(e.x))   # along the family
        return g

    def _solve(self, x, history):
        """Newton from the nearest evaluated orbit; failing that, via the midpoint (one
        continuation step of half the distance); failing that, from the start orbit."""
        prob = OrbitProblem(_params_at(self.params, self.paths, x))
        near = _nearest(history, x, self.width)[:1]
        last = "no guess"
        if near:
            e = near[0]
            sol, last = self._newton(prob, self._predict(e, x))
            if sol is not None:
                return prob, sol, ""
            xm = (np.array(e.x) + x) / 2
            pm = OrbitProblem(_params_at(self.params, self.paths, xm))
            mid, _ = self._newton(pm, self._predict(e, xm))
            if mid is not None:
                u_e = unknowns_of(np.array(e.touchdown_state))
                sol, last = self._newton(prob, 2 * mid.u - u_e)   # secant through the mid
                if sol is not None:
                    return prob, sol, ""
        sol, msg = self._newton(prob, unknowns_of(self.start_state))
        return prob, sol, (last if near else msg)

    def __call__(self, x, grad: bool, history: Sequence[Evaluation]) -> Evaluation:
        x = np.asarray(x, dtype=float)
        prob, sol, last = self._solve(x, history)
        ix = len(history)
        if sol is None:
            return Evaluation(ix, tuple(x), EvalStatus.LOST, message=last)
        td = tuple(float(v) for v in state_of(sol.u))
        try:
            values = values_at(prob, sol.u)
            grads = du = None
            if grad:
                s = orbit_sensitivities(prob, sol.u, self.paths, rel_step=self.rel_step,
                                        values=values, central=False)
                grads = {k: tuple(s.derivatives[pth].get(k, math.nan) for pth in self.paths)
                         for k in values}
                du = tuple(map(tuple, np.column_stack([s.du_dp[pth] for pth in self.paths])))
        except (SimulationFailed, ArithmeticError, RuntimeError, np.linalg.LinAlgError) as e:
            return Evaluation(ix, tuple(x), EvalStatus.FAILED, touchdown_state=td,
                              message=f"{type(e).__name__}: {e}")
        return Evaluation(ix, tuple(x), EvalStatus.OK, values, grads, td, du_dx=du)


#: the bifurcation types at which the spectral radius crosses 1 (located by the sweep)
_RADIUS_CROSSINGS = ("fold", "period_doubling", "neimark_sacker")


def stability_limits(bifurcations) -> tuple[float, ...]:
    """The located values where the radius crosses 1, from a sweep's ``bifurcations``
    (dicts of :meth:`~..analysis.Bifurcation.to_dict`; branch folds and event changes left
    out, as are locations that stopped short of their tolerance)."""
    return tuple(sorted(float(b["value"]) for b in bifurcations
                        if b.get("type") in _RADIUS_CROSSINGS and b.get("located", True)))


def stable_width(points, lo: float = 0.0, limits: Sequence[float] = ()
                 ) -> tuple[float, tuple[tuple[float, float], ...]]:
    """Measure of {K_v : spectral radius < 1 and v > 0} over sweep points (sorted by K_v);
    and its pieces [a, b]. Where the radius crosses 1 between two neighbours, the crossing
    is the located limit of ``limits`` inside the interval (the sweep locates them on the
    branch to ~1e-6, whatever its grid), else the linear interpolation of 1 - radius; the
    zero of v is interpolated linearly."""
    limits = sorted(float(v) for v in limits)
    pieces = []
    for a, b in zip(points, points[1:]):
        ka, kb = a.value, b.value
        if kb <= ka:
            continue
        s, e = ka, kb
        for k, (fa, fb) in enumerate(((1 - a.spectral_radius, 1 - b.spectral_radius),
                                      (a.indicators["mean_velocity"],
                                       b.indicators["mean_velocity"]))):
            if fa <= 0 and fb <= 0:
                s, e = 1.0, 0.0
                break
            if fa < 0 or fb < 0:
                z = ka + (kb - ka) * fa / (fa - fb)
                inside = [v for v in limits if ka < v < kb] if k == 0 else []
                if len(inside) == 1:
                    z = inside[0]
                s, e = (max(s, z), e) if fa < 0 else (s, min(e, z))
        s = max(s, lo)
        if e > s:
            if pieces and abs(pieces[-1][1] - s) < 1e-12:
                pieces[-1] = (pieces[-1][0], e)
            else:
                pieces.append((s, e))
    return float(sum(e - s for s, e in pieces)), tuple(pieces)


class StableWidthEvaluator(_Shippable):
    """The width of the stable forward-hopping K_v interval at the parameters x: a K_v sweep
    (:func:`.sweep.sweep`) over [kv_lo, kv_hi] from the K_v of ``params``, measured by
    :func:`stable_width`. Values: ``stable_kv_width`` (m), ``stable_kv_lo``/``hi`` (the
    widest piece), the orbit at the start K_v (``spectral_radius`` and its indicators)."""

    kind = "stable_kv_width"

    def __init__(self, params: Params, paths: Sequence[str], start_state: np.ndarray,
                 width: np.ndarray, *, kv_lo: float = 0.0, kv_hi: float = 1.4,
                 kv_step: float = 0.2, progress: Callable[[str], None] | None = None):
        self.params = params
        self.paths = tuple(paths)
        self.start_state = np.asarray(start_state, dtype=float)
        self.width = np.asarray(width, dtype=float)
        self.kv = (kv_lo, kv_hi, kv_step)
        self.say = progress or (lambda m: None)
        self.value_names = ("stable_kv_width", "stable_kv_lo", "stable_kv_hi", "sweep_points",
                            *VALUE_NAMES)

    def meta(self) -> dict:
        return dict(evaluator=self.kind, params_digest=params_digest(self.params),
                    paths=list(self.paths), kv_range=list(self.kv))

    def __call__(self, x, grad: bool, history: Sequence[Evaluation]) -> Evaluation:
        from .sweep import sweep
        x = np.asarray(x, dtype=float)
        p = _params_at(self.params, self.paths, x)
        near = _nearest(history, x, self.width)
        guess = np.array(near[0].touchdown_state) if near else self.start_state
        ix = len(history)
        lo, hi, step = self.kv
        try:
            res = sweep(p, "control.Kv", lo, hi, step, guess,
                        progress=lambda m: self.say(f"  sweep: {m}"))
        except (SimulationFailed, ArithmeticError, RuntimeError, np.linalg.LinAlgError) as e:
            return Evaluation(ix, tuple(x), EvalStatus.FAILED, message=f"{type(e).__name__}: "
                                                                        f"{e}")
        start = [q for q in res.points if q.direction == 0]
        if not start:
            return Evaluation(ix, tuple(x), EvalStatus.LOST,
                              message=str(getattr(res.status, "value", res.status)))
        w, pieces = stable_width(res.points, lo, stability_limits(res.bifurcations))
        widest = max(pieces, key=lambda ab: ab[1] - ab[0]) if pieces else (math.nan, math.nan)
        q = start[0]
        values = dict(stable_kv_width=w, stable_kv_lo=widest[0], stable_kv_hi=widest[1],
                      sweep_points=float(len(res.points)),
                      spectral_radius=q.spectral_radius, **q.indicators)
        self.say(f"  stable forward K_v: {w:.4f} m in "
                 f"{', '.join(f'[{a:.3f}, {b:.3f}]' for a, b in pieces) or 'none'} "
                 f"({len(res.points)} orbits; {res.ends})")
        return Evaluation(ix, tuple(x), EvalStatus.OK, values, None, q.touchdown_state,
                          message="; ".join(f"[{a:.4f}, {b:.4f}]" for a, b in pieces))


# --------------------------------------------------------------------------- the optimiser
class _Budget(Exception):
    pass


@dataclass(frozen=True)
class TuneResult:
    status: TuneStatus
    message: str
    paths: tuple[str, ...]
    method: str
    baseline: Evaluation | None
    best: Evaluation | None
    trace: tuple[Evaluation, ...]        # the evaluations this run used, in order
    new_evaluations: int                 # of which computed (not served from the CSV)
    objective: Objective

    @property
    def evaluations(self) -> int:
        return len(self.trace)


class _Driver:
    """Evaluations at scaled points z in [0, 1]^n: served from the history when made
    before, else computed, recorded and counted against the budget."""

    def __init__(self, evaluate, objective, lo, hi, budget, history, store, say,
                 runner=None):
        self.evaluate, self.obj = evaluate, objective
        self.lo, self.hi = np.asarray(lo, float), np.asarray(hi, float)
        self.budget, self.history, self.store, self.say = budget, history, store, say
        self.runner = runner if runner is not None else SerialRunner()
        self.trace: list[Evaluation] = []
        self.new = 0
        self.fscale = 1.0

    def x_of(self, z) -> np.ndarray:
        return self.lo + np.clip(np.asarray(z, float), 0.0, 1.0) * (self.hi - self.lo)

    def _find(self, x: np.ndarray, grad: bool) -> Evaluation | None:
        for e in reversed(self.history):
            if np.allclose(e.x, x, rtol=1e-12, atol=1e-300) and \
                    (not grad or not e.ok or e.gradients is not None):
                return e
        return None

    def _in_trace(self, e: Evaluation) -> bool:
        return any(t.index == e.index for t in self.trace)

    def _record(self, e: Evaluation) -> Evaluation:
        e = replace(e, index=len(self.history))
        self.history.append(e)
        self.new += 1
        if self.store is not None:
            self.store.add(e, self.obj)
        self._use(e)
        return e

    def at_x(self, x: np.ndarray, grad: bool) -> Evaluation:
        e = self._find(x, grad)
        if e is not None:
            if not self._in_trace(e):
                if len(self.trace) >= self.budget:
                    raise _Budget()
                self._use(e)
            return e
        if len(self.trace) >= self.budget:
            raise _Budget()
        return self._record(self.evaluate(x, grad, self.history))

    def batch_x(self, xs: Sequence[np.ndarray], grad: bool = False) -> list[Evaluation]:
        """Independent evaluations at the points ``xs``, on the runner: each one not in the
        history is computed from the history as it stands *before* the batch (its warm
        start cannot depend on its siblings, so the results do not depend on how many
        workers compute them), and recorded (history, CSV, trace) in the order of ``xs``
        as soon as it and all before it are done: the CSV is the serial run's, row by row.
        Points beyond the budget are not evaluated; :class:`_Budget` is raised after the
        ones within it are recorded."""
        xs = [np.asarray(x, dtype=float) for x in xs]
        plan: list[tuple[str, object]] = []     # ("old", ev) | ("new", j) | ("dup", i)
        todo: list[np.ndarray] = []
        used = len(self.trace)
        over = False
        for i, x in enumerate(xs):
            e = self._find(x, grad)
            dup = next((k for k, (kind, _) in enumerate(plan) if kind == "new"
                        and np.allclose(xs[k], x, rtol=1e-12, atol=1e-300)), None)
            adds = dup is None and (e is None or not (self._in_trace(e) or any(
                kind == "old" and ev.index == e.index for kind, ev in plan)))
            if adds and used >= self.budget:
                over = True
                break
            used += adds
            if dup is not None:
                plan.append(("dup", dup))
            elif e is not None:
                plan.append(("old", e))
            else:
                plan.append(("new", len(todo)))
                todo.append(x)
        snapshot = tuple(self.history)
        tasks = [CallTask(f"evaluation-{len(snapshot) + j}", _evaluate,
                          (self.evaluate, tuple(float(v) for v in x), grad, snapshot))
                 for j, x in enumerate(todo)]
        done: dict[int, Evaluation] = {}
        out: list[Evaluation | None] = [None] * len(plan)
        nxt = 0

        def flush() -> None:
            nonlocal nxt
            while nxt < len(plan):
                kind, ref = plan[nxt]
                if kind == "new":
                    if ref not in done:
                        return
                    out[nxt] = self._record(done[ref])
                elif kind == "old":
                    if not self._in_trace(ref):
                        self._use(ref)
                    out[nxt] = ref
                else:
                    out[nxt] = out[ref]
                nxt += 1

        flush()
        if tasks:
            if len(tasks) == 1 or isinstance(self.runner, SerialRunner):
                for j, t in enumerate(tasks):   # in this process, progress messages kept
                    done[j] = t.fn(*t.args)
                    flush()
            else:
                for rec in self.runner.run(tasks):
                    done[int(rec.name.rsplit("-", 1)[1]) - len(snapshot)] = rec.result
                    flush()
        flush()
        if over:
            raise _Budget()
        return out

    def _use(self, e: Evaluation) -> None:
        self.trace.append(e)
        c = self.obj.value(e)
        xs = ", ".join(f"{v:.6g}" for v in e.x)
        tag = " (from the CSV)" if e.cached else ""
        self.say(f"evaluation {len(self.trace)}: x = [{xs}] {e.status.value}"
                 + (f" cost {c:.6g}{'' if self.obj.feasible(e) else ' infeasible'}"
                    f" radius {e.values.get('spectral_radius', math.nan):.4f}" if e.ok
                    else f" ({e.message})") + tag)

    def at(self, z, grad: bool) -> Evaluation:
        return self.at_x(self.x_of(z), grad)

    def f(self, e: Evaluation, barrier: bool = False) -> float:
        """Scaled cost; an evaluation without orbit (or, with ``barrier``, an infeasible
        one) costs more than every evaluation seen (plus its constraint violation)."""
        c = self.obj.value(e)
        if e.ok and math.isfinite(c) and (not barrier or self.obj.feasible(e)):
            return c / self.fscale
        seen = [self.obj.value(t) / self.fscale for t in self.trace if t.ok and
                math.isfinite(self.obj.value(t))]
        worst = max(seen) if seen else 0.0
        viol = float(np.sum(np.maximum(-self.obj.g(e), 0.0))) if e.ok else 1.0
        return worst + 1.0 + viol


def minimise(evaluate, objective: Objective, x0, lo, hi, *, method: str = "slsqp",
             budget: int = 100, history: list[Evaluation] | None = None,
             store: EvaluationStore | None = None, paths: Sequence[str] = (),
             ftol: float = 1e-6, progress: Callable[[str], None] | None = None,
             runner=None, pattern_step: float = 0.25, pattern_tol: float = 1e-3) -> TuneResult:
    """Minimise ``objective`` over x in [lo, hi] from x0 within ``budget`` evaluations
    (``history``: evaluations made before, e.g. read from ``store``). ``runner`` (a runner
    of :mod:`.parallel`; default: this process) computes the independent evaluations of a
    step at once: the initial simplex of Nelder-Mead, the 2n poll points of ``pattern``
    (a compass search in the scaled box: poll x +- step e_i, move to the best point that
    lowers the cost, else halve the step, from ``pattern_step`` down to ``pattern_tol``)."""
    say = progress or (lambda m: None)
    method = method.lower()
    if method not in METHODS:
        raise InputError(f"--method: {method!r}; allowed: {', '.join(METHODS)}")
    lo, hi, x0 = (np.asarray(a, dtype=float) for a in (lo, hi, x0))
    if np.any(hi <= lo) or np.any(x0 < lo) or np.any(x0 > hi):
        raise InputError(f"bounds: need lo < hi and lo <= start <= hi; got lo {lo.tolist()}, "
                         f"hi {hi.tolist()}, start {x0.tolist()}")
    if budget < 1:
        raise InputError(f"--budget: {budget}; allowed: >= 1")
    d = _Driver(evaluate, objective, lo, hi, budget, history if history is not None else [],
                store, say, runner)
    grad = method == "slsqp"
    n = len(x0)
    width = hi - lo
    z0 = (x0 - lo) / width

    def result(status, message):
        feas = [e for e in d.trace if objective.feasible(e)]
        best = min(feas, key=objective.value) if feas else None
        if best is None and status is not TuneStatus.BASELINE_FAILED:
            status = TuneStatus.NO_FEASIBLE
        return TuneResult(status, message, tuple(paths), method, d.trace[0] if d.trace else
                          None, best, tuple(d.trace), d.new, objective)

    try:
        base = d.at(z0, grad)
    except _Budget:
        return result(TuneStatus.BUDGET_EXHAUSTED, "no budget for the baseline")
    if not base.ok:
        return result(TuneStatus.BASELINE_FAILED, f"no orbit at the start: {base.message}")
    c0 = objective.value(base)
    d.fscale = abs(c0) if math.isfinite(c0) and abs(c0) > 1e-12 else 1.0
    if grad:
        # SLSQP's first step is the scaled gradient itself (unit Hessian): scale the cost so
        # that this step is at most FIRST_STEP of the box, not a jump to a corner where
        # Newton has no orbit to start from
        gnorm = float(np.linalg.norm(objective.cost_gradient(base, n) * width))
        d.fscale = max(d.fscale, gnorm / FIRST_STEP)
    try:
        if method == "slsqp":
            cons = [dict(type="ineq",
                         fun=lambda z, i=i: float(objective.g(d.at(z, True))[i]),
                         jac=lambda z, i=i: objective.g_gradient(d.at(z, True), n)[i] * width)
                    for i in range(len(objective.constraints))]
            res = minimize(lambda z: d.f(d.at(z, True)), z0, method="SLSQP",
                           jac=lambda z: objective.cost_gradient(d.at(z, True), n) * width
                           / d.fscale if d.at(z, True).ok else np.zeros(n),
                           bounds=[(0.0, 1.0)] * n, constraints=cons,
                           options=dict(maxiter=budget, ftol=ftol))
        elif method == "cobyla":
            cons = [dict(type="ineq", fun=lambda z, i=i: float(objective.g(d.at(z, False))[i]))
                    for i in range(len(objective.constraints))]
            res = minimize(lambda z: d.f(d.at(z, False)), z0, method="COBYLA",
                           bounds=[(0.0, 1.0)] * n, constraints=cons,
                           options=dict(maxiter=10 * budget, rhobeg=0.15, tol=1e-4))
        elif method == "pattern":
            return _pattern(d, z0, pattern_step, pattern_tol, result)
        else:
            simplex = [z0] + [np.clip(z0 + (0.15 if z0[i] <= 0.85 else -0.15) * np.eye(n)[i],
                                      0, 1) for i in range(n)]
            d.batch_x([d.x_of(v) for v in simplex[1:]])   # independent: at once
            res = minimize(lambda z: d.f(d.at(z, False), barrier=True), z0,
                           method="Nelder-Mead", bounds=[(0.0, 1.0)] * n,
                           options=dict(maxfev=10 * budget, initial_simplex=np.array(simplex),
                                        xatol=1e-3, fatol=1e-4))
    except _Budget:
        return result(TuneStatus.BUDGET_EXHAUSTED, f"budget of {budget} evaluations used")
    status = TuneStatus.CONVERGED if res.success else \
        TuneStatus.BUDGET_EXHAUSTED if len(d.trace) >= budget else TuneStatus.STOPPED
    return result(status, str(res.message))


def _pattern(d: _Driver, z0, step: float, tol: float, result) -> TuneResult:
    """Compass search (derivative-free, every poll a batch); an infeasible point is worse
    than every feasible one (the barrier cost of :meth:`_Driver.f`)."""
    z = np.asarray(z0, dtype=float)
    n = z.size
    fc = d.f(d.at(z, False), barrier=True)
    polls_made = 0
    try:
        while step >= tol:
            polls = []
            for i in range(n):
                for sgn in (1.0, -1.0):
                    p = np.clip(z + sgn * step * np.eye(n)[i], 0.0, 1.0)
                    if not np.allclose(p, z) and not any(np.allclose(p, q) for q in polls):
                        polls.append(p)
            evs = d.batch_x([d.x_of(p) for p in polls])
            polls_made += 1
            fs = [d.f(e, barrier=True) for e in evs]
            k = int(np.argmin(fs))
            if fs[k] < fc - 1e-12 * max(1.0, abs(fc)):
                z, fc = polls[k], fs[k]
                d.say(f"pattern: poll {polls_made}: moved, step {step:g}")
            else:
                step /= 2
                d.say(f"pattern: poll {polls_made}: no better point, step -> {step:g}")
    except _Budget:
        return result(TuneStatus.BUDGET_EXHAUSTED,
                      f"budget of {d.budget} evaluations used ({polls_made} polls)")
    return result(TuneStatus.CONVERGED, f"step below {tol:g} after {polls_made} polls")


# --------------------------------------------------------------------------- Pareto
def non_dominated(points: Sequence[tuple[float, float]]) -> list[int]:
    """Indices of the points not dominated in minimising both coordinates."""
    out = []
    for i, (a, b) in enumerate(points):
        if not any((c <= a and d <= b) and (c < a or d < b) for j, (c, d) in enumerate(points)
                   if j != i):
            out.append(i)
    return sorted(out, key=lambda i: points[i])


@dataclass(frozen=True)
class ParetoResult:
    costs: tuple[Cost, Cost]
    front: tuple[Evaluation, ...]           # non-dominated feasible evaluations, by cost 1
    runs: tuple[TuneResult, ...]            # the two ends, then one per epsilon
    evaluations: int


class _Say:
    """Progress of a task in a worker process: to its stderr, prefixed by the task."""

    def __init__(self, prefix: str):
        self.prefix = prefix

    def __call__(self, msg: str) -> None:
        import sys
        print(f"[{self.prefix}] {msg}", file=sys.stderr, flush=True)


def _substore(store: EvaluationStore | None, name: str, objective: Objective):
    if store is None:
        return None
    meta = dict(store.meta, run=name, cost=objective.cost.label,
                constraints=[c.label for c in objective.constraints])
    return EvaluationStore(store.dir / "runs" / name, meta, store.paths, store.value_names)


def _scan_run(evaluate, objective: Objective, x0, lo, hi, method: str, budget: int,
              base: tuple, store: EvaluationStore | None, paths, progress):
    """One run of a Pareto scan (a task): :func:`minimise` from ``base`` plus what its own
    store holds (a rerun resumes it). Returns the result and its own evaluations."""
    own = store.open() if store is not None else []
    history = [*base, *own]
    res = minimise(evaluate, objective, x0, lo, hi, method=method, budget=budget,
                   history=history, store=store, paths=paths, progress=progress)
    return res, tuple(history[len(base):])


def _scan_stage(evaluate, jobs, lo, hi, method, budget, base, store, paths, say, runner):
    """Runs of one stage of the scan (independent of each other: each from ``base``),
    on ``runner``; their (result, evaluations) in the order of ``jobs``. Every run keeps
    its own store ``DIR/runs/NAME/`` (one writer each); where the workers do not share
    this machine's files, the coordinator writes a finished run's rows into it."""
    runner = runner if runner is not None else SerialRunner()
    local = isinstance(runner, SerialRunner)
    shares = getattr(runner, "shares_files", True)
    stores = [_substore(store, name, obj) for name, obj, _ in jobs]
    tasks = [CallTask(name, _scan_run,
                      (evaluate, obj, tuple(float(v) for v in x0), tuple(lo), tuple(hi),
                       method, budget, tuple(base), st if (local or shares) else None, paths,
                       say if local else _Say(name)))
             for (name, obj, x0), st in zip(jobs, stores)]
    out = {}
    if local:
        for t in tasks:
            out[t.name] = t.fn(*t.args)
    else:
        for rec in runner.run(tasks):
            out[rec.name] = rec.result
            res, evs = rec.result
            st = stores[[j[0] for j in jobs].index(rec.name)]
            if st is not None and not shares:
                have = {e.index for e in st.open()}
                for e in evs:
                    if e.index not in have:
                        st.add(e, res.objective)
            say(f"pareto: {rec.name} done on {rec.worker}: {res.status.value}, "
                f"{res.evaluations} evaluations")
    return [out[name] for name, _, _ in jobs]


def pareto_scan(evaluate, costs: tuple[Cost, Cost], constraints: tuple[Constraint, ...],
                x0, lo, hi, *, n_eps: int = 15, method: str = "slsqp",
                budget_per_run: int = 8, total_budget: int | None = None,
                history: list | None = None,
                store: EvaluationStore | None = None, paths: Sequence[str] = (),
                progress: Callable[[str], None] | None = None, runner=None) -> ParetoResult:
    """Epsilon-constraint scan: minimise cost 1 and cost 2 alone (the ends), then cost 1
    subject to cost 2 <= eps for ``n_eps`` values between the ends. The runs of a stage
    are independent tasks on ``runner`` (default: this process): the two ends start from
    x0 with ``history``; every eps run from ``history`` and the ends' evaluations (not
    the other eps runs'), at the best of those that meets its eps; so the front is the
    same on one core or N workers. The front: the non-dominated feasible evaluations of
    every run. ``total_budget``: eps run k starts only if the evaluations before the eps
    stage plus k runs of ``budget_per_run`` stay below it.

    ``store``: the scan's directory; each run keeps ``runs/NAME/evaluations.csv`` (NAME
    ``end_1``, ``end_2``, ``eps_01``...; a rerun resumes every run from it) and the
    scan's ``evaluations.csv`` is rewritten (atomically) with all of them after each
    stage."""
    say = progress or (lambda m: None)
    base = tuple(replace(e, index=k) for k, e in enumerate(history or ()))
    c1, c2 = costs
    if store is not None:
        store.check_meta()
    say(f"pareto: the two ends, minimise {c1.label} and {c2.label}")
    ends_out = _scan_stage(evaluate, [(f"end_{k + 1}", Objective(c, constraints), x0)
                                      for k, c in enumerate(costs)],
                           lo, hi, method, budget_per_run, base, store, paths, say, runner)
    runs = [r for r, _ in ends_out]
    # renumbered: the ends' evaluations are numbered within each end's own history
    pool = [replace(e, index=k) for k, e in
            enumerate([*base, *(e for _, evs in ends_out for e in evs)])]
    evaluated = [e for _, evs in ends_out for e in evs]
    _write_merged(store, evaluated, Objective(c1, constraints))
    ends = [r.best for r in runs if r.best is not None]
    if len(ends) == 2:
        e_hi, e_lo = c2(ends[0].values), c2(ends[1].values)
        jobs = []
        for k, eps in enumerate(np.linspace(e_hi, e_lo, n_eps + 2)[1:-1]):
            if total_budget is not None and len(pool) + k * budget_per_run >= total_budget:
                say(f"pareto: {len(pool)} evaluations + {k} runs of {budget_per_run}: the "
                    f"total budget {total_budget}; {k} of {n_eps} eps runs")
                break
            bound = CostBound(f"{c2.label}<={eps:.6g}", c2, eps)
            obj = Objective(c1, (*constraints, bound))
            ok = [e for e in pool if obj.feasible(e)]
            start = min(ok, key=obj.value) if ok else min(
                (e for e in pool if e.ok), key=lambda e: abs(c2(e.values) - eps))
            jobs.append((f"eps_{k + 1:02d}", obj, np.array(start.x)))
        say(f"pareto: {len(jobs)} eps runs: minimise {c1.label} with {c2.label} <= eps")
        eps_out = _scan_stage(evaluate, jobs, lo, hi, method, budget_per_run, tuple(pool),
                              store, paths, say, runner)
        runs += [r for r, _ in eps_out]
        evaluated += [e for _, evs in eps_out for e in evs]
        _write_merged(store, evaluated, Objective(c1, constraints))
    base_obj = Objective(c1, constraints)
    allev = [*base, *evaluated]
    feas = [e for e in allev if base_obj.feasible(e)]
    pts = [(c1(e.values), c2(e.values)) for e in feas]
    front = tuple(feas[i] for i in non_dominated(pts))
    return ParetoResult(costs, front, tuple(runs), len(allev))


def _write_merged(store: EvaluationStore | None, evs, objective: Objective) -> None:
    """The scan's ``evaluations.csv``: every run's evaluations, end_1 first, renumbered
    (written to a temporary file and renamed: never half-written)."""
    if store is None:
        return
    text = store.header_text() + "".join(
        store.row_text(replace(e, index=k), objective) for k, e in enumerate(evs))
    write_atomic(store.csv, text)
