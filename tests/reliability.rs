//! Run folders that cannot lie (issue 17): a finished run stays as it is unless extended, an
//! edited checkpoint or scenario is refused, `--resume` takes no `--out`, files appended past
//! the checkpoint are cut back on resume, a folder holding another scenario's run is refused
//! (replaced with `--force`), two runs cannot write one folder, SIGTERM stops a run as Ctrl-C
//! does.
mod common;
use common::hoop;
use std::path::Path;

/// A short Expand run: a 16-node peanut for 0.1 s, outputs every 0.02 s.
const PEANUT: &str = "[[coil]]\nshape = \"peanut\"\nnodes = 16\n\
                      [solver]\nt_end = 0.1\noutput_every = 0.02\n";

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&read(&dir.join("summary.json"))).expect("summary.json")
}

fn setup(text: &str) -> tempfile::TempDir {
    let d = tempfile::tempdir().expect("temp dir");
    std::fs::write(d.path().join("s.toml"), text).expect("write");
    d
}

#[test]
fn a_finished_run_stays_as_it_is_unless_extended() {
    let d = setup(PEANUT);
    let p = d.path();
    let (code, _, err) = hoop(&["run", "s.toml", "--out", "o"], p);
    assert_eq!(code, 0, "{err}");
    let before = read(&p.join("o/timeseries.csv"));
    let frames = summary(&p.join("o"))["frames"].as_u64().expect("frames");
    // resumed: nothing run or written, said so, exit 0
    let (code, _, err) = hoop(&["run", "--resume", "o"], p);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("had finished"), "{err}");
    assert_eq!(read(&p.join("o/timeseries.csv")), before);
    assert_eq!(summary(&p.join("o"))["frames"].as_u64(), Some(frames));
    // extended on request: later end time, more rows and frames
    let (code, _, err) = hoop(&["run", "--resume", "o", "--t-end", "0.16"], p);
    assert_eq!(code, 0, "{err}");
    let s = summary(&p.join("o"));
    assert!(
        (s["t_end_s"].as_f64().expect("t_end_s") - 0.16).abs() < 1e-12,
        "{s}"
    );
    assert!(s["frames"].as_u64().expect("frames") > frames);
    let after = read(&p.join("o/timeseries.csv"));
    assert!(after.starts_with(&before) && after.len() > before.len());
    // --t-end needs --resume; --resume takes no --out
    let (code, _, err) = hoop(&["run", "s.toml", "--t-end", "1"], p);
    assert_ne!(code, 0, "{err}");
    let (code, _, err) = hoop(&["run", "--resume", "o", "--out", "other"], p);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--out"), "{err}");
    assert!(!p.join("other").exists());
}

