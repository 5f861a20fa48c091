//! Outputs, sensors and the explicit feedback laws (beyond the paper's full-state law (21)).
//!
//! An **output** is a linear function of the displacements on the straight pipe, and a
//! measured quantity of the non-linear model:
//! ```text
//! w@x, θ@x   the global w or θ of the node at x/L (tip_w = w@1, tip_theta = θ@1)
//! moment@x   EI w_def''(x), from the element's Hermite curvature (A5) of its
//!            deformational displacements d_def = T_j D_j − d_rigid(θ_j); at an interior
//!            node the mean of the two elements (as the recorded bending moment)
//! ```
//! On the straight pipe the output map is y = C_D D (C_D from [`output_rows`]).
//!
//! A **sensor** samples its outputs (or the integrator's state, [`Sensing::State`]) at
//! every time level t_k, adds seeded Gaussian noise ε_k ~ N(0, σ²) and delivers the
//! sample d steps later: ỹ_k = y_{k−d} + ε_{k−d} (zero before the first sample arrives).
//!
//! The **explicit laws** ([`crate::control::law::ControlLaw::Gain`] and
//! [`crate::control::law::ControlLaw::External`]) command u_k over the step from t_k to
//! t_{k+1}: u_k = −K ỹ_k (gain), or a moment given by the caller each step (external). The
//! actuator saturates the command, |u| ≤ max_moment, and, with a lag τ, follows it as the
//! zero-order-hold solution of τ Ḟ + F = u: F^{k+1} = e^{−Δt/τ} F^k + (1 − e^{−Δt/τ}) u_k
//! (F^{k+1} = u_k without lag). F^{k+1} is the moment of the new time level in the load
//! (12): Newmark's step solves K̂ D^{k+1} = R̂ + H F^{k+1}; generalized-α's applies the
//! two-level load (1 − α_f) H F^{k+1} + α_f H F^k. F^{k+1} is what is recorded and costed.

use crate::error::{Error, Result};
use crate::model::assembly::Model;
use crate::model::element;

/// What an output measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Quantity {
    /// Transverse displacement w \[m\].
    W,
    /// Rotation θ \[rad\].
    Theta,
    /// Bending moment EI w_def'' [N·m].
    Moment,
}

/// One output: a quantity at a section x/L.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Output {
    /// The quantity.
    pub quantity: Quantity,
    /// The section x/L ∈ [0, 1] (w and θ: on a mesh node, x/L > 0).
    pub x: f64,
}

impl Output {
    /// The accepted spellings.
    pub const FORMS: &'static str =
        "\"tip_w\", \"tip_theta\", \"w@X\", \"theta@X\" or \"moment@X\" with X = x/L in [0, 1] (w, θ: on a node, > 0)";

    /// Parses `"tip_w"`, `"tip_theta"`, `"w@0.5"`, `"theta@0.5"`, `"moment@0.25"`.
    pub fn parse(s: &str) -> Result<Self> {
        let bad = || Error::invalid("outputs", format!("{s:?}"), Self::FORMS);
        let (quantity, x) = match s {
            "tip_w" => (Quantity::W, 1.0),
            "tip_theta" => (Quantity::Theta, 1.0),
            _ => {
                let (q, x) = s.split_once('@').ok_or_else(bad)?;
                let q = match q {
                    "w" => Quantity::W,
                    "theta" => Quantity::Theta,
                    "moment" => Quantity::Moment,
                    _ => return Err(bad()),
                };
                (q, x.trim().parse::<f64>().map_err(|_| bad())?)
            }
        };
        if !(x.is_finite() && (0.0..=1.0).contains(&x))
            || (quantity != Quantity::Moment && x == 0.0)
        {
            return Err(bad());
        }
        Ok(Output { quantity, x })
    }

    /// The canonical name (`tip_w`, `w@0.5`, …).
    pub fn name(&self) -> String {
        match (self.quantity, self.x == 1.0) {
            (Quantity::W, true) => "tip_w".into(),
            (Quantity::Theta, true) => "tip_theta".into(),
            (Quantity::W, false) => format!("w@{}", self.x),
            (Quantity::Theta, false) => format!("theta@{}", self.x),
            (Quantity::Moment, _) => format!("moment@{}", self.x),
        }
    }

