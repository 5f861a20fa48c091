//! Large static deflection by fictitious loads (Kohnke 1978, the paper's ref. \[17\]).
//!
//! Equilibrium under a transverse dead tip force P at v = 0:
//! ```text
//! r(D) = K(θ(D)) D − R_f(θ(D)) − P e_tip = Σ_j T_jᵀ k_p (T_j D_j − d_rigid(θ_j)) − P e_tip = 0
//! ```
//! Kohnke's plain fixed point D ← K(θ)⁻¹(P + R_f(θ)) stalls beyond PL²/EI ≈ 3, so this
//! solves r(D) = 0 by Newton's method.
//!
//! The loads of [`crate::model::loads`] add to r: the weight −F_g per element and the
//! end load −F(θ_L) on the tip node (dead or follower, with −∂F/∂θ_L in the tangent);
//! the load stepping steps it with the tip force or the prescribed tip w (beyond a dead
//! end load's buckling load the post-buckled shape is found through the tip w whose
//! transverse reaction vanishes: the held tip keeps Newton off the straight, unstable
//! equilibrium).
//!
//! **Element forces in natural form.** k_p annihilates rigid motion and the chord angle
//! makes the two local transverse displacements equal, so the element force
//! T_jᵀ k_p (T_j D_j − d_rigid) is, exactly, a function of three deformations: the
//! chord stretch ρ − l and the end rotations β₁,₂ = φ₁,₂ − θ_j relative to the chord:
//! ```text
//! N = EA (ρ − l)/l,   M₁ = EI (4β₁ + 2β₂)/l,   M₂ = EI (2β₁ + 4β₂)/l,   V = (M₁ + M₂)/l
//! r_j = N g + V b + M₁ e₃ + M₂ e₆,   g = (−c, −s, 0, c, s, 0),   b = (−s, c, 0, s, −c, 0)
//! ```
//! (c, s = cos θ_j, sin θ_j; ρ − l = (2lΔu + Δu² + Δw²)/(ρ + l) without cancellation).
//! Built like this, the forces of each element balance exactly whatever the round-off
//! in its deformations, which is the round-off ε|D| of the nodal differences Δu, Δw: it
//! acts like a perturbation of D by ε|D| and no more. Multiplying k_p by the six local
//! displacements instead rounds each local force on its own, which leaves unbalanced
//! forces of up to 12EI ε L/l³ per node (1 % of the tip force of a 0.05 m start on the
//! paper's pipe at 10 000 elements).
//!
//! **Tangent.** With ∂ρ/∂D = g and ∂θ/∂D = h = −b/ρ, the exact Jacobian of r_j is
//! ```text
//! J_j = (EA/l) g gᵀ + (EI/l²) b (6e₃ + 6e₆ − 12h)ᵀ + (EI/l) e₃ (4e₃ + 2e₆ − 6h)ᵀ
//!     + (EI/l) e₆ (2e₃ + 4e₆ − 6h)ᵀ + (V g − N b) hᵀ
//! ```
//! assembled in band storage (half-bandwidth 5) and factorised by the band LU of
//! [`crate::numerics::banded`]: O(n) per Newton iteration. The rotation unknowns are scaled by the
//! element length (row and column), which brings the bending block to the single scale
//! EI/l³ on every mesh. The cantilever's stiffness has a condition number of order n⁴,
//! so the band solve alone is accurate to about 1e-13 n⁴ relative (10 % at 10 000
//! elements); each solve is therefore refined against J x computed element by element in
//! the same natural form, which restores Newton's quadratic convergence.
//!
//! **Convergence.** The Newton step is measured as max(|δu|, |δw|, L|δφ|)/L, one relative
//! tolerance for u, w and φ: converged below 1e-13, or once it stops contracting below
//! 1e-9 (round-off).
//!
//! **Nested iteration.** From the straight pipe, Newton's reach shrinks as the mesh
//! grows (at PL²/EI ≈ 2 load stepping took 23 iterations at 10 elements, 137 at 10 000).
//! So the load is stepped on a mesh of at most 64 elements only, and each mesh four times
//! finer starts from the last one's shape, whose discretisation error, O(1/n²), is well
//! within reach: 2–4 Newton iterations on the requested mesh at any size, O(n) in all.
//!
//! **Requested tip w** ([`solve_tip_w`]): the tip w is prescribed (displacement control):
//! its row and column leave the system, and the tip force is the reaction, taken from the
//! root element by equilibrium of the free nodes. There is no outer search over P, the
//! tip w is exact, and the elastica has no limit point in w.

use crate::error::{check_finite, Error, Result};
use crate::model::assembly::Model;
use crate::model::element::{matvec, Mat6, Vec6};
use crate::model::params::Pipe;
use crate::model::transform::{to_global, to_local};
use crate::numerics::banded::BandLu;

/// Newton iterations allowed per load increment.
const NEWTON_MAX: usize = 30;
/// Converged once the relative Newton step max(|δu|, |δw|, L|δφ|)/L is below this …
const STEP_TOL: f64 = 1e-13;
/// … or once it is below this and no longer contracts (the round-off floor).
const STALL_TOL: f64 = 1e-9;
/// Refinement steps of each Newton solve (see `newton`) at most, and the relative
/// correction at which they stop.
const REFINE_MAX: usize = 4;
const REFINE_TOL: f64 = 1e-6;
/// The coarsest mesh of the nested iteration (see `solve`).
const COARSEST: usize = 64;
/// Failed increments (each halves the increment) before giving up.
const MAX_REJECTED: usize = 40;

