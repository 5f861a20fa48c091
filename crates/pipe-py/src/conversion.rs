//! Conversions between Python objects and core values: typed argument extraction with
//! errors that name the argument (range checks stay in the core), and arrays out.
//!
//! The one argument-conversion layer: every argument of the binding arrives as a Python
//! object and goes through one converter of its kind, each of which refuses what is not
//! of that kind with an `InvalidParameterError` naming the argument, its value and what
//! was expected ([`type_error`]):
//!
//! | kind | converter | accepts |
//! |---|---|---|
//! | real number | [`f64_arg`], [`opt_f64_arg`] | int, float, NumPy integer/float scalars and 0-d arrays (not a bool, complex, string or array) |
//! | count | [`usize_arg`] | int, NumPy integers and 0-d integer arrays (anything with `__index__`; not a bool) |
//! | text | [`text_arg`] | a str |
//! | a choice by name | [`choice_arg`] | a str among the names of a `named_enum!` (argument name and choices from its one declaration) |
//! | flag | [`bool_arg`] | a bool or `numpy.bool_` |
//! | sequences | [`f64_vec_arg`], [`text_vec_arg`] | an iterable (not a string) of the above |
//! | arrays | [`f64_array_arg`] | a one-dimensional float64 array |
//!
//! The Python package converts its own arguments with the same functions (`_core._real`,
//! `_core._integer`, `_core._text`, `_core._flag`, `_core._reals`).
//!
//! Arrays cross as flat slices; shapes are (time, …) with time first.

use numpy::{Complex64, IntoPyArray, PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyComplex, PyDict, PyFloat, PyInt, PyString, PyTuple};

use pipe_core::names::Named;

use crate::error::py;
use pipe_core::run::{Outcome, Trajectory};
use pipe_core::step::Stats;

/// An `InvalidParameterError` (a `ValueError`) naming `name`, the value's (shortened) repr and
/// what was expected.
pub(crate) fn type_error(name: &'static str, obj: &Bound<'_, PyAny>, expected: &str) -> PyErr {
    py::<()>(Err(pipe_core::Error::invalid(name, shown(obj), expected))).unwrap_err()
}

/// The repr of `obj`, shortened to 80 characters.
pub(crate) fn shown(obj: &Bound<'_, PyAny>) -> String {
    let mut shown = obj
        .repr()
        .map(|r| r.to_string())
        .unwrap_or_else(|_| "<unprintable>".into());
    if shown.chars().count() > 80 {
        shown = shown.chars().take(77).collect::<String>() + "...";
    }
    shown
}

/// Loads NumPy's C API and rust-numpy's borrow checker once, at import. They are
/// otherwise loaded by the first call that makes an array, and rust-numpy panics when
/// that load fails, as it does when a Ctrl-C arrives during it (a `PanicException`
/// instead of a `KeyboardInterrupt`). The Python imports run first, as ordinary errors.
pub fn init_numpy(py_: Python<'_>) -> PyResult<()> {
    let np = py_.import("numpy")?;
    let version = np.getattr("__version__")?;
    py_.import("numpy.lib")?
        .getattr("NumpyVersion")?
        .call1((version,))?;
    let core = if py_.import("numpy._core.multiarray").is_ok() {
        "numpy._core.multiarray"
    } else {
        "numpy.core.multiarray"
    };
    py_.import(core)?;
    let loaded = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let a = PyArray1::<f64>::zeros(py_, 0, false);
        let _view = a.readonly();
    }));
    loaded.map_err(|_| {
        pyo3::exceptions::PyImportError::new_err(
            "pipeflow._core: loading the NumPy C API was interrupted; import again",
        )
    })
}

/// Whether `obj` is a bool (Python's or NumPy's `numpy.bool_`).
fn is_bool(obj: &Bound<'_, PyAny>) -> bool {
    obj.is_instance_of::<PyBool>() || is_numpy(obj, &["bool", "bool_"])
}

