"""The slowest eigenvalues by shift-invert Arnoldi on the band matrices
(``eigenvalues(..., n_modes=k)``): SciPy's QZ values on the paper's mesh, an
extended-precision oracle up to 100 elements (1e-9 relative), the continuum's values on
fine meshes, the paper's critical speed, typed errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

import pipeflow as pf


def _dense_bending(pipe: pf.Pipe, v: float) -> np.ndarray:
    """Every bending eigenvalue (Im ≥ 0, both roots of an overdamped pair) of the
    assembled matrices, by SciPy's QZ on the linearisation: a third, independent solver."""
    import scipy.linalg as sl

    M, C, K = pf.global_matrices(pipe, v, formulation="paper")
    keep = [i for i in range(M.shape[0]) if i % 3]
    M, C, K = (X[np.ix_(keep, keep)] for X in (M, C, K))
    n = len(keep)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-K, -C]])
    B = np.block([[np.eye(n), np.zeros((n, n))], [np.zeros((n, n)), M]])
    lam = sl.eig(A, B, right=False)
    return lam[lam.imag >= 0]


@pytest.mark.parametrize("v", [0.0, 10.0, 22.0, 40.0])
@pytest.mark.parametrize(
    "options",
    [{}, {"orientation": "hanging"}, {"tip_mass": 0.02}, {"external_damping": 0.05},
     {"springs": ((1.0, 50.0, 0.1), (0.5, 200.0, 0.0))},
     # p = P L²/EI = 1.0 compressive (below Euler's π²/4 for the dead load): P = 1/5.7523 N
     {"end_load": 1.0 / 5.752324391066228}, {"end_load": 1.0 / 5.752324391066228, "end_load_kind": "follower"}],
    ids=["paper", "hanging", "tip-mass", "damped", "springs", "dead-end-load", "follower-end-load"],
)
def test_slowest_eigenvalues_agree_with_the_dense_solver_on_the_paper_mesh(v, options):
    pipe = pf.Pipe.lin_tsai_1997(n_elements=10, **options)
    slow = pf.eigenvalues(pipe, v, n_modes=6)
    dense = _dense_bending(pipe, v)
    assert slow.shape == (6,)
    for z in slow:
        d = dense[np.argmin(abs(dense - z))]
        assert abs(z - d) <= 1e-9 * abs(d), (z, d)
    # the six nearest the origin
    near = np.sort(abs(dense))[:6]
    np.testing.assert_allclose(np.sort(abs(slow)), near, rtol=1e-9)


def test_fine_mesh_frequencies_converge_to_the_euler_bernoulli_beam():
    # double precision limits a slow eigenvalue of a 1000-element pencil to about
    # ε (ω_max/ω)² ≈ 1e-5 relative (any backward-stable solver)
    pipe = pf.Pipe.lin_tsai_1997(n_elements=1000)
    lam = pf.eigenvalues(pipe, 0.0, n_modes=3)
    scale = math.sqrt(pipe.bending_stiffness / (pipe.pipe_mass_per_length + pipe.fluid_mass_per_length))
    scale /= pipe.length**2
    for z, bl in zip(lam, [1.875104068711961, 4.694091132974175, 7.854757438237613]):
        assert abs(z.imag / (bl * bl * scale) - 1.0) < 1e-4, z
        assert abs(z.real) <= 1e-9 * abs(z)


def test_fine_mesh_loses_stability_at_the_papers_critical_speed():
    # the paper's pipe (exact annulus I) flutters at about 21.6 m/s
    pipe = pf.Pipe.lin_tsai_1997(n_elements=1000)
    below = pf.eigenvalues(pipe, 21.0, n_modes=6)
    above = pf.eigenvalues(pipe, 22.2, n_modes=6)
    assert below.real.max() < 0.0
    assert above.real.max() > 0.0


@pytest.mark.parametrize("bad", [0, -1, 10**9, 2**70, 2.5, True, "3"])
def test_bad_mode_counts_are_refused_naming_n_modes(bad):
    with pytest.raises(ValueError, match="n_modes"):
        pf.eigenvalues(pf.Pipe.lin_tsai_1997(n_elements=10), 5.0, n_modes=bad)


