"""Stick-slip event detection in the engine (issue 12, item 2): a guard that starts an arc on
its surface (disarmed) and crosses back within the integrator's first step is located, not
mistaken for a Filippov sliding mode; a genuine Filippov sliding is still reported.

Toy with a known answer: a unit-mass block on the ground, Coulomb friction force c = 1 N,
pulled by the ramp force F(t) = -F0 + k t (F0 = 3 N, k = 8 N/s); state [x, v, t]. Started
sliding forward with v0 chosen so that it stops at t1 = (2 - d) / 8, where the pull is
F(t1) = -1 - d, just outside the cone: it slides back with v' = -d + k (t - t1), which stops
it again at t2 = t1 + 2 d / k (a backward excursion of d / 4 s); there F(t2) is inside the
cone and it sticks until F = +1 N at t3 = 0.5 s, then slides forward, v = 4 (t - 0.5)^2.
With steps of up to 0.05 s DOP853 steps far past the excursion (2.5e-4 s at d = 1e-3).

The leg: case B at mu = 1 (before this fix the run ended with status ``sliding`` 0.8 ms
after the touchdown): the toe slides forward, back, sticks, slips again before lift-off.
"""

from __future__ import annotations

import numpy as np
import pytest

from hopleg_pin.hybrid.engine import Guard, RunStatus, Transition, run_hybrid
from toy_systems import ToyMode, ToySystem

C, F0, K = 1.0, 3.0, 8.0


def _force(x):
    return -F0 + K * x[2]


def _jac(dv_dt):
    return lambda x: np.array([[0.0, 1.0, 0.0], [0.0, 0.0, dv_dt], [0.0, 0.0, 0.0]])


def _after_stick(x):
    f = _force(x)
    if abs(f) <= C:
        return "stuck"
    return "fwd" if f > 0 else "back"


def block() -> ToySystem:
    stick_fwd = Transition(Guard("stick", lambda x: x[1], -1), target=_after_stick)
    stick_back = Transition(Guard("stick", lambda x: x[1], +1), target=_after_stick)
    slip = Transition(Guard("slip", lambda x: C - abs(_force(x)), -1),
                      target=lambda x: "fwd" if _force(x) > 0 else "back")
    return ToySystem({
        "fwd": ToyMode("fwd", lambda x: np.array([x[1], _force(x) - C, 1.0]), _jac(K),
                       (stick_fwd,)),
        "back": ToyMode("back", lambda x: np.array([x[1], _force(x) + C, 1.0]), _jac(K),
                        (stick_back,)),
        "stuck": ToyMode("stuck", lambda x: np.array([0.0, 0.0, 1.0]), _jac(0.0), (slip,)),
    })


@pytest.mark.parametrize("variational", [False, True])
@pytest.mark.parametrize("d", [1e-3, 0.3])
def test_block_slides_back_briefly_then_sticks_then_slides_forward(d, variational):
    t1 = (2.0 - d) / 8.0
    v0 = 4.0 * t1 - 4.0 * t1 ** 2            # v(t1) = 0 under v' = -4 + 8 t
    # steps of up to 0.05 s (an exact polynomial motion would let DOP853 step over the
    # whole run): still 200 times the backward excursion at d = 1e-3
    run = run_hybrid(block(), "fwd", np.array([0.0, v0, 0.0]), t_max=0.8,
                     variational=variational, max_step=0.05)
    assert run.status == RunStatus.TIME_LIMIT, run.message
    assert [(e.name, e.mode_after) for e in run.events] == [
        ("stick", "back"), ("stick", "stuck"), ("slip", "fwd")]
    t_ev = [e.t for e in run.events]
    assert t_ev == pytest.approx([t1, t1 + 2.0 * d / K, 0.5], abs=1e-10)
    # the backward excursion: v = -d^2 / (2 k) at its middle (from the dense output: at
    # d = 1e-3 the arc may be a single step whose two ends both sit on v = 0)
    back = run.arcs[1]
    t_mid = t1 + d / K
    assert back.mode == "back"
    assert back.sample(np.array([t_mid]), 3)[0, 1] == pytest.approx(-d ** 2 / (2.0 * K),
                                                                     rel=1e-6, abs=1e-12)
    x1 = v0 * t1 - 2.0 * t1 ** 2 + 4.0 / 3.0 * t1 ** 3
    x_end = x1 - d ** 3 / 96.0 + 4.0 / 3.0 * 0.3 ** 3
    xf = run.arcs[-1].x[-1]
    assert xf[1] == pytest.approx(0.36, abs=1e-9)
    assert xf[0] == pytest.approx(x_end, abs=1e-9)


