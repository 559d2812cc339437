"""``hopleg tune``: minimise a cost of the periodic orbit over control parameters, with its
stability as a constraint; or the Pareto front of two costs (``--pareto``)."""

from __future__ import annotations

import csv
import io
import json
import math
import re

from .common import (CliError, add_common, interrupted, jsonable, out_dir, params_from_args,
                     say, write_atomic)

__all__ = ["add_parser", "run"]

_ROWS = (("spectral radius", "spectral_radius", 1, "", "{:.4f}"),
         ("mean velocity v", "mean_velocity", 1, "m/s", "{:+.4f}"),
         ("T_c / T", "cmske_ratio", 100, "%", "{:.3f}"),
         ("CMSKE T_c", "cmske", 1, "J", "{:.3f}"),
         ("cost of transport", "cost_of_transport", 1, "", "{:.4f}"),
         ("period", "period", 1, "s", "{:.4f}"),
         ("step length", "step_length", 1, "m", "{:.4f}"),
         ("energy lost at impact", "energy_lost_at_impact", 1, "J", "{:.4f}"),
         ("flight fraction", "flight_fraction", 1, "", "{:.4f}"),
         ("apex height z_A", "apex_height", 1, "m", "{:.4f}"),
         ("min ankle height z_B", "min_ankle_height", 1, "m", "{:+.5f}"),
         ("friction needed", "friction_needed", 1, "", "{:.4f}"),
         ("stable K_v width", "stable_kv_width", 1, "m", "{:.4f}"),
         ("  widest piece from", "stable_kv_lo", 1, "m", "{:.4f}"),
         ("  to", "stable_kv_hi", 1, "m", "{:.4f}"))


def add_parser(sub) -> None:
    sp = sub.add_parser("tune", help="tune control gains: minimise a cost of the orbit under "
                                     "stability (and other) constraints, or a Pareto front")
    add_common(sp)
    g = sp.add_mutually_exclusive_group(required=True)
    g.add_argument("--cost", metavar="SPEC",
                   help="cost to minimise: speed (maximised), cmske, cmske_ratio, "
                        "spectral_radius, cost_of_transport, apex_height@TARGET, "
                        "friction_needed, stable_kv_width (maximised), any indicator, or a "
                        "weighted sum such as speed=-1,cmske_ratio=10 (docs/tuning.md)")
    g.add_argument("--pareto", metavar="C1,C2",
                   help="the front of two costs, e.g. speed,cmske_ratio (epsilon-constraint "
                        "scan: minimise C1 subject to C2 <= eps)")
    sp.add_argument("--vary", required=True, metavar="P1,P2",
                    help="parameter paths to tune, e.g. control.Kv,control.P_Pi")
    sp.add_argument("--bounds", action="append", metavar="PATH=LO:HI",
                    help="bounds of a varied parameter (default: [v/2, 2v], K_v +- 0.5); "
                         "repeatable")
    sp.add_argument("--constraint", action="append", metavar="C",
                    help="stable (radius <= 0.95), stable=MARGIN, feasible (min z_B > 0), "
                         "NAME>=V, NAME<=V; repeatable. A radius >= 1 is always infeasible")
    sp.add_argument("--budget", type=int, default=100,
                    help="evaluations (orbit solves; sweeps for stable_kv_width) allowed "
                         "(default 100; per run of the scan with --pareto)")
    sp.add_argument("--method", default=None,
                    choices=("slsqp", "cobyla", "nelder-mead", "pattern"),
                    help="slsqp (gradients from the orbit sensitivities; the default), "
                         "cobyla, nelder-mead (the default for stable_kv_width) or pattern "
                         "(derivative-free; pattern polls 2n points at once, in parallel "
                         "with --workers)")
    sp.add_argument("--pareto-points", type=int, default=15, metavar="N",
                    help="epsilon values between the two ends of the front (default 15)")
    sp.add_argument("--pareto-total", type=int, default=None, metavar="N",
                    help="start eps run k only if the evaluations before the eps stage "
                         "plus k runs of --budget stay below N")
    sp.add_argument("--kv-range", default="0:1.4:0.2", metavar="LO:HI:STEP",
                    help="K_v sweep of the stable_kv_width cost (default 0:1.4:0.2, m; "
                         "coarse, as its stability limits are located on the branch to "
                         "~1e-6 whatever the step)")
    sp.add_argument("--out", metavar="DIR",
                    help="write evaluations.csv (one row per evaluation, as made), "
                         "history.csv, result.json (and pareto.csv); rerunning the same "
                         "command into DIR resumes it")
    par = sp.add_mutually_exclusive_group()
    par.add_argument("--workers", type=int, default=1, metavar="N",
                     help="worker processes for the independent evaluations (a pattern "
                          "poll, the Nelder-Mead simplex, the runs of a Pareto stage); "
                          "default 1: this process. The results do not depend on N")
    par.add_argument("--scheduler", metavar="ADDR",
                     help="run them on a dask.distributed cluster: tcp://HOST:PORT of a "
                          "running scheduler, or 'local' (a LocalCluster of --workers "
                          "processes)")
    sp.set_defaults(func=run)


