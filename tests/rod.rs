//! The discrete elastic rod (issue 18, item 1) in `hoop modes`: the ring's vibrations against
//! the classical closed forms and Michell's instability, with the current off.
//!
//! For an inextensible ring of radius R and mass per length ρ, naturally curved (wound on the
//! circle, so stress-free there), in-plane stiffness `EI₁`, out-of-plane `EI₂`, torsion `GJ`,
//! rotary inertia neglected (Love, *Treatise*, §§ 293-294; the rod's angles are condensed
//! statically in `hoop modes`):
//! - in plane, `ω_n² = (EI₁/ρR⁴) n²(n²−1)²/(n²+1)`;
//! - out of plane, `ω_n² = (EI₂/ρR⁴) n²(n²−1)²/(n² + EI₂/GJ)`.
//!
//! Michell (1889; Goriely 2006): a naturally straight isotropic ring twisted by a total angle
//! `Θ` is stable while `Θ < 2π√3 EI/GJ`; past it the lowest `ω²` changes sign.
use hoop::scenario::{CoilSpec, Scenario};
use hoop::studies::modes::{deployed_circle, modes, modes_from, ModeKind, ModesReport};
use std::path::Path;

mod common;

use common::{find, per_ei};

/// [`common::ring_problem`] with the rod and the current off.
fn problem(nodes: usize, edit: impl FnOnce(&mut CoilSpec)) -> hoop::scenario::build::ExpandProblem {
    common::ring_problem(nodes, |c| {
        c.current = 0.0;
        c.rod = true;
        edit(c)
    })
}

fn report(p: &hoop::scenario::build::ExpandProblem, count: usize) -> ModesReport {
    let x = deployed_circle(&p.model.mech).expect("circle");
    modes(&p.model, &x, 0.0, count).expect("modes")
}

#[test]
fn a_naturally_curved_anisotropic_ring_rings_as_love_s_ring() {
    let ei = 4.5e-3;
    let (ei2, gj) = (3.0 * ei, 0.8 * ei);
    let p = problem(256, |c| {
        c.bending_stiffness = ei;
        c.bending_stiffness_out = Some(ei2);
        c.torsional_stiffness = Some(gj);
        c.natural_radius = Some(c.radius);
    });
    let rep = report(&p, 12);
    assert!(rep.residual_rel < 1e-9, "residual {}", rep.residual_rel);
    let s = per_ei(&p);
    for n in 2..=4usize {
        let nf = n as f64;
        let base = nf * nf * (nf * nf - 1.0).powi(2);
        let inp = s * ei * base / (nf * nf + 1.0);
        let oop = s * ei2 * base / (nf * nf + ei2 / gj);
        for (kind, want) in [(ModeKind::InPlane, inp), (ModeKind::OutOfPlane, oop)] {
            let m = find(&rep, kind, n);
            let err = (m.eigenvalue_rad2_s2 / want).sqrt() - 1.0;
            eprintln!(
                "{kind:?} n={n}: ω² {:.6e} closed form {want:.6e}, ω error {err:.2e}, twist {:?} rad/m",
                m.eigenvalue_rad2_s2, m.twist_rad_per_m
            );
            // discretisation O((n/N)²), about 1e-3 at n = 4; the issue asks 1%
            assert!(err.abs() < 0.01, "{kind:?} n={n}: ω error {err:e}");
            let twist = m.twist_rad_per_m.expect("the rod reports its twist");
            // out of plane the section turns with the slope, `β ~ (n²/R) w`; in plane by
            // symmetry not at all
            match kind {
                ModeKind::OutOfPlane => assert!(twist > 0.5, "twist {twist}"),
                ModeKind::InPlane => assert!(twist < 1e-6, "twist {twist}"),
            }
        }
    }
}

