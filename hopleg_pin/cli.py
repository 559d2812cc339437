"""The ``hopleg`` command: parses, calls one function, prints. Errors exit non-zero with a
one-line message, never a traceback; files are written whole or not at all."""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

from .errors import CliError
from .params import ParameterError, Params, load_params, parse_value, params_to_dict, replace_path

__all__ = ["main"]


def _params(args) -> Params:
    p = load_params(getattr(args, "config", None))
    case = getattr(args, "case", None)
    if case:
        p = p.case(case)
    for item in getattr(args, "set", None) or []:
        if "=" not in item:
            raise CliError(f"--set {item!r}: expected path=value, e.g. control.Kv=0.3")
        path, text = item.split("=", 1)
        p = replace_path(p, path.strip(), parse_value(text.strip()))
    return p


def _add_common(sp, case: bool = True):
    sp.add_argument("--config", metavar="F", help="parameter TOML file (default: the paper)")
    if case:
        sp.add_argument("--case", metavar="NAME", help="named case of the config (A, B, C)")
    sp.add_argument("--set", action="append", metavar="PATH=VALUE",
                    help="override one parameter by dotted path, e.g. control.Kv=0.3 "
                         "(angles as *_deg in degrees); repeatable")
    sp.add_argument("--json", action="store_true", help="print JSON instead of a table")


def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".part")
    tmp.write_text(text)
    tmp.replace(path)


def _jsonable(x):
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, (np.floating, float)):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if hasattr(x, "value") and not isinstance(x, (str, bytes)):  # enums
        return x.value
    return x


# ------------------------------------------------------------------------------ info
def cmd_info(args) -> int:
    from .body import load_leg
    p = _params(args)
    leg = load_leg(p)
    b = p.body
    q = leg.standing_configuration()
    segs = {}
    for i, name in enumerate(("foot", "shank", "thigh"), start=1):
        segs[name] = dict(mass=b.segment_mass(i), length=b.segment_length(i),
                          inertia=b.segment_inertia(i))
    segs["wheel"] = dict(mass=b.wheel_mass, inertia=b.wheel.inertia)
    out = dict(name=b.name, total_mass=leg.mass, height=b.height, segments=segs,
               standing_configuration=q[2:].tolist(),
               standing_potential_energy=leg.potential_energy(q),
               standing_com_height=float(leg.com(q)[1]),
               urdf=str(_committed_urdf()) if args.config is None else "(generated from config)",
               config=p.source)
    if args.json:
        print(json.dumps(_jsonable(out), indent=2))
        return 0
    print(f"body: {b.name}   (config {p.source})")
    print(f"{'segment':8s} {'mass [kg]':>10s} {'length [m]':>11s} {'J [kg m^2]':>11s}")
    for name, s in segs.items():
        print(f"{name:8s} {s['mass']:10.4f} {s.get('length', float('nan')):11.4f} "
              f"{s['inertia']:11.5f}")
    print(f"total mass {leg.mass:.3f} kg, height {b.height:.3f} m")
    print(f"standing: th1 = {math.degrees(q[2]):.2f} deg, th12 = {math.degrees(q[3]):.1f} deg, "
          f"th23 = {math.degrees(q[4]):.1f} deg, z_G = {out['standing_com_height']:.4f} m")
    print(f"standing potential energy U_s = {out['standing_potential_energy']:.2f} J")
    print(f"URDF: {out['urdf']}")
    return 0


def _committed_urdf() -> Path:
    return Path(__file__).resolve().parent.parent / "urdf" / "hopleg.urdf"


# ------------------------------------------------------------------------------ urdf
def cmd_urdf(args) -> int:
    from .body import urdf_from_body
    p = _params(args)
    text = urdf_from_body(p.body)
    if args.output in (None, "-"):
        sys.stdout.write(text)
    else:
        _write_atomic(Path(args.output), text)
        print(f"wrote {args.output}", file=sys.stderr)
    return 0


