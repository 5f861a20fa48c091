//! Banded LU factorisation with partial pivoting (the scheme of LAPACK `dgbtrf`/`dgbtrs`).
//!
//! The effective stiffness K̂ of (3) couples only the six DOFs of each element, so with
//! the DOFs numbered node by node its half-bandwidth is 5. Factorising it in band
//! storage costs O(n) per step instead of the O(n³) of a dense LU; dense work stays
//! with faer. Row `i` is stored over columns `i - kl ..= i + kl + ku` (the extra `kl`
//! super-diagonals take the fill-in of row interchanges).

/// A square band matrix and, after [`BandLu::factor`], its LU factors.
#[derive(Debug, Clone)]
pub struct BandLu {
    n: usize,
    kl: usize,
    ku: usize,
    width: usize,
    ab: Vec<f64>,
    ipiv: Vec<usize>,
    /// Last column of each row of U (set by `factor`).
    uext: Vec<usize>,
}

impl BandLu {
    /// A zero n × n matrix with `kl` sub- and `ku` super-diagonals.
    pub fn new(n: usize, kl: usize, ku: usize) -> Self {
        let width = 2 * kl + ku + 1;
        BandLu {
            n,
            kl,
            ku,
            width,
            ab: vec![0.0; n * width],
            ipiv: vec![0; n],
            uext: vec![0; n],
        }
    }
    /// Dimension.
    pub fn n(&self) -> usize {
        self.n
    }
    /// Sets every entry to zero (before a new assembly).
    pub fn clear(&mut self) {
        self.ab.fill(0.0);
    }
    #[inline]
    fn idx(&self, i: usize, j: usize) -> usize {
        i * self.width + (j + self.kl - i)
    }
    /// Adds `v` to entry (i, j); `|i - j|` must lie within the band.
    #[inline]
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        debug_assert!(j + self.kl >= i && j <= i + self.ku);
        let k = self.idx(i, j);
        self.ab[k] += v;
    }
    /// Entry (i, j) of the stored matrix (before factorisation: A; after: the factors).
    pub fn get(&self, i: usize, j: usize) -> f64 {
        if j + self.kl < i || j > i + self.kl + self.ku {
            0.0
        } else {
            self.ab[self.idx(i, j)]
        }
    }
    /// y = A x (before factorisation).
    pub fn matvec(&self, x: &[f64], y: &mut [f64]) {
        for i in 0..self.n {
            let lo = i.saturating_sub(self.kl);
            let hi = (i + self.ku).min(self.n - 1);
            y[i] = (lo..=hi).map(|j| self.ab[self.idx(i, j)] * x[j]).sum();
        }
    }

    /// In-place LU with partial pivoting. Returns `false` if a pivot is exactly zero
    /// (the matrix is singular); the factors are then unusable.
    ///
    /// As LAPACK `dgbtf2`, the row operations stop at the last column `ju` that row
    /// interchanges can have filled in so far (beyond it both rows hold exact zeros), and
    /// each row of U remembers its extent for [`BandLu::solve`].
    pub fn factor(&mut self) -> bool {
        if self.kl == 5 && self.ku == 5 {
            // K̂'s shape: the interior columns run with compile-time trip counts
            self.factor_impl::<5, 5, 16>()
        } else {
            self.factor_impl::<0, 0, 0>()
        }
    }

    /// `KL`, `KU`, `W` = kl, ku, width known at compile time (W > 0), or W = 0 (generic).
    #[inline(always)]
    fn factor_impl<const KL: usize, const KU: usize, const W: usize>(&mut self) -> bool {
        let (n, kl, ku, w) = (self.n, self.kl, self.ku, self.width);
        let mut ok = true;
        let mut ju = 0usize;
        // columns whose whole band lies inside the matrix take the fixed-size kernel
        let interior = if W > 0 { n.saturating_sub(KL + KU) } else { 0 };
        for k in 0..interior {
            match Self::column_fixed::<KL, KU, W>(&mut self.ab, k) {
                Some(p) => {
                    self.ipiv[k] = p;
                    ju = ju.max(p + KU);
                    self.uext[k] = k + KL + KU;
                }
                None => {
                    self.ipiv[k] = k;
                    self.uext[k] = k + KL + KU;
                    ok = false;
                }
            }
        }
        let ab = &mut self.ab[..];
        for k in interior..n {
            let last_row = (k + kl).min(n - 1);
            let mut p = k;
            let mut best = ab[k * w + kl].abs();
            for i in k + 1..=last_row {
                let v = ab[i * w + (k + kl - i)].abs();
                if v > best {
                    best = v;
                    p = i;
                }
            }
            self.ipiv[k] = p;
            if best == 0.0 {
                ok = false;
                self.uext[k] = (k + kl + ku).min(n - 1);
                continue;
            }
            ju = ju.max((p + ku).min(n - 1)).max(k);
            self.uext[k] = ju;
            if p != k {
                for j in k..=ju {
                    ab.swap(k * w + (j + kl - k), p * w + (j + kl - p));
                }
            }
            let inv = 1.0 / ab[k * w + kl];
            let len = ju - k; // columns k+1 ..= ju
            for i in k + 1..=last_row {
                let (head, tail) = ab.split_at_mut(i * w);
                let pivot_row = &head[k * w + kl + 1..k * w + kl + 1 + len];
                let row = &mut tail[kl + k - i..kl + k - i + 1 + len];
                let lik = row[0] * inv;
                row[0] = lik;
                if lik != 0.0 {
                    for (x, u) in row[1..].iter_mut().zip(pivot_row) {
                        *x -= lik * u;
                    }
                }
            }
        }
        ok
    }

    /// One elimination step at column k with k + KL + KU < n (rows k … k+KL, columns
    /// k … k+KL+KU, all inside the matrix). Returns the pivot row, `None` if singular.
    /// Entries beyond a row's fill are exact zeros, so updating the full width gives the
    /// same numbers as stopping at the fill.
    #[inline(always)]
    fn column_fixed<const KL: usize, const KU: usize, const W: usize>(
        ab: &mut [f64],
        k: usize,
    ) -> Option<usize> {
        let blk = &mut ab[k * W..(k + KL + 1) * W];
        let mut p = 0;
        let mut best = blk[KL].abs();
        for d in 1..=KL {
            let v = blk[d * W + KL - d].abs();
            if v > best {
                best = v;
                p = d;
            }
        }
        if best == 0.0 {
            return None;
        }
        let (rowk, rest) = blk.split_at_mut(W);
        let rowk: &mut [f64; W] = rowk.try_into().unwrap();
        if p != 0 {
            let rowp: &mut [f64] = &mut rest[(p - 1) * W..p * W];
            for m in 0..=KL + KU {
                std::mem::swap(&mut rowk[KL + m], &mut rowp[KL - p + m]);
            }
        }
        let inv = 1.0 / rowk[KL];
        for (i, row) in rest.chunks_exact_mut(W).enumerate() {
            let d = i + 1;
            let row: &mut [f64; W] = row.try_into().unwrap();
            let lik = row[KL - d] * inv;
            row[KL - d] = lik;
            // (no `lik != 0` test: x − 0·u = x for the finite u of a factorisable matrix)
            let dst: &mut [f64] = &mut row[KL - d + 1..KL - d + 1 + KL + KU];
            let src: &[f64] = &rowk[KL + 1..KL + 1 + KL + KU];
            for (x, u) in dst.iter_mut().zip(src) {
                *x -= lik * u;
            }
        }
        Some(k + p)
    }

    /// Solves A x = b in place (after [`BandLu::factor`]).
    pub fn solve(&self, b: &mut [f64]) {
        let (n, kl, w) = (self.n, self.kl, self.width);
        let ab = &self.ab[..];
        let b = &mut b[..n];
        for k in 0..n {
            let p = self.ipiv[k];
            if p != k {
                b.swap(k, p);
            }
            let bk = b[k];
            if bk != 0.0 {
                for i in k + 1..=(k + kl).min(n - 1) {
                    b[i] -= ab[i * w + (k + kl - i)] * bk;
                }
            }
        }
        for k in (0..n).rev() {
            let hi = self.uext[k];
            let row = &ab[k * w + kl + 1..k * w + kl + 1 + (hi - k)];
            let mut s = b[k];
            for (u, x) in row.iter().zip(&b[k + 1..=hi]) {
                s -= u * x;
            }
            b[k] = s / ab[k * w + kl];
        }
    }

    /// Solves Aᵀ x = b in place (after [`BandLu::factor`]).
    pub fn solve_transpose(&self, b: &mut [f64]) {
        let (n, kl, ku, w) = (self.n, self.kl, self.ku, self.width);
        let ab = &self.ab;
        // Uᵀ y = b
        for k in 0..n {
            let mut s = b[k];
            for j in k.saturating_sub(kl + ku)..k {
                s -= ab[j * w + (k + kl - j)] * b[j];
            }
            b[k] = s / ab[k * w + kl];
        }
        // then (L_k⁻ᵀ, P_k) for k = n-1 … 0
        for k in (0..n).rev() {
            let mut s = b[k];
            for i in k + 1..=(k + kl).min(n - 1) {
                s -= ab[i * w + (k + kl - i)] * b[i];
            }
            b[k] = s;
            let p = self.ipiv[k];
            if p != k {
                b.swap(k, p);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic pseudo-random numbers in [-1, 1) (no external RNG needed).
    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    #[test]
    fn residuals_of_solve_and_transpose_solve() {
        for &n in &[1usize, 2, 3, 6, 7, 30, 31, 120] {
            let (kl, ku) = (5, 5);
            let mut seed = n as u64;
            let mut a = BandLu::new(n, kl, ku);
            let mut dense = vec![vec![0.0; n]; n];
            for i in 0..n {
                for j in i.saturating_sub(kl)..=(i + ku).min(n - 1) {
                    // weak diagonal so that pivoting is exercised
                    let v = lcg(&mut seed) + if i == j { 0.1 } else { 0.0 };
                    a.add(i, j, v);
                    dense[i][j] = v;
                }
            }
            let b: Vec<f64> = (0..n).map(|_| lcg(&mut seed)).collect();
            let mut lu = a.clone();
            assert!(lu.factor());
            let mut x = b.clone();
            lu.solve(&mut x);
            let mut xt = b.clone();
            lu.solve_transpose(&mut xt);
            let scale = 1e-10 * n as f64;
            for i in 0..n {
                let r: f64 = (0..n).map(|j| dense[i][j] * x[j]).sum::<f64>() - b[i];
                let rt: f64 = (0..n).map(|j| dense[j][i] * xt[j]).sum::<f64>() - b[i];
                assert!(r.abs() < scale, "n={n} i={i} r={r}");
                assert!(rt.abs() < scale, "n={n} i={i} rt={rt}");
            }
        }
    }
}