    /// The SI unit.
    pub fn unit(&self) -> &'static str {
        match self.quantity {
            Quantity::W => "m",
            Quantity::Theta => "rad",
            Quantity::Moment => "N·m",
        }
    }

    /// The node (1 … n) of a w or θ output on an `n_elements` mesh.
    fn node(&self, n_elements: usize) -> Result<usize> {
        let s = self.x * n_elements as f64;
        let k = s.round();
        if (s - k).abs() > 1e-9 || k < 1.0 {
            return Err(Error::invalid(
                "outputs",
                format!("{:?}", self.name()),
                format!(
                    "w and θ outputs on a node of the {n_elements}-element mesh (x/L a multiple of {})",
                    1.0 / n_elements as f64
                ),
            ));
        }
        Ok(k as usize)
    }

    /// Checks the output on a mesh.
    pub fn check(&self, n_elements: usize) -> Result<()> {
        if self.quantity != Quantity::Moment {
            self.node(n_elements)?;
        }
        Ok(())
    }

    /// The elements and local positions ξ whose curvature (averaged) gives the moment.
    fn moment_points(&self, n: usize) -> Vec<(usize, f64)> {
        let s = self.x * n as f64;
        let k = s.round();
        if (s - k).abs() <= 1e-9 {
            let k = k as usize;
            match k {
                0 => vec![(0, 0.0)],
                _ if k == n => vec![(n - 1, 1.0)],
                _ => vec![(k - 1, 1.0), (k, 0.0)],
            }
        } else {
            let j = (s.floor() as usize).min(n - 1);
            vec![(j, s - j as f64)]
        }
    }

    /// The output of the non-linear model at displacements `d` (global DOFs of nodes 1 … n).
    pub fn measure(&self, model: &Model, d: &[f64]) -> f64 {
        let n = model.n_elements();
        match self.quantity {
            Quantity::W => d[3 * self.node(n).unwrap_or(n) - 2],
            Quantity::Theta => d[3 * self.node(n).unwrap_or(n) - 1],
            Quantity::Moment => {
                let pts = self.moment_points(n);
                let ei = model.section.ei;
                pts.iter()
                    .map(|&(j, xi)| {
                        let a = model.chord_angle(d, j);
                        ei * element::curvature(model.l, xi, &model.deformation(d, j, a))
                    })
                    .sum::<f64>()
                    / pts.len() as f64
            }
        }
    }
}

/// The rows C_D (m × 3n, row-major) of the outputs on the straight pipe: y = C_D D.
pub fn output_rows(model: &Model, outputs: &[Output]) -> Result<Vec<f64>> {
    let n = model.n_elements();
    let n_dof = model.n_dof();
    let mut c = vec![0.0; outputs.len() * n_dof];
    for (i, o) in outputs.iter().enumerate() {
        o.check(n)?;
        let row = &mut c[i * n_dof..(i + 1) * n_dof];
        match o.quantity {
            Quantity::W => row[3 * o.node(n)? - 2] = 1.0,
            Quantity::Theta => row[3 * o.node(n)? - 1] = 1.0,
            Quantity::Moment => {
                let pts = o.moment_points(n);
                let w = model.section.ei / pts.len() as f64;
                for (j, xi) in pts {
                    for a in 0..6 {
                        let mut e = [0.0; 6];
                        e[a] = 1.0;
                        if let Some(g) = Model::dof(j, a) {
                            row[g] += w * element::curvature(model.l, xi, &e);
                        }
                    }
                }
            }
        }
    }
    Ok(c)
}

/// What a sensor samples.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Sensing {
    /// These outputs.
    Outputs(Vec<Output>),
    /// The integrator's state over the bending DOFs, (D, Ḋ, D̈) and, for generalized-α,
    /// the previous moments F and base acceleration a_g: the state of the exported
    /// discrete plant (`closed_loop::discrete_plant`), for full-state gains such as LQR.
    State,
}

