//! `hoop run` for the Expand configuration (seed §3.4.6): a folded flexible coil opens under its
//! own magnetic force, with any rigid coils of a mixed system moving with it. The problem built
//! by [`crate::scenario::build`] as a [`Simulation`] of the one run loop
//! ([`super::driver`]): the books of the energy balance, the diagnostics row of every output,
//! the steady state (seed §4.3.2.1) and the deployment time, and the typed summary.

use super::driver::{End, Layout, Output, Restart, Simulation, Status};
use super::steady::WindowTest;
use crate::error::Result;
use crate::geometry::rigid_motion::speed_against_rigid_fit;
use crate::geometry::{best_fit_radius, min_clearance, Polyline};
use crate::hts::{HTS_MIN_BEND_DIAMETER_M, HTS_STRESS_LIMIT_PA};
use crate::integrate::flexible::Workspace;
use crate::magnetics::laws::CurrentMode;
use crate::scenario::build::ExpandProblem;
use crate::scenario::Solver;
use crate::system::flexible::{ExpandModel, State};
use crate::Vec3;
use serde::{Deserialize, Serialize};

/// Column names of `tethers.csv` (mixed systems with `[tethers]`): the tether's index, the
/// `[[coil]]` indices of the coils it joins, its tension (N, zero when slack) and length (m).
pub const TETHER_COLUMNS: [&str; 6] = ["t", "tether", "coil_a", "coil_b", "tension_n", "length_m"];

/// Column names of `bodies.csv` (mixed systems): the rigid coil's index in `[[coil]]`, its
/// centre, velocity, orientation quaternion and angular velocity (world axes), and its effective
/// current `nI` (A; prescribed in time by `current_profile` or `current_ramp_s`).
pub const BODY_COLUMNS: [&str; 16] = [
    "t",
    "coil",
    "x_m",
    "y_m",
    "z_m",
    "vx_m_s",
    "vy_m_s",
    "vz_m_s",
    "qw",
    "qx",
    "qy",
    "qz",
    "wx_rad_s",
    "wy_rad_s",
    "wz_rad_s",
    "current_a",
];

/// Column names of `timeseries.csv`, units in the names.
pub const COLUMNS: [&str; 34] = [
    "t",
    "kinetic_j",
    "magnetic_j",
    "elastic_j",
    "bending_j",
    "contact_j",
    "supply_work_j",
    "dissipated_j",
    "impulse_loss_j",
    "energy_balance_error_rel",
    "current_a",
    "inductance_h",
    "area_m2",
    "circularity",
    "radius_m",
    "tension_min_n",
    "tension_mean_n",
    "tension_max_n",
    "peak_curvature_per_m",
    "peak_stress_pa",
    "min_clearance_m",
    "momentum_x_kg_m_s",
    "momentum_y_kg_m_s",
    "momentum_z_kg_m_s",
    "angular_momentum_x_kg_m2_s",
    "angular_momentum_y_kg_m2_s",
    "angular_momentum_z_kg_m2_s",
    "max_speed_m_s",
    "max_accel_m_s2",
    "length_error_max_rel",
    "work_balance_error_rel",
    "steps",
    "dt_s",
    "rejected_steps",
];

/// One row of diagnostics.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, Default)]
pub struct Diagnostics {
    /// Time (s).
    pub t: f64,
    /// Kinetic energy (J).
    pub kinetic_j: f64,
    /// Magnetic energy ½ L I² or Φ²/2L (J).
    pub magnetic_j: f64,
    /// Elastic energy (J).
    pub elastic_j: f64,
    /// Bending energy (J).
    pub bending_j: f64,
    /// Contact barrier energy (J).
    pub contact_j: f64,
    /// Work done by the supply (J).
    pub supply_work_j: f64,
    /// Energy dissipated by damping (J), non-decreasing.
    pub dissipated_j: f64,
    /// Kinetic energy removed by the constraint impulses, the velocity projection onto the
    /// inextensible lengths (J), non-decreasing.
    pub impulse_loss_j: f64,
    /// |KE + U + W_mag + W_diss + W_impulse − W_supply − E0| / max(released, 1e-3 W_mag0).
    pub energy_balance_error_rel: f64,
    /// Effective current (A).
    pub current_a: f64,
    /// Inductance (H).
    pub inductance_h: f64,
    /// Enclosed (vector) area (m²).
    pub area_m2: f64,
    /// 4πA/P².
    pub circularity: f64,
    /// Radius of the best-fit circle in the best-fit plane (m).
    pub radius_m: f64,
    /// Minimum segment tension (N).
    pub tension_min_n: f64,
    /// Mean segment tension (N).
    pub tension_mean_n: f64,
    /// Maximum segment tension (N).
    pub tension_max_n: f64,
    /// Peak curvature (1/m).
    pub peak_curvature_per_m: f64,
    /// Peak axial stress: max tension / cross-section (Pa).
    pub peak_stress_pa: f64,
    /// Minimum clearance between non-adjacent parts (m); +inf when none within 10a.
    pub min_clearance_m: f64,
    /// Linear momentum (kg m/s).
    pub momentum: [f64; 3],
    /// Angular momentum about the origin (kg m²/s).
    pub angular_momentum: [f64; 3],
    /// Largest node speed (m/s).
    pub max_speed_m_s: f64,
    /// Largest node acceleration over the last step (m/s²).
    pub max_accel_m_s2: f64,
    /// Largest |segment length − rest length| / rest length.
    pub length_error_max_rel: f64,
    /// Integrator-only balance |KE + U_el + W_diss − W_forces − KE0 − U_el0| / max(W_forces, ·).
    pub work_balance_error_rel: f64,
    /// Accepted steps so far.
    pub steps: f64,
    /// Next step size (s).
    pub dt_s: f64,
    /// Rejected steps so far.
    pub rejected_steps: f64,
}

