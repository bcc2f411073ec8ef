"""A small design loop: the tether stiffness that holds two repelling coils at a chosen
equilibrium separation (scipy.optimize.brentq around hoop.run).

The Separate baseline (seed Table 5: two 1 m coils of 100 A x 90 turns, opposite currents,
tethered) runs to its steady state; the steady separation falls as the tethers stiffen. Each
run takes a fraction of a second at 17 nodes per coil.

    python python/examples/tether_design.py [target separation in m, default 6.05]
"""

import sys

import numpy as np
from scipy.optimize import brentq

import hoop

target = float(sys.argv[1]) if len(sys.argv) > 1 else 6.05  # m
base = hoop.preset("separate-baseline", {"solver.t_end": 1000.0})
print("tether stiffness now:", base.to_dict()["tethers"]["stiffness"], "N/m")


def separation(k):
    """Steady separation (m) with tether stiffness k (N/m)."""
    s = base.copy()
    s.set("tethers.stiffness", float(k))
    res = hoop.run(s)
    if not res.summary["steady"]:
        raise RuntimeError(f"k = {k} N/m: no steady state by t = {res.summary['t_end_s']} s")
    d = res.summary["final"]["separation_m"]
    print(f"  k = {k:.6g} N/m -> separation {d:.6f} m ({res.summary['steps']} steps)")
    return d


lo, hi = 0.02, 5.0  # N/m
k = brentq(lambda k: separation(k) - target, lo, hi, xtol=1e-6, rtol=1e-8)
print(f"stiffness for {target} m: {k:.6g} N/m")
ks = np.geomspace(lo, hi, 6)
print("check:", {f"{x:.3g}": round(separation(x), 4) for x in ks})
