//! Bad input gets a one-line error naming the file, line or key, exit code 2, and no panic.
mod common;
use common::hoop;
use std::path::Path;

fn expect_error(dir: &Path, file: &str, text: &str, needles: &[&str]) {
    std::fs::write(dir.join(file), text).unwrap();
    let (code, _, err) = hoop(&["force", file], dir);
    assert_eq!(code, 2, "{file}: exit code {code}, stderr: {err}");
    assert!(!err.contains("panicked"), "{file}: panic: {err}");
    assert_eq!(err.trim().lines().count(), 1, "{file}: not one line: {err}");
    for n in needles {
        assert!(err.contains(n), "{file}: message lacks `{n}`: {err}");
    }
}

const SQUARE: &str = "0 0 0\n1 0 0\n1 1 0\n0 1 0\n";

#[test]
fn mesh_errors_name_file_and_line() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path();
    expect_error(p, "num.txt", "0 0 0\n1 x 0\n1 1 0\n", &["num.txt:2", "x"]);
    expect_error(p, "few.txt", "0 0 0\n1 0 0\n", &["few.txt", "3 nodes"]);
    expect_error(p, "dup.txt", "0 0 0\n1 0 0\n1 0 0\n0 1 0\n", &["dup.txt:3"]);
    expect_error(p, "nan.txt", "0 0 0\n1 NaN 0\n1 1 0\n", &["nan.txt:2"]);
    expect_error(p, "inf.txt", "0 0 0\n1 inf 0\n1 1 0\n", &["inf.txt:2"]);
    expect_error(
        p,
        "two.txt",
        "0 0 0\n1 0\n1 1 0\n",
        &["two.txt:2", "3 numbers"],
    );
    // the wire of a figure-eight crosses itself: closer than 2a
    expect_error(
        p,
        "cross.txt",
        "0 0 0\n1 1 0\n1 0 0\n0 1 0\n",
        &["closer than twice the wire radius"],
    );
    let (code, _, err) = hoop(&["force", "missing.txt"], p);
    assert_eq!(code, 2);
    assert!(err.contains("missing.txt"), "{err}");
    // a valid square works
    std::fs::write(p.join("sq.txt"), SQUARE).unwrap();
    let (code, out, err) = hoop(&["force", "sq.txt", "--json"], p);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("\"mean_tension_n\""));
}

#[test]
fn scenario_errors_name_the_key() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path();
    expect_error(
        p,
        "unk.toml",
        "mode = \"expand\"\n[[coil]]\nradiuss = 0.5\n",
        &["unk.toml", "radiuss", "line 3"],
    );
    expect_error(
        p,
        "mode.toml",
        "mode = \"inflate\"\n",
        &["mode.toml", "inflate"],
    );
    expect_error(p, "nodes.toml", "[[coil]]\nnodes = 2\n", &["coil[0].nodes"]);
    // a 3-vector takes exactly three numbers (a fourth was once dropped without a word)
    for (key, value) in [
        ("center", "[0.0, 0.0, 5.0, 99.0]"),
        ("normal", "[0.0, 1.0]"),
    ] {
        expect_error(
            p,
            "vec.toml",
            &format!("[[coil]]\n{key} = {value}\n"),
            &[
                "vec.toml",
                "line 2",
                &format!("coil[0].{key}"),
                "three numbers",
            ],
        );
    }
    expect_error(
        p,
        "rad.toml",
        "[[coil]]\nradius = -0.5\n",
        &["coil[0].radius"],
    );
    expect_error(p, "turns.toml", "[[coil]]\nturns = 0\n", &["coil[0].turns"]);
    // the contact's damping and friction: finite and non-negative
    for (key, value) in [
        ("contact_damping", "-1.0"),
        ("friction", "-0.3"),
        ("friction", "nan"),
    ] {
        expect_error(
            p,
            "contact.toml",
            &format!("mode = \"expand\"\n[[coil]]\nshape = \"pop_up_tent\"\n{key} = {value}\n"),
            &["contact.toml", &format!("coil[0].{key}"), ">= 0"],
        );
    }
    expect_error(
        p,
        "wr.toml",
        "[[coil]]\nwire_radius = 0.0\n",
        &["coil[0].wire_radius"],
    );
    expect_error(
        p,
        "excl.toml",
        "[[coil]]\nexclusion = \"nearest\"\n",
        &["coil[0].exclusion"],
    );
    expect_error(
        p,
        "shape.toml",
        "[[coil]]\nshape = \"blob\"\n",
        &["coil[0].shape", "blob"],
    );
    expect_error(
        p,
        "gap0.toml",
        "[[coil]]\nshape = \"half_fold\"\nfold_gap = 0.0\n",
        &["gap0.toml", "coil[0].fold_gap", "positive"],
    );
    expect_error(
        p,
        "gapneg.toml",
        "[[coil]]\nshape = \"accordion3\"\nfold_gap = -0.01\n",
        &["coil[0].fold_gap", "positive"],
    );
    // too large for the shape: the half fold's semicircles need a radius of 2 gaps, the
    // pop-up tent's loops (radius R/3) 6 gaps
    expect_error(
        p,
        "gapbig.toml",
        "[[coil]]\nshape = \"half_fold\"\nfold_gap = 0.3\n",
        &["coil[0].fold_gap", "too large", "half_fold"],
    );
    expect_error(
        p,
        "gaptent.toml",
        "[[coil]]\nshape = \"pop_up_tent\"\nfold_gap = 0.03\n",
        &["coil[0].fold_gap", "too large", "pop_up_tent"],
    );
    expect_error(
        p,
        "num.toml",
        "[[coil]]\nradius = 0.5.1\n",
        &["num.toml", "line 2"],
    );
    expect_error(
        p,
        "mesh.toml",
        "[[coil]]\nmesh = \"nowhere.txt\"\n",
        &["nowhere.txt"],
    );
    let (code, _, err) = hoop(&["force", "absent.toml"], p);
    assert_eq!(code, 2);
    assert!(err.contains("absent.toml"), "{err}");
}

