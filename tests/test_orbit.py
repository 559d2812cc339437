"""Orbits of the leg: the variational + saltation monodromy against finite differences of
the whole hybrid flow, the saltation of the sgn switches, coordinate invariance of the
multipliers, and the shooting residual at a converged orbit."""

from __future__ import annotations

import numpy as np
import pytest

from hopleg_pin import load_params
from hopleg_pin.config import replace_path
from hopleg_pin.analysis import match_multipliers, monodromy_from_run, saltation_matrix
from hopleg_pin.leg.body.leg import C_PIN, T_PIN
from hopleg_pin.hybrid.engine import Guard, RunStatus, Transition, run_hybrid
from hopleg_pin.leg.cache import load_cache
from hopleg_pin.studies.homotopy import HOLD_START, params_at
from hopleg_pin.studies.orbit import OrbitProblem, find_orbit, state_of, unknowns_of


def _held_params(case="B"):
    # the held-wheel entry of the cache was converged with the wheel's spin in Pi_A
    return replace_path(params_at(load_params().case(case), 0, 0.0, HOLD_START),
                        "readings.pi_a_wheel_spin", True)


@pytest.fixture(scope="module")
def held_orbit():
    """The held-wheel orbit of case B's gains (the homotopy start), from its cached guess."""
    entry = load_cache()["B_held"]
    p = _held_params()
    res = find_orbit(p, np.array(entry["touchdown_state"]), check_fd=True)
    assert res.converged, res.status
    return p, res


def test_held_orbit_converges_to_tolerance(held_orbit):
    p, res = held_orbit
    assert res.residual_norm < 1e-9
    prob = OrbitProblem(p)
    r = prob.residual(unknowns_of(res.touchdown_state))
    assert np.linalg.norm(r) < 1e-8
    assert res.touchdown_state[0] == 0.0 and res.touchdown_state[1] == 0.0
    assert res.touchdown_state[7] < 0.0  # descending


def test_variational_monodromy_matches_finite_differences(held_orbit):
    _, res = held_orbit
    assert res.fd_multiplier_max_abs_diff <= 1e-5, (res.section_multipliers,
                                                     res.fd_multipliers)


def test_full_and_section_multipliers_agree(held_orbit):
    """The 7 nontrivial Floquet multipliers of the full monodromy are the nonzero
    eigenvalues of the section map; the trivial ones were all identified."""
    _, res = held_orbit
    fl = res.floquet
    assert not fl.unmatched
    reasons = sorted(t.reason for t in fl.trivial)
    assert reasons == ["projection/zero"] * 3 + ["symmetry", "time shift"]
    assert len(fl.nontrivial) == 7
    sec = res.section_multipliers[:7]
    assert match_multipliers(fl.nontrivial, sec) < 1e-6


def test_dropping_the_sgn_switch_saltation_is_detected(held_orbit):
    """With the saltation matrices of the sgn switches replaced by the identity, the
    monodromy no longer matches the finite-difference one: the check has teeth."""
    _assert_dropping_switches_is_detected(*held_orbit)


def test_dropping_the_sgn_switch_saltation_is_detected_on_case_A():
    entry = load_cache()["A"]
    p = load_params().case("A")
    res = find_orbit(p, np.array(entry["touchdown_state"]), check_fd=True)
    assert res.converged and res.fd_multiplier_max_abs_diff <= 1e-5
    _assert_dropping_switches_is_detected(p, res)


def _assert_dropping_switches_is_detected(p, res):
    prob = OrbitProblem(p)
    u = unknowns_of(res.touchdown_state)
    x0 = state_of(u)
    run = prob.period(x0, variational=True)
    switches = [e for e in run.events if e.name.startswith("switch")]
    assert switches, "the orbit has no sgn switch"
    s = prob.system
    M = np.eye(12)
    for i, arc in enumerate(run.arcs):
        M = arc.phi @ M
        if i < len(run.events) - 1:
            ev = run.events[i]
            if not ev.name.startswith("switch"):
                M = saltation_matrix(ev.f_minus, ev.f_plus, ev.g_x, ev.h_x) @ M
    G0 = prob.impact_jacobian(x0)
    f_end = s.flight_rhs(run.events[-1].x_minus)
    from hopleg_pin.analysis import poincare_jacobian
    from hopleg_pin.studies.orbit import E_ZA, UNKNOWNS
    DP = poincare_jacobian(M @ G0, f_end, E_ZA)[np.ix_(UNKNOWNS, UNKNOWNS)]
    wrong = np.linalg.eigvals(DP)
    assert match_multipliers(wrong, res.fd_multipliers) > 1e-3


