"""Converged touchdown states shipped with the package, as good first guesses.

``hopleg_pin/data/orbit_cache.json`` maps a case name to the pre-impact touchdown state of
its converged orbit and the parameter set it was converged for. ``scripts/build_orbit_cache.py``
re-derives it from scratch by homotopy (and a slow test does the same).
"""

from __future__ import annotations

import hashlib
import json
from importlib import resources
from pathlib import Path

import numpy as np

from .params import Params, params_to_dict
from ..files import write_atomic

__all__ = ["cache_path", "load_cache", "cached_guess", "exact_entry", "shipped_cases", "shipped_configs",
           "params_digest", "store"]


def cache_path() -> Path:
    return Path(str(resources.files("hopleg_pin") / "data" / "orbit_cache.json"))


# fields added after entries were cached: left out of the digest at the value that
# reproduces the earlier behaviour, so those entries stay valid
_ADDED_LATER = {("readings", "pi_a_wheel_spin"): True, ("ground", "slope_deg"): 0.0,
                ("contact", "friction"): float("inf"), ("contact", "heel"): False,
                ("contact", "heel_offset"): 0.0,
                ("readings", "law_kinetic_energy"): "T", ("readings", "stance_dampers"): False,
                ("readings", "law_energy_hold"): "none"}


def params_digest(p: Params) -> str:
    d = params_to_dict(p)
    d.pop("source", None)
    d.pop("cases", None)
    for (section, key), old in _ADDED_LATER.items():
        if d.get(section, {}).get(key) == old:
            del d[section][key]
            if not d[section]:
                del d[section]
    return hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()[:16]


def load_cache(path: Path | None = None) -> dict:
    path = path or cache_path()
    if not path.exists():
        return {}
    return json.loads(path.read_text())


def cached_guess(p: Params, case: str | None, path: Path | None = None):
    """(touchdown state, exact) for ``p``: an entry converged for exactly these parameters
    (exact = True) wins; else the entry of ``case`` (exact = False); None when neither."""
    entries = load_cache(path)
    digest = params_digest(p)
    for e in entries.values():
        if e.get("params_digest") == digest:
            return np.array(e["touchdown_state"]), True
    if case is None or case not in entries:
        return None
    return np.array(entries[case]["touchdown_state"]), False


def exact_entry(p: Params, path: Path | None = None):
    """(entry name, touchdown state) of the entry converged at exactly ``p``, or None."""
    digest = params_digest(p)
    for name, e in load_cache(path).items():
        if e.get("params_digest") == digest:
            return name, np.array(e["touchdown_state"])
    return None


def shipped_configs() -> list[Path]:
    """The leg's parameter files shipped with the package (the default one first; the
    robot descriptions, files with a ``[model]`` table, are not the leg's)."""
    from .params import default_config_path
    from ..robot.description import has_model
    first = default_config_path()
    return [first] + sorted(p for p in first.parent.glob("*.toml")
                            if p != first and not has_model(p))


def shipped_cases(path: Path | None = None) -> list:
    """[(entry name, case name, config stem, parameters, touchdown state)] of the cache
    entries converged at exactly the parameters of a named case of a shipped parameter
    file: the orbits whose parameters are known, so that a walk can start from them."""
    from .params import load_params
    by_digest = {e.get("params_digest"): (k, e) for k, e in load_cache(path).items()}
    out = []
    for config in shipped_configs():
        base = load_params(config)
        for case in base.cases:
            p = base.case(case)
            hit = by_digest.get(params_digest(p))
            if hit is not None:
                out.append((hit[0], case, config.stem, p, np.array(hit[1]["touchdown_state"])))
    return out


def store(entries: dict, path: Path | None = None) -> Path:
    path = path or cache_path()
    return write_atomic(path, json.dumps(entries, indent=2) + "\n")
