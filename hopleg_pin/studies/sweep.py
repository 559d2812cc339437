"""One-parameter studies of the orbit: continue it over a grid, with stability at each point.

``sweep(params, "control.Kv", lo, hi, step, guess)`` converges the orbit at the parameter's
own value, then walks the grid up to ``hi`` and down to ``lo`` by natural continuation (a
secant predictor from the last two points; a failed grid step is bisected up to
``max_halvings`` times, the converged intermediate points kept). Every converged point gets its
Floquet multipliers and indicators (one variational period). A direction ends where Newton
finds no orbit; the result says where and why. The paper's Figure 7 (v against K_v), the
columns of its Figure 8 and its Figure 9 (indicators against E0) are such sweeps.

Points are appended to a :class:`PointStore` as they are found (one CSV row each, flushed),
so an interrupted sweep resumes from the last point of each direction; how a direction
ended is recorded too, so a finished direction is not walked again.
"""

from __future__ import annotations

import csv
import io
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from ..errors import InputError
from ..params import Params, get_path, params_to_dict, replace_path
from .cache import params_digest
from .orbit import OrbitResult, find_orbit, orbit_indicators

__all__ = ["SweepPoint", "SweepResult", "PointStore", "sweep", "crossings", "INDICATORS"]

#: indicator columns of a sweep point (name -> unit), from the orbit's hop record
INDICATORS = {
    "mean_velocity": "m/s", "period": "s", "flight_fraction": "1", "apex_height": "m",
    "apex_com_height": "m", "cmske": "J", "cmske_ratio": "1", "effective_mass": "kg",
    "theta_r_range_deg": "deg", "min_ankle_height": "m", "toe_ahead_of_com": "m",
    "peak_vertical_force": "N", "friction_needed": "1", "energy_before_impact": "J",
}


@dataclass(frozen=True)
class SweepPoint:
    """A converged orbit of the sweep at ``value`` of the swept parameter (SI units)."""

    value: float
    direction: int                      # +1 walking up, -1 walking down, 0 the start
    stable: bool
    spectral_radius: float
    indicators: dict
    touchdown_state: tuple              # pre-impact [q, v], paper coordinates

    def row(self) -> dict:
        r = dict(value=self.value, direction=self.direction, stable=int(self.stable),
                 spectral_radius=self.spectral_radius, **self.indicators)
        r.update({f"x{i}": v for i, v in enumerate(self.touchdown_state)})
        return r

    @classmethod
    def from_row(cls, r: dict) -> "SweepPoint":
        return cls(float(r["value"]), int(r["direction"]), bool(int(r["stable"])),
                   float(r["spectral_radius"]), {k: float(r[k]) for k in INDICATORS},
                   tuple(float(r[f"x{i}"]) for i in range(12)))


@dataclass(frozen=True)
class SweepResult:
    """All converged points (sorted by value) and how each direction ended."""

    path: str
    start_value: float
    points: tuple[SweepPoint, ...]
    ends: dict                          # {"up": message, "down": message}
    stability_boundaries: tuple[float, ...] = ()   # values where the radius crosses 1
    zero_velocity: tuple[float, ...] = ()          # values where the mean velocity is 0
    feasibility_boundaries: tuple[float, ...] = ()  # values where min z_B crosses 0
    status: str = "completed"           # or "start failed: ..."

    def summary(self) -> dict:
        stable = [p.value for p in self.points if p.stable]
        return dict(path=self.path, start_value=self.start_value, status=self.status,
                    points=len(self.points), ends=self.ends,
                    value_range=[self.points[0].value, self.points[-1].value]
                    if self.points else None,
                    stable_range=[min(stable), max(stable)] if stable else None,
                    stability_boundaries=list(self.stability_boundaries),
                    zero_velocity=list(self.zero_velocity),
                    feasibility_boundaries=list(self.feasibility_boundaries))


