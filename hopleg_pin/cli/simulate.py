"""``hopleg simulate``: hop the leg from the default touchdown state; a per-hop table."""

from __future__ import annotations

import json

from ..params import params_to_dict
from .common import CliError, add_common, jsonable, out_dir, params_from_args, write_atomic

__all__ = ["add_parser", "run"]

_HOP_COLUMNS = [("index", "hop", "{:>3d}"), ("period", "t_per[s]", "{:8.4f}"),
                ("flight_fraction", "tF/tper", "{:7.3f}"), ("apex_height", "zAmax[m]", "{:8.3f}"),
                ("mean_velocity", "v[m/s]", "{:7.3f}"), ("cmske", "Tc[J]", "{:7.2f}"),
                ("cmske_ratio", "Tc/T", "{:6.3f}"), ("energy_before_impact", "E[J]", "{:7.1f}"),
                ("min_ankle_height", "min zB", "{:7.3f}"),
                ("toe_ahead_of_com", "xA-xG", "{:6.3f}"), ("theta_r_max", "thr max", "{:7.2f}")]


def add_parser(sub) -> None:
    sp = sub.add_parser("simulate", help="hop from the default touchdown state; per-hop table")
    add_common(sp)
    sp.add_argument("--hops", type=int, default=10, help="number of hops (default 10)")
    sp.add_argument("--out", metavar="DIR", help="write trajectory, hops.csv and run.json here")
    sp.add_argument("--format", choices=("csv", "npz"), default="csv",
                    help="trajectory file format (default csv)")
    sp.set_defaults(func=run)


def run(args) -> int:
    from ..body import Leg
    from ..hybrid.simulate import simulate
    p = params_from_args(args)
    if args.hops < 1:
        raise CliError(f"--hops: got {args.hops}; allowed: an integer >= 1")
    out = out_dir(args.out)
    res = simulate(Leg(p), hops=args.hops)
    hops = res.hops_as_dicts()
    summary = dict(status=res.status.value, message=res.message, hops_completed=len(hops),
                   hops=hops, parameters=params_to_dict(p))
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
        print(" ".join(h for _, h, _ in _HOP_COLUMNS))
        for h in hops:
            print(" ".join(fmt.format(h[k]) for k, _, fmt in _HOP_COLUMNS))
        print(f"status: {res.status.value}" + (f" ({res.message})" if res.message else ""))
        if out is not None:
            print(f"wrote {out}/trajectory.{args.format}, hops.csv, run.json")
    return 0 if res.status.value == "completed" else 1
