//! The finite-element model: element sets, kinematics and global assembly (2a).
//!
//! Nodes k = 0 … n at x = k l; node 0 (the root) is clamped and its DOFs dropped, so
//! the free DOFs are (u, w, θ) of nodes 1 … n in that order (n_dof = 3n), measured from
//! the straight configuration in global co-ordinates (w up, θ counter-clockwise).
//! Element j joins nodes j and j+1 and touches global DOFs 3j−3 … 3j+2.
//!
//! The chord angle θ_j of element j is the angle of its deformed chord,
//! `atan2(w_{j+1} − w_j, l + u_{j+1} − u_j)`, taken on the branch nearest the mean
//! nodal rotation so that it stays continuous past ±π. Where the chord points forward
//! (l + Δu > 0, every chord of a pipe that does not fold back) atan2 is taken as
//! atan(Δw / (l + Δu)) with fdlibm's atan ([`chord_atan2`]: within 2 ulp of the C
//! library's atan2, at a quarter of its instructions).
//!
//! Two formulations of the fluid terms under large rotation:
//! - [`Formulation::Paper`]: (A6) per element with inflow/outflow terms plus the free-end
//!   outflow terms on the last element; fictitious load (A7) only.
//! - [`Formulation::Consistent`]: per element c = 2μf v∫ NᵀN_x plus the axial
//!   Coriolis block 2μf v∫ N_uᵀN_u,x ([`element::axial_coriolis`]: the
//!   continuum's 2μf v ∂ṙ/∂s on both components of the velocity),
//!   k_f = μf v²∫ NᵀN_xx, no inflow/outflow terms anywhere, each rotated by its
//!   own T_j; fictitious load (A7) + k_f d_rigid(θ_j), so that a rigidly rotated
//!   straight pipe carries no load. Its Coriolis term is dissipative in every configuration
//!   (symmetric part μf v on the tip's u and w).
//!
//! At θ = 0 both assemble the same M and K, and the same C on the bending DOFs: they differ
//! only by the axial Coriolis block, which the paper leaves out (its axial modes are
//! undamped). The linear analyses linearise [`Formulation::LINEAR`], the consistent one.

use crate::dense::Dense;
use crate::error::Error;
use crate::model::element::{self, axpy, matvec, Mat6, Vec6, ZERO6};
use crate::model::params::Section;
use crate::model::transform::{congruence, to_global, to_local};
use crate::names::named_enum;
use faer::Mat;

/// The global matrices' kind for the one dense-size guard ([`crate::dense`]): M, C and
/// K over the free DOFs, 3n × 3n each ([`Model::matrices_at`], `pipeflow.global_matrices`).
pub const GLOBAL_MATRICES: Dense = Dense::new(
    "the dense global matrices (M, C, K: 3n × 3n each)",
    3,
    usize::MAX,
);

named_enum! {
    /// How the fluid terms follow large rotations (see the module docs).
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
    #[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
    pub enum Formulation("formulation") {
        /// The paper's scheme: (A6) with inflow/outflow and free-end terms, (A7) loads.
        #[default]
        Paper = "paper",
        /// Fluid matrices without boundary terms, the Coriolis term on the axial velocity
        /// too; fictitious load includes k_f d_rigid.
        Consistent = "consistent",
    }
}

impl Formulation {
    /// The formulation whose straight-pipe matrices the linear analyses use
    /// ([`crate::linear`], the band pencil, the searches): the consistent one, the default
    /// scheme's, so that the eigenvalues are those of the model the default time step
    /// integrates. Its bending blocks equal the paper formulation's (critical speeds and
    /// bending modes are the same); its axial modes carry the axial Coriolis damping.
    pub const LINEAR: Formulation = Formulation::Consistent;
}

/// The local matrices of one element (constant in its own frame).
#[derive(Debug, Clone)]
pub struct ElementLocal {
    /// Mass m_l = m_p + m_f (2c).
    pub m: Mat6,
    /// Damping c_l = c_f (2c).
    pub c: Mat6,
    /// Stiffness k_l = k_p + k_f (2c).
    pub k: Mat6,
    /// Pipe stiffness k_p alone (strain energy).
    pub kp: Mat6,
    /// Extra fictitious-load matrix: k_f in the consistent formulation, `None` in the paper's.
    pub kf_rigid: Option<Mat6>,
}

/// The parts of every element matrix of [`Model::new`] that the fluid products carry, for
/// a flow whose speed changes each step ([`Model::set_fluid`]): the matrices at zero flow
/// (one set per element) and ∂c/∂(μf v) = c_f (A6) with the free-end term (paper
/// formulation), ∂k/∂(μf v²) = k_f with its free-end term, ∂k/∂(μf v̇) = ∫(L − x) NᵀN_xx
/// over element j, and the consistent formulation's ∂k_f/∂(μf v²) (no free-end term).
#[derive(Debug, Clone)]
pub struct FluidBasis {
    base: Vec<ElementLocal>,
    dc: Vec<Mat6>,
    dk: Vec<Mat6>,
    dkv: Vec<Mat6>,
    dkr: Mat6,
}

