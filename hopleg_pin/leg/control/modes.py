"""Mode keys: the discrete state the control laws and the hybrid system share.

- ``FLIGHT = "flight"``: no contact;
- ``("stance", s12, s23)``: the primary contact (the tiptoe) holds; the sign state of the
  ground law (7)-(8), ``s12 = sgn(th12')``, ``s23 = sgn(th23')``, is explicit discrete state
  (0: the joint is stuck on its switching surface, Filippov sliding);
- ``("stance", s12, s23, contacts)``: another set of active contacts (a tuple of contact
  names in the system's order, e.g. ``("toe", "heel")``).
"""

from __future__ import annotations

from typing import Hashable

__all__ = ["FLIGHT", "stance_key", "is_stance", "stance_signs", "stance_contacts"]

FLIGHT = "flight"


def stance_key(s12: int, s23: int, contacts: tuple[str, ...] | None = None) -> tuple:
    """The key of a stance mode (``contacts`` None: the primary contact alone)."""
    if contacts is None:
        return ("stance", int(s12), int(s23))
    return ("stance", int(s12), int(s23), tuple(contacts))


def is_stance(key: Hashable) -> bool:
    return isinstance(key, tuple) and key[0] == "stance"


def stance_signs(key: tuple) -> tuple[int, int]:
    """(s12, s23) of a stance key."""
    return key[1], key[2]


def stance_contacts(key: tuple, primary: tuple[str, ...]) -> tuple[str, ...]:
    """The active contacts of a stance key (``primary`` for a 3-element key)."""
    return key[3] if len(key) > 3 else primary
