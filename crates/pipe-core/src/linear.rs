//! Linear stability of the straight pipe: M D̈ + C Ḋ + K D = 0 with the
//! assembled (A5)–(A6) matrices at θ = 0.
//!
//! K is not symmetric (the free-end term μf v² NᵀN_x makes the problem circulatory) and
//! C is gyroscopic, so the eigenvalues λ of the first-order form
//! ```text
//! ⎡ Ḋ ⎤   ⎡   0       I   ⎤ ⎡ D ⎤
//! ⎣ D̈ ⎦ = ⎣ −M⁻¹K  −M⁻¹C ⎦ ⎣ Ḋ ⎦ ,      D(t) = φ e^{λt}
//! ```
//! come from a general (non-symmetric) eigensolver (faer). One eigenvalue is kept per
//! conjugate pair (Im λ ≥ 0). The axial DOFs are decoupled from bending at θ = 0 and
//! their modes are damped by the fluid's axial Coriolis term ([`Formulation::LINEAR`]; neutral
//! at v = 0), so the stability scans work on the bending DOFs
//! (w, θ) alone; a bending mode is unstable when Re λ > 1e-9 |λ|.
//!
//! # Stability search
//!
//! [`critical_speed`] and [`stability_boundaries`] look for every speed where stability
//! is lost or regained, a speed that the published curve u_cr(β) (Gregory & Païdoussis
//! 1966; Païdoussis 1998, *Fluid–Structure Interactions* vol. 1, §3.5) shows to jump and
//! to have S-shaped segments (lost, regained, lost again within Δu ≈ 0.1). The flow enters
//! the bending block only through C = s C₁ and K = K₀ + s² K₂ (s the scan speed), so the
//! Cholesky-reduced matrices are built once ([`SpeedFamily`]) and each scan point costs
//! one eigenvalue solve. The search ([`scan`]):
//!
//! * **Scan.** From s = 0 with an adaptive step h between the resolution
//!   h_min = Δu/(u per unit s) (default Δu = [`DEFAULT_RESOLUTION`] = 0.01) and
//!   h_max = [`COARSE_STEPS`] · h_min. The eigenvalues of consecutive points are matched
//!   (greedy nearest pairs about a linear prediction), and the next step is limited so
//!   that no tracked eigenvalue's growth g = Re λ − 1e-9 |λ| is predicted to cover more
//!   than half its distance to zero, nor to deviate from its linear prediction by more
//!   than half that distance (a quadratic error control). A step above h_min is rejected
//!   and halved when an eigenvalue deviated from its prediction by more than its distance
//!   to zero, or when the matching is ambiguous between a stable and an unstable partner.
//!   Where a real part comes near zero the step is therefore the resolution.
//! * **Detection.** An interval is examined when the system changes stability, when a
//!   matched eigenvalue changes sign (so a loss by one mode and a regain by another
//!   between two scan points are both seen), or when the quadratic through the last three
//!   values of an eigenvalue turns back towards zero inside it (a window narrower than
//!   the step; it is then searched by golden section).
//! * **Refinement.** Each change of stability is the root of the continuous function
//!   G(s) = max_j g_j(s), found by Brent's method to [`CROSSING_RTOL`] = 1e-10 *relative*
//!   (so the search ends at any magnitude of s). Several changes within one interval are
//!   first separated by the roots of the tracked eigenvalues.
//! * **Caps.** A request whose resolution needs more than [`MAX_SCAN_STEPS`] steps is
//!   refused as invalid input (naming `resolution` or `n_scan`), and one search spends at
//!   most [`MAX_EIGEN_SOLVES`] eigen-solves ([`Error::NotConverged`] otherwise).
//!
//! Every stable or unstable interval wider than the resolution is found provided the real
//! parts vary smoothly (quadratically) on the scale of the step; narrower windows are
//! found when a tracked eigenvalue signals them.
//!
//! # Dense and band spectra ([`Method`])
//!
//! The engine takes the spectrum at a scan speed from a closure. [`Method::Dense`] gives
//! every bending eigenvalue of the Cholesky-reduced pencil ([`SpeedFamily`] reduced once,
//! O(n³) per point, at most [`MAX_EIGEN_ELEMENTS`] elements). [`Method::Band`] gives the
//! tracked set of [`track`]: every eigenvalue below the bound
//! B = max(μf v_max²/√(EI m), |λ₄| at rest) and two above it — the modes that can lose
//! stability, since the flow changes a mode at order one only below B (the continuum's
//! flutter frequencies are ≈ 0.3 u², a third of B) — followed along s by Newton on each
//! eigenpair (O(n) per step) and refreshed by a shift-invert Arnoldi solve of the k
//! nearest the origin at least every `REFRESH_SPAN` resolutions, whenever a tracked
//! eigenvalue has moved by half the gap between B and the set's top (a branch entering
//! from above must cross that gap), or when the continuation fails a check; a refresh
//! that finds fewer than two of the set above 1.25 B enlarges the set and restarts. The
//! step control, detection and Brent refinement are unchanged: every interval wider than
//! the resolution is found under the same smoothness proviso. Because B grows as s², the
//! range is scanned in segments whose ends double (… limit/4, limit/2, limit), each with
//! the set its own top speed needs (for the paper's pipe k = 11 up to 50 m/s and 27 up
//! to 100 m/s). [`Method::Auto`] (the default) is dense up to
//! [`AUTO_DENSE_ELEMENTS`] (first loss) or [`AUTO_DENSE_BOUNDARIES`] (every boundary)
//! elements and band beyond, and redoes a failed band search
//! dense where the dense path serves. The band eigenvalues are the more accurate: against
//! an 80-bit (long double) Newton refinement of the same matrices they are within 2e-10
//! relative up to 100 elements (the scaled band pencil), where the dense solver of the
//! Cholesky-reduced state matrix is off by up to 7e-7 (≈ ε (ω_max/|λ|)²). The crossings of
//! the two paths agree to 1e-11 relative at 20 elements and 1.6e-10 at 50.

pub mod arnoldi;
pub mod band;
pub mod pencil;
pub mod reduced;
pub mod track;

use crate::error::{check_positive, Error, Result};
use crate::model::assembly::{Formulation, Model};
use crate::model::params::{Pipe, Section};
use crate::monitor::Monitor;
use faer::{c64, Mat};

/// Largest mesh for the dense eigen-analyses (a 6n × 6n state matrix: 400 elements is
/// 2400², about 46 MB and a few seconds; beyond that the memory grows as n²).
pub const MAX_EIGEN_ELEMENTS: usize = 400;

/// The eigen-analyses' kind for the one dense-size guard ([`crate::dense`]).
pub const EIGEN: crate::dense::Dense =
    crate::dense::Dense::new("a (dense) eigen-analysis", 6, MAX_EIGEN_ELEMENTS);

fn check_size(section: &Section) -> Result<()> {
    EIGEN.check(section.n_elements)
}

/// Largest mesh of the band (O(n)) eigen-analyses: 2n bending DOFs, Krylov spaces of a
/// few tens of vectors of 4n complex numbers (a 100 000-element pipe with 20 modes needs
/// about 0.6 GB).
pub const MAX_BAND_ELEMENTS: usize = 100_000;
/// Most modes one band eigen-analysis returns.
pub const MAX_BAND_MODES: usize = 200;
/// Memory budget of one band eigen-analysis \[bytes\] (Krylov basis and eigenvectors).
pub const MAX_BAND_BYTES: f64 = 1.0e9;

/// The memory guard of the band path: `n_modes` in [1, min(2n, 200)], the mesh at most
/// [`MAX_BAND_ELEMENTS`], the Krylov basis within [`MAX_BAND_BYTES`].
pub fn check_band_size(n_elements: usize, n_modes: usize) -> Result<()> {
    if n_elements > MAX_BAND_ELEMENTS {
        return Err(Error::invalid(
            "n_elements",
            n_elements,
            format!("at most {MAX_BAND_ELEMENTS} elements for a (band) eigen-analysis"),
        ));
    }
    let top = (2 * n_elements).min(MAX_BAND_MODES);
    if !(1..=top).contains(&n_modes) {
        return Err(Error::invalid(
            "n_modes",
            n_modes,
            format!("an integer in [1, {top}] (the bending modes of {n_elements} elements, at most {MAX_BAND_MODES})"),
        ));
    }
    let bytes = ((4 * n_modes + 21) * 4 * n_elements * 16) as f64;
    if bytes > MAX_BAND_BYTES {
        return Err(Error::invalid(
            "n_modes",
            n_modes,
            format!(
                "fewer modes for {n_elements} elements: the Krylov basis would need {:.1} GB (at most {:.1})",
                bytes / 1e9,
                MAX_BAND_BYTES / 1e9
            ),
        ));
    }
    Ok(())
}

