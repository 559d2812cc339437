"""A small hybrid-system integrator that knows nothing about legs.

A hybrid system is a set of modes (smooth vector fields) joined by transitions. Each
transition holds a typed :class:`Guard` (scalar function with a crossing direction), the
mode it leads to and its reset map with the reset Jacobian. The mode is explicit state.

The integrator steps scipy's ``DOP853`` itself (not ``solve_ivp``) so that events are under
its control: a guard that sits at zero right after a reset is *disarmed* until it has left
zero, so the same guard never fires again at once, and a guard crossing is located on the
step's dense output with Brent's method. In the step where a disarmed guard leaves zero, the
dense output is sampled to see which way it left (back toward the side it fired from: a
Filippov sliding mode, status ``sliding``) and whether it came back across within that
same step (a short excursion, e.g. a toe that slides back and sticks again, located like
any crossing). A mode without a solution (:class:`ModeInconsistent`, e.g. Painleve's
paradox of a sliding contact) ends the run with status ``inconsistent``.

Guards that cross at the same instant (e.g. a sgn switch coinciding with lift-off) are all
handled: the earliest fires (ties: the mode's transition order); the others are listed in
the event's ``coincident`` and, if the new mode has a guard of the same name that is still
at zero (or already across), it fires at once at the same time (a zero-length arc), before
any integration. A coincident guard the new mode does not have stays listed in the record,
so nothing is dropped silently.

A transition may name its event by the mode it leads to (``Transition.name_of``): a sgn
switch of a stance whose new mode releases the contact is recorded as that contact's
'liftoff', with the guard that fired in ``EventRecord.guard`` (its h_x, the old mode's f-
and the new mode's f+ make the saltation matrix, as for any event).

With ``variational=True`` each arc also integrates the first variational equation
``Phi' = f_x Phi, Phi(t_start) = I``; the arc's ``phi`` is its state transition matrix, and
each :class:`EventRecord` carries what a saltation matrix needs (f-, f+, g_x, h_x).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum
from typing import Callable, Hashable, Protocol, Sequence

import numpy as np
from scipy.integrate import DOP853
from scipy.optimize import brentq

__all__ = ["Guard", "Transition", "Mode", "HybridSystem", "Arc", "EventRecord", "RunStatus",
           "ModeInconsistent",
           "HybridRun", "run_hybrid", "central_differences"]

Vector = np.ndarray


@dataclass(frozen=True)
class Guard:
    """A switching surface h(x) = 0 crossed in a given direction.

    ``direction`` = -1 fires when h goes from positive to negative, +1 from negative to
    positive, 0 either way. ``grad`` returns h_x (None: the analysis differentiates h
    numerically).
    """

    name: str
    fn: Callable[[Vector], float]
    direction: int
    grad: Callable[[Vector], Vector] | None = None
    #: the guard is armed by a condition (None: always): a crossing where ``when`` is false
    #: at the crossing point is no event (a walker's swing foot passing through the ground at
    #: mid-swing, which the compass-gait model ignores)
    when: Callable[[Vector], bool] | None = None

    def __post_init__(self):
        if self.direction not in (-1, 0, 1):
            raise ValueError(f"Guard {self.name!r}: direction {self.direction!r}; "
                             f"allowed: -1, 0, +1")

    def __call__(self, x: Vector) -> float:
        return self.fn(x)

    def crossed(self, h_old: float, h_new: float) -> bool:
        if self.direction < 0:
            return h_old > 0.0 >= h_new
        if self.direction > 0:
            return h_old < 0.0 <= h_new
        return (h_old > 0.0 >= h_new) or (h_old < 0.0 <= h_new)


def _identity(x: Vector) -> Vector:
    return x


@dataclass(frozen=True)
class Transition:
    """Guard + target mode + reset. ``target(x_minus)`` gives the next mode's key; a
    transition with ``status`` set ends the run with that status instead (a fall)."""

    guard: Guard
    target: Callable[[Vector], Hashable] | None = None
    reset: Callable[[Vector], Vector] = _identity
    reset_jacobian: Callable[[Vector], np.ndarray] | None = None  # None: identity
    status: "RunStatus | None" = None
    #: names the event by the mode it leads to (None: the guard's name), e.g. a sgn switch
    #: whose new mode releases a contact is that contact's lift-off; the record keeps the
    #: guard that fired in ``EventRecord.guard`` (its h_x is the saltation's)
    name_of: Callable[[Hashable], str] | None = None


class Mode(Protocol):
    """One smooth phase of the hybrid system."""

    key: Hashable
    transitions: Sequence[Transition]
    max_duration: float  # s; staying longer ends the run with ``timeout_status``
    timeout_status: "RunStatus"

    def rhs(self, x: Vector) -> Vector: ...

    def jacobian(self, x: Vector) -> np.ndarray: ...


class HybridSystem(Protocol):
    def mode(self, key: Hashable) -> Mode: ...


class RunStatus(str, Enum):
    """How a hybrid run ended."""

    COMPLETED = "completed"            # the stop rule was met
    FELL = "fell"                      # a fall guard fired
    NO_TOUCHDOWN = "no_touchdown"      # flight lasted longer than its bound
    NO_LIFTOFF = "no_liftoff"          # stance lasted longer than its bound
    NON_FINITE = "non_finite"          # the state became NaN or infinite
    TIME_LIMIT = "time_limit"          # t_max reached
    INTEGRATOR_FAILED = "integrator_failed"
    SLIDING = "sliding"                # a Filippov sliding mode the system does not model
    INCONSISTENT = "inconsistent"      # a mode with no solution (Painleve's paradox of friction)
    HEEL_ONLY = "heel_only"            # a foot on its heel alone, which a runner does not model


class ModeInconsistent(np.linalg.LinAlgError):
    """A mode's vector field or reset has no solution at a state (e.g. the sliding contact of
    Painleve's paradox: the normal force would have to be negative to keep the contact);
    raised by a system's callables, it ends the run with :attr:`RunStatus.INCONSISTENT`."""

    status = RunStatus.INCONSISTENT


