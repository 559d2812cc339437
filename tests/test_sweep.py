"""One-parameter sweeps of the orbit: continuation over a grid, stability per point,
resumable storage, and the CLI's handling of bad ranges."""

from __future__ import annotations

import csv
import subprocess
import sys

import numpy as np
import pytest

from hopleg_pin import load_params
from hopleg_pin.config import replace_path
from hopleg_pin.leg.cache import load_cache
from hopleg_pin.analysis import PointKind
from hopleg_pin.studies.sweep import (INDICATORS, PointStore, SweepPoint, SweepStatus, crossings,
                                     grid_values, sweep)


def test_crossings_interpolate_sign_changes():
    assert crossings([0.0, 1.0, 2.0], [-1.0, 1.0, 3.0]) == (0.5,)
    assert crossings([0.0, 1.0, 2.0, 3.0], [1.0, -1.0, -1.0, 3.0]) == (0.5, 2.25)
    assert crossings([0.0, 1.0], [1.0, 2.0]) == ()


@pytest.fixture(scope="module")
def case_a():
    return load_params().case("A"), np.array(load_cache()["A"]["touchdown_state"])


def test_grid_values():
    assert grid_values(0.4, -0.1, 0.5, 0.2) == [0.0, 0.2, 0.4]
    assert grid_values(1.0, 1.0, 1.0, 0.5) == [1.0]


@pytest.mark.slow
def test_kv_sweep_around_case_a_is_stable_and_faster_with_kv(case_a, tmp_path):
    """Paper, Fig. 7: around A the velocity grows with K_v (nearly linearly) and the orbits
    stay stable; every point is a converged orbit stored as one CSV row, the grid points
    at exactly the grid values, each with what the walk spent on it."""
    p, x0 = case_a
    store = PointStore(tmp_path, p, "control.Kv", 0.35, 0.45, 0.05)
    res = sweep(p, "control.Kv", 0.35, 0.45, 0.05, x0, store=store)
    assert res.status is SweepStatus.COMPLETED
    grid = res.grid_points
    assert [pt.value for pt in grid] == pytest.approx([0.35, 0.4, 0.45], abs=1e-12)
    vals = [pt.value for pt in res.points]
    assert vals == sorted(vals)                       # no fold here: walk order is sorted
    assert all(pt.stable and pt.spectral_radius < 1 for pt in res.points)
    v = [pt.indicators["mean_velocity"] for pt in grid]
    assert v[0] < v[1] < v[2]
    assert abs((v[2] - v[1]) - (v[1] - v[0])) < 0.1 * (v[2] - v[0])  # nearly linear
    assert res.ends == {"up": "reached 0.45", "down": "reached 0.35"}
    assert res.bifurcations == ()
    for pt in res.points[1:]:
        if pt.direction != 0:
            # one variational period per corrector evaluation (iterations + 1), at most
            # one plain period (dF/dp) per point, early give-ups of at most 5 evaluations
            assert 1 <= pt.periods <= pt.iterations + 1 + 5 * pt.failed_steps
            assert pt.plain_periods <= 1 + pt.failed_steps
            assert pt.iterations <= 4
            assert pt.events and pt.events[-1] == "touchdown"
    prof = res.summary()["profile"]
    assert prof["points"] == len(res.points) - 1 and prof["variational_periods_per_point"] >= 1
    rows = list(csv.DictReader((tmp_path / "points.csv").open()))
    assert len(rows) == len(res.points)
    assert {r["kind"] for r in rows} <= {"grid", "extra"}
    # the stored states are the orbits: the middle one is case A's
    mid = [pt for pt in res.points if abs(pt.value - 0.4) < 1e-12][0]
    np.testing.assert_allclose(mid.touchdown_state, x0, atol=1e-8)


@pytest.mark.slow
def test_interrupted_sweep_resumes_without_recomputing(case_a, tmp_path):
    p, x0 = case_a
    seen = []

    def stop_after_two_points(msg):
        if " = " in msg:
            seen.append(msg)
        if len(seen) == 2:
            raise KeyboardInterrupt

    store = PointStore(tmp_path, p, "control.Kv", 0.4, 0.5, 0.05)
    with pytest.raises(KeyboardInterrupt):
        sweep(p, "control.Kv", 0.4, 0.5, 0.05, x0, store=store,
              progress=stop_after_two_points, directions=("up",))
    kept = list(csv.DictReader((tmp_path / "points.csv").open()))
    assert len(kept) == 2
    said = []
    res = sweep(p, "control.Kv", 0.4, 0.5, 0.05, x0,
                store=PointStore(tmp_path, p, "control.Kv", 0.4, 0.5, 0.05),
                progress=said.append, directions=("up",))
    new = [s for s in said if " = " in s]
    # only the points after the kept ones were solved (the start was not)
    assert new and not any(s.startswith(f"control.Kv = {float(r['value']):g}:")
                           for s in new for r in kept)
    assert [pt.value for pt in res.grid_points] == pytest.approx([0.4, 0.45, 0.5], abs=1e-12)
    rows = list(csv.DictReader((tmp_path / "points.csv").open()))
    assert len(rows) == len(res.points) and rows[:2] == kept