impl FluidBasis {
    /// The basis of `model`'s section and formulation (its own fluid products aside).
    pub fn new(model: &Model) -> Self {
        let mut sec = model.section;
        sec.mu_f_v = 0.0;
        sec.mu_f_v2 = 0.0;
        sec.extras.mu_f_vdot = 0.0;
        let base = Model::build(sec, model.formulation, true).locals;
        let (n, l) = (sec.n_elements, model.l);
        let boundary = model.formulation == Formulation::Paper;
        let (mut dc, mut dk) = (
            vec![element::fluid_damping(l, 1.0, boundary); n],
            vec![element::fluid_stiffness(l, 1.0, boundary); n],
        );
        if !boundary {
            let ca = element::axial_coriolis(l, 1.0);
            dc.iter_mut().for_each(|c| *c = axpy(c, 1.0, &ca));
        } else {
            dc[n - 1] = axpy(&dc[n - 1], 1.0, &element::free_end_damping(l, 1.0));
            dk[n - 1] = axpy(&dk[n - 1], 1.0, &element::free_end_stiffness(l, 1.0));
        }
        let dkv = (0..n)
            .map(|j| element::flow_acceleration_stiffness(l, sec.length - j as f64 * l, -l))
            .collect();
        FluidBasis {
            base,
            dc,
            dk,
            dkv,
            dkr: element::fluid_stiffness(l, 1.0, false),
        }
    }
}

/// Chord angle of an element with its cosine and sine.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Angle {
    /// θ_j \[rad\].
    pub theta: f64,
    /// cos θ_j.
    pub cos: f64,
    /// sin θ_j.
    pub sin: f64,
}

impl Angle {
    /// θ = 0 (the idle lane of a pair pass).
    pub const REST: Angle = Angle {
        theta: 0.0,
        cos: 1.0,
        sin: 0.0,
    };

    /// The angle θ.
    pub fn new(theta: f64) -> Self {
        let (sin, cos) = theta.sin_cos();
        Angle { theta, cos, sin }
    }
}

/// atan2(dy, dx) of a chord: for dx > 0, atan(dy/dx) with the atan of fdlibm (Sun
/// Microsystems' freely distributable libm, `s_atan.c`, as in musl and FreeBSD: four
/// reduction intervals and an odd polynomial of degree 23, error < 1 ulp), which with the
/// rounding of the quotient is within 2 ulp of a correctly rounded atan2 (checked against
/// the C library's over 2·10⁷ chords: 86 % bit-identical, 14 % 1 ulp off, 2 chords
/// 2 ulp); the C library's `atan2` for dx ≤ 0 or non-finite arguments. It costs about
/// 30 instructions against 130 for glibc's atan2 (its table-driven, correctly rounded
/// path), one call per element per pass of the step.
#[inline(always)]
pub fn chord_atan2(dy: f64, dx: f64) -> f64 {
    if dx > 0.0 && dx.is_finite() {
        atan(dy / dx)
    } else {
        dy.atan2(dx)
    }
}

/// fdlibm's atan (see [`chord_atan2`]) for a non-NaN `x`: atan x = atanhi + atanlo +
/// atan t with t the reduced argument, the last as t − t (s₁ + s₂), s₁, s₂ the even and
/// odd halves of the polynomial in t².
#[inline(always)]
#[allow(clippy::excessive_precision, clippy::approx_constant)] // fdlibm's constants (s_atan.c) as published, digit for digit
fn atan(x: f64) -> f64 {
    /// atan 0.5, atan 1, atan 1.5, atan ∞ = π/2, high and low parts.
    const HI: [f64; 4] = [
        4.63647609000806093515e-01,
        7.85398163397448278999e-01,
        9.82793723247329054082e-01,
        1.57079632679489655800e+00,
    ];
    const LO: [f64; 4] = [
        2.26987774529616870924e-17,
        3.06161699786838301793e-17,
        1.39033110312309984516e-17,
        6.12323399573676603587e-17,
    ];
    const T: [f64; 11] = [
        3.33333333333329318027e-01,
        -1.99999999998764832476e-01,
        1.42857142725034663711e-01,
        -1.11111104054623557880e-01,
        9.09088713343650656196e-02,
        -7.69187620504482999495e-02,
        6.66107313738753120669e-02,
        -5.83357013379057348645e-02,
        4.97687799461593236017e-02,
        -3.65315727442169155270e-02,
        1.62858201153657823623e-02,
    ];
    let ax = x.abs();
    // |x| ≥ 2⁶⁶: ±π/2 (also ±∞); NaN passes through the reduction
    if ax >= 7.378697629483821e19 {
        return (HI[3] + LO[3]).copysign(x);
    }
    let (id, t) = if ax < 0.4375 {
        // |x| < 2⁻²⁷: atan x = x to the bit
        if ax < 7.450580596923828e-9 {
            return x;
        }
        (None, x)
    } else if ax < 0.6875 {
        (Some(0), (2.0 * ax - 1.0) / (2.0 + ax))
    } else if ax < 1.1875 {
        (Some(1), (ax - 1.0) / (ax + 1.0))
    } else if ax < 2.4375 {
        (Some(2), (ax - 1.5) / (1.0 + 1.5 * ax))
    } else {
        (Some(3), -1.0 / ax)
    };
    let z = t * t;
    let w = z * z;
    let s1 = z * (T[0] + w * (T[2] + w * (T[4] + w * (T[6] + w * (T[8] + w * T[10])))));
    let s2 = w * (T[1] + w * (T[3] + w * (T[5] + w * (T[7] + w * T[9]))));
    match id {
        None => t - t * (s1 + s2),
        Some(i) => (HI[i] - ((t * (s1 + s2) - LO[i]) - t)).copysign(x),
    }
}

