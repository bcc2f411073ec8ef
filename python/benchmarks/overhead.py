"""The Python module's overhead against the Rust calls it wraps, measured in one process:

1. hoop.self_force on a ring of N = 16384 nodes (NumPy in, NumPy out) against the Rust
   hoop::magnetics::self_force::self_force on the same nodes, timed inside Rust
   (hoop._bench_self_force: no conversions);
2. hoop.run of the Separate baseline (17 nodes per coil; Result with summary dict, timeseries
   arrays, frames) against the Rust hoop::run::simulate of the same scenario timed inside Rust
   (_bench_simulate), and against the Rust run hoop.run makes (_bench_run_memory: the CLI's
   steps, landing on every output time as `hoop run` does, where the library's rigid
   `simulate` lands on t_end only), which leaves the boundary's own cost.

The two are interleaved (Rust, Python, Rust, Python, ...) and each side's fastest time is
kept, so a busy moment on a shared machine hits both. Prints a table and the ratios.

    python python/benchmarks/overhead.py [--nodes 16384] [--repeats 5] [--runs 30]
"""

import argparse
import platform
import time

import numpy as np

import hoop
from hoop import hoop as native  # the extension module: its _bench_* helpers are not in __all__

ap = argparse.ArgumentParser()
ap.add_argument("--nodes", type=int, default=16384)
ap.add_argument("--repeats", type=int, default=5)
ap.add_argument("--runs", type=int, default=30)
args = ap.parse_args()

n, r, a, i = args.nodes, 0.5, 2e-3, 9000.0
th = 2 * np.pi * np.arange(n) / n
x = np.stack([r * np.cos(th), r * np.sin(th), np.zeros(n)], axis=1)

rust_sf, py_sf = [], []
hoop.self_force(x, i, a)  # warm up (threads, caches)
for _ in range(args.repeats):
    rust_sf.append(native._bench_self_force(x, i, a, 1))
    t = time.perf_counter()
    hoop.self_force(x, i, a)
    py_sf.append(time.perf_counter() - t)

scen = hoop.preset("separate-baseline")
rust_run, py_run, rust_mem = [], [], []
hoop.run(scen)
for _ in range(args.runs):
    rust_run.append(native._bench_simulate(scen, 1))
    rust_mem.append(native._bench_run_memory(scen, 1))
    t = time.perf_counter()
    res = hoop.run(scen)
    py_run.append(time.perf_counter() - t)

cpu = "?"
try:
    with open("/proc/cpuinfo") as f:
        cpu = next(l.split(":", 1)[1].strip() for l in f if l.startswith("model name"))
except (OSError, StopIteration):
    pass
print(f"machine: {cpu}, {platform.machine()}, Python {platform.python_version()}, NumPy {np.__version__}")
print(f"date: {time.strftime('%Y-%m-%d %H:%M:%S %Z')}")
print(f"{'case':<44} {'Rust (s)':>12} {'Python (s)':>12} {'ratio':>8}")
for name, ru, py in (
    (f"self_force, ring of {n} nodes (min of {args.repeats})", rust_sf, py_sf),
    (f"Separate run, 17 nodes, vs simulate (min of {args.runs})", rust_run, py_run),
    (f"Separate run, 17 nodes, vs same steps (min of {args.runs})", rust_mem, py_run),
):
    print(f"{name:<44} {min(ru):12.6f} {min(py):12.6f} {min(py) / min(ru):8.3f}")
print(f"(the Python run keeps {res.positions.shape[0]} frames and {len(res.timeseries)} timeseries columns)")
