"""The walk into a study's range from a parameter value outside it.

``hopleg sweep --case A --param control.Kv --from 0.7 --to 0.8`` asks for A's family over a
range that does not hold A's own K_v = 0.4. The sweep then first walks A's branch from 0.4
to the nearer end of the range, 0.7, with the sweep's own walker (pseudo-arclength, steps
of about the sweep's step, landing on 0.7 exactly), and sweeps the range from the orbit it
arrives at. A Newton solve at 0.7 from A's orbit could land on another orbit; the walk stays
on A's branch. It makes no jump: where the branch folds back or ends before the range, the
walk stops and says where.

The orbits of the walk are not points of the sweep (only the requested range's are). With
an output directory the arrival is recorded in ``walk_in.json``, so that a resumed study
does not walk again.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from ..analysis import ArclengthStatus, PointKind, pseudo_arclength
from ..errors import InputError
from ..files import write_atomic
from ..config import get_path, replace_path
from ..leg.params import Params
from ..leg.cache import params_digest
from .continuation import OrbitBranch
from .orbit import SCALE, state_of, unknowns_of

__all__ = ["WalkIn", "nearest_end", "walk_to", "walk_into_range", "RECORD"]

#: the file of an output directory that records a finished walk-in
RECORD = "walk_in.json"


@dataclass(frozen=True)
class WalkIn:
    """A walk of ``path`` from ``start`` (the parameter set's own value) to ``end`` (the
    end of the range nearer to it): the touchdown state arrived at and the number of orbits
    the walk made on the way."""

    path: str
    start: float
    end: float
    touchdown_state: tuple
    orbits: int
    params_digest: str = ""

    def to_dict(self) -> dict:
        d = asdict(self)
        d["touchdown_state"] = list(self.touchdown_state)
        return d


def nearest_end(v0: float, lo: float, hi: float) -> float | None:
    """The end of [lo, hi] nearer to ``v0``, or None when ``v0`` lies inside."""
    if lo <= v0 <= hi:
        return None
    return lo if v0 < lo else hi


def walk_to(params: Params, path: str, target: float, guess, step: float, *,
            progress: Callable[[str], None] | None = None) -> WalkIn:
    """Walk the branch of the orbit of ``params`` (``guess``: a touchdown state near it)
    in ``path`` to ``target``; an :class:`InputError` naming where the walk stopped if the
    branch does not reach it."""
    say = progress or (lambda m: None)
    v0 = float(get_path(params, path))
    orbit = OrbitBranch(lambda v: replace_path(params, path, v))
    g = np.asarray(guess, dtype=float)
    start = orbit.solve(unknowns_of(g) if g.size == 12 else g, v0)
    if not start.converged:
        raise InputError(f"{path}: no orbit at its own value {v0:g} to walk from "
                         f"({start.status.value}: {start.message})")
    n = max(1, math.ceil(abs(target - v0) / step))
    walked = [0]

    def counted(pt) -> None:
        walked[0] += pt.kind is not PointKind.START     # the start is the case's own orbit

    # the sweep's step sizes (p_scale=None: ds in parameter units along the start tangent)
    res = pseudo_arclength(
        orbit.F, start.u, v0, p_end=float(target), scale=SCALE, p_scale=None, ds=step,
        ds_min=step / 64, ds_max=4 * step, max_steps=8 * n + 40, F_p=orbit.F_p,
        hook=orbit.info, tangent_by_fit=True, on_point=counted,
        progress=lambda m: say(f"{path}: walk-in: {m}") if m.startswith(
            ("arclength: corrector", "arclength: fold")) else None)
    if res.status is not ArclengthStatus.COMPLETED or res.end is None or \
            abs(res.end.p - target) > 1e-9 * max(1.0, abs(target)):
        at = res.end.p if res.end is not None else v0
        raise InputError(f"{path}: the branch from {v0:g} does not reach {target:g}: the walk "
                         f"stopped at {at:g} ({res.status.value}: {res.message}); allowed: a "
                         f"range that holds {v0:g} or that the branch reaches, or --set "
                         f"{path}=VALUE inside the range")
    x = state_of(res.end.u)
    return WalkIn(path, v0, float(target), tuple(float(v) for v in x), walked[0],
                  params_digest(params))


def _recorded(out: Path | None, record: str, params: Params, path: str,
              target: float) -> WalkIn | None:
    """The walk recorded in ``out/record`` if it is this one (same path, end and
    parameters), else None."""
    if out is None or not (Path(out) / record).is_file():
        return None
    try:
        d = json.loads((Path(out) / record).read_text())
        w = WalkIn(d["path"], float(d["start"]), float(d["end"]),
                   tuple(float(v) for v in d["touchdown_state"]), int(d.get("orbits", 0)),
                   d["params_digest"])
    except (OSError, ValueError, KeyError, TypeError):
        return None     # a damaged record: walk again
    same = (w.path == path and w.end == float(target) and len(w.touchdown_state) == 12 and
            w.params_digest == params_digest(params))
    return w if same else None


def walk_into_range(params: Params, path: str, lo: float, hi: float, step: float, guess, *,
                    who: str, command: str, out: Path | None = None,
                    record: str = RECORD, progress: Callable[[str], None] | None = None
                    ) -> tuple[Params, tuple, WalkIn | None]:
    """(the parameters to study from, a touchdown state at them, the walk made or None):
    ``params`` and ``guess`` unchanged when ``path``'s value lies in [lo, hi]; else the
    parameters at the nearer end and the orbit the walk arrived at there (``who``: whose
    value it is, e.g. "the case's"; ``command``: the prefix of the messages; ``record``:
    the file in ``out`` that records the walk, one per walk of a study)."""
    say = progress or (lambda m: None)
    v0 = float(get_path(params, path))
    end = nearest_end(v0, lo, hi)
    if end is None:
        return params, tuple(guess), None
    say(f"{command}: {who} {path} = {v0:g} is outside [{lo:g}, {hi:g}]: walking from it to "
        f"{end:g} first (along its branch; the orbits on the way are not reported)")
    w = _recorded(out, record, params, path, end)
    if w is not None:
        say(f"{command}: the walk to {path} = {end:g} was made before ({record}): resuming")
    else:
        w = walk_to(params, path, end, guess, step, progress=say)
        say(f"{command}: reached {path} = {end:g} on the branch ({w.orbits} orbits on the "
            f"way)")
        if out is not None:
            write_atomic(Path(out) / record, json.dumps(w.to_dict(), indent=2) + "\n")
    return replace_path(params, path, end), w.touchdown_state, w
