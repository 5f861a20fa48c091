//! Control: the instantaneous optimal law of §3, (15)–(21) ([`law`]), the sensors and
//! explicit feedback laws ([`sensors`]), and control design on the linearised discrete
//! plant ([`design`]: the step map, the closed loop, the reference gain and the Kalman
//! matrices of an estimator).
//!
//! The submodules refer to each other by their own paths (`crate::control::law::…`):
//! this module only declares them and re-exports their names.

pub mod design;
pub mod law;
pub mod sensors;

pub use law::{ControlLaw, ControlSpec, Controller, StateWeight, Weighting};
