"""A robot's stored orbits (``model.orbits``): converged touchdown states by case, each with
the digest of the parameters it converged for, as the leg's cache.

The start of a search for case ``c``: the entry converged for exactly these parameters, else
case ``c``'s own entry (then Newton starts from another parameter set's orbit, and the route
says so). ``scripts/build_robot_cache.py`` writes the file.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from pathlib import Path

import numpy as np

from ..files import write_atomic
from ..jsonable import jsonable
from .description import RobotParams

__all__ = ["cache_file", "params_digest", "cached_guess", "store_orbit"]


def cache_file(p: RobotParams) -> Path | None:
    if not p.model.orbits:
        return None
    path = Path(p.model.orbits)
    return path if path.is_absolute() else Path(p.source).parent / path


def params_digest(p: RobotParams) -> str:
    """A digest of what the orbit depends on: the model, ground, limits and controller."""
    d = dict(model=dataclasses.asdict(p.model), ground=dataclasses.asdict(p.ground),
             limits=dataclasses.asdict(p.limits),
             controller=dataclasses.asdict(p.controller) if p.controller is not None
             else None)
    # where orbits are stored, how they are drawn and judged, where a search from scratch
    # starts: none changes an orbit
    for key in ("orbits", "meshes", "feasible", "start", "start_steps"):
        d["model"].pop(key, None)
    if not d["model"].get("heel"):         # heels that are no contacts change no orbit
        d["model"].pop("heel", None)
        d["model"].pop("heels", None)
    return hashlib.sha256(json.dumps(jsonable(d), sort_keys=True).encode()).hexdigest()[:16]


def _entries(p: RobotParams) -> dict:
    path = cache_file(p)
    if path is None or not path.is_file():
        return {}
    return json.loads(path.read_text())


def cached_guess(p: RobotParams):
    """(touchdown state, exact, case) of the stored entry for ``p``, or None."""
    entries = _entries(p)
    digest = params_digest(p)
    for case, e in entries.items():
        if e.get("digest") == digest:
            return np.array(e["touchdown_state"], dtype=float), True, case
    e = entries.get(p.case_name)
    if e is not None:
        return np.array(e["touchdown_state"], dtype=float), False, p.case_name
    return None


def store_orbit(p: RobotParams, case: str, touchdown_state, summary: dict) -> Path:
    """Write case ``case``'s converged orbit into the description's ``model.orbits``."""
    path = cache_file(p)
    if path is None:
        raise ValueError(f"{p.source}: model.orbits: not set; allowed: a JSON file name")
    entries = _entries(p)
    entries[case] = dict(digest=params_digest(p),
                         touchdown_state=[float(v) for v in touchdown_state], **summary)
    write_atomic(path, json.dumps(jsonable(entries), indent=1) + "\n")
    return path
