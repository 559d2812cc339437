#!/usr/bin/env python3
"""Make docs/viewer.png: the README picture of the Meshcat viewer.

Simulates a short run, exports it with ``hopleg_pin.viz.export_html`` (the same file
``hopleg view --html`` writes) and photographs it in headless Chromium at one instant
(``#t=SECONDS&nogui``: the animation paused there, meshcat's control panel hidden).

    python scripts/screenshot_viewer.py                      # case B, 6 hops, t = 3.0 s
    python scripts/screenshot_viewer.py --case A --hops 1 --time 0.1 --out /tmp/a.png --keep-html /tmp/a.html

Needs Chromium (Debian: ``apt-get install chromium``; or set HOPLEG_CHROMIUM).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default="B")
    ap.add_argument("--hops", type=int, default=6)
    ap.add_argument("--time", type=float, default=3.0,
                    help="instant to photograph, seconds of simulated time (default 3.0: "
                         "the fourth flight, three impacts marked)")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "viewer.png")
    ap.add_argument("--width", type=int, default=1200)
    ap.add_argument("--height", type=int, default=675)
    ap.add_argument("--keep-html", type=Path, default=None,
                    help="also keep the exported HTML here")
    a = ap.parse_args(argv)

    from hopleg_pin.leg.hybrid.simulate import simulate
    from hopleg_pin.viz import export_html
    from hopleg_pin.viz.browser import find_browser, screenshot

    if find_browser() is None:
        print("screenshot_viewer: no Chromium found; install the Debian package chromium "
              "or set HOPLEG_CHROMIUM", file=sys.stderr)
        return 2
    res = simulate(case=a.case, hops=a.hops)
    traj = res.trajectory
    t = min(max(a.time, float(traj.t[0])), float(traj.t[-1]))
    with tempfile.TemporaryDirectory() as tmp:
        html = a.keep_html or Path(tmp) / "viewer.html"
        export_html(res, html, title=f"hopleg view --case {a.case} --hops {a.hops}")
        # playback time = simulated time at speed 1
        screenshot(f"{html}#t={t - float(traj.t[0]):.4f}&nogui", a.out, width=a.width,
                   height=a.height, budget_ms=5000)
    print(f"wrote {a.out} (case {a.case}, t = {t:.3f} s, {a.width}x{a.height})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