def _bounds(specs, paths, x0):
    from ..studies.tuning import default_bounds
    lo, hi = zip(*(default_bounds(v, p) for p, v in zip(paths, x0)))
    lo, hi = list(lo), list(hi)
    for item in specs or []:
        m = re.match(r"^\s*([\w.]+)\s*=\s*([^:]+):(.+)$", item)
        if not m:
            raise CliError(f"--bounds {item!r}: expected PATH=LO:HI, e.g. control.P=500:1500")
        path, a, b = m.groups()
        if path not in paths:
            raise CliError(f"--bounds {item!r}: {path} is not varied; allowed: one of "
                           f"{', '.join(paths)}")
        try:
            a, b = float(a), float(b)
        except ValueError:
            raise CliError(f"--bounds {item!r}: LO and HI must be numbers") from None
        i = paths.index(path)
        if not (math.isfinite(a) and math.isfinite(b) and a < b):
            raise CliError(f"--bounds {item!r}: allowed: finite LO < HI")
        if not a <= x0[i] <= b:
            raise CliError(f"--bounds {item!r}: the start value {x0[i]:g} is outside; "
                           f"allowed: LO <= {x0[i]:g} <= HI")
        lo[i], hi[i] = a, b
    return lo, hi


def _kv_range(text):
    try:
        lo, hi, step = (float(v) for v in text.split(":"))
    except ValueError:
        raise CliError(f"--kv-range {text!r}: expected LO:HI:STEP, e.g. 0:1.4:0.2") from None
    if not (lo < hi and step > 0):
        raise CliError(f"--kv-range {text!r}: allowed: LO < HI and STEP > 0")
    return lo, hi, step


def checked_options(args, p):
    """(paths, x0, lo, hi, costs_text) of the options, checked before any work (the leg's
    and a robot's tune alike)."""
    from ..config import replace_path
    from ..studies.sensitivity import check_path
    paths = [s.strip() for s in args.vary.split(",") if s.strip()]
    if not paths or len(set(paths)) != len(paths):
        raise CliError(f"--vary {args.vary!r}: allowed: distinct dotted paths, e.g. "
                       f"control.Kv,control.P_Pi")
    x0 = [check_path(p, path) for path in paths]
    lo, hi = _bounds(args.bounds, paths, x0)
    for path, a, b in zip(paths, lo, hi):
        replace_path(p, path, a)   # the bounds must be valid values of the field
        replace_path(p, path, b)
    if args.budget < 1:
        raise CliError(f"--budget {args.budget}: allowed: >= 1")
    costs_text = args.pareto.split(",") if args.pareto else [args.cost]
    if args.pareto and len(costs_text) != 2:
        raise CliError(f"--pareto {args.pareto!r}: allowed: two costs, e.g. speed,cmske_ratio")
    if args.workers < 1:
        raise CliError(f"--workers {args.workers}: allowed: an integer >= 1")
    return paths, x0, lo, hi, costs_text


