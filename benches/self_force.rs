//! Self-force benchmark: one circular coil, direct O(N²) summation.
//!
//! Run with `cargo bench --bench self_force` (whole run < 4 min on 2 cores).
//! A subset: `cargo bench --bench self_force -- kernel` (criterion filter on the bench id).
//!
//! Coil: circle R = 0.5 m, wire radius a = 2 mm, I = 9000 A, N nodes evenly spaced.
//!
//! Pair count ("pairs" in the reported throughput): the number of (target point, source segment)
//! evaluations of the exact straight-segment field in the far-field sum,
//!
//! `pairs = order · N · (N − (2W + 1))`,
//!
//! where `W` is the near window on each side used by `self_force` (for `Exclusion::Cutoff`,
//! `W = max(near_pieces, 1) + ceil(1.05 l / h_min)`, `l = (a/2) e^{3/4}`; for
//! `Exclusion::Neighbours(k)`, `W = k`). The near-field spline quadrature (a few hundred extra
//! point evaluations per target) is not counted, so pairs/s understates the far-field kernel
//! rate, by ~17 % at N = 16k and by a factor ~3 at N = 1024 (see docs/performance.md).
//!
//! Groups:
//! - `self_force_cutoff/order{1,2}/N`: the full `self_force` call (rayon, all cores).
//! - `self_force_neighbours1/order2/4096`: the legacy neighbour-exclusion path (filament kernel
//!   only, no near-field quadrature) as a same-run baseline.
//! - `far_field_par/{thin,thick}/N`: only the far-field sums (N midpoints × all N segments,
//!   rayon; `thick` = `field_thick` as in the cutoff path, `thin` = `field_sum`, N = 4096 only),
//!   to separate kernel cost from near-field/spline overhead.
//! - `kernel_single_thread/{field_sum,field_thick}/N`: one target, all N segments, one thread:
//!   the per-pair cost of `SegmentSoA` (`*_rsqrt`: the AVX-512 estimate-and-refine variant, for
//!   comparison; slower than the exact form on Zen 4).
//!
//! The build is portable (no `target-cpu`): the kernels dispatch at run time
//! (`hoop::magnetics::kernel::simd_level`, `HOOP_SIMD=avx2|baseline` caps it).

use std::hint::black_box;
use std::time::Duration;

use criterion::{
    criterion_group, criterion_main, BenchmarkId, Criterion, SamplingMode, Throughput,
};
use hoop::geometry::Polyline;
use hoop::magnetics::kernel::SegmentSoA;
use hoop::magnetics::self_force::{self_force, Exclusion, SelfForceParams};
use hoop::Vec3;
use rayon::prelude::*;

const RADIUS_M: f64 = 0.5;
const WIRE_RADIUS_M: f64 = 2e-3;
const CURRENT_A: f64 = 9000.0;

fn circle_nodes(n: usize) -> Vec<Vec3> {
    (0..n)
        .map(|i| {
            let t = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
            Vec3::new(RADIUS_M * t.cos(), RADIUS_M * t.sin(), 0.0)
        })
        .collect()
}

fn circle(n: usize) -> Polyline {
    Polyline::new(circle_nodes(n)).expect("valid circle")
}

/// Near window W on each side, as computed inside `self_force` (see module docs).
fn near_window(n: usize, p: &SelfForceParams) -> usize {
    match p.exclusion {
        Exclusion::Neighbours(k) => k.min((n - 1) / 2),
        Exclusion::Cutoff => {
            let hmin = 2.0 * RADIUS_M * (std::f64::consts::PI / n as f64).sin();
            let w = p.near_pieces.max(1) + (1.05 * p.cutoff_m() / hmin).ceil() as usize;
            if n > 2 * w + 1 {
                w
            } else {
                (n - 1) / 2
            }
        }
    }
}

/// Far-field (target, segment) pairs of one `self_force` call.
fn pair_count(n: usize, p: &SelfForceParams) -> u64 {
    let w = near_window(n, p);
    let far = n.saturating_sub(2 * w + 1);
    (p.order * n * far) as u64
}

