"""The fully inelastic, no-slip tiptoe impact (16)-(18) at random descending states.

The reset used by the simulation is LegHybridSystem.impact (Pinocchio impulseDynamics,
r_coeff = 0). It is checked against the laws of an impulsive collision (toe stops, q fixed,
angular momentum about the contact point conserved, the impulse acts only on the contact
rows), against the closed forms of leg/body/impact.py, and the energy lost against CMSKE (18).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from hopleg_pin.leg.body.impact import (cmske, effective_mass, post_impact_velocity,
                                        projection_matrix)
from hopleg_pin.leg.body.leg import GAMMA_Q, T_INV
from hopleg_pin.leg.hybrid.simulate import default_touchdown_state
from conftest import random_state

N = 10


@pytest.fixture(scope="module")
def touchdowns(leg):
    rng = np.random.default_rng(2024)
    out = []
    for _ in range(N):
        q, v = random_state(rng, leg, descending=True, vscale=2.0)
        out.append(np.concatenate([q, v]))
    out.append(default_touchdown_state(leg))
    return out


def test_states_are_descending(touchdowns):
    for x in touchdowns:
        assert x[1] == 0.0 and x[7] < 0.0


def test_impact_stops_toe_and_keeps_q(system, leg, touchdowns):
    for x in touchdowns:
        xp = system.impact(x)
        np.testing.assert_array_equal(xp[:6], x[:6])
        np.testing.assert_allclose(leg.contact_jacobian(x[:6]) @ xp[6:], 0.0, atol=1e-9)
        # Pinocchio's own v+ (before the code zeroes the toe rows) already stops the toe
        qp, vp = leg.to_pin(x[:6], x[6:])
        raw = T_INV @ pin.impulseDynamics(system.model, system.data, qp, vp, system.cmodels,
                                          system.cdatas, 0.0, system.prox)
        np.testing.assert_allclose(raw[:2], 0.0, atol=1e-9)


def test_impact_does_not_change_wheel_rate(system, touchdowns):
    """The absolute wheel angle has no inertial coupling: no jump of thr' at impact."""
    for x in touchdowns:
        assert system.impact(x)[11] == pytest.approx(x[11], abs=1e-9)


def test_kinetic_energy_lost_equals_cmske(system, leg, touchdowns):
    for x in touchdowns:
        q, v = x[:6], x[6:]
        vp = system.impact(x)[6:]
        lost = leg.kinetic_energy(q, v) - leg.kinetic_energy(q, vp)
        Tc = cmske(leg.mass_matrix(q), v)
        assert lost > 0
        assert lost == pytest.approx(Tc, rel=1e-9)


def test_angular_momentum_about_toe_conserved(system, leg, touchdowns):
    """The impulse acts at A: the angular momentum about the contact point is conserved
    (absolute velocities; after the impact the toe is at rest)."""
    for x in touchdowns:
        q, v = x[:6], x[6:]
        vp = system.impact(x)[6:]
        before = leg.angular_momentum_about_tiptoe(q, v, relative=False, wheel_spin=True)
        after = leg.angular_momentum_about_tiptoe(q, vp, relative=False, wheel_spin=True)
        assert after == pytest.approx(before, rel=1e-9, abs=1e-9)


def test_pinocchio_impulse_dynamics_equals_projection_formula(system, leg, touchdowns):
    for x in touchdowns:
        q, v = x[:6], x[6:]
        H = leg.mass_matrix(q)
        vp_formula = post_impact_velocity(H, v)
        np.testing.assert_allclose(system.impact(x)[6:], vp_formula,
                                   atol=1e-9 * max(1.0, np.abs(v).max()))
        np.testing.assert_allclose(vp_formula, (np.eye(6) - projection_matrix(H)) @ v,
                                   atol=1e-12)


def test_projection_formula_is_the_impulse_law(leg, touchdowns):
    """Independent of (17): v+ solves H (v+ - v-) = gamma_q^T Lambda, gamma_q v+ = 0."""
    for x in touchdowns:
        q, v = x[:6], x[6:]
        H = leg.mass_matrix(q)
        K = np.block([[H, -GAMMA_Q.T], [GAMMA_Q, np.zeros((2, 2))]])
        sol = np.linalg.solve(K, np.concatenate([H @ v, np.zeros(2)]))
        np.testing.assert_allclose(post_impact_velocity(H, v), sol[:6], atol=1e-10)


def test_impulse_is_H_dv_on_contact_rows(system, leg, touchdowns):
    for x in touchdowns:
        q, v = x[:6], x[6:]
        H = leg.mass_matrix(q)
        vp = system.impact(x)[6:]
        dp = H @ (vp - v)
        P = system.impulse(x)
        scale = max(1.0, np.abs(dp).max())
        np.testing.assert_allclose(P, dp[:2], atol=1e-8 * scale)
        # no impulse on the joint coordinates: the ground acts only through gamma
        np.testing.assert_allclose(dp[2:], 0.0, atol=1e-8 * scale)
        # closed form: Lambda = -(g H^-1 g^T)^-1 g v-
        G = GAMMA_Q @ np.linalg.solve(H, GAMMA_Q.T)
        np.testing.assert_allclose(P, -np.linalg.solve(G, GAMMA_Q @ v), atol=1e-8 * scale)


def test_impulse_of_falling_rigid_leg(system, leg):
    """The default touchdown (rigid leg, G above A, falling straight down): the ground
    pushes (Pz > 0) and the impulse does not exceed the momentum m |zG'|."""
    x = default_touchdown_state(leg)
    P = system.impulse(x)
    assert 0.0 < P[1] <= leg.mass * abs(x[7]) + 1e-9
    # G above A and a vertical fall: Pi_A = 0 before, so also after
    vp = system.impact(x)[6:]
    assert leg.angular_momentum_about_tiptoe(x[:6], vp, relative=False, wheel_spin=True) == \
        pytest.approx(0.0, abs=1e-9)


def test_effective_mass_matrix(leg, touchdowns):
    for x in touchdowns:
        q, v = x[:6], x[6:]
        H = leg.mass_matrix(q)
        He = effective_mass(H)
        P = projection_matrix(H)
        np.testing.assert_allclose(He, He.T, atol=1e-9 * np.abs(He).max())
        w = np.linalg.eigvalsh(0.5 * (He + He.T))
        assert w.min() > -1e-9 * w.max()
        assert np.linalg.matrix_rank(He, tol=1e-8 * w.max()) == 2
        np.testing.assert_allclose(P @ P, P, atol=1e-9)                # a projection
        np.testing.assert_allclose(GAMMA_Q @ P, GAMMA_Q, atol=1e-9)     # onto the toe rows
        assert cmske(H, v) == pytest.approx(0.5 * v @ He @ v, rel=1e-12)
        # CMSKE is the kinetic energy of the toe-velocity part: 1/2 (g v)^T G^-1 (g v)
        G = GAMMA_Q @ np.linalg.solve(H, GAMMA_Q.T)
        gv = GAMMA_Q @ v
        assert cmske(H, v) == pytest.approx(0.5 * gv @ np.linalg.solve(G, gv), rel=1e-9)


def test_impact_is_idempotent(system, touchdowns):
    """A second impact with the toe already at rest changes nothing."""
    for x in touchdowns[:3]:
        xp = system.impact(x)
        np.testing.assert_allclose(system.impact(xp), xp, atol=1e-9)
