"""Costs and constraints on a periodic orbit, for ``hopleg tune``.

An orbit is described by its *values*: the indicators of :func:`~.orbit.orbit_indicators`
(SI units), its ``spectral_radius`` and the actuator work of :func:`positive_work`. A cost is
a weighted sum of terms, each a function of the values, and is **minimised**:

============== ============================================ ======== ========================
term           formula                                      unit     default weight (sense)
============== ============================================ ======== ========================
speed          v = mean_velocity (x_A advance / period)     m/s      -1 (maximised)
cmske          T_c, (18) at touchdown                       J        +1
cmske_ratio    T_c / T at touchdown                         1        +1
spectral_radius max |mu| of the nontrivial multipliers      1        +1
cost_of_transport W+ / (m g |v| t_per)                      1        +1
apex_height@Z  (z_A,max - Z)^2, tracking the apex target Z  m^2      +1
friction_needed mu needed at touchdown (15)                 1        +1
stable_kv_width measure of {K_v: radius < 1, v > 0}, a sweep  m        -1 (maximised)
any value      the value itself (e.g. period)               its unit +1
============== ============================================ ======== ========================

``W+`` is the positive actuator work per period: the integral over one period of
``sum_j max(0, tau_j w_j)`` over the actuated joints (ankle, knee, hip; Pinocchio joint
velocities w_j), tau the *control* torques of (3)-(9) only (the springs store energy, they are
no actuator). ``speed=-1,cmske_ratio=10`` is the weighted sum ``-v + 10 T_c/T``.

Constraints are ``g(values) >= 0`` when satisfied:

- ``stable`` / ``stable=M``: spectral radius <= M (default 0.95): g = M - radius;
- ``feasible``: the ankle stays above the ground, min z_B > 0: g = min_ankle_height;
- ``NAME>=V`` / ``NAME<=V``: a bound on any value (``speed>=1.0``, ``friction_needed<=0.6``).

An orbit whose radius is 1 or more is infeasible whatever the constraints say
(:func:`parse_constraints` adds ``stable=1`` when ``stable`` is not given).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Hashable, Mapping

import numpy as np

from ..leg.body.leg import T_PIN
from ..errors import InputError
from ..hybrid.engine import HybridRun
from ..leg.hybrid.leg_system import LegHybridSystem

__all__ = ["Term", "Cost", "Constraint", "CostBound", "parse_cost", "parse_constraints", "control_torques",
           "positive_work", "cost_of_transport", "ALIASES", "TERM_DOCS"]

#: names accepted for a value (left) and the value they mean (right)
ALIASES = {"speed": "mean_velocity", "v": "mean_velocity", "z_B": "min_ankle_height"}

#: the documented terms: (formula, unit, default weight)
TERM_DOCS = {
    "speed": ("mean velocity v", "m/s", -1.0),
    "cmske": ("T_c at touchdown (18)", "J", 1.0),
    "cmske_ratio": ("T_c / T at touchdown", "1", 1.0),
    "spectral_radius": ("largest |mu| of the nontrivial Floquet multipliers", "1", 1.0),
    "cost_of_transport": ("W+ / (m g |v| t_per)", "1", 1.0),
    "apex_height": ("(z_A,max - target)^2 (apex_height@TARGET)", "m^2", 1.0),
    "friction_needed": ("friction coefficient needed at touchdown (15)", "1", 1.0),
    "stable_kv_width": ("measure of the stable K_v with v > 0 (a K_v sweep)", "m", -1.0),
}


def _value(values: Mapping[str, float], name: str) -> float:
    return float(values[ALIASES.get(name, name)])


# --------------------------------------------------------------------------- torques, work
def control_torques(system: LegHybridSystem, x: np.ndarray, mode: Hashable) -> np.ndarray:
    """The control torques of (3)-(9) at x in ``mode``, Pinocchio joint order [N m]: the
    hybrid system's flight or ground controller (``torques(x, mode)``), without the springs.
    The one place where the costs meet the controllers."""
    return np.asarray(system.control_torques(x, mode), dtype=float)


def positive_work(system: LegHybridSystem, run: HybridRun, dt: float = 1e-3) -> float:
    """W+ = int sum_j max(0, tau_j w_j) dt over the run's arcs [J] (trapezoidal rule on a
    grid of step ``dt`` plus the integrator's own steps; tau: :func:`control_torques`, w: the
    Pinocchio joint velocities)."""
    total = 0.0
    for arc in run.arcs:
        if arc.t_end <= arc.t_start:
            continue
        times = np.unique(np.concatenate([np.arange(arc.t_start, arc.t_end, dt), arc.t]))
        # the engine's whole state: a held law energy (13th number) sets the ground torques
        X = arc.sample(times, system.state_dim)
        power = np.empty(len(times))
        for i, x in enumerate(X):
            tau = control_torques(system, x, arc.mode)
            w = T_PIN @ x[6:12]
            power[i] = np.maximum(tau * w, 0.0).sum()
        total += float(np.trapezoid(power, times))
    return total


def cost_of_transport(W_plus: float, mass: float, gravity: float, velocity: float,
                      period: float) -> float:
    """W+ / (m g d), d = |v| t_per the distance travelled in one period (inf in place)."""
    d = abs(velocity) * period
    return W_plus / (mass * gravity * d) if d > 0 else math.inf


# --------------------------------------------------------------------------- costs
@dataclass(frozen=True)
class Term:
    name: str        # a value name (or alias)
    weight: float
    target: float | None = None   # apex tracking: (value - target)^2

    def __call__(self, values: Mapping[str, float]) -> float:
        v = _value(values, self.name)
        return self.weight * ((v - self.target) ** 2 if self.target is not None else v)

    def partial(self, values: Mapping[str, float]) -> float:
        """d term / d value."""
        v = _value(values, self.name)
        return self.weight * (2.0 * (v - self.target) if self.target is not None else 1.0)

    @property
    def label(self) -> str:
        t = f"@{self.target:g}" if self.target is not None else ""
        return f"{self.name}{t}={self.weight:g}"


@dataclass(frozen=True)
class Cost:
    """A weighted sum of terms, minimised."""

    terms: tuple[Term, ...]

    def __call__(self, values: Mapping[str, float]) -> float:
        return float(sum(t(values) for t in self.terms))

    def gradient(self, values: Mapping[str, float], dvalues: Mapping[str, np.ndarray]):
        """d cost / d parameters from the values' derivatives (name -> array per param)."""
        return sum(t.partial(values) * np.asarray(dvalues[ALIASES.get(t.name, t.name)])
                   for t in self.terms)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(ALIASES.get(t.name, t.name) for t in self.terms)

    @property
    def label(self) -> str:
        return ",".join(t.label for t in self.terms)


