//! The tree code against direct summation: accuracy at the tolerances, error falling as the
//! tolerance tightens, identical results on 1 and 2 threads, and the sums it replaces.
//!
//! The timing study (`cargo test --release --test tree -- --ignored --nocapture tune`) prints
//! error and wall time of tree and direct; it asserts nothing about time.

use hoop::geometry::Polyline;
use hoop::magnetics::consistent::{inductance_gradient, inductance_gradient_with};
use hoop::magnetics::fmm::TreeParams;
use hoop::magnetics::mutual::{
    field_at_points, mutual_force, mutual_force_with, mutual_inductance, mutual_inductance_with,
};
use hoop::magnetics::self_force::{self_force, self_force_with, Exclusion, SelfForceParams};
use hoop::magnetics::summation::Summation;
use hoop::Vec3;
use std::time::Instant;

/// A non-planar, non-circular closed curve: radius 0.5 m modulated, out of plane by ±0.12 m.
fn wavy(n: usize) -> Vec<Vec3> {
    (0..n)
        .map(|i| {
            let t = std::f64::consts::TAU * i as f64 / n as f64;
            let r = 0.5 * (1.0 + 0.2 * (5.0 * t).cos());
            Vec3::new(r * t.cos(), r * t.sin(), 0.12 * (3.0 * t).sin())
        })
        .collect()
}

fn rms_rel(a: &[Vec3], b: &[Vec3]) -> f64 {
    let e: f64 = a.iter().zip(b).map(|(x, y)| (x - y).norm_squared()).sum();
    let s: f64 = b.iter().map(|y| y.norm_squared()).sum();
    (e / s).sqrt()
}

#[test]
fn consistent_gradient_tree_matches_direct_and_tightens() {
    let x = wavy(6000);
    let a = 2e-3;
    let (l0, g0) = inductance_gradient(&x, a);
    let mut last = f64::INFINITY;
    for tol in [1e-4, 1e-6, 1e-8] {
        let (l, g) = inductance_gradient_with(&x, a, &Summation::tree(tol));
        let e = rms_rel(&g, &g0);
        eprintln!(
            "consistent N 6000 tol {tol:.0e}: grad rms rel {e:.2e}, L rel {:.2e}",
            (l / l0 - 1.0).abs()
        );
        assert!(e < tol, "tol {tol}: {e}");
        assert!((l / l0 - 1.0).abs() < tol);
        assert!(e < last);
        last = e;
    }
}

#[test]
fn self_force_tree_matches_direct_and_tightens() {
    let c = Polyline::new(wavy(6000)).unwrap();
    let p = SelfForceParams::new(9000.0, 2e-3);
    let f0 = self_force(&c, &p);
    let mut last = f64::INFINITY;
    for tol in [1e-4, 1e-6, 1e-8] {
        let f = self_force_with(&c, &p, &Summation::tree(tol));
        let e = rms_rel(&f, &f0);
        eprintln!("cutoff N 6000 tol {tol:.0e}: rms rel {e:.2e}");
        assert!(e < tol, "tol {tol}: {e}");
        assert!(e < last);
        last = e;
    }
    let mut p = p;
    p.exclusion = Exclusion::Neighbours(1);
    let f0 = self_force(&c, &p);
    let f = self_force_with(&c, &p, &Summation::tree(1e-6));
    let e = rms_rel(&f, &f0);
    eprintln!("neighbours(1) N 6000: rms rel {e:.2e}");
    assert!(e < 1e-6);
}