@dataclass
class Arc:
    """One smooth piece of a run: mode, step times and states, dense interpolants."""

    mode: Hashable
    t: np.ndarray
    x: np.ndarray                              # (len(t), n)
    interpolants: list = field(repr=False, default_factory=list)
    phi: np.ndarray | None = None              # state transition matrix over the arc

    @property
    def t_start(self) -> float:
        return float(self.t[0])

    @property
    def t_end(self) -> float:
        return float(self.t[-1])

    def sample(self, times: np.ndarray, n: int) -> np.ndarray:
        """States at ``times`` (within the arc) from the dense output, first n components."""
        out = np.empty((len(times), n))
        k = 0
        for i, ti in enumerate(times):
            while k < len(self.interpolants) - 1 and ti > self.interpolants[k].t_max:
                k += 1
            out[i] = self.interpolants[k](ti)[:n] if self.interpolants else self.x[-1, :n]
        return out


@dataclass(frozen=True)
class EventRecord:
    """A transition that fired: where, what it did, and its saltation ingredients."""

    name: str
    t: float
    mode_before: Hashable
    mode_after: Hashable | None
    x_minus: np.ndarray
    x_plus: np.ndarray
    f_minus: np.ndarray | None = None
    f_plus: np.ndarray | None = None
    g_x: np.ndarray | None = None
    h_x: np.ndarray | None = None
    #: other guards of mode_before that crossed at the same instant (they fire next, at the
    #: same t, if the new mode has them; else they are only reported here)
    coincident: tuple[str, ...] = ()
    #: the guard that fired where the event is named otherwise (``Transition.name_of``; None:
    #: the guard is ``name``): h_x is that guard's gradient
    guard: str | None = None

    @property
    def label(self) -> str:
        """The event's name, with the guard that fired where it differs ('liftoff@switch_th23'):
        what an event signature lists, so that a lift-off at a switch and one at the
        crossing of the normal force are different events."""
        return self.name if self.guard is None else f"{self.name}@{self.guard}"


@dataclass
class HybridRun:
    status: RunStatus
    arcs: list[Arc]
    events: list[EventRecord]
    message: str = ""

    @property
    def t_end(self) -> float:
        return self.arcs[-1].t_end if self.arcs else 0.0

    @property
    def x_end(self) -> np.ndarray:
        """The final state: after the reset when the run stopped on an event."""
        if self.events and self.events[-1].t >= self.arcs[-1].t_end and \
                self.events[-1].mode_after is not None:
            return self.events[-1].x_plus
        return self.arcs[-1].x[-1]

    @property
    def mode_end(self) -> Hashable:
        return self.events[-1].mode_after if self.events else self.arcs[0].mode


