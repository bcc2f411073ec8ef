//! `hoop run` for the rigid modes: Separate (tethers, seed §3.2.1), Unfold (hinged panels,
//! seed §3.2.2) and free flight (seed §3.1.2). The [`RigidProblem`] built by
//! [`crate::scenario::build`] as a [`Simulation`] of the one run loop ([`super::driver`]):
//! the same outputs as Expand (summary.json, timeseries.csv, positions.npy, ParaView series,
//! checkpoint), the energy balance, and the deployment time by the seed's criterion (§4.3.2.1).

use super::driver::{End, Layout, Output, Simulation, Status};
use super::steady::SeedTest;
use crate::error::Result;
use crate::magnetics::laws::ForceLaw;
use crate::scenario::build::RigidProblem;
use crate::scenario::{Mode, Solver};
use crate::system::rigid::{Joint, RigidEnergy, RigidState, RigidSystem, TetherDamping};
use crate::Vec3;
use serde::{Deserialize, Serialize};

/// Centre distance of the first two coils (m).
pub fn separation(sys: &RigidSystem, st: &RigidState) -> f64 {
    let p = sys.poses(st);
    (sys.centroid(1, &p[1]) - sys.centroid(0, &p[0])).norm()
}

/// Angle between the panels θ_1 − θ_0 (rad).
pub fn hinge_angle(st: &RigidState) -> f64 {
    st.bodies[1].theta - st.bodies[0].theta
}

/// The seed's steady-state measures (§4.3.2.1), in its units (lengths in R, time in 1 s,
/// hinge angles in rad): the largest relative speed and acceleration against coil 0.
pub fn steady_measures(p: &RigidProblem, st: &RigidState) -> (f64, f64) {
    let sys = &p.system;
    let (mut v, mut a): (f64, f64) = (0.0, 0.0);
    if p.mode == Mode::Unfold {
        let (w0, al0) = sys.hinge_motion(st, 0);
        for i in 1..sys.bodies.len() {
            let (w, al) = sys.hinge_motion(st, i);
            v = v.max((w - w0).abs());
            a = a.max((al - al0).abs());
        }
    } else {
        let r = sys.length_scale_m;
        let (v0, a0) = sys.centroid_motion(st, 0);
        for i in 1..sys.bodies.len() {
            let (vi, ai) = sys.centroid_motion(st, i);
            v = v.max((vi - v0).norm() / r);
            a = a.max((ai - a0).norm() / r);
        }
    }
    (v, a)
}

/// Columns of a rigid run's timeseries.csv (`hinge_angle_deg` in unfold mode only; then one
/// `tether_tension_<k>_n` per tether and one `current_<k>_a` per coil, A per turn).
/// `magnetic_j` is the potential `U = −Σ I_i I_j M_ij` at the currents of the time,
/// `field_energy_j` the field's energy `W_m = ½ Σ L_i I_i² + Σ_{i<j} M_ij I_i I_j` (effective
/// currents), `supply_work_j` the supplies' work `W_s = ∫ Σ I_i dΦ_i`.
pub const COLUMNS: [&str; 24] = [
    "t",
    "separation_m",
    "hinge_angle_deg",
    "steady_speed_seed",
    "steady_accel_seed",
    "kinetic_j",
    "magnetic_j",
    "tether_j",
    "spring_j",
    "dissipated_j",
    "field_energy_j",
    "supply_work_j",
    "energy_balance_error_rel",
    "spring_torque_n_m",
    "momentum_x_kg_m_s",
    "momentum_y_kg_m_s",
    "momentum_z_kg_m_s",
    "angular_momentum_x_kg_m2_s",
    "angular_momentum_y_kg_m2_s",
    "angular_momentum_z_kg_m2_s",
    "steps",
    "dt_s",
    "rejected_steps",
    "events",
];

