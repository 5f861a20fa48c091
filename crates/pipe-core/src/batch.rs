//! Whole runs and batches of runs (parallel over cases with rayon).
//!
//! A [`Case`] is everything `simulate` needs: pipe, flow speed, formulation, stepper
//! options, initial state and an optional base-acceleration record. The initial state
//! is the non-linear static shape at v = 0 under the transverse tip dead force that gives
//! tip w = `initial_tip_displacement` ([`crate::statics::deflection_with_tip_w`]), at rest,
//! with D̈⁰ from (1) with the flow on.

use crate::assembly::{Formulation, Model};
use crate::error::{Error, Result};
use crate::params::{check_flow_speed, Pipe};
use crate::statics::deflection_with_tip_w;
use crate::stepper::{run, Stats, Stepper, StepperOptions, Trajectory};
use rayon::prelude::*;

/// One simulation.
#[derive(Debug, Clone)]
pub struct Case {
    /// The pipe.
    pub pipe: Pipe,
    /// Flow speed v [m/s].
    pub flow_speed: f64,
    /// Fluid-term formulation.
    pub formulation: Formulation,
    /// Stepper options (Δt, Newmark, iterations, control).
    pub options: StepperOptions,
    /// Initial tip displacement [m] of the static start shape (0: at rest, straight).
    pub initial_tip_displacement: f64,
    /// Number of steps N.
    pub n_steps: usize,
    /// Base acceleration a_g at t_0 … t_N [m/s²] (length N + 1), if any.
    pub base_acceleration: Option<Vec<f64>>,
}

/// The outcome of one case.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// Samples 0 … N.
    pub trajectory: Trajectory,
    /// Counters.
    pub stats: Stats,
    /// Tip force of the initial static shape [N].
    pub initial_tip_force: f64,
}

impl Case {
    /// Builds the stepper at t = 0 (validating everything).
    pub fn stepper(&self) -> Result<(Stepper, f64)> {
        self.pipe.validate()?;
        check_flow_speed(self.flow_speed)?;
        if let Some(b) = &self.base_acceleration {
            if b.len() != self.n_steps + 1 {
                return Err(Error::DimensionMismatch {
                    name: "base_acceleration",
                    expected: self.n_steps + 1,
                    found: b.len(),
                });
            }
            if let Some(x) = b.iter().find(|x| !x.is_finite()) {
                return Err(Error::invalid("base_acceleration", x, "finite values"));
            }
        }
        let (force, d0) = deflection_with_tip_w(&self.pipe, self.initial_tip_displacement)?;
        let model = Model::new(self.pipe.section(self.flow_speed), self.formulation);
        let a0 = self.base_acceleration.as_ref().map_or(0.0, |b| b[0]);
        Ok((Stepper::new(model, self.options.clone(), &d0, a0)?, force))
    }

    /// Runs the case from t = 0 to N Δt.
    pub fn simulate(&self) -> Result<Outcome> {
        let (mut s, force) = self.stepper()?;
        let mut traj = Trajectory::new(&s, self.n_steps + 1);
        traj.record(&s);
        run(
            &mut s,
            self.n_steps,
            self.base_acceleration.as_deref().map(|b| &b[1..]),
            &mut traj,
        )?;
        Ok(Outcome {
            trajectory: traj,
            stats: s.stats(),
            initial_tip_force: force,
        })
    }
}

/// Runs every case on the rayon pool; the results keep the order of `cases` and a
/// failing case (bad input, divergence) does not stop the others.
pub fn simulate_many(cases: &[Case]) -> Vec<Result<Outcome>> {
    cases.par_iter().map(Case::simulate).collect()
}
