//! The model of the pipe: parameters (§4), element matrices (A1)–(A7), the co-ordinate
//! transforms (2b) and the assembly (2a). Nothing here steps in time.
//!
//! | module | paper |
//! |---|---|
//! | [`params`] | §4 data, μp, μf, EI, EA, mass ratio |
//! | [`element`] | (A1)–(A7) element matrices and fictitious loads |
//! | [`transform`] | (2b) rotation, (2a) congruence |
//! | [`assembly`] | (2a) global assembly, chord angles, formulations |
//! | [`loads`] | every external and body load: weight, base acceleration |

pub mod assembly;
pub mod element;
pub mod loads;
pub mod params;
pub mod transform;

pub use assembly::{Angle, ElementLocal, FluidBasis, Formulation, Model};
pub use params::{Inertia, Pipe, Section};
