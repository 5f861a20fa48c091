//! Element matrices of the pipe and the moving fluid, Appendix (A1)–(A7).
//!
//! Local DOF order, stated once for the whole crate: (u₁, w₁, θ₁, u₂, w₂, θ₂).
//!
//! Shape functions (A2)–(A3), ξ = x/l:
//! ```text
//! N = [0, N1, N2, 0, N3, N4]      U = [U1, 0, 0, U2, 0, 0]
//! N1 = 1 - 3ξ² + 2ξ³   N2 = x(ξ - 1)²   N3 = 3ξ² - 2ξ³   N4 = x(ξ² - ξ)
//! U1 = 1 - ξ           U2 = ξ
//! ```
//! Matrices (A5)–(A6), integrated exactly (5-point Gauss–Legendre, exact to degree 9):
//! ```text
//! m   = μ ∫ (NᵀN + UᵀU) dx                 (μ = μp + μf: pipe and fluid mass)
//! k_p = EI ∫ N_xxᵀ N_xx dx + EA ∫ U_xᵀ U_x dx
//! c_f = 2 μf v ∫ NᵀN_x dx  − μf v  [NᵀN]_{x=0}^{x=l}
//! k_f = μf v² ∫ NᵀN_xx dx − μf v² [NᵀN_x]_{x=0}^{x=l}
//! ```
//! The bracketed inflow/outflow terms cancel between neighbouring elements; at the free
//! end the Appendix adds the outflow terms back ([`free_end_damping`], [`free_end_stiffness`]),
//! so the assembled fluid terms are C_f = 2μf v∫ Nᵀ N_x and
//! K_f = μf v² ∫ Nᵀ N_xx over the whole pipe.
//!
//! Fictitious load (A7) of an element whose chord has turned by θ ([`fictitious_load`]);
//! it equals k_p d_rigid(θ) with the rigid-rotation vector
//! d_rigid = (0, 0, θ, l(1 − cos θ), l sin θ, θ) ([`rigid_rotation`]).

/// A 6 × 6 element matrix (row-major), in the DOF order above.
pub type Mat6 = [[f64; 6]; 6];
/// A 6-vector of element DOFs.
pub type Vec6 = [f64; 6];

/// The zero matrix.
pub const ZERO6: Mat6 = [[0.0; 6]; 6];

const GAUSS_X: [f64; 5] = [
    -0.906_179_845_938_664,
    -0.538_469_310_105_683,
    0.0,
    0.538_469_310_105_683,
    0.906_179_845_938_664,
];
const GAUSS_W: [f64; 5] = [
    0.236_926_885_056_189_1,
    0.478_628_670_499_366_5,
    0.568_888_888_888_888_9,
    0.478_628_670_499_366_5,
    0.236_926_885_056_189_1,
];

/// Transverse shape functions and their first two x-derivatives at x = ξ l.
fn hermite(l: f64, xi: f64) -> (Vec6, Vec6, Vec6) {
    let (x2, x3) = (xi * xi, xi * xi * xi);
    let n = [
        0.0,
        1.0 - 3.0 * x2 + 2.0 * x3,
        l * (x3 - 2.0 * x2 + xi),
        0.0,
        3.0 * x2 - 2.0 * x3,
        l * (x3 - x2),
    ];
    let nx = [
        0.0,
        (-6.0 * xi + 6.0 * x2) / l,
        3.0 * x2 - 4.0 * xi + 1.0,
        0.0,
        (6.0 * xi - 6.0 * x2) / l,
        3.0 * x2 - 2.0 * xi,
    ];
    let nxx = [
        0.0,
        (-6.0 + 12.0 * xi) / (l * l),
        (6.0 * xi - 4.0) / l,
        0.0,
        (6.0 - 12.0 * xi) / (l * l),
        (6.0 * xi - 2.0) / l,
    ];
    (n, nx, nxx)
}

/// Axial shape functions and their x-derivative.
fn linear(l: f64, xi: f64) -> (Vec6, Vec6) {
    (
        [1.0 - xi, 0.0, 0.0, xi, 0.0, 0.0],
        [-1.0 / l, 0.0, 0.0, 1.0 / l, 0.0, 0.0],
    )
}

