//! Rigid coils: Separate, Unfold and free flight (seed §3.1–3.4) as reduced cases of the node
//! model. A rigid coil is the Core node loop moved by fewer coordinates: a free body by its
//! centre and a unit quaternion (6 DoF, seed §3.1.2), a hinged panel by one angle about a fixed
//! axis (seed §3.2.2), a fixed body by none. Node forces come from the same Biot-Savart engine
//! ([`crate::magnetics::mutual`]) and reduce to generalised forces by virtual work: the force
//! and the moment about the body's reference point, or the moment about the hinge axis.
//!
//! Time stepping (docs/rigid.md): the split step of the Expand integrator
//! ([`crate::integrate`]) with no flexible coil, whose half kicks carry only a flexible coil's
//! forces: here the implicit midpoint stage of the rigid coils alone (the magnetic forces among
//! them, tethers, torsion springs, hinge dampers, free rotation) in the generalised velocities,
//! with the rotation advanced on the group,
//! `q₁ = exp(h ω_m) q₀`, so `|q| = 1` to round-off. The spin angular momentum `π = R I_b Rᵀ ω` is
//! the momentum variable, and every pair interaction is applied with its exact reaction, so the
//! total linear and angular momentum of a free system change only by round-off. Tethers are
//! unilateral: each step runs in a fixed slack/taut mode and a slack↔taut switch is located as
//! an event (the step is cut to land on `ℓ = L_t`). The step size comes from the shared
//! controller ([`crate::integrate::controller::controlled_step`]) and the same error estimate as the
//! flexible coil's: the distance from a Taylor predictor, filtered through the stage's Newton
//! matrix.

use crate::error::Result;
use crate::geometry::Polyline;
use crate::magnetics::dipole::{dipole_field, dipole_force};
use crate::magnetics::laws::ForceLaw;
use crate::magnetics::mutual::{mutual_force, mutual_inductance};
use crate::Vec3;
use nalgebra::{Matrix3, Quaternion, Unit, UnitQuaternion};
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

/// How tether damping is modelled (seed §3.2.1, PHYSICS.md §4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TetherDamping {
    /// A dashpot along the tether, `−b (V·P̂) P̂` (default).
    Dashpot,
    /// The seed's literal `−b |V| [sign(V)/√3 · P̂] P̂`.
    Seed,
}

/// A unilateral spring-damper between points of two bodies (seed §3.2.1).
#[derive(Debug, Clone)]
pub struct Tether {
    /// Body indices (force on `b` along `P̂` from `a` to `b` is `−T P̂`).
    pub a: usize,
    /// See `a`.
    pub b: usize,
    /// Attachment on `a`, relative to its reference point, reference pose (m).
    pub pa: Vec3,
    /// Attachment on `b` (m).
    pub pb: Vec3,
    /// Natural length (m).
    pub length_m: f64,
    /// Stiffness (N/m).
    pub stiffness_n_m: f64,
    /// Damping (kg/s).
    pub damping_kg_s: f64,
    /// Damping model.
    pub model: TetherDamping,
}

/// A torsion spring on the angle between two hinged bodies: `U = ½ κ (θ_b − θ_a − θ_0)²`.
#[derive(Debug, Clone)]
pub struct HingeSpring {
    /// Bodies (both hinged or fixed about the same axis).
    pub a: usize,
    /// See `a`.
    pub b: usize,
    /// κ (N m/rad).
    pub stiffness_n_m_rad: f64,
    /// θ_0 (rad).
    pub natural_rad: f64,
}

/// Hinge damping: on one body `−β θ̇` (`other = None`), or between two `−β (θ̇ − θ̇_other)`.
#[derive(Debug, Clone)]
pub struct HingeDamper {
    /// The damped body.
    pub body: usize,
    /// The other body of a connected damper.
    pub other: Option<usize>,
    /// β (N m s/rad).
    pub damping: f64,
}