/// The `n_modes` bending eigenvalues (Im λ ≥ 0) nearest the origin, the slowest modes,
/// by shift-invert Arnoldi on the band pencil and Newton ([`arnoldi`]), O(n) per
/// iteration; sorted by Im λ, then Re λ. The dense [`bending_eigenvalues`] gives all.
pub fn slowest_bending_eigenvalues(section: &Section, n_modes: usize) -> Result<Vec<c64>> {
    check_band_size(section.n_elements, n_modes)?;
    let q = pencil::BandPencil::new(section, section.mu_f_v, section.mu_f_v2).at(1.0);
    let mut cost = arnoldi::Cost::default();
    Ok(arnoldi::slowest(&q, n_modes, &mut cost)?
        .into_iter()
        .map(|e| e.lambda)
        .collect())
}

/// Relative growth-rate threshold: unstable when Re λ > `GROWTH_TOL` · |λ|.
pub const GROWTH_TOL: f64 = 1e-9;
/// Default resolution Δu of the stability searches, in the dimensionless flow speed
/// u = vL√(μf/EI): the smallest scan step, taken wherever a real part comes near zero.
pub const DEFAULT_RESOLUTION: f64 = 0.01;
/// Largest scan step as a multiple of the resolution (taken only where every bending
/// eigenvalue is far from the imaginary axis relative to its motion: the step control
/// below sets the step elsewhere). 40 (was 10): on the β–u map of the report (44 searches
/// at 12 elements, u ≤ 40) every boundary is the same to 1.5e-9 relative at 10, 40, 100
/// and 400, in 44 % of the eigen-solves at 40; larger caps gain nothing (the step control
/// binds).
pub const COARSE_STEPS: f64 = 40.0;
/// Relative tolerance on every refined crossing speed.
pub const CROSSING_RTOL: f64 = 1e-10;
/// Most scan steps a request may need at its resolution, ⌈limit / resolution⌉.
pub const MAX_SCAN_STEPS: usize = 1_000_000;
/// Most eigen-solves one search may spend (scan, rejected steps and refinement).
pub const MAX_EIGEN_SOLVES: usize = 2_000_000;

/// The band path refreshes its tracked set by a full solve at least every this many
/// resolutions of the scan ([`track`]).
const REFRESH_SPAN: f64 = 500.0;
/// Most segments of a band search (the first spans (0, limit / 2^(SEGMENTS−1)]).
const SEGMENTS: usize = 6;
/// Fraction of its distance to zero that an eigenvalue's growth may cover in one step.
const STEP_FRACTION: f64 = 0.5;
/// Real parts within this relative band, |Re λ| ≤ NEUTRAL · |λ|, are neutral: noise,
/// ignored by the step control (crossings through the band are still detected).
const NEUTRAL: f64 = 100.0 * GROWTH_TOL;
/// Iteration cap of one Brent root search (bisection alone needs ~60 at 1e-10 relative).
const MAX_BRENT_ITERATIONS: usize = 200;
/// Golden-section iterations of a touch search (the bracket shrinks to 0.618^k).
const TOUCH_ITERATIONS: usize = 24;

/// Eigen-solution of the linear problem.
#[derive(Debug, Clone)]
pub struct Modes {
    /// Eigenvalues λ [1/s], Im λ ≥ 0, sorted by Im λ (frequency), then Re λ.
    pub lambda: Vec<c64>,
    /// Displacement part of each eigenvector (n_dof values each), normalised to unit max modulus.
    pub shapes: Vec<Vec<c64>>,
    /// Whether each mode is axial (its eigenvector lives on the u DOFs).
    pub is_axial: Vec<bool>,
}

/// Cholesky factor L of M = LLᵀ and the congruence X ↦ L⁻¹XL⁻ᵀ.
fn cholesky(m: &Mat<f64>) -> Result<Mat<f64>> {
    let llt = m
        .llt(faer::Side::Lower)
        .map_err(|e| Error::Eigen(format!("mass matrix not positive definite: {e:?}")))?;
    Ok(llt.L().to_owned())
}

fn sandwich(l: &Mat<f64>, x: &Mat<f64>) -> Mat<f64> {
    let mut y = x.clone();
    l.solve_lower_triangular_in_place(&mut y);
    let mut z = y.transpose().to_owned();
    l.solve_lower_triangular_in_place(&mut z);
    z.transpose().to_owned()
}

/// Well-scaled first-order form of q̈ + Y q̇ + X q = 0 (q = LᵀD, X = L⁻¹KL⁻ᵀ,
/// Y = L⁻¹CL⁻ᵀ): with z = (σq, q̇), σ = √max|X_ii|, the state matrix has entries of order
/// ω_max rather than ω_max², so that round-off on the slow modes stays far below
/// [`GROWTH_TOL`].
fn scaled_state_matrix(x: &Mat<f64>, y: &Mat<f64>) -> Mat<f64> {
    let n = x.nrows();
    let sigma = (0..n)
        .map(|i| x[(i, i)].abs())
        .fold(0.0, f64::max)
        .sqrt()
        .max(1e-300);
    let mut a = Mat::<f64>::zeros(2 * n, 2 * n);
    for i in 0..n {
        a[(i, n + i)] = sigma;
        for j in 0..n {
            a[(n + i, j)] = -x[(i, j)] / sigma;
            a[(n + i, n + j)] = -y[(i, j)];
        }
    }
    a
}

fn check_finite_matrix(a: &Mat<f64>) -> Result<()> {
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            if !a[(i, j)].is_finite() {
                return Err(Error::Eigen(
                    "non-finite system matrix (singular mass matrix?)".into(),
                ));
            }
        }
    }
    Ok(())
}

fn sort_key(a: &c64, b: &c64) -> std::cmp::Ordering {
    a.im.total_cmp(&b.im).then(a.re.total_cmp(&b.re))
}

/// All eigenvalues with their mode shapes and an axial flag.
pub fn modes(section: &Section) -> Result<Modes> {
    check_size(section)?;
    let model = Model::new(*section, Formulation::LINEAR);
    let (m, c, k) = model.linear_matrices();
    let l = cholesky(&m)?;
    let a = scaled_state_matrix(&sandwich(&l, &k), &sandwich(&l, &c));
    check_finite_matrix(&a)?;
    let n = m.nrows();
    // displacement part of an eigenvector: D = L⁻ᵀ q, q ∝ z₁ (σ drops with the normalisation)
    let lt_inv = {
        let mut id = Mat::<f64>::identity(n, n);
        l.solve_lower_triangular_in_place(&mut id);
        id.transpose().to_owned()
    };
    let evd = a.eigen().map_err(|e| Error::Eigen(format!("{e:?}")))?;
    let s = evd.S();
    let u = evd.U();
    let mut idx: Vec<usize> = (0..2 * n)
        .filter(|&i| s.column_vector()[i].im >= 0.0)
        .collect();
    idx.sort_by(|&i, &j| sort_key(&s.column_vector()[i], &s.column_vector()[j]));
    let mut out = Modes {
        lambda: vec![],
        shapes: vec![],
        is_axial: vec![],
    };
    for i in idx {
        let lam = s.column_vector()[i];
        let mut shape: Vec<c64> = (0..n)
            .map(|r| {
                (0..n).fold(c64::new(0.0, 0.0), |acc, q| {
                    acc + u[(q, i)] * lt_inv[(r, q)]
                })
            })
            .collect();
        let big = shape.iter().map(|z| z.norm()).fold(0.0, f64::max);
        // scale so that the largest component is real and positive, modulus 1
        if let Some(p) = shape.iter().position(|z| z.norm() == big) {
            let ph = shape[p] / big;
            let inv = c64::new(1.0, 0.0) / ph;
            for z in shape.iter_mut() {
                *z = *z * inv / big;
            }
        }
        let axial: f64 = (0..n).step_by(3).map(|r| shape[r].norm_sqr()).sum();
        let total: f64 = shape.iter().map(|z| z.norm_sqr()).sum();
        out.lambda.push(lam);
        out.is_axial.push(axial > 0.5 * total);
        out.shapes.push(shape);
    }
    Ok(out)
}

