"""One-parameter studies of the orbit: walk its branch over a range, stability at each point.

``sweep(params, "control.Kv", lo, hi, step, guess)`` converges the orbit at the parameter's
own value, then walks the branch by pseudo-arclength (:func:`..analysis.pseudo_arclength`,
the one walker) up and down from it until the walk leaves [lo, hi]. The walk lands on the
grid values ``value0 + k step`` (points of kind ``grid``; a grid value jumped over near a fold
is polished by Newton at that exact value) and keeps the points it made between them (kind
``extra``). A fold of the branch is passed, so a grid value can have several orbits. Every
point gets its Floquet multipliers, event signature and indicators from the variational run
of its last corrector step (no extra period). A direction ends where the walk leaves the
range or the corrector fails down to the smallest step; the result says where and why.
Between consecutive points the stability changes, branch folds and event-order changes are
located on the branch to 1e-6 in the parameter and classified
(:func:`..analysis.locate_bifurcations`).

Each direction is a pure function of (params, path, grid, start point) -> records
(:func:`sweep_direction`), so the two can run in separate processes. Points are appended to a
:class:`PointStore` as they are found (one CSV row each, flushed), so an interrupted sweep
resumes from the last point of each direction; how a direction ended and its bifurcations
are recorded too, so a finished direction is not walked again.
"""

from __future__ import annotations

import csv
import io
import json
import math
import time
from dataclasses import dataclass
from enum import Enum
from pathlib import Path
from typing import Callable

import numpy as np

from ..analysis import (ArclengthPoint, ArclengthStatus, Bifurcation, BifurcationType,
                        BranchPoint, BranchSolver, PointKind, grid_values, locate_bifurcations,
                        pseudo_arclength)
from ..errors import InputError
from ..leg.feasibility import is_feasible
from ..files import write_atomic
from ..config import get_path, replace_path
from ..leg.params import Params, params_to_dict
from ..leg.cache import params_digest
from .continuation import MAX_EXTRA, MAX_JUMPS, OrbitBranch
from .orbit import SCALE, orbit_indicators, unknowns_of

__all__ = ["SweepPoint", "SweepResult", "DirectionResult", "SweepStatus", "PointStore",
           "sweep", "sweep_direction", "grid_values", "crossings", "ranges_where",
           "INDICATORS", "INTERPOLATED"]

#: indicator columns of a sweep point (name -> unit), from the orbit's hop record
INDICATORS = {
    "mean_velocity": "m/s", "period": "s", "flight_fraction": "1", "apex_height": "m",
    "apex_com_height": "m", "cmske": "J", "cmske_ratio": "1", "effective_mass": "kg",
    "theta_r_range_deg": "deg", "min_ankle_height": "m", "toe_ahead_of_com": "m",
    "peak_vertical_force": "N", "friction_needed": "1", "energy_before_impact": "J",
}


#: columns added after the first sweeps (at the end of a row): how the walk made the point
WALK_COLUMNS = ("kind", "iterations", "periods", "plain_periods", "failed_steps", "seconds",
                "dp_ds", "events", "multipliers", "event_times")


def _multipliers_text(ms) -> str:
    return ";".join(f"{z.real:.12g},{z.imag:.12g}" for z in ms)


def _multipliers_of(text: str) -> tuple[complex, ...]:
    return tuple(complex(*map(float, m.split(","))) for m in text.split(";") if m)


class SweepStatus(Enum):
    COMPLETED = "completed"
    START_FAILED = "start_failed"


