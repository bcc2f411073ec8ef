//! `--set KEY=VALUE` overrides of a scenario document (TOML value syntax).
//!
//! Overrides edit the TOML document before it is deserialised, so a misspelt key is still
//! reported by the scenario's `deny_unknown_fields`.
//!
//! - KEY is a dotted path of bare TOML keys, each optionally indexed: `force_law`,
//!   `solver.t_end`, `coil.current` (every `[[coil]]`), `coil[1].current` (the second one).
//! - VALUE is a TOML value (`1.0`, `3`, `"dipole"`, `true`, `[0.0, 0.0, 5.0]`, `{ a = 1 }`).
//!   Shells strip quotes, so a VALUE that is not TOML but looks like a word (letters, digits,
//!   `-`, `_`, `.`, `/`) is taken as a string: `force_law=dipole`.
//! - Integers become floats, because the scenario reads its real numbers from TOML floats
//!   only. An integer stays an integer when the key is `nodes`, `quadrature`, `count` or
//!   `twist_turns`, or
//!   when the value it replaces is an integer. Integers inside arrays and inline tables follow
//!   the same rule (an array element by its array's key).
//! - Missing intermediate tables are created. A plain segment followed by more keys applies to
//!   every element when it names an array of tables; `coil` is always read that way, so
//!   `coil.current` without any `[[coil]]` is an error rather than a new `[coil]` table.

use crate::error::{HoopError, Result};
use toml::{Table, Value};

/// Keys whose integer values stay integers (the scenario's integer fields; `coil` as the last
/// segment is `controller.coil`).
const INTEGER_KEYS: [&str; 5] = ["nodes", "quadrature", "count", "coil", "twist_turns"];

/// Names that are always arrays of tables in a scenario: `NAME.KEY` parses as
/// [`Segment::Every`].
const ARRAYS_OF_TABLES: [&str; 1] = ["coil"];

/// One parsed override.
#[derive(Debug, Clone, PartialEq)]
pub struct Override {
    /// The dotted key, one segment per part.
    pub path: Vec<Segment>,
    /// The value as parsed (integers are converted only when applied).
    pub value: toml::Value,
    /// The `KEY=VALUE` text as given, for messages.
    pub text: String,
}

/// One part of a dotted key.
#[derive(Debug, Clone, PartialEq)]
pub enum Segment {
    /// A table key (created as a table when missing and followed by more segments; applied to
    /// every element when it names an existing array of tables).
    Key(String),
    /// `coil` followed by a key: every element of the array
    Every(String),
    /// `coil[i]`
    Index(String, usize),
}

fn err(text: &str, reason: impl Into<String>) -> HoopError {
    HoopError::param(format!("--set {text}"), reason)
}

fn is_bare_key(s: &str) -> bool {
    !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
}

fn is_word(s: &str) -> bool {
    !s.is_empty()
        && s.chars()
            .all(|c| c.is_alphanumeric() || matches!(c, '-' | '_' | '.' | '/'))
}

/// Parse one dotted-key part: `name` or `name[index]`.
fn parse_segment(text: &str, key: &str, part: &str, last: bool) -> Result<Segment> {
    let bad = || {
        err(
            text,
            format!("bad key segment `{part}` in `{key}` (expected `name` or `name[index]`)"),
        )
    };
    if part.is_empty() {
        return Err(err(text, format!("empty segment in key `{key}`")));
    }
    match part.find('[') {
        None if is_bare_key(part) => {
            if !last && ARRAYS_OF_TABLES.contains(&part) {
                Ok(Segment::Every(part.to_string()))
            } else {
                Ok(Segment::Key(part.to_string()))
            }
        }
        None => Err(bad()),
        Some(open) => {
            let name = &part[..open];
            let index = part[open + 1..].strip_suffix(']').ok_or_else(bad)?;
            if !is_bare_key(name) || index.is_empty() || !index.bytes().all(|b| b.is_ascii_digit())
            {
                return Err(bad());
            }
            let i = index
                .parse::<usize>()
                .map_err(|_| err(text, format!("index `{index}` in `{key}` is too large")))?;
            Ok(Segment::Index(name.to_string(), i))
        }
    }
}

