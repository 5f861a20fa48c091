//! Run diagnostics, accumulated from the full-rate internal state (never from a decimated
//! record), so that a run can say when its numbers are not trustworthy: the strains and the
//! high-frequency filters at every step, the energy balance on one pair of consecutive
//! steps in each block of [`ENERGY_STRIDE`] steps after the first [`ENERGY_EXACT_STEPS`], at
//! a jittered place in the block (the balance's element pass costs about twice the rest of
//! the diagnostics together).
//!
//! ```text
//! axial strain        ε_j = (T_j D_j − d_rigid)_u2 − (…)_u1) / l          max over j, t
//! stretch ratio       max_t Σ_j |ε_j| l  /  max_t Σ_j l (1 − cos θ_j)
//!                     (the pipe's stretch against the shortening of its projection that an
//!                     inextensible pipe shows: the inextensible estimate of axial motion)
//! energy split        E_ax = Σ ½ EA ε_j² l,  E_b = Σ ½ d_defᵀ k_p d_def − E_ax,  E_k = ½ ḊᵀMḊ
//! axial energy ratio  max_t E_ax / max_t (E_b + E_k)
//! work–energy identity T_{k+1} − T_k = ½ Σ_j (ΔD_j)ᵀ(f_jᵏ + f_jᵏ⁺¹) + ½ Σ_j Δθ_j (g_jᵏ + g_jᵏ⁺¹)
//!                     T = ½ ḊᵀM(θ)Ḋ; f_j = T_jᵀ(f_l(θ_j) − k d_l − c v_l − m r a_g) the
//!                     element force the step assembles (elastic with (A7), fluid, damping,
//!                     springs, weight, base), the control moments and the end load on
//!                     their nodes; g_j = perp(v_l)ᵀ m v_l = ∂(½ v_lᵀ m v_l)/∂θ_j, the power
//!                     ½ ḊᵀṀḊ of the rotating mass matrix. The trapezoidal rule in ΔD is the
//!                     one of average-acceleration Newmark: for a linear model it closes to
//!                     round-off; otherwise each step leaves r_k, the integrator's error
//! energy residual     Σ_k |r_k| / (t · max_t E), E = T + Σ ½ d_defᵀ k_p d_def  [1/s]
//!                     (Σ_k |r_k| and max_t E from the sampled steps, each sampled r_k
//!                     standing for its block's steps, [`ENERGY_STRIDE`])
//!                     (per unit simulated time: it does not grow with the run on a limit
//!                     cycle, and falls at the scheme's order with Δt: 1st for the paper's
//!                     lagged scheme, 2nd or better with converged correctors). Benjamin's
//!                     outflow work −MU(ẇ_L² + U ẇ_L w′_L) + d/dt ½MU²∫w′² is the h → 0
//!                     limit of the fluid part of Σ vᵀf (tested); the extensible pipe's
//!                     ½MU²∫|r′|² is not split off: the identity keeps the fluid work whole
//! high-frequency      L_k = (D_k + 2D_{k−1} + D_{k−2})/4,  H_k = (D_k − 2D_{k−1} + D_{k−2})/4
//! share               Σ|H|² / Σ(|L|² + |H|²) (the two binomial filters cross over at a quarter
//!                     of the sampling rate), rotations scaled by l, over the whole run; and
//!                     Σ_{second half}|H|² over the same whole-run total
//! ```
//! A physical run of this model has E_ax ≪ E_b (the pipe is nearly inextensible: at
//! 22 m/s the ratio is about 1e-3) and almost no energy above a quarter of the sampling
//! rate (the flutter frequency is ~10 Hz against 250 Hz at Δt = 1 ms); it stretches by a
//! small fraction of the shortening that bending alone implies (the stretch ratio). The parasitic
//! axial oscillation near the Nyquist frequency that average-acceleration Newmark leaves
//! undamped shows in all three: the axial ratio, the high-frequency share and, once it
//! grows, the energy balance.

