//! The few slowest eigenvalues of the band pencil P(λ) = λ²M + λC + K
//! ([`crate::linear::pencil::Quadratic`]) at O(n) per iteration: shift-invert Arnoldi on
//! the linearisation, then Newton on each eigenpair.
//!
//! # Shift-invert Arnoldi
//!
//! With z = (x, λx/ω) (ω a typical slow frequency, so both halves have the same size) the
//! pencil is the first-order problem A z = λ B z, A = [0 ωI; −K −ωC]/…, and the operator
//! ```text
//! T = (A − σB)⁻¹ B :   y₁ = −P(σ)⁻¹ (ω M v₂ + (C + σM) v₁),   y₂ = (v₁ + σ y₁)/ω
//! ```
//! has the eigenvalues θ = 1/(λ − σ): those nearest the shift σ dominate. One application
//! is one band solve with the complex band LU of P(σ) ([`crate::linear::band`]), factorised
//! once. Arnoldi with classical Gram–Schmidt and one re-orthogonalisation (CGS2) builds
//! T V_m = V_m H_m + h e_mᵀ; the Ritz values of H_m (faer's dense eigensolver, m ≤ a few
//! tens) give λ ≈ σ + 1/θ, with the residual |h| |y_m|. The space grows until the wanted
//! Ritz pairs have a relative residual ≤ [`RITZ_TOL`]. At a real shift (σ = 0, the usual
//! case) T is real, and with the real start vector every Krylov vector is real: the basis
//! and H_m are then kept real (a quarter of the complex work in CGS2, a real Hessenberg
//! eigen-solve), and only the wanted Ritz vectors are formed.
//!
//! # Newton
//!
//! Each Ritz pair (λ₀, x₀) is then refined by Newton's method on
//! ```text
//! P(λ) x = 0,   cᴴx = 1      (c = x₀ / ‖x₀‖²):
//! u = P(λ)⁻¹ P'(λ) x,   λ ← λ − 1/(cᴴu),   x ← u/(cᴴu)
//! ```
//! (P'(λ) = 2λM + C), one band factorisation and one solve per step, quadratically
//! convergent at a simple eigenvalue, to |Δλ| ≤ [`NEWTON_TOL`] |λ| (plus one more step).
//! The same iteration corrects the tracked eigenpairs of the stability continuation.
//!
//! Because a factorisation costs about twice a solve, the first Newton step at the start
//! λ₀ is followed by *residual inverse iteration* with that one factorisation (Neumaier
//! 1985, *SIAM J. Numer. Anal.* 22, 914): λ ← the root nearest λ of cᴴP(λ)x = 0, then
//! x ← x − P(λ₀)⁻¹P(λ)x, cᴴx = 1. It converges linearly at a rate of order
//! |λ₀ − λ*| / (distance to the next eigenvalue), i.e. in two or three solves from the
//! continuation's predictor. It ends by the same test as Newton's (residual at
//! [`BACKWARD_TOL`], or |Δλ| ≤ [`NEWTON_TOL`] |λ| with the residual ≤ [`ACCEPT_RESIDUAL`]),
//! or, when the λ step stops shrinking (the functional's round-off floor), with its best
//! residual if that is
//! ≤ [`ACCEPT_RESIDUAL`]; otherwise (a poor start, a near-double eigenvalue) Newton's
//! steps take over from λ₀. On the paper's pipe at 100 elements this cut the stability
//! search over 0–100 m/s from 1.43 s to 0.78 s of CPU at the same crossings (band against
//! dense: 9e-13 relative at 20 elements, 3e-10 at 50, with crossings refined to 1e-9 then).
//!
//! The shift is σ = 0 (the origin: for the pipe's lightly damped spectrum the eigenvalues
//! nearest it are those of lowest frequency |Im λ|, the modes that lose stability first).
//! If P(0) is singular (a divergence exactly at this speed) it is moved to σ = iω/100.

use crate::error::{Error, Result};
use crate::linear::band::ComplexBandLu;
use crate::linear::pencil::Quadratic;
use faer::{c64, Mat};