/// A meshed pipe at one flow speed, with one formulation.
#[derive(Debug, Clone)]
pub struct Model {
    /// Section data (EI, EA, masses, fluid products, mesh).
    pub section: Section,
    /// Fluid-term formulation.
    pub formulation: Formulation,
    /// Element length l \[m\].
    pub l: f64,
    /// The distinct element matrices: [interior, last] for a uniform pipe, one per
    /// element with intermediate springs or unsteady flow (see [`Model::kind`]).
    locals: Vec<ElementLocal>,
    per_element: bool,
    /// Every local matrix has uncoupled axial and bending blocks ([`element::is_split`]).
    split: bool,
}

impl Model {
    /// Builds the element matrices (A5)–(A6), with the terms of [`crate::model::params::Extras`]:
    /// c += (E*/E) k_p + (c_e/μ) m, the tip mass and rotary inertia on the tip node's
    /// (u, w) and θ, node springs on the (u, w) and θ of their node (isotropic, so the
    /// same in every rotated frame) and the fluid-acceleration stiffness
    /// μf v̇ ∫(L − x) NᵀN_xx. The loads ([`crate::model::loads`]) enter the linear
    /// matrices ([`Model::linear_matrices`]) and the rigid field ([`Model::rigid_load`]).
    pub fn new(section: Section, formulation: Formulation) -> Self {
        let x = &section.extras;
        let per_element = x.mu_f_vdot != 0.0
            || x.springs
                .as_slice()
                .iter()
                .any(|&(node, _, _)| node != section.n_elements);
        Self::build(section, formulation, per_element)
    }

    /// [`Model::new`] with one set of matrices per element (`per_element`), or the two of
    /// a uniform pipe (interior and last).
    fn build(section: Section, formulation: Formulation, per_element: bool) -> Self {
        let l = section.element_length();
        let x = &section.extras;
        let m = element::mass(l, section.mass);
        let kp = element::pipe_stiffness(l, section.ea, section.ei);
        let boundary = formulation == Formulation::Paper;
        let mut c = element::fluid_damping(l, section.mu_f_v, boundary);
        if !boundary {
            c = axpy(&c, 1.0, &element::axial_coriolis(l, section.mu_f_v));
        }
        if x.kv_ratio != 0.0 {
            c = axpy(&c, x.kv_ratio, &kp);
        }
        if x.external_damping != 0.0 {
            c = axpy(&c, x.external_damping / section.mass, &m);
        }
        let kf = element::fluid_stiffness(l, section.mu_f_v2, boundary);
        let k = axpy(&kp, 1.0, &kf);
        let kf_rigid = if boundary { None } else { Some(kf) };
        let interior = ElementLocal {
            m,
            c,
            k,
            kp,
            kf_rigid,
        };
        let n = section.n_elements;
        let mut locals = vec![interior; if per_element { n } else { 2 }];
        if per_element && x.mu_f_vdot != 0.0 {
            for (j, e) in locals.iter_mut().enumerate() {
                let s0 = x.mu_f_vdot * (section.length - j as f64 * l);
                let kv = element::flow_acceleration_stiffness(l, s0, -x.mu_f_vdot * l);
                e.k = axpy(&e.k, 1.0, &kv);
                if let Some(kr) = &mut e.kf_rigid {
                    *kr = axpy(kr, 1.0, &kv);
                }
            }
        }
        let last = locals.len() - 1;
        if boundary {
            let e = &mut locals[last];
            e.c = axpy(&e.c, 1.0, &element::free_end_damping(l, section.mu_f_v));
            e.k = axpy(&e.k, 1.0, &element::free_end_stiffness(l, section.mu_f_v2));
        }
        let tip = &mut locals[last];
        tip.m[3][3] += x.tip_mass;
        tip.m[4][4] += x.tip_mass;
        tip.m[5][5] += x.tip_rotary_inertia;
        for &(node, k_w, k_theta) in x.springs.as_slice() {
            let e = &mut locals[if per_element { node - 1 } else { last }];
            e.k[3][3] += k_w;
            e.k[4][4] += k_w;
            e.k[5][5] += k_theta;
        }
        let split = locals.iter().all(|e| {
            [&e.m, &e.c, &e.k, &e.kp].into_iter().all(element::is_split)
                && e.kf_rigid.as_ref().is_none_or(element::is_split)
        });
        Model {
            section,
            formulation,
            l,
            locals,
            per_element,
            split,
        }
    }

    /// Whether every element matrix has uncoupled axial and bending blocks
    /// ([`element::is_split`]).
    #[inline]
    pub fn is_split(&self) -> bool {
        self.split
    }

