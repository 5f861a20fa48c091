//! Instantaneous optimal closed-loop control, paper §3, eqs. (12)–(21).
//!
//! The load at t+Δt holds the control moments, R^{t+Δt} = H F^{t+Δt} + R_f^{t+Δt} (12),
//! with H (n × r) a unit entry at the rotation DOF of each actuator node. Minimising
//! J = Yᵀ Q Y + Fᵀ W F (15) subject to the Newmark map (13) with p = ηY (20) gives
//! (21), F = −W⁻¹ Hᵀ N3ᵀ Q Y^{t+Δt} (eq. (19) prints H where Hᵀ is meant). With
//! Q = diag(Q* I, 0), W = w I and N3 = [K̂⁻¹; a7 a0 K̂⁻¹] this reduces to
//! ```text
//! F = −(Q*/w) Hᵀ K̂⁻ᵀ D^{t+Δt} = −κ Zᵀ D^{t+Δt},    Z = K̂⁻¹ H,   κ = Q*/w.
//! ```
//! D^{t+Δt} = D₀ + Z F depends on F (D₀ = K̂⁻¹ R̂ without control), so both are solved
//! together: (I + κ ZᵀZ) F = −κ Zᵀ D₀, an r × r symmetric positive definite system.
//! The `Lagged` law uses the previous displacement instead: F = −κ Zᵀ Dᵗ.

use crate::error::{check_non_negative, Error, Result};
use crate::names::named_enum;
use crate::numerics::banded::BandLu;

named_enum! {
    /// Which displacement the feedback uses.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
    #[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
    pub enum ControlLaw("law", " (a callable in Python)") {
        /// (21) with D^{t+Δt}, solved together with the Newmark step.
        #[default]
        Instantaneous = "instantaneous",
        /// F^{t+Δt} = −κ Hᵀ K̂⁻ᵀ Dᵗ (the previous state), for comparison.
        Lagged = "lagged",
        /// Explicit linear feedback u_k = −K ỹ_k from the sensors (see [`crate::control::sensors`]).
        Gain = "gain",
        /// Explicit moments commanded by the caller at every step (a controller outside the
        /// core, e.g. a Python callable), through the same sensors and actuator model.
        External = "external",
    }
}

impl ControlLaw {
    /// Whether the law is explicit (a command from the measurements of t_k, applied over
    /// the step to t_{k+1}) rather than solved with the step.
    pub fn is_explicit(self) -> bool {
        matches!(self, ControlLaw::Gain | ControlLaw::External)
    }
}

named_enum! {
    /// How the state weight Q of the cost (15) is built.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
    #[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
    pub enum Weighting("weighting") {
        /// The paper's (15): Q = Q* I over every nodal DOF (u, w, θ). Its effect grows with
        /// the number of nodes and, through K̂⁻¹ ≈ βΔt² M⁻¹ in the law, fades as Δt².
        #[default]
        Nodal = "nodal",
        /// Q = Q* (n_ref/L) ∫ (u² + w² + w'²) dx over the fields: per element
        /// Q_e = Q* (n_ref/L) (m₁ + ∫N_xᵀN_x), m₁ the consistent mass of unit density, scaled
        /// by (Δt_ref/Δt)² in the law, with n_ref = 10 elements and Δt_ref = 1 ms. The law's
        /// gain Hᵀ K̂⁻¹ Q D is then the one-step rotation at the actuator under the smooth load
        /// field Q D, which the mesh resolves and which scales as Δt²: it converges under mesh
        /// and time-step refinement. It is not the paper's controller at the paper's mesh: the
        /// nodal weight also acts through the mesh-scale part of K̂⁻¹H (the one-step Green's
        /// function of a moment, of width (EIβΔt²/μ)^¼ ≈ 2.4 cm at 1 ms, is not resolved by
        /// 10 elements), so at the same Q*/W this weighting is several times weaker. The
        /// reported cost uses Q without the Δt factor and sums J Δt/Δt_ref.
        Consistent = "consistent",
        /// The paper's law designed on the reference discretisation (n_ref = 10 elements,
        /// Δt_ref = 1 ms, nodal weights, the straight pipe at the run's flow speed) and applied
        /// to any mesh and Δt through the reference nodes: F = −G_ref P D, G_ref = (Q*/W)(1−α_f)
        /// (K̂_ref⁻¹ H_ref)ᵀ, P the sampling of (u, w, θ) at the reference nodes. It is the
        /// paper's controller at the paper's discretisation (to first order in the rotations),
        /// and its results converge under mesh and time-step refinement, because the
        /// controller no longer changes with them. The mesh must be a multiple of n_ref and the
        /// actuators on reference nodes. Its cost is Σ (Q*|P D|² + W|F|²) Δt/Δt_ref.
        Reference = "reference",
    }
}

