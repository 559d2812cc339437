"""The control laws (3)-(9) with the signs of MODEL_NOTES, as joint torques.

Torques are returned in Pinocchio joint order ``[x_A, z_A, foot, ankle, knee, hip]``: the
ankle and knee torques are the generalized forces on th12 and th23 (their rows of the
coordinate map are unit vectors); the hip torque M_D acts +M_D on the wheel and -M_D on the
thigh. Each law is fixed by its purpose (see tests/test_control.py):

- flight (3)-(4): damping, -D_B th12', -D_C th23';
- flight (5)-(6): M_D = P (xA - (xG + x_Delta)) + D (xA' - xG'), x_Delta = P_Pi Pi_A - K_v;
  a tiptoe ahead of its target gives M_D > 0, which turns the thigh back and so swings the
  foot back;
- ground (7)-(8): -P_E (E - E0) sgn(th12'), -P_E (E - E0) sgn(th23'): power
  -P_E (E - E0)(|th12'| + |th23'|) drives E toward E0; the signs are the mode's explicit
  discrete state, switched by events, never evaluated from the velocity;
- ground (9): M_D = -P_r th_r - D_r th_r'.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..body.leg import C_PIN, Leg
from ..params import Params

__all__ = ["Gains", "flight_torques", "ground_torques", "flight_hip_torque", "FlightSignals"]


@dataclass(frozen=True)
class Gains:
    """The control gains and readings a right-hand side needs, unpacked once."""

    DB: float
    DC: float
    P: float
    D: float
    P_Pi: float
    Kv: float
    PE: float
    E0: float
    Pr: float
    Dr: float
    flight_wheel_hold: float
    wheel_angle_is_hip: bool
    extension_only: bool = False

    @classmethod
    def from_params(cls, p: Params) -> "Gains":
        c = p.control
        return cls(c.DB, c.DC, c.P, c.D, c.P_Pi, c.Kv, c.PE, c.E0, c.Pr, c.Dr,
                   c.flight_wheel_hold, p.readings.stance_wheel_angle == "hip",
                   p.readings.energy_law == "extension_only")


class FlightSignals(NamedTuple):
    """What the flight hip law measures: CoM, tiptoe and Pi_A (a NamedTuple: it is built
    in every right-hand-side call)."""

    xA: float
    xA_dot: float
    xG: float
    xG_dot: float
    Pi_A: float


def flight_hip_torque(g: Gains, s: FlightSignals, thr: float) -> float:
    """M_D in flight, (5)-(6) [N m] (plus the optional wheel hold, 0 in the paper)."""
    x_delta = g.P_Pi * s.Pi_A - g.Kv
    MD = g.P * (s.xA - (s.xG + x_delta)) + g.D * (s.xA_dot - s.xG_dot)
    return MD - g.flight_wheel_hold * thr


def flight_torques(g: Gains, v, s: FlightSignals, thr: float) -> np.ndarray:
    """Control torques in flight, Pinocchio joint order [N m]."""
    return np.array([0.0, 0.0, 0.0, -g.DB * v[3], -g.DC * v[4], flight_hip_torque(g, s, thr)])


def ground_torque_values(g: Gains, q, v, E: float, s12: int, s23: int,
                         hip_rest: float) -> tuple[float, float, float]:
    """(M_B, M_C, M_D) in stance for the sign state (s12, s23) [N m]."""
    a = -g.PE * (E - g.E0)
    if g.extension_only:  # act only while the joint extends: th12' > 0, th23' < 0
        s12, s23 = (s12 if s12 > 0 else 0), (s23 if s23 < 0 else 0)
    if g.wheel_angle_is_hip:
        th = q[5] + q[2] - q[3] - q[4] + C_PIN[5] - hip_rest
        thd = v[5] + v[2] - v[3] - v[4]
    else:
        th, thd = q[5], v[5]
    return a * s12, a * s23, -g.Pr * th - g.Dr * thd


def wheel_angle(g: Gains, q: np.ndarray, hip_rest: float) -> float:
    """theta_r as law (9) reads it: absolute, or the hip angle relative to its rest value."""
    if g.wheel_angle_is_hip:
        return float(q[5] + q[2] - q[3] - q[4] + C_PIN[5] - hip_rest)
    return float(q[5])


def ground_torques(g: Gains, q: np.ndarray, v: np.ndarray, E: float, s12: int, s23: int,
                   hip_rest: float) -> np.ndarray:
    """Control torques in stance for the sign state (s12, s23) = sgn(th12'), sgn(th23')."""
    MB, MC, MD = ground_torque_values(g, q, v, E, s12, s23, hip_rest)
    return np.array([0.0, 0.0, 0.0, MB, MC, MD])


def hip_rest_angle(leg: Leg) -> float:
    """The Pinocchio hip angle of the standing configuration (zero of the 'hip' reading)."""
    return float(Leg.to_pin(leg.standing_configuration())[5])
