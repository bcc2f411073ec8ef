//! `hoop modes` (issue 18, item 5): the small vibrations of a flexible coil about its deployed
//! circle, against closed forms with the current off and against the ring-down of the full
//! nonlinear time integration with the current on.
//!
//! Closed forms for an inextensible ring of radius R, mass per length ρ, bending stiffness EI
//! (`λ = EI/ρR⁴`):
//! - in plane, `ω_n² = λ n²(n²−1)²/(n²+1)` (the classical ring; naturally straight or wound on
//!   the circle alike, since `∫κ ds = 2π` for every closed plane curve);
//! - out of plane, naturally straight string (no twist; the link stays 0 and the writhe is of
//!   second order): `ω_n² = λ n²(n²−1)`. The second variation of `½EI∫κ² ds − σ(L − L₀)` with
//!   the multiplier `σ = dE/dL = −EI/2R²` along `w = ε cos nφ ẑ` is `½πEIε²R⁻³ n²(n²−1)`, the
//!   kinetic energy `½πρRε̇²`;
//! - out of plane, wound on the circle (`U = ½EI∫(|κ| − 1/R)²`): `|κ|` changes only at second
//!   order, so `ω_n = 0` (the string has no stiffness out of plane; the rod of item 1 brings it).
use common::ring_down;
use hoop::scenario::Scenario;
use hoop::studies::modes::{deployed_circle, final_current, modes, ModeKind};
use std::path::Path;

use common::{find, ring_problem as problem};

/// `λ = EI/ρR⁴` (1/s²) of the coil, `R = P/2π`.
fn lambda(p: &hoop::scenario::build::ExpandProblem) -> f64 {
    p.model.mech.ei * common::per_ei(p)
}

#[test]
fn ring_modes_with_the_current_off_match_the_closed_forms() {
    let p = problem(256, |_| {});
    let x = deployed_circle(&p.model.mech).expect("circle");
    let rep = modes(&p.model, &x, 0.0, 12).expect("modes");
    let lam = lambda(&p);
    assert!(
        rep.residual_rel < 1e-9,
        "circle not an equilibrium: {}",
        rep.residual_rel
    );
    for n in 2..=4usize {
        let nf = n as f64;
        let inp = lam * nf * nf * (nf * nf - 1.0).powi(2) / (nf * nf + 1.0);
        let oop = lam * nf * nf * (nf * nf - 1.0);
        for (kind, want) in [(ModeKind::InPlane, inp), (ModeKind::OutOfPlane, oop)] {
            let m = find(&rep, kind, n);
            let err = (m.eigenvalue_rad2_s2 / want).sqrt() - 1.0;
            eprintln!(
                "{kind:?} n={n}: ω² {:.6e} closed form {want:.6e}, ω error {err:.2e}",
                m.eigenvalue_rad2_s2
            );
            // discretisation O((n/N)²): 1e-3 at n = 4, N = 256; the issue asks 1%
            assert!(err.abs() < 0.01, "{kind:?} n={n}: ω error {err:e}");
            assert!(
                m.wavenumber_share > 0.99,
                "{kind:?} n={n}: not a pure harmonic"
            );
        }
    }
    // every mode comes in a degenerate pair (cos nφ, sin nφ)
    for pair in rep.modes.chunks(2) {
        let (a, b) = (pair[0].eigenvalue_rad2_s2, pair[1].eigenvalue_rad2_s2);
        assert!((a - b).abs() < 1e-6 * a.abs(), "pair split: {a} {b}");
    }
}

#[test]
fn the_ring_down_of_the_ring_with_the_current_off_matches_the_closed_forms() {
    // the time history alone against the closed forms (no `hoop modes` number in the
    // comparison: the mode only shapes the start), N = 256, undamped
    let p = problem(256, |c| c.current = 0.0);
    let x = deployed_circle(&p.model.mech).expect("circle");
    let rep = modes(&p.model, &x, 0.0, 12).expect("modes");
    let lam = lambda(&p);
    for n in 2..=4usize {
        let nf = n as f64;
        let inp = lam * nf * nf * (nf * nf - 1.0).powi(2) / (nf * nf + 1.0);
        let oop = lam * nf * nf * (nf * nf - 1.0);
        for (kind, want) in [(ModeKind::InPlane, inp), (ModeKind::OutOfPlane, oop)] {
            let w = want.sqrt();
            let (got, _) = ring_down(&p, &x, &find(&rep, kind, n).shape, w, 2.0);
            let err = got / w - 1.0;
            eprintln!("ring-down {kind:?} n={n}: {got:.6} rad/s, closed form {w:.6} ({err:.2e})");
            assert!(
                err.abs() < 0.01,
                "{kind:?} n={n}: ring-down {got}, closed form {w}"
            );
        }
    }
}

