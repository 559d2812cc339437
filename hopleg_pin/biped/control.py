"""The running biped's controller: the paper's laws per leg and per phase, generalised, and
the laws the paper does not print, each named (docs/EQUATIONS.md, "The running biped").

The description relabels the legs at every touchdown of the strike toe, so in its
coordinates the leg ``l`` is always the one that stands (or has just left the ground) and
``r`` the one that swings and lands next. Per phase:

stance on toe_l (Raibert's three parts: height by energy, speed by foot placement, attitude
by the stance hip)
  - stance ankle and knee: the springs (2) and the energy laws (7)-(8),
    ``-P_E (E - E0) sgn(q')`` (E: the whole body's kinetic and gravitational energy and the
    stance leg's spring energy), the sign pair the controller's state;
  - stance hip: the torso's pitch held by a PD, ``tau = torso_Kp (pitch - pitch_ref) +
    torso_Kd pitch' - tau_swing_hip`` (the role of (9) on a real body: the torso feels the PD
    alone, the swing hip's reaction cancelled);
  - swing leg r: the swing laws below.
flight
  - leading leg r: the ankle and knee springs with the damping (3)-(4) (the paper's flight
    legs), the foot placement (5)-(6) at its hip: ``tau = -[P (x_T - (x_G + x_D)) +
    D (x_T' - x_G')]``, ``x_D = P_Pi Pi_T - K_v`` with Pi_T the whole body's angular
    momentum about the leading toe T (positive running forward);
  - trailing leg l: the swing laws.
swing laws (not in the paper)
  - hip: the thigh's angle from the vertical (positive forward) to ``swing_thigh_deg`` by a
    PD (``swing_Kp``, ``swing_Kd``); in flight the trailing hip is only damped
    (``flight_trailing_hip = "damp"``: its reaction would pitch the torso, which nothing
    can hold in flight) or the same PD (``"swing"``);
  - knee and ankle: the springs with their rest angles moved to ``swing_knee_deg`` and
    ``swing_ankle_deg`` (joint angles; a series-elastic reading: the motor sets the spring's
    rest, the knee flexes to clear the ground), damped by D_C, D_B.

Units: torques N m; angles rad inside (``*_deg`` options in degrees); see the [controller]
table of ``hopleg_pin/data/biped_deleva1996_male.toml`` for each gain's unit.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from ..robot.description import RobotError
from .body import SIDES, load_body, rest_angles

__all__ = ["RunningLaws", "GAINS"]

#: the gains of the [controller] table: name -> unit
GAINS = {"E0": "J", "PE": "N m/J", "P": "N m/m", "D": "N m s/m", "P_Pi": "m/(kg m^2/s)",
         "Kv": "m", "DB": "N m s/rad", "DC": "N m s/rad", "torso_Kp": "N m/rad",
         "torso_Kd": "N m s/rad", "torso_pitch_deg": "deg", "swing_Kp": "N m/rad",
         "swing_Kd": "N m s/rad", "swing_thigh_deg": "deg", "swing_knee_deg": "deg",
         "swing_ankle_deg": "deg"}


def _sign(x: float) -> int:
    return 1 if x >= 0.0 else -1


class RunningLaws:
    """The biped's laws (see the module doc) as a runner controller."""

    def __init__(self, model, options):
        src = model.params.source
        missing = [g for g in GAINS if not isinstance(getattr(options, g, None), float)]
        if missing:
            raise RobotError(f"{src}: controller.{missing[0]}: missing; allowed: a number in "
                             f"{GAINS[missing[0]]}")
        self.body = load_body(model.params)
        self.m = model
        self.nq = model.nq
        ix = model.index
        self.pitch = ix["pitch"]
        self.j = {s: (ix[f"hip_{s}"], ix[f"knee_{s}"], ix[f"ankle_{s}"]) for s in SIDES}
        self.toe = {s: model._frame(f"toe_{s}", f"toe_{s}") for s in SIDES}
        d = model.params.model
        self.side_of = {d.stance: "l", d.strike: "r"}
        o = options
        self.o = o
        sp = self.body.springs
        self.kB, self.kC = sp.kB, sp.kC
        self.ankle_rest, self.knee_rest = rest_angles(sp)
        self.pitch_ref = math.radians(o.torso_pitch_deg)
        self.thigh_ref = math.radians(o.swing_thigh_deg)
        self.knee_swing = math.radians(o.swing_knee_deg)
        self.ankle_swing = math.radians(o.swing_ankle_deg)
        self.mass = model.total_mass
        law = getattr(o, "energy_law", "sgn")
        if law not in ("sgn", "rate"):
            raise RobotError(f"{src}: controller.energy_law: got {law!r}; allowed: 'sgn' (the "
                             f"paper's (7)-(8)) or 'rate' (sgn(q') replaced by q' in rad/s)")
        self.rate_law = law == "rate"
        # the trailing leg's hip in flight: 'swing' (the swing PD) or 'damp' (damping only)
        self.flight_trailing_hip = getattr(o, "flight_trailing_hip", "swing")

    # ------------------------------------------------------------------ signals
    def energy(self, q, v, stance: str = "l") -> float:
        """The law's E: kinetic + gravitational energy of the whole body and the stance
        leg's spring energy [J]."""
        T, U = self.m.energy(np.concatenate([q, v]))
        _, k, a = self.j[stance]
        return T + U + 0.5 * self.kB * (q[a] - self.ankle_rest) ** 2 + \
            0.5 * self.kC * (q[k] - self.knee_rest) ** 2

    def momentum_about(self, q, v, frame: int) -> float:
        """The angular momentum of the whole body about the point ``frame`` [kg m^2/s],
        positive for forward running (clockwise in the x-z plane seen from +y... i.e. the
        world y component)."""
        m, d = self.m.model, self.m.data
        hg = pin.computeCentroidalMomentum(m, d, q, v)
        G = d.com[0]
        vG = hg.linear / self.mass
        p = self.m.point(q, frame)
        r = (G[0] - p[0], G[2] - p[1])
        return float(hg.angular[1] + self.mass * (r[1] * vG[0] - r[0] * vG[2]))

    def placement_target(self, q, v) -> float:
        """x_D of (6) for the leading toe: P_Pi Pi_T - K_v [m]."""
        return self.o.P_Pi * self.momentum_about(q, v, self.toe["r"]) - self.o.Kv

    # ------------------------------------------------------------------ laws
    def _swing(self, tau, q, v, s):
        h, k, a = self.j[s]
        o = self.o
        beta = q[self.pitch] + q[h]          # the thigh's angle from the vertical
        dbeta = v[self.pitch] + v[h]
        tau[h] = -o.swing_Kp * (beta - self.thigh_ref) - o.swing_Kd * dbeta
        tau[k] = -self.kC * (q[k] - self.knee_swing) - o.DC * v[k]
        tau[a] = -self.kB * (q[a] - self.ankle_swing) - o.DB * v[a]

    def _leading(self, tau, q, v, s):
        h, k, a = self.j[s]
        o = self.o
        tau[k] = -self.kC * (q[k] - self.knee_rest) - o.DC * v[k]
        tau[a] = -self.kB * (q[a] - self.ankle_rest) - o.DB * v[a]
        m, d = self.m.model, self.m.data
        G = pin.centerOfMass(m, d, q, v)
        vG = d.vcom[0]
        T = self.m.point(q, self.toe[s])
        dT = self.m.point_jacobian(q, self.toe[s]) @ v
        xD = self.placement_target(q, v)
        tau[h] = -(o.P * (T[0] - (G[0] + xD)) + o.D * (dT[0] - vG[0]))

    def _stance(self, tau, q, v, s, signs):
        h, k, a = self.j[s]
        o = self.o
        c = -o.PE * (self.energy(q, v, s) - o.E0)
        if signs is None:        # the rate law: sgn(q') replaced by q' / (1 rad/s)
            fa, fk = v[a], v[k]
        else:
            fa, fk = signs
        tau[k] = -self.kC * (q[k] - self.knee_rest) + c * fk
        tau[a] = -self.kB * (q[a] - self.ankle_rest) + c * fa

    def torques(self, q, v, mode) -> np.ndarray:
        tau = np.zeros(self.nq)
        if mode.phase == "flight":
            self._leading(tau, q, v, "r")
            self._swing(tau, q, v, "l")
            if self.flight_trailing_hip == "damp":
                h = self.j["l"][0]
                tau[h] = -self.o.swing_Kd * v[h]
            return tau
        s = self.side_of[mode.contact]
        w = "r" if s == "l" else "l"
        self._swing(tau, q, v, w)
        self._stance(tau, q, v, s, mode.state)
        o = self.o
        h = self.j[s][0]
        tau[h] = o.torso_Kp * (q[self.pitch] - self.pitch_ref) + o.torso_Kd * v[self.pitch] \
            - tau[self.j[w][0]]
        return tau

    # ------------------------------------------------------------------ the sign pair
    def enter(self, q, v, phase, contact):
        """A stance starts with the signs of the stance ankle's and knee's rates."""
        if phase != "stance" or self.rate_law:
            return None
        _, k, a = self.j[self.side_of[contact]]
        return (_sign(v[a]), _sign(v[k]))

    def switches(self, mode):
        if mode.phase != "stance" or self.rate_law:
            return []
        _, k, a = self.j[self.side_of[mode.contact]]
        sa, sk = mode.state
        return [("switch_ankle", lambda q, v: v[a], -sa, (-sa, sk)),
                ("switch_knee", lambda q, v: v[k], -sk, (sa, -sk))]
