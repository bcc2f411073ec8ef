//! Parameter sweeps (seed chapter 4 trade studies): a `SWEEP.toml` names a base scenario and
//! axes of values; every combination is run in parallel (rigid modes without outputs,
//! [`crate::run::rigid::simulate`]; Expand as a full [`crate::run::run`] in a scratch folder
//! `OUT/run_NNNNN`, removed unless the run diverged) and its metrics written to one CSV, plus
//! NumPy grids of the main metrics for product sweeps.
//!
//! ```toml
//! base = "separate-baseline"        # a preset, or: scenario = "path/to/scenario.toml"
//! set = ["solver.steady_hold=1e9"]  # optional overrides applied to every run
//! combine = "product"               # or "zip" (axes of equal length, taken together)
//! [[axis]]
//! key = "tethers.damping"           # a scenario key (as for --set) or a group (crate::scenario::params)
//! values = [0.1, 0.2]               # or linspace = [a, b, n], or logspace = [a, b, n]
//! [[axis]]
//! key = "gamma"
//! logspace = [0.1, 100.0, 40]       # bounds as values (not exponents), both > 0
//! ```
//!
//! - Runs are numbered `0..N` in row-major order of the product (first axis slowest); with
//!   `zip`, run `i` takes value `i` of every axis.
//! - Each run's overrides are: `set`, then the axes that are scenario keys, then the group axes in
//!   file order, each group realised by [`crate::scenario::params::to_sets`] on the scenario as modified by
//!   everything before it (so a group sees the masses and radius the run uses).
//! - Outputs in `OUT`: `results.csv` (one row per run: `run`, one column per axis named by its
//!   key, then [`METRIC_COLUMNS`]; an empty cell is a missing value), `sweep.json` (the axes,
//!   to check a rerun or a merge belongs to the same sweep) and, for a complete product sweep,
//!   `<metric>.npy` for each of [`GRID_METRICS`] ([`EXPAND_GRID_METRICS`] for an Expand sweep):
//!   float64, shape = the axis lengths, NaN where the metric is missing.
//! - Rows are appended as runs finish and the file is rewritten sorted at the end, so an
//!   interrupted sweep keeps what it finished; a rerun into the same `OUT` skips the runs
//!   already in `results.csv`.
//! - `shard = (I, N)` (1-based `I`) runs only the indices `i` with `i % N == I − 1`; [`merge`]
//!   joins the shards' folders; [`status`] says which runs are done, failed, running, queued
//!   or missing across them (a sweep marks its folder live with [`LIVE_MARKER`]).
//! - Any other executor (Python's `hoop.sweep_plan`, `run_spec`, `sweep_collect` on Dask):
//!   [`run_specs`] plans the runs as plain data, [`run_spec`] runs one to its row, [`collect`]
//!   writes the rows as `results.csv` and grids, through the same code as the sweep.

use crate::error::{HoopError, Result};
use crate::run::expand::ExpandSummary;
use crate::run::rigid::RigidSummary;
use crate::run::Status;
use crate::scenario::params;
use crate::scenario::{Mode, Scenario};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;

/// The metric columns of `results.csv`, after `run` and the axis columns.
pub const METRIC_COLUMNS: [&str; 17] = [
    "status",
    "steady",
    "deployment_time_s",
    "separation_m",
    "hinge_angle_deg",
    "peak_separation_m",
    "peak_hinge_angle_deg",
    "separation_time_s",
    "steps",
    "energy_balance_error_rel",
    // expand (empty for the rigid modes): the final shape, the peaks over the run
    "circularity",
    "radius_m",
    "tension_max_n",
    "peak_curvature_per_m",
    "min_clearance_m",
    "opening_time_90_s",
    "opening_time_99_s",
];

/// The metrics written as `<metric>.npy` grids by complete product sweeps of the rigid modes.
pub const GRID_METRICS: [&str; 3] = ["deployment_time_s", "separation_m", "hinge_angle_deg"];

/// The grids of an Expand sweep: the deployment time and the final ring's shape and tension.
pub const EXPAND_GRID_METRICS: [&str; 4] = [
    "deployment_time_s",
    "circularity",
    "radius_m",
    "tension_max_n",
];

/// Where the runs' scenario comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum Base {
    /// A built-in preset (`base = "NAME"`).
    Preset(String),
    /// A scenario file (`scenario = "PATH"`), resolved against the sweep file's folder.
    Scenario(PathBuf),
}

/// How the axes combine.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Combine {
    /// Every combination, row-major (first axis slowest).
    Product,
    /// Value `i` of every axis together (axes of equal length).
    Zip,
}

impl Combine {
    fn name(self) -> &'static str {
        match self {
            Combine::Product => "product",
            Combine::Zip => "zip",
        }
    }
}

/// One axis: a scenario key or a group name, and its values.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// Scenario key (`tethers.damping`, `coil[1].mass`) or group (`gamma`, `k*`, ...).
    pub key: String,
    /// The values, in order.
    pub values: Vec<f64>,
}

impl Axis {
    /// Whether the key is a dimensionless group.
    pub fn is_group(&self) -> bool {
        params::is_group(&self.key)
    }
}

