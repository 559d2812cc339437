"""Analysis of hybrid runs, independent of Pinocchio and of the leg.

Saltation matrices, monodromy (variational and finite-difference), Poincare projection, Floquet
multipliers with trivial ones identified by matching, damped Newton shooting, the one
continuation walker (pseudo-arclength), the location and classification of bifurcations
along its branches and of where a branch leaves a feasible region. These modules see only
arrays, callables and the run records of :mod:`hopleg_pin.hybrid.engine`, so they are
tested on toy systems with known answers.
"""

from .arclength import (ArclengthPoint, ArclengthResult, ArclengthStatus, BranchSolver,
                        CorrectorStatus, PointKind, grid_values, pseudo_arclength)
from .bifurcation import (Bifurcation, BifurcationType, BranchPoint, PointInfo,
                          locate_bifurcations, spectral_radius)
from .limits import LimitCrossing, locate_limit_crossings
from .floquet import FloquetResult, TrivialMultiplier, floquet, match_multipliers
from .monodromy import fd_monodromy, monodromy_from_run, poincare_jacobian
from .saltation import GrazingError, saltation_matrix
from .section import MAX_EXTRA, MAX_JUMPS, SectionBranch, SectionProblem, jump_beyond, stopped_short
from .shooting import NewtonStep, ShootingResult, ShootingStatus, SimulationFailed, newton_solve

__all__ = [
    "saltation_matrix", "GrazingError",
    "monodromy_from_run", "fd_monodromy", "poincare_jacobian",
    "floquet", "FloquetResult", "TrivialMultiplier", "match_multipliers",
    "newton_solve", "ShootingResult", "ShootingStatus", "NewtonStep", "SimulationFailed",
    "pseudo_arclength", "grid_values", "ArclengthResult", "ArclengthPoint", "ArclengthStatus",
    "BranchSolver", "CorrectorStatus", "PointKind",
    "locate_bifurcations", "Bifurcation", "BifurcationType", "BranchPoint", "PointInfo",
    "spectral_radius", "SectionProblem", "SectionBranch", "stopped_short", "jump_beyond",
    "MAX_JUMPS", "MAX_EXTRA", "LimitCrossing", "locate_limit_crossings",
]
