//! The Python module `hoop` (issue 16): the hoop library with NumPy arrays in and out.
//!
//! Every function checks its input and turns a library error into a Python exception
//! ([`to_py`]): `ValueError` for bad input with the CLI's one-line message, `OSError` (or its
//! subclasses) for files, `RuntimeError` for a failed time stepping; a panic is caught at the
//! boundary ([`guard`]) and raised as `RuntimeError`. Long computations release the GIL.

use hoop::geometry::Polyline;
use hoop::magnetics::self_force::{Exclusion, SelfForceParams};
use hoop::run::driver::{drive, start, Drive};
use hoop::run::{Memory, Outcome, RunOptions, Status, Summary};
use hoop::scenario::{Mode, Scenario};
use hoop::{HoopError, Vec3};
use numpy::{IntoPyArray, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{
    PyFileExistsError, PyFileNotFoundError, PyOSError, PyPermissionError, PyRuntimeError,
    PyTypeError, PyValueError,
};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

// ------------------------------------------------------------------------------------------
// errors

/// A library error as a Python exception: files → `OSError` (`FileNotFoundError`,
/// `PermissionError`, `FileExistsError` by kind), a failed time stepping → `RuntimeError`,
/// everything else (scenario, mesh, geometry, parameter) → `ValueError`. The message is the
/// CLI's (`hoop` prints `error: MESSAGE`).
fn to_py(e: HoopError) -> PyErr {
    let msg = e.to_string();
    match &e {
        HoopError::Io { source, .. } => match source.kind() {
            std::io::ErrorKind::NotFound => PyFileNotFoundError::new_err(msg),
            std::io::ErrorKind::PermissionDenied => PyPermissionError::new_err(msg),
            std::io::ErrorKind::AlreadyExists => PyFileExistsError::new_err(msg),
            _ => PyOSError::new_err(msg),
        },
        HoopError::Solver { .. } => PyRuntimeError::new_err(msg),
        _ => PyValueError::new_err(msg),
    }
}

/// Run `f`, turning a panic into a `RuntimeError` (no panic crosses into Python).
fn guard<T>(f: impl FnOnce() -> T) -> PyResult<T> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).map_err(|p| {
        let what = p
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| p.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".into());
        PyRuntimeError::new_err(format!(
            "hoop internal error (a bug, please report): {what}"
        ))
    })
}

/// Keep `e` in `slot` unless an earlier error is there.
fn keep_first(slot: &Mutex<Option<PyErr>>, e: PyErr) {
    let mut g = slot.lock().unwrap_or_else(|p| p.into_inner());
    if g.is_none() {
        *g = Some(e);
    }
}

/// Run `f` on a worker of rayon's pool (as `hoop::on_pool`: the run's loops of one chunk stay
/// on that thread), while this thread, the caller's, runs Python's signal handlers every 50 ms:
/// Python runs them on its main thread only, so Ctrl-C reaches a run only this way. A handler's
/// exception (KeyboardInterrupt) is kept in `raised` and sets `stop`, which ends the run at its
/// next step. Called without the GIL. On a worker already (a run started from another's
/// progress callback) it runs here, as `hoop::on_pool` does: waiting for a job of its own pool
/// could wait for its own thread.
fn on_pool_watching_signals<T: Send>(
    stop: &AtomicBool,
    raised: &Mutex<Option<PyErr>>,
    f: impl FnOnce() -> T + Send,
) -> T {
    if rayon::current_thread_index().is_some() {
        return f();
    }
    hoop::init_pool();
    let done = AtomicBool::new(false);
    let caller = std::thread::current();
    let mut out = None;
    rayon::in_place_scope(|scope| {
        scope.spawn(|_| {
            out = Some(f());
            done.store(true, Ordering::Release);
            caller.unpark();
        });
        while !done.load(Ordering::Acquire) {
            std::thread::park_timeout(Duration::from_millis(50));
            if done.load(Ordering::Acquire) {
                break;
            }
            Python::with_gil(|py| {
                if let Err(e) = py.check_signals() {
                    keep_first(raised, e);
                    stop.store(true, Ordering::Relaxed);
                }
            });
        }
    });
    // the scope returns once the spawned job has run (a panic in it is resumed here instead)
    match out {
        Some(v) => v,
        None => unreachable!("the scope ran its job"),
    }
}

fn value_err(msg: impl Into<String>) -> PyErr {
    PyValueError::new_err(msg.into())
}

// ------------------------------------------------------------------------------------------
// arrays

/// An `(N, 3)` array-like of coordinates (any numeric dtype, converted to float64) as points.
/// `min` nodes at least; every value finite.
fn vec3s(py: Python<'_>, obj: &Bound<'_, PyAny>, name: &str, unit: &str) -> PyResult<Vec<Vec3>> {
    let np = py.import("numpy")?;
    let kw = PyDict::new(py);
    kw.set_item("dtype", np.getattr("float64")?)?;
    let arr = np
        .getattr("ascontiguousarray")?
        .call((obj,), Some(&kw))
        .map_err(|e| value_err(format!("`{name}`: not an array of numbers ({e})")))?;
    let arr = arr
        .downcast_into::<PyArrayDyn<f64>>()
        .map_err(|_| value_err(format!("`{name}`: not an array of numbers")))?;
    let ro = arr.readonly();
    let shape = ro.shape().to_vec();
    if shape.len() != 2 || shape[1] != 3 {
        return Err(value_err(format!(
            "`{name}`: expected an (N, 3) array of coordinates in {unit}, got shape {shape:?}"
        )));
    }
    let flat = ro
        .as_slice()
        .map_err(|e| value_err(format!("`{name}`: {e}")))?;
    let pts: Vec<Vec3> = flat
        .chunks_exact(3)
        .map(|c| Vec3::new(c[0], c[1], c[2]))
        .collect();
    if let Some(i) = pts.iter().position(|p| !p.iter().all(|v| v.is_finite())) {
        return Err(value_err(format!(
            "`{name}`: row {i} has a non-finite coordinate ({}, {}, {})",
            pts[i].x, pts[i].y, pts[i].z
        )));
    }
    Ok(pts)
}

/// A closed coil from an `(N, 3)` array of nodes (m): at least 3 nodes, finite, no two
/// consecutive nodes coincident (the library's checks and messages).
fn coil(py: Python<'_>, obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Polyline> {
    let pts = vec3s(py, obj, name, "m")?;
    Polyline::new_named(pts, name).map_err(to_py)
}

/// Points as an `(N, 3)` float64 array.
fn array2<'py>(py: Python<'py>, v: &[Vec3]) -> PyResult<Bound<'py, PyAny>> {
    let flat: Vec<f64> = v.iter().flat_map(|p| [p.x, p.y, p.z]).collect();
    let a = flat.into_pyarray(py).reshape([v.len(), 3])?;
    Ok(a.into_any())
}

fn vec3_array<'py>(py: Python<'py>, v: Vec3) -> Bound<'py, PyAny> {
    vec![v.x, v.y, v.z].into_pyarray(py).into_any()
}

fn finite(name: &str, v: f64, unit: &str) -> PyResult<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(value_err(format!(
            "`{name}`: must be a finite number ({unit}), got {v}"
        )))
    }
}

fn positive(name: &str, v: f64, unit: &str) -> PyResult<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(value_err(format!(
            "`{name}`: must be a positive finite number ({unit}), got {v}"
        )))
    }
}

fn gauss_order(order: i64) -> PyResult<usize> {
    if (1..=64).contains(&order) {
        Ok(order as usize)
    } else {
        Err(value_err(format!(
            "`order`: Gauss points per segment must be 1 to 64, got {order}"
        )))
    }
}

// ------------------------------------------------------------------------------------------
// JSON and TOML values

