//! `hoop validate`: every model against an exact or independent result.
//!
//! Cases: seed Table 4 (dipole vs Biot-Savart, seed §3.4.2), coaxial force vs Maxwell's
//! elliptic-integral formula, the on-axis loop field (seed §3.1.1), ring hoop tension vs node
//! count for cutoff and legacy neighbour exclusion, the energy-consistent discrete inductance and
//! its gradient (the Expand self-force), and the offset between inflection points
//! and force zeros (seed §3.4.6) as the wire radius varies, and the ring's vibration modes
//! (`hoop modes`) against their closed forms.

use crate::geometry::{folds, Polyline};
use crate::magnetics::{dipole, exact, mutual, self_force};
use crate::studies::report::inflection_offset;
use crate::{Vec3, MU0};
use serde::Serialize;

/// One row of the validation table.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    /// Group of the case (e.g. `table4`).
    pub group: String,
    /// Case description.
    pub case: String,
    /// The value hoop computes.
    pub computed: f64,
    /// The reference value.
    pub reference: f64,
    /// `|computed − reference| / |reference|` (or the absolute difference, see `note`).
    pub rel_error: f64,
    /// Tolerance the row is judged by.
    pub tolerance: f64,
    /// Whether the row passes.
    pub pass: bool,
    /// What the numbers are.
    pub note: String,
}

/// The row of a case that could not be computed: failed, its reason in the note.
fn failed(group: &str, case: String, tol: f64, e: &crate::error::HoopError) -> Row {
    Row {
        group: group.into(),
        case,
        computed: f64::NAN,
        reference: f64::NAN,
        rel_error: f64::INFINITY,
        tolerance: tol,
        pass: false,
        note: format!("failed: {e}"),
    }
}

fn row(group: &str, case: String, computed: f64, reference: f64, tol: f64, note: &str) -> Row {
    let rel = ((computed - reference) / reference).abs();
    Row {
        group: group.into(),
        case,
        computed,
        reference,
        rel_error: rel,
        tolerance: tol,
        pass: rel <= tol,
        note: note.into(),
    }
}

/// Nodes of a circle of radius `r` in the plane z = `z`, counter-clockwise about +z.
pub fn circle_nodes(r: f64, n: usize, z: f64) -> Vec<Vec3> {
    (0..n)
        .map(|i| {
            let t = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
            Vec3::new(r * t.cos(), r * t.sin(), z)
        })
        .collect()
}

fn circle(r: f64, n: usize, z: f64) -> Polyline {
    Polyline::new(circle_nodes(r, n, z)).expect("circle nodes are valid")
}

/// Axial force (N) on a coaxial loop of radius `r2` at height `d` from a loop of radius `r1`
/// at the origin, both `n` nodes, Biot-Savart with `order` Gauss points, currents `i1`, `i2`.
pub fn coaxial_biot_savart(r1: f64, r2: f64, d: f64, n: usize, i1: f64, i2: f64) -> f64 {
    let a = circle(r1, n, 0.0);
    let b = circle(r2, n, d);
    mutual::mutual_force(&b, i2, &a, i1, 3, Vec3::zeros())
        .force
        .z
}

/// Seed Table 4: distance in coil radii and the seed's dipole error (%).
pub const SEED_TABLE4: [(f64, f64); 7] = [
    (1.0, 87.4),
    (5.021, 16.5),
    (10.05, 4.7),
    (15.07, 2.2),
    (15.98, 2.0),
    (16.98, 1.8),
    (20.0, 1.3),
];

/// Seed Table 4 rows: the dipole error `(F_dip − F_BS)/F_dip` in percent for coils of 1 m and
/// 0.98 m diameter, with `n` nodes per coil, beside the seed's value (pass within 0.3 points).
pub fn table4(n: usize) -> Vec<Row> {
    let (r1, r2, i) = (0.5, 0.49, 9000.0);
    SEED_TABLE4
        .iter()
        .map(|&(dr, seed)| {
            let d = dr * r1;
            let fbs = coaxial_biot_savart(r1, r2, d, n, i, i);
            let m1 = dipole::dipole_moment(i, Vec3::new(0.0, 0.0, std::f64::consts::PI * r1 * r1));
            let m2 = dipole::dipole_moment(i, Vec3::new(0.0, 0.0, std::f64::consts::PI * r2 * r2));
            let fd = dipole::dipole_force(m1, m2, Vec3::new(0.0, 0.0, d)).z;
            let err = 100.0 * (fd - fbs) / fd;
            let mut r = row(
                "table4",
                format!("d = {dr} R, N = {n}"),
                err,
                seed,
                0.0,
                "dipole error (F_dip - F_BS)/F_dip in %; pass within 0.3 points of the seed",
            );
            r.rel_error = (err - seed).abs();
            r.tolerance = 0.3;
            r.pass = r.rel_error <= 0.3;
            r
        })
        .collect()
}