/// The run's books of a rigid run: the energy balance, step counts, the seed's steady-state
/// test, peaks and the closest approach.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RigidBooks {
    /// Initial total energy (J).
    pub e0: f64,
    /// Largest energy that has flowed (J), the balance's scale.
    pub e_scale: f64,
    /// Largest energy-balance error over the outputs.
    pub max_balance: f64,
    /// Energy dissipated so far (J).
    pub dissipated_j: f64,
    /// Accepted steps.
    pub steps: u64,
    /// Rejected steps.
    pub rejected: u64,
    /// Slack/taut events located.
    pub events: u64,
    /// The seed's steady-state test.
    pub steady: SeedTest,
    /// Peak centre distance (m).
    pub peak_separation: f64,
    /// Peak hinge angle (rad).
    pub peak_angle: f64,
    /// Time the stop separation was reached (s).
    pub separation_time: Option<f64>,
    /// Smallest coil-to-coil node distance (m).
    pub closest: f64,
    /// The supplies' share of the mechanical energy so far (J), `∫ ∂U/∂t dt` of the potential
    /// `U(q, t)` at prescribed currents ([`RigidSystem::supply_step`]).
    #[serde(default)]
    pub supply_mech_j: f64,
    /// The potential `U` at t = 0 (J).
    #[serde(default)]
    pub u0: f64,
    /// The self-field energy `½ Σ L_i I_i²` at t = 0 (J).
    #[serde(default)]
    pub self0: f64,
    /// Largest current magnitude per turn of each coil so far (A).
    #[serde(default)]
    pub peak_current: Vec<f64>,
}

/// A rigid coil in a rigid run's summary.
#[derive(Debug, Clone, Serialize)]
pub struct RigidBody {
    /// Name.
    pub name: String,
    /// Mass (kg).
    pub mass_kg: f64,
    /// Nodes.
    pub nodes: usize,
    /// Effective current (A): `turns × current`, the constant (or nominal) one.
    pub current_eff_a: f64,
    /// Current per turn at the end (A).
    pub current_final_a: f64,
    /// Largest current magnitude per turn over the run (A).
    pub current_peak_a: f64,
    /// How the current was set: `constant`, `profile`, `ramp` or `controller`.
    pub current_source: &'static str,
    /// Moment of inertia about the hinge (kg m²), hinged coils.
    pub inertia_hinge_kg_m2: Option<f64>,
}

/// The end state in a rigid run's summary.
#[derive(Debug, Clone, Serialize)]
pub struct RigidFinal {
    /// Centre distance of coils 0 and 1 (m).
    pub separation_m: f64,
    /// Angle between the panels (deg), Unfold.
    pub hinge_angle_deg: Option<f64>,
    /// Tether tensions (N).
    pub tether_tension_n: Vec<f64>,
    /// Tether lengths (m).
    pub tether_length_m: Vec<f64>,
    /// Torsion spring torque at the last output (N m), Unfold.
    pub spring_torque_n_m: Option<f64>,
}

/// Peaks over a rigid run.
#[derive(Debug, Clone, Serialize)]
pub struct RigidPeak {
    /// Largest centre distance (m).
    pub separation_m: f64,
    /// Largest angle between the panels (deg), Unfold.
    pub hinge_angle_deg: Option<f64>,
    /// Overshoot past the end state, `peak − final` separation (m), when steady.
    pub overshoot_m: Option<f64>,
    /// Overshoot past the end state, `peak − final` angle (deg), Unfold when steady.
    pub overshoot_deg: Option<f64>,
}

/// The summary of a rigid run (summary.json; the sweeps' and figures' metrics).
#[derive(Debug, Clone, Serialize)]
pub struct RigidSummary {
    /// `separate`, `unfold` or `free`.
    pub mode: String,
    /// How it ended.
    pub status: Status,
    /// Why, when it did not finish.
    pub message: Option<String>,
    /// Steady by the seed's criterion.
    pub steady: bool,
    /// Deployment time (s), when steady.
    pub deployment_time_s: Option<f64>,
    /// The criterion's ε (seed units).
    pub steady_eps: f64,
    /// How long it must hold (s).
    pub steady_hold_s: f64,
    /// Time at the end (s).
    pub t_end_s: f64,
    /// Accepted steps.
    pub steps: u64,
    /// Rejected steps.
    pub rejected_steps: u64,
    /// Located slack/taut events.
    pub events: u64,
    /// Wall time (s).
    pub wall_s: f64,
    /// Frames written.
    pub frames: usize,
    /// Force law between the coils.
    pub force_law: ForceLaw,
    /// Tether damping model, when there are tethers.
    pub tether_damping_model: Option<TetherDamping>,
    /// The coils.
    pub bodies: Vec<RigidBody>,
    /// The end state.
    #[serde(rename = "final")]
    pub final_state: RigidFinal,
    /// Peaks.
    pub peak: RigidPeak,
    /// Time to reach `solver.stop_separation` (s).
    pub separation_time_s: Option<f64>,
    /// Energy-balance error relative to the largest energy that flowed: the largest over the
    /// outputs, or at the end for a run without outputs; with varying currents the supply's
    /// work included (docs/rigid.md, "Current profiles and a controller").
    pub energy_balance_error_rel: f64,
    /// The supplies' work `W_s = ∫ Σ I_i dΦ_i` over the run (J).
    pub supply_work_j: f64,
    /// The controller's law (`seed`, `pd`), if any.
    pub controller: Option<&'static str>,
    /// Change of the total linear momentum (kg m/s).
    pub momentum_change_kg_m_s: f64,
    /// Change of the total angular momentum (kg m²/s).
    pub angular_momentum_change_kg_m2_s: f64,
    /// Smallest node distance between coils (m).
    pub min_coil_distance_m: Option<f64>,
}

