//! Point-dipole model of coil–coil interaction (seed §3.4.1, §3.4.5).
//!
//! Far from a coil (distance `r` much larger than its size) its field is that of a magnetic
//! dipole `m = I_eff A`, and two coils interact as two dipoles (Schweighart's far-field model,
//! seed §3.4.1). The leading correction is `O((size/r)²)` relative.
//!
//! Conventions: `r` is always the displacement *from* the source dipole *to* the field point
//! (or to the dipole acted on), `r = r_j − r_i`. SI units: moments in A m², positions in m,
//! fields in T, forces in N, torques in N m. All functions are singular at `r = 0`; callers
//! must keep the dipoles apart (checked with `debug_assert!` only).

use std::f64::consts::PI;

use crate::{Vec3, MU0};

/// Magnetic dipole moment (A m²) of a planar coil: `m = I_eff A`, where `current_a_turns` is
/// the effective current `I_eff` = turns × current (A) and `area_vector_m2` the vector area
/// `A = ½ ∮ r × dl` (m², normal by the right-hand rule of the current).
pub fn dipole_moment(current_a_turns: f64, area_vector_m2: Vec3) -> Vec3 {
    area_vector_m2 * current_a_turns
}

/// Field (T) of a point dipole `m` (A m²) at displacement `r` (m) from the dipole:
///
/// `B = μ0/(4π) [ 3 r (m·r) / |r|⁵ − m / |r|³ ]`.
///
/// Precondition: `r ≠ 0`.
pub fn dipole_field(m: Vec3, r: Vec3) -> Vec3 {
    let r2 = r.norm_squared();
    debug_assert!(r2 > 0.0, "dipole_field: field point at the dipole");
    let inv_r = 1.0 / r2.sqrt();
    let inv_r3 = inv_r / r2;
    let inv_r5 = inv_r3 / r2;
    MU0 / (4.0 * PI) * (r * (3.0 * m.dot(&r) * inv_r5) - m * inv_r3)
}

/// Force (N) on dipole `m_j` from dipole `m_i` (A m²), with `r = r_j − r_i` (m) the
/// displacement from `i` to `j` (Schweighart, seed §3.4.1):
///
/// `F_j = 3μ0/(4π) [ (m_i·m_j) r/|r|⁵ + (m_i·r) m_j/|r|⁵ + (m_j·r) m_i/|r|⁵
///        − 5 (m_i·r)(m_j·r) r/|r|⁷ ]`.
///
/// This is `∇(m_j · B_i)` evaluated at `r_j`. It obeys Newton's third law,
/// `dipole_force(m_j, m_i, −r) = −dipole_force(m_i, m_j, r)`. For coaxial parallel moments it
/// is `−3 μ0 m_i m_j / (2π |r|⁴) r̂` (attractive), i.e. magnitude
/// `3 μ0 A_i A_j I_i I_j / (2π r⁴)`. Precondition: `r ≠ 0`.
pub fn dipole_force(m_i: Vec3, m_j: Vec3, r: Vec3) -> Vec3 {
    let r2 = r.norm_squared();
    debug_assert!(r2 > 0.0, "dipole_force: coincident dipoles");
    let inv_r = 1.0 / r2.sqrt();
    let inv_r5 = inv_r / (r2 * r2);
    let inv_r7 = inv_r5 / r2;
    let mi_r = m_i.dot(&r);
    let mj_r = m_j.dot(&r);
    let mi_mj = m_i.dot(&m_j);
    3.0 * MU0 / (4.0 * PI)
        * ((r * mi_mj + m_j * mi_r + m_i * mj_r) * inv_r5 - r * (5.0 * mi_r * mj_r * inv_r7))
}

/// Torque (N m) on a dipole `m_j` (A m²) in the field `b_at_j` (T) at its position, about the
/// dipole's own centre (seed §3.4.5): `τ = m_j × B`.
pub fn dipole_torque(m_j: Vec3, b_at_j: Vec3) -> Vec3 {
    m_j.cross(&b_at_j)
}

