"""Relative periodic orbits of the leg: shooting on the touchdown section, monodromy with
saltation matrices, Floquet multipliers, indicators.

The section is Sigma_F2G just *before* the impact (zA = 0, descending). The x-symmetry fixes
xA = 0, so the unknowns are the other ten numbers of the pre-impact state

    u = [xA', zA', th1, th12, th23, thr, th1', th12', th23', thr']

and the residual (23) is ``u(next touchdown) - u``. (The post-impact state is no section:
the whole stance lies in zA = 0.)

Monodromy over one period, from just before one impact to just before the next
(variational equations + saltation matrices at the impact, every sgn switch and lift-off):

    M = Phi_N S_{N-1} ... S_1 Phi_1 S_F2G,

whose nontrivial eigenvalues are the Floquet multipliers; trivial ones: the time shift
(eigenvector f_F(x0)), the x translation (e_xA), and three zeros (the impact leaves the
tiptoe at rest on the ground). The Jacobian of the section map is
``(I - f h_x^T / h_x f) M`` restricted to the unknowns.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from ..analysis import (FloquetResult, SectionProblem, ShootingResult, ShootingStatus,
                        floquet, match_multipliers, newton_solve)
from ..leg.body.coords import (DTH1, DTH12, DTH23, DTHR, DXA, DZA, NX, TH1, TH12, TH23, THR,
                               XA, ZA)
from ..leg.body.leg import Leg
from ..hybrid.engine import HybridRun, RunStatus, central_differences, run_hybrid
from ..leg.hybrid.held_energy import leg_system
from ..leg.hybrid.simulate import Hop, hops_of_run
from ..leg.params import Params

__all__ = ["UNKNOWNS", "OrbitProblem", "OrbitResult", "find_orbit", "unknowns_of",
           "state_of", "orbit_indicators"]

#: indices of the shooting unknowns in the 12-state [q, v]
UNKNOWNS = np.array([DXA, DZA, TH1, TH12, TH23, THR, DTH1, DTH12, DTH23, DTHR])
#: typical magnitudes of the unknowns (m/s, rad, rad/s) for scaling Newton
SCALE = np.array([1.0, 1.0, 0.3, 0.3, 0.3, 0.3, 3.0, 3.0, 3.0, 3.0])
E_ZA = np.eye(NX)[ZA]
E_XA = np.eye(NX)[XA]


def state_of(u: np.ndarray) -> np.ndarray:
    """Pre-impact state with xA = zA = 0 from the unknowns."""
    x = np.zeros(12)
    x[UNKNOWNS] = u
    return x


def unknowns_of(x: np.ndarray) -> np.ndarray:
    return np.asarray(x, dtype=float)[UNKNOWNS].copy()


class OrbitProblem(SectionProblem):
    """The section map of one parameter set and its derivatives (the leg's side of
    :class:`~hopleg_pin.analysis.SectionProblem`, where the law of M and DP lives)."""

    rows = UNKNOWNS
    scale = SCALE

    def __init__(self, params: Params | Leg):
        leg = params if isinstance(params, Leg) else Leg(params)
        self.leg = leg
        self.params = leg.params
        # the 12-state leg, or with a held law energy the 13-state [x, E_h]
        self.system = leg_system(leg)
        lim = self.params.limits
        self.rtol, self.atol = lim.rtol, lim.atol
        self.t_max = lim.max_flight_time + lim.max_stance_time
        self._last: tuple | None = None   # (u, M, DP, run) of the last monodromy
        # E = d x0 / du: the unknowns are state components (xA = zA = 0 on the section);
        # a held energy E_h is reset by the impact, so x0's E_h is no unknown
        self._E = np.eye(self.system.state_dim)[:, UNKNOWNS]

    # ------------------------------------------------------------------ the hooks
    def state_of(self, u: np.ndarray) -> np.ndarray:
        return self.system.engine_state(state_of(u))

    def unknowns_of(self, x: np.ndarray) -> np.ndarray:
        return unknowns_of(x)

    def chart_jacobian(self, u) -> np.ndarray:
        return self._E

    def start(self, x0):
        s = self.system
        x0 = s.engine_state(x0)
        return s.stance_after_impact(x0), s.impact(x0)

    def reset_jacobian(self, x0) -> np.ndarray:
        return self.impact_jacobian(x0)

    def field_before(self, x) -> np.ndarray:
        return self.system.flight_rhs(x)

    def field_after(self, key, x_plus) -> np.ndarray:
        return self.system.mode(key).rhs(x_plus)

    def section_normal(self, x) -> np.ndarray:
        return self.system.section_normal(x)

    def run_period(self, key, x_plus, variational: bool) -> HybridRun:
        """From just after the impact: stance, flight, up to the next touchdown (stopped
        there with the impact not yet applied to the returned x_minus)."""
        return run_hybrid(self.system, key, x_plus, stop=lambda e: e.name == "touchdown",
                          t_max=self.t_max, rtol=self.rtol, atol=self.atol,
                          variational=variational)

    def ended(self, run: HybridRun) -> bool:
        return self._ok(run)

    def _ok(self, run: HybridRun) -> bool:
        return run.status == RunStatus.COMPLETED and run.events[-1].name == "touchdown"

    # ------------------------------------------------------------------ monodromy
    def impact_jacobian(self, x: np.ndarray) -> np.ndarray:
        """d(x+)/d(x-) of the impact map (16)."""
        return self.system.impact_jacobian(x)

    def fd_section_jacobian(self, u: np.ndarray, eps: float = 1e-5) -> np.ndarray:
        """Central finite differences of the whole hybrid section map (independent check).

        ``eps`` is relative to max(|u|, SCALE). The integration's own error (rtol 1e-10)
        makes steps of 1e-6 noisy (~1e-5 in the multipliers of cases A and B), steps of
        3e-5 carry O(eps^2) truncation of ~2e-5 on orbits with large multipliers; 1e-5
        keeps both below ~3e-6 on every cached orbit (scripts/bench_orbit.py prints it).
        """
        def f(v):
            return self.plain_residual(v) + v
        return central_differences(f, u, eps * np.maximum(np.abs(u), SCALE))

    def floquet(self, M: np.ndarray, x0: np.ndarray) -> FloquetResult:
        # the symmetry: translation along the ground (flat: e_xA)
        s = self.system
        t = s.ground.tangent
        sym = np.zeros(s.state_dim)
        sym[:NX] = t[0] * E_XA + t[1] * E_ZA
        # three zeros of the impact; a held E_h adds one (the impact resets it)
        return floquet(M, (("time shift", s.flight_rhs(s.engine_state(x0))), ("symmetry", sym)),
                       n_zero=3 + s.state_dim - NX, tol=1e-5, angle_tol=1e-3, zero_tol=1e-7)


def orbit_indicators(h: Hop) -> dict:
    """The indicators of an orbit's hop under the names of ``hopleg orbit --json`` (SI
    units; the wheel's angle range in degrees)."""
    return dict(period=h.period, flight_time=h.flight_time, stance_time=h.stance_time,
                flight_fraction=h.flight_fraction, mean_velocity=h.mean_velocity,
                apex_height=h.apex_height, apex_com_height=h.apex_com_height,
                cmske=h.cmske, cmske_ratio=h.cmske_ratio,
                theta_r_range_deg=math.degrees(h.theta_r_max - h.theta_r_min),
                theta_r_min=h.theta_r_min, theta_r_max=h.theta_r_max,
                min_ankle_height=h.min_ankle_height, toe_ahead_of_com=h.toe_ahead_of_com,
                peak_vertical_force=h.peak_vertical_force,
                friction_needed=h.friction_needed, impulse_ratio=h.impulse_ratio,
                stance_force_ratio_max=h.stance_force_ratio_max,
                pull_duration=h.pull_duration, min_vertical_force=h.min_vertical_force,
                energy_before_impact=h.energy_before_impact,
                effective_mass=h.effective_mass,
                impact_slipped=h.impact_slipped, slip_time=h.slip_time,
                slip_distance=h.slip_distance, heel_impacts=list(h.heel_impacts),
                heel_liftoffs=list(h.heel_liftoffs), heel_time=h.heel_time,
                heel_impact_loss=h.heel_impact_loss)