/// ∫₀ˡ aᵀ b dx with a, b given by `f(ξ)` at the Gauss points.
fn integrate(l: f64, f: impl Fn(f64) -> (Vec6, Vec6)) -> Mat6 {
    let mut out = ZERO6;
    for (gx, gw) in GAUSS_X.iter().zip(GAUSS_W) {
        let xi = 0.5 * (gx + 1.0);
        let (a, b) = f(xi);
        let w = 0.5 * gw * l;
        for i in 0..6 {
            for j in 0..6 {
                out[i][j] += w * a[i] * b[j];
            }
        }
    }
    out
}

fn outer(a: &Vec6, b: &Vec6) -> Mat6 {
    let mut out = ZERO6;
    for i in 0..6 {
        for j in 0..6 {
            out[i][j] = a[i] * b[j];
        }
    }
    out
}

/// `a + s b`.
pub fn axpy(a: &Mat6, s: f64, b: &Mat6) -> Mat6 {
    let mut out = *a;
    for i in 0..6 {
        for j in 0..6 {
            out[i][j] += s * b[i][j];
        }
    }
    out
}

/// Matrix–vector product.
#[inline]
pub fn matvec(a: &Mat6, x: &Vec6) -> Vec6 {
    let mut y = [0.0; 6];
    for i in 0..6 {
        let r = &a[i];
        y[i] = r[0] * x[0] + r[1] * x[1] + r[2] * x[2] + r[3] * x[3] + r[4] * x[4] + r[5] * x[5];
    }
    y
}

/// Whether the axial DOFs (u1, u2: 0, 3) and the bending DOFs (w, θ: 1, 2, 4, 5) of a local
/// element matrix are uncoupled, as in every matrix of this element in its own frame
/// (20 of 36 entries non-zero at most).
pub fn is_split(a: &Mat6) -> bool {
    [0, 3].iter().all(|&i| {
        [1, 2, 4, 5]
            .iter()
            .all(|&j| a[i][j] == 0.0 && a[j][i] == 0.0)
    })
}

/// y = a x for a matrix with [`is_split`]: the axial 2×2 and bending 4×4 blocks only (the
/// same sums as [`matvec`] less its exact zeros, so the same numbers for finite x).
#[inline]
pub fn matvec_split(a: &Mat6, x: &Vec6) -> Vec6 {
    let b = |r: &[f64; 6]| r[1] * x[1] + r[2] * x[2] + r[4] * x[4] + r[5] * x[5];
    [
        a[0][0] * x[0] + a[0][3] * x[3],
        b(&a[1]),
        b(&a[2]),
        a[3][0] * x[0] + a[3][3] * x[3],
        b(&a[4]),
        b(&a[5]),
    ]
}

/// A local element matrix with [`is_split`] stored for fast products: the axial 2 × 2
/// block and the bending 4 × 4 block by columns, so that y = a x runs as four scaled
/// column additions that vectorise. The sums are in the order of [`matvec_split`], so the
/// products are the same numbers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Split {
    /// a00, a03, a30, a33.
    axial: [f64; 4],
    /// Column k of the bending block over rows (1, 2, 4, 5), k over the same DOFs.
    bending: [[f64; 4]; 4],
}

impl Split {
    /// The packed form of `a`, `None` unless [`is_split`].
    #[inline]
    pub fn new(a: &Mat6) -> Option<Self> {
        if !is_split(a) {
            return None;
        }
        const B: [usize; 4] = [1, 2, 4, 5];
        Some(Split {
            axial: [a[0][0], a[0][3], a[3][0], a[3][3]],
            bending: std::array::from_fn(|k| std::array::from_fn(|i| a[B[i]][B[k]])),
        })
    }
    /// y = a x.
    #[inline(always)]
    pub fn mul(&self, x: &Vec6) -> Vec6 {
        let xb = [x[1], x[2], x[4], x[5]];
        let mut yb = [0.0; 4];
        for k in 0..4 {
            for i in 0..4 {
                yb[i] += self.bending[k][i] * xb[k];
            }
        }
        let a = &self.axial;
        [
            a[0] * x[0] + a[1] * x[3],
            yb[0],
            yb[1],
            a[2] * x[0] + a[3] * x[3],
            yb[2],
            yb[3],
        ]
    }
    /// yᵀ a x (the sums of [`Split::mul`], then the dot product with y).
    #[inline(always)]
    pub fn bilinear(&self, y: &Vec6, x: &Vec6) -> f64 {
        let ax = self.mul(x);
        let yb = [y[1], y[2], y[4], y[5]];
        let zb = [ax[1], ax[2], ax[4], ax[5]];
        (y[0] * ax[0] + y[3] * ax[3])
            + ((yb[0] * zb[0] + yb[1] * zb[1]) + (yb[2] * zb[2] + yb[3] * zb[3]))
    }
}

