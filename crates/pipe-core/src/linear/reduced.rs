//! The reduced (modal) design model of the straight pipe: the m slowest bending modes plus
//! a static correction, projected and discretised with the stepper's own integrator map.
//!
//! # Basis
//! The m eigenpairs (λᵢ, xᵢ), Im λᵢ ≥ 0, of P(λ) = λ²M + λC + K nearest the origin (the
//! least-damped, lowest-frequency modes; shift-invert Arnoldi and Newton on the band
//! pencil, [`crate::linear::arnoldi`]) give the real vectors Re xᵢ, Im xᵢ; the static
//! responses K⁻¹H (a unit moment at each actuator) and K⁻¹ M r (a unit base acceleration)
//! are added — the static correction of the truncated modes (modal truncation
//! augmentation): the reduced model's response to a constant moment or base acceleration is
//! the full model's exactly. The vectors are M-orthonormalised (modified Gram–Schmidt,
//! twice; a vector whose remainder is below [`DROP_TOL`] of its norm — the zero imaginary
//! part of a real mode — is dropped): V (2n × k), VᵀMV = I.
//!
//! # Projection
//! Galerkin, D ≈ V q: M_r = I, C_r = VᵀCV, K_r = VᵀKV, H_r = VᵀH, (M r)_r = VᵀM r, and for
//! the law (21) (QZ)_r = Vᵀ(QZ) with Z = K̂⁻¹H of the *full* mesh (so the law's gain is the
//! full model's: F^{k+1} = −κ (QZ)ᵀ V q^{k+1}). Every eigenpair whose vector lies in span V
//! is an eigenpair of the projected pencil: the retained modes are exact (to the round-off
//! of their eigenvectors). The reduced system is then discretised by
//! [`crate::control::design`]'s one map builder — the stepper's Newmark (3)–(9) or
//! generalized-α step on (q, q̇, q̈[, F, a_g]) — so a gain designed on it is exact for the
//! retained modes. q = P D with the projector P = VᵀM (P V = I) maps the stepper's state
//! (D, Ḋ, D̈) to the reduced one blockwise.
//!
//! Cost: O(n m) for the modes (band solves), O(n m²) for the projection, O(m⁴) for the
//! reduced map (3k columns of a k × k step): no O(n³) step, no n × n matrix.

use crate::control::design::{self, ClosedLoop, MapSystem};
use crate::control::law::ControlSpec;
use crate::error::{Error, Result};
use crate::linear::band::{ComplexBandLu, RealBand};
use crate::linear::pencil::{bending_bands, Quadratic};
use crate::linear::{arnoldi, check_band_size};
use crate::model::assembly::{Formulation, Model};
use crate::model::params::Section;
use crate::numerics::newmark::Integrator;
use faer::{c64, Mat};

/// Relative size below which a basis vector's remainder after orthogonalisation is dropped.
pub const DROP_TOL: f64 = 1e-9;

/// The reduced model and its discrete map.
#[derive(Debug, Clone)]
pub struct ReducedModel {
    /// V (2n × k): the M-orthonormal basis over the bending DOFs (w, θ of nodes 1 … n).
    pub basis: Mat<f64>,
    /// P = VᵀM (k × 2n): q = P D.
    pub projector: Mat<f64>,
    /// The retained eigenvalues λ (Im λ ≥ 0) of the open loop [1/s].
    pub eigenvalues: Vec<c64>,
    /// Φ_r over (q, q̇, q̈[, F^k, a_g(t_k)]) (unscaled).
    pub phi: Mat<f64>,
    /// Γ_r: response to the moments u_k = F^{k+1} (none with the law (21)).
    pub gamma: Mat<f64>,
    /// Γ_g: response to a_g(t_{k+1}).
    pub gamma_g: Mat<f64>,
    /// Whether the state carries F^k and a_g(t_k) (generalized-α).
    pub carries_f: bool,
    /// K_r, C_r (k × k), for the reduced continuous loop.
    pub stiffness: Mat<f64>,
    /// C_r.
    pub damping: Mat<f64>,
    map: design::Map,
    dt: f64,
}

