//! The time step: equations of motion (1) with (2a) geometry updates, fictitious loads
//! (A7), Newmark (3)–(9) and the control load (12), (21).
//!
//! One step from t to t+Δt (the paper's scheme, `iterations = 0`):
//! ```text
//! θ_j   from Dᵗ (chord angles), T_j (2b)
//! K̂ᵗ   = Σ T_jᵀ (k_l + a0 m_l + a1 c_l) T_j                                  (3)
//! R̂    = R_f(θᵗ) + H F − Mᵗ r a_g(t+Δt)
//!        + Mᵗ(a0 Dᵗ + a2 Ḋᵗ + a3 D̈ᵗ) + Cᵗ(a1 Dᵗ + a4 Ḋᵗ + a5 D̈ᵗ)              (4), (12)
//! D^{t+Δt} = K̂⁻¹ R̂  (with F from (21) solved together)                         (6)
//! D̈^{t+Δt} = a0 (D^{t+Δt} − Dᵗ) − a2 Ḋᵗ − a3 D̈ᵗ                               (7)
//! Ḋ^{t+Δt} = Ḋᵗ + a6 D̈ᵗ + a7 D̈^{t+Δt}                                         (8)
//! ```
//! R_f is lagged (taken at θᵗ): a deliberate reading of (12). K̂ is assembled and
//! factorised in band storage ([`BandLu`]); M and C are never assembled, their products
//! are formed element by element. The step allocates nothing.
//!
//! Beyond the paper, `iterations = k` adds at most k corrector passes that rebuild the
//! geometry, K̂, R_f and the control force from the latest D^{t+Δt} and re-solve (the
//! history terms keep Dᵗ, Ḋᵗ, D̈ᵗ), until ‖ΔD‖∞ ≤ 1e-10 L (fixed point) or the Newton
//! tests of [`crate::numerics::corrector`]. The step-accuracy Newton corrector replaces the
//! lagged first solve by a Newton pass from the predictor Dᵗ + Δt Ḋᵗ + Δt²/2 D̈ᵗ and takes
//! its second solve on the same factorisation (a chord pass); it falls back to the lagged
//! solve where the predictor is off or its passes do not converge.
//!
//! Base excitation: a transverse base acceleration a_g enters as −Mᵗ r a_g with r the rigid
//! transverse translation of every node, root included (fluid mass included, as M holds it);
//! displacements are relative to the base. The weight of a vertical pipe enters the same
//! way, −Mᵗ r_g with r_g = −g_x along the undeformed axis at every node
//! ([`Model::rigid_load`], [`crate::model::loads`]): a dead load that follows the rotated
//! element masses.
//!
//! The end load ([`crate::model::loads::tip_force`]) is a force F(θ_L) on the tip node:
//! added to R̂ with the weight w_l at the pass's geometry (lagged at θᵗ in the paper's
//! scheme, at the iterate in the correctors), to the generalized-α history at θⁿ, to
//! Newton's residual with −w_l ∂F/∂θ_L in its tangent, and its work to the work–energy
//! identity of the diagnostics ([`Stepper::balance`]).
//!
//! Unsteady flow ([`crate::spec::FlowSpeed::Sampled`]): before step k → k+1 the
//! model and K̂'s element matrices are rebuilt for v_{k+1}, v̇_{k+1} (C, K and the
//! fluid-acceleration stiffness μf v̇ ∫(L − x)NᵀN_xx), so that every term of the step,
//! history included, is the one of equilibrium (1) at t_{k+1}; such a step allocates
//! (one element set per element). The control law uses the step's K̂.
//!
//! The step is in layers: [`pass`] is the one element pass (chord angle → rotation →
//! gather → local product → scatter) with the element operators it applies, [`pairs`] the
//! element vectors and matrices of two elements at a time of the diagnostics' pass
//! ([`Stepper::balance`]), and [`actuation`] the control law, sensors, actuator model and
//! estimator. The corrector's
//! convergence test is [`crate::numerics::corrector::ConvergenceTest`].
//!
//! Two invariants of the band are held by types: element blocks reach K̂ only through a
//! [`crate::numerics::banded::Assembly`], which numbers them itself (element order, every
//! element), and a band spent by a failed elimination without interchanges is assembled
//! again by the same `Fn` kernel ([`pass::ElementPass::assemble_factored`]), which cannot
//! change the state it reads: the refill reproduces the matrix (`BandLu::factor_in_place`
//! refuses a spent band).

pub mod actuation;
pub mod pairs;
pub mod pass;

use crate::control::law::ControlSpec;
use crate::diagnostics::{EnergyParts, Level, Strains};
use crate::error::{Error, Result};
use crate::model::assembly::{Angle, FluidBasis, Model};
use crate::model::element::{rigid_rotation, Vec6};
use crate::numerics::banded::{BandLu, Factored};
use crate::numerics::corrector::{Convergence, ConvergenceTest, Corrector};
use crate::numerics::cpu::Cpu;
use crate::numerics::lanes::P;
use crate::numerics::newmark::{Integrator, NewmarkCoeffs};
use crate::spec::{FlowSpeed, Simulation};
use actuation::Actuation;
use pairs::Duo;
use pass::{perp, perp_t, rotation_scale, scale_rotations, ElementPass, ElementSets};

/// The step-accuracy Newton's predictor D_p is used only where the first pass from it, to
/// D₁, moves the iterate by at most this share of the element length l,
/// ‖S(D₁ − D_p)‖∞ ≤ 0.05 l (the chord angles within about 0.05 rad); otherwise the step starts
/// again from the lagged solve. Where it moves it by more than the step's motion
/// ‖S(D₁ − Dⁿ)‖∞ (the predictor farther off than Dⁿ) on an integrator that leaves the stiff
/// content undamped (Newmark, generalized-α at ρ∞ = 1) the step is converged to
/// [`crate::numerics::corrector::NEWTON_RTOL`] of the state; generalized-α at ρ∞ < 1 damps that
/// content and needs no such guard (it fired only in the two steps after a release from rest,
/// where the step's motion is tiny: 2.0008 → 2.0000 solves per step over 5 s at 22 m/s, the
/// same cycle to 1e-6 of its Δt error).
pub const PREDICTOR_ANGLE: f64 = 0.05;

/// A displacement beyond this multiple of L is a divergence.
pub const DIVERGENCE_LIMIT: f64 = 10.0;

/// Work counters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Stats {
    /// Steps taken.
    pub steps: usize,
    /// Factorisations and solves of K̂ (one per pass).
    pub solves: usize,
    /// Corrector passes (beyond the first solve of each step).
    pub iterations: usize,
    /// Steps whose corrector did not converge within the allowed passes.
    pub unconverged: usize,
    /// Samples where the actuator saturation clipped a moment.
    pub saturated: usize,
}

/// The scheme of a stepper: the integration constants, the generalized-α weights and the
/// corrector.
#[derive(Debug, Clone, Copy)]
struct Scheme {
    coeffs: NewmarkCoeffs,
    /// α_m, α_f (0, 0 for Newmark) and the load weights 1 − α_m, 1 − α_f.
    alpha_m: f64,
    alpha_f: f64,
    wm: f64,
    wl: f64,
    /// Maximum corrector passes per step (0: the paper's one solve).
    iterations: usize,
    corrector: Corrector,
    /// The integrator damps the stiff (unresolved) content (generalized-α with ρ∞ < 1): the
    /// step-accuracy Newton then needs no guard against a predictor put off by it.
    damps_stiff: bool,
}

impl Scheme {
    fn new(
        integrator: Integrator,
        dt: f64,
        iterations: usize,
        corrector: Corrector,
    ) -> Result<Self> {
        let coeffs = integrator.coeffs(dt)?;
        let (alpha_m, alpha_f) = integrator.alphas();
        // generalized-α's α_f = ρ∞/(1 + ρ∞) is below 1/2 exactly where ρ∞ < 1
        let damps_stiff = matches!(integrator, Integrator::GeneralizedAlpha(_)) && alpha_f < 0.5;
        Ok(Scheme {
            damps_stiff,
            coeffs,
            alpha_m,
            alpha_f,
            wm: 1.0 - alpha_m,
            wl: 1.0 - alpha_f,
            iterations,
            corrector,
        })
    }
    /// Whether the step carries the generalized-α history (α_m or α_f ≠ 0).
    fn has_history(&self) -> bool {
        self.alpha_m != 0.0 || self.alpha_f != 0.0
    }
}

/// The state at the current level t_k.
#[derive(Debug, Clone)]
struct State {
    t: f64,
    d: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    /// Chord angles of `d` (the next step's first pass and the bending moments use them).
    angles: Vec<Angle>,
    /// a_g at the current level (for the generalized-α history and the sensors).
    ag: f64,
    /// Control moments F^k (empty without control).
    force: Vec<f64>,
}

/// Scratch of one step.
#[derive(Debug, Clone)]
struct Work {
    /// The iterate D^{k+1} and the pass's solution.
    d_new: Vec<f64>,
    d_try: Vec<f64>,
    /// The history terms x, y of (4) at every DOF (formed once per DOF per step).
    hx: Vec<f64>,
    hy: Vec<f64>,
    /// Chord angles of the iterate.
    angles: Vec<Angle>,
    force_try: Vec<f64>,
    /// Generalized-α history −α_m M D̈ⁿ − α_f (f_int(Dⁿ, Ḋⁿ) − Rⁿ) (empty for Newmark).
    hist: Vec<f64>,
}

/// An unsteady flow: the speed samples, μf and the fluid parts of the element matrices
/// (the model's fluid terms are set anew each step).
#[derive(Debug, Clone)]
struct Unsteady {
    speed: FlowSpeed,
    mu_f: f64,
    basis: Box<FluidBasis>,
}

