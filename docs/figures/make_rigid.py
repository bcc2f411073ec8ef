"""Rigid-coil figures: seed Figures 17-22 (NIAC Phase I report, section 3.4.4) redone with hoop.

Usage (from the repository root; needs numpy and matplotlib):
    cargo build --release
    python3 docs/figures/make_rigid.py          # or HOOP=/path/to/hoop python3 ...

Runs every simulation one at a time in a temporary folder, writes docs/figures/rigid_*.png and
prints the tables of docs/rigid.md (markdown) on stdout; progress and warnings on stderr.
About 2 minutes on 2 cores.
"""
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile

import numpy as np
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

HOOP = os.path.abspath(os.environ.get("HOOP", "target/release/hoop"))
HERE = os.path.dirname(os.path.abspath(__file__))
TMP = tempfile.mkdtemp(prefix="hoop_rigid_")

K0, B0 = 0.1, 2.0 / 3.0          # N/m, kg/s (seed Table 5)
KAPPA0, BETA0 = 1.0, 60.0        # N m/rad, N m s/rad
R = 0.5                          # m
EPS, HOLD = 2e-6, 100.0          # the solver's steady-state criterion (rigid-mode defaults)
TIMEOUT = 120.0                  # s of wall time per run (normal runs take 0.1-20 s)
COLORS = {0.1: "tab:blue", 1.0: "black", 10.0: "tab:red"}
LAWS = {"biot-savart": "-", "dipole": ":", "dipole-seed": "-."}
LAW_NAME = {"biot-savart": "Biot-Savart", "dipole": "dipole (with couple)",
            "dipole-seed": "dipole-seed (no couple)"}
FREE = 'coil.motion="free"'      # 6 DoF instead of the preset's axial (seed) model
ROWS = []                        # (table, row dict) for the markdown tables
_count = [0]


