"""The paper-agreement score: every claim of Zelei et al. (2019) that can be measured, with
the paper's value, ours and pass/fail.

:func:`gather` solves what the claims need for one parameter set (any reading): the orbits of
cases A, B and C at E0 of the set, the G2F state of each, the impact jump of A, B walked in
E0 (natural continuation) down to 500 J on a 100 J grid and on below it by 10 J (Fig. 8, 9:
stability below U_s, the apex height against E0), and K_v walked outward from B at
E0 = 500 J while the orbit stays stable (the narrowing near U_s). :data:`CLAIMS` is the table
of claims: each a frozen record with an id, the text, the paper's value, a measure on the
:class:`Evidence` and a pass rule with its stated tolerance. :func:`score` applies them.

A claim whose evidence is missing (an orbit not found) is ``NOT_MEASURED`` and counts as not
passed. Tolerances are stated in each claim's ``rule`` and were fixed from the paper's
wording before the measured values were looked at (e.g. "about 70 % and 75 %": +-2.5 %,
half the distance between the two values the paper distinguishes).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from enum import Enum
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from ..leg.feasibility import is_feasible
from ..config import replace_path
from ..leg.params import Params
from .orbit import OrbitProblem, OrbitResult, find_orbit

__all__ = ["CASES", "Evidence", "Measured", "Claim", "ClaimStatus", "ClaimResult", "Score",
           "CLAIMS", "WalkPoint", "gather", "score", "paper_check", "liftoff_state", "walk"]

CASES = ("A", "B", "C")
#: U_s of the paper, standing still at the rest angles [J]
PAPER_US = 490.4
#: B's E0 branch: from the case's E0 down to this value on this grid [J] (Fig. 9a, 8)
E0_LOW, E0_STEP = 500.0, 100.0
#: below E0_LOW the branch is walked in these steps while Newton converges, down to [J]
E0_PROBE_STEP, E0_PROBE_END = 10.0, 400.0
#: where the narrowing of the stable region is measured; K_v is walked outward from B in
#: these steps while the orbit stays stable, at most this far [J, m]
E0_NARROW, KV_STEP, KV_WINDOW = 500.0, 0.025, 0.4
#: the E0 window of the apex-linearity claim (E0 > U_s, off the corner at U_s) [J]
APEX_WINDOW = (600.0, 1000.0)
#: residual evaluations (periods) a walk step may take: a step that needs more ends the
#: walk (a converging step takes 2-5; without a budget a failing one takes ~50 with the
#: line searches and the finite-difference fallback of newton_solve)
WALK_MAX_EVALS = 10


# ---------------------------------------------------------------------------------- evidence

@dataclass(frozen=True)
class CaseEvidence:
    """One case's orbit and what is measured on it beyond the orbit's own hop record."""

    name: str
    orbit: OrbitResult | None          # converged orbit at the case's parameters, or None
    route: str                         # how it was found (or why not)
    liftoff: np.ndarray | None = None  # the G2F state (start of the paper's period)
    impact_jump: np.ndarray | None = None  # v+ - v- at the touchdown of the orbit
    com_at_liftoff: np.ndarray | None = None  # (x_G, z_G) at G2F

    @property
    def ok(self) -> bool:
        return self.orbit is not None and self.orbit.converged and self.orbit.hop is not None


@dataclass(frozen=True)
class Evidence:
    """Everything the claims are measured on, for one parameter set."""

    params: Params
    cases: Mapping[str, CaseEvidence]
    standing_energy: float
    e0_branch: tuple["WalkPoint", ...] | None  # B's E0 grid from its E0 down to E0_LOW
    below: tuple["WalkPoint", ...] | None  # the branch walked on below E0_LOW
    kv_at_narrow: tuple["WalkPoint", ...] | None  # K_v walked outward at E0_NARROW
    seconds: float = 0.0

    def orbit(self, case: str) -> OrbitResult | None:
        c = self.cases.get(case)
        return c.orbit if c is not None and c.ok else None

    def hop(self, case: str):
        o = self.orbit(case)
        return None if o is None else o.hop


@dataclass(frozen=True)
class WalkPoint:
    """A converged orbit of a walk (parameter value, stability)."""

    value: float
    stable: bool
    spectral_radius: float
    apex_height: float = math.nan
    touchdown_state: tuple = ()


def _walk_point(value: float, res: OrbitResult) -> WalkPoint:
    return WalkPoint(float(value), bool(res.stable), float(res.spectral_radius),
                     float(res.hop.apex_height), tuple(float(x) for x in res.touchdown_state))


def walk(p: Params, path: str, state: np.ndarray, step: float, end: float, *,
         while_stable: bool = False) -> tuple[WalkPoint, ...]:
    """Walk the orbit of ``p`` (converged at ``state``) in ``path`` by ``step`` toward
    ``end`` (natural continuation with a secant predictor), stopping at the first point
    Newton does not converge within WALK_MAX_EVALS periods (or, ``while_stable``, at the
    first unstable one, which is kept)."""
    from ..analysis import ShootingStatus, newton_solve
    from .continuation import get_path
    from .orbit import SCALE, unknowns_of
    v0 = get_path(p, path)
    out: list[WalkPoint] = []
    states = [np.asarray(state, dtype=float)]
    k = 1
    while (end - (v0 + k * step)) * np.sign(step) >= -1e-9:
        value = v0 + k * step
        g = states[-1] if len(states) < 2 else 2 * states[-1] - states[-2]
        pv = replace_path(p, path, value)
        prob, used = OrbitProblem(pv), [0]

        def residual(u, prob=prob, used=used):
            used[0] += 1
            return prob.residual(u) if used[0] <= WALK_MAX_EVALS else None
        try:
            sol = newton_solve(residual, unknowns_of(g), jacobian=prob.jacobian, scale=SCALE,
                               tol=1e-9, max_iter=WALK_MAX_EVALS)
            if sol.status != ShootingStatus.CONVERGED:
                break
            res = find_orbit(pv, sol.u)
        except (ArithmeticError, RuntimeError, np.linalg.LinAlgError):
            break
        if not res.converged:
            break
        out.append(_walk_point(value, res))
        states.append(res.touchdown_state)
        if while_stable and not res.stable:
            break
        k += 1
    return tuple(out)


def liftoff_state(p: Params, touchdown_state: np.ndarray):
    """(state at lift-off of the orbit's period or None, (x_G, z_G) there, v+ - v- of the
    touchdown)."""
    prob = OrbitProblem(p)
    x0 = np.asarray(touchdown_state, dtype=float)
    run = prob.period(x0)
    lift = [e.x_minus.copy() for e in run.events if e.name == "liftoff"]
    jump = prob.system.impact(x0)[6:] - x0[6:]
    if not lift:
        return None, None, jump
    return lift[0], prob.leg.com(lift[0][:6]), jump


def _case_evidence(p: Params, name: str, res: OrbitResult | None, route: str) -> CaseEvidence:
    if res is None or not res.converged or res.hop is None:
        return CaseEvidence(name, None, route)
    lo, com, jump = liftoff_state(p, res.touchdown_state)
    return CaseEvidence(name, res, route, lo, jump, com)


Finder = Callable[[Params, str, "OrbitResult | None"], tuple["OrbitResult | None", str]]


def default_finder(p: Params, case: str, b_orbit: OrbitResult | None):
    """The start policy of ``hopleg orbit`` (cache, nearby case, first orbit); a case it
    misses is continued in K_v from B's orbit of the same parameters."""
    from .homotopy import KV_ROUTE, homotopy_orbit
    from .start import start_orbit
    st = start_orbit(p, case)
    if st.converged:
        return st.orbit, st.route
    if b_orbit is None:
        return None, f"not found ({st.detail or st.status.value})"
    kv = homotopy_orbit(p, route=KV_ROUTE, guess=b_orbit.touchdown_state)
    if kv.converged and kv.orbit is not None and kv.orbit.converged:
        return find_orbit(p, kv.orbit.touchdown_state), "K_v from B"
    return None, f"not found ({st.detail or st.status.value}; K_v from B: {kv.describe()})"


