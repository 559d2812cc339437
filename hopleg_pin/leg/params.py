"""The leg's parameter set (Tables 1-3 of the paper and what lies beyond it), loaded from
TOML by the machinery of :mod:`hopleg_pin.config`: the body, springs, control gains, readings,
limits and foot contacts, and the named cases.

Every field carries its unit, bounds and a doc string in ``dataclasses.field(metadata=...)``;
the loader checks each value against them and names the key, the value and what is allowed.
Angles are degrees in the TOML files (key suffix ``_deg``) and radians in the objects.
A dotted path (``"control.Kv"``, ``"springs.alpha12_deg"``) is read by
:func:`~hopleg_pin.config.get_path` and written by :func:`~hopleg_pin.config.replace_path`,
both in TOML units (angles as ``*_deg`` in degrees).
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from types import MappingProxyType
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

from ..config import (Ground, ParameterError, _build, _build_optional, _p, _parse_cases, _pd,
                      replace_path)

__all__ = [
    "Segment",
    "Wheel",
    "Body",
    "Springs",
    "Control",
    "Readings",
    "Limits",
    "Contact",
    "Params",
    "load_params",
    "params_from_dict",
    "default_config_path",
    "params_to_dict",
]


@dataclass(frozen=True)
class Segment:
    """A homogeneous bar (foot, shank or thigh)."""

    mass_fraction: float = _p("segment mass / body mass", "1", 0.0, 1.0, lo_open=True)
    length_fraction: float = _p("segment length / body height", "1", 0.0, 1.0, lo_open=True)
    radius_of_gyration: float = _p(
        "radius of gyration about the segment CoM / segment length (bar: 1/sqrt(12))",
        "1", 0.0, 1.0, lo_open=True)
    com_fraction: float = _p(
        "distance of the segment CoM from its proximal-to-ground end / length (bar: 0.5)",
        "1", 0.0, 1.0)


@dataclass(frozen=True)
class Wheel:
    """The reaction wheel at the hip D standing for the upper body."""

    mass_fraction: float = _p("wheel mass / body mass", "1", 0.0, 1.0, lo_open=True)
    inertia: float = _p("moment of inertia J_r about D", "kg m^2", 0.0, None, lo_open=True)
    radius: float = _p("drawn radius (visual only)", "m", 0.0, None, lo_open=True)


@dataclass(frozen=True)
class Body:
    """Anthropometry: whole-body mass and height and the per-segment fractions."""

    name: str = _p("name of the anthropometric table", "-")
    mass: float = _p("body mass m_b", "kg", 0.0, None, lo_open=True)
    height: float = _p("body height l_b", "m", 0.0, None, lo_open=True)
    gravity: float = _p("gravitational acceleration", "m/s^2", 0.0, None)
    foot: Segment = _p("segment 1, tiptoe A to ankle B", "-")
    shank: Segment = _p("segment 2, ankle B to knee C", "-")
    thigh: Segment = _p("segment 3, knee C to hip D", "-")
    wheel: Wheel = _p("reaction wheel at D", "-")

    @property
    def segments(self) -> tuple[Segment, Segment, Segment]:
        return (self.foot, self.shank, self.thigh)

    def segment_mass(self, i: int) -> float:
        """Mass of segment i = 1 (foot), 2 (shank), 3 (thigh) [kg]."""
        return self.segments[i - 1].mass_fraction * self.mass

    def segment_length(self, i: int) -> float:
        """Length of segment i [m]."""
        return self.segments[i - 1].length_fraction * self.height

    def segment_inertia(self, i: int) -> float:
        """Moment of inertia of segment i about its own CoM [kg m^2]."""
        s = self.segments[i - 1]
        return self.segment_mass(i) * (s.radius_of_gyration * self.segment_length(i)) ** 2

    @property
    def wheel_mass(self) -> float:
        return self.wheel.mass_fraction * self.mass


@dataclass(frozen=True)
class Springs:
    """Torsional springs (2) at the ankle and the knee."""

    alpha12: float = _p("ankle rest angle (TOML: alpha12_deg)", "rad", 0.0, 2 * math.pi,
                        lo_open=True, deg=True)
    alpha23: float = _p("knee rest angle (TOML: alpha23_deg)", "rad", 0.0, 2 * math.pi,
                        lo_open=True, deg=True)
    kB: float = _p("ankle spring stiffness k_B", "N m/rad", 0.0, None)
    kC: float = _p("knee spring stiffness k_C", "N m/rad", 0.0, None)


@dataclass(frozen=True)
class Control:
    """Gains of the flight laws (3)-(6) and the ground laws (7)-(9)."""

    DB: float = _p("flight ankle damping D_B (3)", "N m s/rad", 0.0, None)
    DC: float = _p("flight knee damping D_C (4)", "N m s/rad", 0.0, None)
    P: float = _p("flight hip gain P on the tiptoe position error (5)", "N m/m", None, None)
    D: float = _p("flight hip gain D on the tiptoe velocity error (5)", "N m s/m", None, None)
    P_Pi: float = _p("foot-placement gain P_Pi on the angular momentum Pi_A (6)",
                     "m/(kg m^2/s)", None, None)
    Kv: float = _p("foot-placement offset K_v (6), sets the locomotion velocity", "m",
                   -5.0, 5.0)
    PE: float = _p("ground energy gain P_E (7)-(8)", "N m/J", 0.0, None)
    E0: float = _p("target mechanical energy E_0", "J", 0.0, None)
    Pr: float = _p("ground wheel stiffness P_r (9)", "N m/rad", None, None)
    Dr: float = _p("ground wheel damping D_r (9)", "N m s/rad", None, None)
    flight_wheel_hold: float = _p(
        "extra flight hip stiffness on the wheel angle; 0 in the paper (a homotopy aid only)",
        "N m/rad", 0.0, None)


@dataclass(frozen=True)
class Readings:
    """Readings of the paper where its text is silent (see docs/paper-comparison.md)."""

    pi_a: str = _p("how Pi_A is computed: 'absolute' velocities about the moving tiptoe, or "
                   "velocities 'relative' to the tiptoe", "-",
                   choices=("absolute", "relative"))
    pi_a_sign: float = _p("sense of Pi_A: +1 makes forward motion of a CoM above A positive",
                          "1", -1.0, 1.0)
    pi_a_wheel_spin: bool = _p("Pi_A includes the wheel's own spin J_r th_r' (true), or not "
                               "(false: Pi_A is then the generalized momentum dT/d(th1') of the "
                               "paper's coordinates, in which th_r is absolute)", "-")
    energy_includes_springs: bool = _p("E = T + U_gravity (+ spring energy if true)", "-")
    swap_spring_stiffness: bool = _p("read Table 2 as k_B = 1300, k_C = 1200 (swap order)", "-")
    liftoff: str = _p("lift-off rule: 'push_to_pull' (vertical force crosses from pushing to "
                      "pulling) or 'any_zero' (any zero crossing of the vertical force)", "-",
                      choices=("push_to_pull", "any_zero"))
    energy_law: str = _p("the sgn() of (7)-(8): 'sgn' (torque flips with the joint velocity, "
                         "power -P_E (E-E0)|th'| always) or 'extension_only' (torque only while "
                         "the joint extends, th12' > 0, th23' < 0; zero while it flexes)", "-",
                         choices=("sgn", "extension_only"))
    stance_wheel_angle: str = _p("theta_r in (9): the 'absolute' wheel angle or the 'hip' "
                                 "angle between wheel and thigh", "-",
                                 choices=("absolute", "hip"))
    law_kinetic_energy: str = _p("the kinetic term of the E that (7)-(8) regulate: 'T' (E = T + "
                                 "U, the mechanical energy) or '2T' (E = 2 T + U: the kinetic "
                                 "energy counted without its 1/2; equals U_s standing still)",
                                 "-", choices=("T", "2T"))
    stance_dampers: bool = _p("the flight dampers (3)-(4) (-D_B th12', -D_C th23') act in the "
                              "ground phase too, added to (7)-(8) (false: the paper's (7)-(8))",
                              "-")
    law_energy_hold: str = _p("which E the ground law (7)-(8) sees in stance: 'none' (E of the "
                              "current state), 'touchdown' (E measured right after the impact, "
                              "held through the stance) or 'midstance' (the touchdown value "
                              "until the CoM's lowest point, z_G' = 0 upward, then E there, "
                              "held to lift-off); the held value is a 13th state "
                              "(leg/hybrid/held_energy.py)", "-",
                              choices=("none", "touchdown", "midstance"))


@dataclass(frozen=True)
class Limits:
    """Bounds that turn a run that goes wrong into a status instead of a hang."""

    fall_height: float = _p("the leg has fallen when the hip D or the CoM is below this height",
                            "m", None, None)
    max_flight_time: float = _p("no touchdown within this time ends the run", "s", 0.0, None,
                                lo_open=True)
    max_stance_time: float = _p("no lift-off within this time ends the run", "s", 0.0, None,
                                lo_open=True)
    rtol: float = _p("relative tolerance of the integrator", "1", 0.0, 1e-2, lo_open=True)
    atol: float = _p("absolute tolerance of the integrator", "state units", 0.0, 1e-2,
                     lo_open=True)


@dataclass(frozen=True)
class Contact:
    """The foot's contacts with the ground (beyond the paper, docs/beyond.md)."""

    friction: float = _pd(math.inf, "Coulomb friction coefficient mu of the ground (inf: the "
                                    "tiptoe never slips, the paper's assumption)", "1", 0.0,
                          None, lo_open=True, inf_ok=True)
    heel: bool = _pd(False, "the heel is a second unilateral contact (false: the tiptoe "
                            "alone, the paper's model)", "-")
    heel_offset: float = _pd(0.0, "distance of the heel contact point behind the ankle B, "
                                  "along the foot (0: the ankle B itself)", "m", 0.0, 0.2)


