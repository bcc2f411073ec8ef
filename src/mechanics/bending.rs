//! Bending of the flexible coil: `U_b = Σ_i (EI/ℓ̄_i)(1 − t̂_{i−1}·t̂_i)` (or `½ (EI/ℓ̄_i)(θ_i − θ₀_i)²`
//! with natural curvature), its force and Gauss-Newton Hessian.

use super::Mechanics;
use crate::geometry::turning_angle;
use crate::Vec3;

impl Mechanics {
    /// Bending energy (J).
    pub fn bending_energy(&self, x: &[Vec3]) -> f64 {
        if self.ei == 0.0 {
            return 0.0;
        }
        let n = x.len();
        let t = Self::directions(x);
        (0..n)
            .map(|i| {
                let c = t[(i + n - 1) % n].dot(&t[i]);
                let k = self.ei / self.node_length(i);
                match self.rest_turn.get(i) {
                    // ½ k (θ − θ₀)², θ the turning angle
                    Some(&th0) => {
                        let th = turning_angle(&t[(i + n - 1) % n], &t[i]);
                        0.5 * k * (th - th0) * (th - th0)
                    }
                    None => k * (1.0 - c),
                }
            })
            .sum()
    }

    /// Add the bending force `−∂U_b/∂x` to `f`.
    pub fn add_bending_force(&self, x: &[Vec3], f: &mut [Vec3]) {
        if self.ei == 0.0 {
            return;
        }
        let n = x.len();
        let t = Self::directions(x);
        let len: Vec<f64> = (0..n).map(|j| (x[(j + 1) % n] - x[j]).norm()).collect();
        for i in 0..n {
            let a = (i + n - 1) % n;
            let k = self.ei / self.node_length(i);
            // U = k (1 - t_a . t_i), or ½ k (θ − θ₀)² with cos θ = t_a · t_i; d(t)/d(e) = P/|e|
            let (ta, ti) = (t[a], t[i]);
            let du_dc = match self.rest_turn.get(i) {
                Some(&th0) => {
                    // dθ/dc = −1/sin θ; at a straight vertex the direction is undefined (a cone
                    // point of the energy when θ₀ > 0): no force there
                    let th = turning_angle(&ta, &ti);
                    let sn = th.sin();
                    if sn < 1e-12 {
                        if th0 == 0.0 {
                            -k
                        } else {
                            0.0
                        }
                    } else {
                        -k * (th - th0) / sn
                    }
                }
                None => -k,
            };
            // dU/de_i = dU/dc P_i t_a / |e_i| ; dU/de_a = dU/dc P_a t_i / |e_a|
            let gi = (ta - ti * ti.dot(&ta)) * (du_dc / len[i]);
            let ga = (ti - ta * ta.dot(&ti)) * (du_dc / len[a]);
            // e_i = x_{i+1} - x_i ; e_a = x_i - x_{i-1}
            f[(i + 1) % n] -= gi;
            f[i] += gi;
            f[i] -= ga;
            f[a] += ga;
        }
    }

    /// Gauss-Newton Hessian of the bending energy, `Σ_i k_i J_iᵀJ_i` with `U_i = ½ k_i |t̂_i − t̂_{i−1}|²`,
    /// `k_i = EI/ℓ̄_i`, `J_i = ∂(t̂_i − t̂_{i−1})/∂(x_{i−1}, x_i, x_{i+1})`: positive semi-definite,
    /// exact for small turning angles (the zigzag stiffness ~16 EI/ℓ³ included), nine blocks per
    /// node.
    pub fn bending_hessian(&self, x: &[Vec3]) -> Vec<(usize, usize, nalgebra::Matrix3<f64>)> {
        if self.ei == 0.0 {
            return Vec::new();
        }
        let n = x.len();
        let mut out = Vec::with_capacity(9 * n);
        for i in 0..n {
            let a = (i + n - 1) % n;
            let b = (i + 1) % n;
            let (ea, ei) = (x[i] - x[a], x[b] - x[i]);
            let (la, li) = (ea.norm(), ei.norm());
            let (ta, ti) = (ea / la, ei / li);
            let id = nalgebra::Matrix3::<f64>::identity();
            let pa = (id - ta * ta.transpose()) / la;
            let pi = (id - ti * ti.transpose()) / li;
            let k = self.ei / self.node_length(i);
            let jac = [(a, pa), (i, -pi - pa), (b, pi)];
            for (r, jr) in &jac {
                for (c, jc) in &jac {
                    out.push((*r, *c, jr.transpose() * jc * k));
                }
            }
        }
        out
    }
}