impl Diagnostics {
    fn values(&self) -> Vec<f64> {
        let mut v = vec![
            self.t,
            self.kinetic_j,
            self.magnetic_j,
            self.elastic_j,
            self.bending_j,
            self.contact_j,
            self.supply_work_j,
            self.dissipated_j,
            self.impulse_loss_j,
            self.energy_balance_error_rel,
            self.current_a,
            self.inductance_h,
            self.area_m2,
            self.circularity,
            self.radius_m,
            self.tension_min_n,
            self.tension_mean_n,
            self.tension_max_n,
            self.peak_curvature_per_m,
            self.peak_stress_pa,
            self.min_clearance_m,
        ];
        v.extend(self.momentum);
        v.extend(self.angular_momentum);
        v.extend([
            self.max_speed_m_s,
            self.max_accel_m_s2,
            self.length_error_max_rel,
            self.work_balance_error_rel,
            self.steps,
            self.dt_s,
            self.rejected_steps,
        ]);
        v
    }
}

/// The run's books of an Expand run: the energy balance's references and integrals, step
/// counts, the steady-state test and the extremes over the outputs.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ExpandBooks {
    /// Total energy at the start (J), the balance's reference.
    pub energy0_j: f64,
    /// Kinetic + elastic energy at the start (J), the integrator-only balance's reference.
    pub energy0_mech_j: f64,
    /// Inductance at the start (H).
    pub inductance0_h: f64,
    /// Mutual magnetic energy of all coil pairs at the start (J).
    pub mutual0_j: f64,
    /// Work done by the supplies, `I² (L − L₀) + 2 Δ(Σ I_a I_b M_ab)` at constant current
    /// (J), brought up to date at outputs.
    pub supply_work_j: f64,
    /// Energy dissipated by damping (J): shape damping, bending viscosity, Kelvin-Voigt, the
    /// viscous end velocity and the rigid coils' dampers. Non-decreasing.
    pub dissipated_j: f64,
    /// Kinetic energy removed by the velocity projection onto the inextensible lengths (J), the
    /// inelastic (Carnot) loss of the constraint impulses `−Gᵀμ` at the step ends: a genuine
    /// impulsive loss when the velocity is incompatible with the lengths (a ring of full length
    /// given a radial velocity), otherwise the O(h²) drift of `G(x₁) v₁` from zero. Kept apart
    /// from `dissipated_j`, in the energy balance. Non-decreasing.
    pub impulse_loss_j: f64,
    /// Work done on the nodes by the explicit forces (magnetic, bending, contact), by the
    /// trapezoidal rule over each step (J): the integrator-only balance
    /// `KE + U_el + W_diss − W_forces = const` isolates time-stepping error from the
    /// force-versus-inductance consistency of the spatial discretisation.
    pub work_j: f64,
    /// Accepted steps.
    pub steps: u64,
    /// Rejected steps.
    pub rejected: u64,
    /// The steady-state test.
    pub steady: WindowTest,
    /// Largest energy-balance error so far.
    pub max_balance: f64,
    /// The output time of `max_balance` (s).
    pub max_balance_t: f64,
    /// Smallest clearance so far (m).
    pub min_clearance: f64,
    /// Largest curvature so far (1/m).
    pub peak_curvature: f64,
    /// Largest stress so far (Pa).
    pub peak_stress: f64,
    /// With a prescribed current: the supply's share of the mechanical energy so far (J),
    /// `S = ∫ ∂U/∂t dt` of `U = −½ L(x) I(t)²` ([`ExpandModel::step`]).
    #[serde(default)]
    pub supply_mech_j: f64,
    /// The effective current at the start (A).
    #[serde(default)]
    pub current0_a: f64,
    /// The first times (s) the enclosed area reached [`OPENING_FRACTIONS`] of the circle's
    /// ([`opening_fraction`]), between accepted steps by linear interpolation.
    #[serde(default)]
    pub opening_s: [Option<f64>; 2],
}

