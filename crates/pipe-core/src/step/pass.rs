//! The one element pass of the step, and the element operators it applies.
//!
//! Every element loop of the time step — the load R̂ (4), (12) of the paper's solve, the
//! Newton residual r(D) = K̂ D − R̂ and its tangent, the generalized-α history, the
//! initial acceleration and the energies of the diagnostics — runs through
//! [`ElementPass`]: for each element j, in order,
//!
//! ```text
//! chord angle θ_j (from the pass's geometry)  →  rotation T_j (2b)
//! gather:   d_l = T_j D_j   (the element's six DOFs, zeros at the clamped root)
//! product:  q_l = kernel(d_l, …)          (the caller's local element terms)
//! scatter:  out += T_jᵀ q_l               (2a)
//! ```
//!
//! The planar kinematics and the DOF layout (u, w, θ per node, three per node, the root
//! clamped) live here and in [`crate::model`] only: a 3-D element would be a new pass
//! module beside this one, with the same kernel interface.
//!
//! [`ElementSets`] holds the per-kind element matrices the kernels multiply, K̂ = (1−α_m) a0
//! m + (1−α_f)(a1 c + k) (3), its scaled copy for the band and, where every
//! element matrix has uncoupled axial and bending blocks, their packed forms; [`Ops`] is
//! the one place that chooses packed or dense products.

use super::pairs::{BalanceDuo, DuoSplit};
use crate::model::assembly::{Angle, ElementLocal, Model};
use crate::model::element::{Mat6, Split, Vec6};
use crate::model::transform::{to_global, to_local};
use crate::numerics::banded::{Assembly, BandLu, Factored};
use crate::numerics::newmark::NewmarkCoeffs;

/// Element j of a pass in its current frame (2b).
#[derive(Debug, Clone, Copy)]
pub struct Frame {
    /// Element index j (0 at the clamped root).
    pub j: usize,
    /// Index of its matrices among the distinct ones ([`Model::kind`]).
    pub kind: usize,
    /// Chord angle θ_j with its cosine and sine.
    pub angle: Angle,
}

impl Frame {
    /// T_j g: a global element vector in the element's frame.
    #[inline(always)]
    pub fn local(&self, g: &Vec6) -> Vec6 {
        to_local(self.angle.cos, self.angle.sin, g)
    }
    /// T_jᵀ q: a local element vector in global components.
    #[inline(always)]
    pub fn global(&self, q: &Vec6) -> Vec6 {
        to_global(self.angle.cos, self.angle.sin, q)
    }
    /// The element's six DOFs of a global vector over nodes 1 … n (zeros at the clamped
    /// root), in global components.
    #[inline(always)]
    pub fn dofs(&self, x: &[f64]) -> Vec6 {
        Model::gather_dofs(x, self.j)
    }
    /// The element's six DOFs of a vector over nodes 1 … n whose root node takes the
    /// value `root` (a field that moves the clamped root too, such as a rigid load).
    #[inline(always)]
    pub fn dofs_rooted(&self, x: &[f64], root: [f64; 3]) -> Vec6 {
        if self.j == 0 {
            [root[0], root[1], root[2], x[0], x[1], x[2]]
        } else {
            let b = 3 * self.j - 3;
            x[b..b + 6].try_into().unwrap()
        }
    }
    /// [`Frame::dofs_rooted`] of two vectors at once (one branch on the root element).
    #[inline(always)]
    pub fn dofs_rooted2(&self, x: &[f64], rx: [f64; 3], y: &[f64], ry: [f64; 3]) -> (Vec6, Vec6) {
        if self.j == 0 {
            (
                [rx[0], rx[1], rx[2], x[0], x[1], x[2]],
                [ry[0], ry[1], ry[2], y[0], y[1], y[2]],
            )
        } else {
            let b = 3 * self.j - 3;
            (
                x[b..b + 6].try_into().unwrap(),
                y[b..b + 6].try_into().unwrap(),
            )
        }
    }
    /// T_j D_j: the element's DOFs of a global vector in its frame.
    #[inline(always)]
    pub fn gather(&self, x: &[f64]) -> Vec6 {
        self.local(&self.dofs(x))
    }
}

/// The element pass over a model at the chord angles of one geometry.
#[derive(Debug, Clone, Copy)]
pub struct ElementPass<'a> {
    model: &'a Model,
    angles: &'a [Angle],
}

impl<'a> ElementPass<'a> {
    /// A pass over `model` at the chord angles `angles` (one per element).
    #[inline(always)]
    pub fn new(model: &'a Model, angles: &'a [Angle]) -> Self {
        debug_assert_eq!(angles.len(), model.n_elements());
        ElementPass { model, angles }
    }

