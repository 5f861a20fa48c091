//! Linearised closed-loop analysis: the discrete-time map of one Newmark step (3)–(9)
//! with the control law (21) about the straight state.
//!
//! About θ = 0 the fictitious loads (A7) are of second order in the displacements (and
//! the consistent formulation's k_f d_rigid annihilates the linear rigid rotation), so
//! the step is linear in the state z = (D, Ḋ, D̈):
//! ```text
//! R̂₀ = M(a0 D + a2 Ḋ + a3 D̈) + C(a1 D + a4 Ḋ + a5 D̈),   D₀ = K̂⁻¹ R̂₀,   Z = K̂⁻¹ H
//! F  = −κ (I + κ ZᵀZ)⁻¹ Zᵀ D₀   (instantaneous)    or   F = −κ Zᵀ D   (lagged)
//! D' = D₀ + Z F,   D̈' = a0 (D' − D) − a2 Ḋ − a3 D̈,   Ḋ' = Ḋ + a6 D̈ + a7 D̈'
//! ```
//! With generalized-α (α_m, α_f ≠ 0) the step is
//! K̂ D' = (1−α_m) M(a0 D + a2 Ḋ + a3 D̈) + (1−α_f) C(a1 D + a4 Ḋ + a5 D̈)
//!        − α_m M D̈ − α_f (K D + C Ḋ − H F) + (1−α_f) H F',
//! K̂ = (1−α_m) a0 M + (1−α_f)(a1 C + K), the law F' = −κ (1−α_f) Zᵀ D' solved jointly,
//! and the state it carries is z = (D, Ḋ, D̈, F): the map is that of the integrator.
//!
//! z' = Φ z; the setting is stable when the spectral radius of Φ is ≤ 1 (within
//! [`MULTIPLIER_TOL`]); ln ρ(Φ)/Δt is the equivalent continuous growth rate.
//!
//! The map is built on the bending DOFs (w, θ) only: at θ = 0 the axial DOFs are
//! decoupled from bending and from the control moments, and their multipliers lie exactly
//! on the unit circle (undamped, trapezoidal rule), so they would only mask the rate of
//! the bending motion. Φ has 6n multipliers, 2n of them zero (the step annihilates the
//! equilibrium residual M D̈ + C Ḋ + K D − R).

use crate::control::law::{ControlLaw, ControlSpec, Weighting};
use crate::control::sensors::{output_rows, Estimator, Gain, Output};
use crate::dense::Dense;
use crate::error::{Error, Result};
use crate::model::assembly::{Formulation, Model};
use crate::model::params::{Pipe, Section};
use crate::numerics::newmark::Integrator;
use faer::linalg::solvers::Solve;
use faer::{c64, Mat};

/// Largest mesh for the (dense, 9n × 9n) closed-loop map.
pub const MAX_MAP_ELEMENTS: usize = 150;

/// The closed-loop map's kind for the one dense-size guard ([`crate::dense`]): the map,
/// the discrete plant and their estimator (9n + r + 1 ≤ 10n per side).
pub const CLOSED_LOOP_MAP: Dense = Dense::new("the (dense) closed-loop map", 10, MAX_MAP_ELEMENTS);

/// The continuous state-space plant on the bending DOFs (A: 4n × 4n), formed from the
/// global matrices by `pipeflow.state_space`.
pub const STATE_SPACE: Dense = Dense::new("a dense state-space plant (4n × 4n)", 4, usize::MAX);

/// The continuous state-space plant on every DOF (A: 6n × 6n).
pub const STATE_SPACE_ALL_DOFS: Dense = Dense::new(
    "a dense state-space plant on every DOF (6n × 6n)",
    6,
    usize::MAX,
);

/// A multiplier beyond 1 + `MULTIPLIER_TOL` is growing.
pub const MULTIPLIER_TOL: f64 = 1e-9;

