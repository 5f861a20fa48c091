//! Pipe properties in SI units (paper §4 data) and the derived section values.
//!
//! Mass per unit length of pipe and fluid, μp = ρp A and
//! μf = ρf π r_i², bending stiffness EI, axial stiffness EA and the
//! mass ratio β = μf/(μp + μf) (Païdoussis), which must not be confused
//! with Newmark's β (the paper's α, see [`crate::numerics::newmark`]).

use crate::error::{check_non_negative, check_positive, shown, Error, Result};
use crate::names::named_enum;
use std::f64::consts::PI;

/// Largest mesh accepted.
pub const MAX_ELEMENTS: usize = 10_000;

named_enum! {
    /// Which area moment of inertia to use.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
    #[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
    pub enum Inertia("inertia") {
        /// Exact annulus, I = π (D⁴ − D_i⁴)/64.
        #[default]
        Exact = "exact",
        /// Thin-wall approximation I = π r_m³ t with the mean radius r_m = (D − t)/2;
        /// with it the paper's data give the paper's critical speed of 21.2 m/s.
        ThinWall = "thin_wall",
    }
}

named_enum! {
    /// Orientation of the pipe with respect to gravity.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
    #[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
    pub enum Orientation("orientation") {
        /// Gravity acts out of the plane of motion: no effect (the paper's pipe).
        #[default]
        Horizontal = "horizontal",
        /// The free end hangs below the clamp: the weight puts the pipe in tension.
        Hanging = "hanging",
        /// The free end stands above the clamp: the weight compresses the pipe.
        Standing = "standing",
    }
}

impl Orientation {
    /// Sign of the gravity component along the undeformed pipe axis (root → tip):
    /// +1 hanging, −1 standing, 0 horizontal.
    pub fn sign(self) -> f64 {
        match self {
            Orientation::Horizontal => 0.0,
            Orientation::Hanging => 1.0,
            Orientation::Standing => -1.0,
        }
    }
}

named_enum! {
    /// The direction of the end load ([`Pipe::end_load`]) under deformation.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
    #[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
    pub enum EndLoadKind("end_load_kind") {
        /// A dead load: it keeps the direction of the undeformed axis (Euler's column).
        #[default]
        Dead = "dead",
        /// A follower load: it stays tangent to the pipe at the tip, turning with the tip
        /// node's rotation θ_L (Beck's column).
        Follower = "follower",
    }
}

/// Most intermediate springs a pipe may carry.
pub const MAX_SPRINGS: usize = 16;

/// A support spring at a mesh node: translational stiffness `k_w` [N/m] and
/// rotational stiffness `k_theta` [N·m/rad], at x = `x_over_l` · L.
///
/// The translational spring anchors the node to its rest position isotropically in the
/// plane of motion (it acts on u and w alike, so it is the same spring in every rotated
/// element frame); at θ = 0 only its w part couples to bending.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Spring {
    /// Position x/L, 0 < x/L ≤ 1, on a mesh node.
    pub x_over_l: f64,
    /// Translational stiffness k_w [N/m], ≥ 0.
    pub k_w: f64,
    /// Rotational stiffness k_θ [N·m/rad], ≥ 0.
    pub k_theta: f64,
}

/// The springs of a section, by node (a fixed-size list, so that [`Section`] stays `Copy`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct NodeSprings {
    /// (node k = 1 … n, k_w, k_θ) of the first `len` entries.
    pub items: [(usize, f64, f64); MAX_SPRINGS],
    /// Number of springs.
    pub len: usize,
}