impl ReducedModel {
    /// The multipliers of Φ_r, the continuous loop's eigenvalues and the physical flags,
    /// as [`design::analyse`] gives them for the full map.
    pub fn closed_loop(&self) -> Result<ClosedLoop> {
        design::classify(&self.map.phi, &self.map.a, self.dt)
    }
}

fn band_times(a: &RealBand, x: &Mat<f64>) -> Mat<f64> {
    let n = a.n();
    let mut out = Mat::<f64>::zeros(n, x.ncols());
    let mut xc = vec![c64::new(0.0, 0.0); n];
    for j in 0..x.ncols() {
        for i in 0..n {
            xc[i] = c64::new(x[(i, j)], 0.0);
        }
        for i in 0..n {
            out[(i, j)] = a.row_dot(i, &xc).0;
        }
    }
    out
}

fn band_solve(lu: &ComplexBandLu, b: &Mat<f64>) -> Mat<f64> {
    let n = b.nrows();
    let mut out = Mat::<f64>::zeros(n, b.ncols());
    let mut x = vec![c64::new(0.0, 0.0); n];
    for j in 0..b.ncols() {
        for i in 0..n {
            x[i] = c64::new(b[(i, j)], 0.0);
        }
        lu.solve(&mut x);
        for i in 0..n {
            out[(i, j)] = x[i].re;
        }
    }
    out
}

/// M-orthonormal basis of the columns of `x` (MGS twice, dropping dependent columns).
fn m_orthonormal(m: &RealBand, x: Vec<Vec<f64>>) -> Mat<f64> {
    let n = m.n();
    let mut kept: Vec<Vec<f64>> = Vec::new();
    let mut m_kept: Vec<Vec<f64>> = Vec::new();
    let m_of = |v: &[f64]| -> Vec<f64> {
        let vc: Vec<c64> = v.iter().map(|&a| c64::new(a, 0.0)).collect();
        (0..n).map(|i| m.row_dot(i, &vc).0).collect()
    };
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    for mut v in x {
        let mv = m_of(&v);
        let n0 = dot(&v, &mv).max(0.0).sqrt();
        if !(n0 > 0.0 && n0.is_finite()) {
            continue;
        }
        for _ in 0..2 {
            for (q, mq) in kept.iter().zip(&m_kept) {
                let c = dot(mq, &v);
                for (vi, qi) in v.iter_mut().zip(q) {
                    *vi -= c * qi;
                }
            }
        }
        let mv = m_of(&v);
        let n1 = dot(&v, &mv).max(0.0).sqrt();
        if n1 <= DROP_TOL * n0 {
            continue;
        }
        v.iter_mut().for_each(|a| *a /= n1);
        let mv: Vec<f64> = mv.iter().map(|a| a / n1).collect();
        kept.push(v);
        m_kept.push(mv);
    }
    Mat::<f64>::from_fn(n, kept.len(), |i, j| kept[j][i])
}