#[test]
fn an_edited_checkpoint_or_scenario_is_refused() {
    let d = setup(PEANUT);
    let p = d.path();
    // an interrupted run, stopped at 0.05 s
    let s = hoop::scenario::Scenario::read(&p.join("s.toml")).expect("scenario");
    let part = common::run_interrupted(&s, 0.05);
    let dir = part.path();
    let ck = dir.join("checkpoint.json");
    let good = read(&ck);
    // one digit of the state changed
    let i = good.find("\"state\"").expect("state") + 40;
    let pos = good[i..]
        .find(|c: char| c.is_ascii_digit() && c != '0')
        .expect("digit")
        + i;
    let mut bad = good.clone().into_bytes();
    bad[pos] = if bad[pos] == b'9' { b'8' } else { bad[pos] + 1 };
    std::fs::write(&ck, &bad).expect("write");
    let (code, _, err) = hoop(&["run", "--resume", dir.to_str().expect("utf-8")], p);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("checkpoint.json") && err.contains("changed"),
        "{err}"
    );
    std::fs::write(&ck, &good).expect("write");
    // the saved scenario's current changed
    let sp = dir.join("scenario.toml");
    let text = read(&sp);
    let edited: String = text
        .lines()
        .map(|l| {
            if l.starts_with("current = ") {
                "current = 77.0\n".to_string()
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    assert_ne!(edited, text);
    std::fs::write(&sp, &edited).expect("write");
    let (code, _, err) = hoop(&["run", "--resume", dir.to_str().expect("utf-8")], p);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("scenario.toml") && err.contains("changed"),
        "{err}"
    );
    // restored: resumes
    std::fs::write(&sp, &text).expect("write");
    let (code, _, err) = hoop(&["run", "--resume", dir.to_str().expect("utf-8")], p);
    assert_eq!(code, 0, "{err}");
}

#[test]
fn rows_written_past_the_checkpoint_are_cut_back_on_resume() {
    let s = hoop::scenario::Scenario::from_toml(PEANUT, Path::new("<t>")).expect("scenario");
    let (full, _) = common::run_full(&s);
    let part = common::run_interrupted(&s, 0.05);
    // as after a failed write: a row in the CSV the checkpoint does not know
    let ts = part.path().join("timeseries.csv");
    let text = read(&ts);
    let last = text.lines().last().expect("a row").to_string();
    std::fs::write(&ts, format!("{text}{last}\n")).expect("write");
    common::resume(part.path());
    common::same_last_row(full.path(), part.path(), "timeseries.csv");
}

#[test]
fn a_folder_holding_another_run_is_refused_and_replaced_with_force() {
    let d = setup(PEANUT);
    let p = d.path();
    let (code, _, err) = hoop(&["run", "s.toml", "--out", "o"], p);
    assert_eq!(code, 0, "{err}");
    // the same scenario again replaces its own run
    let (code, _, err) = hoop(&["run", "s.toml", "--out", "o"], p);
    assert_eq!(code, 0, "{err}");
    // another scenario is refused, its files untouched
    let before = read(&p.join("o/summary.json"));
    let (code, _, err) = hoop(
        &["run", "s.toml", "--out", "o", "--set", "solver.t_end=0.04"],
        p,
    );
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("another scenario") && err.contains("--force"),
        "{err}"
    );
    assert_eq!(read(&p.join("o/summary.json")), before);
    // --force removes the old files first: no stale frames
    let (code, _, err) = hoop(
        &[
            "run",
            "s.toml",
            "--out",
            "o",
            "--set",
            "solver.t_end=0.04",
            "--force",
        ],
        p,
    );
    assert_eq!(code, 0, "{err}");
    let frames = summary(&p.join("o"))["frames"].as_u64().expect("frames");
    let vtp = std::fs::read_dir(p.join("o"))
        .expect("folder")
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().ends_with(".vtp"))
        .count() as u64;
    assert_eq!(vtp, frames);
    // a sweep folder is not a run folder
    std::fs::create_dir_all(p.join("sw")).expect("mkdir");
    std::fs::write(p.join("sw/sweep.json"), "{}").expect("write");
    let (code, _, err) = hoop(&["run", "s.toml", "--out", "sw"], p);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("sweep"), "{err}");
}

/// `hoop run s.toml --out o` in `p`, in the background, once its timeseries.csv has `rows`
/// lines.
#[cfg(unix)]
fn run_until_rows(p: &std::path::Path, rows: usize) -> std::process::Child {
    use std::process::{Command, Stdio};
    let child = Command::new(env!("CARGO_BIN_EXE_hoop"))
        .args(["run", "s.toml", "--out", "o"])
        .current_dir(p)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("spawn hoop");
    let ts = p.join("o/timeseries.csv");
    let t0 = std::time::Instant::now();
    while std::fs::read_to_string(&ts).map_or(0, |t| t.lines().count()) < rows {
        assert!(t0.elapsed().as_secs() < 120, "no output");
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    child
}

#[cfg(unix)]
#[test]
fn sigterm_stops_a_run_as_ctrl_c_does_and_a_busy_folder_is_refused() {
    let d = setup(
        "[[coil]]\nshape = \"peanut\"\nnodes = 64\n[solver]\nt_end = 50.0\noutput_every = 0.05\n",
    );
    let p = d.path();
    let mut child = run_until_rows(p, 4);
    // a second run into the busy folder is refused
    let (code, _, err) = hoop(&["run", "s.toml", "--out", "o"], p);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("in use"), "{err}");
    let s = signal_and_stop(p, &mut child, "kill -TERM {pid}");
    assert!(s["frames"].as_u64().expect("frames") >= 2, "{s}");
}

#[cfg(unix)]
#[test]
fn a_stop_signal_delivered_twice_at_once_still_stops_cleanly() {
    // GNU `timeout` (without --foreground) signals the command and then its own process group,
    // which holds the command: the run can see the same stop twice. A second signal 20 ms after
    // the first, while a step of a 4096-node run is still going (about 0.1 s each), must not
    // be taken for "exit at once": the run stops as interrupted with its summary (before this
    // test it exited 130 with none)
    let d = setup(
        "[[coil]]\nshape = \"half_fold\"\nnodes = 4096\n[solver]\nt_end = 50.0\noutput_every = 0.05\n",
    );
    let p = d.path();
    let mut child = run_until_rows(p, 2);
    std::thread::sleep(std::time::Duration::from_millis(500));
    signal_and_stop(
        p,
        &mut child,
        "kill -INT {pid}; sleep 0.02; kill -INT {pid}",
    );
}