/// A JSON value as Python objects (dicts, lists, floats, ints, bools, None).
fn json_to_py<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    use serde_json::Value;
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(n) => {
            if let Some(i) = n.as_i64() {
                i.into_pyobject(py)?.into_any()
            } else if let Some(u) = n.as_u64() {
                u.into_pyobject(py)?.into_any()
            } else {
                n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any()
            }
        }
        Value::String(s) => PyString::new(py, s).into_any(),
        Value::Array(a) => {
            let items = a
                .iter()
                .map(|x| json_to_py(py, x))
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any()
        }
        Value::Object(m) => {
            let d = PyDict::new(py);
            for (k, x) in m {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// A TOML value as Python objects (for `Scenario.to_dict`).
fn toml_to_py<'py>(py: Python<'py>, v: &toml::Value) -> PyResult<Bound<'py, PyAny>> {
    use toml::Value;
    Ok(match v {
        Value::Boolean(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Integer(i) => i.into_pyobject(py)?.into_any(),
        Value::Float(f) => f.into_pyobject(py)?.into_any(),
        Value::String(s) => PyString::new(py, s).into_any(),
        Value::Datetime(d) => PyString::new(py, &d.to_string()).into_any(),
        Value::Array(a) => {
            let items = a
                .iter()
                .map(|x| toml_to_py(py, x))
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any()
        }
        Value::Table(t) => {
            let d = PyDict::new(py);
            for (k, x) in t {
                d.set_item(k, toml_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

fn toml_float(f: f64) -> String {
    if f.is_nan() {
        "nan".into()
    } else if f.is_infinite() {
        if f > 0.0 { "inf" } else { "-inf" }.into()
    } else {
        format!("{f:?}")
    }
}

/// A Python value in TOML value syntax (what `--set KEY=VALUE` takes): bool, int, float, str,
/// lists and tuples (arrays), dicts (inline tables), NumPy scalars and arrays.
fn toml_value(v: &Bound<'_, PyAny>, key: &str) -> PyResult<String> {
    if v.is_instance_of::<PyBool>() {
        return Ok(if v.extract::<bool>()? {
            "true"
        } else {
            "false"
        }
        .into());
    }
    if let Ok(s) = v.downcast::<PyString>() {
        return Ok(toml::Value::String(s.extract::<String>()?).to_string());
    }
    if v.is_instance_of::<PyInt>() {
        return Ok(v.extract::<i64>()?.to_string());
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml_float(v.extract::<f64>()?));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items = v
            .try_iter()?
            .map(|x| toml_value(&x?, key))
            .collect::<PyResult<Vec<_>>>()?;
        return Ok(format!("[{}]", items.join(", ")));
    }
    if let Ok(d) = v.downcast::<PyDict>() {
        let mut items = Vec::new();
        for (k, x) in d.iter() {
            let k: String = k.extract()?;
            items.push(format!(
                "{} = {}",
                toml::Value::String(k.clone()),
                toml_value(&x, key)?
            ));
        }
        return Ok(format!("{{{}}}", items.join(", ")));
    }
    // NumPy scalars and arrays: their Python equivalents
    if v.hasattr("tolist")? {
        let t = v.call_method0("tolist")?;
        if !t.is(v) {
            return toml_value(&t, key);
        }
    }
    Err(PyTypeError::new_err(format!(
        "`{key}`: cannot set a value of type {} (use bool, int, float, str, list or dict)",
        v.get_type().name()?
    )))
}

// ------------------------------------------------------------------------------------------
// magnetics

/// The `summation` argument: "auto", "direct", "tree" or "tree:1e-8".
fn summation_arg(text: &str) -> PyResult<hoop::magnetics::summation::Summation> {
    text.parse()
        .map_err(|e| value_err(format!("`summation`: {e}")))
}

/// Self-force on each node of a closed coil, in N.
///
/// nodes: (N, 3) array of the loop's nodes in m (closed: the last node joins the first;
///     N >= 3). current: effective current n*I in A (turns times the current). wire_radius:
///     radius a of the winding bundle in m (sets the cutoff l = (a/2) e^(3/4) that gives the
///     ring its hoop tension mu0 I^2/4pi (ln(8R/a) - 3/4)). order: Gauss points per segment.
///     exclusion: "cutoff" (physical, convergent) or "neighbours:K" (legacy seed rule).
///     summation: "auto" (default: the tree code above a few thousand nodes), "direct", or
///     "tree"; with a tolerance "tree:1e-8" (relative RMS error of the far field, default 1e-6).
///
/// Returns an (N, 3) float64 array of node forces in N (virtual-work distribution: they sum
/// to the net force, zero for a closed coil up to discretisation).
#[pyfunction]
#[pyo3(signature = (nodes, current, wire_radius, *, order=2, exclusion="cutoff", summation="auto"))]
fn self_force<'py>(
    py: Python<'py>,
    nodes: &Bound<'py, PyAny>,
    current: f64,
    wire_radius: f64,
    order: i64,
    exclusion: &str,
    summation: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let sum = summation_arg(summation)?;
    let c = coil(py, nodes, "nodes")?;
    let mut p = SelfForceParams::new(
        finite("current", current, "A")?,
        positive("wire_radius", wire_radius, "m")?,
    );
    p.order = gauss_order(order)?;
    p.exclusion = exclusion
        .parse::<Exclusion>()
        .map_err(|e| value_err(format!("`exclusion`: {e}")))?;
    let f =
        py.allow_threads(|| guard(|| hoop::magnetics::self_force::self_force_with(&c, &p, &sum)))?;
    array2(py, &f)
}

/// Magnetic flux density B in T of a closed coil at points.
///
/// nodes: (N, 3) array of the loop's nodes in m (straight segments between them, the last
/// joining the first). current: effective current n*I in A. points: (M, 3) array of field
/// points in m. summation: as in self_force. Returns an (M, 3) float64 array in T (exact
/// Biot-Savart field of the straight segments; infinite on the wire itself).
#[pyfunction]
#[pyo3(signature = (nodes, current, points, *, summation="auto"))]
fn field<'py>(
    py: Python<'py>,
    nodes: &Bound<'py, PyAny>,
    current: f64,
    points: &Bound<'py, PyAny>,
    summation: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let sum = summation_arg(summation)?;
    let c = coil(py, nodes, "nodes")?;
    let i = finite("current", current, "A")?;
    let ps = vec3s(py, points, "points", "m")?;
    let b =
        py.allow_threads(|| guard(|| hoop::magnetics::mutual::field_at_points(&c, i, &ps, &sum)))?;
    array2(py, &b)
}

/// Force and torque on coil A from the field of coil B.
///
/// nodes_a, nodes_b: (N, 3) arrays of the loops' nodes in m. current_a, current_b: effective
/// currents n*I in A (same sign: parallel currents attract). order: Gauss points per segment
/// of A. about: the point (m) the torque is taken about; default the centroid of A.
/// summation: as in self_force.
///
/// Returns (force, torque): two float64 arrays of shape (3,), in N and N m.
#[pyfunction]
#[pyo3(signature = (nodes_a, current_a, nodes_b, current_b, *, order=2, about=None, summation="auto"))]
#[allow(clippy::too_many_arguments)]
fn mutual_force<'py>(
    py: Python<'py>,
    nodes_a: &Bound<'py, PyAny>,
    current_a: f64,
    nodes_b: &Bound<'py, PyAny>,
    current_b: f64,
    order: i64,
    about: Option<&Bound<'py, PyAny>>,
    summation: &str,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let sum = summation_arg(summation)?;
    let a = coil(py, nodes_a, "nodes_a")?;
    let b = coil(py, nodes_b, "nodes_b")?;
    let ia = finite("current_a", current_a, "A")?;
    let ib = finite("current_b", current_b, "A")?;
    let order = gauss_order(order)?;
    let about = match about {
        None => a.centroid(),
        Some(p) => {
            let v: Vec<f64> = p
                .extract()
                .map_err(|_| value_err("`about`: expected 3 coordinates in m"))?;
            match v.as_slice() {
                [x, y, z] if v.iter().all(|c| c.is_finite()) => Vec3::new(*x, *y, *z),
                _ => return Err(value_err("`about`: expected 3 finite coordinates in m")),
            }
        }
    };
    let m = py.allow_threads(|| {
        guard(|| hoop::magnetics::mutual::mutual_force_with(&a, ia, &b, ib, order, about, &sum))
    })?;
    Ok((vec3_array(py, m.force), vec3_array(py, m.torque)))
}

/// Self-inductance in H of a closed coil of one turn.
///
/// nodes: (N, 3) array of the loop's nodes in m. wire_radius: radius a of the winding bundle
/// in m (uniform current over it: a ring gives L = mu0 R (ln(8R/a) - 7/4)). For n turns
/// multiply by n^2. Returns a float in H.
#[pyfunction]
#[pyo3(signature = (nodes, wire_radius, *, order=2))]
fn inductance<'py>(
    py: Python<'py>,
    nodes: &Bound<'py, PyAny>,
    wire_radius: f64,
    order: i64,
) -> PyResult<f64> {
    let c = coil(py, nodes, "nodes")?;
    let mut p = SelfForceParams::new(1.0, positive("wire_radius", wire_radius, "m")?);
    p.order = gauss_order(order)?;
    py.allow_threads(|| guard(|| hoop::magnetics::self_force::self_inductance(&c, &p)))
}

/// Mutual inductance in H of two closed coils of one turn each (Neumann's formula).
///
/// nodes_a, nodes_b: (N, 3) arrays of the loops' nodes in m. summation: as in self_force.
/// Returns a float in H (multiply by the two turn counts for wound coils).
#[pyfunction]
#[pyo3(signature = (nodes_a, nodes_b, *, order=2, summation="auto"))]
fn mutual_inductance<'py>(
    py: Python<'py>,
    nodes_a: &Bound<'py, PyAny>,
    nodes_b: &Bound<'py, PyAny>,
    order: i64,
    summation: &str,
) -> PyResult<f64> {
    let sum = summation_arg(summation)?;
    let a = coil(py, nodes_a, "nodes_a")?;
    let b = coil(py, nodes_b, "nodes_b")?;
    let order = gauss_order(order)?;
    py.allow_threads(|| {
        guard(|| hoop::magnetics::mutual::mutual_inductance_with(&a, &b, order, &sum))
    })
}

// ------------------------------------------------------------------------------------------
// scenarios

/// A scenario (the TOML contract of `hoop run`): coils, mode, tethers or hinge, solver.
///
/// Make one with Scenario.from_toml(path_or_text) or hoop.preset(name, overrides); change it
/// with .set(key, value) (the CLI's --set keys, e.g. "coil.nodes", "tethers.stiffness" in
/// N/m, "coil[1].current" in A); see it with .to_toml() or .to_dict(). Every value is in SI
/// units (m, A, kg, s, N/m) as in README.md's key table.
#[pyclass(name = "Scenario", module = "hoop")]
#[derive(Clone)]
struct PyScenario {
    /// The TOML text it was read from.
    text: String,
    /// The file (or label such as `<preset NAME>`): names it in messages, anchors mesh paths.
    path: PathBuf,
    /// `KEY=VALUE` overrides applied to `text`, in order.
    sets: Vec<String>,
    /// The parsed scenario.
    scen: Scenario,
}

impl PyScenario {
    fn new(text: String, path: PathBuf, sets: Vec<String>) -> PyResult<PyScenario> {
        let scen = Scenario::from_toml_with(&text, &path, &sets).map_err(to_py)?;
        Ok(PyScenario {
            text,
            path,
            sets,
            scen,
        })
    }

    fn read(p: &Path) -> PyResult<PyScenario> {
        let text = std::fs::read_to_string(p).map_err(|source| {
            to_py(HoopError::Io {
                path: p.to_path_buf(),
                source,
            })
        })?;
        PyScenario::new(text, p.to_path_buf(), Vec::new())
    }
}

/// A `Scenario`, or a path or TOML text to read one from.
fn scenario_arg(obj: &Bound<'_, PyAny>) -> PyResult<PyScenario> {
    if let Ok(s) = obj.downcast::<PyScenario>() {
        return Ok(s.borrow().clone());
    }
    PyScenario::from_toml(obj)
}

/// `KEY=VALUE` lines from a dict of overrides.
fn sets_of(overrides: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<String>> {
    let Some(o) = overrides else {
        return Ok(Vec::new());
    };
    if o.is_none() {
        return Ok(Vec::new());
    }
    let d = o.downcast::<PyDict>().map_err(|_| {
        PyTypeError::new_err("`overrides`: expected a dict of --set keys, {\"coil.nodes\": 64}")
    })?;
    let mut sets = Vec::new();
    for (k, v) in d.iter() {
        let k: String = k
            .extract()
            .map_err(|_| PyTypeError::new_err("`overrides`: keys must be strings"))?;
        sets.push(format!("{k}={}", toml_value(&v, &k)?));
    }
    Ok(sets)
}

#[pymethods]
impl PyScenario {
    /// Read a scenario from a .toml file (a str or os.PathLike naming an existing file or ending
    /// in .toml) or from TOML text. Relative mesh paths are taken from the file's folder (from
    /// the working directory for text). Raises OSError for an unreadable file, ValueError for
    /// an invalid scenario (the CLI's message).
    #[staticmethod]
    fn from_toml(path_or_text: &Bound<'_, PyAny>) -> PyResult<PyScenario> {
        let py = path_or_text.py();
        if !path_or_text.is_instance_of::<PyString>() {
            let os = py.import("os")?;
            let p = os.call_method1("fspath", (path_or_text,)).map_err(|_| {
                PyTypeError::new_err("`path_or_text`: expected a str, os.PathLike or TOML text")
            })?;
            let p: PathBuf = p.extract()?;
            return PyScenario::read(&p);
        }
        let s: String = path_or_text.extract()?;
        let one_line = !s.contains('\n');
        if one_line && (s.trim_end().ends_with(".toml") || Path::new(&s).is_file()) {
            return PyScenario::read(Path::new(&s));
        }
        PyScenario::new(s, PathBuf::from("<string>"), Vec::new())
    }

    /// Override a scenario key in place, as `hoop run --set KEY=VALUE`: "coil.nodes" (every
    /// coil), "coil[1].current" (A), "tethers.stiffness" (N/m), "solver.t_end" (s),
    /// "force_law" ("biot_savart" or "dipole"). value: bool, int, float, str, list or dict
    /// (in SI units); with value None, key may be the CLI's "KEY=VALUE" text itself. Raises
    /// ValueError (the CLI's message) and leaves the scenario unchanged when the result is
    /// invalid.
    #[pyo3(signature = (key, value=None))]
    fn set(&mut self, key: &str, value: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let line = match value {
            Some(v) if !v.is_none() => format!("{key}={}", toml_value(v, key)?),
            _ if key.contains('=') => key.to_string(),
            _ => {
                return Err(value_err(format!(
                    "`{key}`: give a value, set(\"{key}\", VALUE), or set(\"{key}=VALUE\")"
                )))
            }
        };
        let mut sets = self.sets.clone();
        sets.push(line);
        let scen = Scenario::from_toml_with(&self.text, &self.path, &sets).map_err(to_py)?;
        self.sets = sets;
        self.scen = scen;
        Ok(())
    }

    /// The scenario (overrides applied) as TOML text; Scenario.from_toml reads it back.
    fn to_toml(&self) -> PyResult<String> {
        toml::to_string(&self.scen)
            .map_err(|e| value_err(format!("{}: cannot write TOML: {e}", self.path.display())))
    }

    /// The scenario (overrides applied, every key as the library reads it) as a dict.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v = toml::Value::try_from(&self.scen)
            .map_err(|e| value_err(format!("{}: {e}", self.path.display())))?;
        toml_to_py(py, &v)
    }

    /// An independent copy (set on it leaves this one as it is).
    fn copy(&self) -> PyScenario {
        self.clone()
    }

    fn __copy__(&self) -> PyScenario {
        self.clone()
    }

    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> PyScenario {
        self.clone()
    }

    /// The mode: "expand", "separate", "unfold" or "free".
    #[getter]
    fn mode(&self) -> String {
        mode_name(self.scen.mode).to_string()
    }

    /// Where the scenario came from: a file path, "<preset NAME>" or "<string>".
    #[getter]
    fn source(&self) -> String {
        self.path.display().to_string()
    }

    /// The overrides applied so far, as the CLI's "KEY=VALUE" lines.
    #[getter]
    fn overrides(&self) -> Vec<String> {
        self.sets.clone()
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario(source={:?}, mode={:?}, coils={}, overrides={:?})",
            self.path.display().to_string(),
            mode_name(self.scen.mode),
            self.scen.coil.len(),
            self.sets
        )
    }
}

