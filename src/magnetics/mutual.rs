//! Fields of coils at points, and the force and torque of one coil on another (seed §3.1.1).
//!
//! The force on the target coil is `F = I_t ∮ dl × B_s`, evaluated by Gauss-Legendre quadrature
//! (order selectable) along each straight target segment, with `B_s` the exact sum of the source
//! coil's segment fields ([`super::kernel`]). Node forces are the hat-function (virtual-work)
//! distribution, so they reduce exactly to the total force and to the torque about any point.

use super::fmm::Output;
use super::kernel::{gauss_legendre_01, SegmentSoA};
use super::summation::{SumKind, Summation};
use super::tree_sums::segment_sum;
use crate::geometry::Polyline;
use crate::{Vec3, MU0};
use rayon::prelude::*;

/// Field (T) at `p` of a coil carrying effective current `current_a` (A).
pub fn field_at(source: &Polyline, current_a: f64, p: Vec3) -> Vec3 {
    let soa = SegmentSoA::new(source.nodes(), 0.0);
    soa.field_sum(0..soa.len(), p) * (MU0 / (4.0 * std::f64::consts::PI) * current_a)
}

/// Fields (T) at many points `ps` of a coil carrying `current_a` (A), with a choice of summation.
pub fn field_at_points(
    source: &Polyline,
    current_a: f64,
    ps: &[Vec3],
    sum: &Summation,
) -> Vec<Vec3> {
    let soa = SegmentSoA::new(source.nodes(), 0.0);
    let c = MU0 / (4.0 * std::f64::consts::PI) * current_a;
    let Some(prm) = sum.resolve(SumKind::Mutual, ps.len(), source.len()) else {
        return ps
            .par_iter()
            .map(|&p| soa.field_sum(0..soa.len(), p) * c)
            .collect();
    };
    // targets in Morton order, so that index ranges are compact clusters
    let (lo, hi) = ps.iter().fold(
        (Vec3::repeat(f64::INFINITY), Vec3::repeat(f64::NEG_INFINITY)),
        |(a, b), p| (a.inf(p), b.sup(p)),
    );
    let span = (hi - lo).max().max(1e-300);
    let key = |p: &Vec3| -> u64 {
        let q = (p - lo) / span * 2097151.0;
        let spread = |v: f64| -> u64 {
            let mut x = (v.clamp(0.0, 2097151.0) as u64) & 0x1f_ffff;
            x = (x | (x << 32)) & 0x1f00000000ffff;
            x = (x | (x << 16)) & 0x1f0000ff0000ff;
            x = (x | (x << 8)) & 0x100f00f00f00f00f;
            x = (x | (x << 4)) & 0x10c30c30c30c30c3;
            (x | (x << 2)) & 0x1249249249249249
        };
        spread(q.x) | (spread(q.y) << 1) | (spread(q.z) << 2)
    };
    let mut order: Vec<usize> = (0..ps.len()).collect();
    order.sort_by_key(|&i| (key(&ps[i]), i));
    let tp: Vec<Vec3> = order.iter().map(|&i| ps[i]).collect();
    let toff: Vec<usize> = (0..=tp.len()).collect();
    let b = segment_sum(
        source.nodes(),
        &tp,
        &toff,
        &|k, f| f(tp[k]),
        None,
        Output::Curl,
        &prm,
        &|r, x| soa.field_sum(r, x),
    );
    let mut out = vec![Vec3::zeros(); ps.len()];
    for (k, &i) in order.iter().enumerate() {
        out[i] = b[k] * c;
    }
    out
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
    mutual_force_with(
        target,
        i_target,
        source,
        i_source,
        order,
        about,
        &Summation::Direct,
    )
}

/// Gauss points on the straight segments of `c`, `order` per segment, and their offsets.
fn gauss_targets(c: &Polyline, gx: &[f64]) -> (Vec<Vec3>, Vec<usize>) {
    let tp = (0..c.len())
        .flat_map(|j| {
            let (a, e) = (c.node(j), c.edge(j));
            gx.iter().map(move |&t| a + e * t).collect::<Vec<_>>()
        })
        .collect();
    (tp, (0..=c.len()).map(|j| j * gx.len()).collect())
}

/// [`mutual_force`] with a choice of summation for the source field at the target points.
#[allow(clippy::too_many_arguments)]
pub fn mutual_force_with(
    target: &Polyline,
    i_target: f64,
    source: &Polyline,
    i_source: f64,
    order: usize,
    about: Vec3,
    sum: &Summation,
) -> MutualForce {
    let soa = SegmentSoA::new(source.nodes(), 0.0);
    let (gx, gw) = gauss_legendre_01(order);
    let scale = MU0 / (4.0 * std::f64::consts::PI) * i_target * i_source;
    let n = target.len();
    let no = gx.len();
    let tree_b: Option<Vec<Vec3>> = sum
        .resolve(SumKind::Mutual, n * no, source.len())
        .map(|prm| {
            let (tp, toff) = gauss_targets(target, &gx);
            segment_sum(
                source.nodes(),
                &tp,
                &toff,
                &|j, f| {
                    for p in &tp[j * no..(j + 1) * no] {
                        f(*p);
                    }
                },
                None,
                Output::Curl,
                &prm,
                &|r, x| soa.field_sum(r, x),
            )
        });
    let part = |j: usize| {
        let a = target.node(j);
        let e = target.edge(j);
        let (mut f0, mut f1, mut tq) = (Vec3::zeros(), Vec3::zeros(), Vec3::zeros());
        for (q, (&t, &w)) in gx.iter().zip(&gw).enumerate() {
            let p = a + e * t;
            let b = match &tree_b {
                Some(tb) => tb[j * no + q],
                None => soa.field_sum(0..soa.len(), p),
            };
            let df = e.cross(&b) * (scale * w);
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
    mutual_inductance_with(target, source, order, &Summation::Direct)
}

/// [`mutual_inductance`] with a choice of summation for the source's vector potential.
pub fn mutual_inductance_with(
    target: &Polyline,
    source: &Polyline,
    order: usize,
    sum: &Summation,
) -> f64 {
    let (gx, gw) = gauss_legendre_01(order);
    if let Some(prm) = sum.resolve(SumKind::Mutual, target.len() * gx.len(), source.len()) {
        let no = gx.len();
        let (tp, toff) = gauss_targets(target, &gx);
        let sn = source.nodes();
        let ns = sn.len();
        // the exact potential of segments `r`, ∫ dl/|p − x|
        let exact = |r: std::ops::Range<usize>, p: Vec3| {
            let mut a = Vec3::zeros();
            for k in r {
                let sa = sn[k];
                let d = sn[(k + 1) % ns] - sa;
                let l = d.norm();
                let ra = (p - sa).norm();
                let rb = (p - sa - d).norm();
                let sum = ra + rb;
                let den = ((sum - l) * (sum + l)).max(f64::MIN_POSITIVE) / (sum + l);
                a += d / l * ((sum + l) / den).ln();
            }
            a
        };
        let pot = segment_sum(
            sn,
            &tp,
            &toff,
            &|j, f| {
                for p in &tp[j * no..(j + 1) * no] {
                    f(*p);
                }
            },
            None,
            Output::Potential,
            &prm,
            &exact,
        );
        let mut m = 0.0;
        for j in 0..target.len() {
            let e = target.edge(j);
            for (q, &w) in gw.iter().enumerate() {
                m += w * e.dot(&pot[j * no + q]);
            }
        }
        return MU0 / (4.0 * std::f64::consts::PI) * m;
    }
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
