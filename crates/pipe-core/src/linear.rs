//! Linear stability of the straight pipe: $M\ddot D + C\dot D + KD = 0$ with the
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
//! their modes are exactly neutral, so the stability scans work on the bending DOFs
//! (w, θ) alone; a bending mode is unstable when Re λ > 1e-9 |λ|.

use crate::assembly::{Formulation, Model};
use crate::error::{check_positive, Error, Result};
use crate::params::Section;
use faer::{c64, Mat};

/// Largest mesh for the dense eigen-analyses (a 6n × 6n state matrix: 400 elements is
/// 2400², about 46 MB and a few seconds; beyond that the memory grows as n²).
pub const MAX_EIGEN_ELEMENTS: usize = 400;

fn check_size(section: &Section) -> Result<()> {
    if section.n_elements > MAX_EIGEN_ELEMENTS {
        return Err(Error::invalid(
            "n_elements",
            section.n_elements,
            format!("at most {MAX_EIGEN_ELEMENTS} elements for a (dense) eigen-analysis"),
        ));
    }
    Ok(())
}

/// Relative growth-rate threshold: unstable when Re λ > `GROWTH_TOL` · |λ|.
pub const GROWTH_TOL: f64 = 1e-9;
/// Number of scan points before bisection in [`critical_speed`].
pub const SCAN_POINTS: usize = 40;
/// Bisection tolerance on the speed (same units as the scan variable).
pub const BISECTION_TOL: f64 = 1e-6;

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

/// Well-scaled first-order form. With M = LLᵀ and q = LᵀD the problem becomes
/// q̈ + L⁻¹CL⁻ᵀ q̇ + L⁻¹KL⁻ᵀ q = 0; with z = (σq, q̇), σ = √max|X_ii|, its state matrix
/// has entries of order ω_max rather than ω_max², so that round-off on the slow modes
/// stays far below [`GROWTH_TOL`]. Returns the matrix and Lᵀ's inverse action data (L, σ).
fn state_matrix(m: &Mat<f64>, c: &Mat<f64>, k: &Mat<f64>) -> Result<(Mat<f64>, Mat<f64>, f64)> {
    let n = m.nrows();
    let llt = m
        .llt(faer::Side::Lower)
        .map_err(|e| Error::Eigen(format!("mass matrix not positive definite: {e:?}")))?;
    let l = llt.L().to_owned();
    let sandwich = |x: &Mat<f64>| {
        let mut y = x.clone();
        l.solve_lower_triangular_in_place(&mut y);
        let mut z = y.transpose().to_owned();
        l.solve_lower_triangular_in_place(&mut z);
        z.transpose().to_owned()
    };
    let x = sandwich(k);
    let yc = sandwich(c);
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
            a[(n + i, n + j)] = -yc[(i, j)];
        }
    }
    Ok((a, l, sigma))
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
    let model = Model::new(*section, Formulation::Paper);
    let (m, c, k) = model.linear_matrices();
    let (a, l, _) = state_matrix(&m, &c, &k)?;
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

