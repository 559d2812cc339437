"""Analytic Jacobians of the leg's hybrid system: variational equations and saltation inputs.

All functions take a :class:`~hopleg_pin.hybrid.leg_system.LegHybridSystem` and a state
``x = [q, v]`` in paper coordinates and return derivatives in paper coordinates:

- :func:`flight_jacobian` -- ``d flight_rhs / dx`` (12 x 12), from Pinocchio's ABA
  derivatives chained with the derivatives of the flight laws (3)-(6): springs, damping and
  the hip law with the CoM position/velocity and ``Pi_A`` (both readings of ``pi_a``);
- :func:`stance_jacobian` -- ``d stance_rhs / dx`` (12 x 12), from Pinocchio's constraint
  dynamics derivatives chained with the ground laws (7)-(9): the energy feedback
  ``E(x)`` (with or without the spring energy; ``energy_law`` 'sgn' or 'extension_only')
  and both readings of the wheel angle;
- :func:`liftoff_gradient` -- ``d F_z / dx`` (12), the gradient of the lift-off guard;
- :func:`impact_jacobian` -- ``d impact / dx`` (12 x 12), the touchdown reset (16), from
  Pinocchio's impulse dynamics derivatives (``data.ddq_dq = dv+/dq``,
  ``data.ddq_dv = dv+/dv- - I``), tiptoe velocity rows zeroed as ``impact`` does.

:func:`flight_rhs_jacobian` and :func:`stance_rhs_jacobian` return ``(f, f_x)`` together at
the price of the Jacobian alone (the dynamics is evaluated anyway).

Chain rule used (paper coordinates, ``q_pin = T q + c``, ``v_pin = T v``, T constant)::

    qdd = T^-1 a(q_pin, v_pin, tau(x))
    d qdd/dq = T^-1 (da/dq_pin T + da/dtau dtau/dq)
    d qdd/dv = T^-1 (da/dv_pin T + da/dtau dtau/dv)

Flight: ``h_G = A_g v_pin`` (linear momentum m v_G and angular momentum L_G about the CoM);
``dh_G/dq_pin`` from ``computeCentroidalDynamicsDerivatives``; the CoM Jacobian is
``A_g[:3] / m``. ``Pi_A = s (L_G + r_z p_x - r_x p_z)`` with ``r = G - A`` and ``p`` the
(absolute or tiptoe-relative) linear momentum.

Stance: ``E = T + U``, ``dE/dv = H v``, ``dT/dq = 1/2 v_pin^T d(M v_pin)/dq_pin T`` where
``d(M w)/dq`` is the RNEA derivative at ``(q, 0, w)`` of a gravity-free copy of the model;
``dU/dq = -m g^T J_com T`` (plus the spring energy by reading).

Impact: pin 4.1's ``computeImpulseDynamicsDerivatives`` leaves stale values in the columns
of ``data.dvc_dq`` outside the contact joint's support (ankle, knee, hip) and accumulates
into them on every call, so its ``dv+/dq`` depends on the call history; it is reset before
each call here (tests/test_jacobians.py has the regression test).

All Pinocchio calls reuse the system's ``model``/``data`` (plus one private gravity-free
model copy per system for ``dT/dq``); a per-system workspace is cached, so the module
functions are as cheap as the :class:`LegJacobians` methods. On creation the workspace
checks that its vector fields equal the system's (a changed control law fails loudly).
"""

from __future__ import annotations

import weakref

import numpy as np
import pinocchio as pin

from ..body.leg import C_PIN, T_INV, T_PIN

__all__ = ["LegJacobians", "flight_jacobian", "flight_rhs_jacobian", "stance_jacobian",
           "stance_rhs_jacobian", "liftoff_gradient", "impact_jacobian", "jacobians_for"]

_T = np.ascontiguousarray(T_PIN, dtype=float)
_TINV = np.ascontiguousarray(T_INV, dtype=float)
_TINV_LOW = np.ascontiguousarray(T_INV[2:])        # rows th1..thr of T^-1 (stance)
_ZERO6 = np.zeros(6)
#: d(hip angle)/dq (and d/dv): q5 + q2 - q3 - q4 (the 'hip' reading of law (9))
_HIP_ROW = np.array([0.0, 0.0, 1.0, -1.0, -1.0, 1.0])


