"""Simulate case A from its orbit's touchdown state, print the hops, and write an HTML
animation to look at (opens offline in any browser).

    python examples/simulate_and_look.py [OUT.html] [--hops N] [--from-rest]
"""

from __future__ import annotations

import argparse

import hopleg_pin as hl


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("html", nargs="?", help="write the animation here (default: no file)")
    ap.add_argument("--hops", type=int, default=3)
    ap.add_argument("--from-rest", action="store_true",
                    help="start from rest (the standing start) instead of the orbit")
    a = ap.parse_args(argv)

    res = hl.simulate(case="A", hops=a.hops, start="rest" if a.from_rest else "orbit")
    print(f"status: {res.status.value}, {len(res.hops)} hops")
    print(" hop  period[s]  apex z_A[m]  v[m/s]  T_c/T[%]  E before impact[J]")
    for h in res.hops:
        print(f"{h.index:4d} {h.period:10.4f} {h.apex_height:12.3f} {h.mean_velocity:7.3f} "
              f"{100 * h.cmske_ratio:9.2f} {h.energy_before_impact:19.1f}")
    if a.html:
        from hopleg_pin.viz import export_html
        path = export_html(res.trajectory, a.html, title="hopleg example: case A")
        print(f"wrote {path}: open it in a browser")


if __name__ == "__main__":
    main()
