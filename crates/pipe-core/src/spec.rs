//! One simulation as typed data: [`Simulation`] is everything a run of the non-linear
//! model (paper §2–3, eqs. (1)–(9), (12), (21), (A7)) needs, and [`Simulation::validate`]
//! is the only validator of a run. No run code lives here: [`crate::step::Stepper`] takes
//! a validated spec to its state at t = 0, and [`crate::run`] executes whole runs.
//!
//! ```text
//! Simulation { pipe, flow_speed, formulation, dt, n_steps, integrator, iterations,
//!              corrector, control, start, base_acceleration, record, limits }
//! ```
//!
//! The spec has no defaults of its own: the Python layer (`pipeflow.Simulation`) is the
//! one home of the defaults and their documentation. Two conveniences for Rust users
//! and tests: [`Simulation::accurate`], pipeflow's default scheme (`scheme="accurate"`,
//! the numbers of `pipeflow.Simulation`'s defaults, checked field by field by the Python
//! tests), and [`Simulation::paper`], the paper's settings. The options are enums
//! rather than more positional fields: the [`Integrator`], the [`Corrector`], the
//! [`FlowSpeed`] (a constant, or samples of v(t)), the control law ([`ControlLaw`]) and
//! the resource [`Limits`].
//!
//! The initial state ([`Start`]) is either the non-linear static shape at v = 0 under the
//! transverse tip dead force that gives the requested tip w
//! ([`crate::statics::deflection_with_tip_w`]), or a given displacement; the pipe starts
//! at rest with D̈⁰ from (1) with the flow on.

use crate::control::design::reference_gain;
use crate::control::law::{ControlLaw, ControlSpec, Weighting};
use crate::control::sensors::Feedback;
use crate::error::{shown, Error, Result};
use crate::model::assembly::{Formulation, Model};
use crate::model::params::Pipe;
pub use crate::numerics::corrector::Corrector;
pub use crate::numerics::cpu::Cpu;
pub use crate::numerics::newmark::Integrator;
use crate::numerics::newmark::{GeneralizedAlpha, NewmarkParams};
use crate::statics::deflection_with_tip_w;

/// The largest number of steps a run accepts (N ≤ 2⁵³, exact in f64: t = k Δt).
pub const MAX_STEPS: usize = 1 << 53;

/// The flow speed of a run.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[non_exhaustive]
pub enum FlowSpeed {
    /// A steady flow speed v [m/s], v ≥ 0.
    Constant(f64),
    /// An unsteady flow speed sampled at the step levels, v_k = v(k Δt) [m/s] ≥ 0,
    /// k = 0 … N (N + 1 samples). Step k → k+1 uses v_{k+1} and v̇_{k+1} (the equation of
    /// motion (1) is enforced at t_{k+1}, as the base acceleration); v̇_k is obtained from
    /// the samples by second-order finite differences ([`FlowSpeed::at`]).
    Sampled(Vec<f64>),
}

impl FlowSpeed {
    /// The speed at t = 0 [m/s].
    pub fn initial(&self) -> f64 {
        match self {
            FlowSpeed::Constant(v) => *v,
            FlowSpeed::Sampled(v) => v[0],
        }
    }
    /// (v_k, v̇_k) at level k for a step Δt = `dt`: v̇ = 0 for a constant speed; for
    /// samples the central difference (v_{k+1} − v_{k−1})/(2Δt) inside and the
    /// one-sided second-order differences (∓3v_k ± 4v_{k±1} ∓ v_{k±2})/(2Δt) at the ends
    /// (as `numpy.gradient(v, dt, edge_order=2)`; first order with only two samples).
    pub fn at(&self, k: usize, dt: f64) -> (f64, f64) {
        match self {
            FlowSpeed::Constant(v) => (*v, 0.0),
            FlowSpeed::Sampled(v) => {
                let n = v.len();
                let vdot = if n < 3 {
                    (v[n - 1] - v[0]) / dt
                } else if k == 0 {
                    (-3.0 * v[0] + 4.0 * v[1] - v[2]) / (2.0 * dt)
                } else if k == n - 1 {
                    (3.0 * v[n - 1] - 4.0 * v[n - 2] + v[n - 3]) / (2.0 * dt)
                } else {
                    (v[k + 1] - v[k - 1]) / (2.0 * dt)
                };
                (v[k], vdot)
            }
        }
    }
    /// Whether the speed changes in time.
    pub fn is_unsteady(&self) -> bool {
        matches!(self, FlowSpeed::Sampled(_))
    }
}

