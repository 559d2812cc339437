"""Sweep the foot-placement offset K_v of case A (a small piece of the paper's Fig. 7) and
plot the mean velocity against it, stable points filled; without matplotlib, print them.

    python examples/sweep_and_plot.py [OUT.png] [--from LO --to HI --step H]
"""

from __future__ import annotations

import argparse

import hopleg_pin as hl


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("png", nargs="?", default="sweep_kv.png", help="figure file")
    ap.add_argument("--from", dest="lo", type=float, default=0.4)
    ap.add_argument("--to", dest="hi", type=float, default=0.5)
    ap.add_argument("--step", type=float, default=0.05)
    a = ap.parse_args(argv)

    sw = hl.sweep("control.Kv", a.lo, a.hi, a.step, case="A")   # a SweepResult
    print(f"status: {sw.status}; {len(sw.points)} orbits; ends: {sw.ends}")
    print("  K_v[m]  stable  radius  v[m/s]")
    for pt in sw.points:
        print(f"{pt.value:8.3f}  {'yes' if pt.stable else 'no':>6s}  {pt.spectral_radius:.4f}"
              f"  {pt.indicators['mean_velocity']:+.3f}")
    try:
        import matplotlib
        matplotlib.use("Agg")            # headless: a file, no window
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no figure (pip install matplotlib)")
        return
    kv = [pt.value for pt in sw.points]
    v = [pt.indicators["mean_velocity"] for pt in sw.points]
    fig, ax = plt.subplots(figsize=(5, 3.5))
    ax.plot(kv, v, "-", color="0.6")
    for pt, x, y in zip(sw.points, kv, v):
        ax.plot(x, y, "o", color="C0", mfc="C0" if pt.stable else "white")
    ax.set_xlabel("K_v [m]")
    ax.set_ylabel("mean velocity v [m/s]")
    ax.set_title("case A: filled = stable orbit")
    fig.tight_layout()
    fig.savefig(a.png, dpi=100)
    print(f"wrote {a.png}")


if __name__ == "__main__":
    main()