@dataclass(frozen=True)
class SweepPoint:
    """A converged orbit of the sweep at ``value`` of the swept parameter (SI units), and
    what the walk spent on it: corrector ``iterations``, variational ``periods``,
    ``plain_periods`` (for dF/dp) and ``failed_steps`` (corrector tries given up before
    it), ``seconds`` of wall time. ``dp_ds``: the p component of the branch tangent (None
    for a polished grid point); ``events``: the event names of its period, ``event_times``
    their times from the impact [s]."""

    value: float
    direction: int                      # +1 walking up, -1 walking down, 0 the start
    stable: bool
    spectral_radius: float
    indicators: dict
    touchdown_state: tuple              # pre-impact [q, v], paper coordinates
    kind: PointKind = PointKind.TARGET
    iterations: int = 0
    periods: int = 0
    plain_periods: int = 0
    failed_steps: int = 0
    seconds: float = 0.0
    dp_ds: float | None = None
    events: tuple[str, ...] = ()
    multipliers: tuple[complex, ...] = ()
    event_times: tuple[float, ...] = ()

    @property
    def feasible(self) -> bool:
        return is_feasible(self.indicators.get("min_ankle_height", math.nan))

    def json_row(self) -> dict:
        """:meth:`row` with the types of the orbit JSON: ``stable`` and ``feasible`` as
        booleans (the CSV keeps ``stable`` as 1/0, as the stored studies have it)."""
        return dict(self.row(), stable=self.stable, feasible=self.feasible)

    def row(self) -> dict:
        """The point as a row of ``points.csv``."""
        r = dict(value=self.value, direction=self.direction, stable=int(self.stable),
                 spectral_radius=self.spectral_radius, **self.indicators)
        r.update({f"x{i}": v for i, v in enumerate(self.touchdown_state)})
        r.update(kind=self.kind.value, iterations=self.iterations, periods=self.periods,
                 plain_periods=self.plain_periods, failed_steps=self.failed_steps,
                 seconds=round(self.seconds, 4),
                 dp_ds="" if self.dp_ds is None else self.dp_ds,
                 events=" ".join(self.events), multipliers=_multipliers_text(self.multipliers),
                 event_times=" ".join(f"{t:.17g}" for t in self.event_times))
        return r

    @classmethod
    def from_row(cls, r: dict) -> "SweepPoint":
        walk = {}
        if r.get("kind"):
            walk = dict(kind=PointKind(r["kind"]), iterations=int(r["iterations"]),
                        periods=int(r["periods"]), plain_periods=int(r["plain_periods"]),
                        failed_steps=int(r["failed_steps"]), seconds=float(r["seconds"]),
                        dp_ds=float(r["dp_ds"]) if r["dp_ds"] not in ("", None) else None,
                        events=tuple((r["events"] or "").split()),
                        multipliers=_multipliers_of(r["multipliers"] or ""),
                        event_times=tuple(float(t) for t in
                                          (r.get("event_times") or "").split()))
        return cls(float(r["value"]), int(r["direction"]), bool(int(r["stable"])),
                   float(r["spectral_radius"]), {k: float(r[k]) for k in INDICATORS},
                   tuple(float(r[f"x{i}"]) for i in range(12)), **walk)

    def branch_point(self) -> BranchPoint:
        return BranchPoint(self.value, unknowns_of(np.array(self.touchdown_state)),
                           self.spectral_radius, self.events, self.dp_ds, self.multipliers,
                           self.event_times)


@dataclass(frozen=True)
class DirectionResult:
    """One direction of a sweep: its new points in the order of the walk, how it ended,
    the bifurcations located along it (from the start point on)."""

    name: str
    points: tuple[SweepPoint, ...]
    end: str
    status: ArclengthStatus | None
    bifurcations: tuple[Bifurcation, ...] = ()


