"""Each control law does what it is for (MODEL_NOTES, "Signs of the control laws").

Every test looks at the physics the law produces (energy flow, accelerations of the leg),
not only at the sign of a formula, and calls the controller objects the integrator calls
(``system.flight_controller``, ``system.ground_controller``; ``flight_tau`` / ``stance_tau``
are springs + those controllers, as in ``flight_rhs`` / ``stance_rhs``).
"""

from __future__ import annotations


import numpy as np
import pytest

from hopleg_pin import load_leg, load_params
from hopleg_pin.leg.body.coords import T_PIN
from hopleg_pin.hybrid.engine import run_hybrid
from hopleg_pin.leg.hybrid.leg_system import LegHybridSystem, is_stance, stance_key
from hopleg_pin.leg.hybrid.simulate import default_touchdown_state
from conftest import ZERO_GAINS, params_with, random_state


def system_with(**gains):
    """A hybrid system with every gain 0 except the ones given."""
    values = {k: 0.0 for k in ZERO_GAINS}
    values.update(gains)
    return LegHybridSystem(load_leg(params_with(load_params(), **values)))


def energy_rate(system, x, f, h=1e-6):
    """dE/dt along the vector field value f: directional central difference."""
    return (system.energy(x + h * f) - system.energy(x - h * f)) / (2 * h)


def flight_state(leg, v=None, dq=None, z=0.5):
    q = leg.standing_configuration()
    q[1] = z
    if dq is not None:
        q = q + dq
    return np.concatenate([q, np.zeros(6) if v is None else v])


@pytest.fixture(scope="module")
def post_impact(leg, system):
    return system.impact(default_touchdown_state(leg))


# --------------------------------------------------------------------------- flight damping

def test_flight_damping_torques_dissipate(leg):
    sy = system_with(DB=15.0, DC=20.0)
    rng = np.random.default_rng(5)
    for _ in range(6):
        q, v = random_state(rng, leg, vscale=3.0)
        x = np.concatenate([q, v])
        tau = sy.flight_controller.torques(x)
        power = tau @ (T_PIN @ v)
        expected = -(15.0 * v[3] ** 2 + 20.0 * v[4] ** 2)
        assert power == pytest.approx(expected, rel=1e-12)
        assert power < 0


def test_flight_damping_energy_rate_along_vector_field(leg):
    """dE/dt along f_F (springs in E) is exactly -D_B th12'^2 - D_C th23'^2 < 0."""
    sy = system_with(DB=15.0, DC=20.0)
    rng = np.random.default_rng(6)
    for _ in range(5):
        q, v = random_state(rng, leg, vscale=2.0)
        x = np.concatenate([q, v])
        dE = energy_rate(sy, x, sy.flight_rhs(x))
        expected = -(15.0 * v[3] ** 2 + 20.0 * v[4] ** 2)
        assert dE == pytest.approx(expected, rel=1e-6, abs=1e-5)
        assert dE < 0


# --------------------------------------------------------------------------- energy control

@pytest.mark.parametrize("offset", [+60.0, -60.0])
def test_ground_energy_control_drives_E_toward_E0(leg, system, post_impact, offset):
    """E0 above and below the current E: integrating the stance modes (sgn switches handled
    by the events) moves E toward E0."""
    E = system.energy(post_impact)
    sy = LegHybridSystem(load_leg(params_with(leg.params, E0=E + offset)))
    x = post_impact
    key = stance_key(1 if x[9] >= 0 else -1, 1 if x[10] >= 0 else -1)
    run = run_hybrid(sy, key, x, t_max=0.04, rtol=1e-10, atol=1e-10)
    gaps = [abs(sy.energy(xi) - sy.ground_controller.E0) for arc in run.arcs if is_stance(arc.mode)
            for xi in arc.x]
    assert len(gaps) > 10
    assert gaps[-1] < gaps[0] - 5.0                   # a clear approach, several J
    assert np.all(np.diff(gaps) < 1e-6)              # monotone (up to integration noise)


