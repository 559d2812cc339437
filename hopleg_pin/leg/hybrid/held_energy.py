"""The readings ``law_energy_hold``: the ground law (7)-(8) regulates an E that is *held* in
stance, carried as a 13th state so that the return map stays a function of the state and the
monodromy comes out of the generic machinery (variational equations + saltation matrices).

The engine's state is ``y = [x, E_h]`` (x the leg's 12 numbers, E_h in J). ``dE_h/dt = 0``
in every mode; the ground law reads E_h instead of E(x) (the law's E, ``law_kinetic_energy``
included). The resets that set it:

- ``'touchdown'``: every impact that starts a stance (a touchdown from flight) sets
  ``E_h := E(x+)``, the law's E right after the impact; held to lift-off.
- ``'midstance'``: the same at touchdown, and at the CoM's lowest point in stance -- the
  upward zero crossing of z_G' (event ``midstance``, world z, every such crossing; the
  orbits found have one per stance) -- ``E_h := E(x)`` there, held to lift-off. Why the
  lowest point: it is where the stance turns from compression to push-off (the legs'
  joints stop flexing and extend around it), the one instant of the stance the paper's
  words ("the joints are in extension") single out, and it is a property of the whole
  body, not of one joint's sign. Before it the law uses the touchdown value: a held E must
  have been measured somewhere, and the impact is the stance's other defined instant.

A reset's Jacobian carries dE/dx: at the impact ``[[G, 0], [dE(x+) G, 0]]`` (G the impact's
d x+/d x-), at mid-stance ``[[I, 0], [dE, 0]]``; the mid-stance event is a switching surface
with ``f+ != f-`` (the torques jump with E_h), whose saltation matrix the engine's records
give like any other. The vector field's column in E_h is
``GroundController.energy_torque_column`` pushed through Pinocchio's da/dtau
(``LegJacobians.stance_rhs_torque_derivative``); the lift-off guard's is d lambda/dtau times
the same column. Modes without an analytic Jacobian (stuck joints, redundant contact sets,
slip) are differentiated by central differences in all 13 numbers, as the 12-state system
does with them.

:class:`HeldEnergySystem` wraps a :class:`LegHybridSystem` whose ground law reads the held
value (:class:`HeldEnergy`, set by this wrapper before each call of the inner system, which
only this wrapper calls). Its consumer methods (impact, flight_rhs, contact_force, energy,
...) take a 12- or a 13-state and answer in its shape; the orbit's section, unknowns and
touchdown state stay the 12 numbers of the leg (the held value before an impact does not
matter: the impact resets it, so the monodromy has one more zero multiplier).
"""

from __future__ import annotations

from typing import Hashable

import numpy as np

from ..body.coords import NX
from ..body.momentum import ComVerticalVelocity
from ..control import FLIGHT, GroundController, hip_rest_angle, is_stance
from ...hybrid.engine import Guard, Transition, _identity, central_differences
from .leg_system import LegHybridSystem, _Mode

__all__ = ["HOLDS", "HeldEnergy", "HeldEnergySystem", "leg_system"]

#: the values of ``readings.law_energy_hold``
HOLDS = ("none", "touchdown", "midstance")
#: the state index of the held value
EH = NX
#: the event of the mid-stance measurement
MIDSTANCE = "midstance"


def leg_system(leg) -> "LegHybridSystem | HeldEnergySystem":
    """The hybrid system of ``leg`` under its readings: the 12-state LegHybridSystem, or
    with a hold reading of the law's E the 13-state :class:`HeldEnergySystem`."""
    hold = leg.params.readings.law_energy_hold
    if hold == "none":
        return LegHybridSystem(leg)
    return HeldEnergySystem(leg, hold)


class HeldEnergy:
    """The E the ground law reads under a hold reading: the held value ``E`` [J], whose
    gradient in x is zero (its dependence on the state is the 13th state's own column)."""

    def __init__(self):
        self.E = float("nan")
        self._zero = np.zeros(NX)

    def value(self, x, qp=None, vp=None, xl=None) -> float:
        return self.E

    def value_and_gradient(self, x, qp=None, vp=None) -> tuple[float, np.ndarray]:
        return self.E, self._zero


def _pad(f: np.ndarray, last: float = 0.0) -> np.ndarray:
    out = np.empty(NX + 1)
    out[:NX] = f
    out[NX] = last
    return out


def _pad_matrix(J: np.ndarray, col: np.ndarray | None = None) -> np.ndarray:
    out = np.zeros((NX + 1, NX + 1))
    out[:NX, :NX] = J
    if col is not None:
        out[:NX, NX] = col
    return out


