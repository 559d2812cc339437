"""Bifurcations along a branch: located on the branch and classified, leg-agnostic.

Between two consecutive points of a branch (from :func:`.arclength.pseudo_arclength`):

- the spectral radius of the multipliers crosses 1 -> the crossing is located by Brent's
  method on the branch itself (points re-solved on the chord between the two, Newton with
  the constraint ``c . (y - y_a) = sigma``), to ``tol_p`` in the parameter, and classified
  by the critical multiplier (the one nearest the unit circle there): real through +1
  ``fold``, through -1 ``period_doubling``, a complex pair ``neimark_sacker`` (its angle);
- ``dp/ds`` changes sign -> ``branch_fold``, located where the tangent's p component is 0;
- the event signature changes (for a hybrid orbit: the sequence of event names in a period,
  e.g. a switch meeting lift-off, a grazing) -> ``event_change``, located by bisection on
  the chord, sped up where the points carry their event times: the events one side has and
  the other lacks meet a neighbouring event at the change, so their time gap (squared for
  a pair that vanishes together, a grazing) is extrapolated to zero, secant-wise.

The problem supplies, through the solver's hook, a :class:`PointInfo` per point (its
multipliers, its event signature and, optionally, the events' times).
"""

from __future__ import annotations

import cmath
import dataclasses
import difflib
import math
from dataclasses import dataclass
from enum import Enum
from typing import Sequence

import numpy as np
from scipy.optimize import brentq

from .arclength import ArclengthPoint, BranchSolver, Correction

__all__ = ["BifurcationType", "PointInfo", "BranchPoint", "Bifurcation", "spectral_radius",
           "classify_crossing", "locate_bifurcations"]


class BifurcationType(Enum):
    FOLD = "fold"                        # a real multiplier through +1
    PERIOD_DOUBLING = "period_doubling"  # a real multiplier through -1
    NEIMARK_SACKER = "neimark_sacker"    # a complex pair through the unit circle
    BRANCH_FOLD = "branch_fold"          # dp/ds = 0: the branch turns back in p
    EVENT_CHANGE = "event_change"        # the number or order of events in a period changes


def spectral_radius(multipliers) -> float:
    m = np.asarray(multipliers, dtype=complex)
    return float(np.max(np.abs(m))) if m.size else 0.0


@dataclass(frozen=True)
class PointInfo:
    """What a hook tells about an accepted point: its (nontrivial) multipliers and its event
    signature; ``data``: anything else the problem keeps (e.g. indicators)."""

    multipliers: tuple[complex, ...]
    signature: tuple[str, ...] = ()
    data: object = None
    times: tuple[float, ...] = ()    # of the signature's events (s), where the problem has them

    @property
    def spectral_radius(self) -> float:
        return spectral_radius(self.multipliers)


@dataclass(frozen=True)
class BranchPoint:
    """A point of a branch as the location needs it (``dp_ds``: the tangent's p component,
    None for a point without tangent)."""

    p: float
    u: np.ndarray
    spectral_radius: float
    signature: tuple[str, ...] = ()
    dp_ds: float | None = None
    multipliers: tuple[complex, ...] = ()
    times: tuple[float, ...] = ()    # of the signature's events (s), where known
    data: object = None              # the hook's PointInfo.data

    @classmethod
    def of(cls, pt: ArclengthPoint) -> "BranchPoint":
        info: PointInfo = pt.info
        return cls(pt.p, pt.u, info.spectral_radius, tuple(info.signature),
                   None if pt.tangent is None else float(pt.tangent[-1]),
                   tuple(info.multipliers), tuple(info.times), info.data)


