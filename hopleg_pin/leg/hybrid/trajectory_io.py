"""Reading back a trajectory written by
:meth:`~hopleg_pin.leg.hybrid.simulate.Trajectory.save`."""

from __future__ import annotations

from pathlib import Path

from ...errors import InputError

__all__ = ["load_trajectory"]


def load_trajectory(path: str | Path):
    """A Trajectory from a file written by ``Trajectory.save`` (.npz, or .csv: without the
    event list, which is rebuilt from the phase changes)."""
    import numpy as np

    from .simulate import Trajectory

    path = Path(path)
    if not path.is_file():
        raise InputError(f"--trajectory {path}: no such file")
    allowed = "allowed: a .npz or .csv trajectory written by Trajectory.save (hopleg simulate --out)"
    if path.suffix == ".csv":
        import csv

        qn = ["xA", "zA", "th1", "th12", "th23", "thr"]
        vn = ["d" + n for n in qn]
        try:
            with open(path, newline="", encoding="utf-8") as f:
                rows = list(csv.DictReader(f))
            if not rows or any(n not in rows[0] for n in ["t", *qn, *vn, "phase"]):
                raise ValueError("no t, xA, ..., dthr, phase columns")
            t = np.array([float(r["t"]) for r in rows])
            q = np.array([[float(r[n]) for n in qn] for r in rows])
            v = np.array([[float(r[n]) for n in vn] for r in rows])
            energy = np.array([float(r.get("energy", "nan")) for r in rows])
            F = np.array([[float(r.get("Fx", "nan")), float(r.get("Fz", "nan"))]
                          for r in rows])
        except (ValueError, TypeError, UnicodeDecodeError, csv.Error) as e:
            why = "not UTF-8 text" if isinstance(e, UnicodeDecodeError) else str(e)
            raise InputError(f"--trajectory {path}: not a trajectory CSV ({why}); "
                             f"{allowed}") from None
        phase = np.array([r["phase"] for r in rows])
        events = []
        for i in range(len(t)):
            if i == 0 and phase[0] == "stance":
                events.append((float(t[0]), "touchdown"))
            elif i > 0 and phase[i] != phase[i - 1]:
                events.append((float(t[i]), "touchdown" if phase[i] == "stance" else "liftoff"))
        return Trajectory(t, q, v, phase, energy, F, events)
    with open(path, "rb") as f:
        is_zip = f.read(4) == b"PK\x03\x04"   # an .npz is a zip archive
    if not is_zip:
        raise InputError(f"--trajectory {path}: not a trajectory file (neither a .csv nor an "
                         f".npz archive); {allowed}")
    names = ("t", "q", "v", "phase", "energy", "contact_force", "event_t", "event_name")
    try:
        d = np.load(path, allow_pickle=False)
        missing = [n for n in names if n not in d.files]
        if not missing:
            arrays = {n: d[n] for n in names}
    except (ValueError, OSError) as e:
        # e.g. object arrays, which would need pickles: say what is wrong, not how to unpickle
        raise InputError(f"--trajectory {path}: not a trajectory NPZ (its arrays cannot be "
                         f"read as plain numbers: {type(e).__name__}); {allowed}") from None
    if missing:
        raise InputError(f"--trajectory {path}: an .npz without the arrays "
                         f"{', '.join(missing)}; {allowed}")
    events = [(float(a), str(b)) for a, b in zip(arrays["event_t"], arrays["event_name"])]
    return Trajectory(arrays["t"], arrays["q"], arrays["v"], arrays["phase"].astype(str),
                      arrays["energy"], arrays["contact_force"], events)
