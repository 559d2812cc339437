"""The running biped's per-step indicators (``model.indicators =
"hopleg_pin.biped.indicators:step_record"``): the runner's record and the numbers human
running is described by.

A step runs from the touchdown of one toe (after its impact) to the touchdown of the other
(its impact included); a stride is two steps. Keys added to the runner's (SI units):

- ``step_frequency`` (1 / period, Hz), ``mean_velocity`` (step length / period, m/s);
- ``duty_factor``: each leg's stance time over the stride time (2 periods), as human running
  is described (the runner's stance time over the step is ``duty_factor_step``);
- ``peak_vertical_force_bw``: the largest vertical ground force in body weights;
- ``impact_ratio``: the paper's T_c / T, the kinetic energy the touchdown's impact takes
  over the kinetic energy just before it;
- ``torso_pitch_range_deg``: max - min of the torso's pitch over the step (deg);
- ``min_ankle_height``: the lower of the two ankles' lowest heights above the ground (m; the
  leg's feasibility: negative means an ankle goes below the ground);
- ``min_swing_toe_height``: the swing toe's lowest height while the other foot stands (m;
  negative: it scuffs the ground, which the model does not stop);
- ``pull_time``: how long after the touchdown the ground pulls on the toe (s; the lift-off
  is the push-to-pull crossing, as for the paper's leg, so a stance may start pulling).
"""

from __future__ import annotations

import math

import numpy as np

from ..robot.indicators import step_record as runner_record

__all__ = ["step_record", "SAMPLE_DT"]

#: the spacing of the samples the extremes are taken over (s)
SAMPLE_DT = 1e-3


def _samples(run, n):
    for arc in run.arcs:
        t = np.append(np.arange(arc.t_start, arc.t_end, SAMPLE_DT), arc.t_end)
        yield arc, t, arc.sample(t, n)


def step_record(system, run, x_plus) -> dict:
    rec = runner_record(system, run, x_plus)
    b = system.body
    n = b.nq
    m = b.model
    pitch = b.index["pitch"]
    ankles = [m.getFrameId(f"ankle_point_{s}") for s in ("l", "r")]
    swing_toe = b.strike
    weight = b.total_mass * float(np.linalg.norm(m.gravity.linear))
    pitches, ankle_h, swing_h, fz = [], [], [], []
    pull = 0.0
    t_touch = run.arcs[0].t_start
    frames = ankles + [swing_toe]
    for arc, t, X in _samples(run, 2 * n):
        stance = arc.mode[0] != "flight"          # stance, or flat (the heel down too)
        neg = []
        for tk, x in zip(t, X):
            q = x[:n]
            pitches.append(q[pitch])
            h = b.heights(q, frames)         # one forward kinematics for the three points
            ankle_h.append(min(h[:2]))
            if stance:
                swing_h.append(h[2])
                f = system.contact_force(x, arc.mode)
                fz.append(float(f[1]))
                if b.ground.normal @ f < 0.0:
                    neg.append(tk)
        if stance and arc.t_start == t_touch:
            pull = max(neg) - t_touch if neg else 0.0
    ev = run.events[-1]
    T_before, _ = b.energy(ev.x_minus)
    period = rec["period"]
    rec.update(
        step_frequency=1.0 / period, mean_velocity=rec["speed"],
        duty_factor_step=rec["duty_factor"],
        duty_factor=rec["stance_time"] / (2.0 * period),
        peak_vertical_force_bw=max(fz) / weight if fz else 0.0,
        impact_ratio=rec["energy_lost_at_impact"] / T_before if T_before > 0 else 0.0,
        torso_pitch_range_deg=math.degrees(max(pitches) - min(pitches)),
        min_ankle_height=float(min(ankle_h)),
        min_swing_toe_height=float(min(swing_h)) if swing_h else math.nan,
        pull_time=float(pull))
    return rec
