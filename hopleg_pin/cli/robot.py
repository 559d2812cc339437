"""``orbit``, ``simulate`` and ``sweep`` for a robot description (a ``--config`` file with
a ``[model]`` table): the same options and JSON keys as for the leg where the quantity is
the same (``converged``, ``period`` = one step, ``spectral_radius``, ``multipliers``,
``bifurcations`` with ``value`` and ``type``), the walker's own indicators beside them."""

from __future__ import annotations

import dataclasses
import json
import math

from ..errors import InputError
from .common import CliError, HopBar, jsonable, out_dir, say, set_overrides, write_atomic

__all__ = ["is_robot", "robot_params", "orbit", "simulate", "sweep", "map_", "tune"]


def is_robot(args) -> bool:
    from ..robot.description import has_model
    return has_model(getattr(args, "config", None))


def robot_params(args):
    from ..robot.api import robot_params as of
    return of(args.config, getattr(args, "case", None) or None,
              set_overrides(getattr(args, "set", None)))


def params_record(p) -> dict:
    """The parameter set as TOML-style tables (the slope in degrees)."""
    d = dataclasses.asdict(p.model)
    d["relabel"] = [dict(target=r.target, source=r.source, sign=r.sign, offset=r.offset)
                    for r in p.model.relabel]
    return dict(model=d, ground=dict(slope_deg=math.degrees(p.ground.slope)),
                limits=dataclasses.asdict(p.limits), source=p.source)


def _z(zs):
    return [[float(z.real), float(z.imag)] for z in zs]


def gait_summary(res, p, start) -> dict:
    out = dict(status=res.status.value, converged=res.converged, stable=res.stable,
               robot=p.model.name, return_map_steps=start.steps,
               residual_norm=res.residual_norm,
               iterations=res.iterations,
               touchdown_state=[float(v) for v in res.touchdown_state],
               state_names=_state_names(p), **start.record(), parameters=params_record(p))
    if res.floquet is not None:
        fl = res.floquet
        out.update(multipliers=_z(fl.multipliers), nontrivial_multipliers=_z(res.nontrivial),
                   trivial_multipliers=[dict(value=[t.value.real, t.value.imag],
                                             reason=t.reason) for t in fl.trivial],
                   spectral_radius=res.spectral_radius,
                   section_multipliers=_z(res.section_multipliers))
        if start.steps == 1 and p.model.relabel:
            # the legs swap names each step: a stride is two steps, its map the step map
            # applied twice, so its multipliers are the squares (tests/test_biped.py checks
            # them against the two-step map's own)
            out.update(stride_multipliers=_z(z * z for z in res.nontrivial),
                       stride_spectral_radius=res.spectral_radius ** 2)
    if res.step is not None:
        from ..robot.feasibility import feasibility_record
        out.update(res.step)
        out.update(feasibility_record(p, res.step))
    if res.fd_multipliers is not None:
        out.update(fd_multipliers=_z(res.fd_multipliers),
                   fd_multiplier_max_abs_diff=res.fd_multiplier_max_abs_diff)
    return out


def _written(s: dict, out, name: str, as_json: bool) -> bool:
    """``s`` written to ``out/name`` (with --out) and printed as JSON (with --json: then
    True, the table is not printed)."""
    if out is not None:
        write_atomic(out / name, json.dumps(jsonable(s), indent=2))
    if as_json:
        print(json.dumps(jsonable(s), indent=2))
    return as_json


def _state_names(p):
    from ..robot.model import RigidModel
    names = RigidModel(p).joint_names
    return names + [f"d{n}" for n in names]


