"""Locate the stability limits of case A on a slope beyond a sweep's range (issue 12,
docs/beyond.md): natural continuation in ground.slope_deg from the end points of a
`hopleg sweep --param ground.slope_deg` store (points.csv), step halved on a failed Newton,
until the spectral radius crosses 1 (located by bisection to 0.01 deg), the orbit is lost,
or the bound of the field (+-30 deg) is reached.

    PYTHONPATH=. python scripts/slope_limits.py STORE_DIR {up,down} [--out FILE.json]
"""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

import numpy as np

from hopleg_pin import load_params, replace_path
from hopleg_pin.studies.orbit import find_orbit


def orbit_at(base, deg, guess):
    r = find_orbit(replace_path(base, "ground.slope_deg", deg), guess)
    if not r.converged:
        return None
    return dict(slope_deg=deg, radius=r.spectral_radius, stable=bool(r.stable),
                mean_velocity=r.hop.mean_velocity, period=r.hop.period,
                stance_fraction=r.hop.stance_time / r.hop.period,
                flight_fraction=r.hop.flight_fraction, min_ankle_height=r.hop.min_ankle_height,
                state=[float(v) for v in r.touchdown_state])


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("store")
    ap.add_argument("direction", choices=("up", "down"))
    ap.add_argument("--out")
    a = ap.parse_args()
    rows = list(csv.DictReader(open(Path(a.store) / "points.csv")))
    sgn = 1 if a.direction == "up" else -1
    end = max(rows, key=lambda r: sgn * float(r["value"]))
    base = load_params().case("A")
    cur = dict(slope_deg=float(end["value"]), radius=float(end["spectral_radius"]),
               state=[float(end[f"x{i}"]) for i in range(12)])
    path, step, status, limit = [], 1.0, "bound reached", None
    while True:
        nxt = cur["slope_deg"] + sgn * step
        if abs(nxt) > 30.0:
            break
        o = orbit_at(base, nxt, np.array(cur["state"]))
        if o is None:
            step /= 2
            if step < 0.125:
                status = f"orbit lost beyond {cur['slope_deg']:g} deg (Newton fails at " \
                         f"steps down to 1/8 deg)"
                break
            continue
        path.append({k: v for k, v in o.items() if k != "state"})
        print(json.dumps(path[-1]), flush=True)
        if (o["radius"] - 1.0) * (cur["radius"] - 1.0) < 0:
            lo, hi = cur, o
            while abs(hi["slope_deg"] - lo["slope_deg"]) > 0.01:
                mid = orbit_at(base, 0.5 * (lo["slope_deg"] + hi["slope_deg"]),
                               np.array(lo["state"]))
                if mid is None:
                    break
                if (mid["radius"] - 1.0) * (lo["radius"] - 1.0) < 0:
                    hi = mid
                else:
                    lo = mid
            limit = [lo["slope_deg"], hi["slope_deg"]]
            status = f"stability lost between {lo['slope_deg']:.3f} and " \
                     f"{hi['slope_deg']:.3f} deg (radius {lo['radius']:.4f} -> " \
                     f"{hi['radius']:.4f})"
            break
        cur, step = o, min(1.0, 2 * step)
    res = dict(direction=a.direction, status=status, limit=limit, path=path)
    print(status)
    if a.out:
        Path(a.out).write_text(json.dumps(res, indent=1))


if __name__ == "__main__":
    main()