def gather(params: Params, *, finder: Finder = default_finder, points: bool = True,
           progress: Callable[[str], None] | None = None) -> Evidence:
    """Solve what the claims need at ``params`` (the case overrides of A, B, C applied to it;
    ``points``: also the E0 branch of B and the K_v walk at E0 = 500 J)."""
    say = progress or (lambda m: None)
    t0 = time.perf_counter()
    found: dict[str, CaseEvidence] = {}
    for name in ("B", "A", "C"):   # B first: A and C may be continued from it
        pc = params.case(name)
        res, route = finder(pc, name, found["B"].orbit if name != "B" and "B" in found
                            else None)
        found[name] = _case_evidence(pc, name, res, route)
        o = found[name].orbit
        say(f"paper-check: case {name}: " + (f"radius {o.spectral_radius:.3f}, v "
            f"{o.hop.mean_velocity:+.3f} m/s ({route})" if o is not None else route))
    from ..leg.body.leg import Leg
    leg = Leg(params)
    us = float(leg.potential_energy(leg.standing_configuration()))
    e0_branch = below = kv_narrow = None
    b = found["B"]
    if points and b.ok:
        pb = params.case("B")
        e0 = pb.control.E0
        # natural continuation on the grid (a pseudo-arclength walk would also leave the
        # grid between the points; the claims need the grid values only)
        e0_branch = (_walk_point(e0, b.orbit),) + walk(
            pb, "control.E0", b.orbit.touchdown_state, -E0_STEP, E0_LOW)
        say("paper-check: E0 grid of B: " + ", ".join(
            f"{w.value:g}{'' if w.stable else ' (unstable)'}" for w in e0_branch))
        low = e0_branch[-1]
        if low is not None and abs(low.value - E0_LOW) < 1e-9:
            state = np.array(low.touchdown_state)
            pl = replace_path(pb, "control.E0", E0_LOW)
            below = walk(pl, "control.E0", state, -E0_PROBE_STEP, E0_PROBE_END)
            say(f"paper-check: below {E0_LOW:g} J: " + (f"orbits down to {below[-1].value:g} J"
                                                         if below else "no orbit"))
            if abs(E0_NARROW - E0_LOW) < 1e-9:
                kv0 = pl.control.Kv
                kv_narrow = tuple(reversed(walk(pl, "control.Kv", state, -KV_STEP,
                                                kv0 - KV_WINDOW, while_stable=True))) + (
                    WalkPoint(kv0, low.stable, low.spectral_radius),) + walk(
                    pl, "control.Kv", state, KV_STEP, kv0 + KV_WINDOW, while_stable=True)
                say(f"paper-check: K_v at {E0_NARROW:g} J: " + ", ".join(
                    f"{w.value:+.3f}{'' if w.stable else ' (unstable)'}" for w in kv_narrow))
    return Evidence(params, found, us, e0_branch, below, kv_narrow, time.perf_counter() - t0)


