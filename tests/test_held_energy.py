"""The readings law_energy_hold = 'touchdown' / 'midstance' (leg/hybrid/held_energy.py): the
ground law's E held in stance as a 13th state.

Physics: the held value equals the law's E right after each impact (and at the CoM's lowest
point for 'midstance'), measured here by the independent numpy model of conftest, over the
whole stance and from hop to hop; the law acts with it. Exactness
of the hybrid system: every Jacobian of the 13-state against central differences, and the
analytic monodromy of the section map (variational equations + saltation matrices, the
resets' dE/dx included) against finite differences of the whole return map; dropping the
reset's dE/dx row is detected. The default reading keeps the 12-state system."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hopleg_pin import load_leg, load_params
from hopleg_pin.analysis import monodromy_from_run, poincare_jacobian
from hopleg_pin.leg.body.coords import NX
from hopleg_pin.leg.control import FLIGHT, is_stance
from hopleg_pin.hybrid.engine import HybridRun, central_differences
from hopleg_pin.leg.hybrid.held_energy import EH, MIDSTANCE, HeldEnergySystem, leg_system
from hopleg_pin.leg.hybrid.leg_system import LegHybridSystem
from hopleg_pin.config import replace_path
from hopleg_pin.leg.cache import load_cache
from hopleg_pin.studies.orbit import UNKNOWNS, OrbitProblem, find_orbit, state_of, unknowns_of

HOLDS = ("touchdown", "midstance")


def _params(hold, case="B", **extra):
    p = replace_path(load_params().case(case), "readings.law_energy_hold", hold)
    for k, v in extra.items():
        p = replace_path(p, k, v)
    return p


def _x0(case="B"):
    """The default reading's orbit of the case: a touchdown state near the held orbits."""
    return np.array(load_cache()[case]["touchdown_state"])


@pytest.fixture(scope="module", params=HOLDS)
def period(request):
    """(hold, problem, x0, one period from x0)."""
    prob = OrbitProblem(_params(request.param))
    x0 = _x0()
    run = prob.period(x0)
    assert prob._ok(run), run.message
    return request.param, prob, x0, run


def test_default_reading_keeps_the_12_state_system():
    s = leg_system(load_leg(load_params()))
    assert type(s) is LegHybridSystem and s.state_dim == NX
    assert isinstance(leg_system(load_leg(_params("touchdown"))), HeldEnergySystem)
    # the 12-state system cannot hold E: it says so instead of reading the live E
    with pytest.raises(ValueError, match="law_energy_hold.*leg_system"):
        LegHybridSystem(load_leg(_params("midstance")))


