"""Tuning a robot description's gait: the evaluator that :func:`.tuning.minimise` and
:func:`.tuning.pareto_scan` take, for a walker (``hopleg tune --config ROBOT.toml``).

An evaluation is the gait at the parameters x (Newton from the nearest evaluated gait,
else from the start gait; :func:`~..robot.orbit.find_gait`), its values (the spectral
radius, ``mean_velocity`` = the step's speed, and the numbers of the description's
per-step indicator record: for the default ``steps`` plug-in the period, step length,
speed, energy lost at impact, ...), and with ``grad`` their forward-difference derivatives
in x (one more Newton solve per parameter, from the gait at x, step ``rel_step`` of each
parameter's bounds width). The evaluator holds the description's file, case and ``--set``
overrides, so a worker process reads the robot as the command line did.
"""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path
from typing import Callable, Mapping, Sequence

import numpy as np

from ..errors import InputError
from ..config import replace_path
from ..robot.api import robot_params
from .tuning import EvalStatus, Evaluation, _nearest, _quiet

__all__ = ["GaitEvaluator", "gait_values", "STEP_VALUE_NAMES"]

#: the values of the default ``steps`` indicators (robot/indicators.py), with the radius
STEP_VALUE_NAMES = ("spectral_radius", "mean_velocity", "period", "step_length", "speed",
                    "energy_lost_at_impact", "potential_energy_released", "energy_drift",
                    "min_strike_height", "min_normal_force")


def gait_values(res) -> dict[str, float]:
    """The numbers an objective may use of a gait (a converged, analysed find_gait)."""
    vals = {k: float(v) for k, v in (res.step or {}).items()
            if isinstance(v, (int, float)) and not isinstance(v, bool)}
    vals["spectral_radius"] = float(res.spectral_radius)
    if "speed" in vals:
        vals["mean_velocity"] = vals["speed"]
    return vals


class GaitEvaluator:
    """The gait of the description with ``paths`` set to x: ``evaluate(x, grad, history)``."""

    kind = "gait"

    def __init__(self, config: str, case: str | None, overrides: Mapping[str, float] | None,
                 paths: Sequence[str], start_state, width, value_names: Sequence[str], *,
                 rel_step: float = 1e-3, max_iter: int = 12,
                 progress: Callable[[str], None] | None = None):
        self.config = str(Path(config).resolve())
        self.case = case
        self.overrides = dict(overrides or {})
        self.paths = tuple(paths)
        self.start_state = np.asarray(start_state, dtype=float)
        self.width = np.asarray(width, dtype=float)
        self.value_names = tuple(value_names)
        self.rel_step = rel_step
        self.max_iter = max_iter
        self.say = progress or _quiet
        self._base = None

    def __getstate__(self):
        return dict(self.__dict__, _base=None, say=_quiet)   # a worker reads the file again

    @property
    def base(self):
        if self._base is None:
            self._base = robot_params(self.config, self.case, self.overrides)
        return self._base

    def meta(self) -> dict:
        text = Path(self.config).read_bytes()
        digest = hashlib.sha256(text + json.dumps(
            [self.case, self.overrides], sort_keys=True).encode()).hexdigest()[:16]
        return dict(evaluator=self.kind, params_digest=digest, paths=list(self.paths))

    def _params(self, x):
        p = self.base
        for path, v in zip(self.paths, x):
            p = replace_path(p, path, float(v))
        return p

    def _gait(self, x, guesses):
        """The analysed gait at x from the first guess Newton converges from (None, why)."""
        from ..robot.orbit import find_gait
        try:
            p = self._params(x)
        except InputError as e:
            return None, str(e)
        last = "no guess"
        for g in guesses:
            try:
                res = find_gait(p, g, max_iter=self.max_iter)
            except (ArithmeticError, RuntimeError, np.linalg.LinAlgError) as e:
                last = f"{type(e).__name__}: {e}"
                continue
            if res.converged and res.floquet is not None:
                return res, ""
            last = res.message or res.status.value
        return None, last

    def __call__(self, x, grad: bool, history: Sequence[Evaluation]) -> Evaluation:
        x = np.asarray(x, dtype=float)
        ix = len(history)
        near = [np.array(e.touchdown_state) for e in _nearest(history, x, self.width)[:1]]
        res, why = self._gait(x, near + [self.start_state])
        if res is None:
            return Evaluation(ix, tuple(x), EvalStatus.LOST, message=why)
        values = gait_values(res)
        td = tuple(float(v) for v in res.touchdown_state)
        grads = None
        if grad:
            cols = []
            for i in range(len(x)):
                h = self.rel_step * self.width[i]
                xh = x.copy()
                xh[i] += h
                rh, why = self._gait(xh, [res.touchdown_state])
                if rh is None:
                    return Evaluation(ix, tuple(x), EvalStatus.FAILED, values,
                                      touchdown_state=td,
                                      message=f"the derivative in {self.paths[i]}: {why}")
                vh = gait_values(rh)
                cols.append({k: (vh.get(k, math.nan) - v) / h for k, v in values.items()})
            grads = {k: tuple(c[k] for c in cols) for k in values}
        return Evaluation(ix, tuple(x), EvalStatus.OK, values, grads, td)
