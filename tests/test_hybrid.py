"""The hybrid system: conservative vector fields, the stance KKT system (20), the events
(touchdown, sgn switches, lift-off), simulate() and its failure statuses."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp

from hopleg_pin import load_leg, load_params, replace_path
from hopleg_pin.leg.body.leg import GAMMA_Q, T_INV, T_PIN
from hopleg_pin.hybrid.engine import RunStatus, run_hybrid
from hopleg_pin.leg.hybrid.leg_system import FLIGHT, LegHybridSystem, is_stance, stance_key
from hopleg_pin.leg.hybrid.simulate import HOP_KEYS, default_touchdown_state, simulate
from conftest import conservative_params, random_state

G = 9.81


@pytest.fixture(scope="module")
def cons():
    """All controls off, no damping: only gravity and the springs."""
    return LegHybridSystem(load_leg(conservative_params()))


def stance_state(rng, leg, vscale=2.0):
    q, v = random_state(rng, leg, spread=0.2, vscale=vscale)
    q[:2] = 0.0
    v[:2] = 0.0
    return np.concatenate([q, v])


def sgn(a):
    return 1 if a >= 0 else -1


# --------------------------------------------------------------------------- conservation

def test_conservative_flight_field_conserves_energy(cons):
    rng = np.random.default_rng(11)
    q, v = random_state(rng, cons.leg, spread=0.2, vscale=2.0)
    x0 = np.concatenate([q, v])
    sol = solve_ivp(lambda t, y: cons.flight_rhs(y), (0.0, 1.0), x0, method="DOP853",
                    rtol=1e-12, atol=1e-12)
    assert sol.success
    E = np.array([cons.energy(y) for y in sol.y.T])
    assert np.max(np.abs(E - E[0])) <= 1e-8 * abs(E[0])
    # the springs really worked (energy went back and forth between the forms)
    Us = [cons.leg.spring_energy(y[:6]) for y in sol.y.T]
    assert max(Us) - min(Us) > 1.0
    # free flight: the CoM falls with g and keeps its horizontal velocity
    vg0 = cons.leg.com_velocity(sol.y[:6, 0], sol.y[6:, 0])
    vg1 = cons.leg.com_velocity(sol.y[:6, -1], sol.y[6:, -1])
    np.testing.assert_allclose(vg1 - vg0, [0.0, -G * sol.t[-1]], atol=1e-7)


def test_conservative_stance_field_conserves_energy(cons):
    """Stance field alone (lift-off ignored) from a pinned-toe state: the constraint does
    no work, so E is constant; the toe stays put."""
    rng = np.random.default_rng(12)
    x0 = stance_state(rng, cons.leg)
    sol = solve_ivp(lambda t, y: cons.stance_rhs(y, 1, 1), (0.0, 1.0), x0, method="DOP853",
                    rtol=1e-12, atol=1e-12)
    assert sol.success
    E = np.array([cons.energy(y) for y in sol.y.T])
    assert np.max(np.abs(E - E[0])) <= 1e-8 * abs(E[0])
    np.testing.assert_array_equal(sol.y[:2], 0.0)
    np.testing.assert_array_equal(sol.y[6:8], 0.0)
    assert np.ptp(sol.y[2]) > 0.1                      # it did move


def test_conservative_fields_ignore_sign_state(cons):
    """With P_E = 0 the sgn state has no effect on the stance field."""
    rng = np.random.default_rng(13)
    x = stance_state(rng, cons.leg)
    f = cons.stance_rhs(x, 1, 1)
    for s in ((1, -1), (-1, 1), (-1, -1)):
        np.testing.assert_array_equal(cons.stance_rhs(x, *s), f)


# --------------------------------------------------------------------------- stance (20)

def kkt(leg, x, tau_pin):
    """Own solve of (20): [H g^T; g 0] [qdd; lam] = [Q - C; 0] (gamma_q constant)."""
    q, v = x[:6], x[6:]
    H = leg.mass_matrix(q)
    Q = T_PIN.T @ tau_pin
    C = leg.nonlinear_effects(q, v)          # inertial + gravity terms of (1)
    K = np.block([[H, GAMMA_Q.T], [GAMMA_Q, np.zeros((2, 2))]])
    sol = np.linalg.solve(K, np.concatenate([Q - C, np.zeros(2)]))
    return sol[:6], sol[6:]


def test_stance_constraint_force_equals_own_kkt(system, leg):
    rng = np.random.default_rng(14)
    for _ in range(8):
        x = stance_state(rng, leg, vscale=3.0)
        for s12, s23 in ((1, 1), (-1, 1), (1, -1)):
            qdd, F = system.stance_accel(x, s12, s23)
            qdd_ref, lam = kkt(leg, x, system.stance_tau(x, s12, s23))
            scale = max(1.0, np.abs(lam).max())
            # paper: lam_z < 0 is pushing; the code reports the force on the toe, F_z > 0
            np.testing.assert_allclose(F, -lam, atol=1e-7 * scale)
            np.testing.assert_allclose(qdd, qdd_ref, atol=1e-7 * max(1, np.abs(qdd).max()))


def test_stance_field_is_reduced_equation_13(system, leg):
    """(13): rows 3..6 of H qdd + C = Q with qdd_A = 0 (H_red, C_red, Q_red)."""
    rng = np.random.default_rng(15)
    for _ in range(5):
        x = stance_state(rng, leg)
        q, v = x[:6], x[6:]
        f = system.stance_rhs(x, 1, -1)
        H = leg.mass_matrix(q)
        Q = T_PIN.T @ system.stance_tau(x, 1, -1)
        C = leg.nonlinear_effects(q, v)
        qdd_red = np.linalg.solve(H[2:, 2:], (Q - C)[2:])
        np.testing.assert_allclose(f[8:], qdd_red, atol=1e-7 * max(1, np.abs(qdd_red).max()))
        np.testing.assert_array_equal(f[:2], 0.0)
        np.testing.assert_array_equal(f[6:8], 0.0)
        np.testing.assert_array_equal(f[2:6], v[2:])


def test_toe_acceleration_zero_in_stance(system, leg):
    """Pinocchio's own constraint solution (before any zeroing) keeps the toe at rest."""
    rng = np.random.default_rng(16)
    for _ in range(6):
        x = stance_state(rng, leg, vscale=3.0)
        qp, vp = leg.to_pin(x[:6], x[6:])
        tau = system.stance_tau(x, 1, 1)
        a = pin.constraintDynamics(system.model, system.data, qp, vp, tau, system.cmodels,
                                   system.cdatas, system.prox)
        qdd = T_INV @ a
        np.testing.assert_allclose(qdd[:2], 0.0, atol=1e-8)
        # and the frame acceleration of A (classical, world-aligned) vanishes too
        pin.forwardKinematics(system.model, system.data, qp, vp, a)
        acc = pin.getFrameClassicalAcceleration(system.model, system.data,
                                                leg.frame_ids["A"],
                                                pin.LOCAL_WORLD_ALIGNED).linear
        np.testing.assert_allclose(acc, 0.0, atol=1e-8)