def hoop(args, timeout=None):
    """Run hoop; returns stdout, or None when the run exceeded `timeout` (killed)."""
    try:
        p = subprocess.run([HOOP] + args, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return None
    if p.returncode != 0:
        sys.exit(f"hoop {' '.join(args)} failed ({p.returncode}):\n{p.stderr[-2000:]}")
    return p.stdout


def tilts_deg(pos, nodes):
    """Tilt (deg) of each coil's best-fit plane normal from the z axis: array frames x coils."""
    nc = pos.shape[1] // nodes
    out = np.zeros((pos.shape[0], nc))
    for f in range(pos.shape[0]):
        for c in range(nc):
            p = pos[f, c * nodes:(c + 1) * nodes]
            n = np.linalg.svd(p - p.mean(0))[2][2]
            out[f, c] = math.degrees(math.atan2(math.hypot(n[0], n[1]), abs(n[2])))
    return out


def run(preset, sets, nodes=17, stop=True, tilt=False):
    """One simulation to t_end (no early stop, output every 0.5 s) for the curve and, if `stop`,
    one with the default early stop for the deployment time. A run that exceeds TIMEOUT is
    killed and reported; its partial time series is kept."""
    _count[0] += 1
    res = {"stop": None, "stalled": False, "err_max": 0.0}
    kinds = [("curve", ["solver.steady_hold=1e9", "solver.output_every=0.5"])]
    if stop:
        kinds.append(("stop", []))
    for kind, extra in kinds:
        out = os.path.join(TMP, f"run{_count[0]:03d}_{kind}")
        args = ["run", "--preset", preset, "--out", out]
        for s in list(sets) + extra:
            args += ["--set", s]
        done = hoop(args, timeout=TIMEOUT) is not None
        ts = np.genfromtxt(os.path.join(out, "timeseries.csv"), delimiter=",", names=True)
        summ = None
        if done:
            with open(os.path.join(out, "summary.json")) as f:
                summ = json.load(f)
            if summ["status"] != "finished":
                print(f"WARNING: {preset} {sets} ({kind}): status {summ['status']}", file=sys.stderr)
        else:
            res["stalled"] = True
            print(f"WARNING: {preset} {sets} ({kind}): killed after {TIMEOUT:.0f} s wall at "
                  f"t = {ts['t'][-1]:.1f} s, {int(ts['steps'][-1])} steps, "
                  f"{int(ts['rejected_steps'][-1])} rejected", file=sys.stderr)
        res["err_max"] = max(res["err_max"],
                             float(np.nanmax(np.abs(ts["energy_balance_error_rel"]))))
        if kind == "curve":
            res["summary"] = summ
            res["t"], res["sep"] = ts["t"], ts["separation_m"]
            res["angle"] = ts["hinge_angle_deg"] if "hinge_angle_deg" in ts.dtype.names else None
            res["tension"] = ts["tether_tension_0_n"] if "tether_tension_0_n" in ts.dtype.names else None
            res["wall"] = summ["wall_s"] if summ else float("nan")
            pos = os.path.join(out, "positions.npy")
            if tilt and done:
                res["tilt"] = tilts_deg(np.load(pos), nodes)
        else:
            res["stop"] = summ
        shutil.rmtree(out)
    st = res["stop"]
    res["deploy"] = st["deployment_time_s"] if st else None
    res["steady_sep"] = st["final"]["separation_m"] if st and st["steady"] else None
    res["steady_angle"] = st["final"]["hinge_angle_deg"] if st and st["steady"] else None
    print(f"{preset} {sets}: deployment {res['deploy']}, max energy error {res['err_max']:.1e}, "
          f"wall {res['wall']:.2f} s", file=sys.stderr)
    if res["err_max"] > 1e-3:
        print(f"WARNING: {preset} {sets}: energy balance error {res['err_max']:.2e}", file=sys.stderr)
    return res


def fmt_t(x):
    return "not steady" if x is None else f"{x:.1f}"


def separate_row(table, label, law, r):
    i = int(np.argmax(r["sep"]))
    ss = r["steady_sep"]
    ROWS.append((table, {
        "case": label, "law": law,
        "deploy. time (s)": fmt_t(r["deploy"]),
        "steady sep. (m)": "—" if ss is None else f"{ss:.4f}",
        "peak sep. (m) @ t (s)": f"{r['sep'][i]:.4f} @ {r['t'][i]:.1f}",
        "overshoot (mm)": "—" if ss is None else f"{1000 * (r['sep'][i] - ss):.1f}",
        "sep. at t_end (m)": f"{r['sep'][-1]:.4f} @ {r['t'][-1]:.0f}",
        "max energy err": f"{r['err_max']:.1e}",
    }))


def unfold_row(table, label, law, r):
    a, t = r["angle"], r["t"]
    fin = a[-1]
    i = int(np.argmax(a))
    # extrema of the angle further than 0.01 deg from the angle at t_end
    d = np.diff(a)
    ext = [j for j in range(1, len(d)) if d[j - 1] * d[j] < 0 and abs(a[j] - fin) > 0.01]
    ROWS.append((table, {
        "case": label, "law": law,
        "deploy. time (s)": fmt_t(r["deploy"]),
        "angle at 600 s (deg)": f"{fin:.3f}",
        "peak (deg) @ t (s)": f"{a[i]:.3f} @ {t[i]:.0f}",
        "extrema > 0.01°": str(len(ext)),
        "max energy err": f"{r['err_max']:.1e}",
    }))


def title(ax, n, what):
    ax.set_title(f"hoop: seed Figure {n}\n{what}", fontsize=10)


def save(fig, name):
    path = os.path.join(HERE, name)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    print(f"wrote {path}", file=sys.stderr)


# ---------------------------------------------------------------------------------------------
def force_z(dist_m, law, nodes):
    out = hoop(["force", "--preset", "separate-baseline", "--json",
                "--set", f"force_law={law}", "--set", f"coil.nodes={nodes}",
                "--set", f"coil[1].center=[0.0,0.0,{float(dist_m)!r}]"])
    return json.loads(out)["coils"][1]["force"][2]


def fig17():
    """Initial coaxial force vs distance, dipole vs Biot-Savart."""
    seed_d = [5.021, 10.05, 15.07, 15.98, 16.98, 20.0]
    seed_e = [16.5, 4.7, 2.2, 2.0, 1.8, 1.3]
    dr = np.unique(np.concatenate([np.geomspace(2.0, 30.0, 40), seed_d]))
    F = {}
    for law, n in (("biot-savart", 17), ("dipole", 17), ("biot-savart", 256), ("dipole", 256)):
        F[(law, n)] = np.array([force_z(x * R, law, n) for x in dr])
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 8), sharex=True)
    a1.semilogy(dr, F[("biot-savart", 17)], "b-", label="Biot-Savart, 17 nodes")
    a1.semilogy(dr, F[("dipole", 17)], "b:", label="dipole, 17-node polygon area")
    a1.semilogy(dr, F[("biot-savart", 256)], "k-", lw=0.8, label="Biot-Savart, 256 nodes")
    a1.semilogy(dr, F[("dipole", 256)], "k:", lw=0.8, label="dipole, 256-node polygon area")
    a1.set_ylabel("repulsive force on coil 1 (N)")
    a1.legend()
    a1.grid(True, which="both", alpha=0.3)
    title(a1, 17, "coaxial coils, R = 0.5 m both, 9000 A-turns each, opposite senses")
    for n, c in ((17, "b"), (256, "k")):
        e = 100 * (F[("dipole", n)] - F[("biot-savart", n)]) / F[("dipole", n)]
        a2.plot(dr, e, c + "-", label=f"{n} nodes")
    a2.plot(seed_d, seed_e, "rs", label="seed Table 4 (1 m and 0.98 m coils)")
    a2.axhline(2.0, color="grey", lw=0.6, ls="--")
    a2.set_xlabel("centre distance d / R")
    a2.set_ylabel("(F_dipole − F_BS) / F_dipole (%)")
    a2.set_ylim(0, 40)
    a2.legend()
    a2.grid(True, alpha=0.3)
    save(fig, "rigid_fig17.png")
    for x in [2.0] + seed_d + [30.0]:
        j = int(np.argmin(abs(dr - x)))
        r = {"d/R": f"{dr[j]:.4g}"}
        for n in (17, 256):
            fb, fd = F[("biot-savart", n)][j], F[("dipole", n)][j]
            r[f"F_BS {n} (N)"] = f"{fb:.4e}"
            r[f"F_dip {n} (N)"] = f"{fd:.4e}"
            r[f"err {n} (%)"] = f"{100 * (fd - fb) / fd:.2f}"
        r["seed (%)"] = f"{seed_e[seed_d.index(dr[j])]}" if dr[j] in seed_d else ""
        ROWS.append(("fig17", r))