/// The quadratic form x ↦ xᵀ a x of a matrix with [`is_split`], from the unique entries
/// of its symmetric part (a + aᵀ)/2 (the skew part adds nothing to the form): 3 axial and
/// 10 bending coefficients, the off-diagonal ones doubled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SplitQuad {
    axial: [f64; 3],
    bending: [f64; 10],
}

impl SplitQuad {
    /// The form of `a`, `None` unless [`is_split`].
    pub fn new(a: &Mat6) -> Option<Self> {
        if !is_split(a) {
            return None;
        }
        const B: [usize; 4] = [1, 2, 4, 5];
        let mut bending = [0.0; 10];
        let mut k = 0;
        for i in 0..4 {
            for j in i..4 {
                let (p, q) = (B[i], B[j]);
                bending[k] = if i == j { a[p][p] } else { a[p][q] + a[q][p] };
                k += 1;
            }
        }
        Some(SplitQuad {
            axial: [a[0][0], a[0][3] + a[3][0], a[3][3]],
            bending,
        })
    }
    /// xᵀ a x.
    #[inline(always)]
    pub fn eval(&self, x: &Vec6) -> f64 {
        let (u1, u2) = (x[0], x[3]);
        let a = &self.axial;
        let y = [x[1], x[2], x[4], x[5]];
        let b = &self.bending;
        a[0] * u1 * u1
            + a[1] * u1 * u2
            + a[2] * u2 * u2
            + y[0] * (b[0] * y[0] + b[1] * y[1] + b[2] * y[2] + b[3] * y[3])
            + y[1] * (b[4] * y[1] + b[5] * y[2] + b[6] * y[3])
            + y[2] * (b[7] * y[2] + b[8] * y[3])
            + y[3] * (b[9] * y[3])
    }
}

/// Consistent mass (A5)/(A6): μ∫(NᵀN + UᵀU) dx with μ the mass per length
/// (pipe, fluid, or both: the pipe's m_t + m_a and the fluid's m_f have the same form).
pub fn mass(l: f64, mu: f64) -> Mat6 {
    let t = integrate(l, |xi| {
        let (n, _, _) = hermite(l, xi);
        (n, n)
    });
    let a = integrate(l, |xi| {
        let (u, _) = linear(l, xi);
        (u, u)
    });
    let mut out = ZERO6;
    for i in 0..6 {
        for j in 0..6 {
            out[i][j] = mu * (t[i][j] + a[i][j]);
        }
    }
    out
}

/// Gram matrix of the slope field, ∫ N_xᵀ N_x dx (Hermite w'), for a state weight
/// on the rotations.
pub fn slope_gram(l: f64) -> Mat6 {
    integrate(l, |xi| {
        let (_, nx, _) = hermite(l, xi);
        (nx, nx)
    })
}

/// Geometric stiffness of an axial force varying linearly along the element,
/// ∫₀ˡ (t₀ + t₁ξ) N_xᵀN_x dx \[N/m\] with T(ξ) = t₀ + t₁ξ the tension \[N\]
/// (the FE form of −(T(x) w′)′; exact: the integrand has degree 5).
pub fn geometric_stiffness(l: f64, t0: f64, t1: f64) -> Mat6 {
    let mut out = ZERO6;
    for (gx, gw) in GAUSS_X.iter().zip(GAUSS_W) {
        let xi = 0.5 * (gx + 1.0);
        let (_, nx, _) = hermite(l, xi);
        let w = 0.5 * gw * l * (t0 + t1 * xi);
        for i in 0..6 {
            for j in 0..6 {
                out[i][j] += w * nx[i] * nx[j];
            }
        }
    }
    out
}

/// Stiffness of the fluid-acceleration term μf v̇ (L − x) w'':
/// ∫₀ˡ (s₀ + s₁ξ) NᵀN_xx dx with s₀ + s₁ξ = μf v̇ (L − x) \[N/m\].
pub fn flow_acceleration_stiffness(l: f64, s0: f64, s1: f64) -> Mat6 {
    let mut out = ZERO6;
    for (gx, gw) in GAUSS_X.iter().zip(GAUSS_W) {
        let xi = 0.5 * (gx + 1.0);
        let (n, _, nxx) = hermite(l, xi);
        let w = 0.5 * gw * l * (s0 + s1 * xi);
        for i in 0..6 {
            for j in 0..6 {
                out[i][j] += w * n[i] * nxx[j];
            }
        }
    }
    out
}

