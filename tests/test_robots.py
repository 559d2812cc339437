"""Robots as descriptions: the rimless wheel against its closed form, the compass gait
against an independent computation (tests/reference/compass_gait.py, no hopleg), physics
of the generic layer, bad descriptions, and the generic layer's independence of the leg."""

from __future__ import annotations

import ast
import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from hopleg_pin.hybrid.engine import run_hybrid
from hopleg_pin.config import replace_path
from hopleg_pin.robot.description import RobotError, load_robot
from hopleg_pin.robot.simulate import simulate_steps, start_state
from hopleg_pin.robot.start import start_gait
from hopleg_pin.robot.walker import STANCE, WalkerSystem

ROOT = Path(__file__).resolve().parents[1]
COMPASS = ROOT / "hopleg_pin" / "data" / "compass_gait.toml"
WHEEL = ROOT / "examples" / "rimless_wheel.toml"


def _at(path, slope_deg):
    return replace_path(load_robot(path), "ground.slope_deg", slope_deg)


# ------------------------------------------------------------------ the rimless wheel
M, I, L, N, G = 2.0, 0.05, 0.5, 10, 9.81     # examples/rimless_wheel.urdf


def _wheel_closed_form(slope_deg):
    """(pre-strike angular velocity, multiplier) of the rimless wheel's period-one roll:
    the strike keeps the angular momentum about the new contact, omega+ = eta omega- with
    eta = (m l^2 cos(2 pi / N) + I) / (m l^2 + I); between strikes the energy gained is
    m g l (cos(gamma - alpha/2) - cos(gamma + alpha/2)); the fixed point of
    omega+' = eta sqrt(omega+^2 + K) has derivative eta^2."""
    a, g = 2 * math.pi / N, math.radians(-slope_deg)
    eta = (M * L * L * math.cos(a) + I) / (M * L * L + I)
    K = 4 * M * G * L * math.sin(g) * math.sin(a / 2) / (I + M * L * L)
    w_plus = math.sqrt(eta ** 2 * K / (1 - eta ** 2))
    return w_plus / eta, eta ** 2


@pytest.mark.parametrize("slope", [-5.0, -8.0])
def test_rimless_wheel_fixed_point_and_multiplier_equal_the_closed_form(slope):
    p = _at(WHEEL, slope)
    st = start_gait(p)
    assert st.converged, st.message
    o = st.orbit
    w_minus, mu = _wheel_closed_form(slope)
    assert o.touchdown_state[5] == pytest.approx(w_minus, rel=1e-9)
    assert len(o.nontrivial) == 1
    assert o.nontrivial[0].real == pytest.approx(mu, abs=1e-9)
    assert abs(o.nontrivial[0].imag) < 1e-12 and o.stable
    # the full-state monodromy names the same multiplier nontrivial, the rest trivial
    assert [t.reason for t in o.floquet.trivial].count("projection/zero") == 3
    np.testing.assert_allclose(o.floquet.nontrivial, o.nontrivial, atol=1e-8)
    s = o.step
    assert s["energy_lost_at_impact"] == pytest.approx(s["potential_energy_released"],
                                                       rel=1e-9)
    assert s["step_length"] == pytest.approx(2 * L * math.sin(math.pi / N), rel=1e-12)


# ------------------------------------------------------------------ the compass gait

@pytest.fixture(scope="module")
def gait3():
    st = start_gait(_at(COMPASS, -3.0), check_fd=True)
    assert st.converged, st.message
    return st.orbit


def test_compass_gait_at_3_degrees_is_stable_and_its_two_jacobians_agree(gait3):
    assert gait3.stable and gait3.spectral_radius < 0.6
    assert len(gait3.nontrivial) == 3
    assert gait3.fd_multiplier_max_abs_diff < 1e-6
    # the full monodromy: time shift and translation at 1, three zeros, the same three
    reasons = sorted(t.reason for t in gait3.floquet.trivial)
    assert reasons == ["projection/zero"] * 3 + ["symmetry", "time shift"]
    np.testing.assert_allclose(np.sort_complex(gait3.floquet.nontrivial),
                               np.sort_complex(gait3.nontrivial), atol=1e-7)


