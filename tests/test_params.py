"""Parameter files: the paper's set, the de Leva tables, validation and immutability."""

from __future__ import annotations

import dataclasses
import math

import pytest

from hopleg_pin import ParameterError, load_leg, load_params, replace_path
from hopleg_pin.leg.params import default_config_path

DEFAULT_TEXT = default_config_path().read_text()
DATA = default_config_path().parent


def write(tmp_path, text, name="p.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def edited(old, new, text=DEFAULT_TEXT):
    assert old in text, f"{old!r} not in the default file (the test needs updating)"
    return text.replace(old, new, 1)


def load_edit(tmp_path, old, new):
    return load_params(write(tmp_path, edited(old, new)))


def reject(tmp_path, old, new, *parts):
    """Loading the edited default must raise ParameterError naming every one of parts."""
    with pytest.raises(ParameterError) as ei:
        load_edit(tmp_path, old, new)
    msg = str(ei.value)
    for s in parts:
        assert s in msg, f"{s!r} not in message {msg!r}"
    return msg


# --------------------------------------------------------------------------- defaults

def test_default_loads():
    p = load_params()
    assert p.body.mass == 73.0
    assert p.body.height == 1.731
    assert p.springs.alpha12 == pytest.approx(math.radians(80.0))
    assert p.springs.alpha23 == pytest.approx(math.radians(225.0))
    assert (p.kB, p.kC) == (1200.0, 1300.0)
    assert set(p.cases) == {"A", "B", "C"}
    assert [p.case(c).control.Kv for c in "ABC"] == [0.4, 0.0, -0.4]
    assert all(p.case(c).control.E0 == 1000.0 for c in "ABC")
    assert p.source == str(default_config_path())


def test_standing_potential_energy_is_paper_Us():
    leg = load_leg()
    assert leg.potential_energy(leg.standing_configuration()) == pytest.approx(490.4, abs=0.1)


@pytest.mark.parametrize("name", ["deleva1996_male.toml", "deleva1996_female.toml"])
def test_de_leva_tables_load(name):
    p = load_params(DATA / name)
    assert "de Leva" in p.body.name
    total = sum(s.mass_fraction for s in p.body.segments) + p.body.wheel.mass_fraction
    assert total == pytest.approx(1.0, abs=1e-6)
    assert any(s.com_fraction != 0.5 for s in p.body.segments)
    leg = load_leg(p)
    assert leg.mass == pytest.approx(p.body.mass, rel=1e-12)
    q = leg.standing_configuration()
    assert leg.com(q)[0] == pytest.approx(0.0, abs=1e-10)


def test_swap_spring_stiffness_reading(tmp_path):
    p = load_edit(tmp_path, "swap_spring_stiffness = false", "swap_spring_stiffness = true")
    assert (p.kB, p.kC) == (1300.0, 1200.0)


@pytest.mark.parametrize("line, field, before", [
    ('law_kinetic_energy = "T"\n', "law_kinetic_energy", "T"),
    ("stance_dampers = false", "stance_dampers", False),
    ('law_energy_hold = "none"', "law_energy_hold", "none")])
def test_reading_added_later_defaults_to_the_earlier_behaviour(tmp_path, line, field, before):
    """A file written before a reading existed (the line left out) loads with the value
    that reproduces the model before it, and the orbit-cache digest is unchanged."""
    from hopleg_pin.leg.cache import params_digest
    text = DEFAULT_TEXT
    start = text.index(line)
    end = text.index("\n", start) + 1
    p = load_params(write(tmp_path, text[:start] + text[end:]))
    assert getattr(p.readings, field) == before
    assert params_digest(p) == params_digest(load_params())


def test_law_energy_hold_reading(tmp_path):
    p = load_edit(tmp_path, 'law_energy_hold = "none"', 'law_energy_hold = "midstance"')
    assert p.readings.law_energy_hold == "midstance"
    reject(tmp_path, 'law_energy_hold = "none"', 'law_energy_hold = "apex"',
           "readings.law_energy_hold", "apex", "none", "touchdown", "midstance")


def test_stance_dampers_reading(tmp_path):
    p = load_edit(tmp_path, "stance_dampers = false", "stance_dampers = true")
    assert p.readings.stance_dampers is True


# --------------------------------------------------------------------------- rejections

def test_unknown_key(tmp_path):
    reject(tmp_path, "kB = 1200.0", "kB = 1200.0\nkX = 3.0", "springs.kX", "unknown key",
           "alpha12_deg", "kC")


def test_unknown_key_in_nested_table(tmp_path):
    reject(tmp_path, "com_fraction = 0.5", "com_fraction = 0.5\ncolour = 1.0",
           "body.foot.colour", "unknown", "length_fraction")


def test_unknown_table(tmp_path):
    with pytest.raises(ParameterError) as ei:
        load_params(write(tmp_path, DEFAULT_TEXT + "\n[extras]\na = 1\n"))
    msg = str(ei.value)
    assert "extras" in msg and "unknown table" in msg
    assert all(t in msg for t in ("body", "springs", "control", "readings", "limits"))


def test_missing_key(tmp_path):
    reject(tmp_path, "kB = 1200.0", "", "springs.kB", "missing", "N m/rad")


def test_missing_table(tmp_path):
    start = DEFAULT_TEXT.index("[limits]")
    end = DEFAULT_TEXT.index("[cases.A.control]")
    with pytest.raises(ParameterError, match="limits"):
        load_params(write(tmp_path, DEFAULT_TEXT[:start] + DEFAULT_TEXT[end:]))


def test_string_for_number(tmp_path):
    reject(tmp_path, "P = 950.0", 'P = "950"', "control.P", "'950'", "number")


def test_bool_for_number(tmp_path):
    reject(tmp_path, "P = 950.0", "P = true", "control.P", "True", "number")


def test_number_for_bool(tmp_path):
    reject(tmp_path, "energy_includes_springs = true", "energy_includes_springs = 1",
           "readings.energy_includes_springs", "1", "true or false")


def test_number_for_string(tmp_path):
    reject(tmp_path, 'pi_a = "absolute"', "pi_a = 3", "readings.pi_a", "3", "string")


@pytest.mark.parametrize("old,new,key,val", [
    ("mass = 73.0", "mass = 0.0", "body.mass", "0.0"),
    ("mass = 73.0", "mass = -73.0", "body.mass", "-73.0"),
    ("height = 1.731", "height = -1.731", "body.height", "-1.731"),
    ("height = 1.731", "height = 0", "body.height", "0"),
    ("length_fraction = 0.0885", "length_fraction = 0.0", "body.foot.length_fraction", "0.0"),
    ("mass_fraction = 0.0274", "mass_fraction = -0.0274", "body.foot.mass_fraction",
     "-0.0274"),
    ("inertia = 1.978", "inertia = 0.0", "body.wheel.inertia", "0.0"),
])
def test_non_positive_mass_or_length(tmp_path, old, new, key, val):
    msg = reject(tmp_path, old, new, key, val)
    assert "> 0" in msg


def test_mass_fractions_must_add_up_to_one(tmp_path):
    msg = reject(tmp_path, "mass_fraction = 0.6028", "mass_fraction = 0.6128",
                 "mass_fraction", "1.01", "add up to 1")
    assert "1.010000" in msg


@pytest.mark.parametrize("val", ["nan", "inf", "-inf", "+inf"])
def test_nan_and_inf_rejected(tmp_path, val):
    reject(tmp_path, "D = 50.0", f"D = {val}", "control.D", val.lstrip("+"), "finite")


def test_nan_in_angle_rejected(tmp_path):
    reject(tmp_path, "alpha23_deg = 225.0", "alpha23_deg = nan", "springs.alpha23_deg",
           "nan", "finite", "deg")


def test_angle_out_of_range(tmp_path):
    reject(tmp_path, "alpha12_deg = 80.0", "alpha12_deg = 400", "springs.alpha12_deg", "400",
           "<= 360 deg")


def test_angle_zero_rejected(tmp_path):
    reject(tmp_path, "alpha12_deg = 80.0", "alpha12_deg = 0", "springs.alpha12_deg",
           "> 0 deg")


@pytest.mark.parametrize("old,new,key,bad,allowed", [
    ('pi_a = "absolute"', 'pi_a = "sideways"', "readings.pi_a", "'sideways'",
     ("'absolute'", "'relative'")),
    ('liftoff = "push_to_pull"', 'liftoff = "never"', "readings.liftoff", "'never'",
     ("'push_to_pull'", "'any_zero'")),
    ('stance_wheel_angle = "absolute"', 'stance_wheel_angle = "knee"',
     "readings.stance_wheel_angle", "'knee'", ("'absolute'", "'hip'")),
])
def test_bad_choice_for_reading(tmp_path, old, new, key, bad, allowed):
    reject(tmp_path, old, new, key, bad, *allowed)


def test_bad_value_in_case_rejected_at_load(tmp_path):
    reject(tmp_path, "Kv = 0.4", "Kv = 10.0", "cases.A.control.Kv", "10", "<= 5")


def test_unknown_key_in_case_rejected_at_load(tmp_path):
    reject(tmp_path, "Kv = 0.4", "Kw = 0.4", "cases.A.control.Kw", "Kw", "Kv")


def test_unknown_case():
    with pytest.raises(ParameterError) as ei:
        load_params().case("Z")
    msg = str(ei.value)
    assert "'Z'" in msg and "A, B, C" in msg


@pytest.mark.parametrize("path,parts", [
    ("control.nope", ("control.nope", "'nope'", "Kv", "E0")),
    ("nope.Kv", ("nope.Kv", "'nope'", "control")),
    ("control..Kv", ("control..Kv", "dotted")),
    ("control", ("control", "table")),
    ("control.Kv.x", ("control.Kv.x", "value, not a table")),
    ("springs.alpha12", ("springs.alpha12", "alpha12_deg")),
    ("control.Kv_deg", ("control.Kv_deg", "'Kv'")),
    ("cases.A", ("cases.A", "cannot be set")),
])
def test_bad_dotted_path(path, parts):
    with pytest.raises(ParameterError) as ei:
        replace_path(load_params(), path, 0.1)
    for s in parts:
        assert s in str(ei.value), (s, str(ei.value))


@pytest.mark.parametrize("path,value,parts", [
    ("control.Kv", 7.0, ("control.Kv", "7.0", "<= 5")),
    ("body.mass", -1.0, ("body.mass", "-1.0", "> 0")),
    ("control.P", "high", ("control.P", "'high'", "number")),
    ("control.P", float("nan"), ("control.P", "nan", "finite")),
    ("springs.alpha12_deg", 400.0, ("springs.alpha12_deg", "400", "<= 360")),
    ("readings.pi_a", "sideways", ("readings.pi_a", "'sideways'", "'absolute'")),
    ("body.wheel.mass_fraction", 0.5, ("mass_fraction", "add up to 1")),
])
def test_replace_path_validates_values(path, value, parts):
    with pytest.raises(ParameterError) as ei:
        replace_path(load_params(), path, value)
    for s in parts:
        assert s in str(ei.value), (s, str(ei.value))


def test_invalid_toml_syntax(tmp_path):
    path = write(tmp_path, edited("kB = 1200.0", "kB = = 1200.0"), "broken.toml")
    with pytest.raises(ParameterError) as ei:
        load_params(path)
    msg = str(ei.value)
    assert str(path) in msg and "not valid TOML" in msg
    assert ei.value.__cause__ is None      # one clean error, no chained traceback


def test_unreadable_file(tmp_path):
    missing = tmp_path / "does_not_exist.toml"
    with pytest.raises(ParameterError) as ei:
        load_params(missing)
    assert str(missing) in str(ei.value) and "cannot read" in str(ei.value)
    with pytest.raises(ParameterError, match="cannot read"):
        load_params(tmp_path)           # a directory


def test_parameter_error_is_value_error():
    assert issubclass(ParameterError, ValueError)


# --------------------------------------------------------------------------- immutability

def test_params_is_frozen():
    p = load_params()
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.control.Kv = 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.body = None
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.body.foot.mass_fraction = 0.5
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.springs.alpha12 = 1.0


def test_params_cases_are_immutable():
    p = load_params()
    p2 = replace_path(p, "control.Kv", 0.1)
    with pytest.raises(TypeError):
        p.cases["A"]["control.Kv"] = 3.0
    assert p2.case("A").control.Kv == 0.4


def test_replace_path_returns_new_object():
    p = load_params()
    p2 = replace_path(p, "control.Kv", 0.25)
    assert p2 is not p
    assert p2.control.Kv == 0.25
    assert p.control.Kv == 0.0                      # the original is untouched
    assert p2.body == p.body and p2.springs == p.springs
    assert dataclasses.replace(p2.control, Kv=0.0) == p.control   # nothing else changed


def test_replace_path_angle_in_degrees_stored_in_radians():
    p = load_params()
    p2 = replace_path(p, "springs.alpha12_deg", 85.0)
    assert p2.springs.alpha12 == pytest.approx(math.radians(85.0), rel=1e-15)
    assert p.springs.alpha12 == pytest.approx(math.radians(80.0), rel=1e-15)
    # and it reaches the physics: the standing energy changes
    leg, leg2 = load_leg(p), load_leg(p2)
    assert leg2.alpha12 == p2.springs.alpha12
    assert leg2.standing_configuration()[3] == pytest.approx(math.radians(85.0))
    assert leg.potential_energy(leg.standing_configuration()) != pytest.approx(
        leg2.potential_energy(leg2.standing_configuration()), abs=1e-3)


def test_replace_path_nested_body_value():
    p = load_params()
    p2 = replace_path(p, "body.mass", 80.0)
    assert p2.body.mass == 80.0 and p.body.mass == 73.0
    assert load_leg(p2).mass == pytest.approx(80.0, rel=1e-12)


# --------------------------------------------------------------------------- dotted paths
def _numeric_paths(obj, prefix=""):
    """Every numeric leaf of a parameter set by its dotted TOML name (angles as *_deg)."""
    for f in dataclasses.fields(obj):
        if f.name in ("cases", "source"):
            continue
        v = getattr(obj, f.name)
        name = f"{prefix}{f.name}_deg" if f.metadata.get("deg") else f"{prefix}{f.name}"
        if dataclasses.is_dataclass(v):
            yield from _numeric_paths(v, name + ".")
        elif isinstance(v, float):
            yield name


def test_get_path_reads_what_replace_path_writes():
    """One reader and one writer: every numeric parameter, angles in degrees both ways."""
    from hopleg_pin import get_path
    p = load_params().case("A")
    paths = list(_numeric_paths(p))
    assert "springs.alpha12_deg" in paths and "body.foot.mass_fraction" in paths
    for path in paths:
        v = get_path(p, path)
        if path.startswith("body."):
            continue    # mass fractions must keep adding up to 1: checked below
        new = v * 0.99 if v else 0.001    # inside every field's bounds
        if v == float("inf"):
            new = 1.0                     # contact.friction: inf (no slip) by default
        p2 = replace_path(p, path, new)
        assert p2 != p and get_path(p2, path) == pytest.approx(new, rel=1e-14), path
        assert replace_path(p2, path, v) == p, path
    assert get_path(p, "springs.alpha12_deg") == pytest.approx(80.0, rel=1e-14)
    assert get_path(p, "body.foot.mass_fraction") == p.body.foot.mass_fraction
    assert get_path(replace_path(p, "body.mass", 80.0), "body.mass") == 80.0


@pytest.mark.parametrize("path, parts", [
    ("body.name", ("body.name", "not numeric", "str", "allowed", "control.Kv")),
    ("readings.pi_a_wheel_spin", ("readings.pi_a_wheel_spin", "not numeric", "bool")),
    ("readings.pi_a", ("readings.pi_a", "not numeric")),
    ("body.foot", ("body.foot", "table", "body.foot.mass_fraction")),
    ("springs.alpha12", ("springs.alpha12", "did you mean 'alpha12_deg'")),
    ("springs.nope", ("springs.nope", "alpha12_deg", "kB")),
    ("control.Kv.x", ("control.Kv.x", "value, not a table")),
    ("source", ("source", "cannot be set")),
])
def test_get_path_refuses_what_is_not_a_number(path, parts):
    from hopleg_pin import get_path
    with pytest.raises(ParameterError) as ei:
        get_path(load_params(), path)
    for s in parts:
        assert s in str(ei.value), (s, str(ei.value))


def test_replace_paths_applies_a_mapping_in_toml_units():
    from hopleg_pin import replace_paths
    p = load_params()
    p2 = replace_paths(p, {"control.Kv": 0.3, "springs.alpha12_deg": 85.0})
    assert p2 == replace_path(replace_path(p, "control.Kv", 0.3), "springs.alpha12_deg", 85.0)
    assert p2.springs.alpha12 == pytest.approx(math.radians(85.0))
    assert replace_paths(p, None) is p and replace_paths(p, {}) == p
    with pytest.raises(ParameterError, match="mapping"):
        replace_paths(p, ["control.Kv=0.3"])


@pytest.mark.parametrize("content", [b"\x00\x01\xff\xfe\x89PNG", "a = \"caf\xe9\"\n".encode(
    "latin-1")], ids=["binary", "latin-1"])
def test_non_utf8_file_names_the_file(tmp_path, content):
    path = tmp_path / "weird.toml"
    path.write_bytes(content)
    with pytest.raises(ParameterError) as ei:
        load_params(path)
    msg = str(ei.value)
    assert str(path) in msg and "UTF-8" in msg and "allowed" in msg
    assert ei.value.__cause__ is None
