//! Shared by the integration tests: run the `hoop` binary; compare run folders.
#![allow(dead_code)]
use std::path::Path;
use std::process::Command;

/// Run `hoop ARGS` in `dir`: (exit code, stdout, stderr).
pub fn hoop(args: &[&str], dir: &Path) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_hoop"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run hoop");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The last row of `file` (a CSV of numbers) in two run folders agrees to round-off, and the
/// files have as many lines (an interrupted and resumed run against an uninterrupted one; the
/// parallel sums may reorder additions).
pub fn same_last_row(a: &Path, b: &Path, file: &str) {
    let read = |d: &Path| std::fs::read_to_string(d.join(file)).expect("read the CSV");
    let (ta, tb) = (read(a), read(b));
    assert_eq!(ta.lines().count(), tb.lines().count(), "{file}: rows");
    let last = |t: &str| -> Vec<f64> {
        let l = t.lines().last().expect("a row");
        l.split(',').map(|v| v.parse().expect("a number")).collect()
    };
    let (ra, rb) = (last(&ta), last(&tb));
    for (x, y) in ra.iter().zip(&rb) {
        assert!(
            x == y || (x - y).abs() <= 1e-8 * x.abs().max(y.abs()) + 1e-12,
            "{file}:\n{ra:?}\n{rb:?}"
        );
    }
}

/// Run scenario `s` to its end in a fresh folder.
pub fn run_full(s: &hoop::scenario::Scenario) -> (tempfile::TempDir, hoop::run::Outcome) {
    let d = tempfile::tempdir().expect("temp dir");
    let never = std::sync::atomic::AtomicBool::new(false);
    let o = hoop::run::run(s, Path::new("<t>"), d.path(), false, &never, |_, _| {}).expect("run");
    assert_eq!(o.status, hoop::run::Status::Finished, "{:?}", o.message);
    (d, o)
}

/// Run scenario `s` in a fresh folder and interrupt it (as Ctrl-C does) once past `t_stop` (s).
pub fn run_interrupted(s: &hoop::scenario::Scenario, t_stop: f64) -> tempfile::TempDir {
    use std::sync::atomic::{AtomicBool, Ordering};
    let d = tempfile::tempdir().expect("temp dir");
    let stop = AtomicBool::new(false);
    let o = hoop::run::run(s, Path::new("<t>"), d.path(), false, &stop, |t, _| {
        if t > t_stop {
            stop.store(true, Ordering::Relaxed);
        }
    })
    .expect("run");
    assert_eq!(o.status, hoop::run::Status::Interrupted);
    d
}

/// Resume the run in `dir` from its checkpoint to its end.
pub fn resume(dir: &Path) -> hoop::run::Outcome {
    let never = std::sync::atomic::AtomicBool::new(false);
    let (s, p) = hoop::run::checkpoint::saved_scenario(dir).expect("saved scenario");
    let o = hoop::run::run(&s, &p, dir, true, &never, |_, _| {}).expect("resume");
    assert_eq!(o.status, hoop::run::Status::Finished, "{:?}", o.message);
    o
}

/// The TOML of a mixed system: a peanut (`peanut_nodes`) opening under a tilted, off-centre free
/// ring of radius 0.3 m (`ring_nodes`) with the opposite current, followed by `extra` TOML.
pub fn peanut_under_a_ring(peanut_nodes: usize, ring_nodes: usize, extra: &str) -> String {
    format!(
        r#"
mode = "expand"
[[coil]]
shape = "peanut"
nodes = {peanut_nodes}
[[coil]]
shape = "circle"
radius = 0.3
nodes = {ring_nodes}
center = [0.05, 0.0, 0.25]
normal = [0.2, 0.0, 1.0]
current = -100.0
motion = "free"
mass = 0.5
{extra}"#
    )
}
