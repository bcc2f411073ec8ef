//! Taut snaps of an inextensible coil (issue 21): the kinetic energy a constraint impulse
//! removes is an inelastic (Carnot) loss, booked in `impulse_loss_j` apart from the damping's
//! `dissipated_j`, so that the energy balance closes; both counters never decrease.
//!
//! The closed form: a ring of the full rest length (a regular N-gon of radius R, mass M) given
//! the velocity `v = v0 (1 + a cos kφ) r̂ + ω ẑ × r`. Every segment is already taut, so the
//! lengths admit no radial expansion: the uniform radial part is stopped in full, `½ M v0²`.
//! The `cos kφ` radial field is partly compatible with the lengths: the inextensible fields
//! of that shape are `w = cos kφ r̂ − (1/k) sin kφ φ̂` (no stretch, `u_r + ∂_φ u_φ = 0`), with
//! `|w|² = (1 + 1/k²)|cos kφ|²`, so the M-orthogonal projection keeps `1/(1 + 1/k²)` of its
//! kinetic energy and removes `1/(k² + 1)`. The rigid rotation is untouched. Loss:
//! `W = ½ M v0² (1 + a²/(2(k² + 1)))`, against `½ M v0² (1 + a²/2)` radial kinetic energy in
//! all (k = 2, a = 0.5: 1.025 against 1.125 of `½ M v0²`). Discrete corrections: the uniform
//! part is exact on the N-gon; the mode's share carries O((k/N)²); the shape damping's first
//! half step takes `1 − e^{−c_s h}` of the deformation energy before the impulse.
use hoop::integrate::flexible::Workspace;
use hoop::scenario::{CoilSpec, Scenario};
use hoop::system::flexible::State;
use hoop::Vec3;
use std::path::Path;

fn ring(nodes: usize) -> Scenario {
    let mut s = Scenario {
        coil: vec![CoilSpec {
            shape: Some(hoop::scenario::Shape::Circle),
            nodes,
            ..CoilSpec::default()
        }],
        ..Scenario::default()
    };
    s.solver.t_end = Some(1.0);
    s
}

struct Snap {
    /// Booked impulse loss, damping dissipation, closed-form loss (J).
    impulse: f64,
    dissipated: f64,
    expected: f64,
    /// |E − E0| after the step (J).
    balance: f64,
    /// Radial kinetic energy before (J).
    radial_ke: f64,
    /// Angular momentum about z before and after (kg m²/s).
    lz: (f64, f64),
    /// The step taken (s).
    h: f64,
}

/// One step from the ring with `v = v0 (1 + a cos kφ) r̂ + ω ẑ × r`, first step `h` (s).
fn snap(nodes: usize, (v0, a, k, om): (f64, f64, f64, f64), h: f64) -> Snap {
    let prob =
        hoop::scenario::build::build_expand(&ring(nodes), Path::new("<test>")).expect("build");
    let m = &prob.model;
    let mut ws = Workspace::default();
    let mut st = prob.initial_state().expect("state");
    let mut radial_ke = 0.0;
    for (i, x) in st.x.iter().enumerate() {
        let r = Vec3::from(*x);
        let phi = r.y.atan2(r.x);
        let rhat = Vec3::new(r.x, r.y, 0.0).normalize();
        let vr = v0 * (1.0 + a * (k * phi).cos());
        radial_ke += 0.5 * m.mech.mass[i] * vr * vr;
        let v = rhat * vr + Vec3::z().cross(&r) * om;
        st.v[i] = [v.x, v.y, v.z];
    }
    let lz = |st: &State| -> f64 {
        st.x.iter()
            .zip(&st.v)
            .zip(&m.mech.mass)
            .map(|((x, v), mi)| Vec3::from(*x).cross(&(Vec3::from(*v) * *mi)).z)
            .sum()
    };
    // the balance's reference includes the kinetic energy given; over one step the supply's
    // work is not brought up to date (the ring's inductance barely changes)
    let total = |st: &State, losses: f64| {
        let x: Vec<Vec3> = st.x.iter().map(|p| Vec3::from(*p)).collect();
        let contact = m
            .mech
            .add_contact_force(&x, &mut vec![Vec3::zeros(); x.len()]);
        let e = m.energy(st, contact);
        e.kinetic + e.elastic + e.bending + e.contact + e.magnetic + losses
    };
    let e0 = total(&st, 0.0);
    let lz0 = lz(&st);
    st.dt = h;
    let stats = m.step(&mut st, &mut ws).expect("step");
    let mass: f64 = m.mech.mass.iter().sum();
    // the shape damping's first half step acts on the deformation velocity before the impulse
    let damp = (-m.mech.shape_damping * st.h_last).exp();
    let expected = 0.5 * mass * v0 * v0 * (1.0 + a * a / (2.0 * (k * k + 1.0))) * damp;
    let e1 = total(&st, stats.dissipated_j + stats.impulse_j);
    Snap {
        impulse: stats.impulse_j,
        dissipated: stats.dissipated_j,
        expected,
        balance: (e1 - e0).abs(),
        radial_ke,
        lz: (lz0, lz(&st)),
        h: st.h_last,
    }
}

