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
use driver::{drive, read_checkpoint, start, Drive, Driven, End, Folder, Simulation};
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
    /// Set when a resumed run had already finished: nothing was run or written.
    pub already_finished: bool,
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
        already_finished: false,
    }
}

/// How [`run_with`] treats the run folder.
#[derive(Debug, Clone, Copy, Default)]
pub struct RunOptions {
    /// Continue the run in the folder from its checkpoint.
    pub resume: bool,
    /// A fresh run into a folder that holds another run: remove the old run's files first
    /// (without, such a folder is refused).
    pub force: bool,
    /// Resuming: a later end time (s) for a run that ended at its `t_end` (the scenario's
    /// `solver.t_end` is changed in the folder's scenario.toml). Without, a finished run stays
    /// as it is.
    pub extend: bool,
}

/// The files a run writes into its folder (the `frame_NNNNN.vtp` frames besides).
const RUN_FILES: [&str; 9] = [
    "timeseries.csv",
    "bodies.csv",
    "tethers.csv",
    "positions.npy",
    "coil.pvd",
    "coils.pvd",
    "checkpoint.json",
    "summary.json",
    "scenario.toml",
];

/// Whether `dir` holds a run (its checkpoint, summary or saved scenario).
pub fn holds_run(dir: &Path) -> bool {
    ["checkpoint.json", "summary.json", "scenario.toml"]
        .iter()
        .any(|f| dir.join(f).exists())
}

/// Remove the files of a run from `dir` (what [`RUN_FILES`] and the frames name; nothing else).
fn clear_run(dir: &Path) -> Result<()> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Ok(());
    };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let frame = name.starts_with("frame_") && name.ends_with(".vtp");
        if frame || RUN_FILES.contains(&name.as_str()) {
            let p = e.path();
            std::fs::remove_file(&p).map_err(output::io(&p))?;
        }
    }
    Ok(())
}

/// A lock on a folder: `.hoop.lock` holding this process's id, refused while another live
/// process holds it (a lock left by a killed process is taken over), removed on drop.
pub struct FolderLock {
    path: std::path::PathBuf,
}

impl FolderLock {
    /// Take the lock of `dir` (created when missing) for `what` (`run`, `sweep`).
    pub fn take(dir: &Path, what: &str) -> Result<FolderLock> {
        std::fs::create_dir_all(dir).map_err(output::io(dir))?;
        let path = dir.join(".hoop.lock");
        if let Ok(text) = std::fs::read_to_string(&path) {
            let mut it = text.split_whitespace();
            let (pid, kind) = (it.next().unwrap_or(""), it.next().unwrap_or("hoop"));
            let alive = pid.parse::<u32>().is_ok_and(|p| {
                p != std::process::id() && Path::new(&format!("/proc/{p}")).exists()
            });
            if alive {
                return Err(crate::error::HoopError::Scenario {
                    path: dir.to_path_buf(),
                    reason: format!(
                        "the folder is in use by another hoop {kind} (process {pid}); wait for \
                         it or use another folder"
                    ),
                });
            }
        }
        std::fs::write(&path, format!("{} {what}\n", std::process::id()))
            .map_err(output::io(&path))?;
        Ok(FolderLock { path })
    }
}

impl Drop for FolderLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