/// A multiplier is physical when s = ln μ / Δt lies within this relative distance of an
/// eigenvalue of the continuous closed loop with the same (frozen) gain …
pub const PHYSICAL_MATCH: f64 = 0.05;
/// … and |s| Δt is at most this (a resolved motion).
pub const PHYSICAL_MAX_SDT: f64 = 0.5;

/// The closed-loop map and its multipliers.
#[derive(Debug, Clone)]
pub struct ClosedLoop {
    /// Eigenvalues μ of Φ on the bending DOFs (6 n of them, plus r with generalized-α),
    /// by decreasing modulus.
    pub multipliers: Vec<c64>,
    /// max |μ|.
    pub spectral_radius: f64,
    /// Eigenvalues s of the continuous closed loop M s² + C s + K + H G = 0 with the gain
    /// G of the law frozen at this Δt (F = −G D), on the bending DOFs.
    pub continuous: Vec<c64>,
    /// Per multiplier: whether it is physical (s = ln μ/Δt matches a continuous eigenvalue
    /// within [`PHYSICAL_MATCH`] and |s|Δt ≤ [`PHYSICAL_MAX_SDT`]); the others are
    /// numerical (high FE modes squeezed towards the Nyquist frequency, the annihilated
    /// equilibrium residual, the carried F of generalized-α).
    pub physical: Vec<bool>,
}

/// Builds Φ for `section` at Δt with the control (or without: `None`).
pub fn step_map(
    section: &Section,
    formulation: Formulation,
    dt: f64,
    integrator: Integrator,
    control: Option<&ControlSpec>,
) -> Result<Mat<f64>> {
    step_map_and_loop(section, formulation, dt, integrator, control).map(|(phi, _)| phi)
}

/// The exact one-step map of the integrator with explicit inputs (the open-loop plant of
/// the explicit laws, [`crate::control::sensors`]), unscaled:
/// ```text
/// z_{k+1} = Φ z_k + Γ u_k + Γ_g a_g(t_{k+1}),   u_k = F^{k+1} (the moments of the new level)
/// z = (D, Ḋ, D̈) over the bending DOFs (w, θ of nodes 1 … n)            Newmark
/// z = (D, Ḋ, D̈, F^k, a_g(t_k))                                        generalized-α
/// ```
/// generalized-α carries the previous moments and base acceleration because its load is
/// the two-level (1−α_f) H F^{k+1} + α_f H F^k − M r ((1−α_f) a_g^{k+1} + α_f a_g^k). Its
/// non-zero multipliers are those of [`analyse`] without control: it is the same map.
#[derive(Debug, Clone)]
pub struct DiscretePlant {
    /// Φ (dim × dim).
    pub phi: Mat<f64>,
    /// Γ (dim × r): response to the moments u_k.
    pub gamma: Mat<f64>,
    /// Γ_g (dim × 1): response to a_g(t_{k+1}) [m/s²].
    pub gamma_g: Mat<f64>,
    /// Bending DOFs (2n of them) in the full (u, w, θ) numbering.
    pub bending: Vec<usize>,
    /// Whether the state carries F^k and a_g(t_k) (generalized-α).
    pub carries_f: bool,
}

/// The open-loop [`DiscretePlant`] with moments at the rotation of the mesh nodes `nodes`.
pub fn discrete_plant(
    section: &Section,
    formulation: Formulation,
    dt: f64,
    integrator: Integrator,
    nodes: &[usize],
) -> Result<DiscretePlant> {
    let map = build_map(section, formulation, dt, integrator, None, nodes, true)?;
    let dim = map.phi.nrows();
    let s = &map.scale;
    let phi = Mat::<f64>::from_fn(dim, dim, |i, j| map.phi[(i, j)] * s[j] / s[i]);
    let nu = map.gamma.ncols();
    let r = nodes.len();
    let gamma = Mat::<f64>::from_fn(dim, r, |i, j| map.gamma[(i, j)] / s[i]);
    let gamma_g = Mat::<f64>::from_fn(dim, 1, |i, _| map.gamma[(i, nu - 1)] / s[i]);
    Ok(DiscretePlant {
        phi,
        gamma,
        gamma_g,
        bending: map.bending,
        carries_f: map.carries_f,
    })
}

