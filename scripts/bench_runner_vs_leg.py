#!/usr/bin/env python
"""The running biped's cached orbit solve beside the leg's, in one process, and where the
time goes (cProfile).

    python scripts/bench_runner_vs_leg.py [--repeats 3] [--no-profile] [--top 14]

- leg:   what ``hopleg orbit --case A`` does: ``studies.start.start_orbit`` on the paper's
         table, case A (Newton from the cached orbit of these exact parameters, then the
         multipliers and the hop's indicators);
- biped: what ``hopleg orbit --config hopleg_pin/data/biped_deleva1996_male.toml --case
         run`` does: ``robot.start.start_gait`` (Newton from the stored orbit of these
         exact parameters, then the multipliers and the step record).

Each is timed twice: the library solve alone ("solve") and the whole command, run through
``hopleg_pin.cli.main`` with its output swallowed ("command": argument parsing, loading
the parameters, the solve, the JSON). Imports are excluded (a warm-up run of each first).
The cases are interleaved per repeat (leg, biped, leg, ...) so that machine load hits them
alike; each entry is the median over ``repeats`` of the wall time (the CPU time beside it).
The counts say what each solve does: Newton iterations, hybrid runs with and without the
variational equations, their arcs and integrator steps, the residual evaluations.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BIPED = ROOT / "hopleg_pin" / "data" / "biped_deleva1996_male.toml"
sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_robot import _categories, profile_call  # noqa: E402  (the same profile)

import hopleg_pin.hybrid.engine as engine  # noqa: E402
from hopleg_pin.cli import main as cli_main  # noqa: E402

LEG_ARGV = ["orbit", "--case", "A", "--json"]
BIPED_ARGV = ["orbit", "--config", str(BIPED), "--case", "run", "--json"]


def leg_solve():
    from hopleg_pin.leg.params import load_params
    from hopleg_pin.studies.start import start_orbit
    st = start_orbit(load_params().case("A"), "A")
    return st.orbit


def biped_solve():
    from hopleg_pin.robot.api import robot_params
    from hopleg_pin.robot.start import start_gait
    st = start_gait(robot_params(BIPED, "run"))
    return st.orbit


def leg_command():
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        assert cli_main(LEG_ARGV) == 0


def biped_command():
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        assert cli_main(BIPED_ARGV) == 0


class Counts:
    """Hybrid runs (variational or not), their arcs and integrator steps during a call."""

    def __init__(self):
        self.runs = {True: 0, False: 0}
        self.arcs = {True: 0, False: 0}
        self.steps = {True: 0, False: 0}
        self._orig = engine._integrate_arc
        self._orig_run = engine.run_hybrid
        self._mods = [m for m in list(sys.modules.values())
                      if m is not None and getattr(m, "__name__", "").startswith("hopleg_pin")
                      and getattr(m, "run_hybrid", None) is engine.run_hybrid]

    def __enter__(self):
        def arc(mode, t0, x0, t_stop, rtol, atol, variational, *a, **k):
            out = self._orig(mode, t0, x0, t_stop, rtol, atol, variational, *a, **k)
            self.arcs[variational] += 1
            self.steps[variational] += len(out[0]) - 1
            return out

        def run(*a, **k):
            self.runs[bool(k.get("variational", False))] += 1
            return self._orig_run(*a, **k)
        engine._integrate_arc = arc
        for m in self._mods:
            m.run_hybrid = run
        return self

    def __exit__(self, *exc):
        engine._integrate_arc = self._orig
        for m in self._mods:
            m.run_hybrid = self._orig_run

    def text(self) -> str:
        return "; ".join(f"{'variational' if v else 'plain'}: {self.runs[v]} runs, "
                         f"{self.arcs[v]} arcs, {self.steps[v]} steps" for v in (True, False))


def _extra_categories():
    def name(n, where=""):
        return lambda k: k[2] == n and where in k[0]
    return [
        ("Newton (residual, Jacobian: the variational periods)",
         name("newton_solve", "/analysis/")),
        ("integrator steps (DOP853, all runs)", name("step", "scipy/integrate")),
        ("dense output rebuilt for sampling (_build_state_dense)",
         name("_build_state_dense", "/hybrid/")),
        ("the step record (biped indicators)", name("step_record", "/biped/")),
        ("the hop's indicators (leg: hops_of_run)", name("hops_of_run", "/leg/")),
        ("floquet (eigenvalues, trivial multipliers)", name("floquet", "/orbit.py")),
        ("chart Jacobian (central differences)", name("chart_jacobian", "")),
        ("reset Jacobians (central differences)", name("reset_jacobian", "")),
        ("RigidModel built (URDF, Pinocchio model)", name("__init__", "/robot/model.py")),
        ("parameters loaded", lambda k: k[2] in ("robot_params", "load_params") and
         ("/robot/api.py" in k[0] or "/leg/params.py" in k[0])),
        ("JSON summary (gait_summary / orbit_summary)",
         lambda k: k[2] in ("gait_summary", "orbit_summary") and "/cli/" in k[0]),
    ]


def timed(fn):
    w, c = time.perf_counter(), time.process_time()
    out = fn()
    return time.perf_counter() - w, time.process_time() - c, out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--no-profile", action="store_true")
    ap.add_argument("--top", type=int, default=14)
    a = ap.parse_args(argv)
    jobs = {"leg solve": leg_solve, "biped solve": biped_solve,
            "leg command": leg_command, "biped command": biped_command}
    for fn in jobs.values():            # warm-up: the imports, the lazy ones too
        fn()
    for name, fn in (("leg", leg_solve), ("biped", biped_solve)):
        with Counts() as c:
            res = fn()
        print(f"== {name}: {res.iterations} Newton iterations, |r| = {res.residual_norm:.1e}, "
              f"radius {res.spectral_radius:.6f}; {c.text()}")
    wall = {k: [] for k in jobs}
    cpu = {k: [] for k in jobs}
    for _ in range(a.repeats):
        for k, fn in jobs.items():
            w, c, _ = timed(fn)
            wall[k].append(w)
            cpu[k].append(c)
    med = {k: statistics.median(v) for k, v in wall.items()}
    print(f"== wall time, median of {a.repeats} (CPU beside it)")
    for k in jobs:
        print(f"  {k:14s} {med[k]:7.3f} s  (CPU {statistics.median(cpu[k]):7.3f} s; "
              f"{', '.join(f'{t:.3f}' for t in wall[k])})")
    print(f"  ratio biped / leg: solve {med['biped solve'] / med['leg solve']:.2f} x, "
          f"command {med['biped command'] / med['leg command']:.2f} x")
    if not a.no_profile:
        for k in ("leg solve", "biped solve"):
            print(f"== profile ({k}):")
            print(profile_call(jobs[k], a.top, _extra_categories() + _categories()))


if __name__ == "__main__":
    main()
