"""The self-force of your own curve, plotted with matplotlib.

A closed coil of 1 m mean diameter with a three-lobed ripple (any (N, 3) array of nodes in m
will do), 9000 A effective current (100 A x 90 turns), a 2 mm winding bundle. The arrows are
the node forces in N; the colour is the outward normal force per unit length in N/m.

    python python/examples/self_force_curve.py [out.png]
"""

import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import hoop  # noqa: E402

n, current, a = 512, 9000.0, 2e-3  # nodes, effective current n*I (A), bundle radius (m)
th = 2 * np.pi * np.arange(n) / n
r = 0.5 * (1 + 0.2 * np.cos(3 * th))  # m
nodes = np.stack([r * np.cos(th), r * np.sin(th), np.zeros(n)], axis=1)

f = hoop.self_force(nodes, current, a)  # (n, 3) node forces, N
ds = np.linalg.norm(np.roll(nodes, -1, axis=0) - nodes, axis=1)
ds = 0.5 * (ds + np.roll(ds, 1))  # arc length per node, m
t = np.roll(nodes, -1, axis=0) - np.roll(nodes, 1, axis=0)
normal = np.stack([t[:, 1], -t[:, 0], np.zeros(n)], axis=1)  # outward for a counter-clockwise loop
normal /= np.linalg.norm(normal, axis=1)[:, None]
fn = np.einsum("ij,ij->i", f, normal) / ds  # N/m

print(f"net force {np.linalg.norm(f.sum(axis=0)):.3e} N (closed loop: ~0)")
print(f"normal force per length: {fn.min():.1f} .. {fn.max():.1f} N/m")
print(f"self-inductance {hoop.inductance(nodes, a) * 1e6:.3f} uH per turn^2")

fig, ax = plt.subplots(figsize=(6, 6))
ax.plot(*np.vstack([nodes, nodes[:1]])[:, :2].T, "k-", lw=0.8)
k = slice(None, None, 8)
q = ax.quiver(nodes[k, 0], nodes[k, 1], f[k, 0], f[k, 1], fn[k], cmap="viridis")
fig.colorbar(q, ax=ax, label="outward force per length (N/m)")
ax.set_aspect("equal")
ax.set_xlabel("x (m)")
ax.set_ylabel("y (m)")
ax.set_title(f"self-force, {current:.0f} A, a = {a * 1e3:.0f} mm")
out = sys.argv[1] if len(sys.argv) > 1 else "self_force_curve.png"
fig.savefig(out, dpi=120)
print(f"wrote {out}")