#[test]
fn a_taut_ring_driven_radially_loses_the_closed_form_impulse_in_one_step() {
    // (nodes, first step, tolerance of the loss, of the balance): the loss is an impulse, the
    // same at any step length; the balance carries the step's own time-stepping error
    for (nodes, h, tol, tol_e) in [
        (256, 5e-6, 1e-3, 1e-6),
        (64, 5e-6, 1e-2, 1e-6),
        (256, 1e-3, 1e-2, 1e-3),
    ] {
        let s = snap(nodes, (1.0, 0.5, 2.0, 0.3), h);
        println!(
            "N = {nodes}, h = {:.1e} s: impulse loss {:.6e} J, closed form {:.6e} J (rel {:.2e}), \
             radial KE {:.6e} J, dissipated {:.3e} J, |E - E0| {:.3e} J, Lz {:.6e} -> {:.6e}",
            s.h,
            s.impulse,
            s.expected,
            s.impulse / s.expected - 1.0,
            s.radial_ke,
            s.dissipated,
            s.balance,
            s.lz.0,
            s.lz.1
        );
        assert!((s.h - h).abs() < 1e-12, "the step was cut to {} s", s.h);
        // the closed form, and not "all the radial kinetic energy" (10% more)
        assert!(
            (s.impulse / s.expected - 1.0).abs() < tol,
            "impulse loss {} J vs {} J",
            s.impulse,
            s.expected
        );
        // booked as the impulse, not as damping, and the balance closes with it
        assert!(
            s.dissipated < 1e-2 * s.impulse,
            "dissipated {}",
            s.dissipated
        );
        assert!(s.balance < tol_e * s.impulse, "balance {} J", s.balance);
        // the rotation is compatible with the lengths: untouched
        assert!((s.lz.1 / s.lz.0 - 1.0).abs() < 1e-9, "{:?}", s.lz);
    }
}

#[test]
fn a_ring_moving_compatibly_books_no_impulse() {
    // the inextensible mode w = cos 2φ r̂ − ½ sin 2φ φ̂ and a rotation: no constraint impulse
    // beyond the time stepping's O(h²) drift
    let prob = hoop::scenario::build::build_expand(&ring(128), Path::new("<test>")).expect("build");
    let m = &prob.model;
    let mut ws = Workspace::default();
    let mut st = prob.initial_state().expect("state");
    let mut ke = 0.0;
    for (i, x) in st.x.iter().enumerate() {
        let r = Vec3::from(*x);
        let phi = r.y.atan2(r.x);
        let rhat = Vec3::new(r.x, r.y, 0.0).normalize();
        let that = Vec3::z().cross(&rhat);
        let v = (rhat * (2.0 * phi).cos() - that * (0.5 * (2.0 * phi).sin())) * 0.2
            + Vec3::z().cross(&r) * 0.3;
        ke += 0.5 * m.mech.mass[i] * v.norm_squared();
        st.v[i] = [v.x, v.y, v.z];
    }
    st.dt = 1e-4;
    let stats = m.step(&mut st, &mut ws).expect("step");
    println!("impulse loss {:.3e} J of {ke:.3e} J", stats.impulse_j);
    assert!(stats.impulse_j < 1e-4 * ke, "{} J", stats.impulse_j);
}