def test_compass_gait_agrees_with_the_independent_computation(gait3):
    from reference import compass_gait as ref
    gamma = math.radians(3.0)
    z, res, _ = ref.fixed_point(gamma)
    ind = ref.indicators(z, gamma)
    mu = ref.multipliers(ref.jacobian_variational(z, gamma))
    s = gait3.step
    assert s["period"] == pytest.approx(ind.T, rel=1e-6)
    assert s["step_length"] == pytest.approx(ind.step_length, rel=1e-6)
    assert s["speed"] == pytest.approx(ind.speed, rel=1e-6)
    assert s["energy_lost_at_impact"] == pytest.approx(ind.ke_lost, rel=1e-6)
    ours = np.sort_complex(gait3.nontrivial)
    np.testing.assert_allclose(ours, np.sort_complex(mu), atol=1e-4)


def test_energy_is_conserved_in_swing_and_the_impact_loses_what_the_slope_gives(gait3):
    s = gait3.step
    E = WalkerSystem(_at(COMPASS, -3.0)).energy(gait3.touchdown_state)
    assert abs(s["energy_drift"]) < 1e-9 * abs(E)
    assert s["energy_lost_at_impact"] == pytest.approx(s["potential_energy_released"],
                                                       rel=1e-9)
    assert s["energy_lost_at_impact"] > 0


def _momentum_about(system, x, point):
    b = system.body
    q, v = x[:b.nq], x[b.nq:]
    h = pin.computeCentroidalMomentum(b.model, b.data, q, v)
    c = pin.centerOfMass(b.model, b.data, q)
    p3 = np.array([point[0], 0.0, point[1]])
    return float((h.angular + np.cross(c - p3, h.linear))[1])


def test_the_strike_keeps_the_angular_momentum_about_the_new_contact(gait3):
    s = WalkerSystem(_at(COMPASS, -3.0))
    x = gait3.touchdown_state
    foot = s.body.point(x[:s.nq], s.body.strike)
    before = _momentum_about(s, x, foot)
    after = _momentum_about(s, s.impact(x), foot)
    assert abs(after - before) < 1e-12 * max(1.0, abs(before))
    # and the relabelling changes names, not the motion: the same momentum
    assert _momentum_about(s, s.reset(x), foot) == pytest.approx(after, abs=1e-12)
    # the strike foot stops
    J = s.body.point_jacobian(x[:s.nq], s.body.strike)
    assert np.abs(J @ s.impact(x)[s.nq:]).max() < 1e-12


def test_mid_swing_scuffing_is_no_event(gait3):
    """On the gait the swing foot passes below the ground at mid-swing (the model ignores
    the scuffing): up to just before the strike the run has no event although the strike
    guard crosses zero, and the strike comes with the foot well ahead."""
    assert gait3.step["min_strike_height"] < -1e-3
    s = WalkerSystem(_at(COMPASS, -3.0))
    x_plus = s.reset(gait3.touchdown_state)
    early = run_hybrid(s, STANCE, x_plus, stop=lambda e: False,
                       t_max=0.99 * gait3.step["period"])
    assert early.events == [] and early.status.value == "time_limit"
    xs = np.vstack([a.x for a in early.arcs])
    h = np.array([s.strike_height(x) for x in xs])
    assert (np.diff(np.sign(h)) != 0).sum() >= 1          # the guard did cross zero
    run = run_hybrid(s, STANCE, x_plus, stop=lambda e: True)
    assert run.events[0].name == "heel_strike"
    assert s.body.ahead(run.events[0].x_minus[:s.nq]) > 0.5


def test_the_relabelled_strike_has_a_reset_jacobian_that_is_not_the_identity(gait3):
    s = WalkerSystem(_at(COMPASS, -3.0))
    G = s.reset_jacobian(gait3.touchdown_state)
    assert np.abs(G - np.eye(8)).max() > 0.5          # the swap of the legs
    # the law's Jacobian against a finite difference of wider step
    x = gait3.touchdown_state
    h = 1e-4
    col = (s.reset(x + h * np.eye(8)[2]) - s.reset(x - h * np.eye(8)[2])) / (2 * h)
    np.testing.assert_allclose(G[:, 2], col, atol=1e-6)


