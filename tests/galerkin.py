"""A continuum Galerkin solver of the linear pipe, independent of the finite elements.

The dimensionless equation (Païdoussis 1998, *Fluid–Structure Interactions* vol. 1,
§3.3, eq. (3.38) with §3.5.6 for the Kelvin–Voigt term), ξ = x/L, τ the dimensionless
time, primes d/dξ::

    η'''' + α η̇'''' + [u² − γ(1 − ξ)] η'' + γ η' + 2u√β η̇' + η̈ = 0,
    η(0) = η'(0) = 0,

γ = (μp+μf) g L³/EI (> 0 hanging, < 0 standing), α = (E*/E) √(EI/((μp+μf)L⁴)),
with a tip mass r = M_tip/((μp+μf)L) and rotary inertia j = J_tip/((μp+μf)L³) at ξ = 1
whose weight r γ adds to the tension, T(ξ) = γ (1 − ξ + r). The gravity term is
−[T(ξ) η']' (= −γ(1 − ξ)η'' + γη' without tip mass).

Galerkin on N clamped–free beam functions φ_k (1 + cos λ cosh λ = 0), evaluated in the
numerically stable form (no cosh − σ sinh cancellation), integrals by Gauss–Legendre
quadrature. The inertia, bending and gravity terms are taken in their weak (energy)
form, so that the tip mass and its weight enter as the natural end conditions
EI w''(L) = −J_tip ẅ'(L), −EI w'''(L) + T(L) w'(L) = −M_tip ẅ(L) (a dead, vertical
tip weight); the fluid terms are projected as they stand (u² ∫φ_i φ_j'' and
2u√β ∫φ_i φ_j'), as in Gregory & Païdoussis (1966).
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np
from scipy.optimize import brentq


@cache
def beam_roots(n: int) -> np.ndarray:
    """The first n roots of 1 + cos λ cosh λ = 0 (as cos λ + 1/cosh λ = 0)."""
    out = []
    for k in range(1, n + 1):
        a, b = (k - 0.5) * math.pi - 0.5, (k - 0.5) * math.pi + 0.5
        if k == 1:
            a, b = 1.0, 2.5
        out.append(brentq(lambda x: math.cos(x) + 1.0 / math.cosh(x), a, b, xtol=1e-15, rtol=1e-15))
    return np.array(out)


@cache
def _basis(n: int, n_quad: int):
    """φ, φ', φ'' at the quadrature points (n × q), the weights, and φ, φ' at ξ = 1."""
    lam = beam_roots(n)
    x, w = np.polynomial.legendre.leggauss(n_quad)
    xi = 0.5 * (x + 1.0)
    w = 0.5 * w
    pts = np.append(xi, 1.0)
    phi = np.empty((n, pts.size))
    d1 = np.empty_like(phi)
    d2 = np.empty_like(phi)
    for k, L in enumerate(lam):
        sigma = (math.cosh(L) + math.cos(L)) / (math.sinh(L) + math.sin(L))
        # (1 − σ) e^{λξ} = (sin λ − cos λ − e^{−λ}) e^{λξ}/(sinh λ + sin λ), written with e^{λ(ξ−1)}
        den = 1.0 - math.exp(-2 * L) + 2.0 * math.sin(L) * math.exp(-L)
        a = 2.0 * (math.sin(L) - math.cos(L) - math.exp(-L)) / den * np.exp(L * (pts - 1.0))
        b = (1.0 + sigma) * np.exp(-L * pts)
        c, s = np.cos(L * pts), np.sin(L * pts)
        phi[k] = 0.5 * (a + b) - c + sigma * s
        d1[k] = L * (0.5 * (a - b) + s + sigma * c)
        d2[k] = L * L * (0.5 * (a + b) + c - sigma * s)
    return lam, (phi[:, :-1], d1[:, :-1], d2[:, :-1], w, xi), (phi[:, -1], d1[:, -1])


def matrices(u: float, beta: float, gamma: float = 0.0, alpha: float = 0.0, r: float = 0.0,
             j: float = 0.0, n_modes: int = 24, n_quad: int = 400):
    """Galerkin (M, C, K) of the dimensionless equation (module docs)."""
    lam, (phi, d1, d2, w, xi), (p1, q1) = _basis(n_modes, n_quad)
    lam4 = lam ** 4
    M = (phi * w) @ phi.T + r * np.outer(p1, p1) + j * np.outer(q1, q1)
    Kb = (d2 * w) @ d2.T
    B = (phi * w) @ d2.T          # ∫ φ_i φ_j''
    D = (phi * w) @ d1.T          # ∫ φ_i φ_j'
    G = (d1 * (w * (1.0 - xi + r))) @ d1.T   # ∫ (1 − ξ + r) φ_i' φ_j'
    K = Kb + u * u * B + gamma * G
    C = 2.0 * u * math.sqrt(beta) * D + alpha * np.diag(lam4)
    return M, C, K


def eigenvalues(u: float, beta: float, **kw) -> np.ndarray:
    """Eigenvalues s of M q̈ + C q̇ + K q = 0, q ∝ e^{sτ}, Im s ≥ 0, by frequency."""
    M, C, K = matrices(u, beta, **kw)
    n = M.shape[0]
    Mi = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Mi @ K, -Mi @ C]])
    s = np.linalg.eigvals(A)
    s = s[s.imag >= -1e-12]
    return s[np.argsort(s.imag)]


def growth(u: float, beta: float, **kw) -> float:
    """Largest Re s − 1e-9 |s| over all modes (> 0: unstable; round-off is neutral)."""
    s = eigenvalues(u, beta, **kw)
    return float(np.max(s.real - 1e-9 * np.abs(s)))


def stability_boundaries(beta: float, u_max: float, du: float = 0.02, **kw) -> list[tuple[float, bool]]:
    """Every u in (0, u_max] where stability is lost (True) or regained (False)."""
    f = lambda u: growth(u, beta, **kw)
    us = np.arange(0.0, u_max + du / 2, du)
    g = [f(x) for x in us]
    out = []
    for a, b, ga, gb in zip(us[:-1], us[1:], g[:-1], g[1:], strict=True):
        if (ga > 0) != (gb > 0):
            out.append((brentq(f, a, b, xtol=1e-12, rtol=1e-12), gb > 0))
    return out


def critical_speed(beta: float, u_max: float = 20.0, du: float = 0.02, **kw) -> float:
    """The first u where the pipe (stable below it) loses stability."""
    for u, lost in stability_boundaries(beta, u_max, du, **kw):
        if lost:
            return u
    raise ValueError("no instability below u_max")


def tip_mass_frequency_equation(lam: float, r: float, jj: float) -> float:
    """The clamped–free beam with a tip mass and rotary inertia (ω̄ = λ²):
    1 + cos λ cosh λ + rλ(cos λ sinh λ − sin λ cosh λ) − jλ³(sin λ cosh λ + cos λ sinh λ)
    + rjλ⁴(1 − cos λ cosh λ), divided by cosh λ."""
    c, s, sh = math.cos(lam), math.sin(lam), math.tanh(lam)
    e = 1.0 / math.cosh(lam)
    return (e + c + r * lam * (c * sh - s) - jj * lam ** 3 * (s + c * sh) + r * jj * lam ** 4 * (e - c))


def tip_mass_roots(r: float, jj: float, n: int) -> np.ndarray:
    """The first n dimensionless frequencies ω̄ = λ² of the beam with a tip mass."""
    out = []
    x = 0.05
    f0 = tip_mass_frequency_equation(x, r, jj)
    while len(out) < n:
        y = x + 0.01
        f1 = tip_mass_frequency_equation(y, r, jj)
        if f0 == 0 or (f0 > 0) != (f1 > 0):
            out.append(brentq(tip_mass_frequency_equation, x, y, args=(r, jj), xtol=1e-15, rtol=1e-15))
        x, f0 = y, f1
    return np.array(out) ** 2