/// The initial state of a run (at rest; D̈⁰ from (1)).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Start {
    /// The non-linear static shape at v = 0 under a transverse tip dead force giving this
    /// tip w \[m\] (0: straight), |w| < L.
    StaticTip(f64),
    /// Global (u, w, θ) of nodes 1 … n (3n values, root excluded).
    Displacement(Vec<f64>),
}

/// Control of a run: actuator positions and the law's weights (paper §3, (15), (21)).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Control {
    /// Actuator positions x/L, each in (0, 1] on a mesh node, distinct.
    pub actuators: Vec<f64>,
    /// Q*/W ≥ 0.
    pub q_over_w: f64,
    /// W > 0.
    pub w: f64,
    /// Switch-on time \[s\] ≥ 0.
    pub t_on: f64,
    /// Saturation |F| ≤ max_moment [N·m] > 0, if any.
    pub max_moment: Option<f64>,
    /// The feedback law.
    pub law: ControlLaw,
    /// How the state weight of (15) is built.
    pub weighting: Weighting,
    /// Sensors and gain of the explicit laws (`Gain`, `External`; see [`crate::control::sensors`]).
    pub feedback: Feedback,
    /// First-order actuator lag τ \[s\] > 0 of the explicit laws, if any.
    pub lag: Option<f64>,
}

impl Control {
    /// The paper's law (21) at `actuators` (x/L) with Q*/W = `q_over_w` and W = `w`:
    /// instantaneous, nodal weighting (15), on from t = 0, unsaturated, no lag.
    pub fn instantaneous(actuators: Vec<f64>, q_over_w: f64, w: f64) -> Self {
        Control {
            actuators,
            q_over_w,
            w,
            t_on: 0.0,
            max_moment: None,
            law: ControlLaw::Instantaneous,
            weighting: Weighting::Nodal,
            feedback: Default::default(),
            lag: None,
        }
    }