fn mode_name(m: Mode) -> &'static str {
    match m {
        Mode::Expand => "expand",
        Mode::Separate => "separate",
        Mode::Unfold => "unfold",
        Mode::Free => "free",
    }
}

/// A built-in scenario, as `hoop run --preset NAME`: "separate-baseline", "unfold-baseline",
/// "free-baseline" (seed Table 5). overrides: a dict of --set keys and values in SI units,
/// e.g. {"coil.nodes": 64, "tethers.stiffness": 0.5} (N/m). Raises ValueError for an unknown
/// name or an invalid override (the CLI's message).
#[pyfunction]
#[pyo3(signature = (name, overrides=None))]
fn preset(name: &str, overrides: Option<&Bound<'_, PyAny>>) -> PyResult<PyScenario> {
    let text = hoop::scenario::presets::preset(name).map_err(to_py)?;
    let sets = sets_of(overrides)?;
    PyScenario::new(
        text.to_string(),
        PathBuf::from(format!("<preset {name}>")),
        sets,
    )
}

/// The seed's dimensionless groups of a rigid scenario (separate, unfold, free; Table 8), as
/// `hoop params` prints them: a dict of group name to value (dimensionless; T = 1 s, lengths
/// in R = coil[0].radius). scenario: a Scenario, or a path or TOML text. Raises ValueError for
/// an Expand scenario (no groups yet).
#[pyfunction]
fn params<'py>(py: Python<'py>, scenario: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
    let s = scenario_arg(scenario)?;
    let g = guard(|| hoop::scenario::params::groups(&s.scen, &s.path))?.map_err(to_py)?;
    let d = PyDict::new(py);
    for (name, v) in g.values {
        d.set_item(name, v)?;
    }
    Ok(d)
}

