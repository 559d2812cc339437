"""The Python API (hopleg_pin.simulate / orbit / sweep): one convention for the parameters,
frozen records back, the orbit's touchdown state as the default start, plausibility."""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys
import warnings

import numpy as np
import pytest

import hopleg_pin as hl
from hopleg_pin import api
from hopleg_pin.leg.cache import load_cache


def test_names_are_exported_lazily():
    for name in ("simulate", "orbit", "sweep", "OrbitResult", "SweepResult", "get_path",
                 "replace_paths", "ImplausibleRunWarning"):
        assert name in hl.__all__ and getattr(hl, name) is not None
    assert hl.simulate is api.simulate and hl.orbit is api.orbit and hl.sweep is api.sweep
    code = ("import sys, hopleg_pin as hl; hl.get_path; hl.orbit; "
            "assert 'pinocchio' not in sys.modules, 'eager import'")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr


def test_set_is_the_cli_set():
    p = api.resolve_params(case="A", set={"control.Kv": 0.3, "springs.alpha12_deg": 85})
    ref = hl.replace_path(hl.replace_path(hl.load_params().case("A"), "control.Kv", 0.3),
                          "springs.alpha12_deg", 85)
    assert p == ref and p.springs.alpha12 == pytest.approx(math.radians(85))
    with pytest.raises(hl.InputError, match="control.nope"):
        api.resolve_params(set={"control.nope": 1})


def test_simulate_starts_on_the_orbit():
    """Default start: the cached orbit of A, so every hop repeats the first (a fixed point
    of the section map), unlike the standing start's transient."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")            # no plausibility warning on the orbit
        res = hl.simulate(case="A", hops=2)
    x0 = np.array(load_cache()["A"]["touchdown_state"])
    h0, h1 = res.hops
    np.testing.assert_allclose(h0.touchdown_state, x0, atol=1e-7)
    np.testing.assert_allclose(np.delete(h1.touchdown_state, 0), np.delete(x0, 0), atol=1e-6)
    assert h0.apex_height == pytest.approx(h1.apex_height, abs=1e-7) and h0.apex_height < 1.0
    rest = hl.simulate(case="A", hops=1, start="rest")
    assert rest.hops[0].apex_height > 1.5         # the transient: the leg swings up to 2 m
    # x0 still wins over start=
    same = hl.simulate(case="A", hops=1, x0=x0, start="rest")
    assert same.hops[0].apex_height == pytest.approx(h0.apex_height, abs=1e-9)
    with pytest.raises(hl.InputError, match="start"):
        hl.simulate(case="A", hops=1, start="standing")


@pytest.fixture(scope="module")
def orbit_A():
    return hl.orbit(case="A")


def test_orbit_returns_the_frozen_record_of_the_start_policy(orbit_A):
    orb = orbit_A
    assert isinstance(orb, hl.OrbitResult) and orb.converged and orb.stable
    assert orb.spectral_radius == pytest.approx(0.747, abs=2e-3)
    with pytest.raises(dataclasses.FrozenInstanceError):
        orb.status = "x"
    # an override by dotted path gives the orbit at those parameters: simulating one period
    # from its touchdown state returns to it
    o3 = hl.orbit(case="A", set={"control.Kv": 0.3})
    assert o3.converged and o3.params.control.Kv == 0.3
    back = hl.simulate(o3.params, hops=1, x0=o3.touchdown_state).hops
    assert back[0].mean_velocity == pytest.approx(o3.hop.mean_velocity, rel=1e-7)
    assert o3.hop.mean_velocity < orb.hop.mean_velocity      # slower at smaller K_v


def test_orbit_not_found_is_a_record_not_an_exception(monkeypatch):
    from hopleg_pin.studies import homotopy
    seen = []

    def no_first_orbit(target, **kw):
        seen.append(target)
        return homotopy.HomotopyResult(homotopy.HomotopyStatus.NO_START, None, (),
                                       "the start simulation fell")

    monkeypatch.setattr(homotopy, "first_orbit", no_first_orbit)
    orb = hl.orbit(case="A", from_scratch=True)
    assert seen and not orb.converged and orb.status == "no start"
    assert "fell" in orb.message and orb.params.control.Kv == 0.4


def test_implausible_names_each_kind_once(orbit_A):
    hop, p = orbit_A.hop, orbit_A.params

    class Run:            # the two fields implausible() reads of a SimulationResult
        params = p
        hops = [hop, dataclasses.replace(hop, index=1, energy_before_impact=1.06e5,
                                         cmske=1.6e4, apex_height=10.0),
                dataclasses.replace(hop, index=2, energy_before_impact=2e5)]

    assert api.implausible(type("R", (), dict(params=p, hops=[hop]))()) == ()
    msgs = api.implausible(Run())
    assert len(msgs) == 3            # energy, T_c, apex; each once, at its first hop
    energy, tc, apex = msgs
    assert "energy before impact E = 1.06e+05 J at hop 1" in energy and "2000 J" in energy
    assert "T_c = 1.6e+04 J at hop 1" in tc and "500 J" in tc
    assert "apex height" in apex and "10 m" in apex and "3 leg lengths" in apex
    ratio = api.implausible(type("R", (), dict(params=p, hops=[
        dataclasses.replace(hop, cmske_ratio=0.6)]))())
    assert len(ratio) == 1 and "T_c / T = 60 %" in ratio[0] and "50 %" in ratio[0]


@pytest.mark.slow
def test_simulate_warns_when_the_run_leaves_the_sensible_range():
    """The issue's run: K_v = 5 from rest completes with E = 1e5 J at hop 1."""
    with pytest.warns(hl.ImplausibleRunWarning) as rec:
        res = hl.simulate(set={"control.Kv": 5.0}, hops=2, start="rest")
    assert res.status.value == "completed"
    assert res.hops[1].energy_before_impact > 2 * res.params.control.E0
    texts = [str(w.message) for w in rec if w.category is hl.ImplausibleRunWarning]
    assert any(t.startswith("energy before impact") for t in texts)
    assert len(texts) == len({t.split(" = ")[0] for t in texts})    # one per kind


@pytest.mark.slow
def test_sweep_outside_the_case_value_walks_in_as_the_command_does(tmp_path):
    """hl.sweep over [0.5, 0.55] from case A (K_v = 0.4): A's branch walked to 0.5 first;
    only the range's orbits are points, and they are A's family (v grows with K_v)."""
    sw = hl.sweep("control.Kv", 0.5, 0.55, 0.05, case="A", out=tmp_path / "s")
    values = sorted(pt.value for pt in sw.points if pt.kind.value != "extra")
    assert values[0] == pytest.approx(0.5) and values[-1] == pytest.approx(0.55)
    assert all(0.5 - 1e-9 <= pt.value <= 0.55 + 1e-9 for pt in sw.points)
    v = {round(pt.value, 6): pt.indicators["mean_velocity"] for pt in sw.points}
    assert v[0.55] > v[0.5] > 1.37                      # beyond A's 1.37 m/s at 0.4
    assert (tmp_path / "s" / "walk_in.json").exists()
