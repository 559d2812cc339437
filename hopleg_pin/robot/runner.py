"""A runner as a hybrid system for the generic engine: flight and stance, contacts that
touch down and lift off (``shape = "runner"`` in a description).

Modes are keyed ``(phase, contact, state)``: ``("flight", None, s)`` with no contact,
``("stance", frame, s)`` with the contact ``frame`` pinned and, with ``model.heel``,
``("flat", frame, s)``: the contact pinned and its heel (``model.heels``) held on the ground
(a foot flat); ``s`` is the controller's own discrete state (None for a controller without
one). Transitions:

- in flight, each contact's touchdown (its height falls through 0): a plastic impact of
  that contact; the strike contact's touchdown is the section event, and its reset adds
  the description's relabelling (for a biped the legs swap, so that the stance contact is
  the description's ``stance`` again and one step is the return map);
- in stance, the lift-off (the ground's force on the contact along the normal crosses from
  pushing to pulling) to flight, and the touchdown of another contact (armed once it is
  ``ahead_by`` ahead of the stance contact) with the old stance contact released;
- with ``model.heel``, in stance the heel's touchdown (its height falls through 0: a plastic
  impact of the contact and the heel together) to flat, in flat the heel's lift-off (its
  normal force crosses to pulling) back to stance, the controller's state kept; the
  contact's own lift-off in flat (a stance on the heel alone) and a heel that lands before
  its contact end the run with status ``heel_only``, which the runner does not model;
- the controller's switches (a law with a discontinuity, e.g. a sgn of a joint rate, is
  written as modes of the controller's state with a guard for each change of it, so that no
  integrator step straddles the discontinuity and the saltation matrix accounts for it);
- the fall (the CoM reaches ``limits.fall_height``).

The controller of a runner is a class built as ``Class(model)`` (a
:class:`~.model.RigidModel`) with ``torques(q, v, mode) -> (nq,)`` in the URDF's joint order
(N m or N), where ``mode`` is the :class:`RunnerMode`; optionally ``enter(q, v, phase,
contact)`` the state it starts a mode in (default None) and ``switches(mode)``, a sequence of
``(name, g(q, v) -> float, direction, new_state[, held_state])``: the mode's state becomes
``new_state`` (or ``new_state(q, v)`` if it is callable) where g crosses zero in
``direction`` (-1: from positive to negative, +1, 0: either way).

**Held joints** (a Filippov sliding mode of a discontinuous law: a sgn law that brakes like
dry friction can stop a joint and hold it). A switch with a ``held_state`` goes there instead
when the law can hold the joint: the controller's ``holds(mode)`` lists, for a mode's state,
the joints it holds still as ``(name, joint, bound(q, v) -> float, released(sign) ->
state)``; in such a mode the controller's torque at ``joint`` is replaced by the holding
torque u that keeps the joint's acceleration zero (the accelerations are affine in the
torques, so u is one linear solve), and the mode is entered only where |u| < bound (N m or
N). The hold ends where |u| reaches the bound (``NAME_release``): the joint moves the way
the other torques push it, ``released(-1)`` where u reached +bound, ``released(+1)`` at
-bound, and the law's torque is continuous there. Without ``holds`` a switch that is
re-crossed at once ends the run with status ``sliding``. A held mode's torques are
differenced (their Jacobian: central differences through the holding solve).
"""

from __future__ import annotations

import dataclasses
from typing import Hashable, NamedTuple

import numpy as np

from ..hybrid.engine import Guard, RunStatus, Transition, central_differences
from .description import RobotError, RobotParams
from . import walker as _walker
from .walker import _checked_jacobian, _fd, _field_jacobian, WalkerSystem

__all__ = ["RunnerSystem", "RunnerMode", "FLIGHT", "STANCE_PHASE", "FLAT", "PHASES_PER_STEP"]

FLIGHT = "flight"
STANCE_PHASE = "stance"
FLAT = "flat"                 # stance with the contact's heel down too
#: the phases a runner's step may have (stance, flight and others), each up to
#: ``limits.max_step_time``: a step's time limit (a time budget, not a count of arcs: a
#: controller's switches split a phase into several arcs, each its own mode)
PHASES_PER_STEP = 4