/// The moments of a step's control load.
#[derive(Clone, Copy)]
enum Moments<'a> {
    /// Computed by the law of (21) with the step's K̂ (or none without control).
    Law,
    /// Prescribed by the caller.
    Prescribed(&'a [f64]),
    /// Those of the explicit law's actuator model ([`actuation::Explicit::moments`]).
    Commanded,
}

/// The sums of the diagnostics' element pass that [`EnergyParts`] does not keep.
#[derive(Default)]
struct Sums {
    /// Σ d_defᵀ k_p d_def.
    e_s: f64,
    /// Σ ΔD_jᵀ(f_jⁿ + f_jⁿ⁺¹), Σ Δθ_j (g_jⁿ + g_jⁿ⁺¹).
    work: f64,
    mass_work: f64,
}

/// The state (D, Ḋ, D̈, t) of a pipe at one flow speed and its stepping workspace.
#[derive(Debug, Clone)]
pub struct Stepper {
    model: Model,
    scheme: Scheme,
    sets: ElementSets,
    /// Steps and diagnostics run on the AVX2 code path (chosen once, from [`Cpu`]).
    wide: bool,
    state: State,
    work: Work,
    lu: BandLu,
    actuation: Option<Actuation>,
    flow: Option<Unsteady>,
    stats: Stats,
    initial_tip_force: f64,
}

/// A checkpoint of a [`Stepper`]'s mutable state (see [`Stepper::snapshot`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    /// t, a_g, D, Ḋ, D̈, F and the sensor's delay line and measurement.
    pub floats: Vec<f64>,
    /// The counters, the sensor's sample count and its generator state.
    pub ints: Vec<u64>,
}

impl Stepper {
    /// The state of `sim` at t = 0: validates `sim` ([`Simulation::validate`]), builds the
    /// start shape, and takes D̈⁰ from (1) (flow on, a_g(0) from the base record).
    pub fn new(sim: &Simulation) -> Result<Self> {
        sim.validate()?;
        let (force, d0) = sim.initial_state()?;
        let model = sim.model();
        let actuation = match &sim.control {
            Some(c) => {
                let spec = c.resolve_for(
                    &sim.pipe,
                    sim.flow_speed.initial(),
                    sim.formulation,
                    sim.integrator,
                    sim.dt,
                )?;
                Some(Actuation::new(spec, &model, sim.dt, sim.integrator)?)
            }
            None => None,
        };
        let scheme = Scheme::new(sim.integrator, sim.dt, sim.iterations, sim.corrector)?;
        let mut s = Self::from_parts(
            model,
            scheme,
            sim.cpu,
            actuation,
            &d0,
            sim.base_acceleration_at(0),
        )?;
        s.initial_tip_force = force;
        if sim.flow_speed.is_unsteady() {
            s.flow = Some(Unsteady {
                speed: sim.flow_speed.clone(),
                mu_f: sim.pipe.mu_f(),
                basis: Box::new(FluidBasis::new(&s.model)),
            });
        }
        s.sample_sensor();
        Ok(s)
    }

    /// A stepper of `model` starting from displacement `d0` at rest (Ḋ⁰ = 0), t = 0, with
    /// D̈⁰ from (1) (the flow on, and the base acceleration `base_acc0` at t = 0).
    fn from_parts(
        model: Model,
        scheme: Scheme,
        cpu: Cpu,
        actuation: Option<Actuation>,
        d0: &[f64],
        base_acc0: f64,
    ) -> Result<Self> {
        // the inputs were checked by `Simulation::validate`; the start shape is computed
        let n = model.n_dof();
        debug_assert_eq!(d0.len(), n);
        if d0.iter().any(|x| !x.is_finite()) {
            return Err(Error::NotConverged {
                what: "static start shape",
                detail: "non-finite displacements".into(),
            });
        }
        let ne = model.n_elements();
        let sets = ElementSets::new(&model, &scheme.coeffs, scheme.wm, scheme.wl);
        let r = actuation.as_ref().map_or(0, |c| c.spec().r());
        let mut s = Stepper {
            wide: cpu.wide(),
            state: State {
                t: 0.0,
                d: d0.to_vec(),
                v: vec![0.0; n],
                a: vec![0.0; n],
                angles: vec![Angle::default(); ne],
                ag: base_acc0,
                force: vec![0.0; r],
            },
            work: Work {
                d_new: vec![0.0; n],
                d_try: vec![0.0; n],
                hx: vec![0.0; n],
                hy: vec![0.0; n],
                angles: vec![Angle::default(); ne],
                force_try: vec![0.0; r],
                hist: vec![0.0; if scheme.has_history() { n } else { 0 }],
            },
            // rotations solved as l·θ (see `banded`): no row interchanges at any mesh
            lu: BandLu::nodal(rotation_scale(n, model.l)),
            scheme,
            sets,
            actuation,
            flow: None,
            stats: Stats::default(),
            initial_tip_force: 0.0,
            model,
        };
        s.initial_acceleration(base_acc0)?;
        Ok(s)
    }

    /// D̈⁰ from (1): M⁰ D̈⁰ = R_f(θ⁰) − M⁰ r a_g(0) − C⁰ Ḋ⁰ − K⁰ D⁰ (F⁰ = 0).
    fn initial_acceleration(&mut self, base_acc0: f64) -> Result<()> {
        let model = &self.model;
        let st = &mut self.state;
        model.chord_angles(&st.d, &mut st.angles);
        let inv_l = 1.0 / model.l;
        let rl = model.rigid_load(base_acc0);
        let (d, v) = (&st.d, &st.v);
        let pass = ElementPass::new(model, &st.angles);
        pass.assemble_band(
            &mut self.lu,
            &mut self.work.d_new,
            #[inline(always)]
            |fr, band| {
                let e = model.element(fr.j);
                let (c, s) = (fr.angle.cos, fr.angle.sin);
                band.push(&scale_rotations(&model.rotate(c, s, &e.m), inv_l));
                let (dl, vl, rg) = (fr.gather(d), fr.gather(v), fr.local(&rl));
                let f = model.fictitious_load_local(fr.j, fr.angle);
                let (kd, cv, mr) = (
                    model.mv(&e.k, &dl),
                    model.mv(&e.c, &vl),
                    model.mv(&e.m, &rg),
                );
                std::array::from_fn(|i| f[i] - kd[i] - cv[i] - mr[i])
            },
        );
        add_end_load(model, &st.d, 1.0, &mut self.work.d_new);
        if !self.lu.factor() {
            return Err(Error::Divergence {
                step: 0,
                time: 0.0,
                reason: "singular mass matrix".into(),
            });
        }
        let rhs = &mut self.work.d_new;
        self.lu.solve(rhs);
        self.state.a.copy_from_slice(rhs);
        check_state(self.model.section.length, 0, 0.0, &self.state.a)?;
        Ok(())
    }

    /// Assembles K̂ (3) at the chord angles of the displacements `geom` into `lu` (band
    /// storage, not factorised). For benchmarks and diagnostics; the step does the same.
    /// The matrix is stored scaled as S K̂ S, as the step factorises it ([`BandLu::nodal`]).
    pub fn effective_stiffness(&self, geom: &[f64], lu: &mut BandLu) {
        let model = &self.model;
        let mut angles = vec![Angle::default(); model.n_elements()];
        model.chord_angles(geom, &mut angles);
        let mut unused = vec![0.0; model.n_dof()];
        ElementPass::new(model, &angles).assemble_band(lu, &mut unused, |fr, band| {
            let (c, s) = (fr.angle.cos, fr.angle.sin);
            band.push(&model.rotate(c, s, self.sets.scaled(fr.kind)));
            [0.0; 6]
        });
    }

    /// An empty band matrix of K̂'s shape and scaling (for
    /// [`Stepper::effective_stiffness`]).
    pub fn band_workspace(&self) -> BandLu {
        BandLu::nodal(rotation_scale(self.model.n_dof(), self.model.l))
    }

    /// The history terms x = (1−α_m)(a0 d + a2 v + a3 a) − (1−α_f) r a_g and
    /// y = (1−α_f)(a1 d + a4 v + a5 a) of (4) at every DOF (Newmark: the weights are 1),
    /// formed once per step (M and C multiply them element by element).
    #[inline(always)]
    fn history_terms(&mut self, rg: &Vec6) {
        let c = &self.scheme.coeffs.a;
        let (wm, wl) = (self.scheme.wm, self.scheme.wl);
        let st = &self.state;
        // the free DOFs start at node 1: DOF 3k + a is component a of node k + 1; two
        // nodes at a time in pairs of DOFs (`lanes`: each DOF's operations as the scalar
        // ones), whose components are (0, 1), (2, 0), (1, 2)
        let k: [P; 6] = std::array::from_fn(|i| P::splat(c[i]));
        let (pwm, pwl) = (P::splat(wm), P::splat(wl));
        let wr = [
            P::new(wl * rg[0], wl * rg[1]),
            P::new(wl * rg[2], wl * rg[0]),
            P::new(wl * rg[1], wl * rg[2]),
        ];
        let n6 = st.d.len() / 6 * 6;
        let (hx, hy) = (&mut self.work.hx, &mut self.work.hy);
        let (hxt, hyt) = (hx.split_at_mut(n6), hy.split_at_mut(n6));
        for ((((hx, hy), d), v), a) in hxt
            .0
            .chunks_exact_mut(6)
            .zip(hyt.0.chunks_exact_mut(6))
            .zip(st.d.chunks_exact(6))
            .zip(st.v.chunks_exact(6))
            .zip(st.a.chunks_exact(6))
        {
            for (q, r) in wr.iter().enumerate() {
                let i = 2 * q;
                let two = |x: &[f64]| P::get(x[i..i + 2].try_into().unwrap());
                let (d, v, a) = (two(d), two(v), two(a));
                let x = pwm * (k[0] * d + k[2] * v + k[3] * a) - *r;
                let y = pwl * (k[1] * d + k[4] * v + k[5] * a);
                x.put((&mut hx[i..i + 2]).try_into().unwrap());
                y.put((&mut hy[i..i + 2]).try_into().unwrap());
            }
        }
        // an odd last node
        for (i, (hx, hy)) in hxt.1.iter_mut().zip(hyt.1.iter_mut()).enumerate() {
            let g = n6 + i;
            let (d, v, a) = (st.d[g], st.v[g], st.a[g]);
            *hx = wm * (c[0] * d + c[2] * v + c[3] * a) - wl * rg[i];
            *hy = wl * (c[1] * d + c[4] * v + c[5] * a);
        }
    }

