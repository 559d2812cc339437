"""Two-parameter stability map (the paper's Figure 8): sweeps in y along a sweep in x.

The *spine* continues the start orbit in ``x`` (e.g. E0) over its grid; from every spine
orbit a *column* continues it in ``y`` (e.g. K_v) over the y grid. Each sweep stores its
points in its own sub-directory (``spine/``, ``col_000/``, ...), so an interrupted map
resumes where it stopped. Per column the map reports the stable y range(s), where the radius
crosses 1, where the mean velocity is zero and where the heel height z_B crosses 0.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from ..params import Params, params_to_dict, replace_path
from .sweep import PointStore, SweepResult, sweep

__all__ = ["MapColumn", "StabilityMap", "stability_map", "render"]


@dataclass(frozen=True)
class MapColumn:
    x: float
    sweep: SweepResult

    def summary(self) -> dict:
        return dict(x=self.x, **self.sweep.summary())


@dataclass(frozen=True)
class StabilityMap:
    x_path: str
    y_path: str
    spine: SweepResult
    columns: tuple[MapColumn, ...]

    def summary(self) -> dict:
        return dict(x_path=self.x_path, y_path=self.y_path, spine=self.spine.summary(),
                    columns=[c.summary() for c in self.columns])

    def points(self) -> list[dict]:
        out = []
        for c in self.columns:
            for pt in c.sweep.points:
                r = {self.x_path: c.x, self.y_path: pt.value, "stable": pt.stable,
                     "spectral_radius": pt.spectral_radius, **pt.indicators}
                out.append(r)
        return out


def stability_map(params: Params, x_path: str, x_grid: tuple[float, float, float],
                  y_path: str, y_grid: tuple[float, float, float], guess, *,
                  out: Path | None = None,
                  progress: Callable[[str], None] | None = None) -> StabilityMap:
    """``x_grid`` and ``y_grid`` are (lo, hi, step); the start parameters must lie inside
    both ranges. ``out``: the directory of the sub-sweeps (resumable)."""
    say = progress or (lambda m: None)

    def store(name, p, path, grid):
        return None if out is None else PointStore(Path(out) / name, p, path, *grid)

    say(f"map: spine in {x_path}")
    spine = sweep(params, x_path, *x_grid, guess, store=store("spine", params, x_path, x_grid),
                  progress=lambda m: say(f"spine: {m}"))
    columns = []
    for k, pt in enumerate(spine.grid_points):
        p = replace_path(params, x_path, pt.value)
        say(f"map: column {k + 1}/{len(spine.grid_points)} at {x_path} = {pt.value:g}")
        col = sweep(p, y_path, *y_grid, np.array(pt.touchdown_state),
                    store=store(f"col_{k:03d}", p, y_path, y_grid),
                    progress=lambda m, x=pt.value: say(f"  {x_path}={x:g}: {m}"))
        columns.append(MapColumn(pt.value, col))
    res = StabilityMap(x_path, y_path, spine, tuple(columns))
    if out is not None:
        f = Path(out) / "map.json"
        tmp = f.with_name(f.name + ".part")
        tmp.write_text(json.dumps(dict(res.summary(), parameters=params_to_dict(params)),
                                  indent=2, default=float) + "\n")
        tmp.replace(f)
    return res


def render(m: StabilityMap) -> str:
    """The map as text: one row per y value (top = largest), one column per x value.
    ``+`` stable forward (v > 0), ``-`` stable backward, ``o`` stable with |v| < 0.05 m/s,
    ``#`` stable and feasible (z_B > 0), ``x`` unstable, blank: no orbit found."""
    ys = sorted({round(pt.value, 9) for c in m.columns for pt in c.sweep.grid_points},
                reverse=True)
    lines = [f"{m.y_path:>10s} | " + " ".join(f"{c.x:>5g}" for c in m.columns)]
    for y in ys:
        cells = []
        for c in m.columns:
            hit = [pt for pt in c.sweep.grid_points if abs(pt.value - y) < 1e-9]
            if not hit:
                cells.append(" ")
                continue
            pt = hit[0]
            v = pt.indicators["mean_velocity"]
            if not pt.stable:
                ch = "x"
            elif pt.indicators["min_ankle_height"] > 0:
                ch = "#"
            else:
                ch = "o" if abs(v) < 0.05 else ("+" if v > 0 else "-")
            cells.append(ch)
        lines.append(f"{y:>10g} | " + " ".join(f"{ch:>5s}" for ch in cells))
    lines.append(f"{'':>10s}   {m.x_path} ->   (+ stable forward, - stable backward, "
                 f"o stable in place, # stable and feasible, x unstable, blank: no orbit)")
    return "\n".join(lines)
