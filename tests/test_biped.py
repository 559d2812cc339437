"""The running biped: its body from the tables, the physics of its phases and impacts, its
running orbit and the commands on it."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from hopleg_pin.biped.body import body_of_table, load_body
from hopleg_pin.errors import InputError
from hopleg_pin.hybrid.engine import run_hybrid
from hopleg_pin.robot.api import robot_params
from hopleg_pin.robot.orbit import system_for
from hopleg_pin.robot.runner import RunnerMode
from hopleg_pin.robot.simulate import simulate_steps, start_state

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "hopleg_pin" / "data"
MALE = DATA / "biped_deleva1996_male.toml"


def _system(**sets):
    return system_for(robot_params(MALE, None, sets or None))


def _passive():
    p = robot_params(MALE)
    return system_for(dataclasses.replace(p, model=dataclasses.replace(p.model,
                                                                        controller="none")))


# ------------------------------------------------------------------------------ the body
def test_torso_is_de_levas_upper_body_lumped():
    """Mass: head + trunk + 2 arms = the table's body without its legs; CoM height and
    inertia recomputed here from de Leva's Table 4 numbers for the male reference subject
    (lengths in mm as printed)."""
    b = body_of_table(DATA / "deleva1996_male.toml")
    m = 73.0
    segs = [  # (mass fraction, count, length m, CoM from the upper end, r_sag, top above hip)
        (0.0694, 1, 0.2429, 0.5002, 0.303, 0.6033 + 0.2429),
        (0.4346, 1, 0.6033, 0.5138, 0.328, 0.6033),
        (0.0271, 2, 0.2817, 0.5772, 0.285, 0.5155),
        (0.0162, 2, 0.2689, 0.4574, 0.276, 0.5155 - 0.2817),
        (0.0061, 2, 0.0862, 0.7900, 0.628, 0.5155 - 0.2817 - 0.2689)]
    ms = [f * n * m for f, n, *_ in segs]
    zs = [top - c * L for _, _, L, c, _, top in segs]
    M = sum(ms)
    h = sum(a * z for a, z in zip(ms, zs)) / M
    J = sum(mi * (r * L) ** 2 for mi, (_, _, L, _, r, _) in zip(ms, segs)) + \
        sum(mi * (z - h) ** 2 for mi, z in zip(ms, zs))
    assert b.torso.mass == pytest.approx(M, rel=1e-4)
    assert b.torso.com_height == pytest.approx(h, rel=1e-4)
    assert b.torso.inertia == pytest.approx(J, rel=1e-4)
    assert b.torso.mass + 2 * sum(b.masses) == pytest.approx(73.0, rel=1e-3)


def test_urdf_model_has_the_tables_mass_and_torso_com():
    s = _system()
    b = s.body
    assert b.total_mass == pytest.approx(73.0, rel=1e-3)
    body = load_body(s.params)
    q = pin.neutral(b.model)
    # upright torso, legs hanging: the torso's CoM frame is com_height above the hip
    com = b.point(q, b.model.getFrameId("torso_com")) - b.point(q, b.model.getFrameId("hip"))
    assert com == pytest.approx([0.0, body.torso.com_height], abs=1e-12)


def test_paper_table_gives_the_wheel_as_torso():
    b = body_of_table(DATA / "zelei2019.toml")
    assert (b.torso.mass, b.torso.inertia) == pytest.approx((0.6028 * 73.0, 1.978))


def test_a_table_without_torso_names_the_missing_key(tmp_path):
    text = (DATA / "deleva1996_male.toml").read_text()
    cut = text[:text.index("[torso]")] + text[text.index("[springs]"):]
    (tmp_path / "legs.toml").write_text(cut)
    desc = MALE.read_text().replace('table = "deleva1996_male.toml"',
                                    f'table = "{tmp_path / "legs.toml"}"')
    (tmp_path / "biped.toml").write_text(desc.replace(
        'orbits = "biped_deleva1996_male_orbits.json"', ''))
    with pytest.raises(InputError) as e:
        system_for(robot_params(tmp_path / "biped.toml"))
    msg = str(e.value)
    assert "\n" not in msg and "torso: missing" in msg and "legs.toml" in msg


# ------------------------------------------------------------------------------ physics
def _flying_state(s, seed=0):
    rng = np.random.default_rng(seed)
    x = start_state(s)
    n = s.nq
    x[s.body.index["base_z"]] += 1.5
    x[n:] += rng.normal(0.0, 1.0, n)
    return x


def test_passive_flight_keeps_energy_and_angular_momentum_about_the_com():
    s = _passive()
    n, b = s.nq, s.body
    x0 = _flying_state(s)
    run = run_hybrid(s, s.flight_key(x0), x0, t_max=0.3, rtol=1e-11, atol=1e-11)
    assert [a.mode.phase for a in run.arcs] == ["flight"]
    x1 = run.arcs[-1].x[-1]

    def L(x):
        return pin.computeCentroidalMomentum(b.model, b.data, x[:n], x[n:]).angular[1]
    assert sum(b.energy(x1)) == pytest.approx(sum(b.energy(x0)), abs=1e-7)
    assert L(x1) == pytest.approx(L(x0), abs=1e-8)
    assert abs(L(x0)) > 1.0                    # a real test: the body spins


def test_a_tucked_flight_extends_the_leading_knee_at_the_apex():
    """flight_leading_knee = "apex": a flight that starts rising starts tucked (the leading
    knee's and ankle's springs at the swing rests), the switch 'apex' fires where the CoM's
    vertical velocity falls through zero, and after it the springs pull to their own rests:
    the torques before and after the switch differ by the rests' difference alone."""
    s = _system(**{"controller.flight_leading_knee": "apex"})
    c, n = s.controller, s.nq
    x0 = _flying_state(s, seed=5)
    x0[n + s.body.index["base_z"]] = 1.0                 # rising at 1 m/s
    key = s.flight_key(x0)
    assert key.state == "tucked" and c.com_vz(x0[:n], x0[n:]) > 0.5
    run = run_hybrid(s, key, x0, t_max=0.5, rtol=1e-11, atol=1e-11)
    apex = run.events[0]
    assert apex.name == "apex" and apex.mode_after == RunnerMode("flight", None, None)
    assert 0.05 < apex.t < 0.15                          # about 1 m/s over g
    q, v = apex.x_minus[:n], apex.x_minus[n:]
    b = s.body
    hg = pin.computeCentroidalMomentum(b.model, b.data, q, v)   # m z_G', independently
    assert abs(hg.linear[2] / b.total_mass) < 1e-8
    assert c.com_vz(q, v) == pytest.approx(hg.linear[2] / b.total_mass, abs=1e-12)
    jump = c.torques(q, v, apex.mode_after) - c.torques(q, v, apex.mode_before)
    _, k, a = c.j["r"]
    expect = np.zeros(n)
    expect[k] = c.kC * (c.knee_rest - c.knee_swing)
    expect[a] = c.kB * (c.ankle_rest - c.ankle_swing)
    np.testing.assert_allclose(jump, expect, rtol=1e-12, atol=1e-9)
    falling = x0.copy()
    falling[n + s.body.index["base_z"]] = -1.0
    assert s.flight_key(falling).state is None           # no tuck once the body falls