def test_contact_force_is_newton_for_the_whole_leg(system, leg):
    """F = M (a_G - g): the ground force is the only external force besides gravity."""
    rng = np.random.default_rng(17)
    for _ in range(6):
        x = stance_state(rng, leg, vscale=2.0)
        _, F = system.stance_accel(x, 1, -1)
        f = system.stance_rhs(x, 1, -1)
        h = 1e-6
        xp, xm = x + h * f, x - h * f
        aG = (leg.com_velocity(xp[:6], xp[6:]) - leg.com_velocity(xm[:6], xm[6:])) / (2 * h)
        np.testing.assert_allclose(F, leg.mass * (aG + np.array([0.0, G])),
                                   atol=1e-5 * max(1.0, np.abs(F).max()))


# --------------------------------------------------------------------------- events

def rigid_hop_state(leg, z0, vz):
    q = leg.standing_configuration()
    q[1] = z0
    v = np.zeros(6)
    v[1] = vz
    return np.concatenate([q, v])


@pytest.mark.parametrize("z0", [0.0, -0.01, 0.05])
def test_touchdown_fires_only_when_descending(cons, z0):
    """Thrown up rigidly (no torques act): the toe's upward passage of z = 0 is no
    touchdown; the event comes on the way down, at the ballistic time."""
    vz = 1.0
    x0 = rigid_hop_state(cons.leg, z0, vz)
    run = run_hybrid(cons, FLIGHT, x0, t_max=1.0, stop=lambda ev: True,
                     rtol=1e-11, atol=1e-11)
    assert run.status == RunStatus.COMPLETED
    ev = run.events[0]
    assert ev.name == "touchdown"
    t_expected = (vz + math.sqrt(vz ** 2 + 2 * G * z0)) / G
    assert ev.t == pytest.approx(t_expected, abs=1e-8)
    assert ev.x_minus[1] == pytest.approx(0.0, abs=1e-10)
    assert ev.x_minus[7] < 0
    assert is_stance(ev.mode_after)