@dataclass(frozen=True)
class Params:
    """A complete parameter set."""

    body: Body = _p("anthropometry", "-")
    springs: Springs = _p("torsional springs", "-")
    control: Control = _p("control gains", "-")
    readings: Readings = _p("readings of the paper", "-")
    limits: Limits = _p("run limits and tolerances", "-")
    cases: Mapping[str, Mapping[str, float]] = _p(
        "named cases: dotted-path overrides, e.g. {'A': {'control.Kv': 0.4}}", "-")
    source: str = _p("file the parameters were read from", "-")
    ground: Ground = field(default_factory=Ground, metadata=dict(doc="the ground plane",
                                                                 unit="-"))
    contact: Contact = field(default_factory=Contact, metadata=dict(doc="foot contacts",
                                                                    unit="-"))

    @property
    def kB(self) -> float:
        """Ankle stiffness after the k_B/k_C reading [N m/rad]."""
        return self.springs.kC if self.readings.swap_spring_stiffness else self.springs.kB

    @property
    def kC(self) -> float:
        """Knee stiffness after the k_B/k_C reading [N m/rad]."""
        return self.springs.kB if self.readings.swap_spring_stiffness else self.springs.kC

    def case(self, name: str) -> "Params":
        """The parameter set of a named case (A, B, C, ...)."""
        if name not in self.cases:
            raise ParameterError(
                f"case: unknown case {name!r}; allowed: {', '.join(sorted(self.cases))}")
        p = self
        for path, value in self.cases[name].items():
            p = replace_path(p, path, value)
        return p

    def _check_table(self, table: str) -> None:
        """After :func:`~hopleg_pin.config.replace_path` changed a value in ``table``: the
        body's fractions must still add up."""
        if table == "body":
            _check_body(self.body)


