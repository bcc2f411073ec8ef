//! A mixed system in one integrator (issue 4): a flexible coil and rigid coils advanced together
//! by the Expand step. Total linear and angular momentum are conserved; a rigid coil moved by
//! the Expand integrator follows the rigid solver's trajectory for the same two coils.
mod common;
use hoop::integrate::flexible::Workspace;
use hoop::scenario::Scenario;
use hoop::system::flexible::State;
use hoop::Vec3;
use std::path::Path;

fn scenario(text: &str) -> Scenario {
    toml::from_str(text).unwrap()
}

/// A peanut opening under a tilted, off-centre ring with the opposite current, followed by
/// `extra` TOML ([`common::peanut_under_a_ring`]).
fn peanut_under_a_ring(peanut_nodes: usize, ring_nodes: usize, extra: &str) -> Scenario {
    scenario(&common::peanut_under_a_ring(
        peanut_nodes,
        ring_nodes,
        extra,
    ))
}

fn momenta(p: &hoop::scenario::build::ExpandProblem, st: &State) -> (Vec3, Vec3) {
    let m = &p.model;
    let (mut lin, mut ang) = (Vec3::zeros(), Vec3::zeros());
    for ((x, v), mi) in st.x.iter().zip(&st.v).zip(&m.mech.mass) {
        let pv = Vec3::from(*v) * *mi;
        lin += pv;
        ang += Vec3::from(*x).cross(&pv);
    }
    let (pl, pa) = m.rigid.momentum(&st.rigid);
    lin += pl;
    ang += pa;
    (lin, ang)
}

#[test]
fn a_flexible_and_a_tilted_rigid_coil_conserve_momentum() {
    // a peanut opening under a tilted, off-centre ring with the opposite current: the ring is
    // pushed away and set turning, the peanut pushed the other way; damping on
    let s = peanut_under_a_ring(64, 48, "");
    let p = hoop::scenario::build::build_expand(&s, Path::new("<test>")).unwrap();
    let m = &p.model;
    let mut ws = Workspace::default();
    let mut st = p.initial_state().unwrap();
    let (mut pmax, mut lmax): (f64, f64) = (0.0, 0.0);
    let (mut perr, mut lerr): (f64, f64) = (0.0, 0.0);
    while st.t < 0.3 {
        m.step(&mut st, &mut ws).unwrap();
        let (lin, ang) = momenta(&p, &st);
        perr = perr.max(lin.norm());
        lerr = lerr.max(ang.norm());
        // scales: the ring's own momentum and angular momentum
        let (pb, lb) = m.rigid.momentum(&st.rigid);
        pmax = pmax.max(pb.norm());
        lmax = lmax.max(lb.norm());
    }
    let z = st.rigid.bodies[0].c[2];
    eprintln!("z {z} m, momentum {perr:e} / {pmax:e}, angular {lerr:e} / {lmax:e}");
    assert!(z > 0.5, "the ring was not pushed away: z = {z} m");
    let w = m.rigid.poses(&st.rigid)[0].omega;
    assert!(w.norm() > 0.1, "the tilted ring did not turn: {w:?} rad/s");
    assert!(perr < 1e-9 * pmax, "momentum {perr:e} vs scale {pmax:e}");
    assert!(
        lerr < 1e-9 * lmax,
        "angular momentum {lerr:e} vs scale {lmax:e}"
    );
}