def test_ground_energy_power_has_sign_of_minus_E_minus_E0(leg, system):
    rng = np.random.default_rng(7)
    for offset in (-200.0, 200.0, -1.0):
        for _ in range(4):
            q, v = random_state(rng, leg, vscale=3.0)
            x = np.concatenate([q, v])
            sy = LegHybridSystem(load_leg(params_with(leg.params,
                                                      E0=system.energy(x) - offset)))
            ctrl = sy.ground_controller
            E = sy.energy(x)
            s12, s23 = (1 if v[3] >= 0 else -1), (1 if v[4] >= 0 else -1)
            tau = ctrl.torques(x, stance_key(s12, s23))
            p_ankle_knee = tau[3] * v[3] + tau[4] * v[4]
            assert np.sign(p_ankle_knee) == -np.sign(E - ctrl.E0)
            assert p_ankle_knee == pytest.approx(
                -ctrl.PE * (E - ctrl.E0) * (abs(v[3]) + abs(v[4])), rel=1e-9)


def test_ground_energy_rate_along_stance_field(leg):
    """With the wheel law off, dE/dt along f_G equals -P_E (E - E0)(|th12'| + |th23'|):
    the pinned contact does no work and the springs are inside E."""
    rng = np.random.default_rng(8)
    for E0 in (500.0, 1500.0):
        sy = system_with(PE=0.2, E0=E0)
        for _ in range(3):
            q, v = random_state(rng, leg, vscale=2.0)
            q[:2] = 0.0
            v[:2] = 0.0
            x = np.concatenate([q, v])
            s12, s23 = (1 if v[3] >= 0 else -1), (1 if v[4] >= 0 else -1)
            dE = energy_rate(sy, x, sy.stance_rhs(x, s12, s23))
            E = sy.energy(x)
            expected = -0.2 * (E - E0) * (abs(v[3]) + abs(v[4]))
            assert dE == pytest.approx(expected, rel=1e-6, abs=1e-4)
            assert np.sign(dE) == -np.sign(E - E0)


def test_ground_energy_law_has_no_effect_at_E0(leg, system):
    q = leg.standing_configuration()
    x = np.concatenate([q, [0, 0, 0.3, 1.0, -1.0, 0]])
    sy = LegHybridSystem(load_leg(params_with(leg.params, E0=system.energy(x))))
    tau = sy.ground_controller.torques(x, stance_key(1, -1))
    assert tau[3] == 0.0 and tau[4] == 0.0


# --------------------------------------------------------------------------- flight hip law
#
# The purpose of (5)-(6) is to move the tiptoe toward x_G + x_Delta. Two measures:
#  * the toe acceleration relative to the CoM of the leg with the ankle and knee held
#    (rigid leg): the hip torque then swings the whole leg about the CoM;
#  * the toe position relative to the CoM a short time (50 ms) later, with the passive
#    springy joints, compared with the same flight without the law.
# NOT the instantaneous toe acceleration of the free chain: at a state with unloaded springs
# the ankle and knee are free hinges and the first few ms whip the toe the other way (the
# shank, pushed back at the knee, turns about a point inside it); the springs take over
# within ~10 ms (test_free_chain_whips_first_then_follows documents this).

T_HOLD = 0.05


def hip_torque_pin(M_D):
    tau = np.zeros(6)
    tau[5] = M_D
    return tau


def rigid_toe_accel(leg, x, tau_pin):
    """The part of x_A'' - x_G'' caused by the joint torques tau_pin with th12, th23 held
    (reduced coordinates xA, zA, th1, thr): linear in tau_pin, independent of v."""
    q = x[:6]
    S = np.eye(6)[:, [0, 1, 2, 5]]
    H = leg.mass_matrix(q)
    qdd = S @ np.linalg.solve(S.T @ H @ S, S.T @ (T_PIN.T @ tau_pin))
    h = 1e-6
    JG = np.array([(leg.com(q + h * e) - leg.com(q - h * e)) / (2 * h) for e in np.eye(6)]).T
    return qdd[0] - (JG @ qdd)[0]


def toe_minus_com_after(sy, x, t=T_HOLD):
    from scipy.integrate import solve_ivp
    sol = solve_ivp(lambda _, y: sy.flight_rhs(y), (0, t), x, method="DOP853", rtol=1e-10,
                    atol=1e-10)
    y = sol.y[:, -1]
    return y[0] - sy.leg.com(y[:6])[0]