/// Eigenvalues of the bending DOFs (w, θ) only, Im λ ≥ 0, sorted by frequency.
pub fn bending_eigenvalues(section: &Section) -> Result<Vec<c64>> {
    block_eigenvalues(section, |i| i % 3 != 0)
}

/// All eigenvalues (Im λ ≥ 0, sorted by frequency) with axial flags, without vectors:
/// the axial (u) and bending (w, θ) blocks are decoupled at θ = 0 and solved apart.
pub fn eigenvalues(section: &Section) -> Result<(Vec<c64>, Vec<bool>)> {
    let mut all: Vec<(c64, bool)> = bending_eigenvalues(section)?
        .into_iter()
        .map(|z| (z, false))
        .collect();
    all.extend(
        block_eigenvalues(section, |i| i % 3 == 0)?
            .into_iter()
            .map(|z| (z, true)),
    );
    all.sort_by(|a, b| sort_key(&a.0, &b.0));
    Ok(all.into_iter().unzip())
}

fn pick(x: &Mat<f64>, keep: &[usize]) -> Mat<f64> {
    Mat::<f64>::from_fn(keep.len(), keep.len(), |i, j| x[(keep[i], keep[j])])
}

/// Eigenvalues (Im λ ≥ 0) of the DOFs selected by `keep`.
fn block_eigenvalues(section: &Section, keep: impl Fn(usize) -> bool) -> Result<Vec<c64>> {
    check_size(section)?;
    let model = Model::new(*section, Formulation::LINEAR);
    let (m, c, k) = model.linear_matrices();
    let keep: Vec<usize> = (0..section.n_dof()).filter(|&i| keep(i)).collect();
    let l = cholesky(&pick(&m, &keep))?;
    let a = scaled_state_matrix(
        &sandwich(&l, &pick(&k, &keep)),
        &sandwich(&l, &pick(&c, &keep)),
    );
    check_finite_matrix(&a)?;
    let mut lam: Vec<c64> = a
        .eigenvalues()
        .map_err(|e| Error::Eigen(format!("{e:?}")))?
        .into_iter()
        .filter(|z| z.im >= 0.0)
        .collect();
    lam.sort_by(sort_key);
    Ok(lam)
}

/// A speed where stability changes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Boundary {
    /// Speed of the change (same units as the scan variable).
    pub speed: f64,
    /// `true` if stability is lost when the speed rises through it, `false` if regained.
    pub lost: bool,
    /// |Im λ| of the mode that crosses [rad/s, or dimensionless].
    pub omega: f64,
}

/// The straight pipe as a function of one scan speed s: the section at s has
/// μf v = `mu_f_v` · s and μf v² = `mu_f_v2` · s² (everything else as `base`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedFamily {
    /// The section at zero flow.
    pub base: Section,
    /// μf v per unit scan speed (μf [kg/m] for a pipe scanned in m/s, √β dimensionless).
    pub mu_f_v: f64,
    /// μf v² per unit scan speed squared (μf for a pipe, 1 dimensionless).
    pub mu_f_v2: f64,
    /// Dimensionless speed u per unit scan speed (L√(μf/EI) s/m for a pipe, 1 dimensionless).
    pub u_per_speed: f64,
}

impl SpeedFamily {
    /// A physical pipe scanned in the flow speed v [m/s].
    pub fn pipe(pipe: &Pipe) -> Self {
        let mu_f = pipe.mu_f();
        SpeedFamily {
            base: pipe.section(0.0),
            mu_f_v: mu_f,
            mu_f_v2: mu_f,
            u_per_speed: pipe.dimensionless_speed(1.0),
        }
    }

    /// The dimensionless pipe of [`Section::dimensionless`] scanned in u.
    pub fn dimensionless(beta: f64, n_elements: usize) -> Result<Self> {
        let base = Section::dimensionless(0.0, beta, n_elements)?;
        Ok(SpeedFamily {
            base,
            mu_f_v: beta.sqrt(),
            mu_f_v2: 1.0,
            u_per_speed: 1.0,
        })
    }

    /// The section at scan speed `s`.
    pub fn section(&self, s: f64) -> Section {
        Section {
            mu_f_v: self.mu_f_v * s,
            mu_f_v2: self.mu_f_v2 * s * s,
            ..self.base
        }
    }
}

/// Largest mesh on which [`Method::Auto`] scans the dense spectrum for the first loss
/// (measured on the paper's pipe, CPU: flutter dense 16 / 68 / 139 ms at 10 / 20 / 30
/// elements, band 21 / 38 / 51 ms; the dense path is O(n³) per point).
pub const AUTO_DENSE_ELEMENTS: usize = 20;
/// Largest mesh on which [`Method::Auto`] scans the dense spectrum for every boundary
/// (measured: stability_boundaries over (0, 100] m/s dense 324 / 637 ms at 20 / 30
/// elements, band 615 / 1131 ms; at 50 elements dense 2.2 s, band 1.8 s).
pub const AUTO_DENSE_BOUNDARIES: usize = 40;

crate::names::named_enum! {
    /// How a stability search computes the spectrum at each scan point.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
    pub enum Method("method") {
        /// Dense up to [`AUTO_DENSE_ELEMENTS`] elements for the first loss and
        /// [`AUTO_DENSE_BOUNDARIES`] for every boundary, band beyond; a band search that fails
        /// (a tracked set that would exceed [`MAX_BAND_MODES`], a Newton or Arnoldi failure)
        /// is redone dense where the dense path serves (≤ [`MAX_EIGEN_ELEMENTS`]).
        #[default]
        Auto = "auto",
        /// The tracked set of the slowest bending eigenvalues ([`track`]), O(n) per point.
        Band = "band",
        /// Every bending eigenvalue by the dense solver at each point (the reference; at most
        /// [`MAX_EIGEN_ELEMENTS`] elements).
        Dense = "dense",
    }
}

impl Method {
    /// The method [`Method::Auto`] stands for on `n_elements` elements, for a search of
    /// the first loss only or of every boundary.
    pub fn resolve(self, n_elements: usize, first_loss_only: bool) -> Method {
        let dense_up_to = if first_loss_only {
            AUTO_DENSE_ELEMENTS
        } else {
            AUTO_DENSE_BOUNDARIES
        };
        match self {
            Method::Auto if n_elements <= dense_up_to => Method::Dense,
            Method::Auto => Method::Band,
            m => m,
        }
    }
}

/// Options of a stability search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Search {
    /// Resolution Δu in the dimensionless speed u = vL√(μf/EI), > 0: the smallest scan
    /// step (the largest is [`COARSE_STEPS`] times it).
    pub resolution: f64,
    /// If set, at least this many scan steps over (0, limit] (2 ≤ n ≤ [`MAX_SCAN_STEPS`]).
    pub n_scan: Option<usize>,
    /// The spectrum scanned: dense, band, or by the mesh (the default).
    pub method: Method,
}

impl Default for Search {
    fn default() -> Self {
        Search {
            resolution: DEFAULT_RESOLUTION,
            n_scan: None,
            method: Method::Auto,
        }
    }
}

/// Outcome of [`scan`]: the boundaries and what they cost.
#[derive(Debug, Clone, PartialEq)]
pub struct Scan {
    /// Changes of stability in (0, limit], by speed (only up to the first loss if asked).
    pub boundaries: Vec<Boundary>,
    /// Whether the pipe is unstable at zero speed.
    pub unstable_at_rest: bool,
    /// Eigen-solves spent.
    pub eigen_solves: usize,
    /// Accepted scan steps.
    pub steps: usize,
    /// The most unstable bending eigenvalue at zero speed.
    pub at_rest: c64,
    /// The method that ran (never [`Method::Auto`]).
    pub method: Method,
}

/// Bending block of the family, reduced once: q̈ + (Y₀ + s Y₁) q̇ + (X₀ + s² X₂) q = 0
/// (Y₀ the internal and external damping, X₀ the pipe with its weight and springs).
struct Pencil {
    x0: Mat<f64>,
    x2: Mat<f64>,
    y0: Option<Mat<f64>>,
    y1: Mat<f64>,
}