/// Work done by a static solve.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StaticStats {
    /// Meshes of the nested iteration (1: the requested mesh only).
    pub levels: usize,
    /// Accepted load (or tip displacement) increments, over all levels (a level started
    /// from the coarser one counts one).
    pub increments: usize,
    /// Rejected increments (Newton failed; the increment was halved).
    pub rejected: usize,
    /// Newton iterations (each one band factorisation), accepted or not.
    pub newton_iterations: usize,
    /// Newton iterations on the requested mesh (the finest level).
    pub finest_newton_iterations: usize,
    /// Band solves (one per Newton iteration plus its refinement steps).
    pub linear_solves: usize,
}

/// A static equilibrium: the tip force, the displacements and the work done.
#[derive(Debug, Clone, PartialEq)]
pub struct StaticSolution {
    /// Transverse dead tip force P \[N\].
    pub tip_force: f64,
    /// Nodal (u, w, θ) of nodes 1 … n [m, m, rad].
    pub displacement: Vec<f64>,
    /// Counters.
    pub stats: StaticStats,
}

/// The deformation state of one element (see the module docs): chord direction and
/// length, and the natural forces N, M₁, M₂, V.
#[derive(Debug, Clone, Copy, Default)]
struct ElementState {
    c: f64,
    s: f64,
    rho: f64,
    n: f64,
    m1: f64,
    m2: f64,
    v: f64,
}

impl ElementState {
    /// Element j at the displacements `d`.
    #[inline]
    fn new(model: &Model, d: &[f64], j: usize) -> Self {
        let l = model.l;
        let e = model.gather(d, j);
        let a = model.chord_angle(d, j);
        let (du, dw) = (e[3] - e[0], e[4] - e[1]);
        let rho = (l + du).hypot(dw);
        let stretch = (2.0 * l * du + du * du + dw * dw) / (rho + l);
        let (b1, b2) = (e[2] - a.theta, e[5] - a.theta);
        let ei_l = model.section.ei / l;
        let m1 = ei_l * (4.0 * b1 + 2.0 * b2);
        let m2 = ei_l * (2.0 * b1 + 4.0 * b2);
        ElementState {
            c: a.cos,
            s: a.sin,
            rho,
            n: model.section.ea / l * stretch,
            m1,
            m2,
            v: (m1 + m2) / l,
        }
    }
    /// The chord direction g = ∂ρ/∂D and normal b = −ρ ∂θ/∂D.
    #[inline]
    fn g_b(&self) -> (Vec6, Vec6) {
        let (c, s) = (self.c, self.s);
        ([-c, -s, 0.0, c, s, 0.0], [-s, c, 0.0, s, -c, 0.0])
    }
    /// Internal force r_j = N g + V b + M₁ e₃ + M₂ e₆ (global DOF order).
    #[inline]
    fn force(&self) -> Vec6 {
        let (g, b) = self.g_b();
        let mut r: Vec6 = std::array::from_fn(|i| self.n * g[i] + self.v * b[i]);
        r[2] += self.m1;
        r[5] += self.m2;
        r
    }
    /// The tangent J_j x for element DOFs `x`, in the same natural form as the force:
    /// differences of nodal values first, stiffnesses after.
    #[inline]
    fn apply(&self, model: &Model, x: &Vec6) -> Vec6 {
        let l = model.l;
        let (ea_l, ei_l) = (model.section.ea / l, model.section.ei / l);
        let (g, b) = self.g_b();
        let (du, dw) = (x[3] - x[0], x[4] - x[1]);
        let d_rho = self.c * du + self.s * dw;
        let d_theta = (self.c * dw - self.s * du) / self.rho;
        let dm1 = ei_l * (4.0 * x[2] + 2.0 * x[5] - 6.0 * d_theta);
        let dm2 = ei_l * (2.0 * x[2] + 4.0 * x[5] - 6.0 * d_theta);
        let (dn, dv) = (ea_l * d_rho, (dm1 + dm2) / l);
        let mut out: Vec6 = std::array::from_fn(|i| {
            g[i] * (dn + self.v * d_theta) + b[i] * (dv - self.n * d_theta)
        });
        out[2] += dm1;
        out[5] += dm2;
        out
    }
    /// The tangent J_j as a matrix (module docs).
    fn tangent(&self, model: &Model) -> Mat6 {
        let l = model.l;
        let (ea_l, ei_l) = (model.section.ea / l, model.section.ei / l);
        let (g, b) = self.g_b();
        let h: Vec6 = std::array::from_fn(|i| -b[i] / self.rho);
        // rows of dM₁, dM₂, dV as functions of dD
        let mut dm1: Vec6 = std::array::from_fn(|q| -6.0 * ei_l * h[q]);
        let mut dm2 = dm1;
        dm1[2] += 4.0 * ei_l;
        dm1[5] += 2.0 * ei_l;
        dm2[2] += 2.0 * ei_l;
        dm2[5] += 4.0 * ei_l;
        let dv: Vec6 = std::array::from_fn(|q| (dm1[q] + dm2[q]) / l);
        let geo: Vec6 = std::array::from_fn(|i| self.v * g[i] - self.n * b[i]);
        let mut t = [[0.0; 6]; 6];
        for p in 0..6 {
            for q in 0..6 {
                t[p][q] = ea_l * g[p] * g[q] + b[p] * dv[q] + geo[p] * h[q];
            }
        }
        for q in 0..6 {
            t[2][q] += dm1[q];
            t[5][q] += dm2[q];
        }
        t
    }
}