#[test]
fn scenario_with_two_coils_reports_mutual_force() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path();
    let text = "mode = \"separate\"\n[[coil]]\nnodes = 64\n[[coil]]\nnodes = 64\ncenter = [0.0, 0.0, 1.0]\n";
    std::fs::write(p.join("two.toml"), text).unwrap();
    let (code, out, err) = hoop(&["force", "two.toml", "--json"], p);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let fz0 = v["coils"][0]["force"][2].as_f64().unwrap();
    let fz1 = v["coils"][1]["force"][2].as_f64().unwrap();
    // same-sense currents attract; Newton's third law
    assert!(fz0 > 0.0 && fz1 < 0.0);
    assert!((fz0 + fz1).abs() < 1e-6 * fz0.abs());
    let exact = hoop::magnetics::exact::coaxial_force(0.5, 0.5, 1.0, 9000.0, 9000.0);
    // 64-node inscribed polygons: O((pi/N)^2) below the circle
    assert!(((fz1 - exact) / exact).abs() < 0.01, "{fz1} vs {exact}");
}

#[test]
fn fold_gap_errors_name_the_option() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path();
    // `hoop mesh --fold-gap`: refused before anything is written
    for gap in ["0", "-0.01", "0.03"] {
        let (code, _, err) = hoop(&["mesh", "--out", "lib", "--fold-gap", gap], p);
        assert_eq!(code, 2, "{gap}: {err}");
        assert!(err.contains("--fold-gap"), "{gap}: {err}");
        assert!(!err.contains("panicked"), "{err}");
        assert!(!p.join("lib").exists(), "{gap}");
    }
    let (code, _, err) = hoop(&["mesh", "--out", "lib", "--nodes", "64"], p);
    assert_eq!(code, 0, "{err}");
    let hf = std::fs::read_to_string(p.join("lib/half_fold.txt")).unwrap();
    assert!(hf.contains("0.0254 m apart"), "{hf}");
    // `--set coil.fold_gap` on the built-in half fold
    let (code, _, err) = hoop(&["force", "--set", "coil.fold_gap=0.3"], p);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("coil[0].fold_gap") && err.contains("too large"),
        "{err}"
    );
    let (code, _, err) = hoop(&["force", "--set", "coil.fold_gap=0.02"], p);
    assert_eq!(code, 0, "{err}");
}

