"""A robot as a description: a URDF, its base joints, its contacts, the ground, the
controller, the Poincare section and the symmetry of the return map, read from the
``[model]`` table of a TOML file.

The shape is that of a walker with one stance contact at a time (the compass gait, the
rimless wheel): the stance contact is pinned, a strike contact hits the ground (only when it
is ahead of the stance contact by ``ahead_by``), the impact is plastic with the old stance
contact released, and a relabelling (joint by joint: ``new = sign * old + offset``) makes the
new stance contact the stance contact of the description again, so that one step is the
return map.

    [model]
    name = "compass gait"
    urdf = "compass_gait.urdf"          # relative to the TOML file
    translation = ["hip_x", "hip_z"]    # prismatic base joints along world x and z
    controller = "none"                 # or "package.module:Class"
    stance = "foot_1"                   # frame of the pinned contact
    strike = "foot_2"                   # frame of the contact that strikes the ground
    ahead_by = 0.001                    # m: a strike counts only this far ahead
    section = "heel_strike"             # the event that ends a period
    section_coordinate = "leg_2"        # fixed on the section by the strike's height

    [model.relabel]                     # joint = { from = joint, sign = +-1, offset[_deg] }
    leg_1 = { from = "leg_2" }
    leg_2 = { from = "leg_1" }

    [model.mass]                        # optional, kg: replaces the URDF's link masses
    hip = 10.0                          # the link named hip
    leg = { links = ["leg_1", "leg_2"], kg = 5.0 }   # a group: one value for both legs

A mass replaces the link's URDF mass with its centre of mass kept and its inertia scaled by
the same ratio (the radius of gyration kept), so ``--set model.mass.hip=20`` changes the
compass gait's mass ratio m_H / m.

All lengths in m, angles in rad inside the code (``offset_deg`` in the file).
"""

from __future__ import annotations

import dataclasses
import importlib
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any, ClassVar, Mapping

from ..errors import InputError
from ..config import Ground, ParameterError, _build_optional, _parse_cases, replace_path

__all__ = ["RobotDescription", "Relabel", "RobotLimits", "RobotParams", "load_robot",
           "has_model", "RobotError"]


class RobotError(InputError):
    """A robot description that cannot be used; the message names file, key and value."""


@dataclass(frozen=True)
class Relabel:
    """New coordinate ``target`` = ``sign`` * old coordinate ``source`` + ``offset`` (rad for
    a revolute joint, m for a prismatic one); the velocities take the sign only."""

    target: str
    source: str
    sign: float = 1.0
    offset: float = 0.0


def _m(doc: str, unit: str = "-", lo=None, hi=None, *, default=dataclasses.MISSING,
       lo_open=False):
    kw = {} if default is dataclasses.MISSING else dict(default=default)
    return field(metadata=dict(doc=doc, unit=unit, lo=lo, hi=hi, lo_open=lo_open, deg=False,
                               choices=None), **kw)