    /// Assembles K̂ at the geometry of `d` (`use_new_geometry` = false) or of the iterate
    /// (true), and R̂ without control ([`step_load`]) into the pass's solution, factorises
    /// K̂ and solves, leaving D₀ = K̂⁻¹R̂ there.
    ///
    /// One element pass forms each element's rotated K̂ (on the axial and bending blocks
    /// only where the element matrices are split: 20 of 36 non-zeros), writes it straight
    /// into the band rows ([`BandLu::put_element`]: no clearing pass) and adds its part of
    /// R̂ from the history terms formed once per DOF ([`Stepper::history_terms`]).
    #[inline(always)]
    fn solve_pass(
        &mut self,
        use_new_geometry: bool,
        rg: &Vec6,
        step: usize,
        time: f64,
    ) -> Result<()> {
        let model = &self.model;
        let work = &mut self.work;
        let (angles, geom) = if use_new_geometry {
            model.chord_angles(&work.d_new, &mut work.angles);
            (&work.angles, &work.d_new)
        } else {
            (&self.state.angles, &self.state.d)
        };
        let pass = ElementPass::new(model, angles);
        let wl = self.scheme.wl;
        let root = [-wl * rg[0], -wl * rg[1], -wl * rg[2]];
        let sets = &self.sets;
        let (hx, hy, hist) = (&work.hx, &work.hy, &work.hist);
        let rhs = &mut work.d_try;
        let done = pass.assemble_factored(
            &mut self.lu,
            rhs,
            #[inline(always)]
            |fr, band| {
                let (c, s) = (fr.angle.cos, fr.angle.sin);
                band.push(&model.rotate(c, s, sets.scaled(fr.kind)));
                let (x, y) = fr.dofs_rooted2(hx, root, hy, [0.0; 3]);
                let (xl, yl) = (fr.local(&x), fr.local(&y));
                let (mx, cy) = sets.ops(model, fr.kind).mc(&xl, &yl);
                step_load(&mx, &cy, &model.fictitious_load_local(fr.j, fr.angle), wl)
            },
        );
        for (r, h) in rhs.iter_mut().zip(hist) {
            *r += h;
        }
        add_end_load(model, geom, wl, rhs);
        factored(done, step, time, "singular effective stiffness K̂")?;
        self.stats.solves += 1;
        self.lu.solve(rhs);
        Ok(())
    }

    /// Generalized-α history at level n (geometry θⁿ):
    /// h = −α_m Mⁿ D̈ⁿ − α_f (Kⁿ Dⁿ + Cⁿ Ḋⁿ − R_f(θⁿ) + Mⁿ r a_gⁿ − H Fⁿ).
    #[inline(always)]
    fn generalized_alpha_history(&mut self) {
        let model = &self.model;
        let st = &self.state;
        let (am, af) = (self.scheme.alpha_m, self.scheme.alpha_f);
        let rg = model.rigid_load(st.ag);
        let sets = &self.sets;
        let h = &mut self.work.hist;
        ElementPass::new(model, &st.angles).assemble(h, |fr| {
            let (dl, vl, al, rl) = (
                fr.gather(&st.d),
                fr.gather(&st.v),
                fr.gather(&st.a),
                fr.local(&rg),
            );
            // M (α_m D̈ + α_f r a_g) as one product
            let w: Vec6 = std::array::from_fn(|i| am * al[i] + af * rl[i]);
            let ops = sets.ops(model, fr.kind);
            let (kd, cv, mw) = (ops.k(&dl), ops.c(&vl), ops.m(&w));
            let f = model.fictitious_load_local(fr.j, fr.angle);
            std::array::from_fn(|i| -mw[i] - af * (kd[i] + cv[i] - f[i]))
        });
        if let Some(act) = &self.actuation {
            for (i, fi) in st.force.iter().enumerate() {
                h[act.spec().dof(i)] += af * fi;
            }
        }
        add_end_load(model, &st.d, af, h);
    }

    /// One Newton pass about the iterate D = `d_new`: assembles the step residual
    /// r(D) = K̂ D − R̂(D) (R̂ of [`step_load`], no control load of this step) and its
    /// tangent J = K̂ + (∂r/∂θ_j) ⊗ ∇θ_j (rotation of every element term and the
    /// fictitious load differentiated in θ_j; the chord angle θ_j = atan2(Δw, l + Δu)
    /// differentiated in the nodal u, w), factorises J and leaves D₀ = D − J⁻¹ r in the
    /// pass's solution.
    #[inline(always)]
    fn newton_pass(&mut self, rg: &Vec6, step: usize, time: f64) -> Result<()> {
        let model = &self.model;
        let work = &mut self.work;
        model.chord_angles(&work.d_new, &mut work.angles);
        let pass = ElementPass::new(model, &work.angles);
        let inv_l = 1.0 / model.l;
        let l = model.l;
        let wl = self.scheme.wl;
        let root = [-wl * rg[0], -wl * rg[1], -wl * rg[2]];
        let sets = &self.sets;
        let (hx, hy, hist, d_new) = (&work.hx, &work.hy, &work.hist, &work.d_new);
        let res = &mut work.d_try;
        // the end load's tip force at the iterate's θ_L, and the last element's index
        let tip = d_new.len() - 3;
        let end = crate::model::loads::tip_force(&model.section, d_new[tip + 2]);
        let last = model.n_elements() - 1;
        self.stats.solves += 1;
        // the tangent is assembled straight into the nodal band and factorised in place
        // (a pivot too small without interchanges: assemble again, then pivot)
        let done = pass.assemble_factored(
            &mut self.lu,
            res,
            #[inline(always)]
            |fr, band| {
                let ops = sets.ops(model, fr.kind);
                let de = fr.dofs(d_new);
                // q = k̂ y_d − R̂_j, and ∂q/∂θ: T' x = perp(T x) and the fictitious load's
                // derivative
                let (q, [yd, yx, yy]) = element_residual(model, &ops, fr, &de, (hx, hy), root, wl);
                let (kd1, mx1, cy1) = ops.khat_m_c(&perp(&yd), &perp(&yx), &perp(&yy));
                let df = model.fictitious_load_local_dtheta(fr.j, fr.angle);
                let dload = step_load(&mx1, &cy1, &df, wl);
                let dq: Vec6 = std::array::from_fn(|i| kd1[i] - dload[i]);
                let (qg, dqg) = (fr.global(&q), fr.global(&dq));
                let pq = perp_t(&qg);
                let drho: Vec6 = std::array::from_fn(|i| pq[i] + dqg[i]);
                // ∇θ over (u1, w1, θ1, u2, w2, θ2)
                let (dx, dz) = (l + de[3] - de[0], de[4] - de[1]);
                let rho2 = dx * dx + dz * dz;
                let grad = [dz / rho2, -dx / rho2, 0.0, -dz / rho2, dx / rho2, 0.0];
                let mut jac = model.rotate(fr.angle.cos, fr.angle.sin, sets.khat(fr.kind));
                for p in 0..6 {
                    for qq in 0..6 {
                        jac[p][qq] += drho[p] * grad[qq];
                    }
                }
                if let (Some((_, df)), true) = (end, fr.j == last) {
                    // −w_l ∂F/∂θ_L on the tip node's u, w rows
                    jac[3][5] -= wl * df[0];
                    jac[4][5] -= wl * df[1];
                }
                band.push(&scale_rotations(&jac, inv_l));
                q
            },
        );
        factored(done, step, time, "singular step tangent")?;
        for (r, h) in res.iter_mut().zip(hist) {
            *r -= h;
        }
        if let Some((f, _)) = end {
            res[tip] -= wl * f[0];
            res[tip + 1] -= wl * f[1];
        }
        self.lu.solve(res);
        for (r, dn) in res.iter_mut().zip(d_new) {
            *r = dn - *r;
        }
        Ok(())
    }

    /// A chord (modified Newton) pass about the iterate D = `d_new`: the step residual r(D)
    /// of [`Stepper::newton_pass`] solved with the tangent factorised by the last pass,
    /// D₀ = D − J₀⁻¹ r(D), into the pass's solution (no tangent assembled, no factorisation).
    #[inline(always)]
    fn chord_pass(&mut self, rg: &Vec6) {
        let model = &self.model;
        let work = &mut self.work;
        model.chord_angles(&work.d_new, &mut work.angles);
        let pass = ElementPass::new(model, &work.angles);
        let wl = self.scheme.wl;
        let root = [-wl * rg[0], -wl * rg[1], -wl * rg[2]];
        let sets = &self.sets;
        let (hx, hy, hist, d_new) = (&work.hx, &work.hy, &work.hist, &work.d_new);
        let res = &mut work.d_try;
        let tip = d_new.len() - 3;
        let end = crate::model::loads::tip_force(&model.section, d_new[tip + 2]);
        self.stats.solves += 1;
        pass.assemble(
            res,
            #[inline(always)]
            |fr| {
                let ops = sets.ops(model, fr.kind);
                element_residual(model, &ops, fr, &fr.dofs(d_new), (hx, hy), root, wl).0
            },
        );
        for (r, h) in res.iter_mut().zip(hist) {
            *r -= h;
        }
        if let Some((f, _)) = end {
            res[tip] -= wl * f[0];
            res[tip + 1] -= wl * f[1];
        }
        self.lu.solve(res);
        for (r, dn) in res.iter_mut().zip(d_new) {
            *r = dn - *r;
        }
    }

