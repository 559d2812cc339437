"""Toy hybrid systems with closed-form answers, built on ``hopleg_pin.hybrid.engine``.

* :func:`bouncing_ball` — a ball on a table, state ``[z, zdot]`` (m, m/s), one mode
  ``'flight'`` with an impact (``zdot+ = -e zdot- + kick``) and an apex event (identity reset,
  same vector field). With ``kick > 0`` the apex map has the stable fixed point
  ``H* = (kick / (1 - e))^2 / (2 g)`` with multiplier ``e``; with ``kick = 0`` the apex height
  shrinks by ``e^2`` per bounce.
* :func:`coulomb_oscillator` — ``x'' = -k x - mu sgn(x')``, state ``[x, xdot]``; modes
  ``'right'`` (xdot > 0) and ``'left'`` (xdot < 0) switch at ``xdot = 0`` with an identity reset
  but a jump ``2 mu`` of the acceleration, so the switch's saltation matrix is not ``I``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Hashable, Sequence

import numpy as np

from hopleg_pin.hybrid.engine import Guard, RunStatus, Transition

G = 9.81  # m/s^2


@dataclass
class ToyMode:
    """A mode of the engine's ``Mode`` protocol from plain callables."""

    key: Hashable
    rhs_fn: Callable[[np.ndarray], np.ndarray]
    jac_fn: Callable[[np.ndarray], np.ndarray]
    transitions: Sequence[Transition] = field(default_factory=tuple)
    max_duration: float = 100.0
    timeout_status: RunStatus = RunStatus.TIME_LIMIT

    def rhs(self, x):
        return self.rhs_fn(x)

    def jacobian(self, x):
        return self.jac_fn(x)


@dataclass
class ToySystem:
    modes: dict

    def mode(self, key):
        return self.modes[key]


# ---------------------------------------------------------------------------- bouncing ball

def bouncing_ball(e: float = 0.8, kick: float = 0.0, g: float = G) -> ToySystem:
    """Ball with restitution ``e`` (-) and an upward velocity ``kick`` (m/s) added at impact."""

    def rhs(x):
        return np.array([x[1], -g])

    def jac(x):
        return np.array([[0.0, 1.0], [0.0, 0.0]])

    impact = Transition(
        guard=Guard("impact", lambda x: x[0], -1, grad=lambda x: np.array([1.0, 0.0])),
        target=lambda x: "flight",
        reset=lambda x: np.array([x[0], -e * x[1] + kick]),
        reset_jacobian=lambda x: np.diag([1.0, -e]))
    apex = Transition(
        guard=Guard("apex", lambda x: x[1], -1, grad=lambda x: np.array([0.0, 1.0])),
        target=lambda x: "flight")
    flight = ToyMode("flight", rhs, jac, (impact, apex), max_duration=100.0,
                     timeout_status=RunStatus.NO_TOUCHDOWN)
    return ToySystem({"flight": flight})


def ball_fixed_point(e: float, kick: float, g: float = G) -> float:
    """Apex height H* (m) of the kicked ball's period-one orbit."""
    return (kick / (1.0 - e)) ** 2 / (2.0 * g)


def ball_one_bounce_monodromy(H: float, e: float, g: float = G) -> np.ndarray:
    """Closed-form fixed-time monodromy from apex (H, 0) over one bounce to the next apex.

    Derived from the explicit solution ``x(T; z0, v0)`` with the impact time
    ``t_I = (v0 + sqrt(v0^2 + 2 g z0)) / g`` (no saltation formula involved)."""
    w = math.sqrt(2.0 * g * H)  # impact speed
    return np.array([[e * e, 0.0], [(1.0 + e) * g / w, 1.0]])


# ---------------------------------------------------------------------- Coulomb oscillator

def coulomb_oscillator(k: float = 1.0, mu: float = 0.1) -> ToySystem:
    """Unit mass, stiffness ``k`` (1/s^2), dry friction acceleration ``mu`` (m/s^2)."""

    def jac(x):
        return np.array([[0.0, 1.0], [-k, 0.0]])

    v_guard_down = Guard("v=0 (right->left)", lambda x: x[1], -1,
                         grad=lambda x: np.array([0.0, 1.0]))
    v_guard_up = Guard("v=0 (left->right)", lambda x: x[1], +1,
                       grad=lambda x: np.array([0.0, 1.0]))
    right = ToyMode("right", lambda x: np.array([x[1], -k * x[0] - mu]), jac,
                    (Transition(v_guard_down, target=lambda x: "left"),))
    left = ToyMode("left", lambda x: np.array([x[1], -k * x[0] + mu]), jac,
                   (Transition(v_guard_up, target=lambda x: "right"),))
    return ToySystem({"right": right, "left": left})


def coulomb_monodromy(X: float, tau: float, k: float = 1.0, mu: float = 0.1) -> np.ndarray:
    """Closed-form fixed-time monodromy of the Coulomb oscillator started at rest at
    ``x = X > 3 mu / k`` in mode ``'left'``, over half a period ``pi / omega`` (one switch at
    ``x_s = -X + 2 mu / k``) plus ``tau`` in mode ``'right'``.

    Each mode is a harmonic oscillator about a shifted centre, so ``Phi(t)`` is the rotation
    ``R(t)``; the switch contributes ``diag(1, a+ / a-)`` with ``a- = kX - mu`` and
    ``a+ = kX - 3 mu`` the accelerations just before and after it."""
    w = math.sqrt(k)

    def R(t):
        return np.array([[math.cos(w * t), math.sin(w * t) / w],
                         [-w * math.sin(w * t), math.cos(w * t)]])

    S = np.diag([1.0, (k * X - 3 * mu) / (k * X - mu)])
    return R(tau) @ S @ R(math.pi / w)
