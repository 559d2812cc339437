"""The seam of contacts and ground: the hybrid system assembled with other contact points
and another ground, simulated (no leg-physics claims beyond the contact's own laws: a
pinned point stays put, an inelastic impact stops it and loses energy, guards and their
gradients, lift-off at zero normal force)."""

from __future__ import annotations

import numpy as np
import pytest

from hopleg_pin import load_params
from hopleg_pin.leg.body.contact import ContactPoint
from hopleg_pin.leg.body.ground import PlaneGround
from hopleg_pin.leg.body.leg import Leg
from hopleg_pin.hybrid.engine import run_hybrid
from hopleg_pin.leg.hybrid.leg_system import LegHybridSystem, is_stance
from hopleg_pin.leg.cache import load_cache
from conftest import random_state
from test_jacobians import assert_close, fd_jac


@pytest.fixture(scope="module")
def leg_A():
    return Leg(load_params().case("A"))


@pytest.fixture(scope="module")
def toe_and_ankle(leg_A):
    """Case A's orbit with a second contact point at the ankle B: B goes below the ground
    in stance (MODEL_NOTES: the heel ~3 cm below), so it touches down."""
    s = LegHybridSystem(leg_A, contacts=(ContactPoint("toe", "A"), ContactPoint("ankle", "B")))
    x0 = np.array(load_cache()["A"]["touchdown_state"])
    run = run_hybrid(s, s.stance_after_impact(x0), s.impact(x0), t_max=1.0,
                     stop=lambda e: e.name == "liftoff", rtol=1e-10, atol=1e-10)
    return s, run


def test_second_contact_touches_down_holds_and_lifts_off(toe_and_ankle):
    s, run = toe_and_ankle
    assert run.status.value == "completed", run.message
    names = [e.name for e in run.events]
    assert "touchdown_ankle" in names and "liftoff_ankle" in names
    assert names.index("touchdown_ankle") < names.index("liftoff_ankle") < len(names) - 1
    assert names[-1] == "liftoff"
    both = [a for a in run.arcs if is_stance(a.mode) and a.mode[3:] == (("toe", "ankle"),)]
    assert both
    ankle = s.contacts[1]
    for arc in both:
        np.testing.assert_array_equal(arc.x[:, :2], np.broadcast_to(arc.x[0, :2],
                                                                    (len(arc.t), 2)))
        assert np.abs([ankle.height(x) for x in arc.x]).max() < 1e-9


def test_second_contact_impact_stops_the_point_and_loses_energy(toe_and_ankle, leg_A):
    s, run = toe_and_ankle
    ev = next(e for e in run.events if e.name == "touchdown_ankle")
    ankle = s.contacts[1]
    assert abs(ankle.height(ev.x_minus)) < 1e-12
    n_minus = ankle.height_gradient(ev.x_minus)[:6] @ ev.x_minus[6:]
    n_plus = ankle.height_gradient(ev.x_plus)[:6] @ ev.x_plus[6:]
    assert n_minus < -1e-3 and abs(n_plus) < 1e-9
    np.testing.assert_array_equal(ev.x_plus[:6], ev.x_minus[:6])
    assert ev.x_plus[6] == ev.x_plus[7] == 0.0            # the toe stays pinned
    T = [leg_A.kinetic_energy(x[:6], x[6:]) for x in (ev.x_minus, ev.x_plus)]
    assert T[1] < T[0]
    # the lift-off of the ankle: its normal force crosses zero
    lo = next(e for e in run.events if e.name == "liftoff_ankle")
    assert abs(s.contact_forces(lo.x_minus, lo.mode_before)[1][1]) < 1e-6


def test_a_single_other_contact_has_analytic_jacobians(leg_A):
    """The ankle as the only contact: the chain rule through the contact set's Pinocchio
    derivatives holds for a point that is not the root of the chain."""
    s = LegHybridSystem(leg_A, contacts=(ContactPoint("ankle", "B"),))
    key = ("stance", 1, -1)
    rng = np.random.default_rng(21)
    for _ in range(2):
        x = np.concatenate(random_state(rng, leg_A, vscale=2.0))
        f, J = s.jacobians.stance_rhs_jacobian(x, key)
        np.testing.assert_allclose(f, s.stance_rhs(x, 1, -1), rtol=1e-12, atol=1e-10)
        assert_close(J, fd_jac(lambda y: s.stance_rhs(y, 1, -1), x), what="ankle stance")
        assert_close(s.jacobians.liftoff_gradient(x, key),
                     fd_jac(lambda y: s.contact_force(y, key)[1], x)[0], what="ankle lift-off")
        assert_close(s.impact_jacobian(x), fd_jac(s.impact, x), what="ankle impact")
        assert_close(s.contacts[0].height_gradient(x), fd_jac(s.contacts[0].height, x)[0],
                     what="ankle height")
    assert s.contacts[0].pinned == () and s.contact_set(("ankle",)).pinned == ()


def test_inclined_ground_guard_forces_and_a_stance(leg_A):
    """The tiptoe on a ground of slope 0.1 rad: the touchdown guard is the distance along
    the normal, the force splits into tangent and normal, lift-off at zero normal force."""
    g = PlaneGround(slope=0.1)
    n, t = g.normal, g.tangent
    assert n @ t == pytest.approx(0.0, abs=1e-16) and n @ n == pytest.approx(1.0)
    assert g.distance(1.0, np.tan(0.1)) == pytest.approx(0.0, abs=1e-15)
    assert np.allclose(g.split(*(3.0 * t + 2.0 * n)), (3.0, 2.0))
    s = LegHybridSystem(leg_A, ground=g)
    toe = s.contacts[0]
    x = np.array(load_cache()["A"]["touchdown_state"])
    assert toe.height(x) == 0.0                            # x_A = z_A = 0 lies on it
    assert_close(toe.height_gradient(x), fd_jac(toe.height, x)[0], what="slope height")
    run = run_hybrid(s, s.stance_after_impact(x), s.impact(x), t_max=1.0,
                     stop=lambda e: e.name == "liftoff", rtol=1e-10, atol=1e-10)
    assert run.status.value == "completed" and run.events[-1].name == "liftoff"
    lo = run.events[-1]
    F = s.contact_force(lo.x_minus, lo.mode_before)
    assert abs(F[1]) < 1e-6
    # Newton for the whole leg: F_t t + F_n n = M (a_G - g); the friction the stance needs
    arc = next(a for a in run.arcs if is_stance(a.mode) and len(a.t) > 4)
    key = arc.mode
    for x in arc.x[1:-1:max(1, len(arc.t) // 3)]:
        Ft, Fn = s.contact_force(x, key)
        f = s.stance_rhs(x, key[1], key[2])
        h = 1e-6
        xp, xm = x + h * f, x - h * f
        aG = (leg_A.com_velocity(xp[:6], xp[6:]) - leg_A.com_velocity(xm[:6], xm[6:])) / (2 * h)
        np.testing.assert_allclose(Ft * t + Fn * n,
                                   leg_A.mass * (aG + np.array([0.0, leg_A.params.body.gravity])),
                                   atol=1e-5 * max(1.0, abs(Fn)))
        cs = s.contact_set(s.primary)
        assert cs.friction_ratios(cs.data.lambda_c)[0] == pytest.approx(abs(Ft / Fn), rel=1e-9)
