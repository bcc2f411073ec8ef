//! Segment rows of the flexible coil: the length constraints `c_j = |x_{j+1} − x_j| − L_j`
//! (inextensible, or elastic with compliance `α_j = L_j/EA`), their directions, the elastic
//! energy and the geometric stiffness of the tensions.

use super::Mechanics;
use crate::Vec3;

impl Mechanics {
    /// Constraint values `c_j = |e_j| − L_j` (m).
    pub fn constraint(&self, x: &[Vec3]) -> Vec<f64> {
        let n = x.len();
        (0..n)
            .map(|j| (x[(j + 1) % n] - x[j]).norm() - self.rest[j])
            .collect()
    }

    /// Unit segment directions `ê_j` (the nonzero block of row j of G: −ê at node j, +ê at j+1).
    pub fn directions(x: &[Vec3]) -> Vec<Vec3> {
        let n = x.len();
        (0..n)
            .map(|j| (x[(j + 1) % n] - x[j]).normalize())
            .collect()
    }

    /// Elastic energy of the segments (J): `Σ c_j² / (2 α_j)` over elastic segments.
    pub fn elastic_energy(&self, x: &[Vec3]) -> f64 {
        self.constraint(x)
            .iter()
            .zip(&self.compliance)
            .filter(|(_, &a)| a > 0.0)
            .map(|(c, a)| c * c / (2.0 * a))
            .sum()
    }

    /// Geometric stiffness of the segment tensions `σ` (N) at `x`, `(σ_j/|e_j|)(I − ê_j ê_jᵀ)`
    /// coupling nodes j and j+1 (compressive tensions give zero, so the blocks stay positive
    /// semi-definite): four blocks per segment, always present so that the pattern is fixed.
    pub fn geometric_blocks(
        &self,
        x: &[Vec3],
        sigma: &[f64],
    ) -> Vec<(usize, usize, nalgebra::Matrix3<f64>)> {
        let n = x.len();
        let mut out = Vec::with_capacity(4 * n);
        for j in 0..n {
            let k = (j + 1) % n;
            let e = x[k] - x[j];
            let len = e.norm();
            let t = e / len;
            let s = sigma.get(j).copied().unwrap_or(0.0).max(0.0) / len;
            let b = (nalgebra::Matrix3::identity() - t * t.transpose()) * s;
            out.extend([(j, j, b), (k, k, b), (j, k, -b), (k, j, -b)]);
        }
        out
    }
}