/// A system of rigid coils.
#[derive(Debug, Clone)]
pub struct RigidSystem {
    /// Bodies.
    pub bodies: Vec<Body>,
    /// Tethers.
    pub tethers: Vec<Tether>,
    /// Torsion springs.
    pub springs: Vec<HingeSpring>,
    /// Hinge dampers.
    pub dampers: Vec<HingeDamper>,
    /// Force law between coils.
    pub law: ForceLaw,
    /// Length scale R of the error norm and of the steady-state test (m).
    pub length_scale_m: f64,
    /// Local error tolerance (relative to R, and R / 1 s for velocities).
    pub tolerance: f64,
    /// Largest step (s).
    pub dt_max: f64,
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

/// State of the system.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct RigidState {
    /// Time (s).
    pub t: f64,
    /// Next step (s).
    pub dt: f64,
    /// Bodies.
    pub bodies: Vec<BodyState>,
    /// Tether modes (taut = true) for the next step.
    pub taut: Vec<bool>,
    /// Generalised accelerations at `t` (DoF layout).
    pub accel: Vec<f64>,
    /// Component signs of each tether's relative velocity at `t` (the seed's damping formula
    /// holds them over the next step).
    #[serde(default)]
    pub seed_signs: Vec<[f64; 3]>,
    /// Length of the last accepted step (s), for the error estimate's predictor.
    #[serde(default)]
    pub h_last: f64,
    /// Mean generalised acceleration over the last step, `(u₁ − u₀)/h` (DoF layout): the
    /// error estimate's predictor (empty before the first step).
    #[serde(default)]
    pub accel_mean: Vec<f64>,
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
pub(crate) struct Load {
    pub(crate) f: Vec3,
    pub(crate) tau: Vec3,
}

/// Forces evaluated at one configuration.
pub(crate) struct Eval {
    pub(crate) loads: Vec<Load>,
    /// Power dissipated by dampers (W).
    pub(crate) dissipation_w: f64,
    /// Tether tensions (N), zero when slack.
    pub(crate) tensions: Vec<f64>,
}

/// Energies (J) of a state.
#[derive(Debug, Clone, Copy, Serialize, Default)]
pub struct RigidEnergy {
    /// Kinetic energy, translation and rotation.
    pub kinetic_j: f64,
    /// Magnetic potential at constant currents, `−Σ I_i I_j M_ij` (or `−Σ m_j · B_i`).
    pub magnetic_j: f64,
    /// Tether strain energy.
    pub tether_j: f64,
    /// Torsion-spring energy.
    pub spring_j: f64,
}

/// Force (N) and moment about the body's reference point (N m).
pub type Wrench = (Vec3, Vec3);

/// Relative speeds below this (m/s) count as zero in the seed's `sign(V)`.
const SIGN_ZERO_M_S: f64 = 1e-9;

/// Component signs of `v`, zero for a component below [`SIGN_ZERO_M_S`].
pub(crate) fn sign3(v: &Vec3) -> Vec3 {
    v.map(|x| {
        if x > SIGN_ZERO_M_S {
            1.0
        } else if x < -SIGN_ZERO_M_S {
            -1.0
        } else {
            0.0
        }
    })
}

/// The unit quaternion of a `[w, x, y, z]` array (normalised).
pub(crate) fn quat(q: &[f64; 4]) -> UnitQuaternion<f64> {
    UnitQuaternion::new_normalize(Quaternion::new(q[0], q[1], q[2], q[3]))
}

/// `[w, x, y, z]` of a unit quaternion.
pub(crate) fn quat_arr(q: &UnitQuaternion<f64>) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}

impl RigidSystem {
    /// Number of generalised coordinates.
    pub fn dofs(&self) -> usize {
        self.bodies.iter().map(|b| b.dofs()).sum()
    }

    /// Offset of body `i`'s coordinates in the DoF layout.
    pub fn dof_offset(&self, i: usize) -> usize {
        self.bodies[..i].iter().map(|b| b.dofs()).sum()
    }

