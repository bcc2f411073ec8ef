#!/usr/bin/env python3
"""Planar k-lobe "flower" folds for the taut-snap study (issue 21), in hoop's mesh format.

    python3 docs/scripts/flower_mesh.py OUT.txt --lobes 8 --r0 2.5681 --amp 0.8 --nodes 2048
    python3 docs/scripts/flower_mesh.py OUT.txt --lobes 12 --r0 2.5681 --nodes 2048   # amp solved

The polar curve r(phi) = s (r0 + amp cos(k phi)) in z = 0, counter-clockwise seen from +z, first
node on the +x axis, resampled to N nodes evenly spaced in arc length of the smooth curve. The
scale s is then fitted so that the *polyline* perimeter (what hoop takes as the wire length) is
exactly `--length` (default 10 pi m, the perimeter of a 10 m diameter circle). With `--amp`
omitted the amplitude is solved so that the smooth curve's perimeter is `--length` at s = 1 (same
mean radius, same wire length: the same compaction as the 8-lobe case for another lobe count).
The scale used is printed and written in the header. Plain Python (no numpy).
"""
import argparse
import math


def arc_table(r0, amp, k, m):
    """Cumulative arc length of the smooth curve at phi_i = 2 pi i / m (Simpson per cell)."""
    def ds(phi):
        r = r0 + amp * math.cos(k * phi)
        dr = -amp * k * math.sin(k * phi)
        return math.hypot(r, dr)

    h = 2.0 * math.pi / m
    s = [0.0]
    for i in range(m):
        a = i * h
        s.append(s[-1] + h / 6.0 * (ds(a) + 4.0 * ds(a + 0.5 * h) + ds(a + h)))
    return s, ds


def smooth_perimeter(r0, amp, k, m=20000):
    return arc_table(r0, amp, k, m)[0][-1]


def solve_amp(r0, k, length):
    lo, hi = 0.0, r0 * 0.99
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if smooth_perimeter(r0, mid, k) < length:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def nodes(r0, amp, k, n, m=None):
    m = m or max(64 * n, 200000)
    s, ds = arc_table(r0, amp, k, m)
    total = s[-1]
    h = 2.0 * math.pi / m
    pts = []
    j = 0
    for i in range(n):
        target = total * i / n
        while s[j + 1] < target:
            j += 1
        # Newton on phi within the cell (arc length is smooth and monotone)
        phi = j * h + h * (target - s[j]) / (s[j + 1] - s[j])
        for _ in range(4):
            # arc length from the cell start by Simpson on [j h, phi]
            a = j * h
            sa = s[j] + (phi - a) / 6.0 * (ds(a) + 4.0 * ds(0.5 * (a + phi)) + ds(phi))
            phi -= (sa - target) / ds(phi)
        r = r0 + amp * math.cos(k * phi)
        pts.append((r * math.cos(phi), r * math.sin(phi)))
    return pts


def poly_perimeter(p):
    n = len(p)
    return sum(math.hypot(p[(i + 1) % n][0] - p[i][0], p[(i + 1) % n][1] - p[i][1]) for i in range(n))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("--lobes", type=int, default=8)
    ap.add_argument("--r0", type=float, default=2.5681)
    ap.add_argument("--amp", type=float, default=None)
    ap.add_argument("--nodes", type=int, default=2048)
    ap.add_argument("--length", type=float, default=10.0 * math.pi)
    a = ap.parse_args()
    amp = a.amp if a.amp is not None else solve_amp(a.r0, a.lobes, a.length)
    p = nodes(a.r0, amp, a.lobes, a.nodes)
    scale = a.length / poly_perimeter(p)
    p = [(scale * x, scale * y) for x, y in p]
    per = poly_perimeter(p)
    segs = [math.hypot(p[(i + 1) % len(p)][0] - p[i][0], p[(i + 1) % len(p)][1] - p[i][1])
            for i in range(len(p))]
    smooth = smooth_perimeter(a.r0, amp, a.lobes)
    kmin = (a.r0 - amp - amp * a.lobes ** 2) / (a.r0 - amp) ** 2 / scale
    name = f"flower{a.lobes}"
    with open(a.out, "w") as f:
        f.write(f"# name: {name}\n")
        f.write(f"# length_m: {per:.16e}\n")
        f.write(f"# description: planar {a.lobes}-lobe flower r = s ({a.r0} + {amp:.10g} cos "
                f"{a.lobes} phi), s = {scale:.12f}, {a.nodes} nodes evenly in arc length\n")
        for x, y in p:
            f.write(f"{x:.16e} {y:.16e} {0.0:.16e}\n")
    print(f"{a.out}: lobes {a.lobes} r0 {a.r0} amp {amp:.10g} (A/r0 {amp / a.r0:.4f}) nodes {a.nodes}")
    print(f"  smooth perimeter {smooth:.10f} m, polyline scale s = {scale:.12f}, perimeter {per:.14f}")
    print(f"  segment length min {min(segs):.6e} max {max(segs):.6e} (ratio {max(segs) / min(segs):.6f})")
    print(f"  valley curvature {kmin:.4f} 1/m (radius {abs(1 / kmin):.4f} m), r range "
          f"[{scale * (a.r0 - amp):.4f}, {scale * (a.r0 + amp):.4f}] m")


if __name__ == "__main__":
    main()