/// The fractions of the circle's area whose first crossings are the opening times
/// (`opening_time_90_s`, `opening_time_99_s`).
pub const OPENING_FRACTIONS: [f64; 2] = [0.90, 0.99];

/// The flexible coil's enclosed area over the area `π R²` of the circle of its length,
/// `R = L/2π` ([`crate::system::flexible::opening`]; the deployed shape: the regular N-gon of
/// that perimeter encloses `1 − π²/3N²` of it).
pub fn opening_fraction(x: &[[f64; 3]], radius_m: f64) -> f64 {
    crate::system::flexible::opening(x, None, radius_m).0
}

/// The final shape in an Expand summary.
#[derive(Debug, Clone, Serialize)]
pub struct ExpandFinal {
    /// `4πA/P²` at the last output.
    pub circularity: f64,
    /// Radius of the best-fit circle (m).
    pub radius_m: f64,
    /// `L/2π` (m), the radius of the circle of the wire's length.
    pub radius_expected_m: f64,
    /// Mean segment tension (N).
    pub tension_mean_n: f64,
    /// Largest segment tension (N).
    pub tension_max_n: f64,
    /// Enclosed area (m²).
    pub area_m2: f64,
    /// Energy dissipated by damping over the run (J).
    pub dissipated_j: f64,
    /// Kinetic energy removed by the constraint impulses over the run (J).
    pub impulse_loss_j: f64,
    /// Tether tensions (N) of a mixed system's rigid coils.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tether_tension_n: Option<Vec<f64>>,
    /// Tether lengths (m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tether_length_m: Option<Vec<f64>>,
}

/// The HTS tape's limits against the run's extremes.
#[derive(Debug, Clone, Serialize)]
pub struct HtsLimits {
    /// Minimum bend diameter (m).
    pub min_bend_diameter_m: f64,
    /// The curvature it allows (1/m).
    pub curvature_limit_per_m: f64,
    /// Whether the peak curvature exceeded it.
    pub curvature_exceeded: bool,
    /// Stress before irreversible degradation (Pa).
    pub stress_limit_pa: f64,
    /// Whether the peak stress exceeded it.
    pub stress_exceeded: bool,
}

/// A rigid coil of a mixed system at the end.
#[derive(Debug, Clone, Serialize)]
pub struct BodySummary {
    /// Its index in `[[coil]]`.
    pub coil: usize,
    /// Name.
    pub name: String,
    /// How it moves: `free`, `axial` or `fixed`.
    pub motion: String,
    /// Mass (kg).
    pub mass_kg: f64,
    /// Centre (m).
    pub center_m: [f64; 3],
    /// Velocity (m/s).
    pub velocity_m_s: [f64; 3],
    /// Orientation (w, x, y, z).
    pub quaternion_wxyz: [f64; 4],
    /// Angular velocity, world axes (rad/s).
    pub angular_velocity_rad_s: [f64; 3],
}

/// The summary of an Expand run (summary.json).
#[derive(Debug, Clone, Serialize)]
pub struct ExpandSummary {
    /// `"expand"`.
    pub mode: String,
    /// How the run ended.
    pub status: Status,
    /// Why, when it did not finish.
    pub message: Option<String>,
    /// Whether it reached the steady state.
    pub steady: bool,
    /// The deployment time (s): the last crossing of ε by the deformation speed's running
    /// mean square ([`RingDown`]), when steady.
    pub deployment_time_s: Option<f64>,
    /// The seed's rule read literally: the last time the criterion failed (s), when steady.
    pub deployment_time_last_exceedance_s: Option<f64>,
    /// The first time the enclosed area reached 90% of the circle's `π R²` (s), a measure of
    /// the opening that the damping of the ring-down does not set; none if it never did.
    pub opening_time_90_s: Option<f64>,
    /// The same at 99% (s).
    pub opening_time_99_s: Option<f64>,
    /// Time at the end (s).
    pub t_end_s: f64,
    /// Accepted steps.
    pub steps: u64,
    /// Rejected steps.
    pub rejected_steps: u64,
    /// Wall time (s), resumed parts included.
    pub wall_s: f64,
    /// Frames written.
    pub frames: usize,
    /// Nodes of the flexible coil.
    pub nodes: usize,
    /// The current law.
    pub current_mode: CurrentMode,
    /// How the self-force sums were evaluated: `"direct"` or `"tree (tolerance 1e-6)"`
    /// (the scenario's `summation` keys at this node count).
    pub summation: String,
    /// The final shape.
    #[serde(rename = "final")]
    pub final_state: ExpandFinal,
    /// Largest energy-balance error over the outputs.
    pub energy_balance_error_rel: f64,
    /// The output time of that largest error (s).
    pub energy_balance_error_t_s: f64,
    /// What makes the result suspect though the run finished: an energy balance error above
    /// [`ENERGY_BALANCE_WARNING`], with its value and time. Empty for a clean run.
    pub warnings: Vec<String>,
    /// The integrator-only balance at the last output.
    pub work_balance_error_rel: f64,
    /// Smallest clearance between non-adjacent parts (m); none within 10a: null.
    pub min_clearance_m: Option<f64>,
    /// Winding bundle radius (m).
    pub wire_radius_m: f64,
    /// Largest curvature (1/m).
    pub peak_curvature_per_m: f64,
    /// Largest axial stress (Pa).
    pub peak_stress_pa: f64,
    /// Effective current at the end (A).
    pub current_final_a: f64,
    /// The `[controller]`'s law (`seed`, `pd`), if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub controller: Option<&'static str>,
    /// The tape's limits.
    pub hts_limits: HtsLimits,
    /// The rigid coils of a mixed system at the end (their histories are in bodies.csv).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bodies: Option<Vec<BodySummary>>,
}