/// A parsed sweep file.
#[derive(Debug, Clone)]
pub struct SweepSpec {
    /// The sweep file (named in messages).
    pub path: PathBuf,
    /// The base scenario.
    pub base: Base,
    /// Its TOML text.
    pub base_text: String,
    /// The path naming the base scenario (the file, or `<preset NAME>`); anchors mesh paths.
    pub base_path: PathBuf,
    /// Overrides of every run.
    pub set: Vec<String>,
    /// How the axes combine.
    pub combine: Combine,
    /// The axes.
    pub axes: Vec<Axis>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepFile {
    base: Option<String>,
    scenario: Option<PathBuf>,
    #[serde(default)]
    set: Vec<String>,
    combine: Option<String>,
    #[serde(default)]
    axis: Vec<AxisFile>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct AxisFile {
    key: String,
    values: Option<Vec<f64>>,
    linspace: Option<Vec<f64>>,
    logspace: Option<Vec<f64>>,
}

fn sweep_err(path: &Path, reason: impl Into<String>) -> HoopError {
    HoopError::Scenario {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

fn io_err(path: &Path) -> impl Fn(std::io::Error) -> HoopError + '_ {
    move |source| HoopError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// `[a, b, n]` of linspace/logspace: n a positive integer.
fn range_spec(
    path: &Path,
    j: usize,
    key: &str,
    what: &str,
    v: &[f64],
) -> Result<(f64, f64, usize)> {
    let bad = |why: String| sweep_err(path, format!("`axis[{j}].{what}` (key `{key}`): {why}"));
    let [a, b, n] = v else {
        return Err(bad(format!("expected [a, b, n], got {} numbers", v.len())));
    };
    if !(a.is_finite() && b.is_finite()) {
        return Err(bad("bounds must be finite".into()));
    }
    if !(n.fract() == 0.0 && *n >= 1.0 && *n <= 1e7) {
        return Err(bad(format!(
            "n must be a whole number of values >= 1, got {n}"
        )));
    }
    Ok((*a, *b, *n as usize))
}

fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    if n == 1 {
        return vec![a];
    }
    (0..n)
        .map(|i| {
            if i + 1 == n {
                b
            } else {
                a + (b - a) * i as f64 / (n - 1) as f64
            }
        })
        .collect()
}

impl SweepSpec {
    /// Read a sweep file.
    pub fn read(path: &Path) -> Result<SweepSpec> {
        let text = crate::limits::read_text_capped(path, crate::limits::MAX_TEXT_FILE_BYTES)?;
        Self::from_toml(&text, path)
    }

    /// Parse a sweep file's text (`path` names it in messages and anchors `scenario`).
    pub fn from_toml(text: &str, path: &Path) -> Result<SweepSpec> {
        let f: SweepFile = toml::from_str(text)
            .map_err(|e| sweep_err(path, crate::scenario::toml_message(text, &e)))?;
        let (base, base_text, base_path) = match (f.base, f.scenario) {
            (Some(_), Some(_)) => {
                return Err(sweep_err(
                    path,
                    "`base` and `scenario`: give one of them, not both",
                ))
            }
            (None, None) => {
                return Err(sweep_err(
                    path,
                    "`base`: missing; give `base = \"PRESET\"` or `scenario = \"PATH\"`",
                ))
            }
            (Some(name), None) => {
                let text = crate::scenario::presets::preset(&name).map_err(|e| {
                    let why = match e {
                        HoopError::Parameter { reason, .. } => reason,
                        other => other.to_string(),
                    };
                    sweep_err(
                        path,
                        format!("`base`: {why} (use `scenario = \"PATH\"` for a file)"),
                    )
                })?;
                (
                    Base::Preset(name.clone()),
                    text.to_string(),
                    PathBuf::from(format!("<preset {name}>")),
                )
            }
            (None, Some(p)) => {
                let full = if p.is_absolute() {
                    p.clone()
                } else {
                    path.parent().unwrap_or(Path::new(".")).join(&p)
                };
                let text =
                    crate::limits::read_text_capped(&full, crate::limits::MAX_TEXT_FILE_BYTES)
                        .map_err(|e| sweep_err(path, format!("`scenario`: {e}")))?;
                (Base::Scenario(full.clone()), text, full)
            }
        };
        let combine = match f.combine.as_deref() {
            None | Some("product") => Combine::Product,
            Some("zip") => Combine::Zip,
            Some(other) => {
                return Err(sweep_err(
                    path,
                    format!("`combine`: unknown `{other}`; expected `product` or `zip`"),
                ))
            }
        };
        if f.axis.is_empty() {
            return Err(sweep_err(
                path,
                "`axis`: no [[axis]] given; a sweep needs at least one",
            ));
        }
        let mut axes: Vec<Axis> = Vec::new();
        for (j, a) in f.axis.into_iter().enumerate() {
            let key = a.key.trim().to_string();
            if key.is_empty() {
                return Err(sweep_err(path, format!("`axis[{j}].key`: empty")));
            }
            if key.contains([',', '"', '\n', '\r', '=']) {
                return Err(sweep_err(
                    path,
                    format!("`axis[{j}].key` = `{key}`: a key may not contain `,`, `\"`, `=` or a newline"),
                ));
            }
            if axes.iter().any(|b| b.key == key) {
                return Err(sweep_err(
                    path,
                    format!("`axis[{j}].key` = `{key}`: the same key is on two axes"),
                ));
            }
            let values = match (a.values, a.linspace, a.logspace) {
                (Some(v), None, None) => {
                    if v.is_empty() {
                        return Err(sweep_err(
                            path,
                            format!("`axis[{j}].values` (key `{key}`): empty"),
                        ));
                    }
                    v
                }
                (None, Some(l), None) => {
                    let (a, b, n) = range_spec(path, j, &key, "linspace", &l)?;
                    linspace(a, b, n)
                }
                (None, None, Some(l)) => {
                    let (a, b, n) = range_spec(path, j, &key, "logspace", &l)?;
                    if !(a > 0.0 && b > 0.0) {
                        return Err(sweep_err(
                            path,
                            format!(
                                "`axis[{j}].logspace` (key `{key}`): bounds are values, not \
                                 exponents, and must be > 0, got [{a}, {b}]"
                            ),
                        ));
                    }
                    let mut v: Vec<f64> = linspace(a.ln(), b.ln(), n)
                        .into_iter()
                        .map(f64::exp)
                        .collect();
                    v[0] = a;
                    if n > 1 {
                        v[n - 1] = b;
                    }
                    v
                }
                _ => {
                    return Err(sweep_err(
                        path,
                        format!(
                            "`axis[{j}]` (key `{key}`): give exactly one of `values`, \
                             `linspace`, `logspace`"
                        ),
                    ))
                }
            };
            if let Some(v) = values.iter().find(|v| !v.is_finite()) {
                return Err(sweep_err(
                    path,
                    format!("`axis[{j}]` (key `{key}`): value {v} is not finite"),
                ));
            }
            axes.push(Axis { key, values });
        }
        if combine == Combine::Zip {
            let n0 = axes[0].values.len();
            if let Some(b) = axes.iter().find(|b| b.values.len() != n0) {
                return Err(sweep_err(
                    path,
                    format!(
                        "`combine = \"zip\"`: axes of unequal length: `{}` has {n0} values, \
                         `{}` has {}",
                        axes[0].key,
                        b.key,
                        b.values.len()
                    ),
                ));
            }
        }
        // the run count before any run is planned
        let runs: u128 = match combine {
            Combine::Product => axes.iter().map(|a| a.values.len() as u128).product(),
            Combine::Zip => axes.first().map_or(0, |a| a.values.len() as u128),
        };
        let cap = crate::limits::max_runs()?;
        if runs > cap as u128 {
            return Err(sweep_err(
                path,
                format!(
                    "{runs} runs, more than the limit of {cap} (split the sweep, or set \
                     HOOP_MAX_RUNS to allow more)"
                ),
            ));
        }
        Ok(SweepSpec {
            path: path.to_path_buf(),
            base,
            base_text,
            base_path,
            set: f.set,
            combine,
            axes,
        })
    }

    /// Number of values of each axis.
    pub fn shape(&self) -> Vec<usize> {
        self.axes.iter().map(|a| a.values.len()).collect()
    }

    /// Number of runs.
    pub fn len(&self) -> usize {
        match self.combine {
            Combine::Product => self.shape().iter().product(),
            Combine::Zip => self.axes.first().map_or(0, |a| a.values.len()),
        }
    }

    /// Whether the sweep has no runs (never, for a parsed file).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The value index on every axis of run `i`.
    pub fn indices(&self, i: usize) -> Vec<usize> {
        match self.combine {
            Combine::Zip => vec![i; self.axes.len()],
            Combine::Product => {
                let shape = self.shape();
                let mut idx = vec![0; shape.len()];
                let mut rest = i;
                for (k, n) in shape.iter().enumerate().rev() {
                    idx[k] = rest % n;
                    rest /= n;
                }
                idx
            }
        }
    }

    /// The header of `results.csv`.
    pub fn columns(&self) -> Vec<String> {
        header(self.axes.iter().map(|a| a.key.as_str()))
    }
}

/// The SI unit suffix of a scenario key for column names (`tethers.stiffness` →
/// `tethers.stiffness_n_m`); none for groups, counts and keys whose name carries the unit.
pub fn key_unit(key: &str) -> Option<&'static str> {
    if params::is_group(key) {
        return None;
    }
    let (table, last) = match key.rsplit_once('.') {
        Some((t, l)) => (t, l),
        None => ("", key),
    };
    let coil = table.starts_with("coil");
    Some(match last {
        "current" | "max_current" => "a",
        "max_slew" => "a_s",
        "radius" | "wire_radius" | "length" | "arm" | "panel_length" | "center"
        | "attach_radius" | "stop_separation" | "natural_radius" | "fold_gap" => "m",
        "width" | "thickness" if table.ends_with("tape") => "m",
        "modulus" if table.ends_with("tape") => "pa",
        "density" if table.ends_with("tape") => "kg_m3",
        "mass" | "panel_mass" => "kg",
        "linear_density" | "payload_density" => "kg_m",
        "t_end" | "output_every" | "dt_max" | "steady_hold" => "s",
        "initial_velocity" => "m_s",
        "initial_angular_velocity" => "rad_s",
        "youngs_modulus" => "pa",
        "cross_section" => "m2",
        "bending_stiffness" | "bending_stiffness_out" | "torsional_stiffness" => "n_m2",
        "twist_viscosity" => "n_m2_s",
        "shape_damping" => "per_s",
        "contact_damping" => "n_s_m2",
        "axial_damping" => "n_s",
        "stiffness" if table == "tethers" => "n_m",
        "stiffness" if table == "hinge" => "n_m_rad",
        "damping" if table == "tethers" => "kg_s",
        "damping" if table == "hinge" => "n_m_s_rad",
        "damping" if coil => "n_m2_s",
        _ => return None,
    })
}

fn header<'a>(keys: impl Iterator<Item = &'a str>) -> Vec<String> {
    std::iter::once("run".to_string())
        .chain(keys.map(|k| match key_unit(k) {
            Some(u) => format!("{k}_{u}"),
            None => k.to_string(),
        }))
        .chain(METRIC_COLUMNS.iter().map(|s| s.to_string()))
        .collect()
}

/// One planned run.
#[derive(Debug, Clone)]
pub struct RunPlan {
    /// Run index (0-based, row-major).
    pub index: usize,
    /// The value of every axis.
    pub values: Vec<f64>,
    /// The `--set` overrides realising it (fixed `set`, scenario-key axes, group axes).
    pub sets: Vec<String>,
    /// The resulting scenario (validated: it builds).
    pub scenario: Scenario,
}

/// A value as a TOML literal: whole numbers as integers (so integer keys such as `coil.nodes`
/// can be swept; the overrides turn them into floats elsewhere), others exactly (`{:?}`).
fn toml_number(v: f64) -> String {
    if v.fract() == 0.0 && v.abs() < 9.0e15 {
        format!("{}", v as i64)
    } else {
        format!("{v:?}")
    }
}

fn describe(spec: &SweepSpec, values: &[f64]) -> String {
    spec.axes
        .iter()
        .zip(values)
        .map(|(a, v)| format!("{} = {v:?}", a.key))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Plan every run of a sweep: the overrides of each, checked by building its scenario. Errors
/// name the sweep file and the key (and the run, for values rejected by the scenario).
pub fn plan(spec: &SweepSpec) -> Result<Vec<RunPlan>> {
    let path = &spec.path;
    let parse = |sets: &[String]| Scenario::from_toml_with(&spec.base_text, &spec.base_path, sets);
    let base = parse(&spec.set).map_err(|e| sweep_err(path, format!("`set`: {e}")))?;
    // every scenario-key axis alone, with its first value: unknown keys are named here
    for (j, a) in spec.axes.iter().enumerate() {
        if a.is_group() {
            params::to_sets(&base, &spec.base_path, &a.key, a.values[0])
                .map_err(|e| sweep_err(path, format!("`axis[{j}].key` = `{}`: {e}", a.key)))?;
            continue;
        }
        let mut sets = spec.set.clone();
        sets.push(format!("{}={}", a.key, toml_number(a.values[0])));
        parse(&sets).map_err(|e| sweep_err(path, format!("`axis[{j}].key` = `{}`: {e}", a.key)))?;
    }
    (0..spec.len())
        .map(|i| {
            let idx = spec.indices(i);
            let values: Vec<f64> = spec
                .axes
                .iter()
                .zip(&idx)
                .map(|(a, &k)| a.values[k])
                .collect();
            let run_err = |e: HoopError| {
                sweep_err(path, format!("run {i} ({}): {e}", describe(spec, &values)))
            };
            let mut sets = spec.set.clone();
            for (a, v) in spec.axes.iter().zip(&values) {
                if !a.is_group() {
                    sets.push(format!("{}={}", a.key, toml_number(*v)));
                }
            }
            let mut scen = parse(&sets).map_err(run_err)?;
            for (j, (a, v)) in spec.axes.iter().zip(&values).enumerate() {
                if a.is_group() {
                    let extra =
                        params::to_sets(&scen, &spec.base_path, &a.key, *v).map_err(|e| {
                            sweep_err(
                                path,
                                format!(
                                    "`axis[{j}].key` = `{}` (run {i}, value {v:?}): {e}",
                                    a.key
                                ),
                            )
                        })?;
                    sets.extend(extra);
                    scen = parse(&sets).map_err(run_err)?;
                }
            }
            if scen.mode == Mode::Expand {
                crate::scenario::build::build_expand(&scen, &spec.base_path).map_err(run_err)?;
            } else {
                crate::scenario::build::build_rigid(&scen, &spec.base_path).map_err(run_err)?;
            }
            Ok(RunPlan {
                index: i,
                values,
                sets,
                scenario: scen,
            })
        })
        .collect()
}

/// What [`run_sweep`] did.
#[derive(Debug, Clone)]
pub struct SweepOutcome {
    /// Runs in the whole sweep.
    pub runs: usize,
    /// Runs in this shard (all runs without a shard).
    pub shard_runs: usize,
    /// Runs of this shard found in `results.csv` and skipped.
    pub skipped: usize,
    /// Runs simulated now.
    pub ran: usize,
    /// Of those, how many diverged.
    pub diverged: usize,
    /// Whether `results.csv` now holds every run of the sweep.
    pub complete: bool,
    /// Stopped by the stop flag (Ctrl-C, SIGTERM) before every run of the shard was done: the
    /// runs done are kept, the same command finishes the others.
    pub interrupted: bool,
    /// `OUT/results.csv`.
    pub results: PathBuf,
    /// The grids written (complete product sweeps).
    pub grids: Vec<PathBuf>,
}

/// What [`merge`] did.
#[derive(Debug, Clone)]
pub struct MergeOutcome {
    /// Runs in the whole sweep.
    pub runs: usize,
    /// Distinct runs found in the inputs.
    pub rows: usize,
    /// Whether every run was found.
    pub complete: bool,
    /// `OUT/results.csv`.
    pub results: PathBuf,
    /// The grids written (complete product sweeps).
    pub grids: Vec<PathBuf>,
}

/// `sweep.json`: what identifies a sweep's output (axis values as exact decimal strings).
fn manifest(spec: &SweepSpec, shard: Option<(usize, usize)>, expand: bool) -> serde_json::Value {
    let base = match &spec.base {
        Base::Preset(n) => serde_json::json!({ "preset": n }),
        Base::Scenario(p) => serde_json::json!({ "scenario": p.display().to_string() }),
    };
    serde_json::json!({
        "sweep": spec.path.display().to_string(),
        "base": base,
        "set": spec.set,
        "combine": spec.combine.name(),
        "axes": spec.axes.iter().map(|a| serde_json::json!({
            "key": a.key,
            // a dimensionless group is realised by varying this one dimensional key
            "varies": params::varied_key(&a.key),
            "values": a.values.iter().map(|v| format!("{v:?}")).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
        "runs": spec.len(),
        "shard": shard.map(|(i, n)| format!("{i}/{n}")),
        // which grids `finish` writes (the mode follows from the base and the overrides)
        "mode": if expand { "expand" } else { "rigid" },
    })
}

/// The fields that must agree between outputs of the same sweep.
fn identity(m: &serde_json::Value) -> serde_json::Value {
    let mut m = m.clone();
    if let Some(o) = m.as_object_mut() {
        o.remove("sweep");
        o.remove("shard");
    }
    m
}

/// The shape of a sweep's table: what `results.csv` and the grids need besides the rows (read
/// from `sweep.json`, or [`Layout::of`] a sweep file).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Layout {
    /// The axis keys, in file order.
    pub keys: Vec<String>,
    /// Number of values of each axis.
    pub shape: Vec<usize>,
    /// Runs in the whole sweep.
    pub runs: usize,
    /// `combine = "product"` (the grids are written only then).
    pub product: bool,
    /// An Expand sweep: [`EXPAND_GRID_METRICS`], else [`GRID_METRICS`].
    pub expand: bool,
}

impl Layout {
    /// The layout of a parsed sweep; `expand`: its runs are Expand runs.
    pub fn of(spec: &SweepSpec, expand: bool) -> Layout {
        Layout {
            keys: spec.axes.iter().map(|a| a.key.clone()).collect(),
            shape: spec.shape(),
            runs: spec.len(),
            product: spec.combine == Combine::Product,
            expand,
        }
    }

    /// The header of `results.csv`.
    pub fn columns(&self) -> Vec<String> {
        header(self.keys.iter().map(String::as_str))
    }
}

fn layout(path: &Path, m: &serde_json::Value) -> Result<Layout> {
    let bad = || {
        sweep_err(
            path,
            "not a sweep manifest (missing `axes`, `runs` or `combine`)",
        )
    };
    let axes = m.get("axes").and_then(|a| a.as_array()).ok_or_else(bad)?;
    let mut keys = Vec::new();
    let mut shape = Vec::new();
    for a in axes {
        keys.push(
            a.get("key")
                .and_then(|k| k.as_str())
                .ok_or_else(bad)?
                .to_string(),
        );
        shape.push(
            a.get("values")
                .and_then(|v| v.as_array())
                .ok_or_else(bad)?
                .len(),
        );
    }
    let runs = m.get("runs").and_then(|r| r.as_u64()).ok_or_else(bad)? as usize;
    let product = m.get("combine").and_then(|c| c.as_str()).ok_or_else(bad)? == "product";
    // manifests before the field: the rigid grids
    let expand = m.get("mode").and_then(|c| c.as_str()) == Some("expand");
    Ok(Layout {
        keys,
        shape,
        runs,
        product,
        expand,
    })
}

fn read_manifest(dir: &Path) -> Result<Option<serde_json::Value>> {
    let p = dir.join("sweep.json");
    if !p.exists() {
        return Ok(None);
    }
    let text = std::fs::read_to_string(&p).map_err(io_err(&p))?;
    serde_json::from_str(&text)
        .map(Some)
        .map_err(|e| sweep_err(&p, format!("not valid JSON: {e}")))
}

fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    std::fs::write(&tmp, bytes).map_err(io_err(&tmp))?;
    std::fs::rename(&tmp, path).map_err(io_err(path))
}

/// Rows of a `results.csv` by run index (the first of duplicates kept). A last line without its
/// newline (cut by an interruption) is dropped. Missing file: no rows.
fn read_results(path: &Path, columns: &[String], runs: usize) -> Result<BTreeMap<usize, String>> {
    let mut rows = BTreeMap::new();
    if !path.exists() {
        return Ok(rows);
    }
    let text = std::fs::read_to_string(path).map_err(io_err(path))?;
    let complete_text = match text.rfind('\n') {
        Some(k) => &text[..=k],
        None => "",
    };
    let mut lines = complete_text.lines();
    let Some(head) = lines.next() else {
        return Ok(rows);
    };
    let want = columns.join(",");
    if head != want {
        return Err(sweep_err(
            path,
            format!(
                "columns `{head}` differ from this sweep's `{want}`: written by another sweep; \
                 use another output folder"
            ),
        ));
    }
    for (n, line) in lines.enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let cells: Vec<&str> = line.split(',').collect();
        let bad = |why: String| sweep_err(path, format!("line {}: {why}", n + 2));
        if cells.len() != columns.len() {
            return Err(bad(format!(
                "{} cells, expected {}",
                cells.len(),
                columns.len()
            )));
        }
        let i: usize = cells[0]
            .parse()
            .map_err(|_| bad(format!("`run` = `{}` is not a run index", cells[0])))?;
        if i >= runs {
            return Err(bad(format!("run {i} is outside this sweep's {runs} runs")));
        }
        rows.entry(i).or_insert_with(|| line.to_string());
    }
    Ok(rows)
}

/// The text of a `results.csv`: the header, then the rows in run order, each line ended by a
/// newline. Every writer of the file (the sweep, [`merge`], [`collect`]) goes through here.
fn results_text(columns: &[String], rows: &BTreeMap<usize, String>) -> String {
    let mut s = columns.join(",");
    s.push('\n');
    for r in rows.values() {
        s.push_str(r);
        s.push('\n');
    }
    s
}

fn write_results(path: &Path, columns: &[String], rows: &BTreeMap<usize, String>) -> Result<()> {
    write_atomic(path, results_text(columns, rows).as_bytes())
}

fn opt(v: Option<f64>) -> String {
    v.map(|x| format!("{x:?}")).unwrap_or_default()
}

fn status_name(s: Status) -> &'static str {
    match s {
        Status::Finished => "finished",
        Status::Interrupted => "interrupted",
        Status::Diverged => "diverged",
    }
}

/// A `results.csv` line: the run index, the axis values, then the cells of [`METRIC_COLUMNS`].
fn join_row(index: usize, values: &[f64], metrics: [String; METRIC_COLUMNS.len()]) -> String {
    std::iter::once(index.to_string())
        .chain(values.iter().map(|v| format!("{v:?}")))
        .chain(metrics)
        .collect::<Vec<_>>()
        .join(",")
}

fn row(index: usize, values: &[f64], m: &RigidSummary) -> String {
    let e = String::new;
    join_row(
        index,
        values,
        [
            status_name(m.status).to_string(),
            m.steady.to_string(),
            opt(m.deployment_time_s),
            format!("{:?}", m.final_state.separation_m),
            opt(m.final_state.hinge_angle_deg),
            format!("{:?}", m.peak.separation_m),
            opt(m.peak.hinge_angle_deg),
            opt(m.separation_time_s),
            m.steps.to_string(),
            format!("{:?}", m.energy_balance_error_rel),
            e(),
            e(),
            e(),
            e(),
            e(),
            e(),
            e(),
        ],
    )
}

/// A row of an Expand run from its summary (`NaN` and absent values stay empty).
fn expand_row(index: usize, values: &[f64], sum: &ExpandSummary) -> String {
    let num = |v: f64| opt(v.is_finite().then_some(v));
    let (f, e) = (&sum.final_state, String::new);
    join_row(
        index,
        values,
        [
            status_name(sum.status).to_string(),
            sum.steady.to_string(),
            opt(sum.deployment_time_s),
            e(),
            e(),
            e(),
            e(),
            e(),
            sum.steps.to_string(),
            num(sum.energy_balance_error_rel),
            num(f.circularity),
            num(f.radius_m),
            num(f.tension_max_n),
            num(sum.peak_curvature_per_m),
            opt(sum.min_clearance_m),
            opt(sum.opening_time_90_s),
            opt(sum.opening_time_99_s),
        ],
    )
}

/// Write `results.csv` sorted and, when complete and a product, the grids.
fn finish(
    out: &Path,
    columns: &[String],
    lay: &Layout,
    rows: &BTreeMap<usize, String>,
) -> Result<(bool, Vec<PathBuf>)> {
    let results = out.join("results.csv");
    write_results(&results, columns, rows)?;
    let complete = rows.len() == lay.runs && (0..lay.runs).all(|i| rows.contains_key(&i));
    let mut grids = Vec::new();
    if complete && lay.product {
        let metrics: &[&str] = if lay.expand {
            &EXPAND_GRID_METRICS
        } else {
            &GRID_METRICS
        };
        for &metric in metrics {
            let col = columns
                .iter()
                .position(|c| c == metric)
                .ok_or_else(|| sweep_err(&results, format!("no column `{metric}`")))?;
            let mut data = Vec::with_capacity(lay.runs);
            for (i, r) in rows {
                let cell = r.split(',').nth(col).unwrap_or("");
                data.push(if cell.is_empty() {
                    f64::NAN
                } else {
                    cell.parse().map_err(|_| {
                        sweep_err(
                            &results,
                            format!("run {i}: `{metric}` = `{cell}` is not a number"),
                        )
                    })?
                });
            }
            let p = out.join(format!("{metric}.npy"));
            write_npy(&p, &lay.shape, &data)?;
            grids.push(p);
        }
    }
    Ok((complete, grids))
}

/// Run a sweep (or one shard of it) into `out`, with `jobs` threads (0: one per core), skipping
/// runs already in `out/results.csv`. `progress(done, total)` is called with this shard's
/// counts at the start and after every run. A shard is `(I, N)`, `1 <= I <= N`.
pub fn run_sweep(
    sweep_path: &Path,
    out: &Path,
    jobs: usize,
    shard: Option<(usize, usize)>,
    progress: impl Fn(usize, usize) + Sync,
) -> Result<SweepOutcome> {
    run_sweep_with(sweep_path, &[], out, jobs, shard, progress)
}

/// [`run_sweep`] with overrides `sets` (`KEY=VALUE`, `hoop sweep --set`) applied to every run
/// after the sweep file's `set`; they are part of the sweep's identity in `sweep.json`.
pub fn run_sweep_with(
    sweep_path: &Path,
    sets: &[String],
    out: &Path,
    jobs: usize,
    shard: Option<(usize, usize)>,
    progress: impl Fn(usize, usize) + Sync,
) -> Result<SweepOutcome> {
    let never = AtomicBool::new(false);
    run_sweep_until(sweep_path, sets, out, (jobs, shard), &never, progress)
}

/// [`run_sweep_with`] that stops taking new runs once `stop` is set (the runs under way
/// finish and are kept; [`SweepOutcome::interrupted`]). The output folder is locked while the
/// sweep writes it; a folder that holds a run is refused.
pub fn run_sweep_until(
    sweep_path: &Path,
    sets: &[String],
    out: &Path,
    (jobs, shard): (usize, Option<(usize, usize)>),
    stop: &AtomicBool,
    progress: impl Fn(usize, usize) + Sync,
) -> Result<SweepOutcome> {
    // 0: one per core
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let jobs = if jobs == 0 { cores } else { jobs };
    if jobs > crate::limits::MAX_JOBS {
        return Err(HoopError::param(
            "--jobs",
            format!(
                "{jobs} parallel runs: give 1 to {} (this machine has {cores} cores)",
                crate::limits::MAX_JOBS
            ),
        ));
    }
    if let Some((i, n)) = shard {
        if n == 0 || i == 0 || i > n {
            return Err(HoopError::param(
                "--shard",
                format!("I/N needs 1 <= I <= N, got {i}/{n}"),
            ));
        }
    }
    let mut spec = SweepSpec::read(sweep_path)?;
    spec.set.extend(sets.iter().cloned());
    if crate::run::holds_run(out) {
        return Err(sweep_err(
            out,
            "the folder holds a run (checkpoint.json, summary.json or scenario.toml): choose \
             another folder for a sweep",
        ));
    }
    let _lock = crate::run::FolderLock::take(out, "sweep")?;
    let _live = LiveMarker::write(out, jobs, shard)?;
    let plans = plan(&spec)?;
    let runs = spec.len();
    let columns = spec.columns();
    std::fs::create_dir_all(out).map_err(io_err(out))?;
    let expand = plans.iter().any(|p| p.scenario.mode == Mode::Expand);
    let man = manifest(&spec, shard, expand);
    if let Some(old) = read_manifest(out)? {
        if identity(&old) != identity(&man) {
            return Err(sweep_err(
                &out.join("sweep.json"),
                format!(
                    "written by another sweep (base, set, combine or axes differ from {}); \
                     use another output folder",
                    sweep_path.display()
                ),
            ));
        }
    }
    let lay = layout(sweep_path, &man)?;
    let text = serde_json::to_string_pretty(&man)
        .map_err(|e| sweep_err(sweep_path, format!("manifest: {e}")))?;
    write_atomic(&out.join("sweep.json"), text.as_bytes())?;
    let results = out.join("results.csv");
    let existing = read_results(&results, &columns, runs)?;
    let mine: Vec<&RunPlan> = plans
        .iter()
        .filter(|p| shard.is_none_or(|(i, n)| p.index % n == i - 1))
        .collect();
    let todo: Vec<&RunPlan> = mine
        .iter()
        .copied()
        .filter(|p| !existing.contains_key(&p.index))
        .collect();
    let shard_runs = mine.len();
    let skipped = shard_runs - todo.len();
    write_results(&results, &columns, &existing)?;
    let file = std::fs::OpenOptions::new()
        .append(true)
        .open(&results)
        .map_err(io_err(&results))?;
    let state = Mutex::new((file, existing));
    let done = AtomicUsize::new(skipped);
    let diverged = AtomicUsize::new(0);
    progress(skipped, shard_runs);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.min(todo.len()).max(1))
        .build()
        .map_err(|e| HoopError::param("--jobs", e.to_string()))?;
    // a shared queue: each of the `jobs` rayon tasks takes the next run when it is free. Run
    // costs differ by 1000x (nearly undamped corners run to t_end), so a static split of the
    // index range leaves one thread with all the slow runs.
    let next = AtomicUsize::new(0);
    let first_error: Mutex<Option<HoopError>> = Mutex::new(None);
    let one = |p: &RunPlan| -> Result<()> {
        let run_err = |e: HoopError| {
            sweep_err(
                sweep_path,
                format!("run {} ({}): {e}", p.index, describe(&spec, &p.values)),
            )
        };
        // the run as `hoop run` does it, without files ([`simulate_run`]); a diverged Expand
        // run leaves its summary in OUT/run_NNNNN (rerun it with `hoop run` for its frames)
        let done_run =
            simulate_run(p.index, &p.values, &p.scenario, &spec.base_path).map_err(run_err)?;
        if done_run.status == Status::Diverged {
            diverged.fetch_add(1, Ordering::Relaxed);
            if let Some(sum) = &done_run.expand {
                let dir = out.join(format!("run_{:05}", p.index));
                std::fs::create_dir_all(&dir).map_err(io_err(&dir))?;
                let json = serde_json::to_value(sum)
                    .map_err(|e| sweep_err(&dir, format!("summary: {e}")))?;
                crate::run::output::write_json(&dir.join("summary.json"), &json)?;
            }
        }
        let line = done_run.line;
        {
            let mut g = state.lock().unwrap_or_else(|e| e.into_inner());
            g.0.write_all(format!("{line}\n").as_bytes())
                .map_err(io_err(&results))?;
            g.1.insert(p.index, line);
        }
        progress(done.fetch_add(1, Ordering::Relaxed) + 1, shard_runs);
        Ok(())
    };
    pool.scope(|sc| {
        for _ in 0..pool.current_num_threads() {
            sc.spawn(|_| loop {
                let failed = first_error.lock().map(|e| e.is_some()).unwrap_or(true);
                if failed || stop.load(Ordering::Relaxed) {
                    break;
                }
                let i = next.fetch_add(1, Ordering::Relaxed);
                if i >= todo.len() {
                    break;
                }
                if let Err(e) = one(todo[i]) {
                    if let Ok(mut g) = first_error.lock() {
                        g.get_or_insert(e);
                    }
                }
            });
        }
    });
    let outcome: Result<()> = match first_error.into_inner().unwrap_or(None) {
        Some(e) => Err(e),
        None => Ok(()),
    };
    let (file, rows) = state.into_inner().unwrap_or_else(|e| e.into_inner());
    drop(file);
    let (complete, grids) = finish(out, &columns, &lay, &rows)?;
    outcome?;
    let interrupted = stop.load(Ordering::Relaxed) && done.load(Ordering::Relaxed) < shard_runs;
    Ok(SweepOutcome {
        interrupted,
        runs,
        shard_runs,
        skipped,
        ran: done.load(Ordering::Relaxed) - skipped,
        diverged: diverged.into_inner(),
        complete,
        results,
        grids,
    })
}

