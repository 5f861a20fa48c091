"""The stability searches on the band path (method="band": the tracked set of slowest
bending eigenvalues, O(n) per scan point) against independent numbers.

* The Gregory-Paidoussis continuum (``tests/analytic.py``: Chebyshev collocation and
  Newton on the exact characteristic determinant; nothing from ``pipeflow``): the
  lost/regained/lost sequences of the narrow windows near beta = 0.295-0.297 and
  0.69-0.695 (unstable windows 0.07-0.6 wide in u), at 10, 20 and 100 elements. The
  tolerances are those of the h^4 discretisation error (``test_flutter_search.py``):
  1 % at 10 elements, 0.2 % at 20; at 100 elements the h^4 error is (20/100)^4 of the
  20-element one, checked at the 40-element tolerance 0.02 %.
* The dense path (method="dense", every eigenvalue by a general eigensolver): the same
  crossings. Both refine to 1e-9 relative; beyond that the growth rate of a slow mode is
  known only to ~eps (omega_max/omega)^2 (the pencil's conditioning, growing as n^4:
  ~1e-9 at 20 elements), so the allowance is 2e-9 + 1e-8 (n/20)^4.
* The paper's critical speed (Lin & Tsai 1997 Sec. 4): 21.6 m/s with the exact annulus
  inertia and 21.2 m/s with the thin-wall one, from the continuum u_cr(beta) converted
  with the pipe's own EI and mu_f (``analytic.pipe_critical_flow_speed``), at 100 and
  1000 elements (1000 is beyond the 400-element cap of the dense path).
"""

from __future__ import annotations

import math

import analytic as an
import numpy as np
import pipeflow as pf
import pytest

# Lin & Tsai (1997), Section 4
E, L, D, T = 2.5217e8, 0.6858, 9.525e-3, 1.5875e-3
RHO_P, RHO_F = 852.59, 1000.0

#: (beta, u_max): three boundaries (lost, regained, lost) of the continuum in (0, u_max]
WINDOWS = [(0.295, 10.0), (0.297, 10.0), (0.69, 14.0), (0.695, 14.0)]
TOL = {10: 1e-2, 20: 2e-3, 100: 2e-4}  # relative, boundary speeds vs the continuum


@pytest.fixture(scope="module")
def continuum():
    cache: dict[float, list[tuple[float, str]]] = {}

    def get(beta: float, u_max: float) -> list[tuple[float, str]]:
        if beta not in cache:
            cache[beta] = an.stability_boundaries(beta, u_max)
        return cache[beta]

    return get


@pytest.mark.parametrize("n", [10, 20, 100])
@pytest.mark.parametrize("beta,u_max", WINDOWS)
def test_band_search_finds_the_narrow_windows_of_the_continuum(beta, u_max, n, continuum):
    ref = continuum(beta, u_max)
    assert [k for _, k in ref] == ["lost", "regained", "lost"]
    assert ref[1][0] - ref[0][0] < 0.6  # a narrow unstable window
    got = pf.dimensionless_stability_boundaries(beta, u_max=u_max, n_elements=n, method="band")
    assert [b.kind for b in got] == [k for _, k in ref], (n, got, ref)
    for b, (u, _) in zip(got, ref, strict=True):
        assert b.flow_speed == pytest.approx(u, rel=TOL[n]), (n, b, u)
    first = pf.dimensionless_critical_speed(beta, u_max=u_max, n_elements=n, method="band")
    assert first.flow_speed == pytest.approx(ref[0][0], rel=TOL[n])


def consistency(n: int) -> float:
    """Allowed relative difference of a band and a dense crossing on n elements."""
    return 2e-9 + 1e-8 * (n / 20) ** 4


