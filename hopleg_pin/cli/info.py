"""``hopleg info``: masses, lengths, inertias, the standing potential energy, the URDF."""

from __future__ import annotations

import json
import math
from pathlib import Path

from .common import add_common, jsonable, params_from_args

__all__ = ["add_parser", "run", "committed_urdf"]


def add_parser(sub) -> None:
    sp = sub.add_parser("info", help="the body: masses, lengths, inertias, U_s, URDF path")
    add_common(sp, case=False)
    sp.set_defaults(func=run)


def committed_urdf() -> Path:
    return Path(__file__).resolve().parents[2] / "urdf" / "hopleg.urdf"


def run(args) -> int:
    from ..leg.body import load_leg
    p = params_from_args(args)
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
               urdf=str(committed_urdf()) if args.config is None else "(generated from config)",
               config=p.source)
    if args.json:
        print(json.dumps(jsonable(out), indent=2))
        return 0
    print(f"body: {b.name}   (config {p.source})")
    print(f"{'segment':8s} {'mass [kg]':>10s} {'length [m]':>11s} {'J [kg m^2]':>11s}")
    for name, s in segs.items():
        length = f"{s['length']:11.4f}" if "length" in s else f"{'(disc)':>11s}"
        print(f"{name:8s} {s['mass']:10.4f} {length} {s['inertia']:11.5f}")
    print(f"total mass {leg.mass:.3f} kg, height {b.height:.3f} m")
    print(f"standing: th1 = {math.degrees(q[2]):.2f} deg, th12 = {math.degrees(q[3]):.1f} deg, "
          f"th23 = {math.degrees(q[4]):.1f} deg, z_G = {out['standing_com_height']:.4f} m")
    print(f"standing potential energy U_s = {out['standing_potential_energy']:.2f} J")
    print(f"URDF: {out['urdf']}")
    return 0