@dataclass(frozen=True)
class RobotDescription:
    """What the generic machinery needs to know of a walker (see the module doc)."""

    name: str = _m("name of the robot")
    urdf: str = _m("URDF file (absolute, or relative to the TOML file)")
    translation: tuple[str, ...] = _m("prismatic base joints along world x and z, in this "
                                      "order: the translation symmetry of the return map")
    stance: str = _m("frame of the stance contact (pinned to the ground)")
    strike: str = _m("frame of the contact whose strike ends a step")
    relabel: tuple[Relabel, ...] = _m("the coordinate map after a strike (stance <- strike)")
    section_coordinate: str = _m("the joint that the strike contact's height fixes on the "
                                 "section (solved from h = 0; one the height depends on); a "
                                 "runner has none (its strike contact is put at the origin)",
                                 default="")
    shape: str = _m("'walker' (one pinned stance contact, steps end at a strike) or 'runner' "
                    "(flight and stance: contacts touch down and lift off)", default="walker")
    controller: str = _m("'none' or 'module:Class' with torques(q, v) (a runner's: "
                         "torques(q, v, mode))", default="none")
    ahead_by: float = _m("a strike counts when the strike contact is at least this far ahead "
                         "of the stance contact along the ground", "m", 0.0, None,
                         default=1e-3)
    section: str = _m("the event that ends a period (the strike's name)", default="strike")
    indicators: str = _m("'steps' (the walker's per-step records) or 'module:function'",
                         default="steps")
    start: tuple[tuple[str, float, float], ...] = _m(
        "a post-strike start state for the first simulation: (joint, q [rad or m], v [rad/s "
        "or m/s]); the translations follow from the stance contact at the origin, their "
        "velocities from its being pinned", default=())
    start_steps: int = _m("steps simulated from the start before Newton", "1", 1, None,
                          default=30)
    mass: Any = _m("link masses that replace the URDF's (kg): a table of name = kg, each name "
                   "one link or a group of links (``model.mass.NAME`` for --set)",
                   default=None)
    mass_links: tuple[tuple[str, tuple[str, ...]], ...] = _m(
        "the links each name of ``mass`` sets", default=())
    orbits: str = _m("a JSON file of converged orbits (relative to the TOML file), the start "
                     "of a search for a named case ('' for none; scripts/build_robot_cache.py "
                     "writes it)", default="")
    contact_labels: tuple[tuple[str, str], ...] = _m(
        "a name for each contact frame (e.g. toe_l = \"left\"): the physical stance contact "
        "of each simulated step is reported under it as stance_leg", default=())
    heel: bool = _m("a runner's heel is a second contact of its foot (the leg's contact.heel): "
                    "in stance on a contact of ``heels`` its heel may touch down (foot flat: "
                    "the contact pinned, the heel held on the ground) and lift off again",
                    default=False)
    heels: tuple[tuple[str, str], ...] = _m(
        "the heel frame of each stance contact (e.g. toe_l = \"ankle_point_l\")", default=())
    feasible: tuple[tuple[str, float], ...] = _m(
        "what makes a gait physically feasible: a table of indicator = lower bound (in the "
        "indicator's unit, e.g. min_swing_toe_height = 0.0 m); a gait is feasible where every "
        "named indicator of its steps is at least its bound (hopleg_pin.robot.feasibility)",
        default=())
    meshes: Any = _m("links drawn with example-robot-data's human meshes by hopleg view: a "
                     "table of link = part or { part, to, from, rgba } (hopleg_pin.viz.human; "
                     "checked when drawn)", default=None)


@dataclass(frozen=True)
class RobotLimits:
    """Bounds that turn a run that goes wrong into a status."""

    max_step_time: float = _m("no strike within this time ends the run", "s", 0.0, None,
                              lo_open=True, default=5.0)
    fall_height: float = _m("the robot has fallen when its CoM is this low above the ground",
                            "m", None, None, default=0.0)
    rtol: float = _m("relative tolerance of the integrator", "1", 0.0, 1e-2, lo_open=True,
                     default=1e-11)
    atol: float = _m("absolute tolerance of the integrator", "state units", 0.0, 1e-2,
                     lo_open=True, default=1e-11)


