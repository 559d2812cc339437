"""``hopleg map``: stability map in two parameters (the paper's Fig. 8)."""

from __future__ import annotations

import json

from .common import (add_common, add_guess, guess_from_args, interrupted, jsonable, out_dir,
                     params_from_args)
from .sweep import check_range, start_state
from .workers import ProgressBar, add_worker_options, runner_from_args

__all__ = ["add_parser", "run"]


def add_parser(sub) -> None:
    sp = sub.add_parser("map", help="stability map in two parameters (the paper's Fig. 8): "
                                    "a sweep in y from every orbit of a sweep in x")
    add_common(sp)
    add_guess(sp)
    for axis, default in (("x", "control.E0"), ("y", "control.Kv")):
        sp.add_argument(f"--{axis}", default=default, metavar="PATH",
                        help=f"{axis} parameter, dotted path (default {default})")
        sp.add_argument(f"--{axis}-range", nargs=3, type=float, required=True,
                        metavar=("LO", "HI", "STEP"), help=f"{axis} grid: from, to, step")
    sp.add_argument("--out", metavar="DIR",
                    help="keep every sub-sweep here (spine/, col_NNN/) and map.json; "
                         "rerunning the same map into DIR resumes it")
    add_worker_options(sp)
    sp.set_defaults(func=run)


def run(args) -> int:
    from ..studies.stability_map import render, stability_map

    p = params_from_args(args)
    check_range(p, "--x", args.x, *args.x_range, names=("--x-range LO", "HI", "STEP"))
    check_range(p, "--y", args.y, *args.y_range, names=("--y-range LO", "HI", "STEP"))
    start_guess = guess_from_args(args)
    runner = runner_from_args(args)     # a scheduler is reached before anything is written
    out = None
    try:
        with runner:
            out = out_dir(args.out)
            guess = start_state(p, args.case, start_guess)
            with ProgressBar("map") as bar:
                m = stability_map(p, args.x, tuple(args.x_range), args.y,
                                  tuple(args.y_range), guess, out=out, runner=runner,
                                  progress=bar.write, counts=bar)
    except KeyboardInterrupt:
        return interrupted("map", out, "the sweeps")
    if args.json:
        print(json.dumps(jsonable(dict(m.summary(), points=m.points())), indent=2))
    else:
        print(render(m))
        for c in m.columns:
            s = c.summary()
            print(f"{m.x_path} = {c.x:g}: stable {m.y_path} in {s['stable_range']}, "
                  f"boundaries {[round(v, 4) for v in s['stability_boundaries']]}, "
                  f"v = 0 at {[round(v, 4) for v in s['zero_velocity']]}, "
                  f"z_B = 0 at {[round(v, 4) for v in s['feasibility_boundaries']]}")
    return 0
