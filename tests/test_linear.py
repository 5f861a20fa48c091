"""Verification of the linear model (Appendix (A5)–(A6)): FE pipe vs independent references.

Every assertion compares ``pipeflow`` (the installed package) with a number that
does not come from ``pipeflow``:

* ``tests/analytic.py``: Euler-Bernoulli cantilever roots, the clamped-free rod,
  the Gregory-Paidoussis continuum (``critical_flow_velocity``,
  ``stability_boundaries``, ``pipe_critical_flow_speed``, collocation
  frequencies), Beck's follower-load column;
* ``tests/reference/numpy_pipe.py``: an independent NumPy implementation of the
  element matrices (A4)-(A6) and their assembly;
* textbook closed forms (consistent mass, beam stiffness, geometric stiffness
  ``int N_x^T N_x``) and structural facts (symmetry, null spaces, skew symmetry).

Tolerances are those of the linear-model requirements (eigenvalues, critical speed, matrices);
where none is given, the chosen value is stated next to the assertion.
Units: SI (m, s, kg, Pa); ``u`` is the dimensionless flow velocity
``u = v L sqrt(mu_f / EI)``.
"""

from __future__ import annotations

import math
import re

import analytic as an
import numpy as np
import pipeflow as pf
import pytest
import scipy.linalg as sla
from reference import numpy_pipe as npp
from scipy.optimize import linear_sum_assignment

# Lin & Tsai (1997), Section 4
E, L, D, T = 2.5217e8, 0.6858, 9.525e-3, 1.5875e-3
RHO_P, RHO_F = 852.59, 1000.0
PAPER_SI = (E, L, D, T, RHO_P, RHO_F)

# independent section properties (analytic.py), exact annulus I
R_O, R_I = 0.5 * D, 0.5 * D - T
EI_EXACT = E * an.annulus_second_moment(D, T)
EI_THIN = E * an.thin_wall_second_moment(D, T)
EA = E * math.pi * (R_O**2 - R_I**2)
MU_F = RHO_F * math.pi * R_I**2
MU_P = RHO_P * math.pi * (R_O**2 - R_I**2)
MU = MU_P + MU_F

REL_NEUTRAL = 1e-9  # a mode is growing when Re(lambda) > 1e-9 |lambda| (the core's threshold)


def paper_pipe(**kw) -> pf.Pipe:
    return pf.Pipe.lin_tsai_1997(**kw)


def beta_pipe(beta: float, n_elements: int) -> pf.Pipe:
    """The paper's E, L, D, t with the pipe density chosen so that mu_f/(mu_f+mu_p) = beta."""
    rho_p = an.densities_for_beta(beta, D, T, RHO_F)
    return pf.Pipe(E, L, D, T, rho_p, RHO_F, n_elements=n_elements)


def beta_pipe_scales(beta: float) -> tuple[float, float]:
    """(EI, mu_f) of `beta_pipe`, computed independently of pipeflow."""
    return EI_EXACT, MU_F


def growing(lam: np.ndarray) -> np.ndarray:
    lam = np.asarray(lam)
    return lam.real > REL_NEUTRAL * np.abs(lam)


# ---------------------------------------------------------------------------
# derived properties
# ---------------------------------------------------------------------------


def test_derived_properties_match_independent_formulas():
    p = paper_pipe()
    assert p.second_moment == pytest.approx(an.annulus_second_moment(D, T), rel=1e-13)
    assert p.bending_stiffness == pytest.approx(EI_EXACT, rel=1e-13)
    assert p.axial_stiffness == pytest.approx(EA, rel=1e-13)
    assert p.pipe_mass_per_length == pytest.approx(MU_P, rel=1e-13)
    assert p.fluid_mass_per_length == pytest.approx(MU_F, rel=1e-13)
    assert p.mass_ratio == pytest.approx(an.mass_ratio(MU_F, MU_P), rel=1e-13)
    thin = paper_pipe(inertia="thin_wall")
    assert thin.second_moment == pytest.approx(an.thin_wall_second_moment(D, T), rel=1e-13)
    assert thin.bending_stiffness == pytest.approx(EI_THIN, rel=1e-13)
    for beta in (0.2, 0.295):
        assert beta_pipe(beta, 10).mass_ratio == pytest.approx(beta, rel=1e-12)


# ---------------------------------------------------------------------------
# v = 0: Euler-Bernoulli bending and the clamped-free rod
# ---------------------------------------------------------------------------


