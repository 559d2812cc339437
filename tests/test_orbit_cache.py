"""The shipped orbit cache re-derived from scratch (slow: simulates hundreds of hops and
continues the orbit in P_Pi)."""

from __future__ import annotations

import numpy as np
import pytest

from hopleg_pin import load_params
from hopleg_pin.studies.cache import load_cache, params_digest
from hopleg_pin.studies.homotopy import HOLD_ROUTE, homotopy_orbit, params_at, start_guess
from hopleg_pin.studies.orbit import find_orbit

pytestmark = pytest.mark.slow


def test_held_wheel_start_rederived():
    entry = load_cache()["B_held"]
    p = params_at(load_params().case("B"), 0, 0.0, HOLD_ROUTE.stages)
    assert entry["params_digest"] == params_digest(p)
    res = find_orbit(p, start_guess(p, HOLD_ROUTE.start_hops, False), analyse=False)
    assert res.converged
    np.testing.assert_allclose(res.touchdown_state, entry["touchdown_state"], atol=1e-6)


def test_case_B_rederived_by_the_default_route(tmp_path):
    entry = load_cache()["B"]
    p = load_params().case("B")
    assert entry["params_digest"] == params_digest(p)
    h = homotopy_orbit(p, checkpoint=tmp_path / "ck.json")
    assert h.status == "converged", (h.status, h.message)
    np.testing.assert_allclose(h.orbit.touchdown_state, entry["touchdown_state"], atol=1e-6)
    assert (tmp_path / "ck.json").exists()