def test_simulated_steps_settle_on_the_gait(gait3):
    s = WalkerSystem(_at(COMPASS, -3.0))
    sim = simulate_steps(s, 30)
    assert sim.status.value == "completed" and len(sim.steps) == 30
    assert sim.steps[-1]["period"] == pytest.approx(gait3.step["period"], rel=1e-6)
    np.testing.assert_allclose(s.body.point(start_state(s)[:s.nq], s.body.stance), 0,
                               atol=1e-15)


# ------------------------------------------------------------------ bad descriptions

def _write(tmp_path, text, urdf=None):
    src = COMPASS.read_text()
    if urdf is not None:
        (tmp_path / "r.urdf").write_text(urdf)
        src = src.replace('urdf = "robots/compass_gait.urdf"', 'urdf = "r.urdf"')
    else:
        src = src.replace('urdf = "robots/compass_gait.urdf"',
                          f'urdf = "{COMPASS.parent / "robots" / "compass_gait.urdf"}"')
    for old, new in text:
        assert old in src, old
        src = src.replace(old, new)
    f = tmp_path / "robot.toml"
    f.write_text(src)
    return f


@pytest.mark.parametrize("edit, words", [
    ((), ["does not parse"]),
    ((('stance = "foot_1"', 'stance = "toe"'),), ["model.stance", "'toe'", "foot_1"]),
    ((('controller = "none"', 'controller = "no_such_module:Ctl"'),),
     ["model.controller", "does not import"]),
    ((('controller = "none"', 'controller = "math:pi"'),), ["model.controller"]),
    ((('leg_2 = { from = "leg_1" }', 'leg_2 = { from = "leg_2" }'),),
     ["model.relabel", "source of two"]),
    ((('translation = ["hip_x", "hip_z"]', 'translation = ["hip_x", "leg_1"]'),),
     ["model.translation", "leg_1"]),
    ((('section_coordinate = "leg_2"', 'section_coordinate = "knee"'),),
     ["model.section_coordinate", "knee"]),
])
def test_a_bad_description_is_one_error_naming_the_key(tmp_path, edit, words):
    if edit == ():
        f = _write(tmp_path, (), urdf="<robot name='x'><link name='a'></robot>")
    else:
        f = _write(tmp_path, edit)
    with pytest.raises(RobotError) as e:
        WalkerSystem(load_robot(f))
    msg = str(e.value)
    assert "\n" not in msg and (str(f) in msg or "r.urdf" in msg)
    for w in words:
        assert w in msg


def test_a_controller_without_torques_is_refused(tmp_path):
    f = _write(tmp_path, (('controller = "none"',
                           'controller = "hopleg_pin.robot.description:RobotLimits"'),))
    with pytest.raises(RobotError, match="has no method 'torques'"):
        WalkerSystem(load_robot(f))


def test_a_fall_before_any_strike_is_a_status():
    """Uphill the passive walker falls back before any strike: the start simulation says
    so instead of hanging."""
    st = start_gait(_at(COMPASS, 3.0))
    assert not st.converged and "of 30 steps" in st.message and "fell" in st.message


def test_a_section_event_that_never_happens_within_the_time_limit_is_a_status():
    p = replace_path(_at(COMPASS, -3.0), "limits.max_step_time", 0.01)
    st = start_gait(p)
    assert not st.converged and "0 of 30 steps" in st.message
    assert "no_touchdown" in st.message or "time_limit" in st.message


