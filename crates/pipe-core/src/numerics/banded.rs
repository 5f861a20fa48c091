//! Banded LU factorisation, without row interchanges where that is safe and with partial
//! pivoting otherwise (the scheme of LAPACK `dgbtrf`/`dgbtrs`).
//!
//! The effective stiffness K̂ of (3) couples only the six DOFs of each element, so with
//! the DOFs numbered node by node its half-bandwidth is 5. Factorising it in band
//! storage costs O(n) per step instead of the O(n³) of a dense LU; dense work stays
//! with faer. Row `i` is stored over columns `i - kl ..= i + kl + ku` (the extra `kl`
//! super-diagonals take the fill-in of row interchanges).
//!
//! K̂ is not diagonally dominant in raw units (its θ rows are ~1/l² smaller than its u and
//! w rows), but its elimination rarely needs an interchange for stability. [`BandLu::factor`]
//! therefore first eliminates without interchanges, accepting each pivot when
//! |a_kk| ≥ [`PIVOT_THRESHOLD`] · max_{i≥k} |a_ik| over its (updated) column, the threshold
//! partial-pivoting test of sparse solvers (growth per step ≤ 1/threshold); at the first
//! pivot that fails it restores the matrix and runs the pivoted LU. Without interchanges
//! there is no fill: the rows of U keep the half-bandwidth `ku` and both eliminations and
//! substitutions run on width-5 kernels instead of width-10.
//!
//! K̂ itself is stored as a nodal matrix ([`BandLu::nodal`]), assembled already scaled by a
//! DOF scaling s (the stepper scales each rotation by 1/l, i.e. solves for l·θ, in metres
//! like u and w): the factors are those of S A S and the solves return
//! x = S (S A S)⁻¹ S b = A⁻¹ b. In raw units K̂'s θ rows are ~1/l² smaller than its w rows
//! and the pivot test would fail on fine meshes (always at 1000 elements); scaled, every
//! row is ~EI/l³ and the elimination stays without interchanges.

use crate::numerics::lanes::P;

/// Smallest accepted |pivot| / |column maximum| of the elimination without interchanges.
pub const PIVOT_THRESHOLD: f64 = 1e-3;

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
    /// The band (sub-diagonals, diagonal, super-diagonals; the fill columns are zero) before
    /// an elimination, restored if it fails: fixed-size row copies, no bulk `memcpy`.
    backup: Vec<[f64; 11]>,
    /// Whether the last `factor` needed row interchanges.
    pivoted: bool,
    /// Whether the fill columns (beyond `ku`) may hold non-zeros (a pivoted LU wrote them).
    fill_dirty: bool,
    /// DOF scaling s of a nodal matrix (empty: none); see the module docs.
    scale: Vec<f64>,
    /// Whether the next factorisation tries the elimination without interchanges first
    /// (false after one failed: K̂ changes little from one step to the next, so a failed
    /// attempt is not repeated every step).
    try_unpivoted: bool,
    /// A nodal matrix ([`BandLu::nodal`]): three DOFs per node, neighbouring nodes coupled,
    /// assembled already scaled.
    nodal: bool,
    /// Reciprocal pivots 1/u_kk of a nodal elimination without interchanges.
    rdiag: Vec<f64>,
    /// Pivoted factorisations since the last attempt without interchanges (a nodal matrix
    /// retries the cheaper elimination every [`NODAL_RETRY`] of them).
    since_retry: u32,
    /// Whether a failed elimination without interchanges left the band holding partial
    /// factors ([`Factored::Refill`]): it must be assembled again before it is factorised.
    spent: bool,
}

/// An assembly of a nodal matrix in progress ([`BandLu::assembly`]): element blocks are
/// pushed in element order j = 0, 1, …, which the handle counts itself, so no other order
/// can be written; dropping it checks that every element was pushed.
#[derive(Debug)]
pub struct Assembly<'a> {
    lu: &'a mut BandLu,
    next: usize,
}

impl Assembly<'_> {
    /// Writes the next element's 6 × 6 block, already in global components and scaled
    /// (rows and columns 3j − 3 … 3j + 2 for element j, the clamped root's three dropped
    /// for j = 0).
    #[inline(always)]
    pub fn push(&mut self, g: &[[f64; 6]; 6]) {
        self.lu.put_element(self.next, g);
        self.next += 1;
    }
    /// How many blocks were pushed so far.
    #[inline(always)]
    pub fn pushed(&self) -> usize {
        self.next
    }
}