/// The reduced model of the straight pipe `section` on its `n_modes` slowest modes, at Δt
/// with `integrator`: with explicit moments at the mesh nodes `nodes` (`control` None),
/// or the closed loop of the law (21) of `control` (module docs). The base input is
/// always included.
pub fn reduced_model(
    section: &Section,
    formulation: Formulation,
    dt: f64,
    integrator: Integrator,
    n_modes: usize,
    nodes: &[usize],
    control: Option<&ControlSpec>,
) -> Result<ReducedModel> {
    check_band_size(section.n_elements, n_modes)?;
    let coeffs = integrator.coeffs(dt)?.a;
    if let Some(s) = control {
        if s.law.is_explicit() {
            return Err(Error::invalid(
                "law",
                format!("{:?}", s.law.name()),
                "\"instantaneous\" or \"lagged\" for the closed loop of law (21)",
            ));
        }
    }
    let nodes: Vec<usize> = control.map_or_else(|| nodes.to_vec(), |s| s.nodes.clone());
    let [m, c, k] = bending_bands(section, formulation);
    let n = m.n();
    // the modes, on the scaled DOFs (w, l θ) for conditioning
    let l = section.element_length();
    let sc: Vec<f64> = (0..n)
        .map(|i| if i % 2 == 0 { 1.0 } else { 1.0 / l })
        .collect();
    let q = Quadratic::new(m.scaled(&sc), c.scaled(&sc), k.scaled(&sc));
    let mut cost = arnoldi::Cost::default();
    let pairs = arnoldi::slowest(&q, n_modes, &mut cost)?;
    let h = design::actuator_rows(section, &nodes)?;
    let model = Model::new(*section, formulation);
    let mr_full = design::base_inertia(&model);
    let keep: Vec<usize> = (0..3 * section.n_elements).filter(|i| i % 3 != 0).collect();
    let mr = Mat::<f64>::from_fn(n, 1, |i, _| mr_full[keep[i]]);
    // the static correction K⁻¹ [H, M r]
    let one = c64::new(1.0, 0.0);
    let mut lu = ComplexBandLu::new(n);
    lu.factor(&[(one, &k)]).map_err(|_| {
        Error::Eigen(
            "the stiffness K is singular (a divergence at this speed): no static correction".into(),
        )
    })?;
    let mut loads = Mat::<f64>::zeros(n, nodes.len() + 1);
    for i in 0..n {
        for j in 0..nodes.len() {
            loads[(i, j)] = h[(i, j)];
        }
        loads[(i, nodes.len())] = mr[(i, 0)];
    }
    let statics = band_solve(&lu, &loads);
    let mut vectors: Vec<Vec<f64>> = Vec::new();
    for p in &pairs {
        vectors.push((0..n).map(|i| p.x[i].re * sc[i]).collect());
        vectors.push((0..n).map(|i| p.x[i].im * sc[i]).collect());
    }
    for j in 0..statics.ncols() {
        vectors.push((0..n).map(|i| statics[(i, j)]).collect());
    }
    let v = m_orthonormal(&m, vectors);
    let mv = band_times(&m, &v);
    let (cv, kv) = (band_times(&c, &v), band_times(&k, &v));
    let vt = v.transpose();
    let law = match control {
        Some(s) => {
            let (am, af) = integrator.alphas();
            let (wm, wl) = (1.0 - am, 1.0 - af);
            let mut khat = ComplexBandLu::new(n);
            khat.factor(&[
                (c64::new(wl, 0.0), &k),
                (c64::new(wm * coeffs[0], 0.0), &m),
                (c64::new(wl * coeffs[1], 0.0), &c),
            ])
            .map_err(|_| Error::Eigen("singular K̂ of the step".into()))?;
            let z = band_solve(&khat, &h);
            let qz = design::law_qz(s, 3 * section.n_elements, &keep, &z);
            Some((vt * &qz, design::law_kappa(s, integrator), s.law))
        }
        None => None,
    };
    let sys = MapSystem {
        m: vt * &mv,
        c: vt * &cv,
        k: vt * &kv,
        h: vt * &h,
        mr: vt * &mr,
        law,
    };
    let map = design::map_from(&sys, dt, integrator, true)?;
    let dim = map.phi.nrows();
    let s = &map.scale;
    let phi = Mat::<f64>::from_fn(dim, dim, |i, j| map.phi[(i, j)] * s[j] / s[i]);
    let nu = map.gamma.ncols();
    let r = if control.is_some() { 0 } else { nodes.len() };
    let gamma = Mat::<f64>::from_fn(dim, r, |i, j| map.gamma[(i, j)] / s[i]);
    let gamma_g = Mat::<f64>::from_fn(dim, 1, |i, _| map.gamma[(i, nu - 1)] / s[i]);
    for x in [&phi, &gamma, &gamma_g] {
        for j in 0..x.ncols() {
            for i in 0..x.nrows() {
                if !x[(i, j)].is_finite() {
                    return Err(Error::Eigen("non-finite reduced step map".into()));
                }
            }
        }
    }
    Ok(ReducedModel {
        projector: mv.transpose().to_owned(),
        basis: v,
        eigenvalues: pairs.iter().map(|p| p.lambda).collect(),
        phi,
        gamma,
        gamma_g,
        carries_f: map.carries_f,
        stiffness: sys.k,
        damping: sys.c,
        map,
        dt,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::params::Pipe;
    use crate::numerics::newmark::NewmarkParams;

    /// The bands are the (w, θ) block of the dense linear matrices.
    #[test]
    fn bending_bands_are_the_dense_bending_block() {
        let mut p = Pipe::lin_tsai_1997();
        p.n_elements = 12;
        for form in [Formulation::Paper, Formulation::Consistent] {
            let sec = p.section(22.0);
            let [m, c, k] = bending_bands(&sec, form);
            let (md, cd, kd) = Model::new(sec, form).linear_matrices();
            let keep: Vec<usize> = (0..md.nrows()).filter(|i| i % 3 != 0).collect();
            for (b, d) in [(&m, &md), (&c, &cd), (&k, &kd)] {
                let scale = (0..keep.len())
                    .map(|i| d[(keep[i], keep[i])].abs())
                    .fold(0.0, f64::max);
                for (i, &gi) in keep.iter().enumerate() {
                    for (j, &gj) in keep.iter().enumerate() {
                        assert!(
                            (b.get(i, j) - d[(gi, gj)]).abs() <= 1e-12 * scale,
                            "{form:?} ({i}, {j})"
                        );
                    }
                }
            }
        }
    }

    /// The retained modes are eigenvalues of the reduced map: its slowest multipliers are
    /// those of the full (dense) map, and the basis is M-orthonormal.
    #[test]
    fn reduced_map_keeps_the_slow_multipliers() {
        let mut p = Pipe::lin_tsai_1997();
        p.n_elements = 20;
        let sec = p.section(22.0);
        let nm = Integrator::Newmark(NewmarkParams::default());
        let red = reduced_model(&sec, Formulation::Paper, 1e-3, nm, 4, &[10], None).unwrap();
        let vtmv = red.basis.transpose() * red.projector.transpose();
        for i in 0..vtmv.nrows() {
            for j in 0..vtmv.ncols() {
                let e = if i == j { 1.0 } else { 0.0 };
                assert!((vtmv[(i, j)] - e).abs() < 1e-10);
            }
        }
        let full = design::analyse(&sec, Formulation::Paper, 1e-3, nm, None).unwrap();
        let mu_r = red.closed_loop().unwrap().multipliers;
        for lam in &red.eigenvalues {
            let mu = (*lam * 1e-3).exp();
            let d = |set: &[c64]| {
                set.iter()
                    .map(|z| (z - mu).norm())
                    .fold(f64::INFINITY, f64::min)
            };
            let (df, dr) = (d(&full.multipliers), d(&mu_r));
            // the trapezoidal multiplier of λ is within (|λ|Δt)³/12 of e^{λΔt}; both maps agree
            let bound = (lam.norm() * 1e-3).powi(3) / 12.0 * 1.1;
            assert!(df < bound && dr < bound, "{lam}: {df:e} {dr:e} {bound:e}");
            let nearest_full = full
                .multipliers
                .iter()
                .min_by(|a, b| (*a - mu).norm().total_cmp(&(*b - mu).norm()))
                .unwrap();
            let nearest_red = mu_r
                .iter()
                .min_by(|a, b| (*a - mu).norm().total_cmp(&(*b - mu).norm()))
                .unwrap();
            assert!(
                (nearest_full - nearest_red).norm() < 1e-9,
                "{nearest_full} {nearest_red}"
            );
        }
    }
}
