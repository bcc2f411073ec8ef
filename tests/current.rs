//! Currents in time (issue 20): prescribed profiles and ramps in the rigid modes, the supply's
//! work in the energy balance, steps landing on the profile's breakpoints, the feedback
//! controller (the seed's brake and PD), its resume, and bad profiles and controller settings.
mod common;
use common::hoop;
use hoop::run::driver::{drive, start, Drive, Memory};
use hoop::run::rigid::{simulate_observed, RigidRun, RigidSummary};
use hoop::scenario::build::build_rigid;
use hoop::scenario::presets::preset;
use hoop::scenario::Scenario;
use std::path::Path;

fn scenario(name: &str, sets: &[&str]) -> Scenario {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Scenario::from_toml_with(preset(name).unwrap(), Path::new("<t>"), &sets).unwrap()
}

/// A rigid run with outputs (the energy balance is the largest over them) into memory: its
/// summary and the timeseries.
fn run(name: &str, sets: &[&str]) -> (RigidSummary, Memory) {
    let s = scenario(name, sets);
    let prob = build_rigid(&s, Path::new("<t>")).unwrap();
    let sim = RigidRun { prob: &prob };
    let never = std::sync::atomic::AtomicBool::new(false);
    let mut mem = Memory::default();
    let d = Drive {
        outputs: true,
        stop: &never,
        progress: &mut |_, _| {},
        observe: &mut |_| {},
    };
    let out = drive(&sim, start(&sim).unwrap(), false, &mut mem, d).unwrap();
    (out.summary, mem)
}

fn column<'a>(m: &'a Memory, name: &str) -> impl Iterator<Item = f64> + 'a {
    let k = m
        .columns
        .iter()
        .position(|c| c == name)
        .unwrap_or_else(|| panic!("no column {name} in {:?}", m.columns));
    m.rows.iter().map(move |r| r[k])
}

/// Whether a step ends on the breakpoint `b` (s), up to round-off.
fn on(times: &[f64], b: f64) -> bool {
    times.iter().any(|t| (t - b).abs() <= 1e-12 * (1.0 + b))
}

/// Long enough for the ring-down to reach round-off, the steady stop disabled.
const LONG: [&str; 2] = ["solver.steady_hold=1e9", "solver.output_every=10"];

#[test]
fn a_ramped_separate_start_keeps_the_equilibrium_and_lowers_the_overshoot() {
    let mut c_sets = LONG.to_vec();
    c_sets.push("solver.t_end=1000");
    let (c, _) = run("separate-baseline", &c_sets);
    let mut r_sets = c_sets.clone();
    r_sets.push("coil.current_ramp_s=40");
    let (r, mem) = run("separate-baseline", &r_sets);
    let (dc, dr) = (c.final_state.separation_m, r.final_state.separation_m);
    assert!((dr - dc).abs() <= 1e-9 * dc, "{dc} vs {dr}");
    let (oc, or) = (c.peak.separation_m - dc, r.peak.separation_m - dr);
    assert!(or < 0.9 * oc, "overshoot {or} m vs {oc} m");
    assert!(
        c.energy_balance_error_rel < 1e-4,
        "{}",
        c.energy_balance_error_rel
    );
    assert!(
        r.energy_balance_error_rel < 1e-4,
        "{}",
        r.energy_balance_error_rel
    );
    // the supply's work is what the balance needed: the run took ½ L I² + ... from it
    assert!(r.supply_work_j > 0.0);
    // the current columns: from 0 to the coils' currents, A per turn
    let i1: Vec<f64> = column(&mem, "current_1_a").collect();
    assert_eq!(i1[0], 0.0);
    assert_eq!(*i1.last().unwrap(), -100.0);
    assert_eq!(r.bodies[0].current_source, "ramp");
    assert_eq!(c.bodies[0].current_source, "constant");
}

