//! `hoop run` for the rigid modes: Separate (tethers, seed §3.2.1), Unfold (hinged panels,
//! seed §3.2.2) and free flight (seed §3.1.2). Builds a [`RigidSystem`] from a scenario,
//! integrates it, writes the same outputs as Expand (summary.json, timeseries.csv,
//! positions.npy, ParaView series, checkpoint) and finds the deployment time by the seed's
//! criterion (§4.3.2.1).

use crate::error::{HoopError, Result};
use crate::output::{io, write_json, write_pvd, write_vtp_loops, Csv, NpyFrames};
use crate::rigid::{
    Body, HingeDamper, HingeSpring, Joint, RigidEnergy, RigidState, RigidSystem, Tether,
    TetherDamping,
};
use crate::run::{Outcome, Status};
use crate::scenario::{Coil, HingeSpec, Mode, Scenario, Solver, TetherSpec};
use crate::Vec3;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

/// A built rigid problem.
pub struct RigidProblem {
    /// The system.
    pub system: RigidSystem,
    /// Its initial state.
    pub state0: RigidState,
    /// Solver settings.
    pub solver: Solver,
    /// Mode.
    pub mode: Mode,
}

fn scen_err(path: &Path, reason: impl Into<String>) -> HoopError {
    HoopError::Scenario {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

/// Coil `i` of a scenario as a rigid body with `joint`: its mass ([`coil_mass`]), a checked
/// initial velocity (m/s) and angular velocity (rad/s), no extra hinge inertia.
pub fn rigid_body(
    scen: &Scenario,
    i: usize,
    c: &Coil,
    joint: Joint,
    path: &Path,
) -> Result<(Body, Vec3, Vec3)> {
    for (k, v) in [
        ("initial_velocity", c.spec.initial_velocity),
        ("initial_angular_velocity", c.spec.initial_angular_velocity),
    ] {
        if v.iter().any(|x| !x.is_finite()) {
            return Err(scen_err(path, format!("`coil[{i}].{k}`: must be finite")));
        }
    }
    let m = coil_mass(scen, i, c.geometry.perimeter(), path)?;
    let b = Body::new(
        &c.name,
        c.geometry.nodes(),
        c.current_eff_a,
        c.quadrature,
        c.wire_radius_m,
        m,
        0.0,
        joint,
    )?;
    Ok((
        b,
        c.spec.initial_velocity.into(),
        c.spec.initial_angular_velocity.into(),
    ))
}

/// Mass of a rigid coil (kg): `mass`, or `(linear_density + payload_density) × perimeter`.
fn coil_mass(scen: &Scenario, i: usize, perimeter: f64, path: &Path) -> Result<f64> {
    let s = &scen.coil[i];
    let m = s
        .mass
        .unwrap_or((s.linear_density + s.payload_density) * perimeter);
    if !(m.is_finite() && m > 0.0) {
        return Err(scen_err(
            path,
            format!("`coil[{i}].mass`: must be a positive finite number, got {m}"),
        ));
    }
    Ok(m)
}

fn check_tethers(t: &TetherSpec, path: &Path) -> Result<TetherDamping> {
    let bad = |k: &str, why: String| scen_err(path, format!("`tethers.{k}`: {why}"));
    if t.count == 0 {
        return Err(bad("count", "must be at least 1".into()));
    }
    if !(t.length.is_finite() && t.length > 0.0) {
        return Err(bad("length", format!("must be positive, got {}", t.length)));
    }
    for (k, v) in [("stiffness", t.stiffness), ("damping", t.damping)] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(bad(k, format!("must be a finite number >= 0, got {v}")));
        }
    }
    if let Some(r) = t.attach_radius {
        if !(r.is_finite() && r >= 0.0) {
            return Err(bad("attach_radius", format!("must be >= 0, got {r}")));
        }
    }
    match t.damping_model.as_str() {
        "dashpot" => Ok(TetherDamping::Dashpot),
        "seed" => Ok(TetherDamping::Seed),
        other => Err(bad(
            "damping_model",
            format!("unknown model `{other}`; expected `dashpot` or `seed`"),
        )),
    }
}

