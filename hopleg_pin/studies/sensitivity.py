"""Orbit sensitivities: how the periodic orbit and its indicators move with a parameter.

The orbit is a zero of the section residual R(u, p) = P(u, p) - u (:class:`.orbit.OrbitProblem`).
Along the family u*(p),

    du*/dp = -(R_u)^-1 R_p,    R_u = DP - I,

with DP the section-map Jacobian from the monodromy the orbit solve has already computed and
R_p a central difference of the plain residual in p at fixed u (two plain periods).

Every orbit value f(u, p) (the indicators of :func:`.orbit.orbit_indicators`, the spectral
radius of DP, the actuator work and cost of transport of :mod:`.costs`) then has

    df/dp = f_u du*/dp + f_p,

which is the derivative of f along the direction (du*/dp, 1) in (u, p): one central
difference ``[f(u + h du*/dp, p + h) - f(u - h du*/dp, p - h)] / 2h``, two variational
periods (that give the spectral radius with the indicators), whatever the number of values.
The points u +- h du*/dp are on the family to O(h^2), and the O(h^2) offset is the same on
both sides, so the difference is second-order accurate: it equals the finite difference of
re-solved (warm-started) orbits without solving them.

The step is h = ``rel_step`` |p| (``rel_step`` if p = 0). Indicators taken as extrema over
the trajectory samples (apex, min z_B, peak force) carry a sampling error of ~1e-6 of their
unit; ``pull_duration`` is a count of 1 ms samples and has no derivative (left out).
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from ..analysis import SimulationFailed
from ..errors import InputError
from ..leg.hybrid.simulate import hops_of_run
from ..config import replace_path
from ..leg.params import Params
from .continuation import get_path
from .costs import cost_of_transport, positive_work
from .orbit import OrbitProblem, orbit_indicators, state_of

__all__ = ["values_at", "Sensitivities", "orbit_sensitivities", "check_path", "VALUE_NAMES",
           "NOT_DIFFERENTIABLE"]

#: values without a derivative (quantised by the trajectory sampling)
NOT_DIFFERENTIABLE = ("pull_duration",)

#: the names of an orbit's values, in a fixed order
VALUE_NAMES = ("period", "flight_time", "stance_time", "flight_fraction", "mean_velocity",
               "apex_height", "apex_com_height", "cmske", "cmske_ratio", "theta_r_range_deg",
               "theta_r_min", "theta_r_max", "min_ankle_height", "toe_ahead_of_com",
               "peak_vertical_force", "friction_needed", "impulse_ratio",
               "stance_force_ratio_max", "pull_duration", "min_vertical_force",
               "energy_before_impact", "effective_mass", "spectral_radius", "positive_work",
               "cost_of_transport")


def _norm(name: str) -> str:
    return name.replace("_", "").lower()


def check_path(params: Params, path: str, option: str = "--vary") -> float:
    """The value at a numeric parameter path, or an InputError that suggests the right name
    (``control.PPi`` -> ``control.P_Pi``)."""
    try:
        value = get_path(params, path)
        replace_path(params, path, value)
        return value
    except (AttributeError, TypeError, ValueError) as e:
        if "unknown" not in str(e) and not isinstance(e, AttributeError):
            raise InputError(f"{option} {path}: not a numeric parameter ({e})") from None
    parts = path.split(".")
    obj, good = params, []
    for part in parts:
        names = [f.name for f in dataclasses.fields(obj)] if dataclasses.is_dataclass(obj) \
            else []
        match = [n for n in names if n == part] or [n for n in names if _norm(n) == _norm(part)]
        if not match:
            match = difflib.get_close_matches(part, names, n=1)
        if not match:
            raise InputError(f"{option} {path}: unknown parameter; allowed: a dotted path "
                             f"such as control.Kv ({'.'.join(good) or 'top level'} has: "
                             f"{', '.join(names)})")
        good.append(match[0])
        obj = getattr(obj, match[0])
    raise InputError(f"{option} {path}: unknown parameter; did you mean {'.'.join(good)!r}?")


def values_at(prob: OrbitProblem, u: np.ndarray, variational: bool = True) -> dict:
    """The values of one period from the pre-impact unknowns u (periodic or not): the hop's
    indicators, the spectral radius of the section-map Jacobian (variational only), W+ and
    the cost of transport. Raises SimulationFailed when the period does not complete."""
    x0 = state_of(u)
    if variational:
        _, DP, run = prob.cached_monodromy(np.asarray(u, dtype=float))
    else:
        run = prob.period(x0)
        if not prob._ok(run):
            raise SimulationFailed(f"{run.status.value}: {run.message}")
        DP = None
    hops, _ = hops_of_run(prob.system, run, x0)
    if not hops:
        raise SimulationFailed("the period has no lift-off")
    ind = orbit_indicators(hops[0])
    # the values of VALUE_NAMES only, so that an evaluation read back from a store equals
    # a fresh one (the heel's event lists and the slip flag have no derivative anyway)
    out = {k: float(ind[k]) for k in VALUE_NAMES if k in ind}
    if DP is not None:
        out["spectral_radius"] = float(np.max(np.abs(np.linalg.eigvals(DP))))
    W = positive_work(prob.system, run)
    b = prob.params.body
    out["positive_work"] = W
    out["cost_of_transport"] = cost_of_transport(W, b.mass, b.gravity, out["mean_velocity"],
                                                 out["period"])
    return out


@dataclass(frozen=True)
class Sensitivities:
    """Derivatives of the orbit and its values with respect to parameters (SI units of the
    parameter paths, as ``--set`` takes them)."""

    paths: tuple[str, ...]
    steps: Mapping[str, float]                  # the finite-difference step h per path
    du_dp: Mapping[str, np.ndarray]             # d(unknowns)/dp, 10 numbers per path
    values: Mapping[str, float]                 # the values at the orbit
    derivatives: Mapping[str, Mapping[str, float]]   # path -> value name -> d value / d p

    def gradient(self, name: str) -> np.ndarray:
        """d value / d (p_1 ... p_n) in the order of ``paths``."""
        return np.array([self.derivatives[p][name] for p in self.paths])


def orbit_sensitivities(prob: OrbitProblem, u: np.ndarray, paths, *, rel_step: float = 5e-3,
                        values: Mapping[str, float] | None = None,
                        central: bool = True) -> Sensitivities:
    """Sensitivities of the orbit u (converged for ``prob.params``) to each path.

    ``central=False`` takes forward differences from the orbit itself (its residual is zero
    and its values are ``values``): half the periods (one plain and one variational per
    path) for an O(h) error, ~``rel_step`` relative; the tuner's gradients use it."""
    u = np.asarray(u, dtype=float)
    params = prob.params
    if values is None:
        values = values_at(prob, u)
    _, DP, _ = prob.cached_monodromy(u)
    Ru = DP - np.eye(u.size)
    steps, dus, ders = {}, {}, {}
    for path in paths:
        p0 = check_path(params, path, "--sensitivity")
        h = rel_step * abs(p0) if p0 != 0 else rel_step
        plus = OrbitProblem(replace_path(params, path, p0 + h))
        if central:
            minus = OrbitProblem(replace_path(params, path, p0 - h))
            Rp = (plus.plain_residual(u) - minus.plain_residual(u)) / (2 * h)
        else:
            Rp = (plus.plain_residual(u) - prob.residual(u)) / h
        du = -np.linalg.solve(Ru, Rp)
        vp = values_at(plus, u + h * du)
        vm = values_at(minus, u - h * du) if central else values
        span = 2 * h if central else h
        d = {}
        for k in values:
            if k in NOT_DIFFERENTIABLE or k not in vp or k not in vm:
                continue
            a, b = vp[k], vm[k]
            d[k] = (a - b) / span if math.isfinite(a) and math.isfinite(b) else math.nan
        steps[path], dus[path], ders[path] = h, du, d
    return Sensitivities(tuple(paths), steps, dus, dict(values), ders)