/// What holds the tip: a dead force, or a prescribed transverse displacement.
#[derive(Debug, Clone, Copy)]
enum Load {
    Force(f64),
    TipW(f64),
}

/// Buffers of one static solve.
struct Workspace {
    states: Vec<ElementState>,
    /// Internal force Σ_j r_j at the current iterate.
    r: Vec<f64>,
    /// Newton increment (unscaled) and the linear residual / correction.
    x: Vec<f64>,
    y: Vec<f64>,
    /// Unknown scaling: 1 for u, w; l for φ.
    scale: Vec<f64>,
    jac: BandLu,
    /// The share of the end load applied (load stepping under a tip force), 1 otherwise.
    end_scale: f64,
}

impl Workspace {
    fn new(model: &Model) -> Self {
        let n = model.n_dof();
        let scale = (0..n)
            .map(|i| if i % 3 == 2 { model.l } else { 1.0 })
            .collect();
        Workspace {
            states: vec![ElementState::default(); model.n_elements()],
            r: vec![0.0; n],
            x: vec![0.0; n],
            y: vec![0.0; n],
            scale,
            jac: BandLu::new(n, 5, 5),
            end_scale: 1.0,
        }
    }

    /// Element states and the internal force at `d`, and the scaled tangent S J S in
    /// `jac` with row and column `fixed` replaced by the identity. With gravity and
    /// springs ([`crate::model::params::Extras`]) the force is r − F_g + k_s D (the weight a dead
    /// load, see [`weight`]) and the tangent includes their derivatives.
    fn assemble(&mut self, model: &Model, d: &[f64], fixed: Option<usize>) {
        self.r.fill(0.0);
        self.jac.clear();
        let gravity = crate::model::loads::has_body_load(&model.section);
        for j in 0..model.n_elements() {
            let st = ElementState::new(model, d, j);
            self.states[j] = st;
            let mut f = st.force();
            let mut t = st.tangent(model);
            if gravity {
                let (fg, dfg) = weight(model, j, st.c, st.s);
                let h: Vec6 = std::array::from_fn(|i| -st.g_b().1[i] / st.rho);
                for p in 0..6 {
                    f[p] -= fg[p];
                    for q in 0..6 {
                        t[p][q] -= dfg[p] * h[q];
                    }
                }
            }
            model.scatter_add(&mut self.r, j, &f);
            for p in 0..6 {
                let Some(gp) = Model::dof(j, p) else { continue };
                if Some(gp) == fixed {
                    continue;
                }
                for q in 0..6 {
                    let Some(gq) = Model::dof(j, q) else { continue };
                    if Some(gq) != fixed {
                        self.jac
                            .add(gp, gq, self.scale[gp] * t[p][q] * self.scale[gq]);
                    }
                }
            }
        }
        for &(node, k_w, k_theta) in model.section.extras.springs.as_slice() {
            let b = 3 * node - 3;
            for (i, k) in [(b, k_w), (b + 1, k_w), (b + 2, k_theta)] {
                self.r[i] += k * d[i];
                if Some(i) != fixed {
                    self.jac.add(i, i, self.scale[i] * k * self.scale[i]);
                }
            }
        }
        // the end load on the tip node, −F(θ_L) in the force, −∂F/∂θ_L in the tangent
        let tip = d.len() - 3;
        if let Some((f, df)) = crate::model::loads::tip_force(&model.section, d[tip + 2]) {
            for a in 0..2 {
                self.r[tip + a] -= self.end_scale * f[a];
                if Some(tip + a) != fixed {
                    let v = -self.end_scale * df[a];
                    self.jac.add(
                        tip + a,
                        tip + 2,
                        self.scale[tip + a] * v * self.scale[tip + 2],
                    );
                }
            }
        }
        if let Some(t) = fixed {
            self.jac.add(t, t, 1.0);
        }
    }
}

impl Workspace {
    /// Whether a dead compressive end load acts (its straight pipe can buckle).
    fn buckles(&self, model: &Model) -> bool {
        let x = &model.section.extras;
        x.end_load > 0.0 && x.end_load_kind == crate::model::params::EndLoadKind::Dead
    }

    /// Whether the equilibrium `d` is unstable under a conservative compressive end load:
    /// its symmetric tangent (assembled again) has a pivot ≤ 0 in elimination without
    /// interchanges, which gives its inertia. Beyond a dead end load's buckling load Newton
    /// from a nearly straight guess converges to the straight, unstable branch: the load
    /// stepping then takes a smaller increment, and follows the branch that the
    /// imperfection (a tip force) leads to.
    fn unstable(&mut self, model: &Model, d: &[f64], fixed: Option<usize>) -> bool {
        if !self.buckles(model) {
            return false;
        }
        self.assemble(model, d, fixed);
        const B: usize = 5;
        let n = self.jac.n();
        // row i holds columns i − B … i + B at a[i][j + B − i]
        let mut a = vec![[0.0; 2 * B + 1]; n];
        for (i, row) in a.iter_mut().enumerate() {
            for j in i.saturating_sub(B)..(i + B + 1).min(n) {
                row[j + B - i] = self.jac.get(i, j);
            }
        }
        for k in 0..n {
            let pivot = a[k][B];
            if pivot <= 0.0 {
                return true;
            }
            for i in k + 1..(k + B + 1).min(n) {
                let f = a[i][k + B - i] / pivot;
                if f != 0.0 {
                    for j in k..(k + B + 1).min(n) {
                        a[i][j + B - i] -= f * a[k][j + B - k];
                    }
                }
            }
        }
        false
    }
}

