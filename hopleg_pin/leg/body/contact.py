"""Contact points and sets of them: what a hybrid system is assembled from.

A :class:`ContactPoint` names a frame of the leg's URDF, the ground it touches and whether
the contact is unilateral (it can lift off). Bound to a leg (:meth:`ContactPoint.bind`) it
gives its guard (height above the ground, crossed downward), the guard's gradient, the
Pinocchio constraint model (a pinned point: CONTACT_3D, LOCAL_WORLD_ALIGNED; its y row is
empty in this planar model), and the split of its contact force into the ground's tangent
and normal (lift-off when the normal force crosses from pushing to pulling; the friction
ratio |F_t| / F_n for a cone check).

A :class:`ContactSet` is the tuple of contacts that hold in one stance mode: its constrained
dynamics, its impact projection (Pinocchio's ``impulseDynamics``, fully inelastic) and the
state coordinates it pins exactly (the tiptoe A is the root of the chain: while it holds,
xA and zA are constant and their velocities zero).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .coords import GAMMA_Q, NQ, NX, T_INV, T_PIN, XA, ZA, to_pin
from .ground import FLAT_GROUND, PlaneGround

__all__ = ["ContactPoint", "LegContact", "ContactSet", "PRIMARY", "TIPTOE_FRAME"]

#: the name of the primary contact (its events are 'touchdown' and 'liftoff')
PRIMARY = "toe"
#: the frame at the origin of the chain: its (x, z) are the state's (xA, zA)
TIPTOE_FRAME = "A"
# the 3-D contact of Pinocchio has an empty y row in this planar model; a tiny proximal mu
# regularises it (mu = 0 gives NaN); its error on v+ and lambda scales with mu (~1e-12 here).
PROX_MU = 1e-12


@dataclass(frozen=True)
class ContactPoint:
    """A point of the leg (URDF frame) that can touch ``ground``."""

    name: str
    frame: str
    ground: PlaneGround = FLAT_GROUND
    unilateral: bool = True
    #: a secondary contact that would have to pull right after its impact (or when the
    #: other contact lifts) does not hold: it separates at once (LegHybridSystem.settle)
    release_pulling: bool = False

    @property
    def touchdown_event(self) -> str:
        return "touchdown" if self.name == PRIMARY else f"touchdown_{self.name}"

    @property
    def liftoff_event(self) -> str:
        return "liftoff" if self.name == PRIMARY else f"liftoff_{self.name}"

    def bind(self, leg) -> "LegContact":
        return LegContact(self, leg)


class LegContact:
    """A contact point bound to a leg's model (own Pinocchio workspace for its kinematics)."""

    def __init__(self, point: ContactPoint, leg):
        if not leg.model.existFrame(point.frame):
            raise ValueError(f"contact {point.name!r}: frame {point.frame!r} not in the "
                             f"model; allowed: {[f.name for f in leg.model.frames]}")
        self.point = point
        self.name = point.name
        self.ground = point.ground
        self.model = leg.model
        self.data = leg.model.createData()
        self.frame_id = leg.model.getFrameId(point.frame)
        fr = leg.model.frames[self.frame_id]
        self.joint, self.placement = fr.parentJoint, fr.placement
        self.is_root = point.frame == TIPTOE_FRAME
        #: state coordinates the contact holds constant (their velocities are zero)
        self.pinned = (XA, ZA) if self.is_root else ()
        n = self.ground.normal
        self._grad_root = np.zeros(NX)
        self._grad_root[:NQ] = n.dot(GAMMA_Q)

    def constraint_model(self) -> pin.RigidConstraintModel:
        return pin.RigidConstraintModel(pin.ContactType.CONTACT_3D, self.model, self.joint,
                                        self.placement, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)

    def position(self, x: np.ndarray) -> tuple[float, float]:
        """(x, z) of the point [m]."""
        if self.is_root:
            return float(x[XA]), float(x[ZA])
        pin.framesForwardKinematics(self.model, self.data, to_pin(x[:NQ]))
        t = self.data.oMf[self.frame_id].translation
        return float(t[0]), float(t[2])

    def height(self, x: np.ndarray) -> float:
        """The guard: height of the point above the ground [m] (touchdown: crosses 0 from
        above)."""
        if self.is_root and self.ground.slope == 0.0:
            return x[ZA] - self.ground.height
        return self.ground.distance(*self.position(x))

    def height_gradient(self, x: np.ndarray) -> np.ndarray:
        """d height / dx (12,)."""
        if self.is_root:
            return self._grad_root
        J = pin.computeFrameJacobian(self.model, self.data, to_pin(x[:NQ]), self.frame_id,
                                     pin.LOCAL_WORLD_ALIGNED)
        g = np.zeros(NX)
        g[:NQ] = self.ground.normal.dot(J[[0, 2]]).dot(T_PIN)
        return g

    def split(self, lam3) -> tuple[float, float]:
        """(tangential, normal) force of the ground on the point from its 3-D contact force
        [N] (normal > 0: the ground pushes)."""
        return self.ground.split(lam3[0], lam3[2])

    def normal(self, lam, k: int) -> float:
        """The normal force [N] of this contact, the k-th of its set, from the set's forces."""
        if self.ground.slope == 0.0:
            return lam.item(3 * k + 2)
        return self.ground.split(lam.item(3 * k), lam.item(3 * k + 2))[1]

    def normal_row(self, M: np.ndarray, k: int) -> np.ndarray:
        """The normal-force row of a (3 n_c x m) matrix of contact-force derivatives for the
        k-th contact of its set."""
        if self.ground.slope == 0.0:
            return M[3 * k + 2]
        nx, nz = self.ground.normal
        return nx * M[3 * k] + nz * M[3 * k + 2]


