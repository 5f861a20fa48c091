//! Co-ordinate transformation (2b) and the element-to-global congruence (2a).
//!
//! ```text
//!       ⎡ cos θ  sin θ  0    0      0     0 ⎤
//!       ⎢−sin θ  cos θ  0    0      0     0 ⎥
//! T_j = ⎢   0      0    1    0      0     0 ⎥        M = Σ T_jᵀ m T_j,  K = Σ T_jᵀ k T_j,
//!       ⎢   0      0    0  cos θ  sin θ   0 ⎥        R = Σ T_jᵀ r_j                 (2a)
//!       ⎢   0      0    0 −sin θ  cos θ   0 ⎥
//!       ⎣   0      0    0    0      0     1 ⎦
//! ```
//! T maps global (u, w, θ) to the element's frame turned by its chord angle θ_j.
//! T is orthogonal: its inverse is its transpose, and no inverse is ever formed.

use crate::model::element::{Mat6, Vec6, ZERO6};
use crate::numerics::lanes::P;

/// The matrix (2b) for cos θ = `c`, sin θ = `s`.
pub fn rotation(c: f64, s: f64) -> Mat6 {
    let mut t = ZERO6;
    for b in [0, 3] {
        t[b][b] = c;
        t[b][b + 1] = s;
        t[b + 1][b] = -s;
        t[b + 1][b + 1] = c;
        t[b + 2][b + 2] = 1.0;
    }
    t
}

/// The arithmetic the rotations need: `f64`, and the two-lane [`P`] of the pair passes, so
/// that one definition serves both (each lane with the scalar operations, in order).
pub trait Lane:
    Copy + std::ops::Add<Output = Self> + std::ops::Sub<Output = Self> + std::ops::Mul<Output = Self>
{
}
impl<
        T: Copy + std::ops::Add<Output = T> + std::ops::Sub<Output = T> + std::ops::Mul<Output = T>,
    > Lane for T
{
}

/// Global → local, `T x`, with `ns` = −sin θ given (a lane type need not negate).
#[inline(always)]
pub fn to_local_lanes<T: Lane>(c: T, s: T, ns: T, x: &[T; 6]) -> [T; 6] {
    [
        c * x[0] + s * x[1],
        ns * x[0] + c * x[1],
        x[2],
        c * x[3] + s * x[4],
        ns * x[3] + c * x[4],
        x[5],
    ]
}

/// Local → global, `Tᵀ y`.
#[inline(always)]
pub fn to_global_lanes<T: Lane>(c: T, s: T, y: &[T; 6]) -> [T; 6] {
    [
        c * y[0] - s * y[1],
        s * y[0] + c * y[1],
        y[2],
        c * y[3] - s * y[4],
        s * y[3] + c * y[4],
        y[5],
    ]
}

/// Global → local: `T x`.
#[inline]
pub fn to_local(c: f64, s: f64, x: &Vec6) -> Vec6 {
    to_local_lanes(c, s, -s, x)
}

/// Local → global: `Tᵀ y`.
#[inline]
pub fn to_global(c: f64, s: f64, y: &Vec6) -> Vec6 {
    to_global_lanes(c, s, y)
}

/// The congruence `Tᵀ a T` (2a), using the block structure of T.
#[inline]
pub fn congruence(c: f64, s: f64, a: &Mat6) -> Mat6 {
    // B = a T (columns mixed pairwise), then Tᵀ B (rows mixed pairwise).
    let mut b = ZERO6;
    for i in 0..6 {
        let r = &a[i];
        b[i] = [
            c * r[0] - s * r[1],
            s * r[0] + c * r[1],
            r[2],
            c * r[3] - s * r[4],
            s * r[3] + c * r[4],
            r[5],
        ];
    }
    let mut out = ZERO6;
    for j in 0..6 {
        let col = [b[0][j], b[1][j], b[2][j], b[3][j], b[4][j], b[5][j]];
        let g = to_global(c, s, &col);
        for i in 0..6 {
            out[i][j] = g[i];
        }
    }
    out
}

