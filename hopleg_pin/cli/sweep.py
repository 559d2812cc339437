"""``hopleg sweep``: continue the orbit in one parameter; stability and indicators per point."""

from __future__ import annotations

import json
import math

from .common import (CliError, add_common, add_guess, guess_from_args, interrupted, jsonable,
                     out_dir, params_from_args, say)
from .workers import ProgressBar, add_worker_options, runner_from_args, simulation_progress

__all__ = ["add_parser", "run", "check_range", "start_state", "whose_value", "change_text",
           "ranges_text"]


def add_parser(sub) -> None:
    sp = sub.add_parser("sweep", help="continue the orbit over a parameter range: stability, "
                                      "velocity and indicators at each point")
    add_common(sp)
    add_guess(sp)
    sp.add_argument("--param", required=True, metavar="PATH",
                    help="dotted parameter path, e.g. control.Kv or control.E0 (SI units; "
                         "angles as *_deg in degrees, e.g. springs.alpha12_deg)")
    sp.add_argument("--from", dest="lo", type=float, required=True, metavar="LO",
                    help="lower end of the range (a case's own value outside the range: "
                         "its branch is walked to the range first)")
    sp.add_argument("--to", dest="hi", type=float, required=True, metavar="HI",
                    help="upper end of the range")
    sp.add_argument("--step", type=float, required=True, help="grid step (> 0)")
    sp.add_argument("--out", metavar="DIR",
                    help="write points.csv (one row per orbit, as found), sweep.json and "
                         "result.json here; rerunning the same sweep into DIR resumes it")
    add_worker_options(sp)
    sp.set_defaults(func=run)


def check_range(p, opt: str, path: str, lo: float, hi: float, step: float,
                names=("--from", "--to", "--step")) -> float:
    """Check the range options before any work; the parameter's own value (inside the
    range or not: outside, the study walks its branch to the range first)."""
    from ..config import ParameterError, get_path, replace_path
    try:
        v0 = get_path(p, path)
    except ParameterError as e:
        raise CliError(f"{opt}: {e}") from None
    for name, v in zip(names, (lo, hi, step)):
        if not math.isfinite(v):
            raise CliError(f"{name}: got {v}; allowed: a finite number")
    if lo > hi:
        raise CliError(f"{names[0]} {lo:g} is above {names[1]} {hi:g}; allowed: from <= to")
    if not step > 0:
        raise CliError(f"{names[2]}: {step!r} is not a positive number; allowed: step > 0")
    replace_path(p, path, lo)   # the range itself must be valid for the field
    replace_path(p, path, hi)
    return float(v0)


def whose_value(args) -> str:
    """Whose parameter value a walk into the range starts from, for its message."""
    return "the case's" if getattr(args, "case", None) else "the parameter set's"


def start_state(p, case, guess=None):
    """The touchdown state of the orbit at ``p`` (the one start policy of the commands,
    from ``guess`` first if given)."""
    from ..studies.start import start_orbit
    with simulation_progress():          # a bar of hops if the start is simulated
        st = start_orbit(p, case, analyse=False, guess=guess, progress=say)
    if not st.converged:
        raise CliError(f"no orbit at the start parameters ({st.message})")
    say(f"start: {st.route}")
    return st.orbit.touchdown_state


def run(args) -> int:
    from . import robot
    if robot.is_robot(args):   # a robot description: the generic machinery
        return robot.sweep(args)
    from ..studies.parallel import parallel_sweep
    from ..studies.sweep import SweepStatus
    from ..studies.walk_in import walk_into_range

    p = params_from_args(args)
    check_range(p, "--param", args.param, args.lo, args.hi, args.step)
    start_guess = guess_from_args(args)
    runner = runner_from_args(args, max_workers=2)   # the two directions: two tasks
    out = None
    try:
        with runner:
            out = out_dir(args.out)
            guess = start_state(p, args.case, start_guess)
            # a start outside the range: its branch walked to the range's nearer end, the
            # sweep made from there (only the range's orbits are its points)
            p, guess, walk = walk_into_range(p, args.param, args.lo, args.hi, args.step,
                                             guess, who=whose_value(args), command="sweep",
                                             out=out, progress=say)
            with ProgressBar("sweep") as bar:
                res = parallel_sweep(p, args.param, args.lo, args.hi, args.step, guess,
                                     runner=runner, out=out, counts=bar)
    except KeyboardInterrupt:
        return interrupted("sweep", out, "the points")
    if args.json:
        d = dict(res.summary(), walk_in=None if walk is None else walk.to_dict(),
                 points=[pt.json_row() for pt in res.points])
        print(json.dumps(jsonable(d), indent=2))
    else:
        _print_table(res, walk)
    return 0 if res.status is SweepStatus.COMPLETED else 1


