"""Where an orbit search starts: the one start policy of ``hopleg orbit``, ``sweep``, ``map``,
``tune``, ``view --orbit``, ``plot`` and the Python API.

A user who names a case and changes parameters means that case's family of orbits. Two
stable orbits can coexist at one parameter set (case A's family and another at K_v = 0.77;
two at the female table's A), and Newton from a guess far away converges onto whichever it
meets, so the policy walks from a known orbit of the family instead of jumping. The routes,
tried in this order (the functions below come in the same order):

1. ``guess``: Newton from the user's touchdown state (``--guess``).
2. ``cache``: Newton from the cached orbit converged at exactly these parameters.
3. ``case``: the named case's cached orbit (no case named: the nearest cached case),
   continued along the straight line in parameter space to ``p`` by the arclength walker
   (:func:`.continuation.line_walk`); Newton directly when ``p`` is within
   ``NEWTON_RADIUS`` of the case's parameters (one first step of the walker).
4. ``other cases``: the same walk from the other cached cases, nearest first, and from each
   in two stages (the body first at the case's gains, then the gains).
5. ``case, no line``: where no straight line joins the case to ``p`` (a switch such as
   ``contact.heel`` differs), Newton from the case's cached state.
6. ``simulate`` / ``homotopy``: without any cached orbit (:func:`.homotopy.first_orbit`):
   hops simulated at ``p`` land on an attractor that Newton polishes, else the P_Pi
   homotopy.

Routes 3 and 4 can jump past the end of a smooth branch, and routes 5 and 6 find whatever
orbit is near: the route text says so where the orbit may belong to another family.
``from_scratch`` skips routes 2-5; ``search=False`` stops after route 5 (a quick start with
no simulation or homotopy).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path
from typing import Callable

from ..leg.params import Params
from . import homotopy
from ..leg.cache import exact_entry, shipped_cases
from .continuation import differing_numbers, line_walk, parameter_distance
from .orbit import OrbitResult, find_orbit, unknowns_of

__all__ = ["StartStatus", "StartResult", "start_orbit", "nearest_case", "NEWTON_RADIUS"]

#: relative distance (:func:`.continuation.parameter_distance`) from a cached case within
#: which Newton from its orbit replaces the walk: the line walk's first step is a tenth of
#: the line, so a line this short is a fifth of one step of the walk over a 10 % change
NEWTON_RADIUS = 0.02
#: the other cached cases tried by route 4
OTHER_CASES = 2


class StartStatus(str, Enum):
    CONVERGED = "converged"   # an orbit at the requested parameters
    FAILED = "failed"         # none found; ``last_converged`` may hold one at other parameters


@dataclass(frozen=True)
class StartResult:
    status: StartStatus
    orbit: OrbitResult | None            # at the requested parameters (CONVERGED only)
    route: str                           # how the orbit was found, from which case/params
    message: str = ""
    last_converged: OrbitResult | None = None   # FAILED: last orbit on the path (other params)
    detail: str = ""                     # the failed search's own status text
    kind: str = ""                       # guess, cache, case, other case, no line, simulate...
    from_case: str | None = None         # the cache entry the route started from
    from_parameters: dict = field(default_factory=dict)   # its numbers that differ from p
    other_family_possible: bool = False  # the route may have left the case's family

    @property
    def converged(self) -> bool:
        return self.status is StartStatus.CONVERGED

    def record(self) -> dict:
        """The route as JSON: text, kind, start case and its differing numbers (SI)."""
        return dict(route=self.route, route_kind=self.kind, route_from_case=self.from_case,
                    route_from_parameters=dict(self.from_parameters),
                    route_may_leave_family=self.other_family_possible)


def nearest_case(p: Params) -> str | None:
    """The cached case nearest to ``p`` in parameter space (None: none can be joined)."""
    found = _cases_by_distance(p)
    return found[0][0] if found else None


def start_orbit(p: Params, case: str | None = None, *, from_scratch: bool = False,
                check_fd: bool = False, analyse: bool = True, checkpoint: Path | None = None,
                search: bool = True, guess=None,
                progress: Callable[[str], None] | None = None) -> StartResult:
    """The orbit at ``p`` by the routes of the module doc, in their order."""
    say = progress or (lambda msg: None)
    fail = []

    def done(res: OrbitResult, route: str, kind: str, **kw) -> StartResult:
        if (check_fd and res.fd_multipliers is None) or (analyse and res.floquet is None):
            res = find_orbit(p, res.touchdown_state, check_fd=check_fd, analyse=analyse)
        return StartResult(StartStatus.CONVERGED, res, route, kind=kind, **kw)

    def newton(state) -> OrbitResult:
        return find_orbit(p, state, check_fd=check_fd, analyse=analyse)

    # 1. the user's guess
    if guess is not None:
        say("orbit: Newton from the given guess")
        res = newton(guess)
        if res.converged:
            return done(res, "Newton from the given guess", "guess")
        say(f"orbit: Newton from the given guess: {res.status.value}; trying the start "
            f"policy")
        fail.append(f"Newton from the given guess: {res.status.value}")
    if from_scratch:
        say("orbit: ignoring the cached orbits (--from-scratch)")
    else:
        # 2. the cache entry of exactly these parameters
        hit = exact_entry(p)
        if hit is not None:
            name, state = hit
            say(f"orbit: Newton from the cached orbit {name!r} (these exact parameters)")
            res = newton(state)
            if res.converged:
                return done(res, f"Newton from the cached orbit {name!r}, converged at these "
                                 f"exact parameters", "cache", from_case=name)
            fail.append(f"Newton from the cached orbit {name!r}: {res.status.value}")
        shipped = shipped_cases()          # read once: the cache and the shipped tables
        cases = _cases_by_distance(p, shipped)
        # the named case of the same parameter file first, else that case of the nearest
        # file (a user's copy of a table: the nearest table's case of that name)
        same = [c for c in cases if c[0] == case and c[4] == Path(p.source).stem]
        named = (same or [c for c in cases if c[0] == case])[:1] if case else cases[:1]
        # 3. the named case's family
        for name, start, state, dist, config, entry in named:
            st = _from_case(p, name, config, start, state, dist, newton, say, kind="case")
            if st is not None and st.converged:
                return done(st.orbit, st.route, st.kind, from_case=entry,
                            from_parameters=st.from_parameters,
                            other_family_possible=st.other_family_possible)
            fail.append(st.message if st is not None else f"case {name}: no walk")
        if search:
            # 4. the other cached cases' families
            tried = {(c[0], c[4]) for c in named}
            for name, start, state, dist, config, entry in [
                    c for c in cases if (c[0], c[4]) not in tried][:OTHER_CASES]:
                st = _from_case(p, name, config, start, state, dist, newton, say,
                                kind="other case")
                if st is not None and st.converged:
                    return done(st.orbit, st.route + "; the named case's walk did not "
                                "arrive, so this is another case's family",
                                st.kind, from_case=entry, from_parameters=st.from_parameters,
                                other_family_possible=True)
                fail.append(st.message)
            for name, start, state, dist, config, entry in cases[:OTHER_CASES + 1]:
                st = _in_two_stages(p, name, config, start, state, newton, say)
                if st is not None and st.converged:
                    return done(st.orbit, st.route, st.kind, from_case=entry,
                                from_parameters=st.from_parameters,
                                other_family_possible=True)
                if st is not None:
                    fail.append(st.message)
        # 5. no straight line from the case: Newton from its state, saying so
        if case and not named:
            for entry, name, config, start, state in shipped:
                if name != case:
                    continue
                why = _no_line_reason(start, p)
                say(f"orbit: no straight line joins case {case} ({config}) to these "
                    f"parameters ({why}): Newton from its cached orbit")
                res = newton(state)
                if res.converged:
                    return done(res, f"Newton from case {case}'s cached orbit ({config}; {why}, "
                                     f"so no walk joins them): Newton converges onto the "
                                     f"nearest orbit, which may belong to another family",
                                "case, no line", from_case=case, other_family_possible=True)
                fail.append(f"Newton from case {case}'s cached orbit: {res.status.value}")
                break
    if not search:
        return StartResult(StartStatus.FAILED, None, "cache", "no orbit from the cached "
                           "orbits: " + "; ".join(fail) if fail else "no cached orbit",
                           detail="not in the cache", kind="cache")
    # 6. without any cached orbit: simulate to the attractor, else the homotopy
    ck = checkpoint if checkpoint is not None else homotopy.default_checkpoint(p)
    say("orbit: looking for the first orbit (simulation, then homotopy)")
    h = homotopy.first_orbit(p, progress=say, checkpoint=ck)
    if not (h.converged and h.orbit is not None and h.orbit.converged):
        last = h.orbit if (h.orbit is not None and h.orbit.converged) else None
        return StartResult(StartStatus.FAILED, None, "first_orbit",
                           f"{h.describe()}: {h.message} (the checkpoint {ck} keeps the last "
                           f"converged step)", last, detail=h.describe(), kind="homotopy")
    if h.route == homotopy.SIM_ROUTE.name:
        route = (f"simulated {homotopy.SIM_ROUTE.start_hops} hops at these parameters from "
                 f"the standing start's touchdown, Newton from the last: an attractor at these "
                 f"parameters" + (f", not necessarily case {case}'s family" if case else ""))
    else:
        route = (f"homotopy route {h.route!r} (stages from an easy start to these "
                 f"parameters): may end on another family than a named case's")
    return done(h.orbit, route, "simulate" if h.route == homotopy.SIM_ROUTE.name else
                "homotopy", other_family_possible=True)


# ------------------------------------------------------------------ the routes' parts

def _cases_by_distance(p: Params, shipped: list | None = None) -> list:
    """[(case name, params, touchdown state, distance, config stem, cache entry)] of the
    cached cases of the shipped parameter files that a straight line joins to ``p``,
    nearest first."""
    out = []
    for entry, name, config, start, state in (shipped_cases() if shipped is None else shipped):
        d = parameter_distance(start, p)
        if math.isfinite(d):
            out.append((name, start, state, d, config, entry))
    return sorted(out, key=lambda c: c[3])


def _changes(start: Params, p: Params) -> tuple[dict, str]:
    """(the start's differing numbers, a short text of them: 'control.Kv 0.4 -> 0.7728')."""

    diff = differing_numbers(start, p)
    items = []
    for k, (a, b) in diff.items():
        if _is_degrees(p, k):   # shown as --set takes it: angles in degrees
            k, a, b = f"{k}_deg", math.degrees(a), math.degrees(b)
        items.append(f"{k} {a:.6g} -> {b:.6g}")
    text = ", ".join(items[:4]) + (f" and {len(items) - 4} more" if len(items) > 4 else "")
    return {k: a for k, (a, b) in diff.items()}, text or "no number differs"


def _is_degrees(p: Params, path: str) -> bool:
    obj, f = p, None
    for name in path.split("."):
        f = next(g for g in dataclasses.fields(obj) if g.name == name)
        obj = getattr(obj, name)
    return bool(f is not None and f.metadata.get("deg"))


def _no_line_reason(start: Params, p: Params) -> str:
    from .continuation import _differences
    other = _differences(start, p)[1]
    return f"{', '.join(other)} differ{'s' if len(other) == 1 else ''}"


@dataclass(frozen=True)
class _Try:
    converged: bool
    orbit: OrbitResult | None
    route: str
    kind: str
    message: str
    from_parameters: dict
    other_family_possible: bool = False


def _from_case(p, name, config, start, state, dist, newton, say, *, kind) -> _Try:
    """Route 3 (and 4): Newton from the case's orbit when ``p`` is within ``NEWTON_RADIUS``
    of the case, else the line walk."""
    from_params, text = _changes(start, p)
    if dist <= NEWTON_RADIUS:
        say(f"orbit: Newton from case {name}'s cached orbit ({config}: {text}: within the "
            f"walker's first step)")
        res = newton(state)
        return _Try(res.converged, res, f"Newton from case {name}'s cached orbit ({config}: "
                    f"{text}; relative distance {dist:.3g} <= {NEWTON_RADIUS}, within the walker's "
                    f"first step)", kind, f"Newton from case {name}: {res.status.value}",
                    from_params)
    say(f"orbit: continuing case {name}'s cached orbit to these parameters ({config}: "
        f"{text})")
    walk = line_walk(start, p, unknowns_of(state), name, say=say)
    if not walk.arrived:
        return _Try(False, None, "", kind, f"walk from case {name}: "
                    f"{walk.branch.status.value} ({walk.branch.message})", from_params)
    res = newton(walk.branch.end.u)
    route = (f"continued from case {name}'s cached orbit along the straight line in "
             f"parameter space ({config}: {text}; {walk.points} points)")
    if walk.jumps:
        route += "; jumped past the end of a smooth branch at " + ", ".join(
            f"s = {a:.3g} -> {b:.3g}" for a, b in walk.jumps) + (
            ": the orbit may belong to another family than the case's")
    return _Try(res.converged, res, route, kind, f"walk from case {name}: the polish "
                f"{res.status.value}", from_params, bool(walk.jumps))


def _in_two_stages(p, name, config, start, state, newton, say) -> _Try | None:
    """Route 4's second try: the body (and every parameter but the control gains) first, at
    the case's gains, then the gains: each line is shorter and often stays on its branch."""
    mid = dataclasses.replace(p, control=start.control)
    if mid == p or not differing_numbers(start, mid) or mid == start:
        return None
    from_params, text = _changes(start, p)
    first = line_walk(start, mid, unknowns_of(state), f"{name} (body first)", say=say)
    if not first.arrived:
        return _Try(False, None, "", "other case", f"case {name} body first: "
                    f"{first.branch.status.value}", from_params)
    second = line_walk(mid, p, first.branch.end.u, f"{name} (then the gains)", say=say)
    if not second.arrived:
        return _Try(False, None, "", "other case", f"case {name} then the gains: "
                    f"{second.branch.status.value}", from_params)
    res = newton(second.branch.end.u)
    return _Try(res.converged, res, f"continued from case {name}'s cached orbit in two stages "
                f"(the body first at the case's gains, then the gains; {config}: {text}): the "
                f"straight line's walk did not arrive, so the orbit may belong to another "
                f"family", "other case", f"case {name} in two stages: {res.status.value}",
                from_params, True)