#[test]
fn a_ramped_unfold_start_keeps_the_equilibrium_and_lowers_the_overshoot() {
    let mut c_sets = LONG.to_vec();
    c_sets.push("solver.t_end=3000");
    let (c, _) = run("unfold-baseline", &c_sets);
    let mut r_sets = c_sets.clone();
    r_sets.push("coil.current_ramp_s=150");
    let (r, _) = run("unfold-baseline", &r_sets);
    let (ac, ar) = (
        c.final_state.hinge_angle_deg.unwrap(),
        r.final_state.hinge_angle_deg.unwrap(),
    );
    assert!((ar - ac).abs() <= 1e-9 * ac, "{ac} vs {ar}");
    let (oc, or) = (
        c.peak.hinge_angle_deg.unwrap() - ac,
        r.peak.hinge_angle_deg.unwrap() - ar,
    );
    assert!(or < 0.7 * oc, "overshoot {or}° vs {oc}°");
    assert!(
        r.energy_balance_error_rel < 1e-4,
        "{}",
        r.energy_balance_error_rel
    );
}

#[test]
fn held_coils_under_a_profile_book_the_supply_work_as_the_field_energy() {
    // nothing moves: the supplies' work is the change of the field energy, ½ Σ L I² + Σ M I I,
    // and the balance KE + U − ∫∂U/∂t closes to round-off
    let (s, mem) = run(
        "separate-baseline",
        &[
            "coil.motion=fixed",
            "coil[0].current_profile=[[0.0, 0.0], [2.0, 50.0], [5.0, -30.0]]",
            "coil[1].current_profile=[[1.0, 10.0], [4.0, -100.0]]",
            "solver.t_end=8",
            "solver.output_every=0.5",
            "solver.steady_hold=1e9",
        ],
    );
    assert!(
        s.energy_balance_error_rel < 1e-12,
        "{}",
        s.energy_balance_error_rel
    );
    let wm: Vec<f64> = column(&mem, "field_energy_j").collect();
    let ws: Vec<f64> = column(&mem, "supply_work_j").collect();
    for (m, w) in wm.iter().zip(&ws) {
        assert!((w - (m - wm[0])).abs() <= 1e-12 * wm.iter().fold(0.0_f64, |a, b| a.max(b.abs())));
    }
    // the currents as prescribed (A per turn): 25 A at 1 s, held at -30 A after 5 s
    let t: Vec<f64> = column(&mem, "t").collect();
    let i0: Vec<f64> = column(&mem, "current_0_a").collect();
    let i1: Vec<f64> = column(&mem, "current_1_a").collect();
    let at = |tt: f64| t.iter().position(|x| (x - tt).abs() < 1e-9).unwrap();
    assert!((i0[at(1.0)] - 25.0).abs() < 1e-12);
    assert!((i0[at(3.5)] - 10.0).abs() < 1e-12);
    assert_eq!(i0[at(7.0)], -30.0);
    assert_eq!(i1[at(0.5)], 10.0);
    assert!((i1[at(2.5)] + 45.0).abs() < 1e-12);
}

#[test]
fn steps_land_on_the_breakpoints_and_a_one_point_profile_is_the_constant_current() {
    let s = scenario(
        "separate-baseline",
        &[
            "coil[1].current_profile=[[0.0, -100.0], [3.3, -120.0], [17.77, -60.0], [30.1, -100.0]]",
            "solver.t_end=60",
        ],
    );
    let prob = build_rigid(&s, Path::new("<t>")).unwrap();
    let mut times = Vec::new();
    simulate_observed(&prob, |_, st| times.push(st.t)).unwrap();
    for b in [3.3, 17.77, 30.1] {
        assert!(on(&times, b), "no step ends at {b} s");
    }
    // a profile of one point holds its value: the trajectory of the constant current
    let track = |sets: &[&str]| {
        let s = scenario("separate-baseline", sets);
        let prob = build_rigid(&s, Path::new("<t>")).unwrap();
        let mut xs = Vec::new();
        let m = simulate_observed(&prob, |sys, st| {
            xs.push((st.t, hoop::run::rigid::separation(sys, st)))
        })
        .unwrap();
        (xs, m)
    };
    let (a, ma) = track(&["solver.t_end=100"]);
    let (b, mb) = track(&[
        "solver.t_end=100",
        "coil[0].current_profile=[[0.0, 100.0]]",
        "coil[1].current_profile=[[0.0, -100.0]]",
    ]);
    assert_eq!(a, b);
    assert_eq!(ma.final_state.separation_m, mb.final_state.separation_m);
    assert_eq!(mb.bodies[0].current_source, "profile");
}

