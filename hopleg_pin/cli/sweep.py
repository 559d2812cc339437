"""``hopleg sweep``: continue the orbit in one parameter; stability and indicators per point."""

from __future__ import annotations

import json
import math

from .common import (CliError, add_common, add_guess, guess_from_args, interrupted, jsonable,
                     out_dir, params_from_args, say)
from .workers import ProgressBar, add_worker_options, runner_from_args, simulation_progress

__all__ = ["add_parser", "run", "check_range", "start_state"]


def add_parser(sub) -> None:
    sp = sub.add_parser("sweep", help="continue the orbit over a parameter range: stability, "
                                      "velocity and indicators at each point")
    add_common(sp)
    add_guess(sp)
    sp.add_argument("--param", required=True, metavar="PATH",
                    help="dotted parameter path, e.g. control.Kv or control.E0 (SI units; "
                         "angles as *_deg in degrees, e.g. springs.alpha12_deg)")
    sp.add_argument("--from", dest="lo", type=float, required=True, metavar="LO",
                    help="lower end of the range (the case's own value must be inside)")
    sp.add_argument("--to", dest="hi", type=float, required=True, metavar="HI",
                    help="upper end of the range")
    sp.add_argument("--step", type=float, required=True, help="grid step (> 0)")
    sp.add_argument("--out", metavar="DIR",
                    help="write points.csv (one row per orbit, as found), sweep.json and "
                         "result.json here; rerunning the same sweep into DIR resumes it")
    add_worker_options(sp)
    sp.set_defaults(func=run)


def check_range(p, opt: str, path: str, lo: float, hi: float, step: float,
                names=("--from", "--to", "--step")) -> None:
    from ..params import ParameterError, get_path, replace_path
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
    if not lo <= v0 <= hi:
        raise CliError(f"{path}: the start value {v0:g} is outside [{lo:g}, {hi:g}]; "
                       f"allowed: lo <= start <= hi")
    replace_path(p, path, lo)   # the range itself must be valid for the field
    replace_path(p, path, hi)


def start_state(p, case, guess=None):
    """The touchdown state of the orbit at ``p`` (the one start policy of the commands,
    from ``guess`` first if given)."""
    from ..studies.start import start_orbit
    with simulation_progress():          # a bar of hops if the start is simulated
        st = start_orbit(p, case, analyse=False, guess=guess, progress=say)
    if not st.converged:
        raise CliError(f"no orbit at the start parameters ({st.message})")
    return st.orbit.touchdown_state


def run(args) -> int:
    from ..studies.parallel import parallel_sweep
    from ..studies.sweep import SweepStatus

    p = params_from_args(args)
    check_range(p, "--param", args.param, args.lo, args.hi, args.step)
    start_guess = guess_from_args(args)
    runner = runner_from_args(args, max_workers=2)   # the two directions: two tasks
    out = None
    try:
        with runner:
            out = out_dir(args.out)
            guess = start_state(p, args.case, start_guess)
            with ProgressBar("sweep") as bar:
                res = parallel_sweep(p, args.param, args.lo, args.hi, args.step, guess,
                                     runner=runner, out=out, counts=bar)
    except KeyboardInterrupt:
        return interrupted("sweep", out, "the points")
    if args.json:
        d = dict(res.summary(), points=[pt.row() for pt in res.points])
        print(json.dumps(jsonable(d), indent=2))
    else:
        _print_table(res)
    return 0 if res.status is SweepStatus.COMPLETED else 1


def _print_table(res) -> None:
    from ..analysis import PointKind
    print(f"{res.path:>12s}  stable  radius     v(m/s)  tF/tper  Tc/T(%)  xA-xG(m)  "
          f"zB_min(cm)  apex(m)   (* a point the walk made between grid values)")
    for pt in res.points:
        i = pt.indicators
        mark = "*" if pt.kind is PointKind.EXTRA else " "
        print(f"{pt.value:12.5g}{mark} {'yes' if pt.stable else 'no ':>6s} "
              f"{pt.spectral_radius:7.4f} "
              f"{i['mean_velocity']:+9.3f} {i['flight_fraction']:8.3f} "
              f"{100 * i['cmske_ratio']:8.2f} {i['toe_ahead_of_com']:+9.3f} "
              f"{100 * i['min_ankle_height']:+11.2f} {i['apex_height']:8.3f}")
    s = res.summary()
    print(f"status: {s['status']}; {s['points']} orbits; stable for {res.path} in "
          f"{s['stable_range']}")
    print(f"stability boundaries (radius = 1): {[round(v, 5) for v in s['stability_boundaries']]}")
    print(f"zero mean velocity at: {[round(v, 5) for v in s['zero_velocity']]}; "
          f"min z_B = 0 at: {[round(v, 5) for v in s['feasibility_boundaries']]}")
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
