//! `pipe-core`: a cantilever pipe conveying fluid at post-critical flow speed, with
//! geometric non-linearity and instantaneous optimal closed-loop control, after
//! Y.-H. Lin and Y.-K. Tsai (1997), *Non-linear active vibration control of a cantilever
//! pipe conveying fluid*, J. Sound Vib.
//!
//! | module | paper |
//! |---|---|
//! | [`params`] | §4 data, μp, μf, EI, EA, mass ratio |
//! | [`element`] | (A1)–(A7) element matrices and fictitious loads |
//! | [`transform`] | (2b) rotation, (2a) congruence |
//! | [`assembly`] | (2a) global assembly, chord angles, formulations |
//! | [`linear`] | linear stability: eigenvalues, critical speed, boundaries |
//! | [`newmark`] | (5), (9) integration constants |
//! | [`banded`] | band LU of K̂ (3) |
//! | [`control`] | §3, (15)–(21) instantaneous optimal control |
//! //! | [`sensors`] | outputs, sensors (noise, delay), explicit feedback laws and actuator lag |
//! | [`stepper`] | (1)–(9), (12) the time step |
//! | [`simulation`] | the typed spec of a run, its validator, whole runs and batches |
//! | [`diagnostics`] | run diagnostics: axial strain, energy balance, high-frequency share |
//! | [`statics`] | large static deflection by fictitious loads (Kohnke) |
#![allow(non_snake_case)]
// index loops mirror the matrix notation of the paper (i, j over DOFs)
#![allow(clippy::needless_range_loop)]
#![warn(missing_docs)]

pub mod assembly;
pub mod banded;
pub mod closed_loop;
pub mod control;
pub mod diagnostics;
pub mod element;
pub mod error;
pub mod linear;
pub mod newmark;
pub mod params;
pub mod sensors;
pub mod simulation;
pub mod statics;
pub mod stepper;
pub mod transform;

pub use assembly::{Formulation, Model};
pub use error::{Error, Result};
pub use params::{Inertia, Pipe, Section};
pub use simulation::{Simulation, Start};
