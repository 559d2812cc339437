"""Where an orbit search starts: the one start policy of ``hopleg orbit``, ``sweep``, ``map``
and ``view --orbit``.

Order: Newton from the user's guess (``--guess``) if given, then from the cached touchdown
state converged at exactly these parameters, else from the cached state of the named (or
nearest) case; when that fails or there is no cache entry (or the user asked to ignore it), :func:`~hopleg_pin.studies.homotopy.first_orbit`:
the nearest cached orbit continued along the straight line in parameter space to ``p``
(:func:`~hopleg_pin.studies.continuation.continue_from_nearest`; not with ``from_scratch``),
else simulate to the attractor, else the P_Pi homotopy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum
from pathlib import Path
from typing import Callable

from ..params import Params
from .cache import cached_guess
from .orbit import OrbitResult, find_orbit

__all__ = ["StartStatus", "StartResult", "start_orbit", "nearest_case"]


class StartStatus(str, Enum):
    CONVERGED = "converged"   # an orbit at the requested parameters
    FAILED = "failed"         # none found; ``last_converged`` may hold one at other parameters


@dataclass(frozen=True)
class StartResult:
    status: StartStatus
    orbit: OrbitResult | None            # at the requested parameters (CONVERGED only)
    route: str                           # 'cache', 'cache of a nearby case', 'first_orbit'
    message: str = ""
    last_converged: OrbitResult | None = None   # FAILED: last orbit on the path (other params)
    detail: str = ""                     # the failed search's own status text

    @property
    def converged(self) -> bool:
        return self.status is StartStatus.CONVERGED


def nearest_case(p: Params) -> str | None:
    """The shipped case whose K_v is nearest (a guess for ``--set`` runs)."""
    best, dist = None, math.inf
    for name, over in p.cases.items():
        kv = over.get("control.Kv")
        if kv is not None and abs(kv - p.control.Kv) < dist:
            best, dist = name, abs(kv - p.control.Kv)
    return best


def start_orbit(p: Params, case: str | None = None, *, from_scratch: bool = False,
                check_fd: bool = False, analyse: bool = True, checkpoint: Path | None = None,
                search: bool = True, guess=None,
                progress: Callable[[str], None] | None = None) -> StartResult:
    """The orbit at ``p`` found by the start policy above (``case``: the cache entry to try
    when none matches ``p`` exactly; default the nearest case in K_v). ``search=False``
    stops after the cache (no ``first_orbit``): a quick start, FAILED when the cache
    does not lead to an orbit. ``guess``: a touchdown state (the user's ``--guess``) tried
    by Newton before anything else."""
    say = progress or (lambda msg: None)
    if guess is not None:
        say("orbit: Newton from the given guess")
        res = find_orbit(p, guess, check_fd=check_fd, analyse=analyse)
        if res.converged:
            return StartResult(StartStatus.CONVERGED, res, "guess")
        say(f"orbit: Newton from the given guess: {res.status.value}; trying the start "
            f"policy")
    if from_scratch:
        say("orbit: ignoring the cached guess (--from-scratch)")
    else:
        hit = cached_guess(p, case or nearest_case(p))
        if hit is not None:
            guess, exact = hit
            route = "cache" if exact else "cache of a nearby case"
            say(f"orbit: Newton from the {route}")
            res = find_orbit(p, guess, check_fd=check_fd, analyse=analyse)
            if res.converged:
                return StartResult(StartStatus.CONVERGED, res, route)
            say(f"orbit: Newton from the {route}: {res.status.value}; looking for the first orbit")
        else:
            say("orbit: no cached guess for these parameters")
    if not search:
        return StartResult(StartStatus.FAILED, None, "cache",
                           "no orbit from the cached guesses", detail="not in the cache")
    from .homotopy import default_checkpoint, first_orbit
    ck = checkpoint if checkpoint is not None else default_checkpoint(p)
    say("orbit: looking for the first orbit (simulation, then homotopy)")
    h = first_orbit(p, progress=say, checkpoint=ck, from_nearest=not from_scratch)
    ok = h.converged and h.orbit is not None and h.orbit.converged
    if not ok:
        last = h.orbit if (h.orbit is not None and h.orbit.converged) else None
        return StartResult(StartStatus.FAILED, None, "first_orbit",
                           f"{h.describe()}: {h.message} (the checkpoint {ck} keeps the last "
                           f"converged step)", last, detail=h.describe())
    res = h.orbit
    if (check_fd and res.fd_multipliers is None) or (analyse and res.floquet is None):
        res = find_orbit(p, res.touchdown_state, check_fd=check_fd, analyse=analyse)
    return StartResult(StartStatus.CONVERGED, res, "continued from the nearest cached orbit"
                       if h.route == "nearest" else "first_orbit")

