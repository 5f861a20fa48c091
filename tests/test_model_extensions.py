"""Gravity, dissipation, a tip mass and support springs: the linear model against
independent continuum numbers (``tests/galerkin.py``, closed-form frequency equations
solved here, Greenhill's heavy column), and the options' validation."""

from __future__ import annotations

import math

import galerkin
import numpy as np
import pipeflow as pf
import pytest
from scipy.optimize import brentq


def _boundaries_u(pipe: pf.Pipe, u_max: float):
    """Stability boundaries of a dimensionless pipe in u = v √β."""
    sb = math.sqrt(pipe.mass_ratio)
    return [(b.flow_speed * sb, b.kind) for b in pf.stability_boundaries(pipe, v_max=u_max / sb)]


def _bending_block(a: np.ndarray) -> np.ndarray:
    keep = [i for i in range(a.shape[0]) if i % 3 != 0]
    return a[np.ix_(keep, keep)]


# ---------------------------------------------------------------------------------------
# defaults
# ---------------------------------------------------------------------------------------
def test_options_at_their_defaults_leave_the_paper_matrices_bit_for_bit_unchanged():
    base = pf.Pipe.lin_tsai_1997()
    explicit = pf.Pipe.lin_tsai_1997(orientation="horizontal", gravity=20.0, internal_damping=0.0,
                                     external_damping=0.0, tip_mass=0.0, tip_rotary_inertia=0.0, springs=())
    for v in (0.0, 22.0):
        for a, b in zip(pf.global_matrices(base, v), pf.global_matrices(explicit, v), strict=True):
            assert np.array_equal(a, b)
    assert base.gamma == 0.0 and base.alpha == 0.0


# ---------------------------------------------------------------------------------------
# gravity
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("gamma", [-5.0, 10.0, 100.0])
@pytest.mark.parametrize("beta", [0.2, 0.5, 0.65])
def test_critical_speed_with_gravity_matches_the_continuum_galerkin_solution(gamma, beta):
    u_fe = pf.dimensionless_critical_speed(pf.Pipe.dimensionless(beta, gamma=gamma, n_elements=40), u_max=22.0).flow_speed
    u_g = galerkin.critical_speed(beta, u_max=22.0, du=0.05, gamma=gamma, n_modes=24)
    assert abs(u_fe - u_g) <= 1e-3 * u_g, (u_fe, u_g)


@pytest.mark.parametrize("beta", [0.2, 0.5, 0.65])
def test_a_hanging_pipe_is_stabilised_and_a_standing_one_destabilised_by_its_weight(beta):
    u = {g: pf.dimensionless_critical_speed(pf.Pipe.dimensionless(beta, gamma=g, n_elements=20)).flow_speed
         for g in (-5.0, 0.0, 10.0)}
    assert u[-5.0] < u[0.0] < u[10.0]


def test_a_standing_pipe_buckles_under_its_own_weight_at_the_greenhill_load():
    # Greenhill (1881): a heavy clamped–free column buckles at μ g L³/EI = 7.837
    def lowest_stiffness(gamma: float) -> float:
        p = pf.Pipe.dimensionless(0.3, gamma=gamma, n_elements=40)
        _, _, k = pf.global_matrices(p, 0.0)
        return float(np.linalg.eigvalsh(_bending_block(k)).min())

    g_cr = brentq(lowest_stiffness, -7.0, -8.5, xtol=1e-10)
    assert abs(g_cr + 7.837) <= 1e-3 * 7.837, g_cr
    # below it the pipe at rest is stable, beyond it unstable
    assert pf.dimensionless_critical_speed(pf.Pipe.dimensionless(0.3, gamma=-7.7, n_elements=20)).flow_speed > 0
    assert pf.dimensionless_critical_speed(pf.Pipe.dimensionless(0.3, gamma=-8.0, n_elements=20)).flow_speed == 0


