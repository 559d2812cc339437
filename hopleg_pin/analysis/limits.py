"""Where a branch leaves a feasible region: a margin through zero, located on the branch.

A problem may judge its orbits by margins that the dynamics do not see (a body below the
ground where the model has no contact: a swing toe in stance, an ankle without a heel). Each
margin is a function of a point's :attr:`PointInfo.data`; between two consecutive branch
points where one changes sign, the zero is located by Brent's method on the branch itself,
as a stability change is (:mod:`.bifurcation`): points re-solved on the chord between the
two, to ``tol_p`` in the parameter. A margin is a minimum over the period (of a height,
say): continuous along the branch but with kinks where the minimising instant jumps, which
Brent's bracketing does not mind.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Mapping, Sequence

from .arclength import BranchSolver
from .bifurcation import BranchPoint, _Chord, _root_on_chord

__all__ = ["LimitCrossing", "locate_limit_crossings"]


@dataclass(frozen=True)
class LimitCrossing:
    name: str                        # the margin
    value: float                     # the located parameter (the midpoint if not located)
    bracket: tuple[float, float]     # the two branch points it was found between
    feasible_side: str               # 'below' or 'above' the value: where the margin is >= 0
    located: bool = True
    evaluations: int = 0             # calls of F spent locating it
    detail: str = ""

    def to_dict(self) -> dict:
        d = dict(name=self.name, value=self.value, bracket=list(self.bracket),
                 feasible_side=self.feasible_side, located=self.located,
                 evaluations=self.evaluations)
        if self.detail:
            d["detail"] = self.detail
        return d


def locate_limit_crossings(points: Sequence[BranchPoint], solver: BranchSolver,
                           margins: Callable[[object], Mapping[str, float]], *,
                           tol_p: float = 1e-6) -> tuple[LimitCrossing, ...]:
    """Every zero of a margin between consecutive ``points`` (each with ``data``, from
    which ``margins`` gives name -> margin; >= 0 feasible), located on the branch; a pair
    where a margin is not finite (a point without the value) is skipped."""
    out: list[LimitCrossing] = []
    for a, b in zip(points, points[1:]):
        ma, mb = margins(a.data), margins(b.data)
        for name in ma:
            if not (math.isfinite(ma[name]) and math.isfinite(mb[name])) or \
                    (ma[name] >= 0.0) == (mb[name] >= 0.0):
                continue        # no crossing, or a point without the value (NaN)
            out.append(_crossing(solver, a, b, name, ma[name], mb[name], margins, tol_p))
    return tuple(out)


def _crossing(solver, a, b, name, ga, gb, margins, tol_p) -> LimitCrossing:
    chord = _Chord(solver, a, b)
    feasible_at_a = ga >= 0.0
    side = "below" if feasible_at_a == (a.p < b.p) else "above"
    sigma, ok, last = _root_on_chord(chord, lambda info: float(margins(info.data)[name]),
                                     ga, gb, tol_p)
    if ok and (sigma in last or sigma <= 0.0 or sigma >= chord.L):
        p = chord.p_of(last[sigma][0]) if sigma in last else a.p if sigma <= 0.0 else b.p
        return LimitCrossing(name, p, (a.p, b.p), side, True, chord.evaluations)
    return LimitCrossing(name, 0.5 * (a.p + b.p), (a.p, b.p), side, False, chord.evaluations,
                         "no branch point could be solved where the root lies between the "
                         "two points: value = their midpoint")