/// Energy-balance error `|KE + U + U_tether + U_spring + W_diss − S − E0|` relative to the
/// largest energy that has flowed so far, `scale` (J, updated): the largest of
/// `KE + U_tether + U_spring + W_diss`, of the change of the conservative energy and of `|S|`.
/// `U(q, t) = −Σ I_i(t) I_j(t) M_ij(q)` is the magnetic potential at the currents of the time
/// and `S = ∫ ∂U/∂t dt` the supplies' share (`supply`, J; zero at constant current); the
/// same balance as `KE + U_tether + U_spring + W_m + W_diss − W_s`, with the field energy
/// `W_m = ½ Σ L_i I_i² − U` and the supplies' work `W_s = Δ(½ Σ L_i I_i²) − 2ΔU + S`.
fn energy_balance(
    e: &RigidEnergy,
    dissipated_j: f64,
    supply: f64,
    e0: f64,
    scale: &mut f64,
) -> f64 {
    let conservative = e.kinetic_j + e.magnetic_j + e.tether_j + e.spring_j;
    *scale = scale
        .max(e.kinetic_j + e.tether_j + e.spring_j + dissipated_j)
        .max((conservative - e0).abs())
        .max(supply.abs());
    if *scale > 0.0 {
        (conservative + dissipated_j - supply - e0).abs() / *scale
    } else {
        0.0
    }
}

/// The supplies' work `W_s = Δ(½ Σ L_i I_i²) − 2ΔU + S` (J) and the field energy
/// `W_m = ½ Σ L_i I_i² − U` (J) of a state whose potential is `u` (J), from the books.
fn supply_and_field(sys: &RigidSystem, st: &RigidState, u: f64, books: &RigidBooks) -> (f64, f64) {
    let self_j = sys.self_field_energy(&sys.currents(st, st.t));
    let w_s = (self_j - books.self0) - 2.0 * (u - books.u0) + books.supply_mech_j;
    (w_s, self_j - u)
}

/// Currents per turn (A) of every coil at a state.
fn currents_per_turn(sys: &RigidSystem, st: &RigidState) -> Vec<f64> {
    sys.currents(st, st.t)
        .iter()
        .enumerate()
        // a system built without a scenario lists no turns: the effective current
        .map(|(k, i)| i / sys.drive.turns.get(k).copied().unwrap_or(1.0))
        .collect()
}

/// A rigid run: the built problem as a [`Simulation`].
pub struct RigidRun<'a> {
    /// The problem.
    pub prob: &'a RigidProblem,
}

impl RigidRun<'_> {
    fn unfold(&self) -> bool {
        self.prob.mode == Mode::Unfold
    }

    /// The columns of timeseries.csv: [`COLUMNS`] (the hinge angle only where there is a hinge,
    /// no column of NaN), then one tension per tether.
    fn columns(&self) -> Vec<String> {
        let unfold = self.unfold();
        let mut columns: Vec<String> = COLUMNS
            .iter()
            .filter(|c| unfold || **c != "hinge_angle_deg")
            .map(|s| s.to_string())
            .collect();
        for k in 0..self.prob.system.tether_count() {
            columns.push(format!("tether_tension_{k}_n"));
        }
        for k in 0..self.prob.system.bodies.len() {
            columns.push(format!("current_{k}_a"));
        }
        columns
    }
}

