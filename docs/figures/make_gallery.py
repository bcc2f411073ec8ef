"""Expand gallery: snapshots and circularity of every fold in meshes/ deploying.

Usage (from the repository root; needs numpy and matplotlib):
    for s in half_fold accordion3 accordion5 peanut asymmetric pop_up_tent; do
        printf '[[coil]]\nshape = "%s"\nnodes = 128\n[solver]\nt_end = 8.0\noutput_every = 0.05\n' $s > /tmp/$s.toml
        timeout -s INT 180 cargo run --release -- run /tmp/$s.toml --out /tmp/gallery/$s
    done
    python3 docs/figures/make_gallery.py /tmp/gallery docs/figures
"""
import sys, os
import numpy as np
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

src, dst = sys.argv[1], sys.argv[2]
for name in sorted(os.listdir(src)):
    d = os.path.join(src, name)
    if not os.path.exists(os.path.join(d, "positions.npy")):
        continue
    x = np.load(os.path.join(d, "positions.npy"))
    ts = np.genfromtxt(os.path.join(d, "timeseries.csv"), delimiter=",", names=True)
    t = ts["t"]
    k = 7
    idx = np.unique(np.concatenate([np.linspace(0, min(len(x) - 1, np.searchsorted(t, 1.0)), k - 1).astype(int), [len(x) - 1]]))
    fig = plt.figure(figsize=(2.0 * len(idx), 7.0))
    for c, i in enumerate(idx):
        # about the frame's centroid: the ring may drift off the origin
        p = np.vstack([x[i], x[i][:1]]) - x[i].mean(axis=0)
        for r, (a, b, lab) in enumerate([(0, 1, "x-y"), (0, 2, "x-z"), (1, 2, "y-z")]):
            ax = fig.add_subplot(4, len(idx), r * len(idx) + c + 1)
            ax.plot(p[:, a], p[:, b], lw=0.8)
            ax.set_aspect("equal")
            ax.set_xlim(-0.6, 0.6)
            ax.set_ylim(-0.6, 0.6)
            ax.set_xticks([])
            ax.set_yticks([])
            if c == 0:
                ax.set_ylabel(lab)
            if r == 0:
                ax.set_title(f"t = {t[i]:.2f} s", fontsize=8)
    ax = fig.add_subplot(4, 1, 4)
    ax.semilogy(t, 1.0 - np.minimum(ts["circularity"], 1 - 1e-9), label="1 - circularity")
    ax.semilogy(t, np.maximum(ts["max_speed_m_s"], 1e-12), label="max speed (m/s)")
    ax.set_xlabel("t (s)")
    ax.legend(fontsize=7)
    fig.suptitle(name, fontsize=10)
    fig.tight_layout()
    fig.savefig(os.path.join(dst, f"expand_{name}.png"), dpi=80)
    plt.close(fig)
    print("wrote", os.path.join(dst, f"expand_{name}.png"))
