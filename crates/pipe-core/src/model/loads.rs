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
//! In the non-linear model (statics, the time step) the end load is a nodal force on
//! the tip ([`tip_force`]): the co-rotated elements carry its axial part, and the
//! follower's direction turns with the tip node's rotation θ_L (not the last chord).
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

/// The axial force of the straight pipe over element j, T(ξ) = t₀ + t₁ ξ \[N\] (tension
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

/// The end load on the non-linear model: a force on the tip node's (u, w) (global), at
/// the tip node's rotation θ_L, with its derivative in θ_L (module docs):
/// ```text
/// dead:      F = (−P, 0),                    ∂F/∂θ_L = 0
/// follower:  F = −P (cos θ_L, sin θ_L),      ∂F/∂θ_L = P (sin θ_L, −cos θ_L)
/// ```
/// Its power is F · (u̇_L, ẇ_L). `None` without end load.
#[inline]
pub fn tip_force(section: &Section, theta_l: f64) -> Option<([f64; 2], [f64; 2])> {
    let p = section.extras.end_load;
    if p == 0.0 {
        return None;
    }
    Some(match section.extras.end_load_kind {
        EndLoadKind::Dead => ([-p, 0.0], [0.0, 0.0]),
        EndLoadKind::Follower => {
            let (s, c) = theta_l.sin_cos();
            ([-p * c, -p * s], [p * s, -p * c])
        }
    })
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

    /// The paper's pipe at rest, under a follower end load p.
    fn follower_pipe(p: f64, n_elements: usize) -> crate::model::params::Pipe {
        let mut pipe = crate::model::params::Pipe::lin_tsai_1997();
        pipe.n_elements = n_elements;
        pipe.end_load = p * pipe.ei() / (pipe.length * pipe.length);
        pipe.end_load_kind = EndLoadKind::Follower;
        pipe
    }

    /// The tip w of a run from `d0` at rest, Newmark average acceleration with Newton
    /// (4 iterations), `steps_per_period` steps per period of the mode λ.
    fn run_tip(
        pipe: &crate::model::params::Pipe,
        d0: Vec<f64>,
        lam: faer::c64,
        steps_per_period: usize,
        n_steps: usize,
    ) -> (f64, Vec<f64>) {
        use crate::numerics::corrector::Corrector;
        use crate::spec::{Simulation, Start};
        let dt = std::f64::consts::TAU / lam.im / steps_per_period as f64;
        let mut sim = Simulation::paper(pipe.clone(), 0.0, n_steps);
        sim.dt = dt;
        sim.iterations = 4;
        sim.corrector = Corrector::Newton;
        sim.start = Start::Displacement(d0);
        let mut s = crate::step::Stepper::new(&sim).unwrap();
        let tip = 3 * pipe.n_elements - 2;
        let mut w = vec![s.displacement()[tip]];
        for _ in 0..n_steps {
            s.step(0.0).unwrap();
            w.push(s.displacement()[tip]);
        }
        (dt, w)
    }

    /// The least stable bending mode of the linear model (the slowest where none grows): λ
    /// and its real displacement
    /// shape scaled to tip w = `tip_w`.
    fn least_stable(pipe: &crate::model::params::Pipe, tip_w: f64) -> (faer::c64, Vec<f64>) {
        let m = crate::linear::modes(&pipe.section(0.0)).unwrap();
        // the fastest-growing mode, or the slowest one where all are neutral
        let bending = || (0..m.lambda.len()).filter(|&i| !m.is_axial[i]);
        let fastest = bending()
            .max_by(|&a, &b| m.lambda[a].re.total_cmp(&m.lambda[b].re))
            .unwrap();
        let k = if m.lambda[fastest].re > 1e-9 * m.lambda[fastest].norm() {
            fastest
        } else {
            bending()
                .min_by(|&a, &b| m.lambda[a].im.total_cmp(&m.lambda[b].im))
                .unwrap()
        };
        let phi = &m.shapes[k];
        let tip = 3 * pipe.n_elements - 2;
        // a phase that makes the tip w real, then the real part
        let rot = phi[tip].conj() / phi[tip].norm();
        let d = phi
            .iter()
            .map(|z| (z * rot).re * tip_w / phi[tip].norm())
            .collect();
        (m.lambda[k], d)
    }

    /// Peaks of |w| with their times.
    fn peaks(dt: f64, w: &[f64]) -> Vec<(f64, f64)> {
        (1..w.len() - 1)
            .filter(|&i| w[i].abs() >= w[i - 1].abs() && w[i].abs() > w[i + 1].abs())
            .map(|i| (i as f64 * dt, w[i].abs()))
            .collect()
    }

    #[test]
    fn below_becks_load_a_disturbed_pipe_stays_bounded() {
        let pipe = follower_pipe(15.0, 20);
        let a0 = 1e-4 * pipe.length;
        let (lam, d0) = least_stable(&pipe, a0);
        assert!(
            lam.re.abs() < 1e-9 * lam.norm(),
            "neutral below Beck's load: {lam}"
        );
        let (dt, w) = run_tip(&pipe, d0, lam, 200, 10 * 200);
        for (t, a) in peaks(dt, &w) {
            assert!(
                (a / a0 - 1.0).abs() < 1e-2,
                "t = {t}: amplitude {a} against {a0}"
            );
        }
    }

    #[test]
    fn above_becks_load_the_amplitude_grows_at_the_linear_rate() {
        // (40 elements: the co-rotated elements carry the end load's axial force through
        // their chords, whose geometric stiffness converges to the consistent one of the
        // linear model as the mesh is refined)
        let pipe = follower_pipe(22.0, 40);
        let (lam, d0) = least_stable(&pipe, 1e-8 * pipe.length);
        assert!(lam.re > 0.0 && lam.im > 0.0, "flutter: {lam}");
        let periods = (10.0 * lam.im / (std::f64::consts::TAU * lam.re)).ceil() as usize;
        let (dt, w) = run_tip(&pipe, d0, lam, 400, periods * 400);
        // ln|w| against t over the second half (the decaying partner gone), least squares
        let late: Vec<(f64, f64)> = peaks(dt, &w)
            .into_iter()
            .filter(|&(t, _)| t * lam.re > 5.0)
            .map(|(t, a)| (t, a.ln()))
            .collect();
        let n = late.len() as f64;
        let (mt, my) = (
            late.iter().map(|p| p.0).sum::<f64>() / n,
            late.iter().map(|p| p.1).sum::<f64>() / n,
        );
        let slope = late.iter().map(|p| (p.0 - mt) * (p.1 - my)).sum::<f64>()
            / late.iter().map(|p| (p.0 - mt).powi(2)).sum::<f64>();
        assert!(
            w.last().unwrap().abs() < 1e-3 * pipe.length,
            "small amplitude"
        );
        assert!(
            (slope / lam.re - 1.0).abs() < 2e-2,
            "{slope} against {}",
            lam.re
        );
    }

    #[test]
    fn the_end_loads_work_closes_the_energy_balance() {
        // T(t) − T(0) = the work of the assembled forces (trapezoidal), the end load's
        // F · (u̇_L, ẇ_L) among them, for a dead and a follower load (the follower's work is
        // not a potential's)
        use crate::numerics::corrector::Corrector;
        use crate::spec::{Simulation, Start};
        for kind in [EndLoadKind::Dead, EndLoadKind::Follower] {
            let mut pipe = follower_pipe(if kind == EndLoadKind::Dead { 1.5 } else { 15.0 }, 20);
            pipe.end_load_kind = kind;
            let (lam, d0) = least_stable(&pipe, 1e-3 * pipe.length);
            let dt = std::f64::consts::TAU / lam.im / 400.0;
            let mut sim = Simulation::paper(pipe.clone(), 0.0, 800);
            sim.dt = dt;
            sim.iterations = 8;
            sim.corrector = Corrector::Newton;
            sim.start = Start::Displacement(d0);
            let mut s = crate::step::Stepper::new(&sim).unwrap();
            let mut level = crate::diagnostics::Level::default();
            let (e0, _) = s.balance(0.0, &mut level);
            let (k0, mut e_max) = (e0.kinetic, e0.total());
            let (mut work, mut p_max) = (0.0, 0.0f64);
            for _ in 0..800 {
                s.step(0.0).unwrap();
                let (e, w) = s.balance(0.0, &mut level);
                work += w;
                e_max = e_max.max(e.total());
                // the end load's own power F · (u̇_L, ẇ_L)
                let (d, v) = (s.displacement(), s.velocity());
                let tip = d.len() - 3;
                let (f, _) = tip_force(&s.model().section, d[tip + 2]).unwrap();
                p_max = p_max.max((f[0] * v[tip] + f[1] * v[tip + 1]).abs());
                let residual = e.kinetic - k0 - work;
                assert!(
                    residual.abs() < 1e-3 * e_max,
                    "{kind:?}: {residual} of {e_max}"
                );
            }
            assert!(p_max * dt * 400.0 > 1e-2 * e_max, "the load does work");
        }
    }
}