@pytest.mark.parametrize("edit, words", [
    ((('leg_2 = { from = "leg_1" }', 'leg_2 = { from = "leg_1", sign = "minus" }'),),
     ["model.relabel.leg_2.sign", "'minus'"]),
    ((('leg_2 = { from = "leg_1" }', 'leg_2 = { from = "leg_1", offset_deg = "x" }'),),
     ["model.relabel.leg_2.offset_deg", "'x'"]),
    ((('leg_2 = { from = "leg_1" }', 'leg_2 = { from = "leg_1", sign = true }'),),
     ["model.relabel.leg_2.sign", "True"]),
    ((("[ground]\nslope_deg = -3.0", ""), ("# The passive compass-gait walker",
                                           "ground = 3\n# The passive compass-gait walker")),
     ["ground", "a table"]),
    ((("[cases.gait]", "[cases.gait.x]"),), ["cases.gait"]),
    ((('section_coordinate = "leg_2"', 'section_coordinate = "hip_x"'),),
     ["model.section_coordinate", "translation joint"]),
    ((('strike = "foot_2"', 'strike = "foot_1"'),), ["model.strike", "stance contact"]),
    ((('stance = "foot_1"', 'stance = "hip_x"'),), ["model.stance", "is a joint"]),
    ((('ahead_by = 0.001', 'ahead_by = nan'),), ["model.ahead_by", "nan"]),
    ((('name = "compass gait"', 'name = 3'),), ["model.name", "a name"]),
    ((('leg_1 = { q_deg = -12.0, v = 1.1 }', 'leg_1 = { q_deg = -12.0, q = 0.1 }'),),
     ["model.start.leg_1"]),
    ((('section = "heel_strike"', 'section = "heel_strike"\nstart_steps = 0'),),
     ["model.start_steps", ">= 1"]),
    ((('controller = "none"', 'controller = "none"\nindicators = "math:pi"'),),
     ["model.indicators", "not a function"]),
    ((('section = "heel_strike"', 'section = "heel_strike"\nfeasible = { min_strike_height '
                                  '= "low" }'),), ["model.feasible.min_strike_height", "'low'"]),
    ((("hip = 10.0", "hips = 10.0"),), ["model.mass", "'hips'", "leg_1"]),
    ((("hip = 10.0", "hip = -1.0"),), ["model.mass.hip", ">= 0 kg"]),
    ((("hip = 10.0", 'hip = "ten"'),), ["model.mass.hip", "'ten'"]),
    ((('leg = { links = ["leg_1", "leg_2"], kg = 5.0 }', 'leg = { links = ["leg_1"] }'),),
     ["model.mass.leg", "kg = mass"]),
    ((('leg = { links = ["leg_1", "leg_2"], kg = 5.0 }',
       'leg = { links = ["leg_1", "hip"], kg = 5.0 }'),), ["model.mass", "named twice"]),
])
def test_a_wrong_value_is_one_error_naming_file_and_key(tmp_path, edit, words):
    f = _write(tmp_path, edit)
    with pytest.raises(RobotError) as e:
        from hopleg_pin.robot.indicators import indicator_function
        p = load_robot(f)
        WalkerSystem(p)
        indicator_function(p.model.indicators, p.source)
    msg = str(e.value)
    assert "\n" not in msg and str(f) in msg, msg
    for w in words:
        assert w in msg, msg


def test_the_mass_table_sets_the_mass_ratio_as_the_independent_model_has_it():
    """--set model.mass.hip=20 (m_H / m = 4): the gait at 3 degrees downhill agrees with
    the independent two-link model at m_H = 20 (reached there by natural continuation in
    m_H from the paper's 10), and the URDF's 10 kg written as 10 changes nothing."""
    from reference import compass_gait as ref
    gamma = math.radians(3.0)
    z = None
    for mh in (10.0, 13.0, 16.0, 20.0):
        z, _, _ = ref.fixed_point(gamma, z_guess=z, p=ref.Params(m_H=mh))
    p20 = ref.Params(m_H=20.0)
    ind = ref.indicators(z, gamma, p=p20)
    mu = ref.multipliers(ref.jacobian_variational(z, gamma, p=p20))
    base = _at(COMPASS, -3.0)
    g = start_gait(replace_path(base, "model.mass.hip", 20.0)).orbit
    assert g.converged and g.step["period"] == pytest.approx(ind.T, rel=1e-6)
    assert g.step["step_length"] == pytest.approx(ind.step_length, rel=1e-6)
    np.testing.assert_allclose(np.sort_complex(g.nontrivial), np.sort_complex(mu), atol=1e-4)
    assert WalkerSystem(replace_path(base, "model.mass.hip", 20.0)).body.total_mass == \
        pytest.approx(30.0)
    m_urdf = WalkerSystem(base).body.model           # the URDF's masses as the table's
    ref_model = pin.buildModelFromUrdf(str(base.urdf_path))
    for a, b in zip(m_urdf.inertias, ref_model.inertias):
        np.testing.assert_allclose(a.matrix(), b.matrix(), atol=1e-14)


