//! Rigid coils moving with a flexible coil in the Expand integrator: a mixed system.
//!
//! A rigid coil is the same [`crate::system::rigid::Body`] as in the rigid modes (the Core node loop
//! moved by its centre and a unit quaternion, seed §3.1.2, or along its axis), collected with
//! its tethers in a [`RigidSystem`]. Inside [`crate::system::flexible::ExpandModel::step`] it takes
//! the Strang splitting's two half kicks by the flexible coil's forces and, between them, the
//! implicit midpoint stage of the rigid coils ([`RigidSystem::stage`]: the forces among them,
//! tethers, free rotation): the same stage that moves a rigid-only system. The node forces come from the same Biot-Savart engine
//! ([`crate::magnetics::mutual::mutual_force`]) and are reduced to the body's force and moment
//! about its reference point by virtual work; the force on a body is minus the force it
//! exerts, and its moment follows from the same node forces, so Newton's third law (and with it
//! the total linear and angular momentum) holds to round-off.

use crate::geometry::Polyline;
use crate::magnetics::mutual::{mutual_force_with, mutual_inductance_with};
use crate::system::rigid::{RigidState, RigidSystem, Wrench};
use crate::Vec3;

/// World node positions (m) of every body.
pub fn node_loops(sys: &RigidSystem, st: &RigidState) -> Vec<Vec<Vec3>> {
    let poses = sys.poses(st);
    (0..sys.bodies.len())
        .map(|i| sys.nodes(i, &poses[i]))
        .collect()
}

/// Magnetic interactions of the flexible coil `flex` (effective current `i_flex`, A) with the
/// bodies at effective currents `cur` (A, one per body; those among the bodies are in their
/// implicit stage): the node forces on the flexible coil are added to `f` (N), and each body's
/// force (N) and moment about its reference point (N m) are returned.
pub fn interactions(
    flex: &Polyline,
    i_flex: f64,
    cur: &[f64],
    order: usize,
    sys: &RigidSystem,
    st: &RigidState,
    f: &mut [Vec3],
) -> crate::error::Result<Vec<Wrench>> {
    let poses = sys.poses(st);
    let mut out = vec![(Vec3::zeros(), Vec3::zeros()); sys.bodies.len()];
    for (k, b) in sys.bodies.iter().enumerate() {
        let p = Polyline::new_named(sys.nodes(k, &poses[k]), &b.name)?;
        let c = poses[k].rho;
        let m = mutual_force_with(flex, i_flex, &p, cur[k], order, c, &sys.summation);
        for (fi, (mi, xi)) in f.iter_mut().zip(m.node_force.iter().zip(flex.nodes())) {
            *fi += mi;
            out[k].0 -= mi;
            out[k].1 -= (xi - c).cross(mi);
        }
    }
    Ok(out)
}

/// The smallest centre-line distance (m) between different coils (the flexible coil's nodes
/// `flex` and the bodies), with the pair's coil indices (0 = the flexible coil)
/// ([`crate::geometry::loops_clearance`]).
pub fn clearance(flex: &[Vec3], sys: &RigidSystem, st: &RigidState) -> (f64, usize, usize) {
    let bodies = node_loops(sys, st);
    let mut loops: Vec<&[Vec3]> = vec![flex];
    loops.extend(bodies.iter().map(|l| l.as_slice()));
    crate::geometry::loops_clearance(&loops).map_or((f64::INFINITY, 0, 0), |c| {
        (c.distance_m, c.loops.0, c.loops.1)
    })
}

/// The mutual inductance (H) of the flexible coil `flex` with each body, per unit effective
/// currents: `M_fk`.
pub fn mutual_inductances(
    flex: &Polyline,
    order: usize,
    sys: &RigidSystem,
    st: &RigidState,
) -> crate::error::Result<Vec<f64>> {
    let poses = sys.poses(st);
    sys.bodies
        .iter()
        .enumerate()
        .map(|(k, b)| {
            let p = Polyline::new_named(sys.nodes(k, &poses[k]), &b.name)?;
            Ok(mutual_inductance_with(flex, &p, order, &sys.summation))
        })
        .collect()
}

/// Mutual magnetic energy `Σ I_a I_b M_ab` over the pairs of coils (flexible coil first), in J,
/// the bodies at effective currents `cur` (A): the flexible coil's pairs here, those among the
/// rigid coils from [`RigidSystem::magnetic_energy_with`] (the quadrature of their forces).
pub fn mutual_energy(
    flex: &Polyline,
    i_flex: f64,
    cur: &[f64],
    order: usize,
    sys: &RigidSystem,
    st: &RigidState,
) -> crate::error::Result<f64> {
    let poses = sys.poses(st);
    let m = mutual_inductances(flex, order, sys, st)?;
    let mut e = -sys.magnetic_energy_with(&poses, cur);
    for (m, c) in m.iter().zip(cur) {
        e += i_flex * c * m;
    }
    Ok(e)
}
