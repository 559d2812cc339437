"""The studies the figures are drawn from: read from the stores ``hopleg sweep`` and
``hopleg map`` write (or their copies in ``docs/studies``), or computed into such stores
(resumable: a rerun continues where an interrupted one stopped).

Two stored layouts are read:

- a sweep store directory ``DIR/points.csv`` (+ ``result.json``, ``sweep.json``), or the
  flat copy ``NAME.csv`` + ``NAME.json`` (``docs/studies/kv_sweep_case_A.*``);
- a map store directory ``DIR/map.json`` + ``DIR/col_NNN/points.csv``, or the flat copy
  ``NAME.csv`` (one row per orbit with both parameters) + ``NAME.json`` (the summary).

A JSON record ``NAME.json`` holds a study beyond the paper that is no sweep (an orbit of
``hopleg orbit --json``, the slip study, a slope-limit continuation; an unfinished
continuation as ``NAME.partial.jsonl``).

Stability limits come from the sweep summary's ``bifurcations`` (value, type, multipliers:
the located ones) when present, else from ``stability_boundaries`` (the spectral radius
interpolated linearly to 1 between neighbouring points).
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from ..files import write_atomic
from .common import PlotError

__all__ = ["Limit", "SweepData", "MapData", "STUDIES", "load_sweep", "load_map",
           "load_record", "find_study", "compute_study", "get_study"]

#: the default studies: the paper's Figs. 7-10 (the commands docs/paper-comparison.md names)
STUDIES = {
    "kv_sweep_case_A": dict(kind="sweep", case="A", path="control.Kv", grid=(-2.0, 2.0, 0.05)),
    "e0_sweep_case_A": dict(kind="sweep", case="A", path="control.E0",
                            grid=(400.0, 2000.0, 50.0)),
    "e0_sweep_case_B": dict(kind="sweep", case="B", path="control.E0",
                            grid=(400.0, 2000.0, 50.0)),
    "map_E0_Kv": dict(kind="map", case="B", x=("control.E0", (500.0, 1500.0, 100.0)),
                      y=("control.Kv", (-2.0, 2.0, 0.1))),
    # beyond the paper (docs/beyond.md): the slope sweep of A, the slip study, the heel orbits
    "slope_sweep_case_A": dict(kind="sweep", case="A", path="ground.slope_deg",
                               grid=(-10.0, 10.0, 1.0)),
    "slope_limit_up_case_A": dict(kind="json", computed_by="scripts/slope_limits.py"),
    "slope_limit_down_case_A": dict(kind="json", computed_by="scripts/slope_limits.py"),
    "slip_cases": dict(kind="json", computed_by="slip"),
    **{f"orbit_case_{c}": dict(kind="json", case=c, heel=False, computed_by="orbit")
       for c in "ABC"},
    **{f"heel_orbit_case_{c}": dict(kind="json", case=c, heel=True, computed_by="orbit")
       for c in "ABC"},
}


#: bifurcation types of the walker that do not change stability (drawn, but not as limits)
NOT_STABILITY = frozenset({"event_change"})
#: the bifurcation types as labels and tables print them
SHORT_TYPE = {"fold": "fold", "period_doubling": "PD", "neimark_sacker": "NS",
              "branch_fold": "branch fold", "event_change": "event change"}


@dataclass(frozen=True)
class Limit:
    """A stability limit (or another located bifurcation) of a sweep: the parameter value,
    what happens there and how it was found (``located`` / ``bracketed``: by the walker's
    bifurcation search, from the sweep's ``bifurcations``; ``interpolated``: the spectral
    radius interpolated to 1 between two points, from ``stability_boundaries``)."""

    value: float
    type: str
    origin: str
    multipliers: tuple = ()

    @property
    def from_bifurcations(self) -> bool:
        return self.origin != "interpolated"

    @property
    def changes_stability(self) -> bool:
        return self.type not in NOT_STABILITY


@dataclass(frozen=True)
class SweepData:
    """A one-parameter study: per orbit the parameter value, stability, spectral radius and
    indicators (SI units; ``theta_r_range_deg`` in degrees), in branch order (see
    :func:`branch_order`; sorted by value when the branch does not fold)."""

    path: str
    values: np.ndarray
    stable: np.ndarray
    radius: np.ndarray
    indicators: dict
    limits: tuple[Limit, ...]
    zero_velocity: tuple[float, ...] = ()
    feasibility_boundaries: tuple[float, ...] = ()
    start_value: float = math.nan
    source: str = ""
    parameters: dict = field(default_factory=dict)
    ends: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.values)

    def col(self, name: str) -> np.ndarray:
        if name not in self.indicators:
            raise PlotError(f"{self.source}: no column {name!r}; allowed: "
                            f"{', '.join(sorted(self.indicators))}")
        return self.indicators[name]


@dataclass(frozen=True)
class MapData:
    """A two-parameter map: one y-sweep per x value."""

    x_path: str
    y_path: str
    columns: tuple[tuple[float, SweepData], ...]
    source: str = ""
    parameters: dict = field(default_factory=dict)


# ------------------------------------------------------------------ reading
def limits_of(summary: dict) -> tuple[Limit, ...]:
    """The stability limits of a sweep summary: ``bifurcations`` when present, else
    ``stability_boundaries``."""
    bif = summary.get("bifurcations")
    if isinstance(bif, list):
        out = []
        for b in bif:
            try:
                out.append(Limit(float(b["value"]), str(b.get("type", "bifurcation")),
                                 "located" if b.get("located", True) else "bracketed",
                                 tuple(_multiplier(m) for m in b.get("multipliers") or ())))
            except (KeyError, TypeError, ValueError):
                raise PlotError(f"bifurcations: entry {b!r} has no numeric 'value'; allowed: "
                                f"{{'value': float, 'type': str, 'multipliers': list}}") \
                    from None
        return tuple(sorted(out, key=lambda lim: lim.value))
    return tuple(Limit(float(v), "radius = 1", "interpolated")
                 for v in summary.get("stability_boundaries") or ())


def _multiplier(m):
    if isinstance(m, (list, tuple)) and len(m) == 2:
        return complex(float(m[0]), float(m[1]))
    if isinstance(m, dict):
        return complex(float(m.get("re", m.get("real", 0.0))),
                       float(m.get("im", m.get("imag", 0.0))))
    return complex(m)


def _read_rows(path: Path) -> list[dict]:
    try:
        with path.open(newline="") as fh:
            rows = list(csv.DictReader(fh))
    except OSError as e:
        raise PlotError(f"{path}: cannot read ({e.strerror})") from None
    except (UnicodeDecodeError, csv.Error) as e:
        raise PlotError(f"{path}: not a CSV study file ({e})") from None
    return rows


def _read_json(path: Path) -> dict:
    try:
        d = json.loads(path.read_text())
    except OSError as e:
        raise PlotError(f"{path}: cannot read ({e.strerror})") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as e:
        raise PlotError(f"{path}: not a JSON study summary ({e})") from None
    if not isinstance(d, dict):
        raise PlotError(f"{path}: not a JSON study summary (an object expected)")
    return d


def _sweep_from_rows(rows: list[dict], value_key: str, summary: dict, source: str,
                     path: str | None = None) -> SweepData:
    from ..studies.sweep import INDICATORS, crossings
    need = ["stable", "spectral_radius", "mean_velocity"]
    if not rows:
        raise PlotError(f"{source}: no orbits in the study")
    missing = [k for k in [value_key, *need] if k not in rows[0]]
    if missing:
        raise PlotError(f"{source}: column {missing[0]!r} missing; allowed: a points.csv "
                        f"written by hopleg sweep (columns value, stable, spectral_radius, "
                        f"{', '.join(INDICATORS)})")
    try:
        rows = branch_order([r for r in rows if r.get(value_key) not in (None, "")],
                             value_key)
        values = np.array([float(r[value_key]) for r in rows])
        stable = np.array([bool(int(float(r["stable"]))) for r in rows])
        radius = np.array([float(r["spectral_radius"]) for r in rows])
        ind = {k: np.array([float(r[k]) for r in rows]) for k in INDICATORS if k in rows[0]}
    except (TypeError, ValueError) as e:
        raise PlotError(f"{source}: a row is not numeric ({e})") from None
    lim = limits_of(summary) if summary else tuple(
        Limit(v, "radius = 1", "interpolated") for v in crossings(list(values),
                                                                  list(radius - 1.0)))
    zv = summary.get("zero_velocity") if summary else None
    fb = summary.get("feasibility_boundaries") if summary else None
    if zv is None:
        zv = crossings(list(values), list(ind["mean_velocity"]))
    if fb is None and "min_ankle_height" in ind:
        fb = crossings(list(values), list(ind["min_ankle_height"]))
    return SweepData(path or summary.get("path", value_key), values, stable, radius, ind, lim,
                     tuple(float(v) for v in zv), tuple(float(v) for v in fb or ()),
                     float(summary.get("start_value", math.nan)) if summary else math.nan,
                     source, summary.get("parameters", {}) if summary else {},
                     summary.get("ends", {}) if summary else {})


def branch_order(rows: list[dict], value_key: str) -> list[dict]:
    """Rows along the branch: with a ``direction`` column (+1 up, -1 down, 0 the start; each
    direction in walk order, as a sweep store appends them) the down walk reversed, the
    start, the up walk, so that a branch folding back in the parameter stays one curve;
    without it, sorted by the parameter value."""
    if rows and "direction" in rows[0] and all(r.get("direction") not in (None, "")
                                               for r in rows):
        d = [int(float(r["direction"])) for r in rows]
        down = [r for r, k in zip(rows, d) if k < 0]
        return down[::-1] + [r for r, k in zip(rows, d) if k == 0] + \
            [r for r, k in zip(rows, d) if k > 0]
    return sorted(rows, key=lambda r: float(r[value_key]))


def find_study(directory: Path, name: str) -> Path | None:
    """Where ``name`` lives in ``directory``: the flat ``NAME.csv``, a store ``NAME/``, or
    ``directory`` itself when it is a store of the right kind; None if nowhere."""
    d = Path(directory)
    kind = STUDIES.get(name, {}).get("kind", "sweep")
    if kind == "json":
        for f in (d / f"{name}.json", d / f"{name}.partial.jsonl"):
            if f.is_file():
                return f
        return None
    if (d / f"{name}.csv").is_file():
        return d / name
    sub = d / name
    if (sub / "points.csv").is_file() or (sub / "map.json").is_file():
        return sub
    if kind == "sweep" and (d / "points.csv").is_file():
        return d
    if kind == "map" and (d / "map.json").is_file():
        return d
    return None


def load_sweep(location: Path) -> SweepData:
    """A sweep from a store directory (points.csv, result.json) or a flat NAME(.csv/.json)."""
    loc = Path(location)
    if loc.is_dir():
        pts, res = loc / "points.csv", loc / "result.json"
        if not pts.is_file():
            raise PlotError(f"{loc}: no points.csv; allowed: a directory written by "
                            f"hopleg sweep --out")
        summary = _read_json(res) if res.is_file() else {}
        if not summary and (loc / "sweep.json").is_file():
            summary = {"path": _read_json(loc / "sweep.json").get("path", "value")}
        return _sweep_from_rows(_read_rows(pts), "value", summary, str(loc))
    stem = loc.with_suffix("") if loc.suffix in (".csv", ".json") else loc
    csv_path, js = stem.with_name(stem.name + ".csv"), stem.with_name(stem.name + ".json")
    if not csv_path.is_file():
        raise PlotError(f"{csv_path}: no such study file; allowed: a sweep store directory "
                        f"or NAME.csv (+ NAME.json) as in docs/studies")
    summary = _read_json(js) if js.is_file() else {}
    return _sweep_from_rows(_read_rows(csv_path), "value", summary, str(csv_path))


def load_record(location: Path) -> dict:
    """A JSON study record (``NAME.json``: an orbit of ``hopleg orbit --json``, the slip
    study, a slope-limit continuation) or the points of an unfinished continuation
    (``NAME.partial.jsonl``, one JSON object a line: ``{"partial": True, "path": [...]}``)."""
    loc = Path(location)
    if loc.name.endswith(".partial.jsonl"):
        try:
            lines = [ln for ln in loc.read_text().splitlines() if ln.strip()]
            return dict(partial=True, path=[json.loads(ln) for ln in lines],
                        status=f"continuation unfinished ({len(lines)} points)")
        except OSError as e:
            raise PlotError(f"{loc}: cannot read ({e.strerror})") from None
        except (UnicodeDecodeError, json.JSONDecodeError) as e:
            raise PlotError(f"{loc}: not a JSON-lines record ({e})") from None
    return _read_json(loc)


def load_map(location: Path) -> MapData:
    """A map from a store directory (map.json, col_NNN/) or a flat NAME(.csv/.json)."""
    loc = Path(location)
    if loc.is_dir():
        mj = loc / "map.json"
        if not mj.is_file():
            raise PlotError(f"{loc}: no map.json (an unfinished map?); allowed: a directory "
                            f"written by hopleg map --out (rerun it to finish)")
        m = _read_json(mj)
        cols = []
        for k, c in enumerate(m.get("columns", [])):
            pts = loc / f"col_{k:03d}" / "points.csv"
            cols.append((float(c["x"]), _sweep_from_rows(_read_rows(pts), "value", c,
                                                         str(pts), m.get("y_path"))))
        return MapData(m["x_path"], m["y_path"], tuple(cols), str(loc), m.get("parameters", {}))
    stem = loc.with_suffix("") if loc.suffix in (".csv", ".json", ".txt") else loc
    csv_path, js = stem.with_name(stem.name + ".csv"), stem.with_name(stem.name + ".json")
    for f in (csv_path, js):
        if not f.is_file():
            raise PlotError(f"{f}: no such map file; allowed: a map store directory or "
                            f"NAME.csv + NAME.json as in docs/studies")
    m = _read_json(js)
    try:
        xk, yk = m["x_path"].split(".")[-1], m["y_path"].split(".")[-1]
    except (KeyError, AttributeError):
        raise PlotError(f"{js}: no x_path / y_path; allowed: the map.json of hopleg map") \
            from None
    rows = _read_rows(csv_path)
    if rows and (xk not in rows[0] or yk not in rows[0]):
        raise PlotError(f"{csv_path}: columns {xk!r} and {yk!r} expected (from {js})")
    cols = []
    for c in m.get("columns", []):
        x = float(c["x"])
        mine = [dict(r, value=r[yk]) for r in rows if math.isclose(float(r[xk]), x,
                                                                  rel_tol=1e-9, abs_tol=1e-9)]
        if mine:
            cols.append((x, _sweep_from_rows(mine, "value", c, f"{csv_path} ({xk} = {x:g})",
                                             m["y_path"])))
    return MapData(m["x_path"], m["y_path"], tuple(cols), str(csv_path), m.get("parameters", {}))


# ------------------------------------------------------------------ computing
def _start(params, case: str, progress=None):
    """The start orbit's touchdown state, by the commands' one start policy."""
    from ..studies.start import start_orbit
    st = start_orbit(params, case, analyse=False, progress=progress)
    if not st.converged:
        raise PlotError(f"case {case!r}: no orbit to start the study from ({st.message})")
    return st.orbit.touchdown_state


def _compute_record(name: str, store: Path, params, say) -> dict:
    """A JSON study computed into ``store/NAME.json`` (read back if already there)."""
    from ..config import replace_path
    from ..leg.params import load_params, params_to_dict
    spec = STUDIES[name]
    f = Path(store) / f"{name}.json"
    if f.is_file():
        return _read_json(f)
    how = spec.get("computed_by")
    if how == "orbit":
        from ..studies.orbit import orbit_indicators
        from ..studies.start import start_orbit
        p = (params or load_params()).case(spec["case"])
        if spec["heel"]:
            p = replace_path(p, "contact.heel", True)
        say(f"{name}: the orbit of case {spec['case']}")
        st = start_orbit(p, spec["case"], progress=say)
        if not st.converged:
            raise PlotError(f"{name}: no orbit ({st.message})")
        r = st.orbit
        rec = dict(status=r.status.value, converged=True, stable=r.stable,
                   spectral_radius=r.spectral_radius, parameters=params_to_dict(p),
                   **orbit_indicators(r.hop))
    elif how == "slip":
        from ..studies.slip import slip_study
        rec = slip_study(progress=lambda m: say(f"{name}: {m}"))
    else:
        raise PlotError(f"{name}: not computed by hopleg plot (written by {how}); allowed: "
                        f"--from a directory holding {name}.json")
    Path(store).mkdir(parents=True, exist_ok=True)
    write_atomic(f, json.dumps(rec, indent=1, default=lambda v: None))
    return rec


def compute_study(name: str, store: Path, *, params=None,
                  progress: Callable[[str], None] | None = None):
    """Compute the default study ``name`` into ``store/name`` (resumable) and read it."""
    from ..leg.params import load_params
    from ..studies.stability_map import stability_map
    from ..studies.sweep import PointStore, sweep
    spec = STUDIES[name]
    if spec["kind"] == "json":
        return _compute_record(name, store, params, progress or (lambda m: None))
    p = (params or load_params()).case(spec["case"])
    d = Path(store) / name
    say = progress or (lambda m: None)
    g = _start(p, spec["case"], say)
    if spec["kind"] == "sweep":
        ps = PointStore(d, p, spec["path"], *spec["grid"])
        res = sweep(p, spec["path"], *spec["grid"], g, store=ps,
                    progress=lambda m: say(f"{name}: {m}"))
        ps.write_result(res, p)
        return load_sweep(d)
    (xp, xg), (yp, yg) = spec["x"], spec["y"]
    stability_map(p, xp, xg, yp, yg, g, out=d, progress=lambda m: say(f"{name}: {m}"))
    return load_map(d)


def get_study(name: str, source: Path | None, store: Path | None, *, params=None,
              progress=None):
    """The study ``name``: read from ``source`` (a directory holding it) or, with no
    source, computed into ``store`` (resumable). Returns (data, where it came from)."""
    kind = STUDIES[name]["kind"]
    if source is not None:
        loc = find_study(Path(source), name)
        if loc is None and kind == "json":
            raise PlotError(f"--from {source}: no study {name!r} there; allowed: a directory "
                            f"holding {name}.json")
        if loc is None:
            raise PlotError(f"--from {source}: no study {name!r} there; allowed: a directory "
                            f"holding {name}.csv (+ .json) or {name}/ (a hopleg "
                            f"{'sweep' if kind == 'sweep' else 'map'} --out store)")
        data = load_sweep(loc) if kind == "sweep" else load_map(loc) if kind == "map" \
            else load_record(loc)
        return data, str(loc)
    if store is None:
        raise PlotError(f"{name}: neither a stored study (--from) nor a store to compute "
                        f"it into")
    data = compute_study(name, store, params=params, progress=progress)
    return data, f"computed into {Path(store) / name}"