def test_set_takes_a_whole_number_for_a_count():
    p = replace_path(load_robot(COMPASS), "model.start_steps", 5)
    assert p.model.start_steps == 5 and isinstance(p.model.start_steps, int)
    from hopleg_pin.config import ParameterError
    with pytest.raises(ParameterError, match="whole number"):
        replace_path(p, "model.start_steps", 2.5)


# ------------------------------------------------------------------ layering

#: the leg (its parameters, body, control laws, hybrid system: all in hopleg_pin/leg), its
#: studies and the front ends
LEG_MODULES = ("leg", "studies", "cli", "viz", "plots", "api")


def test_the_robot_layer_does_not_import_the_leg():
    """Neither directly (the imports each file names) nor through a package's __init__
    (the modules loaded by importing the whole robot layer, and the engine, the ground and
    the analysis it is built on, in a fresh interpreter)."""
    for f in (ROOT / "hopleg_pin" / "robot").glob("*.py"):
        tree = ast.parse(f.read_text())
        for node in ast.walk(tree):
            names = []
            if isinstance(node, ast.ImportFrom):
                names = [("." * node.level) + (node.module or "")]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            for n in names:
                bare = n.lstrip(".").replace("hopleg_pin.", "")
                if n.startswith("..") or n.startswith("hopleg_pin"):
                    assert not any(bare == m or bare.startswith(m + ".")
                                   for m in LEG_MODULES), f"{f.name} imports {n}"
    import subprocess
    import sys
    mods = [f"hopleg_pin.robot.{f.stem}" for f in (ROOT / "hopleg_pin" / "robot").glob("*.py")
            if f.stem != "__init__"] + ["hopleg_pin.hybrid.engine", "hopleg_pin.ground",
                                        "hopleg_pin.analysis"]
    code = ("import sys\n" + "".join(f"import {m}\n" for m in mods) +
            "print('\\n'.join(m for m in sys.modules if m.startswith('hopleg_pin.')))")
    loaded = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            cwd=ROOT, check=True).stdout.split()
    leg = [m for m in loaded if any(m.replace("hopleg_pin.", "") == x or
                                    m.replace("hopleg_pin.", "").startswith(x + ".")
                                    for x in LEG_MODULES)]
    assert leg == [], leg


def test_the_python_api_for_robots():
    import hopleg_pin as hl
    g = hl.gait(str(WHEEL))
    w_minus, mu = _wheel_closed_form(-5.0)
    assert g.converged and g.nontrivial[0].real == pytest.approx(mu, abs=1e-9)
    none = hl.gait(str(COMPASS), set={"ground.slope_deg": 3.0})
    assert not none.converged and "of 30 steps" in none.message
    sim = hl.walk(str(WHEEL), 3)
    assert len(sim.steps) == 3 and sim.steps[0]["period"] == pytest.approx(
        g.step["period"], rel=1e-9)


@pytest.mark.slow
def test_the_period_two_gait_after_the_doubling_matches_the_independent_one():
    """At 4.5909 deg, past the doubling at 4.3909: the period-one gait is unstable, the
    two-step return map has a stable fixed point (the attractor the start falls into), as
    in the independent computation: its two step times and multipliers."""
    from reference import compass_gait as ref
    p = _at(COMPASS, -4.5909)
    one = start_gait(p)
    assert one.converged and not one.orbit.stable
    two = start_gait(p, steps=2, check_fd=True)
    assert two.converged and two.orbit.stable, two.message
    o = two.orbit
    assert o.fd_multiplier_max_abs_diff < 1e-5
    gamma = math.radians(4.5909)
    z1, _, _ = ref.fixed_point(gamma)
    z_a, z_b, res, mu2 = ref.period_two_fixed_point(gamma, z1)
    periods = sorted(ref.indicators(z, gamma).T for z in (z_a, z_b))
    assert sorted(r["period"] for r in o.step["steps"]) == pytest.approx(periods, rel=1e-6)
    np.testing.assert_allclose(np.sort_complex(o.nontrivial), np.sort_complex(mu2),
                               atol=1e-4)
    s = o.step
    assert s["energy_lost_at_impact"] == pytest.approx(s["potential_energy_released"],
                                                       rel=1e-9)