@dataclass(frozen=True)
class OrbitResult:
    """A shooting solve and, if converged, the orbit's stability and indicators."""

    status: ShootingStatus                 # str-valued enum: .value is the JSON string
    converged: bool
    residual_norm: float
    iterations: int
    touchdown_state: np.ndarray           # pre-impact [q, v], xA = 0 (paper coordinates)
    floquet: FloquetResult | None = None
    section_multipliers: np.ndarray | None = None  # eigenvalues of the section map DP
    hop: Hop | None = None
    fd_multipliers: np.ndarray | None = None
    fd_multiplier_max_abs_diff: float | None = None
    message: str = ""
    trace: tuple = ()
    params: Params | None = field(default=None, repr=False)

    @property
    def stable(self) -> bool | None:
        return None if self.floquet is None else self.floquet.stable

    @property
    def spectral_radius(self) -> float | None:
        return None if self.floquet is None else self.floquet.spectral_radius


def find_orbit(params: Params | Leg, guess: np.ndarray, *, tol: float = 1e-9,
               max_iter: int = 30, check_fd: bool = False,
               analyse: bool = True) -> OrbitResult:
    """Newton shooting from ``guess`` (a pre-impact touchdown state, 12 numbers, or the 10
    unknowns); with ``analyse`` the converged orbit gets multipliers and indicators."""
    prob = OrbitProblem(params)
    g = np.asarray(guess, dtype=float)
    u0 = unknowns_of(g) if g.size == 12 else g
    # one variational period gives the residual, the Jacobian and, once converged, the
    # multipliers and indicators: a converged guess costs a single period
    sol: ShootingResult = newton_solve(prob.residual, u0, jacobian=prob.jacobian, scale=SCALE,
                                       tol=tol, max_iter=max_iter)
    converged = sol.status == ShootingStatus.CONVERGED
    x0 = state_of(sol.u)
    res = OrbitResult(status=sol.status, converged=converged,
                      residual_norm=float(sol.residual_norm), iterations=sol.iterations,
                      touchdown_state=x0, message=sol.message, trace=tuple(sol.trace),
                      params=prob.params)
    if not (converged and analyse):
        return res
    M, DP, run = prob.cached_monodromy(sol.u)
    fl = prob.floquet(M, x0)
    sec = np.linalg.eigvals(DP)
    sec = sec[np.argsort(-np.abs(sec))]
    hops, _ = hops_of_run(prob.system, run, x0)
    hop = hops[0] if hops else None
    extra = {}
    if check_fd:
        DPfd = prob.fd_section_jacobian(sol.u)
        fd = np.linalg.eigvals(DPfd)
        fd = fd[np.argsort(-np.abs(fd))]
        extra = dict(fd_multipliers=fd, fd_multiplier_max_abs_diff=match_multipliers(sec, fd))
    return dataclasses.replace(res, floquet=fl, section_multipliers=sec, hop=hop, **extra)