impl NodeSprings {
    /// The springs in use.
    pub fn as_slice(&self) -> &[(usize, f64, f64)] {
        &self.items[..self.len]
    }
    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

/// A uniform cantilever pipe conveying fluid, clamped at x = 0, discharging at x = L.
///
/// The flow speed is not a property of the pipe: it is an argument of each analysis.
///
/// Beyond the paper (defaults leave every paper result unchanged): gravity along the
/// pipe for a vertical pipe, Kelvin–Voigt internal and viscous external damping, a tip
/// mass with rotary inertia, and support springs at nodes (see [`Extras`] for the terms
/// they add to the equations).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Pipe {
    /// Young's modulus E \[Pa\], > 0.
    pub youngs_modulus: f64,
    /// Length L \[m\], > 0.
    pub length: f64,
    /// Outer diameter D \[m\], > 0.
    pub outer_diameter: f64,
    /// Wall thickness t \[m\], 0 < t < D/2.
    pub wall_thickness: f64,
    /// Pipe material density ρp [kg/m³], > 0.
    pub pipe_density: f64,
    /// Fluid density ρf [kg/m³], ≥ 0 (0: an empty pipe).
    pub fluid_density: f64,
    /// Number of finite elements, 1 ≤ n ≤ 10 000.
    pub n_elements: usize,
    /// Area moment of inertia model.
    pub inertia: Inertia,
    /// Orientation with respect to gravity.
    pub orientation: Orientation,
    /// Gravitational acceleration g [m/s²], finite, ≥ 0 (used only when not horizontal).
    pub gravity: f64,
    /// Kelvin–Voigt coefficient E* [Pa·s], ≥ 0: stress E ε + E* ε̇ on bending and axial strain.
    pub internal_damping: f64,
    /// External viscous damping c [N·s/m²] per unit length, ≥ 0.
    pub external_damping: f64,
    /// Tip mass M_tip \[kg\], ≥ 0.
    pub tip_mass: f64,
    /// Tip rotary inertia J_tip [kg·m²], ≥ 0.
    pub tip_rotary_inertia: f64,
    /// Support springs at mesh nodes (at most [`MAX_SPRINGS`]).
    pub springs: Vec<Spring>,
    /// Axial end load P \[N\] at the free end, finite: compressive positive, tensile
    /// negative (p = P L²/EI, [`Pipe::end_load_parameter`]).
    pub end_load: f64,
    /// Whether the end load is dead or follows the tip's rotation.
    pub end_load_kind: EndLoadKind,
}

impl Pipe {
    /// The pipe of Lin & Tsai (1997) §4: E = 2.5217e8 Pa, L = 0.6858 m,
    /// D = 9.525e-3 m, t = 1.5875e-3 m, ρp = 852.59 kg/m³, ρf = 1000 kg/m³, 10 elements.
    pub fn lin_tsai_1997() -> Self {
        Pipe {
            youngs_modulus: 2.5217e8,
            length: 0.6858,
            outer_diameter: 9.525e-3,
            wall_thickness: 1.5875e-3,
            pipe_density: 852.59,
            fluid_density: 1000.0,
            n_elements: 10,
            inertia: Inertia::Exact,
            orientation: Orientation::Horizontal,
            gravity: 9.81,
            internal_damping: 0.0,
            external_damping: 0.0,
            tip_mass: 0.0,
            tip_rotary_inertia: 0.0,
            springs: Vec::new(),
            end_load: 0.0,
            end_load_kind: EndLoadKind::Dead,
        }
    }

    /// Checks every field; the error names the field, its value and the valid range.
    pub fn validate(&self) -> Result<()> {
        check_positive("youngs_modulus", self.youngs_modulus)?;
        check_positive("length", self.length)?;
        check_positive("outer_diameter", self.outer_diameter)?;
        check_positive("wall_thickness", self.wall_thickness)?;
        if self.wall_thickness >= 0.5 * self.outer_diameter {
            return Err(Error::invalid(
                "wall_thickness",
                self.wall_thickness,
                format!(
                    "0 < wall_thickness < outer_diameter/2 = {}",
                    0.5 * self.outer_diameter
                ),
            ));
        }
        check_positive("pipe_density", self.pipe_density)?;
        check_non_negative("fluid_density", self.fluid_density)?;
        if self.n_elements < 1 || self.n_elements > MAX_ELEMENTS {
            return Err(Error::invalid(
                "n_elements",
                self.n_elements,
                format!("an integer in [1, {MAX_ELEMENTS}]"),
            ));
        }
        self.check_derived()?;
        self.check_additions()
    }