fn bench_self_force(c: &mut Criterion) {
    let mut g = c.benchmark_group("self_force_cutoff");
    g.sample_size(10);
    g.sampling_mode(SamplingMode::Flat);
    g.warm_up_time(Duration::from_millis(500));
    // (N, order); order 2 at 32k (~2e9 pairs) is left out to keep the run short
    let cases: &[(usize, usize)] = &[
        (1024, 1),
        (1024, 2),
        (4096, 1),
        (4096, 2),
        (16384, 1),
        (16384, 2),
        (32768, 1),
    ];
    for &(n, order) in cases {
        let coil = circle(n);
        let mut p = SelfForceParams::new(CURRENT_A, WIRE_RADIUS_M);
        p.exclusion = Exclusion::Cutoff;
        p.order = order;
        let pairs = pair_count(n, &p);
        // the large cases run the minimum 10 iterations whatever the measurement time
        g.measurement_time(Duration::from_secs(if n <= 4096 { 2 } else { 1 }));
        g.throughput(Throughput::Elements(pairs));
        g.bench_with_input(
            BenchmarkId::new(format!("order{order}"), n),
            &coil,
            |b, coil| b.iter(|| black_box(self_force(black_box(coil), &p))),
        );
    }
    g.finish();

    let mut g = c.benchmark_group("self_force_neighbours1");
    g.sample_size(10);
    g.sampling_mode(SamplingMode::Flat);
    g.warm_up_time(Duration::from_millis(500));
    g.measurement_time(Duration::from_secs(2));
    let n = 4096;
    let coil = circle(n);
    let mut p = SelfForceParams::new(CURRENT_A, WIRE_RADIUS_M);
    p.exclusion = Exclusion::Neighbours(1);
    p.order = 2;
    g.throughput(Throughput::Elements(pair_count(n, &p)));
    g.bench_with_input(BenchmarkId::new("order2", n), &coil, |b, coil| {
        b.iter(|| black_box(self_force(black_box(coil), &p)))
    });
    g.finish();
}

/// Far-field sums only: every segment midpoint against all N segments (self-pair included,
/// which the kernel returns as 0), in parallel; `pairs = N²`.
fn bench_far_field(c: &mut Criterion) {
    let mut g = c.benchmark_group("far_field_par");
    g.sample_size(10);
    g.sampling_mode(SamplingMode::Flat);
    g.warm_up_time(Duration::from_millis(500));
    g.measurement_time(Duration::from_secs(1));
    for &n in &[4096usize, 16384] {
        let nodes = circle_nodes(n);
        let soa = SegmentSoA::new(&nodes, WIRE_RADIUS_M);
        let mids: Vec<Vec3> = (0..n)
            .map(|k| 0.5 * (nodes[k] + nodes[(k + 1) % n]))
            .collect();
        g.throughput(Throughput::Elements((n * n) as u64));
        if n <= 4096 {
            // thin vs thick ratio; the large-N thin case is left out to keep the run short
            g.bench_with_input(BenchmarkId::new("thin", n), &n, |b, &n| {
                b.iter(|| {
                    mids.par_iter()
                        .map(|&p| soa.field_sum(0..n, black_box(p)))
                        .reduce(Vec3::zeros, |a, b| a + b)
                })
            });
        }
        g.bench_with_input(BenchmarkId::new("thick", n), &n, |b, &n| {
            b.iter(|| {
                mids.par_iter()
                    .map(|&p| soa.field_thick(0..n, black_box(p)))
                    .reduce(Vec3::zeros, |a, b| a + b)
            })
        });
        g.bench_with_input(BenchmarkId::new("thick_rsqrt", n), &n, |b, &n| {
            b.iter(|| {
                mids.par_iter()
                    .map(|&p| soa.field_thick_rsqrt(0..n, black_box(p)))
                    .reduce(Vec3::zeros, |a, b| a + b)
            })
        });
    }
    g.finish();
}

/// Raw kernel: one target point, all N segments, single thread.
fn bench_kernel(c: &mut Criterion) {
    let mut g = c.benchmark_group("kernel_single_thread");
    g.sample_size(10);
    g.warm_up_time(Duration::from_millis(300));
    g.measurement_time(Duration::from_millis(700));
    for &n in &[1024usize, 4096, 16384, 32768] {
        let nodes = circle_nodes(n);
        let soa = SegmentSoA::new(&nodes, WIRE_RADIUS_M);
        // a point just inside the ring, off every segment line
        let p = 0.5 * (nodes[0] + nodes[1]) * 0.99;
        g.throughput(Throughput::Elements(n as u64));
        g.bench_with_input(BenchmarkId::new("field_sum", n), &n, |b, &n| {
            b.iter(|| soa.field_sum(0..n, black_box(p)))
        });
        g.bench_with_input(BenchmarkId::new("field_thick", n), &n, |b, &n| {
            b.iter(|| soa.field_thick(0..n, black_box(p)))
        });
        // the rsqrt14/rcp14 estimate-and-refine variant (AVX-512), same run
        g.bench_with_input(BenchmarkId::new("field_sum_rsqrt", n), &n, |b, &n| {
            b.iter(|| soa.field_sum_rsqrt(0..n, black_box(p)))
        });
        g.bench_with_input(BenchmarkId::new("field_thick_rsqrt", n), &n, |b, &n| {
            b.iter(|| soa.field_thick_rsqrt(0..n, black_box(p)))
        });
    }
    g.finish();
}

criterion_group!(benches, bench_kernel, bench_far_field, bench_self_force);
criterion_main!(benches);
