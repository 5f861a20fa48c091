//! The bending block of the straight pipe as a band quadratic pencil in the eigenvalue λ
//! and the scan speed s:
//! ```text
//! P(λ; s) = λ² M + λ (C₀ + s C₁) + (K₀ + s² K₂),        P(λ; s) φ = 0,
//! ```
//! the (w, θ) rows and columns of the assembled (A5)–(A6) matrices at θ = 0 (the same as
//! the dense [`crate::linear`] path): M the pipe and fluid mass (with the tip mass and
//! rotary inertia), C₀ the internal (Kelvin–Voigt) and external damping, C₁ the Coriolis
//! term 2 μf v ∫NᵀN_x per unit μf v, K₀ the pipe's bending stiffness with the springs and
//! the geometric stiffness of the weight K_g = Σ∫T(x)N_xᵀN_x, K₂ the centrifugal term
//! μf v² ∫NᵀN_xx (with the paper's free-end terms) per unit μf v². The flow enters only
//! through μf v = `mu_f_v` · s and μf v² = `mu_f_v2` · s².
//!
//! The matrices are assembled element by element straight into band storage
//! ([`crate::linear::band::RealBand`], half-bandwidth 3), in O(n) memory, and scaled as
//! S A S with S = diag(1, 1/l) per node (the unknowns are w and l·θ, both in metres, so
//! that every row has the same order of magnitude, as the time step does): the
//! eigenvalues are unchanged, the eigenvectors are those of the scaled DOFs.

use crate::linear::band::{ComplexBandLu, RealBand};
use crate::model::assembly::{Formulation, Model};
use crate::model::params::{Extras, Section};
use faer::c64;

/// Bending DOFs (local indices w₁, θ₁, w₂, θ₂ of an element's (u, w, θ) pairs).
const LOCAL: [usize; 4] = [1, 2, 4, 5];

/// M, C₀, K₀ (`rest`) or C₁, K₂ (`flow`) of a model, bending block, in band storage.
fn assemble(model: &Model, with_loads: bool) -> [RealBand; 3] {
    let s = &model.section;
    let n = 2 * s.n_elements;
    let mut out = [RealBand::zeros(n), RealBand::zeros(n), RealBand::zeros(n)];
    let global = |j: usize, p: usize| -> Option<usize> {
        let node = j + p / 2; // 0 = the clamped root
        (node > 0).then(|| 2 * (node - 1) + p % 2)
    };
    for j in 0..s.n_elements {
        let e = model.element(j);
        let kg = if with_loads {
            crate::model::loads::element_stiffness(s, j)
        } else {
            None
        };
        for (p, &lp) in LOCAL.iter().enumerate() {
            let Some(gp) = global(j, p) else { continue };
            for (q, &lq) in LOCAL.iter().enumerate() {
                let Some(gq) = global(j, q) else { continue };
                out[0].add(gp, gq, e.m[lp][lq]);
                out[1].add(gp, gq, e.c[lp][lq]);
                let kgv = kg.as_ref().map_or(0.0, |k| k[lp][lq]);
                out[2].add(gp, gq, e.k[lp][lq] + kgv);
            }
        }
    }
    out
}

/// The physical (unscaled) M, C, K of the bending block of the straight pipe `section`
/// (flow terms at its speed, the end loads' geometric stiffness included), in band
/// storage: the (w, θ) rows and columns of [`Model::linear_matrices`].
pub fn bending_bands(section: &Section, formulation: Formulation) -> [RealBand; 3] {
    assemble(&Model::new(*section, formulation), true)
}

/// The family P(λ; s) of the module docs, assembled once.
#[derive(Debug, Clone)]
pub struct BandPencil {
    m: RealBand,
    c0: Option<RealBand>,
    c1: RealBand,
    k0: RealBand,
    k2: RealBand,
    /// The DOF scaling S (1 on w, 1/l on θ).
    scale: Vec<f64>,
}

impl BandPencil {
    /// The pencil of the straight pipe `base` whose flow products are μf v = `mu_f_v` · s
    /// and μf v² = `mu_f_v2` · s² (the fluid products of `base` itself are ignored).
    pub fn new(base: &Section, mu_f_v: f64, mu_f_v2: f64) -> Self {
        let rest = Section {
            mu_f_v: 0.0,
            mu_f_v2: 0.0,
            ..*base
        };
        // the fluid terms alone (EI = EA = 0, no extras): exact, as the dense pencil
        let flow = Section {
            ei: 0.0,
            ea: 0.0,
            mu_f_v,
            mu_f_v2,
            extras: Extras::default(),
            ..*base
        };
        let [m, c0, k0] = assemble(&Model::new(rest, Formulation::LINEAR), true);
        let [_, c1, k2] = assemble(&Model::new(flow, Formulation::LINEAR), false);
        let l = base.element_length();
        let scale: Vec<f64> = (0..2 * base.n_elements)
            .map(|i| if i % 2 == 0 { 1.0 } else { 1.0 / l })
            .collect();
        let damped = rest.extras.kv_ratio != 0.0 || rest.extras.external_damping != 0.0;
        BandPencil {
            m: m.scaled(&scale),
            c0: damped.then(|| c0.scaled(&scale)),
            c1: c1.scaled(&scale),
            k0: k0.scaled(&scale),
            k2: k2.scaled(&scale),
            scale,
        }
    }

