//! The rigid modes through the command line and the run driver: presets, `--set`, outputs,
//! resume after an interruption, and bad input.
mod common;
use common::hoop;
use hoop::run::{run, Status};
use hoop::scenario::presets::preset;
use hoop::scenario::Scenario;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn presets_run_from_the_command_line_with_overrides() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path();
    let (code, out, err) = hoop(
        &[
            "run",
            "--preset",
            "separate-baseline",
            "--set",
            "solver.t_end=60",
            "--set",
            "tethers.stiffness=0.2",
            "--out",
            "sep",
        ],
        p,
    );
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("separation"), "{out}");
    let s = summary(&p.join("sep"));
    assert_eq!(s["mode"], "separate");
    assert_eq!(s["status"], "finished");
    assert_eq!(s["t_end_s"].as_f64().unwrap(), 60.0);
    for k in ["separation_m", "tether_tension_n"] {
        assert!(!s["final"][k].is_null(), "final.{k}: {s}");
    }
    assert!(s["peak"]["separation_m"].as_f64().unwrap() > 5.0);
    let csv = std::fs::read_to_string(p.join("sep/timeseries.csv")).unwrap();
    let head = csv.lines().next().unwrap();
    // no hinge in separate mode: no hinge column (and no NaN anywhere)
    assert!(
        head.starts_with("t,separation_m,steady_speed_seed"),
        "{head}"
    );
    assert!(!csv.contains("NaN"), "a NaN in timeseries.csv");
    assert!(head.contains("tether_tension_2_n") && head.contains("dissipated_j"));
    let rows = csv.lines().count() - 1;
    assert_eq!(rows, 61, "one row per second");
    // positions.npy: frames × 34 nodes × 3
    let npy = std::fs::read(p.join("sep/positions.npy")).unwrap();
    let hl = u16::from_le_bytes([npy[8], npy[9]]) as usize;
    let h = std::str::from_utf8(&npy[10..10 + hl]).unwrap();
    assert!(h.contains(&format!("({rows}, 34, 3)")), "{h}");
    assert!(std::fs::read_to_string(p.join("sep/coils.pvd"))
        .unwrap()
        .contains("frame_00060.vtp"));

    let (code, out, err) = hoop(
        &[
            "run",
            "--preset",
            "unfold-baseline",
            "--set",
            "solver.t_end=30",
            "--set",
            "force_law=dipole",
            "--out",
            "unf",
        ],
        p,
    );
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("hinge angle"), "{out}");
    let s = summary(&p.join("unf"));
    assert_eq!(s["force_law"], "dipole");
    let a = s["final"]["hinge_angle_deg"].as_f64().unwrap();
    assert!(a > 45.0 && a < 50.0, "{a}");
    // hoop force sees the hinge geometry of the preset
    let (code, out, err) = hoop(&["force", "--preset", "unfold-baseline", "--json"], p);
    assert_eq!(code, 0, "{err}");
    let f: serde_json::Value = serde_json::from_str(&out).unwrap();
    let fz = f["coils"][1]["force"][2].as_f64().unwrap();
    assert!(fz.abs() > 1e-3, "repulsion along the centre line: {fz}");
}

#[test]
fn an_interrupted_rigid_run_resumes_to_the_same_result() {
    let path = Path::new("<t>");
    let sets = vec![
        "solver.t_end=120".to_string(),
        "solver.steady_hold=1e9".to_string(),
    ];
    let scen = Scenario::from_toml_with(preset("separate-baseline").unwrap(), path, &sets).unwrap();
    let never = AtomicBool::new(false);
    let d = tempfile::tempdir().unwrap();
    let whole = run(&scen, path, &d.path().join("a"), false, &never, |_, _| {}).unwrap();
    let stop = AtomicBool::new(false);
    let dir = d.path().join("b");
    let first = run(&scen, path, &dir, false, &stop, |t, _| {
        if t > 50.0 {
            stop.store(true, Ordering::Relaxed);
        }
    })
    .unwrap();
    assert_eq!(first.status, Status::Interrupted);
    assert_eq!(first.json()["status"], "interrupted");
    let (saved, sp) = hoop::run::checkpoint::saved_scenario(&dir).unwrap();
    let second = run(&saved, &sp, &dir, true, &never, |_, _| {}).unwrap();
    assert_eq!(second.status, Status::Finished);
    let a = whole.json()["final"]["separation_m"].as_f64().unwrap();
    let b = second.json()["final"]["separation_m"].as_f64().unwrap();
    assert!((a - b).abs() < 1e-9 * a, "{a} vs {b}");
    let rows = std::fs::read_to_string(dir.join("timeseries.csv"))
        .unwrap()
        .lines()
        .count();
    assert_eq!(rows, 122, "header + 121 rows, none lost or doubled");
}

