//! The `hoop` command line. The only place that turns errors into messages and exit codes.

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use hoop::geometry::{folds, mesh};
use hoop::scenario::{CoilSpec, Scenario, Shape};
use hoop::studies::report::force_report;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "hoop",
    version,
    about = "Electromagnetic deployment of current-carrying coils"
)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Simulate a deployment (Expand: a flexible coil opening under its own force). Without
    /// SCENARIO: the half fold of a 1 m coil (128 nodes, 100 A x 90 turns, 6 s). Writes
    /// DIR/summary.json, timeseries.csv, positions.npy (frames x nodes x 3) and coil.pvd + .vtp.
    Run {
        /// Scenario file (.toml).
        scenario: Option<PathBuf>,
        /// A built-in scenario instead of a file: separate-baseline, unfold-baseline,
        /// free-baseline (seed Table 5).
        #[arg(long)]
        preset: Option<String>,
        /// Override a scenario key, TOML value syntax: `--set tethers.stiffness=1.0`,
        /// `--set force_law=dipole`, `--set coil.nodes=33` (every coil), `--set coil[1].current=-50`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// Output folder (default `out`). A folder that holds another run is refused (see
        /// --force).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Continue the run in DIR from its last checkpoint (a finished run stays as it is;
        /// see --t-end).
        #[arg(long, value_name = "DIR")]
        resume: Option<PathBuf>,
        /// With --resume: extend a run that ended at its t_end to this later end time (s).
        #[arg(long, value_name = "SECONDS", requires = "resume")]
        t_end: Option<f64>,
        /// Replace the run in the output folder: its files are removed first.
        #[arg(long)]
        force: bool,
    },
    /// Magnetic forces on the coils of a scenario (.toml) or a mesh file: totals, node forces,
    /// curvature, inflections, force zeros and hoop tension. Without FILE: the built-in half fold
    /// of a 1 m coil (256 nodes, 100 A x 90 turns, wire radius 2 mm).
    Force {
        /// Scenario (.toml) or mesh file (x y z per line).
        file: Option<PathBuf>,
        /// A built-in scenario instead of a file (see `hoop run --preset`).
        #[arg(long)]
        preset: Option<String>,
        /// Override a scenario key (see `hoop run --set`).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// JSON on stdout instead of a table.
        #[arg(long)]
        json: bool,
        /// How the sums are evaluated, overriding the scenario's `summation` keys: `auto`
        /// (default: the tree code above ~3000 nodes), `direct`, `tree`, or with a tolerance
        /// `tree:1e-8` (relative RMS error of the far field).
        #[arg(long, value_name = "METHOD[:TOL]")]
        summation: Option<String>,
    },
    /// Small vibrations of a flexible coil about its deployed circle (or a run's last state):
    /// the lowest frequencies (Hz), in or out of plane, with their wavenumbers and shapes.
    /// Without SCENARIO: the built-in half fold of `hoop run`. With --out DIR: DIR/modes.csv,
    /// modes.json, shapes.npy (modes x nodes x 3) and modes.pvd + .vtp.
    Modes {
        /// Scenario file (.toml); its first coil must be flexible (mode = "expand").
        scenario: Option<PathBuf>,
        /// A built-in scenario instead of a file (see `hoop run --preset`).
        #[arg(long)]
        preset: Option<String>,
        /// Override a scenario key (see `hoop run --set`).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// Linearise about the last state of this run folder (its scenario.toml and
        /// checkpoint.json) instead of the deployed circle.
        #[arg(long, value_name = "DIR")]
        from: Option<PathBuf>,
        /// Number of modes (lowest first).
        #[arg(long, default_value_t = 12)]
        count: usize,
        /// Fractions of the scenario's effective current to linearise at, comma separated
        /// (`--currents 0,0.5,1`).
        #[arg(long, value_delimiter = ',', default_value = "1")]
        currents: Vec<f64>,
        /// Output folder for the tables and mode shapes.
        #[arg(long)]
        out: Option<PathBuf>,
        /// JSON on stdout instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Validation table: every model against an exact or independent result.
    Validate {
        /// JSON on stdout instead of a table.
        #[arg(long)]
        json: bool,
        /// Smaller node counts (seconds instead of a minute).
        #[arg(long)]
        quick: bool,
    },
    /// Regenerate the seed's figures with this solver (PNG and SVG), and DIR/figures.json with
    /// what each shows.
    Figures {
        /// Output folder.
        #[arg(long, default_value = "figures")]
        out: PathBuf,
        /// Only the figure with this seed number (e.g. 18, 24, 27).
        #[arg(long)]
        only: Option<String>,
    },
    /// The scenario's dimensional parameters and the seed's dimensionless groups (Table 8).
    /// Without SCENARIO or --preset: the Separate baseline.
    Params {
        /// Scenario file (.toml).
        scenario: Option<PathBuf>,
        /// A built-in scenario instead of a file.
        #[arg(long)]
        preset: Option<String>,
        /// Override a scenario key (see `hoop run --set`).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
    },
    /// Parameter sweep of a scenario of any mode (docs/trades.md): every combination of the
    /// axes of SWEEP.toml, in parallel; writes DIR/results.csv, DIR/sweep.json and, for a
    /// complete product sweep, DIR/<metric>.npy grids. Reruns skip finished runs.
    /// `hoop sweep merge DIR... --out DIR` joins shards; `hoop sweep status DIR...` says which
    /// runs are done, failed, running, queued or missing.
    Sweep(SweepArgs),
    /// Write the library of stowed-fold meshes (1 m deployed diameter).
    Mesh {
        /// Output folder.
        #[arg(long, default_value = "meshes")]
        out: PathBuf,
        /// Nodes per mesh (default 256; with --stow the power of two whose segments are at
        /// most half the gap).
        #[arg(long)]
        nodes: Option<usize>,
        /// Gap between fold layers and bend diameter at the fold tips (m); default the HTS
        /// tape's minimum bend diameter, as `[[coil]] fold_gap`.
        #[arg(long, default_value_t = folds::DEFAULT_FOLD_GAP_M, allow_negative_numbers = true)]
        fold_gap: f64,
        /// Instead of the 1 m library: stow a coil of --diameter into a fairing, as `flower`
        /// (hairpin petals across the fairing) or `accordion` (a zig-zag along its axis).
        #[arg(long, value_name = "PATTERN", requires_all = ["diameter", "fairing_diameter", "fairing_height"])]
        stow: Option<String>,
        /// Deployed coil diameter (m), with --stow.
        #[arg(long, requires = "stow", allow_negative_numbers = true)]
        diameter: Option<f64>,
        /// Usable fairing diameter (m), with --stow.
        #[arg(long, requires = "stow", allow_negative_numbers = true)]
        fairing_diameter: Option<f64>,
        /// Usable fairing height (m), with --stow.
        #[arg(long, requires = "stow", allow_negative_numbers = true)]
        fairing_height: Option<f64>,
        /// Petals (flower) or layers (accordion), with --stow; default the fewest that fit.
        #[arg(long, requires = "stow")]
        count: Option<usize>,
        /// Radius of the winding bundle (m), with --stow (kept inside the envelope; written
        /// to the mesh header as wire_radius_m).
        #[arg(long, requires = "stow", default_value_t = hoop::scenario::DEFAULT_WIRE_RADIUS_M, allow_negative_numbers = true)]
        wire_radius: f64,
    },
}

