"""The tuner on toy problems with known answers (no leg), its CSV resume, the cost and
constraint parsing, and the stable-width measure; one slow run on case A."""

from __future__ import annotations

import csv
import json
import math
from types import SimpleNamespace

import numpy as np
import pytest

from hopleg_pin.errors import InputError
from hopleg_pin.studies.costs import (Constraint, Cost, Term, cost_of_transport, parse_constraints,
                                      parse_cost)
from hopleg_pin.studies.tuning import (EvalStatus, Evaluation, EvaluationStore, Objective,
                                       TuneStatus, minimise, non_dominated, pareto_scan,
                                       stability_limits, stable_width)

NAMES = ("f", "s", "spectral_radius")


class Toy:
    """f = (x - 2)^2 + (y - 1)^2, s = x + y, a 'radius' 0.5; no orbit where x > x_fail.
    Minimum of f subject to s <= 2 on [0, 3]^2: (1.5, 0.5), f = 0.5."""

    value_names = NAMES

    def __init__(self, x_fail=math.inf):
        self.x_fail = x_fail
        self.calls = 0

    def __call__(self, x, grad, history):
        self.calls += 1
        x, y = x
        if x > self.x_fail:
            return Evaluation(len(history), (x, y), EvalStatus.LOST, message="no orbit")
        v = dict(f=(x - 2) ** 2 + (y - 1) ** 2, s=x + y, spectral_radius=0.5)
        g = dict(f=(2 * (x - 2), 2 * (y - 1)), s=(1.0, 1.0), spectral_radius=(0.0, 0.0)) \
            if grad else None
        # the message tells which history the evaluation saw (an orbit's warm start)
        return Evaluation(len(history), (x, y), EvalStatus.OK, v, g,
                          touchdown_state=tuple(np.zeros(12)),
                          message=f"saw {len(history)}")


def toy_objective():
    return Objective(Cost((Term("f", 1.0),)), (Constraint("s<=2", "s", 2.0, -1.0),))


@pytest.mark.parametrize("method", ["slsqp", "cobyla", "nelder-mead"])
def test_known_constrained_optimum(method):
    ev = Toy()
    res = minimise(ev, toy_objective(), [0.5, 0.5], [0, 0], [3, 3], method=method,
                   budget=200)
    assert res.best is not None
    tol = 1e-4 if method == "slsqp" else 3e-2
    assert np.allclose(res.best.x, (1.5, 0.5), atol=tol), res.best.x
    assert res.best.values["s"] <= 2.0 + 1e-9          # never reports an infeasible best
    assert res.evaluations == ev.calls                   # every call counted once
    if method == "slsqp":
        assert res.status is TuneStatus.CONVERGED


@pytest.mark.parametrize("method", ["slsqp", "nelder-mead"])
def test_bounds_respected_and_failures_survived(tmp_path, method):
    # the unconstrained optimum (2, 1) lies in the failing region x > 1.8 and outside the
    # bound y <= 0.8; the best on the allowed set is (1.8, 0.8), f = 0.08
    ev = Toy(x_fail=1.8)
    obj = Objective(Cost((Term("f", 1.0),)), ())
    store = EvaluationStore(tmp_path, dict(evaluator="toy"), ("a", "b"), NAMES)
    hist = store.open()
    res = minimise(ev, obj, [0.2, 0.2], [0, 0], [3, 0.8], method=method, budget=60,
                   history=hist, store=store, paths=("a", "b"))
    assert res.best is not None and res.best.ok
    for e in res.trace:
        assert 0 <= e.x[0] <= 3 and 0 <= e.x[1] <= 0.8
    assert res.best.x[0] <= 1.8 and res.best.x[1] <= 0.8
    assert any(e.status is EvalStatus.LOST for e in res.trace)   # it did hit the wall
    if method == "nelder-mead":
        assert res.best.values["f"] < 0.085
    else:
        # SLSQP has no gradient at a lost point: it stops at the wall it ran into
        # (docs/tuning.md), after improving on the start
        assert res.best.values["f"] < 0.7 < obj.value(res.baseline)
    # every evaluation is in the CSV; the same run again is served from it
    ev2 = Toy(x_fail=1.8)
    hist2 = EvaluationStore(tmp_path, dict(evaluator="toy"), ("a", "b"), NAMES).open()
    assert len(hist2) == res.evaluations
    res2 = minimise(ev2, obj, [0.2, 0.2], [0, 0], [3, 0.8], method=method, budget=60,
                    history=hist2, store=store, paths=("a", "b"))
    assert ev2.calls == 0 and res2.new_evaluations == 0
    assert res2.best.x == res.best.x
    # another problem in the same directory is refused
    with pytest.raises(InputError, match="another problem"):
        EvaluationStore(tmp_path, dict(evaluator="other"), ("a", "b"), NAMES).open()


