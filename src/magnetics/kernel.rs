//! The Biot-Savart building block: the exact field of a straight current segment.
//!
//! For a segment from `A` to `B` carrying current `I` (A → B), the field at `P` is
//!
//! `B(P) = μ0 I / 4π · (|r1| + |r2|) (r1 × r2) / (|r1| |r2| (|r1| |r2| + r1·r2))`,
//! `r1 = A − P`, `r2 = B − P`,
//!
//! the closed form of `μ0 I/4π ∫ dl × (P − r)/|P − r|³` (two square roots and one divide).
//! On the segment's own line the field is zero; the kernel returns zero there (not NaN). Beside
//! a long segment (`r1·r2 < 0`) the equal form `(|r1|+|r2|)(|r1||r2| − r1·r2) (r1 × r2) /
//! (|r1||r2| |r1 × r2|²)` is used, which does not cancel.
//!
//! Finite thickness: a wire of radius `a` with uniform current has, inside the conductor, the
//! field of the enclosed current, linear in the distance `ρ` from the axis. With
//! [`SegmentSoA::field_thick`] the filament field is multiplied by `min(1, ρ²/a²)`
//! (`ρ = |r1 × r2| / |B − A|`), exact for a long straight wire and continuous at `ρ = a`.

use crate::{Vec3, MU0};

/// Field of one straight segment at `p` per unit current, in T/A (multiply by `I`).
/// Includes the factor `μ0 / 4π`.
#[inline]
pub fn segment_field(a: Vec3, b: Vec3, p: Vec3) -> Vec3 {
    let r1 = a - p;
    let r2 = b - p;
    let n1 = r1.norm();
    let n2 = r2.norm();
    let c = r1.cross(&r2);
    let (n12, dot) = (n1 * n2, r1.dot(&r2));
    // stable form beside the segment, see `SegmentSoA::field_sum`
    let (num, den) = if dot < 0.0 {
        ((n1 + n2) * (n12 - dot), n12 * c.norm_squared())
    } else {
        (n1 + n2, n12 * (n12 + dot))
    };
    if den <= 1e-300 {
        return Vec3::zeros();
    }
    c * (MU0 / (4.0 * std::f64::consts::PI) * num / den)
}

/// Structure-of-arrays copy of a coil's segments, the layout the O(N²) sums vectorise over.
/// Segment `k` runs from `(x[k], y[k], z[k])` to `(x[k+1], y[k+1], z[k+1])`; the arrays hold
/// `N + 1` entries (node 0 repeated at the end).
#[derive(Debug, Clone)]
pub struct SegmentSoA {
    /// x of nodes 0..=N (m).
    pub x: Vec<f64>,
    /// y of nodes 0..=N (m).
    pub y: Vec<f64>,
    /// z of nodes 0..=N (m).
    pub z: Vec<f64>,
    /// `1 / (h_k² a²)` per segment, for the finite-thickness factor (1/m⁴); 0 for a filament.
    pub inv_h2a2: Vec<f64>,
}

impl SegmentSoA {
    /// Build from closed-loop nodes; `wire_radius_m = 0` gives the bare filament.
    pub fn new(nodes: &[Vec3], wire_radius_m: f64) -> Self {
        let n = nodes.len();
        let mut x = Vec::with_capacity(n + 1);
        let mut y = Vec::with_capacity(n + 1);
        let mut z = Vec::with_capacity(n + 1);
        for k in 0..=n {
            let r = nodes[k % n];
            x.push(r.x);
            y.push(r.y);
            z.push(r.z);
        }
        let inv_h2a2 = (0..n)
            .map(|k| {
                let h2 = (nodes[(k + 1) % n] - nodes[k]).norm_squared();
                if wire_radius_m > 0.0 {
                    1.0 / (h2 * wire_radius_m * wire_radius_m)
                } else {
                    0.0
                }
            })
            .collect();
        SegmentSoA { x, y, z, inv_h2a2 }
    }

    /// Number of segments.
    pub fn len(&self) -> usize {
        self.inv_h2a2.len()
    }

    /// True when there are no segments.
    pub fn is_empty(&self) -> bool {
        self.inv_h2a2.is_empty()
    }