/// Relative residual of a Ritz pair accepted as a start for Newton.
pub const RITZ_TOL: f64 = 1e-7;
/// Relative size of the Newton step after which one more step ends the iteration.
pub const NEWTON_TOL: f64 = 1e-11;
/// Relative eigen-residual ‖P(λ)x‖ / ((|λ|²‖M‖ + |λ|‖C‖ + ‖K‖)‖x‖) at which Newton stops:
/// the backward error of round-off.
pub const BACKWARD_TOL: f64 = 1e-15;
/// Largest relative eigen-residual of an accepted Newton result. The forward error of a
/// slow eigenvalue is up to κ ~ (ω_max/|λ|)² times the backward error, for this solver
/// and the dense one alike (measured: 3e-10 at 10 elements, 4e-6 at 100, 1e-5 at 1000
/// on the fundamental): the floor of double precision on this pencil, not of the method.
pub const ACCEPT_RESIDUAL: f64 = 1e-12;
/// Most Newton steps on one eigenpair.
pub const MAX_NEWTON: usize = 25;
/// Most residual inverse iterations before Newton takes over.
pub const MAX_RESIDUAL_INVERSE: usize = 12;

/// An eigenvalue λ with its eigenvector x (scaled DOFs of the pencil, cᴴx = 1).
#[derive(Debug, Clone)]
pub struct Eigenpair {
    /// λ [1/s].
    pub lambda: c64,
    /// Eigenvector over the (scaled) bending DOFs.
    pub x: Vec<c64>,
}

fn dot(a: &[c64], b: &[c64]) -> c64 {
    a.iter()
        .zip(b)
        .fold(c64::new(0.0, 0.0), |s, (x, y)| s + x.conj() * y)
}

fn norm(a: &[c64]) -> f64 {
    a.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt()
}

/// Residual inverse iterations of the residual-inverse method with the one factorisation
/// P(λ₀), normalised by cᴴx = 1 (module docs); `None` when they stall, with `lu` left
/// holding P(λ₀) for the caller's Newton steps.
fn residual_inverse(
    q: &Quadratic,
    lu: &mut ComplexBandLu,
    (lam0, x0, c): (c64, &[c64], &[c64]),
    steps: &mut usize,
) -> Option<Eigenpair> {
    let n = q.n();
    *steps += 1;
    if q.factor(lu, lam0).is_err() {
        // exactly singular: λ₀ is an eigenvalue to working precision
        return Some(Eigenpair {
            lambda: lam0,
            x: x0.to_vec(),
        });
    }
    let [nm, nc, nk] = q.norms();
    let zero = c64::new(0.0, 0.0);
    let (mut mx, mut cx, mut kx) = (vec![zero; n], vec![zero; n], vec![zero; n]);
    let mut r = vec![zero; n];
    // the first step is Newton's (inverse iteration at λ₀, where P is factorised)
    q.apply_derivative(lam0, x0, &mut r);
    lu.solve(&mut r);
    let d = dot(c, &r);
    if d.norm() == 0.0 || !d.norm().is_finite() {
        return None;
    }
    let mut lam = lam0 - c64::new(1.0, 0.0) / d;
    let mut x: Vec<c64> = r.iter().map(|z| *z / d).collect();
    let mut prev = f64::INFINITY;
    let mut best = (f64::INFINITY, lam);
    for _ in 0..MAX_RESIDUAL_INVERSE {
        for i in 0..n {
            let (a, b) = q.m.row_dot(i, &x);
            mx[i] = c64::new(a, b);
            let (a, b) = q.c.row_dot(i, &x);
            cx[i] = c64::new(a, b);
            let (a, b) = q.k.row_dot(i, &x);
            kx[i] = c64::new(a, b);
        }
        // λ: the root nearest the last of cᴴP(λ)x = a λ² + b λ + d = 0
        let (a, b, d) = (dot(c, &mx), dot(c, &cx), dot(c, &kx));
        if a.norm() == 0.0 {
            return None;
        }
        let disc = (b * b - a * d * 4.0).sqrt();
        let big = if (-b + disc).norm() >= (-b - disc).norm() {
            -b + disc
        } else {
            -b - disc
        };
        if big.norm() == 0.0 {
            return None;
        }
        let (r1, r2) = (big / (a * 2.0), (d * 2.0) / big);
        let next = if (r1 - lam).norm() <= (r2 - lam).norm() {
            r1
        } else {
            r2
        };
        let step = (next - lam).norm();
        lam = next;
        let l2 = lam * lam;
        for i in 0..n {
            r[i] = l2 * mx[i] + lam * cx[i] + kx[i];
        }
        let al = lam.norm();
        let scale = al * al * nm + al * nc + nk;
        let rn = r.iter().map(|z| z.norm_sqr()).fold(0.0, f64::max).sqrt();
        let xn = x.iter().map(|z| z.norm_sqr()).fold(0.0, f64::max).sqrt();
        let res = rn / (scale * xn);
        if !res.is_finite() {
            return None;
        }
        if res <= BACKWARD_TOL || (step <= NEWTON_TOL * al && res <= ACCEPT_RESIDUAL) {
            return Some(Eigenpair { lambda: lam, x });
        }
        if res < best.0 {
            best = (res, lam);
        }
        if step > 0.5 * prev {
            // at the floor of the functional's round-off (or stalled): accept a converged
            // residual, else leave it to Newton
            return (best.0 <= ACCEPT_RESIDUAL && best.1 == lam)
                .then_some(Eigenpair { lambda: lam, x });
        }
        prev = step;
        lu.solve(&mut r);
        for (xi, ri) in x.iter_mut().zip(&r) {
            *xi -= *ri;
        }
        let s = dot(c, &x);
        if s.norm() == 0.0 || !s.norm().is_finite() {
            return None;
        }
        x.iter_mut().for_each(|z| *z /= s);
    }
    None
}

