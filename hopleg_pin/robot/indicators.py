"""A walker's per-step indicators: the plug-in ``steps`` of a robot description
(``model.indicators``); a description may name its own ``module:function`` with the same
signature, ``(system, run, x_plus) -> dict``.

A step runs from the post-strike state ``x_plus`` to the next strike, whose impact it
includes.
Keys (SI units): ``period`` (s), ``step_length`` (from the stance contact to the strike
contact at the strike, along the ground, m), ``speed`` (step length / period, m/s),
``energy_lost_at_impact`` (kinetic energy lost at the strike that ends the step, J),
``potential_energy_released`` (U at the start minus U at the end of the step, J; on a
periodic gait it equals the energy lost), ``energy_drift`` (E at the step's end minus E just
after its impact: zero for a passive walker in swing, J), ``min_strike_height`` (m, the
lowest the strike contact went below the ground at mid-swing, the scuffing the model
ignores), ``min_normal_force`` (N, the lowest force of the ground on the stance contact
along the normal: negative means the ground would have to pull).
"""

from __future__ import annotations

import importlib

import numpy as np

from ..hybrid.engine import HybridRun

__all__ = ["step_record", "indicator_function"]


def step_record(system, run: HybridRun, x_plus) -> dict:
    """The record of one step: from the post-strike state ``x_plus`` to the run's strike.
    A runner's adds ``flight_time`` and ``stance_time`` (s), ``duty_factor`` (stance time
    over the step's period), ``peak_normal_force`` (N) and ``peak_normal_force_bw`` (in body
    weights); its ``min_normal_force`` is over the stance arcs (in a foot-flat arc, of the
    whole foot: the contact's and the heel's together)."""
    b = system.body
    n = b.nq
    x_plus = np.asarray(x_plus, dtype=float)
    T0, U0 = b.energy(x_plus)
    ev = run.events[-1]
    x_end = ev.x_minus
    T1, U1 = b.energy(x_end)
    T1p, _ = b.energy(system.impact(x_end))
    t = float(ev.t - run.arcs[0].t_start)
    length = float(b.ground.tangent @ (b.point(x_end[:n], b.strike) -
                                       b.point(x_plus[:n], b.stance)))
    xs = np.vstack([a.x for a in run.arcs])
    heights = [b.height(x[:n], b.strike) for x in xs]
    runner = system.params.model.shape == "runner"
    stance_arcs = [a for a in run.arcs if not runner or a.mode[0] != "flight"]
    forces = [float(b.ground.normal @ system.contact_force(x, a.mode))
              for a in stance_arcs for x in a.x]
    rec = dict(period=t, step_length=length, speed=length / t if t > 0 else 0.0,
               energy_lost_at_impact=T1 - T1p, potential_energy_released=U0 - U1,
               energy_drift=(T1 + U1) - (T0 + U0),
               min_strike_height=float(min(heights)),
               min_normal_force=float(min(forces)) if forces else 0.0)
    if runner:
        stance = sum(a.t[-1] - a.t[0] for a in stance_arcs)
        weight = b.total_mass * float(np.linalg.norm(b.model.gravity.linear))
        peak = float(max(forces)) if forces else 0.0
        rec.update(flight_time=t - stance, stance_time=stance,
                   duty_factor=stance / t if t > 0 else 0.0, peak_normal_force=peak,
                   peak_normal_force_bw=peak / weight)
    return rec


def indicator_function(spec: str, where: str):
    """The indicator plug-in named by ``model.indicators``."""
    from .description import RobotError
    if spec == "steps":
        return step_record
    mod, _, fn = spec.partition(":")
    try:
        f = getattr(importlib.import_module(mod), fn)
    except (ImportError, AttributeError, ValueError) as e:
        raise RobotError(f"{where}: model.indicators: {spec!r} does not import ({e}); "
                         f"allowed: 'steps' or 'package.module:function'") from None
    if not callable(f):
        raise RobotError(f"{where}: model.indicators: {spec!r} is a {type(f).__name__}, not a "
                         f"function; allowed: a function (system, run, x_plus) -> dict")
    return f
