"""The start policy (studies/start.py): a named case with changed parameters gives that
case's family, and the route says how the orbit was found and from where."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from hopleg_pin import load_params
from hopleg_pin.config import replace_path
from hopleg_pin.studies import start as start_mod
from hopleg_pin.studies.orbit import OrbitProblem, unknowns_of
from hopleg_pin.studies.start import nearest_case, start_orbit

FEMALE = "hopleg_pin/data/deleva1996_female.toml"


def _returns(p, orbit) -> float:
    """|residual| of one plain period from the orbit's touchdown state at ``p`` (a fresh
    problem, no variational equations): an orbit of these parameters returns to itself."""
    return float(np.linalg.norm(OrbitProblem(p).plain_residual(
        unknowns_of(orbit.touchdown_state))))


def test_exact_parameters_use_the_cache_entry():
    st = start_orbit(load_params().case("B"), "B", analyse=False)
    assert st.converged and st.kind == "cache" and st.from_case == "B"
    assert "these exact parameters" in st.route


def test_a_target_within_the_first_step_is_newton_from_the_named_case():
    p = replace_path(load_params().case("A"), "control.Kv", 0.405)   # relative 0.0124
    st = start_orbit(p, "A", analyse=False)
    assert st.converged and st.kind == "case" and st.from_case == "A"
    assert st.route.startswith("Newton from case A's cached orbit")
    assert "control.Kv 0.4 -> 0.405" in st.route
    assert st.from_parameters == {"control.Kv": 0.4}
    assert _returns(p, st.orbit) < 1e-8


def test_a_target_beyond_the_first_step_is_walked_from_the_named_case(monkeypatch):
    """K_v 0.4 -> 0.45 is beyond NEWTON_RADIUS: the route is the line walk from case A,
    and the walk (not a Newton jump from A's state) is what the policy calls."""
    p = replace_path(load_params().case("A"), "control.Kv", 0.45)
    walks = []
    real = start_mod.line_walk

    def spy(start, target, u0, name, **kw):
        walks.append((name, start.control.Kv, target.control.Kv))
        return real(start, target, u0, name, **kw)

    monkeypatch.setattr(start_mod, "line_walk", spy)
    st = start_orbit(p, "A", analyse=False)
    assert walks == [("A", 0.4, 0.45)]
    assert st.converged and st.kind == "case" and not st.other_family_possible
    assert st.route.startswith("continued from case A's cached orbit along the straight line")
    assert _returns(p, st.orbit) < 1e-8


def test_without_a_case_the_nearest_cached_case_is_the_start():
    base = load_params()
    assert nearest_case(replace_path(base.case("C"), "control.Kv", -0.35)) == "C"
    p = replace_path(base.case("B"), "control.E0", 990.0)      # relative distance 0.01
    assert nearest_case(p) == "B"
    st = start_orbit(p, None, analyse=False)
    assert st.converged and st.from_case == "B" and st.kind == "case"
    assert st.route.startswith("Newton from case B's cached orbit")


def test_no_straight_line_is_said_in_the_route():
    """A switch (a bool) differs from every cached case: no walk joins them; Newton from the
    named case's state is route 5, and the route says it may converge onto another family."""
    p = replace_path(load_params().case("A"), "readings.stance_dampers", True)
    st = start_orbit(p, "A", analyse=False, search=False)
    assert st.converged and st.kind == "case, no line" and st.from_case == "A"
    assert "readings.stance_dampers differs" in st.route and "another family" in st.route
    assert st.other_family_possible and st.record()["route_may_leave_family"]
    assert _returns(p, st.orbit) < 1e-8


@pytest.mark.slow
def test_case_a_near_its_period_doubling_is_case_a_s_family():
    """Newton from A's cached orbit (K_v = 0.4) at K_v = 0.7728 converges onto another
    orbit (spectral radius 97.8, v = 1.40 m/s, period 0.857 s); case A's family, which the
    K_v sweep walks, is stable there just before its period doubling at 0.7733."""
    r = subprocess.run([sys.executable, "-m", "hopleg_pin.cli", "orbit", "--case", "A",
                        "--set", "control.Kv=0.7728", "--json"], capture_output=True,
                       text=True, timeout=900)
    assert r.returncode == 0, r.stderr[-2000:]
    d = json.loads(r.stdout)
    assert d["converged"] and d["stable"]
    assert d["spectral_radius"] == pytest.approx(0.998, abs=2e-3)
    assert d["mean_velocity"] == pytest.approx(2.160, abs=2e-3)
    assert d["period"] == pytest.approx(0.5415, abs=1e-3)
    assert d["route_kind"] == "case" and d["route_from_case"] == "A"
    assert d["route_from_parameters"] == {"control.Kv": 0.4}
    assert "continued from case A's cached orbit" in d["route"]


def test_female_table_case_a_is_its_own_cache_entry():
    """The female table's A is one documented orbit: the cache entry derived by simulating
    from the standing start at its parameters (scripts/build_orbit_cache.py), v = 1.724 m/s.
    Another stable orbit coexists there (v = 1.760 m/s, radius 0.707, reached from the male
    table's orbits by Newton or by a walk that jumps an event change)."""
    target = load_params(FEMALE).case("A")
    st = start_orbit(target, "A")
    assert st.converged and st.kind == "cache" and st.from_case == "deleva1996_female:A"
    assert st.orbit.hop.mean_velocity == pytest.approx(1.724, abs=2e-3)
    assert st.orbit.spectral_radius == pytest.approx(0.751, abs=2e-3)


def test_a_changed_female_case_is_walked_from_the_female_entry():
    """K_v 0.4 -> 0.42 on the female table: the nearest cache entry of case A is the
    female table's own (not the male table's A at relative distance ~0.5)."""
    target = replace_path(load_params(FEMALE).case("A"), "control.Kv", 0.42)
    st = start_orbit(target, "A", analyse=False)
    assert st.converged and st.kind == "case" and st.from_case == "deleva1996_female:A"
    assert "deleva1996_female: control.Kv 0.4 -> 0.42" in st.route
    assert st.from_parameters == {"control.Kv": 0.4}
    assert _returns(target, st.orbit) < 1e-8
