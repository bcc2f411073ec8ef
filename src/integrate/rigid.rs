//! The rigid coils' part of the split step (docs/rigid.md): the implicit midpoint stage of the
//! forces among them (magnetic, tethers, torsion springs, hinge dampers) and their free rotation
//! on the group, `q₁ = exp(h ω_m) q₀`, Newton with a finite-difference Jacobian; the half kicks
//! by a flexible coil's wrenches; the error estimate (the Taylor predictor's distance filtered
//! through the stage's Newton matrix); a rigid-only accepted step under the shared controller.

use super::controller::{controlled_step, StepFail, StepStats};
use crate::error::Result;
use crate::system::rigid::{quat, quat_arr, Joint, Pose, RigidState, RigidSystem, Wrench};
use crate::Vec3;
use nalgebra::{DMatrix, DVector, Unit, UnitQuaternion};

pub(crate) type Lu = nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>;

/// Work (J) of generalised forces `q0` → `q1` over the displacement `dq` by the trapezoidal rule
/// (none when the forces are empty).
fn trapezoid_work(q0: &[f64], q1: &[f64], dq: &[f64]) -> f64 {
    q0.iter()
        .zip(q1)
        .zip(dq)
        .map(|((a, b), d)| 0.5 * (a + b) * d)
        .sum()
}

impl RigidSystem {
    /// The trial end state and midpoint poses for the velocity unknowns `u` over a step `h`.
    pub(crate) fn trial(
        &self,
        s0: &RigidState,
        u: &[f64],
        h: f64,
    ) -> (RigidState, Vec<Pose>, Vec<f64>, Vec<f64>) {
        let mut s1 = s0.clone();
        let mut mid = Vec::with_capacity(self.bodies.len());
        let mut th_mid = vec![0.0; self.bodies.len()];
        let mut rate_mid = vec![0.0; self.bodies.len()];
        let mut k = 0;
        for (i, b) in self.bodies.iter().enumerate() {
            let b0 = &s0.bodies[i];
            match b.joint {
                Joint::Free => {
                    let v0 = Vec3::from(b0.v);
                    let v1 = Vec3::new(u[k], u[k + 1], u[k + 2]);
                    let w = Vec3::new(u[k + 3], u[k + 4], u[k + 5]);
                    k += 6;
                    let c0 = Vec3::from(b0.c);
                    let c1 = c0 + (v0 + v1) * (0.5 * h);
                    let q0 = quat(&b0.q);
                    let qm = UnitQuaternion::from_scaled_axis(w * (0.5 * h)) * q0;
                    let q1 = UnitQuaternion::from_scaled_axis(w * h) * q0;
                    let iwm = self.inertia_world(b, &qm);
                    let spin1 = (iwm * w) * 2.0 - Vec3::from(b0.spin);
                    mid.push(Pose {
                        rho: (c0 + c1) * 0.5,
                        rot: qm,
                        vel: (v0 + v1) * 0.5,
                        omega: w,
                    });
                    let bs = &mut s1.bodies[i];
                    bs.c = c1.into();
                    bs.v = v1.into();
                    bs.q = quat_arr(&q1);
                    bs.spin = spin1.into();
                }
                Joint::Hinge { pivot, axis } => {
                    let r1 = u[k];
                    k += 1;
                    let t1 = b0.theta + 0.5 * h * (b0.theta_dot + r1);
                    let tm = 0.5 * (b0.theta + t1);
                    let rm = 0.5 * (b0.theta_dot + r1);
                    th_mid[i] = tm;
                    rate_mid[i] = rm;
                    mid.push(Pose {
                        rho: pivot,
                        rot: UnitQuaternion::from_axis_angle(&Unit::new_unchecked(axis), tm),
                        vel: Vec3::zeros(),
                        omega: axis * rm,
                    });
                    s1.bodies[i].theta = t1;
                    s1.bodies[i].theta_dot = r1;
                }
                Joint::Slider { axis } => {
                    let v0 = Vec3::from(b0.v).dot(&axis);
                    let v1 = u[k];
                    k += 1;
                    let c0 = Vec3::from(b0.c);
                    let c1 = c0 + axis * (0.5 * h * (v0 + v1));
                    mid.push(Pose {
                        rho: (c0 + c1) * 0.5,
                        rot: UnitQuaternion::identity(),
                        vel: axis * (0.5 * (v0 + v1)),
                        omega: Vec3::zeros(),
                    });
                    s1.bodies[i].c = c1.into();
                    s1.bodies[i].v = (axis * v1).into();
                }
                Joint::Fixed => {
                    mid.push(Pose {
                        rho: b0.c.into(),
                        rot: UnitQuaternion::identity(),
                        vel: Vec3::zeros(),
                        omega: Vec3::zeros(),
                    });
                }
            }
        }
        (s1, mid, th_mid, rate_mid)
    }