/// The closed loop with the law of `control` and the base input: (Φ, Γ_g) unscaled over
/// the state of [`DiscretePlant`] (with the law's F), for H2 norms from a_g.
pub fn closed_loop_with_base(
    section: &Section,
    formulation: Formulation,
    dt: f64,
    integrator: Integrator,
    control: &ControlSpec,
) -> Result<DiscretePlant> {
    let map = build_map(
        section,
        formulation,
        dt,
        integrator,
        Some(control),
        &[],
        true,
    )?;
    let dim = map.phi.nrows();
    let s = &map.scale;
    let phi = Mat::<f64>::from_fn(dim, dim, |i, j| map.phi[(i, j)] * s[j] / s[i]);
    let gamma_g = Mat::<f64>::from_fn(dim, 1, |i, _| map.gamma[(i, 0)] / s[i]);
    Ok(DiscretePlant {
        phi,
        gamma: Mat::zeros(dim, 0),
        gamma_g,
        bending: map.bending,
        carries_f: map.carries_f,
    })
}

/// The base-excitation load per unit a_g on the straight pipe, M r over the free DOFs,
/// with r the rigid transverse translation of every node *root included* (the load is
/// −M r a_g; the root's translation couples into node 1 through the first element's mass).
pub fn base_inertia(model: &Model) -> Vec<f64> {
    let mut out = vec![0.0; model.n_dof()];
    for j in 0..model.n_elements() {
        let mr =
            crate::model::element::matvec(&model.element(j).m, &[0.0, 1.0, 0.0, 0.0, 1.0, 0.0]);
        model.scatter_add(&mut out, j, &mr);
    }
    out
}

/// A step map in the scaled state (D, Δt Ḋ, Δt² D̈, F, a_g) with its input columns.
#[derive(Debug, Clone)]
pub(crate) struct Map {
    pub(crate) phi: Mat<f64>,
    pub(crate) gamma: Mat<f64>,
    pub(crate) scale: Vec<f64>,
    pub(crate) a: Mat<f64>,
    pub(crate) bending: Vec<usize>,
    pub(crate) carries_f: bool,
}

/// Φ and the continuous closed-loop matrix A (2n × 2n on (D, Ḋ) of the bending DOFs):
/// A = [0 I; −M⁻¹(K + H G)  −M⁻¹C] with the law's gain G frozen at Δt.
fn step_map_and_loop(
    section: &Section,
    formulation: Formulation,
    dt: f64,
    integrator: Integrator,
    control: Option<&ControlSpec>,
) -> Result<(Mat<f64>, Mat<f64>)> {
    let map = build_map(section, formulation, dt, integrator, control, &[], false)?;
    Ok((map.phi, map.a))
}

/// The second-order system of a step map on its DOFs (the bending DOFs of the mesh, or
/// the coordinates of a reduced model, [`crate::linear::reduced`]):
/// M q̈ + C q̇ + K q = H F − M r a_g, with the law (21) in these coordinates when `qz` is
/// set: F^{k+1} = −κ (QZ)ᵀ q^{k+1} (instantaneous) or −κ (QZ)ᵀ q^k (lagged).
#[derive(Debug, Clone)]
pub(crate) struct MapSystem {
    pub m: Mat<f64>,
    pub c: Mat<f64>,
    pub k: Mat<f64>,
    /// H (n × r): the moments' load.
    pub h: Mat<f64>,
    /// M r (n × 1): the base load per unit a_g.
    pub mr: Mat<f64>,
    /// The law: (QZ) (n × r), κ and the law; `None` for explicit moment inputs.
    pub law: Option<(Mat<f64>, f64, ControlLaw)>,
}

