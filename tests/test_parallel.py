"""Studies as tasks: the same map in one process, in worker processes and on a Dask cluster;
a killed run resumes to the same result and leaves no process behind; an unreachable
scheduler is a one-line error with nothing written."""

from __future__ import annotations

import csv
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from hopleg_pin import load_params
from hopleg_pin.leg.cache import load_cache, params_digest
from hopleg_pin.studies.parallel import (PoolRunner, SweepTask, _pack, _unpack, grid_size,
                                         read_points)
from hopleg_pin.studies.stability_map import stability_map, stable_ranges
from hopleg_pin.studies.sweep import SweepPoint

#: the small map of these tests: 2 columns of case B (E0 950, 1000), K_v 0 and 0.05
X_GRID = (950.0, 1000.0, 50.0)
Y_GRID = (0.0, 0.05, 0.05)
MAP_ARGS = ["map", "--case", "B", "--x-range", "950", "1000", "50",
            "--y-range", "0", "0.05", "0.05"]


def hopleg(*args, **kw):
    return subprocess.run([sys.executable, "-m", "hopleg_pin.cli", *args], capture_output=True,
                          text=True, timeout=900, **kw)


# ----------------------------------------------------------------------------- fast checks
def test_params_travel_to_workers_unchanged():
    p = load_params().case("B")
    q = _unpack(_pack(p))
    assert q == p and params_digest(q) == params_digest(p) and q.case("A") == p.case("A")
    import pickle
    pickle.dumps(SweepTask.make("t", p, "control.Kv", -1, 1, 0.1, np.zeros(12)))


def test_grid_size_and_stable_ranges():
    assert grid_size(0.0, -2.0, 2.0, 0.1) == 41
    assert grid_size(1000.0, 500.0, 1500.0, 100.0) == 11
    assert grid_size(0.4, 0.4, 0.55, 0.05) == 4
    def branch(*vs):
        return [SweepPoint(v, 0, s, 0.5, {}, ()) for v, s in vs]
    pts = branch((0.0, False), (0.1, True), (0.2, True), (0.3, True), (0.4, False),
                 (0.5, True))
    assert stable_ranges(pts) == [[0.1, 0.3], [0.5, 0.5]]
    assert stable_ranges([]) == []
    # a branch stable up to its fold at 0.669, unstable back to 0.664, stable again there:
    # stable orbits exist over [0.1, 0.669] (sorted by value the two sheets interleave)
    fold = branch((0.1, True), (0.6, True), (0.665, True), (0.669, True), (0.6685, False),
                  (0.666, False), (0.6641, False), (0.6640, True))
    assert stable_ranges(fold) == [[0.1, 0.669]]
    assert stable_ranges(sorted(fold, key=lambda q: q.value)) != [[0.1, 0.669]]


def test_points_of_a_store_being_written_are_read_whole(tmp_path):
    header = "value,direction,stable,spectral_radius"
    (tmp_path / "points.csv").write_text(header + "\n" + "0.1,1,1,0.5")   # row still open
    assert read_points(tmp_path) == []
    assert read_points(tmp_path / "missing") == []


def test_an_error_in_a_worker_reaches_the_coordinator_and_the_workers_end():
    """A task that fails (here: its start value outside its range) raises in the
    coordinator with the worker's message; the pool is stopped, no worker is left."""
    p = load_params().case("A")
    bad = SweepTask.make("bad", p, "control.Kv", 1.0, 2.0, 0.1, np.zeros(12))
    runner = PoolRunner(2)
    workers = [w.pid for w in runner._get_pool()._pool]
    assert len(workers) == 2
    with pytest.raises(ValueError, match="outside"):
        with runner:
            list(runner.run([bad]))
    assert not _gone(workers)


@pytest.mark.parametrize("args,needle", [
    (["--workers", "0"], "--workers: '0'"),
    (["--workers", "two"], "--workers: 'two'"),
    (["--scheduler", "nowhere"], "--scheduler: 'nowhere'"),
])
def test_bad_worker_options_are_one_line_errors(args, needle, tmp_path):
    r = hopleg(*MAP_ARGS, *args, "--out", str(tmp_path / "m"))
    assert r.returncode == 2, r.stderr
    assert needle in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "m").exists()


