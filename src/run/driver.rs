//! The one run loop every system shares: outputs on a fixed schedule (steps cut to land on
//! them), the stop flag, divergence, checkpoints and resume are written once here; what differs
//! between Expand and the rigid modes is behind [`Simulation`]. Where the results go is a
//! [`Sink`]: a run folder ([`Folder`]) or memory ([`Memory`], runs without files for sweeps,
//! figures and library users).

use super::output::{io, write_json, write_pvd, write_vtp_loops, Csv, NpyFrames};
use crate::error::{HoopError, Result};
use crate::scenario::Solver;
use crate::Vec3;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

/// The checkpoint format this hoop writes and reads; a checkpoint of another format is
/// refused (format 1, before the run loop was one, had no `format` field).
pub const CHECKPOINT_FORMAT: u32 = 2;

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// Reached t_end or the steady state.
    Finished,
    /// Stopped by the user (Ctrl-C).
    Interrupted,
    /// NaN, energy blow-up, step-size collapse, contact or a collision.
    Diverged,
}

/// What a run loop drives: a model with its step, its diagnostics and its summary.
pub trait Simulation {
    /// The integrator's state (positions, velocities, next step size), kept in the checkpoint.
    type State: Clone + Serialize + DeserializeOwned;
    /// The run's books, kept with the state: energy references and integrals, step counts, the
    /// steady-state test, extremes.
    type Books: Clone + Serialize + DeserializeOwned;
    /// Scratch of the step (factorisations, cached forces), restarted at every output so that
    /// a run resumed from a checkpoint continues exactly as the uninterrupted one.
    type Workspace: Default + Restart;
    /// What an output reports besides its row; the last one goes into the summary.
    type Report: Clone;
    /// The typed summary of a run (summary.json).
    type Summary: Serialize;

    /// The checkpoint kind (`"expand"`, `"rigid"`).
    const KIND: &'static str;

    /// Solver settings: end time, output interval.
    fn solver(&self) -> &Solver;
    /// The state at t = 0 and fresh books.
    fn start(&self) -> Result<(Self::State, Self::Books)>;
    /// Whether a checkpoint's state fits the model (the reason when not).
    fn check(&self, st: &Self::State) -> std::result::Result<(), String>;
    /// Time of a state (s).
    fn time(st: &Self::State) -> f64;
    /// The next step size of a state (s).
    fn dt_mut(st: &mut Self::State) -> &mut f64;
    /// One accepted step, booked.
    fn step(
        &self,
        st: &mut Self::State,
        books: &mut Self::Books,
        ws: &mut Self::Workspace,
    ) -> Result<()>;
    /// After each accepted step from `prev` to `st`: the per-step steady-state test, peaks and
    /// stop conditions; `Err` (a message) ends the run as diverged.
    fn after_step(
        &self,
        prev: &Self::State,
        st: &Self::State,
        books: &mut Self::Books,
    ) -> std::result::Result<(), String>;
    /// The report of a state without an output (the summary's when the run ends before one).
    fn report(&self, st: &Self::State, books: &Self::Books) -> Self::Report;
    /// An output at the state's time: its row and frame, the steady-state test at outputs.
    fn output(&self, st: &mut Self::State, books: &mut Self::Books)
        -> Result<Output<Self::Report>>;
    /// Whether the run is over before `t_end` (steady, or a stop distance reached).
    fn done(&self, books: &Self::Books) -> bool;
    /// The summary of a run that ended in `st`.
    fn summary(
        &self,
        st: &Self::State,
        books: &Self::Books,
        last: &Self::Report,
        end: &End,
    ) -> Self::Summary;
    /// Names of the output files and their columns.
    fn layout(&self) -> Layout;
}

/// Scratch that forgets its step-to-step hints at an output (keeping what is a function of the
/// state alone), so that the next step is computed exactly as after a resume.
pub trait Restart {
    /// Forget the hints.
    fn restart(&mut self);
}

impl Restart for () {
    fn restart(&mut self) {}
}

/// One output of a run.
pub struct Output<R> {
    /// The row of timeseries.csv.
    pub row: Vec<f64>,
    /// Rows of each further table ([`Layout::tables`]), in order.
    pub tables: Vec<Vec<Vec<f64>>>,
    /// The frame: node loops (m) for positions.npy and the ParaView frame.
    pub loops: Vec<Vec<Vec3>>,
    /// Node velocities over all loops in order (m/s).
    pub velocities: Vec<[f64; 3]>,
    /// The rod's material director `m1` at each node of the flexible coil (the normalised mean
    /// of its two segments', the tape's normal); empty without the rod.
    pub directors: Vec<[f64; 3]>,
    /// What the summary takes from the last output.
    pub report: R,
    /// Set when the output shows the run has diverged (an energy blow-up).
    pub diverged: Option<String>,
}

