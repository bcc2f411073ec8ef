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
/// `J ω = Σ r_k × (u_k − V)` with `J = Σ (|r_k|² I − r_k r_kᵀ)` about the centroid. When `J` is
/// near-singular (nearly collinear points, `det J ≤ 1e-9 (tr J)³`) the projection is taken on
/// the Gram-Schmidt basis of [`rigid_basis`] instead ([`rigid_residual_basis`]), the very
/// projector of the Newton matrix's damping blocks.
///
/// Why not an eigen-decomposition of `J` there (as before issue 21): nalgebra's
/// `symmetric_eigen` returned a wrong decomposition (reconstruction error 27% of `‖J‖`, the
/// smallest eigenvector 11° off the chord) for the inertia of a nearly straight planar
/// quintuple, whose two large eigenvalues are equal to 4e-12 relative and whose small one is
/// 4e-9 of them (compare dimforge/nalgebra#1109). Divided by that small eigenvalue, the error
/// made `ω` ~1e6 rad/s: the damping force of a straightening run of wire was ~1e7 N instead of
/// ~10 N, not even dissipative (`v·D v < 0`), and disagreed with the Newton matrix. That is
/// what broke the flower folds where their lobes pull straight (issue 21).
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
    if !(tr > 0.0 && det > 1e-9 * tr * tr * tr) {
        return rigid_residual_basis(p, u);
    }
    let Some(ji) = j.try_inverse() else {
        return rigid_residual_basis(p, u);
    };
    let om = ji * tau;
    let mut res: [Vec3; K] = std::array::from_fn(|k| u[k] - vm - om.cross(&(p[k] - c)));
    // one step of iterative refinement: the normal equations square the fit's condition
    // number, so ω carries an error ~1e-16 cond(J) (1e-8 of |u| near the threshold), which
    // for a nearly rigid motion exceeds the residual itself and made `u·(u − P u)` negative
    // (the bending viscosity creating energy); the residual's own torque and mean
    // correct it to round-off
    let vr = res.iter().sum::<Vec3>() / K as f64;
    let tr: Vec3 = p
        .iter()
        .zip(&res)
        .map(|(pk, rk)| (pk - c).cross(&(rk - vr)))
        .sum();
    let dom = ji * tr;
    for (rk, pk) in res.iter_mut().zip(p) {
        *rk -= vr + dom.cross(&(pk - c));
    }
    res
}

