"""A sgn switch whose new stance mode would make the ground pull is a lift-off at the switch.

The ground law (7)-(8) flips its torques when th12' or th23' crosses zero. Late in a stance,
with the law's E held at its touchdown value, the flip of the knee torque can turn the
ground's normal force from pushing to pulling at once (+13 N before, negative after). A
unilateral contact cannot pull: the contact releases at the switch's instant, the leg is in
flight (the tiptoe's free normal acceleration is then upward). Before this rule lift-off
fired only on a crossing of F_n in time, so such a stance went on glued to a pulling ground.

The case: the orbit of A's parameters at K_v = 0.39 under ``law_energy_hold = touchdown``,
``law_kinetic_energy = 2T``, inside the K_v interval (0.3817, 0.3995) where B's walk up
reaches this kind of orbit (docs/paper-comparison.md). Physics checked: the run goes to
flight at th23' = 0 with F_n > 0 before and < 0 in the flipped stance, the ground never
pulls after it has pushed, the flight is consistent (tiptoe accelerating off the ground);
the hop's indicators see the lift-off; the analytic section-map Jacobian (saltation of the
switch guard with f+ the flight field) equals finite differences of the return map, and the
saltation of a zero-length stance arc followed by a lift-off crossing does not.
"""

from __future__ import annotations

import numpy as np
import pytest

from hopleg_pin import load_params
from hopleg_pin.analysis import monodromy_from_run, poincare_jacobian, saltation_matrix
from hopleg_pin.leg.body.coords import DTH23, DZA
from hopleg_pin.leg.control import FLIGHT, is_stance, stance_signs
from hopleg_pin.hybrid.engine import HybridRun, central_differences
from hopleg_pin.leg.hybrid.leg_system import _jump_lifts
from hopleg_pin.leg.hybrid.simulate import hops_of_run
from hopleg_pin.config import replace_path
from hopleg_pin.leg.cache import load_cache
from hopleg_pin.studies.orbit import UNKNOWNS, OrbitProblem, find_orbit, unknowns_of

READINGS = {"readings.law_energy_hold": "touchdown", "readings.law_kinetic_energy": "2T"}


def _params(kv: float):
    p = load_params().case("A")
    for k, v in {**READINGS, "control.Kv": kv}.items():
        p = replace_path(p, k, v)
    return p


@pytest.fixture(scope="module")
def orbit():
    """(problem, touchdown state, one period) of the orbit at K_v = 0.39 (Newton from the
    default reading's cached A, 4 iterations)."""
    p = _params(0.39)
    res = find_orbit(p, np.array(load_cache()["A"]["touchdown_state"]), analyse=False)
    assert res.converged, res.message
    prob = OrbitProblem(p)
    run = prob.period(prob.system.engine_state(res.touchdown_state))
    assert prob._ok(run), run.message
    return prob, res.touchdown_state, run


def test_jump_rule_is_the_liftoff_guards_crossing_rule():
    """push_to_pull: a jump from pushing to pulling lifts off; a pull that was there before
    (the pulling start after the impact) and a jump into pushing do not. any_zero: a jump
    across zero either way, as its guard fires on a crossing either way."""
    assert _jump_lifts(24.0, -0.13, -1) and _jump_lifts(24.0, 0.0, -1)
    assert not _jump_lifts(-5.0, -10.0, -1) and not _jump_lifts(-5.0, 10.0, -1)
    assert not _jump_lifts(24.0, 3.0, -1)
    assert _jump_lifts(24.0, -0.13, 0) and _jump_lifts(-5.0, 10.0, 0)
    assert not _jump_lifts(-5.0, -10.0, 0)


def test_switch_that_would_pull_is_a_liftoff_and_the_ground_never_pulls(orbit):
    prob, x0, run = orbit
    s = prob.system
    (lo,) = [e for e in run.events if e.name == "liftoff"]
    # the event is the knee switch (th23' = 0), released into flight
    assert lo.guard == "switch_th23" and lo.label == "liftoff@switch_th23"
    assert lo.mode_after == FLIGHT and abs(lo.x_minus[DTH23]) < 1e-9
    np.testing.assert_array_equal(lo.x_plus, lo.x_minus)
    # the ground pushes before the switch; the flipped stance would have to pull
    s12, s23 = stance_signs(lo.mode_before)
    flipped = ("stance", s12, -s23)
    F_before = s.contact_force(lo.x_minus, lo.mode_before)[1]
    F_flipped = s.contact_force(lo.x_minus, flipped)[1]
    assert F_before > 1.0 and F_flipped < 0.0, (F_before, F_flipped)
    # consistent flight: the tiptoe, at rest on the ground, accelerates off it
    assert s.flight_rhs(lo.x_plus)[DZA] > 0.0
    # no stance arc after the lift-off; after the ground has first pushed it never pulls
    stance_arcs = [a for a in run.arcs if is_stance(a.mode)]
    assert all(a.t_end <= lo.t for a in stance_arcs)
    hops, traj = hops_of_run(s, run, x0, sample_dt=2e-4)
    st = traj.phase == "stance"
    Fz, t = traj.contact_force[st, 1], traj.t[st]
    first_push = t[np.argmax(Fz > 0.0)]
    assert Fz[t > first_push + 0.01].min() > 0.0
    # the indicators see the lift-off at the switch
    (hop,) = hops
    assert hop.stance_time == pytest.approx(lo.t, abs=1e-12)
    assert hop.flight_time == pytest.approx(run.events[-1].t - lo.t, abs=1e-12)
    assert (lo.t, "liftoff") in traj.events


