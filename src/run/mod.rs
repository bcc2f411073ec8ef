//! Running a scenario: into a run folder ([`run`]: outputs, checkpoints, `--resume`) or in
//! memory ([`simulate`]: sweeps, figures, library users). Both go through the one run loop of
//! [`driver`]; Expand (with any rigid coils of a mixed system) is [`expand::ExpandRun`], the
//! rigid modes [`rigid::RigidRun`].

pub mod checkpoint;
pub mod driver;
pub mod expand;
pub mod output;
pub mod rigid;
pub mod steady;

pub use driver::{Memory, Status};

use crate::error::Result;
use crate::scenario::build::{build_expand, build_rigid};
use crate::scenario::{Mode, Scenario};
use driver::{drive, read_checkpoint, start, Drive, Driven, Folder, Simulation};
use expand::{ExpandRun, ExpandSummary};
use rigid::{RigidRun, RigidSummary};
use serde::Serialize;
use std::path::Path;
use std::sync::atomic::AtomicBool;

/// The summary of a run of either kind (summary.json).
#[derive(Debug, Clone, Serialize)]
#[serde(untagged)]
pub enum Summary {
    /// An Expand run (a flexible coil, with any rigid coils).
    Expand(ExpandSummary),
    /// A rigid-mode run.
    Rigid(RigidSummary),
}

impl Summary {
    /// The summary as JSON (what summary.json holds).
    pub fn json(&self) -> serde_json::Value {
        serde_json::to_value(self).unwrap_or(serde_json::Value::Null)
    }

    /// The Expand summary, if it is one.
    pub fn expand(&self) -> Option<&ExpandSummary> {
        match self {
            Summary::Expand(s) => Some(s),
            Summary::Rigid(_) => None,
        }
    }

    /// The rigid summary, if it is one.
    pub fn rigid(&self) -> Option<&RigidSummary> {
        match self {
            Summary::Rigid(s) => Some(s),
            Summary::Expand(_) => None,
        }
    }
}

/// The outcome of a run.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// How it ended.
    pub status: Status,
    /// The reason when it did not finish.
    pub message: Option<String>,
    /// The summary (written to `summary.json` by [`run`]).
    pub summary: Summary,
}

impl Outcome {
    /// The summary as JSON (what summary.json holds).
    pub fn json(&self) -> serde_json::Value {
        self.summary.json()
    }
}

fn outcome<S: Simulation>(d: Driven<S>, wrap: fn(S::Summary) -> Summary) -> Outcome {
    Outcome {
        status: d.status,
        message: d.message,
        summary: wrap(d.summary),
    }
}

/// Run `sim` into the folder `dir`, fresh or resuming from its checkpoint.
fn run_folder<S: Simulation>(
    sim: &S,
    scen: &Scenario,
    scen_path: &Path,
    dir: &Path,
    resume: bool,
    stop: &AtomicBool,
    progress: &mut dyn FnMut(f64, f64),
) -> Result<Driven<S>> {
    let mut sink = Folder::new(dir)?;
    let ck = if resume {
        read_checkpoint(sim, &dir.join("checkpoint.json"))?
    } else {
        checkpoint::save_scenario(scen, scen_path, dir)?;
        start(sim)?
    };
    let d = Drive {
        outputs: true,
        stop,
        progress,
        observe: &mut |_| {},
    };
    drive(sim, ck, resume, &mut sink, d)
}

/// Run (or resume) a scenario of any mode into `dir` (`scen_path` names it in messages and
/// anchors relative mesh paths): timeseries.csv, positions.npy, a ParaView series,
/// checkpoint.json at every output and summary.json at the end. `progress(t, t_end)` is called
/// after every step; `stop` is polled to interrupt.
pub fn run(
    scen: &Scenario,
    scen_path: &Path,
    dir: &Path,
    resume: bool,
    stop: &AtomicBool,
    mut progress: impl FnMut(f64, f64),
) -> Result<Outcome> {
    if scen.mode == Mode::Expand {
        let prob = build_expand(scen, scen_path)?;
        let sim = ExpandRun { prob: &prob };
        let d = run_folder(&sim, scen, scen_path, dir, resume, stop, &mut progress)?;
        Ok(outcome(d, Summary::Expand))
    } else {
        let prob = build_rigid(scen, scen_path)?;
        let sim = RigidRun { prob: &prob };
        let d = run_folder(&sim, scen, scen_path, dir, resume, stop, &mut progress)?;
        Ok(outcome(d, Summary::Rigid))
    }
}

/// Run a scenario of any mode without files: its outputs in `memory` (rows of timeseries.csv,
/// and frames when `memory.keep_frames`), the summary in the outcome. Expand keeps its output
/// schedule (its steady-state test and landing on outputs are part of the result, so this is
/// exactly [`run`]'s result); the rigid modes run without outputs, landing on `t_end` only (a
/// trade study's runs: the energy balance is the end state's).
pub fn simulate(
    scen: &Scenario,
    scen_path: &Path,
    memory: &mut Memory,
    stop: &AtomicBool,
    mut progress: impl FnMut(f64, f64),
) -> Result<Outcome> {
    let mut observe_none = |_: &_| {};
    if scen.mode == Mode::Expand {
        let prob = build_expand(scen, scen_path)?;
        let sim = ExpandRun { prob: &prob };
        let d = Drive {
            outputs: true,
            stop,
            progress: &mut progress,
            observe: &mut observe_none,
        };
        Ok(outcome(
            drive(&sim, start(&sim)?, false, memory, d)?,
            Summary::Expand,
        ))
    } else {
        let prob = build_rigid(scen, scen_path)?;
        let sim = RigidRun { prob: &prob };
        let mut observe_none = |_: &_| {};
        let d = Drive {
            outputs: false,
            stop,
            progress: &mut progress,
            observe: &mut observe_none,
        };
        Ok(outcome(
            drive(&sim, start(&sim)?, false, memory, d)?,
            Summary::Rigid,
        ))
    }
}