    /// The predictor of Newton's first pass, D = Dⁿ + Δt Ḋⁿ + Δt²/2 D̈ⁿ into the iterate:
    /// (7), (8) with D̈^{n+1} = D̈ⁿ (for any β, γ, α_m, α_f), off the step's solution by
    /// β Δt² |D̈^{n+1} − D̈ⁿ|, within Newton's quadratic range.
    #[inline(always)]
    fn predict(&mut self) {
        let dt = self.scheme.coeffs.dt;
        let h = 0.5 * dt * dt;
        let st = &self.state;
        for (((dn, d), v), a) in self.work.d_new.iter_mut().zip(&st.d).zip(&st.v).zip(&st.a) {
            *dn = d + dt * v + h * a;
        }
    }

    /// The step's local time-discretisation error at the iterate `d_new` (Zienkiewicz &
    /// Xie 1991): e = |β − 1/6| Δt² ‖S(a_{n+1} − a_n)‖∞, with a_{n+1} of (7) at `d_new`
    /// and S scaling the rotations by the element length, the Newton norm.
    #[inline(always)]
    fn local_error(&self, d_new: &[f64]) -> f64 {
        let c = &self.scheme.coeffs.a;
        let dt = self.scheme.coeffs.dt;
        let l = self.model.l;
        let st = &self.state;
        let mut e: f64 = 0.0;
        for (i, (((dn, d), v), a)) in d_new.iter().zip(&st.d).zip(&st.v).zip(&st.a).enumerate() {
            let an = c[0] * (dn - d) - c[2] * v - c[3] * a;
            let s = if i % 3 == 2 { l } else { 1.0 };
            e = e.max(((an - a) * s).abs());
        }
        // β Δt² = 1/a0
        (1.0 / c[0] - dt * dt / 6.0).abs() * e
    }

    /// Advances one step to t + Δt. `base_acc` is a_g(t+Δt) [m/s²] (0 without excitation).
    /// On error (a non-finite state or |D| > 10 L) the state is left at t.
    pub fn step(&mut self, base_acc: f64) -> Result<()> {
        self.step_with(base_acc, None)
    }

    /// As [`Stepper::step`], with the control moments of this step prescribed (`applied`,
    /// r values [N·m]) instead of computed by the law; they still enter the step's load
    /// with the integrator's weight (1, or 1 − α_f for generalized-α).
    ///
    /// With an explicit law (`gain`, `external`) `applied` is the command u_k instead,
    /// which goes through the actuator model (switch-on time, saturation, lag) to give
    /// F^{k+1} (see [`crate::control::sensors`]); without it the gain law commands
    /// u_k = −K ỹ_k and the external law is an error.
    pub fn step_with(&mut self, base_acc: f64, applied: Option<&[f64]>) -> Result<()> {
        let Some(Actuation {
            controller,
            explicit: Some(ex),
        }) = self.actuation.as_mut()
        else {
            return self.step_inner(base_acc, applied.map_or(Moments::Law, Moments::Prescribed));
        };
        let dt = self.scheme.coeffs.dt;
        let time = (self.stats.steps + 1) as f64 * dt;
        ex.command(controller, applied, &self.state.force, time, dt)?;
        self.step_inner(base_acc, Moments::Commanded)?;
        if let Some(Actuation {
            explicit: Some(ex), ..
        }) = self.actuation.as_mut()
        {
            ex.commit();
        }
        self.sample_sensor();
        Ok(())
    }

    /// Samples the sensor of an explicit law at the current level (see
    /// [`crate::control::sensors`]).
    fn sample_sensor(&mut self) {
        if let Some(Actuation {
            controller,
            explicit: Some(ex),
        }) = self.actuation.as_mut()
        {
            let st = &self.state;
            let carries_f = self.scheme.alpha_f != 0.0;
            ex.sample(
                &controller.spec,
                &self.model,
                &st.d,
                &st.v,
                &st.a,
                &st.force,
                st.ag,
                carries_f,
            );
        }
    }

    /// The measurement ỹ_k available at the current level to an explicit law (empty
    /// without one): the sensed outputs or state, delayed and noisy.
    pub fn measurement(&self) -> &[f64] {
        match &self.actuation {
            Some(Actuation {
                explicit: Some(ex), ..
            }) => &ex.sensor.measured,
            _ => &[],
        }
    }

    /// A checkpoint of the mutable state: restoring it into a stepper of the same
    /// simulation ([`Stepper::restore`]) continues the run bit for bit.
    pub fn snapshot(&self) -> Snapshot {
        let st = &self.state;
        let mut floats = vec![st.t, st.ag];
        for x in [&st.d, &st.v, &st.a, &st.force] {
            floats.extend_from_slice(x);
        }
        let s = self.stats;
        let mut ints = vec![
            s.steps as u64,
            s.solves as u64,
            s.iterations as u64,
            s.unconverged as u64,
            s.saturated as u64,
        ];
        if let Some(Actuation {
            explicit: Some(ex), ..
        }) = &self.actuation
        {
            floats.extend(ex.sensor.floats());
            ints.extend([ex.sensor.count, ex.sensor.rng.0]);
            if let Some(e) = &ex.estimator {
                floats.extend_from_slice(&e.xhat);
            }
        }
        Snapshot { floats, ints }
    }

    /// Restores a [`Stepper::snapshot`] of a stepper of the same simulation.
    pub fn restore(&mut self, snap: &Snapshot) -> Result<()> {
        let n = self.state.d.len();
        let r = self.state.force.len();
        let ex = match self.actuation.as_mut() {
            Some(Actuation {
                explicit: Some(ex), ..
            }) => Some(ex),
            _ => None,
        };
        let ns = ex.as_ref().map_or(0, |x| x.sensor.n_floats());
        let ne = ex
            .as_ref()
            .and_then(|x| x.estimator.as_ref())
            .map_or(0, |e| e.n_z);
        let nf = 2 + 3 * n + r + ns + ne;
        let ni = 5 + if ex.is_some() { 2 } else { 0 };
        if snap.floats.len() != nf || snap.ints.len() != ni {
            return Err(Error::DimensionMismatch {
                name: "state",
                expected: nf + ni,
                found: snap.floats.len() + snap.ints.len(),
            });
        }
        let f = &snap.floats;
        let i = &snap.ints;
        if let Some(ex) = ex {
            ex.sensor
                .restore(&f[2 + 3 * n + r..2 + 3 * n + r + ns], i[5], i[6])?;
            if let Some(e) = ex.estimator.as_mut() {
                e.xhat.copy_from_slice(&f[2 + 3 * n + r + ns..]);
            }
        }
        let st = &mut self.state;
        st.t = f[0];
        st.ag = f[1];
        st.d.copy_from_slice(&f[2..2 + n]);
        st.v.copy_from_slice(&f[2 + n..2 + 2 * n]);
        st.a.copy_from_slice(&f[2 + 2 * n..2 + 3 * n]);
        st.force.copy_from_slice(&f[2 + 3 * n..2 + 3 * n + r]);
        self.stats = Stats {
            steps: i[0] as usize,
            solves: i[1] as usize,
            iterations: i[2] as usize,
            unconverged: i[3] as usize,
            saturated: i[4] as usize,
        };
        if let Some(act) = self.actuation.as_mut() {
            act.controller.saturated = self.stats.saturated;
        }
        self.model.chord_angles(&st.d, &mut st.angles);
        Ok(())
    }

    /// One step, on the AVX2 code path where the CPU has it and the [`Cpu`] option allows.
    fn step_inner(&mut self, base_acc: f64, moments: Moments<'_>) -> Result<()> {
        #[cfg(target_arch = "x86_64")]
        if self.wide {
            // SAFETY: `wide` is set only where the CPU reports AVX2 and FMA ([`Cpu::wide`]).
            return unsafe { self.step_avx2(base_acc, moments) };
        }
        self.step_body(base_acc, moments)
    }