def test_budget_and_constraint_respected():
    ev = Toy()
    res = minimise(ev, toy_objective(), [0.5, 0.5], [0, 0], [3, 3], method="cobyla",
                   budget=5)
    assert res.status is TuneStatus.BUDGET_EXHAUSTED and ev.calls == 5
    assert res.best is None or res.best.values["s"] <= 2.0


def test_baseline_failure_is_a_status():
    res = minimise(Toy(x_fail=0.0), toy_objective(), [0.5, 0.5], [0, 0], [3, 3])
    assert res.status is TuneStatus.BASELINE_FAILED and res.best is None


class Toy1:
    """f1 = x^2, f2 = (x - 1)^2 over x in [-1, 2]: the front is x in [0, 1]."""

    value_names = ("f1", "f2", "spectral_radius")

    def __call__(self, x, grad, history):
        x = x[0]
        return Evaluation(len(history), (x,), EvalStatus.OK,
                          dict(f1=x * x, f2=(x - 1) ** 2, spectral_radius=0.1),
                          dict(f1=(2 * x,), f2=(2 * (x - 1),), spectral_radius=(0.0,)),
                          message=f"saw {len(history)}")


def test_pareto_of_a_toy():
    c1, c2 = Cost((Term("f1", 1.0),)), Cost((Term("f2", 1.0),))
    res = pareto_scan(Toy1(), (c1, c2), (), [1.5], [-1], [2], n_eps=6, budget_per_run=30)
    xs = sorted(e.x[0] for e in res.front)
    assert len(xs) >= 8
    assert xs[0] > -1e-6 and xs[-1] < 1 + 1e-6
    assert non_dominated([(0, 1), (1, 0), (1, 1), (0.5, 0.5)]) == [0, 3, 1]


# --------------------------------------------------------------------------- workers
def _csv_rows(d):
    return (d / "evaluations.csv").read_text().splitlines()


@pytest.fixture(scope="module")
def pool2():
    """Two spawned worker processes, started once for the tests below (no orbit solved)."""
    from hopleg_pin.studies.parallel import PoolRunner
    with PoolRunner(2) as pool:
        yield pool


def test_pattern_search_finds_the_constrained_optimum():
    res = minimise(Toy(), toy_objective(), [0.5, 0.5], [0, 0], [3, 3], method="pattern",
                   budget=200)
    assert res.status is TuneStatus.CONVERGED
    assert np.allclose(res.best.x, (1.5, 0.5), atol=3 * 3e-3), res.best.x
    assert res.best.values["s"] <= 2.0


@pytest.mark.parametrize("method", ["pattern", "nelder-mead"])
def test_two_workers_give_the_serial_run(tmp_path, method, pool2):
    """The same evaluations, in the same order, from the same histories (the toy's
    message records the history each evaluation saw), and the same CSV, row by row."""

    def run(d, runner, budget):
        store = EvaluationStore(d, dict(evaluator="toy"), ("a", "b"), NAMES)
        return minimise(Toy(), toy_objective(), [0.5, 0.5], [0, 0], [3, 3], method=method,
                        budget=budget, history=store.open(), store=store, paths=("a", "b"),
                        runner=runner)

    serial = run(tmp_path / "serial", None, 30)
    par = run(tmp_path / "pool", pool2, 30)
    # an interrupted run (here: a budget cut in the middle of a poll) resumes from its
    # CSV: whole rows only, and the same points as the uninterrupted run
    run(tmp_path / "cut", pool2, 11)
    cut = _csv_rows(tmp_path / "cut")
    assert len(cut) == 1 + 11
    resumed = run(tmp_path / "cut", pool2, 30)
    assert [e.x for e in par.trace] == [e.x for e in serial.trace]
    assert [e.message for e in par.trace] == [e.message for e in serial.trace]
    assert par.best.x == serial.best.x and par.status is serial.status
    assert _csv_rows(tmp_path / "pool") == _csv_rows(tmp_path / "serial")
    assert resumed.new_evaluations == 30 - 11
    assert [e.x for e in resumed.trace] == [e.x for e in serial.trace]
    assert _csv_rows(tmp_path / "cut")[:12] == cut


