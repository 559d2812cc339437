"""Item 7 of issue 8: an orbit far from the cached cases, found by continuation.

The female table of de Leva (1996) at case A's gains: the straight line from the cached A
folds back (s = 0.40) and meets two event changes that end its smooth branch (s = 0.30 and
0.99); at each the walk jumps past by Newton at a fixed s (``jump_beyond``) and walks on.
Before the jumps (and with the noisier variational runs) no line arrived and
``hopleg orbit --config .../deleva1996_female.toml --case A`` found no orbit.
"""

from __future__ import annotations

import numpy as np
import pytest

from hopleg_pin import load_params
from hopleg_pin.studies.continuation import continue_from_nearest
from hopleg_pin.studies.orbit import OrbitProblem, unknowns_of

FEMALE = "hopleg_pin/data/deleva1996_female.toml"


@pytest.mark.slow
def test_female_table_case_a_is_reached_from_the_cache():
    target = load_params(FEMALE).case("A")
    said = []
    out = continue_from_nearest(target, progress=said.append)
    assert out is not None and out.reached, said[-3:]
    orbit = out.orbit
    assert orbit.params == target
    # an orbit of the target's parameters: one plain period (no variational equations, a
    # fresh problem) returns to its touchdown state
    prob = OrbitProblem(target)
    u = unknowns_of(orbit.touchdown_state)
    assert np.linalg.norm(prob.plain_residual(u)) < 1e-8
    assert orbit.floquet is not None and orbit.hop.mean_velocity > 0.5   # hops forward