    /// Sets the fluid products μf v, μf v² and μf v̇ of an unsteady flow (the same matrices
    /// as [`Model::new`] with them, to rounding): c, k and the consistent k_f are affine in
    /// them, c = c⁰ + μf v ∂c, k = k⁰ + μf v² ∂k + μf v̇ ∂k_v̇ (see [`FluidBasis`]), so no
    /// quadrature runs. The model keeps one set of matrices per element.
    pub fn set_fluid(&mut self, basis: &FluidBasis, mu_f_v: f64, mu_f_v2: f64, mu_f_vdot: f64) {
        if !self.per_element || self.locals.len() != basis.base.len() {
            self.locals = basis.base.clone();
            self.per_element = true;
        }
        let comb = |a: &Mat6, terms: [(f64, &Mat6); 2]| -> Mat6 {
            std::array::from_fn(|p| {
                std::array::from_fn(|q| {
                    a[p][q] + terms[0].0 * terms[0].1[p][q] + terms[1].0 * terms[1].1[p][q]
                })
            })
        };
        for (j, e) in self.locals.iter_mut().enumerate() {
            let b = &basis.base[j];
            e.c = comb(&b.c, [(mu_f_v, &basis.dc[j]), (0.0, &ZERO6)]);
            e.k = comb(&b.k, [(mu_f_v2, &basis.dk[j]), (mu_f_vdot, &basis.dkv[j])]);
            if let (Some(r), Some(r0)) = (&mut e.kf_rigid, &b.kf_rigid) {
                *r = comb(r0, [(mu_f_v2, &basis.dkr), (mu_f_vdot, &basis.dkv[j])]);
            }
        }
        self.section.mu_f_v = mu_f_v;
        self.section.mu_f_v2 = mu_f_v2;
        self.section.extras.mu_f_vdot = mu_f_vdot;
    }

    /// Index of element j's matrices among the distinct ones ([`Model::n_kinds`]).
    #[inline]
    pub fn kind(&self, j: usize) -> usize {
        if self.per_element {
            j
        } else {
            usize::from(j + 1 == self.section.n_elements)
        }
    }
    /// Number of distinct element matrices.
    pub fn n_kinds(&self) -> usize {
        self.locals.len()
    }
    /// The distinct element matrices, by kind.
    pub fn kinds(&self) -> &[ElementLocal] {
        &self.locals
    }

    /// The rigid field r whose inertia load −M r is the base excitation and the weight
    /// ([`crate::model::loads::rigid_field`]): (−g_x, a_w, 0) at both nodes of an element
    /// (global), consistent with the rotated element mass (pipe, fluid and tip mass).
    #[inline(always)]
    pub fn rigid_load(&self, a_w: f64) -> Vec6 {
        crate::model::loads::rigid_field(&self.section, a_w)
    }

    /// The geometric stiffness of the loads in the straight pipe (dense, global):
    /// K_g = Σ_j k_g,j of [`crate::model::loads::element_stiffness`] (the weight's
    /// Σ ∫ T(x) N_xᵀN_x dx with T(x) = g_x (μ (L − x) + M_tip)).
    pub fn load_stiffness(&self) -> Mat<f64> {
        let n = self.n_dof();
        let mut kg = Mat::<f64>::zeros(n, n);
        for j in 0..self.n_elements() {
            let Some(loc) = crate::model::loads::element_stiffness(&self.section, j) else {
                continue;
            };
            for p in 0..6 {
                let Some(gp) = Model::dof(j, p) else { continue };
                for q in 0..6 {
                    let Some(gq) = Model::dof(j, q) else { continue };
                    kg[(gp, gq)] += loc[p][q];
                }
            }
        }
        kg
    }

    /// Number of elements.
    pub fn n_elements(&self) -> usize {
        self.section.n_elements
    }
    /// Number of free DOFs (3 per free node).
    pub fn n_dof(&self) -> usize {
        self.section.n_dof()
    }
    /// Local matrices of element j.
    #[inline]
    pub fn element(&self, j: usize) -> &ElementLocal {
        &self.locals[self.kind(j)]
    }

    /// The six global DOFs of element j (zeros for the clamped root).
    #[inline(always)]
    pub fn gather(&self, x: &[f64], j: usize) -> Vec6 {
        Self::gather_dofs(x, j)
    }
    /// [`Model::gather`] for any vector over nodes 1 … n (three DOFs per node).
    #[inline(always)]
    pub fn gather_dofs(x: &[f64], j: usize) -> Vec6 {
        if j == 0 {
            [0.0, 0.0, 0.0, x[0], x[1], x[2]]
        } else {
            let b = 3 * j - 3;
            // (one bounds check for the six)
            x[b..b + 6].try_into().unwrap()
        }
    }
    /// Adds an element vector into a global vector (dropping the root DOFs).
    #[inline]
    pub fn scatter_add(&self, out: &mut [f64], j: usize, y: &Vec6) {
        Self::scatter_dofs(out, j, y)
    }
    /// [`Model::scatter_add`] for any vector over nodes 1 … n.
    #[inline(always)]
    pub fn scatter_dofs(out: &mut [f64], j: usize, y: &Vec6) {
        if j == 0 {
            for a in 0..3 {
                out[a] += y[3 + a];
            }
        } else {
            // (one bounds check for the six)
            let b = 3 * j - 3;
            for (o, v) in out[b..b + 6].iter_mut().zip(y) {
                *o += v;
            }
        }
    }
    /// Global index of local DOF a of element j, `None` at the clamped root.
    #[inline]
    pub fn dof(j: usize, a: usize) -> Option<usize> {
        (3 * j + a).checked_sub(3)
    }