@dataclass(frozen=True)
class Bifurcation:
    type: BifurcationType
    value: float                     # the located parameter
    multipliers: tuple[complex, ...]  # at the located point
    bracket: tuple[float, float]     # the two branch points it was found between
    located: bool = True             # False: the location stopped short of tol_p
    angle: float | None = None       # neimark_sacker: arg of the critical multiplier (rad)
    u: np.ndarray | None = None      # the located point's unknowns
    evaluations: int = 0             # calls of F spent locating it
    detail: str = ""
    u_p: float | None = None         # the parameter at u (an event change's u is its last
    #                                  point with the first point's events)

    def to_dict(self) -> dict:
        d = dict(value=self.value, type=self.type.value,
                 multipliers=[[float(z.real), float(z.imag)] for z in self.multipliers],
                 bracket=list(self.bracket), located=self.located,
                 evaluations=self.evaluations)
        if self.angle is not None:
            d["angle"] = self.angle
            d["angle_deg"] = math.degrees(self.angle)
        if self.detail:
            d["detail"] = self.detail
        return d


def classify_crossing(multipliers, angle_tol: float = 1e-4):
    """(type, angle) of the multiplier nearest the unit circle."""
    m = np.asarray(multipliers, dtype=complex)
    z = complex(m[np.argmin(np.abs(np.abs(m) - 1.0))])
    ang = abs(cmath.phase(z))
    if angle_tol < ang < math.pi - angle_tol:
        return BifurcationType.NEIMARK_SACKER, ang
    return (BifurcationType.FOLD if z.real > 0 else BifurcationType.PERIOD_DOUBLING), None


class _NoPoint(RuntimeError):
    pass


class _Chord:
    """Points of the branch between a and b, at arclength sigma along their chord."""

    def __init__(self, solver: BranchSolver, a: BranchPoint, b: BranchPoint):
        self.solver = solver
        self.ya, self.yb = solver.y_of(a.u, a.p), solver.y_of(b.u, b.p)
        d = self.yb - self.ya
        self.L = float(np.linalg.norm(d))
        self.c = d / self.L
        self.evals0 = solver.evaluations
        self.fp0 = np.zeros(self.ya.size - 1)
        self._fp = None
        self._solved = {0.0: self.ya, self.L: self.yb}   # sigma -> branch point (scaled y)

    def fp(self):
        """A frozen dF/dp for the corrector: taken once at a (F_p of one point)."""
        if self._fp is None:
            u, p = self.solver.up_of(self.ya)
            out = self.solver.evaluate(u, p)
            self._fp = (self.solver.F_p(u, p, out[0]) if out is not None else None)
            if self._fp is None:
                self._fp = self.fp0
        return self._fp

    def predict(self, sigma: float) -> np.ndarray:
        """The start of the corrector at sigma: the line through the solved branch points
        on either side (its error shrinks with the square of their distance, so a narrow
        bracket's solves converge in one step), on the chord's hyperplane at sigma."""
        below = [k for k in self._solved if k <= sigma]
        above = [k for k in self._solved if k >= sigma]
        s0, s1 = max(below), min(above)
        if s1 == s0:
            return self._solved[s0].copy()
        w = (sigma - s0) / (s1 - s0)
        return (1.0 - w) * self._solved[s0] + w * self._solved[s1]

    def solve(self, sigma: float) -> tuple[Correction, object]:
        corr = self.solver.correct(self.predict(sigma), self.c, self.fp())
        if not corr.converged:
            raise _NoPoint(f"no branch point at sigma={sigma:.3g} ({corr.status.value})")
        self._solved[float(sigma)] = corr.y
        u, p = self.solver.up_of(corr.y)
        info = self.solver.hook(u, p) if self.solver.hook is not None else None
        return corr, info

    def p_of(self, corr) -> float:
        return self.solver.up_of(corr.y)[1]

    @property
    def evaluations(self) -> int:
        return self.solver.evaluations - self.evals0


def _locate_root(chord: _Chord, g, ga: float, gb: float, tol_p: float):
    """Brent on g(sigma) over [0, L]; returns (sigma, located)."""
    xtol = tol_p / chord.solver.p_scale
    try:
        return brentq(g, 0.0, chord.L, xtol=xtol, maxiter=60), True
    except (_NoPoint, RuntimeError, ValueError):     # ValueError: g was NaN somewhere
        return None, False


#: which event changes :func:`locate_bifurcations` locates
EVENT_CHANGES = ("all", "stability")