def test_positive_work_uses_the_held_law(period):
    """The actuator work of the costs (studies/costs.py) evaluates the ground law with E_h:
    it equals the work of the torques -P_E (E_h - E0) s, +M_D computed here."""
    from hopleg_pin.studies.costs import control_torques, positive_work
    _, prob, _, run = period
    s = prob.system
    arc = next(a for a in run.arcs if is_stance(a.mode) and a.mode[1] and a.mode[2])
    y = arc.x[len(arc.x) // 2]
    tau = control_torques(s, y, arc.mode)
    a = -s.leg.params.control.PE * (y[EH] - s.leg.params.control.E0)
    assert tau[3] == pytest.approx(a * arc.mode[1], rel=1e-12)
    assert tau[4] == pytest.approx(a * arc.mode[2], rel=1e-12)
    assert positive_work(s, run) > 0.0


@pytest.fixture(scope="module", params=HOLDS)
def hops(request):
    """(hold, system, run, law's E by the independent model): four hops of B from the
    default reading's orbit, a transient of the held system (its post-impact E rises by 14
    J over the hops for 'touchdown', by 2.3 J for 'midstance')."""
    from conftest import RefLeg
    from hopleg_pin.leg.hybrid.simulate import simulate

    p = _params(request.param)
    assert p.readings.law_kinetic_energy == "T" and p.ground.slope == 0.0   # E = T + U
    ref = RefLeg(p)

    def law_E(x):
        """The law's E = T + U of a leg state, from the numpy model (no Pinocchio)."""
        q, v = x[:6], x[6:NX]
        return (ref.kinetic_energy(q, v) + ref.gravity_energy(q)
                + (ref.spring_energy(q) if ref.springs_in_energy else 0.0))

    res = simulate(p, hops=4, x0=_x0())
    assert res.status.value == "completed" and len(res.hops) == 4, res.message
    return request.param, leg_system(load_leg(p)), res.run, law_E


#: the numpy model's energy agrees with Pinocchio's to 1e-12 relative (tests/test_body.py)
E_REL = 1e-12


def test_held_value_is_measured_after_each_impact(hops):
    """The held E_h equals the law's E measured just after each impact (computed here from
    the recorded post-impact state by the independent model, not the pre-impact one), over
    the whole stance to lift-off for 'touchdown'; for 'midstance' until the CoM's lowest
    point, then E there. A new impact measures anew: E_h follows E(x+) from hop to hop."""
    hold, s, run, law_E = hops
    tds = [k for k, e in enumerate(run.events) if e.name == "touchdown"]
    assert len(tds) == 5
    measured = []
    for k, k_next in zip(tds, tds[1:]):
        td = run.events[k]
        E_td = law_E(td.x_plus[:NX])
        assert abs(E_td - law_E(td.x_minus[:NX])) > 1.0   # the impact loses T_c: it matters
        measured.append(E_td)
        # the events and arcs of this hop: arc i starts at event i (simulate records the
        # first touchdown as event 0, the engine's run starts just after it)
        stance = [(run.events[i], run.arcs[i]) for i in range(k, k_next)
                  if run.arcs[i].mode != FLIGHT]
        names = [e.name for e, _ in stance]
        expected = E_td
        if hold == "touchdown":
            assert MIDSTANCE not in names
        else:
            assert names.count(MIDSTANCE) == 1
        for ev, arc in stance:
            if ev.name == MIDSTANCE:
                # the CoM's lowest point: z_G' = 0 there; E is measured anew there
                assert abs(s.com_vz.value(ev.x_minus[:NX])) < 1e-9
                assert ev.x_minus[EH] == pytest.approx(E_td, rel=E_REL)
                expected = law_E(ev.x_minus[:NX])
                assert abs(expected - E_td) > 1.0        # a different value: it matters
                np.testing.assert_array_equal(ev.x_plus[:NX], ev.x_minus[:NX])
            # at both ends of every stance arc (the switches' resets keep it)
            assert arc.x[0, EH] == pytest.approx(expected, rel=E_REL), (ev.name, arc.mode)
            assert arc.x[-1, EH] == pytest.approx(expected, rel=E_REL), (ev.name, arc.mode)
        lift = stance[-1][1].x[-1]
        assert abs(law_E(lift[:NX]) - lift[EH]) > 1.0     # the live E moved on; E_h did not
    # E(x+) changes from hop to hop in this transient, and E_h with it (a value held over
    # from the previous hop would fail the checks above by these differences)
    assert min(abs(np.diff(measured))) > 0.1, measured


def test_the_law_acts_with_the_held_value(period):
    """In stance the ankle and knee torques are -P_E (E_h - E0) s, with E_h, not E(x)."""
    _, prob, _, run = period
    s = prob.system
    PE, E0 = s.leg.params.control.PE, s.leg.params.control.E0
    arc = next(a for a in run.arcs if is_stance(a.mode) and a.mode[1] and a.mode[2])
    y = arc.x[len(arc.x) // 2]
    MB, MC, _ = s.inner.ground_controller.values(s._x(y), arc.mode)
    assert MB == pytest.approx(-PE * (y[EH] - E0) * arc.mode[1], rel=1e-12)
    assert MC == pytest.approx(-PE * (y[EH] - E0) * arc.mode[2], rel=1e-12)
    assert abs(s.measure.value(y[:NX]) - y[EH]) > 1e-3   # E(x) moved on: not what it uses


def _fd(fn, y):
    return central_differences(fn, y, 1e-6 * np.maximum(np.abs(y), 1.0))


def test_13_state_jacobians_match_central_differences(period):
    """Stance vector field (with its E_h column), lift-off and mid-stance guards, the
    impact and mid-stance resets with their dE/dx row: analytic against differences."""
    hold, prob, x0, run = period
    s = prob.system
    arc = next(a for a in run.arcs if is_stance(a.mode) and a.mode[1] and a.mode[2])
    y = arc.x[len(arc.x) // 2].copy()
    m = s.mode(arc.mode)
    f, J = m.rhs_and_jacobian(y)
    np.testing.assert_allclose(f, m.rhs(y), rtol=0, atol=1e-12)
    Jfd = _fd(m.rhs, y)
    assert np.abs(J[:, EH]).max() > 1e-3                  # the column is not zero
    np.testing.assert_allclose(J, Jfd, rtol=1e-6, atol=1e-6 * np.abs(Jfd).max())
    assert not J[EH].any()
    for tr in m.transitions:
        g = tr.guard
        if g.grad is None:
            continue
        gfd = _fd(g.fn, y)[0]
        np.testing.assert_allclose(g.grad(y), gfd, rtol=1e-6,
                                   atol=1e-6 * max(1.0, np.abs(gfd).max()), err_msg=g.name)
        if g.name == "liftoff":
            assert abs(g.grad(y)[EH]) > 1e-3
        if g.name == MIDSTANCE:
            Rfd = _fd(tr.reset, y)
            np.testing.assert_allclose(tr.reset_jacobian(y), Rfd, atol=1e-6)
    # the impact that starts the stance: [[G, 0], [dE(x+) G, 0]]
    y0 = s.engine_state(x0)
    touch = next(tr for tr in s.mode(FLIGHT).transitions if tr.guard.name == "touchdown")
    G = touch.reset_jacobian(y0)
    Gfd = _fd(touch.reset, y0)
    np.testing.assert_allclose(G, Gfd, rtol=1e-6, atol=1e-6 * np.abs(Gfd).max())
    assert np.abs(G[EH, :NX]).max() > 1.0 and not G[:, EH].any()


def _analytic_and_fd_section_jacobians(p, x0):
    prob = OrbitProblem(p)
    u = unknowns_of(x0)
    _, DP, _ = prob.monodromy(u)
    return prob, u, DP, prob.fd_section_jacobian(u)


@pytest.mark.parametrize("hold", HOLDS)
def test_analytic_monodromy_matches_finite_differences_of_the_return_map(hold):
    """The 10 x 10 section-map Jacobian from the 13-state variational equations and
    saltation matrices equals central differences of the whole return map, entry by entry;
    without the resets' dE/dx rows it does not (the check has teeth)."""
    prob, u, DP, DPfd = _analytic_and_fd_section_jacobians(_params(hold), _x0())
    scale = np.abs(DPfd).max()
    assert np.abs(DP - DPfd).max() < 2e-5 * scale, np.abs(DP - DPfd).max() / scale
    # the same monodromy with E_h treated as a constant of the state (dE/dx rows zero)
    s = prob.system
    x0 = s.engine_state(state_of(u))
    run = prob.period(x0, variational=True)
    for k, ev in enumerate(run.events):
        if ev.name == MIDSTANCE:
            g = ev.g_x.copy()
            g[EH, :NX] = 0.0
            run.events[k] = dataclasses.replace(ev, g_x=g)
    inner = HybridRun(run.status, run.arcs, run.events[:-1])
    G0 = s.impact_jacobian(x0).copy()
    G0[EH, :NX] = 0.0
    last = run.events[-1]
    wrong = poincare_jacobian(monodromy_from_run(inner) @ G0, s.flight_rhs(last.x_minus),
                              s.section_normal(last.x_minus))[np.ix_(UNKNOWNS, UNKNOWNS)]
    assert np.abs(wrong - DPfd).max() > 1e-3 * scale


@pytest.mark.slow
@pytest.mark.parametrize("hold", HOLDS)
@pytest.mark.parametrize("case", ["A", "B"])
def test_held_orbits_converge_with_matching_multipliers(hold, case):
    """The held orbits of A and B from the default reading's orbits: converged, stable,
    the multipliers of the analytic monodromy those of the finite-difference return map,
    one more zero multiplier (the impact resets E_h), the hop's held value its touchdown
    measurement."""
    res = find_orbit(_params(hold, case), _x0(case), check_fd=True)
    assert res.converged, res.status
    assert res.fd_multiplier_max_abs_diff <= 1e-5
    reasons = sorted(t.reason for t in res.floquet.trivial)
    assert reasons == ["projection/zero"] * 4 + ["symmetry", "time shift"]
    assert len(res.floquet.nontrivial) == 7 and res.stable
    assert res.touchdown_state.shape == (NX,)
