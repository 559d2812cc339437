"""Orbit sensitivities against finite differences of re-solved orbits (case A), the
positive-work integral against its definition, and the parameter-name check."""

from __future__ import annotations

import numpy as np
import pytest

from hopleg_pin.errors import InputError
from hopleg_pin.config import replace_path
from hopleg_pin.leg.params import load_params
from hopleg_pin.leg.cache import cached_guess
from hopleg_pin.studies.orbit import OrbitProblem, find_orbit, unknowns_of
from hopleg_pin.studies.sensitivity import check_path, orbit_sensitivities, values_at

CHECKED = ("mean_velocity", "period", "cmske", "cmske_ratio", "spectral_radius", "apex_height",
           "min_ankle_height", "friction_needed", "cost_of_transport", "toe_ahead_of_com")


def test_check_path_suggests_the_real_name(params):
    assert check_path(params, "control.P_Pi") == params.control.P_Pi
    with pytest.raises(InputError, match="did you mean 'control.P_Pi'"):
        check_path(params, "control.PPi")
    with pytest.raises(InputError, match="did you mean 'control.Kv'"):
        check_path(params, "control.kv")
    with pytest.raises(InputError, match="unknown parameter"):
        check_path(params, "control.nothing_like_it")
    with pytest.raises(InputError, match="not a numeric"):
        check_path(params, "readings.liftoff")


@pytest.mark.slow
def test_sensitivities_match_resolved_orbits():
    """d(value)/dp from du*/dp = -(DP - I)^-1 R_p and one directional difference, against
    central differences of orbits re-solved by Newton at p +- 1 % (the latter carry an
    O(h^2) truncation of ~1e-4 relative): agreement to 0.5 % of the derivative (plus 1e-4
    of the value per unit of p for derivatives near zero), and du*/dp to 0.5 %."""
    p = load_params().case("A")
    guess, _ = cached_guess(p, "A")
    orbit = find_orbit(p, guess, analyse=False)
    assert orbit.converged
    prob = OrbitProblem(p)
    u = unknowns_of(orbit.touchdown_state)
    values = values_at(prob, u)
    assert values["spectral_radius"] == pytest.approx(0.7470, abs=1e-4)
    paths = ("control.Kv", "control.P_Pi")
    s = orbit_sensitivities(prob, u, paths, values=values)
    for path in paths:
        p0 = check_path(p, path)
        h = 1e-2 * abs(p0)
        side = []
        for sign in (1, -1):
            pp = replace_path(p, path, p0 + sign * h)
            r = find_orbit(pp, orbit.touchdown_state, analyse=False)
            assert r.converged
            uu = unknowns_of(r.touchdown_state)
            side.append((uu, values_at(OrbitProblem(pp), uu)))
        du_fd = (side[0][0] - side[1][0]) / (2 * h)
        assert np.linalg.norm(s.du_dp[path] - du_fd) <= 5e-3 * np.linalg.norm(du_fd)
        for k in CHECKED:
            fd = (side[0][1][k] - side[1][1][k]) / (2 * h)
            tol = 5e-3 * abs(fd) + 1e-4 * abs(values[k]) / abs(p0)
            assert abs(s.derivatives[path][k] - fd) <= tol, (path, k, s.derivatives[path][k],
                                                             fd)
    # the physics the numbers say: K_v speeds the hop up, a higher P_Pi slows it down
    assert s.derivatives["control.Kv"]["mean_velocity"] > 0
    assert s.derivatives["control.P_Pi"]["mean_velocity"] < 0


def test_positive_work_is_the_integral_of_positive_power(system):
    """W+ of a short flight arc against a fine independent Riemann sum of the definition
    (control torques = total minus springs; power per joint clipped at zero)."""
    from hopleg_pin.leg.body.leg import T_PIN
    from hopleg_pin.hybrid.engine import run_hybrid
    from hopleg_pin.leg.hybrid.leg_system import FLIGHT
    from hopleg_pin.studies.costs import control_torques, positive_work

    q = system.leg.standing_configuration()
    x0 = np.concatenate([q, [0.3, 1.5, 0.5, -2.0, 3.0, 1.0]])
    x0[1] = 0.2
    run = run_hybrid(system, FLIGHT, x0, t_max=0.1, rtol=1e-10, atol=1e-10)
    W = positive_work(system, run)
    arc = run.arcs[0]
    t = np.linspace(arc.t_start, arc.t_end, 5001)
    X = arc.sample(t, 12)
    P = []
    for x in X:
        tau = system.flight_tau(x) - system.springs.torques(x)
        assert np.allclose(tau, control_torques(system, x, FLIGHT))
        P.append(np.maximum(tau * (T_PIN @ x[6:]), 0).sum())
    ref = float(np.sum((np.array(P[1:]) + np.array(P[:-1])) / 2 * np.diff(t)))
    assert W > 0
    assert W == pytest.approx(ref, rel=1e-3)
