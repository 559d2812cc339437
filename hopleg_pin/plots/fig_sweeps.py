"""Figs. 7, 9 and 10 of the paper, from one-parameter sweeps.

- Fig. 7: v against K_v at E0 = 1000 J (continued from A), stable and unstable parts, the
  stability limits marked; below, the spectral radius that decides it.
- Fig. 9: apex height, T_c/T, t_per and t_F/t_per, and the wheel's angle range against E0,
  continued from A and from B.
- Fig. 10: v and T_c/T against x_A - x_G at touchdown for five E0 levels (the K_v sweeps of
  the (E0, K_v) map's columns).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .common import COLORS, FigureFiles, PlotError, new_figure, write_figure
from .studies import SHORT_TYPE, Limit, MapData, SweepData

__all__ = ["fig7", "fig9", "fig10", "stability_runs", "params_of", "standing_energy",
           "LIMIT_LINESTYLE"]

#: line style of a limit by how it was found (:attr:`.studies.Limit.origin`): a located
#: value, a bracket the location did not narrow to tolerance and a linear interpolation
#: are different claims, and the legend must tell them apart
LIMIT_LINESTYLE = {"located": ":", "bracketed": (0, (6, 3)), "interpolated": "-."}


def params_of(parameters: dict | None):
    """The Params a study echoed (``parameters`` of its JSON), else the paper's."""
    from ..config import ParameterError
    from ..leg.params import load_params, params_from_dict
    if not parameters:
        return load_params()
    d = {k: v for k, v in parameters.items() if k != "source"}
    try:
        return params_from_dict(d, source="the study's parameters")
    except ParameterError as e:
        raise PlotError(f"the study's echoed parameters are not a parameter set: {e}") from None


def standing_energy(params) -> float:
    """U_s: the potential energy standing still at the rest angles [J]."""
    from ..leg.body.leg import Leg
    leg = Leg(params)
    return float(leg.potential_energy(leg.standing_configuration()))


def stability_runs(x: np.ndarray, y: np.ndarray, stable: np.ndarray,
                   limits: tuple[Limit, ...] = ()) -> list[tuple[bool, np.ndarray, np.ndarray]]:
    """Split the curve (x sorted) into runs of equal stability. Neighbouring runs meet at the
    stability limit between them (a located or interpolated one when there is one, else the
    midpoint), with y interpolated linearly there, so the curve stays connected."""
    if len(x) == 0:
        return []
    runs, start = [], 0
    bx, by = None, None
    for i in range(1, len(x) + 1):
        if i < len(x) and stable[i] == stable[start]:
            continue
        xs, ys = list(x[start:i]), list(y[start:i])
        if bx is not None:
            xs.insert(0, bx)
            ys.insert(0, by)
        if i < len(x):
            lo, hi = min(x[i - 1], x[i]), max(x[i - 1], x[i])
            inside = [lim.value for lim in limits
                      if lim.changes_stability and lo <= lim.value <= hi]
            bx = inside[0] if inside else 0.5 * (x[i - 1] + x[i])
            w = 0.0 if x[i] == x[i - 1] else (bx - x[i - 1]) / (x[i] - x[i - 1])
            by = y[i - 1] + w * (y[i] - y[i - 1])
            xs.append(bx)
            ys.append(by)
        runs.append((bool(stable[start]), np.array(xs), np.array(ys)))
        start = i
    return runs


def _plot_runs(ax, x, y, stable, limits, color, label, ms=3.0, marker="o", alpha=1.0):
    """Stable parts solid, unstable parts dashed, each orbit a marker (open: unstable)."""
    first_s = first_u = True
    for st, xs, ys in stability_runs(x, y, stable, limits):
        ax.plot(xs, ys, "-" if st else "--", color=color, lw=1.6 if st else 1.0, alpha=alpha,
                label=(f"{label} stable" if first_s else None) if st else
                (f"{label} unstable" if first_u else None))
        first_s, first_u = (False, first_u) if st else (first_s, False)
    ax.plot(x[stable], y[stable], marker, color=color, ms=ms, alpha=alpha)
    ax.plot(x[~stable], y[~stable], marker, color=color, ms=ms, mfc="white", alpha=alpha)