def _print_table(res, walk=None) -> None:
    from ..analysis import PointKind
    from ..leg.feasibility import FEASIBILITY_RULE
    from ..studies.sweep import ranges_where
    print(f"{res.path:>12s}  stable  radius     v(m/s)  tF/tper  Tc/T(%)  xA-xG(m)  "
          f"zB_min(m)  feasible  apex(m)   (* a point the walk made between grid values)")
    for pt in res.points:
        i = pt.indicators
        mark = "*" if pt.kind is PointKind.EXTRA else " "
        print(f"{pt.value:12.5g}{mark} {'yes' if pt.stable else 'no ':>6s} "
              f"{pt.spectral_radius:7.4f} "
              f"{i['mean_velocity']:+9.3f} {i['flight_fraction']:8.3f} "
              f"{100 * i['cmske_ratio']:8.2f} {i['toe_ahead_of_com']:+9.3f} "
              f"{i['min_ankle_height']:+10.4f} {'yes' if pt.feasible else 'no':>9s} "
              f"{i['apex_height']:8.3f}")
    s = res.summary()
    if walk is not None:
        print(f"walked in: from {res.path} = {walk.start:g} to {walk.end:g} along the branch "
              f"({walk.orbits} orbits, not listed)")
    print(f"status: {s['status']}; {s['points']} orbits; stable for {res.path} in "
          f"{ranges_text(ranges_where(res.points, lambda q: q.stable))}; feasible "
          f"({FEASIBILITY_RULE}) in {ranges_text(s['feasible_ranges'])}")
    print("stability changes: " + ("; ".join(change_text(c) for c in s["stability_changes"])
                                   or "none"))
    print(f"zero mean velocity at: {[round(v, 5) for v in s['zero_velocity']]}; "
          f"min z_B = 0 at: {[round(v, 5) for v in s['feasibility_boundaries']]} "
          f"(both by linear interpolation between neighbouring orbits)")
    for b in s["bifurcations"]:
        ang = f", angle {b['angle_deg']:.3f} deg" if "angle_deg" in b else ""
        print(f"bifurcation: {b['type']} at {res.path} = {b['value']:.7f} ({b['direction']}"
              f"{ang}{'' if b['located'] else ', not located to 1e-6'})")
    prof = s["profile"]
    if prof.get("points"):
        print(f"per point: {prof['seconds_per_point']:.2f} s, "
              f"{prof['iterations_per_point']:.2f} corrector iterations, "
              f"{prof['variational_periods_per_point']:.2f} variational and "
              f"{prof['plain_periods_per_point']:.2f} plain periods; "
              f"{prof['failed_steps']} failed steps")
    for k, v in s["ends"].items():
        print(f"{k}: {v}")


def ranges_text(ranges) -> str:
    return ", ".join(f"[{lo:.5g}, {hi:.5g}]" for lo, hi in ranges) or "none"


def change_text(c: dict) -> str:
    """A change of stability as the summary's ``stability_changes`` gives it."""
    if c["how"] == "located":
        return f"{c['type']} at {c['value']:.7f} (located)"
    lo, hi = sorted(c["bracket"])
    if c["how"] == "bracketed":
        return (f"{c['type']} between {lo:.7g} and {hi:.7g} (bracketed, not located to "
                f"1e-6; estimate {c['value']:.7f})")
    return f"radius = 1 at {c['value']:.5f} ({c['how']} {lo:.7g} and {hi:.7g})"
