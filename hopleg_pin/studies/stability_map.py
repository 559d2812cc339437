"""Two-parameter stability map (the paper's Figure 8): sweeps in y along a sweep in x.

The *spine* continues the start orbit in ``x`` (e.g. E0) over its grid; from every spine
orbit a *column* continues it in ``y`` (e.g. K_v) over the y grid. The spine's two
directions, then the two directions of every column, are tasks of :mod:`.parallel` (in this
process, in worker processes or on a Dask cluster: the same tasks, the same map). Each sweep
stores its points in its own sub-directory (``spine/``, ``col_000/``, ..., each with the
``up/`` and ``down/`` stores of its tasks), so an interrupted map resumes where it stopped.
Per column the map reports the stable y ranges, where the radius crosses 1, where the mean
velocity is zero and where the heel height z_B crosses 0.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from ..config import replace_path
from ..leg.params import Params, params_to_dict
from ..files import write_atomic
from .continuation import get_path
from .parallel import (Progress, SerialRunner, SweepSpec, _Poller, _Scratch, _sweep_in,
                       grid_size, sweeps_as_tasks)
from .sweep import SweepResult, ranges_where

__all__ = ["MapColumn", "StabilityMap", "stability_map", "render", "stable_ranges"]


def stable_ranges(points) -> list[list[float]]:
    """The parameter values with a stable orbit, as sorted disjoint [lo, hi] ranges
    (``points`` in branch order; see :func:`.sweep.ranges_where`)."""
    return ranges_where(points, lambda pt: pt.stable)


@dataclass(frozen=True)
class MapColumn:
    x: float
    sweep: SweepResult

    def summary(self) -> dict:
        return dict(x=self.x, **self.sweep.summary(),
                    stable_ranges=stable_ranges(self.sweep.points))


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
        """The orbits at the grid values (the extra points of each column's walk aside)."""
        out = []
        for c in self.columns:
            for pt in c.sweep.grid_points:
                r = {self.x_path: c.x, self.y_path: pt.value, "stable": pt.stable,
                     "feasible": pt.feasible, "spectral_radius": pt.spectral_radius,
                     **pt.indicators}
                out.append(r)
        return out


def stability_map(params: Params, x_path: str, x_grid: tuple[float, float, float],
                  y_path: str, y_grid: tuple[float, float, float], guess, *,
                  out: Path | None = None, runner=None,
                  progress: Callable[[str], None] | None = None,
                  counts: Callable[[Progress], None] | None = None,
                  interval: float = 0.5) -> StabilityMap:
    """``x_grid`` and ``y_grid`` are (lo, hi, step); the start parameters must lie inside
    both ranges. ``out``: the directory of the sub-sweeps (resumable); ``runner``: where the
    tasks run (default: this process, see :func:`~.parallel.make_runner`); ``progress``:
    text messages (and the sweeps' own messages when they run in this process);
    ``counts``: :class:`~.parallel.Progress` from a background thread."""
    say = progress or (lambda m: None)
    runner = runner or SerialRunner(say)
    poller = _Poller(counts, interval)
    with _Scratch(out, runner) as scratch, poller:
        root = scratch.root
        n_y = _grid_points(params, y_path, y_grid)
        n_x = _grid_points(params, x_path, x_grid)
        poller.stage, poller.extra_total = "spine", n_x * n_y
        say(f"map: spine in {x_path} ({runner.description})")
        # a map's answer is its stable ranges: its walks locate the stability changes, the
        # folds and only the event changes across which the stability differs
        spine = _sweep_in(runner, params, x_path, *x_grid, guess,
                          None if root is None else root / "spine", "spine", poller,
                          event_changes="stability")
        specs = []
        for k, pt in enumerate(spine.grid_points):
            p = replace_path(params, x_path, pt.value)
            specs.append(SweepSpec(f"col_{k:03d}", p, y_path, *map(float, y_grid),
                                   tuple(pt.touchdown_state),
                                   None if root is None else root / f"col_{k:03d}",
                                   event_changes="stability"))
        poller.stage = "columns"
        poller.extra_total = 0 if root is not None else len(specs) * n_y
        say(f"map: {len(specs)} columns in {y_path}, each as its two directions")

        def finished(spec, res):
            say(f"map: {spec.name} at {x_path} = {get_path(spec.params, x_path):g}: "
                f"{len(res.points)} orbits, stable {y_path} in {stable_ranges(res.points)}")

        cols = sweeps_as_tasks(runner, specs, poller, on_sweep=finished)
        columns = tuple(MapColumn(pt.value, c) for pt, c in zip(spine.grid_points, cols))
    res = StabilityMap(x_path, y_path, spine, columns)
    if out is not None:
        write_atomic(Path(out) / "map.json",
                     json.dumps(dict(res.summary(), parameters=params_to_dict(params)),
                                indent=2, default=float) + "\n")
    return res


def _grid_points(params: Params, path: str, grid) -> int:
    return grid_size(float(get_path(params, path)), *grid)


def render(m: StabilityMap) -> str:
    """The map as text: one row per y value (top = largest), one column per x value.
    ``+`` stable forward (v > 0), ``-`` stable backward, ``o`` stable with |v| < 0.05 m/s,
    ``#`` stable and feasible (min z_B > 0, :mod:`hopleg_pin.leg.feasibility`), ``x``
    unstable, blank: no orbit found."""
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
            elif pt.feasible:
                ch = "#"
            else:
                ch = "o" if abs(v) < 0.05 else ("+" if v > 0 else "-")
            cells.append(ch)
        lines.append(f"{y:>10g} | " + " ".join(f"{ch:>5s}" for ch in cells))
    lines.append(f"{'':>10s}   {m.x_path} ->   (+ stable forward, - stable backward, "
                 f"o stable in place, # stable and feasible, x unstable, blank: no orbit)")
    return "\n".join(lines)