def _runs_of(mask: np.ndarray) -> list[np.ndarray]:
    """Index arrays of the maximal runs of consecutive True entries."""
    out, cur = [], []
    for i, m in enumerate(mask):
        if m:
            cur.append(i)
        elif cur:
            out.append(np.array(cur))
            cur = []
    if cur:
        out.append(np.array(cur))
    return out


def _sweep_rows(name: str, s: SweepData, extra: tuple[str, ...]):
    return [[name, s.values[i], int(s.stable[i]), s.radius[i], *(s.col(k)[i] for k in extra)]
            for i in range(len(s))]


def _limits_meta(s: SweepData) -> list[dict]:
    return [dict(value=lim.value, type=lim.type, origin=lim.origin,
                 changes_stability=lim.changes_stability,
                 multipliers=[[z.real, z.imag] for z in lim.multipliers]) for lim in s.limits]


def limit_label(lim) -> str:
    """'0.773 PD': the value and, for a located bifurcation, its type in short."""
    return f"{lim.value:.3f}" + (f" {SHORT_TYPE.get(lim.type, lim.type)}"
                                 if lim.from_bifurcations else "")


def limit_label_groups(limits, span: float, min_gap: float = 0.03) -> list[list]:
    """The limits in order of value, those closer than ``min_gap`` of the axis ``span``
    to the previous one in one group: one label per group, so that limits a few 1e-3
    apart (A's period doubling, event change and fold at K_v 0.8954-0.8977) do not print
    over each other."""
    groups: list[list] = []
    for lim in sorted(limits, key=lambda q: q.value):
        if groups and lim.value - groups[-1][-1].value < min_gap * span:
            groups[-1].append(lim)
        else:
            groups.append([lim])
    return groups


# ---------------------------------------------------------------------- Fig. 7
def fig7(out: Path, sweep: SweepData, *, source: str = "", svg: bool = True) -> FigureFiles:
    """v against K_v (at the sweep's E0), stable and unstable parts, stability limits."""
    if not sweep.path.endswith("Kv"):
        raise PlotError(f"fig7: the study sweeps {sweep.path!r}; allowed: a sweep in "
                        f"control.Kv (hopleg sweep --param control.Kv)")
    p = params_of(sweep.parameters)
    x, v, st = sweep.values, sweep.col("mean_velocity"), sweep.stable
    fig = new_figure(8.0, 7.0)
    ax, axr = fig.subplots(2, 1, sharex=True, height_ratios=[2.2, 1])
    _plot_runs(ax, x, v, st, sweep.limits, COLORS["A"], "v,")
    _plot_runs(axr, x, sweep.radius, st, sweep.limits, "0.25", "radius,", ms=2.5)
    axr.axhline(1.0, color="red", lw=0.9, ls=":", label="|multiplier| = 1")
    labelled = set()
    for lim in sweep.limits:
        c = "tab:red" if lim.changes_stability else "0.45"
        kind = ("stability limits" if lim.changes_stability else "event changes") + \
            (f" ({lim.origin})" if lim.from_bifurcations else " (radius = 1, interpolated)")
        for a in (ax, axr):
            a.axvline(lim.value, color=c, lw=0.9, ls=LIMIT_LINESTYLE.get(lim.origin, ":"),
                      label=kind if (a is ax and kind not in labelled) else None)
        labelled.add(kind)
    for group in limit_label_groups(sweep.limits, np.ptp(x) if len(x) else 1.0):
        c = "tab:red" if any(lim.changes_stability for lim in group) else "0.45"
        ax.annotate("  ".join(limit_label(lim) for lim in group),
                    xy=(group[0].value, ax.get_ylim()[0]), xytext=(2, 4),
                    textcoords="offset points", rotation=90, fontsize=7, color=c, va="bottom")
    kv0 = p.control.Kv if math.isnan(sweep.start_value) else sweep.start_value
    i0 = int(np.argmin(np.abs(x - kv0)))
    if abs(x[i0] - kv0) < 1e-9:
        ax.plot(x[i0], v[i0], "*", ms=13, color="k", zorder=5,
                label=f"start (K_v = {x[i0]:g} m)")
    for zv in sweep.zero_velocity:
        ax.plot(zv, 0.0, "D", color="k", ms=5, mfc="white", zorder=5,
                label="v = 0" if zv == sweep.zero_velocity[0] else None)
    ax.axhline(0.0, color="0.5", lw=0.6)
    ax.set_ylabel(r"mean velocity $\bar v$ [m/s]")
    ax.set_title(f"Fig. 7: locomotion velocity against K_v at E0 = {p.control.E0:g} J "
                 f"(continued from case A)")
    ax.legend(loc="upper left", fontsize=7)
    axr.set_xlabel(r"$K_v$ [m]")
    axr.set_ylabel("spectral radius [1]")
    axr.set_yscale("log")
    axr.legend(loc="upper left", fontsize=7)
    extra = ("mean_velocity", "toe_ahead_of_com", "cmske_ratio")
    cols = ["study", "Kv_m", "stable", "spectral_radius", "mean_velocity_m_per_s",
            "toe_ahead_of_com_m", "cmske_ratio"]
    return write_figure(fig, out, "fig7", columns=cols, rows=_sweep_rows("kv_sweep", sweep, extra),
                        svg=svg, meta=dict(
        title="v against K_v, stable and unstable parts, stability limits", paper="Fig. 7",
        source=source or sweep.source, swept=sweep.path, E0=p.control.E0,
        limits=_limits_meta(sweep), limits_from="bifurcations" if any(
            lim.from_bifurcations for lim in sweep.limits) else "stability_boundaries",
        zero_velocity=list(sweep.zero_velocity), ends=sweep.ends, parameters=sweep.parameters))


