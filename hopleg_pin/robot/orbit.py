"""Periodic gaits of a walker by shooting on the strike section, with the step map's
multipliers from the variational equations and saltation matrices.

The section is the strike just *before* its impact, in the gauge that puts the stance
contact at the origin (:meth:`.model.RigidModel.gauge`): the unknowns are all state
components but the two translation coordinates, which the gauge computes from the others,
and the ``section_coordinate``, solved from the strike contact's height h = 0.
One period is the reset (plastic impact and relabelling) followed by the stance up to the
next strike, so the return map is one step with the legs relabelled. Its Jacobian is

    DP = [(I - f h_x^T / h_x f) M_inner G0]_(unknowns, :) E,

E = d x0 / d u (the gauge's translation follows the angles), and its nonzero eigenvalues
are the step's multipliers. The full-state monodromy ``M = M_inner S0`` is also analysed by
:func:`..analysis.floquet` with its trivial multipliers named: the time shift, the
translation along the ground, and the zeros of the impact (the strike contact stops: two
velocity components) and of the gauge (a translation normal to the ground only shifts the
strike in time).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from ..analysis import (FloquetResult, SectionProblem, ShootingStatus, SimulationFailed,
                        floquet, match_multipliers, newton_solve, spectral_radius)
from ..hybrid.engine import HybridRun, RunStatus, central_differences, run_hybrid
from .description import RobotParams
from .runner import PHASES_PER_STEP, RunnerMode, RunnerSystem
from .walker import STANCE, WalkerSystem, default_scale

__all__ = ["WalkerOrbitProblem", "RunnerOrbitProblem", "WalkerOrbitResult", "find_gait",
           "section_multipliers", "nontrivial_of", "system_for", "orbit_problem"]


def system_for(params: RobotParams) -> WalkerSystem:
    """The hybrid system of a description's shape."""
    return RunnerSystem(params) if params.model.shape == "runner" else WalkerSystem(params)


def orbit_problem(params, steps: int = 1) -> "WalkerOrbitProblem":
    """The section problem of a description (or of its system)."""
    system = params if isinstance(params, WalkerSystem) else system_for(params)
    cls = RunnerOrbitProblem if isinstance(system, RunnerSystem) else WalkerOrbitProblem
    return cls(system, steps)

#: multipliers of the section map below this modulus are the section's zeros (the impact
#: stops the strike contact; the section fixes the strike's height): |mu| ~ 1e-12 there,
#: while a physical multiplier of a gait is rarely below 1e-6
ZERO_TOL = 1e-7