impl Weighting {
    /// Reference mesh of the consistent weighting.
    pub const N_REF: f64 = 10.0;
    /// Reference time step of the consistent weighting \[s\].
    pub const DT_REF: f64 = 1e-3;
}

/// The state weight of a spec on its mesh: Q = Q* I (nodal) or per-element matrices.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StateWeight {
    /// Q_e for [`Weighting::Consistent`] (the straight pipe's frame); `None` for nodal.
    pub element: Option<crate::model::element::Mat6>,
    /// Q_e packed for products where it is split ([`crate::model::element::Split`]).
    pub packed: Option<crate::model::element::Split>,
    /// For [`Weighting::Reference`]: every how many nodes a reference node falls, and the
    /// gain G_ref (r × 3 n_ref, row-major), set by [`ControlSpec::set_reference_gain`].
    pub reference: Option<(usize, Vec<f64>)>,
    /// Factor of Q in the law: (Δt_ref/Δt)² (consistent) or 1.
    pub law_scale: f64,
    /// Factor of each J^k in the reported cost: Δt/Δt_ref (consistent) or 1.
    pub cost_scale: f64,
}

/// A validated control set-up.
#[derive(Debug, Clone, PartialEq)]
pub struct ControlSpec {
    /// Mesh nodes (1 … n) carrying an actuator moment.
    pub nodes: Vec<usize>,
    /// State weight Q* (Q = diag(Q* I, 0)).
    pub q_star: f64,
    /// Control weight w (W = w I).
    pub w: f64,
    /// Switch-on time \[s\].
    pub t_on: f64,
    /// Saturation |F| ≤ max_moment [N·m], if any.
    pub max_moment: Option<f64>,
    /// Feedback law.
    pub law: ControlLaw,
    /// How Q is built.
    pub weighting: Weighting,
    /// Q on the mesh (set by [`ControlSpec::weighted`]).
    pub q: StateWeight,
    /// Sensors and gain of the explicit laws (checked on the mesh).
    pub feedback: crate::control::sensors::Feedback,
    /// Actuator lag τ \[s\] of the explicit laws, if any.
    pub lag: Option<f64>,
}

impl ControlSpec {
    /// The spec with `weighting` on a pipe of `length` with `n_elements` elements at Δt.
    pub fn weighted(
        mut self,
        weighting: Weighting,
        length: f64,
        n_elements: usize,
        dt: f64,
    ) -> Self {
        self.weighting = weighting;
        self.q = match weighting {
            Weighting::Nodal => StateWeight {
                element: None,
                packed: None,
                reference: None,
                law_scale: 1.0,
                cost_scale: 1.0,
            },
            Weighting::Reference => StateWeight {
                element: None,
                packed: None,
                reference: Some((n_elements / Weighting::N_REF as usize, vec![])),
                law_scale: 1.0,
                cost_scale: dt / Weighting::DT_REF,
            },
            Weighting::Consistent => {
                let l = length / n_elements as f64;
                let s = self.q_star * Weighting::N_REF / length;
                let (mass, slope) = (
                    crate::model::element::mass(l, 1.0),
                    crate::model::element::slope_gram(l),
                );
                let qe: crate::model::element::Mat6 = std::array::from_fn(|a| {
                    std::array::from_fn(|b| s * (mass[a][b] + slope[a][b]))
                });
                StateWeight {
                    reference: None,
                    element: Some(qe),
                    packed: crate::model::element::Split::new(&qe),
                    law_scale: (Weighting::DT_REF / dt).powi(2),
                    cost_scale: dt / Weighting::DT_REF,
                }
            }
        };
        self
    }