// ------------------------------------------------------------------------------------------
// the sweep for any executor: plan → specifications, run one → its row, rows → results.csv
// (Python's hoop.sweep_plan / run_spec / sweep_collect; Dask, Ray, concurrent.futures)

/// One run of a sweep as plain data, enough to run it anywhere ([`run_spec`]): the scenario is
/// the base text with the run's overrides, parsed as [`plan`] parses it.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSpec {
    /// Run index (0-based, row-major), its row's `run` cell.
    pub index: usize,
    /// The value of every axis (the row's axis cells).
    pub values: Vec<f64>,
    /// The `--set` overrides of the run ([`RunPlan::sets`]).
    pub sets: Vec<String>,
    /// The base scenario's TOML text ([`SweepSpec::base_text`]).
    pub base_toml: String,
    /// The path naming the base scenario (a file, or `<preset NAME>`): anchors mesh paths and
    /// names it in messages.
    pub base_path: PathBuf,
}

/// A run done: its `results.csv` line (without the newline) and status.
#[derive(Debug, Clone)]
pub struct RunRow {
    /// Run index.
    pub index: usize,
    /// The line: `run`, the axis values, then [`METRIC_COLUMNS`].
    pub line: String,
    /// How the run ended (a sweep records `finished` or `diverged`).
    pub status: Status,
    /// An Expand run's summary (the sweep keeps a diverged one in `OUT/run_NNNNN`).
    pub expand: Option<Box<ExpandSummary>>,
}

