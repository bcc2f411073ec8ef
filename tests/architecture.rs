//! The layers of `src/` only look down (docs/architecture.md): a module never names, in code
//! (its unit tests included), a module of a layer above its own, and no source file depends on
//! itself through others (no cycle; unit tests, which may compare two modules with each other,
//! left out), as seen from the `crate::…` and `super::…` paths of every line that is not a
//! comment.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The layers, lowest first: a module may use its own layer and those below.
const LAYERS: [&[&str]; 11] = [
    &["error", "hts", "limits"],
    &["linalg"],
    &["geometry"],
    &["magnetics"],
    &["mechanics"],
    &["system"],
    &["integrate"],
    &["scenario"],
    &["run"],
    &["studies"],
    &["fuzzing"],
];

fn layer_of(top: &str) -> Option<usize> {
    LAYERS.iter().position(|l| l.contains(&top))
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("dir entry").path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// The module path of a file below `src/` (`run/expand.rs` → `["run", "expand"]`,
/// `run/mod.rs` → `["run"]`, `lib.rs` → `[]`).
fn module_of(rel: &Path) -> Vec<String> {
    let mut parts: Vec<String> = rel
        .iter()
        .map(|s| s.to_string_lossy().into_owned())
        .collect();
    let last = parts.pop().unwrap_or_default();
    let stem = last.trim_end_matches(".rs");
    if stem != "mod" && stem != "lib" {
        parts.push(stem.to_string());
    }
    parts
}

/// The code of a line: without a `//` comment (outside string literals) and without string
/// literals.
fn code_of(line: &str) -> String {
    let mut out = String::new();
    let mut in_str = false;
    let mut prev = ' ';
    let chars: Vec<char> = line.chars().collect();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        if in_str {
            if c == '"' && prev != '\\' {
                in_str = false;
            }
        } else if c == '"' {
            in_str = true;
        } else if c == '/' && chars.get(i + 1) == Some(&'/') {
            break;
        } else {
            out.push(c);
        }
        prev = if prev == '\\' && c == '\\' { ' ' } else { c };
        i += 1;
    }
    out
}

/// Module paths named after `prefix` (`crate::` or `super::`) in `code`: up to two segments.
fn paths_after(code: &str, prefix: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let mut rest = code;
    while let Some(k) = rest.find(prefix) {
        let before = rest[..k].chars().last();
        rest = &rest[k + prefix.len()..];
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
            continue;
        }
        let segs: Vec<String> = rest
            .split("::")
            .take(2)
            .map(|s| {
                s.chars()
                    .take_while(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || *c == '_')
                    .collect::<String>()
            })
            .take_while(|s| !s.is_empty())
            .collect();
        if !segs.is_empty() {
            out.push(segs);
        }
    }
    out
}

#[test]
fn layers_only_look_down_and_modules_form_no_cycle() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    // every module that is a file
    let modules: BTreeSet<Vec<String>> = files
        .iter()
        .map(|f| module_of(f.strip_prefix(&src).expect("below src")))
        .collect();
    let resolve = |path: &[String]| -> Vec<String> {
        // the longest prefix that is a module file
        for k in (1..=path.len()).rev() {
            if modules.contains(&path[..k]) {
                return path[..k].to_vec();
            }
        }
        path[..1].to_vec()
    };
    let mut upward = Vec::new();
    let mut graph: BTreeMap<Vec<String>, BTreeSet<Vec<String>>> = BTreeMap::new();
    for f in &files {
        let rel = f.strip_prefix(&src).expect("below src");
        if rel == Path::new("main.rs") {
            continue; // the binary, above every layer
        }
        let me = module_of(rel);
        let my_layer = me.first().and_then(|t| layer_of(t));
        let text = std::fs::read_to_string(f).expect("readable source");
        let mut in_tests = false;
        for (no, line) in text.lines().enumerate() {
            // the unit tests close a file by convention
            in_tests |= line.starts_with("#[cfg(test)]");
            let code = code_of(line);
            if code.trim_start().starts_with("//") {
                continue;
            }
            let mut targets: Vec<Vec<String>> = paths_after(&code, "crate::")
                .into_iter()
                .map(|p| resolve(&p))
                .collect();
            // `super::` at the top of a file names the parent module's items or siblings (in an
            // indented test module it names the file itself)
            if !line.starts_with(' ') && me.len() >= 2 {
                let parent = &me[..me.len() - 1];
                for p in paths_after(&code, "super::") {
                    let mut full = parent.to_vec();
                    full.extend(p);
                    targets.push(resolve(&full));
                }
            }
            for t in targets {
                let (Some(mine), Some(top)) = (my_layer, t.first()) else {
                    continue;
                };
                match layer_of(top) {
                    Some(theirs) if theirs > mine => upward.push(format!(
                        "src/{}:{}: `{}` (layer {}) uses `{}` (layer {}): {}",
                        rel.display(),
                        no + 1,
                        me.join("::"),
                        LAYERS[mine].join("/"),
                        t.join("::"),
                        LAYERS[theirs].join("/"),
                        line.trim()
                    )),
                    Some(_) => {
                        if t != me && !in_tests {
                            graph.entry(me.clone()).or_default().insert(t);
                        }
                    }
                    None => upward.push(format!(
                        "src/{}:{}: `crate::{top}` is in no layer of tests/architecture.rs (add it \
                         to LAYERS)",
                        rel.display(),
                        no + 1
                    )),
                }
            }
        }
    }
    assert!(
        upward.is_empty(),
        "imports from a layer above:\n{}",
        upward.join("\n")
    );
    // no cycle: depth-first search with colours
    fn visit(
        n: &Vec<String>,
        g: &BTreeMap<Vec<String>, BTreeSet<Vec<String>>>,
        colour: &mut BTreeMap<Vec<String>, u8>,
        stack: &mut Vec<Vec<String>>,
    ) -> Option<Vec<Vec<String>>> {
        colour.insert(n.clone(), 1);
        stack.push(n.clone());
        for m in g.get(n).into_iter().flatten() {
            match colour.get(m).copied().unwrap_or(0) {
                1 => {
                    let k = stack.iter().position(|s| s == m).unwrap_or(0);
                    let mut cycle = stack[k..].to_vec();
                    cycle.push(m.clone());
                    return Some(cycle);
                }
                0 => {
                    if let Some(c) = visit(m, g, colour, stack) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        stack.pop();
        colour.insert(n.clone(), 2);
        None
    }
    let mut colour = BTreeMap::new();
    for n in graph.keys() {
        if colour.get(n).copied().unwrap_or(0) == 0 {
            if let Some(c) = visit(n, &graph, &mut colour, &mut Vec::new()) {
                let names: Vec<String> = c.iter().map(|m| m.join("::")).collect();
                panic!("a dependency cycle: {}", names.join(" -> "));
            }
        }
    }
    eprintln!(
        "{} modules, {} dependencies among them, all downward or sideways, no cycle",
        modules.len(),
        graph.values().map(|s| s.len()).sum::<usize>()
    );
}