def test_touchdown_does_not_fire_while_rising_from_below(cons):
    """A toe starting below ground and rising: no event for the upward crossing, and none
    at all within a window that ends before it comes back down."""
    x0 = rigid_hop_state(cons.leg, -0.02, 1.0)
    run = run_hybrid(cons, FLIGHT, x0, t_max=0.15, stop=lambda ev: True)
    assert run.status == RunStatus.TIME_LIMIT
    assert run.events == []
    assert run.x_end[1] > 0


@pytest.fixture(scope="module")
def stance_run():
    """Case B: one stance from the default touchdown up to lift-off."""
    leg = load_leg(load_params().case("B"))
    sy = LegHybridSystem(leg)
    x0 = default_touchdown_state(leg)
    xp = sy.impact(x0)
    key = stance_key(sgn(xp[9]), sgn(xp[10]))
    run = run_hybrid(sy, key, xp, t_max=1.0, stop=lambda ev: ev.name == "liftoff",
                     rtol=1e-10, atol=1e-10)
    return sy, run


def test_stance_run_reaches_liftoff(stance_run):
    sy, run = stance_run
    assert run.status == RunStatus.COMPLETED
    assert run.events[-1].name == "liftoff"
    assert run.events[-1].mode_after == FLIGHT
    names = [e.name for e in run.events]
    assert any(n.startswith("switch") for n in names)


def test_sign_switches_exactly_at_velocity_zeros(stance_run):
    sy, run = stance_run
    n_switch = 0
    for ev in run.events:
        if not ev.name.startswith("switch"):
            continue
        n_switch += 1
        i = 9 if ev.name == "switch_th12" else 10
        j = 1 if ev.name == "switch_th12" else 2
        assert abs(ev.x_minus[i]) < 1e-8, (ev.name, ev.x_minus[i])
        np.testing.assert_array_equal(ev.x_plus, ev.x_minus)      # no jump
        assert ev.mode_after[j] == -ev.mode_before[j]
        assert ev.mode_after[3 - j] == ev.mode_before[3 - j]
    assert n_switch >= 2


def test_sign_state_matches_velocity_signs_throughout(stance_run):
    """Between switches, sgn(th12') and sgn(th23') equal the mode's sign state: no zero
    crossing was missed and none was invented."""
    sy, run = stance_run
    for arc in run.arcs:
        if not is_stance(arc.mode):
            continue
        _, s12, s23 = arc.mode
        t = np.linspace(arc.t_start, arc.t_end, 200)
        X = arc.sample(t, 12)
        for i, s in ((9, s12), (10, s23)):
            clear = np.abs(X[:, i]) > 1e-6
            assert np.all(np.sign(X[clear, i]) == s), (arc.mode, i)


def test_liftoff_at_push_to_pull_crossing(stance_run):
    sy, run = stance_run
    ev = run.events[-1]
    key = ev.mode_before
    F = sy.contact_force(ev.x_minus, key)
    arc = run.arcs[-1]
    Fz_arc = [sy.contact_force(x, key)[1] for x in arc.x]
    peak = max(abs(f) for f in Fz_arc)
    assert abs(F[1]) < 1e-7 * peak
    before = arc.sample(np.array([ev.t - 1e-4, ev.t - 1e-3]), 12)
    assert all(sy.contact_force(x, key)[1] > 0 for x in before)
    np.testing.assert_array_equal(ev.x_plus, ev.x_minus)          # G2F: no jump
    # the ground pushed during the stance (not a lift-off on the pulling start)
    assert peak > 1000.0


def test_pulling_start_is_not_a_liftoff(stance_run):
    """Right after the impact the ground may pull (F_z < 0, MODEL_NOTES); lift-off is the
    push -> pull crossing, so the run goes on through it."""
    sy, run = stance_run
    arc0 = run.arcs[0]
    F0 = sy.contact_force(arc0.x[0], arc0.mode)[1]
    lift = [e for e in run.events if e.name == "liftoff"]
    assert len(lift) == 1
    if F0 < 0:
        assert lift[0].t > run.arcs[0].t_start + 1e-3


# --------------------------------------------------------------------------- simulate