/// Simulate run `index` (axis `values`) of scenario `scen` as the sweep does, without files:
/// Expand with [`crate::run::expand::simulate`] (the output schedule and steady test of `hoop
/// run`), the rigid modes with [`crate::run::rigid::simulate`].
fn simulate_run(index: usize, values: &[f64], scen: &Scenario, base_path: &Path) -> Result<RunRow> {
    if scen.mode == Mode::Expand {
        let prob = crate::scenario::build::build_expand(scen, base_path)?;
        let mut memory = crate::run::Memory::default();
        let sum = crate::run::expand::simulate(&prob, &mut memory, |_| {})?;
        Ok(RunRow {
            index,
            line: expand_row(index, values, &sum),
            status: sum.status,
            expand: Some(Box::new(sum)),
        })
    } else {
        let prob = crate::scenario::build::build_rigid(scen, base_path)?;
        let m = crate::run::rigid::simulate(&prob)?;
        Ok(RunRow {
            index,
            line: row(index, values, &m),
            status: m.status,
            expand: None,
        })
    }
}

/// Plan a sweep for another executor: its [`Layout`] and one [`RunSpec`] per run, in run order
/// (every run's scenario built and checked, as `hoop sweep` does before running any).
pub fn run_specs(spec: &SweepSpec) -> Result<(Layout, Vec<RunSpec>)> {
    let plans = plan(spec)?;
    let expand = plans.iter().any(|p| p.scenario.mode == Mode::Expand);
    let specs = plans
        .into_iter()
        .map(|p| RunSpec {
            index: p.index,
            values: p.values,
            sets: p.sets,
            base_toml: spec.base_text.clone(),
            base_path: spec.base_path.clone(),
        })
        .collect();
    Ok((Layout::of(spec, expand), specs))
}

