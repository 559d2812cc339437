"""The shipped orbit cache re-derived from scratch (slow: simulates hundreds of hops and
continues the orbit in P_Pi)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

from hopleg_pin import load_params
from hopleg_pin.analysis import match_multipliers
from hopleg_pin.config import replace_path
from hopleg_pin.leg.cache import load_cache, params_digest
from hopleg_pin.studies.homotopy import HOLD_ROUTE, first_orbit, params_at, start_guess
from hopleg_pin.studies.orbit import find_orbit

pytestmark = pytest.mark.slow
SPIN = "readings.pi_a_wheel_spin"


@pytest.mark.parametrize("case", ["A", "B", "C"])
def test_paper_case_rederived_by_simulation(case, tmp_path):
    """Default reading: the first route (simulate at the case's parameters, then Newton)
    finds the cached orbit."""
    entry = load_cache()[case]
    p = load_params().case(case)
    assert entry["params_digest"] == params_digest(p)
    h = first_orbit(p, checkpoint=tmp_path / "ck.json")
    assert h.converged, (h.describe(), h.message)
    np.testing.assert_allclose(h.orbit.touchdown_state, entry["touchdown_state"], atol=1e-6)


@pytest.mark.parametrize("entry", ["deleva1996_female:A", "deleva1996_male:B"])
def test_shipped_table_case_rederived_by_simulation(entry, tmp_path):
    """The de Leva tables' cases are cached as the standing start's attractor: simulation at
    the case's parameters, then Newton, gives the entry again."""
    config, case = entry.split(":")
    p = load_params(f"hopleg_pin/data/{config}.toml").case(case)
    e = load_cache()[entry]
    assert e["params_digest"] == params_digest(p)
    h = first_orbit(p, checkpoint=tmp_path / "ck.json")
    assert h.converged and h.route == "simulate", (h.describe(), h.message)
    np.testing.assert_allclose(h.orbit.touchdown_state, e["touchdown_state"], atol=1e-6)


def test_held_wheel_start_rederived():
    entry = load_cache()["B_held"]
    p = replace_path(params_at(load_params().case("B"), 0, 0.0, HOLD_ROUTE.stages), SPIN, True)
    assert entry["params_digest"] == params_digest(p)
    res = find_orbit(p, start_guess(p, HOLD_ROUTE.start_hops, False), analyse=False)
    assert res.converged
    np.testing.assert_allclose(res.touchdown_state, entry["touchdown_state"], atol=1e-6)


# ------------------------------------------------------------------------------------------
# Regression: the cached orbits re-solved give the same states and multipliers to 1e-9 as
# when tests/data/orbit_golden.json was written (before the body/hybrid restructuring of
# issue 9). Rewrite it only for a change that is meant to move the orbits:
#     PYTHONPATH=. python tests/test_orbit_cache.py write

GOLDEN = Path(__file__).with_name("data") / "orbit_golden.json"
GOLDEN_CASES = ("A", "B", "C", "B_spin", "C_spin")


def _golden_params(case):
    base = load_params()
    if case.endswith("_spin"):
        return replace_path(base.case(case[0]), SPIN, True)
    return base.case(case)


def _resolve(case) -> dict:
    res = find_orbit(_golden_params(case), np.array(load_cache()[case]["touchdown_state"]))
    return dict(status=str(res.status.value), iterations=res.iterations,
                touchdown_state=[float(a) for a in res.touchdown_state],
                section_multipliers=[[float(z.real), float(z.imag)]
                                     for z in res.section_multipliers],
                nontrivial=[[float(z.real), float(z.imag)] for z in res.floquet.nontrivial],
                period=res.hop.period)


def _complex(pairs):
    return np.array([complex(a, b) for a, b in pairs])


@pytest.mark.parametrize("case", GOLDEN_CASES)
def test_cached_orbit_and_multipliers_unchanged(case):
    gold = json.loads(GOLDEN.read_text())[case]
    r = _resolve(case)
    assert r["status"] == gold["status"] == "converged"
    assert r["iterations"] == gold["iterations"]
    np.testing.assert_allclose(r["touchdown_state"], gold["touchdown_state"], rtol=0,
                               atol=1e-9)
    assert abs(r["period"] - gold["period"]) < 1e-9
    for k in ("section_multipliers", "nontrivial"):
        assert len(r[k]) == len(gold[k])
        assert match_multipliers(_complex(r[k]), _complex(gold[k])) < 1e-9, k


if __name__ == "__main__" and sys.argv[1:] == ["write"]:
    GOLDEN.write_text(json.dumps({c: _resolve(c) for c in GOLDEN_CASES}, indent=1) + "\n")
