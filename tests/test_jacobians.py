"""Analytic Jacobians against central finite differences of the very functions they
differentiate, for every reading that changes a formula (pi_a absolute/relative, pi_a_sign,
pi_a_wheel_spin, stance_wheel_angle absolute/hip, energy with/without the springs,
energy_law sgn/extension_only), at random states and modes and at states of a simulated hop:

- the system (leg/hybrid/jacobians.py, the chain rule): flight_rhs, stance_rhs in every sign
  mode, the lift-off guard F_z = stance_accel(...)[1][1], impact;
- the laws it chains (the calc / calcDiff pairs): both controllers' torques_jacobian in
  every mode, the gradients of Pi_A and x_G, x_G' (leg/body/momentum.py), of the energy
  (leg/body/energy.py) and of the springs' torques and energy (leg/body/springs.py).

This replaces the runtime self-check the Jacobian workspace once ran on creation.

Finite-difference step: 1e-5 relative. The proximal contact solver (mu = 1e-12) leaves
~1e-12 noise on v+ and lambda, so smaller steps are noise-limited.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from hopleg_pin import load_params
from hopleg_pin.leg.body.leg import Leg
from hopleg_pin.leg.hybrid.jacobians import (LegJacobians, flight_jacobian,
                                             flight_rhs_jacobian, impact_jacobian,
                                             jacobians_for, liftoff_gradient, stance_jacobian,
                                             stance_rhs_jacobian)
from hopleg_pin.leg.hybrid.leg_system import LegHybridSystem, is_stance
from conftest import params_with, random_state

RTOL = 1e-6
SIGNS = ((1, 1), (1, -1), (-1, 1), (-1, -1))


def fd_jac(f, x, h=1e-5):
    cols = []
    for i in range(len(x)):
        hi = h * max(1.0, abs(x[i]))
        xp, xm = x.copy(), x.copy()
        xp[i] += hi
        xm[i] -= hi
        cols.append((np.atleast_1d(f(xp)) - np.atleast_1d(f(xm))) / (2 * hi))
    return np.array(cols).T


def assert_close(A, B, rtol=RTOL, what=""):
    err = np.abs(A - B).max() / max(1.0, np.abs(B).max())
    assert err < rtol, f"{what}: relative error {err:.2e} >= {rtol:.0e}"


def fz(system, s12, s23):
    return lambda y: system.stance_accel(y, s12, s23)[1][1]


READINGS = list(itertools.product(("absolute", "relative"), ("absolute", "hip"), (True, False),
                                  ("sgn", "extension_only")))


@pytest.fixture(scope="module", params=READINGS,
                ids=lambda r: f"pi_{r[0]}-wheel_{r[1]}-springs_{r[2]}-{r[3]}")
def reading_system(request):
    pi_a, wheel, springs, law = request.param
    # nonzero K_v and a flight wheel hold so that every term of the laws is exercised
    p = params_with(load_params(), **{"readings.pi_a": pi_a,
                                      "readings.stance_wheel_angle": wheel,
                                      "readings.energy_includes_springs": springs,
                                      "readings.energy_law": law,
                                      "Kv": 0.3, "flight_wheel_hold": 5.0})
    return LegHybridSystem(Leg(p))


def _states(system, n, seed):
    rng = np.random.default_rng(seed)
    return [np.concatenate(random_state(rng, system.leg, vscale=2.0)) for _ in range(n)]


def test_flight_jacobian_fd(reading_system):
    s = reading_system
    for x in _states(s, 3, 1):
        f, J = flight_rhs_jacobian(s, x)
        np.testing.assert_allclose(f, s.flight_rhs(x), rtol=1e-12, atol=1e-10)
        assert_close(J, fd_jac(s.flight_rhs, x), what="flight")
        assert_close(flight_jacobian(s, x), J, rtol=1e-14, what="flight wrapper")


def test_stance_jacobian_and_liftoff_gradient_fd(reading_system):
    s = reading_system
    for x, (s12, s23) in zip(_states(s, 4, 2), SIGNS):
        f, J = stance_rhs_jacobian(s, x, s12, s23)
        np.testing.assert_allclose(f, s.stance_rhs(x, s12, s23), rtol=1e-12, atol=1e-10)
        assert_close(J, fd_jac(lambda y: s.stance_rhs(y, s12, s23), x), what="stance")
        assert_close(stance_jacobian(s, x, s12, s23), J, rtol=1e-14, what="stance wrapper")
        g = liftoff_gradient(s, x, s12, s23)
        assert g.shape == (12,)
        assert_close(g, fd_jac(fz(s, s12, s23), x)[0], what="liftoff")


def test_impact_jacobian_fd(reading_system):
    s = reading_system
    rng = np.random.default_rng(3)
    for _ in range(2):
        x = np.concatenate(random_state(rng, s.leg, descending=True))
        J = impact_jacobian(s, x)
        assert_close(J, fd_jac(s.impact, x), what="impact")
        assert np.all(J[6:8] == 0.0) and np.all(J[:6, 6:] == 0.0)


def test_pi_a_sign_reversed():
    for pi_a in ("absolute", "relative"):
        p = params_with(load_params(), **{"readings.pi_a": pi_a, "readings.pi_a_sign": -1.0})
        s = LegHybridSystem(Leg(p))
        for x in _states(s, 2, 4):
            assert_close(flight_jacobian(s, x), fd_jac(s.flight_rhs, x), what="flight sign")


@pytest.fixture(scope="module")
def hop():
    from hopleg_pin.leg.hybrid.simulate import simulate
    res = simulate(case="A", hops=1)
    return LegHybridSystem(Leg(res.params)), res.run


def test_states_of_a_simulated_hop(hop):
    s, run = hop
    modes = {a.mode if not is_stance(a.mode) else "stance" for a in run.arcs}
    assert modes == {"flight", "stance"}, modes
    for arc in run.arcs:
        for x in arc.x[np.linspace(0, len(arc.t) - 1, 3).astype(int)]:
            if is_stance(arc.mode):
                _, s12, s23 = arc.mode
                assert_close(stance_jacobian(s, x, s12, s23),
                             fd_jac(lambda y: s.stance_rhs(y, s12, s23), x), what="stance")
                assert_close(liftoff_gradient(s, x, s12, s23), fd_jac(fz(s, s12, s23), x)[0],
                             what="liftoff")
            else:
                assert_close(flight_jacobian(s, x), fd_jac(s.flight_rhs, x), what="flight")
    tds = [e for e in run.events if e.name == "touchdown"]
    assert len(tds) >= 2
    for e in tds:
        assert_close(impact_jacobian(s, e.x_minus), fd_jac(s.impact, e.x_minus), what="impact")


def test_impact_jacobian_does_not_depend_on_call_history(system):
    """pin 4.1's computeImpulseDynamicsDerivatives accumulates stale columns of data.dvc_dq
    over calls; impact_jacobian resets them. A huge-velocity call in between must not
    change the result (it did by O(1) relative before the reset)."""
    leg = system.leg
    x = np.concatenate([leg.standing_configuration(), [0.5, -2.0, 1.0, 0.3, -0.4, 2.0]])
    wild = np.concatenate([leg.standing_configuration() + 0.4,
                           [-70.0, -22.0, 110.0, 8.0, 33.0, 160.0]])
    J0 = LegJacobians(LegHybridSystem(leg)).impact_jacobian(x)
    for _ in range(3):
        impact_jacobian(system, wild)
    np.testing.assert_allclose(impact_jacobian(system, x), J0, rtol=0, atol=1e-9)
    assert_close(J0, fd_jac(system.impact, x), what="impact")


def test_results_are_fresh_arrays_and_inputs_untouched(system):
    x = _states(system, 1, 7)[0]
    x0 = x.copy()
    J1 = flight_jacobian(system, x)
    J1c = J1.copy()
    J2 = flight_jacobian(system, x + 0.01)
    S1 = stance_jacobian(system, x, 1, 1)
    S1c = S1.copy()
    stance_jacobian(system, x + 0.01, -1, 1)
    I1 = impact_jacobian(system, x)
    I1c = I1.copy()
    impact_jacobian(system, x + 0.01)
    np.testing.assert_array_equal(x, x0)
    np.testing.assert_array_equal(J1, J1c)
    np.testing.assert_array_equal(S1, S1c)
    np.testing.assert_array_equal(I1, I1c)
    assert not np.shares_memory(J1, J2)
    assert jacobians_for(system) is jacobians_for(system)


def test_variational_flow_matches_fd_of_the_flow(system):
    """Integrated with the analytic Jacobian, the first variational equation gives the
    flight flow's state transition matrix (checked against FD of the flow)."""
    from scipy.integrate import solve_ivp

    x0 = np.concatenate([system.leg.standing_configuration(), [0.5, 2.0, 0.3, 1.0, -1.0, 0.2]])
    x0[1] = 0.3
    T = 0.05

    def var(t, y):
        f, A = flight_rhs_jacobian(system, y[:12])
        return np.concatenate([f, (A @ y[12:].reshape(12, 12)).ravel()])

    def flow(x):
        return solve_ivp(lambda t, y: system.flight_rhs(y), (0, T), x, rtol=1e-12,
                         atol=1e-12, method="DOP853").y[:, -1]

    y = solve_ivp(var, (0, T), np.concatenate([x0, np.eye(12).ravel()]), rtol=1e-12,
                  atol=1e-12, method="DOP853").y[:, -1]
    Phi = y[12:].reshape(12, 12)
    assert_close(Phi, fd_jac(flow, x0, h=1e-6), rtol=1e-6, what="flight flow STM")


