//! Rigid modes (Separate, Unfold, free flight) against independent results: the
//! elliptic-integral coaxial force, a static torque balance, the dipole solution far apart,
//! momentum and energy balances, and stiff springs at large steps.

use hoop::geometry::Polyline;
use hoop::magnetics::{dipole, exact, mutual};
use hoop::run::rigid::simulate;
use hoop::run::Status;
use hoop::scenario::build::{build_rigid as build, RigidProblem};
use hoop::scenario::presets::preset;
use hoop::scenario::Scenario;
use hoop::Vec3;
use std::path::Path;

fn problem(name: &str, sets: &[&str]) -> RigidProblem {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let p = Path::new("<test>");
    let scen = Scenario::from_toml_with(preset(name).unwrap(), p, &sets).unwrap();
    build(&scen, p).unwrap()
}

/// Bisection root of a continuous function with a sign change on [a, b].
fn bisect(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let fa = f(a);
    assert!(fa * f(b) < 0.0, "no sign change on [{a}, {b}]");
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if (f(m) > 0.0) == (fa > 0.0) {
            a = m;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

#[test]
fn separate_equilibrium_is_the_root_of_the_elliptic_force_balance() {
    // 3 k (L − L_t) = F(L) with F the exact coaxial force of two circles (Maxwell); the
    // 17-gon's force is 4.6% low, 96 nodes bring the polygon error below 2e-3 in force,
    // i.e. about 1.5e-5 in L
    let p = problem(
        "separate-baseline",
        &["coil.nodes=96", "solver.steady_hold=30"],
    );
    let m = simulate(&p).unwrap();
    assert_eq!(m.status, Status::Finished, "{:?}", m.message);
    assert!(m.steady, "not steady by {} s", m.t_end_s);
    let (k, lt, r, i) = (0.1, 6.0, 0.5, 9000.0);
    let l_eq = bisect(
        |l| 3.0 * k * (l - lt) - exact::coaxial_force(r, r, l, i, -i).abs(),
        lt,
        lt + 1.0,
    );
    let rel = (m.final_state.separation_m - l_eq).abs() / l_eq;
    eprintln!(
        "L = {} m vs root {l_eq} m (rel {rel:.2e})",
        m.final_state.separation_m
    );
    assert!(
        rel < 1e-4,
        "L = {} m vs root {l_eq} m (rel {rel:.2e})",
        m.final_state.separation_m
    );
    // the tether must be taut and the overshoot physical
    assert!(m.peak.separation_m > m.final_state.separation_m);
    assert!(m.events >= 1);
}

#[test]
fn unfold_equilibrium_is_the_root_of_the_hinge_torque_balance_near_48_degrees() {
    let p = problem("unfold-baseline", &["solver.steady_hold=1e9"]);
    let m = simulate(&p).unwrap();
    assert_eq!(m.status, Status::Finished, "{:?}", m.message);
    // static torque of coil 0 on coil 1 about the hinge, symmetric pose at angle Δ, from the
    // node loops built here (not the solver's bodies)
    let (r, arm, i) = (0.5, 10.0, 9000.0);
    let coil = |theta: f64, cur_sign: f64| -> (Polyline, f64) {
        let e = Vec3::new(theta.cos(), 0.0, theta.sin());
        let y = Vec3::y();
        let nodes: Vec<Vec3> = (0..17)
            .map(|k| {
                let phi = 2.0 * std::f64::consts::PI * k as f64 / 17.0;
                e * (arm + r * phi.cos()) + y * (r * phi.sin())
            })
            .collect();
        (Polyline::new(nodes).unwrap(), cur_sign * i)
    };
    let axis = Vec3::new(0.0, -1.0, 0.0);
    let torque = |d: f64| {
        let (c0, i0) = coil(-0.5 * d, 1.0);
        let (c1, i1) = coil(0.5 * d, -1.0);
        mutual::mutual_force(&c1, i1, &c0, i0, 2, Vec3::zeros())
            .torque
            .dot(&axis)
    };
    assert!(
        torque(0.8) > 0.0,
        "the baseline currents must open the panels"
    );
    let (kappa, th0) = (1.0, 45f64.to_radians());
    let eq = bisect(|d| kappa * (d - th0) - torque(d), th0, 1.5);
    let got = m.final_state.hinge_angle_deg.unwrap();
    eprintln!("angle {got} deg vs root {} deg", eq.to_degrees());
    // decay rate β/2I ≈ 0.022 1/s leaves ~1e-5 deg at 600 s
    assert!(
        (got - eq.to_degrees()).abs() < 1e-4,
        "{got} deg vs root {} deg",
        eq.to_degrees()
    );
    assert!((got - 48.0).abs() < 1.0, "seed: near 48 degrees, got {got}");
    // about two oscillations: the peak overshoots the equilibrium
    assert!(m.peak.hinge_angle_deg.unwrap() > got + 0.1);
}

#[test]
fn free_coils_conserve_momentum_and_keep_unit_quaternions() {
    // two tilted, offset, spinning coils; no dampers, so energy is conserved too
    let p = problem(
        "free-baseline",
        &[
            "coil[1].center=[0.7, -0.4, 2.0]",
            "coil[1].normal=[0.3, 0.2, 1.0]",
            "coil[0].initial_angular_velocity=[0.02, -0.01, 0.05]",
            "coil[1].initial_velocity=[0.001, 0.0, 0.0]",
            "solver.t_end=120",
        ],
    );
    let sys = &p.system;
    let mut st = p.state0.clone();
    let (p0, l0) = sys.momentum(&st);
    let e0 = sys.energy(&st);
    let total0 = e0.kinetic_j + e0.magnetic_j;
    let mut pscale: f64 = 0.0;
    let mut lscale: f64 = 0.0;
    while st.t < 120.0 {
        sys.step(&mut st).unwrap();
        let poses = sys.poses(&st);
        for (b, s) in sys.bodies.iter().zip(&st.bodies) {
            let v = Vec3::from(s.v).norm() * b.mass_kg;
            pscale = pscale.max(v);
            lscale = lscale.max(v * Vec3::from(s.c).norm() + Vec3::from(s.spin).norm());
        }
        for q in &st.bodies {
            let n = q.q.iter().map(|x| x * x).sum::<f64>().sqrt();
            assert!((n - 1.0).abs() < 1e-12, "|q| = {n}");
        }
        let _ = poses;
    }
    let (p1, l1) = sys.momentum(&st);
    eprintln!(
        "momentum change {:.1e} of {pscale:.1e}, angular {:.1e} of {lscale:.1e}",
        (p1 - p0).norm(),
        (l1 - l0).norm()
    );
    assert!(
        (p1 - p0).norm() <= 1e-9 * pscale,
        "{:e} vs {pscale:e}",
        (p1 - p0).norm()
    );
    assert!(
        (l1 - l0).norm() <= 1e-9 * lscale,
        "{:e} vs {lscale:e}",
        (l1 - l0).norm()
    );
    let e1 = sys.energy(&st);
    let released = (e1.magnetic_j - e0.magnetic_j).abs();
    let drift = (e1.kinetic_j + e1.magnetic_j - total0).abs();
    assert!(released > 0.0);
    assert!(
        drift < 1e-4 * released,
        "energy drift {drift:e} of {released:e} J"
    );
}

#[test]
fn far_coaxial_coils_follow_the_dipole_solution_within_the_table4_error() {
    // 20 R apart: the dipole force is larger than Biot-Savart by the Table 4 error e(d); the
    // displacement over a time short against the motion is in the same ratio
    let sets = |law: &str| {
        vec![
            "coil[1].center=[0.0, 0.0, 10.0]".to_string(),
            format!("force_law={law}"),
            "solver.t_end=300".to_string(),
        ]
    };
    let run = |law: &str| {
        let path = Path::new("<test>");
        let s =
            Scenario::from_toml_with(preset("free-baseline").unwrap(), path, &sets(law)).unwrap();
        simulate(&build(&s, path).unwrap())
            .unwrap()
            .final_state
            .separation_m
            - 10.0
    };
    let (bs, dp) = (run("biot-savart"), run("dipole"));
    // the Table 4 error at 20 R for these 17-node coils, from the static forces
    let p = problem("free-baseline", &["coil[1].center=[0.0, 0.0, 10.0]"]);
    let poses = p.system.poses(&p.state0);
    let c0 = Polyline::new(p.system.nodes(0, &poses[0])).unwrap();
    let c1 = Polyline::new(p.system.nodes(1, &poses[1])).unwrap();
    let f_bs = mutual::mutual_force(&c1, -9000.0, &c0, 9000.0, 2, Vec3::zeros())
        .force
        .z;
    let m0 = c0.area_vector() * 9000.0;
    let m1 = c1.area_vector() * -9000.0;
    let f_dp = dipole::dipole_force(m0, m1, Vec3::new(0.0, 0.0, 10.0)).z;
    let e = (f_dp - f_bs) / f_dp;
    assert!(e > 0.0 && e < 0.02, "table-4 error {e}");
    let got = (dp - bs) / dp;
    eprintln!("displacement error {got:.4e} vs Table-4 force error {e:.4e}");
    assert!(
        got > 0.5 * e && got < 1.5 * e,
        "displacement error {got:.3e} vs force error {e:.3e} (bs {bs}, dipole {dp})"
    );
}

#[test]
fn stiff_tethers_bounce_with_located_events_and_conserve_energy() {
    // k = 1e4 k0, undamped: the coils bounce elastically off the tethers for ever; every
    // slack/taut switch is located, and the energy balance error falls with the tolerance
    // (the split step's error in the slack flight is O(h²), h ∝ tol^(1/3): tol^(2/3) expected)
    let run = |tol: &str| {
        let p = problem(
            "separate-baseline",
            &[
                "tethers.stiffness=1000.0",
                "tethers.damping=0.0",
                "solver.t_end=200",
                "solver.steady_hold=1e9",
                &format!("solver.tolerance={tol}"),
            ],
        );
        simulate(&p).unwrap()
    };
    let (a, b) = (run("1e-7"), run("1e-8"));
    for m in [&a, &b] {
        assert_eq!(m.status, Status::Finished, "{:?}", m.message);
        assert!(m.events >= 10, "slack/taut switches located: {}", m.events);
        // elastic bounce: the peak stretch is the impact energy over the stiffness, a few mm
        assert!(m.peak.separation_m < 6.01, "peak {}", m.peak.separation_m);
    }
    eprintln!(
        "energy balance {:.2e} (tol 1e-7), {:.2e} (tol 1e-8)",
        a.energy_balance_error_rel, b.energy_balance_error_rel
    );
    assert!(a.energy_balance_error_rel < 1e-4);
    assert!(
        b.energy_balance_error_rel < a.energy_balance_error_rel / 10f64.powf(2.0 / 3.0 * 0.8),
        "energy balance {:.2e} -> {:.2e}: not falling with the tolerance",
        a.energy_balance_error_rel,
        b.energy_balance_error_rel
    );
    // the same bounces at both tolerances
    assert_eq!(a.events, b.events);
}

/// An implicit run takes fewer than a fifth of the steps an explicit method needs.
fn assert_far_below_explicit(m: &hoop::run::rigid::RigidSummary, explicit_steps: f64) {
    assert!(
        (m.steps as f64) < 0.2 * explicit_steps,
        "{} steps vs explicit {explicit_steps:.0}",
        m.steps
    );
}

#[test]
fn stiff_taut_tethers_take_steps_far_beyond_the_explicit_limit() {
    // k = 1e4 k0 with the baseline damping, starting taut at the tether length: once the
    // tether mode (ω = √(3k/(m/2))) has decayed, the steps grow to dt_max; an explicit
    // method stays below dt = 2/ω for the whole run
    let p = problem(
        "separate-baseline",
        &[
            "tethers.stiffness=1000.0",
            "coil[1].center=[0.0, 0.0, 6.0]",
            "solver.t_end=400",
            "solver.steady_hold=1e9",
        ],
    );
    let m = simulate(&p).unwrap();
    assert_eq!(m.status, Status::Finished, "{:?}", m.message);
    let omega: f64 = (3.0 * 1000.0 / (10.2 / 2.0_f64)).sqrt();
    let explicit_steps = m.t_end_s / (2.0 / omega);
    eprintln!(
        "stiff tethers: {} steps vs explicit {explicit_steps:.0}, energy {:.1e}, stretch {:.2e} m",
        m.steps,
        m.energy_balance_error_rel,
        m.final_state.separation_m - 6.0
    );
    assert_far_below_explicit(&m, explicit_steps);
    assert!(
        m.energy_balance_error_rel < 1e-3,
        "energy balance {:.2e}",
        m.energy_balance_error_rel
    );
    // equilibrium: 3k (L − L_t) = F, a stretch of F/3k ≈ 7 µm
    assert!((m.final_state.separation_m - 6.0) > 0.0 && (m.final_state.separation_m - 6.0) < 2e-5);
}

#[test]
fn stiff_hinge_spring_is_stable_and_energy_consistent() {
    let p = problem(
        "unfold-baseline",
        &[
            "hinge.stiffness=1000.0",
            "hinge.damping=0.0",
            "solver.t_end=600",
            "solver.steady_hold=1e9",
        ],
    );
    let m = simulate(&p).unwrap();
    assert_eq!(m.status, Status::Finished, "{:?}", m.message);
    let i_h = p.system.bodies[1].inertia_hinge;
    // relative mode of two panels: ω = √(2κ/I)
    let omega = (2.0 * 1000.0 / i_h).sqrt();
    let explicit_steps = m.t_end_s / (2.0 / omega);
    eprintln!(
        "stiff hinge: {} steps vs explicit {explicit_steps:.0}, energy {:.1e}, angle {:?} deg",
        m.steps, m.energy_balance_error_rel, m.final_state.hinge_angle_deg
    );
    assert!(
        m.energy_balance_error_rel < 1e-3,
        "energy balance {:.2e}",
        m.energy_balance_error_rel
    );
    // the spring holds the panels near θ0 = 45°: the static deflection is Q/κ ≈ 4e-3 deg
    let a = m.final_state.hinge_angle_deg.unwrap();
    assert!((a - 45.0).abs() < 0.1, "angle {a}");
    // undamped, the relative mode rings at ~1e4 times the tolerance for the whole run, and the
    // error control resolves it; overdamped (β = 100 β0, ζ ≈ 1.8), it dies within seconds and
    // the steps grow far beyond the explicit limit 2/ω
    let p = problem(
        "unfold-baseline",
        &[
            "hinge.stiffness=1000.0",
            "hinge.damping=6000.0",
            "solver.t_end=600",
            "solver.steady_hold=1e9",
            "solver.dt_max=50",
        ],
    );
    let d = simulate(&p).unwrap();
    assert_eq!(d.status, Status::Finished, "{:?}", d.message);
    eprintln!(
        "stiff overdamped hinge: {} steps vs explicit {explicit_steps:.0}, energy {:.1e}, \
         angle {:?} deg",
        d.steps, d.energy_balance_error_rel, d.final_state.hinge_angle_deg
    );
    assert_far_below_explicit(&d, explicit_steps);
    assert!(d.energy_balance_error_rel < 1e-3);
    // the static deflection δ = Q/κ > 0; released from θ0 the undamped panels swing between
    // θ0 and θ0 + 2δ
    let delta = d.final_state.hinge_angle_deg.unwrap() - 45.0;
    assert!(delta > 0.0 && delta < 0.01, "deflection {delta} deg");
    assert!(
        a - 45.0 < 2.0 * delta + 1e-6,
        "undamped {a} deg vs δ = {delta} deg"
    );
}

#[test]
fn the_dipole_couple_is_part_of_the_hinge_torque() {
    // PHYSICS.md §4: at 45° the couple m × B is ~5% of the hinge torque; Biot-Savart agrees
    // with the dipole model that includes it, not with the seed's force-moment-only form
    // with the arm at 50 m the coils are 77 R apart and the dipole model is exact to ~1e-4
    let torque = |law: &str| {
        let p = problem(
            "unfold-baseline",
            &[&format!("force_law={law}"), "hinge.arm=50.0"],
        );
        let a = p.state0.accel[1];
        a * p.system.bodies[1].inertia_hinge
    };
    let (bs, dp, seed) = (
        torque("biot-savart"),
        torque("dipole"),
        torque("dipole-seed"),
    );
    // θ_init = θ_0: the spring is relaxed, all the torque is magnetic
    let couple = (dp - seed) / dp;
    assert!(
        couple.abs() > 0.02 && couple.abs() < 0.1,
        "couple share {couple}"
    );
    assert!(
        ((bs - dp) / dp).abs() < 0.05 * couple.abs(),
        "BS {bs} vs dipole {dp} vs seed form {seed}"
    );
}

#[test]
fn rigid_and_stiff_flexible_coils_follow_the_same_trajectory() {
    // Same physics through both paths: a coil repelled by a fixed coil 3 R away, once as a
    // rigid 6-DoF body (run_rigid) and once as the flexible Expand model with inextensible
    // segments and stiff bending, the fixed coil entering as an external source
    let n = 32;
    let lam = 10.2 / std::f64::consts::PI; // kg/m: about 10 kg per coil
    let sets = [
        format!("coil.nodes={n}"),
        format!("coil.linear_density={lam}"),
        "coil.mass=1.0".into(), // replaced below by the polygon's own mass
        "coil[0].motion=\"fixed\"".into(),
        "coil[1].center=[0.0, 0.0, 1.5]".into(),
        "solver.t_end=2.0".into(),
        "solver.tolerance=1e-9".into(),
        "solver.dt_max=0.01".into(),
    ];
    let path = Path::new("<test>");
    let mut scen = Scenario::from_toml_with(preset("free-baseline").unwrap(), path, &sets).unwrap();
    for c in scen.coil.iter_mut() {
        c.mass = None; // (linear_density + payload) × perimeter, as the flexible coil
    }
    let rigid = build(&scen, path).unwrap();
    let m = simulate(&rigid).unwrap();
    assert_eq!(m.status, Status::Finished, "{:?}", m.message);
    let z_rigid = m.final_state.separation_m;

    // the flexible coil: coil 1 of the same scenario as an Expand model
    let mut flex = scen.clone();
    flex.mode = hoop::scenario::Mode::Expand;
    let fixed = flex.coil.remove(0);
    flex.coil[0].bending_stiffness = 10.0;
    flex.coil[0].shape_damping = 0.0;
    flex.coil[0].damping = 0.0;
    flex.solver.tolerance = Some(1e-5);
    let mut prob = hoop::scenario::build::build_expand(&flex, path).unwrap();
    let fixed_coil = Scenario {
        coil: vec![fixed],
        ..Scenario::default()
    }
    .build_coils(path)
    .unwrap()
    .remove(0);
    prob.add_fixed_coil(&fixed_coil).unwrap();
    let mut ws = hoop::integrate::flexible::Workspace::default();
    let mut st = prob.initial_state().unwrap();
    while st.t < 2.0 - 1e-12 {
        st.dt = st.dt.min(2.0 - st.t);
        prob.model.step(&mut st, &mut ws).unwrap();
    }
    let mass: f64 = prob.model.mech.mass.iter().sum();
    let c: Vec3 =
        st.x.iter()
            .zip(&prob.model.mech.mass)
            .map(|(x, m)| Vec3::from(*x) * *m)
            .sum::<Vec3>()
            / mass;
    let z_flex = c.norm();
    let (d_rigid, d_flex) = (z_rigid - 1.5, z_flex - 1.5);
    eprintln!("displacement rigid {d_rigid:.6e} m vs flexible {d_flex:.6e} m");
    assert!(d_rigid > 1e-3, "the coil must move: {d_rigid} m");
    assert!(
        ((d_flex - d_rigid) / d_rigid).abs() < 1e-4,
        "displacement rigid {d_rigid:.6e} m vs flexible {d_flex:.6e} m"
    );
}

#[test]
fn deployment_time_converges_with_the_tolerance() {
    // seed criterion ε = 2e-6; the crossing is interpolated within the step, so the time is
    // not quantised by the step size (steps grow ~2x per decade of tolerance, second order)
    let t = |tol: &str| {
        let m = simulate(&problem(
            "separate-baseline",
            &[&format!("solver.tolerance={tol}")],
        ))
        .unwrap();
        assert!(m.steady);
        (m.deployment_time_s.unwrap(), m.steps)
    };
    let (a, na) = t("1e-7");
    let (m, _) = t("1e-8");
    let (b, nb) = t("1e-9");
    eprintln!("deployment time {a} s, {m} s, {b} s at tolerance 1e-7, 1e-8, 1e-9");
    // converging: the 1e-8 run is much closer to the 1e-9 one than the 1e-7 run is, and even
    // that is far inside the seed's precision ("about 90 s")
    assert!((m - b).abs() < (a - b).abs() / 3.0, "{a} s, {m} s, {b} s");
    assert!(((a - b) / b).abs() < 5e-3, "{a} s vs {b} s");
    assert!(nb > 3 * na, "steps {na} -> {nb}");
    // seed Figure 19 region: tens of seconds, not hundreds
    assert!(a > 30.0 && a < 200.0, "{a}");
}