    /// Sets G_ref of the reference weighting (r × 3 n_ref, row-major).
    pub fn set_reference_gain(&mut self, g: Vec<f64>) {
        if let Some((_, gr)) = &mut self.q.reference {
            *gr = g;
        }
    }

    /// (G_ref P x)_i for the reference weighting (x over the run's mesh).
    pub fn reference_apply(&self, x: &[f64], i: usize) -> f64 {
        let (stride, g) = self.q.reference.as_ref().expect("reference weighting");
        let m = g.len() / self.r();
        (0..m)
            .map(|k| {
                let (node, comp) = (k / 3 + 1, k % 3);
                g[i * m + k] * x[3 * (node * stride) - 3 + comp]
            })
            .sum()
    }

    /// y = Q x (global DOFs of nodes 1 … n), without the law's Δt factor.
    pub fn apply_q(&self, x: &[f64], y: &mut [f64]) {
        match &self.q.element {
            None => {
                for (yi, xi) in y.iter_mut().zip(x) {
                    *yi = self.q_star * xi;
                }
            }
            Some(qe) => {
                y.fill(0.0);
                // (Q_e is split in the straight frame: the packed product where it is)
                for j in 0..x.len() / 3 {
                    let xe = gather(x, j);
                    let ye = match &self.q.packed {
                        Some(p) => p.mul(&xe),
                        None => crate::model::element::matvec(qe, &xe),
                    };
                    crate::model::assembly::Model::scatter_dofs(y, j, &ye);
                }
            }
        }
    }

