//! Self-force of one coil (seed §3.4.6) with a physical cutoff tied to the wire radius.
//!
//! The force per unit length on the wire at arc position `s` is
//!
//! `f(s) = μ0 I² / 4π · t(s) × ∫_{|s'−s| > l} t(s') × (r(s) − r(s')) / |r(s) − r(s')|³ ds'`
//!
//! (the seed's formula carries a spurious extra `I` inside the integral). The excluded half-arc is
//! `l = (a/2) e^{3/4}` ([`crate::magnetics::exact::cutoff_length`]), which makes the ring's
//! outward force equal the hoop tension `μ0 I²/4π (ln(8R/a) − 3/4)` of a wire of radius `a`.
//!
//! Discretisation ([`Exclusion::Cutoff`]):
//! - target points are Gauss-Legendre points on each piece of the periodic cubic spline through
//!   the nodes ([`crate::geometry::spline`]), so the force does not see polygon corners;
//! - the near field (the `W` pieces on each side) is integrated on the spline with the cut at
//!   `|s'−s| = l` placed exactly and a logarithmic change of variable `|s'−s| = e^v`, so the
//!   result is smooth in `l` and in the node positions and the node spacing need not resolve `a`;
//! - the far field sums exact straight-segment fields ([`super::kernel`]) over the chords, with
//!   the finite-thickness factor for parts closer than `a` (fold layers);
//! - node forces are the virtual-work (hat-function) distribution of the force density.
//!
//! [`Exclusion::Neighbours`] is the seed-style legacy rule: the target segment and `k`
//! neighbours on each side are skipped, the rest summed as filaments. It does not converge
//! (the log term drifts by ln 2 per doubling of N); it is kept for comparison.

use super::kernel::{gauss_legendre_01, SegmentSoA};
use crate::geometry::spline::PeriodicSpline;
use crate::geometry::Polyline;
use crate::{Vec3, MU0};
use rayon::prelude::*;

/// How the singular self-interaction is excluded.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum Exclusion {
    /// Exclude the arc `|s' − s| < l`, `l = (a/2) e^{3/4}` (physical, convergent; default).
    Cutoff,
    /// Legacy: skip the target segment and this many neighbour segments on each side.
    Neighbours(usize),
}

impl std::str::FromStr for Exclusion {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        if s == "cutoff" {
            return Ok(Exclusion::Cutoff);
        }
        if let Some(k) = s
            .strip_prefix("neighbours:")
            .or(s.strip_prefix("neighbors:"))
        {
            return k
                .parse::<usize>()
                .map(Exclusion::Neighbours)
                .map_err(|_| format!("`{s}`: expected neighbours:K with K a whole number"));
        }
        Err(format!("`{s}`: expected \"cutoff\" or \"neighbours:K\""))
    }
}

/// Parameters of the self-force computation.
#[derive(Debug, Clone, Copy)]
pub struct SelfForceParams {
    /// Effective current `n I` (A); the force scales with its square.
    pub current_a: f64,
    /// Radius `a` of the winding bundle (m); sets the cutoff and the finite thickness.
    pub wire_radius_m: f64,
    /// Exclusion rule.
    pub exclusion: Exclusion,
    /// Gauss points per target segment (default 2).
    pub order: usize,
    /// Spline pieces on each side of the target integrated as near field beyond the cutoff
    /// (default 6; the chord far field beyond leaves an O(1/W²) bias, 1.5e-4 at W = 6).
    pub near_pieces: usize,
    /// Gauss points per near-field piece and side (default 8).
    pub near_order: usize,
}

impl SelfForceParams {
    /// Defaults for a coil of effective current `current_a` and wire radius `wire_radius_m`.
    pub fn new(current_a: f64, wire_radius_m: f64) -> Self {
        SelfForceParams {
            current_a,
            wire_radius_m,
            exclusion: Exclusion::Cutoff,
            order: 2,
            near_pieces: 6,
            near_order: 8,
        }
    }

    /// The excluded half-arc `l` (m).
    pub fn cutoff_m(&self) -> f64 {
        0.5 * self.wire_radius_m * 0.75f64.exp()
    }
}

/// Self-force on each node (N), in newtons.
pub fn self_force(coil: &Polyline, p: &SelfForceParams) -> Vec<Vec3> {
    match p.exclusion {
        Exclusion::Cutoff => cutoff_force(coil, p),
        Exclusion::Neighbours(k) => neighbour_force(coil, p, k),
    }
}

/// Split the cyclic index range `start .. start+len` (mod n) into at most two plain ranges.
fn cyclic_ranges(start: usize, len: usize, n: usize) -> [std::ops::Range<usize>; 2] {
    let s = start % n;
    if s + len <= n {
        [s..s + len, 0..0]
    } else {
        [s..n, 0..(s + len - n)]
    }
}