class LegJacobians:
    """Workspace and analytic derivatives for one :class:`LegHybridSystem`.

    Gains, readings and spring constants are read once here (a system's parameter set is
    constant); create a new one (or call :func:`jacobians_for`) for a new system. The code
    is written for few numpy calls (each costs about 1 us, as much as a Pinocchio pass).
    """

    def __init__(self, system):
        self.system = system
        leg = system.leg
        self.model = system.model
        self.data = system.data
        self.cmodels, self.cdatas, self.prox = system.cmodels, system.cdatas, system.prox
        # gravity-free copy: its RNEA derivative at (q, 0, w) is exactly d(M(q) w)/dq
        self.model0 = pin.Model(system.model)
        self.model0.gravity = pin.Motion.Zero()
        self.data0 = self.model0.createData()
        self.gains = g = system.gains
        self.m = m = float(system.mass)
        self.mgrav = m * np.array(system.model.gravity.linear, dtype=float)
        self.kB, self.kC = float(leg.kB), float(leg.kC)
        self.a12, self.a23 = float(leg.alpha12), float(leg.alpha23)
        self.springs_in_energy = bool(leg.springs_in_energy)
        self.relative_pi = bool(system.relative_pi)
        self.pi_sign = float(system.pi_sign)
        self.pi_spin_removed = float(system.pi_spin_removed)
        self.hip_rest = float(system.hip_rest)
        self.hip = bool(g.wheel_angle_is_hip)
        self.extension_only = bool(getattr(g, "extension_only", False))
        self._hip_off = float(C_PIN[5]) - self.hip_rest

        K = np.zeros((12, 12))                # blockdiag(T, T): x_pin - [c, 0] = K x
        K[:6, :6] = _T
        K[6:, 6:] = _T
        self._K = K
        self._c12 = np.concatenate((C_PIN, np.zeros(6)))
        self._D = np.empty((6, 12))           # [da/dq_pin, da/dv_pin]
        # chain rule as one product: [da/dq_pin, da/dv_pin, da/dtau[:, 3:]] (6 x 15) times
        # R = [K; dtau/dx rows of ankle, knee, hip] (15 x 12) = da/dx (pin rows)
        self._B = np.empty((6, 15))

        # ---- flight: dtau/dx rows (ankle, knee, hip), constant parts; hip row per call
        self._R_f = np.zeros((15, 12))
        self._R_f[:12] = K
        self._dtau_f = self._R_f[12:]          # view
        self._dtau_f[0, 3] = -self.kB
        self._dtau_f[0, 9] = -g.DB
        self._dtau_f[1, 4] = -self.kC
        self._dtau_f[1, 10] = -g.DC
        self._md_rows = self._dtau_f[2].reshape(2, 6)   # view: [dMD/dq; dMD/dv]
        self._S = np.empty((12, 6))                     # [dh_G/dq_pin; A_g]
        self._W = np.zeros((2, 12))                     # coefficients of the rows of S
        self._J_flight = np.zeros((12, 12))
        self._J_flight[:6, 6:] = np.eye(6)

        # ---- stance: dtau/dx rows (ankle, knee, hip), constant parts
        self._R_s = np.zeros((15, 12))
        self._R_s[:12] = K
        hip_row = self._R_s[14]             # d(tau_hip)/dx, constant
        if self.hip:
            hip_row[:6] = -g.Pr * _HIP_ROW
            hip_row[6:] = -g.Dr * _HIP_ROW
        else:
            hip_row[5] = -g.Pr
            hip_row[11] = -g.Dr
        self._K_PE = g.PE * K
        Kh = np.zeros((18, 12))             # x -> [q_pin - c, v_pin, v_pin / 2]
        Kh[:12] = K
        Kh[12:, 6:] = 0.5 * _T
        self._Kh = Kh
        self._c18 = np.concatenate((C_PIN, np.zeros(12)))
        self._mgx, self._mgy, self._mgz = self.mgrav.tolist()
        self._z_gravity = self._mgx == 0.0 and self._mgy == 0.0
        self._dEp = np.empty(12)             # dE/d[q_pin, v_pin]
        self._J_stance = np.zeros((12, 12))
        self._J_stance[2:6, 8:12] = np.eye(4)  # d(masked v)/dv: tiptoe rows stay zero

        # ---- impact
        self._J_impact = np.zeros((12, 12))
        self._J_impact[:6, :6] = np.eye(6)
        self._eye6 = np.eye(6)
        self._self_check()

    def _self_check(self) -> None:
        """The vector fields evaluated here must be the system's: a control law or reading
        added to leg_system/control but not here would make every Jacobian silently wrong."""
        s = self.system
        q = s.leg.standing_configuration() + np.array([0.1, 0.2, 0.05, -0.04, 0.03, 0.3])
        x = np.concatenate([q, [0.4, -0.7, 0.9, 1.1, -1.3, 0.6]])
        checks = [("flight_rhs", self.flight_rhs_jacobian(x)[0], s.flight_rhs(x))]
        for s12 in (-1, 1):
            for s23 in (-1, 1):
                checks.append((f"stance_rhs(x, {s12}, {s23})",
                               self.stance_rhs_jacobian(x, s12, s23)[0],
                               s.stance_rhs(x, s12, s23)))
        for name, mine, theirs in checks:
            err = float(np.abs(mine - theirs).max())
            if not err <= 1e-9 * max(1.0, float(np.abs(theirs).max())):
                raise RuntimeError(f"hybrid/jacobians.py: its {name} differs from "
                                   f"LegHybridSystem.{name.split('(')[0]} by {err:.3g}; the "
                                   f"control laws or readings changed: update jacobians.py")

    # ------------------------------------------------------------------ flight
    def flight_rhs_jacobian(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(flight_rhs(x), d flight_rhs/dx)."""
        g = self.gains
        m = self.m
        model, data = self.model, self.data
        xp = self._K.dot(x)
        xp += self._c12
        qp = xp[:6]
        vp = xp[6:]
        dh_dq = pin.computeCentroidalDynamicsDerivatives(model, data, qp, vp, _ZERO6)[0]
        Ag = data.Ag
        px, _, pz, _, Lg, _ = Ag.dot(vp).tolist()
        cx, _, cz = data.com[0].tolist()
        q0, q1, _, q3, q4, q5, v0, v1, _, v3, v4, _ = x.tolist()
        rx = cx - q0
        rz = cz - q1
        if self.relative_pi:
            pxr = px - m * v0
            pzr = pz - m * v1
            rel = m
        else:
            pxr, pzr, rel = px, pz, 0.0
        sg = self.pi_sign
        Pi = sg * (Lg + rz * pxr - rx * pzr + self.pi_spin_removed * x[11])
        P, D = g.P, g.D
        k = P * g.P_Pi * sg
        # hip law (5)-(6) and its gradient as combinations of the rows of dh_G/dq and A_g
        MD = P * (q0 - (cx + g.P_Pi * Pi - g.Kv)) + D * (v0 - px / m) \
            - g.flight_wheel_hold * q5
        S = self._S
        S[:6] = dh_dq
        S[6:] = Ag
        W = self._W
        W[0, 0] = -k * rz - D / m
        W[0, 2] = k * rx
        W[0, 4] = -k
        W[0, 6] = (k * pzr - P) / m
        W[0, 8] = -k * pxr / m
        W[1, 6] = -D / m - k * rz
        W[1, 8] = k * rx
        W[1, 10] = -k
        dtau = self._dtau_f
        np.dot(W.dot(S), _T, out=self._md_rows)
        row = dtau[2]
        row[0] += P - k * pzr
        row[1] += k * pxr
        row[5] -= g.flight_wheel_hold
        row[6] += D + k * rel * rz
        row[7] -= k * rel * rx
        row[11] -= k * self.pi_spin_removed
        tau = np.array([0.0, 0.0, 0.0, -g.DB * v3 - self.kB * (q3 - self.a12),
                        -g.DC * v4 - self.kC * (q4 - self.a23), MD])
        ddq_dq, ddq_dv, Minv = pin.computeABADerivatives(model, data, qp, vp, tau)
        B = self._B
        B[:, :6] = ddq_dq
        B[:, 6:12] = ddq_dv
        B[:, 12:] = Minv[:, 3:]
        J = self._J_flight.copy()
        np.dot(_TINV, B.dot(self._R_f), out=J[6:])
        f = np.empty(12)
        f[:6] = x[6:]
        f[6:] = _TINV.dot(data.ddq)
        return f, J

    def flight_jacobian(self, x: np.ndarray) -> np.ndarray:
        """d flight_rhs / dx (12 x 12)."""
        return self.flight_rhs_jacobian(x)[1]

    # ------------------------------------------------------------------ stance
    def _stance_core(self, x: np.ndarray, s12: int, s23: int):
        """constraintDynamics at x and its derivatives: (a_pin, dtau/dx (3 x 12, a view of
        the workspace), the six matrices of computeConstraintDynamicsDerivatives)."""
        g = self.gains
        model, data = self.model, self.data
        xp = self._Kh.dot(x)                # [q_pin - c, v_pin, v_pin / 2]
        xp += self._c18
        qp = xp[:6]
        vp = xp[6:12]
        vh = xp[12:]
        # kinetic energy and its gradient: RNEA derivative of the gravity-free model at
        # (q, 0, v/2) is d(M v/2)/dq, and v^T d(M v/2)/dq = dT/dq_pin
        dMv_dq = pin.computeRNEADerivatives(self.model0, self.data0, qp, _ZERO6, vh)[0]
        dEp = self._dEp
        Mv = dEp[6:]
        np.dot(self.data0.M, vp, out=Mv)
        E = float(vh.dot(Mv))
        # gravity energy U = -m g.c and its gradient
        Jc = pin.jacobianCenterOfMass(model, data, qp, False)
        cx, cy, cz = data.com[0].tolist()
        E -= self._mgx * cx + self._mgy * cy + self._mgz * cz
        if self._z_gravity:
            dEp[:6] = vp.dot(dMv_dq) - self._mgz * Jc[2]
        else:
            dEp[:6] = vp.dot(dMv_dq) - self.mgrav.dot(Jc)
        dE = dEp.dot(self._K_PE)            # P_E dE/dx, paper coordinates
        q2, q3, q4, q5 = x[2:6].tolist()
        e12 = q3 - self.a12
        e23 = q4 - self.a23
        PE = g.PE
        if self.extension_only:  # the 'extension_only' energy law: th12' > 0, th23' < 0 only
            s12 = s12 if s12 > 0 else 0
            s23 = s23 if s23 < 0 else 0
        if self.springs_in_energy:
            E += 0.5 * (self.kB * e12 * e12 + self.kC * e23 * e23)
            dE[3] += PE * self.kB * e12
            dE[4] += PE * self.kC * e23
        a = -PE * (E - g.E0)
        v2, v3, v4, v5 = x[8:12].tolist()
        if self.hip:
            th = q5 + q2 - q3 - q4 + self._hip_off
            thd = v5 + v2 - v3 - v4
        else:
            th, thd = q5, v5
        tau = np.array([0.0, 0.0, 0.0, a * s12 - self.kB * e12, a * s23 - self.kC * e23,
                        -g.Pr * th - g.Dr * thd])
        # dtau rows ankle, knee: -P_E s dE/dx - k e_q; the hip row is constant (set once)
        dtau = self._R_s[12:]               # view
        r0 = dtau[0]
        r1 = dtau[1]
        if s12 > 0:
            np.negative(dE, out=r0)
        elif s12 < 0:
            r0[:] = dE
        else:
            r0[:] = 0.0
        if s23 > 0:
            np.negative(dE, out=r1)
        elif s23 < 0:
            r1[:] = dE
        else:
            r1[:] = 0.0
        r0[3] -= self.kB
        r1[4] -= self.kC
        acc = pin.constraintDynamics(model, data, qp, vp, tau, self.cmodels, self.cdatas,
                                     self.prox)
        ders = pin.computeConstraintDynamicsDerivatives(model, data, self.cmodels,
                                                        self.cdatas, self.prox)
        return acc, dtau, ders

    def stance_rhs_jacobian(self, x: np.ndarray, s12: int,
                            s23: int) -> tuple[np.ndarray, np.ndarray]:
        """(stance_rhs(x, s12, s23), d stance_rhs/dx)."""
        acc, _, (ddq_dq, ddq_dv, ddq_dtau, _, _, _) = self._stance_core(x, s12, s23)
        B = self._B
        B[:, :6] = ddq_dq
        B[:, 6:12] = ddq_dv
        B[:, 12:] = ddq_dtau[:, 3:]
        J = self._J_stance.copy()
        np.dot(_TINV_LOW, B.dot(self._R_s), out=J[8:])
        f = np.zeros(12)
        f[2:6] = x[8:]
        f[8:] = _TINV_LOW.dot(acc)
        return f, J

    def stance_jacobian(self, x: np.ndarray, s12: int, s23: int) -> np.ndarray:
        """d stance_rhs(x, s12, s23) / dx (12 x 12)."""
        return self.stance_rhs_jacobian(x, s12, s23)[1]

    def liftoff_gradient(self, x: np.ndarray, s12: int, s23: int) -> np.ndarray:
        """d F_z / dx (12,), F_z = data.lambda_c[2] the vertical contact force (lift-off
        guard) in stance with the sign state (s12, s23)."""
        _, _, (_, _, _, dl_dq, dl_dv, dl_dtau) = self._stance_core(x, s12, s23)
        b = self._B[0]
        b[:6] = dl_dq[2]
        b[6:12] = dl_dv[2]
        b[12:] = dl_dtau[2, 3:]
        return b.dot(self._R_s)

    # ------------------------------------------------------------------ impact
    def impact_jacobian(self, x: np.ndarray) -> np.ndarray:
        """d impact(x) / dx (12 x 12): [[I, 0], [dv+/dq, dv+/dv-]], tiptoe rows of v+ zero."""
        model, data = self.model, self.data
        xp = self._K.dot(x)
        xp += self._c12
        pin.impulseDynamics(model, data, xp[:6], xp[6:], self.cmodels, self.cdatas, 0.0,
                            self.prox)
        # pin 4.1 bug: computeImpulseDynamicsDerivatives writes data.dvc_dq only in the
        # columns of the contact joint's support and then does `dvc_dq -= J Minv dtau_dq`,
        # so the other columns (ankle, knee, hip) accumulate over calls; reset them.
        data.dvc_dq[:] = 0.0
        pin.computeImpulseDynamicsDerivatives(model, data, self.cmodels, self.cdatas, 0.0,
                                              self.prox)
        Dm = self._D
        Dm[:, :6] = data.ddq_dq
        Dm[:, 6:] = data.ddq_dv
        Dm[:, 6:] += self._eye6
        J = self._J_impact.copy()
        np.dot(_TINV_LOW, Dm.dot(self._K), out=J[8:])
        return J


# ---------------------------------------------------------------------- module functions
_WORKSPACES: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def jacobians_for(system) -> LegJacobians:
    """The cached :class:`LegJacobians` of ``system`` (created on first use)."""
    ws = _WORKSPACES.get(system)
    if ws is None or ws.gains is not system.gains:
        ws = LegJacobians(system)
        _WORKSPACES[system] = ws
    return ws


def flight_jacobian(system, x: np.ndarray) -> np.ndarray:
    """d system.flight_rhs(x) / dx, (12, 12), paper coordinates."""
    return jacobians_for(system).flight_rhs_jacobian(x)[1]


def flight_rhs_jacobian(system, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(system.flight_rhs(x), its Jacobian) from one evaluation."""
    return jacobians_for(system).flight_rhs_jacobian(x)


def stance_jacobian(system, x: np.ndarray, s12: int, s23: int) -> np.ndarray:
    """d system.stance_rhs(x, s12, s23) / dx, (12, 12), paper coordinates."""
    return jacobians_for(system).stance_rhs_jacobian(x, s12, s23)[1]


def stance_rhs_jacobian(system, x: np.ndarray, s12: int,
                        s23: int) -> tuple[np.ndarray, np.ndarray]:
    """(system.stance_rhs(x, s12, s23), its Jacobian) from one evaluation."""
    return jacobians_for(system).stance_rhs_jacobian(x, s12, s23)


def liftoff_gradient(system, x: np.ndarray, s12: int, s23: int) -> np.ndarray:
    """Gradient (12,) of the lift-off guard F_z = system.stance_accel(x, s12, s23)[1][1]."""
    return jacobians_for(system).liftoff_gradient(x, s12, s23)


def impact_jacobian(system, x: np.ndarray) -> np.ndarray:
    """d system.impact(x) / dx, (12, 12), paper coordinates (x = pre-impact state)."""
    return jacobians_for(system).impact_jacobian(x)
