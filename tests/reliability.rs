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

#[cfg(unix)]
#[test]
fn sigterm_stops_a_run_as_ctrl_c_does_and_a_busy_folder_is_refused() {
    use std::process::{Command, Stdio};
    let d = setup(
        "[[coil]]\nshape = \"peanut\"\nnodes = 64\n[solver]\nt_end = 50.0\noutput_every = 0.05\n",
    );
    let p = d.path();
    let mut child = Command::new(env!("CARGO_BIN_EXE_hoop"))
        .args(["run", "s.toml", "--out", "o"])
        .current_dir(p)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("spawn hoop");
    // wait for its first outputs
    let ts = p.join("o/timeseries.csv");
    let t0 = std::time::Instant::now();
    while std::fs::read_to_string(&ts).map_or(0, |t| t.lines().count()) < 4 {
        assert!(t0.elapsed().as_secs() < 60, "no output");
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    // a second run into the busy folder is refused
    let (code, _, err) = hoop(&["run", "s.toml", "--out", "o"], p);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("in use"), "{err}");
    let pid = child.id().to_string();
    let k = Command::new("kill")
        .args(["-TERM", &pid])
        .status()
        .expect("kill");
    assert!(k.success());
    let status = child.wait().expect("wait");
    assert_eq!(status.code(), Some(130));
    let s = summary(&p.join("o"));
    assert_eq!(s["status"], "interrupted", "{s}");
    assert!(s["frames"].as_u64().expect("frames") >= 2, "{s}");
    assert!(!p.join("o/.hoop.lock").exists());
}