    /// Residual of the midpoint equations, scaled to velocity units (m/s, rad/s).
    pub(crate) fn residual(
        &self,
        s0: &RigidState,
        u: &[f64],
        h: f64,
    ) -> (Vec<f64>, RigidState, f64) {
        let (s1, mid, th, rate) = self.trial(s0, u, h);
        // a prescribed current at the midpoint time: the midpoint rule of the non-autonomous
        // system, f(t + h/2, q̄)
        let cur = self.currents(s0, s0.t + 0.5 * h);
        let e = self.eval(&mid, &cur, &s0.taut, &th, &rate, Some(&s0.seed_signs));
        let mut r = Vec::with_capacity(u.len());
        for (i, b) in self.bodies.iter().enumerate() {
            let (b0, b1) = (&s0.bodies[i], &s1.bodies[i]);
            match b.joint {
                Joint::Free => {
                    let dv = Vec3::from(b1.v) - Vec3::from(b0.v) - e.loads[i].f * (h / b.mass_kg);
                    let iwm = self.inertia_world(b, &mid[i].rot);
                    let inv = iwm.try_inverse().unwrap_or_default();
                    let dw = inv * (Vec3::from(b1.spin) - Vec3::from(b0.spin) - e.loads[i].tau * h);
                    r.extend_from_slice(&[dv.x, dv.y, dv.z, dw.x, dw.y, dw.z]);
                }
                Joint::Hinge { axis, .. } => r.push(
                    b1.theta_dot - b0.theta_dot - h * e.loads[i].tau.dot(&axis) / b.inertia_hinge,
                ),
                Joint::Slider { axis } => r.push(
                    (Vec3::from(b1.v) - Vec3::from(b0.v)).dot(&axis)
                        - h * e.loads[i].f.dot(&axis) / b.mass_kg,
                ),
                Joint::Fixed => {}
            }
        }
        (r, s1, e.dissipation_w * h)
    }

    /// Weights turning generalised velocity errors into the dimensionless error norm
    /// (R/T units for velocities; angles times the body's reach).
    pub(crate) fn weights(&self) -> Vec<f64> {
        let r = self.length_scale_m;
        let mut w = Vec::with_capacity(self.dofs());
        for b in &self.bodies {
            match b.joint {
                Joint::Free => {
                    w.extend_from_slice(&[1.0 / r; 3]);
                    w.extend_from_slice(&[b.reach_m.max(r) / r; 3]);
                }
                Joint::Hinge { .. } => w.push(b.reach_m.max(r) / r),
                Joint::Slider { .. } => w.push(1.0 / r),
                Joint::Fixed => {}
            }
        }
        w
    }

    pub(crate) fn initial_guess(&self, s0: &RigidState, h: f64) -> Vec<f64> {
        let poses = self.poses(s0);
        let mut u = Vec::with_capacity(self.dofs());
        let mut k = 0;
        for (i, b) in self.bodies.iter().enumerate() {
            match b.joint {
                Joint::Free => {
                    for d in 0..3 {
                        u.push(s0.bodies[i].v[d] + h * s0.accel[k + d]);
                    }
                    for d in 0..3 {
                        u.push(poses[i].omega[d] + 0.5 * h * s0.accel[k + 3 + d]);
                    }
                    k += 6;
                }
                Joint::Hinge { .. } => {
                    u.push(s0.bodies[i].theta_dot + h * s0.accel[k]);
                    k += 1;
                }
                Joint::Slider { axis } => {
                    u.push(Vec3::from(s0.bodies[i].v).dot(&axis) + h * s0.accel[k]);
                    k += 1;
                }
                Joint::Fixed => {}
            }
        }
        u
    }

