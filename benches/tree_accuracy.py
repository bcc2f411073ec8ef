#!/usr/bin/env python3
"""Tree against direct on a non-planar 3-D curve (issue 15, docs/performance.md).

The "wavy" coil of tests/tree.rs and benches/tree.rs (radius 0.5 m modulated by 20 %, +-0.12 m
out of plane), N = 65536 nodes, wire radius 2 mm, the default current: `hoop force FILE --json`
direct, then with the tree at tolerances 1e-4, 1e-6 (the default) and 1e-8. For each: the
whole process's wall time (/usr/bin/time) and the RMS relative error of the node forces
against direct, sqrt(sum |f - f_d|^2 / sum |f_d|^2).

Usage: python3 benches/tree_accuracy.py [--hoop PATH] [N]
"""
import json
import math
import os
import re
import subprocess
import sys
import tempfile


def run(hoop, mesh, summation):
    p = subprocess.run(
        ["/usr/bin/time", "-f", "TIME %e %M", hoop, "force", mesh, "--json", "--summation", summation],
        capture_output=True,
        text=True,
        check=True,
    )
    t = re.search(r"TIME ([0-9.]+) ([0-9]+)", p.stderr)
    coil = json.loads(p.stdout)["coils"][0]
    return float(t.group(1)), int(t.group(2)) / 1024.0, coil


def main():
    args = sys.argv[1:]
    hoop = "target/release/hoop"
    if "--hoop" in args:
        k = args.index("--hoop")
        hoop = args[k + 1]
        del args[k : k + 2]
    n = int(float(args[0])) if args else 65536
    with tempfile.TemporaryDirectory() as tmp:
        mesh = os.path.join(tmp, f"wavy_{n}.txt")
        with open(mesh, "w") as f:
            f.write("# name: wavy\n# wire_radius_m: 0.002\n")
            for i in range(n):
                t = 2.0 * math.pi * i / n
                r = 0.5 * (1.0 + 0.2 * math.cos(5.0 * t))
                f.write(f"{r * math.cos(t):.17e} {r * math.sin(t):.17e} {0.12 * math.sin(3.0 * t):.17e}\n")
        wall_d, rss_d, ref = run(hoop, mesh, "direct")
        fd = ref["node_force"]
        den = sum(c * c for v in fd for c in v)
        print(json.dumps({"n": n, "summation": "direct", "wall_s": wall_d, "peak_rss_mb": round(rss_d, 1)}), flush=True)
        for tol in ["1e-4", "1e-6", "1e-8"]:
            wall, rss, coil = run(hoop, mesh, f"tree:{tol}")
            num = sum((a - b) ** 2 for u, v in zip(coil["node_force"], fd) for a, b in zip(u, v))
            print(
                json.dumps(
                    {
                        "n": n,
                        "summation": coil["summation"],
                        "wall_s": wall,
                        "peak_rss_mb": round(rss, 1),
                        "rms_rel_vs_direct": math.sqrt(num / den),
                        "direct_over_tree": round(wall_d / wall, 2),
                    }
                ),
                flush=True,
            )


if __name__ == "__main__":
    main()