/// Whether `obj` is complex (Python's or a NumPy complex scalar).
fn is_complex(obj: &Bound<'_, PyAny>) -> bool {
    obj.is_instance_of::<PyComplex>()
        || is_numpy(
            obj,
            &["complex64", "complex128", "clongdouble", "complex256"],
        )
}

/// Whether `obj` is a NumPy scalar of one of the named types (by type, without importing NumPy).
fn is_numpy(obj: &Bound<'_, PyAny>, names: &[&str]) -> bool {
    let ty = obj.get_type();
    let module = ty.module().map(|m| m.to_string()).unwrap_or_default();
    module == "numpy"
        && ty
            .name()
            .map(|n| names.contains(&n.to_string().as_str()))
            .unwrap_or(false)
}

/// The `(ndim, dtype.kind)` of a NumPy array or scalar (None for anything else).
fn numpy_kind(obj: &Bound<'_, PyAny>) -> Option<(usize, char)> {
    let ty = obj.get_type();
    let module = ty.module().map(|m| m.to_string()).unwrap_or_default();
    if module != "numpy" {
        return None;
    }
    let ndim = obj.getattr("ndim").ok()?.extract::<usize>().ok()?;
    let kind = obj
        .getattr("dtype")
        .ok()?
        .getattr("kind")
        .ok()?
        .extract::<String>()
        .ok()?;
    Some((ndim, kind.chars().next().unwrap_or('?')))
}

/// A real number (int, float, a NumPy integer or float scalar or a 0-d array of one; not
/// a bool, a string, an array of one or more dimensions, or a complex, which would
/// silently lose its imaginary part).
pub fn f64_arg(name: &'static str, obj: &Bound<'_, PyAny>) -> PyResult<f64> {
    if obj.is_instance_of::<PyFloat>() {
        return obj.extract::<f64>();
    }
    if is_bool(obj) {
        return Err(type_error(name, obj, "a real number (not a bool)"));
    }
    if is_complex(obj) {
        return Err(type_error(
            name,
            obj,
            "a real number (not a complex number)",
        ));
    }
    if obj.is_instance_of::<PyString>() || obj.is_instance_of::<PyBytes>() {
        return Err(type_error(name, obj, "a real number (not a string)"));
    }
    match numpy_kind(obj) {
        Some((ndim, _)) if ndim > 0 => {
            return Err(type_error(
                name,
                obj,
                "a real number (not an array: pass one value)",
            ))
        }
        Some((_, 'b')) => return Err(type_error(name, obj, "a real number (not a bool)")),
        Some((_, 'c')) => {
            return Err(type_error(
                name,
                obj,
                "a real number (not a complex number)",
            ))
        }
        Some((_, 'i' | 'u' | 'f')) | None => {}
        Some(_) => return Err(type_error(name, obj, "a real number")),
    }
    match obj.extract::<f64>() {
        Ok(x) => Ok(x),
        // an int beyond the f64 range
        Err(_) if obj.is_instance_of::<PyInt>() => Err(type_error(
            name,
            obj,
            "a real number within the float range",
        )),
        Err(_) => Err(type_error(name, obj, "a real number")),
    }
}

/// An optional real number (None stays None).
pub fn opt_f64_arg(name: &'static str, obj: &Bound<'_, PyAny>) -> PyResult<Option<f64>> {
    if obj.is_none() {
        Ok(None)
    } else {
        f64_arg(name, obj).map(Some)
    }
}

