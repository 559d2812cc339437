"""A robot's stability map drawn as the paper's Fig. 8 draws the leg's: ``hopleg plot
robot_map --from MAPDIR`` (the ``--out`` store of ``hopleg map --config ROBOT.toml``).

The map is read from the store itself (``spine.json`` and every ``col_NNN.json`` there,
:func:`~..studies.gait_map.load_gait_map`: an interrupted map draws the columns it has).
Every cell of the x-y grid is one orbit: coloured by its spectral radius (blue below 1,
stable; red above, unstable), or grey when no orbit was found there (the spine or the
column did not reach it) or hatched when its column was not computed. Black lines: the
speed (``mean_velocity`` when the step record has it, else ``speed``) interpolated
linearly between the cells' centres; black crosses: the bifurcations the columns located.
Unlike Fig. 8 nothing is interpolated across cells for the stability: a cell is what its
orbit is.
"""

from __future__ import annotations

import importlib
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .common import FigureFiles, PlotError, new_figure, write_figure

__all__ = ["RobotMapData", "load_robot_map", "robot_map_figure", "unit_of"]

#: the units of parameters a robot's map is often drawn over (TOML units)
_UNITS = {"slope_deg": "deg"}


def unit_of(path: str, params=None) -> str:
    """The unit of the dotted parameter ``path`` in TOML units: ``*_deg`` in degrees,
    ``model.mass.*`` in kg, a controller option by its controller module's ``GAINS`` table
    (name -> unit) when it has one; '' when unknown."""
    head, _, name = path.rpartition(".")
    if name in _UNITS or name.endswith("_deg"):
        return _UNITS.get(name, "deg")
    if head == "model.mass":
        return "kg"
    if head in ("controller", "control") and params is not None:
        mod = str(getattr(params.model, "controller", "")).partition(":")[0]
        try:
            gains = getattr(importlib.import_module(mod), "GAINS", None) if mod else None
        except ImportError:
            gains = None
        if isinstance(gains, dict) and name in gains:
            return str(gains[name])
    return ""


@dataclass(frozen=True)
class RobotMapData:
    """A robot's map on its grid: per cell (x, y) its orbit's record, or the reason none."""

    x_path: str
    y_path: str
    x: np.ndarray                         # the x grid
    y: np.ndarray                         # the y grid
    cells: dict                           # (i, j) -> point record (value, stable, ...)
    missing: dict                         # (i, j) -> 'no orbit' / 'not computed'
    bifurcations: tuple[dict, ...]        # with 'x'
    start: tuple[float, float]            # the description's own (x, y)
    identity: dict
    robot: str = ""
    units: tuple[str, str] = ("", "")
    source: str = ""
    ends: tuple[dict, ...] = field(default=())


def _grid(v0, rng):
    from ..analysis import grid_values
    return np.array(grid_values(float(v0), *(float(v) for v in rng)))


def load_robot_map(source: Path, *, config=None, case=None) -> RobotMapData:
    """The map in the store ``source`` (``config`` / ``case``: when given, they must be the
    store's)."""
    from ..errors import InputError
    from ..studies.gait_map import load_gait_map, spine_grid_points
    try:
        m, ident = load_gait_map(Path(source))
    except InputError as e:
        raise PlotError(f"robot_map: {e}") from None
    if config is not None and str(Path(config).resolve()) != ident["config"]:
        raise PlotError(f"robot_map: --config {config} is not the map's description "
                        f"({ident['config']}); allowed: that file, or no --config")
    if case is not None and case != ident.get("case"):
        raise PlotError(f"robot_map: --case {case} is not the map's case "
                        f"({ident.get('case')!r}); allowed: that case, or no --case")
    params, robot = None, Path(ident["config"]).name
    try:
        from ..robot.api import robot_params
        params = robot_params(ident["config"], ident.get("case"), ident.get("overrides"))
        robot = params.model.name
    except (InputError, OSError):
        pass                               # the description moved: its file name will do
    x0 = float(m.spine["start_value"])
    xs = _grid(x0, ident["x_range"])
    y0 = next((float(c["sweep"]["start_value"]) for c in m.columns), math.nan)
    if math.isnan(y0) and params is not None:
        from ..config import get_path
        y0 = float(get_path(params, m.y_path))
    if math.isnan(y0):
        raise PlotError(f"robot_map: {source}: no column computed yet and the description "
                        f"is not readable; allowed: a map with at least one column")
    ys = _grid(y0, ident["y_range"])
    xi = {round(float(v), 9): i for i, v in enumerate(xs)}
    yi = {round(float(v), 9): j for j, v in enumerate(ys)}
    cells, bifs, ends = {}, [], []
    have = {round(c["x"], 9) for c in m.columns}
    reached = {round(float(q["value"]), 9) for q in spine_grid_points(m.spine)}
    for c in m.columns:
        i = xi.get(round(c["x"], 9))
        if i is None:
            continue
        for q in c["sweep"]["points"]:
            j = yi.get(round(float(q["value"]), 9))
            if q["kind"] in ("grid", "start") and j is not None:
                cells.setdefault((i, j), q)
        bifs += [dict(b, x=c["x"]) for b in c["sweep"]["bifurcations"]]
        ends.append(dict(x=c["x"], **c["sweep"]["ends"]))
    missing = {}
    for i, x in enumerate(xs):
        for j in range(len(ys)):
            if (i, j) not in cells:
                k = round(float(x), 9)
                missing[(i, j)] = "not computed" if k in reached and k not in have \
                    else "no orbit"
    units = (unit_of(m.x_path, params), unit_of(m.y_path, params))
    return RobotMapData(m.x_path, m.y_path, xs, ys, cells, missing, tuple(bifs), (x0, y0),
                        ident, robot, units, str(source), tuple(ends))


