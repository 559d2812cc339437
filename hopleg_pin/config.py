"""Immutable, documented parameter sets loaded from TOML: the machinery every parameter set
shares, the leg's (:mod:`hopleg_pin.leg.params`) and a robot description's
(:mod:`hopleg_pin.robot.description`).

Every field carries its unit, bounds and a doc string in ``dataclasses.field(metadata=...)``
(:func:`_p`, :func:`_pd`); the loader (:func:`_build`) checks each value against them and
names the key, the value and what is allowed. Angles are degrees in the TOML files (key
suffix ``_deg``) and radians in the objects. A dotted path (``"control.Kv"``,
``"ground.slope_deg"``) is read by :func:`get_path` and written by :func:`replace_path`, both
in TOML units (angles as ``*_deg`` in degrees), on any such set of dataclasses; a set that
must hold as a whole (the leg's masses adding up to 1) says so in a method
``_check_table(table)``, which :func:`replace_path` calls after each replacement.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Mapping

from .errors import InputError

__all__ = ["ParameterError", "Ground", "get_path", "replace_path", "replace_paths",
           "parse_value"]


class ParameterError(InputError):
    """A parameter file or value that cannot be used; the message names key, value, allowed."""


def _p(doc: str, unit: str, lo: float | None = None, hi: float | None = None, *,
       lo_open: bool = False, deg: bool = False, choices: tuple[str, ...] | None = None):
    """Field metadata: documentation, unit, bounds (``lo_open`` excludes ``lo``)."""
    return field(metadata=dict(doc=doc, unit=unit, lo=lo, hi=hi, lo_open=lo_open,
                               deg=deg, choices=choices))


def _pd(default: Any, doc: str, unit: str, lo: float | None = None, hi: float | None = None,
        *, lo_open: bool = False, deg: bool = False, inf_ok: bool = False):
    """Field metadata as :func:`_p`, with a default (tables added later are optional in a
    TOML file, at the value that reproduces the earlier model); ``inf_ok`` admits +inf."""
    return field(default=default, metadata=dict(doc=doc, unit=unit, lo=lo, hi=hi,
                                                lo_open=lo_open, deg=deg, choices=None,
                                                inf_ok=inf_ok))


@dataclass(frozen=True)
class Ground:
    """The ground: a plane through the origin, inclined by ``slope`` (beyond the paper,
    docs/beyond.md)."""

    slope: float = _pd(0.0, "inclination of the ground plane, positive uphill toward +x "
                            "(TOML and --set: slope_deg); gravity stays along world -z",
                       "rad", math.radians(-30.0), math.radians(30.0), deg=True)


# ---------------------------------------------------------------------------------------------
# loading and validation

def _check_scalar(key: str, value: Any, f: dataclasses.Field) -> Any:
    md = f.metadata
    typ = f.type if isinstance(f.type, str) else f.type.__name__
    if typ == "str":
        if not isinstance(value, str):
            raise ParameterError(f"{key}: got {value!r} ({type(value).__name__}); "
                                 f"allowed: a string")
        if md.get("choices") and value not in md["choices"]:
            raise ParameterError(f"{key}: got {value!r}; allowed: one of "
                                 f"{', '.join(repr(c) for c in md['choices'])}")
        return value
    if typ == "bool":
        if not isinstance(value, bool):
            raise ParameterError(f"{key}: got {value!r}; allowed: true or false")
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(f"{key}: got {value!r} ({type(value).__name__}); "
                             f"allowed: a number in {md['unit']}")
    v = float(value)
    unit = "deg" if md.get("deg") else md["unit"]
    if typ == "int" and not v.is_integer():
        raise ParameterError(f"{key}: got {value!r}; allowed: a whole number")
    if not math.isfinite(v) and not (md.get("inf_ok") and v == math.inf):
        raise ParameterError(f"{key}: got {value!r}; allowed: a finite number in {unit}")
    if md.get("deg"):
        v = math.radians(v)
    lo, hi = md.get("lo"), md.get("hi")
    conv = math.degrees if md.get("deg") else (lambda x: x)
    if lo is not None and (v < lo or (md.get("lo_open") and v == lo)):
        rel = ">" if md.get("lo_open") else ">="
        raise ParameterError(f"{key}: got {value!r}; allowed: {rel} {conv(lo):g} {unit}")
    if hi is not None and v > hi:
        raise ParameterError(f"{key}: got {value!r}; allowed: <= {conv(hi):g} {unit}")
    return int(v) if typ == "int" else v


def _build(cls, table: Mapping[str, Any], prefix: str,
           nested: Mapping[type, Mapping[str, type]] | None = None):
    """The dataclass ``cls`` from the TOML ``table`` at ``prefix``, every key required;
    ``nested`` names the fields that are tables of their own (``{Body: {"foot": Segment}}``)."""
    if not isinstance(table, Mapping):
        raise ParameterError(f"{prefix}: got {table!r}; allowed: a table")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    toml_names = {(f"{n}_deg" if f.metadata.get("deg") else n): n for n, f in fields.items()}
    unknown = set(table) - set(toml_names)
    if unknown:
        k = sorted(unknown)[0]
        raise ParameterError(f"{prefix}.{k}: unknown key; allowed keys in [{prefix}]: "
                             f"{', '.join(sorted(toml_names))}")
    missing = set(toml_names) - set(table)
    if missing:
        k = sorted(missing)[0]
        raise ParameterError(f"{prefix}.{k}: missing; every key of [{prefix}] is required "
                             f"({fields[toml_names[k]].metadata['doc']}, "
                             f"{fields[toml_names[k]].metadata['unit']})")
    kwargs = {}
    for tkey, name in toml_names.items():
        f = fields[name]
        sub = (nested or {}).get(cls, {}).get(name)
        if sub is not None:
            kwargs[name] = _build(sub, table[tkey], f"{prefix}.{tkey}", nested)
        else:
            kwargs[name] = _check_scalar(f"{prefix}.{tkey}", table[tkey], f)
    return cls(**kwargs)


def _build_optional(cls, table: Mapping[str, Any], prefix: str):
    """A table whose keys have defaults: the missing ones take them."""
    if not isinstance(table, Mapping):
        raise ParameterError(f"{prefix}: got {table!r}; allowed: a table")
    full = {}
    for f in dataclasses.fields(cls):
        tkey = f"{f.name}_deg" if f.metadata.get("deg") else f.name
        dflt = math.degrees(f.default) if f.metadata.get("deg") else f.default
        full[tkey] = table.get(tkey, dflt)
    extra = set(table) - set(full)
    if extra:
        k = sorted(extra)[0]
        raise ParameterError(f"{prefix}.{k}: unknown key; allowed keys in [{prefix}]: "
                             f"{', '.join(sorted(full))}")
    return _build(cls, full, prefix)


def _parse_cases(raw: Any, base: Any) -> Mapping[str, Mapping[str, Any]]:
    if not isinstance(raw, Mapping):
        raise ParameterError(f"cases: got {raw!r}; allowed: a table of named cases")
    cases: dict[str, dict[str, float]] = {}
    for name, overrides in raw.items():
        if not isinstance(overrides, Mapping):
            raise ParameterError(f"cases.{name}: got {overrides!r}; allowed: a table of "
                                 f"dotted-path overrides of the tables "
                                 f"({', '.join(_tables(base))}), e.g. "
                                 f"[cases.{name}.{(_tables(base) or ['table'])[0]}]")
        flat = _flatten(overrides)
        for path, value in flat.items():
            replace_path(base, path, value, key=f"cases.{name}.{path}")  # validates
        cases[name] = MappingProxyType(flat)
    return MappingProxyType(cases)


def _flatten(d: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in d.items():
        p = f"{prefix}{k}"
        if isinstance(v, Mapping):
            out.update(_flatten(v, p + "."))
        else:
            out[p] = v
    return out


def _field(obj: Any, name: str, key: str) -> dataclasses.Field:
    for f in dataclasses.fields(obj):
        if f.name == name:
            return f
    names = [f"{f.name}_deg" if f.metadata.get("deg") else f.name
             for f in dataclasses.fields(obj) if f.name not in ("cases", "source")]
    raise ParameterError(f"{key}: unknown parameter {name!r}; allowed: {', '.join(names)}")


def _tables(p: Any) -> list[str]:
    """The names of the tables of the parameter set ``p`` that a path may start with."""
    return [f.name for f in dataclasses.fields(p) if f.name not in ("cases", "source")
            and dataclasses.is_dataclass(getattr(p, f.name))]


def _split(path: str, key: str, p: Any = None) -> list[str]:
    parts = path.split(".") if isinstance(path, str) else []
    tables = ", ".join(f"{t}.*" for t in _tables(p)) if p is not None else "a table's field"
    if not parts or any(not s for s in parts):
        raise ParameterError(f"{key}: not a dotted parameter path; allowed: {tables}")
    if parts[0] in ("cases", "source"):
        raise ParameterError(f"{key}: cannot be set; allowed: {tables}")
    # another spelling of a table (a robot's controller options as the leg's control.*)
    parts[0] = getattr(p, "PATH_ALIASES", {}).get(parts[0], parts[0])
    return parts


def _step(obj: Any, name: str, key: str) -> tuple[str, dataclasses.Field]:
    """The field ``name`` of ``obj`` under the ``_deg`` convention: a field stored in
    radians is addressed as ``NAME_deg`` (its value in degrees), every other one by name."""
    own = {f.name: f for f in dataclasses.fields(obj)} if dataclasses.is_dataclass(obj) else {}
    if name in own and not own[name].metadata.get("deg"):
        # a field whose own name ends in _deg holds degrees itself (a robot's controller
        # option such as swing_knee_deg): addressed by its name
        return name, own[name]
    deg = name.endswith("_deg")
    fname = name[:-4] if deg else name
    f = _field(obj, fname, key)
    if bool(f.metadata.get("deg")) != deg:
        want = f"{fname}_deg" if f.metadata.get("deg") else fname
        raise ParameterError(f"{key}: unknown parameter {name!r}; did you mean {want!r}?")
    return fname, f


def get_path(p: Any, path: str, *, key: str | None = None) -> float:
    """The numeric value at the dotted ``path`` in TOML units (the reader matching
    :func:`replace_path`): ``get_path(p, "springs.alpha12_deg")`` is in degrees, so that
    ``replace_path(p, path, get_path(p, path))`` is ``p`` again. A table, a string or a
    boolean is refused with a message naming the key (sweeps need numbers)."""
    key = key or path
    obj: Any = p
    parts = _split(path, key, p)
    f = None
    for i, name in enumerate(parts):
        if not dataclasses.is_dataclass(obj):
            raise ParameterError(f"{key}: {parts[i - 1]!r} is a value, not a table")
        fname, f = _step(obj, name, key)
        obj = getattr(obj, fname)
    if dataclasses.is_dataclass(obj):
        raise ParameterError(f"{key}: is a table, not a value; allowed: a numeric "
                             f"parameter such as {key}.{dataclasses.fields(obj)[0].name}")
    if isinstance(obj, (bool, str)) or not isinstance(obj, (int, float)):
        raise ParameterError(f"{key}: is not numeric (a {type(obj).__name__}: {obj!r}); "
                             f"allowed: a numeric parameter such as control.Kv, control.E0 "
                             f"or springs.alpha12_deg")
    return math.degrees(obj) if f.metadata.get("deg") else float(obj)


def replace_path(p: Any, path: str, value: Any, *, key: str | None = None) -> Any:
    """Return a copy of ``p`` with the value at ``path`` (e.g. ``control.Kv``) replaced.

    Values are in TOML units: a field stored in radians is addressed as ``alpha12_deg``.
    """
    key = key or path
    parts = _split(path, key, p)

    def rec(obj: Any, rest: list[str]) -> Any:
        fname, f = _step(obj, rest[0], key)
        if len(rest) == 1:
            if dataclasses.is_dataclass(getattr(obj, fname)):
                raise ParameterError(f"{key}: is a table, not a value")
            return dataclasses.replace(obj, **{fname: _check_scalar(key, value, f)})
        child = getattr(obj, fname)
        if not dataclasses.is_dataclass(child):
            raise ParameterError(f"{key}: {fname!r} is a value, not a table")
        return dataclasses.replace(obj, **{fname: rec(child, rest[1:])})

    newp = rec(p, parts)
    check = getattr(newp, "_check_table", None)   # the set as a whole (see the module doc)
    if check is not None:
        check(parts[0])
    return newp


def replace_paths(p: Any, overrides: Mapping[str, Any] | None) -> Any:
    """``p`` with every ``path: value`` of ``overrides`` applied by :func:`replace_path`
    (TOML units: angles as ``*_deg`` in degrees), e.g. ``{"control.Kv": 0.3}``."""
    if overrides is None:
        return p
    if not isinstance(overrides, Mapping):
        raise ParameterError(f"set: got {overrides!r}; allowed: a mapping of dotted paths to "
                             f"values, e.g. {{'control.Kv': 0.3}}")
    for path, value in overrides.items():
        p = replace_path(p, path, value)
    return p


def parse_value(text: str) -> Any:
    """A ``--set`` value as TOML would read it (number, bool or quoted/bare string)."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text