#[test]
fn the_isotropic_straight_rod_without_torsion_rings_as_the_string() {
    // `EI₂ = EI₁`, no natural curvature, `GJ = 0`: the angles carry no energy, and the rod's
    // `2EI tan²(φ/2)/ℓ̄` is the string's `EI(1 − cos φ)/ℓ̄` to O(φ⁴). Both against the string's
    // closed forms (tests/modes.rs): in plane as above, out of plane `(EI/ρR⁴) n²(n²−1)`; and
    // the two discretisations approach each other as N⁻²
    let gap = |nodes: usize| -> f64 {
        let p = problem(nodes, |c| c.torsional_stiffness = Some(0.0));
        let rod = report(&p, 12);
        let string = report(&problem(nodes, |c| c.rod = false), 12);
        let lam = p.model.mech.ei * per_ei(&p);
        let mut worst: f64 = 0.0;
        for n in 2..=4usize {
            let nf = n as f64;
            let inp = lam * nf * nf * (nf * nf - 1.0).powi(2) / (nf * nf + 1.0);
            let oop = lam * nf * nf * (nf * nf - 1.0);
            for (kind, want) in [(ModeKind::InPlane, inp), (ModeKind::OutOfPlane, oop)] {
                let (a, b) = (find(&rod, kind, n), find(&string, kind, n));
                let err = (a.eigenvalue_rad2_s2 / want).sqrt() - 1.0;
                assert!(
                    err.abs() < 0.01,
                    "{kind:?} n={n} at N={nodes}: ω error {err:e}"
                );
                worst = worst.max((a.eigenvalue_rad2_s2 / b.eigenvalue_rad2_s2 - 1.0).abs());
            }
        }
        assert!(string.modes[0].twist_rad_per_m.is_none());
        worst
    };
    let (g128, g256) = (gap(128), gap(256));
    eprintln!("largest ω² gap rod/string: {g128:.3e} at N = 128, {g256:.3e} at 256");
    assert!(
        (3.0..5.0).contains(&(g128 / g256)),
        "gap {g128:e} -> {g256:e}: not O(N⁻²)"
    );
}

#[test]
fn michell_s_twisted_ring_buckles_at_its_critical_twist() {
    // one turn of twist, Θ = 2π: critical at GJ = √3 EI
    let ei = 4.5e-3;
    let gj_c = 3f64.sqrt() * ei;
    let lowest = |f: f64| {
        let p = problem(128, |c| {
            c.bending_stiffness = ei;
            c.twist_turns = 1;
            c.torsional_stiffness = Some(f * gj_c);
        });
        report(&p, 2).modes[0].eigenvalue_rad2_s2
    };
    let (below, above) = (lowest(0.98), lowest(1.02));
    eprintln!("lowest ω² at 0.98 and 1.02 of the critical GJ: {below:e}, {above:e}");
    assert!(below > 0.0 && above < 0.0, "{below} {above}");
    // untwisted, the same ring is stable at any GJ
    let p = problem(128, |c| c.torsional_stiffness = Some(10.0 * gj_c));
    assert!(report(&p, 2).modes[0].eigenvalue_rad2_s2 > 0.0);
}

#[test]
fn the_rod_keys_are_checked() {
    let mut spec = CoilSpec {
        bending_stiffness_out: Some(1.0),
        ..CoilSpec::default()
    };
    let mut s = Scenario {
        coil: vec![spec.clone()],
        ..Scenario::default()
    };
    let e = hoop::scenario::build::build_expand(&s, Path::new("f.toml"))
        .err()
        .expect("refused")
        .to_string();
    assert!(
        e.contains("bending_stiffness_out") && e.contains("rod = true"),
        "{e}"
    );
    spec.rod = true;
    spec.bending_stiffness_out = Some(-1.0);
    s.coil = vec![spec.clone()];
    let e = hoop::scenario::build::build_expand(&s, Path::new("f.toml"))
        .err()
        .expect("refused")
        .to_string();
    assert!(e.contains("bending_stiffness_out"), "{e}");
}

#[test]
fn the_ring_down_of_the_rod_ring_matches_love_and_hoop_modes() {
    // the time integration of the rod (twist quasi-static) against the closed form, with the
    // mode of `hoop modes` only shaping the start: the naturally curved ring, undamped,
    // current off, out of plane n = 2 and in plane n = 2
    let ei = 4.5e-3;
    let (ei2, gj) = (3.0 * ei, 0.8 * ei);
    let p = problem(128, |c| {
        c.bending_stiffness = ei;
        c.bending_stiffness_out = Some(ei2);
        c.torsional_stiffness = Some(gj);
        c.natural_radius = Some(c.radius);
    });
    let x = deployed_circle(&p.model.mech).expect("circle");
    let rep = modes(&p.model, &x, 0.0, 8).expect("modes");
    let s = per_ei(&p);
    for (kind, want) in [
        (ModeKind::OutOfPlane, s * ei2 * 36.0 / (4.0 + ei2 / gj)),
        (ModeKind::InPlane, s * ei * 36.0 / 5.0),
    ] {
        let m = find(&rep, kind, 2);
        let w = want.sqrt();
        let (got, _) = common::ring_down(&p, &x, &m.shape, w, 2.0);
        let (err, vs_modes) = (got / w - 1.0, got / m.eigenvalue_rad2_s2.sqrt() - 1.0);
        eprintln!("ring-down {kind:?} n=2: {got:.6} rad/s, Love {w:.6} ({err:.2e}), modes ({vs_modes:.2e})");
        // the time step (400 a period) and the amplitude (1e-4 R) give O(1e-5); N = 128 O(1e-3)
        assert!(err.abs() < 0.01, "{kind:?}: ring-down {got}, Love {w}");
        assert!(
            vs_modes.abs() < 1e-3,
            "{kind:?}: ring-down {got} vs hoop modes"
        );
    }
}