def test_another_sweep_in_the_same_directory_is_refused(case_a, tmp_path):
    p, _ = case_a
    PointStore(tmp_path, p, "control.Kv", 0.4, 0.5, 0.05).open()
    with pytest.raises(ValueError, match="holds another sweep"):
        PointStore(tmp_path, p, "control.E0", 900, 1100, 50).open()


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "hopleg_pin.cli", "sweep", *args],
                          capture_output=True, text=True)


@pytest.mark.parametrize("args,needle", [
    (["--param", "control.nope", "--from", "0", "--to", "1", "--step", "0.1"],
     "--param: control.nope: unknown parameter 'nope'"),
    (["--param", "control.Kv", "--from", "1", "--to", "0", "--step", "0.1"],
     "--from 1 is above --to 0"),
    (["--param", "control.Kv", "--from", "0", "--to", "1", "--step", "0"],
     "step: 0.0 is not a positive number"),
    (["--param", "control.E0", "--from", "-5", "--to", "2000", "--step", "100"],
     "control.E0"),
])
def test_cli_bad_ranges_are_one_line_errors(args, needle):
    r = _cli("--case", "A", *args)
    assert r.returncode == 2, r.stderr
    assert needle in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr


@pytest.mark.slow
def test_tiny_stability_map_and_its_resume(tmp_path):
    """Two E0 columns of three K_v points around B: stable, in place at K_v = 0 with the
    forward/backward split between; rerunning into the same directory recomputes nothing."""
    from hopleg_pin.studies.stability_map import render, stability_map
    p = load_params().case("B")
    x0 = np.array(load_cache()["B"]["touchdown_state"])
    args = (p, "control.E0", (950.0, 1000.0, 50.0), "control.Kv", (-0.05, 0.05, 0.05), x0)
    m = stability_map(*args, out=tmp_path)
    assert [c.x for c in m.columns] == [950.0, 1000.0]
    for c in m.columns:
        assert [pt.value for pt in c.sweep.grid_points] == pytest.approx([-0.05, 0.0, 0.05],
                                                                          abs=1e-12)
        assert all(pt.stable for pt in c.sweep.points)
        (v0,) = c.sweep.zero_velocity
        assert -0.05 < v0 < 0.05
    assert len(m.points()) == 6 and (tmp_path / "map.json").exists()
    text = render(m)
    assert "control.Kv" in text and text.count("\n") >= 4
    said = []
    again = stability_map(*args, out=tmp_path, progress=said.append)
    assert not [s for s in said if "radius" in s]      # every orbit came from the store
    assert again.points() == m.points()


@pytest.mark.slow
def test_cli_sweep_json_and_out(tmp_path):
    import json
    r = _cli("--case", "A", "--param", "control.Kv", "--from", "0.4", "--to", "0.45",
             "--step", "0.05", "--json", "--out", str(tmp_path / "kv"))
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["status"] == "completed" and d["bifurcations"] == []
    grid = [pt for pt in d["points"] if pt["kind"] == "grid"]
    assert [round(pt["value"], 9) for pt in grid] == [0.4, 0.45]
    assert all(pt["stable"] == 1 for pt in d["points"])
    assert d["stable_range"] == [0.4, 0.45]
    saved = json.loads((tmp_path / "kv" / "result.json").read_text())
    assert saved["parameters"]["control"]["Kv"] == 0.4 and saved["points"] == len(d["points"])
    assert saved["bifurcations"] == []
    assert len(list(csv.DictReader((tmp_path / "kv" / "points.csv").open()))) == \
        len(d["points"])