@pytest.mark.parametrize("pi_a", ["absolute", "relative"])
@pytest.mark.parametrize("spin", [True, False])
def test_pi_a_wheel_spin_reading(pi_a, spin):
    """Pi_A with and without the wheel's spin: the analytic flight Jacobian (its th_r'
    column carries the -P P_Pi J_r term when the spin is left out) against FD."""
    p = params_with(load_params(), **{"readings.pi_a": pi_a, "readings.pi_a_wheel_spin": spin,
                                      "Kv": 0.3})
    s = LegHybridSystem(Leg(p))
    for x in _states(s, 2, 5):
        f, J = flight_rhs_jacobian(s, x)
        np.testing.assert_allclose(f, s.flight_rhs(x), rtol=1e-12, atol=1e-10)
        assert_close(J, fd_jac(s.flight_rhs, x), what=f"flight, wheel spin {spin}")


# ------------------------------------------------------------------------------------------
# the laws themselves: value and derivative of each object, FD twin at random states/modes

ALL_READINGS = [dict(zip(("readings.pi_a", "readings.stance_wheel_angle",
                          "readings.energy_includes_springs", "readings.energy_law"), r))
                for r in READINGS]
ALL_READINGS += [{"readings.pi_a": a, "readings.pi_a_sign": -1.0} for a in ("absolute", "relative")]
ALL_READINGS += [{"readings.pi_a": a, "readings.pi_a_wheel_spin": True}
                 for a in ("absolute", "relative")]