/// Run one [`RunSpec`]: the same scenario and simulation as the run of `hoop sweep`, so its
/// line is the CLI's byte for byte. Errors name the run and its overrides.
pub fn run_spec(s: &RunSpec) -> Result<RunRow> {
    let err = |e: HoopError| {
        sweep_err(
            &s.base_path,
            format!("run {} ({}): {e}", s.index, s.sets.join(" ")),
        )
    };
    let scen = Scenario::from_toml_with(&s.base_toml, &s.base_path, &s.sets).map_err(err)?;
    simulate_run(s.index, &s.values, &scen, &s.base_path).map_err(err)
}

/// What [`collect`] built.
#[derive(Debug, Clone)]
pub struct Collected {
    /// The text of `results.csv`, as `hoop sweep` writes it.
    pub text: String,
    /// Distinct runs among the rows.
    pub rows: usize,
    /// Whether every run of the sweep is there.
    pub complete: bool,
    /// The files written (with an output folder): `results.csv`, then the grids of a complete
    /// product sweep.
    pub files: Vec<PathBuf>,
}

/// Build `results.csv` from rows done anywhere (`(index, line)`, any order; a run given twice
/// must have the same line, as a retried task has): the same text as `hoop sweep`'s, and with
/// `out` the folder's `results.csv` and grids as the sweep writes them (not `sweep.json`).
pub fn collect(
    lay: &Layout,
    rows: impl IntoIterator<Item = (usize, String)>,
    out: Option<&Path>,
) -> Result<Collected> {
    let columns = lay.columns();
    let here = Path::new("<results>");
    let mut table: BTreeMap<usize, String> = BTreeMap::new();
    for (i, line) in rows {
        let bad = |why: String| sweep_err(here, format!("run {i}: {why}"));
        if i >= lay.runs {
            return Err(bad(format!("outside the sweep's {} runs", lay.runs)));
        }
        if line.contains(['\n', '\r']) {
            return Err(bad("the row holds a line break".into()));
        }
        let cells: Vec<&str> = line.split(',').collect();
        if cells.len() != columns.len() {
            return Err(bad(format!(
                "{} cells, expected {} (`{}`)",
                cells.len(),
                columns.len(),
                columns.join(",")
            )));
        }
        if cells[0] != i.to_string() {
            return Err(bad(format!("the row is of run `{}`", cells[0])));
        }
        match table.get(&i) {
            Some(prev) if *prev != line => {
                return Err(bad("given twice with different rows".into()));
            }
            Some(_) => {}
            None => {
                table.insert(i, line);
            }
        }
    }
    let complete = table.len() == lay.runs;
    let text = results_text(&columns, &table);
    let mut files = Vec::new();
    if let Some(out) = out {
        std::fs::create_dir_all(out).map_err(io_err(out))?;
        let (_, grids) = finish(out, &columns, lay, &table)?;
        files.push(out.join("results.csv"));
        files.extend(grids);
    }
    Ok(Collected {
        text,
        rows: table.len(),
        complete,
        files,
    })
}

