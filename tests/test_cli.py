"""The hopleg command: outputs, files, and errors without tracebacks."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

def hopleg(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "hopleg_pin.cli", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=600)


def test_info_json_standing_energy():
    r = hopleg("info", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["standing_potential_energy"] == pytest.approx(490.4, abs=0.1)
    assert d["total_mass"] == pytest.approx(73.0)
    assert set(d["segments"]) == {"foot", "shank", "thigh", "wheel"}


def test_info_with_another_table():
    r = hopleg("info", "--json", "--config", str(ROOT / "hopleg_pin/data/deleva1996_female.toml"))
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["total_mass"] == pytest.approx(61.99)
    assert d["standing_potential_energy"] != pytest.approx(490.4, abs=1.0)


def test_urdf_command_reproduces_committed_file(tmp_path):
    out = tmp_path / "leg.urdf"
    r = hopleg("urdf", "-o", str(out))
    assert r.returncode == 0, r.stderr
    assert out.read_text() == (ROOT / "urdf" / "hopleg.urdf").read_text()


@pytest.mark.parametrize("args, needle", [
    (["simulate", "--case", "Q"], "unknown case 'Q'"),
    (["simulate", "--set", "control.PE=-1"], "control.PE"),
    (["simulate", "--set", "control.nope=1"], "unknown parameter 'nope'"),
    (["simulate", "--set", "Kv"], "expected path=value"),
    (["simulate", "--hops", "0"], "--hops"),
    (["info", "--config", "/nonexistent.toml"], "cannot read"),
    (["orbit", "--set", "springs.alpha12_deg=400"], "springs.alpha12_deg"),
])
def test_bad_input_is_one_line_and_exit_2(args, needle):
    r = hopleg(*args)
    assert r.returncode == 2
    assert "Traceback" not in r.stderr
    assert needle in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_simulate_json_and_out_dir(tmp_path):
    out = tmp_path / "run"
    r = hopleg("simulate", "--case", "A", "--hops", "1", "--json", "--out", str(out))
    d = json.loads(r.stdout)
    assert d["status"] in ("completed", "fell", "sliding", "no_touchdown", "no_liftoff")
    assert r.returncode == (0 if d["status"] == "completed" else 1)
    assert len(d["hops"]) >= 1
    for key in ("cmske", "cmske_ratio", "period", "flight_fraction", "apex_height",
                "mean_velocity", "min_ankle_height", "friction_needed", "touchdown_state"):
        assert key in d["hops"][0]
    assert (out / "trajectory.csv").exists() and (out / "hops.csv").exists()
    echoed = json.loads((out / "run.json").read_text())
    assert echoed["parameters"]["control"]["Kv"] == 0.4
    rows = list(csv.DictReader((out / "hops.csv").open()))
    assert float(rows[0]["period"]) == pytest.approx(d["hops"][0]["period"])
    assert not list(out.glob("*.part"))


def test_orbit_json_keys_on_case_A(tmp_path):
    r = hopleg("orbit", "--case", "A", "--json", "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    for key in ("status", "converged", "stable", "multipliers", "spectral_radius", "period",
                "flight_fraction", "mean_velocity", "apex_height", "cmske", "cmske_ratio",
                "theta_r_range_deg", "min_ankle_height", "touchdown_state", "parameters"):
        assert key in d
    assert d["converged"] is True and len(d["touchdown_state"]) == 12
    assert d["status"] == "converged" and d["parameters"]["control"]["Kv"] == 0.4
    assert len(d["multipliers"]) == 12
    assert d["spectral_radius"] == pytest.approx(max(
        (re * re + im * im) ** 0.5 for re, im in d["nontrivial_multipliers"]))
    assert (tmp_path / "orbit.json").exists() and (tmp_path / "orbit_trajectory.csv").exists()


def test_orbit_out_that_is_a_file_is_a_one_line_error(tmp_path):
    """Sub-commands raise the CliError that main() catches also under python -m."""
    f = tmp_path / "taken"
    f.write_text("x")
    r = hopleg("orbit", "--case", "A", "--out", str(f))
    assert r.returncode == 2
    assert "exists and is not a directory" in r.stderr and "Traceback" not in r.stderr
