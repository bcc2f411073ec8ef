//! Rigid coils: Separate, Unfold and free flight (seed §3.1–3.4) as reduced cases of the node
//! model. A rigid coil is the Core node loop moved by fewer coordinates ([`super::body`]); the
//! system holds the bodies and their [`Attachment`]s and evaluates the loads on them: the
//! magnetic forces from the same Biot-Savart engine ([`crate::magnetics::mutual`]), reduced to
//! generalised forces by virtual work (the force and the moment about the body's reference
//! point, or the moment about the hinge axis), with exact reactions, and the attachments'. Its
//! time stepping is in [`crate::integrate::rigid`] and [`crate::integrate::events`].

use super::attachments::Config;
pub use super::attachments::{Attachment, HingeDamper, HingeSpring, Tether, TetherDamping};
pub(crate) use super::body::{quat, quat_arr};
pub use super::body::{Body, BodyState, Joint, Load, Pose, Wrench};
use crate::error::Result;
use crate::geometry::Polyline;
use crate::magnetics::dipole::{dipole_field, dipole_force};
use crate::magnetics::laws::ForceLaw;
use crate::magnetics::mutual::{mutual_force_with, mutual_inductance_with};
use crate::Vec3;
use nalgebra::{Matrix3, Unit, UnitQuaternion};
use serde::{Deserialize, Serialize};

/// A system of rigid coils.
#[derive(Debug, Clone)]
pub struct RigidSystem {
    /// Bodies.
    pub bodies: Vec<Body>,
    /// The attachments, in the order they act: tethers, then torsion springs, then hinge
    /// dampers.
    pub attachments: Vec<Attachment>,
    /// Force law between coils.
    pub law: ForceLaw,
    /// Length scale R of the error norm and of the steady-state test (m).
    pub length_scale_m: f64,
    /// Local error tolerance (relative to R, and R / 1 s for velocities).
    pub tolerance: f64,
    /// Largest step (s).
    pub dt_max: f64,
    /// How the coil-on-coil sums are evaluated (the scenario's `summation` keys).
    pub summation: crate::magnetics::summation::Summation,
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

impl RigidSystem {
    /// The tethers, in order (tether k's slack/taut mode is `RigidState::taut[k]`).
    pub fn tethers(&self) -> impl Iterator<Item = &Tether> + '_ {
        self.attachments.iter().filter_map(|a| match a {
            Attachment::Tether(t) => Some(t),
            _ => None,
        })
    }

    /// The number of tethers.
    pub fn tether_count(&self) -> usize {
        self.tethers().count()
    }

    /// The torsion springs, in order.
    pub fn springs(&self) -> impl Iterator<Item = &HingeSpring> + '_ {
        self.attachments.iter().filter_map(|a| match a {
            Attachment::Spring(s) => Some(s),
            _ => None,
        })
    }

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
            taut: vec![false; self.tether_count()],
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
                        let mf = mutual_force_with(
                            pj,
                            bj.current_eff_a,
                            pi,
                            bi.current_eff_a,
                            bj.quadrature.max(bi.quadrature),
                            poses[j].rho,
                            &self.summation,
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
        let cfg = Config {
            bodies: &self.bodies,
            poses,
            thetas,
            rates,
        };
        let mut diss = 0.0;
        let mut tensions = Vec::with_capacity(taut.len());
        for a in &self.attachments {
            let k = tensions.len();
            let is_tether = matches!(a, Attachment::Tether(_));
            let sign = signs.and_then(|v| v.get(k)).copied().filter(|_| is_tether);
            let (d, tension) = a.apply(&cfg, is_tether && taut[k], sign, &mut loads);
            diss += d;
            if is_tether {
                tensions.push(tension);
            }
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
        let (thetas, rates) = Self::angles(st);
        let cfg = Config {
            bodies: &self.bodies,
            poses: &poses,
            thetas: &thetas,
            rates: &rates,
        };
        for a in &self.attachments {
            match a {
                Attachment::Tether(_) => e.tether_j += a.energy(&cfg),
                Attachment::Spring(_) => e.spring_j += a.energy(&cfg),
                Attachment::Damper(_) => {}
            }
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
                            * mutual_inductance_with(
                                &pj,
                                &pi,
                                bj.quadrature.max(bi.quadrature),
                                &self.summation,
                            );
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
        self.tethers()
            .zip(&e.tensions)
            .map(|(t, &tn)| (tn, t.geometry(&poses).0))
            .collect()
    }

    /// Smallest centre-line distance between different coils (m), segment to segment
    /// ([`crate::geometry::loops_clearance`]), and the largest `2a` of the pair that realises
    /// it.
    pub fn closest_approach(&self, st: &RigidState) -> Option<(f64, f64)> {
        let poses = self.poses(st);
        let nodes: Vec<Vec<Vec3>> = (0..self.bodies.len())
            .map(|i| self.nodes(i, &poses[i]))
            .collect();
        let loops: Vec<&[Vec3]> = nodes.iter().map(|l| l.as_slice()).collect();
        crate::geometry::loops_clearance(&loops).map(|c| {
            let (i, j) = c.loops;
            let a = self.bodies[i]
                .wire_radius_m
                .max(self.bodies[j].wire_radius_m);
            (c.distance_m, 2.0 * a)
        })
    }
}