def central_differences(fn: Callable[[Vector], np.ndarray | float], x: Vector,
                        steps: np.ndarray | None = None) -> np.ndarray:
    """Central-difference Jacobian of ``fn`` at ``x`` (columns d fn / d x_i); the step for
    x_i is ``steps[i]``, by default 1e-6 max(1, |x_i|). A scalar ``fn`` gives one row."""
    x = np.asarray(x, dtype=float)
    h = 1e-6 * np.maximum(np.abs(x), 1.0) if steps is None else np.broadcast_to(steps, x.shape)
    cols = []
    for i in range(x.size):
        xp, xm = x.copy(), x.copy()
        xp[i] += h[i]
        xm[i] -= h[i]
        cols.append((np.atleast_1d(fn(xp)) - np.atleast_1d(fn(xm))) / (2 * h[i]))
    return np.column_stack(cols)


def _state_dense_output(solver: DOP853, rhs: Callable, n: int):
    """DOP853's dense output of the last step restricted to the first n components.

    In a variational run the state ODE does not depend on Phi, so the three extra stages of
    DOP853's interpolant can be evaluated with the n-dimensional right-hand side instead of
    the (n + n^2)-dimensional one: the same interpolant of the state, at a fraction of the
    cost. Event steps still take the solver's full dense output (the event's Phi needs it).
    Mirrors scipy's ``DOP853._dense_output_impl`` (checked against it in the tests); falls
    back to it if scipy's internals change.
    """
    try:
        return _build_state_dense(solver, solver.K[:, :n], solver.h_previous,
                                  solver.y_old[:n], solver.t_old, solver.t, solver.y[:n],
                                  solver.f[:n], rhs)
    except (AttributeError, ImportError):
        return solver.dense_output()


def _build_state_dense(solver, K_step, h, y_old, t_old, t, y, f, rhs):
    """The state-only interpolant from one step's stages (see :func:`_state_dense_output`);
    ``solver`` supplies only DOP853's constant tableau."""
    from scipy.integrate._ivp import dop853_coefficients as dc
    from scipy.integrate._ivp.rk import Dop853DenseOutput
    n = K_step.shape[1]
    K = np.empty((solver.K_extended.shape[0], n))
    K[:solver.n_stages + 1] = K_step
    for st, (a, c) in enumerate(zip(solver.A_EXTRA, solver.C_EXTRA),
                                start=solver.n_stages + 1):
        K[st] = rhs(y_old + np.dot(K[:st].T, a[:st]) * h)
    F = np.empty((dc.INTERPOLATOR_POWER, n))
    f_old = K[0]
    dy = y - y_old
    F[0] = dy
    F[1] = h * f_old - dy
    F[2] = 2 * dy - h * (f + f_old)
    F[3:] = h * np.dot(solver.D, K)
    return Dop853DenseOutput(t_old, t, y_old.copy(), F)


class _LazyStateDense:
    """The state-only interpolant of one step, built on first use: a step no event falls
    in needs it only if the run is sampled (a shooting residual never is), and building it
    costs three right-hand-side evaluations. Holds copies of the step's stages."""

    __slots__ = ("t_min", "t_max", "_solver", "_args", "_rhs", "_dense")

    def __init__(self, solver: DOP853, rhs: Callable, n: int):
        self.t_min, self.t_max = solver.t_old, solver.t
        self._solver, self._rhs, self._dense = solver, rhs, None
        self._args = (solver.K[:, :n].copy(), solver.h_previous, solver.y_old[:n].copy(),
                      solver.t_old, solver.t, solver.y[:n].copy(), solver.f[:n].copy())

    def __call__(self, t):
        if self._dense is None:
            self._dense = _build_state_dense(self._solver, *self._args, self._rhs)
        return self._dense(t)


def _lazy_state_dense_output(solver: DOP853, rhs: Callable, n: int):
    try:
        return _LazyStateDense(solver, rhs, n) if hasattr(solver, "A_EXTRA") else \
            solver.dense_output()
    except AttributeError:
        return solver.dense_output()


def _start_only(t0: float, y0: np.ndarray):
    return [t0], [y0], []


def _failure(e: Exception) -> RunStatus:
    """The status of a run whose mode could not be evaluated."""
    return getattr(e, "status", RunStatus.INTEGRATOR_FAILED)