@dataclass(frozen=True)
class RobotParams:
    """A robot's complete parameter set: its description, the ground and the limits; the
    named cases are dotted-path overrides as for the leg."""

    model: RobotDescription = _m("the robot")
    ground: Ground = _m("the ground plane")
    limits: RobotLimits = _m("run limits and tolerances")
    controller: Any = _m("the controller's options ([controller] table: name = number or "
                         "string, in the units its class documents), given to the class as "
                         "Class(model, options); None: Class(model)", default=None)
    cases: Mapping[str, Mapping[str, Any]] = field(
        default_factory=lambda: MappingProxyType({}), metadata=dict(doc="named cases", unit="-"))
    source: str = _m("file the description was read from", default="<dict>")
    case_name: str = _m("the named case these parameters are ('' for none)", default="")

    #: ``control.NAME`` (the leg's spelling of a gain, e.g. ``--param control.Kv``) is the
    #: controller option ``controller.NAME``
    PATH_ALIASES: ClassVar[Mapping[str, str]] = MappingProxyType({"control": "controller"})

    def case(self, name: str) -> "RobotParams":
        if name not in self.cases:
            allowed = ", ".join(sorted(self.cases)) or "none (this file names no cases)"
            raise ParameterError(f"case: unknown case {name!r} in {self.source}; allowed: "
                                 f"{allowed}")
        p = self
        for path, value in self.cases[name].items():
            p = replace_path(p, path, value)
        return dataclasses.replace(p, case_name=name)

    def link_masses(self) -> dict[str, float]:
        """The masses that replace the URDF's, link by link [kg]."""
        m = self.model
        return {link: float(getattr(m.mass, name)) for name, group in m.mass_links
                for link in group}

    @property
    def urdf_path(self) -> Path:
        path = Path(self.model.urdf)
        return path if path.is_absolute() else Path(self.source).parent / path


def has_model(path: str | Path | None) -> bool:
    """True when the TOML file at ``path`` describes a robot (has a ``[model]`` table)."""
    if path is None:
        return False
    try:
        return "model" in tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return False   # the leg's loader reports what is wrong with the file


def _need(table: Mapping, key: str, where: str, src: str):
    """The string ``table[key]`` (a name), or an error naming the file and key."""
    if key not in table:
        raise RobotError(f"{src}: {where}.{key}: missing; allowed: a name (a string)")
    v = table[key]
    if not isinstance(v, str) or not v:
        raise RobotError(f"{src}: {where}.{key}: got {v!r}; allowed: a name (a string)")
    return v


def _number(v: Any, key: str, src: str) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise RobotError(f"{src}: {key}: got {v!r}; allowed: a finite number")
    return float(v)


def _relabel(table: Any, src: str, optional: bool = False) -> tuple[Relabel, ...]:
    if optional and table is None:
        return ()
    if not isinstance(table, Mapping) or not table:
        raise RobotError(f"{src}: model.relabel: got {table!r}; allowed: a table of "
                         f"joint = {{ from = joint, sign = 1.0, offset_deg = 0.0 }}")
    out = []
    for target, spec in table.items():
        where = f"{src}: model.relabel.{target}"
        if not isinstance(spec, Mapping):
            raise RobotError(f"{where}: got {spec!r}; allowed: {{ from = joint, sign = 1.0 }}")
        extra = set(spec) - {"from", "sign", "offset", "offset_deg"}
        if extra:
            raise RobotError(f"{where}: unknown key {sorted(extra)[0]!r}; allowed: from, sign, "
                             f"offset (m, or rad for a revolute joint), offset_deg")
        source = _need(spec, "from", f"model.relabel.{target}", src)
        sign = spec.get("sign", 1.0)
        if isinstance(sign, bool) or sign not in (-1, 1):
            raise RobotError(f"{where}.sign: got {sign!r}; allowed: 1 or -1")
        if "offset_deg" in spec and "offset" in spec:
            raise RobotError(f"{where}: both offset and offset_deg; allowed: one of them")
        key = f"model.relabel.{target}"
        offset = (math.radians(_number(spec["offset_deg"], f"{key}.offset_deg", src))
                  if "offset_deg" in spec
                  else _number(spec.get("offset", 0.0), f"{key}.offset", src))
        out.append(Relabel(target, source, float(sign), offset))
    sources = [r.source for r in out]
    if len(set(sources)) != len(sources):
        raise RobotError(f"{src}: model.relabel: a joint is the source of two targets "
                         f"({', '.join(sources)}); allowed: a permutation of joints")
    return tuple(out)