/// The chord strains of the current state ([`crate::step::Stepper::strains`]), which the
/// run evaluates at every step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Strains {
    /// Axial strain energy Σ ½ EA ε_j² l \[J\].
    pub axial: f64,
    /// Largest chord stretch |ε_j| = |(d_def)_u2 − (d_def)_u1| / l of any element.
    pub max_strain: f64,
    /// Mean chord stretch Σ_j |ε_j| l / L.
    pub mean_stretch: f64,
    /// Mean shortening of the chords' projection on the undeformed axis that an
    /// inextensible pipe would show, Σ_j l (1 − cos θ_j) / L.
    pub mean_shortening: f64,
}

/// The energy split of the current state with its chord strains (see
/// [`crate::step::Stepper::balance`]), which the run evaluates on the sampled pairs of
/// steps ([`Accumulator::energy_due`]).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EnergyParts {
    /// The chord strains, the axial strain energy among them.
    pub strains: Strains,
    /// Bending strain energy (the deformational strain energy less the axial part) \[J\].
    pub bending: f64,
    /// Kinetic energy ½ ḊᵀMḊ \[J\].
    pub kinetic: f64,
}

impl EnergyParts {
    /// E = T + Σ ½ d_defᵀ k_p d_def \[J\].
    pub fn total(&self) -> f64 {
        self.strains.axial + self.bending + self.kinetic
    }
}

use crate::numerics::lanes::P;

/// The diagnostics of a run (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Diagnostics {
    /// max over elements and steps of |ε| (chord stretch).
    pub max_axial_strain: f64,
    /// max_t of the mean stretch Σ|ε_j| l / L.
    pub max_mean_stretch: f64,
    /// max_t of the inextensible estimate Σ l(1 − cos θ_j) / L (see the module docs).
    pub max_inextensible_shortening: f64,
    /// max_t E_ax / max_t (E_b + E_k).
    pub axial_energy_ratio: f64,
    /// Σ_k |r_k| / (t · max_t E) \[1/s\]: the imbalance of the work–energy identity of the
    /// assembled forces (see the module docs) per unit simulated time, estimated from the
    /// sampled pairs of steps ([`ENERGY_STRIDE`]).
    pub energy_residual: f64,
    /// Share of the response energy above a quarter of the sampling rate, whole run.
    pub high_frequency_share: f64,
    /// The high-frequency energy of the second half of the run, as a share of the whole
    /// run's response energy (it grows when a parasitic mode grows; a decaying, controlled
    /// response leaves it small even where its own tail is numerical noise).
    pub high_frequency_share_late: f64,
    /// Σ_k |r_k| / Σ_k |W_k|: the imbalance of the work–energy identity as a share of the
    /// gross work that the assembled forces did over the steps (dimensionless), both sums
    /// over the sampled pairs of steps ([`ENERGY_STRIDE`]).
    pub energy_imbalance: f64,
}

/// The forces of the work–energy identity at one level, which the next level's pass
/// ([`crate::step::Stepper::balance`]) needs for the trapezoidal work of the step between
/// them. Empty at the start of a run.
#[derive(Debug, Clone, Default)]
pub struct Level {
    /// Each element's assembled force (no inertia) in global components, the end load on
    /// the tip element's second node.
    pub force: Vec<[f64; 6]>,
    /// Each element's ∂(½ v_lᵀ m v_l)/∂θ_j = perp(v_l)ᵀ m v_l.
    pub mass_rate: Vec<f64>,
    /// The chord angles θ_j.
    pub theta: Vec<f64>,
    /// The control moments.
    pub nodal: Vec<f64>,
    /// The displacements D.
    pub d: Vec<f64>,
    /// The displacements, chord angles and mass rates per element pair, where the pass
    /// runs two elements at a time ([`crate::step::pairs`]; `mass_rate`, `theta` then
    /// stay empty, and `force` has an entry for the idle lane of an odd count).
    pub pairs: Vec<PairLevel>,
    /// Scratch of that pass: D and Ḋ padded with the root's and an idle lane's zeros.
    pub pad: Vec<f64>,
}