/// Coaxial loops R = 0.5 m and 0.49 m: Biot-Savart vs the elliptic-integral force.
pub fn coaxial(n: usize, distances: &[f64]) -> Vec<Row> {
    distances
        .iter()
        .map(|&d| {
            let fbs = coaxial_biot_savart(0.5, 0.49, d, n, 1.0, 1.0);
            let fex = exact::coaxial_force(0.5, 0.49, d, 1.0, 1.0);
            row(
                "coaxial",
                format!("d = {d} m, N = {n}"),
                fbs,
                fex,
                1e-5,
                "axial force per A^2 (N/A^2) vs Maxwell's elliptic-integral formula",
            )
        })
        .collect()
}

/// Field on the axis of a loop vs `μ0 I R² / (2 (R² + x²)^{3/2})`.
pub fn on_axis(n: usize) -> Vec<Row> {
    let c = circle(0.5, n, 0.0);
    [0.0, 0.25, 1.0, 5.0]
        .iter()
        .map(|&x| {
            let b = mutual::field_at(&c, 9000.0, Vec3::new(0.0, 0.0, x)).z;
            // the inscribed polygon's field: reference for the circle, tolerance O(1/N²)
            let r = exact::loop_on_axis_field(0.5, 9000.0, x);
            row(
                "on-axis",
                format!("x = {x} m, N = {n}"),
                b,
                r,
                2.0 * (std::f64::consts::PI / n as f64).powi(2),
                "axial field (T); polygon vs circle differs at O((pi/N)^2)",
            )
        })
        .collect()
}

/// Mean hoop tension of a ring of radius 0.5 m (I = 1 A) for `r_over_a` and `n` nodes.
pub fn ring_tension(r_over_a: f64, n: usize, exclusion: self_force::Exclusion) -> f64 {
    let r = 0.5;
    let c = circle(r, n, 0.0);
    let mut p = self_force::SelfForceParams::new(1.0, r / r_over_a);
    p.exclusion = exclusion;
    let f = self_force::self_force(&c, &p);
    self_force::mean_tension(&c, &f)
}

/// Ring hoop tension rows vs `μ0 I²/4π (ln(8R/a) − 3/4)`.
pub fn hoop_tension(ratios: &[f64], nodes: &[usize]) -> Vec<Row> {
    let mut rows = Vec::new();
    for &ra in ratios {
        let t_ex = exact::ring_hoop_tension(0.5, 0.5 / ra, 1.0);
        for &n in nodes {
            let t = ring_tension(ra, n, self_force::Exclusion::Cutoff);
            rows.push(row(
                "hoop-cutoff",
                format!("R/a = {ra}, N = {n}"),
                t,
                t_ex,
                5e-3,
                "cutoff exclusion: mean tension (N at 1 A) vs mu0 I^2/4pi (ln(8R/a) - 3/4)",
            ));
        }
        let legacy: Vec<f64> = nodes
            .iter()
            .map(|&n| ring_tension(ra, n, self_force::Exclusion::Neighbours(1)))
            .collect();
        for (&n, &t) in nodes.iter().zip(&legacy) {
            let mut r = row(
                "hoop-neighbours",
                format!("R/a = {ra}, N = {n}"),
                t,
                t_ex,
                f64::INFINITY,
                "legacy neighbours:1 exclusion (for comparison; not expected to match)",
            );
            r.pass = true;
            rows.push(r);
        }
        let (lo, hi) = legacy
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &t| {
                (a.min(t), b.max(t))
            });
        let mut r = row(
            "hoop-neighbours",
            format!("R/a = {ra}, drift over N = {}..{}", nodes[0], nodes[nodes.len() - 1]),
            (hi - lo) / t_ex,
            0.1,
            0.0,
            "spread of the legacy tension over the N range / exact; must exceed 10% (it does not converge)",
        );
        r.rel_error = r.computed;
        r.pass = r.computed > 0.1;
        rows.push(r);
    }
    rows
}