#[test]
fn a_misspelt_choice_fails_when_read_naming_the_file_line_and_key() {
    // every string-typed key is an enum of the schema: the file's line and the full key, or the
    // key after an override
    let d = tempfile::tempdir().unwrap();
    let p = d.path();
    for (file, text, needles) in [
        (
            "motion.toml",
            "mode = \"separate\"\n[[coil]]\n[[coil]]\ncenter = [0.0, 0.0, 5.0]\nmotion = \"spin\"\n",
            vec!["motion.toml", "line 5", "`coil[1].motion`", "spin", "`axial`"],
        ),
        (
            "tether.toml",
            "mode = \"separate\"\n[tethers]\ndamping_model = \"viscous\"\n",
            vec!["line 3", "`tethers.damping_model`", "viscous"],
        ),
        (
            "start.toml",
            "mode = \"unfold\"\n[hinge]\nstart = \"sideways\"\n",
            vec!["line 3", "`hinge.start`", "sideways"],
        ),
        (
            "excl.toml",
            "[[coil]]\nexclusion = \"neighbours:x\"\n",
            vec!["line 2", "`coil[0].exclusion`", "whole number"],
        ),
        (
            "sum.toml",
            "summation = \"fast\"\n",
            vec!["sum.toml", "line 1", "`summation`", "fast", "`tree`"],
        ),
    ] {
        expect_error(p, file, text, &needles);
    }
    std::fs::write(
        p.join("ok.toml"),
        "mode = \"separate\"\n[[coil]]\n[[coil]]\n",
    )
    .unwrap();
    // the tolerance is checked where the sums are built: the file and the key, with the reason
    for (file, text, why) in [
        ("tol.toml", "summation_tolerance = 2.0\n", "(0, 1)"),
        ("tol0.toml", "summation_tolerance = 0.0\n", "(0, 1)"),
        (
            "direct.toml",
            "summation = \"direct\"\nsummation_tolerance = 1e-8\n",
            "no effect",
        ),
    ] {
        expect_error(p, file, text, &[file, "`summation_tolerance`", why]);
        std::fs::write(p.join(file), format!("mode = \"expand\"\n{text}")).unwrap();
        let (code, _, err) = hoop(&["run", file, "--out", "never"], p);
        assert_eq!(code, 2, "{err}");
        assert!(err.contains("`summation_tolerance`"), "{err}");
        assert!(
            !p.join("never").exists(),
            "{file}: a refused run wrote its folder"
        );
    }
    let (code, _, err) = hoop(&["force", "--summation", "quick"], p);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--summation") && err.contains("quick"),
        "{err}"
    );
    let (code, _, err) = hoop(&["force", "ok.toml", "--set", "coil[1].motion=\"spin\""], p);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("ok.toml") && err.contains("(after --set) `coil[1].motion`"),
        "{err}"
    );
}

#[test]
fn the_energy_tolerance_is_checked_and_refused_outside_expand() {
    let d = tempfile::tempdir().unwrap();
    for (args, why) in [
        (
            vec!["run", "--set", "solver.energy_tolerance=0"],
            "positive",
        ),
        (vec!["run", "--set", "solver.energy_tolerance=1.5"], "< 1"),
        (
            vec![
                "run",
                "--preset",
                "separate-baseline",
                "--set",
                "solver.energy_tolerance=1e-3",
            ],
            "Expand's flexible coil only",
        ),
    ] {
        let out = d.path().join("out");
        let mut a = args.clone();
        a.extend(["--out", out.to_str().unwrap()]);
        let (code, _, err) = hoop(&a, d.path());
        assert_eq!(code, 2, "{args:?}: exit {code}: {err}");
        assert!(err.contains("`solver.energy_tolerance`"), "{err}");
        assert!(err.contains(why), "{err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}

#[test]
fn a_shape_set_on_the_default_scenario_is_not_named_half_fold() {
    // the default scenario once named its coil `half_fold`, and an accordion set on it that
    // could not be meshed was reported as "coil 'half_fold'"
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("out");
    let (code, _, err) = hoop(
        &[
            "run",
            "--set",
            "coil.shape=accordion3",
            "--set",
            "coil.radius=5",
            "--out",
            out.to_str().unwrap(),
        ],
        d.path(),
    );
    assert_eq!(code, 2, "exit {code}: {err}");
    assert!(err.contains("penetrate"), "{err}");
    assert!(!err.contains("half_fold"), "{err}");
}
