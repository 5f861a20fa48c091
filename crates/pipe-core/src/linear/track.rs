//! The tracked set of slowest bending eigenvalues along the scan speed s, at O(n) per
//! point: the band spectrum that the stability search of [`crate::linear`] scans instead of
//! every dense eigenvalue.
//!
//! # Which eigenvalues
//!
//! The pencil P(λ; s) = λ²M + λ(C₀ + sC₁) + K₀ + s²K₂ ([`crate::linear::pencil`]) loses
//! stability in a slow mode. A bending mode of wavenumber k has ω² ≈ (EI k⁴ − μf v² k²)/m:
//! the flow (centrifugal and Coriolis terms) changes it at order one only where
//! μf v² k² is comparable to EI k⁴, i.e. for ω ≲ μf v²/√(EI m); a faster mode is a
//! bending mode slightly perturbed by the flow (and damped by the free-end outflow), and
//! the continuum cantilever loses stability in its first few modes (Gregory & Païdoussis
//! 1966: the second to fourth up to u ≈ 20, at frequencies ω ≈ 10–80 ≪ u²). The tracked
//! set therefore holds every eigenvalue below the *bound*
//! ```text
//! B = max( FLOW_BOUND · μf v_max² / √(EI m),  |λ_{MIN_MODES}(0)| )
//! ```
//! (FLOW_BOUND = 2, twice the crossover; dimensionless B = 2 u_max², at least the fourth
//! mode at rest), plus a buffer of [`BUFFER`] eigenvalues above it: k = (number below
//! B) + BUFFER, from a first estimate of the continuum frequencies, checked and enlarged
//! by the refreshes below. k grows as √B ∝ v_max (11 modes for u_max = 20).
//!
//! # Continuation and refresh
//!
//! Each point starts from the nearest of the last [`CACHE`] solved points (by |Δs|), with a
//! secant predictor of each λ from the next nearest point of the same refresh: every
//! tracked eigenpair (λ, x) is refined by Newton at the new speed
//! ([`crate::linear::arnoldi::newton`], one band factorisation per step). The continued
//! set is accepted only if every pair converged, the results are distinct (no two pairs
//! on one eigenvalue, conjugates folded to Im λ ≥ 0), each moved by less than half its
//! distance to the nearest other tracked eigenvalue (no hop to a neighbour), none became
//! real from complex (a pair that splits on the real axis leaves one half untracked), and
//! since the last *refresh* (a full shift-invert Arnoldi solve of the k nearest the
//! origin, [`crate::linear::arnoldi::slowest`]) no pair moved by more than half the
//! buffer's gap, (|λ_k| − B)/2, and the speed moved by at most `max_gap` (the driver's
//! choice: 500 resolutions of the scan). Otherwise the point is refreshed.
//!
//! A failed check is first answered by halving the step: the pairs are continued to the
//! midpoint and from there to s, at most [`SUBSTEP_DEPTH`] halvings (a step that passes
//! two eigenvalues close together, or where the secant predictor is poor, needs a shorter
//! step; k Newton corrections are far cheaper than a refresh). Each substep passes the
//! same checks; only when the shortest fails is the point refreshed. (Measured on the
//! paper's pipe at 100 elements, 0–100 m/s: 30 refreshes instead of 57.)
//!
//! A branch entering the set from above the bound must cross the buffer (|λ| from
//! |λ_k| down to B), and the buffer's modes move like it: before any tracked one has
//! moved by half the gap there is a refresh, which sees the entering branch. Why they
//! move alike: above B a mode is a bending mode of wavenumber κ perturbed by the flow,
//! ω² ≈ (EI κ⁴ − μf v² κ²)/m, so ω ≈ κ²√(EI/m) − μf v²/(2√(EI m)): the shift
//! μf v²/(2√(EI m)) = B/2 (at the top speed) does not depend on the mode's order, and the
//! Coriolis damping of such a mode is likewise of order μf v/m whatever κ. An untracked
//! mode therefore moves by about what the buffer's top modes move, and it cannot reach B
//! (a gap |λ_k| − B away) while they move by less than half the gap. How often this
//! refreshes follows: about (B/2)/(gap/2) times per segment from the drift (a few), plus
//! the backstop every 500 resolutions of the scan, plus the points where a check fails
//! even after the halvings (near exceptional points, where a complex pair splits on the
//! real axis). On the paper's pipe at 100 elements, 0–100 m/s: 30 refreshes for about
//! 500 scan points. At every
//! refresh the k nearest must keep at least BUFFER of them above 1.25 B (sorted by |λ|);
//! when they do not, the set is too small: the tracker asks for a larger k and the
//! search restarts with it ([`Tracker::take_enlarge`]).
//!
//! The search engine expects a real matrix's spectrum (both halves of each conjugate
//! pair, a constant count): each slot gives λ and λ̄ (a real eigenvalue twice).

