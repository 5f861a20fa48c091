//! Band matrices of the bending block and the complex band LU of the quadratic pencil
//! P(s) = s² M + s C + K (the assembled (A5)–(A6) matrices at θ = 0).
//!
//! With the bending DOFs numbered node by node, (w, θ) of nodes 1 … n, an element couples
//! only the four DOFs of its two nodes, so M, C and K have half-bandwidth 3. [`RealBand`]
//! stores row i over columns i − 3 ..= i + 3. [`ComplexBandLu`] factorises a complex
//! combination Σ αₖ Aₖ of such matrices, P_r A = LU, by Gaussian elimination with
//! partial pivoting inside the band (the scheme of LAPACK `zgbtrf`/`zgbtrs`, as the
//! pivoted fallback of [`crate::numerics::banded`]): row i of the factors is stored over
//! columns i − 3 ..= i + 6 (three more super-diagonals take the fill of the interchanges),
//! the multipliers of column k stay in the rows they were computed in, and the solve
//! applies the interchanges in sequence. Factorisation O(30 n), solve O(20 n) complex
//! operations. The real band LU of the time step ([`crate::numerics::banded`]) is not used
//! or changed here.

use faer::c64;

/// Half-bandwidth of the bending block (nodal ordering w, θ per node).
pub const KL: usize = 3;
/// Stored columns of a row of the factors: KL sub-diagonals, the diagonal, 2 KL super-diagonals.
const W: usize = 3 * KL + 1;

/// A real square band matrix of half-bandwidth [`KL`]: entry (i, j), |i − j| ≤ 3, at
/// `rows[i][j + 3 − i]`.
#[derive(Debug, Clone, PartialEq)]
pub struct RealBand {
    rows: Vec<[f64; 2 * KL + 1]>,
}

impl RealBand {
    /// The n × n zero matrix.
    pub fn zeros(n: usize) -> Self {
        RealBand {
            rows: vec![[0.0; 2 * KL + 1]; n],
        }
    }
    /// Order n.
    pub fn n(&self) -> usize {
        self.rows.len()
    }
    /// Adds v to entry (i, j).
    ///
    /// # Panics
    /// If |i − j| > [`KL`] (outside the band).
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        assert!(i.abs_diff(j) <= KL, "({i}, {j}) outside the band");
        self.rows[i][j + KL - i] += v;
    }
    /// Entry (i, j) (zero outside the band).
    pub fn get(&self, i: usize, j: usize) -> f64 {
        if i.abs_diff(j) > KL || i >= self.n() || j >= self.n() {
            0.0
        } else {
            self.rows[i][j + KL - i]
        }
    }
    /// y += α A x.
    pub fn mul_add(&self, alpha: c64, x: &[c64], y: &mut [c64]) {
        let n = self.n();
        for i in 0..n {
            let (re, im) = self.row_dot(i, x);
            y[i] += alpha * c64::new(re, im);
        }
    }
    /// Row i times x, as (Re, Im).
    #[inline(always)]
    pub fn row_dot(&self, i: usize, x: &[c64]) -> (f64, f64) {
        let n = self.n();
        let lo = i.saturating_sub(KL);
        let hi = (i + KL).min(n - 1);
        let r = &self.rows[i][lo + KL - i..=hi + KL - i];
        let (mut re, mut im) = (0.0, 0.0);
        for (a, z) in r.iter().zip(&x[lo..=hi]) {
            re += a * z.re;
            im += a * z.im;
        }
        (re, im)
    }
    /// max_i Σ_j |a_ij| (the ∞-norm).
    pub fn norm_inf(&self) -> f64 {
        self.rows
            .iter()
            .map(|r| r.iter().map(|v| v.abs()).sum::<f64>())
            .fold(0.0, f64::max)
    }
    /// D A D for the diagonal D = diag(d).
    pub fn scaled(&self, d: &[f64]) -> Self {
        let n = self.n();
        let mut out = self.clone();
        for i in 0..n {
            for j in i.saturating_sub(KL)..=(i + KL).min(n - 1) {
                out.rows[i][j + KL - i] *= d[i] * d[j];
            }
        }
        out
    }
}

/// LU factors with partial pivoting of a complex band matrix of half-bandwidth [`KL`].
#[derive(Debug, Clone)]
pub struct ComplexBandLu {
    n: usize,
    ab: Vec<[c64; W]>,
    ipiv: Vec<usize>,
}

impl ComplexBandLu {
    /// Storage for order n.
    pub fn new(n: usize) -> Self {
        ComplexBandLu {
            n,
            ab: vec![[c64::new(0.0, 0.0); W]; n],
            ipiv: vec![0; n],
        }
    }

    #[inline(always)]
    fn at(&mut self, i: usize, j: usize) -> &mut c64 {
        &mut self.ab[i][j + KL - i]
    }