class WalkerOrbitProblem(SectionProblem):
    """The section map of one parameter set and its derivatives (the robot's side of
    :class:`~hopleg_pin.analysis.SectionProblem`, where the law of M and DP lives)."""

    system_class = WalkerSystem
    #: the phases one step may have, each up to ``limits.max_step_time``
    phases_per_step = 1

    def __init__(self, params: RobotParams | WalkerSystem, steps: int = 1):
        if not (isinstance(steps, int) and steps >= 1):
            raise ValueError(f"steps: got {steps!r}; allowed: a whole number >= 1")
        #: steps of the return map: 1 for a period-one gait, 2 after a period doubling
        self.steps = steps
        self.system = params if isinstance(params, self.system_class) else \
            self.system_class(params)
        self.params = self.system.params
        self.body = self.system.body
        n = self.system.state_dim
        fixed = self._fixed()
        self.unknowns = self.rows = np.array([i for i in range(n) if i not in fixed])
        self.scale = default_scale(self.body)[self.unknowns]
        lim = self.params.limits
        self.rtol, self.atol = lim.rtol, lim.atol
        self.t_max = steps * self.phases_per_step * lim.max_step_time
        self._last = None
        self._q_solved = None          # warm start of the solved coordinate

    def _fixed(self) -> set:
        """The state components the chart computes: the translations are fixed by the
        gauge, and one coordinate by the strike's height h = 0 (else a start off the
        section, whose strike contact then becomes the stance contact off the ground, maps
        back with multiplier -1)."""
        self.solved = self.body.index[self.params.model.section_coordinate]
        return set(self.body.trans) | {self.solved}

    # ------------------------------------------------------------------ the chart
    def state_of(self, u) -> np.ndarray:
        """The pre-strike state of the unknowns: the solved coordinate puts the strike
        contact on the ground (Newton from the last value: the root the walk follows, not
        the mid-swing crossing), then the gauge puts the stance contact at the origin."""
        x = np.zeros(self.system.state_dim)
        x[self.unknowns] = u
        x[self.solved] = 0.0 if self._q_solved is None else self._q_solved
        i = self.solved
        for _ in range(50):
            xg = self.body.gauge(x)
            h = self.system.strike_height(xg)
            if abs(h) < 1e-15:
                break
            e = 1e-7
            xp = x.copy()
            xp[i] += e
            dh = (self.system.strike_height(self.body.gauge(xp)) - h) / e
            if dh == 0.0 or not np.isfinite(dh):
                raise SimulationFailed(f"the section chart: the strike height does not depend "
                                       f"on {self.params.model.section_coordinate!r} here")
            x[i] -= h / dh
        else:
            raise SimulationFailed("the section chart: no strike configuration found from "
                                   "the unknowns")
        self._q_solved = float(x[i])
        return self.body.gauge(x)

    def unknowns_of(self, x) -> np.ndarray:
        x = np.asarray(self.body.gauge(x), dtype=float)
        self._q_solved = float(x[self.solved])
        return x[self.unknowns].copy()

    def chart_jacobian(self, u) -> np.ndarray:
        """E = d state_of(u) / du (n x k)."""
        keep = self._q_solved
        E = central_differences(self.state_of, np.asarray(u, dtype=float))
        self._q_solved = keep
        return E

    # ------------------------------------------------------------------ the hooks
    def start(self, x0):
        return STANCE, self.system.reset(x0)

    def reset_jacobian(self, x0) -> np.ndarray:
        return self.system.reset_jacobian(x0)

    def field_before(self, x) -> np.ndarray:
        return self.system.rhs(x)

    def field_after(self, key, x_plus) -> np.ndarray:
        return self.system.rhs(x_plus)

    def section_normal(self, x) -> np.ndarray:
        return self.system.section_normal(x)

    def run_period(self, key, x_plus, variational: bool) -> HybridRun:
        """From just after the strike's reset up to the ``steps``-th strike (stopped there;
        the returned event's x_minus is the next pre-strike state; the strikes in between
        enter the monodromy with their saltation matrices)."""
        count = [0]

        def stop(e):
            count[0] += 1
            return count[0] >= self.steps
        return run_hybrid(self.system, key, x_plus, stop=stop, t_max=self.t_max,
                          rtol=self.rtol, atol=self.atol, variational=variational)

    def step_runs(self, run: HybridRun) -> list:
        """The run cut into its steps: [(post-strike state, one-step run)]."""
        return [(arc.x[0], HybridRun(run.status, [arc], [ev]))
                for arc, ev in zip(run.arcs, run.events)]

    def ended(self, run: HybridRun) -> bool:
        return (run.status == RunStatus.COMPLETED and bool(run.events) and
                run.events[-1].name == self.params.model.section)

    def fd_section_jacobian(self, u, eps: float = 1e-6) -> np.ndarray:
        """Central differences of the whole section map (the independent check)."""
        u = np.asarray(u, dtype=float)
        return central_differences(lambda v: self.plain_residual(v) + v, u,
                                   eps * np.maximum(np.abs(u), self.scale))

    def floquet(self, M, x0) -> FloquetResult:
        # the time shift: the field in which the section event is met
        return floquet(M, (("time shift", self.field_before(x0)),
                           ("symmetry", self.body.symmetry_vector())),
                       n_zero=None, tol=1e-5, angle_tol=1e-3, zero_tol=1e-6)


class RunnerOrbitProblem(WalkerOrbitProblem):
    """The runner's section: the strike contact's touchdown just before its impact, in the
    gauge that puts the strike contact at the origin (on the ground, so h = 0 holds by the
    chart): the unknowns are all state components but the two translations. One period is
    the touchdown's reset (impact, relabelling) and the run through stance, lift-off and
    flight (and any other events) to the next touchdown of the strike contact."""

    system_class = RunnerSystem
    phases_per_step = PHASES_PER_STEP

    def __init__(self, params, steps: int = 1):
        super().__init__(params, steps)
        self.strike = self.body.strike
        self._before = None            # the mode the section event is met in (last run)

    def _fixed(self) -> set:
        return set(self.body.trans)    # the strike contact at the origin is on the ground

    def state_of(self, u) -> np.ndarray:
        x = np.zeros(self.system.state_dim)
        x[self.unknowns] = u
        return self.body.gauge(x, self.strike)

    def unknowns_of(self, x) -> np.ndarray:
        return np.asarray(self.body.gauge(x, self.strike), dtype=float)[self.unknowns].copy()

    def chart_jacobian(self, u) -> np.ndarray:
        return central_differences(self.state_of, np.asarray(u, dtype=float))

    def start(self, x0):
        x_plus = self.system.reset(x0)
        return self.system.stance_key(x_plus), x_plus

    def _before_key(self, x):
        return self._before if self._before is not None else self.system.flight_key(x)

    def field_before(self, x) -> np.ndarray:
        return self.system.mode_rhs(x, self._before_key(x))

    def field_after(self, key, x_plus) -> np.ndarray:
        return self.system.mode_rhs(x_plus, RunnerMode(*key))

    def run_period(self, key, x_plus, variational: bool) -> HybridRun:
        section = self.params.model.section
        count = [0]

        def stop(e):
            if e.name != section:
                return False
            count[0] += 1
            return count[0] >= self.steps
        run = run_hybrid(self.system, key, x_plus, stop=stop, t_max=self.t_max,
                         rtol=self.rtol, atol=self.atol, variational=variational)
        if run.events and run.events[-1].name == section:
            self._before = RunnerMode(*run.events[-1].mode_before)
        return run

    def step_runs(self, run: HybridRun) -> list:
        """The run cut into its steps at the section events: [(post-touchdown state, the
        step's run)]."""
        out, arcs, evs = [], [], []
        start = run.arcs[0].x[0]
        for k, arc in enumerate(run.arcs):
            arcs.append(arc)
            if k < len(run.events):
                evs.append(run.events[k])
                if run.events[k].name == self.params.model.section:
                    out.append((start, HybridRun(run.status, arcs, evs)))
                    start, arcs, evs = run.events[k].x_plus, [], []
        return out