use crate::error::{Error, Result};
use crate::linear::arnoldi::{newton, slowest, Cost, Eigenpair};
use crate::linear::band::ComplexBandLu;
use crate::linear::pencil::{BandPencil, Quadratic};
use crate::model::params::Section;
use faer::c64;

/// Multiple of μf v_max²/√(EI m) below which every eigenvalue is tracked.
pub const FLOW_BOUND: f64 = 1.0;
/// The bound covers at least this many modes at rest.
pub const MIN_MODES: usize = 4;
/// Eigenvalues tracked above the bound.
pub const BUFFER: usize = 2;
/// Solved points kept as starts of the continuation.
pub const CACHE: usize = 8;
/// Most halvings of a continuation step before a failed check refreshes the set.
pub const SUBSTEP_DEPTH: usize = 3;
/// The enlarge rule keeps the buffer above this multiple of the bound.
const BUFFER_MARGIN: f64 = 1.25;
/// Relative distance below which two tracked eigenvalues are one.
const SAME: f64 = 1e-8;
/// |Im λ| ≤ REAL · |λ|: a real eigenvalue (a slot that carries one half only).
const REAL: f64 = 1e-10;

struct Solved {
    s: f64,
    pairs: Vec<Eigenpair>,
    /// The refresh this point continues: its speed and eigenvalues (slot by slot).
    anchor_s: f64,
    anchor: Vec<c64>,
    gap: f64,
}

/// The tracked set along s (module docs).
pub struct Tracker {
    pencil: BandPencil,
    k: usize,
    bound: f64,
    floor: f64,
    max_gap: f64,
    cache: Vec<Solved>,
    lu: ComplexBandLu,
    enlarge: bool,
    /// Full shift-invert solves (refreshes) spent.
    pub refreshes: usize,
    /// Band factorisations spent by the continuation's Newton steps.
    pub factorisations: usize,
}

fn fold(z: c64) -> c64 {
    if z.im < 0.0 {
        z.conj()
    } else {
        z
    }
}

fn is_real(z: c64) -> bool {
    z.im.abs() <= REAL * z.norm()
}

impl Tracker {
    /// The tracker of the straight pipe `base` with flow μf v = `mu_f_v` s, μf v² =
    /// `mu_f_v2` s², for a search over s in [0, `limit`]; a refresh at least every
    /// `max_gap` in s. The first k is an estimate; the first refresh checks it.
    pub fn new(base: &Section, mu_f_v: f64, mu_f_v2: f64, limit: f64, max_gap: f64) -> Self {
        let pencil = BandPencil::new(base, mu_f_v, mu_f_v2);
        let n = pencil.n();
        let scale = (base.ei / base.mass).sqrt() / (base.length * base.length);
        let flow = FLOW_BOUND * mu_f_v2 * limit * limit / (base.ei * base.mass).sqrt();
        let floor = {
            let b = std::f64::consts::PI * (MIN_MODES as f64 - 0.5);
            b * b * scale
        };
        let bound = if flow.is_finite() {
            flow.max(floor)
        } else {
            floor
        };
        // continuum cantilever: ω_j ≈ (π (j − 1/2))² √(EI/m)/L²
        let below = ((BUFFER_MARGIN * bound / scale).sqrt() / std::f64::consts::PI + 0.5).ceil();
        let k = if below.is_finite() {
            (below as usize + BUFFER).min(n)
        } else {
            n
        };
        Tracker {
            pencil,
            k: k.max(1),
            bound,
            floor,
            max_gap,
            cache: Vec::new(),
            lu: ComplexBandLu::new(n),
            enlarge: false,
            refreshes: 0,
            factorisations: 0,
        }
    }