#[test]
fn the_seed_brake_deploys_sooner_with_the_peak_within_one_percent() {
    let (c, _) = run("separate-baseline", &[]);
    let (b, mem) = run(
        "separate-baseline",
        &[
            "controller.law=seed",
            "controller.rate_limit=0.04",
            "controller.target=6.0681",
            "controller.overshoot_rate=0.0005",
            "solver.output_every=0.1",
        ],
    );
    let (tc, tb) = (c.deployment_time_s.unwrap(), b.deployment_time_s.unwrap());
    assert!(tb < tc, "deployment {tb} s vs {tc} s");
    let eq = c.final_state.separation_m;
    assert!((b.final_state.separation_m - eq).abs() < 1e-9 * eq);
    assert!(
        b.peak.separation_m < 1.01 * eq,
        "peak {} m, equilibrium {eq} m",
        b.peak.separation_m
    );
    assert!(
        b.energy_balance_error_rel < 1e-4,
        "{}",
        b.energy_balance_error_rel
    );
    assert_eq!(b.controller, Some("seed"));
    assert_eq!(b.bodies[1].current_source, "controller");
    // it reversed the current (attraction) and ends on the nominal one
    let i1: Vec<f64> = column(&mem, "current_1_a").collect();
    assert!(i1.contains(&100.0) && i1.contains(&-100.0));
    assert_eq!(*i1.last().unwrap(), -100.0);
}

#[test]
fn the_pd_controller_respects_its_limits_and_reaches_its_target() {
    let (c, _) = run("separate-baseline", &[]);
    let eq = c.final_state.separation_m;
    let target = format!("controller.target={eq:?}");
    let (p, mem) = run(
        "separate-baseline",
        &[
            "controller.law=pd",
            &target,
            "controller.kp=300",
            "controller.kd=5000",
            "controller.max_current=110",
            "controller.max_slew=100",
            "controller.sample_rate_hz=10",
            "solver.output_every=0.1",
        ],
    );
    assert!(p.deployment_time_s.unwrap() < c.deployment_time_s.unwrap());
    assert!(p.peak.separation_m < 1.01 * eq);
    assert!((p.final_state.separation_m - eq).abs() < 1e-8 * eq);
    assert!(
        p.energy_balance_error_rel < 1e-4,
        "{}",
        p.energy_balance_error_rel
    );
    let t: Vec<f64> = column(&mem, "t").collect();
    let i1: Vec<f64> = column(&mem, "current_1_a").collect();
    assert!(i1.iter().all(|i| i.abs() <= 110.0 + 1e-12));
    assert!(
        i1.iter().any(|i| (i.abs() - 110.0).abs() < 1e-9),
        "never at the limit"
    );
    for k in 1..t.len() {
        let slew = (i1[k] - i1[k - 1]).abs() / (t[k] - t[k - 1]);
        assert!(slew <= 100.0 * (1.0 + 1e-9), "{slew} A/s at {} s", t[k]);
    }
    assert!(p.bodies[1].current_peak_a <= 110.0 + 1e-12);
}

#[test]
fn a_controlled_run_resumes_as_the_uninterrupted_one() {
    let s = scenario(
        "separate-baseline",
        &[
            "controller.law=seed",
            "controller.rate_limit=0.04",
            "controller.target=6.0681",
            "controller.overshoot_rate=0.0005",
            "controller.sample_rate_hz=3",
            "solver.t_end=120",
        ],
    );
    let (full, _) = common::run_full(&s);
    let part = common::run_interrupted(&s, 33.3);
    common::resume(part.path());
    common::same_last_row(full.path(), part.path(), "timeseries.csv");
}

