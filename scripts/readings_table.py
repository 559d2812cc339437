#!/usr/bin/env python
"""The paper-agreement score (``hopleg paper-check``) under each reading of the paper, one
switch at a time from the default.

    python scripts/readings_table.py [--out docs/readings.json] [--routes simulate ppi]
                                     [--only NAME ...] [--no-points]

For every reading: ``paper_check`` with the reading's switches (cases A, B and C, B's E0
branch and the K_v sweep at E0 = 500 J). A case is started from its touchdown state stored
in the JSON file by an earlier run (or in the orbit cache for exactly these parameters),
else found by the given routes (default: only the simulation route, since the P_Pi route
takes minutes per case), else continued in K_v from the same reading's B. Results are
written to the JSON file after every reading (``.part`` then renamed); a second run skips
the readings already scored, so an interrupted run resumes. The Markdown tables go to
stdout, progress to stderr.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from hopleg_pin import load_params
from hopleg_pin.config import replace_path
from hopleg_pin.leg.cache import load_cache, params_digest
from hopleg_pin.studies.homotopy import (KV_ROUTE, PPI_ROUTE, SIM_ROUTE, first_orbit,
                                         homotopy_orbit)
from hopleg_pin.studies.orbit import find_orbit
from hopleg_pin.studies.paper_check import CLAIMS, paper_check

#: name -> the switches it makes from the default readings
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
    # issue 13: the energy bookkeeping (E0 above standing and E without the wheel's spin
    # were simulated only: scripts/explore_energy_readings.py)
    "law_kinetic_energy = 2T": {"readings.law_kinetic_energy": "2T"},
    "2T + hip": {"readings.law_kinetic_energy": "2T", "readings.stance_wheel_angle": "hip"},
    # the flight dampers (3)-(4) also in the ground phase ("active spring-damper system")
    "stance_dampers = true": {"readings.stance_dampers": True},
    # the law's E held in stance (measured right after the impact, or at the CoM's lowest
    # point), a 13th state (leg/hybrid/held_energy.py); alone and with the best two switches
    "law_energy_hold = touchdown": {"readings.law_energy_hold": "touchdown"},
    "law_energy_hold = midstance": {"readings.law_energy_hold": "midstance"},
    "touchdown + hip": {"readings.law_energy_hold": "touchdown",
                        "readings.stance_wheel_angle": "hip"},
    "midstance + hip": {"readings.law_energy_hold": "midstance",
                        "readings.stance_wheel_angle": "hip"},
    "touchdown + 2T": {"readings.law_energy_hold": "touchdown",
                       "readings.law_kinetic_energy": "2T"},
    "midstance + 2T": {"readings.law_energy_hold": "midstance",
                       "readings.law_kinetic_energy": "2T"},
}
ROUTES = {"simulate": SIM_ROUTE, "ppi": PPI_ROUTE}


def params_for(reading: str):
    p = load_params()
    for path, value in READINGS[reading].items():
        p = replace_path(p, path, value)
    return p


def stored_guess(results: dict, reading: str, case: str):
    """A touchdown state of this reading and case from an earlier run (this format or the
    one before the score: ``"reading/case"`` entries)."""
    r = results.get(reading, {}).get("cases", {}).get(case, {})
    old = results.get(f"{reading}/{case}", {})
    g = r.get("touchdown_state") or old.get("touchdown_state")
    return None if g is None else np.array(g)


def make_finder(results: dict, reading: str, routes, say):
    def finder(p, case, b_orbit):
        cached = [e for e in load_cache().values() if e["params_digest"] == params_digest(p)]
        g = stored_guess(results, reading, case)
        if g is None and cached:
            g = np.array(cached[0]["touchdown_state"])
        if g is not None:
            res = find_orbit(p, g)
            if res.converged:
                return res, "stored guess"
            say(f"  {case}: Newton from the stored guess: {res.status.value}")
        h = first_orbit(p, routes=routes)
        if h.converged and h.orbit is not None and h.orbit.converged:
            return find_orbit(p, h.orbit.touchdown_state), "+".join(r.name for r in routes)
        why = h.describe() + (f" ({h.message[:120]})" if h.message else "")
        if b_orbit is not None:
            kv = homotopy_orbit(p, route=KV_ROUTE, guess=b_orbit.touchdown_state)
            if kv.converged and kv.orbit is not None and kv.orbit.converged:
                return find_orbit(p, kv.orbit.touchdown_state), "K_v from B"
            why += f"; K_v from B: {kv.describe()}"
        return None, f"not found: {why}"
    return finder


def case_row(c) -> dict:
    o = c.orbit
    if o is None:
        return dict(converged=False, route=c.route)
    h = o.hop
    return dict(converged=True, route=c.route, stable=bool(o.stable),
                spectral_radius=o.spectral_radius, v=h.mean_velocity,
                flight_fraction=h.flight_fraction, period=h.period,
                theta_r_range_deg=math.degrees(h.theta_r_max - h.theta_r_min),
                theta_r_mean=0.5 * (h.theta_r_max + h.theta_r_min),
                min_ankle_height=h.min_ankle_height, cmske_ratio=h.cmske_ratio,
                energy=h.energy_before_impact,
                touchdown_state=[float(x) for x in o.touchdown_state])


def one(results: dict, reading: str, routes, points: bool, say) -> dict:
    t0 = time.perf_counter()
    sc = paper_check(params_for(reading), finder=make_finder(results, reading, routes, say),
                     points=points, progress=lambda m: say("  " + m))
    return dict(passed_count=sc.passed_count, total=sc.total,
                claims=[c.as_dict() for c in sc.claims],
                cases={k: case_row(c) for k, c in sc.evidence.cases.items()},
                points=points, seconds=time.perf_counter() - t0)


def detail_table(entry: dict, name: str) -> str:
    """One reading's claims as ``hopleg paper-check`` prints them."""
    lines = [f"Reading `{name}` ({entry['passed_count']} of {entry['total']} claims pass):", "",
             "| id | claim | paper | ours | rule | pass |", "|---|---|---|---|---|---|"]
    for c in entry["claims"]:
        mark = "**pass**" if c["passed"] else ("n/a" if c["status"] == "not measured"
                                               else "fail")
        cells = [c["claim"] + f" ({c['source']})", c["paper"], c["ours"], c["rule"]]
        cells = [x.replace("|", "\\|") for x in cells]   # a Markdown cell cannot hold "|"
        lines.append(f"| `{c['id']}` | " + " | ".join(cells) + f" | {mark} |")
    return "\n".join(lines)