def _start(table: Any, src: str) -> tuple[tuple[str, float, float], ...]:
    if not isinstance(table, Mapping):
        raise RobotError(f"{src}: model.start: got {table!r}; allowed: a table of "
                         f"joint = {{ q_deg = ..., v = ... }} (or q in m for a prismatic joint)")
    out = []
    for joint, spec in table.items():
        where = f"{src}: model.start.{joint}"
        if not isinstance(spec, Mapping) or set(spec) - {"q", "q_deg", "v"} or \
                {"q", "q_deg"} <= set(spec):
            raise RobotError(f"{where}: got {spec!r}; allowed: {{ q_deg = angle, v = rate }} "
                             f"or {{ q = length, v = speed }}")
        vals = []
        for key in ("q_deg", "q", "v"):
            v = spec.get(key, 0.0)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise RobotError(f"{where}.{key}: got {v!r}; allowed: a finite number")
            vals.append(float(v))
        q = math.radians(vals[0]) if "q_deg" in spec else vals[1]
        out.append((joint, q, vals[2]))
    return tuple(out)


def _mass(table: Any, src: str):
    """(a frozen table of name -> kg that --set reaches, the links of each name)."""
    if table is None:
        return None, ()
    if not isinstance(table, Mapping) or not table:
        raise RobotError(f"{src}: model.mass: got {table!r}; allowed: a table of link = kg "
                         f"or name = {{ links = [link, ...], kg = mass }}")
    fields, values, links = [], {}, []
    for name, spec in table.items():
        key = f"model.mass.{name}"
        if isinstance(spec, Mapping):
            extra = set(spec) - {"links", "kg"}
            group = spec.get("links")
            if extra or "kg" not in spec or not (isinstance(group, list) and group and all(
                    isinstance(g, str) and g for g in group)):
                raise RobotError(f"{src}: {key}: got {spec!r}; allowed: {{ links = [link, "
                                 f"...], kg = mass }}")
            kg, group = spec["kg"], tuple(group)
        else:
            kg, group = spec, (name,)
        kg = _number(kg, key, src)
        if kg < 0:
            raise RobotError(f"{src}: {key}: got {kg!r}; allowed: a mass >= 0 kg")
        if not name.isidentifier():
            raise RobotError(f"{src}: {key}: the name {name!r} is no identifier; allowed: "
                             f"letters, digits and _ (it is a --set path)")
        fields.append((name, float, _m(f"mass of {', '.join(group)}", "kg", 0.0, None)))
        values[name] = kg
        links.append((name, group))
    seen = [g for _, group in links for g in group]
    if len(set(seen)) != len(seen):
        raise RobotError(f"{src}: model.mass: a link is named twice ({', '.join(seen)}); "
                         f"allowed: each link in one entry")
    cls = dataclasses.make_dataclass("Mass", fields, frozen=True)
    return cls(**values), tuple(links)


def _options(table: Any, src: str):
    """The [controller] table as a frozen record that --set reaches (controller.NAME)."""
    if table is None:
        return None
    if not isinstance(table, Mapping):
        raise RobotError(f"{src}: [controller]: got {table!r}; allowed: a table of name = "
                         f"number or string")
    fields = []
    for name, v in table.items():
        if not name.isidentifier():
            raise RobotError(f"{src}: controller.{name}: the name is no identifier; allowed: "
                             f"letters, digits and _ (it is a --set path)")
        if isinstance(v, bool) or not isinstance(v, (int, float, str)) or \
                (isinstance(v, float) and not math.isfinite(v)):
            raise RobotError(f"{src}: controller.{name}: got {v!r}; allowed: a finite number "
                             f"or a string")
        kind = str if isinstance(v, str) else float
        fields.append((name, kind, _m(f"controller option {name}", "see the class")))
    cls = dataclasses.make_dataclass("ControllerOptions", fields, frozen=True)
    return cls(**{k: (v if isinstance(v, str) else float(v)) for k, v in table.items()})