/// A non-negative integer (int, a NumPy integer or a 0-d integer array; not a bool, a
/// float or a string).
pub fn usize_arg(name: &'static str, obj: &Bound<'_, PyAny>) -> PyResult<usize> {
    if is_bool(obj) || matches!(numpy_kind(obj), Some((_, 'b'))) {
        return Err(type_error(name, obj, "an integer >= 0 (not a bool)"));
    }
    if obj.is_instance_of::<PyFloat>() || is_complex(obj) || obj.is_instance_of::<PyString>() {
        return Err(type_error(name, obj, "an integer >= 0"));
    }
    if matches!(numpy_kind(obj), Some((n, _)) if n > 0) {
        return Err(type_error(
            name,
            obj,
            "an integer >= 0 (not an array: pass one value)",
        ));
    }
    // int, NumPy integers and anything with __index__
    let index = obj
        .call_method0("__index__")
        .map_err(|_| type_error(name, obj, "an integer >= 0"))?;
    let v: i128 = index
        .extract()
        .map_err(|_| type_error(name, obj, "an integer >= 0 that fits in 64 bits"))?;
    usize::try_from(v).map_err(|_| type_error(name, obj, "an integer >= 0 that fits in 64 bits"))
}

/// A text (a str, or a subclass such as `numpy.str_`); `expected` says what it should be.
pub fn text_arg(name: &'static str, obj: &Bound<'_, PyAny>, expected: &str) -> PyResult<String> {
    match obj.cast::<PyString>() {
        Ok(s) => Ok(s.to_str()?.to_owned()),
        Err(_) => Err(type_error(name, obj, expected)),
    }
}

/// A choice by name (a str among the names of a `named_enum!`): the argument name and the
/// choices come from the enum's one declaration; anything but a str is refused with the
/// same message as an unknown name.
pub fn choice_arg<T: Named>(obj: &Bound<'_, PyAny>) -> PyResult<T> {
    let s = text_arg(T::ARG, obj, &T::expected())?;
    py(T::parse(&s))
}

/// A flag (a bool or `numpy.bool_`; not an int, which may be a count given by mistake).
pub fn bool_arg(name: &'static str, obj: &Bound<'_, PyAny>) -> PyResult<bool> {
    if obj.is_instance_of::<PyBool>() {
        return obj.extract::<bool>();
    }
    if is_bool(obj) || matches!(numpy_kind(obj), Some((0, 'b'))) {
        return obj.is_truthy();
    }
    Err(type_error(name, obj, "True or False"))
}

/// A sequence of texts (not a str itself), of at most [`MAX_SEQUENCE`] items;
/// `expected` says what each should be.
pub fn text_vec_arg(
    name: &'static str,
    obj: &Bound<'_, PyAny>,
    expected: &str,
) -> PyResult<Vec<String>> {
    let whole = || type_error(name, obj, &format!("a sequence of {expected}"));
    if obj.is_instance_of::<PyString>() || obj.is_instance_of::<PyBytes>() {
        return Err(whole());
    }
    let mut out = Vec::new();
    for item in obj.try_iter().map_err(|_| whole())? {
        if out.len() == MAX_SEQUENCE {
            return Err(whole());
        }
        let item = item?;
        out.push(text_arg(name, &item, expected)?);
    }
    Ok(out)
}

/// At most this many values in a sequence argument (actuator positions lie on distinct
/// mesh nodes, so a longer list can never be valid).
pub const MAX_SEQUENCE: usize = pipe_core::model::params::MAX_ELEMENTS;

/// A sequence of real numbers (not a string), of at most [`MAX_SEQUENCE`] values.
pub fn f64_vec_arg(name: &'static str, obj: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    if obj.is_instance_of::<PyString>() || obj.is_instance_of::<PyBytes>() {
        return Err(type_error(
            name,
            obj,
            "a sequence of real numbers (not a string)",
        ));
    }
    let iter = obj
        .try_iter()
        .map_err(|_| type_error(name, obj, "a sequence of real numbers"))?;
    let mut out = Vec::new();
    for item in iter {
        if out.len() == MAX_SEQUENCE {
            return Err(type_error(
                name,
                obj,
                &format!("a sequence of at most {MAX_SEQUENCE} real numbers"),
            ));
        }
        out.push(f64_arg(name, &item?)?);
    }
    Ok(out)
}