def orbit(args) -> int:
    from ..robot.start import start_gait
    if getattr(args, "sensitivity", None):
        raise CliError("--sensitivity: not for a robot description (the sensitivities are "
                       "the leg's)")
    p = robot_params(args)
    out = out_dir(args.out)
    guess = _guess(args, p)
    if args.steps < 1:
        raise CliError(f"--steps: got {args.steps}; allowed: a whole number >= 1")
    st = start_gait(p, guess=guess, check_fd=args.check_fd, steps=args.steps, progress=say,
                    from_scratch=getattr(args, "from_scratch", False))
    if not st.converged:
        fail = dict(status="failed", converged=False, stable=None, message=st.message,
                    robot=p.model.name, **st.record(), parameters=params_record(p))
        print(json.dumps(jsonable(fail), indent=2) if args.json else
              f"status: failed\n{st.message}\n(no gait at the requested parameters)")
        return 1
    s = gait_summary(st.orbit, p, st)
    if _written(s, out, "orbit.json", args.json):
        return 0
    print(f"route: {s['route']}")
    print(f"status: {s['status']}  (|residual| = {s['residual_norm']:.2e}, "
          f"{s['iterations']} Newton iterations)")
    if args.steps > 1:
        print(f"  {'return map':34s} {args.steps} steps: " + ", ".join(
            f"{r['period']:.6g} s / {r['step_length']:.6g} m" for r in s["steps"]))
    rows = [("return map period", "period", "s"), ("step length (mean)", "step_length", "m"),
            ("speed", "speed", "m/s"),
            ("energy lost at impact", "energy_lost_at_impact", "J"),
            ("potential energy released", "potential_energy_released", "J")]
    if p.model.shape == "runner":
        rows += [("flight time", "flight_time", "s"), ("stance time", "stance_time", "s"),
                 ("duty factor (stance / period)", "duty_factor", ""),
                 ("peak ground force", "peak_normal_force_bw", "body weights")]
    else:
        rows += [("lowest strike contact (scuffing)", "min_strike_height", "m")]
    for name, key, unit in rows:
        print(f"  {name:34s} {s[key]:12.6g} {unit}")
    for name, f in s.get("feasibility", {}).items():
        print(f"  {name:34s} {f['value']:12.6g} (feasible: >= {f['bound']:g})")
    if s.get("feasible") is not None:
        print(f"feasible: {'yes' if s['feasible'] else 'no'} (model.feasible)")
    from .orbit import print_multipliers, stability_line
    print(stability_line(s["stable"], s["spectral_radius"]))
    print_multipliers(s, "nontrivial multipliers (the return map's):")
    return 0


def _guess(args, p):
    spec = getattr(args, "guess", None)
    if not spec:
        return None
    import numpy as np
    from pathlib import Path
    path = Path(spec)
    try:
        data = json.loads(path.read_text())
        state = data["touchdown_state"] if isinstance(data, dict) else data
        x = np.array(state, dtype=float)
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise CliError(f"--guess: cannot read a state from {spec!r} ({e}); allowed: an "
                       f"orbit.json of this robot or a JSON list of numbers") from None
    n = len(_state_names(p))
    if x.shape != (n,):
        raise CliError(f"--guess: {spec!r} holds {x.size} numbers; allowed: {n} ([q, v] of "
                       f"{p.model.name})")
    return x


def simulate(args) -> int:
    from ..robot.simulate import simulate_steps
    from ..robot.start import start_gait
    from ..robot.orbit import system_for
    p = robot_params(args)
    if args.hops < 1:
        raise CliError(f"--hops: got {args.hops}; allowed: an integer >= 1")
    out = out_dir(args.out)
    system = system_for(p)
    x0, start = None, "start"
    if not args.from_rest:
        st = start_gait(p, analyse=False, progress=say)
        if st.converged:
            x0, start = system.reset(st.orbit.touchdown_state), "orbit"
        else:
            say(f"simulate: no periodic gait ({st.message}); from the description's start")
    bar = HopBar(args.hops, "simulate")
    try:
        sim = simulate_steps(system, args.hops, x0, progress=bar)
    finally:
        bar.close()
    rec = dict(status=sim.status.value, start=start, robot=p.model.name,
               hops=[dict(r) for r in sim.steps], message=sim.message,
               parameters=params_record(p))
    if out is not None:
        write_atomic(out / "run.json", json.dumps(jsonable(rec), indent=2))
    if args.json:
        print(json.dumps(jsonable(rec), indent=2))
    else:
        print(f"{'step':>4s} {'period[s]':>10s} {'length[m]':>10s} {'speed[m/s]':>10s} "
              f"{'E_lost[J]':>10s} {'U_released[J]':>13s}")
        for r in sim.steps:
            print(f"{r['index']:4d} {r['period']:10.5f} {r['step_length']:10.5f} "
                  f"{r['speed']:10.5f} {r['energy_lost_at_impact']:10.5f} "
                  f"{r['potential_energy_released']:13.5f}")
        print(f"status: {sim.status.value} ({len(sim.steps)} of {args.hops} steps, from the "
              f"{'periodic gait' if start == 'orbit' else 'description start state'})")
    return 0 if sim.status.value == "completed" else 1


