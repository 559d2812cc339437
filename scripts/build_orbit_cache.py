#!/usr/bin/env python
"""Re-derive the orbit cache (hopleg_pin/data/orbit_cache.json) from scratch.

    python scripts/build_orbit_cache.py [--cases B_held B A C] [--output FILE]

``B_held`` is the held-wheel start (case B's gains, stance P_r = 400, D_r = 30, flight hold
40 N m/rad), converged by Newton from a short simulation. ``B`` follows the default route
(simulate to the stable orbit at P_Pi = 0.002, then continue P_Pi to the paper's 0.01); ``A``
and ``C`` are continued from ``B`` in K_v. Progress goes to stderr; each converged entry is
written at once, so an interrupted run keeps what it found.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from hopleg_pin import load_params
from hopleg_pin.studies.cache import cache_path, load_cache, params_digest, store
from hopleg_pin.studies.homotopy import (HOLD_ROUTE, KV_ROUTE, homotopy_orbit, params_at,
                                         start_guess)
from hopleg_pin.studies.orbit import find_orbit


def derive(name: str, entries: dict, say) -> dict | None:
    base = load_params()
    if name == "B_held":
        p = params_at(base.case("B"), 0, 0.0, HOLD_ROUTE.stages)
        res = find_orbit(p, start_guess(p, HOLD_ROUTE.start_hops, False), analyse=False)
        note = "held-wheel start: case B gains, stance Pr=400, Dr=30, flight hold 40 Nm/rad"
    elif name == "B" or "B" not in entries:
        p = base.case(name)
        h = homotopy_orbit(p, progress=say)
        res = h.orbit
        note = f"case {name}: default route (stable orbit at P_Pi=0.002, continued)"
    else:
        p = base.case(name)
        h = homotopy_orbit(p, route=KV_ROUTE, guess=np.array(entries["B"]["touchdown_state"]),
                           progress=say)
        res = h.orbit
        note = f"case {name}: continued in K_v from case B"
    if res is None or not res.converged:
        say(f"{name}: no orbit ({'none' if res is None else res.status})")
        return None
    return dict(touchdown_state=[float(v) for v in res.touchdown_state],
                params_digest=params_digest(p), note=note)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cases", nargs="+", default=["B_held", "B", "A", "C"])
    ap.add_argument("--output", type=Path, default=cache_path())
    args = ap.parse_args()
    entries = load_cache(args.output) if args.output.exists() else {}
    t0 = time.perf_counter()

    def say(msg):
        print(f"[{time.perf_counter() - t0:7.1f} s] {msg}", file=sys.stderr, flush=True)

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
