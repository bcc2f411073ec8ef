//! The `hoop` command line. The only place that turns errors into messages and exit codes.

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use hoop::geometry::{folds, mesh};
use hoop::report::force_report;
use hoop::scenario::{CoilSpec, Scenario};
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
    /// Magnetic forces on the coils of a scenario (.toml) or a mesh file: totals, node forces,
    /// curvature, inflections, force zeros and hoop tension. Without FILE: the built-in half fold
    /// of a 1 m coil (256 nodes, 100 A x 90 turns, wire radius 2 mm).
    Force {
        /// Scenario (.toml) or mesh file (x y z per line).
        file: Option<PathBuf>,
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
    /// Write the library of stowed-fold meshes (1 m deployed diameter).
    Mesh {
        /// Output folder.
        #[arg(long, default_value = "meshes")]
        out: PathBuf,
        /// Nodes per mesh.
        #[arg(long, default_value_t = 256)]
        nodes: usize,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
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
        Cmd::Force { file, json } => cmd_force(file.as_deref(), json),
        Cmd::Validate { json, quick } => cmd_validate(json, quick),
        Cmd::Mesh { out, nodes } => cmd_mesh(&out, nodes),
    }
}

/// Load FILE as a scenario (.toml) or a mesh with default coil parameters.
fn load(file: Option<&Path>) -> Result<(Scenario, PathBuf)> {
    let Some(path) = file else {
        let scen = Scenario {
            coil: vec![CoilSpec {
                shape: Some("half_fold".into()),
                nodes: 256,
                name: Some("half_fold".into()),
                ..CoilSpec::default()
            }],
            ..Scenario::default()
        };
        return Ok((scen, PathBuf::from("<built-in half fold>")));
    };
    if path.extension().is_some_and(|e| e == "toml") {
        return Ok((Scenario::read(path)?, path.to_path_buf()));
    }
    let m = mesh::read_mesh(path)?;
    let mut spec = CoilSpec {
        name: m
            .name
            .clone()
            .or_else(|| path.file_stem().map(|s| s.to_string_lossy().into_owned())),
        mesh: path.file_name().map(PathBuf::from),
        ..CoilSpec::default()
    };
    if let Some(a) = m.header.get("wire_radius_m") {
        spec.wire_radius = a.trim().parse().with_context(|| {
            format!(
                "{}: header `wire_radius_m: {a}` is not a number",
                path.display()
            )
        })?;
    }
    let scen = Scenario {
        coil: vec![spec],
        ..Scenario::default()
    };
    Ok((scen, path.to_path_buf()))
}

fn cmd_force(file: Option<&Path>, json: bool) -> Result<ExitCode> {
    let (scen, path) = load(file)?;
    let coils = scen.build_coils(&path)?;
    let rep = force_report(&coils, scen.force_law);
    if json {
        println!("{}", serde_json::to_string_pretty(&rep)?);
        return Ok(ExitCode::SUCCESS);
    }
    println!(
        "source: {}",
        file.map_or("<built-in half fold>".to_string(), |p| p
            .display()
            .to_string())
    );
    for c in &rep.coils {
        println!(
            "coil {:<14} nodes {:>6}  perimeter {:.6} m  n*I {:.1} A",
            c.name, c.nodes, c.perimeter_m, c.current_eff_a
        );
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

fn cmd_validate(json: bool, quick: bool) -> Result<ExitCode> {
    let rows = hoop::validate::run_all(quick);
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

fn cmd_mesh(out: &Path, nodes: usize) -> Result<ExitCode> {
    std::fs::create_dir_all(out)
        .with_context(|| format!("{}: cannot create folder", out.display()))?;
    if nodes < 16 {
        anyhow::bail!("--nodes: the fold library needs at least 16 nodes per mesh, got {nodes}");
    }
    for (name, desc, pts) in folds::library(nodes) {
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
