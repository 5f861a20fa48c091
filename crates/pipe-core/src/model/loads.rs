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
//! with g_x the gravity component along the undeformed axis (+g hanging, −g standing),
//! μ = μp + μf (Païdoussis 1998, §3.3). In the step the rigid field enters the history
//! terms of (4) at every node, so that the weight follows the rotated element masses (a
//! dead load); statics uses the same field (F_g = Tᵀ m T r_g per element).
//!
//! Every contribution is a function of the [`Section`] alone: a load that is absent
//! contributes nothing and costs nothing (the `Option`s and flags below).

use crate::model::element::{geometric_stiffness, Mat6, Vec6};
use crate::model::params::Section;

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
    section.extras.gravity_axial != 0.0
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
    section.extras.gravity_axial != 0.0
}

/// The axial force of the straight pipe over element j, T(ξ) = t₀ + t₁ ξ [N] (tension
/// positive): the weight's T(x) = g_x (μ (L − x) + M_tip), or `None` without axial load.
pub fn axial_force(section: &Section, j: usize) -> Option<(f64, f64)> {
    let g = section.extras.gravity_axial;
    if g == 0.0 {
        return None;
    }
    let l = section.element_length();
    let t0 = g * (section.mass * (section.length - j as f64 * l) + section.extras.tip_mass);
    Some((t0, -g * section.mass * l))
}

/// The local geometric stiffness of element j in the straight pipe,
/// k_g = ∫ T N_xᵀ N_x dx ([`axial_force`]), or `None` without axial load.
pub fn element_stiffness(section: &Section, j: usize) -> Option<Mat6> {
    let (t0, t1) = axial_force(section, j)?;
    Some(geometric_stiffness(section.element_length(), t0, t1))
}

/// The static axial strain of the loads in the straight pipe at the middle of element j,
/// ε_j = T(x_j + l/2)/EA = e₀ − j e₁, as (e₀, e₁); `None` without axial load.
pub fn static_strain(section: &Section) -> Option<(f64, f64)> {
    let g = section.extras.gravity_axial;
    if g == 0.0 {
        return None;
    }
    let (l, ea) = (section.element_length(), section.ea);
    Some((
        g * (section.mass * (section.length - 0.5 * l) + section.extras.tip_mass) / ea,
        g * section.mass * l / ea,
    ))
}
