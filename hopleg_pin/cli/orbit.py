"""``hopleg orbit``: find the relative periodic orbit, its Floquet multipliers and indicators."""

from __future__ import annotations

import json
import math
from pathlib import Path

from .common import (CliError, add_common, add_guess, guess_from_args, jsonable, out_dir,
                     params_from_args, say, write_atomic)

__all__ = ["add_parser", "run", "orbit_summary"]


def add_parser(sub) -> None:
    sp = sub.add_parser("orbit", help="periodic orbit by shooting, Floquet multipliers, "
                                      "indicators")
    add_common(sp)
    sp.add_argument("--check-fd", action="store_true",
                    help="also compute the section map Jacobian by finite differences and "
                         "compare the multipliers")
    add_guess(sp)
    sp.add_argument("--from-scratch", action="store_true",
                    help="ignore the cached guess: simulate to the orbit, else homotopy "
                         "(a robot description: its stored orbits ignored, its start "
                         "simulated)")
    sp.add_argument("--checkpoint", metavar="FILE",
                    help="homotopy checkpoint (default: ~/.cache/hopleg/homotopy-<digest>.json); "
                         "an interrupted homotopy resumes from it")
    sp.add_argument("--out", metavar="DIR", help="write orbit.json and the orbit trajectory")
    sp.add_argument("--steps", type=int, default=1, metavar="K",
                    help="a robot description's return map of K steps (2: the period-two "
                         "gait after a period doubling); the leg: 1")
    sp.add_argument("--sensitivity", metavar="P1,P2",
                    help="derivatives of the orbit's indicators with respect to these "
                         "parameter paths, e.g. control.Kv,control.P_Pi (docs/tuning.md)")
    sp.set_defaults(func=run)


