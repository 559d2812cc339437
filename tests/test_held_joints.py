"""Held joints of a runner (robot/runner.py): where the sgn energy law brakes (E > E0) it
acts like dry friction and can stop a stance joint; the held mode keeps that joint still
with the torque it needs, within the law's bound P_E (E - E0), and releases it where that
torque reaches the bound (a Filippov sliding mode, integrated instead of ending the run).
The case: the heel-and-bounce runner at K_v = 0.29 m, whose stance knee sticks."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from hopleg_pin.hybrid.engine import RunStatus, run_hybrid
from hopleg_pin.robot.api import robot_params
from hopleg_pin.robot.orbit import find_gait, system_for

ROOT = Path(__file__).resolve().parents[1]
MALE = ROOT / "hopleg_pin" / "data" / "biped_deleva1996_male.toml"


def _held(mode) -> bool:
    return mode is not None and mode.phase != "flight" and 0 in (mode.state or ())


@pytest.fixture(scope="module")
def sticking():
    """Two steps of the periodic orbit at K_v = 0.29 m (tests/data/held_knee_orbit.json),
    the last one's run: a held knee in every stance."""
    orbit = json.loads((ROOT / "tests" / "data" / "held_knee_orbit.json").read_text())
    p = robot_params(MALE, orbit["case"], orbit["set"])
    system = system_for(p)
    x = system.reset(np.array(orbit["touchdown_state"]))
    for _ in range(2):
        run = run_hybrid(system, system.stance_key(x), x, stop=lambda e: e.name == "touchdown",
                         t_max=4.0, rtol=1e-10, atol=1e-10)
        assert run.status is RunStatus.COMPLETED, run.message
        x = run.events[-1].x_plus
    return system, run


def test_a_held_joint_stays_still_within_the_laws_bound(sticking):
    system, run = sticking
    n = system.nq
    held = [a for a in run.arcs if _held(a.mode)]
    assert held, "this run is meant to stick"
    for arc in held:
        (name, j, bound, _), = system.holds(arc.mode)
        assert name == "knee"
        assert np.ptp(arc.x[:, n + j]) < 1e-9                 # the knee's rate stays put
        assert abs(arc.x[0, n + j]) < 1e-6                    # at zero, where it stuck
        for y in arc.x:
            u = system.holding_torques(y, arc.mode)[0]
            b = bound(y[:n], y[n:])
            assert b > 0.0 and abs(u) <= b * (1 + 1e-9)
            a = system.mode_rhs(y, arc.mode)[n:]
            assert abs(a[j]) < 1e-8 * max(1.0, np.abs(a).max())


def test_a_release_is_where_the_holding_torque_reaches_the_bound_and_the_torque_is_continuous(
        sticking):
    system, run = sticking
    n = system.nq
    releases = [e for e in run.events if e.name.endswith("_release")]
    assert releases
    for e in releases:
        (_, j, bound, _), = system.holds(e.mode_before)
        u = system.holding_torques(e.x_minus, e.mode_before)[0]
        b = bound(e.x_minus[:n], e.x_minus[n:])
        assert abs(abs(u) - b) < 1e-6 * b
        before = system.torques(e.x_minus, e.mode_before)
        after = system.torques(e.x_plus, e.mode_after)
        np.testing.assert_allclose(after, before, atol=1e-6 * np.abs(before).max())
        # it moves the way the holding torque pushed against: u = +bound -> q' < 0
        assert e.mode_after.state[1] == (-1 if u > 0 else 1)


def test_a_joint_the_law_cannot_hold_flips_its_sign(sticking):
    """Below E0 the law pushes (its bound is negative): the same switch flips the sign."""
    from hopleg_pin.config import replace_path
    system, run = sticking
    n = system.nq
    stance = next(a for a in run.arcs if a.mode.phase == "stance" and not _held(a.mode))
    y = stance.x[len(stance.x) // 2]
    sa, sk = stance.mode.state
    E = system.controller.regulated_energy(y[:n], y[n:], "l")
    pushing = system_for(replace_path(system.params, "controller.E0", E + 50.0))
    held = stance.mode._replace(state=(sa, 0))
    PE = system.controller.o.PE
    assert pushing.holds(held)[0][2](y[:n], y[n:]) == pytest.approx(-50.0 * PE)
    assert pushing._after_switch(y, stance.mode, (sa, -sk), (sa, 0)).state == (sa, -sk)


@pytest.mark.slow
def test_an_orbit_with_a_held_knee_has_a_monodromy_that_matches_fd(sticking):
    """The periodic orbit through the sticking attractor: the saltation at the stick (the
    switch guard into the held field) and at the release equal finite differences."""
    system, run = sticking
    res = find_gait(system, run.events[-1].x_minus, check_fd=True)
    assert res.converged
    assert res.fd_multiplier_max_abs_diff < 1e-5
    assert res.step["mean_velocity"] == pytest.approx(2.764, abs=0.01)
    x = system.reset(res.touchdown_state)
    orbit = run_hybrid(system, system.stance_key(x), x, stop=lambda e: e.name == "touchdown",
                       t_max=4.0, rtol=1e-10, atol=1e-10)
    assert any(e.name == "knee_release" for e in orbit.events)
    assert any(_held(a.mode) for a in orbit.arcs)


@pytest.mark.parametrize("dE0", [0.0, 7.5, 15.0])
def test_after_any_switch_every_held_joint_is_within_its_bound(sticking, dE0):
    """The ankle's switch while the knee is held, at the held arc's states and E0 raised a
    little (so that holding both, or flipping the ankle, can ask more of the knee than its
    law gives): whatever the result, no joint stays held beyond its bound, where its
    release guard would start on the far side and never fire."""
    from hopleg_pin.config import replace_path
    system, run = sticking
    n = system.nq
    s = system_for(replace_path(system.params, "controller.E0",
                                system.params.controller.E0 + dE0))
    arc = next(a for a in run.arcs if _held(a.mode))
    sa, sk = arc.mode.state
    for y in arc.x[::max(1, len(arc.x) // 8)]:
        after = s._after_switch(y, arc.mode, (-sa, sk), (0, sk))
        for (_, _, bound, _), u in zip(s.holds(after), s.holding_torques(y, after)):
            assert abs(u) < bound(y[:n], y[n:])
