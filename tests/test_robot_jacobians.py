"""The robot layer's analytic Jacobians (hopleg_pin/robot: RigidModel's ABA and KKT
derivatives, the controllers' torques_jacobian, their chain rule in the walker's and the
runner's modes) against central differences of the one law each, at a few states of the
compass gait, the vertical hopper and the paper's leg as a description; and the switch
``walker.JACOBIANS`` that keeps the finite-difference path.

Tolerances: the central differences (step 6e-6 relative) of these laws agree with the
analytic Jacobians to ~1e-9 of each row's scale here; 1e-7 leaves two decades for another
machine's round-off, and a wrong term (a missing rotation of the contact force, a wrong
coordinate map) is off by O(1)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from hopleg_pin.robot import walker as walker_mod
from hopleg_pin.robot.description import RobotError, load_robot
from hopleg_pin.robot.orbit import orbit_problem, system_for
from hopleg_pin.robot.runner import RunnerMode
from hopleg_pin.robot.simulate import simulate_steps
from hopleg_pin.robot.walker import _fd

ROOT = Path(__file__).resolve().parents[1]
COMPASS = ROOT / "hopleg_pin" / "data" / "compass_gait.toml"
HOPPER = ROOT / "examples" / "hopper.toml"
LEG = ROOT / "hopleg_pin" / "data" / "zelei2019_description.toml"
RTOL = 1e-7


def assert_jacobian_close(A, F, rtol=RTOL):
    """Row by row: |A - F| <= rtol * (the row's largest |F|, at least 1e-3 of the
    matrix's), so that a small row is not hidden behind a large one."""
    A, F = np.atleast_2d(A), np.atleast_2d(F)
    assert A.shape == F.shape
    scale = np.maximum(np.abs(F).max(axis=1), 1e-3 * np.abs(F).max())[:, None]
    err = np.abs(A - F) / scale
    assert err.max() <= rtol, f"max relative error {err.max():.2e} at {np.unravel_index(err.argmax(), err.shape)}"


@pytest.fixture(scope="module")
def compass():
    return system_for(load_robot(COMPASS))


@pytest.fixture(scope="module")
def hopper():
    return system_for(load_robot(HOPPER))


@pytest.fixture(scope="module")
def leg():
    return system_for(load_robot(LEG))


def _states(system, kind, k=3):
    """k states of ``system``: random ones about a typical configuration (seeded)."""
    rng = np.random.default_rng(7)
    n = system.nq
    out = []
    for _ in range(k):
        if kind == "leg":
            from hopleg_pin.leg.body.coords import state_to_pin
            leg = system.controller.system.leg
            q = leg.standing_configuration() + 0.1 * rng.normal(size=n)
            q[1] = 0.05
            x = np.concatenate(state_to_pin(np.concatenate([q, rng.normal(size=n)])))
        else:
            x = np.concatenate([0.3 * rng.normal(size=n), rng.normal(size=n)])
            if kind == "hopper":
                x[system.body.index["leg"]] += 1.0
                x[system.body.index["body_z"]] += 1.0
        out.append(x)
    return out


def _modes(system, kind):
    if kind == "hopper":
        return [RunnerMode("flight", None), RunnerMode("stance", "toe", "compress"),
                RunnerMode("stance", "toe", "push")]
    return [RunnerMode("flight", None)] + [RunnerMode("stance", "A", (s12, s23))
                                           for s12 in (-1, 1) for s23 in (-1, 1)]


# ---------------------------------------------------------------------- RigidModel
@pytest.mark.parametrize("kind", ["compass", "hopper", "leg"])
def test_the_models_derivatives_match_central_differences(kind, request):
    b = request.getfixturevalue(kind).body
    n = b.nq
    rng = np.random.default_rng(3)
    for x in _states(request.getfixturevalue(kind), kind, 2):
        q, v, tau = x[:n], x[n:], 10 * rng.normal(size=n)
        y = np.concatenate([q, v, tau])
        r = b.free_acceleration_derivatives(q, v, tau)
        np.testing.assert_array_equal(r[0], b.free_acceleration(q, v, tau))
        assert_jacobian_close(np.hstack(r[1:]), _fd(
            lambda z: b.free_acceleration(z[:n], z[n:2 * n], z[2 * n:]), y))
        r = b.pinned_acceleration_derivatives(q, v, tau)
        a, f = b.pinned_acceleration(q, v, tau)
        np.testing.assert_array_equal(r[0], a)
        np.testing.assert_array_equal(r[1], f)
        assert_jacobian_close(np.hstack(r[2:5]), _fd(
            lambda z: b.pinned_acceleration(z[:n], z[n:2 * n], z[2 * n:])[0], y))
        assert_jacobian_close(np.hstack(r[5:]), _fd(
            lambda z: b.pinned_acceleration(z[:n], z[n:2 * n], z[2 * n:])[1], y))


def test_the_compass_gaits_strike_contact_pinned_too(compass):
    """The derivatives of another contact frame than the stance (the other leg's foot)."""
    b = compass.body
    n = b.nq
    x = _states(compass, "compass", 1)[0]
    tau = np.linspace(-3, 3, n)
    y = np.concatenate([x, tau])
    r = b.pinned_acceleration_derivatives(x[:n], x[n:], tau, b.strike)
    assert_jacobian_close(np.hstack(r[2:5]), _fd(
        lambda z: b.pinned_acceleration(z[:n], z[n:2 * n], z[2 * n:], b.strike)[0], y))


def test_two_frames_pinned_together_their_derivatives_and_impact():
    """A foot flat on the ground: the biped's toe pinned and its ankle held on the ground
    (one KKT system of three rows; a second pinned point would be redundant). The toe's
    acceleration and the ankle's vertical one vanish, the derivatives match central
    differences, and the plastic impact stops the toe and the ankle's vertical motion and
    loses kinetic energy."""
    import pinocchio as pin
    from hopleg_pin.robot.api import robot_params
    from hopleg_pin.robot.orbit import system_for
    from hopleg_pin.robot.simulate import start_state
    s = system_for(robot_params(Path(__file__).resolve().parents[1] / "hopleg_pin" / "data" /
                                "biped_deleva1996_male.toml"))
    b, n = s.body, s.nq
    up = np.array([[0.0, 1.0]])
    feet = (b.model.getFrameId("toe_l"), (b.model.getFrameId("ankle_point_l"), up))
    rng = np.random.default_rng(5)
    x = start_state(s) + np.concatenate([0.05 * rng.normal(size=n), 0.5 * rng.normal(size=n)])
    q, v, tau = x[:n], x[n:], 20 * rng.normal(size=n)
    a, f = b.pinned_acceleration(q, v, tau, feet)
    assert f.shape == (3,)
    pin.forwardKinematics(b.model, b.data, q, v, a)
    pin.updateFramePlacements(b.model, b.data)
    for fr, rows in ((feet[0], [0, 2]), (feet[1][0], [2])):
        acc = pin.getFrameClassicalAcceleration(b.model, b.data, fr, pin.LOCAL_WORLD_ALIGNED)
        assert np.abs(acc.linear[rows]).max() < 1e-9
    one = b.pinned_acceleration(q, v, tau, feet[0])
    assert np.abs(one[0] - a).max() > 1e-3          # the second contact changes the motion
    y = np.concatenate([q, v, tau])
    r = b.pinned_acceleration_derivatives(q, v, tau, feet)
    np.testing.assert_array_equal(r[0], a)
    assert_jacobian_close(np.hstack(r[2:5]), _fd(
        lambda z: b.pinned_acceleration(z[:n], z[n:2 * n], z[2 * n:], feet)[0], y))
    assert_jacobian_close(np.hstack(r[5:]), _fd(
        lambda z: b.pinned_acceleration(z[:n], z[n:2 * n], z[2 * n:], feet)[1], y))
    v_plus, impulse = b.plastic_impact(q, v, feet)
    assert impulse.shape == (3,)
    J = np.vstack([b.point_jacobian(q, feet[0]), up @ b.point_jacobian(q, feet[1][0])])
    assert np.abs(J @ v_plus).max() < 1e-10
    H = b.mass_matrix(q)
    assert 0.5 * v_plus @ H @ v_plus < 0.5 * v @ H @ v
    np.testing.assert_allclose(H @ (v_plus - v), J.T @ impulse, atol=1e-9)


# ---------------------------------------------------------------------- the modes' fields
def test_the_walkers_field_jacobian_matches_central_differences(compass):
    for x in _states(compass, "compass"):
        f, A = compass.rhs_and_jacobian(x)
        np.testing.assert_array_equal(f, compass.rhs(x))
        assert_jacobian_close(A, compass.rhs_jacobian_fd(x))
        np.testing.assert_array_equal(compass.mode("stance").jacobian(x), A)


@pytest.mark.parametrize("kind", ["hopper", "leg"])
def test_the_runners_flight_and_stance_jacobians_match_central_differences(kind, request):
    s = request.getfixturevalue(kind)
    for x in _states(s, kind):
        for key in _modes(s, kind):
            f, A = s.mode(key).rhs_and_jacobian(x)
            np.testing.assert_array_equal(f, s.mode_rhs(x, key))
            assert_jacobian_close(A, s.mode_jacobian_fd(x, key))


@pytest.mark.parametrize("kind", ["hopper", "leg"])
def test_the_liftoff_gradient_matches_central_differences(kind, request, monkeypatch):
    s = request.getfixturevalue(kind)
    for x in _states(s, kind, 2):
        for key in _modes(s, kind)[1:]:
            g = s.normal_force_gradient(x, key)
            grad = [t.guard.grad for t in s.mode(key).transitions
                    if t.guard.name == "liftoff"][0]
            np.testing.assert_array_equal(grad(x), g)
            assert_jacobian_close(g, _fd(lambda y: s.normal_force(y, key), x))


# ---------------------------------------------------------------------- the controllers
@pytest.mark.parametrize("kind", ["hopper", "leg"])
def test_the_controllers_torques_jacobian_matches_central_differences(kind, request):
    s = request.getfixturevalue(kind)
    c, n = s.controller, s.nq
    for x in _states(s, kind):
        for key in _modes(s, kind):
            J = c.torques_jacobian(x[:n], x[n:], key)
            assert J.shape == (n, 2 * n)
            F = _fd(lambda y: np.asarray(c.torques(y[:n], y[n:], key)), x)
            np.testing.assert_allclose(J, F, rtol=0, atol=RTOL * np.abs(F).max())


def test_a_controller_without_torques_jacobian_is_differenced(hopper, monkeypatch):
    """Without the plug-in's torques_jacobian the runner differences the torques alone: the
    same Jacobian to the differences' accuracy."""
    x = _states(hopper, "hopper", 1)[0]
    key = RunnerMode("stance", "toe", "push")
    want = hopper.mode_rhs_and_jacobian(x, key)[1]
    monkeypatch.delattr(type(hopper.controller), "torques_jacobian")
    assert not hasattr(hopper.controller, "torques_jacobian")
    got = hopper.mode_rhs_and_jacobian(x, key)[1]
    assert_jacobian_close(got, want, 1e-8)


def test_a_torques_jacobian_of_the_wrong_shape_is_one_error(hopper, monkeypatch):
    monkeypatch.setattr(type(hopper.controller), "torques_jacobian",
                        lambda self, q, v, mode: np.zeros((2, 2)))
    with pytest.raises(RobotError, match=r"torques_jacobian returned shape \(2, 2\)"):
        hopper.mode_rhs_and_jacobian(_states(hopper, "hopper", 1)[0],
                                     RunnerMode("flight", None))


# ---------------------------------------------------------------------- the switch
def test_the_fd_path_stays_selectable(hopper, compass, monkeypatch):
    x = _states(hopper, "hopper", 1)[0]
    key = RunnerMode("stance", "toe", "compress")
    monkeypatch.setattr(walker_mod, "JACOBIANS", "fd")
    np.testing.assert_array_equal(hopper.mode(key).jacobian(x), hopper.mode_jacobian_fd(x, key))
    xc = _states(compass, "compass", 1)[0]
    np.testing.assert_array_equal(compass.rhs_jacobian(xc), compass.rhs_jacobian_fd(xc))


@pytest.mark.parametrize("path", [HOPPER, COMPASS])
def test_one_periods_monodromy_is_the_fd_paths(path, monkeypatch):
    """A whole variational period (events, saltations) with either path: the same M."""
    s = system_for(load_robot(path))
    x = simulate_steps(s, 2).pre_strike[-1]
    prob = orbit_problem(s)
    u = prob.unknowns_of(x)
    M = prob.monodromy(u)[0]
    monkeypatch.setattr(walker_mod, "JACOBIANS", "fd")
    M_fd = prob.monodromy(u)[0]
    np.testing.assert_allclose(M, M_fd, rtol=0, atol=1e-7 * np.abs(M_fd).max())
