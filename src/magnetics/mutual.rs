//! Fields of coils at points, and the force and torque of one coil on another (seed §3.1.1).
//!
//! The force on the target coil is `F = I_t ∮ dl × B_s`, evaluated by Gauss-Legendre quadrature
//! (order selectable) along each straight target segment, with `B_s` the exact sum of the source
//! coil's segment fields ([`super::kernel`]). Node forces are the hat-function (virtual-work)
//! distribution, so they reduce exactly to the total force and to the torque about any point.

use super::kernel::{gauss_legendre_01, SegmentSoA};
use crate::geometry::Polyline;
use crate::{Vec3, MU0};
use rayon::prelude::*;

/// Field (T) at `p` of a coil carrying effective current `current_a` (A).
pub fn field_at(source: &Polyline, current_a: f64, p: Vec3) -> Vec3 {
    let soa = SegmentSoA::new(source.nodes(), 0.0);
    soa.field_sum(0..soa.len(), p) * (MU0 / (4.0 * std::f64::consts::PI) * current_a)
}

/// Result of a coil-on-coil force evaluation.
#[derive(Debug, Clone)]
pub struct MutualForce {
    /// Force on each target node (N).
    pub node_force: Vec<Vec3>,
    /// Total force on the target (N).
    pub force: Vec3,
    /// Torque on the target about the requested point (N m).
    pub torque: Vec3,
}

/// Force on `target` (effective current `i_target`, A) from `source` (`i_source`, A), with
/// `order` Gauss points per target segment; torque about `about` (m).
pub fn mutual_force(
    target: &Polyline,
    i_target: f64,
    source: &Polyline,
    i_source: f64,
    order: usize,
    about: Vec3,
) -> MutualForce {
    let soa = SegmentSoA::new(source.nodes(), 0.0);
    let (gx, gw) = gauss_legendre_01(order);
    let scale = MU0 / (4.0 * std::f64::consts::PI) * i_target * i_source;
    let n = target.len();
    let part = |j: usize| {
        let a = target.node(j);
        let e = target.edge(j);
        let (mut f0, mut f1, mut tq) = (Vec3::zeros(), Vec3::zeros(), Vec3::zeros());
        for (&t, &w) in gx.iter().zip(&gw) {
            let p = a + e * t;
            let df = e.cross(&soa.field_sum(0..soa.len(), p)) * (scale * w);
            f0 += df * (1.0 - t);
            f1 += df * t;
            tq += (p - about).cross(&df);
        }
        (f0, f1, tq)
    };
    // small coils (the rigid modes' 17 nodes) are faster on one thread
    let parts: Vec<(Vec3, Vec3, Vec3)> = if n * soa.len() * order < 20_000 {
        (0..n).map(part).collect()
    } else {
        (0..n).into_par_iter().map(part).collect()
    };
    let mut node_force = vec![Vec3::zeros(); n];
    let mut torque = Vec3::zeros();
    for (j, (f0, f1, tq)) in parts.iter().enumerate() {
        node_force[j] += f0;
        node_force[(j + 1) % n] += f1;
        torque += tq;
    }
    let force = node_force.iter().sum();
    MutualForce {
        node_force,
        force,
        torque,
    }
}

/// Mutual inductance (H) of two closed polylines, Neumann's formula
/// `M = μ0/4π ∮∮ dl_t · dl_s / |r|`, with the inner integral over each straight source segment
/// exact, `∫ dl/|p − x| = ln((r_a + r_b + L)/(r_a + r_b − L))`, and `order` Gauss points per
/// target segment (the same quadrature as [`mutual_force`], whose force is `I_t I_s ∇M`).
pub fn mutual_inductance(target: &Polyline, source: &Polyline, order: usize) -> f64 {
    let (gx, gw) = gauss_legendre_01(order);
    let ns = source.len();
    let mut m = 0.0;
    for j in 0..target.len() {
        let a = target.node(j);
        let e = target.edge(j);
        for (&t, &w) in gx.iter().zip(&gw) {
            let p = a + e * t;
            for k in 0..ns {
                let sa = source.node(k);
                let d = source.edge(k);
                let l = d.norm();
                let ra = (p - sa).norm();
                let rb = (p - sa - d).norm();
                let sum = ra + rb;
                // ra + rb − L = ((ra + rb)² − L²)/(ra + rb + L), without cancellation
                let den = ((sum - l) * (sum + l)).max(f64::MIN_POSITIVE) / (sum + l);
                m += w * e.dot(&d) / l * ((sum + l) / den).ln();
            }
        }
    }
    MU0 / (4.0 * std::f64::consts::PI) * m
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::folds;
    use crate::magnetics::exact::coaxial_mutual_inductance;

    fn ring(r: f64, z: f64, n: usize) -> Polyline {
        let x: Vec<Vec3> = folds::circle(r, n)
            .unwrap()
            .into_iter()
            .map(|p| p + Vec3::new(0.0, 0.0, z))
            .collect();
        Polyline::new(x).unwrap()
    }

    #[test]
    fn neumann_matches_maxwell_for_coaxial_rings() {
        // polygon error O(1/N²) against the exact circle value
        for d in [0.1, 0.5, 2.0] {
            let m = mutual_inductance(&ring(0.5, 0.0, 400), &ring(0.4, d, 400), 4);
            let exact = coaxial_mutual_inductance(0.5, 0.4, d);
            assert!(
                ((m - exact) / exact).abs() < 1e-4,
                "d = {d}: {m} vs {exact}"
            );
        }
    }

    #[test]
    fn force_is_the_gradient_of_the_mutual_inductance() {
        let (a, i1, i2) = (ring(0.5, 0.0, 17), 9000.0, -9000.0);
        let d = 3.0;
        let h = 1e-4;
        let mp = mutual_inductance(&ring(0.5, d + h, 17), &a, 4);
        let mm = mutual_inductance(&ring(0.5, d - h, 17), &a, 4);
        let f = mutual_force(&ring(0.5, d, 17), i2, &a, i1, 4, Vec3::zeros()).force;
        let fd = i1 * i2 * (mp - mm) / (2.0 * h);
        assert!(((f.z - fd) / fd).abs() < 1e-6, "{} vs {fd}", f.z);
    }
}
