//! Actuation inside a step: the control law of the run (the paper's (21) and its
//! variants, [`crate::control::law::Controller`]) and, for the explicit laws, the
//! sensor, the command u_k, the actuator model (switch-on, saturation, first-order lag)
//! and the Kalman estimator ([`crate::control::sensors`]):
//!
//! ```text
//! u_k      = −K ỹ_k (gain; −K x̂_k with an estimator) or the caller's (external)
//! F^{k+1}  = e^{−Δt/τ} F^k + (1 − e^{−Δt/τ}) sat(u_k)      (F^{k+1} = sat(u_k) without lag)
//! x̂_{k+1} = Φ x̂_k + Γ F^{k+1} + L (ỹ_k − C x̂_k)
//! ```
//! The step itself ([`crate::step::Stepper`]) sees only the moments F^{k+1} to apply.

use crate::control::design::estimator;
use crate::control::law::{ControlLaw, ControlSpec, Controller};
use crate::control::sensors::{Estimator, Sensing, SensorState};
use crate::error::{Error, Result};
use crate::model::assembly::Model;
use crate::numerics::newmark::Integrator;

/// The control of a stepper: the law's workspace and, for an explicit law, its sensor
/// and actuator model.
#[derive(Debug, Clone)]
pub struct Actuation {
    /// The law (spec, workspace and saturation count).
    pub controller: Controller,
    /// The sensor, command and actuator of an explicit law (`None` for the paper's laws).
    pub explicit: Option<Explicit>,
}

/// The sensor, command and actuator state of an explicit law.
#[derive(Debug, Clone)]
pub struct Explicit {
    /// The sensor (delay line, noise, measurement ỹ_k).
    pub sensor: SensorState,
    /// The command u_k.
    cmd: Vec<f64>,
    /// The moments F^{k+1} the command gives through the actuator model.
    pub moments: Vec<f64>,
    /// e^{−Δt/τ} of the actuator lag (0 without lag).
    lag_a: f64,
    /// The Kalman filter of a gain law, if any.
    pub estimator: Option<Estimator>,
}

impl Actuation {
    /// The actuation of `spec` for a stepper of `model` at Δt = `dt` with `integrator`.
    pub fn new(spec: ControlSpec, model: &Model, dt: f64, integrator: Integrator) -> Result<Self> {
        let n = model.n_dof();
        let explicit = if spec.law.is_explicit() {
            let carries_f = integrator.alphas().1 != 0.0;
            let r = spec.r();
            let m = spec.feedback.n_measured(model.n_elements(), r, carries_f);
            let estimator = match (&spec.feedback.estimator, &spec.feedback.sensing) {
                (Some(l), Sensing::Outputs(outs)) => {
                    Some(estimator(model, &spec, dt, integrator, outs, l)?)
                }
                _ => None,
            };
            Some(Explicit {
                sensor: SensorState::new(&spec.feedback, m),
                cmd: vec![0.0; r],
                moments: vec![0.0; r],
                lag_a: spec.lag.map_or(0.0, |tau| (-dt / tau).exp()),
                estimator,
            })
        } else {
            None
        };
        Ok(Actuation {
            controller: Controller::new(spec, n),
            explicit,
        })
    }

    /// The set-up.
    pub fn spec(&self) -> &ControlSpec {
        &self.controller.spec
    }
}

impl Explicit {
    /// The moments F^{k+1} of the step to t_{k+1} = `time` into [`Explicit::moments`]:
    /// the command u_k (`applied`, or −K ỹ_k of a gain law), switched on at t_on,
    /// saturated (counted in `controller.saturated`) and lagged from the current
    /// moments `force` = F^k; the estimator predicts x̂_{k+1} (committed after the step).
    pub fn command(
        &mut self,
        controller: &mut Controller,
        applied: Option<&[f64]>,
        force: &[f64],
        time: f64,
        dt: f64,
    ) -> Result<()> {
        let spec = &controller.spec;
        let r = spec.r();
        let active = time >= spec.t_on - 1e-9 * dt;
        match applied {
            Some(f) => {
                if f.len() != r {
                    return Err(Error::DimensionMismatch {
                        name: "moment",
                        expected: r,
                        found: f.len(),
                    });
                }
                if let Some(x) = f.iter().find(|x| !x.is_finite()) {
                    return Err(Error::invalid("moment", x, "finite moments [N·m]"));
                }
                self.cmd.copy_from_slice(f);
            }
            None => match &spec.feedback.gain {
                Some(k) if spec.law == ControlLaw::Gain => {
                    // u_k = −K ỹ_k, or −K x̂_k with an estimator
                    let x: &[f64] = match &self.estimator {
                        Some(e) => &e.xhat,
                        None => &self.sensor.measured,
                    };
                    let m = x.len();
                    for i in 0..r {
                        let mut acc = 0.0;
                        for j in 0..m {
                            acc += k.values[i * m + j] * x[j];
                        }
                        self.cmd[i] = -acc;
                    }
                }
                _ => return Err(Error::invalid(
                    "moment",
                    "None",
                    "the commanded moments (one per actuator) at every step with law=\"external\"",
                )),
            },
        }
        if !active {
            self.cmd.fill(0.0);
        }
        if let Some(mx) = spec.max_moment {
            let mut clipped = false;
            for u in self.cmd.iter_mut() {
                if u.abs() > mx {
                    *u = u.signum() * mx;
                    clipped = true;
                }
            }
            if clipped {
                controller.saturated += 1;
            }
        }
        if spec.lag.is_some() {
            let a = self.lag_a;
            for i in 0..r {
                self.moments[i] = a * force[i] + (1.0 - a) * self.cmd[i];
            }
        } else {
            self.moments.copy_from_slice(&self.cmd);
        }
        if let Some(e) = self.estimator.as_mut() {
            e.predict(&self.sensor.measured, &self.moments);
        }
        Ok(())
    }

    /// After a successful step: the estimate of the new level becomes current.
    pub fn commit(&mut self) {
        if let Some(e) = self.estimator.as_mut() {
            e.commit();
        }
    }

    /// Samples the sensor at the current level: the outputs of `spec`'s sensing on the
    /// displacements `d`, or the state (the transverse and rotational D, Ḋ, D̈, then F
    /// and a_g where the integrator carries them, `carries_f`).
    #[allow(clippy::too_many_arguments)]
    pub fn sample(
        &mut self,
        spec: &ControlSpec,
        model: &Model,
        d: &[f64],
        v: &[f64],
        a: &[f64],
        force: &[f64],
        ag: f64,
        carries_f: bool,
    ) {
        let raw = self.sensor.raw_mut();
        match &spec.feedback.sensing {
            Sensing::Outputs(o) => {
                for (x, out) in raw.iter_mut().zip(o) {
                    *x = out.measure(model, d);
                }
            }
            Sensing::State => {
                let mut i = 0;
                for src in [d, v, a] {
                    for (k, x) in src.iter().enumerate() {
                        if k % 3 != 0 {
                            raw[i] = *x;
                            i += 1;
                        }
                    }
                }
                if carries_f {
                    for f in force {
                        raw[i] = *f;
                        i += 1;
                    }
                    raw[i] = ag;
                }
            }
        }
        self.sensor.take();
    }
}
