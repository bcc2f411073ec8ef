//! `hoop force` on a circle of 1,000,000 nodes (R = 50 m, a = 2 mm), through the library: the
//! self-force with the default summation (Auto, tree at this size), and the rest of what
//! `src/report.rs` computes per coil (curvature, normal force density and its zeros,
//! inflections, mean tension, clearance). Ignored by default (about 30-60 s, ~1 GB):
//!
//! `cargo test --release --test million -- --ignored --nocapture --test-threads=1`
//! (one test at a time: the peak RSS printed is the process's, and the timings are shared
//! otherwise)

use hoop::geometry::{min_clearance, sign_changes, Polyline};
use hoop::magnetics::consistent::inductance_gradient_with;
use hoop::magnetics::exact::ring_hoop_tension;
use hoop::magnetics::self_force::SelfForceParams;
use hoop::magnetics::self_force::{mean_tension, normal_force_density, self_force_with};
use hoop::magnetics::summation::Summation;
use std::time::Instant;

fn peak_rss_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse::<f64>().ok())
        })
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

#[test]
#[ignore]
fn force_report_on_a_million_node_circle() {
    let t0 = Instant::now();
    let (n, r, a, i) = (1_000_000usize, 50.0, 2e-3, 9000.0);
    let coil = Polyline::new(hoop::studies::validate::circle_nodes(r, n, 0.0)).unwrap();
    let p = SelfForceParams::new(i, a);
    let t = Instant::now();
    let f = self_force_with(&coil, &p, &Summation::default());
    let t_force = t.elapsed().as_secs_f64();
    let rss_force = peak_rss_mb();
    let t = Instant::now();
    let tension = mean_tension(&coil, &f);
    let exact = ring_hoop_tension(r, a, i);
    let fn_ = normal_force_density(&coil, &f);
    let s = coil.arc_length();
    let zeros = sign_changes(&fn_, &s);
    let curv = coil.curvature();
    let infl = coil.inflections();
    let t_rest = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let clear = min_clearance(&coil, std::f64::consts::PI * a, 10.0 * a);
    let t_clear = t.elapsed().as_secs_f64();
    let total = t0.elapsed().as_secs_f64();
    eprintln!(
        "N {n}: self-force {t_force:.2} s (peak RSS {rss_force:.0} MB), tension/curvature/zeros \
         {t_rest:.2} s, clearance {t_clear:.2} s (peak RSS {:.0} MB), whole {total:.2} s",
        peak_rss_mb()
    );
    eprintln!(
        "mean tension {tension:.6} N vs {exact:.6} N: rel {:.2e}; {} zeros, {} inflections, \
         kappa[0] {:.6}, clearance {:?}",
        (tension / exact - 1.0).abs(),
        zeros.len(),
        infl.len(),
        curv.kappa[0],
        clear.map(|c| c.distance_m)
    );
    assert!((tension / exact - 1.0).abs() < 1e-3);
    assert!(
        total < 60.0 * 3.0,
        "far beyond the 60 s target even on a loaded machine"
    );
}

/// The consistent model's inductance gradient (Expand's force) at N = 1e6 on a non-planar
/// curve, by the tree at the default tolerance against the tree at 1e-10 (the direct sum would
/// take hours): time, memory and error.
#[test]
#[ignore]
fn consistent_gradient_on_a_million_nodes() {
    let n = 1_000_000usize;
    let x: Vec<hoop::Vec3> = (0..n)
        .map(|i| {
            let t = std::f64::consts::TAU * i as f64 / n as f64;
            let r = 50.0 * (1.0 + 0.2 * (5.0 * t).cos());
            hoop::Vec3::new(r * t.cos(), r * t.sin(), 12.0 * (3.0 * t).sin())
        })
        .collect();
    let t = Instant::now();
    let (l, g) = inductance_gradient_with(&x, 2e-3, &Summation::default());
    let t_def = t.elapsed().as_secs_f64();
    let rss = peak_rss_mb();
    let t = Instant::now();
    let (l_ref, g_ref) = inductance_gradient_with(&x, 2e-3, &Summation::tree(1e-10));
    let t_ref = t.elapsed().as_secs_f64();
    let e: f64 = g
        .iter()
        .zip(&g_ref)
        .map(|(a, b)| (a - b).norm_squared())
        .sum();
    let s: f64 = g_ref.iter().map(|b| b.norm_squared()).sum();
    let rel = (e / s).sqrt();
    eprintln!(
        "consistent N {n}: default {t_def:.2} s (peak RSS {rss:.0} MB), tol 1e-10 {t_ref:.2} s; \
         gradient rms rel {rel:.2e}, L rel {:.2e}",
        (l / l_ref - 1.0).abs()
    );
    assert!(rel < 1e-6);
}