/// The magnetic forces on the coils of a scenario, what `hoop force --json` prints: a dict
/// with "coils", one dict per coil (name, nodes, perimeter_m, current_eff_a, force [N],
/// torque [N m] about its centroid, mean_tension_n, node_force [N], self_force_net [N],
/// min_clearance_m, inflections, force_zeros, ...). scenario: a Scenario, or a path or TOML
/// text.
#[pyfunction]
fn force_report<'py>(py: Python<'py>, scenario: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    let s = scenario_arg(scenario)?;
    let v = py.allow_threads(|| {
        guard(|| -> hoop::Result<serde_json::Value> {
            let coils = hoop::scenario::build::placed_coils(&s.scen, &s.path)?;
            let sum = s.scen.summation(&s.path)?;
            let rep = hoop::studies::report::force_report(&coils, s.scen.force_law, &sum);
            serde_json::to_value(&rep).map_err(|e| HoopError::param("force_report", e.to_string()))
        })
    })?;
    json_to_py(py, &v.map_err(to_py)?)
}

/// Small vibrations of the flexible coil of an Expand scenario about its deployed circle, as
/// `hoop modes --json` reports them for one current: a dict with nodes, current_a (A),
/// current_mode, radius_m, mean_tension_n (N), residual_force_n (N), residual_rel, dofs and
/// "modes", the lowest `count` by eigenvalue, each {eigenvalue_rad2_s2, frequency_hz,
/// growth_rate_1_s, kind ("in_plane"/"out_of_plane"), out_of_plane_fraction, wavenumber,
/// wavenumber_share, twist_rad_per_m (the rod's twist per displacement, None without it)}; with "x", the equilibrium's nodes in m, a (nodes, 3) array (the
/// deployed circle, stretched to balance the tension of an elastic coil), and
/// "shapes", the mode shapes, a (count, nodes, 3) array, mass-normalised (sum m |u|² = 1).
/// scenario: a Scenario, or a path or TOML text; current_fraction: of the scenario's
/// effective current. Raises ValueError for a rigid scenario or a bad argument.
#[pyfunction]
#[pyo3(signature = (scenario, *, count=12, current_fraction=1.0))]
fn modes<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    count: usize,
    current_fraction: f64,
) -> PyResult<Bound<'py, PyAny>> {
    if !(current_fraction.is_finite() && current_fraction >= 0.0) {
        return Err(PyValueError::new_err(format!(
            "`current_fraction`: must be finite and >= 0, got {current_fraction}"
        )));
    }
    let s = scenario_arg(scenario)?;
    let got = py.allow_threads(|| {
        guard(|| -> hoop::Result<_> {
            let prob = hoop::scenario::build::build_expand(&s.scen, &s.path)?;
            let model = &prob.model;
            let i = current_fraction * hoop::studies::modes::final_current(model);
            let x = hoop::studies::modes::equilibrium_circle(model, i)?;
            let rep = hoop::studies::modes::modes(model, &x, i, count)?;
            let v =
                serde_json::to_value(&rep).map_err(|e| HoopError::param("modes", e.to_string()))?;
            let flat =
                |u: &[hoop::Vec3]| u.iter().flat_map(|p| [p.x, p.y, p.z]).collect::<Vec<f64>>();
            let shapes: Vec<f64> = rep.modes.iter().flat_map(|m| flat(&m.shape)).collect();
            Ok((v, flat(&x), shapes, x.len()))
        })
    })?;
    let (v, x, shapes, n) = got.map_err(to_py)?;
    let d = json_to_py(py, &v)?;
    d.set_item("x", x.into_pyarray(py).reshape([n, 3])?)?;
    d.set_item("shapes", positions_array(py, n, shapes)?)?;
    Ok(d)
}

// ------------------------------------------------------------------------------------------
// runs

/// What a run gives: its status, summary (summary.json), timeseries (timeseries.csv) and node
/// positions of every frame (positions.npy).
#[pyclass(name = "Result", module = "hoop", frozen)]
struct PyRunResult {
    /// "finished", "interrupted" or "diverged".
    #[pyo3(get)]
    status: String,
    /// Why the run did not finish (None when it did).
    #[pyo3(get)]
    message: Option<String>,
    /// The summary.json keys as a dict (SI units, the key names say them: separation_m, t_end_s).
    #[pyo3(get)]
    summary: Py<PyAny>,
    /// The timeseries.csv columns as a dict of 1-D float64 arrays (one value per output frame).
    #[pyo3(get)]
    timeseries: Py<PyAny>,
    /// Node positions of every output frame in m, a (frames, nodes, 3) float64 array (all
    /// coils' nodes in order).
    #[pyo3(get)]
    positions: Py<PyAny>,
    /// The run folder, when the run was written to one.
    #[pyo3(get)]
    out: Option<String>,
}

