//! Internal mechanics of a flexible coil (seed §3.4.6, PHYSICS.md §3): segment constraints
//! (inextensible or elastic), bending, deformation-only damping, contact.
//!
//! Nodes `x_i` carry lumped masses; segment `j` joins `x_j` and `x_{j+1}` with rest length `L_j`.
//! - Constraint `c_j = |x_{j+1} − x_j| − L_j`, gradient rows `G = ∂c/∂x`; the tension `σ_j` acts as
//!   `F = −Gᵀσ`. Inextensible: `c = 0` (σ a Lagrange multiplier). Elastic: `σ = EA c / L`.
//! - Bending: `U_b = Σ_i (EI / ℓ̄_i)(1 − t̂_{i−1}·t̂_i) = Σ_i ½ (EI/ℓ̄_i) |t̂_i − t̂_{i−1}|²`,
//!   `ℓ̄_i = (L_{i−1} + L_i)/2`; equal to `½ EI ∫ κ² ds` to second order in the turning angle.
//!   Wound on a circle of radius `R_n`: `U_b = Σ_i ½ (EI/ℓ̄_i)(θ_i − θ₀_i)²`, `θ₀_i = ℓ̄_i/R_n`.
//! - Damping: a Rayleigh dissipation `R = ½ Σ_i (c_b / 3.5 ℓ̄_i³) |(I − P_i) v_{i−2..i+2}|²`, where
//!   `P_i` projects the velocities of the node quintuple onto rigid motions of those five nodes.
//!   It is `½ c_b ∫ (∂κ/∂t)² ds` for bending, in and out of plane, and vanishes for every rigid
//!   motion, so the damping force `−D v` conserves linear and angular momentum exactly.
//! - Contact: non-adjacent parts of the wire (arc gap above `max(πa, 1.5 h)`) closer than
//!   `d̂ = 3a` repel with the barrier `U = κ_c (d − d̂)² ln((d̂ − 2a)/(d − 2a))`, infinite at the
//!   solid-wire distance `2a`; the integrator rejects any step that would bring them closer.

use crate::geometry::{near_pairs, segment_segment_distance, Polyline};
use crate::Vec3;

/// Constant parameters of the internal mechanics.
#[derive(Debug, Clone)]
pub struct Mechanics {
    /// Rest length of each segment (m).
    pub rest: Vec<f64>,
    /// Lumped node masses (kg).
    pub mass: Vec<f64>,
    /// Compliance `L_j/(EA)` of each segment (m/N); 0 when inextensible.
    pub compliance: Vec<f64>,
    /// Bending stiffness EI (N m²).
    pub ei: f64,
    /// Natural turning angle at each node (rad), `ℓ̄_i/R_n` for a winding wound on a circle of
    /// radius `R_n`; empty for a naturally straight winding.
    pub rest_turn: Vec<f64>,
    /// Bending viscosity `c_b` (N m² s).
    pub damping: f64,
    /// Rate of the mass-proportional damping of the velocity relative to rigid motion (1/s).
    pub shape_damping: f64,
    /// Kelvin-Voigt retardation time `τ = c_a / EA` of elastic segments (s): the tension is
    /// `σ = EA ε + c_a ε̇`; 0 for none (and for inextensible segments).
    pub kv_time: f64,
    /// Wire (bundle) radius a (m).
    pub wire_radius: f64,
    /// Contact barrier scale κ_c (N).
    pub contact_scale: f64,
}

