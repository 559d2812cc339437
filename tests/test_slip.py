"""Slip of the tiptoe (issue 12, leg/hybrid/slip.py): ``contact.friction`` mu. mu = inf is the
paper's sticking model unchanged; a low mu makes the impact slide (impulse on the cone's
edge) and the stance slide (friction at the cone's edge against the sliding velocity)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from hopleg_pin import load_params, replace_path
from hopleg_pin.leg.body.leg import Leg
from hopleg_pin.leg.hybrid.leg_system import LegHybridSystem
from hopleg_pin.leg.hybrid.simulate import simulate
from hopleg_pin.leg.hybrid.slip import is_sliding
from hopleg_pin.leg.cache import load_cache
from hopleg_pin.studies.orbit import find_orbit

GOLDEN = Path(__file__).with_name("data") / "orbit_golden.json"
MU = 0.3


def with_mu(p, mu):
    return replace_path(p, "contact.friction", mu)


def test_mu_infinite_is_the_sticking_orbit_unchanged():
    p = with_mu(load_params().case("A"), math.inf)
    assert LegHybridSystem(Leg(p)).slip is None
    gold = json.loads(GOLDEN.read_text())["A"]
    res = find_orbit(p, np.array(load_cache()["A"]["touchdown_state"]))
    assert res.converged and res.iterations == gold["iterations"]
    assert abs(res.hop.period - gold["period"]) < 1e-12
    np.testing.assert_allclose(res.touchdown_state, gold["touchdown_state"], rtol=0, atol=1e-12)
    h = res.hop
    assert not h.impact_slipped and h.slip_time == 0.0 and h.slip_distance == 0.0
    with pytest.raises(Exception, match=r"contact.friction: got 0.0; allowed: > 0"):
        with_mu(p, 0.0)


@pytest.fixture(scope="module")
def low_mu():
    p = with_mu(load_params().case("A"), MU)
    x0 = np.array(load_cache()["A"]["touchdown_state"])
    sim = simulate(p, hops=1, x0=x0, sample_dt=2e-3)
    return p, x0, sim


def test_sliding_impact_on_the_cone_edge_with_momentum_balance(low_mu):
    p, x0, _ = low_mu
    leg = Leg(p)
    s = LegHybridSystem(leg)
    Pt_stick, Pn_stick = s.slip.sticking_impulse(x0)
    assert abs(Pt_stick) > MU * Pn_stick               # A's touchdown needs mu ~ 1.9
    xp = s.impact(x0)
    Pt, Pn = s.impulse(x0)
    assert Pn > 0 and abs(Pt) == pytest.approx(MU * Pn, rel=1e-12)
    np.testing.assert_array_equal(xp[:6], x0[:6])
    assert abs(xp[7]) < 1e-12                           # no normal velocity (flat: z_A')
    key = s.stance_after_impact(x0)
    assert is_sliding(key) and np.sign(xp[6]) == key[4] and abs(xp[6]) > 1e-3
    assert Pt * xp[6] < 0                               # friction against the sliding
    # the impulse is the change of the whole leg's linear momentum
    dv = leg.com_velocity(xp[:6], xp[6:]) - leg.com_velocity(x0[:6], x0[6:])
    np.testing.assert_allclose(leg.mass * dv, [Pt, Pn], rtol=1e-9, atol=1e-9)
    assert leg.kinetic_energy(xp[:6], xp[6:]) < leg.kinetic_energy(x0[:6], x0[6:])
    J = s.impact_jacobian(x0)
    assert np.all(np.isfinite(J)) and J.shape == (12, 12)


def test_a_stance_slips_at_low_mu(low_mu):
    """The toe slides after the impact, sticks, slips again before lift-off; while sliding
    it stays on the ground, the friction is on the cone's edge against the sliding velocity
    and the ground force is the leg's momentum rate (Newton)."""
    p, x0, sim = low_mu
    leg = Leg(p)
    s = LegHybridSystem(leg)
    assert sim.status.value == "completed", sim.message
    names = [e.name for e in sim.run.events]
    assert "stick" in names and "slip" in names
    assert names.index("stick") < names.index("slip") < names.index("liftoff")
    h = sim.hops[0]
    assert h.impact_slipped and h.slip_time > 0.01 and h.slip_distance != 0.0
    g = np.array([0.0, p.body.gravity])
    sliding = [a for a in sim.run.arcs if is_sliding(a.mode)]
    assert sliding
    for arc in sliding:
        assert np.abs(arc.x[:, 1]).max() < 1e-9          # on the ground
        assert np.ptp(arc.x[:, 0]) > 0.0                  # moving along it
        for x in arc.x[1:-1:max(1, len(arc.t) // 4)]:
            Ft, Fn = s.contact_force(x, arc.mode)
            assert Fn > 0 and abs(Ft) == pytest.approx(MU * Fn, rel=1e-12)
            assert Ft * x[6] < 0
            f = s.mode(arc.mode).rhs(x)
            eps = 1e-6
            xp, xm = x + eps * f, x - eps * f
            aG = (leg.com_velocity(xp[:6], xp[6:]) - leg.com_velocity(xm[:6], xm[6:])) / (2 * eps)
            np.testing.assert_allclose([Ft, Fn], leg.mass * (aG + g), atol=1e-4 * abs(Fn))
    # the stick event: tangential velocity zero, and after it the force is inside the cone
    ev = sim.run.events[names.index("stick")]
    assert abs(ev.x_minus[6]) < 1e-9 and not is_sliding(ev.mode_after)
    Ft, Fn = s.contact_force(ev.x_plus, ev.mode_after)
    assert abs(Ft) <= MU * Fn
    # the slip event: the sticking force reaches the cone's edge
    ev = sim.run.events[names.index("slip")]
    Ft, Fn = s.contact_force(ev.x_minus, ev.mode_before)
    assert abs(Ft) == pytest.approx(MU * Fn, rel=1e-6)
    assert is_sliding(ev.mode_after) and ev.mode_after[4] == (-1 if Ft > 0 else 1)