def locate_bifurcations(points: Sequence[BranchPoint], solver: BranchSolver, *,
                        tol_p: float = 1e-6,
                        event_changes: str = "all") -> tuple[Bifurcation, ...]:
    """Every stability change, branch fold and event change between consecutive
    ``points`` (in the order of the walk), located on the branch with ``solver`` (whose hook
    returns :class:`PointInfo`). ``event_changes = "stability"``: only the event changes
    across which the stability differs (a stability map's boundaries); the others (inside a
    stable or an unstable stretch) cost most of the location and change no stable range."""
    if event_changes not in EVENT_CHANGES:
        raise ValueError(f"event_changes: {event_changes!r}; allowed: {EVENT_CHANGES}")
    out: list[Bifurcation] = []
    walk = [i for i, q in enumerate(points) if q.dp_ds is not None]
    for a, b in zip(points, points[1:]):
        fa, fb = a.spectral_radius - 1.0, b.spectral_radius - 1.0
        ev = None
        if a.signature and b.signature and a.signature != b.signature and (
                event_changes == "all" or (fa < 0.0) != (fb < 0.0)):
            ev = _event_change(solver, a, b, tol_p)
        if fa * fb < 0.0:
            out.append(_split_stability_change(solver, a, b, fa, fb, tol_p, ev))
        if ev is not None:
            out.append(ev)
    for i, j in zip(walk, walk[1:]):
        a, b = points[i], points[j]
        if a.dp_ds * b.dp_ds < 0.0:
            out.append(_branch_fold(solver, a, b, tol_p))
    return tuple(out)


def _split_stability_change(solver, a, b, fa, fb, tol_p, ev) -> Bifurcation:
    """The stability change between a and b; where an event change lies between them too,
    first on the side of it where the stability changes: there the branch is smooth (one
    event sequence), while a chord across the change meets the kink, where solves may
    fail. The whole chord where that is not located."""
    if ev is not None and ev.u is not None and ev.u_p is not None and ev.multipliers:
        e = BranchPoint(ev.u_p, np.asarray(ev.u), spectral_radius(ev.multipliers),
                        a.signature, None, tuple(ev.multipliers))
        fe = e.spectral_radius - 1.0
        side = (e, b, fe, fb) if fe * fb < 0.0 else (a, e, fa, fe) if fa * fe < 0.0 else None
        if side is not None:
            bif = _stability_change(solver, *side, tol_p)
            if bif.located:
                return dataclasses.replace(bif, bracket=(a.p, b.p))
    return _stability_change(solver, a, b, fa, fb, tol_p)


def _root_on_chord(chord: _Chord, value, ga: float, gb: float, tol_p: float):
    """The zero of ``value(info)`` (a point's PointInfo -> float; ``ga``, ``gb`` at the
    chord's ends) on the branch between them: (sigma, located, {sigma: (corr, info)} of
    the points solved)."""
    last = {}

    def g(sigma):
        if sigma <= 0.0:
            return ga
        if sigma >= chord.L:
            return gb
        corr, info = chord.solve(sigma)
        last[sigma] = (corr, info)
        return value(info)

    sigma, ok = _locate_root(chord, g, ga, gb, tol_p)
    return sigma, ok, last


def _stability_change(solver, a, b, fa, fb, tol_p) -> Bifurcation:
    chord = _Chord(solver, a, b)
    sigma, ok, last = _root_on_chord(chord, lambda info: info.spectral_radius - 1.0, fa, fb,
                                     tol_p)
    if not ok:
        sigma = chord.L / 2
    try:
        corr, info = last[sigma] if sigma in last else chord.solve(sigma)
    except _NoPoint:
        # no point between: classified by the unstable end's multipliers, not located
        ends = [q for q in (a, b) if q.multipliers]
        ms = max(ends, key=lambda q: q.spectral_radius).multipliers if ends else ()
        typ, ang = classify_crossing(ms) if ms else (BifurcationType.FOLD, None)
        return Bifurcation(typ, 0.5 * (a.p + b.p), tuple(ms), (a.p, b.p), False, ang,
                           evaluations=chord.evaluations,
                           detail="no branch point could be solved between the two points: "
                                  "value = their midpoint, type from the unstable one")
    typ, ang = classify_crossing(info.multipliers)
    return Bifurcation(typ, chord.p_of(corr), tuple(info.multipliers), (a.p, b.p), ok, ang,
                       solver.up_of(corr.y)[0], chord.evaluations)


