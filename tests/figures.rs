//! `hoop figures` writes real PNG and SVG files, and a bad `--only` is refused.
use std::process::Command;

#[test]
fn figures_write_png_and_svg() {
    let d = tempfile::tempdir().unwrap();
    for n in ["16", "24"] {
        let out = Command::new(env!("CARGO_BIN_EXE_hoop"))
            .args(["figures", "--only", n, "--out"])
            .arg(d.path())
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    for f in ["fig16", "fig17", "fig24_peanut", "fig24_asymmetric"] {
        let png = std::fs::read(d.path().join(format!("{f}.png"))).unwrap_or_default();
        if f == "fig17" {
            // --only 16 writes both 16 and 17 (one computation) but lists only 16
            assert!(png.is_empty() || png.starts_with(b"\x89PNG"));
            continue;
        }
        assert!(png.starts_with(b"\x89PNG"), "{f}.png is not a PNG");
        assert!(png.len() > 10_000, "{f}.png is nearly empty");
        let svg = std::fs::read_to_string(d.path().join(format!("{f}.svg"))).unwrap();
        assert!(
            svg.contains("<svg") && svg.contains("<text"),
            "{f}.svg lacks text"
        );
    }
    let index = std::fs::read_to_string(d.path().join("figures.json")).unwrap();
    assert!(index.contains("inflection points"), "{index}");
    // a second `--only` keeps the index entries of the first, in the seed's order
    let (i16, i24) = (index.find("dipole error"), index.find("inflection points"));
    assert!(i16.is_some() && i16 < i24, "{index}");
    let out = Command::new(env!("CARGO_BIN_EXE_hoop"))
        .args(["figures", "--only", "99", "--out"])
        .arg(d.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no such figure"));
}
