//! The external and body loads of the pipe, in one place: what each load contributes to
//! the time step, the linear model, statics and the energy balance.
//!
//! **Weight and base acceleration** (a rigid field whose inertia load is −M r):
//! ```text
//! r = (−g_x, a_w, 0) at every node          load −M r   (weight M g_x along the axis,
//!                                                        −M a_w the base excitation)
//! T(x) = g_x (μ (L − x) + M_tip)            axial force of the weight (tension > 0)
//! K_g = Σ_j ∫ T(x) N_xᵀ N_x dx              its geometric stiffness (linear model)
//! ε_g(x) = T(x)/EA                          the static stretch it causes
//! P_r = −Ḋᵀ M r                             its power (energy balance)
//! ```
//! **End load** P at the free end (compressive > 0, [`crate::model::params::Pipe::end_load`]),
//! dead (keeps the direction of the undeformed axis) or follower (tangent to the pipe at
//! the tip, turning with the tip rotation θ_L):
//! ```text
//! linear model:  EI w'''' + P w'' = 0,   T(x) = −P   (k_g = −P ∫ N_xᵀ N_x per element)
//!   dead:      EI w'''(L) + P w'(L) = 0  (the natural condition of k_g: nothing more)
//!   follower:  EI w'''(L) = 0            (the transverse component −P θ_L at the tip:
//!                                         K[w_L, θ_L] += P, a non-symmetric term)
//! ```
//! (Timoshenko & Gere 1961 §2.1 for the dead load, p_cr = π²/4; Beck 1952 for the
//! follower, p_cr = 20.05 by flutter; p = P L²/EI.)
//!
//! with g_x the gravity component along the undeformed axis (+g hanging, −g standing),
//! μ = μp + μf (Païdoussis 1998, §3.3). In the step the rigid field enters the history
//! terms of (4) at every node, so that the weight follows the rotated element masses (a
//! dead load); statics uses the same field (F_g = Tᵀ m T r_g per element).
//!
//! Every contribution is a function of the [`Section`] alone: a load that is absent
//! contributes nothing and costs nothing (the `Option`s and flags below).

use crate::error::{Error, Result};
use crate::model::element::{geometric_stiffness, Mat6, Vec6};
use crate::model::params::{EndLoadKind, Section};

/// The rigid field r whose inertia load −M r is the weight and the base excitation:
/// (−g_x, a_w, 0) at both nodes of an element (global), a_w the transverse base
/// acceleration [m/s²].
#[inline(always)]
pub fn rigid_field(section: &Section, a_w: f64) -> Vec6 {
    let g = -section.extras.gravity_axial;
    [g, a_w, 0.0, g, a_w, 0.0]
}

/// Whether any load acts on the pipe at rest (the static start is not the straight pipe
/// without an applied force).
pub fn acts_at_rest(section: &Section) -> bool {
    section.extras.gravity_axial != 0.0 || section.extras.end_load != 0.0
}

/// Whether a body load follows the element masses (the weight): statics adds
/// F_g = Tᵀ m T r_g per element and its θ-derivative.
#[inline]
pub fn has_body_load(section: &Section) -> bool {
    section.extras.gravity_axial != 0.0
}

/// Whether the straight pipe carries an axial force from the loads (a geometric
/// stiffness in the linear model).
#[inline]
pub fn has_axial_force(section: &Section) -> bool {
    section.extras.gravity_axial != 0.0 || section.extras.end_load != 0.0
}

/// Whether the end load follows the tip (non-zero and of kind follower).
#[inline]
pub fn has_follower(section: &Section) -> bool {
    section.extras.end_load != 0.0 && section.extras.end_load_kind == EndLoadKind::Follower
}

/// The axial force of the straight pipe over element j, T(ξ) = t₀ + t₁ ξ [N] (tension
/// positive): the weight's g_x (μ (L − x) + M_tip) and the end load's −P, or `None`
/// without axial load.
pub fn axial_force(section: &Section, j: usize) -> Option<(f64, f64)> {
    let (g, p) = (section.extras.gravity_axial, section.extras.end_load);
    if g == 0.0 && p == 0.0 {
        return None;
    }
    let l = section.element_length();
    let (mut t0, mut t1) = (0.0, 0.0);
    if g != 0.0 {
        t0 = g * (section.mass * (section.length - j as f64 * l) + section.extras.tip_mass);
        t1 = -g * section.mass * l;
    }
    Some((t0 - p, t1))
}

/// The local geometric stiffness of element j in the straight pipe,
/// k_g = ∫ T N_xᵀ N_x dx ([`axial_force`]), with the follower end load's tip term
/// k_g[w₂, θ₂] += P on the last element (module docs); `None` without axial load.
pub fn element_stiffness(section: &Section, j: usize) -> Option<Mat6> {
    let (t0, t1) = axial_force(section, j)?;
    let mut k = geometric_stiffness(section.element_length(), t0, t1);
    if j + 1 == section.n_elements && has_follower(section) {
        k[4][5] += section.extras.end_load;
    }
    Some(k)
}

