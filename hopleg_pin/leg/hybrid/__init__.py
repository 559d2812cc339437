"""The leg's hybrid system on the generic engine (:mod:`hopleg_pin.hybrid.engine`): its modes,
guards and resets, their Jacobians, the held energy, slip, and simulate()."""