def _branch_fold(solver, a, b, tol_p) -> Bifurcation:
    chord = _Chord(solver, a, b)
    last = {}

    def g(sigma):
        if sigma <= 0.0:
            return a.dp_ds
        if sigma >= chord.L:
            return b.dp_ds
        corr, info = chord.solve(sigma)
        u, p = solver.up_of(corr.y)
        fp = solver.F_p(u, p, corr.r)
        if fp is None:
            raise _NoPoint(f"F_p failed at p={p:.6g}")
        t = solver.tangent(corr.J, fp, chord.c)
        last[sigma] = (corr, info)
        return float(t[-1])

    sigma, ok = _locate_root(chord, g, a.dp_ds, b.dp_ds, tol_p)
    if not ok:
        p = max(a.p, b.p) if a.dp_ds > 0 else min(a.p, b.p)
        return Bifurcation(BifurcationType.BRANCH_FOLD, p, (), (a.p, b.p), False,
                           evaluations=chord.evaluations)
    corr, info = last[sigma] if sigma in last else chord.solve(sigma)
    return Bifurcation(BifurcationType.BRANCH_FOLD, chord.p_of(corr),
                       tuple(info.multipliers) if info is not None else (), (a.p, b.p), True,
                       u=solver.up_of(corr.y)[0], evaluations=chord.evaluations)


def _vanishing(rich: tuple[str, ...], poor: tuple[str, ...]) -> tuple[tuple[int, ...], int]:
    """The indices of the events of ``rich`` that ``poor`` lacks (aligned by difflib), and
    the power that makes their time gap linear in the parameter near the change: 2 where
    two deleted ones are adjacent (a pair vanishing together: a grazing, gap ~ sqrt), else
    1 (an event crossing its neighbour). A block of ``rich`` that ``poor`` replaces by fewer
    events is a merge (e.g. a switch and the lift-off after it become one lift-off at the
    switch): two events meeting, gap linear; a block replaced by more events is the other
    side's merge, nothing of ``rich`` vanishes there."""
    sm = difflib.SequenceMatcher(a=rich, b=poor, autojunk=False)
    idx, pair = [], False
    for tag, i1, i2, j1, j2 in sm.get_opcodes():
        if tag == "delete" or (tag == "replace" and i2 - i1 >= j2 - j1):
            idx.extend(range(i1, i2))
            pair = pair or (tag == "delete" and i2 - i1 > 1) or \
                (tag == "replace" and i2 - i1 == j2 - j1 and i2 - i1 > 1)
    return tuple(idx), (2 if pair else 1)


def _time_gap(times: tuple[float, ...], idx: tuple[int, ...]) -> float | None:
    """The time gap that closes at the change: between two adjacent events of ``idx`` (a
    pair vanishing together), else between one of them and its nearer neighbour."""
    pairs = [times[k + 1] - times[k] for k, k1 in zip(idx, idx[1:]) if k1 == k + 1]
    gaps = pairs or [times[j] - times[j - 1] for k in idx for j in (k, k + 1)
                     if 0 < j < len(times)]
    return min(gaps) if gaps else None


class _GapModel:
    """Where a side's events carry times: the secant root of (time gap)^m along sigma,
    from that side's two solved points nearest the change."""

    def __init__(self, rich, poor):
        self.signature = tuple(rich)
        self.idx, self.m = _vanishing(tuple(rich), tuple(poor))
        self.points: list[tuple[float, float]] = []      # (sigma, gap^m)

    def add(self, sigma: float, info) -> None:
        if not self.idx or tuple(info.signature) != self.signature:
            return
        times = tuple(info.times)
        if len(times) != len(self.signature):
            return
        g = _time_gap(times, self.idx)
        if g is not None:
            self.points.append((sigma, max(g, 0.0) ** self.m))

    def root(self, toward: float) -> float | None:
        """The predicted sigma of the change from the two points nearest ``toward``."""
        if len(self.points) < 2:
            return None
        (s1, g1), (s2, g2) = sorted(self.points, key=lambda q: abs(q[0] - toward))[:2]
        if g1 == g2 or s1 == s2:
            return None
        return s1 - g1 * (s2 - s1) / (g2 - g1)


