"""The leg as a hybrid system, assembled from body + contacts + ground + controllers.

State ``x = [q, v]`` in paper coordinates (12 numbers; named indices in leg/body/coords.py).
Modes (keys in leg/control/modes.py):

- ``FLIGHT``: the free floating leg (10)/(12) under the flight laws (leg/control/flight.py);
- ``("stance", s12, s23)``: the primary contact (the tiptoe) pinned (13), the ground laws
  (leg/control/ground.py) with the sign state ``s12 = sgn(th12')``, ``s23 = sgn(th23')`` held
  explicitly; a zero crossing of th12' or th23' is a transition to the stance mode with that
  sign flipped (g_x = I, f+ != f-), or to a stuck mode (sign 0, Filippov sliding);
- ``("stance", s12, s23, contacts)``: another set of active contacts.

Transitions, built from the tuple of contacts: each contact's touchdown (its height above
the ground falls through 0) with the fully inelastic impact of the contacts that then hold
(Pinocchio's ``impulseDynamics``, r_coeff = 0); each unilateral contact's lift-off when its
normal force crosses from pushing to pulling (or any zero crossing, by reading); the sgn
switches; falls (hip D or CoM below ``limits.fall_height``) end the run. A sgn switch (or
the release of a stuck joint) whose new stance mode would make a contact's normal force jump
from pushing to pulling is that contact's lift-off at the switch's instant (a unilateral
contact cannot pull; the leg is then in flight), recorded as event 'liftoff' with guard
'switch_th..' (:meth:`LegHybridSystem._unilateral`).

The right-hand sides here and their Jacobians (leg/hybrid/jacobians.py, the chain rule through
Pinocchio's derivatives) call the same law objects: springs, energy and Pi_A (leg/body/), the
flight and ground controllers (leg/control/).
"""

from __future__ import annotations

from functools import partial
from typing import Hashable, Sequence

import math

import numpy as np
import pinocchio as pin

from ..body.contact import PRIMARY, TIPTOE_FRAME, ContactPoint, ContactSet
from ..body.coords import DTH12, DTH23, NQ, NX, T_INV, TH12, TH23, state_to_pin
from ..body.energy import Energy
from ..body.foot import contact_points
from ..body.ground import PlaneGround
from ..body.leg import Leg
from ..body.momentum import TiptoeMomentum
from ..body.springs import JointSprings
from ..control import (FLIGHT, FlightController, GroundController, hip_rest_angle, is_stance,
                       stance_contacts, stance_key, stance_signs)
from ...hybrid.engine import Guard, RunStatus, Transition, central_differences
from .slip import SlipModel, is_sliding

__all__ = ["FLIGHT", "LegHybridSystem", "stance_key", "is_stance", "stance_signs"]


def _sign(x: float) -> int:
    return 1 if x >= 0.0 else -1