#: a guard within this of zero counts as on its surface (disarmed, or coincident)
_ON_SURFACE = 1e-12


#: where a guard leaving its surface is sampled within the step (fractions of the step):
#: geometric near the start (which way it leaves), uniform after (whether it comes back)
_DEPARTURE_SAMPLES = (1e-6, 1e-4, 1e-2) + tuple(k / 16.0 for k in range(1, 16))


def _departure(g: Guard, dense, n: int, t0: float, t1: float, h1: float):
    """(h at departure, bracket) of a guard on its surface at t0 and off it at t1, from the
    step's dense output: h at the first sample off the surface (its sign says which way the
    guard left), and (ta, ha, tb, hb) around the first return across the surface within the
    step (ha of the departure's sign, hb of the other), or None when there is none."""
    h_dep, last = None, None
    for fr in _DEPARTURE_SAMPLES + (1.0,):
        t = t1 if fr == 1.0 else t0 + fr * (t1 - t0)
        h = h1 if fr == 1.0 else g(dense(t)[:n])
        if abs(h) <= _ON_SURFACE:
            continue
        if h_dep is None:
            h_dep = h
        elif h * h_dep < 0.0:
            return h_dep, (last[0], last[1], t, h)
        last = (t, h)
    return h_dep, None


def _integrate_arc(mode: Mode, t0: float, x0: Vector, t_stop: float, rtol: float,
                   atol: float, variational: bool, max_step: float,
                   just_fired: tuple[str, float] | None = None,
                   pending: tuple[tuple[str, float], ...] = ()):
    """Integrate one mode until a guard fires, the mode's time bound or t_stop.

    Returns (ts, xs, interps, hit, status, message, coincident): ``hit`` = (transition index,
    side) or None; ``coincident`` = ((name, side), ...) of the other guards that crossed at
    the hit's instant. ``pending`` are such guards of the previous mode: one the new mode
    has that is still on its surface (or already across) fires at once.

    ``just_fired`` is (name, side) of the guard whose transition started this arc, side being
    the sign of h before that crossing: if the guard of that name leaves zero back toward
    that side, the new vector field sends the state straight back across the surface (a
    Filippov sliding mode) and the arc ends with SLIDING.
    """
    n = len(x0)
    if variational:
        both = getattr(mode, "rhs_and_jacobian", None)

        def fun(t, y):
            x = y[:n]
            if both is not None:
                f, A = both(x)
            else:
                f, A = mode.rhs(x), mode.jacobian(x)
            return np.concatenate([f, (A @ y[n:].reshape(n, n)).ravel()])
        y0 = np.concatenate([x0, np.eye(n).ravel()])
    else:
        def fun(t, y):
            return mode.rhs(y)
        y0 = np.array(x0, dtype=float)
    t_bound = min(t_stop, t0 + mode.max_duration)
    if variational:
        # step-size control on the state only: Phi rides on the steps the state needs (a huge
        # atol takes its entries out of the error norm); the FD twin checks its accuracy.
        # DOP853's norm is the RMS over all n + n^2 entries, so the state's tolerances are
        # divided by sqrt(n + 1): its error norm is then the plain run's, and the residual
        # of a variational run is the plain residual (not sqrt(13) noisier, which left
        # Newton stalling on jumps of ~1e-7 between neighbouring step sequences)
        k = 1.0 / math.sqrt(n + 1.0)
        atol = np.concatenate([np.full(n, atol * k), np.full(n * n, 1e12)])
        rtol = np.concatenate([np.full(n, rtol * k), np.full(n * n, rtol)])
    guards = [tr.guard for tr in mode.transitions]
    try:
        solver = DOP853(fun, t0, y0, t_bound, rtol=rtol, atol=atol, max_step=max_step)
        h_prev = [g(x0) for g in guards]
    except np.linalg.LinAlgError as e:
        return _start_only(t0, y0) + (None, _failure(e),
                                      f"a guard failed at the start t={t0:.9g} s: {e}", ())
    for i, tr in enumerate(mode.transitions):
        # a failure surface (a fall) already passed at the start: the run is over at once
        if tr.status is not None and tr.guard.direction * h_prev[i] > 0.0:
            return _start_only(t0, y0) + ((i, math.copysign(1.0, -h_prev[i])), None, "",
                                          pending)
    for name, side in pending:
        for i, tr in enumerate(mode.transitions):
            if tr.guard.name == name and (abs(h_prev[i]) <= _ON_SURFACE or
                                          h_prev[i] * side < 0.0):
                rest = tuple(p for p in pending if p[0] != name)
                return _start_only(t0, y0) + ((i, side), None, "", rest)
    armed = [abs(h) > _ON_SURFACE for h in h_prev]
    ts, xs, interps = [t0], [y0], []
    while True:
        try:
            msg = solver.step()
        except np.linalg.LinAlgError as e:
            # a vector field that cannot be evaluated (e.g. a singular holding-torque system
            # of a stuck mode) ends the run with a status, like any integrator failure
            return ts, xs, interps, None, _failure(e), \
                f"right-hand side failed near t={solver.t:.9g} s: {e}", ()
        if solver.status == "failed":
            return ts, xs, interps, None, RunStatus.INTEGRATOR_FAILED, str(msg), ()
        t_new, y_new = solver.t, solver.y
        if not np.all(np.isfinite(y_new)):
            return ts, xs, interps, None, RunStatus.NON_FINITE, \
                f"state not finite at t={t_new}", ()
        dense = None   # built when a guard crossed in this step (else lazily, below)
        # earliest crossing among armed guards in this step
        hit, hit_t, crossings = None, math.inf, []
        try:
            h_new = [g(y_new[:n]) for g in guards]
        except np.linalg.LinAlgError as e:
            return ts, xs, interps, None, _failure(e), \
                f"a guard failed at t={t_new:.9g} s: {e}", ()
        for i, g in enumerate(guards):
            if not armed[i]:
                if abs(h_new[i]) > _ON_SURFACE:
                    # the guard leaves its surface in this step: which way it left, and
                    # whether it came back across within the same step (a short excursion
                    # the step's end alone does not show)
                    if dense is None:
                        dense = solver.dense_output()
                    try:
                        h_dep, bracket = _departure(g, dense, n, ts[-1], t_new, h_new[i])
                    except np.linalg.LinAlgError as e:
                        return ts, xs, interps, None, _failure(e), \
                            f"a guard failed in the step to t={t_new:.9g} s: {e}", ()
                    if just_fired is not None and g.name == just_fired[0] and \
                            h_dep * just_fired[1] > 0.0:
                        # left zero on the side the guard fires toward: the new vector field
                        # sends the state straight back (a Filippov sliding mode)
                        return ts, xs, interps, None, RunStatus.SLIDING, \
                            f"guard {g.name!r} re-crossed right after t={ts[0]:.9g} s " \
                            f"(sliding on its switching surface)", ()
                    armed[i] = True
                    h_prev[i] = h_new[i]
                    if bracket is not None and g.crossed(bracket[1], bracket[3]):
                        ta, ha, tb, _ = bracket
                        try:
                            tc = brentq(lambda s: g(dense(s)[:n]), ta, tb, xtol=1e-15,
                                        rtol=1e-15, maxiter=200)
                        except (ValueError, RuntimeError) as e:
                            return ts, xs, interps, None, RunStatus.INTEGRATOR_FAILED, \
                                f"locating {g.name!r} in [{ta}, {tb}] failed: {e}", ()
                        if g.when is not None and not g.when(dense(tc)[:n]):
                            continue
                        side = math.copysign(1.0, ha)
                        crossings.append((i, tc, side))
                        if tc < hit_t:
                            hit, hit_t, hit_side = i, tc, side
                continue
            if g.crossed(h_prev[i], h_new[i]):
                if dense is None:
                    dense = solver.dense_output()
                try:
                    tc = brentq(lambda s: g(dense(s)[:n]), ts[-1], t_new, xtol=1e-15,
                                rtol=1e-15, maxiter=200)
                except (ValueError, RuntimeError) as e:
                    return ts, xs, interps, None, RunStatus.INTEGRATOR_FAILED, \
                        f"locating {g.name!r} in [{ts[-1]}, {t_new}] failed: {e}", ()
                if g.when is not None and not g.when(dense(tc)[:n]):
                    continue
                side = math.copysign(1.0, h_prev[i])
                crossings.append((i, tc, side))
                if tc < hit_t:
                    hit, hit_t, hit_side = i, tc, side
        if hit is not None:
            y_hit = dense(hit_t)
            ts.append(hit_t)
            xs.append(y_hit)
            interps.append(dense)
            tol_t = 1e-12 * max(1.0, abs(hit_t))
            coincident = tuple(
                (guards[i].name, side) for i, tc, side in crossings
                if i != hit and (tc - hit_t <= tol_t or
                                 abs(guards[i](y_hit[:n])) <= _ON_SURFACE))
            return ts, xs, interps, (hit, hit_side), None, "", coincident
        h_prev = h_new
        ts.append(t_new)
        xs.append(y_new.copy())
        if dense is None:
            dense = _lazy_state_dense_output(solver, mode.rhs, n)
        interps.append(dense)
        if solver.status == "finished":
            if t_new >= t_stop:
                return ts, xs, interps, None, RunStatus.TIME_LIMIT, "", ()
            return ts, xs, interps, None, mode.timeout_status, \
                f"mode {mode.key!r} lasted longer than {mode.max_duration} s", ()


