//! Two elements at a time: element vectors and split element matrices in element-pair
//! layout, for the per-step element pass of the run diagnostics
//! ([`super::Stepper::balance`]).
//!
//! ```text
//! Vec6 order       (u1, w1, θ1, u2, w2, θ2)
//! element pairs    (0, 1), (2, 3), …, the last element alone (with an idle lane) when
//!                  the count is odd
//! element-pair     x = [x_0, …, x_5], x_i = (component i of element j,
//! layout                                   component i of element j + 1)
//! ```
//! Every operation of the scalar pass is then one operation on pairs — a rotation (2b)
//! is four products and two sums for both elements, a split matrix product (axial 2 × 2,
//! bending 4 × 4 blocks: [`crate::model::element::Split`]) multiplies by the matrices'
//! entries stored pair by pair ([`DuoSplit`]: both elements' entries, the same one on a
//! uniform mesh) — with no shuffles and no horizontal sums: each lane does the scalar
//! code's operations in its order, so the numbers are the scalar code's to the bit (Rust
//! never fuses a · b + c). On x86-64 a pair is an SSE2 register (SSE2 is part of the
//! baseline target, so every code path has it); elsewhere two `f64`.

use crate::model::element::{Mat6, Vec6};
use crate::numerics::lanes::{L2, P};

/// Two elements' vectors in element-pair layout (module docs).
#[derive(Debug, Clone, Copy, Default)]
pub struct Duo(pub [P; 6]);

impl std::ops::Add for Duo {
    type Output = Duo;
    #[inline(always)]
    fn add(self, b: Duo) -> Duo {
        Duo(std::array::from_fn(|i| self.0[i] + b.0[i]))
    }
}

impl std::ops::Sub for Duo {
    type Output = Duo;
    #[inline(always)]
    fn sub(self, b: Duo) -> Duo {
        Duo(std::array::from_fn(|i| self.0[i] - b.0[i]))
    }
}

impl Duo {
    /// From element j's and element j + 1's vectors (Vec6 order).
    #[inline(always)]
    pub fn from_vec6s(lo: &Vec6, hi: &Vec6) -> Duo {
        Duo(std::array::from_fn(|i| P::new(lo[i], hi[i])))
    }
    /// The same vector in both lanes.
    #[inline(always)]
    pub fn splat(x: &Vec6) -> Duo {
        Duo(std::array::from_fn(|i| P::splat(x[i])))
    }
    /// One lane's vector (`hi`: element j + 1's) in Vec6 order.
    #[inline(always)]
    pub fn lane(&self, hi: bool) -> Vec6 {
        std::array::from_fn(|i| if hi { self.0[i].hi() } else { self.0[i].lo() })
    }
    /// Elements j and j + 1's six DOFs of a padded global vector `x`: three zeros (the
    /// clamped root), the values at nodes 1 … n, three zeros (the idle lane's second
    /// node), so that element j's DOFs are `x[3j .. 3j + 6]`.
    #[inline(always)]
    pub fn gather(x: &[f64], j: usize) -> Duo {
        let n: &[f64; 9] = x[3 * j..3 * j + 9].try_into().unwrap();
        Duo(std::array::from_fn(|i| P::new(n[i], n[i + 3])))
    }
    /// T x for global element vectors x, `c`, `s`, `ns` = cos θ, sin θ, −sin θ of the two
    /// elements ([`crate::model::transform::to_local`]).
    #[inline(always)]
    pub fn to_local(self, c: P, s: P, ns: P) -> Duo {
        Duo(crate::model::transform::to_local_lanes(c, s, ns, &self.0))
    }
    /// Tᵀ y for local element vectors y ([`crate::model::transform::to_global`]).
    #[inline(always)]
    pub fn to_global(self, c: P, s: P) -> Duo {
        Duo(crate::model::transform::to_global_lanes(c, s, &self.0))
    }
    /// perp(y) = (y1, −y0, 0, y4, −y3, 0) ([`super::pass::perp`]).
    #[inline(always)]
    pub fn perp(self) -> Duo {
        let y = &self.0;
        Duo([
            y[1],
            y[0].negated(),
            P::zero(),
            y[4],
            y[3].negated(),
            P::zero(),
        ])
    }
    /// xᵀy of each element, summed as ((x0y0 + x1y1) + (x2y2 + x3y3)) + (x4y4 + x5y5).
    #[inline(always)]
    pub fn dot(self, y: Duo) -> P {
        let (x, y) = (&self.0, &y.0);
        ((x[0] * y[0] + x[1] * y[1]) + (x[2] * y[2] + x[3] * y[3])) + (x[4] * y[4] + x[5] * y[5])
    }
}

/// Two elements' split matrices ([`crate::model::element::is_split`]) for products in
/// element-pair layout: each entry as the pair (element j's, element j + 1's).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DuoSplit {
    /// a00, a03, a30, a33.
    axial: [L2; 4],
    /// Column k of the bending block over rows (1, 2, 4, 5), k over the same DOFs.
    bending: [[L2; 4]; 4],
}