    /// Velocity (m/s) and acceleration (m/s²) of body `i`'s coil centroid.
    pub fn centroid_motion(&self, st: &RigidState, i: usize) -> (Vec3, Vec3) {
        let poses = self.poses(st);
        let b = &self.bodies[i];
        let p = &poses[i];
        let r = p.rot * b.centroid_local;
        let k = self.dof_offset(i);
        match b.joint {
            Joint::Free => {
                let al = Vec3::new(st.accel[k + 3], st.accel[k + 4], st.accel[k + 5]);
                let a = Vec3::new(st.accel[k], st.accel[k + 1], st.accel[k + 2])
                    + al.cross(&r)
                    + p.omega.cross(&p.omega.cross(&r));
                (p.vel + p.omega.cross(&r), a)
            }
            Joint::Slider { axis } => (p.vel, axis * st.accel[k]),
            Joint::Hinge { axis, .. } => {
                let al = axis * st.accel[k];
                (
                    p.omega.cross(&r),
                    al.cross(&r) + p.omega.cross(&p.omega.cross(&r)),
                )
            }
            Joint::Fixed => (Vec3::zeros(), Vec3::zeros()),
        }
    }

    /// Hinge rate (rad/s) and angular acceleration (rad/s²) of body `i` (zero unless hinged).
    pub fn hinge_motion(&self, st: &RigidState, i: usize) -> (f64, f64) {
        match self.bodies[i].joint {
            Joint::Hinge { .. } => (st.bodies[i].theta_dot, st.accel[self.dof_offset(i)]),
            _ => (0.0, 0.0),
        }
    }

    /// The state at t = 0 from the reference pose, initial velocities (m/s), angular velocities
    /// (rad/s) of free bodies and hinge angles/rates (rad, rad/s).
    pub fn initial_state(
        &self,
        velocity: &[Vec3],
        omega: &[Vec3],
        theta: &[f64],
        theta_dot: &[f64],
    ) -> Result<RigidState> {
        let bodies = self
            .bodies
            .iter()
            .enumerate()
            .map(|(i, b)| {
                BodyState::initial(
                    b,
                    velocity.get(i).copied().unwrap_or_default(),
                    omega.get(i).copied().unwrap_or_default(),
                    theta.get(i).copied().unwrap_or(0.0),
                    theta_dot.get(i).copied().unwrap_or(0.0),
                )
            })
            .collect();
        let mut st = RigidState {
            t: 0.0,
            // short: the predictor error of a first step from rest is zero whatever its length
            dt: self.dt_max.min(1e-4),
            bodies,
            taut: vec![false; self.tethers.len()],
            accel: vec![0.0; self.dofs()],
            seed_signs: Vec::new(),
            h_last: 0.0,
            accel_mean: Vec::new(),
        };
        self.set_modes(&mut st, false);
        st.seed_signs = self.seed_signs(&st);
        st.accel = self.accelerations(&st, &st.taut, Some(&st.seed_signs));
        Ok(st)
    }

    /// Poses of all bodies.
    pub fn poses(&self, st: &RigidState) -> Vec<Pose> {
        self.bodies
            .iter()
            .zip(&st.bodies)
            .map(|(b, s)| match b.joint {
                Joint::Free => {
                    let rot = quat(&s.q);
                    let iw = self.inertia_world(b, &rot);
                    let omega = iw
                        .try_inverse()
                        .map(|m| m * Vec3::from(s.spin))
                        .unwrap_or_default();
                    Pose {
                        rho: s.c.into(),
                        rot,
                        vel: s.v.into(),
                        omega,
                    }
                }
                Joint::Hinge { pivot, axis } => Pose {
                    rho: pivot,
                    rot: UnitQuaternion::from_axis_angle(&Unit::new_unchecked(axis), s.theta),
                    vel: Vec3::zeros(),
                    omega: axis * s.theta_dot,
                },
                Joint::Slider { .. } => Pose {
                    rho: s.c.into(),
                    rot: UnitQuaternion::identity(),
                    vel: s.v.into(),
                    omega: Vec3::zeros(),
                },
                Joint::Fixed => Pose {
                    rho: b.rho0,
                    rot: UnitQuaternion::identity(),
                    vel: Vec3::zeros(),
                    omega: Vec3::zeros(),
                },
            })
            .collect()
    }

    pub(crate) fn inertia_world(&self, b: &Body, rot: &UnitQuaternion<f64>) -> Matrix3<f64> {
        b.inertia_world(rot)
    }