    /// Chord angle of element j from the global displacements `d` (see module docs).
    #[inline(always)]
    pub fn chord_angle(&self, d: &[f64], j: usize) -> Angle {
        let e = self.gather(d, j);
        let (dx, dy) = (self.l + e[3] - e[0], e[4] - e[1]);
        let raw = chord_atan2(dy, dx);
        let mean = 0.5 * (e[2] + e[5]);
        let two_pi = std::f64::consts::TAU;
        // the branch of atan2 nearest the nodal rotations' mean (the same θ as rounding
        // (mean − raw)/2π, without the rounding where they are within π of each other)
        let diff = mean - raw;
        let theta = if diff.abs() < std::f64::consts::PI {
            raw
        } else {
            raw + two_pi * (diff / two_pi).round()
        };
        // cos θ, sin θ from the chord itself (any branch of θ has the same ones)
        let h = (dx * dx + dy * dy).sqrt();
        if h > 0.0 && h.is_finite() {
            Angle {
                theta,
                cos: dx / h,
                sin: dy / h,
            }
        } else {
            Angle::new(theta)
        }
    }
    /// All chord angles.
    #[inline(always)]
    pub fn chord_angles(&self, d: &[f64], out: &mut [Angle]) {
        for (j, a) in out.iter_mut().enumerate() {
            *a = self.chord_angle(d, j);
        }
    }

    /// Local fictitious load of element j: (A7), plus k_f d_rigid in the consistent formulation.
    #[inline(always)]
    pub fn fictitious_load_local(&self, j: usize, a: Angle) -> Vec6 {
        let s = &self.section;
        let mut f = element::fictitious_load(self.l, s.ea, s.ei, a.theta, a.cos, a.sin);
        if let Some(kf) = &self.element(j).kf_rigid {
            let extra = self.mv(kf, &element::rigid_rotation(self.l, a.theta, a.cos, a.sin));
            for i in 0..6 {
                f[i] += extra[i];
            }
        }
        f
    }

    /// ∂/∂θ of [`Model::fictitious_load_local`] (the Newton tangent of (A7)):
    /// EA sin θ on the axial DOFs, (12EI/l², 6EI/l)(1 − cos θ) on the bending ones, plus
    /// k_f ∂d_rigid/∂θ = k_f (0, 0, 1, l sin θ, l cos θ, 1) in the consistent formulation.
    #[inline(always)]
    pub fn fictitious_load_local_dtheta(&self, j: usize, a: Angle) -> Vec6 {
        let s = &self.section;
        let (l, ea, ei) = (self.l, s.ea, s.ei);
        let da = ea * a.sin;
        let ds = 1.0 - a.cos;
        let (b, c) = (12.0 * ei / (l * l) * ds, 6.0 * ei / l * ds);
        let mut f = [-da, b, c, da, -b, c];
        if let Some(kf) = &self.element(j).kf_rigid {
            let extra = self.mv(kf, &[0.0, 0.0, 1.0, l * a.sin, l * a.cos, 1.0]);
            for i in 0..6 {
                f[i] += extra[i];
            }
        }
        f
    }

    /// Global fictitious load R_f = Σ_j T_jᵀ f_{l_j} (2a), (A7).
    pub fn fictitious_load(&self, angles: &[Angle], out: &mut [f64]) {
        out.fill(0.0);
        for (j, &a) in angles.iter().enumerate() {
            let f = to_global(a.cos, a.sin, &self.fictitious_load_local(j, a));
            self.scatter_add(out, j, &f);
        }
    }

    /// Dense global (M, C, K) for the given chord angles (2a); all zero for the
    /// linear (straight-pipe) matrices.
    pub fn assemble_dense(&self, angles: &[Angle]) -> (Mat<f64>, Mat<f64>, Mat<f64>) {
        let n = self.n_dof();
        let mut mats = [
            Mat::<f64>::zeros(n, n),
            Mat::<f64>::zeros(n, n),
            Mat::<f64>::zeros(n, n),
        ];
        for (j, &a) in angles.iter().enumerate() {
            let e = self.element(j);
            for (g, loc) in mats.iter_mut().zip([&e.m, &e.c, &e.k]) {
                let r = congruence(a.cos, a.sin, loc);
                for p in 0..6 {
                    let Some(gp) = Model::dof(j, p) else { continue };
                    for q in 0..6 {
                        let Some(gq) = Model::dof(j, q) else { continue };
                        g[(gp, gq)] += r[p][q];
                    }
                }
            }
        }
        let [m, c, k] = mats;
        (m, c, k)
    }

    /// (M, C, K) at the geometry of the displacements `d` (chord angles from `d`), (2a).
    pub fn matrices_at(&self, d: &[f64]) -> crate::error::Result<(Mat<f64>, Mat<f64>, Mat<f64>)> {
        if d.len() != self.n_dof() {
            return Err(Error::DimensionMismatch {
                name: "displacement",
                expected: self.n_dof(),
                found: d.len(),
            });
        }
        if let Some(x) = d.iter().find(|x| !x.is_finite()) {
            return Err(Error::invalid("displacement", x, "finite values"));
        }
        GLOBAL_MATRICES.check(self.n_elements())?;
        let mut angles = vec![Angle::default(); self.n_elements()];
        self.chord_angles(d, &mut angles);
        Ok(self.assemble_dense(&angles))
    }

    /// Linear (straight-pipe) matrices, with the stiffness of the loads
    /// ([`Model::load_stiffness`]) in K.
    pub fn linear_matrices(&self) -> (Mat<f64>, Mat<f64>, Mat<f64>) {
        let (m, c, mut k) = self.assemble_dense(&vec![Angle::new(0.0); self.n_elements()]);
        if crate::model::loads::has_axial_force(&self.section) {
            k += self.load_stiffness();
        }
        (m, c, k)
    }

    /// y = a x for a local element matrix of this model (or a combination of them, as K̂):
    /// on the axial and bending blocks only when every element matrix is split.
    #[inline]
    pub fn mv(&self, a: &Mat6, x: &Vec6) -> Vec6 {
        if self.split {
            element::matvec_split(a, x)
        } else {
            matvec(a, x)
        }
    }

