"""The per-column table of a stored stability map (docs/paper-comparison.md, Figure 8).

    python scripts/map_table.py docs/studies/map_E0_Kv      # MAP.json + MAP.csv
    python scripts/map_table.py runs/map                    # a map's --out store

reads the map's summary (MAP.json, or DIR/map.json of a store) and its orbits (MAP.csv, one
per row with E0 and Kv, or the store's DIR/col_NNN/points.csv) and prints a markdown table:
per E0 column the orbits, the K_v reached, the stable K_v ranges, the located bifurcations,
where v = 0, the stable and feasible (min z_B > 0) K_v ranges (runs along the branch, as
`stable_ranges`) and the velocities of the stable orbits.
"""
from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path
from types import SimpleNamespace

from hopleg_pin.leg.feasibility import is_feasible
from hopleg_pin.plots.studies import SHORT_TYPE, branch_order
from hopleg_pin.studies.stability_map import stable_ranges


def _distinct(bifurcations) -> list[dict]:
    """Sorted by value; a branch fold where a fold of the multipliers was located is the
    same point seen twice (dp/ds = 0 and a multiplier through +1), listed once."""
    folds = [b["value"] for b in bifurcations if b["type"] == "fold"]
    return [b for b in sorted(bifurcations, key=lambda b: b["value"])
            if b["type"] != "branch_fold" or all(abs(b["value"] - f) > 1e-6 for f in folds)]


def _fmt_ranges(ranges) -> str:
    return " and ".join(f"[{lo:+.4f}, {hi:+.4f}]" for lo, hi in ranges) or "none"


def _orbits(rows: list[dict], kv: str) -> list[SimpleNamespace]:
    """One column's orbits along its branch (a fold's two sheets stay apart)."""
    return [SimpleNamespace(value=float(r[kv]), stable=r["stable"] in ("1", "True", "true"),
                            v=float(r["mean_velocity"]), zB=float(r["min_ankle_height"]))
            for r in branch_order(rows, kv)]


def column_rows(csv_path: Path) -> dict[float, list[SimpleNamespace]]:
    """The orbits of a flattened map CSV (columns E0, Kv, direction, ...), by E0."""
    raw: dict[float, list[dict]] = {}
    with open(csv_path, newline="") as fh:
        for r in csv.DictReader(fh):
            raw.setdefault(float(r["E0"]), []).append(r)
    return {e0: _orbits(rows, "Kv") for e0, rows in raw.items()}


def store_rows(store: Path, summary: dict) -> dict[float, list[SimpleNamespace]]:
    """The orbits of a map's --out store: column i of the summary is DIR/col_iii."""
    cols = {}
    for i, c in enumerate(summary["columns"]):
        with open(store / f"col_{i:03d}" / "points.csv", newline="") as fh:
            cols[float(c["x"])] = _orbits(list(csv.DictReader(fh)), "value")
    return cols


def table(summary: dict, cols: dict[float, list[dict]]) -> str:
    out = ["| E0 (J) | orbits | K_v reached | stable K_v | located (K_v, type) | v = 0 at K_v "
           "| stable and feasible (z_B > 0) | v of the stable orbits (m/s) |",
           "|---|---|---|---|---|---|---|---|"]
    for c in summary["columns"]:
        rows = cols.get(float(c["x"]), [])
        lo, hi = c["value_range"]
        bif = ", ".join(f"{b['value']:+.4f} {SHORT_TYPE.get(b['type'], b['type'])}"
                        for b in _distinct(c["bifurcations"]))
        zero = ", ".join(f"{z:+.4f}" for z in c["zero_velocity"]) or "-"
        feasible = _fmt_ranges(stable_ranges(
            [SimpleNamespace(value=r.value, stable=r.stable and is_feasible(r.zB)) for r in rows]))
        vs = [r.v for r in rows if r.stable]
        v = f"{min(vs):+.2f} ... {max(vs):+.2f}" if vs else "-"
        out.append(f"| {c['x']:g} | {len(rows)} | {lo:+.4f} ... {hi:+.4f} "
                   f"| {_fmt_ranges(c['stable_ranges'])} | {bif or '-'} | {zero} "
                   f"| {feasible} | {v} |")
    return "\n".join(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("map", type=Path,
                    help="MAP without suffix (reads MAP.json, MAP.csv) or a map's --out DIR")
    args = ap.parse_args(argv)
    try:
        if args.map.is_dir():
            summary = json.loads((args.map / "map.json").read_text())
            cols = store_rows(args.map, summary)
        else:
            summary = json.loads(args.map.with_suffix(".json").read_text())
            cols = column_rows(args.map.with_suffix(".csv"))
    except (OSError, ValueError, KeyError) as exc:
        print(f"map_table: cannot read the map {args.map}: {exc}", file=sys.stderr)
        return 2
    print(table(summary, cols))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
