"""The reduced (modal) design model against independent numbers (the cantilever's static
deflection, NumPy's eigenvalues and transfer function of the dense plant, the LQR cost
summed along the full closed loop, the paper's closed-loop rate) and against the dense
designs where both run.

Glossary (SI): m the retained modes (``n_modes``); V, P the basis and projector of the
reduced model; z the integrator's state (D [m, rad], Ḋ, D̈); Q, R the LQR weights.
"""

from __future__ import annotations

import numpy as np
import pipeflow as pf
import pytest
from pipeflow import _core
from pipeflow.reduced import DEFAULT_MODES, reduced_plant

DT = 1e-3


def pipe(n: int, **kw: object) -> pf.Pipe:
    return pf.Pipe.lin_tsai_1997(n_elements=n, **kw)


def bending(n: int) -> np.ndarray:
    return np.flatnonzero(np.arange(3 * n) % 3 != 0)


def test_reduced_model_keeps_numpys_slowest_eigenvalues_of_the_dense_plant():
    """The retained modes are exact: the reduced continuous loop holds the m slowest
    eigenvalues of the dense state matrix A (NumPy), to the eigenvectors' round-off."""
    p = pipe(40)
    lam = np.linalg.eigvals(pf.state_space(p, 22.0, [0.5]).A)
    slow = sorted((z for z in lam if z.imag > 0), key=abs)[:6]
    red = reduced_plant(p, 22.0, [0.5], DT, n_modes=6)
    cont = red.closed_loop[2]
    for z in slow:
        assert np.abs(cont - z).min() <= 1e-7 * abs(z), z  # measured ~1e-11
    assert np.allclose(red.basis.T @ red.projector.T, np.eye(red.k), atol=1e-10)


@pytest.mark.parametrize("a", [0.5, 1.0])
def test_static_correction_gives_the_cantilevers_exact_static_deflection(a):
    """With the static correction K⁻¹H the reduced map's steady response to a constant
    moment M₀ at x = aL is the cantilever's w(L) = M₀ aL (L − aL/2)/EI (at v = 0), for any m."""
    p = pipe(40)
    L, ei = p.length, p.bending_stiffness
    exact = a * L * (L - a * L / 2) / ei
    for m in (1, 4):
        red = reduced_plant(p, 0.0, [a], DT, n_modes=m)
        n = red.Phi.shape[0]
        dc = (red.C @ np.linalg.solve(np.eye(n) - red.Phi, red.Gamma))[0, 0]
        assert dc == pytest.approx(exact, rel=1e-9)


def test_reduced_transfer_function_converges_in_m_to_the_dense_plants():
    """The sampled transfer function F → tip w of the reduced map converges to the dense
    map's as m grows (error falling by orders of magnitude), and the dense map's is the
    continuous plant's C (iω − A)⁻¹ B (NumPy) within O((ωΔt)²)."""
    p = pipe(40)
    ss = pf.state_space(p, 22.0, [0.5])
    d = ss.discretize(DT)
    lam = sorted((z for z in np.linalg.eigvals(ss.A) if z.imag > 0), key=abs)
    omegas = [0.5 * lam[0].imag, 0.5 * (lam[1].imag + lam[2].imag), 0.5 * (lam[3].imag + lam[4].imag)]

    def tf(phi, gam, c, w):
        z = np.exp(1j * w * DT)
        return (c @ np.linalg.solve(z * np.eye(phi.shape[0]) - phi, gam))[0, 0]

    dense = np.array([tf(d.Phi, d.Gamma, d.C, w) for w in omegas])
    cont = np.array([(ss.C @ np.linalg.solve(1j * w * np.eye(ss.A.shape[0]) - ss.A, ss.B))[0, 0] for w in omegas])
    # the trapezoidal map with u_k = F^{k+1} (one step ahead: the factor z): the continuous
    # response up to the frequency warping, O((ωΔt)²)
    shift = np.exp(1j * np.array(omegas) * DT)
    assert np.all(np.abs(dense * shift - cont) <= (np.array(omegas) * DT) ** 2 * np.abs(cont))
    errors = []
    for m in (2, 4, 8, 16):
        red = reduced_plant(p, 22.0, [0.5], DT, n_modes=m)
        got = np.array([tf(red.Phi, red.Gamma, red.C, w) for w in omegas])
        errors.append(float(np.max(np.abs(got - dense) / np.abs(dense))))
    assert all(b < a for a, b in zip(errors, errors[1:], strict=False)), errors
    assert errors[-1] < 1e-4, errors  # measured: [0.23, 4e-3, 2e-4, 2e-5]


def _series_cost(phi_cl: np.ndarray, q: np.ndarray, r: float, gain: np.ndarray, z0: np.ndarray) -> float:
    """Σ zᵀQz + uᵀRu along z_{k+1} = Φ_cl z_k, u = −K z, summed (independent of any Riccati solver)."""
    total, z = 0.0, z0.copy()
    for _ in range(20000):
        u = gain @ z
        total += float(z @ q @ z + r * u @ u)
        z = phi_cl @ z
    return total


