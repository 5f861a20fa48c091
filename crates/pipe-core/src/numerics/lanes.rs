//! Pairs of `f64` lanes: on x86-64 an SSE2 register (SSE2 is part of the baseline target,
//! so every code path has it), elsewhere two `f64`. Each operation is the scalar one in
//! each lane, so code on pairs gives the scalar code's numbers to the bit (Rust never
//! fuses a · b + c). Used where an element pass runs two lanes at a time (the run
//! diagnostics' pass and filters) and for the row updates of the band elimination.

#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
mod imp {
    use super::L2;
    use std::arch::x86_64::{
        __m128d, _mm_add_pd, _mm_andnot_pd, _mm_cvtsd_f64, _mm_load_pd, _mm_loadu_pd, _mm_max_pd,
        _mm_move_sd, _mm_mul_pd, _mm_set1_pd, _mm_set_pd, _mm_setzero_pd, _mm_shuffle_pd,
        _mm_storeu_pd, _mm_sub_pd, _mm_unpackhi_pd, _mm_unpacklo_pd, _mm_xor_pd,
    };

    /// Two lanes (lo, hi).
    #[derive(Clone, Copy)]
    pub struct P(__m128d);

    // SAFETY (every `unsafe` block of this module): the intrinsics need SSE2 only, which
    // the build target enables (the module's cfg); none touches memory but `load`, which
    // reads the two `f64` of an `L2` (16-byte aligned by its type), and `get`, `put`,
    // which read and write the two `f64` of a `[f64; 2]` (unaligned access).
    impl P {
        /// (`x[0]`, `x[1]`).
        #[inline(always)]
        pub fn get(x: &[f64; 2]) -> P {
            P(unsafe { _mm_loadu_pd(x.as_ptr()) })
        }
        /// Stores (lo, hi) in `x[0]`, `x[1]`.
        #[inline(always)]
        pub fn put(self, x: &mut [f64; 2]) {
            unsafe { _mm_storeu_pd(x.as_mut_ptr(), self.0) }
        }
        /// The pair stored in `x`.
        #[inline(always)]
        pub fn load(x: &L2) -> P {
            P(unsafe { _mm_load_pd(x.0.as_ptr()) })
        }
        /// |x| in each lane (exact).
        #[inline(always)]
        pub fn abs(self) -> P {
            P(unsafe { _mm_andnot_pd(_mm_set1_pd(-0.0), self.0) })
        }
        /// (lo, hi).
        #[inline(always)]
        pub fn new(lo: f64, hi: f64) -> P {
            P(unsafe { _mm_set_pd(hi, lo) })
        }
        /// (x, x).
        #[inline(always)]
        pub fn splat(x: f64) -> P {
            P(unsafe { _mm_set1_pd(x) })
        }
        /// (0, 0).
        #[inline(always)]
        pub fn zero() -> P {
            P(unsafe { _mm_setzero_pd() })
        }
        /// The low lane.
        #[inline(always)]
        pub fn lo(self) -> f64 {
            unsafe { _mm_cvtsd_f64(self.0) }
        }
        /// The high lane.
        #[inline(always)]
        pub fn hi(self) -> f64 {
            unsafe { _mm_cvtsd_f64(_mm_unpackhi_pd(self.0, self.0)) }
        }
        /// (lo, lo).
        #[inline(always)]
        pub fn dup_lo(self) -> P {
            P(unsafe { _mm_unpacklo_pd(self.0, self.0) })
        }
        /// (hi, hi).
        #[inline(always)]
        pub fn dup_hi(self) -> P {
            P(unsafe { _mm_unpackhi_pd(self.0, self.0) })
        }
        /// (a.lo, b.lo).
        #[inline(always)]
        pub fn los(a: P, b: P) -> P {
            P(unsafe { _mm_unpacklo_pd(a.0, b.0) })
        }
        /// (a.hi, b.hi).
        #[inline(always)]
        pub fn his(a: P, b: P) -> P {
            P(unsafe { _mm_unpackhi_pd(a.0, b.0) })
        }
        /// (a.lo, b.hi).
        #[inline(always)]
        pub fn lo_hi(a: P, b: P) -> P {
            P(unsafe { _mm_move_sd(b.0, a.0) })
        }
        /// (a.hi, b.lo).
        #[inline(always)]
        pub fn hi_lo(a: P, b: P) -> P {
            P(unsafe { _mm_shuffle_pd::<0b01>(a.0, b.0) })
        }
        /// In each lane x where x > self, else self (a NaN x leaves self).
        #[inline(always)]
        pub fn at_least(self, x: P) -> P {
            P(unsafe { _mm_max_pd(x.0, self.0) })
        }
        /// The sign flipped (exact).
        #[inline(always)]
        pub fn negated(self) -> P {
            P(unsafe { _mm_xor_pd(self.0, _mm_set1_pd(-0.0)) })
        }
    }
    impl std::ops::Add for P {
        type Output = P;
        #[inline(always)]
        fn add(self, b: P) -> P {
            P(unsafe { _mm_add_pd(self.0, b.0) })
        }
    }
    impl std::ops::Sub for P {
        type Output = P;
        #[inline(always)]
        fn sub(self, b: P) -> P {
            P(unsafe { _mm_sub_pd(self.0, b.0) })
        }
    }
    impl std::ops::Mul for P {
        type Output = P;
        #[inline(always)]
        fn mul(self, b: P) -> P {
            P(unsafe { _mm_mul_pd(self.0, b.0) })
        }
    }
}