    /// [`Stepper::step_body`] compiled for AVX2 and FMA: the hot callees are
    /// `#[inline(always)]`, so that they are compiled into it for the wider instructions.
    /// Rust never contracts a · b + c into an FMA, so both paths give the same numbers.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn step_avx2(&mut self, base_acc: f64, moments: Moments<'_>) -> Result<()> {
        self.step_body(base_acc, moments)
    }

    #[inline(always)]
    fn step_body(&mut self, base_acc: f64, moments: Moments<'_>) -> Result<()> {
        let step = self.stats.steps + 1;
        let dt = self.scheme.coeffs.dt;
        // t = k Δt exactly (no accumulated round-off)
        let time = step as f64 * dt;
        if !base_acc.is_finite() {
            return Err(Error::invalid(
                "base_acceleration",
                base_acc,
                "finite values",
            ));
        }
        let active = self
            .actuation
            .as_ref()
            .is_some_and(|c| time >= c.spec().t_on - 1e-9 * dt);
        if let (Moments::Prescribed(f), Some(act)) = (moments, &self.actuation) {
            if f.len() != act.spec().r() {
                return Err(Error::DimensionMismatch {
                    name: "control_input",
                    expected: act.spec().r(),
                    found: f.len(),
                });
            }
        }
        if self.scheme.has_history() {
            self.generalized_alpha_history();
        }
        if let Some(u) = &self.flow {
            // the fluid terms of the new level t_{k+1}, and K̂'s element sets from them
            let (v, vdot) = u.speed.at(step, dt);
            let mu_f = u.mu_f;
            self.model
                .set_fluid(&u.basis, mu_f * v, mu_f * v * v, mu_f * vdot);
            let sc = &self.scheme;
            self.sets.refresh(&self.model, &sc.coeffs, sc.wm, sc.wl);
        }
        let rg = self.model.rigid_load(base_acc);
        self.history_terms(&rg);
        // the step-accuracy Newton's first solve is a pass from the predictor
        // (`correct_body`); where that iteration does not converge, the step starts again
        // from the lagged solve, as the other correctors always do
        let newton = self.scheme.iterations > 0 && self.scheme.corrector == Corrector::Newton;
        let converged = (newton && self.correct(&rg, step, time, active, moments, true)?) || {
            self.solve_pass(false, &rg, step, time)?;
            self.apply_control(active, moments);
            std::mem::swap(&mut self.work.d_new, &mut self.work.d_try);
            std::mem::swap(&mut self.state.force, &mut self.work.force_try);
            self.scheme.iterations == 0 || self.correct(&rg, step, time, active, moments, false)?
        };
        let length = self.model.section.length;
        check_state(length, step, time, &self.work.d_new)?;
        if !converged {
            self.stats.unconverged += 1;
        }
        // (7), (8)
        let c = self.scheme.coeffs.a;
        let st = &mut self.state;
        // two DOFs at a time (`lanes`: each DOF's operations as the scalar ones)
        let k: [P; 8] = std::array::from_fn(|i| P::splat(c[i]));
        let (n, z) = (st.d.len(), P::zero());
        let n2 = n / 2 * 2;
        let mut lanes = z;
        for i in (0..n2).step_by(2) {
            let dn = P::get(self.work.d_new[i..i + 2].try_into().unwrap());
            let d: &mut [f64; 2] = (&mut st.d[i..i + 2]).try_into().unwrap();
            let v: &mut [f64; 2] = (&mut st.v[i..i + 2]).try_into().unwrap();
            let a: &mut [f64; 2] = (&mut st.a[i..i + 2]).try_into().unwrap();
            let (pd, pv, pa) = (P::get(d), P::get(v), P::get(a));
            let an = k[0] * (dn - pd) - k[2] * pv - k[3] * pa;
            let vn = pv + (k[6] * pa + k[7] * an);
            vn.put(v);
            an.put(a);
            dn.put(d);
            // 0 · x is ±0 for a finite x and NaN otherwise
            lanes = lanes + (vn * z + an * z);
        }
        let mut probe = lanes.lo() + lanes.hi();
        for i in n2..n {
            let (d, v, a, dn) = (&mut st.d[i], &mut st.v[i], &mut st.a[i], self.work.d_new[i]);
            let an = c[0] * (dn - *d) - c[2] * *v - c[3] * *a;
            *v += c[6] * *a + c[7] * an;
            *a = an;
            *d = dn;
            probe += *v * 0.0 + an * 0.0;
        }
        self.model.chord_angles(&st.d, &mut st.angles);
        if probe != 0.0 {
            let x = st.v.iter().chain(&st.a).find(|x| !x.is_finite());
            let x = x.copied().unwrap_or(probe);
            return Err(Error::Divergence {
                step,
                time,
                reason: format!("non-finite velocity or acceleration ({x})"),
            });
        }
        st.t = time;
        st.ag = base_acc;
        self.stats.steps = step;
        if let Some(act) = &self.actuation {
            self.stats.saturated = act.controller.saturated;
        }
        Ok(())
    }

    /// The corrector passes of a step (at most `iterations`; with `predicted`, after the
    /// step's first solve, a Newton pass from the predictor): whether they converged. Out
    /// of the step's body (the paper scheme's step, without passes, stays small), on the
    /// same AVX2 code path as the step.
    #[inline(never)]
    fn correct(
        &mut self,
        rg: &Vec6,
        step: usize,
        time: f64,
        active: bool,
        moments: Moments<'_>,
        predicted: bool,
    ) -> Result<bool> {
        #[cfg(target_arch = "x86_64")]
        if self.wide {
            // SAFETY: `wide` is set only where the CPU reports AVX2 and FMA ([`Cpu::wide`]).
            return unsafe { self.correct_avx2(rg, step, time, active, moments, predicted) };
        }
        self.correct_body(rg, step, time, active, moments, predicted)
    }

    /// [`Stepper::correct_body`] compiled for AVX2 and FMA (as [`Stepper::step_avx2`]).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn correct_avx2(
        &mut self,
        rg: &Vec6,
        step: usize,
        time: f64,
        active: bool,
        moments: Moments<'_>,
        predicted: bool,
    ) -> Result<bool> {
        self.correct_body(rg, step, time, active, moments, predicted)
    }

    #[inline(always)]
    fn correct_body(
        &mut self,
        rg: &Vec6,
        step: usize,
        time: f64,
        active: bool,
        moments: Moments<'_>,
        predicted: bool,
    ) -> Result<bool> {
        let length = self.model.section.length;
        let corrector = self.scheme.corrector;
        let mut test = ConvergenceTest::new(corrector, length, self.model.l);
        // the step-accuracy Newton: the step's first solve is a Newton pass from the
        // predictor, whose increment is the first of the convergence test (which has the
        // contraction from the second on), and the second solve a chord pass on the first
        // one's factorised tangent; the later passes are full Newton passes
        let first = if predicted {
            self.predict();
            1
        } else {
            0
        };
        let mut strict = false;
        for k in 0..self.scheme.iterations + first {
            match corrector {
                Corrector::FixedPoint => self.solve_pass(true, rg, step, time)?,
                Corrector::Newton if predicted && k == 1 => self.chord_pass(rg),
                Corrector::Newton | Corrector::NewtonFull => self.newton_pass(rg, step, time)?,
            }
            self.apply_control(active, moments);
            if k >= first {
                self.stats.iterations += 1;
            }
            let local = if self.scheme.corrector == Corrector::Newton && !strict {
                self.local_error(&self.work.d_try)
            } else {
                0.0
            };
            let status = test.status(&self.work.d_try, &self.work.d_new, local);
            if predicted && k == 0 && status == Convergence::Continue {
                // the predictor is trusted within PREDICTOR_ANGLE of the element length
                // (chord angles within that many rad: Newton's range; not so at a start on
                // a fine mesh: start again from the lagged solve), and the step-accuracy stop
                // only where it was nearer the step's solution than Dⁿ on an integrator that
                // leaves the stiff content undamped (it puts the predictor farther off in
                // Newmark runs, where the two-increment contraction is no estimate):
                // otherwise the step is converged to NEWTON_RTOL of the state
                let (w, l) = (&self.work, self.model.l);
                let off = scaled_distance(&w.d_try, &w.d_new, l);
                if off > PREDICTOR_ANGLE * l {
                    return Ok(false);
                }
                if !self.scheme.damps_stiff && off > scaled_distance(&w.d_try, &self.state.d, l) {
                    strict = true;
                }
            }
            std::mem::swap(&mut self.work.d_new, &mut self.work.d_try);
            std::mem::swap(&mut self.state.force, &mut self.work.force_try);
            match status {
                Convergence::Continue => continue,
                Convergence::Converged => return Ok(true),
                // the state check of the step reports it
                Convergence::Diverged => return Ok(false),
            }
        }
        Ok(false)
    }

    /// The control load of this step's pass: F^{k+1} into `force_try` and the response
    /// w_l K̂⁻¹ H F^{k+1} added to the pass's solution.
    #[inline(always)]
    fn apply_control(&mut self, active: bool, moments: Moments<'_>) {
        let Some(Actuation {
            controller,
            explicit,
        }) = self.actuation.as_mut()
        else {
            return;
        };
        let w = &mut self.work;
        let wl = self.scheme.wl;
        let prescribed = match moments {
            Moments::Law => None,
            Moments::Prescribed(f) => Some(f),
            Moments::Commanded => explicit.as_ref().map(|ex| &ex.moments[..]),
        };
        match prescribed {
            Some(f) => {
                w.force_try.copy_from_slice(f);
                controller.add_response(&self.lu, &mut w.d_try, f, wl);
            }
            None => controller.apply(
                &self.lu,
                &mut w.d_try,
                &self.state.d,
                active,
                &mut w.force_try,
                wl,
            ),
        }
    }

    /// Whether steps run on the AVX2 code path.
    pub fn uses_avx2(&self) -> bool {
        self.wide
    }

    /// Whether the last factorisation of K̂ needed row interchanges (the pivoted fallback
    /// of [`BandLu::factor_in_place`]).
    pub fn pivoted(&self) -> bool {
        self.lu.pivoted()
    }

    /// The model.
    pub fn model(&self) -> &Model {
        &self.model
    }
    /// Time t \[s\].
    pub fn t(&self) -> f64 {
        self.state.t
    }
    /// Time step Δt \[s\].
    pub fn dt(&self) -> f64 {
        self.scheme.coeffs.dt
    }
    /// Displacements D (global u, w, θ of nodes 1 … n).
    pub fn displacement(&self) -> &[f64] {
        &self.state.d
    }
    /// Velocities Ḋ.
    pub fn velocity(&self) -> &[f64] {
        &self.state.v
    }
    /// Accelerations D̈.
    pub fn acceleration(&self) -> &[f64] {
        &self.state.a
    }
    /// Control moments F at the current time [N·m] (empty without control).
    pub fn control_input(&self) -> &[f64] {
        &self.state.force
    }
    /// The control set-up, if any.
    pub fn control(&self) -> Option<&ControlSpec> {
        self.actuation.as_ref().map(|c| c.spec())
    }
    /// Tip force of the static start shape \[N\] (0 when started from a given shape).
    pub fn initial_tip_force(&self) -> f64 {
        self.initial_tip_force
    }
    /// Cost (15) of the current sample, J^k = Q* DᵀD + w FᵀF (0 without control).
    pub fn sample_cost(&self) -> f64 {
        self.control()
            .map_or(0.0, |c| c.cost(&self.state.d, &self.state.force))
    }
    /// Bending moments at the nodes (n+1 values, root first) of the current sample [N·m].
    pub fn bending_moments(&self, out: &mut [f64]) {
        self.model
            .bending_moments_at(&self.state.d, &self.state.angles, out);
    }
    /// Copies the state (t, D, Ḋ, D̈, F, counters) of `other`, a stepper of the same
    /// model and options, without allocating (e.g. to restart a benchmark).
    pub fn copy_state_from(&mut self, other: &Stepper) {
        let (st, o) = (&mut self.state, &other.state);
        st.t = o.t;
        st.d.copy_from_slice(&o.d);
        st.v.copy_from_slice(&o.v);
        st.a.copy_from_slice(&o.a);
        st.angles.copy_from_slice(&o.angles);
        st.force.copy_from_slice(&o.force);
        self.stats = other.stats;
        if let (Some(c), Some(o)) = (self.actuation.as_mut(), other.actuation.as_ref()) {
            c.controller.saturated = o.controller.saturated;
        }
    }
    /// Counters.
    pub fn stats(&self) -> Stats {
        self.stats
    }

    /// The chord strains of the current state ([`Strains`], see [`crate::diagnostics`]):
    /// per element j at its chord angle θ_j, the stretch of the deformational part
    /// d_def = T_j D_j − d_rigid (2b), ε_j = ((d_def)_u2 − (d_def)_u1) / l
    /// = (c_j Δu_j + s_j Δw_j − l (1 − c_j)) / l, the axial energy Σ ½ EA ε_j² l, the
    /// largest |ε_j|, the mean Σ |ε_j| / n and the mean shortening Σ (1 − c_j) / n. With
    /// gravity along the pipe or an end load, the axial energy and the mean stretch count
    /// the strain beyond the straight pipe's static strain under them,
    /// ε_g = (g_x (μ (L − x) + M_tip) − P)/EA at the element's middle (that stretch is not a
    /// parasitic axial motion); the largest |ε_j| counts the whole strain.
    pub fn strains(&self) -> Strains {
        let model = &self.model;
        match crate::model::loads::static_strain(&model.section) {
            None => self.strains_less::<false>((0.0, 0.0)),
            Some(eg) => self.strains_less::<true>(eg),
        }
    }

    /// [`Stepper::strains`], less the static strain ε_g,j = e₀ − j e₁ where `STATIC`: two
    /// elements at a time (lane = element j, j + 1; an odd count's last pair has an idle
    /// lane at rest, c = 1, which adds nothing).
    #[inline(always)]
    fn strains_less<const STATIC: bool>(&self, (eg0, eg1): (f64, f64)) -> Strains {
        let l = self.model.l;
        let (pl, inv_l, one) = (P::splat(l), P::splat(1.0 / l), P::splat(1.0));
        let z = P::zero();
        let (mut stretch, mut shortening, mut axial, mut max_strain) = (z, z, z, z);
        let angles = &self.state.angles[..];
        let ne = angles.len();
        let d = &self.state.d[..3 * ne];
        // element pair (j, j + 1) at (c, s) with its second nodes' (u, w) and static
        // strains; nodes j, j + 1's (u, w) are (u_prev.hi, u.lo), the root's zeros first
        let (mut u_prev, mut w_prev) = (z, z);
        let mut pair = |u2: P, w2: P, c: P, s: P, eg: P| {
            let (u1, w1) = (P::hi_lo(u_prev, u2), P::hi_lo(w_prev, w2));
            (u_prev, w_prev) = (u2, w2);
            // the same operations as (T D − d_rigid)_u2 − (…)_u1 of `to_local`
            let eps = (((c * u2 + s * w2) - pl * (one - c)) - (c * u1 + s * w1)) * inv_l;
            let eps_el = if STATIC { eps - eg } else { eps };
            max_strain = max_strain.at_least(eps.abs());
            stretch = stretch + eps_el.abs();
            // An inextensible pipe keeps each chord's length l, so its projection on the
            // undeformed axis shortens by Σ l(1 − cos θ_j): the kinematic scale that the
            // stretch of a nearly inextensible pipe must stay far below.
            shortening = shortening + (one - c);
            axial = axial + eps_el * eps_el;
        };
        let eg = |j: usize| eg0 - j as f64 * eg1;
        let statics = |j: usize| if STATIC { P::new(eg(j), eg(j + 1)) } else { z };
        let (full, tail) = (d.chunks_exact(6), angles.chunks_exact(2));
        let (d_tail, a_tail) = (full.remainder(), tail.remainder());
        for (j, (x, a)) in full.zip(tail).enumerate() {
            let (c, s) = (P::new(a[0].cos, a[1].cos), P::new(a[0].sin, a[1].sin));
            pair(P::new(x[0], x[3]), P::new(x[1], x[4]), c, s, statics(2 * j));
        }
        // an odd count's last element, with an idle lane at rest (c = 1: it adds nothing)
        if let ([u, w, _], [a]) = (d_tail, a_tail) {
            let r = Angle::REST;
            let eg = if STATIC { P::new(eg(ne - 1), 0.0) } else { z };
            pair(
                P::new(*u, 0.0),
                P::new(*w, 0.0),
                P::new(a.cos, r.cos),
                P::new(a.sin, r.sin),
                eg,
            );
        }
        let sum = |x: P| x.lo() + x.hi();
        let n = ne as f64;
        Strains {
            axial: 0.5 * self.model.section.ea * l * sum(axial),
            max_strain: max_strain.lo().max(max_strain.hi()),
            mean_stretch: sum(stretch) / n,
            mean_shortening: sum(shortening) / n,
        }
    }

    /// The energy split of the current state with its largest chord strains
    /// ([`EnergyParts`]), and the work that the assembled forces did since the level in
    /// `level` (see [`crate::diagnostics`], "work–energy identity"), which is then moved
    /// to the current level; 0 on the first call (an empty [`Level`]). `base_acc` is a_g
    /// now.
    ///
    /// One element pass computes, per element j at the current chord angle, the local force
    /// that the step assembles, f_j = f_l(θ_j) − k d_l − c v_l − m r a_g (the fictitious
    /// load (A7) with its fluid part, the elastic, fluid and damping terms, the weight and
    /// the base), rotated to global components, with the control moments and the end
    /// load on its second node; its work ½ (ΔD_j)ᵀ(f_jⁿ + f_jⁿ⁺¹) over the step; the
    /// kinetic energy ½ v_lᵀ m v_l and the power of the rotating mass matrix
    /// ½ vᵀ Ṁ v = Σ_j θ̇_j perp(v_l)ᵀ m v_l (trapezoidal in time, as the work); and the
    /// strain energy ½ d_defᵀ k_p d_def. The axial part is that of [`Stepper::strains`];
    /// the bending energy keeps the rest, so that axial + bending is the strain energy.
    ///
    /// Where the element matrices are split (and the flow is steady) the pass runs two
    /// elements at a time ([`pairs`]: lane = element j, j + 1, the same numbers to the bit).
    pub fn balance(&self, base_acc: f64, level: &mut Level) -> (EnergyParts, f64) {
        #[cfg(target_arch = "x86_64")]
        if self.wide {
            // SAFETY: `wide` is set only where the CPU reports AVX2 and FMA ([`Cpu::wide`]).
            return unsafe { self.balance_avx2(base_acc, level) };
        }
        self.balance_body(base_acc, level)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn balance_avx2(&self, base_acc: f64, level: &mut Level) -> (EnergyParts, f64) {
        self.balance_body(base_acc, level)
    }

    #[inline(always)]
    fn balance_body(&self, base_acc: f64, level: &mut Level) -> (EnergyParts, f64) {
        let model = &self.model;
        let st = &self.state;
        let l = model.l;
        let sec = &model.section;
        let ne = model.n_elements();
        // (an unsteady flow's sets lose their pair forms at the first refresh: its passes
        // are all scalar, so that a run never changes the layout of its level)
        let fast = self.flow.is_none() && self.sets.duo(0).is_some();
        let started = if fast {
            level.pairs.len() == ne.div_ceil(2)
        } else {
            level.force.len() == ne
        };
        if !started {
            if fast {
                level.pairs.resize(ne.div_ceil(2), Default::default());
                // one entry per element and the idle lane's
                level.force.resize(2 * ne.div_ceil(2), [0.0; 6]);
                level.pad.clear();
                level.pad.resize(2 * (st.d.len() + 6), 0.0);
            } else {
                level.force.resize(ne, [0.0; 6]);
                level.mass_rate.resize(ne, 0.0);
                level.theta.resize(ne, 0.0);
            }
            level.d.clear();
            level.d.extend_from_slice(&st.d);
        }
        // the end load at the current level, on the tip element's second node
        let mut nodal = None;
        let tip = st.d.len() - 3;
        if let Some((f, _)) = crate::model::loads::tip_force(sec, st.d[tip + 2]) {
            nodal = Some([f[0], f[1]]);
        }
        let rg = model.rigid_load(base_acc);
        let moving_base = rg.iter().any(|&x| x != 0.0);
        let mut out = EnergyParts::default();
        let mut sums = Sums::default();
        if fast {
            self.balance_pairs(level, started, nodal, &rg, moving_base, &mut out, &mut sums);
        } else {
            let dot = |a: &Vec6, b: &Vec6| {
                (a[0] * b[0] + a[1] * b[1])
                    + (a[2] * b[2] + a[3] * b[3])
                    + (a[4] * b[4] + a[5] * b[5])
            };
            let d_prev = &level.d;
            let (force, mass_rate, theta) = (
                &mut level.force[..ne],
                &mut level.mass_rate[..ne],
                &mut level.theta[..ne],
            );
            for fr in ElementPass::new(model, &st.angles).frames() {
                let (cs, sn) = (fr.angle.cos, fr.angle.sin);
                let j = fr.j;
                let (dg, vg) = (fr.dofs(&st.d), fr.dofs(&st.v));
                let (dl, vl) = (fr.local(&dg), fr.local(&vg));
                let rigid = rigid_rotation(l, fr.angle.theta, cs, sn);
                // the deformational part d_def = T D − d_rigid (see `Model::deformation`)
                let dd: Vec6 = std::array::from_fn(|i| dl[i] - rigid[i]);
                let ops = self.sets.ops(model, fr.kind);
                let (kd, cv, mv, kpd) = ops.balance(&dl, &vl, &dd);
                let fict = model.fictitious_load_local(j, fr.angle);
                let mut f: Vec6 = std::array::from_fn(|i| fict[i] - kd[i] - cv[i]);
                if moving_base {
                    let mr = ops.m(&fr.local(&rg));
                    for i in 0..6 {
                        f[i] -= mr[i];
                    }
                }
                let mut fg = fr.global(&f);
                if let (Some(nf), true) = (nodal, j == ne - 1) {
                    fg[3] += nf[0];
                    fg[4] += nf[1];
                }
                sums.e_s += dot(&dd, &kpd);
                out.kinetic += dot(&vl, &mv);
                let g = dot(&perp(&vl), &mv);
                if started {
                    let dp = fr.dofs(d_prev);
                    let fp = &force[j];
                    let ddg: Vec6 = std::array::from_fn(|i| dg[i] - dp[i]);
                    let fs: Vec6 = std::array::from_fn(|i| fp[i] + fg[i]);
                    sums.work += dot(&ddg, &fs);
                    sums.mass_work += (fr.angle.theta - theta[j]) * (mass_rate[j] + g);
                }
                force[j] = fg;
                mass_rate[j] = g;
                theta[j] = fr.angle.theta;
            }
        }
        let Sums {
            e_s,
            mut work,
            mass_work,
        } = sums;
        // the control moments' work on the nodal rotations
        if let Some(act) = &self.actuation {
            let d_prev = &level.d;
            let nf = level.nodal.len();
            level.nodal.resize(st.force.len(), 0.0);
            for (i, f) in st.force.iter().enumerate() {
                let k = act.spec().dof(i);
                if started && nf == st.force.len() {
                    work += (st.d[k] - d_prev[k]) * (level.nodal[i] + f);
                }
                level.nodal[i] = *f;
            }
        }
        if !fast || self.actuation.is_some() {
            level.d.copy_from_slice(&st.d);
        }
        out.strains = self.strains();
        out.kinetic *= 0.5;
        out.bending = 0.5 * e_s - out.strains.axial;
        (out, 0.5 * (work + mass_work))
    }

    /// The element pass of [`Stepper::balance_body`] two elements at a time
    /// ([`pairs`]: the same operations lane by lane, the sums in element order).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn balance_pairs(
        &self,
        level: &mut Level,
        started: bool,
        nodal: Option<[f64; 2]>,
        rg: &Vec6,
        moving_base: bool,
        out: &mut EnergyParts,
        sums: &mut Sums,
    ) {
        let model = &self.model;
        let st = &self.state;
        let sec = &model.section;
        let (l, ea, ei) = (model.l, sec.ea, sec.ei);
        let ne = model.n_elements();
        let n = st.d.len();
        // D and Ḋ padded: the root's zeros, nodes 1 … n, the idle lane's zeros
        let (pd, pv) = level.pad.split_at_mut(n + 6);
        pd[3..n + 3].copy_from_slice(&st.d);
        pv[3..n + 3].copy_from_slice(&st.v);
        let (pd, pv) = (&*pd, &*pv);
        // the constants of the fictitious load (A7) as `element::fictitious_load` forms them
        let (k12, k6) = (P::splat(12.0 * ei / (l * l)), P::splat(6.0 * ei / l));
        let (pl, pea, one) = (P::splat(l), P::splat(ea), P::splat(1.0));
        let rgd = Duo::splat(rg);
        // the end load on lane `ne − 1 mod 2` of the last pair, −0 on the other (exact)
        let end = nodal.map(|nf| {
            let on = |x: f64| {
                if ne % 2 == 1 {
                    P::new(x, -0.0)
                } else {
                    P::new(-0.0, x)
                }
            };
            (on(nf[0]), on(nf[1]))
        });
        let angles = &st.angles;
        let np = ne.div_ceil(2);
        let force = &mut level.force[..2 * np];
        for (p, lv) in level.pairs[..np].iter_mut().enumerate() {
            let j = 2 * p;
            let both = j + 1 < ne;
            let (a0, a1) = (angles[j], if both { angles[j + 1] } else { Angle::REST });
            let th = P::new(a0.theta, a1.theta);
            let (c, s) = (P::new(a0.cos, a1.cos), P::new(a0.sin, a1.sin));
            let ns = s.negated();
            let ops = self.sets.duo(p).unwrap();
            let (dg, vg) = (Duo::gather(pd, j), Duo::gather(pv, j));
            let (dl, vl) = (dg.to_local(c, s, ns), vg.to_local(c, s, ns));
            let z = P::zero();
            let rigid = Duo([z, z, th, pl * (one - c), pl * s, th]);
            // the deformational part d_def = T D − d_rigid (see `Model::deformation`)
            let dd = dl - rigid;
            let es = dd.dot(ops.kp.mul(&dd));
            // the fictitious load (A7), `element::fictitious_load` lane by lane
            let (ax, sm) = (pea * (one - c), th - s);
            let (b, cc) = (k12 * sm, k6 * sm);
            let mut fict = Duo([ax.negated(), b, cc, ax, b.negated(), cc]);
            if let Some(kf) = &ops.kf {
                fict = fict + kf.mul_rows(&rigid);
            }
            let mut f = (fict - ops.k.mul(&dl)) - ops.c.mul(&vl);
            if moving_base {
                f = f - ops.m.mul(&rgd.to_local(c, s, ns));
            }
            let mut fg = f.to_global(c, s);
            if let (Some((e0, e1)), true) = (end, p == np - 1) {
                fg.0[3] = fg.0[3] + e0;
                fg.0[4] = fg.0[4] + e1;
            }
            let mv = ops.m.mul(&vl);
            let kin = vl.dot(mv);
            let g = vl.perp().dot(mv);
            let (w, mw) = if started {
                let (f0, f1) = (&force[j], &force[j + 1]);
                let fp = Duo(std::array::from_fn(|i| P::new(f0[i], f1[i])));
                ((dg - Duo(lv.d)).dot(fp + fg), (th - lv.theta) * (lv.g + g))
            } else {
                (z, z)
            };
            *lv = crate::diagnostics::PairLevel {
                d: dg.0,
                theta: th,
                g,
            };
            (force[j], force[j + 1]) = (fg.lane(false), fg.lane(true));
            // the sums in element order: lane lo, then lane hi where it is an element
            let mut add = |x: f64, y: f64, z: f64, u: f64| {
                sums.e_s += x;
                out.kinetic += y;
                if started {
                    sums.work += z;
                    sums.mass_work += u;
                }
            };
            add(es.lo(), kin.lo(), w.lo(), mw.lo());
            if both {
                add(es.hi(), kin.hi(), w.hi(), mw.hi());
            }
        }
    }

    /// Total energy ½ ḊᵀMḊ + Σ ½ d_defᵀ k_p d_def \[J\].
    pub fn energy(&self) -> f64 {
        self.model.kinetic_energy(&self.state.d, &self.state.v)
            + self.model.strain_energy(&self.state.d)
    }
}