/// QZ of law (21) on the bending DOFs `keep` of the full model (`n_full` DOFs) for Z
/// (bending rows): Q Z with Q the law's state weight (Q* I, or the consistent weighting
/// with its Δt factor), or (G_ref P)ᵀ for the reference weighting (then κ = 1). O(n r).
pub(crate) fn law_qz(s: &ControlSpec, n_full: usize, keep: &[usize], z: &Mat<f64>) -> Mat<f64> {
    let n = keep.len();
    let r = s.r();
    if s.q.reference.is_some() {
        // F = −G_ref P D: qz = (G_ref P)ᵀ on the bending DOFs
        let mut e = vec![0.0; n_full];
        let mut out = Mat::<f64>::zeros(n, r);
        for (ii, &j) in keep.iter().enumerate() {
            e[j] = 1.0;
            for i in 0..r {
                out[(ii, i)] = s.reference_apply(&e, i);
            }
            e[j] = 0.0;
        }
        return out;
    }
    let mut out = Mat::<f64>::zeros(n, r);
    let mut x = vec![0.0; n_full];
    let mut y = vec![0.0; n_full];
    for i in 0..r {
        x.fill(0.0);
        for (ii, &j) in keep.iter().enumerate() {
            x[j] = z[(ii, i)];
        }
        s.apply_q(&x, &mut y);
        for (ii, &j) in keep.iter().enumerate() {
            out[(ii, i)] = y[j] * s.q.law_scale;
        }
    }
    out
}

/// The law's κ: 1 for the reference weighting (its gain holds Q*/W), else (1 − α_f)/w.
pub(crate) fn law_kappa(s: &ControlSpec, integrator: Integrator) -> f64 {
    if s.q.reference.is_some() {
        1.0
    } else {
        (1.0 - integrator.alphas().1) / s.w
    }
}

/// The one builder of the step maps: with the law of `control`, or (without it) with
/// explicit moment inputs at `inputs` (mesh nodes); `with_base` adds the base input (and,
/// for generalized-α, the previous a_g to the state).
#[allow(clippy::too_many_arguments)]
fn build_map(
    section: &Section,
    formulation: Formulation,
    dt: f64,
    integrator: Integrator,
    control: Option<&ControlSpec>,
    inputs: &[usize],
    with_base: bool,
) -> Result<Map> {
    CLOSED_LOOP_MAP.check(section.n_elements)?;
    let c = integrator.coeffs(dt)?.a;
    let (am, af) = integrator.alphas();
    let (wm, wl) = (1.0 - am, 1.0 - af);
    let model = Model::new(*section, formulation);
    let (m_full, c_full, k_full) = model.linear_matrices();
    let keep: Vec<usize> = (0..m_full.nrows()).filter(|i| i % 3 != 0).collect();
    let n = keep.len();
    let pick = |x: &Mat<f64>| Mat::<f64>::from_fn(n, n, |i, j| x[(keep[i], keep[j])]);
    let (m, cm, k) = (pick(&m_full), pick(&c_full), pick(&k_full));
    if let Some(s) = control {
        if s.law.is_explicit() {
            return Err(explicit_law_error(s));
        }
    }
    let nodes: Vec<usize> = match control {
        Some(s) => s.nodes.clone(),
        None => inputs.to_vec(),
    };
    let h = actuator_rows(section, &nodes)?;
    let law = match control {
        Some(s) => {
            let khat =
                &k * faer::Scale(wl) + &m * faer::Scale(wm * c[0]) + &cm * faer::Scale(wl * c[1]);
            let z = khat.partial_piv_lu().solve(&h);
            Some((
                law_qz(s, m_full.nrows(), &keep, &z),
                law_kappa(s, integrator),
                s.law,
            ))
        }
        None => None,
    };
    let mr_full = base_inertia(&model);
    let mr = Mat::<f64>::from_fn(n, 1, |i, _| mr_full[keep[i]]);
    let sys = MapSystem {
        m,
        c: cm,
        k,
        h,
        mr,
        law,
    };
    let mut map = map_from(&sys, dt, integrator, with_base)?;
    map.bending = keep;
    Ok(map)
}