# ---------------------------------------------------------------------------------- claims

@dataclass(frozen=True)
class Measured:
    """A measured value and how it reads (``value``: a number, a bool or a tuple)."""

    value: Any
    text: str


class ClaimStatus(str, Enum):
    PASSED = "passed"
    FAILED = "failed"
    NOT_MEASURED = "not measured"   # the evidence is missing (an orbit not found)


@dataclass(frozen=True)
class Claim:
    """One measurable claim of the paper: ``measure(evidence)`` gives our value (None when
    the evidence is missing), ``passes(value)`` the verdict under the stated ``rule``."""

    id: str
    claim: str
    source: str                              # where the paper says it
    paper: str                               # the paper's value, as it states it
    rule: str                                # the pass rule with its tolerance
    measure: Callable[[Evidence], "Measured | None"]
    passes: Callable[[Any], bool]


@dataclass(frozen=True)
class ClaimResult:
    id: str
    claim: str
    source: str
    paper: str
    rule: str
    ours: str
    value: Any
    status: ClaimStatus

    @property
    def passed(self) -> bool:
        return self.status is ClaimStatus.PASSED

    def as_dict(self) -> dict:
        return dict(id=self.id, claim=self.claim, paper=self.paper, ours=self.ours,
                    passed=self.passed, status=self.status.value, rule=self.rule,
                    source=self.source, value=self.value)