fn column(dir: &Path, col: &str) -> Vec<f64> {
    let text = std::fs::read_to_string(dir.join("timeseries.csv")).expect("timeseries");
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().expect("header").split(',').collect();
    let k = head.iter().position(|h| *h == col).expect("column");
    lines
        .map(|l| l.split(',').nth(k).expect("cell").parse().expect("number"))
        .collect()
}

/// Run `s` to its end into a fresh temporary directory (kept alive by the returned handle).
fn run_in_temp(s: &Scenario) -> (hoop::run::Outcome, tempfile::TempDir) {
    let d = tempfile::tempdir().expect("temp dir");
    let never = std::sync::atomic::AtomicBool::new(false);
    let o = hoop::run::run(s, Path::new("<t>"), d.path(), false, &never, |_, _| {}).expect("run");
    (o, d)
}

#[test]
fn every_fold_at_1_m_and_10_m_books_non_decreasing_losses() {
    // the opening of every library fold, a 1 m and a 10 m coil (64 nodes, 0.3 s; the tent
    // 0.02 s): both loss counters never
    // decrease (each step books only non-negative losses; debug builds assert it per step)
    // and the energy balance, the losses included, stays below 1e-3
    for shape in hoop::scenario::Shape::ALL {
        for radius in [0.5, 5.0] {
            let mut s = ring(64);
            s.coil[0].shape = Some(shape);
            s.coil[0].radius = radius;
            // the 10 m coil is the 1 m fold scaled: its gap too (25.4 mm on a 10 m coil needs
            // thousands of nodes to resolve)
            s.coil[0].fold_gap = Some(0.0254 * radius / 0.5);
            // the tent's turns press into contact at once and step slowly (docs/expand.md)
            let t_end = if shape == hoop::scenario::Shape::PopUpTent {
                0.02
            } else {
                0.3
            };
            s.solver.t_end = Some(t_end);
            s.solver.output_every = Some(t_end / 30.0);
            let (o, d) = run_in_temp(&s);
            assert_eq!(
                o.status,
                hoop::run::Status::Finished,
                "{shape}: {:?}",
                o.message
            );
            let diss = column(d.path(), "dissipated_j");
            let imp = column(d.path(), "impulse_loss_j");
            let summary = o.json();
            let bal = summary["energy_balance_error_rel"]
                .as_f64()
                .expect("balance");
            println!(
                "{shape:12} R = {radius} m: dissipated {:.4e} J, impulse loss {:.4e} J, \
                 balance {bal:.2e}",
                diss.last().expect("rows"),
                imp.last().expect("rows")
            );
            for (name, c) in [("dissipated_j", &diss), ("impulse_loss_j", &imp)] {
                assert!(
                    c.windows(2).all(|w| w[1] >= w[0]) && c[0] == 0.0,
                    "{shape} R = {radius}: {name} decreased: {c:?}"
                );
            }
            // a run above the warning level finishes, and says so
            let warned = summary["warnings"].as_array().expect("warnings");
            assert_eq!(
                !warned.is_empty(),
                bal > hoop::run::expand::ENERGY_BALANCE_WARNING,
                "{shape}: {warned:?}"
            );
            assert!(warned.iter().all(|w| w
                .as_str()
                .is_some_and(|w| w.contains("energy_balance_error_rel"))));
            // issue 21's bound, twice the default energy_tolerance; the tents too, their turns
            // slamming into contact (the contact's default damping, docs/expand.md)
            assert!(bal < 1e-3, "{shape} R = {radius}: balance {bal}");
        }
    }
}