#[test]
fn a_tape_wound_the_easy_way_opens_from_the_half_fold_with_its_books_balanced() {
    // EI₂ = 1600 EI₁ (4 mm × 0.1 mm tape), wound on the deployed circle, the README job's half
    // fold at 256 nodes (the tips' 12.7 mm bends resolved): the first 0.2 s, the fastest part
    // of the opening
    let mut s = hoop::scenario::presets::default_scenario();
    let c = &mut s.coil[0];
    c.nodes = 256;
    c.rod = true;
    c.bending_stiffness_out = Some(1600.0 * c.bending_stiffness);
    c.natural_radius = Some(c.radius);
    s.solver.t_end = Some(0.2);
    let (dir, out) = common::run_full(&s);
    let sum: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("summary.json")).expect("summary"),
    )
    .expect("json");
    let bal = sum["energy_balance_error_rel"].as_f64().expect("balance");
    eprintln!("{:?}: energy balance {bal:e}", out.status);
    // the solver's target: a step's energy error within 5e-4 of what it exchanges
    assert!(bal < 1e-3, "energy balance {bal}");
    let ts = std::fs::read_to_string(dir.path().join("timeseries.csv")).expect("ts");
    let head: Vec<&str> = ts.lines().next().expect("header").split(',').collect();
    let last: Vec<f64> = ts
        .lines()
        .last()
        .expect("row")
        .split(',')
        .map(|v| v.parse().expect("number"))
        .collect();
    let col = |name: &str| last[head.iter().position(|h| *h == name).expect(name)];
    // opening fast (the string's circularity at 0.2 s is 0.73), momentum kept to round-off
    assert!(
        col("circularity") > 0.6,
        "circularity {}",
        col("circularity")
    );
    for k in ["momentum_x_kg_m_s", "angular_momentum_z_kg_m2_s"] {
        assert!(col(k).abs() < 1e-12, "{k} {}", col(k));
    }
    // the material frames stay unit and normal to their segments
    let ck: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("checkpoint.json")).expect("checkpoint"),
    )
    .expect("json");
    let st = &ck["state"];
    let (x, f) = (
        st["x"].as_array().expect("x"),
        st["frame"].as_array().expect("frame"),
    );
    let v = |a: &serde_json::Value| -> hoop::Vec3 {
        let a = a.as_array().expect("3");
        hoop::Vec3::new(
            a[0].as_f64().unwrap_or(f64::NAN),
            a[1].as_f64().unwrap_or(f64::NAN),
            a[2].as_f64().unwrap_or(f64::NAN),
        )
    };
    assert_eq!(f.len(), x.len());
    for j in 0..x.len() {
        let t = (v(&x[(j + 1) % x.len()]) - v(&x[j])).normalize();
        let m1 = v(&f[j]);
        assert!(
            (m1.norm() - 1.0).abs() < 1e-12 && m1.dot(&t).abs() < 1e-9,
            "frame {j}"
        );
    }
}

/// A tape-like section: `EI₁ = ei` (N m²), `EI₂ = 3 EI₁`, `GJ = 0.8 EI₁`.
fn tape_stiffness(c: &mut CoilSpec, ei: f64) {
    c.bending_stiffness = ei;
    c.bending_stiffness_out = Some(3.0 * ei);
    c.torsional_stiffness = Some(0.8 * ei);
}