@dataclass(frozen=True)
class SweepResult:
    """All converged points along the branch (the down walk reversed, the start, the up
    walk: sorted by value where the branch has no fold) and how each direction ended."""

    path: str
    start_value: float
    points: tuple[SweepPoint, ...]
    ends: dict                          # {"up": message, "down": message}
    stability_boundaries: tuple[float, ...] = ()   # values where the radius crosses 1
    zero_velocity: tuple[float, ...] = ()          # values where the mean velocity is 0
    feasibility_boundaries: tuple[float, ...] = ()  # values where min z_B crosses 0
    status: SweepStatus = SweepStatus.COMPLETED
    message: str = ""
    bifurcations: tuple[dict, ...] = ()  # located: value, type, multipliers, direction, ...

    @property
    def grid_points(self) -> tuple[SweepPoint, ...]:
        return tuple(p for p in self.points if p.kind is not PointKind.EXTRA)

    def profile(self) -> dict:
        """Per walked point (the start aside): averages of what it cost."""
        pts = [p for p in self.points if p.direction != 0]
        if not pts:
            return dict(points=0)
        n = len(pts)
        return dict(points=n, seconds_per_point=sum(p.seconds for p in pts) / n,
                    iterations_per_point=sum(p.iterations for p in pts) / n,
                    variational_periods_per_point=sum(p.periods for p in pts) / n,
                    plain_periods_per_point=sum(p.plain_periods for p in pts) / n,
                    failed_steps=sum(p.failed_steps for p in pts),
                    grid_points=sum(p.kind is PointKind.TARGET for p in pts),
                    extra_points=sum(p.kind is PointKind.EXTRA for p in pts))

    def stability_changes(self) -> list[dict]:
        """One entry per change of stability between neighbouring orbits of the branch:
        the bifurcation the walker found between them (``how``: ``located`` to 1e-6, or
        ``bracketed`` when the location stopped short), else the spectral radius
        interpolated linearly to 1 between the two (``how``: :data:`INTERPOLATED`); with
        ``type``, ``value`` and the ``bracket`` of the two orbits' values."""
        out = []
        for a, b in zip(self.points, self.points[1:]):
            if a.stable == b.stable:
                continue
            fa, fb = a.spectral_radius - 1.0, b.spectral_radius - 1.0
            guess = a.value + (b.value - a.value) * fa / (fa - fb) if fa != fb else a.value
            found = [bf for bf in self.bifurcations if _same_pair(bf.get("bracket"), a, b)]
            if found:
                bf = min(found, key=_preference)
                out.append(dict(value=bf["value"], type=bf["type"],
                                how="located" if bf.get("located", True) else "bracketed",
                                bracket=[a.value, b.value]))
            else:
                out.append(dict(value=float(guess), type="radius = 1", how=INTERPOLATED,
                                bracket=[a.value, b.value]))
        return out

    def summary(self) -> dict:
        stable = [p.value for p in self.points if p.stable]
        vals = [p.value for p in self.points]
        return dict(path=self.path, start_value=self.start_value, status=self.status.value,
                    message=self.message, points=len(self.points), ends=self.ends,
                    value_range=[min(vals), max(vals)] if vals else None,
                    stable_range=[min(stable), max(stable)] if stable else None,
                    feasible_ranges=ranges_where(self.points, lambda p: p.feasible),
                    stability_changes=self.stability_changes(),
                    stability_boundaries=list(self.stability_boundaries),
                    zero_velocity=list(self.zero_velocity),
                    feasibility_boundaries=list(self.feasibility_boundaries),
                    interpolated=f"stability_boundaries, zero_velocity and "
                                 f"feasibility_boundaries: {INTERPOLATED} (the located "
                                 f"values: stability_changes, bifurcations)",
                    bifurcations=list(self.bifurcations),
                    folds=[b["value"] for b in self.bifurcations
                           if b["type"] == BifurcationType.BRANCH_FOLD.value],
                    profile=self.profile())


#: how a value between two orbits is found when no bifurcation was located there
INTERPOLATED = "linear interpolation between neighbouring orbits"

#: which of several bifurcations between two orbits explains a change of stability: a
#: multiplier through the unit circle before an event change, before a branch fold
_TYPE_RANK = {BifurcationType.FOLD.value: 0, BifurcationType.PERIOD_DOUBLING.value: 0,
              BifurcationType.NEIMARK_SACKER.value: 0, BifurcationType.EVENT_CHANGE.value: 1,
              BifurcationType.BRANCH_FOLD.value: 2}


def _preference(b: dict) -> tuple:
    return (0 if b.get("located", True) else 1, _TYPE_RANK.get(b.get("type"), 1))


