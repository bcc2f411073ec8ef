"""A deployment animated from Result.positions: a half-folded 1 m coil opening under its own
magnetic force (Expand mode), saved as a GIF with matplotlib.

    python python/examples/animate_deployment.py [out.gif]
"""

import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.animation import FuncAnimation, PillowWriter  # noqa: E402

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

fig, ax = plt.subplots(figsize=(5, 5))
lim = 1.1 * abs(p[..., :2]).max()
ax.set_xlim(-lim, lim)
ax.set_ylim(-lim, lim)
ax.set_aspect("equal")
ax.set_xlabel("x (m)")
ax.set_ylabel("y (m)")
(line,) = ax.plot([], [], "o-", ms=2)
title = ax.set_title("")


def frame(k):
    xy = p[k, :, :2]
    line.set_data([*xy[:, 0], xy[0, 0]], [*xy[:, 1], xy[0, 1]])
    title.set_text(f"t = {t[k]:.2f} s")
    return line, title


anim = FuncAnimation(fig, frame, frames=len(p), interval=50)
out = sys.argv[1] if len(sys.argv) > 1 else "deployment.gif"
anim.save(out, writer=PillowWriter(fps=20))
print(f"wrote {out}")