@pytest.mark.slow
def test_a_recorded_end_is_not_walked_again(case_a, tmp_path):
    p, x0 = case_a
    store = PointStore(tmp_path, p, "control.Kv", 0.4, 0.45, 0.05)
    store.open()
    store.set_end("up", "no orbit at 0.45 from 0.4 (Newton: max_iterations)")
    said = []
    res = sweep(p, "control.Kv", 0.4, 0.45, 0.05, x0,
                store=PointStore(tmp_path, p, "control.Kv", 0.4, 0.45, 0.05),
                progress=said.append)
    assert [pt.value for pt in res.points] == [0.4]          # only the start was solved
    assert res.ends["up"].startswith("no orbit at 0.45")
    assert len([m for m in said if " = " in m]) == 1           # one orbit solved
    assert res.ends["down"] == "reached 0.4"


@pytest.mark.slow
def test_cli_sweep_interrupted_by_sigint_keeps_its_points_and_resumes(tmp_path):
    """Ctrl-C during a sweep: exit 130 with one line naming the directory, the points found
    so far kept whole in points.csv; the same command then resumes and finishes."""
    import signal
    import time
    out = tmp_path / "kv"
    cmd = [sys.executable, "-m", "hopleg_pin.cli", "sweep", "--case", "A", "--param",
           "control.Kv", "--from", "0.4", "--to", "0.55", "--step", "0.05", "--out", str(out)]
    # a test run started in the background inherits SIGINT ignored: give the child the default
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.time() + 120
    while time.time() < deadline:
        rows = list(csv.DictReader((out / "points.csv").open())) if \
            (out / "points.csv").exists() else []
        if len(rows) >= 2:
            break
        time.sleep(0.2)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "interrupted; rerun the same command to resume" in err and "Traceback" not in err
    kept = list(csv.DictReader((out / "points.csv").open()))
    assert len(kept) >= 2
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    rows = list(csv.DictReader((out / "points.csv").open()))
    assert rows[:len(kept)] == kept
    assert sorted(round(float(x["value"]), 9) for x in rows if x["kind"] == "grid") == \
        [0.4, 0.45, 0.5, 0.55]


@pytest.mark.slow
def test_a_row_cut_short_is_dropped_on_resume(case_a, tmp_path):
    p, x0 = case_a
    store = PointStore(tmp_path, p, "control.Kv", 0.4, 0.45, 0.05)
    first = sweep(p, "control.Kv", 0.4, 0.45, 0.05, x0, store=store)
    n = len(first.points)
    f = tmp_path / "points.csv"
    text = f.read_text()
    f.write_text(text[:-40])                 # the last row loses its end (a kill -9)
    (tmp_path / "ends.json").unlink()
    again = PointStore(tmp_path, p, "control.Kv", 0.4, 0.45, 0.05)
    assert len(again.open()) == n - 1
    res = sweep(p, "control.Kv", 0.4, 0.45, 0.05, x0, store=again)
    assert [pt.value for pt in res.grid_points] == pytest.approx([0.4, 0.45], abs=1e-12)
    assert f.read_text().count("\n") == len(res.points) + 1  # header + whole rows


