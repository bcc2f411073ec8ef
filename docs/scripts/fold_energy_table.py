#!/usr/bin/env python3
"""Energy books of every fold of the library at 1 m and 10 m (issue 21): runs `hoop run` on each
shape at radius 0.5 m and 5 m (the 10 m coil is the 1 m fold scaled, its layer gap too: 25.4 mm
on a 10 m coil needs thousands of nodes to resolve; every other key at its default) and prints a
markdown table of
the status, steps, deployment time, the largest energy balance error and when, whether the
dissipation and the impulse loss are non-decreasing, and the wall time. With `--opening`, also
the final circularity, the radius error `radius_m/radius_expected_m - 1`, `opening_time_90_s`,
`opening_time_99_s` and the largest drift of the momentum and angular momentum over the frames
(timeseries.csv).

    python3 docs/scripts/fold_energy_table.py [--hoop target/release/hoop] [--out DIR]
        [--shapes half_fold,peanut] [--radii 0.5,5] [--set KEY=VALUE ...] [--opening]
"""
import argparse
import csv
import json
import math
import os
import subprocess
import time

SHAPES = ["half_fold", "accordion3", "accordion5", "peanut", "asymmetric", "pop_up_tent"]


def monotone(rows, key):
    vals = [float(r[key]) for r in rows]
    return all(b >= a for a, b in zip(vals, vals[1:]))


def drift(rows, prefix, unit):
    """The largest |q(t) - q(0)| of the vector columns prefix_{x,y,z}_unit."""
    keys = [f"{prefix}_{c}_{unit}" for c in "xyz"]
    q0 = [float(rows[0][k]) for k in keys]
    return max(math.dist([float(r[k]) for k in keys], q0) for r in rows)


def opening(summ, rows):
    fin = summ["final"]
    fmt = lambda v: f"{v:.4f}" if isinstance(v, (int, float)) else "-"
    return (f" {fin['circularity']:.6f} | {fin['radius_m'] / fin['radius_expected_m'] - 1:+.1e} "
            f"| {fmt(summ.get('opening_time_90_s'))} | {fmt(summ.get('opening_time_99_s'))} "
            f"| {drift(rows, 'momentum', 'kg_m_s'):.1e} "
            f"| {drift(rows, 'angular_momentum', 'kg_m2_s'):.1e} |")


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--hoop", default="target/release/hoop")
    p.add_argument("--out", default="/tmp/fold_energy")
    p.add_argument("--shapes", default=",".join(SHAPES))
    p.add_argument("--radii", default="0.5,5")
    p.add_argument("--set", action="append", default=[], help="extra KEY=VALUE overrides")
    p.add_argument("--opening", action="store_true",
                   help="add the circularity, radius error, opening times and momentum drifts")
    a = p.parse_args()
    more = (" circularity | radius error | t90 (s) | t99 (s) | momentum drift (kg m/s) "
            "| angular momentum drift (kg m^2/s) |") if a.opening else ""
    print("| shape | diameter (m) | status | steps (rejected) | deployment (s) | balance (at t s) "
          "| dissipated (J) | impulse loss (J) | losses monotone | wall (s) |" + more)
    print("|---" * (10 + 6 * a.opening) + "|")
    for shape in a.shapes.split(","):
        for radius in a.radii.split(","):
            out = os.path.join(a.out, f"{shape}_{radius}")
            gap = 0.0254 * float(radius) / 0.5
            cmd = [a.hoop, "run", "--out", out, "--set", f"coil.shape={shape}",
                   "--set", f"coil.radius={radius}", "--set", f"coil.fold_gap={gap}"]
            for s in a.set:
                cmd += ["--set", s]
            t0 = time.time()
            proc = subprocess.run(cmd, capture_output=True, text=True)
            wall = time.time() - t0
            try:
                summ = json.load(open(os.path.join(out, "summary.json")))
                rows = list(csv.DictReader(open(os.path.join(out, "timeseries.csv"))))
            except (OSError, ValueError):
                print(f"| {shape} | {2 * float(radius):g} | failed (exit {proc.returncode}) "
                      f"| | | | | | | {wall:.0f} |")
                continue
            status = summ.get("status", "?")
            if summ.get("steady"):
                status += ", steady"
            if summ.get("warnings"):
                status += ", warnings"
            dep = summ.get("deployment_time_s")
            dep = f"{dep:.4f}" if isinstance(dep, (int, float)) else "-"
            mono = monotone(rows, "dissipated_j") and monotone(rows, "impulse_loss_j")
            last = rows[-1]
            print(f"| {shape} | {2 * float(radius):g} | {status} | {summ['steps']} ({summ['rejected_steps']}) "
                  f"| {dep} | {summ['energy_balance_error_rel']:.2e} "
                  f"({summ.get('energy_balance_error_t_s', float('nan')):.3f}) "
                  f"| {float(last['dissipated_j']):.4g} | {float(last['impulse_loss_j']):.3g} "
                  f"| {'yes' if mono else 'NO'} | {wall:.0f} |"
                  + (opening(summ, rows) if a.opening else ""), flush=True)


if __name__ == "__main__":
    main()