/// Parse VALUE as `v = VALUE`, or as a bare word.
fn parse_value(text: &str, value: &str) -> Result<Value> {
    if value.is_empty() {
        return Err(err(text, "empty value after `=`"));
    }
    match toml::from_str::<Table>(&format!("v = {value}")) {
        Ok(mut t) if t.len() == 1 => {
            if let Some(v) = t.remove("v") {
                return Ok(v);
            }
        }
        Ok(_) => {}
        Err(e) => {
            if is_word(value) {
                return Ok(Value::String(value.to_string()));
            }
            let why = e.message().trim().to_string();
            return Err(err(
                text,
                format!(
                    "`{value}` is neither a TOML value ({why}) nor a bare word; \
                     quote strings past the shell, e.g. --set 'name=\"my coil\"'"
                ),
            ));
        }
    }
    Err(err(text, format!("`{value}` is not a single TOML value")))
}

/// Parse `KEY=VALUE`.
pub fn parse(text: &str) -> Result<Override> {
    let (key, value) = text
        .split_once('=')
        .ok_or_else(|| err(text, "expected KEY=VALUE, found no `=`"))?;
    let (key, value) = (key.trim(), value.trim());
    if key.is_empty() {
        return Err(err(text, "empty key before `=`"));
    }
    let parts: Vec<&str> = key.split('.').collect();
    let path = parts
        .iter()
        .enumerate()
        .map(|(i, part)| parse_segment(text, key, part, i + 1 == parts.len()))
        .collect::<Result<Vec<_>>>()?;
    let value = parse_value(text, value)?;
    Ok(Override {
        path,
        value,
        text: text.to_string(),
    })
}

/// Apply overrides in order to a document (the root table of a scenario).
///
/// On error the document is left unchanged.
pub fn apply(doc: &mut toml::Table, sets: &[Override]) -> Result<()> {
    let mut work = doc.clone();
    for set in sets {
        if set.path.is_empty() {
            return Err(err(&set.text, "empty key"));
        }
        set_in(&mut work, &set.path, "", set)?;
    }
    *doc = work;
    Ok(())
}

/// Parse and apply a list of `KEY=VALUE` strings.
///
/// Every string is parsed before any is applied; on error the document is left unchanged.
pub fn apply_all(doc: &mut toml::Table, sets: &[String]) -> Result<()> {
    let parsed = sets.iter().map(|s| parse(s)).collect::<Result<Vec<_>>>()?;
    apply(doc, &parsed)
}

fn join(prefix: &str, name: &str) -> String {
    if prefix.is_empty() {
        name.to_string()
    } else {
        format!("{prefix}.{name}")
    }
}

/// The new value for `key`, with integers converted to floats by the module's rule.
fn coerce(value: &Value, key: &str, old: Option<&Value>) -> Value {
    match value {
        Value::Integer(i) => {
            if INTEGER_KEYS.contains(&key) || matches!(old, Some(Value::Integer(_))) {
                Value::Integer(*i)
            } else {
                Value::Float(*i as f64)
            }
        }
        Value::Array(items) => {
            let old_items = old.and_then(Value::as_array);
            Value::Array(
                items
                    .iter()
                    .enumerate()
                    .map(|(j, v)| {
                        let o = old_items.and_then(|a| a.get(j).or_else(|| a.first()));
                        coerce(v, key, o)
                    })
                    .collect(),
            )
        }
        Value::Table(t) => {
            let old_t = old.and_then(Value::as_table);
            Value::Table(
                t.iter()
                    .map(|(k, v)| (k.clone(), coerce(v, k, old_t.and_then(|o| o.get(k)))))
                    .collect(),
            )
        }
        other => other.clone(),
    }
}