    /// Builds a spec from actuator positions x/L.
    ///
    /// Each position must lie in (0, 1] on a mesh node, |x/L·n − round(x/L·n)| ≤ 1e-9,
    /// without duplicates; q_over_w ≥ 0 and w > 0 finite; t_on ≥ 0; max_moment > 0.
    pub fn new(
        positions: &[f64],
        n_elements: usize,
        q_over_w: f64,
        w: f64,
        t_on: f64,
        max_moment: Option<f64>,
        law: ControlLaw,
    ) -> Result<Self> {
        Self::check_values(positions, q_over_w, w, t_on, max_moment)?;
        let mut nodes = Vec::with_capacity(positions.len());
        for &x in positions {
            if !(x.is_finite() && x > 0.0 && x <= 1.0 + 1e-12) {
                return Err(Error::invalid("actuators", x, "positions x/L in (0, 1]"));
            }
            let s = x * n_elements as f64;
            let k = s.round();
            if k < 1.0 {
                // a positive x/L so small that it rounds to the clamped root
                return Err(Error::invalid(
                    "actuators",
                    x,
                    format!(
                        "a mesh node other than the clamped root: the first is x/L = {}",
                        1.0 / n_elements as f64
                    ),
                ));
            }
            if (s - k).abs() > 1e-9 {
                let (lo, hi) = (s.floor(), s.ceil());
                return Err(Error::invalid(
                    "actuators",
                    x,
                    format!(
                        "a mesh node of the {n_elements}-element mesh; the nearest nodes are x/L = {} and {}",
                        lo / n_elements as f64,
                        hi / n_elements as f64
                    ),
                ));
            }
            let node = k as usize;
            if nodes.contains(&node) {
                return Err(Error::invalid(
                    "actuators",
                    x,
                    "distinct positions (this one is repeated)",
                ));
            }
            nodes.push(node);
        }
        Ok(ControlSpec {
            nodes,
            q_star: q_over_w * w,
            w,
            t_on,
            max_moment,
            law,
            weighting: Weighting::Nodal,
            q: StateWeight {
                element: None,
                packed: None,
                reference: None,
                law_scale: 1.0,
                cost_scale: 1.0,
            },
            feedback: Default::default(),
            lag: None,
        })
    }
    /// Checks the values that do not depend on the mesh: at least one position, each
    /// finite in (0, 1] and distinct; q_over_w ≥ 0 and w > 0 finite with Q* = q_over_w·w
    /// finite (and non-zero when q_over_w is); t_on ≥ 0; max_moment > 0.
    pub fn check_values(
        positions: &[f64],
        q_over_w: f64,
        w: f64,
        t_on: f64,
        max_moment: Option<f64>,
    ) -> Result<()> {
        if positions.is_empty() {
            return Err(Error::invalid(
                "actuators",
                "[]",
                "at least one position x/L in (0, 1]",
            ));
        }
        for (i, &x) in positions.iter().enumerate() {
            if !(x.is_finite() && x > 0.0 && x <= 1.0 + 1e-12) {
                return Err(Error::invalid("actuators", x, "positions x/L in (0, 1]"));
            }
            if positions[..i].contains(&x) {
                return Err(Error::invalid(
                    "actuators",
                    x,
                    "distinct positions (this one is repeated)",
                ));
            }
        }
        check_non_negative("q_over_w", q_over_w)?;
        if !(w.is_finite() && w > 0.0) {
            return Err(Error::invalid("w", w, "a finite weight > 0"));
        }
        let q_star = q_over_w * w;
        if !q_star.is_finite() || (q_over_w > 0.0 && q_star == 0.0) {
            return Err(Error::invalid(
                "q_over_w",
                q_over_w,
                format!("a value whose Q* = q_over_w·w is a finite, normal number (w = {w}, Q* = {q_star})"),
            ));
        }
        check_non_negative("t_on", t_on)?;
        if let Some(m) = max_moment {
            if !(m.is_finite() && m > 0.0) {
                return Err(Error::invalid(
                    "max_moment",
                    m,
                    "a finite moment > 0 N·m, or None",
                ));
            }
        }
        Ok(())
    }
    /// Number of actuators r.
    pub fn r(&self) -> usize {
        self.nodes.len()
    }
    /// Global DOF of actuator i (the rotation θ of its node).
    pub fn dof(&self, i: usize) -> usize {
        3 * self.nodes[i] - 1
    }
    /// κ = Q*/w.
    pub fn kappa(&self) -> f64 {
        self.q_star / self.w
    }
    /// Cost (15) of one sample: J = DᵀQD + w FᵀF (Q = Q* I for the paper's nodal
    /// weighting; the consistent weighting's Q without its law factor).
    pub fn cost(&self, d: &[f64], f: &[f64]) -> f64 {
        if let Some((stride, _)) = &self.q.reference {
            let s: f64 = (0..d.len() / (3 * stride))
                .flat_map(|k| (0..3).map(move |c| 3 * ((k + 1) * stride) - 3 + c))
                .map(|g| d[g] * d[g])
                .sum();
            return self.q_star * s + self.w * f.iter().map(|x| x * x).sum::<f64>();
        }
        let state = match &self.q.element {
            None => self.q_star * d.iter().map(|x| x * x).sum::<f64>(),
            // Σ_e d_eᵀ Q_e d_e element by element (no allocation: this runs every step)
            Some(qe) => (0..d.len() / 3)
                .map(|j| {
                    let de = gather(d, j);
                    let qd = crate::model::element::matvec(qe, &de);
                    (0..6).map(|a| de[a] * qd[a]).sum::<f64>()
                })
                .sum(),
        };
        state + self.w * f.iter().map(|x| x * x).sum::<f64>()
    }
}

/// Workspace and state of the control law inside a step.
#[derive(Debug, Clone)]
pub struct Controller {
    /// The set-up.
    pub spec: ControlSpec,
    z: Vec<f64>,
    qz: Vec<f64>,
    s: Vec<f64>,
    b: Vec<f64>,
    /// Number of samples where saturation clipped a moment.
    pub saturated: usize,
}

impl Controller {
    /// Allocates the workspace for `n_dof` DOFs.
    pub fn new(spec: ControlSpec, n_dof: usize) -> Self {
        let r = spec.r();
        let n_qz = if spec.weighting == Weighting::Nodal {
            0
        } else {
            n_dof * r
        };
        Controller {
            spec,
            z: vec![0.0; n_dof * r],
            qz: vec![0.0; n_qz],
            s: vec![0.0; r * r],
            b: vec![0.0; r],
            saturated: 0,
        }
    }

