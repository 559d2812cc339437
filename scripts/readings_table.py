#!/usr/bin/env python
"""Cases A, B and C under each reading of the paper, one switch at a time from the default.

    python scripts/readings_table.py [--out docs/readings.json] [--routes simulate ppi]
                                     [--cases A B C] [--only NAME ...]

For every reading and case: the first orbit (``first_orbit`` with the given routes; by
default only the simulation route, since the P_Pi route takes minutes per case; a case the
routes miss is continued in K_v from the same reading's case B), its stability, the finite-difference check and the indicators. Results are written to the JSON
file after every orbit (``.part`` then renamed); a second run skips what is there, so an
interrupted run resumes. The Markdown table goes to stdout, progress to stderr.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from hopleg_pin import load_params
from hopleg_pin.params import replace_path
from hopleg_pin.studies.cache import load_cache, params_digest
from hopleg_pin.studies.homotopy import (KV_ROUTE, PPI_ROUTE, SIM_ROUTE, first_orbit,
                                         homotopy_orbit)
from hopleg_pin.studies.orbit import find_orbit

#: name -> the one switch it makes from the default readings
READINGS = {
    "default": {},
    "pi_a_wheel_spin = true": {"readings.pi_a_wheel_spin": True},
    "pi_a = relative": {"readings.pi_a": "relative"},
    "pi_a_sign = -1": {"readings.pi_a_sign": -1.0},
    "energy_includes_springs = false": {"readings.energy_includes_springs": False},
    "swap_spring_stiffness = true": {"readings.swap_spring_stiffness": True},
    "liftoff = any_zero": {"readings.liftoff": "any_zero"},
    "energy_law = extension_only": {"readings.energy_law": "extension_only"},
    "stance_wheel_angle = hip": {"readings.stance_wheel_angle": "hip"},
    # the two switches that each move case A toward the paper's t_F/t_per and z_B, together
    "extension_only + hip": {"readings.energy_law": "extension_only",
                             "readings.stance_wheel_angle": "hip"},
}
ROUTES = {"simulate": SIM_ROUTE, "ppi": PPI_ROUTE}


def params_for(reading: str, case: str):
    p = load_params().case(case)
    for path, value in READINGS[reading].items():
        p = replace_path(p, path, value)
    return p


def one(reading: str, case: str, routes, say, b_orbit=None) -> dict:
    p = params_for(reading, case)
    t0 = time.perf_counter()
    # a cached orbit for exactly these parameters (e.g. B_spin) is a valid start
    cached = [e for e in load_cache().values() if e["params_digest"] == params_digest(p)]
    if cached:
        res = find_orbit(p, np.array(cached[0]["touchdown_state"]), check_fd=True)
        how = "cached guess"
        status = res.status.value
    else:
        h = first_orbit(p, routes=routes, progress=say, from_nearest=False)
        how = "+".join(r.name for r in routes)
        if not h.converged and b_orbit is not None:
            # the same reading's case B orbit, continued in K_v to this case
            kv = homotopy_orbit(p, route=KV_ROUTE, guess=np.array(b_orbit), progress=say)
            if kv.converged:
                h, how = kv, "K_v from B"
            else:
                h = dataclasses.replace(h, message=f"{h.message}; K_v from B: {kv.describe()}")
        res = h.orbit
        status = h.describe() if not h.converged else res.status.value
        if h.converged:
            res = find_orbit(p, res.touchdown_state, check_fd=True)
        else:
            return dict(status=status, converged=False, message=h.message, how=how,
                        seconds=time.perf_counter() - t0)
    out = dict(status=status, converged=bool(res.converged), how=how,
               seconds=time.perf_counter() - t0)
    if res.converged:
        hop = res.hop
        out.update(stable=bool(res.stable), spectral_radius=res.spectral_radius,
                   leading=[[z.real, z.imag] for z in res.floquet.nontrivial[:2]],
                   fd_diff=res.fd_multiplier_max_abs_diff, v=hop.mean_velocity,
                   flight_fraction=hop.flight_fraction, period=hop.period,
                   theta_r_range_deg=math.degrees(hop.theta_r_max - hop.theta_r_min),
                   theta_r_mean=0.5 * (hop.theta_r_max + hop.theta_r_min),
                   min_ankle_height=hop.min_ankle_height, cmske_ratio=hop.cmske_ratio,
                   energy=hop.energy_before_impact,
                   touchdown_state=[float(x) for x in res.touchdown_state])
    return out


def table(results: dict, cases) -> str:
    head = ("| reading | case | converged | stable | spectral radius | v (m/s) | t_F/t_per "
            "| theta_r range | min z_B | T_c/T | E at touchdown | fd check |")
    lines = [head, "|" + "---|" * 12]
    for reading in READINGS:
        for case in cases:
            r = results.get(f"{reading}/{case}")
            if r is None:
                continue
            if not r["converged"]:
                msg = r.get("message", "").replace("|", "/")
                lines.append(f"| `{reading}` | {case} | no: {r['status']} ({msg[:160]}) "
                             "| | | | | | | | | |")
                continue
            lines.append(
                f"| `{reading}` | {case} | yes | {'**yes**' if r['stable'] else 'no'} "
                f"| {r['spectral_radius']:.3f} | {r['v']:+.2f} | {r['flight_fraction']:.3f} "
                f"| {r['theta_r_range_deg']:.1f} deg | {100 * r['min_ankle_height']:+.1f} cm "
                f"| {100 * r['cmske_ratio']:.2f} % | {r['energy']:.0f} J | {r['fd_diff']:.1e} |")
    return "\n".join(lines)


def _retry_from_b(results: dict, reading: str, case: str) -> bool:
    """A failed A or C not yet tried from its reading's converged B."""
    r, b = results[f"{reading}/{case}"], results.get(f"{reading}/B", {})
    return (case != "B" and not r["converged"] and bool(b.get("converged"))
            and "K_v from B" not in r.get("message", ""))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, default=Path("docs/readings.json"))
    ap.add_argument("--routes", nargs="+", default=["simulate"], choices=sorted(ROUTES))
    ap.add_argument("--cases", nargs="+", default=["A", "B", "C"], choices=["A", "B", "C"])
    ap.add_argument("--only", nargs="+", metavar="NAME", choices=sorted(READINGS),
                    help="only these readings (names as in the table)")
    args = ap.parse_args()
    results = json.loads(args.out.read_text()) if args.out.exists() else {}
    routes = [ROUTES[r] for r in args.routes]
    t0 = time.perf_counter()

    def say(msg):
        print(f"[{time.perf_counter() - t0:7.1f} s] {msg}", file=sys.stderr, flush=True)

    # B first: a case the routes miss is then continued in K_v from its reading's B
    order = sorted(args.cases, key=lambda c: c != "B")
    todo = [(r, c) for r in (args.only or READINGS) for c in order
            if f"{r}/{c}" not in results or _retry_from_b(results, r, c)]
    for k, (reading, case) in enumerate(todo, 1):
        say(f"({k}/{len(todo)}) {reading}, case {case}")
        b = results.get(f"{reading}/B", {})
        results[f"{reading}/{case}"] = one(reading, case, routes, lambda m: None,
                                           b.get("touchdown_state") if case != "B" else None)
        r = results[f"{reading}/{case}"]
        say(f"  -> {r['status']}" + (f", spectral radius {r['spectral_radius']:.3f}, "
                                     f"v {r['v']:+.2f}" if r["converged"] else ""))
        tmp = args.out.with_name(args.out.name + ".part")
        tmp.write_text(json.dumps(results, indent=1) + "\n")
        tmp.replace(args.out)
    print(table(results, args.cases))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