    /// Eigenvalues tracked (slots; each gives λ and λ̄).
    pub fn k(&self) -> usize {
        self.k
    }

    /// Whether the flow term, not the modes at rest, sets the bound.
    pub fn flow_sets_bound(&self) -> bool {
        self.bound > self.floor
    }

    /// The bound B [1/s in scan units] (module docs).
    pub fn bound(&self) -> f64 {
        self.bound
    }

    /// Sizes the set before a search: refreshes at s = 0 and s = `limit` until both keep
    /// the buffer (enlarging as [`Tracker::take_enlarge`]).
    pub fn size_for(&mut self, limit: f64, max_k: usize) -> Result<()> {
        for s in [0.0, limit] {
            loop {
                let q = self.pencil.at(s);
                match self.refresh(&q, s) {
                    Ok(_) => break,
                    Err(e) => {
                        if !self.take_enlarge(max_k)? {
                            return Err(e);
                        }
                    }
                }
            }
        }
        self.cache.clear();
        Ok(())
    }

    /// Whether the last search was stopped for a larger set; if so, the set is enlarged
    /// (by half, at least 4), the cache dropped, and `Err` if it cannot grow.
    pub fn take_enlarge(&mut self, max_k: usize) -> Result<bool> {
        if !std::mem::take(&mut self.enlarge) {
            return Ok(false);
        }
        let top = self.pencil.n().min(max_k);
        if self.k >= top {
            return Err(Error::NotConverged {
                what: "band stability search",
                detail: format!(
                    "more than {top} eigenvalues below the tracking bound {:.3e}; use method=\"dense\"",
                    self.bound
                ),
            });
        }
        self.k = (self.k + (self.k / 2).max(4)).min(top);
        self.cache.clear();
        Ok(true)
    }

    /// Both halves of every tracked eigenvalue at scan speed s (module docs).
    pub fn spectrum(&mut self, s: f64) -> Result<Vec<c64>> {
        let pairs = self.pairs(s)?;
        Ok(pairs
            .iter()
            .flat_map(|e| [e.lambda, e.lambda.conj()])
            .collect())
    }

    /// The tracked eigenpairs at s.
    pub fn pairs(&mut self, s: f64) -> Result<Vec<Eigenpair>> {
        let q = self.pencil.at(s);
        let start = self
            .cache
            .iter()
            .enumerate()
            .min_by(|a, b| (a.1.s - s).abs().total_cmp(&(b.1.s - s).abs()))
            .map(|(i, _)| i);
        if let Some(i) = start {
            if (s - self.cache[i].anchor_s).abs() <= self.max_gap {
                if let Some(p) = self.continued_in_steps(&q, i, s, SUBSTEP_DEPTH) {
                    return Ok(p);
                }
            }
        }
        self.refresh(&q, s)
    }

    /// Continues from cache entry `i` to s and remembers the result; when a check fails,
    /// continues to the midpoint first, at most `depth` halvings (module docs). `None` if
    /// even the smallest step fails.
    fn continued_in_steps(
        &mut self,
        q: &Quadratic,
        i: usize,
        s: f64,
        depth: usize,
    ) -> Option<Vec<Eigenpair>> {
        if let Some(p) = self.continued(q, i, s) {
            let from = &self.cache[i];
            let solved = Solved {
                s,
                pairs: p.clone(),
                anchor_s: from.anchor_s,
                anchor: from.anchor.clone(),
                gap: from.gap,
            };
            self.remember(solved);
            return Some(p);
        }
        if depth == 0 {
            return None;
        }
        let mid = 0.5 * (self.cache[i].s + s);
        let qm = self.pencil.at(mid);
        self.continued_in_steps(&qm, i, mid, depth - 1)?;
        // the midpoint is the newest entry
        let j = self.cache.len() - 1;
        self.continued_in_steps(q, j, s, depth - 1)
    }

