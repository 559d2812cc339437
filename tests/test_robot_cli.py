"""The commands on robot descriptions: the compass gait's orbit, its slope sweep with the
located period doubling (against the independent computation), per-step simulation, and
bad descriptions as one-line errors."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
COMPASS = "hopleg_pin/data/compass_gait.toml"


def hopleg(*args, timeout=600):
    return subprocess.run([sys.executable, "-m", "hopleg_pin.cli", *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout)


def test_compass_gait_orbit_json():
    r = hopleg("orbit", "--config", COMPASS, "--set", "ground.slope_deg=-3", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["converged"] and d["stable"] and d["robot"] == "compass gait"
    assert d["period"] == pytest.approx(0.7343464, rel=1e-6)      # one step
    assert d["spectral_radius"] == pytest.approx(0.579952, abs=1e-5)
    assert len(d["multipliers"]) == 8 and len(d["nontrivial_multipliers"]) == 3
    assert sorted(t["reason"] for t in d["trivial_multipliers"]) == \
        ["projection/zero"] * 3 + ["symmetry", "time shift"]
    assert d["step_length"] > 0.5 and d["speed"] == pytest.approx(
        d["step_length"] / d["period"], rel=1e-12)
    assert d["route_kind"] == "simulate" and "another gait" in d["route"]


@pytest.mark.slow
def test_slope_sweep_locates_the_period_doubling_of_the_independent_computation(tmp_path):
    from reference import compass_gait as ref
    r = hopleg("sweep", "--config", COMPASS, "--param", "ground.slope_deg", "--from", "-5",
               "--to", "-3", "--step", "0.25", "--json", "--out", str(tmp_path / "s"))
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    pd = [b for b in d["bifurcations"] if b["type"] == "period_doubling"]
    assert len(pd) == 1 and pd[0]["located"]
    gammas = [math.radians(g) for g in (4.25, 4.3, 4.35, 4.4, 4.45)]
    branch = ref.continuation([math.radians(3.0 + 0.25 * k) for k in range(5)] + gammas)
    g_pd, _, _ = ref.locate_period_doubling(branch)
    assert -pd[0]["value"] == pytest.approx(math.degrees(g_pd), abs=0.01)
    # the walk goes on past it: unstable period-one gaits down to -5 degrees
    values = [p["value"] for p in d["points"]]
    assert min(values) == pytest.approx(-5.0) and not d["points"][0]["stable"]
    assert all(p["stable"] for p in d["points"] if p["value"] > pd[0]["value"])
    assert (tmp_path / "s" / "sweep.json").exists()


def test_simulate_prints_per_step_records():
    r = hopleg("simulate", "--config", COMPASS, "--hops", "3", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["status"] == "completed" and d["start"] == "orbit" and len(d["hops"]) == 3
    for h in d["hops"]:
        assert h["energy_lost_at_impact"] == pytest.approx(h["potential_energy_released"],
                                                           rel=1e-8)
        assert abs(h["energy_drift"]) < 1e-8


@pytest.mark.parametrize("edit, key", [
    (('stance = "foot_1"', 'stance = "toe"'), "model.stance"),
    (('controller = "none"', 'controller = "nowhere:Ctl"'), "model.controller"),
    (('leg_2 = { from = "leg_1" }', 'leg_2 = { from = "leg_1", sign = 2 }'),
     "model.relabel.leg_2.sign"),
])
def test_bad_descriptions_are_one_line_errors_and_write_nothing(tmp_path, edit, key):
    src = (ROOT / COMPASS).read_text().replace(
        'urdf = "robots/compass_gait.urdf"',
        f'urdf = "{ROOT / "hopleg_pin/data/robots/compass_gait.urdf"}"')
    f = tmp_path / "bad.toml"
    f.write_text(src.replace(*edit))
    out = tmp_path / "out"
    r = hopleg("orbit", "--config", str(f), "--out", str(out))
    assert r.returncode == 2 and "Traceback" not in r.stderr
    line = r.stderr.strip().splitlines()[-1]
    assert key in line and str(f) in line
    assert not (out / "orbit.json").exists()


def test_a_urdf_that_does_not_parse(tmp_path):
    (tmp_path / "r.urdf").write_text("<robot name='x'><link name='a'>")
    src = (ROOT / COMPASS).read_text().replace('urdf = "robots/compass_gait.urdf"',
                                               'urdf = "r.urdf"')
    (tmp_path / "r.toml").write_text(src)
    r = hopleg("orbit", "--config", str(tmp_path / "r.toml"))
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "model.urdf" in r.stderr and "does not parse" in r.stderr


def test_no_gait_uphill_is_reported_not_raised():
    r = hopleg("orbit", "--config", COMPASS, "--set", "ground.slope_deg=3")
    assert r.returncode == 1 and "Traceback" not in r.stderr
    assert "no gait" in r.stdout


def test_plot_trajectory_of_a_robot(tmp_path):
    pytest.importorskip("matplotlib")
    r = hopleg("plot", "trajectory", "--config", COMPASS, "--hops", "3", "--out",
               str(tmp_path), "--no-svg")
    assert r.returncode == 0, r.stderr
    meta = json.loads((tmp_path / "trajectory.json").read_text())
    assert meta["steps"] == 3 and meta["status"] == "completed" and len(meta["strikes"]) == 3
    header = (tmp_path / "trajectory.csv").read_text().splitlines()[0].split(",")
    assert header[:5] == ["t_s", "hip_x", "hip_z", "leg_1", "leg_2"]
    assert (tmp_path / "trajectory.png").stat().st_size > 10_000


@pytest.mark.parametrize("cmd", [["info"], ["paper-check", "--no-points"]])
def test_a_leg_only_command_names_what_takes_a_robot(cmd):
    r = hopleg(*cmd, "--config", COMPASS)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "describes a robot" in r.stderr and "orbit, simulate, sweep, map, tune, view" in r.stderr


def test_from_scratch_skips_the_stored_orbit_and_sensitivity_is_refused(tmp_path):
    """A description with a stored orbit for exactly these parameters: without
    --from-scratch Newton starts there, with it the start is simulated; --sensitivity (the
    leg's orbit sensitivities) is one line naming the flag."""
    src = ROOT / COMPASS
    toml = tmp_path / "compass.toml"
    text = src.read_text().replace('[model]\n', '[model]\norbits = "orbits.json"\n', 1)
    toml.write_text(text.replace('urdf = "', f'urdf = "{src.parent}/', 1))
    first = hopleg("orbit", "--config", str(toml), "--set", "ground.slope_deg=-3", "--json")
    assert first.returncode == 0, first.stderr
    from hopleg_pin.robot.api import robot_params
    from hopleg_pin.robot.cache import store_orbit
    p = robot_params(toml, None, {"ground.slope_deg": -3.0})
    store_orbit(p, "gait", json.loads(first.stdout)["touchdown_state"], {})
    cached = hopleg("orbit", "--config", str(toml), "--set", "ground.slope_deg=-3", "--json")
    scratch = hopleg("orbit", "--config", str(toml), "--set", "ground.slope_deg=-3", "--json",
                     "--from-scratch")
    assert json.loads(cached.stdout)["route_kind"] == "cache"
    d = json.loads(scratch.stdout)
    assert d["route_kind"] == "simulate" and "stored orbit" not in scratch.stderr
    assert d["period"] == pytest.approx(json.loads(cached.stdout)["period"], rel=1e-9)
    r = hopleg("orbit", "--config", str(toml), "--sensitivity", "control.Kv")
    assert r.returncode != 0 and "Traceback" not in r.stderr
    assert "--sensitivity" in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_the_stored_orbits_digest_ignores_the_start_not_the_controller():
    """Where a search from scratch starts changes no orbit; a controller option does."""
    import dataclasses
    from hopleg_pin.robot.api import robot_params
    from hopleg_pin.robot.cache import params_digest
    p = robot_params(ROOT / "hopleg_pin/data/biped_deleva1996_male.toml", "run_tuck")
    start = tuple((j, q + 0.1, v) for j, q, v in p.model.start)
    moved = dataclasses.replace(p, model=dataclasses.replace(p.model, start=start,
                                                                start_steps=5))
    assert params_digest(moved) == params_digest(p)
    other = robot_params(ROOT / "hopleg_pin/data/biped_deleva1996_male.toml", "run_tuck",
                         {"controller.flight_leading_knee": "extend"})
    assert params_digest(other) != params_digest(p)


def test_a_runners_orbit_prints_its_phases_not_a_walkers_scuffing():
    r = hopleg("orbit", "--config", str(ROOT / "examples" / "hopper.toml"))
    assert r.returncode == 0, r.stderr
    assert "flight time" in r.stdout and "duty factor" in r.stdout
    assert "body weights" in r.stdout and "scuffing" not in r.stdout
