//! The correctors of a step beyond the paper's single solve, and their one convergence
//! test, which returns a typed status ([`Convergence`]).
//!
//! ```text
//! fixed point   ‖D_{i+1} − D_i‖∞ ≤ CORRECTOR_TOL · L
//! newton_full   ‖S(D_{i+1} − D_i)‖∞ ≤ NEWTON_RTOL · max(‖S D_{i+1}‖∞, 1e-3 L)
//!               (S scales the rotations by the element length l), or the round-off floor:
//!               the increment stopped halving below NEWTON_FLOOR of the state
//! newton        the same, or, from the second pass, θ/(1 − θ) δ ≤ NEWTON_LOCAL · e, with
//!               δ = ‖S(D_{i+1} − D_i)‖∞, θ = δ/δ_prev the contraction of the last two
//!               increments (θ/(1 − θ) δ bounds the iterate's remaining error, Hairer &
//!               Wanner 1996, IV.8) and e the step's own local time-discretisation error
//!               (Zienkiewicz & Xie 1991): e = |β − 1/6| Δt² ‖S(a_{n+1} − a_n)‖∞ with
//!               a_{n+1} of (7) at D_{i+1}
//! ```
//!
//! Once the iterate's remaining error is a hundredth of the step's truncation error,
//! further passes change the step by far less than its own error.
//!
//! The passes of a step (`crate::step`): `fixed_point` and `newton_full` start from the
//! paper's lagged solve D₀ = K̂(θⁿ)⁻¹R̂(θⁿ) and iterate from it (`newton_full` with a new
//! tangent every pass). `newton` starts instead from the predictor
//! D_p = Dⁿ + Δt Ḋⁿ + Δt²/2 D̈ⁿ ((7), (8) with D̈^{n+1} = D̈ⁿ, any β, γ, α_m, α_f), whose
//! error β Δt² |D̈^{n+1} − D̈ⁿ| is O(Δt³) on a smooth motion: its first solve is a Newton
//! pass from D_p (tangent J(D_p) factorised), whose increment is the first of the test, and
//! its second a chord pass, the residual at the new iterate solved with the same factorised
//! J(D_p). The second increment gives the contraction θ, and on the paper's pipe the test
//! stops there: two solves per step, one factorisation. The chord pass's contraction,
//! ‖J(D_p)⁻¹(J(D_p) − J(D*))‖ ≈ c ‖D_p − D*‖, is of the order of the Newton contraction the
//! test measures, so the θ/(1 − θ) δ estimate holds for it; later passes (where the test
//! has not stopped) are full Newton passes. Where the predictor is off (a first pass from it
//! moving the iterate by more than `crate::step::PREDICTOR_ANGLE` = 0.05 of the element
//! length, i.e. chord angles off by more than about 0.05 rad, outside Newton's range: the
//! stiff acceleration content of a start on a fine mesh) or the passes do not
//! converge, the step starts again from the lagged solve with full Newton passes; the
//! solves of both attempts are counted, and a step is unconverged only if the second one
//! is. On an integrator that leaves the stiff content undamped (Newmark, generalized-α at
//! ρ∞ = 1), where the first pass moves the iterate by more than the step's motion
//! ‖S(D₁ − Dⁿ)‖∞ (the predictor farther off than Dⁿ: undamped stiff acceleration content),
//! two increments are no estimate of the contraction and the step goes on (the chord pass,
//! then Newton passes) to `NEWTON_RTOL` of the state (without this, Beck's follower-load runs
//! on average-acceleration Newmark drifted by 12 % in amplitude over 10 periods);
//! generalized-α at ρ∞ < 1 damps that content and needs no such guard (controlled and
//! decaying runs at ρ∞ = 0.9: 2.000 solves per step, within 3e-4 of their Δt error). The control law (21), solved with each pass,
//! takes K̂⁻¹H from the pass's factorised matrix, the tangent at the predictor after the
//! chord pass.

use crate::names::named_enum;

/// Fixed-point corrector convergence tolerance, relative to the pipe length.
pub const CORRECTOR_TOL: f64 = 1e-10;
/// Newton corrector tolerance: ‖ΔD‖∞ ≤ NEWTON_RTOL · max(‖D‖∞, 1e-3 L), with the rotation
/// DOFs scaled by the element length so that one tolerance fits u, w and θ at any mesh.
pub const NEWTON_RTOL: f64 = 1e-9;
/// The step-accuracy Newton corrector stops when the iterate's estimated remaining error is
/// below this share of the step's local time-discretisation error.
pub const NEWTON_LOCAL: f64 = 1e-2;
/// A Newton increment that stops shrinking (less than halved) below this share of the
/// state has reached the round-off floor of the step (fine meshes): the step is converged.
pub const NEWTON_FLOOR: f64 = 1e-6;

named_enum! {
    /// The corrector of a step with `iterations` > 0.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    #[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
    pub enum Corrector("corrector") {
        /// Newton's method on the step residual with the tangent of the formulation (the
        /// geometric terms included), at the step's accuracy: from the predictor, a Newton
        /// pass then chord passes on its factorisation (module docs); stops when the
        /// iterate's estimated remaining error, rotations scaled by the element length, is
        /// below [`NEWTON_LOCAL`] of the step's local time-discretisation error, or the
        /// increment below [`NEWTON_RTOL`] of the state.
        Newton = "newton",
        /// Full Newton (a new tangent every pass) from the paper's lagged solve, converged
        /// to [`NEWTON_RTOL`] of the state or the round-off floor at every step, whatever the
        /// step's own error (for shooting on periodic orbits and other uses that need each
        /// step's equations solved exactly).
        NewtonFull = "newton_full",
        /// The earlier fixed-point corrector: rebuild the geometry, K̂ and R_f from the latest
        /// D and re-solve, until ‖ΔD‖∞ ≤ 1e-10 L (kept for the cross-check with the
        /// independent NumPy reference).
        FixedPoint = "fixed_point",
    }
}

