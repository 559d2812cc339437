"""The leg as a Pinocchio model, seen in the paper's coordinates.

Paper coordinates (MODEL_NOTES): ``q = [xA, zA, th1, th12, th23, thr]`` with thr the absolute
wheel angle; the map to Pinocchio's joint coordinates is leg/body/coords.py (q_pin = T q + c).
Every quantity here is computed by Pinocchio and returned in paper coordinates; the energy,
Pi_A and the springs are the objects of leg/body/energy.py, leg/body/momentum.py and
leg/body/springs.py (each beside its gradient), which the hybrid system uses too.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
from scipy.optimize import brentq

from ...errors import InputError
from ..params import Params, load_params
from .coords import C_PIN, GAMMA_Q, T_INV, T_PIN, from_pin, to_pin  # noqa: F401 (re-export)
from .energy import Energy
from .foot import add_heel_frame, ground_of
from .momentum import TiptoeMomentum
from .springs import JointSprings
from .urdf import JOINT_NAMES, POINT_FRAMES, urdf_from_body

__all__ = ["Leg", "load_leg", "T_PIN", "C_PIN", "GAMMA_Q"]

class Leg:
    """A leg model: constant Pinocchio model plus its parameters; no per-call state is kept
    except Pinocchio's workspace ``data`` (create one Leg per thread or process)."""

    def __init__(self, params: Params, urdf_path: str | Path | None = None):
        self.params = params
        if urdf_path is None:
            self.urdf_text = urdf_from_body(params.body)
            self.model = pin.buildModelFromXML(self.urdf_text)
        else:
            self.urdf_text = Path(urdf_path).read_text()
            self.model = pin.buildModelFromUrdf(str(urdf_path))
        self.urdf_path = None if urdf_path is None else str(urdf_path)
        self.model.gravity.linear = np.array([0.0, 0.0, -params.body.gravity])
        self._check_structure()
        add_heel_frame(self.model, params.contact.heel_offset)
        self.data = self.model.createData()
        self.frame_ids = {n: self.model.getFrameId(n) for n in POINT_FRAMES}
        self.foot_joint = self.model.getJointId("foot")
        self.mass = float(sum(I.mass for I in self.model.inertias))
        self.kB, self.kC = params.kB, params.kC
        self.alpha12, self.alpha23 = params.springs.alpha12, params.springs.alpha23
        self.springs_in_energy = params.readings.energy_includes_springs
        self.springs = JointSprings.of(params)
        self.energy_model = Energy(self.model, self.data, self.springs, self.springs_in_energy,
                                   ground_of(params))
        self._momenta: dict[tuple[bool, bool], TiptoeMomentum] = {}

    def _check_structure(self) -> None:
        names = tuple(self.model.names[1:])
        if names != JOINT_NAMES or self.model.nq != 6 or self.model.nv != 6:
            raise InputError(f"urdf: joints are {names} (nq={self.model.nq}); allowed: the "
                             f"chain {JOINT_NAMES} of 1-DoF joints (see leg/body/urdf.py)")
        for n in POINT_FRAMES:
            if not self.model.existFrame(n):
                raise InputError(f"urdf: frame {n!r} missing; allowed: a URDF with frames "
                                 f"{POINT_FRAMES}")

    # ---------------------------------------------------------------- coordinate maps
    to_pin = staticmethod(to_pin)
    from_pin = staticmethod(from_pin)

    # ---------------------------------------------------------------- dynamics terms
    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """H(q) in paper coordinates [kg, kg m, kg m^2]."""
        M = pin.crba(self.model, self.data, self.to_pin(q))
        M = np.triu(M) + np.triu(M, 1).T
        return T_PIN.T @ M @ T_PIN

    def nonlinear_effects(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """C(q, v) + gravity term in paper coordinates (H qdd + this = Q_springs+controls)."""
        qp, vp = self.to_pin(q, v)
        return T_PIN.T @ pin.nonLinearEffects(self.model, self.data, qp, vp)

    def spring_torques(self, q: np.ndarray) -> np.ndarray:
        """Generalized spring forces (2) in paper coordinates [N m] (the ankle and knee rows
        of T are unit vectors: the joint torques are the generalized forces)."""
        return self.springs.torques(q)

    # ---------------------------------------------------------------- energy
    def gravity_energy(self, q: np.ndarray) -> float:
        """m g z_G, zero of gravity at z = 0 [J]."""
        return float(pin.computePotentialEnergy(self.model, self.data, self.to_pin(q)))

    def spring_energy(self, q: np.ndarray) -> float:
        """Energy stored in the two torsional springs [J]."""
        return self.springs.energy(q)

    def potential_energy(self, q: np.ndarray) -> float:
        """U: gravity, plus the springs unless the reading leaves them out [J] (E at rest,
        from the one energy of leg/body/energy.py)."""
        return self.energy_model.value(np.concatenate([q, np.zeros(6)]))

    def kinetic_energy(self, q: np.ndarray, v: np.ndarray) -> float:
        """T = 1/2 v^T H v, the wheel's spin included [J]."""
        qp, vp = self.to_pin(q, v)
        return float(pin.computeKineticEnergy(self.model, self.data, qp, vp))

    def energy(self, q: np.ndarray, v: np.ndarray) -> float:
        """E = T + U, the energy the ground controller regulates [J] (leg/body/energy.py)."""
        return self.energy_model.value(np.concatenate([q, v]))

    # ---------------------------------------------------------------- kinematics
    def com(self, q: np.ndarray) -> np.ndarray:
        """(x_G, z_G) [m]."""
        c = pin.centerOfMass(self.model, self.data, self.to_pin(q), False)
        return np.array([c[0], c[2]])

    def com_velocity(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """(xdot_G, zdot_G) [m/s]."""
        qp, vp = self.to_pin(q, v)
        pin.centerOfMass(self.model, self.data, qp, vp, False)
        return np.array([self.data.vcom[0][0], self.data.vcom[0][2]])

    def point_height(self, name: str, q: np.ndarray) -> float:
        """z of one of the points A, B, C, D [m] (one frame placement, for guards)."""
        pin.forwardKinematics(self.model, self.data, self.to_pin(q))
        return float(pin.updateFramePlacement(self.model, self.data,
                                              self.frame_ids[name]).translation[2])

    def com_height(self, q: np.ndarray) -> float:
        """z_G [m]."""
        return float(pin.centerOfMass(self.model, self.data, self.to_pin(q), False)[2])

    def points(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """Positions (x, z) of the tiptoe A, ankle B, knee C and hip D [m]."""
        pin.framesForwardKinematics(self.model, self.data, self.to_pin(q))
        out = {}
        for n, fid in self.frame_ids.items():
            t = self.data.oMf[fid].translation
            out[n] = np.array([t[0], t[2]])
        return out

    def angular_momentum_about_tiptoe(self, q: np.ndarray, v: np.ndarray,
                                      relative: bool | None = None,
                                      wheel_spin: bool | None = None) -> float:
        """Pi_A: angular momentum of the whole leg about the tiptoe A [kg m^2/s].

        Positive when a CoM above A moves forward (the y component of r x p, times the
        ``pi_a_sign`` reading). ``relative`` (default: the ``pi_a`` reading) takes the
        velocities relative to the moving tiptoe instead of absolute ones. With the
        ``pi_a_wheel_spin`` reading false (or ``wheel_spin=False``) the wheel's own spin
        J_r th_r' is left out: Pi_A is then dT/d(th1'), the generalized momentum of th1.
        """
        r = self.params.readings
        key = (r.pi_a == "relative" if relative is None else bool(relative),
               r.pi_a_wheel_spin if wheel_spin is None else bool(wheel_spin))
        m = self._momenta.get(key)
        if m is None:
            m = TiptoeMomentum.of(self.model, self.data, self.params, relative=key[0],
                                  wheel_spin=key[1])
            self._momenta[key] = m
        return m.pi_a(np.concatenate([q, v]))

    # ---------------------------------------------------------------- configurations
    def standing_configuration(self) -> np.ndarray:
        """q with the rest angles, tiptoe at the origin, wheel at 0 and G above A."""

        def dx(th1: float) -> float:
            return self.com(np.array([0.0, 0.0, th1, self.alpha12, self.alpha23, 0.0]))[0]

        # G above A: scan for the sign change nearest to a flat foot, then refine.
        grid = np.linspace(-0.5 * math.pi, 0.5 * math.pi, 181)
        vals = np.array([dx(t) for t in grid])
        idx = np.nonzero(np.sign(vals[:-1]) != np.sign(vals[1:]))[0]
        if idx.size == 0:
            raise InputError("standing_configuration: no foot angle puts G above A")
        i = idx[np.argmin(np.abs(grid[idx]))]
        th1 = brentq(dx, grid[i], grid[i + 1], xtol=1e-14)
        return np.array([0.0, 0.0, th1, self.alpha12, self.alpha23, 0.0])

    def contact_jacobian(self, q: np.ndarray) -> np.ndarray:
        """gamma_q for gamma = [xA, zA], from Pinocchio's frame Jacobian at A (2 x 6)."""
        qp = self.to_pin(q)
        J = pin.computeFrameJacobian(self.model, self.data, qp, self.frame_ids["A"],
                                     pin.LOCAL_WORLD_ALIGNED)
        return J[[0, 2], :] @ T_PIN


def load_leg(config: str | Path | Params | None = None, urdf: str | Path | None = None) -> Leg:
    """Load the leg: parameters from a TOML file (default: the paper) or a Params object,
    and the URDF generated from them unless a user ``urdf`` path is given."""
    params = config if isinstance(config, Params) else load_params(config)
    return Leg(params, urdf)