/// Run `sim` into the folder `dir`, fresh or resuming from its checkpoint (see [`run_with`]).
/// `None`: a resumed run that had finished, left as it is.
#[allow(clippy::too_many_arguments)]
fn run_folder<S: Simulation>(
    sim: &S,
    scen: &Scenario,
    scen_path: &Path,
    dir: &Path,
    opts: &RunOptions,
    stop: &AtomicBool,
    progress: &mut dyn FnMut(f64, f64),
) -> Result<(Driven<S>, bool)> {
    let refuse = |reason: String| crate::error::HoopError::Scenario {
        path: dir.to_path_buf(),
        reason,
    };
    let _lock = FolderLock::take(dir, "run")?;
    let ck = if opts.resume {
        let mut ck = read_checkpoint(sim, &dir.join("checkpoint.json"))?;
        if opts.extend {
            // the new end time is written into the folder's scenario
            ck.scenario = checkpoint::save_scenario(scen, scen_path, dir)?;
        } else if checkpoint::scenario_checksum(dir)? != ck.scenario {
            return Err(refuse(
                "scenario.toml was changed after the run started (its checksum is not the \
                 checkpoint's): start the run again without --resume, or restore it"
                    .into(),
            ));
        }
        let t = S::time(&ck.state);
        let over = sim.done(&ck.books) || t >= sim.solver().t_end - 1e-12;
        if over {
            // a finished run stays as it is: its summary from its last state, nothing written
            let end = End {
                status: Status::Finished,
                message: None,
                wall_s: ck.wall_s,
                frames: ck.frames.len(),
                outputs: true,
            };
            let last = sim.report(&ck.state, &ck.books);
            let summary = sim.summary(&ck.state, &ck.books, &last, &end);
            let d = Driven {
                status: Status::Finished,
                message: None,
                summary,
                checkpoint: ck,
            };
            return Ok((d, true));
        }
        ck
    } else {
        let text = checkpoint::scenario_text(scen, scen_path)?;
        if holds_run(dir) {
            // the same scenario run again replaces its own earlier run (the result is the same)
            let same = std::fs::read(dir.join("scenario.toml")).is_ok_and(|t| t == text.as_bytes());
            if !opts.force && !same {
                return Err(refuse(
                    "the folder holds the run of another scenario (its scenario.toml differs): \
                     continue it with --resume, replace it with --force, or choose another \
                     folder"
                        .into(),
                ));
            }
            clear_run(dir)?;
        }
        if dir.join("sweep.json").exists() {
            return Err(refuse(
                "the folder holds a sweep (sweep.json): choose another folder for a run".into(),
            ));
        }
        let saved = checkpoint::write_scenario(dir, &text)?;
        let mut ck = start(sim)?;
        ck.scenario = saved;
        ck
    };
    let mut sink = Folder::new(dir)?;
    let d = Drive {
        outputs: true,
        stop,
        progress,
        observe: &mut |_| {},
    };
    Ok((drive(sim, ck, opts.resume, &mut sink, d)?, false))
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
    progress: impl FnMut(f64, f64),
) -> Result<Outcome> {
    let opts = RunOptions {
        resume,
        ..RunOptions::default()
    };
    run_with(scen, scen_path, dir, &opts, stop, progress)
}

/// [`run`] with the folder's policy in `opts`. A fresh run refuses a folder that holds another
/// run (unless `opts.force`, which removes its files first) or a sweep; a resumed run checks
/// the checkpoint's checksum and that scenario.toml is the one it ran, cuts the appended files
/// back to the checkpoint, and leaves a finished run as it is (`already_finished`, nothing
/// written) unless `opts.extend` (then `scen` carries the later `solver.t_end`). The folder is
/// locked while the run writes it.
pub fn run_with(
    scen: &Scenario,
    scen_path: &Path,
    dir: &Path,
    opts: &RunOptions,
    stop: &AtomicBool,
    mut progress: impl FnMut(f64, f64),
) -> Result<Outcome> {
    if scen.mode == Mode::Expand {
        let prob = build_expand(scen, scen_path)?;
        let sim = ExpandRun { prob: &prob };
        let (d, done) = run_folder(&sim, scen, scen_path, dir, opts, stop, &mut progress)?;
        let mut o = outcome(d, Summary::Expand);
        o.already_finished = done;
        Ok(o)
    } else {
        let prob = build_rigid(scen, scen_path)?;
        let sim = RigidRun { prob: &prob };
        let (d, done) = run_folder(&sim, scen, scen_path, dir, opts, stop, &mut progress)?;
        let mut o = outcome(d, Summary::Rigid);
        o.already_finished = done;
        Ok(o)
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
