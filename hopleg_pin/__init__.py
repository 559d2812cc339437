"""hopleg: a hopping segmented leg with inelastic foot impact, on Pinocchio.

Layers, imports flowing one way: the generic core (``analysis``: shooting, monodromy,
Floquet, continuation, no Pinocchio; ``hybrid.engine``, ``ground``, ``config``, ``robot``:
any robot of a TOML ``[model]`` table) -> ``leg`` (the paper's leg, one instance: its
parameters, body, control laws, hybrid system and simulation) -> ``studies`` (the leg's
orbits, sweeps, maps); ``viz``, ``plots``, ``cli`` and ``api`` on top.

The names below are loaded on first use, so that ``import hopleg_pin.analysis`` (or
``hopleg_pin.leg.params``) does not load Pinocchio.
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

#: public name -> module that defines it
_EXPORTS = {
    "Leg": "hopleg_pin.leg.body", "load_leg": "hopleg_pin.leg.body",
    # the Python API (hopleg_pin/api.py): the commands' counterparts
    "simulate": "hopleg_pin.api", "orbit": "hopleg_pin.api", "sweep": "hopleg_pin.api",
    "ImplausibleRunWarning": "hopleg_pin.api",
    "SimulationResult": "hopleg_pin.leg.hybrid.simulate",
    "OrbitResult": "hopleg_pin.studies.orbit", "SweepResult": "hopleg_pin.studies.sweep",
    "Params": "hopleg_pin.leg.params", "load_params": "hopleg_pin.leg.params",
    "ParameterError": "hopleg_pin.config", "replace_path": "hopleg_pin.config",
    "replace_paths": "hopleg_pin.config", "get_path": "hopleg_pin.config",
    "InputError": "hopleg_pin.errors",
    # robots as descriptions (hopleg_pin/robot/api.py): the walkers' counterparts
    "gait": "hopleg_pin.robot.api", "gait_sweep": "hopleg_pin.robot.api",
    "walk": "hopleg_pin.robot.api", "load_robot": "hopleg_pin.robot.description",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    mod = _EXPORTS.get(name)
    if mod is None:
        raise AttributeError(f"module 'hopleg_pin' has no attribute {name!r}")
    value = getattr(importlib.import_module(mod), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
