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
//! history terms keep Dᵗ, Ḋᵗ, D̈ᵗ), until ‖ΔD‖∞ ≤ 1e-10 L.
//!
//! Base excitation: a transverse base acceleration a_g enters as −Mᵗ r a_g with r the rigid
//! transverse translation of every node, root included (fluid mass included, as M holds it);
//! displacements are relative to the base. The weight of a vertical pipe enters the same
//! way, −Mᵗ r_g with r_g = −g_x along the undeformed axis at every node
//! ([`Model::rigid_load`]): a dead load that follows the rotated element masses.
//!
//! Unsteady flow ([`crate::simulation::FlowSpeed::Sampled`]): before step k → k+1 the
//! model and K̂'s element matrices are rebuilt for v_{k+1}, v̇_{k+1} (C, K and the
//! fluid-acceleration stiffness μf v̇ ∫(L − x)NᵀN_xx), so that every term of the step,
//! history included, is the one of equilibrium (1) at t_{k+1}; such a step allocates
//! (one element set per element). The control law uses the step's K̂.

use crate::assembly::{Angle, FluidBasis, Model};
use crate::banded::{BandLu, Factored};
use crate::control::{ControlLaw, ControlSpec, Controller};
use crate::element::{Mat6, Split, SplitQuad, Vec6};
use crate::error::{Error, Result};
use crate::newmark::NewmarkCoeffs;
use crate::sensors::{Estimator, Sensing, SensorState};
use crate::simulation::{Corrector, Integrator, Record, Simulation};
use crate::transform::{to_global, to_local};

/// Fixed-point corrector convergence tolerance, relative to the pipe length.
pub const CORRECTOR_TOL: f64 = 1e-10;
/// Newton corrector tolerance: ‖ΔD‖∞ ≤ NEWTON_RTOL · max(‖D‖∞, 1e-3 L), with the rotation
/// DOFs scaled by the element length so that one tolerance fits u, w and θ at any mesh.
pub const NEWTON_RTOL: f64 = 1e-9;
/// A Newton increment that stops shrinking (less than halved) below this share of the
/// state has reached the round-off floor of the step (fine meshes): the step is converged.
pub const NEWTON_FLOOR: f64 = 1e-6;
/// A displacement beyond this multiple of L is a divergence.
pub const DIVERGENCE_LIMIT: f64 = 10.0;

/// Work counters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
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

/// The energy split of the current state and its largest chord strains (see
/// [`Stepper::energy_parts`]).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EnergyParts {
    /// Axial strain energy Σ ½ EA ε_j² l [J].
    pub axial: f64,
    /// Bending strain energy (the deformational strain energy less the axial part) [J].
    pub bending: f64,
    /// Kinetic energy ½ ḊᵀMḊ [J].
    pub kinetic: f64,
    /// Largest chord stretch |ε_j| = |(d_def)_u2 − (d_def)_u1| / l of any element.
    pub max_strain: f64,
    /// Mean chord stretch Σ_j |ε_j| l / L.
    pub mean_stretch: f64,
    /// Mean shortening of the chords' projection on the undeformed axis that an
    /// inextensible pipe would show, Σ_j l (1 − cos θ_j) / L.
    pub mean_shortening: f64,
}