#[test]
fn contact_damping_stops_the_10_m_tents_turns_that_the_elastic_barrier_cannot() {
    // the 10 m pop-up tent (the 1 m fold scaled, 64 nodes): its turns attract and close at
    // about 16 m/s; on the elastic barrier alone (contact_damping = 0) the steps collapse at
    // 0.037 s. With the contact's default normal damping the run goes on, its losses
    // non-decreasing and its balance below 1e-3 (docs/expand.md, Energy accuracy)
    let go = |c: Option<f64>| {
        let mut s = ring(64);
        s.coil[0].shape = Some(hoop::scenario::Shape::PopUpTent);
        s.coil[0].radius = 5.0;
        s.coil[0].fold_gap = Some(0.254);
        s.coil[0].contact_damping = c;
        s.solver.t_end = Some(0.06);
        s.solver.output_every = Some(0.002);
        run_in_temp(&s)
    };
    let (bare, _) = go(Some(0.0));
    assert_eq!(
        bare.status,
        hoop::run::Status::Diverged,
        "{:?}",
        bare.message
    );
    let (damped, d) = go(None);
    assert_eq!(
        damped.status,
        hoop::run::Status::Finished,
        "{:?}",
        damped.message
    );
    let summary = damped.json();
    let bal = summary["energy_balance_error_rel"]
        .as_f64()
        .expect("balance");
    let diss = column(d.path(), "dissipated_j");
    let speed = column(d.path(), "max_speed_m_s");
    println!(
        "dissipated {:.1} J, peak speed {:.1} m/s, balance {bal:.2e}",
        diss.last().expect("rows"),
        speed.iter().cloned().fold(0.0, f64::max)
    );
    assert!(bal < 1e-3, "balance {bal:e}");
    assert!(diss.windows(2).all(|w| w[1] >= w[0]), "{diss:?}");
}

#[test]
fn a_run_above_the_warning_level_finishes_and_says_so() {
    // an undamped peanut at a loose position tolerance with the energy bound set far above:
    // the time stepping's energy error (tol^0.77, tests/expand_physics.rs) is above the
    // warning level. The run finishes, exit 0, and both summary.json and the printed warning
    // name the quantity, its value and the time
    let d = tempfile::tempdir().expect("tempdir");
    let toml = "mode = \"expand\"\ncurrent_mode = \"persistent\"\n[[coil]]\nshape = \
                \"peanut\"\nnodes = 48\ndamping = 0.0\nshape_damping = 0.0\n\
                bending_stiffness = 0.0\n[solver]\nt_end = 0.15\ntolerance = 1e-3\n\
                energy_tolerance = 0.9\n";
    let path = d.path().join("loose.toml");
    std::fs::write(&path, toml).expect("write");
    let out = d.path().join("run");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_hoop"))
        .args(["run", path.to_str().expect("path"), "--out"])
        .arg(&out)
        .output()
        .expect("hoop run");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary"))
            .expect("json");
    let bal = summary["energy_balance_error_rel"]
        .as_f64()
        .expect("balance");
    assert!(
        bal > hoop::run::expand::ENERGY_BALANCE_WARNING,
        "the setup must exceed the warning level: {bal:e}"
    );
    assert_eq!(summary["status"], "finished");
    let warned: Vec<&str> = summary["warnings"]
        .as_array()
        .expect("warnings")
        .iter()
        .filter_map(|w| w.as_str())
        .collect();
    assert_eq!(warned.len(), 1, "{warned:?}");
    let t = summary["energy_balance_error_t_s"].as_f64().expect("time");
    for text in [warned[0], &stderr] {
        assert!(
            text.contains("energy_balance_error_rel")
                && text.contains(&format!("{bal:.3e}"))
                && text.contains(&format!("t = {t:.6} s")),
            "{text}"
        );
    }
}