def test_bending_frequencies_at_rest_match_euler_bernoulli():
    """10 elements, first three bending frequencies within 0.1 % (beta_i L = 1.87510, 4.69409, 7.85476)."""
    bl = an.euler_bernoulli_cantilever_roots(3)
    np.testing.assert_allclose(bl, [1.87510, 4.69409, 7.85476], atol=5e-6)
    exact = an.cantilever_bending_frequencies_hz(EI_EXACT, MU, L, 3)
    m = pf.modes(paper_pipe(n_elements=10), 0.0)
    fe = np.sort(m.bending.frequency)[:3]
    np.testing.assert_allclose(fe, exact, rtol=1e-3)
    # the full spectrum of natural_frequencies contains them (it also holds the axial ones)
    nf = pf.natural_frequencies(paper_pipe(n_elements=10))
    assert np.all(np.diff(nf) >= 0)
    for f in exact:
        assert np.min(np.abs(nf - f)) <= 1e-3 * f


def test_first_axial_mode_at_rest_matches_rod():
    """10 elements: the lowest mode flagged is_axial within 0.2 % of f = sqrt(EA/m)/(4L)."""
    exact = an.axial_rod_frequencies_hz(EA, MU, L, 1)[0]
    m = pf.modes(paper_pipe(n_elements=10), 0.0)
    assert m.is_axial.sum() == 10  # one axial mode per node (u DOF)
    f_ax = np.min(m.frequency[m.is_axial])
    assert f_ax == pytest.approx(exact, rel=2e-3)


def test_mode_shapes_at_rest_match_euler_bernoulli():
    """Nodal w of the first three bending modes vs the cantilever eigenfunctions.

    Tolerance (not in the issue): 1e-3 of the tip value; axial/bending decoupled,
    root row zero.
    """
    p = paper_pipe(n_elements=10)
    m = pf.modes(p, 0.0)
    assert m.shapes.shape == (m.eigenvalues.size, p.n_nodes, 3)
    assert np.all(m.shapes[:, 0, :] == 0)
    np.testing.assert_allclose(np.abs(m.shapes[m.is_axial][:, :, 1:]), 0.0, atol=1e-9)
    np.testing.assert_allclose(np.abs(m.shapes[~m.is_axial][:, :, 0]), 0.0, atol=1e-9)
    b = m.bending
    order = np.argsort(b.frequency)
    x = p.node_positions
    for k, bl in enumerate(an.euler_bernoulli_cantilever_roots(3)):
        s = bl / L
        sig = (math.cosh(bl) + math.cos(bl)) / (math.sinh(bl) + math.sin(bl))
        phi = np.cosh(s * x) - np.cos(s * x) - sig * (np.sinh(s * x) - np.sin(s * x))
        w = b.shapes[order[k], :, 1]
        w = w / w[-1]
        np.testing.assert_allclose(w.imag, 0.0, atol=1e-9)
        np.testing.assert_allclose(w.real, phi / phi[-1], atol=1e-3)


# ---------------------------------------------------------------------------
# critical speed of the paper pipe vs the continuum
# ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def continuum_exact():
    return an.pipe_critical_flow_speed(*PAPER_SI, inertia="annulus")


@pytest.fixture(scope="module")
def continuum_thin():
    return an.pipe_critical_flow_speed(*PAPER_SI, inertia="thin")


def test_critical_speed_converges_to_continuum(continuum_exact):
    """10/20/40 elements: errors decrease, 40 elements within 0.01 % (exact annulus I)."""
    v_ref = continuum_exact["v_cr"]
    errs = []
    for n in (10, 20, 40):
        fl = pf.flutter(paper_pipe(n_elements=n))
        errs.append(abs(fl.flow_speed - v_ref) / v_ref)
    assert errs[0] > errs[1] > errs[2], errs
    assert errs[2] <= 1e-4, errs
    # flutter frequency at onset (tolerance not in the issue: 0.1 %)
    fl40 = pf.flutter(paper_pipe(n_elements=40))
    assert fl40.frequency == pytest.approx(continuum_exact["f_cr_hz"], rel=1e-3)
    assert fl40.dimensionless_speed == pytest.approx(continuum_exact["u_cr"], rel=1e-4)
    assert pf.critical_flow_speed(paper_pipe(n_elements=40)) == fl40.flow_speed


def test_paper_critical_speeds_thin_wall_and_exact(continuum_exact, continuum_thin):
    """Thin-wall I reproduces the paper's 21.2 m/s, the exact I about 21.6 m/s (+-0.05 m/s)."""
    v_thin = pf.critical_flow_speed(paper_pipe(inertia="thin_wall"))
    v_exact = pf.critical_flow_speed(paper_pipe())
    assert continuum_thin["v_cr"] == pytest.approx(21.2, abs=0.05)
    assert continuum_exact["v_cr"] == pytest.approx(21.6, abs=0.05)
    assert v_thin == pytest.approx(21.2, abs=0.05)
    assert v_thin == pytest.approx(continuum_thin["v_cr"], abs=0.05)
    assert v_exact == pytest.approx(21.6, abs=0.05)
    assert v_exact == pytest.approx(continuum_exact["v_cr"], abs=0.05)


