"""A robot's simulation over time: its coordinates, its energy, the ground's force on the
stance contact and the strikes, from ``hopleg plot trajectory --config ROBOT.toml``."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .common import FigureFiles, PlotError, new_figure, write_figure

__all__ = ["robot_trajectory_figure"]


def robot_trajectory_figure(out: Path, params, steps: int, *, svg: bool = True,
                            name: str = "trajectory") -> FigureFiles:
    """``steps`` steps simulated from the gait (else the description's start)."""
    from ..robot.api import walk
    from ..robot.orbit import system_for
    if steps < 1:
        raise PlotError(f"--hops: got {steps}; allowed: an integer >= 1")
    sim = walk(params, steps)
    if len(sim.t) < 2:
        raise PlotError(f"{params.source}: fewer than two samples to plot ({sim.status.value})")
    system = system_for(params)
    b = system.body
    n = b.nq
    angle = b.angle_like()
    energy = np.array([system.energy(x) for x in sim.x])
    fn = np.array([float(b.ground.normal @ system.contact_force(x, m))
                   for x, m in zip(sim.x, sim.modes)])
    strikes = [r["t_strike"] for r in sim.steps]
    fig = new_figure(10.0, 8.0)
    axs = fig.subplots(4, 1, sharex=True)
    t = sim.t
    for k, nm in enumerate(b.joint_names):
        axs[0 if not angle[k] else 1].plot(t, sim.x[:, k], label=nm)
    axs[0].set_ylabel("position [m]")
    axs[1].set_ylabel("angle [rad]")
    axs[2].plot(t, energy, color="k", label="E = T + U")
    axs[2].set_ylabel("energy [J]")
    axs[3].plot(t, fn, label="normal force on the stance contact (> 0: pushing; 0 in "
                             "flight)")
    axs[3].set_ylabel("force [N]")
    axs[3].set_xlabel("t [s]")
    for ax in axs:
        for ts in strikes:
            ax.axvline(ts, color="tab:red", lw=0.6, alpha=0.6)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="upper right", fontsize=7, ncols=4)
    axs[0].set_title(f"{params.model.name}: {len(sim.steps)} steps ({sim.status.value}); red: "
                     f"strikes", fontsize=8)
    names = b.joint_names
    cols = ["t_s", *names, *(f"d{k}" for k in names), "energy_J", "normal_force_N"]
    rows = [[t[i], *sim.x[i, :n], *sim.x[i, n:], energy[i], fn[i]] for i in range(len(t))]
    units = {nm: ("rad" if angle[k] else "m") for k, nm in enumerate(names)}
    return write_figure(fig, out, name, columns=cols, rows=rows, svg=svg, meta=dict(
        title="a robot's coordinates, energy and contact force over time",
        robot=params.model.name, source=params.source, steps=len(sim.steps),
        status=sim.status.value, strikes=strikes, units=units,
        slope_deg=float(np.degrees(params.ground.slope))))
