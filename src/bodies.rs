//! Rigid coils moving with a flexible coil in the Expand integrator: a mixed system.
//!
//! A rigid coil is the same [`crate::rigid::Body`] as in the rigid modes (the Core node loop
//! moved by its centre and a unit quaternion, seed §3.1.2), here `Free` (6 DoF) or `Fixed`.
//! Inside [`crate::integrate::ExpandModel::step`] it takes the Strang splitting's two magnetic
//! half kicks with the flexible coil (`v += h/2 F/M`, `L += h/2 τ`, L the angular momentum about
//! the centre of mass) and drifts freely in between (`c += h v`, `q ← exp(h ω_mid) q`,
//! `ω = I_world⁻¹ L`, the rotation rate at the half-drift attitude): kick-drift-kick, second
//! order, momentum and angular momentum exact. The node forces come from the same Biot-Savart
//! engine ([`crate::magnetics::mutual::mutual_force`]) and are reduced to the body's force and
//! torque by virtual work; the force on a body is minus the force it exerts, and its torque
//! follows from the same node forces, so Newton's third law (and with it the total linear and
//! angular momentum) holds to round-off.

use crate::geometry::Polyline;
use crate::magnetics::mutual::{mutual_force, mutual_inductance};
use crate::rigid::{Body, BodyState, Joint};
use crate::Vec3;
use nalgebra::UnitQuaternion;

/// Rotation of a body state.
pub fn rotation(s: &BodyState) -> UnitQuaternion<f64> {
    crate::rigid::quat(&s.q)
}

/// Angular velocity (rad/s, world axes) `I_world⁻¹ L` at attitude `rot`.
fn omega_at(b: &Body, s: &BodyState, rot: &UnitQuaternion<f64>) -> Vec3 {
    b.inertia_world(rot)
        .try_inverse()
        .map(|m| m * Vec3::from(s.spin))
        .unwrap_or_default()
}

/// Angular velocity (rad/s, world axes).
pub fn omega(b: &Body, s: &BodyState) -> Vec3 {
    omega_at(b, s, &rotation(s))
}

/// World node positions (m).
pub fn nodes(b: &Body, s: &BodyState) -> Vec<Vec3> {
    let rot = rotation(s);
    let c = Vec3::from(s.c);
    b.local.iter().map(|r| c + rot * r).collect()
}

/// Kick: `v += dt F/M`, `L += dt τ` (free bodies).
pub fn kick(b: &Body, s: &mut BodyState, force: Vec3, torque: Vec3, dt: f64) {
    if b.joint != Joint::Free {
        return;
    }
    s.v = (Vec3::from(s.v) + force * (dt / b.mass_kg)).into();
    s.spin = (Vec3::from(s.spin) + torque * dt).into();
}

/// Free drift over `h` (s); returns the rotation vector of the step (rad, world axes).
pub fn drift(b: &Body, s: &mut BodyState, h: f64) -> Vec3 {
    if b.joint != Joint::Free {
        return Vec3::zeros();
    }
    s.c = (Vec3::from(s.c) + Vec3::from(s.v) * h).into();
    let q0 = rotation(s);
    let w0 = omega_at(b, s, &q0);
    let q_half = UnitQuaternion::from_scaled_axis(w0 * (0.5 * h)) * q0;
    let theta = omega_at(b, s, &q_half) * h;
    let q1 = UnitQuaternion::from_scaled_axis(theta) * q0;
    s.q = crate::rigid::quat_arr(&q1);
    theta
}

/// Kinetic energy `½ M v² + ½ L·ω` (J).
pub fn kinetic(b: &Body, s: &BodyState) -> f64 {
    if b.joint != Joint::Free {
        return 0.0;
    }
    0.5 * b.mass_kg * Vec3::from(s.v).norm_squared() + 0.5 * Vec3::from(s.spin).dot(&omega(b, s))
}

