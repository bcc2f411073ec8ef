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

use super::fmm::Output;
use super::kernel::{gauss_legendre_01, SegmentSoA};
use super::summation::{SumKind, Summation};
use super::tree_sums::{segment_sum, SelfWindow};
use crate::geometry::spline::PeriodicSpline;
use crate::geometry::Polyline;
use crate::{Vec3, MU0};
use rayon::prelude::*;

/// How the singular self-interaction is excluded. In scenario files a string: `"cutoff"` or
/// `"neighbours:K"`.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum Exclusion {
    /// Exclude the arc `|s' − s| < l`, `l = (a/2) e^{3/4}` (physical, convergent; default).
    #[default]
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

impl TryFrom<String> for Exclusion {
    type Error = String;
    fn try_from(s: String) -> std::result::Result<Self, String> {
        s.parse()
    }
}

impl From<Exclusion> for String {
    fn from(e: Exclusion) -> String {
        match e {
            Exclusion::Cutoff => "cutoff".into(),
            Exclusion::Neighbours(k) => format!("neighbours:{k}"),
        }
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

/// Self-force on each node (N), in newtons. Direct summation (as [`self_force_with`] with
/// [`Summation::Direct`]).
pub fn self_force(coil: &Polyline, p: &SelfForceParams) -> Vec<Vec3> {
    self_force_with(coil, p, &Summation::Direct)
}

/// [`self_force`] with a choice of summation for the far field (the segments outside the near
/// window): the tree evaluates it to the tolerance; the near window (spline quadrature) is the
/// same in every case.
pub fn self_force_with(coil: &Polyline, p: &SelfForceParams, sum: &Summation) -> Vec<Vec3> {
    match p.exclusion {
        Exclusion::Cutoff => cutoff_force(coil, p, sum),
        Exclusion::Neighbours(k) => neighbour_force(coil, p, k, sum),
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

/// The near-window layout shared by the self-force and the self-inductance.
pub(crate) struct Window {
    pub(crate) spline: PeriodicSpline,
    pub(crate) h: Vec<f64>,
    pub(crate) wl: usize,
    pub(crate) wr: usize,
    pub(crate) far_len: usize,
    pub(crate) nx: Vec<f64>,
    pub(crate) nw: Vec<f64>,
    /// Spline points `(r, dr/dτ)` at the Gauss nodes of every piece, piece-major: a whole piece
    /// beyond the exclusion is integrated by plain Gauss at the same nodes for every target.
    pub(crate) gauss_pts: Vec<(Vec3, Vec3)>,
}

impl Window {
    /// A window covering the excluded half-arc `cut` plus `near_pieces` pieces on each side.
    pub(crate) fn new(coil: &Polyline, cut: f64, near_pieces: usize, near_order: usize) -> Self {
        let n = coil.len();
        let h = coil.segment_lengths();
        let hmin = h.iter().cloned().fold(f64::INFINITY, f64::min);
        let w = near_pieces.max(1) + (1.05 * cut / hmin).ceil() as usize;
        let (wl, wr) = if n > 2 * w + 1 {
            (w, w)
        } else {
            ((n - 1) / 2, n - 1 - (n - 1) / 2)
        };
        let (nx, nw) = gauss_legendre_01(near_order);
        let spline = PeriodicSpline::new(coil);
        let gauss_pts = (0..n)
            .flat_map(|k| nx.iter().map(|&x| spline.eval(k, x)).collect::<Vec<_>>())
            .collect();
        Window {
            spline,
            gauss_pts,
            h,
            wl,
            wr,
            far_len: n - (wl + wr + 1),
            nx,
            nw,
        }
    }

    /// Visit the quadrature points of the near field of the target at `t` on piece `j`,
    /// excluding `|σ' − σ| < lsig`: `f(r', dr'/dσ', weight)` with `weight` the `dσ'` measure.
    pub(crate) fn near(&self, j: usize, t: f64, lsig: f64, mut f: impl FnMut(Vec3, Vec3, f64)) {
        let n = self.h.len();
        let h = &self.h;
        let mut integrate = |k: usize, u0: f64, u1: f64, sign: f64, ustart: f64| {
            let a = u0.max(lsig);
            if u1 <= a {
                return;
            }
            // near the cut, |u| = e^v makes the 1/|u| integrand smooth; farther, plain Gauss
            let log = u1 > 3.0 * a;
            if !log && a == u0 {
                // the whole piece: the Gauss nodes map to τ/h = x (sign +) or 1 − x (sign −),
                // the same node set (Gauss-Legendre is symmetric), precomputed
                let no = self.nx.len();
                for (q, &wq) in self.nw.iter().enumerate() {
                    let (r, dr) = self.gauss_pts[k * no + q];
                    f(r, dr, wq * (u1 - u0));
                }
                return;
            }
            let (la, lb) = (a.ln(), u1.ln());
            for (&x, &wq) in self.nx.iter().zip(&self.nw) {
                let (au, w) = if log {
                    let au = (la + x * (lb - la)).exp();
                    (au, wq * (lb - la) * au)
                } else {
                    (a + x * (u1 - a), wq * (u1 - a))
                };
                let tt = ((sign * au - ustart) / h[k]).clamp(0.0, 1.0);
                let (r, dr) = self.spline.eval(k, tt);
                f(r, dr, w);
            }
        };
        integrate(j, 0.0, (1.0 - t) * h[j], 1.0, -t * h[j]);
        integrate(j, 0.0, t * h[j], -1.0, -t * h[j]);
        let mut off = (1.0 - t) * h[j];
        for m in 1..=self.wr {
            let k = (j + m) % n;
            integrate(k, off, off + h[k], 1.0, off);
            off += h[k];
        }
        let mut off = t * h[j];
        for m in 1..=self.wl {
            let k = (j + n - m) % n;
            integrate(k, off, off + h[k], -1.0, -(off + h[k]));
            off += h[k];
        }
    }

    /// The far-field segment index ranges for target piece `j`.
    pub(crate) fn far(&self, j: usize) -> [std::ops::Range<usize>; 2] {
        cyclic_ranges(j + self.wr + 1, self.far_len, self.h.len())
    }
}

fn cutoff_force(coil: &Polyline, p: &SelfForceParams, sum: &Summation) -> Vec<Vec3> {
    let n = coil.len();
    let l = p.cutoff_m();
    let win = Window::new(coil, l, p.near_pieces, p.near_order);
    let soa = SegmentSoA::new(coil.nodes(), p.wire_radius_m);
    let (gx, gw) = gauss_legendre_01(p.order);
    let scale = MU0 / (4.0 * std::f64::consts::PI) * p.current_a * p.current_a;
    let order = gx.len();
    // the far field of every target point by the tree, when chosen
    let far_tree: Option<Vec<Vec3>> = sum
        .resolve(SumKind::SelfForce, n * order, n)
        .filter(|_| win.far_len > 0)
        .map(|prm| {
            let tp: Vec<Vec3> = (0..n)
                .flat_map(|j| {
                    gx.iter()
                        .map(|&t| win.spline.eval(j, t).0)
                        .collect::<Vec<_>>()
                })
                .collect();
            let toff: Vec<usize> = (0..=n).map(|j| j * order).collect();
            let bound = |k: usize, f: &mut dyn FnMut(Vec3)| {
                for q in &tp[k * order..(k + 1) * order] {
                    f(*q);
                }
            };
            let w = SelfWindow {
                wl: win.wl,
                wr: win.wr,
                min_gap_m: p.wire_radius_m,
            };
            segment_sum(
                coil.nodes(),
                &tp,
                &toff,
                &bound,
                Some(w),
                Output::Curl,
                &prm,
                &|r, x| soa.field_thick(r, x),
            )
        });

    let per_segment: Vec<(Vec3, Vec3)> = (0..n)
        .into_par_iter()
        .map(|j| {
            let mut f0 = Vec3::zeros();
            let mut f1 = Vec3::zeros();
            for (q, (&t, &wt)) in gx.iter().zip(&gw).enumerate() {
                let (pt, dp) = win.spline.eval(j, t);
                let speed = dp.norm();
                let tan = dp / speed;
                let mut b = Vec3::zeros();
                win.near(j, t, l / speed, |r, dr, w| {
                    let d = pt - r;
                    let dn = d.norm();
                    b += dr.cross(&d) * (w / (dn * dn * dn));
                });
                if let Some(ft) = &far_tree {
                    b += ft[j * order + q];
                } else if win.far_len > 0 {
                    for r in win.far(j) {
                        b += soa.field_thick(r, pt);
                    }
                }
                let df = tan.cross(&b) * (scale * wt * win.h[j] * speed);
                f0 += df * (1.0 - t);
                f1 += df * t;
            }
            (f0, f1)
        })
        .collect();
    distribute(&per_segment)
}

/// Self-inductance of a coil (H) with the same regularised discretisation as the self-force:
/// the Neumann integral `L = μ0/4π ∮∮_{|s'−s| > l_L} t·t' / |r − r'| ds ds'` with
/// `l_L = (a/2) e^{−1/4}`, which gives the ring `L = μ0 R (ln(8R/a) − 7/4)` (uniform current
/// over a bundle of radius `a`). Near field on the spline, far field by the exact potential of
/// each chord, `∫ dl'/|P − r'| = ê ln((R1 + R2 + h)/(R1 + R2 − h))`.
pub fn self_inductance(coil: &Polyline, p: &SelfForceParams) -> f64 {
    let n = coil.len();
    let l = 0.5 * p.wire_radius_m * (-0.25f64).exp();
    let win = Window::new(coil, l, p.near_pieces, p.near_order);
    let nodes = coil.nodes();
    let (gx, gw) = gauss_legendre_01(p.order.max(2));
    let parts: Vec<f64> = (0..n)
        .into_par_iter()
        .map(|j| {
            let mut acc = 0.0;
            for (&t, &wt) in gx.iter().zip(&gw) {
                let (pt, dp) = win.spline.eval(j, t);
                let speed = dp.norm();
                let tan = dp / speed;
                let mut a = 0.0;
                win.near(j, t, l / speed, |r, dr, w| {
                    a += tan.dot(&dr) * w / (pt - r).norm();
                });
                if win.far_len > 0 {
                    for rg in win.far(j) {
                        for k in rg {
                            let (p0, p1) = (nodes[k], nodes[(k + 1) % n]);
                            let e = p1 - p0;
                            let hk = e.norm();
                            let s = (p0 - pt).norm() + (p1 - pt).norm();
                            a += tan.dot(&e) / hk * ((s + hk) / (s - hk).max(1e-300)).ln();
                        }
                    }
                }
                acc += a * wt * win.h[j] * speed;
            }
            acc
        })
        .collect();
    // summed in order: a run must be reproducible bit for bit (resume)
    let total: f64 = parts.iter().sum();
    MU0 / (4.0 * std::f64::consts::PI) * total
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

fn neighbour_force(coil: &Polyline, p: &SelfForceParams, k: usize, sum: &Summation) -> Vec<Vec3> {
    let n = coil.len();
    let soa = SegmentSoA::new(coil.nodes(), 0.0);
    let (gx, gw) = gauss_legendre_01(p.order);
    let scale = MU0 / (4.0 * std::f64::consts::PI) * p.current_a * p.current_a;
    let skip = (2 * k + 1).min(n);
    let far_len = n - skip;
    let order = gx.len();
    let far_tree: Option<Vec<Vec3>> = sum
        .resolve(SumKind::SelfForce, n * order, n)
        .filter(|_| far_len > 0 && skip == 2 * k + 1)
        .map(|prm| {
            let tp: Vec<Vec3> = (0..n)
                .flat_map(|j| {
                    let (a, e) = (coil.node(j), coil.edge(j));
                    gx.iter().map(move |&t| a + e * t).collect::<Vec<_>>()
                })
                .collect();
            let toff: Vec<usize> = (0..=n).map(|j| j * order).collect();
            let bound = |j: usize, f: &mut dyn FnMut(Vec3)| {
                for q in &tp[j * order..(j + 1) * order] {
                    f(*q);
                }
            };
            let w = SelfWindow {
                wl: k,
                wr: k,
                min_gap_m: 0.0,
            };
            segment_sum(
                coil.nodes(),
                &tp,
                &toff,
                &bound,
                Some(w),
                Output::Curl,
                &prm,
                &|r, x| soa.field_sum(r, x),
            )
        });
    let per_segment: Vec<(Vec3, Vec3)> = (0..n)
        .into_par_iter()
        .map(|j| {
            let e = coil.edge(j);
            let a = coil.node(j);
            let mut f0 = Vec3::zeros();
            let mut f1 = Vec3::zeros();
            for (q, (&t, &wt)) in gx.iter().zip(&gw).enumerate() {
                let pt = a + e * t;
                let mut b = Vec3::zeros();
                if let Some(ft) = &far_tree {
                    b += ft[j * order + q];
                } else {
                    for r in cyclic_ranges(j + k + 1, far_len, n) {
                        b += soa.field_sum(r, pt);
                    }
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

#[cfg(test)]
mod tests {
    use super::*;

    fn ring(n: usize) -> Polyline {
        Polyline::new(crate::geometry::folds::circle(0.5, n).unwrap()).unwrap()
    }

    #[test]
    fn ring_inductance_matches_closed_form() {
        for ra in [50.0, 5000.0] {
            for n in [64usize, 512] {
                let p = SelfForceParams::new(1.0, 0.5 / ra);
                let l = self_inductance(&ring(n), &p);
                let ex = crate::magnetics::exact::ring_self_inductance(0.5, 0.5 / ra);
                assert!((l / ex - 1.0).abs() < 2e-3, "R/a {ra} N {n}: {l} vs {ex}");
            }
        }
    }

    #[test]
    fn force_is_the_gradient_of_the_inductance_for_a_ring() {
        // F_radial total = (I^2/2) dL/dR for a uniformly scaled ring
        let n = 256;
        let a = 0.002;
        let p = SelfForceParams::new(1.0, a);
        let c = ring(n);
        let f = self_force(&c, &p);
        let fr: f64 = f
            .iter()
            .zip(c.nodes())
            .map(|(f, r)| f.dot(&r.normalize()))
            .sum();
        let dr = 1e-5;
        let lp = self_inductance(
            &Polyline::new(crate::geometry::folds::circle(0.5 + dr, n).unwrap()).unwrap(),
            &p,
        );
        let lm = self_inductance(
            &Polyline::new(crate::geometry::folds::circle(0.5 - dr, n).unwrap()).unwrap(),
            &p,
        );
        let dl = (lp - lm) / (2.0 * dr);
        assert!((fr / (0.5 * dl) - 1.0).abs() < 2e-3, "{fr} vs {}", 0.5 * dl);
    }
}
