//! The plain-text coil mesh format: reader and writer.
//!
//! A mesh file is UTF-8 text with one node per line, `x y z` in metres, separated by
//! whitespace (any Rust `f64` syntax: `1`, `-0.5`, `2.5e-3`, `+.5`). `#` starts a comment,
//! either a whole line or after a node; blank lines are ignored. The coil is a closed loop:
//! the last node connects back to the first, so the first node must **not** be repeated at
//! the end.
//!
//! Comment lines at the top of the file (before the first node) of the form `# key: value`
//! are header entries, where `key` is made of ASCII letters, digits, `_`, `-` and `.`.
//! Recognised keys:
//!
//! - `name`: the coil name;
//! - `length_m`: the wire length in metres; when present the reader checks that the nodes'
//!   perimeter matches it to `1e-6` relative;
//! - `wire_radius_m`: the radius of the wire (winding bundle) in metres;
//! - `description`: free text.
//!
//! Other keys are kept in [`Mesh::header`]; comments that are not `key: value` are ignored.
//!
//! ```text
//! # name: square
//! # length_m: 4
//! 0 0 0
//! 1 0 0   # trailing comment
//! 1 1 0
//! 0 1 0
//! ```
//!
//! The reader rejects a line without exactly 3 numbers, a token that is not a number,
//! NaN and infinity, fewer than 3 nodes, consecutive coincident nodes (closer than `1e-12`
//! times the perimeter), a last node that repeats the first, and a `length_m` that does not
//! match — each as [`HoopError::Mesh`] naming the 1-based line (0 for the whole file).

use std::collections::BTreeMap;
use std::path::Path;

use crate::error::{HoopError, Result};
use crate::geometry::folds::polyline_length;
use crate::Vec3;

/// Relative tolerance for the `length_m` header check.
pub const LENGTH_TOLERANCE: f64 = 1e-6;
/// Two consecutive nodes closer than this fraction of the perimeter coincide.
pub const COINCIDENT_TOLERANCE: f64 = 1e-12;

/// A closed coil read from or written to a mesh file.
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    /// The coil name (header key `name`), if any.
    pub name: Option<String>,
    /// The nodes in metres, in loop order; the loop closes from the last node to the first.
    pub nodes: Vec<Vec3>,
    /// All header entries (`# key: value` lines at the top), including `name` and `length_m`.
    pub header: BTreeMap<String, String>,
}

impl Mesh {
    /// A mesh with the given name and nodes and no other header entries.
    pub fn new(name: Option<String>, nodes: Vec<Vec3>) -> Self {
        Mesh {
            name,
            nodes,
            header: BTreeMap::new(),
        }
    }

    /// Perimeter of the closed loop of nodes, in metres.
    pub fn perimeter(&self) -> f64 {
        polyline_length(&self.nodes)
    }
}

/// Whether `key` may be a header key.
fn valid_key(key: &str) -> bool {
    !key.is_empty()
        && key
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))
}

/// Splits the text of a comment (after `#`) into a header `(key, value)`, if it is one.
fn header_entry(comment: &str) -> Option<(&str, &str)> {
    let (key, value) = comment.split_once(':')?;
    let key = key.trim();
    valid_key(key).then(|| (key, value.trim()))
}