    /// Checks gravity, damping, tip mass and springs.
    fn check_additions(&self) -> Result<()> {
        if !(self.gravity.is_finite() && self.gravity >= 0.0) {
            return Err(Error::invalid(
                "gravity",
                shown(self.gravity),
                "a finite acceleration >= 0 m/s² (the orientation gives its direction)",
            ));
        }
        check_non_negative("internal_damping", self.internal_damping)?;
        check_non_negative("external_damping", self.external_damping)?;
        check_non_negative("tip_mass", self.tip_mass)?;
        check_non_negative("tip_rotary_inertia", self.tip_rotary_inertia)?;
        if !self.end_load.is_finite() {
            return Err(Error::invalid(
                "end_load",
                shown(self.end_load),
                "a finite force [N] (compressive > 0, tensile < 0)",
            ));
        }
        let mass = self.mu_p() + self.mu_f();
        for (name, value, q) in [
            (
                "internal_damping",
                self.internal_damping,
                self.internal_damping / self.youngs_modulus,
            ),
            (
                "external_damping",
                self.external_damping,
                self.external_damping / mass,
            ),
            ("tip_mass", self.tip_mass, self.tip_mass / mass),
            ("gravity", self.gravity, self.gravity * mass * self.length),
            ("end_load", self.end_load, self.end_load_parameter()),
        ] {
            if !q.is_finite() {
                return Err(Error::invalid(
                    name,
                    shown(value),
                    "a value that keeps the derived damping, mass and weight of the pipe finite",
                ));
            }
        }
        if self.springs.len() > MAX_SPRINGS {
            return Err(Error::invalid(
                "springs",
                format!("{} springs", self.springs.len()),
                format!("at most {MAX_SPRINGS} springs"),
            ));
        }
        for s in &self.springs {
            self.spring_node(s)?;
            check_non_negative("springs k_w", s.k_w)?;
            check_non_negative("springs k_theta", s.k_theta)?;
        }
        Ok(())
    }

    /// The mesh node k (1 … n) of a spring, or an error naming its position.
    fn spring_node(&self, s: &Spring) -> Result<usize> {
        let n = self.n_elements as f64;
        let k = (s.x_over_l * n).round();
        if !(s.x_over_l.is_finite()
            && s.x_over_l > 0.0
            && k >= 1.0 // not the clamped root (a tiny x/L rounds to it)
            && s.x_over_l <= 1.0 + 1e-12
            && (s.x_over_l * n - k).abs() <= 1e-9 * n)
        {
            return Err(Error::invalid(
                "springs x_over_L",
                shown(s.x_over_l),
                format!(
                    "a position 0 < x/L <= 1 on a mesh node, a multiple of 1/n_elements = {}",
                    shown(1.0 / n)
                ),
            ));
        }
        Ok(k as usize)
    }

    /// Gravity component along the undeformed axis, root → tip [m/s²] (+ hanging).
    pub fn gravity_axial(&self) -> f64 {
        self.orientation.sign() * self.gravity
    }

    /// Dimensionless gravity parameter γ = (μp+μf) g L³/EI, signed as in Païdoussis
    /// (γ > 0 hanging, γ < 0 standing, 0 horizontal).
    pub fn gamma(&self) -> f64 {
        (self.mu_p() + self.mu_f()) * self.gravity_axial() * self.length.powi(3) / self.ei()
    }

    /// Dimensionless end load p = P L²/EI (compressive > 0): Euler's dead-load column
    /// buckles at p = π²/4, Beck's follower-load column flutters at p ≈ 20.05.
    pub fn end_load_parameter(&self) -> f64 {
        self.end_load * self.length * self.length / self.ei()
    }

    /// Dimensionless Kelvin–Voigt parameter α = (E*/E) √(EI/((μp+μf) L⁴)).
    pub fn alpha(&self) -> f64 {
        self.internal_damping / self.youngs_modulus
            * (self.ei() / ((self.mu_p() + self.mu_f()) * self.length.powi(4))).sqrt()
    }

