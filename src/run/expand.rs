//! `hoop run` for the Expand configuration (seed §3.4.6): a folded flexible coil opens under its
//! own magnetic force. Integrates the problem built by [`crate::scenario::build`] with
//! [`crate::integrate`], writes diagnostics and frames as it goes, checkpoints at every output,
//! detects the steady state (seed §4.3.2.1) and can resume.

use super::checkpoint::{read_checkpoint, save_scenario, write_checkpoint};
use super::output::{io, write_json, write_pvd, write_vtp, Csv, NpyFrames};
use super::{Outcome, Status};
use crate::error::{HoopError, Result};
use crate::geometry::rigid_motion::speed_against_rigid_fit;
use crate::geometry::{best_fit_radius, min_clearance, Polyline};
use crate::hts::{HTS_MIN_BEND_DIAMETER_M, HTS_STRESS_LIMIT_PA};
use crate::integrate::flexible::Workspace;
use crate::magnetics::laws::CurrentMode;
use crate::scenario::build::ExpandProblem;
use crate::scenario::Scenario;
use crate::system::flexible::{ExpandModel, State};
use crate::Vec3;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

/// Column names of `tethers.csv` (mixed systems with `[tethers]`): the tether's index, the
/// `[[coil]]` indices of the coils it joins, its tension (N, zero when slack) and length (m).
pub const TETHER_COLUMNS: [&str; 6] = ["t", "tether", "coil_a", "coil_b", "tension_n", "length_m"];

/// Column names of `bodies.csv` (mixed systems): the rigid coil's index in `[[coil]]`, its
/// centre, velocity, orientation quaternion and angular velocity (world axes).
pub const BODY_COLUMNS: [&str; 15] = [
    "t", "coil", "x_m", "y_m", "z_m", "vx_m_s", "vy_m_s", "vz_m_s", "qw", "qx", "qy", "qz",
    "wx_rad_s", "wy_rad_s", "wz_rad_s",
];

/// Column names of `timeseries.csv`, units in the names.
pub const COLUMNS: [&str; 33] = [
    "t",
    "kinetic_j",
    "magnetic_j",
    "elastic_j",
    "bending_j",
    "contact_j",
    "supply_work_j",
    "dissipated_j",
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
    /// Energy dissipated (J).
    pub dissipated_j: f64,
    /// |KE + U + W_mag + W_diss − W_supply − E0| / max(released, 1e-3 W_mag0).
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

/// Diagnostics of a state.
pub fn diagnostics(p: &ExpandProblem, st: &State) -> Diagnostics {
    let m = &p.model;
    let x: Vec<Vec3> = st.x.iter().map(|r| Vec3::from(*r)).collect();
    let v: Vec<Vec3> = st.v.iter().map(|r| Vec3::from(*r)).collect();
    let mut scratch = vec![Vec3::zeros(); x.len()];
    let contact = m.mech.add_contact_force(&x, &mut scratch);
    let e = m.energy(st, contact);
    let released = match m.mode {
        CurrentMode::Constant => 0.5 * st.current * st.current * (st.inductance - st.inductance0),
        CurrentMode::Persistent => st.flux * st.flux / (2.0 * st.inductance0) - e.magnetic,
    };
    let e_mag0 = 0.5 * st.flux * st.flux / st.inductance0;
    let bal = (e.total - st.energy0).abs() / released.abs().max(1e-3 * e_mag0);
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
    let mech_now = e.kinetic + e.elastic + st.dissipated - st.work_forces;
    let wb = (mech_now - st.energy0_mech).abs() / st.work_forces.abs().max(1e-3 * e_mag0);
    let lerr = (0..n)
        .map(|j| ((x[(j + 1) % n] - x[j]).norm() / m.mech.rest[j] - 1.0).abs())
        .fold(0.0, f64::max);
    Diagnostics {
        t: st.t,
        kinetic_j: e.kinetic,
        magnetic_j: e.magnetic,
        elastic_j: e.elastic,
        bending_j: e.bending,
        contact_j: e.contact,
        supply_work_j: st.supply_work,
        dissipated_j: st.dissipated,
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
        max_accel_m_s2: st.max_accel,
        length_error_max_rel: lerr,
        work_balance_error_rel: wb,
        steps: st.steps as f64,
        dt_s: st.dt,
        rejected_steps: st.rejected as f64,
    }
}

/// What a run keeps between outputs (and in `checkpoint.json`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Checkpoint {
    /// The state.
    pub state: State,
    /// Frames written (npy and vtp).
    pub frames: Vec<(f64, String)>,
    /// Next output time (s).
    pub next_output: f64,
    /// Last time at which the steady-state criterion failed (s): the seed's rule read
    /// literally.
    pub last_unsteady: f64,
    /// The deformation speed's running mean square, for the deployment time.
    #[serde(default)]
    pub ring_down: crate::run::steady::RingDown,
    /// Last step at which the deformation speed was at or above ε (s).
    #[serde(default)]
    pub last_fast: Option<f64>,
    /// Outputs of the current quiet period within the steady-state window: (t, velocities).
    pub window: Vec<(f64, Vec<[f64; 3]>)>,
    /// The last failed window-mean acceleration test: (output time, `a_mean T²/R`).
    #[serde(default)]
    pub accel_failed: Option<(f64, f64)>,
    /// Largest energy-balance error so far.
    pub max_balance: f64,
    /// Smallest clearance so far (m).
    pub min_clearance: f64,
    /// Largest curvature so far (1/m).
    pub peak_curvature: f64,
    /// Largest stress so far (Pa).
    pub peak_stress: f64,
    /// Wall time used so far (s).
    pub wall_s: f64,
}