/// The weight of element j in global co-ordinates, F_g = Tᵀ m T r_g with
/// r_g = (g_x, 0, 0, g_x, 0, 0) (the consistent dead load of the rotated element, its
/// share of the tip mass included: the load −M r of [`Model::rigid_load`] at a_w = 0),
/// and its derivative in the chord angle, dF_g/dθ = perp_t(F_g) + Tᵀ m perp(T r_g).
fn weight(model: &Model, j: usize, c: f64, s: f64) -> (Vec6, Vec6) {
    let m = &model.element(j).m;
    let r = model.rigid_load(0.0).map(|x| -x);
    let tr = to_local(c, s, &r);
    let f = to_global(c, s, &matvec(m, &tr));
    let perp = |y: &Vec6| [y[1], -y[0], 0.0, y[4], -y[3], 0.0];
    let d2 = to_global(c, s, &matvec(m, &perp(&tr)));
    let df: Vec6 = std::array::from_fn(|i| {
        let pt = [-f[1], f[0], 0.0, -f[4], f[3], 0.0];
        pt[i] + d2[i]
    });
    (f, df)
}

/// `out` = J x, element by element in natural form (no assembled entry of size 12EI/l³
/// multiplies a nodal value of size L), with the element states of the last assembly.
fn apply_tangent(
    model: &Model,
    states: &[ElementState],
    d: &[f64],
    end_scale: f64,
    x: &[f64],
    out: &mut [f64],
) {
    out.fill(0.0);
    let gravity = crate::model::loads::has_body_load(&model.section);
    for (j, st) in states.iter().enumerate() {
        let xe = model.gather(x, j);
        let mut y = st.apply(model, &xe);
        if gravity {
            let (_, dfg) = weight(model, j, st.c, st.s);
            let b = st.g_b().1;
            let dth: f64 = (0..6).map(|q| -b[q] / st.rho * xe[q]).sum();
            for p in 0..6 {
                y[p] -= dfg[p] * dth;
            }
        }
        model.scatter_add(out, j, &y);
    }
    for &(node, k_w, k_theta) in model.section.extras.springs.as_slice() {
        let b = 3 * node - 3;
        for (i, k) in [(b, k_w), (b + 1, k_w), (b + 2, k_theta)] {
            out[i] += k * x[i];
        }
    }
    let tip = d.len() - 3;
    if let Some((_, df)) = crate::model::loads::tip_force(&model.section, d[tip + 2]) {
        for a in 0..2 {
            out[tip + a] -= end_scale * df[a] * x[tip + 2];
        }
    }
}

/// The relative size max(|u|, |w|, L|φ|)/L of an increment (u, w, φ per node); NaN if
/// any entry is NaN.
fn relative_size(x: &[f64], len: f64) -> f64 {
    let mut m: f64 = 0.0;
    for (i, v) in x.iter().enumerate() {
        let r = if i % 3 == 2 { v.abs() } else { v.abs() / len };
        if r.is_nan() {
            return f64::NAN;
        }
        m = m.max(r);
    }
    m
}

/// Newton's method from `d` to equilibrium under `load`; `false` (with `d` unusable) if
/// it fails. Under a prescribed tip w the first iteration is the tangent predictor (the
/// tip moves there, the rest follows linearly).
///
/// Each linear solve J x = −r is refined against J x computed element by element: the
/// band LU of the assembled J has a backward error of ε‖J‖ entrywise, which for a
/// cantilever's stiffness (condition ~ n⁴) is a relative error of about 1e-13 n⁴ in x,
/// 10 % at 10 000 elements; the element-wise product only carries round-off equivalent
/// to perturbing x by ε|x|, so refinement recovers the exact Newton step.
fn newton(
    model: &Model,
    d: &mut [f64],
    load: Load,
    ws: &mut Workspace,
    stats: &mut StaticStats,
) -> bool {
    let n = d.len();
    let tip = n - 2;
    let len = model.section.length;
    let fixed = match load {
        Load::Force(_) => None,
        Load::TipW(_) => Some(tip),
    };
    let mut prev = f64::INFINITY;
    for _ in 0..NEWTON_MAX {
        stats.newton_iterations += 1;
        ws.assemble(model, d, fixed);
        if let Load::Force(p) = load {
            ws.r[tip] -= p;
        }
        if !ws.jac.factor() {
            return false;
        }
        ws.x.fill(0.0);
        if let Load::TipW(w) = load {
            ws.x[tip] = w - d[tip];
        }
        let mut prev_corr = f64::INFINITY;
        for _ in 0..=REFINE_MAX {
            stats.linear_solves += 1;
            apply_tangent(model, &ws.states, d, ws.end_scale, &ws.x, &mut ws.y);
            for i in 0..n {
                ws.y[i] = -(ws.r[i] + ws.y[i]) * ws.scale[i];
            }
            if let Some(t) = fixed {
                ws.y[t] = 0.0;
            }
            ws.jac.solve(&mut ws.y);
            for i in 0..n {
                ws.y[i] *= ws.scale[i];
                ws.x[i] += ws.y[i];
            }
            let corr = relative_size(&ws.y, len);
            if !corr.is_finite() {
                return false;
            }
            if corr <= REFINE_TOL * relative_size(&ws.x, len)
                || corr <= STEP_TOL
                || corr > 0.5 * prev_corr
            {
                break;
            }
            prev_corr = corr;
        }
        let step = relative_size(&ws.x, len);
        if step.is_nan() || step > 1.0 {
            return false;
        }
        for i in 0..n {
            d[i] += ws.x[i];
        }
        if step <= STEP_TOL || (step <= STALL_TOL && step > 0.5 * prev) {
            return true;
        }
        prev = step;
    }
    false
}

