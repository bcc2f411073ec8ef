//! Expand (seed §3.4.6): a circle at rest under current stays a circle with the hoop tension;
//! inextensible segments hold their length; linear and angular momentum are conserved with
//! damping on; the integrator's energy error falls with the tolerance; stiff elastic segments
//! run at steps far beyond the explicit CFL limit.
use hoop::integrate::{CurrentMode, SelfForceModel};
use hoop::run::{run, Status};
use hoop::scenario::{CoilSpec, Scenario};
use std::path::Path;
use std::sync::atomic::AtomicBool;

fn scenario(shape: &str, nodes: usize, t_end: f64) -> Scenario {
    let mut s = Scenario {
        coil: vec![CoilSpec {
            shape: Some(shape.into()),
            nodes,
            ..CoilSpec::default()
        }],
        ..Scenario::default()
    };
    s.solver.t_end = Some(t_end);
    s.solver.output_every = Some(t_end / 20.0);
    s
}

fn series(dir: &Path, col: &str) -> Vec<f64> {
    let text = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let k = head
        .iter()
        .position(|h| *h == col)
        .unwrap_or_else(|| panic!("no column {col}"));
    lines
        .map(|l| l.split(',').nth(k).unwrap().parse::<f64>().unwrap())
        .collect()
}

fn go(s: &Scenario) -> (tempfile::TempDir, serde_json::Value) {
    let d = tempfile::tempdir().unwrap();
    let stop = AtomicBool::new(false);
    let out = run(s, Path::new("<test>"), d.path(), false, &stop, |_, _| {}).unwrap();
    assert_eq!(out.status, Status::Finished, "{:?}", out.message);
    (d, out.summary)
}

#[test]
fn circle_at_rest_stays_a_circle_with_the_hoop_tension() {
    let s = scenario("circle", 64, 0.2);
    let (d, sum) = go(&s);
    let circ = series(d.path(), "circularity");
    let c0 = circ[0];
    for c in &circ {
        assert!(*c > 0.99999 * c0, "circularity fell to {c} (start {c0})");
    }
    // the 64-gon's own circularity is (N/pi) sin(pi/N) cos(pi/N) ~ 1 - 1.6e-3; compare shapes
    let t = sum["final"]["tension_mean_n"].as_f64().unwrap();
    let exact = hoop::magnetics::exact::ring_hoop_tension(0.5, 0.002, 9000.0);
    assert!((t / exact - 1.0).abs() < 0.01, "tension {t} N vs {exact} N");
    let r = sum["final"]["radius_m"].as_f64().unwrap();
    assert!((r - 0.5).abs() < 1e-3, "{r}");
}

#[test]
fn lengths_momentum_and_clearance_during_a_deployment() {
    let s = scenario("peanut", 64, 0.4);
    let (d, sum) = go(&s);
    for l in series(d.path(), "length_error_max_rel") {
        assert!(l < 1e-9, "segment length error {l}");
    }
    // momentum scale: total mass x max speed
    let mass = 0.5 * 2.0 * std::f64::consts::PI * 90.0 * 4e-7 * 8940.0;
    let vmax = series(d.path(), "max_speed_m_s")
        .iter()
        .cloned()
        .fold(0.0, f64::max);
    assert!(vmax > 0.1, "the coil did not move ({vmax} m/s)");
    let p_scale = mass * vmax;
    for c in [
        "momentum_x_kg_m_s",
        "momentum_y_kg_m_s",
        "momentum_z_kg_m_s",
    ] {
        for p in series(d.path(), c) {
            assert!(p.abs() < 1e-9 * p_scale, "{c} = {p}");
        }
    }
    for c in [
        "angular_momentum_x_kg_m2_s",
        "angular_momentum_y_kg_m2_s",
        "angular_momentum_z_kg_m2_s",
    ] {
        for l in series(d.path(), c) {
            assert!(l.abs() < 1e-9 * p_scale * 0.5, "{c} = {l}");
        }
    }
    let dmin = sum["min_clearance_m"].as_f64().unwrap_or(f64::INFINITY);
    assert!(dmin > 2.0 * 0.002, "clearance {dmin}");
    assert!(sum["energy_balance_error_rel"].as_f64().unwrap() < 0.02);
}

