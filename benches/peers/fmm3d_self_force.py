#!/usr/bin/env python3
"""fmm3dpy peer of hoop's far-field self-force sum at large N (issue 15, docs/performance.md).

Same problem as `benches/force_vs_n.py`: a circle of N nodes, R = 50 m * N / 1e6 (the segment
length is 0.314 mm at every N), I = 9000 A. The Biot-Savart field of the segments taken as
current elements J_j = I e_j at their midpoints m_j (the midpoint rule of hoop's far field),

    B(x) = mu0/4pi * curl A,   A(x) = sum_j J_j / |x - m_j|,

is three Laplace FMMs (fmm3dpy.lfmm3d, nd = 3, the potentials and gradients at the sources,
the self term dropped by the library; its kernel is 1/(4 pi r)), B = curl A from the gradients. The force per segment is
I e_i x B(m_i). fmm3dpy is the Flatiron Institute's FMM3D (Fortran, OpenMP); its tolerance
`eps` is a relative precision of the potentials.

Usage: python3 benches/peers/fmm3d_self_force.py [--eps 1e-6] [N ...]
(default N = 1000 10000 65536 131072 1000000; pip install numpy fmm3dpy). Prints one JSON
line per N: wall time of the FMM call and of the whole evaluation, the mean hoop tension of the
point-element sum (a filament without a wire radius: it grows as ln N, it is not the ring
formula's), and for N <= 20000 the RMS error of the FMM force against a direct NumPy sum.
"""
import json
import sys
import time

import numpy as np

MU0_4PI = 1e-7
I = 9000.0


def circle(n):
    r = 50.0 * n / 1e6
    t = 2.0 * np.pi * np.arange(n) / n
    return r, np.stack([r * np.cos(t), r * np.sin(t), np.zeros(n)], axis=1)


def elements(x):
    e = np.roll(x, -1, axis=0) - x
    m = x + 0.5 * e
    return m, e


def force_fmm(m, e, eps):
    import fmm3dpy

    charges = np.ascontiguousarray((I * e).T)  # (3, n): A_b from charges J_b
    t = time.perf_counter()
    out = fmm3dpy.lfmm3d(eps=eps, sources=np.ascontiguousarray(m.T), charges=charges, pg=2, nd=3)
    t_fmm = time.perf_counter() - t
    # (3 components of A, 3 derivatives, n); FMM3D's Laplace kernel is 1/(4 pi r)
    g = out.grad * (4.0 * np.pi)
    b = MU0_4PI * np.stack(
        [g[2, 1] - g[1, 2], g[0, 2] - g[2, 0], g[1, 0] - g[0, 1]], axis=1
    )
    return I * np.cross(e, b), t_fmm


def force_direct(m, e, chunk=512):
    n = len(m)
    f = np.zeros((n, 3))
    j = I * e
    for s in range(0, n, chunk):
        d = m[s : s + chunk, None, :] - m[None, :, :]
        r2 = np.einsum("ijk,ijk->ij", d, d)
        np.fill_diagonal(r2[:, s : s + chunk], np.inf)
        w = r2 ** -1.5
        b = MU0_4PI * np.einsum("ij,ijk->ik", w, np.cross(j[None, :, :], d))
        f[s : s + chunk] = I * np.cross(e[s : s + chunk], b)
    return f


def main():
    args = sys.argv[1:]
    eps = 1e-6
    if "--eps" in args:
        k = args.index("--eps")
        eps = float(args[k + 1])
        del args[k : k + 2]
    ns = [int(float(a)) for a in args] or [1000, 10000, 65536, 131072, 1000000]
    for n in ns:
        r, x = circle(n)
        t0 = time.perf_counter()
        m, e = elements(x)
        row = {"n": n, "eps": eps}
        try:
            f, t_fmm = force_fmm(m, e, eps)
        except Exception as err:  # the library's own failure, reported as such
            row["error"] = repr(err)
            print(json.dumps(row), flush=True)
            continue
        row["fmm_s"] = round(t_fmm, 3)
        if not np.any(f):
            # FMM3D reports a failed allocation on stderr and returns zeros (seen at N = 1e6)
            row["error"] = "the FMM returned all zeros"
            print(json.dumps(row), flush=True)
            continue
        row["total_s"] = round(time.perf_counter() - t0, 3)
        radial = x / np.linalg.norm(x, axis=1)[:, None]
        fr = np.einsum("ij,ij->i", f, radial)
        # a ring's hoop tension from its outward force per length: T = R f/l
        row["tension_far_n"] = float(np.mean(fr / np.linalg.norm(e, axis=1)) * r)
        if n <= 20000:
            fd = force_direct(m, e)
            row["rms_rel_vs_direct"] = float(
                np.sqrt(np.mean(np.sum((f - fd) ** 2, axis=1)) / np.mean(np.sum(fd**2, axis=1)))
            )
        print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
