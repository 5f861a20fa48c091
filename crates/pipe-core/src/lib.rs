//! `pipe-core`: a cantilever pipe conveying fluid at post-critical flow speed, with
//! geometric non-linearity and instantaneous optimal closed-loop control, after
//! Y.-H. Lin and Y.-K. Tsai (1997), *Non-linear active vibration control of a cantilever
//! pipe conveying fluid*, J. Sound Vib.
//!
//! The crate is layered; each layer uses only the layers above it in this table (a test
//! of the Python suite, `tests/test_layers.py`, keeps the imports free of cycles):
//!
//! | layer | modules | paper |
//! |---|---|---|
//! | errors, names, cancellation, the dense-size guard | [`error`], [`names`], [`monitor`], [`dense`] | |
//! | numerics | [`numerics::newmark`], [`numerics::corrector`], [`numerics::banded`], [`numerics::cpu`], [`numerics::lanes`] | (5), (9); corrector convergence; band LU of K̂ (3); the CPU path; SSE2 lane pairs |
//! | model | [`model::params`], [`model::element`], [`model::loads`], [`model::transform`], [`model::assembly`] | §4; (A1)–(A7); the weight, base acceleration and end load; (2a), (2b) |
//! | analyses | [`statics`], [`linear`] (with [`linear::band`], [`linear::pencil`], [`linear::arnoldi`]) | large static deflection (Kohnke); linear stability (dense, and the slowest eigenvalues by shift-invert on the band) |
//! | control | [`control::law`], [`control::sensors`], [`control::design`] | §3, (15)–(21); sensors; the discrete plant |
//! | diagnostics | [`diagnostics`] | axial strain, energy balance, high-frequency share |
//! | spec | [`spec`] | the typed description of a run and its one validator |
//! | step | [`step`] (with [`step::pass`], [`step::actuation`]) | (1)–(9), (12) the time step |
//! | run | [`run`] | the run loop, the recorder, outcomes, batches |
#![allow(non_snake_case)]
// index loops mirror the matrix notation of the paper (i, j over DOFs)
#![allow(clippy::needless_range_loop)]
#![warn(missing_docs)]

pub mod control;
pub mod dense;
pub mod diagnostics;
pub mod error;
pub mod linear;
pub mod model;
pub mod monitor;
pub mod names;
pub mod numerics;
pub mod run;
pub mod spec;
pub mod statics;
pub mod step;

pub use error::{Error, Result};
pub use model::{Formulation, Inertia, Model, Pipe, Section};
pub use monitor::Monitor;
pub use spec::{Simulation, Start};
