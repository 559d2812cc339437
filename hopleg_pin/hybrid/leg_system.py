"""The leg as a hybrid system: flight and stance modes, guards, the impact reset.

State ``x = [q, v]`` in paper coordinates (12 numbers). Modes:

- ``FLIGHT``: the free floating leg (10)/(12) under the flight laws;
- ``("stance", s12, s23)``: tiptoe pinned (13), the ground laws with the sign state
  ``s12 = sgn(th12')``, ``s23 = sgn(th23')`` held explicitly; a zero crossing of th12' or
  th23' is a transition to the stance mode with that sign flipped (g_x = I, f+ != f-).

Transitions: touchdown (zA falls through 0) with the fully inelastic impact from Pinocchio's
``impulseDynamics`` (r_coeff = 0); lift-off when the vertical ground force crosses from
pushing to pulling (or any zero crossing, by reading); falls (hip D or CoM below
``limits.fall_height``) end the run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Hashable, Sequence

import numpy as np
import pinocchio as pin

from ..body.leg import C_PIN, T_INV, T_PIN, Leg
from .control import FlightSignals, flight_torques, Gains, flight_hip_torque, ground_torque_values, hip_rest_angle
from .engine import Guard, RunStatus, Transition, central_differences
from .jacobians import (flight_rhs_jacobian, impact_jacobian, liftoff_gradient,
                        stance_rhs_jacobian)

__all__ = ["FLIGHT", "LegHybridSystem", "stance_key", "is_stance"]

FLIGHT = "flight"


def stance_key(s12: int, s23: int) -> tuple[str, int, int]:
    return ("stance", int(s12), int(s23))


def is_stance(key: Hashable) -> bool:
    return isinstance(key, tuple) and key[0] == "stance"


def _sign(x: float) -> int:
    return 1 if x >= 0.0 else -1


# the 3-D contact of Pinocchio has an empty y row in this planar model; a tiny proximal mu
# regularises it (mu = 0 gives NaN); its error on v+ and lambda scales with mu (~1e-12 here).
_PROX_MU = 1e-12


class LegHybridSystem:
    """Flight and stance modes of one leg with one parameter set."""

    def __init__(self, leg: Leg):
        self.leg = leg
        self.model = leg.model
        self.data = leg.model.createData()
        self.gains = Gains.from_params(leg.params)
        self.mass = leg.mass
        self.hip_rest = hip_rest_angle(leg)
        lim = leg.params.limits
        self.limits = lim
        cm = pin.RigidConstraintModel(pin.ContactType.CONTACT_3D, self.model, leg.foot_joint,
                                      pin.SE3.Identity(), pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        self.cmodels = pin.StdVec_RigidConstraintModel()
        self.cmodels.append(cm)
        self.cdatas = pin.StdVec_RigidConstraintData()
        self.cdatas.append(cm.createData())
        pin.initConstraintDynamics(self.model, self.data, self.cmodels, self.cdatas)
        self.prox = pin.ProximalSettings(1e-14, _PROX_MU, 10)
        self.relative_pi = leg.params.readings.pi_a == "relative"
        self.pi_sign = leg.params.readings.pi_a_sign
        # J_r when Pi_A leaves out the wheel's spin (which contributes -J_r th_r' to L_y)
        self.pi_spin_removed = 0.0 if leg.params.readings.pi_a_wheel_spin else \
            float(leg.params.body.wheel.inertia)
        self._modes: dict[Hashable, "_Mode"] = {}
        fall = [
            Transition(Guard("fall_hip", self._hip_height_margin, -1), status=RunStatus.FELL),
            Transition(Guard("fall_com", self._com_height_margin, -1), status=RunStatus.FELL),
        ]
        self._fall = fall
        touchdown = Transition(Guard("touchdown", lambda x: x[1], -1, grad=_unit(1)),
                               target=self.stance_after_impact, reset=self.impact,
                               reset_jacobian=self.impact_jacobian)
        self._flight_transitions = (touchdown, *fall)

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
                         RunStatus.NO_TOUCHDOWN,
                         rhs_jac_fn=lambda x: flight_rhs_jacobian(self, x))
        if not is_stance(key):
            raise KeyError(f"unknown mode {key!r}")
        _, s12, s23 = key
        direction = -1 if self.leg.params.readings.liftoff == "push_to_pull" else 0
        sliding = 0 in (s12, s23)
        trs = [Transition(Guard("liftoff", lambda x: self.stance_accel(x, s12, s23)[1][1],
                                direction, grad=None if sliding else
                                (lambda x: liftoff_gradient(self, x, s12, s23))),
                          target=lambda x: FLIGHT)]
        for j, (name, sj, idx) in enumerate((("th12", s12, 9), ("th23", s23, 10))):
            if sj != 0:
                trs.append(Transition(Guard(f"switch_{name}", lambda x, i=idx: x[i], -sj,
                                            grad=_unit(idx)),
                                      target=lambda x, jt=3 + j: self._after_switch(
                                          x, s12, s23, jt)))
            else:
                k = sum(1 for s_ in (s12, s23)[:j] if s_ == 0)
                # released when the torque needed to hold it exceeds what the law can give;
                # it then moves the way the needed torque pushes, against the law's torque
                trs.append(Transition(
                    Guard(f"release_{name}", lambda x, k=k: self.friction_bound(x) - abs(
                        self.stuck_torques(x, s12, s23)[k]), -1),
                    target=lambda x, k=k, j=j: self._released(x, s12, s23, j, k)))
        trs.extend(self._fall)
        if sliding:
            def both(x):
                f = self.stance_rhs(x, s12, s23)
                # stuck modes have no analytic Jacobian
                return f, central_differences(lambda y: self.stance_rhs(y, s12, s23), x)
        else:
            def both(x):
                return stance_rhs_jacobian(self, x, s12, s23)
        return _Mode(key, lambda x: self.stance_rhs(x, s12, s23), tuple(trs),
                     lim.max_stance_time, RunStatus.NO_LIFTOFF, rhs_jac_fn=both)

    def _released(self, x, s12, s23, j, k) -> Hashable:
        u = self.stuck_torques(x, s12, s23)[k]
        s_new = -1 if u > 0 else 1  # the law's torque -a s_new then equals +a sign(u)
        return stance_key(s_new, s23) if j == 0 else stance_key(s12, s_new)

    # ---------------------------------------------------------------- vector fields
    def _pin_state(self, x: np.ndarray):
        """(q, v as Python floats, q_pin, v_pin); written out because it runs in every
        right-hand side (equals Leg.to_pin)."""
        xl = x.tolist()
        q, v = xl[:6], xl[6:]
        qp = np.array([q[0], q[1], -q[2], q[3], q[4] - math.pi,
                       q[5] + q[2] - q[3] - q[4] + math.pi])
        vp = np.array([v[0], v[1], -v[2], v[3], v[4], v[5] + v[2] - v[3] - v[4]])
        return q, v, qp, vp

    def flight_signals(self, q, v, qp=None, vp=None) -> FlightSignals:
        """CoM, tiptoe and Pi_A as the flight hip law measures them."""
        if qp is None:
            qp, vp = T_PIN @ np.asarray(q) + C_PIN, T_PIN @ np.asarray(v)
        hg = pin.computeCentroidalMomentum(self.model, self.data, qp, vp)
        cx, _, cz = self.data.com[0].tolist()
        px, _, pz = hg.linear.tolist()
        Lg = hg.angular.tolist()[1]
        rx, rz = cx - q[0], cz - q[1]
        if self.relative_pi:
            # momentum seen from the moving tiptoe: subtract m * v_A
            Ly = Lg + rz * (px - self.mass * v[0]) - rx * (pz - self.mass * v[1])
        else:
            Ly = Lg + rz * px - rx * pz
        Ly += self.pi_spin_removed * v[5]
        return FlightSignals(q[0], v[0], cx, px / self.mass, self.pi_sign * Ly)

    def _spring_tau(self, q: np.ndarray) -> np.ndarray:
        leg = self.leg
        return np.array([0.0, 0.0, 0.0, -leg.kB * (q[3] - leg.alpha12),
                         -leg.kC * (q[4] - leg.alpha23), 0.0])

    def flight_tau(self, x: np.ndarray) -> np.ndarray:
        """Joint torques (springs + flight laws) in Pinocchio order [N m]."""
        q, v, qp, vp = self._pin_state(x)
        s = self.flight_signals(q, v, qp, vp)
        return flight_torques(self.gains, v, s, q[5]) + self._spring_tau(np.asarray(q))

    def flight_rhs(self, x: np.ndarray) -> np.ndarray:
        q, v, qp, vp = self._pin_state(x)
        sig = self.flight_signals(q, v, qp, vp)
        g, leg = self.gains, self.leg
        tau = np.array([0.0, 0.0, 0.0,
                        -g.DB * v[3] - leg.kB * (q[3] - leg.alpha12),
                        -g.DC * v[4] - leg.kC * (q[4] - leg.alpha23),
                        flight_hip_torque(g, sig, q[5])])
        a = pin.aba(self.model, self.data, qp, vp, tau).tolist()
        return np.array([*v, a[0], a[1], -a[2], a[3], a[4], a[5] + a[2] + a[3] + a[4]])

    def energy(self, x: np.ndarray) -> float:
        """E = T + U (spring energy per the reading) [J]."""
        return self._energy(*self._pin_state(x))

    def _energy(self, q, v, qp, vp) -> float:
        leg = self.leg
        E = pin.computeKineticEnergy(self.model, self.data, qp, vp) + \
            pin.computePotentialEnergy(self.model, self.data, qp)
        if leg.springs_in_energy:
            E += 0.5 * (leg.kB * (q[3] - leg.alpha12) ** 2 + leg.kC * (q[4] - leg.alpha23) ** 2)
        return E

    def stance_tau(self, x: np.ndarray, s12: int, s23: int) -> np.ndarray:
        """Joint torques (springs + ground laws) in Pinocchio order [N m]."""
        q, v, qp, vp = self._pin_state(x)
        return self._stance_tau(q, v, self._energy(q, v, qp, vp), s12, s23)

    def _stance_tau(self, q, v, E: float, s12: int, s23: int) -> np.ndarray:
        leg = self.leg
        MB, MC, MD = ground_torque_values(self.gains, q, v, E, s12, s23, self.hip_rest)
        return np.array([0.0, 0.0, 0.0, MB - leg.kB * (q[3] - leg.alpha12),
                         MC - leg.kC * (q[4] - leg.alpha23), MD])

    def stance_accel(self, x: np.ndarray, s12: int, s23: int) -> tuple[np.ndarray, np.ndarray]:
        """(qdd, contact force [Fx, Fz] on the tiptoe, Fz > 0 pushing) in stance.

        A sign 0 marks a joint stuck on its switching surface (Filippov sliding of the
        friction-like sgn() law when E > E0): its control torque is the one that keeps its
        velocity at zero (see :meth:`stuck_torques`)."""
        a, lam, _ = self._stance_solve(x, s12, s23)
        # f_G (13): the tiptoe is pinned, its acceleration is exactly zero
        qdd = np.array([0.0, 0.0, -a[2], a[3], a[4], a[5] + a[2] + a[3] + a[4]])
        return qdd, np.array([lam[0], lam[2]])

    def _stance_solve(self, x, s12, s23):
        q, v, qp, vp = self._pin_state(x)
        tau = self._stance_tau(q, v, self._energy(q, v, qp, vp), s12, s23)
        a = pin.constraintDynamics(self.model, self.data, qp, vp, tau, self.cmodels,
                                   self.cdatas, self.prox)
        lam = self.data.lambda_c.copy()
        stuck = [j for j, sj in ((3, s12), (4, s23)) if sj == 0]
        if not stuck:
            return a.tolist(), lam.tolist(), ()
        # qdd and lambda are affine in the stuck joints' torques: solve for the torques that
        # keep their accelerations at zero
        cols_a, cols_l = [], []
        for j in stuck:
            t1 = tau.copy()
            t1[j] += 1.0
            a1 = pin.constraintDynamics(self.model, self.data, qp, vp, t1, self.cmodels,
                                        self.cdatas, self.prox)
            cols_a.append(a1 - a)
            cols_l.append(self.data.lambda_c - lam)
        A = np.array([[c[j] for c in cols_a] for j in stuck])
        u = np.linalg.solve(A, -a[stuck])
        a = a + sum(uk * c for uk, c in zip(u, cols_a))
        lam = lam + sum(uk * c for uk, c in zip(u, cols_l))
        return a.tolist(), lam.tolist(), tuple(float(uk) for uk in u)

    def stuck_torques(self, x: np.ndarray, s12: int, s23: int) -> tuple[float, ...]:
        """Control torques of the stuck joints (sign 0) that hold them still [N m]."""
        return self._stance_solve(x, s12, s23)[2]

    def friction_bound(self, x: np.ndarray) -> float:
        """P_E (E - E0): the largest torque the sgn() law can hold a joint with [N m]
        (negative when E < E0: then it pushes and never holds)."""
        return self.gains.PE * (self.energy(x) - self.gains.E0)

    def _after_switch(self, x: np.ndarray, s12: int, s23: int, joint: int) -> Hashable:
        """The stance mode after th12' (joint 3) or th23' (joint 4) reaches zero: stuck if
        the law can hold the joint there (|torque needed| <= P_E (E - E0)), else the flip."""
        stuck = (0, s23) if joint == 3 else (s12, 0)
        u = self.stuck_torques(x, *stuck)
        k = 0 if joint == 3 else (1 if s12 == 0 else 0)
        bound = self.friction_bound(x)
        # a margin keeps the release guard from starting at zero
        if abs(u[k] if len(u) > 1 else u[0]) < bound - 1e-9 * max(1.0, abs(bound)):
            return stance_key(*stuck)
        return stance_key(-s12, s23) if joint == 3 else stance_key(s12, -s23)

    def stance_rhs(self, x: np.ndarray, s12: int, s23: int) -> np.ndarray:
        qdd, _ = self.stance_accel(x, s12, s23)
        out = np.empty(12)
        out[:2] = 0.0  # f_G (13): the tiptoe is pinned
        out[2:6] = x[8:12]
        out[6:] = qdd
        return out

    def contact_force(self, x: np.ndarray, key: Hashable) -> np.ndarray:
        _, s12, s23 = key
        return self.stance_accel(x, s12, s23)[1]

    # ---------------------------------------------------------------- impact
    def impact(self, x: np.ndarray) -> np.ndarray:
        """Touchdown reset (16): q unchanged, v+ from Pinocchio's impulseDynamics."""
        q, v = x[:6], x[6:]
        qp, vp = T_PIN @ q + C_PIN, T_PIN @ v
        vplus = pin.impulseDynamics(self.model, self.data, qp, vp, self.cmodels, self.cdatas,
                                    0.0, self.prox)
        out = np.concatenate([q, T_INV @ vplus])
        out[6:8] = 0.0  # the tiptoe is at rest (Pinocchio leaves ~1e-12 from its mu)
        return out

    def impact_jacobian(self, x: np.ndarray) -> np.ndarray:
        """d(x+)/d(x-) of the touchdown reset, from Pinocchio's impulse derivatives."""
        return impact_jacobian(self, x)

    def impulse(self, x: np.ndarray) -> np.ndarray:
        """Contact impulse [Px, Pz] of the touchdown at x [N s] (Pz > 0: ground pushes)."""
        self.impact(x)
        p = self.data.impulse_c
        return np.array([p[0], p[2]])

    def stance_after_impact(self, x_minus: np.ndarray) -> Hashable:
        """The stance mode the impact at x_minus leads to: the sign state of (7)-(8) from the
        post-impact joint velocities."""
        xp = self.impact(x_minus)
        return stance_key(_sign(xp[9]), _sign(xp[10]))

    # ---------------------------------------------------------------- guards
    def _hip_height_margin(self, x: np.ndarray) -> float:
        return self.leg.points(x[:6])["D"][1] - self.limits.fall_height

    def _com_height_margin(self, x: np.ndarray) -> float:
        return self.leg.com(x[:6])[1] - self.limits.fall_height


def _unit(i: int):
    e = np.zeros(12)
    e[i] = 1.0
    return lambda x: e


@dataclass
class _Mode:
    key: Hashable
    rhs_fn: object
    transitions: Sequence[Transition]
    max_duration: float
    timeout_status: RunStatus
    rhs_jac_fn: object = None   # x -> (f, f_x), analytic (hybrid/jacobians.py)

    def rhs(self, x: np.ndarray) -> np.ndarray:
        return self.rhs_fn(x)

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        return self.rhs_jac_fn(x)[1]

    def rhs_and_jacobian(self, x: np.ndarray):
        return self.rhs_jac_fn(x)