/// Load stepping from zero to `load` on one mesh: the increment doubles after each
/// success and halves after each failure; each increment starts from the secant
/// extrapolation of the last two equilibria.
fn continuation(
    model: &Model,
    load: Load,
    ws: &mut Workspace,
    stats: &mut StaticStats,
) -> Result<Vec<f64>> {
    let n = model.n_dof();
    let mut d = vec![0.0; n];
    let mut last = vec![0.0; n];
    let mut trial = vec![0.0; n];
    let (mut done, mut last_done, mut inc): (f64, f64, f64) = (0.0, 0.0, 1.0);
    let mut rejected = 0;
    while done < 1.0 {
        let target = (done + inc).min(1.0);
        let ratio = if done > last_done {
            (target - done) / (done - last_done)
        } else {
            0.0
        };
        for i in 0..n {
            trial[i] = d[i] + ratio * (d[i] - last[i]);
        }
        let at = match load {
            Load::Force(p) => Load::Force(target * p),
            Load::TipW(w) => Load::TipW(target * w),
        };
        // the end load is stepped with the tip force or the prescribed tip w
        ws.end_scale = target;
        let fixed = match load {
            Load::Force(_) => None,
            Load::TipW(_) => Some(n - 2),
        };
        // (and, under a tip force, on the side it pushes to: the path connected to the
        // unloaded pipe; the mirror branch is reached only by a jump)
        let converged = newton(model, &mut trial, at, ws, stats);
        let wrong_side = match at {
            Load::Force(p) => ws.buckles(model) && p * trial[n - 2] < 0.0,
            Load::TipW(_) => false,
        };
        let ok = converged && !(wrong_side || ws.unstable(model, &trial, fixed));
        ws.end_scale = 1.0;
        if ok {
            std::mem::swap(&mut last, &mut d);
            std::mem::swap(&mut d, &mut trial);
            (last_done, done) = (done, target);
            stats.increments += 1;
            inc = (2.0 * inc).min(1.0);
        } else {
            inc *= 0.5;
            stats.rejected += 1;
            rejected += 1;
            if rejected > MAX_REJECTED {
                let what = match load {
                    Load::Force(p) => format!("tip force {p} N"),
                    Load::TipW(w) => format!("tip w {w} m"),
                };
                return Err(Error::NotConverged {
                    what: "static deflection",
                    detail: format!(
                        "{} elements: reached {done} of {what} after {} Newton iterations",
                        model.n_elements(),
                        stats.newton_iterations
                    ),
                });
            }
        }
    }
    Ok(d)
}

/// The meshes of the nested iteration, coarsest first: n, ⌈n/4⌉, ⌈n/16⌉, … down to
/// [`COARSEST`] elements or fewer.
fn mesh_levels(n: usize) -> Vec<usize> {
    let mut levels = vec![n];
    while *levels.last().unwrap() > COARSEST {
        let m = levels.last().unwrap().div_ceil(4);
        levels.push(m);
    }
    levels.reverse();
    levels
}

/// The displacements `d` of `coarse` carried to the nodes of `fine`: the centre line
/// (s + u, w)(s) as the cubic Hermite curve through the coarse nodes with tangents
/// (ρ/l)(cos φ, sin φ) (φ the nodal rotation, ρ/l the mean stretch of the adjacent
/// elements), and φ at a fine node the direction of that curve.
fn interpolate(coarse: &Model, d: &[f64], fine: &Model) -> Vec<f64> {
    let nc = coarse.n_elements();
    let lc = coarse.l;
    let node = |k: usize| -> (f64, f64, f64) {
        if k == 0 {
            (0.0, 0.0, 0.0)
        } else {
            let b = 3 * k - 3;
            (k as f64 * lc + d[b], d[b + 1], d[b + 2])
        }
    };
    let stretch: Vec<f64> = (0..nc)
        .map(|j| {
            let e = coarse.gather(d, j);
            (lc + e[3] - e[0]).hypot(e[4] - e[1]) / lc
        })
        .collect();
    let tangent = |k: usize| -> (f64, f64) {
        let (_, _, phi) = node(k);
        let m = match k {
            0 => stretch[0],
            k if k == nc => stretch[nc - 1],
            k => 0.5 * (stretch[k - 1] + stretch[k]),
        };
        (m * phi.cos(), m * phi.sin())
    };
    let nf = fine.n_elements();
    let mut out = vec![0.0; 3 * nf];
    for k in 1..=nf {
        let s = k as f64 * fine.l;
        let e = ((s / lc) as usize).min(nc - 1);
        let t = (s - e as f64 * lc) / lc;
        let ((x0, w0, p0), (x1, w1, p1)) = (node(e), node(e + 1));
        let ((tx0, tw0), (tx1, tw1)) = (tangent(e), tangent(e + 1));
        let (t2, t3) = (t * t, t * t * t);
        let (h00, h10, h01, h11) = (
            2.0 * t3 - 3.0 * t2 + 1.0,
            t3 - 2.0 * t2 + t,
            -2.0 * t3 + 3.0 * t2,
            t3 - t2,
        );
        let (g00, g10, g01, g11) = (
            6.0 * t2 - 6.0 * t,
            3.0 * t2 - 4.0 * t + 1.0,
            -6.0 * t2 + 6.0 * t,
            3.0 * t2 - 2.0 * t,
        );
        let x = h00 * x0 + h10 * lc * tx0 + h01 * x1 + h11 * lc * tx1;
        let w = h00 * w0 + h10 * lc * tw0 + h01 * w1 + h11 * lc * tw1;
        let dx = g00 * x0 + g10 * lc * tx0 + g01 * x1 + g11 * lc * tx1;
        let dw = g00 * w0 + g10 * lc * tw0 + g01 * w1 + g11 * lc * tw1;
        // the branch of atan2 nearest the linear interpolation of the nodal rotations
        let near = (1.0 - t) * p0 + t * p1;
        let raw = dw.atan2(dx);
        let tau = std::f64::consts::TAU;
        let b = 3 * k - 3;
        out[b] = x - s;
        out[b + 1] = w;
        out[b + 2] = raw + tau * ((near - raw) / tau).round();
    }
    // the tip is a node of both meshes: keep it exactly
    let (tc, tf) = (3 * nc - 3, 3 * nf - 3);
    out[tf..tf + 3].copy_from_slice(&d[tc..tc + 3]);
    out
}

