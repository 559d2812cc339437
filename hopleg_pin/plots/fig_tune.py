"""Figures of ``hopleg tune`` runs, drawn from what a run wrote (no orbit is solved):

============= ================================================ ===========================
figure        what                                             drawn from
============= ================================================ ===========================
tune_history  the cost of every evaluation in the order made,  result.json (``history``)
              the best feasible one so far, the baseline
tune_pareto   the non-dominated orbits of two costs over all   result.json of a --pareto
              the evaluations of the scan (feasible or not)    run (``front``) and its
                                                               evaluations.csv
============= ================================================ ===========================

A run is read from its ``--out`` directory (``DIR/result.json``, ``DIR/evaluations.csv``)
or from a flat copy, ``NAME.json`` with ``NAME_evaluations.csv`` beside it (a trailing
``_result`` of the stem dropped: ``pareto_result.json`` -> ``pareto_evaluations.csv``), as
in ``docs/tuning``.

A cost of one term without target (``speed=-1``, ``stable_kv_width=-1``,
``cmske_ratio=1``) is drawn as its value (v in m/s, the width in m, T_c/T in %); a
weighted sum as the minimised cost itself.
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass
from pathlib import Path

from .common import COLORS, FigureFiles, PlotError, new_figure, write_figure

__all__ = ["TuneRun", "load_tune", "tune_history", "tune_pareto", "TUNE_FIGURES"]

TUNE_FIGURES = ("tune_history", "tune_pareto")

#: value name -> (axis label, unit, scale to the unit)
_AXES = {"speed": ("mean velocity v", "m/s", 1.0), "mean_velocity": ("mean velocity v", "m/s", 1.0),
         "cmske": ("CMSKE T_c", "J", 1.0), "cmske_ratio": ("T_c / T", "%", 100.0),
         "spectral_radius": ("spectral radius", "1", 1.0),
         "cost_of_transport": ("cost of transport", "1", 1.0),
         "friction_needed": ("friction needed", "1", 1.0),
         "stable_kv_width": ("stable forward K_v width", "m", 1.0),
         "period": ("period", "s", 1.0), "apex_height": ("apex height z_A", "m", 1.0)}


@dataclass(frozen=True)
class TuneRun:
    """What a tune run wrote: its result (``result.json``) and, when found, the rows of its
    evaluations CSV."""

    result: dict
    rows: tuple[dict, ...]
    source: str


def _companion(f: Path) -> Path:
    if f.name == "result.json":
        return f.with_name("evaluations.csv")
    stem = f.stem[:-len("_result")] if f.stem.endswith("_result") else f.stem
    return f.with_name(f"{stem}_evaluations.csv")


def load_tune(source: Path) -> TuneRun:
    """A tune run from its ``--out`` directory or a flat ``NAME.json`` copy."""
    source = Path(source)
    f = source / "result.json" if source.is_dir() else source
    if not f.is_file():
        raise PlotError(f"--from {source}: no result.json there; allowed: the --out "
                        f"directory of hopleg tune or a copy of its result.json")
    try:
        result = json.loads(f.read_text())
    except (OSError, ValueError) as e:
        raise PlotError(f"--from {f}: not a tune result ({e})") from None
    if not isinstance(result, dict) or not ("history" in result or "front" in result):
        raise PlotError(f"--from {f}: no 'history' or 'front'; allowed: the result.json "
                        f"of hopleg tune (--cost or --pareto)")
    rows: tuple[dict, ...] = ()
    ev = _companion(f)
    if ev.is_file():
        with ev.open(newline="") as fh:
            rows = tuple(csv.DictReader(fh))
    return TuneRun(result, rows, str(f))


def _single(label: str):
    """(value name, weight) of a cost of one term without target, else None."""
    if "," in label or "@" in label:
        return None
    name, _, w = label.partition("=")
    try:
        weight = float(w) if w else 1.0
    except ValueError:
        return None
    return (name, weight) if weight != 0 else None


def _axis(label: str):
    """(axis label, function cost -> drawn value) of a cost label."""
    one = _single(label)
    if one is not None and one[0] in _AXES:
        name, weight = one
        text, unit, scale = _AXES[name]
        return f"{text} [{unit}]", (lambda c, w=weight, s=scale: c / w * s)
    return f"cost {label} (minimised) [weighted sum of SI values]", (lambda c: c)


def _num(v) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def tune_history(out: Path, run: TuneRun, *, svg: bool = True) -> FigureFiles:
    """The cost of every evaluation of a ``--cost`` run, in the order made."""
    r = run.result
    if "history" not in r:
        raise PlotError(f"--from {run.source}: a Pareto scan has no single cost history; "
                        f"allowed: tune_pareto, or the result of hopleg tune --cost")
    ylabel, val = _axis(str(r.get("cost", "")))
    rows, best = [], math.nan
    maximised = (_single(str(r.get("cost", ""))) or ("", 1.0))[1] < 0
    for h in r["history"]:
        c = _num(h.get("cost"))
        feas = bool(h.get("feasible"))
        if feas and math.isfinite(c):
            best = c if not math.isfinite(best) else min(best, c)
        rows.append((int(h["evaluation"]), c, val(c) if math.isfinite(c) else math.nan,
                     int(feas), val(best) if math.isfinite(best) else math.nan))
    if not rows:
        raise PlotError(f"--from {run.source}: no evaluation in 'history'")
    fig = new_figure(6.4, 3.8)
    ax = fig.add_subplot(1, 1, 1)
    k = [q[0] for q in rows]
    ok = [q for q in rows if q[3] and math.isfinite(q[2])]
    bad = [q for q in rows if not q[3] and math.isfinite(q[2])]
    lost = [q for q in rows if not math.isfinite(q[2])]
    ax.step(k, [q[4] for q in rows], where="post", color=COLORS["A"], lw=1.6,
            label="best feasible so far")
    ax.plot([q[0] for q in ok], [q[2] for q in ok], "o", ms=4, color=COLORS["A"],
            label="feasible evaluation")
    if bad:
        ax.plot([q[0] for q in bad], [q[2] for q in bad], "x", ms=5, color=COLORS["C"],
                label="infeasible (constraint violated)")
    base = r.get("baseline") or {}
    b = _num(base.get("cost"))
    if math.isfinite(b):
        ax.axhline(val(b), color="0.4", ls="--", lw=1, label="baseline (start)")
    if lost:
        for q in lost:
            ax.axvline(q[0], color=COLORS["C"], ls=":", lw=1)
        ax.plot([], [], ls=":", color=COLORS["C"], label="no orbit (lost / failed)")
    ax.set_xlabel("evaluation [count]")
    ax.set_ylabel(ylabel)
    best_e = r.get("best") or {}
    ax.set_title(f"hopleg tune: {r.get('cost')} ({'maximised' if maximised else 'minimised'}),"
                 f" {r.get('method')}, {r.get('evaluations')} evaluations")
    ax.legend(loc="best")
    meta = dict(source=run.source, cost=r.get("cost"), method=r.get("method"),
                status=r.get("status"), constraints=r.get("constraints"), vary=r.get("vary"),
                baseline=dict(cost=base.get("cost"), parameters=base.get("parameters")),
                best=dict(cost=best_e.get("cost"), parameters=best_e.get("parameters")),
                drawn="cost / weight x unit scale" if _single(str(r.get("cost", ""))) else
                "the cost")
    return write_figure(fig, out, "tune_history", svg=svg,
                        columns=["evaluation", "cost", "drawn_value", "feasible",
                                 "best_feasible_drawn"], rows=rows, meta=meta)


def tune_pareto(out: Path, run: TuneRun, *, svg: bool = True) -> FigureFiles:
    """The front of a ``--pareto`` run over all its evaluations."""
    from ..studies.costs import parse_constraints, parse_cost
    r = run.result
    if "front" not in r:
        raise PlotError(f"--from {run.source}: not a Pareto scan (no 'front'); allowed: the "
                        f"result of hopleg tune --pareto C1,C2")
    l1, l2 = (str(c) for c in r["costs"])
    xl, fx = _axis(l1)
    yl, fy = _axis(l2)
    front = []
    for d in r["front"]:
        c1 = next(v for k, v in d.items() if k.startswith("cost1:"))
        c2 = next(v for k, v in d.items() if k.startswith("cost2:"))
        front.append(("front", d.get("index"), fx(c1), fy(c2), 1, d.get("spectral_radius"),
                      json.dumps(d.get("parameters", {}), sort_keys=True)))
    cloud = []
    if run.rows:
        known = tuple(k for k in run.rows[0] if k and not k.startswith(("x:", "d:", "td")))
        k1, k2 = parse_cost(l1, known), parse_cost(l2, known)
        # the scan's own constraints (a row's 'feasible' is that of its run, eps included)
        specs = [("spectral_radius" + c[len("stable"):]) if c.startswith("stable<=") else
                 "min_ankle_height>=0" if c == "feasible" else c
                 for c in r.get("constraints") or ()]
        cons = parse_constraints(specs, known)
        for row in run.rows:
            if row.get("status") != "ok":
                continue
            vals = {k: _num(v) for k, v in row.items() if k in known}
            try:
                a, b = k1(vals), k2(vals)
            except (KeyError, TypeError, ValueError):
                continue
            rad = vals.get("spectral_radius", math.nan)
            feas = all(math.isfinite(g) and g >= -1e-8 for g in (c(vals) for c in cons))
            params = {k[2:]: _num(v) for k, v in row.items() if k.startswith("x:")}
            cloud.append(("evaluated", row.get("index"), fx(a), fy(b), int(feas), rad,
                          json.dumps(params, sort_keys=True)))
    if not front:
        raise PlotError(f"--from {run.source}: the front is empty")
    fig = new_figure(6.4, 4.2)
    ax = fig.add_subplot(1, 1, 1)
    good = [q for q in cloud if q[4]]
    bad = [q for q in cloud if not q[4]]
    if good:
        ax.plot([q[2] for q in good], [q[3] for q in good], ".", color="0.6", ms=5,
                label=f"evaluations meeting {', '.join(r.get('constraints') or [])} "
                      f"({len(good)})")
    if bad:
        ax.plot([q[2] for q in bad], [q[3] for q in bad], "x", color=COLORS["C"], ms=4,
                alpha=0.6, label=f"evaluations violating them ({len(bad)})")
    fr = sorted(front, key=lambda q: q[2])
    ax.plot([q[2] for q in fr], [q[3] for q in fr], "o-", color=COLORS["A"], ms=5, lw=1.4,
            label=f"non-dominated, stable and feasible ({len(fr)})")
    ax.set_xlabel(xl)
    ax.set_ylabel(yl)
    ax.set_title(f"Pareto front of {l1} and {l2}: {r.get('evaluations')} evaluations")
    ax.legend(loc="best")
    meta = dict(source=run.source, costs=[l1, l2], constraints=r.get("constraints"),
                stable_points=len(front), evaluations=r.get("evaluations"),
                drawn_x=xl, drawn_y=yl)
    return write_figure(fig, out, "tune_pareto", svg=svg,
                        columns=["kind", "index", "x_drawn", "y_drawn", "feasible",
                                 "spectral_radius", "parameters"],
                        rows=[*front, *cloud], meta=meta)
