"""The shipped orbit cache re-derived from scratch (slow: simulates hundreds of hops and
continues the orbit in P_Pi)."""

from __future__ import annotations

import numpy as np
import pytest

from hopleg_pin import load_params
from hopleg_pin.params import replace_path
from hopleg_pin.studies.cache import load_cache, params_digest
from hopleg_pin.studies.homotopy import (HOLD_ROUTE, PPI_ROUTE, first_orbit, homotopy_orbit,
                                         params_at, start_guess)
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
    h = first_orbit(p, checkpoint=tmp_path / "ck.json", from_nearest=False)
    assert h.converged, (h.describe(), h.message)
    np.testing.assert_allclose(h.orbit.touchdown_state, entry["touchdown_state"], atol=1e-6)


def test_held_wheel_start_rederived():
    entry = load_cache()["B_held"]
    p = replace_path(params_at(load_params().case("B"), 0, 0.0, HOLD_ROUTE.stages), SPIN, True)
    assert entry["params_digest"] == params_digest(p)
    res = find_orbit(p, start_guess(p, HOLD_ROUTE.start_hops, False), analyse=False)
    assert res.converged
    np.testing.assert_allclose(res.touchdown_state, entry["touchdown_state"], atol=1e-6)


def test_case_B_with_wheel_spin_rederived_by_the_ppi_route(tmp_path):
    """Wheel spin in Pi_A: simulation at B's gains does not settle; the P_Pi route (stable
    orbit at P_Pi = 0.002, continued to 0.01) finds the cached orbit, checkpointing."""
    entry = load_cache()["B_spin"]
    p = replace_path(load_params().case("B"), SPIN, True)
    assert entry["params_digest"] == params_digest(p)
    h = homotopy_orbit(p, route=PPI_ROUTE, checkpoint=tmp_path / "ck.json")
    assert h.converged, (h.describe(), h.message)
    np.testing.assert_allclose(h.orbit.touchdown_state, entry["touchdown_state"], atol=1e-6)
    assert (tmp_path / "ck.json").exists()