def run(args) -> int:
    from ..studies.parallel import make_runner
    from . import robot
    if robot.is_robot(args):   # a robot description: its gait
        return robot.tune(args)

    p = params_from_args(args)
    paths, x0, lo, hi, costs_text = checked_options(args, p)
    width = "stable_kv_width" in ",".join(costs_text)
    if width and args.pareto:
        raise CliError("--pareto: stable_kv_width is not available in a Pareto scan")
    method = args.method or ("nelder-mead" if width else "slsqp")
    if width and method == "slsqp":
        raise CliError("--method slsqp: stable_kv_width has no gradient; allowed: "
                       "nelder-mead or cobyla")
    runner = make_runner(args.workers, args.scheduler)   # a scheduler is reached first
    out = None
    try:
        with runner:       # an interrupt stops the workers (the runner is aborted)
            out = out_dir(args.out)
            if runner.workers > 1:
                say(f"tune: independent evaluations on {runner.description}")
            return _run(args, p, paths, x0, lo, hi, costs_text, width, method, runner, out)
    except KeyboardInterrupt:
        return interrupted("tune", out, "the evaluations")


def _run(args, p, paths, x0, lo, hi, costs_text, width, method, runner, out) -> int:
    import numpy as np

    from ..config import replace_path
    from ..studies.costs import parse_constraints, parse_cost
    from ..studies.start import start_orbit
    from ..studies.tuning import OrbitEvaluator, StableWidthEvaluator

    span = np.array(hi) - np.array(lo)
    common = dict(progress=say)
    if width:
        kv_lo, kv_hi, kv_step = _kv_range(args.kv_range)
        names = StableWidthEvaluator(p, paths, np.zeros(12), span).value_names
    else:
        names = OrbitEvaluator(p, paths, np.zeros(12), span).value_names
    costs = [parse_cost(c, tuple(names)) for c in costs_text]
    constraints = parse_constraints(args.constraint, tuple(names))

    start = start_orbit(p, args.case, analyse=False, progress=say)
    if not start.converged:
        return baseline_failed(args, start.message)
    td = start.orbit.touchdown_state
    if width:
        ev = StableWidthEvaluator(p, paths, td, span, kv_lo=kv_lo, kv_hi=kv_hi,
                                  kv_step=kv_step, **common)
    else:
        ev = OrbitEvaluator(p, paths, td, span, **common)

    def best_run(best):
        # the optimum's orbit, one period, as `hopleg orbit --out` writes it
        from ..leg.hybrid.simulate import simulate
        pb = p
        for path, v in zip(paths, best.x):
            pb = replace_path(pb, path, float(v))
        sim = simulate(pb, hops=1, x0=np.array(best.touchdown_state))
        sim.trajectory.save(out / "best_trajectory.csv")
    return optimise(args, ev, costs, constraints, paths, x0, lo, hi, method, runner, out,
                    best_run)


def baseline_failed(args, message: str) -> int:
    fail = dict(status="baseline_failed", message=message, evaluations=0, baseline=None,
                best=None)
    print(json.dumps(jsonable(fail), indent=2) if args.json else
          f"status: baseline_failed\n{message}")
    return 1