# ---------------------------------------------------------------------------
# published dimensionless anchors (Paidoussis 1998, Sec. 3.5.2; Beck 1952)
# ---------------------------------------------------------------------------


def test_beta_0_2_critical_speed():
    """beta = 0.2 -> u_cr ~ 5.6 (Fig. 3.27), 20 elements, within 0.5 % of the continuum."""
    u_ref, w_ref = an.critical_flow_velocity(0.2)
    assert u_ref == pytest.approx(5.6, abs=0.05)
    EI, mu_f = beta_pipe_scales(0.2)
    fl = pf.flutter(beta_pipe(0.2, 20))
    u_fe = an.v_to_u(fl.flow_speed, EI, mu_f, L)
    assert u_fe == pytest.approx(u_ref, rel=5e-3)
    assert fl.flow_speed == pytest.approx(an.u_to_v(u_ref, EI, mu_f, L), rel=5e-3)
    # flutter frequency (tolerance not in the issue: 0.5 %)
    rho_p = an.densities_for_beta(0.2, D, T, RHO_F)
    mu_tot = mu_f + rho_p * math.pi * (R_O**2 - R_I**2)
    f_ref = an.omega_to_rad_per_s(w_ref, EI, mu_tot, L) / (2 * math.pi)
    assert fl.frequency == pytest.approx(f_ref, rel=5e-3)


def test_beta_0_295_lost_regained_lost():
    """beta = 0.295: stability lost / regained / lost near u = 7.26 / 7.85 / 8.19 (Fig. 3.28), within 1 %."""
    ref = an.stability_boundaries(0.295, 10.0)
    assert [k for _, k in ref] == ["lost", "regained", "lost"]
    np.testing.assert_allclose([u for u, _ in ref], [7.26, 7.85, 8.19], atol=0.01)
    EI, mu_f = beta_pipe_scales(0.295)
    v_max = an.u_to_v(10.0, EI, mu_f, L)
    got = pf.stability_boundaries(beta_pipe(0.295, 20), v_max=v_max)
    assert [b.kind for b in got] == ["lost", "regained", "lost"]
    for b, (u_ref, _) in zip(got, ref, strict=False):
        assert b.flow_speed == pytest.approx(an.u_to_v(u_ref, EI, mu_f, L), rel=1e-2)
        assert an.v_to_u(b.flow_speed, EI, mu_f, L) == pytest.approx(u_ref, rel=1e-2)
        assert b.frequency > 0
    # the same through the dimensionless FE form
    dim = pf.dimensionless_stability_boundaries(0.295, u_max=10.0, n_elements=20)
    assert [b.kind for b in dim] == ["lost", "regained", "lost"]
    np.testing.assert_allclose([b.flow_speed for b in dim], [u for u, _ in ref], rtol=1e-2)


def test_beck_follower_load_limit():
    """beta = 0 with u fixed (Beck's column): u = sqrt(20.05) = 4.478 +- 0.002."""
    P_cr, w_beck = an.beck_critical_load()
    u_beck = math.sqrt(P_cr)
    assert u_beck == pytest.approx(4.478, abs=0.002)
    fl = pf.dimensionless_critical_speed(0.0, n_elements=20, u_max=10)
    u, w = fl.flow_speed, fl.angular_frequency
    assert u == pytest.approx(4.478, abs=0.002)
    assert u == pytest.approx(u_beck, abs=0.002)
    # coalescence frequency (tolerance not in the issue: 0.1 %)
    assert w == pytest.approx(w_beck, rel=1e-3)


# ---------------------------------------------------------------------------
# assembled matrices vs the NumPy reference, free-end terms
# ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def props():
    return npp.pipe_properties(*PAPER_SI)


@pytest.mark.parametrize("formulation", ["paper", "consistent"])
def test_global_matrices_match_numpy_reference(props, formulation):
    """10 elements, v = 22 m/s: M, C, K equal the NumPy reference within 1e-12 of max|entry|."""
    got = pf.global_matrices(paper_pipe(n_elements=10), 22.0, formulation=formulation)
    ref = npp.global_matrices(props, 10, 22.0, formulation)
    for name, a, b in zip("MCK", got, ref, strict=False):
        assert a.shape == b.shape == (30, 30), name
        assert np.max(np.abs(a - b)) <= 1e-12 * np.max(np.abs(b)), name


