#!/usr/bin/env python
"""Time the analytic Jacobians of hopleg_pin.leg.hybrid.jacobians against central finite
differences (2 x 12 evaluations of the same LegHybridSystem function), per call.

    python scripts/bench_jacobians.py [--repeats 15] [--number 300]

Each entry: median over ``repeats`` of the mean time of ``number`` calls; analytic and FD
repeats are interleaved so that machine load hits both alike. Also printed: the largest
relative difference between analytic and FD at the benchmark state.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from hopleg_pin import load_leg
from hopleg_pin.leg.hybrid import jacobians as jm
from hopleg_pin.hybrid.engine import central_differences
from hopleg_pin.leg.hybrid.leg_system import LegHybridSystem


def fd(f, x, h=1e-5):
    """Central differences with the engine's helper (the fallback the analytic Jacobians
    replace)."""
    return central_differences(f, x, h * np.maximum(np.abs(x), 1.0))


def benchmark_states(leg):
    """(x, xt): a state near standing with random rates (seed 0), and the same state with
    the tiptoe on the ground falling at 2 m/s (for the impact)."""
    rng = np.random.default_rng(0)
    q = leg.standing_configuration() + 0.1 * rng.normal(size=6)
    q[1] = 0.2
    x = np.concatenate([q, rng.normal(size=6)])
    xt = x.copy()
    xt[1], xt[7] = 0.0, -2.0
    return x, xt


def per_call(fn, number):
    t = time.perf_counter()
    for _ in range(number):
        fn()
    return (time.perf_counter() - t) / number


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--number", type=int, default=300)
    a = ap.parse_args(argv)

    leg = load_leg()
    s = LegHybridSystem(leg)
    x, xt = benchmark_states(leg)
    s12, s23 = 1, -1
    W = jm.jacobians_for(s)

    def fz(y):
        return s.stance_accel(y, s12, s23)[1][1]

    cases = [
        ("flight_jacobian", lambda: jm.flight_jacobian(s, x), lambda: fd(s.flight_rhs, x)),
        ("flight_rhs_jacobian (f, J)", lambda: jm.flight_rhs_jacobian(s, x),
         lambda: (s.flight_rhs(x), fd(s.flight_rhs, x))),
        ("stance_jacobian", lambda: jm.stance_jacobian(s, x, s12, s23),
         lambda: fd(lambda y: s.stance_rhs(y, s12, s23), x)),
        ("stance_rhs_jacobian (f, J)", lambda: jm.stance_rhs_jacobian(s, x, s12, s23),
         lambda: (s.stance_rhs(x, s12, s23), fd(lambda y: s.stance_rhs(y, s12, s23), x))),
        ("liftoff_gradient", lambda: jm.liftoff_gradient(s, x, s12, s23), lambda: fd(fz, x)),
        ("impact_jacobian", lambda: jm.impact_jacobian(s, xt), lambda: fd(s.impact, xt)),
    ]
    refs = [
        ("flight_rhs", lambda: s.flight_rhs(x)),
        ("stance_rhs", lambda: s.stance_rhs(x, s12, s23)),
        ("impact", lambda: s.impact(xt)),
        ("LegJacobians.flight_rhs_jacobian (no lookup)", lambda: W.flight_rhs_jacobian(x)),
    ]
    errs = {
        "flight_jacobian": (jm.flight_jacobian(s, x), fd(s.flight_rhs, x)),
        "stance_jacobian": (jm.stance_jacobian(s, x, s12, s23),
                            fd(lambda y: s.stance_rhs(y, s12, s23), x)),
        "liftoff_gradient": (jm.liftoff_gradient(s, x, s12, s23), fd(fz, x)[0]),
        "impact_jacobian": (jm.impact_jacobian(s, xt), fd(s.impact, xt)),
    }
    for _, f1, f2 in cases:  # warm-up
        f1()
        f2()

    n_fd = max(1, a.number // 10)
    t_an = {k: [] for k, *_ in cases}
    t_fd = {k: [] for k, *_ in cases}
    for _ in range(a.repeats):
        for name, f_an, f_fd in cases:
            t_an[name].append(per_call(f_an, a.number))
            t_fd[name].append(per_call(f_fd, n_fd))
    t_ref = {k: np.median([per_call(f, a.number) for _ in range(a.repeats)]) for k, f in refs}

    print(f"per call, median of {a.repeats} repeats "
          f"({a.number} analytic / {n_fd} FD calls each)")
    print(f"{'':30s} {'analytic':>11s} {'FD (24 evals)':>14s} {'speed-up':>9s} "
          f"{'rel. diff':>10s}")
    for name, *_ in cases:
        an, f = np.median(t_an[name]), np.median(t_fd[name])
        e = errs.get(name)
        d = "" if e is None else \
            f"{np.abs(e[0] - e[1]).max() / max(1.0, np.abs(e[1]).max()):10.1e}"
        print(f"{name:30s} {an * 1e6:8.1f} us {f * 1e6:11.1f} us {f / an:8.1f}x {d}")
    print("reference evaluations:")
    for name, t in t_ref.items():
        print(f"  {name:44s} {t * 1e6:8.1f} us")


if __name__ == "__main__":
    main()