fn check_hinge(h: &HingeSpec, path: &Path) -> Result<()> {
    let bad = |k: &str, why: String| scen_err(path, format!("`hinge.{k}`: {why}"));
    for (k, v) in [("arm", h.arm), ("panel_length", h.panel_length)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(bad(k, format!("must be positive, got {v}")));
        }
    }
    for (k, v) in [
        ("panel_mass", h.panel_mass),
        ("stiffness", h.stiffness),
        ("damping", h.damping),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(bad(k, format!("must be a finite number >= 0, got {v}")));
        }
    }
    if !(h.initial_angle_deg.is_finite()
        && h.initial_angle_deg > 0.0
        && h.initial_angle_deg < 360.0)
    {
        return Err(bad(
            "initial_angle_deg",
            format!("must be in (0, 360), got {}", h.initial_angle_deg),
        ));
    }
    if !h.natural_angle_deg.is_finite() {
        return Err(bad("natural_angle_deg", "must be finite".into()));
    }
    if !matches!(h.damping_model.as_str(), "separate" | "connected") {
        return Err(bad(
            "damping_model",
            format!(
                "unknown model `{}`; expected `separate` or `connected`",
                h.damping_model
            ),
        ));
    }
    if !matches!(h.start.as_str(), "symmetric" | "asymmetric") {
        return Err(bad(
            "start",
            format!(
                "unknown start `{}`; expected `symmetric` or `asymmetric`",
                h.start
            ),
        ));
    }
    Ok(())
}

/// The `[tethers]` between coil pairs `(i, j)` (indices into `coils` and `bodies`, which
/// match): `count` tethers per pair at equal angles round the rims (seed §3.2.1), attached
/// relative to each body's reference point.
pub(crate) fn chain_tethers(
    scen: &Scenario,
    coils: &[crate::scenario::Coil],
    bodies: &[Body],
    pairs: &[(usize, usize)],
    path: &Path,
) -> Result<Vec<Tether>> {
    let t = scen.tethers.clone().unwrap_or_default();
    let model = check_tethers(&t, path)?;
    let mut out = Vec::new();
    for &(i, j) in pairs {
        let (ca, cb) = (&coils[i], &coils[j]);
        let ra = crate::scenario::rotation_z_to(Vec3::from(ca.spec.normal));
        let rb = crate::scenario::rotation_z_to(Vec3::from(cb.spec.normal));
        for k in 0..t.count {
            let phi = 2.0 * std::f64::consts::PI * k as f64 / t.count as f64;
            let rim = |c: &crate::scenario::Coil| {
                let r = t.attach_radius.unwrap_or(c.spec.radius);
                Vec3::new(r * phi.cos(), r * phi.sin(), 0.0)
            };
            out.push(Tether {
                a: i,
                b: j,
                pa: ca.center + ra * rim(ca) - bodies[i].rho0,
                pb: cb.center + rb * rim(cb) - bodies[j].rho0,
                length_m: t.length,
                stiffness_n_m: t.stiffness,
                damping_kg_s: t.damping,
                model,
            });
        }
    }
    Ok(out)
}