/// A gain matrix K (rows × cols, row-major).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Gain {
    /// Rows (one per actuator).
    pub rows: usize,
    /// Columns (one per measured value).
    pub cols: usize,
    /// The entries, row-major.
    pub values: Vec<f64>,
}

/// The sensor and gain of an explicit law, as given (mesh-independent).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Feedback {
    /// The gain K (r × m) of `law = "gain"`; `None` otherwise.
    pub gain: Option<Gain>,
    /// What is measured.
    pub sensing: Sensing,
    /// Noise standard deviations σ (one for every output, or one each) [output units];
    /// empty: none.
    pub noise: Vec<f64>,
    /// Delay d of the measurements \[steps\].
    pub delay: usize,
    /// Seed of the noise.
    pub seed: u64,
    /// The gain L (n_z × m) of a steady-state Kalman filter in predictor form, if any:
    /// x̂_{k+1} = Φ x̂_k + Γ F^{k+1} + L (ỹ_k − C x̂_k) on the exported plant
    /// (`closed_loop::discrete_plant`), with the gain law u_k = −K x̂_k (K: r × n_z).
    pub estimator: Option<Gain>,
}

impl Default for Feedback {
    fn default() -> Self {
        Feedback {
            gain: None,
            estimator: None,
            sensing: Sensing::Outputs(vec![Output {
                quantity: Quantity::W,
                x: 1.0,
            }]),
            noise: vec![],
            delay: 0,
            seed: 0,
        }
    }
}

/// The largest sensor delay \[steps\].
pub const MAX_DELAY: usize = 100_000;

impl Feedback {
    /// The number of measured values m on a mesh of `n_elements` elements with `r`
    /// actuators (`carries_f`: generalized-α, whose state also holds F and a_g).
    pub fn n_measured(&self, n_elements: usize, r: usize, carries_f: bool) -> usize {
        match &self.sensing {
            Sensing::Outputs(o) => o.len(),
            Sensing::State => 6 * n_elements + if carries_f { r + 1 } else { 0 },
        }
    }
    /// What the columns of the gain are, in words, for the gain-shape error: the sensors,
    /// or the layout of the integrator's state (that of the Python
    /// `StateSpace.discretize(dt).states`).
    fn gain_columns(&self, n_elements: usize, r: usize, carries_f: bool) -> String {
        let n = 2 * n_elements;
        let state = format!(
            "state of the integrator z = (w, θ of nodes 1…{n_elements}: {n} values; their rates: {n}; \
             their accelerations: {n}{})",
            if carries_f {
                format!("; the previous moment of each of the {r} actuators; the previous base acceleration")
            } else {
                String::new()
            }
        );
        match (&self.sensing, self.estimator.is_some()) {
            (Sensing::State, _) => format!(
                "{state}, as pipeflow's StateSpace.discretize(dt).states lists it (pipeflow.gain_control maps a \
                 gain on the continuous plant's (D, Ḋ) to it)"
            ),
            (Sensing::Outputs(_), true) => format!("{state} (the estimator's state)"),
            (Sensing::Outputs(o), false) => format!("sensor ({} in `sensors`)", o.len()),
        }
    }

    /// Checks what does not depend on the mesh: at least one output, the noise finite
    /// ≥ 0, the delay ≤ [`MAX_DELAY`].
    pub fn check_values(&self) -> Result<()> {
        if matches!(&self.sensing, Sensing::Outputs(o) if o.is_empty()) {
            return Err(Error::invalid(
                "sensors",
                "[]",
                "at least one output, or \"state\"",
            ));
        }
        if let Some(x) = self.noise.iter().find(|x| !(x.is_finite() && **x >= 0.0)) {
            return Err(Error::invalid(
                "noise",
                x,
                "finite standard deviations >= 0",
            ));
        }
        if self.delay > MAX_DELAY {
            return Err(Error::invalid(
                "delay",
                self.delay,
                format!("an integer in [0, {MAX_DELAY}] steps"),
            ));
        }
        Ok(())
    }

