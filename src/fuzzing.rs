//! The entry points of the coverage-guided fuzz targets (`fuzz/fuzz_targets/`) and of their
//! corpus replay in `cargo test` (`tests/fuzz_corpus.rs`): each takes arbitrary bytes, parses
//! and checks them as hoop would read such a file, and must return (an error is the expected
//! outcome) without a panic, a hang or unbounded memory. docs/reliability.md.

use crate::run::expand::ExpandRun;
use crate::scenario::build::{build_expand, build_rigid, ExpandProblem};
use crate::scenario::{Mode, Scenario};
use std::path::Path;
use std::sync::OnceLock;

/// Largest node count built from a fuzzed scenario (a larger one is only parsed): the
/// builders are linear in it, and the fuzzer is after their checks, not their speed.
const MAX_FUZZ_NODES: usize = 2048;

fn text(data: &[u8]) -> Option<&str> {
    std::str::from_utf8(data).ok()
}

/// Build a parsed scenario as `hoop run` would (its coils, the Expand or rigid problem), when
/// it is small and reads no files.
fn build(s: &Scenario, path: &Path) {
    let small = s.coil.len() <= 8
        && s.coil
            .iter()
            .all(|c| c.mesh.is_none() && c.nodes <= MAX_FUZZ_NODES);
    if !small {
        return;
    }
    let _ = s.solver.resolve(s.mode, path);
    let _ = match s.mode {
        Mode::Expand => build_expand(s, path).map(|_| ()),
        _ => build_rigid(s, path).map(|_| ()),
    };
}

/// A mesh file's text ([`crate::geometry::mesh::parse_mesh`]).
pub fn mesh(data: &[u8]) {
    if let Some(t) = text(data) {
        let _ = crate::geometry::mesh::parse_mesh(t, Path::new("<fuzz>.txt"));
    }
}

/// A scenario file: parsed, then built.
pub fn scenario(data: &[u8]) {
    let path = Path::new("<fuzz>.toml");
    if let Some(t) = text(data) {
        if let Ok(s) = Scenario::from_toml(t, path) {
            build(&s, path);
        }
    }
}

/// `--set KEY=VALUE` overrides, one per line, on the built-in half fold and on the Separate
/// baseline: parsed, applied, built.
pub fn set(data: &[u8]) {
    let Some(t) = text(data) else { return };
    let sets: Vec<String> = t.lines().take(16).map(String::from).collect();
    static HALF_FOLD: OnceLock<String> = OnceLock::new();
    let half_fold = HALF_FOLD.get_or_init(|| {
        crate::scenario::presets::default_scenario()
            .to_toml()
            .unwrap_or_default()
    });
    let separate = crate::scenario::presets::preset("separate-baseline").unwrap_or_default();
    for base in [half_fold.as_str(), separate] {
        let path = Path::new("<fuzz>.toml");
        if let Ok(s) = Scenario::from_toml_with(base, path, &sets) {
            build(&s, path);
        }
    }
}

/// A sweep file: parsed, and planned when it has at most 64 runs.
pub fn sweep(data: &[u8]) {
    let Some(t) = text(data) else { return };
    // a `scenario = PATH` reads a file: only the presets are fuzzed
    if t.contains("scenario") {
        return;
    }
    if let Ok(spec) = crate::studies::sweep::SweepSpec::from_toml(t, Path::new("<fuzz>.toml")) {
        if spec.len() <= 64 {
            let _ = crate::studies::sweep::plan(&spec);
        }
    }
}

/// The Expand problem checkpoints are read against: a 16-node peanut.
fn checkpoint_problem() -> Option<&'static ExpandProblem> {
    static PROB: OnceLock<Option<ExpandProblem>> = OnceLock::new();
    PROB.get_or_init(|| {
        let text = "[[coil]]\nshape = \"peanut\"\nnodes = 16\n";
        let s = Scenario::from_toml(text, Path::new("<fuzz>")).ok()?;
        build_expand(&s, Path::new("<fuzz>")).ok()
    })
    .as_ref()
}

/// A checkpoint file of an Expand run ([`crate::run::driver::parse_checkpoint`]).
pub fn checkpoint(data: &[u8]) {
    let (Some(t), Some(prob)) = (text(data), checkpoint_problem()) else {
        return;
    };
    let sim = ExpandRun { prob };
    let _ = crate::run::driver::parse_checkpoint(&sim, t, Path::new("<fuzz>/checkpoint.json"));
}

/// A fuzz target's entry point.
pub type Target = fn(&[u8]);

/// The fuzz targets by name (the files of `fuzz/fuzz_targets/` and `fuzz/corpus/`).
pub const TARGETS: [(&str, Target); 5] = [
    ("mesh", mesh),
    ("scenario", scenario),
    ("set", set),
    ("sweep", sweep),
    ("checkpoint", checkpoint),
];