impl Pencil {
    fn new(family: &SpeedFamily) -> Result<Self> {
        check_size(&family.base)?;
        let keep: Vec<usize> = (0..family.base.n_dof()).filter(|i| i % 3 != 0).collect();
        let rest = Section {
            mu_f_v: 0.0,
            mu_f_v2: 0.0,
            ..family.base
        };
        let (m, c0, k0) = Model::new(rest, Formulation::LINEAR).linear_matrices();
        // the fluid terms alone (EI = EA = 0, no extras): exact, no difference of large numbers
        let flow = Section {
            ei: 0.0,
            ea: 0.0,
            mu_f_v: family.mu_f_v,
            mu_f_v2: family.mu_f_v2,
            extras: crate::model::params::Extras::default(),
            ..family.base
        };
        let (_, c1, k2) = Model::new(flow, Formulation::LINEAR).linear_matrices();
        let l = cholesky(&pick(&m, &keep))?;
        Ok(Pencil {
            x0: sandwich(&l, &pick(&k0, &keep)),
            x2: sandwich(&l, &pick(&k2, &keep)),
            y0: (rest.extras.kv_ratio != 0.0 || rest.extras.external_damping != 0.0)
                .then(|| sandwich(&l, &pick(&c0, &keep))),
            y1: sandwich(&l, &pick(&c1, &keep)),
        })
    }

    /// All 4n eigenvalues (both halves of each conjugate pair) at scan speed s.
    fn eigenvalues(&self, s: f64) -> Result<Vec<c64>> {
        let s2 = s * s;
        let x = Mat::<f64>::from_fn(self.x0.nrows(), self.x0.ncols(), |i, j| {
            self.x0[(i, j)] + s2 * self.x2[(i, j)]
        });
        let y = Mat::<f64>::from_fn(self.y1.nrows(), self.y1.ncols(), |i, j| {
            s * self.y1[(i, j)] + self.y0.as_ref().map_or(0.0, |y0| y0[(i, j)])
        });
        let a = scaled_state_matrix(&x, &y);
        check_finite_matrix(&a)?;
        a.eigenvalues().map_err(|e| Error::Eigen(format!("{e:?}")))
    }
}

/// Growth of an eigenvalue: positive = unstable.
fn growth(z: c64) -> f64 {
    z.re - GROWTH_TOL * z.norm()
}

fn neutral(z: c64) -> bool {
    z.re.abs() <= NEUTRAL * z.norm()
}

/// The spectrum at one scan point, with what the step that reached it learnt.
struct Point {
    s: f64,
    lam: Vec<c64>,
    g: Vec<f64>,
    worst: usize,
    /// dg/ds of each eigenvalue over the step that reached this point (if `step_in` > 0).
    slope: Vec<f64>,
    /// dλ/ds over that step.
    dlam: Vec<c64>,
    /// Length of that step (0 at the start).
    step_in: f64,
}

impl Point {
    fn gmax(&self) -> f64 {
        self.g[self.worst]
    }
    fn unstable(&self) -> bool {
        self.gmax() > 0.0
    }
    fn nearest(&self, z: c64) -> usize {
        let mut best = (f64::INFINITY, 0);
        for (j, w) in self.lam.iter().enumerate() {
            let d = (*w - z).norm();
            if d < best.0 {
                best = (d, j);
            }
        }
        best.1
    }
}

/// Eigenvalue i of one point matched to `to[i]` of the next; `ambiguous[i]` if the
/// runner-up partner is nearly as close and differs in stability.
struct Matching {
    to: Vec<usize>,
    ambiguous: Vec<bool>,
}

/// Greedy matching of nearest pairs between the prediction λ + h dλ/ds and the next
/// spectrum (each eigenvalue's three nearest candidates, shortest distances first).
fn match_spectra(prev: &Point, next: &Point, h: f64) -> Matching {
    const K: usize = 3;
    let m = prev.lam.len();
    let pred: Vec<c64> = (0..m).map(|i| prev.lam[i] + prev.dlam[i] * h).collect();
    let mut cand: Vec<(f64, usize, usize)> = Vec::with_capacity(m * K);
    let mut top2 = vec![[(f64::INFINITY, usize::MAX); 2]; m];
    for i in 0..m {
        let mut top = [(f64::INFINITY, usize::MAX); K];
        for (j, w) in next.lam.iter().enumerate() {
            let d = (pred[i] - *w).norm();
            if d < top[K - 1].0 {
                let mut p = K - 1;
                while p > 0 && top[p - 1].0 > d {
                    top[p] = top[p - 1];
                    p -= 1;
                }
                top[p] = (d, j);
            }
        }
        top2[i] = [top[0], top[1]];
        cand.extend(
            top.iter()
                .filter(|t| t.1 != usize::MAX)
                .map(|&(d, j)| (d, i, j)),
        );
    }
    cand.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut to = vec![usize::MAX; m];
    let mut taken = vec![false; next.lam.len()];
    for (_, i, j) in cand {
        if to[i] == usize::MAX && !taken[j] {
            to[i] = j;
            taken[j] = true;
        }
    }
    for i in 0..m {
        if to[i] == usize::MAX {
            let j = (0..next.lam.len())
                .filter(|&j| !taken[j])
                .min_by(|&a, &b| {
                    (pred[i] - next.lam[a])
                        .norm()
                        .total_cmp(&(pred[i] - next.lam[b]).norm())
                })
                .expect("as many eigenvalues at both points");
            to[i] = j;
            taken[j] = true;
        }
    }
    let ambiguous = (0..m)
        .map(|i| {
            let [(d1, j1), (d2, j2)] = top2[i];
            if j2 == usize::MAX {
                return false;
            }
            let (d_to, other, d_other) = if to[i] == j1 {
                (d1, j2, d2)
            } else {
                ((pred[i] - next.lam[to[i]]).norm(), j1, d1)
            };
            d_to > 0.5 * d_other && (next.g[to[i]] > 0.0) != (next.g[other] > 0.0)
        })
        .collect();
    Matching { to, ambiguous }
}