def _same_pair(bracket, a: "SweepPoint", b: "SweepPoint") -> bool:
    """The bifurcation's bracket is the pair of orbits (a, b), in either order."""
    if not bracket or len(bracket) != 2:
        return False
    tol = 1e-12 * max(1.0, abs(a.value), abs(b.value))
    x, y = sorted(map(float, bracket))
    lo, hi = sorted((a.value, b.value))
    return abs(x - lo) <= tol and abs(y - hi) <= tol


def ranges_where(points, holds: Callable[["SweepPoint"], bool]) -> list[list[float]]:
    """The parameter values where ``holds(point)``, as sorted disjoint [lo, hi] ranges.

    ``points`` in branch order (a sweep's points are: the down walk reversed, the start, the
    up walk): every run of consecutive points along the branch where it holds covers
    [min, max] of their values, and the runs' ranges are merged where they overlap. Where a
    branch folds back, its two sheets cover the same values; sorting all points by value
    would interleave them and cut a stretch into single points."""
    runs, run = [], None
    for pt in points:
        if holds(pt):
            run = [pt.value, pt.value] if run is None else [min(run[0], pt.value),
                                                             max(run[1], pt.value)]
        elif run is not None:
            runs.append(run)
            run = None
    if run is not None:
        runs.append(run)
    out: list[list[float]] = []
    for lo, hi in sorted(runs):
        if out and lo <= out[-1][1]:
            out[-1][1] = max(out[-1][1], hi)
        else:
            out.append([lo, hi])
    return out


def crossings(values, f) -> tuple[float, ...]:
    """Linear interpolation of the zeros of f between consecutive values (in walk order)."""
    out = []
    for (a, fa), (b, fb) in zip(zip(values, f), zip(values[1:], f[1:])):
        if fa == 0.0:
            out.append(float(a))
        elif fa * fb < 0.0:
            out.append(float(a + (b - a) * fa / (fa - fb)))
    return tuple(out)


class PointStore:
    """A sweep's points in ``DIR/points.csv`` (appended and flushed one by one), its
    definition in ``DIR/sweep.json``, how each direction ended (``ends.json``) and its located
    bifurcations (``bifurcations.json``); reopening the same sweep resumes it, another sweep
    in the same directory is refused."""

    def __init__(self, directory: Path, params: Params, path: str, lo: float, hi: float,
                 step: float):
        self.dir = Path(directory)
        self.meta = dict(params_digest=params_digest(params), path=path, lo=lo, hi=hi,
                         step=step)
        self.csv = self.dir / "points.csv"
        self.meta_file = self.dir / "sweep.json"
        self._fields = ["value", "direction", "stable", "spectral_radius", *INDICATORS,
                        *(f"x{i}" for i in range(12)), *WALK_COLUMNS]

    def open(self) -> list[SweepPoint]:
        """Create the directory or check that it holds this sweep; the points so far."""
        self.dir.mkdir(parents=True, exist_ok=True)
        if self.meta_file.exists():
            old = json.loads(self.meta_file.read_text())
            if {k: old.get(k) for k in self.meta} != self.meta:
                raise InputError(f"--out: {str(self.dir)!r} holds another sweep "
                                 f"({old.get('path')} over [{old.get('lo')}, {old.get('hi')}] "
                                 f"step {old.get('step')}, parameters {old.get('params_digest')})"
                                 f"; allowed: a new directory or the same sweep to resume it")
        else:
            _write_json(self.meta_file, self.meta)
        if not self.csv.exists():
            with self.csv.open("w", newline="") as fh:
                csv.DictWriter(fh, self._fields).writeheader()
            return []
        raw = self.csv.read_bytes()
        if raw and not raw.endswith(b"\n"):
            # a row cut short by a kill: drop it so the next row starts on its own line
            self.csv.write_bytes(raw[:raw.rfind(b"\n") + 1])
        points = []
        with self.csv.open(newline="") as fh:
            reader = csv.DictReader(fh)
            for r in reader:
                try:
                    points.append(SweepPoint.from_row(r))
                except (KeyError, TypeError, ValueError):
                    break  # a row cut short by a kill: the sweep recomputes it
            header = reader.fieldnames or []
        if header != self._fields:
            # a store from before the walk columns: rewrite it with them (same points)
            tmp = self.csv.with_name(self.csv.name + ".part")
            with tmp.open("w", newline="") as fh:
                w = csv.DictWriter(fh, self._fields)
                w.writeheader()
                for p in points:
                    w.writerow(p.row())
            tmp.replace(self.csv)
        return points

    def ends(self) -> dict:
        """How each direction ended, as recorded (a resumed sweep does not retry them)."""
        f = self.dir / "ends.json"
        return json.loads(f.read_text()) if f.exists() else {}

    def set_end(self, direction: str, message: str) -> None:
        _write_json(self.dir / "ends.json", dict(self.ends(), **{direction: message}))

    def bifurcations(self) -> dict:
        f = self.dir / "bifurcations.json"
        return json.loads(f.read_text()) if f.exists() else {}

    def set_bifurcations(self, direction: str, items: list) -> None:
        _write_json(self.dir / "bifurcations.json",
                    dict(self.bifurcations(), **{direction: items}))

    def add(self, p: SweepPoint) -> None:
        buf = io.StringIO()
        csv.DictWriter(buf, self._fields).writerow(p.row())
        with self.csv.open("a", newline="") as fh:
            fh.write(buf.getvalue())   # one write: an interrupt cannot split the row
            fh.flush()

    def write_result(self, result: SweepResult, params: Params) -> Path:
        out = self.dir / "result.json"
        _write_json(out, dict(result.summary(), parameters=params_to_dict(params)))
        return out


