//! A rigid coil as a body (seed §3.1.2, §3.2.2): the coil's node loop in its reference pose,
//! its mass and inertia, how it moves ([`Joint`]: free in 6 DoF, hinged, an axial slider, or
//! fixed), its state and its pose.

use crate::error::Result;
use crate::geometry::Polyline;
use crate::Vec3;
use nalgebra::{Matrix3, Quaternion, UnitQuaternion};
use serde::{Deserialize, Serialize};

/// How a body moves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Joint {
    /// Six degrees of freedom; reference point = centre of mass.
    Free,
    /// One angle about the axis through `pivot` (m) along the unit `axis`; reference point =
    /// pivot.
    Hinge {
        /// A point of the hinge axis (m).
        pivot: Vec3,
        /// Unit axis; the angle is positive about it.
        axis: Vec3,
    },
    /// Translation along the unit `axis` only, orientation held (the seed's Separate model,
    /// 1 DoF per coil); reference point = centre of mass.
    Slider {
        /// Unit axis of the translation.
        axis: Vec3,
    },
    /// Held in place.
    Fixed,
}

impl Joint {
    /// The motion's name in outputs: `free`, `hinge`, `axial` (a slider along the coil's axis)
    /// or `fixed`.
    pub fn name(&self) -> &'static str {
        match self {
            Joint::Free => "free",
            Joint::Hinge { .. } => "hinge",
            Joint::Slider { .. } => "axial",
            Joint::Fixed => "fixed",
        }
    }
}

/// One rigid coil.
#[derive(Debug, Clone)]
pub struct Body {
    /// Name in outputs.
    pub name: String,
    /// Nodes relative to the reference point, in the reference pose (m).
    pub local: Vec<Vec3>,
    /// Coil centroid relative to the reference point, reference pose (m).
    pub centroid_local: Vec3,
    /// Vector area `½ ∮ r × dl` (m²), reference pose.
    pub area_local: Vec3,
    /// Effective current `n I` (A).
    pub current_eff_a: f64,
    /// Gauss points per segment for forces.
    pub quadrature: usize,
    /// Winding bundle radius (m): coils closer than 2a have collided.
    pub wire_radius_m: f64,
    /// Mass (kg).
    pub mass_kg: f64,
    /// Inertia about the reference point in the reference pose (kg m²), free bodies.
    pub inertia_local: Matrix3<f64>,
    /// Moment of inertia about the hinge axis (kg m²), hinged bodies.
    pub inertia_hinge: f64,
    /// Largest node distance from the reference point (m): the lever that turns an angle
    /// error into a length error.
    pub reach_m: f64,
    /// Motion.
    pub joint: Joint,
    /// Reference point at t = 0 (m): centroid (free, fixed) or pivot (hinge).
    pub rho0: Vec3,
}

impl Body {
    /// A body from world nodes at t = 0 (m), mass (kg) lumped at the nodes in proportion to the
    /// adjacent segment lengths, extra inertia about a hinge (kg m², a panel), and its joint.
    /// The reference pose is the given one (orientation identity, angle 0).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        name: &str,
        nodes: &[Vec3],
        current_eff_a: f64,
        quadrature: usize,
        wire_radius_m: f64,
        mass_kg: f64,
        extra_hinge_inertia: f64,
        joint: Joint,
    ) -> Result<Body> {
        let poly = Polyline::new_named(nodes.to_vec(), name)?;
        let n = nodes.len();
        let len = poly.perimeter();
        let w: Vec<f64> = (0..n)
            .map(|i| 0.5 * (poly.edge(i).norm() + poly.edge((i + n - 1) % n).norm()) / len)
            .collect();
        let centroid: Vec3 = nodes.iter().zip(&w).map(|(p, wi)| p * *wi).sum();
        let rho = match joint {
            Joint::Free | Joint::Fixed | Joint::Slider { .. } => centroid,
            Joint::Hinge { pivot, .. } => pivot,
        };
        let local: Vec<Vec3> = nodes.iter().map(|p| p - rho).collect();
        let mut inertia = Matrix3::zeros();
        for (r, wi) in local.iter().zip(&w) {
            inertia +=
                (Matrix3::identity() * r.norm_squared() - r * r.transpose()) * (wi * mass_kg);
        }
        let inertia_hinge = match joint {
            Joint::Hinge { axis, .. } => {
                let u = axis.normalize();
                (u.transpose() * inertia * u)[0] + extra_hinge_inertia
            }
            _ => 0.0,
        };
        let area_local = (0..n)
            .map(|i| 0.5 * nodes[i].cross(&nodes[(i + 1) % n]))
            .sum();
        let reach_m = local.iter().map(|r| r.norm()).fold(0.0, f64::max);
        Ok(Body {
            name: name.to_string(),
            centroid_local: centroid - rho,
            local,
            area_local,
            current_eff_a,
            quadrature,
            wire_radius_m,
            mass_kg,
            inertia_local: inertia,
            inertia_hinge,
            reach_m,
            joint: match joint {
                Joint::Hinge { pivot, axis } => Joint::Hinge {
                    pivot,
                    axis: axis.normalize(),
                },
                Joint::Slider { axis } => Joint::Slider {
                    axis: axis.normalize(),
                },
                j => j,
            },
            rho0: rho,
        })
    }

    /// Inertia about the reference point at attitude `rot` (kg m²), `R I Rᵀ`.
    pub fn inertia_world(&self, rot: &UnitQuaternion<f64>) -> Matrix3<f64> {
        let r = rot.to_rotation_matrix();
        r.matrix() * self.inertia_local * r.matrix().transpose()
    }

    pub(crate) fn dofs(&self) -> usize {
        match self.joint {
            Joint::Free => 6,
            Joint::Hinge { .. } | Joint::Slider { .. } => 1,
            Joint::Fixed => 0,
        }
    }
}