/// Moment (N m) about an arbitrary `point` (m) of the magnetic load on a rigid body carrying
/// dipole `m_j` (A m²) at `pos_j` (m), given the field `b_at_j` (T) and the force `f_j` (N)
/// acting there:
///
/// `τ_point = (pos_j − point) × F_j + m_j × B`.
///
/// The dipole torque `m_j × B` is a pure couple, so it adds unchanged to the moment about any
/// point (PHYSICS.md §4). With this definition the total moment of all mutual dipole loads
/// about any point vanishes (angular-momentum balance).
pub fn dipole_torque_about(point: Vec3, pos_j: Vec3, m_j: Vec3, b_at_j: Vec3, f_j: Vec3) -> Vec3 {
    (pos_j - point).cross(&f_j) + dipole_torque(m_j, b_at_j)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel_vec(a: Vec3, b: Vec3) -> f64 {
        (a - b).norm() / b.norm()
    }

    #[test]
    fn moment_is_current_times_area() {
        let m = dipole_moment(250.0, Vec3::new(0.0, 0.0, 2.0));
        assert_eq!(m, Vec3::new(0.0, 0.0, 500.0));
    }

    #[test]
    fn field_on_axis_and_equator() {
        let m = Vec3::new(0.0, 0.0, 3.0);
        let d = 2.0;
        // Axis: μ0 2m / (4π d³) along m; equator: −μ0 m / (4π d³).
        let b_axis = dipole_field(m, Vec3::new(0.0, 0.0, d));
        let b_eq = dipole_field(m, Vec3::new(d, 0.0, 0.0));
        let c = MU0 / (4.0 * PI * d * d * d);
        assert!(rel_vec(b_axis, m * (2.0 * c)) < 1e-15);
        assert!(rel_vec(b_eq, -m * c) < 1e-15);
    }

    #[test]
    fn field_matches_far_loop_field() {
        // A loop of radius R, current I, is a dipole m = I π R² ẑ far away.
        let (radius, current) = (0.5, 20.0);
        let m = dipole_moment(current, Vec3::new(0.0, 0.0, PI * radius * radius));
        let (rho, z) = (30.0, 40.0);
        let (b_rho, b_z) = crate::magnetics::exact::loop_radial_field(radius, current, rho, z);
        let b = dipole_field(m, Vec3::new(rho, 0.0, z));
        let err = rel_vec(b, Vec3::new(b_rho, 0.0, b_z));
        assert!(
            err < 10.0 * (radius / 50.0_f64).powi(2),
            "relative error {err}"
        );
    }

    #[test]
    fn force_is_gradient_of_energy() {
        let m_i = Vec3::new(0.3, -1.2, 2.0);
        let m_j = Vec3::new(-0.7, 0.4, 1.1);
        let r = Vec3::new(0.9, 1.3, -0.6);
        let f = dipole_force(m_i, m_j, r);
        let h = 1e-5;
        let mut grad = Vec3::zeros();
        for k in 0..3 {
            let mut e = Vec3::zeros();
            e[k] = h;
            let up = m_j.dot(&dipole_field(m_i, r + e));
            let dn = m_j.dot(&dipole_field(m_i, r - e));
            grad[k] = (up - dn) / (2.0 * h);
        }
        assert!(rel_vec(f, grad) < 1e-8, "{f} vs {grad}");
    }

    #[test]
    fn coaxial_parallel_moments_attract() {
        let (i1, a1, i2, a2) = (100.0, 0.8, 60.0, 1.5);
        let m1 = dipole_moment(i1, Vec3::new(0.0, 0.0, a1));
        let m2 = dipole_moment(i2, Vec3::new(0.0, 0.0, a2));
        let dir = Vec3::new(0.0, 0.0, 1.0);
        let d = 3.0;
        let f = dipole_force(m1, m2, dir * d);
        let expected = -3.0 * MU0 * m1.norm() * m2.norm() / (2.0 * PI * d.powi(4));
        assert!(rel_vec(f, dir * expected) < 1e-14, "{f}");
        // Seed form of the magnitude: 3 μ0 A1 A2 I1 I2 / (2π r⁴).
        let seed = 3.0 * MU0 * a1 * a2 * i1 * i2 / (2.0 * PI * d.powi(4));
        assert!((f.norm() - seed).abs() < 1e-14 * seed);
        // Same along an oblique axis when both moments lie along it.
        let u = Vec3::new(1.0, -2.0, 0.5).normalize();
        let f = dipole_force(u * 2.0, u * 5.0, u * d);
        let expected = -3.0 * MU0 * 10.0 / (2.0 * PI * d.powi(4));
        assert!(rel_vec(f, u * expected) < 1e-14, "{f}");
    }

    #[test]
    fn newtons_third_law() {
        let m_i = Vec3::new(1.0, 2.0, -0.5);
        let m_j = Vec3::new(-0.3, 0.8, 1.7);
        let r = Vec3::new(2.0, -1.0, 0.4);
        let f_j = dipole_force(m_i, m_j, r);
        let f_i = dipole_force(m_j, m_i, -r);
        assert!((f_i + f_j).norm() < 1e-15 * f_j.norm());
    }

    #[test]
    fn torque_is_m_cross_b() {
        let m = Vec3::new(1.0, 0.0, 0.0);
        let b = Vec3::new(0.0, 2.0, 0.0);
        assert_eq!(dipole_torque(m, b), Vec3::new(0.0, 0.0, 2.0));
        let p = Vec3::new(1.0, 1.0, 1.0);
        assert_eq!(
            dipole_torque_about(p, p, m, b, Vec3::new(5.0, 6.0, 7.0)),
            dipole_torque(m, b)
        );
    }

    #[test]
    fn angular_momentum_balance() {
        let pos_i = Vec3::new(0.4, -1.1, 0.7);
        let pos_j = Vec3::new(2.3, 0.5, -1.6);
        let m_i = Vec3::new(3.0, -1.0, 2.0);
        let m_j = Vec3::new(-0.5, 2.5, 1.2);
        let r = pos_j - pos_i;
        let f_j = dipole_force(m_i, m_j, r);
        let f_i = dipole_force(m_j, m_i, -r);
        let b_at_j = dipole_field(m_i, r);
        let b_at_i = dipole_field(m_j, -r);
        for point in [Vec3::zeros(), Vec3::new(-3.0, 4.0, 10.0)] {
            let t_j = dipole_torque_about(point, pos_j, m_j, b_at_j, f_j);
            let t_i = dipole_torque_about(point, pos_i, m_i, b_at_i, f_i);
            let scale = (pos_j - point).norm() * f_j.norm()
                + (pos_i - point).norm() * f_i.norm()
                + m_j.norm() * b_at_j.norm()
                + m_i.norm() * b_at_i.norm();
            assert!(
                (t_i + t_j).norm() < 1e-12 * scale,
                "{}",
                (t_i + t_j).norm() / scale
            );
        }
        // The couples alone do not balance: the force moment is needed.
        let couples = dipole_torque(m_i, b_at_i) + dipole_torque(m_j, b_at_j);
        assert!(couples.norm() > 1e-3 * (m_j.norm() * b_at_j.norm()));
    }
}
