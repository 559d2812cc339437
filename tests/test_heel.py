"""Heel contact (issue 12): a second unilateral contact at the heel (``contact.heel``; the
ankle B, or ``contact.heel_offset`` behind it). Two-point impacts through two Pinocchio
RigidConstraintModels (leg/body/contact.py ContactSet), checked on a toy rigid bar with known
answers, and the momentum balance about the tiptoe across the leg's heel impact."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from hopleg_pin import load_params, replace_path
from hopleg_pin.leg.body.contact import ContactPoint, ContactSet, LegContact
from hopleg_pin.leg.body.coords import state_to_pin
from hopleg_pin.leg.body.leg import Leg
from hopleg_pin.hybrid.engine import run_hybrid
from hopleg_pin.leg.hybrid.leg_system import LegHybridSystem, is_stance
from hopleg_pin.leg.cache import load_cache

M_BAR, L_BAR = 2.0, 0.8


class _Bar:
    """A homogeneous planar bar (x, z, rotation about y) with contact frames at its ends."""

    def __init__(self):
        m = pin.Model()
        jx = m.addJoint(0, pin.JointModelPX(), pin.SE3.Identity(), "x")
        jz = m.addJoint(jx, pin.JointModelPZ(), pin.SE3.Identity(), "z")
        jr = m.addJoint(jz, pin.JointModelRY(), pin.SE3.Identity(), "ry")
        I = M_BAR * L_BAR ** 2 / 12
        m.appendBodyToJoint(jr, pin.Inertia(M_BAR, np.zeros(3), np.diag([I, I, I])),
                            pin.SE3.Identity())
        for name, x in (("end1", -L_BAR / 2), ("end2", L_BAR / 2)):
            m.addFrame(pin.Frame(name, jr, 0, pin.SE3(np.eye(3), np.array([x, 0.0, 0.0])),
                                 pin.FrameType.OP_FRAME))
        m.gravity.linear = np.array([0.0, 0.0, -9.81])
        self.model = m


def _bar_set(names):
    bar = _Bar()
    contacts = tuple(LegContact(ContactPoint(n, n), bar) for n in names)
    return bar.model, ContactSet(bar.model, contacts)


def test_bar_landing_flat_on_two_feet_stops():
    """Both ends touch at once (any velocity of the bar's plane motion): the fully
    inelastic two-point impact leaves the bar at rest; total impulse = -m v_G."""
    model, cs = _bar_set(("end1", "end2"))
    q = np.array([0.3, 0.0, 0.0])
    for v in (np.array([0.0, -1.2, 0.0]), np.array([0.4, -2.0, 0.7])):
        v_plus = cs.impulse(q, v)
        np.testing.assert_allclose(v_plus, 0.0, atol=1e-9)
        P = cs.data.impulse_c
        total = np.array([P[0] + P[3], P[2] + P[5]])
        np.testing.assert_allclose(total, -M_BAR * v[:2], rtol=1e-9, atol=1e-9)


def test_bar_landing_on_one_end_then_the_other():
    """The bar pivots about end 1 (pinned) with angular velocity w and lands flat: end 2's
    impulse removes the angular momentum about end 1, P_2 L = (m L^2 / 3) w, so
    P_2 = m L w / 3; end 1 takes the rest of the linear momentum, P_1 = m L w / 6."""
    model, single = _bar_set(("end1",))
    _, both = _bar_set(("end1", "end2"))
    w = 1.5                                        # end 2 moving down: rotation about +y
    # bar horizontal, end 1 at the origin: the CoM at +L/2 moves down with w L / 2
    q = np.array([L_BAR / 2, 0.0, 0.0])
    v = np.array([0.0, -w * L_BAR / 2, w])
    # end 1 is at rest (a pivot): the single-point impact leaves this velocity unchanged
    np.testing.assert_allclose(single.impulse(q, v), v, atol=1e-9)
    v_plus = both.impulse(q, v)
    np.testing.assert_allclose(v_plus, 0.0, atol=1e-9)
    P = both.data.impulse_c
    assert P[5] == pytest.approx(M_BAR * L_BAR * w / 3, rel=1e-9)
    assert P[2] == pytest.approx(M_BAR * L_BAR * w / 6, rel=1e-9)
    assert P[0] + P[3] == pytest.approx(0.0, abs=1e-9)


@pytest.fixture(scope="module")
def heel_B():
    """Case B with the heel: one period from the single-point orbit's touchdown state."""
    p = replace_path(load_params().case("B"), "contact.heel", True)
    leg = Leg(p)
    s = LegHybridSystem(leg)
    x0 = np.array(load_cache()["B"]["touchdown_state"])
    run = run_hybrid(s, s.stance_after_impact(x0), s.impact(x0), t_max=2.0,
                     stop=lambda e: e.name == "touchdown", rtol=1e-10, atol=1e-10)
    return leg, s, run


def test_heel_contact_from_the_parameters(heel_B):
    leg, s, _ = heel_B
    assert [c.name for c in s.contacts] == ["toe", "heel"]
    B = leg.points(leg.standing_configuration())["B"]
    heel = s.contacts[1]
    x = np.concatenate([leg.standing_configuration(), np.zeros(6)])
    assert heel.position(x) == pytest.approx(tuple(B), abs=1e-15)
    # behind B along the foot by heel_offset
    p2 = replace_path(leg.params, "contact.heel_offset", 0.05)
    s2 = LegHybridSystem(Leg(p2))
    hx, hz = s2.contacts[1].position(x)
    A = np.zeros(2)
    d = (np.array([hx, hz]) - B)
    assert np.linalg.norm(d) == pytest.approx(0.05, rel=1e-12)
    assert d @ (B - A) > 0                          # beyond B, away from the tiptoe


def test_heel_impact_momentum_balance_about_the_tiptoe(heel_B):
    """Across the heel's impact (toe pinned): the heel is stopped, the foot is at rest, and
    the change of the leg's angular momentum about the tiptoe A equals the moment of the
    heel's impulse about A (the toe's impulse acts at A); the linear momentum changes by
    the sum of both impulses."""
    leg, s, run = heel_B
    assert run.status.value == "completed", run.message
    ev = next(e for e in run.events if e.name == "touchdown_heel")
    assert ev.mode_before[3:] == ()                 # the toe alone held before it
    heel = s.contacts[1]
    assert abs(heel.height(ev.x_minus)) < 1e-12
    xm, xp = ev.x_minus, ev.x_plus
    np.testing.assert_allclose(xp[6:9], 0.0, atol=1e-9)          # the foot at rest
    cs = s.contact_set(("toe", "heel"))
    cs.impulse(*state_to_pin(xm))
    P = cs.data.impulse_c
    P_toe, P_heel = np.array([P[0], P[2]]), np.array([P[3], P[5]])

    def momentum(x):
        qp, vp = state_to_pin(x)
        h = pin.computeCentroidalMomentum(leg.model, leg.data, qp, vp)
        c = leg.data.com[0]
        A = np.array([x[0], 0.0, x[1]])
        return np.array(h.linear), np.array(h.angular) + np.cross(c - A, np.array(h.linear))

    (p0, L0), (p1, L1) = momentum(xm), momentum(xp)
    np.testing.assert_allclose(p1 - p0, [P_toe[0] + P_heel[0], 0.0, P_toe[1] + P_heel[1]],
                               atol=1e-8 * max(1.0, np.abs(P).max()))
    hx, hz = heel.position(xm)
    r = np.array([hx - xm[0], 0.0, hz - xm[1]])
    moment = np.cross(r, np.array([P_heel[0], 0.0, P_heel[1]]))
    assert L1[1] - L0[1] == pytest.approx(moment[1], abs=1e-8 * max(1.0, abs(moment[1])))
    assert P_heel[1] > 0 and leg.kinetic_energy(xp[:6], xp[6:]) < \
        leg.kinetic_energy(xm[:6], xm[6:])


def test_heel_separates_where_it_would_pull_and_stays_above_the_ground(heel_B):
    """After each heel impact the two-point stance holds only if the heel pushes; on case
    B it would pull (the ankle spring lifts the stopped heel), so the heel separates at once
    with zero normal velocity and rises; the heel never goes below the ground; a heel
    that holds pushes, and lifts at zero normal force."""
    leg, s, run = heel_B
    heel = s.contacts[1]
    tds = [e for e in run.events if e.name == "touchdown_heel"]
    assert tds
    for ev in tds:
        both = ("stance", ev.mode_after[1], ev.mode_after[2], ("toe", "heel"))
        Fn_heel = s.contact_forces(ev.x_plus, both)[1][1]
        holds = len(ev.mode_after) > 3 and "heel" in ev.mode_after[3]
        assert holds == (Fn_heel >= 0.0)
        assert abs(heel.height_gradient(ev.x_plus)[:6] @ ev.x_plus[6:]) < 1e-9
        if not holds:   # the toe-alone stance accelerates the heel up, off the ground
            assert s.contact_forces(ev.x_plus, ev.mode_after)[0][1] > 0.0
    for arc in run.arcs:
        h = np.array([heel.height(x) for x in arc.x])
        assert h.min() > -1e-8
        if is_stance(arc.mode) and len(arc.mode) > 3 and "heel" in arc.mode[3]:
            j = arc.mode[3].index("heel")
            assert np.abs(h).max() < 1e-8
            assert min(s.contact_forces(x, arc.mode)[j][1] for x in arc.x) > -1e-6
        elif arc.t_end - arc.t_start > 1e-3 and abs(h[0]) < 1e-12:
            assert h[len(h) // 2] > 0.0                   # rises after a separation


def test_passive_drop_every_mode_energy_and_heel_lift_off():
    """No control, dropped with the foot nearly flat: toe, toe + heel (the heel holds,
    pushing), heel alone, flight and the heel landing first all occur; every smooth arc
    conserves the energy, every impact loses some, the heel lifts at zero normal force and
    neither point goes below the ground."""
    from conftest import conservative_params
    from hopleg_pin.leg.hybrid.leg_system import FLIGHT
    p = replace_path(conservative_params(), "contact.heel", True)
    leg = Leg(p)
    s = LegHybridSystem(leg)
    q = leg.standing_configuration()
    q[2] = 0.15
    x = np.concatenate([q, np.zeros(6)])
    x[1] = 0.01
    run = run_hybrid(s, FLIGHT, x, t_max=0.45, rtol=1e-11, atol=1e-11)
    modes = {(a.mode[3] if len(a.mode) > 3 else ("toe",)) if is_stance(a.mode) else a.mode
             for a in run.arcs}
    assert {("toe",), ("toe", "heel"), ("heel",), FLIGHT} <= modes
    names = [e.name for e in run.events]
    assert "liftoff_heel" in names and "touchdown_heel" in names
    E = lambda y: leg.kinetic_energy(y[:6], y[6:]) + leg.potential_energy(y[:6])
    for arc in run.arcs:
        En = [E(y) for y in arc.x]
        assert np.ptp(En) < 1e-6, arc.mode
        for c in s.contacts:
            assert min(c.height(y) for y in arc.x) > -1e-8
    for ev in run.events:
        if ev.name.startswith("touchdown"):
            assert E(ev.x_plus) < E(ev.x_minus)
        if ev.name == "liftoff_heel":
            k = ev.mode_before[3].index("heel")
            assert abs(s.contact_forces(ev.x_minus, ev.mode_before)[k][1]) < 1e-6
    held = [a for a in run.arcs if is_stance(a.mode) and len(a.mode) > 3 and
            a.mode[3] == ("toe", "heel") and a.t_end - a.t_start > 1e-3]
    assert held and all(min(s.contact_forces(y, a.mode)[1][1] for y in a.x) > -1e-6
                        for a in held)


@pytest.mark.slow
def test_orbit_case_B_with_heel_contact_cli():
    """`hopleg orbit --case B --set contact.heel=true --json --check-fd`: converged, the heel's
    impacts and lift-offs in the hop record, variational and FD multipliers agreeing, and
    the ankle never below the ground (up to the integrator's tolerance)."""
    import json
    import subprocess
    import sys
    r = subprocess.run([sys.executable, "-m", "hopleg_pin.cli", "orbit", "--case", "B",
                        "--set", "contact.heel=true", "--json", "--check-fd"],
                       capture_output=True, text=True, timeout=1200)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["converged"] is True and d["parameters"]["contact"]["heel"] is True
    assert d["fd_multiplier_max_abs_diff"] <= 1e-5
    assert d["min_ankle_height"] >= -1e-9
    assert len(d["heel_impacts"]) >= 1 and len(d["heel_liftoffs"]) >= 1
    assert all(0.0 < t < d["stance_time"] for t in d["heel_impacts"])
