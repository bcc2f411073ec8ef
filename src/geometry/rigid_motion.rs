//! Rigid motions of point sets: the best rigid fit of a mass-weighted nodal field, its removal,
//! the deformation speed (node speed against the best rigid motion), and orthonormal bases and
//! projectors of the rigid velocity fields of a few points.

use crate::Vec3;
use nalgebra::Matrix3;

/// The rigid-body field carrying the totals of a mass-weighted nodal field `p_i` (momenta
/// `m_i v_i`, or forces): the centre of mass `x_c`, the mean `ū = Σ p / Σ m` and the angular
/// rate `ω = J⁻¹ Σ (x_i − x_c) × p_i` (`J` the inertia tensor about `x_c`; pseudo-inverse, so a
/// collinear set is handled). The rigid field per unit mass at node i is `ū + ω × (x_i − x_c)`.
pub fn rigid_fit(x: &[Vec3], p: &[Vec3], m: &[f64]) -> (Vec3, Vec3, Vec3) {
    let mt: f64 = m.iter().sum();
    let xc: Vec3 = x.iter().zip(m).map(|(x, m)| x * *m).sum::<Vec3>() / mt;
    let mean: Vec3 = p.iter().sum::<Vec3>() / mt;
    let mut j = Matrix3::zeros();
    let mut l = Vec3::zeros();
    for ((xi, pi), mi) in x.iter().zip(p).zip(m) {
        let r = xi - xc;
        j += (Matrix3::identity() * r.norm_squared() - r * r.transpose()) * *mi;
        l += r.cross(&(pi - mean * *mi));
    }
    let om = j
        .svd(true, true)
        .solve(&l, 1e-12 * j.norm())
        .unwrap_or_else(|_| Vec3::zeros());
    (xc, mean, om)
}

/// Remove the net force and net torque (about the centre of mass) from a nodal force field by
/// subtracting `m_i (a + α × (x_i − x_c))`, the rigid-body field that carries them.
pub fn remove_rigid(f: &mut [Vec3], x: &[Vec3], m: &[f64]) {
    let (xc, a, alpha) = rigid_fit(x, f, m);
    for ((fi, xi), mi) in f.iter_mut().zip(x).zip(m) {
        *fi -= (a + alpha.cross(&(xi - xc))) * *mi;
    }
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

/// Largest node speed (m/s) of positions `x` (m), velocities `v` (m/s), masses `m` (kg)
/// relative to their best rigid motion: the flexible coil's deformation speed.
pub fn deformation_speed_of(x: &[Vec3], v: &[Vec3], m: &[f64]) -> f64 {
    speed_against_rigid_fit(x, v, m, &[])
}

/// Largest speed (m/s) of the nodes `x, v` and of the further points `others` (position,
/// velocity) relative to the rigid motion best fitting the nodes (masses `m`).
pub fn speed_against_rigid_fit(x: &[Vec3], v: &[Vec3], m: &[f64], others: &[(Vec3, Vec3)]) -> f64 {
    let p: Vec<Vec3> = v.iter().zip(m).map(|(v, m)| v * *m).collect();
    let (xc, vc, om) = rigid_fit(x, &p, m);
    x.iter()
        .zip(v)
        .map(|(xi, vi)| (*xi, *vi))
        .chain(others.iter().copied())
        .map(|(xi, vi)| (vi - vc - om.cross(&(xi - xc))).norm())
        .fold(0.0, f64::max)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// Nine points off a line, with velocities and masses.
    pub(crate) fn cloud() -> (Vec<Vec3>, Vec<Vec3>, Vec<f64>) {
        let x: Vec<Vec3> = (0..9)
            .map(|i| {
                let t = i as f64;
                Vec3::new(t.cos(), (1.3 * t).sin(), 0.2 * t)
            })
            .collect();
        let v: Vec<Vec3> = (0..9)
            .map(|i| Vec3::new((i as f64).sin(), 0.5, -(i as f64) * 0.1))
            .collect();
        let m: Vec<f64> = (0..9).map(|i| 1.0 + 0.1 * i as f64).collect();
        (x, v, m)
    }

    #[test]
    fn remove_rigid_leaves_no_net_force_or_torque() {
        let (x, mut f, m) = cloud();
        remove_rigid(&mut f, &x, &m);
        let net: Vec3 = f.iter().sum();
        let tq: Vec3 = x.iter().zip(&f).map(|(x, f)| x.cross(f)).sum();
        assert!(net.norm() < 1e-13 && tq.norm() < 1e-13, "{net} {tq}");
    }
}
