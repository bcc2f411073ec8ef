//! Standalone (std-only) experiment behind docs/performance.md: the `SegmentSoA::sum_impl` loop
//! of src/magnetics/kernel.rs (copied as of this note, including the cancellation-safe
//! "beside" form) against the same arithmetic with L independent accumulators per component
//! (chunks of L segments), which lets LLVM vectorise the loop across segments without
//! reassociating the reduction. Not part of the cargo build (benches/peers/ has no main.rs).
//!
//!   rustc -C opt-level=3 -o /tmp/kernel_lanes benches/peers/kernel_lanes.rs && /tmp/kernel_lanes
//!   rustc -C opt-level=3 -C target-cpu=native -o /tmp/kernel_lanes_native \
//!       benches/peers/kernel_lanes.rs && /tmp/kernel_lanes_native
//!
//! One thread, one target just inside a ring of N = 16384 segments, best of 5 × 2e8 pairs.
//! All variants print the same Bz (summation order differs only in the last bits).
use std::hint::black_box;
use std::time::Instant;

struct Soa {
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    w: Vec<f64>,
}

fn soa(n: usize, a: f64) -> Soa {
    let (mut x, mut y, mut z) = (vec![], vec![], vec![]);
    for k in 0..=n {
        let t = 2.0 * std::f64::consts::PI * (k % n) as f64 / n as f64;
        x.push(0.5 * t.cos());
        y.push(0.5 * t.sin());
        z.push(0.0);
    }
    let w = (0..n)
        .map(|k| {
            let h2 = (x[k + 1] - x[k]).powi(2) + (y[k + 1] - y[k]).powi(2);
            1.0 / (h2 * a * a)
        })
        .collect();
    Soa { x, y, z, w }
}

/// Use the cancellation-safe form for r1·r2 < 0, as hoop's kernel does.
const BESIDE: bool = true;
#[inline(always)]
fn pair<const THICK: bool>(
    x1: f64,
    y1: f64,
    z1: f64,
    x2: f64,
    y2: f64,
    z2: f64,
    h2a2: f64,
) -> (f64, f64, f64) {
    let n1 = (x1 * x1 + y1 * y1 + z1 * z1).sqrt();
    let n2 = (x2 * x2 + y2 * y2 + z2 * z2).sqrt();
    let cx = y1 * z2 - z1 * y2;
    let cy = z1 * x2 - x1 * z2;
    let cz = x1 * y2 - y1 * x2;
    let n12 = n1 * n2;
    let dot = x1 * x2 + y1 * y2 + z1 * z2;
    let c2 = cx * cx + cy * cy + cz * cz;
    let (num, den) = if BESIDE && dot < 0.0 {
        ((n1 + n2) * (n12 - dot), n12 * c2)
    } else {
        (n1 + n2, n12 * (n12 + dot))
    };
    let mut f = num / den.max(1e-300);
    if THICK {
        let lam_h2 = n1 * n1 - dot;
        let inside = c2 * h2a2;
        let r1sq = n1 * n1;
        let r2sq = n2 * n2;
        let h2 = r1sq + r2sq - 2.0 * dot;
        let ia2 = h2a2 * h2;
        let d2a2 = if lam_h2 < 0.0 {
            r1sq * ia2
        } else if lam_h2 > h2 {
            r2sq * ia2
        } else {
            inside
        };
        f *= d2a2.min(1.0);
    }
    (cx * f, cy * f, cz * f)
}

// as in hoop: one scalar accumulator per component (strict FP order -> no loop vectorisation)
#[inline(never)]
fn orig<const THICK: bool>(s: &Soa, n: usize, p: [f64; 3]) -> [f64; 3] {
    let (xa, ya, za) = (&s.x[..n], &s.y[..n], &s.z[..n]);
    let (xb, yb, zb) = (&s.x[1..n + 1], &s.y[1..n + 1], &s.z[1..n + 1]);
    let w = &s.w[..n];
    let (mut bx, mut by, mut bz) = (0.0, 0.0, 0.0);
    for k in 0..n {
        let (a, b, c) = pair::<THICK>(
            xa[k] - p[0],
            ya[k] - p[1],
            za[k] - p[2],
            xb[k] - p[0],
            yb[k] - p[1],
            zb[k] - p[2],
            w[k],
        );
        bx += a;
        by += b;
        bz += c;
    }
    [bx, by, bz]
}

// L independent accumulators per component over chunks of L, scalar tail
#[inline(never)]
fn lanes<const THICK: bool, const L: usize>(s: &Soa, n: usize, p: [f64; 3]) -> [f64; 3] {
    let (xa, ya, za) = (&s.x[..n], &s.y[..n], &s.z[..n]);
    let (xb, yb, zb) = (&s.x[1..n + 1], &s.y[1..n + 1], &s.z[1..n + 1]);
    let w = &s.w[..n];
    let (mut bx, mut by, mut bz) = ([0.0; L], [0.0; L], [0.0; L]);
    let m = n / L * L;
    for c in (0..m).step_by(L) {
        let (xa, ya, za) = (&xa[c..c + L], &ya[c..c + L], &za[c..c + L]);
        let (xb, yb, zb, w) = (&xb[c..c + L], &yb[c..c + L], &zb[c..c + L], &w[c..c + L]);
        for l in 0..L {
            let (a, b, cc) = pair::<THICK>(
                xa[l] - p[0],
                ya[l] - p[1],
                za[l] - p[2],
                xb[l] - p[0],
                yb[l] - p[1],
                zb[l] - p[2],
                w[l],
            );
            bx[l] += a;
            by[l] += b;
            bz[l] += cc;
        }
    }
    let (mut sx, mut sy, mut sz) = (
        bx.iter().sum::<f64>(),
        by.iter().sum::<f64>(),
        bz.iter().sum::<f64>(),
    );
    for k in m..n {
        let (a, b, c) = pair::<THICK>(
            xa[k] - p[0],
            ya[k] - p[1],
            za[k] - p[2],
            xb[k] - p[0],
            yb[k] - p[1],
            zb[k] - p[2],
            w[k],
        );
        sx += a;
        sy += b;
        sz += c;
    }
    [sx, sy, sz]
}

fn bench(name: &str, n: usize, s: &Soa, f: &dyn Fn(&Soa, usize, [f64; 3]) -> [f64; 3]) -> [f64; 3] {
    let p = [
        0.5 * 0.99 * (s.x[0] + s.x[1]),
        0.5 * 0.99 * (s.y[0] + s.y[1]),
        0.0,
    ];
    let reps = 200_000_000 / n;
    let mut best = f64::INFINITY;
    let mut r = [0.0; 3];
    for _ in 0..5 {
        let t = Instant::now();
        for _ in 0..reps {
            r = f(black_box(s), n, black_box(p));
            black_box(r);
        }
        best = best.min(t.elapsed().as_secs_f64() / (reps * n) as f64);
    }
    println!(
        "{name:<16} N={n:<6} {:6.2} ns/pair {:7.1} Mpairs/s  (Bz = {:.12e})",
        best * 1e9,
        1e-6 / best,
        r[2]
    );
    r
}

fn main() {
    let n = 16384;
    let s = soa(n, 2e-3);
    bench("orig thin", n, &s, &orig::<false>);
    bench("orig thick", n, &s, &orig::<true>);
    bench("lanes4 thin", n, &s, &lanes::<false, 4>);
    bench("lanes4 thick", n, &s, &lanes::<true, 4>);
    bench("lanes8 thin", n, &s, &lanes::<false, 8>);
    bench("lanes8 thick", n, &s, &lanes::<true, 8>);
}
