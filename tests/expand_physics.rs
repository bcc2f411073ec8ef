//! Expand (seed §3.4.6): a circle at rest under current stays a circle with the hoop tension;
//! inextensible segments hold their length; linear and angular momentum are conserved with
//! damping on; the integrator's energy error falls with the tolerance; stiff elastic segments
//! run at steps far beyond the explicit CFL limit.
use hoop::magnetics::laws::{CurrentMode, SelfForceModel};
use hoop::run::{run, Status};
use hoop::scenario::{CoilSpec, Scenario};
use std::path::Path;
use std::sync::atomic::AtomicBool;

fn scenario(shape: &str, nodes: usize, t_end: f64) -> Scenario {
    let mut s = Scenario {
        coil: vec![CoilSpec {
            shape: Some(shape.parse().unwrap()),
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
    (d, out.json())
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
    let cmin = circ.iter().cloned().fold(f64::INFINITY, f64::min);
    println!(
        "circularity min/start {:.9}, tension {t:.4} N vs {exact:.4} N",
        cmin / c0
    );
    assert!((r - 0.5).abs() < 1e-3, "{r}");
}

#[test]
fn lengths_momentum_and_clearance_during_a_deployment() {
    let s = scenario("peanut", 64, 0.4);
    let (d, sum) = go(&s);
    let worst = |cols: &[&str]| {
        cols.iter()
            .flat_map(|c| series(d.path(), c))
            .fold(0.0f64, |a, v| a.max(v.abs()))
    };
    let len = worst(&["length_error_max_rel"]);
    assert!(len < 1e-9, "segment length error {len}");
    // momentum scale: total mass x max speed
    let mass = 0.5 * 2.0 * std::f64::consts::PI * 90.0 * 4e-7 * 8940.0;
    let vmax = worst(&["max_speed_m_s"]);
    assert!(vmax > 0.1, "the coil did not move ({vmax} m/s)");
    let p_scale = mass * vmax;
    let p = worst(&[
        "momentum_x_kg_m_s",
        "momentum_y_kg_m_s",
        "momentum_z_kg_m_s",
    ]);
    assert!(p < 1e-9 * p_scale, "momentum {p}");
    let l = worst(&[
        "angular_momentum_x_kg_m2_s",
        "angular_momentum_y_kg_m2_s",
        "angular_momentum_z_kg_m2_s",
    ]);
    assert!(l < 1e-9 * p_scale * 0.5, "angular momentum {l}");
    let dmin = sum["min_clearance_m"].as_f64().unwrap_or(f64::INFINITY);
    assert!(dmin > 2.0 * 0.002, "clearance {dmin}");
    assert!(sum["energy_balance_error_rel"].as_f64().unwrap() < 0.02);
    println!(
        "length error {len:.1e}; momentum {:.1e}, angular momentum {:.1e} of the scale",
        p / p_scale,
        l / (0.5 * p_scale)
    );
}

#[test]
fn energy_error_follows_the_energy_tolerance() {
    // the same undamped peanut at a loose position tolerance: the step's energy bound alone sets
    // the error. Each step's error is below η of the energy it exchanges, so the run's balance
    // is below η times the total exchanged over the scale (a few, here), and it falls with η
    // at the bound's order (h ∝ η^(1/2) against a local O(h³): the sum falls about as η)
    let mut errs = Vec::new();
    for eta in [1e-2, 1e-3, 1e-4] {
        let mut s = scenario("peanut", 48, 0.15);
        s.current_mode = CurrentMode::Persistent;
        s.coil[0].damping = 0.0;
        s.coil[0].shape_damping = 0.0;
        s.coil[0].bending_stiffness = 0.0;
        s.solver.tolerance = Some(1e-4);
        s.solver.energy_tolerance = Some(eta);
        let (_d, sum) = go(&s);
        let e = sum["energy_balance_error_rel"].as_f64().unwrap();
        println!(
            "energy_tolerance {eta:.0e}: balance {e:.2e}, {} steps",
            sum["steps"]
        );
        assert!(e < 3.0 * eta, "energy_tolerance {eta:e}: balance {e:e}");
        errs.push(e);
    }
    assert!(
        errs[1] < 0.3 * errs[0] && errs[2] < 0.3 * errs[1],
        "{errs:?}"
    );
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
            // the position tolerance alone: the energy bound, which would cap the error near
            // itself, set far above (see energy_error_follows_the_energy_tolerance)
            s.solver.energy_tolerance = Some(0.9);
            let (d, sum) = go(&s);
            errs.push(sum["energy_balance_error_rel"].as_f64().unwrap());
            let wb = series(d.path(), "work_balance_error_rel");
            wbs.push(wb.iter().cloned().fold(0.0, f64::max));
        }
        // measured (persistent) 1.7e-2, 2.5e-3, 4.8e-4 for tol 1e-4, 1e-5, 1e-6: about
        // tol^0.77 (the step grows as tol^(1/3) for a third-order local error, and the energy
        // error of the second-order scheme as h^2, so tol^(2/3))
        let e: Vec<String> = errs
            .iter()
            .chain(&wbs)
            .map(|v| format!("{v:.1e}"))
            .collect();
        println!(
            "{mode:?}: energy balance {:?}, integrator balance {:?}",
            &e[..3],
            &e[3..]
        );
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
        println!(
            "c_a = {ca} N s: ω {w:.1} rad/s vs {omega:.1}, γ {g:.3} /s vs {gamma:.3}, \
             energy balance {eb:.1e}"
        );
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
    println!(
        "last step {:.0}x, mean step {:.0}x the CFL limit",
        last / dt_cfl,
        mean / dt_cfl
    );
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
        println!(
            "{shape}: circularity {c:.6}, radius {r:.6} m (L/2π {r_exp:.6} m), deployment {} s",
            sum["deployment_time_s"]
        );
    }
}

/// The circularity at `times` (s) and the deployment time (s) of `shape` run to `t_end` (s) at
/// each (nodes, tolerance) of `rows`, outputs every 0.05 s; each row must reach steady state.
fn refinement_rows(
    shape: &str,
    t_end: f64,
    rows: &[(usize, f64)],
    times: &[f64],
) -> Vec<(Vec<f64>, f64)> {
    rows.iter()
        .map(|&(nodes, tol)| {
            let mut s = scenario(shape, nodes, t_end);
            s.solver.output_every = Some(0.05);
            s.solver.tolerance = Some(tol);
            let (d, sum) = go(&s);
            assert_eq!(sum["steady"], true, "{shape}, N = {nodes}: {sum}");
            let t = series(d.path(), "t");
            let c = series(d.path(), "circularity");
            let at = |tq: f64| c[t.iter().position(|&x| (x - tq).abs() < 1e-6).unwrap()];
            let dep = sum["deployment_time_s"].as_f64().unwrap();
            (times.iter().map(|&tq| at(tq)).collect(), dep)
        })
        .collect()
}

/// Every quantity of consecutive rows of [`refinement_rows`] within 1%.
fn assert_refinements_within_1pct(rows: &[(Vec<f64>, f64)]) {
    for w in rows.windows(2) {
        let ((c0, d0), (c1, d1)) = (&w[0], &w[1]);
        for (a, b) in c0.iter().zip(c1) {
            assert!((b / a - 1.0).abs() < 0.01, "{c0:?} vs {c1:?}");
        }
        assert!((d1 / d0 - 1.0).abs() < 0.01, "{d0} s vs {d1} s");
    }
}

#[test]
fn peanut_deployment_converges_when_nodes_and_tolerance_are_refined_together() {
    // measured: circularity at 0.1 s 0.953626, 0.955194, 0.955539, 0.955587 and deployment
    // time 4.393, 4.386, 4.386, 4.392 s for (48, 2e-5), (96, 1e-5), (192, 5e-6), (384, 2.5e-6)
    let rows = refinement_rows(
        "peanut",
        6.0,
        &[(48, 2e-5), (96, 1e-5)],
        &[0.1, 0.3, 0.5, 1.0],
    );
    assert_refinements_within_1pct(&rows);
}

#[test]
fn half_fold_deployment_converges_when_nodes_and_tolerance_are_refined_together() {
    // the README's main job, (N, tolerance) = (128, 2e-5), (256, 1e-5), (512, 5e-6); measured:
    // deployment time 5.106, 5.091, 5.093 s, circularity at 0.5 s 0.970683, 0.970899, 0.970168
    // (the sequence to N = 4096 is in docs/expand.md, Convergence)
    let rows = refinement_rows(
        "half_fold",
        8.0,
        &[(128, 2e-5), (256, 1e-5), (512, 5e-6)],
        &[0.5, 1.0, 2.0],
    );
    assert_refinements_within_1pct(&rows);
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
        println!("natural radius {natural:?}: U_b {ub:.3e} J (π EI/R = {exact:.4} J)");
        match natural {
            None => assert!((ub / exact - 1.0).abs() < 0.01, "U_b {ub} J vs {exact} J"),
            Some(_) => assert!(ub < 1e-6 * exact, "U_b {ub} J (wound on its circle)"),
        }
    }
}

