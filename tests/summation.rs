//! The scenario's `summation` keys reach every magnetic sum of a run and of `hoop force`: an
//! Expand run, a rigid run and the force report with the tree follow the direct ones within
//! what the tree's tolerance allows, and the summaries say which was used. (The tree's own
//! accuracy against direct sums is in tests/tree.rs.)
mod common;
use common::hoop;
use hoop::magnetics::summation::{SumKind, SumMethod, Summation};
use hoop::scenario::build::{build_expand, build_rigid, placed_coils};
use hoop::scenario::{CoilSpec, Mode, Scenario};
use hoop::Vec3;
use std::path::Path;

fn half_fold(nodes: usize, method: SumMethod) -> Scenario {
    let mut s = Scenario {
        coil: vec![CoilSpec {
            shape: Some("half_fold".parse().unwrap()),
            nodes,
            ..CoilSpec::default()
        }],
        summation: method,
        ..Scenario::default()
    };
    s.solver.t_end = Some(0.01);
    s.solver.output_every = Some(0.005);
    s.solver.steady_hold = Some(0.005);
    s
}

#[test]
fn an_expand_run_with_the_tree_follows_the_direct_run() {
    let p = Path::new("half.toml");
    let run = |m: SumMethod| {
        let prob = build_expand(&half_fold(512, m), p).unwrap();
        let mut last = Vec::new();
        let mut memory = Default::default();
        let sum =
            hoop::run::expand::simulate(&prob, &mut memory, |st| last = st.x.clone()).unwrap();
        (sum, last, prob.x0.clone())
    };
    let (sd, xd, x0) = run(SumMethod::Direct);
    let (st, xt, _) = run(SumMethod::Tree);
    assert_eq!(sd.summation, "direct");
    assert_eq!(st.summation, "tree (tolerance 1e-6)");
    // the coil moved centimetres; the tree's force error (1e-6 relative) and the step
    // controller's choices (local error 2e-6 R) move it by micrometres
    let moved = xd
        .iter()
        .zip(&x0)
        .map(|(a, b)| (Vec3::from(*a) - b).norm())
        .fold(0.0, f64::max);
    let diff = xd
        .iter()
        .zip(&xt)
        .map(|(a, b)| (Vec3::from(*a) - Vec3::from(*b)).norm())
        .fold(0.0, f64::max);
    assert!(moved > 1e-3, "the fold barely moved: {moved} m");
    assert!(
        diff < 1e-5 * 0.5,
        "tree vs direct: {diff} m after moving {moved} m"
    );
    assert!(
        (st.energy_balance_error_rel - sd.energy_balance_error_rel).abs() < 1e-4,
        "energy balance {} vs {}",
        st.energy_balance_error_rel,
        sd.energy_balance_error_rel
    );
}

#[test]
fn auto_takes_the_tree_above_the_crossover_only() {
    let auto = Summation::default();
    assert_eq!(auto.describe(SumKind::Consistent, 1024, 1024), "direct");
    assert_eq!(
        auto.describe(SumKind::Consistent, 8192, 8192),
        "tree (tolerance 1e-6)"
    );
    let p = Path::new("auto.toml");
    for (n, want) in [(256, "direct"), (8192, "tree (tolerance 1e-6)")] {
        let prob = build_expand(&half_fold(n, SumMethod::Auto), p).unwrap();
        assert_eq!(prob.model.summation_used(), want, "N = {n}");
    }
    let mut s = half_fold(64, SumMethod::Tree);
    s.summation_tolerance = Some(1e-9);
    let prob = build_expand(&s, p).unwrap();
    assert_eq!(prob.model.summation_used(), "tree (tolerance 1e-9)");
}

#[test]
fn a_rigid_run_with_the_tree_follows_the_direct_run() {
    let run = |m: SumMethod| {
        let text = hoop::scenario::presets::preset("separate-baseline").unwrap();
        let mut s = Scenario::from_toml(text, Path::new("separate-baseline")).unwrap();
        s.summation = m;
        s.solver.t_end = Some(40.0);
        for c in &mut s.coil {
            c.nodes = 65;
        }
        let prob = build_rigid(&s, Path::new("sep.toml")).unwrap();
        assert_eq!(
            prob.system.summation,
            s.summation(Path::new("sep.toml")).unwrap()
        );
        hoop::run::rigid::simulate(&prob).unwrap()
    };
    let (d, t) = (run(SumMethod::Direct), run(SumMethod::Tree));
    let (sd, stt) = (d.final_state.separation_m, t.final_state.separation_m);
    // coils of 65 nodes metres apart: every leaf pair is near for the tree's opening angle, so
    // it sums them exactly; at most 1e-6 relative off in any case
    assert!(
        ((sd - stt) / sd).abs() < 1e-6,
        "separation {stt} m (tree) vs {sd} m (direct)"
    );
}

#[test]
fn hoop_force_sums_as_the_scenario_or_the_flag_says() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path();
    let text = "summation = \"tree\"\nsummation_tolerance = 1e-8\n[[coil]]\nshape = \
                \"half_fold\"\nnodes = 2048\n";
    std::fs::write(p.join("tree.toml"), text).unwrap();
    let scen = Scenario::read(&p.join("tree.toml")).unwrap();
    assert_eq!(scen.mode, Mode::Expand);
    let coils = placed_coils(&scen, &p.join("tree.toml")).unwrap();
    let tree = hoop::studies::report::force_report(
        &coils,
        scen.force_law,
        &scen.summation(&p.join("tree.toml")).unwrap(),
    );
    let direct = hoop::studies::report::force_report(&coils, scen.force_law, &Summation::Direct);
    let (a, b) = (&tree.coils[0], &direct.coils[0]);
    assert_eq!(a.summation, "tree (tolerance 1e-8)");
    assert_eq!(b.summation, "direct");
    let rel = (a.mean_tension_n - b.mean_tension_n).abs() / b.mean_tension_n;
    assert!(rel < 1e-7, "mean tension tree vs direct: {rel:.2e}");
    assert!(
        a.mean_tension_n != b.mean_tension_n,
        "the tree was not used"
    );
    // the CLI: the scenario's keys, and --summation over them
    let (code, out, err) = hoop(&["force", "tree.toml"], p);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("summation               tree (tolerance 1e-8)"),
        "{out}"
    );
    let (code, out, err) = hoop(&["force", "tree.toml", "--summation", "direct"], p);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("summation               direct"), "{out}");
}