/// Signal the run `child` in `p` by the shell command `script` (`{pid}` its process id): it
/// must exit 130 as interrupted, its lock gone; its summary.
#[cfg(unix)]
fn signal_and_stop(
    p: &std::path::Path,
    child: &mut std::process::Child,
    script: &str,
) -> serde_json::Value {
    let script = script.replace("{pid}", &child.id().to_string());
    let k = std::process::Command::new("sh")
        .args(["-c", &script])
        .status()
        .expect("kill");
    assert!(k.success());
    let status = child.wait().expect("wait");
    assert_eq!(status.code(), Some(130));
    let s = summary(&p.join("o"));
    assert_eq!(s["status"], "interrupted", "{s}");
    assert!(!p.join("o/.hoop.lock").exists());
    s
}

/// The nodes of a circle of radius 0.5 m in the z = 0 plane, one per line, after `header`.
fn circle_mesh(header: &str, n: usize) -> String {
    let mut t = header.to_string();
    for i in 0..n {
        let a = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
        t += &format!("{} {} 0\n", 0.5 * a.cos(), 0.5 * a.sin());
    }
    t
}

#[test]
fn a_coil_with_little_or_no_current_is_a_mechanical_problem() {
    // the half fold relaxes under its bending stiffness alone: no NaN, no false blow-up, an
    // energy balance at the level of the step tolerance (the warning level is 1e-2)
    let d = setup("");
    for current in ["0", "1e-3", "1"] {
        let out = format!("c{current}");
        let (code, _, err) = hoop(
            &[
                "run",
                "--out",
                &out,
                "--set",
                &format!("coil.current={current}"),
                "--set",
                "solver.t_end=0.5",
            ],
            d.path(),
        );
        assert_eq!(code, 0, "current {current}: {err}");
        let s = summary(&d.path().join(&out));
        assert_eq!(s["status"], "finished", "{s}");
        let bal = s["energy_balance_error_rel"].as_f64().expect("balance");
        assert!(bal < 1e-2, "current {current}: balance {bal}");
    }
}

#[test]
fn a_steady_window_shorter_than_the_outputs_is_refused() {
    let d = setup("");
    let (code, _, err) = hoop(&["run", "--set", "solver.steady_hold=0.01"], d.path());
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("steady_hold") && err.contains("output_every"),
        "{err}"
    );
    let (code, _, err) = hoop(&["run", "--set", "solver.steady_hold=0"], d.path());
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("steady_hold") && err.contains("positive"),
        "{err}"
    );
    let (code, _, err) = hoop(
        &[
            "run",
            "--preset",
            "separate-baseline",
            "--set",
            "solver.steady_hold=0",
        ],
        d.path(),
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("steady_hold"), "{err}");
}

#[test]
fn a_wire_that_does_not_fit_its_coil_is_refused_in_every_command() {
    let d = setup("");
    let p = d.path();
    std::fs::write(p.join("big.txt"), circle_mesh("# wire_radius_m: 5\n", 64)).expect("write");
    std::fs::write(p.join("m.toml"), "[[coil]]\nmesh = \"big.txt\"\n").expect("write");
    for args in [
        vec!["run", "--set", "coil.wire_radius=0.6"],
        vec!["force", "--set", "coil.wire_radius=0.6"],
        vec!["force", "big.txt"],
        vec!["run", "m.toml"],
        vec![
            "run",
            "--preset",
            "separate-baseline",
            "--set",
            "coil.wire_radius=0.6",
        ],
    ] {
        let (code, _, err) = hoop(&args, p);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains("does not fit"), "{args:?}: {err}");
        assert!(err.contains("wire_radius"), "{args:?}: {err}");
    }
}

#[test]
fn overlapping_coils_are_refused_in_every_command() {
    let d = setup("");
    let p = d.path();
    let two = "[[coil]]\nshape = \"circle\"\n[[coil]]\nshape = \"circle\"\n";
    std::fs::write(p.join("two.toml"), two).expect("write");
    let (code, _, err) = hoop(&["force", "two.toml"], p);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("overlap"), "{err}");
    // coplanar circles crossing each other, in free flight and in Separate
    for mode in ["free", "separate"] {
        let text = format!(
            "mode = \"{mode}\"\n[[coil]]\nshape = \"circle\"\n[[coil]]\nshape = \"circle\"\n\
             center = [0.5, 0.0, 0.0]\n"
        );
        std::fs::write(p.join("x.toml"), text).expect("write");
        let (code, _, err) = hoop(&["run", "x.toml", "--out", mode], p);
        assert_eq!(code, 2, "{mode}: {err}");
        assert!(err.contains("overlap"), "{mode}: {err}");
        let (code, _, err) = hoop(&["force", "x.toml"], p);
        assert_eq!(code, 2, "{mode}: {err}");
        assert!(err.contains("overlap"), "{mode}: {err}");
    }
}