_TERM = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*(?:@\s*([^=\s]+))?\s*(?:=\s*(\S+))?\s*$")


def parse_cost(text: str, known: tuple[str, ...]) -> Cost:
    """``speed``, ``cmske_ratio``, ``apex_height@0.6``, ``speed=-1,cmske_ratio=10``
    (``known``: the value names an orbit provides)."""
    terms = []
    for item in text.split(","):
        m = _TERM.match(item)
        if not m:
            raise InputError(f"--cost: cannot read {item!r}; allowed: NAME, NAME=WEIGHT, "
                             f"apex_height@TARGET[=WEIGHT], joined by commas")
        name, target, weight = m.groups()
        if ALIASES.get(name, name) not in known:
            raise InputError(f"--cost: unknown term {name!r}; allowed: "
                             f"{', '.join(sorted(set(TERM_DOCS) | set(known)))}")
        if name == "apex_height" and target is None:
            raise InputError("--cost apex_height: needs a target, e.g. apex_height@0.6 (m)")
        try:
            w = float(weight) if weight is not None else TERM_DOCS.get(name, ("", "", 1.0))[2]
            tg = float(target) if target is not None else None
        except ValueError:
            raise InputError(f"--cost: {item!r}: weight and target must be numbers") from None
        terms.append(Term(name, w, tg))
    return Cost(tuple(terms))


# --------------------------------------------------------------------------- constraints
@dataclass(frozen=True)
class Constraint:
    """g(values) = sign (value - bound) >= 0 when satisfied."""

    label: str
    name: str        # value name
    bound: float
    sign: float      # +1: value >= bound, -1: value <= bound

    def __call__(self, values: Mapping[str, float]) -> float:
        return self.sign * (_value(values, self.name) - self.bound)

    def gradient(self, values: Mapping[str, float],
                 dvalues: Mapping[str, np.ndarray]) -> np.ndarray:
        return self.sign * np.asarray(dvalues[ALIASES.get(self.name, self.name)])


@dataclass(frozen=True)
class CostBound:
    """A cost bounded above, cost <= eps (the epsilon constraint of a Pareto scan):
    g = eps - cost."""

    label: str
    cost: Cost
    eps: float

    def __call__(self, values: Mapping[str, float]) -> float:
        return self.eps - self.cost(values)

    def gradient(self, values: Mapping[str, float],
                 dvalues: Mapping[str, np.ndarray]) -> np.ndarray:
        return -np.asarray(self.cost.gradient(values, dvalues))


_BOUND = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*(>=|<=)\s*(\S+)\s*$")


def parse_constraints(items: list[str] | None, known: tuple[str, ...],
                      stable_margin: float = 0.95) -> tuple[Constraint, ...]:
    """``stable``, ``stable=0.9``, ``feasible``, ``NAME>=V``, ``NAME<=V``; an implicit
    ``stable=1`` (radius below 1) when no ``stable`` is given."""
    out = []
    for item in items or []:
        s = item.strip()
        if s == "stable" or s.startswith("stable="):
            try:
                margin = float(s.split("=", 1)[1]) if "=" in s else stable_margin
            except ValueError:
                raise InputError(f"--constraint {item!r}: the margin must be a number, "
                                 f"e.g. stable=0.9") from None
            out.append(Constraint(f"stable<={margin:g}", "spectral_radius", margin, -1.0))
            continue
        if s == "feasible":
            out.append(Constraint("feasible", "min_ankle_height", 0.0, 1.0))
            continue
        m = _BOUND.match(s)
        if not m:
            raise InputError(f"--constraint: cannot read {item!r}; allowed: stable, "
                             f"stable=MARGIN, feasible, NAME>=VALUE, NAME<=VALUE")
        name, op, val = m.groups()
        if ALIASES.get(name, name) not in known:
            raise InputError(f"--constraint {item!r}: unknown value {name!r}; allowed: "
                             f"{', '.join(sorted(set(known) | set(ALIASES)))}")
        try:
            bound = float(val)
        except ValueError:
            raise InputError(f"--constraint {item!r}: {val!r} is not a number") from None
        out.append(Constraint(s.replace(" ", ""), name, bound, 1.0 if op == ">=" else -1.0))
    if "spectral_radius" in known and not any(c.name == "spectral_radius" for c in out):
        out.append(Constraint("stable<=1", "spectral_radius", 1.0, -1.0))
    return tuple(out)
