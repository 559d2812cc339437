"""A simulation over time: the coordinates q, the energy, the contact force and the phase,
from a run (``simulate()``) or from the trajectory file ``hopleg simulate --out`` wrote
(``trajectory.csv`` or ``.npz``, with ``run.json`` beside it for the parameters)."""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .common import FigureFiles, PlotError, new_figure, write_figure

__all__ = ["TrajectoryData", "load_trajectory", "simulated_trajectory", "trajectory_figure"]

_Q = ("xA", "zA", "th1", "th12", "th23", "thr")


@dataclass(frozen=True)
class TrajectoryData:
    t: np.ndarray            # s
    q: np.ndarray            # (N, 6) paper coordinates
    v: np.ndarray            # (N, 6)
    energy: np.ndarray       # J
    force: np.ndarray        # (N, 2) [F_x, F_z] N, NaN in flight
    phase: np.ndarray        # 'flight' / 'stance'
    E0: float | None
    source: str
    parameters: dict


def load_trajectory(path: Path) -> TrajectoryData:
    """Read a trajectory file of ``hopleg simulate --out`` (CSV or NPZ; a directory: its
    trajectory.csv / trajectory.npz)."""
    f = Path(path)
    if f.is_dir():
        cands = [f / "trajectory.csv", f / "trajectory.npz", f / "orbit_trajectory.csv"]
        hit = [c for c in cands if c.is_file()]
        if not hit:
            raise PlotError(f"--from {f}: no trajectory.csv or trajectory.npz; allowed: a "
                            f"directory written by hopleg simulate --out")
        f = hit[0]
    if not f.is_file():
        raise PlotError(f"--from {f}: no such file; allowed: a trajectory.csv or .npz of "
                        f"hopleg simulate --out")
    try:
        if f.suffix == ".npz":
            with np.load(f, allow_pickle=False) as d:
                t, q, v = d["t"], d["q"], d["v"]
                energy, force, phase = d["energy"], d["contact_force"], d["phase"].astype(str)
        else:
            with f.open(newline="") as fh:
                rows = list(csv.DictReader(fh))
            if not rows or "phase" not in rows[0] or "t" not in rows[0]:
                raise KeyError("t, phase")
            num = lambda k: np.array([float(r[k]) for r in rows])   # noqa: E731
            t = num("t")
            q = np.column_stack([num(k) for k in _Q])
            v = np.column_stack([num("d" + k) for k in _Q])
            energy = num("energy")
            force = np.column_stack([num("Fx"), num("Fz")])
            phase = np.array([r["phase"] for r in rows])
    except (KeyError, ValueError, OSError, UnicodeDecodeError, csv.Error) as e:
        raise PlotError(f"--from {f}: not a trajectory of hopleg simulate --out ({type(e).__name__}: "
                        f"{e}); allowed: trajectory.csv or trajectory.npz") from None
    params, E0 = {}, None
    run = f.parent / "run.json"
    if run.is_file():
        try:
            params = json.loads(run.read_text()).get("parameters", {}) or {}
            E0 = float(params["control"]["E0"])
        except (ValueError, KeyError, TypeError):
            params, E0 = {}, None
    return TrajectoryData(t, q, v, energy, force, phase, E0, str(f), params)


def simulated_trajectory(params, hops: int, case: str | None = None) -> TrajectoryData:
    """Simulate ``hops`` hops from the default start of ``hopleg simulate`` (the orbit's
    touchdown state where the start policy finds one, else the standing start)."""
    from ..api import simulate
    from ..leg.params import params_to_dict
    if hops < 1:
        raise PlotError(f"--hops: got {hops}; allowed: an integer >= 1")
    res = simulate(params, hops=hops)
    tr = res.trajectory
    note = f"simulate({'case ' + case + ', ' if case else ''}hops={hops}): {res.status.value}"
    if res.message:
        note += f" ({res.message})"
    return TrajectoryData(tr.t, tr.q, tr.v, tr.energy, tr.contact_force, tr.phase,
                          params.control.E0, note, params_to_dict(params))


def _stance_spans(t, phase):
    st = phase == "stance"
    spans, i = [], 0
    while i < len(t):
        if st[i]:
            j = i
            while j + 1 < len(t) and st[j + 1]:
                j += 1
            spans.append((t[i], t[j]))
            i = j + 1
        else:
            i += 1
    return spans


def trajectory_figure(out: Path, tr: TrajectoryData, *, name: str = "trajectory",
                      svg: bool = True) -> FigureFiles:
    """q, energy, contact force and phase over time (stance shaded in every panel)."""
    if len(tr.t) < 2:
        raise PlotError(f"{tr.source}: fewer than two samples to plot")
    fig = new_figure(10.0, 9.0)
    axs = fig.subplots(5, 1, sharex=True, height_ratios=[1.2, 1.6, 1.2, 1.2, 0.45])
    t = tr.t
    for k, lab in ((0, r"$x_A$"), (1, r"$z_A$")):
        axs[0].plot(t, tr.q[:, k], label=lab)
    axs[0].set_ylabel("position [m]")
    for k, lab in ((2, r"$\theta_1$"), (3, r"$\theta_{12}$"), (4, r"$\theta_{23}$"),
                   (5, r"$\theta_r$")):
        axs[1].plot(t, tr.q[:, k], label=lab)
    axs[1].set_ylabel("angle [rad]")
    axs[2].plot(t, tr.energy, color="k", label="E = T + U")
    if tr.E0 is not None:
        axs[2].axhline(tr.E0, color="tab:purple", ls="--", lw=0.9, label=f"E0 = {tr.E0:g} J")
    axs[2].set_ylabel("energy [J]")
    axs[3].plot(t, tr.force[:, 0], label=r"$F_x$")
    axs[3].plot(t, tr.force[:, 1], label=r"$F_z$ (> 0: pushing)")
    axs[3].set_ylabel("contact force [N]")
    stance = (tr.phase == "stance").astype(float)
    axs[4].fill_between(t, 0, stance, step="post", color="0.5")
    axs[4].set_yticks([0, 1], ["flight", "stance"])
    axs[4].set_ylim(-0.1, 1.1)
    axs[4].set_ylabel("phase [-]")
    axs[4].set_xlabel("t [s]")
    for ax in axs[:4]:
        for a, b in _stance_spans(t, tr.phase):
            ax.axvspan(a, b, color="0.85", lw=0)
        ax.legend(loc="upper right", fontsize=7, ncols=4)
    axs[0].set_title(f"simulation over time (shaded: stance) — {tr.source}", fontsize=8)
    cols = ["t_s", "phase", *(f"{k}" for k in _Q), *(f"d{k}" for k in _Q), "energy_J",
            "Fx_N", "Fz_N"]
    rows = [[t[i], tr.phase[i], *tr.q[i], *tr.v[i], tr.energy[i], *tr.force[i]]
            for i in range(len(t))]
    return write_figure(fig, out, name, columns=cols, rows=rows, svg=svg, meta=dict(
        title="q, energy, contact force and phase over time", source=tr.source, E0=tr.E0,
        samples=len(t), duration=float(t[-1] - t[0]),
        units=dict(xA="m", zA="m", th1="rad", th12="rad", th23="rad", thr="rad"),
        parameters=tr.parameters))