def crossings(values, f) -> tuple[float, ...]:
    """Linear interpolation of the zeros of f between consecutive sorted values."""
    out = []
    for (a, fa), (b, fb) in zip(zip(values, f), zip(values[1:], f[1:])):
        if fa == 0.0:
            out.append(float(a))
        elif fa * fb < 0.0:
            out.append(float(a + (b - a) * fa / (fa - fb)))
    return tuple(out)


class PointStore:
    """A sweep's points in ``DIR/points.csv`` (appended and flushed one by one) and its
    definition in ``DIR/sweep.json``; reopening the same sweep resumes it, another sweep in
    the same directory is refused."""

    def __init__(self, directory: Path, params: Params, path: str, lo: float, hi: float,
                 step: float):
        self.dir = Path(directory)
        self.meta = dict(params_digest=params_digest(params), path=path, lo=lo, hi=hi,
                         step=step)
        self.csv = self.dir / "points.csv"
        self.meta_file = self.dir / "sweep.json"
        self._fields = ["value", "direction", "stable", "spectral_radius", *INDICATORS,
                        *(f"x{i}" for i in range(12))]

    def open(self) -> list[SweepPoint]:
        """Create the directory or check that it holds this sweep; the points so far."""
        self.dir.mkdir(parents=True, exist_ok=True)
        if self.meta_file.exists():
            old = json.loads(self.meta_file.read_text())
            if {k: old.get(k) for k in self.meta} != self.meta:
                raise InputError(f"--out: {str(self.dir)!r} holds another sweep "
                                 f"({old.get('path')} over [{old.get('lo')}, {old.get('hi')}] "
                                 f"step {old.get('step')}, parameters {old.get('params_digest')})"
                                 f"; allowed: a new directory or the same sweep to resume it")
        else:
            tmp = self.meta_file.with_name(self.meta_file.name + ".part")
            tmp.write_text(json.dumps(self.meta, indent=2) + "\n")
            tmp.replace(self.meta_file)
        if not self.csv.exists():
            with self.csv.open("w", newline="") as fh:
                csv.DictWriter(fh, self._fields).writeheader()
            return []
        raw = self.csv.read_bytes()
        if raw and not raw.endswith(b"\n"):
            # a row cut short by a kill: drop it so the next row starts on its own line
            self.csv.write_bytes(raw[:raw.rfind(b"\n") + 1])
        points = []
        with self.csv.open(newline="") as fh:
            for r in csv.DictReader(fh):
                try:
                    points.append(SweepPoint.from_row(r))
                except (KeyError, TypeError, ValueError):
                    break  # a row cut short by a kill: the sweep recomputes it
        return points

    def ends(self) -> dict:
        """How each direction ended, as recorded (a resumed sweep does not retry them)."""
        f = self.dir / "ends.json"
        return json.loads(f.read_text()) if f.exists() else {}

    def set_end(self, direction: str, message: str) -> None:
        f = self.dir / "ends.json"
        tmp = f.with_name(f.name + ".part")
        tmp.write_text(json.dumps(dict(self.ends(), **{direction: message}), indent=2) + "\n")
        tmp.replace(f)

    def add(self, p: SweepPoint) -> None:
        buf = io.StringIO()
        csv.DictWriter(buf, self._fields).writerow(p.row())
        with self.csv.open("a", newline="") as fh:
            fh.write(buf.getvalue())   # one write: an interrupt cannot split the row
            fh.flush()

    def write_result(self, result: SweepResult, params: Params) -> Path:
        out = self.dir / "result.json"
        tmp = out.with_name(out.name + ".part")
        tmp.write_text(json.dumps(dict(result.summary(), parameters=params_to_dict(params)),
                                  indent=2) + "\n")
        tmp.replace(out)
        return out


def _point(res: OrbitResult, value: float, direction: int) -> SweepPoint:
    ind = orbit_indicators(res.hop)
    return SweepPoint(float(value), direction, bool(res.stable), float(res.spectral_radius),
                      {k: float(ind[k]) for k in INDICATORS},
                      tuple(float(x) for x in res.touchdown_state))