def test_the_tucked_runners_step_tucks_at_the_lift_off_and_extends_at_the_apex():
    """One step of case run_tuck from its stored orbit: heel strike, heel lift-off, lift-off
    into a tucked flight, the apex, the touchdown; the apex where the CoM stops rising, at
    z_G'(lift-off) / g after the lift-off (a ballistic CoM)."""
    from hopleg_pin.robot.cache import _entries
    p = robot_params(MALE, "run_tuck")
    s = system_for(p)
    n = s.nq
    x0 = s.reset(np.array(_entries(p)["run_tuck"]["touchdown_state"]))
    run = run_hybrid(s, s.stance_key(x0), x0, t_max=1.0, rtol=1e-10, atol=1e-10,
                     stop=lambda ev: ev.name == "touchdown")
    names = [e.name for e in run.events]
    assert names == ["heel_toe_l", "heel_liftoff", "liftoff", "apex", "touchdown"]
    lift, apex = run.events[2], run.events[3]
    assert lift.mode_after.state == "tucked" and apex.mode_after.state is None
    vz = s.controller.com_vz(lift.x_plus[:n], lift.x_plus[n:])
    g = np.linalg.norm(s.body.model.gravity.linear)
    assert vz > 0.3 and apex.t - lift.t == pytest.approx(vz / g, rel=1e-6)


