//! Large static deflection by fictitious loads (Kohnke 1978, the paper's ref. [17]).
//!
//! Equilibrium under a transverse dead tip force P at v = 0:
//! ```text
//! r(D) = K(θ(D)) D − R_f(θ(D)) − P e_tip = Σ_j T_jᵀ k_p (T_j D_j − d_rigid(θ_j)) − P e_tip = 0
//! ```
//! Kohnke's plain fixed point D ← K(θ)⁻¹(P + R_f(θ)) stalls beyond PL²/EI ≈ 3, so this
//! solves r(D) = 0 by Newton's method with load stepping: the increment is halved
//! whenever a Newton solve fails. The Jacobian is a central difference, assembled in band
//! storage (each DOF perturbation touches two elements: O(n) work, not O(n²)) and
//! factorised by the band LU of [`crate::banded`] (O(n), not the O(n³) of a dense LU).

use crate::assembly::{Angle, Formulation, Model};
use crate::banded::BandLu;
use crate::error::{check_finite, Error, Result};
use crate::params::Pipe;

const NEWTON_MAX: usize = 40;

fn residual(model: &Model, d: &[f64], p: f64, angles: &mut [Angle], out: &mut [f64]) {
    out.fill(0.0);
    model.chord_angles(d, angles);
    for j in 0..model.n_elements() {
        add_element(model, d, angles[j], j, out);
    }
    let n = out.len();
    out[n - 2] -= p;
}

#[inline]
fn add_element(model: &Model, d: &[f64], a: Angle, j: usize, out: &mut [f64]) {
    use crate::element::matvec;
    use crate::transform::to_global;
    let dd = model.deformation(d, j, a);
    let f = matvec(&model.element(j).kp, &dd);
    model.scatter_add(out, j, &to_global(a.cos, a.sin, &f));
}

/// Rows `rows` of the residual, bit for bit as [`residual`] computes them: row block of
/// node m only receives elements m−1 and m, so summing elements `elems` (which hold
/// them) in the same ascending order from zero reproduces those rows exactly.
fn residual_rows(
    model: &Model,
    d: &[f64],
    p: f64,
    elems: std::ops::RangeInclusive<usize>,
    rows: std::ops::Range<usize>,
    out: &mut [f64],
) {
    let n = out.len();
    let lo = 3 * elems.start().saturating_sub(1);
    let hi = (3 * (elems.end() + 1)).min(n);
    out[lo..hi].fill(0.0);
    for j in elems {
        add_element(model, d, model.chord_angle(d, j), j, out);
    }
    if rows.contains(&(n - 2)) {
        out[n - 2] -= p;
    }
}

/// The central-difference Jacobian of [`residual`] (step `h`) in band storage: the
/// perturbation of a DOF of node k moves elements k−1 and k only, so only rows of nodes
/// k−1 … k+1 change (the others difference to exact zeros, as in the dense Jacobian).
fn jacobian(
    model: &Model,
    d: &mut [f64],
    p: f64,
    h: f64,
    rp: &mut [f64],
    rm: &mut [f64],
    jac: &mut BandLu,
) {
    let n = d.len();
    let ne = model.n_elements();
    jac.clear();
    for col in 0..n {
        let node = col / 3 + 1; // 1 … ne
        let first_node = node.saturating_sub(1).max(1);
        let last_node = (node + 1).min(ne);
        let rows = 3 * (first_node - 1)..3 * last_node;
        let elems = first_node - 1..=last_node.min(ne - 1);
        let keep = d[col];
        d[col] = keep + h;
        residual_rows(model, d, p, elems.clone(), rows.clone(), rp);
        d[col] = keep - h;
        residual_rows(model, d, p, elems, rows.clone(), rm);
        d[col] = keep;
        for i in rows {
            jac.add(i, col, (rp[i] - rm[i]) / (2.0 * h));
        }
    }
}

fn newton(model: &Model, d: &mut [f64], p: f64) -> bool {
    let n = d.len();
    let len = model.section.length;
    let mut angles = vec![Angle::default(); model.n_elements()];
    let mut r = vec![0.0; n];
    let mut rp = vec![0.0; n];
    let mut rm = vec![0.0; n];
    let mut jac = BandLu::new(n, 5, 5);
    let mut prev = f64::INFINITY;
    for _ in 0..NEWTON_MAX {
        residual(model, d, p, &mut angles, &mut r);
        let h = 1e-7 * len;
        jacobian(model, d, p, h, &mut rp, &mut rm, &mut jac);
        if !jac.factor() {
            return false;
        }
        for x in r.iter_mut() {
            *x = -*x;
        }
        jac.solve(&mut r);
        let dx = &r;
        let mut step: f64 = 0.0;
        for i in 0..n {
            if !dx[i].is_finite() {
                return false;
            }
            d[i] += dx[i];
            if i % 3 != 2 {
                step = step.max(dx[i].abs());
            }
        }
        if step > len {
            return false;
        }
        // converged, or stagnated at round-off (the axial stiffness makes K ill-conditioned)
        if step <= 1e-13 * len || (step < 1e-9 * len && step > 0.5 * prev) {
            return true;
        }
        prev = step;
    }
    false
}

