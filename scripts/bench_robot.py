#!/usr/bin/env python
"""Time one variational period (``prob.monodromy``) of three robot descriptions at their
orbits, with the vector-field Jacobians analytic and by central differences, in one
process, and show where the time goes (cProfile).

    python scripts/bench_robot.py [--repeats 1] [--only leg,hopper,compass] [--no-profile]
                                  [--old TREE]

    git archive <commit> hopleg_pin | tar -x -C /tmp/old   # --old /tmp/old: that version too

- leg: the paper's leg as a runner description (hopleg_pin/data/zelei2019_description.toml)
  at case A's orbit (the leg's own orbit mapped to Pinocchio coordinates);
- hopper: the vertical hopper (examples/hopper.toml) at its orbit (start_gait);
- compass: the compass gait (hopleg_pin/data/compass_gait.toml) at its orbit (start_gait).

The Jacobian path is ``hopleg_pin.robot.walker.JACOBIANS`` ("analytic" or "fd"), switched
here per timing; with ``--old TREE`` the hopleg_pin of TREE (loaded as ``hopleg_old``, as
scripts/bench_ab.py does) is timed too ("before"). The paths are interleaved (fd, analytic,
before, fd, ...) so that machine load hits them alike; each entry is the median over
``repeats`` of the process (CPU) time of one period, which a shared machine disturbs less
than wall time. The profile is of one period per
path; its categories are cumulative times (they overlap: the Jacobian calls the laws).
cProfile does not see Pinocchio's (Boost.Python) calls: their time is the own time of the
RigidModel methods that make them.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import hopleg_pin.robot.walker as walker_mod
from hopleg_pin.robot.description import load_robot
from hopleg_pin.robot.orbit import orbit_problem

ROOT = Path(__file__).resolve().parents[1]
LEG = ROOT / "hopleg_pin" / "data" / "zelei2019_description.toml"
HOPPER = ROOT / "examples" / "hopper.toml"
COMPASS = ROOT / "hopleg_pin" / "data" / "compass_gait.toml"
PATHS = [p for p in ("fd", "analytic") if p == "fd" or hasattr(walker_mod, "JACOBIANS")]
OLD = None                                   # the --old version's package


def _load_old(tree: Path):
    tmp = Path(tempfile.mkdtemp(prefix="hopleg_robot_ab_"))
    shutil.copytree(Path(tree) / "hopleg_pin", tmp / "hopleg_old")   # imports are relative
    sys.path.insert(0, str(tmp))
    import hopleg_old
    return hopleg_old


def _old_problem(path: Path):
    from importlib import import_module
    desc = import_module("hopleg_old.robot.description")
    orb = import_module("hopleg_old.robot.orbit")
    return orb.orbit_problem(desc.load_robot(path))


def set_path(path: str) -> None:
    if hasattr(walker_mod, "JACOBIANS"):
        walker_mod.JACOBIANS = path


def leg_case():
    import hopleg_pin as hl
    from hopleg_pin.leg.body.coords import state_to_pin
    leg = hl.orbit(case="A")
    x = np.concatenate(state_to_pin(np.array(leg.touchdown_state)))
    return LEG, orbit_problem(load_robot(LEG)), x


def start_case(path: Path):
    from hopleg_pin.robot.start import start_gait
    p = load_robot(path)
    g = start_gait(p, analyse=False)
    if not g.converged:
        raise SystemExit(f"{path}: no orbit ({g.message})")
    return path, orbit_problem(p), np.asarray(g.orbit.touchdown_state, dtype=float)


CASES = {"leg": leg_case, "hopper": lambda: start_case(HOPPER),
         "compass": lambda: start_case(COMPASS)}


def one_period(prob, u):
    t = time.process_time()
    M, _, run = prob.monodromy(u)
    return time.process_time() - t, M, run


#: (label, how a pstats entry (file, line, name) is recognised) of the profile categories
def _categories():
    def robot(*names):
        return lambda k: k[2] in names and "/robot/" in k[0]
    return [
        ("jacobian (the mode's, per integrator stage)",
         robot("jacobian", "rhs_and_jacobian", "rhs_jacobian")),
        ("rhs (the mode's law, all callers)", robot("mode_rhs", "rhs")),
        ("controller torques", lambda k: k[2] == "torques" and "/robot/" not in k[0]),
        ("controller torques_jacobian", lambda k: k[2] == "torques_jacobian"
         and "/robot/" not in k[0]),
        ("central_differences", lambda k: k[2] == "central_differences"),
        ("RigidModel accelerations (+ derivatives)", lambda k: "/robot/model.py" in k[0] and (
            "acceleration" in k[2])),
    ]


def profile(prob, u, top: int):
    """The profile of one period: ``prob.monodromy(u)``."""
    return profile_call(lambda: prob.monodromy(u), top)


def profile_call(fn, top: int, categories=None) -> str:
    """The profile of ``fn()`` in ``categories`` (default: :func:`_categories`)."""
    pr = cProfile.Profile()
    pr.enable()
    fn()
    pr.disable()
    st = pstats.Stats(pr)
    total = sum(v[2] for v in st.stats.values())
    lines = [f"    total (profiled) {total:8.3f} s"]
    for label, match in (_categories() if categories is None else categories):
        # the largest matching entry: the nested ones (a mode's rhs calling the system's)
        # would count twice in a sum
        agg = sum if label.startswith("RigidModel") else max   # those do not nest
        ct = agg([v[3] for k, v in st.stats.items() if match(k)] or [0.0])
        nc = agg([v[1] for k, v in st.stats.items() if match(k)] or [0])
        if nc:
            lines.append(f"    {label:58s} {ct:8.3f} s  {100 * ct / total:5.1f} %  "
                         f"({nc} calls)")
    # cProfile does not see Boost.Python calls: Pinocchio's time is the own time of the
    # RigidModel methods that call it (with their numpy glue)
    pin_tt = sum(v[2] for k, v in st.stats.items() if "/robot/model.py" in k[0])
    lines.append(f"    {'RigidModel own time (Pinocchio calls + glue)':58s} {pin_tt:8.3f} s  "
                 f"{100 * pin_tt / total:5.1f} %")
    lines.append(f"    top {top} by own time:")
    rows = sorted(st.stats.items(), key=lambda kv: -kv[1][2])[:top]
    for (f, ln, name), (cc, nc, tt, ct, _) in rows:
        where = name if f == "~" else f"{Path(f).name}:{ln}({name})"
        lines.append(f"      {tt:7.3f} s own {ct:7.3f} s cum {nc:8d}  {where}")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--only", default="leg,hopper,compass")
    ap.add_argument("--no-profile", action="store_true")
    ap.add_argument("--top", type=int, default=12)
    ap.add_argument("--old", type=Path, default=None,
                    help="a tree with an older hopleg_pin, timed as 'before'")
    a = ap.parse_args(argv)
    paths = list(PATHS)
    if a.old is not None:
        global OLD
        OLD = _load_old(a.old)
        paths.append("before")
    names = [n for n in a.only.split(",") if n]
    results = {}
    for name in names:
        set_path(PATHS[-1])
        desc, prob, x = CASES[name]()
        u = prob.unknowns_of(x)
        probs = {p: prob for p in PATHS}
        if OLD is not None:
            probs["before"] = _old_problem(desc)
            probs["before"].unknowns_of(x)
        for p in paths:                        # warm-up (mode caches, imports)
            set_path(p)
            probs[p].monodromy(u)
        times = {p: [] for p in paths}
        Ms = {}
        for _ in range(a.repeats):
            for p in paths:
                set_path(p)
                dt, M, run = one_period(probs[p], u)
                times[p].append(dt)
                Ms[p] = M
        med = {p: statistics.median(v) for p, v in times.items()}
        results[name] = med
        n = prob.system.state_dim
        print(f"== {name}: {n} states, {len(run.arcs)} arcs, "
              f"{sum(len(arc.t) for arc in run.arcs)} accepted steps")
        for p in paths:
            print(f"  one period ({p:8s}) {med[p]:8.3f} s CPU  (median of {a.repeats})")
        if len(PATHS) == 2:
            d = np.abs(Ms["analytic"] - Ms["fd"]).max() / max(1.0, np.abs(Ms["fd"]).max())
            print(f"  ratio fd / analytic  {med['fd'] / med['analytic']:6.1f} x   "
                  f"max |M_analytic - M_fd| / max|M| = {d:.1e}")
        if "before" in paths:
            ref = "analytic" if "analytic" in paths else "fd"
            d = np.abs(Ms[ref] - Ms["before"]).max() / max(1.0, np.abs(Ms["before"]).max())
            print(f"  ratio before / {ref}  {med['before'] / med[ref]:6.1f} x   "
                  f"max |M_{ref} - M_before| / max|M| = {d:.1e}")
        if not a.no_profile:
            for p in paths:
                set_path(p)
                print(f"  profile ({p}):")
                print(profile(probs[p], u, a.top))
    set_path(PATHS[-1])
    print("== summary (one period, s of CPU)")
    ratios = [("fd", "analytic")] * (len(PATHS) == 2) + [("before", PATHS[-1])] * (
        "before" in paths)
    print("  " + "  ".join(f"{p:>9s}" for p in ["robot"] + paths)
          + "".join(f"  {b + '/' + c:>16s}" for b, c in ratios))
    for name, med in results.items():
        row = f"  {name:>9s}" + "".join(f"  {med[p]:9.3f}" for p in paths)
        row += "".join(f"  {med[b] / med[c]:14.1f} x" for b, c in ratios)
        print(row)
    if "leg" in results and len(results) > 1:
        for name, med in results.items():
            if name != "leg":
                print(f"  leg / {name} ({PATHS[-1]}): "
                      f"{results['leg'][PATHS[-1]] / med[PATHS[-1]]:.1f} x")


if __name__ == "__main__":
    main()