def test_a_store_from_before_the_walk_columns_is_read_and_extended(case_a, tmp_path):
    """points.csv written before the walk columns existed: resumed, rewritten with them."""
    p, x0 = case_a
    store = PointStore(tmp_path, p, "control.Kv", 0.4, 0.45, 0.05)
    store.open()
    old_fields = store._fields[:store._fields.index("kind")]
    row = {k: 0.0 for k in old_fields}
    row.update(value=0.4, direction=0, stable=1, spectral_radius=0.75)
    row.update({f"x{i}": v for i, v in enumerate(x0)})
    with (tmp_path / "points.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, old_fields)
        w.writeheader()
        w.writerow(row)
    (pt,) = PointStore(tmp_path, p, "control.Kv", 0.4, 0.45, 0.05).open()
    assert pt.value == 0.4 and pt.kind is PointKind.TARGET
    header = (tmp_path / "points.csv").read_text().splitlines()[0].split(",")
    assert header == store._fields and header[-1] == "event_times"


def test_a_store_from_before_the_event_times_is_read_and_extended(case_a, tmp_path):
    """points.csv with the walk columns but no event_times (stores before it): resumed, the
    points without times (their event changes are then located by bisection alone)."""
    p, x0 = case_a
    store = PointStore(tmp_path, p, "control.Kv", 0.4, 0.45, 0.05)
    store.open()
    fields = store._fields[:store._fields.index("event_times")]
    pt0 = SweepPoint(0.4, 0, True, 0.75, {k: 0.0 for k in INDICATORS}, tuple(x0),
                     events=("liftoff", "touchdown"), event_times=(0.1, 0.8))
    row = {k: v for k, v in pt0.row().items() if k in fields}
    with (tmp_path / "points.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fields)
        w.writeheader()
        w.writerow(row)
    (pt,) = PointStore(tmp_path, p, "control.Kv", 0.4, 0.45, 0.05).open()
    assert pt.events == ("liftoff", "touchdown") and pt.event_times == ()
    header = (tmp_path / "points.csv").read_text().splitlines()[0].split(",")
    assert header == store._fields
    again = SweepPoint.from_row(pt0.row())
    assert again.event_times == (0.1, 0.8)      # written and read back exactly


def test_interpolated_parameters_move_every_differing_number_together():
    from hopleg_pin.studies.continuation import _differences, interpolate_params
    a = load_params().case("A")
    b = load_params("hopleg_pin/data/deleva1996_female.toml").case("B")
    num, other = _differences(a, b)
    assert "body.mass" in num and "control.Kv" in num and not other
    mid = interpolate_params(a, b, 0.5)
    assert mid.body.mass == pytest.approx(0.5 * (a.body.mass + b.body.mass))
    assert mid.control.Kv == pytest.approx(0.2)
    fr = [s.mass_fraction for s in mid.body.segments] + [mid.body.wheel.mass_fraction]
    assert sum(fr) == pytest.approx(1.0, abs=1e-12)   # the constraint holds on the way
    end = interpolate_params(a, b, 1.0)
    assert end.body == b.body and end.control == b.control


#: B's E0 branch loses its smooth part in a knot 581.24-581.32 J wide (measured on the walk
#: down from 900 J): the branch with four switches (E0_SMOOTH_EVENTS) folds at 581.2439 J, and
#: the loss of two switch_th12 (an event change) is located at 581.271-581.314 J depending on
#: the orbit the jump starts from (581.2447, 581.2498, 581.2730 or 581.5381 J). Whether the walk's last tiny
#: step passes the fold depends on round-off (here it does, on another machine it did not).
#: The walk's smallest step is ds_min = step/64 of arclength, at most 100/64 * sqrt(2) = 2.2 J
#: of E0 in its metric, and a step of that size on the smooth branch converges: so the walk
#: stops within 2.2 J of the knot, and every point it makes around the end lies in the knot
#: widened by 2.2 J on each side.
E0_END = (581.24 - 2.2, 581.32 + 2.2)
#: the events of the smooth branch: four switches, two of switch_th12 vanish at its end
E0_SMOOTH_EVENTS = ("switch_th12", "switch_th23", "switch_th12", "switch_th12", "liftoff",
                    "touchdown")


@pytest.mark.slow
def test_a_sweep_jumps_past_the_end_of_a_smooth_branch():
    """B's branch in E0, walked down from 900 J in steps of 100 J, ends its smooth part at
    ~581 J (an event change: the corrector stops contracting there), but the orbit goes on
    below it (natural continuation of the earlier sweeps reached 493.8 J). The walk stops
    short, Newton at the next grid value (500 J) from where it stopped finds the orbit
    there, and the event change between them is located; without the jump the sweep ended
    at ~581 J and the map lost its 500 J column. On the way the first step (900 to 800 J)
    turns the tangent by more than 90 degrees, which was once read as a fold.

    What the walk does inside the non-smooth end (E0_END) is left to round-off: it may turn
    at the fold there and step back by a few mJ. Everything else is asserted exactly: a
    strict descent to the end, the jump, and the points on the documented branch."""
    p = load_params().case("B")
    rows = list(csv.DictReader(open("docs/studies/e0_sweep_case_B.csv")))
    stored = {float(r["value"]): r for r in rows if r["direction"] == "-1"}
    row = stored[900.0]
    x0 = np.array([float(row[f"x{i}"]) for i in range(12)])
    res = sweep(replace_path(p, "control.E0", 900.0), "control.E0", 500.0, 900.0, 100.0, x0,
                directions=("down",))
    assert res.status is SweepStatus.COMPLETED
    assert "jumped" in res.ends["down"] and "-> 500" in res.ends["down"], res.ends
    down = [pt for pt in reversed(res.points) if pt.direction == -1]     # in walk order
    *walked, last = down
    assert last.value == 500.0 and last.kind is PointKind.TARGET and last.dp_ds is None
    # the walk: a strict descent from 900 J to its lowest point, inside the end's knot
    low = min(range(len(walked)), key=lambda k: walked[k].value)
    values = [900.0] + [pt.value for pt in walked[:low + 1]]
    assert all(a > b for a, b in zip(values, values[1:])), values
    assert E0_END[0] < walked[low].value < E0_END[1], walked[low].value
    # after it (a turn at the fold, on some machines) only points inside the knot
    assert all(E0_END[0] < pt.value < E0_END[1] for pt in walked[low:]), \
        [pt.value for pt in walked[low:]]
    assert all(pt.events == E0_SMOOTH_EVENTS for pt in walked), \
        {pt.value: pt.events for pt in walked if pt.events != E0_SMOOTH_EVENTS}
    # on the documented branch: the grid orbits are those of the natural continuation of the
    # earlier sweeps (docs/studies), the jumped one at 500 J included. Both are Newton
    # solutions to |F| <= 1e-9; they agree to ~4e-9 in the radius and ~1e-8 in the state,
    # and a coexisting orbit would differ in the first digits: 1e-6 keeps a factor 100
    on_grid = {pt.value: pt for pt in down if pt.kind is PointKind.TARGET}
    assert set(on_grid) == {800.0, 700.0, 600.0, 500.0}
    for v, pt in on_grid.items():
        ref = stored[v]
        assert pt.spectral_radius == pytest.approx(float(ref["spectral_radius"]), abs=1e-6)
        np.testing.assert_allclose(pt.touchdown_state,
                                   [float(ref[f"x{i}"]) for i in range(12)], rtol=0,
                                   atol=1e-6, err_msg=f"E0 = {v}")
    # a branch fold only at the knot (the first step's turn of the tangent is no fold)
    folds = [b for b in res.bifurcations if b["type"] == "branch_fold"]
    assert all(E0_END[0] < b["value"] < E0_END[1] for b in folds), folds
    changes = [b for b in res.bifurcations if b["type"] == "event_change"]
    assert any(E0_END[0] < b["value"] < E0_END[1] and b["located"] and
               b["detail"].startswith(" ".join(E0_SMOOTH_EVENTS) + " -> ")
               for b in changes), changes
    # past the end, on the way to 500 J: the period doubling at 529.963 J; the locator's
    # tolerance is 1e-6 J, and from each of the four jump starts above it came out within
    # 2e-8 J of 529.962651: 1e-5 J is ten times the locator's tolerance
    pd = [b["value"] for b in res.bifurcations
          if b["type"] == "period_doubling" and b["value"] < E0_END[0]]
    assert len(pd) == 1 and pd[0] == pytest.approx(529.962651, abs=1e-5), pd


@pytest.mark.slow
def test_a_jump_past_an_s_shaped_pair_of_folds_starts_where_the_walk_stopped():
    """B at E0 = 1200 J walked up in K_v from 0.7: the branch folds back at K_v ~ 0.762
    (a multiplier through +1) and the corrector crawls toward the second turn at ~0.7225. Newton at the next grid value 0.8
    does not contract from the furthest point (the first fold) but does from the last point
    of the walk; it finds the stable orbit there (spectral radius
    0.762, the orbit natural continuation had reached by a step from 0.7)."""
    p = replace_path(load_params().case("B"), "control.E0", 1200.0)
    rows = list(csv.DictReader(open("docs/studies/map_E0_Kv.csv")))
    row = next(r for r in rows if float(r["E0"]) == 1200.0 and float(r["Kv"]) == 0.7)
    x0 = np.array([float(row[f"x{i}"]) for i in range(12)])
    res = sweep(replace_path(p, "control.Kv", 0.7), "control.Kv", 0.7, 0.8, 0.1, x0,
                directions=("up",))
    assert "jumped" in res.ends["up"] and "-> 0.8" in res.ends["up"], res.ends
    src = float(res.ends["up"].split("value: ")[1].split(" -> ")[0])
    assert 0.72 < src < 0.75, res.ends            # from past the second fold
    turn = [b["value"] for b in res.bifurcations if b["type"] == "branch_fold"]
    assert len(turn) == 1 and 0.755 < turn[0] < 0.77, res.bifurcations
    folds = sorted(b["value"] for b in res.bifurcations if b["type"] == "fold")
    assert folds[0] < src and 0.755 < folds[-1] < 0.77, folds    # +1 at both turns
    at = [pt for pt in res.points if pt.value == 0.8]
    assert len(at) == 1 and at[0].stable
    assert at[0].spectral_radius == pytest.approx(0.7625, abs=2e-3)