def optimise(args, ev, costs, constraints, paths, x0, lo, hi, method, runner, out,
             best_run=None, state_dim: int = 12) -> int:
    """Minimise (or the Pareto scan) with evaluator ``ev`` into ``out``, and report: the
    leg's and a robot's tune alike (``best_run(best)`` writes the optimum's own files)."""
    from ..studies.tuning import EvaluationStore, Objective, minimise, pareto_scan
    store = EvaluationStore(out, ev.meta(), paths, ev.value_names, state_dim) if out \
        else None
    if args.pareto:
        # the scan keeps one store per run (DIR/runs/NAME/) and rewrites DIR/evaluations.csv
        if store is not None and store.csv.exists() and not (out / "runs").is_dir() and \
                len(store.csv.read_text().splitlines()) > 1:
            raise CliError(f"--out: {str(out)!r} holds a Pareto scan stored before the scan "
                           f"ran its runs as tasks (no runs/ directory); allowed: a new "
                           f"directory")
        history = []
    else:
        history = store.open() if store else []
    if history:
        say(f"tune: {len(history)} evaluations in {store.csv}; resuming")
    kw = dict(method=method, history=history, store=store, paths=paths, progress=say,
              runner=runner)
    if args.pareto:
        res = pareto_scan(ev, tuple(costs), constraints, x0, lo, hi,
                          n_eps=args.pareto_points, budget_per_run=args.budget,
                          total_budget=args.pareto_total, **kw)
    else:
        res = minimise(ev, Objective(costs[0], constraints), x0, lo, hi,
                       budget=args.budget, **kw)
    if args.pareto:
        summary = _pareto_summary(res, paths, constraints)
        if out is not None:
            write_atomic(out / "pareto.csv", _pareto_csv(res, paths, ev.value_names,
                                                         state_dim))
    else:
        summary = _summary(res, paths, lo, hi)
        if out is not None:
            write_atomic(out / "history.csv", _history_csv(res))
            if best_run is not None and res.best is not None and \
                    res.best.touchdown_state is not None:
                best_run(res.best)
    if out is not None:
        write_atomic(out / "result.json", json.dumps(jsonable(summary), indent=2) + "\n")
    if args.json:
        print(json.dumps(jsonable(summary), indent=2))
    else:
        (_print_pareto if args.pareto else _print_human)(summary)
    ok = summary.get("best") is not None if not args.pareto else bool(summary["front"])
    return 0 if ok else 1


def _evaluation(ev, objective, paths) -> dict | None:
    if ev is None:
        return None
    d = dict(index=ev.index, status=ev.status.value, cost=objective.value(ev),
             feasible=objective.feasible(ev),
             stable=bool(ev.values.get("spectral_radius", math.inf) < 1.0) if ev.ok else None,
             spectral_radius=ev.values.get("spectral_radius"),
             parameters=dict(zip(paths, ev.x)),
             constraints={c.label: float(g) for c, g in zip(objective.constraints,
                                                            objective.g(ev))})
    d.update({k: v for k, v in ev.values.items() if k != "spectral_radius"})
    if ev.touchdown_state is not None:
        d["touchdown_state"] = list(ev.touchdown_state)
    if ev.message:
        d["message"] = ev.message
    return d


def _summary(res, paths, lo, hi) -> dict:
    obj = res.objective
    base, best = _evaluation(res.baseline, obj, paths), _evaluation(res.best, obj, paths)
    imp = None
    if base is not None and best is not None and math.isfinite(base["cost"]):
        imp = dict(cost=best["cost"] - base["cost"],
                   relative=(best["cost"] - base["cost"]) / abs(base["cost"])
                   if base["cost"] else None)
    return dict(status=res.status.value, message=res.message, method=res.method,
                cost=obj.cost.label, constraints=[c.label for c in obj.constraints],
                vary=list(paths), bounds={p: [a, b] for p, a, b in zip(paths, lo, hi)},
                evaluations=res.evaluations, new_evaluations=res.new_evaluations,
                baseline=base, best=best, improvement=imp,
                history=[dict(evaluation=k + 1, cost=obj.value(e), feasible=obj.feasible(e))
                         for k, e in enumerate(res.trace)])