/// Run (or resume) an Expand scenario into `dir`.
pub fn run_expand(
    scen: &Scenario,
    scen_path: &Path,
    dir: &Path,
    resume: bool,
    stop: &AtomicBool,
    mut progress: impl FnMut(f64, f64),
) -> Result<Outcome> {
    let prob = crate::scenario::build::build_expand(scen, scen_path)?;

    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let started = std::time::Instant::now();
    let m = &prob.model;
    let mut ws = Workspace::default();
    let ck_path = dir.join("checkpoint.json");
    let mut ck = if resume {
        read_checkpoint::<Checkpoint>(&ck_path, "Expand")?
    } else {
        save_scenario(scen, scen_path, dir)?;
        let state = m.initial_state(&prob.x0)?;
        Checkpoint {
            state,
            frames: Vec::new(),
            next_output: 0.0,
            last_unsteady: 0.0,
            ring_down: crate::run::steady::RingDown::new(prob.solver.steady_hold),
            last_fast: None,
            window: Vec::new(),
            accel_failed: None,
            max_balance: 0.0,
            min_clearance: f64::MAX,
            peak_curvature: 0.0,
            peak_stress: 0.0,
            wall_s: 0.0,
        }
    };
    let n = prob.x0.len();
    let r = &ck.state.rigid;
    if ck.state.x.len() != n
        || r.bodies.len() != m.rigid.bodies.len()
        || r.taut.len() != m.rigid.tethers.len()
    {
        return Err(HoopError::Scenario {
            path: ck_path.clone(),
            reason: format!(
                "the checkpoint holds {} nodes, {} rigid coils and {} tethers, the scenario {n}, \
                 {} and {} (a checkpoint of another scenario, or of an older hoop): start the \
                 run again without --resume",
                ck.state.x.len(),
                r.bodies.len(),
                r.taut.len(),
                m.rigid.bodies.len(),
                m.rigid.tethers.len()
            ),
        });
    }
    let mut csv = Csv::open(&dir.join("timeseries.csv"), &COLUMNS, resume)?;
    // rigid coils of a mixed system: one row per coil and output
    let mut body_csv = if m.rigid.bodies.is_empty() {
        None
    } else {
        Some(Csv::open(&dir.join("bodies.csv"), &BODY_COLUMNS, resume)?)
    };
    let mut tether_csv = if m.rigid.tethers.is_empty() {
        None
    } else {
        Some(Csv::open(
            &dir.join("tethers.csv"),
            &TETHER_COLUMNS,
            resume,
        )?)
    };
    let mut npy = NpyFrames::open(&dir.join("positions.npy"), n, ck.frames.len())?;
    let wall0 = ck.wall_s;
    let sv = &prob.solver;
    let eps = sv.steady_eps;
    let mut status = Status::Finished;
    let mut message = None;
    let mut steady = false;
    let mut last = diagnostics(&prob, &ck.state);
    loop {
        // output
        if ck.state.t + 1e-12 >= ck.next_output {
            m.refresh(&mut ck.state)?;
            let st = &ck.state;
            let d = diagnostics(&prob, st);
            csv.row(&d.values())?;
            if let Some(bc) = body_csv.as_mut() {
                let poses = m.rigid.poses(&st.rigid);
                for (k, s) in st.rigid.bodies.iter().enumerate() {
                    let w = poses[k].omega;
                    let mut row = vec![st.t, k as f64 + 1.0];
                    row.extend(s.c.iter().chain(&s.v).chain(&s.q));
                    row.extend([w.x, w.y, w.z]);
                    bc.row(&row)?;
                }
            }
            if let Some(tc) = tether_csv.as_mut() {
                let now = m.rigid.tethers_now(&st.rigid);
                for (k, (t, (tension, length))) in m.rigid.tethers.iter().zip(now).enumerate() {
                    // coil indices in [[coil]]: the rigid coils follow the flexible one
                    let (a, b) = ((t.a + 1) as f64, (t.b + 1) as f64);
                    tc.row(&[st.t, k as f64, a, b, tension, length])?;
                }
            }
            let x: Vec<Vec3> = st.x.iter().map(|r| Vec3::from(*r)).collect();
            npy.push(&x)?;
            let name = format!("frame_{:05}.vtp", ck.frames.len());
            write_vtp(&dir.join(&name), &x, &[("velocity_m_s", st.v.clone())])?;
            ck.frames.push((st.t, name));
            write_pvd(&dir.join("coil.pvd"), &ck.frames)?;
            ck.next_output += sv.output_every;
            // steady state (seed §4.3.2.1), over a sliding window of `steady_hold` seconds:
            // the deformation speed · T/R below ε at every step in the window (checked after
            // each step, below), and the mean acceleration across the window
            // |v(t) − v(t − hold)| / hold · T²/R below ε (T = 1 s; the window mean filters
            // grid-scale jitter), from the outputs. The deployment time is the start of the
            // first window that passes: the last step that was not quiet, or the window's first
            // output if the acceleration test failed for earlier windows.
            {
                let r = m.radius;
                let quiet = system_deformation_speed(m, st) / r < eps;
                if !quiet {
                    ck.window.clear();
                    ck.last_unsteady = st.t;
                    ck.last_fast = Some(st.t);
                } else {
                    ck.window.push((st.t, st.v.clone()));
                    let mut slid = false;
                    while ck.window.len() > 1 && st.t - ck.window[1].0 >= sv.steady_hold - 1e-12 {
                        ck.window.remove(0);
                        slid = true;
                    }
                    let (t0, v0) = &ck.window[0];
                    let span = st.t - t0;
                    if span >= sv.steady_hold - 1e-12 {
                        let a_mean =
                            st.v.iter()
                                .zip(v0)
                                .map(|(a, b)| (Vec3::from(*a) - Vec3::from(*b)).norm() / span)
                                .fold(0.0, f64::max);
                        let a = a_mean / r;
                        if a < eps {
                            steady = true;
                            let first_quiet_output =
                                *t0 - ck.last_unsteady <= sv.output_every + 1e-9 && !slid;
                            if !first_quiet_output {
                                // the window that passes first ends where the window-mean
                                // acceleration crosses ε, interpolated between this output
                                // and the last one that failed
                                let start = match ck.accel_failed {
                                    Some((tf, af)) if af > a && tf < st.t => {
                                        let tc = tf + (st.t - tf) * (af - eps) / (af - a);
                                        tc - span
                                    }
                                    _ => *t0,
                                };
                                ck.last_unsteady = start.max(ck.last_unsteady);
                            }
                        } else {
                            ck.accel_failed = Some((st.t, a));
                        }
                    }
                }
            }
            ck.wall_s = wall0 + started.elapsed().as_secs_f64();
            ck.max_balance = ck.max_balance.max(d.energy_balance_error_rel);
            ck.min_clearance = ck.min_clearance.min(d.min_clearance_m.min(f64::MAX));
            ck.peak_curvature = ck.peak_curvature.max(d.peak_curvature_per_m);
            ck.peak_stress = ck.peak_stress.max(d.peak_stress_pa);
            write_checkpoint(&ck_path, &ck)?;
            // a resumed run starts from the checkpoint with a fresh workspace: so must this one
            ws.restart();
            last = d;
            if !d.energy_balance_error_rel.is_finite() || d.energy_balance_error_rel > 0.5 {
                status = Status::Diverged;
                message = Some(format!(
                    "diverged at t = {:.6} s: energy balance error {:.3e} (energy blow-up)",
                    st.t, d.energy_balance_error_rel
                ));
                break;
            }
        }
        let st = &ck.state;
        if steady || st.t >= sv.t_end - 1e-12 {
            break;
        }
        if stop.load(Ordering::Relaxed) {
            status = Status::Interrupted;
            message = Some(format!("interrupted at t = {:.6} s", st.t));
            break;
        }
        let mut next = ck.state.clone();
        let proposed = next.dt;
        let to_output = ck.next_output - next.t;
        let truncated = to_output < proposed;
        next.dt = proposed.min(to_output).max(1e-12);
        if let Err(e) = m.step(&mut next, &mut ws) {
            status = Status::Diverged;
            message = Some(format!("diverged at t = {:.6} s: {e}", ck.state.t));
            break;
        }
        if truncated {
            // landing on an output time must not shrink the controller's step
            next.dt = next.dt.max(proposed);
        }
        ck.state = next;
        let speed = system_deformation_speed(m, &ck.state) / m.radius;
        ck.ring_down.push(ck.state.t, speed, eps);
        if speed >= eps {
            // the quiet period restarts: the deployment time is resolved to the step
            ck.window.clear();
            ck.last_unsteady = ck.state.t;
            ck.accel_failed = None;
            ck.last_fast = Some(ck.state.t);
        }
        progress(ck.state.t, sv.t_end);
    }
    let st = &ck.state;
    let wall = wall0 + started.elapsed().as_secs_f64();
    let steady_now = steady;
    let mut summary = serde_json::json!({
        "mode": "expand",
        "status": status,
        "message": message,
        "steady": steady_now,
        "deployment_time_s": steady_now.then(|| deployment_time(&ck)),
        "deployment_time_last_exceedance_s": steady_now.then_some(ck.last_unsteady),
        "t_end_s": st.t,
        "steps": st.steps,
        "rejected_steps": st.rejected,
        "wall_s": wall,
        "frames": ck.frames.len(),
        "nodes": n,
        "current_mode": m.mode,
        "final": {
            "circularity": last.circularity,
            "radius_m": last.radius_m,
            "radius_expected_m": m.radius,
            "tension_mean_n": last.tension_mean_n,
            "tension_max_n": last.tension_max_n,
            "area_m2": last.area_m2,
        },
        "energy_balance_error_rel": ck.max_balance,
        "work_balance_error_rel": last.work_balance_error_rel,
        "min_clearance_m": (ck.min_clearance < f64::MAX).then_some(ck.min_clearance),
        "wire_radius_m": m.mech.wire_radius,
        "peak_curvature_per_m": ck.peak_curvature,
        "peak_stress_pa": ck.peak_stress,
        "current_final_a": st.current,
        "hts_limits": {
            "min_bend_diameter_m": HTS_MIN_BEND_DIAMETER_M,
            "curvature_limit_per_m": 2.0 / HTS_MIN_BEND_DIAMETER_M,
            "curvature_exceeded": ck.peak_curvature > 2.0 / HTS_MIN_BEND_DIAMETER_M,
            "stress_limit_pa": HTS_STRESS_LIMIT_PA,
            "stress_exceeded": ck.peak_stress > HTS_STRESS_LIMIT_PA,
        },
    });
    if !m.rigid.bodies.is_empty() {
        // the rigid coils of a mixed system at the end (their histories are in bodies.csv)
        let poses = m.rigid.poses(&st.rigid);
        let bodies: Vec<serde_json::Value> = m
            .rigid
            .bodies
            .iter()
            .zip(&st.rigid.bodies)
            .enumerate()
            .map(|(k, (b, s))| {
                let w = poses[k].omega;
                serde_json::json!({
                    "coil": k + 1,
                    "name": b.name,
                    "motion": b.joint.name(),
                    "mass_kg": b.mass_kg,
                    "center_m": s.c,
                    "velocity_m_s": s.v,
                    "quaternion_wxyz": s.q,
                    "angular_velocity_rad_s": [w.x, w.y, w.z],
                })
            })
            .collect();
        summary["bodies"] = serde_json::Value::Array(bodies);
        if !m.rigid.tethers.is_empty() {
            let (tension, length): (Vec<f64>, Vec<f64>) =
                m.rigid.tethers_now(&st.rigid).into_iter().unzip();
            summary["final"]["tether_tension_n"] = serde_json::json!(tension);
            summary["final"]["tether_length_m"] = serde_json::json!(length);
        }
    }
    write_json(&dir.join("summary.json"), &summary)?;
    Ok(Outcome {
        status,
        message,
        summary,
    })
}

/// The deployment time (s) of a steady run: the last time at which √2 × the deformation speed's
/// RMS, weighted by a triangle `steady_hold` wide centred on it, was at or above ε
/// ([`crate::run::steady`]), or, when
/// that never was (a coil starting nearly at rest) or the hold is zero, the last step at which
/// the speed itself was. The window-mean acceleration test decides when the run stops, not
/// this time: sampled at the outputs, it moves with the ringing's phase.
fn deployment_time(ck: &Checkpoint) -> f64 {
    let literal = ck.last_fast.unwrap_or(ck.last_unsteady);
    ck.ring_down.crossing().unwrap_or(literal)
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