#[test]
fn bad_profiles_and_controller_settings_are_refused_naming_the_key() {
    let d = tempfile::tempdir().unwrap();
    let cases: &[(&[&str], &str)] = &[
        (&["coil[0].current_profile=[]"], "coil[0].current_profile"),
        (
            &["coil[0].current_profile=[[0.0, 0.0], [0.0, 1.0]]"],
            "strictly increasing",
        ),
        (
            &["coil[0].current_profile=[[1.0, 0.0], [0.5, 1.0]]"],
            "strictly increasing",
        ),
        (&["coil[0].current_profile=[[0.0, nan]]"], "finite"),
        (&["coil[0].current_profile=[[inf, 1.0]]"], "finite"),
        (&["coil[0].current_profile=[[0.0, 1.0, 2.0]]"], "pair"),
        (&["coil[1].current_ramp_s=-1"], "coil[1].current_ramp_s"),
        (&["coil[1].current_ramp_s=nan"], "coil[1].current_ramp_s"),
        (
            &[
                "coil[0].current_ramp_s=5",
                "coil[0].current_profile=[[0.0, 1.0]]",
            ],
            "not both",
        ),
        (&["controller.kp=1"], "controller.law"),
        (&["controller.law=pid"], "controller.law"),
        (&["controller.law=pd"], "controller.target"),
        (&["controller.law=seed"], "controller.rate_limit"),
        (
            &[
                "controller.law=seed",
                "controller.rate_limit=0.1",
                "controller.kd=3",
            ],
            "controller.kd",
        ),
        (
            &[
                "controller.law=pd",
                "controller.target=6",
                "controller.brake=0",
            ],
            "controller.brake",
        ),
        (
            &[
                "controller.law=seed",
                "controller.rate_limit=0.1",
                "controller.brake=1",
            ],
            "controller.brake",
        ),
        (
            &[
                "controller.law=seed",
                "controller.rate_limit=0.1",
                "controller.coil=2",
            ],
            "controller.coil",
        ),
        (
            &[
                "controller.law=pd",
                "controller.target=6",
                "controller.sample_rate_hz=0",
            ],
            "controller.sample_rate_hz",
        ),
        (
            &[
                "controller.law=pd",
                "controller.target=6",
                "controller.sample_rate_hz=1e12",
            ],
            "controller.sample_rate_hz",
        ),
        (
            &[
                "controller.law=pd",
                "controller.target=6",
                "controller.max_current=50",
            ],
            "controller.max_current",
        ),
        (
            &[
                "controller.law=pd",
                "controller.target=6",
                "controller.max_slew=-1",
            ],
            "controller.max_slew",
        ),
        (
            &["controller.law=pd", "controller.target=nan"],
            "controller.target",
        ),
        (
            &[
                "controller.law=pd",
                "controller.target=6",
                "coil[1].current_ramp_s=3",
            ],
            "set by the [controller]",
        ),
    ];
    for (sets, needle) in cases {
        let mut args = vec!["run", "--preset", "separate-baseline"];
        for s in *sets {
            args.extend(["--set", s]);
        }
        args.extend(["--out", "o", "--force"]);
        let (code, _, err) = hoop(&args, d.path());
        assert_eq!(code, 2, "{sets:?}: {err}");
        assert!(err.contains(needle), "{sets:?}: {err}");
    }
    // in Expand too (the seed law without a rate limit or target)
    let (code, _, err) = hoop(
        &["run", "--set", "controller.law=seed", "--out", "e"],
        d.path(),
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("`controller.rate_limit`"), "{err}");
}

#[test]
fn ramp_and_controller_keys_sweep_and_match_the_single_runs() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path();
    std::fs::write(
        p.join("s.toml"),
        r#"base = "separate-baseline"
set = ["controller.law=pd", "controller.target=6.068135391320204", "controller.max_current=110"]
[[axis]]
key = "coil[0].current_ramp_s"
values = [0.0, 40.0]
[[axis]]
key = "controller.kd"
values = [1000.0, 5000.0]
"#,
    )
    .unwrap();
    let (code, _, err) = hoop(&["sweep", "s.toml", "--out", "o", "--jobs", "2"], p);
    assert_eq!(code, 0, "{err}");
    let csv = std::fs::read_to_string(p.join("o/results.csv")).unwrap();
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(
        &head[..3],
        ["run", "coil[0].current_ramp_s", "controller.kd"]
    );
    let k = head.iter().position(|c| *c == "deployment_time_s").unwrap();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 4);
    // run 3: ramp 40 s, kd 5000 A s/m, as one run of the library
    let one = scenario(
        "separate-baseline",
        &[
            "controller.law=pd",
            "controller.target=6.068135391320204",
            "controller.max_current=110",
            "coil[0].current_ramp_s=40",
            "controller.kd=5000",
        ],
    );
    let m = hoop::run::rigid::simulate(&build_rigid(&one, Path::new("<t>")).unwrap()).unwrap();
    let t: f64 = rows[3][k].parse().unwrap();
    assert_eq!(Some(t), m.deployment_time_s);
}