/// One element pair's part of a [`Level`] (the pass two elements at a time,
/// [`crate::step::pairs`]): the displacements D_j (component i of elements j and j + 1 in
/// the two lanes of `d[i]`), the chord angles θ_j and the mass-rate terms g_j of both
/// elements (their forces stay in the level's per-element `force`).
#[derive(Debug, Clone, Copy, Default)]
pub struct PairLevel {
    /// D_j.
    pub d: [P; 6],
    /// θ_j.
    pub theta: P,
    /// g_j = perp(v_l)ᵀ m v_l.
    pub g: P,
}

/// The stride m of the energy balance's sampled steps. A run evaluates the energies and
/// the work ([`crate::step::Stepper::balance`]) at every one of its first
/// [`ENERGY_EXACT_STEPS`] steps and then around one step in each block of m steps, the step
/// into k = E + b m + 1 + o_b at a pseudo-random offset 0 ≤ o_b < m (the levels k − 1 and
/// k, [`Accumulator::energy_due`]), and so the identity's r_k on one step in m, which
/// stands for its block's m steps in the sums. Σ_k |r_k| and Σ_k |W_k| are estimated so
/// by jittered (stratified) sampling: each step of a block is equally likely, so no
/// periodic part of r_k can bias the estimate (every m-th step would be biased: the
/// paper's controlled run exchanges work at a 7–8-step period, and every 8th r_k misreads
/// its sum by half), and its scatter falls as the run holds more blocks (measured in
/// `tests::the_sampled_energy_balance_estimates_the_every_step_sums`). The strains and
/// the high-frequency filters run at every step.
pub const ENERGY_STRIDE: usize = 8;

/// The steps at the start of a run whose energy balance is evaluated at every step
/// (E in [`ENERGY_STRIDE`]): a run of up to that many steps (0.128 s at Δt = 1 ms) has
/// the exact sums, and a decaying response, whose Σ_k |r_k| its first steps dominate,
/// has them where they weigh most.
pub const ENERGY_EXACT_STEPS: usize = 128;

/// The step that closes block `b`'s sampled pair for the stride `m`,
/// b m + 1 + o_b with o_b from a fixed hash of b (splitmix64), 0 ≤ o_b < m: the same
/// schedule in every run; every step for m = 1.
#[inline]
fn pair_close(b: usize, m: usize) -> usize {
    let mut z = (b as u64).wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^= z >> 31;
    b * m + 1 + (z % m as u64) as usize
}

/// The running sums behind [`Diagnostics`].
#[derive(Debug, Clone)]
pub struct Accumulator {
    /// D_{k−1}, D_{k−2} with the rotations scaled by l.
    prev: Vec<f64>,
    prev2: Vec<f64>,
    k: usize,
    half: usize,
    /// The stride of the energy balance's sampled steps, the step that closes the next
    /// sampled pair, the step of the balance's last level and the number of steps that
    /// the sampled pairs so far stand for.
    stride: usize,
    close: usize,
    level_k: usize,
    covered: usize,
    e_max: f64,
    kinetic: f64,
    res_sum: f64,
    work_sum: f64,
    time: f64,
    ax_max: f64,
    bk_max: f64,
    eps_max: f64,
    stretch_max: f64,
    short_max: f64,
    hl: [f64; 2],
    hh: [f64; 2],
    scale_theta: f64,
}

impl Accumulator {
    /// Starts at t = 0 for a run of `n_steps` steps: the displacements `d` (global u, w, θ
    /// of nodes 1 … n) and their energy split `parts`; `l` is the element length (the
    /// rotations' scale). The energy balance is sampled with the stride
    /// [`ENERGY_STRIDE`] after the first [`ENERGY_EXACT_STEPS`].
    pub fn new(d: &[f64], parts: EnergyParts, n_steps: usize, l: f64) -> Self {
        // the displacements with the rotations scaled by l (see `update`)
        let d: Vec<f64> = d
            .iter()
            .enumerate()
            .map(|(i, &x)| if i % 3 == 2 { x * l } else { x })
            .collect();
        Accumulator {
            prev2: d.clone(),
            prev: d,
            k: 0,
            half: n_steps / 2,
            stride: ENERGY_STRIDE,
            close: 1,
            level_k: 0,
            covered: 0,
            e_max: parts.total(),
            kinetic: parts.kinetic,
            res_sum: 0.0,
            work_sum: 0.0,
            time: 0.0,
            ax_max: parts.strains.axial,
            bk_max: parts.bending + parts.kinetic,
            eps_max: parts.strains.max_strain,
            stretch_max: parts.strains.mean_stretch,
            short_max: parts.strains.mean_shortening,
            hl: [0.0; 2],
            hh: [0.0; 2],
            scale_theta: l,
        }
    }