#[test]
fn a_ring_wound_on_its_circle_has_no_out_of_plane_stiffness_without_current() {
    // wound on exactly the deployed circle (R = P/2π), so that |κ| = 1/R_n there
    let r = {
        let p = problem(128, |_| {});
        p.model.mech.rest.iter().sum::<f64>() / (2.0 * std::f64::consts::PI)
    };
    let p = problem(128, |c| c.natural_radius = Some(r));
    let x = deployed_circle(&p.model.mech).expect("circle");
    let rep = modes(&p.model, &x, 0.0, 3 * 128).expect("modes");
    let lam = lambda(&p);
    let in2 = find(&rep, ModeKind::InPlane, 2).eigenvalue_rad2_s2;
    let want = lam * 36.0 / 5.0;
    assert!(
        (in2 / want).sqrt() - 1.0 < 0.01,
        "in-plane n=2 {in2} against {want}"
    );
    let oop: Vec<f64> = rep
        .modes
        .iter()
        .filter(|m| m.kind == ModeKind::OutOfPlane)
        .map(|m| m.eigenvalue_rad2_s2)
        .collect();
    // all N − 3 out-of-plane modes (the rigid tilts and the normal translation removed)
    assert_eq!(oop.len(), 128 - 3);
    // what is left is the discrete turning angles' mismatch with ℓ̄_i/R_n, O((π/N)²)
    let tol = 2.0 * (std::f64::consts::PI / 128.0).powi(2) * want;
    for w2 in oop {
        assert!(w2.abs() < tol, "out-of-plane ω² {w2} (in-plane n=2 {want})");
    }
}

#[test]
fn the_modes_agree_with_the_ring_down_of_a_perturbed_run() {
    // the deployed default coil (the README job's: 128 nodes, its segments those of the half
    // fold), undamped, at its current (9000 A effective) and with the current off
    for current in [true, false] {
        let mut s = hoop::scenario::presets::default_scenario();
        s.coil[0].damping = 0.0;
        s.coil[0].shape_damping = 0.0;
        if !current {
            s.coil[0].current = 0.0;
        }
        let p = hoop::scenario::build::build_expand(&s, Path::new("<test>")).expect("build");
        let x = deployed_circle(&p.model.mech).expect("circle");
        let i = final_current(&p.model);
        let rep = modes(&p.model, &x, i, 8).expect("modes");
        for kind in [ModeKind::InPlane, ModeKind::OutOfPlane] {
            let m = find(&rep, kind, 2);
            let w = m.eigenvalue_rad2_s2.sqrt();
            let (got, _) = ring_down(&p, &x, &m.shape, w, 3.0);
            let err = got / w - 1.0;
            eprintln!(
                "current {i} A {kind:?} n=2: modes {w:.6} rad/s, ring-down {got:.6} ({err:.2e})"
            );
            // the midpoint rule's period error (ωh)²/24 = 1e-5 at 400 steps a period; the
            // amplitude's nonlinearity O(1e-8); the issue asks 2%
            assert!(
                err.abs() < 2e-3,
                "current {current} {kind:?} n=2: modes {w} rad/s, ring-down {got} ({err:e})"
            );
        }
    }
}

#[test]
fn the_modal_damping_is_the_decay_rate_of_a_damped_ring_down() {
    // the deployed default coil with its default damping (bending viscosity 2e-4 N m² s, shape
    // damping 4/s) at its current: the in-plane n = 2 mode decays at 2.036/s, the bending
    // viscosity adding 0.036/s; out of plane it adds 5e-5/s (it sees |κ|, which such a mode
    // changes only at second order)
    let s = hoop::scenario::presets::default_scenario();
    let p = hoop::scenario::build::build_expand(&s, Path::new("<test>")).expect("build");
    let x = deployed_circle(&p.model.mech).expect("circle");
    let rep = modes(&p.model, &x, final_current(&p.model), 4).expect("modes");
    for kind in [ModeKind::InPlane, ModeKind::OutOfPlane] {
        let m = find(&rep, kind, 2);
        let w = m.eigenvalue_rad2_s2.sqrt();
        let (wd, decay) = ring_down(&p, &x, &m.shape, w, 4.0);
        let want_wd = w * (1.0 - m.damping_ratio.powi(2)).sqrt();
        eprintln!(
            "{kind:?} n=2: decay {decay:.5}/s against {:.5}/s, ω_d {wd:.6} against {want_wd:.6} rad/s",
            m.decay_rate_1_s
        );
        // peaks sampled at 400 steps a period (1e-4); the midpoint rule's damping error
        // O((ωh)²); the 2% for ring-down comparisons
        assert!(
            (decay / m.decay_rate_1_s - 1.0).abs() < 0.02,
            "{kind:?}: decay {decay}"
        );
        assert!((wd / want_wd - 1.0).abs() < 2e-3, "{kind:?}: ω_d {wd}");
    }
}