@pytest.fixture(scope="module")
def sim_a():
    return simulate(case="A", hops=3)


def test_simulate_returns_status_hops_and_trajectory(sim_a):
    res = sim_a
    assert isinstance(res.status, RunStatus)
    # case A's three hops from the standing start complete
    assert res.status == RunStatus.COMPLETED, (res.status, res.message)
    assert len(res.hops) == 3
    for h in res.hops_as_dicts():
        assert set(h) == set(HOP_KEYS)
        for k, val in h.items():
            vals = np.atleast_1d(np.asarray(val, dtype=float))
            assert np.all(np.isfinite(vals)), (k, val)
    tr = res.trajectory
    n = len(tr.t)
    assert tr.q.shape == (n, 6) and tr.v.shape == (n, 6) and tr.energy.shape == (n,)
    assert set(np.unique(tr.phase)) == {"flight", "stance"}
    assert np.all(np.diff(tr.t) >= 0)
    st = tr.phase == "stance"
    assert np.all(np.isfinite(tr.contact_force[st]))
    assert np.all(np.isnan(tr.contact_force[~st]))
    assert np.all(np.abs(tr.q[st, 1]) < 1e-9)        # toe on the ground in stance


def test_simulate_hop_records_are_consistent(sim_a):
    res = sim_a
    leg = load_leg(res.params)
    sy = LegHybridSystem(leg)
    tds = [e for e in res.run.events if e.name == "touchdown"]
    for h, ev in zip(res.hops, tds):
        assert h.t_touchdown == pytest.approx(ev.t)
        assert h.period == pytest.approx(h.stance_time + h.flight_time)
        assert h.flight_fraction == pytest.approx(h.flight_time / h.period)
        x = np.array(h.touchdown_state)
        assert x[1] == pytest.approx(0.0, abs=1e-9) and x[7] < 0
        # the recorded CMSKE is the kinetic energy the impact really took
        xp = sy.impact(x)
        lost = leg.kinetic_energy(x[:6], x[6:]) - leg.kinetic_energy(xp[:6], xp[6:])
        assert h.cmske == pytest.approx(lost, rel=1e-8)
        assert h.kinetic_energy_before == pytest.approx(leg.kinetic_energy(x[:6], x[6:]))
        assert 0 < h.cmske_ratio < 1


def test_hop_force_statistics_use_own_stance_only(sim_a):
    res = sim_a
    tr = res.trajectory
    for h in res.hops:
        own = (tr.phase == "stance") & (tr.t >= h.t_touchdown) & \
            (tr.t <= h.t_touchdown + h.stance_time)
        Fz = tr.contact_force[own, 1]
        assert h.peak_vertical_force == pytest.approx(Fz.max(), rel=1e-12)
        assert h.min_vertical_force == pytest.approx(Fz.min(), rel=1e-12)


def test_simulate_zero_hops(leg):
    res = simulate(hops=0)
    assert res.status == RunStatus.COMPLETED
    assert res.hops == []


# --------------------------------------------------------------------------- failures

def test_fast_forward_start_falls():
    """A huge horizontal speed at touchdown: the leg is thrown over and falls: a status,
    not an exception (P_E = 0 so that no Filippov sliding ends the run first)."""
    p = replace_path(load_params(), "control.PE", 0.0)
    leg = load_leg(p)
    x0 = default_touchdown_state(leg)
    x0[6] = 10.0
    res = simulate(p, x0=x0, hops=3)
    assert res.status == RunStatus.FELL
    ev = res.run.events[-1]
    assert ev.name in ("fall_hip", "fall_com")
    zfall = p.limits.fall_height
    z = leg.com(ev.x_minus[:6])[1] if ev.name == "fall_com" else \
        leg.points(ev.x_minus[:6])["D"][1]
    assert z == pytest.approx(zfall, abs=1e-8)
    assert "fall" in res.message


def test_lying_start_is_a_fall(leg):
    q = leg.standing_configuration()
    q[2] += 1.3                      # tipped forward until the leg lies near the ground
    assert leg.com(q)[1] < load_params().limits.fall_height
    assert leg.points(q)["D"][1] < load_params().limits.fall_height
    x0 = np.concatenate([q, np.zeros(6)])
    x0[7] = -0.5
    res = simulate(x0=x0, hops=2)
    assert res.status == RunStatus.FELL


