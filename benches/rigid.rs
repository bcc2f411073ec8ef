//! Rigid-mode benchmark: the seed's baselines integrated with no output (`run::rigid::simulate`).
//!
//! Run with `cargo bench --bench rigid` (< 1 min). Targets (issue 4): Separate baseline, 17
//! nodes, 400 s simulated, under 0.2 s; Unfold baseline, 600 s, under 0.2 s. The early stop at
//! steady state is disabled so the whole span is integrated. The peer is
//! `benches/peers/rigid_scipy.py` (scipy solve_ivp RK45 on the same Biot-Savart force).
//!
//! Groups: `separate_baseline_400s`, `unfold_baseline_600s`, `separate_stiff_1e4k0_400s` (taut
//! start, k = 1e4 k0), and `force_eval/17x17`: one coil-on-coil Biot-Savart evaluation, the unit
//! of cost.

use criterion::{criterion_group, criterion_main, Criterion};
use hoop::geometry::{folds, Polyline};
use hoop::magnetics::mutual::mutual_force;
use hoop::run::rigid::simulate;
use hoop::scenario::build::{build_rigid as build, RigidProblem};
use hoop::scenario::presets::preset;
use hoop::scenario::Scenario;
use hoop::Vec3;
use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

fn problem(name: &str, sets: &[&str]) -> RigidProblem {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let p = Path::new("<bench>");
    let scen = Scenario::from_toml_with(preset(name).expect("preset"), p, &sets).expect("scenario");
    build(&scen, p).expect("build")
}

fn rigid(c: &mut Criterion) {
    let mut g = c.benchmark_group("rigid");
    g.sample_size(20).measurement_time(Duration::from_secs(8));
    let sep = problem("separate-baseline", &["solver.steady_hold=1e9"]);
    let m = simulate(&sep).expect("run");
    eprintln!(
        "separate_baseline_400s: {} steps, final separation {:.10} m",
        m.steps, m.final_state.separation_m
    );
    g.bench_function("separate_baseline_400s", |b| {
        b.iter(|| black_box(simulate(&sep)))
    });
    let unf = problem("unfold-baseline", &["solver.steady_hold=1e9"]);
    let m = simulate(&unf).expect("run");
    eprintln!(
        "unfold_baseline_600s: {} steps, final angle {:.7} deg",
        m.steps,
        m.final_state.hinge_angle_deg.unwrap_or(f64::NAN)
    );
    g.bench_function("unfold_baseline_600s", |b| {
        b.iter(|| black_box(simulate(&unf)))
    });
    let stiff = problem(
        "separate-baseline",
        &[
            "solver.steady_hold=1e9",
            "tethers.stiffness=1000.0",
            "coil[1].center=[0.0, 0.0, 6.0]",
        ],
    );
    let m = simulate(&stiff).expect("run");
    eprintln!("separate_stiff_1e4k0_400s: {} steps", m.steps);
    g.bench_function("separate_stiff_1e4k0_400s", |b| {
        b.iter(|| black_box(simulate(&stiff)))
    });
    let a = Polyline::new(folds::circle(0.5, 17).expect("circle")).expect("coil");
    let bnodes: Vec<Vec3> = a
        .nodes()
        .iter()
        .map(|p| p + Vec3::new(0.0, 0.0, 5.0))
        .collect();
    let bb = Polyline::new(bnodes).expect("coil");
    g.bench_function("force_eval/17x17", |b| {
        b.iter(|| black_box(mutual_force(&bb, -9000.0, &a, 9000.0, 2, Vec3::zeros())))
    });
    g.finish();
}

criterion_group!(benches, rigid);
criterion_main!(benches);