def separate_fig(n, key, base, symbol, unit):
    fig, ax = plt.subplots(figsize=(8, 5))
    for f in (0.1, 1.0, 10.0):
        for law in ("biot-savart", "dipole"):
            r = run("separate-baseline", [f"tethers.{key}={float(f * base)!r}", f"force_law={law}"])
            ax.plot(r["t"], r["sep"], color=COLORS[f], ls=LAWS[law],
                    label=f"{symbol} = {f:g} {symbol}0, {LAW_NAME[law]}")
            separate_row(f"fig{n}", f"{symbol} = {f:g} {symbol}0", law, r)
    ax.axhline(6.0, color="grey", lw=0.6, ls="--")
    ax.set_xlim(0, 400)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("centre separation (m)")
    other = "b = b0" if key == "stiffness" else "k = k0"
    title(ax, n, f"Separate, {symbol} varied ({symbol}0 = {base:.4g} {unit}), {other}, "
          "dashpot tethers, axial motion, 17 nodes")
    ax.legend(fontsize=8, ncol=2)
    ax.grid(True, alpha=0.3)
    save(fig, f"rigid_fig{n}.png")


def unfold_fig(n, key, base, symbol, unit):
    fig, ax = plt.subplots(figsize=(8, 5))
    for f in (0.1, 1.0, 10.0):
        for law in ("biot-savart", "dipole", "dipole-seed"):
            r = run("unfold-baseline", [f"hinge.{key}={float(f * base)!r}", f"force_law={law}"])
            ax.plot(r["t"], r["angle"], color=COLORS[f], ls=LAWS[law],
                    label=f"{symbol} = {f:g} {symbol}0, {LAW_NAME[law]}")
            unfold_row(f"fig{n}", f"{symbol} = {f:g} {symbol}0", law, r)
    ax.set_xlim(0, 600)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("angle between panels (deg)")
    other = "β = β0" if key == "stiffness" else "κ = κ0"
    title(ax, n, f"Unfold, {symbol} varied ({symbol}0 = {base:g} {unit}), {other}, 17 nodes")
    ax.legend(fontsize=7, ncol=3)
    ax.grid(True, alpha=0.3)
    save(fig, f"rigid_fig{n}.png")


