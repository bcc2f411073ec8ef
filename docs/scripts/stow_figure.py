"""Snapshots of a stowed coil opening, seen along its axis, with the fairing's circle.

Usage (needs numpy and matplotlib):
    python3 docs/scripts/stow_figure.py RUN_DIR OUT.png [--fairing-diameter 4.5] [--times 0 0.5 1 2 3 5.75]

RUN_DIR is a `hoop run` output folder (positions.npy, timeseries.csv). Each panel is the
frame nearest the time asked, about the frame's centroid, with its circularity and the
enclosed area's share of the final circle's.
"""
import argparse

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt

ap = argparse.ArgumentParser()
ap.add_argument("run")
ap.add_argument("out")
ap.add_argument("--fairing-diameter", type=float, default=4.5)
ap.add_argument("--times", type=float, nargs="+", default=[0.0, 0.5, 1.0, 2.0, 3.0, 5.75])
a = ap.parse_args()

x = np.load(f"{a.run}/positions.npy")
ts = np.genfromtxt(f"{a.run}/timeseries.csv", delimiter=",", names=True)
t = np.atleast_1d(ts["t"])
frames = min(len(x), len(t))
perimeter = np.linalg.norm(np.roll(x[0], -1, axis=0) - x[0], axis=1).sum()
r_circle = perimeter / (2 * np.pi)
lim = 1.1 * max(r_circle, a.fairing_diameter / 2)

fig, axes = plt.subplots(1, len(a.times), figsize=(2.6 * len(a.times), 3.0))
for ax, want in zip(np.atleast_1d(axes), a.times):
    i = int(np.argmin(np.abs(t[:frames] - want)))
    p = x[i] - x[i].mean(axis=0)
    p = np.vstack([p, p[:1]])
    ax.plot(p[:, 0], p[:, 1], lw=0.6)
    ax.add_patch(plt.Circle((0, 0), a.fairing_diameter / 2, fill=False, ls="--", lw=0.6, color="grey"))
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    area = ts["area_m2"][i] / (np.pi * r_circle**2)
    ax.set_title(f"t = {t[i]:.2f} s\ncirc. {ts['circularity'][i]:.4f}, area {area:.2f}", fontsize=8)
fig.suptitle(f"{perimeter:.1f} m of wire, {x.shape[1]} nodes; dashed: the {a.fairing_diameter} m fairing", fontsize=9)
fig.tight_layout(rect=(0, 0, 1, 0.9))
fig.savefig(a.out, dpi=110)
print(f"wrote {a.out}: frames at t = {[round(float(t[int(np.argmin(np.abs(t[:frames] - w)))]), 3) for w in a.times]}")
