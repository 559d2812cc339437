#!/usr/bin/env python
"""Exploration only (not a shipped reading): the energy-bookkeeping hypotheses of issue 13,
applied by monkeypatching the stance law of ``LegHybridSystem`` in this process.

    python scripts/explore_energy_readings.py [--cases B] [--hops 50] [--only NAME ...]
                                              [--hip] [--out FILE]

For each hypothesis and case: ``--hops`` hops simulated from the default touchdown state at
the case's parameters; the last hop's indicators and how far the last two touchdowns are
apart (settled or not). Simulation only: the one hypothesis
that moved the orbit toward the paper, E = 2T + U, is the shipped reading
``law_kinetic_energy = '2T'`` (value and Jacobian in the controller objects) and is scored
with orbits by ``scripts/readings_table.py``.

The hypotheses (the law (7)-(8) reads ``E_law`` instead of E; E itself, as reported, is
unchanged):

- ``E=2T+U``: E_law = 2 T + U (the kinetic energy without its 1/2);
- ``E0_above_standing``: E_law = E - U_s (E0 the energy above standing still);
- ``E_frozen_td+``/``E_frozen_td-``: E_law = E just after / before the touchdown impact,
  held for the whole stance (``E_frozen_td+`` is now the exact reading
  ``readings.law_energy_hold = touchdown``, a 13th state with its monodromy:
  leg/hybrid/held_energy.py; this hack stays for comparison);
- ``E_frozen_mid`` (the exact reading ``law_energy_hold = midstance`` differs: it holds
  the touchdown value before mid-stance): E_law = E until mid-stance (the CoM's lowest point, z_G' crossing from
  negative to positive), then held at that value for the rest of the stance. Located on the
  integrator's stage evaluations (the first evaluation in the stance with z_G' >= 0), not
  by an event: the freezing instant is off by at most one step (~0.1-0.5 ms of a ~170 ms
  stance);
- ``E_no_wheel_spin``: E_law = E - J_r thr'^2 / 2;
- ``stance_dampers``: the flight dampers (3)-(4) act in the ground phase too (added to
  (7)-(8)).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import time
from pathlib import Path

import numpy as np

from hopleg_pin import load_params
from hopleg_pin.leg.control.ground import GroundController
from hopleg_pin.leg.hybrid import leg_system as ls
from hopleg_pin.leg.hybrid.simulate import default_touchdown_state, simulate
from hopleg_pin.config import replace_path

_orig = dict(values=GroundController.values, holding_bound=GroundController.holding_bound,
             impact=ls.LegHybridSystem.impact)


def _prep(ctrl, leg):
    if not hasattr(ctrl, "_us"):
        ctrl._leg = leg
        ctrl._us = float(leg.potential_energy(leg.standing_configuration()))
        ctrl._jr = float(leg.params.body.wheel.inertia)


def _T(ctrl, x):
    q, v = x[:6], x[6:]
    return 0.5 * float(v @ ctrl._leg.mass_matrix(q) @ v)


def law_energy_fn(name):
    """E_law(controller, x) for a hypothesis, or None (the shipped law)."""
    if name == "E=2T+U":
        return lambda c, x: c.energy.value(x) + _T(c, x)
    if name == "E0_above_standing":
        return lambda c, x: c.energy.value(x) - c._us
    if name == "E_no_wheel_spin":
        return lambda c, x: c.energy.value(x) - 0.5 * c._jr * float(x[11]) ** 2
    if name in ("E_frozen_td+", "E_frozen_td-"):
        return lambda c, x: c._e_frozen
    if name == "E_frozen_mid":
        return _e_frozen_mid
    return None


def _e_frozen_mid(c, x):
    """E until the CoM's lowest point in the stance, then E there (held)."""
    if c._e_frozen is not None:
        return c._e_frozen
    E = c.energy.value(x)
    if c._leg.com_velocity(x[:6], x[6:])[1] >= 0.0:
        c._e_frozen = E
    return E


@contextlib.contextmanager
def hypothesis(name: str, fd_jacobians: bool = False):
    """Patch the ground controller (and the impact, for the frozen E) for the hypothesis
    ``name`` ('default': unchanged). Simulation only: the analytic Jacobians
    (torques_jacobian) are not patched (``fd_jacobians`` is not supported since the
    redesign; the hypothesis that became a reading, E = 2T + U, has its own)."""
    if fd_jacobians:
        raise NotImplementedError("orbits under a monkeypatch: use the shipped reading")
    law_E = law_energy_fn(name)
    dampers = name == "stance_dampers"

    def values(self, x, mode, qp=None, vp=None, E=None, xl=None):
        if law_E is not None:
            E = law_E(self, x)
        MB, MC, MD = _orig["values"](self, x, mode, qp, vp, E, xl)
        if dampers:
            MB -= self._DB * float(x[9])
            MC -= self._DC * float(x[10])
        return MB, MC, MD

    def holding_bound(self, x):
        if law_E is None:
            return _orig["holding_bound"](self, x)
        return self.PE * (law_E(self, x) - self.E0)

    def impact(self, x, contacts=None):
        out = _orig["impact"](self, x, contacts)
        g = self.ground_controller
        if name == "E_frozen_td+":
            g._e_frozen = self.energy(out)
        elif name == "E_frozen_td-":
            g._e_frozen = self.energy(x)
        elif name == "E_frozen_mid":
            g._e_frozen = None      # E follows the state until the next mid-stance
        return out

    orig_init = ls.LegHybridSystem.__init__

    def init(self, leg, *a, **k):
        orig_init(self, leg, *a, **k)
        g = self.ground_controller
        _prep(g, leg)
        g._DB, g._DC = float(leg.params.control.DB), float(leg.params.control.DC)
        g._e_frozen = None

    try:
        if name != "default":
            GroundController.values, GroundController.holding_bound = values, holding_bound
            ls.LegHybridSystem.impact, ls.LegHybridSystem.__init__ = impact, init
        yield
    finally:
        GroundController.values = _orig["values"]
        GroundController.holding_bound = _orig["holding_bound"]
        ls.LegHybridSystem.impact, ls.LegHybridSystem.__init__ = _orig["impact"], orig_init


HYPOTHESES = ("default", "E=2T+U", "E0_above_standing", "E_frozen_td+", "E_frozen_td-",
              "E_frozen_mid", "E_no_wheel_spin", "stance_dampers")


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
        from hopleg_pin.leg.body.leg import Leg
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


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cases", nargs="+", default=["B"], choices=["A", "B", "C"])
    ap.add_argument("--hops", type=int, default=50)
    ap.add_argument("--only", nargs="+", choices=HYPOTHESES)
    ap.add_argument("--hip", action="store_true", help="with stance_wheel_angle = hip")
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
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