    /// World node positions of body `i` (m).
    pub fn nodes(&self, i: usize, pose: &Pose) -> Vec<Vec3> {
        self.bodies[i].local.iter().map(|l| pose.point(l)).collect()
    }

    /// World centroid of body `i`'s coil (m).
    pub fn centroid(&self, i: usize, pose: &Pose) -> Vec3 {
        pose.point(&self.bodies[i].centroid_local)
    }

    /// Tether length (m) and its rate (m/s).
    pub(crate) fn tether_geometry(
        &self,
        t: &Tether,
        poses: &[Pose],
    ) -> (f64, f64, Vec3, Vec3, Vec3) {
        let pa = poses[t.a].point(&t.pa);
        let pb = poses[t.b].point(&t.pb);
        let d = pb - pa;
        let l = d.norm();
        let u = if l > 0.0 { d / l } else { Vec3::z() };
        let vrel = poses[t.b].velocity(&pb) - poses[t.a].velocity(&pa);
        (l, vrel.dot(&u), u, pa, pb)
    }

    /// Magnetic loads on every body (force, moment about its reference point).
    pub(crate) fn magnetic(&self, poses: &[Pose], loads: &mut [Load]) {
        let nb = self.bodies.len();
        let polys: Vec<Option<Polyline>> = if self.law == ForceLaw::BiotSavart {
            (0..nb)
                .map(|i| Polyline::new(self.nodes(i, &poses[i])).ok())
                .collect()
        } else {
            vec![None; nb]
        };
        for j in 0..nb {
            for i in 0..j {
                let (bi, bj) = (&self.bodies[i], &self.bodies[j]);
                match self.law {
                    ForceLaw::BiotSavart => {
                        let (Some(pi), Some(pj)) = (&polys[i], &polys[j]) else {
                            continue;
                        };
                        let mf = mutual_force(
                            pj,
                            bj.current_eff_a,
                            pi,
                            bi.current_eff_a,
                            bj.quadrature.max(bi.quadrature),
                            poses[j].rho,
                        );
                        // exact reaction: total force and moment about any point vanish
                        loads[j].f += mf.force;
                        loads[j].tau += mf.torque;
                        loads[i].f -= mf.force;
                        loads[i].tau -= mf.torque + (poses[j].rho - poses[i].rho).cross(&mf.force);
                    }
                    ForceLaw::Dipole | ForceLaw::DipoleSeed => {
                        let ci = self.centroid(i, &poses[i]);
                        let cj = self.centroid(j, &poses[j]);
                        let mi = poses[i].rot * bi.area_local * bi.current_eff_a;
                        let mj = poses[j].rot * bj.area_local * bj.current_eff_a;
                        let r = cj - ci;
                        let fj = dipole_force(mi, mj, r);
                        loads[j].f += fj;
                        loads[i].f -= fj;
                        loads[j].tau += (cj - poses[j].rho).cross(&fj);
                        loads[i].tau -= (ci - poses[i].rho).cross(&fj);
                        if self.law == ForceLaw::Dipole {
                            loads[j].tau += mj.cross(&dipole_field(mi, r));
                            loads[i].tau += mi.cross(&dipole_field(mj, -r));
                        }
                    }
                }
            }
        }
    }

