#!/usr/bin/env python
"""Exploration only (not a shipped reading): the energy-bookkeeping hypotheses of issue 13,
applied by monkeypatching the stance law of ``LegHybridSystem`` in this process.

    python scripts/explore_energy_readings.py [--cases B] [--hops 50] [--only NAME ...]
                                              [--orbits] [--out FILE]

For each hypothesis and case: ``--hops`` hops simulated from the default touchdown state at
the case's parameters; the last hop's indicators and how far the last two touchdowns are
apart (settled or not). With ``--orbits`` the last touchdown is polished by Newton into the
hypothesis's orbit, with the stance Jacobians and the lift-off gradient taken by central
differences of the patched vector field (the analytic ones in hybrid/jacobians.py know only
the shipped laws), and scored by ``paper_check`` (A, B, C only: no E0 points). The frozen-E
hypotheses make the stance field depend on the touchdown state; their multipliers would miss
that dependence, so they are simulated only.

The hypotheses (the law (7)-(8) reads ``E_law`` instead of E; E itself, as reported, is
unchanged):

- ``E=2T+U``: E_law = 2 T + U (the kinetic energy without its 1/2);
- ``E0_above_standing``: E_law = E - U_s (E0 the energy above standing still);
- ``E_frozen_td+``/``E_frozen_td-``: E_law = E just after / before the touchdown impact,
  held for the whole stance;
- ``E_no_wheel_spin``: E_law = E - J_r thr'^2 / 2;
- ``stance_dampers``: the flight dampers (3)-(4) act in the ground phase too (added to
  (7)-(8)).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from hopleg_pin import load_params
from hopleg_pin.hybrid import leg_system as ls
from hopleg_pin.hybrid.control import ground_torque_values
from hopleg_pin.hybrid.engine import central_differences
from hopleg_pin.hybrid.simulate import default_touchdown_state, simulate
from hopleg_pin.params import replace_path

_orig = dict(stance_tau=ls.LegHybridSystem._stance_tau,
             friction_bound=ls.LegHybridSystem.friction_bound,
             impact=ls.LegHybridSystem.impact,
             stance_rhs_jacobian=ls.stance_rhs_jacobian,
             liftoff_gradient=ls.liftoff_gradient)


def _parts(self, q, v):
    """(E, T, U_total) at paper-coordinate q, v (lists)."""
    qa, va = np.asarray(q, float), np.asarray(v, float)
    x = np.concatenate([qa, va])
    _, _, qp, vp = self._pin_state(x)
    E = self._energy(q, v, qp, vp)
    T = 0.5 * float(va @ self.leg.mass_matrix(qa) @ va)
    return E, T, E - T


def law_energy_fn(name):
    """E_law(self, q, v) for a hypothesis, or None (the shipped law)."""
    if name == "E=2T+U":
        return lambda s, q, v: sum(_parts(s, q, v)[:2])
    if name == "E0_above_standing":
        return lambda s, q, v: _parts(s, q, v)[0] - s._us
    if name == "E_no_wheel_spin":
        return lambda s, q, v: _parts(s, q, v)[0] - 0.5 * s._jr * v[5] ** 2
    if name in ("E_frozen_td+", "E_frozen_td-"):
        return lambda s, q, v: s._e_frozen
    return None


@contextlib.contextmanager
def hypothesis(name: str, fd_jacobians: bool = False):
    """Patch LegHybridSystem for the hypothesis ``name`` ('default': unchanged)."""
    cls = ls.LegHybridSystem
    law_E = law_energy_fn(name)
    dampers = name == "stance_dampers"

    def stance_tau(self, q, v, E, s12, s23):
        if law_E is not None:
            self._prep()
            E = law_E(self, q, v)
        leg = self.leg
        MB, MC, MD = ground_torque_values(self.gains, q, v, E, s12, s23, self.hip_rest)
        if dampers:
            MB -= self.gains.DB * v[3]
            MC -= self.gains.DC * v[4]
        return np.array([0.0, 0.0, 0.0, MB - leg.kB * (q[3] - leg.alpha12),
                         MC - leg.kC * (q[4] - leg.alpha23), MD])

    def friction_bound(self, x):
        if law_E is None:
            return _orig["friction_bound"](self, x)
        self._prep()
        return self.gains.PE * (law_E(self, list(x[:6]), list(x[6:])) - self.gains.E0)

    def impact(self, x):
        out = _orig["impact"](self, x)
        if name == "E_frozen_td+":
            self._e_frozen = self.energy(out)
        elif name == "E_frozen_td-":
            self._e_frozen = self.energy(x)
        return out

    def prep(self):
        if not hasattr(self, "_us"):
            q = self.leg.standing_configuration()
            self._us = float(self.leg.potential_energy(q))
            self._jr = float(self.leg.params.body.wheel.inertia)

    def fd_stance_jac(self, x, s12, s23):
        return self.stance_rhs(x, s12, s23), central_differences(
            lambda y: self.stance_rhs(y, s12, s23), x)

    def fd_liftoff_grad(self, x, s12, s23):
        return central_differences(lambda y: np.array([self.stance_accel(y, s12, s23)[1][1]]),
                                   x)[0]

    patched = name != "default"
    try:
        if patched:
            cls._stance_tau, cls.friction_bound, cls.impact = stance_tau, friction_bound, impact
            cls._prep = prep
            if fd_jacobians:
                ls.stance_rhs_jacobian = fd_stance_jac
                ls.liftoff_gradient = fd_liftoff_grad
        yield
    finally:
        cls._stance_tau, cls.friction_bound, cls.impact = (
            _orig["stance_tau"], _orig["friction_bound"], _orig["impact"])
        ls.stance_rhs_jacobian = _orig["stance_rhs_jacobian"]
        ls.liftoff_gradient = _orig["liftoff_gradient"]


HYPOTHESES = ("default", "E=2T+U", "E0_above_standing", "E_frozen_td+", "E_frozen_td-",
              "E_no_wheel_spin", "stance_dampers")
FROZEN = ("E_frozen_td+", "E_frozen_td-")


def params_for(case: str, extra: dict):
    p = load_params().case(case)
    for k, v in extra.items():
        p = replace_path(p, k, v)
    return p


def settle(hops) -> float:
    """Largest change of the touchdown unknowns over the last two hops (th1 mod 2 pi)."""
    a, b = np.array(hops[-2].touchdown_state), np.array(hops[-1].touchdown_state)
    d = b - a
    d[0] = 0.0
    d[2] = math.remainder(d[2], 2 * math.pi)
    return float(np.max(np.abs(d)))


def sim_row(name: str, case: str, n: int, extra: dict) -> dict:
    p = params_for(case, extra)
    t0 = time.perf_counter()
    with hypothesis(name):
        from hopleg_pin.body.leg import Leg
        leg = Leg(p)
        res = simulate(leg, hops=n, x0=default_touchdown_state(leg), sample_dt=2e-3)
    row = dict(hypothesis=name, case=case, extra=extra, hops=len(res.hops),
               status=res.status.value, seconds=time.perf_counter() - t0)
    if len(res.hops) >= 2:
        h = res.hops[-1]
        row.update(settle=settle(res.hops), v=h.mean_velocity, flight_fraction=h.flight_fraction,
                   apex=h.apex_height, min_zB=h.min_ankle_height,
                   wheel_range_deg=math.degrees(h.theta_r_max - h.theta_r_min),
                   cmske_ratio=h.cmske_ratio, energy=h.energy_before_impact,
                   stance_time=h.stance_time, touchdown_state=list(h.touchdown_state))
    return row


def orbit_score(name: str, extra: dict, guesses: dict) -> dict:
    """paper_check (A, B, C only) under the hypothesis, Newton from the simulated states."""
    from hopleg_pin.studies.orbit import find_orbit
    from hopleg_pin.studies.paper_check import paper_check

    def finder(p, case, b_orbit):
        g = guesses.get(case)
        if g is None:
            return None, "no simulated guess"
        g = np.array(g, float)
        g[0] = 0.0
        res = find_orbit(p, g)
        return (res, "simulation + Newton (FD Jacobians)") if res.converged else \
            (None, f"Newton: {res.status}")

    p = load_params()
    for k, v in extra.items():
        p = replace_path(p, k, v)
    with hypothesis(name, fd_jacobians=True):
        sc = paper_check(p, finder=finder, points=False)
    return dict(passed=list(sc.passed_ids()), passed_count=sc.passed_count, total=sc.total,
                claims={c.id: dict(ours=c.ours, passed=c.passed) for c in sc.claims},
                cases={k: (None if c.orbit is None else dict(
                    radius=c.orbit.spectral_radius, stable=c.orbit.stable))
                    for k, c in sc.evidence.cases.items()})


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cases", nargs="+", default=["B"], choices=["A", "B", "C"])
    ap.add_argument("--hops", type=int, default=50)
    ap.add_argument("--only", nargs="+", choices=HYPOTHESES)
    ap.add_argument("--hip", action="store_true", help="with stance_wheel_angle = hip")
    ap.add_argument("--orbits", action="store_true", help="also Newton + paper_check")
    ap.add_argument("--out", type=Path, default=Path("docs/energy_hypotheses.json"))
    args = ap.parse_args()
    extra = {"readings.stance_wheel_angle": "hip"} if args.hip else {}
    results = json.loads(args.out.read_text()) if args.out.exists() else {}
    tag = " + hip" if args.hip else ""
    for name in args.only or HYPOTHESES:
        for case in args.cases:
            key = f"{name}{tag}/{case}"
            if key not in results:
                results[key] = sim_row(name, case, args.hops, extra)
                args.out.write_text(json.dumps(results, indent=1) + "\n")
            r = results[key]
            print(f"{key:28s} hops {r['hops']:3d} " + (
                f"settle {r['settle']:.1e} v {r['v']:+.2f} t_F/t {r['flight_fraction']:.3f} "
                f"apex {r['apex']:.3f} zB {100 * r['min_zB']:+.1f} cm wheel "
                f"{r['wheel_range_deg']:.1f} deg Tc/T {100 * r['cmske_ratio']:.2f} % "
                f"E {r['energy']:.0f} J" if "settle" in r else r["status"]), flush=True)
        if args.orbits and name not in FROZEN:
            key = f"{name}{tag}/score"
            if key not in results:
                guesses = {c: results.get(f"{name}{tag}/{c}", {}).get("touchdown_state")
                           for c in "ABC"}
                results[key] = orbit_score(name, extra, guesses)
                args.out.write_text(json.dumps(results, indent=1) + "\n")
            s = results[key]
            print(f"{key:28s} passed {s['passed_count']}/{s['total']}: {s['passed']}",
                  flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