/// Parses mesh text. `path` is used only in error messages.
///
/// # Errors
/// [`HoopError::Mesh`] with the 1-based line (0 for the whole file) for any violation of the
/// format described in the [module documentation](self).
pub fn parse_mesh(text: &str, path: &Path) -> Result<Mesh> {
    let err = |line: usize, reason: String| HoopError::Mesh {
        path: path.to_path_buf(),
        line,
        reason,
    };
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut header: BTreeMap<String, String> = BTreeMap::new();
    let mut header_line: BTreeMap<String, usize> = BTreeMap::new();
    let mut length_m: Option<(f64, usize)> = None;
    let mut nodes: Vec<Vec3> = Vec::new();
    let mut lines: Vec<usize> = Vec::new();

    for (index, raw) in text.lines().enumerate() {
        let line_no = index + 1;
        let (content, comment) = match raw.find('#') {
            Some(i) => (&raw[..i], Some(&raw[i + 1..])),
            None => (raw, None),
        };
        let content = content.trim();
        if content.is_empty() {
            let entry = comment.and_then(header_entry);
            if let (true, Some((key, value))) = (nodes.is_empty(), entry) {
                if let Some(first) = header_line.get(key) {
                    return Err(err(
                        line_no,
                        format!("duplicate header key `{key}` (first given on line {first})"),
                    ));
                }
                if matches!(key, "length_m" | "wire_radius_m") {
                    let v = value
                        .parse::<f64>()
                        .ok()
                        .filter(|v| v.is_finite() && *v > 0.0)
                        .ok_or_else(|| {
                            err(
                                line_no,
                                format!(
                                    "header `{key}`: `{value}` is not a positive number of metres"
                                ),
                            )
                        })?;
                    if key == "length_m" {
                        length_m = Some((v, line_no));
                    }
                }
                header_line.insert(key.to_string(), line_no);
                header.insert(key.to_string(), value.to_string());
            }
            continue;
        }
        let tokens: Vec<&str> = content.split_whitespace().collect();
        if tokens.len() != 3 {
            let hint = if content.contains(',') {
                "; separate the numbers with spaces, not commas"
            } else {
                ""
            };
            return Err(err(
                line_no,
                format!("expected 3 numbers `x y z`, found {}{hint}", tokens.len()),
            ));
        }
        let mut xyz = [0.0f64; 3];
        for (slot, token) in xyz.iter_mut().zip(&tokens) {
            let value: f64 = token
                .parse()
                .map_err(|_| err(line_no, format!("`{token}` is not a number")))?;
            if !value.is_finite() {
                return Err(err(
                    line_no,
                    format!("`{token}` is not a finite number (NaN and infinity are not allowed)"),
                ));
            }
            *slot = value;
        }
        nodes.push(Vec3::new(xyz[0], xyz[1], xyz[2]));
        lines.push(line_no);
    }

    let n = nodes.len();
    if n < 3 {
        return Err(err(
            0,
            format!("a closed coil needs at least 3 nodes, found {n}"),
        ));
    }
    let perimeter = polyline_length(&nodes);
    if !perimeter.is_finite() {
        return Err(err(
            0,
            "the coordinates are too large: the perimeter overflows".to_string(),
        ));
    }
    let tolerance = COINCIDENT_TOLERANCE * perimeter;
    let closing = (nodes[n - 1] - nodes[0]).norm();
    if closing <= tolerance {
        return Err(err(
            lines[n - 1],
            format!(
                "the last node (line {}) repeats the first node (line {}); the loop closes \
                 implicitly, so remove the repeated closing node",
                lines[n - 1],
                lines[0]
            ),
        ));
    }
    for i in 1..n {
        let d = (nodes[i] - nodes[i - 1]).norm();
        if d <= tolerance {
            return Err(err(
                lines[i],
                format!(
                    "consecutive nodes on lines {} and {} coincide (distance {d:?} m, at most \
                     {COINCIDENT_TOLERANCE:e} times the perimeter {perimeter:?} m); remove one",
                    lines[i - 1],
                    lines[i]
                ),
            ));
        }
    }
    if let Some((expected, line)) = length_m {
        let relative = (perimeter - expected).abs() / expected;
        if relative > LENGTH_TOLERANCE {
            return Err(err(
                line,
                format!(
                    "mesh length {expected:?} m does not match its nodes' perimeter \
                     {perimeter:?} m (relative difference {relative:.2e}, allowed \
                     {LENGTH_TOLERANCE:e})"
                ),
            ));
        }
    }
    let name = header.get("name").filter(|s| !s.is_empty()).cloned();
    Ok(Mesh {
        name,
        nodes,
        header,
    })
}

/// Reads and parses a mesh file.
///
/// # Errors
/// [`HoopError::Io`] if the file cannot be read; [`HoopError::Mesh`] if it is not UTF-8 text
/// or violates the format (see [`parse_mesh`]).
pub fn read_mesh(path: &Path) -> Result<Mesh> {
    let bytes = crate::limits::read_capped(path, crate::limits::MAX_DATA_FILE_BYTES)?;
    let text = String::from_utf8(bytes).map_err(|e| {
        let offset = e.utf8_error().valid_up_to();
        let line = 1 + e.as_bytes()[..offset]
            .iter()
            .filter(|&&b| b == b'\n')
            .count();
        HoopError::Mesh {
            path: path.to_path_buf(),
            line,
            reason: format!("not UTF-8 text (invalid byte at offset {offset})"),
        }
    })?;
    parse_mesh(&text, path)
}