#[test]
fn a_rigid_coil_in_the_expand_integrator_follows_the_rigid_solver() {
    // two coaxial rings with opposite currents repel; the first is flexible (inextensible, so a
    // circle stays a circle under coaxial forces) in the Expand run and rigid in the free-flight
    // run; the rigid ring is the same Body in both
    let coils = r#"
[[coil]]
shape = "circle"
radius = 0.5
nodes = 64
[[coil]]
shape = "circle"
radius = 0.5
nodes = 64
center = [0.0, 0.0, 0.2]
current = -100.0
motion = "free"
"#;
    let t_end = 0.2;
    let se = scenario(&format!(
        "mode = \"expand\"\n{coils}\n[solver]\ntolerance = 1e-7\n"
    ));
    let p = hoop::scenario::build::build_expand(&se, Path::new("<test>")).unwrap();
    let m = &p.model;
    let mut ws = Workspace::default();
    let mut st = p.initial_state().unwrap();
    while st.t < t_end - 1e-12 {
        st.dt = st.dt.min(t_end - st.t);
        m.step(&mut st, &mut ws).unwrap();
    }
    let mf: f64 = m.mech.mass.iter().sum();
    let zf: f64 =
        st.x.iter()
            .zip(&m.mech.mass)
            .map(|(x, mi)| x[2] * mi)
            .sum::<f64>()
            / mf;
    let d_expand = st.rigid.bodies[0].c[2] - zf;

    let sr = scenario(&format!(
        "mode = \"free\"\n{}\n[solver]\nt_end = {t_end}\nsteady_hold = 1e9\n",
        coils.replace("motion = \"free\"", "")
    ));
    let pr = hoop::scenario::build::build_rigid(&sr, Path::new("<test>")).unwrap();
    let mut last = None;
    hoop::run::rigid::simulate_observed(&pr, |_, s| last = Some(s.clone())).unwrap();
    let sr_end = last.unwrap();
    assert!(
        (sr_end.t - t_end).abs() < 1e-9,
        "rigid run ended at {}",
        sr_end.t
    );
    let d_rigid = sr_end.bodies[1].c[2] - sr_end.bodies[0].c[2];
    eprintln!("separation {d_expand} m (expand) vs {d_rigid} m (rigid)");
    // the coils fly apart (from 0.2 m); the two integrators agree to their tolerances
    assert!(d_rigid > 0.3, "{d_rigid}");
    assert!(
        (d_expand / d_rigid - 1.0).abs() < 1e-4,
        "separation {d_expand} m (expand) vs {d_rigid} m (rigid)"
    );
}

#[test]
fn a_mixed_run_resumes_to_the_same_state() {
    let s = peanut_under_a_ring(48, 32, "[solver]\nt_end = 0.2\noutput_every = 0.02\n");
    let (full, _) = common::run_full(&s);
    let part = common::run_interrupted(&s, 0.07);
    assert_eq!(
        hoop::run::checkpoint::saved_scenario(part.path())
            .unwrap()
            .0
            .coil
            .len(),
        2
    );
    common::resume(part.path());
    for file in ["timeseries.csv", "bodies.csv"] {
        common::same_last_row(full.path(), part.path(), file);
    }
}

/// The Separate baseline (two axial coils, three tethers) run to `t_end` (s) as the rigid part
/// of an Expand run, beside a flexible coil 50 m away carrying 1 µA (no coupling to speak of),
/// and in the rigid mode, each with its `--set` overrides (`expand_sets` number the coils with
/// the flexible one first): the separations (m), tether events and steps of both.
fn separate_both_ways(
    t_end: f64,
    expand_sets: &[String],
    rigid_sets: &[String],
) -> ((f64, u64, u64), (f64, u64, u64)) {
    let base = hoop::scenario::presets::preset("separate-baseline").unwrap();
    let flexible = "[[coil]]\nname = \"flexible\"\nshape = \"circle\"\nradius = 0.05\nnodes = 16\n\
                    center = [50.0, 0.0, 0.0]\ncurrent = 1e-6\nturns = 1.0\n\n";
    let k = base.find("[[coil]]").unwrap();
    let text = format!(
        "{}{flexible}{}",
        &base[..k],
        &base[k..].replace("t_end = 400.0", "tolerance = 1e-7\ndt_max = 0.5\n")
    )
    .replace("mode = \"separate\"", "mode = \"expand\"");
    let se = Scenario::from_toml_with(&text, Path::new("<test>"), expand_sets).unwrap();
    let p = hoop::scenario::build::build_expand(&se, Path::new("<test>")).unwrap();
    let m = &p.model;
    assert_eq!(m.rigid.tether_count(), 3);
    let mut ws = Workspace::default();
    let mut st = p.initial_state().unwrap();
    let (mut steps, mut events) = (0u64, 0u64);
    while st.t < t_end - 1e-12 {
        st.dt = st.dt.min(t_end - st.t);
        let stats = m.step(&mut st, &mut ws).unwrap();
        steps += 1;
        events += stats.event as u64;
    }
    let d_expand = st.rigid.bodies[1].c[2] - st.rigid.bodies[0].c[2];

    let mut sets = vec![
        format!("solver.t_end={t_end}"),
        "solver.steady_hold=1e9".into(),
        "solver.tolerance=1e-7".into(),
        "solver.dt_max=0.5".into(),
    ];
    sets.extend(rigid_sets.iter().cloned());
    let sr = Scenario::from_toml_with(base, Path::new("<test>"), &sets).unwrap();
    let pr = hoop::scenario::build::build_rigid(&sr, Path::new("<test>")).unwrap();
    let mut last = None;
    let sum = hoop::run::rigid::simulate_observed(&pr, |_, s| last = Some(s.clone())).unwrap();
    let sr_end = last.unwrap();
    let d_rigid = sr_end.bodies[1].c[2] - sr_end.bodies[0].c[2];
    eprintln!(
        "separation {d_expand} m (expand, {events} events) vs {d_rigid} m (rigid, {} events)",
        sum.events
    );
    ((d_expand, events, steps), (d_rigid, sum.events, sum.steps))
}

