"""Checks that the analytic references in ``tests/analytic.py`` reproduce published values.

These tests check the reference solutions themselves, so that the
finite-element code can later be compared against trusted numbers. They do
not import ``pipeflow``.

Anchors and where they come from:

* Euler-Bernoulli cantilever roots of cos x cosh x = -1: 1.87510, 4.69409,
  7.85476, 10.99554, 14.13717 (Blevins).
* Beck's column: P_cr L^2/EI = 20.05, so u = sqrt(P) = 4.478 (Beck 1952;
  Paidoussis 1998, Section 3.5).
* Gregory & Paidoussis (1966), as reported in Paidoussis (1998) Section 3.5.2
  (Figs. 3.27-3.30):
  - beta = 0.2: flutter in the second mode at u_cf ~ 5.6;
  - beta = 0.295: stability is lost, regained and lost again for 7 < u < 8.2
    (about 7.3 / 7.9 / 8.2);
  - beta near 0.69: u_cf jumps from about 11 to about 12.8.
* Elastica of a cantilever under a transverse dead tip load (Bisshopp &
  Drucker 1945), for PL^2/EI = 1, 2, 5, 10.
* Lin & Tsai (1997) Section 4: v_cr = 21.2 m/s for their pipe.

Everything is dimensionless unless stated; flow speeds are in m/s.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

import analytic as an  # noqa: E402

# Lin & Tsai (1997), Section 4 (SI units)
PAPER = dict(
    youngs_modulus=2.5217e8,
    length=0.6858,
    outer_diameter=9.525e-3,
    wall_thickness=1.5875e-3,
    pipe_density=852.59,
    fluid_density=1000.0,
)


# ---------------------------------------------------------------------------
# Euler-Bernoulli cantilever, axial rod
# ---------------------------------------------------------------------------


def test_euler_bernoulli_roots_published_values():
    roots = an.euler_bernoulli_cantilever_roots(5)
    expected = [1.87510, 4.69409, 7.85476, 10.99554, 14.13717]
    np.testing.assert_allclose(roots, expected, atol=5e-6, rtol=0)


def test_euler_bernoulli_roots_satisfy_equation_and_asymptote():
    roots = an.euler_bernoulli_cantilever_roots(12)
    # cos x cosh x + 1 = 0, written in a form that does not overflow
    np.testing.assert_allclose(np.cos(roots) + 1 / np.cosh(roots), 0.0, atol=1e-14)
    assert np.all(np.diff(roots) > 2.5)
    # the roots approach (2i - 1) pi / 2 from alternating sides
    asym = (2 * np.arange(1, 13) - 1) * np.pi / 2
    np.testing.assert_allclose(roots[5:], asym[5:], atol=1e-6)


def test_bending_and_axial_frequency_formulas():
    EI, m, L = 2.0, 3.0, 1.5
    f = an.cantilever_bending_frequencies_hz(EI, m, L, 3)
    bl = an.euler_bernoulli_cantilever_roots(3)
    np.testing.assert_allclose(f, bl**2 / (2 * np.pi * L**2) * np.sqrt(EI / m), rtol=1e-15)
    assert f[0] == pytest.approx(1.8751040687**2 / (2 * np.pi * L**2) * np.sqrt(EI / m), rel=1e-9)
    EA = 7.0
    fa = an.axial_rod_frequencies_hz(EA, m, L, 3)
    c = np.sqrt(EA / m)
    np.testing.assert_allclose(fa, [c / (4 * L), 3 * c / (4 * L), 5 * c / (4 * L)], rtol=1e-15)


# ---------------------------------------------------------------------------
# Helpers
# ---------------------------------------------------------------------------


def test_velocity_conversions_round_trip():
    EI, mu_f, L = 0.0818, 0.0317, 0.6858
    u = an.v_to_u(21.2, EI, mu_f, L)
    assert u == pytest.approx(21.2 * L * math.sqrt(mu_f / EI), rel=1e-15)
    assert an.u_to_v(u, EI, mu_f, L) == pytest.approx(21.2, rel=1e-14)


@pytest.mark.parametrize("beta", [0.05, 0.2, 0.295, 0.5, 0.9])
def test_densities_for_beta_gives_beta_back(beta):
    D, t = PAPER["outer_diameter"], PAPER["wall_thickness"]
    rho_p = an.densities_for_beta(beta, D, t, fluid_density=1000.0)
    r_o, r_i = D / 2, D / 2 - t
    mu_f = 1000.0 * np.pi * r_i**2
    mu_p = rho_p * np.pi * (r_o**2 - r_i**2)
    assert an.mass_ratio(mu_f, mu_p) == pytest.approx(beta, rel=1e-13)


def test_paper_mass_ratio_and_inertias():
    D, t = PAPER["outer_diameter"], PAPER["wall_thickness"]
    beta_paper = an.pipe_critical_flow_speed(**PAPER)["beta"]
    assert beta_paper == pytest.approx(0.48409, abs=1e-5)
    assert an.densities_for_beta(beta_paper, D, t) == pytest.approx(PAPER["pipe_density"], rel=1e-12)
    I_exact = an.annulus_second_moment(D, t)
    I_thin = an.thin_wall_second_moment(D, t)
    assert I_exact == pytest.approx(np.pi / 4 * ((D / 2) ** 4 - (D / 2 - t) ** 4), rel=1e-14)
    assert I_thin < I_exact  # the thin-wall formula underestimates a thick wall (t/D = 1/6)


# ---------------------------------------------------------------------------
# Characteristic determinant: two formulations, signs, degenerate roots
# ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    "omega,u,beta",
    [(3.5 + 0.2j, 0.0, 0.2), (10 + 1j, 3.0, 0.2), (40 - 2j, 6.0, 0.5), (0.3 + 0.01j, 2.0, 0.2), (15j, 7.0, 0.3)],
)
def test_root_and_transfer_matrix_determinants_agree(omega, u, beta):
    z = an.dispersion_roots(omega, u, beta)
    poly = z**4 - u**2 * z**2 - 2 * np.sqrt(beta) * u * omega * z - omega**2
    np.testing.assert_allclose(poly, 0, atol=1e-10 * max(1, abs(omega)) ** 2)
    a = an.characteristic_determinant(omega, u, beta)
    b = an.transfer_determinant(omega, u, beta)
    assert abs(a - b) < 1e-9 * abs(b)


def test_determinant_is_continuous_through_degenerate_roots():
    # omega = 0 with u > 0 gives the double root z = 0, where the Vandermonde
    # factor of the root form vanishes
    u, beta = 3.0, 0.2
    at0 = an.characteristic_determinant(0.0, u, beta)
    near = an.characteristic_determinant(1e-5, u, beta)
    assert np.isfinite(at0) and abs(at0) > 0.1
    assert abs(at0 - near) < 1e-4 * abs(at0)


def test_coriolis_damping_sign_small_u():
    """First-order perturbation: Im omega_i = 2 u sqrt(beta) for every cantilever mode.

    The beam modes are normalised so that int phi^2 = 1, which gives phi(1)^2 = 4.
    The test checks the sign and the factor 2 of the Coriolis term, and so the
    e^{i omega tau} convention: with a wrong sign every mode would grow at small u.
    """
    u, beta = 1e-3, 0.2
    w = an.complex_frequencies(u, beta, 5)
    np.testing.assert_allclose(w.imag, 2 * u * np.sqrt(beta), rtol=1e-3)
    np.testing.assert_allclose(w.real, an.euler_bernoulli_cantilever_roots(5) ** 2, rtol=1e-5)


@pytest.mark.parametrize("beta", [0.0, 0.2, 0.5])
def test_u0_frequencies_equal_euler_bernoulli(beta):
    w = an.complex_frequencies(0.0, beta, 5)
    bl2 = an.euler_bernoulli_cantilever_roots(5) ** 2
    np.testing.assert_allclose(w.real, bl2, rtol=1e-11)
    np.testing.assert_allclose(w.imag, 0.0, atol=1e-9)


@pytest.mark.parametrize("u", [3.0, 6.0, 7.0, 8.6, 10.0])
def test_collocation_and_determinant_roots_agree(u):
    """Two independent routes to the spectrum, at beta = 0.2, including overdamped roots (u = 7).

    The routes are (i) Newton on the exact determinant and (ii) Chebyshev
    collocation of the PDE itself, without the exp(i z xi) ansatz.
    """
    beta = 0.2
    polished = an.complex_frequencies(u, beta, 4)
    raw = an.collocation_frequencies(u, beta, n_points=40)
    for w in polished:
        assert np.min(np.abs(raw - w)) < 1e-6 * abs(w)
        assert abs(an.transfer_determinant(w, u, beta)) < 1e-8 * abs(an.transfer_determinant(w + 0.5, u, beta))


# ---------------------------------------------------------------------------
# Beck's column
# ---------------------------------------------------------------------------


def test_beck_critical_load():
    P, w = an.beck_critical_load()
    assert P == pytest.approx(20.05, abs=0.01)
    assert math.sqrt(P) == pytest.approx(4.478, abs=1e-3)
    u, w2 = an.critical_flow_velocity(0.0)
    assert u == pytest.approx(math.sqrt(P), rel=1e-15) and w2 == w
    # the coalescence is a double root of the characteristic function
    F = lambda x: an.characteristic_determinant(x, u, 0.0)  # noqa: E731
    assert abs(F(w)) < 1e-9 * abs(F(w + 1.0))
    # by collocation (independently): two real frequencies just below P_cr,
    # a complex pair just above
    below = an.collocation_frequencies(math.sqrt(P * (1 - 1e-4)), 0.0)
    above = an.collocation_frequencies(math.sqrt(P * (1 + 1e-4)), 0.0)
    below = below[np.argsort(below.real)][:2]
    above = above[np.argsort(above.real)][:2]
    assert np.max(np.abs(below.imag)) < 1e-6
    assert np.min(np.abs(above.imag)) > 1e-3
    np.testing.assert_allclose(above.real, w, rtol=1e-3)


# ---------------------------------------------------------------------------
# Gregory & Paidoussis cantilevered pipe
# ---------------------------------------------------------------------------


def test_beta_02_critical_flow_velocity():
    u_cr, w_cr = an.critical_flow_velocity(0.2)
    assert u_cr == pytest.approx(5.6, abs=0.1)
    # the root crosses the real axis: its Im changes sign across u_cr
    for du, sign in [(-1e-8, +1), (+1e-8, -1)]:
        u = u_cr * (1 + du)
        w = an.refine_frequency(w_cr, u, 0.2)
        assert np.sign(w.imag) == sign
    # no other loss of stability before it
    assert an.stability_boundaries(0.2, 5.5) == []


def test_critical_flow_velocity_independent_of_scan_grid():
    a = an.critical_flow_velocity(0.2)
    b = an.critical_flow_velocity(0.2, du=0.0437)
    assert a[0] == pytest.approx(b[0], rel=1e-10)
    assert a[1] == pytest.approx(b[1], rel=1e-9)


def test_beta_0295_s_shaped_boundaries():
    events = an.stability_boundaries(0.295, 9.0)
    kinds = [k for _, k in events]
    assert kinds == ["lost", "regained", "lost"]
    for (u, _), ref in zip(events, [7.3, 7.9, 8.2], strict=False):
        assert u == pytest.approx(ref, abs=0.1)
    assert an.critical_flow_velocity(0.295)[0] == pytest.approx(events[0][0], rel=1e-12)


def test_beta_02_fourth_mode_loop():
    """Paidoussis (1998): for beta = 0.2 a fourth-mode Hopf at u ~ 13, then a loop for 13 < u < 15."""
    ev = [e for e in an.mode_crossings(0.2, 15.5) if e[0] > 6]
    assert [k for _, _, k in ev] == ["lost", "regained", "lost"]
    assert 13.0 < ev[0][0] < 14.0
    assert ev[-1][0] < 15.0


def test_jump_in_critical_velocity_near_beta_069():
    """Paidoussis (1998): near beta = 0.69 the critical velocity jumps from about 11 to about 12.8."""
    assert an.critical_flow_velocity(0.69)[0] == pytest.approx(11.0, abs=0.2)
    assert an.critical_flow_velocity(0.70)[0] == pytest.approx(12.8, abs=0.2)


def test_paper_pipe_critical_speed():
    exact = an.pipe_critical_flow_speed(**PAPER, inertia="annulus")
    thin = an.pipe_critical_flow_speed(**PAPER, inertia="thin")
    assert exact["u_cr"] == thin["u_cr"]  # beta is the same, only EI changes
    assert exact["v_cr"] == pytest.approx(21.6, abs=0.05)
    assert thin["v_cr"] == pytest.approx(21.2, abs=0.05)  # Lin & Tsai (1997): 21.2 m/s
    # Lin & Tsai: the ~10 Hz peak is the second mode that flutters
    assert 9.0 < exact["f_cr_hz"] < 11.0


# ---------------------------------------------------------------------------
# Elastica
# ---------------------------------------------------------------------------

ELASTICA = [  # alpha = PL^2/EI, tip deflection / L, horizontal shortening / L
    (1.0, 0.30172, 0.05643),
    (2.0, 0.49346, 0.16064),
    (5.0, 0.71379, 0.38763),
    (10.0, 0.81061, 0.55500),
]


@pytest.mark.parametrize("alpha,delta,shortening", ELASTICA)
def test_elastica_published_values(alpha, delta, shortening):
    d, s = an.elastica_tip(alpha)
    assert d == pytest.approx(delta, abs=2e-5)
    assert s == pytest.approx(shortening, abs=2e-5)


@pytest.mark.parametrize("alpha", [0.3, 1.0, 5.0, 10.0])
def test_elastica_elliptic_matches_shooting(alpha):
    np.testing.assert_allclose(an.elastica_tip(alpha), an.elastica_tip_shooting(alpha), atol=1e-10)


def test_elastica_small_load_limit():
    alpha = 1e-3
    d, s = an.elastica_tip(alpha)
    assert d == pytest.approx(alpha / 3, rel=1e-5)  # linear theory PL^3/3EI
    assert s == pytest.approx(alpha**2 / 15, rel=1e-3)  # (1/2) int w'^2 with the linear shape
