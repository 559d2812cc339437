"""The runner shape of a robot description (flight, stance, touchdown and lift-off, the
controller's own switches) on the vertical hopper of examples/hopper.toml, held against an
independent scipy model (tests/reference/hopper.py, no hopleg), and its physics: the impact
stops the foot alone, the lift-off is where the ground's force vanishes, a conservative
flight keeps its energy."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from hopleg_pin.config import replace_path
from hopleg_pin.robot.description import RobotError, load_robot
from hopleg_pin.robot.orbit import orbit_problem, system_for
from hopleg_pin.robot.runner import FLIGHT, RunnerMode
from hopleg_pin.robot.start import start_gait

ROOT = Path(__file__).resolve().parents[1]
HOPPER = ROOT / "examples" / "hopper.toml"


@pytest.fixture(scope="module")
def hop():
    st = start_gait(load_robot(HOPPER), check_fd=True)
    assert st.converged, st.message
    return st.orbit


@pytest.fixture(scope="module")
def reference():
    from reference import hopper as ref
    s = ref.fixed_point([1.0, -4.7, 0.0])
    _, T, (t_stance, t_flight) = ref.hop(s)
    mu = np.linalg.eigvals(ref.jacobian(s))
    return s, T, t_stance, t_flight, mu[np.argmax(np.abs(mu))].real


def test_the_hop_agrees_with_the_independent_model(hop, reference):
    s, T, t_stance, t_flight, mu = reference
    names = ["body_x", "body_z", "leg", "dbody_x", "dbody_z", "dleg"]
    x = dict(zip(names, hop.touchdown_state))
    assert x["leg"] == pytest.approx(s[0], abs=1e-9)
    assert x["dbody_z"] == pytest.approx(s[1], rel=1e-8)
    assert x["dbody_z"] - x["dleg"] == pytest.approx(s[2], rel=1e-8)   # the foot's velocity
    assert hop.step["period"] == pytest.approx(T, rel=1e-8)
    assert hop.step["stance_time"] == pytest.approx(t_stance, rel=1e-8)
    assert hop.step["flight_time"] == pytest.approx(t_flight, rel=1e-8)
    assert hop.step["duty_factor"] == pytest.approx(t_stance / T, rel=1e-8)
    assert len(hop.nontrivial) == 1 and hop.nontrivial[0].real == pytest.approx(mu, abs=1e-6)
    assert hop.stable and hop.fd_multiplier_max_abs_diff < 1e-5


def test_the_events_of_a_hop_and_the_lift_off_where_the_ground_force_vanishes(hop):
    prob = orbit_problem(load_robot(HOPPER))
    u = prob.unknowns_of(hop.touchdown_state)
    run = prob.period(prob.state_of(u))
    assert [e.name for e in run.events] == ["bottom", "liftoff", "touchdown"]
    system = prob.system
    bottom, lift, _ = run.events
    leg = system.body.index["leg"]
    assert abs(bottom.x_minus[system.nq + leg]) < 1e-9          # l' = 0 at the bottom
    assert bottom.mode_after == RunnerMode("stance", "toe", "push")
    N = system.normal_force(lift.x_minus, RunnerMode(*lift.mode_before))
    assert abs(N) < 1e-6
    # the ground's force is the leg force plus the foot's weight: the controller's F
    o = system.params.controller
    l, dl = lift.x_minus[leg], lift.x_minus[system.nq + leg]
    F = o.k * (o.L0 + o.thrust - l) - o.c * dl
    assert F + 1.0 * 9.81 == pytest.approx(N, abs=1e-6)
    assert lift.mode_after == RunnerMode(FLIGHT, None, None)


def test_the_touchdown_stops_the_foot_and_keeps_the_body_moving(hop):
    system = system_for(load_robot(HOPPER))
    x = np.array(hop.touchdown_state, dtype=float)
    x[3] = 0.7                                  # a forward speed too: both feet rows stop
    xp = system.reset(x)
    n = system.nq
    foot_v = system.body.point_jacobian(xp[:n], system.body.strike) @ xp[n:]
    np.testing.assert_allclose(foot_v, 0.0, atol=1e-12)
    # the leg carries no impulse: the body's vertical velocity is unchanged, and its
    # horizontal one stops with the foot (no horizontal freedom between them)
    assert xp[n + 1] == pytest.approx(x[n + 1], rel=1e-12)
    assert xp[n] == pytest.approx(0.0, abs=1e-12)


def test_a_conservative_flight_keeps_its_energy(hop):
    p = replace_path(load_robot(HOPPER), "controller.c_flight", 0.0)
    system = system_for(p)
    from hopleg_pin.hybrid.engine import run_hybrid
    x = np.array(hop.touchdown_state, dtype=float)
    x[2] = 1.02                               # the leg stretched: it oscillates in flight
    x[1] = 2.0                                # 1 m above the ground: a long flight
    o = p.controller
    leg = system.body.index["leg"]

    def energy(y):
        T, U = system.body.energy(y)
        return T + U + 0.5 * o.k_flight * (o.L0 - y[leg]) ** 2
    run = run_hybrid(system, system.flight_key(x), x, t_max=0.3, rtol=1e-12, atol=1e-12)
    E = [energy(y) for y in run.arcs[0].x]
    assert max(E) - min(E) < 1e-9 * abs(E[0])


@pytest.mark.parametrize("edit, words", [
    (('shape = "runner"', 'shape = "hopper"'), ["model.shape", "'hopper'", "runner"]),
    (('section = "touchdown"', 'section = "touchdown"\nsection_coordinate = "leg"'),
     ["model.section_coordinate", "a runner has none"]),
    (("k = 5000.0", "k = true"), ["controller.k", "True"]),
    (('controller = "hopper_controller:Hopper"', 'controller = "hopper_controller:Nope"'),
     ["model.controller", "does not import"]),
])
def test_a_bad_runner_description_is_one_error(tmp_path, edit, words):
    src = HOPPER.read_text()
    assert edit[0] in src
    f = tmp_path / "hopper.toml"
    f.write_text(src.replace(*edit).replace('urdf = "hopper.urdf"',
                                            f'urdf = "{ROOT / "examples" / "hopper.urdf"}"'))
    (tmp_path / "hopper_controller.py").write_text(
        (ROOT / "examples" / "hopper_controller.py").read_text())
    with pytest.raises(RobotError) as e:
        system_for(load_robot(f))
    msg = str(e.value)
    assert "\n" not in msg and str(f) in msg
    for w in words:
        assert w in msg, msg