#[test]
fn the_ramp_figure_is_written() {
    let d = tempfile::tempdir().unwrap();
    let (code, out, err) = hoop(&["figures", "--only", "ramp", "--out", "f"], d.path());
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("seed brake"), "{out}");
    let f = d.path().join("f");
    assert!(std::fs::read(f.join("ramp.png"))
        .unwrap()
        .starts_with(b"\x89PNG"));
    assert!(std::fs::read_to_string(f.join("ramp.svg"))
        .unwrap()
        .contains("<text"));
    let csv = std::fs::read_to_string(f.join("ramp.csv")).unwrap();
    // a row per ramp time and per controller
    assert_eq!(csv.lines().count(), 1 + 16 + 2, "{csv}");
}

/// An Expand run of the default scenario with overrides: its summary, timeseries and the time
/// of every accepted step.
fn expand(sets: &[&str]) -> (hoop::run::expand::ExpandSummary, Memory, Vec<f64>) {
    let text = hoop::scenario::Scenario::default().to_toml().unwrap();
    expand_toml(&text, sets)
}

/// An Expand run of the scenario `text` with overrides, as [`expand`].
fn expand_toml(text: &str, sets: &[&str]) -> (hoop::run::expand::ExpandSummary, Memory, Vec<f64>) {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let s = Scenario::from_toml_with(text, Path::new("<t>"), &sets).unwrap();
    let prob = hoop::scenario::build::build_expand(&s, Path::new("<t>")).unwrap();
    let mut mem = Memory::default();
    let mut times = Vec::new();
    let sum = hoop::run::expand::simulate(&prob, &mut mem, |st| times.push(st.t)).unwrap();
    (sum, mem, times)
}

#[test]
fn a_ramped_expand_closes_its_balance_better_than_the_constant_current() {
    let base = [
        "coil.shape=half_fold",
        "coil.nodes=64",
        "solver.t_end=1.5",
        "solver.output_every=0.05",
        "solver.steady_hold=1e9",
    ];
    let (c, _, _) = expand(&base);
    let mut sets = base.to_vec();
    sets.push("coil.current_ramp_s=0.47");
    let (r, mem, times) = expand(&sets);
    assert!(
        r.energy_balance_error_rel < c.energy_balance_error_rel,
        "ramp {} vs constant {}",
        r.energy_balance_error_rel,
        c.energy_balance_error_rel
    );
    assert!(on(&times, 0.47), "no step ends on the ramp's end");
    let i: Vec<f64> = column(&mem, "current_a").collect();
    assert_eq!(i[0], 0.0);
    assert_eq!(*i.last().unwrap(), 9000.0);
    assert!(
        r.final_state.circularity > 0.99,
        "{}",
        r.final_state.circularity
    );
}

#[test]
fn a_ring_under_a_profile_takes_its_field_energy_from_the_supply() {
    // a deployed ring does not move: the supply gives ½ L I², what the field holds
    let (s, mem, times) = expand(&[
        "coil.shape=circle",
        "coil.nodes=32",
        "coil.current_profile=[[0.0, 0.0], [0.13, 60.0], [0.31, -100.0]]",
        "solver.t_end=0.5",
        "solver.output_every=0.05",
        "solver.steady_hold=1e9",
    ]);
    for b in [0.13, 0.31] {
        assert!(on(&times, b), "no step ends at {b} s: {times:?}");
    }
    let wm: Vec<f64> = column(&mem, "magnetic_j").collect();
    let ws: Vec<f64> = column(&mem, "supply_work_j").collect();
    let top = wm.iter().fold(0.0_f64, |a, b| a.max(b.abs()));
    for (m, w) in wm.iter().zip(&ws) {
        assert!((m - w).abs() <= 1e-9 * top, "W_m {m} J, W_s {w} J");
    }
    assert!(
        s.energy_balance_error_rel < 1e-6,
        "{}",
        s.energy_balance_error_rel
    );
    assert_eq!(s.current_final_a, -9000.0);
}

