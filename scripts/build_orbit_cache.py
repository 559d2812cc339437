#!/usr/bin/env python
"""Re-derive the orbit cache (hopleg_pin/data/orbit_cache.json) from scratch.

    python scripts/build_orbit_cache.py [--cases A B C B_held B_spin C_spin] [--output FILE]

``A``, ``B``, ``C`` (and ``CONFIG:CASE``, a case of another shipped parameter file such as
``deleva1996_female:A``): the paper's cases under the default reading, each found by
``first_orbit`` (60 hops simulated at the case's parameters from the default touchdown
state land on the orbit; Newton polishes it). ``B_spin`` and ``C_spin``: the same cases under
the reading with the wheel's spin in Pi_A (``readings.pi_a_wheel_spin = true``), where
simulation does not settle: ``B_spin`` by the P_Pi route (stable orbit at P_Pi = 0.002 from
simulation, P_Pi continued to 0.01), ``C_spin`` continued in K_v from it. ``B_held``: the
held-wheel start under that reading (case B's gains, stance P_r = 400, D_r = 30, flight hold
40 N m/rad), converged by Newton from a short simulation. Progress goes to stderr; each
converged entry is written at once, so an interrupted run keeps what it found.

    python scripts/build_orbit_cache.py --polish

re-converges, by Newton from its stored state, every entry whose parameters can be named
(the six above, the ``*_heel`` entries and the ``*_spin_PPi*`` starts), after a change of
the integrator or its tolerances that moves the orbits by ~1e-7 but not their nature.
An entry whose parameters it cannot rebuild (its digest does not match) is left as it is.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from hopleg_pin import load_params
from hopleg_pin.config import replace_path
from hopleg_pin.leg.cache import cache_path, load_cache, params_digest, store
from hopleg_pin.studies.homotopy import (HOLD_ROUTE, KV_ROUTE, PPI_ROUTE, first_orbit,
                                         homotopy_orbit, params_at, start_guess)
from hopleg_pin.studies.orbit import find_orbit

SPIN = "readings.pi_a_wheel_spin"


def _at_target(h, say, name):
    """The homotopy's orbit when it reached the target; None otherwise (after a failed
    stage its orbit is the last converged point of the path, at other parameters: storing
    it under the target's digest would cache a wrong orbit)."""
    if not h.converged:
        say(f"{name}: {h.describe()}" + (f" ({h.message})" if h.message else ""))
        return None
    return h.orbit


def derive(name: str, entries: dict, say) -> dict | None:
    p = entry_params(name)
    if p is None or not (name in ("A", "B", "C", "B_held", "B_spin", "C_spin") or ":" in name):
        raise SystemExit(f"--cases: unknown entry {name!r}; allowed: A B C B_held B_spin "
                         f"C_spin, or CONFIG:CASE for a case of a shipped parameter file "
                         f"(e.g. deleva1996_female:A)")
    if name == "B_held":
        res = find_orbit(p, start_guess(p, HOLD_ROUTE.start_hops, False), analyse=False)
        note = ("held-wheel start, wheel spin in Pi_A: case B gains, stance Pr=400, Dr=30, "
                "flight hold 40 Nm/rad")
    elif name in ("A", "B", "C") or ":" in name:
        res = _at_target(first_orbit(p, progress=say), say, name)
        note = (f"case {name}: simulated to the orbit at the case's parameters (the standing "
                f"start's attractor), Newton")
    elif name == "B_spin" or "B_spin" not in entries:
        res = _at_target(homotopy_orbit(p, route=PPI_ROUTE, progress=say), say, name)
        note = (f"case {name[0]}, wheel spin in Pi_A: P_Pi route (stable orbit at "
                f"P_Pi=0.002, continued)")
    else:
        res = _at_target(homotopy_orbit(p, route=KV_ROUTE, progress=say,
                                        guess=np.array(entries["B_spin"]["touchdown_state"])),
                         say, name)
        note = "case C, wheel spin in Pi_A: continued in K_v from B_spin"
    if res is None or not res.converged:
        say(f"{name}: no orbit ({'none' if res is None else res.status.value})")
        return None
    return dict(touchdown_state=[float(v) for v in res.touchdown_state],
                params_digest=params_digest(p), note=note)


def entry_params(name: str):
    """The parameter set a cache entry was converged for, rebuilt from its name (None when
    the name does not say)."""
    if ":" in name:
        config, case = name.split(":", 1)
        path = cache_path().parent / f"{config}.toml"
        if not path.exists() or case not in load_params(path).cases:
            return None
        return load_params(path).case(case)
    base = load_params()
    spin = "_spin" in name
    case = name[0]
    if name == "B_held":
        return replace_path(params_at(base.case("B"), 0, 0.0, HOLD_ROUTE.stages), SPIN, True)
    if case not in "ABC":
        return None
    p = base.case(case)
    if spin:
        p = replace_path(p, SPIN, True)
    rest = name[1:].replace("_spin", "")
    if rest.startswith("_PPi"):
        p = replace_path(p, "control.P_Pi", float(rest[4:]))
    elif rest == "_heel":
        p = replace_path(p, "contact.heel", True)
    elif rest:
        return None
    return p


def polish(entries: dict, say) -> bool:
    ok = True
    for name, e in entries.items():
        p = entry_params(name)
        if p is None or params_digest(p) != e.get("params_digest"):
            say(f"{name}: parameters not rebuilt from the name; left as it is")
            continue
        res = find_orbit(p, np.array(e["touchdown_state"]), analyse=False)
        if not res.converged:
            say(f"{name}: Newton failed ({res.status.value}); left as it is")
            ok = False
            continue
        moved = float(np.max(np.abs(res.touchdown_state - np.array(e["touchdown_state"]))))
        e["touchdown_state"] = [float(v) for v in res.touchdown_state]
        say(f"{name}: {res.iterations} Newton iterations, moved {moved:.2e}")
    return ok


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cases", nargs="+", default=["A", "B", "C", "B_held", "B_spin", "C_spin"])
    ap.add_argument("--output", type=Path, default=cache_path())
    ap.add_argument("--polish", action="store_true",
                    help="re-converge the stored entries by Newton (no derivation)")
    args = ap.parse_args()
    entries = load_cache(args.output) if args.output.exists() else {}
    t0 = time.perf_counter()

    def say(msg):
        print(f"[{time.perf_counter() - t0:7.1f} s] {msg}", file=sys.stderr, flush=True)

    if args.polish:
        ok = polish(entries, say)
        store(entries, args.output)
        return 0 if ok else 1

    ok = True
    for name in args.cases:
        say(f"{name}: deriving")
        e = derive(name, entries, say)
        if e is None:
            ok = False
            continue
        entries[name] = e
        store(entries, args.output)
        say(f"{name}: stored")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
