"""``hopleg sweep``: continue the orbit in one parameter; stability and indicators per point."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

__all__ = ["add_parser", "cmd_sweep", "cmd_map"]


def add_parser(sub) -> None:
    from ..cli import _add_common
    sp = sub.add_parser("sweep", help="continue the orbit over a parameter range: stability, "
                                      "velocity and indicators at each point")
    _add_common(sp)
    sp.add_argument("--param", required=True, metavar="PATH",
                    help="dotted parameter path, e.g. control.Kv or control.E0 (SI units)")
    sp.add_argument("--from", dest="lo", type=float, required=True, metavar="LO",
                    help="lower end of the range (the case's own value must be inside)")
    sp.add_argument("--to", dest="hi", type=float, required=True, metavar="HI",
                    help="upper end of the range")
    sp.add_argument("--step", type=float, required=True, help="grid step (> 0)")
    sp.add_argument("--out", metavar="DIR",
                    help="write points.csv (one row per orbit, as found), sweep.json and "
                         "result.json here; rerunning the same sweep into DIR resumes it")
    sp.set_defaults(func=cmd_sweep)

    sp = sub.add_parser("map", help="stability map in two parameters (the paper's Fig. 8): "
                                    "a sweep in y from every orbit of a sweep in x")
    _add_common(sp)
    for axis, default in (("x", "control.E0"), ("y", "control.Kv")):
        sp.add_argument(f"--{axis}", default=default, metavar="PATH",
                        help=f"{axis} parameter, dotted path (default {default})")
        sp.add_argument(f"--{axis}-range", nargs=3, type=float, required=True,
                        metavar=("LO", "HI", "STEP"), help=f"{axis} grid: from, to, step")
    sp.add_argument("--out", metavar="DIR",
                    help="keep every sub-sweep here (spine/, col_NNN/) and map.json; "
                         "rerunning the same map into DIR resumes it")
    sp.set_defaults(func=cmd_map)


def _check_range(p, opt: str, path: str, lo: float, hi: float, step: float,
                 names=("--from", "--to", "--step")) -> None:
    from ..errors import CliError
    from ..params import replace_path
    from .continuation import get_path
    try:
        get_path(p, path)
    except AttributeError:
        raise CliError(f"{opt}: {path!r} is not a parameter path; allowed: a dotted "
                       f"path such as control.Kv or control.E0") from None
    for name, v in zip(names, (lo, hi, step)):
        if not math.isfinite(v):
            raise CliError(f"{name}: got {v}; allowed: a finite number")
    if lo > hi:
        raise CliError(f"{names[0]} {lo:g} is above {names[1]} {hi:g}; allowed: from <= to")
    replace_path(p, path, lo)   # the range itself must be valid for the field
    replace_path(p, path, hi)


def _out_dir(args):
    from ..errors import CliError
    out = Path(args.out) if args.out else None
    if out is not None and out.exists() and not out.is_dir():
        raise CliError(f"--out: {str(out)!r} exists and is not a directory")
    return out


def _say(msg):
    print(msg, file=sys.stderr, flush=True)


def _interrupted(command: str, out, kept: str) -> int:
    where = f"; rerun the same command to resume from {out}" if out else \
        f" (nothing kept: pass --out DIR to keep {kept} and resume)"
    print(f"hopleg {command}: interrupted{where}", file=sys.stderr)
    return 130


def _start_guess(p, case):
    from ..errors import CliError
    from .cache import cached_guess
    from .cli_orbit import _nearest_case
    from .homotopy import first_orbit
    hit = cached_guess(p, case or _nearest_case(p))
    if hit is not None:
        return hit[0]
    _say("no cached guess; finding the first orbit")
    h = first_orbit(p, progress=_say)
    if not h.converged:
        raise CliError(f"no orbit at the start parameters ({h.describe()}: {h.message})")
    return h.orbit.touchdown_state


def cmd_sweep(args) -> int:
    from ..cli import _jsonable, _params
    from .sweep import PointStore, SweepStatus, sweep

    p = _params(args)
    _check_range(p, "--param", args.param, args.lo, args.hi, args.step)
    out = _out_dir(args)
    store = PointStore(out, p, args.param, args.lo, args.hi, args.step) if out else None
    say = _say
    guess = _start_guess(p, args.case)
    try:
        res = sweep(p, args.param, args.lo, args.hi, args.step, guess, store=store,
                    progress=say)
    except KeyboardInterrupt:
        return _interrupted("sweep", out, "the points")
    if store is not None:
        store.write_result(res, p)
    if args.json:
        d = dict(res.summary(), points=[pt.row() for pt in res.points])
        print(json.dumps(_jsonable(d), indent=2))
    else:
        _print_table(res)
    return 0 if res.status is SweepStatus.COMPLETED else 1


def _print_table(res) -> None:
    print(f"{res.path:>12s} stable  radius     v(m/s)  tF/tper  Tc/T(%)  xA-xG(m)  "
          f"zB_min(cm)  apex(m)")
    for pt in res.points:
        i = pt.indicators
        print(f"{pt.value:12.5g} {'yes' if pt.stable else 'no ':>6s} {pt.spectral_radius:7.4f} "
              f"{i['mean_velocity']:+9.3f} {i['flight_fraction']:8.3f} "
              f"{100 * i['cmske_ratio']:8.2f} {i['toe_ahead_of_com']:+9.3f} "
              f"{100 * i['min_ankle_height']:+11.2f} {i['apex_height']:8.3f}")
    s = res.summary()
    print(f"status: {s['status']}; {s['points']} orbits; stable for {res.path} in "
          f"{s['stable_range']}")
    print(f"stability boundaries (radius = 1): {[round(v, 5) for v in s['stability_boundaries']]}")
    print(f"zero mean velocity at: {[round(v, 5) for v in s['zero_velocity']]}; "
          f"min z_B = 0 at: {[round(v, 5) for v in s['feasibility_boundaries']]}")
    for k, v in s["ends"].items():
        print(f"{k}: {v}")


def cmd_map(args) -> int:
    from ..cli import _jsonable, _params
    from .stability_map import render, stability_map

    p = _params(args)
    _check_range(p, "--x", args.x, *args.x_range, names=("--x-range LO", "HI", "STEP"))
    _check_range(p, "--y", args.y, *args.y_range, names=("--y-range LO", "HI", "STEP"))
    out = _out_dir(args)
    guess = _start_guess(p, args.case)
    try:
        m = stability_map(p, args.x, tuple(args.x_range), args.y, tuple(args.y_range), guess,
                          out=out, progress=_say)
    except KeyboardInterrupt:
        return _interrupted("map", out, "the sweeps")
    if args.json:
        print(json.dumps(_jsonable(dict(m.summary(), points=m.points())), indent=2))
    else:
        print(render(m))
        for c in m.columns:
            s = c.summary()
            print(f"{m.x_path} = {c.x:g}: stable {m.y_path} in {s['stable_range']}, "
                  f"boundaries {[round(v, 4) for v in s['stability_boundaries']]}, "
                  f"v = 0 at {[round(v, 4) for v in s['zero_velocity']]}, "
                  f"z_B = 0 at {[round(v, 4) for v in s['feasibility_boundaries']]}")
    return 0
