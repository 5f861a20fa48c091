//! Whole runs: the run loop over a [`Stepper`], the recorder ([`Trajectory`]), the
//! outcome of a run ([`Outcome`], [`Failure`]) and batches ([`run_many`], the one batch
//! engine, which the Python binding calls).
//!
//! ```text
//! Stepper::new(&sim)      the state at t = 0 (start shape, Ḋ⁰ = 0, D̈⁰ from (1))
//! sim.run()               N steps, recording what `record` asks every `every` steps
//! run_many(&sims, &mon)   many runs on the rayon pool, in order, failures per run
//! ```
//!
//! Long runs can be watched and cancelled from another thread through a [`Monitor`]
//! (steps done, a cancel flag checked every [`CHECK_EVERY`] steps). A run that fails
//! after it started (divergence, cancellation) returns what it had recorded up to the
//! last finite step in [`Failure::partial`].

use crate::diagnostics::{Accumulator, Diagnostics, Level};
use crate::error::{Error, Result};
pub use crate::monitor::{Monitor, CHECK_EVERY};
use crate::spec::{Record, Simulation};
use crate::step::{Stats, Stepper};

impl Simulation {
    /// Runs the simulation from t = 0 to N Δt.
    pub fn run(&self) -> std::result::Result<Outcome, Failure> {
        self.run_monitored(&Monitor::new())
    }

    /// As [`Simulation::run`], reporting progress to `monitor` and stopping with
    /// [`Error::Interrupted`] once it is cancelled.
    pub fn run_monitored(&self, monitor: &Monitor) -> std::result::Result<Outcome, Failure> {
        self.run_commanded(monitor, None)
    }

    /// As [`Simulation::run_monitored`], with the moments of an external controller:
    /// before each step from t_k, `command(t_k, ỹ_k, u)` writes the commanded moments u_k
    /// (r values [N·m]) from the measurement ỹ_k (see [`crate::control::sensors`]); they go through
    /// the actuator model like the gain law's. An error from `command` ends the run.
    pub fn run_commanded(
        &self,
        monitor: &Monitor,
        mut command: Option<&mut Command<'_>>,
    ) -> std::result::Result<Outcome, Failure> {
        let mut s = Stepper::new(self).map_err(Failure::early)?;
        let mut u = vec![0.0; s.control_input().len()];
        let mut out = Trajectory::new(&s, &self.record, self.record.n_samples(self.n_steps))
            .map_err(Failure::early)?;
        out.record(&s);
        let mut level = Level::default();
        let (parts, _) = s.balance(self.base_acceleration_at(0), &mut level);
        let mut diag = Accumulator::new(s.displacement(), parts, self.n_steps, s.model().l);
        let cost_scale = s.control().map_or(1.0, |c| c.q.cost_scale);
        let mut cost_integral = 0.0;
        let every = self.record.every;
        let mut cost = 0.0;
        let mut reported = 0;
        for k in 1..=self.n_steps {
            if k % CHECK_EVERY == 0 {
                monitor.add_done(k - reported);
                reported = k;
                if monitor.is_cancelled() {
                    let error = Error::Interrupted {
                        step: k - 1,
                        time: s.t(),
                    };
                    return Err(Failure::late(error, out, (cost, cost_integral), &s, &diag));
                }
            }
            let stepped = match command.as_mut() {
                Some(cmd) => cmd(s.t(), s.measurement(), &mut u)
                    .and_then(|_| s.step_with(self.base_acceleration_at(k), Some(&u))),
                None => s.step(self.base_acceleration_at(k)),
            };
            if let Err(error) = stepped {
                monitor.add_done(k - 1 - reported);
                if k % every != 0 {
                    // keep the last finite sample
                    out.record(&s);
                }
                return Err(Failure::late(error, out, (cost, cost_integral), &s, &diag));
            }
            // the strains at every step, the energy balance on its sampled pairs of steps
            if diag.energy_due(k) {
                let (parts, work) = s.balance(self.base_acceleration_at(k), &mut level);
                diag.update(s.displacement(), &parts.strains, self.dt);
                diag.energy(&parts, work);
            } else {
                diag.update(s.displacement(), &s.strains(), self.dt);
            }
            let j = s.sample_cost();
            cost += j * cost_scale;
            cost_integral += j * self.dt;
            if k % every == 0 {
                out.record_costed(&s, j);
            }
        }
        monitor.add_done(self.n_steps - reported);
        Ok(Outcome {
            trajectory: out,
            stats: s.stats(),
            initial_tip_force: s.initial_tip_force(),
            cost,
            cost_integral,
            diagnostics: diag.finish(),
        })
    }
}