def run_hybrid(system: HybridSystem, mode_key: Hashable, x0: Vector, *, t0: float = 0.0,
               t_max: float = math.inf, stop: Callable[[EventRecord], bool] | None = None,
               rtol: float = 1e-10, atol: float = 1e-10, variational: bool = False,
               max_step: float = math.inf, max_events: int = 100000) -> HybridRun:
    """Run from ``(mode_key, x0)`` until ``stop(event)`` is true, a failure, or ``t_max``.

    Returns a :class:`HybridRun`; failures are statuses, never exceptions.
    """
    n = len(x0)
    arcs: list[Arc] = []
    events: list[EventRecord] = []
    t, x, key = t0, np.array(x0, dtype=float), mode_key
    fired, pending = None, ()
    while len(events) < max_events:
        mode = system.mode(key)
        ts, ys, interps, hit, status, msg, pending = _integrate_arc(
            mode, t, x, t_max, rtol, atol, variational, max_step,
            fired, pending)
        Y = np.array(ys)
        arc = Arc(mode=key, t=np.array(ts), x=Y[:, :n], interpolants=interps)
        if variational:
            arc.phi = Y[-1, n:].reshape(n, n)
        arcs.append(arc)
        if status is not None:
            return HybridRun(status, arcs, events, msg)
        hit, side = hit
        tr = mode.transitions[hit]
        # only a switch without reset can slide: after a reset (an impact) going back is normal
        fired = (tr.guard.name, side) if tr.reset is _identity else None
        x_minus = Y[-1, :n].copy()
        t = float(ts[-1])
        coincident = tuple(name for name, _ in pending)
        if tr.status is not None:
            events.append(EventRecord(tr.guard.name, t, key, None, x_minus, x_minus,
                                      coincident=coincident))
            return HybridRun(tr.status, arcs, events, f"{tr.guard.name} at t={t:.6g} s")
        try:
            x_plus = np.asarray(tr.reset(x_minus), dtype=float)
            new_key = tr.target(x_minus)
            rec_kw = {}
            if variational:
                new_mode = system.mode(new_key)
                g = tr.guard
                rec_kw = dict(
                    f_minus=mode.rhs(x_minus), f_plus=new_mode.rhs(x_plus),
                    g_x=(np.eye(n) if tr.reset_jacobian is None
                         else tr.reset_jacobian(x_minus)),
                    h_x=(g.grad(x_minus) if g.grad is not None
                         else central_differences(g.fn, x_minus)[0]))
        except np.linalg.LinAlgError as e:
            events.append(EventRecord(tr.guard.name, t, key, None, x_minus, x_minus,
                                      coincident=coincident))
            return HybridRun(_failure(e), arcs, events,
                             f"{tr.guard.name} at t={t:.9g} s: {e}")
        name = (tr.name_of(new_key) if tr.name_of is not None else None) or tr.guard.name
        ev = EventRecord(name, t, key, new_key, x_minus, x_plus, coincident=coincident,
                         guard=None if name == tr.guard.name else tr.guard.name, **rec_kw)
        events.append(ev)
        x, key = x_plus, new_key
        if stop is not None and stop(ev):
            return HybridRun(RunStatus.COMPLETED, arcs, events)
    return HybridRun(RunStatus.TIME_LIMIT, arcs, events, f"more than {max_events} events")