class HeldEnergySystem:
    """The leg with the law's E held in stance (``hold`` in 'touchdown', 'midstance'); the
    engine's state is ``[x, E_h]`` (13 numbers)."""

    state_dim = NX + 1

    def __init__(self, leg, hold: str):
        if hold not in HOLDS[1:]:
            raise ValueError(f"readings.law_energy_hold: {hold!r}; allowed here: "
                             f"{', '.join(repr(h) for h in HOLDS[1:])}")
        p = leg.params
        self.hold = hold
        self.held = HeldEnergy()
        self.inner = LegHybridSystem(leg, ground_law=GroundController(
            p.control, p.readings, self.held, hip_rest_angle(leg)))
        #: the law's E of the current state (T + U, or 2T + U by reading): what is measured
        self.measure = self.inner.law_energy
        self.com_vz = ComVerticalVelocity(self.inner.model, self.inner.data)
        self.leg, self.ground, self.mass = leg, self.inner.ground, self.inner.mass
        self.primary, self.limits = self.inner.primary, self.inner.limits
        self._modes: dict[Hashable, _Mode] = {}

    # ---------------------------------------------------------------- the state
    def engine_state(self, x: np.ndarray) -> np.ndarray:
        """[x, E(x)] for a leg state x (12; a 13-state is returned as it is). The value
        before an impact is a placeholder: the impact sets it."""
        x = np.asarray(x, dtype=float)
        return x.copy() if x.size == NX + 1 else _pad(x, self.measure.value(x))

    def _x(self, y: np.ndarray) -> np.ndarray:
        """The leg's state of y, with the held value handed to the ground law."""
        if y.size == NX + 1:
            self.held.E = float(y[EH])
            return y[:NX]
        # a 12-state: the law sees E of that state (nothing held yet)
        self.held.E = self.measure.value(y)
        return y

    def measured(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        """(E, dE/dx) of the law's E at the leg state x: the value a reset holds."""
        return self.measure.value_and_gradient(x)

    # ---------------------------------------------------------------- consumer methods
    def impact(self, y: np.ndarray, contacts=None) -> np.ndarray:
        """The touchdown reset in the shape of y: 12 -> x+; 13 -> [x+, E(x+)]."""
        xp = self.inner.impact(self._x(y), contacts)
        return xp if y.size == NX else _pad(xp, self.measure.value(xp))

    def impact_jacobian(self, y: np.ndarray, contacts=None) -> np.ndarray:
        """d impact / dy: 12 x 12, or 13 x 13 [[G, 0], [dE(x+) G, 0]]."""
        x = self._x(y)
        G = self.inner.impact_jacobian(x, contacts)
        if y.size == NX:
            return G
        return self._measuring_jacobian(G, self.inner.impact(x, contacts))

    @staticmethod
    def _measured_rows(G: np.ndarray, dE: np.ndarray) -> np.ndarray:
        J = np.zeros((NX + 1, NX + 1))
        J[:NX, :NX] = G
        J[EH, :NX] = dE.dot(G)
        return J

    def _measuring_jacobian(self, G: np.ndarray, x_plus: np.ndarray) -> np.ndarray:
        return self._measured_rows(G, self.measured(x_plus)[1])

    def stance_after_impact(self, y: np.ndarray, contacts=None) -> Hashable:
        return self.inner.stance_after_impact(self._x(y), contacts)

    def impulse(self, y: np.ndarray, contacts=None) -> np.ndarray:
        return self.inner.impulse(self._x(y), contacts)

    def flight_rhs(self, y: np.ndarray) -> np.ndarray:
        f = self.inner.flight_rhs(self._x(y))
        return f if y.size == NX else _pad(f)

    def section_normal(self, y: np.ndarray) -> np.ndarray:
        h = self.inner.section_normal(self._x(y))
        return h if y.size == NX else _pad(h)

    def energy(self, y: np.ndarray) -> float:
        """E = T + U of the leg's state [J] (the mechanical energy, not the held value)."""
        return self.inner.energy(y[:NX])

    def contact_force(self, y: np.ndarray, key: Hashable) -> np.ndarray:
        """[F_t, F_n] on the first contact, the law acting with the held value of y."""
        return self.inner.contact_force(self._x(y), key)

    def contact_forces(self, y: np.ndarray, key: Hashable) -> np.ndarray:
        return self.inner.contact_forces(self._x(y), key)

    def normal_force(self, y: np.ndarray, key: Hashable, k: int = 0) -> float:
        return self.inner.normal_force(self._x(y), key, k)

    def control_torques(self, y: np.ndarray, mode: Hashable) -> np.ndarray:
        """The control torques of (3)-(9) at y in ``mode`` (the ground law with E_h)."""
        return self.inner.control_torques(self._x(y), mode)

    def held_energy(self, y: np.ndarray) -> float:
        """E_h of an engine state [J]."""
        return float(y[EH])

    # ---------------------------------------------------------------- modes
    def mode(self, key: Hashable) -> _Mode:
        m = self._modes.get(key)
        if m is None:
            m = self._modes[key] = self._make_mode(key)
        return m

    def _make_mode(self, key: Hashable) -> _Mode:
        inner = self.inner.mode(key)
        x_of = self._x

        def rhs(y):
            return _pad(inner.rhs(x_of(y)))

        stance = is_stance(key)
        if key == FLIGHT:    # the flight law does not read E: E_h rides along
            def both(y):
                f, J = inner.rhs_and_jacobian(x_of(y))
                return _pad(f), _pad_matrix(J)
        elif inner.analytic:
            dtau = self.inner.ground_controller.energy_torque_column(key)
            jac = self.inner.jacobians

            def both(y):
                f, J, col = jac.stance_rhs_torque_derivative(x_of(y), key, dtau)
                return _pad(f), _pad_matrix(J, col)
        else:
            def both(y):
                return rhs(y), central_differences(rhs, y)
        trs = [self._transition(tr, key, inner) for tr in inner.transitions]
        if stance and self.hold == "midstance":
            trs.insert(0, self._midstance(key))
        return _Mode(key, rhs, tuple(trs), inner.max_duration, inner.timeout_status,
                     rhs_jac_fn=both, analytic=inner.analytic)

    def _transition(self, tr: Transition, key: Hashable, inner: _Mode) -> Transition:
        """The inner transition on the 13-state: guard and target read E_h; a reset keeps
        it, except the impact that starts a stance, which measures it."""
        g, x_of = tr.guard, self._x

        def fn(y, g=g):
            return g.fn(x_of(y))

        grad = None if g.grad is None else self._guard_gradient(g, key, inner)
        measures = key == FLIGHT and tr.reset is not _identity  # an impact starting a stance
        target = None if tr.target is None else (lambda y, t=tr.target: t(x_of(y)))
        if measures and tr.target is not None:
            def target(y, t=tr.target, r=tr.reset):
                # the stance it leads to is decided with the value the impact sets
                x = x_of(y)
                E = self.measure.value(r(x))
                self.held.E = E
                return t(x)
        kw = {}
        if tr.reset is not _identity:

            def reset(y, r=tr.reset, measures=measures):
                xp = r(x_of(y))
                return _pad(xp, self.measure.value(xp) if measures else y[EH])

            def reset_jacobian(y, r=tr.reset, rj=tr.reset_jacobian, measures=measures):
                x = x_of(y)
                G = np.eye(NX) if rj is None else rj(x)
                if measures:
                    return self._measuring_jacobian(G, r(x))
                J = _pad_matrix(G)
                J[EH, EH] = 1.0
                return J
            kw = dict(reset=reset, reset_jacobian=reset_jacobian)
        return Transition(Guard(g.name, fn, g.direction, grad=grad), target=target,
                          status=tr.status, name_of=tr.name_of, **kw)

    def _guard_gradient(self, g: Guard, key: Hashable, inner: _Mode):
        """h_y of an inner guard with an analytic h_x: the lift-off guard's d F_n/dE_h from
        the torque column; the switches, touchdowns and falls do not read E; any other
        guard gets its E_h derivative by central differences (the guards are affine in E_h)."""
        x_of = self._x
        if g.name.startswith("liftoff") and inner.analytic:
            cset = self.inner.contact_set_of(key)
            k = next(i for i, c in enumerate(cset.contacts) if c.point.liftoff_event == g.name)
            dtau = self.inner.ground_controller.energy_torque_column(key)
            jac = self.inner.jacobians
            return lambda y: jac.liftoff_gradient(x_of(y), key, k, dtau)
        if g.name.startswith(("switch_", "touchdown", "fall_")):
            return lambda y: _pad(g.grad(x_of(y)))

        def grad(y):
            h = g.grad(x_of(y))
            d = 1e-3 * max(1.0, abs(y[EH]))
            yp, ym = y.copy(), y.copy()
            yp[EH] += d
            ym[EH] -= d
            return _pad(h, (g.fn(x_of(yp)) - g.fn(x_of(ym))) / (2 * d))
        return grad

    def _midstance(self, key: Hashable) -> Transition:
        """The CoM's lowest point (z_G' = 0 upward): E_h := E(x), the mode unchanged."""
        x_of, vz = self._x, self.com_vz

        def reset(y):
            x = x_of(y)
            return _pad(x, self.measure.value(x))

        def reset_jacobian(y):
            return self._measured_rows(np.eye(NX), self.measured(x_of(y))[1])

        return Transition(Guard(MIDSTANCE, lambda y: vz.value(y[:NX]), +1,
                                grad=lambda y: _pad(vz.gradient(y[:NX]))),
                          target=lambda y, key=key: key, reset=reset,
                          reset_jacobian=reset_jacobian)
