"""The state's named indices and the ONE map between paper and Pinocchio coordinates.

Paper coordinates (MODEL_NOTES): ``q = [xA, zA, th1, th12, th23, thr]`` with thr the absolute
wheel angle, state ``x = [q, v]`` (12 numbers). Pinocchio coordinates are the joint angles of
the URDF chain ``[x_A, z_A, foot, ankle, knee, hip]``. The two are related by a constant
affine map

    q_pin = T q + c,   v_pin = T v,   a_pin = T qdd,   H = T^T H_pin T,   Q = T^T tau_pin,

written here once (``T_PIN``, ``C_PIN``, ``T_INV``) and applied by :func:`to_pin`,
:func:`from_pin`, :func:`state_to_pin` (the fast one, used in every right-hand side) and
:func:`accel_to_paper`. The rows of T for the ankle and knee are unit vectors, so a torque on
those joints is the generalized force on th12, th23; the hip torque M_D acts +M_D on the
wheel and -M_D on the thigh.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["XA", "ZA", "TH1", "TH12", "TH23", "THR", "DXA", "DZA", "DTH1", "DTH12", "DTH23",
           "DTHR", "NQ", "NX", "T_PIN", "C_PIN", "T_INV", "K_PIN", "C_STATE", "to_pin",
           "from_pin", "state_to_pin", "accel_to_paper", "GAMMA_Q", "ANKLE", "KNEE", "HIP"]

# ---- named indices of x = [q, v] (paper coordinates)
XA, ZA, TH1, TH12, TH23, THR = range(6)             # positions [m, m, rad, rad, rad, rad]
DXA, DZA, DTH1, DTH12, DTH23, DTHR = range(6, 12)   # their velocities
NQ, NX = 6, 12
# ---- Pinocchio joint indices of the actuated joints (torque vectors are in joint order)
ANKLE, KNEE, HIP = 3, 4, 5

# q_pin = T q + c (see leg/body/urdf.py for the link frames this follows from)
T_PIN = np.array([
    [1, 0, 0, 0, 0, 0],     # x_A
    [0, 1, 0, 0, 0, 0],     # z_A
    [0, 0, -1, 0, 0, 0],    # foot   = -th1            (psi1 = pi + foot = pi - th1)
    [0, 0, 0, 1, 0, 0],     # ankle  = th12            (psi2 = th12 - th1)
    [0, 0, 0, 0, 1, 0],     # knee   = th23 - pi       (psi3 = th12 + th23 - th1 - pi)
    [0, 0, 1, -1, -1, 1],   # hip    = thr - psi3      (wheel relative to thigh)
], dtype=float)
C_PIN = np.array([0.0, 0.0, 0.0, 0.0, -math.pi, math.pi])
T_INV = np.ascontiguousarray(np.linalg.inv(T_PIN))   # exact: entries 0, +-1
#: blockdiag(T, T): [q_pin, v_pin] = K x + C_STATE (the state map and its Jacobian)
K_PIN = np.zeros((NX, NX))
K_PIN[:NQ, :NQ] = T_PIN
K_PIN[NQ:, NQ:] = T_PIN
C_STATE = np.concatenate((C_PIN, np.zeros(NQ)))
#: gradient of the tiptoe position gamma = [xA, zA] in paper coordinates (constant)
GAMMA_Q = np.eye(2, NQ)


def to_pin(q: np.ndarray, v: np.ndarray | None = None):
    """Paper -> Pinocchio coordinates: q_pin (and v_pin)."""
    qp = T_PIN.dot(q) + C_PIN
    return qp if v is None else (qp, T_PIN.dot(v))


def from_pin(qp: np.ndarray, vp: np.ndarray | None = None):
    """Pinocchio -> paper coordinates: q (and v)."""
    q = T_INV.dot(qp - C_PIN)
    return q if vp is None else (q, T_INV.dot(vp))


def state_to_pin(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(q_pin, v_pin) of the state x = [q, v]: one product, views of one array."""
    xp = K_PIN.dot(x)
    xp += C_STATE
    return xp[:NQ], xp[NQ:]


def accel_to_paper(a_pin: np.ndarray) -> np.ndarray:
    """qdd = T^-1 a_pin (the map is affine with constant T: accelerations map by T^-1)."""
    return T_INV.dot(a_pin)
