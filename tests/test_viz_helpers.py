"""Shared helpers of the viewer tests (no tests here): a synthetic trajectory, HTML command
decoding, child-process listing."""

from __future__ import annotations

import base64
import os
import re
from types import SimpleNamespace

import numpy as np


def synthetic_trajectory(leg, *, t_stance: float = 0.2, t_flight: float = 0.4,
                         dt: float = 2e-3, vx: float = 0.5):
    """Touchdown at t = 0, a stance that bends and extends the knee, lift-off at t_stance,
    a ballistic flight of t_flight with the wheel turning, touchdown again."""
    q0 = leg.standing_configuration()
    ts = np.arange(0.0, t_stance, dt)
    tf = np.arange(t_stance, t_stance + t_flight + 1e-12, dt)
    qs = np.tile(q0, (len(ts), 1))
    s = np.sin(np.pi * ts / t_stance)
    qs[:, 3] += 0.25 * s              # ankle
    qs[:, 4] -= 0.35 * s              # knee
    qf = np.tile(q0, (len(tf), 1))
    u = tf - t_stance
    qf[:, 0] = vx * u
    qf[:, 1] = 0.5 * 9.81 * u * (t_flight - u)
    qf[:, 5] = 3.0 * u                 # wheel turns: 1.2 rad over the flight
    t = np.concatenate([ts, tf])
    q = np.vstack([qs, qf])
    phase = np.array(["stance"] * len(ts) + ["flight"] * len(tf))
    events = [(0.0, "touchdown"), (t_stance, "liftoff"), (t_stance + t_flight, "touchdown")]
    return SimpleNamespace(t=t, q=q, v=np.zeros_like(q), phase=phase, events=events)


def decode_commands(page: str) -> list[dict]:
    """The meshcat commands embedded in an exported page (or a server's static HTML)."""
    import umsgpack

    out = []
    for m in re.finditer(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", page):
        out.append(umsgpack.unpackb(base64.b64decode(m.group(1))))
    return out


def child_pids(pid: int | None = None) -> set[int]:
    """Live child processes of ``pid`` (default: this process), from /proc."""
    pid = os.getpid() if pid is None else pid
    out = set()
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            with open(f"/proc/{d}/stat") as f:
                stat = f.read()
        except OSError:
            continue
        fields = stat.rsplit(")", 1)[1].split()
        state, ppid = fields[0], int(fields[1])
        if ppid == pid and state != "Z":
            out.add(int(d))
    return out


def alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False