@dataclass(frozen=True)
class Score:
    claims: tuple[ClaimResult, ...]
    evidence: Evidence = field(repr=False)

    @property
    def passed_count(self) -> int:
        return sum(c.passed for c in self.claims)

    @property
    def total(self) -> int:
        return len(self.claims)

    def passed_ids(self) -> tuple[str, ...]:
        return tuple(c.id for c in self.claims if c.passed)


def _hop_value(case: str, get: Callable, fmt: Callable[[float], str]):
    def measure(ev: Evidence):
        h = ev.hop(case)
        if h is None:
            return None
        v = float(get(h))
        return Measured(v, fmt(v))
    return measure


def _wheel_range(h) -> float:
    return math.degrees(h.theta_r_max - h.theta_r_min)


def _stability(case: str):
    def measure(ev: Evidence):
        o = ev.orbit(case)
        if o is None:
            return None
        mu = o.floquet.nontrivial[0] if len(o.floquet.nontrivial) else 0.0
        kind = "real" if abs(np.imag(mu)) < 1e-9 else "complex pair"
        return Measured(float(o.spectral_radius),
                        f"spectral radius {o.spectral_radius:.3f} ({kind}), "
                        f"{'stable' if o.stable else 'unstable'}")
    return measure


def _tilt(case: str):
    """Tilt of the tiptoe-CoM line at G2F from the vertical, positive with the CoM ahead
    (+x, to the right in Fig. 4) of the tiptoe [deg]."""
    def measure(ev: Evidence):
        c = ev.cases.get(case)
        if c is None or not c.ok or c.liftoff is None:
            return None
        dx = float(c.com_at_liftoff[0] - c.liftoff[0])
        dz = float(c.com_at_liftoff[1] - c.liftoff[1])
        deg = math.degrees(math.atan2(dx, dz))
        return Measured(deg, f"{deg:+.1f} deg (x_G - x_A = {100 * dx:+.1f} cm at lift-off)")
    return measure


def _all_cases(ev: Evidence):
    hs = [ev.hop(c) for c in CASES]
    return None if any(h is None for h in hs) else dict(zip(CASES, hs))


def _v_linear(ev: Evidence):
    hs = _all_cases(ev)
    if hs is None:
        return None
    vA, vB, vC = (hs[c].mean_velocity for c in CASES)
    half = 0.5 * abs(vA - vC)
    dev = abs(vB - 0.5 * (vA + vC)) / half if half > 0 else math.inf
    return Measured(dev, f"v = {vA:+.2f}, {vB:+.2f}, {vC:+.2f} m/s at K_v = +0.4, 0, -0.4: "
                         f"B is {100 * dev:.1f} % of the half-span off the A-C chord")


def _overstriding(ev: Evidence):
    hs = _all_cases(ev)
    if hs is None:
        return None
    a, c = hs["A"], hs["C"]
    ok = a.toe_ahead_of_com > 0 > c.toe_ahead_of_com and a.cmske_ratio > c.cmske_ratio
    return Measured(bool(ok), f"A: x_A - x_G = {100 * a.toe_ahead_of_com:+.1f} cm, T_c/T "
                              f"{100 * a.cmske_ratio:.2f} %; C: {100 * c.toe_ahead_of_com:+.1f} "
                              f"cm, {100 * c.cmske_ratio:.2f} %")