/// The files of a run folder.
pub struct Layout {
    /// Columns of timeseries.csv.
    pub columns: Vec<String>,
    /// Further tables `(file name, columns)` (a mixed system's bodies.csv, tethers.csv).
    pub tables: Vec<(String, Vec<String>)>,
    /// Nodes per frame in positions.npy.
    pub frame_nodes: usize,
    /// The ParaView series (`coil.pvd`, `coils.pvd`).
    pub series: String,
}

/// How a run ended, for its summary.
pub struct End {
    /// Status.
    pub status: Status,
    /// Why, when it did not finish.
    pub message: Option<String>,
    /// Wall time of the whole run, resumed parts included (s).
    pub wall_s: f64,
    /// Frames written.
    pub frames: usize,
    /// Whether the run had outputs (a run without them sees only its last state).
    pub outputs: bool,
}

/// A checkpoint: everything a run needs to continue exactly.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Checkpoint<S, B> {
    /// [`CHECKPOINT_FORMAT`].
    pub format: u32,
    /// [`Simulation::KIND`].
    pub kind: String,
    /// The integrator's state.
    pub state: S,
    /// The run's books.
    pub books: B,
    /// Frames written: (t, file).
    pub frames: Vec<(f64, String)>,
    /// Next output time (s).
    pub next_output: f64,
    /// Wall time used so far (s).
    pub wall_s: f64,
    /// The byte length of each appended output file at this checkpoint (a resume truncates
    /// them there: what a killed run wrote after its last checkpoint is dropped).
    #[serde(default)]
    pub files: BTreeMap<String, u64>,
    /// The checksum of the run folder's scenario.toml as run ([`super::checkpoint::checksum`]).
    #[serde(default)]
    pub scenario: String,
    /// The checksum of this checkpoint (its JSON with this field empty).
    #[serde(default)]
    pub checksum: String,
}

/// Where a run's results go.
pub trait Sink {
    /// Start the outputs of `layout`, or, resuming from a checkpoint that recorded the byte
    /// lengths `resume` of the appended files and `frames` frames, reopen them there.
    fn open(
        &mut self,
        layout: &Layout,
        resume: Option<&BTreeMap<String, u64>>,
        frames: usize,
    ) -> Result<()>;
    /// The byte lengths of the appended files now (for the checkpoint).
    fn lengths(&self) -> BTreeMap<String, u64>;
    /// A row of timeseries.csv.
    fn row(&mut self, row: &[f64]) -> Result<()>;
    /// Rows of further table `k`.
    fn table(&mut self, k: usize, rows: &[Vec<f64>]) -> Result<()>;
    /// A frame named `name` (the frames so far, this one included, in `frames`): the loops
    /// with the node velocities and the rod's directors ([`Output::directors`]).
    fn frame(
        &mut self,
        frames: &[(f64, String)],
        loops: &[Vec<Vec3>],
        point_data: (Vec<[f64; 3]>, Vec<[f64; 3]>),
    ) -> Result<()>;
    /// The checkpoint after an output.
    fn checkpoint(&mut self, ck: &serde_json::Value) -> Result<()>;
    /// The summary at the end.
    fn summary(&mut self, summary: &serde_json::Value) -> Result<()>;
}

/// A run folder: timeseries.csv (and further tables), positions.npy, a ParaView series,
/// checkpoint.json and summary.json.
pub struct Folder {
    dir: PathBuf,
    csv: Option<Csv>,
    tables: Vec<(String, Csv)>,
    npy: Option<NpyFrames>,
    series: String,
}

impl Folder {
    /// The folder `dir` (created when missing).
    pub fn new(dir: &Path) -> Result<Folder> {
        std::fs::create_dir_all(dir).map_err(io(dir))?;
        Ok(Folder {
            dir: dir.to_path_buf(),
            csv: None,
            tables: Vec::new(),
            npy: None,
            series: String::new(),
        })
    }

    fn not_open(&self) -> HoopError {
        HoopError::param("run", format!("{}: outputs not opened", self.dir.display()))
    }
}

