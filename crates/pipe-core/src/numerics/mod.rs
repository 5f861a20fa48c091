//! Numerics that know nothing of pipes: the time integrators (Newmark (5), (9) and
//! generalized-α), the correctors of a step with their typed convergence status, and the
//! band factorisation of K̂ (3).
//!
//! | module | paper |
//! |---|---|
//! | [`newmark`] | (5), (9) integration constants; the integrator and corrector choices |
//! | [`corrector`] | the correctors' convergence test (beyond the paper) |
//! | [`banded`] | band LU of K̂ (3) and its solves |
//! | [`cpu`] | the step's CPU code path |
//! | [`lanes`] | pairs of `f64` lanes (SSE2 on x86-64) with the scalar operations' numbers |

pub mod banded;
pub mod corrector;
pub mod cpu;
pub mod lanes;
pub mod newmark;

pub use banded::{BandLu, Factored};
pub use corrector::{Convergence, ConvergenceTest, Corrector};
pub use cpu::Cpu;
pub use newmark::{GeneralizedAlpha, Integrator, IntegratorKind, NewmarkCoeffs, NewmarkParams};