/// Pipe stiffness (A5): bending EI∫ N_xxᵀN_xx plus axial EA∫ U_xᵀU_x.
pub fn pipe_stiffness(l: f64, ea: f64, ei: f64) -> Mat6 {
    let b = integrate(l, |xi| {
        let (_, _, nxx) = hermite(l, xi);
        (nxx, nxx)
    });
    let a = integrate(l, |xi| {
        let (_, ux) = linear(l, xi);
        (ux, ux)
    });
    let mut out = ZERO6;
    for i in 0..6 {
        for j in 0..6 {
            out[i][j] = ei * b[i][j] + ea * a[i][j];
        }
    }
    out
}

/// Fluid (Coriolis) damping (A6): 2μf v∫ NᵀN_x − μf v (NᵀN)|₀ˡ.
/// With `boundary = false` the inflow/outflow term is left out (the consistent formulation).
pub fn fluid_damping(l: f64, mu_f_v: f64, boundary: bool) -> Mat6 {
    let g = integrate(l, |xi| {
        let (n, nx, _) = hermite(l, xi);
        (n, nx)
    });
    let mut out = ZERO6;
    for i in 0..6 {
        for j in 0..6 {
            out[i][j] = 2.0 * mu_f_v * g[i][j];
        }
    }
    if boundary {
        let (n1, _, _) = hermite(l, 1.0);
        let (n0, _, _) = hermite(l, 0.0);
        let (b1, b0) = (outer(&n1, &n1), outer(&n0, &n0));
        for i in 0..6 {
            for j in 0..6 {
                out[i][j] -= mu_f_v * (b1[i][j] - b0[i][j]);
            }
        }
    }
    out
}

/// The axial (tangential) part of the fluid's Coriolis force, beyond the paper (whose (A6)
/// acts on w only): 2μf v∫ N_uᵀN_u,x on the element's axial DOFs, the weak form of
/// 2μf v ∂u̇/∂x, the chord component of the continuum's 2μf v ∂ṙ/∂s. In closed form
/// μf v [[−1, 1], [−1, 1]] on (u₁, u₂): assembled over the pipe its symmetric part is μf v on
/// the tip's u alone, the axial momentum that leaves with the flow. With it the consistent
/// formulation's Coriolis term is dissipative in every configuration (power −μf v |ṙ(L)|²);
/// without it, on a bent pipe, the transverse terms of neighbouring elements (normal to two
/// different chords) no longer cancel at the nodes and pump the first axial mode (see the
/// theory page, "The axial oscillation behind heavy tips").
pub fn axial_coriolis(l: f64, mu_f_v: f64) -> Mat6 {
    let g = integrate(l, |xi| linear(l, xi));
    let mut out = ZERO6;
    for i in 0..6 {
        for j in 0..6 {
            out[i][j] = 2.0 * mu_f_v * g[i][j];
        }
    }
    out
}

/// Fluid (centrifugal) stiffness (A6): μf v²∫ NᵀN_xx − μf v² (NᵀN_x)|₀ˡ.
/// With `boundary = false` the inflow/outflow term is left out.
pub fn fluid_stiffness(l: f64, mu_f_v2: f64, boundary: bool) -> Mat6 {
    let g = integrate(l, |xi| {
        let (n, _, nxx) = hermite(l, xi);
        (n, nxx)
    });
    let mut out = ZERO6;
    for i in 0..6 {
        for j in 0..6 {
            out[i][j] = mu_f_v2 * g[i][j];
        }
    }
    if boundary {
        let (n1, n1x, _) = hermite(l, 1.0);
        let (n0, n0x, _) = hermite(l, 0.0);
        let (b1, b0) = (outer(&n1, &n1x), outer(&n0, &n0x));
        for i in 0..6 {
            for j in 0..6 {
                out[i][j] -= mu_f_v2 * (b1[i][j] - b0[i][j]);
            }
        }
    }
    out
}

/// Free-end correction to the damping of the last element: +μf v NᵀN at x = l.
pub fn free_end_damping(l: f64, mu_f_v: f64) -> Mat6 {
    let (n1, _, _) = hermite(l, 1.0);
    let b = outer(&n1, &n1);
    axpy(&ZERO6, mu_f_v, &b)
}