CONFIG_PERTURBATIONS = [np.array([0, 0, d1, d12, d23, 0.0])
                        for d1 in (-0.2, 0.0, 0.2) for d12, d23 in ((0, 0), (0.1, -0.15))]


def test_hip_torque_sign_of_the_law(leg):
    """(5)-(6): M_D = P (x_A - (x_G + P_Pi Pi_A - K_v)) + D (x_A' - x_G')."""
    sy = LegHybridSystem(load_leg(params_with(leg.params, P=950.0, D=50.0, P_Pi=0.01, Kv=0.2)))
    MD = sy.flight_controller.hip_torque(xA=0.1, xA_dot=0.5, xG=0.0, xG_dot=0.2, Pi_A=30.0,
                                         thr=0.0)
    assert MD == pytest.approx(
        950.0 * (0.1 - (0.0 + 0.01 * 30.0 - 0.2)) + 50.0 * 0.3)


def test_hip_torque_acts_on_wheel_and_thigh(leg):
    """+M_D on the wheel: thr'' = M_D / J_r exactly (absolute angle, no coupling); the
    reaction -M_D on the thigh turns the rigid leg so that the toe goes back."""
    sy = system_with(P=950.0, Kv=0.1)            # target 0.1 m behind x_G, toe at x_G
    x = flight_state(leg)
    thr_dd = sy.flight_rhs(x)[11]
    assert thr_dd == pytest.approx(950.0 * 0.1 / leg.params.body.wheel.inertia, rel=1e-9)
    assert system_with().flight_rhs(x)[11] == pytest.approx(0.0, abs=1e-9)
    for dq in CONFIG_PERTURBATIONS:
        xx = flight_state(leg, dq=dq)
        assert rigid_toe_accel(leg, xx, hip_torque_pin(100.0)) < 0, dq


def test_hip_law_moves_toe_toward_target(leg):
    """Toe ahead of x_G + x_Delta (at rest, Pi_A = 0): it goes back relative to the CoM,
    and vice versa; both for the rigid leg at once and for the springy leg within 50 ms."""
    on = system_with(P=950.0, DB=15.0, DC=20.0)
    off = system_with(DB=15.0, DC=20.0)
    seen = set()
    for dq in CONFIG_PERTURBATIONS:
        x = flight_state(leg, dq=dq)
        q = x[:6]
        err = q[0] - leg.com(q)[0]          # x_A - (x_G + x_Delta), x_Delta = 0 here
        if abs(err) < 1e-2:
            continue
        seen.add(np.sign(err))
        MD = on.flight_tau(x)[5]
        assert np.sign(MD) == np.sign(err)
        assert np.sign(rigid_toe_accel(leg, x, hip_torque_pin(MD))) == -np.sign(err)
        moved = toe_minus_com_after(on, x) - toe_minus_com_after(off, x)
        assert np.sign(moved) == -np.sign(err), (dq, err, moved)
    assert seen == {1.0, -1.0}, "need toe positions ahead of and behind the target"


def test_free_chain_whips_first_then_follows(leg):
    """Documents why the instantaneous free-chain acceleration is not the criterion: at
    unloaded springs a positive M_D first accelerates the toe forward, yet 50 ms later the
    toe is well behind where it would be without the torque."""
    on, off = system_with(P=950.0, Kv=0.1), system_with()
    x = flight_state(leg)
    assert on.flight_rhs(x)[6] > 0                                # whip
    assert toe_minus_com_after(on, x) - toe_minus_com_after(off, x) < -0.01


def test_hip_damping_term_opposes_relative_toe_velocity(leg):
    """D (x_A' - x_G'): the torque it adds decelerates the toe relative to the CoM."""
    rng = np.random.default_rng(9)
    with_d = system_with(D=50.0)
    without = system_with()
    n = 0
    for _ in range(10):
        q, v = random_state(rng, leg, spread=0.15, vscale=1.0)
        x = np.concatenate([q, v])
        rel = v[0] - leg.com_velocity(q, v)[0]
        if abs(rel) < 1e-2:
            continue
        dMD = with_d.flight_tau(x)[5] - without.flight_tau(x)[5]
        assert dMD == pytest.approx(50.0 * rel, rel=1e-9)
        d_acc = rigid_toe_accel(leg, x, hip_torque_pin(dMD))
        assert np.sign(d_acc) == -np.sign(rel)
        n += 1
    assert n >= 4


