"""The running biped's body: two of the paper's foot-shank-thigh legs and a torso on a planar
floating base, from an anthropometric table, and its URDF (the generator of ``model.urdf``).

The table is one of the leg's parameter files (``deleva1996_male.toml``, ...): its ``[body]``
gives the legs (its fractions are of both legs together, so each leg gets half the mass and
inertia) and ``[springs]`` the ankle and knee springs of each leg; its ``[torso]`` the upper
body (head, arms and trunk lumped into one rigid body above the hip), in one of two forms:

    [torso]                        # kind = "segments": de Leva's segments, lumped here
    kind = "segments"
    shoulder_fraction = 0.2961     # mid shoulder joint centre above the hip / height
    [torso.head]                   # each: length, mass and radius of gyration fractions and
    [torso.trunk]                  # the CoM's distance from the segment's upper end / length
    [torso.upper_arm]              # (one arm: the two arms hang straight down at the sides)
    [torso.forearm]
    [torso.hand]

    [torso]                        # kind = "lumped": the paper's wheel as a torso
    kind = "lumped"
    mass_fraction = 0.6028         # of the body mass
    inertia = 1.978                # kg m^2 about the torso's CoM
    com_height = 0.3286            # m above the hip

Lumping (kind = "segments"): the head sits on the trunk (de Leva's head from the vertex to
the cervicale, the trunk from the cervicale to the mid hip joint centre: one chain), the arms
hang from the shoulders; the torso's mass is the sum, its CoM height above the hip the
mass-weighted mean of the segments' CoM heights, its inertia about that CoM the segments'
own (m (r l)^2) plus their parallel-axis terms.

Coordinates (Pinocchio joint order): ``base_x``, ``base_z`` (the hip's position, m),
``pitch`` (the torso's angle, rad, positive leaning back), then per leg ``hip_S``, ``knee_S``,
``ankle_S`` for S = l, r. Every revolute axis is -y: a positive angle turns a link from +x
toward +z. At zero the torso is upright, the thigh and shank hang straight down and the foot
points forward (+x) from the ankle; the paper's relative angles are th12 = pi/2 - ankle and
th23 = pi - knee (a flexed knee has knee < 0, its toe ahead of the ankle). Frames: ``toe_S``
(the tiptoe, the contact), ``ankle_point_S``, ``knee_point_S``, ``hip`` and ``torso_com``.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

from ..config import ParameterError, _build, _p
from ..leg.params import Body, Springs, load_params
from ..robot.description import RobotError

__all__ = ["TorsoSegment", "Torso", "BipedBody", "load_body", "urdf", "SIDES", "JOINTS",
           "table_path"]

SIDES = ("l", "r")
JOINTS = ("hip", "knee", "ankle")


@dataclass(frozen=True)
class TorsoSegment:
    """One segment of de Leva's upper body (fractions of the reference subject)."""

    length_fraction: float = _p("segment length / body height", "1", 0.0, 1.0, lo_open=True)
    mass_fraction: float = _p("segment mass / body mass", "1", 0.0, 1.0, lo_open=True)
    com_fraction: float = _p("CoM distance from the segment's upper end / length", "1",
                             0.0, 1.0)
    radius_of_gyration: float = _p("sagittal radius of gyration about its CoM / length", "1",
                                   0.0, 1.0, lo_open=True)


@dataclass(frozen=True)
class SegmentTable:
    shoulder_fraction: float = _p("mid shoulder joint centre above the hip / body height",
                                  "1", 0.0, 1.0, lo_open=True)
    head: TorsoSegment = _p("head, vertex to cervicale", "-")
    trunk: TorsoSegment = _p("trunk, cervicale to mid hip joint centre", "-")
    upper_arm: TorsoSegment = _p("upper arm, shoulder to elbow joint centre (one arm)", "-")
    forearm: TorsoSegment = _p("forearm, elbow to wrist joint centre (one arm)", "-")
    hand: TorsoSegment = _p("hand, wrist joint centre to 3rd metacarpale (one hand)", "-")


@dataclass(frozen=True)
class LumpedTable:
    mass_fraction: float = _p("torso mass / body mass", "1", 0.0, 1.0, lo_open=True)
    inertia: float = _p("moment of inertia about the torso's CoM", "kg m^2", 0.0, None,
                        lo_open=True)
    com_height: float = _p("torso CoM above the hip", "m", None, None)


_NESTED = {SegmentTable: {k: TorsoSegment for k in ("head", "trunk", "upper_arm", "forearm",
                                                    "hand")}}


@dataclass(frozen=True)
class Torso:
    """The lumped upper body: mass [kg], CoM height above the hip [m], inertia about its CoM
    [kg m^2]."""

    mass: float
    com_height: float
    inertia: float


