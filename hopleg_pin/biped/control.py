"""The running biped's controller: the paper's laws per leg and per phase, generalised, and
the laws the paper does not print, each named (docs/EQUATIONS.md, "The running biped").

The description relabels the legs at every touchdown of the strike toe, so in its
coordinates the leg ``l`` is always the one that stands (or has just left the ground) and
``r`` the one that swings and lands next. Per phase:

stance on toe_l (Raibert's three parts: height by energy, speed by foot placement, attitude
by the stance hip)
  - stance ankle and knee: the springs (2) and the energy laws (7)-(8),
    ``-P_E (E - E0) sgn(q')`` (E: the whole body's kinetic and gravitational energy and the
    stance leg's spring energy; with ``regulated_energy = "bounce"`` less the CoM's forward
    kinetic energy ``1/2 m x_G'^2``, so that E0 sets the bounce and K_v alone the speed), the
    sign pair the controller's state;
  - stance hip: the torso's pitch held by a PD, ``tau = torso_Kp (pitch - pitch_ref) +
    torso_Kd pitch' - swing_compensation tau_swing_hip`` (the role of (9) on a real body:
    with ``swing_compensation = 1``, the default, the torso feels the PD alone, the swing
    hip's reaction cancelled);
  - swing leg r: the swing laws below.
flight
  - leading leg r: the ankle and knee springs with the damping (3)-(4) (the paper's flight
    legs), the foot placement (5)-(6) at its hip: ``tau = -[P (x_T - (x_G + x_D)) +
    D (x_T' - x_G')]``, ``x_D = P_Pi Pi_T - K_v`` with Pi_T the whole body's angular
    momentum about the leading toe T (positive running forward); with
    ``flight_leading_knee = "apex"`` its knee and ankle springs keep the swing rests until
    the CoM's vertical velocity falls through zero (the state ``"tucked"``, the switch
    ``apex``);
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

The Jacobian d torques / d(q, v) (:meth:`RunningLaws.torques_jacobian`, which the runner's
variational equations call) is analytic and comes from the same code as the torques: each law
is written once, on numbers that are either floats (:meth:`RunningLaws.torques`) or
:class:`_Dual` numbers carrying their gradient. The nonlinear signals give their gradients
from Pinocchio (d(H v)/dq by RNEA derivatives, the toe's velocity derivatives in LOCAL
rotated to the world); the angular momentum about the toe is written as ``-xi(q)^T H v``, xi
the generalized velocity of a rigid rotation of the whole body about the toe (on the base
translations and the pitch; exact as the base's slider links are massless, which the
constructor checks), and the CoM's x' as ``(H v)[base_x] / m``.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from ..robot.description import RobotError
from ..robot.model import _XZ
from .body import SIDES, load_body, rest_angles

__all__ = ["RunningLaws", "GAINS"]

_TUCKED = "tucked"  # a flight's state: the leading knee and ankle at the swing rests

#: the gains of the [controller] table: name -> unit
GAINS = {"E0": "J", "PE": "N m/J", "P": "N m/m", "D": "N m s/m", "P_Pi": "m/(kg m^2/s)",
         "Kv": "m", "DB": "N m s/rad", "DC": "N m s/rad", "torso_Kp": "N m/rad",
         "torso_Kd": "N m s/rad", "torso_pitch_deg": "deg", "swing_Kp": "N m/rad",
         "swing_Kd": "N m s/rad", "swing_thigh_deg": "deg", "swing_knee_deg": "deg",
         "swing_ankle_deg": "deg"}


def _choice(options, name: str, src: str, allowed: dict) -> str:
    """The option ``controller.NAME`` (the first of ``allowed`` when absent), one of
    ``allowed`` (value -> meaning), else one error naming them."""
    value = getattr(options, name, next(iter(allowed)))
    if value not in allowed:
        said = "; ".join(f"{v!r} ({m})" for v, m in allowed.items())
        raise RobotError(f"{src}: controller.{name}: got {value!r}; allowed: {said}")
    return value


def _sign(x: float) -> int:
    return 1 if x >= 0.0 else -1


class _Dual:
    """A number with its gradient d/d(q, v) (2 nq,): the laws' arithmetic on these gives the
    rows of the torques' Jacobian (forward-mode differentiation of the one written law).

    ``grad`` is an array, or for the laws' linear parts (a few coordinates, a gain each) a
    dict {coordinate: coefficient}, densified where it meets an array: the same numbers the
    array arithmetic gives (x + 0 = x, c 0 = 0), at a fraction of its cost per operation.

    The operators test ``type(o) is _Dual`` and scale a dict in place of calling the helpers
    below for the commonest cases (a _Dual times or minus a float, a dict's): a torques
    Jacobian makes some fifty of these numbers, each operation's Python calls a good part of
    its cost (the numbers are those of the helpers' arithmetic)."""

    __slots__ = ("val", "grad")

    def __init__(self, val, grad):
        self.val, self.grad = float(val), grad

    def __add__(self, o):
        if type(o) is _Dual:
            return _Dual(self.val + o.val, _add(self.grad, o.grad))
        return _Dual(self.val + o, self.grad)

    __radd__ = __add__

    def __neg__(self):
        return _Dual(-self.val, _neg(self.grad))

    def __sub__(self, o):          # a - b is a + (-b) exactly, in one operation
        if type(o) is _Dual:
            return _Dual(self.val - o.val, _sub(self.grad, o.grad))
        return _Dual(self.val - o, self.grad)

    def __rsub__(self, o):
        return _Dual(o - self.val, _neg(self.grad))

    def __mul__(self, o):
        if type(o) is _Dual:
            return _Dual(self.val * o.val,
                         _add(_scale(o.grad, self.val), _scale(self.grad, o.val)))
        g = self.grad
        return _Dual(self.val * o, {i: o * c for i, c in g.items()} if type(g) is dict
                     else o * g)

    __rmul__ = __mul__

    def __truediv__(self, o):
        if type(o) is _Dual:
            return self * _Dual(1.0 / o.val, _scale(o.grad, -1.0 / o.val ** 2))
        return _Dual(self.val / o, _scale(self.grad, 1.0 / o))

    def __pow__(self, p: int):
        return _Dual(self.val ** p, _scale(self.grad, p * self.val ** (p - 1)))


# the gradients' arithmetic, an array or a sparse dict on either side
def _scale(g, s):
    if type(g) is dict:
        return {i: s * c for i, c in g.items()}
    return s * g


def _neg(g):
    if type(g) is dict:
        return {i: -c for i, c in g.items()}
    return -g


def _add(g, h):
    if type(g) is dict:
        if type(h) is dict:
            out = dict(g)
            for i, c in h.items():
                out[i] = out[i] + c if i in out else c
            return out
        g, h = h, g
    elif type(h) is not dict:
        return g + h
    out = g.copy()                 # g an array, h a dict
    for i, c in h.items():
        out[i] += c
    return out


def _sub(g, h):
    if type(h) is dict:
        if type(g) is dict:
            out = dict(g)
            for i, c in h.items():
                out[i] = out[i] - c if i in out else -c
            return out
        out = g.copy()
        for i, c in h.items():
            out[i] -= c
        return out
    if type(g) is dict:            # -h + g, entry by entry g_i - h_i
        out = -h
        for i, c in g.items():
            out[i] += c
        return out
    return g - h


def _jacobian(values, n: int) -> np.ndarray:
    """The rows d value / d(q, v) (len(values) x 2 n) of floats (zero rows) and _Duals."""
    J = np.zeros((len(values), 2 * n))
    for i, t in enumerate(values):
        if isinstance(t, _Dual):
            if type(t.grad) is dict:
                for j, c in t.grad.items():
                    J[i, j] = c
            else:
                J[i] = t.grad
    return J


class _Coordinates:
    """The coordinates x[i] as :class:`_Dual` numbers with unit (sparse) gradients, each
    made when a law reads it (a law reads a few of the 2 nq); ``offset``: the first one's
    index in (q, v)."""

    __slots__ = ("x", "offset")

    def __init__(self, x, offset: int):
        # a list: its items are Python floats, cheaper to index and to compute with
        self.x, self.offset = x.tolist(), offset

    def __getitem__(self, i):
        return _Dual(self.x[i], {self.offset + i: 1.0})

    def __len__(self):
        return len(self.x)


class _At:
    """A state as the laws read it: ``q``, ``v`` the arrays, or with ``grad`` sequences of
    :class:`_Dual` coordinates (unit gradients); ``q0``, ``v0`` the arrays."""

    def __init__(self, q, v, grad: bool):
        self.q0, self.v0 = np.asarray(q, dtype=float), np.asarray(v, dtype=float)
        self.grad = grad
        self.q, self.v = self.q0, self.v0
        self._kinetic = None
        self._toe = {}                 # frame -> its kinematics with gradients (_toe)
        self._points = {}              # frame -> its world (x, z) (_point)
        if grad:
            self.q = _Coordinates(self.q0, 0)
            self.v = _Coordinates(self.v0, len(q))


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
        self.base = model.trans                  # (base_x, base_z): the hip's position
        m = model.model
        self._pitch_joint = m.getJointId("pitch")
        # the model without gravity: RNEA's derivatives at (q, 0, v) on it are d(H v)/dq and
        # H in one pass (with gravity, its derivatives would have to be subtracted: a pass)
        self._no_gravity = pin.Model(m)
        self._no_gravity.gravity = pin.Motion.Zero()
        self._no_gravity_data = self._no_gravity.createData()
        if any(m.inertias[m.getJointId(b)].mass > 0.0 for b in model.params.model.translation):
            # the rigid rotation xi of _momentum moves every body but the base's sliders
            raise RobotError(f"{src}: model.mass: the base's sliders carry mass; allowed: "
                             f"massless sliders (the running laws' Jacobian assumes them)")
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
        self.rate_law = _choice(o, "energy_law", src, {
            "sgn": "the paper's (7)-(8)", "rate": "sgn(q') replaced by q' in rad/s"}) == "rate"
        self.bounce = _choice(o, "regulated_energy", src, {
            "total": "the paper's E",
            "bounce": "E less the CoM's forward kinetic energy 1/2 m x_G'^2"}) == "bounce"
        self.vpp = _choice(o, "torso_law", src, {
            "pd": "the pitch PD",
            "vpp": "the ground force aimed at a virtual pivot point above the CoM"}) == "vpp"
        if self.vpp and model.params.model.heel:
            # its f0 is the toe's contact force; a foot flat on the heel too is another mode
            raise RobotError(f"{src}: controller.torso_law: 'vpp' with model.heel = true; "
                             f"allowed: 'vpp' with the toe alone (model.heel = false) or 'pd'")
        if self.vpp and not isinstance(getattr(o, "vpp_height", None), float):
            raise RobotError(f"{src}: controller.vpp_height: missing; allowed: a number in m "
                             f"(the virtual pivot point above the CoM, along the torso)")
        # the trailing leg's hip in flight: 'swing' (the swing PD) or 'damp' (damping only)
        self.flight_trailing_hip = _choice(o, "flight_trailing_hip", src, {
            "swing": "the swing hip PD", "damp": "damping only"})
        # the leading leg's knee and ankle in flight: their rests from the lift-off, or the
        # swing rests kept until the apex (a knee that extends while the body still rises
        # swings the toe down onto the ground early in the flight)
        self.tuck = _choice(o, "flight_leading_knee", src, {
            "extend": "the springs' rests from the lift-off",
            "apex": "the swing rests until the CoM's apex, then the springs' rests"}) == "apex"

    # ------------------------------------------------------------------ signals
    def energy(self, q, v, stance: str = "l") -> float:
        """The law's E: kinetic + gravitational energy of the whole body and the stance
        leg's spring energy [J]."""
        return self._energy(_At(q, v, False), stance)

    def regulated_energy(self, q, v, stance: str = "l") -> float:
        """The E the stance laws drive to E0 [J]: :meth:`energy`, less ``1/2 m x_G'^2``
        with ``regulated_energy = "bounce"``."""
        return self._regulated(_At(q, v, False), stance)

    def momentum_about(self, q, v, frame: int) -> float:
        """The angular momentum of the whole body about the point ``frame`` [kg m^2/s],
        positive for forward running (clockwise in the x-z plane seen from +y... i.e. the
        world y component)."""
        return self._momentum(_At(q, v, False), frame)

    def com_vz(self, q, v) -> float:
        """The CoM's vertical velocity z_G' [m/s]."""
        pin.centerOfMass(self.m.model, self.m.data, q, v)
        return float(self.m.data.vcom[0][2])

    def placement_target(self, q, v) -> float:
        """x_D of (6) for the leading toe: P_Pi Pi_T - K_v [m]."""
        return self._target(_At(q, v, False))

    def _kinetic(self, x):
        """(H, H v, d(H v)/d(q, v)) at ``x`` (once per state): d(H v)/dq is RNEA's
        dq-derivative at (q, 0, v) without gravity, d(H v)/dv = H (the two side by side,
        n x 2n: the gradients of momenta (H v)_i, and xi^T H v, are its rows' combinations)."""
        if x._kinetic is None:
            q, v, n = x.q0, x.v0, self.nq
            dHv_dq, _, M = pin.computeRNEADerivatives(self._no_gravity, self._no_gravity_data,
                                                      q, np.zeros(n), v)
            # the same pass's d tau/d a is H (its upper triangle; no CRBA of its own); both
            # are views of the data, copied
            dHv = np.empty((n, 2 * n))
            dHv[:, :n] = dHv_dq
            H = dHv[:, n:] = self.m._symmetric(M)
            x._kinetic = (H, H @ v, dHv)
        return x._kinetic

    def _point_kinematics(self, x, f):
        """(p, J, dJv_x, hip) at ``x`` (once per state and frame): the world (x, z) of the
        frame ``f`` and its Jacobian (2 x nq), the x row of d(J v)/dq and the hip's (x, z),
        from one forward-kinematics-derivatives pass: the world velocity is R v_L, so
        J = R J_L and d(R v_L)/dq = R (dv_L/dq - v_L x J_w) with J_L, J_w LOCAL."""
        k = x._toe.get(f)
        if k is None:
            m, d = self.m.model, self.m.data
            pin.computeForwardKinematicsDerivatives(m, d, x.q0, x.v0, np.zeros(self.nq))
            dvL_dq, JL = pin.getFrameVelocityDerivatives(m, d, f, pin.LOCAL)
            oMf = pin.updateFramePlacement(m, d, f)
            R = oMf.rotation
            vL = pin.getFrameVelocity(m, d, f, pin.LOCAL).linear
            J = R[_XZ] @ JL[:3]
            dJv = R[0] @ (dvL_dq[:3] - pin.skew(vL) @ JL[3:])
            # copies (the data's placements are views, overwritten by the next pass)
            k = x._toe[f] = (oMf.translation[_XZ].copy(), J, dJv,
                             d.oMi[self._pitch_joint].translation[_XZ].copy())
        return k

    def _point(self, x, f):
        """The world (x, z) of the frame ``f`` at ``x`` (once per state and frame: the
        placement and the momentum about the leading toe both read it)."""
        p = x._points.get(f)
        if p is None:
            p = x._points[f] = self.m.point(x.q0, f)
        return p

    def _energy(self, x, stance):
        T, U = self.m.energy(np.concatenate([x.q0, x.v0]))
        if x.grad:     # dT/dq = 1/2 v^T dH/dq v = 1/2 (d(H v)/dq)^T v, dU/dq = g, dT/dv = H v
            n, (_, Hv, dHv) = self.nq, self._kinetic(x)
            g = pin.computeGeneralizedGravity(self.m.model, self.m.data, x.q0)
            T = _Dual(T, np.concatenate([0.5 * dHv[:, :n].T @ x.v0 + g, Hv]))
        _, k, a = self.j[stance]
        q = x.q
        return T + U + 0.5 * self.kB * (q[a] - self.ankle_rest) ** 2 + \
            0.5 * self.kC * (q[k] - self.knee_rest) ** 2

    def _regulated(self, x, stance):
        E = self._energy(x, stance)
        if not self.bounce:
            return E
        # Raibert's height by energy: the forward motion is the placement's business, so the
        # energy laws see the energy in the frame that travels with the CoM's forward speed
        return E - 0.5 * self.mass * self._com_vx(x) ** 2

    def _com_vx(self, x):
        """x_G' = (H v)[base_x] / m [m/s]."""
        bx = self.base[0]
        if not x.grad:
            return float(self.m.mass_matrix(x.q0)[bx] @ x.v0) / self.mass
        _, Hv, dHv = self._kinetic(x)
        return _Dual(Hv[bx] / self.mass, dHv[bx] / self.mass)

    def _momentum(self, x, frame):
        q, v = x.q0, x.v0
        if not x.grad:
            m, d = self.m.model, self.m.data
            hg = pin.computeCentroidalMomentum(m, d, q, v)
            G = d.com[0]
            vG = hg.linear / self.mass
            p = self._point(x, frame)
            r = (G[0] - p[0], G[2] - p[1])
            return float(hg.angular[1] + self.mass * (r[1] * vG[0] - r[0] * vG[2]))
        # Pi = -xi^T H v, xi = (p_z - z_hip, x_hip - p_x, 1 on pitch): the rotation about p
        # (the hip, the pitch joint, moves with base_x and base_z alone)
        # d Pi = -(xi^T d(H v) + (H v)^T d xi); H symmetric, xi^T H = (H xi)^T
        _, Hv, dHv = self._kinetic(x)
        p, J, _, hip = self._point_kinematics(x, frame)
        bx, bz = self.base
        xi = np.zeros(self.nq)
        xi[bx], xi[bz], xi[self.pitch] = p[1] - hip[1], hip[0] - p[0], 1.0
        dxi_bx, dxi_bz = J[1].copy(), -J[0]
        dxi_bx[bz] -= 1.0
        dxi_bz[bx] += 1.0
        grad = xi @ dHv
        grad[:self.nq] += Hv[bx] * dxi_bx + Hv[bz] * dxi_bz
        return _Dual(-xi @ Hv, np.negative(grad, out=grad))

    def _target(self, x):
        return self.o.P_Pi * self._momentum(x, self.toe["r"]) - self.o.Kv

    def _placement(self, x, s):
        """(x_T, x_T', x_G, x_G') of the toe of leg ``s`` and the CoM."""
        m, d, q, v = self.m.model, self.m.data, x.q0, x.v0
        if not x.grad:
            G = pin.centerOfMass(m, d, q, v)
            vG = d.vcom[0]
            T = self._point(x, self.toe[s])
            dT = self.m.point_jacobian(q, self.toe[s]) @ v
            return T[0], dT[0], G[0], vG[0]
        # m x_G' = (H v)[base_x]: the CoM's Jacobian row is H[base_x] / m
        _, Hv, dHv = self._kinetic(x)
        bx, n = self.base[0], self.nq
        G = pin.centerOfMass(m, d, q)[0]
        p, Jp, dJv, _ = self._point_kinematics(x, self.toe[s])
        J = Jp[0]
        dT, dTv, dG = np.zeros(2 * n), np.empty(2 * n), np.zeros(2 * n)
        dT[:n] = dTv[n:] = J
        dTv[:n] = dJv
        dG[:n] = dHv[bx, n:] / self.mass
        return (_Dual(p[0], dT), _Dual(J @ v, dTv), _Dual(G, dG),
                _Dual(Hv[bx] / self.mass, dHv[bx] / self.mass))

    # ------------------------------------------------------------------ laws
    def _swing(self, tau, x, s):
        h, k, a = self.j[s]
        o, q, v = self.o, x.q, x.v
        beta = q[self.pitch] + q[h]          # the thigh's angle from the vertical
        dbeta = v[self.pitch] + v[h]
        tau[h] = -o.swing_Kp * (beta - self.thigh_ref) - o.swing_Kd * dbeta
        tau[k] = -self.kC * (q[k] - self.knee_swing) - o.DC * v[k]
        tau[a] = -self.kB * (q[a] - self.ankle_swing) - o.DB * v[a]

    def _leading(self, tau, x, s, tucked=False):
        h, k, a = self.j[s]
        o, q, v = self.o, x.q, x.v
        knee, ankle = (self.knee_swing, self.ankle_swing) if tucked else \
            (self.knee_rest, self.ankle_rest)
        tau[k] = -self.kC * (q[k] - knee) - o.DC * v[k]
        tau[a] = -self.kB * (q[a] - ankle) - o.DB * v[a]
        T, dT, G, dG = self._placement(x, s)
        xD = self._target(x)
        tau[h] = -(o.P * (T - (G + xD)) + o.D * (dT - dG))

    def _stance(self, tau, x, s, signs):
        h, k, a = self.j[s]
        o, q, v = self.o, x.q, x.v
        c = -o.PE * (self._regulated(x, s) - o.E0)
        if signs is None:        # the rate law: sgn(q') replaced by q' / (1 rad/s)
            fa, fk = v[a], v[k]
        else:
            fa, fk = signs
        tau[k] = -self.kC * (q[k] - self.knee_rest) + c * fk
        tau[a] = -self.kB * (q[a] - self.ankle_rest) + c * fa

    def _vpp_hip(self, tau, x, s):
        """The stance hip's torque of the virtual pivot point (Maus et al. 2010): the torque
        a massless leg from the toe to the hip needs so that the ground force, of the axial
        component it carries, points at V = G + vpp_height u (u the torso's axis):
        ``tau = -(f0 . d) (d x r) / (d . r)``, d = hip - toe, r = V - toe, f0 the contact
        force without the stance hip's torque, (d x r) the y component (the hip's axis -y).
        The exact condition (the whole body's force through V) is not used: the hip torque's
        leverage on the contact force is a tenth to a third of the massless leg's here and
        vanishes where it turns parallel to r (docs/biped.md)."""
        h = self.j[s][0]
        q0, v0, n = x.q0, x.v0, self.nq
        frame = self.toe[s]
        t0 = np.array([getattr(t, "val", t) for t in tau], dtype=float)
        t0[h] = 0.0
        th = q0[self.pitch]
        sin, cos = math.sin(th), math.cos(th)
        bx, bz = self.base
        if not x.grad:
            f0 = self.m._kkt(q0, v0, t0, frame)[1]
            toe, G = self.m.point(q0, frame), self.m.com(q0)
            ux, uz = -sin, cos
        else:
            *_, f0, _, _, _, df_dq, df_dv, df_dtau = \
                self.m.pinned_acceleration_derivatives(q0, v0, t0, frame)
            dtau = _jacobian(tau, n)                       # the other torques' gradients
            dtau[h] = 0.0
            df = np.hstack([df_dq, df_dv]) + df_dtau @ dtau
            f0 = [_Dual(f0[i], df[i]) for i in range(2)]
            p, J, _, _ = self._point_kinematics(x, frame)
            z = np.zeros(n)
            toe = [_Dual(p[i], np.concatenate([J[i], z])) for i in range(2)]
            H = self._kinetic(x)[0]
            Gv = self.m.com(q0)
            G = [_Dual(Gv[i], np.concatenate([H[b], z]) / self.mass)
                 for i, b in enumerate((bx, bz))]     # the CoM's rows H[base] / m
            ux = _Dual(-sin, {self.pitch: -cos})
            uz = _Dual(cos, {self.pitch: -sin})
        hv = self.o.vpp_height
        dx, dz = x.q[bx] - toe[0], x.q[bz] - toe[1]       # the hip is at (base_x, base_z)
        rx, rz = G[0] + hv * ux - toe[0], G[1] + hv * uz - toe[1]
        tau[h] = -(f0[0] * dx + f0[1] * dz) * (dz * rx - dx * rz) / (dx * rx + dz * rz)

    def _laws(self, x, mode) -> list:
        """The torques at ``x`` in ``mode``: floats, or _Dual numbers (0.0 for none)."""
        tau = [0.0] * self.nq
        o, q, v = self.o, x.q, x.v
        if mode.phase == "flight":
            self._leading(tau, x, "r", tucked=mode.state == _TUCKED)
            self._swing(tau, x, "l")
            if self.flight_trailing_hip == "damp":
                h = self.j["l"][0]
                tau[h] = -o.swing_Kd * v[h]
            return tau
        s = self.side_of[mode.contact]
        w = "r" if s == "l" else "l"
        self._swing(tau, x, w)
        self._stance(tau, x, s, mode.state)
        h = self.j[s][0]
        if self.vpp:
            self._vpp_hip(tau, x, s)
        else:
            tau[h] = o.torso_Kp * (q[self.pitch] - self.pitch_ref) + o.torso_Kd * v[self.pitch]
        tau[h] = tau[h] - getattr(o, "swing_compensation", 1.0) * tau[self.j[w][0]]
        return tau

    def torques(self, q, v, mode) -> np.ndarray:
        return np.array(self._laws(_At(q, v, False), mode), dtype=float)

    def torques_jacobian(self, q, v, mode) -> np.ndarray:
        """d torques / d(q, v) (nq x 2 nq), analytic: :meth:`torques`' laws on _Dual
        numbers (the module doc)."""
        return _jacobian(self._laws(_At(q, v, True), mode), self.nq)

    # ------------------------------------------------------------------ the sign pair
    def enter(self, q, v, phase, contact):
        """A stance starts with the signs of the stance ankle's and knee's rates; with
        ``flight_leading_knee = "apex"`` a flight that starts rising starts tucked."""
        if phase == "flight":
            # a rise within round-off of zero is none: the engine would start the apex
            # guard disarmed there (within 1e-12 of its surface) and the tuck never end
            return _TUCKED if self.tuck and self.com_vz(q, v) > 1e-9 else None
        if self.rate_law:                            # stance, or flat: the heel down too
            return None
        _, k, a = self.j[self.side_of[contact]]
        return (_sign(v[a]), _sign(v[k]))

    def switches(self, mode):
        """A sign flips where its joint's rate crosses zero; where the law brakes (E > E0)
        and can hold the joint, it is held instead (the sign 0: :meth:`holds`). A tucked
        flight ends its tuck at the apex (the CoM's vertical velocity falls through zero)."""
        if mode.phase == "flight":
            return [("apex", self.com_vz, -1, None)] if mode.state == _TUCKED else []
        if self.rate_law:
            return []
        _, k, a = self.j[self.side_of[mode.contact]]
        sa, sk = mode.state
        out = []
        if sa != 0:
            out.append(("switch_ankle", lambda q, v: v[a], -sa, (-sa, sk), (0, sk)))
        if sk != 0:
            out.append(("switch_knee", lambda q, v: v[k], -sk, (sa, -sk), (sa, 0)))
        return out

    def holds(self, mode):
        """The stance joints of sign 0, held still: the sgn law brakes like dry friction
        with P_E (E - E0) at most (the bound, N m), and the joint moves again where the
        holding torque reaches it."""
        if mode.phase == "flight" or self.rate_law or 0 not in mode.state:
            return []
        s = self.side_of[mode.contact]
        _, k, a = self.j[s]
        sa, sk = mode.state

        def bound(q, v):
            return self.o.PE * (self._regulated(_At(q, v, False), s) - self.o.E0)
        out = []
        if sa == 0:
            out.append(("ankle", a, bound, lambda sign: (sign, mode.state[1])))
        if sk == 0:
            out.append(("knee", k, bound, lambda sign: (mode.state[0], sign)))
        return out
