//! Element vectors and split element matrices in pair layout, for the per-step element
//! pass of the run diagnostics ([`super::Stepper::balance`]).
//!
//! ```text
//! Vec6 order      (u1, w1, θ1, u2, w2, θ2)
//! pair layout     a = (u1, u2),  w = (w1, w2),  t = (θ1, θ2)
//! ```
//! In pair layout the rotation (2b) of both nodes, the differences and sums of element
//! vectors and the products of a split matrix (axial 2 × 2, bending 4 × 4 blocks:
//! [`crate::model::element::Split`]) are operations on pairs, each lane with the scalar
//! code's operations in its order, so the numbers are the scalar code's to the bit (Rust
//! never fuses a · b + c). On x86-64 a pair is an SSE2 register (SSE2 is part of the
//! baseline target, so every code path has it); elsewhere two `f64`.

use crate::model::element::{Mat6, Vec6};

use crate::numerics::lanes::P;

/// An element vector in pair layout (module docs).
#[derive(Clone, Copy)]
pub struct Local {
    /// (u1, u2).
    pub a: P,
    /// (w1, w2).
    pub w: P,
    /// (θ1, θ2).
    pub t: P,
}

impl std::ops::Add for Local {
    type Output = Local;
    #[inline(always)]
    fn add(self, b: Local) -> Local {
        Local {
            a: self.a + b.a,
            w: self.w + b.w,
            t: self.t + b.t,
        }
    }
}

impl std::ops::Sub for Local {
    type Output = Local;
    #[inline(always)]
    fn sub(self, b: Local) -> Local {
        Local {
            a: self.a - b.a,
            w: self.w - b.w,
            t: self.t - b.t,
        }
    }
}

impl Local {
    /// From Vec6 order.
    #[inline(always)]
    pub fn from_vec6(x: &Vec6) -> Local {
        Local {
            a: P::new(x[0], x[3]),
            w: P::new(x[1], x[4]),
            t: P::new(x[2], x[5]),
        }
    }
    /// To Vec6 order.
    #[inline(always)]
    pub fn to_vec6(self) -> Vec6 {
        [
            self.a.lo(),
            self.w.lo(),
            self.t.lo(),
            self.a.hi(),
            self.w.hi(),
            self.t.hi(),
        ]
    }
    /// Element j's six DOFs of a global vector over nodes 1 … n (zeros at the clamped
    /// root), as [`crate::model::assembly::Model::gather_dofs`].
    #[inline(always)]
    pub fn dofs(x: &[f64], j: usize) -> Local {
        if j == 0 {
            let n: &[f64; 3] = x[..3].try_into().unwrap();
            Local {
                a: P::new(0.0, n[0]),
                w: P::new(0.0, n[1]),
                t: P::new(0.0, n[2]),
            }
        } else {
            let n: &[f64; 6] = x[3 * j - 3..3 * j + 3].try_into().unwrap();
            Local::from_vec6(n)
        }
    }
    /// T x for a global element vector x, `c`, `s`, `ns` = cos θ, sin θ, −sin θ splat
    /// ([`crate::model::transform::to_local`]).
    #[inline(always)]
    pub fn to_local(self, c: P, s: P, ns: P) -> Local {
        Local {
            a: c * self.a + s * self.w,
            w: ns * self.a + c * self.w,
            t: self.t,
        }
    }
    /// Tᵀ y for a local element vector y ([`crate::model::transform::to_global`]).
    #[inline(always)]
    pub fn to_global(self, c: P, s: P) -> Local {
        Local {
            a: c * self.a - s * self.w,
            w: s * self.a + c * self.w,
            t: self.t,
        }
    }
    /// perp(y) = (y1, −y0, 0, y4, −y3, 0) ([`super::pass::perp`]).
    #[inline(always)]
    pub fn perp(self) -> Local {
        Local {
            a: self.w,
            w: self.a.negated(),
            t: P::zero(),
        }
    }
    /// xᵀy summed as ((x0y0 + x1y1) + (x2y2 + x3y3)) + (x4y4 + x5y5) in Vec6 order.
    #[inline(always)]
    pub fn dot(self, y: Local) -> f64 {
        let (pa, pw, pt) = (self.a * y.a, self.w * y.w, self.t * y.t);
        // (p0, p2) + (p1, p3), and (p4, p5)
        let s = P::los(pa, pt) + P::lo_hi(pw, pa);
        let z = P::his(pw, pt);
        (s.lo() + s.hi()) + (z.lo() + z.hi())
    }
}

