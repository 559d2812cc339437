"""Find the periodic orbit of case A (and of A with another K_v) and read its Floquet
multipliers: the orbit is stable when every nontrivial multiplier is inside the unit circle.

    python examples/orbit_multipliers.py [--kv KV]
"""

from __future__ import annotations

import argparse

import hopleg_pin as hl


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--kv", type=float, default=None,
                    help="foot-placement offset K_v in m (default: case A's 0.4)")
    a = ap.parse_args(argv)

    overrides = {} if a.kv is None else {"control.Kv": a.kv}
    orb = hl.orbit(case="A", set=overrides)   # an OrbitResult (frozen record)
    if not orb.converged:
        raise SystemExit(f"no orbit: {orb.status} ({orb.message})")
    kv = orb.params.control.Kv
    print(f"K_v = {kv:g} m: {orb.status} in {orb.iterations} Newton iteration(s), "
          f"|residual| = {orb.residual_norm:.1e}")
    print(f"period {orb.hop.period:.4f} s, mean velocity {orb.hop.mean_velocity:+.3f} m/s")
    print("nontrivial multipliers (|mu| < 1: the perturbation decays):")
    for mu in orb.floquet.nontrivial:
        print(f"  {mu.real:+.5f} {mu.imag:+.5f}i   |mu| = {abs(mu):.5f}")
    print("trivial multipliers: " + ", ".join(f"{t.reason} {abs(t.value):.2g}"
                                              for t in orb.floquet.trivial))
    print(f"spectral radius {orb.spectral_radius:.5f}: "
          f"{'stable' if orb.stable else 'unstable'}")


if __name__ == "__main__":
    main()
