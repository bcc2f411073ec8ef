//! `hoop run` for the rigid modes: Separate (tethers, seed §3.2.1), Unfold (hinged panels,
//! seed §3.2.2) and free flight (seed §3.1.2). Integrates a [`RigidProblem`] built by
//! [`crate::scenario::build`], writes the same outputs as Expand (summary.json, timeseries.csv,
//! positions.npy, ParaView series, checkpoint) and finds the deployment time by the seed's
//! criterion (§4.3.2.1).

use super::checkpoint::{read_checkpoint, save_scenario, write_checkpoint};
use super::output::{io, write_json, write_pvd, write_vtp_loops, Csv, NpyFrames};
use super::{Outcome, Status};
use crate::error::Result;
use crate::scenario::build::RigidProblem;
use crate::scenario::{Mode, Scenario};
use crate::system::rigid::{Joint, RigidEnergy, RigidState, RigidSystem};
use crate::Vec3;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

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
/// `tether_tension_<k>_n` per tether).
pub const COLUMNS: [&str; 22] = [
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

/// Checkpoint of a rigid run (checkpoint.json).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RigidCheckpoint {
    /// State.
    pub state: RigidState,
    /// Frames written: (t, file).
    pub frames: Vec<(f64, String)>,
    /// Next output time (s).
    pub next_output: f64,
    /// Last time the steady-state test failed (s).
    pub last_unsteady: f64,
    /// Initial total energy (J).
    pub e0: f64,
    /// Largest energy that has flowed (J), the balance's scale.
    pub e_scale: f64,
    /// Largest energy-balance error so far.
    pub max_balance: f64,
    /// Peak centre distance (m).
    pub peak_separation: f64,
    /// Peak hinge angle (rad).
    pub peak_angle: f64,
    /// Time the stop separation was reached (s).
    pub separation_time: Option<f64>,
    /// Smallest coil-to-coil node distance (m).
    pub closest: f64,
    /// Wall time so far (s).
    pub wall_s: f64,
    /// The steady-state measure `max(v, a)/ε − 1` after the last step.
    #[serde(default)]
    pub last_g: f64,
}

impl RigidCheckpoint {
    /// The checkpoint of a run at its start.
    pub fn new(prob: &RigidProblem) -> RigidCheckpoint {
        let sys = &prob.system;
        let st = prob.state0.clone();
        let e = sys.energy(&st);
        RigidCheckpoint {
            e0: e.kinetic_j + e.magnetic_j + e.tether_j + e.spring_j,
            separation_time: None,
            peak_separation: separation(sys, &st),
            peak_angle: if prob.mode == Mode::Unfold {
                hinge_angle(&st)
            } else {
                0.0
            },
            state: st,
            frames: Vec::new(),
            next_output: 0.0,
            last_unsteady: 0.0,
            e_scale: 0.0,
            max_balance: 0.0,
            closest: f64::MAX,
            wall_s: 0.0,
            last_g: 0.0,
        }
    }
}

/// Energy-balance error `|KE + U_mag + U_tether + U_spring + W_diss − E0|` relative to the
/// largest energy that has flowed so far, `scale` (J, updated): the largest of
/// `KE + U_tether + U_spring + W_diss` and of the change of the conservative energy.
fn energy_balance(e: &RigidEnergy, dissipated_j: f64, e0: f64, scale: &mut f64) -> f64 {
    let conservative = e.kinetic_j + e.magnetic_j + e.tether_j + e.spring_j;
    *scale = scale
        .max(e.kinetic_j + e.tether_j + e.spring_j + dissipated_j)
        .max((conservative - e0).abs());
    if *scale > 0.0 {
        (conservative + dissipated_j - e0).abs() / *scale
    } else {
        0.0
    }
}

