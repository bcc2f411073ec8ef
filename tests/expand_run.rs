//! `hoop run` (Expand): outputs open in the usual tools, an interrupted run keeps its frames and
//! resumes to the same result as an uninterrupted one, a run that diverges stops with its
//! frames and says why, a folded peanut opens into a circle of radius L/2π and reaches steady
//! state, and bad input is refused with exit code 2.
mod common;
use common::{hoop, same_last_row};
use hoop::run::run;
use hoop::scenario::{CoilSpec, Scenario};
use std::path::Path;
use std::sync::atomic::AtomicBool;

fn peanut(nodes: usize, t_end: f64) -> Scenario {
    let mut s = Scenario {
        coil: vec![CoilSpec {
            shape: Some("peanut".parse().unwrap()),
            nodes,
            ..CoilSpec::default()
        }],
        ..Scenario::default()
    };
    s.solver.t_end = Some(t_end);
    s.solver.output_every = Some(0.05);
    s
}

#[test]
fn interrupted_run_keeps_frames_and_resumes_to_the_same_state() {
    let s = peanut(48, 0.3);
    let (full, a) = common::run_full(&s);
    let part = common::run_interrupted(&s, 0.12);
    let sum: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(part.path().join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(sum["status"], "interrupted");
    let frames = sum["frames"].as_u64().unwrap();
    assert!(frames >= 3);
    assert!(part
        .path()
        .join(format!("frame_{:05}.vtp", frames - 1))
        .exists());
    // resume from the checkpoint
    common::resume(part.path());
    same_last_row(full.path(), part.path(), "timeseries.csv");
    // positions.npy: (frames, nodes, 3) float64
    let npy = std::fs::read(part.path().join("positions.npy")).unwrap();
    let hl = u16::from_le_bytes([npy[8], npy[9]]) as usize;
    let header = std::str::from_utf8(&npy[10..10 + hl]).unwrap();
    let nf = a.json()["frames"].as_u64().unwrap();
    assert!(header.contains(&format!("({nf}, 48, 3)")), "{header}");
    assert_eq!(npy.len(), 10 + hl + nf as usize * 48 * 3 * 8);
    let pvd = std::fs::read_to_string(part.path().join("coil.pvd")).unwrap();
    assert_eq!(pvd.matches("<DataSet").count() as u64, nf);
}

#[test]
fn a_run_into_contact_stops_as_diverged_and_keeps_its_frames() {
    // the half fold opens into a circle of radius 0.5 m in the plane x ≈ 0.31 m, through a
    // fixed ring of radius 0.45 m in that plane: the wires meet (contact between coils is not
    // modelled), measured at t = 0.051 s with 3 frames written
    let d = tempfile::tempdir().unwrap();
    let f = d.path().join("div.toml");
    std::fs::write(
        &f,
        "[[coil]]\nnodes = 64\n[[coil]]\nradius = 0.45\ncenter = [0.31, 0.0, 0.0]\n\
         normal = [1.0, 0.0, 0.0]\nmotion = \"fixed\"\nnodes = 64\n[solver]\nt_end = 3.0\n",
    )
    .unwrap();
    let (code, _, err) = hoop(&["run", "div.toml", "--out", "o"], d.path());
    assert_eq!(code, 3, "{err}");
    assert!(
        err.contains("diverged at t =") && err.contains("closer than"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    let o = d.path().join("o");
    let sum: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(o.join("summary.json")).unwrap()).unwrap();
    assert_eq!(sum["status"], "diverged", "{sum}");
    assert_eq!(sum["steady"], false);
    assert!(sum["message"].as_str().unwrap().contains("closer than"));
    let frames = sum["frames"].as_u64().unwrap();
    assert!(frames >= 1, "{sum}");
    assert!(o.join(format!("frame_{:05}.vtp", frames - 1)).exists());
    let rows = std::fs::read_to_string(o.join("timeseries.csv")).unwrap();
    assert_eq!(rows.lines().count() as u64, frames + 1);
}

#[test]
fn peanut_opens_into_a_circle_and_settles() {
    let mut s = peanut(64, 6.0);
    s.solver.output_every = Some(0.1);
    let d = tempfile::tempdir().unwrap();
    let never = AtomicBool::new(false);
    let o = run(&s, Path::new("<t>"), d.path(), false, &never, |_, _| {}).unwrap();
    let f = &o.json()["final"];
    let circ = f["circularity"].as_f64().unwrap();
    // a regular 64-gon has circularity (pi/N) cot(pi/N) = 0.999197
    assert!(circ > 0.999, "circularity {circ}");
    let r = f["radius_m"].as_f64().unwrap();
    let l_over_2pi = std::f64::consts::PI / (2.0 * std::f64::consts::PI);
    assert!((r / l_over_2pi - 1.0).abs() < 5e-3, "radius {r}");
    assert_eq!(o.json()["steady"], true, "{}", o.json());
    let td = o.json()["deployment_time_s"].as_f64().unwrap();
    assert!(td > 0.1 && td < 6.0, "{td}");
    let tension = f["tension_mean_n"].as_f64().unwrap();
    let exact = hoop::magnetics::exact::ring_hoop_tension(0.5, 0.002, 9000.0);
    assert!((tension / exact - 1.0).abs() < 0.01, "{tension} vs {exact}");
}

#[test]
fn bad_run_input_is_refused() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path();
    let cases = [
        (
            "[[coil]]\nlinear_density = -1.0\n",
            "coil[0].linear_density",
        ),
        ("[[coil]]\nlinear_density = 0.0\n", "coil[0].linear_density"),
        ("[[coil]]\nradius = 0.0\n", "coil[0].radius"),
        ("[[coil]]\nturns = -3\n", "coil[0].turns"),
        ("[[coil]]\ndamping = -0.1\n", "coil[0].damping"),
        ("[[coil]]\nnatural_radius = 0.0\n", "coil[0].natural_radius"),
        ("[[coil]]\nfold_gap = -0.01\n", "coil[0].fold_gap"),
        ("[solver]\nt_end = -1.0\n", "solver.t_end"),
        ("[solver]\ntolerance = 2.0\n", "solver.tolerance"),
        ("[solver]\noutput_every = 0.0\n", "solver.output_every"),
        ("[solver]\nt_ned = 1.0\n", "t_ned"),
        ("current_mode = \"pulsed\"\n", "pulsed"),
        ("mode = \"separate\"\n", "at least 2 [[coil]]"),
        // mixed systems: a second coil is rigid (free, axial or fixed), at constant current,
        // apart
        (
            "[[coil]]\n[[coil]]\ncenter = [0.0, 0.0, 0.5]\nmotion = \"hinged\"\n",
            "coil[1].motion",
        ),
        (
            "current_mode = \"persistent\"\n[[coil]]\n[[coil]]\ncenter = [0.0, 0.0, 0.5]\n",
            "current_mode",
        ),
        (
            "[[coil]]\nshape = \"circle\"\n[[coil]]\ncenter = [0.0, 0.0, 0.003]\n",
            "closer than",
        ),
    ];
    for (i, (text, needle)) in cases.iter().enumerate() {
        let f = format!("c{i}.toml");
        std::fs::write(p.join(&f), text).unwrap();
        let (code, _, err) = hoop(&["run", &f, "--out", "o"], p);
        assert_eq!(code, 2, "{text}: exit {code}: {err}");
        assert!(err.contains(needle), "{text}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    // a mesh whose header length does not match its nodes
    std::fs::write(
        p.join("m.txt"),
        "# length_m: 5.0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n",
    )
    .unwrap();
    std::fs::write(p.join("m.toml"), "[[coil]]\nmesh = \"m.txt\"\n").unwrap();
    let (code, _, err) = hoop(&["run", "m.toml", "--out", "o"], p);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("m.txt") && err.contains("length"), "{err}");
}

#[test]
fn a_checkpoint_of_an_older_format_or_another_kind_is_refused() {
    // the checkpoint of an older hoop (no `format`) or of a rigid run: a clear refusal, exit 2
    let s = peanut(32, 0.2);
    let part = common::run_interrupted(&s, 0.05);
    let ck = part.path().join("checkpoint.json");
    let good = std::fs::read_to_string(&ck).unwrap();
    let dir = part.path().to_str().unwrap();
    for (edit, needle) in [
        ("format", "older hoop"),
        ("kind", "of a `` run, not of a `expand` run"),
    ] {
        let mut v: serde_json::Value = serde_json::from_str(&good).unwrap();
        v.as_object_mut().unwrap().remove(edit);
        std::fs::write(&ck, v.to_string()).unwrap();
        let (code, _, err) = common::hoop(&["run", "--resume", dir], part.path());
        assert_eq!(code, 2, "{edit}: exit {code}: {err}");
        assert!(
            err.contains("checkpoint.json") && err.contains(needle),
            "{edit}: {err}"
        );
        assert!(!err.contains("panicked"), "{err}");
    }
}