/// An external controller: `command(t_k, ỹ_k, u)` writes the commanded moments u_k.
pub type Command<'a> = dyn FnMut(f64, &[f64], &mut [f64]) -> Result<()> + 'a;

/// The outcome of one run.
#[derive(Debug, Clone)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Outcome {
    /// The recorded samples.
    pub trajectory: Trajectory,
    /// Counters.
    pub stats: Stats,
    /// Tip force of the static start shape \[N\] (0 for a given displacement).
    pub initial_tip_force: f64,
    /// Σ_{k=1..N} J^k of (15), summed at every step (whatever `every` is); with the
    /// consistent weighting Σ J^k Δt/Δt_ref.
    pub cost: f64,
    /// The time integral Σ_{k=1..N} J^k Δt [cost units · s].
    pub cost_integral: f64,
    /// Diagnostics from the full-rate state.
    pub diagnostics: Diagnostics,
}

/// A run that failed: the error and, when the run had started, what it had recorded up
/// to its last finite sample.
#[derive(Debug, Clone)]
pub struct Failure {
    /// What went wrong.
    pub error: Error,
    /// The samples up to the last finite one (None when the run could not start).
    pub partial: Option<Box<Outcome>>,
}

impl Failure {
    fn early(error: Error) -> Self {
        Failure {
            error,
            partial: None,
        }
    }
    /// `cost` is (Σ J scaled, Σ J Δt); the counters come from the stepper.
    fn late(
        error: Error,
        trajectory: Trajectory,
        cost: (f64, f64),
        s: &Stepper,
        diag: &Accumulator,
    ) -> Self {
        Failure {
            error,
            partial: Some(Box::new(Outcome {
                trajectory,
                stats: s.stats(),
                initial_tip_force: s.initial_tip_force(),
                cost: cost.0,
                cost_integral: cost.1,
                diagnostics: diag.finish(),
            })),
        }
    }
}

impl From<Failure> for Error {
    fn from(f: Failure) -> Self {
        f.error
    }
}

/// Runs every simulation on the rayon pool (feature `parallel`, on by default; without
/// it, one after another). The results keep the order of `sims`; a failing run (bad
/// input, divergence, cancellation) does not stop the others.
///
/// `sims` holds the specs themselves or anything that borrows one (`Arc<Simulation>`, as
/// the Python binding keeps them).
pub fn run_many<S>(sims: &[S], monitor: &Monitor) -> Vec<std::result::Result<Outcome, Failure>>
where
    S: std::borrow::Borrow<Simulation> + Sync,
{
    #[cfg(feature = "parallel")]
    {
        use rayon::prelude::*;
        sims.par_iter()
            .map(|s| s.borrow().run_monitored(monitor))
            .collect()
    }
    #[cfg(not(feature = "parallel"))]
    {
        sims.iter()
            .map(|s| s.borrow().run_monitored(monitor))
            .collect()
    }
}

