"""``hopleg orbit``: find the relative periodic orbit, its Floquet multipliers and indicators."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np

__all__ = ["add_parser", "cmd_orbit", "orbit_summary"]


def add_parser(sub) -> None:
    from ..cli import _add_common
    sp = sub.add_parser("orbit", help="periodic orbit by shooting, Floquet multipliers, "
                                      "indicators")
    _add_common(sp)
    sp.add_argument("--check-fd", action="store_true",
                    help="also compute the section map Jacobian by finite differences and "
                         "compare the multipliers")
    sp.add_argument("--from-scratch", action="store_true",
                    help="ignore the cached guess: simulate to the orbit, else homotopy")
    sp.add_argument("--checkpoint", metavar="FILE",
                    help="homotopy checkpoint (default: ~/.cache/hopleg/homotopy-<digest>.json); "
                         "an interrupted homotopy resumes from it")
    sp.add_argument("--out", metavar="DIR", help="write orbit.json and the orbit trajectory")
    sp.set_defaults(func=cmd_orbit)


def orbit_summary(res, params) -> dict:
    from ..params import params_to_dict
    from .orbit import orbit_indicators
    out = dict(status=res.status, converged=res.converged, stable=res.stable,
               residual_norm=res.residual_norm, iterations=res.iterations,
               touchdown_state=[float(v) for v in res.touchdown_state],
               parameters=params_to_dict(params))
    if res.floquet is not None:
        fl = res.floquet
        out.update(
            multipliers=[[z.real, z.imag] for z in fl.multipliers],
            nontrivial_multipliers=[[z.real, z.imag] for z in fl.nontrivial],
            trivial_multipliers=[dict(value=[t.value.real, t.value.imag], reason=t.reason)
                                 for t in fl.trivial],
            spectral_radius=fl.spectral_radius,
            section_multipliers=[[z.real, z.imag] for z in res.section_multipliers])
    if res.hop is not None:
        out.update(orbit_indicators(res.hop))
    if res.fd_multipliers is not None:
        out.update(fd_multipliers=[[z.real, z.imag] for z in res.fd_multipliers],
                   fd_multiplier_max_abs_diff=res.fd_multiplier_max_abs_diff)
    return out


def cmd_orbit(args) -> int:
    from ..cli import _jsonable, _params, _write_atomic
    from ..errors import CliError
    from ..params import params_to_dict
    from .cache import cached_guess
    from .homotopy import first_orbit
    from .orbit import find_orbit

    p = _params(args)
    out_dir = Path(args.out) if args.out else None
    if out_dir is not None and out_dir.exists() and not out_dir.is_dir():
        raise CliError(f"--out: {str(out_dir)!r} exists and is not a directory")

    def say(msg):
        print(msg, file=sys.stderr, flush=True)

    res = None
    hit = None if args.from_scratch else cached_guess(p, args.case or _nearest_case(p))
    if hit is not None:
        guess, exact = hit
        say(f"orbit: starting from the cached touchdown state"
            f"{'' if exact else ' of a nearby case'}")
        res = find_orbit(p, guess, check_fd=args.check_fd)
        if not res.converged:
            say(f"orbit: Newton from the cached guess: {res.status}; trying the homotopy")
            res = None
    if res is None:
        say("orbit: no cached guess; looking for the first orbit (simulation, then homotopy)")
        from .homotopy import default_checkpoint
        ck = Path(args.checkpoint) if args.checkpoint else default_checkpoint(p)
        hres = first_orbit(p, progress=say, checkpoint=ck, from_nearest=not args.from_scratch)
        res = hres.orbit
        if not hres.converged:
            # hres.orbit, if any, is the last converged point of the path, at *other*
            # parameters: report it as such, never as the requested orbit
            fail = dict(status=hres.describe(), converged=False, stable=None,
                        message=hres.message, parameters=params_to_dict(p))
            if res is not None and res.converged and res.params is not None:
                fail["last_converged_on_the_path"] = orbit_summary(res, res.params)
            print(json.dumps(_jsonable(fail), indent=2) if args.json else
                  f"status: {hres.describe()}\n{hres.message}\n(no orbit at the requested "
                  f"parameters; the checkpoint {ck} keeps the last converged step)")
            return 1
        if args.check_fd and res.converged and res.fd_multipliers is None:
            res = find_orbit(p, res.touchdown_state, check_fd=True)
    summary = orbit_summary(res, p)
    if out_dir is not None:
        out_dir.mkdir(parents=True, exist_ok=True)
        _write_atomic(out_dir / "orbit.json", json.dumps(_jsonable(summary), indent=2))
        if res.converged:
            from ..hybrid.simulate import simulate
            sim = simulate(p, hops=1, x0=res.touchdown_state)
            sim.trajectory.save(out_dir / "orbit_trajectory.csv")
    if args.json:
        print(json.dumps(_jsonable(summary), indent=2))
    else:
        _print_human(summary)
    return 0 if res.converged else 1


def _nearest_case(p) -> str | None:
    """The shipped case whose K_v is nearest (a guess for --set runs)."""
    best, dist = None, math.inf
    for name, over in p.cases.items():
        kv = over.get("control.Kv")
        if kv is not None and abs(kv - p.control.Kv) < dist:
            best, dist = name, abs(kv - p.control.Kv)
    return best


def _print_human(s: dict) -> None:
    print(f"status: {s['status']}  (|residual| = {s['residual_norm']:.2e}, "
          f"{s['iterations']} Newton iterations)")
    if "period" in s:
        rows = [("period t_per", s["period"], "s"), ("flight fraction t_F/t_per",
                s["flight_fraction"], ""), ("mean velocity", s["mean_velocity"], "m/s"),
                ("apex height z_A,max", s["apex_height"], "m"),
                ("apex CoM height z_G,max", s["apex_com_height"], "m"),
                ("CMSKE T_c", s["cmske"], "J"), ("T_c / T", s["cmske_ratio"], ""),
                ("theta_r range", s["theta_r_range_deg"], "deg"),
                ("min ankle height z_B", s["min_ankle_height"], "m"),
                ("x_A - x_G at touchdown", s["toe_ahead_of_com"], "m"),
                ("peak vertical force", s["peak_vertical_force"], "N"),
                ("friction needed (15)", s["friction_needed"], ""),
                ("energy at touchdown", s["energy_before_impact"], "J")]
        for name, val, unit in rows:
            print(f"  {name:28s} {val:12.5g} {unit}")
    if "spectral_radius" in s:
        print(f"stable: {s['stable']}  (spectral radius of the nontrivial multipliers "
              f"{s['spectral_radius']:.6f})")
        print("nontrivial multipliers:")
        for re, im in s["nontrivial_multipliers"]:
            print(f"  {re:+.6f} {im:+.6f}i   |mu| = {math.hypot(re, im):.3e}")
        print("trivial: " + ", ".join(f"{t['reason']} ({t['value'][0]:+.2e})"
                                      for t in s["trivial_multipliers"]))
    if "fd_multiplier_max_abs_diff" in s:
        print(f"finite-difference check: max |mu_var - mu_fd| = "
              f"{s['fd_multiplier_max_abs_diff']:.2e}")