/// Eigenvalues (Im λ ≥ 0) of the DOFs selected by `keep`.
fn block_eigenvalues(section: &Section, keep: impl Fn(usize) -> bool) -> Result<Vec<c64>> {
    check_size(section)?;
    let model = Model::new(*section, Formulation::Paper);
    let (m, c, k) = model.linear_matrices();
    let keep: Vec<usize> = (0..section.n_dof()).filter(|&i| keep(i)).collect();
    let nb = keep.len();
    let pick = |x: &Mat<f64>| Mat::<f64>::from_fn(nb, nb, |i, j| x[(keep[i], keep[j])]);
    let (a, _, _) = state_matrix(&pick(&m), &pick(&c), &pick(&k))?;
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

/// The most unstable bending mode: (Re λ − GROWTH_TOL |λ|, λ). Positive first entry = unstable.
fn worst_mode(section: &Section) -> Result<(f64, c64)> {
    let lam = bending_eigenvalues(section)?;
    let mut best = (f64::NEG_INFINITY, c64::new(0.0, 0.0));
    for z in lam {
        let g = z.re - GROWTH_TOL * z.norm();
        if g > best.0 {
            best = (g, z);
        }
    }
    Ok(best)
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

fn bisect(
    f: &impl Fn(f64) -> Result<Section>,
    mut lo: f64,
    mut hi: f64,
    lo_unstable: bool,
) -> Result<Boundary> {
    while hi - lo > BISECTION_TOL {
        let mid = 0.5 * (lo + hi);
        let unstable = worst_mode(&f(mid)?)?.0 > 0.0;
        if unstable == lo_unstable {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    // the crossing mode: the worst mode on the unstable side
    let side = if lo_unstable { lo } else { hi };
    let (_, z) = worst_mode(&f(side)?)?;
    Ok(Boundary {
        speed: 0.5 * (lo + hi),
        lost: !lo_unstable,
        omega: z.im.abs(),
    })
}

/// Smallest speed in (0, `limit`] where a bending mode loses stability: [`SCAN_POINTS`]
/// evenly spaced eigen-solves, then bisection to [`BISECTION_TOL`].
/// `f` maps the speed to a section (m/s for a pipe, u for the dimensionless form).
pub fn critical_speed(
    f: impl Fn(f64) -> Result<Section>,
    limit: f64,
    name: &'static str,
    what: &'static str,
) -> Result<Boundary> {
    check_positive(name, limit)?;
    let mut prev = 0.0;
    let mut prev_unstable = worst_mode(&f(0.0)?)?.0 > 0.0;
    if prev_unstable {
        return Ok(Boundary {
            speed: 0.0,
            lost: true,
            omega: worst_mode(&f(0.0)?)?.1.im,
        });
    }
    for k in 1..=SCAN_POINTS {
        let v = limit * k as f64 / SCAN_POINTS as f64;
        let unstable = worst_mode(&f(v)?)?.0 > 0.0;
        if unstable && !prev_unstable {
            return bisect(&f, prev, v, false);
        }
        prev = v;
        prev_unstable = unstable;
    }
    Err(Error::NoInstability { name, what, limit })
}

/// Every speed in (0, `limit`] where stability is lost or regained, from `n_scan`
/// evenly spaced eigen-solves refined by bisection.
pub fn stability_boundaries(
    f: impl Fn(f64) -> Result<Section>,
    limit: f64,
    n_scan: usize,
    name: &'static str,
) -> Result<Vec<Boundary>> {
    check_positive(name, limit)?;
    if n_scan < 2 {
        return Err(Error::invalid("n_scan", n_scan, "an integer >= 2"));
    }
    let mut out = vec![];
    let mut prev = 0.0;
    let mut prev_unstable = worst_mode(&f(0.0)?)?.0 > 0.0;
    for k in 1..=n_scan {
        let v = limit * k as f64 / n_scan as f64;
        let unstable = worst_mode(&f(v)?)?.0 > 0.0;
        if unstable != prev_unstable {
            out.push(bisect(&f, prev, v, prev_unstable)?);
        }
        prev = v;
        prev_unstable = unstable;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Pipe;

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
    fn free_end_terms_matter() {
        eprintln!(
            "vcr={:?}",
            critical_speed(
                |v| Ok(Pipe::lin_tsai_1997().section(v)),
                100.0,
                "v_max",
                "flow_speed"
            )
        );
        // Without the free-end outflow terms the paper's pipe would be unstable at a few
        // m/s; with them it is stable up to ≈ 21.6 m/s (exact I).
        let p = Pipe::lin_tsai_1997();
        let b = critical_speed(|v| Ok(p.section(v)), 100.0, "v_max", "flow_speed").unwrap();
        assert!(b.speed > 15.0 && b.speed < 30.0, "{}", b.speed);
    }

    #[test]
    fn beck_column() {
        // β = 0, u² = P L²/EI: Beck's follower-load column, P_cr L²/EI = 20.05 (u = 4.478).
        let b = critical_speed(|u| Section::dimensionless(u, 0.0, 20), 10.0, "u_max", "u").unwrap();
        assert!((b.speed - 4.478).abs() < 2e-3, "{}", b.speed);
    }
}
