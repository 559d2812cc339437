#!/usr/bin/env python
"""A/B timing of an older hopleg_pin against this one, in ONE process, interleaved.

On a shared machine wall times of separate runs are not comparable; here both versions run
alternately in the same process on process (CPU) time, and each entry prints the minima and
the median of the paired ratios new/old.

    git archive <commit> hopleg_pin | tar -x -C /tmp/old      # the version to compare with
    python scripts/bench_ab.py /tmp/old [--calls 200] [--repeats 20] [--orbit 3]

Vector fields and Jacobians at one state (flight, stance (1, -1), impact, lift-off guard),
and with ``--orbit N`` the orbit machinery of case A from the cache (one period, the
monodromy, the solve with multipliers), N paired repeats.
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from bench_jacobians import benchmark_states   # this directory is on sys.path when run


def _load_old(tree: Path):
    tmp = Path(tempfile.mkdtemp(prefix="hopleg_ab_"))
    shutil.copytree(tree / "hopleg_pin", tmp / "hopleg_old")   # all imports inside are relative
    sys.path.insert(0, str(tmp))
    import hopleg_old
    return hopleg_old


def _module(H, *names):
    """The first of ``names`` that the version H has (the leg moved under leg/)."""
    from importlib import import_module
    for name in names:
        try:
            return import_module(f"{H.__name__}.{name}")
        except ModuleNotFoundError:
            continue
    raise ModuleNotFoundError(f"{H.__name__}: none of {names}")


def _cases(H):
    LHS = _module(H, "leg.hybrid.leg_system", "hybrid.leg_system").LegHybridSystem
    leg = _module(H, "leg.body.leg", "body.leg").load_leg()   # not H.load_leg: the package's
    s = LHS(leg)                                             # exports name absolute paths
    x, xt = benchmark_states(leg)       # the states of bench_jacobians.py
    fm, sm = s.mode("flight"), s.mode(("stance", 1, -1))
    return {"flight rhs+jac": lambda: fm.rhs_and_jacobian(x), "flight rhs": lambda: fm.rhs(x),
            "stance rhs+jac": lambda: sm.rhs_and_jacobian(x), "stance rhs": lambda: sm.rhs(x),
            "impact": lambda: s.impact(xt), "impact jac": lambda: s.impact_jacobian(xt),
            "lift-off guard": lambda: sm.transitions[0].guard(x)}


def _orbit_cases(H):
    from importlib import import_module
    orbit = _module(H, "studies.orbit")
    cache = import_module("hopleg_pin.leg.cache").load_cache()
    x0 = np.array(cache["A"]["touchdown_state"])
    u = orbit.unknowns_of(x0)
    p = _module(H, "leg.params", "params").load_params().case("A")
    prob = orbit.OrbitProblem(p)
    prob.plain_residual(u)
    return {"one period": lambda: prob.plain_residual(u), "monodromy": lambda: prob.monodromy(u),
            "solve from cache": lambda: orbit.find_orbit(p, x0)}


def _pair(fo, fn, calls, repeats):
    def t(f):
        c = time.process_time()
        for _ in range(calls):
            f()
        return (time.process_time() - c) / calls
    fo(), fn()
    a, b = [], []
    for _ in range(repeats):
        a.append(t(fo))
        b.append(t(fn))
    return min(a), min(b), statistics.median(y / x for x, y in zip(a, b))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old", type=Path, help="a directory holding the older hopleg_pin/")
    ap.add_argument("--calls", type=int, default=200)
    ap.add_argument("--repeats", type=int, default=20)
    ap.add_argument("--orbit", type=int, default=0, help="paired repeats of the orbit cases")
    a = ap.parse_args(argv)
    import hopleg_pin
    old = _load_old(a.old)
    print(f"{'':18s} {'old':>10s} {'new':>10s}  new/old (median of paired ratios)")
    co, cn = _cases(old), _cases(hopleg_pin)
    for k in co:
        mo, mn, r = _pair(co[k], cn[k], a.calls, a.repeats)
        print(f"{k:18s} {mo * 1e6:8.1f}us {mn * 1e6:8.1f}us  {r:.3f}", flush=True)
    if a.orbit:
        oo, on = _orbit_cases(old), _orbit_cases(hopleg_pin)
        for k in oo:
            mo, mn, r = _pair(oo[k], on[k], 1, a.orbit)
            print(f"{k:18s} {mo:9.3f}s {mn:9.3f}s  {r:.3f}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