/// The energy-consistent model ([`crate::magnetics::consistent`]) on a ring of radius 0.5 m:
/// `L_h` vs `μ0 R (ln(8R/a) − 7/4)` and the tension `(I²/2)(dL_h/dR)/2π` from its gradient vs
/// the hoop tension, and the gradient against central differences of `L_h` on a folded strip.
pub fn consistent(ratios: &[f64], nodes: &[usize]) -> Vec<Row> {
    use crate::magnetics::consistent::inductance_gradient;
    let mut rows = Vec::new();
    let note_l = "consistent model: discrete inductance L_h (H) vs mu0 R (ln(8R/a) - 7/4)";
    let note_t =
        "consistent model: tension (N at 1 A) from the gradient of L_h vs the hoop tension";
    for &ra in ratios {
        let a = 0.5 / ra;
        for &n in nodes {
            let x = circle_nodes(0.5, n, 0.0);
            let (l, g) = inductance_gradient(&x, a);
            let fr: f64 = g
                .iter()
                .zip(&x)
                .map(|(g, r)| 0.5 * g.dot(&r.normalize()))
                .sum();
            let case = format!("R/a = {ra}, N = {n}");
            let l_ex = exact::ring_self_inductance(0.5, a);
            rows.push(row("consistent-ring", case.clone(), l, l_ex, 2e-3, note_l));
            let t_ex = exact::ring_hoop_tension(0.5, a, 1.0);
            let t = fr / (2.0 * std::f64::consts::PI);
            rows.push(row("consistent-ring", case, t, t_ex, 2e-3, note_t));
        }
    }
    // gradient vs central differences, the largest component error over all nodes
    if let Ok(mut x) = folds::half_fold(1.0, 0.02, 48) {
        for (k, p) in x.iter_mut().enumerate() {
            p.z += 0.003 * (k as f64 * 0.7).sin();
        }
        let a = 0.004;
        let (_, g) = inductance_gradient(&x, a);
        let gmax = g.iter().map(|g| g.norm()).fold(0.0, f64::max);
        let eps = 1e-6;
        let mut worst: f64 = 0.0;
        for k in 0..x.len() {
            for c in 0..3 {
                let (mut xp, mut xm) = (x.clone(), x.clone());
                xp[k][c] += eps;
                xm[k][c] -= eps;
                let fd =
                    (inductance_gradient(&xp, a).0 - inductance_gradient(&xm, a).0) / (2.0 * eps);
                worst = worst.max((fd - g[k][c]).abs() / gmax);
            }
        }
        let mut r = row(
            "consistent-gradient",
            "half fold of 1 m wire, 48 nodes, perturbed".into(),
            worst,
            0.0,
            1e-7,
            "max |dL_h/dx - central difference| / max |dL_h/dx| (absolute)",
        );
        r.rel_error = worst;
        r.pass = worst <= 1e-7;
        rows.push(r);
    }
    rows
}

/// Offset between inflection points and zeros of the normal self-force (m) for a planar shape.
pub fn inflection_offset_of(nodes: &[Vec3], wire_radius: f64) -> Option<f64> {
    let c = Polyline::new(nodes.to_vec()).ok()?;
    let p = self_force::SelfForceParams::new(1.0, wire_radius);
    let f = self_force::self_force(&c, &p);
    let s = c.arc_length();
    let fnorm = self_force::normal_force_density(&c, &f);
    let zeros: Vec<f64> = crate::geometry::sign_changes(&fnorm, &s)
        .iter()
        .map(|z| z.s)
        .collect();
    let infl: Vec<f64> = c.inflections().iter().map(|z| z.s).collect();
    inflection_offset(&infl, &zeros, s[c.len()])
}

/// Inflection-offset rows: for each shape and R/a, the offset at `n` and `2n` nodes
/// (pass when the two agree within 2% or 1e-4 of the perimeter: converged in N).
pub fn inflections(ratios: &[f64], n: usize) -> Vec<Row> {
    let mut rows = Vec::new();
    let len = std::f64::consts::PI;
    for shape in ["peanut", "asymmetric"] {
        for &ra in ratios {
            let a = 0.5 / ra;
            let gen = |n: usize| match shape {
                "peanut" => folds::peanut(len, n, 0.35),
                _ => folds::asymmetric(len, n),
            };
            let (Ok(c1), Ok(c2)) = (gen(n), gen(2 * n)) else {
                continue;
            };
            let o1 = inflection_offset_of(&c1, a).unwrap_or(f64::NAN);
            let o2 = inflection_offset_of(&c2, a).unwrap_or(f64::NAN);
            let mut r = row(
                "inflection",
                format!("{shape}, R/a = {ra}, N = {}", 2 * n),
                o2,
                o1,
                0.02,
                "max |s_inflection - s_force_zero| (m) at 2N vs N: converged in N",
            );
            let tol_abs = 1e-4 * len;
            r.pass = (o2 - o1).abs() <= (0.02 * o1.abs()).max(tol_abs);
            rows.push(r);
        }
    }
    rows
}