def _event_change(solver, a, b, tol_p) -> Bifurcation:
    chord = _Chord(solver, a, b)
    lo, hi = 0.0, chord.L
    p_lo, p_hi = a.p, b.p
    info_lo, info_hi, u_lo = None, None, a.u
    hi_on_branch = True
    # Located when the two ends' orbits are within tol_p in p. Where the far end is a failed
    # solve there is no orbit to compare with: the bracket is then measured on the chord (p
    # moves by |c_p| p_scale per unit sigma there), ten times finer, because the corrected
    # points' p move faster than the chord's where the branch bends away from it.
    rate = abs(float(chord.c[-1])) * solver.p_scale
    tol_sigma = tol_p / rate if rate > 0.0 else 0.0
    models = (_GapModel(a.signature, b.signature), _GapModel(b.signature, a.signature))
    for mo in models:                           # the two ends, where their times are known
        mo.add(0.0, a)
        mo.add(chord.L, b)
    widths = []                     # the bracket before each solve (the safeguard's record)
    prev_root = None
    ok = False
    for _ in range(80):
        if (info_lo is not None and info_hi is not None and hi_on_branch
                and abs(p_hi - p_lo) <= tol_p) or (hi - lo) * rate <= 0.1 * tol_p:
            ok = True
            break
        if hi - lo <= 1e-12 * chord.L:
            break
        widths.append(hi - lo)
        trial = 0.5 * (lo + hi)
        # a model step is allowed while the model steps keep halving the bracket every two
        # solves; else this solve bisects
        stalled = len(widths) >= 3 and widths[-1] > 0.5 * widths[-3] and prev_root is not None
        roots = [] if stalled or tol_sigma == 0.0 else [
            r for r in (models[0].root(hi), models[1].root(lo) if hi_on_branch else None)
            if r is not None and lo < r < hi]
        if roots:
            r = roots[0]
            # probe just past the predicted change, on the side whose end is further off,
            # by more than the prediction's error (estimated by its last move; on the
            # first prediction a tenth of the way it extrapolated)
            near = min(abs(r - q[0]) for mo in models for q in mo.points)
            delta = 2.0 * abs(r - prev_root) if prev_root is not None else 0.1 * near
            delta = max(delta, 0.25 * tol_sigma)
            probe = r - delta if r - lo > hi - r else r + delta
            if lo + 1e-3 * (hi - lo) < probe < hi - 1e-3 * (hi - lo):
                trial = probe
            prev_root = r
        else:
            prev_root = None
        try:
            corr, info = chord.solve(trial)
        except _NoPoint:
            # no smooth orbit there: the change lies at or before it
            hi, p_hi, hi_on_branch = trial, solver.up_of(chord.ya + trial * chord.c)[1], False
            continue
        for mo in models:
            mo.add(trial, info)
        if tuple(info.signature) == tuple(a.signature):
            lo, p_lo, info_lo, u_lo = trial, chord.p_of(corr), info, solver.up_of(corr.y)[0]
        else:
            hi, p_hi, info_hi, hi_on_branch = trial, chord.p_of(corr), info, True
    mult = tuple(info_lo.multipliers) if info_lo is not None else ()
    after = info_hi.signature if info_hi is not None else b.signature
    # where no orbit could be solved beyond, the last orbit with a's events marks the change
    value = 0.5 * (p_lo + p_hi) if hi_on_branch else p_lo
    return Bifurcation(BifurcationType.EVENT_CHANGE, value, mult, (a.p, b.p),
                       ok, u=u_lo, u_p=p_lo if u_lo is not None else None,
                       evaluations=chord.evaluations,
                       detail=f"{' '.join(a.signature)} -> {' '.join(after)}")