def _write_json(path: Path, data) -> None:
    write_atomic(path, json.dumps(data, indent=2, default=float) + "\n")


def _sweep_point(pt: ArclengthPoint, direction: int) -> SweepPoint:
    info = pt.info
    data = info.data
    ind = orbit_indicators(data.hop) if data.hop is not None else {}
    return SweepPoint(float(pt.p), direction, bool(data.floquet.stable),
                      float(data.floquet.spectral_radius),
                      {k: float(ind.get(k, math.nan)) for k in INDICATORS},
                      tuple(float(x) for x in data.touchdown_state), pt.kind, pt.iterations,
                      pt.evaluations, pt.fp_evaluations, pt.failed_steps, pt.seconds,
                      None if pt.tangent is None else float(pt.tangent[-1]),
                      tuple(info.signature), tuple(info.multipliers), tuple(info.times))


def _say_point(say, path, pt: SweepPoint) -> None:
    say(f"{path} = {pt.value:g}: radius {pt.spectral_radius:.4f}"
        f"{'' if pt.stable else ' (unstable)'}, v {pt.indicators['mean_velocity']:+.3f}"
        f"{' (extra)' if pt.kind is PointKind.EXTRA else ''}")


def _solver(orbit: OrbitBranch, p_scale: float) -> BranchSolver:
    return BranchSolver(orbit.F, F_p=orbit.F_p, scale=SCALE, p_scale=p_scale, tol=1e-9,
                        hook=orbit.info)


#: walk ends after which a sweep tries Newton at the next grid value (natural continuation's
#: step): the corrector failed down to the smallest step or crawled, typically at an event
#: change that ends the smooth branch while the orbit continues beyond it. A fold that
#: turns the branch back out of the range is a real end and is not jumped.
JUMPED_ENDS = (ArclengthStatus.STEP_TOO_SMALL, ArclengthStatus.CRAWLING)


def _jump(orbit: OrbitBranch, start: SweepPoint, target: float, sign: int):
    """The orbit at ``target`` by damped Newton from ``start``'s orbit (analytic Jacobians
    only, 8 iterations: a jump that fails must not cost finite differences), as an
    ArclengthPoint of kind ``grid``, or None."""
    t0 = time.perf_counter()
    periods, plain = orbit.variational_periods, orbit.plain_periods
    sol = orbit.solve(unknowns_of(np.array(start.touchdown_state)), target, max_iter=8,
                      fd_fallback=False)
    if not sol.converged:
        return None
    info = orbit.info(sol.u, target)
    return ArclengthPoint(target, sol.u, PointKind.TARGET, None, sol.iterations,
                          orbit.variational_periods - periods, orbit.plain_periods - plain,
                          0, seconds=time.perf_counter() - t0, info=info)