def fig22():
    fig = plt.figure(figsize=(8, 7.5))
    gs = fig.add_gridspec(2, 2, height_ratios=[1.4, 1])
    ax = fig.add_subplot(gs[0, :])
    z1, z2 = fig.add_subplot(gs[1, 0]), fig.add_subplot(gs[1, 1])
    curves = []
    for nodes, c in ((9, "black"), (17, "tab:blue"), (25, "tab:red"), (33, "tab:green"),
                     (256, "grey")):
        r = run("separate-baseline", [f"coil.nodes={nodes}"], nodes=nodes)
        curves.append((r, dict(color=c, ls="-", lw=1.0 if nodes < 256 else 0.8,
                               label=f"Biot-Savart, {nodes} nodes")))
        separate_row("fig22", f"{nodes} nodes", "biot-savart", r)
    for nodes, c in ((17, "tab:blue"), (256, "grey")):
        r = run("separate-baseline", ["force_law=dipole", f"coil.nodes={nodes}"], nodes=nodes)
        curves.append((r, dict(color=c, ls=":", label=f"dipole, {nodes}-node polygon area")))
        separate_row("fig22", f"{nodes} nodes", "dipole", r)
    for r, kw in curves:
        for a in (ax, z1, z2):
            a.plot(r["t"], r["sep"], **kw)
    z1.set_xlim(17, 26)
    z1.set_ylim(6.195, 6.228)
    z1.set_title("first peak", fontsize=9)
    z2.set_xlim(60, 200)
    z2.set_ylim(6.055, 6.08)
    z2.set_title("steady separation", fontsize=9)
    for a in (z1, z2):
        a.set_xlabel("t (s)")
        a.set_ylabel("centre separation (m)")
        a.grid(True, alpha=0.3)
    ax.set_xlim(0, 200)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("centre separation (m)")
    title(ax, 22, "Separate baseline (k0, b0, dashpot, axial), discretisation varied")
    ax.legend(fontsize=8, loc="lower right")
    ax.grid(True, alpha=0.3)
    save(fig, "rigid_fig22.png")


def fig_damping():
    fig, ax = plt.subplots(figsize=(8, 5))
    for law in ("biot-savart", "dipole"):
        for model, b, c, lab in (("dashpot", B0, "black", "dashpot, b0"),
                                 ("seed", B0, "tab:orange", "seed formula, b0"),
                                 ("dashpot", B0 / math.sqrt(3), "tab:purple", "dashpot, b0/√3")):
            if law == "dipole" and b != B0:
                continue
            r = run("separate-baseline", [f"tethers.damping_model={model}",
                                          f"tethers.damping={float(b)!r}", f"force_law={law}"])
            ls = LAWS[law] if b == B0 else (0, (5, 4))
            ax.plot(r["t"], r["sep"], color=c, ls=ls, lw=1.0 if b == B0 else 1.8,
                    label=f"{lab}, {LAW_NAME[law]}")
            separate_row("damping", lab, law, r)
    ax.set_xlim(0, 200)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("centre separation (m)")
    ax.set_title("hoop: Separate baseline (k0, axial, 17 nodes), tether damping model\n"
                 "dashpot −b (V·P)P vs seed −b|V|[sign(V)/√3·P]P (= b/√3 for coaxial motion)",
                 fontsize=10)
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    save(fig, "rigid_damping_models.png")