/// ‖S(a − b)‖∞, S scaling the rotations by the element length `l` (the Newton norm).
#[inline(always)]
fn scaled_distance(a: &[f64], b: &[f64], l: f64) -> f64 {
    a.iter()
        .zip(b)
        .enumerate()
        .map(|(i, (x, y))| ((x - y) * if i % 3 == 2 { l } else { 1.0 }).abs())
        .fold(0.0, f64::max)
}

/// Adds w F(θ_L) of the end load ([`crate::model::loads::tip_force`]) to the tip node's
/// (u, w) in `out`, θ_L taken from the displacements `d` (nothing without an end load).
#[inline(always)]
fn add_end_load(model: &Model, d: &[f64], w: f64, out: &mut [f64]) {
    let tip = d.len() - 3;
    if let Some((f, _)) = crate::model::loads::tip_force(&model.section, d[tip + 2]) {
        out[tip] += w * f[0];
        out[tip + 1] += w * f[1];
    }
}

/// Element j's part of the step load R̂ (4), (12) without control, in its frame, from its
/// products: m x + c y + (1−α_f) f, with x, y the local history terms and f the
/// fictitious load f_l(θ_j) (A7) — or, for its derivative in θ_j, the products at
/// perp(x), perp(y) and ∂f_l/∂θ. The one right-hand-side convention of the step: the
/// paper's solve takes D = K̂⁻¹ R̂, and Newton's residual is K̂ D − R̂.
#[inline(always)]
fn step_load(mx: &Vec6, cy: &Vec6, f: &Vec6, wl: f64) -> Vec6 {
    std::array::from_fn(|i| mx[i] + cy[i] + wl * f[i])
}

