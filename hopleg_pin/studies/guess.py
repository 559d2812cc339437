"""A user's start guess for an orbit search: a touchdown state read from a file.

``load_guess("FILE")`` accepts what hopleg itself writes and what a user types:

- ``orbit.json`` (``hopleg orbit --out`` / ``--json``; any JSON object with a
  ``touchdown_state``), or a JSON list of 12 numbers;
- ``points.csv`` of a sweep or a map column (columns ``x0`` .. ``x11``): the last row, or
  row N (0-based, in file order) with ``FILE.csv:N``;
- any other file: 12 numbers separated by spaces, commas or new lines.

The state is the pre-impact touchdown state in the paper's coordinates (SI units, angles
in rad, the order of :mod:`hopleg_pin.leg.body.coords`).
"""

from __future__ import annotations

import csv
import json
import math
import re
from pathlib import Path

import numpy as np

from ..leg.body.coords import NX
from ..errors import InputError

__all__ = ["load_guess"]


def _state(values, where: str) -> np.ndarray:
    try:
        x = np.array([float(v) for v in values], dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{where}: not a list of numbers; allowed: {NX} numbers "
                         f"(the touchdown state)") from None
    if x.size != NX:
        raise InputError(f"{where}: {x.size} numbers; allowed: exactly {NX} (the touchdown "
                         f"state)")
    if not all(math.isfinite(v) for v in x):
        raise InputError(f"{where}: a number is not finite; allowed: finite numbers")
    return x


def _row_of_csv(path: Path, row: int | None, where: str) -> np.ndarray:
    with path.open(newline="") as f:
        rows = list(csv.DictReader(f))
    cols = [f"x{i}" for i in range(NX)]
    if not rows or any(c not in rows[0] for c in cols):
        raise InputError(f"{where}: no rows with columns x0..x{NX - 1}; allowed: the "
                         f"points.csv of a sweep or map")
    if row is None:
        row = len(rows) - 1
    if not 0 <= row < len(rows):
        raise InputError(f"{where}: row {row} does not exist; allowed: 0..{len(rows) - 1}")
    return _state([rows[row][c] for c in cols], f"{where} row {row}")


def load_guess(spec: str) -> np.ndarray:
    """The touchdown state of ``spec`` (see the module doc), or an :class:`InputError`
    naming the file and what is allowed."""
    where = f"--guess {spec!r}"
    row = None
    m = re.fullmatch(r"(.+\.csv):(\d+)", spec, flags=re.IGNORECASE)
    path = Path(m.group(1) if m else spec)
    if m:
        row = int(m.group(2))
    if not path.is_file():
        raise InputError(f"{where}: no such file; allowed: an orbit.json, a points.csv "
                         f"[:ROW] or a file of {NX} numbers")
    if path.suffix.lower() == ".csv":
        return _row_of_csv(path, row, where)
    text = path.read_text()
    if path.suffix.lower() == ".json":
        try:
            data = json.loads(text)
        except json.JSONDecodeError as e:
            raise InputError(f"{where}: not JSON ({e.msg} at line {e.lineno})") from None
        if isinstance(data, dict):
            if "touchdown_state" not in data:
                raise InputError(f"{where}: no 'touchdown_state' key; allowed: an orbit "
                                 f"JSON of hopleg orbit, or a list of {NX} numbers")
            data = data["touchdown_state"]
        return _state(data if isinstance(data, list) else [data], where)
    return _state([v for v in re.split(r"[\s,;]+", text.strip()) if v], where)
