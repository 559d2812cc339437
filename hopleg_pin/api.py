"""The Python API: simulate, find an orbit, sweep a parameter, as the commands do.

Every function takes the parameter set the same way:

- ``config``: a :class:`~hopleg_pin.leg.params.Params`, a TOML path, or None (the paper's set;
  :func:`simulate` also takes a :class:`~hopleg_pin.leg.body.Leg`, e.g. one with a user URDF);
- ``case``: a named case of the config (``"A"``, ``"B"``, ``"C"``), applied first;
- ``set``: overrides ``{dotted path: value}`` applied after the case, in the units of the
  TOML files, exactly as ``--set PATH=VALUE`` on the command line: ``{"control.Kv": 0.3,
  "springs.alpha12_deg": 85}`` (angles as ``*_deg`` in degrees).

Each returns the frozen result record of its layer (:class:`~hopleg_pin.leg.hybrid.simulate.
SimulationResult`, :class:`~hopleg_pin.studies.orbit.OrbitResult`,
:class:`~hopleg_pin.studies.sweep.SweepResult`) with a status; none of them prints.
``progress`` callbacks receive the messages the commands print on stderr.

The start of :func:`simulate`: by default the touchdown state of the periodic orbit at the
requested parameters (Newton from the shipped cached orbit of the case, or of the nearest
case, as ``hopleg orbit`` starts), so the run shows the hopping motion from its first hop;
``start="rest"`` gives the standing start of
:func:`~hopleg_pin.leg.hybrid.simulate.default_touchdown_state` (a transient: the first
flight of case A reaches an apex of 2 m) and ``x0=`` any pre-impact touchdown state.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Literal, Mapping

import numpy as np

from .errors import InputError
from .config import get_path, replace_path, replace_paths
from .leg.params import Params, load_params

__all__ = ["simulate", "orbit", "sweep", "resolve_params", "StartState", "start_state",
           "implausible", "ImplausibleRunWarning", "START_CHOICES"]

START_CHOICES = ("orbit", "rest")


class ImplausibleRunWarning(RuntimeWarning):
    """A run that completed but left the physically sensible range (see
    :func:`implausible`): its numbers are those of the model, not of a hopping person."""


def resolve_params(config: Params | str | Path | None = None, case: str | None = None,
                   set: Mapping[str, Any] | None = None) -> Params:
    """The parameter set of ``config``, then ``case``, then the overrides ``set``."""
    from_leg = getattr(config, "params", None)
    if isinstance(from_leg, Params):
        p = from_leg
    elif isinstance(config, Params):
        p = config
    else:
        p = load_params(config)
    if case is not None:
        p = p.case(case)
    return replace_paths(p, set)


@dataclass(frozen=True)
class StartState:
    """A pre-impact touchdown state and where it came from."""

    state: np.ndarray
    source: str          # 'orbit', 'rest' or 'x0'
    note: str            # one line for a person: which start, and why


def start_state(p: Params, case: str | None = None, *,
                start: Literal["orbit", "rest"] = "orbit",
                progress: Callable[[str], None] | None = None) -> StartState:
    """The default start of a simulation at ``p``: the orbit's touchdown state from the
    cache (one Newton solve; no homotopy), else, saying so, the standing start."""
    from .leg.body.leg import Leg
    from .leg.hybrid.simulate import default_touchdown_state

    if start not in START_CHOICES:
        raise InputError(f"start: got {start!r}; allowed: one of "
                         f"{', '.join(repr(c) for c in START_CHOICES)}")
    why = ""
    if start == "orbit":
        from .studies.start import start_orbit
        st = start_orbit(p, case, analyse=False, search=False, progress=progress)
        if st.converged:
            return StartState(np.array(st.orbit.touchdown_state, dtype=float), "orbit",
                              f"from the periodic orbit's touchdown state ({st.route})")
        why = f"no periodic orbit from the cached guesses ({st.detail}); "
    return StartState(default_touchdown_state(Leg(p)), "rest",
                      f"{why}from rest (the standing start, falling with E = E0: the first "
                      f"hops are a transient)")


def simulate(config=None, *, case: str | None = None, set: Mapping[str, Any] | None = None,
             hops: int = 10, x0: np.ndarray | None = None,
             start: Literal["orbit", "rest"] = "orbit", sample_dt: float = 1e-3,
             t_max: float | None = None,
             progress: Callable[[int, int], None] | None = None):
    """Simulate ``hops`` hops; a :class:`~hopleg_pin.leg.hybrid.simulate.SimulationResult`.

    Starts from ``x0`` (a pre-impact touchdown state, zA = 0) if given, else by ``start``:
    ``"orbit"`` (default) the orbit's touchdown state (when the cache leads to no orbit:
    the standing start, with a ``UserWarning`` saying so), ``"rest"`` the standing start. ``progress(done, hops)`` is called at
    every touchdown. A completed run that leaves the sensible range (:func:`implausible`)
    warns with :class:`ImplausibleRunWarning`, one warning per kind.
    """
    from .leg.body.leg import Leg
    from .leg.hybrid.simulate import simulate as run

    p = resolve_params(config, case, set)
    leg = config if isinstance(config, Leg) and p is config.params else None
    if leg is None:
        urdf = config.urdf_path if isinstance(config, Leg) else None
        leg = Leg(p, urdf)
    if x0 is None:
        st = start_state(p, case, start=start)
        if start == "orbit" and st.source != "orbit":
            warnings.warn(f"simulate: {st.note}", UserWarning, stacklevel=2)
        x0 = st.state
    res = run(leg, hops=hops, x0=x0, sample_dt=sample_dt, t_max=t_max, progress=progress)
    for msg in implausible(res):
        warnings.warn(msg, ImplausibleRunWarning, stacklevel=2)
    return res


def orbit(config=None, *, case: str | None = None, set: Mapping[str, Any] | None = None,
          from_scratch: bool = False, check_fd: bool = False,
          checkpoint: str | Path | None = None,
          progress: Callable[[str], None] | None = None):
    """The relative periodic orbit with its Floquet multipliers and indicators, found as
    ``hopleg orbit`` finds it (cached guess, else simulation and homotopy); an
    :class:`~hopleg_pin.studies.orbit.OrbitResult`. When no orbit is found, ``converged``
    is False, ``status`` says how the search ended and ``message`` why."""
    from .studies.orbit import OrbitResult
    from .studies.start import start_orbit

    p = resolve_params(config, case, set)
    st = start_orbit(p, case, from_scratch=from_scratch, check_fd=check_fd,
                     checkpoint=Path(checkpoint) if checkpoint is not None else None,
                     progress=progress)
    if st.converged:
        return st.orbit
    return OrbitResult(status=st.detail or st.status.value, converged=False,
                       residual_norm=math.nan, iterations=0,
                       touchdown_state=np.full(12, math.nan), message=st.message, params=p)


def sweep(path: str, lo: float, hi: float, step: float, *, config=None,
          case: str | None = None, set: Mapping[str, Any] | None = None,
          out: str | Path | None = None,
          progress: Callable[[str], None] | None = None):
    """Continue the orbit of the parameter set over ``path`` in [lo, hi] on the grid
    ``value0 + k step`` (values in TOML units: ``springs.alpha12_deg`` in degrees; a value0
    outside the range: its branch is walked to the nearer end first), with
    stability and indicators at every point; a :class:`~hopleg_pin.studies.sweep.
    SweepResult`. With ``out`` a directory, the points are stored there as they are found
    and a second call with the same arguments resumes (as ``hopleg sweep --out``)."""
    from .studies.start import start_orbit
    from .studies.sweep import PointStore, SweepResult
    from .studies.sweep import sweep as run

    p = resolve_params(config, case, set)
    v0 = get_path(p, path)
    for name, v in (("lo", lo), ("hi", hi), ("step", step)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise InputError(f"{name}: got {v!r}; allowed: a finite number")
    replace_path(p, path, lo)   # the range itself must be valid for the field
    replace_path(p, path, hi)
    if out is not None:
        Path(out).mkdir(parents=True, exist_ok=True)
    st = start_orbit(p, case, analyse=False, progress=progress)
    if not st.converged:
        return SweepResult(path, v0, (), {}, status=f"start failed: {st.message}")
    # a start outside [lo, hi]: its branch walked to the nearer end first, as hopleg sweep
    from .studies.walk_in import walk_into_range
    p, guess, _ = walk_into_range(p, path, lo, hi, step, st.orbit.touchdown_state,
                                  who="the case's" if case else "the parameter set's",
                                  command="sweep", out=out, progress=progress)
    store = None if out is None else PointStore(Path(out), p, path, lo, hi, step)
    res = run(p, path, lo, hi, step, guess, store=store, progress=progress)
    if store is not None:
        store.write_result(res, p)
    return res


# ------------------------------------------------------------------------- plausibility
def _leg_length(p: Params) -> float:
    return sum(p.body.segment_length(i) for i in (1, 2, 3))


#: (quantity, unit, its value in a hop, its sensible bound for a parameter set, the bound)
_CHECKS = (
    ("energy before impact E", "J", lambda h: h.energy_before_impact,
     lambda p: 2.0 * p.control.E0, "up to 2 E0"),
    ("CMSKE T_c", "J", lambda h: h.cmske,
     lambda p: 0.5 * p.control.E0, "up to E0 / 2"),
    ("T_c / T", "%", lambda h: 100.0 * h.cmske_ratio,
     lambda p: 50.0, "up to"),
    ("apex height z_A,max", "m", lambda h: h.apex_height,
     lambda p: 3.0 * _leg_length(p), "up to 3 leg lengths"),
    # a wheel (the trunk's reaction wheel) that turns more than once in a hop is a
    # transient's, e.g. the first hops from rest, not a periodic gait's
    ("wheel angle range theta_r", "deg",
     lambda h: math.degrees(h.theta_r_max - h.theta_r_min), lambda p: 360.0, "up to one turn"),
)


def implausible(res) -> tuple[str, ...]:
    """One line per kind of quantity for which a run's hops leave the physically sensible
    range (energy far above E0, an impact that takes more than half of E0 or of the kinetic
    energy, an apex above three leg lengths, a wheel turning more than once in a hop),
    naming the first hop where it happens, the value and the range. Empty for a plausible
    run."""
    out = []
    p = res.params
    for name, unit, value, bound, wording in _CHECKS:
        lim = bound(p)
        for h in res.hops:
            v = value(h)
            if math.isfinite(v) and v > lim:
                rng = f"{wording} = {lim:.4g} {unit}" if wording != "up to" else \
                    f"up to {lim:.4g} {unit}"
                out.append(f"{name} = {v:.4g} {unit} at hop {h.index}, outside the sensible "
                           f"range ({rng}); the run's numbers are the model's, not a "
                           f"hopping person's")
                break
    return tuple(out)