@pytest.mark.parametrize("beta", [0.2, 0.65])
def test_a_buckled_standing_pipe_is_restabilised_by_the_flow_then_flutters(beta):
    # γ = −10 is beyond Greenhill: buckled at u = 0; the map reports the restabilising and the flutter speeds
    fe = _boundaries_u(pf.Pipe.dimensionless(beta, gamma=-10.0, n_elements=40), 20.0)
    g = galerkin.stability_boundaries(beta, 20.0, du=0.05, gamma=-10.0, n_modes=24)
    assert [k for _, k in fe[:2]] == ["regained", "lost"]
    assert [lost for _, lost in g[:2]] == [False, True]
    for (u_fe, _), (u_g, _) in zip(fe[:2], g[:2], strict=True):
        assert abs(u_fe - u_g) <= 1e-3 * u_g, (u_fe, u_g)


# ---------------------------------------------------------------------------------------
# dissipation
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize(("beta", "destabilised"), [(0.1, False), (0.5, True), (0.8, True)])
def test_kelvin_voigt_damping_shifts_the_critical_speed_as_the_galerkin_solution(beta, destabilised):
    # Païdoussis (1998) §3.5.6: internal dissipation can destabilise (here at β = 0.5, 0.8,
    # by 1.6 % and 19 %); at β = 0.1 it stabilises slightly, in both solutions
    alpha = 5e-3
    u0 = pf.dimensionless_critical_speed(pf.Pipe.dimensionless(beta, n_elements=40)).flow_speed
    u_fe = pf.dimensionless_critical_speed(pf.Pipe.dimensionless(beta, alpha=alpha, n_elements=40)).flow_speed
    u_g = galerkin.critical_speed(beta, u_max=20.0, du=0.05, alpha=alpha, n_modes=24)
    u_g0 = galerkin.critical_speed(beta, u_max=20.0, du=0.05, n_modes=24)
    assert abs(u_fe - u_g) <= 1e-3 * u_g, (u_fe, u_g)
    assert abs(u0 - u_g0) <= 1e-3 * u_g0, (u0, u_g0)
    assert (u_fe < u0) == (u_g < u_g0) == destabilised


def test_kelvin_voigt_modal_damping_ratios_of_the_linear_model():
    # ζ = (E*/E) ω/2 for each bending mode (ω the undamped angular frequency, Blevins' roots)
    p0 = pf.Pipe.lin_tsai_1997(n_elements=40)
    eta = 2e-4  # E*/E [s]
    p = p0.replace(internal_damping=eta * p0.youngs_modulus)
    lam = pf.modes(p, 0.0).bending.eigenvalues
    lam = lam[lam.imag > 0][:3]  # (the highest mesh modes are overdamped: real λ)
    scale = math.sqrt(p.bending_stiffness / (p.pipe_mass_per_length + p.fluid_mass_per_length)) / p.length ** 2
    omega = galerkin.beam_roots(3) ** 2 * scale
    zeta = -lam.real / np.abs(lam)
    np.testing.assert_allclose(zeta, eta * omega / 2, rtol=1e-3)


def test_external_damping_gives_the_viscous_decay_rate():
    # −c ẇ on a uniform beam: every mode decays at Re λ = −c/(2μ)
    p = pf.Pipe.lin_tsai_1997(n_elements=20, external_damping=0.05)
    lam = pf.modes(p, 0.0).bending.eigenvalues[:3]
    mu = p.pipe_mass_per_length + p.fluid_mass_per_length
    np.testing.assert_allclose(lam.real, -0.05 / (2 * mu), rtol=1e-9)