def _axial_coriolis_assembled(n_el, v):
    """2 mu_f v int u^T u_x over the pipe in closed form (linear u): mu_f v (u_{k+1} - u_{k-1})
    on the u of node k, mu_f v (u_n - u_{n-1}) at the tip (free DOFs of nodes 1..n)."""
    out = np.zeros((3 * n_el, 3 * n_el))
    for k in range(1, n_el + 1):
        row = 3 * (k - 1)
        if k > 1:
            out[row, row - 3] = -MU_F * v
        if k < n_el:
            out[row, row + 3] = MU_F * v
        else:
            out[row, row] = MU_F * v
    return out


def test_paper_and_consistent_linear_matrices_differ_by_the_axial_coriolis_term():
    """The per-element inflow/outflow terms cancel after assembly with the free-end correction:
    M, K and the bending part of C are the same; the consistent C adds the continuum's axial
    Coriolis term 2 mu_f v u_t,x (the paper's (A6) acts on w only)."""
    p = paper_pipe(n_elements=10)
    for v in (0.0, 7.5, 22.0):
        (mp, cp, kp), (mc, cc, kc) = (pf.global_matrices(p, v, formulation=f) for f in ("paper", "consistent"))
        for a, b in ((mp, mc), (kp, kc), (cp + _axial_coriolis_assembled(10, v), cc)):
            assert np.max(np.abs(a - b)) <= 1e-12 * max(np.max(np.abs(b)), 1e-300)


def test_fluid_terms_equal_whole_pipe_integrals(props):
    """C = 2 mu_f v int (N^T N_x + U^T U_x), K(v) - K(0) = mu_f v^2 int N^T N_xx over the pipe.

    The integrals are the reference's "consistent" matrices (no boundary terms), the
    default scheme's. By parts, C + C^T = 2 mu_f v (N^T N + U^T U) at the tip: the tip-w
    and tip-u diagonal entries only (the continuum's power -mu_f v |r_t(L)|^2).
    """
    v = 22.0
    p = paper_pipe(n_elements=10)
    M, C, K = pf.global_matrices(p, v)
    _, _, K0 = pf.global_matrices(p, 0.0)
    _, Ci, Ki = npp.global_matrices(props, 10, v, "consistent")
    _, _, Ki0 = npp.global_matrices(props, 10, 0.0, "consistent")
    assert np.max(np.abs(C - Ci)) <= 1e-12 * np.max(np.abs(Ci))
    assert np.max(np.abs((K - K0) - (Ki - Ki0))) <= 1e-12 * np.max(np.abs(Ki - Ki0))
    S = C + C.T
    tip_u, tip_w = 3 * 10 - 3, 3 * 10 - 2  # free DOFs (u, w, theta) of nodes 1..10
    expected = np.zeros_like(S)
    expected[tip_w, tip_w] = expected[tip_u, tip_u] = 2 * MU_F * v
    assert np.max(np.abs(S - expected)) <= 1e-12 * np.max(np.abs(C))
    assert S[tip_w, tip_w] == pytest.approx(2 * MU_F * v, rel=1e-12)
    assert S[tip_u, tip_u] == pytest.approx(2 * MU_F * v, rel=1e-12)


def test_axial_modes_decay_at_the_continuum_rate_of_the_axial_coriolis_term():
    """The straight rod with the fluid's axial Coriolis force, mu u_tt + 2 mu_f v u_tx - EA u_xx = 0,
    u(0) = 0, u_x(L) = 0: with s = sqrt(mu_f^2 v^2 + EA mu) its eigenvalues are
    lambda_k = EA / (2 s L) (ln((s - mu_f v) / (s + mu_f v)) + i pi (2k + 1)), every mode decaying
    at the same rate (the axial momentum that leaves with the flow). pf.eigenvalues' axial
    modes (40 elements, 22 m/s) have it; without the term (the paper's (A6)) they are undamped."""
    p = paper_pipe(n_elements=40)
    v = 22.0
    lam = pf.eigenvalues(p, v)
    ax = np.sort_complex(lam[pf.axial_flags(p, v) & (lam.imag > 0)])
    EA = E * math.pi * (R_O**2 - R_I**2)
    s = math.sqrt((MU_F * v) ** 2 + EA * MU)
    k = np.arange(3)
    want = EA / (2 * s * L) * (math.log((s - MU_F * v) / (s + MU_F * v)) + 1j * math.pi * (2 * k + 1))
    got = ax[np.argsort(ax.imag)][:3]
    print(f"\n[axial] continuum {want}\n        pipeflow  {got}")
    # the first mode within 1e-3 (measured 2.6e-4 in Re, 6e-5 in Im); the mesh error grows as
    # ((2k + 1)/n)^2: the first three within 1e-2 (measured 6.5e-3 in Re at k = 2)
    assert got[0].real == pytest.approx(want[0].real, rel=1e-3)
    assert got[0].imag == pytest.approx(want[0].imag, rel=1e-3)
    assert np.allclose(got.real, want.real, rtol=1e-2)
    assert np.allclose(got.imag, want.imag, rtol=1e-2)
    assert want.real[0] < -10.0  # a real damping, not rounding


