"""The vertical hopper's leg force (examples/hopper.toml): a runner controller as hopleg's
robot layer takes it (``Class(model, options)``, ``torques(q, v, mode)``, ``enter``,
``switches``, and the optional ``torques_jacobian(q, v, mode)``: the law is linear).

Stance: a spring of stiffness ``k`` (N/m) and damping ``c`` (N s/m) whose rest length is
``L0`` (m) while the leg compresses and ``L0 + thrust`` (m) once it extends again (Raibert's
thrust): the change at the bottom (l' = 0) is the controller's switch from the state
'compress' to 'push'. Flight: a spring-damper (``k_flight``, ``c_flight``) back to ``L0``.
The force F > 0 pushes body and foot apart.
"""

from __future__ import annotations

import numpy as np


class Hopper:
    def __init__(self, model, options):
        self.leg = model.index["leg"]
        self.nq = model.nq
        o = options
        self.k, self.c, self.L0, self.thrust = o.k, o.c, o.L0, o.thrust
        self.k_flight, self.c_flight = o.k_flight, o.c_flight

    def force(self, l: float, dl: float, mode) -> float:
        """The leg force F (N) at length l (m) and rate dl (m/s) in ``mode``."""
        if mode.phase == "flight":
            return self.k_flight * (self.L0 - l) - self.c_flight * dl
        rest = self.L0 + (self.thrust if mode.state == "push" else 0.0)
        return self.k * (rest - l) - self.c * dl

    def torques(self, q, v, mode):
        tau = np.zeros(self.nq)
        tau[self.leg] = self.force(q[self.leg], v[self.leg], mode)
        return tau

    def torques_jacobian(self, q, v, mode):
        """d torques / d (q, v) (nq x 2nq): -k and -c on the leg's row (without it the robot
        layer takes central differences of :meth:`torques`)."""
        J = np.zeros((self.nq, 2 * self.nq))
        k, c = (self.k_flight, self.c_flight) if mode.phase == "flight" else (self.k, self.c)
        J[self.leg, self.leg] = -k
        J[self.leg, self.nq + self.leg] = -c
        return J

    def enter(self, q, v, phase, contact):
        # a stance starts compressing (the foot has just stopped, the body still falls)
        return "compress" if phase == "stance" else None

    def switches(self, mode):
        if mode.phase == "stance" and mode.state == "compress":
            # the bottom: the leg stops shortening (l' from negative to positive)
            return [("bottom", lambda q, v: v[self.leg], +1, "push")]
        return []