/// The refusal of an explicit law for the map of law (21).
fn explicit_law_error(s: &ControlSpec) -> Error {
    Error::invalid(
        "law",
        format!("{:?}", s.law.name()),
        "\"instantaneous\" or \"lagged\" for the closed-loop map of law (21); an explicit law's loop \
         is Φ − Γ K C of the exported plant (`state_space(...).discretize(...)`)",
    )
}

/// H (2n × r) on the bending DOFs: a unit moment at θ of each node (1 … n).
pub(crate) fn actuator_rows(section: &Section, nodes: &[usize]) -> Result<Mat<f64>> {
    let mut h = Mat::<f64>::zeros(2 * section.n_elements, nodes.len());
    for (i, &node) in nodes.iter().enumerate() {
        if node < 1 || node > section.n_elements {
            return Err(Error::invalid("actuators", node, "mesh nodes of this pipe"));
        }
        // θ of node k: full DOF 3k − 1, bending DOF 2k − 1
        h[(2 * node - 1, i)] = 1.0;
    }
    Ok(h)
}

/// The step map of a [`MapSystem`] at Δt with `integrator` (module docs), in the scaled
/// state (D, Δt Ḋ, Δt² D̈[, F, a_g]); the same code for the full mesh and a reduced model.
pub(crate) fn map_from(
    sys: &MapSystem,
    dt: f64,
    integrator: Integrator,
    with_base: bool,
) -> Result<Map> {
    let c = integrator.coeffs(dt)?.a;
    let (am, af) = integrator.alphas();
    let (wm, wl) = (1.0 - am, 1.0 - af);
    let (m, cm, k, h, mr) = (&sys.m, &sys.c, &sys.k, &sys.h, &sys.mr);
    let n = m.nrows();
    let r = h.ncols();
    let khat = k * faer::Scale(wl) + m * faer::Scale(wm * c[0]) + cm * faer::Scale(wl * c[1]);
    let lu = khat.partial_piv_lu();
    let control = sys.law.is_some();
    let (qz, kappa, law) = match &sys.law {
        Some((qz, kappa, law)) => (qz.clone(), *kappa, *law),
        None => (Mat::<f64>::zeros(n, r), 0.0, ControlLaw::Instantaneous),
    };
    let carries_f = af != 0.0 && r > 0;
    let z = lu.solve(h);
    let s_mat = Mat::<f64>::identity(r, r) + qz.transpose() * &z * faer::Scale(kappa * wl);
    let s_lu = s_mat.partial_piv_lu();
    // The map is built for the scaled state (D, Δt Ḋ, Δt² D̈) (a similarity transform,
    // same multipliers) so that its entries are O(1): the step annihilates the
    // equilibrium residual M D̈ + C Ḋ + K D − R, and those zero multipliers would be
    // badly perturbed in an unscaled, strongly non-normal matrix.
    let rf = if carries_f { r } else { 0 };
    let ra = usize::from(carries_f && with_base);
    let dim = 3 * n + rf + ra;
    let nu = if control { 0 } else { r };
    let nb = usize::from(with_base);
    let mut scale = vec![1.0; dim];
    for i in 0..n {
        scale[n + i] = dt;
        scale[2 * n + i] = dt * dt;
    }
    let mut phi = Mat::<f64>::zeros(dim, dim);
    let mut gamma = Mat::<f64>::zeros(dim, nu + nb);
    for col in 0..dim + nu + nb {
        let mut st = Mat::<f64>::zeros(dim + nu + nb, 1);
        st[(col, 0)] = if col < dim { 1.0 / scale[col] } else { 1.0 };
        let d = st.subrows(0, n).to_owned();
        let v = st.subrows(n, n).to_owned();
        let a = st.subrows(2 * n, n).to_owned();
        let fprev = st.subrows(3 * n, rf).to_owned();
        let ag_prev = if ra > 0 { st[(3 * n + rf, 0)] } else { 0.0 };
        let u = st.subrows(dim, nu).to_owned();
        let ag_new = if nb > 0 { st[(dim + nu, 0)] } else { 0.0 };
        let x = (&d * faer::Scale(c[0]) + &v * faer::Scale(c[2]) + &a * faer::Scale(c[3]))
            * faer::Scale(wm);
        let y = (&d * faer::Scale(c[1]) + &v * faer::Scale(c[4]) + &a * faer::Scale(c[5]))
            * faer::Scale(wl);
        let mut rhat = m * &x + cm * &y;
        if carries_f || am != 0.0 {
            rhat = rhat - m * &a * faer::Scale(am) - (k * &d + cm * &v) * faer::Scale(af);
            if rf > 0 {
                rhat += h * &fprev * faer::Scale(af);
            }
        }
        if with_base {
            rhat -= mr * faer::Scale(wl * ag_new + af * ag_prev);
        }
        let d0 = lu.solve(&rhat);
        let f = if !control {
            u.clone()
        } else if r == 0 || kappa == 0.0 {
            Mat::<f64>::zeros(r, 1)
        } else {
            match law {
                ControlLaw::Instantaneous => {
                    s_lu.solve(&(qz.transpose() * &d0)) * faer::Scale(-kappa)
                }
                ControlLaw::Lagged => (qz.transpose() * &d) * faer::Scale(-kappa),
                ControlLaw::Gain | ControlLaw::External => unreachable!("refused by the callers"),
            }
        };
        let dn = &d0 + &z * &f * faer::Scale(wl);
        let an = (&dn - &d) * faer::Scale(c[0]) - &v * faer::Scale(c[2]) - &a * faer::Scale(c[3]);
        let vn = &v + &a * faer::Scale(c[6]) + &an * faer::Scale(c[7]);
        let out = if col < dim { &mut phi } else { &mut gamma };
        let oc = if col < dim { col } else { col - dim };
        for i in 0..n {
            out[(i, oc)] = dn[(i, 0)];
            out[(n + i, oc)] = vn[(i, 0)] * scale[n + i];
            out[(2 * n + i, oc)] = an[(i, 0)] * scale[2 * n + i];
        }
        for i in 0..rf {
            out[(3 * n + i, oc)] = f[(i, 0)];
        }
        if ra > 0 {
            out[(3 * n + rf, oc)] = ag_new;
        }
    }
    // the continuous loop: F = −G D with G = κ (QZ)ᵀ (the law in terms of the new state)
    let khg = if !control || r == 0 || kappa == 0.0 {
        k.clone()
    } else {
        k + h * qz.transpose() * faer::Scale(kappa)
    };
    let m_lu = m.partial_piv_lu();
    let (mk, mc) = (m_lu.solve(&khg), m_lu.solve(cm));
    let mut a = Mat::<f64>::zeros(2 * n, 2 * n);
    for i in 0..n {
        a[(i, n + i)] = 1.0;
        for j in 0..n {
            a[(n + i, j)] = -mk[(i, j)];
            a[(n + i, n + j)] = -mc[(i, j)];
        }
    }
    Ok(Map {
        phi,
        gamma,
        scale,
        a,
        bending: vec![],
        carries_f,
    })
}