/// An Expand run: the built problem as a [`Simulation`].
pub struct ExpandRun<'a> {
    /// The problem.
    pub prob: &'a ExpandProblem,
}

impl Restart for Workspace {
    fn restart(&mut self) {
        Workspace::restart(self);
    }
}

impl ExpandRun<'_> {
    /// The deformation speed the steady test sees (× T/R): the system's, or at least twice ε
    /// while a prescribed current still changes (the deployment time is never before the
    /// profile's end).
    fn steady_speed(&self, st: &State) -> f64 {
        let m = &self.prob.model;
        let speed = system_deformation_speed(m, st) / m.radius;
        match m.profiles_end() {
            Some(end) if st.t < end - crate::system::drive::time_eps(end) => {
                speed.max(2.0 * self.prob.solver.steady_eps)
            }
            _ => speed,
        }
    }

    /// Energies of `st` with the books: (total, kinetic + elastic) (J), the balances'
    /// quantities.
    fn totals(&self, st: &State, books: &ExpandBooks, contact: f64) -> (f64, f64, [f64; 5]) {
        let e = self.prob.model.energy(st, contact);
        // with a supply, the magnetic potential energy is −½ L I² (the supply does I² ΔL)
        let total = e.kinetic
            + e.elastic
            + e.bending
            + e.contact
            + e.magnetic
            + books.dissipated_j
            + books.impulse_loss_j
            - books.supply_work_j;
        (
            total,
            e.kinetic + e.elastic,
            [e.kinetic, e.elastic, e.bending, e.contact, e.magnetic],
        )
    }
}