    /// The elements in order, each in its frame.
    #[inline(always)]
    pub fn frames(&self) -> impl Iterator<Item = Frame> + 'a {
        let model = self.model;
        self.angles
            .iter()
            .enumerate()
            .map(move |(j, &angle)| Frame {
                j,
                kind: model.kind(j),
                angle,
            })
    }

    /// out = Σ_j T_jᵀ q_j over the free DOFs, q_j = `kernel(frame)` (2a). In element order
    /// node j + 1's entries are written and node j's added, so `out` needs no clearing and
    /// the pass costs one bounds check per element.
    #[inline(always)]
    pub fn assemble(&self, out: &mut [f64], mut kernel: impl FnMut(&Frame) -> Vec6) {
        debug_assert_eq!(out.len(), self.model.n_dof());
        for fr in self.frames() {
            let r = fr.global(&kernel(&fr));
            let j = fr.j;
            if j == 0 {
                out[..3].copy_from_slice(&r[3..]);
            } else {
                let o: &mut [f64; 6] = (&mut out[3 * j - 3..3 * j + 3]).try_into().unwrap();
                for k in 0..3 {
                    o[k] += r[k];
                }
                o[3..].copy_from_slice(&r[3..]);
            }
        }
    }
}

impl ElementPass<'_> {
    /// The pass with a band matrix: each element's kernel pushes its block g_j (global
    /// components, scaled as `lu` stores it) into the band's
    /// [`Assembly`] — exactly once, which the pass checks, so the blocks arrive in element
    /// order and every element's is there — and returns its local load q_j, which goes
    /// into `out` as T_jᵀ q_j as by [`ElementPass::assemble`].
    ///
    /// The kernel is an `Fn`: it cannot change what it reads, so assembling again
    /// ([`ElementPass::assemble_factored`]) reproduces the same matrix and load.
    #[inline(always)]
    pub fn assemble_band(
        &self,
        lu: &mut BandLu,
        out: &mut [f64],
        kernel: impl Fn(&Frame, &mut Assembly<'_>) -> Vec6,
    ) {
        self.band_pass(lu, out, &kernel);
    }

    /// [`ElementPass::assemble_band`] with the kernel by reference (called directly, so
    /// that it is inlined into the pass as a kernel of [`ElementPass::assemble`] is).
    #[inline(always)]
    fn band_pass<K: Fn(&Frame, &mut Assembly<'_>) -> Vec6>(
        &self,
        lu: &mut BandLu,
        out: &mut [f64],
        kernel: &K,
    ) {
        let mut band = lu.assembly();
        self.assemble(
            out,
            #[inline(always)]
            |fr| {
                let q = kernel(fr, &mut band);
                assert_eq!(band.pushed(), fr.j + 1, "one block per element");
                q
            },
        );
    }

    /// [`ElementPass::assemble_band`], then [`BandLu::factor_in_place`]; when the
    /// elimination without interchanges spends the band ([`Factored::Refill`]) the same
    /// kernel assembles it again and the pivoted LU runs on it. Returns
    /// [`Factored::Done`] or [`Factored::Singular`].
    #[inline(always)]
    pub fn assemble_factored(
        &self,
        lu: &mut BandLu,
        out: &mut [f64],
        kernel: impl Fn(&Frame, &mut Assembly<'_>) -> Vec6,
    ) -> Factored {
        loop {
            self.band_pass(lu, out, &kernel);
            match lu.factor_in_place() {
                Factored::Refill => continue,
                done => return done,
            }
        }
    }
}

/// An element's k̂, m, k, c and k_p packed for products ([`Split`]) (fields private).
#[derive(Debug, Clone, Copy)]
pub struct Packed {
    /// k̂ unscaled (the Newton tangent's products).
    khat: Split,
    m: Split,
    k: Split,
    c: Split,
    /// k_p (the strain energy of the diagnostics).
    kp: Split,
}

/// The per-kind element matrices of a stepper (see the module docs).
#[derive(Debug, Clone, Default)]
pub struct ElementSets {
    khat: Vec<Mat6>,
    scaled: Vec<Mat6>,
    packed: Vec<Packed>,
    /// Where `packed` is, and only as built by [`ElementSets::new`]: the diagnostics'
    /// matrices of each distinct pair of element kinds in element-pair layout
    /// ([`super::pairs`]), and the index among them of each element pair (2p, 2p + 1).
    duos: Vec<BalanceDuo>,
    duo_of: Vec<usize>,
}

impl ElementSets {
    /// The sets of `model` for the integration constants `coeffs` and the load weights
    /// `wm` = 1 − α_m, `wl` = 1 − α_f (both 1 for Newmark).
    pub fn new(model: &Model, coeffs: &NewmarkCoeffs, wm: f64, wl: f64) -> Self {
        let mut s = ElementSets::default();
        s.refresh(model, coeffs, wm, wl);
        if !s.packed.is_empty() {
            s.build_duos(model);
        }
        s
    }

    /// The same in place, without allocation once the vectors have the room (an
    /// unsteady flow sets them anew at every step), without the diagnostics' pair forms
    /// (building them at every step would cost more than they save: the diagnostics of
    /// an unsteady flow take the scalar pass).
    pub fn refresh(&mut self, model: &Model, coeffs: &NewmarkCoeffs, wm: f64, wl: f64) {
        let [a0, a1, ..] = coeffs.a;
        let inv_l = 1.0 / model.l;
        self.khat.clear();
        self.scaled.clear();
        self.packed.clear();
        self.duos.clear();
        self.duo_of.clear();
        let split = model.is_split();
        for e in model.kinds() {
            let raw: Mat6 = std::array::from_fn(|p| {
                std::array::from_fn(|q| {
                    wl * e.k[p][q] + ((wm * a0) * e.m[p][q] + (wl * a1) * e.c[p][q])
                })
            });
            self.scaled.push(scale_rotations(&raw, inv_l));
            if split {
                if let Some(pk) = (|| {
                    Some(Packed {
                        khat: Split::new(&raw)?,
                        m: Split::new(&e.m)?,
                        k: Split::new(&e.k)?,
                        c: Split::new(&e.c)?,
                        kp: Split::new(&e.kp)?,
                    })
                })() {
                    self.packed.push(pk);
                }
            }
            self.khat.push(raw);
        }
        // packed for every kind or for none: the products of one pass never mix
        if self.packed.len() != self.khat.len() {
            self.packed.clear();
            self.duos.clear();
            self.duo_of.clear();
        }
    }

    /// The diagnostics' pair forms (element pairs (2p, 2p + 1); an odd last element pairs
    /// with a copy of itself, its idle lane): one per distinct pair of kinds. None where
    /// some elements have the consistent formulation's k_f and others not.
    fn build_duos(&mut self, model: &Model) {
        let kinds = model.kinds();
        let with_kf = kinds.iter().filter(|e| e.kf_rigid.is_some()).count();
        if with_kf != 0 && with_kf != kinds.len() {
            return;
        }
        let ne = model.n_elements();
        let mut keys: std::collections::BTreeMap<(usize, usize), usize> = Default::default();
        for p in 0..ne.div_ceil(2) {
            let (a, b) = (model.kind(2 * p), model.kind((2 * p + 1).min(ne - 1)));
            let n = self.duos.len();
            let i = *keys.entry((a, b)).or_insert(n);
            if i == n {
                let (ea, eb) = (&kinds[a], &kinds[b]);
                let d = |x: &Mat6, y: &Mat6| DuoSplit::new(x, y);
                self.duos.push(BalanceDuo {
                    k: d(&ea.k, &eb.k),
                    c: d(&ea.c, &eb.c),
                    m: d(&ea.m, &eb.m),
                    kp: d(&ea.kp, &eb.kp),
                    kf: ea
                        .kf_rigid
                        .as_ref()
                        .zip(eb.kf_rigid.as_ref())
                        .map(|(x, y)| d(x, y)),
                });
            }
            self.duo_of.push(i);
        }
    }

    /// K̂ of kind `kind` scaled as S k̂ S (rotations as l·θ, as the band stores it).
    #[inline(always)]
    pub fn scaled(&self, kind: usize) -> &Mat6 {
        &self.scaled[kind]
    }

    /// The diagnostics' matrices of element pair p (elements 2p, 2p + 1) in element-pair
    /// layout ([`super::pairs`]), where they are built.
    #[inline(always)]
    pub fn duo(&self, p: usize) -> Option<&BalanceDuo> {
        self.duo_of.get(p).map(|&i| &self.duos[i])
    }

    /// K̂ of kind `kind`, unscaled.
    #[inline(always)]
    pub fn khat(&self, kind: usize) -> &Mat6 {
        &self.khat[kind]
    }

    /// The products of the element matrices of kind `kind` of `model`.
    #[inline(always)]
    pub fn ops<'a>(&'a self, model: &'a Model, kind: usize) -> Ops<'a> {
        match self.packed.get(kind) {
            Some(pk) => Ops::Packed(pk),
            None => Ops::Dense {
                model,
                e: &model.kinds()[kind],
                khat: &self.khat[kind],
            },
        }
    }
}

/// The products of one element's matrices: packed blocks where the model is split, the
/// model's dense (or split dense) products otherwise.
#[derive(Clone, Copy)]
pub enum Ops<'a> {
    /// Packed axial and bending blocks.
    Packed(&'a Packed),
    /// Dense 6 × 6 products.
    Dense {
        /// The model (its product rule).
        model: &'a Model,
        /// The element's local matrices.
        e: &'a ElementLocal,
        /// Its K̂.
        khat: &'a Mat6,
    },
}

impl Ops<'_> {
    /// m x.
    #[inline(always)]
    pub fn m(&self, x: &Vec6) -> Vec6 {
        match self {
            Ops::Packed(p) => p.m.mul(x),
            Ops::Dense { model, e, .. } => model.mv(&e.m, x),
        }
    }
    /// c x.
    #[inline(always)]
    pub fn c(&self, x: &Vec6) -> Vec6 {
        match self {
            Ops::Packed(p) => p.c.mul(x),
            Ops::Dense { model, e, .. } => model.mv(&e.c, x),
        }
    }
    /// (m x, c y) with one choice of the product.
    #[inline(always)]
    pub fn mc(&self, x: &Vec6, y: &Vec6) -> (Vec6, Vec6) {
        match self {
            Ops::Packed(p) => (p.m.mul(x), p.c.mul(y)),
            Ops::Dense { model, e, .. } => (model.mv(&e.m, x), model.mv(&e.c, y)),
        }
    }
    /// (k̂ x, m y, c z) with one choice of the product (the Newton residual's terms).
    #[inline(always)]
    pub fn khat_m_c(&self, x: &Vec6, y: &Vec6, z: &Vec6) -> (Vec6, Vec6, Vec6) {
        match self {
            Ops::Packed(p) => (p.khat.mul(x), p.m.mul(y), p.c.mul(z)),
            Ops::Dense { model, e, khat, .. } => {
                (model.mv(khat, x), model.mv(&e.m, y), model.mv(&e.c, z))
            }
        }
    }
    /// k x.
    #[inline(always)]
    pub fn k(&self, x: &Vec6) -> Vec6 {
        match self {
            Ops::Packed(p) => p.k.mul(x),
            Ops::Dense { model, e, .. } => model.mv(&e.k, x),
        }
    }
    /// k̂ x.
    #[inline(always)]
    pub fn khat(&self, x: &Vec6) -> Vec6 {
        match self {
            Ops::Packed(p) => p.khat.mul(x),
            Ops::Dense { model, khat, .. } => model.mv(khat, x),
        }
    }
    /// The products of the work–energy balance ([`crate::diagnostics`]) of an element:
    /// (k d, c v, m v, k_p d_def) at its local displacements `d`, velocities `v` and
    /// deformation `dd`, with one choice of the product.
    #[inline(always)]
    pub fn balance(&self, d: &Vec6, v: &Vec6, dd: &Vec6) -> (Vec6, Vec6, Vec6, Vec6) {
        match self {
            Ops::Packed(p) => (p.k.mul(d), p.c.mul(v), p.m.mul(v), p.kp.mul(dd)),
            Ops::Dense { model, e, .. } => (
                model.mv(&e.k, d),
                model.mv(&e.c, v),
                model.mv(&e.m, v),
                model.mv(&e.kp, dd),
            ),
        }
    }
}