#[pymethods]
impl PyRunResult {
    fn __repr__(&self, py: Python<'_>) -> String {
        let shape = self
            .positions
            .bind(py)
            .getattr("shape")
            .and_then(|s| s.str().map(|s| s.to_string()))
            .unwrap_or_default();
        format!(
            "Result(status={:?}, positions shape {shape}, out={:?})",
            self.status, self.out
        )
    }
}

fn status_name(s: Status) -> &'static str {
    match s {
        Status::Finished => "finished",
        Status::Interrupted => "interrupted",
        Status::Diverged => "diverged",
    }
}

/// A run in memory, as `hoop run` does it but without files: the same steps (outputs
/// included, so the same result as a run into a folder), the rows and frames kept.
fn run_memory(
    scen: &Scenario,
    path: &Path,
    stop: &AtomicBool,
    mut progress: impl FnMut(f64, f64),
) -> hoop::Result<(Outcome, Memory)> {
    let mut memory = Memory {
        keep_frames: true,
        ..Memory::default()
    };
    if scen.mode == Mode::Expand {
        // Expand's in-memory run keeps its output schedule (exactly the folder run's result)
        let o = hoop::run::simulate(scen, path, &mut memory, stop, progress)?;
        return Ok((o, memory));
    }
    // the rigid modes' library `simulate` lands on t_end only; the CLI's run lands on every
    // output, so drive it with outputs into memory
    let prob = hoop::scenario::build::build_rigid(scen, path)?;
    let sim = hoop::run::rigid::RigidRun { prob: &prob };
    let d = drive(
        &sim,
        start(&sim)?,
        false,
        &mut memory,
        Drive {
            outputs: true,
            stop,
            progress: &mut progress,
            observe: &mut |_| {},
        },
    )?;
    Ok((
        Outcome {
            status: d.status,
            message: d.message,
            summary: Summary::Rigid(d.summary),
            already_finished: false,
        },
        memory,
    ))
}

/// timeseries.csv as columns (empty cells NaN).
fn read_csv_columns(path: &Path) -> hoop::Result<(Vec<String>, Vec<Vec<f64>>)> {
    let text = std::fs::read_to_string(path).map_err(|source| HoopError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let mut lines = text.lines();
    let columns: Vec<String> = lines
        .next()
        .unwrap_or("")
        .split(',')
        .map(|s| s.trim().to_string())
        .collect();
    let mut rows = Vec::new();
    for (n, line) in lines.enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let row: Vec<f64> = line
            .split(',')
            .map(|c| c.trim().parse::<f64>().unwrap_or(f64::NAN))
            .collect();
        if row.len() != columns.len() {
            return Err(HoopError::Mesh {
                path: path.to_path_buf(),
                line: n + 2,
                reason: format!("{} cells, expected {}", row.len(), columns.len()),
            });
        }
        rows.push(row);
    }
    Ok((columns, rows))
}

fn timeseries_dict<'py>(
    py: Python<'py>,
    columns: &[String],
    rows: &[Vec<f64>],
) -> PyResult<Bound<'py, PyAny>> {
    let d = PyDict::new(py);
    for (k, name) in columns.iter().enumerate() {
        let col: Vec<f64> = rows
            .iter()
            .map(|r| r.get(k).copied().unwrap_or(f64::NAN))
            .collect();
        d.set_item(name, col.into_pyarray(py))?;
    }
    Ok(d.into_any())
}

fn positions_array<'py>(
    py: Python<'py>,
    nodes: usize,
    flat: Vec<f64>,
) -> PyResult<Bound<'py, PyAny>> {
    let frames = if nodes == 0 {
        0
    } else {
        flat.len() / (3 * nodes)
    };
    Ok(flat
        .into_pyarray(py)
        .reshape([frames, nodes, 3])?
        .into_any())
}

/// How `hoop.run` reports progress.
enum Reporter {
    None,
    /// A Python callable, called with (t, t_end) in s.
    Callback(Py<PyAny>),
    /// A tqdm bar (created at the first update), 1000 ticks.
    Tqdm(Py<PyAny>, Option<Py<PyAny>>, u64),
    /// A plain line on stderr.
    Text,
}

impl Reporter {
    fn new(py: Python<'_>, progress: Option<&Bound<'_, PyAny>>) -> PyResult<Reporter> {
        let Some(p) = progress else {
            return Ok(Reporter::None);
        };
        if p.is_none() || (p.is_instance_of::<PyBool>() && !p.extract::<bool>()?) {
            return Ok(Reporter::None);
        }
        if p.is_instance_of::<PyBool>() {
            return Ok(match py.import("tqdm.auto") {
                Ok(m) => Reporter::Tqdm(m.getattr("tqdm")?.unbind(), None, 0),
                Err(_) => Reporter::Text,
            });
        }
        if p.is_callable() {
            return Ok(Reporter::Callback(p.clone().unbind()));
        }
        Err(PyTypeError::new_err(
            "`progress`: expected None, True (a bar: tqdm when installed) or a callable f(t, t_end)",
        ))
    }

    fn update(&mut self, py: Python<'_>, t: f64, t_end: f64) -> PyResult<()> {
        match self {
            Reporter::None => Ok(()),
            Reporter::Callback(f) => f.call1(py, (t, t_end)).map(|_| ()),
            Reporter::Tqdm(cls, bar, done) => {
                if bar.is_none() {
                    let kw = PyDict::new(py);
                    kw.set_item("total", 1000)?;
                    kw.set_item("desc", "hoop run")?;
                    kw.set_item(
                        "bar_format",
                        "{desc}: {percentage:3.0f}%|{bar}| [{elapsed}<{remaining}{postfix}]",
                    )?;
                    *bar = Some(cls.call(py, (), Some(&kw))?);
                }
                if let Some(b) = bar {
                    let n = ((1000.0 * t / t_end).clamp(0.0, 1000.0)) as u64;
                    if n > *done {
                        b.call_method1(py, "update", (n - *done,))?;
                        *done = n;
                    }
                    b.call_method1(
                        py,
                        "set_postfix_str",
                        (format!("t = {t:.4} s of {t_end} s"),),
                    )?;
                }
                Ok(())
            }
            Reporter::Text => {
                eprint!(
                    "\rhoop run: t = {t:.4} s of {t_end} s ({:.0}%)",
                    100.0 * t / t_end
                );
                Ok(())
            }
        }
    }

    fn close(&mut self, py: Python<'_>) -> PyResult<()> {
        match self {
            Reporter::Tqdm(_, Some(b), _) => b.call_method0(py, "close").map(|_| ()),
            Reporter::Text => {
                eprintln!();
                Ok(())
            }
            _ => Ok(()),
        }
    }
}

/// Simulate a scenario (any mode), as `hoop run`. scenario: a Scenario, or a path or TOML text.
///
/// out: a folder to write the usual run files into (summary.json, timeseries.csv,
///     positions.npy, checkpoint.json, ParaView frames; `hoop run --resume` continues it);
///     None runs in memory (the same steps, the same result). A folder holding another
///     scenario's run is refused (ValueError) unless force=True, which replaces it.
/// progress: None; True for a bar (tqdm when installed, else a line on stderr); or a callable
///     progress(t, t_end) with simulated and end time in s, called about 20 times a second.
///
/// Returns a Result: .status ("finished", "interrupted", "diverged"), .summary (dict of the
/// summary.json keys, SI units), .timeseries (dict of 1-D float64 arrays, the timeseries.csv
/// columns), .positions ((frames, nodes, 3) float64 array in m, positions.npy).
///
/// The GIL is released while the run steps. Ctrl-C stops it at the next step, keeping every
/// frame (in `out`, and in the partial Result), then raises KeyboardInterrupt whose .result
/// attribute holds that Result. An exception raised by the progress callback stops the run the
/// same way and is raised with .result attached. A diverged run returns status "diverged".
#[pyfunction]
#[pyo3(signature = (scenario, out=None, progress=None, *, force=false))]
fn run<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    out: Option<PathBuf>,
    progress: Option<&Bound<'py, PyAny>>,
    force: bool,
) -> PyResult<Py<PyRunResult>> {
    let s = scenario_arg(scenario)?;
    let opts = RunOptions {
        force,
        ..RunOptions::default()
    };
    run_scenario(py, &s, out, progress, opts)
}