# ---------------------------------------------------------------------------------------
# tip mass and springs
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize(("r", "j"), [(0.5, 0.0), (1.0, 0.0), (0.5, 0.02), (0.0, 0.05)])
def test_tip_mass_frequencies_match_the_clamped_free_tip_mass_equation(r, j):
    p = pf.Pipe.dimensionless(0.3, tip_mass_ratio=r, tip_inertia_ratio=j, n_elements=40)
    om_fe = np.sort(pf.modes(p, 0.0).bending.eigenvalues.imag)[:3]
    om = galerkin.tip_mass_roots(r, j, 3)
    np.testing.assert_allclose(om_fe, om, rtol=1e-4)


@pytest.mark.parametrize("beta", [0.2, 0.5])
def test_tip_mass_critical_speed_matches_the_continuum_galerkin_solution(beta):
    r = 0.2
    u_fe = pf.dimensionless_critical_speed(pf.Pipe.dimensionless(beta, tip_mass_ratio=r, n_elements=40)).flow_speed
    # the beam functions (zero shear at ξ = 1) miss the shear the tip mass needs there, so
    # the Galerkin speed converges as N⁻² (3.3971, 3.3983, 3.3988, 3.3990 at N = 20, 30,
    # 45, 60 for β = 0.2): Richardson's extrapolation of N = 45 and 60 with that order
    u45, u60 = (galerkin.critical_speed(beta, u_max=8.0, du=0.2, r=r, n_modes=n, n_quad=800) for n in (45, 60))
    u_g = (60 ** 2 * u60 - 45 ** 2 * u45) / (60 ** 2 - 45 ** 2)
    assert abs(u_fe - u_g) <= 1e-3 * u_g, (u_fe, u_g)


def _propped_overhang_determinant(lam: float, a: float) -> float:
    """Clamped at 0, pinned at a, free at 1 (dimensionless ω̄ = λ²): the 8 × 8 boundary
    determinant of w = A cos λx + B sin λx + C cosh λx + D sinh λx on each span."""

    def row(x, d):
        c, s = math.cos(lam * x), math.sin(lam * x)
        ch, sh = math.cosh(lam * x), math.sinh(lam * x)
        rows = [[c, s, ch, sh], [-s, c, sh, ch], [-c, -s, ch, sh], [s, -c, sh, ch]]
        return np.array(rows[d]) * lam ** d / math.cosh(lam)

    z = np.zeros(4)
    m = np.array([
        np.r_[row(0, 0), z], np.r_[row(0, 1), z],                 # clamp
        np.r_[row(a, 0), z], np.r_[z, row(a, 0)],                 # pin: w = 0 on both sides
        np.r_[row(a, 1), -row(a, 1)], np.r_[row(a, 2), -row(a, 2)],  # slope and moment continuous
        np.r_[z, row(1, 2)], np.r_[z, row(1, 3)],                 # free end
    ])
    return float(np.linalg.det(m))


def test_a_stiff_midspan_spring_gives_the_propped_cantilever_frequencies():
    roots, x = [], 0.5
    f0 = _propped_overhang_determinant(x, 0.5)
    while len(roots) < 3:
        y = x + 0.01
        f1 = _propped_overhang_determinant(y, 0.5)
        if (f0 > 0) != (f1 > 0):
            roots.append(brentq(_propped_overhang_determinant, x, y, args=(0.5,), xtol=1e-14))
        x, f0 = y, f1
    om = np.array(roots) ** 2
    p = pf.Pipe.dimensionless(0.3, n_elements=40).replace(springs=[(0.5, 1e9, 0.0)])
    om_fe = np.sort(pf.modes(p, 0.0).bending.eigenvalues.imag)[:3]
    np.testing.assert_allclose(om_fe, om, rtol=1e-4)
    # a rotational spring alone stiffens the pipe
    q = pf.Pipe.dimensionless(0.3, n_elements=40).replace(springs=[(1.0, 0.0, 5.0)])
    assert np.sort(pf.modes(q, 0.0).bending.eigenvalues.imag)[0] > galerkin.beam_roots(1)[0] ** 2