/// Element j's part of the step residual r(D) = K̂ D − R̂ at the iterate's DOFs `de`
/// (global components), q = k̂ y_d − (m y_x + c y_y + w_l f_l(θ_j)), with the local vectors
/// (y_d, y_x, y_y) it used: y_x, y_y the history terms `hist` = (x, y) of the step's first
/// pass (d, v, a and a_g do not change over its passes), x rooted at `root`.
#[inline(always)]
fn element_residual(
    model: &Model,
    ops: &pass::Ops<'_>,
    fr: &pass::Frame,
    de: &Vec6,
    hist: (&[f64], &[f64]),
    root: [f64; 3],
    wl: f64,
) -> (Vec6, [Vec6; 3]) {
    let (x, y) = fr.dofs_rooted2(hist.0, root, hist.1, [0.0; 3]);
    let (yd, yx, yy) = (fr.local(de), fr.local(&x), fr.local(&y));
    let (kd, mx, cy) = ops.khat_m_c(&yd, &yx, &yy);
    let load = step_load(&mx, &cy, &model.fictitious_load_local(fr.j, fr.angle), wl);
    (std::array::from_fn(|i| kd[i] - load[i]), [yd, yx, yy])
}

/// A state that is not finite, or a displacement beyond [`DIVERGENCE_LIMIT`] lengths
/// (after step 0), is a divergence error.
#[inline(always)]
fn check_state(length: f64, step: usize, time: f64, x: &[f64]) -> Result<()> {
    let lim = DIVERGENCE_LIMIT * length;
    for node in x.chunks_exact(3) {
        for (a, v) in node.iter().enumerate() {
            if !v.is_finite() {
                return Err(Error::Divergence {
                    step,
                    time,
                    reason: format!("non-finite state ({v})"),
                });
            }
            if a != 2 && step > 0 && v.abs() > lim {
                return Err(Error::Divergence {
                    step,
                    time,
                    reason: format!("|displacement| = {} m exceeds 10 L = {lim} m", v.abs()),
                });
            }
        }
    }
    Ok(())
}