def test_the_robot_sweep_jumps_where_a_walk_stops_short(monkeypatch):
    """Where a walk ends in a too-small step (an event change ends a smooth branch), the
    sweep solves the next grid value by Newton from the furthest point and walks on, as the
    leg's sweep does. The first walk is cut after two steps and reported as stopping short:
    the sweep still reaches every grid value, says where it jumped, and locates the
    period doubling on the walk after the jump."""
    import dataclasses as dc
    from hopleg_pin.analysis import ArclengthStatus
    from hopleg_pin.robot import sweep as rs
    real, calls = rs.pseudo_arclength, []

    def cut_first(*a, **kw):
        calls.append(a[2])
        if len(calls) == 1:
            res = real(*a, **dict(kw, max_steps=2))
            return dc.replace(res, status=ArclengthStatus.STEP_TOO_SMALL, message="cut")
        return real(*a, **kw)

    monkeypatch.setattr(rs, "pseudo_arclength", cut_first)
    p = _at(COMPASS, -3.0)
    st = start_gait(p)
    sw = rs.sweep_gait(p, "ground.slope_deg", -5, -3, 0.25, st.orbit.touchdown_state)
    assert len(calls) == 2 and "jumped past the end of a smooth branch" in sw.ends["down"]
    grid = [q.value for q in sw.points if q.kind == "grid"]
    assert sorted(round(v, 9) for v in grid) == [-5.0 + 0.25 * k for k in range(8)]
    pd = [b for b in sw.bifurcations if b["type"] == "period_doubling"]
    assert len(pd) == 1 and pd[0]["value"] == pytest.approx(-4.390898, abs=1e-5)


def test_the_sweep_locates_where_a_declared_feasibility_bound_is_crossed():
    """A bound on the compass gait's scuffing depth (``model.feasible``), set between its
    values at two slopes: the sweep marks each point and locates the crossing on the
    branch, where a gait solved afresh meets the bound (to the tolerance the margins are
    shifted by); an indicator the steps lack is one error naming the key."""
    import dataclasses as dc
    from hopleg_pin.robot import sweep as rs
    from hopleg_pin.robot.feasibility import FEASIBILITY_TOL, margins
    p = _at(COMPASS, -3.0)
    st = start_gait(p)
    free = rs.sweep_gait(p, "ground.slope_deg", -3.5, -3, 0.25, st.orbit.touchdown_state)
    assert all(q.feasible is None for q in free.points) and not free.feasibility_limits
    depth = {round(q.value, 6): q.step["min_strike_height"] for q in free.points}
    assert depth[-3.5] < depth[-3.25] < depth[-3.0]          # steeper: deeper scuffing
    bound = 0.5 * (depth[-3.5] + depth[-3.25])
    q = dc.replace(p, model=dc.replace(p.model, feasible=(("min_strike_height", bound),)))
    sw = rs.sweep_gait(q, "ground.slope_deg", -3.5, -3, 0.25, st.orbit.touchdown_state)
    assert [(round(x.value, 6), x.feasible) for x in sw.points] == [
        (-3.5, False), (-3.25, True), (-3.0, True)]
    (c,) = sw.feasibility_limits
    assert c["located"] and c["name"] == "min_strike_height" and c["feasible_side"] == "above"
    assert -3.5 < c["value"] < -3.25
    assert sw.summary()["feasible_stable_values"] == [x.value for x in sw.points[1:]]
    g = start_gait(replace_path(q, "ground.slope_deg", c["value"]),
                   guess=st.orbit.touchdown_state).orbit
    assert margins(q, g.step)["min_strike_height"] == pytest.approx(-FEASIBILITY_TOL, abs=5e-8)
    bad = dc.replace(p, model=dc.replace(p.model, feasible=(("no_such", 0.0),)))
    with pytest.raises(RobotError, match=r"model\.feasible\.no_such.*allowed: .*period"):
        margins(bad, g.step)