def sweep(args) -> int:
    from ..robot.start import start_gait
    from ..robot.sweep import sweep_gait
    p = robot_params(args)
    _in_range(p, "--param", args.param, args.lo, args.hi, args.step)
    out = out_dir(args.out)
    st = start_gait(p, analyse=False, guess=_guess(args, p), progress=say)
    if not st.converged:
        raise CliError(f"no gait at the start parameters ({st.message})")
    from .common import interrupted
    from .workers import ProgressBar
    try:
        with ProgressBar("sweep") as bar:
            res = sweep_gait(p, args.param, args.lo, args.hi, args.step,
                             st.orbit.touchdown_state, progress=bar.write, counts=bar.hop)
    except KeyboardInterrupt:
        return interrupted("sweep", None, "the points")
    s = dict(res.summary(), status="completed", robot=p.model.name, route=st.route)
    if _written(s, out, "sweep.json", args.json):
        return 0
    print(f"{args.param:>18s} {'radius':>9s} {'stable':>6s} {'feasible':>8s} "
          f"{'period[s]':>10s} {'length[m]':>10s} {'speed[m/s]':>10s}")
    yes_no = {True: "yes", False: "no", None: "-"}
    for q in res.points:
        print(f"{q.value:18.6g} {q.spectral_radius:9.5f} {yes_no[q.stable]:>6s} "
              f"{yes_no[q.feasible]:>8s} {q.step['period']:10.5f} "
              f"{q.step['step_length']:10.5f} {q.step['speed']:10.5f}")
    for b in res.bifurcations:
        print(f"bifurcation: {b['type']} at {args.param} = {b['value']:.7g} "
              f"({'located' if b['located'] else 'bracketed'}, walking {b['direction']})")
    for c in res.feasibility_limits:
        print(f"feasibility: {c['name']} through its bound at {args.param} = "
              f"{c['value']:.7g} ({'located' if c['located'] else 'bracketed'}; feasible "
              f"{c['feasible_side']} it)")
    return 0


def _in_range(p, opt: str, path: str, lo: float, hi: float, step: float,
              names=("--from", "--to", "--step"), where: str = "--from/--to") -> float:
    """The range checked as for a sweep, with the description's own value inside it (a
    robot's study starts from its own parameter values)."""
    from .sweep import check_range
    v0 = check_range(p, opt, path, lo, hi, step, names=names)
    if not lo - 1e-9 <= v0 <= hi + 1e-9:
        raise CliError(f"{where}: the description's {path} = {v0:g} is outside "
                       f"[{lo:g}, {hi:g}]; allowed: a range that contains it (or --set "
                       f"{path}=VALUE inside the range)")
    return v0