    /// The same with one sampled step in each block of `stride` steps after the first
    /// [`ENERGY_EXACT_STEPS`] (1: the balance at every step, the exact sums).
    pub fn with_energy_stride(mut self, stride: usize) -> Self {
        self.stride = stride.max(1);
        self
    }

    /// Whether the run evaluates the energy balance ([`crate::step::Stepper::balance`],
    /// then [`Accumulator::energy`]) after step `k` ≥ 1: on the sampled pairs of steps
    /// ([`ENERGY_STRIDE`]; at every step for a stride of 1).
    #[inline]
    pub fn energy_due(&self, k: usize) -> bool {
        k + 1 == self.close || k == self.close
    }

    /// Adds the energy split `parts` of the state after the current step and the work of
    /// the assembled forces since the balance's last level, `work`
    /// ([`crate::step::Stepper::balance`]); it counts in the identity's sums where that
    /// level is the previous step's (a sampled pair). Called after [`Accumulator::update`]
    /// on the steps [`Accumulator::energy_due`] names.
    #[inline]
    pub fn energy(&mut self, parts: &EnergyParts, work: f64) {
        if self.k == self.close {
            let (e, m) = (ENERGY_EXACT_STEPS, self.stride);
            if self.level_k + 1 == self.k {
                // the steps this one stands for
                let n = if self.k <= e { 1 } else { m };
                let w = n as f64;
                self.res_sum += w * (parts.kinetic - self.kinetic - work).abs();
                self.work_sum += w * work.abs();
                self.covered += n;
            }
            // the next block's, b = ⌈(k − E)/m⌉ (its first level may be this one)
            self.close = match self.k.checked_sub(e) {
                None => self.k + 1,
                Some(i) => e + pair_close(i.div_ceil(m), m),
            };
        }
        self.level_k = self.k;
        self.kinetic = parts.kinetic;
        self.e_max = self.e_max.max(parts.total());
        self.bk_max = self.bk_max.max(parts.bending + parts.kinetic);
    }