/// What a corrector pass says of the iteration.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Convergence {
    /// The increment met the tolerance (or the round-off floor): stop, the step is done.
    Converged,
    /// Not yet: another pass may be taken.
    Continue,
    /// The increment is not finite: stop; the step's state check reports the divergence.
    Diverged,
}

/// The convergence test of one step's corrector passes (see the module docs): lengths
/// fixed at construction, the previous increment kept between passes.
#[derive(Debug, Clone, Copy)]
pub struct ConvergenceTest {
    corrector: Corrector,
    /// Pipe length L [m].
    length: f64,
    /// Element length l [m] (the rotation scale of the Newton norm).
    l: f64,
    prev: f64,
}

impl ConvergenceTest {
    /// A fresh test for one step of a pipe of length `length` meshed at element length `l`.
    #[inline(always)]
    pub fn new(corrector: Corrector, length: f64, l: f64) -> Self {
        ConvergenceTest {
            corrector,
            length,
            l,
            prev: f64::INFINITY,
        }
    }

    /// The status after a pass that moved the iterate from `old` to `new`; `local` is the
    /// step's local error estimate e (used by [`Corrector::Newton`] only).
    #[inline(always)]
    pub fn status(&mut self, new: &[f64], old: &[f64], local: f64) -> Convergence {
        let (delta, tol, floor) = match self.corrector {
            Corrector::FixedPoint => {
                let delta = new
                    .iter()
                    .zip(old)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                (delta, CORRECTOR_TOL * self.length, 0.0)
            }
            Corrector::Newton | Corrector::NewtonFull => {
                let l = self.l;
                let mut delta: f64 = 0.0;
                let mut size: f64 = 0.0;
                for (i, (x, y)) in new.iter().zip(old).enumerate() {
                    let s = if i % 3 == 2 { l } else { 1.0 };
                    delta = delta.max(((x - y) * s).abs());
                    size = size.max((x * s).abs());
                }
                let scale = size.max(1e-3 * self.length);
                if self.corrector == Corrector::Newton && self.prev.is_finite() {
                    // the iterate's remaining error: θ/(1 − θ) of the increment, θ the
                    // contraction of the last two increments (Hairer & Wanner IV.8)
                    let theta = delta / self.prev;
                    if theta < 1.0 && delta * theta / (1.0 - theta) <= NEWTON_LOCAL * local {
                        self.prev = delta;
                        return Convergence::Converged;
                    }
                }
                (delta, NEWTON_RTOL * scale, NEWTON_FLOOR * scale)
            }
        };
        if !delta.is_finite() {
            return Convergence::Diverged;
        }
        // converged, or (Newton) stalled at the round-off floor of a fine mesh, where
        // cond(K̂) grows like n⁴: the increment no longer halves and is below the floor
        let stalled = delta <= floor && delta > 0.5 * self.prev;
        self.prev = delta;
        if delta <= tol || stalled {
            Convergence::Converged
        } else {
            Convergence::Continue
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Iterates of a quadratically converging sequence toward x* = (0.1, 0.1, 0.1) (errors
    /// 1e-1, 1e-3, 1e-6, 1e-12): the step-accuracy Newton stops at the third increment, the
    /// first whose θ/(1 − θ)·δ is below 1 % of the local error; the full one goes on to
    /// 1e-9 of the state.
    #[test]
    fn step_accuracy_newton_stops_when_the_remaining_error_is_below_the_local_error() {
        let errs = [1e-3, 1e-6, 1e-12];
        let it = |e: f64| [0.1 + e, 0.1 + e, 0.1 + e];
        let local = 1e-5; // the step's truncation error: far above the 2nd iterate's error
        let mut step = ConvergenceTest::new(Corrector::Newton, 1.0, 0.1);
        let mut full = ConvergenceTest::new(Corrector::NewtonFull, 1.0, 0.1);
        let x0 = it(1e-1);
        let x1 = it(errs[0]);
        // the first increment alone (no contraction yet) never stops either
        assert_eq!(step.status(&x1, &x0, local), Convergence::Continue);
        assert_eq!(full.status(&x1, &x0, local), Convergence::Continue);
        let x2 = it(errs[1]);
        // θ ≈ 1e-2, θ/(1 − θ)·δ ≈ 1e-5 > 1e-7: not yet; then θ ≈ 1e-3, ≈ 1e-9 < 1e-7: stop
        assert_eq!(step.status(&x2, &x1, local), Convergence::Continue);
        assert_eq!(full.status(&x2, &x1, local), Convergence::Continue);
        let x3 = it(errs[2]);
        assert_eq!(step.status(&x3, &x2, local), Convergence::Converged);
        // the full corrector's increment 1e-6 is above 1e-9 of the state (0.1): go on
        assert_eq!(full.status(&x3, &x2, local), Convergence::Continue);
        let x4 = it(0.0);
        assert_eq!(full.status(&x4, &x3, local), Convergence::Converged);
        // with no local error to compare with, the step-accuracy test is the full one
        let mut strict = ConvergenceTest::new(Corrector::Newton, 1.0, 0.1);
        for (a, b) in [(&x1, &x0), (&x2, &x1), (&x3, &x2)] {
            assert_eq!(strict.status(a, b, 0.0), Convergence::Continue);
        }
    }
}