    /// Number of bending DOFs, 2n.
    pub fn n(&self) -> usize {
        self.m.n()
    }

    /// The DOF scaling S: a scaled eigenvector y gives the physical one S y.
    pub fn scale(&self) -> &[f64] {
        &self.scale
    }

    /// The quadratic eigenproblem at scan speed s.
    pub fn at(&self, s: f64) -> Quadratic {
        let n = self.n();
        let mut c = RealBand::zeros(n);
        let mut k = RealBand::zeros(n);
        for i in 0..n {
            for j in i.saturating_sub(3)..=(i + 3).min(n - 1) {
                let c0 = self.c0.as_ref().map_or(0.0, |c0| c0.get(i, j));
                c.add(i, j, c0 + s * self.c1.get(i, j));
                k.add(i, j, self.k0.get(i, j) + s * s * self.k2.get(i, j));
            }
        }
        let norms = [self.m.norm_inf(), c.norm_inf(), k.norm_inf()];
        Quadratic {
            m: self.m.clone(),
            c,
            k,
            norms,
        }
    }
}

/// P(λ) = λ² M + λ C + K at one scan speed (scaled DOFs, band storage).
#[derive(Debug, Clone)]
pub struct Quadratic {
    /// Mass.
    pub m: RealBand,
    /// Damping (gyroscopic and dissipative).
    pub c: RealBand,
    /// Stiffness.
    pub k: RealBand,
    norms: [f64; 3],
}

impl Quadratic {
    /// The pencil λ²M + λC + K of three band matrices of one order.
    pub fn new(m: RealBand, c: RealBand, k: RealBand) -> Self {
        let norms = [m.norm_inf(), c.norm_inf(), k.norm_inf()];
        Quadratic { m, c, k, norms }
    }
    /// Order (bending DOFs).
    pub fn n(&self) -> usize {
        self.m.n()
    }
    /// Factorises P(λ) into `lu` (`Err` if singular to working precision).
    pub fn factor(&self, lu: &mut ComplexBandLu, lam: c64) -> Result<(), usize> {
        let one = c64::new(1.0, 0.0);
        lu.factor(&[(lam * lam, &self.m), (lam, &self.c), (one, &self.k)])
    }
    /// y = P(λ) x.
    pub fn apply(&self, lam: c64, x: &[c64], y: &mut [c64]) {
        let l2 = lam * lam;
        for (i, yi) in y.iter_mut().enumerate() {
            let (mr, mi) = self.m.row_dot(i, x);
            let (cr, ci) = self.c.row_dot(i, x);
            let (kr, ki) = self.k.row_dot(i, x);
            *yi = l2 * c64::new(mr, mi) + lam * c64::new(cr, ci) + c64::new(kr, ki);
        }
    }
    /// y = P'(λ) x = (2λ M + C) x.
    pub fn apply_derivative(&self, lam: c64, x: &[c64], y: &mut [c64]) {
        let l2 = lam * 2.0;
        for (i, yi) in y.iter_mut().enumerate() {
            let (mr, mi) = self.m.row_dot(i, x);
            let (cr, ci) = self.c.row_dot(i, x);
            *yi = l2 * c64::new(mr, mi) + c64::new(cr, ci);
        }
    }
    /// The relative eigen-residual ‖P(λ)x‖ / ((|λ|²‖M‖ + |λ|‖C‖ + ‖K‖) ‖x‖) (∞-norms).
    pub fn residual(&self, lam: c64, x: &[c64]) -> f64 {
        let mut y = vec![c64::new(0.0, 0.0); self.n()];
        self.apply(lam, x, &mut y);
        let a = lam.norm();
        let scale = a * a * self.norms[0] + a * self.norms[1] + self.norms[2];
        let yn = y.iter().map(|z| z.norm_sqr()).fold(0.0, f64::max).sqrt();
        let xn = x.iter().map(|z| z.norm_sqr()).fold(0.0, f64::max).sqrt();
        yn / (scale * xn)
    }
    /// Sizes of M, C, K (∞-norms).
    pub fn norms(&self) -> [f64; 3] {
        self.norms
    }
}