    /// Solve one midpoint step of size `h` from `s0` (Newton with a finite-difference
    /// Jacobian). Returns the end state (accelerations not yet set) and the dissipated work.
    pub(crate) fn solve_step(
        &self,
        s0: &RigidState,
        h: f64,
    ) -> Option<(RigidState, f64, Option<Lu>)> {
        let n = self.dofs();
        let w = self.weights();
        let mut u = self.initial_guess(s0, h);
        if n == 0 {
            let (_, s1, diss) = self.residual(s0, &u, h);
            return Some((s1, diss, None));
        }
        let tol_u = 1e-4 * self.tolerance;
        let mut jac: Option<Lu> = None;
        for it in 0..24 {
            let (r, s1, diss) = self.residual(s0, &u, h);
            if r.iter().any(|v| !v.is_finite()) {
                return None;
            }
            if jac.is_none() || it == 8 || it == 16 {
                let mut j = DMatrix::zeros(n, n);
                for c in 0..n {
                    let du = 1e-7 * (u[c].abs() + 1.0 / w[c].max(1e-300));
                    let mut up = u.clone();
                    up[c] += du;
                    let (rp, ..) = self.residual(s0, &up, h);
                    for row in 0..n {
                        j[(row, c)] = (rp[row] - r[row]) / du;
                    }
                }
                jac = Some(j.lu());
            }
            let lu = jac.as_ref()?;
            let dx = lu.solve(&DVector::from_vec(r.clone()))?;
            let mut norm: f64 = 0.0;
            for c in 0..n {
                u[c] -= dx[c];
                norm = norm.max(dx[c].abs() * w[c]);
            }
            let rn = r
                .iter()
                .zip(&w)
                .map(|(a, b)| a.abs() * b)
                .fold(0.0, f64::max);
            if norm < tol_u && rn < 1e3 * tol_u {
                // the last correction is below the tolerance: its effect on the dissipated
                // work is of the same order
                let _ = s1;
                let (s1b, ..) = self.trial(s0, &u, h);
                return Some((s1b, diss, jac));
            }
        }
        None
    }

    /// Advance `st` by one accepted step: the split step of [`crate::integrate`] with no
    /// flexible coil (so no kicks: the implicit midpoint stage of the rigid coils' forces,
    /// magnetic, tethers, springs and dampers) under the shared step-size controller,
    /// slack/taut switches located as events. Errors when the step size collapses or a state
    /// is not finite.
    ///
    /// With time-varying currents ([`crate::system::drive`]): a controller due to sample at
    /// the step's start samples first (its jump in the current, if any, is booked as supply
    /// work), the step is cut to land on the currents' next breakpoint (the proposed step is
    /// kept for the one after), and the supply's share of the mechanical energy over the step,
    /// [`RigidSystem::supply_step`], is returned as `supply_j`.
    pub fn step(&self, st: &mut RigidState) -> Result<StepStats> {
        let mut supply_j = self.sample_controller(st);
        let proposed = st.dt.min(self.dt_max);
        // a step that ends within 1e3 time tolerances past the breakpoint (the driver landing
        // on an output that is the breakpoint up to round-off) is not cut: a cut would leave
        // the driver a remainder of a few 1e-12 s
        let brk = self
            .drive
            .next_break(st.t, st.hold.as_ref())
            .filter(|&b| st.t + proposed - b > 1e3 * crate::system::drive::time_eps(b));
        let h0 = brk.map_or(proposed, |b| (b - st.t).max(1e-12));
        let done = controlled_step(
            st.t,
            h0,
            |h| self.split_attempt(st, h),
            |s: &(RigidState, f64)| self.event_fn(st, &s.0),
            self.event_tol(),
            |s: &(RigidState, f64), h| self.event_guess(st, &s.0, h),
        )?;
        let (mut s1, dissipated_j) = done.state;
        let mut next_h = done.next_h;
        if let Some(b) = brk {
            // on the breakpoint: exactly there, and the step after is not shortened by the cut
            if (s1.t - b).abs() <= crate::system::drive::time_eps(b) {
                s1.t = b;
                next_h = next_h.max(proposed);
            }
        }
        self.settle(&mut s1, done.event, &[]);
        s1.dt = next_h.min(self.dt_max);
        if !self.drive.is_constant() {
            supply_j += self.supply_step(st, &s1);
        }
        *st = s1;
        Ok(StepStats {
            dissipated_j,
            impulse_j: 0.0,
            work_j: 0.0,
            supply_j,
            rejected: done.rejected,
            event: done.event,
        })
    }