/// Set `set.value` at `path` below `table`; `prefix` is the dotted key of `table`.
fn set_in(table: &mut Table, path: &[Segment], prefix: &str, set: &Override) -> Result<()> {
    let Some((seg, rest)) = path.split_first() else {
        return Ok(());
    };
    let text = set.text.as_str();
    match seg {
        Segment::Key(name) => {
            let here = join(prefix, name);
            if rest.is_empty() {
                let new = coerce(&set.value, name, table.get(name));
                table.insert(name.clone(), new);
                return Ok(());
            }
            match table
                .entry(name.clone())
                .or_insert_with(|| Value::Table(Table::new()))
            {
                Value::Table(sub) => set_in(sub, rest, &here, set),
                Value::Array(items) if items.iter().all(Value::is_table) => {
                    every(items, name, rest, prefix, set)
                }
                other => Err(err(
                    text,
                    format!("`{here}` is {}, not a table", a_type(other)),
                )),
            }
        }
        Segment::Every(name) => {
            let here = join(prefix, name);
            let items = match table.get_mut(name) {
                None => {
                    return Err(err(
                        text,
                        format!("no `{here}` to set: the document has no [[{here}]]"),
                    ))
                }
                Some(Value::Array(items)) => items,
                Some(other) => {
                    return Err(err(
                        text,
                        format!("`{here}` is {}, not an array of tables", a_type(other)),
                    ))
                }
            };
            every(items, name, rest, prefix, set)
        }
        Segment::Index(name, i) => {
            let here = join(prefix, name);
            let at = format!("{here}[{i}]");
            let items = match table.get_mut(name) {
                None => return Err(err(text, format!("`{at}`: there is no array `{here}`"))),
                Some(Value::Array(items)) => items,
                Some(other) => {
                    return Err(err(
                        text,
                        format!("`{at}`: `{here}` is {}, not an array", a_type(other)),
                    ))
                }
            };
            let len = items.len();
            let Some(item) = items.get_mut(*i) else {
                return Err(err(
                    text,
                    format!(
                        "`{at}` is out of range: `{here}` has {len} element{}",
                        if len == 1 { "" } else { "s" }
                    ),
                ));
            };
            set_element(item, name, rest, &at, set)
        }
    }
}

/// Apply the rest of the path to every element of the array `name` (below `prefix`).
fn every(
    items: &mut [Value],
    name: &str,
    rest: &[Segment],
    prefix: &str,
    set: &Override,
) -> Result<()> {
    let here = join(prefix, name);
    if items.is_empty() {
        return Err(err(&set.text, format!("`{here}` is an empty array")));
    }
    for (i, item) in items.iter_mut().enumerate() {
        set_element(item, name, rest, &format!("{here}[{i}]"), set)?;
    }
    Ok(())
}

/// Set the rest of the path in one array element (`at` names it, `name` is its array's key).
fn set_element(
    item: &mut Value,
    name: &str,
    rest: &[Segment],
    at: &str,
    set: &Override,
) -> Result<()> {
    if rest.is_empty() {
        *item = coerce(&set.value, name, Some(item));
        return Ok(());
    }
    match item {
        Value::Table(sub) => set_in(sub, rest, at, set),
        other => Err(err(
            &set.text,
            format!("`{at}` is {}, not a table", a_type(other)),
        )),
    }
}

/// "a float", "an integer", ... for messages.
fn a_type(v: &Value) -> String {
    let t = v.type_str();
    let article = if t.starts_with(['a', 'e', 'i', 'o', 'u']) {
        "an"
    } else {
        "a"
    };
    format!("{article} {t}")
}

#[cfg(test)]
mod tests {
    use super::*;

    const DOC: &str = r#"
mode = "separate"
force_law = "biot-savart"

[[coil]]
radius = 0.5
nodes = 17
current = 100.0
center = [0.0, 0.0, 0.0]

[[coil]]
radius = 0.5
current = 100.0

[solver]
t_end = 10.0

[tethers]
stiffness = 0.1
"#;

    fn doc() -> Table {
        toml::from_str(DOC).expect("test document parses")
    }

    fn set(d: &mut Table, s: &str) -> Result<()> {
        apply_all(d, &[s.to_string()])
    }

    /// The error's key and reason; panics (test only) when it is another variant.
    fn reason(e: HoopError) -> (String, String) {
        match e {
            HoopError::Parameter { key, reason } => (key, reason),
            other => panic!("unexpected error {other:?}"),
        }
    }

    fn fails(d: &mut Table, s: &str) -> String {
        let before = d.clone();
        let e = set(d, s).expect_err(s);
        assert_eq!(*d, before, "document changed by failing `{s}`");
        let (key, why) = reason(e);
        assert_eq!(key, format!("--set {s}"));
        why
    }

    fn coil(d: &Table, i: usize) -> &Table {
        d["coil"].as_array().expect("coil array")[i]
            .as_table()
            .expect("coil table")
    }

