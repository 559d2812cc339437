"""``hopleg map`` for a robot description: the compass gait's stability map in its hip mass
and the slope. Each column is the slope sweep at that mass (the same orbits and located
period doublings as a sweep run alone), the column at the paper's masses has the doubling
of the independent model, and an interrupted map on workers resumes to the same map."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hopleg_pin.errors import InputError
from hopleg_pin.config import replace_path
from hopleg_pin.robot.description import load_robot
from hopleg_pin.robot.start import start_gait
from hopleg_pin.robot.sweep import sweep_gait
from hopleg_pin.studies.gait_map import check_map_dir, gait_map
from hopleg_pin.studies.parallel import SerialRunner

ROOT = Path(__file__).resolve().parents[1]
COMPASS = str(ROOT / "hopleg_pin" / "data" / "compass_gait.toml")
X, XR, Y, YR = "model.mass.hip", (10.0, 12.0, 2.0), "ground.slope_deg", (-4.5, -3.0, 0.5)
ARGS = ["map", "--config", COMPASS, "--x", X, "--x-range", *map(str, XR), "--y", Y,
        "--y-range", *map(str, YR)]

pytestmark = pytest.mark.slow


class CountingRunner(SerialRunner):
    def __init__(self):
        super().__init__()
        self.names = []

    def run(self, tasks):
        self.names += [t.name for t in tasks]
        yield from super().run(tasks)


@pytest.fixture(scope="module")
def serial_map(tmp_path_factory):
    out = tmp_path_factory.mktemp("map")
    g = start_gait(load_robot(COMPASS), analyse=False).orbit
    return gait_map(COMPASS, None, {}, X, XR, Y, YR, g.touchdown_state, out=out), out


def test_each_column_is_the_slope_sweep_at_its_mass(serial_map):
    m, _ = serial_map
    assert [c["x"] for c in m.columns] == [10.0, 12.0]
    p = load_robot(COMPASS)
    for c in m.columns[1:]:           # the column at 10 kg: against the reference below
        q = replace_path(p, X, c["x"])
        alone = sweep_gait(q, Y, *YR, start_gait(q, analyse=False).orbit.touchdown_state)
        got = {round(r["value"], 9): r["spectral_radius"] for r in c["sweep"]["points"]}
        for r in alone.points:
            assert got[round(r.value, 9)] == pytest.approx(r.spectral_radius, abs=1e-7)
        pd = [b["value"] for b in c["sweep"]["bifurcations"] if b["type"] == "period_doubling"]
        assert pd == pytest.approx([b["value"] for b in alone.bifurcations
                                    if b["type"] == "period_doubling"], abs=1e-6)
    s = m.summary()
    # the paper's masses: the first doubling at 4.390898 degrees, as the independent model
    # finds it (tests/test_compass_gait_reference.py); stable on the grid from -4 to -3
    c10 = s["columns"][0]
    assert [b["value"] for b in c10["bifurcations"]] == pytest.approx([-4.390898], abs=1e-5)
    assert c10["stable_ranges"] == [pytest.approx([-4.0, -3.0], abs=1e-12)]
    # a heavier hip doubles earlier: at a gentler slope
    c12 = s["columns"][1]
    assert -4.390898 < c12["bifurcations"][0]["value"] < -4.0


def test_a_rerun_reads_its_columns_and_computes_only_what_is_missing(serial_map, tmp_path):
    m, out = serial_map
    copy = tmp_path / "m"
    copy.mkdir()
    for f in out.iterdir():
        (copy / f.name).write_bytes(f.read_bytes())
    (copy / "col_001.json").unlink()
    runner = CountingRunner()
    g = start_gait(load_robot(COMPASS), analyse=False).orbit
    again = gait_map(COMPASS, None, {}, X, XR, Y, YR, g.touchdown_state, out=copy,
                     runner=runner)
    assert runner.names == ["col_001"]
    assert _timeless(again.summary()) == _timeless(m.summary())
    with pytest.raises(InputError, match=r"y_range .* here, .* asked"):
        check_map_dir(copy, COMPASS, None, {}, X, XR, Y, (-4.5, -3.0, 0.25))


def _timeless(s: dict) -> dict:
    """A map's summary without its walks' end messages (they say how long each took)."""
    return dict(s, columns=[{k: v for k, v in c.items() if k != "ends"}
                            for c in s["columns"]])


def _sigint_default():
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_the_command_on_workers_interrupted_resumes_to_the_serial_map(serial_map, tmp_path):
    m, _ = serial_map
    out = tmp_path / "w"
    cmd = [sys.executable, "-m", "hopleg_pin.cli", *ARGS, "--workers", "2", "--out",
           str(out), "--json"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=_sigint_default)
    deadline = time.time() + 300
    while time.time() < deadline and proc.poll() is None and \
            not (out / "spine.json").exists():
        time.sleep(0.1)
    assert proc.poll() is None, "the map ended before it could be interrupted"
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "interrupted; rerun the same command to resume" in err and "Traceback" not in err
    assert (out / "spine.json").exists() and not (out / "map.json").exists()
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert "map: the spine from" in r.stderr
    s = json.loads(r.stdout)
    ref = m.summary()
    assert [c["x"] for c in s["columns"]] == [c["x"] for c in ref["columns"]]
    for a, b in zip(s["columns"], ref["columns"]):
        assert a["stable_ranges"] == b["stable_ranges"]
        assert [q["spectral_radius"] for q in a["points"]] == pytest.approx(
            [q["spectral_radius"] for q in b["points"]], abs=1e-9)
        assert [q["value"] for q in a["bifurcations"]] == pytest.approx(
            [q["value"] for q in b["bifurcations"]], abs=1e-9)
    assert json.loads((out / "map.json").read_text())["columns"] == s["columns"]
