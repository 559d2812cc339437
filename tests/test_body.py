"""The Pinocchio leg in paper coordinates against an independent Lagrangian model.

``RefLeg`` (tests/conftest.py) is written in numpy from the angle definitions of MODEL_NOTES
only; here every quantity the Leg computes with Pinocchio is compared with it.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from hopleg_pin import load_leg
from hopleg_pin.leg.body.urdf import JOINT_NAMES, urdf_from_body
from conftest import RefLeg, random_state

REPO = Path(__file__).resolve().parents[1]
N_STATES = 8


def states(leg, n=N_STATES, seed=1, **kw):
    rng = np.random.default_rng(seed)
    return [random_state(rng, leg, **kw) for _ in range(n)]


# ------------------------------------------------------------------------- mass matrix

def test_mass_matrix_equals_independent_lagrangian(leg, ref):
    for q, _ in states(leg):
        H = leg.mass_matrix(q)
        Href = ref.H(q)
        np.testing.assert_allclose(H, Href, rtol=0, atol=1e-10 * np.abs(Href).max())
        np.testing.assert_allclose(H, H.T, atol=1e-12)
        assert np.all(np.linalg.eigvalsh(H) > 0)


def test_mass_matrix_structure(leg, ref, params):
    """Total mass in the translation block; the absolute wheel angle has no inertial
    coupling (the paper's reason for no jump of thr' at impact)."""
    q, _ = states(leg, 1)[0]
    H = leg.mass_matrix(q)
    M = params.body.mass
    np.testing.assert_allclose(H[:2, :2], M * np.eye(2), atol=1e-10)
    np.testing.assert_allclose(H[5, :5], 0.0, atol=1e-12)
    assert H[5, 5] == pytest.approx(params.body.wheel.inertia, rel=1e-12)


def test_mass_matrix_other_anthropometry():
    """com_fraction != 0.5 and non-bar radii of gyration (de Leva table) also agree."""
    from hopleg_pin.leg.params import load_params
    p = load_params(Path(load_params().source).with_name("deleva1996_male.toml"))
    leg, ref = load_leg(p), RefLeg(p)
    for q, _ in states(leg, 4, seed=7):
        Href = ref.H(q)
        np.testing.assert_allclose(leg.mass_matrix(q), Href, atol=1e-10 * np.abs(Href).max())
        np.testing.assert_allclose(leg.com(q), ref.com(q), atol=1e-12)


# ------------------------------------------------------------------------- C and gravity

def test_coriolis_equals_christoffel_formula(leg, ref):
    for q, v in states(leg, vscale=3.0):
        C = leg.nonlinear_effects(q, v) - leg.nonlinear_effects(q, np.zeros(6))
        Cref = ref.coriolis(q, v)
        scale = max(1.0, np.abs(Cref).max())
        np.testing.assert_allclose(C, Cref, rtol=0, atol=1e-6 * scale)


def test_coriolis_is_quadratic_and_does_no_work(leg):
    """C(q, 2v) = 4 C(q, v), and v^T (dH/dt/2 v - C) = 0: v.C = 1/2 v^T Hdot v."""
    for q, v in states(leg, 4):
        g = leg.nonlinear_effects(q, np.zeros(6))
        C1 = leg.nonlinear_effects(q, v) - g
        C2 = leg.nonlinear_effects(q, 2 * v) - g
        np.testing.assert_allclose(C2, 4 * C1, atol=1e-9 * max(1, np.abs(C2).max()))
        h = 1e-6
        Hdot = (leg.mass_matrix(q + h * v) - leg.mass_matrix(q - h * v)) / (2 * h)
        assert v @ C1 == pytest.approx(0.5 * v @ Hdot @ v, rel=1e-6, abs=1e-6)


def test_gravity_term_is_gradient_of_potential(leg, ref):
    """H qdd + C + g(q) = Q: the gravity term g(q) = nle(q, 0) = +dU_gravity/dq, i.e. the
    generalized gravity force is -dU/dq, with U from the independent model."""
    for q, _ in states(leg):
        g = leg.nonlinear_effects(q, np.zeros(6))
        dU = np.empty(6)
        h = 1e-6
        for k in range(6):
            e = np.zeros(6)
            e[k] = h
            dU[k] = (ref.gravity_energy(q + e) - ref.gravity_energy(q - e)) / (2 * h)
        np.testing.assert_allclose(g, dU, atol=1e-6 * np.abs(dU).max())
        # the vertical generalized gravity force is the whole weight
        assert g[1] == pytest.approx(ref.M * ref.g, rel=1e-12)
        assert g[0] == pytest.approx(0.0, abs=1e-9)
        assert g[5] == pytest.approx(0.0, abs=1e-9)   # the wheel sits at D, its CoM


def test_spring_torques_are_minus_gradient_of_spring_energy(leg, ref):
    for q, _ in states(leg, 3):
        h = 1e-6
        dU = np.array([(ref.spring_energy(q + h * e) - ref.spring_energy(q - h * e)) / (2 * h)
                       for e in np.eye(6)])
        np.testing.assert_allclose(leg.spring_torques(q), -dU, atol=1e-5)


# ------------------------------------------------------------------------- kinematics

def test_points_and_com_equal_own_forward_kinematics(leg, ref):
    for q, _ in states(leg):
        P, R = leg.points(q), ref.points(q)
        for n in "ABCD":
            np.testing.assert_allclose(P[n], R[n], atol=1e-12, err_msg=n)
        np.testing.assert_allclose(leg.com(q), ref.com(q), atol=1e-12)


def _angle_from_to(u, w):
    """Rotation angle (from +x toward +z positive) taking direction u into w, in [0, 2pi)."""
    return math.atan2(u[0] * w[1] - u[1] * w[0], u @ w) % (2 * math.pi)


def test_angle_definitions_explicitly(leg, params):
    """The conventions by construction: the tiptoe A is ahead of the ankle B (foot pointing
    back from A, th1 its angle from the horizontal, heel up for th1 > 0); th12 and th23 are
    the joint angles B and C measured in one rotational sense; thigh length l3."""
    b = params.body
    l1, l3 = b.segment_length(1), b.segment_length(3)
    for th1, th12, th23 in [(0.3, 0.5 * math.pi, math.pi), (0.1, 1.3, 3.9), (-0.2, 2.0, 4.2)]:
        q = np.array([0.2, 0.1, th1, th12, th23, 0.7])
        P = leg.points(q)
        np.testing.assert_allclose(P["B"] - P["A"], l1 * np.array([-math.cos(th1),
                                                                   math.sin(th1)]),
                                   atol=1e-12)
        # at B: from the foot (B->A) to the shank (B->C) is th12
        assert _angle_from_to(P["A"] - P["B"], P["C"] - P["B"]) == \
            pytest.approx(th12 % (2 * math.pi), abs=1e-12)
        # at C: from the shank (C->B) to the thigh (C->D) is th23
        assert _angle_from_to(P["B"] - P["C"], P["D"] - P["C"]) == \
            pytest.approx(th23 % (2 * math.pi), abs=1e-12)
        assert np.linalg.norm(P["D"] - P["C"]) == pytest.approx(l3, rel=1e-12)
    # the standing leg: ankle behind and above the toe, knee ahead of the ankle, hip up
    P = leg.points(leg.standing_configuration())
    assert P["B"][0] < 0 < P["B"][1] < P["C"][1] < P["D"][1]


def test_com_velocity_matches_finite_difference(leg):
    for q, v in states(leg, 3):
        h = 1e-6
        fd = (leg.com(q + h * v) - leg.com(q - h * v)) / (2 * h)
        np.testing.assert_allclose(leg.com_velocity(q, v), fd, atol=1e-7)


def test_contact_jacobian_is_constant_selector(leg):
    for q, _ in states(leg, 4):
        np.testing.assert_allclose(leg.contact_jacobian(q),
                                   [[1, 0, 0, 0, 0, 0], [0, 1, 0, 0, 0, 0]], atol=1e-12)


# ------------------------------------------------------------------------- energy

def test_kinetic_energy_consistent_with_H(leg, ref):
    for q, v in states(leg):
        T = leg.kinetic_energy(q, v)
        assert T == pytest.approx(0.5 * v @ leg.mass_matrix(q) @ v, rel=1e-12)
        assert T == pytest.approx(ref.kinetic_energy(q, v), rel=1e-12)


def test_potential_energy(leg, ref):
    for q, _ in states(leg):
        assert leg.gravity_energy(q) == pytest.approx(ref.gravity_energy(q), abs=1e-9)
        assert leg.spring_energy(q) == pytest.approx(ref.spring_energy(q), abs=1e-9)
        assert leg.potential_energy(q) == pytest.approx(
            ref.gravity_energy(q) + ref.spring_energy(q), abs=1e-9)
        assert leg.energy(q, np.zeros(6)) == pytest.approx(leg.potential_energy(q), abs=1e-12)


def test_wheel_spin_is_in_kinetic_energy(leg, params):
    q = leg.standing_configuration()
    v = np.zeros(6)
    v[5] = 2.0
    assert leg.kinetic_energy(q, v) == pytest.approx(0.5 * params.body.wheel.inertia * 4.0,
                                                     rel=1e-12)


def test_standing_configuration(leg, ref, params):
    q = leg.standing_configuration()
    assert q[0] == 0 and q[1] == 0 and q[5] == 0
    assert q[3] == pytest.approx(params.springs.alpha12)
    assert q[4] == pytest.approx(params.springs.alpha23)
    xG, zG = ref.com(q)
    assert xG == pytest.approx(q[0], abs=1e-10)     # G above A (own kinematics)
    assert zG > 0.5
    assert ref.gravity_energy(q) == pytest.approx(490.4, abs=0.1)
    # the springs are unloaded at the rest angles
    assert ref.spring_energy(q) == pytest.approx(0.0, abs=1e-12)


# ------------------------------------------------------------------------- momentum

def test_angular_momentum_about_tiptoe_equals_sum_over_bodies(leg, ref):
    for q, v in states(leg, vscale=2.0):
        Pi = leg.angular_momentum_about_tiptoe(q, v, relative=False, wheel_spin=True)
        Pref = ref.angular_momentum_about(q, v, q[:2])
        assert Pi == pytest.approx(Pref, rel=1e-10, abs=1e-10)


def test_angular_momentum_without_wheel_spin_is_generalized_momentum_of_th1(leg):
    """With th_r absolute, turning th1 alone rotates foot, shank and thigh rigidly about A
    and only translates the wheel, so dT/d(th1') = (H v)[th1] is Pi_A without the wheel's
    spin J_r th_r' (which enters L_y as -J_r th_r')."""
    Jr = leg.params.body.wheel.inertia
    for q, v in states(leg, 6, seed=7, vscale=2.0):
        p_th1 = float((leg.mass_matrix(q) @ v)[2])
        Pi = leg.angular_momentum_about_tiptoe(q, v, relative=False, wheel_spin=False)
        assert Pi == pytest.approx(p_th1, rel=1e-10, abs=1e-10)
        full = leg.angular_momentum_about_tiptoe(q, v, relative=False, wheel_spin=True)
        assert full == pytest.approx(Pi - Jr * v[5], rel=1e-10, abs=1e-10)


def test_angular_momentum_relative_velocities(leg, ref):
    """Relative reading: velocities seen from the moving tiptoe, i.e. v with xA', zA'
    removed from every point: the same sum with the translation rates set to zero."""
    for q, v in states(leg, 4, vscale=2.0):
        v_rel = v.copy()
        v_rel[:2] = 0.0
        Pi = leg.angular_momentum_about_tiptoe(q, v, relative=True, wheel_spin=True)
        assert Pi == pytest.approx(ref.angular_momentum_about(q, v_rel, q[:2]), rel=1e-10,
                                   abs=1e-10)


def test_angular_momentum_sign_forward_motion_above_A(leg):
    """Positive when a CoM above A moves forward (MODEL_NOTES): the standing leg (G above A)
    translating forward has Pi_A = m z_G v > 0; tipping forward about the toe too."""
    q = leg.standing_configuration()
    v = np.zeros(6)
    v[0] = 1.0                    # translate everything forward; A, G move at +1 m/s
    Pi = leg.angular_momentum_about_tiptoe(q, v, relative=False, wheel_spin=True)
    zG = leg.com(q)[1]
    assert Pi == pytest.approx(leg.mass * zG * 1.0, rel=1e-10)
    assert Pi > 0
    # the rigid leg rotating about the fixed toe so that G moves forward: all psi decrease
    # together, i.e. th1 increases with th12, th23 fixed, and the wheel turns with it
    w = np.array([0, 0, 1.0, 0, 0, -1.0])
    assert leg.com_velocity(q, w)[0] > 0
    assert leg.angular_momentum_about_tiptoe(q, w, relative=False, wheel_spin=True) > 0
    # a wheel spinning in the +psi sense (from +x toward +z: top moving backward) alone
    w = np.zeros(6)
    w[5] = 1.0
    assert leg.angular_momentum_about_tiptoe(q, w, relative=False, wheel_spin=True) == \
        pytest.approx(-leg.params.body.wheel.inertia, rel=1e-12)


def test_angular_momentum_conserved_in_free_flight_without_torques():
    """With every control off, only gravity acts from outside: the angular momentum about
    the CoM, L_G = Pi_A - [(G - A) x m v_G]_y, stays constant in flight."""
    from scipy.integrate import solve_ivp
    from hopleg_pin.leg.hybrid.leg_system import LegHybridSystem
    from conftest import conservative_params
    leg = load_leg(conservative_params())
    sysm = LegHybridSystem(leg)
    rng = np.random.default_rng(3)
    q, v = random_state(rng, leg, vscale=1.0)
    q[1] = 1.0
    sol = solve_ivp(lambda t, x: sysm.flight_rhs(x), (0, 0.2), np.concatenate([q, v]),
                    method="DOP853", rtol=1e-11, atol=1e-11)

    def LG(x):
        qq, vv = x[:6], x[6:]
        d = leg.com(qq) - qq[:2]
        vg = leg.com_velocity(qq, vv)
        return leg.angular_momentum_about_tiptoe(qq, vv, relative=False, wheel_spin=True) - \
            leg.mass * (d[1] * vg[0] - d[0] * vg[1])

    L0 = LG(sol.y[:, 0])
    for x in sol.y.T[:: max(1, sol.y.shape[1] // 10)]:
        assert LG(x) == pytest.approx(L0, abs=1e-7 * max(1.0, abs(L0)))


# ------------------------------------------------------------------------- URDF

def test_committed_urdf_equals_generated(params):
    path = REPO / "urdf" / "hopleg.urdf"
    if not path.exists():
        pytest.skip("urdf/hopleg.urdf not committed yet")
    assert path.read_text() == urdf_from_body(params.body)


def test_user_urdf_loads_and_gives_same_model(tmp_path, leg, params):
    p = tmp_path / "my_leg.urdf"
    p.write_text(urdf_from_body(params.body))
    user = load_leg(params, urdf=p)
    assert user.urdf_path == str(p)
    for q, v in states(leg, 3):
        np.testing.assert_allclose(user.mass_matrix(q), leg.mass_matrix(q), atol=1e-12)
        np.testing.assert_allclose(user.nonlinear_effects(q, v), leg.nonlinear_effects(q, v),
                                   atol=1e-10)


def test_user_urdf_with_changed_mass_is_used(tmp_path, params, ref):
    """A user URDF is really read: a heavier wheel changes H (not the TOML's body)."""
    text = urdf_from_body(params.body)
    m_old = f'{params.body.wheel_mass:.12g}'
    assert f'<mass value="{m_old}"/>' in text
    text = text.replace(f'<mass value="{m_old}"/>', '<mass value="50"/>')
    p = tmp_path / "heavy.urdf"
    p.write_text(text)
    heavy = load_leg(params, urdf=p)
    q = heavy.standing_configuration()
    assert heavy.mass_matrix(q)[0, 0] == pytest.approx(ref.M - params.body.wheel_mass + 50.0)


def test_urdf_with_wrong_joint_names_is_rejected(tmp_path, params):
    text = urdf_from_body(params.body).replace('joint name="knee"', 'joint name="kneecap"')
    p = tmp_path / "bad.urdf"
    p.write_text(text)
    with pytest.raises(ValueError) as ei:
        load_leg(params, urdf=p)
    msg = str(ei.value)
    assert "kneecap" in msg
    assert "knee'" in msg or "'knee'" in msg        # the allowed chain is listed
    assert all(n in msg for n in JOINT_NAMES)


def test_urdf_without_point_frame_is_rejected(tmp_path, params):
    text = urdf_from_body(params.body)
    text = text.replace('<link name="D"/>', '<link name="Dx"/>').replace(
        '<child link="D"/>', '<child link="Dx"/>')
    p = tmp_path / "noframe.urdf"
    p.write_text(text)
    with pytest.raises(ValueError, match="'D'"):
        load_leg(params, urdf=p)