/// A recorded run: the samples k = 0, e, 2e, … ≤ N kept by a [`Record`] with every = e
/// (time first). A channel that is not recorded is `None`.
#[derive(Debug, Clone, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Trajectory {
    /// Number of nodes per sample (n + 1, root included).
    pub n_nodes: usize,
    /// Actuators per sample.
    pub r: usize,
    /// Times \[s\].
    pub t: Vec<f64>,
    /// Displacements (u, w, θ) of every node, root row (zeros) included:
    /// samples × (n+1) × 3, row-major.
    pub d: Option<Vec<f64>>,
    /// Velocities, same layout.
    pub v: Option<Vec<f64>>,
    /// Accelerations, same layout.
    pub a: Option<Vec<f64>>,
    /// Control moments, samples × r [N·m].
    pub control_input: Option<Vec<f64>>,
    /// Cost (15) of each kept sample (always recorded).
    pub cost: Vec<f64>,
    /// Bending moments at the nodes, samples × (n+1) [N·m].
    pub moment: Option<Vec<f64>>,
    /// (u, w, θ) of the free end, samples × 3.
    pub tip: Option<Vec<f64>>,
}

impl Trajectory {
    /// An empty record of the channels of `record` for `stepper`, with room for
    /// `capacity` samples.
    ///
    /// The memory is reserved up front, fallibly: a record that does not fit in memory is
    /// [`Error::OutOfMemory`] (a Python `MemoryError`), not an abort of the process.
    pub fn new(stepper: &Stepper, record: &Record, capacity: usize) -> Result<Self> {
        let n_nodes = stepper.model().n_elements() + 1;
        let r = stepper.control_input().len();
        let bytes = 8.0 * capacity as f64 * record.values_per_sample(n_nodes, r) as f64;
        let alloc = |per: usize| -> Result<Vec<f64>> {
            let mut v = Vec::new();
            capacity
                .checked_mul(per)
                .and_then(|n| v.try_reserve_exact(n).ok())
                .ok_or(Error::OutOfMemory {
                    bytes,
                    what: "the record",
                    hint: "record fewer channels (`record`), keep every k-th sample (`every`) or shorten \
                           the run (`duration`)",
                })?;
            Ok(v)
        };
        let field = |on: bool, per: usize| -> Result<Option<Vec<f64>>> {
            if on {
                alloc(per).map(Some)
            } else {
                Ok(None)
            }
        };
        Ok(Trajectory {
            n_nodes,
            r,
            t: alloc(1)?,
            d: field(record.displacement, 3 * n_nodes)?,
            v: field(record.velocity, 3 * n_nodes)?,
            a: field(record.acceleration, 3 * n_nodes)?,
            control_input: field(record.control_input, r)?,
            cost: alloc(1)?,
            moment: field(record.bending_moment, n_nodes)?,
            tip: field(record.tip, 3)?,
        })
    }
    /// Appends the stepper's current sample.
    pub fn record(&mut self, s: &Stepper) {
        self.record_costed(s, s.sample_cost());
    }
    /// [`Trajectory::record`] with the sample's cost (15) `cost` = `s.sample_cost()`
    /// already computed (the run loop sums it at every step).
    fn record_costed(&mut self, s: &Stepper, cost: f64) {
        self.t.push(s.t());
        for (out, x) in [
            (&mut self.d, s.displacement()),
            (&mut self.v, s.velocity()),
            (&mut self.a, s.acceleration()),
        ] {
            if let Some(out) = out {
                out.extend_from_slice(&[0.0; 3]); // the clamped root
                out.extend_from_slice(x);
            }
        }
        if let Some(tip) = &mut self.tip {
            let d = s.displacement();
            tip.extend_from_slice(&d[d.len() - 3..]);
        }
        if let Some(f) = &mut self.control_input {
            f.extend_from_slice(s.control_input());
        }
        self.cost.push(cost);
        if let Some(m) = &mut self.moment {
            let k = m.len();
            m.resize(k + self.n_nodes, 0.0);
            s.bending_moments(&mut m[k..]);
        }
    }
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }
    /// Whether no sample is recorded.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}