/// Continue the run in the folder `out` from its last checkpoint, as `hoop run --resume OUT`
/// (its saved scenario.toml; the files are appended). t_end: a later end time in s for a run
/// that ended at its t_end (`--t-end`); without, a finished run is returned as it is. progress
/// and Ctrl-C as for run; the Result's timeseries and positions are the whole folder's.
#[pyfunction]
#[pyo3(signature = (out, t_end=None, progress=None))]
fn resume<'py>(
    py: Python<'py>,
    out: PathBuf,
    t_end: Option<f64>,
    progress: Option<&Bound<'py, PyAny>>,
) -> PyResult<Py<PyRunResult>> {
    let (mut scen, path) = hoop::run::checkpoint::saved_scenario(&out).map_err(to_py)?;
    if let Some(t) = t_end {
        scen.solver.t_end = Some(positive("t_end", t, "s")?);
    }
    let s = PyScenario {
        text: String::new(),
        path,
        sets: Vec::new(),
        scen,
    };
    let opts = RunOptions {
        resume: true,
        extend: t_end.is_some(),
        ..RunOptions::default()
    };
    run_scenario(py, &s, Some(out), progress, opts)
}

/// [`run`] and [`resume`]: a run of `s` in memory or into `out` with the folder policy `opts`.
fn run_scenario(
    py: Python<'_>,
    s: &PyScenario,
    out: Option<PathBuf>,
    progress: Option<&Bound<'_, PyAny>>,
    opts: RunOptions,
) -> PyResult<Py<PyRunResult>> {
    let mut reporter = Reporter::new(py, progress)?;
    let stop = AtomicBool::new(false);
    // the first exception of a signal handler or of the progress callback
    let raised: Mutex<Option<PyErr>> = Mutex::new(None);
    let res = {
        let (stop, raised, reporter) = (&stop, &raised, &mut reporter);
        let out = out.as_deref();
        py.allow_threads(move || {
            let mut last = Instant::now();
            let mut tick = move |t: f64, t_end: f64| {
                if last.elapsed() < Duration::from_millis(50) || stop.load(Ordering::Relaxed) {
                    return;
                }
                last = Instant::now();
                Python::with_gil(|py| {
                    if let Err(e) = reporter.update(py, t, t_end) {
                        keep_first(raised, e);
                        stop.store(true, Ordering::Relaxed);
                    }
                });
            };
            on_pool_watching_signals(stop, raised, || {
                guard(|| match out {
                    Some(dir) => hoop::run::run_with(&s.scen, &s.path, dir, &opts, stop, &mut tick)
                        .map(|o| (o, None)),
                    None => {
                        run_memory(&s.scen, &s.path, stop, &mut tick).map(|(o, m)| (o, Some(m)))
                    }
                })
            })
        })
    };
    reporter.close(py)?;
    let mut raised = raised.into_inner().unwrap_or_else(|p| p.into_inner());
    let (outcome, memory) = res?.map_err(to_py)?;
    // a signal that came after the last check
    if raised.is_none() {
        if let Err(e) = py.check_signals() {
            raised = Some(e);
        }
    }
    let summary = json_to_py(py, &outcome.json())?;
    let (timeseries, positions) = match (memory, &out) {
        (Some(m), _) => {
            let nodes = m.frames.first().map_or(0, |f| f.len());
            let flat: Vec<f64> = m.frames.iter().flatten().flatten().copied().collect();
            (
                timeseries_dict(py, &m.columns, &m.rows)?,
                positions_array(py, nodes, flat)?,
            )
        }
        (None, Some(dir)) => {
            let (cols, rows) = read_csv_columns(&dir.join("timeseries.csv")).map_err(to_py)?;
            let (shape, data) =
                hoop::studies::sweep::read_npy(&dir.join("positions.npy")).map_err(to_py)?;
            let nodes = shape.get(1).copied().unwrap_or(0);
            (
                timeseries_dict(py, &cols, &rows)?,
                positions_array(py, nodes, data)?,
            )
        }
        (None, None) => (PyDict::new(py).into_any(), positions_array(py, 0, vec![])?),
    };
    let result = Py::new(
        py,
        PyRunResult {
            status: status_name(outcome.status).to_string(),
            message: outcome.message.clone(),
            summary: summary.unbind(),
            timeseries: timeseries.unbind(),
            positions: positions.unbind(),
            out: out.map(|d| d.display().to_string()),
        },
    )?;
    if let Some(e) = raised {
        // keep the partial result on the exception (the frames are in `out` too)
        let _ = e.value(py).setattr("result", result.clone_ref(py));
        return Err(e);
    }
    Ok(result)
}

// ------------------------------------------------------------------------------------------
// sweeps

/// A results.csv column as the narrowest array: int64, float64 (empty cells NaN), bool, or str.
fn column<'py>(py: Python<'py>, cells: &[&str]) -> PyResult<Bound<'py, PyAny>> {
    if let Some(v) = cells
        .iter()
        .map(|c| c.parse::<i64>().ok())
        .collect::<Option<Vec<i64>>>()
    {
        return Ok(v.into_pyarray(py).into_any());
    }
    if let Some(v) = cells
        .iter()
        .map(|c| match c.trim() {
            "" => Some(f64::NAN),
            t => t.parse::<f64>().ok(),
        })
        .collect::<Option<Vec<f64>>>()
    {
        return Ok(v.into_pyarray(py).into_any());
    }
    if let Some(v) = cells
        .iter()
        .map(|c| match *c {
            "true" => Some(true),
            "false" => Some(false),
            _ => None,
        })
        .collect::<Option<Vec<bool>>>()
    {
        return Ok(v.into_pyarray(py).into_any());
    }
    let np = py.import("numpy")?;
    np.call_method1("asarray", (cells.to_vec(),))
}

/// Run a parameter sweep, as `hoop sweep SWEEP.toml --out OUT` (docs/trades.md): every
/// combination of the axes, in parallel, into OUT (results.csv, sweep.json, grids); runs
/// already in OUT/results.csv are skipped.
///
/// sweep_toml: path of the sweep file. out: output folder. jobs: parallel runs (None: one per
/// core). overrides: dict of --set keys applied to every run. frame: return a pandas DataFrame
/// (None: when pandas is installed).
///
/// Returns the results table (results.csv: index, the axis values in SI units, status,
/// steady, deployment_time_s, final and peak separation_m, ...) as a dict of 1-D arrays, or a
/// DataFrame. The GIL is released; Ctrl-C takes effect when the sweep ends (a rerun skips the
/// finished runs).
#[pyfunction]
#[pyo3(signature = (sweep_toml, out, jobs=None, *, overrides=None, frame=None))]
fn sweep<'py>(
    py: Python<'py>,
    sweep_toml: PathBuf,
    out: PathBuf,
    jobs: Option<i64>,
    overrides: Option<&Bound<'py, PyAny>>,
    frame: Option<bool>,
) -> PyResult<Bound<'py, PyAny>> {
    let jobs = match jobs {
        None => 0,
        Some(j) if j >= 1 => j as usize,
        Some(j) => {
            return Err(value_err(format!(
                "`jobs`: must be a positive number of parallel runs (or None), got {j}"
            )))
        }
    };
    let sets = sets_of(overrides)?;
    let o = py.allow_threads(|| {
        guard(|| {
            hoop::studies::sweep::run_sweep_with(&sweep_toml, &sets, &out, jobs, None, |_, _| {})
        })
    })?;
    let o = o.map_err(to_py)?;
    py.check_signals()?;
    let text = std::fs::read_to_string(&o.results).map_err(|source| {
        to_py(HoopError::Io {
            path: o.results.clone(),
            source,
        })
    })?;
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let head: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let d = PyDict::new(py);
    for (k, name) in head.iter().enumerate() {
        let cells: Vec<&str> = rows
            .iter()
            .map(|r| r.get(k).copied().unwrap_or(""))
            .collect();
        d.set_item(name, column(py, &cells)?)?;
    }
    let want_frame = frame.unwrap_or(true);
    if want_frame {
        match py.import("pandas") {
            Ok(pd) => return pd.call_method1("DataFrame", (d,)),
            Err(e) if frame == Some(true) => return Err(e),
            Err(_) => {}
        }
    }
    Ok(d.into_any())
}