def _impact_jump(ev: Evidence):
    c = ev.cases.get("A")
    if c is None or not c.ok:
        return None
    j = np.abs(c.impact_jump)
    ok = j[5] < 1e-9 and bool(np.all(j[:5] > 1e-3))
    return Measured(bool(ok), "jump of [xA', zA', th1', th12', th23'] = [" + ", ".join(
        f"{x:+.2f}" for x in c.impact_jump[:5]) + f"], of thr' {c.impact_jump[5]:.1e} rad/s")


def _trivial(ev: Evidence):
    orbits = [ev.orbit(c) for c in CASES]
    if any(o is None for o in orbits):
        return None
    missing = {c: o.floquet.unmatched for c, o in zip(CASES, orbits) if o.floquet.unmatched}
    worst = max(abs(t.value - 1) for o in orbits for t in o.floquet.trivial
                if t.reason in ("time shift", "symmetry"))
    text = ("time shift and x translation found for A, B, C (max |mu - 1| = "
            f"{worst:.1e})") if not missing else f"not found: {missing}"
    return Measured(not missing, text)


def _standing(ev: Evidence):
    return Measured(ev.standing_energy, f"{ev.standing_energy:.2f} J")


def _narrowing(ev: Evidence):
    pts = ev.kv_at_narrow
    if pts is None:
        return None
    st = [w.value for w in pts if w.stable]
    w = max(st) - min(st) if st else 0.0
    tried = f"walked K_v by {KV_STEP:g} m while stable: " + ", ".join(
        f"{x.value:+.3f}{'' if x.stable else ' (unstable)'}" for x in pts)
    text = (f"at E0 = {E0_NARROW:g} J stable for K_v in [{min(st):+.3f}, {max(st):+.3f}] "
            f"(width {w:.3f} m; {tried})" if st else f"at E0 = {E0_NARROW:g} J no stable "
            f"K_v ({tried})")
    return Measured(w, text)


def _below_us(ev: Evidence):
    br = ev.e0_branch
    if br is None or ev.below is None:
        return None
    vals = list(br)
    low = min([p.value for p in vals] + [w.value for w in ev.below])
    st = [w.value for w in ev.below if w.stable and w.value < ev.standing_energy] + \
        [p.value for p in vals if p.stable and p.value < ev.standing_energy]
    text = (f"B's branch reaches down to E0 = {low:.0f} J (U_s = {ev.standing_energy:.1f} J; "
            f"walked by {E0_PROBE_STEP:g} J below {E0_LOW:g} J)"
            + (f"; stable at E0 = {min(st):.0f} J" if st else "; no stable orbit below U_s"))
    return Measured(min(st) if st else None, text)


def _apex_linear(ev: Evidence):
    br = ev.e0_branch
    if br is None:
        return None
    pts = [p for p in br if APEX_WINDOW[0] - 1e-9 <= p.value <= APEX_WINDOW[1] + 1e-9]
    if len(pts) < 3:
        return None
    e = np.array([p.value for p in pts])
    z = np.array([p.apex_height for p in pts])
    coef = np.polyfit(e, z, 1)
    dev = float(np.max(np.abs(np.polyval(coef, e) - z)) / (z.max() - z.min()))
    return Measured(dev, f"B's branch, {len(pts)} orbits at E0 = {e.min():.0f}-{e.max():.0f} J:"
                         f" z_A,max {z.min():.3f}-{z.max():.3f} m, slope {1000 * coef[0]:.2f} "
                         f"mm/J, largest deviation from the line {100 * dev:.1f} % of the "
                         f"range")


def _pct(x: float) -> str:
    return f"{100 * x:.2f} %"


def _cm(x: float) -> str:
    return f"{100 * x:+.1f} cm"