# ---------------------------------------------------------------------------------------
# validation
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize(("field", "value", "pattern"), [
    ("orientation", "upside_down", r"`orientation` = \"upside_down\".*horizontal"),
    ("gravity", -9.81, r"`gravity` = -9\.81.*>= 0"),
    ("gravity", math.inf, r"`gravity` = inf"),
    ("internal_damping", math.nan, r"`internal_damping` = NaN.*>= 0"),
    ("external_damping", -1.0, r"`external_damping` = -1.*>= 0"),
    ("tip_mass", -0.1, r"`tip_mass` = -0\.1"),
    ("tip_rotary_inertia", -1e-3, r"`tip_rotary_inertia`"),
    ("springs", [(0.55, 1.0, 0.0)], r"`springs x_over_L` = 0\.55.*mesh node"),
    ("springs", [(0.0, 1.0, 0.0)], r"`springs x_over_L` = 0 "),
    ("springs", [(0.5, -1.0, 0.0)], r"`springs k_w` = -1"),
    ("springs", [(0.5, 1.0, math.nan)], r"`springs k_theta` = NaN"),
    ("springs", [(0.5, 1.0, 0.0)] * 17, r"`springs`.*at most 16"),
])
def test_invalid_pipe_options_raise_value_errors_naming_argument_value_and_range(field, value, pattern):
    with pytest.raises(ValueError, match=pattern):
        pf.Pipe.lin_tsai_1997(**{field: value})


def test_springs_must_be_triples_of_reals():
    # a ValueError naming the argument, as for every other argument of the wrong kind
    with pytest.raises(ValueError, match="`springs`"):
        pf.Pipe.lin_tsai_1997(springs=[(0.5, 1.0)])
    with pytest.raises(ValueError, match="`springs`"):
        pf.Pipe.lin_tsai_1997(springs="0.5")
    with pytest.raises(ValueError, match=r"`springs` = .{0,90} is invalid"):  # a huge int, shortened
        pf.Pipe.lin_tsai_1997(springs=[(0.5, 1.0, 10**400)])


@pytest.mark.parametrize(("kw", "pattern"), [
    (dict(beta=1.0), r"`beta` = 1\.0.*0 < beta < 1"),
    (dict(beta=0.0), r"`beta`"),
    (dict(beta=0.2, gamma=math.nan), r"`gamma`"),
    (dict(beta=0.2, alpha=-1.0), r"`internal_damping`"),
    (dict(beta=0.2, tip_mass_ratio=-1.0), r"`tip_mass`"),
])
def test_dimensionless_pipe_refuses_invalid_parameters(kw, pattern):
    with pytest.raises(ValueError, match=pattern):
        pf.Pipe.dimensionless(**kw)


def test_dimensionless_pipe_has_the_reference_scales():
    p = pf.Pipe.dimensionless(0.2, gamma=-4.0, alpha=1e-3, tip_mass_ratio=0.3, n_elements=12)
    assert p.length == 1.0
    assert p.bending_stiffness == pytest.approx(1.0, rel=1e-14)
    assert p.pipe_mass_per_length + p.fluid_mass_per_length == pytest.approx(1.0, rel=1e-14)
    assert p.mass_ratio == pytest.approx(0.2, rel=1e-14)
    assert p.gamma == pytest.approx(-4.0, rel=1e-14) and p.orientation == "standing"
    assert p.alpha == pytest.approx(1e-3, rel=1e-14)
    assert p.tip_mass == 0.3 and p.n_elements == 12


def test_the_stability_map_gives_the_galerkin_critical_speeds():
    from pipeflow.analysis import stability_map

    smap = stability_map((10.0,), betas=[0.2, 0.5], u_max=15.0)
    for beta, u in zip(smap.betas, smap.first_loss(10.0), strict=True):
        u_g = galerkin.critical_speed(beta, u_max=15.0, du=0.05, gamma=10.0, n_modes=24)
        assert abs(u - u_g) <= 1e-3 * u_g, (beta, u, u_g)