    #[test]
    fn parses_segments() {
        let o = parse("coil[1].current=5.0").expect("parses");
        assert_eq!(
            o.path,
            vec![
                Segment::Index("coil".into(), 1),
                Segment::Key("current".into())
            ]
        );
        assert_eq!(o.value, Value::Float(5.0));
        assert_eq!(o.text, "coil[1].current=5.0");
        let o = parse("coil.current=5.0").expect("parses");
        assert_eq!(
            o.path,
            vec![
                Segment::Every("coil".into()),
                Segment::Key("current".into())
            ]
        );
        let o = parse("tethers.stiffness=1").expect("parses");
        assert_eq!(
            o.path,
            vec![
                Segment::Key("tethers".into()),
                Segment::Key("stiffness".into())
            ]
        );
        // Parsing keeps the integer; the conversion happens when applied.
        assert_eq!(o.value, Value::Integer(1));
        let o = parse(" solver.t_end = 2.5 ").expect("parses");
        assert_eq!(o.value, Value::Float(2.5));
    }

    #[test]
    fn float_key() {
        let mut d = doc();
        set(&mut d, "solver.t_end=2.5").expect("applies");
        assert_eq!(d["solver"]["t_end"], Value::Float(2.5));
    }

    #[test]
    fn string_with_and_without_quotes() {
        let mut d = doc();
        set(&mut d, r#"force_law="dipole""#).expect("quoted");
        assert_eq!(d["force_law"], Value::String("dipole".into()));
        set(&mut d, "force_law=biot-savart").expect("bare word");
        assert_eq!(d["force_law"], Value::String("biot-savart".into()));
        set(&mut d, "coil[0].mesh=meshes/half_fold.txt").expect("path-like word");
        assert_eq!(
            coil(&d, 0)["mesh"],
            Value::String("meshes/half_fold.txt".into())
        );
        set(&mut d, "flag=true").expect("boolean");
        assert_eq!(d["flag"], Value::Boolean(true));
    }

    #[test]
    fn array_value() {
        let mut d = doc();
        set(&mut d, "coil[0].center=[0.0, 0.0, 5.0]").expect("applies");
        assert_eq!(
            coil(&d, 0)["center"],
            Value::Array(vec![0.0.into(), 0.0.into(), 5.0.into()])
        );
        // Integers in an array become floats too.
        set(&mut d, "coil[1].normal=[0, 1, 0]").expect("applies");
        assert_eq!(
            coil(&d, 1)["normal"],
            Value::Array(vec![0.0.into(), 1.0.into(), 0.0.into()])
        );
    }

    #[test]
    fn inline_table_value() {
        let mut d = doc();
        set(&mut d, "extra={ a = 1, nodes = 3, s = \"x\" }").expect("applies");
        let t = d["extra"].as_table().expect("table");
        assert_eq!(t["a"], Value::Float(1.0));
        assert_eq!(t["nodes"], Value::Integer(3));
        assert_eq!(t["s"], Value::String("x".into()));
    }

    #[test]
    fn integer_to_float() {
        let mut d = doc();
        // Existing float.
        set(&mut d, "tethers.stiffness=1").expect("applies");
        assert_eq!(d["tethers"]["stiffness"], Value::Float(1.0));
        // New key, not an integer key.
        set(&mut d, "solver.dt_max=1").expect("applies");
        assert_eq!(d["solver"]["dt_max"], Value::Float(1.0));
        set(&mut d, "coil.turns=90").expect("applies");
        assert_eq!(coil(&d, 0)["turns"], Value::Float(90.0));
        assert_eq!(coil(&d, 1)["turns"], Value::Float(90.0));
        // An existing integer stays an integer.
        d.insert("level".into(), Value::Integer(1));
        set(&mut d, "level=2").expect("applies");
        assert_eq!(d["level"], Value::Integer(2));
    }

    #[test]
    fn integer_keys_stay_integers() {
        let mut d = doc();
        set(&mut d, "coil[0].nodes=33").expect("existing");
        assert_eq!(coil(&d, 0)["nodes"], Value::Integer(33));
        set(&mut d, "coil[1].nodes=65").expect("new");
        assert_eq!(coil(&d, 1)["nodes"], Value::Integer(65));
        set(&mut d, "coil.quadrature=4").expect("every");
        assert_eq!(coil(&d, 0)["quadrature"], Value::Integer(4));
        assert_eq!(coil(&d, 1)["quadrature"], Value::Integer(4));
        set(&mut d, "tethers.count=2").expect("count");
        assert_eq!(d["tethers"]["count"], Value::Integer(2));
    }

    #[test]
    fn creates_tables() {
        let mut d = doc();
        d.remove("tethers");
        set(&mut d, "tethers.stiffness=0.2").expect("applies");
        assert_eq!(d["tethers"]["stiffness"], Value::Float(0.2));
        set(&mut d, "hinge.spring.natural_angle_deg=90").expect("nested");
        assert_eq!(
            d["hinge"]["spring"]["natural_angle_deg"],
            Value::Float(90.0)
        );
        let mut empty = Table::new();
        set(&mut empty, "solver.t_end=3.0").expect("empty document");
        assert_eq!(empty["solver"]["t_end"], Value::Float(3.0));
    }

    #[test]
    fn every_element() {
        let mut d = doc();
        set(&mut d, "coil.current=-50.0").expect("applies");
        assert_eq!(coil(&d, 0)["current"], Value::Float(-50.0));
        assert_eq!(coil(&d, 1)["current"], Value::Float(-50.0));
        // Nested tables are created in each element.
        set(&mut d, "coil.extra.x=1.5").expect("applies");
        assert_eq!(coil(&d, 1)["extra"]["x"], Value::Float(1.5));
    }

    #[test]
    fn every_generalises_to_other_arrays_of_tables() {
        let mut d = doc();
        let t: Table =
            toml::from_str("[[panel]]\nmass = 1.0\n[[panel]]\nmass = 2.0\n").expect("parses");
        d.extend(t);
        set(&mut d, "panel.mass=3").expect("applies");
        let panels = d["panel"].as_array().expect("array");
        assert!(panels.iter().all(|p| p["mass"] == Value::Float(3.0)));
        set(&mut d, "panel[1].mass=4.0").expect("applies");
        assert_eq!(d["panel"][1]["mass"], Value::Float(4.0));
        assert_eq!(d["panel"][0]["mass"], Value::Float(3.0));
    }

    #[test]
    fn every_errors() {
        let mut d = doc();
        d.remove("coil");
        assert!(fails(&mut d, "coil.current=1.0").contains("[[coil]]"));
        d.insert("coil".into(), Value::Array(vec![]));
        assert!(fails(&mut d, "coil.current=1.0").contains("empty array"));
        d.insert("coil".into(), Value::Float(1.0));
        assert!(fails(&mut d, "coil.current=1.0").contains("`coil` is a float"));
        d.insert("coil".into(), Value::Array(vec![Value::Integer(1)]));
        assert!(fails(&mut d, "coil.current=1.0").contains("`coil[0]` is an integer"));
    }

    #[test]
    fn index() {
        let mut d = doc();
        set(&mut d, "coil[1].current=5").expect("applies");
        assert_eq!(coil(&d, 1)["current"], Value::Float(5.0));
        assert_eq!(coil(&d, 0)["current"], Value::Float(100.0));
        // A final index replaces the element.
        set(&mut d, "coil[0].center[2]=7").expect("applies");
        assert_eq!(
            coil(&d, 0)["center"],
            Value::Array(vec![0.0.into(), 0.0.into(), 7.0.into()])
        );
    }

    #[test]
    fn index_out_of_range() {
        let mut d = doc();
        let why = fails(&mut d, "coil[2].current=5.0");
        assert!(why.contains("`coil[2]`"), "{why}");
        assert!(why.contains("has 2 elements"), "{why}");
        let why = fails(&mut d, "nothing[0].x=1.0");
        assert!(why.contains("no array `nothing`"), "{why}");
        let why = fails(&mut d, "solver[0].t_end=1.0");
        assert!(why.contains("is a table, not an array"), "{why}");
    }

    #[test]
    fn missing_equals() {
        let why = fails(&mut doc(), "solver.t_end");
        assert!(why.contains("no `=`"), "{why}");
        let e = parse("").expect_err("empty");
        assert!(reason(e).1.contains("no `=`"));
    }

    #[test]
    fn empty_key() {
        assert!(fails(&mut doc(), "=1.0").contains("empty key"));
        assert!(fails(&mut doc(), "  = 1.0").contains("empty key"));
    }

    #[test]
    fn bad_segments() {
        let mut d = doc();
        assert!(fails(&mut d, "coil[x].current=1.0").contains("bad key segment `coil[x]`"));
        assert!(fails(&mut d, "a..b=1.0").contains("empty segment in key `a..b`"));
        assert!(fails(&mut d, ".a=1.0").contains("empty segment"));
        assert!(fails(&mut d, "a.=1.0").contains("empty segment"));
        assert!(fails(&mut d, "coil[].x=1.0").contains("bad key segment"));
        assert!(fails(&mut d, "coil[1.x=1.0").contains("bad key segment"));
        assert!(fails(&mut d, "coil[1][2].x=1.0").contains("bad key segment"));
        assert!(fails(&mut d, "[1].x=1.0").contains("bad key segment"));
        assert!(fails(&mut d, "coil[-1].x=1.0").contains("bad key segment"));
        assert!(fails(&mut d, "so lver.t_end=1.0").contains("bad key segment"));
        assert!(fails(&mut d, "coil[99999999999999999999999].x=1").contains("too large"));
    }

    #[test]
    fn malformed_value() {
        let mut d = doc();
        let why = fails(&mut d, "coil[0].center=[1, 2");
        assert!(why.contains("neither a TOML value"), "{why}");
        assert!(fails(&mut d, "name=my coil").contains("neither a TOML value"));
        assert!(fails(&mut d, "solver.t_end=").contains("empty value"));
        assert!(fails(&mut d, "x=1\ny = 2").contains("not a single TOML value"));
    }

    #[test]
    fn path_through_scalar() {
        let mut d = doc();
        let why = fails(&mut d, "solver.t_end.x=1.0");
        assert!(
            why.contains("`solver.t_end` is a float, not a table"),
            "{why}"
        );
        let why = fails(&mut d, "mode.x=1.0");
        assert!(why.contains("`mode` is a string, not a table"), "{why}");
        let why = fails(&mut d, "coil[0].center.x=1.0");
        assert!(
            why.contains("`coil[0].center` is an array, not a table"),
            "{why}"
        );
        let why = fails(&mut d, "coil[0].center[0].x=1.0");
        assert!(
            why.contains("`coil[0].center[0]` is a float, not a table"),
            "{why}"
        );
    }

    #[test]
    fn applies_in_order_and_atomically() {
        let mut d = doc();
        apply_all(
            &mut d,
            &[
                "solver.t_end=1.0".to_string(),
                "solver.t_end=2.0".to_string(),
            ],
        )
        .expect("applies");
        assert_eq!(d["solver"]["t_end"], Value::Float(2.0));
        let before = d.clone();
        let sets = [
            parse("solver.t_end=3.0").expect("parses"),
            parse("coil[9].current=1.0").expect("parses"),
        ];
        assert!(apply(&mut d, &sets).is_err());
        assert_eq!(d, before);
        // A bad string anywhere stops the whole list before anything is applied.
        let e = apply_all(&mut d, &["solver.t_end=3.0".into(), "oops".into()]);
        assert_eq!(reason(e.expect_err("fails")).0, "--set oops");
        assert_eq!(d, before);
    }

    #[test]
    fn unknown_keys_survive_for_serde() {
        let mut d = doc();
        set(&mut d, "solver.t_ned=1.0").expect("applies");
        assert_eq!(d["solver"]["t_ned"], Value::Float(1.0));
        let text = toml::to_string(&d).expect("serialises");
        assert!(text.contains("t_ned"));
    }

    #[test]
    fn scenario_round_trip() {
        let mut d = doc();
        d.remove("tethers");
        d.remove("mode");
        set(&mut d, "force_law=dipole").expect("applies");
        set(&mut d, "coil.turns=10").expect("applies");
        set(&mut d, "coil[1].nodes=9").expect("applies");
        set(&mut d, "coil[1].center=[0, 0, 5]").expect("applies");
        let text = toml::to_string(&d).expect("serialises");
        let s = crate::scenario::Scenario::from_toml(&text, std::path::Path::new("<test>"))
            .expect("deserialises");
        assert_eq!(s.force_law, crate::magnetics::laws::ForceLaw::Dipole);
        assert_eq!(s.coil[1].nodes, 9);
        assert_eq!(s.coil[0].turns, 10.0);
        assert_eq!(s.coil[1].center, [0.0, 0.0, 5.0]);
    }
}