# ---------------------------------------------------------------------------------------------
# loading and validation

def default_config_path() -> Path:
    """The paper's parameter set (Tables 1-3) shipped with the package."""
    return Path(str(resources.files("hopleg_pin") / "data" / "zelei2019.toml"))


_NESTED = {Body: {"foot": Segment, "shank": Segment, "thigh": Segment, "wheel": Wheel}}


def _check_body(body: Body) -> None:
    total = sum(s.mass_fraction for s in body.segments) + body.wheel.mass_fraction
    if abs(total - 1.0) > 1e-6:
        raise ParameterError(
            f"body.*.mass_fraction: foot + shank + thigh + wheel = {total:.6f}; "
            f"allowed: they must add up to 1 (within 1e-6)")
    leg = sum(s.length_fraction for s in body.segments)
    if leg >= 1.0:
        raise ParameterError(f"body.*.length_fraction: foot + shank + thigh = {leg:.4f}; "
                             f"allowed: < 1 (the leg is shorter than the body)")


#: keys added after parameter files and stored studies were written, with the value that
#: reproduces the behaviour before them (a file without the key means that value)
_ADDED_LATER = {("readings", "law_kinetic_energy"): "T",
                ("readings", "stance_dampers"): False,
                ("readings", "law_energy_hold"): "none"}


