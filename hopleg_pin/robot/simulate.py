"""Simulating a walker step by step, and its start state."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..hybrid.engine import RunStatus, run_hybrid
from .description import RobotError
from .indicators import indicator_function
from .runner import PHASES_PER_STEP
from .walker import STANCE, WalkerSystem

__all__ = ["start_state", "simulate_steps", "RobotSimulation"]


def start_state(system: WalkerSystem) -> np.ndarray:
    """The description's post-strike start: the listed joints at their values, the stance
    contact at the origin (the translations), its velocity zero (the translations'
    velocities)."""
    b = system.body
    n = b.nq
    x = np.zeros(2 * n)
    for joint, q, v in system.params.model.start:
        i = b._joint(joint, f"model.start.{joint}")
        x[i], x[n + i] = q, v
    x = b.gauge(x)
    J = b.point_jacobian(x[:n], b.stance)
    others = [i for i in range(n) if i not in b.trans]
    x[n + np.array(b.trans)] = -(J[:, others] @ x[n + np.array(others)])
    return x


@dataclass(frozen=True)
class RobotSimulation:
    status: RunStatus
    steps: tuple[dict, ...]            # the indicator plug-in's record of each step
    pre_strike: tuple[np.ndarray, ...]  # the pre-strike state that ends each step
    t: np.ndarray = field(repr=False)   # sampled times (s) and states [q, v]
    x: np.ndarray = field(repr=False)
    message: str = ""
    modes: tuple = field(default=(), repr=False)   # the mode of each sample
    step_of: np.ndarray = field(default=None, repr=False)   # the step of each sample

    def physical_x(self, system: WalkerSystem) -> np.ndarray:
        """The samples in the coordinates of the start (the relabelling undone): step k's
        states are k relabellings away from the start's joint names (for a biped: the left
        leg stays the left leg)."""
        b = system.body
        n = b.nq
        S, c = b.relabel_matrix, b.relabel_offset
        Si = np.linalg.inv(S)
        X = np.array(self.x, dtype=float)
        if self.step_of is None or not len(X):
            return X
        for k in range(1, int(self.step_of.max()) + 1):
            rows = self.step_of >= k
            X[rows, :n] = (X[rows, :n] - c) @ Si.T
            X[rows, n:] = X[rows, n:] @ Si.T
        return X


def simulate_steps(system: WalkerSystem, steps: int, x0: np.ndarray | None = None, *,
                   sample_dt: float = 0.01,
                   progress: Callable[[int, int], None] | None = None) -> RobotSimulation:
    """``steps`` steps from the post-strike state ``x0`` (default: the description's
    start); each step's record by the description's indicator plug-in."""
    p = system.params
    record = indicator_function(p.model.indicators, p.source)
    x = start_state(system) if x0 is None else np.asarray(x0, dtype=float)
    if x.shape != (system.state_dim,):
        raise RobotError(f"start state: got {x.shape[0]} numbers; allowed: "
                         f"{system.state_dim} ([q, v] of the URDF's joints)")
    recs, pres, ts, xs, modes, ks = [], [], [], [], [], []
    labels = dict(p.model.contact_labels)
    contacts = (p.model.stance, p.model.strike) if p.model.relabel else (p.model.stance,) * 2
    t0, status, msg = 0.0, RunStatus.COMPLETED, ""
    runner = p.model.shape == "runner"
    key = system.stance_key(x) if runner else STANCE
    t_step = p.limits.max_step_time * (PHASES_PER_STEP if runner else 1)
    for k in range(steps):
        run = run_hybrid(system, key, x, t0=t0, stop=lambda e: e.name == p.model.section,
                         t_max=t0 + t_step, rtol=p.limits.rtol, atol=p.limits.atol)
        for arc in run.arcs:
            tt = np.arange(arc.t_start, arc.t_end, sample_dt)
            if len(tt):
                ts.append(tt)
                xs.append(arc.sample(tt, system.state_dim))
                modes += [arc.mode] * len(tt)
                ks.append(np.full(len(tt), k))
        if run.status is not RunStatus.COMPLETED or not run.events or \
                run.events[-1].name != p.model.section:
            status = run.status if run.status is not RunStatus.COMPLETED else RunStatus.FELL
            msg = run.message or f"step {k + 1} ended without a strike"
            break
        ev = run.events[-1]
        rec = dict(record(system, run, x))
        rec.update(index=k, t_strike=float(ev.t))
        stance = contacts[k % 2]       # the physical contact: each relabelling swaps them
        rec.update(stance_contact=stance)
        if stance in labels:
            rec.update(stance_leg=labels[stance])
        recs.append(rec)
        pres.append(ev.x_minus.copy())
        x, t0, key = ev.x_plus, float(ev.t), ev.mode_after
        if progress is not None:
            progress(k + 1, steps)
    t = np.concatenate(ts) if ts else np.zeros(0)
    X = np.vstack(xs) if xs else np.zeros((0, system.state_dim))
    K = np.concatenate(ks) if ks else np.zeros(0, dtype=int)
    return RobotSimulation(status, tuple(recs), tuple(pres), t, X, msg, tuple(modes), K)