def _reference_without_free_end(props, n_el, v):
    em = npp.element_matrices(props["L"] / n_el, props["EI"], props["EA"], props["mu_p"],
                              props["mu_f"], v, "paper")
    T = npp.transformation_matrices(np.zeros(n_el))
    M = npp._assemble(npp._rotate(T, em["m"]), n_el)
    C = npp._assemble(npp._rotate(T, em["c"]), n_el)
    K = npp._assemble(npp._rotate(T, em["k_p"] + em["k_f"]), n_el)
    return M, C, K


def _state_eigenvalues(M, C, K):
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    return sla.eigvals(A)


def test_free_end_terms_are_required_for_stability(props):
    """Without +mu_f v N^T N and +mu_f v^2 N^T N_x at x = L the pipe goes unstable at a few m/s.

    The reference assembled without them is unstable below 10 m/s; pipeflow's pipe
    is stable at 10 m/s and its matrices differ from that reference by exactly the
    two free-end entries. Both checks fail if pipeflow dropped the terms.
    """
    n_el = 10
    speeds = np.arange(0.5, 10.0 + 1e-9, 0.5)
    first_unstable = None
    for v in speeds:
        lam = _state_eigenvalues(*_reference_without_free_end(props, n_el, v))
        if np.any(growing(lam)):
            first_unstable = v
            break
    assert first_unstable is not None and first_unstable < 10.0

    p = paper_pipe(n_elements=n_el)
    lam = pf.eigenvalues(p, 10.0)
    assert not np.any(growing(lam)), lam[growing(lam)]
    lam = pf.eigenvalues(p, first_unstable)
    assert not np.any(growing(lam))

    v = 10.0
    M, C, K = pf.global_matrices(p, v, formulation="paper")
    Mr, Cr, Kr = _reference_without_free_end(props, n_el, v)
    tip_w, tip_th = 3 * n_el - 2, 3 * n_el - 1
    dC = np.zeros_like(C)
    dC[tip_w, tip_w] = MU_F * v
    dK = np.zeros_like(K)
    dK[tip_w, tip_th] = MU_F * v**2
    assert np.max(np.abs(M - Mr)) <= 1e-12 * np.max(np.abs(Mr))
    assert np.max(np.abs((C - Cr) - dC)) <= 1e-12 * np.max(np.abs(Cr))
    assert np.max(np.abs((K - Kr) - dK)) <= 1e-12 * np.max(np.abs(Kr))


# ---------------------------------------------------------------------------
# structural properties: global and element level
# ---------------------------------------------------------------------------


def test_global_mass_and_stiffness_structure():
    """M symmetric positive definite; at v = 0, C = 0 and K symmetric positive definite (clamped root)."""
    p = paper_pipe(n_elements=10)
    for v in (0.0, 22.0):
        M, _, _ = pf.global_matrices(p, v)
        assert np.max(np.abs(M - M.T)) <= 1e-14 * np.max(np.abs(M))
        assert np.linalg.eigvalsh(M).min() > 0
    M, C, K = pf.global_matrices(p, 0.0)
    assert np.all(C == 0)
    assert np.max(np.abs(K - K.T)) <= 1e-14 * np.max(np.abs(K))
    kmin = np.linalg.eigvalsh(K).min()
    assert kmin > 0
    # nothing is annihilated: no rigid-body mode survives the clamp
    for r in (np.tile([1.0, 0, 0], 10), np.tile([0, 1.0, 0], 10)):
        assert np.linalg.norm(K @ r) > 1e-6 * np.linalg.norm(K) * np.linalg.norm(r)


def _element_from_pipeflow(v: float, formulation: str = "paper", l: float = L / 10):
    """The 6x6 element matrices recovered from pf.global_matrices of 1- and 2-element pipes.

    With the root clamped, a 1-element pipe gives the element's node-2 block plus the
    free-end terms; a 2-element pipe adds the node-1 block (interior node) and the
    coupling blocks. The free-end terms (mu_f v at (w, w), mu_f v^2 at (w, theta) of
    the tip) are subtracted with their known values.
    """
    one = pf.global_matrices(paper_pipe(length=l, n_elements=1), v, formulation=formulation)
    two = pf.global_matrices(paper_pipe(length=2 * l, n_elements=2), v, formulation=formulation)
    tip = [np.zeros((3, 3)), np.zeros((3, 3)), np.zeros((3, 3))]
    if formulation == "paper":
        tip[1][1, 1] = MU_F * v
        tip[2][1, 2] = MU_F * v**2
    out = []
    for a1, a2, t in zip(one, two, tip, strict=False):
        np.testing.assert_allclose(a2[3:, 3:], a1, rtol=0, atol=1e-12 * np.max(np.abs(a2)) + 1e-300)
        e = np.zeros((6, 6))
        e[3:, 3:] = a1 - t
        e[:3, :3] = a2[:3, :3] - e[3:, 3:]
        e[:3, 3:] = a2[:3, 3:]
        e[3:, :3] = a2[3:, :3]
        out.append(e)
    return out  # m, c, k