impl Sink for Folder {
    fn open(
        &mut self,
        layout: &Layout,
        resume: Option<&BTreeMap<String, u64>>,
        frames: usize,
    ) -> Result<()> {
        // resuming, each appended file is cut back to its length at the checkpoint (a file the
        // checkpoint does not list, of an older hoop, is kept whole)
        let keep = |name: &str| resume.map(|f| f.get(name).copied().unwrap_or(u64::MAX));
        let cols: Vec<&str> = layout.columns.iter().map(|s| s.as_str()).collect();
        let ts = "timeseries.csv";
        self.csv = Some(Csv::open_at(&self.dir.join(ts), &cols, keep(ts))?);
        self.tables = layout
            .tables
            .iter()
            .map(|(name, columns)| {
                let c: Vec<&str> = columns.iter().map(|s| s.as_str()).collect();
                Ok((
                    name.clone(),
                    Csv::open_at(&self.dir.join(name), &c, keep(name))?,
                ))
            })
            .collect::<Result<_>>()?;
        self.npy = Some(NpyFrames::open(
            &self.dir.join("positions.npy"),
            layout.frame_nodes,
            frames,
        )?);
        self.series = layout.series.clone();
        Ok(())
    }

    fn row(&mut self, row: &[f64]) -> Result<()> {
        match self.csv.as_mut() {
            Some(c) => c.row(row),
            None => Err(self.not_open()),
        }
    }

    fn table(&mut self, k: usize, rows: &[Vec<f64>]) -> Result<()> {
        let Some((_, t)) = self.tables.get_mut(k) else {
            return Err(self.not_open());
        };
        rows.iter().try_for_each(|r| t.row(r))
    }

    fn lengths(&self) -> BTreeMap<String, u64> {
        let mut m: BTreeMap<String, u64> = self
            .tables
            .iter()
            .map(|(name, t)| (name.clone(), t.len()))
            .collect();
        if let Some(c) = &self.csv {
            m.insert("timeseries.csv".into(), c.len());
        }
        m
    }

    fn frame(
        &mut self,
        frames: &[(f64, String)],
        loops: &[Vec<Vec3>],
        (velocities, directors): (Vec<[f64; 3]>, Vec<[f64; 3]>),
    ) -> Result<()> {
        let all: Vec<Vec3> = loops.iter().flatten().copied().collect();
        match self.npy.as_mut() {
            Some(n) => n.push(&all)?,
            None => return Err(self.not_open()),
        }
        let name = frames.last().map(|f| f.1.clone()).unwrap_or_default();
        let refs: Vec<&[Vec3]> = loops.iter().map(|l| l.as_slice()).collect();
        let mut data = vec![("velocity_m_s", velocities)];
        if !directors.is_empty() {
            data.push(("rod_m1", directors));
        }
        write_vtp_loops(&self.dir.join(&name), &refs, &data)?;
        write_pvd(&self.dir.join(&self.series), frames)
    }

    fn checkpoint(&mut self, ck: &serde_json::Value) -> Result<()> {
        write_json(&self.dir.join("checkpoint.json"), ck)
    }

    fn summary(&mut self, summary: &serde_json::Value) -> Result<()> {
        write_json(&self.dir.join("summary.json"), summary)
    }
}

/// Results kept in memory: the rows of timeseries.csv (and further tables) and, when asked,
/// the frames' node positions.
#[derive(Debug, Clone, Default)]
pub struct Memory {
    /// Columns of [`Memory::rows`].
    pub columns: Vec<String>,
    /// Rows of timeseries.csv, one per output.
    pub rows: Vec<Vec<f64>>,
    /// Rows of the further tables.
    pub tables: Vec<Vec<Vec<f64>>>,
    /// Whether to keep the frames.
    pub keep_frames: bool,
    /// Node positions of each frame (m), all loops in order.
    pub frames: Vec<Vec<[f64; 3]>>,
}

impl Sink for Memory {
    fn open(
        &mut self,
        layout: &Layout,
        _resume: Option<&BTreeMap<String, u64>>,
        _frames: usize,
    ) -> Result<()> {
        self.columns = layout.columns.clone();
        self.tables = vec![Vec::new(); layout.tables.len()];
        Ok(())
    }
    fn lengths(&self) -> BTreeMap<String, u64> {
        BTreeMap::new()
    }
    fn row(&mut self, row: &[f64]) -> Result<()> {
        self.rows.push(row.to_vec());
        Ok(())
    }
    fn table(&mut self, k: usize, rows: &[Vec<f64>]) -> Result<()> {
        if let Some(t) = self.tables.get_mut(k) {
            t.extend(rows.iter().cloned());
        }
        Ok(())
    }
    fn frame(
        &mut self,
        _frames: &[(f64, String)],
        loops: &[Vec<Vec3>],
        _point_data: (Vec<[f64; 3]>, Vec<[f64; 3]>),
    ) -> Result<()> {
        if self.keep_frames {
            self.frames
                .push(loops.iter().flatten().map(|p| [p.x, p.y, p.z]).collect());
        }
        Ok(())
    }
    fn checkpoint(&mut self, _ck: &serde_json::Value) -> Result<()> {
        Ok(())
    }
    fn summary(&mut self, _summary: &serde_json::Value) -> Result<()> {
        Ok(())
    }
}