def sweep_direction(params: Params, path: str, lo: float, hi: float, step: float,
                    start: SweepPoint, name: str, *, resume: tuple[SweepPoint, ...] = (),
                    on_point: Callable[[SweepPoint], None] | None = None,
                    progress: Callable[[str], None] | None = None,
                    locate: bool = True, event_changes: str = "all") -> DirectionResult:
    """Walk the branch from ``start`` (``name``: "up" or "down"; ``resume``: the points
    this direction already made, in walk order) until it leaves [lo, hi]; then locate the
    bifurcations between its consecutive points (start included)."""
    say = progress or (lambda m: None)
    sign = +1 if name == "up" else -1
    orbit = OrbitBranch(lambda v: replace_path(params, path, v))
    grid = grid_values(start.value, lo, hi, step)
    chain = [start, *resume]
    last = chain[-1]
    previous = None
    if len(chain) >= 2:
        previous = (unknowns_of(np.array(chain[-2].touchdown_state)), chain[-2].value)
    new: list[SweepPoint] = []

    def record(apt: ArclengthPoint) -> None:
        if apt.kind is PointKind.START:
            return
        sp = _sweep_point(apt, sign)
        new.append(sp)
        if on_point is not None:
            on_point(sp)
        _say_point(say, path, sp)

    jumps: list[str] = []
    while True:
        res = pseudo_arclength(
            orbit.F, unknowns_of(np.array(last.touchdown_state)), last.value, direction=sign,
            bounds=(lo, hi), targets=grid, scale=SCALE, p_scale=None, ds=step,
            ds_min=step / 64, ds_max=4 * step, max_steps=8 * len(grid) + 40,
            F_p=orbit.F_p, hook=orbit.info, previous=previous, on_point=record,
            tangent_by_fit=True, max_extra=MAX_EXTRA,
            progress=lambda m: say(f"{path}: {name}: {m}") if m.startswith(
                ("arclength: corrector", "arclength: fold", "arclength: no polished"))
            else None)
        if len(jumps) == MAX_JUMPS or res.status not in JUMPED_ENDS:
            break
        walked = (*chain, *new)
        far = (max if sign > 0 else min)(walked, key=lambda q: q.value)
        ahead = [g for g in grid if sign * (g - far.value) > 1e-9 * max(1.0, abs(g))]
        if not ahead:
            break
        target = min(ahead) if sign > 0 else max(ahead)
        # from where the walk stopped first: on an S-shaped pair of folds that is nearer
        # the part going on than the furthest point (the first turn), from which Newton
        # may not contract (B at 1200 J: 0.7229 -> 0.8 in 5 iterations, 0.7619 not in 8)
        starts = [walked[-1]] + ([far] if far is not walked[-1] else [])
        jumped, start = None, None
        for start in starts:
            jumped = _jump(orbit, start, target, sign)
            if jumped is not None:
                break
        if jumped is None:
            say(f"{path}: {name}: no orbit at {target:g} by Newton from "
                f"{' or '.join(f'{q.value:g}' for q in starts)}")
            break
        jumps.append(f"{start.value:g} -> {target:g}")
        say(f"{path}: {name}: jumped from {start.value:g} ({res.status.value}) to {target:g}")
        record(jumped)
        last, previous = new[-1], None
    if res.status is ArclengthStatus.COMPLETED:
        end = res.message
    else:
        at = (new or chain)[-1].value
        end = f"no orbit beyond {at:g} ({res.status.value}: {res.message})"
    if jumps:
        end += f"; jumped past the end of a smooth branch by Newton at the next grid value: " \
               f"{', '.join(jumps)}"
    say(f"{path}: {name}: {end}")
    bifs: tuple[Bifurcation, ...] = ()
    if locate:
        bifs = locate_bifurcations([q.branch_point() for q in (*chain, *new)],
                                   _solver(orbit, res.p_scale), event_changes=event_changes)
        for b in bifs:
            say(f"{path}: {name}: {b.type.value} at {b.value:.7g}"
                f"{'' if b.located else ' (not located to tolerance)'}")
    return DirectionResult(name, tuple(new), end, res.status, bifs)


