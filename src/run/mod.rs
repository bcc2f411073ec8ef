//! Running a scenario: `hoop run` into a folder (outputs, checkpoints, resume) and runs without
//! files for sweeps and figures. Expand in [`expand`], the rigid modes in [`rigid`].

pub mod checkpoint;
pub mod expand;
pub mod output;
pub mod rigid;
pub mod steady;

use crate::error::Result;
use crate::scenario::{Mode, Scenario};
use serde::Serialize;
use std::path::Path;
use std::sync::atomic::AtomicBool;

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// Reached t_end or the steady state.
    Finished,
    /// Stopped by the user (Ctrl-C).
    Interrupted,
    /// NaN, energy blow-up, step-size collapse or contact failure.
    Diverged,
}

/// The outcome of [`run`].
#[derive(Debug, Clone)]
pub struct Outcome {
    /// How it ended.
    pub status: Status,
    /// The reason when it did not finish.
    pub message: Option<String>,
    /// The summary written to `summary.json`.
    pub summary: serde_json::Value,
}

/// Run (or resume) a scenario of any mode into `dir`: Expand here, the rigid modes in
/// [`crate::run::rigid`]. `progress(t, t_end)` is called after every step; `stop` is polled to
/// interrupt.
pub fn run(
    scen: &Scenario,
    scen_path: &Path,
    dir: &Path,
    resume: bool,
    stop: &AtomicBool,
    progress: impl FnMut(f64, f64),
) -> Result<Outcome> {
    if scen.mode == Mode::Expand {
        expand::run_expand(scen, scen_path, dir, resume, stop, progress)
    } else {
        rigid::run(scen, scen_path, dir, resume, stop, progress)
    }
}
