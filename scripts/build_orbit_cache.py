#!/usr/bin/env python
"""Re-derive the orbit cache (hopleg_pin/data/orbit_cache.json) from scratch.

    python scripts/build_orbit_cache.py [--cases B_held A B C] [--output FILE]

``B_held`` is the homotopy start (case B's gains with the wheel held stiffly), converged by
Newton from a simulated guess; A, B, C are continued from it by the held-wheel homotopy
(pseudo-arclength in each stage, then K_v for A and C). Progress goes to stderr; each
converged entry is written at once, so an interrupted run keeps what it found.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from hopleg_pin import load_params
from hopleg_pin.studies.cache import cache_path, load_cache, params_digest, store
from hopleg_pin.studies.homotopy import HOLD_START, _start_guess, homotopy_orbit, params_at
from hopleg_pin.studies.orbit import find_orbit


def derive(name: str, entries: dict, say) -> dict | None:
    base = load_params()
    if name == "B_held":
        p = params_at(base.case("B"), 0, 0.0, HOLD_START)
        res = find_orbit(p, _start_guess(p), analyse=False)
        note = "homotopy start: case B gains, wheel held (stance Pr=400, Dr=30, flight hold 40)"
    else:
        p = base.case(name)
        start = entries.get("B_held")
        guess = np.array(start["touchdown_state"]) if start else None
        h = homotopy_orbit(p, guess=guess, progress=say)
        res = h.orbit
        if res is None or not res.converged:
            say(f"{name}: {h.status} {h.message}")
            return None
        note = f"case {name}, continued from B_held by the held-wheel homotopy"
    if not res.converged:
        say(f"{name}: {res.status} {res.message}")
        return None
    return dict(touchdown_state=[float(v) for v in res.touchdown_state],
                params_digest=params_digest(p), note=note)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cases", nargs="+", default=["B_held", "A", "B", "C"])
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
