//! The self-force vanishes near, not at, inflection points (seed §3.4.6 says "at"): only the local
//! curvature part vanishes there. On the peanut and the asymmetric shape the offset between
//! inflections and force zeros is converged in N and shrinks as the wire radius falls; the
//! zeros agree with an independent brute-force integral over the smooth curve.
use hoop::geometry::folds;
use hoop::geometry::Polyline;
use hoop::magnetics::self_force::{normal_force_density, self_force, SelfForceParams};
use hoop::studies::validate::inflection_offset_of;
use std::f64::consts::PI;

fn offset(shape: &str, n: usize, r_over_a: f64) -> f64 {
    let nodes = match shape {
        "peanut" => folds::peanut(PI, n, 0.35).unwrap(),
        _ => folds::asymmetric(PI, n).unwrap(),
    };
    inflection_offset_of(&nodes, 0.5 / r_over_a).unwrap()
}

#[test]
fn offset_is_converged_in_n_and_shrinks_with_wire_radius() {
    for shape in ["peanut", "asymmetric"] {
        let mut prev = f64::INFINITY;
        for ra in [500.0, 5000.0, 50000.0] {
            let o1 = offset(shape, 512, ra);
            let o2 = offset(shape, 1024, ra);
            assert!(
                (o1 - o2).abs() < 0.01 * o2,
                "{shape} R/a={ra}: {o1} vs {o2}"
            );
            assert!(
                o2 < prev,
                "{shape}: offset does not shrink with a: {o2} >= {prev}"
            );
            assert!(
                o2 > 1e-3,
                "{shape}: the non-local part must move the zeros ({o2} m)"
            );
            prev = o2;
        }
    }
}

#[test]
fn thick_winding_loses_force_zeros_on_the_asymmetric_shape() {
    // R/a = 50: the non-local push outweighs the weak concavity; two inflections have no zero
    let o = offset("asymmetric", 512, 50.0);
    assert!(o > 0.5, "{o}");
}

/// Normal self-force per unit length (per A², without μ0/4π) at parameter `phi0` of the smooth
/// peanut r = 1 + 0.35 cos 2φ (scaled by `k`), by brute force over `m` points of the exact curve.
fn brute_force_normal(phi0: f64, k: f64, cut: f64, m: usize) -> f64 {
    let pt = |p: f64| {
        let r = 1.0 + 0.35 * (2.0 * p).cos();
        let dr = -0.7 * (2.0 * p).sin();
        (
            k * r * p.cos(),
            k * r * p.sin(),
            k * (dr * p.cos() - r * p.sin()),
            k * (dr * p.sin() + r * p.cos()),
        )
    };
    let (x0, y0, dx0, dy0) = pt(phi0);
    let sp0 = dx0.hypot(dy0);
    let dphi = 2.0 * PI / m as f64;
    // arc length from phi0 by cumulative sum (midpoint), both directions via the periodic sum
    let mut bz = 0.0;
    let mut s = 0.0;
    let mut prev_sp = sp0;
    let mut arcs = Vec::with_capacity(m);
    for i in 1..m {
        let p = phi0 + i as f64 * dphi;
        let (_, _, dx, dy) = pt(p);
        let sp = dx.hypot(dy);
        s += 0.5 * (sp + prev_sp) * dphi;
        prev_sp = sp;
        arcs.push((p, s));
    }
    let perim = s + 0.5 * (prev_sp + sp0) * dphi;
    for (p, s) in arcs {
        if s.min(perim - s) <= cut {
            continue;
        }
        let (x, y, dx, dy) = pt(p);
        let (ux, uy) = (x0 - x, y0 - y);
        let d = ux.hypot(uy);
        bz += (dx * uy - dy * ux) / (d * d * d) * dphi;
    }
    // force t x B_z ẑ = (t_y, -t_x) B_z: along the outward normal of a ccw loop
    let _ = sp0;
    bz
}

#[test]
fn force_zeros_agree_with_brute_force_integral() {
    let n = 1024;
    let r_over_a = 500.0;
    let nodes = folds::peanut(PI, n, 0.35).unwrap();
    let c = Polyline::new(nodes).unwrap();
    let p = SelfForceParams::new(1.0, 0.5 / r_over_a);
    let f = self_force(&c, &p);
    let fnorm = normal_force_density(&c, &f);
    let s = c.arc_length();
    let zeros = hoop::geometry::sign_changes(&fnorm, &s);
    assert_eq!(zeros.len(), 4);
    // perimeter of the unit peanut, to scale it to length pi
    let m = 400_000;
    let unit_perim: f64 = (0..m)
        .map(|i| {
            let q = 2.0 * PI * (i as f64 + 0.5) / m as f64;
            let r = 1.0 + 0.35 * (2.0 * q).cos();
            let dr = -0.7 * (2.0 * q).sin();
            r.hypot(dr) * 2.0 * PI / m as f64
        })
        .sum();
    let k = PI / unit_perim;
    let cut = p.cutoff_m();
    // brute-force normal force at the hoop zero, and one wire-length-scale either side
    for z in &zeros {
        let r = c.node(z.node);
        let phi0 = r.y.atan2(r.x);
        // refine phi of the zero location by the node's phi plus the fractional arc
        let frac = (z.s - s[z.node]) / (s[z.node + 1] - s[z.node]);
        let r1 = c.node(z.node + 1);
        let phi1 = r1.y.atan2(r1.x);
        let mut dphi = phi1 - phi0;
        if dphi > PI {
            dphi -= 2.0 * PI;
        }
        if dphi < -PI {
            dphi += 2.0 * PI;
        }
        let phz = phi0 + frac * dphi;
        let step = 4e-3; // rad, about 2 mm of arc
        let fz = brute_force_normal(phz, k, cut, 200_000);
        let fa = brute_force_normal(phz - step, k, cut, 200_000);
        let fb = brute_force_normal(phz + step, k, cut, 200_000);
        // the brute-force normal force changes sign within +-2 mm of hoop's zero
        assert!(fa * fb < 0.0, "no sign change around s = {}", z.s);
        assert!(
            fz.abs() < fa.abs().max(fb.abs()),
            "hoop zero at s = {} not bracketed",
            z.s
        );
    }
}
