"""An axial end load P at the free end (compressive > 0), dead or follower, in the
linear model, against independent numbers.

* No flow, no damping: Euler's dead-load column buckles at p = P L²/EI = π²/4
  (divergence), Beck's follower-load column flutters at p = 20.051 (Beck 1952); a little
  Kelvin–Voigt damping lowers Beck's load (the destabilisation paradox, Ziegler 1952).
* With flow: the critical flow speed against the continuum pipe
  η'''' + (u² + p) η'' + 2√β u η̇' + η̈ = 0, η(0) = η'(0) = 0, η''(1) = 0 and
  η'''(1) + p η'(1) = 0 (dead) or η'''(1) = 0 (follower), whose characteristic
  determinant is exact through the transfer matrix of the constant-coefficient system.
"""

from __future__ import annotations

import math

import numpy as np
import pipeflow as pf
import pytest
import scipy.linalg as sla
from pipeflow.simulation import initial_state

N = 20
BETA = 0.2


def column(p: float, kind: str, alpha: float = 0.0) -> pf.Pipe:
    return pf.Pipe.dimensionless(BETA, alpha=alpha, n_elements=N, p=p, end_load_kind=kind)


def max_growth(pipe: pf.Pipe, v: float = 0.0) -> float:
    lam = pf.eigenvalues(pipe, v)
    return float(np.max(lam.real - 1e-9 * np.abs(lam)))


def bisect_load(kind: str, a: float, b: float, alpha: float = 0.0) -> float:
    assert max_growth(column(a, kind, alpha)) <= 0.0 < max_growth(column(b, kind, alpha))
    while b - a > 1e-10 * b:
        m = 0.5 * (a + b)
        if max_growth(column(m, kind, alpha)) > 0.0:
            b = m
        else:
            a = m
    return 0.5 * (a + b)


def test_euler_dead_load_buckles_by_divergence_at_a_quarter_pi_squared() -> None:
    p = bisect_load("dead", 1.0, 4.0)
    assert p == pytest.approx(math.pi**2 / 4, rel=1e-4)
    lam = pf.eigenvalues(column(1.001 * p, "dead"), 0.0)
    worst = lam[np.argmax(lam.real)]
    assert abs(worst.imag) < 1e-6 * abs(worst)


def test_beck_follower_load_flutters_at_20_05() -> None:
    p = bisect_load("follower", 15.0, 25.0)
    assert p == pytest.approx(20.051, rel=1e-4)
    lam = pf.eigenvalues(column(1.001 * p, "follower"), 0.0)
    assert lam[np.argmax(lam.real)].imag > 1.0


def test_kelvin_voigt_damping_lowers_the_follower_critical_load() -> None:
    undamped = bisect_load("follower", 15.0, 25.0)
    damped = bisect_load("follower", 5.0, 25.0, alpha=1e-3)
    assert damped < 0.95 * undamped


def test_end_load_options_are_checked_and_kept() -> None:
    assert pf._core.END_LOAD_KINDS == ("dead", "follower")
    pipe = pf.Pipe.lin_tsai_1997(end_load=2.0, end_load_kind="follower")
    assert pipe.end_load_parameter == pytest.approx(2.0 * pipe.length**2 / pipe.bending_stiffness)
    assert pf.Pipe(**pipe.to_dict()) == pipe
    with pytest.raises(pf.InvalidParameterError, match="end_load_kind"):
        pf.Pipe.lin_tsai_1997(end_load_kind="sideways")
    with pytest.raises(pf.InvalidParameterError, match="end_load"):
        pf.Pipe.lin_tsai_1997(end_load=math.inf)


# ---- the continuum pipe with an end load ------------------------------------------


def determinant(omega: complex, u: float, p: float, kind: str) -> complex:
    """The characteristic function of the module docs, η ∝ e^{iωτ}: y = (η, η', η'', η'''),
    y' = A y, y(0) = (0, 0, a, b), and the two free-end conditions on Φ = expm(A)."""
    A = np.zeros((4, 4), dtype=complex)
    A[0, 1] = A[1, 2] = A[2, 3] = 1.0
    A[3, 0] = omega**2
    A[3, 1] = -2j * omega * u * math.sqrt(BETA)
    A[3, 2] = -(u * u + p)
    phi = sla.expm(A)
    shear = phi[3, 2:4] + (p * phi[1, 2:4] if kind == "dead" else 0.0)
    return complex(phi[2, 2] * shear[1] - phi[2, 3] * shear[0])