    fn remember(&mut self, p: Solved) {
        if self.cache.len() == CACHE {
            // drop the oldest
            self.cache.remove(0);
        }
        self.cache.push(p);
    }

    /// Newton from cache entry `i` at the pencil `q`; `None` if a check fails.
    fn continued(&mut self, q: &Quadratic, i: usize, s: f64) -> Option<Vec<Eigenpair>> {
        let from = &self.cache[i];
        let start: Vec<c64> = from.pairs.iter().map(|e| e.lambda).collect();
        let mut out = Vec::with_capacity(start.len());
        // a secant predictor from the nearest other point of the same refresh
        let second = self
            .cache
            .iter()
            .filter(|c| c.anchor_s == from.anchor_s && c.s != from.s)
            .min_by(|a, b| (a.s - s).abs().total_cmp(&(b.s - s).abs()));
        let t = second.map_or(0.0, |c| (s - from.s) / (from.s - c.s));
        let predict = |j: usize| -> c64 {
            match second {
                Some(c) if t.abs() <= 2.0 => {
                    let (a, b) = (from.pairs[j].lambda, c.pairs[j].lambda);
                    a + (a - b) * t
                }
                _ => from.pairs[j].lambda,
            }
        };
        for (j, e) in from.pairs.iter().enumerate() {
            let mut f = 0;
            let got = newton(q, &mut self.lu, predict(j), &e.x, &mut f);
            self.factorisations += f;
            let mut got = got?;
            if got.lambda.im < 0.0 {
                got.lambda = got.lambda.conj();
                got.x.iter_mut().for_each(|z| *z = z.conj());
            }
            let z = got.lambda;
            if !(z.re.is_finite() && z.im.is_finite()) {
                return None;
            }
            // no hop: nearer its start than half the distance to any other tracked one
            let near = start
                .iter()
                .enumerate()
                .filter(|&(l, _)| l != j)
                .flat_map(|(_, w)| [*w, w.conj()])
                .map(|w| (w - e.lambda).norm())
                .fold(f64::INFINITY, f64::min);
            let lost = (z - e.lambda).norm() >= 0.5 * near || (is_real(z) && !is_real(e.lambda));
            if lost {
                return None;
            }
            // within half the buffer's gap of its refresh
            if (z - from.anchor[j]).norm() > 0.5 * from.gap {
                return None;
            }
            out.push(got);
        }
        for a in 0..out.len() {
            for b in 0..a {
                let (za, zb) = (fold(out[a].lambda), fold(out[b].lambda));
                if (za - zb).norm() <= SAME * za.norm().max(zb.norm()) {
                    return None;
                }
            }
        }
        Some(out)
    }

    /// A full solve of the k nearest the origin at s; flags a too small set.
    fn refresh(&mut self, q: &Quadratic, s: f64) -> Result<Vec<Eigenpair>> {
        self.refreshes += 1;
        let mut cost = Cost::default();
        let mut pairs = slowest(q, self.k, &mut cost)?;
        pairs.sort_by(|a, b| a.lambda.norm().total_cmp(&b.lambda.norm()));
        let k = pairs.len();
        let n = self.pencil.n();
        if k < n {
            // at least BUFFER of the k nearest above the margin
            let keep = k.saturating_sub(BUFFER);
            let r = pairs[keep].lambda.norm();
            if r <= BUFFER_MARGIN * self.bound {
                self.enlarge = true;
                return Err(Error::NotConverged {
                    what: "band stability search",
                    detail: format!("tracked set of {k} too small at s = {s}"),
                });
            }
        }
        let top = pairs.last().map_or(0.0, |e| e.lambda.norm());
        let gap = if k < n {
            top - self.bound
        } else {
            f64::INFINITY
        };
        let lam: Vec<c64> = pairs.iter().map(|e| e.lambda).collect();
        self.remember(Solved {
            s,
            pairs: pairs.clone(),
            anchor_s: s,
            anchor: lam,
            gap,
        });
        Ok(pairs)
    }
}