#[test]
fn a_mesh_coil_follows_one_rule_for_its_keys() {
    let d = setup("");
    let p = d.path();
    std::fs::write(p.join("c.txt"), circle_mesh("# wire_radius_m: 0.003\n", 64)).expect("write");
    // the shape's keys beside a mesh are refused, naming the key and its line
    for key in ["nodes = 300", "radius = 2.0", "fold_gap = 0.01"] {
        let text = format!("[[coil]]\nmesh = \"c.txt\"\n{key}\n");
        std::fs::write(p.join("k.toml"), text).expect("write");
        let (code, _, err) = hoop(&["run", "k.toml", "--out", "k"], p);
        assert_eq!(code, 2, "{key}: {err}");
        let name = key.split(' ').next().expect("key");
        assert!(
            err.contains(&format!("`coil[0].{name}`")) && err.contains("line 3"),
            "{err}"
        );
    }
    // the header's wire radius applies in a scenario as in `force FILE`, unless the scenario
    // sets its own
    let force = |args: &[&str]| {
        let (code, out, err) = hoop(args, p);
        assert_eq!(code, 0, "{args:?}: {err}");
        out
    };
    std::fs::write(p.join("h.toml"), "[[coil]]\nmesh = \"c.txt\"\n").expect("write");
    let with = "[[coil]]\nmesh = \"c.txt\"\nwire_radius = 0.003\n";
    std::fs::write(p.join("w.toml"), with).expect("write");
    let other = "[[coil]]\nmesh = \"c.txt\"\nwire_radius = 0.002\n";
    std::fs::write(p.join("o.toml"), other).expect("write");
    let tension = |out: String| {
        out.lines()
            .find(|l| l.contains("mean hoop tension"))
            .expect("tension line")
            .to_string()
    };
    let file = tension(force(&["force", "c.txt"]));
    assert_eq!(tension(force(&["force", "h.toml"])), file);
    assert_eq!(tension(force(&["force", "w.toml"])), file);
    assert_ne!(tension(force(&["force", "o.toml"])), file);
}

/// A sweep of the Separate baseline over `n` tether stiffnesses, each run to `t_end` (s).
fn sweep_file(n: usize, t_end: f64) -> String {
    format!(
        "base = \"separate-baseline\"\nset = [\"solver.t_end={t_end}\"]\n\
         [[axis]]\nkey = \"tethers.stiffness\"\nlinspace = [0.05, 0.2, {n}]\n"
    )
}

#[test]
fn sweeps_are_bounded_and_never_mix_with_runs() {
    let d = setup(PEANUT);
    let p = d.path();
    // 1e10 runs: refused before any is planned (no memory grows)
    let huge = "base = \"separate-baseline\"\n\
                [[axis]]\nkey = \"tethers.stiffness\"\nlinspace = [0.05, 0.2, 100000]\n\
                [[axis]]\nkey = \"b*\"\nlinspace = [0.05, 0.1, 100000]\n";
    std::fs::write(p.join("huge.toml"), huge).expect("write");
    let t0 = std::time::Instant::now();
    let (code, _, err) = hoop(&["sweep", "huge.toml", "--out", "h"], p);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("10000000000 runs") && err.contains("HOOP_MAX_RUNS"),
        "{err}"
    );
    assert!(t0.elapsed().as_secs() < 10);
    // absurd parallelism is refused, naming the flag
    std::fs::write(p.join("sw.toml"), sweep_file(2, 50.0)).expect("write");
    let (code, _, err) = hoop(&["sweep", "sw.toml", "--out", "a", "--jobs", "5000"], p);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--jobs"), "{err}");
    // more jobs than runs: all runs done, grids written
    let (code, out, err) = hoop(&["sweep", "sw.toml", "--out", "a", "--jobs", "64"], p);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("complete"), "{out}");
    // a run folder is no sweep folder, and the other way round
    let (code, _, err) = hoop(&["run", "s.toml", "--out", "r"], p);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = hoop(&["sweep", "sw.toml", "--out", "r"], p);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("holds a run"), "{err}");
    let (code, _, err) = hoop(&["run", "s.toml", "--out", "a"], p);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("sweep"), "{err}");
}