/// State of one body. Unused fields stay zero.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct BodyState {
    /// Reference point (m), free bodies.
    pub c: [f64; 3],
    /// Its velocity (m/s).
    pub v: [f64; 3],
    /// Orientation, unit quaternion (w, x, y, z), free bodies.
    pub q: [f64; 4],
    /// Spin angular momentum about the reference point, world axes (kg m²/s).
    pub spin: [f64; 3],
    /// Hinge angle (rad).
    pub theta: f64,
    /// Hinge rate (rad/s).
    pub theta_dot: f64,
}

impl BodyState {
    /// The state at t = 0 in the reference pose: velocity `v` (m/s; along the axis for a
    /// slider) and angular velocity `w` (rad/s) of a free body, angle `theta` (rad) and rate
    /// `theta_dot` (rad/s) of a hinged one, at rest for a fixed one.
    pub fn initial(b: &Body, v: Vec3, w: Vec3, theta: f64, theta_dot: f64) -> BodyState {
        let mut s = BodyState {
            c: [0.0; 3],
            v: [0.0; 3],
            q: [1.0, 0.0, 0.0, 0.0],
            spin: [0.0; 3],
            theta: 0.0,
            theta_dot: 0.0,
        };
        match b.joint {
            Joint::Free => {
                s.c = b.rho0.into();
                s.v = v.into();
                s.spin = (b.inertia_local * w).into();
            }
            Joint::Hinge { .. } => {
                s.theta = theta;
                s.theta_dot = theta_dot;
            }
            Joint::Slider { axis } => {
                s.c = b.rho0.into();
                s.v = (axis * v.dot(&axis)).into();
            }
            Joint::Fixed => s.c = b.rho0.into(),
        }
        s
    }
}

/// Pose of a body: reference point, rotation, and their rates.
#[derive(Debug, Clone, Copy)]
pub struct Pose {
    /// Reference point (m).
    pub rho: Vec3,
    /// Rotation from the reference pose.
    pub rot: UnitQuaternion<f64>,
    /// Velocity of the reference point (m/s).
    pub vel: Vec3,
    /// Angular velocity, world axes (rad/s).
    pub omega: Vec3,
}

impl Pose {
    /// World position of a point given in the reference pose relative to the reference point.
    pub fn point(&self, local: &Vec3) -> Vec3 {
        self.rho + self.rot * local
    }
    /// Velocity (m/s) of the body point at world position `p`.
    pub fn velocity(&self, p: &Vec3) -> Vec3 {
        self.vel + self.omega.cross(&(p - self.rho))
    }
}

/// Generalised loads on one body: force and moment about its reference point.
#[derive(Debug, Clone, Copy, Default)]
pub struct Load {
    pub(crate) f: Vec3,
    pub(crate) tau: Vec3,
}

/// Force (N) and moment about the body's reference point (N m).
pub type Wrench = (Vec3, Vec3);

/// The unit quaternion of a `[w, x, y, z]` array (normalised).
pub(crate) fn quat(q: &[f64; 4]) -> UnitQuaternion<f64> {
    UnitQuaternion::new_normalize(Quaternion::new(q[0], q[1], q[2], q[3]))
}

/// `[w, x, y, z]` of a unit quaternion.
pub(crate) fn quat_arr(q: &UnitQuaternion<f64>) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}
