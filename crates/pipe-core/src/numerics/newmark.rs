//! Newmark integration constants, eqs. (5) and (9).
//!
//! ```text
//! a0 = 1/(β Δt²)   a1 = γ/(β Δt)   a2 = 1/(β Δt)   a3 = 1/(2β) − 1
//! a4 = γ/β − 1     a5 = Δt/2 (γ/β − 2)   a6 = Δt (1 − γ)   a7 = γ Δt
//! ```
//! The paper calls (β, γ) (α, δ) and uses the average-acceleration rule
//! α = 1/4, δ = 1/2 ([`NewmarkParams::AVERAGE_ACCELERATION`]): second-order accurate
//! (γ = 1/2) and unconditionally stable for linear systems (β ≥ γ/2 ≥ 1/4); γ > 1/2
//! adds numerical damping. Here β is Newmark's, not the mass ratio of [`crate::model::params`].

use crate::error::{check_positive, Error, Result};
use crate::names::named_enum;

/// Newmark parameters (β, γ) = the paper's (α, δ).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct NewmarkParams {
    /// β (the paper's α), 0 < β ≤ 1/2.
    pub beta: f64,
    /// γ (the paper's δ), 0 < γ ≤ 1.
    pub gamma: f64,
}

impl NewmarkParams {
    /// Average acceleration (trapezoidal rule): α = 1/4, δ = 1/2, as in the paper.
    pub const AVERAGE_ACCELERATION: NewmarkParams = NewmarkParams {
        beta: 0.25,
        gamma: 0.5,
    };
}

impl Default for NewmarkParams {
    fn default() -> Self {
        Self::AVERAGE_ACCELERATION
    }
}

/// The constants a0 … a7 for a time step Δt.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewmarkCoeffs {
    /// Time step Δt \[s\].
    pub dt: f64,
    /// a0 … a7 of (5), (9).
    pub a: [f64; 8],
}

impl NewmarkCoeffs {
    /// Validates Δt > 0, 0 < β ≤ 1/2, 0 < γ ≤ 1 and computes the constants.
    pub fn new(dt: f64, p: NewmarkParams) -> Result<Self> {
        check_positive("dt", dt)?;
        if !(p.beta.is_finite() && p.beta > 0.0 && p.beta <= 0.5) {
            return Err(Error::invalid(
                "beta",
                p.beta,
                "Newmark beta in (0, 0.5] (the paper's alpha = 0.25)",
            ));
        }
        if !(p.gamma.is_finite() && p.gamma > 0.0 && p.gamma <= 1.0) {
            return Err(Error::invalid(
                "gamma",
                p.gamma,
                "Newmark gamma in (0, 1] (the paper's delta = 0.5)",
            ));
        }
        Self::compute(dt, p.beta, p.gamma)
    }

    /// The constants for any (β, γ) > 0 (no range check beyond Δt > 0): the generalized-α
    /// method uses γ up to 3/2 and β up to 1. An error if a constant is not finite (Δt so
    /// small that 1/(βΔt²) overflows).
    pub fn compute(dt: f64, b: f64, g: f64) -> Result<Self> {
        check_positive("dt", dt)?;
        let c = NewmarkCoeffs {
            dt,
            a: [
                1.0 / (b * dt * dt),
                g / (b * dt),
                1.0 / (b * dt),
                1.0 / (2.0 * b) - 1.0,
                g / b - 1.0,
                dt / 2.0 * (g / b - 2.0),
                dt * (1.0 - g),
                g * dt,
            ],
        };
        if c.a.iter().any(|x| !x.is_finite()) {
            return Err(Error::invalid(
                "dt",
                dt,
                format!(
                    "a time step whose integration constants are finite (1/(beta dt^2) = {:e})",
                    c.a[0]
                ),
            ));
        }
        Ok(c)
    }
}

/// Generalized-α parameters (Chung & Hulbert 1993) for a spectral radius at infinity
/// ρ∞ ∈ [0, 1]:
/// ```text
/// α_m = (2ρ∞ − 1)/(ρ∞ + 1)   α_f = ρ∞/(ρ∞ + 1)   γ = 1/2 − α_m + α_f   β = (1 − α_m + α_f)²/4
/// ```
/// Second-order accurate, unconditionally stable for linear systems, with high-frequency
/// dissipation set by ρ∞ (ρ∞ = 1: none, the trapezoidal rule; ρ∞ = 0: asymptotic
/// annihilation). The step weights the equation of motion as
/// M D̈_{n+1−α_m} + C Ḋ_{n+1−α_f} + K D_{n+1−α_f} = R_{n+1−α_f}, x_{n+1−α} = (1−α)x_{n+1} + α x_n.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct GeneralizedAlpha {
    /// Spectral radius at infinite frequency ρ∞.
    pub rho_inf: f64,
    /// α_m (inertia weight of the old level).
    pub alpha_m: f64,
    /// α_f (force weight of the old level).
    pub alpha_f: f64,
    /// Newmark β of the method.
    pub beta: f64,
    /// Newmark γ of the method.
    pub gamma: f64,
}

impl GeneralizedAlpha {
    /// The parameters for ρ∞ ∈ [0, 1].
    pub fn new(rho_inf: f64) -> Result<Self> {
        if !(rho_inf.is_finite() && (0.0..=1.0).contains(&rho_inf)) {
            return Err(Error::invalid(
                "rho_inf",
                rho_inf,
                "a spectral radius at infinity in [0, 1]",
            ));
        }
        let alpha_m = (2.0 * rho_inf - 1.0) / (rho_inf + 1.0);
        let alpha_f = rho_inf / (rho_inf + 1.0);
        let gamma = 0.5 - alpha_m + alpha_f;
        let beta = 0.25 * (1.0 - alpha_m + alpha_f).powi(2);
        Ok(GeneralizedAlpha {
            rho_inf,
            alpha_m,
            alpha_f,
            beta,
            gamma,
        })
    }
}