def test_unreachable_scheduler_is_one_line_error_and_nothing_written(tmp_path):
    import socket
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()                                    # a port nobody listens on
    addr = f"tcp://127.0.0.1:{port}"
    t0 = time.time()
    r = hopleg(*MAP_ARGS, "--scheduler", addr, "--out", str(tmp_path / "m"), "--json")
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and addr in lines[0] and "Traceback" not in r.stderr, r.stderr
    assert r.stdout == "" and not (tmp_path / "m").exists()
    assert time.time() - t0 < 60


# ------------------------------------------------------------------- one map, many runners
def _descendants(pid: int) -> set[int]:
    kids = {}
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                stat = (d / "stat").read_text()
            except OSError:
                continue
            fields = stat[stat.rfind(")") + 2:].split()
            if fields[0] != "Z":
                kids.setdefault(int(fields[1]), set()).add(int(d.name))
    out, todo = set(), [pid]
    while todo:
        for c in kids.get(todo.pop(), ()):
            if c not in out:
                out.add(c)
                todo.append(c)
    return out


def _alive(pids) -> set[int]:
    out = set()
    for c in pids:
        try:
            stat = Path(f"/proc/{c}/stat").read_text()
        except OSError:
            continue
        if stat[stat.rfind(")") + 2:].split()[0] != "Z":
            out.add(c)
    return out


def _case_b():
    return load_params().case("B"), np.array(load_cache()["B"]["touchdown_state"])


@pytest.fixture(scope="module")
def serial_map(tmp_path_factory):
    """The reference: the small map in this process, one task after the other."""
    p, x0 = _case_b()
    out = tmp_path_factory.mktemp("serial")
    return stability_map(p, "control.E0", X_GRID, "control.Kv", Y_GRID, x0, out=out), out


def _stored_columns(out: Path) -> dict:
    """{(x index, y): (spectral radius, touchdown state)} of a map's stores."""
    got = {}
    for k in range(2):
        for pt in read_points(out / f"col_{k:03d}"):
            got[(k, round(pt.value, 9))] = (pt.spectral_radius, np.array(pt.touchdown_state))
    return got


def _same_json_as_serial(d, serial):
    cols = [(c["x"], c["stable_ranges"], c["stability_boundaries"]) for c in d["columns"]]
    ref = [(c.x, c.summary()["stable_ranges"], list(c.sweep.stability_boundaries))
           for c in serial.columns]
    assert [c[0] for c in cols] == [c[0] for c in ref]
    for (x, sr, sb), (_, sr0, sb0) in zip(cols, ref):
        np.testing.assert_allclose(sr, sr0, atol=1e-12)
        np.testing.assert_allclose(sb, sb0, atol=1e-9)
    pts = {(p["control.E0"], round(p["control.Kv"], 9)): p["spectral_radius"]
           for p in d["points"]}
    ref_pts = {(c.x, round(pt.value, 9)): pt.spectral_radius
               for c in serial.columns for pt in c.sweep.grid_points}
    assert pts.keys() == ref_pts.keys()
    for k in pts:
        assert abs(pts[k] - ref_pts[k]) < 1e-9


