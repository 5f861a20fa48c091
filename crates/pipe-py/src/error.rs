//! The one error mapping: `pipe_core::Error` → Python exceptions.
//!
//! Bad input (`InvalidParameter`, `DimensionMismatch`, `NoInstability`) → `ValueError`
//! (`InvalidParameterError` for the first two); a diverging state → `DivergenceError`
//! (a `RuntimeError`); a solver that fails → `SolverError` (a `RuntimeError`); a cancelled
//! run → `KeyboardInterrupt`; a reservation the system refuses → `MemoryError`.
//!
//! A panic inside a dense computation (an allocation that faer cannot make) never
//! reaches Python as a `PanicException`: [`no_panic`] and [`from_panic`] make it a
//! `MemoryError` (allocation) or a `SolverError` (anything else). The sizes themselves
//! are bounded before allocating by the core's one dense-size guard (`pipe_core::dense`).

use pyo3::exceptions::{PyKeyboardInterrupt, PyMemoryError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;

pyo3::create_exception!(
    pipeflow._core,
    InvalidParameterError,
    PyValueError,
    "An argument is outside its valid range."
);
pyo3::create_exception!(
    pipeflow._core,
    NoInstabilityError,
    PyValueError,
    "A stability scan found no loss of stability."
);
pyo3::create_exception!(
    pipeflow._core,
    DivergenceError,
    PyRuntimeError,
    "The simulated state became non-finite or exceeded 10 L."
);
pyo3::create_exception!(
    pipeflow._core,
    SolverError,
    PyRuntimeError,
    "A numerical solver failed to converge."
);

/// Newtype so that the orphan rule allows the conversion.
pub struct CoreError(pub pipe_core::Error);

impl From<pipe_core::Error> for CoreError {
    fn from(e: pipe_core::Error) -> Self {
        CoreError(e)
    }
}

impl From<CoreError> for PyErr {
    fn from(e: CoreError) -> PyErr {
        use pipe_core::Error as E;
        let msg = e.0.to_string();
        match e.0 {
            E::InvalidParameter { .. } | E::DimensionMismatch { .. } => {
                InvalidParameterError::new_err(msg)
            }
            E::NoInstability { .. } => NoInstabilityError::new_err(msg),
            E::Divergence { .. } => DivergenceError::new_err(msg),
            E::Interrupted { .. } | E::SearchInterrupted { .. } => {
                PyKeyboardInterrupt::new_err(msg)
            }
            E::OutOfMemory { .. } => PyMemoryError::new_err(msg),
            E::NotConverged { .. } | E::Eigen(_) => SolverError::new_err(msg),
            _ => SolverError::new_err(msg),
        }
    }
}

/// `Result` of the core as a `PyResult`.
pub fn py<T>(r: pipe_core::Result<T>) -> PyResult<T> {
    r.map_err(|e| CoreError(e).into())
}

/// A caught panic as a typed error: `MemoryError` when it reports a failed allocation
/// (faer's, or a capacity overflow), otherwise `SolverError`; both name `what`.
pub fn from_panic(what: &str, payload: Box<dyn std::any::Any + Send>) -> PyErr {
    let msg = payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown failure".into());
    let lower = msg.to_lowercase();
    if lower.contains("alloc") || lower.contains("capacity") || lower.contains("memory") {
        PyMemoryError::new_err(format!("{what} could not reserve its memory: {msg}"))
    } else {
        SolverError::new_err(format!("{what} failed: {msg}"))
    }
}

/// Runs `f`, turning a panic inside it into the typed error of [`from_panic`].
pub fn no_panic<T>(what: &str, f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f))
        .unwrap_or_else(|panic| Err(from_panic(what, panic)))
}
