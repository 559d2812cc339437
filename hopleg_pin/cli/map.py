"""``hopleg map``: stability map in two parameters (the paper's Fig. 8)."""

from __future__ import annotations

import json

from .common import (add_common, add_guess, guess_from_args, interrupted, jsonable, out_dir,
                     params_from_args, say)
from .sweep import change_text, check_range, ranges_text, start_state, whose_value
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
    from ..leg.feasibility import FEASIBILITY_RULE
    from ..studies.stability_map import render, stability_map
    from ..studies.walk_in import walk_into_range

    from . import robot
    if robot.is_robot(args):   # a robot description: the generic machinery
        return robot.map_(args)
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
            # a start outside a range: its branch walked into the map's corner first, in y
            # at the start's x, then in x (the map's spine)
            walks = []
            for path, (lo, hi, step), axis in ((args.y, args.y_range, "y"),
                                               (args.x, args.x_range, "x")):
                p, guess, w = walk_into_range(p, path, lo, hi, step, guess,
                                              who=whose_value(args), command="map", out=out,
                                              record=f"walk_in_{axis}.json", progress=say)
                walks.append(w)
            with ProgressBar("map") as bar:
                m = stability_map(p, args.x, tuple(args.x_range), args.y,
                                  tuple(args.y_range), guess, out=out, runner=runner,
                                  progress=bar.write, counts=bar)
    except KeyboardInterrupt:
        return interrupted("map", out, "the sweeps")
    walk_in = [w.to_dict() for w in walks if w is not None]
    if args.json:
        print(json.dumps(jsonable(dict(m.summary(), walk_in=walk_in, points=m.points())),
                         indent=2))
    else:
        print(render(m))
        for w in walk_in:
            print(f"walked in: from {w['path']} = {w['start']:g} to {w['end']:g} along the "
                  f"branch ({w['orbits']} orbits, not listed)")
        print(f"per column: stable and feasible ({FEASIBILITY_RULE}) {m.y_path} ranges; "
              f"v = 0 and z_B = 0 by linear interpolation between neighbouring orbits")
        for c in m.columns:
            s = c.summary()
            changes = "; ".join(change_text(ch) for ch in s["stability_changes"]) or "none"
            print(f"{m.x_path} = {c.x:g}: stable in {ranges_text(s['stable_ranges'])}, "
                  f"feasible in {ranges_text(s['feasible_ranges'])}, stability changes: "
                  f"{changes}, v = 0 at {[round(v, 4) for v in s['zero_velocity']]}, "
                  f"z_B = 0 at {[round(v, 4) for v in s['feasibility_boundaries']]}")
    return 0