/// Newton's method from (λ₀, x₀) (module docs); `None` if it does not converge.
/// `steps` counts the band factorisations spent. Residual inverse iteration with the
/// factorisation at λ₀ is tried first (module docs).
pub fn newton(
    q: &Quadratic,
    lu: &mut ComplexBandLu,
    lam0: c64,
    x0: &[c64],
    steps: &mut usize,
) -> Option<Eigenpair> {
    let n = q.n();
    let nn = x0.iter().map(|z| z.norm_sqr()).sum::<f64>();
    if nn <= 0.0 || !nn.is_finite() {
        return None;
    }
    let c: Vec<c64> = x0.iter().map(|z| *z / nn).collect();
    if let Some(e) = residual_inverse(q, lu, (lam0, x0, &c), steps) {
        return Some(e);
    }
    let mut lam = lam0;
    let mut x = x0.to_vec();
    let mut t = vec![c64::new(0.0, 0.0); n];
    let mut best: Option<(f64, Eigenpair)> = None;
    for k in 0..MAX_NEWTON {
        // the first step's P(λ₀) is already factorised (by the residual inverse iteration)
        if k > 0 {
            *steps += 1;
        }
        if k > 0 && q.factor(lu, lam).is_err() {
            // exactly singular: λ is an eigenvalue to working precision
            return Some(Eigenpair { lambda: lam, x });
        }
        q.apply_derivative(lam, &x, &mut t);
        lu.solve(&mut t);
        let d = dot(&c, &t);
        if d.norm() <= 0.0 || !d.norm().is_finite() {
            break;
        }
        let step = c64::new(1.0, 0.0) / d;
        lam -= step;
        for (xi, ti) in x.iter_mut().zip(&t) {
            *xi = *ti / d;
        }
        // stop at round-off: the residual at its floor, or a tiny step
        let r = q.residual(lam, &x);
        let small = step.norm() <= NEWTON_TOL * lam.norm();
        if best.as_ref().is_none_or(|b| r < b.0) {
            best = Some((
                r,
                Eigenpair {
                    lambda: lam,
                    x: x.clone(),
                },
            ));
        }
        if r <= BACKWARD_TOL || (small && r <= ACCEPT_RESIDUAL) {
            break;
        }
    }
    best.filter(|b| b.0 <= ACCEPT_RESIDUAL).map(|b| b.1)
}