def test_pareto_runs_as_tasks_give_the_serial_front(tmp_path, pool2):
    c1, c2 = Cost((Term("f1", 1.0),)), Cost((Term("f2", 1.0),))

    def scan(d, runner):
        store = EvaluationStore(d, dict(evaluator="toy1"), ("x",), Toy1.value_names)
        return pareto_scan(Toy1(), (c1, c2), (), [1.5], [-1], [2], n_eps=4,
                           budget_per_run=6, method="slsqp", store=store, paths=("x",),
                           runner=runner)

    serial = scan(tmp_path / "serial", None)
    par = scan(tmp_path / "pool", pool2)
    assert [(e.x, e.message) for e in par.front] == [(e.x, e.message) for e in serial.front]
    assert len(serial.front) >= 6 and serial.evaluations == par.evaluations
    assert _csv_rows(tmp_path / "pool") == _csv_rows(tmp_path / "serial")
    names = sorted(p.name for p in (tmp_path / "pool" / "runs").iterdir())
    assert names == ["end_1", "end_2", "eps_01", "eps_02", "eps_03", "eps_04"]
    # the merged CSV holds every run's rows; a rerun is served from the runs' stores
    assert len(_csv_rows(tmp_path / "pool")) == 1 + serial.evaluations
    again = scan(tmp_path / "serial", None)
    assert sum(r.new_evaluations for r in again.runs) == 0
    assert [e.x for e in again.front] == [e.x for e in serial.front]


def test_cost_and_constraint_parsing():
    known = ("mean_velocity", "cmske_ratio", "spectral_radius", "apex_height",
             "min_ankle_height", "friction_needed")
    c = parse_cost("speed=-1,cmske_ratio=10", known)
    v = dict(mean_velocity=1.5, cmske_ratio=0.02, apex_height=0.7)
    assert c(v) == pytest.approx(-1.5 + 0.2)
    assert parse_cost("speed", known)(v) == -1.5          # maximised by default
    assert parse_cost("apex_height@0.6", known)(v) == pytest.approx(0.01)
    g = c.gradient(v, dict(mean_velocity=np.array([1.0, 2.0]),
                           cmske_ratio=np.array([0.1, 0.0])))
    assert np.allclose(g, [-1 + 1.0, -2.0])
    with pytest.raises(InputError, match="unknown term"):
        parse_cost("speeed", known)
    with pytest.raises(InputError, match="target"):
        parse_cost("apex_height", known)
    cons = parse_constraints(["stable", "feasible", "speed>=1.0", "friction_needed<=0.6"],
                             known)
    vals = dict(spectral_radius=0.96, min_ankle_height=0.01, mean_velocity=1.2,
                friction_needed=0.7)
    g = [k(vals) for k in cons]
    assert g == pytest.approx([0.95 - 0.96, 0.01, 0.2, 0.6 - 0.7])
    # an unstable orbit is infeasible even without the stable constraint
    (only,) = parse_constraints([], known)
    assert only(dict(spectral_radius=1.01)) < 0
    with pytest.raises(InputError, match="cannot read"):
        parse_constraints(["speed>1"], known)
    assert cost_of_transport(100.0, 10.0, 10.0, 2.0, 0.5) == pytest.approx(1.0)
    assert cost_of_transport(100.0, 10.0, 10.0, 0.0, 0.5) == math.inf


def _pt(k, r, v):
    return SimpleNamespace(value=k, spectral_radius=r, indicators=dict(mean_velocity=v))


def test_stable_width_interpolates_both_limits():
    # radius crosses 1 at 0.75 (0.9 -> 1.1 over [0.7, 0.8]); v crosses 0 at 0.05
    pts = [_pt(0.0, 0.8, -0.1), _pt(0.1, 0.8, 0.1), _pt(0.7, 0.9, 1.0), _pt(0.8, 1.1, 1.2),
           _pt(1.0, 1.2, 1.5), _pt(1.1, 0.9, 1.6), _pt(1.2, 0.9, 1.7)]
    w, pieces = stable_width(pts)
    assert pieces[0] == pytest.approx((0.05, 0.75))
    assert pieces[1] == pytest.approx((1.0 + 0.1 * 2 / 3, 1.2))
    assert w == pytest.approx(0.7 + 0.2 - 0.1 * 2 / 3)
    # a located stability limit inside an interval replaces the linear crossing there
    limits = stability_limits([dict(value=0.7612345, type="neimark_sacker", located=True),
                               dict(value=0.85, type="branch_fold", located=True),
                               dict(value=1.07, type="fold", located=False)])
    assert limits == (0.7612345,)
    w, pieces = stable_width(pts, limits=limits)
    assert pieces[0] == pytest.approx((0.05, 0.7612345))
    assert pieces[1] == pytest.approx((1.0 + 0.1 * 2 / 3, 1.2))


def test_evaluators_travel_to_workers():
    """An evaluator pickles (for a worker process) with its parameters; its progress
    callback stays behind."""
    import pickle

    from hopleg_pin.leg.params import load_params
    from hopleg_pin.studies.tuning import OrbitEvaluator, StableWidthEvaluator
    p = load_params()
    for cls in (OrbitEvaluator, StableWidthEvaluator):
        ev = cls(p, ("control.P",), np.arange(12.0), np.ones(1), progress=lambda m: None)
        back = pickle.loads(pickle.dumps(ev))
        assert back.params == p and back.paths == ev.paths
        assert np.array_equal(back.start_state, ev.start_state)
        assert back.meta() == ev.meta()


