#!/usr/bin/env python3
"""Write a copy of a hoop mesh with every node moved by EPS metres in a random 3-D direction.

usage: twin_perturb.py IN.txt OUT.txt EPS SEED   (EPS = 0 copies the nodes unchanged)
"""
import sys
import numpy as np

src, dst, eps, seed = sys.argv[1], sys.argv[2], float(sys.argv[3]), int(sys.argv[4])
nodes, header = [], []
for line in open(src):
    s = line.split("#", 1)[0].split()
    if s:
        nodes.append([float(v) for v in s])
    elif line.startswith("# name") or line.startswith("# description"):
        header.append(line)  # `length_m` is dropped: the perimeter changes by ~eps
x = np.array(nodes)
d = np.random.default_rng(seed).normal(size=x.shape)
x += eps * d / np.linalg.norm(d, axis=1, keepdims=True)
with open(dst, "w") as f:
    f.writelines(header)
    for p in x:
        f.write(" ".join(f"{v:.16e}" for v in p) + "\n")