/// Run (or resume) a rigid scenario into `dir` (same contract as [`crate::run::run`]).
pub fn run(
    scen: &Scenario,
    scen_path: &Path,
    dir: &Path,
    resume: bool,
    stop: &AtomicBool,
    mut progress: impl FnMut(f64, f64),
) -> Result<Outcome> {
    let prob = crate::scenario::build::build_rigid(scen, scen_path)?;
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let started = std::time::Instant::now();
    let sys = &prob.system;
    let sv = prob.solver;
    let ck_path = dir.join("checkpoint.json");
    let mut ck = if resume {
        read_checkpoint::<RigidCheckpoint>(&ck_path, "rigid-run")?
    } else {
        save_scenario(scen, scen_path, dir)?;
        RigidCheckpoint::new(&prob)
    };
    let nt = sys.tethers.len();
    let unfold = prob.mode == Mode::Unfold;
    // the hinge angle only where there is a hinge (no column of NaN)
    let mut columns: Vec<String> = COLUMNS
        .iter()
        .filter(|c| unfold || **c != "hinge_angle_deg")
        .map(|s| s.to_string())
        .collect();
    for k in 0..nt {
        columns.push(format!("tether_tension_{k}_n"));
    }
    let cols: Vec<&str> = columns.iter().map(|s| s.as_str()).collect();
    let mut csv = Csv::open(&dir.join("timeseries.csv"), &cols, resume)?;
    let total_nodes: usize = sys.bodies.iter().map(|b| b.local.len()).sum();
    let mut npy = NpyFrames::open(&dir.join("positions.npy"), total_nodes, ck.frames.len())?;
    let wall0 = ck.wall_s;
    let mut status = Status::Finished;
    let mut message = None;
    let mut steady = false;
    let mut last_row: Vec<f64> = Vec::new();
    loop {
        let st = &ck.state;
        if st.t + 1e-12 >= ck.next_output {
            let e = sys.energy(st);
            let balance = energy_balance(&e, st.dissipated_j, ck.e0, &mut ck.e_scale);
            ck.max_balance = ck.max_balance.max(balance);
            let (p, l) = sys.momentum(st);
            let (sv_, sa_) = steady_measures(&prob, st);
            let torque = sys.springs.first().map_or(0.0, |s| {
                s.stiffness_n_m_rad * (st.bodies[s.b].theta - st.bodies[s.a].theta - s.natural_rad)
            });
            let mut row = vec![st.t, separation(sys, st)];
            if unfold {
                row.push(hinge_angle(st).to_degrees());
            }
            row.extend([
                sv_,
                sa_,
                e.kinetic_j,
                e.magnetic_j,
                e.tether_j,
                e.spring_j,
                st.dissipated_j,
                balance,
                torque,
                p.x,
                p.y,
                p.z,
                l.x,
                l.y,
                l.z,
                st.steps as f64,
                st.dt,
                st.rejected as f64,
                st.events as f64,
            ]);
            row.extend(sys.tethers_now(st).iter().map(|(t, _)| *t));
            csv.row(&row)?;
            let poses = sys.poses(st);
            let loops: Vec<Vec<Vec3>> = (0..sys.bodies.len())
                .map(|i| sys.nodes(i, &poses[i]))
                .collect();
            let all: Vec<Vec3> = loops.iter().flatten().copied().collect();
            npy.push(&all)?;
            let vel: Vec<[f64; 3]> = (0..sys.bodies.len())
                .flat_map(|i| {
                    let p = poses[i];
                    loops[i].iter().map(move |x| p.velocity(x).into())
                })
                .collect();
            let name = format!("frame_{:05}.vtp", ck.frames.len());
            let refs: Vec<&[Vec3]> = loops.iter().map(|l| l.as_slice()).collect();
            write_vtp_loops(&dir.join(&name), &refs, &[("velocity_m_s", vel)])?;
            ck.frames.push((st.t, name));
            write_pvd(&dir.join("coils.pvd"), &ck.frames)?;
            ck.next_output += sv.output_every;
            ck.wall_s = wall0 + started.elapsed().as_secs_f64();
            write_checkpoint(&ck_path, &ck)?;
            last_row = row;
            if !balance.is_finite() || balance > 0.5 {
                status = Status::Diverged;
                message = Some(format!(
                    "diverged at t = {:.6} s: energy balance error {balance:.3e} (energy blow-up)",
                    ck.state.t
                ));
                break;
            }
        }
        let st = &ck.state;
        if steady || st.t >= sv.t_end - 1e-12 || ck.separation_time.is_some() {
            break;
        }
        if stop.load(Ordering::Relaxed) {
            status = Status::Interrupted;
            message = Some(format!("interrupted at t = {:.6} s", st.t));
            break;
        }
        if let Err((st_, msg)) = advance(&prob, &mut ck, &mut steady) {
            status = st_;
            message = Some(msg);
            break;
        }
        progress(ck.state.t, sv.t_end);
    }
    let st = &ck.state;
    let wall = wall0 + started.elapsed().as_secs_f64();
    let tn = sys.tethers_now(st);
    let (p, l) = sys.momentum(st);
    let (p0, l0) = sys.momentum(&prob.state0);
    let col = |name: &str| {
        columns
            .iter()
            .position(|c| c == name)
            .and_then(|k| last_row.get(k).copied())
    };
    let mode_name = match prob.mode {
        Mode::Separate => "separate",
        Mode::Unfold => "unfold",
        Mode::Free => "free",
        Mode::Expand => "expand",
    };
    let summary = serde_json::json!({
        "mode": mode_name,
        "status": status,
        "message": message,
        "steady": steady,
        "deployment_time_s": if steady { Some(ck.last_unsteady) } else { None },
        "steady_eps": sv.steady_eps,
        "steady_hold_s": sv.steady_hold,
        "t_end_s": st.t,
        "steps": st.steps,
        "rejected_steps": st.rejected,
        "events": st.events,
        "wall_s": wall,
        "frames": ck.frames.len(),
        "force_law": scen.force_law,
        "tether_damping_model": sys.tethers.first().map(|t| t.model),
        "bodies": sys.bodies.iter().map(|b| serde_json::json!({
            "name": b.name,
            "mass_kg": b.mass_kg,
            "nodes": b.local.len(),
            "current_eff_a": b.current_eff_a,
            "inertia_hinge_kg_m2": matches!(b.joint, Joint::Hinge { .. }).then_some(b.inertia_hinge),
        })).collect::<Vec<_>>(),
        "final": {
            "separation_m": separation(sys, st),
            "hinge_angle_deg": unfold.then(|| hinge_angle(st).to_degrees()),
            "tether_tension_n": tn.iter().map(|t| t.0).collect::<Vec<_>>(),
            "tether_length_m": tn.iter().map(|t| t.1).collect::<Vec<_>>(),
            "spring_torque_n_m": col("spring_torque_n_m").filter(|_| unfold),
        },
        "peak": {
            "separation_m": ck.peak_separation,
            "hinge_angle_deg": unfold.then(|| ck.peak_angle.to_degrees()),
        },
        "separation_time_s": ck.separation_time,
        "energy_balance_error_rel": ck.max_balance,
        "momentum_change_kg_m_s": (p - p0).norm(),
        "angular_momentum_change_kg_m2_s": (l - l0).norm(),
        "min_coil_distance_m": (ck.closest < f64::MAX).then_some(ck.closest),
    });
    write_json(&dir.join("summary.json"), &summary)?;
    Ok(Outcome {
        status,
        message,
        summary,
    })
}

