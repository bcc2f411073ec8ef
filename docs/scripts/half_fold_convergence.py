"""The half fold's convergence sequence (docs/expand.md, Convergence): N and the tolerance
refined together, circularity at fixed times, deployment time, and the final wobble.

Usage (from the repository root, after `cargo build --release`; needs numpy):
    python3 docs/scripts/half_fold_convergence.py [MAX_N] [OUT_DIR] [--set KEY=VALUE ...]
MAX_N defaults to 1024 (2048 takes about 4 min, 4096 about 11-14 min on 2 cores); extra
`--set` pairs go to every run, e.g. `--set coil.damping=2e-3` for the former default.
"""
import csv, json, os, subprocess, sys
import numpy as np

args = sys.argv[1:]
sets = []
while "--set" in args:
    k = args.index("--set")
    sets += ["--set", args[k + 1]]
    del args[k : k + 2]
max_n = int(args[0]) if args else 1024
out = args[1] if len(args) > 1 else "/tmp/conv"
hoop = os.path.join("target", "release", "hoop")
n, tol = 128, 2e-5
print("| N | tolerance | steps | circ 0.1 s | 0.25 s | 0.5 s | 1.0 s | 2.0 s | deployment (s) | "
      "last exceedance (s) | energy balance | wobble rate (1/s) | wobble at 2 s (m/s) | wall (s) |")
while n <= max_n:
    d = os.path.join(out, f"N{n}")
    subprocess.run([hoop, "run", "--out", d, "--set", f"coil.nodes={n}",
                    "--set", f"solver.tolerance={tol}", "--set", "solver.t_end=10",
                    "--set", "solver.output_every=0.05", *sets],
                   check=False, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    s = json.load(open(os.path.join(d, "summary.json")))
    rows = list(csv.DictReader(open(os.path.join(d, "timeseries.csv"))))
    t = np.array([float(r["t"]) for r in rows])
    c = np.array([float(r["circularity"]) for r in rows])
    v = np.array([float(r["max_speed_m_s"]) for r in rows])
    at = lambda tq: c[np.argmin(abs(t - tq))]
    # the final wobble: an exponential through the peaks of the largest node speed, 1.5-4 s
    m = (t >= 1.5) & (t <= 4.0)
    tt, vv = t[m], v[m]
    pk = [i for i in range(1, len(tt) - 1) if vv[i] >= vv[i - 1] and vv[i] >= vv[i + 1]]
    a, b = np.polyfit(tt[pk], np.log(vv[pk]), 1) if len(pk) > 2 else (np.nan, np.nan)
    dep = s["deployment_time_s"]
    lit = s.get("deployment_time_last_exceedance_s")
    print(f"| {n} | {tol:g} | {s['steps']} | {at(0.1):.6f} | {at(0.25):.6f} | {at(0.5):.6f} | "
          f"{at(1.0):.6f} | {at(2.0):.6f} | {'not steady' if dep is None else f'{dep:.3f}'} | "
          f"{'-' if lit is None else f'{lit:.3f}'} | "
          f"{s['energy_balance_error_rel']:.1e} | {-a:.2f} | {np.exp(2 * a + b):.4f} | "
          f"{s['wall_s']:.1f} |", flush=True)
    n, tol = 2 * n, tol / 2
