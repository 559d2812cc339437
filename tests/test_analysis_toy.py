"""The analysis layer on toy hybrid systems with known answers (no Pinocchio involved).

Each monodromy is checked two independent ways: against a closed form and against central
finite differences of the hybrid flow itself.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hopleg_pin.analysis import (ArclengthStatus, GrazingError, PointKind, ShootingStatus,
                                 SimulationFailed, fd_monodromy, floquet, pseudo_arclength,
                                 match_multipliers, monodromy_from_run, newton_solve,
                                 poincare_jacobian, saltation_matrix)
from hopleg_pin.hybrid.engine import RunStatus, run_hybrid

from toy_systems import (G, ball_fixed_point, ball_one_bounce_monodromy, bouncing_ball,
                         coulomb_monodromy, coulomb_oscillator)

TOL = dict(rtol=1e-12, atol=1e-12)


def _stop_at_apex_after_impact():
    """Stop rule: the first apex *after* an impact (a start with zdot > 0 meets an apex first)."""
    seen = {"impact": False}

    def stop(ev):
        if ev.name == "impact":
            seen["impact"] = True
        return ev.name == "apex" and seen["impact"]
    return stop


def _names(run):
    return [ev.name for ev in run.events]


# ------------------------------------------------------------------------ saltation matrix

def test_saltation_of_ball_impact_matches_closed_form():
    e, H = 0.8, 1.0
    run = run_hybrid(bouncing_ball(e), "flight", [H, 0.0], variational=True,
                     stop=lambda ev: ev.name == "impact", **TOL)
    assert run.status is RunStatus.COMPLETED and _names(run) == ["impact"]
    ev = run.events[0]
    w = math.sqrt(2 * G * H)
    np.testing.assert_allclose(ev.x_minus, [0.0, -w], atol=1e-12)
    S = saltation_matrix(ev.f_minus, ev.f_plus, ev.g_x, ev.h_x)
    # classic result: S = [[-e, 0], [(1+e) g / |v-|, -e]]; note S != g_x = diag(1, -e)
    np.testing.assert_allclose(S, [[-e, 0.0], [(1 + e) * G / w, -e]], rtol=1e-12, atol=1e-12)


def test_saltation_identity_when_nothing_jumps_and_error_when_grazing():
    f = np.array([0.0, -G])
    S = saltation_matrix(f, f, np.eye(2), [0.0, 1.0])
    np.testing.assert_array_equal(S, np.eye(2))
    with pytest.raises(GrazingError, match="grazing"):
        saltation_matrix([1.0, 0.0], [1.0, 0.0], np.eye(2), [0.0, 1.0])  # h_x . f- = 0
    with pytest.raises(ValueError, match="shapes"):
        saltation_matrix([1.0, 0.0], [1.0, 0.0, 0.0], np.eye(2), [0.0, 1.0])


# ------------------------------------------------------------------- ball: one bounce

@pytest.fixture(scope="module")
def ball_bounce():
    e, H = 0.8, 1.0
    system = bouncing_ball(e)
    run = run_hybrid(system, "flight", [H, 0.0], variational=True,
                     stop=_stop_at_apex_after_impact(), **TOL)
    assert run.status is RunStatus.COMPLETED and _names(run) == ["impact", "apex"]
    return e, H, system, run


def test_ball_monodromy_matches_closed_form_and_finite_differences(ball_bounce):
    e, H, system, run = ball_bounce
    M = monodromy_from_run(run)
    np.testing.assert_allclose(M, ball_one_bounce_monodromy(H, e), rtol=1e-9, atol=1e-9)

    T = run.events[-1].t  # nominal return time; the flow is continuous at the apex

    def state_at_T(x):
        r = run_hybrid(system, "flight", x, t_max=T, **TOL)
        assert r.status is RunStatus.TIME_LIMIT and _names(r).count("impact") == 1
        return r.x_end

    M_fd = fd_monodromy(state_at_T, [H, 0.0], eps=1e-6)
    np.testing.assert_allclose(M, M_fd, atol=1e-6)
    # fixed-time monodromy: time shift at 1 (f(x0) = f(x_T) at the two apexes) and e^2
    res = floquet(M, [("time shift", system.mode("flight").rhs(np.array([H, 0.0])))])
    assert [t.reason for t in res.trivial] == ["time shift"]
    np.testing.assert_allclose(res.nontrivial, [e * e], atol=1e-9)


def test_ball_apex_map_multiplier_is_energy_ratio(ball_bounce):
    e, H, system, run = ball_bounce
    M = monodromy_from_run(run)
    P = poincare_jacobian(M, run.events[-1].f_plus, h_x_section=[0.0, 1.0])  # apex: zdot = 0
    np.testing.assert_allclose(P, [[e * e, 0.0], [0.0, 0.0]], atol=1e-9)

    def apex_map(x):
        r = run_hybrid(system, "flight", x, stop=_stop_at_apex_after_impact(), **TOL)
        assert r.status is RunStatus.COMPLETED
        return r.events[-1].x_plus

    np.testing.assert_allclose(P, fd_monodromy(apex_map, [H, 0.0]), atol=1e-6)
    res = floquet(P, n_zero=1)  # the section removes one dimension: a multiplier 0
    assert [t.reason for t in res.trivial] == ["projection/zero"]
    np.testing.assert_allclose(res.nontrivial, [e * e], atol=1e-9)  # apex height ratio e^2
    assert res.stable and res.spectral_radius == pytest.approx(e * e, abs=1e-9)


def test_poincare_jacobian_on_post_reset_section_at_impact():
    """A run stopped right after a reset: the section is the image of the guard (z = 0)."""
    e, H = 0.6, 0.5
    system = bouncing_ball(e)

    def impact_map(x, variational=False):
        return run_hybrid(system, "flight", x, variational=variational,
                          stop=lambda ev: ev.name == "impact", **TOL)

    run = impact_map([H, 0.3], variational=True)
    P = poincare_jacobian(monodromy_from_run(run), run.events[-1].f_plus, [1.0, 0.0])
    P_fd = fd_monodromy(lambda x: impact_map(x).events[-1].x_plus, [H, 0.3])
    np.testing.assert_allclose(P, P_fd, atol=1e-6)
    assert np.max(np.abs(monodromy_from_run(run) - P_fd)) > 0.1  # M alone is not this map


def test_monodromy_refuses_runs_without_variational_data():
    run = run_hybrid(bouncing_ball(), "flight", [1.0, 0.0], stop=lambda ev: True, **TOL)
    with pytest.raises(ValueError, match="variational"):
        monodromy_from_run(run)


# ------------------------------------------------- Coulomb oscillator: switch with g_x = I

def test_switch_saltation_is_required_inside_a_phase():
    k, mu, X, tau = 1.0, 0.1, 1.0, 0.7
    system = coulomb_oscillator(k, mu)
    T = math.pi / math.sqrt(k) + tau

    def state_at_T(x, variational=False):
        r = run_hybrid(system, "left", x, t_max=T, variational=variational, rtol=1e-12,
                       atol=1e-13)
        assert r.status is RunStatus.TIME_LIMIT and len(r.events) == 1
        return r

    run = state_at_T([X, 0.0], variational=True)
    ev = run.events[0]
    np.testing.assert_array_equal(ev.g_x, np.eye(2))        # identity reset...
    assert abs(ev.f_plus[1] - ev.f_minus[1]) == pytest.approx(2 * mu)  # ...but f jumps
    np.testing.assert_allclose(ev.x_minus, [-X + 2 * mu / k, 0.0], atol=1e-9)

    M = monodromy_from_run(run)
    M_fd = fd_monodromy(lambda x: state_at_T(x).x_end, [X, 0.0], eps=1e-5)
    M_closed = coulomb_monodromy(X, tau, k, mu)
    np.testing.assert_allclose(M, M_closed, atol=1e-8)
    np.testing.assert_allclose(M, M_fd, atol=1e-6)
    # composing the arcs with g_x alone (the switch's saltation dropped) is caught
    M_missing = run.arcs[1].phi @ ev.g_x @ run.arcs[0].phi
    assert np.max(np.abs(M_missing - M_fd)) > 0.1
    # the same via determinants: det M = a+ / a- (Liouville inside arcs, det S across)
    assert np.linalg.det(M) == pytest.approx((k * X - 3 * mu) / (k * X - mu), rel=1e-9)


# ------------------------------------------- kicked ball: a periodic orbit by shooting

E_KICK, KICK = 0.7, 2.0


def _ball_shooting(system):
    """Full-state shooting: u = [z0, zdot0, T], r = [x(T) - x0, zdot0] (phase condition)."""
    flight = system.mode("flight")

    def simulate(u, variational):
        r = run_hybrid(system, "flight", u[:2], t_max=u[2], variational=variational, **TOL)
        if r.status is not RunStatus.TIME_LIMIT:
            raise SimulationFailed(r.status.value)
        return r

    def residual(u):
        x_T = simulate(u, False).x_end
        return np.concatenate([x_T - u[:2], [u[1]]])

    def jacobian(u):
        r = simulate(u, True)
        J = np.zeros((3, 3))
        J[:2, :2] = monodromy_from_run(r) - np.eye(2)
        J[:2, 2] = flight.rhs(r.x_end)
        J[2, 1] = 1.0
        return J

    return residual, jacobian, simulate


@pytest.mark.parametrize("analytic", [True, False], ids=["variational", "fd"])
def test_periodic_orbit_by_newton_and_its_floquet_multipliers(analytic):
    system = bouncing_ball(E_KICK, KICK)
    residual, jacobian, simulate = _ball_shooting(system)
    H = ball_fixed_point(E_KICK, KICK)
    T = 2 * math.sqrt(2 * H / G)
    res = newton_solve(residual, [1.15 * H, 0.5, 0.9 * T],
                       jacobian=jacobian if analytic else None, tol=1e-9)
    assert res.status is ShootingStatus.CONVERGED, res.message
    assert res.residual_norm <= 1e-9 and res.iterations <= 12
    assert {s.jacobian for s in res.trace[1:]} == {"analytic" if analytic else "fd"}
    np.testing.assert_allclose(res.u, [H, 0.0, T], atol=1e-8)

    run = simulate(res.u, True)
    M = monodromy_from_run(run)
    f0 = system.mode("flight").rhs(res.u[:2])
    fl = floquet(M, [("time shift", f0)])
    assert [t.reason for t in fl.trivial] == ["time shift"]
    assert abs(fl.trivial[0].value - 1.0) < 1e-8
    np.testing.assert_allclose(fl.nontrivial, [E_KICK], atol=1e-8)  # dH'/dH = e at H*
    assert fl.stable

    M_fd = fd_monodromy(lambda x: simulate(np.r_[x, res.u[2]], False).x_end, res.u[:2])
    assert match_multipliers(np.linalg.eigvals(M), np.linalg.eigvals(M_fd)) < 1e-6


def test_continuation_of_the_kicked_ball_in_the_kick():
    """The walker on a hybrid system: the apex height of the kicked ball's orbit over the
    kick c, landing on the requested values, each the known fixed point."""
    def residual(u, c):  # apex-to-apex map on the section zdot = 0, u = [apex height]
        r = run_hybrid(bouncing_ball(E_KICK, c), "flight", [u[0], 0.0],
                       stop=_stop_at_apex_after_impact(), **TOL)
        if r.status is not RunStatus.COMPLETED:
            raise SimulationFailed(r.message)
        return np.array([r.events[-1].x_plus[0] - u[0]])

    def F(u, c):
        r = residual(u, c)
        h = 1e-6 * max(1.0, abs(u[0]))
        return r, np.array([[(residual(u + h, c)[0] - residual(u - h, c)[0]) / (2 * h)]])

    u0 = newton_solve(lambda u: residual(u, 1.0), [0.3], tol=1e-10).u
    out = pseudo_arclength(F, u0, 1.0, p_end=2.0, targets=[1.5], ds=0.3, ds_max=0.6,
                           tol=1e-10)
    assert out.status is ArclengthStatus.COMPLETED, out.message
    grid = [pt for pt in out.points if pt.kind is PointKind.TARGET]
    assert [pt.p for pt in grid] == [1.5, 2.0]
    for pt in out.points:
        H = ball_fixed_point(E_KICK, pt.p)
        assert abs(pt.u[0] - H) < 1e-9 * H


# --------------------------------------------------------------- Floquet identification

def _with_eigen(vectors, values):
    V = np.column_stack(vectors)
    return V @ np.diag(values) @ np.linalg.inv(V)


def test_floquet_picks_time_shift_by_eigenvector_not_by_closeness_to_one():
    f = np.array([1.0, 2.0, 0.5])
    other = np.array([0.3, -1.0, 1.0])
    # a physical multiplier exactly at 1 (a bifurcation) and the time shift at 1 + 1e-8
    M = _with_eigen([other, f, np.array([0.0, 0.0, 1.0])], [1.0, 1.0 + 1e-8, 0.5])
    res = floquet(M, [("time shift", f)])
    assert len(res.trivial) == 1 and res.trivial[0].reason == "time shift"
    assert abs(res.trivial[0].value - (1.0 + 1e-8)) < 1e-12
    np.testing.assert_allclose(sorted(res.nontrivial.real), [0.5, 1.0], atol=1e-12)
    assert not res.stable  # the physical multiplier at 1 stays in the stability verdict


def test_floquet_time_shift_symmetry_and_zero_together():
    f = np.array([0.2, 1.0, -0.4, 0.1])
    e_sym = np.array([1.0, 0.0, 0.0, 0.0])
    M = _with_eigen([e_sym, f, np.array([0.0, 0.0, 1.0, 0.0]), np.array([0.0, 1.0, 1.0, 1.0])],
                    [1.0, 1.0, 0.0, -0.3])  # repeated 1: any basis of its eigenspace
    res = floquet(M, [("time shift", f), ("symmetry", e_sym)], n_zero=1)
    assert sorted(t.reason for t in res.trivial) == ["projection/zero", "symmetry",
                                                     "time shift"]
    assert len(set(res.trivial_indices)) == 3 and res.unmatched == ()
    np.testing.assert_allclose(res.nontrivial, [-0.3], atol=1e-12)
    assert res.stable and res.spectral_radius == pytest.approx(0.3)


def test_floquet_reports_a_direction_that_is_not_an_eigenvector():
    M = _with_eigen([np.array([1.0, 0.0]), np.array([1.0, 1.0])], [1.0, 0.5])
    res = floquet(M, [("time shift", [0.0, 1.0])])
    assert res.trivial == () and res.unmatched == ("time shift",)
    assert res.spectral_radius == pytest.approx(1.0) and not res.stable


def test_match_multipliers_is_order_free():
    a = np.array([0.5, 1.0 + 0.1j, 1.0 - 0.1j])
    assert match_multipliers(a, a[::-1] + 1e-9) == pytest.approx(1e-9, rel=1e-3)
    assert match_multipliers(a, [0.5, 1.0, 1.0]) == pytest.approx(0.1)
    with pytest.raises(ValueError):
        match_multipliers(a, a[:2])


# ------------------------------------------------------------- Newton on algebraic problems

def rosenbrock(u):
    return np.array([10.0 * (u[1] - u[0] ** 2), 1.0 - u[0]])


def rosenbrock_jac(u):
    return np.array([[-20.0 * u[0], 10.0], [-1.0, 0.0]])


@pytest.mark.parametrize("jac", [rosenbrock_jac, None], ids=["analytic", "fd"])
def test_newton_rosenbrock(jac):
    res = newton_solve(rosenbrock, [-1.2, 1.0], jacobian=jac, tol=1e-12)
    assert res.status is ShootingStatus.CONVERGED and res.converged
    np.testing.assert_allclose(res.u, [1.0, 1.0], atol=1e-10)
    assert res.trace[0].iteration == 0 and res.trace[-1].residual_norm == res.residual_norm
    assert len(res.trace) == res.iterations + 1


@pytest.mark.parametrize("failure", ["raise", "graze", "none", "nan"])
def test_newton_backs_off_where_the_residual_fails(failure):
    def residual(u):  # atan: full Newton steps from 1.8 overshoot to -2.7, outside |u| <= 2
        if abs(u[0]) > 2.0:
            if failure == "raise":
                raise SimulationFailed("fell")
            if failure == "graze":     # a variational residual meeting a grazing event
                raise GrazingError("grazing crossing")
            return None if failure == "none" else [math.nan]
        return [math.atan(u[0])]

    full_step = 1.8 - math.atan(1.8) * (1 + 1.8 ** 2)
    assert abs(full_step) > 2.0  # the undamped step would land where the residual fails
    res = newton_solve(residual, [1.8], jacobian=lambda u: [[1.0 / (1.0 + u[0] ** 2)]])
    assert res.status is ShootingStatus.CONVERGED
    assert res.trace[1].step_length == 0.5
    assert abs(res.u[0]) < 1e-9


def test_newton_statuses():
    assert newton_solve(rosenbrock, [-1.2, 1.0], jacobian=rosenbrock_jac,
                        max_iter=1).status is ShootingStatus.MAX_ITERATIONS
    failed = newton_solve(lambda u: None, [0.0])
    assert failed.status is ShootingStatus.SIMULATION_FAILED and failed.iterations == 0
    singular = newton_solve(lambda u: [u[0] + u[1] - 1.0, 2 * u[0] + 2 * u[1] - 3.0], [0.0, 0.0])
    assert singular.status is ShootingStatus.SINGULAR
    # the residual fails everywhere beyond u = 1: no step length helps
    walled = newton_solve(lambda u: None if u[0] > 1.0 + 1e-9 else [u[0] - 3.0], [1.0],
                          jacobian=lambda u: [[1.0]])
    assert walled.status is ShootingStatus.LINE_SEARCH_FAILED
    assert walled.u[0] == 1.0 and "step length" in walled.message


def test_newton_falls_back_to_fd_when_the_analytic_jacobian_is_wrong_or_broken():
    wrong = newton_solve(rosenbrock, [-1.2, 1.0], jacobian=lambda u: -rosenbrock_jac(u))
    assert wrong.converged and {s.jacobian for s in wrong.trace[1:]} == {"fd"}
    broken = newton_solve(rosenbrock, [-1.2, 1.0], jacobian=lambda u: np.full((2, 2), np.nan))
    assert broken.converged
    np.testing.assert_allclose(broken.u, [1.0, 1.0], atol=1e-9)


def test_newton_with_scaled_unknowns():
    def residual(u):  # unknowns of size 1e-6 and 1e3; exp makes the FD step size matter
        return [math.exp(u[0] / 1e-6) - math.exp(2.0), (u[1] / 1e3) ** 2 - 9.0]

    res = newton_solve(residual, [1.5e-6, 2.0e3], scale=[1e-6, 1e3], tol=1e-12)
    assert res.converged and res.iterations <= 8
    np.testing.assert_allclose(res.u, [2e-6, 3e3], rtol=1e-10)


@pytest.mark.parametrize("where", ["rhs", "guard"])
def test_a_vector_field_or_guard_that_cannot_be_evaluated_ends_the_run_with_a_status(where):
    """A singular linear solve inside the right-hand side or a guard (as in a stuck stance
    mode at a degenerate state) is a run status, not an exception."""
    from hopleg_pin.hybrid.engine import Guard, RunStatus, Transition, run_hybrid
    from toy_systems import ToyMode, ToySystem

    def rhs(x):
        if where == "rhs" and x[0] > 1.0:
            np.linalg.solve(np.zeros((2, 2)), np.ones(2))
        return np.array([1.0, 0.0])

    def guard(x):
        if where == "guard" and x[0] > 1.0:
            np.linalg.solve(np.zeros((2, 2)), np.ones(2))
        return x[0] - 5.0

    mode = ToyMode("m", rhs, lambda x: np.zeros((2, 2)),
                   (Transition(Guard("g", guard, +1), status=RunStatus.FELL),))
    run = run_hybrid(ToySystem({"m": mode}), "m", np.zeros(2), t_max=10.0)
    assert run.status == RunStatus.INTEGRATOR_FAILED
    assert "Singular matrix" in run.message
