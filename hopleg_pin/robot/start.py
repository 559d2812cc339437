"""Where a gait search starts: the user's guess, else the description's stored orbit
(``model.orbits``: the one converged for exactly these parameters, else the case's own),
else the attractor reached by simulating ``model.start_steps`` steps from the description's
start state (Newton polishes the last pre-strike state). A search from an attractor or from
another parameter set's orbit finds whichever gait it falls into: the route says so."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from .description import RobotParams
from .orbit import WalkerOrbitResult, find_gait
from .simulate import simulate_steps
from .orbit import system_for

__all__ = ["GaitStart", "start_gait"]


@dataclass(frozen=True)
class GaitStart:
    converged: bool
    orbit: WalkerOrbitResult | None
    route: str
    message: str = ""
    steps: int = 1                       # of the return map
    kind: str = "simulate"               # 'guess', 'cache', 'case' or 'simulate'

    def record(self) -> dict:
        # a simulated attractor is whichever gait the start falls into; a stored orbit of
        # other parameters may lead Newton to another family
        return dict(route=self.route, route_kind=self.kind, route_from_case=None,
                    route_from_parameters={},
                    route_may_leave_family=self.kind not in ("guess", "cache"))


def start_gait(p: RobotParams, *, guess=None, check_fd: bool = False, analyse: bool = True,
               steps: int = 1, from_scratch: bool = False,
               progress: Callable[[str], None] | None = None) -> GaitStart:
    """The gait whose return map is ``steps`` steps (1: period one; 2: the period-two gait
    after a period doubling), from the guess, else the stored orbit (not with
    ``from_scratch``), else from the simulated attractor."""
    say = progress or (lambda m: None)
    system = system_for(p)
    fails = []
    if guess is not None:
        say("orbit: Newton from the given guess")
        res = find_gait(system, np.asarray(guess, dtype=float), check_fd=check_fd,
                        analyse=analyse, steps=steps)
        if res.converged:
            return GaitStart(True, res, "Newton from the given guess", steps=steps,
                             kind="guess")
        fails.append(f"Newton from the given guess: {res.status.value}")
    if not from_scratch:
        from .cache import cached_guess
        hit = cached_guess(p)
        if hit is not None:
            x, exact, case = hit
            what = (f"the stored orbit of case {case!r} (these parameters)" if exact else
                    f"the stored orbit of case {case!r} (converged for its own parameters, "
                    f"not these)")
            say(f"orbit: Newton from {what}")
            res = find_gait(system, x, check_fd=check_fd, analyse=analyse, steps=steps)
            if res.converged:
                return GaitStart(True, res, f"Newton from {what}", steps=steps,
                                 kind="cache" if exact else "case")
            fails.append(f"Newton from {what}: {res.status.value}")
    n = p.model.start_steps
    say(f"orbit: simulating {n} steps from the description's start state")
    sim = simulate_steps(system, n, progress=lambda k, m: say(f"orbit: step {k}/{m}")
                         if k % 10 == 0 else None)
    if len(sim.steps) < n:
        fails.append(f"the start simulation ended after {len(sim.steps)} of {n} steps "
                     f"({sim.status.value}: {sim.message})")
        return GaitStart(False, None, "simulate", "; ".join(fails))
    res = find_gait(system, sim.pre_strike[-1], check_fd=check_fd, analyse=analyse,
                    steps=steps)
    if not res.converged:
        fails.append(f"Newton from the last simulated strike: {res.status.value} "
                     f"({res.message})")
        return GaitStart(False, None, "simulate", "; ".join(fails))
    return GaitStart(True, res, f"simulated {n} steps from the description's start state, "
                     f"Newton from the last strike: the attractor the start falls into (another "
                     f"start may fall into another gait)", steps=steps)
