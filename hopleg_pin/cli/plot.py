"""``hopleg plot``: the paper's figures (and a simulation over time) as PNG + SVG, with the
CSV each was drawn from and a JSON echoing its parameters and source."""

from __future__ import annotations

import json
from pathlib import Path

from .common import CliError, add_common, interrupted, jsonable, out_dir, params_from_args, say

__all__ = ["add_parser", "run"]

#: the studies committed with the repository (absent from a non-editable install)
SHIPPED_STUDIES = Path(__file__).resolve().parents[2] / "docs" / "studies"

NAMES = ("fig4", "fig5", "fig6", "fig7", "fig8", "fig9", "fig10", "slope", "slip", "heel",
         "trajectory", "stride", "robot_map", "tune_history", "tune_pareto", "all")
#: figures of a hopleg tune run (--from its --out directory or a copy of its result.json)
TUNE = ("tune_history", "tune_pareto")
#: figures of a robot description (--config ROBOT.toml): its stride, its stored map
ROBOT = ("stride", "robot_map")


def add_parser(sub) -> None:
    sp = sub.add_parser(
        "plot", help="the paper's figures (fig4 ... fig10), those beyond the paper (slope, "
                     "slip, heel), all of them (all), a simulation over time (trajectory), a "
                     "robot's stride or stored map (stride, robot_map) or a tune run "
                     "(tune_history, tune_pareto): PNG, SVG, the CSV drawn from, a JSON of "
                     "the parameters",
        description="Figs. 4-6 solve the orbits of A, B, C from the cached touchdown states "
                    "(seconds). Figs. 7-10 are drawn from stored studies: --from DIR (e.g. "
                    "the --out directories of hopleg sweep / map), by default the studies "
                    "shipped in the repository's docs/studies; with --compute they are "
                    "computed anew into resumable stores under --store (the map of Figs. 8 "
                    "and 10 is the long one; a rerun resumes). slope, slip and heel (beyond "
                    "the paper: docs/beyond.md) are drawn from slope_sweep_case_A (+ the "
                    "slope_limit_* continuations when present), slip_cases and the orbit "
                    "records (heel_)orbit_case_{A,B,C}.json. tune_history and tune_pareto "
                    "are drawn from a hopleg tune run: --from its --out directory or a copy "
                    "of its result.json (docs/tuning/*.json). stride (--config ROBOT.toml "
                    "[--case NAME]) solves a robot's periodic gait as hopleg orbit does and "
                    "draws one stride (two steps) as Fig. 4 draws the leg: stick figures, "
                    "contact and CoM paths, touchdowns, lift-offs, the vertical ground force "
                    "in body weights. robot_map (--from the --out directory of hopleg map "
                    "--config ROBOT.toml) draws a robot's map as Fig. 8: stable, unstable "
                    "and no-orbit cells, the spectral radius, speed contours. Needs the plot "
                    "extra: "
                    "pip install -e '.[plot]'.")
    sp.add_argument("name", choices=NAMES, metavar="NAME",
                    help=f"one of {', '.join(NAMES)}")
    sp.add_argument("--out", required=True, metavar="DIR",
                    help="write NAME.png, NAME.svg, NAME.csv and NAME.json here")
    sp.add_argument("--from", dest="source", metavar="DIR",
                    help="figures: a directory holding the stored studies (kv_sweep_case_A, "
                         "e0_sweep_case_A, e0_sweep_case_B, map_E0_Kv as NAME.csv + NAME.json "
                         "or NAME/ stores; an orbit.json there is used for Figs. 5-6); "
                         "trajectory: a trajectory file or directory of hopleg simulate --out; "
                         "robot_map: the --out directory of hopleg map --config ROBOT.toml; "
                         "tune_history, tune_pareto: the --out directory of hopleg tune or "
                         "its result.json")
    sp.add_argument("--compute", action="store_true",
                    help="compute the studies of Figs. 7-10 instead of drawing them from the "
                         "shipped docs/studies (when no --from is given)")
    sp.add_argument("--store", metavar="DIR",
                    help="where studies computed without --from are kept (default "
                         "OUT/studies); rerunning resumes them")
    sp.add_argument("--hops", type=int, default=10,
                    help="trajectory: number of hops to simulate (default 10)")
    sp.add_argument("--levels", type=float, nargs="+", metavar="E0",
                    help="fig10: the E0 levels [J] (default 700 800 1000 1200 1400; the "
                         "map's nearest columns are drawn)")
    sp.add_argument("--no-svg", action="store_true", help="write the PNG only (no SVG)")
    add_common(sp)
    sp.set_defaults(func=run)


