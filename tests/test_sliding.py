"""Filippov sliding of the sgn() ground law: with E > E0 the law acts like friction and a
joint can stick at zero velocity; the stuck mode holds it there with the torque it needs,
within the law's bound P_E (E - E0), and releases it when that bound is reached."""

from __future__ import annotations

import numpy as np
import pytest

from hopleg_pin import load_params, simulate
from hopleg_pin.config import replace_path
from hopleg_pin.leg.body.leg import Leg
from hopleg_pin.leg.hybrid.leg_system import LegHybridSystem, is_stance
from hopleg_pin.leg.cache import load_cache


@pytest.fixture(scope="module")
def sticking_run():
    # case A's orbit with E0 lowered to 600 J: the stances start near E = 1000 J > E0, so
    # the law brakes like friction and the joints stick (three stuck arcs in three hops),
    # with the ground pushing throughout (>= 2.5 kN). (The run used before, case A from
    # rest with the wheel's spin in Pi_A, stuck in a stance after a 42 kJ impact whose
    # switches made the ground pull by up to 68 kN; a switch into a pulling stance is now
    # a lift-off, tests/test_liftoff_at_switch.py, and that stance ends at once.)
    p = replace_path(load_params().case("A"), "control.E0", 600.0)
    res = simulate(p, hops=3, x0=np.array(load_cache()["A"]["touchdown_state"]))
    stuck = [a for a in res.run.arcs if is_stance(a.mode) and 0 in a.mode[1:]]
    assert stuck, "this run is meant to stick"
    system = LegHybridSystem(Leg(res.params))
    assert min(system.contact_force(x, a.mode)[1] for a in stuck for x in a.x) > 0.0
    return res, stuck


def test_run_goes_on_through_the_sliding_mode(sticking_run):
    """The run completes its three hops, and every stuck arc ends in a release into a
    moving joint (the run does not end in, or fall from, the sliding mode)."""
    res, stuck = sticking_run
    assert res.status.value == "completed", (res.status, res.message)
    assert len(res.hops) == 3
    events = res.run.events
    releases = [e for e in events if e.name.startswith("release_")]
    assert releases, "no joint was released"
    for arc in stuck:
        # the event that ends the stuck arc (at its last instant, leaving its mode)
        end = next(e for e in events if e.t == arc.t[-1] and e.mode_before == arc.mode)
        assert end.name.startswith("release_"), (arc.mode, end.name)
        assert end.mode_after[1:].count(0) < arc.mode[1:].count(0), end.mode_after


def test_stuck_joint_stays_still_within_the_bound(sticking_run):
    res, stuck = sticking_run
    system = LegHybridSystem(Leg(res.params))
    for arc in stuck:
        _, s12, s23 = arc.mode
        idx = [i for i, s_ in ((9, s12), (10, s23)) if s_ == 0]
        assert np.max(np.abs(arc.x[:, idx])) < 1e-6
        for x in arc.x:
            u = np.abs(system.stuck_torques(x, s12, s23))
            assert np.all(u <= system.friction_bound(x) + 1e-6)


def test_release_happens_at_the_bound(sticking_run):
    res, _ = sticking_run
    system = LegHybridSystem(Leg(res.params))
    releases = [e for e in res.run.events if e.name.startswith("release_")]
    assert releases, "no release to check"
    for ev in releases:
        _, s12, s23 = ev.mode_before
        u = np.abs(system.stuck_torques(ev.x_minus, s12, s23))
        assert np.min(np.abs(u - system.friction_bound(ev.x_minus))) < 1e-6