def test_touchdown_keeps_angular_momentum_about_the_new_contact():
    s = _system()
    n, b = s.nq, s.body
    x = _flying_state(s, seed=3)
    q, v = x[:n], x[n:]
    toe = b.strike
    p = b.point(q, toe)

    def L_about(v):
        hg = pin.computeCentroidalMomentum(b.model, b.data, q, v)
        G = b.data.com[0]
        r = (G[0] - p[0], G[2] - p[1])
        return hg.angular[1] + r[1] * hg.linear[0] - r[0] * hg.linear[2]
    v_plus, impulse = b.plastic_impact(q, v, toe)
    assert np.linalg.norm(b.point_jacobian(q, toe) @ v_plus) < 1e-10    # the toe stops
    assert L_about(v_plus) == pytest.approx(L_about(v), abs=1e-9)
    assert np.linalg.norm(impulse) > 1.0


def test_stance_contact_force_is_newton_for_the_whole_body():
    s = _system()
    n, b = s.nq, s.body
    x = start_state(s)
    key = s.stance_key(x)
    a = s.mode_rhs(x, key)[n:]
    f = s.contact_force(x, key)
    pin.centerOfMass(b.model, b.data, x[:n], x[n:], a)
    acom = b.data.acom[0][[0, 2]]
    g = np.linalg.norm(b.model.gravity.linear)
    assert f == pytest.approx(b.total_mass * (acom + np.array([0.0, g])), abs=1e-6)


def test_energy_law_pumps_toward_E0():
    """The stance laws' power at the ankle and knee has the sign of E0 - E (7)-(8)."""
    s = _system()
    c = s.controller
    n = s.nq
    x = start_state(s)
    q, v = x[:n], x[n:]
    E = c.energy(q, v)
    key = s.stance_key(x)
    _, k, a = c.j["l"]
    for E0 in (E - 50.0, E + 50.0):
        c.o = dataclasses.replace(c.o, E0=E0)
        tau = s.torques(x, key)
        springs = -c.kB * (q[a] - c.ankle_rest) * v[a] - c.kC * (q[k] - c.knee_rest) * v[k]
        power = tau[a] * v[a] + tau[k] * v[k] - springs
        assert np.sign(power) == np.sign(E0 - E)


def test_the_bounce_energy_is_the_total_less_the_coms_forward_kinetic_energy():
    """regulated_energy = "bounce": E - 1/2 m x_G'^2, with x_G' from Pinocchio's CoM velocity
    (the law reads it from H v), König's split of the kinetic energy; "total" is E."""
    s = _system(**{"controller.regulated_energy": "bounce"})
    c, n = s.controller, s.nq
    x = start_state(s) + np.concatenate([np.zeros(n), 0.3 * np.ones(n)])
    q, v = x[:n], x[n:]
    pin.centerOfMass(s.body.model, s.body.data, q, v)
    vx = s.body.data.vcom[0][0]
    assert abs(vx) > 1.0
    E = c.energy(q, v)
    assert c.regulated_energy(q, v) == pytest.approx(E - 0.5 * c.mass * vx ** 2, rel=1e-12)
    total = _system().controller
    assert total.regulated_energy(q, v) == pytest.approx(E, rel=1e-12)


def test_a_bad_regulated_energy_names_the_field_and_the_choices():
    from hopleg_pin.robot.description import RobotError
    with pytest.raises(RobotError, match=r"controller.regulated_energy: got 'height'.*'total'"
                                         r".*'bounce'"):
        _system(**{"controller.regulated_energy": "height"})


