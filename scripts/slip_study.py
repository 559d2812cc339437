"""Slip study (issue 12, docs/beyond.md): for cases A, B, C, the friction the no-slip orbit
needs, and what a lower mu does: hops simulated from the no-slip orbit's touchdown state
(hopleg_pin/studies/slip.py; drawn by ``hopleg plot slip``).

    PYTHONPATH=. python scripts/slip_study.py [--hops 12] [--out docs/studies/slip_cases.json]
"""

from __future__ import annotations

import argparse
import json

from hopleg_pin.studies.slip import MUS, slip_study


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--hops", type=int, default=12)
    ap.add_argument("--out", default="docs/studies/slip_cases.json")
    ap.add_argument("--cases", default="ABC")
    a = ap.parse_args()
    out = slip_study(a.cases, MUS, a.hops, progress=lambda m: print(m, flush=True))
    for case, d in out.items():
        print(case, json.dumps(d["needed"]), flush=True)
        for b in d["below"]:
            print(f"  mu={b['mu']}: {b['status']} after {b['hops']} hops; events of the last "
                  f"stance {b['last_stance_events']}; last {b['last']}", flush=True)
    with open(a.out, "w") as f:
        json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()
