//! The trade figures of seed chapter 4 (Figures 26-39), their data: which preset, which
//! families of curves over which dimensionless group, which metric of each run; and the runs
//! themselves (in parallel, without files). The drawing is [`super::trades`].

use super::{scenario, Line};
use crate::error::{HoopError, Result};
use crate::run::rigid::{simulate, RigidSummary};
use crate::scenario::build::build_rigid as build;
use crate::scenario::Scenario;
use rayon::prelude::*;
use std::path::Path;

/// One trade figure.
pub(super) struct Spec {
    /// Seed figure number.
    pub number: &'static str,
    /// The preset it varies.
    pub preset: &'static str,
    /// Overrides of every run.
    pub fixed: Vec<String>,
    /// The curves: a label and the group values that make it.
    pub family: Vec<(String, Vec<(&'static str, f64)>)>,
    /// The x group.
    pub x: &'static str,
    /// Its values.
    pub xs: Vec<f64>,
    /// The metric of a run.
    pub metric: Metric,
    /// The y axis.
    pub ylabel: &'static str,
    /// Whether y is logarithmic.
    pub ylog: bool,
    /// The title's subject.
    pub title: String,
}

/// The trade figures' specifications: for each seed figure of chapter 4 (26-39) the preset,
/// fixed overrides, the family of curves (groups per curve), the x group and its values, the
/// metric and the labels.
pub(super) fn specs(points: usize) -> Result<Vec<Spec>> {
    let gammas = logspace(0.1, 100.0, points);
    let xis = logspace(1e-3, 10.0, points);
    // baselines of the presets (seed Table 8: 0.065, 0.010, 0.045, 7.443e-4 rounded)
    let base = |preset_name: &str, g: &str| -> Result<f64> {
        let p = Path::new("<figures>");
        let s = scenario(preset_name, &[])?;
        crate::scenario::params::groups(&s, p)?
            .get(g)
            .ok_or_else(|| HoopError::param(g, "not a group of the preset"))
    };
    let b0 = base("separate-baseline", "b*")?;
    let k0 = base("separate-baseline", "k*")?;
    let beta0 = base("unfold-baseline", "beta*")?;
    let kappa0 = base("unfold-baseline", "kappa*")?;
    let long = vec![
        "solver.t_end=3000".to_string(),
        "solver.steady_hold=100".to_string(),
    ];
    let pi = std::f64::consts::PI;
    let pow = |e: f64| 10f64.powf(e);
    let fam = |g: &'static str,
               base: f64,
               exps: &[f64],
               sym: &str|
     -> Vec<(String, Vec<(&'static str, f64)>)> {
        exps.iter()
            .map(|&e| (format!("{sym} = 10^{e} {sym}0"), vec![(g, base * pow(e))]))
            .collect()
    };
    let vals = |g: &'static str,
                vs: &[f64],
                fmt: &dyn Fn(f64) -> String|
     -> Vec<(String, Vec<(&'static str, f64)>)> {
        vs.iter().map(|&v| (fmt(v), vec![(g, v)])).collect()
    };
    let mut free_fixed = long.clone();
    free_fixed.push("solver.t_end=100000".into());
    free_fixed.push("solver.dt_max=100".into());
    // seed Figures 37-38: theta_init from pi/32 to 3 pi/4 at a fixed theta_0
    let theta_init_family = |theta0: f64| -> Vec<(String, Vec<(&'static str, f64)>)> {
        [
            pi / 32.0,
            pi / 16.0,
            pi / 8.0,
            pi / 4.0,
            pi / 2.0,
            3.0 * pi / 4.0,
        ]
        .iter()
        .map(|&t| {
            (
                format!("theta_init = {:.0} deg", t.to_degrees()),
                vec![("theta_0", theta0), ("theta_init", t)],
            )
        })
        .collect()
    };
    let specs = vec![
        Spec {
            number: "26",
            preset: "free-baseline",
            fixed: free_fixed,
            family: [0.5, 1.5, 2.5, 3.5, 4.5, 5.5]
                .iter()
                .map(|&d| {
                    (
                        format!("d*_start = {d}"),
                        vec![("d*_start", d), ("stop", 20.0 * d)],
                    )
                })
                .collect(),
            x: "gamma",
            xs: gammas.clone(),
            metric: separation_time,
            ylabel: "time to separate to 20 d_start (s)",
            ylog: true,
            title: "free coils: time to 20 d_start vs gamma".into(),
        },
        Spec {
            number: "27",
            preset: "separate-baseline",
            fixed: long.clone(),
            family: fam(
                "b*",
                b0,
                &[-5.0, -2.0, -1.0, 0.0, 0.25, 0.5, 0.75, 1.0],
                "b*",
            ),
            x: "gamma",
            xs: gammas.clone(),
            metric: deployment_time,
            ylabel: "deployment time T (s)",
            ylog: true,
            title: "Separate: T vs gamma for b*".into(),
        },
        Spec {
            number: "28",
            preset: "separate-baseline",
            fixed: long.clone(),
            family: fam("k*", k0, &[-0.5, -0.25, 0.0, 0.25, 0.5, 0.75, 1.0], "k*"),
            x: "gamma",
            xs: gammas.clone(),
            metric: deployment_time,
            ylabel: "deployment time T (s)",
            ylog: true,
            title: "Separate: T vs gamma for k*".into(),
        },
        Spec {
            number: "29",
            preset: "separate-baseline",
            fixed: long.clone(),
            family: vals("d*_start", &[0.5, 1.5, 2.5, 3.5, 4.5, 5.5, 10.0], &|v| {
                format!("d*_start = {v}")
            }),
            x: "gamma",
            xs: gammas.clone(),
            metric: deployment_time,
            ylabel: "deployment time T (s)",
            ylog: true,
            title: "Separate: T vs gamma for d*_start".into(),
        },
        Spec {
            number: "30",
            preset: "separate-baseline",
            fixed: long.clone(),
            family: vals("L*_t", &[5.0, 6.0, 7.0, 8.0, 9.0, 10.0], &|v| {
                format!("L*_t = {v}")
            }),
            x: "gamma",
            xs: gammas.clone(),
            metric: deployment_time,
            ylabel: "deployment time T (s)",
            ylog: true,
            title: "Separate: T vs gamma for L*_t 5-10".into(),
        },
        Spec {
            number: "31",
            preset: "separate-baseline",
            fixed: long.clone(),
            family: vals("L*_t", &[5.0, 8.0, 12.0, 16.0, 20.0], &|v| {
                format!("L*_t = {v}")
            }),
            x: "gamma",
            xs: gammas.clone(),
            metric: deployment_time,
            ylabel: "deployment time T (s)",
            ylog: true,
            title: "Separate: T vs gamma for L*_t 5-20".into(),
        },
        Spec {
            number: "32",
            preset: "separate-baseline",
            fixed: long.clone(),
            family: fam("k*", k0, &[-0.5, -0.25, 0.0, 0.25, 0.5, 0.75, 1.0], "k*"),
            x: "gamma",
            xs: gammas.clone(),
            metric: l_eq,
            ylabel: "equilibrium length L_eq / R",
            ylog: false,
            title: "Separate: L_eq* vs gamma for k*".into(),
        },
        Spec {
            number: "33",
            preset: "separate-baseline",
            fixed: long.clone(),
            family: vals("L*_t", &[6.0, 9.0, 12.0, 15.0, 18.0], &|v| {
                format!("L*_t = {v}")
            }),
            x: "gamma",
            xs: gammas.clone(),
            metric: l_eq,
            ylabel: "equilibrium length L_eq / R",
            ylog: false,
            title: "Separate: L_eq* vs gamma for L*_t".into(),
        },
        Spec {
            number: "34",
            preset: "separate-baseline",
            fixed: long.clone(),
            family: {
                let mut f = fam("b*", b0, &[-1.0, 0.0, 1.0], "b*");
                f.extend(vals("d*_start", &[4.0, 8.0], &|v| {
                    format!("d*_start = {v}")
                }));
                f
            },
            x: "gamma",
            xs: gammas.clone(),
            metric: l_eq,
            ylabel: "equilibrium length L_eq / R",
            ylog: false,
            title: "Separate: L_eq* vs gamma, any b* or d*_start".into(),
        },
        Spec {
            number: "35",
            preset: "unfold-baseline",
            fixed: long.clone(),
            family: fam(
                "beta*",
                beta0,
                &[-0.5, -0.25, 0.0, 0.25, 0.5, 0.75, 1.0],
                "beta*",
            ),
            x: "xi",
            xs: xis.clone(),
            metric: deployment_time,
            ylabel: "deployment time T (s)",
            ylog: true,
            title: "Unfold: T vs xi for beta*".into(),
        },
        Spec {
            number: "36",
            preset: "unfold-baseline",
            fixed: long.clone(),
            family: fam(
                "kappa*",
                kappa0,
                &[-0.75, -0.25, 0.09, 0.5, 1.0, 1.5],
                "kappa*",
            ),
            x: "xi",
            xs: xis.clone(),
            metric: deployment_time,
            ylabel: "deployment time T (s)",
            ylog: true,
            title: "Unfold: T vs xi for kappa*".into(),
        },
        Spec {
            number: "37",
            preset: "unfold-baseline",
            fixed: long.clone(),
            family: theta_init_family(pi / 8.0),
            x: "xi",
            xs: xis.clone(),
            metric: deployment_time,
            ylabel: "deployment time T (s)",
            ylog: true,
            title: "Unfold: T vs xi for theta_init, theta_0 = pi/8".into(),
        },
        Spec {
            number: "38",
            preset: "unfold-baseline",
            fixed: long.clone(),
            family: theta_init_family(3.0 * pi / 4.0),
            x: "xi",
            xs: xis.clone(),
            metric: deployment_time,
            ylabel: "deployment time T (s)",
            ylog: true,
            title: "Unfold: T vs xi for theta_init, theta_0 = 3pi/4".into(),
        },
        Spec {
            number: "39",
            preset: "unfold-baseline",
            fixed: long.clone(),
            family: {
                let mut f = Vec::new();
                for th0 in [0.0, pi / 4.0] {
                    for e in [-1.0, 0.0, 1.0, 2.0] {
                        f.push((
                            format!(
                                "kappa* = 10^{e} kappa0*, theta_0 = {:.0} deg",
                                th0.to_degrees()
                            ),
                            vec![("theta_0", th0), ("kappa*", kappa0 * pow(e))],
                        ));
                    }
                }
                f
            },
            x: "xi",
            xs: xis.clone(),
            metric: theta_eq,
            ylabel: "equilibrium angle theta_eq (deg)",
            ylog: false,
            title: "Unfold: theta_eq vs xi".into(),
        },
    ];
    Ok(specs)
}

/// A trade figure's curves: every run of its family over the x values (in parallel).
pub(super) struct Curves {
    /// One line per member of the family.
    pub lines: Vec<Line>,
    /// Runs.
    pub total: usize,
    /// Runs left out (not steady, or not separated, by t_end).
    pub missing: usize,
}

/// Run the trade `sp`: its curves.
pub(super) fn curves(sp: &Spec) -> Result<Curves> {
    let xs = &sp.xs;
    // "stop" is not a group: the stop separation of free flight in coil radii
    let radius = scenario(sp.preset, &sp.fixed)?.coil[0].radius;
    let mut family = Vec::new();
    let mut fixed_per: Vec<Vec<String>> = Vec::new();
    for (label, gs) in &sp.family {
        let mut fixed = sp.fixed.clone();
        let mut groups = Vec::new();
        for &(g, v) in gs {
            if g == "stop" {
                fixed.push(format!("solver.stop_separation={}", v * radius));
            } else {
                groups.push((g, v));
            }
        }
        family.push((label.clone(), groups));
        fixed_per.push(fixed);
    }
    let mut lines = Vec::new();
    let (mut total, mut missing) = (0, 0);
    for (k, (f, fixed)) in family.iter().zip(&fixed_per).enumerate() {
        let (mut l, t, m) = trade(
            sp.preset,
            fixed,
            std::slice::from_ref(f),
            sp.x,
            xs,
            sp.metric,
        )?;
        total += t;
        missing += m;
        for line in l.iter_mut() {
            line.color = k;
        }
        lines.extend(l);
    }
    Ok(Curves {
        lines,
        total,
        missing,
    })
}

/// A metric of one rigid run, for the trade figures.
pub(super) type Metric = fn(&RigidSummary, f64) -> Option<f64>;

fn deployment_time(m: &RigidSummary, _r: f64) -> Option<f64> {
    m.deployment_time_s
}

fn l_eq(m: &RigidSummary, r: f64) -> Option<f64> {
    m.steady.then_some(m.final_state.separation_m / r)
}

fn theta_eq(m: &RigidSummary, _r: f64) -> Option<f64> {
    if m.steady {
        m.final_state.hinge_angle_deg
    } else {
        None
    }
}

fn separation_time(m: &RigidSummary, _r: f64) -> Option<f64> {
    m.separation_time_s
}

/// Scenario text of a scenario (to apply further overrides).
fn text_of(s: &Scenario) -> Result<String> {
    s.to_toml_given()
}

/// One run of a trade: the preset with `fixed` overrides, then each `(group, value)` realised
/// in order by [`crate::scenario::params::to_sets`].
fn trade_run(name: &str, fixed: &[String], groups: &[(&str, f64)], metric: Metric) -> Result<f64> {
    let p = Path::new("<figures>");
    let mut s = scenario(name, fixed)?;
    for (g, v) in groups {
        let sets = crate::scenario::params::to_sets(&s, p, g, *v)?;
        s = Scenario::from_toml_with(&text_of(&s)?, p, &sets)?;
    }
    let prob = build(&s, p)?;
    let r = s.coil[0].radius;
    Ok(metric(&simulate(&prob)?, r).unwrap_or(f64::NAN))
}

/// A family of curves: one per `(label, extra groups)`, metric against the x group.
#[allow(clippy::too_many_arguments)]
fn trade(
    name: &str,
    fixed: &[String],
    family: &[(String, Vec<(&str, f64)>)],
    x_group: &str,
    xs: &[f64],
    metric: Metric,
) -> Result<(Vec<Line>, usize, usize)> {
    let jobs: Vec<(usize, usize)> = (0..family.len())
        .flat_map(|i| (0..xs.len()).map(move |j| (i, j)))
        .collect();
    let vals: Vec<Result<f64>> = jobs
        .par_iter()
        .map(|&(i, j)| {
            let mut g = family[i].1.clone();
            g.push((x_group, xs[j]));
            trade_run(name, fixed, &g, metric)
        })
        .collect();
    let mut lines: Vec<Line> = family
        .iter()
        .enumerate()
        .map(|(i, (l, _))| Line::new(l.clone(), Vec::new(), i))
        .collect();
    let mut missing = 0;
    for (&(i, j), v) in jobs.iter().zip(vals) {
        let v = v?;
        if v.is_finite() {
            lines[i].points.push((xs[j], v));
        } else {
            missing += 1;
        }
    }
    Ok((lines, jobs.len(), missing))
}

fn logspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| a * (b / a).powf(k as f64 / (n - 1).max(1) as f64))
        .collect()
}
