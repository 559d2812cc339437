"""What every figure shares: matplotlib imported lazily (Agg canvas, no pyplot state), the
files of a figure (PNG, SVG, the CSV it was drawn from, a JSON echoing its parameters),
each written whole or not at all."""

from __future__ import annotations

import csv
import io
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Sequence

import numpy as np

from ..jsonable import jsonable
from ..errors import InputError
from ..files import write_atomic

__all__ = ["MissingExtra", "PlotError", "FigureFiles", "new_figure", "write_figure",
           "INSTALL_HINT", "jsonable", "COLORS", "axes_labels", "require_matplotlib"]

INSTALL_HINT = "pip install -e '.[plot]'"

#: colours used across the figures (one per case / level, colour-blind safe)
COLORS = {"A": "#0072B2", "B": "#009E73", "C": "#D55E00",
          "levels": ("#0072B2", "#009E73", "#E69F00", "#CC79A7", "#D55E00")}


class MissingExtra(RuntimeError):
    """matplotlib (the ``plot`` extra) is not installed."""


class PlotError(InputError):
    """A figure cannot be drawn from what it was given (a missing or malformed study)."""


@dataclass(frozen=True)
class FigureFiles:
    """The files one figure wrote."""

    name: str
    png: Path
    csv: Path
    json: Path
    svg: Path | None = None
    source: str = ""
    notes: tuple[str, ...] = field(default=())

    def paths(self) -> list[Path]:
        return [p for p in (self.png, self.svg, self.csv, self.json) if p is not None]


def _matplotlib():
    try:
        import matplotlib
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError:
        raise MissingExtra(f"matplotlib is not installed; install the plot extra: "
                           f"{INSTALL_HINT}") from None
    matplotlib.rcParams.update({"font.size": 9, "axes.titlesize": 10, "legend.fontsize": 8,
                                "axes.grid": True, "grid.alpha": 0.3,
                                "svg.hashsalt": "hopleg", "svg.fonttype": "path"})
    return Figure, FigureCanvasAgg


def require_matplotlib() -> None:
    """Raise :class:`MissingExtra` now (before any long work) if matplotlib is missing."""
    _matplotlib()


def new_figure(width: float, height: float):
    """A matplotlib Figure on an Agg canvas (no pyplot, no global figure registry)."""
    Figure, Canvas = _matplotlib()
    fig = Figure(figsize=(width, height), dpi=110, layout="constrained")
    Canvas(fig)
    return fig


def _csv_text(columns: Sequence[str], rows: Iterable[Sequence]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)
    for r in rows:
        w.writerow(["" if (isinstance(v, float) and not math.isfinite(v)) else
                    (f"{v:.9g}" if isinstance(v, (float, np.floating)) else v) for v in r])
    return buf.getvalue()


def axes_labels(fig) -> list[dict]:
    """Title and axis labels (with their units) of every axes of ``fig`` that has any."""
    out = []
    for ax in fig.axes:
        d = dict(title=ax.get_title(), x=ax.get_xlabel(), y=ax.get_ylabel())
        if hasattr(ax, "get_zlabel"):
            d["z"] = ax.get_zlabel()
        if any(d.values()):
            out.append(d)
    return out


def write_figure(fig, out: Path, name: str, *, columns: Sequence[str], rows, meta: dict,
                 svg: bool = True) -> FigureFiles:
    """Write ``out/name.png`` (and ``.svg``), ``out/name.csv`` (``columns``, ``rows``) and
    ``out/name.json`` (``meta`` plus the list of files); every file whole or not at all."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    files = dict(png=out / f"{name}.png", csv=out / f"{name}.csv", json=out / f"{name}.json")
    if svg:
        files["svg"] = out / f"{name}.svg"
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    png = buf.getvalue()
    svg_bytes = None
    if svg:
        buf = io.BytesIO()
        fig.savefig(buf, format="svg", metadata={"Date": None})
        svg_bytes = buf.getvalue()
    text = _csv_text(columns, rows)
    meta = dict(figure=name, **meta, csv_columns=list(columns), axes=axes_labels(fig),
                files=sorted(p.name for p in files.values()))
    write_atomic(files["csv"], text.encode())
    write_atomic(files["png"], png)
    if svg_bytes is not None:
        write_atomic(files["svg"], svg_bytes)
    write_atomic(files["json"], (json.dumps(jsonable(meta), indent=2) + "\n").encode())
    return FigureFiles(name, files["png"], files["csv"], files["json"], files.get("svg"),
                       str(meta.get("source", "")))
