#!/usr/bin/env python3
"""Separation of two hoop runs: per frame, the largest node distance (raw and after the best
rigid alignment of B onto A, Kabsch) and |circularity A - circularity B|; then the fitted
growth rate of ln(separation) over time windows.

usage: twin_separation.py DIR_A DIR_B [T0:T1 ...]   (default windows 0.05:0.3 0.3:0.6)
"""
import sys
import numpy as np

a, b = sys.argv[1], sys.argv[2]
wins = [tuple(map(float, w.split(":"))) for w in sys.argv[3:]] or [(0.05, 0.3), (0.3, 0.6)]
xa, xb = np.load(f"{a}/positions.npy"), np.load(f"{b}/positions.npy")
ta = np.genfromtxt(f"{a}/timeseries.csv", delimiter=",", names=True)
tb = np.genfromtxt(f"{b}/timeseries.csv", delimiter=",", names=True)
n = min(len(xa), len(xb), len(ta), len(tb))
t, dc = ta["t"][:n], np.abs(ta["circularity"][:n] - tb["circularity"][:n])
raw, shape = np.zeros(n), np.zeros(n)
for k in range(n):
    p, q = xa[k], xb[k]
    raw[k] = np.linalg.norm(p - q, axis=1).max()
    pc, qc = p - p.mean(0), q - q.mean(0)
    u, _, vt = np.linalg.svd(qc.T @ pc)
    r = u @ np.diag([1, 1, np.sign(np.linalg.det(u @ vt))]) @ vt
    shape[k] = np.linalg.norm(pc - qc @ r, axis=1).max()
print("t_s max_node_dist_m shape_dist_m d_circularity")
for k in range(n):
    print(f"{t[k]:.3f} {raw[k]:.3e} {shape[k]:.3e} {dc[k]:.3e}")
for t0, t1 in wins:
    m = (t >= t0 - 1e-9) & (t <= t1 + 1e-9) & (raw > 0)
    if m.sum() < 2:
        continue
    lam = np.polyfit(t[m], np.log(raw[m]), 1)[0]
    lam_s = np.polyfit(t[m], np.log(np.maximum(shape[m], 1e-300)), 1)[0]
    print(f"# lambda over {t0}-{t1} s: {lam:.1f} 1/s (max node dist), {lam_s:.1f} 1/s (shape)")