/// A one-dimensional float64 NumPy array, copied (the Python layer makes one from any
/// array-like, naming the argument).
pub fn f64_array_arg(name: &'static str, obj: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    let a: numpy::PyReadonlyArray1<'_, f64> = obj
        .extract()
        .map_err(|_| type_error(name, obj, "a one-dimensional float64 array"))?;
    Ok(a.as_slice()?.to_vec())
}

/// A row-major (rows × cols) NumPy array from a flat vector.
pub fn mat<'py>(
    py: Python<'py>,
    data: Vec<f64>,
    rows: usize,
    cols: usize,
) -> PyResult<Bound<'py, PyAny>> {
    Ok(PyArray1::from_vec(py, data)
        .reshape([rows, cols])?
        .into_any())
}

/// A dense faer matrix as a NumPy array.
pub fn faer_to_numpy<'py>(py: Python<'py>, m: &faer::Mat<f64>) -> PyResult<Bound<'py, PyAny>> {
    let (r, c) = (m.nrows(), m.ncols());
    let mut v = Vec::with_capacity(r * c);
    for i in 0..r {
        for j in 0..c {
            v.push(m[(i, j)]);
        }
    }
    mat(py, v, r, c)
}

/// Complex values as a NumPy complex array.
pub fn complex_array<'py>(py: Python<'py>, z: &[faer::c64]) -> Bound<'py, PyArray1<Complex64>> {
    z.iter()
        .map(|z| Complex64::new(z.re, z.im))
        .collect::<Vec<_>>()
        .into_pyarray(py)
}

/// The work counters as a dict.
pub fn stats_dict<'py>(py: Python<'py>, s: Stats) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("steps", s.steps)?;
    d.set_item("solves", s.solves)?;
    d.set_item("iterations", s.iterations)?;
    d.set_item("unconverged", s.unconverged)?;
    d.set_item("saturated", s.saturated)?;
    Ok(d)
}

/// The samples of a trajectory: `t`, `cost_history`, and the recorded channels
/// (`displacement`, `velocity`, `acceleration` (k, n_nodes, 3), `bending_moment`
/// (k, n_nodes), `control_input` (k, r), `tip` (k, 3); None when not recorded).
pub fn trajectory_dict<'py>(py: Python<'py>, tr: Trajectory) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let k = tr.len();
    let (n, r) = (tr.n_nodes, tr.r);
    d.set_item("t", tr.t.into_pyarray(py))?;
    for (key, x) in [
        ("displacement", tr.d),
        ("velocity", tr.v),
        ("acceleration", tr.a),
    ] {
        match x {
            Some(x) => d.set_item(key, PyArray1::from_vec(py, x).reshape([k, n, 3])?)?,
            None => d.set_item(key, py.None())?,
        }
    }
    let opt = |x: Option<Vec<f64>>, cols: usize| -> PyResult<Bound<'py, PyAny>> {
        match x {
            Some(x) => mat(py, x, k, cols),
            None => Ok(py.None().into_bound(py)),
        }
    };
    d.set_item("bending_moment", opt(tr.moment, n)?)?;
    d.set_item("control_input", opt(tr.control_input, r)?)?;
    d.set_item("tip", opt(tr.tip, 3)?)?;
    d.set_item("cost_history", tr.cost.into_pyarray(py))?;
    Ok(d)
}

