//! `hoop mesh --stow`: a coil larger than its fairing folded to fit it, at the tape's bend
//! radius and layer gap (seed §1.1.2), and envelopes that cannot hold the coil refused.
mod common;
use common::hoop;
use hoop::geometry::stowage::{stow, Envelope, Pattern, StowSpec};
use std::f64::consts::PI;

const GAP: f64 = 0.0254;
const A: f64 = 0.002;

fn spec(d: f64, fd: f64, fh: f64) -> StowSpec {
    StowSpec {
        diameter_m: d,
        envelope: Envelope {
            diameter_m: fd,
            height_m: fh,
        },
        gap_m: GAP,
        wire_radius_m: A,
        nodes: hoop::geometry::stowage::default_nodes(d, GAP),
        count: None,
    }
}

#[test]
fn a_ten_metre_coil_fits_a_four_and_a_half_metre_fairing_both_ways() {
    let sp = spec(10.0, 4.5, 6.0);
    assert_eq!(sp.nodes, 4096);
    for pattern in [Pattern::Flower, Pattern::Accordion] {
        let s = stow(pattern, &sp).unwrap();
        // the whole wire, inside the envelope, bends and gaps as the tape allows
        assert!(
            (s.length_m - 10.0 * PI).abs() < 1e-9,
            "{pattern:?}: {}",
            s.length_m
        );
        assert!(
            s.radial_extent_m + A <= 2.25 + 1e-12,
            "{pattern:?}: {}",
            s.radial_extent_m
        );
        assert!(
            s.axial_extent_m + 2.0 * A <= 6.0,
            "{pattern:?}: {}",
            s.axial_extent_m
        );
        assert!(
            s.min_bend_radius_m >= 0.9 * GAP / 2.0,
            "{pattern:?}: {}",
            s.min_bend_radius_m
        );
        assert!(
            s.min_clearance_m >= 0.95 * GAP,
            "{pattern:?}: {}",
            s.min_clearance_m
        );
        // the nodes measured here, not the planner's own figures
        let r = s
            .nodes
            .iter()
            .map(|p| match pattern {
                Pattern::Flower => p.xy().norm(),
                Pattern::Accordion => p.y.abs(),
            })
            .fold(0.0, f64::max);
        assert!(r + A <= 2.25 + 1e-12, "{pattern:?}: nodes reach {r} m");
    }
    let f = stow(Pattern::Flower, &sp).unwrap();
    assert_eq!(f.count, 8, "the fewest petals with room at the centre");
    assert!(f.nodes.iter().all(|p| p.z == 0.0));
    let a = stow(Pattern::Accordion, &sp).unwrap();
    assert_eq!(
        a.count, 3,
        "legs of 5.2 m fit 6 m; two layers' 7.8 m do not"
    );
    // a low fairing: many short layers across the diameter
    let low = stow(Pattern::Accordion, &spec(10.0, 4.5, 0.5)).unwrap();
    assert!(
        low.count >= 30 && low.axial_extent_m + 2.0 * A <= 0.5,
        "{}",
        low.count
    );
}

#[test]
fn the_cli_writes_a_mesh_the_scenario_accepts() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path();
    let args = [
        "mesh",
        "--stow",
        "flower",
        "--diameter",
        "10",
        "--fairing-diameter",
        "4.5",
        "--fairing-height",
        "6",
        "--out",
        "m",
    ];
    let (code, out, err) = hoop(&args, p);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("8 petals"), "{out}");
    let mesh = p.join("m/stow_flower_10m.txt");
    assert!(mesh.exists());
    std::fs::write(
        p.join("s.toml"),
        "[[coil]]\nmesh = \"m/stow_flower_10m.txt\"\n",
    )
    .unwrap();
    // the start checks of a run (wire fits its bends, clearance) on the stowed coil
    let (code, out, err) = hoop(&["force", "s.toml"], p);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("nodes   4096"), "{out}");
    assert!(out.contains("perimeter 31.415927 m"), "{out}");
}

#[test]
fn envelopes_that_cannot_hold_the_coil_are_refused() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path();
    for (pattern, fd, fh, key) in [
        ("flower", "0.3", "6", "--fairing-diameter"),
        // 0.5 m legs need 32 layers, 1.6 m across
        ("accordion", "0.5", "0.5", "--fairing-height"),
        ("wreath", "4.5", "6", "--stow"),
    ] {
        let (code, _, err) = hoop(
            &[
                "mesh",
                "--stow",
                pattern,
                "--diameter",
                "10",
                "--fairing-diameter",
                fd,
                "--fairing-height",
                fh,
                "--out",
                "m",
            ],
            p,
        );
        assert_eq!(code, 2, "{pattern}: {err}");
        assert!(err.contains(key), "{pattern}: {err}");
        assert!(
            !p.join("m").exists(),
            "{pattern}: a refused stowage wrote files"
        );
    }
    // too few nodes for the bends; a negative diameter
    let mut sp = spec(10.0, 4.5, 6.0);
    sp.nodes = 1000;
    let e = stow(Pattern::Flower, &sp).unwrap_err().to_string();
    assert!(e.contains("nodes") && e.contains("2474"), "{e}");
    let e = stow(Pattern::Flower, &spec(-1.0, 4.5, 6.0))
        .unwrap_err()
        .to_string();
    assert!(e.contains("diameter"), "{e}");
    // more petals than fit at the centre
    let mut sp = spec(10.0, 4.5, 6.0);
    sp.count = Some(400);
    assert!(stow(Pattern::Flower, &sp).is_err());
}
