//! The force summary behind `hoop force`: per coil, the magnetic force and torque from the
//! other coils, node forces, curvature, inflection points, zeros of the normal self-force and
//! the mean hoop tension (seed §3.4.6, Figure 24).

use crate::geometry::{min_clearance, periodic_distance, sign_changes};
use crate::magnetics::laws::ForceLaw;
use crate::magnetics::summation::{SumKind, Summation};
use crate::magnetics::{dipole, mutual, self_force};
use crate::scenario::build::Coil;
use crate::Vec3;
use serde::Serialize;

/// A zero of the normal self-force along a coil.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct ForceZero {
    /// Arc length from node 0 (m).
    pub s: f64,
}

/// Force summary of one coil.
#[derive(Debug, Clone, Serialize)]
pub struct CoilReport {
    /// Coil name.
    pub name: String,
    /// Number of nodes.
    pub nodes: usize,
    /// Total force from all other coils (N).
    pub force: [f64; 3],
    /// Torque from all other coils about this coil's centroid (N m).
    pub torque: [f64; 3],
    /// Total magnetic force on each node, self plus other coils (N).
    pub node_force: Vec<[f64; 3]>,
    /// Curvature at each node (1/m); signed for a planar coil.
    pub curvature: Vec<f64>,
    /// Inflection points (sign changes of curvature).
    pub inflections: Vec<crate::geometry::Inflection>,
    /// Zeros of the outward-normal self-force per unit length.
    pub force_zeros: Vec<ForceZero>,
    /// Largest arc-length distance from an inflection to its nearest force zero (m);
    /// `None` when the coil has no inflection or no force zero.
    pub max_inflection_offset_m: Option<f64>,
    /// Mean outward normal self-force per unit length × perimeter / 2π (N): the hoop tension
    /// of a circle.
    pub mean_tension_n: f64,
    /// Perimeter (m).
    pub perimeter_m: f64,
    /// Effective current n·I (A).
    pub current_eff_a: f64,
    /// Net self-force (N): zero for an exact closed coil, so a discretisation check.
    pub self_force_net: [f64; 3],
    /// Minimum centre-line distance between non-adjacent parts (m), within 10 wire radii.
    pub min_clearance_m: Option<f64>,
    /// How the self-force was summed: `"direct"` or `"tree (tolerance 1e-6)"`.
    pub summation: String,
}

/// Force summary of all coils.
#[derive(Debug, Clone, Serialize)]
pub struct ForceReport {
    /// One entry per coil.
    pub coils: Vec<CoilReport>,
}

/// Largest distance from each inflection to its nearest force zero (periodic arc length).
pub fn inflection_offset(inflections: &[f64], zeros: &[f64], perimeter: f64) -> Option<f64> {
    if inflections.is_empty() || zeros.is_empty() {
        return None;
    }
    inflections
        .iter()
        .map(|&s| {
            zeros
                .iter()
                .map(|&z| periodic_distance(s, z, perimeter))
                .fold(f64::INFINITY, f64::min)
        })
        .reduce(f64::max)
}

/// Compute the force summary of a set of coils.
pub fn force_report(coils: &[Coil], law: ForceLaw, sum: &Summation) -> ForceReport {
    let out = coils
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let g = &c.geometry;
            let mut p = self_force::SelfForceParams::new(c.current_eff_a, c.wire_radius_m);
            p.exclusion = c.exclusion;
            p.order = c.quadrature;
            let fs = self_force::self_force_with(g, &p, sum);
            let summation = sum.describe(SumKind::SelfForce, p.order * g.len(), g.len());
            let mut node_force = fs.clone();
            let centroid = g.centroid();
            let mut force = Vec3::zeros();
            let mut torque = Vec3::zeros();
            for (j, o) in coils.iter().enumerate() {
                if j == i {
                    continue;
                }
                match law {
                    ForceLaw::BiotSavart => {
                        let m = mutual::mutual_force_with(
                            g,
                            c.current_eff_a,
                            &o.geometry,
                            o.current_eff_a,
                            c.quadrature,
                            centroid,
                            sum,
                        );
                        for (a, b) in node_force.iter_mut().zip(&m.node_force) {
                            *a += b;
                        }
                        force += m.force;
                        torque += m.torque;
                    }
                    ForceLaw::Dipole | ForceLaw::DipoleSeed => {
                        let mi = dipole::dipole_moment(c.current_eff_a, g.area_vector());
                        let mj = dipole::dipole_moment(o.current_eff_a, o.geometry.area_vector());
                        let r = centroid - o.geometry.centroid();
                        force += dipole::dipole_force(mj, mi, r);
                        if law == ForceLaw::Dipole {
                            torque += dipole::dipole_torque(mi, dipole::dipole_field(mj, r));
                        }
                    }
                }
            }
            let curv = g.curvature();
            let s = g.arc_length();
            let perimeter = s[g.len()];
            let fn_ = self_force::normal_force_density(g, &fs);
            let zeros: Vec<f64> = sign_changes(&fn_, &s).iter().map(|z| z.s).collect();
            let inflections = g.inflections();
            let infl_s: Vec<f64> = inflections.iter().map(|z| z.s).collect();
            let a = c.wire_radius_m;
            CoilReport {
                name: c.name.clone(),
                nodes: g.len(),
                force: force.into(),
                torque: torque.into(),
                node_force: node_force.iter().map(|v| (*v).into()).collect(),
                curvature: curv.signed.clone().unwrap_or(curv.kappa.clone()),
                max_inflection_offset_m: inflection_offset(&infl_s, &zeros, perimeter),
                inflections,
                force_zeros: zeros.iter().map(|&s| ForceZero { s }).collect(),
                mean_tension_n: self_force::mean_tension(g, &fs),
                perimeter_m: perimeter,
                current_eff_a: c.current_eff_a,
                self_force_net: fs.iter().sum::<Vec3>().into(),
                min_clearance_m: min_clearance(g, std::f64::consts::PI * a, 10.0 * a)
                    .map(|c| c.distance_m),
                summation,
            }
        })
        .collect();
    ForceReport { coils: out }
}