// ------------------------------------------------------------------------------------------
// status across shard folders (`hoop sweep status DIR...`)

/// `OUT/.hoop.sweep`: written while a sweep works in a folder (beside the folder lock), so
/// that [`status`] can tell a live sweep from a stopped one: the process, the host it runs on
/// and its number of parallel runs. Removed when the sweep ends; a sweep killed outright
/// leaves it, and its process is then gone.
pub const LIVE_MARKER: &str = ".hoop.sweep";

struct LiveMarker {
    path: PathBuf,
}

/// This machine's host name (Linux: the kernel's; elsewhere `$HOSTNAME`), `?` when unknown.
fn host_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .or_else(|| std::env::var("HOSTNAME").ok())
        .map(|h| h.trim().to_string())
        .filter(|h| !h.is_empty())
        .unwrap_or_else(|| "?".into())
}

impl LiveMarker {
    fn write(out: &Path, jobs: usize, shard: Option<(usize, usize)>) -> Result<LiveMarker> {
        let path = out.join(LIVE_MARKER);
        let text = serde_json::json!({
            "pid": std::process::id(),
            "host": host_name(),
            "jobs": jobs,
            "shard": shard.map(|(i, n)| format!("{i}/{n}")),
        })
        .to_string();
        write_atomic(&path, text.as_bytes())?;
        Ok(LiveMarker { path })
    }
}