def _hermite_blocks(l):
    """Textbook closed forms on (w1, th1, w2, th2): consistent mass / (mu l/420), EI l^3 stiffness,
    geometric stiffness int N_x^T N_x."""
    mass = l / 420 * np.array([[156, 22 * l, 54, -13 * l], [22 * l, 4 * l * l, 13 * l, -3 * l * l],
                               [54, 13 * l, 156, -22 * l], [-13 * l, -3 * l * l, -22 * l, 4 * l * l]])
    bend = 1 / l**3 * np.array([[12, 6 * l, -12, 6 * l], [6 * l, 4 * l * l, -6 * l, 2 * l * l],
                                [-12, -6 * l, 12, -6 * l], [6 * l, 2 * l * l, -6 * l, 4 * l * l]])
    geom = 1 / (30 * l) * np.array([[36, 3 * l, -36, 3 * l], [3 * l, 4 * l * l, -3 * l, -l * l],
                                    [-36, -3 * l, 36, -3 * l], [3 * l, -l * l, -3 * l, 4 * l * l]])
    return mass, bend, geom


def _embed(w4, u2):
    """6x6 on (u1, w1, th1, u2, w2, th2) from a 4x4 bending block and a 2x2 axial block."""
    e = np.zeros((6, 6))
    bi = [1, 2, 4, 5]
    e[np.ix_(bi, bi)] = w4
    e[np.ix_([0, 3], [0, 3])] = u2
    return e


def test_element_matrices_recovered_from_pipeflow():
    """Element level: mass and pipe stiffness symmetric and equal to the textbook forms,
    rigid-body modes in the null space of the pipe stiffness, fluid damping skew-symmetric,
    and the element fluid stiffness with its boundary terms is -mu_f v^2 int N_x^T N_x."""
    l = L / 10
    mass, bend, geom = _hermite_blocks(l)
    m_ref = MU * (_embed(mass, l / 6 * np.array([[2.0, 1.0], [1.0, 2.0]])))
    k_ref = _embed(EI_EXACT * bend, EA / l * np.array([[1.0, -1.0], [-1.0, 1.0]]))

    m0, c0, k0 = _element_from_pipeflow(0.0)
    assert np.max(np.abs(m0 - m_ref)) <= 1e-12 * np.max(np.abs(m_ref))
    assert np.max(np.abs(k0 - k_ref)) <= 1e-12 * np.max(np.abs(k_ref))
    assert np.max(np.abs(m0 - m0.T)) == 0 or np.max(np.abs(m0 - m0.T)) <= 1e-14 * np.max(np.abs(m0))
    assert np.max(np.abs(k0 - k0.T)) <= 1e-14 * np.max(np.abs(k0))
    assert np.linalg.eigvalsh(m0).min() > 0
    assert np.all(c0 == 0)
    rigid = np.array([[1.0, 0, 0, 1.0, 0, 0],      # axial translation
                      [0, 1.0, 0, 0, 1.0, 0],      # transverse translation
                      [0, 0, 1.0, 0, l, 1.0]]).T   # rotation about node 1
    assert np.max(np.abs(k0 @ rigid)) <= 1e-12 * np.max(np.abs(k0))
    ev = np.linalg.eigvalsh(k0)
    assert np.sum(np.abs(ev) <= 1e-10 * ev.max()) == 3  # exactly the three rigid-body modes

    v = 22.0
    m, c, k = _element_from_pipeflow(v)
    assert np.max(np.abs(m - m0)) <= 1e-14 * np.max(np.abs(m0))
    assert np.max(np.abs(c)) > 0
    assert np.max(np.abs(c + c.T)) <= 1e-12 * np.max(np.abs(c))
    kf = k - k0
    kf_ref = -MU_F * v**2 * _embed(geom, np.zeros((2, 2)))
    assert np.max(np.abs(kf - kf_ref)) <= 1e-12 * np.max(np.abs(kf_ref))


