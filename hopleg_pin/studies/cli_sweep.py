"""``hopleg sweep``: continue the orbit in one parameter; stability and indicators per point."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

__all__ = ["add_parser", "cmd_sweep"]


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


def cmd_sweep(args) -> int:
    from ..cli import _jsonable, _params
    from ..errors import CliError
    from ..params import replace_path
    from .cache import cached_guess
    from .cli_orbit import _nearest_case
    from .continuation import get_path
    from .homotopy import first_orbit
    from .sweep import PointStore, sweep

    p = _params(args)
    try:
        get_path(p, args.param)
    except AttributeError:
        raise CliError(f"--param: {args.param!r} is not a parameter path; allowed: a dotted "
                       f"path such as control.Kv or control.E0") from None
    for name, v in (("--from", args.lo), ("--to", args.hi), ("--step", args.step)):
        if not math.isfinite(v):
            raise CliError(f"{name}: got {v}; allowed: a finite number")
    if args.lo > args.hi:
        raise CliError(f"--from {args.lo:g} is above --to {args.hi:g}; allowed: from <= to")
    replace_path(p, args.param, args.lo)   # the range itself must be valid for the field
    replace_path(p, args.param, args.hi)
    out = Path(args.out) if args.out else None
    if out is not None and out.exists() and not out.is_dir():
        raise CliError(f"--out: {str(out)!r} exists and is not a directory")
    store = PointStore(out, p, args.param, args.lo, args.hi, args.step) if out else None

    def say(msg):
        print(msg, file=sys.stderr, flush=True)

    hit = cached_guess(p, args.case or _nearest_case(p))
    if hit is None:
        say("sweep: no cached guess; finding the first orbit")
        h = first_orbit(p, progress=say)
        if h.status != "converged":
            raise CliError(f"no orbit at the start parameters ({h.status}: {h.message})")
        guess = h.orbit.touchdown_state
    else:
        guess = hit[0]
    try:
        res = sweep(p, args.param, args.lo, args.hi, args.step, guess, store=store,
                    progress=say)
    except KeyboardInterrupt:
        where = f"; rerun the same command to resume from {out}" if out else \
            " (nothing kept: pass --out DIR to keep the points and resume)"
        print(f"hopleg sweep: interrupted{where}", file=sys.stderr)
        return 130
    if store is not None:
        store.write_result(res, p)
    if args.json:
        d = dict(res.summary(), points=[pt.row() for pt in res.points])
        print(json.dumps(_jsonable(d), indent=2))
    else:
        _print_table(res)
    return 0 if res.status == "completed" else 1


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