impl Drop for LiveMarker {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

/// The sweep working in a folder, from its [`LIVE_MARKER`].
#[derive(Debug, Clone, Serialize, PartialEq, Eq)]
pub struct LiveSweep {
    /// Its process id.
    pub pid: u32,
    /// The host it runs on.
    pub host: String,
    /// Its parallel runs.
    pub jobs: usize,
    /// Whether the process was seen alive: `Some(true)`/`Some(false)` on the same host,
    /// `None` on another host (not checkable from here; taken as alive).
    pub alive: Option<bool>,
}

fn live_sweep(dir: &Path) -> Option<LiveSweep> {
    let text = std::fs::read_to_string(dir.join(LIVE_MARKER)).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    let pid = u32::try_from(v.get("pid")?.as_u64()?).ok()?;
    let host = v.get("host")?.as_str()?.to_string();
    let jobs = usize::try_from(v.get("jobs")?.as_u64()?).ok()?.max(1);
    let alive = (host == host_name()).then(|| Path::new(&format!("/proc/{pid}")).exists());
    Some(LiveSweep {
        pid,
        host,
        jobs,
        alive,
    })
}

/// One folder in a [`SweepStatus`].
#[derive(Debug, Clone, Serialize)]
pub struct FolderStatus {
    /// The folder.
    pub dir: PathBuf,
    /// Its shard `(I, N)`, `None` for an unsharded sweep or a merge.
    pub shard: Option<(usize, usize)>,
    /// Runs of its shard (of the sweep without a shard).
    pub shard_runs: usize,
    /// Rows in its `results.csv`.
    pub done: usize,
    /// Of those, runs that did not finish (status `diverged`).
    pub failed: usize,
    /// The sweep working in it, if its marker is there (alive or not).
    pub live: Option<LiveSweep>,
}

/// Which runs of a sweep are done, failed, running, queued or missing across its folders.
#[derive(Debug, Clone, Serialize)]
pub struct SweepStatus {
    /// Runs in the whole sweep.
    pub runs: usize,
    /// The folders, in the order given.
    pub folders: Vec<FolderStatus>,
    /// Runs with a row in some folder's `results.csv` (failed ones included).
    pub done: Vec<usize>,
    /// Of `done`, runs whose row's status is not `finished` (`diverged`): a rerun does not redo
    /// them (rerun one with `hoop run` to see why).
    pub failed: Vec<usize>,
    /// Runs without a row that a live sweep is simulating now: it takes its runs in index
    /// order, `jobs` at a time, so these are the first `jobs` of its missing ones.
    pub running: Vec<usize>,
    /// Runs without a row that a live sweep will take when a slot frees.
    pub queued: Vec<usize>,
    /// Runs without a row that no live sweep will do: rerun their shard (the same command).
    pub missing: Vec<usize>,
    /// The shard count common to the folders, if they are shards of one count: then
    /// `missing` runs belong to shard `i % N + 1`.
    pub shards: Option<usize>,
}

impl SweepStatus {
    /// Every run has a row.
    pub fn complete(&self) -> bool {
        self.done.len() == self.runs
    }
}

fn parse_shard_text(s: &str) -> Option<(usize, usize)> {
    let (i, n) = s.split_once('/')?;
    Some((i.parse().ok()?, n.parse().ok()?))
}

/// Read the folders of one sweep (each with `sweep.json`, as [`merge`] takes them) and say
/// which runs are done, failed, running, queued or missing. Folders of different sweeps are
/// refused. Reads only; safe while sweeps write (a row being written is not yet counted).
pub fn status(dirs: &[PathBuf]) -> Result<SweepStatus> {
    let Some(first) = dirs.first() else {
        return Err(HoopError::param("DIR", "status needs at least one folder"));
    };
    let mut man0: Option<serde_json::Value> = None;
    let mut lay: Option<Layout> = None;
    let mut done: BTreeMap<usize, bool> = BTreeMap::new();
    let mut folders = Vec::new();
    // per folder: its shard and the live sweep in it, for the runs without a row
    let mut live_shards: Vec<(Option<(usize, usize)>, usize)> = Vec::new();
    for d in dirs {
        let mp = d.join("sweep.json");
        let m = read_manifest(d)?
            .ok_or_else(|| sweep_err(&mp, "missing: not the output folder of `hoop sweep`"))?;
        match &man0 {
            None => {
                lay = Some(layout(&mp, &m)?);
                man0 = Some(m.clone());
            }
            Some(m0) if identity(m0) != identity(&m) => {
                return Err(sweep_err(
                    &mp,
                    format!(
                        "from another sweep than {} (base, set, combine or axes differ)",
                        first.join("sweep.json").display()
                    ),
                ));
            }
            Some(_) => {}
        }
        let Some(l) = lay.as_ref() else {
            return Err(HoopError::param("DIR", "status needs at least one folder"));
        };
        let columns = l.columns();
        let status_col = columns.iter().position(|c| c == "status").unwrap_or(0);
        let shard = match m.get("shard") {
            Some(serde_json::Value::String(t)) => Some(
                parse_shard_text(t)
                    .filter(|&(i, n)| n >= 1 && (1..=n).contains(&i))
                    .ok_or_else(|| sweep_err(&mp, format!("`shard` = `{t}` is not I/N")))?,
            ),
            _ => None,
        };
        let rows = read_results(&d.join("results.csv"), &columns, l.runs)?;
        let mut failed = 0;
        for (i, r) in &rows {
            let ok = r.split(',').nth(status_col) == Some("finished");
            failed += usize::from(!ok);
            done.entry(*i).or_insert(ok);
        }
        let shard_runs = match shard {
            Some((i, n)) => (0..l.runs).filter(|k| k % n == i - 1).count(),
            None => l.runs,
        };
        let live = live_sweep(d);
        if let Some(ls) = &live {
            if ls.alive != Some(false) {
                live_shards.push((shard, ls.jobs));
            }
        }
        folders.push(FolderStatus {
            dir: d.clone(),
            shard,
            shard_runs,
            done: rows.len(),
            failed,
            live,
        });
    }
    let runs = lay.map_or(0, |l| l.runs);
    let (mut running, mut queued, mut missing) = (Vec::new(), Vec::new(), Vec::new());
    let mut taken = vec![0usize; live_shards.len()];
    for i in (0..runs).filter(|i| !done.contains_key(i)) {
        let owner = live_shards
            .iter()
            .position(|(sh, _)| sh.is_none_or(|(k, n)| i % n == k - 1));
        match owner {
            Some(o) if taken[o] < live_shards[o].1 => {
                taken[o] += 1;
                running.push(i);
            }
            Some(_) => queued.push(i),
            None => missing.push(i),
        }
    }
    let counts: Vec<usize> = folders
        .iter()
        .filter_map(|f| f.shard.map(|s| s.1))
        .collect();
    let shards = match counts.first() {
        Some(&n) if counts.iter().all(|&c| c == n) => Some(n),
        _ => None,
    };
    Ok(SweepStatus {
        runs,
        failed: done
            .iter()
            .filter(|(_, ok)| !**ok)
            .map(|(i, _)| *i)
            .collect(),
        done: done.into_keys().collect(),
        folders,
        running,
        queued,
        missing,
        shards,
    })
}

/// Join the outputs of the shards of one sweep (`dirs`, each with `sweep.json` and
/// `results.csv`) into `out`: every run once, sorted, and the grids when complete.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<MergeOutcome> {
    let Some(first) = dirs.first() else {
        return Err(HoopError::param("DIR", "merge needs at least one folder"));
    };
    let mut man0: Option<serde_json::Value> = None;
    let mut rows: BTreeMap<usize, String> = BTreeMap::new();
    let mut columns = Vec::new();
    let mut lay = None;
    for d in dirs {
        let mp = d.join("sweep.json");
        let m = read_manifest(d)?
            .ok_or_else(|| sweep_err(&mp, "missing: not the output folder of `hoop sweep`"))?;
        match &man0 {
            None => {
                let l = layout(&mp, &m)?;
                columns = header(l.keys.iter().map(String::as_str));
                lay = Some(l);
                man0 = Some(m.clone());
            }
            Some(m0) => {
                if identity(m0) != identity(&m) {
                    return Err(sweep_err(
                        &mp,
                        format!(
                            "from another sweep than {} (base, set, combine or axes differ)",
                            first.join("sweep.json").display()
                        ),
                    ));
                }
            }
        }
        let runs = lay.as_ref().map_or(0, |l| l.runs);
        let rp = d.join("results.csv");
        for (i, r) in read_results(&rp, &columns, runs)? {
            match rows.get(&i) {
                None => {
                    rows.insert(i, r);
                }
                Some(prev) => {
                    let n = 1 + lay.as_ref().map_or(0, |l| l.keys.len());
                    let head = |s: &str| s.split(',').take(n).collect::<Vec<_>>().join(",");
                    if head(prev) != head(&r) {
                        return Err(sweep_err(
                            &rp,
                            format!("run {i} has other axis values than in an earlier folder"),
                        ));
                    }
                }
            }
        }
    }
    let (Some(mut man), Some(lay)) = (man0, lay) else {
        return Err(HoopError::param("DIR", "merge needs at least one folder"));
    };
    std::fs::create_dir_all(out).map_err(io_err(out))?;
    if let Some(o) = man.as_object_mut() {
        o.insert("shard".into(), serde_json::Value::Null);
    }
    let text =
        serde_json::to_string_pretty(&man).map_err(|e| sweep_err(out, format!("manifest: {e}")))?;
    write_atomic(&out.join("sweep.json"), text.as_bytes())?;
    let (complete, grids) = finish(out, &columns, &lay, &rows)?;
    Ok(MergeOutcome {
        runs: lay.runs,
        rows: rows.len(),
        complete,
        results: out.join("results.csv"),
        grids,
    })
}

