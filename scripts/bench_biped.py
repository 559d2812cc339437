#!/usr/bin/env python
"""Time one variational step period (``prob.monodromy``) of the running biped near its orbit
with three Jacobian paths, in one process, and show where the time goes (cProfile).

    python scripts/bench_biped.py [--steps 10] [--repeats 3] [--no-profile] [--top 12]

The state: ``--steps`` simulated steps from the description's start
(hopleg_pin/data/biped_deleva1996_male.toml), the last pre-strike state. The paths:

- analytic:      the field's Jacobian analytic, the controller's ``torques_jacobian`` too;
- controller_fd: the field's analytic, the controller's by the runner's central differences
                 of its torques (``torques_jacobian`` hidden: what the biped had before);
- fd:            ``hopleg_pin.robot.walker.JACOBIANS = "fd"``: the whole field differenced.

The paths are interleaved per repeat so that machine load hits them alike; each entry is the
median over ``repeats`` of the process (CPU) time of one period. The monodromies of the
three paths are compared (max difference relative to max |M|). The profile is of one period
per path, in the categories of scripts/bench_robot.py.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

import hopleg_pin.robot.walker as walker_mod
from hopleg_pin.biped.control import RunningLaws
from hopleg_pin.robot.api import robot_params
from hopleg_pin.robot.orbit import orbit_problem, system_for
from hopleg_pin.robot.simulate import simulate_steps

ROOT = Path(__file__).resolve().parents[1]
BIPED = ROOT / "hopleg_pin" / "data" / "biped_deleva1996_male.toml"
sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_robot import profile  # noqa: E402  (the same profile categories)

PATHS = ("analytic", "controller_fd", "fd")


class _NoJacobian(RunningLaws):
    """The biped's laws without their torques_jacobian: the runner differences them."""
    torques_jacobian = None


def problems(params) -> dict:
    """One section problem per path (their mode caches apart)."""
    out = {p: orbit_problem(params) for p in PATHS}
    out["controller_fd"].system.controller.__class__ = _NoJacobian
    return out


def one_period(prob, u, path: str):
    walker_mod.JACOBIANS = "fd" if path == "fd" else "analytic"
    t = time.process_time()
    M, _, run = prob.monodromy(u)
    return time.process_time() - t, M, run


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--no-profile", action="store_true")
    ap.add_argument("--top", type=int, default=12)
    a = ap.parse_args(argv)
    params = robot_params(BIPED)
    t = time.process_time()
    sim = simulate_steps(system_for(params), a.steps)
    print(f"start: {a.steps} simulated steps ({sim.status.name}) in "
          f"{time.process_time() - t:.1f} s CPU")
    x = sim.pre_strike[-1]
    probs = problems(params)
    u = probs["analytic"].unknowns_of(x)
    for p in PATHS:
        probs[p].unknowns_of(x)
    times = {p: [] for p in PATHS}
    Ms = {}
    for _ in range(a.repeats):
        for p in PATHS:
            dt, Ms[p], run = one_period(probs[p], u, p)
            times[p].append(dt)
    med = {p: statistics.median(v) for p, v in times.items()}
    n = probs["analytic"].system.state_dim
    print(f"== biped: {n} states, {len(run.arcs)} arcs, "
          f"{sum(len(arc.t) for arc in run.arcs)} accepted steps, "
          f"modes {[(arc.mode.phase, arc.mode.state) for arc in run.arcs]}")
    for p in PATHS:
        print(f"  one period ({p:13s}) {med[p]:8.3f} s CPU  (median of {a.repeats}: "
              f"{', '.join(f'{t:.3f}' for t in times[p])})")
    scale = max(1.0, np.abs(Ms["fd"]).max())
    for p in PATHS[1:]:
        d = np.abs(Ms["analytic"] - Ms[p]).max() / scale
        print(f"  {p} / analytic: {med[p] / med['analytic']:6.1f} x   "
              f"max |M_analytic - M_{p}| / max|M| = {d:.1e}")
    if not a.no_profile:
        for p in PATHS:
            walker_mod.JACOBIANS = "fd" if p == "fd" else "analytic"
            print(f"  profile ({p}):")
            print(profile(probs[p], u, a.top))
    walker_mod.JACOBIANS = "analytic"


if __name__ == "__main__":
    main()
