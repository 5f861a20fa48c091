//! The error type of `pipe-core`.
//!
//! Data-dependent failures (bad input, a diverging simulation, no instability in a
//! scan) are returned as [`Error`]; panics are reserved for internal invariants.
//! Every variant carries the fields a binding needs to build a precise message
//! (argument name, value, valid range; step and time of a divergence).

use thiserror::Error as ThisError;

/// Everything that can go wrong in `pipe-core`.
#[derive(Debug, Clone, PartialEq, ThisError)]
#[non_exhaustive]
pub enum Error {
    /// An input is outside its valid range.
    #[error("`{name}` = {value} is invalid: expected {expected}")]
    InvalidParameter {
        /// Argument name as the user spells it (Python keyword).
        name: &'static str,
        /// The offending value, formatted.
        value: String,
        /// The valid range, in words.
        expected: String,
    },
    /// An array argument has the wrong length.
    #[error("`{name}` has length {found}, expected {expected}")]
    DimensionMismatch {
        /// Argument name.
        name: &'static str,
        /// Required length.
        expected: usize,
        /// Given length.
        found: usize,
    },
    /// The state became non-finite or left the physical range (|D| > 10 L).
    #[error("simulation diverged at step {step} (t = {time} s): {reason}")]
    Divergence {
        /// Step index (1-based: the step that produced the bad state).
        step: usize,
        /// Time reached by that step \[s\].
        time: f64,
        /// What was detected.
        reason: String,
    },
    /// A run was cancelled (Ctrl-C, or [`crate::monitor::Monitor::cancel`]).
    #[error("interrupted after step {step} (t = {time} s)")]
    Interrupted {
        /// Last step completed.
        step: usize,
        /// Its time \[s\].
        time: f64,
    },
    /// A stability search was cancelled ([`crate::monitor::Monitor::cancel`]).
    #[error("stability search interrupted after {eigen_solves} eigen-solves")]
    SearchInterrupted {
        /// Eigen-solves completed.
        eigen_solves: usize,
    },
    /// A stability scan found no instability.
    #[error("no loss of stability for {what} in (0, {limit}]; raise `{name}`")]
    NoInstability {
        /// Name of the scan limit argument (`v_max`, `u_max`).
        name: &'static str,
        /// What was scanned.
        what: &'static str,
        /// The scan limit.
        limit: f64,
    },
    /// An iterative solver did not converge.
    #[error("{what} did not converge: {detail}")]
    NotConverged {
        /// Which solver.
        what: &'static str,
        /// Details (iterations, residual).
        detail: String,
    },
    /// The eigenvalue solver failed.
    #[error("eigenvalue decomposition failed: {0}")]
    Eigen(String),
    /// Reserving memory failed (the request passed the size limit but the system could
    /// not provide it).
    #[error("could not reserve {bytes:.4e} bytes for {what}; {hint}")]
    OutOfMemory {
        /// Bytes requested.
        bytes: f64,
        /// What they were for.
        what: &'static str,
        /// How to ask for less.
        hint: &'static str,
    },
}

/// Shorthand result type.
pub type Result<T> = core::result::Result<T, Error>;

impl Error {
    /// An [`Error::InvalidParameter`] from displayable parts.
    pub fn invalid(
        name: &'static str,
        value: impl std::fmt::Display,
        expected: impl Into<String>,
    ) -> Self {
        let value = value.to_string();
        // a float prints in its shortest form, in exponent form when very small or large
        // (never the 300 digits of `1e-300` written out)
        let value = match value.parse::<f64>() {
            Ok(x) if value.len() > 12 => shown(x),
            _ => value,
        };
        Error::InvalidParameter {
            name,
            value,
            expected: expected.into(),
        }
    }
}

/// Checks that `x` is finite and strictly positive.
pub(crate) fn check_positive(name: &'static str, x: f64) -> Result<()> {
    if x.is_finite() && x > 0.0 {
        Ok(())
    } else {
        Err(Error::invalid(name, x, "a finite number > 0"))
    }
}

/// Checks that `x` is finite and non-negative.
pub(crate) fn check_non_negative(name: &'static str, x: f64) -> Result<()> {
    if x.is_finite() && x >= 0.0 {
        Ok(())
    } else {
        Err(Error::invalid(name, x, "a finite number >= 0"))
    }
}

/// Checks that `x` is finite.
pub(crate) fn check_finite(name: &'static str, x: f64) -> Result<()> {
    if x.is_finite() {
        Ok(())
    } else {
        Err(Error::invalid(name, x, "a finite number"))
    }
}

/// A float as a message shows it: the shortest digits that read back to it, in
/// exponent form outside 1e-4 ≤ |x| < 1e16 (as Python's `repr`), so that 1e100 is not
/// printed with a hundred zeros.
pub fn shown(x: f64) -> String {
    let a = x.abs();
    if a == 0.0 || !a.is_finite() || (1e-4..1e16).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}
