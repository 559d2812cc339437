"""scripts/map_table.py: the per-column table of docs/paper-comparison.md's Figure 8."""
import csv
import importlib.util
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
STORED = ROOT / "docs" / "studies" / "map_E0_Kv"


def _load():
    spec = importlib.util.spec_from_file_location("map_table", ROOT / "scripts" / "map_table.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _cells(line: str) -> list[str]:
    return [c.strip() for c in line.strip().strip("|").split("|")]


def test_stored_map_table_counts_orbits_and_lists_located_bifurcations_once():
    mt = _load()
    summary = json.loads(STORED.with_suffix(".json").read_text())
    with open(STORED.with_suffix(".csv"), newline="") as fh:
        rows = list(csv.DictReader(fh))
    lines = mt.table(summary, mt.column_rows(STORED.with_suffix(".csv"))).splitlines()
    body = [_cells(l) for l in lines[2:]]
    assert [float(b[0]) for b in body] == [c["x"] for c in summary["columns"]]
    for b in body:
        assert int(b[1]) == sum(float(r["E0"]) == float(b[0]) for r in rows)
    for c, b in zip(summary["columns"], body):
        folds = [x["value"] for x in c["bifurcations"] if x["type"] == "fold"]
        for x in c["bifurcations"]:
            listed = f"{x['value']:+.4f}"
            if x["type"] == "branch_fold" and any(abs(x["value"] - f) <= 1e-6 for f in folds):
                continue
            assert listed in b[4], (c["x"], x)
        # a branch fold that is also a located fold appears once, as "fold"
        assert "branch fold" not in b[4] or any(
            x["type"] == "branch_fold" and all(abs(x["value"] - f) > 1e-6 for f in folds)
            for x in c["bifurcations"])


def test_feasible_ranges_run_along_the_branch_and_split_where_a_row_fails():
    """Sorted by K_v, a fold's second sheet (unstable, K_v = 0.15 between 0.1 and 0.2 of
    the first) would cut the feasible stretch [0, 0.2] in two; along the branch it does
    not. A failing row on the branch (-0.1: unstable) does split."""
    mt = _load()
    raw = [(0.0, 0, 1, 0.01), (0.1, 1, 1, 0.01), (0.2, 1, 1, 0.01), (0.15, 1, 0, 0.01),
           (-0.1, -1, 0, 0.01), (-0.2, -1, 1, 0.01), (-0.3, -1, 1, -0.01)]
    rows = [dict(Kv=str(k), direction=str(d), stable=str(st), mean_velocity="0",
                 min_ankle_height=str(z)) for k, d, st, z in raw]
    orbits = mt._orbits(rows, "Kv")
    assert [o.value for o in orbits] == [-0.3, -0.2, -0.1, 0.0, 0.1, 0.2, 0.15]
    summary = dict(columns=[dict(x=500.0, value_range=[-0.3, 0.2], stable_ranges=[],
                                 bifurcations=[], zero_velocity=[])])
    line = mt.table(summary, {500.0: orbits}).splitlines()[2]
    assert _cells(line)[6] == "[-0.2000, -0.2000] and [+0.0000, +0.2000]"


def test_a_store_directory_gives_the_same_table_as_the_flattened_files(tmp_path):
    mt = _load()
    summary = json.loads(STORED.with_suffix(".json").read_text())
    summary = dict(summary, columns=summary["columns"][:2])
    with open(STORED.with_suffix(".csv"), newline="") as fh:
        rows = list(csv.DictReader(fh))
    (tmp_path / "map.json").write_text(json.dumps(summary))
    for i, c in enumerate(summary["columns"]):
        d = tmp_path / f"col_{i:03d}"
        d.mkdir()
        mine = [r for r in rows if float(r["E0"]) == c["x"]]
        fields = ["value"] + [k for k in rows[0] if k not in ("E0", "Kv")]
        with open(d / "points.csv", "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=fields)
            w.writeheader()
            for r in mine:
                w.writerow({"value": r["Kv"], **{k: r[k] for k in fields[1:]}})
    flat = mt.table(summary, mt.column_rows(STORED.with_suffix(".csv")))
    assert mt.table(summary, mt.store_rows(tmp_path, summary)) == flat


def test_a_missing_map_is_a_one_line_error(tmp_path, capsys):
    mt = _load()
    assert mt.main([str(tmp_path / "nothing")]) == 2
    err = capsys.readouterr().err
    assert "nothing" in err and len(err.strip().splitlines()) == 1