#[test]
fn bad_rigid_input_is_refused_with_the_key() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path();
    let sep = preset("separate-baseline").unwrap();
    let unf = preset("unfold-baseline").unwrap();
    let cases: Vec<(String, &str)> = vec![
        (format!("{sep}\n[hinge]\narm = 1.0\n"), "`hinge`"),
        (
            sep.replace("length = 6.0", "length = -6.0"),
            "tethers.length",
        ),
        (
            sep.replace("damping_model = \"dashpot\"", "damping_model = \"viscous\""),
            "tethers.damping_model",
        ),
        (sep.replace("count = 3", "count = 0"), "tethers.count"),
        (
            sep.replacen("mass = 10.2", "mass = -1.0", 1),
            "coil[0].mass",
        ),
        (
            sep.replacen("motion = \"axial\"\n", "motion = \"spin\"\n", 1),
            "coil[0].motion",
        ),
        (
            unf.replace("start = \"symmetric\"", "start = \"sideways\""),
            "hinge.start",
        ),
        (
            unf.replace("initial_angle_deg = 45.0", "initial_angle_deg = 0.0"),
            "hinge.initial_angle_deg",
        ),
        (
            unf.replacen("mass = 0.1", "mass = 0.1\ncenter = [1.0, 0.0, 0.0]", 1),
            "coil[0].center",
        ),
        (
            sep.replace("center = [0.0, 0.0, 5.0]", "center = [0.0, 0.0, 0.001]"),
            "overlap",
        ),
    ];
    for (i, (text, needle)) in cases.iter().enumerate() {
        let f = format!("r{i}.toml");
        std::fs::write(p.join(&f), text).unwrap();
        let (code, _, err) = hoop(&["run", &f, "--out", "o"], p);
        assert_eq!(code, 2, "case {i}: exit {code}: {err}");
        assert!(err.contains(needle), "case {i}: `{needle}` not in: {err}");
        assert!(err.contains(&f), "case {i}: file not named: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    for (args, needle) in [
        (vec!["run", "--preset", "tethered"], "unknown preset"),
        (
            vec![
                "run",
                "--preset",
                "separate-baseline",
                "--set",
                "tethers.stiffnes=1",
            ],
            "stiffnes",
        ),
        (
            vec![
                "run",
                "--preset",
                "separate-baseline",
                "--set",
                "solver.t_end",
            ],
            "--set solver.t_end",
        ),
        (
            vec![
                "run",
                "--preset",
                "separate-baseline",
                "--set",
                "coil[5].current=1",
            ],
            "coil[5]",
        ),
        (
            vec![
                "force",
                "--preset",
                "unfold-baseline",
                "--set",
                "force_law=[1,",
            ],
            "force_law",
        ),
    ] {
        let (code, _, err) = hoop(&args, p);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: `{needle}` not in: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}

#[test]
fn seed_damping_formula_is_a_dashpot_of_b_over_root_3_for_coaxial_motion() {
    // PHYSICS.md §4: −b |V| [sign(V)/√3 · P̂] P̂ = −(b/√3) V for V along the tether
    let path = Path::new("<t>");
    let go = |extra: &[&str]| {
        let mut sets = vec!["solver.t_end=150".to_string()];
        sets.extend(extra.iter().map(|s| s.to_string()));
        let s =
            Scenario::from_toml_with(preset("separate-baseline").unwrap(), path, &sets).unwrap();
        hoop::run::rigid::simulate(&hoop::scenario::build::build_rigid(&s, path).unwrap()).unwrap()
    };
    let b = 2.0 / 3.0;
    let seed = go(&["tethers.damping_model=seed"]);
    let dash = go(&[&format!("tethers.damping={}", b / 3f64.sqrt())]);
    let full = go(&[]);
    // the solver holds sign(V) over a step and refreshes it between steps, so across each
    // turning point one step damps with the old sign: a force error below b|V| ≈ b h |a|
    // for one step h, a displacement of ~1e-6 m at these h ≈ 0.5 s and |a| ≈ 1e-2 m/s²
    assert!(
        (seed.peak.separation_m - dash.peak.separation_m).abs() < 1e-4,
        "{} vs {}",
        seed.peak.separation_m,
        dash.peak.separation_m
    );
    assert!((seed.final_state.separation_m - dash.final_state.separation_m).abs() < 1e-6);
    // and less damping than the physical dashpot: a larger overshoot
    assert!(seed.peak.separation_m > full.peak.separation_m + 1e-3);
}

#[test]
fn asymmetric_start_settles_at_the_symmetric_equilibrium() {
    // one panel held (on the bus), the other free: same statics, same equilibrium angle
    let path = Path::new("<t>");
    let go = |start: &str| {
        let sets = vec![
            format!("hinge.start={start}"),
            "solver.t_end=1200".to_string(),
            "solver.steady_hold=1e9".to_string(),
        ];
        let s = Scenario::from_toml_with(preset("unfold-baseline").unwrap(), path, &sets).unwrap();
        hoop::run::rigid::simulate(&hoop::scenario::build::build_rigid(&s, path).unwrap()).unwrap()
    };
    let (a, b) = (go("symmetric"), go("asymmetric"));
    let (ea, eb) = (
        a.final_state.hinge_angle_deg.unwrap(),
        b.final_state.hinge_angle_deg.unwrap(),
    );
    assert!((ea - eb).abs() < 1e-4, "{ea} vs {eb}");
}

#[test]
fn params_prints_the_seed_groups() {
    let d = tempfile::tempdir().unwrap();
    let (code, out, err) = hoop(&["params", "--preset", "unfold-baseline"], d.path());
    assert_eq!(code, 0, "{err}");
    // xi = μ0 I² T² R / (4π I_hinge), I_hinge = 0.1 (0.5²/2 + 10²) + 10 · 20²/3
    let i_h = 0.1 * (0.125 + 100.0) + 10.0 * 400.0 / 3.0;
    let xi = 1e-7 * 9000.0f64.powi(2) * 0.5 / i_h;
    let line = out
        .lines()
        .find(|l| l.trim_start().starts_with("xi "))
        .unwrap();
    let v: f64 = line
        .split_whitespace()
        .rev()
        .nth(3)
        .unwrap()
        .parse()
        .unwrap();
    assert!((v / xi - 1.0).abs() < 1e-6, "{line} vs {xi}");
    let (code, out, _) = hoop(&["params", "--set", "tethers.stiffness=0.2"], d.path());
    assert_eq!(code, 0);
    assert!(out.contains("1.960784e-2"), "k* = 0.2 / 10.2: {out}");
}