    /// Sum of the filament fields of segments `range` at `p`, per unit current, **without** the
    /// factor μ0/4π (T·4π/(μ0·A)). This is the hot loop: eight independent accumulators let
    /// LLVM vectorise it (to zmm with AVX-512 under `target-cpu=native`, xmm otherwise).
    #[inline]
    pub fn field_sum(&self, range: std::ops::Range<usize>, p: Vec3) -> Vec3 {
        self.sum_impl::<false>(range, p)
    }

    /// As [`SegmentSoA::field_sum`] with the finite-thickness factor `min(1, ρ²/a²)`.
    #[inline]
    pub fn field_thick(&self, range: std::ops::Range<usize>, p: Vec3) -> Vec3 {
        self.sum_impl::<true>(range, p)
    }

    #[inline(always)]
    fn sum_impl<const THICK: bool>(&self, range: std::ops::Range<usize>, p: Vec3) -> Vec3 {
        let (lo, hi) = (range.start, range.end);
        if lo >= hi {
            return Vec3::zeros();
        }
        let xa = &self.x[lo..hi];
        let ya = &self.y[lo..hi];
        let za = &self.z[lo..hi];
        let xb = &self.x[lo + 1..hi + 1];
        let yb = &self.y[lo + 1..hi + 1];
        let zb = &self.z[lo + 1..hi + 1];
        let w = &self.inv_h2a2[lo..hi];
        let (px, py, pz) = (p.x, p.y, p.z);
        // one pair: the field contribution (without μ0/4π) of segment k
        #[inline(always)]
        #[allow(clippy::too_many_arguments)]
        fn pair<const THICK: bool>(
            xa: f64,
            ya: f64,
            za: f64,
            xb: f64,
            yb: f64,
            zb: f64,
            w: f64,
            px: f64,
            py: f64,
            pz: f64,
        ) -> (f64, f64, f64) {
            let (x1, y1, z1) = (xa - px, ya - py, za - pz);
            let (x2, y2, z2) = (xb - px, yb - py, zb - pz);
            let r1sq = x1 * x1 + y1 * y1 + z1 * z1;
            let r2sq = x2 * x2 + y2 * y2 + z2 * z2;
            let n1 = r1sq.sqrt();
            let n2 = r2sq.sqrt();
            let cx = y1 * z2 - z1 * y2;
            let cy = z1 * x2 - x1 * z2;
            let cz = x1 * y2 - y1 * x2;
            let n12 = n1 * n2;
            let dot = x1 * x2 + y1 * y2 + z1 * z2;
            let c2 = cx * cx + cy * cy + cz * cz;
            // |r1||r2| + r1·r2 cancels when P lies beside a long segment (r1·r2 < 0); there use
            // the equal form |r1 × r2|² / (|r1||r2| − r1·r2). One divide either way.
            let beside = dot < 0.0;
            let num = if beside {
                (n1 + n2) * (n12 - dot)
            } else {
                n1 + n2
            };
            let den = if beside { n12 * c2 } else { n12 * (n12 + dot) };
            let mut f = num / den.max(1e-300);
            if THICK {
                // squared distance from p to the segment over a²: perpendicular where p
                // projects inside, to the nearer end otherwise (w = 1/(h² a²))
                let lam_h2 = r1sq - dot; // λ h², λ the projection parameter of p
                let h2 = r1sq + r2sq - 2.0 * dot;
                let ia2 = w * h2;
                let d2a2 = if lam_h2 < 0.0 {
                    r1sq * ia2
                } else if lam_h2 > h2 {
                    r2sq * ia2
                } else {
                    c2 * w
                };
                f *= d2a2.min(1.0);
            }
            (cx * f, cy * f, cz * f)
        }
        // LANES independent accumulators: floating-point sums are not reassociated by the
        // compiler, so a single accumulator would serialise the loop; lanes let it vectorise
        const LANES: usize = 8;
        let len = xa.len();
        let chunks = len / LANES;
        let mut ax = [0.0f64; LANES];
        let mut ay = [0.0f64; LANES];
        let mut az = [0.0f64; LANES];
        for c in 0..chunks {
            let o = c * LANES;
            let (xa8, ya8, za8) = (&xa[o..o + LANES], &ya[o..o + LANES], &za[o..o + LANES]);
            let (xb8, yb8, zb8) = (&xb[o..o + LANES], &yb[o..o + LANES], &zb[o..o + LANES]);
            let w8 = &w[o..o + LANES];
            for l in 0..LANES {
                let (dx, dy, dz) = pair::<THICK>(
                    xa8[l], ya8[l], za8[l], xb8[l], yb8[l], zb8[l], w8[l], px, py, pz,
                );
                ax[l] += dx;
                ay[l] += dy;
                az[l] += dz;
            }
        }
        let (mut bx, mut by, mut bz) = (0.0, 0.0, 0.0);
        for k in chunks * LANES..len {
            let (dx, dy, dz) =
                pair::<THICK>(xa[k], ya[k], za[k], xb[k], yb[k], zb[k], w[k], px, py, pz);
            bx += dx;
            by += dy;
            bz += dz;
        }
        for l in 0..LANES {
            bx += ax[l];
            by += ay[l];
            bz += az[l];
        }
        Vec3::new(bx, by, bz)
    }
}