    /// Loads at a configuration. `signs`: the component signs of each tether's relative
    /// velocity for the seed's damping formula, frozen over a step (its sign switches are then
    /// taken between steps, which keeps the step's equations smooth); `None` uses the current
    /// velocities.
    pub(crate) fn eval(
        &self,
        poses: &[Pose],
        taut: &[bool],
        thetas: &[f64],
        rates: &[f64],
        signs: Option<&[[f64; 3]]>,
    ) -> Eval {
        let mut loads = vec![Load::default(); self.bodies.len()];
        self.magnetic(poses, &mut loads);
        let mut diss = 0.0;
        let mut tensions = vec![0.0; self.tethers.len()];
        for (k, t) in self.tethers.iter().enumerate() {
            if !taut[k] {
                continue;
            }
            let (l, ldot, u, pa, pb) = self.tether_geometry(t, poses);
            let vrel = poses[t.b].velocity(&pb) - poses[t.a].velocity(&pa);
            let damp = match t.model {
                TetherDamping::Dashpot => t.damping_kg_s * ldot,
                TetherDamping::Seed => {
                    let s = match signs.and_then(|v| v.get(k)) {
                        Some(f) => Vec3::from(*f),
                        None => sign3(&vrel),
                    };
                    t.damping_kg_s * vrel.norm() * s.dot(&u) / 3f64.sqrt()
                }
            };
            let tension = t.stiffness_n_m * (l - t.length_m) + damp;
            tensions[k] = tension;
            diss += damp * ldot;
            let fb = -u * tension;
            loads[t.b].f += fb;
            loads[t.b].tau += (pb - poses[t.b].rho).cross(&fb);
            loads[t.a].f -= fb;
            loads[t.a].tau -= (pa - poses[t.a].rho).cross(&fb);
        }
        for s in &self.springs {
            let m = s.stiffness_n_m_rad * (thetas[s.b] - thetas[s.a] - s.natural_rad);
            if let Joint::Hinge { axis, .. } = self.bodies[s.b].joint {
                loads[s.b].tau -= axis * m;
            }
            if let Joint::Hinge { axis, .. } = self.bodies[s.a].joint {
                loads[s.a].tau += axis * m;
            }
        }
        for d in &self.dampers {
            let rel = rates[d.body] - d.other.map_or(0.0, |o| rates[o]);
            if let Joint::Hinge { axis, .. } = self.bodies[d.body].joint {
                loads[d.body].tau -= axis * (d.damping * rel);
            }
            diss += d.damping
                * rel
                * if d.other.is_some() {
                    rates[d.body]
                } else {
                    rel
                };
        }
        Eval {
            loads,
            dissipation_w: diss,
            tensions,
        }
    }

    pub(crate) fn angles(st: &RigidState) -> (Vec<f64>, Vec<f64>) {
        (
            st.bodies.iter().map(|b| b.theta).collect(),
            st.bodies.iter().map(|b| b.theta_dot).collect(),
        )
    }

    /// Generalised accelerations (DoF layout): `F/m` and `I_w⁻¹ τ` for free bodies, `Q/I` for
    /// hinged ones.
    pub(crate) fn accelerations(
        &self,
        st: &RigidState,
        taut: &[bool],
        signs: Option<&[[f64; 3]]>,
    ) -> Vec<f64> {
        self.accelerations_with(st, taut, signs, &[])
    }

    /// [`RigidSystem::accelerations`] with extra wrenches `extra` on the bodies (those of a
    /// flexible coil; empty for none).
    pub(crate) fn accelerations_with(
        &self,
        st: &RigidState,
        taut: &[bool],
        signs: Option<&[[f64; 3]]>,
        extra: &[Wrench],
    ) -> Vec<f64> {
        let poses = self.poses(st);
        let (thetas, rates) = Self::angles(st);
        let mut e = self.eval(&poses, taut, &thetas, &rates, signs);
        for (l, (f, tau)) in e.loads.iter_mut().zip(extra) {
            l.f += f;
            l.tau += tau;
        }
        let mut a = Vec::with_capacity(self.dofs());
        for (i, b) in self.bodies.iter().enumerate() {
            match b.joint {
                Joint::Free => {
                    let f = e.loads[i].f / b.mass_kg;
                    let iw = self.inertia_world(b, &poses[i].rot);
                    let al = iw.try_inverse().unwrap_or_default() * e.loads[i].tau;
                    a.extend_from_slice(&[f.x, f.y, f.z, al.x, al.y, al.z]);
                }
                Joint::Hinge { axis, .. } => a.push(e.loads[i].tau.dot(&axis) / b.inertia_hinge),
                Joint::Slider { axis } => a.push(e.loads[i].f.dot(&axis) / b.mass_kg),
                Joint::Fixed => {}
            }
        }
        a
    }