/// The result of [`drive`]: how the run ended, its summary and its last state.
pub struct Driven<S: Simulation> {
    /// How it ended.
    pub status: Status,
    /// Why, when it did not finish.
    pub message: Option<String>,
    /// The summary.
    pub summary: S::Summary,
    /// The checkpoint at the end (last state and books).
    pub checkpoint: Checkpoint<S::State, S::Books>,
}

/// What [`drive`] does besides stepping.
pub struct Drive<'a, S: Simulation> {
    /// Write outputs every `solver.output_every` (steps land on them); without, steps land on
    /// `t_end` only and nothing is written but the summary.
    pub outputs: bool,
    /// Polled before every step: set, the run stops as interrupted (keeping what it wrote).
    pub stop: &'a AtomicBool,
    /// Called after every step with `(t, t_end)`.
    pub progress: &'a mut dyn FnMut(f64, f64),
    /// Called at the start and after every accepted step.
    pub observe: &'a mut dyn FnMut(&S::State),
}

fn to_json<T: Serialize>(value: &T, what: &str) -> Result<serde_json::Value> {
    serde_json::to_value(value).map_err(|e| HoopError::Io {
        path: PathBuf::from(what),
        source: std::io::Error::other(e),
    })
}

/// A fresh checkpoint of `sim` at its start.
pub fn start<S: Simulation>(sim: &S) -> Result<Checkpoint<S::State, S::Books>> {
    let (state, books) = sim.start()?;
    Ok(Checkpoint {
        format: CHECKPOINT_FORMAT,
        kind: S::KIND.to_string(),
        state,
        books,
        frames: Vec::new(),
        next_output: 0.0,
        wall_s: 0.0,
        files: BTreeMap::new(),
        scenario: String::new(),
        checksum: String::new(),
    })
}

/// The checkpoint `ck` as JSON with its checksum set.
fn sealed<T: Serialize>(ck: &T) -> Result<serde_json::Value> {
    let mut v = to_json(ck, "checkpoint.json")?;
    v["checksum"] = serde_json::Value::String(String::new());
    let sum = super::checkpoint::checksum(v.to_string().as_bytes());
    v["checksum"] = serde_json::Value::String(sum);
    Ok(v)
}

/// Read the checkpoint `path` of a `sim` run, refusing one of another format, kind or model.
pub fn read_checkpoint<S: Simulation>(
    sim: &S,
    path: &Path,
) -> Result<Checkpoint<S::State, S::Books>> {
    let text = crate::limits::read_text_capped(path, crate::limits::MAX_DATA_FILE_BYTES)?;
    parse_checkpoint(sim, &text, path)
}

/// [`read_checkpoint`] of the text of a checkpoint (`path` names it in messages).
pub fn parse_checkpoint<S: Simulation>(
    sim: &S,
    text: &str,
    path: &Path,
) -> Result<Checkpoint<S::State, S::Books>> {
    let refuse = |reason: String| HoopError::Scenario {
        path: path.to_path_buf(),
        reason,
    };
    let value: serde_json::Value =
        serde_json::from_str(text).map_err(|e| refuse(format!("not a hoop checkpoint: {e}")))?;
    match value.get("format").and_then(|f| f.as_u64()) {
        Some(f) if f == CHECKPOINT_FORMAT as u64 => {}
        Some(f) => {
            return Err(refuse(format!(
                "a checkpoint of format {f}; this hoop reads format {CHECKPOINT_FORMAT}: start \
                 the run again without --resume"
            )))
        }
        None => {
            return Err(refuse(
                "a checkpoint of an older hoop (format 1); this hoop reads format 2: start the \
                 run again without --resume"
                    .into(),
            ))
        }
    }
    let kind = value.get("kind").and_then(|k| k.as_str()).unwrap_or("");
    if kind != S::KIND {
        return Err(refuse(format!(
            "a checkpoint of a `{kind}` run, not of a `{}` run",
            S::KIND
        )));
    }
    let mut unsealed = value.clone();
    let stored = unsealed["checksum"].as_str().unwrap_or("").to_string();
    unsealed["checksum"] = serde_json::Value::String(String::new());
    if stored != super::checkpoint::checksum(unsealed.to_string().as_bytes()) {
        return Err(refuse(
            "the checkpoint was changed after it was written (its checksum does not match): \
             start the run again without --resume"
                .into(),
        ));
    }
    let ck: Checkpoint<S::State, S::Books> = serde_json::from_value(value)
        .map_err(|e| refuse(format!("not a hoop {} checkpoint: {e}", S::KIND)))?;
    sim.check(&ck.state).map_err(refuse)?;
    Ok(ck)
}