def score_table(results: dict) -> str:
    """Claims (rows) against readings (columns): pass / fail / n/a."""
    names = [r for r in READINGS if r in results and "claims" in results[r]]
    head = "| claim | " + " | ".join(f"`{n}`" for n in names) + " |"
    lines = [head, "|---|" + "---|" * len(names)]
    for k, c in enumerate(CLAIMS):
        cells = []
        for n in names:
            r = results[n]["claims"][k]
            cells.append("**pass**" if r["passed"] else
                         ("n/a" if r["status"] == "not measured" else "fail"))
        lines.append(f"| `{c.id}` | " + " | ".join(cells) + " |")
    lines.append("| **passed** | " + " | ".join(
        f"**{results[n]['passed_count']}/{results[n]['total']}**" for n in names) + " |")
    return "\n".join(lines)


def command_for(reading: str) -> str:
    """The command that scores ``reading`` (this script), with its ``--set`` switches."""
    sets = " ".join(f"--set {k}={str(v).lower() if isinstance(v, bool) else v}"
                    for k, v in READINGS[reading].items())
    return f'`python scripts/readings_table.py --only "{reading}"`' + (
        f" (switches: `{sets}`)" if sets else " (`hopleg paper-check --json`)")


#: simulated hypotheses (scripts/explore_energy_readings.py) that became scored readings
SCORED_AS = {"E=2T+U": "law_kinetic_energy = 2T", "stance_dampers": "stance_dampers = true",
             "E_frozen_td+": "law_energy_hold = touchdown",
             "E_frozen_mid": "law_energy_hold = midstance"}


def summary_table(results: dict, simulated: dict | None = None) -> str:
    """Readings (rows) against the score and the key claims; ``simulated``: the rows of
    scripts/explore_energy_readings.py (simulation only, not scored)."""
    head = ("| reading | passed | t_F/t_per A (paper ~0.70) | t_F/t_per B (~0.75) "
            "| min z_B A / B (> 0) | theta_r range A (< 12 deg) | stable A / B / C | command |")
    lines = [head, "|" + "---|" * 8]

    def yes(r):
        if r is None or not r.get("converged"):
            return "no orbit"
        return "yes" if r["stable"] else f"no ({r['spectral_radius']:.2f})"

    for n in READINGS:
        e = results.get(n, {})
        if "claims" not in e:
            continue
        cs = e["cases"]
        A, B = cs.get("A", {}), cs.get("B", {})
        ff = [f"{c['flight_fraction']:.3f}" if c.get("converged") else "-" for c in (A, B)]
        zb = " / ".join(f"{100 * c['min_ankle_height']:+.1f} cm" if c.get("converged")
                        else "-" for c in (A, B))
        wr = f"{A['theta_r_range_deg']:.1f} deg" if A.get("converged") else "-"
        st = " / ".join(yes(cs.get(k)) for k in "ABC")
        lines.append(f"| `{n}` | **{e['passed_count']}/{e['total']}** | {ff[0]} | {ff[1]} | "
                     f"{zb} | {wr} | {st} | {command_for(n)} |")
    for key, r in (simulated or {}).items():
        name, case = key.rsplit("/", 1)
        if name == "default" or "flight_fraction" not in r or \
                "claims" in results.get(SCORED_AS.get(name, ""), {}):
            continue
        ff = f"{r['flight_fraction']:.3f}"
        settled = "settled" if r["settle"] < 1e-3 else f"not settled ({r['settle']:.0e})"
        cmd = (f"`python scripts/explore_energy_readings.py --cases {case} --hops {r['hops']} "
               f"--only {name.split(' + ')[0]}{' --hip' if ' + hip' in name else ''}`")
        lines.append(f"| `{name}` (simulation only, {case}, {r['hops']} hops, {settled}) "
                     f"| not scored | {ff if case == 'A' else '-'} | {ff if case == 'B' else '-'} "
                     f"| {100 * r['min_zB']:+.1f} cm ({case}) "
                     f"| {r['wheel_range_deg']:.1f} deg ({case}) | - | {cmd} |")
    return "\n".join(lines)


