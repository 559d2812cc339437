"""Analysis of hybrid runs, independent of Pinocchio and of the leg.

Saltation matrices, monodromy (variational and finite-difference), Poincare projection, Floquet
multipliers with trivial ones identified by matching, damped Newton shooting and
natural-parameter and pseudo-arclength continuation. These modules see only arrays, callables and the run records
of :mod:`hopleg_pin.hybrid.engine`, so they are tested on toy hybrid systems with known answers.
"""

from .arclength import ArclengthPoint, ArclengthResult, pseudo_arclength
from .floquet import FloquetResult, TrivialMultiplier, floquet, match_multipliers
from .monodromy import fd_monodromy, monodromy_from_run, poincare_jacobian
from .saltation import GrazingError, saltation_matrix
from .shooting import (ContinuationPoint, ContinuationResult, ContinuationStatus, NewtonStep,
                       ShootingResult, ShootingStatus, SimulationFailed, continuation,
                       newton_solve)

__all__ = [
    "saltation_matrix", "GrazingError",
    "monodromy_from_run", "fd_monodromy", "poincare_jacobian",
    "floquet", "FloquetResult", "TrivialMultiplier", "match_multipliers",
    "newton_solve", "ShootingResult", "ShootingStatus", "NewtonStep", "SimulationFailed",
    "continuation", "ContinuationResult", "ContinuationPoint", "ContinuationStatus",
    "pseudo_arclength", "ArclengthResult", "ArclengthPoint",
]
