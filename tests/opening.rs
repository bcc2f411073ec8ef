//! The opening times (issue 18, item 3): the first times the enclosed area reaches 90% and 99%
//! of the circle's `π R²`, a measure of the opening that the ring-down's damping does not set.
use hoop::run::driver::Memory;
use hoop::scenario::Scenario;
use std::path::Path;

fn run(sets: &[&str]) -> hoop::run::expand::ExpandSummary {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let text = Scenario::default().to_toml().unwrap();
    let s = Scenario::from_toml_with(&text, Path::new("<t>"), &sets).unwrap();
    let prob = hoop::scenario::build::build_expand(&s, Path::new("<t>")).unwrap();
    hoop::run::expand::simulate(&prob, &mut Memory::default(), |_| {}).unwrap()
}

#[test]
fn the_half_folds_opening_times_converge_under_refinement() {
    // the half fold snaps open in ~0.05 s and flaps about the circle: the area first passes
    // 90% at 0.342 s and 99% at 0.759 s (64 nodes: 0.880 s, a flap that stays below 99%)
    let t = |n: usize| {
        let s = run(&[
            "coil.shape=half_fold",
            &format!("coil.nodes={n}"),
            "solver.t_end=1.0",
            "solver.steady_hold=1e9",
        ]);
        (s.opening_time_90_s.unwrap(), s.opening_time_99_s.unwrap())
    };
    let (a90, a99) = t(128);
    let (b90, b99) = t(256);
    eprintln!("128 nodes: {a90} s, {a99} s; 256 nodes: {b90} s, {b99} s");
    // the discretisation error of the opening at these N is well below 0.5% (512 nodes:
    // 0.3423 s and 0.7588 s)
    assert!((a90 - b90).abs() < 5e-3 * b90, "{a90} vs {b90}");
    assert!((a99 - b99).abs() < 5e-3 * b99, "{a99} vs {b99}");
    assert!(a90 < a99 && a99 < 1.0);
}

#[test]
fn a_coil_that_starts_open_has_opened_at_zero_and_one_that_never_opens_has_no_time() {
    let s = run(&["coil.shape=circle", "coil.nodes=32", "solver.t_end=0.05"]);
    assert_eq!(
        (s.opening_time_90_s, s.opening_time_99_s),
        (Some(0.0), Some(0.0))
    );
    // the half fold does not reach 90% in its first 10 ms
    let s = run(&["coil.shape=half_fold", "coil.nodes=32", "solver.t_end=0.01"]);
    assert_eq!((s.opening_time_90_s, s.opening_time_99_s), (None, None));
}