def _labels(table: Any, src: str, key: str = "model.contact_labels",
            example: str = 'toe_l = "left"') -> tuple[tuple[str, str], ...]:
    if table is None:
        return ()
    if not isinstance(table, Mapping) or not all(isinstance(v, str) and v
                                                 for v in table.values()):
        raise RobotError(f"{src}: {key}: got {table!r}; allowed: a table of frame = "
                         f"\"name\" (e.g. {example})")
    return tuple(table.items())


def _bounds(table: Any, src: str) -> tuple[tuple[str, float], ...]:
    if table is None:
        return ()
    if not isinstance(table, Mapping):
        raise RobotError(f"{src}: model.feasible: got {table!r}; allowed: a table of "
                         f"indicator = finite lower bound (e.g. min_swing_toe_height = 0.0)")
    for k, v in table.items():
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise RobotError(f"{src}: model.feasible.{k}: got {v!r}; allowed: a finite "
                             f"number, the indicator's lower bound in its unit")
    return tuple((k, float(v)) for k, v in table.items())


def _flag(value: Any, key: str, src: str) -> bool:
    if not isinstance(value, bool):
        raise RobotError(f"{src}: {key}: got {value!r}; allowed: true or false")
    return value


def _meshes(table: Any, src: str) -> dict | None:
    if table is None:
        return None
    if not isinstance(table, Mapping):
        raise RobotError(f"{src}: model.meshes: got {table!r}; allowed: a table of link = "
                         f"part (e.g. thigh_l = \"thigh\")")
    return dict(table)


def _count(v: Any, key: str, src: str) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or v < 1:
        raise RobotError(f"{src}: {key}: got {v!r}; allowed: a whole number >= 1")
    return v