#[test]
fn the_twist_viscosity_damps_the_out_of_plane_ring_down_as_hoop_modes_predicts() {
    // no other damping: the in-plane modes carry no twist and ring on; the out-of-plane n = 2
    // decays at the rate `hoop modes` gives from `Σ (c_t/ℓ̄)(dm/dε)²` along the mode. The twist
    // relaxes at GJ/c_t = 72/s, 40 times the mode's ω, so the quasi-static twist of the modes
    // holds to O((ω c_t/GJ)²) = 6e-4
    let ei = 4.5e-3;
    let p = problem(128, |c| {
        tape_stiffness(c, ei);
        c.natural_radius = Some(c.radius);
        c.twist_viscosity = 5e-5;
    });
    let x = deployed_circle(&p.model.mech).expect("circle");
    let rep = modes(&p.model, &x, 0.0, 8).expect("modes");
    let inp = find(&rep, ModeKind::InPlane, 2);
    assert!(
        inp.decay_rate_1_s < 1e-12,
        "in plane decays at {}",
        inp.decay_rate_1_s
    );
    let m = find(&rep, ModeKind::OutOfPlane, 2);
    let w = m.eigenvalue_rad2_s2.sqrt();
    let (got_w, got_decay) = common::ring_down(&p, &x, &m.shape, w, 4.0);
    eprintln!(
        "out of plane n=2: ω {got_w:.6} (modes {w:.6}), decay {got_decay:.5e} /s (modes {:.5e})",
        m.decay_rate_1_s
    );
    assert!((got_w / w - 1.0).abs() < 1e-3);
    assert!(
        (got_decay / m.decay_rate_1_s - 1.0).abs() < 0.05,
        "decay {got_decay} against {}",
        m.decay_rate_1_s
    );
}

#[test]
fn the_twist_viscosity_carries_the_tape_through_its_twist_snap() {
    // EI₂ = 10 EI₁ on the half fold: quasi-static, the twist equilibrium the angles follow
    // vanishes at t = 0.037 s and the step size collapses; a twist viscosity turns the jump
    // into a dissipative flow, booked as a loss
    let mut s = hoop::scenario::presets::default_scenario();
    let c = &mut s.coil[0];
    c.nodes = 256;
    c.rod = true;
    c.bending_stiffness_out = Some(10.0 * c.bending_stiffness);
    c.natural_radius = Some(c.radius);
    c.twist_viscosity = 1e-5;
    s.solver.t_end = Some(0.06);
    let (dir, _) = common::run_full(&s);
    let sum: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("summary.json")).expect("summary"),
    )
    .expect("json");
    let bal = sum["energy_balance_error_rel"].as_f64().expect("balance");
    eprintln!("energy balance {bal:e}");
    assert!(bal < 1e-3, "energy balance {bal}");
}

#[test]
fn the_rod_coil_s_modes_at_its_current_agree_with_a_ring_down() {
    // the deployed default coil as a tape wound the easy way (EI₂ = 10 EI₁, wound on its
    // circle), undamped, at its current (9000 A effective): the magnetic stiffness, the rod's
    // and the tensions' together, against the nonlinear run's ring-down (the issue asks 2%)
    let mut s = hoop::scenario::presets::default_scenario();
    let c = &mut s.coil[0];
    c.damping = 0.0;
    c.shape_damping = 0.0;
    c.rod = true;
    c.bending_stiffness_out = Some(10.0 * c.bending_stiffness);
    c.natural_radius = Some(c.radius);
    let p = hoop::scenario::build::build_expand(&s, Path::new("<test>")).expect("build");
    let x = deployed_circle(&p.model.mech).expect("circle");
    let i = hoop::studies::modes::final_current(&p.model);
    let rep = modes(&p.model, &x, i, 8).expect("modes");
    for kind in [ModeKind::InPlane, ModeKind::OutOfPlane] {
        let m = find(&rep, kind, 2);
        let w = m.eigenvalue_rad2_s2.sqrt();
        let (got, _) = common::ring_down(&p, &x, &m.shape, w, 3.0);
        let err = got / w - 1.0;
        eprintln!("{i} A {kind:?} n=2: modes {w:.6} rad/s, ring-down {got:.6} ({err:.2e})");
        // the midpoint rule's period error (ωh)²/24 = 1e-5 at 400 steps a period
        assert!(
            err.abs() < 2e-3,
            "{kind:?}: modes {w}, ring-down {got} ({err:e})"
        );
    }
}