    /// Checks the feedback on a mesh: [`Feedback::check_values`], then the outputs on
    /// nodes, the gain r × m and finite, and 1 or m noise values.
    pub fn check(
        &self,
        n_elements: usize,
        r: usize,
        carries_f: bool,
        has_gain: bool,
    ) -> Result<()> {
        self.check_values()?;
        if let Sensing::Outputs(o) = &self.sensing {
            for x in o {
                x.check(n_elements)?;
            }
        }
        let m = self.n_measured(n_elements, r, carries_f);
        // the gain acts on the estimate when there is an estimator
        let n_z = 6 * n_elements + if carries_f { r + 1 } else { 0 };
        if let Some(l) = &self.estimator {
            if self.sensing == Sensing::State {
                return Err(Error::invalid(
                    "estimator",
                    "an array",
                    "None with sensors=\"state\" (an estimator reconstructs the state from outputs)",
                ));
            }
            if self.delay != 0 {
                return Err(Error::invalid(
                    "delay",
                    self.delay,
                    "0 with an estimator (the filter is designed for undelayed measurements)",
                ));
            }
            if !has_gain {
                return Err(Error::invalid(
                    "estimator",
                    "an array",
                    "None unless law=\"gain\"",
                ));
            }
            if (l.rows, l.cols) != (n_z, m) || l.values.len() != n_z * m {
                return Err(Error::invalid(
                    "estimator",
                    format!("an array of shape ({}, {})", l.rows, l.cols),
                    format!("shape (n_z, m) = ({n_z}, {m}): one row per state of the integrator's map, one column per output"),
                ));
            }
            if let Some(x) = l.values.iter().find(|x| !x.is_finite()) {
                return Err(Error::invalid("estimator", x, "finite values"));
            }
        }
        let m = if self.estimator.is_some() { n_z } else { m };
        match (&self.gain, has_gain) {
            (Some(k), true) => {
                if (k.rows, k.cols) != (r, m) || k.values.len() != r * m {
                    return Err(Error::invalid(
                        "gain",
                        format!("an array of shape ({}, {})", k.rows, k.cols),
                        format!(
                            "shape (r, m) = ({r}, {m}): one row per actuator, one column per {}",
                            self.gain_columns(n_elements, r, carries_f)
                        ),
                    ));
                }
                if let Some(x) = k.values.iter().find(|x| !x.is_finite()) {
                    return Err(Error::invalid("gain", x, "finite values"));
                }
            }
            (None, true) => {
                return Err(Error::invalid(
                    "gain",
                    "None",
                    format!("an (r, m) = ({r}, {m}) array with law=\"gain\""),
                ))
            }
            (Some(_), false) => {
                return Err(Error::invalid(
                    "gain",
                    "an array",
                    "None unless law=\"gain\"",
                ))
            }
            (None, false) => {}
        }
        let m = self.n_measured(n_elements, r, carries_f);
        if !(self.noise.is_empty() || self.noise.len() == 1 || self.noise.len() == m) {
            return Err(Error::invalid(
                "noise",
                format!("{} values", self.noise.len()),
                format!("one standard deviation, or one per measured value ({m})"),
            ));
        }
        Ok(())
    }
}

/// SplitMix64 (Steele, Lea & Flood 2014): the noise generator, one u64 of state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// A uniform number in (0, 1).
    fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    /// A standard normal number (Box–Muller, one per call).
    pub fn normal(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

/// A running steady-state Kalman filter (predictor form) on the exported plant.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimator {
    /// States n_z and outputs m.
    pub n_z: usize,
    m: usize,
    r: usize,
    phi: Vec<f64>,
    gamma: Vec<f64>,
    c: Vec<f64>,
    l: Vec<f64>,
    /// x̂_k, the estimate of the current level from the measurements before it.
    pub xhat: Vec<f64>,
    next: Vec<f64>,
}