def _history_csv(res) -> str:
    obj = res.objective
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(["evaluation", "index", "status", *res.paths, "cost", "feasible",
                "best_feasible_cost"])
    best = math.inf
    for k, e in enumerate(res.trace):
        c = obj.value(e)
        if obj.feasible(e):
            best = min(best, c)
        w.writerow([k + 1, e.index, e.status.value, *e.x, c, int(obj.feasible(e)),
                    best if math.isfinite(best) else ""])
    return buf.getvalue()


def _pareto_summary(res, paths, constraints) -> dict:
    from ..studies.tuning import Objective
    c1, c2 = res.costs
    obj = Objective(c1, constraints)
    front = []
    for e in res.front:
        d = _evaluation(e, obj, paths)
        d.pop("cost")
        d[f"cost1:{c1.label}"] = c1(e.values)
        d[f"cost2:{c2.label}"] = c2(e.values)
        front.append(d)
    return dict(status="completed" if front else "no_feasible", costs=[c1.label, c2.label],
                constraints=[c.label for c in constraints], evaluations=res.evaluations,
                runs=[dict(cost=r.objective.cost.label,
                           constraints=[c.label for c in r.objective.constraints],
                           status=r.status.value, evaluations=r.evaluations)
                      for r in res.runs],
                stable_points=len(front), front=front)


def _pareto_csv(res, paths, value_names, state_dim: int) -> str:
    c1, c2 = res.costs
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(["index", *paths, "cost1", "cost2", *value_names,
                *(f"td{i}" for i in range(state_dim))])
    for e in res.front:
        w.writerow([e.index, *e.x, c1(e.values), c2(e.values),
                    *(e.values.get(k, "") for k in value_names), *e.touchdown_state])
    return buf.getvalue()


def _fmt(fmt, v, scale):
    return fmt.format(v * scale) if isinstance(v, (int, float)) and math.isfinite(v) else "-"


def _print_human(s: dict) -> None:
    print(f"status: {s['status']} ({s['message']}); {s['evaluations']} evaluations "
          f"({s['new_evaluations']} new), method {s['method']}")
    print(f"cost: {s['cost']}; constraints: {', '.join(s['constraints'])}")
    b, t = s["baseline"], s["best"]
    if b is None:
        return
    print(f"{'':28s} {'baseline':>14s} {'best':>14s}")
    for path in s["vary"]:
        print(f"  {path:26s} {b['parameters'][path]:14.6g} "
              f"{(t['parameters'][path] if t else math.nan):14.6g}")
    print(f"  {'cost':26s} {b['cost']:14.6g} {(t['cost'] if t else math.nan):14.6g}")
    for label, key, scale, unit, fmt in _ROWS:
        if key in b:
            print(f"  {label + (f' ({unit})' if unit else ''):26s} "
                  f"{_fmt(fmt, b.get(key), scale):>14s} "
                  f"{_fmt(fmt, t.get(key) if t else None, scale):>14s}")
    if s["improvement"]:
        i = s["improvement"]
        rel = f" ({100 * i['relative']:+.2f} %)" if i["relative"] is not None else ""
        print(f"improvement of the cost: {i['cost']:+.6g}{rel}")


def _print_pareto(s: dict) -> None:
    print(f"Pareto front of {s['costs'][0]} and {s['costs'][1]}: {s['stable_points']} "
          f"non-dominated feasible orbits from {s['evaluations']} evaluations")
    if not s["front"]:
        return
    keys = list(s["front"][0]["parameters"])
    print("  " + "  ".join(f"{k:>14s}" for k in keys) + f"  {'cost1':>10s} {'cost2':>10s} "
          f"{'radius':>7s}")
    for d in s["front"]:
        c1 = next(v for k, v in d.items() if k.startswith("cost1:"))
        c2 = next(v for k, v in d.items() if k.startswith("cost2:"))
        print("  " + "  ".join(f"{d['parameters'][k]:14.6g}" for k in keys) +
              f"  {c1:10.5g} {c2:10.5g} {d['spectral_radius']:7.4f}")