def newton_root(f, w: complex) -> complex:
    for _ in range(60):
        h = 1e-7 * max(1.0, abs(w))
        step = f(w) / ((f(w + h) - f(w - h)) / (2 * h))
        w -= step
        if abs(step) < 1e-13 * max(1.0, abs(w)):
            return w
    raise AssertionError(f"Newton did not converge from {w}")


def continuum_critical_speed(u0: float, p: float, kind: str, pipe: pf.Pipe) -> float:
    """The continuum's u where the least stable mode near u0 crosses Im ω = 0 (secant on
    u, each ω a root of the exact determinant started from the FE eigenvalue)."""
    lam = pf.eigenvalues(pipe, u0 / math.sqrt(BETA))
    guess = complex(-1j * lam[np.argmax(lam.real - 1e-9 * np.abs(lam))])

    def im_omega(u: float) -> float:
        nonlocal guess
        guess = newton_root(lambda w: determinant(w, u, p, kind), guess)
        return guess.imag

    a, b = u0 * (1 - 1e-3), u0 * (1 + 1e-3)
    fa, fb = im_omega(a), im_omega(b)
    for _ in range(50):
        c = b - fb * (b - a) / (fb - fa)
        a, fa, b, fb = b, fb, c, im_omega(c)
        if abs(b - a) < 1e-12 * b:
            return b
    raise AssertionError("secant did not converge")


@pytest.mark.parametrize(("kind", "p"), [("dead", 1.0), ("dead", -3.0), ("follower", 5.0), ("follower", -5.0)])
def test_critical_flow_speed_under_an_end_load_matches_the_continuum(kind: str, p: float) -> None:
    pipe = column(p, kind)
    assert pipe.end_load_parameter == pytest.approx(p, rel=1e-12)
    u_fe = pipe.dimensionless_speed(pf.critical_flow_speed(pipe))
    u_exact = continuum_critical_speed(u_fe, p, kind, pipe)
    assert u_fe == pytest.approx(u_exact, rel=2e-4)



# ---- statics ----------------------------------------------------------------------


def slender(p: float, kind: str = "dead", n_elements: int = 40) -> pf.Pipe:
    """A pipe with EI = 1 N·m², L = 1 m, no fluid, and an axial stiffness EA ≈ 1.5e7 EI/L²
    (nearly inextensible, as the elastica), under an end load p."""
    d, t = 1e-3, 4e-4
    area = math.pi * t * (d - t)
    di = d - 2 * t
    inertia = math.pi * t * (d - t) * (d * d + di * di) / 16.0
    return pf.Pipe(youngs_modulus=1.0 / inertia, length=1.0, outer_diameter=d, wall_thickness=t,
                   pipe_density=1.0 / area, fluid_density=0.0, n_elements=n_elements, end_load=p,
                   end_load_kind=kind)


@pytest.mark.parametrize("p", [2.0, -3.0])
def test_static_deflection_under_a_dead_end_load_and_a_small_tip_force_is_the_beam_column(p: float) -> None:
    # EI w'''' + P w'' = 0, w''(L) = 0, EI w'''(L) + P w'(L) = F: the tip deflection
    # w_L = F (tan kL − kL)/(P k), k = √(P/EI) (tensile: F (kL − tanh kL)/(|P| k))
    pipe = slender(p)
    force = 1e-7
    k = math.sqrt(abs(p))
    exact = force * (math.tan(k) - k) / (p * k) if p > 0 else force * (k - math.tanh(k)) / (-p * k)
    w = pf.static_deflection(pipe, force)[-1, 1]
    assert w == pytest.approx(exact, rel=1e-3)


