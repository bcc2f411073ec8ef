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
use super::drive::{Drive, Hold, Measure};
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
    /// The currents in time: profiles and the controller ([`super::drive`]); the default
    /// holds every body's `current_eff_a`.
    pub drive: Drive,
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
    /// The controller's hold since its last sample ([`super::drive::Hold`]; none without a
    /// controller).
    #[serde(default)]
    pub hold: Option<Hold>,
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
            hold: None,
        };
        // the controller's first sample, at rest at t = 0
        if let Some(c) = &self.drive.controller {
            let (x, rate) = self.measure(&st, c.measure);
            st.hold = Some(c.sample(None, 0.0, c.nominal_a, x, rate));
        }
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

    /// The effective current `nI` (A) of every body at time `t` (s) under the state's
    /// controller hold ([`Drive::current_eff`]).
    pub fn currents(&self, st: &RigidState, t: f64) -> Vec<f64> {
        self.bodies
            .iter()
            .enumerate()
            .map(|(k, b)| {
                self.drive
                    .current_eff(k, b.current_eff_a, t, st.hold.as_ref())
            })
            .collect()
    }

    /// What a controller measures in a state ([`Measure`]): the centre distance of the first
    /// two coils `d` (m) and its rate `ḋ = (c₁ − c₀)·(v₁ − v₀)/d` (m/s), or the angle between
    /// the panels `θ₁ − θ₀` (deg) and its rate (deg/s).
    pub fn measure(&self, st: &RigidState, m: Measure) -> (f64, f64) {
        match m {
            Measure::Separation => {
                let p = self.poses(st);
                let d = self.centroid(1, &p[1]) - self.centroid(0, &p[0]);
                let (v0, _) = self.centroid_motion(st, 0);
                let (v1, _) = self.centroid_motion(st, 1);
                let n = d.norm();
                let rate = if n > 0.0 { d.dot(&(v1 - v0)) / n } else { 0.0 };
                (n, rate)
            }
            Measure::HingeAngle => (
                (st.bodies[1].theta - st.bodies[0].theta).to_degrees(),
                (st.bodies[1].theta_dot - st.bodies[0].theta_dot).to_degrees(),
            ),
            // a flexible coil's (built for mode = "expand" only)
            Measure::Opening => (0.0, 0.0),
        }
    }

    /// Magnetic loads on every body (force, moment about its reference point) at the
    /// effective currents `cur` (A).
    pub(crate) fn magnetic(&self, poses: &[Pose], cur: &[f64], loads: &mut [Load]) {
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
                            cur[j],
                            pi,
                            cur[i],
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
                        let mi = poses[i].rot * bi.area_local * cur[i];
                        let mj = poses[j].rot * bj.area_local * cur[j];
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

    /// Loads at a configuration, the coils carrying the effective currents `cur` (A).
    /// `signs`: the component signs of each tether's relative velocity for the seed's damping
    /// formula, frozen over a step (its sign switches are then taken between steps, which
    /// keeps the step's equations smooth); `None` uses the current velocities.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn eval(
        &self,
        poses: &[Pose],
        cur: &[f64],
        taut: &[bool],
        thetas: &[f64],
        rates: &[f64],
        signs: Option<&[[f64; 3]]>,
    ) -> Eval {
        let mut loads = vec![Load::default(); self.bodies.len()];
        self.magnetic(poses, cur, &mut loads);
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
        let cur = self.currents(st, st.t);
        let mut e = self.eval(&poses, &cur, taut, &thetas, &rates, signs);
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

    /// Magnetic force (N) and moment about the reference point (N m) on every body, at the
    /// currents of the state's time.
    pub fn magnetic_wrenches(&self, st: &RigidState) -> Vec<Wrench> {
        let poses = self.poses(st);
        let mut loads = vec![Load::default(); self.bodies.len()];
        self.magnetic(&poses, &self.currents(st, st.t), &mut loads);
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

    /// Energies of a state (the magnetic potential at the currents of its time).
    pub fn energy(&self, st: &RigidState) -> RigidEnergy {
        let mut e = self.mechanical_energy(st);
        e.magnetic_j = self.magnetic_energy_with(&self.poses(st), &self.currents(st, st.t));
        e
    }

    /// Magnetic potential at fixed effective currents `cur` (A), in J:
    /// `U = −Σ_{i<j} I_i I_j M_ij` (Biot-Savart) or `−Σ m_j · B_i(r_j)` (dipole), so that the
    /// magnetic force at those currents is `−∇U`.
    pub fn magnetic_energy_with(&self, poses: &[Pose], cur: &[f64]) -> f64 {
        let mut u = 0.0;
        for ((i, j), m) in self.pairs().zip(self.couplings(poses)) {
            u -= cur[i] * cur[j] * m;
        }
        u
    }

    /// The supplies' share of the mechanical energy over a step from `s0` to `s1` (J), with
    /// prescribed currents: the potential `U(q, t) = −Σ_{i<j} P_ij(t) M_ij(q)`, `P_ij = I_i I_j`,
    /// changes by `dU = −Σ P dM − Σ M dP`; the first part is minus the work of the magnetic
    /// force at fixed currents, the second is `∂U/∂t dt`, what the supplies add to the
    /// mechanical energy `KE + U + U_tether + U_spring + W_diss`. Over the step,
    /// `∫ ∂U/∂t dt ≈ −Σ (P_ij(t₁) − P_ij(t₀)) (M_ij(q₀) + M_ij(q₁))/2`, the trapezoidal rule in M
    /// (the same as `ΔU` less the trapezoidal work `Σ (P₀ + P₁)/2 ΔM`). Zero at constant
    /// current.
    pub fn supply_step(&self, s0: &RigidState, s1: &RigidState) -> f64 {
        let (c0, c1) = (self.currents(s0, s0.t), self.currents(s1, s1.t));
        let m0 = self.couplings(&self.poses(s0));
        let m1 = self.couplings(&self.poses(s1));
        self.pairs()
            .zip(m0.iter().zip(&m1))
            .map(|((i, j), (a, b))| -(c1[i] * c1[j] - c0[i] * c0[j]) * 0.5 * (a + b))
            .sum()
    }

    /// The self-field energy `½ Σ L_k (n_k I_k)²` (J) at the effective currents `cur` (A), with
    /// each coil's self-inductance per turn² ([`Drive::self_inductance_h`]; zero where it is
    /// not known). Constant for a rigid coil at constant current.
    pub fn self_field_energy(&self, cur: &[f64]) -> f64 {
        cur.iter()
            .zip(&self.drive.self_inductance_h)
            .map(|(i, l)| 0.5 * l * i * i)
            .sum()
    }

    /// The coil pairs `(i, j)`, `i < j`, in the order of [`RigidSystem::couplings`].
    pub fn pairs(&self) -> impl Iterator<Item = (usize, usize)> {
        let nb = self.bodies.len();
        (0..nb).flat_map(|j| (0..j).map(move |i| (i, j)))
    }

    /// The coupling of every pair of coils per unit effective currents (H), in the order of
    /// [`RigidSystem::pairs`]: the mutual inductance `M_ij` of the node loops (Biot-Savart),
    /// or `â_j · B(â_i, r_ij)` of the dipoles of unit current (`â` the vector areas), so that
    /// `U = −Σ I_i I_j M_ij`.
    pub fn couplings(&self, poses: &[Pose]) -> Vec<f64> {
        let polys: Vec<Option<Polyline>> = if self.law == ForceLaw::BiotSavart {
            (0..self.bodies.len())
                .map(|i| Polyline::new(self.nodes(i, &poses[i])).ok())
                .collect()
        } else {
            Vec::new()
        };
        self.pairs()
            .map(|(i, j)| {
                let (bi, bj) = (&self.bodies[i], &self.bodies[j]);
                match self.law {
                    ForceLaw::BiotSavart => match (&polys[i], &polys[j]) {
                        (Some(pi), Some(pj)) => mutual_inductance_with(
                            pj,
                            pi,
                            bj.quadrature.max(bi.quadrature),
                            &self.summation,
                        ),
                        _ => 0.0,
                    },
                    _ => {
                        let ci = self.centroid(i, &poses[i]);
                        let cj = self.centroid(j, &poses[j]);
                        let ai = poses[i].rot * bi.area_local;
                        let aj = poses[j].rot * bj.area_local;
                        aj.dot(&dipole_field(ai, cj - ci))
                    }
                }
            })
            .collect()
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
        let cur = self.currents(st, st.t);
        let e = self.eval(&poses, &cur, &st.taut, &th, &rates, None);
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