def lump_segments(t: SegmentTable, mass: float, height: float) -> Torso:
    """The torso of de Leva's segments (see the module doc)."""
    L = {k: getattr(t, k).length_fraction * height for k in ("head", "trunk", "upper_arm",
                                                             "forearm", "hand")}
    shoulder = t.shoulder_fraction * height
    parts = [  # (segment, count, height of its upper end above the hip)
        (t.head, 1, L["trunk"] + L["head"]),
        (t.trunk, 1, L["trunk"]),
        (t.upper_arm, 2, shoulder),
        (t.forearm, 2, shoulder - L["upper_arm"]),
        (t.hand, 2, shoulder - L["upper_arm"] - L["forearm"]),
    ]
    ms, zs, Js = [], [], []
    for seg, n, top in parts:
        length = seg.length_fraction * height
        m = n * seg.mass_fraction * mass
        ms.append(m)
        zs.append(top - seg.com_fraction * length)
        Js.append(m * (seg.radius_of_gyration * length) ** 2)
    M = sum(ms)
    h = sum(m * z for m, z in zip(ms, zs)) / M
    J = sum(Js) + sum(m * (z - h) ** 2 for m, z in zip(ms, zs))
    return Torso(M, h, J)


@dataclass(frozen=True)
class BipedBody:
    """Each leg's segments (1 foot, 2 shank, 3 thigh: length, mass, inertia about the CoM,
    CoM distance from the segment's end nearer the ground), the springs, the torso."""

    name: str
    mass: float                        # kg, the whole body
    gravity: float                     # m/s^2
    lengths: tuple[float, float, float]
    masses: tuple[float, float, float]
    inertias: tuple[float, float, float]
    com_from_lower: tuple[float, float, float]
    springs: Springs
    torso: Torso


def table_path(options, source: str) -> Path:
    """The anthropometric table named by the description's ``controller.table``."""
    spec = getattr(options, "table", None) if options is not None else None
    if not isinstance(spec, str) or not spec:
        raise RobotError(f"{source}: controller.table: missing; allowed: an anthropometric "
                         f"table (one of the leg's parameter files with a [torso] table), "
                         f"e.g. table = \"deleva1996_male.toml\"")
    path = Path(spec)
    return path if path.is_absolute() else Path(source).parent / path


def _torso(raw, mass: float, height: float, where: str) -> Torso:
    if raw is None:
        raise ParameterError(f"{where}: torso: missing; allowed: a [torso] table with kind = "
                             f"\"segments\" (de Leva's head, trunk and arm segments) or kind = "
                             f"\"lumped\" (mass_fraction, inertia, com_height)")
    raw = dict(raw)
    kind = raw.pop("kind", None)
    if kind == "segments":
        return lump_segments(_build(SegmentTable, raw, f"{where}: torso", _NESTED), mass,
                             height)
    if kind == "lumped":
        t = _build(LumpedTable, raw, f"{where}: torso")
        return Torso(t.mass_fraction * mass, t.com_height, t.inertia)
    raise ParameterError(f"{where}: torso.kind: got {kind!r}; allowed: 'segments' or "
                         f"'lumped'")


def body_of_table(path: Path) -> BipedBody:
    """The biped of the anthropometric table at ``path``."""
    p = load_params(path)
    b: Body = p.body
    raw = tomllib.loads(Path(path).read_text(encoding="utf-8")).get("torso")
    torso = _torso(raw, b.mass, b.height, Path(path).name)
    legs = 1.0 - b.wheel.mass_fraction
    if abs(torso.mass / b.mass + legs - 1.0) > 1e-3:
        raise ParameterError(f"{Path(path).name}: torso: its mass is "
                             f"{torso.mass / b.mass:.4f} of the body and the legs "
                             f"{legs:.4f}; allowed: the two add up to 1 (within 1e-3), the "
                             f"torso being the body without its legs")
    return BipedBody(
        name=b.name, mass=b.mass, gravity=b.gravity,
        lengths=tuple(b.segment_length(i) for i in (1, 2, 3)),
        masses=tuple(0.5 * b.segment_mass(i) for i in (1, 2, 3)),
        inertias=tuple(0.5 * b.segment_inertia(i) for i in (1, 2, 3)),
        com_from_lower=tuple(s.com_fraction * b.segment_length(i + 1)
                             for i, s in enumerate(b.segments)),
        springs=p.springs, torso=torso)


def load_body(params) -> BipedBody:
    """The biped of a description's parameters (its ``controller.table``)."""
    path = table_path(params.controller, params.source)
    try:
        return body_of_table(path)
    except (ParameterError, OSError) as e:
        raise RobotError(f"{params.source}: controller.table: {e}") from None


# ------------------------------------------------------------------------------ URDF
_COLORS = {"torso": "0.75 0.75 0.8 1", "l": "0.35 0.55 0.85 1", "r": "0.85 0.45 0.35 1"}


def _v(xyz) -> str:
    return " ".join(f"{float(c):.12g}" for c in xyz)