/// Brent's method (zeroin) on [a, b] with f(a), f(b) of opposite sign (> 0 vs ≤ 0).
/// Returns the final bracket (best, other): |best − other| ≤ rtol |best| (+ round-off).
fn brent(
    mut f: impl FnMut(f64) -> Result<f64>,
    (mut a, mut fa): (f64, f64),
    (mut b, mut fb): (f64, f64),
    rtol: f64,
    atol: f64,
) -> Result<(f64, f64)> {
    let (mut c, mut fc) = (a, fa);
    let mut d = b - a;
    let mut e = d;
    for _ in 0..MAX_BRENT_ITERATIONS {
        if (fb > 0.0) == (fc > 0.0) {
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        let tol = 2.0 * f64::EPSILON * b.abs() + 0.5 * (rtol * b.abs()).max(atol);
        let xm = 0.5 * (c - b);
        if xm.abs() <= tol || fb == 0.0 {
            return Ok((b, c));
        }
        if e.abs() >= tol && fa.abs() > fb.abs() {
            let s = fb / fa;
            let (mut p, mut q);
            if a == c {
                p = 2.0 * xm * s;
                q = 1.0 - s;
            } else {
                let qq = fa / fc;
                let r = fb / fc;
                p = s * (2.0 * xm * qq * (qq - r) - (b - a) * (r - 1.0));
                q = (qq - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            } else {
                p = -p;
            }
            if 2.0 * p < (3.0 * xm * q - (tol * q).abs()).min((e * q).abs()) {
                e = d;
                d = p / q;
            } else {
                d = xm;
                e = d;
            }
        } else {
            d = xm;
            e = d;
        }
        a = b;
        fa = fb;
        b += if d.abs() > tol { d } else { tol.copysign(xm) };
        fb = f(b)?;
    }
    Err(Error::NotConverged {
        what: "crossing refinement",
        detail: format!("Brent's method took more than {MAX_BRENT_ITERATIONS} iterations near {b}"),
    })
}

struct Engine<'m, F> {
    /// Cancellation: a cancelled monitor stops the search at its next eigen-solve.
    monitor: &'m Monitor,
    /// All eigenvalues (both halves of each conjugate pair) at a scan speed.
    spectrum: F,
    solves: usize,
    /// Budget of eigen-solves ([`MAX_EIGEN_SOLVES`]).
    max_solves: usize,
    /// Absolute floor of the crossing tolerance (CROSSING_RTOL of the resolution), for
    /// crossings at speeds near zero.
    atol: f64,
}

impl<F: FnMut(f64) -> Result<Vec<c64>>> Engine<'_, F> {
    fn point(&mut self, s: f64) -> Result<Point> {
        if self.monitor.is_cancelled() {
            return Err(Error::SearchInterrupted {
                eigen_solves: self.solves,
            });
        }
        self.solves += 1;
        self.monitor.add_done(1);
        if self.solves > self.max_solves {
            return Err(Error::NotConverged {
                what: "stability search",
                detail: format!(
                    "more than {} eigen-solves (scan, rejected steps and \
                     crossing refinement); coarsen `resolution` or lower the scan limit",
                    self.max_solves
                ),
            });
        }
        let lam = (self.spectrum)(s)?;
        let g: Vec<f64> = lam.iter().map(|&z| growth(z)).collect();
        let worst = (0..g.len())
            .max_by(|&i, &j| g[i].total_cmp(&g[j]))
            .unwrap_or(0);
        let m = lam.len();
        Ok(Point {
            s,
            lam,
            g,
            worst,
            slope: vec![0.0; m],
            dlam: vec![c64::new(0.0, 0.0); m],
            step_in: 0.0,
        })
    }

    /// The eigenvalue nearest the straight line from `za` (at a) to `zb` (at b), at s.
    fn tracked(&mut self, s: f64, (a, za): (f64, c64), (b, zb): (f64, c64)) -> Result<(f64, c64)> {
        let p = self.point(s)?;
        let t = (s - a) / (b - a);
        let z = p.lam[p.nearest(za + (zb - za) * t)];
        Ok((growth(z), z))
    }

    /// The change of stability between `a` and `b` (of different stability): the root of
    /// G(s) = max_j g_j(s), to [`CROSSING_RTOL`].
    fn system_crossing(&mut self, a: (f64, f64, c64), b: (f64, f64, c64)) -> Result<Boundary> {
        let lost = a.1 <= 0.0;
        let atol = self.atol;
        let mut seen: Vec<(f64, f64, c64)> = vec![a, b];
        let (best, other) = brent(
            |s| {
                let p = self.point(s)?;
                seen.push((s, p.gmax(), p.lam[p.worst]));
                Ok(p.gmax())
            },
            (a.0, a.1),
            (b.0, b.1),
            CROSSING_RTOL,
            atol,
        )?;
        // the crossing mode: the most unstable one at the unstable end of the bracket
        let omega = [best, other]
            .iter()
            .filter_map(|&x| seen.iter().rev().find(|p| p.0 == x))
            .find(|p| p.1 > 0.0)
            .map_or(0.0, |p| p.2.im.abs());
        Ok(Boundary {
            speed: best,
            lost,
            omega,
        })
    }

    /// Roots in (a, b) of the eigenvalue tracked from `za` to `zb` whose growth changes
    /// sign between the ends.
    fn mode_root(&mut self, a: (f64, f64, c64), b: (f64, f64, c64)) -> Result<f64> {
        let (ends_a, ends_b) = ((a.0, a.2), (b.0, b.2));
        let atol = self.atol;
        let (best, _) = brent(
            |s| Ok(self.tracked(s, ends_a, ends_b)?.0),
            (a.0, a.1),
            (b.0, b.1),
            CROSSING_RTOL,
            atol,
        )?;
        Ok(best)
    }

    /// Golden-section search of the tracked eigenvalue between a and b (of the same
    /// stability) for a point of the other stability; returns it if found.
    fn touch(&mut self, a: (f64, f64, c64), b: (f64, f64, c64)) -> Result<Option<(f64, f64, c64)>> {
        let sign = if a.1 > 0.0 { -1.0 } else { 1.0 }; // maximise sign · g
        let flips = |g: f64| if sign > 0.0 { g > 0.0 } else { g <= 0.0 };
        let ends = ((a.0, a.2), (b.0, b.2));
        let r = 0.5 * (5f64.sqrt() - 1.0);
        let (mut lo, mut hi) = (a.0, b.0);
        let mut x1 = hi - r * (hi - lo);
        let mut x2 = lo + r * (hi - lo);
        let (g1, z1) = self.tracked(x1, ends.0, ends.1)?;
        if flips(g1) {
            return Ok(Some((x1, g1, z1)));
        }
        let (g2, z2) = self.tracked(x2, ends.0, ends.1)?;
        if flips(g2) {
            return Ok(Some((x2, g2, z2)));
        }
        let (mut f1, mut f2) = (sign * g1, sign * g2);
        for _ in 0..TOUCH_ITERATIONS {
            let x = if f1 > f2 {
                hi = x2;
                x2 = x1;
                f2 = f1;
                x1 = hi - r * (hi - lo);
                x1
            } else {
                lo = x1;
                x1 = x2;
                f1 = f2;
                x2 = lo + r * (hi - lo);
                x2
            };
            let (g, z) = self.tracked(x, ends.0, ends.1)?;
            if flips(g) {
                return Ok(Some((x, g, z)));
            }
            if x == x1 {
                f1 = sign * g;
            } else {
                f2 = sign * g;
            }
        }
        Ok(None)
    }

    /// Every change of stability in (prev.s, next.s].
    fn interval(
        &mut self,
        prev: &Point,
        next: &Point,
        mt: &Matching,
        h_min: f64,
    ) -> Result<Vec<Boundary>> {
        let h = next.s - prev.s;
        let mut signs = vec![];
        let mut touches = vec![];
        for (i, &j) in mt.to.iter().enumerate() {
            let (ga, gb) = (prev.g[i], next.g[j]);
            let (za, zb) = (prev.lam[i], next.lam[j]);
            if (ga > 0.0) != (gb > 0.0) {
                // one of each conjugate pair
                if za.im > 0.0 || (za.im == 0.0 && zb.im >= 0.0) {
                    signs.push(((prev.s, ga, za), (next.s, gb, zb)));
                }
                continue;
            }
            if prev.step_in == 0.0 || za.im < 0.0 || (neutral(za) && neutral(zb)) {
                continue;
            }
            // quadratic through the last three values: does it turn back towards zero here?
            let (h1, s1, s2) = (prev.step_in, prev.slope[i], (gb - ga) / h);
            let gamma = (s2 - s1) / (h1 + h);
            if gamma == 0.0 {
                continue;
            }
            let beta = s2 - gamma * h;
            let t = -beta / (2.0 * gamma);
            if !(t > 0.0 && t < h) {
                continue;
            }
            let q = ga + beta * t + gamma * t * t;
            let near = ga.abs().min(gb.abs());
            if (q > 0.0) != (ga > 0.0) || (q.abs() < 0.5 * near && h <= h_min * (1.0 + 1e-9)) {
                touches.push(((prev.s, ga, za), (next.s, gb, zb)));
            }
        }
        let a = (prev.s, prev.gmax(), prev.lam[prev.worst]);
        let b = (next.s, next.gmax(), next.lam[next.worst]);
        if touches.is_empty() && signs.len() <= 1 {
            return if prev.unstable() != next.unstable() {
                Ok(vec![self.system_crossing(a, b)?])
            } else {
                Ok(vec![])
            };
        }
        // several events: separate them by the tracked eigenvalues' roots, then find each
        // change of the system's stability between neighbouring separating points
        let mut marks: Vec<f64> = vec![];
        let mut split: Vec<(f64, f64, c64)> = vec![a, b];
        for &(ea, eb) in &signs {
            marks.push(self.mode_root(ea, eb)?);
        }
        for &(ea, eb) in &touches {
            if let Some(f) = self.touch(ea, eb)? {
                let zf = f.2;
                marks.push(self.mode_root(ea, (f.0, f.1, zf))?);
                marks.push(self.mode_root((f.0, f.1, zf), eb)?);
            }
        }
        marks.sort_by(f64::total_cmp);
        marks.dedup_by(|x, y| (*x - *y).abs() <= 4.0 * CROSSING_RTOL * x.abs().max(y.abs()));
        for w in marks.windows(2) {
            let p = self.point(0.5 * (w[0] + w[1]))?;
            split.push((p.s, p.gmax(), p.lam[p.worst]));
        }
        split.sort_by(|x, y| x.0.total_cmp(&y.0));
        let mut out = vec![];
        for w in split.windows(2) {
            if (w[0].1 > 0.0) != (w[1].1 > 0.0) {
                out.push(self.system_crossing(w[0], w[1])?);
            }
        }
        Ok(out)
    }
}

