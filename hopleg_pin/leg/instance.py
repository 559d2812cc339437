"""The paper's leg written as a robot description of the runner shape: its URDF generator
and its laws (3)-(9) with the torsional springs, as the plug-ins the generic robot layer
takes (``hopleg_pin/data/zelei2019_description.toml``).

    [model]
    shape = "runner"
    urdf = "python:hopleg_pin.leg.instance:urdf"    # the leg's generated URDF
    translation = ["x_A", "z_A"]                    # the toe A is the floating base's origin
    controller = "hopleg_pin.leg.instance:PaperLaws"
    stance = "A"                                    # the tiptoe: pinned in stance ...
    strike = "A"                                    # ... and its touchdown ends a period
    section = "touchdown"

    [controller]
    config = "zelei2019.toml"      # the leg's parameter file (relative to this file)
    case = "A"                     # one of its cases ("" for none)
    Kv = 0.4                       # any field of the leg's [control] table overrides it

The generic runner integrates the same laws as the leg's own system
(:class:`~.hybrid.leg_system.LegHybridSystem`, whose law objects this plug-in calls), in
Pinocchio's coordinates, with the generic layer's analytic Jacobians (this plug-in's
:meth:`PaperLaws.torques_jacobian` is the laws' part, from the leg's law Jacobians); the
leg's own system stays the leg's fast path, with its cache and its studies. The mode state is the
sign pair (s12, s23) of the ground law (7)-(8), switched where th12' or th23' crosses zero.

What this instance does not carry, and refuses: a stuck joint (the sign 0 of Filippov
sliding, where the sgn law holds a joint still), a heel contact, a finite friction (slip), a
held law energy, and a lift-off reading other than push_to_pull. A switch into a stuck joint
ends the run with a message naming it.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from ..config import replace_path
from ..robot.description import RobotError
from .body.coords import K_PIN, from_pin
from .body.leg import Leg
from .body.urdf import urdf_from_body
from .control import stance_key
from .control.modes import FLIGHT
from .hybrid.leg_system import LegHybridSystem
from .params import Params, load_params

__all__ = ["PaperLaws", "leg_params", "urdf"]

#: the options of the [controller] table that are not the leg's control gains
_OWN = ("config", "case")
#: d x_paper / d x_pin: x_paper = K^-1 (x_pin - C), K = blockdiag(T, T)
_K_INV = np.ascontiguousarray(np.linalg.inv(K_PIN))


def leg_params(options, source: str) -> Params:
    """The leg's parameter set of a description's ``[controller]`` options (``config``
    relative to the description file ``source``)."""
    where = f"{source}: controller"
    if options is None or not isinstance(getattr(options, "config", None), str):
        raise RobotError(f"{where}.config: missing; allowed: the leg's parameter file, e.g. "
                         f"config = \"zelei2019.toml\"")
    path = Path(options.config)
    path = path if path.is_absolute() else Path(source).parent / path
    try:
        p = load_params(path)
        case = getattr(options, "case", "")
        if case:
            p = p.case(case)
        for f in dataclasses.fields(options):
            if f.name not in _OWN:
                p = replace_path(p, f"control.{f.name}", getattr(options, f.name),
                                 key=f"controller.{f.name}")
    except (ValueError, OSError) as e:
        raise RobotError(f"{where}: {e}") from None
    r, c = p.readings, p.contact
    unsupported = [(r.law_energy_hold != "none", "readings.law_energy_hold",
                    r.law_energy_hold, "none"),
                   (r.liftoff != "push_to_pull", "readings.liftoff", r.liftoff,
                    "push_to_pull"),
                   (math.isfinite(c.friction), "contact.friction", c.friction, "inf"),
                   (bool(c.heel), "contact.heel", c.heel, "false")]
    for bad, key, value, allowed in unsupported:
        if bad:
            raise RobotError(f"{where}: the leg's {key} = {value!r} is not carried by the "
                             f"leg as a description; allowed: {allowed} (the leg's own "
                             f"commands take it: --config {path})")
    return p


def urdf(params) -> str:
    """The leg's URDF of the description's parameters (the generator of ``model.urdf``)."""
    return urdf_from_body(leg_params(params.controller, params.source).body)


def _sign(x: float) -> int:
    return 1 if x >= 0.0 else -1


class PaperLaws:
    """The paper's flight and ground laws with the springs, for the generic runner."""

    def __init__(self, model, options):
        p = leg_params(options, model.params.source)
        self.system = LegHybridSystem(Leg(p))
        names = [model.model.names[j] for j in range(1, model.model.njoints)]
        mine = [self.system.model.names[j] for j in range(1, self.system.model.njoints)]
        if names != mine:
            raise RobotError(f"{model.params.source}: model.urdf: joints {names}; allowed: the "
                             f"leg's {mine} (its generated URDF)")
        self.ankle, self.knee = model.index["ankle"], model.index["knee"]

    def _x(self, q, v) -> np.ndarray:
        qp, vp = from_pin(np.asarray(q, dtype=float), np.asarray(v, dtype=float))
        return np.concatenate([qp, vp])

    def torques(self, q, v, mode) -> np.ndarray:
        """Springs + laws in Pinocchio's joint order [N m]: (3)-(6) in flight, (7)-(9) with
        the mode's sign pair in stance."""
        x = self._x(q, v)
        if mode.phase == "flight":
            return self.system.flight_tau(x)
        s12, s23 = mode.state
        return self.system.stance_tau(x, s12, s23)

    def torques_jacobian(self, q, v, mode) -> np.ndarray:
        """d torques / d (q, v) (6 x 12, Pinocchio's coordinates): the laws' Jacobians
        (``values_jacobian`` of the flight or the ground controller, in paper coordinates)
        plus the springs', mapped by d x_paper / d x_pin = K^-1."""
        s = self.system
        x = self._x(q, v)
        if mode.phase == "flight":
            _, J = s.flight_controller.values_jacobian(x, FLIGHT)
        else:
            _, J = s.ground_controller.values_jacobian(x, s._key(*mode.state, s.primary))
        return (J + s.springs.torques_jacobian()).dot(_K_INV)

    def enter(self, q, v, phase, contact):
        """A stance starts with the signs of th12' and th23' (the leg's rule after an
        impact); flight has no state."""
        if phase != "stance":
            return None
        return (_sign(v[self.ankle]), _sign(v[self.knee]))

    def switches(self, mode):
        if mode.phase != "stance":
            return []
        s12, s23 = mode.state
        return [("switch_th12", lambda q, v: v[self.ankle], -s12,
                 lambda q, v: self._flipped(q, v, mode, 0)),
                ("switch_th23", lambda q, v: v[self.knee], -s23,
                 lambda q, v: self._flipped(q, v, mode, 1))]

    def _flipped(self, q, v, mode, j):
        """The sign pair after th12' (j = 0) or th23' (j = 1) reaches zero: the flip,
        unless the leg's rule would hold the joint stuck there (not carried here)."""
        s = list(mode.state)
        x = self._x(q, v)
        stuck = tuple(0 if k == j else s[k] for k in range(2))
        key = stance_key(*s)
        after = self.system._after_switch(x, key, 3 + j)
        if after == stance_key(*stuck):
            raise RobotError(f"switch_th{'12' if j == 0 else '23'}: the ground law holds "
                             f"the joint stuck here (Filippov sliding), which the leg as a "
                             f"description does not carry; the leg's own commands do")
        s[j] = -s[j]
        return tuple(s)
