"""Figs. 4-6 of the paper: one period of the orbits of A, B and C.

- Fig. 4: stroboscopic drawing of the leg over one period for A, B, C, with the tiptoe and
  CoM paths, the wheel's angle and the tiptoe-CoM line at G2F (lift-off); below, the
  tiptoe and CoM paths over three periods with the direction of locomotion.
- Fig. 5: the orbit of A in (z_A, theta_r, z_A') and the phase plane of every coordinate,
  G2F and F2G marked, the impact's jump dotted.
- Fig. 6: T, U and T + U over one period of A (G2F to G2F), the CMSKE T_c marked.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .common import FigureFiles, new_figure, write_figure
from .orbits import OrbitPeriod, orbit_period

__all__ = ["fig4", "fig5", "fig6", "leg_points"]

_COORDS = (("x_A", "m"), ("z_A", "m"), ("theta_1", "rad"), ("theta_12", "rad"),
           ("theta_23", "rad"), ("theta_r", "rad"))
_TEX = {"x_A": r"$x_\mathrm{A}$", "z_A": r"$z_\mathrm{A}$", "theta_1": r"$\theta_1$",
        "theta_12": r"$\theta_{12}$", "theta_23": r"$\theta_{23}$", "theta_r": r"$\theta_r$"}


def leg_points(orbit: OrbitPeriod) -> dict:
    """Positions of A, B, C, D and G (x, z) [m] at every sample of the period."""
    from ..leg.body.leg import Leg
    leg = Leg(orbit.params)
    pts = {k: np.empty((len(orbit.t), 2)) for k in "ABCDG"}
    for i, q in enumerate(orbit.q):
        p = leg.points(q)
        for k in "ABCD":
            pts[k][i] = p[k]
        pts["G"][i] = leg.com(q)
    return pts


def _frames(o: OrbitPeriod, n_flight: int = 8, n_stance: int = 4) -> list[int]:
    """Sample indices of the drawn snapshots: evenly spaced in time within the flight
    (the first one at G2F) and within the stance (from just after F2G)."""
    t = o.t
    tf = np.linspace(0.0, t[o.i_pre], n_flight, endpoint=False)
    ts = np.linspace(t[o.i_post], o.period, n_stance, endpoint=False)
    fl = [int(np.argmin(np.abs(t[:o.i_pre + 1] - x))) for x in tf]
    st = [o.i_post + int(np.argmin(np.abs(t[o.i_post:] - x))) for x in ts]
    return sorted(set(fl + st))


def _name(o: OrbitPeriod) -> str:
    return f"case {o.case}" if o.case in ("A", "B", "C") else o.case


def _params_meta(p) -> dict:
    from ..leg.params import params_to_dict
    return params_to_dict(p)


def _orbit_meta(o: OrbitPeriod) -> dict:
    h = o.hop
    return dict(source=o.source, case=o.case, stable=o.stable, spectral_radius=o.spectral_radius,
                period=o.period, flight_time=h.flight_time, stance_time=h.stance_time,
                mean_velocity=h.mean_velocity, cmske=h.cmske, cmske_ratio=h.cmske_ratio,
                toe_ahead_of_com_at_touchdown=h.toe_ahead_of_com)


def _get_orbits(cases, orbits):
    if orbits is not None:
        return {o.case: o for o in orbits}
    return {c: orbit_period(c) for c in cases}


# ---------------------------------------------------------------------- Fig. 4
def fig4(out: Path, *, orbits=None, svg: bool = True) -> FigureFiles:
    """Stroboscopic drawings of A, B, C over one period (G2F to G2F)."""
    obs = _get_orbits(("A", "B", "C"), orbits)
    fig = new_figure(13.0, 7.6)
    gs = fig.add_gridspec(2, len(obs), height_ratios=[1.55, 1.0])
    rows, meta_cases = [], {}
    for j, (case, o) in enumerate(obs.items()):
        pts = leg_points(o)
        frames = _frames(o)
        ax = fig.add_subplot(gs[0, j])
        r = o.params.body.wheel.radius
        for k, i in enumerate(frames):
            stance = o.phase[i] == "stance"
            xs = [pts[n][i, 0] for n in "ABCD"]
            zs = [pts[n][i, 1] for n in "ABCD"]
            ax.plot(xs, zs, "-o", color="0.1" if stance else "0.55", lw=1.6 if stance else 1.1,
                    ms=2.5, zorder=3, label=("leg in stance" if stance else "leg in flight")
                    if (k == 0 or (stance and o.phase[frames[k - 1]] != "stance")) else None)
            D = pts["D"][i]
            ang = math.pi / 2 + o.q[i, 5]
            ax.plot([D[0], D[0] + r * math.cos(ang)], [D[1], D[1] + r * math.sin(ang)], ":",
                    color="tab:blue", lw=1.4, zorder=4,
                    label=r"wheel angle $\theta_r$ (0 = up)" if k == 0 else None)
            ax.plot(*pts["G"][i], "o", color="red", ms=4, zorder=5,
                    label="CoM G" if k == 0 else None)
        ax.plot(pts["A"][:, 0], pts["A"][:, 1], "--", color="k", lw=0.9,
                label=r"tiptoe path $z_\mathrm{A}$")
        A0, G0 = pts["A"][0], pts["G"][0]
        tilt = math.degrees(math.atan2(G0[0] - A0[0], G0[1] - A0[1]))
        ax.plot([A0[0], G0[0]], [A0[1], G0[1]], "-.", color="green", lw=1.8, zorder=6,
                label="tiptoe-CoM line at G2F (lift-off)")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("z [m]")
        h = o.hop
        ax.set_title(f"case {case}: K_v = {o.params.control.Kv:g} m, v = {h.mean_velocity:+.2f} "
                     f"m/s, period {o.period:.3f} s")
        ax.axhline(0.0, color="0.3", lw=0.8)
        ax.text(0.02, 0.98, f"tiptoe-CoM line at G2F: {tilt:+.1f}° from vertical",
                transform=ax.transAxes, va="top", fontsize=7, color="green")
        if j == 0:
            handles, labels = ax.get_legend_handles_labels()
        # paths over three periods
        ax2 = fig.add_subplot(gs[1, j])
        for m in range(3):
            dx = m * o.advance
            ax2.plot(pts["A"][:, 0] + dx, pts["A"][:, 1], "-", color="k", lw=1.0,
                     label="tiptoe A" if m == 0 else None)
            ax2.plot(pts["G"][:, 0] + dx, pts["G"][:, 1], ":", color="0.45", lw=1.4,
                     label="CoM G" if m == 0 else None)
        zmax = float(pts["G"][:, 1].max())
        x0 = float(pts["G"][0, 0])
        if abs(o.advance) > 0.05:
            ax2.annotate("", xy=(x0 + 1.5 * o.advance, zmax * 1.12), xytext=(x0 + 0.5 * o.advance,
                         zmax * 1.12), arrowprops=dict(arrowstyle="->", lw=1.5))
            ax2.text(x0 + o.advance, zmax * 1.17, "direction of locomotion", ha="center",
                     fontsize=7)
        else:
            ax2.text(x0, zmax * 1.12, "hopping in place", ha="center", fontsize=7)
        ax2.set_ylim(-0.05, zmax * 1.3)
        lo, hi = ax2.get_xlim()
        if hi - lo < 1.5:   # hopping in place: do not stretch a few cm over the panel
            mid = 0.5 * (lo + hi)
            ax2.set_xlim(mid - 0.75, mid + 0.75)
        ax2.set_xlabel(r"$x_\mathrm{A}$, $x_\mathrm{G}$ [m]")
        ax2.set_ylabel(r"$z_\mathrm{A}$, $z_\mathrm{G}$ [m]")
        ax2.set_title(f"case {case}: paths over three periods")
        ax2.legend(loc="lower right", fontsize=7)
        fr = set(frames)
        for i in range(len(o.t)):
            rows.append([case, o.t[i], o.phase[i], *(pts[n][i, c] for n in "ABCDG" for c in (0, 1)),
                         o.q[i, 5], int(i in fr)])
        meta_cases[case] = dict(_orbit_meta(o), tiptoe_com_tilt_at_g2f_deg=tilt,
                                parameters=_params_meta(o.params))
    fig.legend(handles, labels, loc="outside lower center", ncols=len(labels), fontsize=8)
    fig.suptitle("Fig. 4: stable hopping of A (forward), B (in place), C (backward) over one "
                 "period from lift-off (G2F)")
    cols = ["case", "t_s", "phase", "xA_m", "zA_m", "xB_m", "zB_m", "xC_m", "zC_m", "xD_m",
            "zD_m", "xG_m", "zG_m", "theta_r_rad", "drawn_frame"]
    return write_figure(fig, out, "fig4", columns=cols, rows=rows, svg=svg, meta=dict(
        title="Stroboscopic drawing of the leg over one period for A, B, C",
        paper="Fig. 4", source="; ".join(o.source for o in obs.values()),
        cases=meta_cases, notes="t = 0 at lift-off (G2F); frames evenly spaced in time within "
        "flight and stance; tilt: angle of the line A->G from the vertical, positive = G ahead"))


# ---------------------------------------------------------------------- Fig. 5
def fig5(out: Path, *, orbit: OrbitPeriod | None = None, svg: bool = True) -> FigureFiles:
    """The orbit of A in (z_A, theta_r, z_A') and the phase planes of all coordinates."""
    o = orbit or orbit_period("A")
    fig = new_figure(14.0, 6.6)
    gs = fig.add_gridspec(2, 4, width_ratios=[1.7, 1, 1, 1])
    ax3 = fig.add_subplot(gs[:, 0], projection="3d")
    fl = slice(0, o.i_pre + 1)
    st = slice(o.i_post, None)
    cf, cs = "tab:blue", "tab:orange"
    zA, thr, dzA = o.q[:, 1], o.q[:, 5], o.v[:, 1]
    ax3.plot(zA[fl], thr[fl], dzA[fl], color=cf, label="flight")
    ax3.plot(zA[st], thr[st], dzA[st], color=cs, lw=2.0, label="stance (on $\\Sigma_{F2G}$)")
    ax3.plot([zA[o.i_pre], zA[o.i_post]], [thr[o.i_pre], thr[o.i_post]],
             [dzA[o.i_pre], dzA[o.i_post]], ":", color="k", label="F2G impact (jump)")
    ax3.scatter([zA[0]], [thr[0]], [dzA[0]], marker="s", s=40, color="green", label="G2F")
    ax3.scatter([zA[o.i_pre], zA[o.i_post]], [thr[o.i_pre], thr[o.i_post]],
                [dzA[o.i_pre], dzA[o.i_post]], marker="s", s=40, color="red", label="F2G")
    ax3.set_xlabel(r"$z_\mathrm{A}$ [m]")
    ax3.set_ylabel(r"$\theta_r$ [rad]")
    ax3.set_zlabel(r"$\dot z_\mathrm{A}$ [m/s]")
    ax3.set_title("(a) in ($z_A$, $\\theta_r$, $\\dot z_A$)")
    ax3.legend(loc="upper left", fontsize=7)
    for k, (name, unit) in enumerate(_COORDS):
        ax = fig.add_subplot(gs[k // 3, 1 + k % 3])
        x, dx = o.q[:, k], o.v[:, k]
        ax.plot(x[fl], dx[fl], color=cf, lw=1.0)
        ax.plot(x[st], dx[st], color=cs, lw=1.6)
        ax.plot([x[o.i_pre], x[o.i_post]], [dx[o.i_pre], dx[o.i_post]], ":", color="k")
        ax.plot(x[0], dx[0], "s", color="green", ms=5)
        ax.plot([x[o.i_pre], x[o.i_post]], [dx[o.i_pre], dx[o.i_post]], "s", color="red",
                ms=5, mfc="none")
        ax.set_xlabel(f"{_TEX[name]} [{unit}]")
        ax.set_ylabel(f"d{_TEX[name]}/dt [{unit}/s]")
        if k == 0:
            ax.set_title("(b) phase planes (x_A: not periodic,\nthe orbit is relative)",
                         fontsize=8)
    fig.suptitle(f"Fig. 5: relative periodic orbit of {_name(o)} (blue flight, orange stance, "
                 f"squares: G2F green, F2G red, dotted: the impact map)")
    names = [n for n, _ in _COORDS]
    cols = ["t_s", "phase", *(f"{n}_{u}" for n, u in _COORDS),
            *(f"d{n}_{u}_per_s" for n, u in _COORDS)]
    rows = [[o.t[i], o.phase[i], *o.q[i], *o.v[i]] for i in range(len(o.t))]
    jump = (o.v[o.i_post] - o.v[o.i_pre]).tolist()
    return write_figure(fig, out, "fig5", columns=cols, rows=rows, svg=svg, meta=dict(
        title="Orbit of A in (z_A, theta_r, z_A') and the phase plane of every coordinate",
        paper="Fig. 5", **_orbit_meta(o), parameters=_params_meta(o.params),
        f2g_time=o.t_f2g, f2g_velocity_jump=dict(zip(names, jump)),
        notes="t = 0 at G2F; the F2G rows are the pre-impact (last flight) and post-impact "
        "(first stance) samples at the same time; x_A of the stance shifted by one period's "
        "advance"))


# ---------------------------------------------------------------------- Fig. 6
def energies(o: OrbitPeriod):
    """(T, U) [J] at every sample: kinetic (the wheel's spin included) and potential
    (gravity, and the springs unless the reading leaves them out)."""
    from ..leg.body.leg import Leg
    leg = Leg(o.params)
    T = np.array([leg.kinetic_energy(q, v) for q, v in zip(o.q, o.v)])
    U = np.array([leg.potential_energy(q) for q in o.q])
    return T, U


def fig6(out: Path, *, orbit: OrbitPeriod | None = None, svg: bool = True) -> FigureFiles:
    """T, U and T + U over one period of A with the CMSKE T_c marked."""
    o = orbit or orbit_period("A")
    T, U = energies(o)
    E = T + U
    E0 = o.params.control.E0
    Tc = float(T[o.i_pre] - T[o.i_post])
    fig = new_figure(11.0, 4.4)
    axs = fig.subplots(1, 2)
    t = o.t
    for ax, series, title in ((axs[0], ((T, "T (kinetic)", "tab:blue"), (U, "U (potential)",
                                        "tab:green")), "(a) kinetic and potential energy"),
                              (axs[1], ((E, "T + U", "k"),), "(b) total mechanical energy")):
        for y, lab, c in series:
            ax.plot(t[:o.i_pre + 1], y[:o.i_pre + 1], color=c, label=lab)
            ax.plot(t[o.i_post:], y[o.i_post:], color=c)
        ax.axvline(o.t_f2g, color="0.4", ls=":", lw=1.0, label="F2G (impact)")
        ax.axvline(o.period, color="0.2", ls="-.", lw=1.0, label="G2F (end of period)")
        ax.set_xlabel("t [s] (t = 0 at lift-off G2F)")
        ax.set_ylabel("energy [J]")
        ax.set_title(title)
    for ax, y in ((axs[0], T), (axs[1], E)):
        ax.annotate("", xy=(o.t_f2g, y[o.i_post]), xytext=(o.t_f2g, y[o.i_pre]),
                    arrowprops=dict(arrowstyle="->", color="red", lw=1.6))
        ax.text(o.t_f2g - 0.012, 0.5 * (y[o.i_pre] + y[o.i_post]),
                f"$T_c$ = {Tc:.1f} J\n({100 * Tc / T[o.i_pre]:.1f} % of T)", color="red",
                ha="right", va="center", fontsize=8,
                bbox=dict(fc="white", ec="none", alpha=0.85, pad=1.0))
    axs[1].axhline(E0, color="tab:purple", ls="--", lw=0.9, label=f"E0 = {E0:g} J")
    for ax in axs:
        ax.legend(loc="best", fontsize=7)
    fig.suptitle(f"Fig. 6: energy over one period of {_name(o)}; the CMSKE $T_c$ is lost at F2G "
                 "and restored in stance")
    cols = ["t_s", "phase", "T_J", "U_J", "E_J"]
    rows = [[t[i], o.phase[i], T[i], U[i], E[i]] for i in range(len(t))]
    return write_figure(fig, out, "fig6", columns=cols, rows=rows, svg=svg, meta=dict(
        title="T, U and T + U over one period of A with T_c marked", paper="Fig. 6",
        **_orbit_meta(o), parameters=_params_meta(o.params), f2g_time=o.t_f2g,
        cmske_from_energy_drop=Tc, E0=E0,
        notes="T_c here is the drop of T across the impact samples; the hop record's cmske "
        "is (18) evaluated at the touchdown state"))
