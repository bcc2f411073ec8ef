//! Periodic C² cubic spline through the nodes of a closed coil, parameterised by chord length.
//!
//! On segment `i`, with `t = τ / h_i ∈ [0, 1]` and node derivatives `m_i`, the curve is the cubic
//! Hermite interpolant `r(t) = H00 r_i + H10 h_i m_i + H01 r_{i+1} + H11 h_i m_{i+1}`; the `m_i`
//! solve the cyclic tridiagonal system
//! `h_i m_{i-1} + 2(h_{i-1} + h_i) m_i + h_{i-1} m_{i+1} = 3 (h_i δ_{i-1} + h_{i-1} δ_i)`,
//! `δ_i = (r_{i+1} − r_i) / h_i`. The self-force uses it for the near field (the wire's local
//! shape between nodes), so that the result does not depend on chord-versus-arc corners.

use super::Polyline;
use crate::linalg::tridiagonal::solve_cyclic_tridiagonal;
use crate::Vec3;

/// A periodic cubic spline through the nodes of a closed polyline.
#[derive(Debug, Clone)]
pub struct PeriodicSpline {
    nodes: Vec<Vec3>,
    deriv: Vec<Vec3>,
    h: Vec<f64>,
}

impl PeriodicSpline {
    /// Fit the spline through the coil's nodes (O(N)).
    pub fn new(coil: &Polyline) -> Self {
        let n = coil.len();
        let nodes = coil.nodes().to_vec();
        let h = coil.segment_lengths();
        let delta: Vec<Vec3> = (0..n).map(|i| coil.edge(i) / h[i]).collect();
        let mut lower = vec![0.0; n];
        let mut diag = vec![0.0; n];
        let mut upper = vec![0.0; n];
        let mut rhs = vec![Vec3::zeros(); n];
        for i in 0..n {
            let hp = h[(i + n - 1) % n];
            let hi = h[i];
            lower[i] = hi;
            diag[i] = 2.0 * (hp + hi);
            upper[i] = hp;
            rhs[i] = (delta[(i + n - 1) % n] * hi + delta[i] * hp) * 3.0;
        }
        let mut deriv = vec![Vec3::zeros(); n];
        for c in 0..3 {
            let b: Vec<f64> = rhs.iter().map(|v| v[c]).collect();
            let x = solve_cyclic_tridiagonal(&lower, &diag, &upper, &b);
            for i in 0..n {
                deriv[i][c] = x[i];
            }
        }
        PeriodicSpline { nodes, deriv, h }
    }

    /// Number of pieces (= nodes).
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Always false.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// Chord length of piece `i` (its parameter length), m.
    pub fn piece_length(&self, i: usize) -> f64 {
        self.h[i % self.len()]
    }

    /// Position and derivative `dr/dτ` (dimensionless, ≈ unit) on piece `i` at `t = τ/h_i ∈ [0,1]`.
    #[inline]
    pub fn eval(&self, i: usize, t: f64) -> (Vec3, Vec3) {
        let n = self.len();
        let i = i % n;
        let j = (i + 1) % n;
        let h = self.h[i];
        let (p0, p1, m0, m1) = (self.nodes[i], self.nodes[j], self.deriv[i], self.deriv[j]);
        let t2 = t * t;
        let t3 = t2 * t;
        let h00 = 2.0 * t3 - 3.0 * t2 + 1.0;
        let h10 = t3 - 2.0 * t2 + t;
        let h01 = -2.0 * t3 + 3.0 * t2;
        let h11 = t3 - t2;
        let r = p0 * h00 + m0 * (h10 * h) + p1 * h01 + m1 * (h11 * h);
        let d00 = 6.0 * t2 - 6.0 * t;
        let d10 = 3.0 * t2 - 4.0 * t + 1.0;
        let d01 = -6.0 * t2 + 6.0 * t;
        let d11 = 3.0 * t2 - 2.0 * t;
        let dr = (p0 * d00 + p1 * d01) / h + m0 * d10 + m1 * d11;
        (r, dr)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spline_reproduces_circle_to_fourth_order() {
        let mut errs = Vec::new();
        for n in [16usize, 32] {
            let nodes = (0..n)
                .map(|i| {
                    let t = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
                    Vec3::new(t.cos(), t.sin(), 0.0)
                })
                .collect();
            let s = PeriodicSpline::new(&Polyline::new(nodes).unwrap());
            let mut e: f64 = 0.0;
            for i in 0..n {
                for k in 0..10 {
                    let (r, _) = s.eval(i, k as f64 / 10.0);
                    e = e.max((r.norm() - 1.0).abs());
                }
            }
            errs.push(e);
        }
        // max radial error ~ h^4 kappa^3 / 384 x O(1): 6e-5 at N = 16
        assert!(errs[0] < 1e-4, "{errs:?}");
        assert!(errs[0] / errs[1] > 12.0, "order < 3.6: {errs:?}");
    }
}