/// The DOF scaling of K̂'s band (see [`crate::numerics::banded::BandLu::nodal`]): 1/l on
/// every rotation, 1 on u, w.
pub fn rotation_scale(n_dof: usize, l: f64) -> Vec<f64> {
    (0..n_dof)
        .map(|i| if i % 3 == 2 { 1.0 / l } else { 1.0 })
        .collect()
}

/// S g S for the element DOF scaling S = diag(1, 1, 1/l, 1, 1, 1/l) (rotations as l·θ;
/// S commutes with the rotation T of (2b), which leaves θ alone).
#[inline(always)]
pub fn scale_rotations(g: &Mat6, inv_l: f64) -> Mat6 {
    let s = [1.0, 1.0, inv_l, 1.0, 1.0, inv_l];
    std::array::from_fn(|p| std::array::from_fn(|q| s[p] * g[p][q] * s[q]))
}

/// dT/dθ x = perp(T x) for the local vector y = T x: (y1, −y0, 0, y4, −y3, 0).
#[inline(always)]
pub fn perp(y: &Vec6) -> Vec6 {
    [y[1], -y[0], 0.0, y[4], -y[3], 0.0]
}

/// dTᵀ/dθ q = perp_t(Tᵀ q) for the global vector z = Tᵀ q: (−z1, z0, 0, −z4, z3, 0).
#[inline(always)]
pub fn perp_t(z: &Vec6) -> Vec6 {
    [-z[1], z[0], 0.0, -z[4], z[3], 0.0]
}