# --------------------------------------------------------------------------- the command
def hopleg(*args):
    import subprocess
    import sys
    return subprocess.run([sys.executable, "-m", "hopleg_pin.cli", *args], capture_output=True,
                          text=True, timeout=900)


@pytest.mark.parametrize("args, message", [
    (["--cost", "cmske_ratio", "--vary", "control.PPi"], "did you mean 'control.P_Pi'"),
    (["--cost", "speeed", "--vary", "control.Kv"], "unknown term 'speeed'"),
    (["--cost", "speed", "--vary", "control.Kv", "--bounds", "control.P=500:1500"],
     "not varied"),
    (["--cost", "speed", "--vary", "control.P", "--bounds", "control.P=1000:1500"],
     "start value 950 is outside"),
    (["--cost", "speed", "--vary", "control.Kv", "--constraint", "speed>1"], "cannot read"),
    (["--cost", "stable_kv_width", "--vary", "control.D", "--method", "slsqp"],
     "no gradient"),
])
def test_tune_input_errors_are_one_line(args, message, capsys):
    # in-process (the errors come before any orbit is solved); the exit-status path of the
    # installed command is the one tests/test_cli.py runs as a subprocess
    from hopleg_pin.cli import main
    assert main(["tune", "--case", "A", *args]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


def test_orbit_sensitivity_name_error(capsys):
    from hopleg_pin.cli import main
    assert main(["orbit", "--case", "A", "--sensitivity", "control.Kv,control.PPi"]) == 2
    assert "did you mean 'control.P_Pi'" in capsys.readouterr().err


@pytest.mark.slow
def test_tune_command_json_and_resume(tmp_path):
    """Three COBYLA evaluations on case A: the JSON interface, every evaluation in the CSV,
    and the same command again served from it (no new evaluation)."""
    args = ["tune", "--case", "A", "--cost", "cmske_ratio", "--vary", "control.Kv",
            "--constraint", "stable", "--method", "cobyla", "--budget", "3", "--json",
            "--out", str(tmp_path)]
    r = hopleg(*args)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["evaluations"] == 3 and d["new_evaluations"] == 3
    assert d["status"] == "budget_exhausted"
    for key in ("baseline", "best"):
        e = d[key]
        for k in ("cost", "stable", "spectral_radius", "parameters", "mean_velocity",
                  "cmske_ratio", "min_ankle_height"):
            assert k in e, (key, k)
    base, best = d["baseline"], d["best"]
    assert base["spectral_radius"] == pytest.approx(0.7470, abs=1e-4)
    assert base["parameters"] == {"control.Kv": 0.4}
    rows = list(csv.DictReader((tmp_path / "evaluations.csv").open()))
    assert len(rows) == 3 and all(r_["status"] == "ok" for r_ in rows)
    # the search improved on the baseline (strictly: A's T_c/T falls as K_v decreases from
    # 0.4, and COBYLA's first steps go both ways from it), and the best is the least cost
    # evaluated
    assert best["index"] != 0 and best["parameters"] != base["parameters"]
    assert best["cost"] < base["cost"] and best["feasible"]
    assert best["cost"] == min(float(r_["cost"]) for r_ in rows if r_["feasible"] == "1")
    assert d["improvement"]["cost"] == pytest.approx(best["cost"] - base["cost"], rel=1e-12)
    # each reported orbit is an orbit at its reported gains, with the reported cost: one hop
    # simulated from its touchdown state returns to that state (to 1e-8; Newton converged
    # it to a scaled residual of 1e-9, and it returns to ~5e-10) and has that T_c/T (the
    # same integration of the same state: to round-off, 1e-12 relative)
    from hopleg_pin.api import simulate
    for e in (base, best):
        x0 = np.array(e["touchdown_state"])
        sim = simulate(case="A", set=e["parameters"], x0=x0, hops=1)
        assert sim.status.value == "completed" and len(sim.hops) == 1
        again = [ev.x_minus for ev in sim.run.events if ev.name == "touchdown"][-1]
        np.testing.assert_allclose(again[1:], x0[1:], rtol=0, atol=1e-8)   # x_A moves on
        assert sim.hops[0].cmske_ratio == pytest.approx(e["cost"], rel=1e-12)
        assert e["cost"] == pytest.approx(e["cmske_ratio"], rel=1e-15)     # cost = T_c/T
    # the same command again: served from the CSV, the same evaluations in the same order
    r2 = hopleg(*args)
    d2 = json.loads(r2.stdout)
    assert d2["new_evaluations"] == 0 and d2["best"] == best
    assert d2["history"] == d["history"] and d2["baseline"] == base
