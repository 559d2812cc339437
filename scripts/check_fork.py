#!/usr/bin/env python
"""Does a fork-started worker solve the same orbit as the parent (Pinocchio model built in the parent first)?"""
import multiprocessing as mp, numpy as np, time
from hopleg_pin import load_params
from hopleg_pin.leg.cache import load_cache
from hopleg_pin.studies.orbit import find_orbit

p = load_params().case("B"); x0 = np.array(load_cache()["B"]["touchdown_state"])

def solve(_):
    r = find_orbit(p, x0)
    return r.touchdown_state, r.spectral_radius

if __name__ == "__main__":
    ref = solve(0)          # the parent has built and used Pinocchio models
    for method in ("fork", "spawn"):
        t = time.time()
        with mp.get_context(method).Pool(2) as pool:
            out = pool.map(solve, range(2))
        d = max(np.max(np.abs(o[0] - ref[0])) for o in out)
        print(method, "max |dx| vs parent", d, "radius", [o[1] for o in out], f"{time.time()-t:.1f} s")