def run(args) -> int:
    from ..plots import MissingExtra, make_all, make_figure, require_matplotlib
    try:
        require_matplotlib()
    except MissingExtra as e:
        raise CliError(str(e)) from None
    if args.name == "robot_map" and not args.source:
        raise CliError("robot_map: needs --from: the --out directory of hopleg map --config "
                       "ROBOT.toml")
    if args.name == "stride" and not args.config:
        raise CliError("stride: needs --config ROBOT.toml (a robot description: a TOML file "
                       "with a [model] table)")
    if args.name in TUNE and not args.source:
        raise CliError(f"{args.name}: needs --from: the --out directory of hopleg tune or its "
                       f"result.json (e.g. docs/tuning/cmske_ratio_A.json)")
    out = out_dir(args.out)
    source = Path(args.source) if args.source else None
    if source is not None and not source.exists():
        raise CliError(f"--from: {str(source)!r} does not exist; allowed: a directory of "
                       f"stored studies (e.g. docs/studies) or, for trajectory, a file of "
                       f"hopleg simulate --out")
    if args.name not in ("trajectory", *ROBOT):
        for opt, val in (("--config", args.config), ("--case", args.case),
                         ("--set", args.set)):
            if val:
                raise CliError(f"{opt}: applies to 'hopleg plot trajectory', stride and "
                               f"robot_map only; the figures use the paper's parameters "
                               f"(cases A, B, C) or those the stored study echoes")
    if args.name == "stride" and source is not None:
        raise CliError("--from: stride solves the gait of --config; drop --from")
    if args.levels is not None and args.name not in ("fig10", "all"):
        raise CliError(f"--levels: applies to fig10 (and all) only, not {args.name}")
    if args.name in TUNE and (args.compute or args.store):
        raise CliError(f"{args.name}: drawn from a tune run (--from DIR); --compute and "
                       f"--store apply to the paper's figures")
    if args.name in ROBOT and (args.compute or args.store):
        raise CliError(f"{args.name}: --compute and --store apply to the paper's figures")
    if args.compute and source is not None:
        raise CliError("--compute: computes the studies; drop --from DIR to use it")
    if source is None and not args.compute and args.name not in ("trajectory", *TUNE, *ROBOT) \
            and SHIPPED_STUDIES.is_dir():
        source = SHIPPED_STUDIES
        say(f"plot: drawing from the shipped studies in {source} (--compute to compute "
            f"them anew)")
    store = out_dir(args.store, "--store") if args.store else None
    svg = not args.no_svg
    try:
        if args.name in TUNE:
            from ..plots import fig_tune
            run_ = fig_tune.load_tune(source)
            files = [getattr(fig_tune, args.name)(out, run_, svg=svg)]
        elif args.name == "trajectory":
            files = [_trajectory(args, out, source, svg)]
        elif args.name == "stride":
            files = [_stride(args, out, svg)]
        elif args.name == "robot_map":
            from ..plots.robot_map import load_robot_map, robot_map_figure
            m = load_robot_map(source, config=args.config, case=args.case)
            files = [robot_map_figure(out, m, svg=svg)]
        elif args.name == "all":
            files = make_all(out, source=source, store=store, svg=svg, levels=args.levels,
                             progress=say)
        else:
            files = [make_figure(args.name, out, source=source, store=store, svg=svg,
                                 levels=args.levels, progress=say)]
    except KeyboardInterrupt:
        return interrupted("plot", store or (out / "studies" if source is None else None),
                           "the studies")
    except OSError as e:
        raise CliError(f"--out: cannot write into {str(out)!r} ({e.strerror})") from None
    if args.json:
        print(json.dumps(jsonable([dict(figure=f.name, files=[str(p) for p in f.paths()],
                                        source=f.source) for f in files]), indent=2))
    else:
        for f in files:
            print(f"{f.name}: wrote {', '.join(p.name for p in f.paths())} in {out}"
                  f"   (from {f.source})")
    return 0


def _stride(args, out: Path, svg: bool):
    from . import robot
    if not robot.is_robot(args):
        raise CliError(f"--config: {args.config!r} is not a robot description (no [model] "
                       f"table); allowed: a robot description, e.g. "
                       f"hopleg_pin/data/biped_deleva1996_male.toml")
    from ..plots.robot_stride import stride_figure
    say("plot: the periodic gait, then one stride (two steps)")
    return stride_figure(out, robot.robot_params(args), svg=svg, progress=say)


def _trajectory(args, out: Path, source: Path | None, svg: bool):
    from ..plots.trajectory import load_trajectory, simulated_trajectory, trajectory_figure
    if source is not None:
        if args.config or args.case or args.set:
            raise CliError("--from: a saved trajectory carries its own parameters; drop "
                           "--config, --case and --set")
        tr = load_trajectory(source)
    else:
        if args.hops < 1:
            raise CliError(f"--hops: got {args.hops}; allowed: an integer >= 1")
        from . import robot
        if robot.is_robot(args):   # a robot description: its steps over time
            from ..plots.robot_trajectory import robot_trajectory_figure
            say(f"plot: simulating {args.hops} steps")
            return robot_trajectory_figure(out, robot.robot_params(args), args.hops, svg=svg)
        p = params_from_args(args)
        say(f"plot: simulating {args.hops} hops")
        tr = simulated_trajectory(p, args.hops, args.case)
    return trajectory_figure(out, tr, svg=svg)