/// Order for the returned eigenvalues: by Im λ, then Re λ.
fn by_frequency(a: &Eigenpair, b: &Eigenpair) -> std::cmp::Ordering {
    a.lambda
        .im
        .total_cmp(&b.lambda.im)
        .then(a.lambda.re.total_cmp(&b.lambda.re))
}

/// A typical slow frequency: ω² = |xᴴKx| / |xᴴMx| for x = K⁻¹ M 1 (one inverse iteration).
fn slow_frequency(q: &Quadratic, lu: &ComplexBandLu) -> f64 {
    let n = q.n();
    let ones = vec![c64::new(1.0, 0.0); n];
    let mut x = vec![c64::new(0.0, 0.0); n];
    q.m.mul_add(c64::new(1.0, 0.0), &ones, &mut x);
    lu.solve(&mut x);
    let mut kx = vec![c64::new(0.0, 0.0); n];
    let mut mx = vec![c64::new(0.0, 0.0); n];
    q.k.mul_add(c64::new(1.0, 0.0), &x, &mut kx);
    q.m.mul_add(c64::new(1.0, 0.0), &x, &mut mx);
    let w2 = dot(&x, &kx).norm() / dot(&x, &mx).norm();
    if w2.is_finite() && w2 > 0.0 {
        w2.sqrt()
    } else {
        let [m, _, k] = q.norms();
        (k / m).sqrt().max(1e-300)
    }
}

/// What [`slowest`] spent.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Cost {
    /// Operator applications (band solves) of the Arnoldi process.
    pub solves: usize,
    /// Band factorisations (the shift's and Newton's).
    pub factorisations: usize,
}

/// The `k` eigenpairs with Im λ ≥ 0 nearest the origin (module docs), sorted by Im λ then
/// Re λ; fewer only if the pencil has fewer (k > its order).
pub fn slowest(q: &Quadratic, k: usize, cost: &mut Cost) -> Result<Vec<Eigenpair>> {
    let n = q.n();
    let dim = 2 * n;
    let k = k.min(n);
    if k == 0 {
        return Ok(vec![]);
    }
    let mut lu = ComplexBandLu::new(n);
    cost.factorisations += 1;
    let mut sigma = c64::new(0.0, 0.0);
    if q.factor(&mut lu, sigma).is_err() {
        let [m, _, kk] = q.norms();
        sigma = c64::new(0.0, 0.01 * (kk / m).sqrt() / (n * n) as f64);
        cost.factorisations += 1;
        q.factor(&mut lu, sigma)
            .map_err(|_| Error::Eigen("singular pencil at both shifts".into()))?;
    }
    let omega = slow_frequency(q, &lu);
    cost.solves += 1;
    let mut m = (2 * k + 20).min(dim);
    loop {
        let cand = arnoldi(q, &lu, sigma, omega, m, k, cost)?;
        let converged = cand.len() == k && cand.iter().all(|c| c.1 <= RITZ_TOL);
        if converged || m == dim {
            let mut out: Vec<Eigenpair> = Vec::with_capacity(k);
            for (lam0, res, x0) in cand {
                let mut f = 0;
                let got = newton(q, &mut lu, lam0, &x0, &mut f);
                cost.factorisations += f;
                let Some(mut e) = got else {
                    return Err(Error::Eigen(format!(
                        "Newton did not converge from the Ritz value {lam0} (residual {res:.1e})"
                    )));
                };
                if e.lambda.im.abs() <= 1e-13 * e.lambda.norm() {
                    e.lambda.im = 0.0;
                }
                if e.lambda.im < 0.0 {
                    e.lambda = e.lambda.conj();
                    e.x.iter_mut().for_each(|z| *z = z.conj());
                }
                if out
                    .iter()
                    .any(|o: &Eigenpair| (o.lambda - e.lambda).norm() <= 1e-9 * e.lambda.norm())
                {
                    if m == dim {
                        return Err(Error::Eigen(format!(
                            "two Ritz values refined to the same eigenvalue {}",
                            e.lambda
                        )));
                    }
                    out.clear();
                    break;
                }
                out.push(e);
            }
            if out.len() == k || m == dim {
                out.sort_by(by_frequency);
                return Ok(out);
            }
        }
        m = (m + m / 2).min(dim);
    }
}