class ContactSet:
    """The contacts that hold together: constrained dynamics, impact, pinned coordinates.

    ``data`` is this set's Pinocchio workspace (initialised for its constraints)."""

    def __init__(self, model: pin.Model, contacts: tuple[LegContact, ...],
                 data: pin.Data | None = None):
        self.model = model
        self.contacts = tuple(contacts)
        self.names = tuple(c.name for c in contacts)
        self.data = model.createData() if data is None else data
        self.cmodels = pin.StdVec_RigidConstraintModel()
        self.cdatas = pin.StdVec_RigidConstraintData()
        for c in contacts:
            cm = c.constraint_model()
            self.cmodels.append(cm)
            self.cdatas.append(cm.createData())
        pin.initConstraintDynamics(model, self.data, self.cmodels, self.cdatas)
        self.prox = pin.ProximalSettings(1e-14, PROX_MU, 10)
        self.pinned = tuple(sorted({i for c in contacts for i in c.pinned}))
        #: two pinned points on one rigid link over-constrain it in the plane (4 equations
        #: for 3 DoF): the accelerations are unique, the split of the forces between the
        #: points is the proximal solver's choice, and Pinocchio's derivatives then differ
        #: from finite differences (~1e-4): such a set gets no analytic Jacobian
        joints = [c.joint for c in contacts]
        self.redundant = len(set(joints)) < len(joints)
        #: qdd = tinv @ a_pin with the pinned coordinates' rows zero (exactly at rest)
        self.tinv = T_INV.copy()
        self.tinv[list(self.pinned)] = 0.0
        #: d(masked v)/dv
        self.v_select = np.eye(NQ)
        self.v_select[list(self.pinned)] = 0.0

    def accel(self, qp, vp, tau) -> np.ndarray:
        """a_pin of the constrained dynamics (forces left in ``data.lambda_c``)."""
        return pin.constraintDynamics(self.model, self.data, qp, vp, tau, self.cmodels,
                                      self.cdatas, self.prox)

    def derivatives(self):
        """(da/dq, da/dv, da/dtau, dlam/dq, dlam/dv, dlam/dtau) at the last :meth:`accel`."""
        return pin.computeConstraintDynamicsDerivatives(self.model, self.data, self.cmodels,
                                                        self.cdatas, self.prox)

    def impulse(self, qp, vp) -> np.ndarray:
        """v_pin+ of the fully inelastic impact (16) (impulses left in ``data.impulse_c``)."""
        return pin.impulseDynamics(self.model, self.data, qp, vp, self.cmodels, self.cdatas,
                                   0.0, self.prox)

    def impulse_derivatives(self, qp, vp) -> tuple[np.ndarray, np.ndarray]:
        """(dv+/dq_pin, dv+/dv-_pin) of :meth:`impulse` at (qp, vp)."""
        data = self.data
        self.impulse(qp, vp)
        # pin 4.1 bug: computeImpulseDynamicsDerivatives writes data.dvc_dq only in the
        # columns of the contact joint's support and then does `dvc_dq -= J Minv dtau_dq`,
        # so the other columns (ankle, knee, hip) accumulate over calls; reset them.
        data.dvc_dq[:] = 0.0
        pin.computeImpulseDynamicsDerivatives(self.model, data, self.cmodels, self.cdatas,
                                              0.0, self.prox)
        return data.ddq_dq, data.ddq_dv + np.eye(NQ)

    def forces(self, lam) -> np.ndarray:
        """(n_c, 2): [tangential, normal] force of the ground on each contact [N]."""
        return np.array([c.split(lam[3 * k:3 * k + 3]) for k, c in enumerate(self.contacts)])

    def friction_ratios(self, lam) -> np.ndarray:
        """|F_t| / F_n per contact: the friction coefficient the contact needs (inside the
        cone of a ground with coefficient mu while <= mu and F_n > 0)."""
        F = self.forces(lam)
        return np.abs(F[:, 0]) / F[:, 1]