def _stab(case: str) -> Claim:
    return Claim(f"stable_{case}", f"case {case} is a stable relative periodic orbit",
                 "Sect. 4.1, Fig. 4", "stable", "all nontrivial |mu| < 1", _stability(case),
                 lambda r: r < 1.0)


def _ff(case: str, target: float) -> Claim:
    return Claim(f"flight_fraction_{case}", f"flight fraction t_F/t_per of case {case}",
                 "Sect. 4.2, Fig. 9c", f"about {100 * target:.0f} %",
                 f"|t_F/t_per - {target:.2f}| <= 0.025 (half the distance between the "
                 f"paper's 0.70 and 0.75)",
                 _hop_value(case, lambda h: h.flight_fraction, lambda v: f"{v:.3f}"),
                 lambda v, t=target: abs(v - t) <= 0.025)


def _wheel(case: str) -> Claim:
    return Claim(f"wheel_range_{case}", f"wheel angle range theta_r,max - theta_r,min of "
                 f"case {case}", "Sect. 4.2, Fig. 9d", "< 12 deg", "< 12 deg",
                 _hop_value(case, _wheel_range, lambda v: f"{v:.1f} deg"), lambda v: v < 12.0)


def _feasible(case: str) -> Claim:
    return Claim(f"feasible_{case}", f"case {case} is physically feasible: the heel B "
                 f"stays above the ground", "Sect. 4.2, Fig. 8", "min z_B > 0", "min z_B > 0",
                 _hop_value(case, lambda h: h.min_ankle_height, _cm), is_feasible)


def _cmske(case: str) -> Claim:
    return Claim(f"cmske_{case}", f"CMSKE ratio T_c/T of case {case}", "Sect. 4.2-4.3, "
                 "Fig. 9b, 10b", "1-4 %", "1 % <= T_c/T <= 4 %",
                 _hop_value(case, lambda h: h.cmske_ratio, _pct),
                 lambda v: 0.01 <= v <= 0.04)


