#!/usr/bin/env python
"""Where a period's time goes: one variational and one plain period of case B, the
right-hand sides with their Jacobians per call, and the Pinocchio C++ calls inside them.

    python scripts/bench_rhs.py [--case B] [--number 2000] [--periods 3] [--json]

Per-call times are the median over 7 repeats of the mean of ``number`` calls at the orbit's
touchdown state (flight) and just after its impact (stance). "Pinocchio" is the sum of the
library calls one evaluation makes, each timed alone from Python (so the binding's own
overhead of about a microsecond per call is included): the rest of an evaluation is the
Python layer (control laws, springs, the chain rule, array copies). The period times are
medians over ``periods`` runs; with the counts of right-hand side calls per period they give
the floor a period would have if every evaluation cost only its Pinocchio calls.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np
import pinocchio as pin
from bench_jacobians import per_call as mean_per_call   # this directory is on sys.path

from hopleg_pin import load_params
from hopleg_pin.leg.body.coords import state_to_pin
from hopleg_pin.leg.cache import load_cache
from hopleg_pin.leg.control import FLIGHT
from hopleg_pin.studies.orbit import OrbitProblem, unknowns_of


def per_call(fn, number: int) -> float:
    """Median over 7 repeats of the mean time of ``number`` calls."""
    return statistics.median(mean_per_call(fn, number) for _ in range(7))


def period_counts(prob: OrbitProblem, u, variational: bool) -> dict:
    """Right-hand side calls per kind of mode in one period: the system's mode objects
    (cached, the integrator calls their attributes directly) get counting wrappers."""
    s = prob.system
    calls = {"flight": 0, "stance": 0}
    saved = []
    prob.plain_residual(u)              # every mode of the period made and cached
    for key, m in list(s._modes.items()):
        kind = "flight" if key == FLIGHT else "stance"
        for attr in ("rhs", "rhs_and_jacobian"):
            f = getattr(m, attr)
            if f is None:
                continue

            def wrapped(x, f=f, kind=kind):
                calls[kind] += 1
                return f(x)
            saved.append((m, attr, f))
            setattr(m, attr, wrapped)
    try:
        prob.monodromy(u) if variational else prob.plain_residual(u)
    finally:
        for m, attr, f in saved:
            setattr(m, attr, f)
    return calls


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default="B")
    ap.add_argument("--number", type=int, default=2000)
    ap.add_argument("--periods", type=int, default=3)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)

    p = load_params().case(a.case)
    x0 = np.array(load_cache()[a.case]["touchdown_state"])
    prob = OrbitProblem(p)
    s = prob.system
    u = unknowns_of(x0)
    model, data = s.model, s.data
    xs = s.impact(x0)
    key = s.stance_after_impact(x0)
    stance = s.mode(key)
    flight = s.mode(FLIGHT)
    qp, vp = state_to_pin(x0)
    tau = np.asarray(s.flight_tau(x0), dtype=float)
    qs, vs = state_to_pin(xs)
    n = a.number

    ours = {
        "flight rhs": per_call(lambda: flight.rhs(x0), n),
        "flight rhs + Jacobian": per_call(lambda: flight.rhs_and_jacobian(x0), n),
        "stance rhs": per_call(lambda: stance.rhs(xs), n),
        "stance rhs + Jacobian": per_call(lambda: stance.rhs_and_jacobian(xs), n),
    }
    cs = s.contact_set_of(key)
    zero6 = np.zeros(6)
    lib = {
        "aba": per_call(lambda: pin.aba(model, data, qp, vp, tau), n),
        "computeABADerivatives": per_call(
            lambda: pin.computeABADerivatives(model, data, qp, vp, tau), n),
        "computeCentroidalMomentum": per_call(
            lambda: pin.computeCentroidalMomentum(model, data, qp, vp), n),
        "computeCentroidalDynamicsDerivatives": per_call(
            lambda: pin.computeCentroidalDynamicsDerivatives(model, data, qp, vp, zero6), n),
        "stance accel (constraintDynamics)": per_call(lambda: cs.accel(qs, vs, tau), n),
        "computeConstraintDynamicsDerivatives": per_call(cs.derivatives, n),
    }
    pin_cost = {
        "flight rhs": lib["aba"] + lib["computeCentroidalMomentum"],
        "flight rhs + Jacobian": lib["computeABADerivatives"]
        + lib["computeCentroidalDynamicsDerivatives"],
        "stance rhs": lib["stance accel (constraintDynamics)"],
        "stance rhs + Jacobian": lib["stance accel (constraintDynamics)"]
        + lib["computeConstraintDynamicsDerivatives"],
    }

    def period(variational):
        out = []
        for _ in range(a.periods):
            t = time.perf_counter()
            prob.monodromy(u) if variational else prob.plain_residual(u)
            out.append(time.perf_counter() - t)
        return statistics.median(out)

    t_var, t_plain = period(True), period(False)
    calls_var, calls_plain = period_counts(prob, u, True), period_counts(prob, u, False)
    floor_var = (calls_var["flight"] * pin_cost["flight rhs + Jacobian"]
                 + calls_var["stance"] * pin_cost["stance rhs + Jacobian"])
    floor_plain = (calls_plain["flight"] * pin_cost["flight rhs"]
                   + calls_plain["stance"] * pin_cost["stance rhs"])
    rhs_var = (calls_var["flight"] * ours["flight rhs + Jacobian"]
               + calls_var["stance"] * ours["stance rhs + Jacobian"])
    rhs_plain = (calls_plain["flight"] * ours["flight rhs"]
                 + calls_plain["stance"] * ours["stance rhs"])
    us = lambda v: round(v * 1e6, 2)  # noqa: E731
    res = dict(
        case=a.case,
        per_call_us={k: us(v) for k, v in ours.items()},
        pinocchio_per_call_us={k: us(v) for k, v in pin_cost.items()},
        python_over_pinocchio={k: round(ours[k] / pin_cost[k], 2) for k in ours},
        library_calls_us={k: us(v) for k, v in lib.items()},
        variational_period_s=round(t_var, 4), plain_period_s=round(t_plain, 4),
        rhs_calls_variational=calls_var, rhs_calls_plain=calls_plain,
        variational_rhs_share=round(rhs_var / t_var, 3),
        plain_rhs_share=round(rhs_plain / t_plain, 3),
        variational_period_pinocchio_floor_s=round(floor_var, 4),
        plain_period_pinocchio_floor_s=round(floor_plain, 4),
    )
    if a.json:
        print(json.dumps(res, indent=2))
        return 0
    print(f"case {a.case}: one variational period {t_var:.3f} s, one plain period "
          f"{t_plain:.3f} s")
    print(f"rhs calls per period: variational {calls_var}, plain {calls_plain}")
    print("| evaluation | ours (us) | its Pinocchio calls (us) | ratio |")
    print("|---|---:|---:|---:|")
    for k in ours:
        print(f"| {k} | {us(ours[k])} | {us(pin_cost[k])} | {ours[k] / pin_cost[k]:.2f} |")
    print("| library call | us |")
    print("|---|---:|")
    for k, v in lib.items():
        print(f"| {k} | {us(v)} |")
    print(f"right-hand sides' share of the period: variational {rhs_var / t_var:.0%}, plain "
          f"{rhs_plain / t_plain:.0%}; the period at Pinocchio's cost alone: variational "
          f"{floor_var:.3f} s, plain {floor_plain:.3f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
