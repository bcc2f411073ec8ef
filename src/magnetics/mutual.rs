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
    let parts: Vec<(Vec3, Vec3, Vec3)> = (0..n)
        .into_par_iter()
        .map(|j| {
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
        })
        .collect();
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
