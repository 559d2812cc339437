"""``hopleg simulate``: hop the leg from the orbit's touchdown state (or from rest); a per-hop
table with units, a progress bar on stderr, warnings when the run leaves the sensible range."""

from __future__ import annotations

import json
import math

from ..leg.params import params_to_dict
from .common import (CliError, HopBar, add_common, jsonable, out_dir, params_from_args, say,
                     write_atomic)

__all__ = ["add_parser", "run"]

#: (hop key, header with unit, format, factor to the unit of the header)
_HOP_COLUMNS = [("index", "hop", "{:>3d}", None), ("period", "t_per[s]", "{:8.4f}", 1.0),
                ("flight_fraction", "tF/tper[-]", "{:10.3f}", 1.0),
                ("apex_height", "zAmax[m]", "{:8.3f}", 1.0),
                ("mean_velocity", "v[m/s]", "{:7.3f}", 1.0), ("cmske", "Tc[J]", "{:8.2f}", 1.0),
                ("cmske_ratio", "Tc/T[%]", "{:7.2f}", 100.0),
                ("energy_before_impact", "E[J]", "{:8.1f}", 1.0),
                ("min_ankle_height", "zBmin[m]", "{:8.3f}", 1.0),
                ("feasible", "feasible[-]", "{:>11s}", None),
                ("toe_ahead_of_com", "xA-xG[m]", "{:8.3f}", 1.0),
                ("theta_r_range", "thr_range[deg]", "{:14.2f}", 180.0 / math.pi)]


def _cell(h: dict, key: str, fmt: str, factor) -> str:
    if key == "feasible":
        return fmt.format("yes" if h[key] else "no")
    v = h["theta_r_max"] - h["theta_r_min"] if key == "theta_r_range" else h[key]
    v = v if factor is None else v * factor
    return fmt.format(v)


def _width(fmt: str, factor) -> int:
    return len(fmt.format("" if fmt.endswith("s}") else 0 if factor is None else 0.0))


def _feasibility_line(hops: list[dict]) -> str:
    """The run's feasibility: its lowest ankle height, in which hop, how many hops dip."""
    from ..leg.feasibility import feasibility_text
    low = min(hops, key=lambda h: h["min_ankle_height"])
    bad = sum(not h["feasible"] for h in hops)
    return (f"feasible: {feasibility_text(low['min_ankle_height'])}, lowest in hop "
            f"{low['index']}" + (f"; {bad} of {len(hops)} hops dip below it" if bad else ""))


def add_parser(sub) -> None:
    sp = sub.add_parser("simulate", help="hop from the orbit's touchdown state (or --from-rest); "
                                         "per-hop table")
    add_common(sp)
    sp.add_argument("--from-rest", action="store_true",
                    help="start from rest instead of the orbit: the standing configuration "
                         "falling with E = E0 (the transient onto the orbit)")
    sp.add_argument("--hops", type=int, default=10, help="number of hops (default 10)")
    sp.add_argument("--out", metavar="DIR", help="write trajectory, hops.csv and run.json here")
    sp.add_argument("--format", choices=("csv", "npz"), default="csv",
                    help="trajectory file format (default csv)")
    sp.set_defaults(func=run)


def run(args) -> int:
    from . import robot
    if robot.is_robot(args):   # a robot description: the generic machinery
        return robot.simulate(args)
    from ..api import implausible, start_state
    from ..leg.hybrid.simulate import simulate
    p = params_from_args(args)
    if args.hops < 1:
        raise CliError(f"--hops: got {args.hops}; allowed: an integer >= 1")
    out = out_dir(args.out)
    st = start_state(p, args.case, start="rest" if args.from_rest else "orbit", progress=say)
    say(f"simulate: {st.note}")
    bar = HopBar(args.hops, "simulate")
    try:
        res = simulate(p, hops=args.hops, x0=st.state, progress=bar)
    finally:
        bar.close()
    for msg in implausible(res):
        say(f"hopleg simulate: warning: {msg}")
    from ..leg.feasibility import is_feasible
    hops = [dict(h, feasible=is_feasible(h["min_ankle_height"])) for h in res.hops_as_dicts()]
    # the run is feasible when every hop is (None: no hop to tell)
    summary = dict(status=res.status.value, message=res.message, start=st.source,
                   hops_completed=len(hops),
                   feasible=all(h["feasible"] for h in hops) if hops else None, hops=hops,
                   parameters=params_to_dict(p))
    if out is not None:
        try:
            out.mkdir(parents=True, exist_ok=True)
            res.trajectory.save(out / f"trajectory.{args.format}")
            keys = [k for k in hops[0] if k != "touchdown_state"] if hops else []
            lines = [",".join(keys)] + [",".join(f"{h[k]:.10g}" if isinstance(h[k], float)
                                                 else str(h[k]) for k in keys) for h in hops]
            write_atomic(out / "hops.csv", "\n".join(lines) + "\n")
            write_atomic(out / "run.json", json.dumps(jsonable(summary), indent=2))
        except OSError as e:
            raise CliError(f"--out: cannot write into {str(out)!r} ({e.strerror})") from None
    if args.json:
        print(json.dumps(jsonable(summary), indent=2))
    else:
        print(" ".join(f"{h:>{_width(fmt, f)}s}" for _, h, fmt, f in _HOP_COLUMNS))
        for h in hops:
            print(" ".join(_cell(h, k, fmt, f) for k, _, fmt, f in _HOP_COLUMNS))
        if hops:
            print(_feasibility_line(hops))
        print(f"status: {res.status.value}" + (f" ({res.message})" if res.message else ""))
        if out is not None:
            print(f"wrote {out}/trajectory.{args.format}, hops.csv, run.json")
    return 0 if res.status.value == "completed" else 1
