"""The slip study beyond the paper (docs/beyond.md, ``hopleg plot slip``): for cases A, B, C the
friction the sticking (mu = inf) orbit needs, and what a lower mu does: hops simulated from
that orbit's cached touchdown state at each mu of :data:`MUS`.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

from ..leg.hybrid.simulate import simulate
from ..config import replace_path
from ..leg.params import load_params
from ..leg.cache import load_cache
from .orbit import UNKNOWNS

__all__ = ["MUS", "needed", "below", "slip_study"]

MUS = (3.0, 2.0, 1.5, 1.0, 0.8, 0.6, 0.45, 0.3)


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
    # the last stance's contact events (touchdown ... lift-off), e.g. slide, stick, slip
    names = [e.name for e in sim.run.events]
    tds_i = [i for i, n in enumerate(names) if n == "touchdown"]
    i0 = tds_i[-2] if len(tds_i) >= 2 else (tds_i[-1] if tds_i else 0)
    seq = [n for n in names[i0:] if n in ("touchdown", "stick", "slip", "liftoff")]
    if seq and seq[0] == "touchdown" and sim.run.events[i0].mode_after is not None and \
            len(sim.run.events[i0].mode_after) > 4:
        seq[0] = "touchdown (sliding impact)"
    return dict(mu=mu, status=sim.status.value, message=sim.message, hops=len(hs),
                last_stance_events=seq[:-1] if seq[-1:] == ["touchdown"] and len(seq) > 1
                else seq,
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


def slip_study(cases: str = "ABC", mus=MUS, hops: int = 12,
               progress: Callable[[str], None] | None = None) -> dict:
    """{case: {needed: ..., below: [one run per mu]}}; JSON-ready (inf/nan -> None)."""
    say = progress or (lambda m: None)
    out = {}
    for case in cases:
        say(f"slip study: case {case}: the friction the sticking orbit needs")
        runs = []
        for mu in mus:
            say(f"slip study: case {case}, mu = {mu:g}, {hops} hops")
            runs.append(below(case, mu, hops))
        out[case] = dict(needed=needed(case), below=runs)
    return _finite(out)


def _finite(v):
    if isinstance(v, dict):
        return {k: _finite(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_finite(x) for x in v]
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v