/// A whole run's outcome: the trajectory dict plus `stats`, `initial_tip_force`, `cost`.
pub fn outcome_dict<'py>(py: Python<'py>, o: Outcome) -> PyResult<Bound<'py, PyDict>> {
    let d = trajectory_dict(py, o.trajectory)?;
    d.set_item("stats", stats_dict(py, o.stats)?)?;
    d.set_item("initial_tip_force", o.initial_tip_force)?;
    d.set_item("cost", o.cost)?;
    d.set_item("cost_integral", o.cost_integral)?;
    let g = &o.diagnostics;
    let diag = PyDict::new(py);
    diag.set_item("max_axial_strain", g.max_axial_strain)?;
    diag.set_item("max_mean_stretch", g.max_mean_stretch)?;
    diag.set_item("max_inextensible_shortening", g.max_inextensible_shortening)?;
    diag.set_item("axial_energy_ratio", g.axial_energy_ratio)?;
    diag.set_item("energy_residual", g.energy_residual)?;
    diag.set_item("high_frequency_share", g.high_frequency_share)?;
    diag.set_item("high_frequency_share_late", g.high_frequency_share_late)?;
    diag.set_item("energy_imbalance", g.energy_imbalance)?;
    d.set_item("diagnostics", diag)?;
    Ok(d)
}

/// `(_rebuild, (type(obj), kwargs))`: pickles a keyword-only pyclass through its
/// constructor (which validates again).
pub fn reduce_with<'py>(
    obj: &Bound<'py, PyAny>,
    kwargs: Bound<'py, PyDict>,
) -> PyResult<Bound<'py, PyTuple>> {
    let py_ = obj.py();
    let rebuild = py_.import("pipeflow._core")?.getattr("_rebuild")?;
    let args = PyTuple::new(py_, [obj.get_type().into_any(), kwargs.into_any()])?;
    PyTuple::new(py_, [rebuild, args.into_any()])
}

/// Rebuilds a pyclass from its constructor's keyword arguments (pickling).
#[pyfunction]
pub fn _rebuild<'py>(
    cls: &Bound<'py, PyAny>,
    kwargs: &Bound<'py, PyDict>,
) -> PyResult<Bound<'py, PyAny>> {
    cls.call((), Some(kwargs))
}

// --------------------------------------------------------------------------------------
// The same converters for the Python package's own arguments
// --------------------------------------------------------------------------------------

/// An argument name from Python as a `&'static str` (the core's errors hold static
/// names): each distinct name is kept once, for the life of the process (the names are
/// those written in the package's code, a bounded set).
fn static_name(name: &str) -> &'static str {
    use std::collections::HashSet;
    use std::sync::{Mutex, OnceLock};
    static NAMES: OnceLock<Mutex<HashSet<&'static str>>> = OnceLock::new();
    let mut set = NAMES
        .get_or_init(|| Mutex::new(HashSet::new()))
        .lock()
        .unwrap_or_else(|e| e.into_inner());
    if let Some(s) = set.get(name) {
        return s;
    }
    let s: &'static str = Box::leak(name.to_owned().into_boxed_str());
    set.insert(s);
    s
}

/// `value` as a float by [`f64_arg`], or an `InvalidParameterError` naming `name`.
#[pyfunction]
pub fn _real(name: &str, value: &Bound<'_, PyAny>) -> PyResult<f64> {
    f64_arg(static_name(name), value)
}

/// `value` as an int >= 0 by [`usize_arg`], or an `InvalidParameterError` naming `name`.
#[pyfunction]
pub fn _integer(name: &str, value: &Bound<'_, PyAny>) -> PyResult<usize> {
    usize_arg(static_name(name), value)
}

/// `value` as a str by [`text_arg`] (`expected`: what it should be), or an
/// `InvalidParameterError` naming `name`.
#[pyfunction]
pub fn _text(name: &str, value: &Bound<'_, PyAny>, expected: &str) -> PyResult<String> {
    text_arg(static_name(name), value, expected)
}

/// `value` as a bool by [`bool_arg`], or an `InvalidParameterError` naming `name`.
#[pyfunction]
pub fn _flag(name: &str, value: &Bound<'_, PyAny>) -> PyResult<bool> {
    bool_arg(static_name(name), value)
}

/// `value` as a list of floats by [`f64_vec_arg`] (a 1-D array or sequence; at most
/// [`MAX_SEQUENCE`] values), or an `InvalidParameterError` naming `name`.
#[pyfunction]
pub fn _reals(name: &str, value: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    f64_vec_arg(static_name(name), value)
}