/// Free-end correction to the stiffness of the last element: +μf v² NᵀN_x at x = l.
pub fn free_end_stiffness(l: f64, mu_f_v2: f64) -> Mat6 {
    let (n1, n1x, _) = hermite(l, 1.0);
    let b = outer(&n1, &n1x);
    axpy(&ZERO6, mu_f_v2, &b)
}

/// Rigid rotation by θ about node 1, in the element's rotated frame:
/// (0, 0, θ, l(1 − cos θ), l sin θ, θ).
#[inline]
pub fn rigid_rotation(l: f64, theta: f64, cos: f64, sin: f64) -> Vec6 {
    [0.0, 0.0, theta, l * (1.0 - cos), l * sin, theta]
}

/// Fictitious load (A7) of an element whose chord turned by θ.
#[inline]
pub fn fictitious_load(l: f64, ea: f64, ei: f64, theta: f64, cos: f64, sin: f64) -> Vec6 {
    let a = ea * (1.0 - cos);
    let s = theta - sin;
    let b = 12.0 * ei / (l * l) * s;
    let c = 6.0 * ei / l * s;
    [-a, b, c, a, -b, c]
}

/// Hermite interpolation of the curvature w_xx at ξ = x/l from local DOFs.
pub fn curvature(l: f64, xi: f64, d: &Vec6) -> f64 {
    let nxx = curvature_row(l, xi);
    (0..6).map(|i| nxx[i] * d[i]).sum()
}

/// The row N_xx(ξ) of Hermite second derivatives that maps local DOFs to the curvature.
pub fn curvature_row(l: f64, xi: f64) -> Vec6 {
    hermite(l, xi).2
}