/// `hoop run --set ...` (the default Expand scenario) in `dir` exits 2 with a message holding
/// `needle`; the message.
fn refused(dir: &Path, sets: &[&str], needle: &str) -> String {
    let mut args = vec!["run"];
    for s in sets {
        args.extend(["--set", s]);
    }
    args.extend(["--out", "o", "--force"]);
    let (code, _, err) = hoop(&args, dir);
    assert_eq!(code, 2, "{sets:?}: {err}");
    assert!(err.contains(needle), "{sets:?}: {err}");
    err
}

#[test]
fn expand_profiles_are_refused_where_the_supply_work_is_not_accounted() {
    let d = tempfile::tempdir().unwrap();
    for (sets, needle) in [
        (
            vec!["current_mode=persistent", "coil.current_ramp_s=1"],
            "current_mode = \"constant\"",
        ),
        (
            vec!["coil[0].current_profile=[[0.0, 1.0], [-1.0, 2.0]]"],
            "strictly increasing",
        ),
    ] {
        let err = refused(d.path(), &sets, needle);
        assert!(err.contains("coil[0]"), "{err}");
    }
    // a rigid coil's bad profile names that coil
    std::fs::write(
        d.path().join("m.toml"),
        "[[coil]]\nshape = \"half_fold\"\nnodes = 32\n[[coil]]\ncenter = [0.0, 0.0, 3.0]\n\
         motion = \"fixed\"\ncurrent_ramp_s = -1.0\n",
    )
    .unwrap();
    let (code, _, err) = hoop(&["run", "m.toml", "--out", "m"], d.path());
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("coil[1].current_ramp_s"), "{err}");
}

/// A flexible ring (`nodes` nodes) and a fixed concentric coplanar coil of radius 0.2 m with the
/// same number of nodes, both currents prescribed: by symmetry the forces are radial and equal
/// at every node, so nothing moves.
const HELD_PAIR: &str = r#"
mode = "expand"
[[coil]]
shape = "circle"
nodes = 32
current_profile = [[0.0, 0.0], [0.1, 60.0], [0.3, -100.0]]
[[coil]]
shape = "circle"
radius = 0.2
nodes = 32
motion = "fixed"
turns = 30
current_profile = [[0.0, 50.0], [0.2, -80.0], [0.35, 10.0]]
[solver]
t_end = 0.5
output_every = 0.05
steady_hold = 1e9
"#;

#[test]
fn held_coils_of_a_mixed_system_take_their_field_energy_from_the_supplies() {
    // nothing moves, so the supplies give what the field holds:
    // W_s = W = ½ L I_f² + I_f I_k M at every output
    let (s, mem, times) = expand_toml(HELD_PAIR, &[]);
    for b in [0.1, 0.2, 0.3, 0.35] {
        assert!(on(&times, b), "no step ends at {b} s: {times:?}");
    }
    let wm: Vec<f64> = column(&mem, "magnetic_j").collect();
    let ws: Vec<f64> = column(&mem, "supply_work_j").collect();
    let top = wm.iter().fold(0.0_f64, |a, b| a.max(b.abs()));
    assert!(top > 10.0, "{top}");
    for (m, w) in wm.iter().zip(&ws) {
        assert!((m - w).abs() <= 1e-9 * top, "W_m {m} J, W_s {w} J");
    }
    assert!(
        s.energy_balance_error_rel < 1e-9,
        "{}",
        s.energy_balance_error_rel
    );
    assert_eq!(s.current_final_a, -9000.0);
}

