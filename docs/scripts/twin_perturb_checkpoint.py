#!/usr/bin/env python3
"""Move every node of a stopped hoop run by EPS metres in a random 3-D direction (in its
checkpoint.json), then restore every segment length (the inextensible coil's rest lengths,
which a resume rebuilds from the scenario) by a minimum-norm Newton projection, and set the
run's t_end, so that `hoop run --resume DIR` continues from the perturbed state (EPS = 0 only
sets t_end: the unperturbed twin).

usage: twin_perturb_checkpoint.py DIR EPS SEED T_END
"""
import json, re, sys
import numpy as np

run, eps, seed, t_end = sys.argv[1], float(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
ck = json.load(open(f"{run}/checkpoint.json"))
x = np.array(ck["state"]["x"])
r = np.random.default_rng(seed).normal(size=x.shape)
y = x + eps * r / np.linalg.norm(r, axis=1, keepdims=True)
n, rest = len(x), np.linalg.norm(np.roll(x, -1, 0) - x, axis=1)
for it in range(10):  # c_j = |y_j+1 - y_j| - rest_j = 0; y -= G^T (G G^T)^-1 c
    e = np.roll(y, -1, 0) - y
    c = np.linalg.norm(e, axis=1) - rest
    u = e / np.linalg.norm(e, axis=1, keepdims=True)
    ggt = 2.0 * np.eye(n)
    for j in range(n):
        ggt[j, (j + 1) % n] = ggt[(j + 1) % n, j] = -u[j] @ u[(j + 1) % n]
    mu = np.linalg.solve(ggt, c)
    g = np.zeros_like(y)  # G^T mu: -u_j mu_j at node j, +u_j mu_j at node j+1
    g -= u * mu[:, None]
    g += np.roll(u * mu[:, None], 1, 0)
    y -= g
print(f"moved by {np.linalg.norm(y - x, axis=1).max():.3e} m, length error {np.abs(c).max():.1e} m")
ck["state"]["x"] = y.tolist()
json.dump(ck, open(f"{run}/checkpoint.json", "w"))
s = open(f"{run}/scenario.toml").read()
open(f"{run}/scenario.toml", "w").write(re.sub(r"(?m)^t_end = .*$", f"t_end = {t_end}", s))
