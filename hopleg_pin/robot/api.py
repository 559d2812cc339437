"""The commands' counterparts for a robot description: the gait, a sweep of it, a walk of
N steps; each returns the frozen record the command prints.

    import hopleg_pin as hl
    g = hl.gait("hopleg_pin/data/compass_gait.toml", set={"ground.slope_deg": -3})
    g.stable, g.spectral_radius, g.step["period"], g.nontrivial
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable, Mapping

from ..config import replace_paths
from .description import RobotParams, load_robot

__all__ = ["robot_params", "gait", "gait_sweep", "walk"]


def robot_params(config: RobotParams | str | Path, case: str | None = None,
                 set: Mapping[str, Any] | None = None) -> RobotParams:
    """The description of ``config`` (a TOML file or RobotParams), ``case``, overrides."""
    p = config if isinstance(config, RobotParams) else load_robot(config)
    if case is not None:
        p = p.case(case)
    return replace_paths(p, set)


def gait(config, *, case: str | None = None, set: Mapping[str, Any] | None = None,
         guess=None, check_fd: bool = False, from_scratch: bool = False,
         progress: Callable[[str], None] | None = None):
    """The periodic gait with its multipliers and step record (a
    :class:`~.orbit.WalkerOrbitResult`; ``converged`` False with ``message`` when the start
    simulation finds none); ``from_scratch``: the stored orbits ignored."""
    import math
    import numpy as np
    from ..analysis import ShootingStatus
    from .orbit import WalkerOrbitResult
    from .start import start_gait
    p = robot_params(config, case, set)
    st = start_gait(p, guess=guess, check_fd=check_fd, from_scratch=from_scratch,
                    progress=progress)
    if st.converged:
        return st.orbit
    # the start simulation fell or Newton failed: no state to report
    return WalkerOrbitResult(ShootingStatus.SIMULATION_FAILED, False, math.nan, 0,
                             np.zeros(0), message=st.message, params=p)


def gait_sweep(config, path: str, lo: float, hi: float, step: float, *,
               case: str | None = None, set: Mapping[str, Any] | None = None,
               progress: Callable[[str], None] | None = None):
    """The gait continued in ``path`` over [lo, hi] on the grid ``value0 + k step`` (a
    :class:`~.sweep.GaitSweep` with located bifurcations)."""
    from ..errors import InputError
    from .start import start_gait
    from .sweep import sweep_gait
    p = robot_params(config, case, set)
    st = start_gait(p, analyse=False, progress=progress)
    if not st.converged:
        raise InputError(f"no gait at the start parameters ({st.message})")
    return sweep_gait(p, path, lo, hi, step, st.orbit.touchdown_state, progress=progress)


def walk(config, steps: int = 10, *, case: str | None = None,
         set: Mapping[str, Any] | None = None, from_gait: bool = True):
    """``steps`` steps simulated (a :class:`~.simulate.RobotSimulation`), from the gait's
    post-strike state (``from_gait``, when there is one) or the description's start."""
    from .simulate import simulate_steps
    from .start import start_gait
    from .orbit import system_for
    p = robot_params(config, case, set)
    system = system_for(p)
    x0 = None
    if from_gait:
        st = start_gait(p, analyse=False)
        if st.converged:
            x0 = system.reset(st.orbit.touchdown_state)
    return simulate_steps(system, steps, x0)