#[test]
fn separate_through_the_expand_integrator_follows_the_rigid_mode() {
    // the same split step and rigid stage, so the same trajectory as the rigid mode, tether
    // events and all
    let ((d_expand, events, steps), (d_rigid, events_r, steps_r)) =
        separate_both_ways(40.0, &[], &[]);
    // the coils pull the tethers taut (at 6 m, a located event) and stretch them
    assert!(events >= 1 && events == events_r);
    assert!(d_rigid > 6.0 && d_rigid < 6.1, "{d_rigid}");
    // both at a local tolerance of 1e-7 R (R = 0.5 m) per step: the global difference stays
    // below that times the number of steps
    let bound = 1e-7 * 0.5 * (steps.max(steps_r) as f64);
    assert!(
        (d_expand - d_rigid).abs() < bound,
        "separation {d_expand} m (expand) vs {d_rigid} m (rigid), bound {bound:.1e} m"
    );
}

#[test]
fn a_ramped_rigid_coil_in_the_expand_integrator_follows_the_rigid_mode() {
    // issue 20: the second Separate coil's current follows a table (a start from a third of
    // its current, a dip, the full current from 12 s) in both integrators
    let table = "current_profile=[[0.0, -30.0], [5.0, -60.0], [8.0, -40.0], [12.0, -100.0]]";
    let ((d_expand, events, steps), (d_rigid, events_r, steps_r)) = separate_both_ways(
        40.0,
        &[format!("coil[2].{table}")],
        &[format!("coil[1].{table}")],
    );
    assert!(events == events_r, "{events} vs {events_r} tether events");
    let bound = 1e-7 * 0.5 * (steps.max(steps_r) as f64);
    assert!(
        (d_expand - d_rigid).abs() < bound,
        "separation {d_expand} m (expand) vs {d_rigid} m (rigid), bound {bound:.1e} m"
    );
    // and the profile changed the trajectory: not the constant-current one
    let ((d_const, _, _), _) = separate_both_ways(40.0, &[], &[]);
    assert!(
        (d_expand - d_const).abs() > 100.0 * bound,
        "{d_expand} vs {d_const}"
    );
}

#[test]
fn expand_refuses_hinges_and_tethers_it_cannot_attach() {
    let d = tempfile::tempdir().unwrap();
    let ring = "[[coil]]\nshape = \"circle\"\nradius = 0.3\nnodes = 24\ncenter = [0.0, 0.0, 0.5]\n\
                current = -100.0\n";
    for (file, extra, needle) in [
        (
            "hinge.toml",
            format!("{ring}[hinge]\narm = 10.0\n"),
            "`hinge`",
        ),
        (
            "tether.toml",
            format!("{ring}[tethers]\nlength = 6.0\n"),
            "`tethers`",
        ),
    ] {
        let text = format!("mode = \"expand\"\n[[coil]]\nshape = \"peanut\"\nnodes = 32\n{extra}");
        std::fs::write(d.path().join(file), text).unwrap();
        let (code, _, err) = common::hoop(&["run", file, "--out", "o"], d.path());
        assert_eq!(code, 2, "{file}: exit {code}: {err}");
        assert!(
            err.contains(needle) && !err.contains("panicked"),
            "{file}: {err}"
        );
    }
}

