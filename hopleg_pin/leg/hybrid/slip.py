"""Slip of the tiptoe on a ground with Coulomb friction mu (``contact.friction``).

With mu = inf (the default) nothing here is used: the tiptoe sticks, the paper's model.
With a finite mu the primary contact (the tiptoe A, the root of the chain) gains:

- a **slip guard** in every sticking stance: ``mu F_n - |F_t|`` crosses zero downward (the
  contact force leaves the friction cone); the toe then slides opposite to the friction the
  stance needed;
- **sliding stance modes** ``("stance", s12, s23, ("toe",), sigma)``: the toe moves along the
  ground (one constraint: zero normal acceleration), the ground force is
  ``F_n (n - sigma mu t)`` (friction at the cone's edge against the sliding velocity, sigma
  = sgn of the toe's tangential velocity). Solved from H, the bias forces and the torques::

      M a = tau - b + F_n W,   n . a_A = 0,   W = [(n - sigma mu t), 0, 0, 0, 0]

  The mode ends by **sticking** (the toe's tangential velocity returns to zero: stick again
  if the sticking force is inside the cone, else slide the other way), by **lift-off**
  (F_n crosses zero as in the sticking stance), or a fall; the ground law's sgn switches
  flip the sign state as in the sticking stance (a Filippov-stuck joint while sliding is not
  modelled: the run then ends with status ``sliding``);
- a **sliding impact**: the touchdown's sticking impulse is checked against the cone
  (|P_t| <= mu P_n); outside it, the impulse lies on the cone's edge,
  ``P = P_n (n - sigma mu t)`` with the normal velocity of the toe zero after it and sigma
  the sign of the tangential velocity the sticking impulse would have removed (Routh's
  inelastic sliding impact without stick-reversal during the impact); the stance then
  starts sliding. The impact's Jacobian is taken by central differences.

The sliding modes' vector-field Jacobians are central differences of their right-hand side
(no analytic chain rule for this mode).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from ..body.coords import NQ, NX, T_INV, state_to_pin
from ..control import FLIGHT, is_stance, stance_signs
from ...hybrid.engine import (Guard, ModeInconsistent, RunStatus, Transition,
                              central_differences)

__all__ = ["SlipModel", "is_sliding", "sliding_sign"]


def is_sliding(key) -> bool:
    """A sliding stance key ``("stance", s12, s23, contacts, sigma)``."""
    return is_stance(key) and len(key) > 4


def sliding_sign(key) -> int:
    return int(key[4])


class SlipModel:
    """The slip of the primary (root) contact of ``system`` with friction ``mu``."""

    def __init__(self, system, mu: float):
        if not (mu > 0.0 and math.isfinite(mu)):
            raise ValueError(f"contact.friction: {mu!r}; allowed: a finite mu > 0 for slip")
        toe = system.contacts[0]
        if not toe.is_root:
            raise ValueError("contact.friction: slip is modelled for the tiptoe A (the root of "
                             "the chain) as the primary contact")
        self.system = system
        self.mu = float(mu)
        self.model = system.model
        self.data = system.model.createData()
        self.n = toe.ground.normal.copy()
        self.t = toe.ground.tangent.copy()
        self.names = system.primary

    # ------------------------------------------------------------------ keys
    def key(self, s12: int, s23: int, sigma: int) -> tuple:
        return ("stance", int(s12), int(s23), self.names, int(sigma))

    def tangential_velocity(self, x: np.ndarray) -> float:
        return float(self.t[0] * x[NQ] + self.t[1] * x[NQ + 1])

    # ------------------------------------------------------------------ sliding stance
    def solve(self, x: np.ndarray, key) -> tuple[np.ndarray, float, float]:
        """(a_pin, F_n, F_t) of the sliding stance ``key`` at x."""
        s = self.system
        sigma = sliding_sign(key)
        qp, vp = state_to_pin(x)
        tau = s.springs.torques(x) + s.ground_controller.torques(x, key, qp, vp)
        M = pin.crba(self.model, self.data, qp)
        M = np.triu(M) + np.triu(M, 1).T
        b = pin.nle(self.model, self.data, qp, vp)
        W = np.zeros(NQ)
        W[:2] = self.n - sigma * self.mu * self.t
        a0 = np.linalg.solve(M, tau - b)
        mW = np.linalg.solve(M, W)
        den = self._normal_compliance(mW, sigma, "sliding stance")
        Fn = -float(self.n @ a0[:2]) / den
        return a0 + Fn * mW, Fn, -sigma * self.mu * Fn

    def _normal_compliance(self, mW: np.ndarray, sigma: int, what: str) -> float:
        """n . M^-1 w, w = n - sigma mu t: the normal acceleration (velocity) per unit normal
        force (impulse) of the sliding toe, G_nn - sigma mu G_nt with G the toe's block of
        M^-1. It is positive unless mu |G_nt| > G_nn: then no pushing normal force keeps the
        sliding contact, or one keeps it with the wrong sign (Painleve's paradox), and the
        mode is inconsistent: :class:`ModeInconsistent` (the run ends ``inconsistent``)."""
        den = float(self.n @ mW[:2])
        if not den > 0.0:
            raise ModeInconsistent(
                f"Painleve's paradox: {what} of the tiptoe (sigma = {sigma:+d}) at mu = "
                f"{self.mu:g} has normal compliance G_nn - sigma mu G_nt = {den:.4g} <= 0 "
                f"(no consistent normal force)")
        return den

    def rhs(self, x: np.ndarray, key) -> np.ndarray:
        a, _, _ = self.solve(x, key)
        out = np.empty(NX)
        out[:NQ] = x[NQ:]
        out[NQ:] = T_INV.dot(a)
        return out

    def forces(self, x: np.ndarray, key) -> np.ndarray:
        """(1, 2): [F_t, F_n] of the ground on the sliding toe [N]."""
        _, Fn, Ft = self.solve(x, key)
        return np.array([[Ft, Fn]])

    def make_mode(self, key):
        """The sliding stance mode ``key`` (a ``_Mode`` of leg_system)."""
        from .leg_system import _Mode   # the mode record of the system this extends
        s = self.system
        s12, s23 = stance_signs(key)
        sigma = sliding_sign(key)
        trs = [
            Transition(Guard("stick", self.tangential_velocity, -sigma),
                       target=lambda x: self.after_stick(x, key)),
            Transition(Guard("liftoff", lambda x: self.solve(x, key)[1],
                             s.liftoff_direction), target=lambda x: FLIGHT),
        ]
        for name, sj, idx in (("th12", s12, NQ + 3), ("th23", s23, NQ + 4)):
            if sj == 0:
                raise ValueError(f"sliding stance {key!r}: a stuck joint while sliding is not "
                                 f"modelled")
            flipped = self.key(-s12, s23, sigma) if name == "th12" else \
                self.key(s12, -s23, sigma)
            trs.append(Transition(Guard(f"switch_{name}", lambda x, i=idx: x[i], -sj),
                                  target=lambda x, k=flipped: self.after_switch(x, key, k),
                                  name_of=lambda k: "liftoff" if k == FLIGHT else None))
        trs.extend(s._fall)

        def both(x):
            return self.rhs(x, key), central_differences(lambda y: self.rhs(y, key), x)
        return _Mode(key, lambda x: self.rhs(x, key), tuple(trs),
                     s.limits.max_stance_time, RunStatus.NO_LIFTOFF, rhs_jac_fn=both)

    def after_switch(self, x: np.ndarray, key, flipped):
        """The mode after a sgn switch of the sliding stance ``key``: ``flipped``, or FLIGHT
        when the torques' jump turns the normal force from pushing to pulling (by the
        lift-off reading's rule, as in the sticking stance: LegHybridSystem._unilateral)."""
        from .leg_system import _jump_lifts
        if _jump_lifts(self.solve(x, key)[1], self.solve(x, flipped)[1],
                       self.system.liftoff_direction):
            return FLIGHT
        return flipped

    def after_stick(self, x: np.ndarray, key):
        """The mode when the sliding toe's tangential velocity reaches zero: the sticking
        stance if its force is inside the cone, else sliding the other way. A pulling
        contact force (F_n < 0, the pulling start right after an impact, which the lift-off
        reading keeps on the ground) sticks: the cone bounds a pushing contact only."""
        s = self.system
        s12, s23 = stance_signs(key)
        stick = s._key(s12, s23, self.names)
        Ft, Fn = s.contact_forces(x, stick)[0]
        if Fn <= 0.0 or abs(Ft) <= self.mu * Fn:
            return stick
        return self.key(s12, s23, -1 if Ft > 0 else 1)

    # ------------------------------------------------------------------ sticking stance
    def cone_margin(self, x: np.ndarray, key) -> float:
        """mu F_n - |F_t| of the sticking stance ``key`` (the slip guard) [N]."""
        Ft, Fn = self.system.contact_forces(x, key)[0]
        return self.mu * Fn - abs(Ft)

    def slip_transition(self, key) -> Transition:
        """The slip guard of the sticking stance ``key``: the toe slides opposite to the
        tangential force the stance needed."""
        s12, s23 = stance_signs(key)

        def target(x):
            Ft = self.system.contact_forces(x, key)[0][0]
            return self.key(s12, s23, -1 if Ft > 0 else 1)
        return Transition(Guard("slip", lambda x: self.cone_margin(x, key), -1),
                          target=target)

    # ------------------------------------------------------------------ impact
    def sticking_impulse(self, x: np.ndarray) -> np.ndarray:
        """[P_t, P_n] of the sticking impact at the pre-impact state x [N s]."""
        s = self.system
        cs = s.contact_set(self.names)
        qp, vp = state_to_pin(x)
        cs.impulse(qp, vp)
        return np.array(cs.contacts[0].split(cs.data.impulse_c[:3]))

    def impact_slips(self, x: np.ndarray) -> bool:
        Pt, Pn = self.sticking_impulse(x)
        return abs(Pt) > self.mu * Pn

    def sliding_impact(self, x: np.ndarray) -> tuple[np.ndarray, int, np.ndarray]:
        """(x+, sigma, [P_t, P_n]) of the sliding impact at the pre-impact state x."""
        Pt_stick = self.sticking_impulse(x)[0]
        sigma = -1 if Pt_stick > 0 else 1
        qp, vp = state_to_pin(x)
        M = pin.crba(self.model, self.data, qp)
        M = np.triu(M) + np.triu(M, 1).T
        W = np.zeros(NQ)
        W[:2] = self.n - sigma * self.mu * self.t
        mW = np.linalg.solve(M, W)
        Pn = -float(self.n @ vp[:2]) / self._normal_compliance(mW, sigma, "sliding impact")
        out = np.empty(NX)
        out[:NQ] = x[:NQ]
        out[NQ:] = T_INV.dot(vp + Pn * mW)
        return out, sigma, np.array([-sigma * self.mu * Pn, Pn])
