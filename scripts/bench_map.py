#!/usr/bin/env python
"""Benchmark of a stability map with 1 and with 2 workers, side by side in one run (not a test).

Default: a small map of case B (E0 950..1000 step 50, K_v -0.1..0.1 step 0.05: 2 columns of
5 orbits); ``--full``: the map of issue 8 (E0 500..1500 step 100, K_v -2..2 step 0.1). Both
runs start from the cached orbit of B and write into fresh temporary stores. Also one
cached solve of the same start orbit (Newton from its cached state, with multipliers and
indicators, as a sweep point gets them), for the cost of a continuation point against it.

    python scripts/bench_map.py [--full] [--json] [--x-range LO HI STEP] [--y-range LO HI STEP]
    python scripts/bench_map.py --profile [--json]     # counts per point, one process
    python scripts/bench_map.py --profile --markdown FILE.json   # the table of a saved --json

``points``: the orbits of the map (its columns' points); ``seconds_per_point``: the
one-worker wall time over them (the spine, failed steps and bisections included).

``--profile`` runs the map once in this process and counts, by wrapping the methods of
:class:`~hopleg_pin.studies.orbit.OrbitProblem` and the Newton solver of ``find_orbit`` from
outside: variational and plain periods, finite-difference Jacobians, Newton runs of
``find_orbit`` (iterations, failures) and the time each kind took; and, next to them, the
walker's own per-point counts (``SweepResult.profile()``: corrector iterations, periods,
failed steps); printed as Markdown tables.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from collections import defaultdict
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from hopleg_pin import load_params
from hopleg_pin.studies import orbit as orbit_mod
from hopleg_pin.leg.cache import load_cache
from hopleg_pin.studies.orbit import OrbitProblem, find_orbit
from hopleg_pin.studies.parallel import PoolRunner, SerialRunner
from hopleg_pin.studies.stability_map import stability_map, stable_ranges

SMALL = dict(x=(950.0, 1000.0, 50.0), y=(-0.1, 0.1, 0.05))
FULL = dict(x=(500.0, 1500.0, 100.0), y=(-2.0, 2.0, 0.1))


def _map(grid, runner, p, x0):
    with tempfile.TemporaryDirectory(prefix="bench-map-") as d:
        t = time.perf_counter()
        m = stability_map(p, "control.E0", grid["x"], "control.Kv", grid["y"], x0,
                          out=Path(d), runner=runner)
        return m, time.perf_counter() - t


def same_map(a, b, tol=1e-9) -> bool:
    """The same columns, orbits (touchdown states to ``tol``), stability and stable ranges."""
    if [c.x for c in a.columns] != [c.x for c in b.columns]:
        return False
    for ca, cb in zip(a.columns, b.columns):
        pa, pb = ca.sweep.points, cb.sweep.points
        if [p.value for p in pa] != [p.value for p in pb]:
            return False
        for u, v in zip(pa, pb):
            if u.stable != v.stable or abs(u.spectral_radius - v.spectral_radius) > tol:
                return False
            if np.max(np.abs(np.subtract(u.touchdown_state, v.touchdown_state))) > tol:
                return False
        if stable_ranges(pa) != stable_ranges(pb):
            return False
        if len(ca.sweep.stability_boundaries) != len(cb.sweep.stability_boundaries) or \
                not np.allclose(ca.sweep.stability_boundaries, cb.sweep.stability_boundaries,
                                atol=tol, rtol=0):
            return False
    return True


def cached_solve(p, x0, repeats: int = 3) -> float:
    """The median wall time of a warm cached solve [s]: a first solve builds the model and
    warms the caches (a one-time cost no map point pays again), then ``repeats`` timed ones."""
    times = []
    for i in range(repeats + 1):
        t = time.perf_counter()
        res = find_orbit(p, x0)
        dt = time.perf_counter() - t
        assert res.converged, res.status
        if i:
            times.append(dt)
    return float(np.median(times))


def bench(grid) -> dict:
    p = load_params().case("B")
    x0 = np.array(load_cache()["B"]["touchdown_state"])
    solve_s = cached_solve(p, x0)
    m1, t1 = _map(grid, SerialRunner(), p, x0)
    with PoolRunner(2) as runner:
        m2, t2 = _map(grid, runner, p, x0)      # the workers' start-up included
    points = sum(len(c.sweep.points) for c in m1.columns)
    return dict(case="B", x_range=list(grid["x"]), y_range=list(grid["y"]),
                workers_1_s=round(t1, 2), workers_2_s=round(t2, 2),
                speedup=round(t1 / t2, 3), same_result=same_map(m1, m2), points=points,
                spine_points=len(m1.spine.points), seconds_per_point=round(t1 / points, 3),
                cached_solve_s=round(solve_s, 3),
                point_over_cached_solve=round(t1 / points / solve_s, 2),
                columns=[dict(x=c.x, stable_ranges=stable_ranges(c.sweep.points))
                         for c in m1.columns])


# ------------------------------------------------------------------------------- profile
class Counter:
    def __init__(self):
        self.n = defaultdict(int)
        self.t = defaultdict(float)
        self.solves: list[dict] = []      # one per Newton run, in the order they ran
        self._open: dict = {}            # id(problem) -> counts of the running solve

    def add(self, key, dt, n=1):
        self.n[key] += n
        self.t[key] += dt


@contextmanager
def instrumented(c: Counter):
    """Count OrbitProblem's periods and FD Jacobians and the Newton runs of find_orbit."""
    period, fd, newton = OrbitProblem.period, OrbitProblem.fd_section_jacobian, \
        orbit_mod.newton_solve

    def period_w(self, x0, variational=False):
        t = time.perf_counter()
        try:
            return period(self, x0, variational=variational)
        finally:
            kind = "variational period" if variational else "plain period"
            c.add(kind, time.perf_counter() - t)
            if id(self) in c._open:
                c._open[id(self)][kind] += 1

    def fd_w(self, *a, **k):
        t = time.perf_counter()
        try:
            return fd(self, *a, **k)
        finally:
            c.add("finite-difference Jacobian", time.perf_counter() - t)

    def newton_w(*a, **k):
        prob = getattr(a[0], "__self__", None)      # find_orbit passes prob.residual
        mine = c._open.setdefault(id(prob), defaultdict(int))
        t = time.perf_counter()
        try:
            sol = newton(*a, **k)
        finally:
            c._open.pop(id(prob), None)
        dt = time.perf_counter() - t
        ctl = getattr(getattr(prob, "params", None), "control", None)
        c.solves.append(dict(E0=getattr(ctl, "E0", None), Kv=getattr(ctl, "Kv", None),
                             converged=bool(sol.converged), iterations=int(sol.iterations),
                             variational_periods=mine["variational period"],
                             plain_periods=mine["plain period"], seconds=round(dt, 3)))
        c.add("orbit solve (Newton run)", dt)
        c.add("Newton iteration", 0.0, sol.iterations)
        if not sol.converged:
            c.add("failed solve", dt)
            c.add("Newton iteration in failed solves", 0.0, sol.iterations)
        return sol

    OrbitProblem.period, OrbitProblem.fd_section_jacobian = period_w, fd_w
    orbit_mod.newton_solve = newton_w
    try:
        yield c
    finally:
        OrbitProblem.period, OrbitProblem.fd_section_jacobian = period, fd
        orbit_mod.newton_solve = newton