class RunnerMode(NamedTuple):
    phase: str                 # "flight", "stance" or "flat"
    contact: str | None        # the pinned contact's frame in stance
    state: Hashable = None     # the controller's discrete state


class _Mode:
    def __init__(self, key, system, transitions, max_duration, timeout_status):
        self.key = key
        self.system = system
        self.transitions = transitions
        self.max_duration = max_duration
        self.timeout_status = timeout_status

    def rhs(self, x):
        return self.system.mode_rhs(x, self.key)

    def rhs_and_jacobian(self, x):
        return self.system.mode_rhs_and_jacobian(x, self.key)

    def jacobian(self, x):
        return self.rhs_and_jacobian(x)[1]


class RunnerSystem(WalkerSystem):
    """The hybrid system of a runner description (see the module doc)."""

    def __init__(self, params: RobotParams):
        super().__init__(params)
        b = self.body
        d = params.model
        self.contacts = tuple(dict.fromkeys((d.stance, d.strike)))
        self._frame = {d.stance: b.stance, d.strike: b.strike}   # checked by the model
        self._heel = {}
        if d.heel:
            heels = dict(d.heels)
            for c in self.contacts:
                if c not in heels:
                    raise RobotError(f"{params.source}: model.heels.{c}: missing; allowed: "
                                     f"the heel frame of each contact ({', '.join(self.contacts)})"
                                     f" when model.heel is true")
                self._heel[c] = b._frame(heels[c], f"model.heels.{c}")
        self._modes: dict = {}
        self._enter = getattr(self.controller, "enter", None)
        self._switches = getattr(self.controller, "switches", None)

    # ------------------------------------------------------------------ modes
    def key(self, phase: str, contact: str | None, x) -> RunnerMode:
        """The mode entered in ``phase`` on ``contact`` at x (the controller's state)."""
        s = None
        if self._enter is not None:
            s = self._enter(x[:self.nq], x[self.nq:], phase, contact)
        return RunnerMode(phase, contact, s)

    def flight_key(self, x) -> RunnerMode:
        return self.key(FLIGHT, None, x)

    def stance_key(self, x, contact: str | None = None) -> RunnerMode:
        return self.key(STANCE_PHASE, contact or self.params.model.stance, x)

    def mode(self, key):
        m = self._modes.get(key)
        if m is None:
            m = self._modes[key] = self._make_mode(RunnerMode(*key))
        return m

    def _make_mode(self, key: RunnerMode) -> _Mode:
        p, d, b = self.params, self.params.model, self.body
        trs = []
        if key.phase == FLIGHT:
            for c in self.contacts:
                trs.append(self._touchdown(c, None))
            for c, heel in self._heel.items():
                trs.append(Transition(Guard(f"heel_first_{c}", self._height(heel), -1),
                                      status=RunStatus.HEEL_ONLY))
            timeout = RunStatus.NO_TOUCHDOWN
        elif key.phase in (STANCE_PHASE, FLAT):
            if key.contact not in self._frame:
                raise KeyError(f"unknown contact {key.contact!r} of mode {key}")
            if key.phase == FLAT and key.contact not in self._heel:
                raise KeyError(f"mode {key}: contact {key.contact!r} has no heel")
            lift = Transition(Guard("liftoff", lambda x: self.normal_force(x, key), -1,
                                    grad=lambda x: self.normal_force_gradient(x, key)),
                              target=self.flight_key)
            if key.phase == STANCE_PHASE:
                trs.append(lift)
                if key.contact in self._heel:
                    trs.append(self._heel_strike(key.contact))
            else:
                # no impact: the controller's state carries over (a held joint's rate is
                # zero only to round-off, so its sign is not read again)
                trs.append(Transition(
                    Guard("heel_liftoff", lambda x: self.heel_force(x, key), -1,
                          grad=lambda x: self.normal_force_gradient(x, key, heel=True)),
                    target=lambda x: self._consistent(x, key._replace(phase=STANCE_PHASE))))
                trs.append(dataclasses.replace(lift, target=None, status=RunStatus.HEEL_ONLY))
            for c in self.contacts:
                if c != key.contact:
                    trs.append(self._touchdown(c, key.contact))
            timeout = RunStatus.NO_LIFTOFF
        else:
            raise KeyError(f"unknown phase {key.phase!r}; allowed: flight, stance, flat")
        for name, g, direction, new_state, *held in (self._switches(key) if self._switches
                                                      else ()):
            trs.append(Transition(
                Guard(name, lambda x, g=g: float(g(x[:self.nq], x[self.nq:])), direction),
                target=lambda x, ns=new_state, hs=held[0] if held else None:
                self._after_switch(x, key, ns, hs)))
        trs += self._releases(key)
        trs.append(Transition(Guard("fall", self.com_height, -1), status=RunStatus.FELL))
        return _Mode(key, self, tuple(trs), p.limits.max_step_time, timeout)

    def _height(self, frame):
        return lambda x: self.body.height(x[:self.nq], frame)

    def _heel_strike(self, contact: str) -> Transition:
        """The heel's touchdown in stance on ``contact``: the foot lands flat."""
        def reset(x):
            return self.heel_reset(x, contact)
        return Transition(Guard(f"heel_{contact}", self._height(self._heel[contact]), -1),
                          target=lambda x: self.key(FLAT, contact, reset(x)), reset=reset,
                          reset_jacobian=lambda x: _fd(reset, x))

    def heel_reset(self, x, contact: str) -> np.ndarray:
        """The plastic impact of the heel of ``contact`` with the contact pinned: both stop
        (the heel along the ground's normal)."""
        q, v = x[:self.nq], x[self.nq:]
        v_plus, _ = self.body.plastic_impact(q, v, self._support(
            RunnerMode(FLAT, contact)))
        return np.concatenate([q, v_plus])

    def _support(self, key: RunnerMode):
        """The model's contact spec of a stance mode: the frame, or in flat the frame with
        the heel held along the ground's normal."""
        f = self._frame[key.contact]
        if key.phase == FLAT:
            return (f, (self._heel[key.contact], self.body.ground.normal[None, :]))
        return f

    def _touchdown(self, contact: str, stance: str | None) -> Transition:
        """The touchdown of ``contact`` (from flight, or from stance on ``stance``, which it
        releases): the strike's is the section event, with the relabelling."""
        d, b = self.params.model, self.body
        strike = contact == d.strike
        name = d.section if strike else f"touchdown_{contact}"
        frame = self._frame[contact]
        when = None
        if stance is not None:
            other = self._frame[stance]

            def when(x, frame=frame, other=other):
                q = x[:self.nq]
                return float(b.ground.tangent @ (b.point(q, frame) - b.point(q, other))) \
                    >= d.ahead_by
        after = d.stance if strike else contact

        def reset(x):
            return self.touchdown_reset(x, contact)
        return Transition(Guard(name, self._height(frame), -1, when=when),
                          target=lambda x: self.stance_key(reset(x), after), reset=reset,
                          reset_jacobian=lambda x: _fd(reset, x))

    # ------------------------------------------------------------------ the laws
    def torques(self, x, mode: RunnerMode | None = None) -> np.ndarray:
        """The joint torques in ``mode``: the controller's, with a held joint's replaced by
        its holding torque."""
        if self.controller is None:
            return np.zeros(self.nq)
        if mode is None:
            mode = self.stance_key(x)
        tau = self._law_torques(x, mode)
        holds = self.holds(mode)
        if holds:
            tau[[h[1] for h in holds]] += self._holding(x, mode, tau, holds)
        return tau

    def _law_torques(self, x, mode: RunnerMode) -> np.ndarray:
        tau = np.array(self.controller.torques(x[:self.nq], x[self.nq:], mode), dtype=float)
        if tau.shape != (self.nq,):
            raise RobotError(f"{self.params.source}: model.controller: torques returned shape "
                             f"{tau.shape}; allowed: ({self.nq},)")
        return tau

    def holds(self, mode: RunnerMode) -> tuple:
        """The joints the controller holds still in ``mode`` (see the module doc)."""
        h = getattr(self.controller, "holds", None)
        return tuple(h(mode)) if h is not None else ()

    def _acceleration(self, x, mode: RunnerMode, tau) -> np.ndarray:
        q, v = x[:self.nq], x[self.nq:]
        if mode.phase == FLIGHT:
            return self.body.free_acceleration(q, v, tau)
        return self.body.pinned_acceleration(q, v, tau, self._support(mode))[0]

    def _holding(self, x, mode, tau, holds) -> np.ndarray:
        """The torques added at the held joints that keep their accelerations zero: the
        accelerations are affine in the torques, so one column per held joint and a solve."""
        idx = [h[1] for h in holds]
        a0 = self._acceleration(x, mode, tau)
        cols = []
        for j in idx:
            t1 = tau.copy()
            t1[j] += 1.0
            cols.append(self._acceleration(x, mode, t1) - a0)
        A = np.array([[c[j] for c in cols] for j in idx])
        return np.linalg.solve(A, -a0[idx])

    def holding_torques(self, x, mode: RunnerMode) -> np.ndarray:
        """The holding torque u of each held joint of ``mode`` at x (N m or N)."""
        holds = self.holds(mode)
        return self._holding(x, mode, self._law_torques(x, mode), holds) if holds else \
            np.zeros(0)

    def _after_switch(self, x, key: RunnerMode, new_state, held_state) -> RunnerMode:
        """The mode after a switch: ``held_state`` where the law can hold the switching
        joint, else ``new_state``; either way with every held joint within its bound
        (:meth:`_consistent`)."""
        q, v = x[:self.nq], x[self.nq:]
        if held_state is not None:
            held = key._replace(state=held_state)
            new = {h[1] for h in self.holds(held)} - {h[1] for h in self.holds(key)}
            out = self._consistent(x, held, keep=next(iter(new), None))
            if out is not None:
                return out
        flipped = key._replace(state=new_state(q, v) if callable(new_state) else new_state)
        return self._consistent(x, flipped)

    def _consistent(self, x, cand: RunnerMode, keep=None) -> RunnerMode | None:
        """``cand`` with each held joint whose holding torque is not below its bound (with a
        margin that keeps its release guard from starting at zero) released, the one most
        over first, the way its holding torque pushed it, until the rest hold; None if
        ``keep`` (a joint index) is the one that cannot be held."""
        q, v = x[:self.nq], x[self.nq:]
        for _ in range(self.nq + 1):
            holds = self.holds(cand)
            if not holds:
                return cand
            u = self.holding_torques(x, cand)
            bounds = [float(h[2](q, v)) for h in holds]
            if all(abs(uk) < b - 1e-9 * max(1.0, abs(b)) for uk, b in zip(u, bounds)):
                return cand
            i = int(np.argmax([abs(uk) / b if b > 0.0 else np.inf
                               for uk, b in zip(u, bounds)]))
            if holds[i][1] == keep:
                return None
            cand = cand._replace(state=holds[i][3](-1 if u[i] > 0.0 else 1))
        raise RuntimeError(f"mode {cand}: the held joints' release does not settle")

    def _releases(self, key: RunnerMode) -> list:
        """Each held joint's two release guards: u reaching +bound (the joint then moves
        toward -) or -bound (toward +)."""
        out = []
        for i, (name, _, bound, released) in enumerate(self.holds(key)):
            for sign in (+1, -1):
                def g(x, i=i, bound=bound, sign=sign):
                    u = self.holding_torques(x, key)[i]
                    return float(bound(x[:self.nq], x[self.nq:])) - sign * u
                out.append(Transition(Guard(f"{name}_release", g, -1),
                                      target=lambda x, r=released, s=-sign:
                                      key._replace(state=r(s))))
        return out

    def torques_jacobian(self, x, mode: RunnerMode) -> np.ndarray:
        """d torques / dx (nq x 2nq) in ``mode``: the controller's ``torques_jacobian(q, v,
        mode)``, else central differences of its torques (zero without a controller)."""
        n = self.nq
        if self.controller is None:
            return np.zeros((n, 2 * n))
        tj = getattr(self.controller, "torques_jacobian", None)
        if tj is None or self.holds(mode):
            return _fd(lambda y: self.torques(y, mode), x)
        return _checked_jacobian(tj(x[:n], x[n:], mode), n, self.params.source)

    def mode_rhs_and_jacobian(self, x, key: RunnerMode) -> tuple[np.ndarray, np.ndarray]:
        """(mode_rhs(x, key), its Jacobian) by :data:`.walker.JACOBIANS`."""
        if _walker.JACOBIANS == "fd":
            return self.mode_rhs(x, key), self.mode_jacobian_fd(x, key)
        n = self.nq
        q, v = x[:n], x[n:]
        tau = self.torques(x, key)
        if key.phase == FLIGHT:
            a, da_dq, da_dv, da_dtau = self.body.free_acceleration_derivatives(q, v, tau)
        else:
            a, _, da_dq, da_dv, da_dtau, *_ = self.body.pinned_acceleration_derivatives(
                q, v, tau, self._support(key))
        return np.concatenate([v, a]), _field_jacobian(n, da_dq, da_dv, da_dtau,
                                                       self.torques_jacobian(x, key))

    def mode_jacobian_fd(self, x, key: RunnerMode) -> np.ndarray:
        """Central differences of the whole right-hand side of mode ``key``."""
        return _fd(lambda y: self.mode_rhs(y, key), x)

    def mode_rhs(self, x, key: RunnerMode) -> np.ndarray:
        q, v = x[:self.nq], x[self.nq:]
        tau = self.torques(x, key)
        if key.phase == FLIGHT:
            a = self.body.free_acceleration(q, v, tau)
        else:
            a, _ = self.body.pinned_acceleration(q, v, tau, self._support(key))
        return np.concatenate([v, a])

    def rhs(self, x) -> np.ndarray:
        """The vector field in the description's stance (the section problem asks for the
        field of a given mode through :meth:`mode_rhs`)."""
        return self.mode_rhs(x, self.stance_key(x))

    def _forces(self, x, key: RunnerMode) -> np.ndarray:
        q, v = x[:self.nq], x[self.nq:]
        return self.body.pinned_acceleration(q, v, self.torques(x, key), self._support(key))[1]

    def contact_force(self, x, key: RunnerMode | None = None) -> np.ndarray:
        """(f_x, f_z) of the ground on the stance foot of ``key`` [N] (in flat the contact's
        and the heel's; zero in flight)."""
        key = key or self.stance_key(x)
        if key.phase == FLIGHT:
            return np.zeros(2)
        f = self._forces(x, key)
        return f[:2] + (f[2] * self.body.ground.normal if key.phase == FLAT else 0.0)

    def _force_row(self, key: RunnerMode, heel: bool) -> np.ndarray:
        """The row that takes the model's contact forces of ``key`` to the normal force on
        the contact (or, ``heel``, on the heel in flat)."""
        row = np.zeros(3 if key.phase == FLAT else 2)
        if heel:
            row[2] = 1.0
        else:
            row[:2] = self.body.ground.normal
        return row

    def normal_force(self, x, key: RunnerMode) -> float:
        """The ground's force on the stance contact of ``key`` along the normal [N] (> 0:
        pushing; the lift-off guard)."""
        return float(self._force_row(key, False) @ self._forces(x, key))

    def heel_force(self, x, key: RunnerMode) -> float:
        """In flat, the ground's normal force on the heel [N] (> 0: pushing)."""
        return float(self._force_row(key, True) @ self._forces(x, key))

    def normal_force_gradient(self, x, key: RunnerMode, heel: bool = False) -> np.ndarray:
        """d normal_force / dx (2nq,) (the lift-off guard's gradient; ``heel``: of
        heel_force): analytic, or by :data:`.walker.JACOBIANS` = "fd" the engine's central
        differences of the guard."""
        force = self.heel_force if heel else self.normal_force
        if _walker.JACOBIANS == "fd":
            return central_differences(lambda y: force(y, key), x)[0]
        n = self.nq
        q, v = x[:n], x[n:]
        *_, df_dq, df_dv, df_dtau = self.body.pinned_acceleration_derivatives(
            q, v, self.torques(x, key), self._support(key))
        row = self._force_row(key, heel)
        return row @ np.hstack([df_dq, df_dv]) + (row @ df_dtau) @ self.torques_jacobian(x, key)

    def touchdown_reset(self, x, contact: str) -> np.ndarray:
        """The plastic impact of ``contact`` (every other contact released), with the
        relabelling when it is the strike."""
        if contact == self.params.model.strike:
            return self.reset(x)                    # the walker's: impact, relabelling
        q, v = x[:self.nq], x[self.nq:]
        v_plus, _ = self.body.plastic_impact(q, v, self._frame[contact])
        return np.concatenate([q, v_plus])
