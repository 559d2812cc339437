"""hopleg: a hopping segmented leg with inelastic foot impact, on Pinocchio.

Layers, imports flowing one way: ``body`` (URDF -> Pinocchio) -> ``hybrid`` (controllers,
phases, events, simulation) -> ``analysis`` (shooting, monodromy, Floquet); ``viz`` and
``cli`` on top.
"""

from .body import Leg, load_leg
from .hybrid.simulate import SimulationResult, simulate
from .params import ParameterError, Params, load_params, replace_path

__all__ = ["Leg", "load_leg", "simulate", "SimulationResult", "Params", "ParameterError",
           "load_params", "replace_path"]
__version__ = "0.1.0"