#[test]
fn total_energy_error_falls_with_the_tolerance() {
    // undamped, no bending; persistent current (KE + U_el + Φ²/2L conserved) and constant
    // current (KE + U_el − ½ L I² + supply work); the self-force is the exact gradient of the
    // discrete inductance, so the whole imbalance is the integrator's
    for mode in [CurrentMode::Persistent, CurrentMode::Constant] {
        let mut errs = Vec::new();
        let mut wbs = Vec::new();
        for tol in [1e-4, 1e-5, 1e-6] {
            let mut s = scenario("peanut", 48, 0.15);
            s.current_mode = mode;
            s.coil[0].damping = 0.0;
            s.coil[0].shape_damping = 0.0;
            s.coil[0].bending_stiffness = 0.0;
            s.solver.tolerance = Some(tol);
            let (d, sum) = go(&s);
            errs.push(sum["energy_balance_error_rel"].as_f64().unwrap());
            let wb = series(d.path(), "work_balance_error_rel");
            wbs.push(wb.iter().cloned().fold(0.0, f64::max));
        }
        // measured (persistent) 1.7e-2, 2.5e-3, 4.8e-4 for tol 1e-4, 1e-5, 1e-6: about
        // tol^0.77 (the step grows as tol^(1/3) for a third-order local error, and the energy
        // error of the second-order scheme as h^2, so tol^(2/3))
        for e in [&errs, &wbs] {
            assert!(e[1] < 0.5 * e[0] && e[2] < 0.5 * e[1], "{mode:?}: {e:?}");
            assert!(e[2] < 1e-3, "{mode:?}: {e:?}");
        }
        // the total balance is the integrator's balance: no spatial floor
        for (e, w) in errs.iter().zip(&wbs) {
            assert!(
                (e - w).abs() < 0.2 * w,
                "{mode:?}: total {errs:?} vs integrator {wbs:?}"
            );
        }
    }
}

#[test]
fn consistent_and_spline_self_forces_deploy_alike() {
    // the two discretisations of the same physics: the peanut's circularity over the first
    // 0.3 s agrees to well within the 1% refinement criterion
    let mut curves = Vec::new();
    for model in [SelfForceModel::Consistent, SelfForceModel::Spline] {
        let mut s = scenario("peanut", 96, 0.3);
        s.self_force = model;
        let (d, _) = go(&s);
        curves.push(series(d.path(), "circularity"));
    }
    let c0 = curves[0][0];
    for (a, b) in curves[0].iter().zip(&curves[1]) {
        // relative to the change from the start
        let moved = (a - c0).abs().max(1e-3);
        assert!(
            (a - b).abs() < 0.01 * moved + 1e-4,
            "{:?} vs {:?}",
            curves[0],
            curves[1]
        );
    }
}

/// Decay rate (1/s) and angular frequency (rad/s) of the breathing oscillation of the radius,
/// from the peak-to-peak swings between successive extremes (an offset cancels).
fn breathing(t: &[f64], r: &[f64]) -> (f64, f64) {
    let ext: Vec<usize> = (1..r.len() - 1)
        .filter(|&i| (r[i] - r[i - 1]) * (r[i + 1] - r[i]) <= 0.0)
        .collect();
    let pts: Vec<(f64, f64)> = ext
        .windows(2)
        .take(20)
        .map(|w| (0.5 * (t[w[0]] + t[w[1]]), (r[w[1]] - r[w[0]]).abs().ln()))
        .collect();
    let k = pts.len() as f64;
    let (sx, sy) = pts.iter().fold((0.0, 0.0), |(a, b), p| (a + p.0, b + p.1));
    let (mx, my) = (sx / k, sy / k);
    let num: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let den: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    // successive extremes are half a period apart
    let half = (t[ext[20]] - t[ext[0]]) / 20.0;
    (-num / den, std::f64::consts::PI / half)
}