    /// Factorises Σₖ αₖ Aₖ. Returns `Err(k)` at the first exactly zero (or non-finite)
    /// pivot k: the combination is singular to working precision.
    pub fn factor(&mut self, terms: &[(c64, &RealBand)]) -> Result<(), usize> {
        let n = self.n;
        for i in 0..n {
            let row = &mut self.ab[i];
            *row = [c64::new(0.0, 0.0); W];
            for &(a, m) in terms {
                debug_assert_eq!(m.n(), n);
                for (p, v) in m.rows[i].iter().enumerate() {
                    row[p] += a * *v;
                }
            }
        }
        for k in 0..n {
            let last = (k + KL).min(n - 1);
            let mut p = k;
            // the pivot by |Re| + |Im| (LAPACK's cabs1 of izamax: no square roots)
            let cabs1 = |z: c64| z.re.abs() + z.im.abs();
            let mut best = cabs1(self.ab[k][KL]);
            for i in k + 1..=last {
                let v = cabs1(self.ab[i][k + KL - i]);
                if v > best {
                    best = v;
                    p = i;
                }
            }
            self.ipiv[k] = p;
            if best <= 0.0 || !best.is_finite() {
                return Err(k);
            }
            let right = (k + 2 * KL).min(n - 1);
            if p != k {
                for j in k..=right {
                    let a = *self.at(k, j);
                    let b = *self.at(p, j);
                    *self.at(k, j) = b;
                    *self.at(p, j) = a;
                }
            }
            let inv = c64::new(1.0, 0.0) / self.ab[k][KL];
            let cnt = right - k; // columns k + 1 ..= right
            for i in k + 1..=last {
                let (top, bottom) = self.ab.split_at_mut(i);
                let (rk, ri) = (&top[k], &mut bottom[0]);
                let at_k = k + KL - i; // column k in row i
                let l = ri[at_k] * inv;
                ri[at_k] = l;
                if l == c64::new(0.0, 0.0) {
                    continue;
                }
                let src = &rk[KL + 1..KL + 1 + cnt];
                for (d, u) in ri[at_k + 1..at_k + 1 + cnt].iter_mut().zip(src) {
                    *d -= l * *u;
                }
            }
        }
        Ok(())
    }

    /// b ← A⁻¹ b with the factors of the last successful [`ComplexBandLu::factor`].
    pub fn solve(&self, b: &mut [c64]) {
        let n = self.n;
        assert_eq!(b.len(), n);
        for k in 0..n {
            let p = self.ipiv[k];
            if p != k {
                b.swap(k, p);
            }
            let bk = b[k];
            for i in k + 1..=(k + KL).min(n - 1) {
                b[i] -= self.ab[i][k + KL - i] * bk;
            }
        }
        for k in (0..n).rev() {
            let mut acc = b[k];
            for j in k + 1..=(k + 2 * KL).min(n - 1) {
                acc -= self.ab[k][j + KL - k] * b[j];
            }
            b[k] = acc / self.ab[k][KL];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    }

    #[test]
    fn pivoted_band_solve_has_a_small_residual() {
        // random bands with a zero leading diagonal (every column needs an interchange at
        // some point) and sizes at the edges of the band
        let mut seed = 7;
        for n in [1, 2, 3, 4, 7, 8, 50, 301] {
            let mut a = RealBand::zeros(n);
            let mut b = RealBand::zeros(n);
            for i in 0..n {
                for j in i.saturating_sub(KL)..=(i + KL).min(n - 1) {
                    if i != j || i % 3 != 0 {
                        a.add(i, j, lcg(&mut seed));
                    }
                    b.add(i, j, lcg(&mut seed));
                }
            }
            let alpha = c64::new(0.3, -1.7);
            let mut lu = ComplexBandLu::new(n);
            lu.factor(&[(c64::new(1.0, 0.0), &a), (alpha, &b)]).unwrap();
            let rhs: Vec<c64> = (0..n)
                .map(|_| c64::new(lcg(&mut seed), lcg(&mut seed)))
                .collect();
            let mut x = rhs.clone();
            lu.solve(&mut x);
            let mut r: Vec<c64> = rhs.iter().map(|z| -z).collect();
            a.mul_add(c64::new(1.0, 0.0), &x, &mut r);
            b.mul_add(alpha, &x, &mut r);
            let rn = r.iter().map(|z| z.norm()).fold(0.0, f64::max);
            let xn = x.iter().map(|z| z.norm()).fold(0.0, f64::max);
            assert!(rn <= 1e-12 * (1.0 + xn), "n = {n}: residual {rn}, |x| {xn}");
        }
    }

    #[test]
    fn singular_combination_is_reported() {
        let mut a = RealBand::zeros(4);
        for i in 0..4 {
            a.add(i, i, 1.0);
        }
        let mut lu = ComplexBandLu::new(4);
        // A − 1·A = 0
        assert_eq!(
            lu.factor(&[(c64::new(1.0, 0.0), &a), (c64::new(-1.0, 0.0), &a)]),
            Err(0)
        );
    }
}