    /// Tᵀ a T (2a) for a local element matrix of this model (or a combination of them, as
    /// K̂): in closed form on the axial and bending blocks when every element matrix is
    /// split ([`crate::model::transform::congruence_split`]).
    #[inline]
    pub fn rotate(&self, c: f64, s: f64, a: &Mat6) -> Mat6 {
        if self.split {
            crate::model::transform::congruence_split(c, s, a)
        } else {
            crate::model::transform::congruence(c, s, a)
        }
    }

    /// Deformational part of element j's displacements in its own frame,
    /// d_def = T_j D_j − d_rigid(θ_j) (translation included; k_p annihilates it).
    pub fn deformation(&self, d: &[f64], j: usize, a: Angle) -> Vec6 {
        let loc = to_local(a.cos, a.sin, &self.gather(d, j));
        let r = element::rigid_rotation(self.l, a.theta, a.cos, a.sin);
        let mut out = [0.0; 6];
        for i in 0..6 {
            out[i] = loc[i] - r[i];
        }
        out
    }

    /// Strain energy Σ_j ½ d_defᵀ k_p d_def \[J\].
    pub fn strain_energy(&self, d: &[f64]) -> f64 {
        (0..self.n_elements())
            .map(|j| {
                let a = self.chord_angle(d, j);
                let dd = self.deformation(d, j, a);
                let kd = matvec(&self.element(j).kp, &dd);
                0.5 * (0..6).map(|i| dd[i] * kd[i]).sum::<f64>()
            })
            .sum()
    }

    /// Kinetic energy ½ ḊᵀMḊ with M at the geometry of `d` \[J\].
    pub fn kinetic_energy(&self, d: &[f64], v: &[f64]) -> f64 {
        (0..self.n_elements())
            .map(|j| {
                let a = self.chord_angle(d, j);
                let vl = to_local(a.cos, a.sin, &self.gather(v, j));
                let mv = matvec(&self.element(j).m, &vl);
                0.5 * (0..6).map(|i| vl[i] * mv[i]).sum::<f64>()
            })
            .sum()
    }

    /// Bending moment EI w_def'' at every node (n+1 values, root first): each element's
    /// deformational curvature at its ends, averaged over the elements meeting at a node.
    pub fn bending_moments(&self, d: &[f64], out: &mut [f64]) {
        let n = self.n_elements();
        out.fill(0.0);
        for j in 0..n {
            let a = self.chord_angle(d, j);
            let dd = self.deformation(d, j, a);
            out[j] += self.section.ei * element::curvature(self.l, 0.0, &dd);
            out[j + 1] += self.section.ei * element::curvature(self.l, 1.0, &dd);
        }
        for k in 1..n {
            out[k] *= 0.5;
        }
    }