/// One accepted step of a rigid run with its bookkeeping: the steady-state test at every step
/// (seed §4.3.2.1), peaks, the stop separation, and collisions. `Err` ends the run.
fn advance(
    prob: &RigidProblem,
    ck: &mut RigidCheckpoint,
    steady: &mut bool,
) -> std::result::Result<(), (Status, String)> {
    let sys = &prob.system;
    let sv = &prob.solver;
    let unfold = prob.mode == Mode::Unfold;
    let mut next = ck.state.clone();
    let proposed = next.dt;
    let to_output = ck.next_output - next.t;
    let truncated = to_output < proposed;
    next.dt = proposed.min(to_output).max(1e-12);
    if let Err(e) = sys.step(&mut next) {
        return Err((
            Status::Diverged,
            format!("diverged at t = {:.6} s: {e}", ck.state.t),
        ));
    }
    if truncated {
        next.dt = next.dt.max(proposed);
    }
    // the steady-state criterion at every accepted step (seed §4.3.2.1)
    // g = max(v, a)/ε − 1 changes sign where the criterion starts to hold; the deployment
    // time is that crossing, interpolated linearly within the step
    let (v, a) = steady_measures(prob, &next);
    let g = v.max(a) / sv.steady_eps - 1.0;
    if g > 0.0 {
        ck.last_unsteady = next.t;
    } else {
        if ck.last_g > 0.0 && ck.last_unsteady == ck.state.t {
            let f = ck.last_g / (ck.last_g - g);
            ck.last_unsteady = ck.state.t + f.clamp(0.0, 1.0) * (next.t - ck.state.t);
        }
        if next.t - ck.last_unsteady >= sv.steady_hold {
            *steady = true;
        }
    }
    ck.last_g = g;
    let sep = separation(sys, &next);
    if let (Some(stop_at), None) = (sv.stop_separation, ck.separation_time) {
        if sep >= stop_at {
            let s0 = separation(sys, &ck.state);
            let f = ((stop_at - s0) / (sep - s0)).clamp(0.0, 1.0);
            ck.separation_time = Some(ck.state.t + f * (next.t - ck.state.t));
        }
    }
    ck.peak_separation = ck.peak_separation.max(sep);
    if unfold {
        ck.peak_angle = ck.peak_angle.max(hinge_angle(&next));
    }
    if let Some((d, two_a)) = sys.closest_approach(&next) {
        ck.closest = ck.closest.min(d);
        if d < two_a {
            let t = next.t;
            ck.state = next;
            return Err((
                Status::Diverged,
                format!(
                    "coils collided at t = {t:.6} s: {d:.3e} m apart, less than 2a = {two_a:.3e} m"
                ),
            ));
        }
    }
    ck.state = next;
    Ok(())
}

