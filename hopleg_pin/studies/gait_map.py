"""A robot description's stability map in two parameters, as the leg's (the paper's Fig. 8):
the *spine* continues the gait in x over its grid (:func:`~..robot.sweep.sweep_gait`), and
from every spine orbit on the grid a *column* continues it in y over the y grid, going on
past its bifurcations and locating them.

The spine, then the columns, are tasks (:class:`~.parallel.CallTask`: this process, worker
processes or a Dask cluster, the same map; the spine on a pool, so that the workers are up
before the map writes its first file and an interrupt finds them running). A task carries the description's file, case and
``--set`` overrides rather than the parsed parameters, so that every worker reads the robot
as the command line did. With ``out`` the spine and every column are written as they finish
(``spine.json``, ``col_NNN.json``, each with the map's identity), so an interrupted map
resumes from the columns it has; a directory of another map is refused before any work.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Mapping

from ..errors import InputError
from ..files import write_atomic
from ..config import get_path, replace_path
from ..robot.api import robot_params
from .parallel import CallTask, SerialRunner, run_tasks
from .sweep import ranges_where

__all__ = ["GaitMap", "gait_map", "render_gait_map", "check_map_dir", "load_gait_map",
           "spine_grid_points"]


def _column(config, case, overrides, x_path, x, y_path, y_range, state) -> dict:
    """One column of the map (a task: module level, picklable arguments)."""
    from ..robot.sweep import sweep_gait
    p = replace_path(robot_params(config, case, overrides), x_path, x)
    return sweep_gait(p, y_path, *y_range, state).summary()


def _spine(config, case, overrides, x_path, x_range, guess) -> dict:
    """The map's x sweep (a task like the columns: on a pool the workers are up and
    working before the first file of the map is written)."""
    from ..robot.sweep import sweep_gait
    return sweep_gait(robot_params(config, case, overrides), x_path, *x_range,
                      guess).summary()


def _summary_points(summary: dict):
    """A sweep summary's points as objects with ``value`` and ``stable`` (branch order)."""
    return [_P(q["value"], q["stable"], q.get("feasible")) for q in summary["points"]]


@dataclass(frozen=True)
class _P:
    value: float
    stable: bool
    feasible: bool | None = None     # None: the description names no rule


@dataclass(frozen=True)
class GaitMap:
    x_path: str
    y_path: str
    spine: dict                       # the x sweep's summary
    columns: tuple[dict, ...]         # per spine orbit on the grid: x and its y sweep

    def summary(self) -> dict:
        cols = []
        for c in self.columns:
            s = c["sweep"]
            pts = _summary_points(s)
            cols.append(dict(x=c["x"], stable_ranges=ranges_where(pts, lambda q: q.stable),
                             feasible_stable_ranges=ranges_where(
                                 pts, lambda q: q.stable and q.feasible is True),
                             feasibility_limits=s.get("feasibility_limits", []),
                             bifurcations=s["bifurcations"], ends=s["ends"],
                             points=s["points"]))
        return dict(x_path=self.x_path, y_path=self.y_path, spine=self.spine, columns=cols)


def _identity(config, case, overrides, x_path, x_range, y_path, y_range) -> dict:
    return dict(kind="gait_map", config=str(Path(config).resolve()), case=case,
                overrides=dict(overrides or {}), x_path=x_path, x_range=list(x_range),
                y_path=y_path, y_range=list(y_range))


def _stored(path: Path, identity: dict):
    """The stored result at ``path`` of this map (None: not there yet)."""
    if not path.is_file():
        return None
    try:
        rec = json.loads(path.read_text())
    except (OSError, ValueError):
        return None                   # half a file cannot be: writes are atomic; recompute
    theirs = rec.get("map") if isinstance(rec, dict) else None
    if theirs != identity:
        diff = [f"{k} {theirs.get(k)!r} here, {v!r} asked" for k, v in identity.items()
                if theirs.get(k) != v] if isinstance(theirs, dict) else ["not a map's file"]
        raise InputError(f"--out: {str(path.parent)!r} holds another map ({path.name}: "
                         f"{'; '.join(diff)}); allowed: the same command to resume it, or a "
                         f"new directory")
    return rec["result"]


def check_map_dir(out: Path | None, config, case, overrides, x_path, x_range, y_path,
                  y_range) -> None:
    """Refuse a directory that holds another map's files (before any work)."""
    if out is None:
        return
    ident = _identity(config, case, overrides, x_path, x_range, y_path, y_range)
    for f in sorted(out.glob("*.json")):
        if f.name == "spine.json" or f.name.startswith("col_"):
            _stored(f, ident)


def _store(path: Path, identity: dict, result: dict) -> None:
    write_atomic(path, json.dumps(dict(map=identity, result=result)))


def spine_grid_points(spine: dict) -> list[dict]:
    """The spine's orbits on the x grid, one per grid value (a folded spine has two
    sheets: the first), ascending: column i of the map starts from the i-th."""
    seen, pts = set(), []
    for q in spine["points"]:
        if q["kind"] not in ("grid", "start"):
            continue
        key = round(q["value"], 9)
        if key not in seen:
            seen.add(key)
            pts.append(q)
    return sorted(pts, key=lambda q: q["value"])