    /// Adds the state after a step of `dt`: the displacements `d` and their chord strains
    /// `strains` ([`crate::step::Stepper::strains`]).
    pub fn update(&mut self, d: &[f64], strains: &Strains, dt: f64) {
        self.k += 1;
        self.time += dt;
        self.ax_max = self.ax_max.max(strains.axial);
        self.eps_max = self.eps_max.max(strains.max_strain);
        self.stretch_max = self.stretch_max.max(strains.mean_stretch);
        self.short_max = self.short_max.max(strains.mean_shortening);
        // the filters on the scaled displacements (rotations by l), each scaled once: the
        // history keeps them. The factor ¼ of L and H is left out: it is exact (a power of
        // two), so Σ|L|², Σ|H|² are 16 times the filters' sums to the bit, and the shares
        // are ratios of them.
        let scale = self.scale_theta;
        if self.k >= 2 {
            // two nodes (three pairs of DOFs) at a time, each lane summing every other DOF
            let (mut l2p, mut h2p) = (P::zero(), P::zero());
            let (s0, s1, s2) = (P::splat(1.0), P::new(scale, 1.0), P::new(1.0, scale));
            let two = P::splat(2.0);
            let mut add = |x: P, y: &mut [f64], z: &mut [f64], s: P| {
                let (y, z): (&mut [f64; 2], &mut [f64; 2]) =
                    (y.try_into().unwrap(), z.try_into().unwrap());
                let a = x * s;
                let (b, c) = (P::get(y), P::get(z));
                let lo = a + two * b + c;
                let hi = a - two * b + c;
                l2p = l2p + lo * lo;
                h2p = h2p + hi * hi;
                // the history moves on: D_{k−1} → D_{k−2}, D_k → D_{k−1}
                b.put(z);
                a.put(y);
            };
            let n6 = d.len() / 6 * 6;
            let (y, yt) = self.prev.split_at_mut(n6);
            let (z, zt) = self.prev2.split_at_mut(n6);
            for ((x, y), z) in d[..n6]
                .chunks_exact(6)
                .zip(y.chunks_exact_mut(6))
                .zip(z.chunks_exact_mut(6))
            {
                let (y0, y1) = y.split_at_mut(2);
                let (y1, y2) = y1.split_at_mut(2);
                let (z0, z1) = z.split_at_mut(2);
                let (z1, z2) = z1.split_at_mut(2);
                add(P::new(x[0], x[1]), y0, z0, s0);
                add(P::new(x[2], x[3]), y1, z1, s1);
                add(P::new(x[4], x[5]), y2, z2, s2);
            }
            let (mut l2, mut h2) = (l2p.lo() + l2p.hi(), h2p.lo() + h2p.hi());
            // an odd last node
            for ((x, y), z) in d[n6..]
                .chunks_exact(3)
                .zip(yt.chunks_exact_mut(3))
                .zip(zt.chunks_exact_mut(3))
            {
                let a = [x[0], x[1], x[2] * scale];
                for i in 0..3 {
                    let (b, c) = (y[i], z[i]);
                    let lo = a[i] + 2.0 * b + c;
                    let hi = a[i] - 2.0 * b + c;
                    l2 += lo * lo;
                    h2 += hi * hi;
                    z[i] = b;
                    y[i] = a[i];
                }
            }
            let late = usize::from(self.k > self.half);
            self.hl[late] += l2;
            self.hh[late] += h2;
        } else {
            std::mem::swap(&mut self.prev2, &mut self.prev);
            for (y, x) in self.prev.chunks_exact_mut(3).zip(d.chunks_exact(3)) {
                y.copy_from_slice(&[x[0], x[1], x[2] * scale]);
            }
        }
    }

