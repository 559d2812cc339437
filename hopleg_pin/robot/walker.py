"""A walker as a hybrid system for the generic engine (:mod:`..hybrid.engine`).

One mode, ``stance``: the stance contact pinned, the controller's torques (none for a
passive walker). One transition, the strike: the strike contact's height above the ground
crosses zero downward while it is at least ``ahead_by`` ahead of the stance contact (the
guard is armed by that condition, so the swing foot passing through the ground at
mid-swing is no event); its reset is the plastic impact of the strike contact with the old
stance contact released, followed by the relabelling that makes the strike contact the
stance contact again. The reset changes q as well as v, so the saltation matrix's g_x is
not the identity.

The vector field's Jacobian is analytic (:data:`JACOBIANS` = "analytic"): Pinocchio's
derivatives of the KKT solve (:meth:`.model.RigidModel.pinned_acceleration_derivatives`)
chained with the controller's ``torques_jacobian(q, v)`` (nq x 2nq) if it has one, else with
central differences of its torques alone. ``JACOBIANS = "fd"`` takes central differences of
the whole right-hand side instead (the path the tests hold the analytic one against). The
reset's Jacobian is a central difference of the one law (the impact). The tests hold these
against finite differences of whole steps, and the multipliers against closed forms and an
independent computation.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Hashable

import numpy as np

from ..hybrid.engine import Guard, RunStatus, Transition, central_differences
from .description import RobotError, RobotParams, load_controller
from .model import RigidModel

__all__ = ["WalkerSystem", "StanceMode", "default_scale"]

STANCE = "stance"
#: central-difference step of the laws' Jacobians (relative): about eps^(1/3), where the
#: truncation (h^2 f''') and the round-off (eps / h) of a smooth law balance at ~1e-11
_FD = 6e-6
#: "analytic": the vector fields' Jacobians from Pinocchio's derivatives and the
#: controller's torques_jacobian; "fd": central differences of the whole right-hand side
#: (read at each call, so a script can time both in one process)
JACOBIANS = "analytic"


def _fd(fn, x):
    return central_differences(fn, x, _FD * np.maximum(np.abs(x), 1.0))


@dataclass
class StanceMode:
    key: Hashable
    transitions: tuple
    max_duration: float
    timeout_status: RunStatus
    system: "WalkerSystem"

    def rhs(self, x):
        return self.system.rhs(x)

    def jacobian(self, x):
        return self.system.rhs_jacobian(x)

    def rhs_and_jacobian(self, x):
        return self.system.rhs_and_jacobian(x)


class WalkerSystem:
    """The hybrid system of a robot description (see the module doc)."""

    def __init__(self, params: RobotParams):
        self.params = params
        self.body = RigidModel(params)
        self.nq = self.body.nq
        self.state_dim = 2 * self.nq
        cls = load_controller(params.model.controller, params.source)
        self.controller = None
        if cls is not None:
            try:
                self.controller = cls(self.body) if params.controller is None else \
                    cls(self.body, params.controller)
            except Exception as e:   # a user class: any failure is an input error
                raise RobotError(f"{params.source}: model.controller: "
                                 f"{params.model.controller}(model) failed: {e}") from None
        self.ground = self.body.ground
        b = self.body
        self.strike_guard = Guard(params.model.section, self.strike_height, -1,
                                  when=lambda x: b.ahead(x[:self.nq]) >= params.model.ahead_by)
        fall = Guard("fall", self.com_height, -1)
        self._mode = StanceMode(STANCE, (Transition(self.strike_guard, lambda x: STANCE,
                                                    self.reset, self.reset_jacobian),
                                         Transition(fall, status=RunStatus.FELL)),
                                params.limits.max_step_time, RunStatus.NO_TOUCHDOWN, self)

    def mode(self, key):
        return self._mode

    # ------------------------------------------------------------------ the laws
    def torques(self, x) -> np.ndarray:
        if self.controller is None:
            return np.zeros(self.nq)
        tau = np.asarray(self.controller.torques(x[:self.nq], x[self.nq:]), dtype=float)
        if tau.shape != (self.nq,):
            raise RobotError(f"{self.params.source}: model.controller: torques returned shape "
                             f"{tau.shape}; allowed: ({self.nq},)")
        return tau

    def rhs(self, x) -> np.ndarray:
        q, v = x[:self.nq], x[self.nq:]
        a, _ = self.body.pinned_acceleration(q, v, self.torques(x))
        return np.concatenate([v, a])

    def torques_jacobian(self, x) -> np.ndarray:
        """d torques / dx (nq x 2nq): the controller's ``torques_jacobian(q, v)``, else
        central differences of its torques (zero without a controller)."""
        n = self.nq
        if self.controller is None:
            return np.zeros((n, 2 * n))
        tj = getattr(self.controller, "torques_jacobian", None)
        if tj is None:
            return _fd(self.torques, x)
        return _checked_jacobian(tj(x[:n], x[n:]), n, self.params.source)

    def rhs_and_jacobian(self, x) -> tuple[np.ndarray, np.ndarray]:
        """(rhs(x), its Jacobian) by :data:`JACOBIANS`."""
        if JACOBIANS == "fd":
            return self.rhs(x), self.rhs_jacobian_fd(x)
        n = self.nq
        q, v = x[:n], x[n:]
        a, _, da_dq, da_dv, da_dtau, *_ = self.body.pinned_acceleration_derivatives(
            q, v, self.torques(x))
        return np.concatenate([v, a]), _field_jacobian(n, da_dq, da_dv, da_dtau,
                                                       self.torques_jacobian(x))

    def rhs_jacobian(self, x) -> np.ndarray:
        if JACOBIANS == "fd":
            return self.rhs_jacobian_fd(x)
        return self.rhs_and_jacobian(x)[1]

    def rhs_jacobian_fd(self, x) -> np.ndarray:
        """Central differences of the whole right-hand side."""
        return _fd(self.rhs, x)

    def contact_force(self, x, key=None) -> np.ndarray:
        """(f_x, f_z) of the ground on the stance contact [N] (one mode: ``key`` unused)."""
        q, v = x[:self.nq], x[self.nq:]
        return self.body.pinned_acceleration(q, v, self.torques(x))[1]

    def com_height(self, x) -> float:
        """CoM height above the ground minus ``limits.fall_height`` (the fall guard) [m]."""
        c = self.body.com(x[:self.nq])
        return self.ground.distance(c[0], c[1]) - self.params.limits.fall_height

    def strike_height(self, x) -> float:
        return self.body.height(x[:self.nq], self.body.strike)

    def impact(self, x) -> np.ndarray:
        """The strike without the relabelling: v+ of the plastic impact."""
        q, v = x[:self.nq], x[self.nq:]
        v_plus, _ = self.body.plastic_impact(q, v, self.body.strike)
        return np.concatenate([q, v_plus])

    def reset(self, x) -> np.ndarray:
        return self.body.relabel(self.impact(x))

    def reset_jacobian(self, x) -> np.ndarray:
        return _fd(self.reset, x)

    def energy(self, x) -> float:
        T, U = self.body.energy(x)
        return T + U

    def section_normal(self, x) -> np.ndarray:
        return central_differences(self.strike_height, x)[0]


def _checked_jacobian(J, n: int, source) -> np.ndarray:
    J = np.asarray(J, dtype=float)
    if J.shape != (n, 2 * n):
        raise RobotError(f"{source}: model.controller: torques_jacobian returned shape "
                         f"{J.shape}; allowed: ({n}, {2 * n})")
    return J


#: [[0, I], [0, 0]] of each n: the first block row of every field's Jacobian (read-only)
_TOP: dict = {}


def _field_jacobian(n: int, da_dq, da_dv, da_dtau, dtau_dx) -> np.ndarray:
    """d [v, a] / dx (2n x 2n) of a(q, v, tau(x))."""
    top = _TOP.get(n)
    if top is None:
        top = _TOP[n] = np.zeros((n, 2 * n))
        top[:, n:] = np.eye(n)
        top.flags.writeable = False
    A = np.empty((2 * n, 2 * n))
    A[:n] = top
    np.matmul(da_dtau, dtau_dx, out=A[n:])
    A[n:, :n] += da_dq
    A[n:, n:] += da_dv
    return A


def default_scale(body: RigidModel) -> np.ndarray:
    """Typical magnitudes of the state for Newton's scaling: 0.3 rad or 0.3 m, 1 rad/s or
    m/s (a step of a walker moves its angles by tenths of a radian)."""
    return np.concatenate([np.full(body.nq, 0.3), np.full(body.nq, 1.0)])