def test_the_dense_cap_names_the_mesh_and_the_band_path_serves_beyond_it():
    pipe = pf.Pipe.lin_tsai_1997(n_elements=600)
    with pytest.raises(ValueError, match="n_elements"):
        pf.eigenvalues(pipe, 5.0)
    assert pf.eigenvalues(pipe, 5.0, n_modes=4).shape == (4,)


# -- accuracy against an extended-precision oracle ------------------------------------

_LONG = np.finfo(np.longdouble).eps < 1e-18  # x87 80-bit long double (x86-64 Linux)


def _long_solve(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Gaussian elimination with partial pivoting in complex long double, on the band of
    `a` (half-bandwidth kl; the interchanges fill kl more super-diagonals)."""
    a, b = a.copy(), b.copy()
    n = len(b)
    nz = np.nonzero(a)
    kl = int(np.max(np.abs(nz[0] - nz[1])))
    for k in range(n):
        lo, hi = k + 1, min(n, k + kl + 1)
        right = min(n, k + 2 * kl + 1)
        p = k + int(np.argmax(np.abs(a[k:hi, k])))
        if p != k:
            a[[k, p], k:right], b[[k, p]] = a[[p, k], k:right], b[[p, k]]
        f = a[lo:hi, k] / a[k, k]
        a[lo:hi, k:right] -= np.outer(f, a[k, k:right])
        b[lo:hi] -= f * b[k]
    x = np.zeros_like(b)
    for k in range(n - 1, -1, -1):
        right = min(n, k + 2 * kl + 1)
        x[k] = (b[k] - a[k, k + 1:right] @ x[k + 1:right]) / a[k, k]
    return x


def _long_double_eigenvalue(pipe: pf.Pipe, v: float, start: complex) -> complex:
    """The eigenvalue of the assembled bending pencil λ²M + λC + K nearest `start`, by
    inverse iteration and Newton's method (P(λ)u = P'(λ)x, λ ← λ − 1/cᴴu) in 80-bit
    arithmetic: ~2000× less round-off than any double-precision solver, whose error on a
    slow eigenvalue of this pencil is ≈ ε (ω_max/|λ|)² (1e-7 relative at 100 elements)."""
    M, C, K = pf.global_matrices(pipe, v, formulation="paper")
    keep = [i for i in range(M.shape[0]) if i % 3]
    M, C, K = (np.asarray(X[np.ix_(keep, keep)], dtype=np.clongdouble) for X in (M, C, K))
    lam = np.clongdouble(start)
    x = _long_solve(lam * lam * M + lam * C + K, np.ones(len(keep), dtype=np.clongdouble))
    c = x / (x.conj() @ x)
    for _ in range(8):
        u = _long_solve(lam * lam * M + lam * C + K, (2 * lam * M + C) @ x)
        d = c.conj() @ u
        lam, x = lam - 1 / d, u / d
        if abs(1 / d) <= 1e-12 * abs(lam):  # the floor: ε_80 (ω_max/|λ|)² ≈ 1e-13 at 100 el
            return complex(lam)
    raise AssertionError(f"the long-double Newton iteration did not converge from {start}")


@pytest.mark.skipif(not _LONG, reason="needs an 80-bit long double (x86-64)")
@pytest.mark.parametrize(
    ("n", "v", "options"),
    [(20, 0.0, {}), (20, 22.0, {"tip_mass": 0.02}), (50, 10.0, {"orientation": "hanging"}),
     (50, 22.0, {"end_load": 1.0 / 5.752324391066228, "end_load_kind": "follower"}),
     (100, 22.0, {}), (100, 40.0, {"external_damping": 0.05})],
    ids=["20-at-rest", "20-tip-mass", "50-hanging", "50-follower", "100-paper", "100-damped"],
)
def test_slowest_eigenvalues_are_accurate_to_1e_9_up_to_100_elements(n, v, options):
    # the band values against an oracle of the same assembled matrices in extended
    # precision: 1e-9 relative on every mesh up to 100 elements (the dense solver, at
    # ε (ω_max/|λ|)², is off by up to 7e-7 there and cannot serve as the reference)
    pipe = pf.Pipe.lin_tsai_1997(n_elements=n, **options)
    for z in pf.eigenvalues(pipe, v, n_modes=2):
        ref = _long_double_eigenvalue(pipe, v, z * (1 + 1e-6j))  # from a start 1e-6 away
        assert abs(z - ref) <= 1e-9 * abs(ref), (n, v, z, ref)