    /// Whether every coordinate of a state is finite.
    pub fn finite(&self, s: &RigidState) -> bool {
        s.bodies.iter().all(|b| {
            b.c.iter()
                .chain(&b.v)
                .chain(&b.spin)
                .chain(&[b.theta, b.theta_dot])
                .all(|v| v.is_finite())
        })
    }

    /// Magnetic force (N) and moment about the reference point (N m) on every body.
    pub fn magnetic_wrenches(&self, st: &RigidState) -> Vec<Wrench> {
        let poses = self.poses(st);
        let mut loads = vec![Load::default(); self.bodies.len()];
        self.magnetic(&poses, &mut loads);
        loads.iter().map(|l| (l.f, l.tau)).collect()
    }

    /// Generalised velocities (DoF layout): `v, ω` (free), `θ̇` (hinged), `v·a` (slider).
    pub(crate) fn velocities(&self, st: &RigidState) -> Vec<f64> {
        let poses = self.poses(st);
        let mut u = Vec::with_capacity(self.dofs());
        for (i, b) in self.bodies.iter().enumerate() {
            match b.joint {
                Joint::Free => {
                    let (v, w) = (poses[i].vel, poses[i].omega);
                    u.extend_from_slice(&[v.x, v.y, v.z, w.x, w.y, w.z]);
                }
                Joint::Hinge { .. } => u.push(st.bodies[i].theta_dot),
                Joint::Slider { axis } => u.push(poses[i].vel.dot(&axis)),
                Joint::Fixed => {}
            }
        }
        u
    }

    /// Generalised displacement from `s0` to `s1` (DoF layout): the centre's (m) and the
    /// rotation vector of `q₁ q₀⁻¹` (rad, world axes), the angle (rad), the slide (m).
    pub(crate) fn displacement(&self, s0: &RigidState, s1: &RigidState) -> Vec<f64> {
        let mut d = Vec::with_capacity(self.dofs());
        for (i, b) in self.bodies.iter().enumerate() {
            let (a, z) = (&s0.bodies[i], &s1.bodies[i]);
            let dc = Vec3::from(z.c) - Vec3::from(a.c);
            match b.joint {
                Joint::Free => {
                    let r = (quat(&z.q) * quat(&a.q).inverse()).scaled_axis();
                    d.extend_from_slice(&[dc.x, dc.y, dc.z, r.x, r.y, r.z]);
                }
                Joint::Hinge { .. } => d.push(z.theta - a.theta),
                Joint::Slider { axis } => d.push(dc.dot(&axis)),
                Joint::Fixed => {}
            }
        }
        d
    }

    /// Generalised forces of the wrenches `w` (DoF layout).
    pub(crate) fn generalised(&self, w: &[Wrench]) -> Vec<f64> {
        let mut q = Vec::with_capacity(self.dofs());
        for (b, (f, tau)) in self.bodies.iter().zip(w) {
            match b.joint {
                Joint::Free => q.extend_from_slice(&[f.x, f.y, f.z, tau.x, tau.y, tau.z]),
                Joint::Hinge { axis, .. } => q.push(tau.dot(&axis)),
                Joint::Slider { axis } => q.push(f.dot(&axis)),
                Joint::Fixed => {}
            }
        }
        q
    }

    /// Kinetic energy (J) and the tethers' and springs' strain energy (J), without the O(N²)
    /// magnetic energy.
    pub fn mechanical_energy(&self, st: &RigidState) -> RigidEnergy {
        let poses = self.poses(st);
        let mut e = RigidEnergy::default();
        for (i, b) in self.bodies.iter().enumerate() {
            match b.joint {
                Joint::Free => {
                    e.kinetic_j += 0.5 * b.mass_kg * poses[i].vel.norm_squared()
                        + 0.5 * poses[i].omega.dot(&Vec3::from(st.bodies[i].spin));
                }
                Joint::Hinge { .. } => {
                    e.kinetic_j += 0.5 * b.inertia_hinge * st.bodies[i].theta_dot.powi(2)
                }
                Joint::Slider { .. } => {
                    e.kinetic_j += 0.5 * b.mass_kg * poses[i].vel.norm_squared()
                }
                Joint::Fixed => {}
            }
        }
        for t in &self.tethers {
            let g = self.tether_geometry(t, &poses).0 - t.length_m;
            if g > 0.0 {
                e.tether_j += 0.5 * t.stiffness_n_m * g * g;
            }
        }
        for s in &self.springs {
            let d = st.bodies[s.b].theta - st.bodies[s.a].theta - s.natural_rad;
            e.spring_j += 0.5 * s.stiffness_n_m_rad * d * d;
        }
        e
    }