def case_table(results: dict) -> str:
    head = ("| reading | case | found by | stable | spectral radius | v (m/s) | t_F/t_per "
            "| theta_r range | min z_B | T_c/T | E at touchdown |")
    lines = [head, "|" + "---|" * 11]
    for reading in READINGS:
        for case in "ABC":
            r = results.get(reading, {}).get("cases", {}).get(case)
            if r is None:
                continue
            if not r["converged"]:
                lines.append(f"| `{reading}` | {case} | {r['route'].replace('|', '/')[:160]} "
                             "| | | | | | | | |")
                continue
            lines.append(
                f"| `{reading}` | {case} | {r['route']} | {'**yes**' if r['stable'] else 'no'} "
                f"| {r['spectral_radius']:.3f} | {r['v']:+.2f} | {r['flight_fraction']:.3f} "
                f"| {r['theta_r_range_deg']:.1f} deg | {100 * r['min_ankle_height']:+.1f} cm "
                f"| {100 * r['cmske_ratio']:.2f} % | {r['energy']:.0f} J |")
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, default=Path("docs/readings.json"))
    ap.add_argument("--routes", nargs="+", default=["simulate"], choices=sorted(ROUTES))
    ap.add_argument("--only", nargs="+", metavar="NAME", choices=sorted(READINGS),
                    help="only these readings (names as in the table)")
    ap.add_argument("--no-points", action="store_true",
                    help="only A, B, C (the E0/K_v claims are then not measured)")
    ap.add_argument("--doc", type=Path, metavar="MD",
                    help="also write the tables into this Markdown file, between the lines "
                         f"{BEGIN!r} and {END!r}")
    ap.add_argument("--tables-only", action="store_true",
                    help="compute nothing: print (and --doc) the tables of the JSON file")
    args = ap.parse_args()
    results = json.loads(args.out.read_text()) if args.out.exists() else {}
    routes = [ROUTES[r] for r in args.routes]
    t0 = time.perf_counter()

    def say(msg):
        print(f"[{time.perf_counter() - t0:7.1f} s] {msg}", file=sys.stderr, flush=True)

    todo = [] if args.tables_only else [
        r for r in (args.only or READINGS) if "claims" not in results.get(r, {})
        or (results[r].get("points") is False and not args.no_points)]
    for k, reading in enumerate(todo, 1):
        say(f"({k}/{len(todo)}) {reading}")
        results[reading] = one(results, reading, routes, not args.no_points, say)
        # the per-case entries of the format before the score are superseded
        for case in "ABC":
            results.pop(f"{reading}/{case}", None)
        r = results[reading]
        say(f"  -> passed {r['passed_count']}/{r['total']} ({r['seconds']:.0f} s)")
        tmp = args.out.with_name(args.out.name + ".part")
        tmp.write_text(json.dumps(results, indent=1) + "\n")
        tmp.replace(args.out)
    sim_path = Path("docs/energy_hypotheses.json")
    simulated = json.loads(sim_path.read_text()) if sim_path.exists() else {}
    text = score_table(results) + "\n\n" + case_table(results)
    if "claims" in results.get("default", {}):
        text = detail_table(results["default"], "default") + "\n\n" + text
    text = summary_table(results, simulated) + "\n\n" + text
    print(text)
    if args.doc is not None:
        update_doc(args.doc, text)
    return 0


BEGIN, END = "<!-- readings-table: begin -->", "<!-- readings-table: end -->"


def update_doc(path: Path, text: str) -> None:
    """Replace what stands between the BEGIN and END lines of ``path`` by ``text``."""
    doc = path.read_text()
    if BEGIN not in doc or END not in doc:
        raise SystemExit(f"--doc: {path} has no {BEGIN!r} ... {END!r} lines")
    head, rest = doc.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    tmp = path.with_name(path.name + ".part")
    tmp.write_text(f"{head}{BEGIN}\n{text}\n{END}{tail}")
    tmp.replace(path)


if __name__ == "__main__":
    raise SystemExit(main())