/// A split element matrix ([`crate::model::element::is_split`]) for products in pair
/// layout, with the sums of [`crate::model::element::Split::mul`] in its order (16-byte
/// aligned, so that each pair is one aligned load).
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(16))]
pub struct PairSplit {
    /// (a00, a30), (a03, a33).
    axial: [[f64; 2]; 2],
    /// Column k of the bending block (k over w1, θ1, w2, θ2) on rows (w1, w2) …
    w: [[f64; 2]; 4],
    /// … and on rows (θ1, θ2).
    t: [[f64; 2]; 4],
}

impl PairSplit {
    /// The pair form of a split matrix `a`.
    pub fn new(a: &Mat6) -> Self {
        const B: [usize; 4] = [1, 2, 4, 5];
        PairSplit {
            axial: [[a[0][0], a[3][0]], [a[0][3], a[3][3]]],
            w: std::array::from_fn(|k| [a[1][B[k]], a[4][B[k]]]),
            t: std::array::from_fn(|k| [a[2][B[k]], a[5][B[k]]]),
        }
    }
    /// a x.
    #[inline(always)]
    pub fn mul(&self, x: &Local) -> Local {
        let p = |c: &[f64; 2]| P::new(c[0], c[1]);
        let a = p(&self.axial[0]) * x.a.dup_lo() + p(&self.axial[1]) * x.a.dup_hi();
        let xb = [x.w.dup_lo(), x.t.dup_lo(), x.w.dup_hi(), x.t.dup_hi()];
        let (mut w, mut t) = (P::zero(), P::zero());
        for k in 0..4 {
            w = w + p(&self.w[k]) * xb[k];
            t = t + p(&self.t[k]) * xb[k];
        }
        Local { a, w, t }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::element::{mass, pipe_stiffness, Split};
    use crate::model::transform::{to_global, to_local};

    /// The pair-layout operations give the scalar code's numbers to the bit.
    #[test]
    fn pair_layout_matches_the_scalar_operations_bit_for_bit() {
        let x = [0.3, -1.2, 0.7, 2.1, -0.4, 0.05];
        let y = [1.1e-3, 7.0, -0.25, 3.3, 0.9, -2.0];
        let lx = Local::from_vec6(&x);
        for a in [mass(0.06858, 1.7), pipe_stiffness(0.06858, 2.0e6, 3.5)] {
            let s = Split::new(&a).unwrap();
            assert_eq!(PairSplit::new(&a).mul(&lx).to_vec6(), s.mul(&x));
        }
        let (c, s) = (0.8f64.cos(), 0.8f64.sin());
        let (pc, ps, pn) = (P::splat(c), P::splat(s), P::splat(-s));
        assert_eq!(lx.to_local(pc, ps, pn).to_vec6(), to_local(c, s, &x));
        assert_eq!(lx.to_global(pc, ps).to_vec6(), to_global(c, s, &x));
        let dot =
            (x[0] * y[0] + x[1] * y[1]) + (x[2] * y[2] + x[3] * y[3]) + (x[4] * y[4] + x[5] * y[5]);
        assert_eq!(lx.dot(Local::from_vec6(&y)).to_bits(), dot.to_bits());
        assert_eq!(lx.perp().to_vec6(), crate::step::pass::perp(&x));
        let g: Vec<f64> = (1..=9).map(|i| i as f64 * 0.1).collect();
        for j in 0..3 {
            let d = crate::model::assembly::Model::gather_dofs(&g, j);
            assert_eq!(Local::dofs(&g, j).to_vec6(), d);
        }
    }
}