    /// Energies of a state.
    pub fn energy(&self, st: &RigidState) -> RigidEnergy {
        let mut e = self.mechanical_energy(st);
        e.magnetic_j = self.magnetic_energy(&self.poses(st));
        e
    }

    /// Magnetic potential at constant currents (J): `−Σ_{i<j} I_i I_j M_ij` (Biot-Savart) or
    /// `−Σ m_j · B_i(r_j)` (dipole), so that the magnetic force is minus its gradient.
    pub fn magnetic_energy(&self, poses: &[Pose]) -> f64 {
        let nb = self.bodies.len();
        let mut u = 0.0;
        for j in 0..nb {
            for i in 0..j {
                let (bi, bj) = (&self.bodies[i], &self.bodies[j]);
                match self.law {
                    ForceLaw::BiotSavart => {
                        let (Ok(pi), Ok(pj)) = (
                            Polyline::new(self.nodes(i, &poses[i])),
                            Polyline::new(self.nodes(j, &poses[j])),
                        ) else {
                            continue;
                        };
                        u -= bi.current_eff_a
                            * bj.current_eff_a
                            * mutual_inductance(&pj, &pi, bj.quadrature.max(bi.quadrature));
                    }
                    _ => {
                        let ci = self.centroid(i, &poses[i]);
                        let cj = self.centroid(j, &poses[j]);
                        let mi = poses[i].rot * bi.area_local * bi.current_eff_a;
                        let mj = poses[j].rot * bj.area_local * bj.current_eff_a;
                        u -= mj.dot(&dipole_field(mi, cj - ci));
                    }
                }
            }
        }
        u
    }

    /// Linear momentum (kg m/s) and angular momentum about the origin (kg m²/s) of the free
    /// bodies.
    pub fn momentum(&self, st: &RigidState) -> (Vec3, Vec3) {
        let (mut p, mut l) = (Vec3::zeros(), Vec3::zeros());
        for (b, s) in self.bodies.iter().zip(&st.bodies) {
            if matches!(b.joint, Joint::Free | Joint::Slider { .. }) {
                let mv = Vec3::from(s.v) * b.mass_kg;
                p += mv;
                l += Vec3::from(s.c).cross(&mv) + Vec3::from(s.spin);
            }
        }
        (p, l)
    }

    /// Tether tensions (N) and lengths (m).
    pub fn tethers_now(&self, st: &RigidState) -> Vec<(f64, f64)> {
        let poses = self.poses(st);
        let (th, rates) = Self::angles(st);
        let e = self.eval(&poses, &st.taut, &th, &rates, None);
        self.tethers
            .iter()
            .zip(&e.tensions)
            .map(|(t, &tn)| (tn, self.tether_geometry(t, &poses).0))
            .collect()
    }

    /// Smallest distance between nodes of different coils (m) and the largest `2a` of the
    /// pair that realises it.
    pub fn closest_approach(&self, st: &RigidState) -> Option<(f64, f64)> {
        let poses = self.poses(st);
        let nodes: Vec<Vec<Vec3>> = (0..self.bodies.len())
            .map(|i| self.nodes(i, &poses[i]))
            .collect();
        let mut best: Option<(f64, f64)> = None;
        for j in 0..nodes.len() {
            for i in 0..j {
                let two_a = 2.0
                    * self.bodies[i]
                        .wire_radius_m
                        .max(self.bodies[j].wire_radius_m);
                for a in &nodes[i] {
                    for b in &nodes[j] {
                        let d = (a - b).norm();
                        if best.is_none_or(|(bd, _)| d < bd) {
                            best = Some((d, two_a));
                        }
                    }
                }
            }
        }
        best
    }
}
