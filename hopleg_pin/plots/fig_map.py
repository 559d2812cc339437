"""Fig. 8 of the paper: the stability region in the (E0, K_v) plane.

The map is a set of K_v sweeps, one per E0 column. Within a column the spectral radius,
the mean velocity and the heel height min z_B are interpolated linearly in K_v between the
computed orbits (the stability limits of the column enter as points with radius 1); between
neighbouring columns linearly in E0; outside a column's K_v range, and between columns
when either lacks an orbit there, nothing is drawn. The filled regions are then: stable
forward (radius < 1, v > 0), stable backward (radius < 1, v < 0); the thick line is v = 0;
the red shading and line the feasible region min z_B > 0. Black crosses: the stability
limits of each column; grey dots: every computed orbit; purple ticks: where a column's walk
found no further orbit (a limit of the computation, not of stability).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .common import COLORS, FigureFiles, PlotError, new_figure, write_figure
from .fig_sweeps import params_of, standing_energy
from .studies import MapData, SweepData

__all__ = ["fig8", "map_fields"]

FORWARD, BACKWARD, FEASIBLE = "#a6d8f0", "#fbeaa0", "#e34a33"


def _column_profile(s: SweepData, y: np.ndarray):
    """(radius, v, min z_B) of one column on the y grid, NaN outside its K_v range."""
    o = np.argsort(s.values, kind="stable")     # a branch folding in K_v: by value
    xs = s.values[o]
    ys = list(xs)
    r, v, z = (list(a[o]) for a in (s.radius, s.col("mean_velocity"),
                                     s.col("min_ankle_height")))
    for lim in s.limits:
        if lim.changes_stability and xs[0] <= lim.value <= xs[-1]:
            ys.append(lim.value)
            r.append(1.0)
            v.append(float(np.interp(lim.value, xs, s.col("mean_velocity")[o])))
            z.append(float(np.interp(lim.value, xs, s.col("min_ankle_height")[o])))
    o = np.argsort(ys, kind="stable")
    ys, r, v, z = (np.asarray(a, dtype=float)[o] for a in (ys, r, v, z))
    inside = (y >= ys[0]) & (y <= ys[-1])
    out = []
    for f in (r, v, z):
        g = np.full(y.shape, np.nan)
        g[inside] = np.interp(y[inside], ys, f)
        out.append(g)
    return out


def map_fields(smap: MapData, nx: int = 361, ny: int = 401):
    """The interpolated fields on a grid: (E0 grid, K_v grid, radius, v, min z_B), each
    field of shape (ny, nx), NaN where no orbit is known."""
    cols = sorted((c for c in smap.columns if len(c[1]) > 0), key=lambda c: c[0])
    if len(cols) < 2:
        raise PlotError(f"fig8: the map {smap.source} has {len(cols)} column(s) with orbits; "
                        f"allowed: at least two")
    xs = np.array([c[0] for c in cols])
    ylo = min(c[1].values.min() for c in cols)
    yhi = max(c[1].values.max() for c in cols)
    X = np.linspace(xs[0], xs[-1], nx)
    Y = np.linspace(ylo, yhi, ny)
    prof = [_column_profile(s, Y) for _, s in cols]
    fields = [np.full((ny, nx), np.nan) for _ in range(3)]
    for j, x in enumerate(X):
        k = min(int(np.searchsorted(xs, x, side="right")) - 1, len(xs) - 2)
        w = (x - xs[k]) / (xs[k + 1] - xs[k])
        for f in range(3):
            a, b = prof[k][f], prof[k + 1][f]
            if w <= 1e-12:
                fields[f][:, j] = a
            elif w >= 1 - 1e-12:
                fields[f][:, j] = b
            else:
                fields[f][:, j] = (1 - w) * a + w * b
    return X, Y, *fields


def fig8(out: Path, smap: MapData, *, source: str = "", svg: bool = True) -> FigureFiles:
    """The (E0, K_v) stability region (forward / backward), v = 0, feasibility, U_s, A B C."""
    if not (smap.x_path.endswith("E0") and smap.y_path.endswith("Kv")):
        raise PlotError(f"fig8: the map is over ({smap.x_path}, {smap.y_path}); allowed: "
                        f"x = control.E0, y = control.Kv (hopleg map, its defaults)")
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    p = params_of(smap.parameters)
    Us = standing_energy(p)
    X, Y, R, V, Z = map_fields(smap)
    known = ~np.isnan(R)
    stable = known & (R < 1.0)
    fig = new_figure(11.5, 7.0)
    ax = fig.add_subplot()
    ax.contourf(X, Y, np.where(stable & (V > 0), R, np.nan), levels=[0.0, 1.0],
                colors=[FORWARD])
    ax.contourf(X, Y, np.where(stable & (V <= 0), R, np.nan), levels=[0.0, 1.0],
                colors=[BACKWARD])
    ax.contourf(X, Y, np.where(known, R, np.nan), levels=[1.0, np.inf], colors=["0.93"])
    ax.contour(X, Y, np.where(known, R, np.nan), levels=[1.0], colors=["0.35"],
               linewidths=0.8)
    Zk = np.where(known, Z, np.nan)
    if np.nanmax(Zk) > 0:
        ax.contourf(X, Y, Zk, levels=[0.0, np.inf], colors=[FEASIBLE], alpha=0.35)
        ax.contour(X, Y, Zk, levels=[0.0], colors=[FEASIBLE], linewidths=1.6)
    ax.contour(X, Y, np.where(known, V, np.nan), levels=[0.0], colors=["k"], linewidths=2.6)
    rows, limits_meta = [], []
    for x, s in smap.columns:
        ax.plot(np.full(len(s), x), s.values, ".", color="0.55", ms=2.0)
        for i in range(len(s)):
            rows.append(["orbit", x, s.values[i], int(s.stable[i]), s.radius[i],
                         s.col("mean_velocity")[i], s.col("min_ankle_height")[i]])
        for end, yv in (("down", s.values.min()), ("up", s.values.max())):
            why = str(s.ends.get(end, ""))
            if why and not why.startswith("reached"):
                ax.plot(x, yv, "_", color="tab:purple", ms=9, mew=1.6)
        for lim in (lim for lim in s.limits if lim.changes_stability):
            ax.plot(x, lim.value, "x", color="k", ms=6, mew=1.4)
            rows.append(["limit", x, lim.value, "", 1.0, "", ""])
        limits_meta.append(dict(E0=x, limits=[dict(value=lim.value, type=lim.type,
                                                   origin=lim.origin) for lim in s.limits],
                                zero_velocity=list(s.zero_velocity),
                                feasibility_boundaries=list(s.feasibility_boundaries)))
    ax.axvline(Us, color="k", ls="-.", lw=1.0)
    e0_fig7 = p.case("A").control.E0 if "A" in p.cases else p.control.E0
    ax.axvline(e0_fig7, color="0.3", ls="--", lw=0.9)
    for kv in (0.0, 0.4):
        ax.axhline(kv, color="0.3", ls="--", lw=0.7)
    cases = {}
    for name in ("A", "B", "C"):
        if name in p.cases:
            pc = p.case(name)
            e0, kv = pc.control.E0, pc.control.Kv
            cases[name] = dict(E0=e0, Kv=kv)
            ax.plot(e0, kv, "o", color=COLORS[name], ms=8, mec="k", zorder=6)
            ax.annotate(name, (e0, kv), xytext=(7, 4), textcoords="offset points",
                        fontsize=11, fontweight="bold", color=COLORS[name])
    ax.set_xlim(X[0] - 20, X[-1] + 20)
    ax.set_ylim(Y[0] - 0.05, Y[-1] + 0.05)
    ax.set_xlabel(r"target energy $E_0$ [J]")
    ax.set_ylabel(r"$K_v$ [m]")
    ax.set_title("Fig. 8: stability region in the (E0, K_v) plane (K_v sweeps from a spine "
                 "in E0 from B)", fontsize=9)
    handles = [Patch(color=FORWARD, label="stable, forward (v > 0)"),
               Patch(color=BACKWARD, label="stable, backward (v < 0)"),
               Patch(color="0.93", label="orbit found, unstable"),
               Patch(color=FEASIBLE, alpha=0.35, label="feasible: min z_B > 0 (red line: z_B = 0)"),
               Line2D([], [], color="k", lw=2.6, label="v = 0"),
               Line2D([], [], color="k", marker="x", ls="", label="stability limit (column)"),
               Line2D([], [], color="0.55", marker=".", ls="", label="computed orbit"),
               Line2D([], [], color="tab:purple", marker="_", ms=9, mew=1.6, ls="",
                      label="column ends: no orbit found beyond"),
               Line2D([], [], color="k", ls="-.", label=f"E0 = U_s = {Us:.1f} J"),
               Line2D([], [], color="0.3", ls="--",
                      label=f"E0 = {e0_fig7:g} J (Fig. 7); K_v = 0, 0.4")]
    fig.legend(handles=handles, loc="outside right upper", fontsize=7.5)
    cols = ["kind", "E0_J", "Kv_m", "stable", "spectral_radius", "mean_velocity_m_per_s",
            "min_ankle_height_m"]
    return write_figure(fig, out, "fig8", columns=cols, rows=rows, svg=svg, meta=dict(
        title="(E0, K_v) stability region: forward / backward, v = 0, feasibility, U_s, A B C",
        paper="Fig. 8", source=source or smap.source, U_s=Us, cases=cases,
        columns=limits_meta, map=dict(x_path=smap.x_path, y_path=smap.y_path),
        drawing="radius, v and min z_B interpolated linearly in K_v within a column (limits "
        "as radius-1 points) and in E0 between neighbouring columns; nothing drawn outside "
        "the computed K_v ranges", parameters=smap.parameters))