# ------------------------------------------------------------------------------ simulate
_HOP_COLUMNS = [("index", "hop", "{:>3d}"), ("period", "t_per[s]", "{:8.4f}"),
                ("flight_fraction", "tF/tper", "{:7.3f}"), ("apex_height", "zAmax[m]", "{:8.3f}"),
                ("mean_velocity", "v[m/s]", "{:7.3f}"), ("cmske", "Tc[J]", "{:7.2f}"),
                ("cmske_ratio", "Tc/T", "{:6.3f}"), ("energy_before_impact", "E[J]", "{:7.1f}"),
                ("min_ankle_height", "min zB", "{:7.3f}"),
                ("toe_ahead_of_com", "xA-xG", "{:6.3f}"), ("theta_r_max", "thr max", "{:7.2f}")]


def cmd_simulate(args) -> int:
    from .body import Leg
    from .hybrid.simulate import simulate
    p = _params(args)
    if args.hops < 1:
        raise CliError(f"--hops: got {args.hops}; allowed: an integer >= 1")
    out_dir = Path(args.out) if args.out else None
    if out_dir is not None and out_dir.exists() and not out_dir.is_dir():
        raise CliError(f"--out: {str(out_dir)!r} exists and is not a directory")
    res = simulate(Leg(p), hops=args.hops)
    hops = res.hops_as_dicts()
    summary = dict(status=res.status.value, message=res.message, hops_completed=len(hops),
                   hops=hops, parameters=params_to_dict(p))
    if out_dir is not None:
        out_dir.mkdir(parents=True, exist_ok=True)
        res.trajectory.save(out_dir / f"trajectory.{args.format}")
        keys = [k for k in hops[0] if k != "touchdown_state"] if hops else []
        lines = [",".join(keys)] + [",".join(f"{h[k]:.10g}" if isinstance(h[k], float)
                                             else str(h[k]) for k in keys) for h in hops]
        _write_atomic(out_dir / "hops.csv", "\n".join(lines) + "\n")
        _write_atomic(out_dir / "run.json", json.dumps(_jsonable(summary), indent=2))
    if args.json:
        print(json.dumps(_jsonable(summary), indent=2))
    else:
        print(" ".join(h for _, h, _ in _HOP_COLUMNS))
        for h in hops:
            print(" ".join(fmt.format(h[k]) for k, _, fmt in _HOP_COLUMNS))
        print(f"status: {res.status.value}" + (f" ({res.message})" if res.message else ""))
        if out_dir is not None:
            print(f"wrote {out_dir}/trajectory.{args.format}, hops.csv, run.json")
    return 0 if res.status.value == "completed" else 1


# ------------------------------------------------------------------------------ main
def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="hopleg", description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="command", required=True)
    sp = sub.add_parser("info", help="the body: masses, lengths, inertias, U_s, URDF path")
    _add_common(sp, case=False)
    sp.set_defaults(func=cmd_info)
    sp = sub.add_parser("urdf", help="write the URDF generated from a config")
    _add_common(sp, case=False)
    sp.add_argument("-o", "--output", metavar="FILE", help="output file (default: stdout)")
    sp.set_defaults(func=cmd_urdf)
    sp = sub.add_parser("simulate", help="hop from the default touchdown state; per-hop table")
    _add_common(sp)
    sp.add_argument("--hops", type=int, default=10, help="number of hops (default 10)")
    sp.add_argument("--out", metavar="DIR", help="write trajectory, hops.csv and run.json here")
    sp.add_argument("--format", choices=("csv", "npz"), default="csv",
                    help="trajectory file format (default csv)")
    sp.set_defaults(func=cmd_simulate)
    for register in _extensions():
        register(sub)
    return ap


def _extensions():
    """Sub-commands living in higher layers (orbit, view), registered if importable."""
    regs = []
    try:
        from .studies.cli_orbit import add_parser as orbit
        regs.append(orbit)
    except ImportError:
        pass
    try:
        from .studies.cli_sweep import add_parser as sweep
        regs.append(sweep)
    except ImportError:
        pass
    try:
        from .viz.cli_view import add_parser as view
        regs.append(view)
    except ImportError:
        pass
    return regs


def main(argv: list[str] | None = None) -> int:
    ap = build_parser()
    args = ap.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (ParameterError, CliError, ValueError) as e:
        print(f"hopleg {args.command}: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"hopleg {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