    /// Checks the derived section and element values (A, I, EI, EA, μp, μf, and the
    /// element scales EI/l³, EA/l, μl, μl³ that enter (A5)–(A6)): each must be finite
    /// and > 0 (μf ≥ 0, > 0 with fluid), or the inputs overflow or underflow f64. The
    /// error names the input that made it fail, with the other inputs involved.
    fn check_derived(&self) -> Result<()> {
        let ok = |q: f64| q.is_finite() && q > 0.0;
        let (d, t) = (self.outer_diameter, self.wall_thickness);
        // a section value that overflowed blames the diameter; one that underflowed, the
        // wall when it is very thin against the diameter, else the diameter
        let section_input = |q: f64| {
            if q.is_finite() && t < 1e-6 * d {
                ("wall_thickness", t)
            } else {
                ("outer_diameter", d)
            }
        };
        let section = |what: &str, q: f64, unit: &str| {
            let (name, value) = section_input(q);
            Error::invalid(
                name,
                shown(value),
                format!(
                    "a pipe section whose {what} is a finite number > 0 (outer_diameter = {d:e} m, \
                     wall_thickness = {t:e} m give {q:e} {unit})"
                ),
            )
        };
        let (a, i) = (self.area(), self.second_moment());
        if !ok(a) {
            return Err(section("wall area A = π t (D − t)", a, "m²"));
        }
        if !ok(i) {
            return Err(section("second moment of area I", i, "m⁴"));
        }
        let mu_f = self.mu_f();
        if !(mu_f.is_finite() && (mu_f > 0.0 || self.fluid_density == 0.0)) {
            if !self.flow_area().is_finite() || self.flow_area() == 0.0 {
                return Err(section("flow area π (D − 2t)²/4", self.flow_area(), "m²"));
            }
            return Err(Error::invalid(
                "fluid_density",
                shown(self.fluid_density),
                format!(
                    "a density whose fluid mass per length μf = ρf π (D − 2t)²/4 is finite (and > 0 \
                     unless ρf = 0): it is {mu_f:e} kg/m"
                ),
            ));
        }
        let product = |name: &'static str, value: f64, what: &str, q: f64, unit: &str| {
            Error::invalid(
                name,
                shown(value),
                format!("a value whose {what} is a finite number > 0: it is {q:e} {unit}"),
            )
        };
        let (e, rho_p) = (self.youngs_modulus, self.pipe_density);
        if !ok(self.ei()) {
            return Err(product(
                "youngs_modulus",
                e,
                &format!("bending stiffness EI (I = {i:e} m⁴)"),
                self.ei(),
                "N·m²",
            ));
        }
        if !ok(self.ea()) {
            return Err(product(
                "youngs_modulus",
                e,
                &format!("axial stiffness EA (A = {a:e} m²)"),
                self.ea(),
                "N",
            ));
        }
        if !ok(self.mu_p()) {
            return Err(product(
                "pipe_density",
                rho_p,
                &format!("pipe mass per length μp = ρp A (A = {a:e} m²)"),
                self.mu_p(),
                "kg/m",
            ));
        }
        let mass = self.mu_p() + mu_f;
        if !ok(mass) {
            return Err(product(
                "pipe_density",
                rho_p,
                "total mass per length μp + μf",
                mass,
                "kg/m",
            ));
        }
        let l = self.element_length();
        for (what, q) in [
            ("element length l = L/n", l),
            ("element bending stiffness EI/l³", self.ei() / (l * l * l)),
            ("element axial stiffness EA/l", self.ea() / l),
            ("element mass μ l", mass * l),
            ("element rotary mass μ l³", mass * l * l * l),
        ] {
            if !ok(q) {
                return Err(Error::invalid(
                    "length",
                    shown(self.length),
                    format!(
                        "a length whose {what} is a finite number > 0 with n_elements = {} (it is {q:e})",
                        self.n_elements
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Inner diameter D − 2t \[m\].
    pub fn inner_diameter(&self) -> f64 {
        self.outer_diameter - 2.0 * self.wall_thickness
    }
    /// Wall cross-section area A = π(D² − D_i²)/4 \[m²\].
    ///
    /// Evaluated as π t (D − t), which equals it without the cancellation of
    /// D² − D_i² for a thin wall.
    pub fn area(&self) -> f64 {
        let (d, t) = (self.outer_diameter, self.wall_thickness);
        PI * t * (d - t)
    }
    /// Flow cross-section area π D_i²/4 \[m²\].
    pub fn flow_area(&self) -> f64 {
        let di = self.inner_diameter();
        PI * di * di / 4.0
    }
    /// Area moment of inertia I \[m⁴\] according to [`Pipe::inertia`] (the exact annulus
    /// evaluated without cancellation, as [`Pipe::area`]).
    pub fn second_moment(&self) -> f64 {
        match self.inertia {
            Inertia::Exact => {
                // π(D⁴ − Dᵢ⁴)/64 = π t (D − t)(D² + Dᵢ²)/16, free of the cancellation
                let (d, t, di) = (
                    self.outer_diameter,
                    self.wall_thickness,
                    self.inner_diameter(),
                );
                PI * t * (d - t) * (d * d + di * di) / 16.0
            }
            Inertia::ThinWall => {
                let rm = 0.5 * (self.outer_diameter - self.wall_thickness);
                PI * rm.powi(3) * self.wall_thickness
            }
        }
    }
    /// Bending stiffness EI [N·m²].
    pub fn ei(&self) -> f64 {
        self.youngs_modulus * self.second_moment()
    }
    /// Axial stiffness EA \[N\].
    pub fn ea(&self) -> f64 {
        self.youngs_modulus * self.area()
    }
    /// Pipe mass per unit length μp [kg/m].
    pub fn mu_p(&self) -> f64 {
        self.pipe_density * self.area()
    }
    /// Fluid mass per unit length μf [kg/m].
    pub fn mu_f(&self) -> f64 {
        self.fluid_density * self.flow_area()
    }
    /// Mass ratio β = μf/(μp + μf) (Païdoussis' β, not Newmark's).
    pub fn mass_ratio(&self) -> f64 {
        self.mu_f() / (self.mu_p() + self.mu_f())
    }
    /// Element length l = L/n \[m\].
    pub fn element_length(&self) -> f64 {
        self.length / self.n_elements as f64
    }
    /// Number of free degrees of freedom, 3 n (root clamped).
    pub fn n_dof(&self) -> usize {
        3 * self.n_elements
    }
    /// Dimensionless flow speed u = vL√(μf/EI).
    pub fn dimensionless_speed(&self, flow_speed: f64) -> f64 {
        flow_speed * self.length * (self.mu_f() / self.ei()).sqrt()
    }
    /// Checks a flow speed for this pipe: [`check_flow_speed`], and the fluid terms it
    /// makes (μf v² / l in the element stiffness, with room for their sums) finite.
    pub fn check_flow_speed(&self, v: f64) -> Result<()> {
        check_flow_speed(v)?;
        let flux = self.mu_f() * v * v;
        if (1e3 * flux / self.element_length()).is_finite() {
            Ok(())
        } else {
            Err(Error::invalid(
                "flow_speed",
                v,
                format!(
                    "a speed whose fluid momentum flux μf v² over an element length stays in the float \
                     range (μf = {} kg/m, l = {} m)",
                    shown(self.mu_f()),
                    shown(self.element_length())
                ),
            ))
        }
    }
    /// Section data for the assembly at flow speed `v`.
    pub fn section(&self, flow_speed: f64) -> Section {
        let mu_f = self.mu_f();
        let mut springs = NodeSprings::default();
        for s in &self.springs {
            if let (Ok(k), true) = (self.spring_node(s), springs.len < MAX_SPRINGS) {
                springs.items[springs.len] = (k, s.k_w, s.k_theta);
                springs.len += 1;
            }
        }
        Section {
            n_elements: self.n_elements,
            length: self.length,
            ei: self.ei(),
            ea: self.ea(),
            mass: self.mu_p() + mu_f,
            mu_f_v: mu_f * flow_speed,
            mu_f_v2: mu_f * flow_speed * flow_speed,
            extras: Extras {
                gravity_axial: self.gravity_axial(),
                kv_ratio: self.internal_damping / self.youngs_modulus,
                external_damping: self.external_damping,
                tip_mass: self.tip_mass,
                tip_rotary_inertia: self.tip_rotary_inertia,
                springs,
                mu_f_vdot: 0.0,
                end_load: self.end_load,
                end_load_kind: self.end_load_kind,
            },
        }
    }
}

/// Everything the assembly needs: a uniform beam with a moving fluid, described by the
/// products that enter (A5)–(A6). Physical pipes build it with [`Pipe::section`];
/// the dimensionless form of Gregory & Païdoussis (EI = L = μp + μf = 1,
/// μf v = u√β, μf v² = u²) with [`Section::dimensionless`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Section {
    /// Number of elements.
    pub n_elements: usize,
    /// Pipe length \[m\].
    pub length: f64,
    /// Bending stiffness EI [N·m²].
    pub ei: f64,
    /// Axial stiffness EA \[N\].
    pub ea: f64,
    /// Total mass per length μp + μf [kg/m].
    pub mass: f64,
    /// μf v [kg/s].
    pub mu_f_v: f64,
    /// μf v² \[N\].
    pub mu_f_v2: f64,
    /// Gravity, damping, tip mass, springs and unsteady flow (all zero: the paper's pipe).
    pub extras: Extras,
}

/// The terms beyond the paper, with the equation of motion they give to the linear
/// model (w transverse, x from the clamp, μ = μp + μf, T(x) the axial force):
/// ```text
/// μ ẅ + c ẇ + EI (w'''' + (E*/E) ẇ'''') + μf v² w'' + 2 μf v ẇ' + μf v̇ (L − x) w''
///   − [T(x) w']' = 0,      T(x) = g_x (μ (L − x) + M_tip) − P
/// ```
/// with the end load P (compressive > 0; at x = L, EI w''' + P w' = 0 for a dead end
/// load, EI w''' = 0 for a follower one, see [`crate::model::loads`]), g_x the gravity component along the axis (+g hanging, −g standing): for the
/// hanging pipe without tip mass −[T w']' = −μ g [(L − x) w']' (Païdoussis 1998, §3.3,
/// §3.5). FE forms: K_g = Σ ∫ T(x) N_xᵀN_x dx (linear model only: in the non-linear
/// model the weight is a dead load, the static start stretches the pipe and the
/// co-rotated axial force carries it), C_kv = (E*/E) k_p per element in its own frame
/// (bending and axial strain rates, not rigid motion), C_e = (c/μ) m (isotropic viscous
/// drag on the absolute velocity), K_v̇ = μf v̇ Σ ∫ (L − x) NᵀN_xx dx, and M_tip (on u
/// and w) and J_tip (on θ) at the tip node, which carry the end conditions
/// EI w''(L) = −J_tip ẅ'(L), EI w'''(L) = M_tip ẅ(L) of the continuum problem.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Extras {
    /// g_x [m/s²]: gravity along the undeformed axis, root → tip (+ hanging).
    pub gravity_axial: f64,
    /// E*/E \[s\].
    pub kv_ratio: f64,
    /// External damping c [N·s/m²].
    pub external_damping: f64,
    /// M_tip \[kg\].
    pub tip_mass: f64,
    /// J_tip [kg·m²].
    pub tip_rotary_inertia: f64,
    /// Node springs.
    pub springs: NodeSprings,
    /// μf v̇ [N/m] (unsteady flow; 0 for a steady one).
    pub mu_f_vdot: f64,
    /// End load P \[N\], compressive positive ([`crate::model::loads`]).
    pub end_load: f64,
    /// Dead or follower end load.
    pub end_load_kind: EndLoadKind,
}

impl Extras {
    /// Whether any term beyond the paper is present.
    pub fn any(&self) -> bool {
        *self != Extras::default()
    }
}

impl Section {
    /// Dimensionless clamped–free pipe: η'''' + u²η'' + 2u√β η̇' + η̈ = 0.
    ///
    /// β = 0 with u fixed is Beck's column (a follower load u² at the tip).
    /// The axial stiffness (decoupled from bending) is set to 1e4.
    pub fn dimensionless(u: f64, beta: f64, n_elements: usize) -> Result<Self> {
        check_non_negative("u", u)?;
        if !(beta.is_finite() && (0.0..1.0).contains(&beta)) {
            return Err(Error::invalid("beta", beta, "a mass ratio in [0, 1)"));
        }
        if !(1..=MAX_ELEMENTS).contains(&n_elements) {
            return Err(Error::invalid(
                "n_elements",
                n_elements,
                format!("an integer in [1, {MAX_ELEMENTS}]"),
            ));
        }
        Ok(Section {
            n_elements,
            length: 1.0,
            ei: 1.0,
            ea: 1.0e4,
            mass: 1.0,
            mu_f_v: u * beta.sqrt(),
            mu_f_v2: u * u,
            extras: Extras::default(),
        })
    }
    /// Element length \[m\].
    pub fn element_length(&self) -> f64 {
        self.length / self.n_elements as f64
    }
    /// Free DOFs.
    pub fn n_dof(&self) -> usize {
        3 * self.n_elements
    }
}

/// Checks a flow speed: finite and ≥ 0. A negative speed is refused on purpose:
/// reversing v in this discharging-pipe model gives spurious flutter at every speed,
/// it is not an aspirating pipe.
pub fn check_flow_speed(v: f64) -> Result<()> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(Error::invalid(
            "flow_speed",
            v,
            "a finite speed >= 0 m/s (negative speeds are refused: this discharging-pipe model is not an aspirating pipe)",
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_section_values() {
        let p = Pipe::lin_tsai_1997();
        p.validate().unwrap();
        let di: f64 = 9.525e-3 - 2.0 * 1.5875e-3;
        assert!((p.mu_f() - 1000.0 * PI * di * di / 4.0).abs() < 1e-15);
        let b = p.mass_ratio();
        assert!(b > 0.0 && b < 1.0);
        let mut q = p.clone();
        q.inertia = Inertia::ThinWall;
        // thin-wall I is smaller than the exact annulus I for this thick wall
        assert!(q.second_moment() < p.second_moment());
    }

    #[test]
    fn validation_names_the_argument() {
        let mut p = Pipe::lin_tsai_1997();
        p.wall_thickness = 0.6 * p.outer_diameter;
        match p.validate() {
            Err(Error::InvalidParameter { name, .. }) => assert_eq!(name, "wall_thickness"),
            e => panic!("{e:?}"),
        }
        let mut p = Pipe::lin_tsai_1997();
        p.fluid_density = 0.0;
        p.validate().unwrap();
        p.fluid_density = f64::NAN;
        assert!(p.validate().is_err());
        let mut p = Pipe::lin_tsai_1997();
        p.n_elements = 0;
        assert!(p.validate().is_err());
        assert!(check_flow_speed(-1.0).is_err());
    }

    fn refused_for(p: &Pipe) -> &'static str {
        match p.validate() {
            Err(Error::InvalidParameter { name, .. }) => name,
            r => panic!("{p:?} accepted: {r:?}"),
        }
    }

    #[test]
    fn derived_values_that_overflow_or_underflow_are_refused_naming_the_input() {
        // D⁴ overflows: I would be NaN
        let mut p = Pipe::lin_tsai_1997();
        p.outer_diameter = 1e100;
        p.wall_thickness = 1e99;
        assert_eq!(refused_for(&p), "outer_diameter");
        // I underflows to 0 on a tiny section
        let mut p = Pipe::lin_tsai_1997();
        p.outer_diameter = 1e-90;
        p.wall_thickness = 1e-91;
        assert_eq!(refused_for(&p), "outer_diameter");
        // E I overflows (I ≈ 290 m⁴)
        let mut p = Pipe::lin_tsai_1997();
        p.outer_diameter = 10.0;
        p.wall_thickness = 1.0;
        p.youngs_modulus = 1e307;
        assert_eq!(refused_for(&p), "youngs_modulus");
        // ρp A underflows
        let mut p = Pipe::lin_tsai_1997();
        p.pipe_density = 5e-324;
        assert_eq!(refused_for(&p), "pipe_density");
        // EI/l³ overflows on a tiny pipe
        let mut p = Pipe::lin_tsai_1997();
        p.length = 1e-110;
        assert_eq!(refused_for(&p), "length");
    }

    /// A change of a pipe and the parameter its validator names for it.
    type Case = (fn(&mut Pipe), &'static str);

    #[test]
    fn options_beyond_the_paper_are_checked_by_the_pipe_validator() {
        let cases: [Case; 8] = [
            (|p| p.gravity = -1.0, "gravity"),
            (|p| p.gravity = f64::INFINITY, "gravity"),
            (|p| p.internal_damping = f64::NAN, "internal_damping"),
            (|p| p.external_damping = -1.0, "external_damping"),
            (|p| p.tip_mass = -1.0, "tip_mass"),
            (|p| p.tip_rotary_inertia = -1.0, "tip_rotary_inertia"),
            (
                |p| {
                    p.springs = vec![Spring {
                        x_over_l: 0.55,
                        k_w: 1.0,
                        k_theta: 0.0,
                    }]
                },
                "springs x_over_L",
            ),
            (
                |p| {
                    p.springs = vec![Spring {
                        x_over_l: 0.5,
                        k_w: -1.0,
                        k_theta: 0.0,
                    }]
                },
                "springs k_w",
            ),
        ];
        for (change, name) in cases {
            let mut p = Pipe::lin_tsai_1997();
            change(&mut p);
            assert_eq!(refused_for(&p), name);
        }
        assert!(Orientation::parse("sideways").is_err());
        // the defaults add nothing to the section
        assert!(!Pipe::lin_tsai_1997().section(22.0).extras.any());
        let mut p = Pipe::lin_tsai_1997();
        p.orientation = Orientation::Standing;
        p.springs = vec![Spring {
            x_over_l: 0.5,
            k_w: 3.0,
            k_theta: 0.5,
        }];
        p.validate().unwrap();
        let s = p.section(0.0);
        assert_eq!(s.extras.gravity_axial, -9.81);
        assert_eq!(s.extras.springs.as_slice(), &[(5, 3.0, 0.5)]);
        assert!((p.gamma() + s.mass * 9.81 * p.length.powi(3) / p.ei()).abs() < 1e-12);
    }

    #[test]
    fn floats_in_messages_are_short() {
        assert_eq!(shown(1e100), "1e100");
        assert_eq!(shown(2.5e-300), "2.5e-300");
        assert_eq!(shown(0.471), "0.471");
        assert_eq!(shown(22.0), "22");
        let mut p = Pipe::lin_tsai_1997();
        p.outer_diameter = 1e100;
        p.wall_thickness = 1e99;
        let msg = p.validate().unwrap_err().to_string();
        assert!(msg.len() < 300 && msg.contains("1e100"), "{msg}");
    }

    #[test]
    fn thin_wall_section_is_exact_without_cancellation() {
        // D² − Dᵢ² would round to 0 here; π t (D − t) does not
        let mut p = Pipe::lin_tsai_1997();
        p.outer_diameter = 1.0;
        p.wall_thickness = 1e-17;
        p.validate().unwrap();
        let a = PI * 1e-17 * (1.0 - 1e-17);
        assert!((p.area() / a - 1.0).abs() < 1e-15);
        // I → π D³ t/8 for a thin wall
        assert!((p.second_moment() / (PI * 1e-17 / 8.0) - 1.0).abs() < 1e-15);
        // the paper's section agrees with the textbook formulas to round-off
        let p = Pipe::lin_tsai_1997();
        let (d, di) = (p.outer_diameter, p.inner_diameter());
        assert!((p.area() / (PI * (d * d - di * di) / 4.0) - 1.0).abs() < 1e-14);
        assert!((p.second_moment() / (PI * (d.powi(4) - di.powi(4)) / 64.0) - 1.0).abs() < 1e-14);
    }
}
