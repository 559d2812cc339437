"""A planar robot loaded from any URDF: Pinocchio supplies H (CRBA), the bias forces
(RNEA), the contact points, their Jacobians and J'v; the plastic impact and the pinned
contact are written once here with them.

The robot moves in the world x-z plane: every joint is prismatic or revolute (one
coordinate each, nq = nv) and a contact is a frame whose x and z rows are used.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
from scipy.linalg import lapack

from ..ground import PlaneGround, impact_projection
from .description import RobotError, RobotParams

__all__ = ["RigidModel"]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_XZ = slice(0, 3, 2)   # world x and z, rows 0 and 2, as a slice: a view, cheaper than a list


def _cross(a, B) -> np.ndarray:
    """a x B for a (3,) and B (3,) or (3, k) (its columns); np.cross costs ~30 us a call."""
    return pin.skew(a).dot(B)


_PIN = np.eye(2)


def _solve(K, B) -> np.ndarray:
    """K^-1 b by LAPACK's gesv (what np.linalg.solve calls), without np.linalg.solve's
    per-call overhead (~10 us, as much as the solve itself at these sizes: the KKT solve
    runs at every right-hand side); a singular K raises LinAlgError as np.linalg.solve does
    (the engine catches it). For one right-hand side only: scipy's LAPACK threads a
    many-column solve, slow on a busy machine."""
    _, _, x, info = lapack.dgesv(K, B)
    if info != 0:
        raise np.linalg.LinAlgError("Singular matrix")
    return x


def _held(P, A) -> np.ndarray:
    """P A: the rows of A along the held directions P (A itself for a pinned point, P the
    identity: a product saved at every KKT solve)."""
    return A if P is _PIN else P @ A


def _frames(frame) -> list:
    """A contact as [(frame id, P)]: P (k x 2) the world (x, z) directions it holds, the
    identity for a pinned point. ``frame``: an id (pinned), or a tuple of ids and (id, P)
    pairs held together (a foot flat: the toe pinned, the heel held along the ground's
    normal, P = n^T; two pinned points of one planar body would be redundant)."""
    items = frame if isinstance(frame, tuple) else (frame,)
    return [(f, _PIN) if not isinstance(f, tuple) else (f[0], np.atleast_2d(f[1]))
            for f in items]


def _is_prismatic(shortname: str) -> bool:
    # JointModelPX/PY/PZ and JointModelPrismaticUnaligned (not Planar, which nq != nv excludes)
    return shortname.startswith("JointModelP") and "Planar" not in shortname


def generated_urdf(params: RobotParams) -> str | None:
    """The URDF text of a generator ``model.urdf = "python:module:function"``, called as
    ``function(params)`` (None: the URDF is a file)."""
    spec = params.model.urdf
    if not spec.startswith("python:"):
        return None
    from .description import _import_near
    mod, _, fn = spec[len("python:"):].partition(":")
    try:
        gen = getattr(_import_near(mod, params.source), fn)
    except (ImportError, AttributeError, ValueError) as e:
        raise RobotError(f"{params.source}: model.urdf: {spec!r} does not import ({e}); "
                         f"allowed: a URDF file or 'python:module:function'") from None
    try:
        text = gen(params)
    except RobotError:
        raise
    except Exception as e:   # a user's generator: any failure is an input error
        raise RobotError(f"{params.source}: model.urdf: {spec}(params) failed: {e}") from None
    if not isinstance(text, str):
        raise RobotError(f"{params.source}: model.urdf: {spec} returned a "
                         f"{type(text).__name__}; allowed: the URDF text (a str)")
    return text


def _with_masses(text: str, masses: dict[str, float], source: str, name: str) -> str:
    """The URDF text with the named links' masses replaced, their inertias scaled by the
    same ratio (a link of zero mass gets a point mass at its inertial origin)."""
    import xml.etree.ElementTree as ET
    if not masses:
        return text
    try:
        root = ET.fromstring(text)
    except ET.ParseError as e:
        raise RuntimeError(str(e)) from None
    links = {ln.get("name"): ln for ln in root.iter("link")}
    for link, kg in masses.items():
        if link not in links:
            raise RobotError(f"{source}: model.mass: link {link!r} is not in {name}; "
                             f"allowed: {', '.join(n for n in links if n)}")
        inertial = links[link].find("inertial")
        if inertial is None:
            inertial = ET.SubElement(links[link], "inertial")
            ET.SubElement(inertial, "origin", xyz="0 0 0")
        mass = inertial.find("mass")
        if mass is None:
            mass = ET.SubElement(inertial, "mass", value="0")
        old = float(mass.get("value", "0"))
        mass.set("value", repr(kg))
        inertia = inertial.find("inertia")
        if inertia is None:
            inertia = ET.SubElement(inertial, "inertia", **{k: "0" for k in (
                "ixx", "ixy", "ixz", "iyy", "iyz", "izz")})
        for k, v in inertia.attrib.items():
            inertia.set(k, repr(float(v) * kg / old) if old > 0 else "0")
    return ET.tostring(root, encoding="unicode")


class RigidModel:
    """The Pinocchio model of a robot description, with its contacts and ground."""

    def __init__(self, params: RobotParams):
        self.params = params
        path = params.urdf_path
        text = generated_urdf(params)
        if text is None and not Path(path).is_file():
            raise RobotError(f"{params.source}: model.urdf: {str(path)!r} does not exist; "
                             f"allowed: a URDF file (a path relative to the TOML file) or "
                             f"'python:module:function' (a generator)")
        try:
            masses = params.link_masses()
            if text is not None or masses:
                text = text if text is not None else Path(path).read_text()
                text = _with_masses(text, masses, params.source, path.name)
                self.model = pin.buildModelFromXML(text)
            else:
                self.model = pin.buildModelFromUrdf(str(path))
        except (RuntimeError, ValueError) as e:
            first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
            raise RobotError(f"{params.source}: model.urdf: {str(path)!r} does not parse "
                             f"({first}); allowed: a URDF file") from None
        #: the URDF text the model was built from when it is not the file as it stands (a
        #: generator's, or the file's with [model.mass] applied); None: the file
        self.urdf_text = text
        m = self.model
        if m.nq != m.nv:
            raise RobotError(f"{params.source}: model.urdf: {str(path)!r} has joints with "
                             f"nq != nv (continuous, planar or floating); allowed: prismatic "
                             f"and revolute joints, one coordinate each")
        self.data = m.createData()
        self.nq = m.nq
        lower = np.tril_indices(m.nq, -1)
        # the strictly lower triangle's flat indices and their mirrors' (a symmetric matrix
        # from its upper triangle: one gather and one scatter, cheaper than 2-d fancy indexing)
        self._lower_flat = np.ravel_multi_index(lower, (m.nq, m.nq))
        self._upper_flat = np.ravel_multi_index(lower[::-1], (m.nq, m.nq))
        self._diag = np.diag_indices(m.nq)
        self.joint_names = [m.names[j] for j in range(1, m.njoints)]
        self.index = {name: m.idx_qs[m.getJointId(name)] for name in self.joint_names}
        d = params.model
        self.trans = tuple(self._joint(n, "model.translation") for n in d.translation)
        for n, axis in zip(d.translation, ("x", "z")):
            j = m.joints[m.getJointId(n)]
            if not _is_prismatic(j.shortname()):
                raise RobotError(f"{params.source}: model.translation: joint {n!r} is a "
                                 f"{j.shortname()}; allowed: a prismatic joint along world "
                                 f"{axis}")
        if d.section_coordinate:
            self._joint(d.section_coordinate, "model.section_coordinate")
        self.stance = self._frame(d.stance, "model.stance")
        self.strike = self._frame(d.strike, "model.strike")
        self.ground = PlaneGround(slope=params.ground.slope)
        self.relabel_matrix, self.relabel_offset = self._relabel()
        self._masses = sum(inertia.mass for inertia in m.inertias)
        self._check_translation()

    # ------------------------------------------------------------------ lookup
    def _joint(self, name: str, key: str) -> int:
        if name not in self.index:
            raise RobotError(f"{self.params.source}: {key}: joint {name!r} is not in "
                             f"{self.params.urdf_path.name}; allowed: "
                             f"{', '.join(self.joint_names)}")
        return self.index[name]

    def _frame(self, name: str, key: str) -> int:
        if not self.model.existFrame(name):
            frames = [f.name for f in self.model.frames if f.name != "universe"]
            raise RobotError(f"{self.params.source}: {key}: frame {name!r} is not in "
                             f"{self.params.urdf_path.name}; allowed: {', '.join(frames)}")
        ids = [i for i, f in enumerate(self.model.frames) if f.name == name]
        points = [i for i in ids if self.model.frames[i].type != pin.FrameType.JOINT]
        if not points:
            raise RobotError(f"{self.params.source}: {key}: {name!r} is a joint of "
                             f"{self.params.urdf_path.name}, not a point; allowed: a link "
                             f"(e.g. on a fixed joint at the contact point)")
        bodies = [i for i in points if self.model.frames[i].type == pin.FrameType.BODY]
        return (bodies or points)[0]

    def _relabel(self):
        n = self.nq
        S = np.zeros((n, n))
        c = np.zeros(n)
        mapped = set()
        for r in self.params.model.relabel:
            i = self._joint(r.target, f"model.relabel.{r.target}")
            j = self._joint(r.source, f"model.relabel.{r.target}.from")
            S[i, j] = r.sign
            c[i] = r.offset
            mapped.add(i)
        for i in range(n):
            if i not in mapped:
                S[i, i] = 1.0
        if abs(abs(np.linalg.det(S)) - 1.0) > 1e-12:
            raise RobotError(f"{self.params.source}: model.relabel: the map does not fit the "
                             f"state (a joint is the target of one entry and left unmapped "
                             f"as the source of none); allowed: a permutation of joints with "
                             f"signs")
        return S, c

    def _check_translation(self):
        """The translation joints move the whole robot along world x and z: every point's
        Jacobian column is the unit vector (what the symmetry and the gauge rely on)."""
        q = pin.neutral(self.model)
        for k, axis in zip(self.trans, (0, 1)):
            J = self.point_jacobian(q, self.stance)
            want = np.eye(2)[axis]
            if not np.allclose(J[:, k], want, atol=1e-12):
                name = self.params.model.translation[axis]
                raise RobotError(f"{self.params.source}: model.translation: joint {name!r} "
                                 f"does not move the robot along world {'xz'[axis]}; allowed: "
                                 f"a base prismatic joint with that axis")

    # ------------------------------------------------------------------ kinematics
    @property
    def total_mass(self) -> float:
        return float(self._masses)

    def point(self, q, frame: int) -> np.ndarray:
        """World (x, z) of a frame [m]."""
        pin.forwardKinematics(self.model, self.data, q)
        pin.updateFramePlacement(self.model, self.data, frame)
        return self.data.oMf[frame].translation[_XZ].copy()   # a view of data.oMf: copied

    def point_jacobian(self, q, frame: int) -> np.ndarray:
        """d(x, z)/dq of a frame (2 x nq)."""
        J = pin.computeFrameJacobian(self.model, self.data, q, frame, _LWA)
        return J[_XZ].copy()

    def com(self, q) -> np.ndarray:
        return pin.centerOfMass(self.model, self.data, q)[_XZ].copy()

    def mass_matrix(self, q) -> np.ndarray:
        return self._symmetric(pin.crba(self.model, self.data, q))   # its upper triangle

    def _symmetric(self, A) -> np.ndarray:
        """A copy of ``A`` with its strictly lower triangle from its upper one."""
        A = np.array(A, dtype=float, order="C")
        flat = A.reshape(-1)                    # a view
        flat[self._lower_flat] = flat[self._upper_flat]
        return A

    def energy(self, x) -> tuple[float, float]:
        """(kinetic T, potential U) [J]; U = m g z_G with zero at z = 0."""
        q, v = x[:self.nq], x[self.nq:]
        T = pin.computeKineticEnergy(self.model, self.data, q, v)
        U = pin.computePotentialEnergy(self.model, self.data, q)
        return float(T), float(U)

    def height(self, q, frame: int) -> float:
        """Height of a frame above the ground, along its normal [m]."""
        p = self.point(q, frame)
        return self.ground.distance(p[0], p[1])

    def heights(self, q, frames) -> list[float]:
        """:meth:`height` of each frame, from one forward kinematics."""
        m, d = self.model, self.data
        pin.forwardKinematics(m, d, q)
        out = []
        for f in frames:
            pin.updateFramePlacement(m, d, f)
            p = d.oMf[f].translation
            out.append(self.ground.distance(p[0], p[2]))
        return out

    def ahead(self, q) -> float:
        """How far the strike contact is ahead of the stance contact along the ground [m]."""
        d = self.point(q, self.strike) - self.point(q, self.stance)
        return float(self.ground.tangent @ d)

    # ------------------------------------------------------------------ dynamics
    def free_acceleration(self, q, v, tau) -> np.ndarray:
        """q'' with no contact (flight): H q'' = tau - b, by Pinocchio's ABA."""
        return pin.aba(self.model, self.data, q, v, tau).copy()

    def free_acceleration_derivatives(self, q, v, tau):
        """(q'', dq''/dq, dq''/dv, dq''/dtau = H^-1) of :meth:`free_acceleration` (q'' from
        the same ABA call; the derivatives from ``computeABADerivatives``)."""
        m, d = self.model, self.data
        a = pin.aba(m, d, q, v, tau).copy()
        da_dq, da_dv, Minv = pin.computeABADerivatives(m, d, q, v, tau)
        # only Minv's upper triangle is certain (data.Minv)
        return a, da_dq.copy(), da_dv.copy(), self._symmetric(Minv)

    def _kkt(self, q, v, tau, frame):
        """The KKT system of the contact ``frame`` (an id, pinned, or a tuple, see
        :func:`_frames`) and its solution: (a, f, K, J6), f the force along each held
        direction in turn ((x, z) of a pinned frame), J6 the frames' 6-row
        LOCAL_WORLD_ALIGNED Jacobians stacked."""
        m, d, n = self.model, self.data, self.nq
        frames = _frames(frame)
        H = self.mass_matrix(q)
        b = pin.nonLinearEffects(m, d, q, v)
        J6 = np.vstack([pin.computeFrameJacobian(m, d, q, f, _LWA) for f, _ in frames])
        J = np.vstack([_held(P, J6[6 * i:6 * i + 3:2]) for i, (_, P) in enumerate(frames)])
        pin.forwardKinematics(m, d, q, v, np.zeros(n))
        Jdv = np.concatenate([_held(P, pin.getFrameClassicalAcceleration(m, d, f, _LWA)
                                    .linear[_XZ]) for f, P in frames])
        k = J.shape[0]
        K = np.zeros((n + k, n + k))
        K[:n, :n], K[:n, n:], K[n:, :n] = H, J.T, J
        sol = _solve(K, np.concatenate([tau - b, -Jdv]))
        return sol[:n], -sol[n:], K, J6

    def pinned_acceleration(self, q, v, tau, frame: int | None = None
                            ) -> tuple[np.ndarray, np.ndarray]:
        """(q'', contact force (f_x, f_z) [N]) with the contact ``frame`` (default: the
        stance contact) pinned: the KKT system [H J^T; J 0] [q''; -f] = [tau - b; -J'v]."""
        a, f, _, _ = self._kkt(q, v, tau, self.stance if frame is None else frame)
        return a, f

    def pinned_acceleration_derivatives(self, q, v, tau, frame: int | None = None):
        """(q'', f, dq''/dq, dq''/dv, dq''/dtau, df/dq, df/dv, df/dtau) of
        :meth:`pinned_acceleration` (q'' and f from the same KKT solve).

        The KKT equations ID(q, v, q'') - J^T f = tau (f world-fixed at the contact) and
        c(q, v, q'') = 0 (the contact's classical acceleration, x and z rows) differentiated:
        [H J^T; J 0] [dq''; -df] = [dtau - dID_f; -dc], with dID_f from
        ``computeRNEADerivatives`` with f as the parent joint's external force (Pinocchio
        holds it fixed in the joint's frame; a world-fixed force adds J_p^T (w_k x f) to
        column k) and dc from the LOCAL frame-acceleration derivatives rotated to the world
        (pin 4.1's LOCAL_WORLD_ALIGNED ones are not the derivatives of the LWA acceleration
        it computes)."""
        m, d, n = self.model, self.data, self.nq
        frame = self.stance if frame is None else frame
        frames = _frames(frame)
        a, f, K, J6 = self._kkt(q, v, tau, frame)
        k = len(f)
        # each contact force as an external force on its parent joint, in the joint's frame
        fext = [pin.Force.Zero() for _ in range(m.njoints)]
        world_fixed = np.zeros((n, n))    # J_p^T (w_k x f) summed over the contacts
        starts = [0]                      # each frame's first row in f (np.cumsum: ~5 us)
        for _, P in frames:
            starts.append(starts[-1] + len(P))
        for i, (fr, P) in enumerate(frames):
            fw = P.T @ f[starts[i]:starts[i + 1]]            # the world (x, z) force
            f3 = np.array([fw[0], 0.0, fw[1]])
            Jl, Jw = J6[6 * i:6 * i + 3], J6[6 * i + 3:6 * i + 6]
            jid = m.frames[fr].parentJoint
            pin.updateFramePlacement(m, d, fr)    # oMi from _kkt's forwardKinematics
            fext[jid] = fext[jid] + d.oMi[jid].actInv(
                pin.Force(f3, _cross(d.oMf[fr].translation, f3)))
            world_fixed += Jl.T.dot(_cross(f3, Jw))
        dID_dq, dID_dv, _ = pin.computeRNEADerivatives(m, d, q, v, a, fext)
        # the KKT right-hand sides: [-dID_dq, -dID_dv, I; -dc_dq, -dc_dv, 0]
        rhs = np.zeros((n + k, 3 * n))
        rhs[:n, :n] = world_fixed - dID_dq                 # dID_dq + J_p^T (w_k x f), negated
        np.negative(dID_dv, out=rhs[:n, n:2 * n])
        rhs[:n, 2 * n:][self._diag] = 1.0
        # each contact's classical acceleration c = R (a_L + w_L x v_L) and its derivatives
        pin.computeForwardKinematicsDerivatives(m, d, q, v, a)
        for i, (fr, P) in enumerate(frames):
            v_dq, a_dq, a_dv, a_da = pin.getFrameAccelerationDerivatives(m, d, fr, pin.LOCAL)
            vel = pin.getFrameVelocity(m, d, fr, pin.LOCAL)
            w, vl = vel.angular, vel.linear
            R = d.oMf[fr].rotation
            # d(w x v_L) = dw x v_L + w x dv_L = w x dv_L - v_L x dw; dc/dq_k has also the
            # rotation's term w_k x c, zero for a pinned frame (c = 0 at the KKT solution),
            # not along the directions a frame held along the normal leaves free
            dcL_dq = a_dq[:3] + _cross(w, v_dq[:3]) - _cross(vl, v_dq[3:])
            dcL_dv = a_dv[:3] + _cross(w, a_da[:3]) - _cross(vl, a_da[3:])
            dc_dq = R.dot(dcL_dq)
            if P is not _PIN:
                c = R.dot(pin.getFrameClassicalAcceleration(m, d, fr, pin.LOCAL).linear)
                dc_dq -= _cross(c, J6[6 * i + 3:6 * i + 6])
            rows = slice(n + starts[i], n + starts[i + 1])
            rhs[rows, :n] = -_held(P, dc_dq[_XZ])
            rhs[rows, n:2 * n] = -_held(P, R[_XZ].dot(dcL_dv))
        # numpy's solve (scipy's LAPACK threads a many-column solve, slow on a busy machine)
        sol = np.linalg.solve(K, rhs)
        da, df = sol[:n], -sol[n:]
        return (a, f, da[:, :n], da[:, n:2 * n], da[:, 2 * n:], df[:, :n], df[:, n:2 * n],
                df[:, 2 * n:])

    def plastic_impact(self, q, v, frame) -> tuple[np.ndarray, np.ndarray]:
        """(v+, impulse [N s]) of a plastic impact of ``frame`` (an id, or a tuple of ids
        that stop together) with every other contact released: v+ = v - H^-1 J^T
        (J H^-1 J^T)^-1 J v (the frames stop)."""
        H = self.mass_matrix(q)
        J = np.vstack([P @ self.point_jacobian(q, f) for f, P in _frames(frame)])
        v_plus = v - impact_projection(H, J) @ v
        # the impulse from the momentum balance H (v+ - v-) = J^T Lambda
        impulse = np.linalg.lstsq(J.T, H @ (v_plus - v), rcond=None)[0]
        return v_plus, impulse

    def relabel(self, x) -> np.ndarray:
        n = self.nq
        S, c = self.relabel_matrix, self.relabel_offset
        return np.concatenate([S @ x[:n] + c, S @ x[n:]])

    def gauge(self, x, frame: int | None = None) -> np.ndarray:
        """The state translated along x and z so that the contact ``frame`` (default: the
        stance contact) is at the origin (the translation symmetry's chart: the orbit is
        periodic modulo it)."""
        x = np.array(x, dtype=float)
        p = self.point(x[:self.nq], self.stance if frame is None else frame)
        x[self.trans[0]] -= p[0]
        x[self.trans[1]] -= p[1]
        return x

    def symmetry_vector(self) -> np.ndarray:
        """The generator of the translation along the ground, in the state space."""
        s = np.zeros(2 * self.nq)
        t = self.ground.tangent
        s[self.trans[0]], s[self.trans[1]] = t[0], t[1]
        return s

    def angle_like(self) -> np.ndarray:
        """True for revolute coordinates (for scaling and for degrees in output)."""
        out = np.zeros(self.nq, dtype=bool)
        for name, i in self.index.items():
            j = self.model.joints[self.model.getJointId(name)]
            out[i] = not _is_prismatic(j.shortname())
        return out