/// Build the rigid problem of a scenario (`path` names it in messages).
pub fn build(scen: &Scenario, path: &Path) -> Result<RigidProblem> {
    let mode = scen.mode;
    if mode == Mode::Expand {
        return Err(scen_err(
            path,
            "`mode`: expand is a flexible coil (hoop::run)",
        ));
    }
    let solver = scen.solver.resolve(mode, path)?;
    if mode != Mode::Separate && scen.tethers.is_some() {
        return Err(scen_err(
            path,
            format!("`tethers`: only used with mode = \"separate\", not {mode:?}"),
        ));
    }
    if mode != Mode::Unfold && scen.hinge.is_some() {
        return Err(scen_err(
            path,
            format!("`hinge`: only used with mode = \"unfold\", not {mode:?}"),
        ));
    }
    let coils = scen.build_coils(path)?;
    let need = match mode {
        Mode::Unfold => Some(2),
        _ => None,
    };
    if let Some(k) = need {
        if coils.len() != k {
            return Err(scen_err(
                path,
                format!(
                    "`coil`: mode = \"unfold\" takes {k} [[coil]], found {}",
                    coils.len()
                ),
            ));
        }
    }
    if coils.len() < 2 {
        return Err(scen_err(
            path,
            format!(
                "`coil`: rigid modes need at least 2 [[coil]], found {}",
                coils.len()
            ),
        ));
    }
    let mut bodies = Vec::new();
    let mut tethers = Vec::new();
    let mut springs = Vec::new();
    let mut dampers = Vec::new();
    let mut theta = vec![0.0; coils.len()];
    let mut velocity = vec![Vec3::zeros(); coils.len()];
    let mut omega = vec![Vec3::zeros(); coils.len()];
    let radius = coils[0].spec.radius;
    match mode {
        Mode::Separate | Mode::Free => {
            for (i, c) in coils.iter().enumerate() {
                let joint = match c.spec.motion.as_str() {
                    "free" => Joint::Free,
                    "axial" => Joint::Slider {
                        axis: Vec3::from(c.spec.normal).normalize(),
                    },
                    "fixed" => Joint::Fixed,
                    other => {
                        return Err(scen_err(
                            path,
                            format!(
                                "`coil[{i}].motion`: unknown motion `{other}`; expected `free`, \
                                 `axial` or `fixed`"
                            ),
                        ))
                    }
                };
                let (b, v, w) = rigid_body(scen, i, c, joint, path)?;
                velocity[i] = v;
                omega[i] = w;
                bodies.push(b);
            }
            if mode == Mode::Separate {
                let pairs: Vec<(usize, usize)> = (0..coils.len() - 1).map(|i| (i, i + 1)).collect();
                tethers = chain_tethers(scen, &coils, &bodies, &pairs, path)?;
            }
        }
        Mode::Unfold => {
            let h = scen.hinge.clone().unwrap_or_default();
            check_hinge(&h, path)?;
            let axis = Vec3::new(0.0, -1.0, 0.0);
            let deg = std::f64::consts::PI / 180.0;
            let init = h.initial_angle_deg * deg;
            let asym = h.start == "asymmetric";
            theta = if asym {
                vec![0.0, init]
            } else {
                vec![-0.5 * init, 0.5 * init]
            };
            for (i, c) in coils.iter().enumerate() {
                let s = &c.spec;
                if s.center != [0.0; 3]
                    || Vec3::from(s.normal).normalize() != Vec3::z()
                    || s.motion != "free"
                {
                    return Err(scen_err(
                        path,
                        format!(
                            "`coil[{i}].center`/`normal`/`motion`: not used with mode = \"unfold\" \
                             (the hinge places each coil in its panel at `hinge.arm`); remove them"
                        ),
                    ));
                }
                let m = coil_mass(scen, i, c.geometry.perimeter(), path)?;
                // reference pose (angle 0): panel along +x in the xy plane, coil centre at arm
                let nodes: Vec<Vec3> = c
                    .geometry
                    .nodes()
                    .iter()
                    .map(|p| p + Vec3::new(h.arm, 0.0, 0.0))
                    .collect();
                let joint = if asym && i == 0 {
                    Joint::Fixed
                } else {
                    Joint::Hinge {
                        pivot: Vec3::zeros(),
                        axis,
                    }
                };
                let extra = h.panel_mass * h.panel_length * h.panel_length / 3.0;
                bodies.push(Body::new(
                    &c.name,
                    &nodes,
                    c.current_eff_a,
                    c.quadrature,
                    c.wire_radius_m,
                    m,
                    extra,
                    joint,
                )?);
            }
            springs.push(HingeSpring {
                a: 0,
                b: 1,
                stiffness_n_m_rad: h.stiffness,
                natural_rad: h.natural_angle_deg * deg,
            });
            let connected = h.damping_model == "connected";
            for (i, b) in bodies.iter().enumerate() {
                if matches!(b.joint, Joint::Hinge { .. }) {
                    dampers.push(HingeDamper {
                        body: i,
                        other: connected.then_some(1 - i),
                        damping: h.damping,
                    });
                }
            }
        }
        Mode::Expand => unreachable!("checked above"),
    }
    let system = RigidSystem {
        bodies,
        tethers,
        springs,
        dampers,
        law: scen.force_law,
        length_scale_m: radius,
        tolerance: solver.tolerance,
        dt_max: solver.dt_max,
    };
    let rates = vec![0.0; coils.len()];
    let state0 = system.initial_state(&velocity, &omega, &theta, &rates)?;
    if let Some((d, two_a)) = system.closest_approach(&state0) {
        if d < two_a {
            return Err(scen_err(
                path,
                format!(
                    "coils overlap at the start: {d:.3e} m apart, less than 2a = {two_a:.3e} m"
                ),
            ));
        }
    }
    Ok(RigidProblem {
        system,
        state0,
        solver,
        mode,
    })
}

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
    let prob = build(scen, scen_path)?;
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let started = std::time::Instant::now();
    let sys = &prob.system;
    let sv = prob.solver;
    let ck_path = dir.join("checkpoint.json");
    let mut ck = if resume {
        crate::run::read_checkpoint::<RigidCheckpoint>(&ck_path, "rigid-run")?
    } else {
        crate::run::save_scenario(scen, scen_path, dir)?;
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
            crate::run::write_checkpoint(&ck_path, &ck)?;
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

/// The scenario's coils placed where the run starts them: as built, except that in Unfold the
/// hinge places each coil in its panel (for `hoop force`).
pub fn placed_coils(scen: &Scenario, path: &Path) -> Result<Vec<crate::scenario::Coil>> {
    let mut coils = scen.build_coils(path)?;
    if scen.mode == Mode::Unfold {
        let prob = build(scen, path)?;
        let poses = prob.system.poses(&prob.state0);
        for (i, c) in coils.iter_mut().enumerate() {
            let nodes = prob.system.nodes(i, &poses[i]);
            c.center = prob.system.centroid(i, &poses[i]);
            c.geometry = crate::geometry::Polyline::new_named(nodes, &c.name)?;
        }
    }
    Ok(coils)
}