impl Mechanics {
    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.mass.len()
    }

    /// True when there are no nodes.
    pub fn is_empty(&self) -> bool {
        self.mass.is_empty()
    }

    /// Mean segment length around node `i`, `ℓ̄_i` (m).
    pub fn node_length(&self, i: usize) -> f64 {
        let n = self.len();
        0.5 * (self.rest[(i + n - 1) % n] + self.rest[i])
    }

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
        for i in 0..n {
            let (idx, lbar) = self.quintuple(i);
            out.lbar.push(lbar);
            let pts = idx.map(|k| x[k]);
            out.q
                .push(nalgebra::SMatrix::<f64, 15, 15>::identity() - rigid_projector::<15>(&pts));
            out.idx.push(idx);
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
        for i in 0..n {
            let (idx, l) = self.quintuple(i);
            let w = self.damping / (3.5 * l * l * l);
            let pts = idx.map(|k| x[k]);
            let u = idx.map(|k| v[k]);
            for (q, r) in idx.iter().zip(rigid_residual(&pts, &u)) {
                f[*q] += r * w;
            }
        }
        f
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

    /// The arc-length gap beyond which two parts of the wire are non-adjacent (m):
    /// `max(πa, 1.5 h_max)` (a hairpin of radius a, or more than one segment between them).
    pub fn contact_gap(&self) -> f64 {
        let hmax = self.rest.iter().cloned().fold(0.0, f64::max);
        (std::f64::consts::PI * self.wire_radius).max(1.5 * hmax)
    }

    /// Segment pairs that may come within the barrier range `3a` while no node moves more than
    /// `margin` (m): non-adjacent (arc gap above `max(πa, 1.5 h_max)`) and closer than
    /// `3a + 2 margin` at `x`.
    pub fn contact_candidates(&self, x: &[Vec3], margin: f64) -> Vec<(usize, usize)> {
        let reach = 3.0 * self.wire_radius + 2.0 * margin;
        let coil = match Polyline::new(x.to_vec()) {
            Ok(c) => c,
            Err(_) => return Vec::new(),
        };
        let n = x.len();
        near_pairs(&coil, self.contact_gap(), reach)
            .into_iter()
            .filter(|&(i, j)| {
                segment_segment_distance(x[i], x[(i + 1) % n], x[j], x[(j + 1) % n]).0 < reach
            })
            .collect()
    }

    /// Contact pairs closer than the barrier range `3a`: (segment i, segment j, distance,
    /// closest-point parameters), among `cands` ([`Mechanics::contact_candidates`]) or, without
    /// them, all non-adjacent pairs.
    pub fn contact_pairs(
        &self,
        x: &[Vec3],
        cands: Option<&[(usize, usize)]>,
    ) -> Vec<(usize, usize, f64, f64, f64)> {
        let dhat = 3.0 * self.wire_radius;
        let n = x.len();
        let own;
        let cands = match cands {
            Some(c) => c,
            None => {
                own = self.contact_candidates(x, 0.0);
                &own
            }
        };
        cands
            .iter()
            .filter_map(|&(i, j)| {
                let (d, u, v) =
                    segment_segment_distance(x[i], x[(i + 1) % n], x[j], x[(j + 1) % n]);
                (d < dhat).then_some((i, j, d, u, v))
            })
            .collect()
    }

    /// Contact barrier energy (J) and force added to `f`; returns the energy.
    pub fn add_contact_force(&self, x: &[Vec3], f: &mut [Vec3]) -> f64 {
        self.add_contact_force_among(x, None, f)
    }

    /// [`Mechanics::add_contact_force`] over the candidate pairs `cands` only.
    pub fn add_contact_force_among(
        &self,
        x: &[Vec3],
        cands: Option<&[(usize, usize)]>,
        f: &mut [Vec3],
    ) -> f64 {
        let a = self.wire_radius;
        let (d0, dhat) = (2.0 * a, 3.0 * a);
        let n = x.len();
        let mut energy = 0.0;
        for (i, j, d, u, v) in self.contact_pairs(x, cands) {
            if d <= d0 {
                energy = f64::INFINITY;
                continue;
            }
            let k = self.contact_scale;
            let s = d - dhat;
            let lg = ((dhat - d0) / (d - d0)).ln();
            energy += k * s * s * lg;
            // dU/dd = k (2 s lg - s^2/(d - d0))
            let du = k * (2.0 * s * lg - s * s / (d - d0));
            let pi = x[i] + (x[(i + 1) % n] - x[i]) * u;
            let pj = x[j] + (x[(j + 1) % n] - x[j]) * v;
            let dir = (pi - pj) / d;
            let fi = -dir * du; // force on the i side, away from j when du < 0
            f[i] += fi * (1.0 - u);
            f[(i + 1) % n] += fi * u;
            f[j] -= fi * (1.0 - v);
            f[(j + 1) % n] -= fi * v;
        }
        energy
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
    pub fn blocks(&self, w: impl Fn(f64) -> f64) -> Vec<(usize, usize, nalgebra::Matrix3<f64>)> {
        let mut out = Vec::with_capacity(25 * self.idx.len());
        for ((idx, l), q) in self.idx.iter().zip(&self.lbar).zip(&self.q) {
            let wi = w(*l);
            for (ri, &r) in idx.iter().enumerate() {
                for (ci, &c) in idx.iter().enumerate() {
                    out.push((r, c, q.fixed_view::<3, 3>(3 * ri, 3 * ci) * wi));
                }
            }
        }
        out
    }
}

/// The turning angle between unit tangents `a` and `b` (rad, in [0, π]), by `atan2` (accurate
/// near 0 and π).
pub fn turning_angle(a: &Vec3, b: &Vec3) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

/// An orthonormal basis of the rigid velocity fields (translation and rotation) of `K` points
/// in `R^{3K}`, by modified Gram-Schmidt applied twice (so that the projector built from it
/// annihilates rigid motions to round-off); fewer than six vectors for collinear points.
pub fn rigid_basis<const D: usize>(p: &[Vec3]) -> Vec<nalgebra::SVector<f64, D>> {
    let k = p.len();
    debug_assert_eq!(3 * k, D);
    let c = p.iter().sum::<Vec3>() / k as f64;
    let scale = p
        .iter()
        .map(|q| (q - c).norm())
        .fold(0.0, f64::max)
        .max(1e-300);
    let mut basis: Vec<nalgebra::SVector<f64, D>> = Vec::with_capacity(6);
    let mut push = |v: nalgebra::SVector<f64, D>| {
        let mut w = v;
        for _ in 0..2 {
            for b in basis.iter() {
                w -= b * b.dot(&w);
            }
        }
        let nw = w.norm();
        if nw > 1e-9 * v.norm().max(1e-300) {
            basis.push(w / nw);
        }
    };
    for axis in 0..3 {
        let mut v = nalgebra::SVector::<f64, D>::zeros();
        for q in 0..k {
            v[3 * q + axis] = 1.0;
        }
        push(v);
    }
    for axis in 0..3 {
        let mut om = Vec3::zeros();
        om[axis] = 1.0;
        let mut v = nalgebra::SVector::<f64, D>::zeros();
        for (q, pq) in p.iter().enumerate() {
            let r = om.cross(&(pq - c)) / scale;
            v[3 * q] = r.x;
            v[3 * q + 1] = r.y;
            v[3 * q + 2] = r.z;
        }
        push(v);
    }
    basis
}

/// `u − P u` for the velocities `u` of the points `p`, `P` the orthogonal projector on their rigid
/// motions ([`rigid_projector`]), by the least-squares rigid fit: `V = mean u`,
/// `J ω = Σ r_k × (u_k − V)` with `J = Σ (|r_k|² I − r_k r_kᵀ)` about the centroid (a
/// pseudo-inverse below 1e-12 of the largest eigenvalue, as for collinear points).
pub fn rigid_residual<const K: usize>(p: &[Vec3; K], u: &[Vec3; K]) -> [Vec3; K] {
    let c = p.iter().sum::<Vec3>() / K as f64;
    let vm = u.iter().sum::<Vec3>() / K as f64;
    let mut j = nalgebra::Matrix3::<f64>::zeros();
    let mut tau = Vec3::zeros();
    for (pk, uk) in p.iter().zip(u) {
        let r = pk - c;
        j += nalgebra::Matrix3::identity() * r.norm_squared() - r * r.transpose();
        tau += r.cross(&(uk - vm));
    }
    let tr = j.trace();
    let det = j.determinant();
    let om = if tr > 0.0 && det > 1e-9 * tr * tr * tr {
        j.try_inverse().map_or(Vec3::zeros(), |ji| ji * tau)
    } else {
        let eig = j.symmetric_eigen();
        let lmax = eig.eigenvalues.amax();
        let mut om = Vec3::zeros();
        for k in 0..3 {
            let l = eig.eigenvalues[k];
            if l > 1e-12 * lmax {
                let e = eig.eigenvectors.column(k);
                om += e * (e.dot(&tau) / l);
            }
        }
        om
    };
    std::array::from_fn(|k| u[k] - vm - om.cross(&(p[k] - c)))
}

/// The `3K x 3K` orthogonal projector onto the rigid velocity fields of `K` points
/// ([`rigid_basis`]).
pub fn rigid_projector<const D: usize>(p: &[Vec3]) -> nalgebra::SMatrix<f64, D, D> {
    let mut proj = nalgebra::SMatrix::<f64, D, D>::zeros();
    for b in &rigid_basis::<D>(p) {
        proj += b * b.transpose();
    }
    proj
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mech(n: usize, ei: f64) -> (Mechanics, Vec<Vec3>) {
        let x: Vec<Vec3> = (0..n)
            .map(|i| {
                let t = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
                Vec3::new(
                    0.5 * t.cos() * (1.0 + 0.1 * (2.0 * t).cos()),
                    0.4 * t.sin(),
                    0.05 * (3.0 * t).sin(),
                )
            })
            .collect();
        let rest = (0..n).map(|j| (x[(j + 1) % n] - x[j]).norm()).collect();
        (
            Mechanics {
                rest,
                mass: vec![0.01; n],
                compliance: vec![0.0; n],
                ei,
                rest_turn: Vec::new(),
                damping: 0.01,
                shape_damping: 0.0,
                kv_time: 0.0,
                wire_radius: 0.002,
                contact_scale: 1.0,
            },
            x,
        )
    }

    #[test]
    fn bending_force_is_minus_gradient() {
        let (m, x) = mech(24, 0.3);
        let mut f = vec![Vec3::zeros(); x.len()];
        m.add_bending_force(&x, &mut f);
        let h = 1e-6;
        for i in [0usize, 5, 17] {
            for c in 0..3 {
                let mut xp = x.clone();
                let mut xm = x.clone();
                xp[i][c] += h;
                xm[i][c] -= h;
                let g = (m.bending_energy(&xp) - m.bending_energy(&xm)) / (2.0 * h);
                assert!(
                    (f[i][c] + g).abs() < 1e-6 * (1.0 + g.abs()),
                    "{i} {c}: {} vs {}",
                    f[i][c],
                    -g
                );
            }
        }
    }

    #[test]
    fn natural_curvature_force_is_minus_gradient_and_a_wound_circle_is_free() {
        let (mut m, x) = mech(24, 0.3);
        let n = x.len();
        let len: f64 = m.rest.iter().sum();
        m.rest_turn = (0..n)
            .map(|i| m.node_length(i) * 2.0 * std::f64::consts::PI / len)
            .collect();
        let mut f = vec![Vec3::zeros(); n];
        m.add_bending_force(&x, &mut f);
        let h = 1e-6;
        for i in [0usize, 5, 17] {
            for c in 0..3 {
                let (mut xp, mut xm) = (x.clone(), x.clone());
                xp[i][c] += h;
                xm[i][c] -= h;
                let g = (m.bending_energy(&xp) - m.bending_energy(&xm)) / (2.0 * h);
                assert!((f[i][c] + g).abs() < 1e-6 * (1.0 + g.abs()), "{i} {c}");
            }
        }
        // the regular polygon wound on its own circle: no bending energy, no force
        let r = 0.5;
        let xc: Vec<Vec3> = (0..n)
            .map(|i| {
                let t = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
                Vec3::new(r * t.cos(), r * t.sin(), 0.0)
            })
            .collect();
        let mut mc = m.clone();
        mc.rest = (0..n).map(|j| (xc[(j + 1) % n] - xc[j]).norm()).collect();
        let lc: f64 = mc.rest.iter().sum();
        mc.rest_turn = (0..n)
            .map(|i| mc.node_length(i) * 2.0 * std::f64::consts::PI / lc)
            .collect();
        assert!(mc.bending_energy(&xc).abs() < 1e-20);
        let mut fc = vec![Vec3::zeros(); n];
        mc.add_bending_force(&xc, &mut fc);
        assert!(fc.iter().all(|v| v.norm() < 1e-9), "{:?}", fc[0]);
    }

    #[test]
    fn bending_hessian_matches_the_force_derivative_on_a_smooth_curve() {
        // Gauss-Newton drops terms of the order of the turning angle (2π/64 here)
        let (m, x) = mech(64, 0.3);
        let blocks = m.bending_hessian(&x);
        let mut f0 = vec![Vec3::zeros(); x.len()];
        m.add_bending_force(&x, &mut f0);
        let (node, c, h) = (7usize, 1usize, 1e-7);
        let mut xp = x.clone();
        xp[node][c] += h;
        let mut f1 = vec![Vec3::zeros(); x.len()];
        m.add_bending_force(&xp, &mut f1);
        let mut hcol = vec![Vec3::zeros(); x.len()];
        for (r, col, b) in &blocks {
            if *col == node {
                hcol[*r] += b.column(c).into_owned();
            }
        }
        let scale = hcol.iter().map(|v| v.norm()).fold(0.0, f64::max);
        for i in 0..x.len() {
            let fd = -(f1[i] - f0[i]) / h;
            assert!(
                (fd - hcol[i]).norm() < 0.15 * scale,
                "node {i}: {fd} vs {}",
                hcol[i]
            );
        }
    }

    #[test]
    fn damping_annihilates_rigid_motion() {
        let (m, x) = mech(16, 0.0);
        let blocks = m.damping_blocks(&m.quintuples(&x));
        let om = Vec3::new(0.3, -1.2, 0.7);
        let vt = Vec3::new(1.0, 2.0, -0.5);
        let v: Vec<Vec3> = x.iter().map(|r| vt + om.cross(r)).collect();
        let mut dv = vec![Vec3::zeros(); x.len()];
        for (r, c, b) in &blocks {
            dv[*r] += b * v[*c];
        }
        let scale: f64 = blocks.iter().map(|(_, _, b)| b.norm()).fold(0.0, f64::max);
        for d in dv {
            assert!(d.norm() < 1e-9 * scale, "{}", d.norm());
        }
    }

    #[test]
    fn damping_force_equals_the_damping_matrix() {
        let (m, x) = mech(16, 0.0);
        let blocks = m.damping_blocks(&m.quintuples(&x));
        let v: Vec<Vec3> = (0..x.len())
            .map(|i| Vec3::new((i as f64).sin(), (0.7 * i as f64).cos(), 0.1 * i as f64))
            .collect();
        let mut dv = vec![Vec3::zeros(); x.len()];
        for (r, c, b) in &blocks {
            dv[*r] += b * v[*c];
        }
        let f = m.damping_force(&x, &v);
        let scale = dv.iter().map(|d| d.norm()).fold(0.0, f64::max);
        for (a, b) in f.iter().zip(&dv) {
            assert!((a - b).norm() < 1e-12 * scale, "{a} vs {b}");
        }
    }

    #[test]
    fn contact_force_is_minus_gradient() {
        // two parallel straight runs 2.5a apart, joined far away
        let a = 0.002;
        let mut x = Vec::new();
        for k in 0..20 {
            x.push(Vec3::new(0.01 * k as f64, 0.0, 0.0));
        }
        for k in (0..20).rev() {
            x.push(Vec3::new(
                0.01 * k as f64 + 0.003,
                2.5 * a,
                0.0001 * k as f64,
            ));
        }
        let rest = (0..x.len())
            .map(|j| (x[(j + 1) % x.len()] - x[j]).norm())
            .collect();
        let m = Mechanics {
            rest,
            mass: vec![0.01; x.len()],
            compliance: vec![0.0; x.len()],
            ei: 0.0,
            rest_turn: Vec::new(),
            damping: 0.0,
            shape_damping: 0.0,
            kv_time: 0.0,
            wire_radius: a,
            contact_scale: 1.0,
        };
        let mut f = vec![Vec3::zeros(); x.len()];
        let e0 = m.add_contact_force(&x, &mut f);
        assert!(e0 > 0.0 && e0.is_finite());
        let h = 1e-8;
        let i = 10;
        let mut xp = x.clone();
        xp[i].y += h;
        let mut xm = x.clone();
        xm[i].y -= h;
        let mut tmp = vec![Vec3::zeros(); x.len()];
        let g =
            (m.add_contact_force(&xp, &mut tmp) - m.add_contact_force(&xm, &mut tmp)) / (2.0 * h);
        assert!(
            (f[i].y + g).abs() < 1e-4 * g.abs().max(1e-9),
            "{} vs {}",
            f[i].y,
            -g
        );
        assert!(f[i].y < 0.0, "the lower run is pushed away from the upper");
    }
}