/// Multipliers and spectral radius of the closed-loop step map.
pub fn analyse(
    section: &Section,
    formulation: Formulation,
    dt: f64,
    integrator: Integrator,
    control: Option<&ControlSpec>,
) -> Result<ClosedLoop> {
    let (phi, a) = step_map_and_loop(section, formulation, dt, integrator, control)?;
    classify(&phi, &a, dt)
}

/// The multipliers of a step map `phi` (scaled state), the eigenvalues of its continuous
/// loop `a`, and which multipliers are physical ([`ClosedLoop::physical`]).
pub(crate) fn classify(phi: &Mat<f64>, a: &Mat<f64>, dt: f64) -> Result<ClosedLoop> {
    for j in 0..phi.ncols() {
        for i in 0..phi.nrows() {
            if !phi[(i, j)].is_finite() {
                return Err(Error::Eigen("non-finite step map (singular K̂?)".into()));
            }
        }
    }
    let mut mu = phi
        .eigenvalues()
        .map_err(|e| Error::Eigen(format!("{e:?}")))?;
    mu.sort_by(|a, b| b.norm().total_cmp(&a.norm()));
    let rho = mu.first().map_or(0.0, |z| z.norm());
    let cont = a
        .eigenvalues()
        .map_err(|e| Error::Eigen(format!("{e:?}")))?;
    let physical = mu
        .iter()
        .map(|z| {
            if z.norm() == 0.0 {
                return false;
            }
            let s = c64::new(z.norm().ln(), z.im.atan2(z.re)) * (1.0 / dt);
            s.norm() * dt <= PHYSICAL_MAX_SDT
                && cont
                    .iter()
                    .any(|c| (s - c).norm() <= PHYSICAL_MATCH * c.norm().max(1e-12))
        })
        .collect();
    Ok(ClosedLoop {
        multipliers: mu,
        spectral_radius: rho,
        continuous: cont,
        physical,
    })
}