def test_larger_Kv_moves_target_back(leg):
    """Kv larger: target further back; the toe ends further back relative to the CoM."""
    x = flight_state(leg)
    sys_kv = [system_with(P=950.0, DB=15.0, DC=20.0, Kv=kv) for kv in (-0.2, 0.0, 0.2)]
    rel = [toe_minus_com_after(sy, x) for sy in sys_kv]
    assert rel[0] > rel[1] > rel[2]
    assert rel[1] == pytest.approx(0.0, abs=1e-9)      # toe at its target, at rest: stays
    rigid = [rigid_toe_accel(leg, x, sy.flight_controller.torques(x))
             for sy in sys_kv]
    assert rigid[0] > 0 > rigid[2]


def test_forward_motion_places_foot_forward(leg):
    """Pi_A > 0 (forward motion of the CoM above A) moves the target forward, so the toe
    is brought forward relative to the CoM (Raibert-like foot placement)."""
    v = np.zeros(6)
    v[0] = 1.0
    on = system_with(P=950.0, DB=15.0, DC=20.0, P_Pi=0.01)
    off = system_with(P=950.0, DB=15.0, DC=20.0)
    for sign in (+1, -1):
        x = flight_state(leg, v=sign * v)
        Pi_A = on.flight_signals(x)[2]
        assert np.sign(Pi_A) == sign
        assert Pi_A == pytest.approx(
            leg.angular_momentum_about_tiptoe(x[:6], x[6:]), rel=1e-12)
        moved = toe_minus_com_after(on, x) - toe_minus_com_after(off, x)
        assert np.sign(moved) == sign


# --------------------------------------------------------------------------- stance wheel law

@pytest.mark.parametrize("thr,thr_dot", [(0.5, 0.0), (-0.5, 0.0), (0.0, 2.0), (0.3, -1.0)])
def test_stance_wheel_law_restores_wheel_toward_zero(leg, thr, thr_dot):
    """thr'' = (-P_r thr - D_r thr') / J_r exactly (wheel at its CoM D, absolute angle)."""
    Pr, Dr = 4.0, 15.0
    sy = system_with(Pr=Pr, Dr=Dr)
    q = leg.standing_configuration()
    q[5] = thr
    v = np.zeros(6)
    v[5] = thr_dot
    v[2] = 0.5                              # some leg motion too
    x = np.concatenate([q, v])
    qdd, _ = sy.stance_accel(x, 1, 1)
    Jr = leg.params.body.wheel.inertia
    assert qdd[5] == pytest.approx((-Pr * thr - Dr * thr_dot) / Jr, rel=1e-9, abs=1e-9)
    if thr_dot == 0:
        assert np.sign(qdd[5]) == -np.sign(thr)
    # and integrated briefly from rest away from 0, the wheel angle shrinks
    if thr_dot == 0:
        from scipy.integrate import solve_ivp
        sol = solve_ivp(lambda t, y: sy.stance_rhs(y, 1, 1), (0, 0.2), x, method="DOP853",
                        rtol=1e-9, atol=1e-9)
        assert abs(sol.y[5, -1]) < abs(thr)


def test_stance_wheel_law_hip_reading(leg):
    """With the 'hip' reading (9) acts on the hip angle relative to its standing value."""
    p = params_with(load_params(), **{k: 0.0 for k in ZERO_GAINS})
    p = params_with(p, Pr=4.0, **{"readings.stance_wheel_angle": "hip"})
    sy = LegHybridSystem(load_leg(p))
    q = leg.standing_configuration()
    x = np.concatenate([q, np.zeros(6)])
    qdd, _ = sy.stance_accel(x, 1, 1)
    assert qdd[5] == pytest.approx(0.0, abs=1e-9)      # hip at its rest angle: no torque
    q2 = q.copy()
    q2[5] = 0.2                                       # wheel turned by 0.2 rel. the thigh
    qdd2, _ = sy.stance_accel(np.concatenate([q2, np.zeros(6)]), 1, 1)
    assert qdd2[5] == pytest.approx(-4.0 * 0.2 / leg.params.body.wheel.inertia, rel=1e-9)