    /// Checks what does not depend on the mesh (positions in (0, 1], distinct; weights;
    /// the explicit-law options only with an explicit law, the lag > 0).
    pub fn check(&self) -> Result<()> {
        ControlSpec::check_values(
            &self.actuators,
            self.q_over_w,
            self.w,
            self.t_on,
            self.max_moment,
        )?;
        if let Some(tau) = self.lag {
            if !(tau.is_finite() && tau > 0.0) {
                return Err(Error::invalid(
                    "lag",
                    tau,
                    "a finite time constant > 0 s, or None",
                ));
            }
        }
        self.feedback.check_values()?;
        self.check_gain_shapes()?;
        if self.law == ControlLaw::Gain && self.feedback.gain.is_none() {
            return Err(Error::invalid(
                "gain",
                "None",
                "an (r, m) array with law=\"gain\" (one row per actuator, one column per measured value)",
            ));
        }
        if !self.law.is_explicit() {
            let fb = &self.feedback;
            let extra = [
                ("gain", fb.gain.is_some()),
                ("estimator", fb.estimator.is_some()),
                ("lag", self.lag.is_some()),
                ("noise", fb.noise.iter().any(|x| *x != 0.0)),
                ("delay", fb.delay != 0),
            ];
            if let Some((name, _)) = extra.iter().find(|(_, on)| *on) {
                return Err(Error::invalid(
                    name,
                    "a value",
                    format!(
                        "None (or 0) with law={:?}: sensors, gains and actuator lag belong to the explicit laws \"gain\" and \"external\"",
                        self.law.name()
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The mesh-independent part of the shape checks of `gain` and `estimator`: a gain
    /// has one row per actuator, and each matrix has at least one column (one per
    /// measured value) and holds rows × cols values (the full (r, m) and (n_z, m) checks
    /// need the mesh: [`Control::check_feedback`]).
    fn check_gain_shapes(&self) -> Result<()> {
        let r = self.actuators.len();
        let fb = &self.feedback;
        for (name, g, rows) in [
            ("gain", &fb.gain, Some(r)),
            ("estimator", &fb.estimator, None),
        ] {
            let Some(g) = g else { continue };
            let rows_ok = rows.map_or(g.rows >= 1, |r| g.rows == r);
            if !rows_ok || g.cols == 0 || g.values.len() != g.rows * g.cols {
                let what = match rows {
                    Some(r) => format!(
                        "an array of shape ({r}, m), m >= 1: one row per actuator ({r} given), one column per measured value"
                    ),
                    None => "an array of shape (n_z, m), n_z >= 1, m >= 1: one row per state of the integrator's map, one column per output".into(),
                };
                return Err(Error::invalid(
                    name,
                    format!("an array of shape ({}, {})", g.rows, g.cols),
                    what,
                ));
            }
        }
        Ok(())
    }

    /// Checks the explicit law's sensors and gain on a mesh of `n_elements` with the
    /// state that `integrator` carries.
    pub fn check_feedback(&self, n_elements: usize, integrator: Integrator) -> Result<()> {
        if !self.law.is_explicit() {
            return Ok(());
        }
        let carries_f = integrator.alphas().1 != 0.0;
        self.feedback.check(
            n_elements,
            self.actuators.len(),
            carries_f,
            self.law == ControlLaw::Gain,
        )
    }
    /// The spec on the mesh of `pipe` at Δt (each position must fall on a node; for the
    /// reference weighting, on a node of the reference mesh, which the mesh must refine).
    pub fn resolve(&self, pipe: &Pipe, dt: f64) -> Result<ControlSpec> {
        if self.weighting == Weighting::Reference {
            let n_ref = Weighting::N_REF as usize;
            if pipe.n_elements % n_ref != 0 {
                return Err(Error::invalid(
                    "n_elements",
                    pipe.n_elements,
                    format!("a multiple of {n_ref} with weighting=\"reference\" (its gain lives on the {n_ref}-element mesh)"),
                ));
            }
            ControlSpec::new(&self.actuators, n_ref, 1.0, 1.0, 0.0, None, self.law)?;
        }
        let mut spec = ControlSpec::new(
            &self.actuators,
            pipe.n_elements,
            self.q_over_w,
            self.w,
            self.t_on,
            self.max_moment,
            self.law,
        )?
        .weighted(self.weighting, pipe.length, pipe.n_elements, dt);
        spec.feedback = self.feedback.clone();
        spec.lag = self.lag;
        Ok(spec)
    }

    /// [`Control::resolve`], with the reference gain computed for the run's flow speed,
    /// formulation and integrator.
    pub fn resolve_for(
        &self,
        pipe: &Pipe,
        flow_speed: f64,
        formulation: Formulation,
        integrator: Integrator,
        dt: f64,
    ) -> Result<ControlSpec> {
        let mut spec = self.resolve(pipe, dt)?;
        if self.weighting == Weighting::Reference {
            spec.set_reference_gain(reference_gain(
                pipe,
                flow_speed,
                formulation,
                integrator,
                &spec,
            )?);
        }
        Ok(spec)
    }
}

/// Declares [`Record`] from the list of its channels: one `bool` field per channel, named
/// as Python spells it, and `NAMES`, `parse`, `all` and `names` from the same list.
macro_rules! record_channels {
    ($( $(#[$doc:meta])* $channel:ident ),+ $(,)?) => {
        /// Which outputs a run records, and how often.
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        #[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
        pub struct Record {
            $( $(#[$doc])* pub $channel: bool, )+
            /// Keep every `every`-th sample (k = 0, every, 2·every, … ≤ N); ≥ 1.
            pub every: usize,
        }

        impl Record {
            /// The channel names, as the Python layer spells them.
            pub const NAMES: [&'static str; [$(stringify!($channel)),+].len()] =
                [$(stringify!($channel)),+];

            /// The record of every channel (`on`) or of none, every `every` steps.
            fn uniform(on: bool, every: usize) -> Self {
                Record { $( $channel: on, )+ every }
            }
            /// The flag of the channel `name`, if it is one.
            fn flag_mut(&mut self, name: &str) -> Option<&mut bool> {
                match name {
                    $( stringify!($channel) => Some(&mut self.$channel), )+
                    _ => None,
                }
            }
            /// The flags, in the order of [`Record::NAMES`].
            fn flags(&self) -> [bool; Self::NAMES.len()] {
                [$( self.$channel ),+]
            }
        }
    };
}

record_channels! {
    /// (u, w, θ) of every node.
    displacement,
    /// Their rates.
    velocity,
    /// Their accelerations.
    acceleration,
    /// EI × deformational curvature at every node.
    bending_moment,
    /// The control moments F.
    control_input,
    /// (u, w, θ) of the free end.
    tip,
}

impl Record {
    /// A record of the named channels every `every` steps.
    pub fn parse<S: AsRef<str>>(names: &[S], every: usize) -> Result<Self> {
        let mut r = Record::uniform(false, every);
        for n in names {
            match r.flag_mut(n.as_ref()) {
                Some(flag) => *flag = true,
                None => {
                    return Err(Error::invalid(
                        "record",
                        format!("{:?}", n.as_ref()),
                        format!("channel names among {:?}", Self::NAMES),
                    ))
                }
            }
        }
        if every == 0 {
            return Err(Error::invalid("every", every, "an integer >= 1"));
        }
        Ok(r)
    }
    /// Every channel, every step.
    pub fn all() -> Self {
        Record::uniform(true, 1)
    }
    /// The recorded channel names.
    pub fn names(&self) -> Vec<&'static str> {
        Self::NAMES
            .iter()
            .zip(self.flags())
            .filter_map(|(n, f)| f.then_some(*n))
            .collect()
    }
    /// Number of samples kept of a run of `n_steps` steps (t = 0 included).
    pub fn n_samples(&self, n_steps: usize) -> usize {
        n_steps / self.every + 1
    }
    /// f64 values stored per sample for `n_nodes` nodes (root included) and `r` actuators
    /// (t and the cost are always kept).
    pub fn values_per_sample(&self, n_nodes: usize, r: usize) -> usize {
        let field = 3 * n_nodes;
        2 + field
            * (self.displacement as usize + self.velocity as usize + self.acceleration as usize)
            + n_nodes * self.bending_moment as usize
            + r * self.control_input as usize
            + 3 * self.tip as usize
    }
}

/// Resource limits of a run, checked by [`Simulation::validate`] before anything is
/// allocated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Limits {
    /// The largest record a run may allocate \[bytes\].
    pub max_record_bytes: usize,
}

/// Everything one run needs. Built field by field (no defaults here: see the module docs).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Simulation {
    /// The pipe.
    pub pipe: Pipe,
    /// The flow speed.
    pub flow_speed: FlowSpeed,
    /// Fluid-term formulation under large rotation.
    pub formulation: Formulation,
    /// Time step Δt \[s\].
    pub dt: f64,
    /// Number of steps N.
    pub n_steps: usize,
    /// Time integrator.
    pub integrator: Integrator,
    /// Maximum corrector passes per step (0: the paper's one solve per step).
    pub iterations: usize,
    /// The corrector of those passes.
    pub corrector: Corrector,
    /// Control, if any.
    pub control: Option<Control>,
    /// Initial state.
    pub start: Start,
    /// Base acceleration a_g at t_0 … t_N [m/s²] (N + 1 values), if any.
    pub base_acceleration: Option<Vec<f64>>,
    /// What is recorded.
    pub record: Record,
    /// Resource limits.
    pub limits: Limits,
    /// The CPU code path of the step (the same numbers on every path).
    pub cpu: Cpu,
}

/// N = round(duration/Δt), the one step-count rule: an error unless duration/Δt is within
/// 1e-9·N of an integer, with 0 < Δt ≤ duration and N ≤ [`MAX_STEPS`].
pub fn n_steps_for(duration: f64, dt: f64) -> Result<usize> {
    if !(duration.is_finite() && duration > 0.0) {
        return Err(Error::invalid("duration", duration, "a finite time > 0 s"));
    }
    if !(dt.is_finite() && dt > 0.0) {
        return Err(Error::invalid("dt", dt, "a finite time step > 0 s"));
    }
    if dt > duration {
        return Err(Error::invalid(
            "dt",
            dt,
            format!("0 < dt <= duration = {duration} s"),
        ));
    }
    let ratio = duration / dt;
    if !(ratio.is_finite() && ratio <= MAX_STEPS as f64) {
        return Err(Error::invalid(
            "dt",
            dt,
            format!("a time step giving at most {MAX_STEPS} steps over duration = {duration} s"),
        ));
    }
    let n = ratio.round();
    if (ratio - n).abs() > 1e-9 * n || n < 1.0 {
        return Err(Error::invalid(
            "duration",
            duration,
            format!("an integer multiple of dt = {dt} s (duration/dt = {ratio})"),
        ));
    }
    Ok(n as usize)
}

impl Simulation {
    /// pipeflow's default scheme, `scheme="accurate"` of `pipeflow.Simulation` with its
    /// other defaults: the consistent formulation, generalized-α with ρ∞ = 0.9 (Chung &
    /// Hulbert 1993), at most 4 Newton corrector passes per step, Δt = 1 ms, no control,
    /// the static start with tip w = 0.05 m, everything recorded, a 4 GiB record limit.
    /// The numbers are those of the Python layer, the one home of the defaults
    /// (`python/pipeflow/simulation.py`); a test there compares the two field by field.
    ///
    /// ```
    /// use pipe_core::{Pipe, Simulation};
    /// let sim = Simulation::accurate(Pipe::lin_tsai_1997(), 22.0, 20);
    /// sim.validate().unwrap();
    /// let out = sim.run().expect("a finite run");
    /// assert_eq!(out.stats.steps, 20);
    /// ```
    pub fn accurate(pipe: Pipe, flow_speed: f64, n_steps: usize) -> Self {
        // ρ∞ = 0.9 lies in [0, 1], where GeneralizedAlpha::new cannot fail
        let alpha =
            GeneralizedAlpha::new(0.9).unwrap_or_else(|_| unreachable!("ρ∞ = 0.9 is in [0, 1]"));
        Simulation {
            formulation: Formulation::Consistent,
            integrator: Integrator::GeneralizedAlpha(alpha),
            iterations: 4,
            corrector: Corrector::Newton,
            ..Simulation::paper(pipe, flow_speed, n_steps)
        }
    }

    /// The paper's settings (§4): formulation "paper", Δt = 1 ms, Newmark (1/4, 1/2), one
    /// solve per step, no control, the static start with tip w = 0.05 m, everything
    /// recorded, a 4 GiB record limit. A convenience for Rust users and tests.
    pub fn paper(pipe: Pipe, flow_speed: f64, n_steps: usize) -> Self {
        Simulation {
            pipe,
            flow_speed: FlowSpeed::Constant(flow_speed),
            formulation: Formulation::Paper,
            dt: 1e-3,
            n_steps,
            integrator: Integrator::Newmark(NewmarkParams::AVERAGE_ACCELERATION),
            iterations: 0,
            corrector: Corrector::FixedPoint,
            control: None,
            start: Start::StaticTip(0.05),
            base_acceleration: None,
            record: Record::all(),
            limits: Limits {
                max_record_bytes: 1 << 32,
            },
            cpu: Cpu::Auto,
        }
    }

    /// The only validator of a run: every field, and the fields together (actuators on
    /// the mesh, the base record's length, the start shape's size, the record's size).
    pub fn validate(&self) -> Result<()> {
        self.pipe.validate()?;
        match &self.flow_speed {
            FlowSpeed::Constant(v) => self.pipe.check_flow_speed(*v)?,
            FlowSpeed::Sampled(v) => {
                if v.len() != self.n_steps + 1 {
                    return Err(Error::DimensionMismatch {
                        name: "flow_speed",
                        expected: self.n_steps + 1,
                        found: v.len(),
                    });
                }
                for &x in v {
                    self.pipe.check_flow_speed(x)?;
                }
            }
        }
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(Error::invalid("dt", self.dt, "a finite time step > 0 s"));
        }
        if self.n_steps < 1 || self.n_steps > MAX_STEPS {
            return Err(Error::invalid(
                "n_steps",
                self.n_steps,
                format!("an integer in [1, {MAX_STEPS}]"),
            ));
        }
        self.integrator.coeffs(self.dt)?;
        if let Some(c) = &self.control {
            c.check()?;
            c.resolve(&self.pipe, self.dt)?;
            c.check_feedback(self.pipe.n_elements, self.integrator)?;
        }
        let n_dof = self.pipe.n_dof();
        match &self.start {
            Start::StaticTip(w) => {
                if !(w.is_finite() && w.abs() < self.pipe.length) {
                    return Err(Error::invalid(
                        "initial_tip_displacement",
                        w,
                        format!(
                            "a finite tip displacement with |w| < L = {} m",
                            self.pipe.length
                        ),
                    ));
                }
            }
            Start::Displacement(d) => {
                if d.len() != n_dof {
                    return Err(Error::DimensionMismatch {
                        name: "initial_displacement",
                        expected: n_dof,
                        found: d.len(),
                    });
                }
                if let Some(x) = d.iter().find(|x| !x.is_finite()) {
                    return Err(Error::invalid("initial_displacement", x, "finite values"));
                }
            }
        }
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
        if self.record.every == 0 {
            return Err(Error::invalid("every", 0, "an integer >= 1"));
        }
        let bytes = self.record_bytes();
        if bytes > self.limits.max_record_bytes as f64 {
            let samples = self.record.n_samples(self.n_steps);
            return Err(Error::invalid(
                "duration",
                self.dt * self.n_steps as f64,
                format!(
                    "a run whose record fits in `max_record_bytes` = {:.4e} bytes: at dt = {} s and \
                     n_elements = {} its {samples} samples of {:?} would take {bytes:.4e} bytes; shorten the \
                     run, raise dt, record fewer channels (`record`), keep every k-th sample (`every`) or \
                     raise `max_record_bytes`",
                    self.limits.max_record_bytes as f64,
                    shown(self.dt),
                    self.pipe.n_elements,
                    self.record.names()
                ),
            ));
        }
        Ok(())
    }

    /// Bytes the record of this run allocates (as f64, to stay exact for huge requests).
    pub fn record_bytes(&self) -> f64 {
        self.samples_bytes(self.record.n_samples(self.n_steps))
    }

    /// Bytes `n_samples` samples of this run's channels take (as f64, to stay exact for
    /// huge requests).
    pub fn samples_bytes(&self, n_samples: usize) -> f64 {
        let r = self.control.as_ref().map_or(0, |c| c.actuators.len());
        let per = self.record.values_per_sample(self.pipe.n_elements + 1, r);
        8.0 * per as f64 * n_samples as f64
    }

    /// Checks that a record of `n_samples` samples of this run's channels (a stepper's
    /// `run(n)`, one sample per step) fits in `max_record_bytes`, before anything is
    /// allocated: an error names the argument `name` that asked for them.
    pub fn check_samples(&self, name: &'static str, n_samples: usize) -> Result<()> {
        let bytes = self.samples_bytes(n_samples);
        let max = self.limits.max_record_bytes as f64;
        if bytes > max {
            let per = self.samples_bytes(1).max(1.0);
            return Err(Error::invalid(
                name,
                n_samples,
                format!(
                    "at most {} steps at a time: their samples of {:?} would take {bytes:.4e} bytes, more than \
                     `max_record_bytes` = {max:.4e} bytes; run fewer steps per call, record fewer channels \
                     (`record`) or raise `max_record_bytes`",
                    (max / per).floor(),
                    self.record.names()
                ),
            ));
        }
        Ok(())
    }

    /// The initial displacement and the tip force of the static start \[N\] (0 for a
    /// given displacement).
    pub fn initial_state(&self) -> Result<(f64, Vec<f64>)> {
        match &self.start {
            Start::StaticTip(w) => deflection_with_tip_w(&self.pipe, *w),
            Start::Displacement(d) => Ok((0.0, d.clone())),
        }
    }

    /// The model at the flow speed of t = 0 (with μf v̇(0) for an unsteady flow).
    pub fn model(&self) -> Model {
        let (v, vdot) = self.flow_speed.at(0, self.dt);
        let mut section = self.pipe.section(v);
        section.extras.mu_f_vdot = self.pipe.mu_f() * vdot;
        Model::new(section, self.formulation)
    }

    /// a_g at the end of step `k` (1-based) [m/s²].
    #[inline]
    pub fn base_acceleration_at(&self, k: usize) -> f64 {
        self.base_acceleration.as_ref().map_or(0.0, |b| b[k])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::monitor::Monitor;

    fn sim(n_steps: usize) -> Simulation {
        Simulation::paper(Pipe::lin_tsai_1997(), 22.0, n_steps)
    }

    #[test]
    fn a_gain_has_one_row_per_actuator_and_a_column_at_least() {
        use crate::control::sensors::Gain;
        let gain = |rows: usize, cols: usize| {
            let mut c = Control::instantaneous(vec![0.8], 1.0, 1.0);
            c.law = ControlLaw::Gain;
            c.feedback.gain = Some(Gain {
                rows,
                cols,
                values: vec![0.0; rows * cols],
            });
            c.check()
        };
        assert!(gain(1, 1).is_ok());
        for (rows, cols) in [(0, 64), (1, 0), (2, 1)] {
            match gain(rows, cols) {
                Err(Error::InvalidParameter { name: "gain", .. }) => {}
                other => panic!("({rows}, {cols}): {other:?}"),
            }
        }
    }

    #[test]
    fn samples_beyond_max_record_bytes_are_refused_naming_the_argument() {
        let s = sim(10);
        let per = s.samples_bytes(1);
        let fit = (s.limits.max_record_bytes as f64 / per) as usize;
        assert!(s.check_samples("n_steps", fit).is_ok());
        match s.check_samples("n_steps", fit + 1) {
            Err(Error::InvalidParameter {
                name: "n_steps",
                expected,
                ..
            }) => {
                assert!(expected.contains("max_record_bytes"), "{expected}")
            }
            other => panic!("{other:?}"),
        }
        assert!(s.check_samples("n_steps", usize::MAX).is_err());
    }

    #[test]
    fn step_count_rule() {
        assert_eq!(n_steps_for(0.9, 1e-3).unwrap(), 900);
        assert!(n_steps_for(0.1, 0.03).is_err());
        assert!(n_steps_for(1.0, 1e-310).is_err());
        assert!(n_steps_for(1e-3, 1e-27).is_err());
        assert!(n_steps_for(f64::NAN, 1e-3).is_err());
    }

    #[test]
    fn decimated_record_keeps_every_kth_sample_and_the_full_rate_cost() {
        let mut full = sim(100);
        full.control = Some(Control::instantaneous(vec![0.5], 6.0, 1.0));
        let mut thin = full.clone();
        thin.record = Record::parse(&["tip"], 10).unwrap();
        let a = full.run().unwrap();
        let b = thin.run().unwrap();
        assert_eq!(b.trajectory.len(), 11);
        assert_eq!(a.cost, b.cost);
        let (ta, tb) = (a.trajectory.tip.unwrap(), b.trajectory.tip.unwrap());
        let da = a.trajectory.d.unwrap();
        let n_nodes = full.pipe.n_elements + 1;
        for (i, k) in (0..=100).step_by(10).enumerate() {
            assert_eq!(tb[3 * i + 1], ta[3 * k + 1]);
            // the tip channel is the last node of the displacement field
            assert_eq!(tb[3 * i + 1], da[(k * n_nodes + n_nodes - 1) * 3 + 1]);
        }
        assert!(b.trajectory.d.is_none());
    }

    #[test]
    fn huge_records_are_refused_before_allocation() {
        let s = sim(1_000_000_000);
        let e = s.validate().unwrap_err();
        assert!(matches!(
            e,
            Error::InvalidParameter {
                name: "duration",
                ..
            }
        ));
        assert!(e.to_string().contains("n_elements") && e.to_string().contains("dt ="));
    }

    #[test]
    fn divergence_returns_the_partial_record() {
        let mut s = Simulation::paper(Pipe::lin_tsai_1997(), 60.0, 100);
        s.dt = 0.05;
        let f = s.run().unwrap_err();
        assert!(matches!(f.error, Error::Divergence { .. }));
        let p = f.partial.unwrap();
        let t = &p.trajectory.t;
        assert!(t.len() >= 2 && t.len() < 101);
        assert!(p.trajectory.d.unwrap().iter().all(|x| x.is_finite()));
    }

    #[test]
    fn cancelled_run_stops_with_interrupted() {
        let m = Monitor::new();
        m.cancel();
        let f = sim(1000).run_monitored(&m).unwrap_err();
        assert!(matches!(f.error, Error::Interrupted { step: 63, .. }));
    }
}

#[cfg(test)]
mod law_tests {
    use super::*;
    use crate::step::Stepper;

    /// The instantaneous law for generalized-α minimises J = Q* DᵀD + w FᵀF over F on the
    /// step's own equation: fit the quadratic J(F) from (r+1)(r+2)/2 = 6 evaluations of the
    /// step with prescribed moments (r = 2) and compare its minimiser with the law's F.
    #[test]
    fn generalized_alpha_law_minimises_the_cost_of_its_step() {
        for rho in [0.9, 0.5] {
            let mut sim = Simulation::paper(Pipe::lin_tsai_1997(), 22.0, 10);
            sim.integrator = Integrator::parse("generalized_alpha", 0.0, 0.0, rho).unwrap();
            sim.control = Some(Control::instantaneous(vec![0.3, 0.8], 6.0, 2.5));
            let mut s = Stepper::new(&sim).unwrap();
            for _ in 0..5 {
                s.step(0.0).unwrap(); // a state with F^n ≠ 0 (the history carries α_f H F^n)
            }
            let spec = sim
                .control
                .as_ref()
                .unwrap()
                .resolve(&sim.pipe, sim.dt)
                .unwrap();
            let cost = |f: &[f64]| {
                let mut t = s.clone();
                t.step_with(0.0, Some(f)).unwrap();
                spec.cost(t.displacement(), f)
            };
            let mut law = s.clone();
            law.step(0.0).unwrap();
            let f_law = law.control_input().to_vec();
            // J(F) = c0 + g·F + ½ FᵀAF from 6 points around F = 0 (exact: the step is linear in F)
            // J is exactly quadratic in F: a large h only reduces round-off
            let h = 0.1;
            let j0 = cost(&[0.0, 0.0]);
            let (jp0, jm0) = (cost(&[h, 0.0]), cost(&[-h, 0.0]));
            let (j0p, j0m) = (cost(&[0.0, h]), cost(&[0.0, -h]));
            let jpp = cost(&[h, h]);
            let g = [(jp0 - jm0) / (2.0 * h), (j0p - j0m) / (2.0 * h)];
            let a11 = (jp0 - 2.0 * j0 + jm0) / (h * h);
            let a22 = (j0p - 2.0 * j0 + j0m) / (h * h);
            let a12 = (jpp - jp0 - j0p + j0) / (h * h);
            let det = a11 * a22 - a12 * a12;
            let f_min = [
                -(a22 * g[0] - a12 * g[1]) / det,
                -(-a12 * g[0] + a11 * g[1]) / det,
            ];
            for i in 0..2 {
                let rel = (f_min[i] - f_law[i]).abs() / f_law[i].abs().max(1e-300);
                assert!(
                    rel <= 1e-9,
                    "ρ∞ = {rho}: F_min {f_min:?} vs law {f_law:?} ({rel:e})"
                );
            }
        }
    }
}