def orbit_summary(res, params) -> dict:
    from ..leg.feasibility import is_feasible
    from ..leg.params import params_to_dict
    from ..studies.orbit import orbit_indicators
    out = dict(status=res.status.value, converged=res.converged, stable=res.stable,
               feasible=None,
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
    # beside ``stable``: the orbit of the model may pass the ankle through the ground
    out["feasible"] = None if res.hop is None else is_feasible(res.hop.min_ankle_height)
    if res.fd_multipliers is not None:
        out.update(fd_multipliers=[[z.real, z.imag] for z in res.fd_multipliers],
                   fd_multiplier_max_abs_diff=res.fd_multiplier_max_abs_diff)
    return out


def run(args) -> int:
    from . import robot
    if robot.is_robot(args):   # a robot description: the generic machinery
        return robot.orbit(args)
    from ..leg.params import params_to_dict
    from ..studies.start import start_orbit

    if args.steps != 1:
        raise CliError(f"--steps: got {args.steps}; allowed: 1 for the leg (K steps are for "
                       f"a robot description, --config with a [model] table)")
    p = params_from_args(args)
    out = out_dir(args.out)
    if args.checkpoint:
        out_dir(str(Path(args.checkpoint).parent), "--checkpoint")
        if Path(args.checkpoint).is_dir():
            raise CliError(f"--checkpoint: {args.checkpoint!r} is a directory; allowed: a "
                           f"file path such as {str(Path(args.checkpoint) / 'homotopy.json')!r}")
    sens_paths = _sensitivity_paths(p, args.sensitivity)
    guess = guess_from_args(args)
    start = start_orbit(p, args.case, from_scratch=args.from_scratch, check_fd=args.check_fd,
                        guess=guess,
                        checkpoint=Path(args.checkpoint) if args.checkpoint else None,
                        progress=say)
    if not start.converged:
        # start.last_converged, if any, is at *other* parameters: reported as such, never
        # as the requested orbit
        fail = dict(status=start.detail or start.status.value, converged=False, stable=None,
                    feasible=None,
                    message=start.message, parameters=params_to_dict(p), **start.record())
        last = start.last_converged
        if last is not None and last.params is not None:
            fail["last_converged_on_the_path"] = orbit_summary(last, last.params)
        print(json.dumps(jsonable(fail), indent=2) if args.json else
              f"status: {fail['status']}\n{start.message}\n(no orbit at the requested "
              f"parameters)")
        return 1
    res = start.orbit
    summary = orbit_summary(res, p)
    summary.update(start.record())
    if sens_paths:
        summary["sensitivities"], summary["sensitivity_steps"] = \
            _sensitivities(p, res, sens_paths)
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        write_atomic(out / "orbit.json", json.dumps(jsonable(summary), indent=2))
        from ..leg.hybrid.simulate import simulate
        sim = simulate(p, hops=1, x0=res.touchdown_state)
        sim.trajectory.save(out / "orbit_trajectory.csv")
    if args.json:
        print(json.dumps(jsonable(summary), indent=2))
    else:
        print(f"route: {summary['route']}")
        _print_human(summary)
    return 0 if res.converged else 1


def _sensitivity_paths(p, text):
    if not text:
        return []
    from ..studies.sensitivity import check_path
    paths = [s.strip() for s in text.split(",") if s.strip()]
    for path in paths:
        check_path(p, path, "--sensitivity")
    return paths


def _sensitivities(p, res, paths) -> tuple[dict, dict]:
    """({path: {value name: d value / d p}}, {path: finite-difference step}) at the
    converged orbit (studies/sensitivity.py)."""
    from ..studies.orbit import OrbitProblem, unknowns_of
    from ..studies.sensitivity import orbit_sensitivities
    say(f"orbit: sensitivities to {', '.join(paths)}")
    s = orbit_sensitivities(OrbitProblem(p), unknowns_of(res.touchdown_state), paths)
    return {path: dict(s.derivatives[path]) for path in paths}, dict(s.steps)


def stability_line(stable: bool, radius: float) -> str:
    """The stability verdict with its threshold: the orbit is asymptotically stable when
    every nontrivial multiplier lies inside the unit circle (spectral radius < 1)."""
    # six decimals, unless they would round a radius next to 1 onto it
    r = f"{radius:.6f}" if abs(radius - 1.0) >= 5e-7 else f"{radius:.12g}"
    if stable:
        return (f"stable: yes: all nontrivial multipliers inside the unit circle (spectral "
                f"radius {r} < 1)")
    return (f"stable: no: a nontrivial multiplier on or outside the unit circle (spectral "
            f"radius {r} >= 1)")


def print_multipliers(s: dict, heading: str = "nontrivial multipliers:") -> None:
    """The nontrivial multipliers, the trivial ones with their reasons and, when the orbit
    JSON ``s`` has it, the finite-difference check (the leg's and a robot's orbit)."""
    print(heading)
    for re, im in s["nontrivial_multipliers"]:
        print(f"  {re:+.6f} {im:+.6f}i   |mu| = {math.hypot(re, im):.3e}")
    print("trivial: " + ", ".join(f"{t['reason']} ({t['value'][0]:+.2e})"
                                  for t in s["trivial_multipliers"]))
    if "fd_multiplier_max_abs_diff" in s:
        print(f"finite-difference check: max |mu_var - mu_fd| = "
              f"{s['fd_multiplier_max_abs_diff']:.2e}")


def _print_human(s: dict) -> None:
    from ..leg.feasibility import feasibility_text
    print(f"status: {s['status']}  (|residual| = {s['residual_norm']:.2e}, "
          f"{s['iterations']} Newton iterations)")
    if "period" in s:
        rows = [("period t_per", s["period"], "s"), ("flight fraction t_F/t_per",
                s["flight_fraction"], ""), ("mean velocity", s["mean_velocity"], "m/s"),
                ("apex height z_A,max", s["apex_height"], "m"),
                ("apex CoM height z_G,max", s["apex_com_height"], "m"),
                ("CMSKE T_c", s["cmske"], "J"), ("T_c / T", 100.0 * s["cmske_ratio"], "%"),
                ("theta_r range", s["theta_r_range_deg"], "deg"),
                ("min ankle height z_B", s["min_ankle_height"], "m"),
                ("x_A - x_G at touchdown", s["toe_ahead_of_com"], "m"),
                ("peak vertical force", s["peak_vertical_force"], "N"),
                ("friction needed (15)", s["friction_needed"], ""),
                ("energy at touchdown", s["energy_before_impact"], "J")]
        for name, val, unit in rows:
            print(f"  {name:28s} {val:12.5g} {unit}")
    if "spectral_radius" in s:
        print(stability_line(s["stable"], s["spectral_radius"]))
    if "min_ankle_height" in s:
        print(f"feasible: {feasibility_text(s['min_ankle_height'])}")
    if "spectral_radius" in s:
        print_multipliers(s)
    for path, d in s.get("sensitivities", {}).items():
        print(f"d/d {path} (step {s['sensitivity_steps'][path]:.3g}): " + ", ".join(
            f"{k} {d[k]:+.4g}" for k in ("mean_velocity", "cmske_ratio", "spectral_radius",
                                         "apex_height", "min_ankle_height",
                                         "cost_of_transport") if k in d))