/// The small-deflection cantilever shape under a tip force, scaled to tip w = `tip_w`:
/// w(x) = tip_w x²(3L − x)/(2L³), θ = w', u = 0 (Euler–Bernoulli). A cheap start for
/// small-amplitude runs and benchmarks; large starts use [`deflection_with_tip_w`].
pub fn linear_tip_shape(pipe: &Pipe, tip_w: f64) -> Vec<f64> {
    let (n, l) = (pipe.n_elements, pipe.length);
    let mut d = vec![0.0; 3 * n];
    for k in 1..=n {
        let x = k as f64 * l / n as f64;
        d[3 * k - 2] = tip_w * x * x * (3.0 * l - x) / (2.0 * l.powi(3));
        d[3 * k - 1] = tip_w * 3.0 * x * (2.0 * l - x) / (2.0 * l.powi(3));
    }
    d
}

/// Nodal (u, w, θ) of nodes 1 … n under a transverse dead tip force `tip_force` [N] at v = 0.
pub fn static_deflection(pipe: &Pipe, tip_force: f64) -> Result<Vec<f64>> {
    pipe.validate()?;
    check_finite("tip_force", tip_force)?;
    let model = Model::new(pipe.section(0.0), Formulation::Paper);
    let n = model.n_dof();
    let mut d = vec![0.0; n];
    let (mut done, mut inc): (f64, f64) = (0.0, 1.0);
    let mut tries = 0;
    while done < 1.0 {
        let target = (done + inc).min(1.0);
        let mut trial = d.clone();
        if newton(&model, &mut trial, target * tip_force) {
            d = trial;
            done = target;
            inc = (inc * 2.0).min(1.0);
        } else {
            inc *= 0.5;
            tries += 1;
            if tries > 30 {
                return Err(Error::NotConverged {
                    what: "static deflection",
                    detail: format!("load fraction {done} of {tip_force} N"),
                });
            }
        }
    }
    Ok(d)
}

/// The tip force [N] whose static deflection has tip w = `tip_w` [m] (|tip_w| < L), to
/// 1e-12 L, and that deflection.
pub fn deflection_with_tip_w(pipe: &Pipe, tip_w: f64) -> Result<(f64, Vec<f64>)> {
    pipe.validate()?;
    let len = pipe.length;
    if !(tip_w.is_finite() && tip_w.abs() < len) {
        return Err(Error::invalid(
            "initial_tip_displacement",
            tip_w,
            format!("|w| < L = {len} m"),
        ));
    }
    let n = pipe.n_dof();
    if tip_w == 0.0 {
        return Ok((0.0, vec![0.0; n]));
    }
    let tip = |d: &[f64]| d[n - 2];
    let mut p0 = 3.0 * pipe.ei() * tip_w / len.powi(3);
    let mut d = static_deflection(pipe, p0)?;
    let mut f0 = tip(&d) - tip_w;
    let mut p1 = p0 * tip_w / tip(&d);
    for _ in 0..100 {
        d = static_deflection(pipe, p1)?;
        let f1 = tip(&d) - tip_w;
        if f1.abs() <= 1e-12 * len {
            return Ok((p1, d));
        }
        let p2 = p1 - f1 * (p1 - p0) / (f1 - f0);
        (p0, f0, p1) = (p1, f1, p2);
    }
    Err(Error::NotConverged {
        what: "tip force search",
        detail: format!("tip w = {tip_w} m"),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Bisshopp & Drucker (1945) elastica: PL²/EI → tip deflection/L, shortening/L.
    const ELASTICA: [(f64, f64, f64); 4] = [
        (1.0, 0.30172, 0.05643),
        (2.0, 0.49346, 0.16064),
        (5.0, 0.71379, 0.38763),
        (10.0, 0.81061, 0.55500),
    ];

    fn check(n_el: usize, tol: f64) {
        let mut p = Pipe::lin_tsai_1997();
        p.n_elements = n_el;
        let n = p.n_dof();
        for (alpha, dw, du) in ELASTICA {
            let force = alpha * p.ei() / p.length.powi(2);
            let d = static_deflection(&p, force).unwrap();
            let (w, u) = (d[n - 2] / p.length, -d[n - 3] / p.length);
            assert!((w - dw).abs() < tol, "n={n_el} α={alpha}: w/L {w} vs {dw}");
            assert!(
                (u - du).abs() < tol,
                "n={n_el} α={alpha}: shortening {u} vs {du}"
            );
        }
    }

    #[test]
    fn elastica_10_elements() {
        check(10, 2e-3);
    }

    #[test]
    fn elastica_40_elements() {
        check(40, 3e-4);
    }

    #[test]
    fn tip_force_search() {
        let p = Pipe::lin_tsai_1997();
        let (_, d) = deflection_with_tip_w(&p, 0.05).unwrap();
        assert!((d[p.n_dof() - 2] - 0.05).abs() <= 1e-12 * p.length);
        assert!(deflection_with_tip_w(&p, 0.7).is_err());
    }
}
