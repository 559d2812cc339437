"""The one feasibility rule of a robot's gait: the description's ``model.feasible`` table.

A model may let a body pass through the ground where it has no contact (a runner's ankle
without the heel, its swing toe in stance): its gait is *physically feasible* only where
every indicator the description names stays at or above its bound over the gait's steps,
e.g. ``feasible = { min_swing_toe_height = 0.0 }`` (m). A bound met to within
:data:`FEASIBILITY_TOL` counts as met: a contact held on the ground (a flat foot's heel) has
its height zero only to the integrator's tolerance. A description without the table makes
no claim (``feasible`` is None).
"""

from __future__ import annotations

import math
from typing import Mapping

from .description import RobotError, RobotParams

__all__ = ["FEASIBILITY_TOL", "margins", "shifted_margins", "is_feasible",
           "feasibility_record"]

#: a bound met to within this counts as met (in the indicator's unit; m for heights)
FEASIBILITY_TOL = 1e-6


def margins(params: RobotParams, record: Mapping[str, float]) -> dict[str, float]:
    """Each named indicator of ``record`` (a step's or an orbit's) less its bound: negative
    where the gait is infeasible."""
    out = {}
    for name, bound in params.model.feasible:
        if name not in record:
            raise RobotError(f"{params.source}: model.feasible.{name}: the steps have no such "
                             f"indicator; allowed: {', '.join(sorted(record))}")
        out[name] = float(record[name]) - bound
    return out


def shifted_margins(params: RobotParams, record: Mapping[str, float]) -> dict[str, float]:
    """:func:`margins` plus the tolerance: >= 0 where a bound is met to within it (so a
    heel held on the ground, at 0 +- round-off, is no crossing)."""
    return {k: m + FEASIBILITY_TOL for k, m in margins(params, record).items()}


def is_feasible(params: RobotParams, record: Mapping[str, float]) -> bool | None:
    """True where every shifted margin is >= 0 (a NaN is not: nothing shows it); None where
    the description names no rule."""
    if not params.model.feasible:
        return None
    return all(math.isfinite(m) and m >= 0.0
               for m in shifted_margins(params, record).values())


def feasibility_record(params: RobotParams, record: Mapping[str, float]) -> dict:
    """``feasible`` and, per named indicator, its value and bound (the orbit JSON's)."""
    return dict(feasible=is_feasible(params, record),
                feasibility={name: dict(value=float(record[name]), bound=bound)
                             for name, bound in params.model.feasible if name in record})