/// Dipole far field of a loop vs Biot-Savart at 20 radii on and off axis (relative O((R/r)²)).
pub fn dipole_far_field(n: usize) -> Vec<Row> {
    let c = circle(0.5, n, 0.0);
    let m = dipole::dipole_moment(9000.0, c.area_vector());
    [
        Vec3::new(0.0, 0.0, 10.0),
        Vec3::new(10.0, 0.0, 0.0),
        Vec3::new(6.0, 0.0, 8.0),
    ]
    .iter()
    .map(|&p| {
        let b = mutual::field_at(&c, 9000.0, p);
        let bd = dipole::dipole_field(m, p);
        let mut r = row(
            "dipole-field",
            format!("r = ({}, {}, {}) m, N = {n}", p.x, p.y, p.z),
            b.norm(),
            bd.norm(),
            0.0,
            "|B| Biot-Savart vs point dipole of the polygon's area; O((R/r)^2) = 2.5e-3 apart",
        );
        r.rel_error = (b - bd).norm() / bd.norm();
        r.tolerance = 3.0 * (0.5f64 / p.norm()).powi(2);
        r.pass = r.rel_error <= r.tolerance;
        r
    })
    .collect()
}

/// The full validation table. `quick` uses smaller node counts (for tests).
pub fn run_all(quick: bool) -> Vec<Row> {
    let mut rows = Vec::new();
    let n4 = if quick { 360 } else { 1000 };
    rows.extend(table4(n4));
    let nc = 2000;
    rows.extend(coaxial(nc, &[0.05, 0.1, 0.3, 1.0, 3.0, 10.0]));
    rows.extend(on_axis(if quick { 256 } else { 2000 }));
    rows.extend(dipole_far_field(256));
    let nodes: &[usize] = if quick {
        &[64, 256, 1024]
    } else {
        &[64, 128, 256, 512, 1024, 2048, 4096]
    };
    rows.extend(hoop_tension(&[50.0, 500.0, 5000.0], nodes));
    rows.extend(consistent(&[50.0, 500.0, 5000.0], nodes));
    rows.extend(inflections(
        &[50.0, 500.0, 5000.0],
        if quick { 256 } else { 512 },
    ));
    rows.extend(ring_modes(if quick { 128 } else { 256 }));
    rows.extend(rod_modes(if quick { 64 } else { 128 }));
    let _ = MU0;
    rows
}

/// Ring modes with the current off (`hoop modes`, [`crate::studies::modes`]): the default
/// coil as an `n`-node circle, the n = 2 and 3 angular frequencies in plane,
/// `ω² = λ n²(n²−1)²/(n²+1)`, and out of plane (naturally straight string),
/// `ω² = λ n²(n²−1)`, `λ = EI/ρR⁴`, `R = P/2π`. Tolerance 1% (the discretisation error is
/// O((n/N)²)).
pub fn ring_modes(n: usize) -> Vec<Row> {
    use crate::scenario::{CoilSpec, Scenario, Shape};
    use crate::studies::modes::{deployed_circle, modes, ModeKind};
    let scen = Scenario {
        coil: vec![CoilSpec {
            shape: Some(Shape::Circle),
            nodes: n,
            current: 0.0,
            ..CoilSpec::default()
        }],
        ..Scenario::default()
    };
    let rows = || -> crate::error::Result<Vec<Row>> {
        let prob = crate::scenario::build::build_expand(&scen, std::path::Path::new("<validate>"))?;
        let mech = &prob.model.mech;
        let rep = modes(&prob.model, &deployed_circle(mech)?, 0.0, 16)?;
        let p: f64 = mech.rest.iter().sum();
        let r = p / (2.0 * std::f64::consts::PI);
        let lam = mech.ei / (mech.mass.iter().sum::<f64>() / p * r.powi(4));
        let mut out = Vec::new();
        for (kind, label) in [
            (ModeKind::InPlane, "in plane"),
            (ModeKind::OutOfPlane, "out of plane"),
        ] {
            for h in [2usize, 3] {
                let hf = h as f64;
                let want = match kind {
                    ModeKind::InPlane => hf * hf * (hf * hf - 1.0).powi(2) / (hf * hf + 1.0),
                    ModeKind::OutOfPlane => hf * hf * (hf * hf - 1.0),
                } * lam;
                let got = rep
                    .modes
                    .iter()
                    .find(|m| m.kind == kind && m.wavenumber == h)
                    .map_or(f64::NAN, |m| m.eigenvalue_rad2_s2);
                out.push(row(
                    "ring_modes",
                    format!("ring N={n}, current off, {label} n={h}"),
                    got.max(0.0).sqrt(),
                    want.sqrt(),
                    0.01,
                    "angular frequency (rad/s) of `hoop modes` vs the closed form",
                ));
            }
        }
        Ok(out)
    };
    rows().unwrap_or_else(|e| {
        vec![failed(
            "ring_modes",
            format!("ring N={n}, current off"),
            0.01,
            &e,
        )]
    })
}