def test_the_vpp_stance_hip_is_the_massless_legs_torque_toward_the_pivot():
    """torso_law = "vpp" (Maus et al. 2010): the stance hip's torque is the one a massless
    leg from the toe to the hip needs in equilibrium with the force f* along toe -> V (V =
    G + vpp_height u, u the torso's axis, checked against the torso link's own CoM) whose
    axial part is that of f0, the contact force without the stance hip's torque: tau +
    a . ((toe - hip) x f*) = 0 about the hip's axis a = -y, tau the stance hip's torque
    less the swing compensation (as with the PD: the torso does not feel the swing hip)."""
    s = _system(**{"controller.torso_law": "vpp", "controller.vpp_height": 0.3})
    b, c, n = s.body, s.controller, s.nq
    x = start_state(s)
    q = x[:n]
    pin.forwardKinematics(b.model, b.data, q)
    j = b.model.getJointId("pitch")
    hip = b.data.oMi[j].translation[[0, 2]]
    torso = b.data.oMi[j].act(b.model.inertias[j].lever)[[0, 2]] - hip
    u = torso / np.linalg.norm(torso)
    toe = b.point(q, c.toe["l"])
    h = c.j["l"][0]
    for sa in (-1, 1):
        key = RunnerMode("stance", "toe_l", (sa, -sa))
        tau = s.torques(x, key)
        t0 = tau.copy()
        t0[h] = 0.0
        f0 = b.pinned_acceleration(q, x[n:], t0, c.toe["l"])[1]
        assert np.linalg.norm(f0) > 100.0
        r = b.com(q) + 0.3 * u - toe
        e = (hip - toe) / np.linalg.norm(hip - toe)
        f_star = (f0 @ e) / (r @ e) * r
        arm = np.array([toe[0] - hip[0], 0.0, toe[1] - hip[1]])
        moment = np.cross(arm, [f_star[0], 0.0, f_star[1]]) @ [0.0, -1.0, 0.0]
        vpp = tau[h] + c.o.swing_compensation * tau[c.j["r"][0]]
        assert abs(vpp) > 1.0 and abs(tau[c.j["r"][0]]) > 1.0
        assert vpp + moment == pytest.approx(0.0, abs=1e-9 * abs(vpp))


def test_vpp_with_the_heel_is_refused_by_name():
    """The VPP's f0 is the toe's contact force: with a foot flat on its heel too it would
    be another mode's, so the pair is one error, not a silently wrong torque."""
    from hopleg_pin.robot.description import RobotError
    with pytest.raises(RobotError, match=r"controller.torso_law: 'vpp' with model.heel = "
                                         r"true; allowed"):
        system_for(robot_params(MALE, "run_vpp", {"model.heel": True}))


def test_vpp_without_its_height_names_the_missing_key(tmp_path):
    from hopleg_pin.robot.description import RobotError
    text = MALE.read_text().replace('table = "deleva1996_male.toml"',
                                    f'table = "{DATA / "deleva1996_male.toml"}"')
    text = text[:text.index("[cases.run_vpp]")]       # the case that sets it
    text = "\n".join(l for l in text.split("\n") if not l.startswith("vpp_height"))
    path = tmp_path / "biped.toml"
    path.write_text(text.replace('torso_law = "pd"', 'torso_law = "vpp"'))
    with pytest.raises(RobotError, match="controller.vpp_height: missing; allowed: a number "
                                         "in m"):
        system_for(robot_params(path))


# ------------------------------------------------------------------------------ the orbit
@pytest.fixture(scope="module")
def run_orbit():
    from hopleg_pin.robot.start import start_gait
    st = start_gait(robot_params(MALE, "run"), check_fd=True)
    assert st.converged and st.kind == "cache"
    return st.orbit


@pytest.mark.slow
def test_golden_running_orbit_is_stable_forward_and_its_monodromy_matches_fd(run_orbit):
    o = run_orbit
    s = o.step
    assert s["period"] == pytest.approx(0.4979664449, rel=1e-7)
    assert s["mean_velocity"] == pytest.approx(3.59806, rel=1e-5)
    assert o.spectral_radius == pytest.approx(0.723932, abs=1e-5)
    assert o.stable and s["mean_velocity"] > 0
    assert o.fd_multiplier_max_abs_diff < 1e-5


@pytest.mark.slow
def test_the_strides_multipliers_are_the_squares_of_the_steps(run_orbit):
    """The two-step return map (no relabelling assumed between its steps: the first step's
    relabelled end is the second's start) has the step map's multipliers squared."""
    from hopleg_pin.robot.orbit import nontrivial_of, orbit_problem, section_multipliers

    prob = orbit_problem(robot_params(MALE, "run"), steps=2)
    u = prob.unknowns_of(np.asarray(run_orbit.touchdown_state))
    assert np.abs(prob.plain_residual(u)).max() < 1e-8          # the orbit repeats
    stride = nontrivial_of(section_multipliers(prob.monodromy(u)[1]))
    step = np.asarray(run_orbit.nontrivial)
    # compared above 1e-5: a step multiplier of ~1e-7 squares below the section's zeros
    stride, step = stride[np.abs(stride) > 1e-5], step[np.abs(step) ** 2 > 1e-5]
    assert len(stride) == len(step) == 7
    assert np.sort_complex(stride) == pytest.approx(np.sort_complex(step ** 2), abs=1e-6)