# ------------------------------------------------------------------------------------------
# coordinate invariance: the same hybrid system written in Pinocchio's coordinates

TB = np.block([[T_PIN, np.zeros((6, 6))], [np.zeros((6, 6)), T_PIN]])
TB_INV = np.linalg.inv(TB)
CB = np.concatenate([C_PIN, np.zeros(6)])


def _to_paper(xp):
    return TB_INV @ (np.asarray(xp) - CB)


class _PinMode:
    """A mode of the leg seen in Pinocchio coordinates x_pin = TB x + CB: vector field,
    Jacobian, guard gradients (covectors) and resets transformed on their own."""

    def __init__(self, mode):
        self.m = mode
        self.key = mode.key
        self.max_duration = mode.max_duration
        self.timeout_status = mode.timeout_status
        self.transitions = tuple(self._wrap(tr) for tr in mode.transitions)

    @staticmethod
    def _wrap(tr):
        g = tr.guard
        grad = None if g.grad is None else (lambda xp, g=g: TB_INV.T @ g.grad(_to_paper(xp)))
        guard = Guard(g.name, lambda xp, g=g: g.fn(_to_paper(xp)), g.direction, grad)
        jac = None if tr.reset_jacobian is None else \
            (lambda xp, tr=tr: TB @ tr.reset_jacobian(_to_paper(xp)) @ TB_INV)
        target = None if tr.target is None else (lambda xp, tr=tr: tr.target(_to_paper(xp)))
        return Transition(guard, target, lambda xp, tr=tr: TB @ tr.reset(_to_paper(xp)) + CB,
                          jac, tr.status)

    def rhs(self, xp):
        return TB @ self.m.rhs(_to_paper(xp))

    def jacobian(self, xp):
        return TB @ self.m.jacobian(_to_paper(xp)) @ TB_INV


class _PinSystem:
    def __init__(self, system):
        self.s = system

    def mode(self, key):
        return _PinMode(self.s.mode(key))


def test_multipliers_do_not_depend_on_coordinates(held_orbit):
    p, res = held_orbit
    prob = OrbitProblem(p)
    s = prob.system
    x0 = res.touchdown_state
    x_plus, key = s.impact(x0), s.stance_after_impact(x0)
    stop = dict(stop=lambda e: e.name == "touchdown", rtol=1e-10, atol=1e-10,
                variational=True)
    run_paper = run_hybrid(s, key, x_plus, **stop)
    run_pin = run_hybrid(_PinSystem(s), key, TB @ x_plus + CB, **stop)
    assert run_paper.status == run_pin.status == RunStatus.COMPLETED
    assert [e.name for e in run_paper.events] == [e.name for e in run_pin.events]
    mu_paper = np.linalg.eigvals(monodromy_from_run(run_paper))
    mu_pin = np.linalg.eigvals(monodromy_from_run(run_pin))
    assert match_multipliers(mu_paper, mu_pin) < 1e-6
    # and the nontrivial ones are the orbit's
    assert match_multipliers(np.concatenate([res.floquet.nontrivial, [1, 1, 0, 0, 0]]),
                             mu_pin) < 1e-5


def test_failed_period_is_a_status_not_an_exception():
    from hopleg_pin.analysis import SimulationFailed
    prob = OrbitProblem(_held_params())
    u = np.zeros(10)
    u[2:6] = [0.4, 1.4, 3.9, 0.0]
    u[1] = -40.0  # absurd landing speed: the leg folds and falls
    with pytest.raises(SimulationFailed):
        prob.residual(u)


@pytest.mark.slow
@pytest.mark.parametrize("case", ["A", "B", "C"])
def test_paper_cases_converge_and_monodromy_matches_fd(case):
    """The orbits of the paper's cases (cached guesses): converged, and the variational +
    saltation monodromy agrees with finite differences of the hybrid flow to 1e-5; stable
    under the default reading, hopping forward (A), in place (B) and backward (C) as in the
    paper."""
    entry = load_cache()[case]
    p = load_params().case(case)
    res = find_orbit(p, np.array(entry["touchdown_state"]), check_fd=True)
    assert res.converged and res.residual_norm < 1e-9
    assert res.fd_multiplier_max_abs_diff <= 1e-5
    assert not res.floquet.unmatched
    assert res.stable, res.floquet.nontrivial
    v = res.hop.mean_velocity
    assert {"A": v > 0.5, "B": abs(v) < 0.1, "C": v < -0.5}[case], v