class LegHybridSystem:
    """Flight and stance modes of one leg with one parameter set.

    ``contacts``: the contact points (default: the tiptoe A on ``ground``); the first is the
    primary one (named ``"toe"``: events 'touchdown' / 'liftoff', the 3-element stance
    keys). ``ground``: the ground of the default contact (default: ``params.ground``; the
    default contacts are those of ``params.contact``, leg/body/foot.py).
    ``flight`` / ``ground_law``: controllers with ``torques(x, mode)`` and
    ``torques_jacobian(x, mode)`` (default: the paper's laws from the parameters).
    """

    def __init__(self, leg: Leg, contacts: Sequence[ContactPoint] | None = None,
                 ground: PlaneGround | None = None, flight=None, ground_law=None):
        self.leg = leg
        p = leg.params
        self.model = leg.model
        self.data = leg.model.createData()
        self.mass = leg.mass
        self.limits = p.limits
        self.springs = JointSprings.of(p)
        if contacts is None:
            # from the parameters: the tiptoe (and the heel) on params.ground
            contacts = contact_points(p) if ground is None else \
                (ContactPoint(PRIMARY, TIPTOE_FRAME, ground),)
        elif ground is not None:
            raise ValueError("LegHybridSystem: pass the ground with each ContactPoint when "
                             "contacts are given")
        #: the ground of the primary contact (energy datum, falls, feasibility)
        self.ground = contacts[0].ground
        self._flat = self.ground.slope == 0.0 and self.ground.height == 0.0
        self.energy_model = Energy(self.model, self.data, self.springs,
                                   p.readings.energy_includes_springs, self.ground)
        # the E the ground law (7)-(8) regulates: E itself, or 2 T + U by the reading
        if p.readings.law_energy_hold != "none" and ground_law is None:
            raise ValueError(f"readings.law_energy_hold: {p.readings.law_energy_hold!r} holds "
                             f"the law's E as a 13th state; LegHybridSystem is the 12-state "
                             f"system (allowed here: 'none'); build the leg's system with "
                             f"hopleg_pin.leg.hybrid.held_energy.leg_system(leg)")
        self.law_energy = self.energy_model if p.readings.law_kinetic_energy == "T" else \
            Energy(self.model, self.data, self.springs, p.readings.energy_includes_springs,
                   self.ground, kinetic_factor=2.0)
        self.momentum = TiptoeMomentum.of(self.model, self.data, p)
        self.hip_rest = hip_rest_angle(leg)
        self.flight_controller = flight if flight is not None else \
            FlightController(p.control, self.momentum)
        self.ground_controller = ground_law if ground_law is not None else \
            GroundController(p.control, p.readings, self.law_energy, self.hip_rest)
        names = [c.name for c in contacts]
        if not names or len(set(names)) != len(names):
            raise ValueError(f"contacts: names {names}; allowed: one or more distinct names")
        self.contacts = tuple(c.bind(leg) for c in contacts)
        self._contact = {c.name: c for c in self.contacts}
        self.primary = (self.contacts[0].name,)
        self._sets: dict[tuple[str, ...], ContactSet] = {}
        self._key_sets: dict[Hashable, ContactSet] = {}
        s0 = self.contact_set(self.primary)
        self.cmodels, self.cdatas, self.prox = s0.cmodels, s0.cdatas, s0.prox
        self.liftoff_direction = -1 if p.readings.liftoff == "push_to_pull" else 0
        self._modes: dict[Hashable, "_Mode"] = {}
        self._fall = (
            Transition(Guard("fall_hip", self._hip_height_margin, -1), status=RunStatus.FELL),
            Transition(Guard("fall_com", self._com_height_margin, -1), status=RunStatus.FELL),
        )
        self._flight_transitions = (*(self._touchdown(c.name, ()) for c in self.contacts),
                                    *self._fall)
        self._jacobians = None
        #: the tiptoe's slip on a ground of finite friction (leg/hybrid/slip.py); None: sticks
        mu = p.contact.friction
        self.slip = SlipModel(self, mu) if math.isfinite(mu) else None

    #: the length of the state the engine integrates: x itself (a hold reading of the law's
    #: E adds the held value, leg/hybrid/held_energy.py)
    state_dim = NX

    def engine_state(self, x: np.ndarray) -> np.ndarray:
        """The engine's state for the leg's state x (here x itself)."""
        return np.asarray(x, dtype=float)

    # ---------------------------------------------------------------- assembly
    def contact_set(self, names: tuple[str, ...]) -> ContactSet:
        """The :class:`ContactSet` of the active contacts ``names`` (cached)."""
        cs = self._sets.get(names)
        if cs is None:
            data = self.data if names == self.primary else None
            cs = ContactSet(self.model, tuple(self._contact[n] for n in names), data)
            self._sets[names] = cs
        return cs

    def contact_set_of(self, key: Hashable) -> ContactSet:
        """The contact set of stance mode ``key`` (cached by key)."""
        cs = self._key_sets.get(key)
        if cs is None:
            cs = self._key_sets[key] = self.contact_set(self._names(key))
        return cs

    def _key(self, s12: int, s23: int, names: tuple[str, ...]) -> tuple:
        return stance_key(s12, s23, None if names == self.primary else names)

    def _names(self, key) -> tuple[str, ...]:
        return stance_contacts(key, self.primary)

    def _ordered(self, names) -> tuple[str, ...]:
        return tuple(c.name for c in self.contacts if c.name in names)

    def _touchdown(self, name: str, active: tuple[str, ...]) -> Transition:
        """Touchdown of contact ``name`` while ``active`` hold: impact of the union."""
        c = self._contact[name]
        after = self._ordered((*active, name))
        return Transition(Guard(c.point.touchdown_event, c.height, -1, grad=c.height_gradient),
                          target=lambda x: self.stance_after_impact(x, after),
                          reset=lambda x: self.impact(x, after),
                          reset_jacobian=lambda x: self.impact_jacobian(x, after))

    def impact_jacobian(self, x: np.ndarray,
                        contacts: tuple[str, ...] | None = None) -> np.ndarray:
        """d(x+)/d(x-) of the touchdown reset, from Pinocchio's impulse derivatives (by
        central differences for a redundant contact set, see ContactSet.redundant)."""
        names = contacts or self.primary
        if self.contact_set(names).redundant or self._slips_at_impact(x, names):
            return central_differences(lambda y: self.impact(y, names), x)
        return self.jacobians.impact_jacobian(x, names)

    @property
    def jacobians(self):
        """The analytic-Jacobian workspace of this system (leg/hybrid/jacobians.py)."""
        if self._jacobians is None:
            from .jacobians import LegJacobians
            self._jacobians = LegJacobians(self)
        return self._jacobians

    # ---------------------------------------------------------------- modes
    def mode(self, key: Hashable) -> "_Mode":
        m = self._modes.get(key)
        if m is None:
            m = self._make_mode(key)
            self._modes[key] = m
        return m

    def _make_mode(self, key: Hashable) -> "_Mode":
        lim = self.limits
        if key == FLIGHT:
            return _Mode(key, self.flight_rhs, self._flight_transitions, lim.max_flight_time,
                         RunStatus.NO_TOUCHDOWN, rhs_jac_fn=self.jacobians.flight_rhs_jacobian,
                         analytic=True)
        if not is_stance(key):
            raise KeyError(f"unknown mode {key!r}")
        if is_sliding(key):
            return self.slip.make_mode(key)
        s12, s23 = stance_signs(key)
        names = self._names(key)
        cset = self.contact_set(names)
        sliding = 0 in (s12, s23)
        # stuck modes solve for the holding torques, redundant contact sets split their
        # forces by the solver's regularisation: neither has an analytic Jacobian
        analytic = not (sliding or cset.redundant)
        trs = []
        for k, c in enumerate(cset.contacts):
            if not c.point.unilateral:
                continue
            rest = tuple(n for n in names if n != c.name)
            target = (lambda x: FLIGHT) if not rest else \
                (lambda x, rest=rest: self.settle(x, self._key(s12, s23, rest)))
            trs.append(Transition(
                Guard(c.point.liftoff_event,
                      lambda x, k=k: self.normal_force(x, key, k), self.liftoff_direction,
                      grad=(lambda x, k=k: self.jacobians.liftoff_gradient(x, key, k))
                      if analytic else None),
                target=target))
        for c in self.contacts:
            if c.name not in names:
                trs.append(self._touchdown(c.name, names))
        # a switch (or a release) whose new mode would make a contact pull is its lift-off
        name_of = partial(self._released_name, names)
        for j, (name, sj, idx) in enumerate((("th12", s12, DTH12), ("th23", s23, DTH23))):
            if sj != 0:
                trs.append(Transition(Guard(f"switch_{name}", lambda x, i=idx: x[i], -sj,
                                            grad=_unit(idx)),
                                      target=lambda x, jt=TH12 + j: self._unilateral(
                                          x, key, self._after_switch(x, key, jt)),
                                      name_of=name_of))
            else:
                k = sum(1 for s_ in (s12, s23)[:j] if s_ == 0)
                # released when the torque needed to hold it exceeds what the law can give;
                # it then moves the way the needed torque pushes, against the law's torque
                trs.append(Transition(
                    Guard(f"release_{name}", lambda x, k=k: self.friction_bound(x) - abs(
                        self._stance_solve(x, key)[2][k]), -1),
                    target=lambda x, k=k, j=j: self._unilateral(
                        x, key, self._released(x, key, j, k)),
                    name_of=name_of))
        if self.slip is not None and names == self.primary:
            trs.append(self.slip.slip_transition(key) if not sliding else Transition(
                Guard("slip", lambda x: self.slip.cone_margin(x, key), -1),
                status=RunStatus.SLIDING))   # slip of a Filippov-stuck stance: not modelled
        trs.extend(self._fall)
        if not analytic:
            def both(x):
                f = self._stance_rhs(x, key)
                return f, central_differences(lambda y: self._stance_rhs(y, key), x)
        else:
            both = partial(self.jacobians.stance_rhs_jacobian, key=key)
        return _Mode(key, partial(self._stance_rhs, key=key), tuple(trs),
                     lim.max_stance_time, RunStatus.NO_LIFTOFF, rhs_jac_fn=both,
                     analytic=analytic)

    def _released(self, x, key, j, k) -> Hashable:
        s12, s23 = stance_signs(key)
        names = self._names(key)
        u = self._stance_solve(x, key)[2][k]
        s_new = -1 if u > 0 else 1  # the law's torque -a s_new then equals +a sign(u)
        return self._key(s_new, s23, names) if j == 0 else self._key(s12, s_new, names)

    # ---------------------------------------------------------------- vector fields
    def _joint_torques(self, law: tuple[float, float, float], xl) -> np.ndarray:
        """tau = springs + control law (M_B, M_C, M_D), Pinocchio joint order [N m]."""
        sB, sC = self.springs.values(xl)
        return np.array([0.0, 0.0, 0.0, law[0] + sB, law[1] + sC, law[2]])

    def flight_tau(self, x: np.ndarray) -> np.ndarray:
        """Joint torques (springs + flight laws) in Pinocchio order [N m]."""
        return self._joint_torques(self.flight_controller.values(x, FLIGHT), x.tolist())

    def flight_rhs(self, x: np.ndarray) -> np.ndarray:
        qp, vp = state_to_pin(x)
        xl = x.tolist()
        tau = self._joint_torques(self.flight_controller.values(x, FLIGHT, qp, vp, xl), xl)
        return np.concatenate((x[NQ:], T_INV.dot(pin.aba(self.model, self.data, qp, vp, tau))))

    def control_torques(self, x: np.ndarray, mode: Hashable) -> np.ndarray:
        """The control torques of (3)-(9) at x in ``mode`` (the flight or the ground
        controller, without the springs), Pinocchio joint order [N m]."""
        ctrl = self.flight_controller if mode == FLIGHT else self.ground_controller
        return ctrl.torques(x, mode)

    def flight_signals(self, x: np.ndarray) -> tuple[float, float, float]:
        """(x_G, x_G', Pi_A) as the flight hip law measures them."""
        return self.momentum.signals(x)

    def energy(self, x: np.ndarray) -> float:
        """E = T + U (spring energy per the reading) [J]."""
        return self.energy_model.value(x)

    def stance_tau(self, x: np.ndarray, s12: int, s23: int,
                   contacts: tuple[str, ...] | None = None) -> np.ndarray:
        """Joint torques (springs + ground laws) in Pinocchio order [N m]."""
        key = self._key(s12, s23, contacts or self.primary)
        return self._joint_torques(self.ground_controller.values(x, key), x.tolist())

    def stance_accel(self, x: np.ndarray, s12: int, s23: int,
                     contacts: tuple[str, ...] | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(qdd, contact force [F_t, F_n] of the first active contact, F_n > 0 pushing).

        A sign 0 marks a joint stuck on its switching surface (Filippov sliding of the
        friction-like sgn() law when E > E0): its control torque is the one that keeps its
        velocity at zero (see :meth:`stuck_torques`)."""
        key = self._key(s12, s23, contacts or self.primary)
        a, lam, _, cs = self._stance_solve(x, key)
        return cs.tinv.dot(a), np.array(cs.contacts[0].split(lam[:3]))

    def _stance_solve(self, x, key):
        cs = self.contact_set_of(key)
        s12, s23 = key[1], key[2]
        qp, vp = state_to_pin(x)
        xl = x.tolist()
        tau = self._joint_torques(self.ground_controller.values(x, key, qp, vp, None, xl), xl)
        a = cs.accel(qp, vp, tau)
        lam = cs.data.lambda_c.copy()
        stuck = [j for j, sj in ((TH12, s12), (TH23, s23)) if sj == 0]
        if not stuck:
            return a, lam, (), cs
        # qdd and lambda are affine in the stuck joints' torques: solve for the torques that
        # keep their accelerations at zero
        cols_a, cols_l = [], []
        for j in stuck:
            t1 = tau.copy()
            t1[j] += 1.0
            a1 = cs.accel(qp, vp, t1)
            cols_a.append(a1 - a)
            cols_l.append(cs.data.lambda_c - lam)
        A = np.array([[c[j] for c in cols_a] for j in stuck])
        u = np.linalg.solve(A, -a[stuck])
        a = a + sum(uk * c for uk, c in zip(u, cols_a))
        lam = lam + sum(uk * c for uk, c in zip(u, cols_l))
        return a, lam, tuple(float(uk) for uk in u), cs

    def stuck_torques(self, x: np.ndarray, s12: int, s23: int,
                      contacts: tuple[str, ...] | None = None) -> tuple[float, ...]:
        """Control torques of the stuck joints (sign 0) that hold them still [N m]."""
        return self._stance_solve(x, self._key(s12, s23, contacts or self.primary))[2]

    def friction_bound(self, x: np.ndarray) -> float:
        """P_E (E - E0): the largest torque the sgn() law can hold a joint with [N m]
        (negative when E < E0: then it pushes and never holds)."""
        return self.ground_controller.holding_bound(x)

    def _after_switch(self, x: np.ndarray, key, joint: int) -> Hashable:
        """The stance mode after th12' (joint TH12) or th23' (TH23) reaches zero: stuck if
        the law can hold the joint there (|torque needed| <= P_E (E - E0)), else the flip."""
        s12, s23 = stance_signs(key)
        names = self._names(key)
        stuck = (0, s23) if joint == TH12 else (s12, 0)
        u = self.stuck_torques(x, *stuck, names)
        k = 0 if joint == TH12 else (1 if s12 == 0 else 0)
        bound = self.friction_bound(x)
        # a margin keeps the release guard from starting at zero
        if abs(u[k] if len(u) > 1 else u[0]) < bound - 1e-9 * max(1.0, abs(bound)):
            return self._key(*stuck, names)
        return self._key(-s12, s23, names) if joint == TH12 else self._key(s12, -s23, names)

    def _unilateral(self, x: np.ndarray, key, new_key) -> Hashable:
        """The mode a sgn switch (or the release of a stuck joint) leads to at x: ``new_key``,
        unless the jump of the torques makes a unilateral contact's normal force jump across
        zero the way the lift-off reading counts as lift-off (``push_to_pull``: from pushing,
        F_n > 0 in ``key``, to pulling, F_n <= 0 in ``new_key``; ``any_zero``: across zero
        either way). A crossing of the lift-off guard by a jump is a lift-off like a crossing
        in time: the contact releases at the switch's instant, and the target is the set
        without the released contacts (FLIGHT when none is left), as the lift-off transition's
        is. The event keeps the switch's guard (its saltation: f- the old stance field, f+
        the new mode's, h_x the switch's gradient) and is named the contact's lift-off
        (:meth:`_released_name`). A pull that was already there before the switch (the
        pulling start right after an impact, which ``push_to_pull`` keeps on the ground)
        does not release: that is the reading's own rule, unchanged."""
        if not (is_stance(new_key) and is_stance(key)) or is_sliding(new_key):
            return new_key
        names = self._names(new_key)
        cset = self.contact_set(names)
        F_old = F_new = None
        released = []
        for k, c in enumerate(cset.contacts):
            if not c.point.unilateral:
                continue
            if F_new is None:
                F_old = self.contact_forces(x, key)[:, 1]
                F_new = self.contact_forces(x, new_key)[:, 1]
            if _jump_lifts(F_old[k], F_new[k], self.liftoff_direction):
                released.append(c.name)
        if not released:
            return new_key
        rest = tuple(n for n in names if n not in released)
        if not rest:
            return FLIGHT
        s12, s23 = stance_signs(new_key)
        return self.settle(x, self._key(s12, s23, rest))

    def _released_name(self, names: tuple[str, ...], new_key) -> str | None:
        """The name of a switch event that leads to ``new_key`` from the stance of the
        contacts ``names``: the lift-off event of the first contact it releases (the primary
        one first), or None (the guard's name) when it keeps them all."""
        after = () if new_key == FLIGHT else self._names(new_key)
        gone = [n for n in names if n not in after]
        return self._contact[gone[0]].point.liftoff_event if gone else None

    def stance_rhs(self, x: np.ndarray, s12: int, s23: int,
                   contacts: tuple[str, ...] | None = None) -> np.ndarray:
        return self._stance_rhs(x, self._key(s12, s23, contacts or self.primary))

    def _stance_rhs(self, x: np.ndarray, key) -> np.ndarray:
        a, _, _, cs = self._stance_solve(x, key)
        out = np.empty(12)
        out[:NQ] = x[NQ:]
        for i in cs.pinned:   # f_G (13): the pinned coordinates stay put
            out[i] = 0.0
        out[NQ:] = cs.tinv.dot(a)
        return out

    def contact_forces(self, x: np.ndarray, key: Hashable) -> np.ndarray:
        """(n_c, 2): [F_t, F_n] of the ground on each active contact of stance ``key`` [N]."""
        if is_sliding(key):
            return self.slip.forces(x, key)
        _, lam, _, cs = self._stance_solve(x, key)
        return cs.forces(lam)

    def normal_force(self, x: np.ndarray, key: Hashable, k: int = 0) -> float:
        """F_n of the k-th active contact of stance ``key`` [N] (the lift-off guard)."""
        _, lam, _, cs = self._stance_solve(x, key)
        return cs.contacts[k].normal(lam, k)

    def contact_force(self, x: np.ndarray, key: Hashable) -> np.ndarray:
        """[F_t, F_n] on the first active contact of stance ``key`` (flat ground: [F_x, F_z])."""
        return self.contact_forces(x, key)[0]

    # ---------------------------------------------------------------- impact
    def impact(self, x: np.ndarray, contacts: tuple[str, ...] | None = None) -> np.ndarray:
        """Touchdown reset (16): q unchanged, v+ from Pinocchio's impulseDynamics with the
        contacts that hold after it (default: the primary one); with finite friction an
        impulse outside the cone makes it a sliding impact (leg/hybrid/slip.py)."""
        if self._slips_at_impact(x, contacts):
            return self.slip.sliding_impact(x)[0]
        cs = self.contact_set(contacts or self.primary)
        qp, vp = state_to_pin(x)
        out = np.empty(12)
        out[:NQ] = x[:NQ]
        out[NQ:] = T_INV.dot(cs.impulse(qp, vp))
        for i in cs.pinned:  # the pinned point is at rest (Pinocchio leaves ~1e-12 from mu)
            out[NQ + i] = 0.0
        return out

    def impulse(self, x: np.ndarray, contacts: tuple[str, ...] | None = None) -> np.ndarray:
        """Contact impulse [P_t, P_n] on the first contact of the touchdown at x [N s]
        (P_n > 0: the ground pushes; flat ground: [P_x, P_z])."""
        names = contacts or self.primary
        if self._slips_at_impact(x, names):
            return self.slip.sliding_impact(x)[2]
        self.impact(x, names)
        cs = self.contact_set(names)
        return np.array(cs.contacts[0].split(cs.data.impulse_c[:3]))

    def stance_after_impact(self, x_minus: np.ndarray,
                            contacts: tuple[str, ...] | None = None) -> Hashable:
        """The stance mode the impact at x_minus leads to: the sign state of (7)-(8) from the
        post-impact joint velocities."""
        names = contacts or self.primary
        if self._slips_at_impact(x_minus, names):
            xp, sigma, _ = self.slip.sliding_impact(x_minus)
            return self.slip.key(_sign(xp[DTH12]), _sign(xp[DTH23]), sigma)
        xp = self.impact(x_minus, names)
        return self.settle(xp, self._key(_sign(xp[DTH12]), _sign(xp[DTH23]), names))

    def settle(self, x: np.ndarray, key: Hashable) -> Hashable:
        """The stance ``key`` without the secondary unilateral contacts (all but the primary
        one) with ``release_pulling`` that would have to pull at x: such a contact does not hold (after its impact
        it separates at once, its normal velocity zero and its free normal acceleration
        positive). The primary contact keeps the lift-off reading (a pulling start)."""
        if not is_stance(key) or is_sliding(key):
            return key
        names = self._names(key)
        if names == self.primary:
            return key
        F = self.contact_forces(x, key)
        for k, name in enumerate(names):
            pt = self._contact[name].point
            if name != self.primary[0] and pt.unilateral and pt.release_pulling and \
                    F[k][1] < 0.0:
                rest = tuple(n for n in names if n != name)
                s12, s23 = stance_signs(key)
                return self.settle(x, self._key(s12, s23, rest)) if rest else FLIGHT
        return key

    def _slips_at_impact(self, x: np.ndarray, contacts) -> bool:
        return self.slip is not None and (contacts or self.primary) == self.primary and \
            self.slip.impact_slips(x)

    def section_normal(self, x: np.ndarray) -> np.ndarray:
        """h_x of the Poincare section: the primary contact's touchdown guard."""
        return self.contacts[0].height_gradient(x)

    # ---------------------------------------------------------------- guards
    def _hip_height_margin(self, x: np.ndarray) -> float:
        if self._flat:
            return self.leg.point_height("D", x[:NQ]) - self.limits.fall_height
        return self.ground.distance(*self.leg.points(x[:NQ])["D"]) - self.limits.fall_height

    def _com_height_margin(self, x: np.ndarray) -> float:
        if self._flat:
            return self.leg.com_height(x[:NQ]) - self.limits.fall_height
        return self.ground.distance(*self.leg.com(x[:NQ])) - self.limits.fall_height