/// The outcome of [`ElementPass::assemble_factored`] as a result: a divergence error
/// (`reason`) when the matrix is singular.
#[inline(always)]
fn factored(done: Factored, step: usize, time: f64, reason: &str) -> Result<()> {
    match done {
        Factored::Singular => Err(Error::Divergence {
            step,
            time,
            reason: reason.into(),
        }),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::params::Pipe;
    use crate::spec::Start;

    fn sim(v: f64, start: Start) -> Simulation {
        let mut s = Simulation::paper(Pipe::lin_tsai_1997(), v, 1);
        s.start = start;
        s
    }

    /// The AVX2 code path computes the same operations in the same order as the baseline
    /// one (Rust never fuses a · b + c), so the two agree bit for bit: here over 300
    /// controlled steps with the consistent weighting, and 50 steps of a 200-element mesh
    /// with the Newton corrector. (Where the CPU lacks AVX2 both runs take the baseline path.)
    #[test]
    fn avx2_and_baseline_paths_agree_bit_for_bit() {
        use crate::control::law::Weighting;
        use crate::spec::{Control, Corrector};
        let mut controlled = sim(22.0, Start::StaticTip(0.05));
        controlled.control = Some(Control {
            weighting: Weighting::Consistent,
            ..Control::instantaneous(vec![0.5], 6.0, 1.0)
        });
        let mut p = Pipe::lin_tsai_1997();
        p.n_elements = 200;
        let mut fine = Simulation::paper(p.clone(), 22.0, 1);
        fine.start = Start::Displacement(crate::statics::linear_tip_shape(&p, 1e-2));
        fine.iterations = 4;
        fine.corrector = Corrector::Newton;
        for (spec, n) in [(controlled, 300), (fine, 50)] {
            let mut runs = [Cpu::Baseline, Cpu::Auto].map(|cpu| {
                let s = Stepper::new(&Simulation {
                    cpu,
                    ..spec.clone()
                })
                .unwrap();
                assert!(cpu == Cpu::Auto || !s.uses_avx2());
                (s, Vec::new())
            });
            for (s, energy) in runs.iter_mut() {
                let mut level = crate::diagnostics::Level::default();
                for _ in 0..n {
                    s.step(0.0).unwrap();
                    let (parts, w) = s.balance(0.0, &mut level);
                    energy.push([parts.kinetic, parts.bending, parts.strains.axial, w]);
                }
            }
            let [(a, ea), (b, eb)] = &runs;
            assert!(a.displacement().iter().any(|&x| x != 0.0));
            assert_eq!(a.displacement(), b.displacement());
            assert_eq!(a.velocity(), b.velocity());
            assert_eq!(a.acceleration(), b.acceleration());
            assert_eq!(a.control_input(), b.control_input());
            assert_eq!(ea, eb);
        }
    }

    fn tip_amplitude(v: f64, t_end: f64) -> (f64, f64) {
        let p = Pipe::lin_tsai_1997();
        let start = Start::Displacement(crate::statics::linear_tip_shape(&p, 1e-3));
        let mut s = Stepper::new(&sim(v, start)).unwrap();
        let n = (t_end / 1e-3) as usize;
        let mut early: f64 = 0.0;
        let mut late: f64 = 0.0;
        for k in 0..n {
            s.step(0.0).unwrap();
            let w = s.displacement()[3 * p.n_elements - 2].abs();
            if k < n / 4 {
                early = early.max(w);
            }
            if k > 3 * n / 4 {
                late = late.max(w);
            }
        }
        (early, late)
    }

    #[test]
    fn stable_below_and_unstable_above_critical_speed() {
        let (e18, l18) = tip_amplitude(18.0, 2.0);
        assert!(l18 < 0.5 * e18, "18 m/s: {e18} → {l18}");
        let (e22, l22) = tip_amplitude(22.0, 2.0);
        assert!(l22 > 2.0 * e22, "22 m/s: {e22} → {l22}");
    }

    fn energy_drift(w: f64) -> f64 {
        let mut s = Stepper::new(&sim(0.0, Start::StaticTip(w))).unwrap();
        let e0 = s.energy();
        let mut worst: f64 = 0.0;
        for _ in 0..2000 {
            s.step(0.0).unwrap();
            worst = worst.max((s.energy() / e0 - 1.0).abs());
        }
        worst
    }

    /// v = 0, released from the non-linear static shape with tip w = 1 mm: the energy
    /// ½ḊᵀMḊ + Σ½d_defᵀk_p d_def stays constant within 1e-6 over 2 s. What drift there is
    /// comes from the non-linear terms (lagged R_f): it falls with the amplitude squared.
    #[test]
    fn energy_conserved_at_rest_small_amplitude() {
        let (big, small) = (energy_drift(1e-3), energy_drift(1e-4));
        assert!(big < 1e-6, "1 mm: relative energy drift {big}");
        let ratio = big / small;
        assert!(
            (50.0..200.0).contains(&ratio),
            "drift ratio 1 mm / 0.1 mm = {ratio} (expected ≈ 100)"
        );
    }

    /// A gain law with noisy, delayed sensors and a lag, checkpointed after 40 steps and
    /// restored into a fresh stepper of the same simulation, continues bit for bit.
    #[test]
    fn snapshot_restores_bit_for_bit() {
        use crate::control::law::{ControlLaw, Weighting};
        use crate::control::sensors::{Feedback, Gain, Output, Sensing};
        let mut s = sim(22.0, Start::StaticTip(0.05));
        s.control = Some(crate::spec::Control {
            actuators: vec![0.5],
            q_over_w: 1.0,
            w: 1.0,
            t_on: 0.0,
            max_moment: Some(0.005),
            law: ControlLaw::Gain,
            weighting: Weighting::Nodal,
            feedback: Feedback {
                gain: Some(Gain {
                    rows: 1,
                    cols: 2,
                    values: vec![0.3, 0.01],
                }),
                sensing: Sensing::Outputs(vec![
                    Output::parse("tip_w").unwrap(),
                    Output::parse("moment@0").unwrap(),
                ]),
                noise: vec![1e-5, 1e-3],
                delay: 2,
                seed: 4,
                estimator: None,
            },
            lag: Some(3e-3),
        });
        let mut a = Stepper::new(&s).unwrap();
        for _ in 0..40 {
            a.step(0.0).unwrap();
        }
        let snap = a.snapshot();
        let mut b = Stepper::new(&s).unwrap();
        b.restore(&snap).unwrap();
        for _ in 0..60 {
            a.step(0.0).unwrap();
            b.step(0.0).unwrap();
        }
        assert_eq!(a.displacement(), b.displacement());
        assert_eq!(a.control_input(), b.control_input());
        assert_eq!(a.measurement(), b.measurement());
        assert_eq!(a.stats(), b.stats());
        assert!(a.stats().saturated > 0);
        // a snapshot of another shape is refused
        let short = Snapshot {
            floats: vec![0.0; 3],
            ints: vec![],
        };
        assert!(b.restore(&short).is_err());
    }

    #[test]
    fn divergence_is_an_error() {
        let p = Pipe::lin_tsai_1997();
        let mut d = vec![0.0; p.n_dof()];
        d[1] = f64::NAN;
        assert!(Stepper::new(&sim(0.0, Start::Displacement(d))).is_err());
    }
}
