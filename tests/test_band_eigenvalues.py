"""The slowest eigenvalues by shift-invert Arnoldi on the band matrices
(``eigenvalues(..., n_modes=k)``): SciPy's QZ values on the paper's mesh, the
continuum's on fine ones, the paper's critical speed, typed errors."""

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
