#!/usr/bin/env python3
"""NumPy peer of hoop's self-force far-field sum (benches/self_force.rs).

Same problem as the Rust bench: a circle of N nodes, R = 0.5 m, targets = segment midpoints
(order 1), exact straight-segment field from every segment (the kernel of
hoop::magnetics::kernel::SegmentSoA::field_sum, filament, no thickness factor):

    r1 = A - P, r2 = B - P
    B  ∝ (|r1| + |r2|) r1 × r2 / (|r1| |r2| (|r1| |r2| + r1·r2))

The self segment and its neighbours (a window of W on each side, W = 1 by default) are masked
to zero, so pairs = N (N - (2W + 1)) like hoop's count; the arithmetic is still done on all N²
pairs (that's what vectorised NumPy does), so the "pairs/s" here is the useful-pair rate.
Targets are processed in chunks of about CHUNK_ELEMS pairs so the temporaries stay cache-sized.
NumPy element-wise ufuncs run on one thread.

Usage: python3 benches/peers/numpy_self_force.py [N ...]   (default N = 1024 4096 16384)
Optional: if magpylib is importable, also times its current-polyline field for comparison.
"""
import os
import sys
import time

import numpy as np

R = 0.5
I = 9000.0
MU0_4PI = 1e-7
# elements (targets x segments) per chunk: 64k doubles = 512 KiB per temporary, which keeps the
# ~20 temporaries in L2/L3; much larger chunks (e.g. 256 targets at N = 16k) run 2-3x slower
CHUNK_ELEMS = int(os.environ.get("CHUNK_ELEMS", "65536"))
WINDOW = 1  # near segments skipped on each side of the target segment


def circle(n):
    t = 2.0 * np.pi * np.arange(n) / n
    return np.stack([R * np.cos(t), R * np.sin(t), np.zeros(n)], axis=1)


def far_field(nodes, window=WINDOW, chunk=None):
    """Field (per unit current, without mu0/4pi) at every segment midpoint from all far segments."""
    n = len(nodes)
    chunk = chunk or max(1, CHUNK_ELEMS // n)
    a = nodes                      # (N,3) segment starts
    b = np.roll(nodes, -1, axis=0)  # (N,3) segment ends
    mid = 0.5 * (a + b)
    ax, ay, az = (np.ascontiguousarray(a[:, k]) for k in range(3))
    bx, by, bz = (np.ascontiguousarray(b[:, k]) for k in range(3))
    out = np.empty((n, 3))
    seg = np.arange(n)
    for lo in range(0, n, chunk):
        hi = min(lo + chunk, n)
        p = mid[lo:hi]
        px, py, pz = p[:, 0:1], p[:, 1:2], p[:, 2:3]
        x1, y1, z1 = ax - px, ay - py, az - pz
        x2, y2, z2 = bx - px, by - py, bz - pz
        n1 = np.sqrt(x1 * x1 + y1 * y1 + z1 * z1)
        n2 = np.sqrt(x2 * x2 + y2 * y2 + z2 * z2)
        n12 = n1 * n2
        dot = x1 * x2 + y1 * y2 + z1 * z2
        den = n12 * (n12 + dot)
        # cyclic distance between target segment j and source segment k
        d = np.abs(seg[None, :] - np.arange(lo, hi)[:, None])
        d = np.minimum(d, n - d)
        f = np.where(d > window, (n1 + n2) / np.maximum(den, 1e-300), 0.0)
        out[lo:hi, 0] = ((y1 * z2 - z1 * y2) * f).sum(axis=1)
        out[lo:hi, 1] = ((z1 * x2 - x1 * z2) * f).sum(axis=1)
        out[lo:hi, 2] = ((x1 * y2 - y1 * x2) * f).sum(axis=1)
    return out


def time_it(fn, min_time=1.0, max_reps=10):
    """Best-of wall time (s) of fn(), repeating until min_time has elapsed (at least once)."""
    best, total, reps = float("inf"), 0.0, 0
    while reps < max_reps and (total < min_time or reps < 1):
        t0 = time.perf_counter()
        fn()
        dt = time.perf_counter() - t0
        best, total, reps = min(best, dt), total + dt, reps + 1
    return best, reps


def check(nodes):
    """Sanity: outward force on the ring ~ the filament hoop tension with a window cutoff."""
    b = far_field(nodes)
    a = nodes
    e = np.roll(nodes, -1, axis=0) - a
    f = I * I * MU0_4PI * np.cross(e, b)  # force per segment (N)
    mid = a + 0.5 * e
    fr = (f * mid).sum(axis=1) / np.linalg.norm(mid, axis=1)
    return fr.sum() / (2 * np.pi)  # tension T = sum(F_r) / 2π


def main():
    ns = [int(x) for x in sys.argv[1:]] or [1024, 4096, 16384]
    print(f"numpy {np.__version__} (single thread), chunk={CHUNK_ELEMS} pairs, window={WINDOW}")
    print(f"{'N':>7} {'order':>5} {'pairs':>12} {'wall_s':>9} {'pairs_per_s':>12}  reps  T_check_N")
    for n in ns:
        nodes = circle(n)
        pairs = n * (n - (2 * WINDOW + 1))
        # best of >= 1 s of repeats (at most 10); 2 repeats for N > 4096
        t, reps = time_it(lambda: far_field(nodes), min_time=1.0 if n <= 4096 else 1e9,
                          max_reps=10 if n <= 4096 else 2)
        tension = check(nodes) if n <= 4096 else float("nan")
        print(f"{n:>7} {1:>5} {pairs:>12d} {t:>9.4f} {pairs / t:>12.3e}  {reps:>4}  {tension:.1f}")

    try:
        import magpylib as magpy  # optional reference point
    except ImportError:
        print("magpylib not installed: skipping (pip install magpylib)")
        return
    print(f"magpylib {magpy.__version__}: Polyline current field at the N segment midpoints")
    for n in [n for n in ns if n <= 4096]:
        nodes = circle(n)
        closed = np.vstack([nodes, nodes[:1]])
        mid = 0.5 * (nodes + np.roll(nodes, -1, axis=0)) * 0.999  # just off the wire
        try:
            src = magpy.current.Polyline(current=I, vertices=closed)
        except AttributeError:  # magpylib < 5
            src = magpy.current.Line(current=I, vertices=closed)
        t, reps = time_it(lambda: src.getB(mid), min_time=1.0, max_reps=5)
        pairs = n * n
        print(f"{n:>7} {1:>5} {pairs:>12d} {t:>9.4f} {pairs / t:>12.3e}  {reps:>4}")


if __name__ == "__main__":
    main()