impl Drop for Assembly<'_> {
    fn drop(&mut self) {
        // (not while unwinding: a second panic would abort)
        if !std::thread::panicking() {
            assert_eq!(
                self.next,
                self.lu.n / 3,
                "a nodal assembly covers every element, in order"
            );
        }
    }
}

/// Outcome of [`BandLu::factor_in_place`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Factored {
    /// The factors are ready.
    Done,
    /// A pivot failed the threshold test of the elimination without interchanges: the
    /// matrix is spent. Assemble it again and call `factor_in_place` again (it then pivots).
    Refill,
    /// A pivot is exactly zero (or not finite) in the pivoted LU: the matrix is singular.
    Singular,
}

/// A nodal matrix that needed row interchanges retries the elimination without them after
/// this many pivoted factorisations.
pub const NODAL_RETRY: u32 = 64;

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
            backup: Vec::new(),
            pivoted: false,
            fill_dirty: false,
            scale: Vec::new(),
            try_unpivoted: true,
            nodal: false,
            rdiag: Vec::new(),
            since_retry: 0,
            spent: false,
        }
    }

    /// K̂'s storage for a pipe with three DOFs per node (n = 3 m for nodes 1 … m), where
    /// only neighbouring nodes couple: row 3i + a has non-zeros in columns 3i − 3 …
    /// 3i + 5 only (its profile), and an elimination without interchanges keeps it (no
    /// fill), so the update of column 3i + a touches 5 − a rows and columns instead of 5.
    ///
    /// The matrix is assembled already scaled, as S A S with the DOF scaling `s` (the
    /// stepper's l·θ, see the module docs): by an [`Assembly`] element by element,
    /// or by [`BandLu::add`] after [`BandLu::clear`]. [`BandLu::solve`] and
    /// [`BandLu::solve_transpose`] return x = A⁻¹ b (they apply S on both sides).
    pub fn nodal(s: Vec<f64>) -> Self {
        let n = s.len();
        assert!(n > 0 && n % 3 == 0, "three DOFs per node");
        let mut lu = BandLu::new(n, 5, 5);
        lu.scale = s;
        lu.nodal = true;
        lu.rdiag = vec![0.0; n];
        lu.ipiv = (0..n).collect();
        lu
    }

    /// Starts an assembly of a nodal matrix ([`BandLu::nodal`]) element by element: the
    /// only way to write element blocks (see [`Assembly`]). The blocks of node j + 1 are
    /// written and those of node j's diagonal block added (element j − 1 wrote them), so
    /// no clearing pass is needed; the band is cleared first only if a pivoted LU filled it.
    #[inline(always)]
    pub fn assembly(&mut self) -> Assembly<'_> {
        assert!(self.nodal, "for nodal matrices");
        self.spent = false;
        Assembly { lu: self, next: 0 }
    }

    /// Writes element j's block; called by [`Assembly::push`] only, for j = 0, 1, … in
    /// order (element 0 starts an assembly).
    #[inline(always)]
    fn put_element(&mut self, j: usize, g: &[[f64; 6]; 6]) {
        // entry (row b + p, column b + q) of rows b … b+5 lies at p·15 + q + 5 of their block
        if j == 0 {
            if self.fill_dirty {
                self.clear();
            }
            let blk: &mut [f64; 48] = (&mut self.ab[..48]).try_into().unwrap();
            for p in 0..3 {
                for q in 0..3 {
                    blk[p * 15 + 5 + q] = g[3 + p][3 + q];
                }
            }
        } else {
            let b = 3 * j - 3;
            let blk: &mut [f64; 96] = (&mut self.ab[16 * b..16 * b + 96]).try_into().unwrap();
            for p in 0..3 {
                for q in 0..3 {
                    blk[p * 15 + 5 + q] += g[p][q];
                }
                for q in 3..6 {
                    blk[p * 15 + 5 + q] = g[p][q];
                }
            }
            for p in 3..6 {
                for q in 0..6 {
                    blk[p * 15 + 5 + q] = g[p][q];
                }
            }
        }
    }

    /// Factorises a nodal matrix in place, without a copy of it: without interchanges
    /// while the pivots allow (the threshold test of [`BandLu::factor`]), else with partial
    /// pivoting. See [`Factored`] for what the caller does next.
    #[inline(always)]
    pub fn factor_in_place(&mut self) -> Factored {
        assert!(self.nodal, "for nodal matrices");
        assert!(
            !self.spent,
            "a spent band (Factored::Refill) must be assembled again"
        );
        if self.try_unpivoted {
            if self.eliminate_nodal() {
                return Factored::Done;
            }
            self.try_unpivoted = false;
            self.since_retry = 0;
            self.spent = true;
            // (the band holds partial factors in its profile and zeros elsewhere)
            return Factored::Refill;
        }
        if self.factor_pivoted() {
            Factored::Done
        } else {
            Factored::Singular
        }
    }

    /// The pivoted LU of K̂'s band shape (the fallback); for a nodal matrix, after
    /// [`NODAL_RETRY`] of them the next factorisation tries without interchanges again.
    fn factor_pivoted(&mut self) -> bool {
        self.pivoted = true;
        self.fill_dirty = true;
        if self.nodal {
            self.since_retry += 1;
            if self.since_retry >= NODAL_RETRY {
                self.try_unpivoted = true;
            }
        }
        self.factor_impl::<5, 5, 16>()
    }

    /// Elimination without interchanges over the nodal profile; `false` at the first pivot
    /// below [`PIVOT_THRESHOLD`] of its column maximum, or zero, or not finite.
    #[inline(always)]
    fn eliminate_nodal(&mut self) -> bool {
        if self.pivoted {
            // a pivoted LU ran before: its interchanges are stale
            for (k, p) in self.ipiv.iter_mut().enumerate() {
                *p = k;
            }
        }
        self.pivoted = false;
        let m = self.n / 3;
        let (ab, rd) = (&mut self.ab[..], &mut self.rdiag[..]);
        // every node but the last: rows 3i … 3i + 5 as one fixed block
        for i in 0..m - 1 {
            let blk: &mut [f64; 96] = (&mut ab[48 * i..48 * i + 96]).try_into().unwrap();
            let r: &mut [f64; 3] = (&mut rd[3 * i..3 * i + 3]).try_into().unwrap();
            if !(nodal_column::<6, 0, 96>(blk, &mut r[0])
                && nodal_column::<6, 1, 96>(blk, &mut r[1])
                && nodal_column::<6, 2, 96>(blk, &mut r[2]))
            {
                return false;
            }
        }
        let i = m - 1;
        let blk: &mut [f64; 48] = (&mut ab[48 * i..48 * i + 48]).try_into().unwrap();
        let r: &mut [f64; 3] = (&mut rd[3 * i..3 * i + 3]).try_into().unwrap();
        nodal_column::<3, 0, 48>(blk, &mut r[0])
            && nodal_column::<3, 1, 48>(blk, &mut r[1])
            && nodal_column::<3, 2, 48>(blk, &mut r[2])
    }

    /// The substitutions of a nodal elimination without interchanges (b scaled already):
    /// row 3i + a of L has 3 + a entries left of its diagonal, row 3i + a of U 5 − a right
    /// of it (2 − a at the last node).
    ///
    /// Nodes before `first` hold zeros in b (a unit vector's leading zeros): their forward
    /// rows are skipped.
    #[inline(always)]
    fn solve_nodal(&self, b: &mut [f64], first: usize) {
        let m = self.n / 3;
        let (ab, rd) = (&self.ab[..], &self.rdiag[..]);
        let b = &mut b[..self.n];
        // L y = b, by rows: entry (3i + a, 3i − 3 + t) at row 3i + a's offset 2 − a + t
        if first == 0 {
            let x: &mut [f64; 3] = (&mut b[..3]).try_into().unwrap();
            let rows: &[f64; 48] = ab[..48].try_into().unwrap();
            x[1] -= rows[16 + 5 - 1] * x[0];
            x[2] -= rows[32 + 5 - 2] * x[0] + rows[32 + 5 - 1] * x[1];
        }
        for i in first.max(1)..m {
            let x: &mut [f64; 6] = (&mut b[3 * i - 3..3 * i + 3]).try_into().unwrap();
            let rows: &[f64; 48] = ab[48 * i..48 * i + 48].try_into().unwrap();
            forward_row::<0>(rows, x);
            forward_row::<1>(rows, x);
            forward_row::<2>(rows, x);
        }
        // U x = y, by rows from the last: entry (k, k + 1 + t) at row k's offset 6 + t
        {
            let i = m - 1;
            let x: &mut [f64; 3] = (&mut b[3 * i..3 * i + 3]).try_into().unwrap();
            let rows: &[f64; 48] = ab[48 * i..48 * i + 48].try_into().unwrap();
            let r: &[f64; 3] = rd[3 * i..3 * i + 3].try_into().unwrap();
            x[2] *= r[2];
            x[1] = (x[1] - rows[16 + 6] * x[2]) * r[1];
            x[0] = (x[0] - rows[6] * x[1] - rows[7] * x[2]) * r[0];
        }
        for i in (0..m - 1).rev() {
            let x: &mut [f64; 6] = (&mut b[3 * i..3 * i + 6]).try_into().unwrap();
            let rows: &[f64; 48] = ab[48 * i..48 * i + 48].try_into().unwrap();
            let r: &[f64; 3] = rd[3 * i..3 * i + 3].try_into().unwrap();
            backward_row::<2>(rows, r[2], x);
            backward_row::<1>(rows, r[1], x);
            backward_row::<0>(rows, r[0], x);
        }
    }
    fn scale_vector(&self, b: &mut [f64]) {
        for (x, s) in b.iter_mut().zip(&self.scale) {
            *x *= s;
        }
    }
    /// Whether the last [`BandLu::factor`] fell back to row interchanges.
    pub fn pivoted(&self) -> bool {
        self.pivoted
    }
    /// Dimension.
    pub fn n(&self) -> usize {
        self.n
    }
    /// Sets every entry to zero (before a new assembly). Only the band `kl + ku + 1` wide
    /// is written unless a pivoted factorisation has filled the columns beyond it.
    pub fn clear(&mut self) {
        self.spent = false;
        if self.fill_dirty {
            self.ab.fill(0.0);
            self.fill_dirty = false;
        } else {
            let used = self.kl + self.ku + 1;
            for row in self.ab.chunks_exact_mut(self.width) {
                row[..used].fill(0.0);
            }
        }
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
        if self.kl != 5 || self.ku != 5 {
            self.pivoted = true;
            self.fill_dirty = true;
            return self.factor_impl::<0, 0, 0>();
        }
        // K̂'s shape: without interchanges where the pivots allow, the interior columns
        // with compile-time trip counts; else, from a copy of the band, pivoted
        if self.try_unpivoted {
            self.backup.clear();
            self.backup.extend(
                self.ab
                    .chunks_exact(16)
                    .map(|r| -> [f64; 11] { r[..11].try_into().unwrap() }),
            );
            let ok = if self.nodal {
                self.eliminate_nodal()
            } else {
                self.pivoted = false;
                self.factor_unpivoted::<5, 5, 16, 96>()
            };
            if ok {
                return true;
            }
            // (the fill columns are still zero: the elimination does not touch them)
            for (r, saved) in self.ab.chunks_exact_mut(16).zip(&self.backup) {
                r[..11].copy_from_slice(saved);
            }
            self.try_unpivoted = false;
            self.since_retry = 0;
        }
        self.factor_pivoted()
    }

    /// LU without interchanges; `false` (the factors then unusable) at the first pivot
    /// below [`PIVOT_THRESHOLD`] of its column maximum, or zero, or not finite.
    #[inline(always)]
    fn factor_unpivoted<const KL: usize, const KU: usize, const W: usize, const B: usize>(
        &mut self,
    ) -> bool {
        debug_assert_eq!(B, (KL + 1) * W);
        let n = self.n;
        let ab = &mut self.ab[..];
        let accept =
            |pivot: f64, colmax: f64| pivot.abs() >= PIVOT_THRESHOLD * colmax && pivot != 0.0;
        let interior = n.saturating_sub(KL.max(KU));
        for k in 0..interior {
            // rows k … k+KL as one fixed-size block: constant offsets, no bounds checks
            let blk: &mut [f64; B] = (&mut ab[k * W..k * W + B]).try_into().unwrap();
            let pivot = blk[KL];
            let mut colmax = pivot.abs();
            for d in 1..=KL {
                colmax = colmax.max(blk[d * W + KL - d].abs());
            }
            // (a NaN pivot or column fails the test too)
            if !accept(pivot, colmax) || !colmax.is_finite() {
                return false;
            }
            let inv = 1.0 / pivot;
            let mut urow = [0.0; KU];
            urow.copy_from_slice(&blk[KL + 1..KL + 1 + KU]);
            for d in 1..=KL {
                let lik = blk[d * W + KL - d] * inv;
                blk[d * W + KL - d] = lik;
                for m in 0..KU {
                    blk[d * W + KL - d + 1 + m] -= lik * urow[m];
                }
            }
            self.ipiv[k] = k;
            self.uext[k] = k + KU;
        }
        for k in interior..n {
            let last_row = (k + KL).min(n - 1);
            let hi = (k + KU).min(n - 1);
            let pivot = ab[k * W + KL];
            let mut colmax = pivot.abs();
            for i in k + 1..=last_row {
                colmax = colmax.max(ab[i * W + (k + KL - i)].abs());
            }
            if !accept(pivot, colmax) || !colmax.is_finite() {
                return false;
            }
            let inv = 1.0 / pivot;
            let len = hi - k;
            for i in k + 1..=last_row {
                let (head, tail) = ab.split_at_mut(i * W);
                let pivot_row = &head[k * W + KL + 1..k * W + KL + 1 + len];
                let row = &mut tail[KL + k - i..KL + k - i + 1 + len];
                let lik = row[0] * inv;
                row[0] = lik;
                for (x, u) in row[1..].iter_mut().zip(pivot_row) {
                    *x -= lik * u;
                }
            }
            self.ipiv[k] = k;
            self.uext[k] = hi;
        }
        true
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
    #[inline(always)]
    pub fn solve(&self, b: &mut [f64]) {
        let scaled = !self.scale.is_empty();
        if scaled {
            self.scale_vector(b);
        }
        if self.nodal && !self.pivoted {
            self.solve_nodal(b, 0);
        } else if !self.pivoted && self.kl == 5 && self.ku == 5 {
            self.solve_unpivoted::<5, 5, 16, 96>(b);
        } else {
            self.solve_pivoted(b);
        }
        if scaled {
            self.scale_vector(b);
        }
    }

    /// Column k of A⁻¹ into `x` (after [`BandLu::factor`]): a solve with the unit vector
    /// e_k, whose leading zeros the forward substitution of a nodal factorisation skips.
    #[inline(always)]
    pub fn solve_unit(&self, k: usize, x: &mut [f64]) {
        x.fill(0.0);
        x[k] = 1.0;
        if self.nodal && !self.pivoted {
            // (scaled: S e_k = s_k e_k in, S x out)
            x[k] = self.scale[k];
            self.solve_nodal(x, k / 3);
            self.scale_vector(x);
        } else {
            self.solve(x);
        }
    }

    /// The substitutions of a factorisation without interchanges: both triangles have
    /// half-bandwidth 5, the interior rows run on fixed-width kernels.
    #[inline(always)]
    fn solve_unpivoted<const KL: usize, const KU: usize, const W: usize, const B: usize>(
        &self,
        b: &mut [f64],
    ) {
        let n = self.n;
        let ab = &self.ab[..];
        let b = &mut b[..n];
        let interior = n.saturating_sub(KL.max(KU));
        for k in 0..interior {
            let bk = b[k];
            let blk: &[f64; B] = ab[k * W..k * W + B].try_into().unwrap();
            let dst: &mut [f64; KL] = (&mut b[k + 1..k + 1 + KL]).try_into().unwrap();
            for d in 1..=KL {
                dst[d - 1] -= blk[d * W + KL - d] * bk;
            }
        }
        for k in interior..n {
            let bk = b[k];
            for i in k + 1..n {
                b[i] -= ab[i * W + (k + KL - i)] * bk;
            }
        }
        for k in (interior..n).rev() {
            let mut s = b[k];
            for j in k + 1..n {
                s -= ab[k * W + KL + j - k] * b[j];
            }
            b[k] = s / ab[k * W + KL];
        }
        for k in (0..interior).rev() {
            let row: &[f64; KU] = ab[k * W + KL + 1..k * W + KL + 1 + KU].try_into().unwrap();
            let x: &[f64; KU] = b[k + 1..k + 1 + KU].try_into().unwrap();
            let mut s = b[k];
            for m in 0..KU {
                s -= row[m] * x[m];
            }
            b[k] = s / ab[k * W + KL];
        }
    }

    fn solve_pivoted(&self, b: &mut [f64]) {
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
        let scaled = !self.scale.is_empty();
        if scaled {
            self.scale_vector(b);
        }
        self.solve_transpose_unscaled(b);
        if scaled {
            self.scale_vector(b);
        }
    }

    fn solve_transpose_unscaled(&self, b: &mut [f64]) {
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

/// Column A of a node's rows in a nodal elimination (N = 6 rows: the node's and the next
/// node's; N = 3 at the last node): the pivot test, the reciprocal pivot and the update
/// of rows and columns A + 1 … N − 1, all with compile-time offsets (entry (r, c) of the
/// block at r·15 + c + 5).
#[inline(always)]
fn nodal_column<const N: usize, const A: usize, const B: usize>(
    blk: &mut [f64; B],
    rdiag: &mut f64,
) -> bool {
    let at = |r: usize, c: usize| r * 15 + c + 5;
    let pivot = blk[at(A, A)];
    let mut colmax = pivot.abs();
    for r in A + 1..N {
        colmax = colmax.max(blk[at(r, A)].abs());
    }
    // (a NaN pivot or column fails the test too)
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    let fails = !(pivot.abs() >= PIVOT_THRESHOLD * colmax);
    if fails || pivot == 0.0 || !colmax.is_finite() {
        return false;
    }
    let inv = 1.0 / pivot;
    *rdiag = inv;
    let mut u = [0.0; 5];
    for c in A + 1..N {
        u[c - A - 1] = blk[at(A, c)];
    }
    // the row updates two columns at a time (`lanes`: each entry's a − l·u as before)
    let up: [P; 2] = std::array::from_fn(|k| P::new(u[2 * k], u[(2 * k + 1).min(4)]));
    for r in A + 1..N {
        let l = blk[at(r, A)] * inv;
        blk[at(r, A)] = l;
        let pl = P::splat(l);
        let mut c = A + 1;
        while c + 1 < N {
            let i = at(r, c);
            let x: &mut [f64; 2] = (&mut blk[i..i + 2]).try_into().unwrap();
            (P::get(x) - pl * up[(c - A - 1) / 2]).put(x);
            c += 2;
        }
        if c < N {
            blk[at(r, c)] -= l * u[c - A - 1];
        }
    }
    true
}

/// Row 3i + A of L y = b for a node i ≥ 1 (`x` = b over nodes i − 1 and i, `rows` node
/// i's three band rows).
#[inline(always)]
fn forward_row<const A: usize>(rows: &[f64; 48], x: &mut [f64; 6]) {
    let o = A * 16 + 2 - A;
    let mut s = x[3 + A];
    for t in 0..3 + A {
        s -= rows[o + t] * x[t];
    }
    x[3 + A] = s;
}

/// Row 3i + A of U x = y for a node i before the last (`x` over nodes i and i + 1).
#[inline(always)]
fn backward_row<const A: usize>(rows: &[f64; 48], rdiag: f64, x: &mut [f64; 6]) {
    let o = A * 16 + 6;
    let mut s = x[A];
    for t in 0..5 - A {
        s -= rows[o + t] * x[A + 1 + t];
    }
    x[A] = s * rdiag;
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

    /// A band matrix with a strong diagonal (no interchange needed) or a weak one.
    fn random_band(n: usize, diag: f64, seed: u64) -> (BandLu, Vec<Vec<f64>>) {
        let (kl, ku) = (5, 5);
        let mut seed = seed;
        let mut a = BandLu::new(n, kl, ku);
        let mut dense = vec![vec![0.0; n]; n];
        for i in 0..n {
            for j in i.saturating_sub(kl)..=(i + ku).min(n - 1) {
                let v = lcg(&mut seed) + if i == j { diag } else { 0.0 };
                a.add(i, j, v);
                dense[i][j] = v;
            }
        }
        (a, dense)
    }

    #[test]
    fn interchanges_only_where_a_pivot_is_too_small() {
        for &n in &[1usize, 3, 6, 11, 30, 200] {
            // diagonally dominant: eliminated without interchanges, exact residuals
            let (a, dense) = random_band(n, 12.0, 7 + n as u64);
            let mut lu = a.clone();
            assert!(lu.factor() && !lu.pivoted(), "n = {n}");
            let b: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
            let (mut x, mut xt) = (b.clone(), b.clone());
            lu.solve(&mut x);
            lu.solve_transpose(&mut xt);
            for i in 0..n {
                let r: f64 = (0..n).map(|j| dense[i][j] * x[j]).sum::<f64>() - b[i];
                let rt: f64 = (0..n).map(|j| dense[j][i] * xt[j]).sum::<f64>() - b[i];
                assert!(
                    r.abs() < 1e-13 && rt.abs() < 1e-13,
                    "n={n} i={i} r={r} rt={rt}"
                );
            }
        }
        // a zero leading pivot with a non-zero column below: the fallback must pivot
        let mut a = BandLu::new(4, 5, 5);
        for (i, j, v) in [
            (0, 1, 1.0),
            (1, 0, 1.0),
            (1, 1, 1.0),
            (2, 2, 2.0),
            (3, 3, 3.0),
            (2, 3, 1.0),
        ] {
            a.add(i, j, v);
        }
        assert!(a.factor() && a.pivoted());
        let mut x = vec![1.0, 2.0, 3.0, 4.0];
        a.solve(&mut x);
        // [0 1 0 0; 1 1 0 0; 0 0 2 1; 0 0 0 3] x = (1, 2, 3, 4)
        let want = [1.0, 1.0, (3.0 - 4.0 / 3.0) / 2.0, 4.0 / 3.0];
        for i in 0..4 {
            assert!((x[i] - want[i]).abs() < 1e-15, "{x:?}");
        }
    }

    #[test]
    fn scaled_rotations_keep_fine_meshes_without_interchanges() {
        use crate::spec::Simulation;
        use crate::step::Stepper;
        let mut p = crate::Pipe::lin_tsai_1997();
        p.n_elements = 1000;
        let st = Stepper::new(&Simulation::paper(p, 22.0, 1)).unwrap();
        let n = st.band_workspace().n();
        let geom = vec![0.0; n];
        // the step's matrix: S K̂ S, rotations as l·θ
        let mut scaled = st.band_workspace();
        st.effective_stiffness(&geom, &mut scaled);
        let l = 0.6858 / 1000.0;
        let s: Vec<f64> = (0..n)
            .map(|i| if i % 3 == 2 { 1.0 / l } else { 1.0 })
            .collect();
        // K̂ itself, in raw units and plain band storage
        let mut raw = BandLu::new(n, 5, 5);
        for i in 0..n {
            for j in i.saturating_sub(5)..=(i + 5).min(n - 1) {
                raw.add(i, j, scaled.get(i, j) / (s[i] * s[j]));
            }
        }
        let (a, mut lu_raw, mut lu_s) = (raw.clone(), raw, scaled);
        assert!(
            lu_raw.factor() && lu_raw.pivoted(),
            "raw units need interchanges at 1000 elements"
        );
        assert!(lu_s.factor() && !lu_s.pivoted(), "scaled, they do not");
        let b: Vec<f64> = (0..n).map(|i| ((i * 7) as f64).cos()).collect();
        let (mut x, mut xt) = (b.clone(), b.clone());
        lu_s.solve(&mut x);
        lu_s.solve_transpose(&mut xt);
        let mut ax = vec![0.0; n];
        a.matvec(&x, &mut ax);
        // normwise backward error |Ax − b| / (‖A‖ ‖x‖ + ‖b‖) at the level of rounding
        let anorm = (0..n)
            .map(|i| {
                (i.saturating_sub(5)..=(i + 5).min(n - 1))
                    .map(|j| a.get(i, j).abs())
                    .sum::<f64>()
            })
            .fold(0.0_f64, f64::max);
        let inf = |v: &[f64]| v.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        let err = ax
            .iter()
            .zip(&b)
            .fold(0.0_f64, |m, (p, q)| m.max((p - q).abs()));
        let backward = err / (anorm * inf(&x) + inf(&b));
        assert!(backward < 1e-14, "backward error {backward}");
        // and the transpose solve (K̂ is not symmetric with flow)
        let atx: Vec<f64> = (0..n)
            .map(|j| {
                (j.saturating_sub(5)..=(j + 5).min(n - 1))
                    .map(|i| a.get(i, j) * xt[i])
                    .sum()
            })
            .collect();
        let err_t = atx
            .iter()
            .zip(&b)
            .fold(0.0_f64, |m, (p, q)| m.max((p - q).abs()));
        assert!(
            err_t / (anorm * inf(&xt) + inf(&b)) < 1e-14,
            "transpose backward error {err_t}"
        );
    }

    /// A random matrix of the nodal profile (rows 3i + a coupled to nodes i − 1, i, i + 1
    /// only), dense copy beside it; `weak` nodes get a near-zero leading pivot.
    fn random_nodal(m: usize, diag: f64, weak: &[usize], seed: u64) -> (BandLu, Vec<Vec<f64>>) {
        let n = 3 * m;
        let mut seed = seed;
        let mut a = BandLu::nodal(vec![1.0; n]);
        let mut dense = vec![vec![0.0; n]; n];
        for i in 0..n {
            let node = i / 3;
            for j in (3 * node).saturating_sub(3)..(3 * node + 6).min(n) {
                let mut v = lcg(&mut seed) + if i == j { diag } else { 0.0 };
                if i == j && i % 3 == 0 && weak.contains(&node) {
                    v = 1e-9;
                }
                a.add(i, j, v);
                dense[i][j] = v;
            }
        }
        (a, dense)
    }

    fn residual(dense: &[Vec<f64>], x: &[f64], b: &[f64], transpose: bool) -> f64 {
        let n = b.len();
        (0..n)
            .map(|i| {
                let ax: f64 = (0..n)
                    .map(|j| if transpose { dense[j][i] } else { dense[i][j] } * x[j])
                    .sum();
                (ax - b[i]).abs()
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn nodal_profile_elimination_solves_without_interchanges() {
        for m in [1usize, 2, 3, 10, 40] {
            let (a, dense) = random_nodal(m, 12.0, &[], 3 + m as u64);
            let b: Vec<f64> = (0..3 * m).map(|i| (0.3 * i as f64).cos()).collect();
            for in_place in [false, true] {
                let mut lu = a.clone();
                if in_place {
                    assert_eq!(lu.factor_in_place(), Factored::Done);
                } else {
                    assert!(lu.factor());
                }
                assert!(!lu.pivoted(), "m = {m}");
                let (mut x, mut xt) = (b.clone(), b.clone());
                lu.solve(&mut x);
                lu.solve_transpose(&mut xt);
                let (r, rt) = (
                    residual(&dense, &x, &b, false),
                    residual(&dense, &xt, &b, true),
                );
                assert!(r < 1e-13 && rt < 1e-13, "m = {m}: {r:e} {rt:e}");
                // the columns of A⁻¹
                let mut col = vec![0.0; 3 * m];
                for k in 0..3 * m {
                    lu.solve_unit(k, &mut col);
                    let e: Vec<f64> = (0..3 * m).map(|i| f64::from(u8::from(i == k))).collect();
                    let r = residual(&dense, &col, &e, false);
                    assert!(r < 1e-13, "m = {m}, column {k}: {r:e}");
                }
            }
        }
    }

    #[test]
    fn nodal_fallback_pivots_after_a_refill_and_retries_later() {
        let m = 12;
        let (a, dense) = random_nodal(m, 3.0, &[0], 99);
        let b: Vec<f64> = (0..3 * m).map(|i| (i as f64).sin()).collect();
        // in place: the small pivot spends the matrix; refilled, the pivoted LU solves it
        let mut lu = a.clone();
        assert_eq!(lu.factor_in_place(), Factored::Refill);
        lu = {
            // refill as an assembler would: the same entries again, over the spent band
            let mut again = lu.clone();
            again.spent = false; // (what starting an assembly does)
            for i in 0..3 * m {
                for j in i.saturating_sub(5)..=(i + 5).min(3 * m - 1) {
                    let v = a.get(i, j);
                    let k = again.idx(i, j);
                    again.ab[k] = v;
                }
            }
            again
        };
        assert_eq!(lu.factor_in_place(), Factored::Done);
        assert!(lu.pivoted());
        let mut x = b.clone();
        lu.solve(&mut x);
        let r = residual(&dense, &x, &b, false);
        assert!(r < 1e-12, "pivoted residual {r:e}");
        // with a copy (`factor`), the same fallback without a refill
        let mut lu2 = a.clone();
        assert!(lu2.factor() && lu2.pivoted());
        let mut x2 = b.clone();
        lu2.solve(&mut x2);
        assert!(residual(&dense, &x2, &b, false) < 1e-12);
        // after NODAL_RETRY pivoted factorisations the cheaper elimination is tried again:
        // on a well-conditioned matrix it then succeeds without interchanges
        let (good, dense_good) = random_nodal(m, 12.0, &[], 5);
        let mut tries = 0;
        loop {
            let mut next = good.clone();
            next.try_unpivoted = lu.try_unpivoted;
            next.since_retry = lu.since_retry;
            next.pivoted = lu.pivoted;
            lu = next;
            match lu.factor_in_place() {
                Factored::Done if !lu.pivoted() => break,
                Factored::Done => tries += 1,
                other => panic!("{other:?}"),
            }
            assert!(tries <= NODAL_RETRY, "never retried");
        }
        assert_eq!(tries + 1, NODAL_RETRY);
        let mut x3 = b.clone();
        lu.solve(&mut x3);
        assert!(residual(&dense_good, &x3, &b, false) < 1e-13);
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