/// Run `sim` from checkpoint `ck` to its end (steady, `t_end`, a stop condition, the stop flag
/// or divergence) into `sink`.
pub fn drive<S: Simulation>(
    sim: &S,
    mut ck: Checkpoint<S::State, S::Books>,
    resume: bool,
    sink: &mut dyn Sink,
    d: Drive<'_, S>,
) -> Result<Driven<S>> {
    let started = std::time::Instant::now();
    let sv = *sim.solver();
    let layout = sim.layout();
    sink.open(&layout, resume.then_some(&ck.files), ck.frames.len())?;
    if !d.outputs {
        ck.next_output = f64::INFINITY;
    }
    let wall0 = ck.wall_s;
    let mut ws = S::Workspace::default();
    let mut status = Status::Finished;
    let mut message = None;
    let mut last = sim.report(&ck.state, &ck.books);
    (d.observe)(&ck.state);
    loop {
        // within the time tolerance of the clock (1e-12 (1 + t) s): a step the controller may
        // take (it refuses steps below 1e-14 (1 + t) s), so no remainder is left that it cannot
        let eps = crate::system::drive::time_eps(S::time(&ck.state));
        if S::time(&ck.state) + eps >= ck.next_output {
            let out = sim.output(&mut ck.state, &mut ck.books)?;
            sink.row(&out.row)?;
            for (k, rows) in out.tables.iter().enumerate() {
                sink.table(k, rows)?;
            }
            let name = format!("frame_{:05}.vtp", ck.frames.len());
            ck.frames.push((S::time(&ck.state), name));
            sink.frame(&ck.frames, &out.loops, (out.velocities, out.directors))?;
            ck.next_output += sv.output_every;
            ck.wall_s = wall0 + started.elapsed().as_secs_f64();
            ck.files = sink.lengths();
            sink.checkpoint(&sealed(&ck)?)?;
            // a resumed run starts from the checkpoint with a fresh workspace: so must this one
            ws.restart();
            last = out.report;
            if let Some(msg) = out.diverged {
                status = Status::Diverged;
                message = Some(msg);
                break;
            }
        }
        let t = S::time(&ck.state);
        if sim.done(&ck.books) || t >= sv.t_end - eps {
            break;
        }
        if d.stop.load(Ordering::Relaxed) {
            status = Status::Interrupted;
            message = Some(format!("interrupted at t = {t:.6} s"));
            break;
        }
        // land on the next output (or t_end), without shrinking the controller's step
        let target = if d.outputs { ck.next_output } else { sv.t_end };
        let mut next = ck.state.clone();
        let proposed = *S::dt_mut(&mut next);
        let truncated = target - t < proposed;
        *S::dt_mut(&mut next) = proposed.min(target - t).max(eps);
        let mut books = ck.books.clone();
        if let Err(e) = sim.step(&mut next, &mut books, &mut ws) {
            status = Status::Diverged;
            message = Some(format!("diverged at t = {t:.6} s: {e}"));
            break;
        }
        if truncated {
            let dt = S::dt_mut(&mut next);
            *dt = dt.max(proposed);
        }
        let verdict = sim.after_step(&ck.state, &next, &mut books);
        ck.state = next;
        ck.books = books;
        if let Err(msg) = verdict {
            status = Status::Diverged;
            message = Some(msg);
            break;
        }
        (d.observe)(&ck.state);
        (d.progress)(S::time(&ck.state), sv.t_end);
    }
    let end = End {
        status,
        message: message.clone(),
        wall_s: wall0 + started.elapsed().as_secs_f64(),
        frames: ck.frames.len(),
        outputs: d.outputs,
    };
    let summary = sim.summary(&ck.state, &ck.books, &last, &end);
    sink.summary(&to_json(&summary, "summary.json")?)?;
    Ok(Driven {
        status,
        message,
        summary,
        checkpoint: ck,
    })
}