@pytest.mark.slow
def test_the_two_steps_of_a_stride_are_mirror_images(run_orbit):
    """From the orbit, two steps in the start's joint names: the right leg's second step is
    the left leg's first, the torso's the same (the relabelling undone by the simulation,
    not assumed)."""
    s = system_for(robot_params(MALE, "run"))
    sim = simulate_steps(s, 2, s.reset(run_orbit.touchdown_state), sample_dt=0.01)
    assert [r["stance_leg"] for r in sim.steps] == ["left", "right"]
    X = sim.physical_x(s)
    n, ix = s.nq, s.body.index
    t1 = sim.steps[0]["t_strike"]
    first = sim.step_of == 0
    second = sim.step_of == 1
    k = min(first.sum(), second.sum()) - 2
    A, B = X[first][:k], X[second][:k]
    assert sim.t[second][0] - t1 == pytest.approx(sim.t[first][0], abs=1e-9)
    for side, other in (("l", "r"), ("r", "l")):
        for j in ("hip", "knee", "ankle"):
            assert B[:, ix[f"{j}_{other}"]] == pytest.approx(A[:, ix[f"{j}_{side}"]], abs=1e-6)
    assert B[:, ix["pitch"]] == pytest.approx(A[:, ix["pitch"]], abs=1e-6)
    assert B[:, n + ix["base_x"]] == pytest.approx(A[:, n + ix["base_x"]], abs=1e-6)


