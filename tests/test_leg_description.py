"""The paper's leg as a robot description (hopleg_pin/data/zelei2019_description.toml: the
runner shape, the leg's generated URDF, the paper's laws as the controller plug-in of
hopleg_pin/leg/instance.py): the generic machinery finds the leg's own case-A orbit, with
the same period, state and multipliers as the leg's dedicated path."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import hopleg_pin as hl
from hopleg_pin.leg.body.coords import state_to_pin
from hopleg_pin.leg.instance import leg_params
from hopleg_pin.robot.description import RobotError, load_robot
from hopleg_pin.robot.orbit import find_gait

ROOT = Path(__file__).resolve().parents[1]
DESC = ROOT / "hopleg_pin" / "data" / "zelei2019_description.toml"


@pytest.mark.slow
def test_the_generic_machinery_finds_the_legs_own_orbit_of_case_a():
    leg = hl.orbit(case="A")
    x = np.concatenate(state_to_pin(np.array(leg.touchdown_state)))
    g = find_gait(load_robot(DESC), x)
    assert g.converged
    np.testing.assert_allclose(g.touchdown_state, x, atol=1e-7)
    h = leg.hop
    assert g.step["period"] == pytest.approx(h.period, rel=1e-9)
    assert g.step["speed"] == pytest.approx(h.mean_velocity, rel=1e-8)
    assert g.step["stance_time"] == pytest.approx(h.stance_time, rel=1e-7)
    assert g.step["flight_time"] == pytest.approx(h.flight_time, rel=1e-7)
    ours = np.sort_complex(np.asarray(g.nontrivial))
    theirs = np.asarray(leg.floquet.nontrivial)
    theirs = np.sort_complex(theirs[np.abs(theirs) > 1e-7])
    np.testing.assert_allclose(ours, theirs, atol=1e-6)
    assert g.spectral_radius == pytest.approx(leg.spectral_radius, abs=1e-7)


def test_the_controller_table_reaches_the_legs_parameters():
    p = load_robot(DESC)
    for case in ("A", "B", "C"):                    # the leg's cases, by name
        q = p.case(case)
        assert leg_params(q.controller, q.source).control == \
            hl.load_params().case(case).control
    opts = dataclasses.make_dataclass("O", [("config", str), ("case", str), ("Kv", float)])(
        "zelei2019.toml", "A", 0.55)
    lp = leg_params(opts, p.source)
    assert lp.control.Kv == 0.55
    assert lp.control.E0 == hl.load_params().case("A").control.E0


@pytest.mark.parametrize("edit, words", [
    (('case = "A"', 'case = "Z"'), ["controller", "'Z'"]),
    (('case = "A"', 'case = "A"\nKvv = 0.3'), ["controller.Kvv"]),
    (('config = "zelei2019.toml"', 'config = "none.toml"'), ["controller", "none.toml"]),
])
def test_a_bad_controller_table_is_one_error(tmp_path, edit, words):
    src = DESC.read_text()
    assert edit[0] in src
    f = tmp_path / "leg.toml"
    f.write_text(src.replace(*edit).replace(
        'config = "zelei2019.toml"', f'config = "{DESC.parent / "zelei2019.toml"}"'
        if "none.toml" not in edit[1] else 'config = "none.toml"'))
    with pytest.raises(RobotError) as e:
        from hopleg_pin.robot.orbit import system_for
        system_for(load_robot(f))
    msg = str(e.value)
    assert "\n" not in msg
    for w in words:
        assert w in msg, msg


def test_what_the_description_does_not_carry_is_refused(tmp_path):
    base = (DESC.parent / "zelei2019.toml").read_text()
    assert "[contact]" not in base
    leg_toml = tmp_path / "leg.toml"
    leg_toml.write_text(base + "\n[contact]\nheel = true\n")
    f = tmp_path / "desc.toml"
    f.write_text(DESC.read_text().replace('config = "zelei2019.toml"', 'config = "leg.toml"'))
    with pytest.raises(RobotError, match=r"contact\.heel = True is not carried"):
        from hopleg_pin.robot.orbit import system_for
        system_for(load_robot(f))


def test_the_viewer_draws_the_generated_urdf():
    """The viewer reads the visuals of a generated URDF from its text (there is no file)."""
    from hopleg_pin.robot.orbit import system_for
    from hopleg_pin.viz.robot import robot_geometry
    body = system_for(load_robot(DESC)).body
    assert body.urdf_text is not None and "<robot" in body.urdf_text
    gm, _ = robot_geometry(body)
    assert gm.ngeoms >= 3            # foot, shank, thigh (and the wheel) of the leg's URDF