# ---------------------------------------------------------------------------
# axial modes
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("n_elements", [10, 40])
@pytest.mark.parametrize("v", [22.0, 30.0])
def test_axial_modes_decay_with_the_flow_and_never_grow(n_elements, v):
    """The axial modes are decoupled from the bending ones and damped by the fluid's axial
    Coriolis term: every one decays (at v = 0 they are neutral), the slowest at the
    continuum rod's rate (see test_axial_modes_decay_at_the_continuum_rate_of_the_axial_coriolis_term)."""
    m = pf.modes(paper_pipe(n_elements=n_elements), v)
    ax = m.eigenvalues[m.is_axial]
    assert ax.size == n_elements
    assert np.all(ax.real < -REL_NEUTRAL * np.abs(ax))
    ax0 = pf.modes(paper_pipe(n_elements=n_elements), 0.0)
    assert np.all(np.abs(ax0.eigenvalues[ax0.is_axial].real) <= REL_NEUTRAL * np.abs(ax0.eigenvalues[ax0.is_axial]))
    # above the critical speed the growing modes are bending modes only
    assert np.any(growing(m.eigenvalues))
    assert not np.any(growing(m.eigenvalues) & m.is_axial)


def test_axial_modes_never_trigger_the_critical_speed(continuum_exact):
    """Below the bending flutter speed no instability is found, although axial modes exist at every v."""
    p = paper_pipe(n_elements=40)
    v_below = 0.99 * continuum_exact["v_cr"]
    with pytest.raises(pf.NoInstabilityError):
        pf.flutter(p, v_max=v_below)
    fl = pf.flutter(p, v_max=30.0)
    assert fl.flow_speed == pytest.approx(continuum_exact["v_cr"], rel=1e-4)
    m = pf.modes(p, fl.flow_speed + 1e-3)
    g = growing(m.eigenvalues)
    assert g.sum() == 1 and not m.is_axial[g][0]


# ---------------------------------------------------------------------------
# bad input
# ---------------------------------------------------------------------------

_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*(?:[eE][-+]?\d+)?|nan|inf)", re.IGNORECASE)


def _message_has_value(msg: str, value: float) -> bool:
    for tok in _NUMBER.findall(msg):
        x = float(tok)
        if (math.isnan(value) and math.isnan(x)) or x == value:
            return True
    return False


def _check_error(exc_info, name: str, value, expected_range: str) -> None:
    msg = str(exc_info.value)
    assert isinstance(exc_info.value, ValueError)
    assert name in msg, msg
    assert expected_range in msg, msg
    # the value itself, not a digit of the range (e.g. the 0 of "> 0")
    assert _message_has_value(msg.replace(expected_range, " "), float(value)), msg


_POSITIVE = ["youngs_modulus", "length", "outer_diameter", "wall_thickness", "pipe_density"]


@pytest.mark.parametrize("name", _POSITIVE)
@pytest.mark.parametrize("value", [0.0, -1.0, math.nan, math.inf, -math.inf])
def test_bad_positive_property(name, value):
    with pytest.raises(pf.InvalidParameterError) as ei:
        paper_pipe(**{name: value})
    _check_error(ei, name, value, "> 0")


@pytest.mark.parametrize("value", [-1.0, -1e-12, math.nan, math.inf])
def test_bad_fluid_density(value):
    with pytest.raises(pf.InvalidParameterError) as ei:
        paper_pipe(fluid_density=value)
    _check_error(ei, "fluid_density", value, ">= 0")


def test_empty_pipe_is_accepted():
    p = paper_pipe(fluid_density=0.0)
    assert p.fluid_mass_per_length == 0.0 and p.mass_ratio == 0.0
    # no fluid, no fluid forces: Euler-Bernoulli with the pipe mass only, never unstable
    exact = an.cantilever_bending_frequencies_hz(EI_EXACT, MU_P, L, 3)
    fe = np.sort(pf.modes(p, 5.0).bending.frequency)[:3]
    np.testing.assert_allclose(fe, exact, rtol=1e-3)
    with pytest.raises(pf.NoInstabilityError):
        pf.flutter(p, v_max=100.0)


@pytest.mark.parametrize("value", [D / 2, 0.6 * D, D])
def test_wall_thickness_at_least_outer_radius(value):
    with pytest.raises(pf.InvalidParameterError) as ei:
        paper_pipe(wall_thickness=value)
    _check_error(ei, "wall_thickness", value, "outer_diameter/2")


@pytest.mark.parametrize("value", [0, 10001, -1])
def test_bad_n_elements(value):
    with pytest.raises(pf.InvalidParameterError) as ei:
        paper_pipe(n_elements=value)
    _check_error(ei, "n_elements", value, "[1, 10000]")


def test_n_elements_limits_accepted():
    assert paper_pipe(n_elements=1).n_elements == 1
    assert paper_pipe(n_elements=10000).n_elements == 10000