impl Estimator {
    /// A filter on the plant (Φ, Γ) (row-major n_z × n_z, n_z × r) with outputs C (m × n_z)
    /// and gain L (n_z × m), from x̂₀ = 0.
    pub fn new(phi: Vec<f64>, gamma: Vec<f64>, c: Vec<f64>, l: &Gain) -> Self {
        let n_z = l.rows;
        let m = l.cols;
        let r = gamma.len() / n_z;
        Estimator {
            n_z,
            m,
            r,
            phi,
            gamma,
            c,
            l: l.values.clone(),
            xhat: vec![0.0; n_z],
            next: vec![0.0; n_z],
        }
    }
    /// x̂_{k+1} = Φ x̂_k + Γ F + L (ỹ − C x̂_k) into the scratch (committed by [`Estimator::commit`]).
    pub fn predict(&mut self, y: &[f64], f: &[f64]) {
        let (n, m, r) = (self.n_z, self.m, self.r);
        let mut innov = [0.0; 64];
        let mut innov_v;
        let e: &mut [f64] = if m <= 64 {
            &mut innov[..m]
        } else {
            innov_v = vec![0.0; m];
            &mut innov_v
        };
        for i in 0..m {
            let mut acc = y[i];
            for j in 0..n {
                acc -= self.c[i * n + j] * self.xhat[j];
            }
            e[i] = acc;
        }
        for i in 0..n {
            let mut acc = 0.0;
            for j in 0..n {
                acc += self.phi[i * n + j] * self.xhat[j];
            }
            for j in 0..r {
                acc += self.gamma[i * r + j] * f[j];
            }
            for j in 0..m {
                acc += self.l[i * m + j] * e[j];
            }
            self.next[i] = acc;
        }
    }
    /// Makes the prediction the current estimate.
    pub fn commit(&mut self) {
        std::mem::swap(&mut self.xhat, &mut self.next);
    }
}

/// The running sensor: noise generator, delay line and the measurement available now.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorState {
    /// Values per sample m.
    pub m: usize,
    /// Noise σ per value (0: none).
    sigma: Vec<f64>,
    /// Delay d [steps].
    delay: usize,
    /// Ring buffer of the last d + 1 noisy samples.
    ring: Vec<f64>,
    /// Samples taken so far.
    pub count: u64,
    /// The generator.
    pub rng: SplitMix64,
    /// ỹ_k, the measurement available at the current time level.
    pub measured: Vec<f64>,
    /// The raw (noise-free, undelayed) sample of the current level.
    raw: Vec<f64>,
}

