"""One period of a case's orbit, from lift-off (G2F) to the next lift-off, as the paper's
Figs. 4-6 show it: flight, the F2G impact, stance.

The orbit is found by the commands' start policy (``studies/start.py``: Newton from the
cached touchdown state of ``hopleg_pin/data/orbit_cache.json`` first, one variational
period when the cache is exact), or
taken from an ``orbit.json`` written by ``hopleg orbit --out``. One hop is simulated from
its touchdown state; the G2F-to-G2F period is that hop's flight followed by its stance
shifted by one period in time and by the hop's advance in x_A (a relative periodic orbit:
the next stance is this one translated).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .common import PlotError

__all__ = ["OrbitPeriod", "orbit_period", "orbit_period_from_file"]


@dataclass(frozen=True)
class OrbitPeriod:
    """Samples of one period, t = 0 at G2F (lift-off); paper coordinates, SI units."""

    case: str
    t: np.ndarray              # s
    q: np.ndarray              # (N, 6)
    v: np.ndarray              # (N, 6)
    phase: np.ndarray          # 'flight' / 'stance'
    i_pre: int                 # index of the last flight sample (just before F2G)
    i_post: int                # index of the first stance sample (just after F2G)
    period: float              # s
    advance: float             # m, x_A gained over one period
    hop: object                # the orbit's Hop record (indicators)
    spectral_radius: float
    stable: bool
    params: object             # Params
    source: str

    @property
    def t_f2g(self) -> float:
        return float(self.t[self.i_pre])


#: smallest time between kept samples [s]: the run's samples (a 1 ms grid plus every
#: integrator step) thinned so that the figures' CSVs stay small; the phase boundaries
#: (G2F, the samples either side of F2G, the end) are always kept
SPACING = 2.5e-3


def _thin(t: np.ndarray, always: set, spacing: float) -> np.ndarray:
    """Indices of the samples kept: the ``always`` ones and, between them, each sample at
    least ``spacing`` after the last kept one."""
    keep, last = [], -np.inf
    for i, ti in enumerate(t):
        if i in always or ti - last >= spacing - 1e-12:
            keep.append(i)
            last = ti
    return np.array(keep)


def _period_from_touchdown(params, x0: np.ndarray, case: str, hop, radius: float,
                           stable: bool, source: str, spacing: float = SPACING) -> OrbitPeriod:
    from ..leg.hybrid.simulate import simulate
    sim = simulate(params, hops=1, x0=x0)
    if sim.status.value != "completed" or not sim.hops:
        raise PlotError(f"case {case}: one period from the orbit's touchdown state ended "
                        f"{sim.status.value} ({sim.message})")
    tr = sim.trajectory
    h = sim.hops[0]
    T = h.period
    t_lo = h.stance_time
    advance = h.mean_velocity * T
    fl = (tr.phase == "flight") & (tr.t >= t_lo - 1e-12) & (tr.t <= T + 1e-12)
    st = (tr.phase == "stance") & (tr.t <= t_lo + 1e-12)
    shift = np.zeros(6)
    shift[0] = advance
    t = np.concatenate([tr.t[fl] - t_lo, tr.t[st] + T - t_lo])
    q = np.vstack([tr.q[fl], tr.q[st] + shift])
    v = np.vstack([tr.v[fl], tr.v[st]])
    phase = np.concatenate([tr.phase[fl], tr.phase[st]])
    i_pre = int(np.count_nonzero(fl)) - 1
    keep = _thin(t, {0, i_pre, i_pre + 1, len(t) - 1}, spacing)
    t, q, v, phase = t[keep], q[keep], v[keep], phase[keep]
    i_pre = int(np.searchsorted(keep, i_pre))
    return OrbitPeriod(case, t, q, v, phase, i_pre, i_pre + 1, T, advance,
                       hop if hop is not None else h, radius, stable, params, source)


def orbit_period(case: str, params=None, progress=None) -> OrbitPeriod:
    """The orbit of ``case`` (A, B, C of the parameter set, default the paper's) found by
    the commands' start policy (Newton from the cached touchdown state first), analysed,
    and one period of it."""
    from ..leg.params import load_params
    from ..studies.start import start_orbit
    base = params or load_params()
    if case not in base.cases:
        raise PlotError(f"case: {case!r} is not a case of the parameter set; allowed: "
                        f"{', '.join(base.cases)}")
    p = base.case(case)
    st = start_orbit(p, case, progress=progress)
    if not st.converged:
        raise PlotError(f"case {case}: no orbit found ({st.message})")
    res = st.orbit
    return _period_from_touchdown(p, res.touchdown_state, case, res.hop,
                                  float(res.spectral_radius), bool(res.stable),
                                  f"orbit of case {case} (start policy: {st.route}; "
                                  f"hopleg_pin/data/orbit_cache.json)")


def orbit_period_from_file(path: Path) -> OrbitPeriod:
    """One period of the orbit an ``hopleg orbit --out DIR`` wrote (DIR/orbit.json)."""
    import json
    from ..config import ParameterError
    from ..leg.params import params_from_dict
    f = Path(path)
    if f.is_dir():
        f = f / "orbit.json"
    try:
        d = json.loads(f.read_text())
        x0 = np.array(d["touchdown_state"], dtype=float)
        params = params_from_dict({k: v for k, v in d["parameters"].items()
                                   if k not in ("source",)}, source=str(f))
    except OSError as e:
        raise PlotError(f"{f}: cannot read ({e.strerror})") from None
    except (ValueError, KeyError, TypeError, ParameterError) as e:
        raise PlotError(f"{f}: not an orbit.json of hopleg orbit --out ({e})") from None
    if not d.get("converged", False) or x0.shape != (12,):
        raise PlotError(f"{f}: holds no converged orbit; allowed: the orbit.json of a "
                        f"converged hopleg orbit --out")
    radius = d.get("spectral_radius", math.nan)
    return _period_from_touchdown(params, x0, f"the orbit of {f}", None, float(radius),
                                  bool(d.get("stable")), str(f))