/// The equilibrium under `load` on the mesh of `pipe`, by nested iteration: load
/// stepping on a mesh of at most [`COARSEST`] elements, then Newton on meshes four times
/// finer in turn, each started from the last one's shape ([`interpolate`]), whose
/// discretisation error, O(1/n²), is well inside Newton's reach. (From the straight pipe
/// Newton's reach shrinks as the mesh grows: at 10 000 elements and PL²/EI ≈ 2 it took
/// 137 iterations in load steps, against 23 at 10 elements.) A level whose Newton fails
/// falls back to load stepping on that level.
fn solve(pipe: &Pipe, load: Load) -> Result<StaticSolution> {
    let mut stats = StaticStats::default();
    let mut prev: Option<(Model, Vec<f64>)> = None;
    // springs sit on nodes of the requested mesh only: no nested iteration with them
    let levels = if pipe.springs.is_empty() {
        mesh_levels(pipe.n_elements)
    } else {
        vec![pipe.n_elements]
    };
    for ne in levels {
        let mut p = pipe.clone();
        p.n_elements = ne;
        let model = Model::new(p.section(0.0), crate::model::assembly::Formulation::Paper);
        let mut ws = Workspace::new(&model);
        let before = stats.newton_iterations;
        let d = match &prev {
            Some((coarse, dc)) => {
                let mut d = interpolate(coarse, dc, &model);
                if newton(&model, &mut d, load, &mut ws, &mut stats) {
                    stats.increments += 1;
                    d
                } else {
                    stats.rejected += 1;
                    continuation(&model, load, &mut ws, &mut stats)?
                }
            }
            None => continuation(&model, load, &mut ws, &mut stats)?,
        };
        stats.levels += 1;
        stats.finest_newton_iterations = stats.newton_iterations - before;
        prev = Some((model, d));
    }
    let (model, d) = prev.expect("at least one mesh level");
    let tip_force = match load {
        Load::Force(p) => p,
        Load::TipW(_)
            if crate::model::loads::acts_at_rest(&model.section) || !pipe.springs.is_empty() =>
        {
            // with the weight and springs on the free nodes, the tip's own residual
            let mut ws = Workspace::new(&model);
            ws.assemble(&model, &d, None);
            ws.r[d.len() - 2]
        }
        Load::TipW(_) => {
            // The reaction: by equilibrium of the free nodes, the w force that element 0
            // exerts on the root. (The tip element's shear would do as well in exact
            // arithmetic, but its chord angle carries round-off ε L / l.)
            let r = ElementState::new(&model, &d, 0).force();
            -r[1]
        }
    };
    Ok(StaticSolution {
        tip_force,
        displacement: d,
        stats,
    })
}

/// The small-deflection cantilever shape under a tip force, scaled to tip w = `tip_w`:
/// w(x) = tip_w x²(3L − x)/(2L³), θ = w', u = 0 (Euler–Bernoulli). A cheap start for
/// small-amplitude runs and benchmarks; large starts use [`deflection_with_tip_w`].
pub fn linear_tip_shape(pipe: &Pipe, tip_w: f64) -> Vec<f64> {
    let (n, l) = (pipe.n_elements, pipe.length);
    let mut d = vec![0.0; 3 * n];
    for k in 1..=n {
        let x = k as f64 * l / n as f64;
        d[3 * k - 2] = tip_w * x * x * (3.0 * l - x) / (2.0 * l.powi(3));
        d[3 * k - 1] = tip_w * 3.0 * x * (2.0 * l - x) / (2.0 * l.powi(3));
    }
    d
}

/// Nodal (u, w, θ) of nodes 1 … n under a transverse dead tip force `tip_force` \[N\] at v = 0.
pub fn static_deflection(pipe: &Pipe, tip_force: f64) -> Result<Vec<f64>> {
    pipe.validate()?;
    check_finite("tip_force", tip_force)?;
    if tip_force == 0.0 && !crate::model::loads::acts_at_rest(&pipe.section(0.0)) {
        return Ok(vec![0.0; pipe.n_dof()]);
    }
    Ok(solve(pipe, Load::Force(tip_force))?.displacement)
}