#[test]
fn a_moving_mixed_system_under_profiles_closes_its_balance_at_second_order() {
    // the free ring's current ramps from zero while the peanut opens under it: the balance,
    // supply work included, falls with the step tolerance as the method's order says
    // (local error ∝ tol, global ∝ tol^(2/3)), as the constant-current run's does
    let ramp = "coil[1].current_ramp_s=0.4";
    let err = |tol: &str, sets: &[&str]| {
        let mut v = sets.to_vec();
        v.push(tol);
        expand_toml(
            &common::peanut_under_a_ring(
                64,
                48,
                "[solver]\nt_end = 1.0\noutput_every = 0.05\nsteady_hold = 1e9\n",
            ),
            &v,
        )
        .0
        .energy_balance_error_rel
    };
    let coarse = err("solver.tolerance=2e-6", &[ramp]);
    let fine = err("solver.tolerance=5e-7", &[ramp]);
    eprintln!("balance {coarse:.3e} (tolerance 2e-6), {fine:.3e} (5e-7)");
    // 4^(2/3) = 2.5 expected; a supply share booked wrong would stay put
    assert!(coarse / fine > 2.0, "{coarse:.3e} -> {fine:.3e}");
    assert!(fine < 1e-4, "{fine:.3e}");
    // both currents prescribed
    let both = err(
        "solver.tolerance=2e-6",
        &[ramp, "coil[0].current_profile=[[0.0, 20.0], [0.5, 100.0]]"],
    );
    assert!(both < 1e-4, "{both:.3e}");
}

/// A 48-node half fold with `sets`, interrupted at `cut_s` and resumed, ends on the same last
/// row of timeseries.csv as the uninterrupted run.
fn expand_resumes_as_uninterrupted(sets: &[&str], cut_s: f64) {
    let text = Scenario::default().to_toml().unwrap();
    let sets: Vec<String> = [
        "coil.shape=half_fold",
        "coil.nodes=48",
        "solver.output_every=0.05",
    ]
    .iter()
    .chain(sets)
    .map(|s| s.to_string())
    .collect();
    let s = Scenario::from_toml_with(&text, Path::new("<t>"), &sets).unwrap();
    let (full, _) = common::run_full(&s);
    let part = common::run_interrupted(&s, cut_s);
    common::resume(part.path());
    common::same_last_row(full.path(), part.path(), "timeseries.csv");
}

#[test]
fn a_ramped_expand_run_resumes_as_the_uninterrupted_one() {
    expand_resumes_as_uninterrupted(&["coil.current_ramp_s=0.37", "solver.t_end=0.8"], 0.21);
}

#[test]
fn no_deployment_before_the_profile_ends() {
    // the baseline is steady at 76.6 s; a current that still changes at 250 s holds it back
    let (c, _) = run("separate-baseline", &[]);
    assert!(c.deployment_time_s.unwrap() < 100.0);
    let (p, _) = run(
        "separate-baseline",
        &[
            "coil[1].current_profile=[[0.0, -100.0], [200.0, -100.0], [250.0, -101.0]]",
            "solver.t_end=600",
        ],
    );
    let t = p.deployment_time_s.expect("steady");
    assert!(t >= 250.0, "{t}");
}

/// The half fold at 64 nodes with overrides: summary and timeseries.
fn half_fold(sets: &[&str]) -> (hoop::run::expand::ExpandSummary, Memory) {
    let mut v = vec!["coil.shape=half_fold", "coil.nodes=64"];
    v.extend_from_slice(sets);
    let (s, m, _) = expand(&v);
    (s, m)
}