ALL_READINGS += [{"readings.law_kinetic_energy": "2T", "readings.stance_wheel_angle": w}
                 for w in ("absolute", "hip")]
ALL_READINGS += [{"readings.stance_dampers": True, "readings.energy_law": e}
                 for e in ("sgn", "extension_only")]
STANCE_MODES = [("stance", a, b) for a in (-1, 0, 1) for b in (-1, 0, 1)]


@pytest.fixture(scope="module", params=ALL_READINGS,
                ids=lambda r: "-".join(f"{k.split('.')[-1]}={v}" for k, v in r.items()))
def law_system(request):
    p = params_with(load_params(), **request.param, Kv=0.3, flight_wheel_hold=5.0)
    return LegHybridSystem(Leg(p))


def test_flight_controller_torques_jacobian_fd(law_system):
    s = law_system
    ctrl = s.flight_controller
    for x in _states(s, 3, 11):
        tau, J = ctrl.torques_jacobian(x)
        np.testing.assert_allclose(tau, ctrl.torques(x), rtol=1e-13, atol=1e-9)
        assert J.shape == (6, 12)
        assert_close(J, fd_jac(ctrl.torques, x), what="flight torques")


def test_ground_controller_torques_jacobian_fd_every_mode(law_system):
    s = law_system
    ctrl = s.ground_controller
    rng = np.random.default_rng(12)
    for x in _states(s, 3, 12):
        for mode in [STANCE_MODES[i] for i in rng.choice(len(STANCE_MODES), 4, replace=False)]:
            tau, J = ctrl.torques_jacobian(x, mode)
            np.testing.assert_allclose(tau, ctrl.torques(x, mode), rtol=1e-13, atol=1e-9)
            assert_close(J, fd_jac(lambda y: ctrl.torques(y, mode), x),
                         what=f"ground torques {mode}")