#[test]
fn kelvin_voigt_damping_decays_the_breathing_mode_at_its_rate() {
    // an elastic ring (E = 1e8 Pa) switched on stretches and breathes about its stretched
    // radius: ρ δR̈ = −(EA/R²) δR − (c_a/R²) δṘ, so ω = √(EA/ρ)/R and the amplitude decays as
    // e^{−γt}, γ = c_a/(2ρR²) (bending and shape damping off; magnetic stiffness 0.2% of EA/R)
    let rho: f64 = 90.0 * 4e-7 * 8940.0;
    let (r0, ea): (f64, f64) = (0.5, 1e8 * 90.0 * 4e-7);
    let omega = (ea / rho).sqrt() / r0;
    let mut rates = Vec::new();
    for ca in [0.8, 0.0] {
        let mut s = scenario("circle", 64, 0.4);
        s.coil[0].inextensible = false;
        s.coil[0].youngs_modulus = 1e8;
        s.coil[0].axial_damping = ca;
        s.coil[0].damping = 0.0;
        s.coil[0].shape_damping = 0.0;
        s.solver.output_every = Some(5e-4);
        s.solver.tolerance = Some(1e-6);
        let (d, sum) = go(&s);
        let (g, w) = breathing(&series(d.path(), "t"), &series(d.path(), "radius_m"));
        let gamma = ca / (2.0 * rho * r0 * r0);
        assert!((w / omega - 1.0).abs() < 0.01, "omega {w} vs {omega}");
        if ca > 0.0 {
            // measured 4.96 /s against 4.97
            assert!((g / gamma - 1.0).abs() < 0.02, "gamma {g} vs {gamma}");
        }
        // the dissipation is accounted for: the energy balance closes (measured 1.1e-5 damped,
        // 1.5e-4 undamped, where the oscillation keeps its amplitude)
        let eb = sum["energy_balance_error_rel"].as_f64().unwrap();
        assert!(
            eb < if ca > 0.0 { 1e-4 } else { 1e-3 },
            "energy balance {eb}"
        );
        rates.push(g);
    }
    // without it the breathing does not decay
    assert!(rates[1].abs() < 0.05 * rates[0], "{rates:?}");
}

#[test]
fn stiff_elastic_string_steps_far_beyond_cfl() {
    let mut s = scenario("circle", 64, 2.0);
    s.coil[0].inextensible = false;
    s.coil[0].youngs_modulus = 1.5e11;
    s.solver.dt_max = Some(0.05);
    s.solver.tolerance = Some(1e-4);
    s.solver.output_every = Some(0.5);
    let (d, sum) = go(&s);
    // explicit CFL limit h / c with c = sqrt(EA / rho)
    let c = (1.5e11f64 * 90.0 * 4e-7 / (90.0 * 4e-7 * 8940.0)).sqrt();
    let h = std::f64::consts::PI / 64.0;
    let dt_cfl = h / c;
    let dt = series(d.path(), "dt_s");
    let last = dt[dt.len() - 1];
    // the elastic rows are implicit (midpoint tension, unconditionally stable) and the error
    // estimate is filtered through the Newton matrix, so the axial wave never limits the step
    assert!(
        last > 1000.0 * dt_cfl,
        "step {last} s vs CFL {dt_cfl} s ({dt:?})"
    );
    let steps = sum["steps"].as_f64().unwrap();
    let mean = 2.0 / steps;
    assert!(
        mean > 1000.0 * dt_cfl,
        "mean step {mean} s vs CFL {dt_cfl} s ({steps} steps)"
    );
    let circ = series(d.path(), "circularity");
    assert!(circ.iter().all(|&x| x > 0.99999 * circ[0]));
}