def params_from_dict(data: Mapping[str, Any], source: str = "<dict>") -> Params:
    """Build and validate a :class:`Params` from the parsed TOML tables."""
    sections = {"body": Body, "springs": Springs, "control": Control, "readings": Readings,
                "limits": Limits}
    optional = {"ground": Ground, "contact": Contact}   # default: the paper's model
    # [torso]: the upper body of the running biped (hopleg_pin.biped), which the leg stands
    # in for by its wheel; the biped reads and checks it
    unknown = set(data) - set(sections) - set(optional) - {"cases", "torso"}
    if unknown:
        k = sorted(unknown)[0]
        raise ParameterError(f"{k}: unknown table; allowed tables: "
                             f"{', '.join(sorted(sections))}, cases, torso")
    built = {}
    for name, cls in sections.items():
        if name not in data:
            raise ParameterError(f"{name}: missing table [{name}] in {source}")
        table = dict(data[name])
        for (section, key), value in _ADDED_LATER.items():
            if section == name:
                table.setdefault(key, value)
        built[name] = _build(cls, table, name, _NESTED)
    for name, cls in optional.items():
        if name in data:
            built[name] = _build_optional(cls, data[name], name)
    _check_body(built["body"])
    p = Params(**built, cases=MappingProxyType({}), source=source)
    cases = _parse_cases(data.get("cases", {}), p)
    return dataclasses.replace(p, cases=cases)


def load_params(config: str | Path | None = None) -> Params:
    """Load a parameter file (default: the paper's Tables 1-3)."""
    path = Path(config) if config is not None else default_config_path()
    try:
        raw = path.read_bytes()
    except OSError as e:
        raise ParameterError(f"config: cannot read {str(path)!r}: {e.strerror}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ParameterError(
            f"config: {str(path)!r} is not a UTF-8 text file (byte 0x{raw[e.start]:02x} at "
            f"offset {e.start}); allowed: a TOML parameter file such as "
            f"{default_config_path().name}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ParameterError(f"config: {str(path)!r} is not valid TOML: {e}") from None
    return params_from_dict(data, source=str(path))


def params_to_dict(p: Params) -> dict[str, Any]:
    """The parameter set as TOML-style tables (angles in degrees), e.g. to echo into JSON."""

    def conv(obj: Any) -> Any:
        out = {}
        for f in dataclasses.fields(obj):
            v = getattr(obj, f.name)
            if dataclasses.is_dataclass(v):
                out[f.name] = conv(v)
            elif f.metadata.get("deg"):
                out[f"{f.name}_deg"] = math.degrees(v)
            else:
                out[f.name] = v
        return out

    d = {k: conv(getattr(p, k)) for k in ("body", "springs", "control", "readings", "limits",
                                          "ground", "contact")}
    d["cases"] = {k: dict(v) for k, v in p.cases.items()}
    d["source"] = p.source
    return d