// ------------------------------------------------------------------------------------------
// sweeps on any executor: sweep_plan -> run_spec (anywhere) -> sweep_collect

/// The keys of a run specification (`hoop.sweep_plan`) that describe the whole sweep; every
/// result of `hoop.run_spec` carries them on, so that `sweep_collect` needs nothing else.
const LAYOUT_KEYS: [&str; 5] = ["keys", "shape", "runs", "combine", "mode"];

fn item<'py>(d: &Bound<'py, PyDict>, what: &str, key: &str) -> PyResult<Bound<'py, PyAny>> {
    d.get_item(key)?.ok_or_else(|| {
        value_err(format!(
            "{what}: no `{key}`; pass a dict from hoop.{} unchanged",
            if what == "spec" {
                "sweep_plan"
            } else {
                "run_spec"
            }
        ))
    })
}

fn field_of<'py, T: FromPyObject<'py>>(
    d: &Bound<'py, PyDict>,
    what: &str,
    key: &str,
) -> PyResult<T> {
    item(d, what, key)?
        .extract()
        .map_err(|e| PyTypeError::new_err(format!("{what}: `{key}` has the wrong type ({e})")))
}

fn dict_arg<'py>(obj: &Bound<'py, PyAny>, what: &str) -> PyResult<Bound<'py, PyDict>> {
    obj.downcast::<PyDict>().cloned().map_err(|_| {
        PyTypeError::new_err(format!(
            "{what}: expected a dict from hoop.{}, got {}",
            if what == "spec" {
                "sweep_plan"
            } else {
                "run_spec"
            },
            obj.get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_else(|_| "?".into())
        ))
    })
}

fn layout_of(d: &Bound<'_, PyDict>, what: &str) -> PyResult<hoop::studies::sweep::Layout> {
    let combine: String = field_of(d, what, "combine")?;
    let mode: String = field_of(d, what, "mode")?;
    Ok(hoop::studies::sweep::Layout {
        keys: field_of(d, what, "keys")?,
        shape: field_of(d, what, "shape")?,
        runs: field_of(d, what, "runs")?,
        product: combine == "product",
        expand: mode == "expand",
    })
}

/// A results.csv cell as a Python value: None (empty), bool, int, float or str.
fn cell_value<'py>(py: Python<'py>, c: &str) -> PyResult<Bound<'py, PyAny>> {
    Ok(match c {
        "" => py.None().into_bound(py),
        "true" => PyBool::new(py, true).to_owned().into_any(),
        "false" => PyBool::new(py, false).to_owned().into_any(),
        _ => match (c.parse::<i64>(), c.parse::<f64>()) {
            (Ok(i), _) => i.into_pyobject(py)?.into_any(),
            (_, Ok(f)) => f.into_pyobject(py)?.into_any(),
            _ => PyString::new(py, c).into_any(),
        },
    })
}

/// Plan a sweep for any executor (concurrent.futures, Dask, Ray, a queue of your own): the
/// runs of `hoop sweep SWEEP.toml`, each as a plain dict that pickles, in run order.
///
/// sweep_toml: path of the sweep file (docs/trades.md). overrides: dict of --set keys applied
/// to every run after the file's `set` (as `hoop sweep --set`).
///
/// Each spec: index (int, the row's `run`), values (the axis values, SI units as the
/// results.csv columns), sets (the run's --set overrides), base_toml and base_path (the base
/// scenario), and the sweep's keys, shape, runs, combine and mode (shared objects). Every
/// run's scenario is built and checked first (ValueError naming the run and key). Map
/// hoop.run_spec over the list and give the results to hoop.sweep_collect.
#[pyfunction]
#[pyo3(signature = (sweep_toml, overrides=None))]
fn sweep_plan<'py>(
    py: Python<'py>,
    sweep_toml: PathBuf,
    overrides: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyList>> {
    let sets = sets_of(overrides)?;
    let planned = py.allow_threads(|| {
        guard(|| {
            let mut spec = hoop::studies::sweep::SweepSpec::read(&sweep_toml)?;
            spec.set.extend(sets);
            hoop::studies::sweep::run_specs(&spec)
        })
    })?;
    let (lay, specs) = planned.map_err(to_py)?;
    // one object each for what every spec shares (a 100k-run plan holds one base text)
    let shared: [(&str, Bound<'py, PyAny>); 7] = [
        ("keys", PyTuple::new(py, &lay.keys)?.into_any()),
        ("shape", PyTuple::new(py, &lay.shape)?.into_any()),
        ("runs", lay.runs.into_pyobject(py)?.into_any()),
        (
            "combine",
            PyString::new(py, if lay.product { "product" } else { "zip" }).into_any(),
        ),
        (
            "mode",
            PyString::new(py, if lay.expand { "expand" } else { "rigid" }).into_any(),
        ),
        (
            "base_toml",
            PyString::new(py, specs.first().map_or("", |s| s.base_toml.as_str())).into_any(),
        ),
        (
            "base_path",
            PyString::new(
                py,
                &specs
                    .first()
                    .map_or(String::new(), |s| s.base_path.display().to_string()),
            )
            .into_any(),
        ),
    ];
    let out = PyList::empty(py);
    for s in &specs {
        let d = PyDict::new(py);
        d.set_item("index", s.index)?;
        d.set_item("values", PyList::new(py, &s.values)?)?;
        d.set_item("sets", PyList::new(py, &s.sets)?)?;
        for (k, v) in &shared {
            d.set_item(*k, v)?;
        }
        out.append(d)?;
    }
    Ok(out)
}

/// Run one spec of hoop.sweep_plan, anywhere (no files written): the same scenario and
/// simulation as that run of `hoop sweep`, so its row is the CLI's byte for byte.
///
/// Returns a dict: index; row (the results.csv line, without newline); status ("finished"
/// or "diverged"); metrics (the metric columns by name: deployment_time_s in s,
/// separation_m in m, hinge_angle_deg in degrees, ..., None where empty); and the sweep's
/// keys, shape, runs, combine and mode, carried on for hoop.sweep_collect. The GIL is
/// released while it runs; ValueError for an invalid spec, RuntimeError if the stepping fails.
#[pyfunction]
fn run_spec<'py>(py: Python<'py>, spec: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
    let d = dict_arg(spec, "spec")?;
    let index: usize = field_of(&d, "spec", "index")?;
    let rs = hoop::studies::sweep::RunSpec {
        index,
        values: field_of(&d, "spec", "values")?,
        sets: field_of(&d, "spec", "sets")?,
        base_toml: field_of(&d, "spec", "base_toml")?,
        base_path: PathBuf::from(field_of::<String>(&d, "spec", "base_path")?),
    };
    let lay = layout_of(&d, "spec")?;
    if index >= lay.runs || rs.values.len() != lay.keys.len() {
        return Err(value_err(format!(
            "spec: run {index} with {} values does not fit a sweep of {} runs over {} axes",
            rs.values.len(),
            lay.runs,
            lay.keys.len()
        )));
    }
    let done = py.allow_threads(|| guard(|| hoop::studies::sweep::run_spec(&rs)))?;
    let done = done.map_err(to_py)?;
    let r = PyDict::new(py);
    r.set_item("index", done.index)?;
    r.set_item("row", &done.line)?;
    r.set_item("status", status_name(done.status))?;
    let metrics = PyDict::new(py);
    let cells: Vec<&str> = done.line.split(',').collect();
    for (name, c) in hoop::studies::sweep::METRIC_COLUMNS
        .iter()
        .zip(cells.iter().skip(1 + lay.keys.len()))
    {
        metrics.set_item(*name, cell_value(py, c)?)?;
    }
    r.set_item("metrics", metrics)?;
    for k in LAYOUT_KEYS {
        r.set_item(k, item(&d, "spec", k)?)?;
    }
    Ok(r)
}