/// Linear and angular momentum (about the origin) of a body (kg m/s, kg m²/s).
pub fn momentum(b: &Body, s: &BodyState) -> (Vec3, Vec3) {
    if b.joint != Joint::Free {
        return (Vec3::zeros(), Vec3::zeros());
    }
    let p = Vec3::from(s.v) * b.mass_kg;
    (p, Vec3::from(s.c).cross(&p) + Vec3::from(s.spin))
}

/// Magnetic interactions of the flexible coil `flex` (effective current `i_flex`, A) with the
/// bodies and of the bodies with each other: the node forces on the flexible coil are added
/// to `f` (N), and each body's force (N) and torque about its centre (N m) are returned.
pub fn interactions(
    flex: &Polyline,
    i_flex: f64,
    order: usize,
    bodies: &[Body],
    states: &[BodyState],
    f: &mut [Vec3],
) -> crate::error::Result<Vec<(Vec3, Vec3)>> {
    let polys = bodies
        .iter()
        .zip(states)
        .map(|(b, s)| Polyline::new_named(nodes(b, s), &b.name))
        .collect::<crate::error::Result<Vec<_>>>()?;
    let mut out = vec![(Vec3::zeros(), Vec3::zeros()); bodies.len()];
    for (k, (b, p)) in bodies.iter().zip(&polys).enumerate() {
        let c = Vec3::from(states[k].c);
        let m = mutual_force(flex, i_flex, p, b.current_eff_a, order, c);
        for (fi, (mi, xi)) in f.iter_mut().zip(m.node_force.iter().zip(flex.nodes())) {
            *fi += mi;
            out[k].0 -= mi;
            out[k].1 -= (xi - c).cross(mi);
        }
    }
    for a in 0..bodies.len() {
        for b in a + 1..bodies.len() {
            let ca = Vec3::from(states[a].c);
            let cb = Vec3::from(states[b].c);
            let m = mutual_force(
                &polys[a],
                bodies[a].current_eff_a,
                &polys[b],
                bodies[b].current_eff_a,
                bodies[a].quadrature,
                ca,
            );
            out[a].0 += m.force;
            out[a].1 += m.torque;
            out[b].0 -= m.force;
            // Σ (x_a − c_b) × f_a = τ_a + (c_a − c_b) × F_a
            out[b].1 -= m.torque + (ca - cb).cross(&m.force);
        }
    }
    Ok(out)
}

/// The smallest centre-line distance (m) between different coils (the flexible coil's nodes
/// `flex` and the bodies), with the pair's coil indices (0 = the flexible coil).
pub fn clearance(flex: &[Vec3], bodies: &[Body], states: &[BodyState]) -> (f64, usize, usize) {
    let mut loops = vec![flex.to_vec()];
    loops.extend(bodies.iter().zip(states).map(|(b, s)| nodes(b, s)));
    let mut best = (f64::INFINITY, 0, 0);
    for a in 0..loops.len() {
        for b in a + 1..loops.len() {
            let (la, lb) = (&loops[a], &loops[b]);
            for i in 0..la.len() {
                let (p0, p1) = (la[i], la[(i + 1) % la.len()]);
                for j in 0..lb.len() {
                    let (q0, q1) = (lb[j], lb[(j + 1) % lb.len()]);
                    let d = crate::geometry::segment_segment_distance(p0, p1, q0, q1).0;
                    if d < best.0 {
                        best = (d, a, b);
                    }
                }
            }
        }
    }
    best
}

/// Mutual magnetic energy `Σ I_a I_b M_ab` over the pairs of coils (flexible coil first), in J.
pub fn mutual_energy(
    flex: &Polyline,
    i_flex: f64,
    order: usize,
    bodies: &[Body],
    states: &[BodyState],
) -> crate::error::Result<f64> {
    let mut polys = vec![(flex.clone(), i_flex)];
    for (b, s) in bodies.iter().zip(states) {
        polys.push((Polyline::new_named(nodes(b, s), &b.name)?, b.current_eff_a));
    }
    let mut e = 0.0;
    for a in 0..polys.len() {
        for b in a + 1..polys.len() {
            e += polys[a].1 * polys[b].1 * mutual_inductance(&polys[a].0, &polys[b].0, order);
        }
    }
    Ok(e)
}