def profile(grid) -> dict:
    p = load_params().case("B")
    x0 = np.array(load_cache()["B"]["touchdown_state"])
    c = Counter()
    solve_s = cached_solve(p, x0)
    with instrumented(c):
        m, t = _map(grid, SerialRunner(), p, x0)
    points = sum(len(col.sweep.points) for col in m.columns)
    rows = [dict(what=k, count=c.n[k], per_point=round(c.n[k] / points, 2),
                 seconds=round(c.t[k], 2), per_point_s=round(c.t[k] / points, 3),
                 each_s=round(c.t[k] / c.n[k], 4) if c.n[k] and c.t[k] else None)
            for k in ("orbit solve (Newton run)", "Newton iteration", "variational period",
                      "plain period", "finite-difference Jacobian", "failed solve",
                      "Newton iteration in failed solves")]
    return dict(case="B", x_range=list(grid["x"]), y_range=list(grid["y"]), wall_s=round(t, 2),
                points=points, spine_points=len(m.spine.points),
                seconds_per_point=round(t / points, 3), cached_solve_s=round(solve_s, 3),
                rows=rows, solves=c.solves,
                # the walker's own per-point counts (SweepResult.profile), where it keeps them
                walker=[dict(sweep=name, **res.profile()) for name, res in
                        [("spine", m.spine)] + [(f"x={col.x:g}", col.sweep) for col in m.columns]
                        if hasattr(res, "profile")])


