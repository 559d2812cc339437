"""The ground plane, shared with every robot description (:mod:`hopleg_pin.ground`)."""

from ...ground import FLAT_GROUND, PlaneGround

__all__ = ["PlaneGround", "FLAT_GROUND"]
