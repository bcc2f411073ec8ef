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

/// The angular frequency (rad/s) and the amplitude's decay rate (1/s) of the ring-down of the
/// full nonlinear run started from the equilibrium displaced along `shape` (largest
/// displacement `1e-4 R`): the zero crossings of the modal coordinate `Σ m u·(x − x*)` over
/// about `periods` periods, and the least-squares slope of the log of its peak in each half
/// period.
pub fn ring_down(
    p: &hoop::scenario::build::ExpandProblem,
    x: &[hoop::Vec3],
    shape: &[hoop::Vec3],
    omega: f64,
    periods: f64,
) -> (f64, f64) {
    let mut model = p.model.clone();
    let period = 2.0 * std::f64::consts::PI / omega;
    model.dt_max = period / 400.0;
    model.tolerance = 1e-8;
    let x0 = hoop::studies::modes::displaced(&model.mech, x, shape, 1e-4 * model.radius)
        .expect("displaced");
    let mut st = model.initial_state(&x0, &p.rigid0).expect("state");
    let mut ws = hoop::integrate::flexible::Workspace::default();
    let m = model.mech.mass.clone();
    let q = |st: &hoop::system::flexible::State| -> f64 {
        (0..x.len())
            .map(|i| m[i] * shape[i].dot(&(hoop::Vec3::from(st.x[i]) - x[i])))
            .sum()
    };
    let (mut t_prev, mut q_prev) = (st.t, q(&st));
    let mut crossings = Vec::new();
    let mut peaks: Vec<(f64, f64)> = Vec::new();
    let mut peak = (0.0, 0.0);
    while st.t < periods * period {
        model.step(&mut st, &mut ws).expect("step");
        let qn = q(&st);
        if q_prev.signum() != qn.signum() && qn != 0.0 {
            crossings.push(t_prev + (st.t - t_prev) * q_prev / (q_prev - qn));
            if crossings.len() > 1 {
                peaks.push(peak);
            }
            peak = (0.0, 0.0);
        }
        if qn.abs() > peak.1 {
            peak = (st.t, qn.abs());
        }
        (t_prev, q_prev) = (st.t, qn);
    }
    assert!(crossings.len() >= 4, "{} zero crossings", crossings.len());
    let half = (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
    let k = peaks.len() as f64;
    let (st_, sl) = (
        peaks.iter().map(|p| p.0).sum::<f64>() / k,
        peaks.iter().map(|p| p.1.ln()).sum::<f64>() / k,
    );
    let slope = peaks
        .iter()
        .map(|p| (p.0 - st_) * (p.1.ln() - sl))
        .sum::<f64>()
        / peaks.iter().map(|p| (p.0 - st_).powi(2)).sum::<f64>();
    (std::f64::consts::PI / half, -slope)
}

/// The default coil as an undamped `nodes`-node circle (bending viscosity and shape damping 0),
/// edited by `edit`, for the modes tests.
pub fn ring_problem(
    nodes: usize,
    edit: impl FnOnce(&mut hoop::scenario::CoilSpec),
) -> hoop::scenario::build::ExpandProblem {
    let mut spec = hoop::scenario::CoilSpec {
        shape: Some(hoop::scenario::Shape::Circle),
        nodes,
        damping: 0.0,
        shape_damping: 0.0,
        ..hoop::scenario::CoilSpec::default()
    };
    edit(&mut spec);
    let mut s = hoop::scenario::Scenario {
        coil: vec![spec],
        ..hoop::scenario::Scenario::default()
    };
    s.solver.t_end = Some(1.0);
    hoop::scenario::build::build_expand(&s, Path::new("<test>")).expect("build")
}

/// `(ρR⁴)⁻¹` (1/(N m² s²)) of the coil, `R = P/2π`: a bending stiffness times it is the ring's
/// `λ = EI/ρR⁴` (1/s²).
pub fn per_ei(p: &hoop::scenario::build::ExpandProblem) -> f64 {
    let m = &p.model.mech;
    let perimeter: f64 = m.rest.iter().sum();
    let rho = m.mass.iter().sum::<f64>() / perimeter;
    let r = perimeter / (2.0 * std::f64::consts::PI);
    1.0 / (rho * r.powi(4))
}

/// The first mode of `kind` and wavenumber `n`.
pub fn find(
    rep: &hoop::studies::modes::ModesReport,
    kind: hoop::studies::modes::ModeKind,
    n: usize,
) -> &hoop::studies::modes::Mode {
    rep.modes
        .iter()
        .find(|m| m.kind == kind && m.wavenumber == n)
        .unwrap_or_else(|| panic!("no {kind:?} mode n = {n} among {}", rep.modes.len()))
}
