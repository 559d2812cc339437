"""Slip study (issue 12, docs/beyond.md): for cases A, B, C, the friction the no-slip orbit
needs, and what a lower mu does: hops simulated from the no-slip orbit's touchdown state.

    PYTHONPATH=. python scripts/slip_study.py [--hops 12] [--out docs/studies/slip_cases.json]
"""

from __future__ import annotations

import argparse
import json
import math

import numpy as np

from hopleg_pin import load_params, replace_path
from hopleg_pin.hybrid.simulate import simulate
from hopleg_pin.studies.cache import load_cache
from hopleg_pin.studies.orbit import UNKNOWNS

MUS = (2.0, 1.0, 0.6, 0.3)


def needed(case: str) -> dict:
    """The friction the sticking orbit needs: at the impact (|P_t / P_n|), over the stance
    while F_n >= 5 % of its peak, and over the whole pushing stance (F_n > 0)."""
    p = load_params().case(case)
    sim = simulate(p, hops=1, x0=np.array(load_cache()[case]["touchdown_state"]),
                   sample_dt=1e-4)
    h, tr = sim.hops[0], sim.trajectory
    st = tr.phase == "stance"
    F = tr.contact_force[st]
    push = F[:, 1] > 0
    r = np.abs(F[push, 0] / F[push, 1])
    return dict(impulse_ratio=h.impulse_ratio, stance_force_ratio_max=h.stance_force_ratio_max,
                ratio_max_pushing=float(r.max()), Ft_at_liftoff=float(F[-1, 0]),
                mean_velocity=h.mean_velocity, period=h.period,
                stance_fraction=h.stance_time / h.period)


def below(case: str, mu: float, hops: int) -> dict:
    p = replace_path(load_params().case(case), "contact.friction", mu)
    sim = simulate(p, hops=hops, x0=np.array(load_cache()[case]["touchdown_state"]))
    hs = sim.hops
    tds = [e.x_minus for e in sim.run.events if e.name == "touchdown"]
    drift = [float(np.abs(b[UNKNOWNS] - a[UNKNOWNS]).max()) for a, b in zip(tds, tds[1:])]
    last = hs[-1] if hs else None
    return dict(mu=mu, status=sim.status.value, message=sim.message, hops=len(hs),
                touchdown_change_last=drift[-1] if drift else None,
                impact_slipped=[h.impact_slipped for h in hs],
                slip_time=[round(h.slip_time, 5) for h in hs],
                slip_distance=[round(h.slip_distance, 5) for h in hs],
                mean_velocity=[round(h.mean_velocity, 4) for h in hs],
                period=[round(h.period, 4) for h in hs],
                last=None if last is None else dict(
                    mean_velocity=last.mean_velocity, period=last.period,
                    stance_fraction=last.stance_time / last.period,
                    flight_fraction=last.flight_fraction, slip_time=last.slip_time,
                    slip_distance=last.slip_distance, cmske_ratio=last.cmske_ratio))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--hops", type=int, default=12)
    ap.add_argument("--out", default="docs/studies/slip_cases.json")
    ap.add_argument("--cases", default="ABC")
    a = ap.parse_args()
    out = {}
    for case in a.cases:
        out[case] = dict(needed=needed(case),
                         below=[below(case, mu, a.hops) for mu in MUS])
        print(case, json.dumps(out[case]["needed"]), flush=True)
        for b in out[case]["below"]:
            print(f"  mu={b['mu']}: {b['status']} after {b['hops']} hops; last "
                  f"{b['last']}", flush=True)
    with open(a.out, "w") as f:
        json.dump(out, f, indent=1, default=lambda v: None if isinstance(v, float) and
                  not math.isfinite(v) else v)


if __name__ == "__main__":
    main()