@pytest.mark.parametrize("n", [30])
def test_reduced_lqr_gives_the_dense_gain_cost_and_closed_loop(n):
    """At the default m the reduced LQR matches the dense one within 1 %: its gain on the
    slowest modes, its cost from the static 0.05 m tip deflection (and that cost is the
    one summed along the full closed loop), and the growth rate of its loop on the full
    plant."""
    p = pipe(n)
    q, r = 1.0, 1.0
    d = pf.state_space(p, 22.0, [0.5]).discretize(DT)
    dense = pf.lqr(p, 22.0, [0.5], q=q, r=r, dt=DT, model="dense", weighting="nodal")
    red = pf.lqr(p, 22.0, [0.5], q=q, r=r, dt=DT, model="reduced", weighting="nodal")
    assert red.gain.shape == dense.gain.shape
    nb = 2 * n
    z0 = np.zeros(d.Phi.shape[0])
    z0[:nb] = _core.deflection_with_tip_w(p._core_pipe, 0.05)[1][bending(n)]
    cost_dense = float(z0 @ dense.lqr[1] @ z0)
    plant = red.reduced
    zr = np.zeros(plant.Phi.shape[0])
    zr[:plant.k] = plant.projector @ z0[:nb]
    cost_red = float(zr @ red.lqr[1] @ zr)
    Q = np.diag(np.r_[q * np.ones(nb), np.zeros(d.Phi.shape[0] - nb)])
    summed = _series_cost(d.Phi - d.Gamma @ red.gain, Q, r, red.gain, z0)
    assert cost_red == pytest.approx(cost_dense, rel=1e-2)  # measured 1e-4
    assert summed == pytest.approx(cost_dense, rel=1e-2)
    # the gain on the slowest discrete modes (eigenvectors of Φ near 1)
    mu, vec = np.linalg.eig(d.Phi)
    slow = np.argsort(np.abs(mu - 1))[:8]
    for j in slow:
        kd, kr = dense.gain @ vec[:, j], red.gain @ vec[:, j]
        assert abs(kr - kd) <= 1e-2 * abs(kd) + 1e-9 * np.linalg.norm(dense.gain), j

    def rate(k):
        return np.log(np.abs(np.linalg.eigvals(d.Phi - d.Gamma @ k)).max()) / DT

    assert rate(red.gain) == pytest.approx(rate(dense.gain), rel=1e-2)  # measured 1e-5


def test_reduced_lqr_converges_in_m():
    """The loop of the mapped gain on the full plant converges to the dense design's
    growth rate as m grows."""
    p = pipe(20)
    d = pf.state_space(p, 22.0, [0.5]).discretize(DT)

    def rate(k):
        return np.log(np.abs(np.linalg.eigvals(d.Phi - d.Gamma @ k)).max()) / DT

    ref = rate(pf.lqr(p, 22.0, [0.5], q=1.0, r=1.0, dt=DT, model="dense", weighting="nodal").gain)
    errs = [abs(rate(pf.lqr(p, 22.0, [0.5], q=1.0, r=1.0, dt=DT, model="reduced", n_modes=m,
                            weighting="nodal").gain) / ref - 1) for m in (4, 12, 16, 24)]
    assert errs[-1] < errs[0] and errs[-1] < 1e-3 and errs[2] < 1e-2, errs


@pytest.mark.parametrize("n", [10, 40, 100, 400])
def test_closed_loop_growth_rate_is_mesh_independent(n):
    """The closed loop of law (21) at x/L = 0.5, Q*/W = 6, 22 m/s decays at −15.2 /s
    (the linear rate the paper's Figs 6–7 show) within 1 % on every mesh; the reduced
    model gives it where the dense map is refused (400 elements)."""
    c = pf.Control([0.5], q_over_w=6.0)
    cl = pf.closed_loop(pipe(n), 22.0, control=c)
    assert cl.model == ("dense" if n <= 20 else "reduced")
    assert cl.growth_rate == pytest.approx(-15.2, rel=1e-2)  # measured -15.22, -15.09, -15.09, -15.09
    # its frequency: the flutter mode of the cantilevered pipe, on the second mode's
    # branch, between the first and third natural frequencies at rest (12.0 Hz; at rest
    # 1.33, 8.34, 23.3 Hz)
    f = pf.natural_frequencies(pipe(10))
    assert f[0] < cl.frequency < f[2]
    if n <= 100:
        dense = pf.closed_loop(pipe(n), 22.0, control=c, model="dense")
        red = pf.closed_loop(pipe(n), 22.0, control=c, model="reduced")
        assert red.growth_rate == pytest.approx(dense.growth_rate, rel=1e-3)