    /// Given the factorised K̂ and D₀ = K̂⁻¹R̂ (no control), computes F^{t+Δt} into `f` and
    /// D^{t+Δt} = D₀ + w_l Z F into `d0` (in place). `d_prev` is Dᵗ (for the lagged law);
    /// `active` is false before `t_on` (then F = 0). `wl` is the weight of F^{t+Δt} in the
    /// step's load: 1 for Newmark, 1 − α_f for generalized-α, where minimising J subject
    /// to K̂ D = R̂₀ + w_l H F gives F = −κ w_l Zᵀ D, i.e. (I + κ w_l² ZᵀZ) F = −κ w_l Zᵀ D₀.
    #[inline(always)]
    pub fn apply(
        &mut self,
        lu: &BandLu,
        d0: &mut [f64],
        d_prev: &[f64],
        active: bool,
        f: &mut [f64],
        wl: f64,
    ) {
        let n = d0.len();
        let r = self.spec.r();
        if !active || self.spec.q_star == 0.0 {
            f.fill(0.0);
            return;
        }
        let kappa = self.spec.kappa() * wl;
        for i in 0..r {
            lu.solve_unit(self.spec.dof(i), &mut self.z[i * n..(i + 1) * n]);
        }
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        if self.spec.q.reference.is_some() {
            // F = −G P D^{t+Δt} with D^{t+Δt} = D₀ + w_l Z F: (I + w_l G P Z) F = −G P D₀
            let spec = &self.spec;
            match spec.law {
                ControlLaw::Instantaneous => {
                    for i in 0..r {
                        self.b[i] = -spec.reference_apply(d0, i);
                        for j in 0..r {
                            self.s[i * r + j] = wl
                                * spec.reference_apply(&self.z[j * n..(j + 1) * n], i)
                                + if i == j { 1.0 } else { 0.0 };
                        }
                    }
                    solve_small(&mut self.s, &mut self.b, r);
                    f.copy_from_slice(&self.b);
                }
                ControlLaw::Lagged => {
                    for i in 0..r {
                        f[i] = -spec.reference_apply(d_prev, i);
                    }
                }
                // explicit laws prescribe F (the stepper's command path)
                ControlLaw::Gain | ControlLaw::External => f.fill(0.0),
            }
            self.finish(d0, f, wl);
            return;
        }
        // F = −(w_l/w) Zᵀ Q D: with Q = Q* I this is −κ w_l Zᵀ D; otherwise Q Z is formed
        let kappa = if self.qz.is_empty() {
            kappa
        } else {
            for i in 0..r {
                let (z, qz) = (
                    &self.z[i * n..(i + 1) * n],
                    &mut self.qz[i * n..(i + 1) * n],
                );
                self.spec.apply_q(z, qz);
            }
            wl * self.spec.q.law_scale / self.spec.w
        };
        let qz = if self.qz.is_empty() {
            &self.z
        } else {
            &self.qz
        };
        match self.spec.law {
            ControlLaw::Instantaneous => {
                for i in 0..r {
                    let qzi = &qz[i * n..(i + 1) * n];
                    self.b[i] = -kappa * dot(qzi, d0);
                    for j in 0..r {
                        let zj = &self.z[j * n..(j + 1) * n];
                        self.s[i * r + j] =
                            kappa * wl * dot(qzi, zj) + if i == j { 1.0 } else { 0.0 };
                    }
                }
                solve_spd(&mut self.s, &mut self.b, r);
                f.copy_from_slice(&self.b);
            }
            ControlLaw::Lagged => {
                for i in 0..r {
                    f[i] = -kappa * dot(&qz[i * n..(i + 1) * n], d_prev);
                }
            }
            ControlLaw::Gain | ControlLaw::External => f.fill(0.0),
        }
        self.finish(d0, f, wl);
    }

    /// Saturation, then D^{t+Δt} = D₀ + w_l Z F.
    #[inline(always)]
    fn finish(&mut self, d0: &mut [f64], f: &mut [f64], wl: f64) {
        let n = d0.len();
        if let Some(m) = self.spec.max_moment {
            let mut clipped = false;
            for fi in f.iter_mut() {
                if fi.abs() > m {
                    *fi = fi.signum() * m;
                    clipped = true;
                }
            }
            if clipped {
                self.saturated += 1;
            }
        }
        for i in 0..self.spec.r() {
            let zi = &self.z[i * n..(i + 1) * n];
            let fi = wl * f[i];
            for (dk, zk) in d0.iter_mut().zip(zi) {
                *dk += zk * fi;
            }
        }
    }
}

