"""The one feasibility rule of an orbit or a hop, and how the commands say it.

The paper's model lets the ankle B pass through the ground (nothing in it touches there
but the tiptoe A); a motion is *physically feasible* only where B stays above the ground
over the whole period: ``min z_B > 0`` (``min_ankle_height`` of the hop record, metres).
Every command and study that reports feasibility calls :func:`is_feasible`, so that the
rule lives here alone.
"""

from __future__ import annotations

import math

__all__ = ["FEASIBILITY_RULE", "is_feasible", "feasibility_text"]

#: the rule as the commands print it
FEASIBILITY_RULE = "min z_B > 0: the ankle B stays above the ground"


def is_feasible(min_ankle_height: float) -> bool:
    """True where the ankle stays strictly above the ground (``min z_B > 0``, in m); a
    missing height (NaN) is not feasible: nothing shows that it is."""
    z = float(min_ankle_height)
    return math.isfinite(z) and z > 0.0


def _cm(metres: float) -> str:
    cm = 100.0 * abs(metres)
    # 1 decimal is enough for cm-sized dips; a sub-millimetre one must not read as 0.0
    return f"{cm:.1f}" if cm >= 0.1 else f"{cm:.2g}"


def feasibility_text(min_ankle_height: float) -> str:
    """``yes: the ankle stays 1.2 cm above the ground (min z_B = 0.0123 m)`` or ``no: the
    ankle dips 2.8 cm below the ground (min z_B = -0.0283 m)``."""
    z = float(min_ankle_height)
    if not math.isfinite(z):
        return "unknown: no ankle height was measured"
    if is_feasible(z):
        how = f"stays {_cm(z)} cm above the ground"
    elif z == 0.0:
        how = "touches the ground"
    else:
        how = f"dips {_cm(z)} cm below the ground"
    return f"{'yes' if is_feasible(z) else 'no'}: the ankle {how} (min z_B = {z:.3g} m)"