def fig_tilt():
    """Separate baseline in 6 DoF: the parallel-tilt mode of the repelling pair."""
    axial = run("separate-baseline", [], stop=False)
    cases = [("6 DoF, Biot-Savart, 17 nodes", [FREE], 17, dict(color="black")),
             ("6 DoF, dipole, 17 nodes", [FREE, "force_law=dipole"], 17,
              dict(color="black", ls=":")),
             ("6 DoF, Biot-Savart, 256 nodes", [FREE, "coil.nodes=256"], 256,
              dict(color="grey", lw=0.8)),
             ("6 DoF, Biot-Savart, 17 nodes, coil 1 tilted 1 mrad at t = 0",
              [FREE, "coil[1].normal=[0.001,0.0,1.0]"], 17, dict(color="tab:red"))]
    runs = []
    for lab, sets, nodes, kw in cases:
        r = run("separate-baseline", sets, nodes=nodes, stop=False, tilt=True)
        runs.append((lab, r, kw))
        tl = r["tilt"]
        k = int(np.argmax(tl.max(axis=1) > 1.0)) if (tl.max(axis=1) > 1.0).any() else None
        neg = float(np.nanmin(r["tension"]))
        ROWS.append(("tilt", {
            "case": lab,
            "t when tilt > 1° (s)": "—" if k is None else f"{r['t'][k]:.1f}",
            "sep. at first peak (m)": f"{r['sep'][np.argmax(r['sep'][r['t'] < 40])]:.4f}",
            "max tilt after (deg)": f"{tl.max():.0f}",
            "sep. range after tilt (m)": "—" if k is None else
            f"{r['sep'][k:].min():.3f}-{r['sep'][k:].max():.3f}",
            "min tether force (N)": f"{neg:.4f}",
            "max energy err": f"{r['err_max']:.1e}",
        }))
    # growth rate of the parallel-tilt mode, two antiparallel dipoles at the steady separation:
    # I a'' = 3 K0 a, K0 = mu0 m^2 / (4 pi d^3), I = m_c R^2 / 2 (ring), m = nI x polygon area
    area17 = 0.5 * 17 * R ** 2 * math.sin(2 * math.pi / 17)
    K0 = 1e-7 * (9000 * area17) ** 2 / 6.068 ** 3
    lam = math.sqrt(3 * K0 / (10.2 * R ** 2 / 2))
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 8), sharex=True)
    for lab, r, kw in runs:
        a1.semilogy(r["t"], np.maximum(r["tilt"].max(axis=1), 1e-16), label=lab, **kw)
        a2.plot(r["t"], r["sep"], label=lab, **kw)
    a2.plot(axial["t"], axial["sep"], color="tab:blue", lw=2, alpha=0.5,
            label="axial (seed model, preset default)")
    r0 = runs[0][1]
    j = int(np.argmax(r0["tilt"].max(axis=1) > 1e-6))
    tt = np.linspace(r0["t"][j] - 40, r0["t"][j] + 60, 10)
    a1.semilogy(tt, 1e-6 * np.exp(lam * (tt - r0["t"][j])), "m--", lw=2,
                label=f"exp({lam:.3f} t/s): √(3 K0 / I), parallel-tilt mode")
    a1.set_ylim(1e-10, 3e2)
    a1.set_ylabel("largest coil tilt from the axis (deg)")
    a1.legend(fontsize=7)
    a1.grid(True, which="both", alpha=0.3)
    a1.set_title("hoop: Separate baseline (k0, b0, dashpot) with 6-DoF coils: tilt instability\n"
                 "(not in the seed, whose Separate model keeps the motion axial)", fontsize=10)
    a2.set_xlim(0, 400)
    a2.set_xlabel("t (s)")
    a2.set_ylabel("centre separation (m)")
    a2.legend(fontsize=7)
    a2.grid(True, alpha=0.3)
    save(fig, "rigid_tilt.png")
    return lam


def table(name):
    rows = [r for t, r in ROWS if t == name]
    keys = list(rows[0].keys())
    print(f"\n### {name}\n")
    print("| " + " | ".join(keys) + " |")
    print("|" + "---|" * len(keys))
    for r in rows:
        print("| " + " | ".join(r.get(k, "") for k in keys) + " |")


def main():
    if not os.path.exists(HOOP):
        sys.exit(f"no hoop binary at {HOOP} (set HOOP or cargo build --release)")
    try:
        fig17()
        separate_fig(18, "stiffness", K0, "k", "N/m")
        separate_fig(19, "damping", B0, "b", "kg/s")
        unfold_fig(20, "stiffness", KAPPA0, "κ", "N m/rad")
        unfold_fig(21, "damping", BETA0, "β", "N m s/rad")
        fig22()
        fig_damping()
        lam = fig_tilt()
        print(f"parallel-tilt growth rate sqrt(3 K0 / I) = {lam:.4f} 1/s")
        for name in ("fig17", "fig18", "fig19", "fig20", "fig21", "fig22", "damping", "tilt"):
            table(name)
    finally:
        shutil.rmtree(TMP, ignore_errors=True)


if __name__ == "__main__":
    main()