/// Write a float64 array as NumPy `.npy` (format 1.0, `<f8`, C order, header padded to 64
/// bytes). `data.len()` must be the product of `shape`.
pub fn write_npy(path: &Path, shape: &[usize], data: &[f64]) -> Result<()> {
    if shape.iter().product::<usize>() != data.len() {
        return Err(HoopError::param(
            "shape",
            format!("{shape:?} does not hold {} values", data.len()),
        ));
    }
    let dims = match shape {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|n| n.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    };
    let mut h = format!("{{'descr': '<f8', 'fortran_order': False, 'shape': {dims}, }}");
    let total = 10 + h.len() + 1;
    h.push_str(&" ".repeat((64 - total % 64) % 64));
    h.push('\n');
    let mut b = Vec::with_capacity(10 + h.len() + 8 * data.len());
    b.extend_from_slice(b"\x93NUMPY\x01\x00");
    b.extend_from_slice(&(h.len() as u16).to_le_bytes());
    b.extend_from_slice(h.as_bytes());
    for v in data {
        b.extend_from_slice(&v.to_le_bytes());
    }
    write_atomic(path, &b)
}

/// Read a float64 `.npy` as written by [`write_npy`]: shape and data.
pub fn read_npy(path: &Path) -> Result<(Vec<usize>, Vec<f64>)> {
    let b = std::fs::read(path).map_err(io_err(path))?;
    let bad = |why: &str| sweep_err(path, format!("not a float64 .npy v1.0: {why}"));
    if b.len() < 10 || &b[..8] != b"\x93NUMPY\x01\x00" {
        return Err(bad("magic"));
    }
    let hl = u16::from_le_bytes([b[8], b[9]]) as usize;
    let h = b
        .get(10..10 + hl)
        .and_then(|h| std::str::from_utf8(h).ok())
        .ok_or_else(|| bad("header"))?;
    if !h.contains("'descr': '<f8'") || !h.contains("'fortran_order': False") {
        return Err(bad("dtype or order"));
    }
    let s = h
        .split("'shape': (")
        .nth(1)
        .and_then(|r| r.split(')').next())
        .ok_or_else(|| bad("shape"))?;
    let shape = s
        .split(',')
        .map(str::trim)
        .filter(|t| !t.is_empty())
        .map(|t| t.parse::<usize>().map_err(|_| bad("shape")))
        .collect::<Result<Vec<_>>>()?;
    let data: Vec<f64> = b[10 + hl..]
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]))
        .collect();
    if data.len() != shape.iter().product::<usize>() {
        return Err(bad("data length"));
    }
    Ok((shape, data))
}