#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
struct SweepArgs {
    #[command(subcommand)]
    merge: Option<SweepCmd>,
    /// Sweep file (.toml, see docs/trades.md).
    #[arg(required = true)]
    sweep: Option<PathBuf>,
    /// Output folder.
    #[arg(long, required = true)]
    out: Option<PathBuf>,
    /// Parallel runs (0: one per core).
    #[arg(long, default_value_t = 0)]
    jobs: usize,
    /// Run only shard I of N (1-based): the runs i with i % N == I - 1.
    #[arg(long, value_name = "I/N")]
    shard: Option<String>,
    /// Override a scenario key in every run, after the sweep file's `set` (see `hoop run
    /// --set`).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
}

#[derive(Subcommand)]
enum SweepCmd {
    /// Join the output folders of the shards of one sweep.
    Merge {
        /// Shard output folders.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
    },
    /// Which runs of a sweep are done, failed, running, queued or missing across its output
    /// folders (shards, reruns, merges). Exit 0 when every run has a row, 1 when some are
    /// missing, running or queued.
    Status {
        /// Output folders of one sweep.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// JSON on stdout instead of a table.
        #[arg(long)]
        json: bool,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    // the command runs on a worker of the pool it computes in
    let outcome = hoop::on_pool(|| run(cli));
    match outcome {
        Ok(code) => code,
        Err(e) => {
            let mut msg = format!("error: {e}");
            for cause in e.chain().skip(1) {
                let c = cause.to_string();
                if !msg.contains(&c) {
                    msg.push_str(&format!(": {c}"));
                }
            }
            eprintln!("{msg}");
            ExitCode::from(2)
        }
    }
}

fn run(cli: Cli) -> Result<ExitCode> {
    match cli.cmd {
        Cmd::Run {
            scenario,
            preset,
            sets,
            out,
            resume,
            t_end,
            force,
        } => cmd_run(
            scenario.as_deref(),
            preset.as_deref(),
            &sets,
            out.as_deref(),
            (resume.as_deref(), t_end, force),
        ),
        Cmd::Force {
            file,
            preset,
            sets,
            json,
            summation,
        } => cmd_force(
            file.as_deref(),
            preset.as_deref(),
            &sets,
            json,
            summation.as_deref(),
        ),
        Cmd::Modes {
            scenario,
            preset,
            sets,
            from,
            count,
            currents,
            out,
            json,
        } => cmd_modes(
            (
                scenario.as_deref(),
                preset.as_deref(),
                &sets,
                from.as_deref(),
            ),
            count,
            &currents,
            out.as_deref(),
            json,
        ),
        Cmd::Validate { json, quick } => cmd_validate(json, quick),
        Cmd::Mesh {
            out,
            nodes,
            fold_gap,
            stow,
            diameter,
            fairing_diameter,
            fairing_height,
            count,
            wire_radius,
        } => match stow {
            Some(pattern) => {
                let pattern: hoop::geometry::stowage::Pattern = pattern
                    .parse()
                    .map_err(|e: String| anyhow::anyhow!("--stow: {e}"))?;
                // clap requires the three with --stow
                let (d, fd, fh) = (
                    diameter.unwrap_or(f64::NAN),
                    fairing_diameter.unwrap_or(f64::NAN),
                    fairing_height.unwrap_or(f64::NAN),
                );
                let spec = hoop::geometry::stowage::StowSpec {
                    diameter_m: d,
                    envelope: hoop::geometry::stowage::Envelope {
                        diameter_m: fd,
                        height_m: fh,
                    },
                    gap_m: fold_gap,
                    wire_radius_m: wire_radius,
                    nodes: nodes
                        .unwrap_or_else(|| hoop::geometry::stowage::default_nodes(d, fold_gap)),
                    count,
                };
                cmd_stow(&out, pattern, &spec)
            }
            None => cmd_mesh(&out, nodes.unwrap_or(256), fold_gap),
        },
        Cmd::Sweep(a) => match a.merge {
            Some(SweepCmd::Merge { dirs, out }) => cmd_sweep_merge(&dirs, &out),
            Some(SweepCmd::Status { dirs, json }) => cmd_sweep_status(&dirs, json),
            None => match (a.sweep, a.out) {
                (Some(sweep), Some(out)) => {
                    cmd_sweep(&sweep, &a.sets, &out, a.jobs, a.shard.as_deref())
                }
                _ => {
                    anyhow::bail!(
                        "usage: hoop sweep SWEEP.toml --out DIR [--jobs J] [--shard I/N] [--set KEY=VALUE ...]"
                    )
                }
            },
        },
        Cmd::Figures { out, only } => cmd_figures(&out, only.as_deref()),
        Cmd::Params {
            scenario,
            preset,
            sets,
        } => {
            // without a file or preset: the Separate baseline (Expand has no groups yet)
            let preset = match (&scenario, preset) {
                (None, None) => Some("separate-baseline".to_string()),
                (_, p) => p,
            };
            let (scen, path) = load_scenario(
                scenario.as_deref(),
                preset.as_deref(),
                &sets,
                Scenario::default,
            )?;
            print!("{}", hoop::scenario::params::params_table(&scen, &path)?);
            Ok(ExitCode::SUCCESS)
        }
    }
}

/// A scenario from a preset or a file (or `default`), with `--set` overrides.
fn load_scenario(
    file: Option<&Path>,
    preset: Option<&str>,
    sets: &[String],
    default: impl FnOnce() -> Scenario,
) -> Result<(Scenario, PathBuf)> {
    match (file, preset) {
        (Some(_), Some(_)) => anyhow::bail!("give either a scenario file or --preset, not both"),
        (None, Some(name)) => {
            let text = hoop::scenario::presets::preset(name)?;
            let label = PathBuf::from(format!("<preset {name}>"));
            Ok((Scenario::from_toml_with(text, &label, sets)?, label))
        }
        (Some(p), None) => Ok((Scenario::read_with(p, sets)?, p.to_path_buf())),
        (None, None) => {
            let label = PathBuf::from("<built-in half fold>");
            let scen = default();
            if sets.is_empty() {
                return Ok((scen, label));
            }
            let text = scen.to_toml_given()?;
            Ok((Scenario::from_toml_with(&text, &label, sets)?, label))
        }
    }
}

/// The built-in scenario of `hoop force`: the half fold of a 1 m coil, 256 nodes.
fn force_default() -> Scenario {
    Scenario {
        coil: vec![CoilSpec {
            shape: Some(Shape::HalfFold),
            nodes: 256,
            ..CoilSpec::default()
        }],
        ..Scenario::default()
    }
}

/// Load FILE as a scenario (.toml) or a mesh with default coil parameters.
fn load(file: Option<&Path>) -> Result<(Scenario, PathBuf)> {
    let Some(path) = file else {
        return Ok((force_default(), PathBuf::from("<built-in half fold>")));
    };
    if path.extension().is_some_and(|e| e == "toml") {
        return Ok((Scenario::read(path)?, path.to_path_buf()));
    }
    let m = mesh::read_mesh(path)?;
    // the header's `wire_radius_m` applies as in a scenario's `mesh =` (scenario::build)
    let spec = CoilSpec {
        name: m
            .name
            .clone()
            .or_else(|| path.file_stem().map(|s| s.to_string_lossy().into_owned())),
        mesh: path.file_name().map(PathBuf::from),
        ..CoilSpec::default()
    };
    let scen = Scenario {
        coil: vec![spec],
        ..Scenario::default()
    };
    Ok((scen, path.to_path_buf()))
}

fn cmd_force(
    file: Option<&Path>,
    preset: Option<&str>,
    sets: &[String],
    json: bool,
    summation: Option<&str>,
) -> Result<ExitCode> {
    let (scen, path) = match (file, preset) {
        (Some(f), None) if f.extension().is_none_or(|e| e != "toml") => {
            if !sets.is_empty() {
                anyhow::bail!("--set needs a scenario (.toml) or a preset, not a mesh file");
            }
            load(Some(f))?
        }
        _ => load_scenario(file, preset, sets, force_default)?,
    };
    let coils = hoop::scenario::build::placed_coils(&scen, &path)?;
    let nodes: usize = coils.iter().map(|c| c.geometry.len()).sum();
    if nodes >= 100_000 {
        // seconds of work: say so at once
        let n = coils.len();
        let s = if n == 1 { "" } else { "s" };
        eprintln!("hoop force: {n} coil{s}, {nodes} nodes: summing the forces...");
    }
    let sum = match summation {
        Some(text) => text
            .parse::<hoop::magnetics::summation::Summation>()
            .map_err(|e| anyhow::anyhow!("--summation: {e}"))?,
        None => scen.summation(&path)?,
    };
    let rep = force_report(&coils, scen.force_law, &sum);
    if json {
        println!("{}", serde_json::to_string_pretty(&rep)?);
        return Ok(ExitCode::SUCCESS);
    }
    println!("source: {}", path.display());
    for c in &rep.coils {
        println!(
            "coil {:<14} nodes {:>6}  perimeter {:.6} m  n*I {:.1} A",
            c.name, c.nodes, c.perimeter_m, c.current_eff_a
        );
        println!("  summation               {}", c.summation);
        println!(
            "  force from other coils  [{:+.6e}, {:+.6e}, {:+.6e}] N",
            c.force[0], c.force[1], c.force[2]
        );
        println!(
            "  torque about centroid   [{:+.6e}, {:+.6e}, {:+.6e}] N m",
            c.torque[0], c.torque[1], c.torque[2]
        );
        println!("  mean hoop tension       {:.6e} N", c.mean_tension_n);
        println!(
            "  net self-force          [{:+.3e}, {:+.3e}, {:+.3e}] N (discretisation check)",
            c.self_force_net[0], c.self_force_net[1], c.self_force_net[2]
        );
        let fmax = c
            .node_force
            .iter()
            .map(|f| (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt())
            .fold(0.0, f64::max);
        println!("  largest node force      {fmax:.6e} N");
        match c.min_clearance_m {
            Some(d) => println!("  min clearance           {d:.6e} m (non-adjacent parts)"),
            None => println!("  min clearance           > 10 wire radii"),
        }
        println!(
            "  inflections {}  force zeros {}  max offset {}",
            c.inflections.len(),
            c.force_zeros.len(),
            c.max_inflection_offset_m
                .map_or("-".to_string(), |o| format!("{o:.6e} m"))
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// `hoop modes`: the scenario (or a run folder's) and its equilibrium, the modes at each
/// current fraction, a table or JSON, and the files.
fn cmd_modes(
    (scenario, preset, sets, from): (Option<&Path>, Option<&str>, &[String], Option<&Path>),
    count: usize,
    currents: &[f64],
    out: Option<&Path>,
    json: bool,
) -> Result<ExitCode> {
    use hoop::studies::modes;
    if count == 0 {
        anyhow::bail!("--count: ask for at least one mode");
    }
    if let Some(f) = currents.iter().find(|f| !(f.is_finite() && **f >= 0.0)) {
        anyhow::bail!(
            "--currents: fractions of the scenario's current must be finite and >= 0, got {f}"
        );
    }
    let (scen, path, given) = match from {
        Some(dir) => {
            if scenario.is_some() || preset.is_some() || !sets.is_empty() {
                anyhow::bail!(
                    "--from DIR uses the run's saved scenario; give no SCENARIO, --preset or --set"
                );
            }
            let (s, p) = hoop::run::checkpoint::saved_scenario(dir)?;
            let x = Some(dir.join("checkpoint.json"));
            (s, p, x)
        }
        None => {
            let (s, p) = load_scenario(
                scenario,
                preset,
                sets,
                hoop::scenario::presets::default_scenario,
            )?;
            (s, p, None)
        }
    };
    if scen.mode != hoop::scenario::Mode::Expand {
        anyhow::bail!(
            "{}: `mode` = {:?} has rigid coils only; hoop modes is for a flexible coil (mode = \"expand\")",
            path.display(),
            scen.mode
        );
    }
    let prob = hoop::scenario::build::build_expand(&scen, &path)?;
    let model = &prob.model;
    // the run's last state, read and checked as --resume reads it
    let given = match given {
        Some(ck) => {
            let sim = hoop::run::expand::ExpandRun { prob: &prob };
            let state = hoop::run::driver::read_checkpoint(&sim, &ck)?.state;
            // the rod's twist as the run left it (several equilibria may share a shape)
            let frames = model.rod_frames(&state)?;
            let x = state
                .x
                .into_iter()
                .map(hoop::Vec3::from)
                .collect::<Vec<_>>();
            Some((x, frames))
        }
        None => None,
    };
    let nominal = modes::final_current(model);
    let nodes = model.mech.len();
    let gib = modes::dense_memory_gib(nodes);
    if nodes >= 512 && !json && gib <= modes::MAX_DENSE_GIB {
        eprintln!(
            "hoop modes: {nodes} nodes: {} stiffness columns per current (two force sums each), \
             {gib:.1} GiB...",
            3 * nodes
        );
    }
    let mut runs = Vec::new();
    for &frac in currents {
        let i = frac * nominal;
        let (x, frames) = match &given {
            Some((x, frames)) => (x.clone(), frames.as_ref()),
            None => (modes::equilibrium_circle(model, i)?, None),
        };
        // a bar on a terminal from 512 nodes (seconds to minutes of differences)
        let (bar, _) = progress_bar(
            0,
            "current {msg}: [{bar:40}] {pos}/{len} stiffness columns ({eta})",
        );
        if nodes < 512 || json {
            bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
        }
        bar.set_message(format!("{frac}"));
        let rep = modes::modes_from(model, &x, frames, i, count, &mut |done, total| {
            bar.set_length(total as u64);
            bar.set_position(done as u64);
        });
        bar.finish_and_clear();
        runs.push((frac, rep?));
    }
    if let Some(dir) = out {
        modes::write_modes(dir, &runs, &path.display().to_string())?;
    }
    if json {
        println!(
            "{}",
            serde_json::to_string_pretty(&modes::reports_json(&runs))?
        );
        return Ok(ExitCode::SUCCESS);
    }
    println!("source: {}", path.display());
    for (frac, rep) in &runs {
        println!(
            "current {:.4} x {:.1} A = {:.1} A ({}), nodes {}, radius {:.6} m, mean tension {:.6e} N",
            frac, nominal, rep.current_a, rep.current_mode, rep.nodes, rep.radius_m, rep.mean_tension_n
        );
        println!(
            "  equilibrium residual {:.3e} N rms ({:.3e} of the force), {} dofs",
            rep.residual_force_n, rep.residual_rel, rep.dofs
        );
        let rod = rep.modes.iter().any(|m| m.twist_rad_per_m.is_some());
        println!(
            "  {:>4} {:>14} {:>14}  {:<13} {:>3} {:>7} {:>10} {:>8}{}",
            "mode",
            "frequency_hz",
            "omega2_rad2_s2",
            "kind",
            "n",
            "share",
            "decay_1_s",
            "zeta",
            if rod { "  twist_rad_m" } else { "" }
        );
        for (k, m) in rep.modes.iter().enumerate() {
            let kind = match m.kind {
                modes::ModeKind::InPlane => "in-plane",
                modes::ModeKind::OutOfPlane => "out-of-plane",
            };
            let f = if m.growth_rate_1_s > 0.0 {
                format!("unstable {:.4e}/s", m.growth_rate_1_s)
            } else {
                format!("{:.6e}", m.frequency_hz)
            };
            println!(
                "  {:>4} {:>14} {:>14.6e}  {:<13} {:>3} {:>7.3} {:>10.4e} {:>8.4}{}",
                k + 1,
                f,
                m.eigenvalue_rad2_s2,
                kind,
                m.wavenumber,
                m.wavenumber_share,
                m.decay_rate_1_s,
                m.damping_ratio,
                m.twist_rad_per_m
                    .map_or(String::new(), |t| format!(" {t:>12.4e}"))
            );
        }
    }
    if let Some(dir) = out {
        println!(
            "wrote {}/modes.csv, modes.json, shapes.npy, modes.pvd",
            dir.display()
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn cmd_validate(json: bool, quick: bool) -> Result<ExitCode> {
    let rows = hoop::studies::validate::run_all(quick);
    let all = rows.iter().all(|r| r.pass);
    if json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
    } else {
        println!(
            "{:<16} {:<42} {:>14} {:>14} {:>10} {:>9}  pass",
            "group", "case", "computed", "reference", "error", "tol"
        );
        for r in &rows {
            println!(
                "{:<16} {:<42} {:>14.6e} {:>14.6e} {:>10.3e} {:>9.2e}  {}",
                r.group,
                r.case,
                r.computed,
                r.reference,
                r.rel_error,
                r.tolerance,
                if r.pass { "yes" } else { "NO" }
            );
        }
        let failed = rows.iter().filter(|r| !r.pass).count();
        println!("{} passed, {} failed", rows.len() - failed, failed);
    }
    Ok(if all {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

fn cmd_mesh(out: &Path, nodes: usize, fold_gap: f64) -> Result<ExitCode> {
    if nodes < 16 {
        anyhow::bail!("--nodes: the fold library needs at least 16 nodes per mesh, got {nodes}");
    }
    let lib = folds::library(nodes, fold_gap).map_err(|e| match e {
        hoop::HoopError::Parameter { key, reason } if key == "gap_m" => {
            anyhow::anyhow!("--fold-gap: {reason}")
        }
        other => other.into(),
    })?;
    std::fs::create_dir_all(out)
        .with_context(|| format!("{}: cannot create folder", out.display()))?;
    for (name, desc, pts) in lib {
        let mut header = std::collections::BTreeMap::new();
        header.insert("description".to_string(), desc);
        header.insert(
            "length_m".to_string(),
            format!("{:.12}", folds::polyline_length(&pts)),
        );
        let m = mesh::Mesh {
            name: Some(name.to_string()),
            nodes: pts,
            header,
        };
        let path = out.join(format!("{name}.txt"));
        mesh::write_mesh(&path, &m)?;
        println!("wrote {}", path.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// `hoop mesh --stow`: one stowed coil, its mesh and what it occupies.
fn cmd_stow(
    out: &Path,
    pattern: hoop::geometry::stowage::Pattern,
    spec: &hoop::geometry::stowage::StowSpec,
) -> Result<ExitCode> {
    let s = hoop::geometry::stowage::stow(pattern, spec).map_err(|e| match e {
        hoop::HoopError::Parameter { key, reason } => anyhow::anyhow!("--{key}: {reason}"),
        other => other.into(),
    })?;
    let (what, name) = (pattern.counts(), pattern.name());
    let stem = format!("stow_{name}_{}m", spec.diameter_m);
    let mut header = std::collections::BTreeMap::new();
    header.insert(
        "description".to_string(),
        format!(
            "{} m coil stowed as a {name} of {} {what} in a {} m x {} m (diameter x height) \
             fairing, gap {} m; fairing axis along {}",
            spec.diameter_m,
            s.count,
            spec.envelope.diameter_m,
            spec.envelope.height_m,
            spec.gap_m,
            pattern.axis()
        ),
    );
    header.insert("length_m".to_string(), format!("{:.12}", s.length_m));
    header.insert(
        "wire_radius_m".to_string(),
        format!("{}", spec.wire_radius_m),
    );
    std::fs::create_dir_all(out)
        .with_context(|| format!("{}: cannot create folder", out.display()))?;
    let path = out.join(format!("{stem}.txt"));
    let m = mesh::Mesh {
        name: Some(stem.clone()),
        nodes: s.nodes.clone(),
        header,
    };
    mesh::write_mesh(&path, &m)?;
    println!("wrote {} ({} nodes)", path.display(), s.nodes.len());
    println!(
        "  {} {what}; wire {:.4} m; within {:.4} m of the axis and {:.4} m along it (envelope \
         {} m x {} m)",
        s.count,
        s.length_m,
        s.radial_extent_m,
        s.axial_extent_m,
        spec.envelope.diameter_m,
        spec.envelope.height_m
    );
    println!(
        "  tightest bend radius {:.4} m (tape minimum {:.4} m); non-adjacent wire {:.4} m \
         apart (gap {} m)",
        s.min_bend_radius_m,
        0.5 * spec.gap_m,
        s.min_clearance_m,
        spec.gap_m
    );
    Ok(ExitCode::SUCCESS)
}

fn cmd_run(
    scenario: Option<&Path>,
    preset: Option<&str>,
    sets: &[String],
    out: Option<&Path>,
    (resume, t_end, force): (Option<&Path>, Option<f64>, bool),
) -> Result<ExitCode> {
    let (scen, path, dir, opts) = match resume {
        Some(d) => {
            if scenario.is_some() || preset.is_some() || !sets.is_empty() {
                anyhow::bail!("--resume DIR continues the saved scenario; give no SCENARIO, --preset or --set");
            }
            if out.is_some() {
                anyhow::bail!(
                    "--resume DIR continues the run in DIR and writes there; give no --out"
                );
            }
            if force {
                anyhow::bail!("--force replaces a run; it does not go with --resume");
            }
            let (mut s, p) = hoop::run::checkpoint::saved_scenario(d)?;
            if let Some(t) = t_end {
                if !(t.is_finite() && t > 0.0) {
                    anyhow::bail!("--t-end: must be a positive finite number of seconds, got {t}");
                }
                s.solver.t_end = Some(t);
            }
            let opts = hoop::run::RunOptions {
                resume: true,
                extend: t_end.is_some(),
                ..Default::default()
            };
            (s, p, d.to_path_buf(), opts)
        }
        None => {
            let (s, p) = load_scenario(
                scenario,
                preset,
                sets,
                hoop::scenario::presets::default_scenario,
            )?;
            let dir = out.map_or_else(|| PathBuf::from("out"), Path::to_path_buf);
            let opts = hoop::run::RunOptions {
                force,
                ..Default::default()
            };
            (s, p, dir, opts)
        }
    };
    let stop = stop_on_signals();
    let (bar, tty) = progress_bar(
        1000,
        "{bar:40} t = {msg} s  [{elapsed_precise} elapsed, ETA {eta}]",
    );
    let started = std::time::Instant::now();
    let mut last_log = 0.0;
    let outcome = hoop::run::run_with(&scen, &path, &dir, &opts, &stop, |t, t_end| {
        if tty {
            bar.set_position((1000.0 * t / t_end) as u64);
            bar.set_message(format!("{t:.4}"));
        } else {
            let w = started.elapsed().as_secs_f64();
            if w - last_log >= 5.0 {
                last_log = w;
                eprintln!("hoop run: t = {t:.4} s of {t_end} s, {w:.0} s wall");
            }
        }
    })?;
    bar.finish_and_clear();
    if outcome.already_finished {
        let t = match &outcome.summary {
            hoop::run::Summary::Expand(s) => s.t_end_s,
            hoop::run::Summary::Rigid(s) => s.t_end_s,
        };
        eprintln!(
            "{}: the run had finished at t = {t:.6} s; nothing to continue, its files are as \
             they were (extend a run that ended at its t_end with --t-end)",
            dir.display()
        );
    }
    let line = |status: hoop::run::Status, t: f64, steps: u64, steady: bool, dep: Option<f64>| {
        let status = match status {
            hoop::run::Status::Finished => "finished",
            hoop::run::Status::Interrupted => "interrupted",
            hoop::run::Status::Diverged => "diverged",
        };
        let dep = dep.map_or("-".to_string(), |t| format!("{t:.4} s"));
        format!(
            "{}: status {status}, t = {t:.4} s, {steps} steps, steady {steady}, deployment time {dep}",
            dir.display()
        )
    };
    match &outcome.summary {
        hoop::run::Summary::Expand(s) => println!(
            "{}, circularity {:.6}, radius {:.6} m (L/2pi = {:.6} m), energy balance error {:.2e}, wall {:.1} s",
            line(s.status, s.t_end_s, s.steps, s.steady, s.deployment_time_s),
            s.final_state.circularity,
            s.final_state.radius_m,
            s.final_state.radius_expected_m,
            s.energy_balance_error_rel,
            s.wall_s,
        ),
        hoop::run::Summary::Rigid(s) if s.mode == "unfold" => println!(
            "{}, hinge angle {:.6} deg (peak {:.6}), energy balance error {:.2e}, wall {:.2} s",
            line(s.status, s.t_end_s, s.steps, s.steady, s.deployment_time_s),
            s.final_state.hinge_angle_deg.unwrap_or(f64::NAN),
            s.peak.hinge_angle_deg.unwrap_or(f64::NAN),
            s.energy_balance_error_rel,
            s.wall_s,
        ),
        hoop::run::Summary::Rigid(s) => println!(
            "{}, separation {:.6} m (peak {:.6} m), energy balance error {:.2e}, wall {:.2} s",
            line(s.status, s.t_end_s, s.steps, s.steady, s.deployment_time_s),
            s.final_state.separation_m,
            s.peak.separation_m,
            s.energy_balance_error_rel,
            s.wall_s,
        ),
    }
    // a finished run can still be suspect (energy balance far above the time stepping's)
    if let hoop::run::Summary::Expand(s) = &outcome.summary {
        for w in &s.warnings {
            eprintln!("warning: {w}");
        }
    }
    match outcome.status {
        hoop::run::Status::Finished => Ok(ExitCode::SUCCESS),
        hoop::run::Status::Interrupted => {
            eprintln!(
                "{}; every frame written so far is kept in {} (continue with --resume {})",
                outcome.message.unwrap_or_default(),
                dir.display(),
                dir.display()
            );
            Ok(ExitCode::from(130))
        }
        hoop::run::Status::Diverged => {
            eprintln!(
                "error: {}; frames up to then are kept in {}",
                outcome.message.unwrap_or_default(),
                dir.display()
            );
            Ok(ExitCode::from(3))
        }
    }
}

fn cmd_figures(out: &Path, only: Option<&str>) -> Result<ExitCode> {
    std::fs::create_dir_all(out).with_context(|| format!("{}: cannot create", out.display()))?;
    let started = std::time::Instant::now();
    let figs = hoop::studies::figures::all(out, only, |n| eprintln!("hoop figures: figure {n}"))?;
    if figs.is_empty() {
        anyhow::bail!(
            "--only {}: no such figure; the figures are {}",
            only.unwrap_or(""),
            hoop::studies::figures::NUMBERS.join(", ")
        );
    }
    for f in &figs {
        println!("figure {:<4} {}", f.number, f.note);
        for p in &f.files {
            println!("           {}", p.display());
        }
    }
    let index = out.join("figures.json");
    let mut entries: Vec<serde_json::Value> = figs
        .iter()
        .map(serde_json::to_value)
        .collect::<std::result::Result<_, _>>()?;
    if only.is_some() {
        // one figure regenerated: keep the index's other entries, in the seed's order
        let old: Vec<serde_json::Value> = std::fs::read_to_string(&index)
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok())
            .unwrap_or_default();
        let number = |v: &serde_json::Value| v["number"].as_str().unwrap_or("").to_string();
        let fresh: Vec<String> = entries.iter().map(number).collect();
        entries.extend(old.into_iter().filter(|v| !fresh.contains(&number(v))));
        let rank = |v: &serde_json::Value| {
            let n = number(v);
            hoop::studies::figures::NUMBERS
                .iter()
                .position(|k| n.starts_with(k))
        };
        entries.sort_by_key(rank);
    }
    std::fs::write(&index, serde_json::to_string_pretty(&entries)?)
        .with_context(|| format!("{}: cannot write", index.display()))?;
    println!(
        "{} figures in {:.1} s; index {}",
        figs.len(),
        started.elapsed().as_secs_f64(),
        index.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// A stop flag set by Ctrl-C (SIGINT) and by SIGTERM and SIGHUP (what `timeout`, Slurm and a
/// closing terminal send): the run stops at its next step as interrupted, keeping its frames. A
/// second signal while stopping, a second or more after the first, ends the process at once;
/// one within that second is the same stop delivered twice (GNU `timeout` signals the command
/// and then its process group, which holds the command too) and is ignored.
fn stop_on_signals() -> std::sync::Arc<std::sync::atomic::AtomicBool> {
    use std::sync::atomic::{AtomicBool, Ordering};
    let stop = std::sync::Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    let mut first: Option<std::time::Instant> = None;
    let _ = ctrlc::set_handler(move || {
        flag.store(true, Ordering::Relaxed);
        match first {
            None => first = Some(std::time::Instant::now()),
            Some(t) if t.elapsed() >= std::time::Duration::from_secs(1) => std::process::exit(130),
            Some(_) => {}
        }
    });
    stop
}

/// `--shard I/N`.
fn parse_shard(text: &str) -> Result<(usize, usize)> {
    let parsed = text
        .split_once('/')
        .and_then(|(i, n)| Some((i.trim().parse().ok()?, n.trim().parse().ok()?)));
    match parsed {
        Some((i, n)) if n >= 1 && (1..=n).contains(&i) => Ok((i, n)),
        _ => anyhow::bail!("--shard: expected I/N with 1 <= I <= N, got `{text}`"),
    }
}

/// A progress bar with `template` on a terminal (stderr), hidden otherwise (the callers then log
/// plain lines); also whether stderr is a terminal.
fn progress_bar(len: u64, template: &str) -> (indicatif::ProgressBar, bool) {
    use std::io::IsTerminal;
    let tty = std::io::stderr().is_terminal();
    let bar = indicatif::ProgressBar::new(len);
    if tty {
        bar.set_style(
            indicatif::ProgressStyle::with_template(template)
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        // drawn within a second, while a large problem is still being built or planned
        bar.enable_steady_tick(std::time::Duration::from_millis(250));
    } else {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    (bar, tty)
}

fn cmd_sweep(
    sweep: &Path,
    sets: &[String],
    out: &Path,
    jobs: usize,
    shard: Option<&str>,
) -> Result<ExitCode> {
    let shard = shard.map(parse_shard).transpose()?;
    let (bar, tty) = progress_bar(
        0,
        "{bar:40} {pos}/{len} runs  [{elapsed_precise} elapsed, ETA {eta}]",
    );
    let started = std::time::Instant::now();
    let last_log = std::sync::Mutex::new(0.0f64);
    let stop = stop_on_signals();
    let o = hoop::studies::sweep::run_sweep_until(
        sweep,
        sets,
        out,
        (jobs, shard),
        &stop,
        |done, total| {
            if tty {
                bar.set_length(total as u64);
                bar.set_position(done as u64);
            } else if let Ok(mut last) = last_log.lock() {
                let w = started.elapsed().as_secs_f64();
                if w - *last >= 5.0 || done == total {
                    *last = w;
                    eprintln!("hoop sweep: {done}/{total} runs, {w:.0} s wall");
                }
            }
        },
    )?;
    bar.finish_and_clear();
    let part = shard.map_or(String::new(), |(i, n)| {
        format!(", shard {i}/{n}: {}", o.shard_runs)
    });
    println!(
        "{}: {} runs{part}; ran {}, skipped {} already done, {} diverged; {}",
        out.display(),
        o.runs,
        o.ran,
        o.skipped,
        o.diverged,
        if o.complete { "complete" } else { "incomplete" }
    );
    for p in std::iter::once(&o.results).chain(&o.grids) {
        println!("wrote {}", p.display());
    }
    if o.interrupted {
        eprintln!(
            "hoop sweep: interrupted after {} of {} runs of this shard; the runs done are kept \
             in {}: the same command finishes the others",
            o.skipped + o.ran,
            o.shard_runs,
            o.results.display()
        );
        return Ok(ExitCode::from(130));
    }
    Ok(ExitCode::SUCCESS)
}

fn cmd_sweep_merge(dirs: &[PathBuf], out: &Path) -> Result<ExitCode> {
    let m = hoop::studies::sweep::merge(dirs, out)?;
    println!(
        "{}: {} of {} runs from {} folders; {}",
        out.display(),
        m.rows,
        m.runs,
        dirs.len(),
        if m.complete {
            "complete"
        } else {
            "incomplete (no grids)"
        }
    );
    for p in std::iter::once(&m.results).chain(&m.grids) {
        println!("wrote {}", p.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// Run indices as ranges: `0-3, 7, 9-11`.
fn ranges(runs: &[usize]) -> String {
    let mut parts: Vec<String> = Vec::new();
    let mut k = 0;
    while k < runs.len() {
        let mut j = k;
        while j + 1 < runs.len() && runs[j + 1] == runs[j] + 1 {
            j += 1;
        }
        parts.push(if j == k {
            runs[k].to_string()
        } else {
            format!("{}-{}", runs[k], runs[j])
        });
        k = j + 1;
    }
    parts.join(", ")
}

fn cmd_sweep_status(dirs: &[PathBuf], json: bool) -> Result<ExitCode> {
    let st = hoop::studies::sweep::status(dirs)?;
    let code = if st.complete() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    };
    if json {
        println!("{}", serde_json::to_string_pretty(&st)?);
        return Ok(code);
    }
    let width = st
        .folders
        .iter()
        .map(|f| f.dir.display().to_string().len())
        .max()
        .unwrap_or(0);
    for f in &st.folders {
        let shard = f
            .shard
            .map_or("all".to_string(), |(i, n)| format!("shard {i}/{n}"));
        let live = match &f.live {
            None => String::new(),
            Some(l) => {
                let jobs = format!("{} job{}", l.jobs, if l.jobs == 1 { "" } else { "s" });
                match l.alive {
                    Some(true) => format!("; sweep running (process {}, {jobs})", l.pid),
                    Some(false) => format!("; its sweep (process {}) is gone", l.pid),
                    None => format!(
                        "; sweep running on {} (process {}, {jobs}; not checkable from here)",
                        l.host, l.pid
                    ),
                }
            }
        };
        println!(
            "{:<width$}  {shard:<11} {} of {} runs done, {} failed{live}",
            f.dir.display(),
            f.done,
            f.shard_runs,
            f.failed,
        );
    }
    println!(
        "{} runs: {} done ({} failed), {} running, {} queued, {} missing",
        st.runs,
        st.done.len(),
        st.failed.len(),
        st.running.len(),
        st.queued.len(),
        st.missing.len()
    );
    for (name, list) in [
        ("failed", &st.failed),
        ("running", &st.running),
        ("queued", &st.queued),
    ] {
        if !list.is_empty() {
            println!("{name}: {}", ranges(list));
        }
    }
    if !st.missing.is_empty() {
        match st.shards {
            Some(n) => {
                for i in 1..=n {
                    let of: Vec<usize> = st
                        .missing
                        .iter()
                        .copied()
                        .filter(|r| r % n == i - 1)
                        .collect();
                    if !of.is_empty() {
                        println!(
                            "missing in shard {i}/{n}: {} (rerun it with --shard {i}/{n})",
                            ranges(&of)
                        );
                    }
                }
            }
            None => println!("missing: {}", ranges(&st.missing)),
        }
    }
    Ok(code)
}