#[test]
fn the_seed_brake_opens_the_half_fold_gentler_and_sooner() {
    // issue 20 on Expand: the current is switched off (brake 0) while the area opens faster than
    // the circle's per second, sampled at 200 Hz; the opening's kinetic energy, which the damping
    // must take, is what the brake withholds
    let (c, mc) = half_fold(&[]);
    let (b, mb) = half_fold(&[
        "controller.law=seed",
        "controller.rate_limit=1",
        "controller.sample_rate_hz=200",
    ]);
    let vmax = |m: &Memory| column(m, "max_speed_m_s").fold(0.0, f64::max);
    let (vc, vb) = (vmax(&mc), vmax(&mb));
    eprintln!(
        "constant: {vc} m/s, {} Pa, deployed {:?} s, dissipated {} J, balance {:.2e}; \
         brake: {vb} m/s, {} Pa, deployed {:?} s, dissipated {} J, balance {:.2e}",
        c.peak_stress_pa,
        c.deployment_time_s,
        c.final_state.dissipated_j,
        c.energy_balance_error_rel,
        b.peak_stress_pa,
        b.deployment_time_s,
        b.final_state.dissipated_j,
        b.energy_balance_error_rel
    );
    assert_eq!(b.controller, Some("seed"));
    assert!(vb < 0.75 * vc, "{vb} vs {vc} m/s");
    assert!(b.peak_stress_pa < 0.75 * c.peak_stress_pa);
    assert!(b.deployment_time_s.unwrap() < c.deployment_time_s.unwrap());
    assert!(b.final_state.circularity > 0.99);
    // the supply's jumps booked: the balance as the integrator's order allows
    assert!(
        b.energy_balance_error_rel < 1e-3,
        "{}",
        b.energy_balance_error_rel
    );
    // the current is the nominal 90 × 100 A or off
    let cur: Vec<f64> = column(&mb, "current_a").collect();
    assert!(cur.iter().all(|&i| i == 9000.0 || i == 0.0), "{cur:?}");
    assert!(cur.contains(&0.0));
}

#[test]
fn the_expand_pd_controller_keeps_its_current_and_slew_limits() {
    // PD on the opening towards the circle: more current while it lags, less while it opens
    // fast, within 120 A per turn and 2000 A/s per turn (× 90 turns)
    let (s, m) = half_fold(&[
        "controller.law=pd",
        "controller.target=1.0",
        "controller.kp=20",
        "controller.kd=30",
        "controller.max_current=120",
        "controller.max_slew=2000",
        "controller.sample_rate_hz=100",
        "solver.t_end=2",
        "solver.steady_hold=1e9",
        "solver.output_every=0.01",
    ]);
    assert_eq!(s.controller, Some("pd"));
    let t: Vec<f64> = column(&m, "t").collect();
    let cur: Vec<f64> = column(&m, "current_a").collect();
    let top = cur.iter().fold(0.0_f64, |a, b| a.max(b.abs()));
    assert!(top <= 90.0 * 120.0 * (1.0 + 1e-12), "{top}");
    assert!(top > 9000.0, "never above the nominal current: {top}");
    for k in 1..t.len() {
        let rate = (cur[k] - cur[k - 1]).abs() / (t[k] - t[k - 1]);
        assert!(
            rate <= 90.0 * 2000.0 * (1.0 + 1e-9),
            "{rate} A/s at {} s",
            t[k]
        );
    }
    assert!(
        s.energy_balance_error_rel < 1e-3,
        "{}",
        s.energy_balance_error_rel
    );
}

#[test]
fn a_controlled_expand_run_resumes_as_the_uninterrupted_one() {
    expand_resumes_as_uninterrupted(
        &[
            "controller.law=seed",
            "controller.rate_limit=1",
            "controller.sample_rate_hz=200",
            "solver.t_end=0.6",
        ],
        0.23,
    );
}

#[test]
fn expand_controller_settings_are_refused_naming_the_key() {
    let d = tempfile::tempdir().unwrap();
    for (sets, needle) in [
        (
            vec![
                "controller.law=seed",
                "controller.rate_limit=1",
                "controller.coil=1",
            ],
            "controller.coil",
        ),
        (
            vec![
                "controller.law=seed",
                "controller.rate_limit=1",
                "coil.current_ramp_s=1",
            ],
            "coil[0].current_ramp_s",
        ),
        (
            vec![
                "controller.law=seed",
                "controller.rate_limit=1",
                "current_mode=persistent",
            ],
            "controller.law",
        ),
        (
            vec!["controller.law=pd", "controller.kp=1"],
            "controller.target",
        ),
    ] {
        refused(d.path(), &sets, needle);
    }
    // with a rigid coil beside the flexible one
    std::fs::write(
        d.path().join("m.toml"),
        "[[coil]]\nshape = \"half_fold\"\nnodes = 32\n[[coil]]\ncenter = [0.0, 0.0, 3.0]\n\
         motion = \"fixed\"\n[controller]\nlaw = \"seed\"\nrate_limit = 1.0\n",
    )
    .unwrap();
    let (code, _, err) = hoop(&["run", "m.toml", "--out", "m"], d.path());
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("controller.law"), "{err}");
}