/// Build results.csv from the results of hoop.run_spec (any order; a run given twice must
/// have the same row, as a retried task has): the text `hoop sweep` writes, byte for byte.
///
/// out: a folder (None: nothing written) to write results.csv into and, when every run of a
/// product sweep is there, the .npy grids, as `hoop sweep --out` does (not sweep.json).
/// Returns the text. ValueError for results of different sweeps or a row that is not one.
#[pyfunction]
#[pyo3(signature = (results, out=None))]
fn sweep_collect(
    py: Python<'_>,
    results: &Bound<'_, PyAny>,
    out: Option<PathBuf>,
) -> PyResult<String> {
    let mut lay: Option<hoop::studies::sweep::Layout> = None;
    let mut rows = Vec::new();
    for (k, r) in results.try_iter()?.enumerate() {
        let r = r?;
        let d = dict_arg(&r, "result")?;
        let l = layout_of(&d, "result")?;
        match &lay {
            None => lay = Some(l),
            Some(l0) if *l0 != l => {
                return Err(value_err(format!(
                    "results[{k}]: from another sweep than results[0] (keys, shape, runs,                      combine or mode differ)"
                )))
            }
            Some(_) => {}
        }
        rows.push((
            field_of::<usize>(&d, "result", "index")?,
            field_of::<String>(&d, "result", "row")?,
        ));
    }
    let Some(lay) = lay else {
        return Err(value_err(
            "results: empty; give the dicts hoop.run_spec returned",
        ));
    };
    let c =
        py.allow_threads(|| guard(|| hoop::studies::sweep::collect(&lay, rows, out.as_deref())))?;
    Ok(c.map_err(to_py)?.text)
}

// ------------------------------------------------------------------------------------------
// benchmark helpers (docs/performance.md): the Rust calls timed inside Rust

/// _bench_self_force(nodes, current, wire_radius, repeats) -> seconds per call (the fastest),
/// the Rust self_force timed inside Rust (no conversions), for the overhead benchmark.
#[pyfunction]
fn _bench_self_force(
    py: Python<'_>,
    nodes: &Bound<'_, PyAny>,
    current: f64,
    wire_radius: f64,
    repeats: usize,
) -> PyResult<f64> {
    let c = coil(py, nodes, "nodes")?;
    let p = SelfForceParams::new(current, positive("wire_radius", wire_radius, "m")?);
    py.allow_threads(|| {
        guard(|| {
            (0..repeats.max(1))
                .map(|_| {
                    let t = Instant::now();
                    std::hint::black_box(hoop::magnetics::self_force::self_force_with(
                        &c,
                        &p,
                        &Default::default(),
                    ));
                    t.elapsed().as_secs_f64()
                })
                .fold(f64::INFINITY, f64::min)
        })
    })
}

/// _bench_simulate(scenario, repeats) -> seconds per run (the fastest): the library's
/// `hoop::run::simulate` of a scenario timed inside Rust, for the overhead benchmark.
#[pyfunction]
fn _bench_simulate(py: Python<'_>, scenario: &Bound<'_, PyAny>, repeats: usize) -> PyResult<f64> {
    let s = scenario_arg(scenario)?;
    let t = py.allow_threads(|| {
        guard(|| -> hoop::Result<f64> {
            let never = AtomicBool::new(false);
            let mut best = f64::INFINITY;
            for _ in 0..repeats.max(1) {
                let mut m = Memory::default();
                let t = Instant::now();
                std::hint::black_box(hoop::run::simulate(
                    &s.scen,
                    &s.path,
                    &mut m,
                    &never,
                    |_, _| {},
                )?);
                best = best.min(t.elapsed().as_secs_f64());
            }
            Ok(best)
        })
    })?;
    t.map_err(to_py)
}

/// _bench_run_memory(scenario, repeats) -> seconds per run (the fastest): the run `hoop.run`
/// does without `out` (outputs landed on, rows and frames kept in memory) timed inside Rust,
/// to split the overhead benchmark's ratio into the outputs' share and the boundary's.
#[pyfunction]
fn _bench_run_memory(py: Python<'_>, scenario: &Bound<'_, PyAny>, repeats: usize) -> PyResult<f64> {
    let s = scenario_arg(scenario)?;
    let t = py.allow_threads(|| {
        guard(|| -> hoop::Result<f64> {
            let never = AtomicBool::new(false);
            let mut best = f64::INFINITY;
            for _ in 0..repeats.max(1) {
                let t = Instant::now();
                std::hint::black_box(run_memory(&s.scen, &s.path, &never, |_, _| {})?);
                best = best.min(t.elapsed().as_secs_f64());
            }
            Ok(best)
        })
    })?;
    t.map_err(to_py)
}

// ------------------------------------------------------------------------------------------

/// hoop: electromagnetic deployment of current-carrying coils (Biot-Savart self-force,
/// flexible and rigid coil dynamics), the Rust library with NumPy arrays in and out.
///
/// Magnetics: self_force, field, mutual_force, inductance, mutual_inductance.
/// Scenarios and runs: Scenario, preset, params, force_report, run, sweep; sweeps on any
/// executor: sweep_plan, run_spec, sweep_collect.
/// Units are SI throughout (m, A, N, T, H, s, kg). See docs/python.md.
#[pymodule]
#[pyo3(name = "hoop")]
fn hoop_module(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("MU0", hoop::MU0)?;
    m.add_class::<PyScenario>()?;
    m.add_class::<PyRunResult>()?;
    m.add_function(wrap_pyfunction!(self_force, m)?)?;
    m.add_function(wrap_pyfunction!(field, m)?)?;
    m.add_function(wrap_pyfunction!(mutual_force, m)?)?;
    m.add_function(wrap_pyfunction!(inductance, m)?)?;
    m.add_function(wrap_pyfunction!(mutual_inductance, m)?)?;
    m.add_function(wrap_pyfunction!(preset, m)?)?;
    m.add_function(wrap_pyfunction!(params, m)?)?;
    m.add_function(wrap_pyfunction!(force_report, m)?)?;
    m.add_function(wrap_pyfunction!(modes, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(resume, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_plan, m)?)?;
    m.add_function(wrap_pyfunction!(run_spec, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_collect, m)?)?;
    m.add_function(wrap_pyfunction!(_bench_self_force, m)?)?;
    m.add_function(wrap_pyfunction!(_bench_simulate, m)?)?;
    m.add_function(wrap_pyfunction!(_bench_run_memory, m)?)?;
    let all = [
        "Scenario",
        "Result",
        "self_force",
        "field",
        "mutual_force",
        "inductance",
        "mutual_inductance",
        "preset",
        "params",
        "force_report",
        "modes",
        "run",
        "resume",
        "sweep",
        "sweep_plan",
        "run_spec",
        "sweep_collect",
        "MU0",
    ];
    m.add("__all__", PyList::new(m.py(), all)?)?;
    Ok(())
}