/// What a run without outputs reports (sweeps, benchmarks).
#[derive(Debug, Clone, Serialize)]
pub struct RigidMetrics {
    /// How it ended.
    pub status: Status,
    /// Why, when it did not finish.
    pub message: Option<String>,
    /// Steady by the seed's criterion.
    pub steady: bool,
    /// Deployment time (s), when steady.
    pub deployment_time_s: Option<f64>,
    /// Final time (s).
    pub t_end_s: f64,
    /// Final centre distance of coils 0 and 1 (m).
    pub separation_m: f64,
    /// Final hinge angle (deg), Unfold.
    pub hinge_angle_deg: Option<f64>,
    /// Peak centre distance (m).
    pub peak_separation_m: f64,
    /// Peak hinge angle (deg), Unfold.
    pub peak_hinge_angle_deg: Option<f64>,
    /// Time to reach `solver.stop_separation` (s).
    pub separation_time_s: Option<f64>,
    /// Accepted steps.
    pub steps: u64,
    /// Located slack/taut events.
    pub events: u64,
    /// Energy-balance error at the end, relative to the largest energy that flowed.
    pub energy_balance_error_rel: f64,
}

/// Integrate a built problem to its end (steady state, `t_end` or the stop separation) with no
/// files written.
pub fn simulate(prob: &RigidProblem) -> RigidMetrics {
    simulate_observed(prob, |_, _| {})
}

/// [`simulate`], calling `observe(system, state)` at the start and after every accepted step
/// (time histories for figures).
pub fn simulate_observed(
    prob: &RigidProblem,
    mut observe: impl FnMut(&RigidSystem, &RigidState),
) -> RigidMetrics {
    let sys = &prob.system;
    let unfold = prob.mode == Mode::Unfold;
    let mut ck = RigidCheckpoint::new(prob);
    ck.next_output = f64::INFINITY;
    let mut steady = false;
    let mut status = Status::Finished;
    let mut message = None;
    let t_end = prob.solver.t_end;
    observe(sys, &ck.state);
    while !steady && ck.state.t < t_end - 1e-12 && ck.separation_time.is_none() {
        // land on t_end exactly
        ck.next_output = t_end;
        if let Err((s, m)) = advance(prob, &mut ck, &mut steady) {
            status = s;
            message = Some(m);
            break;
        }
        observe(sys, &ck.state);
    }
    let st = &ck.state;
    let mut scale = ck.e_scale;
    let balance = energy_balance(&sys.energy(st), st.dissipated_j, ck.e0, &mut scale);
    RigidMetrics {
        status,
        message,
        steady,
        deployment_time_s: steady.then_some(ck.last_unsteady),
        t_end_s: st.t,
        separation_m: separation(sys, st),
        hinge_angle_deg: unfold.then(|| hinge_angle(st).to_degrees()),
        peak_separation_m: ck.peak_separation,
        peak_hinge_angle_deg: unfold.then(|| ck.peak_angle.to_degrees()),
        separation_time_s: ck.separation_time,
        steps: st.steps,
        events: st.events,
        energy_balance_error_rel: balance,
    }
}