@dataclass(frozen=True)
class WalkerOrbitResult:
    """A shooting solve of a gait and, if converged, its multipliers and step record."""

    status: ShootingStatus
    converged: bool
    residual_norm: float
    iterations: int
    touchdown_state: np.ndarray          # pre-strike [q, v] in the stance-at-origin gauge
    section_multipliers: np.ndarray | None = None   # eigenvalues of DP
    nontrivial: np.ndarray | None = None            # of DP, its zeros removed
    floquet: FloquetResult | None = None
    step: dict | None = None
    fd_multipliers: np.ndarray | None = None
    fd_multiplier_max_abs_diff: float | None = None
    message: str = ""
    params: RobotParams | None = field(default=None, repr=False)

    @property
    def spectral_radius(self) -> float | None:
        return None if self.nontrivial is None else spectral_radius(self.nontrivial)

    @property
    def stable(self) -> bool | None:
        r = self.spectral_radius
        return None if r is None else r < 1.0


def _sorted(z):
    z = np.asarray(z, dtype=complex)
    return z[np.argsort(-np.abs(z), kind="stable")]


def section_multipliers(DP) -> np.ndarray:
    """The eigenvalues of the section map's Jacobian, by decreasing modulus."""
    return _sorted(np.linalg.eigvals(DP))


def nontrivial_of(sec) -> np.ndarray:
    """The return map's multipliers: the section's, without its zeros (``ZERO_TOL``)."""
    return sec[np.abs(sec) > ZERO_TOL]


def find_gait(params: RobotParams | WalkerSystem, guess, *, tol: float = 1e-10,
              max_iter: int = 30, check_fd: bool = False, analyse: bool = True,
              steps: int = 1) -> WalkerOrbitResult:
    """Newton shooting from ``guess`` (a pre-strike state, 2 nq numbers, or the unknowns);
    ``steps``: the return map's steps (2: a period-two gait)."""
    from .indicators import indicator_function
    prob = orbit_problem(params, steps)
    step_record = indicator_function(prob.params.model.indicators, prob.params.source)
    g = np.asarray(guess, dtype=float)
    u0 = prob.unknowns_of(g) if g.size == prob.system.state_dim else g
    sol = newton_solve(prob.residual, u0, jacobian=prob.jacobian, scale=prob.scale, tol=tol,
                       max_iter=max_iter)
    ok = sol.status == ShootingStatus.CONVERGED
    try:
        x0 = prob.state_of(sol.u)
    except SimulationFailed as e:
        # Newton's last iterate has no strike configuration: no state to report
        return WalkerOrbitResult(ShootingStatus.SIMULATION_FAILED, False,
                                 float(sol.residual_norm), sol.iterations, np.zeros(0),
                                 message=f"{sol.message}; {e}", params=prob.params)
    res = WalkerOrbitResult(sol.status, ok, float(sol.residual_norm), sol.iterations, x0,
                            message=sol.message, params=prob.params)
    if not (ok and analyse):
        return res
    M, DP, run = prob.cached_monodromy(sol.u)
    sec = section_multipliers(DP)
    extra = {}
    if check_fd:
        fd = _sorted(np.linalg.eigvals(prob.fd_section_jacobian(sol.u)))
        extra = dict(fd_multipliers=fd, fd_multiplier_max_abs_diff=match_multipliers(sec, fd))
    return dataclasses.replace(res, section_multipliers=sec,
                               nontrivial=nontrivial_of(sec),
                               floquet=prob.floquet(M, x0),
                               step=_joined([step_record(prob.system, r, xp)
                                             for xp, r in prob.step_runs(run)]), **extra)


def _joined(records: list) -> dict:
    """One step's record, or for a multi-step return map the map's: its ``period`` and
    energies summed, ``speed`` the distance over the time, ``step_length`` the mean, the
    lowest heights and forces; each step's own record under ``steps``."""
    if len(records) == 1:
        return records[0]
    total = {k: sum(r[k] for r in records) for k in (
        "period", "energy_lost_at_impact", "potential_energy_released", "energy_drift")}
    length = sum(r["step_length"] for r in records)
    return dict(records[0], **total, step_length=length / len(records),
                speed=length / total["period"],
                min_strike_height=min(r["min_strike_height"] for r in records),
                min_normal_force=min(r["min_normal_force"] for r in records), steps=records)