/// The static equilibrium with tip w = `tip_w` \[m\] (|tip_w| < L) at v = 0, held by a
/// transverse dead tip force: the tip w is prescribed exactly and the force is the
/// reaction it needs.
pub fn solve_tip_w(pipe: &Pipe, tip_w: f64) -> Result<StaticSolution> {
    pipe.validate()?;
    let len = pipe.length;
    if !(tip_w.is_finite() && tip_w.abs() < len) {
        return Err(Error::invalid(
            "initial_tip_displacement",
            tip_w,
            format!("|w| < L = {len} m"),
        ));
    }
    if tip_w == 0.0 && !crate::model::loads::acts_at_rest(&pipe.section(0.0)) {
        return Ok(StaticSolution {
            tip_force: 0.0,
            displacement: vec![0.0; pipe.n_dof()],
            stats: StaticStats::default(),
        });
    }
    solve(pipe, Load::TipW(tip_w))
}

/// The tip force \[N\] whose static deflection has tip w = `tip_w` \[m\] (|tip_w| < L), and
/// that deflection; see [`solve_tip_w`].
pub fn deflection_with_tip_w(pipe: &Pipe, tip_w: f64) -> Result<(f64, Vec<f64>)> {
    let s = solve_tip_w(pipe, tip_w)?;
    Ok((s.tip_force, s.displacement))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::assembly::Formulation;
    use crate::model::params::MAX_ELEMENTS;

    /// Bisshopp & Drucker (1945) elastica: PL²/EI → tip deflection/L, shortening/L.
    const ELASTICA: [(f64, f64, f64); 4] = [
        (1.0, 0.30172, 0.05643),
        (2.0, 0.49346, 0.16064),
        (5.0, 0.71379, 0.38763),
        (10.0, 0.81061, 0.55500),
    ];

    fn pipe(n_elements: usize) -> Pipe {
        Pipe {
            n_elements,
            ..Pipe::lin_tsai_1997()
        }
    }

    fn check(p: Pipe, tol: f64) {
        let n_el = p.n_elements;
        let n = p.n_dof();
        for (alpha, dw, du) in ELASTICA {
            let force = alpha * p.ei() / p.length.powi(2);
            let d = static_deflection(&p, force).unwrap();
            let (w, u) = (d[n - 2] / p.length, -d[n - 3] / p.length);
            assert!((w - dw).abs() < tol, "n={n_el} α={alpha}: w/L {w} vs {dw}");
            assert!(
                (u - du).abs() < tol,
                "n={n_el} α={alpha}: shortening {u} vs {du}"
            );
        }
    }

    #[test]
    fn elastica_10_elements() {
        check(pipe(10), 2e-3);
    }

    #[test]
    fn elastica_40_elements() {
        check(pipe(40), 3e-4);
    }

    /// At 1000 elements the FE error (~1e-7) is below the table's 5 digits, and the
    /// paper pipe's axial strain (up to EI α/(EA L²) = 1.7e-5 α) is not: the elastica is
    /// inextensible, so this pipe is 100 times longer (strain 1.7e-9 α).
    #[test]
    fn elastica_1000_elements() {
        let p = Pipe {
            length: 68.58,
            ..pipe(1000)
        };
        check(p, 1e-5);
    }

    /// Deterministic pseudo-random numbers in [-1, 1).
    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    /// Displacements with rotations up to ±3 rad and chords turned and stretched by up to
    /// a third of an element.
    fn random_config(model: &Model, seed: &mut u64) -> Vec<f64> {
        let l = model.l;
        let mut d = vec![0.0; model.n_dof()];
        let (mut x, mut z, mut phi) = (0.0, 0.0, 0.0);
        for k in 1..=model.n_elements() {
            phi += 0.4 * lcg(seed);
            let len = l * (1.0 + 0.3 * lcg(seed));
            x += len * phi.cos();
            z += len * phi.sin();
            let b = 3 * k - 3;
            d[b] = x - k as f64 * l;
            d[b + 1] = z;
            d[b + 2] = phi + 0.3 * lcg(seed);
        }
        d
    }

    /// The natural form is the fictitious-load form Tᵀ k_p (T D − d_rigid) of (A7).
    #[test]
    fn natural_form_equals_fictitious_load_form() {
        use crate::model::element::matvec;
        use crate::model::transform::to_global;
        let model = Model::new(pipe(7).section(0.0), Formulation::Paper);
        let mut seed = 3;
        for _ in 0..20 {
            let d = random_config(&model, &mut seed);
            for j in 0..model.n_elements() {
                let a = model.chord_angle(&d, j);
                let f = matvec(&model.element(j).kp, &model.deformation(&d, j, a));
                let old = to_global(a.cos, a.sin, &f);
                let new = ElementState::new(&model, &d, j).force();
                let scale = old.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
                for i in 0..6 {
                    assert!(
                        (old[i] - new[i]).abs() <= 1e-9 * scale,
                        "element {j} row {i}: {} vs {}",
                        old[i],
                        new[i]
                    );
                }
            }
        }
    }

    /// J_j is the derivative of r_j (central differences), and `apply` is J_j times x.
    #[test]
    fn tangent_is_the_derivative_of_the_force() {
        let model = Model::new(pipe(7).section(0.0), Formulation::Paper);
        let l = model.l;
        let mut seed = 5;
        for _ in 0..10 {
            let d = random_config(&model, &mut seed);
            for j in 0..model.n_elements() {
                let st = ElementState::new(&model, &d, j);
                let t = st.tangent(&model);
                let x: Vec6 =
                    std::array::from_fn(|q| lcg(&mut seed) * if q % 3 == 2 { 1.0 } else { l });
                let jx = st.apply(&model, &x);
                let scale = t.iter().flatten().fold(0.0_f64, |m, v| m.max(v.abs()));
                for p in 0..6 {
                    let tx: f64 = (0..6).map(|q| t[p][q] * x[q]).sum();
                    assert!(
                        (tx - jx[p]).abs() <= 1e-10 * scale * l,
                        "apply row {p}: {tx} vs {}",
                        jx[p]
                    );
                }
                for q in 0..6 {
                    let Some(gq) = Model::dof(j, q) else { continue };
                    let h = 1e-6 * if q % 3 == 2 { 1.0 } else { l };
                    let (mut dp, mut dm) = (d.clone(), d.clone());
                    dp[gq] += h;
                    dm[gq] -= h;
                    let rp = ElementState::new(&model, &dp, j).force();
                    let rm = ElementState::new(&model, &dm, j).force();
                    for p in 0..6 {
                        let fd = (rp[p] - rm[p]) / (2.0 * h);
                        let unit = if q % 3 == 2 { 1.0 } else { 1.0 / l };
                        assert!(
                            (fd - t[p][q]).abs() <= 1e-5 * scale * l * unit,
                            "J[{p}][{q}] {} vs central difference {fd}",
                            t[p][q]
                        );
                    }
                }
            }
        }
    }

    /// The tip w is the requested one and the tip force holds it there: the force-driven
    /// solve under that force returns the same tip w, at meshes where the earlier force search
    /// gave `tip_force = NaN` or "did not converge" (400 elements and up).
    #[test]
    fn tip_w_exact_and_tip_force_consistent_on_fine_meshes() {
        for n_el in [10, 400, 500, 1000, 2000] {
            let p = pipe(n_el);
            for w in [0.05, -0.3] {
                let s = solve_tip_w(&p, w).unwrap();
                let n = p.n_dof();
                assert_eq!(s.displacement[n - 2], w, "n={n_el}");
                let d = static_deflection(&p, s.tip_force).unwrap();
                let err = (d[n - 2] - w).abs() / p.length;
                assert!(
                    err <= 1e-10,
                    "n={n_el} w={w}: tip w from the tip force off by {err} L"
                );
            }
        }
    }

    /// Timing-free cost check: from 100 to 10 000 elements the Newton iterations on the
    /// requested mesh stay at 2–6 (fewer on finer meshes), no level after the coarsest
    /// needs load steps, and the total only adds at most 6 per level to the coarsest
    /// mesh's load stepping (before: 23 → 137 iterations from 10 to 10 000 elements at
    /// PL²/EI ≈ 2 with load stepping on the requested mesh).
    #[test]
    fn newton_iterations_bounded_as_the_mesh_grows() {
        for w in [0.05, 0.3, -0.6] {
            for n_el in [100, 1000, MAX_ELEMENTS] {
                let levels = mesh_levels(n_el);
                let coarse = solve_tip_w(&pipe(levels[0]), w).unwrap().stats;
                let s = solve_tip_w(&pipe(n_el), w).unwrap().stats;
                assert_eq!(s.levels, levels.len());
                assert!(s.finest_newton_iterations <= 6, "n={n_el} w={w}: {s:?}");
                assert!(
                    s.newton_iterations <= coarse.newton_iterations + 6 * (s.levels - 1),
                    "n={n_el} w={w}: {s:?} vs coarsest {coarse:?}"
                );
                assert_eq!(s.rejected, coarse.rejected, "n={n_el} w={w}: {s:?}");
            }
        }
    }

    /// The tip force converges at second order in the element length (the Hermite
    /// corotational element), so the fine meshes are resolving, not drifting.
    #[test]
    fn tip_force_converges_at_second_order() {
        let f: Vec<f64> = [250, 500, 1000]
            .iter()
            .map(|&n| solve_tip_w(&pipe(n), 0.4).unwrap().tip_force)
            .collect();
        let order = ((f[0] - f[1]) / (f[1] - f[2])).log2();
        assert!(
            (order - 2.0).abs() < 0.05,
            "observed order {order} from {f:?}"
        );
    }

    #[test]
    fn mesh_levels_quarter_down_to_the_coarsest() {
        assert_eq!(mesh_levels(10), vec![10]);
        assert_eq!(mesh_levels(64), vec![64]);
        assert_eq!(mesh_levels(65), vec![17, 65]);
        assert_eq!(mesh_levels(10_000), vec![40, 157, 625, 2500, 10_000]);
    }

    #[test]
    fn tip_force_search() {
        let p = Pipe::lin_tsai_1997();
        let (_, d) = deflection_with_tip_w(&p, 0.05).unwrap();
        assert_eq!(d[p.n_dof() - 2], 0.05);
        assert!(deflection_with_tip_w(&p, 0.7).is_err());
        assert!(deflection_with_tip_w(&p, f64::NAN).is_err());
        assert_eq!(deflection_with_tip_w(&p, 0.0).unwrap().0, 0.0);
    }
}