#[test]
fn a_ring_bent_the_hard_way_deflects_by_the_stiffness_ratio_less() {
    // two opposite radial point loads P pulling a ring apart along a diameter: its diameter
    // grows by (π/4 − 2/π) P R³/EI (thin-ring beam theory, Roark Table 9.2 case 1). The static
    // response is the complete modal sum `u = Σ_k (φ_k·f / ω_k²) φ_k` of `hoop modes`
    // (mass-normalised shapes on the constrained, rigid-free motions; the load is
    // self-equilibrated). The tape wound the easy way (in-plane EI₁ = 4.5e-3 N m²) against the
    // same tape with its width in the coil's plane (in-plane stiffness EI₂ = 1600 EI₁)
    let ei_easy = 4.5e-3;
    let ei_hard = 1600.0 * ei_easy;
    let growth = |in_plane: f64, out_of_plane: f64| -> (f64, f64) {
        let p = problem(128, |c| {
            c.bending_stiffness = in_plane;
            c.bending_stiffness_out = Some(out_of_plane);
            c.natural_radius = Some(c.radius);
        });
        let x = deployed_circle(&p.model.mech).expect("circle");
        let n = x.len();
        let all = modes(&p.model, &x, 0.0, 3 * n).expect("modes");
        let c: hoop::Vec3 = x.iter().sum::<hoop::Vec3>() / n as f64;
        let (a, b) = (0, n / 2);
        let load = 1e-3; // N
        let mut f = vec![hoop::Vec3::zeros(); n];
        f[a] = (x[a] - c).normalize() * load;
        f[b] = (x[b] - c).normalize() * load;
        let mut u = vec![hoop::Vec3::zeros(); n];
        for m in &all.modes {
            let q: f64 = (0..n).map(|i| m.shape[i].dot(&f[i])).sum::<f64>() / m.eigenvalue_rad2_s2;
            for (ui, si) in u.iter_mut().zip(&m.shape) {
                *ui += si * q;
            }
        }
        let grow = (u[b] - u[a]).dot(&(x[b] - x[a]).normalize());
        let r = all.radius_m;
        (
            grow,
            (std::f64::consts::FRAC_PI_4 - 2.0 / std::f64::consts::PI) * load * r.powi(3),
        )
    };
    let (easy, per_ei) = growth(ei_easy, ei_hard);
    let (hard, _) = growth(ei_hard, ei_easy);
    let (want_easy, want_hard) = (per_ei / ei_easy, per_ei / ei_hard);
    eprintln!(
        "diameter growth: easy way {easy:.6e} m (beam theory {want_easy:.6e}), hard way \
         {hard:.6e} m ({want_hard:.6e}); ratio {:.2}",
        easy / hard
    );
    // a point load on a 128-gon: O((2π/N)²) = 2.4e-3
    assert!(
        (easy / want_easy - 1.0).abs() < 0.01,
        "easy way {easy} vs {want_easy}"
    );
    assert!(
        (hard / want_hard - 1.0).abs() < 0.01,
        "hard way {hard} vs {want_hard}"
    );
    assert!(
        (easy / hard / 1600.0 - 1.0).abs() < 1e-3,
        "ratio {}",
        easy / hard
    );
}

#[test]
fn modes_from_a_state_s_frames_keep_its_twist() {
    // a naturally straight tape (EI₂ = 3 EI₁) bent into the circle has two twist equilibria:
    // wound the easy way (the frames relaxed from the shape, m₁ in the plane) and the hard way
    // (m₁ along the axis, a state a run can leave: `hoop modes --from`). In plane the ring
    // sees EI₁ or EI₂, so its in-plane ω² differ by EI₂/EI₁ = 3 (the in-plane modes do not
    // twist, and a straight ring's bending prestress does not change them: ∫δκ ds = 0)
    let ei = 4.5e-3;
    let p = problem(64, |c| tape_stiffness(c, ei));
    let x = deployed_circle(&p.model.mech).expect("circle");
    let easy = modes(&p.model, &x, 0.0, 16).expect("modes");
    let hard_frames = hoop::mechanics::rod::Frames::carried(&x, vec![hoop::Vec3::z(); x.len()]);
    let hard = modes_from(&p.model, &x, Some(&hard_frames), 0.0, 16, &mut |_, _| {})
        .expect("modes from the frames");
    for n in 2..=3usize {
        let (a, b) = (
            find(&easy, ModeKind::InPlane, n),
            find(&hard, ModeKind::InPlane, n),
        );
        let ratio = b.eigenvalue_rad2_s2 / a.eigenvalue_rad2_s2;
        eprintln!(
            "in plane n = {n}: ω² {:.6e} easy, {:.6e} hard, ratio {ratio:.9}",
            a.eigenvalue_rad2_s2, b.eigenvalue_rad2_s2
        );
        assert!((ratio / 3.0 - 1.0).abs() < 1e-6, "n = {n}: ratio {ratio}");
    }
}