impl DuoSplit {
    /// The pair form of the split matrices `lo` (element j's) and `hi` (element j + 1's).
    pub fn new(lo: &Mat6, hi: &Mat6) -> Self {
        const B: [usize; 4] = [1, 2, 4, 5];
        let e = |p: usize, q: usize| L2([lo[p][q], hi[p][q]]);
        DuoSplit {
            axial: [e(0, 0), e(0, 3), e(3, 0), e(3, 3)],
            bending: std::array::from_fn(|k| std::array::from_fn(|i| e(B[i], B[k]))),
        }
    }
    /// a x with the sums of [`crate::model::element::Split::mul`] in its order.
    #[inline(always)]
    pub fn mul(&self, x: &Duo) -> Duo {
        self.product(x, true)
    }
    /// a x with the sums of [`crate::model::element::matvec_split`] in its order (the
    /// rows' sums start at their first term rather than at 0).
    #[inline(always)]
    pub fn mul_rows(&self, x: &Duo) -> Duo {
        self.product(x, false)
    }
    #[inline(always)]
    fn product(&self, x: &Duo, from_zero: bool) -> Duo {
        let x = &x.0;
        let xb = [x[1], x[2], x[4], x[5]];
        let b = &self.bending;
        let yb: [P; 4] = std::array::from_fn(|i| {
            let first = P::load(&b[0][i]) * xb[0];
            let mut y = if from_zero { P::zero() + first } else { first };
            for k in 1..4 {
                y = y + P::load(&b[k][i]) * xb[k];
            }
            y
        });
        let a = &self.axial;
        Duo([
            P::load(&a[0]) * x[0] + P::load(&a[1]) * x[3],
            yb[0],
            yb[1],
            P::load(&a[2]) * x[0] + P::load(&a[3]) * x[3],
            yb[2],
            yb[3],
        ])
    }
}

/// Two elements' k, c, m, k_p and (consistent formulation) k_f in pair form, for the
/// element pass of the run diagnostics ([`super::Stepper::balance`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BalanceDuo {
    /// k.
    pub k: DuoSplit,
    /// c.
    pub c: DuoSplit,
    /// m.
    pub m: DuoSplit,
    /// k_p.
    pub kp: DuoSplit,
    /// k_f of the fictitious load's k_f d_rigid ([`crate::model::assembly::Model::fictitious_load_local`]).
    pub kf: Option<DuoSplit>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::element::{mass, matvec_split, pipe_stiffness, Split};
    use crate::model::transform::{to_global, to_local};

    /// The element-pair operations give the scalar code's numbers to the bit, lane by lane.
    #[test]
    fn element_pair_layout_matches_the_scalar_operations_bit_for_bit() {
        let x = [0.3, -1.2, 0.7, 2.1, -0.4, 0.05];
        let x1 = [-0.6, 0.25, 1.9, -3.1e-2, 4.4, -0.8];
        let y = [1.1e-3, 7.0, -0.25, 3.3, 0.9, -2.0];
        let y1 = [2.0, -0.5, 0.125, 9.0, -7.5e-4, 0.3];
        let (dx, dy) = (Duo::from_vec6s(&x, &x1), Duo::from_vec6s(&y, &y1));
        let (a, b) = (mass(0.06858, 1.7), pipe_stiffness(0.06858, 2.0e6, 3.5));
        for (lo, hi) in [(a, b), (b, a), (a, a)] {
            let d = DuoSplit::new(&lo, &hi);
            let (p, q) = (d.mul(&dx), d.mul_rows(&dx));
            assert_eq!(p.lane(false), Split::new(&lo).unwrap().mul(&x));
            assert_eq!(p.lane(true), Split::new(&hi).unwrap().mul(&x1));
            assert_eq!(q.lane(false), matvec_split(&lo, &x));
            assert_eq!(q.lane(true), matvec_split(&hi, &x1));
        }
        let (t0, t1) = (0.8f64, -0.3f64);
        let (c, s) = (P::new(t0.cos(), t1.cos()), P::new(t0.sin(), t1.sin()));
        let (l0, l1) = (dx.to_local(c, s, s.negated()), dx.to_global(c, s));
        assert_eq!(l0.lane(false), to_local(t0.cos(), t0.sin(), &x));
        assert_eq!(l0.lane(true), to_local(t1.cos(), t1.sin(), &x1));
        assert_eq!(l1.lane(false), to_global(t0.cos(), t0.sin(), &x));
        assert_eq!(l1.lane(true), to_global(t1.cos(), t1.sin(), &x1));
        let dot = |x: &Vec6, y: &Vec6| {
            (x[0] * y[0] + x[1] * y[1]) + (x[2] * y[2] + x[3] * y[3]) + (x[4] * y[4] + x[5] * y[5])
        };
        let p = dx.dot(dy);
        assert_eq!(p.lo().to_bits(), dot(&x, &y).to_bits());
        assert_eq!(p.hi().to_bits(), dot(&x1, &y1).to_bits());
        assert_eq!(dx.perp().lane(false), crate::step::pass::perp(&x));
        assert_eq!(dx.perp().lane(true), crate::step::pass::perp(&x1));
        // the padded gather: element j's DOFs at 3j … 3j + 5, the root's zeros first
        let g: Vec<f64> = (0..18)
            .map(|i| {
                if (3..15).contains(&i) {
                    i as f64 * 0.1
                } else {
                    0.0
                }
            })
            .collect();
        let free = &g[3..15];
        for j in [0, 2] {
            let d = Duo::gather(&g, j);
            assert_eq!(
                d.lane(false),
                crate::model::assembly::Model::gather_dofs(free, j)
            );
            assert_eq!(
                d.lane(true),
                crate::model::assembly::Model::gather_dofs(free, j + 1)
            );
        }
    }
}