/// `u − P u` with `P` built from the orthonormal rigid basis of the points `p`: the same
/// candidate fields, order and drop threshold as [`rigid_basis`] (translations, then rotations
/// about the centroid scaled by the largest distance from it; modified Gram-Schmidt twice; a
/// field kept when above 1e-9 of its length), so that it equals [`rigid_projector`]'s to
/// round-off, for any `K` and any (collinear, coincident) points. Exactly an orthogonal
/// projection: `u·(u − P u) = |u − P u|² ≥ 0`.
pub fn rigid_residual_basis<const K: usize>(p: &[Vec3; K], u: &[Vec3; K]) -> [Vec3; K] {
    let c = p.iter().sum::<Vec3>() / K as f64;
    let scale = p
        .iter()
        .map(|q| (q - c).norm())
        .fold(0.0, f64::max)
        .max(1e-300);
    let dot =
        |a: &[Vec3; K], b: &[Vec3; K]| -> f64 { a.iter().zip(b).map(|(x, y)| x.dot(y)).sum() };
    let mut basis: Vec<[Vec3; K]> = Vec::with_capacity(6);
    let mut push = |v: [Vec3; K]| {
        let mut w = v;
        for _ in 0..2 {
            for b in basis.iter() {
                let d = dot(b, &w);
                for (wk, bk) in w.iter_mut().zip(b) {
                    *wk -= bk * d;
                }
            }
        }
        let nw = dot(&w, &w).sqrt();
        if nw > 1e-9 * dot(&v, &v).sqrt().max(1e-300) {
            basis.push(w.map(|x| x / nw));
        }
    };
    for axis in 0..3 {
        let mut e = Vec3::zeros();
        e[axis] = 1.0;
        push([e; K]);
    }
    for axis in 0..3 {
        let mut om = Vec3::zeros();
        om[axis] = 1.0;
        push(std::array::from_fn(|k| om.cross(&(p[k] - c)) / scale));
    }
    let mut r = *u;
    for b in &basis {
        let d = dot(b, u);
        for (rk, bk) in r.iter_mut().zip(b) {
            *rk -= bk * d;
        }
    }
    r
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

    #[test]
    fn rigid_residual_of_a_nearly_straight_quintuple_is_its_projection() {
        // positions and velocities of the quintuple whose damping force broke the 8-lobe flower
        // at t = 0.8114 s (issue 21): nearly collinear in z = 0 (det J = 4e-9 of (tr J)³),
        // where an eigen-decomposition of J returned ω ~ 1e6 rad/s and u·(u − Pu) < 0
        let p = [
            [
                4.924548272374096,
                -0.49072341491745286,
                -2.6238360368965787e-8,
            ],
            [
                4.925061633727763,
                -0.4753913087311852,
                1.4794697934567761e-8,
            ],
            [4.925573813181922, -0.46005917145791997, 5.80238189563048e-8],
            [
                4.926084338191853,
                -0.4447269885456163,
                1.1218984652561707e-7,
            ],
            [4.926592589485374, -0.429394740906056, 1.7969836195566634e-7],
        ]
        .map(Vec3::from);
        let u = [
            [
                -5.42116592571169,
                -0.036957670720007246,
                -9.543839263792862e-5,
            ],
            [-5.5337159441164, -0.03318918457290155, -9.44771796700406e-5],
            [
                -5.640551647934832,
                -0.029620272321878447,
                -9.629654601792825e-5,
            ],
            [
                -5.741483814965774,
                -0.02625947268831589,
                -8.042445692290926e-5,
            ],
            [
                -5.836367242586606,
                -0.023114165874163727,
                -5.306776687651151e-5,
            ],
        ]
        .map(Vec3::from);
        let r = rigid_residual(&p, &u);
        // the residual of the orthogonal projector of the Newton matrix's damping blocks
        let proj = rigid_projector::<15>(&p);
        let uv =
            nalgebra::SVector::<f64, 15>::from_iterator(u.iter().flat_map(|v| v.iter().copied()));
        let want = uv - proj * uv;
        let scale = uv.norm();
        for k in 0..5 {
            for c in 0..3 {
                assert!(
                    (r[k][c] - want[3 * k + c]).abs() < 1e-9 * scale,
                    "{k} {c}: {} vs {}",
                    r[k][c],
                    want[3 * k + c]
                );
            }
        }
        // a projection: dissipative, u·(u − Pu) = |u − Pu|², and no larger than u
        let q: f64 = (0..5).map(|k| u[k].dot(&r[k])).sum();
        let rr: f64 = (0..5).map(|k| r[k].norm_squared()).sum();
        assert!(
            q >= 0.0 && (q - rr).abs() <= 1e-9 * scale * scale,
            "{q} {rr}"
        );
        assert!(rr.sqrt() <= scale, "{rr}");
        // exactly collinear points too (the rotation about the line is not a motion)
        let line = std::array::from_fn::<Vec3, 5, _>(|k| Vec3::new(0.01 * k as f64, 0.0, 0.0));
        let r = rigid_residual(&line, &u);
        let q: f64 = (0..5).map(|k| u[k].dot(&r[k])).sum();
        let rr: f64 = (0..5).map(|k| r[k].norm_squared()).sum();
        assert!(
            q >= 0.0 && (q - rr).abs() <= 1e-9 * scale * scale,
            "{q} {rr}"
        );
    }

    #[test]
    fn a_nearly_rigid_motion_of_a_nearly_straight_quintuple_dissipates() {
        // a 0.1 m run of five points 2.5e-5 m off its line (det J / (tr J)³ ≈ 2e-8, above the
        // basis threshold), moving rigidly at 3 m/s and 30 rad/s plus a 1e-6 m/s deformation:
        // without refinement the fit's ω erred by ~1e-8 of |u|, which gave u·(u − Pu) ≈
        // −4.6e-9 |u|² where |u − Pu|² ≈ 1e-12 (the bending viscosity creating energy in the
        // half fold, step rejected at every length down to 1e-14 s)
        let p: [Vec3; 5] = std::array::from_fn(|k| {
            let s = 0.025 * k as f64;
            let off = [0.3, -0.7, 0.9, -0.2, 0.5][k] * 2.5e-5;
            Vec3::new(0.2 + 0.8 * s, -0.1 + 0.6 * s, 0.0) + Vec3::new(-0.6, 0.8, 0.0) * off
        });
        let (v, w) = (Vec3::new(1.0, -2.0, 1.5), Vec3::new(-10.0, 25.0, 12.0));
        let d = [
            [0.4, -0.9, 0.1],
            [-0.3, 0.2, 0.8],
            [0.9, 0.5, -0.6],
            [-0.7, -0.1, 0.3],
            [0.2, 0.6, -0.4],
        ];
        let u: [Vec3; 5] = std::array::from_fn(|k| v + w.cross(&p[k]) + Vec3::from(d[k]) * 1e-6);
        let r = rigid_residual(&p, &u);
        let rb = rigid_residual_basis(&p, &u);
        let nu: f64 = u.iter().map(|x| x.norm_squared()).sum::<f64>().sqrt();
        let q: f64 = (0..5).map(|k| u[k].dot(&r[k])).sum();
        let rr: f64 = (0..5).map(|k| r[k].norm_squared()).sum();
        // round-off of u·r: ~1e-16 |u| |r|
        assert!(
            q >= 0.0 && (q - rr).abs() <= 1e-13 * nu * rr.sqrt(),
            "{q:e} vs {rr:e}"
        );
        for k in 0..5 {
            assert!(
                (r[k] - rb[k]).norm() <= 1e-13 * nu,
                "{k}: {} vs {}",
                r[k],
                rb[k]
            );
        }
    }
}
