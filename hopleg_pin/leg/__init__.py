"""The paper's leg, one instance of the generic machinery: its parameter set
(:mod:`~hopleg_pin.leg.params`, read by the machinery of :mod:`hopleg_pin.config`), its body
(:mod:`~hopleg_pin.leg.body`: URDF, coordinates, energy, momentum, springs, contacts, impact),
its control laws (:mod:`~hopleg_pin.leg.control`), its hybrid system and simulation on the
generic engine (:mod:`~hopleg_pin.leg.hybrid`), its feasibility rule
(:mod:`~hopleg_pin.leg.feasibility`) and the shipped orbit cache (:mod:`~hopleg_pin.leg.cache`).

Nothing of the generic layers imports it, and it imports nothing of the leg's studies or the
front ends (tests/test_layers.py). Importing this package loads nothing else, so that
``import hopleg_pin.leg.params`` does not load Pinocchio."""