    /// The controller's samples due at `st.t` (one, unless steps were missed): the new hold,
    /// and, where the current jumps (no slew limit), the jump's supply work
    /// `U(q, t⁺) − U(q, t⁻) = −Σ (P⁺ − P⁻) M(q)` (J) with the accelerations refreshed.
    fn sample_controller(&self, st: &mut RigidState) -> f64 {
        let Some(c) = &self.drive.controller else {
            return 0.0;
        };
        let mut hold = st.hold;
        if !c.sample_due(&mut hold, st.t, || self.measure(st, c.measure)) {
            return 0.0;
        }
        let before = self.currents(st, st.t);
        st.hold = hold;
        let after = self.currents(st, st.t);
        if before == after {
            return 0.0;
        }
        let poses = self.poses(st);
        st.accel = self.accelerations(st, &st.taut, Some(&st.seed_signs));
        self.magnetic_energy_with(&poses, &after) - self.magnetic_energy_with(&poses, &before)
    }

    /// After an accepted step: the tether modes at an event, the seed damping's signs, and the
    /// instantaneous accelerations (the steady-state test's) with the extra wrenches `extra`
    /// (a flexible coil's).
    pub(crate) fn settle(&self, s: &mut RigidState, event: bool, extra: &[Wrench]) {
        if event {
            self.set_modes(s, true);
        }
        s.seed_signs = self.seed_signs(s);
        s.accel = self.accelerations_with(s, &s.taut, Some(&s.seed_signs), extra);
    }

    /// One attempt of the split step of length `h` from `st`: the candidate end state with the
    /// work dissipated over it (J), and its error relative to the tolerance. With no flexible
    /// coil the kicks are empty (the forces between rigid coils are in the stage).
    #[allow(clippy::type_complexity)]
    pub(crate) fn split_attempt(
        &self,
        st: &RigidState,
        h: f64,
    ) -> std::result::Result<((RigidState, f64), f64), StepFail> {
        let (mut s1, diss, lu) = self
            .stage(st, h)
            .ok_or(StepFail::Reject("rigid stage: Newton did not converge"))?;
        let (_, err) = self.finish(st, &mut s1, (&[], &[]), h, lu.as_ref());
        s1.t = st.t + h;
        if !self.finite(&s1) {
            return Err(StepFail::Reject("rigid state not finite"));
        }
        Ok(((s1, diss), self.order_factor(st, h) * err / self.tolerance))
    }

    /// The predictor's order factor `h / (2h + 3h_prev)`: its distance is about
    /// `h²(h/6 + h_prev/4) ȧ`, the method's local error about `h³ ȧ / 12`.
    pub(crate) fn order_factor(&self, st: &RigidState, h: f64) -> f64 {
        let h_prev = if st.h_last > 0.0 { st.h_last } else { h };
        h / (2.0 * h + 3.0 * h_prev)
    }

