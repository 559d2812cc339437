"""The paper's leg, one instance of the generic machinery: its parameter set
(:mod:`~hopleg_pin.leg.params`, read by the machinery of :mod:`hopleg_pin.config`).

Importing this package loads nothing else, so that ``import hopleg_pin.leg.params`` does not
load Pinocchio."""