/// The congruence `Tᵀ a T` for a matrix whose axial (0, 3) and bending (1, 2, 4, 5) DOFs
/// are uncoupled ([`crate::model::element::is_split`]), as every element matrix in its own frame:
/// per pair of nodes P, Q with axial a, transverse b_ww, b_wθ, b_θw, b_θθ,
///
/// ```text
/// ⎡ a c² + b_ww s²   (a − b_ww) c s   −s b_wθ ⎤
/// ⎢ (a − b_ww) c s   a s² + b_ww c²    c b_wθ ⎥
/// ⎣ −s b_θw           c b_θw           b_θθ   ⎦
/// ```
/// (~60 flops instead of ~220 for the general product).
#[inline(always)]
pub fn congruence_split(c: f64, s: f64, a: &Mat6) -> Mat6 {
    let (cc, ss, cs) = (c * c, s * s, c * s);
    let [pc, pcc, pss, pcs, pns] = [c, cc, ss, cs, -s].map(P::splat);
    // the 3 × 3 blocks of nodes (p, 0) and (p, 3) in two lanes (`lanes`: each entry's
    // operations as the scalar ones; every entry written: no zero fill)
    let blocks = |p: usize| -> [[P; 3]; 3] {
        let e = |r: usize, k: usize| P::new(a[p + r][k], a[p + r][3 + k]);
        let (ax, bw) = (e(0, 0), e(1, 1));
        let d = (ax - bw) * pcs;
        let (wt, tw) = (e(1, 2), e(2, 1));
        [
            [ax * pcc + bw * pss, d, pns * wt],
            [d, ax * pss + bw * pcc, pc * wt],
            [pns * tw, pc * tw, e(2, 2)],
        ]
    };
    let (top, bottom) = (blocks(0), blocks(3));
    let row = |x: &[P; 3]| {
        [
            x[0].lo(),
            x[1].lo(),
            x[2].lo(),
            x[0].hi(),
            x[1].hi(),
            x[2].hi(),
        ]
    };
    [
        row(&top[0]),
        row(&top[1]),
        row(&top[2]),
        row(&bottom[0]),
        row(&bottom[1]),
        row(&bottom[2]),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mul(a: &Mat6, b: &Mat6) -> Mat6 {
        let mut o = ZERO6;
        for i in 0..6 {
            for j in 0..6 {
                o[i][j] = (0..6).map(|k| a[i][k] * b[k][j]).sum();
            }
        }
        o
    }
    fn tr(a: &Mat6) -> Mat6 {
        let mut o = ZERO6;
        for i in 0..6 {
            for j in 0..6 {
                o[i][j] = a[j][i];
            }
        }
        o
    }

    #[test]
    fn orthogonal_and_inverse() {
        for th in [-3.0, -1.0, 0.0, 0.3, 2.0] {
            let (s, c) = f64::sin_cos(th);
            let t = rotation(c, s);
            let p = mul(&tr(&t), &t);
            for i in 0..6 {
                for j in 0..6 {
                    let e = if i == j { 1.0 } else { 0.0 };
                    assert!((p[i][j] - e).abs() < 1e-15);
                }
            }
            // rotation(θ) rotation(−θ) = I
            let q = mul(&t, &rotation(c, -s));
            assert!((0..6)
                .all(|i| (0..6).all(|j| (q[i][j] - if i == j { 1.0 } else { 0.0 }).abs() < 1e-15)));
        }
    }

    #[test]
    fn congruence_matches_dense_product() {
        let mut a = ZERO6;
        for i in 0..6 {
            for j in 0..6 {
                a[i][j] = ((i * 7 + j * 3) % 11) as f64 - 5.0;
            }
        }
        let (s, c) = f64::sin_cos(0.77);
        let t = rotation(c, s);
        let dense = mul(&tr(&t), &mul(&a, &t));
        let fast = congruence(c, s, &a);
        for i in 0..6 {
            for j in 0..6 {
                assert!((dense[i][j] - fast[i][j]).abs() < 1e-13);
            }
        }
        let x = [1.0, -2.0, 0.5, 3.0, 0.25, -1.0];
        let back = to_global(c, s, &to_local(c, s, &x));
        assert!((0..6).all(|i| (back[i] - x[i]).abs() < 1e-15));
    }

    #[test]
    fn split_congruence_matches_dense_product() {
        // a non-symmetric matrix with uncoupled axial (0, 3) and bending (1, 2, 4, 5) DOFs
        let mut a = ZERO6;
        for i in 0..6 {
            for j in 0..6 {
                let axial = |k: usize| k % 3 == 0;
                if axial(i) == axial(j) {
                    a[i][j] = ((i * 7 + j * 3) % 11) as f64 - 5.0 + 0.1 * (i as f64);
                }
            }
        }
        assert!(crate::model::element::is_split(&a));
        for th in [-2.5, -0.4, 0.0, 0.77, 3.0] {
            let (s, c) = f64::sin_cos(th);
            let t = rotation(c, s);
            let dense = mul(&tr(&t), &mul(&a, &t));
            let fast = congruence_split(c, s, &a);
            for i in 0..6 {
                for j in 0..6 {
                    assert!(
                        (dense[i][j] - fast[i][j]).abs() < 1e-13,
                        "θ = {th}: ({i}, {j})"
                    );
                }
            }
        }
    }
}