impl Simulation for RigidRun<'_> {
    type State = RigidState;
    type Books = RigidBooks;
    type Workspace = ();
    type Report = Vec<f64>;
    type Summary = RigidSummary;
    const KIND: &'static str = "rigid";

    fn solver(&self) -> &Solver {
        &self.prob.solver
    }

    fn start(&self) -> Result<(RigidState, RigidBooks)> {
        let sys = &self.prob.system;
        let st = self.prob.state0.clone();
        let e = sys.energy(&st);
        let books = RigidBooks {
            supply_mech_j: 0.0,
            u0: e.magnetic_j,
            self0: sys.self_field_energy(&sys.currents(&st, st.t)),
            peak_current: currents_per_turn(sys, &st)
                .iter()
                .map(|i| i.abs())
                .collect(),
            e0: e.kinetic_j + e.magnetic_j + e.tether_j + e.spring_j,
            e_scale: 0.0,
            max_balance: 0.0,
            dissipated_j: 0.0,
            steps: 0,
            rejected: 0,
            events: 0,
            steady: SeedTest::default(),
            peak_separation: separation(sys, &st),
            peak_angle: if self.unfold() { hinge_angle(&st) } else { 0.0 },
            separation_time: None,
            closest: f64::MAX,
        };
        Ok((st, books))
    }

    fn check(&self, st: &RigidState) -> std::result::Result<(), String> {
        let sys = &self.prob.system;
        if st.bodies.len() != sys.bodies.len() || st.taut.len() != sys.tether_count() {
            return Err(format!(
                "the checkpoint holds {} coils and {} tethers, the scenario {} and {} (a \
                 checkpoint of another scenario): start the run again without --resume",
                st.bodies.len(),
                st.taut.len(),
                sys.bodies.len(),
                sys.tether_count()
            ));
        }
        Ok(())
    }

    fn time(st: &RigidState) -> f64 {
        st.t
    }

    fn dt_mut(st: &mut RigidState) -> &mut f64 {
        &mut st.dt
    }

    fn step(&self, st: &mut RigidState, books: &mut RigidBooks, _ws: &mut ()) -> Result<()> {
        let s = self.prob.system.step(st)?;
        books.steps += 1;
        books.rejected += s.rejected;
        books.events += s.event as u64;
        books.dissipated_j += s.dissipated_j;
        books.supply_mech_j += s.supply_j;
        Ok(())
    }

    /// The steady-state criterion at every accepted step (seed §4.3.2.1), the stop
    /// separation, peaks, and collisions.
    fn after_step(
        &self,
        prev: &RigidState,
        next: &RigidState,
        books: &mut RigidBooks,
    ) -> std::result::Result<(), String> {
        let sys = &self.prob.system;
        let sv = &self.prob.solver;
        let mut measures = steady_measures(self.prob, next);
        if self
            .prob
            .system
            .drive
            .profiles_end()
            .is_some_and(|end| next.t < end - crate::system::drive::time_eps(end))
        {
            // not steady while a prescribed current still changes: the deployment time is
            // never before the profiles' end
            measures.0 = measures.0.max(2.0 * sv.steady_eps);
        }
        books
            .steady
            .after_step((prev.t, next.t), measures, sv.steady_eps, sv.steady_hold);
        let sep = separation(sys, next);
        if let (Some(stop_at), None) = (sv.stop_separation, books.separation_time) {
            if sep >= stop_at {
                let s0 = separation(sys, prev);
                let f = ((stop_at - s0) / (sep - s0)).clamp(0.0, 1.0);
                books.separation_time = Some(prev.t + f * (next.t - prev.t));
            }
        }
        books.peak_separation = books.peak_separation.max(sep);
        if !sys.drive.is_constant() {
            let cur = currents_per_turn(sys, next);
            books.peak_current.resize(cur.len(), 0.0);
            for (p, i) in books.peak_current.iter_mut().zip(&cur) {
                *p = p.max(i.abs());
            }
        }
        if self.unfold() {
            books.peak_angle = books.peak_angle.max(hinge_angle(next));
        }
        if let Some((d, two_a)) = sys.closest_approach(next) {
            books.closest = books.closest.min(d);
            if d < two_a {
                return Err(format!(
                    "coils collided at t = {:.6} s: {d:.3e} m apart, less than 2a = {two_a:.3e} m",
                    next.t
                ));
            }
        }
        Ok(())
    }

    fn report(&self, _st: &RigidState, _books: &RigidBooks) -> Vec<f64> {
        Vec::new()
    }

    fn output(&self, st: &mut RigidState, books: &mut RigidBooks) -> Result<Output<Vec<f64>>> {
        let sys = &self.prob.system;
        let e = sys.energy(st);
        let balance = energy_balance(
            &e,
            books.dissipated_j,
            books.supply_mech_j,
            books.e0,
            &mut books.e_scale,
        );
        let (w_s, w_m) = supply_and_field(sys, st, e.magnetic_j, books);
        books.max_balance = books.max_balance.max(balance);
        let (p, l) = sys.momentum(st);
        let (sv_, sa_) = steady_measures(self.prob, st);
        let torque = sys.springs().next().map_or(0.0, |s| {
            s.stiffness_n_m_rad * (st.bodies[s.b].theta - st.bodies[s.a].theta - s.natural_rad)
        });
        let mut row = vec![st.t, separation(sys, st)];
        if self.unfold() {
            row.push(hinge_angle(st).to_degrees());
        }
        row.extend([
            sv_,
            sa_,
            e.kinetic_j,
            e.magnetic_j,
            e.tether_j,
            e.spring_j,
            books.dissipated_j,
            w_m,
            w_s,
            balance,
            torque,
            p.x,
            p.y,
            p.z,
            l.x,
            l.y,
            l.z,
            books.steps as f64,
            st.dt,
            books.rejected as f64,
            books.events as f64,
        ]);
        row.extend(sys.tethers_now(st).iter().map(|(t, _)| *t));
        row.extend(currents_per_turn(sys, st));
        let poses = sys.poses(st);
        let loops: Vec<Vec<Vec3>> = (0..sys.bodies.len())
            .map(|i| sys.nodes(i, &poses[i]))
            .collect();
        let velocities: Vec<[f64; 3]> = (0..sys.bodies.len())
            .flat_map(|i| {
                let p = poses[i];
                loops[i].iter().map(move |x| p.velocity(x).into())
            })
            .collect();
        let diverged = (!balance.is_finite() || balance > 0.5).then(|| {
            format!(
                "diverged at t = {:.6} s: energy balance error {balance:.3e} (energy blow-up)",
                st.t
            )
        });
        Ok(Output {
            row: row.clone(),
            tables: Vec::new(),
            loops,
            velocities,
            directors: Vec::new(),
            report: row,
            diverged,
        })
    }

    fn done(&self, books: &RigidBooks) -> bool {
        books.steady.steady || books.separation_time.is_some()
    }

    fn summary(
        &self,
        st: &RigidState,
        books: &RigidBooks,
        last: &Vec<f64>,
        end: &End,
    ) -> RigidSummary {
        let sys = &self.prob.system;
        let unfold = self.unfold();
        let tn = sys.tethers_now(st);
        let (p, l) = sys.momentum(st);
        let (p0, l0) = sys.momentum(&self.prob.state0);
        let columns = self.columns();
        let col = |name: &str| {
            columns
                .iter()
                .position(|c| c == name)
                .and_then(|k| last.get(k).copied())
        };
        let balance = if end.outputs {
            books.max_balance
        } else {
            // without outputs: the balance of the end state
            let mut scale = books.e_scale;
            let e = sys.energy(st);
            energy_balance(
                &e,
                books.dissipated_j,
                books.supply_mech_j,
                books.e0,
                &mut scale,
            )
        };
        let u_end = sys.energy(st).magnetic_j;
        let (supply_work_j, _) = supply_and_field(sys, st, u_end, books);
        let cur_end = currents_per_turn(sys, st);
        let source = |k: usize| -> &'static str {
            let d = &sys.drive;
            if d.controller.as_ref().is_some_and(|c| c.coil == k) {
                return "controller";
            }
            match d.profiles.get(k) {
                Some(Some(crate::system::drive::CurrentProfile::Ramp { .. })) => "ramp",
                Some(Some(_)) => "profile",
                _ => "constant",
            }
        };
        let steady = books.steady.steady;
        let mode = match self.prob.mode {
            Mode::Separate => "separate",
            Mode::Unfold => "unfold",
            Mode::Free => "free",
            Mode::Expand => "expand",
        };
        RigidSummary {
            mode: mode.into(),
            status: end.status,
            message: end.message.clone(),
            steady: books.steady.steady,
            deployment_time_s: books.steady.deployment_time(),
            steady_eps: self.prob.solver.steady_eps,
            steady_hold_s: self.prob.solver.steady_hold,
            t_end_s: st.t,
            steps: books.steps,
            rejected_steps: books.rejected,
            events: books.events,
            wall_s: end.wall_s,
            frames: end.frames,
            force_law: sys.law,
            tether_damping_model: sys.tethers().next().map(|t| t.model),
            bodies: sys
                .bodies
                .iter()
                .enumerate()
                .map(|(k, b)| RigidBody {
                    name: b.name.clone(),
                    mass_kg: b.mass_kg,
                    nodes: b.local.len(),
                    current_eff_a: b.current_eff_a,
                    current_final_a: cur_end[k],
                    current_peak_a: books
                        .peak_current
                        .get(k)
                        .copied()
                        .unwrap_or(0.0)
                        .max(cur_end[k].abs()),
                    current_source: source(k),
                    inertia_hinge_kg_m2: matches!(b.joint, Joint::Hinge { .. })
                        .then_some(b.inertia_hinge),
                })
                .collect(),
            final_state: RigidFinal {
                separation_m: separation(sys, st),
                hinge_angle_deg: unfold.then(|| hinge_angle(st).to_degrees()),
                tether_tension_n: tn.iter().map(|t| t.0).collect(),
                tether_length_m: tn.iter().map(|t| t.1).collect(),
                spring_torque_n_m: col("spring_torque_n_m").filter(|_| unfold),
            },
            peak: RigidPeak {
                separation_m: books.peak_separation,
                hinge_angle_deg: unfold.then(|| books.peak_angle.to_degrees()),
                overshoot_m: steady.then(|| books.peak_separation - separation(sys, st)),
                overshoot_deg: (steady && unfold)
                    .then(|| (books.peak_angle - hinge_angle(st)).to_degrees()),
            },
            separation_time_s: books.separation_time,
            energy_balance_error_rel: balance,
            supply_work_j,
            controller: sys.drive.controller.as_ref().map(|c| match c.law {
                crate::system::drive::ControlLaw::Seed { .. } => "seed",
                crate::system::drive::ControlLaw::Pd { .. } => "pd",
            }),
            momentum_change_kg_m_s: (p - p0).norm(),
            angular_momentum_change_kg_m2_s: (l - l0).norm(),
            min_coil_distance_m: (books.closest < f64::MAX).then_some(books.closest),
        }
    }

    fn layout(&self) -> Layout {
        let sys = &self.prob.system;
        Layout {
            columns: self.columns(),
            tables: Vec::new(),
            frame_nodes: sys.bodies.iter().map(|b| b.local.len()).sum(),
            series: "coils.pvd".into(),
        }
    }
}

/// Integrate a built problem to its end (steady state, `t_end` or the stop separation) with no
/// files written and no outputs (steps land on `t_end` only; the energy balance is the end
/// state's).
pub fn simulate(prob: &RigidProblem) -> Result<RigidSummary> {
    simulate_observed(prob, |_, _| {})
}

/// [`simulate`], calling `observe(system, state)` at the start and after every accepted step
/// (time histories for figures).
pub fn simulate_observed(
    prob: &RigidProblem,
    mut observe: impl FnMut(&RigidSystem, &RigidState),
) -> Result<RigidSummary> {
    let sim = RigidRun { prob };
    let never = std::sync::atomic::AtomicBool::new(false);
    let sys = &prob.system;
    let d = super::driver::Drive {
        outputs: false,
        stop: &never,
        progress: &mut |_, _| {},
        observe: &mut |st: &RigidState| observe(sys, st),
    };
    let ck = super::driver::start(&sim)?;
    let mut memory = super::driver::Memory::default();
    Ok(super::driver::drive(&sim, ck, false, &mut memory, d)?.summary)
}