/// Replaces line breaks so that a header value stays on its line.
fn one_line(value: &str) -> String {
    value.replace(['\r', '\n'], " ").trim().to_string()
}

/// Formats a mesh as text: the header (`name` first — from [`Mesh::name`], else from the
/// header map — then `length_m`, then the other header keys in order), a comment line, and
/// one node per line with 17 significant digits (`{:.16e}`), which reads back bit-exactly.
///
/// `length_m` is always written as the nodes' perimeter (a `length_m` entry in the header map
/// is replaced), so the file passes its own length check. Line breaks in values become
/// spaces; characters not allowed in keys become `_`, and empty keys are dropped.
pub fn format_mesh(mesh: &Mesh) -> String {
    use std::fmt::Write as _;
    let mut out = String::new();
    let name = mesh
        .name
        .as_deref()
        .or_else(|| mesh.header.get("name").map(String::as_str));
    if let Some(name) = name {
        let _ = writeln!(out, "# name: {}", one_line(name));
    }
    let perimeter = mesh.perimeter();
    if perimeter.is_finite() && perimeter > 0.0 {
        let _ = writeln!(out, "# length_m: {perimeter:?}");
    }
    for (key, value) in &mesh.header {
        if key == "name" || key == "length_m" {
            continue;
        }
        let key: String = key
            .trim()
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.') {
                    c
                } else {
                    '_'
                }
            })
            .collect();
        if key.is_empty() || key == "name" || key == "length_m" {
            continue;
        }
        let _ = writeln!(out, "# {key}: {}", one_line(value));
    }
    let _ = writeln!(
        out,
        "# x y z in metres, one node per line; the loop closes from the last node to the first"
    );
    for p in &mesh.nodes {
        let _ = writeln!(out, "{:>24.16e} {:>24.16e} {:>24.16e}", p.x, p.y, p.z);
    }
    out
}