#[test]
fn a_rigid_coil_still_moving_keeps_a_mixed_system_unsteady() {
    // a circle at rest under current is steady at once; a rigid ring drifting past it 50 m away
    // (1 µA: no force to speak of) is motion of the system, so the system is not steady
    let s = |v: f64| {
        scenario(&format!(
            "mode = \"expand\"\n[[coil]]\nshape = \"circle\"\nradius = 0.5\nnodes = 32\n\
             [[coil]]\nshape = \"circle\"\nradius = 0.3\nnodes = 16\ncenter = [50.0, 0.0, 0.0]\n\
             current = 1e-6\nmotion = \"free\"\ninitial_velocity = [0.0, 0.0, {v}]\n\
             [solver]\nt_end = 1.5\noutput_every = 0.05\nsteady_hold = 0.5\n"
        ))
    };
    let (_d, rest) = common::run_full(&s(0.0));
    assert_eq!(rest.json()["steady"], true, "{}", rest.json());
    let (_d, moving) = common::run_full(&s(0.01));
    assert_eq!(moving.json()["steady"], false, "{}", moving.json());
}

#[test]
fn a_checkpoint_without_the_rigid_coils_is_refused() {
    // a checkpoint whose state lacks the rigid coils (another scenario, or an older hoop)
    let s = peanut_under_a_ring(48, 32, "[solver]\nt_end = 0.2\noutput_every = 0.02\n");
    let part = common::run_interrupted(&s, 0.05);
    let ck = part.path().join("checkpoint.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&ck).unwrap()).unwrap();
    v["state"].as_object_mut().unwrap().remove("rigid");
    // sealed again, as a checkpoint written by such a run would be
    v["checksum"] = "".into();
    v["checksum"] = hoop::run::checkpoint::checksum(v.to_string().as_bytes()).into();
    std::fs::write(&ck, v.to_string()).unwrap();
    let dir = part.path().to_str().unwrap();
    let (code, _, err) = common::hoop(&["run", "--resume", dir], part.path());
    assert_eq!(code, 2, "exit {code}: {err}");
    assert!(
        err.contains("checkpoint") && err.contains("rigid coils"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn tethered_rigid_coils_of_a_mixed_system_write_their_tensions() {
    // a peanut pushes two tethered rings (opposite currents, so they repel) away: the tethers
    // go taut and stay so; tethers.csv has a row per tether and output, and its last rows are
    // the summary's final tensions
    let s = scenario(
        r#"
mode = "expand"
[[coil]]
shape = "peanut"
nodes = 48
[[coil]]
shape = "circle"
radius = 0.3
nodes = 24
center = [0.0, 0.0, 0.4]
current = -100.0
motion = "axial"
mass = 0.5
[[coil]]
shape = "circle"
radius = 0.3
nodes = 24
center = [0.0, 0.0, 0.8]
current = 100.0
motion = "axial"
mass = 0.5
[tethers]
length = 0.45
stiffness = 50.0
damping = 0.5
[solver]
t_end = 0.5
output_every = 0.05
"#,
    );
    let (d, o) = common::run_full(&s);
    let text = std::fs::read_to_string(d.path().join("tethers.csv")).unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 3 * 11, "3 tethers x 11 outputs");
    let last = &rows[rows.len() - 3..];
    let summary = o.json();
    let fin = summary["final"]["tether_tension_n"].as_array().unwrap();
    for (r, f) in last.iter().zip(fin) {
        assert!(r[4] > 0.0 && r[5] > 0.45, "taut: {r:?}");
        assert!((r[4] - f.as_f64().unwrap()).abs() < 1e-9 * r[4]);
    }
}

#[test]
fn the_summary_names_each_rigid_coils_motion() {
    // an axial (slider) and a free rigid coil with the flexible one: summary.json reports each
    // coil's own motion (an axial coil was once reported as "fixed")
    let s = scenario(
        "mode = \"expand\"\n[[coil]]\nshape = \"circle\"\nradius = 0.5\nnodes = 32\n\
         [[coil]]\nshape = \"circle\"\nradius = 0.3\nnodes = 16\ncenter = [0.0, 0.0, 0.6]\n\
         motion = \"axial\"\n[[coil]]\nshape = \"circle\"\nradius = 0.3\nnodes = 16\n\
         center = [0.0, 0.0, -0.6]\nmotion = \"free\"\n[[coil]]\nshape = \"circle\"\n\
         radius = 0.3\nnodes = 16\ncenter = [0.0, 0.0, 1.2]\nmotion = \"fixed\"\n\
         [solver]\nt_end = 0.02\noutput_every = 0.01\n",
    );
    let (_d, out) = common::run_full(&s);
    let summary = out.json();
    let motions: Vec<&str> = summary["bodies"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| b["motion"].as_str().unwrap())
        .collect();
    assert_eq!(motions, ["axial", "free", "fixed"], "{}", out.json());
}