impl Simulation for ExpandRun<'_> {
    type State = State;
    type Books = ExpandBooks;
    type Workspace = Workspace;
    type Report = Diagnostics;
    type Summary = ExpandSummary;
    const KIND: &'static str = "expand";

    fn solver(&self) -> &Solver {
        &self.prob.solver
    }

    fn start(&self) -> Result<(State, ExpandBooks)> {
        let m = &self.prob.model;
        let st = m.initial_state(&self.prob.x0, &self.prob.rigid0)?;
        let x = &self.prob.x0;
        let contact = m
            .mech
            .add_contact_force(x, &mut vec![Vec3::zeros(); x.len()]);
        let mut books = ExpandBooks {
            energy0_j: 0.0,
            energy0_mech_j: 0.0,
            inductance0_h: st.inductance,
            mutual0_j: st.mutual,
            supply_work_j: 0.0,
            dissipated_j: 0.0,
            impulse_loss_j: 0.0,
            work_j: 0.0,
            steps: 0,
            rejected: 0,
            steady: WindowTest::new(self.prob.solver.steady_hold),
            max_balance: 0.0,
            max_balance_t: 0.0,
            min_clearance: f64::MAX,
            peak_curvature: 0.0,
            peak_stress: 0.0,
            supply_mech_j: 0.0,
            current0_a: st.current,
            opening_s: [None; 2],
        };
        let a0 = opening_fraction(&st.x, m.radius);
        for (t, f) in books.opening_s.iter_mut().zip(OPENING_FRACTIONS) {
            if a0 >= f {
                *t = Some(0.0);
            }
        }
        let (total, mech, _) = self.totals(&st, &books, contact);
        books.energy0_j = total;
        books.energy0_mech_j = mech;
        Ok((st, books))
    }

    fn check(&self, st: &State) -> std::result::Result<(), String> {
        let m = &self.prob.model;
        let n = self.prob.x0.len();
        let r = &st.rigid;
        if st.x.len() != n
            || r.bodies.len() != m.rigid.bodies.len()
            || r.taut.len() != m.rigid.tether_count()
        {
            return Err(format!(
                "the checkpoint holds {} nodes, {} rigid coils and {} tethers, the scenario {n}, \
                 {} and {} (a checkpoint of another scenario): start the run again without \
                 --resume",
                st.x.len(),
                r.bodies.len(),
                r.taut.len(),
                m.rigid.bodies.len(),
                m.rigid.tether_count()
            ));
        }
        // the rod's material directors: one per segment, unit and normal to it
        let want = if m.mech.rod.is_some() { n } else { 0 };
        if st.frame.len() != want {
            return Err(format!(
                "the checkpoint holds {} rod directors, the scenario {want} (a checkpoint of \
                 another model): start the run again without --resume",
                st.frame.len()
            ));
        }
        for (j, d) in st.frame.iter().enumerate() {
            let d = crate::Vec3::from(*d);
            let e = crate::Vec3::from(st.x[(j + 1) % n]) - crate::Vec3::from(st.x[j]);
            if !((d.norm() - 1.0).abs() < 1e-6 && d.dot(&e).abs() < 1e-6 * e.norm()) {
                return Err(format!(
                    "the checkpoint's rod director {j} is not a unit vector normal to its \
                     segment: start the run again without --resume"
                ));
            }
        }
        Ok(())
    }

    fn time(st: &State) -> f64 {
        st.t
    }

    fn dt_mut(st: &mut State) -> &mut f64 {
        &mut st.dt
    }

    fn step(&self, st: &mut State, books: &mut ExpandBooks, ws: &mut Workspace) -> Result<()> {
        let s = self.prob.model.step(st, ws)?;
        books.steps += 1;
        books.rejected += s.rejected;
        books.dissipated_j += s.dissipated_j;
        books.impulse_loss_j += s.impulse_j;
        books.work_j += s.work_j;
        books.supply_mech_j += s.supply_j;
        Ok(())
    }

    fn after_step(
        &self,
        prev: &State,
        st: &State,
        books: &mut ExpandBooks,
    ) -> std::result::Result<(), String> {
        if books.opening_s.iter().any(|t| t.is_none()) {
            let r = self.prob.model.radius;
            let (a0, a1) = (opening_fraction(&prev.x, r), opening_fraction(&st.x, r));
            for (t, f) in books.opening_s.iter_mut().zip(OPENING_FRACTIONS) {
                if t.is_none() && a1 >= f {
                    // the crossing between the two steps, or the step's start if already past
                    let w = if a0 < f { (f - a0) / (a1 - a0) } else { 0.0 };
                    *t = Some(prev.t + w * (st.t - prev.t));
                }
            }
        }
        let speed = self.steady_speed(st);
        books
            .steady
            .after_step(st.t, speed, self.prob.solver.steady_eps);
        Ok(())
    }

    fn report(&self, st: &State, books: &ExpandBooks) -> Diagnostics {
        diagnostics(self, st, books)
    }

    fn output(&self, st: &mut State, books: &mut ExpandBooks) -> Result<Output<Diagnostics>> {
        let m = &self.prob.model;
        m.refresh(st)?;
        if m.mode == CurrentMode::Constant {
            books.supply_work_j = if m.varying() {
                // ∫ I dΦ summed over the supplies = 2 ΔW + S, W = ½ L I² + Σ I_a I_b M_ab the
                // field energy and S = ∫ ∂U/∂t dt (prescribed currents)
                st.current * st.current * st.inductance
                    - books.current0_a * books.current0_a * books.inductance0_h
                    + 2.0 * (st.mutual - books.mutual0_j)
                    + books.supply_mech_j
            } else {
                // the supplies of all coils: Σ I_a ΔΦ_a = I² ΔL + 2 Δ(Σ I_a I_b M_ab)
                st.current * st.current * (st.inductance - books.inductance0_h)
                    + 2.0 * (st.mutual - books.mutual0_j)
            };
        }
        let d = diagnostics(self, st, books);
        let mut tables = Vec::new();
        if !m.rigid.bodies.is_empty() {
            let poses = m.rigid.poses(&st.rigid);
            let cur = m.rigid.currents(&st.rigid, st.t);
            let rows = st
                .rigid
                .bodies
                .iter()
                .enumerate()
                .map(|(k, s)| {
                    let w = poses[k].omega;
                    let mut row = vec![st.t, k as f64 + 1.0];
                    row.extend(s.c.iter().chain(&s.v).chain(&s.q));
                    row.extend([w.x, w.y, w.z, cur[k]]);
                    row
                })
                .collect();
            tables.push(rows);
        }
        if m.rigid.tether_count() != 0 {
            let now = m.rigid.tethers_now(&st.rigid);
            let rows = m
                .rigid
                .tethers()
                .zip(now)
                .enumerate()
                .map(|(k, (t, (tension, length)))| {
                    // coil indices in [[coil]]: the rigid coils follow the flexible one
                    let (a, b) = ((t.a + 1) as f64, (t.b + 1) as f64);
                    vec![st.t, k as f64, a, b, tension, length]
                })
                .collect();
            tables.push(rows);
        }
        let sv = &self.prob.solver;
        let speed = self.steady_speed(st);
        let test = (sv.steady_eps, sv.steady_hold, sv.output_every, m.radius);
        books.steady.at_output(st.t, speed, &st.v, test);
        if d.energy_balance_error_rel > books.max_balance {
            books.max_balance = d.energy_balance_error_rel;
            books.max_balance_t = st.t;
        }
        books.min_clearance = books.min_clearance.min(d.min_clearance_m.min(f64::MAX));
        books.peak_curvature = books.peak_curvature.max(d.peak_curvature_per_m);
        books.peak_stress = books.peak_stress.max(d.peak_stress_pa);
        let bal = d.energy_balance_error_rel;
        let diverged = (!bal.is_finite() || bal > 0.5).then(|| {
            format!(
                "diverged at t = {:.6} s: energy balance error {bal:.3e} (energy blow-up)",
                st.t
            )
        });
        Ok(Output {
            row: d.values(),
            tables,
            loops: vec![st.x.iter().map(|r| Vec3::from(*r)).collect()],
            velocities: st.v.clone(),
            directors: node_directors(&st.frame),
            report: d,
            diverged,
        })
    }

    fn done(&self, books: &ExpandBooks) -> bool {
        books.steady.steady
    }

    fn summary(
        &self,
        st: &State,
        books: &ExpandBooks,
        last: &Diagnostics,
        end: &End,
    ) -> ExpandSummary {
        let m = &self.prob.model;
        let steady = books.steady.steady;
        let mixed = !m.rigid.bodies.is_empty();
        let tethers =
            (mixed && m.rigid.tether_count() != 0).then(|| m.rigid.tethers_now(&st.rigid));
        let bodies = mixed.then(|| {
            let poses = m.rigid.poses(&st.rigid);
            m.rigid
                .bodies
                .iter()
                .zip(&st.rigid.bodies)
                .enumerate()
                .map(|(k, (b, s))| {
                    let w = poses[k].omega;
                    BodySummary {
                        coil: k + 1,
                        name: b.name.clone(),
                        motion: b.joint.name().to_string(),
                        mass_kg: b.mass_kg,
                        center_m: s.c,
                        velocity_m_s: s.v,
                        quaternion_wxyz: s.q,
                        angular_velocity_rad_s: [w.x, w.y, w.z],
                    }
                })
                .collect()
        });
        let curvature_limit = 2.0 / HTS_MIN_BEND_DIAMETER_M;
        ExpandSummary {
            mode: "expand".into(),
            status: end.status,
            message: end.message.clone(),
            steady,
            deployment_time_s: steady.then(|| books.steady.deployment_time()),
            deployment_time_last_exceedance_s: steady.then_some(books.steady.last_unsteady),
            opening_time_90_s: books.opening_s[0],
            opening_time_99_s: books.opening_s[1],
            t_end_s: st.t,
            steps: books.steps,
            rejected_steps: books.rejected,
            wall_s: end.wall_s,
            frames: end.frames,
            nodes: self.prob.x0.len(),
            current_mode: m.mode,
            summation: m.summation_used(),
            final_state: ExpandFinal {
                circularity: last.circularity,
                radius_m: last.radius_m,
                radius_expected_m: m.radius,
                tension_mean_n: last.tension_mean_n,
                tension_max_n: last.tension_max_n,
                area_m2: last.area_m2,
                dissipated_j: books.dissipated_j,
                impulse_loss_j: books.impulse_loss_j,
                tether_tension_n: tethers.as_ref().map(|t| t.iter().map(|p| p.0).collect()),
                tether_length_m: tethers.as_ref().map(|t| t.iter().map(|p| p.1).collect()),
            },
            energy_balance_error_rel: books.max_balance,
            energy_balance_error_t_s: books.max_balance_t,
            warnings: warnings(books),
            work_balance_error_rel: last.work_balance_error_rel,
            min_clearance_m: (books.min_clearance < f64::MAX).then_some(books.min_clearance),
            wire_radius_m: m.mech.wire_radius,
            peak_curvature_per_m: books.peak_curvature,
            peak_stress_pa: books.peak_stress,
            current_final_a: st.current,
            controller: m.controller.as_ref().map(|c| match c.law {
                crate::system::drive::ControlLaw::Seed { .. } => "seed",
                crate::system::drive::ControlLaw::Pd { .. } => "pd",
            }),
            hts_limits: HtsLimits {
                min_bend_diameter_m: HTS_MIN_BEND_DIAMETER_M,
                curvature_limit_per_m: curvature_limit,
                curvature_exceeded: books.peak_curvature > curvature_limit,
                stress_limit_pa: HTS_STRESS_LIMIT_PA,
                stress_exceeded: books.peak_stress > HTS_STRESS_LIMIT_PA,
            },
            bodies,
        }
    }

    fn layout(&self) -> Layout {
        let m = &self.prob.model;
        let names = |c: &[&str]| c.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        let mut tables = Vec::new();
        if !m.rigid.bodies.is_empty() {
            tables.push(("bodies.csv".to_string(), names(&BODY_COLUMNS)));
        }
        if m.rigid.tether_count() != 0 {
            tables.push(("tethers.csv".to_string(), names(&TETHER_COLUMNS)));
        }
        Layout {
            columns: names(&COLUMNS),
            tables,
            frame_nodes: self.prob.x0.len(),
            series: "coil.pvd".into(),
        }
    }
}