impl SensorState {
    /// A sensor of m values with the options of `fb`.
    pub fn new(fb: &Feedback, m: usize) -> Self {
        let sigma = match fb.noise.len() {
            0 => vec![0.0; m],
            1 => vec![fb.noise[0]; m],
            _ => fb.noise.clone(),
        };
        SensorState {
            m,
            sigma,
            delay: fb.delay,
            ring: vec![0.0; m * (fb.delay + 1)],
            count: 0,
            rng: SplitMix64(fb.seed),
            measured: vec![0.0; m],
            raw: vec![0.0; m],
        }
    }
    /// The buffer the caller fills with the raw sample of the current level.
    pub fn raw_mut(&mut self) -> &mut [f64] {
        &mut self.raw
    }
    /// Takes the raw sample: adds noise, stores it, and updates the measurement ỹ.
    pub fn take(&mut self) {
        let slots = self.delay + 1;
        let slot = (self.count % slots as u64) as usize;
        for i in 0..self.m {
            let e = if self.sigma[i] > 0.0 {
                self.sigma[i] * self.rng.normal()
            } else {
                0.0
            };
            self.ring[slot * self.m + i] = self.raw[i] + e;
        }
        self.count += 1;
        if self.count > self.delay as u64 {
            let s = ((self.count - 1 - self.delay as u64) % slots as u64) as usize;
            self.measured
                .copy_from_slice(&self.ring[s * self.m..(s + 1) * self.m]);
        } else {
            self.measured.fill(0.0);
        }
    }
    /// The mutable state as floats (ring, measured) for a checkpoint.
    pub fn floats(&self) -> Vec<f64> {
        let mut v = self.ring.clone();
        v.extend_from_slice(&self.measured);
        v
    }
    /// Restores [`SensorState::floats`] with the counters.
    pub fn restore(&mut self, floats: &[f64], count: u64, rng: u64) -> Result<()> {
        if floats.len() != self.ring.len() + self.m {
            return Err(Error::DimensionMismatch {
                name: "state",
                expected: self.ring.len() + self.m,
                found: floats.len(),
            });
        }
        let (a, b) = floats.split_at(self.ring.len());
        self.ring.copy_from_slice(a);
        self.measured.copy_from_slice(b);
        self.count = count;
        self.rng = SplitMix64(rng);
        Ok(())
    }
    /// Length of [`SensorState::floats`].
    pub fn n_floats(&self) -> usize {
        self.ring.len() + self.m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::assembly::Formulation;
    use crate::model::params::Pipe;

    #[test]
    fn outputs_parse_and_name() {
        for (s, q, x) in [
            ("tip_w", Quantity::W, 1.0),
            ("tip_theta", Quantity::Theta, 1.0),
            ("w@0.5", Quantity::W, 0.5),
            ("moment@0", Quantity::Moment, 0.0),
            ("moment@0.25", Quantity::Moment, 0.25),
        ] {
            let o = Output::parse(s).unwrap();
            assert_eq!((o.quantity, o.x), (q, x));
            assert_eq!(Output::parse(&o.name()).unwrap(), o);
        }
        for bad in ["w", "w@", "w@0", "u@0.5", "moment@1.5", "theta@nan"] {
            assert!(Output::parse(bad).is_err(), "{bad}");
        }
        assert!(Output::parse("w@0.55").unwrap().check(10).is_err());
    }

    /// The moment row is EI w'' of the Hermite interpolant: on a cubic displacement field
    /// w = x³ (nodal w = x³, θ = 3x²), which the elements reproduce exactly, the moment at
    /// any section is EI · 6x.
    #[test]
    fn moment_row_is_exact_on_a_cubic() {
        let p = Pipe::lin_tsai_1997();
        let model = Model::new(p.section(0.0), Formulation::Paper);
        let n = p.n_elements;
        let l = model.l;
        let mut d = vec![0.0; 3 * n];
        for k in 1..=n {
            let x = k as f64 * l;
            d[3 * k - 2] = x * x * x;
            d[3 * k - 1] = 3.0 * x * x;
        }
        for x in [0.0, 0.13, 0.5, 0.77, 1.0] {
            let o = Output {
                quantity: Quantity::Moment,
                x,
            };
            let c = output_rows(&model, &[o]).unwrap();
            let y: f64 = c.iter().zip(&d).map(|(a, b)| a * b).sum();
            let exact = model.section.ei * 6.0 * x * p.length;
            assert!(
                (y - exact).abs() <= 1e-9 * exact.abs().max(model.section.ei),
                "{x}: {y} vs {exact}"
            );
        }
    }

    #[test]
    fn delayed_noisy_samples() {
        let fb = Feedback {
            delay: 2,
            noise: vec![0.0],
            ..Default::default()
        };
        let mut s = SensorState::new(&fb, 1);
        let mut seen = vec![];
        for k in 0..5 {
            s.raw_mut()[0] = k as f64 + 1.0;
            s.take();
            seen.push(s.measured[0]);
        }
        assert_eq!(seen, vec![0.0, 0.0, 1.0, 2.0, 3.0]);
        // unit normal noise: mean ≈ 0 and variance ≈ 1 over 20 000 samples
        let fb = Feedback {
            noise: vec![1.0],
            seed: 7,
            ..Default::default()
        };
        let mut s = SensorState::new(&fb, 1);
        let (mut m1, mut m2) = (0.0, 0.0);
        let n = 20_000;
        for _ in 0..n {
            s.take();
            m1 += s.measured[0];
            m2 += s.measured[0] * s.measured[0];
        }
        let (mean, var) = (m1 / n as f64, m2 / n as f64 - (m1 / n as f64).powi(2));
        assert!(
            mean.abs() < 0.03 && (var - 1.0).abs() < 0.04,
            "{mean} {var}"
        );
    }
}