@pytest.mark.parametrize("law", ["instantaneous", "lagged"])
@pytest.mark.parametrize("weighting", ["reference", "nodal", "consistent"])
@pytest.mark.parametrize("scheme", ["paper", "accurate"])
def test_reduced_closed_loop_of_every_law_and_integrator_matches_the_dense_map(law, weighting, scheme):
    """Law (21) instantaneous or lagged, every state weighting, Newmark and generalized-α:
    the reduced loop's growth rate is the dense map's within 0.1 % (measured 1e-5)."""
    p = pipe(40)
    c = pf.Control([0.5], q_over_w=6.0, law=law, weighting=weighting)
    dense = pf.closed_loop(p, 22.0, control=c, model="dense", scheme=scheme).growth_rate
    red = pf.closed_loop(p, 22.0, control=c, model="reduced", scheme=scheme).growth_rate
    assert red == pytest.approx(dense, rel=1e-3)


def test_reduced_h2_norm_and_lqg_match_the_dense_ones():
    p = pipe(30)
    c = pf.Control([0.5], q_over_w=6.0)
    for out in ("tip_w", "moment@0"):
        assert pf.h2_norm(p, 22.0, c, output=out, model="reduced") == pytest.approx(
            pf.h2_norm(p, 22.0, c, output=out, model="dense"), rel=1e-2)
    d = pf.state_space(p, 22.0, [0.5]).discretize(DT)
    kw = dict(q=1.0, r=1.0, dt=DT, noise=1e-4, weighting="nodal")
    dense, red = (pf.lqg(p, 22.0, [0.5], model=m, **kw) for m in ("dense", "reduced"))

    def rate(a):
        return np.log(np.abs(np.linalg.eigvals(a)).max()) / DT

    assert rate(d.Phi - red.estimator @ d.C) == pytest.approx(rate(d.Phi - dense.estimator @ d.C), rel=1e-2)
    assert rate(d.Phi - d.Gamma @ red.gain) == pytest.approx(rate(d.Phi - d.Gamma @ dense.gain), rel=1e-2)


def test_reduced_placement_by_growth_rate_matches_the_dense_one():
    p = pipe(40)
    cands = [0.2, 0.5, 0.7, 1.0]  # nodes of the reference mesh (the law's default weighting)
    kw = dict(objective="growth_rate", candidates=cands, control=pf.Control([0.5], q_over_w=6.0))
    dense = pf.place_actuators(p, 22.0, 1, model="dense", **kw)
    red = pf.place_actuators(p, 22.0, 1, **kw)
    assert red.actuators == dense.actuators
    for s, v in dense.evaluated.items():
        assert red.evaluated[s] == pytest.approx(v, rel=1e-2)


def _decay_rate(t: np.ndarray, w: np.ndarray) -> float:
    """ln of the ratio of the peaks |w| of two successive 0.1 s windows, per second."""
    a = np.abs(w[(t > 0.1) & (t <= 0.2)]).max()
    b = np.abs(w[(t > 0.2) & (t <= 0.3)]).max()
    return float(np.log(b / a) / 0.1)


def test_reduced_lqr_gain_decays_the_22_cycle_on_the_non_linear_pipe_like_the_dense_one():
    """On the non-linear pipe at 22 m/s (flutter: the linear open loop grows, the
    uncontrolled run does not decay) from the paper's 0.05 m tip disturbance, the reduced
    LQR gain at 100 elements decays the motion at the rate of the dense design on a mesh
    where that runs fast (40 elements), within 5 %."""
    kw = dict(q=1.0, r=1.0, dt=DT, weighting="nodal")
    fine, coarse = pipe(100), pipe(40)
    red = pf.lqr(fine, 22.0, [0.5], **kw)
    dense = pf.lqr(coarse, 22.0, [0.5], model="dense", **kw)
    assert not hasattr(dense, "reduced") and hasattr(red, "reduced")
    assert pf.closed_loop(fine, 22.0).growth_rate > 0  # the open loop: flutter (measured 2.98 /s)
    r_red = pf.Simulation(fine, 22.0, 0.3, control=red).run()
    r_dense = pf.Simulation(coarse, 22.0, 0.3, control=dense).run()
    free = pf.Simulation(coarse, 22.0, 0.3).run()
    k_red, k_dense = _decay_rate(r_red.t, r_red.tip[:, 1]), _decay_rate(r_dense.t, r_dense.tip[:, 1])
    assert _decay_rate(free.t, free.tip[:, 1]) > 0  # measured 2.0 /s
    assert k_red < -20.0 and k_red == pytest.approx(k_dense, rel=0.05)  # measured -34.7 and -35.9 /s
    assert np.abs(r_red.tip[r_red.t > 0.25, 1]).max() < 1e-4  # measured 3e-6 m (from 0.05 m)


def test_model_switch_is_validated_and_the_dense_cap_stays_for_model_dense():
    with pytest.raises(ValueError, match="`model`"):
        pf.lqr(pipe(10), 22.0, [0.5], q=1.0, r=1.0, dt=DT, model="modal")
    with pytest.raises(ValueError, match="n_elements"):
        pf.closed_loop(pipe(151), 22.0, model="dense")
    with pytest.raises(ValueError, match="n_modes"):
        pf.closed_loop(pipe(40), 22.0, model="reduced", n_modes=0)
    assert DEFAULT_MODES == pf.reduced.DEFAULT_MODES