/// The Krylov basis of m Arnoldi steps: real when the shift is real (the operator T of
/// the module docs is then real, and a real start vector keeps every basis vector real:
/// CGS2 at a quarter of the complex work), complex otherwise.
enum Basis {
    Real(Vec<Vec<f64>>),
    Complex(Vec<Vec<c64>>),
}

fn dot_real(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Ritz triples (λ, relative residual, x) of m Arnoldi steps with the shift-invert operator:
/// the `k` with Im λ ≥ 0 (near-real counts as real) nearest the shift, x only for those.
fn arnoldi(
    q: &Quadratic,
    lu: &ComplexBandLu,
    sigma: c64,
    omega: f64,
    m: usize,
    k: usize,
    cost: &mut Cost,
) -> Result<Vec<(c64, f64, Vec<c64>)>> {
    let n = q.n();
    let dim = 2 * n;
    let real = sigma.im == 0.0;
    // a fixed, smooth-free start: a deterministic pseudo-random real vector
    let mut seed: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut v0: Vec<f64> = (0..dim)
        .map(|_| {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        })
        .collect();
    let nv = dot_real(&v0, &v0).sqrt();
    v0.iter_mut().for_each(|z| *z /= nv);
    let mut basis = if real {
        Basis::Real(vec![v0])
    } else {
        Basis::Complex(vec![v0.iter().map(|&x| c64::new(x, 0.0)).collect()])
    };
    let mut h = Mat::<c64>::zeros(m + 1, m);
    let mut mm = m;
    let mut w = vec![c64::new(0.0, 0.0); dim];
    let mut vj = vec![c64::new(0.0, 0.0); dim];
    let mut wr = vec![0.0; dim];
    let mut rhs = vec![c64::new(0.0, 0.0); n];
    for j in 0..m {
        // w = T v_j
        match &basis {
            Basis::Real(v) => vj
                .iter_mut()
                .zip(&v[j])
                .for_each(|(a, b)| *a = c64::new(*b, 0.0)),
            Basis::Complex(v) => vj.copy_from_slice(&v[j]),
        }
        let (v1, v2) = vj.split_at(n);
        rhs.fill(c64::new(0.0, 0.0));
        q.m.mul_add(c64::new(-omega, 0.0), v2, &mut rhs);
        q.c.mul_add(c64::new(-1.0, 0.0), v1, &mut rhs);
        q.m.mul_add(-sigma, v1, &mut rhs);
        lu.solve(&mut rhs);
        cost.solves += 1;
        for i in 0..n {
            w[i] = rhs[i];
            w[n + i] = (v1[i] + sigma * rhs[i]) / omega;
        }
        if w.iter().any(|z| !z.re.is_finite() || !z.im.is_finite()) {
            return Err(Error::Eigen(
                "non-finite Krylov vector (singular pencil?)".into(),
            ));
        }
        let (wn0, wn) = match &mut basis {
            Basis::Real(v) => {
                wr.iter_mut().zip(&w).for_each(|(a, b)| *a = b.re);
                let wn0 = dot_real(&wr, &wr).sqrt();
                for _ in 0..2 {
                    for (i, vi) in v.iter().enumerate() {
                        let c = dot_real(vi, &wr);
                        h[(i, j)] += c64::new(c, 0.0);
                        for (wk, vk) in wr.iter_mut().zip(vi) {
                            *wk -= c * vk;
                        }
                    }
                }
                let wn = dot_real(&wr, &wr).sqrt();
                if wn > 1e-13 * wn0 && j + 1 < dim {
                    v.push(wr.iter().map(|z| *z / wn).collect());
                }
                (wn0, wn)
            }
            Basis::Complex(v) => {
                let wn0 = norm(&w);
                for _ in 0..2 {
                    for (i, vi) in v.iter().enumerate() {
                        let c = dot(vi, &w);
                        h[(i, j)] += c;
                        for (wk, vk) in w.iter_mut().zip(vi) {
                            *wk -= c * vk;
                        }
                    }
                }
                let wn = norm(&w);
                if wn > 1e-13 * wn0 && j + 1 < dim {
                    v.push(w.iter().map(|z| *z / wn).collect());
                }
                (wn0, wn)
            }
        };
        h[(j + 1, j)] = c64::new(wn, 0.0);
        if wn <= 1e-13 * wn0 || j + 1 == dim {
            mm = j + 1; // an invariant subspace: the Ritz values are exact
            break;
        }
    }
    let evd = if real {
        Mat::<f64>::from_fn(mm, mm, |i, j| h[(i, j)].re).eigen()
    } else {
        Mat::<c64>::from_fn(mm, mm, |i, j| h[(i, j)]).eigen()
    }
    .map_err(|e| Error::Eigen(format!("Hessenberg eigen-solve: {e:?}")))?;
    let s = evd.S();
    let u = evd.U();
    let beta = if mm < h.nrows() {
        h[(mm, mm - 1)].norm()
    } else {
        0.0
    };
    let beta = if mm == m { beta } else { 0.0 };
    // the wanted Ritz values: Im ≥ 0 (near-real counts as real), nearest the shift
    let mut want: Vec<(usize, c64)> = (0..mm)
        .filter_map(|i| {
            let theta = s.column_vector()[i];
            (theta.norm() != 0.0).then(|| (i, sigma + c64::new(1.0, 0.0) / theta))
        })
        .filter(|(_, lam)| lam.im >= -1e-8 * lam.norm())
        .collect();
    want.sort_by(|a, b| (a.1 - sigma).norm().total_cmp(&(b.1 - sigma).norm()));
    want.truncate(k);
    let mut out = Vec::with_capacity(want.len());
    for (i, lam) in want {
        let theta = s.column_vector()[i];
        let ynorm = (0..mm).map(|r| u[(r, i)].norm_sqr()).sum::<f64>().sqrt();
        let res = beta * u[(mm - 1, i)].norm() / (ynorm * theta.norm());
        let mut x = vec![c64::new(0.0, 0.0); n];
        match &basis {
            Basis::Real(v) => {
                for (r, vr) in v.iter().take(mm).enumerate() {
                    let c = u[(r, i)];
                    for (xk, vk) in x.iter_mut().zip(&vr[..n]) {
                        *xk += c * vk;
                    }
                }
            }
            Basis::Complex(v) => {
                for (r, vr) in v.iter().take(mm).enumerate() {
                    let c = u[(r, i)];
                    for (xk, vk) in x.iter_mut().zip(&vr[..n]) {
                        *xk += c * vk;
                    }
                }
            }
        }
        out.push((lam, res, x));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use crate::linear::pencil::BandPencil;
    use crate::linear::{bending_eigenvalues, slowest_bending_eigenvalues};
    use crate::model::params::{Orientation, Pipe, Spring};
    use faer::c64;

    /// The pipe variants: the paper's, hanging and standing (gravity), internal and
    /// external damping, a tip mass with rotary inertia, a dead and a follower end load
    /// (p = P L²/EI = 1), springs at the tip and midway.
    fn variants(n: usize) -> Vec<(&'static str, Pipe)> {
        let p = Pipe {
            n_elements: n,
            ..Pipe::lin_tsai_1997()
        };
        let mid = if n % 2 == 0 { 0.5 } else { 1.0 };
        vec![
            ("paper", p.clone()),
            (
                "hanging",
                Pipe {
                    orientation: Orientation::Hanging,
                    gravity: 9.81,
                    ..p.clone()
                },
            ),
            (
                "standing",
                Pipe {
                    orientation: Orientation::Standing,
                    gravity: 9.81,
                    ..p.clone()
                },
            ),
            (
                "damped",
                Pipe {
                    internal_damping: 2e4,
                    external_damping: 0.05,
                    ..p.clone()
                },
            ),
            (
                "tip mass",
                Pipe {
                    tip_mass: 0.02,
                    tip_rotary_inertia: 1e-6,
                    ..p.clone()
                },
            ),
            (
                "dead end load",
                Pipe {
                    end_load: p.ei() / (p.length * p.length),
                    ..p.clone()
                },
            ),
            (
                "follower end load",
                Pipe {
                    end_load: p.ei() / (p.length * p.length),
                    end_load_kind: crate::model::params::EndLoadKind::Follower,
                    ..p.clone()
                },
            ),
            (
                "springs",
                Pipe {
                    springs: vec![
                        Spring {
                            x_over_l: 1.0,
                            k_w: 50.0,
                            k_theta: 0.1,
                        },
                        Spring {
                            x_over_l: mid,
                            k_w: 200.0,
                            k_theta: 0.0,
                        },
                    ],
                    ..p
                },
            ),
        ]
    }

    fn nearest(z: c64, all: &[c64]) -> c64 {
        *all.iter()
            .min_by(|a, b| (**a - z).norm().total_cmp(&(**b - z).norm()))
            .unwrap()
    }

    #[test]
    fn slowest_eigenvalues_match_the_dense_solver() {
        // the k nearest the origin are the dense spectrum's k nearest, to 1e-9 relative,
        // on every model option, at rest, below, near and above the critical speed
        let mut worst = [0.0f64; 2];
        for n in [10, 20, 50, 100] {
            let mut mesh_worst = 0.0f64;
            for (name, pipe) in variants(n) {
                for v in [0.0, 10.0, 22.0, 40.0] {
                    let sec = pipe.section(v);
                    let k = 8;
                    let band = slowest_bending_eigenvalues(&sec, k).unwrap();
                    let q = BandPencil::new(&sec, sec.mu_f_v, sec.mu_f_v2).at(1.0);
                    let omega_max = (0..q.n())
                        .map(|i| q.k.get(i, i) / q.m.get(i, i))
                        .fold(0.0, f64::max)
                        .sqrt();
                    let mut dense = bending_eigenvalues(&sec).unwrap();
                    assert_eq!(band.len(), k);
                    dense.sort_by(|a, b| a.norm().total_cmp(&b.norm()));
                    for z in &band {
                        let d = nearest(*z, &dense);
                        let err = (*z - d).norm() / d.norm();
                        // both solvers are backward stable: beyond the coarse mesh they
                        // agree to the pencil's conditioning κ = (ω_max/|λ_min|)²
                        let kappa = (omega_max / dense[0].norm()).powi(2);
                        let tol = if n == 10 {
                            1e-9
                        } else {
                            1e-9f64.max(64.0 * f64::EPSILON * kappa)
                        };
                        let w = &mut worst[(n > 10) as usize];
                        *w = w.max(err);
                        mesh_worst = mesh_worst.max(err);
                        assert!(
                            err <= tol,
                            "{name}, {n} el, v = {v}: {z} vs {d} ({err:.1e} > {tol:.1e})"
                        );
                    }
                    // and they are the k nearest (the k-th dense one is not nearer than
                    // the band set's farthest)
                    let far = band.iter().map(|z| z.norm()).fold(0.0, f64::max);
                    assert!(
                        dense[k - 1].norm() >= far * (1.0 - 1e-6),
                        "{name}, {n} el, v = {v}: missed {}",
                        dense[k - 1]
                    );
                }
            }
            eprintln!("{n} el: largest relative difference band vs dense {mesh_worst:.2e}");
        }
        eprintln!(
            "largest relative difference band vs dense: {:.2e} (10 el), {:.2e} (20-100 el)",
            worst[0], worst[1]
        );
    }

    #[test]
    fn eigen_residual_on_fine_meshes() {
        for n in [400, 2000] {
            for (name, pipe) in variants(n) {
                let sec = pipe.section(22.0);
                let pen = BandPencil::new(&sec, sec.mu_f_v, sec.mu_f_v2);
                let q = pen.at(1.0);
                let mut cost = super::Cost::default();
                let pairs = super::slowest(&q, 6, &mut cost).unwrap();
                assert_eq!(pairs.len(), 6);
                for e in &pairs {
                    let r = q.residual(e.lambda, &e.x);
                    assert!(
                        r <= 1e-12,
                        "{name}, {n} el: residual {r:.1e} at {}",
                        e.lambda
                    );
                }
            }
        }
    }
}