/// Writes `mesh` to `path` in the format of [`format_mesh`].
///
/// The text is parsed back before writing, so a mesh that could not be read (fewer than 3
/// nodes, non-finite or coincident nodes, a repeated closing node) is refused and no file is
/// written; such errors name the line the node would have had in the file.
///
/// # Errors
/// [`HoopError::Mesh`] for an invalid mesh, [`HoopError::Io`] if the file cannot be written.
pub fn write_mesh(path: &Path, mesh: &Mesh) -> Result<()> {
    let text = format_mesh(mesh);
    parse_mesh(&text, path)?;
    std::fs::write(path, text).map_err(|source| HoopError::Io {
        path: path.to_path_buf(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn p() -> PathBuf {
        PathBuf::from("test.txt")
    }

    /// The line and reason of a mesh error.
    fn mesh_err(text: &str) -> (usize, String) {
        match parse_mesh(text, &p()) {
            Err(HoopError::Mesh { line, reason, path }) => {
                assert_eq!(path, p());
                (line, reason)
            }
            other => panic!("expected a mesh error, got {other:?}"),
        }
    }

    const SQUARE: &str = "# name: square\n# length_m: 4\n# description: unit square: test\n\
                          0 0 0\n1 0 0   # trailing\n\n  # a comment\n1 1 0\n0 1 0\n";

    #[test]
    fn parses_nodes_header_and_comments() {
        let m = parse_mesh(SQUARE, &p()).unwrap();
        assert_eq!(m.name.as_deref(), Some("square"));
        assert_eq!(m.nodes.len(), 4);
        assert_eq!(m.nodes[1], Vec3::new(1.0, 0.0, 0.0));
        assert_eq!(m.header["length_m"], "4");
        assert_eq!(m.header["description"], "unit square: test");
        assert!((m.perimeter() - 4.0).abs() < 1e-15);
    }

    #[test]
    fn accepts_any_float_syntax_crlf_and_bom() {
        let text = "\u{feff}# name: x\r\n1e0 +0 -0.0\r\n.5 5. 0\r\n2.5E-1 1 1e-300\r\n";
        let m = parse_mesh(text, &p()).unwrap();
        assert_eq!(m.name.as_deref(), Some("x"));
        assert_eq!(m.nodes[1], Vec3::new(0.5, 5.0, 0.0));
        assert_eq!(m.nodes[2], Vec3::new(0.25, 1.0, 1e-300));
        assert!(m.nodes[0].z.is_sign_negative());
    }

    #[test]
    fn header_only_at_the_top() {
        let m = parse_mesh("0 0 0\n# name: late\n1 0 0\n0 1 0\n", &p()).unwrap();
        assert_eq!(m.name, None);
        assert!(m.header.is_empty());
        // A comment that is not `key: value` does not end the header.
        let m = parse_mesh("# a coil\n# name: a\n0 0 0\n1 0 0\n0 1 0\n", &p()).unwrap();
        assert_eq!(m.name.as_deref(), Some("a"));
    }

    #[test]
    fn wrong_field_count() {
        let (line, reason) = mesh_err("0 0 0\n1 0\n0 1 0\n");
        assert_eq!(line, 2);
        assert_eq!(reason, "expected 3 numbers `x y z`, found 2");
        let (line, reason) = mesh_err("0 0 0\n1 0 0 4\n0 1 0\n");
        assert_eq!(
            (line, reason.as_str()),
            (2, "expected 3 numbers `x y z`, found 4")
        );
        let (_, reason) = mesh_err("0,0,0\n");
        assert!(reason.contains("not commas"), "{reason}");
    }

    #[test]
    fn token_not_a_number() {
        let (line, reason) = mesh_err("# name: a\n0 0 0\n1 zero 0\n0 1 0\n");
        assert_eq!(line, 3);
        assert!(reason.contains("`zero` is not a number"), "{reason}");
    }

    #[test]
    fn nan_and_infinity() {
        for bad in ["NaN", "inf", "-infinity"] {
            let (line, reason) = mesh_err(&format!("0 0 0\n1 0 0\n0 {bad} 0\n"));
            assert_eq!(line, 3);
            assert!(reason.contains("not a finite number"), "{reason}");
            assert!(reason.contains(bad), "{reason}");
        }
        let (line, _) = mesh_err("0 0 0\n1 0 0\n1e400 1 0\n");
        assert_eq!(line, 3);
    }

    #[test]
    fn too_few_nodes() {
        let (line, reason) = mesh_err("# name: a\n0 0 0\n1 0 0\n");
        assert_eq!(line, 0);
        assert!(reason.contains("at least 3 nodes, found 2"), "{reason}");
        assert_eq!(mesh_err("").0, 0);
    }

    #[test]
    fn coincident_consecutive_nodes() {
        let (line, reason) = mesh_err("0 0 0\n1 0 0\n\n1 0 0\n0 1 0\n");
        assert_eq!(line, 4);
        assert!(reason.contains("lines 2 and 4 coincide"), "{reason}");
        // Within 1e-12 of the perimeter counts as coincident.
        let (line, _) = mesh_err("0 0 0\n1 0 0\n1 1e-13 0\n0 1 0\n");
        assert_eq!(line, 3);
        // All nodes equal.
        assert!(parse_mesh("1 1 1\n1 1 1\n1 1 1\n", &p()).is_err());
    }

    #[test]
    fn repeated_closing_node() {
        let (line, reason) = mesh_err("0 0 0\n1 0 0\n0 1 0\n0 0 0\n");
        assert_eq!(line, 4);
        assert!(
            reason.contains("remove the repeated closing node"),
            "{reason}"
        );
        assert!(
            reason.contains("line 4") && reason.contains("line 1"),
            "{reason}"
        );
    }

    #[test]
    fn length_header_must_match() {
        let text = "# length_m: 3.0\n1 0 0\n0 1 0\n-1 0 0\n0 -1 0\n";
        let (line, reason) = mesh_err(text);
        assert_eq!(line, 1);
        assert!(
            reason.starts_with("mesh length 3.0 m does not match its nodes' perimeter 5.65685"),
            "{reason}"
        );
        let ok = format!(
            "# length_m: {}\n1 0 0\n0 1 0\n-1 0 0\n0 -1 0\n",
            4.0 * 2f64.sqrt() * (1.0 + 5e-7)
        );
        assert!(parse_mesh(&ok, &p()).is_ok());
        let (line, reason) = mesh_err("# length_m: long\n0 0 0\n1 0 0\n0 1 0\n");
        assert_eq!(line, 1);
        assert!(
            reason.contains("`long` is not a positive number"),
            "{reason}"
        );
        let (line, _) = mesh_err("# wire_radius_m: -1\n0 0 0\n1 0 0\n0 1 0\n");
        assert_eq!(line, 1);
    }

    #[test]
    fn duplicate_header_key() {
        let (line, reason) = mesh_err("# name: a\n# name: b\n0 0 0\n1 0 0\n0 1 0\n");
        assert_eq!(line, 2);
        assert!(reason.contains("duplicate header key `name`"), "{reason}");
    }

    #[test]
    fn error_message_names_file_and_line() {
        let e = parse_mesh("0 0 0\n1 0\n", Path::new("meshes/x.txt")).unwrap_err();
        assert_eq!(
            e.to_string(),
            "meshes/x.txt:2: expected 3 numbers `x y z`, found 2"
        );
    }

    #[test]
    fn round_trip_is_bit_exact() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("loop.txt");
        let nodes: Vec<Vec3> = (0..97)
            .map(|k| {
                let t = 2.0 * std::f64::consts::PI * k as f64 / 97.0;
                Vec3::new(
                    0.5 * t.cos() + 1e-17 * k as f64,
                    0.3 * t.sin(),
                    -0.0 + 1e-300 * k as f64,
                )
            })
            .collect();
        let mut mesh = Mesh::new(Some("round trip".into()), nodes);
        mesh.header.insert("wire_radius_m".into(), "0.002".into());
        mesh.header
            .insert("description".into(), "two\nlines".into());
        mesh.header.insert("length_m".into(), "999".into()); // replaced on writing
        write_mesh(&path, &mesh).unwrap();
        let back = read_mesh(&path).unwrap();
        assert_eq!(back.name.as_deref(), Some("round trip"));
        assert_eq!(back.nodes.len(), mesh.nodes.len());
        for (a, b) in back.nodes.iter().zip(&mesh.nodes) {
            for i in 0..3 {
                assert_eq!(a[i].to_bits(), b[i].to_bits());
            }
        }
        assert_eq!(back.header["wire_radius_m"], "0.002");
        assert_eq!(back.header["description"], "two lines");
        assert_eq!(
            back.header["length_m"].parse::<f64>().unwrap(),
            mesh.perimeter()
        );
        // Formatting the read mesh again gives the same text.
        assert_eq!(format_mesh(&back), std::fs::read_to_string(&path).unwrap());
    }

    #[test]
    fn library_shapes_round_trip() {
        let lib = crate::geometry::folds::library(64, crate::geometry::folds::DEFAULT_FOLD_GAP_M);
        for (name, description, nodes) in lib.unwrap() {
            let mut mesh = Mesh::new(Some(name.to_string()), nodes);
            mesh.header.insert("description".into(), description);
            let back = parse_mesh(&format_mesh(&mesh), &p()).unwrap();
            assert_eq!(back.nodes, mesh.nodes, "{name}");
        }
    }

    #[test]
    fn write_refuses_invalid_meshes() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bad.txt");
        let two = Mesh::new(None, vec![Vec3::zeros(), Vec3::x()]);
        assert!(matches!(
            write_mesh(&path, &two),
            Err(HoopError::Mesh { line: 0, .. })
        ));
        let nan = Mesh::new(
            None,
            vec![Vec3::zeros(), Vec3::x(), Vec3::new(f64::NAN, 1.0, 0.0)],
        );
        assert!(matches!(
            write_mesh(&path, &nan),
            Err(HoopError::Mesh { .. })
        ));
        assert!(!path.exists());
    }

    #[test]
    fn io_and_utf8_errors() {
        let dir = tempfile::tempdir().unwrap();
        let missing = dir.path().join("missing.txt");
        assert!(matches!(read_mesh(&missing), Err(HoopError::Io { .. })));
        let bin = dir.path().join("bin.txt");
        std::fs::write(&bin, b"0 0 0\n1 0 \xff\n").unwrap();
        match read_mesh(&bin) {
            Err(HoopError::Mesh { line, reason, .. }) => {
                assert_eq!(line, 2);
                assert!(reason.contains("UTF-8"), "{reason}");
            }
            other => panic!("expected a mesh error, got {other:?}"),
        }
        let unwritable = dir.path().join("no/such/dir/x.txt");
        let ok = Mesh::new(None, vec![Vec3::zeros(), Vec3::x(), Vec3::y()]);
        assert!(matches!(
            write_mesh(&unwritable, &ok),
            Err(HoopError::Io { .. })
        ));
    }
}