fn cutoff_force(coil: &Polyline, p: &SelfForceParams) -> Vec<Vec3> {
    let n = coil.len();
    let spline = PeriodicSpline::new(coil);
    let soa = SegmentSoA::new(coil.nodes(), p.wire_radius_m);
    let h = coil.segment_lengths();
    let (gx, gw) = gauss_legendre_01(p.order);
    let (nx, nw) = gauss_legendre_01(p.near_order);
    let l = p.cutoff_m();
    // the near window covers the excluded arc plus `near_pieces` pieces on each side
    let hmin = h.iter().cloned().fold(f64::INFINITY, f64::min);
    let w = p.near_pieces.max(1) + (1.05 * l / hmin).ceil() as usize;
    let (wl, wr) = if n > 2 * w + 1 {
        (w, w)
    } else {
        ((n - 1) / 2, n - 1 - (n - 1) / 2)
    };
    let far_len = n - (wl + wr + 1);
    let scale = MU0 / (4.0 * std::f64::consts::PI) * p.current_a * p.current_a;

    let per_segment: Vec<(Vec3, Vec3)> = (0..n)
        .into_par_iter()
        .map(|j| {
            let mut f0 = Vec3::zeros();
            let mut f1 = Vec3::zeros();
            for (&t, &wt) in gx.iter().zip(&gw) {
                let (pt, dp) = spline.eval(j, t);
                let speed = dp.norm();
                let tan = dp / speed;
                let lsig = l / speed;
                let mut b = Vec3::zeros();
                // near field on the spline, piece offsets m = -wl ..= wr
                let mut integrate = |k: usize, u0: f64, u1: f64, sign: f64, ustart: f64| {
                    // |u| from u0 to u1 (u0 < u1), u = sign*|u| measured from the target;
                    // the piece starts at parameter offset `ustart` (signed) from the target
                    let a = u0.max(lsig);
                    if u1 <= a {
                        return;
                    }
                    let (la, lb) = (a.ln(), u1.ln());
                    let hk = h[k];
                    for (&x, &wq) in nx.iter().zip(&nw) {
                        let au = (la + x * (lb - la)).exp();
                        let u = sign * au;
                        let tt = ((u - ustart) / hk).clamp(0.0, 1.0);
                        let (r, dr) = spline.eval(k, tt);
                        let d = pt - r;
                        let dn = d.norm();
                        b += dr.cross(&d) * (wq * (lb - la) * au / (dn * dn * dn));
                    }
                };
                // target piece itself
                integrate(j, 0.0, (1.0 - t) * h[j], 1.0, -t * h[j]);
                integrate(j, 0.0, t * h[j], -1.0, -t * h[j]);
                let mut off = (1.0 - t) * h[j];
                for m in 1..=wr {
                    let k = (j + m) % n;
                    integrate(k, off, off + h[k], 1.0, off);
                    off += h[k];
                }
                let mut off = t * h[j];
                for m in 1..=wl {
                    let k = (j + n - m) % n;
                    integrate(k, off, off + h[k], -1.0, -(off + h[k]));
                    off += h[k];
                }
                if far_len > 0 {
                    for r in cyclic_ranges(j + wr + 1, far_len, n) {
                        b += soa.field_thick(r, pt);
                    }
                }
                let df = tan.cross(&b) * (scale * wt * h[j] * speed);
                f0 += df * (1.0 - t);
                f1 += df * t;
            }
            (f0, f1)
        })
        .collect();
    distribute(&per_segment)
}

fn distribute(per_segment: &[(Vec3, Vec3)]) -> Vec<Vec3> {
    let n = per_segment.len();
    let mut out = vec![Vec3::zeros(); n];
    for (j, (f0, f1)) in per_segment.iter().enumerate() {
        out[j] += f0;
        out[(j + 1) % n] += f1;
    }
    out
}

fn neighbour_force(coil: &Polyline, p: &SelfForceParams, k: usize) -> Vec<Vec3> {
    let n = coil.len();
    let soa = SegmentSoA::new(coil.nodes(), 0.0);
    let (gx, gw) = gauss_legendre_01(p.order);
    let scale = MU0 / (4.0 * std::f64::consts::PI) * p.current_a * p.current_a;
    let skip = (2 * k + 1).min(n);
    let far_len = n - skip;
    let per_segment: Vec<(Vec3, Vec3)> = (0..n)
        .into_par_iter()
        .map(|j| {
            let e = coil.edge(j);
            let a = coil.node(j);
            let mut f0 = Vec3::zeros();
            let mut f1 = Vec3::zeros();
            for (&t, &wt) in gx.iter().zip(&gw) {
                let pt = a + e * t;
                let mut b = Vec3::zeros();
                for r in cyclic_ranges(j + k + 1, far_len, n) {
                    b += soa.field_sum(r, pt);
                }
                let df = e.cross(&b) * (scale * wt);
                f0 += df * (1.0 - t);
                f1 += df * t;
            }
            (f0, f1)
        })
        .collect();
    distribute(&per_segment)
}

/// Components of a coil's nodal self-force along its outward normal, per unit length (N/m).
///
/// For a planar coil the outward normal at node `i` is `−(n_plane × t_i)` oriented away from
/// the enclosed area (so the sign does not flip at inflections); otherwise `−` the principal
/// normal. `t_i` is the mean of the adjacent segment tangents; the length is `(h_{i−1}+h_i)/2`.
pub fn normal_force_density(coil: &Polyline, node_force: &[Vec3]) -> Vec<f64> {
    let n = coil.len();
    let h = coil.segment_lengths();
    let plane = coil.plane_normal(1e-9);
    let curv = coil.curvature();
    (0..n)
        .map(|i| {
            let hp = h[(i + n - 1) % n];
            let t = (coil.edge(i) / h[i] + coil.edge(i + n - 1) / hp).normalize();
            let out = match plane {
                Some(pn) => -(pn.cross(&t)),
                None => -curv.normal[i],
            };
            node_force[i].dot(&out) / (0.5 * (hp + h[i]))
        })
        .collect()
}

/// Mean hoop tension implied by a nodal self-force (N): the mean outward normal force per unit
/// length times `P / 2π` (for a circle, `T = f R`).
pub fn mean_tension(coil: &Polyline, node_force: &[Vec3]) -> f64 {
    let f = normal_force_density(coil, node_force);
    let h = coil.segment_lengths();
    let n = coil.len();
    let total: f64 = (0..n)
        .map(|i| f[i] * 0.5 * (h[(i + n - 1) % n] + h[i]))
        .sum();
    total / (2.0 * std::f64::consts::PI)
}
