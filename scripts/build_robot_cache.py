"""Solve the named cases of a robot description and store their orbits in its
``model.orbits`` file (the start of later searches for those cases).

    python scripts/build_robot_cache.py hopleg_pin/data/biped_deleva1996_male.toml run

Each case's search starts as ``hopleg orbit --case NAME`` does (the stored orbit if there is
one, else the description's start simulated), or with ``--guess FILE`` from the
``touchdown_state`` of a JSON record (an orbit's, or a tune's ``best``: an orbit found by a
route the start policy does not take); a case that does not converge is reported and left
out.

    python scripts/build_robot_cache.py CONFIG run_vpp --guess tune.json
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from hopleg_pin.robot.api import robot_params
from hopleg_pin.robot.cache import store_orbit
from hopleg_pin.robot.start import start_gait


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("config")
    ap.add_argument("cases", nargs="+")
    ap.add_argument("--guess", type=Path, help="a JSON record with touchdown_state (or "
                    "best.touchdown_state): Newton's start for every case named")
    a = ap.parse_args(argv)
    guess = None
    if a.guess is not None:
        rec = json.loads(a.guess.read_text())
        rec = rec.get("best") or rec
        if not isinstance(rec, dict) or "touchdown_state" not in rec:
            ap.error(f"{a.guess}: touchdown_state: missing; allowed: an orbit's or a tune's "
                     f"JSON record")
        guess = rec["touchdown_state"]
    bad = 0
    for case in a.cases:
        p = robot_params(a.config, case)
        t = time.perf_counter()
        st = start_gait(p, guess=guess, progress=lambda m: print(m, file=sys.stderr))
        if not st.converged:
            print(f"{case}: not converged ({st.message})")
            bad += 1
            continue
        o = st.orbit
        summary = dict(period=o.step["period"], spectral_radius=o.spectral_radius,
                       speed=o.step["speed"], route=st.route)
        path = store_orbit(p, case, o.touchdown_state, summary)
        print(f"{case}: period {summary['period']:.10g} s, speed {summary['speed']:.6g} m/s, "
              f"radius {summary['spectral_radius']:.6g} ({time.perf_counter() - t:.0f} s) "
              f"-> {path}")
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
