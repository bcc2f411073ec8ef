//! Deformation-only damping of the flexible coil: the bending viscosity on node quintuples
//! (`½ c_b ∫ (∂κ/∂t)² ds`, zero for every rigid motion) and the shape damping of the velocity
//! relative to the coil's rigid motion (integrated exactly).

use super::{Mechanics, PAR_CHUNK};
use crate::geometry::rigid_motion::{rigid_fit, rigid_projector, rigid_residual};
use crate::Vec3;
use rayon::prelude::*;

impl Mechanics {
    /// Damping matrix blocks `D = Σ_i (c_b / 3.5 ℓ̄_i³)(I − P_i)` over node quintuples
    /// `(i−2 .. i+2)`. Triples see no out-of-plane motion of a planar curve (three points are
    /// always rigidly coplanar) and quadruples confuse out-of-plane bending of a curved run with
    /// a rotation about its chord; five points see it, through the torsion. For a bending rate κ̇
    /// of a straight run the residual is `|(I − P)v|² = 3.5 κ̇² ℓ⁴`, so the dissipation is
    /// `½ c_b ∫ κ̇² ds`.
    pub fn damping_blocks(&self, q: &Quintuples) -> Vec<(usize, usize, nalgebra::Matrix3<f64>)> {
        if self.damping == 0.0 {
            return Vec::new();
        }
        q.blocks(|l| self.damping / (3.5 * l * l * l))
    }

    /// The nodes `(i−2 .. i+2)` of quintuple `i` and the mean `ℓ̄_i` of their four rest lengths
    /// (m).
    fn quintuple(&self, i: usize) -> ([usize; 5], f64) {
        let n = self.len();
        let idx = [
            (i + n - 2) % n,
            (i + n - 1) % n,
            i,
            (i + 1) % n,
            (i + 2) % n,
        ];
        let r = &self.rest;
        (idx, (r[idx[0]] + r[idx[1]] + r[idx[2]] + r[idx[3]]) / 4.0)
    }

    /// The node quintuples `(i−2 .. i+2)` at `x` with their rigid-motion projectors (for the
    /// damping matrix).
    pub fn quintuples(&self, x: &[Vec3]) -> Quintuples {
        let n = x.len();
        let mut out = Quintuples {
            idx: Vec::with_capacity(n),
            lbar: Vec::with_capacity(n),
            q: Vec::with_capacity(n),
        };
        if self.damping == 0.0 {
            return out;
        }
        let q: Vec<_> = (0..n)
            .into_par_iter()
            .with_min_len(PAR_CHUNK)
            .map(|i| {
                let (idx, lbar) = self.quintuple(i);
                let pts = idx.map(|k| x[k]);
                let q = nalgebra::SMatrix::<f64, 15, 15>::identity() - rigid_projector::<15>(&pts);
                (idx, lbar, q)
            })
            .collect();
        for (idx, lbar, q) in q {
            out.idx.push(idx);
            out.lbar.push(lbar);
            out.q.push(q);
        }
        out
    }

    /// The damping force `D(x) v` (N) of the quintuple dissipation at positions `x`, from the
    /// rigid bases of the quintuples (no 15x15 matrices): `Σ_i w_i (I − P_i) v_{i−2..i+2}`.
    pub fn damping_force(&self, x: &[Vec3], v: &[Vec3]) -> Vec<Vec3> {
        let n = x.len();
        let mut f = vec![Vec3::zeros(); n];
        if self.damping == 0.0 {
            return f;
        }
        let part = |i: usize| {
            let (idx, l) = self.quintuple(i);
            let w = self.damping / (3.5 * l * l * l);
            let pts = idx.map(|k| x[k]);
            let u = idx.map(|k| v[k]);
            (idx, w, rigid_residual(&pts, &u))
        };
        let add = |(idx, w, r): ([usize; 5], f64, [Vec3; 5])| {
            for (q, ri) in idx.iter().zip(r) {
                f[*q] += ri * w;
            }
        };
        // each quintuple's residuals, added up in order: in parallel from two chunks on
        // (a single chunk goes straight into the sum, without the list of parts)
        if n < 2 * PAR_CHUNK {
            (0..n).map(part).for_each(add);
        } else {
            let parts: Vec<_> = (0..n)
                .into_par_iter()
                .with_min_len(PAR_CHUNK)
                .map(part)
                .collect();
            parts.into_iter().for_each(add);
        }
        f
    }
}

/// Node quintuples `(i−2 .. i+2)` of a configuration, each with `I − P_i`, `P_i` the projector on
/// the rigid motions of its five nodes; `ℓ̄_i` the mean of their four rest lengths (m).
#[derive(Debug, Clone, Default)]
pub struct Quintuples {
    idx: Vec<[usize; 5]>,
    lbar: Vec<f64>,
    q: Vec<nalgebra::SMatrix<f64, 15, 15>>,
}

impl Quintuples {
    /// Blocks of `Σ_i w(ℓ̄_i) (I − P_i)`: (row node, column node, 3x3 block).
    pub fn blocks(
        &self,
        w: impl Fn(f64) -> f64 + Sync,
    ) -> Vec<(usize, usize, nalgebra::Matrix3<f64>)> {
        (0..self.idx.len())
            .into_par_iter()
            .with_min_len(PAR_CHUNK)
            .flat_map_iter(|i| {
                let (idx, q, wi) = (&self.idx[i], &self.q[i], w(self.lbar[i]));
                (0..25).map(move |k| {
                    let (ri, ci) = (k / 5, k % 5);
                    (idx[ri], idx[ci], q.fixed_view::<3, 3>(3 * ri, 3 * ci) * wi)
                })
            })
            .collect()
    }
}
/// Rayleigh mass-proportional damping of the velocity relative to the coil's rigid motion,
/// integrated exactly over `c h`: `v ← v_rigid + e^{−c h} (v − v_rigid)`, `v_rigid` the
/// mass-weighted best rigid motion. Momentum and angular momentum are unchanged (the rigid part
/// carries all of both), and the constraints `G v = 0` still hold (both parts satisfy them).
pub fn shape_damp(x: &[Vec3], v: &mut [Vec3], m: &[f64], ch: f64) {
    if ch <= 0.0 {
        return;
    }
    let p: Vec<Vec3> = v.iter().zip(m).map(|(v, m)| v * *m).collect();
    let (xc, vc, om) = rigid_fit(x, &p, m);
    let f = (-ch).exp();
    for (xi, vi) in x.iter().zip(v.iter_mut()) {
        let vr = vc + om.cross(&(xi - xc));
        *vi = vr + (*vi - vr) * f;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::rigid_motion::deformation_speed_of;

    #[test]
    fn shape_damping_keeps_momentum_and_damps_deformation() {
        let (x, mut v, m) = crate::geometry::rigid_motion::tests::cloud();
        let mom = |v: &[Vec3]| -> (Vec3, Vec3) {
            (
                v.iter().zip(&m).map(|(v, m)| v * *m).sum(),
                x.iter()
                    .zip(v)
                    .zip(&m)
                    .map(|((x, v), m)| x.cross(&(v * *m)))
                    .sum(),
            )
        };
        let (p0, l0) = mom(&v);
        let before = deformation_speed_of(&x, &v, &m);
        shape_damp(&x, &mut v, &m, 0.7);
        let (p1, l1) = mom(&v);
        assert!((p1 - p0).norm() < 1e-13 && (l1 - l0).norm() < 1e-13);
        let after = deformation_speed_of(&x, &v, &m);
        assert!(
            (after / before - (-0.7f64).exp()).abs() < 1e-12,
            "{before} {after}"
        );
    }
}
