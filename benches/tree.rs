//! Tree code against direct summation, in the same criterion groups (same run, same load).
//!
//! `cargo bench --bench tree` (about 10 min on 2 cores; the direct sums at N = 65536 take
//! 5-20 s per call). Subsets by criterion filter, e.g. `cargo bench --bench tree -- gradient`.
//!
//! Curve: the non-planar 3-D "wavy" coil of tests/tree.rs (radius 0.5 m modulated by 20 %,
//! ±0.12 m out of plane), wire radius 2 mm, I = 9000 A.
//!
//! Groups:
//! - `tree_vs_direct_65536/{consistent,cutoff}_{direct,tree}`: `inductance_gradient_with` and
//!   `self_force_with` at N = 65536, direct and tree (default tolerance 1e-6).
//! - `gradient_vs_n/{direct,tree,auto}/N`: the consistent gradient (Expand's per-step sum) from
//!   N = 1024 to 16384 (direct) and to 262144 (tree).
//! - `self_force_vs_n/{direct,tree}/N`: the cutoff self-force, N = 1024 … 16384 (… 262144).

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, SamplingMode};
use hoop::geometry::Polyline;
use hoop::magnetics::consistent::inductance_gradient_with;
use hoop::magnetics::self_force::{self_force_with, SelfForceParams};
use hoop::magnetics::summation::Summation;
use hoop::Vec3;

fn wavy(n: usize) -> Vec<Vec3> {
    (0..n)
        .map(|i| {
            let t = std::f64::consts::TAU * i as f64 / n as f64;
            let r = 0.5 * (1.0 + 0.2 * (5.0 * t).cos());
            Vec3::new(r * t.cos(), r * t.sin(), 0.12 * (3.0 * t).sin())
        })
        .collect()
}

const A: f64 = 2e-3;

fn bench_65536(c: &mut Criterion) {
    let mut g = c.benchmark_group("tree_vs_direct_65536");
    g.sample_size(10);
    g.sampling_mode(SamplingMode::Flat);
    g.warm_up_time(Duration::from_millis(100));
    g.measurement_time(Duration::from_secs(1));
    let x = wavy(65536);
    let coil = Polyline::new(x.clone()).unwrap();
    let p = SelfForceParams::new(9000.0, A);
    let tree = Summation::tree(1e-6);
    for (name, s) in [("direct", Summation::Direct), ("tree", tree)] {
        g.bench_function(format!("consistent_{name}"), |b| {
            b.iter(|| black_box(inductance_gradient_with(black_box(&x), A, &s)))
        });
        g.bench_function(format!("cutoff_{name}"), |b| {
            b.iter(|| black_box(self_force_with(black_box(&coil), &p, &s)))
        });
    }
    g.finish();
}

fn bench_vs_n(c: &mut Criterion) {
    let mut g = c.benchmark_group("gradient_vs_n");
    g.sample_size(10);
    g.sampling_mode(SamplingMode::Flat);
    g.warm_up_time(Duration::from_millis(200));
    g.measurement_time(Duration::from_secs(1));
    for n in [1024usize, 2048, 4096, 8192, 16384, 65536, 262144] {
        let x = wavy(n);
        let mut cases = vec![
            ("tree", Summation::tree(1e-6)),
            ("auto", Summation::default()),
        ];
        if n <= 16384 {
            cases.push(("direct", Summation::Direct));
        }
        for (name, s) in cases {
            g.bench_with_input(BenchmarkId::new(name, n), &x, |b, x| {
                b.iter(|| black_box(inductance_gradient_with(black_box(x), A, &s)))
            });
        }
    }
    g.finish();

    let mut g = c.benchmark_group("self_force_vs_n");
    g.sample_size(10);
    g.sampling_mode(SamplingMode::Flat);
    g.warm_up_time(Duration::from_millis(200));
    g.measurement_time(Duration::from_secs(1));
    let p = SelfForceParams::new(9000.0, A);
    for n in [1024usize, 2048, 4096, 8192, 16384, 65536, 262144] {
        let coil = Polyline::new(wavy(n)).unwrap();
        let mut cases = vec![("tree", Summation::tree(1e-6))];
        if n <= 16384 {
            cases.push(("direct", Summation::Direct));
        }
        for (name, s) in cases {
            g.bench_with_input(BenchmarkId::new(name, n), &coil, |b, coil| {
                b.iter(|| black_box(self_force_with(black_box(coil), &p, &s)))
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench_vs_n, bench_65536);
criterion_main!(benches);