#: the measurable claims of the paper, in the order of the score
CLAIMS: tuple[Claim, ...] = (
    Claim("standing_energy", "potential energy of standing still at the rest angles U_s",
          "Sect. 4.2", "490.4 J", "|U_s - 490.4 J| <= 0.05 J (the paper's rounding)",
          _standing, lambda v: abs(v - PAPER_US) <= 0.05),
    _stab("A"), _stab("B"), _stab("C"),
    Claim("trivial_multipliers", "two Floquet multipliers equal 1 (periodicity, x "
          "translation) on A, B and C", "Sect. 3.4.1", "two multipliers 1",
          "both found by their eigenvectors on every case", _trivial, bool),
    Claim("direction_A", "case A hops forward", "Sect. 4.1, Fig. 4", "v > 0", "v > 0",
          _hop_value("A", lambda h: h.mean_velocity, lambda v: f"{v:+.2f} m/s"),
          lambda v: v > 0.0),
    Claim("direction_B", "case B hops in place", "Sect. 4.1, Fig. 4", "v = 0",
          "|v| < 0.1 m/s", _hop_value("B", lambda h: h.mean_velocity,
                                       lambda v: f"{v:+.3f} m/s"), lambda v: abs(v) < 0.1),
    Claim("direction_C", "case C hops backward", "Sect. 4.1, Fig. 4", "v < 0", "v < 0",
          _hop_value("C", lambda h: h.mean_velocity, lambda v: f"{v:+.2f} m/s"),
          lambda v: v < 0.0),
    Claim("v_linear_in_Kv", "the locomotion velocity is approximately linear in K_v "
          "(E0 = 1000 J)", "Sect. 4.2, Fig. 7", "approximately linear",
          "v_B within 10 % of |v_A - v_C|/2 of the chord through A and C", _v_linear,
          lambda v: v <= 0.10),
    Claim("tilt_A", "the tiptoe-CoM line at the start of the period (G2F) tilts to the "
          "right (forward) for A", "Sect. 4.1, Fig. 4", "tilted right", "tilt > 0 (CoM "
          "ahead of the tiptoe)", _tilt("A"), lambda v: v > 0.0),
    Claim("tilt_B", "no tilt of the tiptoe-CoM line at G2F for B", "Sect. 4.1, Fig. 4",
          "no tilt", "|tilt| < 2 deg", _tilt("B"), lambda v: abs(v) < 2.0),
    Claim("tilt_C", "the tiptoe-CoM line at G2F tilts to the left (backward) for C",
          "Sect. 4.1, Fig. 4", "tilted left", "tilt < 0 (CoM behind the tiptoe)", _tilt("C"),
          lambda v: v < 0.0),
    Claim("impact_no_wheel_jump", "the F2G impact jumps every velocity except thr' (no "
          "inertial coupling of thr)", "Sect. 4.1, Fig. 5", "thr' continuous, the rest jump",
          "|jump of thr'| < 1e-9 rad/s and every other |jump| > 1e-3", _impact_jump, bool),
    _ff("A", 0.70), _ff("B", 0.75),
    _wheel("A"), _wheel("B"),
    _feasible("A"), _feasible("B"),
    _cmske("A"), _cmske("B"), _cmske("C"),
    Claim("cmske_overstriding", "T_c/T is higher when overstriding (x_A - x_G > 0 at "
          "touchdown) than when landing behind the CoM", "Sect. 4.3, Fig. 10b",
          "~1 % for x_A - x_G < 0, up to 4 % for x_A - x_G > 0",
          "A lands with x_A - x_G > 0, C with < 0, and T_c/T(A) > T_c/T(C)", _overstriding,
          bool),
    Claim("narrowing_near_Us", f"the stable region narrows at about E0 = {E0_NARROW:g} J "
          "(near U_s)", "Sect. 4.2, Fig. 8", "narrow stable K_v range at E0 = 500 J",
          f"stable K_v range at {E0_NARROW:g} J around B (walked by {KV_STEP:g} m) narrower "
          f"than {KV_WINDOW:g} m, half the K_v span of C-A at 1000 J",
          _narrowing, lambda w: w < KV_WINDOW),
    Claim("stable_below_Us", "stable operation for a target energy E0 < U_s",
          "Sect. 4.2, Fig. 8", "possible", f"a stable orbit on B's E0 branch (grid "
          f"{E0_STEP:g} J down to {E0_LOW:g} J, then walked by {E0_PROBE_STEP:g} J while "
          f"Newton converges) with E0 < U_s", _below_us, lambda v: v is not None),
    Claim("apex_linear_in_E0", "the apex height z_A,max is approximately linear in E0 for "
          "E0 > U_s", "Sect. 4.2, Fig. 9a", "approximately linear",
          f"B's branch at E0 = {APEX_WINDOW[0]:g}-{APEX_WINDOW[1]:g} J: largest deviation "
          "from the least-squares line <= 5 % of the apex range", _apex_linear,
          lambda v: v <= 0.05),
)


def score(ev: Evidence, claims: Sequence[Claim] = CLAIMS) -> Score:
    out = []
    for c in claims:
        m = c.measure(ev)
        if m is None:
            out.append(ClaimResult(c.id, c.claim, c.source, c.paper, c.rule,
                                   "not measured (no orbit)", None, ClaimStatus.NOT_MEASURED))
            continue
        ok = bool(c.passes(m.value))
        out.append(ClaimResult(c.id, c.claim, c.source, c.paper, c.rule, m.text,
                               _plain(m.value),
                               ClaimStatus.PASSED if ok else ClaimStatus.FAILED))
    return Score(tuple(out), ev)


def _plain(v):
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, float, np.floating)):
        return float(v)
    return v


def paper_check(params: Params, *, finder: Finder = default_finder, points: bool = True,
                progress: Callable[[str], None] | None = None) -> Score:
    """Gather the evidence at ``params`` and score every claim."""
    return score(gather(params, finder=finder, points=points, progress=progress))
