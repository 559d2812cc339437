"""The variational run's state is as accurate as a plain run's (hybrid/engine.py scales the
state's tolerances by 1/sqrt(n+1) against DOP853's RMS norm over n + n^2 entries).

Before, at case B's orbit the two residuals differed by 8.5e-8 and the variational one jumped
by ~9e-8 between touchdown states 2e-8 apart: Newton stalled above tol 1e-9 or converged on
a jump. Both checks below failed then.
"""

from __future__ import annotations

import numpy as np

from hopleg_pin import load_params
from hopleg_pin.leg.cache import load_cache
from hopleg_pin.studies.orbit import OrbitProblem, unknowns_of


def _problem_b():
    p = load_params().case("B")
    return OrbitProblem(p), unknowns_of(np.array(load_cache()["B"]["touchdown_state"]))


def test_variational_and_plain_residuals_agree_at_b():
    prob, u = _problem_b()
    assert np.linalg.norm(prob.residual(u) - prob.plain_residual(u)) < 1e-9


def test_variational_residual_is_smooth_at_the_1e8_scale():
    prob, u = _problem_b()
    F0, J = prob.residual(u), prob.jacobian(u)
    d = np.random.default_rng(0).standard_normal(u.size)
    d /= np.linalg.norm(d)
    for h in (-5e-8, 2e-8, 5e-8):
        assert np.linalg.norm(prob.residual(u + h * d) - F0 - h * J @ d) < 1e-9, h