def _jump_lifts(F_old: float, F_new: float, direction: int) -> bool:
    """Whether a jump of a contact's normal force from F_old to F_new [N] at one instant is a
    lift-off under the reading's crossing direction (-1: push to pull, 0: either way): the
    lift-off guard's own crossing rule (:meth:`Guard.crossed`) applied to the jump."""
    return Guard("liftoff", float, direction).crossed(float(F_old), float(F_new))


def _unit(i: int):
    e = np.zeros(12)
    e[i] = 1.0
    return lambda x: e


class _Mode:
    """A mode of the engine's protocol; ``rhs`` and ``rhs_and_jacobian`` are the callables
    themselves (no wrapper call in the integrator's inner loop)."""

    def __init__(self, key: Hashable, rhs, transitions: Sequence[Transition],
                 max_duration: float, timeout_status: RunStatus, rhs_jac_fn=None,
                 analytic: bool = False):
        self.key = key
        #: the Jacobian is the analytic chain rule of leg/hybrid/jacobians.py (not differences)
        self.analytic = analytic
        self.rhs = rhs
        self.transitions = transitions
        self.max_duration = max_duration
        self.timeout_status = timeout_status
        self.rhs_and_jacobian = rhs_jac_fn    # x -> (f, f_x)

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        return self.rhs_and_jacobian(x)[1]