def load_gait_map(path: Path) -> tuple[GaitMap, dict]:
    """The map stored in ``path`` by :func:`gait_map` (``spine.json`` and the
    ``col_NNN.json`` it has: an interrupted map gives the columns it finished) and its
    identity (config, case, overrides, x/y paths and ranges)."""
    path = Path(path)
    f = path / "spine.json"
    try:
        rec = json.loads(f.read_text())
        ident, spine = rec["map"], rec["result"]
        if ident.get("kind") != "gait_map":
            raise KeyError("map.kind")
    except OSError:
        raise InputError(f"--from: {str(path)!r} holds no spine.json; allowed: the --out "
                         f"directory of hopleg map --config ROBOT.toml") from None
    except (ValueError, KeyError, TypeError, AttributeError) as e:
        raise InputError(f"--from: {str(f)!r} is not a robot map's spine ({type(e).__name__}: "
                         f"{e}); allowed: the --out directory of hopleg map --config "
                         f"ROBOT.toml") from None
    cols = []
    for i, q in enumerate(spine_grid_points(spine)):
        got = _stored(path / f"col_{i:03d}.json", ident)
        if got is not None:
            cols.append(dict(x=float(q["value"]), sweep=got))
    return GaitMap(ident["x_path"], ident["y_path"], spine, tuple(cols)), ident


def gait_map(config: str, case: str | None, overrides: Mapping[str, float] | None,
             x_path: str, x_range, y_path: str, y_range, guess, *, out: Path | None = None,
             runner=None, progress: Callable[[str], None] | None = None,
             counts: Callable[[int, int], None] | None = None) -> GaitMap:
    """The map over the grids ``x_range`` = (lo, hi, step) and ``y_range`` from the gait
    through ``guess`` (a pre-strike state at the description's own x and y, which lie in
    the ranges); ``counts(done, total)`` counts orbits on the grids."""
    from ..analysis import grid_values
    say = progress or (lambda m: None)
    runner = runner or SerialRunner()
    p = robot_params(config, case, overrides)
    ident = _identity(config, case, overrides, x_path, x_range, y_path, y_range)
    nx = len(grid_values(get_path(p, x_path), *x_range))
    ny = len(grid_values(get_path(p, y_path), *y_range))
    total, done = nx + nx * ny, [0]

    def tick(k):
        done[0] += k
        if counts is not None:
            counts(min(done[0], total), total)

    spine = _stored(out / "spine.json", ident) if out is not None else None
    if spine is None:
        say(f"map: the spine, {x_path} over {nx} values")
        spine = run_tasks(runner, [CallTask("spine", _spine, (
            ident["config"], case, dict(overrides or {}), x_path, tuple(x_range),
            tuple(float(v) for v in guess)))])["spine"].result
        if out is not None:
            _store(out / "spine.json", ident, spine)
    else:
        say(f"map: the spine from {out / 'spine.json'}")
    tick(nx)
    spine_pts = spine_grid_points(spine)
    columns: dict[int, dict] = {}
    tasks = []
    for i, q in enumerate(spine_pts):
        got = _stored(out / f"col_{i:03d}.json", ident) if out is not None else None
        if got is not None:
            columns[i] = got
            tick(ny)
            continue
        tasks.append(CallTask(f"col_{i:03d}", _column,
                              (ident["config"], case, dict(overrides or {}), x_path,
                               float(q["value"]), y_path, tuple(y_range),
                               tuple(q["state"]))))
    if len(columns):
        say(f"map: {len(columns)} of {len(spine_pts)} columns from {out}")

    def finished(rec):
        i = int(rec.name.split("_")[1])
        columns[i] = rec.result
        if out is not None:
            _store(out / f"col_{i:03d}.json", ident, rec.result)
        tick(ny)
        q = spine_pts[i]
        say(f"map: {x_path} = {q['value']:g}: {len(rec.result['points'])} orbits, "
            f"{len(rec.result['bifurcations'])} bifurcations ({rec.seconds:.1f} s)")
    run_tasks(runner, tasks, on_record=finished)
    cols = tuple(dict(x=float(spine_pts[i]["value"]), sweep=columns[i])
                 for i in sorted(columns))
    return GaitMap(x_path, y_path, spine, cols)


def render_gait_map(m: GaitMap) -> str:
    """The map as text: one row per y grid value (top = largest), one column per x value;
    ``#`` stable and feasible (the description's ``model.feasible``), ``o`` stable, ``x``
    unstable, blank: no gait found there."""
    pts = {}
    for c in m.columns:
        for q in c["sweep"]["points"]:
            if q["kind"] in ("grid", "start"):
                mark = ("#" if q.get("feasible") else "o") if q["stable"] else "x"
                pts.setdefault((c["x"], round(q["value"], 9)), mark)
    ys = sorted({y for _, y in pts}, reverse=True)
    xs = [c["x"] for c in m.columns]
    lines = [f"{m.y_path:>18s} | " + " ".join(f"{x:>6g}" for x in xs)]
    for y in ys:
        cells = [pts.get((x, y), " ") for x in xs]
        lines.append(f"{y:>18g} | " + " ".join(f"{ch:>6s}" for ch in cells))
    lines.append(f"{'':>18s}   {m.x_path} ->   (# stable and feasible, o stable, x unstable, "
                 f"blank: no gait)")
    return "\n".join(lines)
