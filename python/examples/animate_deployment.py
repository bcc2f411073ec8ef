"""A deployment animated from Result.positions: a half-folded 1 m coil opening under its own
magnetic force (Expand mode), saved as a GIF with matplotlib.

    python python/examples/animate_deployment.py [out.gif]
"""

import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.animation import FuncAnimation, PillowWriter  # noqa: E402
import numpy as np  # noqa: E402

import hoop  # noqa: E402

scenario = hoop.Scenario.from_toml(
    """
mode = "expand"
[[coil]]
name = "half_fold"
shape = "half_fold"
nodes = 64
[solver]
t_end = 3.0
output_every = 0.05
"""
)
res = hoop.run(scenario, progress=True)  # a bar (tqdm when installed)
p = res.positions  # (frames, nodes, 3), m
t = res.timeseries["t"]  # s
print(res.status, p.shape, f"circularity {res.summary['final']['circularity']:.4f}")

fig = plt.figure(figsize=(6, 6))
ax = fig.add_subplot(projection="3d")  # the fold opens out of its plane
lo, hi = p.min(axis=(0, 1)), p.max(axis=(0, 1))
mid, half = 0.5 * (lo + hi), 0.55 * (hi - lo).max()
ax.set_xlim(mid[0] - half, mid[0] + half)
ax.set_ylim(mid[1] - half, mid[1] + half)
ax.set_zlim(mid[2] - half, mid[2] + half)
ax.set_box_aspect((1, 1, 1))
ax.set_xlabel("x (m)")
ax.set_ylabel("y (m)")
ax.set_zlabel("z (m)")
(line,) = ax.plot([], [], [], "o-", ms=2)
title = ax.set_title("")


def frame(k):
    xyz = np.vstack([p[k], p[k, :1]])  # closed loop
    line.set_data_3d(xyz[:, 0], xyz[:, 1], xyz[:, 2])
    title.set_text(f"t = {t[k]:.2f} s")
    return line, title


anim = FuncAnimation(fig, frame, frames=len(p), interval=50)
out = sys.argv[1] if len(sys.argv) > 1 else "deployment.gif"
anim.save(out, writer=PillowWriter(fps=20))
print(f"wrote {out}")