/// Step sizes in scan units from the options, after checking them.
fn steps(u_per_speed: f64, limit: f64, search: &Search) -> Result<(f64, f64)> {
    check_positive("resolution", search.resolution)?;
    if let Some(n) = search.n_scan {
        if !(2..=MAX_SCAN_STEPS).contains(&n) {
            return Err(Error::invalid(
                "n_scan",
                n,
                format!("an integer in [2, {MAX_SCAN_STEPS}] (or None)"),
            ));
        }
    }
    let h_res = search.resolution / u_per_speed;
    let mut h_max = (COARSE_STEPS * h_res).min(limit);
    if let Some(n) = search.n_scan {
        h_max = h_max.min(limit / n as f64);
    }
    let h_min = h_res.min(h_max);
    if limit / h_min > MAX_SCAN_STEPS as f64 {
        let u_max = limit * u_per_speed;
        return Err(Error::invalid(
            "resolution",
            search.resolution,
            format!(
                "a resolution >= {:.3e} for this search: at most {MAX_SCAN_STEPS} steps of Δu \
                 over u in (0, {u_max:.6e}]; raise `resolution` or lower the scan limit",
                u_max / MAX_SCAN_STEPS as f64
            ),
        ));
    }
    Ok((h_min, h_max))
}

/// The stability search (module docs): every change of stability in (0, `limit`], or only
/// up to the first loss. `limit_name` names the limit in errors (`v_max`, `u_max`).
pub fn scan(
    family: &SpeedFamily,
    limit: f64,
    limit_name: &'static str,
    search: &Search,
    first_loss_only: bool,
    monitor: &Monitor,
) -> Result<Scan> {
    check_positive(limit_name, limit)?;
    let n = family.base.n_elements;
    match search.method.resolve(n, first_loss_only) {
        Method::Dense => scan_dense(family, limit, search, first_loss_only, monitor),
        _ => match scan_band(family, limit, search, first_loss_only, monitor) {
            Err(e)
                if search.method == Method::Auto && n <= MAX_EIGEN_ELEMENTS && band_failed(&e) =>
            {
                scan_dense(family, limit, search, first_loss_only, monitor)
            }
            r => r,
        },
    }
}

/// A failure of the band path itself (not of the input, the budget or a cancellation).
fn band_failed(e: &Error) -> bool {
    matches!(
        e,
        Error::Eigen(_)
            | Error::NotConverged {
                what: "band stability search",
                ..
            }
    )
}

fn scan_dense(
    family: &SpeedFamily,
    limit: f64,
    search: &Search,
    first_loss_only: bool,
    monitor: &Monitor,
) -> Result<Scan> {
    let pencil = Pencil::new(family)?;
    if family.mu_f_v == 0.0 && family.mu_f_v2 == 0.0 {
        // no flow terms (an empty pipe): the spectrum does not depend on the speed
        check_positive("resolution", search.resolution)?;
        return Ok(constant_spectrum(pencil.eigenvalues(0.0)?, Method::Dense));
    }
    let (h_min, h_max) = steps(family.u_per_speed, limit, search)?;
    let mut sc = scan_spectrum(
        |s| pencil.eigenvalues(s),
        limit,
        (h_min, h_max),
        first_loss_only,
        MAX_EIGEN_SOLVES,
        monitor,
    )?;
    sc.method = Method::Dense;
    Ok(sc)
}

/// The outcome of a search whose spectrum `lam` does not depend on the speed.
fn constant_spectrum(lam: Vec<c64>, method: Method) -> Scan {
    let at_rest = lam
        .into_iter()
        .max_by(|a, b| growth(*a).total_cmp(&growth(*b)))
        .unwrap_or_default();
    Scan {
        boundaries: vec![],
        unstable_at_rest: growth(at_rest) > 0.0,
        eigen_solves: 1,
        steps: 0,
        at_rest,
        method,
    }
}

/// The search on the band path: the same engine on the tracked set ([`track`]), over
/// segments of the speed range whose ends double (..., limit/4, limit/2, limit), each with
/// a set sized for its own top speed (the set's bound grows as s², [`track`]); a segment
/// is restarted with a larger set when a refresh finds the set too small.
fn scan_band(
    family: &SpeedFamily,
    limit: f64,
    search: &Search,
    first_loss_only: bool,
    monitor: &Monitor,
) -> Result<Scan> {
    let base = &family.base;
    check_band_size(base.n_elements, 1)?;
    let empty = family.mu_f_v == 0.0 && family.mu_f_v2 == 0.0;
    if empty {
        check_positive("resolution", search.resolution)?;
        let mut tracker = track::Tracker::new(base, 0.0, 0.0, 0.0, limit);
        tracker.size_for(0.0, MAX_BAND_MODES)?;
        let lam = tracker.spectrum(0.0)?;
        return Ok(constant_spectrum(lam, Method::Band));
    }
    let (h_min, h_max) = steps(family.u_per_speed, limit, search)?;
    // segment ends: halve from the limit while the flow still sets the bound
    let mut ends = vec![limit];
    loop {
        let e = 0.5 * ends[ends.len() - 1];
        let t = track::Tracker::new(base, family.mu_f_v, family.mu_f_v2, e, 1.0);
        if e < 10.0 * h_max || !t.flow_sets_bound() || ends.len() >= SEGMENTS {
            break;
        }
        ends.push(e);
    }
    ends.reverse();
    let mut total: Option<Scan> = None;
    let mut start = 0.0;
    for &end in &ends {
        let mut tracker = track::Tracker::new(
            base,
            family.mu_f_v,
            family.mu_f_v2,
            end,
            REFRESH_SPAN * h_min,
        );
        tracker.size_for(end, MAX_BAND_MODES)?;
        let sc = loop {
            check_band_size(base.n_elements, tracker.k())?;
            let r = scan_from(
                |s| tracker.spectrum(s),
                (start, end),
                (h_min, h_max),
                first_loss_only,
                MAX_EIGEN_SOLVES,
                monitor,
            );
            if tracker.take_enlarge(MAX_BAND_MODES)? {
                continue;
            }
            break r?;
        };
        let done = first_loss_only && (sc.unstable_at_rest || sc.boundaries.iter().any(|b| b.lost));
        total = Some(match total {
            None => sc,
            Some(mut t) => {
                t.boundaries.extend(sc.boundaries);
                t.eigen_solves += sc.eigen_solves;
                t.steps += sc.steps;
                t
            }
        });
        if done {
            break;
        }
        start = end;
    }
    let mut sc = total.expect("at least one segment");
    sc.method = Method::Band;
    Ok(sc)
}

/// The search on any spectrum λ(s) (all eigenvalues of a real matrix, both halves of each
/// conjugate pair), with steps between `h_min` and `h_max`.
fn scan_spectrum(
    spectrum: impl FnMut(f64) -> Result<Vec<c64>>,
    limit: f64,
    (h_min, h_max): (f64, f64),
    first_loss_only: bool,
    max_solves: usize,
    monitor: &Monitor,
) -> Result<Scan> {
    scan_from(
        spectrum,
        (0.0, limit),
        (h_min, h_max),
        first_loss_only,
        max_solves,
        monitor,
    )
}