@pytest.mark.slow
def test_simulate_cli_reports_each_step_and_its_stance_leg(tmp_path):
    import subprocess
    import sys
    r = subprocess.run([sys.executable, "-m", "hopleg_pin.cli", "simulate", "--config",
                        str(MALE), "--case", "run", "--hops", "3", "--json"],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    hops = json.loads(r.stdout)["hops"]
    assert [h["stance_leg"] for h in hops] == ["left", "right", "left"]
    for h in hops:
        assert h["period"] == pytest.approx(0.4979664449, rel=1e-6)


def test_the_legs_spelling_of_a_gain_reaches_the_controller_options():
    from hopleg_pin.config import get_path
    p = robot_params(MALE, "run", {"control.Kv": 0.35})
    assert get_path(p, "controller.Kv") == 0.35 == get_path(p, "control.Kv")
    with pytest.raises(InputError, match="control.nope"):
        robot_params(MALE, None, {"control.nope": 1.0})


def test_a_controller_option_named_in_degrees_is_set_by_its_own_name():
    """swing_knee_deg is the option's own name (degrees): --set reaches it as written, and
    the leg's _deg convention (a radian field addressed as NAME_deg) does not strip it."""
    from hopleg_pin.config import get_path
    p = robot_params(MALE, "run", {"controller.swing_knee_deg": -80.0})
    assert p.controller.swing_knee_deg == -80.0 == get_path(p, "controller.swing_knee_deg")
    with pytest.raises(InputError, match="swing_knee"):
        robot_params(MALE, None, {"controller.swing_knee": -80.0})


@pytest.mark.slow
def test_the_female_runner_has_its_own_stored_stable_orbit():
    """De Leva's female table (E0 and P_Pi scaled by the mass ratio): its stored orbit of
    case run is a converged, stable forward running orbit of these parameters."""
    from hopleg_pin.robot.start import start_gait
    st = start_gait(robot_params(DATA / "biped_deleva1996_female.toml", "run"))
    assert st.converged and st.kind == "cache"
    o = st.orbit
    assert o.stable and o.step["mean_velocity"] > 2.0
    assert o.step["period"] == pytest.approx(0.6178115567, rel=1e-6)


@pytest.mark.slow
@pytest.mark.parametrize("case, period", [("run_bounce", 0.4842633672), ("run_vpp", 0.4798722546)])
def test_the_other_laws_cases_run_forward_on_stable_orbits_checked_against_fd(case, period):
    """Case run_bounce (regulated_energy = "bounce") and case run_vpp (torso_law = "vpp"):
    their stored orbits are converged, stable, forward orbits of these parameters, with the
    monodromy (the new laws' saltation and Jacobians) equal to finite differences'."""
    from hopleg_pin.robot.start import start_gait
    st = start_gait(robot_params(MALE, case), check_fd=True)
    assert st.converged and st.kind == "cache"
    o = st.orbit
    assert o.stable and o.spectral_radius < 0.95 and o.step["mean_velocity"] > 3.0
    assert o.step["period"] == pytest.approx(period, rel=1e-6)
    assert o.fd_multiplier_max_abs_diff < 1e-5


# ------------------------------------------------------------------------------ the heel
def _heel_step():
    """model.heel = true: one step from case run's stored orbit, and the runner."""
    from hopleg_pin.robot.cache import _entries
    p = robot_params(MALE, "run", {"model.heel": True})
    s = system_for(p)
    x0 = np.array(_entries(p)["run"]["touchdown_state"])
    return s, simulate_steps(s, 1, s.reset(x0), sample_dt=2e-3)


def test_the_heel_lands_the_foot_flat_and_lifts_off_again():
    """model.heel: the stance goes toe, flat (the ankle on the ground too), toe, flight; at
    the heel's impact the toe and the heel's normal velocity stop, in flat the ground pushes
    on the heel, and the ankle no longer dips below the ground (it did by 6 cm)."""
    s, sim = _heel_step()
    assert sim.status.value == "completed"
    phases = [m.phase for m in sim.modes]
    seq = [phases[0]] + [b for a, b in zip(phases, phases[1:]) if a != b]
    assert seq == ["stance", "flat", "stance", "flight"]
    n, b = s.nq, s.body
    toe, heel = b.model.getFrameId("toe_l"), b.model.getFrameId("ankle_point_l")
    flat = [(x, m) for x, m in zip(sim.x, sim.modes) if m.phase == "flat"]
    x, m = flat[0]
    xp = s.heel_reset(x, "toe_l")
    assert np.abs(b.point_jacobian(xp[:n], toe) @ xp[n:]).max() < 1e-9
    assert abs(b.ground.normal @ b.point_jacobian(xp[:n], heel) @ xp[n:]) < 1e-9
    assert all(s.heel_force(x, m) > -1e-6 for x, m in flat)
    assert max(s.heel_force(x, m) for x, m in flat) > 100.0
    assert sim.steps[0]["min_ankle_height"] > -1e-6


def test_the_flat_modes_field_and_heel_liftoff_gradient_match_central_differences():
    from hopleg_pin.hybrid.engine import central_differences
    s, sim = _heel_step()
    x, m = next((x, m) for x, m in zip(sim.x, sim.modes) if m.phase == "flat")
    f, A = s.mode_rhs_and_jacobian(x, m)
    np.testing.assert_array_equal(f, s.mode_rhs(x, m))
    F = s.mode_jacobian_fd(x, m)
    assert np.abs(A - F).max() <= 1e-6 * np.abs(F).max()
    for heel in (False, True):
        force = s.heel_force if heel else s.normal_force
        g = s.normal_force_gradient(x, m, heel=heel)
        fd = central_differences(lambda y: force(y, m), x)[0]
        assert np.abs(g - fd).max() <= 1e-6 * np.abs(fd).max()


def test_a_passive_flat_foot_keeps_the_energy():
    """Without a controller the foot-flat phase is conservative: the energy of a state from
    the flat phase, integrated 50 ms with the toe pinned and the heel held, is constant."""
    from scipy.integrate import solve_ivp
    s, sim = _heel_step()
    x, m = next((x, m) for x, m in zip(sim.x, sim.modes) if m.phase == "flat")
    p = robot_params(MALE, "run", {"model.heel": True})
    passive = system_for(dataclasses.replace(p, model=dataclasses.replace(p.model,
                                                                           controller="none")))
    key = RunnerMode("flat", "toe_l", None)
    sol = solve_ivp(lambda t, y: passive.mode_rhs(y, key), (0.0, 0.05), x, rtol=1e-11,
                    atol=1e-11)
    E = [sum(passive.body.energy(y)) for y in sol.y.T]
    assert sol.success and max(E) - min(E) < 1e-6 * abs(E[0])
    assert np.abs(sol.y[:, -1] - x).max() > 1e-3        # it moved


@pytest.mark.slow
def test_the_heel_runners_orbit_lands_flat_and_its_monodromy_matches_fd():
    """Case run_heel (the heel a contact, the torso held 10 deg forward, foot placement
    P = 700 N m/m): its stored orbit converges, runs forward with a foot-flat phase in every
    stance (the ankle never below the ground, the swing toe above it: feasible), its
    multipliers (saltation at the heel's impact and lift-off) equal finite differences',
    and it is stable (radius 0.943, a real multiplier near -1)."""
    from hopleg_pin.robot.feasibility import is_feasible
    from hopleg_pin.robot.start import start_gait
    p = robot_params(MALE, "run_heel")
    st = start_gait(p, check_fd=True)
    assert st.converged and st.kind == "cache"
    o = st.orbit
    assert o.step["period"] == pytest.approx(0.4806640623, rel=1e-6)
    assert o.step["mean_velocity"] > 3.0 and o.step["min_ankle_height"] > -1e-6
    assert o.step["min_swing_toe_height"] > 0.05 and is_feasible(p, o.step)
    assert o.fd_multiplier_max_abs_diff < 1e-5
    assert 0.90 < o.spectral_radius < 0.98


@pytest.mark.slow
def test_the_heel_and_bounce_runners_orbit_is_stable_feasible_and_human_like():
    """Case run_heel_bounce (the heel a contact, Raibert's bounce energy at E0 = 700 J,
    K_v = 0.38 m for a speed in the 3-4 m/s band of the human numbers): stable and
    feasible, its multipliers equal finite differences', and the indicators the issue
    bounds by human running in their ranges but the duty factor (0.24, just under 0.25:
    reported, not tuned into the range)."""
    from hopleg_pin.robot.feasibility import is_feasible
    from hopleg_pin.robot.start import start_gait
    p = robot_params(MALE, "run_heel_bounce")
    st = start_gait(p, check_fd=True)
    assert st.converged and st.kind == "cache"
    o = st.orbit
    assert o.step["period"] == pytest.approx(0.3810232081, rel=1e-6)
    assert 3.0 < o.step["mean_velocity"] < 4.0
    assert 0.6 < o.spectral_radius < 0.8 and is_feasible(p, o.step)
    assert o.fd_multiplier_max_abs_diff < 1e-5
    s = o.step
    assert 2.5 < s["step_frequency"] < 3.5 and 2.0 < s["peak_vertical_force_bw"] < 3.0
    assert s["torso_pitch_range_deg"] < 15.0 and 0.2 < s["duty_factor"] < 0.25


@pytest.mark.slow
def test_the_tucked_runner_is_found_from_scratch_stable_and_human_like():
    """Case run_tuck (run_heel_bounce's body and gains with the rate law and the leading leg
    tucked until the apex, K_v = 0.34 m): ``hopleg orbit --from-scratch`` ignores the stored
    orbit, simulates the description's start for 30 steps and Newton lands on the stored
    orbit; stable, feasible, its multipliers (saltation at the apex switch too) equal finite
    differences', and the indicators the issue bounds by human running in their ranges."""
    import subprocess
    import sys
    from hopleg_pin.robot.cache import _entries
    r = subprocess.run([sys.executable, "-m", "hopleg_pin.cli", "orbit", "--config", str(MALE),
                        "--case", "run_tuck", "--from-scratch", "--json", "--check-fd"],
                       capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr
    assert "stored orbit" not in r.stderr and "simulating 30 steps" in r.stderr
    o = json.loads(r.stdout)
    assert o["converged"] and o["route_kind"] == "simulate" and o["feasible"] is True
    stored = _entries(robot_params(MALE, "run_tuck"))["run_tuck"]
    assert o["period"] == pytest.approx(stored["period"], rel=1e-6)
    assert 3.0 < o["mean_velocity"] < 4.0 and 0.6 < o["spectral_radius"] < 0.85
    assert o["fd_multiplier_max_abs_diff"] < 1e-5
    assert 2.5 < o["step_frequency"] < 3.5 and 2.0 < o["peak_vertical_force_bw"] < 3.0
    assert o["torso_pitch_range_deg"] < 15.0 and 0.25 < o["duty_factor"] < 0.45