#[test]
fn an_elastic_coil_rings_as_the_inextensible_one_and_a_fold_is_refused() {
    // the default tape (EA = 3.6e6 N) stretches by T/EA = 1.5e-5 at 9000 A: its modes are the
    // inextensible coil's to O(1e-5); its axial stiffness is condensed, not in the eigenproblem
    for current in [0.0, 1.0] {
        let stiff = hoop::scenario::presets::default_scenario();
        let mut soft = stiff.clone();
        soft.coil[0].inextensible = false;
        let build = |s: &Scenario| {
            let p = hoop::scenario::build::build_expand(s, Path::new("<test>")).expect("build");
            let i = current * final_current(&p.model);
            let x = hoop::studies::modes::equilibrium_circle(&p.model, i).expect("circle");
            modes(&p.model, &x, i, 8).expect("modes")
        };
        let (a, b) = (build(&stiff), build(&soft));
        assert_eq!(a.dofs, b.dofs);
        for (ma, mb) in a.modes.iter().zip(&b.modes) {
            let err = (mb.eigenvalue_rad2_s2 / ma.eigenvalue_rad2_s2).sqrt() - 1.0;
            assert!(
                err.abs() < 1e-4,
                "current {current}: {} vs {}",
                ma.frequency_hz,
                mb.frequency_hz
            );
            assert_eq!(ma.kind, mb.kind);
        }
        for pair in b.modes.chunks(2) {
            let (x, y) = (pair[0].eigenvalue_rad2_s2, pair[1].eigenvalue_rad2_s2);
            assert!((x - y).abs() < 1e-6 * x, "pair split: {x} {y}");
        }
    }
    // the stowed half fold is no equilibrium
    let p = hoop::scenario::build::build_expand(
        &hoop::scenario::presets::default_scenario(),
        Path::new("<test>"),
    )
    .expect("build");
    let err = modes(&p.model, &p.x0, final_current(&p.model), 4).expect_err("a fold");
    assert!(err.to_string().contains("not an equilibrium"), "{err}");
}

mod common;

#[test]
fn hoop_modes_writes_its_tables_and_refuses_bad_input() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    let (code, out, err) = common::hoop(
        &["modes", "--count", "4", "--currents", "0,1", "--out", "m"],
        d,
    );
    assert_eq!(code, 0, "{out}{err}");
    assert!(
        out.contains("in-plane") && out.contains("out-of-plane"),
        "{out}"
    );
    let csv = std::fs::read_to_string(d.join("m/modes.csv")).expect("modes.csv");
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(rows.len(), 1 + 2 * 4, "{csv}");
    assert!(rows[0].starts_with("current_fraction,current_a,mode,frequency_hz"));
    // the current stiffens the ring: each mode's frequency rises from 0 to the full current
    let f = |r: &str| -> f64 { r.split(',').nth(3).expect("col").parse().expect("number") };
    for k in 1..=4 {
        assert!(
            f(rows[4 + k]) > 5.0 * f(rows[k]),
            "{} vs {}",
            rows[4 + k],
            rows[k]
        );
    }
    for name in ["modes.json", "shapes.npy", "modes.pvd", "mode_2_4.vtp"] {
        assert!(d.join("m").join(name).exists(), "{name}");
    }
    let npy = std::fs::metadata(d.join("m/shapes.npy"))
        .expect("npy")
        .len();
    assert_eq!(
        npy,
        128 + 8 * 128 * 3 * 8,
        "shapes.npy: 8 modes x 128 nodes x 3"
    );
    for (args, needle) in [
        (vec!["modes", "--count", "0"], "--count"),
        (vec!["modes", "--currents=-1"], "--currents"),
        (vec!["modes", "--currents", "nan"], "--currents"),
        (
            vec!["modes", "--preset", "separate-baseline"],
            "flexible coil",
        ),
        (vec!["modes", "--from", "nowhere"], "nowhere"),
        (vec!["modes", "--set", "coil.nodes=8192"], "GiB"),
    ] {
        let (code, _, err) = common::hoop(&args, d);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}