/// [`scan_spectrum`] over (start, limit]: the changes of stability after `start`
/// (`unstable_at_rest` and `at_rest` then describe the point `start`).
fn scan_from(
    spectrum: impl FnMut(f64) -> Result<Vec<c64>>,
    (start, limit): (f64, f64),
    (h_min, h_max): (f64, f64),
    first_loss_only: bool,
    max_solves: usize,
    monitor: &Monitor,
) -> Result<Scan> {
    let mut eng = Engine {
        monitor,
        spectrum,
        solves: 0,
        max_solves,
        atol: CROSSING_RTOL * h_min,
    };
    let p0 = eng.point(start)?;
    let mut out = Scan {
        boundaries: vec![],
        unstable_at_rest: p0.unstable(),
        eigen_solves: 0,
        steps: 0,
        at_rest: p0.lam.get(p0.worst).copied().unwrap_or_default(),
        method: Method::Auto,
    };
    if first_loss_only && out.unstable_at_rest && start == 0.0 {
        out.eigen_solves = eng.solves;
        return Ok(out);
    }
    let mut prev = p0;
    let mut h = h_min;
    while prev.s < limit {
        let mut s_next = prev.s + h;
        if s_next > limit - 0.25 * h_min {
            s_next = limit;
        }
        let hh = s_next - prev.s;
        let mut next = eng.point(s_next)?;
        let mt = match_spectra(&prev, &next, hh);
        let coarse = hh > h_min * (1.0 + 1e-9);
        let mut reject = false;
        let mut h_new = (2.0 * hh).min(h_max);
        for (i, &j) in mt.to.iter().enumerate() {
            let (ga, gb) = (prev.g[i], next.g[j]);
            next.slope[j] = (gb - ga) / hh;
            next.dlam[j] = (next.lam[j] - prev.lam[i]) / hh;
            if mt.ambiguous[i] {
                reject = true;
            }
            if neutral(prev.lam[i]) && neutral(next.lam[j]) {
                continue;
            }
            let dist = gb.abs();
            let slope = next.slope[j];
            if slope * gb < 0.0 {
                h_new = h_new.min(STEP_FRACTION * dist / slope.abs());
            }
            if prev.step_in > 0.0 {
                let e = (gb - (ga + hh * prev.slope[i])).abs();
                if (ga > 0.0) == (gb > 0.0) && e > ga.abs().min(dist) {
                    reject = true;
                }
                if e > 0.0 {
                    h_new = h_new.min(hh * (STEP_FRACTION * dist / e).sqrt());
                }
            }
        }
        if coarse && reject {
            h = (0.5 * hh).max(h_min);
            continue;
        }
        next.step_in = hh;
        out.steps += 1;
        let found = eng.interval(&prev, &next, &mt, h_min)?;
        out.boundaries.extend(found);
        if first_loss_only && out.boundaries.iter().any(|b| b.lost) {
            break;
        }
        h = h_new.max(h_min);
        prev = next;
    }
    if first_loss_only {
        if let Some(k) = out.boundaries.iter().position(|b| b.lost) {
            out.boundaries.truncate(k + 1);
            out.boundaries.drain(..k);
        }
    }
    out.eigen_solves = eng.solves;
    Ok(out)
}

/// Smallest speed in (0, `limit`] where a bending mode loses stability (module docs for
/// the search, its resolution and tolerances); speed 0 if the pipe is unstable at rest.
/// `what` names the scanned variable in the error when there is none.
pub fn critical_speed(
    family: &SpeedFamily,
    limit: f64,
    limit_name: &'static str,
    what: &'static str,
    search: &Search,
    monitor: &Monitor,
) -> Result<Boundary> {
    let sc = scan(family, limit, limit_name, search, true, monitor)?;
    if sc.unstable_at_rest {
        return Ok(Boundary {
            speed: 0.0,
            lost: true,
            omega: sc.at_rest.im.abs(),
        });
    }
    sc.boundaries
        .into_iter()
        .find(|b| b.lost)
        .ok_or(Error::NoInstability {
            name: limit_name,
            what,
            limit,
        })
}