# ---------------------------------------------------------------------- Fig. 9
_FIG9 = (("apex_height", 1.0, r"apex height $z_{A,\max}$ [m]", "(a) apex height"),
         ("cmske_ratio", 100.0, r"$T_c/T$ [%]", "(b) CMSKE ratio"),
         ("period", 1.0, r"period $t_\mathrm{per}$ [s]", "(c) period and flight fraction"),
         ("theta_r_range_deg", 1.0, r"$\theta_{r,\max} - \theta_{r,\min}$ [deg]",
          "(d) wheel angle range"))


def fig9(out: Path, sweeps: dict, *, source: str = "", svg: bool = True) -> FigureFiles:
    """Indicators against E0 for the sweeps in ``sweeps`` ({"A": SweepData, "B": ...})."""
    for name, s in sweeps.items():
        if not s.path.endswith("E0"):
            raise PlotError(f"fig9: the study {name} sweeps {s.path!r}; allowed: a sweep in "
                            f"control.E0")
    first = next(iter(sweeps.values()))
    Us = standing_energy(params_of(first.parameters))
    fig = new_figure(10.5, 7.5)
    axs = fig.subplots(2, 2, sharex=True).ravel()
    axf = axs[2].twinx()
    axf.grid(False)
    for name, s in sweeps.items():
        c = COLORS.get(name, "k")
        for ax, (col, scale, ylab, title) in zip(axs, _FIG9):
            _plot_runs(ax, s.values, scale * s.col(col), s.stable, s.limits, c, f"from {name},")
            ax.set_ylabel(ylab)
            ax.set_title(title)
        _plot_runs(axf, s.values, s.col("flight_fraction"), s.stable, s.limits, c,
                   f"t_F/t_per from {name},", marker="^", alpha=0.55)
    axf.set_ylabel(r"flight fraction $t_F/t_\mathrm{per}$ [1] (triangles)")
    axs[3].axhline(12.0, color="0.4", ls="--", lw=0.8, label="paper: < 12 deg for A and B")
    for ax in axs:
        ax.axvline(Us, color="k", ls="-.", lw=0.9, label=f"U_s = {Us:.1f} J")
    for ax in axs[2:]:
        ax.set_xlabel(r"$E_0$ [J]")
    axs[0].legend(loc="upper left", fontsize=7)
    axs[3].legend(loc="upper left", fontsize=7)
    fig.suptitle("Fig. 9: indicators against the target energy E0 (continued in E0 from A and "
                 "from B; open markers: unstable)")
    extra = ("apex_height", "cmske_ratio", "period", "flight_fraction", "theta_r_range_deg",
             "mean_velocity")
    cols = ["study", "E0_J", "stable", "spectral_radius", "apex_height_m", "cmske_ratio",
            "period_s", "flight_fraction", "theta_r_range_deg", "mean_velocity_m_per_s"]
    rows = [r for name, s in sweeps.items() for r in _sweep_rows(f"from {name}", s, extra)]
    return write_figure(fig, out, "fig9", columns=cols, rows=rows, svg=svg, meta=dict(
        title="apex height, T_c/T, t_per and t_F/t_per, theta_r range against E0",
        paper="Fig. 9", source=source, U_s=Us,
        studies={name: dict(source=s.source, limits=_limits_meta(s), ends=s.ends,
                            Kv=s.parameters.get("control", {}).get("Kv"))
                 for name, s in sweeps.items()},
        parameters=first.parameters))