/// The energy balance error above which a run that finishes says so (`warnings` in
/// summary.json, printed by `hoop run`); a run stops as diverged above 0.5.
pub const ENERGY_BALANCE_WARNING: f64 = 1e-2;

/// The warnings of a run: each names the quantity, its value and the time. A run may finish
/// with an energy error far above the time stepping's, and the numbers it reports are then
/// suspect.
fn warnings(books: &ExpandBooks) -> Vec<String> {
    let mut w = Vec::new();
    if books.max_balance > ENERGY_BALANCE_WARNING {
        w.push(format!(
            "energy_balance_error_rel reached {:.3e} at t = {:.6} s (warning level {:.0e}): \
             the energy is not conserved to the time stepping's accuracy; check the run at a \
             tighter solver.tolerance",
            books.max_balance, books.max_balance_t, ENERGY_BALANCE_WARNING
        ));
    }
    w
}

/// Diagnostics of a state of an Expand run.
pub fn diagnostics(run: &ExpandRun<'_>, st: &State, books: &ExpandBooks) -> Diagnostics {
    let p = &run.prob;
    let m = &p.model;
    let x: Vec<Vec3> = st.x.iter().map(|r| Vec3::from(*r)).collect();
    let v: Vec<Vec3> = st.v.iter().map(|r| Vec3::from(*r)).collect();
    let mut scratch = vec![Vec3::zeros(); x.len()];
    let contact = m.mech.add_contact_force(&x, &mut scratch);
    let (total, _, [kinetic, elastic, bending, contact, magnetic]) = run.totals(st, books, contact);
    let l0 = books.inductance0_h;
    let released = match (m.mode, m.varying()) {
        (CurrentMode::Constant, false) => 0.5 * st.current * st.current * (st.inductance - l0),
        // the magnetic forces' work at prescribed currents, −ΔU + S = ΔW + S
        (CurrentMode::Constant, true) => {
            0.5 * (st.current * st.current * st.inductance
                - books.current0_a * books.current0_a * l0)
                + (st.mutual - books.mutual0_j)
                + books.supply_mech_j
        }
        (CurrentMode::Persistent, _) => st.flux * st.flux / (2.0 * l0) - magnetic,
    };
    // the magnetic energy scale: at the start, or ½ L₀ I² at a prescribed current's peak
    let e_mag0 = match (&m.profile, &m.controller) {
        (Some(p), _) => 0.5 * l0 * p.peak() * p.peak(),
        (None, Some(c)) => 0.5 * l0 * c.max_current_a * c.max_current_a,
        (None, None) => 0.5 * st.flux * st.flux / l0,
    };
    // the scale of the balance: the largest energy involved, never zero while anything moved
    // (a coil with little or no current is a mechanical problem; issue 17)
    let losses = books.dissipated_j + books.impulse_loss_j;
    let stored = kinetic + elastic + bending + contact;
    let mech0 = (books.energy0_j - e_mag0).abs();
    let scale = released
        .abs()
        .max(1e-3 * e_mag0)
        .max(stored)
        .max(losses)
        .max(mech0);
    let bal = relative(total - books.energy0_j, scale);
    let (geom, a_vec, perim) = match Polyline::new(x.clone()) {
        Ok(g) => {
            let a = g.area_vector();
            let p = g.perimeter();
            (Some(g), a, p)
        }
        Err(_) => (None, Vec3::zeros(), f64::NAN),
    };
    let area = a_vec.norm();
    let normal = if area > 0.0 { a_vec / area } else { Vec3::z() };
    let (tmin, tmax, tsum) = st
        .tension
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY, 0.0), |(a, b, s), &t| {
            (a.min(t), b.max(t), s + t)
        });
    let kpeak = geom
        .as_ref()
        .map(|g| g.curvature().kappa.iter().cloned().fold(0.0, f64::max))
        .unwrap_or(f64::NAN);
    let a = m.mech.wire_radius;
    let clearance = geom
        .as_ref()
        .and_then(|g| min_clearance(g, m.mech.contact_gap(), 10.0 * a))
        .map_or(f64::INFINITY, |c| c.distance_m);
    let mut mom = Vec3::zeros();
    let mut ang = Vec3::zeros();
    for ((xi, vi), mi) in x.iter().zip(&v).zip(&m.mech.mass) {
        mom += vi * *mi;
        ang += xi.cross(&(vi * *mi));
    }
    let (p_rigid, l_rigid) = m.rigid.momentum(&st.rigid);
    mom += p_rigid;
    ang += l_rigid;
    let n = x.len();
    let mech_now = kinetic + elastic + books.dissipated_j + books.impulse_loss_j - books.work_j;
    let wscale = books
        .work_j
        .abs()
        .max(1e-3 * e_mag0)
        .max(kinetic + elastic)
        .max(losses)
        .max(books.energy0_mech_j.abs());
    let wb = relative(mech_now - books.energy0_mech_j, wscale);
    let lerr = (0..n)
        .map(|j| ((x[(j + 1) % n] - x[j]).norm() / m.mech.rest[j] - 1.0).abs())
        .fold(0.0, f64::max);
    Diagnostics {
        t: st.t,
        kinetic_j: kinetic,
        magnetic_j: magnetic,
        elastic_j: elastic,
        bending_j: bending,
        contact_j: contact,
        supply_work_j: books.supply_work_j,
        dissipated_j: books.dissipated_j,
        impulse_loss_j: books.impulse_loss_j,
        energy_balance_error_rel: bal,
        current_a: st.current,
        inductance_h: st.inductance,
        area_m2: area,
        circularity: 4.0 * std::f64::consts::PI * area / (perim * perim),
        radius_m: best_fit_radius(&x, normal),
        tension_min_n: tmin,
        tension_mean_n: tsum / n as f64,
        tension_max_n: tmax,
        peak_curvature_per_m: kpeak,
        peak_stress_pa: tmax.max(0.0) / p.cross_section,
        min_clearance_m: clearance,
        momentum: mom.into(),
        angular_momentum: ang.into(),
        max_speed_m_s: v.iter().map(|v| v.norm()).fold(0.0, f64::max),
        max_accel_m_s2: st.max_accel(),
        length_error_max_rel: lerr,
        work_balance_error_rel: wb,
        steps: books.steps as f64,
        dt_s: st.dt,
        rejected_steps: books.rejected as f64,
    }
}

