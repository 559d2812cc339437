"""Reading back a trajectory written by :meth:`~hopleg_pin.hybrid.simulate.Trajectory.save`."""

from __future__ import annotations

from pathlib import Path

from ..errors import InputError

__all__ = ["load_trajectory"]


def load_trajectory(path: str | Path):
    """A Trajectory from a file written by ``Trajectory.save`` (.npz, or .csv: without the
    event list, which is rebuilt from the phase changes)."""
    import numpy as np

    from .simulate import Trajectory

    path = Path(path)
    if not path.is_file():
        raise InputError(f"--trajectory {path}: no such file")
    if path.suffix == ".csv":
        import csv

        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
        if not rows or "phase" not in rows[0]:
            raise InputError(f"--trajectory {path}: not a trajectory CSV (needs t, xA, ..., "
                             f"phase columns)")
        qn = ["xA", "zA", "th1", "th12", "th23", "thr"]
        vn = ["d" + n for n in qn]
        t = np.array([float(r["t"]) for r in rows])
        q = np.array([[float(r[n]) for n in qn] for r in rows])
        v = np.array([[float(r[n]) for n in vn] for r in rows])
        phase = np.array([r["phase"] for r in rows])
        energy = np.array([float(r.get("energy", "nan")) for r in rows])
        F = np.array([[float(r.get("Fx", "nan")), float(r.get("Fz", "nan"))] for r in rows])
        events = []
        for i in range(len(t)):
            if i == 0 and phase[0] == "stance":
                events.append((float(t[0]), "touchdown"))
            elif i > 0 and phase[i] != phase[i - 1]:
                events.append((float(t[i]), "touchdown" if phase[i] == "stance" else "liftoff"))
        return Trajectory(t, q, v, phase, energy, F, events)
    try:
        d = np.load(path, allow_pickle=False)
        events = [(float(a), str(b)) for a, b in zip(d["event_t"], d["event_name"])]
        return Trajectory(d["t"], d["q"], d["v"], d["phase"].astype(str), d["energy"],
                          d["contact_force"], events)
    except (KeyError, ValueError, OSError) as e:
        raise InputError(f"--trajectory {path}: not a trajectory NPZ ({e})") from None