#[test]
fn mutual_sums_tree_match_direct() {
    let a = Polyline::new(wavy(3000)).unwrap();
    let b = Polyline::new(
        wavy(2500)
            .iter()
            .map(|p| p * 0.8 + Vec3::new(0.1, 0.0, 0.3))
            .collect(),
    )
    .unwrap();
    let s = Summation::tree(1e-6);
    let m0 = mutual_force(&b, 9000.0, &a, -9000.0, 2, Vec3::zeros());
    let m = mutual_force_with(&b, 9000.0, &a, -9000.0, 2, Vec3::zeros(), &s);
    let e = rms_rel(&m.node_force, &m0.node_force);
    eprintln!("mutual force: rms rel {e:.2e}");
    assert!(e < 1e-6);
    assert!((m.force - m0.force).norm() < 1e-6 * m0.force.norm());
    let l0 = mutual_inductance(&b, &a, 2);
    let l = mutual_inductance_with(&b, &a, 2, &s);
    eprintln!("mutual inductance: rel {:.2e}", (l / l0 - 1.0).abs());
    assert!((l / l0 - 1.0).abs() < 1e-6);
    let pts: Vec<Vec3> = (0..4000)
        .map(|i| {
            let t = i as f64 * 0.618;
            Vec3::new(0.7 * t.sin(), 0.6 * (1.3 * t).cos(), 0.4 * (0.7 * t).sin())
        })
        .collect();
    let b0 = field_at_points(&a, 9000.0, &pts, &Summation::Direct);
    let b1 = field_at_points(&a, 9000.0, &pts, &s);
    let e = rms_rel(&b1, &b0);
    eprintln!("field at points: rms rel {e:.2e}");
    assert!(e < 1e-6);
}

#[test]
fn tree_is_identical_on_one_and_two_threads() {
    let x = wavy(5000);
    let c = Polyline::new(x.clone()).unwrap();
    let p = SelfForceParams::new(9000.0, 2e-3);
    let s = Summation::tree(1e-6);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            (
                inductance_gradient_with(&x, 2e-3, &s),
                self_force_with(&c, &p, &s),
            )
        })
    };
    let (a1, f1) = run(1);
    let (a2, f2) = run(2);
    assert_eq!(a1.0.to_bits(), a2.0.to_bits());
    assert!(a1.1.iter().zip(&a2.1).all(|(u, v)| u == v));
    assert!(f1.iter().zip(&f2).all(|(u, v)| u == v));
}

/// The timing and accuracy study behind the tree report: N from `HOOP_TUNE_N` (65536).
#[test]
#[ignore]
fn tune() {
    let n: usize = std::env::var("HOOP_TUNE_N")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(65536);
    let which = std::env::var("HOOP_TUNE_WHAT").unwrap_or("both".into());
    let x = wavy(n);
    let a = 2e-3;
    let params: Vec<(usize, f64, usize)> = std::env::var("HOOP_TUNE_PARAMS")
        .ok()
        .map(|s| {
            s.split(';')
                .map(|t| {
                    let v: Vec<&str> = t.split(',').collect();
                    (
                        v[0].parse().unwrap(),
                        v[1].parse().unwrap(),
                        v[2].parse().unwrap(),
                    )
                })
                .collect()
        })
        .unwrap_or_default();
    let sums: Vec<(String, Summation)> = if params.is_empty() {
        [1e-4, 1e-6, 1e-8]
            .iter()
            .map(|&t| (format!("tol {t:.0e}"), Summation::tree(t)))
            .collect()
    } else {
        params
            .iter()
            .map(|&(order, theta, leaf)| {
                (
                    format!("p {order} θ {theta} leaf {leaf}"),
                    Summation::Explicit(TreeParams { order, theta, leaf }),
                )
            })
            .collect()
    };
    if which != "self" {
        let t = Instant::now();
        let (_, g0) = inductance_gradient(&x, a);
        let td = t.elapsed().as_secs_f64();
        eprintln!("consistent N {n}: direct {td:.3} s");
        for (name, s) in &sums {
            let t = Instant::now();
            let (_, g) = inductance_gradient_with(&x, a, s);
            let tt = t.elapsed().as_secs_f64();
            eprintln!(
                "consistent N {n} {name}: {tt:.3} s ({:.1}x), rms rel {:.2e}",
                td / tt,
                rms_rel(&g, &g0)
            );
        }
    }
    if which != "consistent" {
        let c = Polyline::new(x).unwrap();
        let p = SelfForceParams::new(9000.0, a);
        let t = Instant::now();
        let f0 = self_force(&c, &p);
        let td = t.elapsed().as_secs_f64();
        eprintln!("cutoff N {n}: direct {td:.3} s");
        for (name, s) in &sums {
            let t = Instant::now();
            let f = self_force_with(&c, &p, s);
            let tt = t.elapsed().as_secs_f64();
            eprintln!(
                "cutoff N {n} {name}: {tt:.3} s ({:.1}x), rms rel {:.2e}",
                td / tt,
                rms_rel(&f, &f0)
            );
        }
    }
}