def elastica(ratio: float) -> tuple[float, float, float]:
    """The cantilever elastica under a dead end load P = ratio · π²EI/(4L²): tip angle α
    with k = sin(α/2) and K(k) = √p, tip position x_L = L (2E(k)/K(k) − 1), w_L = 2kL/K(k)
    (Timoshenko & Gere 1961, §2.7)."""
    from scipy.optimize import brentq
    from scipy.special import ellipe, ellipk

    sqrt_p = math.sqrt(ratio) * math.pi / 2
    m = brentq(lambda m: ellipk(m) - sqrt_p, 0.0, 1.0 - 1e-15, xtol=1e-15, rtol=1e-15)
    k = math.sqrt(m)
    return 2 * math.asin(k), 2 * ellipe(m) / ellipk(m) - 1, 2 * k / ellipk(m)


@pytest.mark.parametrize("ratio", [1.1, 1.5, 2.0, 4.0])
def test_post_buckled_shape_under_a_dead_end_load_is_the_elastica(ratio: float) -> None:
    # from the straight pipe with a small imperfection: a transverse tip force of 1e-6 EI/L²
    alpha, x_tip, w_tip = elastica(ratio)
    pipe = slender(ratio * math.pi**2 / 4)
    u_l, w_l, theta_l = pf.static_deflection(pipe, 1e-6)[-1]
    assert theta_l == pytest.approx(alpha, abs=1e-3)
    assert 1.0 + u_l == pytest.approx(x_tip, abs=1e-3)
    assert w_l == pytest.approx(w_tip, abs=1e-3)


@pytest.mark.parametrize("ratio", [1.1])
def test_post_buckled_shape_is_the_tip_w_whose_reaction_vanishes(ratio: float) -> None:
    # the same equilibrium through the static start: the tip w whose held-tip reaction
    # vanishes (the bracket about the elastica only brackets the root of the FE reaction)
    from scipy.optimize import brentq

    alpha, _, w_tip = elastica(ratio)
    pipe = slender(ratio * math.pi**2 / 4)
    w = brentq(lambda w: initial_state(pipe, w)[0], 0.7 * w_tip, 1.05 * w_tip, xtol=1e-13)
    theta_l = initial_state(pipe, w)[1][-1]
    assert theta_l == pytest.approx(alpha, abs=1e-3)
    assert w == pytest.approx(w_tip, abs=1e-3)


# ---- the load search --------------------------------------------------------------


@pytest.mark.parametrize(("kind", "p_exact", "how"), [("dead", math.pi**2 / 4, "divergence"),
                                                      ("follower", 20.051, "flutter")])
def test_critical_load_at_rest_is_euler_and_beck(kind: str, p_exact: float, how: str) -> None:
    found = pf.critical_load(column(0.0, kind), 0.0)
    assert found.p == pytest.approx(p_exact, rel=1e-4)
    assert found.kind == how
    assert (found.frequency > 0) == (how == "flutter")
    pipe = column(0.0, kind)
    assert found.end_load == pytest.approx(found.p * pipe.bending_stiffness / pipe.length**2)


@pytest.mark.parametrize(("kind", "p"), [("dead", 1.0), ("follower", 5.0)])
def test_critical_load_with_flow_is_the_continuums(kind: str, p: float) -> None:
    # at the continuum's critical speed for the end load p, the search finds p
    pipe = column(p, kind)
    u_fe = pipe.dimensionless_speed(pf.critical_flow_speed(pipe))
    u_exact = continuum_critical_speed(u_fe, p, kind, pipe)
    found = pf.critical_load(column(0.0, kind), u_exact / math.sqrt(BETA))
    assert found.p == pytest.approx(p, rel=1e-3)
    assert found.kind == "flutter"


def test_critical_load_errors_name_the_argument() -> None:
    with pytest.raises(pf.NoInstabilityError):
        pf.critical_load(column(0.0, "dead"), 0.0, p_max=2.0)
    with pytest.raises(pf.InvalidParameterError, match="flow_speed"):
        pf.critical_load(column(0.0, "dead"), 20.0)
    with pytest.raises(pf.InvalidParameterError, match="resolution"):
        pf.critical_load(column(0.0, "dead"), 0.0, resolution=0.0)
