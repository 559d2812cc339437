#!/usr/bin/env python
"""Benchmark of the orbit machinery, measured side by side in one run (not a test).

Wall time, median of --repeat runs, of: one period simulation; the monodromy by variational
equations + saltation; the section-map Jacobian by central finite differences (with the
agreement of the two sets of multipliers); the orbit solve from its cached guess with Floquet
multipliers; and (--homotopy) the first orbit from scratch without the cache, once
(``first_orbit``: for A, B, C under the default reading 60 simulated hops and Newton).

    python scripts/bench_orbit.py [--case A] [--repeat 5] [--homotopy]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from hopleg_pin import load_params
from hopleg_pin.analysis import match_multipliers
from hopleg_pin.leg.cache import load_cache
from hopleg_pin.config import replace_path
from hopleg_pin.studies.homotopy import HOLD_START, first_orbit, params_at
from hopleg_pin.studies.orbit import OrbitProblem, find_orbit, unknowns_of


def _median(fn, repeat):
    times, out = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times), out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--case", default=None,
                    help="cache entry to use (default: A if cached, else B_held)")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--homotopy", action="store_true", help="also time the homotopy once")
    args = ap.parse_args()
    cache = load_cache()
    case = args.case or ("A" if "A" in cache else "B_held")
    if case not in cache:
        raise SystemExit(f"bench_orbit: no cache entry {case!r}; have {sorted(cache)}")
    base = load_params()
    if case == "B_held":
        p = replace_path(params_at(base.case("B"), 0, 0.0, HOLD_START),
                         "readings.pi_a_wheel_spin", True)
    elif case.endswith("_spin"):
        p = replace_path(base.case(case[0]), "readings.pi_a_wheel_spin", True)
    elif case in ("A", "B", "C"):
        p = base.case(case)
    else:
        raise SystemExit(f"bench_orbit: --case {case!r}: allowed A, B, C, B_held, B_spin, C_spin")
    x0 = np.array(cache[case]["touchdown_state"])
    u = unknowns_of(x0)
    prob = OrbitProblem(p)
    prob.plain_residual(u)  # warm-up (mode objects, Jacobian workspace)

    t_period, _ = _median(lambda: prob.plain_residual(u), args.repeat)
    t_var, (M, DP, run) = _median(lambda: prob.monodromy(u), args.repeat)
    t_fd, DPfd = _median(lambda: prob.fd_section_jacobian(u), max(1, args.repeat // 2))
    mu_var = np.linalg.eigvals(DP)
    mu_fd = np.linalg.eigvals(DPfd)
    diff = match_multipliers(mu_var, mu_fd)
    t_solve, res = _median(lambda: find_orbit(p, x0), args.repeat)
    steps = sum(len(a.t) for a in run.arcs)
    print(f"case {case}: {len(run.events)} events per period, {steps} integrator steps "
          f"(rtol = atol = {p.limits.rtol:g})")
    print(f"{'one period simulation':42s} {t_period:8.3f} s")
    print(f"{'monodromy, variational + saltation':42s} {t_var:8.3f} s")
    print(f"{'section Jacobian, central finite diff.':42s} {t_fd:8.3f} s   "
          f"(ratio fd/var = {t_fd / t_var:.1f})")
    print(f"{'  max |mu_var - mu_fd|':42s} {diff:8.1e}")
    print(f"{'orbit solve from cache + multipliers':42s} {t_solve:8.3f} s   "
          f"({res.status.value}, {res.iterations} iterations, radius "
          f"{res.spectral_radius if res.spectral_radius is not None else float('nan'):.4f})")
    if args.homotopy:
        t = time.perf_counter()
        h = first_orbit(p)
        print(f"{'first orbit from scratch (first_orbit)':42s} {time.perf_counter() - t:8.1f} s"
              f"   ({h.status.value})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