/// The discrete elastic rod in `hoop modes` ([`crate::mechanics::rod`]), current off, an
/// `n`-node circle of the default coil:
/// - wound on its circle, `EI₂ = 4 EI₁`, default `GJ`: the out-of-plane n = 2 and 3 against
///   Love's `ω² = (EI₂/ρR⁴) n²(n²−1)²/(n² + EI₂/GJ)` (1%);
/// - naturally straight, isotropic, one turn of twist: Michell's critical `GJ = √3 EI`, where the
///   lowest `ω²` changes sign, interpolated between 0.98 and 1.02 of it (2%).
pub fn rod_modes(n: usize) -> Vec<Row> {
    use crate::scenario::{CoilSpec, Scenario, Shape};
    use crate::studies::modes::{deployed_circle, modes, ModeKind};
    let build = |edit: &dyn Fn(&mut CoilSpec)| -> crate::error::Result<_> {
        let mut c = CoilSpec {
            shape: Some(Shape::Circle),
            nodes: n,
            current: 0.0,
            rod: true,
            ..CoilSpec::default()
        };
        edit(&mut c);
        let scen = Scenario {
            coil: vec![c],
            ..Scenario::default()
        };
        crate::scenario::build::build_expand(&scen, std::path::Path::new("<validate>"))
    };
    let rows = || -> crate::error::Result<Vec<Row>> {
        let ei = CoilSpec::default().bending_stiffness;
        let prob = build(&|c| {
            c.natural_radius = Some(c.radius);
            c.bending_stiffness_out = Some(4.0 * ei);
        })?;
        let mech = &prob.model.mech;
        let rod = mech
            .rod
            .as_ref()
            .map_or((f64::NAN, f64::NAN), |r| (r.ei_out, r.gj));
        let rep = modes(&prob.model, &deployed_circle(mech)?, 0.0, 8)?;
        let p: f64 = mech.rest.iter().sum();
        let r = p / (2.0 * std::f64::consts::PI);
        let per_ei = 1.0 / (mech.mass.iter().sum::<f64>() / p * r.powi(4));
        let mut out = Vec::new();
        for h in [2usize, 3] {
            let hf = h as f64;
            let want =
                per_ei * rod.0 * hf * hf * (hf * hf - 1.0).powi(2) / (hf * hf + rod.0 / rod.1);
            let got = rep
                .modes
                .iter()
                .find(|m| m.kind == ModeKind::OutOfPlane && m.wavenumber == h)
                .map_or(f64::NAN, |m| m.eigenvalue_rad2_s2);
            out.push(row(
                "rod_modes",
                format!("wound rod N={n}, EI2=4EI1, out of plane n={h}"),
                got.max(0.0).sqrt(),
                want.sqrt(),
                0.01,
                "angular frequency (rad/s) of `hoop modes` vs Love's ring",
            ));
        }
        let gj_c = 3f64.sqrt() * ei;
        let lowest = |f: f64| -> crate::error::Result<f64> {
            let prob = build(&|c| {
                c.twist_turns = 1;
                c.torsional_stiffness = Some(f * gj_c);
            })?;
            let rep = modes(&prob.model, &deployed_circle(&prob.model.mech)?, 0.0, 1)?;
            Ok(rep.modes.first().map_or(f64::NAN, |m| m.eigenvalue_rad2_s2))
        };
        let (a, b) = (lowest(0.98)?, lowest(1.02)?);
        let crossing = 0.98 + 0.04 * a / (a - b);
        out.push(row(
            "rod_modes",
            format!("Michell ring N={n}, critical GJ/(sqrt3 EI)"),
            crossing,
            1.0,
            0.02,
            "where the lowest ω² changes sign (one turn of twist, naturally straight)",
        ));
        Ok(out)
    };
    rows().unwrap_or_else(|e| {
        vec![failed(
            "rod_modes",
            format!("rod ring N={n}, current off"),
            0.01,
            &e,
        )]
    })
}