def _label(path: str, unit: str) -> str:
    return f"{path} [{unit}]" if unit else f"{path} [TOML units]"


def _edges(v: np.ndarray) -> np.ndarray:
    if len(v) == 1:
        return np.array([v[0] - 0.5, v[0] + 0.5])
    mid = 0.5 * (v[1:] + v[:-1])
    return np.concatenate([[2 * v[0] - mid[0]], mid, [2 * v[-1] - mid[-1]]])


def robot_map_figure(out: Path, m: RobotMapData, *, svg: bool = True,
                     name: str = "robot_map") -> FigureFiles:
    """The map's cells (stable / unstable by the spectral radius, no orbit), its speed
    contours and its bifurcations."""
    from matplotlib.colors import TwoSlopeNorm
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    from .studies import SHORT_TYPE
    if not m.cells:
        raise PlotError(f"robot_map: {m.source}: no orbit on the map's grid; allowed: a map "
                        f"with at least one computed orbit")
    nx, ny = len(m.x), len(m.y)
    R = np.full((ny, nx), np.nan)
    V = np.full((ny, nx), np.nan)
    speed_key = "mean_velocity" if any("mean_velocity" in q for q in m.cells.values()) \
        else "speed"
    for (i, j), q in m.cells.items():
        R[j, i] = q["spectral_radius"]
        V[j, i] = q.get(speed_key, math.nan)
    rmin, rmax = float(np.nanmin(R)), float(np.nanmax(R))
    norm = TwoSlopeNorm(vcenter=1.0, vmin=max(0.0, min(0.5, rmin - 0.1)),
                        vmax=max(1.5, rmax + 0.1))
    fig = new_figure(9.5, 6.4)
    ax = fig.add_subplot()
    ax.grid(False)
    xe, ye = _edges(m.x), _edges(m.y)
    mesh = ax.pcolormesh(xe, ye, np.ma.masked_invalid(R), cmap="RdBu_r", norm=norm,
                         edgecolors="white", linewidth=0.6)
    cb = fig.colorbar(mesh, ax=ax, pad=0.01)
    cb.set_label("spectral radius (< 1: stable) [-]")
    cb.ax.axhline(1.0, color="k", lw=1.2)
    for (i, j), why in m.missing.items():
        ax.add_patch(_cell(xe, ye, i, j, "0.86" if why == "no orbit" else "white",
                           hatch=None if why == "no orbit" else "///"))
    annotate = nx * ny <= 150
    for (i, j), q in m.cells.items():
        if annotate:
            below = 0.12 * (ye[j + 1] - ye[j])     # under the centre: the star's place
            ax.text(m.x[i], m.y[j] - below, f"radius {q['spectral_radius']:.3f}\n"
                    f"{'stable' if q['stable'] else 'unstable'}\n{V[j, i]:.2f} m/s",
                    ha="center", va="top", fontsize=7,
                    color="white" if abs(norm(q["spectral_radius"]) - 0.5) > 0.38 else "k")
    contoured = False
    if nx >= 2 and ny >= 2 and np.isfinite(V).sum() >= 4:
        cs = ax.contour(m.x, m.y, np.ma.masked_invalid(V), colors="0.15", linewidths=0.8,
                        linestyles="--")
        if len(cs.levels):
            ax.clabel(cs, fmt="%.2f m/s", fontsize=7)
            contoured = True
    for b in m.bifurcations:
        ax.plot(b["x"], b["value"], "x", color="k", ms=8, mew=1.8, zorder=6)
        ax.annotate(SHORT_TYPE.get(b.get("type", ""), b.get("type", "")),
                    (b["x"], b["value"]), xytext=(5, 3),
                    textcoords="offset points", fontsize=7)
    ax.plot(*m.start, "*", color="gold", mec="k", ms=14, zorder=7)
    ax.set_xlim(xe[0], xe[-1])
    ax.set_ylim(ye[0], ye[-1])
    ax.set_xlabel(_label(m.x_path, m.units[0]))
    ax.set_ylabel(_label(m.y_path, m.units[1]))
    n_st = sum(bool(q["stable"]) for q in m.cells.values())
    ax.set_title(f"{m.robot}: stability map over ({m.x_path}, {m.y_path}), as Fig. 8; "
                 f"{n_st} stable, {len(m.cells) - n_st} unstable, "
                 f"{sum(w == 'no orbit' for w in m.missing.values())} without orbit",
                 fontsize=9)
    handles = [Patch(color=mesh.cmap(norm(0.6)), label="orbit, stable (radius < 1)"),
               Patch(color=mesh.cmap(norm(1.5)), label="orbit, unstable (radius > 1)"),
               Patch(facecolor="0.86", label="no orbit found")]
    if any(w != "no orbit" for w in m.missing.values()):
        handles.append(Patch(facecolor="white", edgecolor="0.3", hatch="///",
                             label="column not computed"))
    if contoured:
        handles.append(Line2D([], [], color="0.15", lw=0.8, ls="--",
                              label=f"{speed_key} [m/s]"))
    if m.bifurcations:
        handles.append(Line2D([], [], color="k", marker="x", ls="", mew=1.8,
                              label="bifurcation (located in its column)"))
    handles.append(Line2D([], [], color="gold", marker="*", mec="k", ls="", ms=11,
                          label="the description's own values"))
    fig.legend(handles=handles, loc="outside lower center", ncols=4, fontsize=7.5)
    cols = ["kind", "x", "y", "stable", "spectral_radius", f"{speed_key}_m_per_s", "period_s",
            "step_length_m", "bifurcation_type"]
    rows = []
    for j in range(ny):
        for i in range(nx):
            q = m.cells.get((i, j))
            if q is None:
                rows.append([m.missing[(i, j)].replace(" ", "_"), m.x[i], m.y[j], "", "", "",
                             "", "", ""])
            else:
                rows.append(["orbit", m.x[i], m.y[j], int(bool(q["stable"])),
                             q["spectral_radius"], V[j, i], q.get("period", math.nan),
                             q.get("step_length", math.nan), ""])
    for b in m.bifurcations:
        rows.append(["bifurcation", b["x"], b["value"], "", "", "", "", "", b.get("type", "")])
    return write_figure(fig, out, name, columns=cols, rows=rows, svg=svg, meta=dict(
        title="a robot's stability map: stable / unstable / no-orbit cells, spectral radius, "
              "speed contours, bifurcations",
        paper="after Fig. 8 (the leg's (E0, K_v) map)", robot=m.robot, source=m.source,
        map=m.identity, x_path=m.x_path, y_path=m.y_path,
        x_unit=m.units[0], y_unit=m.units[1], x_grid=m.x.tolist(), y_grid=m.y.tolist(),
        start=list(m.start), orbits=len(m.cells),
        stable=sum(bool(q["stable"]) for q in m.cells.values()),
        no_orbit=sum(w == "no orbit" for w in m.missing.values()),
        not_computed=sum(w == "not computed" for w in m.missing.values()),
        speed_key=speed_key, column_ends=list(m.ends),
        drawing="one cell per grid orbit, coloured by its spectral radius; speed contours "
                "interpolated linearly between cell centres; x and y in TOML units"))


def _cell(xe, ye, i, j, color, hatch=None):
    from matplotlib.patches import Rectangle
    return Rectangle((xe[i], ye[j]), xe[i + 1] - xe[i], ye[j + 1] - ye[j], facecolor=color,
                     edgecolor="0.3" if hatch else "white", hatch=hatch, lw=0.6)