def _inertial(mass: float, xyz: tuple[float, float, float], iyy: float) -> str:
    # ixx, izz do not act in the plane; giving them iyy keeps the inertia physically valid
    return (f'    <inertial>\n      <origin xyz="{_v(xyz)}"/>\n'
            f'      <mass value="{mass:.12g}"/>\n'
            f'      <inertia ixx="{iyy:.12g}" ixy="0" ixz="0" iyy="{iyy:.12g}" iyz="0" '
            f'izz="{iyy:.12g}"/>\n    </inertial>\n')


def _box(center, size, color) -> str:
    return (f'    <visual>\n      <origin xyz="{_v(center)}"/>\n      <geometry><box '
            f'size="{_v(size)}"/></geometry>\n      <material name="c{color.replace(" ", "_")}">'
            f'<color rgba="{color}"/></material>\n    </visual>\n')


def _joint(name, kind, parent, child, xyz=(0.0, 0.0, 0.0), axis="0 -1 0") -> str:
    lim = 100.0 if kind == "prismatic" else 1.0e4
    return (f'  <joint name="{name}" type="{kind}">\n    <parent link="{parent}"/>\n'
            f'    <child link="{child}"/>\n    <origin xyz="{_v(xyz)}"/>\n'
            f'    <axis xyz="{axis}"/>\n'
            f'    <limit lower="{-lim:g}" upper="{lim:g}" effort="1e6" velocity="1e6"/>\n'
            f'  </joint>\n')


def _point(name, parent, xyz) -> str:
    return (f'  <link name="{name}"/>\n  <joint name="{name}_fixed" type="fixed">\n'
            f'    <parent link="{parent}"/>\n    <child link="{name}"/>\n'
            f'    <origin xyz="{_v(xyz)}"/>\n  </joint>\n')


def urdf_of_body(b: BipedBody) -> str:
    """The URDF text of the biped ``b`` (SI units; see the module doc for the frames)."""
    l1, l2, l3 = b.lengths
    m1, m2, m3 = b.masses
    J1, J2, J3 = b.inertias
    c1, c2, c3 = b.com_from_lower
    t = b.torso
    w = 0.05
    out = ['<?xml version="1.0"?>\n',
           f'<!-- hopleg running biped, generated from: {b.name} -->\n',
           '<robot name="hopleg_biped">\n',
           '  <link name="ground"/>\n  <link name="slider_x"/>\n  <link name="slider_z"/>\n',
           _joint("base_x", "prismatic", "ground", "slider_x", axis="1 0 0"),
           _joint("base_z", "prismatic", "slider_x", "slider_z", axis="0 0 1"),
           _joint("pitch", "revolute", "slider_z", "torso"),
           '  <link name="torso">\n', _inertial(t.mass, (0.0, 0.0, t.com_height), t.inertia),
           _box((0.0, 0.0, t.com_height), (0.18, 0.3, 2.0 * t.com_height + 0.1),
                _COLORS["torso"]),
           '  </link>\n',
           _point("hip", "torso", (0.0, 0.0, 0.0)),
           _point("torso_com", "torso", (0.0, 0.0, t.com_height))]
    for s in SIDES:
        y = 0.1 if s == "l" else -0.1
        col = _COLORS[s]
        out += [_joint(f"hip_{s}", "revolute", "torso", f"thigh_{s}", (0.0, y, 0.0)),
                f'  <link name="thigh_{s}">\n', _inertial(m3, (0.0, 0.0, -(l3 - c3)), J3),
                _box((0.0, 0.0, -0.5 * l3), (w, w, l3), col), '  </link>\n',
                _joint(f"knee_{s}", "revolute", f"thigh_{s}", f"shank_{s}", (0.0, 0.0, -l3)),
                f'  <link name="shank_{s}">\n', _inertial(m2, (0.0, 0.0, -(l2 - c2)), J2),
                _box((0.0, 0.0, -0.5 * l2), (w, w, l2), col), '  </link>\n',
                _joint(f"ankle_{s}", "revolute", f"shank_{s}", f"foot_{s}", (0.0, 0.0, -l2)),
                f'  <link name="foot_{s}">\n', _inertial(m1, (l1 - c1, 0.0, 0.0), J1),
                _box((0.5 * l1, 0.0, 0.0), (l1, w, 0.6 * w), col), '  </link>\n',
                _point(f"toe_{s}", f"foot_{s}", (l1, 0.0, 0.0)),
                _point(f"ankle_point_{s}", f"foot_{s}", (0.0, 0.0, 0.0)),
                _point(f"knee_point_{s}", f"shank_{s}", (0.0, 0.0, 0.0))]
    out.append('</robot>\n')
    return "".join(out)


def urdf(params) -> str:
    """The biped's URDF of a description's parameters (the generator of ``model.urdf``)."""
    return urdf_of_body(load_body(params))


def rest_angles(springs: Springs) -> tuple[float, float]:
    """(ankle, knee) joint angles at the springs' rest: pi/2 - alpha12, pi - alpha23 [rad]."""
    return 0.5 * math.pi - springs.alpha12, math.pi - springs.alpha23


__all__ += ["rest_angles", "urdf_of_body", "body_of_table", "lump_segments"]