/// `|error| / scale`, 0 when both vanish (nothing has moved or flowed), infinite when only the
/// scale does.
fn relative(error: f64, scale: f64) -> f64 {
    if error == 0.0 {
        0.0
    } else if scale > 0.0 {
        error.abs() / scale
    } else {
        f64::INFINITY
    }
}

/// The steady-state test's speed (m/s): the largest node speed relative to the best rigid
/// motion of the whole flexible coil (a free coil may drift or tumble with the momentum it
/// started with; deployment is over when its shape stops changing, seed §4.3.2.1 uses the
/// relative velocity), the nodes of the rigid coils of a mixed system included (a rigid coil
/// still moving against the flexible one keeps the system unsteady).
pub fn system_deformation_speed(m: &ExpandModel, st: &State) -> f64 {
    let x: Vec<Vec3> = st.x.iter().map(|r| Vec3::from(*r)).collect();
    let v: Vec<Vec3> = st.v.iter().map(|r| Vec3::from(*r)).collect();
    let poses = m.rigid.poses(&st.rigid);
    let rigid: Vec<(Vec3, Vec3)> = poses
        .iter()
        .enumerate()
        .flat_map(|(k, pose)| {
            m.rigid
                .nodes(k, pose)
                .into_iter()
                .map(move |y| (y, pose.velocity(&y)))
        })
        .collect();
    speed_against_rigid_fit(&x, &v, &m.mech.mass, &rigid)
}