/// The static axial strain of the loads in the straight pipe at the middle of element j,
/// ε_j = T(x_j + l/2)/EA = e₀ − j e₁, as (e₀, e₁); `None` without axial load.
pub fn static_strain(section: &Section) -> Option<(f64, f64)> {
    let (g, p) = (section.extras.gravity_axial, section.extras.end_load);
    if g == 0.0 && p == 0.0 {
        return None;
    }
    let (l, ea) = (section.element_length(), section.ea);
    Some((
        (g * (section.mass * (section.length - 0.5 * l) + section.extras.tip_mass) - p) / ea,
        g * section.mass * l / ea,
    ))
}

/// Refuses a load that the non-linear analyses (the stepper, statics) do not carry yet:
/// the end load enters the linear analyses only.
pub fn check_nonlinear(section: &Section) -> Result<()> {
    if section.extras.end_load != 0.0 {
        return Err(Error::invalid(
            "end_load",
            section.extras.end_load,
            "0 N in the time step and statics (the end load enters the linear analyses: \
             eigenvalues, flutter, the stability searches, state space)",
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linear::bending_eigenvalues;
    use crate::model::params::Section;

    /// The dimensionless column (EI = L = μ = 1, no flow) under an end load p.
    fn column(p: f64, kind: EndLoadKind, kv: f64) -> Section {
        let mut s = Section::dimensionless(0.0, 0.0, 20).unwrap();
        s.extras.end_load = p;
        s.extras.end_load_kind = kind;
        s.extras.kv_ratio = kv;
        s
    }

    /// The largest real part of the bending eigenvalues, relative to |λ| (> 0 unstable).
    fn growth(s: &Section) -> f64 {
        bending_eigenvalues(s)
            .unwrap()
            .iter()
            .map(|z| z.re - 1e-9 * z.norm())
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// The load between `a` (stable) and `b` (unstable) where stability is lost, by
    /// bisection to 1e-10.
    fn critical(kind: EndLoadKind, kv: f64, mut a: f64, mut b: f64) -> f64 {
        assert!(growth(&column(a, kind, kv)) <= 0.0 && growth(&column(b, kind, kv)) > 0.0);
        while b - a > 1e-10 * b {
            let m = 0.5 * (a + b);
            if growth(&column(m, kind, kv)) > 0.0 {
                b = m;
            } else {
                a = m;
            }
        }
        0.5 * (a + b)
    }

    #[test]
    fn euler_column_buckles_at_a_quarter_pi_squared() {
        let p = critical(EndLoadKind::Dead, 0.0, 1.0, 4.0);
        let exact = std::f64::consts::PI.powi(2) / 4.0;
        assert!((p / exact - 1.0).abs() < 1e-4, "{p}");
        // divergence: the eigenvalue that turns unstable is real
        let z = bending_eigenvalues(&column(1.001 * p, EndLoadKind::Dead, 0.0)).unwrap();
        let worst = z.iter().max_by(|a, b| a.re.total_cmp(&b.re)).unwrap();
        assert!(worst.im.abs() < 1e-6 * worst.norm(), "{worst}");
    }

    #[test]
    fn beck_column_flutters_at_20_05() {
        // Beck (1952): p_cr = 20.051
        let p = critical(EndLoadKind::Follower, 0.0, 15.0, 25.0);
        assert!((p / 20.051 - 1.0).abs() < 1e-4, "{p}");
        let z = bending_eigenvalues(&column(1.001 * p, EndLoadKind::Follower, 0.0)).unwrap();
        let worst = z.iter().max_by(|a, b| a.re.total_cmp(&b.re)).unwrap();
        assert!(worst.im > 1.0, "flutter, not divergence: {worst}");
    }

    #[test]
    fn internal_damping_lowers_beck_load() {
        // the destabilisation paradox (Ziegler 1952): a little Kelvin–Voigt damping
        // lowers the follower load's flutter load well below the undamped 20.05
        let p = critical(EndLoadKind::Follower, 1e-3, 5.0, 25.0);
        assert!(p < 20.051 * 0.95, "{p}");
    }

    #[test]
    fn tensile_load_stiffens() {
        // a tensile end load raises the frequencies of the straight column
        let f = |p: f64| {
            let z = bending_eigenvalues(&column(p, EndLoadKind::Dead, 0.0)).unwrap();
            z.iter().map(|z| z.im).fold(f64::INFINITY, f64::min)
        };
        assert!(f(-5.0) > f(0.0) && f(0.0) > f(1.0));
        // the fundamental of the Euler–Bernoulli cantilever, ω₁ = 1.8751²
        assert!((f(0.0) / 1.875_104_068_711_961f64.powi(2) - 1.0).abs() < 1e-6);
    }
}