/// Every speed in (0, `limit`] where stability is lost or regained (module docs).
pub fn stability_boundaries(
    family: &SpeedFamily,
    limit: f64,
    limit_name: &'static str,
    search: &Search,
    monitor: &Monitor,
) -> Result<Vec<Boundary>> {
    Ok(scan(family, limit, limit_name, search, false, monitor)?.boundaries)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::params::Pipe;
    use crate::monitor::Monitor;

    fn dimensionless(beta: f64, n: usize) -> SpeedFamily {
        SpeedFamily::dimensionless(beta, n).unwrap()
    }

    #[test]
    fn euler_bernoulli_frequencies_at_rest() {
        let p = Pipe::lin_tsai_1997();
        let lam = bending_eigenvalues(&p.section(0.0)).unwrap();
        let scale = (p.ei() / (p.mu_p() + p.mu_f())).sqrt() / p.length.powi(2);
        for (z, bl) in lam.iter().zip([1.875_104_07, 4.694_091_13, 7.854_757_44]) {
            let exact = bl * bl * scale;
            assert!((z.im / exact - 1.0).abs() < 1e-3, "{} vs {exact}", z.im);
            assert!(z.re.abs() < 1e-9 * z.norm());
        }
    }

    #[test]
    fn pencil_matches_the_assembled_section() {
        // s C₁ and K₀ + s² K₂ reproduce the matrices assembled at that speed
        let p = Pipe::lin_tsai_1997();
        let fam = SpeedFamily::pipe(&p);
        let mut a = Pencil::new(&fam).unwrap().eigenvalues(22.0).unwrap();
        a.retain(|z| z.im >= 0.0);
        a.sort_by(sort_key);
        let b = bending_eigenvalues(&p.section(22.0)).unwrap();
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(&b) {
            assert!((*x - *y).norm() <= 1e-9 * y.norm(), "{x} vs {y}");
        }
    }

    #[test]
    fn free_end_terms_matter() {
        // Without the free-end outflow terms the paper's pipe would be unstable at a few
        // m/s; with them it is stable up to ≈ 21.6 m/s (exact I).
        let fam = SpeedFamily::pipe(&Pipe::lin_tsai_1997());
        let sc = scan(
            &fam,
            100.0,
            "v_max",
            &Search::default(),
            true,
            &Monitor::new(),
        )
        .unwrap();
        let b = sc.boundaries[0];
        assert!(b.lost && b.speed > 15.0 && b.speed < 30.0, "{b:?}");
        assert!(sc.eigen_solves < 300, "{sc:?}");
    }

    #[test]
    fn beck_column() {
        // β = 0, u² = P L²/EI: Beck's follower-load column, P_cr L²/EI = 20.05 (u = 4.478).
        let b = critical_speed(
            &dimensionless(0.0, 20),
            10.0,
            "u_max",
            "u",
            &Search::default(),
            &Monitor::new(),
        )
        .unwrap();
        assert!((b.speed - 4.478).abs() < 2e-3, "{}", b.speed);
    }

    #[test]
    fn crossing_refined_to_relative_tolerance() {
        let fam = SpeedFamily::pipe(&Pipe::lin_tsai_1997());
        let b = critical_speed(
            &fam,
            100.0,
            "v_max",
            "flow_speed",
            &Search::default(),
            &Monitor::new(),
        )
        .unwrap();
        let pen = Pencil::new(&fam).unwrap();
        let gmax = |s: f64| {
            pen.eigenvalues(s)
                .unwrap()
                .into_iter()
                .map(growth)
                .fold(f64::NEG_INFINITY, f64::max)
        };
        assert!(gmax(b.speed * (1.0 - 2e-9)) <= 0.0);
        assert!(gmax(b.speed * (1.0 + 2e-9)) > 0.0);
    }

    #[test]
    fn first_loss_in_a_narrow_window() {
        // β = 0.695: the continuum loses stability at u = 11.118, regains it at 11.252 and
        // loses it again at 12.730 (Gregory & Païdoussis); a 40-point scan reported 12.73.
        let fam = dimensionless(0.695, 20);
        let b = critical_speed(
            &fam,
            20.0,
            "u_max",
            "u",
            &Search::default(),
            &Monitor::new(),
        )
        .unwrap();
        assert!(b.speed > 11.0 && b.speed < 11.3, "{b:?}");
        let all =
            stability_boundaries(&fam, 14.0, "u_max", &Search::default(), &Monitor::new()).unwrap();
        let kinds: Vec<bool> = all.iter().map(|b| b.lost).collect();
        assert_eq!(kinds, [true, false, true], "{all:?}");
        assert!((all[2].speed - 12.73).abs() < 0.05, "{all:?}");
    }

    /// Conjugate pairs re ± i im, as a real matrix's spectrum.
    fn pairs(modes: &[(f64, f64)]) -> Vec<c64> {
        modes
            .iter()
            .flat_map(|&(re, im)| [c64::new(re, im), c64::new(re, -im)])
            .collect()
    }

    fn speeds(sc: &Scan) -> Vec<(f64, bool)> {
        sc.boundaries.iter().map(|b| (b.speed, b.lost)).collect()
    }

    #[test]
    fn two_modes_crossing_between_scan_points() {
        // mode A (ω = 10) is unstable on (0.9, 2.5); mode B (ω = 20) loses stability at
        // 2.55: with unit steps both changes fall between the scan points 2 and 3, where
        // the system is unstable at both ends; matching the eigenvalues finds the gap
        let spec = |s: f64| {
            Ok(pairs(&[
                (0.3 * (s - 0.9) * (2.5 - s), 10.0),
                (s - 2.55, 20.0),
                (-1.0, 5.0),
            ]))
        };
        let sc = scan_spectrum(
            spec,
            4.0,
            (1.0, 1.0),
            false,
            MAX_EIGEN_SOLVES,
            &Monitor::new(),
        )
        .unwrap();
        let got = speeds(&sc);
        assert_eq!(got.len(), 3, "{got:?}");
        for (&(s, lost), (s_ref, lost_ref)) in
            got.iter().zip([(0.9, true), (2.5, false), (2.55, true)])
        {
            assert_eq!(lost, lost_ref);
            // the root of Re λ − 1e-9 |λ|: ~2e-8 beyond that of Re λ here
            assert!((s - s_ref).abs() <= 1e-7, "{s} vs {s_ref}");
        }
        assert_eq!(sc.boundaries[1].omega, 10.0);
        assert_eq!(sc.boundaries[2].omega, 20.0);
    }

    #[test]
    fn window_narrower_than_the_step() {
        // one mode unstable on (1.4, 1.6), between the scan points 1 and 2: the quadratic
        // through the last three values turns back above zero, a golden-section search
        // finds the window
        let spec = |s: f64| Ok(pairs(&[(0.01 - (s - 1.5).powi(2), 3.0), (-0.5, 7.0)]));
        let sc = scan_spectrum(
            spec,
            3.0,
            (1.0, 1.0),
            false,
            MAX_EIGEN_SOLVES,
            &Monitor::new(),
        )
        .unwrap();
        let got = speeds(&sc);
        assert_eq!(got.len(), 2, "{got:?}");
        assert!((got[0].0 - 1.4).abs() < 1e-7 && got[0].1, "{got:?}");
        assert!((got[1].0 - 1.6).abs() < 1e-7 && !got[1].1, "{got:?}");
    }

    #[test]
    fn beta_0_65_lost_regained_lost() {
        // Gregory & Païdoussis: lost at u = 10.405, regained at 12.099, lost at 12.232 (a
        // dip of one mode's real part to -0.024 only)
        let all = stability_boundaries(
            &dimensionless(0.65, 20),
            14.0,
            "u_max",
            &Search::default(),
            &Monitor::new(),
        )
        .unwrap();
        let kinds: Vec<bool> = all.iter().map(|b| b.lost).collect();
        assert_eq!(kinds, [true, false, true], "{all:?}");
        for (b, u) in all.iter().zip([10.405, 12.099, 12.232]) {
            assert!((b.speed - u).abs() < 0.01 * u, "{all:?}");
        }
    }

    #[test]
    fn band_search_finds_the_dense_boundaries() {
        // β = 0.65 (lost, regained within Δu = 0.13, lost): the tracked set gives the
        // dense crossings to the pencil's conditioning
        for n in [20, 30] {
            let fam = dimensionless(0.65, n);
            let run = |method| {
                let s = Search {
                    method,
                    ..Search::default()
                };
                scan(&fam, 14.0, "u_max", &s, false, &Monitor::new()).unwrap()
            };
            let (d, b) = (run(Method::Dense), run(Method::Band));
            assert_eq!((d.method, b.method), (Method::Dense, Method::Band));
            assert_eq!(speeds(&d).len(), 3, "{d:?}");
            assert_eq!(d.boundaries.len(), b.boundaries.len(), "{b:?}");
            for (x, y) in d.boundaries.iter().zip(&b.boundaries) {
                assert_eq!(x.lost, y.lost);
                assert!(
                    (x.speed - y.speed).abs() <= 1e-7 * x.speed,
                    "{x:?} vs {y:?}"
                );
            }
        }
        assert!(matches!(
            Method::parse("qr"),
            Err(Error::InvalidParameter { name: "method", .. })
        ));
        assert_eq!(
            Method::Auto.resolve(AUTO_DENSE_ELEMENTS, true),
            Method::Dense
        );
        assert_eq!(
            Method::Auto.resolve(AUTO_DENSE_ELEMENTS + 1, true),
            Method::Band
        );
        assert_eq!(
            Method::Auto.resolve(AUTO_DENSE_BOUNDARIES, false),
            Method::Dense
        );
        assert_eq!(
            Method::Auto.resolve(AUTO_DENSE_BOUNDARIES + 1, false),
            Method::Band
        );
    }

    #[test]
    fn eigen_solve_budget_is_a_clear_error() {
        let spec = |s: f64| Ok(pairs(&[(-0.1 - s, 3.0)]));
        match scan_spectrum(spec, 1.0, (1e-3, 1e-3), false, 100, &Monitor::new()) {
            Err(Error::NotConverged { what, detail }) => {
                assert_eq!(what, "stability search");
                assert!(detail.contains("100 eigen-solves"), "{detail}");
            }
            e => panic!("{e:?}"),
        }
    }

    #[test]
    fn huge_modulus_ends_promptly() {
        // the bisection's absolute 1e-6 m/s never ended beyond ~8.6e9 m/s; v_cr ∝ √E
        let p = Pipe::lin_tsai_1997();
        let big = Pipe {
            youngs_modulus: 1e27,
            ..p.clone()
        };
        let v0 = critical_speed(
            &SpeedFamily::pipe(&p),
            100.0,
            "v_max",
            "v",
            &Search::default(),
            &Monitor::new(),
        )
        .unwrap();
        let sc = scan(
            &SpeedFamily::pipe(&big),
            1e12,
            "v_max",
            &Search::default(),
            true,
            &Monitor::new(),
        )
        .unwrap();
        let ratio = sc.boundaries[0].speed / v0.speed / (1e27 / p.youngs_modulus).sqrt();
        assert!((ratio - 1.0).abs() < 1e-6, "{ratio}");
        assert!(sc.eigen_solves < 300, "{sc:?}");
    }

    #[test]
    fn too_fine_requests_are_refused() {
        let fam = dimensionless(0.3, 10);
        let fine = Search {
            resolution: 1e-9,
            n_scan: None,
            ..Search::default()
        };
        match scan(&fam, 20.0, "u_max", &fine, false, &Monitor::new()) {
            Err(Error::InvalidParameter { name, .. }) => assert_eq!(name, "resolution"),
            e => panic!("{e:?}"),
        }
        for n in [0, 1, MAX_SCAN_STEPS + 1] {
            let s = Search {
                resolution: 0.01,
                n_scan: Some(n),
                ..Search::default()
            };
            match scan(&fam, 20.0, "u_max", &s, false, &Monitor::new()) {
                Err(Error::InvalidParameter { name, .. }) => assert_eq!(name, "n_scan"),
                e => panic!("{e:?}"),
            }
        }
        for r in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let s = Search {
                resolution: r,
                n_scan: None,
                ..Search::default()
            };
            assert!(matches!(
                scan(&fam, 20.0, "u_max", &s, false, &Monitor::new()),
                Err(Error::InvalidParameter {
                    name: "resolution",
                    ..
                })
            ));
        }
    }

    #[test]
    fn empty_pipe_never_loses_stability() {
        let p = Pipe {
            fluid_density: 0.0,
            ..Pipe::lin_tsai_1997()
        };
        let fam = SpeedFamily::pipe(&p);
        assert!(matches!(
            critical_speed(
                &fam,
                100.0,
                "v_max",
                "flow_speed",
                &Search::default(),
                &Monitor::new()
            ),
            Err(Error::NoInstability { .. })
        ));
        assert!(
            stability_boundaries(&fam, 100.0, "v_max", &Search::default(), &Monitor::new())
                .unwrap()
                .is_empty()
        );
    }
}