impl Controller {
    /// D^{t+Δt} = D₀ + w_l K̂⁻¹ H F for prescribed moments F (no law, no saturation).
    #[inline(always)]
    pub fn add_response(&mut self, lu: &BandLu, d0: &mut [f64], f: &[f64], wl: f64) {
        let n = d0.len();
        let z = &mut self.z[..n];
        z.fill(0.0);
        for (i, fi) in f.iter().enumerate() {
            z[self.spec.dof(i)] = wl * fi;
        }
        lu.solve(z);
        for (dk, zk) in d0.iter_mut().zip(z.iter()) {
            *dk += zk;
        }
    }
}

/// The six global DOFs of element j of a vector over nodes 1 … n (zeros at the root).
#[inline(always)]
fn gather(x: &[f64], j: usize) -> [f64; 6] {
    crate::model::assembly::Model::gather_dofs(x, j)
}

/// Solves the small system S x = b in place (Gaussian elimination with partial pivoting;
/// b becomes x).
fn solve_small(s: &mut [f64], b: &mut [f64], r: usize) {
    for c in 0..r {
        let p = (c..r)
            .max_by(|&i, &j| s[i * r + c].abs().total_cmp(&s[j * r + c].abs()))
            .unwrap_or(c);
        if p != c {
            for k in 0..r {
                s.swap(c * r + k, p * r + k);
            }
            b.swap(c, p);
        }
        for i in c + 1..r {
            let m = s[i * r + c] / s[c * r + c];
            for k in c..r {
                s[i * r + k] -= m * s[c * r + k];
            }
            b[i] -= m * b[c];
        }
    }
    for i in (0..r).rev() {
        let mut v = b[i];
        for k in i + 1..r {
            v -= s[i * r + k] * b[k];
        }
        b[i] = v / s[i * r + i];
    }
}

/// Solves the small SPD system S x = b in place (Cholesky; b becomes x).
fn solve_spd(s: &mut [f64], b: &mut [f64], r: usize) {
    for j in 0..r {
        let mut d = s[j * r + j];
        for k in 0..j {
            d -= s[j * r + k] * s[j * r + k];
        }
        let d = d.sqrt();
        s[j * r + j] = d;
        for i in j + 1..r {
            let mut v = s[i * r + j];
            for k in 0..j {
                v -= s[i * r + k] * s[j * r + k];
            }
            s[i * r + j] = v / d;
        }
    }
    for i in 0..r {
        let mut v = b[i];
        for k in 0..i {
            v -= s[i * r + k] * b[k];
        }
        b[i] = v / s[i * r + i];
    }
    for i in (0..r).rev() {
        let mut v = b[i];
        for k in i + 1..r {
            v -= s[k * r + i] * b[k];
        }
        b[i] = v / s[i * r + i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn positions_must_be_nodes() {
        let ok = ControlSpec::new(
            &[0.5, 1.0],
            10,
            6.0,
            1.0,
            0.0,
            None,
            ControlLaw::Instantaneous,
        )
        .unwrap();
        assert_eq!(ok.nodes, vec![5, 10]);
        assert_eq!(ok.dof(0), 14);
        let e = ControlSpec::new(&[0.55], 10, 1.0, 1.0, 0.0, None, ControlLaw::Instantaneous)
            .unwrap_err();
        assert!(e.to_string().contains("0.5 and 0.6"), "{e}");
        for bad in [&[0.0][..], &[1.2], &[0.5, 0.5], &[], &[f64::NAN]] {
            assert!(
                ControlSpec::new(bad, 10, 1.0, 1.0, 0.0, None, ControlLaw::Instantaneous).is_err()
            );
        }
        assert!(
            ControlSpec::new(&[0.5], 10, -1.0, 1.0, 0.0, None, ControlLaw::Instantaneous).is_err()
        );
        assert!(
            ControlSpec::new(&[0.5], 10, 1.0, 0.0, 0.0, None, ControlLaw::Instantaneous).is_err()
        );
    }

    #[test]
    fn small_spd_solve() {
        let mut s = vec![4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0];
        let a = s.clone();
        let mut b = vec![1.0, -2.0, 0.5];
        let rhs = b.clone();
        solve_spd(&mut s, &mut b, 3);
        for i in 0..3 {
            let r: f64 = (0..3).map(|j| a[i * 3 + j] * b[j]).sum();
            assert!((r - rhs[i]).abs() < 1e-14);
        }
    }
}