/// G_ref = (Q*/W)(1−α_f)(K̂_ref⁻¹ H_ref)ᵀ on the reference mesh (n_ref elements, Δt_ref, the
/// straight pipe at `flow_speed`), r × 3 n_ref row-major (see [`Weighting::Reference`]).
pub fn reference_gain(
    pipe: &Pipe,
    flow_speed: f64,
    formulation: Formulation,
    integrator: Integrator,
    spec: &ControlSpec,
) -> Result<Vec<f64>> {
    use faer::linalg::solvers::Solve;
    let n_ref = Weighting::N_REF as usize;
    let mut p = pipe.clone();
    p.n_elements = n_ref;
    let model = Model::new(p.section(flow_speed), formulation);
    let (m, c, k) = model.linear_matrices();
    let co = integrator.coeffs(Weighting::DT_REF)?.a;
    let (am, af) = integrator.alphas();
    let (wm, wl) = (1.0 - am, 1.0 - af);
    let khat = &k * faer::Scale(wl) + &m * faer::Scale(wm * co[0]) + &c * faer::Scale(wl * co[1]);
    let n = khat.nrows();
    let r = spec.r();
    let stride = pipe.n_elements / n_ref;
    let mut h = faer::Mat::<f64>::zeros(n, r);
    for i in 0..r {
        h[(3 * (spec.nodes[i] / stride) - 1, i)] = 1.0;
    }
    let z = khat.partial_piv_lu().solve(&h);
    let scale = spec.kappa() * wl;
    let mut g = vec![0.0; r * n];
    for i in 0..r {
        for kk in 0..n {
            g[i * n + kk] = scale * z[(kk, i)];
        }
    }
    if g.iter().any(|x| !x.is_finite()) {
        return Err(Error::Eigen(
            "non-finite reference gain (singular K̂_ref)".into(),
        ));
    }
    Ok(g)
}