def test_no_touchdown_status():
    p = replace_path(load_params(), "limits.max_flight_time", 1e-3)
    res = simulate(p, hops=2)
    assert res.status == RunStatus.NO_TOUCHDOWN
    assert res.run.arcs[-1].mode == FLIGHT
    assert any(e.name == "liftoff" for e in res.run.events)
    assert res.run.arcs[-1].t_end - res.run.arcs[-1].t_start == pytest.approx(1e-3, rel=1e-9)


def test_no_liftoff_status():
    p = replace_path(load_params(), "limits.max_stance_time", 1e-3)
    res = simulate(p, hops=2)
    assert res.status == RunStatus.NO_LIFTOFF
    assert is_stance(res.run.arcs[-1].mode)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_start_is_value_error(leg, bad):
    x0 = default_touchdown_state(leg)
    x0[3] = bad
    with pytest.raises(ValueError, match="finite"):
        simulate(x0=x0, hops=1)


def test_bad_start_shape_and_height(leg):
    with pytest.raises(ValueError, match="12"):
        simulate(x0=np.zeros(11), hops=1)
    x0 = default_touchdown_state(leg)
    x0[1] = 0.1
    with pytest.raises(ValueError, match="zA"):
        simulate(x0=x0, hops=1)


def test_variational_run_samples_match_the_plain_run():
    """Variational runs interpolate event-free steps by cubic Hermite (cheaper than DOP853's
    dense output of the n + n^2 system); their samples must match the plain run's, whose
    steps differ, to the integration tolerance's order."""
    from hopleg_pin.leg.cache import load_cache
    from hopleg_pin.studies.orbit import OrbitProblem
    p = load_params().case("A")
    prob = OrbitProblem(p)
    x0 = np.array(load_cache()["A"]["touchdown_state"])
    plain, var = prob.period(x0), prob.period(x0, variational=True)
    assert [e.name for e in plain.events] == [e.name for e in var.events]
    for a, b in zip(plain.arcs, var.arcs):
        ts = np.linspace(a.t_start, min(a.t_end, b.t_end), 97)[1:-1]
        np.testing.assert_allclose(b.sample(ts, 12), a.sample(ts, 12), rtol=0, atol=2e-7)


def test_state_dense_output_equals_scipys_on_the_state_part():
    """The state-only DOP853 interpolant is scipy's dense output restricted to the state."""
    from scipy.integrate import DOP853

    from hopleg_pin.hybrid.engine import _state_dense_output

    def rhs(x):
        return np.array([x[1], -math.sin(x[0])])

    def full(t, y):
        A = np.array([[0.0, 1.0], [-math.cos(y[0]), 0.0]])
        return np.concatenate([rhs(y[:2]), (A @ y[2:].reshape(2, 2)).ravel()])

    solver = DOP853(full, 0.0, np.array([1.0, 0.0, 1.0, 0.0, 0.0, 1.0]), 5.0, rtol=1e-10,
                    atol=1e-10)
    for _ in range(4):
        solver.step()
        mine, theirs = _state_dense_output(solver, rhs, 2), solver.dense_output()
        for t in np.linspace(solver.t_old, solver.t, 7):
            np.testing.assert_allclose(mine(t), theirs(t)[:2], rtol=0, atol=1e-14)


def test_stance_force_ratio_is_taken_where_the_ground_pushes_firmly():
    """On B's orbit F_z falls to 0 at lift-off while F_x stays ~270 N, so |F_x/F_z| over all
    pushing samples grows without bound toward lift-off (4x the firm value at the last 1 ms
    sample here, 1e14 at the lift-off sample itself); the indicator takes the samples with
    F_z >= 5 % of the peak."""
    from hopleg_pin import simulate
    from hopleg_pin.leg.cache import load_cache
    p = load_params().case("B")
    res = simulate(p, hops=1, x0=np.array(load_cache()["B"]["touchdown_state"]))
    hop, tr = res.hops[0], res.trajectory
    st = (tr.phase == "stance") & (tr.t < hop.t_touchdown + hop.stance_time)
    Fx, Fz = tr.contact_force[st, 0], tr.contact_force[st, 1]
    firm = Fz >= 0.05 * Fz.max()
    assert hop.stance_force_ratio_max == pytest.approx(np.max(np.abs(Fx[firm] / Fz[firm])))
    assert 0.0 < hop.stance_force_ratio_max < 10.0
    push = Fz > 0
    assert np.max(np.abs(Fx[push] / Fz[push])) > 2 * hop.stance_force_ratio_max
