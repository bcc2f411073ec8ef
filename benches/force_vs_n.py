#!/usr/bin/env python3
"""`hoop force` cost against N, tree and direct (issue 15, docs/performance.md).

A circle of N nodes, R = 50 m * N / 1e6 (segment length 0.314 mm at every N, the issue's
1,000,000-node case at the top), wire radius a = 2 mm, the default current (100 A x 90
turns). For each N and summation, one whole process `hoop force FILE --summation S` (the
default table output) under /usr/bin/time: wall time, peak RSS, and the mean hoop tension
against the ring formula mu0 I^2/4pi (ln(8R/a) - 3/4).

Usage: python3 benches/force_vs_n.py [--hoop PATH] [--direct-max N] [N ...]
(default N = 1000 10000 65536 100000 1000000, direct up to 100000; hoop from
target/release/hoop). The meshes go to a temporary folder. One JSON line per run.
"""
import json
import math
import os
import re
import subprocess
import sys
import tempfile

MU0_4PI = 1e-7
I = 9000.0
A = 2e-3


def write_circle(path, n):
    r = 50.0 * n / 1e6
    with open(path, "w") as f:
        f.write(f"# name: circle_{n}\n# wire_radius_m: {A}\n")
        for i in range(n):
            t = 2.0 * math.pi * i / n
            f.write(f"{r * math.cos(t):.17e} {r * math.sin(t):.17e} 0\n")
    return r


def main():
    args = sys.argv[1:]
    hoop = "target/release/hoop"
    direct_max = 100000
    if "--hoop" in args:
        k = args.index("--hoop")
        hoop = args[k + 1]
        del args[k : k + 2]
    if "--direct-max" in args:
        k = args.index("--direct-max")
        direct_max = int(float(args[k + 1]))
        del args[k : k + 2]
    ns = [int(float(a)) for a in args] or [1000, 10000, 65536, 100000, 1000000]
    with tempfile.TemporaryDirectory() as tmp:
        for n in ns:
            mesh = os.path.join(tmp, f"circle_{n}.txt")
            r = write_circle(mesh, n)
            exact = MU0_4PI * I * I * (math.log(8.0 * r / A) - 0.75)
            for s in ["auto", "tree", "direct"]:
                if s == "direct" and n > direct_max:
                    continue
                p = subprocess.run(
                    ["/usr/bin/time", "-f", "TIME %e %M", hoop, "force", mesh, "--summation", s],
                    capture_output=True,
                    text=True,
                )
                row = {"n": n, "summation": s}
                t = re.search(r"TIME ([0-9.]+) ([0-9]+)", p.stderr)
                if p.returncode != 0 or t is None:
                    row["error"] = p.stderr.strip()[-400:]
                    print(json.dumps(row), flush=True)
                    continue
                row["wall_s"] = float(t.group(1))
                row["peak_rss_mb"] = round(int(t.group(2)) / 1024.0, 1)
                m = re.search(r"mean hoop tension\s+([0-9.eE+-]+) N", p.stdout)
                used = re.search(r"summation\s+(.+)", p.stdout)
                row["used"] = used.group(1).strip() if used else None
                if m:
                    tension = float(m.group(1))
                    row["tension_n"] = tension
                    row["tension_rel_err"] = (tension - exact) / exact
                print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