#[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
mod imp {
    /// Two lanes (lo, hi).
    #[derive(Clone, Copy)]
    pub struct P([f64; 2]);

    use super::L2;

    impl P {
        /// The pair stored in `x`.
        #[inline(always)]
        pub fn load(x: &L2) -> P {
            P(x.0)
        }
        /// (`x[0]`, `x[1]`).
        #[inline(always)]
        pub fn get(x: &[f64; 2]) -> P {
            P(*x)
        }
        /// Stores (lo, hi) in `x[0]`, `x[1]`.
        #[inline(always)]
        pub fn put(self, x: &mut [f64; 2]) {
            *x = self.0;
        }
        /// |x| in each lane (exact).
        #[inline(always)]
        pub fn abs(self) -> P {
            P([self.0[0].abs(), self.0[1].abs()])
        }
        /// (lo, hi).
        #[inline(always)]
        pub fn new(lo: f64, hi: f64) -> P {
            P([lo, hi])
        }
        /// (x, x).
        #[inline(always)]
        pub fn splat(x: f64) -> P {
            P([x, x])
        }
        /// (0, 0).
        #[inline(always)]
        pub fn zero() -> P {
            P([0.0, 0.0])
        }
        /// The low lane.
        #[inline(always)]
        pub fn lo(self) -> f64 {
            self.0[0]
        }
        /// The high lane.
        #[inline(always)]
        pub fn hi(self) -> f64 {
            self.0[1]
        }
        /// (lo, lo).
        #[inline(always)]
        pub fn dup_lo(self) -> P {
            P([self.0[0], self.0[0]])
        }
        /// (hi, hi).
        #[inline(always)]
        pub fn dup_hi(self) -> P {
            P([self.0[1], self.0[1]])
        }
        /// (a.lo, b.lo).
        #[inline(always)]
        pub fn los(a: P, b: P) -> P {
            P([a.0[0], b.0[0]])
        }
        /// (a.hi, b.hi).
        #[inline(always)]
        pub fn his(a: P, b: P) -> P {
            P([a.0[1], b.0[1]])
        }
        /// (a.lo, b.hi).
        #[inline(always)]
        pub fn lo_hi(a: P, b: P) -> P {
            P([a.0[0], b.0[1]])
        }
        /// (a.hi, b.lo).
        #[inline(always)]
        pub fn hi_lo(a: P, b: P) -> P {
            P([a.0[1], b.0[0]])
        }
        /// In each lane x where x > self, else self (a NaN x leaves self).
        #[inline(always)]
        pub fn at_least(self, x: P) -> P {
            let m = |a: f64, x: f64| if x > a { x } else { a };
            P([m(self.0[0], x.0[0]), m(self.0[1], x.0[1])])
        }
        /// The sign flipped (exact).
        #[inline(always)]
        pub fn negated(self) -> P {
            P([-self.0[0], -self.0[1]])
        }
    }
    impl std::ops::Add for P {
        type Output = P;
        #[inline(always)]
        fn add(self, b: P) -> P {
            P([self.0[0] + b.0[0], self.0[1] + b.0[1]])
        }
    }
    impl std::ops::Sub for P {
        type Output = P;
        #[inline(always)]
        fn sub(self, b: P) -> P {
            P([self.0[0] - b.0[0], self.0[1] - b.0[1]])
        }
    }
    impl std::ops::Mul for P {
        type Output = P;
        #[inline(always)]
        fn mul(self, b: P) -> P {
            P([self.0[0] * b.0[0], self.0[1] * b.0[1]])
        }
    }
}

pub use imp::P;

/// A pair of `f64` in memory, 16-byte aligned (one aligned load into a [`P`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C, align(16))]
pub struct L2(pub [f64; 2]);

impl L2 {
    /// (x, x).
    pub fn splat(x: f64) -> L2 {
        L2([x, x])
    }
}

impl std::fmt::Debug for P {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_tuple("P")
            .field(&self.lo())
            .field(&self.hi())
            .finish()
    }
}

impl Default for P {
    fn default() -> P {
        P::zero()
    }
}