/// A circle of radius `r0` (m) and `n` nodes with the radial bump `eps cos(m θ)` (m), written
/// into `dir`, run to `t_end` (s).
fn bumped_circle(dir: &Path, n: usize, r0: f64, eps: f64, m: f64, t_end: f64) -> Scenario {
    let nodes: Vec<hoop::Vec3> = (0..n)
        .map(|i| {
            let th = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
            let r = r0 + eps * (m * th).cos();
            hoop::Vec3::new(r * th.cos(), r * th.sin(), 0.0)
        })
        .collect();
    let mesh = dir.join(format!("bump_{eps:e}.txt"));
    let bump = hoop::geometry::mesh::Mesh::new(Some("bump".into()), nodes);
    hoop::geometry::mesh::write_mesh(&mesh, &bump).unwrap();
    let mut s = scenario("circle", n, t_end);
    s.coil[0].shape = None;
    s.coil[0].mesh = Some(mesh);
    s
}

#[test]
fn a_ringing_ring_deploys_where_its_envelope_falls_below_eps() {
    // an ovalled circle (m = 2) rings down under the shape damping c_s = 4 /s: its speed is
    // A e^{−λt}|cos ωt| with λ = c_s/2 plus the bending viscosity's share (c_b (m²−1)² m² /
    // ((m²+1) ρ R⁴)/2 ≈ 0.04 /s), so the deployment time (src/steady.rs) is
    // T = ln(A/ε)/λ + const: over amplitudes 25% apart it steps by ln(1.25)/λ ≈ 0.11 s. The
    // last step above ε (the seed's rule read literally) moves in steps of the peak spacing
    // (0.133 s) instead, a staircase that leaves the line by up to half a spacing. Measured:
    // λ 2.06 /s, residual 4.9e-3 s; the literal times 2.22, 2.35, 2.37, 2.50, 2.63, 2.76 s
    // (their line's residual 0.049 s)
    let d = tempfile::tempdir().unwrap();
    let (mut ln_a, mut dep, mut literal) = (Vec::new(), Vec::new(), Vec::new());
    for k in 0..6 {
        let a = 2e-3 * 1.25f64.powi(k);
        let mut s = bumped_circle(d.path(), 96, 0.5, a, 2.0, 10.0);
        s.solver.output_every = Some(0.05);
        let (_, sum) = go(&s);
        assert_eq!(sum["steady"], true, "{sum}");
        ln_a.push(a.ln());
        dep.push(sum["deployment_time_s"].as_f64().unwrap());
        literal.push(sum["deployment_time_last_exceedance_s"].as_f64().unwrap());
    }
    // least-squares line T = c + ln(A)/λ
    let nf = ln_a.len() as f64;
    let (mx, my) = (ln_a.iter().sum::<f64>() / nf, dep.iter().sum::<f64>() / nf);
    let sxy: f64 = ln_a
        .iter()
        .zip(&dep)
        .map(|(x, y)| (x - mx) * (y - my))
        .sum();
    let sxx: f64 = ln_a.iter().map(|x| (x - mx).powi(2)).sum();
    let lambda = sxx / sxy;
    let resid = ln_a
        .iter()
        .zip(&dep)
        .map(|(x, y)| (y - my - (x - mx) / lambda).abs())
        .fold(0.0, f64::max);
    println!(
        "deployment {dep:.4?} s, literal {literal:.4?} s; λ {lambda:.3} /s, residual {resid:.1e} s"
    );
    assert!(
        (1.95..2.2).contains(&lambda),
        "λ = {lambda} /s from the deployment times, against c_s/2 = 2 /s"
    );
    // an eighth of the peak spacing (the late amplitude itself carries ~2% of step-to-step
    // noise, 0.01 s); the literal rule's staircase fails it
    assert!(resid < 0.133 / 8.0, "residual {resid} s: {dep:?}");
}