    /// Kick by the wrenches `w` over `dt` (s): `v += dt F/M`, `π += dt τ` (free),
    /// `θ̇ += dt τ·a/I_hinge` (hinged), `v += dt (F·a) a/M` (slider).
    pub fn kick(&self, st: &mut RigidState, w: &[Wrench], dt: f64) {
        for ((b, s), (f, tau)) in self.bodies.iter().zip(st.bodies.iter_mut()).zip(w) {
            match b.joint {
                Joint::Free => {
                    s.v = (Vec3::from(s.v) + f * (dt / b.mass_kg)).into();
                    s.spin = (Vec3::from(s.spin) + tau * dt).into();
                }
                Joint::Hinge { axis, .. } => s.theta_dot += dt * tau.dot(&axis) / b.inertia_hinge,
                Joint::Slider { axis } => {
                    s.v = (Vec3::from(s.v) + axis * (dt * f.dot(&axis) / b.mass_kg)).into()
                }
                Joint::Fixed => {}
            }
        }
    }

    /// The implicit midpoint stage of the rigid coils over `h` (s) from `s0` (the state after
    /// the first kick): the forces among them (magnetic, Biot-Savart or dipole, cheap for a
    /// few bodies), tethers in the step's slack/taut modes, torsion springs, hinge dampers and
    /// the free rotation, `u₁ = u₀ + h a(mid)`, Newton with a finite-difference Jacobian.
    /// Returns the end state, the work dissipated (J) and the factorised Newton matrix
    /// `J = ∂r/∂u` (the error filter).
    pub(crate) fn stage(&self, s0: &RigidState, h: f64) -> Option<(RigidState, f64, Option<Lu>)> {
        self.solve_step(s0, h)
    }

    /// Work (J) of the magnetic forces among the rigid coils from `s0` to `s1`, by the
    /// trapezoidal rule (the integrator-only energy balance of a mixed system).
    pub(crate) fn magnetic_work(&self, s0: &RigidState, s1: &RigidState) -> f64 {
        if self.bodies.len() < 2 {
            return 0.0;
        }
        let dq = self.displacement(s0, s1);
        let q0 = self.generalised(&self.magnetic_wrenches(s0));
        let q1 = self.generalised(&self.magnetic_wrenches(s1));
        trapezoid_work(&q0, &q1, &dq)
    }

    /// Complete a split step from `s0`: `s1` is the stage's end state, which takes the second
    /// kick by `w.1` (the wrenches at its configuration; `w.0` those at `s0`; empty for
    /// none). Sets
    /// `s1.accel_mean` to the step's mean acceleration `(u₁ − u₀)/h` and `s1.h_last`, and
    /// returns the work of the
    /// wrenches by the trapezoidal rule (J) and the local error estimate in the error norm's
    /// units (relative to R): the distance from the Taylor predictor with the last step's mean
    /// acceleration, `Δq − h u₀ − h²/2 a`, filtered through the stage's Newton matrix `lu` (a
    /// stiff tether or spring that the stage holds does not limit the step), before the
    /// [`RigidSystem::order_factor`].
    pub(crate) fn finish(
        &self,
        s0: &RigidState,
        s1: &mut RigidState,
        w: (&[Wrench], &[Wrench]),
        h: f64,
        lu: Option<&Lu>,
    ) -> (f64, f64) {
        self.kick(s1, w.1, 0.5 * h);
        let (u0, u1) = (self.velocities(s0), self.velocities(s1));
        let dq = self.displacement(s0, s1);
        let (q0, q1) = (self.generalised(w.0), self.generalised(w.1));
        let work = trapezoid_work(&q0, &q1, &dq);
        let nd = dq.len();
        let mut e = DVector::from_fn(nd, |k, _| {
            let a = s0.accel_mean.get(k).or(s0.accel.get(k)).copied();
            dq[k] - h * u0[k] - 0.5 * h * h * a.unwrap_or(0.0)
        });
        if let Some(f) = lu.and_then(|lu| lu.solve(&e)) {
            e = f;
        }
        let wt = self.weights();
        let err = (0..nd).map(|k| e[k].abs() * wt[k]).fold(0.0, f64::max);
        s1.accel_mean = (0..nd).map(|k| (u1[k] - u0[k]) / h).collect();
        s1.h_last = h;
        (work, err)
    }
}