named_enum! {
    /// Which time integrator, by name: what [`Integrator::parse`] reads and
    /// [`Integrator::name`] gives.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub enum IntegratorKind("integrator") {
        /// [`Integrator::Newmark`].
        Newmark = "newmark",
        /// [`Integrator::GeneralizedAlpha`].
        GeneralizedAlpha = "generalized_alpha",
    }
}

/// The time integrator.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[non_exhaustive]
pub enum Integrator {
    /// Newmark (β, γ) = the paper's (α, δ), eqs. (5), (9).
    Newmark(NewmarkParams),
    /// Generalized-α (Chung & Hulbert 1993) with the spectral radius at infinity ρ∞.
    GeneralizedAlpha(GeneralizedAlpha),
}

impl Integrator {
    /// Accepted names, in the order the Python layer and the CLI list them.
    pub const NAMES: [&'static str; IntegratorKind::NAMES.len()] = IntegratorKind::NAMES;
    /// Which integrator this is.
    pub fn kind(&self) -> IntegratorKind {
        match self {
            Integrator::Newmark(_) => IntegratorKind::Newmark,
            Integrator::GeneralizedAlpha(_) => IntegratorKind::GeneralizedAlpha,
        }
    }
    /// The name of this integrator.
    pub fn name(&self) -> &'static str {
        self.kind().name()
    }
    /// Parses a name with its parameters (β, γ for Newmark; ρ∞ for generalized-α).
    pub fn parse(name: &str, beta: f64, gamma: f64, rho_inf: f64) -> Result<Self> {
        Ok(match IntegratorKind::parse(name)? {
            IntegratorKind::Newmark => Integrator::Newmark(NewmarkParams { beta, gamma }),
            IntegratorKind::GeneralizedAlpha => {
                Integrator::GeneralizedAlpha(GeneralizedAlpha::new(rho_inf)?)
            }
        })
    }
    /// The Newmark (β, γ) that the displacement and velocity updates use.
    pub fn newmark(&self) -> NewmarkParams {
        match self {
            Integrator::Newmark(p) => *p,
            Integrator::GeneralizedAlpha(g) => NewmarkParams {
                beta: g.beta,
                gamma: g.gamma,
            },
        }
    }
    /// (α_m, α_f): both zero for Newmark.
    pub fn alphas(&self) -> (f64, f64) {
        match self {
            Integrator::Newmark(_) => (0.0, 0.0),
            Integrator::GeneralizedAlpha(g) => (g.alpha_m, g.alpha_f),
        }
    }
    /// The integration constants a0 … a7 for Δt (validated).
    pub fn coeffs(&self, dt: f64) -> Result<NewmarkCoeffs> {
        match self {
            Integrator::Newmark(p) => NewmarkCoeffs::new(dt, *p),
            Integrator::GeneralizedAlpha(g) => NewmarkCoeffs::compute(dt, g.beta, g.gamma),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// SDOF oscillator ẍ + ω²x = 0 with the scheme (3)–(9): the average-acceleration
    /// rule keeps the amplitude and has a second-order period error.
    fn run(dt: f64, t_end: f64) -> (f64, f64) {
        let c = NewmarkCoeffs::new(dt, NewmarkParams::default()).unwrap().a;
        let (m, k) = (1.0, 4.0 * std::f64::consts::PI.powi(2)); // 1 Hz
        let (mut d, mut v, mut a) = (1.0, 0.0, -k);
        let n = (t_end / dt).round() as usize;
        let mut emax: f64 = 0.0;
        for _ in 0..n {
            let kh = k + c[0] * m;
            let rh = m * (c[0] * d + c[2] * v + c[3] * a);
            let dn = rh / kh;
            let an = c[0] * (dn - d) - c[2] * v - c[3] * a;
            v += c[6] * a + c[7] * an;
            a = an;
            d = dn;
            let e = 0.5 * m * v * v + 0.5 * k * d * d;
            emax = emax.max((e / (0.5 * k) - 1.0).abs());
        }
        (d, emax)
    }

    #[test]
    fn sdof_energy_conserved_and_second_order() {
        let (_, e) = run(0.01, 10.0);
        assert!(e < 1e-12, "energy drift {e}");
        // at a zero crossing the error is linear in the phase error, O(Δt²)
        let exact = (2.0 * std::f64::consts::PI * 10.25).cos();
        let e1 = (run(0.01, 10.25).0 - exact).abs();
        let e2 = (run(0.005, 10.25).0 - exact).abs();
        let order = (e1 / e2).log2();
        assert!((order - 2.0).abs() < 0.1, "order {order}");
    }

    #[test]
    fn rejects_bad_parameters() {
        assert!(NewmarkCoeffs::new(0.0, NewmarkParams::default()).is_err());
        assert!(NewmarkCoeffs::new(
            1e-3,
            NewmarkParams {
                beta: 0.0,
                gamma: 0.5
            }
        )
        .is_err());
        assert!(NewmarkCoeffs::new(
            1e-3,
            NewmarkParams {
                beta: 0.25,
                gamma: f64::NAN
            }
        )
        .is_err());
    }
}