/// The steady-state Kalman filter of an explicit gain law that measures `outputs`: its
/// predictor runs on the linearised discrete plant of the stepper ([`discrete_plant`] at
/// Δt with the integrator's map, moments at the actuator nodes of `spec`) with the output
/// rows of `outputs` on that plant's bending state, and the filter gain `gain` (n_z × m).
pub fn estimator(
    model: &Model,
    spec: &ControlSpec,
    dt: f64,
    integrator: Integrator,
    outputs: &[Output],
    gain: &Gain,
) -> Result<Estimator> {
    let plant = discrete_plant(
        &model.section,
        model.formulation,
        dt,
        integrator,
        &spec.nodes,
    )?;
    let n_z = plant.phi.nrows();
    let r = spec.r();
    let rows = output_rows(model, outputs)?;
    let n_dof = model.n_dof();
    let m = outputs.len();
    let mut c = vec![0.0; m * n_z];
    for i in 0..m {
        for (jj, &g) in plant.bending.iter().enumerate() {
            c[i * n_z + jj] = rows[i * n_dof + g];
        }
    }
    let phi = (0..n_z * n_z)
        .map(|k| plant.phi[(k / n_z, k % n_z)])
        .collect();
    let gamma = (0..n_z * r).map(|k| plant.gamma[(k / r, k % r)]).collect();
    Ok(Estimator::new(phi, gamma, c, gain))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::params::Pipe;

    #[test]
    fn uncontrolled_map_matches_linear_stability() {
        // Without control the map is the Newmark (trapezoidal) image of the linear
        // problem: |μ| > 1 exactly when a mode has Re λ > 0.
        let p = Pipe::lin_tsai_1997();
        let nm = Integrator::Newmark(crate::numerics::newmark::NewmarkParams::default());
        let s18 = analyse(&p.section(18.0), Formulation::Paper, 1e-3, nm, None).unwrap();
        let s22 = analyse(&p.section(22.0), Formulation::Paper, 1e-3, nm, None).unwrap();
        assert!(
            s18.spectral_radius <= 1.0 + MULTIPLIER_TOL,
            "{}",
            s18.spectral_radius
        );
        assert!(s22.spectral_radius > 1.0 + 1e-4, "{}", s22.spectral_radius);
        // growth rate ln ρ / Δt ≈ the most unstable Re λ
        let lam = crate::linear::bending_eigenvalues(&p.section(22.0)).unwrap();
        let re = lam.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max);
        let rate = s22.spectral_radius.ln() / 1e-3;
        assert!((rate / re - 1.0).abs() < 1e-2, "{rate} vs {re}");
    }

    /// The exported plant is the same map: its non-zero multipliers are those of
    /// [`analyse`] without control (Newmark and generalized-α), and its moment column is
    /// the response of one step to a unit moment (Γ = Φ-free part).
    #[test]
    fn discrete_plant_has_the_open_loop_multipliers() {
        let p = Pipe::lin_tsai_1997();
        let sec = p.section(22.0);
        for integ in [
            Integrator::Newmark(crate::numerics::newmark::NewmarkParams::default()),
            Integrator::parse("generalized_alpha", 0.0, 0.0, 0.9).unwrap(),
        ] {
            let plant = discrete_plant(&sec, Formulation::Paper, 1e-3, integ, &[5]).unwrap();
            let cl = analyse(&sec, Formulation::Paper, 1e-3, integ, None).unwrap();
            // eigenvalues of the similar map on (D, Δt Ḋ, Δt² D̈, …), whose entries are O(1)
            let nb = plant.bending.len();
            let dim = plant.phi.nrows();
            let sc = |i: usize| match i / nb {
                1 => 1e-3,
                2 => 1e-6,
                _ => 1.0,
            };
            let phi_s = Mat::<f64>::from_fn(dim, dim, |i, j| plant.phi[(i, j)] * sc(i) / sc(j));
            let mu = phi_s.eigenvalues().unwrap();
            let big: Vec<c64> = mu.into_iter().filter(|z| z.norm() > 1e-7).collect();
            let reference: Vec<&c64> = cl.multipliers.iter().filter(|z| z.norm() > 1e-7).collect();
            assert_eq!(big.len(), reference.len());
            for z in reference {
                let d = big
                    .iter()
                    .map(|w| (w - z).norm())
                    .fold(f64::INFINITY, f64::min);
                assert!(d <= 1e-9 * z.norm(), "{z:?}: {d:e}");
            }
            assert_eq!(plant.gamma.ncols(), 1);
            assert_eq!(plant.carries_f, integ.alphas().1 != 0.0);
        }
    }
}
