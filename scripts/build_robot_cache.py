"""Solve the named cases of a robot description and store their orbits in its
``model.orbits`` file (the start of later searches for those cases).

    python scripts/build_robot_cache.py hopleg_pin/data/biped_deleva1996_male.toml run

Each case's search starts as ``hopleg orbit --case NAME`` does (the stored orbit if there is
one, else the description's start simulated); a case that does not converge is reported and
left out.
"""

from __future__ import annotations

import argparse
import sys
import time

from hopleg_pin.robot.api import robot_params
from hopleg_pin.robot.cache import store_orbit
from hopleg_pin.robot.start import start_gait


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("config")
    ap.add_argument("cases", nargs="+")
    a = ap.parse_args(argv)
    bad = 0
    for case in a.cases:
        p = robot_params(a.config, case)
        t = time.perf_counter()
        st = start_gait(p, progress=lambda m: print(m, file=sys.stderr))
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