@pytest.mark.parametrize("func", [pf.eigenvalues, pf.modes, pf.natural_frequencies, pf.global_matrices])
@pytest.mark.parametrize("value", [-1.0, -1e-9, math.nan, math.inf])
def test_bad_flow_speed(func, value):
    with pytest.raises(pf.InvalidParameterError) as ei:
        func(paper_pipe(), value)
    _check_error(ei, "flow_speed", value, ">= 0")


def test_no_instability_below_v_max():
    with pytest.raises(pf.NoInstabilityError) as ei:
        pf.flutter(paper_pipe(), v_max=5.0)
    assert isinstance(ei.value, ValueError)
    msg = str(ei.value)
    assert "v_max" in msg and _message_has_value(msg, 5.0), msg
    with pytest.raises(pf.NoInstabilityError):
        pf.critical_flow_speed(paper_pipe(), v_max=5.0)


@pytest.mark.parametrize("value", [0.0, -1.0, math.nan])
def test_bad_v_max(value):
    with pytest.raises(pf.InvalidParameterError) as ei:
        pf.flutter(paper_pipe(), v_max=value)
    _check_error(ei, "v_max", value, "> 0")


# ---------------------------------------------------------------------------
# eigenvalue loci (Argand diagram data)
# ---------------------------------------------------------------------------


def _continuum_unstable_branches(beta: float, u_max: float, du: float = 0.1, n_modes: int = 4):
    """For each continuum mode tracked by continuity from u = 0 (Chebyshev collocation of
    analytic.py, Hungarian matching between steps), the u values where it starts to grow."""
    us = np.arange(0.0, u_max + 0.5 * du, du)
    prev, hist = None, []
    for u in us:
        w = an.collocation_frequencies(u, beta, 32, 250.0)
        w = w[np.argsort(w.real)]
        if prev is None:
            cur = w[:n_modes]
        else:
            pool = w[: n_modes + 6]
            r, c = linear_sum_assignment(np.abs(prev[:, None] - pool[None, :]))
            cur = pool[c[np.argsort(r)]]
        hist.append(cur)
        prev = cur
    hist = np.array(hist)
    grow = hist.imag < -REL_NEUTRAL * np.abs(hist)  # eta ~ exp(i omega tau): Im omega < 0 grows
    return [us[1:][np.diff(grow[:, k].astype(int)) != 0] for k in range(n_modes)]


@pytest.mark.parametrize(
    "case",
    [
        pytest.param(("paper", None, 10), id="paper-pipe-beta0.484"),
        pytest.param(("beta", 0.2, 20), id="beta0.2"),
    ],
)
def test_eigenvalue_loci_one_sign_change_at_critical_speed(case, continuum_exact):
    """Loci over 0..30 m/s: shape (m, k); exactly one tracked mode changes sign, once, stable ->
    unstable, in the speed interval that holds the continuum critical speed. The index of that
    mode equals the one found by tracking the continuum roots from u = 0.

    For beta = 0.2 it is the second mode (Paidoussis Fig. 3.27). For the paper's pipe
    (beta = 0.484) it is the third mode counted at v = 0 (both in the FE loci and in the
    continuum tracking).
    """
    kind, beta, n_el = case
    if kind == "paper":
        p = paper_pipe(n_elements=n_el)
        beta = an.mass_ratio(MU_F, MU_P)
        u_cr = continuum_exact["u_cr"]
    else:
        p = beta_pipe(beta, n_el)
        u_cr = an.critical_flow_velocity(beta)[0]
    v_cr = an.u_to_v(u_cr, EI_EXACT, MU_F, L)
    speeds = np.linspace(0.0, 30.0, 61)
    loci = pf.eigenvalue_loci(p, speeds, n_modes=4)
    assert loci.eigenvalues.shape == (61, 4)
    np.testing.assert_array_equal(loci.flow_speed, speeds)

    g = growing(loci.eigenvalues)
    changes = [np.nonzero(np.diff(g[:, k].astype(int)))[0] for k in range(4)]
    switching = [k for k in range(4) if changes[k].size]
    assert len(switching) == 1, changes
    k = switching[0]
    assert changes[k].size == 1, changes
    i = changes[k][0]
    assert not g[i, k] and g[i + 1, k]
    assert speeds[i] < v_cr <= speeds[i + 1]

    u_max = an.v_to_u(30.0, EI_EXACT, MU_F, L)
    branches = _continuum_unstable_branches(beta, u_max)
    cont = [j for j in range(4) if branches[j].size]
    assert cont == [k], (cont, k)
    assert branches[k][0] == pytest.approx(u_cr, abs=0.1)  # continuum scan step
    if kind == "beta":
        assert k == 1  # the second mode, as in Paidoussis Fig. 3.27