def sweep(params: Params, path: str, lo: float, hi: float, step: float, guess, *,
          store: PointStore | None = None, directions=("up", "down"),
          progress: Callable[[str], None] | None = None,
          event_changes: str = "all") -> SweepResult:
    """Walk the branch of the orbit of ``params`` (``guess``: a touchdown state near it)
    over [lo, hi] of the parameter ``path`` (dotted, SI units), landing on the grid
    ``value0 + k step``; ``directions``: which walks to make ("up", "down")."""
    say = progress or (lambda m: None)
    v0 = get_path(params, path)
    if not (step > 0 and math.isfinite(step)):
        raise InputError(f"step: {step!r} is not a positive number; allowed: step > 0")
    if not (lo <= v0 <= hi):
        raise InputError(f"{path}: the start value {v0:g} is outside [{lo:g}, {hi:g}]; "
                         f"allowed: lo <= start <= hi")
    bad = [d for d in directions if d not in ("up", "down")]
    if bad:
        raise InputError(f"directions: {bad[0]!r}; allowed: 'up', 'down'")
    done = store.open() if store is not None else []

    def record(p: SweepPoint) -> None:
        done.append(p)
        if store is not None:
            store.add(p)

    start = next((p for p in done if p.direction == 0), None)
    if start is None:
        t0 = time.perf_counter()
        orbit = OrbitBranch(lambda v: replace_path(params, path, v))
        g = np.asarray(guess, dtype=float)
        sol = orbit.solve(unknowns_of(g) if g.size == 12 else g, v0)
        if not sol.converged:
            return SweepResult(path, v0, (), {}, status=SweepStatus.START_FAILED,
                               message=f"Newton at the start: {sol.status.value} "
                                       f"{sol.message}")
        info = orbit.info(sol.u, v0)
        apt = ArclengthPoint(v0, sol.u, PointKind.TARGET, None, sol.iterations,
                             orbit.variational_periods, orbit.plain_periods, 0,
                             seconds=time.perf_counter() - t0, info=info)
        start = _sweep_point(apt, 0)
        record(start)
        _say_point(say, path, start)
    ends, bifs = {}, {}
    recorded = store.ends() if store is not None else {}
    recorded_b = store.bifurcations() if store is not None else {}
    walks = {}
    for name in directions:
        sign = 1 if name == "up" else -1
        mine = [p for p in done if p.direction == sign]
        if name in recorded:
            ends[name] = recorded[name]
            bifs[name] = recorded_b.get(name, [])
            walks[name] = mine
            continue
        d = sweep_direction(params, path, lo, hi, step, start, name, resume=tuple(mine),
                            on_point=record, progress=say, event_changes=event_changes)
        ends[name] = d.end
        bifs[name] = [dict(b.to_dict(), direction=name) for b in d.bifurcations]
        walks[name] = [*mine, *d.points]
        if store is not None:
            store.set_bifurcations(name, bifs[name])
            store.set_end(name, d.end)
    pts = tuple([*reversed(walks.get("down", [])), start, *walks.get("up", [])])
    vals = [p.value for p in pts]
    bif_list = tuple(sorted((b for n in directions for b in bifs.get(n, [])),
                            key=lambda b: b["value"]))
    return SweepResult(
        path, v0, pts, ends,
        stability_boundaries=crossings(vals, [p.spectral_radius - 1.0 for p in pts]),
        zero_velocity=crossings(vals, [p.indicators["mean_velocity"] for p in pts]),
        feasibility_boundaries=crossings(vals, [p.indicators["min_ankle_height"] for p in pts]),
        bifurcations=bif_list)
