#!/usr/bin/env python
"""Where the wheel of a case's orbit turns: its angle, rate and the hip torque per phase.

    python scripts/wheel_budget.py [--case A] [--set PATH=VALUE ...] [--reading NAME]

One period of the cached orbit (start policy of ``hopleg orbit``), sampled at 1 ms: the
wheel angle range within stance and within flight, thr' at touchdown and lift-off, the
angular impulse of the hip torque M_D per phase (their sum is J_r times the change of thr'
over the period, zero on the orbit), the total angular momentum about the CoM in flight
(constant: gravity acts at G) and the share of it the wheel carries, and the rotation of
the tiptoe-CoM line during the flight.
"""

from __future__ import annotations

import argparse
import math

import numpy as np
import pinocchio as pin

from hopleg_pin import load_params
from hopleg_pin.leg.body.coords import state_to_pin
from hopleg_pin.leg.hybrid.simulate import simulate
from hopleg_pin.config import parse_value, replace_path
from hopleg_pin.studies.start import start_orbit


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--case", default="A")
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--reading", metavar="NAME",
                    help="start Newton from this reading's touchdown state in "
                         "docs/readings.json (scripts/readings_table.py) instead of the start "
                         "policy of hopleg orbit")
    args = ap.parse_args()
    p = load_params()
    for item in args.set:
        k, v = item.split("=", 1)
        p = replace_path(p, k, parse_value(v))
    p = p.case(args.case)
    if args.reading:
        import json
        from pathlib import Path
        from hopleg_pin.studies.orbit import find_orbit
        entry = json.loads(Path("docs/readings.json").read_text())[args.reading]
        orbit = find_orbit(p, np.array(entry["cases"][args.case]["touchdown_state"]))
        if not orbit.converged:
            print(f"no orbit: Newton from the stored state: {orbit.status.value}")
            return 1
    else:
        st = start_orbit(p, args.case)
        if not st.converged:
            print(f"no orbit: {st.message}")
            return 1
        orbit = st.orbit
    sim = simulate(p, hops=1, x0=orbit.touchdown_state, sample_dt=1e-3)
    tr = sim.trajectory
    sysm = __import__("hopleg_pin.leg.hybrid.leg_system", fromlist=["x"]).LegHybridSystem(
        __import__("hopleg_pin.leg.body.leg", fromlist=["x"]).Leg(p))
    Jr = p.body.wheel.inertia
    X = np.hstack([tr.q, tr.v])
    st_mask, fl_mask = tr.phase == "stance", tr.phase == "flight"
    t = tr.t
    thr, thrd = tr.q[:, 5], tr.v[:, 5]
    LG, com = [], []
    for x in X:
        qp, vp = state_to_pin(x)
        hg = pin.computeCentroidalMomentum(sysm.model, sysm.data, qp, vp)
        LG.append(hg.angular[1])
        com.append(sysm.data.com[0][[0, 2]].copy())
    LG, com = np.array(LG), np.array(com)
    c = p.control
    pi_a = np.array([sysm.flight_signals(x)[2] for x in X[fl_mask]])
    x_delta = c.P_Pi * pi_a - c.Kv
    tilt = np.degrees(np.arctan2(com[:, 0] - tr.q[:, 0], com[:, 1] - tr.q[:, 1]))

    def rng(mask):
        return math.degrees(thr[mask].max() - thr[mask].min())

    i_lo = np.argmax(fl_mask)
    t_st = t[i_lo] - t[0]
    # only the hip torque M_D turns the wheel about its centre D: its angular impulse over
    # a phase is J_r times the change of thr' (thr' does not jump at the impact)
    imp_st = Jr * (thrd[i_lo] - thrd[0])
    imp_fl = Jr * (thrd[-1] - thrd[i_lo])
    print(f"case {args.case}: period {t[-1] - t[0]:.3f} s, stance {t[st_mask][-1] - t[0]:.3f} s")
    print(f"  wheel range: whole period {math.degrees(thr.max() - thr.min()):.1f} deg, "
          f"stance {rng(st_mask):.1f} deg, flight {rng(fl_mask):.1f} deg; mean angle "
          f"{0.5 * (thr.max() + thr.min()):+.2f} rad")
    print(f"  thr' at touchdown {thrd[0]:+.3f}, at lift-off {thrd[i_lo]:+.3f}, at the next "
          f"touchdown {thrd[-1]:+.3f} rad/s")
    print(f"  angular impulse of M_D: stance {imp_st:+.3f} N m s (mean {imp_st / t_st:+.1f} "
          f"N m = -P_r <thr> - D_r <thr'> with <thr> = {thr[st_mask].mean():+.2f} rad, "
          f"<thr'> = {thrd[st_mask].mean():+.2f} rad/s), flight {imp_fl:+.3f} N m s")
    print(f"  thr' in flight between {thrd[fl_mask].min():+.2f} and {thrd[fl_mask].max():+.2f}"
          f" rad/s")
    th3 = np.degrees(tr.q[:, 3] + tr.q[:, 4] - tr.q[:, 2])  # thigh direction (psi3 + pi)
    print(f"  thigh direction in flight: range {np.ptp(th3[fl_mask]):.1f} deg; the wheel "
          f"turns {rng(fl_mask) / max(np.ptp(th3[fl_mask]), 1e-9):.2f} deg per deg of thigh")
    lg = LG[fl_mask]
    print(f"  Pi_A in flight {pi_a.min():+.1f} ... {pi_a.max():+.1f} kg m^2/s: the foot-"
          f"placement offset x_Delta = P_Pi Pi_A - K_v (6) sweeps {x_delta.min():+.3f} ... "
          f"{x_delta.max():+.3f} m (at lift-off {x_delta[0]:+.3f}, at touchdown "
          f"{x_delta[-1]:+.3f})")
    print(f"  L_G in flight {lg.mean():+.3f} kg m^2/s (spread {np.ptp(lg):.1e}); wheel's "
          f"share J_r thr' from {Jr * thrd[i_lo]:+.3f} to {Jr * thrd[-1]:+.3f}")
    print(f"  tiptoe-CoM tilt: lift-off {tilt[i_lo]:+.1f} deg, touchdown {tilt[0]:+.1f} deg, "
          f"change in flight {tilt[fl_mask][-1] - tilt[i_lo]:+.1f} deg")
    # the rigid-swing estimate: in flight L_G is conserved and only the hip is actuated
    # ((3)-(4) are passive dampers), so turning the rest of the leg about G by dphi turns the
    # wheel by -(I_G - J_r) / J_r dphi (I_G: the locked inertia about G at lift-off)
    qp, vp = state_to_pin(X[i_lo])
    pin.ccrba(sysm.model, sysm.data, qp, vp)
    ratio = (sysm.data.Ig.inertia[1, 1] - Jr) / Jr
    swing = abs(tilt[fl_mask][-1] - tilt[i_lo])
    print(f"  rigid-swing estimate: (I_G - J_r) / J_r = {ratio:.2f} (I_G = "
          f"{sysm.data.Ig.inertia[1, 1]:.3f} kg m^2 at lift-off, J_r = {Jr:.3f}): the flight "
          f"change of the tiptoe-CoM line, {swing:.1f} deg, made by turning the leg as one "
          f"body turns the wheel by {ratio * swing:.1f} deg; a wheel range < 12 deg allows "
          f"{12 / ratio:.1f} deg, or needs J_r >= {ratio * Jr * swing / 12:.2f} kg m^2 (the rest unchanged)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