/// The state (D, Ḋ, D̈, t) of a pipe at one flow speed and its stepping workspace.
#[derive(Debug, Clone)]
pub struct Stepper {
    model: Model,
    coeffs: NewmarkCoeffs,
    iterations: usize,
    corrector: Corrector,
    /// Generalized-α weights (0, 0 for Newmark) and the load weights 1 − α_m, 1 − α_f.
    alpha_m: f64,
    alpha_f: f64,
    wm: f64,
    wl: f64,
    /// Generalized-α history −α_m M D̈ⁿ − α_f (f_int(Dⁿ, Ḋⁿ) − Rⁿ) (unused for Newmark).
    hist: Vec<f64>,
    /// a_g at the current level (for the generalized-α history).
    ag: f64,
    /// K̂ of each distinct element ([`Model::kind`]).
    khat_local: Vec<Mat6>,
    /// The same, scaled as S k̂ S with the rotations solved as l·θ (see [`BandLu::nodal`]).
    khat_scaled: Vec<Mat6>,
    /// k_l − k_p of each distinct element: the fluid stiffness and the springs (the
    /// non-conservative power of the diagnostics).
    kf_local: Vec<Mat6>,
    /// m, c, k_p and k_l − k_p of each distinct element packed for products, when every
    /// element matrix is split (empty otherwise).
    packed: Vec<Packed>,
    /// Steps and diagnostics run on the AVX2 code path ([`avx2_available`]).
    wide: bool,
    t: f64,
    d: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    d_new: Vec<f64>,
    d_try: Vec<f64>,
    /// The history terms x, y of [`history_at`] at every DOF (formed once per DOF, not once
    /// per element).
    hx: Vec<f64>,
    hy: Vec<f64>,
    angles: Vec<Angle>,
    /// Chord angles of `d` (kept from the end of the last step: the next step's first
    /// pass and the recorded bending moments reuse them).
    angles_d: Vec<Angle>,
    lu: BandLu,
    controller: Option<Controller>,
    force: Vec<f64>,
    force_try: Vec<f64>,
    stats: Stats,
    initial_tip_force: f64,
    /// The sensor of an explicit law (see [`crate::sensors`]).
    sensor: Option<SensorState>,
    /// The command u_k of an explicit law, and the moment F^{k+1} it gives.
    cmd: Vec<f64>,
    f_cmd: Vec<f64>,
    /// e^{−Δt/τ} of the actuator lag (0 without lag).
    lag_a: f64,
    /// The Kalman filter of an explicit gain law, if any.
    estimator: Option<Estimator>,
    /// An unsteady flow: the speed samples, μf and the fluid parts of the element
    /// matrices (the model's fluid terms are set anew each step).
    flow: Option<(crate::simulation::FlowSpeed, f64, Box<FluidBasis>)>,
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
        avx2_available()?; // (a bad PIPEFLOW_CPU is reported here)
        let (force, d0) = sim.initial_state()?;
        let control = match &sim.control {
            Some(c) => Some(c.resolve_for(
                &sim.pipe,
                sim.flow_speed.initial(),
                sim.formulation,
                sim.integrator,
                sim.dt,
            )?),
            None => None,
        };
        let mut s = Self::from_parts(
            sim.model(),
            sim.dt,
            sim.integrator,
            sim.iterations,
            control,
            &d0,
            sim.base_acceleration_at(0),
        )?;
        s.corrector = sim.corrector;
        s.initial_tip_force = force;
        if sim.flow_speed.is_unsteady() {
            let basis = Box::new(FluidBasis::new(&s.model));
            s.flow = Some((sim.flow_speed.clone(), sim.pipe.mu_f(), basis));
        }
        if let Some(cn) = &s.controller {
            if cn.spec.law.is_explicit() {
                let carries_f = s.alpha_f != 0.0;
                let m = cn
                    .spec
                    .feedback
                    .n_measured(s.model.n_elements(), cn.spec.r(), carries_f);
                s.sensor = Some(SensorState::new(&cn.spec.feedback, m));
                s.lag_a = cn.spec.lag.map_or(0.0, |tau| (-sim.dt / tau).exp());
                if let (Some(l), Sensing::Outputs(outs)) =
                    (&cn.spec.feedback.estimator, &cn.spec.feedback.sensing)
                {
                    let plant = crate::closed_loop::discrete_plant(
                        &s.model.section,
                        s.model.formulation,
                        sim.dt,
                        sim.integrator,
                        &cn.spec.nodes,
                    )?;
                    let n_z = plant.phi.nrows();
                    let r = cn.spec.r();
                    let rows = crate::sensors::output_rows(&s.model, outs)?;
                    let n_dof = s.model.n_dof();
                    let m = outs.len();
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
                    s.estimator = Some(Estimator::new(phi, gamma, c, l));
                }
                s.sample_sensor();
            }
        }
        Ok(s)
    }

    /// A stepper of `model` starting from displacement `d0` at rest (Ḋ⁰ = 0), t = 0, with
    /// D̈⁰ from (1) (the flow on, and the base acceleration `base_acc0` at t = 0).
    #[allow(clippy::too_many_arguments)]
    fn from_parts(
        model: Model,
        dt: f64,
        integrator: Integrator,
        iterations: usize,
        control: Option<ControlSpec>,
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
        let coeffs = integrator.coeffs(dt)?;
        let (alpha_m, alpha_f) = integrator.alphas();
        let (wm, wl) = (1.0 - alpha_m, 1.0 - alpha_f);
        let ne = model.n_elements();
        let ElementSets {
            khat: khat_local,
            scaled: khat_scaled,
            kf: kf_local,
            packed,
        } = element_khat(&model, &coeffs, wm, wl);
        let r = control.as_ref().map_or(0, |c| c.r());
        let mut s = Stepper {
            coeffs,
            iterations,
            corrector: Corrector::FixedPoint,
            alpha_m,
            alpha_f,
            wm,
            wl,
            hist: vec![
                0.0;
                if alpha_m != 0.0 || alpha_f != 0.0 {
                    n
                } else {
                    0
                }
            ],
            ag: base_acc0,
            khat_local,
            khat_scaled,
            kf_local,
            packed,
            wide: avx2_available().unwrap_or(false),
            t: 0.0,
            d: d0.to_vec(),
            v: vec![0.0; n],
            a: vec![0.0; n],
            d_new: vec![0.0; n],
            d_try: vec![0.0; n],
            hx: vec![0.0; n],
            hy: vec![0.0; n],
            angles: vec![Angle::default(); ne],
            angles_d: vec![Angle::default(); ne],
            // rotations solved as l·θ (see `banded`): no row interchanges at any mesh
            lu: BandLu::nodal(rotation_scale(n, model.l)),
            controller: control.map(|c| Controller::new(c, n)),
            force: vec![0.0; r],
            force_try: vec![0.0; r],
            stats: Stats::default(),
            initial_tip_force: 0.0,
            sensor: None,
            cmd: vec![0.0; r],
            f_cmd: vec![0.0; r],
            lag_a: 0.0,
            estimator: None,
            flow: None,
            model,
        };
        s.initial_acceleration(base_acc0)?;
        Ok(s)
    }

    /// D̈⁰ from (1): M⁰ D̈⁰ = R_f(θ⁰) − M⁰ r a_g(0) − C⁰ Ḋ⁰ − K⁰ D⁰ (F⁰ = 0).
    fn initial_acceleration(&mut self, base_acc0: f64) -> Result<()> {
        let model = &self.model;
        model.chord_angles(&self.d, &mut self.angles_d);
        let inv_l = 1.0 / model.l;
        let rhs = &mut self.d_new;
        rhs.fill(0.0);
        for j in 0..model.n_elements() {
            let an = self.angles_d[j];
            let e = model.element(j);
            let mg = model.rotate(an.cos, an.sin, &e.m);
            self.lu.put_element(j, &scale_rotations(&mg, inv_l));
            let dl = to_local(an.cos, an.sin, &model.gather(&self.d, j));
            let vl = to_local(an.cos, an.sin, &model.gather(&self.v, j));
            let rl = to_local(an.cos, an.sin, &model.rigid_load(base_acc0));
            let f = model.fictitious_load_local(j, an);
            let (kd, cv, mr) = (
                model.mv(&e.k, &dl),
                model.mv(&e.c, &vl),
                model.mv(&e.m, &rl),
            );
            let loc: Vec6 = std::array::from_fn(|i| f[i] - kd[i] - cv[i] - mr[i]);
            model.scatter_add(rhs, j, &to_global(an.cos, an.sin, &loc));
        }
        if !self.lu.factor() {
            return Err(Error::Divergence {
                step: 0,
                time: 0.0,
                reason: "singular mass matrix".into(),
            });
        }
        self.lu.solve(rhs);
        self.a.copy_from_slice(rhs);
        check_state(self.model.section.length, 0, 0.0, &self.a)?;
        Ok(())
    }

    /// Assembles K̂ (3) at the chord angles of the displacements `geom` into `lu` (band
    /// storage, not factorised). For benchmarks and diagnostics; the step does the same.
    /// The matrix is stored scaled as S K̂ S, as the step factorises it ([`BandLu::nodal`]).
    pub fn effective_stiffness(&self, geom: &[f64], lu: &mut BandLu) {
        let model = &self.model;
        for j in 0..model.n_elements() {
            let an = model.chord_angle(geom, j);
            let g = model.rotate(an.cos, an.sin, &self.khat_scaled[model.kind(j)]);
            lu.put_element(j, &g);
        }
    }

    /// An empty band matrix of K̂'s shape and scaling (for
    /// [`Stepper::effective_stiffness`]).
    pub fn band_workspace(&self) -> BandLu {
        BandLu::nodal(rotation_scale(self.model.n_dof(), self.model.l))
    }

    /// Assembles K̂ at the geometry of `geom` and R̂ (without control) into `self.d_try`,
    /// factorises K̂ and solves, leaving D₀ = K̂⁻¹R̂ in `self.d_try`.
    ///
    /// One pass over the elements forms each element's rotated K̂ (on the axial and bending
    /// blocks only where the element matrices are split: 20 of 36 non-zeros), writes it
    /// straight into the band rows ([`BandLu::put_element`]: no clearing pass) and adds its
    /// part of R̂ from the history terms formed once per DOF.
    #[inline(always)]
    fn solve_pass(
        &mut self,
        use_new_geometry: bool,
        base_acc: f64,
        step: usize,
        time: f64,
    ) -> Result<()> {
        let model = &self.model;
        let c = &self.coeffs.a;
        let angles = if use_new_geometry {
            model.chord_angles(&self.d_new, &mut self.angles);
            &self.angles
        } else {
            &self.angles_d
        };
        let ne = model.n_elements();
        let rg = model.rigid_load(base_acc);
        let (wm, wl) = (self.wm, self.wl);
        // the free DOFs start at node 1: DOF 3k + a is component a of node k + 1
        for ((((hx, hy), d), v), a) in self
            .hx
            .chunks_exact_mut(3)
            .zip(self.hy.chunks_exact_mut(3))
            .zip(self.d.chunks_exact(3))
            .zip(self.v.chunks_exact(3))
            .zip(self.a.chunks_exact(3))
        {
            for i in 0..3 {
                hx[i] = wm * (c[0] * d[i] + c[2] * v[i] + c[3] * a[i]) - wl * rg[i];
                hy[i] = wl * (c[1] * d[i] + c[4] * v[i] + c[5] * a[i]);
            }
        }
        let rhs = &mut self.d_try;
        loop {
            for j in 0..ne {
                let an = angles[j];
                let (cs, sn) = (an.cos, an.sin);
                let kind = model.kind(j);
                self.lu
                    .put_element(j, &model.rotate(cs, sn, &self.khat_scaled[kind]));
                let (x, y) = history_at(&self.hx, &self.hy, j, &rg, wl);
                let (xl, yl) = (to_local(cs, sn, &x), to_local(cs, sn, &y));
                let (mx, cy) = match self.packed.get(kind) {
                    Some(pk) => (pk.m.mul(&xl), pk.c.mul(&yl)),
                    None => {
                        let e = &model.kinds()[kind];
                        (model.mv(&e.m, &xl), model.mv(&e.c, &yl))
                    }
                };
                let f = model.fictitious_load_local(j, an);
                let loc: Vec6 = std::array::from_fn(|i| mx[i] + cy[i] + wl * f[i]);
                // (in element order: node j + 1's entries written, node j's added)
                let r = to_global(cs, sn, &loc);
                if j == 0 {
                    rhs[..3].copy_from_slice(&r[3..]);
                } else {
                    let out: &mut [f64; 6] = (&mut rhs[3 * j - 3..3 * j + 3]).try_into().unwrap();
                    for k in 0..3 {
                        out[k] += r[k];
                    }
                    out[3..].copy_from_slice(&r[3..]);
                }
            }
            for (r, h) in rhs.iter_mut().zip(&self.hist) {
                *r += h;
            }
            if factor_assembled(&mut self.lu, step, time, "singular effective stiffness K̂")? {
                break;
            }
        }
        self.stats.solves += 1;
        self.lu.solve(rhs);
        Ok(())
    }

    /// Generalized-α history at level n (geometry θⁿ):
    /// h = −α_m Mⁿ D̈ⁿ − α_f (Kⁿ Dⁿ + Cⁿ Ḋⁿ − R_f(θⁿ) + Mⁿ r a_gⁿ − H Fⁿ).
    #[inline(always)]
    fn generalized_alpha_history(&mut self) {
        let model = &self.model;
        let h = &mut self.hist;
        h.fill(0.0);
        let (am, af) = (self.alpha_m, self.alpha_f);
        let rg = model.rigid_load(self.ag);
        for j in 0..model.n_elements() {
            let an = self.angles_d[j];
            let e = model.element(j);
            let (cs, sn) = (an.cos, an.sin);
            let dl = to_local(cs, sn, &model.gather(&self.d, j));
            let vl = to_local(cs, sn, &model.gather(&self.v, j));
            let al = to_local(cs, sn, &model.gather(&self.a, j));
            let rl = to_local(cs, sn, &rg);
            // M (α_m D̈ + α_f r a_g) as one product
            let w: Vec6 = std::array::from_fn(|i| am * al[i] + af * rl[i]);
            let (kd, cv, mw) = match self.packed.get(model.kind(j)) {
                Some(pk) => (pk.k.mul(&dl), pk.c.mul(&vl), pk.m.mul(&w)),
                None => (model.mv(&e.k, &dl), model.mv(&e.c, &vl), model.mv(&e.m, &w)),
            };
            let f = model.fictitious_load_local(j, an);
            let loc: Vec6 = std::array::from_fn(|i| -mw[i] - af * (kd[i] + cv[i] - f[i]));
            model.scatter_add(h, j, &to_global(cs, sn, &loc));
        }
        if let Some(cn) = &self.controller {
            for (i, fi) in self.force.iter().enumerate() {
                h[cn.spec.dof(i)] += af * fi;
            }
        }
    }

    /// One Newton pass about the iterate `d_new`: assembles the step residual r(D) (no
    /// control load of this step) and its tangent J = K̂ + (∂r/∂θ_j) ⊗ ∇θ_j (rotation of
    /// every element term and the fictitious load differentiated in θ_j; the chord angle
    /// θ_j = atan2(Δw, l + Δu) differentiated in the nodal u, w), factorises J and leaves
    /// D₀ = D − J⁻¹ r in `d_try`.
    #[inline(always)]
    fn newton_pass(&mut self, base_acc: f64, step: usize, time: f64) -> Result<()> {
        let model = &self.model;
        model.chord_angles(&self.d_new, &mut self.angles);
        let inv_l = 1.0 / model.l;
        let res = &mut self.d_try;
        let ne = model.n_elements();
        let rg = model.rigid_load(base_acc);
        let wl = self.wl;
        let l = model.l;
        self.stats.solves += 1;
        // the tangent is assembled straight into the nodal band and factorised in place
        // (a pivot too small without interchanges: assemble again, then pivot)
        loop {
            res.fill(0.0);
            for j in 0..ne {
                let an = self.angles[j];
                let e = model.element(j);
                let (cs, sn) = (an.cos, an.sin);
                let kh = &self.khat_local[model.kind(j)];
                let de = model.gather(&self.d_new, j);
                // (the history of the step's first pass: d, v, a and a_g do not change)
                let (x, y) = history_at(&self.hx, &self.hy, j, &rg, wl);
                let (yd, yx, yy) = (
                    to_local(cs, sn, &de),
                    to_local(cs, sn, &x),
                    to_local(cs, sn, &y),
                );
                let f = model.fictitious_load_local(j, an);
                // k̂ y_d, m y_x, c y_y and the same of perp(y): packed where the model is split
                let pk = self.packed.get(model.kind(j));
                let (kd, mx, cy) = products(pk, model, kh, e, &yd, &yx, &yy);
                let q: Vec6 = std::array::from_fn(|i| kd[i] - mx[i] - cy[i] - wl * f[i]);
                // ∂q/∂θ: T' x = perp(T x), and the fictitious load's derivative
                let df = model.fictitious_load_local_dtheta(j, an);
                let (kd1, mx1, cy1) =
                    products(pk, model, kh, e, &perp(&yd), &perp(&yx), &perp(&yy));
                let dq: Vec6 = std::array::from_fn(|i| kd1[i] - mx1[i] - cy1[i] - wl * df[i]);
                let qg = to_global(cs, sn, &q);
                let dqg = to_global(cs, sn, &dq);
                let pq = perp_t(&qg);
                let drho: Vec6 = std::array::from_fn(|i| pq[i] + dqg[i]);
                // ∇θ over (u1, w1, θ1, u2, w2, θ2)
                let (dx, dz) = (l + de[3] - de[0], de[4] - de[1]);
                let rho2 = dx * dx + dz * dz;
                let grad = [dz / rho2, -dx / rho2, 0.0, -dz / rho2, dx / rho2, 0.0];
                let mut jac = model.rotate(cs, sn, kh);
                for p in 0..6 {
                    for qq in 0..6 {
                        jac[p][qq] += drho[p] * grad[qq];
                    }
                }
                self.lu.put_element(j, &scale_rotations(&jac, inv_l));
                model.scatter_add(res, j, &qg);
            }
            for (r, h) in res.iter_mut().zip(&self.hist) {
                *r -= h;
            }
            if factor_assembled(&mut self.lu, step, time, "singular step tangent")? {
                break;
            }
        }
        self.lu.solve(res);
        for (r, dn) in res.iter_mut().zip(&self.d_new) {
            *r = dn - *r;
        }
        Ok(())
    }

    /// Rebuilds the model and K̂'s element matrices for the fluid products μf v, μf v²
    /// and μf v̇ of an unsteady flow (at the new level t_{k+1} of the step to come).
    fn set_flow(&mut self, basis: &FluidBasis, mu_f_v: f64, mu_f_v2: f64, mu_f_vdot: f64) {
        self.model.set_fluid(basis, mu_f_v, mu_f_v2, mu_f_vdot);
        let out = ElementSetsMut {
            khat: &mut self.khat_local,
            scaled: &mut self.khat_scaled,
            kf: &mut self.kf_local,
            packed: &mut self.packed,
        };
        element_khat_into(&self.model, &self.coeffs, self.wm, self.wl, out);
    }

    /// ‖a − b‖∞ with the rotations scaled by the element length, and ‖a‖∞ likewise.
    #[inline(always)]
    fn scaled_change(&self, a: &[f64], b: &[f64]) -> (f64, f64) {
        let l = self.model.l;
        let mut delta: f64 = 0.0;
        let mut size: f64 = 0.0;
        for (i, (x, y)) in a.iter().zip(b).enumerate() {
            let s = if i % 3 == 2 { l } else { 1.0 };
            delta = delta.max(((x - y) * s).abs());
            size = size.max((x * s).abs());
        }
        (delta, size)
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
    /// F^{k+1} (see [`crate::sensors`]); without it the gain law commands u_k = −K ỹ_k
    /// and the external law is an error.
    pub fn step_with(&mut self, base_acc: f64, applied: Option<&[f64]>) -> Result<()> {
        let Some(cn) = self.controller.as_mut() else {
            return self.step_inner(base_acc, applied);
        };
        if !cn.spec.law.is_explicit() {
            return self.step_inner(base_acc, applied);
        }
        let r = cn.spec.r();
        let dt = self.coeffs.dt;
        let time = (self.stats.steps + 1) as f64 * dt;
        let active = time >= cn.spec.t_on - 1e-9 * dt;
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
            None => match (&cn.spec.feedback.gain, &self.sensor) {
                (Some(k), Some(sn)) if cn.spec.law == ControlLaw::Gain => {
                    // u_k = −K ỹ_k, or −K x̂_k with an estimator
                    let x: &[f64] = match &self.estimator {
                        Some(e) => &e.xhat,
                        None => &sn.measured,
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
        if let Some(mx) = cn.spec.max_moment {
            let mut clipped = false;
            for u in self.cmd.iter_mut() {
                if u.abs() > mx {
                    *u = u.signum() * mx;
                    clipped = true;
                }
            }
            if clipped {
                cn.saturated += 1;
            }
        }
        if cn.spec.lag.is_some() {
            let a = self.lag_a;
            for i in 0..r {
                self.f_cmd[i] = a * self.force[i] + (1.0 - a) * self.cmd[i];
            }
        } else {
            self.f_cmd.copy_from_slice(&self.cmd);
        }
        if let (Some(e), Some(sn)) = (self.estimator.as_mut(), self.sensor.as_ref()) {
            e.predict(&sn.measured, &self.f_cmd);
        }
        let f = std::mem::take(&mut self.f_cmd);
        let res = self.step_inner(base_acc, Some(&f));
        self.f_cmd = f;
        res?;
        if let Some(e) = self.estimator.as_mut() {
            e.commit();
        }
        self.sample_sensor();
        Ok(())
    }

    /// Samples the sensor of an explicit law at the current level (see [`crate::sensors`]).
    fn sample_sensor(&mut self) {
        let (Some(sn), Some(cn)) = (self.sensor.as_mut(), self.controller.as_ref()) else {
            return;
        };
        let raw = sn.raw_mut();
        match &cn.spec.feedback.sensing {
            Sensing::Outputs(o) => {
                for (x, out) in raw.iter_mut().zip(o) {
                    *x = out.measure(&self.model, &self.d);
                }
            }
            Sensing::State => {
                let mut i = 0;
                for src in [&self.d, &self.v, &self.a] {
                    for (k, x) in src.iter().enumerate() {
                        if k % 3 != 0 {
                            raw[i] = *x;
                            i += 1;
                        }
                    }
                }
                if self.alpha_f != 0.0 {
                    for f in &self.force {
                        raw[i] = *f;
                        i += 1;
                    }
                    raw[i] = self.ag;
                }
            }
        }
        sn.take();
    }

    /// The measurement ỹ_k available at the current level to an explicit law (empty
    /// without one): the sensed outputs or state, delayed and noisy.
    pub fn measurement(&self) -> &[f64] {
        self.sensor.as_ref().map_or(&[], |s| &s.measured)
    }

    /// A checkpoint of the mutable state: restoring it into a stepper of the same
    /// simulation ([`Stepper::restore`]) continues the run bit for bit.
    pub fn snapshot(&self) -> Snapshot {
        let mut floats = vec![self.t, self.ag];
        for x in [&self.d, &self.v, &self.a, &self.force] {
            floats.extend_from_slice(x);
        }
        let st = self.stats;
        let mut ints = vec![
            st.steps as u64,
            st.solves as u64,
            st.iterations as u64,
            st.unconverged as u64,
            st.saturated as u64,
        ];
        if let Some(sn) = &self.sensor {
            floats.extend(sn.floats());
            ints.extend([sn.count, sn.rng.0]);
        }
        if let Some(e) = &self.estimator {
            floats.extend_from_slice(&e.xhat);
        }
        Snapshot { floats, ints }
    }

    /// Restores a [`Stepper::snapshot`] of a stepper of the same simulation.
    pub fn restore(&mut self, snap: &Snapshot) -> Result<()> {
        let n = self.d.len();
        let r = self.force.len();
        let ns = self.sensor.as_ref().map_or(0, |s| s.n_floats());
        let ne = self.estimator.as_ref().map_or(0, |e| e.n_z);
        let nf = 2 + 3 * n + r + ns + ne;
        let ni = 5 + if self.sensor.is_some() { 2 } else { 0 };
        if snap.floats.len() != nf || snap.ints.len() != ni {
            return Err(Error::DimensionMismatch {
                name: "state",
                expected: nf + ni,
                found: snap.floats.len() + snap.ints.len(),
            });
        }
        let f = &snap.floats;
        self.t = f[0];
        self.ag = f[1];
        self.d.copy_from_slice(&f[2..2 + n]);
        self.v.copy_from_slice(&f[2 + n..2 + 2 * n]);
        self.a.copy_from_slice(&f[2 + 2 * n..2 + 3 * n]);
        self.force.copy_from_slice(&f[2 + 3 * n..2 + 3 * n + r]);
        let i = &snap.ints;
        self.stats = Stats {
            steps: i[0] as usize,
            solves: i[1] as usize,
            iterations: i[2] as usize,
            unconverged: i[3] as usize,
            saturated: i[4] as usize,
        };
        if let Some(cn) = self.controller.as_mut() {
            cn.saturated = self.stats.saturated;
        }
        if let Some(sn) = self.sensor.as_mut() {
            sn.restore(&f[2 + 3 * n + r..2 + 3 * n + r + ns], i[5], i[6])?;
        }
        if let Some(e) = self.estimator.as_mut() {
            e.xhat.copy_from_slice(&f[2 + 3 * n + r + ns..]);
        }
        self.model.chord_angles(&self.d, &mut self.angles_d);
        Ok(())
    }

    /// One step, on the AVX2 code path where the CPU has it (see [`Stepper::set_portable`]).
    fn step_inner(&mut self, base_acc: f64, applied: Option<&[f64]>) -> Result<()> {
        #[cfg(target_arch = "x86_64")]
        if self.wide {
            // SAFETY: `wide` is set only where the CPU reports AVX2 and FMA.
            return unsafe { self.step_avx2(base_acc, applied) };
        }
        self.step_body(base_acc, applied)
    }

    /// [`Stepper::step_body`] compiled for AVX2 and FMA: the hot callees are
    /// `#[inline(always)]`, so that they are compiled into it for the wider instructions.
    /// Rust never contracts a · b + c into an FMA, so both paths give the same numbers.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn step_avx2(&mut self, base_acc: f64, applied: Option<&[f64]>) -> Result<()> {
        self.step_body(base_acc, applied)
    }

    #[inline(always)]
    fn step_body(&mut self, base_acc: f64, applied: Option<&[f64]>) -> Result<()> {
        let step = self.stats.steps + 1;
        let dt = self.coeffs.dt;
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
            .controller
            .as_ref()
            .is_some_and(|c| time >= c.spec.t_on - 1e-9 * dt);
        if let (Some(f), Some(cn)) = (applied, &self.controller) {
            if f.len() != cn.spec.r() {
                return Err(Error::DimensionMismatch {
                    name: "control_input",
                    expected: cn.spec.r(),
                    found: f.len(),
                });
            }
        }
        if !self.hist.is_empty() {
            self.generalized_alpha_history();
        }
        if let Some((flow, mu_f, basis)) = self.flow.take() {
            let (v, vdot) = flow.at(step, dt);
            self.set_flow(&basis, mu_f * v, mu_f * v * v, mu_f * vdot);
            self.flow = Some((flow, mu_f, basis));
        }
        self.solve_pass(false, base_acc, step, time)?;
        self.apply_control(active, applied);
        std::mem::swap(&mut self.d_new, &mut self.d_try);
        std::mem::swap(&mut self.force, &mut self.force_try);
        let length = self.model.section.length;
        let mut converged = self.iterations == 0;
        let mut prev_delta = f64::INFINITY;
        for _ in 0..self.iterations {
            let tol;
            match self.corrector {
                Corrector::FixedPoint => {
                    self.solve_pass(true, base_acc, step, time)?;
                    tol = CORRECTOR_TOL * length;
                }
                Corrector::Newton => {
                    self.newton_pass(base_acc, step, time)?;
                    tol = f64::NAN;
                }
            }
            self.apply_control(active, applied);
            self.stats.iterations += 1;
            let delta;
            let mut floor = 0.0;
            let tol = if tol.is_nan() {
                let (dl, size) = self.scaled_change(&self.d_new, &self.d_try);
                delta = dl;
                floor = NEWTON_FLOOR * size.max(1e-3 * length);
                NEWTON_RTOL * size.max(1e-3 * length)
            } else {
                delta = self
                    .d_new
                    .iter()
                    .zip(&self.d_try)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                tol
            };
            std::mem::swap(&mut self.d_new, &mut self.d_try);
            std::mem::swap(&mut self.force, &mut self.force_try);
            if !delta.is_finite() {
                break;
            }
            // converged, or (Newton) stalled at the round-off floor of a fine mesh, where
            // cond(K̂) grows like n⁴: the increment no longer halves and is below 1e-6
            if delta <= tol || (delta <= floor && delta > 0.5 * prev_delta) {
                converged = true;
                break;
            }
            prev_delta = delta;
        }
        check_state(self.model.section.length, step, time, &self.d_new)?;
        if !converged {
            self.stats.unconverged += 1;
        }
        // (7), (8)
        let c = self.coeffs.a;
        for (((d, v), a), dn) in self
            .d
            .iter_mut()
            .zip(self.v.iter_mut())
            .zip(self.a.iter_mut())
            .zip(&self.d_new)
        {
            let an = c[0] * (dn - *d) - c[2] * *v - c[3] * *a;
            *v += c[6] * *a + c[7] * an;
            *a = an;
            *d = *dn;
        }
        self.model.chord_angles(&self.d, &mut self.angles_d);
        if let Some(x) = self.v.iter().chain(&self.a).find(|x| !x.is_finite()) {
            return Err(Error::Divergence {
                step,
                time,
                reason: format!("non-finite velocity or acceleration ({x})"),
            });
        }
        self.t = time;
        self.ag = base_acc;
        self.stats.steps = step;
        if let Some(cn) = &self.controller {
            self.stats.saturated = cn.saturated;
        }
        Ok(())
    }

    #[inline(always)]
    fn apply_control(&mut self, active: bool, applied: Option<&[f64]>) {
        if let Some(cn) = self.controller.as_mut() {
            match applied {
                Some(f) => {
                    self.force_try.copy_from_slice(f);
                    cn.add_response(&self.lu, &mut self.d_try, f, self.wl);
                }
                None => cn.apply(
                    &self.lu,
                    &mut self.d_try,
                    &self.d,
                    active,
                    &mut self.force_try,
                    self.wl,
                ),
            }
        }
    }

    /// Keeps the steps and the diagnostics on the baseline x86-64 code (`true`) or lets
    /// them use the AVX2 code where the CPU has it (`false`, the default). Both give the
    /// same numbers, bit for bit; the portable path is there to compare and to count
    /// instructions with tools that do not decode AVX2.
    pub fn set_portable(&mut self, portable: bool) {
        self.wide = !portable && avx2_available().unwrap_or(false);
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
    /// Time t [s].
    pub fn t(&self) -> f64 {
        self.t
    }
    /// Time step Δt [s].
    pub fn dt(&self) -> f64 {
        self.coeffs.dt
    }
    /// Displacements D (global u, w, θ of nodes 1 … n).
    pub fn displacement(&self) -> &[f64] {
        &self.d
    }
    /// Velocities Ḋ.
    pub fn velocity(&self) -> &[f64] {
        &self.v
    }
    /// Accelerations D̈.
    pub fn acceleration(&self) -> &[f64] {
        &self.a
    }
    /// Control moments F at the current time [N·m] (empty without control).
    pub fn control_input(&self) -> &[f64] {
        &self.force
    }
    /// The control set-up, if any.
    pub fn control(&self) -> Option<&ControlSpec> {
        self.controller.as_ref().map(|c| &c.spec)
    }
    /// Tip force of the static start shape [N] (0 when started from a given shape).
    pub fn initial_tip_force(&self) -> f64 {
        self.initial_tip_force
    }
    /// Cost (15) of the current sample, J^k = Q* DᵀD + w FᵀF (0 without control).
    pub fn sample_cost(&self) -> f64 {
        self.control().map_or(0.0, |c| c.cost(&self.d, &self.force))
    }
    /// Bending moments at the nodes (n+1 values, root first) of the current sample [N·m].
    pub fn bending_moments(&self, out: &mut [f64]) {
        self.model.bending_moments_at(&self.d, &self.angles_d, out);
    }
    /// Copies the state (t, D, Ḋ, D̈, F, counters) of `other`, a stepper of the same
    /// model and options, without allocating (e.g. to restart a benchmark).
    pub fn copy_state_from(&mut self, other: &Stepper) {
        self.t = other.t;
        self.d.copy_from_slice(&other.d);
        self.v.copy_from_slice(&other.v);
        self.a.copy_from_slice(&other.a);
        self.angles_d.copy_from_slice(&other.angles_d);
        self.force.copy_from_slice(&other.force);
        self.stats = other.stats;
        if let (Some(c), Some(o)) = (self.controller.as_mut(), other.controller.as_ref()) {
            c.saturated = o.saturated;
        }
    }
    /// Counters.
    pub fn stats(&self) -> Stats {
        self.stats
    }
    /// Axial and bending strain energy, kinetic energy and the largest chord strains of the
    /// current state (see [`crate::diagnostics`]). With gravity along the pipe, the axial
    /// energy and the mean stretch count the strain beyond the straight pipe's static
    /// strain under its weight, ε_g = g_x (μ (L − x) + M_tip)/EA at the element's middle
    /// (the weight's stretch is not a parasitic axial motion); the bending energy keeps the
    /// rest, so that axial + bending is the strain energy.
    pub fn energy_parts(&self) -> EnergyParts {
        self.energy_and_power(0.0).0
    }

    /// Power of the non-conservative loads on the current state [W]: the fluid terms
    /// (−c v − k_f d, plus k_f d_rigid in the consistent formulation), the control moments
    /// and the base excitation −M r a_g.
    pub fn nonconservative_power(&self, base_acc: f64) -> f64 {
        self.energy_and_power(base_acc).1
    }

    /// [`Stepper::energy_parts`] and [`Stepper::nonconservative_power`] in one pass over
    /// the elements (the diagnostics take both at every step): each element's local
    /// displacements and velocities are formed once, and m v serves the kinetic energy
    /// and the base-excitation power alike (m is symmetric).
    pub fn energy_and_power(&self, base_acc: f64) -> (EnergyParts, f64) {
        #[cfg(target_arch = "x86_64")]
        if self.wide {
            // SAFETY: `wide` is set only where the CPU reports AVX2 and FMA.
            return unsafe { self.energy_and_power_avx2(base_acc) };
        }
        self.energy_and_power_body(base_acc)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn energy_and_power_avx2(&self, base_acc: f64) -> (EnergyParts, f64) {
        self.energy_and_power_body(base_acc)
    }

    #[inline(always)]
    fn energy_and_power_body(&self, base_acc: f64) -> (EnergyParts, f64) {
        let model = &self.model;
        let (l, ea) = (model.l, model.section.ea);
        let inv_l = 1.0 / l;
        let sec = &model.section;
        let g = sec.extras.gravity_axial;
        // ε_g,j = g_x (μ (L − (j + ½) l) + M_tip) / EA, the straight pipe's static stretch
        let (eg0, eg1) = (
            g * (sec.mass * (sec.length - 0.5 * l) + sec.extras.tip_mass) / ea,
            g * sec.mass * l / ea,
        );
        let rg = model.rigid_load(base_acc);
        let moving_base = rg.iter().any(|&x| x != 0.0);
        let mut out = EnergyParts::default();
        let (mut e_s, mut p, mut stretch, mut shortening) = (0.0, 0.0, 0.0, 0.0);
        let dot = |a: &Vec6, b: &Vec6| (0..6).map(|i| a[i] * b[i]).sum::<f64>();
        for j in 0..model.n_elements() {
            let an = self.angles_d[j];
            let (cs, sn) = (an.cos, an.sin);
            let kind = model.kind(j);
            let dl = to_local(cs, sn, &Model::gather_dofs(&self.d, j));
            let vl = to_local(cs, sn, &Model::gather_dofs(&self.v, j));
            let rigid = crate::element::rigid_rotation(l, an.theta, cs, sn);
            // the deformational part d_def = T D − d_rigid (see `Model::deformation`)
            let dd: Vec6 = std::array::from_fn(|i| dl[i] - rigid[i]);
            // ddᵀ k_p dd, vᵀ m v, vᵀ c v and vᵀ (k − k_p) d: the packed forms where the
            // model is split
            let (dkd, vmv, vcv, vkd) = match self.packed.get(kind) {
                Some(pk) => (
                    pk.kp_form.eval(&dd),
                    pk.m_form.eval(&vl),
                    pk.c_form.eval(&vl),
                    pk.kf.bilinear(&vl, &dl),
                ),
                None => {
                    let e = &model.kinds()[kind];
                    (
                        dot(&dd, &model.mv(&e.kp, &dd)),
                        dot(&vl, &model.mv(&e.m, &vl)),
                        dot(&vl, &model.mv(&e.c, &vl)),
                        dot(&vl, &model.mv(&self.kf_local[kind], &dl)),
                    )
                }
            };
            e_s += dkd;
            let eps = (dd[3] - dd[0]) * inv_l;
            let eps_el = if g == 0.0 {
                eps
            } else {
                eps - (eg0 - j as f64 * eg1)
            };
            out.max_strain = out.max_strain.max(eps.abs());
            stretch += eps_el.abs();
            // An inextensible pipe keeps each chord's length l, so its projection on the
            // undeformed axis shortens by Σ l(1 − cos θ_j): the kinematic scale that the
            // stretch of a nearly inextensible pipe must stay far below.
            shortening += 1.0 - cs;
            out.axial += eps_el * eps_el;
            out.kinetic += vmv;
            // power: vᵀ(−c v − (k − k_p) d + k_f d_rigid − m r a_g)
            p -= vcv + vkd;
            if let Some(kf) = &model.kinds()[kind].kf_rigid {
                p += dot(&vl, &model.mv(kf, &rigid));
            }
            if moving_base {
                let m = &model.kinds()[kind].m;
                p -= dot(&vl, &model.mv(m, &to_local(cs, sn, &rg)));
            }
        }
        let n = model.n_elements() as f64;
        out.mean_stretch = stretch / n;
        out.mean_shortening = shortening / n;
        out.axial *= 0.5 * ea * l;
        out.kinetic *= 0.5;
        out.bending = 0.5 * e_s - out.axial;
        if let Some(cn) = &self.controller {
            for (i, f) in self.force.iter().enumerate() {
                p += f * self.v[cn.spec.dof(i)];
            }
        }
        (out, p)
    }

    /// Total energy ½ ḊᵀMḊ + Σ ½ d_defᵀ k_p d_def [J].
    pub fn energy(&self) -> f64 {
        self.model.kinetic_energy(&self.d, &self.v) + self.model.strain_energy(&self.d)
    }
}

/// Factorises the band assembled in `lu` in place: `Ok(true)` when done, `Ok(false)`
/// when a pivot too small without interchanges asks for the matrix again (assemble it
/// again: the pivoted LU then runs on it), a divergence error (`reason`) when singular.
#[inline(always)]
fn factor_assembled(lu: &mut BandLu, step: usize, time: f64, reason: &str) -> Result<bool> {
    match lu.factor_in_place() {
        Factored::Done => Ok(true),
        Factored::Refill => Ok(false),
        Factored::Singular => Err(Error::Divergence {
            step,
            time,
            reason: reason.into(),
        }),
    }
}

/// Element j's history terms of (4) that M and C multiply,
/// x = (1−α_m)(a0 d + a2 v + a3 a) − (1−α_f) r a_g and y = (1−α_f)(a1 d + a4 v + a5 a)
/// (Newmark: the weights are 1), from their per-DOF values `hx`, `hy` (formed once per
/// step in [`Stepper::solve_pass`]); at the clamped root d = v = a = 0, but the rigid load
/// moves it too.
#[inline(always)]
fn history_at(hx: &[f64], hy: &[f64], j: usize, rg: &Vec6, wl: f64) -> (Vec6, Vec6) {
    if j == 0 {
        (
            [-wl * rg[0], -wl * rg[1], -wl * rg[2], hx[0], hx[1], hx[2]],
            [0.0, 0.0, 0.0, hy[0], hy[1], hy[2]],
        )
    } else {
        let b = 3 * j - 3;
        (
            hx[b..b + 6].try_into().unwrap(),
            hy[b..b + 6].try_into().unwrap(),
        )
    }
}

/// k̂ x, m y and c z of one element: packed where the model is split.
#[inline(always)]
fn products(
    pk: Option<&Packed>,
    model: &Model,
    kh: &Mat6,
    e: &crate::assembly::ElementLocal,
    x: &Vec6,
    y: &Vec6,
    z: &Vec6,
) -> (Vec6, Vec6, Vec6) {
    match pk {
        Some(pk) => (pk.khat.mul(x), pk.m.mul(y), pk.c.mul(z)),
        None => (model.mv(kh, x), model.mv(&e.m, y), model.mv(&e.c, z)),
    }
}

/// dT/dθ x = perp(T x) for the local vector y = T x: (y1, −y0, 0, y4, −y3, 0).
#[inline]
fn perp(y: &Vec6) -> Vec6 {
    [y[1], -y[0], 0.0, y[4], -y[3], 0.0]
}

/// dTᵀ/dθ q = perp_t(Tᵀ q) for the global vector z = Tᵀ q: (−z1, z0, 0, −z4, z3, 0).
#[inline]
fn perp_t(z: &Vec6) -> Vec6 {
    [-z[1], z[0], 0.0, -z[4], z[3], 0.0]
}

/// Whether this CPU runs the AVX2 code path of the stepper: x86-64 with AVX2 and FMA
/// (the portable build targets baseline x86-64 with SSE2 only), unless the environment
/// variable `PIPEFLOW_CPU` is `baseline` (for tools such as valgrind 3.19 that do not
/// decode every AVX2 instruction). `PIPEFLOW_CPU` unset, empty or `auto` lets the CPU
/// decide; any other value is an [`Error::InvalidParameter`]. Read once per process.
pub fn avx2_available() -> Result<bool> {
    static PATH: std::sync::OnceLock<std::result::Result<bool, String>> =
        std::sync::OnceLock::new();
    let path = PATH.get_or_init(|| match std::env::var("PIPEFLOW_CPU") {
        Ok(v) if v == "baseline" => Ok(false),
        Ok(v) if !(v.is_empty() || v == "auto") => Err(v),
        _ => Ok(cpu_has_avx2()),
    });
    path.clone()
        .map_err(|v| Error::invalid("PIPEFLOW_CPU", format!("{v:?}"), "'auto' or 'baseline'"))
}

fn cpu_has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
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

/// K̂ = (1−α_m) a0 m + (1−α_f)(a1 c + k) of each distinct element (Newmark's (3) when
/// α_m = α_f = 0), the same scaled as S k̂ S ([`scale_rotations`]), k_l − k_p, and the
/// packed products where the model is split.
fn element_khat(model: &Model, coeffs: &NewmarkCoeffs, wm: f64, wl: f64) -> ElementSets {
    let mut sets = ElementSets {
        khat: Vec::new(),
        scaled: Vec::new(),
        kf: Vec::new(),
        packed: Vec::new(),
    };
    element_khat_into(model, coeffs, wm, wl, sets.as_mut());
    sets
}

/// [`element_khat`] into existing vectors (no allocation once they have the room: an
/// unsteady flow sets them anew at every step).
fn element_khat_into(
    model: &Model,
    coeffs: &NewmarkCoeffs,
    wm: f64,
    wl: f64,
    out: ElementSetsMut<'_>,
) {
    let [a0, a1, ..] = coeffs.a;
    let inv_l = 1.0 / model.l;
    out.khat.clear();
    out.scaled.clear();
    out.kf.clear();
    out.packed.clear();
    let split = model.is_split();
    for e in model.kinds() {
        let raw: Mat6 = std::array::from_fn(|p| {
            std::array::from_fn(|q| {
                wl * e.k[p][q] + ((wm * a0) * e.m[p][q] + (wl * a1) * e.c[p][q])
            })
        });
        let kf = crate::element::axpy(&e.k, -1.0, &e.kp);
        out.scaled.push(scale_rotations(&raw, inv_l));
        if split {
            if let Some(pk) = (|| {
                Some(Packed {
                    khat: Split::new(&raw)?,
                    m: Split::new(&e.m)?,
                    k: Split::new(&e.k)?,
                    c: Split::new(&e.c)?,
                    kf: Split::new(&kf)?,
                    kp_form: SplitQuad::new(&e.kp)?,
                    m_form: SplitQuad::new(&e.m)?,
                    c_form: SplitQuad::new(&e.c)?,
                })
            })() {
                out.packed.push(pk);
            }
        }
        out.khat.push(raw);
        out.kf.push(kf);
    }
    debug_assert!(out.packed.is_empty() || out.packed.len() == model.n_kinds());
}

/// The per-kind element matrices of a stepper ([`element_khat`]).
struct ElementSets {
    khat: Vec<Mat6>,
    scaled: Vec<Mat6>,
    kf: Vec<Mat6>,
    packed: Vec<Packed>,
}

/// The vectors of an [`ElementSets`] (or of the stepper's own fields) to fill.
struct ElementSetsMut<'a> {
    khat: &'a mut Vec<Mat6>,
    scaled: &'a mut Vec<Mat6>,
    kf: &'a mut Vec<Mat6>,
    packed: &'a mut Vec<Packed>,
}

impl ElementSets {
    fn as_mut(&mut self) -> ElementSetsMut<'_> {
        ElementSetsMut {
            khat: &mut self.khat,
            scaled: &mut self.scaled,
            kf: &mut self.kf,
            packed: &mut self.packed,
        }
    }
}

/// An element's k̂, m, k, c, k_p and k_l − k_p packed for products ([`Split`]).
#[derive(Debug, Clone, Copy)]
struct Packed {
    /// k̂ unscaled (the Newton tangent's products).
    khat: Split,
    m: Split,
    k: Split,
    c: Split,
    kf: Split,
    /// The quadratic forms of k_p, m and c (energies and damping power).
    kp_form: SplitQuad,
    m_form: SplitQuad,
    c_form: SplitQuad,
}

/// The DOF scaling of K̂'s band (see [`BandLu::nodal`]): 1/l on every rotation, 1 on u, w.
fn rotation_scale(n_dof: usize, l: f64) -> Vec<f64> {
    (0..n_dof)
        .map(|i| if i % 3 == 2 { 1.0 / l } else { 1.0 })
        .collect()
}

/// S g S for the element DOF scaling S = diag(1, 1, 1/l, 1, 1, 1/l) (rotations as l·θ;
/// S commutes with the rotation T of (2b), which leaves θ alone).
fn scale_rotations(g: &Mat6, inv_l: f64) -> Mat6 {
    let s = [1.0, 1.0, inv_l, 1.0, 1.0, inv_l];
    std::array::from_fn(|p| std::array::from_fn(|q| s[p] * g[p][q] * s[q]))
}

/// A recorded run: the samples k = 0, e, 2e, … ≤ N kept by a [`Record`] with every = e
/// (time first). A channel that is not recorded is `None`.
#[derive(Debug, Clone, Default)]
pub struct Trajectory {
    /// Number of nodes per sample (n + 1, root included).
    pub n_nodes: usize,
    /// Actuators per sample.
    pub r: usize,
    /// Times [s].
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
        self.cost.push(s.sample_cost());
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Pipe;
    use crate::simulation::Start;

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
        use crate::control::Weighting;
        use crate::simulation::{Control, Corrector};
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
            let mut runs = [true, false].map(|portable| {
                let mut s = Stepper::new(&spec).unwrap();
                s.set_portable(portable);
                assert!(!portable || !s.uses_avx2());
                (s, Vec::new())
            });
            for (s, energy) in runs.iter_mut() {
                for _ in 0..n {
                    s.step(0.0).unwrap();
                    let (parts, p) = s.energy_and_power(0.0);
                    energy.push([parts.kinetic, parts.bending, parts.axial, p]);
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
        use crate::control::{ControlLaw, Weighting};
        use crate::sensors::{Feedback, Gain, Output, Sensing};
        let mut s = sim(22.0, Start::StaticTip(0.05));
        s.control = Some(crate::simulation::Control {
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