def markdown(d: dict) -> str:
    out = [f"Map of case B, E0 {d['x_range']}, K_v {d['y_range']}: {d['points']} orbits in "
           f"{d['wall_s']} s in one process ({d['seconds_per_point']} s per orbit; one "
           f"cached solve {d['cached_solve_s']} s).", "",
           "| what | count | per orbit | time (s) | time per orbit (s) | each (s) |",
           "|---|---:|---:|---:|---:|---:|"]
    for r in d["rows"]:
        each = "" if r["each_s"] is None else r["each_s"]
        sec = "" if r["what"].startswith("Newton iteration") else r["seconds"]
        pps = "" if r["what"].startswith("Newton iteration") else r["per_point_s"]
        out.append(f"| {r['what']} | {r['count']} | {r['per_point']} | {sec} | {pps} | "
                   f"{'' if r['what'].startswith('Newton iteration') else each} |")
    if d.get("walker"):
        keys = [k for k in d["walker"][0] if k != "sweep"]
        out += ["", "The walker's own counts per walked point (`SweepResult.profile()`):", "",
                "| sweep | " + " | ".join(keys) + " |", "|---|" + "---:|" * len(keys)]
        for w in d["walker"]:
            out.append(f"| {w['sweep']} | " + " | ".join(
                f"{w.get(k):.3g}" if isinstance(w.get(k), float) else str(w.get(k))
                for k in keys) + " |")
    if not d["solves"]:
        return "\n".join(out)
    out += ["", "Every orbit solve (Newton run) in the order it ran:", "",
            "| E0 (J) | K_v (m) | converged | Newton iterations | variational periods | "
            "plain periods | time (s) |", "|---:|---:|---|---:|---:|---:|---:|"]
    for r in d["solves"]:
        out.append(f"| {r['E0']:g} | {r['Kv']:g} | {'yes' if r['converged'] else 'no'} | "
                   f"{r['iterations']} | {r['variational_periods']} | {r['plain_periods']} | "
                   f"{r['seconds']} |")
    return "\n".join(out)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--full", action="store_true",
                    help="the map of issue 8: --x-range 500 1500 100 --y-range -2 2 0.1")
    ap.add_argument("--profile", action="store_true",
                    help="count Newton iterations, periods and failed solves per orbit")
    ap.add_argument("--x-range", nargs=3, type=float, metavar=("LO", "HI", "STEP"),
                    help="another E0 grid of case B")
    ap.add_argument("--y-range", nargs=3, type=float, metavar=("LO", "HI", "STEP"),
                    help="another K_v grid of case B")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--markdown", metavar="FILE",
                    help="with --profile: print the Markdown table of a saved --profile --json")
    args = ap.parse_args()
    if args.profile and args.markdown:
        print(markdown(json.loads(Path(args.markdown).read_text())))
        return 0
    grid = dict(FULL if args.full else SMALL)
    if args.x_range:
        grid["x"] = tuple(args.x_range)
    if args.y_range:
        grid["y"] = tuple(args.y_range)
    if args.profile:
        d = profile(grid)
        print(json.dumps(d, indent=2) if args.json else markdown(d))
        return 0
    d = bench(grid)
    if args.json:
        print(json.dumps(d, indent=2))
    else:
        for k, v in d.items():
            print(f"{k:>24s}: {v}")
    return 0 if d["same_result"] else 1


if __name__ == "__main__":
    sys.exit(main())