/// Integrate a built Expand problem with no files written, at its output schedule (so the
/// summary is the one `hoop run` writes): the rows of timeseries.csv (and the frames when
/// `memory.keep_frames`) into `memory`; `observe` sees the state at the start and after every
/// step.
pub fn simulate(
    prob: &ExpandProblem,
    memory: &mut super::driver::Memory,
    mut observe: impl FnMut(&State),
) -> Result<ExpandSummary> {
    let sim = ExpandRun { prob };
    let never = std::sync::atomic::AtomicBool::new(false);
    let d = super::driver::Drive {
        outputs: true,
        stop: &never,
        progress: &mut |_, _| {},
        observe: &mut observe,
    };
    let ck = super::driver::start(&sim)?;
    Ok(super::driver::drive(&sim, ck, false, memory, d)?.summary)
}

/// The rod's directors at the nodes: the normalised mean of each node's two segments' `m1`
/// (segment `j` joins nodes `j` and `j+1`); empty without the rod.
fn node_directors(frame: &[[f64; 3]]) -> Vec<[f64; 3]> {
    let n = frame.len();
    (0..n)
        .map(|i| {
            let m = Vec3::from(frame[(i + n - 1) % n]) + Vec3::from(frame[i]);
            let m = if m.norm() > 0.0 { m.normalize() } else { m };
            [m.x, m.y, m.z]
        })
        .collect()
}