def robot_from_dict(data: Mapping, source: str) -> RobotParams:
    m = data.get("model")
    if not isinstance(m, Mapping):
        raise RobotError(f"{source}: [model]: missing; allowed: a table describing the robot")
    allowed = {f.name for f in dataclasses.fields(RobotDescription)} - {"mass_links"}
    for key in m:
        if key not in allowed:
            raise RobotError(f"{source}: model.{key}: unknown key; allowed: "
                             f"{', '.join(sorted(allowed))}")
    trans = m.get("translation")
    if not (isinstance(trans, list) and len(trans) == 2 and all(isinstance(t, str)
                                                               for t in trans)):
        raise RobotError(f"{source}: model.translation: got {trans!r}; allowed: the names of "
                         f"the two prismatic base joints along world x and z")
    ahead = m.get("ahead_by", 1e-3)
    if isinstance(ahead, bool) or not isinstance(ahead, (int, float)) or \
            not math.isfinite(ahead) or ahead < 0:
        raise RobotError(f"{source}: model.ahead_by: got {ahead!r}; allowed: a finite length "
                         f">= 0 m")
    shape = m.get("shape", "walker")
    if shape not in ("walker", "runner"):
        raise RobotError(f"{source}: model.shape: got {shape!r}; allowed: 'walker' or "
                         f"'runner'")
    runner = shape == "runner"
    desc = RobotDescription(
        name=_need(m, "name", "model", source), urdf=_need(m, "urdf", "model", source),
        shape=shape,
        translation=tuple(trans), stance=_need(m, "stance", "model", source),
        strike=_need(m, "strike", "model", source),
        relabel=_relabel(m.get("relabel"), source, optional=runner),
        section_coordinate="" if runner and "section_coordinate" not in m else
        _need(m, "section_coordinate", "model", source),
        controller=m.get("controller", "none"), ahead_by=float(ahead),
        section=m.get("section", "strike"), indicators=m.get("indicators", "steps"),
        start=_start(m.get("start", {}), source),
        start_steps=_count(m.get("start_steps", 30), "model.start_steps", source),
        orbits=m.get("orbits", ""), contact_labels=_labels(m.get("contact_labels"), source),
        heel=_flag(m.get("heel", False), "model.heel", source),
        heels=_labels(m.get("heels"), source, "model.heels", 'toe_l = "ankle_point_l"'),
        feasible=_bounds(m.get("feasible"), source),
        meshes=_meshes(m.get("meshes"), source),
        **dict(zip(("mass", "mass_links"), _mass(m.get("mass"), source))))
    for key in ("controller", "section", "indicators", "orbits"):
        if not isinstance(getattr(desc, key), str):
            raise RobotError(f"{source}: model.{key}: got {getattr(desc, key)!r}; allowed: a "
                             f"string")
    if desc.strike == desc.stance and not runner:
        raise RobotError(f"{source}: model.strike: {desc.strike!r} is the stance contact too; "
                         f"allowed: another frame (the contact that strikes ahead)")
    if runner and desc.section_coordinate:
        raise RobotError(f"{source}: model.section_coordinate: a runner has none (its strike "
                         f"contact is put at the origin on the section); allowed: leave it out")
    if desc.section_coordinate in desc.translation:
        raise RobotError(f"{source}: model.section_coordinate: {desc.section_coordinate!r} is "
                         f"a translation joint (the gauge fixes it); allowed: a joint the "
                         f"strike contact's height depends on, e.g. the swing leg's angle")
    for key in data:
        if key not in ("model", "ground", "limits", "controller", "cases"):
            raise RobotError(f"{source}: [{key}]: unknown table; allowed: model, ground, "
                             f"limits, controller, cases")
    options = _options(data.get("controller"), source)
    try:
        ground = _build_optional(Ground, data.get("ground", {}), "ground")
        limits = _build_optional(RobotLimits, data.get("limits", {}), "limits")
        p = RobotParams(desc, ground, limits, options, MappingProxyType({}), source)
        return dataclasses.replace(p, cases=_parse_cases(data.get("cases", {}), p))
    except ParameterError as e:
        raise RobotError(f"{source}: {e}") from None


def load_robot(path: str | Path) -> RobotParams:
    """The robot of the TOML file at ``path`` (errors name the file, key and value)."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as e:
        raise RobotError(f"config: cannot read {str(path)!r} ({e.strerror})") from None
    except tomllib.TOMLDecodeError as e:
        raise RobotError(f"config: {str(path)!r} is not valid TOML: {e}") from None
    return robot_from_dict(data, str(path.resolve()))


def _import_near(mod: str, where: str):
    """``import mod``, also from the directory of the description file ``where`` (a
    controller module written next to its TOML file)."""
    import sys
    try:
        return importlib.import_module(mod)
    except ModuleNotFoundError as e:
        here = Path(where).parent
        if e.name != mod.split(".")[0] or not (here / (mod.split(".")[0] + ".py")).is_file():
            raise
    sys.path.insert(0, str(here))
    try:
        return importlib.import_module(mod)
    finally:
        sys.path.remove(str(here))


def load_controller(spec: str, where: str):
    """The controller class named ``module:Class`` (None for 'none')."""
    if spec == "none":
        return None
    mod, _, cls = spec.partition(":")
    if not mod or not cls:
        raise RobotError(f"{where}: model.controller: got {spec!r}; allowed: 'none' or "
                         f"'package.module:Class'")
    try:
        obj = getattr(_import_near(mod, where), cls)
    except (ImportError, AttributeError) as e:
        raise RobotError(f"{where}: model.controller: {spec!r} does not import ({e}); "
                         f"allowed: 'none' or an importable 'package.module:Class'") from None
    if not callable(getattr(obj, "torques", None)):
        raise RobotError(f"{where}: model.controller: {spec!r} has no method 'torques'; "
                         f"allowed: a class with torques(q, v)")
    return obj