#[test]
fn fine_meshes_take_steps() {
    // regression: the tension Newton once demanded a residual below the round-off of lengths
    // computed from metre-sized coordinates, so every step of a 256-node coil was rejected
    let s = scenario("peanut", 256, 0.01);
    let (d, sum) = go(&s);
    assert!(sum["steps"].as_u64().unwrap() >= 5, "{sum}");
    for l in series(d.path(), "length_error_max_rel") {
        assert!(l < 1e-9, "segment length error {l}");
    }
}

#[test]
fn stowed_folds_open_into_circles_and_settle() {
    // the half fold and the 3- and 5-layer accordions (the peanut: tests/expand_run.rs), 128
    // nodes (with the former 10 mm fold gap coarser accordion meshes touched themselves; with
    // the 25.4 mm default they also open at 64)
    for shape in ["half_fold", "accordion3", "accordion5"] {
        let mut s = scenario(shape, 128, 8.0);
        s.solver.output_every = Some(0.05);
        let (_d, sum) = go(&s);
        assert_eq!(sum["steady"], true, "{shape}: {sum}");
        let c = sum["final"]["circularity"].as_f64().unwrap();
        assert!(c > 0.999, "{shape}: circularity {c}");
        // the deployed perimeter is the stowed length: R = L / 2π
        let r = sum["final"]["radius_m"].as_f64().unwrap();
        let r_exp = sum["final"]["radius_expected_m"].as_f64().unwrap();
        assert!(
            (r / r_exp - 1.0).abs() < 5e-3,
            "{shape}: radius {r} vs {r_exp}"
        );
        let dmin = sum["min_clearance_m"].as_f64().unwrap_or(f64::INFINITY);
        assert!(dmin > 2.0 * 0.002, "{shape}: clearance {dmin}");
    }
}

#[test]
fn peanut_deployment_converges_when_nodes_and_tolerance_are_refined_together() {
    // measured: circularity at 0.1 s 0.962749, 0.964558, 0.965032, 0.964867 and deployment
    // time 3.700 s for (48, 2e-5), (96, 1e-5), (192, 5e-6), (384, 2.5e-6); the half fold's
    // sequence is in docs/expand.md
    let mut out = Vec::new();
    for (nodes, tol) in [(48, 2e-5), (96, 1e-5)] {
        let mut s = scenario("peanut", nodes, 6.0);
        s.solver.output_every = Some(0.05);
        s.solver.tolerance = Some(tol);
        let (d, sum) = go(&s);
        let t = series(d.path(), "t");
        let c = series(d.path(), "circularity");
        let at = |tq: f64| c[t.iter().position(|&x| (x - tq).abs() < 1e-6).unwrap()];
        let dep = sum["deployment_time_s"].as_f64().unwrap();
        out.push(([at(0.1), at(0.3), at(0.5), at(1.0)], dep));
    }
    let ((c0, d0), (c1, d1)) = (out[0], out[1]);
    for k in 0..4 {
        assert!((c1[k] / c0[k] - 1.0).abs() < 0.01, "{c0:?} vs {c1:?}");
    }
    assert!((d1 / d0 - 1.0).abs() < 0.01, "{d0} vs {d1}");
}

#[test]
fn a_winding_wound_on_its_circle_deploys_free_of_bending_energy() {
    // naturally straight: the deployed ring keeps U_b = ½ EI ∫ κ² ds = π EI / R; wound on the
    // circle of radius R (natural curvature 1/R): U_b → 0
    let ei = 90.0 * 5e-5;
    let exact = std::f64::consts::PI * ei / 0.5;
    for natural in [None, Some(0.5)] {
        let mut s = scenario("peanut", 64, 6.0);
        s.solver.output_every = Some(0.05);
        s.coil[0].natural_radius = natural;
        let (d, sum) = go(&s);
        assert_eq!(sum["steady"], true, "{natural:?}: {sum}");
        let ub = *series(d.path(), "bending_j").last().unwrap();
        match natural {
            None => assert!((ub / exact - 1.0).abs() < 0.01, "U_b {ub} J vs {exact} J"),
            Some(_) => assert!(ub < 1e-6 * exact, "U_b {ub} J (wound on its circle)"),
        }
    }
}