@pytest.mark.slow
def test_map_on_a_dask_local_cluster_equals_the_serial_map(serial_map):
    """A real dask.distributed LocalCluster on loopback, two worker processes: the CLI
    connects to its scheduler and computes the same map as one process did."""
    from distributed import LocalCluster
    serial, _ = serial_map
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster:
        r = hopleg(*MAP_ARGS, "--scheduler", cluster.scheduler_address, "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)                    # stdout is the JSON alone (bar on stderr)
    _same_json_as_serial(d, serial)


@pytest.mark.slow
def test_scheduler_local_equals_the_serial_map(serial_map, tmp_path):
    serial, ref_out = serial_map
    r = hopleg(*MAP_ARGS, "--scheduler", "local", "--workers", "2", "--json",
               "--out", str(tmp_path / "m"))
    assert r.returncode == 0, r.stderr
    _same_json_as_serial(json.loads(r.stdout), serial)
    got, ref = _stored_columns(tmp_path / "m"), _stored_columns(ref_out)
    assert got.keys() == ref.keys()
    for k in ref:
        np.testing.assert_allclose(got[k][1], ref[k][1], atol=1e-9, rtol=0)


def _rows(f: Path) -> int:
    return len(read_points(f.parent)) if f.exists() else 0


def _sigint_default():
    """In the child before exec: SIGINT at its default, as for a command typed in a terminal
    (a test run in the background of a shell inherits SIGINT ignored)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _run_until(cmd, ready, timeout=600):
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=_sigint_default)
    deadline = time.time() + timeout
    kids = set()
    while time.time() < deadline and proc.poll() is None:
        kids |= _descendants(proc.pid)
        if ready():
            break
        time.sleep(0.2)
    assert proc.poll() is None, "the run ended before it could be interrupted"
    kids |= _descendants(proc.pid)
    return proc, kids


def _gone(pids, timeout=20.0) -> set[int]:
    deadline = time.time() + timeout
    while _alive(pids) and time.time() < deadline:
        time.sleep(0.2)
    return _alive(pids)


@pytest.mark.slow
def test_map_with_workers_killed_and_interrupted_resumes_to_the_serial_map(serial_map,
                                                                           tmp_path):
    """--workers 2 into --out: Ctrl-C (SIGINT to the parent) while the spine runs exits 130
    with the resume hint and stops the workers; the resumed run is SIGKILLed while the
    columns run, its workers die with it; the third run finishes the same map as the
    serial one."""
    serial, ref_out = serial_map
    out = tmp_path / "m"
    cmd = [sys.executable, "-m", "hopleg_pin.cli", *MAP_ARGS, "--workers", "2",
           "--out", str(out), "--json"]
    proc, kids = _run_until(cmd, lambda: _rows(out / "spine" / "down" / "points.csv") >= 1)
    assert len(kids) >= 2                        # the two workers (and a resource tracker)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "interrupted; rerun the same command to resume" in err and "Traceback" not in err
    assert not _gone(kids), "worker processes left after Ctrl-C"

    proc, kids = _run_until(cmd, lambda: _rows(out / "col_000" / "points.csv") >= 1
                            or _rows(out / "col_001" / "points.csv") >= 1)
    assert len(kids) >= 2
    proc.kill()
    proc.communicate(timeout=60)
    assert not _gone(kids), "worker processes left after SIGKILL of the parent"

    r = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr
    _same_json_as_serial(json.loads(r.stdout), serial)
    got, ref = _stored_columns(out), _stored_columns(ref_out)
    assert got.keys() == ref.keys()
    for k in ref:
        np.testing.assert_allclose(got[k][1], ref[k][1], atol=1e-9, rtol=0)
    for k in range(2):                           # one row per orbit, none twice
        rows = list(csv.DictReader((out / f"col_{k:03d}" / "points.csv").open()))
        assert len(rows) == len({(r["direction"], r["value"]) for r in rows})
    spine = list(csv.DictReader((out / "spine" / "points.csv").open()))
    assert sorted(float(r["value"]) for r in spine) == [950.0, 1000.0]


@pytest.mark.slow
def test_start_simulation_shows_a_bar_of_hops(capsys):
    """The from-scratch start's simulation (homotopy.start_guess -> hybrid.simulate) counts
    its hops on a bar on stderr, and the wrapped functions are restored afterwards."""
    from hopleg_pin.cli.workers import simulation_progress
    from hopleg_pin.studies import homotopy
    real = homotopy.simulate
    p = load_params().case("A")
    with simulation_progress():
        x = homotopy.start_guess(p, 3)
    assert homotopy.simulate is real
    err = capsys.readouterr().err
    assert "3/3" in err and "hop" in err
    assert x.shape == (12,) and abs(x[1]) < 1e-9          # a touchdown state
    # the same start state as without the bar
    np.testing.assert_array_equal(x, homotopy.start_guess(p, 3))


class _ScriptedRunner:
    """Stands in for the workers: each direction task 'finds' the given points (written to
    its store as a worker would) and returns them as its sweep's result."""

    shares_files = True
    description = "scripted"

    def __init__(self, points_of):
        self.points_of = points_of

    def run(self, tasks):
        from hopleg_pin.studies.parallel import TaskRecord
        from hopleg_pin.studies.sweep import SweepResult
        for t in tasks:
            d = t.direction
            pts = self.points_of[d]
            store = t.point_store()
            if store is not None:
                store.open()
                for p in pts:
                    store.add(p)
                store.set_end(d, f"reached {d}")
            shown = sorted(pts, key=lambda p: p.value)
            yield TaskRecord(t.name, SweepResult(t.path, 0.4, tuple(shown),
                                                 {d: f"reached {d}"}), 0.0, "here")


@pytest.mark.parametrize("with_store", [True, False])
def test_direction_results_are_assembled_by_sweep_itself(tmp_path, with_store):
    """The two direction tasks' points make one sweep: the start once, both walks, the
    boundaries computed by sweep() from the combined store (which solves nothing here:
    every point and both ends are recorded)."""
    from hopleg_pin.studies.parallel import _Poller, _sweep_in
    from hopleg_pin.studies.sweep import INDICATORS
    p = load_params().case("A")                           # K_v = 0.4

    def pt(v, d, radius):
        ind = dict.fromkeys(INDICATORS, 0.0)
        ind["mean_velocity"] = v - 0.42
        return SweepPoint(v, d, radius < 1, radius, ind, tuple(float(i) for i in range(12)))
    start = pt(0.4, 0, 0.95)
    runner = _ScriptedRunner({"up": [start, pt(0.45, 1, 1.05), pt(0.5, 1, 1.1)],
                              "down": [start, pt(0.35, -1, 0.9)]})
    root = tmp_path / "s" if with_store else None
    res = _sweep_in(runner, p, "control.Kv", 0.35, 0.5, 0.05, start.touchdown_state, root,
                    "sweep", _Poller(None))
    assert [q.value for q in res.points] == [0.35, 0.4, 0.45, 0.5]
    assert res.stability_boundaries == pytest.approx((0.425,))
    assert res.zero_velocity == pytest.approx((0.42,))
    assert res.ends == {"up": "reached up", "down": "reached down"}
    if with_store:
        rows = list(csv.DictReader((root / "points.csv").open()))
        assert sorted(float(r["value"]) for r in rows) == [0.35, 0.4, 0.45, 0.5]
        assert json.loads((root / "result.json").read_text())["points"] == 4


def test_progress_total_drops_the_grid_beyond_a_finished_direction(tmp_path):
    """A sweep's bar counts grid points with an orbit out of those asked for; a direction
    that ended (ends.json) will find none beyond its furthest point, so the total shrinks
    by those and a finished sweep reads 100 % (the full map used to end at 47 %)."""
    from hopleg_pin.studies.parallel import _Group
    src = Path(__file__).resolve().parents[1] / "docs" / "studies" / "kv_sweep_case_A.csv"
    with src.open() as fh:
        rows = list(csv.DictReader(fh))
    header = list(rows[0])
    leaves = {}
    for name, sign in (("up", 1), ("down", -1)):
        d = tmp_path / name
        d.mkdir()
        with (d / "points.csv").open("w", newline="") as fh:
            w = csv.DictWriter(fh, header)
            w.writeheader()
            w.writerows(r for r in rows if int(r["direction"]) in (0, sign))
        leaves[name] = d
    g = _Group(list(leaves.values()), 0.4, -2.0, 2.0, 0.05)
    found = g.sync()
    assert g.total == 81 and g.open_total == 81 and found < 81
    top = max(float(r["value"]) for r in rows)              # 1.13738: grid 0.45 .. 1.1 found
    (leaves["up"] / "ends.json").write_text(json.dumps({"up": "no orbit beyond"}))
    assert g.sync() == found and g.open_total == 81 - (32 - int((top - 0.4) / 0.05))
    (leaves["down"] / "ends.json").write_text(json.dumps({"down": "no orbit beyond"}))
    g.sync()
    assert g.open_total == found            # every grid value up to each end has its orbit


def test_progress_total_drops_a_grid_value_a_finished_direction_found_no_orbit_at(tmp_path):
    """A grid value inside a finished walk's range without an orbit (Newton failed there:
    B at 1300 J, K_v = -0.7, the full map ended at 218/219) leaves the total too."""
    from hopleg_pin.studies.parallel import _Group
    src = Path(__file__).resolve().parents[1] / "docs" / "studies" / "kv_sweep_case_A.csv"
    with src.open() as fh:
        rows = list(csv.DictReader(fh))
    d = tmp_path / "up"
    d.mkdir()
    hole = 0.6
    with (d / "points.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, list(rows[0]))
        w.writeheader()
        w.writerows(r for r in rows if int(r["direction"]) in (0, 1)
                    and abs(float(r["value"]) - hole) > 1e-9 and float(r["value"]) < 1.0 + 1e-9)
    g = _Group([d], 0.4, 0.4, 1.0, 0.05)
    found = g.sync()
    assert g.total == 13 and found == 12          # 0.4 .. 1.0 less the hole at 0.6
    (d / "ends.json").write_text(json.dumps({"up": "reached 1"}))
    assert g.sync() == found and g.open_total == found