def map_(args) -> int:
    """``hopleg map`` for a robot: a y sweep from every orbit of an x sweep."""
    from ..robot.start import start_gait
    from ..studies.gait_map import check_map_dir, gait_map, render_gait_map
    from .common import interrupted
    from .workers import ProgressBar, runner_from_args
    p = robot_params(args)
    if args.x == args.y:
        raise CliError(f"--x and --y: both {args.x!r}; allowed: two different parameters")
    _in_range(p, "--x", args.x, *args.x_range, names=("--x-range LO", "HI", "STEP"),
              where="--x-range")
    _in_range(p, "--y", args.y, *args.y_range, names=("--y-range LO", "HI", "STEP"),
              where="--y-range")
    guess = _guess(args, p)
    runner = runner_from_args(args)     # a scheduler is reached before anything is written
    out = None
    try:
        with runner:
            out = out_dir(args.out)
            overrides = set_overrides(getattr(args, "set", None))
            try:
                check_map_dir(out, args.config, getattr(args, "case", None), overrides,
                              args.x, tuple(args.x_range), args.y, tuple(args.y_range))
            except InputError as e:
                raise CliError(str(e)) from None
            st = start_gait(p, analyse=False, guess=guess, progress=say)
            if not st.converged:
                raise CliError(f"no gait at the start parameters ({st.message})")
            with ProgressBar("map") as bar:
                m = gait_map(args.config, getattr(args, "case", None), overrides, args.x,
                             tuple(args.x_range), args.y, tuple(args.y_range),
                             st.orbit.touchdown_state, out=out, runner=runner,
                             progress=bar.write, counts=bar.hop)
    except KeyboardInterrupt:
        return interrupted("map", out, "the columns")
    s = dict(m.summary(), status="completed", robot=p.model.name, route=st.route)
    if out is not None:
        write_atomic(out / "map.json", json.dumps(jsonable(s), indent=2))
    if args.json:
        print(json.dumps(jsonable(s), indent=2))
        return 0
    print(render_gait_map(m))
    for c in s["columns"]:
        bifs = "; ".join(f"{b['type']} at {b['value']:.6g}" for b in c["bifurcations"]) \
            or "none"
        ranges = ", ".join(f"[{a:g}, {b:g}]" for a, b in c["stable_ranges"]) or "none"
        print(f"{m.x_path} = {c['x']:g}: stable on the grid in {ranges}; bifurcations: {bifs}")
    return 0


def tune(args) -> int:
    """``hopleg tune`` for a robot: a cost of its gait minimised over description
    parameters under the stability constraint (the leg's optimisers and store)."""
    import numpy as np

    from ..robot.start import start_gait
    from ..studies.costs import parse_constraints, parse_cost
    from ..studies.gait_tuning import STEP_VALUE_NAMES, GaitEvaluator, gait_values
    from ..studies.parallel import make_runner
    from .common import interrupted
    from .tune import baseline_failed, checked_options, optimise
    p = robot_params(args)
    paths, x0, lo, hi, costs_text = checked_options(args, p)
    if any("stable_kv_width" in c for c in costs_text):
        raise CliError("--cost stable_kv_width: the leg's K_v sweep; allowed for a robot: "
                       "a value of its gait (" + ", ".join(STEP_VALUE_NAMES) + ")")
    method = args.method or "slsqp"
    overrides = set_overrides(getattr(args, "set", None))
    case = getattr(args, "case", None)

    def objective_of(names):
        return ([parse_cost(c, tuple(names)) for c in costs_text],
                parse_constraints(args.constraint, tuple(names)))
    if p.model.indicators == "steps":
        objective_of(STEP_VALUE_NAMES)       # a bad cost is refused before any work
    runner = make_runner(args.workers, args.scheduler)
    out = None
    try:
        with runner:
            out = out_dir(args.out)
            if runner.workers > 1:
                say(f"tune: independent evaluations on {runner.description}")
            st = start_gait(p, progress=say)
            if not st.converged:
                return baseline_failed(args, st.message)
            names = tuple(gait_values(st.orbit))
            costs, constraints = objective_of(names)
            ev = GaitEvaluator(args.config, case, overrides, paths, st.orbit.touchdown_state,
                               np.array(hi) - np.array(lo), names, progress=say)
            return optimise(args, ev, costs, constraints, paths, x0, lo, hi, method, runner,
                            out, state_dim=len(st.orbit.touchdown_state))
    except KeyboardInterrupt:
        return interrupted("tune", out, "the evaluations")