def test_momentum_signals_and_pi_a_gradient_fd(law_system):
    s = law_system
    mom = s.momentum
    for x in _states(s, 3, 13):
        sig, G = mom.signals_jacobian(x)
        np.testing.assert_allclose(sig, mom.signals(x), rtol=1e-12, atol=1e-10)
        assert_close(G, fd_jac(lambda y: np.array(mom.signals(y)), x), what="x_G, x_G', Pi_A")
        assert_close(mom.pi_a_gradient(x), fd_jac(mom.pi_a, x)[0], what="Pi_A gradient")


def test_energy_gradient_fd(law_system):
    s = law_system
    for en in (s.energy_model, s.law_energy):
        for x in _states(s, 3, 14):
            E, dE = en.value_and_gradient(x)
            assert E == pytest.approx(en.value(x), rel=1e-13)
            assert_close(dE, fd_jac(en.value, x)[0], what="energy gradient")


def test_law_energy_2T_is_E_plus_T(law_system):
    """Reading law_kinetic_energy = '2T': the law's E exceeds the mechanical energy by T =
    1/2 v^T H v (H the mass matrix of the paper's coordinates); 'T': the same object."""
    s = law_system
    if s.leg.params.readings.law_kinetic_energy == "T":
        assert s.law_energy is s.energy_model
        return
    for x in _states(s, 3, 17):
        q, v = x[:6], x[6:]
        T = 0.5 * float(v @ s.leg.mass_matrix(q) @ v)
        assert s.law_energy.value(x) - s.energy(x) == pytest.approx(T, rel=1e-11)


def test_stance_dampers_add_the_flight_dampers(law_system):
    """Reading stance_dampers = true: the ground torques are those of (7)-(9) plus
    -D_B th12' at the ankle and -D_C th23' at the knee, whose power -D_B th12'^2 -
    D_C th23'^2 is never positive; false: no extra torque."""
    s = law_system
    p = s.leg.params
    plain = LegHybridSystem(Leg(params_with(p, **{"readings.stance_dampers": False})))
    on = p.readings.stance_dampers
    for x in _states(s, 3, 18):
        for mode in (("stance", 1, -1), ("stance", -1, 1), ("stance", 0, 1)):
            d = np.array(s.ground_controller.values(x, mode)) - \
                np.array(plain.ground_controller.values(x, mode))
            want = [-p.control.DB * x[9], -p.control.DC * x[10], 0.0] if on else [0, 0, 0]
            np.testing.assert_allclose(d, want, rtol=1e-12, atol=1e-9)
            assert d[0] * x[9] + d[1] * x[10] <= 0.0


def test_springs_jacobian_and_energy_gradient_fd(system):
    sp = system.springs
    for x in _states(system, 2, 15):
        assert_close(sp.torques_jacobian(), fd_jac(sp.torques, x), what="spring torques")
        assert_close(sp.energy_gradient(x), fd_jac(sp.energy, x)[0], what="spring energy")


def test_stance_rhs_jacobian_in_random_modes(law_system):
    """The chain rule in every non-stuck sign mode at random states (the stuck modes have
    no analytic Jacobian: their vector field solves for the holding torques)."""
    s = law_system
    rng = np.random.default_rng(16)
    for x in _states(s, 2, 16):
        s12, s23 = SIGNS[rng.integers(4)]
        f, J = stance_rhs_jacobian(s, x, s12, s23)
        np.testing.assert_allclose(f, s.stance_rhs(x, s12, s23), rtol=1e-12, atol=1e-10)
        assert_close(J, fd_jac(lambda y: s.stance_rhs(y, s12, s23), x), what="stance")