# ---------------------------------------------------------------------- Fig. 10
DEFAULT_LEVELS = (700.0, 800.0, 1000.0, 1200.0, 1400.0)


def fig10(out: Path, smap: MapData, *, levels=DEFAULT_LEVELS, source: str = "",
          svg: bool = True) -> FigureFiles:
    """v and T_c/T against x_A - x_G at touchdown for E0 levels (the map's columns nearest to
    ``levels``)."""
    if not smap.columns:
        raise PlotError(f"fig10: the map {smap.source} has no columns")
    xs = np.array([c[0] for c in smap.columns])
    chosen = []
    for lev in levels:
        k = int(np.argmin(np.abs(xs - lev)))
        if k not in chosen:
            chosen.append(k)
    fig = new_figure(11.0, 4.6)
    ax_v, ax_c = fig.subplots(1, 2, sharex=True)
    rows = []
    used = []
    for n, k in enumerate(chosen):
        e0, s = smap.columns[k]
        c = COLORS["levels"][n % len(COLORS["levels"])]
        d = s.col("toe_ahead_of_com")      # the sweep is sorted by K_v
        st = s.stable
        for ax, y in ((ax_v, s.col("mean_velocity")), (ax_c, 100 * s.col("cmske_ratio"))):
            # each stretch of consecutive stable orbits (in K_v order) as a line, unstable
            # orbits as open markers
            for idx in _runs_of(st):
                ax.plot(d[idx], y[idx], "-o", color=c, ms=3, lw=1.3, label=f"E0 = {e0:g} J")
            ax.plot(d[~st], y[~st], "o", color=c, ms=3, mfc="white", alpha=0.6)
        used.append(e0)
        for i in range(len(s)):
            rows.append([e0, s.values[i], int(s.stable[i]), s.radius[i], d[i],
                         s.col("mean_velocity")[i], s.col("cmske_ratio")[i]])
    for ax in (ax_v, ax_c):
        handles, labels = ax.get_legend_handles_labels()
        uniq = dict(zip(labels, handles))
        ax.legend(uniq.values(), uniq.keys(), loc="upper left", fontsize=7)
        ax.axvline(0.0, color="0.4", lw=0.7)
        ax.set_xlabel(r"$x_\mathrm{A} - x_\mathrm{G}$ at touchdown [m] (> 0: overstriding)")
    ax_v.axhline(0.0, color="0.4", lw=0.7)
    ax_v.set_ylabel(r"mean velocity $\bar v$ [m/s]")
    ax_v.set_title("(a) locomotion velocity")
    ax_c.set_ylabel(r"$T_c/T$ [%]")
    ax_c.set_title("(b) CMSKE ratio (impact intensity)")
    fig.suptitle("Fig. 10: effect of the tiptoe position at touchdown (K_v sweeps at five E0 "
                 "levels; lines: stable orbits, open markers: unstable)")
    cols = ["E0_J", "Kv_m", "stable", "spectral_radius", "toe_ahead_of_com_m",
            "mean_velocity_m_per_s", "cmske_ratio"]
    return write_figure(fig, out, "fig10", columns=cols, rows=rows, svg=svg, meta=dict(
        title="v and T_c/T against x_A - x_G for five E0 levels", paper="Fig. 10",
        source=source or smap.source, levels_requested=list(levels), levels_drawn=used,
        map=dict(x_path=smap.x_path, y_path=smap.y_path), parameters=smap.parameters))