    /// [`Model::bending_moments`] with the chord angles of `d` already known.
    pub fn bending_moments_at(&self, d: &[f64], angles: &[Angle], out: &mut [f64]) {
        let n = self.n_elements();
        out.fill(0.0);
        // EI N_xx at both ends of an element: the same rows for every element and sample
        let (c0, c1) = (
            element::curvature_row(self.l, 0.0).map(|x| self.section.ei * x),
            element::curvature_row(self.l, 1.0).map(|x| self.section.ei * x),
        );
        for j in 0..n {
            let dd = self.deformation(d, j, angles[j]);
            out[j] += (0..6).map(|i| c0[i] * dd[i]).sum::<f64>();
            out[j + 1] += (0..6).map(|i| c1[i] * dd[i]).sum::<f64>();
        }
        for k in 1..n {
            out[k] *= 0.5;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::params::Pipe;

    /// The chord angle's atan2 is within 2 ulp of the C library's (correctly rounded
    /// where it matters here) over chords from 1e-9 l to 100 l of transverse offset, both
    /// signs, and every reduction interval of fdlibm's atan; where the chord points back
    /// (dx ≤ 0) it is the C library's own, and the limits are exact.
    #[test]
    fn chord_atan2_is_within_two_ulp_of_the_c_library() {
        let ulps = |a: f64, b: f64| (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs();
        let mut seed: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut rnd = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut worst, mut exact, n) = (0, 0, 400_000);
        for i in 0..n {
            let scale = [1e-9, 1e-4, 0.01, 0.1, 0.5, 1.0, 3.0, 100.0][i % 8];
            let dy = (2.0 * rnd() - 1.0) * scale * 0.07;
            let dx = 0.07 * (0.5 + rnd());
            let (a, b) = (chord_atan2(dy, dx), dy.atan2(dx));
            assert_eq!(a.is_sign_negative(), b.is_sign_negative(), "{dy} {dx}");
            let u = ulps(a, b);
            worst = worst.max(u);
            exact += usize::from(u == 0);
        }
        assert!(worst <= 2, "worst {worst} ulp");
        assert!(exact > n / 2, "{exact} of {n} bit-identical");
        for (dy, dx) in [(0.3, -0.1), (-0.3, 0.0), (0.0, -1.0), (1.0, 1e-300)] {
            assert_eq!(chord_atan2(dy, dx).to_bits(), dy.atan2(dx).to_bits());
        }
        assert_eq!(chord_atan2(0.0, 1.0), 0.0);
        assert_eq!(chord_atan2(1.0, 1.0), std::f64::consts::FRAC_PI_4);
        assert!(chord_atan2(f64::NAN, 1.0).is_nan());
    }

    fn max_abs(m: &Mat<f64>) -> f64 {
        let mut s: f64 = 0.0;
        for i in 0..m.nrows() {
            for j in 0..m.ncols() {
                s = s.max(m[(i, j)].abs());
            }
        }
        s
    }

    /// An unsteady flow sets the fluid products through the affine [`FluidBasis`]
    /// (no quadrature): the same element matrices as [`Model::new`] at those products, to
    /// rounding (consistency of the two paths; [`Model::new`]'s terms are verified
    /// against the Appendix elsewhere), for both formulations, with damping, a tip mass
    /// and springs, starting from a steady model (two kinds) and from an unsteady one.
    #[test]
    fn fluid_basis_sets_the_matrices_of_a_fresh_model() {
        let mut sec = Pipe::lin_tsai_1997().section(22.0);
        sec.extras.kv_ratio = 1e-4;
        sec.extras.external_damping = 0.3;
        sec.extras.tip_mass = 0.05;
        sec.extras.springs.items[0] = (4, 50.0, 2.0);
        sec.extras.springs.items[1] = (sec.n_elements, 80.0, 0.0);
        sec.extras.springs.len = 2;
        for formulation in [Formulation::Paper, Formulation::Consistent] {
            for vdot0 in [0.0, 3.0] {
                let mut start = sec;
                start.extras.mu_f_vdot = vdot0;
                let mut model = Model::new(start, formulation);
                let basis = FluidBasis::new(&model);
                for (v, vdot) in [(21.0, -4.0), (25.5, 0.0), (0.0, 7.5)] {
                    let mut target = sec;
                    target.mu_f_v = sec.mu_f_v / 22.0 * v;
                    target.mu_f_v2 = sec.mu_f_v2 / (22.0 * 22.0) * v * v;
                    target.extras.mu_f_vdot = vdot;
                    model.set_fluid(&basis, target.mu_f_v, target.mu_f_v2, vdot);
                    let fresh = Model::new(target, formulation);
                    assert_eq!(model.section, fresh.section);
                    for j in 0..sec.n_elements {
                        let (a, b) = (model.element(j), fresh.element(j));
                        let mut pairs =
                            vec![(&a.m, &b.m), (&a.c, &b.c), (&a.k, &b.k), (&a.kp, &b.kp)];
                        assert_eq!(a.kf_rigid.is_some(), b.kf_rigid.is_some());
                        if let (Some(x), Some(y)) = (&a.kf_rigid, &b.kf_rigid) {
                            pairs.push((x, y));
                        }
                        for (x, y) in pairs {
                            let scale = y.iter().flatten().fold(0.0f64, |s, v| s.max(v.abs()));
                            for p in 0..6 {
                                for q in 0..6 {
                                    assert!(
                                        (x[p][q] - y[p][q]).abs() <= 1e-14 * scale.max(1e-300),
                                        "{formulation:?} v={v} v̇={vdot} j={j} ({p},{q})"
                                    );
                                }
                            }
                        }
                    }
                }
            }
        }
    }

    /// The Newton tangent's ∂f/∂θ of the fictitious load (A7) (and of k_f d_rigid in the
    /// consistent formulation) is the derivative of the load: against a Richardson-
    /// extrapolated central difference (error O(h⁴)) at angles up to 1.2 rad, both
    /// formulations, interior and free-end elements.
    #[test]
    fn fictitious_load_derivative_is_the_angle_derivative_of_the_load() {
        let sec = Pipe::lin_tsai_1997().section(22.0);
        for formulation in [Formulation::Paper, Formulation::Consistent] {
            let model = Model::new(sec, formulation);
            for j in [0, sec.n_elements - 1] {
                for theta in [-1.2, -0.3, 1e-3, 0.4, 1.2] {
                    let f = |t: f64| model.fictitious_load_local(j, Angle::new(t));
                    let cd = |h: f64| -> Vec6 {
                        let (p, m) = (f(theta + h), f(theta - h));
                        std::array::from_fn(|i| (p[i] - m[i]) / (2.0 * h))
                    };
                    let (c1, c2) = (cd(1e-3), cd(5e-4));
                    let fd: Vec6 = std::array::from_fn(|i| (4.0 * c2[i] - c1[i]) / 3.0);
                    let df = model.fictitious_load_local_dtheta(j, Angle::new(theta));
                    let scale = fd.iter().fold(0.0f64, |a, x| a.max(x.abs()));
                    assert!(scale > 0.0);
                    for i in 0..6 {
                        assert!(
                            (df[i] - fd[i]).abs() <= 1e-9 * scale,
                            "{formulation:?} j={j} θ={theta} i={i}: {} vs {}",
                            df[i],
                            fd[i]
                        );
                    }
                }
            }
        }
    }

    /// The fluid-acceleration stiffness K_v̇ applied to the nodal values of w = x³ (exact
    /// in the Hermite cubics) is the consistent load ∫ N_i (L − x) μf v̇ w'' dx, computed
    /// here with Simpson's rule on the textbook Hermite functions.
    #[test]
    fn flow_acceleration_stiffness_is_the_weighted_curvature_load() {
        let mut sec = Pipe::lin_tsai_1997().section(0.0);
        let n = sec.n_elements;
        let (len, l) = (sec.length, sec.element_length());
        let plain = Model::new(sec, Formulation::Paper).linear_matrices().2;
        sec.extras.mu_f_vdot = 2.5;
        let model = Model::new(sec, Formulation::Paper);
        let k = model.linear_matrices().2;
        let mut d = vec![0.0; 3 * n];
        for node in 1..=n {
            let x = node as f64 * l;
            d[3 * node - 2] = x * x * x;
            d[3 * node - 1] = 3.0 * x * x;
        }
        let herm = |xi: f64| {
            let (x2, x3) = (xi * xi, xi * xi * xi);
            [
                1.0 - 3.0 * x2 + 2.0 * x3,
                l * (x3 - 2.0 * x2 + xi),
                3.0 * x2 - 2.0 * x3,
                l * (x3 - x2),
            ]
        };
        let mut expect = vec![0.0; 3 * n];
        let m = 2000;
        for j in 0..n {
            for s in 0..=m {
                let xi = s as f64 / m as f64;
                let wgt = if s == 0 || s == m {
                    1.0
                } else if s % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                let x = (j as f64 + xi) * l;
                let f = 2.5 * (len - x) * 6.0 * x * wgt * l / (3.0 * m as f64);
                let h = herm(xi);
                for (a, dof) in [(0usize, 1usize), (1, 2), (2, 4), (3, 5)] {
                    if let Some(g) = Model::dof(j, dof) {
                        expect[g] += h[a] * f;
                    }
                }
            }
        }
        for i in 0..3 * n {
            let got: f64 = (0..3 * n).map(|q| (k[(i, q)] - plain[(i, q)]) * d[q]).sum();
            assert!(
                (got - expect[i]).abs() <= 1e-9 * 2.5 * len * len,
                "{i}: {got} vs {}",
                expect[i]
            );
        }
    }

    /// Assembled fluid terms equal C_f = 2μf v∫NᵀN_x, K_f = μf v²∫NᵀN_xx over the whole
    /// pipe (the consistent formulation assembles those integrals directly, and the axial
    /// Coriolis 2μf v∫u_xᵀu: μf v (u_{k+1} − u_{k−1}) on the u of node k, μf v (u_n − u_{n−1})
    /// at the tip, in closed form).
    #[test]
    fn paper_fluid_terms_assemble_to_whole_pipe_integrals() {
        let sec = Pipe::lin_tsai_1997().section(22.0);
        let (_, cp, kp) = Model::new(sec, Formulation::Paper).linear_matrices();
        let (_, cc, kc) = Model::new(sec, Formulation::Consistent).linear_matrices();
        let n = sec.n_elements;
        let mut axial = Mat::<f64>::zeros(3 * n, 3 * n);
        for k in 1..=n {
            let u = |node: usize| 3 * node - 3;
            if k > 1 {
                axial[(u(k), u(k - 1))] = -sec.mu_f_v;
            }
            if k < n {
                axial[(u(k), u(k + 1))] = sec.mu_f_v;
            } else {
                axial[(u(k), u(k))] = sec.mu_f_v;
            }
        }
        let dc = &cc - &cp - &axial;
        let dk = &kp - &kc;
        assert!(max_abs(&dc) <= 1e-12 * max_abs(&cc));
        assert!(max_abs(&dk) <= 1e-12 * max_abs(&kc));
    }

    #[test]
    fn rigid_rotation_load_paper_vs_consistent() {
        // A straight pipe turned rigidly by φ about the root (root rotation included, as
        // for an unclamped pipe) at 22 m/s: element by element, the consistent formulation
        // carries zero net load R_f − K D; the paper's carries a resultant moment about the
        // root of μf v² (φ − sin φ) L.
        let sec = Pipe::lin_tsai_1997().section(22.0);
        let n = sec.n_elements;
        let phi: f64 = 0.4;
        let l = sec.element_length();
        let (s, c) = phi.sin_cos();
        let node = |k: usize| {
            let x = k as f64 * l;
            [x * (c - 1.0), x * s, phi]
        };
        for (form, zero) in [(Formulation::Consistent, true), (Formulation::Paper, false)] {
            let m = Model::new(sec, form);
            let mut moment = 0.0;
            let mut max_net: f64 = 0.0;
            for j in 0..n {
                let (a, b) = (node(j), node(j + 1));
                let dj = [a[0], a[1], a[2], b[0], b[1], b[2]];
                let ang = Angle::new(((b[1] - a[1]).atan2(l + b[0] - a[0])).clamp(-10.0, 10.0));
                assert!((ang.theta - phi).abs() < 1e-12);
                let kd = matvec(&m.element(j).k, &to_local(c, s, &dj));
                let f = m.fictitious_load_local(j, ang);
                let net_loc: Vec6 = std::array::from_fn(|i| f[i] - kd[i]);
                let net = to_global(c, s, &net_loc);
                for (side, k) in [(0usize, j), (3, j + 1)] {
                    let (x, z) = (k as f64 * l * c, k as f64 * l * s);
                    moment += x * net[side + 1] - z * net[side] + net[side + 2];
                    max_net = max_net
                        .max(net[side].abs())
                        .max(net[side + 1].abs())
                        .max(net[side + 2].abs());
                }
            }
            let pred = sec.mu_f_v2 * (phi - s) * sec.length;
            if zero {
                assert!(max_net < 1e-9 * sec.ei / l, "net {max_net}");
            } else {
                assert!(
                    (moment.abs() - pred).abs() < 1e-9 * pred,
                    "moment {moment} vs {pred}"
                );
            }
        }
    }
}