/// Gauss-Legendre nodes and weights on [0, 1] (weights sum to 1), by Newton iteration on the
/// Legendre polynomial; exact for polynomials of degree `2 order − 1`.
pub fn gauss_legendre_01(order: usize) -> (Vec<f64>, Vec<f64>) {
    let n = order.max(1);
    let mut xs = vec![0.0; n];
    let mut ws = vec![0.0; n];
    for i in 0..n {
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 0.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            let pn = if n == 1 { x } else { p1 };
            let pm = if n == 1 { 1.0 } else { p0 };
            dp = n as f64 * (x * pn - pm) / (x * x - 1.0);
            let dx = pn / dp;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        xs[n - 1 - i] = 0.5 * (1.0 + x);
        ws[n - 1 - i] = 1.0 / ((1.0 - x * x) * dp * dp);
    }
    (xs, ws)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segment_matches_infinite_wire_and_quadrature() {
        // long segment: B = μ0 I / (2π d) at distance d from its middle
        let d = 0.1;
        let b = segment_field(
            Vec3::new(-1e4, 0.0, 0.0),
            Vec3::new(1e4, 0.0, 0.0),
            Vec3::new(0.0, d, 0.0),
        );
        assert!((b.z - MU0 / (2.0 * std::f64::consts::PI * d)).abs() < 1e-9 * b.z.abs());
        // brute-force midpoint sum of the Biot-Savart integral
        let (a, bb, p) = (
            Vec3::new(0.1, -0.2, 0.3),
            Vec3::new(0.5, 0.4, -0.1),
            Vec3::new(0.3, 0.3, 0.4),
        );
        let m = 200_000;
        let mut s = Vec3::zeros();
        let dl = (bb - a) / m as f64;
        for k in 0..m {
            let r = a + dl * (k as f64 + 0.5);
            let d = p - r;
            s += dl.cross(&d) / d.norm().powi(3);
        }
        s *= MU0 / (4.0 * std::f64::consts::PI);
        assert!((segment_field(a, bb, p) - s).norm() < 1e-8 * s.norm());
        let soa = SegmentSoA::new(&[a, bb, Vec3::new(9.0, 9.0, 9.0)], 0.0);
        let f = soa.field_sum(0..1, p) * (MU0 / (4.0 * std::f64::consts::PI));
        assert!((f - s).norm() < 1e-8 * s.norm());
    }

    #[test]
    fn gauss_legendre_integrates_polynomials() {
        for order in 1..12 {
            let (x, w) = gauss_legendre_01(order);
            for deg in 0..(2 * order) {
                let q: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(deg as i32)).sum();
                assert!(
                    (q - 1.0 / (deg as f64 + 1.0)).abs() < 1e-13,
                    "{order} {deg}"
                );
            }
        }
    }

    #[test]
    fn thick_wire_field_is_linear_inside() {
        let a = 0.01;
        let soa = SegmentSoA::new(
            &[
                Vec3::new(-50.0, 0.0, 0.0),
                Vec3::new(50.0, 0.0, 0.0),
                Vec3::new(0.0, 100.0, 0.0),
            ],
            a,
        );
        let inside = soa.field_thick(0..1, Vec3::new(0.0, 0.5 * a, 0.0)).norm();
        let edge = soa.field_thick(0..1, Vec3::new(0.0, a, 0.0)).norm();
        assert!((inside / edge - 0.5).abs() < 1e-6);
        let out = soa.field_thick(0..1, Vec3::new(0.0, 2.0 * a, 0.0)).norm();
        assert!((out / edge - 0.5).abs() < 1e-6);
    }
}
