"""``hopleg tune`` for a robot description: the fastest passive compass gait whose spectral
radius stays at most 0.9, over the slope. Along this branch the speed grows as the slope
steepens and so does the radius (towards the period doubling at 4.39 degrees), so the
optimum is where the stability constraint becomes active: the tests check that, and
that a rerun into the same directory is served from its evaluations."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

import hopleg_pin as hl

ROOT = Path(__file__).resolve().parents[1]
COMPASS = str(ROOT / "hopleg_pin" / "data" / "compass_gait.toml")
TUNE = [sys.executable, "-m", "hopleg_pin.cli", "tune", "--config", COMPASS, "--vary",
        "ground.slope_deg", "--bounds", "ground.slope_deg=-6:-1", "--cost", "speed",
        "--constraint", "stable=0.9", "--budget", "30", "--json"]


def _run(*extra):
    r = subprocess.run([*TUNE, *extra], capture_output=True, text=True, timeout=600)
    return r


@pytest.fixture(scope="module")
def tuned(tmp_path_factory):
    out = tmp_path_factory.mktemp("tune")
    r = _run("--out", str(out))
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout), out


@pytest.mark.slow
def test_the_fastest_gait_under_the_radius_bound_sits_on_the_bound(tuned):
    s, _ = tuned
    best = s["best"]
    assert s["status"] == "converged" and best["feasible"]
    assert best["spectral_radius"] == pytest.approx(0.9, abs=2e-3)
    slope = best["parameters"]["ground.slope_deg"]
    assert -4.39 < slope < -4.0          # before the period doubling, steeper than -4
    # the gait there, solved afresh, is the optimum's; a little steeper breaks the bound,
    # a little gentler is slower
    g = hl.gait(COMPASS, set={"ground.slope_deg": slope})
    assert g.spectral_radius == pytest.approx(best["spectral_radius"], abs=1e-7)
    assert g.step["speed"] == pytest.approx(best["mean_velocity"], rel=1e-9)
    steeper = hl.gait(COMPASS, set={"ground.slope_deg": slope - 0.02})
    gentler = hl.gait(COMPASS, set={"ground.slope_deg": slope + 0.02})
    assert steeper.spectral_radius > 0.9 and gentler.step["speed"] < best["mean_velocity"]
    assert best["step_length"] > s["baseline"]["step_length"]


@pytest.mark.slow
def test_a_rerun_into_the_same_directory_is_served_from_its_evaluations(tuned):
    s, out = tuned
    r = _run("--out", str(out))
    assert r.returncode == 0, r.stderr
    again = json.loads(r.stdout)
    assert again["new_evaluations"] == 0 and "resuming" in r.stderr
    assert again["best"]["parameters"] == s["best"]["parameters"]
    rows = (out / "evaluations.csv").read_text().splitlines()
    assert rows[0].count("td") == 8      # the walker's state: 2 x 4 coordinates


@pytest.mark.parametrize("extra, words", [
    (["--cost", "stable_kv_width"], ["stable_kv_width", "allowed for a robot"]),
    (["--cost", "bogus"], ["bogus"]),
    (["--cost", "speed", "--constraint", "step_length>=x"], ["step_length>=x"]),
])
def test_a_bad_cost_is_refused_before_any_work(extra, words):
    cmd = [a for a in TUNE if a not in ("--cost", "speed")] + extra
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    assert "orbit:" not in r.stderr        # no simulation started
    for w in words:
        assert w in r.stderr
