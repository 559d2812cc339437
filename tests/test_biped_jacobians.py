"""The running biped's controller Jacobian (hopleg_pin/biped/control.py,
``RunningLaws.torques_jacobian``) against central differences of its torques, signal by
signal and law by law, in flight and in stance (the sgn law's four sign pairs, the rate law),
with the description's options, with the other flight trailing hip and a partial swing
compensation, with the bounce energy regulated, with the virtual pivot point's stance hip
and with the leading leg tucked until the apex; and the whole mode field's Jacobian of the
runner with it.

States: the description's start perturbed by a seeded RNG (0.1 rad or m, 0.5 rad/s or m/s).
Tolerance: the central differences (step 6e-6 relative) agree to ~1e-10 of each row's scale
here; 1e-6 leaves room for another machine, and a dropped term is off by O(1e-3) or more.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hopleg_pin.biped.control import _At
from hopleg_pin.robot.api import robot_params
from hopleg_pin.robot.orbit import system_for
from hopleg_pin.robot.runner import RunnerMode
from hopleg_pin.robot.simulate import start_state
from hopleg_pin.robot.walker import _fd

DATA = Path(__file__).resolve().parents[1] / "hopleg_pin" / "data"
BIPED = DATA / "biped_deleva1996_male.toml"
RTOL = 1e-6
SIGNS = [(sa, sk) for sa in (-1, 1) for sk in (-1, 1)]
VARIANTS = {
    "sgn": {},
    "rate": {"controller.energy_law": "rate"},
    "swing_hip": {"controller.flight_trailing_hip": "swing",
                  "controller.swing_compensation": 0.6},
    "bounce": {"controller.regulated_energy": "bounce", "controller.E0": 760.0},
    "vpp": {"controller.torso_law": "vpp", "controller.vpp_height": 0.25},
    "tuck": {"controller.flight_leading_knee": "apex"},
}


def assert_jacobian_close(A, F, rtol=RTOL):
    """Row by row: |A - F| <= rtol * (the row's largest |F|, at least 1e-3 of the whole's)."""
    A, F = np.atleast_2d(A), np.atleast_2d(F)
    assert A.shape == F.shape
    scale = np.maximum(np.abs(F).max(axis=1), 1e-3 * np.abs(F).max())[:, None]
    err = np.abs(A - F) / scale
    assert err.max() <= rtol, (f"max relative error {err.max():.2e} at "
                               f"{np.unravel_index(err.argmax(), err.shape)}")


@pytest.fixture(scope="module", params=list(VARIANTS))
def biped(request):
    return system_for(robot_params(BIPED, None, VARIANTS[request.param]))


def _states(system, k=3):
    rng = np.random.default_rng(11)
    n = system.nq
    x0 = start_state(system)
    return [x0 + np.concatenate([0.1 * rng.normal(size=n), 0.5 * rng.normal(size=n)])
            for _ in range(k)]


def _modes(system):
    """The flight modes first (a tucked one with flight_leading_knee = "apex"), then stance."""
    c = system.controller
    flight = [RunnerMode("flight", None)] + ([RunnerMode("flight", None, "tucked")]
                                             if c.tuck else [])
    if c.rate_law:
        return flight + [RunnerMode("stance", "toe_l", None)]
    return flight + [RunnerMode("stance", "toe_l", s) for s in SIGNS]


def test_the_signals_gradients_match_central_differences(biped):
    """E (energy law), Pi_T (angular momentum about the leading toe) and the placement's
    toe and CoM positions and rates, each a _Dual whose value is the plain one's."""
    c, n = biped.controller, biped.nq
    toe = c.toe["r"]
    signals = {
        "energy_l": (lambda a: c._energy(a, "l"), lambda q, v: c.energy(q, v, "l")),
        "energy_r": (lambda a: c._energy(a, "r"), lambda q, v: c.energy(q, v, "r")),
        "momentum": (lambda a: c._momentum(a, toe), lambda q, v: c.momentum_about(q, v, toe)),
        "regulated": (lambda a: c._regulated(a, "l"),
                      lambda q, v: c.regulated_energy(q, v, "l")),
    }
    for i, name in enumerate(("toe_x", "toe_x'", "com_x", "com_x'")):
        signals[name] = (lambda a, i=i: c._placement(a, "r")[i],
                         lambda q, v, i=i: c._placement(_At(q, v, False), "r")[i])
    for x in _states(biped, 2):
        q, v = x[:n], x[n:]
        for name, (dual, plain) in signals.items():
            d = dual(_At(q, v, True))
            assert d.val == pytest.approx(plain(q, v), rel=1e-12, abs=1e-12), name
            assert_jacobian_close(d.grad, _fd(lambda y: plain(y[:n], y[n:]), x))


def test_the_torques_jacobian_matches_central_differences(biped):
    c, n = biped.controller, biped.nq
    for x in _states(biped):
        q, v = x[:n], x[n:]
        for mode in _modes(biped):
            J = c.torques_jacobian(q, v, mode)
            assert J.shape == (n, 2 * n)
            assert_jacobian_close(J, _fd(lambda y: c.torques(y[:n], y[n:], mode), x))
            # the same law: the dual numbers' values are the torques
            vals = [getattr(t, "val", t) for t in c._laws(_At(q, v, True), mode)]
            np.testing.assert_allclose(vals, c.torques(q, v, mode), rtol=1e-12, atol=1e-9)


def test_the_runners_mode_jacobians_match_central_differences(biped):
    """The whole right-hand side of each mode (accelerations through ABA and the pinned
    contact, with the controller's Jacobian in the chain rule)."""
    assert hasattr(biped.controller, "torques_jacobian")
    for x in _states(biped, 2):
        for mode in _modes(biped)[:2]:
            f, A = biped.mode_rhs_and_jacobian(x, mode)
            np.testing.assert_array_equal(f, biped.mode_rhs(x, mode))
            assert_jacobian_close(A, biped.mode_jacobian_fd(x, mode))


def test_massive_base_sliders_are_refused(tmp_path):
    """The momentum's gradient rotates every body but the base's sliders: a description that
    gives them mass is one error, not a silently wrong Jacobian."""
    from hopleg_pin.robot.description import RobotError
    text = BIPED.read_text().replace('table = "deleva1996_male.toml"',
                                     f'table = "{DATA / "deleva1996_male.toml"}"')
    path = tmp_path / "biped.toml"
    path.write_text(text + "\n[model.mass]\nslider_x = 1.0\n")
    with pytest.raises(RobotError, match="sliders carry mass"):
        system_for(robot_params(path))
