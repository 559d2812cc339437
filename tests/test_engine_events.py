"""Two guards that cross at the same instant (a sgn switch coinciding with lift-off, as at
K_v ~ 0.1 under the spin reading) are both handled or reported, never one dropped.

Toy: x' = 1, y' = 1 from (-1, -1): the guards "gx" (x = 0) and "gy" (y = 0) cross together
at t = 1. Mode "a" has both; "b" (after gx) has gy; "b_only" has no gy; "c" (after gy)
has gx. Before this was handled, the second guard started the new mode on its surface, was
disarmed and never fired.
"""

from __future__ import annotations

import numpy as np
import pytest

from hopleg_pin.hybrid.engine import Guard, RunStatus, Transition, run_hybrid
from toy_systems import ToyMode, ToySystem

ONES = np.ones(2)


def _rhs(x):
    return ONES.copy()


def _jac(x):
    return np.zeros((2, 2))


def _tr(name, i, target):
    e = np.eye(2)[i]
    return Transition(Guard(name, lambda x, i=i: x[i], +1, grad=lambda x, e=e: e),
                      target=lambda x, t=target: t)


def toy(second_mode_has_gy=True, order=("gx", "gy")):
    trs = {"gx": _tr("gx", 0, "b" if second_mode_has_gy else "b_only"),
           "gy": _tr("gy", 1, "c")}
    return ToySystem({
        "a": ToyMode("a", _rhs, _jac, tuple(trs[n] for n in order)),
        "b": ToyMode("b", _rhs, _jac, (_tr("gy", 1, "d"),)),
        "b_only": ToyMode("b_only", _rhs, _jac, ()),
        "c": ToyMode("c", _rhs, _jac, (_tr("gx", 0, "d"),)),
        "d": ToyMode("d", _rhs, _jac, ()),
    })


@pytest.mark.parametrize("variational", [False, True])
def test_both_coincident_guards_fire(variational):
    run = run_hybrid(toy(), "a", np.array([-1.0, -1.0]), t_max=3.0, variational=variational)
    assert run.status == RunStatus.TIME_LIMIT
    names = [e.name for e in run.events]
    assert names == ["gx", "gy"], names
    assert [a.mode for a in run.arcs] == ["a", "b", "d"]
    t1, t2 = (e.t for e in run.events)
    assert t1 == pytest.approx(1.0, abs=1e-12) and t2 == t1
    assert run.events[0].coincident == ("gy",)
    assert run.events[1].coincident == ()
    if variational:
        np.testing.assert_array_equal(run.arcs[1].phi, np.eye(2))   # zero-length arc


def test_the_transition_order_breaks_the_tie():
    run = run_hybrid(toy(order=("gy", "gx")), "a", np.array([-1.0, -1.0]), t_max=3.0)
    assert [e.name for e in run.events] == ["gy", "gx"]
    assert [a.mode for a in run.arcs] == ["a", "c", "d"]


def test_a_coincident_guard_the_new_mode_lacks_is_reported():
    run = run_hybrid(toy(second_mode_has_gy=False), "a", np.array([-1.0, -1.0]), t_max=3.0)
    assert [e.name for e in run.events] == ["gx"]
    assert run.events[0].coincident == ("gy",)
    assert run.arcs[-1].mode == "b_only"


def test_guards_crossing_apart_are_not_coincident():
    """gy crosses 1e-3 s after gx: it fires on its own, located, and is not listed."""
    run = run_hybrid(toy(), "a", np.array([-1.0, -1.001]), t_max=3.0)
    assert [e.name for e in run.events] == ["gx", "gy"]
    assert run.events[0].coincident == ()
    assert run.events[1].t - run.events[0].t == pytest.approx(1e-3, abs=1e-12)


def test_lazy_step_interpolant_equals_scipys_dense_output():
    """Steps without an event keep a lazily built interpolant: it equals scipy's dense
    output of that step (built later, after the solver has moved on)."""
    import math

    from scipy.integrate import DOP853

    from hopleg_pin.hybrid.engine import _lazy_state_dense_output

    def rhs(x):
        return np.array([x[1], -math.sin(x[0])])

    solver = DOP853(lambda t, y: rhs(y), 0.0, np.array([1.0, 0.0]), 5.0, rtol=1e-10,
                    atol=1e-10)
    pairs = []
    for _ in range(4):
        solver.step()
        pairs.append((_lazy_state_dense_output(solver, rhs, 2), solver.dense_output(),
                      solver.t_old, solver.t))
    for lazy, theirs, t0, t1 in pairs:
        assert (lazy.t_min, lazy.t_max) == (t0, t1)
        for t in np.linspace(t0, t1, 7):
            np.testing.assert_allclose(lazy(t), theirs(t), rtol=0, atol=1e-14)