@pytest.mark.parametrize("n", [10, 20, 50])
def test_band_and_dense_crossings_agree(n):
    for beta, u_max in [(0.297, 10.0), (0.69, 14.0)]:
        dense = pf.dimensionless_stability_boundaries(beta, u_max=u_max, n_elements=n, method="dense")
        band = pf.dimensionless_stability_boundaries(beta, u_max=u_max, n_elements=n, method="band")
        assert [b.kind for b in band] == [b.kind for b in dense], (beta, n, band, dense)
        for a, b in zip(band, dense, strict=True):
            assert a.flow_speed == pytest.approx(b.flow_speed, rel=consistency(n)), (beta, n, a, b)
            assert a.frequency == pytest.approx(b.frequency, rel=1e-6), (beta, n, a, b)
    pipe = pf.Pipe.lin_tsai_1997(n_elements=n)
    fd = pf.flutter(pipe, method="dense")
    fb = pf.flutter(pipe, method="band")
    assert fb.flow_speed == pytest.approx(fd.flow_speed, rel=consistency(n))
    assert fb.frequency == pytest.approx(fd.frequency, rel=1e-6)


@pytest.mark.parametrize("n", [100, 1000])
@pytest.mark.parametrize("inertia,v_paper", [("exact", 21.6), ("thin_wall", 21.2)])
def test_paper_critical_speed_on_fine_meshes(n, inertia, v_paper):
    ref = an.pipe_critical_flow_speed(
        youngs_modulus=E, length=L, outer_diameter=D, wall_thickness=T, pipe_density=RHO_P,
        fluid_density=RHO_F, inertia="annulus" if inertia == "exact" else "thin",
    )
    assert ref["v_cr"] == pytest.approx(v_paper, abs=0.05)
    pipe = pf.Pipe.lin_tsai_1997(n_elements=n, inertia=inertia)
    fl = pf.flutter(pipe)  # the default method: band on these meshes
    # the FE error at 100 elements is (10/100)^4 of the paper mesh's 1 %
    assert fl.flow_speed == pytest.approx(ref["v_cr"], rel=1e-4), (n, fl, ref)
    assert 2 * math.pi * fl.frequency == pytest.approx(ref["omega_cr"] * _omega_scale(pipe), rel=1e-4)


def _omega_scale(pipe: pf.Pipe) -> float:
    """Physical frequency [rad/s] per unit dimensionless frequency."""
    mu = pipe.pipe_mass_per_length + pipe.fluid_mass_per_length
    return math.sqrt(pipe.bending_stiffness / mu) / pipe.length**2


def test_band_path_lifts_the_dense_element_cap():
    pipe = pf.Pipe.lin_tsai_1997(n_elements=401)
    with pytest.raises(ValueError, match="n_elements"):
        pf.flutter(pipe, method="dense")
    assert pf.flutter(pipe).flow_speed == pytest.approx(21.62, abs=0.01)


@pytest.mark.parametrize("bad", ["qr", "", "Dense", 3, None, b"band"])
def test_method_is_validated_by_name(bad):
    pipe = pf.Pipe.lin_tsai_1997()
    calls = [
        lambda: pf.flutter(pipe, method=bad),
        lambda: pf.critical_flow_speed(pipe, method=bad),
        lambda: pf.stability_boundaries(pipe, method=bad),
        lambda: pf.dimensionless_critical_speed(0.3, method=bad),
        lambda: pf.dimensionless_stability_boundaries(0.3, method=bad),
        lambda: pf.eigenvalue_loci(pipe, [0.0, 1.0], method=bad),
    ]
    for call in calls:
        with pytest.raises(ValueError, match=r"`method` = .*auto.*band.*dense"):
            call()


def test_band_eigenvalue_loci_match_dense():
    pipe = pf.Pipe.lin_tsai_1997(n_elements=30)
    vs = np.linspace(0.0, 30.0, 7)
    band = pf.eigenvalue_loci(pipe, vs, n_modes=4, method="band").eigenvalues
    dense = pf.eigenvalue_loci(pipe, vs, n_modes=4, method="dense").eigenvalues
    np.testing.assert_allclose(band, dense, rtol=1e-7)