def test_a_genuine_filippov_sliding_is_still_reported():
    """v' = -1 for v > 0 and +1 for v < 0: at v = 0 each side sends the state back across."""
    down = Transition(Guard("v", lambda x: x[1], -1), target=lambda x: "below")
    up = Transition(Guard("v", lambda x: x[1], +1), target=lambda x: "above")
    sys_ = ToySystem({
        "above": ToyMode("above", lambda x: np.array([x[1], -1.0]),
                         lambda x: np.array([[0.0, 1.0], [0.0, 0.0]]), (down,)),
        "below": ToyMode("below", lambda x: np.array([x[1], 1.0]),
                         lambda x: np.array([[0.0, 1.0], [0.0, 0.0]]), (up,)),
    })
    run = run_hybrid(sys_, "above", np.array([0.0, 0.5]), t_max=2.0)
    assert run.status == RunStatus.SLIDING
    assert [e.name for e in run.events] == ["v"] and run.events[0].t == pytest.approx(0.5)
    assert "re-crossed" in run.message


def test_case_b_stick_slip_stick_to_the_end_of_the_hop():
    from hopleg_pin import load_params, replace_path
    from hopleg_pin.leg.hybrid.simulate import simulate
    from hopleg_pin.leg.hybrid.slip import is_sliding
    from hopleg_pin.leg.cache import load_cache
    p = replace_path(load_params().case("B"), "contact.friction", 1.0)
    sim = simulate(p, hops=1, x0=np.array(load_cache()["B"]["touchdown_state"]))
    assert sim.status == RunStatus.COMPLETED, sim.message
    ev = [e for e in sim.run.events if e.name in ("touchdown", "stick", "slip", "liftoff")]
    assert [e.name for e in ev] == ["touchdown", "stick", "stick", "slip", "liftoff",
                                    "touchdown"]       # the hop ends at the next touchdown
    td, rev, stick, slip, lo, _ = ev
    assert is_sliding(td.mode_after) and td.mode_after[4] == 1          # slides forward
    assert is_sliding(rev.mode_after) and rev.mode_after[4] == -1       # then back
    assert not is_sliding(stick.mode_after)                             # then sticks
    assert is_sliding(slip.mode_after)
    # the backward slide lasts about 2 ms (resolved inside what was one integrator step)
    assert 1e-3 < stick.t - rev.t < 4e-3
    for e in (rev, stick):
        assert abs(e.x_minus[6]) < 1e-9            # the toe's velocity is zero at a stick
    h = sim.hops[0]
    assert h.impact_slipped and h.slip_time > 0.0


def test_painleve_inconsistency_is_detected_at_its_threshold():
    """The sliding toe's normal compliance is G_nn - sigma mu G_nt (G: the toe's block of
    M^-1); above mu* = G_nn / |G_nt| the slide with sigma G_nt > 0 has none (Painleve's
    paradox): the mode raises ModeInconsistent, the run's status is ``inconsistent``."""
    import pinocchio as pin
    from hopleg_pin import load_params, replace_path
    from hopleg_pin.leg.body.coords import state_to_pin
    from hopleg_pin.leg.body.leg import Leg
    from hopleg_pin.hybrid.engine import ModeInconsistent
    from hopleg_pin.leg.hybrid.leg_system import LegHybridSystem
    from hopleg_pin.leg.cache import load_cache
    x = np.array(load_cache()["B"]["touchdown_state"])
    base = LegHybridSystem(Leg(replace_path(load_params().case("B"), "contact.friction", 1.0)))
    qp, _ = state_to_pin(x)
    M = pin.crba(base.model, base.model.createData(), qp)
    G = np.linalg.inv(np.triu(M) + np.triu(M, 1).T)[:2, :2]
    n, t = base.slip.n, base.slip.t
    gnn, gnt = n @ G @ n, n @ G @ t
    mu_star = gnn / abs(gnt)
    assert 1.5 < mu_star < 10.0              # a leg's toe: reachable by a high mu
    bad = int(np.sign(gnt))                  # the slide direction that loses its compliance
    for mu, raises in ((0.98 * mu_star, False), (1.02 * mu_star, True)):
        s = LegHybridSystem(Leg(replace_path(load_params().case("B"), "contact.friction", mu)))
        key = s.slip.key(-1, 1, bad)
        s.slip.solve(x, s.slip.key(-1, 1, -bad))     # the other direction is always fine
        if raises:
            with pytest.raises(ModeInconsistent, match="Painleve"):
                s.slip.solve(x, key)
            run = run_hybrid(s, key, x, t_max=0.01)
            assert run.status == RunStatus.INCONSISTENT and "Painleve" in run.message
        else:
            a, Fn, Ft = s.slip.solve(x, key)
            assert Ft == pytest.approx(-bad * mu * Fn)