    /// The diagnostics so far.
    pub fn finish(&self) -> Diagnostics {
        let share = |h: f64, l: f64| if h + l > 0.0 { h / (h + l) } else { 0.0 };
        Diagnostics {
            max_axial_strain: self.eps_max,
            max_mean_stretch: self.stretch_max,
            max_inextensible_shortening: self.short_max,
            axial_energy_ratio: if self.bk_max > 0.0 {
                self.ax_max / self.bk_max
            } else {
                0.0
            },
            // Σ_k |r_k| over the run, estimated from the sampled pairs
            energy_residual: if self.e_max > 0.0 && self.time > 0.0 && self.covered > 0 {
                self.res_sum * (self.k as f64 / self.covered as f64) / (self.e_max * self.time)
            } else {
                0.0
            },
            high_frequency_share: share(self.hh[0] + self.hh[1], self.hl[0] + self.hl[1]),
            high_frequency_share_late: share(self.hh[1], self.hl[0] + self.hl[1] + self.hh[0]),
            energy_imbalance: if self.work_sum > 0.0 {
                self.res_sum / self.work_sum
            } else {
                0.0
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{Accumulator, EnergyParts, Level, Strains};

    /// The high-frequency shares of [`Accumulator`] are those of the binomial filters
    /// L = (D_k + 2D_{k−1} + D_{k−2})/4, H = (D_k − 2D_{k−1} + D_{k−2})/4 as written, to
    /// round-off (the filters run two nodes at a time, and sum in another order), on odd and
    /// even node counts; and a
    /// sampled sinusoid of ω Δt = π/4 gives the filters' gain ratio
    /// sin⁴(ω/2) / (sin⁴(ω/2) + cos⁴(ω/2)) (on D_k = cos ωk, L_k = cos²(ω/2) cos ω(k−1)
    /// and H_k = −sin²(ω/2) cos ω(k−1)).
    #[test]
    fn high_frequency_share_is_that_of_the_binomial_filters() {
        let l = 0.07;
        for nodes in [1, 2, 3, 4, 5] {
            let n = 3 * nodes;
            let d = |k: usize| -> Vec<f64> {
                (0..n)
                    .map(|i| {
                        (0.37 * k as f64 + 1.3 * i as f64).sin() * 1e-3 * (1.0 + (i % 3) as f64)
                    })
                    .collect()
            };
            let steps = 41;
            let mut acc = Accumulator::new(&d(0), EnergyParts::default(), steps, l);
            let (mut lo, mut hi) = ([0.0; 2], [0.0; 2]);
            for k in 1..=steps {
                acc.update(&d(k), &Strains::default(), 1e-3);
                if k >= 2 {
                    let (x, y, z) = (d(k), d(k - 1), d(k - 2));
                    let (mut l2, mut h2) = (0.0, 0.0);
                    for i in 0..n {
                        let s = if i % 3 == 2 { l } else { 1.0 };
                        let (a, b, c) = (x[i] * s, y[i] * s, z[i] * s);
                        let (fl, fh) = (0.25 * (a + 2.0 * b + c), 0.25 * (a - 2.0 * b + c));
                        l2 += fl * fl;
                        h2 += fh * fh;
                    }
                    let late = usize::from(k > steps / 2);
                    lo[late] += l2;
                    hi[late] += h2;
                }
            }
            let out = acc.finish();
            let (h, t) = (hi[0] + hi[1], lo[0] + lo[1]);
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-14 * b.abs();
            let share = out.high_frequency_share;
            assert!(close(share, h / (h + t)), "{nodes} nodes: {share}");
            let rest = lo[0] + lo[1] + hi[0];
            let late = out.high_frequency_share_late;
            assert!(close(late, hi[1] / (hi[1] + rest)), "{nodes} nodes: {late}");
        }
        // one DOF: D_k = cos(ω k)
        let w = std::f64::consts::FRAC_PI_4;
        let steps = 8 * 200 + 2;
        let node = |k: usize| [(w * k as f64).cos(), 0.0, 0.0];
        let mut acc = Accumulator::new(&node(0), EnergyParts::default(), steps, l);
        for k in 1..=steps {
            acc.update(&node(k), &Strains::default(), 1e-3);
        }
        let (s4, c4) = ((w / 2.0).sin().powi(4), (w / 2.0).cos().powi(4));
        let share = acc.finish().high_frequency_share;
        assert!((share / (s4 / (s4 + c4)) - 1.0).abs() < 1e-9, "{share}");
    }
    use crate::model::params::Pipe;
    use crate::spec::{Simulation, Start};
    use crate::step::Stepper;
    use crate::Formulation;

    /// The sampled pairs of [`super::ENERGY_STRIDE`]: one closing step in each block of m
    /// steps, each of the block's m steps equally often over many blocks (jittered
    /// sampling: no step phase is left out, so no periodic part of r_k biases the sums),
    /// the same schedule in every run, every step for m = 1.
    #[test]
    fn the_sampled_pairs_take_one_step_per_block_at_each_phase_equally_often() {
        use super::{pair_close, ENERGY_STRIDE};
        for m in [ENERGY_STRIDE, 3, 11] {
            let blocks = 4000;
            let mut count = vec![0usize; m];
            for b in 0..blocks {
                let c = pair_close(b, m);
                assert!((b * m + 1..=b * m + m).contains(&c), "block {b}: {c}");
                count[c - b * m - 1] += 1;
            }
            // binomial scatter of blocks/m counts: 5 σ
            let (mean, sd) = (blocks as f64 / m as f64, (blocks as f64 / m as f64).sqrt());
            for n in &count {
                assert!((*n as f64 - mean).abs() < 5.0 * sd, "m = {m}: {count:?}");
            }
        }
        // driven as the run drives it: the steps it evaluates, and the steps its pairs
        // stand for
        let e = super::ENERGY_EXACT_STEPS;
        let n = e + 50 * ENERGY_STRIDE;
        let run = |m: usize| {
            let mut a =
                Accumulator::new(&[0.0; 3], EnergyParts::default(), n, 0.1).with_energy_stride(m);
            let mut due = Vec::new();
            for k in 1..=n {
                a.update(&[0.0; 3], &Strains::default(), 1e-3);
                if a.energy_due(k) {
                    due.push(k);
                    a.energy(&EnergyParts::default(), 0.0);
                }
            }
            (due, a.covered)
        };
        assert_eq!(run(1), ((1..=n).collect(), n));
        let (due, covered) = run(ENERGY_STRIDE);
        assert_eq!(covered, n);
        assert!((1..=e).all(|k| due.contains(&k)), "{due:?}");
        for b in 0..50 {
            let c = e + pair_close(b, ENERGY_STRIDE);
            assert!(due.contains(&c) && due.contains(&(c - 1)), "{due:?}");
        }
        assert!(due.len() <= e + 2 * 50);
    }

    /// The run's energy residual and imbalance, estimated from the sampled pairs
    /// ([`super::ENERGY_STRIDE`]), against the every-step sums Σ_k |r_k| / (t max_t E) and
    /// Σ_k |r_k| / Σ_k |W_k| formed here from [`Stepper::balance`] at every step, on the
    /// paper's runs (Δt = 1 ms, 0.05 m static start): the free limit cycle at 22 m/s, 1
    /// and 3 s, the controlled run of Fig. 4 (law (21) at x/L = 0.5, Q*/W = 6), whose
    /// imbalance its first few hundred steps dominate and which has a 7–8-step exchange
    /// that every 8th step would alias, and the decaying free response at 18 m/s. Within
    /// 5 %.
    #[test]
    fn the_sampled_energy_balance_estimates_the_every_step_sums() {
        use crate::spec::Control;
        for (v, controlled, n) in [
            (22.0, false, 1000),
            (22.0, false, 3000),
            (22.0, true, 1000),
            (18.0, false, 1000),
        ] {
            let mut sim = Simulation::paper(Pipe::lin_tsai_1997(), v, n);
            sim.start = Start::StaticTip(0.05);
            if controlled {
                sim.control = Some(Control::instantaneous(vec![0.5], 6.0, 1.0));
            }
            let sampled = sim.run().unwrap().diagnostics;
            let mut s = Stepper::new(&sim).unwrap();
            let mut level = Level::default();
            let (e0, _) = s.balance(0.0, &mut level);
            let (mut kin, mut e_max, mut res, mut work) = (e0.kinetic, e0.total(), 0.0, 0.0);
            for _ in 0..n {
                s.step(0.0).unwrap();
                let (e, w) = s.balance(0.0, &mut level);
                res += (e.kinetic - kin - w).abs();
                work += w.abs();
                kin = e.kinetic;
                e_max = e_max.max(e.total());
            }
            let residual = res / (e_max * n as f64 * sim.dt);
            let (a, b) = (sampled.energy_residual, sampled.energy_imbalance);
            let what = format!("{v} m/s, controlled {controlled}, {n} steps");
            assert!(
                (a / residual - 1.0).abs() < 0.05,
                "{what}: {a} for {residual}"
            );
            assert!(
                (b / (res / work) - 1.0).abs() < 0.05,
                "{what}: {b} for {}",
                res / work
            );
        }
    }

    /// The power of the fluid forces that the stepper assembles, Σ_j v_jᵀ(f_j(U) − f_j(0))
    /// (the element forces of [`Stepper::balance`] at flow speed U less those at rest),
    /// against Benjamin's result for a cantilever conveying fluid (linear case):
    /// P = −MU(ẇ_L² + U ẇ_L w′_L) + MU² ∫ ẇ′ w′ dx (the last term is d/dt ½ MU² ∫ w′²).
    /// On w = a (x/L)², ẇ = b (x/L)³, which Hermite cubics hold exactly, the two agree at
    /// every mesh; on w = a (1 − cos κx), ẇ = b (1 − cos 2κx) the discrete outflow work
    /// tends to Benjamin's as h → 0, as h⁴ (small a, b: the co-rotational terms are of higher
    /// order).
    #[test]
    fn discrete_fluid_power_tends_to_benjamins_outflow_work() {
        let pipe0 = Pipe::lin_tsai_1997();
        let (len, u, mu_f) = (pipe0.length, 15.0, pipe0.mu_f());
        let benjamin = |wl: f64, vl: f64, cross: f64| {
            -mu_f * u * (vl * vl + u * vl * wl) + mu_f * u * u * cross
        };
        let (a, b) = (1e-6 * len, 1e-5);
        let kappa = 1.3 * std::f64::consts::FRAC_PI_2 / len;
        // (w, w′, ẇ, ẇ′) at x, and Benjamin's P of the field
        type Field = fn(f64, f64, f64, f64, f64) -> [f64; 4];
        let cubic: Field = |x, len, a, b, _k| {
            let xi = x / len;
            [
                a * xi * xi,
                2.0 * a * xi / len,
                b * xi * xi * xi,
                3.0 * b * xi * xi / len,
            ]
        };
        let trig: Field = |x, _len, a, b, k| {
            [
                a * (1.0 - (k * x).cos()),
                a * k * (k * x).sin(),
                b * (1.0 - (2.0 * k * x).cos()),
                2.0 * b * k * (2.0 * k * x).sin(),
            ]
        };
        let exact_cubic = benjamin(2.0 * a / len, b, 1.5 * a * b / len);
        let kl = kappa * len;
        let exact_trig = benjamin(
            a * kappa * kl.sin(),
            b * (1.0 - (2.0 * kl).cos()),
            a * b * kappa * (kl.sin() - (3.0 * kl).sin() / 3.0),
        );
        for formulation in [Formulation::Paper, Formulation::Consistent] {
            let mut errs = Vec::new();
            for n in [5, 10, 20, 40] {
                let mut pipe = pipe0.clone();
                pipe.n_elements = n;
                let mut row = Vec::new();
                for (field, exact) in [(cubic, exact_cubic), (trig, exact_trig)] {
                    let mut d = vec![0.0; 3 * n];
                    let mut v = vec![0.0; 3 * n];
                    for i in 1..=n {
                        let [w, w1, wd, wd1] = field(len * i as f64 / n as f64, len, a, b, kappa);
                        (d[3 * i - 2], d[3 * i - 1]) = (w, w1);
                        (v[3 * i - 2], v[3 * i - 1]) = (wd, wd1);
                    }
                    let force = |speed: f64| {
                        let mut sim = Simulation::paper(pipe.clone(), speed, 1);
                        sim.formulation = formulation;
                        sim.start = Start::Displacement(d.clone());
                        let mut s = Stepper::new(&sim).unwrap();
                        let mut snap = s.snapshot();
                        snap.floats[2 + 3 * n..2 + 6 * n].copy_from_slice(&v);
                        s.restore(&snap).unwrap();
                        let mut level = Level::default();
                        s.balance(0.0, &mut level);
                        level.force
                    };
                    let (fu, f0) = (force(u), force(0.0));
                    let mut p = 0.0;
                    for j in 0..n {
                        let vj = crate::model::assembly::Model::gather_dofs(&v, j);
                        for k in 0..6 {
                            p += vj[k] * (fu[j][k] - f0[j][k]);
                        }
                    }
                    row.push((p / exact - 1.0).abs());
                }
                errs.push(row);
            }
            assert!(
                errs.iter().all(|r| r[0] < 1e-9),
                "{formulation:?}: {errs:?}"
            );
            assert!(errs[3][1] < 1e-4, "{formulation:?}: {errs:?}");
            assert!(
                errs.windows(2).all(|w| w[1][1] < w[0][1] / 8.0),
                "{formulation:?}: {errs:?}"
            );
        }
    }
}
