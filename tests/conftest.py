"""Shared fixtures: the default leg, its hybrid system, and an INDEPENDENT numpy model.

``RefLeg`` is written from the angle definitions of MODEL_NOTES alone (no Pinocchio, no code
from ``hopleg_pin.leg.body``): direction angles

    psi1 = pi - th1           (foot, A -> B)
    psi2 = th12 - th1         (shank, B -> C)
    psi3 = th12 + th23 - th1 - pi   (thigh, C -> D)

segment CoMs at ``com_fraction * l`` from A / B / C along the segment, the wheel (mass m_r,
inertia J_r about D) at D with the absolute angle thr. Only the numbers of the parameter set
(masses, lengths, inertias, springs) are read from ``Params``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hopleg_pin import load_leg, load_params, replace_path

# d psi_i / d q for the three segments and the wheel (constant)
DPSI = np.array([
    [0, 0, -1, 0, 0, 0],   # psi1 = pi - th1
    [0, 0, -1, 1, 0, 0],   # psi2 = th12 - th1
    [0, 0, -1, 1, 1, 0],   # psi3 = th12 + th23 - th1 - pi
    [0, 0, 0, 0, 0, 1],    # wheel: absolute angle thr
], dtype=float)

ZERO_GAINS = ("DB", "DC", "P", "D", "P_Pi", "PE", "Pr", "Dr", "Kv", "flight_wheel_hold")


def _e(psi):
    return np.array([math.cos(psi), math.sin(psi)])


def _ep(psi):
    """d e(psi) / d psi"""
    return np.array([-math.sin(psi), math.cos(psi)])


class RefLeg:
    """Independent Lagrangian model of the leg in paper coordinates."""

    def __init__(self, params):
        b = params.body
        self.g = b.gravity
        self.l = [b.segment_length(i) for i in (1, 2, 3)]
        self.m = [b.segment_mass(i) for i in (1, 2, 3)]
        self.I = [b.segment_inertia(i) for i in (1, 2, 3)]
        self.c = [s.com_fraction for s in b.segments]
        self.mr = b.wheel_mass
        self.Jr = b.wheel.inertia
        self.kB, self.kC = params.kB, params.kC
        self.a12, self.a23 = params.springs.alpha12, params.springs.alpha23
        self.springs_in_energy = params.readings.energy_includes_springs
        self.M = sum(self.m) + self.mr

    @staticmethod
    def psi(q):
        th1, th12, th23 = q[2], q[3], q[4]
        return (math.pi - th1, th12 - th1, th12 + th23 - th1 - math.pi)

    def points(self, q):
        """A, B, C, D, G1, G2, G3 positions (x, z)."""
        p1, p2, p3 = self.psi(q)
        l1, l2, l3 = self.l
        c1, c2, c3 = self.c
        A = np.array([q[0], q[1]])
        B = A + l1 * _e(p1)
        C = B + l2 * _e(p2)
        D = C + l3 * _e(p3)
        return dict(A=A, B=B, C=C, D=D, G1=A + c1 * l1 * _e(p1), G2=B + c2 * l2 * _e(p2),
                    G3=C + c3 * l3 * _e(p3))

    def jacobians(self, q):
        """2x6 Jacobians of G1, G2, G3 and D (the wheel CoM) w.r.t. q."""
        p1, p2, p3 = self.psi(q)
        l1, l2, l3 = self.l
        c1, c2, c3 = self.c
        base = np.zeros((2, 6))
        base[0, 0] = base[1, 1] = 1.0
        t1 = np.outer(_ep(p1), DPSI[0])
        t2 = np.outer(_ep(p2), DPSI[1])
        t3 = np.outer(_ep(p3), DPSI[2])
        JG1 = base + c1 * l1 * t1
        JB = base + l1 * t1
        JG2 = JB + c2 * l2 * t2
        JC = JB + l2 * t2
        JG3 = JC + c3 * l3 * t3
        JD = JC + l3 * t3
        return JG1, JG2, JG3, JD

    def bodies(self, q):
        """(mass, CoM, Jacobian, inertia, dpsi/dq) of foot, shank, thigh, wheel."""
        P = self.points(q)
        J = self.jacobians(q)
        coms = (P["G1"], P["G2"], P["G3"], P["D"])
        masses = (*self.m, self.mr)
        inertias = (*self.I, self.Jr)
        return [(masses[i], coms[i], J[i], inertias[i], DPSI[i]) for i in range(4)]

    def H(self, q):
        H = np.zeros((6, 6))
        for m, _, J, I, dp in self.bodies(q):
            H += m * J.T @ J + I * np.outer(dp, dp)
        return H

    def com(self, q):
        return sum(m * r for m, r, *_ in self.bodies(q)) / self.M

    def gravity_energy(self, q):
        return self.g * sum(m * r[1] for m, r, *_ in self.bodies(q))

    def spring_energy(self, q):
        return 0.5 * (self.kB * (q[3] - self.a12) ** 2 + self.kC * (q[4] - self.a23) ** 2)

    def kinetic_energy(self, q, v):
        T = 0.0
        for m, _, J, I, dp in self.bodies(q):
            vc = J @ v
            T += 0.5 * m * vc @ vc + 0.5 * I * (dp @ v) ** 2
        return T

    def dH(self, q, h=1e-6):
        """dH/dq_k by central differences, shape (6, 6, 6), last index k."""
        out = np.empty((6, 6, 6))
        for k in range(6):
            e = np.zeros(6)
            e[k] = h
            out[:, :, k] = (self.H(q + e) - self.H(q - e)) / (2 * h)
        return out

    def coriolis(self, q, v):
        """C_i = sum_jk (dH_ij/dq_k - 1/2 dH_jk/dq_i) v_j v_k (Christoffel symbols)."""
        dH = self.dH(q)
        a = np.einsum("ijk,j,k->i", dH, v, v)
        b = np.einsum("jki,j,k->i", dH, v, v)
        return a - 0.5 * b

    def angular_momentum_about(self, q, v, p):
        """y component of sum (r - p) x m v + I omega, sign: positive when a CoM above p
        moves forward (+x). omega_y = -dpsi/dt (psi grows from +x toward +z)."""
        L = 0.0
        for m, r, J, I, dp in self.bodies(q):
            vc = J @ v
            d = r - p
            L += m * (d[1] * vc[0] - d[0] * vc[1]) - I * (dp @ v)
        return L


@pytest.fixture(scope="session")
def params():
    return load_params()


@pytest.fixture(scope="session")
def leg(params):
    return load_leg(params)


@pytest.fixture(scope="session")
def ref(params):
    return RefLeg(params)


@pytest.fixture(scope="session")
def system(leg):
    from hopleg_pin.leg.hybrid.leg_system import LegHybridSystem
    return LegHybridSystem(leg)


def params_with(p, **values):
    """replace_path for several control (or dotted) values at once."""
    for k, v in values.items():
        path = k if "." in k else f"control.{k}"
        p = replace_path(p, path, v)
    return p


def conservative_params(p=None):
    """All control gains (and K_v) zero: only gravity and the springs act."""
    p = load_params() if p is None else p
    return params_with(p, **{k: 0.0 for k in ZERO_GAINS})


def random_state(rng, leg, *, spread=0.3, vscale=1.0, descending=None):
    """A random state near the standing configuration (q, v in paper coordinates)."""
    q0 = leg.standing_configuration()
    q = q0 + spread * rng.uniform(-1, 1, 6)
    q[0] = rng.uniform(-1, 1)
    q[1] = rng.uniform(0.0, 0.5)
    q[5] = rng.uniform(-math.pi, math.pi)
    v = vscale * rng.normal(size=6)
    if descending is not None:
        q[1] = 0.0
        v[1] = -abs(v[1]) - 0.3
    return q, v