def _composed(run, override):
    """M = S_k Phi_k ... S_1 Phi_1 of the run's arcs, event k's saltation matrix replaced
    by ``override[k]`` where given."""
    M = np.eye(run.arcs[0].x.shape[1])
    for i, arc in enumerate(run.arcs):
        M = arc.phi @ M
        if i < len(run.events):
            ev = run.events[i]
            S = override.get(i)
            if S is None:
                S = saltation_matrix(ev.f_minus, ev.f_plus, ev.g_x, ev.h_x)
            M = S @ M
    return M


def test_analytic_monodromy_equals_finite_differences_through_the_switch_liftoff(orbit):
    """The section-map Jacobian from the variational run (the lift-off at the switch with
    the saltation of the switch guard, f- the stance field, f+ the flight field) equals
    central differences of the whole return map; composing instead a switch into the
    pulling stance and a lift-off crossing there at the same instant is visibly wrong."""
    prob, x0, _ = orbit
    u = unknowns_of(x0)
    _, DP, run = prob.monodromy(u)
    DPfd = prob.fd_section_jacobian(u)
    scale = np.abs(DPfd).max()
    assert np.abs(DP - DPfd).max() < 2e-5 * scale, np.abs(DP - DPfd).max() / scale

    # the wrong composition: zero-length arc in the flipped (pulling) stance, then lift-off
    s = prob.system
    k = next(i for i, e in enumerate(run.events) if e.guard == "switch_th23")
    ev = run.events[k]
    s12, s23 = stance_signs(ev.mode_before)
    flipped = ("stance", s12, -s23)
    f_pull = s.mode(flipped).rhs(ev.x_minus)
    h_lo = central_differences(lambda y: s.normal_force(y, flipped), ev.x_minus)[0]
    n = len(ev.x_minus)
    S_wrong = saltation_matrix(f_pull, ev.f_plus, np.eye(n), h_lo) @ \
        saltation_matrix(ev.f_minus, f_pull, np.eye(n), ev.h_x)
    inner = HybridRun(run.status, run.arcs, run.events[:-1])
    G0 = s.impact_jacobian(s.engine_state(x0))
    last = run.events[-1]

    def section(M_inner):
        return poincare_jacobian(M_inner @ G0, s.flight_rhs(last.x_minus),
                                 s.section_normal(last.x_minus))[np.ix_(UNKNOWNS, UNKNOWNS)]

    np.testing.assert_allclose(section(_composed(inner, {})),
                               section(monodromy_from_run(inner)), rtol=0, atol=1e-12 * scale)
    wrong = section(_composed(inner, {k: S_wrong}))
    assert np.abs(wrong - DPfd).max() > 1e-3 * scale


def test_with_two_contacts_the_switch_releases_only_the_contacts_it_makes_pull():
    """Toe and heel both on the ground (``contact.heel``): the target of a switch drops the
    contacts whose normal force the switch turns from pushing to pulling, as the lift-off
    transitions do, and the event is named after the first one released (the toe first).
    The forces are set by hand here (the rule, not a trajectory): [toe, heel] in the old
    and in the new mode."""
    from hopleg_pin.leg.body.leg import Leg
    from hopleg_pin.leg.hybrid.leg_system import LegHybridSystem

    p = replace_path(load_params().case("B"), "contact.heel", True)
    s = LegHybridSystem(Leg(p))
    both = ("toe", "heel")
    old, new = ("stance", 1, 1, both), ("stance", 1, -1, both)
    x = np.array(load_cache()["B"]["touchdown_state"])

    def with_forces(F_old, F_new):
        table = {old: F_old, new: F_new, ("stance", 1, -1): (F_new[0],),
                 ("stance", 1, -1, ("heel",)): (F_new[1],)}
        s.contact_forces = lambda x, key: np.array([[0.0, f] for f in table[key]])
        return s._unilateral(x, old, new)

    assert with_forces((300.0, 200.0), (250.0, 150.0)) == new
    # the toe released, the heel keeps pushing: the heel's stance, a lift-off of the toe
    k = with_forces((300.0, 200.0), (-5.0, 150.0))
    assert k == ("stance", 1, -1, ("heel",)) and s._released_name(both, k) == "liftoff"
    # the heel released: the toe's stance, 'liftoff_heel'
    k = with_forces((300.0, 200.0), (250.0, -3.0))
    assert k == ("stance", 1, -1) and s._released_name(both, k) == "liftoff_heel"
    assert with_forces((300.0, 200.0), (-5.0, -3.0)) == FLIGHT
    assert s._released_name(both, FLIGHT) == "liftoff"
    assert s._released_name(both, new) is None
    # a heel that already pulled before the switch is not released by it (settle() decides
    # a pulling secondary contact's fate where it is entered, not the switch)
    assert with_forces((300.0, -1.0), (250.0, -3.0)) == new