def sweep(params: Params, path: str, lo: float, hi: float, step: float, guess, *,
          store: PointStore | None = None, max_halvings: int = 3,
          progress: Callable[[str], None] | None = None) -> SweepResult:
    """Continue the orbit of ``params`` (``guess``: a touchdown state near it) over the grid
    ``value0 + k step`` within [lo, hi] of the parameter ``path`` (dotted, SI units)."""
    say = progress or (lambda m: None)
    v0 = get_path(params, path)
    if not (step > 0 and math.isfinite(step)):
        raise InputError(f"step: {step!r} is not a positive number; allowed: step > 0")
    if not (lo <= v0 <= hi):
        raise InputError(f"{path}: the start value {v0:g} is outside [{lo:g}, {hi:g}]; "
                         f"allowed: lo <= start <= hi")
    done = store.open() if store is not None else []

    def record(p: SweepPoint) -> None:
        done.append(p)
        if store is not None:
            store.add(p)

    def solve(value: float, g) -> OrbitResult | None:
        try:
            return find_orbit(replace_path(params, path, value), g, max_iter=12)
        except (ArithmeticError, RuntimeError, np.linalg.LinAlgError) as e:
            # a failure of the analysis at a degenerate orbit (e.g. a grazing event): this
            # grid point has no usable orbit; the walk bisects or ends here
            say(f"{path} = {value:g}: {type(e).__name__}: {e}")
            return None

    start = [p for p in done if p.direction == 0]
    if not start:
        res = solve(v0, guess)
        if res is None or not res.converged:
            return SweepResult(path, v0, (), {}, status="start failed: "
                               f"{'analysis error' if res is None else res.status}")
        record(_point(res, v0, 0))
        say(f"{path} = {v0:g}: radius {res.spectral_radius:.4f}, v {res.hop.mean_velocity:+.3f}")
    ends = {}
    recorded = store.ends() if store is not None else {}
    for direction, name, bound in ((+1, "up", hi), (-1, "down", lo)):
        if name in recorded:
            ends[name] = recorded[name]
            continue
        mine = sorted((p for p in done if p.direction in (0, direction)),
                      key=lambda p: direction * p.value)
        n_max = int(math.floor(abs(bound - v0) / step + 1e-9))
        grid = [round(v0 + direction * k * step, 12) for k in range(1, n_max + 1)]
        grid = [g for g in grid if direction * (g - mine[-1].value) > 1e-12 * max(1, abs(g))]
        ends[name] = f"reached {bound:g}"
        for target in grid:
            ok, level = False, 0
            while not ok:
                last = mine[-1]
                value = target if level == 0 else last.value + (target - last.value) / 2 ** level
                g = np.array(last.touchdown_state)
                if len(mine) >= 2 and mine[-1].value != mine[-2].value:
                    a, b = mine[-2], mine[-1]
                    g = g + (np.array(b.touchdown_state) - np.array(a.touchdown_state)) * \
                        (value - b.value) / (b.value - a.value)
                res = solve(value, g)
                if res is not None and res.converged:
                    pt = _point(res, value, direction)
                    record(pt)
                    mine.append(pt)
                    say(f"{path} = {value:g}: radius {pt.spectral_radius:.4f}"
                        f"{'' if pt.stable else ' (unstable)'}, "
                        f"v {pt.indicators['mean_velocity']:+.3f}")
                    ok, level = level == 0, max(level - 1, 0)
                elif level < max_halvings:
                    level += 1
                else:
                    why = "analysis error" if res is None else f"Newton: {res.status}"
                    ends[name] = f"no orbit at {value:g} from {last.value:g} ({why})"
                    say(f"{path}: {name}: {ends[name]}")
                    break
            if not ok:
                break
        if store is not None:
            store.set_end(name, ends[name])
    pts = tuple(sorted(done, key=lambda p: p.value))
    vals = [p.value for p in pts]
    return SweepResult(
        path, v0, pts, ends,
        stability_boundaries=crossings(vals, [p.spectral_radius - 1.0 for p in pts]),
        zero_velocity=crossings(vals, [p.indicators["mean_velocity"] for p in pts]),
        feasibility_boundaries=crossings(vals, [p.indicators["min_ankle_height"] for p in pts]))