/// Hermite interpolation of (u, w) at ξ from local DOFs.
pub fn interpolate(l: f64, xi: f64, d: &Vec6) -> (f64, f64) {
    let (n, _, _) = hermite(l, xi);
    let (u, _) = linear(l, xi);
    (
        (0..6).map(|i| u[i] * d[i]).sum(),
        (0..6).map(|i| n[i] * d[i]).sum(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &Mat6, b: &Mat6, tol: f64) -> bool {
        (0..6).all(|i| (0..6).all(|j| (a[i][j] - b[i][j]).abs() <= tol))
    }
    fn transpose(a: &Mat6) -> Mat6 {
        let mut t = ZERO6;
        for i in 0..6 {
            for j in 0..6 {
                t[i][j] = a[j][i];
            }
        }
        t
    }

    /// 2μf v∫N_uᵀN_u,x = μf v [[−1, 1], [−1, 1]] on (u₁, u₂) (linear N_u: ∫N_u,i dx = l/2,
    /// N_u,x = ∓1/l), zero on every bending DOF; its symmetric part is μf v diag(−1, 1), the
    /// axial momentum flux in and out of the element.
    #[test]
    fn axial_coriolis_closed_form() {
        let (l, mu_f_v) = (0.06858, 0.62);
        let c = axial_coriolis(l, mu_f_v);
        let mut want = ZERO6;
        want[0][0] = -mu_f_v;
        want[0][3] = mu_f_v;
        want[3][0] = -mu_f_v;
        want[3][3] = mu_f_v;
        assert!(close(&c, &want, 1e-15), "{c:?}");
    }

    #[test]
    fn textbook_closed_forms() {
        // Cook (1976): consistent beam mass μl/420 [156 22l 54 -13l; ...] and bending
        // stiffness EI/l³ [12 6l -12 6l; ...]; axial rod EA/l [1 -1; -1 1], μl/6 [2 1; 1 2].
        let (l, mu, ea, ei) = (0.3, 2.0, 5.0, 7.0);
        let m = mass(l, mu);
        let s = mu * l / 420.0;
        assert!((m[1][1] - 156.0 * s).abs() < 1e-13);
        assert!((m[1][2] - 22.0 * l * s).abs() < 1e-13);
        assert!((m[1][4] - 54.0 * s).abs() < 1e-13);
        assert!((m[2][5] + 3.0 * l * l * s).abs() < 1e-13);
        assert!((m[0][0] - mu * l / 3.0).abs() < 1e-13);
        assert!((m[0][3] - mu * l / 6.0).abs() < 1e-13);
        let k = pipe_stiffness(l, ea, ei);
        let b = ei / l.powi(3);
        assert!((k[1][1] - 12.0 * b).abs() < 1e-9);
        assert!((k[1][2] - 6.0 * l * b).abs() < 1e-9);
        assert!((k[2][2] - 4.0 * l * l * b).abs() < 1e-9);
        assert!((k[2][5] - 2.0 * l * l * b).abs() < 1e-9);
        assert!((k[0][3] + ea / l).abs() < 1e-12);
    }

    #[test]
    fn symmetry_and_skew_symmetry() {
        let l = 0.06858;
        let m = mass(l, 0.1);
        let k = pipe_stiffness(l, 1.0e4, 0.1);
        assert!(close(&m, &transpose(&m), 1e-15));
        assert!(close(&k, &transpose(&k), 1e-9));
        // per-element damping with inflow/outflow terms: skew-symmetric
        let c = fluid_damping(l, 0.7, true);
        let ct = transpose(&c);
        assert!((0..6).all(|i| (0..6).all(|j| (c[i][j] + ct[i][j]).abs() < 1e-14)));
        // per-element stiffness with boundary terms: symmetric (−μf v² ∫N_xᵀN_x)
        let kf = fluid_stiffness(l, 3.0, true);
        assert!(close(&kf, &transpose(&kf), 1e-12));
    }

    #[test]
    fn rigid_modes_in_null_space() {
        let l = 0.2;
        let k = pipe_stiffness(l, 1.0e4, 3.0);
        let modes: [Vec6; 3] = [
            [1.0, 0.0, 0.0, 1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0, 0.0, l, 1.0],
        ];
        for r in modes {
            let y = matvec(&k, &r);
            assert!(y.iter().all(|v| v.abs() < 1e-9), "{y:?}");
        }
    }

    #[test]
    fn packed_split_products_equal_the_dense_product() {
        let (l, mu, ea, ei) = (0.06858, 1.7, 2.0e6, 3.5);
        let mats = [
            mass(l, mu),
            pipe_stiffness(l, ea, ei),
            fluid_damping(l, 2.3, true),
            fluid_stiffness(l, 9.1, false),
        ];
        let x = [0.3, -1.2, 0.7, 2.1, -0.4, 0.05];
        for a in &mats {
            let p = Split::new(a).expect("element matrices are split");
            let (y, dense) = (p.mul(&x), matvec(a, &x));
            for i in 0..6 {
                assert!(
                    (y[i] - dense[i]).abs() <= 1e-14 * dense[i].abs().max(1.0),
                    "{i}"
                );
            }
        }
        for a in &mats {
            // the form against xᵀ (a x), skew parts included (c_f is not symmetric)
            let q = SplitQuad::new(a).expect("split").eval(&x);
            let dense: f64 = (0..6).map(|i| x[i] * matvec(a, &x)[i]).sum();
            assert!(
                (q - dense).abs() <= 1e-13 * dense.abs().max(1.0),
                "{q} {dense}"
            );
        }
        let mut coupled = mats[0];
        coupled[0][1] = 1.0;
        assert!(Split::new(&coupled).is_none() && SplitQuad::new(&coupled).is_none());
    }

    #[test]
    fn a7_is_k_times_rigid_rotation() {
        // (A7) as printed equals k_p · d_rigid(θ) for any θ (translation adds nothing).
        let (l, ea, ei) = (0.06858, 2.4e3, 0.05);
        let k = pipe_stiffness(l, ea, ei);
        for theta in [-2.5, -0.7, 0.0, 0.1, 0.4, 1.3, 3.0] {
            let (s, c) = f64::sin_cos(theta);
            let kd = matvec(&k, &rigid_rotation(l, theta, c, s));
            let f = fictitious_load(l, ea, ei, theta, c, s);
            for i in 0..6 {
                assert!(
                    (kd[i] - f[i]).abs() <= 1e-9 * (1.0 + f[i].abs()),
                    "θ={theta} i={i}: {} vs {}",
                    kd[i],
                    f[i]
                );
            }
        }
    }

    #[test]
    fn free_end_terms_cancel_outflow() {
        let l = 0.1;
        let with = axpy(&fluid_damping(l, 1.0, true), 1.0, &free_end_damping(l, 1.0));
        let inflow_only = {
            let mut c = fluid_damping(l, 1.0, false);
            c[1][1] += 1.0; // + μf v NᵀN at x = 0
            c
        };
        assert!(close(&with, &inflow_only, 1e-14));
    }
}