#[test]
fn an_overdamped_mode_creeps_back_without_ringing_at_long_steps() {
    // a circle of 1024 nodes with a radial bump ε = 5e-5 m × cos(60θ), k = 120 /m (17 nodes
    // per wavelength, so the continuum rates hold; a nearly settled coil, speeds below
    // 0.05 R/s, where the end-velocity correction acts): the
    // bending viscosity overdamps the mode (c_b k⁴/ρ ≈ 1.3e5 /s, h c_b k⁴/ρ ≈ 1300 at
    // h = 0.01 s), which creeps back as ε e^{−λt}, λ = EI/c_b + (T − T_mag(k))/(c_b k²) with
    // 0 ≤ T_mag ≤ T: the node speed is at most λ_max ε e^{−λ_min t}, λ_min = EI/c_b,
    // λ_max = λ_min + T/(c_b k²), T the hoop tension. The midpoint rule alone flips the
    // mode's end velocity each step (amplification → −1), and its speed rings above that
    // bound (docs/expand.md, The step). Measured: 4.2e-5 m/s at 0.1 s, then decaying at
    // 40-44 /s; without the correction 3.0e-3 m/s at 0.1 s, decaying at 8 /s
    let d = tempfile::tempdir().unwrap();
    let (n, r0, eps, m) = (1024usize, 0.5, 5e-5, 60.0);
    let mut s = bumped_circle(d.path(), n, r0, eps, m, 0.5);
    s.solver.output_every = Some(0.05);
    s.solver.steady_eps = Some(1e-12);
    // the long steps this test is about: the step's energy bound, whose floor binds on a ring this
    // close to rest, held them to 2-5 ms through 0.1 s, where the speed was 4.0e-4 m/s
    s.solver.energy_tolerance = Some(0.9);
    let c = &s.coil[0];
    let (ei, cb) = (c.bending_stiffness, c.damping);
    let i_eff = c.current * c.turns;
    let hoop = 1e-7
        * i_eff
        * i_eff
        * ((8.0 * r0
            / c.wire_radius
                .unwrap_or(hoop::scenario::DEFAULT_WIRE_RADIUS_M))
        .ln()
            - 0.75);
    let k = m / r0;
    let (lmin, lmax) = (ei / cb, ei / cb + hoop / (cb * k * k));
    let (dir, sum) = go(&s);
    let t = series(dir.path(), "t");
    let speed = series(dir.path(), "max_speed_m_s");
    let steps = sum["steps"].as_u64().unwrap();
    let shown: Vec<String> = speed.iter().map(|v| format!("{v:.2e}")).collect();
    println!(
        "λ in [{lmin:.1}, {lmax:.1}] /s; max speed {} m/s; {steps} steps",
        shown.join(" ")
    );
    assert!(
        steps < 200,
        "{steps} steps: the long steps this test needs were not taken"
    );
    // from 0.1 s: the start from rest (to the first output) is not the creep
    for (t, v) in t.iter().zip(&speed).filter(|(t, _)| **t > 0.099) {
        let bound = lmax * eps * (-lmin * t).exp();
        assert!(
            *v < bound,
            "t = {t} s: speed {v:.3e} m/s above the creep's {bound:.3e}"
        );
    }
}
