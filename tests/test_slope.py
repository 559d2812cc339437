"""Inclined ground (issue 12): ``ground.slope_deg``, a plane through the origin tilted under
a world gravity along -z. The guard, the lift-off, the energy datum (the plane beneath the
tiptoe), the feasibility height and the orbit's symmetry follow the plane."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from hopleg_pin import load_params, replace_path
from hopleg_pin.analysis import match_multipliers
from hopleg_pin.leg.body.leg import Leg
from hopleg_pin.hybrid.engine import run_hybrid
from hopleg_pin.leg.hybrid.leg_system import FLIGHT, LegHybridSystem, is_stance
from hopleg_pin.config import ParameterError
from hopleg_pin.leg.params import params_from_dict
from hopleg_pin.leg.cache import cached_guess, load_cache
from hopleg_pin.studies.orbit import find_orbit
from conftest import conservative_params, random_state
from test_jacobians import assert_close, fd_jac

GOLDEN = Path(__file__).with_name("data") / "orbit_golden.json"


def sloped(p, deg):
    return replace_path(p, "ground.slope_deg", deg)


def test_slope_parameter_degrees_bounds_and_optional_table():
    p = load_params()
    assert p.ground.slope == 0.0
    q = sloped(p, 5.0)
    assert q.ground.slope == pytest.approx(math.radians(5.0), rel=1e-15)
    with pytest.raises(ParameterError, match=r"ground.slope_deg: got 31; allowed: <= 30 deg"):
        sloped(p, 31)
    with pytest.raises(ParameterError, match="did you mean 'slope_deg'"):
        replace_path(p, "ground.slope", 0.1)
    # the [ground] table is optional in a TOML file; given, it is read in degrees
    import tomllib
    data = tomllib.loads(Path(p.source).read_text())
    data["ground"] = {"slope_deg": -4.0}
    assert params_from_dict(data).ground.slope == pytest.approx(math.radians(-4.0))
    data["ground"] = {"tilt": 1.0}
    with pytest.raises(ParameterError, match=r"ground.tilt: unknown key"):
        params_from_dict(data)
    # a flat ground keeps the cached orbits' digests (exact cache hits)
    assert cached_guess(p.case("A"), "A")[1] is True
    assert cached_guess(sloped(p.case("A"), 0.0), "A")[1] is True
    assert cached_guess(sloped(p.case("A"), 1.0), "A")[1] is False


def test_flat_case_unchanged_to_1e12():
    """slope 0 given explicitly: case A's orbit from its cached state has the golden period
    and state (written before issue 12) to 1e-12, and its monodromy equals, to 1e-12, that
    of the system assembled as before issue 12 (the tiptoe alone on the flat ground, world
    datum of gravity)."""
    from hopleg_pin.leg.body.contact import ContactPoint
    from hopleg_pin.studies.orbit import OrbitProblem, unknowns_of
    gold = json.loads(GOLDEN.read_text())["A"]
    p = sloped(load_params().case("A"), 0.0)
    x0 = np.array(load_cache()["A"]["touchdown_state"])
    res = find_orbit(p, x0)
    assert res.converged and res.iterations == gold["iterations"]
    np.testing.assert_allclose(res.touchdown_state, gold["touchdown_state"], rtol=0, atol=1e-12)
    assert abs(res.hop.period - gold["period"]) < 1e-12
    sec = np.array([complex(*z) for z in gold["section_multipliers"]])
    assert match_multipliers(res.section_multipliers, sec) < 1e-9   # as the golden test
    new, old = OrbitProblem(p), OrbitProblem(p)
    old.system = LegHybridSystem(old.leg, contacts=(ContactPoint("toe", "A"),))
    assert old.system.energy_model._datum is None and new.system.energy_model._datum is None
    M1, DP1, _ = new.monodromy(unknowns_of(x0))
    M0, DP0, _ = old.monodromy(unknowns_of(x0))
    assert np.abs(M1 - M0).max() < 1e-12 and np.abs(DP1 - DP0).max() < 1e-12


@pytest.mark.parametrize("deg", [-12.0, 7.0])
def test_guards_zero_on_the_plane_and_gradients(deg):
    """The toe's and the ankle's touchdown guards are the distance along the normal: zero
    for a point on the plane, the normal offset for a point lifted along the normal."""
    leg = Leg(sloped(load_params(), deg))
    from hopleg_pin.leg.body.contact import ContactPoint
    s = LegHybridSystem(leg, contacts=(ContactPoint("toe", "A", ground=leg_ground(leg)),
                                       ContactPoint("ankle", "B", ground=leg_ground(leg))))
    g = s.ground
    t, n = g.tangent, g.normal
    rng = np.random.default_rng(3)
    for _ in range(3):
        q, v = random_state(rng, leg)
        x = np.concatenate([q, v])
        x[:2] = rng.uniform(-2, 2) * t            # the toe on the plane
        toe, ankle = s.contacts
        assert abs(toe.height(x)) < 1e-14
        x[:2] += 0.07 * n
        assert toe.height(x) == pytest.approx(0.07, abs=1e-14)
        B = leg.points(x[:6])["B"]
        assert ankle.height(x) == pytest.approx(float(n @ B), abs=1e-14)
        for c in (toe, ankle):
            assert_close(c.height_gradient(x), fd_jac(c.height, x)[0], what=f"{c.name} guard")


def leg_ground(leg):
    from hopleg_pin.leg.body.foot import ground_of
    return ground_of(leg.params)


def test_energy_datum_is_the_plane_beneath_the_toe():
    """E = T + m g (z_G - z_ground(x_A)) + springs, and its gradient (the ground law's)."""
    p = sloped(load_params(), 8.0)
    leg = Leg(p)
    s = LegHybridSystem(leg)
    rng = np.random.default_rng(5)
    for _ in range(3):
        q, v = random_state(rng, leg, vscale=2.0)
        x = np.concatenate([q, v])
        world = leg.kinetic_energy(q, v) + leg.gravity_energy(q) + leg.spring_energy(q)
        datum = math.tan(p.ground.slope) * q[0]
        assert s.energy(x) == pytest.approx(world - leg.mass * 9.81 * datum, abs=1e-9)
        E, dE = s.energy_model.value_and_gradient(x)
        assert E == pytest.approx(s.energy(x), abs=1e-12)
        assert_close(dE, fd_jac(s.energy, x)[0], what="energy gradient on a slope")


def test_passive_run_on_a_slope_conserves_energy_in_flight_and_stance():
    """No control: in flight and in stance (the pinned toe does no work) the energy is
    constant; the impact on the inclined plane loses energy; the lift-off is at zero
    normal force."""
    p = sloped(conservative_params(), 10.0)
    leg = Leg(p)
    s = LegHybridSystem(leg)
    q = leg.standing_configuration()
    x = np.concatenate([q, np.zeros(6)])
    x[0], x[1] = 0.0, 0.05                       # 5 cm above the plane, at rest
    x[6] = 0.8                                   # moving forward
    run = run_hybrid(s, FLIGHT, x, t_max=0.6, rtol=1e-11, atol=1e-11,
                     stop=lambda e: e.name == "liftoff")
    names = [e.name for e in run.events]
    assert names[0] == "touchdown", names
    world = lambda y: (leg.kinetic_energy(y[:6], y[6:]) + leg.gravity_energy(y[:6])
                       + leg.spring_energy(y[:6]))
    for arc in run.arcs:
        E = [world(y) for y in arc.x]
        assert np.ptp(E) < 1e-7 * max(1.0, abs(E[0])), (arc.mode, np.ptp(E))
        if is_stance(arc.mode):
            assert np.ptp(arc.x[:, 0]) == 0.0 and np.ptp(arc.x[:, 1]) == 0.0
            assert abs(s.contacts[0].height(arc.x[0])) < 1e-12
    td = run.events[0]
    assert world(td.x_plus) < world(td.x_minus)
    if "liftoff" in names:
        lo = run.events[names.index("liftoff")]
        assert abs(s.contact_force(lo.x_minus, lo.mode_before)[1]) < 1e-6


@pytest.mark.slow
def test_orbit_on_a_slope_fd_monodromy_and_feasibility_above_the_plane():
    """Case A at 1 deg uphill from the flat orbit: converged, the variational multipliers
    agree with finite differences of the section map, the symmetry multiplier is the
    translation along the plane, the ankle height is measured from the plane, and the leg
    climbs: the next touchdown lies on the plane ahead, m g dz above."""
    p = sloped(load_params().case("A"), 1.0)
    res = find_orbit(p, np.array(load_cache()["A"]["touchdown_state"]), check_fd=True)
    assert res.converged, res.message
    assert res.fd_multiplier_max_abs_diff <= 1e-5
    assert not res.floquet.unmatched
    sym = next(t for t in res.floquet.trivial if t.reason == "symmetry")
    assert abs(sym.value - 1.0) < 1e-6
    h = res.hop
    assert h.mean_velocity > 0.5
    leg = Leg(p)
    s = LegHybridSystem(leg)
    from hopleg_pin.leg.hybrid.simulate import simulate
    sim = simulate(p, hops=1, x0=res.touchdown_state)
    x1 = sim.run.events[-1].x_minus
    assert abs(s.contacts[0].height(x1)) < 1e-9
    assert x1[1] == pytest.approx(math.tan(p.ground.slope) * x1[0], abs=1e-9)
    zB = [s.ground.distance(*leg.points(qi)["B"]) for qi in sim.trajectory.q]
    assert sim.hops[0].min_ankle_height == pytest.approx(min(zB), abs=1e-12)