#[cfg(unix)]
#[test]
fn an_interrupted_sweep_says_so_and_a_second_sweep_into_its_folder_is_refused() {
    use std::process::{Command, Stdio};
    let d = setup("");
    let p = d.path();
    // 40 runs of a few hundred ms each on one job
    std::fs::write(p.join("sw.toml"), sweep_file(40, 400.0)).expect("write");
    let child = Command::new(env!("CARGO_BIN_EXE_hoop"))
        .args(["sweep", "sw.toml", "--out", "o", "--jobs", "1"])
        .current_dir(p)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn hoop");
    let results = p.join("o/results.csv");
    let t0 = std::time::Instant::now();
    while std::fs::read_to_string(&results).map_or(0, |t| t.lines().count()) < 3 {
        assert!(t0.elapsed().as_secs() < 120, "no results");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let (code, _, err) = hoop(&["sweep", "sw.toml", "--out", "o", "--jobs", "1"], p);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("in use"), "{err}");
    let k = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(k.success());
    let out = child.wait_with_output().expect("wait");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted after"), "{err}");
    let rows = read(&results).lines().count() - 1;
    assert!(rows < 40, "{rows}");
    // the same command finishes the others
    let (code, out, err) = hoop(&["sweep", "sw.toml", "--out", "o", "--jobs", "1"], p);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains(&format!("skipped {rows}")) && out.contains("complete"),
        "{out}"
    );
}

/// The files of a run folder that must agree byte for byte (summary.json without `wall_s`).
fn run_bytes(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v = Vec::new();
    for f in ["timeseries.csv", "positions.npy", "coil.pvd"] {
        v.push((f.to_string(), std::fs::read(dir.join(f)).expect(f)));
    }
    let mut s = summary(dir);
    s.as_object_mut().expect("object").remove("wall_s");
    v.push(("summary.json".into(), s.to_string().into_bytes()));
    let frames = s["frames"].as_u64().expect("frames");
    for k in 0..frames {
        let f = format!("frame_{k:05}.vtp");
        v.push((f.clone(), std::fs::read(dir.join(&f)).expect("frame")));
    }
    v
}

#[cfg(unix)]
#[test]
fn twenty_kills_at_random_moments_resume_to_the_same_bytes() {
    use std::process::{Command, Stdio};
    let text =
        "[[coil]]\nshape = \"peanut\"\nnodes = 48\n[solver]\nt_end = 0.6\noutput_every = 0.02\n";
    let d = setup(text);
    let p = d.path();
    let (code, _, err) = hoop(&["run", "s.toml", "--out", "full"], p);
    assert_eq!(code, 0, "{err}");
    let want = run_bytes(&p.join("full"));
    // a fixed-seed generator: the same moments on every machine, spread over the run
    let mut seed: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut next = move || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 33) as f64 / (1u64 << 31) as f64
    };
    // cycles of kills until the run finishes; each finished run must equal the uninterrupted
    // one; at least 20 kills in all
    let (mut kills, mut attempts, mut cycles) = (0, 0, 0);
    while kills < 20 {
        cycles += 1;
        let mut in_cycle = 0;
        loop {
            attempts += 1;
            assert!(attempts < 400, "no progress after {kills} kills");
            let args: Vec<&str> = if p.join("o/checkpoint.json").exists() {
                vec!["run", "--resume", "o"]
            } else {
                vec!["run", "s.toml", "--out", "o"]
            };
            let mut child = Command::new(env!("CARGO_BIN_EXE_hoop"))
                .args(&args)
                .current_dir(p)
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn()
                .expect("spawn hoop");
            std::thread::sleep(std::time::Duration::from_millis(
                (5.0 + 150.0 * next()) as u64,
            ));
            let sig = ["-KILL", "-TERM", "-INT"][(kills + in_cycle) % 3];
            let _ = Command::new("kill")
                .args([sig, &child.id().to_string()])
                .status();
            let status = child.wait().expect("wait");
            if status.code() == Some(0) {
                break; // it finished before the signal
            }
            in_cycle += 1;
        }
        // finished: resumed to the same bytes (a cycle without kill proves nothing, but costs
        // nothing either)
        let got = run_bytes(&p.join("o"));
        assert_eq!(got.len(), want.len(), "frames after {in_cycle} kills");
        for ((f, a), (_, b)) in got.iter().zip(&want) {
            assert!(
                a == b,
                "{f} differs after {in_cycle} kills (cycle {cycles})"
            );
        }
        kills += in_cycle;
        std::fs::remove_dir_all(p.join("o")).expect("rm");
    }
    eprintln!("{kills} kills in {cycles} cycles, every resume identical");
}
