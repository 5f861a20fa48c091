"""Gravity, dissipation, tip mass and springs in the non-linear model (statics and
time stepping) against closed forms and the continuum Galerkin solution."""

from __future__ import annotations

import math

import galerkin
import numpy as np
import pipeflow as pf
import pytest
from pipeflow import _core


@pytest.mark.parametrize("orientation", ["hanging", "standing"])
def test_the_static_start_of_a_vertical_pipe_carries_its_weight_as_axial_stretch(orientation):
    # a straight bar under its weight and a tip weight: u(x) = g/EA [μ(Lx − x²/2) + M x]
    m_tip = 0.01
    p = pf.Pipe.lin_tsai_1997(orientation=orientation, n_elements=40, tip_mass=m_tip)
    d = pf.static_deflection(p, 0.0)
    x = p.node_positions[1:]
    mu = p.pipe_mass_per_length + p.fluid_mass_per_length
    g = p.gravity if orientation == "hanging" else -p.gravity
    u = g / p.axial_stiffness * (mu * (p.length * x - x * x / 2) + m_tip * x)
    assert np.abs(d[1:, 0] - u).max() <= 1e-12 * np.abs(u).max()
    assert np.abs(d[1:, 1:]).max() == 0.0


@pytest.mark.parametrize("gamma", [5.0, -5.0])
def test_the_nonlinear_tip_stiffness_of_a_heavy_cantilever_matches_the_galerkin_solution(gamma):
    # small tip deflection held by a tip force: P/w = 1/(φ(1)ᵀ K⁻¹ φ(1)), K = Λ⁴ + γ G (EI = L = 1)
    _, _, k = galerkin.matrices(0.0, 0.3, gamma=gamma, n_modes=60, n_quad=800)
    _, _, (phi1, _) = galerkin._basis(60, 800)
    stiffness = 1.0 / (phi1 @ np.linalg.solve(k, phi1))
    p = pf.Pipe.dimensionless(0.3, gamma=gamma, n_elements=40)
    force, _ = _core.deflection_with_tip_w(p._core_pipe, 1e-5)
    assert abs(force / 1e-5 - stiffness) <= 1e-3 * stiffness, (force / 1e-5, stiffness)
    # the weight stiffens a hanging pipe and softens a standing one (EI = L = 1: 3 without weight)
    assert (stiffness > 3.0) == (gamma > 0)


def _log_decrement_damping(w: np.ndarray) -> np.ndarray:
    """ζ from successive maxima of a free decay (parabolic peak values)."""
    i = np.where((w[1:-1] > w[:-2]) & (w[1:-1] >= w[2:]))[0] + 1
    a, b, c = w[i - 1], w[i], w[i + 1]
    peak = b - (a - c) ** 2 / (8 * (a - 2 * b + c))
    d = np.log(peak[:-1] / peak[1:])
    return d / np.sqrt(4 * math.pi ** 2 + d ** 2)


@pytest.mark.parametrize("mode", [0, 1, 2])
def test_damped_free_decay_of_the_nonlinear_model_matches_the_kelvin_voigt_modal_damping(mode):
    # ζ_k = (E*/E) ω_k/2, ω_k = λ_k² √(EI/(μL⁴)) (clamped–free roots); ζ₁ = 0.005 chosen
    p0 = pf.Pipe.lin_tsai_1997(n_elements=20)
    mu = p0.pipe_mass_per_length + p0.fluid_mass_per_length
    omega = galerkin.beam_roots(3) ** 2 * math.sqrt(p0.bending_stiffness / mu) / p0.length ** 2
    eta = 2 * 0.005 / omega[0]
    p = p0.replace(internal_damping=eta * p0.youngs_modulus)
    shape = pf.modes(p0, 0.0).bending.shapes[mode].real
    shape = shape / np.abs(shape[:, 1]).max() * 1e-4 * p.length
    period = 2 * math.pi / omega[mode]
    dt = period / 2000
    res = pf.Simulation(p, 0.0, 9000 * dt, dt=dt, initial_displacement=shape, record=["tip"]).run()
    zeta = _log_decrement_damping(np.asarray(res.tip)[:, 1])
    assert zeta.size >= 3
    np.testing.assert_allclose(zeta, eta * omega[mode] / 2, rtol=1e-2)


def test_tip_mass_lowers_the_frequency_of_the_nonlinear_free_vibration_as_the_tip_mass_equation():
    r = 0.5
    p = pf.Pipe.lin_tsai_1997(n_elements=20)
    mu = p.pipe_mass_per_length + p.fluid_mass_per_length
    p = p.replace(tip_mass=r * mu * p.length)
    omega = galerkin.tip_mass_roots(r, 0.0, 1)[0] * math.sqrt(p.bending_stiffness / mu) / p.length ** 2
    shape = pf.modes(p, 0.0).bending.shapes[0].real
    shape = shape / np.abs(shape[:, 1]).max() * 1e-4 * p.length
    dt = 2 * math.pi / omega / 1000
    res = pf.Simulation(p, 0.0, 3000 * dt, dt=dt, initial_displacement=shape, record=["tip"]).run()
    w = np.asarray(res.tip)[:, 1]
    up = np.where((w[:-1] < 0) & (w[1:] >= 0))[0]
    tc = res.t[up] - w[up] * dt / (w[up + 1] - w[up])
    period = np.diff(tc).mean()
    assert abs(2 * math.pi / period - omega) <= 1e-3 * omega


@pytest.mark.parametrize("pipe_kw", [
    dict(orientation="hanging", tip_mass=0.005),
    dict(orientation="standing", internal_damping=2e4, external_damping=0.01),
    dict(springs=[(0.5, 50.0, 0.1)], tip_rotary_inertia=1e-6),
])
def test_energy_balance_of_the_nonlinear_model_closes_with_weight_dissipation_and_springs(pipe_kw):
    p = pf.Pipe.lin_tsai_1997(**pipe_kw)
    res = pf.Simulation(p, 10.0, 0.3, dt=1e-3).run()
    assert res.success
    assert res.diagnostics.energy_residual < 1e-3


# ---------------------------------------------------------------------------------------
# unsteady flow
# ---------------------------------------------------------------------------------------
def test_a_slow_ramp_through_the_critical_speed_grows_as_the_integral_of_the_growth_rate():
    # v(t) = 21.45 + 0.5 t m/s through v_cr ≈ 21.63 m/s: the tip amplitude decays until v
    # passes v_cr, then grows as exp ∫ Re λ(v(t)) dt of the flutter mode (quasi-steady
    # eigenvalues of the linear model; the adiabatic error of this ramp is about 1 %)
    from scipy.integrate import quad

    p = pf.Pipe.lin_tsai_1997()
    fl = pf.flutter(p)
    v0, rate, duration, dt = 21.45, 0.5, 2.0, 5e-4

    def growth(v: float) -> float:
        lam = pf.modes(p, v).bending.eigenvalues
        return lam[np.argmin(np.abs(lam.imag - 2 * math.pi * fl.frequency))].real

    res = pf.Simulation(p, lambda t: v0 + rate * t, duration, dt=dt, initial_tip_displacement=1e-4,
                        record=["tip"]).run()
    w = np.abs(np.asarray(res.tip)[:, 1])
    i = np.where((w[1:-1] > w[:-2]) & (w[1:-1] >= w[2:]))[0] + 1
    a, b, c = w[i - 1], w[i], w[i + 1]
    peak = b - (a - c) ** 2 / (8 * (a - 2 * b + c))
    t_peak = res.t[i] + dt * (a - c) / (2 * (a - 2 * b + c))
    t_cr = (fl.flow_speed - v0) / rate
    period = 1.0 / fl.frequency
    # decay before, growth after v passes v_cr (to within one flutter period)
    assert abs(t_peak[np.argmin(peak)] - t_cr) <= period
    assert np.all(np.diff(np.log(peak[t_peak > t_cr + period])) > 0)
    # the growth after v_cr: ln(A(t_b)/A(t_a)) against ∫ Re λ(v(t)) dt
    ia, ib = np.argmin(np.abs(t_peak - (t_cr + 0.1))), len(peak) - 1
    measured = math.log(peak[ib] / peak[ia])
    predicted = quad(lambda s: growth(v0 + rate * s), t_peak[ia], t_peak[ib], limit=50)[0]
    assert predicted > 4.0
    assert abs(measured - predicted) <= 0.03 * predicted, (measured, predicted)


def test_a_sampled_steady_flow_gives_the_constant_speed_run_bit_for_bit():
    p = pf.Pipe.lin_tsai_1997()
    a = pf.Simulation(p, 22.0, 0.2).run()
    b = pf.Simulation(p, np.full(201, 22.0), 0.2).run()
    assert np.array_equal(a.displacement, b.displacement)


@pytest.mark.parametrize(("flow", "pattern"), [
    (np.full(50, 22.0), r"`flow_speed` has length 50, expected 201"),
    (lambda t: -1.0, r"`flow_speed` = -1 is invalid"),
    (lambda t: math.nan, r"`flow_speed` = NaN"),
    (np.full((201, 2), 1.0), r"`flow_speed` has shape"),
    (lambda t: 1 / 0, r"`flow_speed` is invalid: calling it raised"),
])
def test_invalid_unsteady_flow_speeds_raise_value_errors(flow, pattern):
    with pytest.raises(ValueError, match=pattern):
        pf.Simulation(pf.Pipe.lin_tsai_1997(), flow, 0.2)


def _floquet_exponent(pipe: pf.Pipe, v0: float, mu: float, omega: float) -> float:
    """max ln|ρ|/T of the monodromy matrix of the linear bending model
    M q̈ + (C₀ + v C₁) q̇ + (K₀ + v² K₂ + v̇ K₃) q = 0 under v = v₀(1 + μ sin Ωt), by
    direct integration over one period T = 2π/Ω (DOP853). C₁, K₂ from the linear matrices
    at two speeds; K₃ = μf Σ ∫(L − x) NᵀN_xx dx of the fluid acceleration, assembled
    here from the NumPy reference's shape functions."""
    from reference import numpy_pipe as ref
    from scipy.integrate import solve_ivp

    n = pipe.n_elements
    m0, c0, k0 = pf.global_matrices(pipe, 0.0)
    _, c_1, k_1 = pf.global_matrices(pipe, 1.0)
    l = pipe.length / n
    xg, wg = np.polynomial.legendre.leggauss(5)
    xs, wq = 0.5 * l * (xg + 1.0), 0.5 * l * wg
    shp, _, shp_xx, _, _ = ref.shape_functions(xs, l)
    loc = np.array([np.einsum("g,gi,gj->ij", wq * (pipe.length - j * l - xs), shp, shp_xx) for j in range(n)])
    k3 = pipe.fluid_mass_per_length * ref._assemble(loc, n)
    keep = [i for i in range(3 * n) if i % 3]
    m0, c0, c1, k0, k2, k3 = (a[np.ix_(keep, keep)] for a in (m0, c0, c_1 - c0, k0, k_1 - k0, k3))
    mi = np.linalg.inv(m0)
    d = m0.shape[0]
    period = 2 * math.pi / omega

    def rhs(t, z):
        zz = z.reshape(2 * d, 2 * d)
        v = v0 * (1 + mu * math.sin(omega * t))
        vdot = v0 * mu * omega * math.cos(omega * t)
        q, qd = zz[:d], zz[d:]
        return np.vstack([qd, -mi @ ((c0 + v * c1) @ qd + (k0 + v * v * k2 + vdot * k3) @ q)]).ravel()

    sol = solve_ivp(rhs, (0.0, period), np.eye(2 * d).ravel(), method="DOP853", rtol=1e-10, atol=1e-12)
    rho = np.abs(np.linalg.eigvals(sol.y[:, -1].reshape(2 * d, 2 * d))).max()
    return math.log(rho) / period


@pytest.mark.parametrize(("omega", "inside"), [(125.0, True), (90.0, False), (150.0, False)])
def test_pulsating_flow_grows_inside_the_floquet_parametric_region_and_decays_outside(omega, inside):
    # v = 21(1 + 0.15 sin Ωt) m/s, mean below v_cr = 21.63 m/s (steady 21 m/s: Re λ = −6.9/s):
    # Floquet puts the principal parametric region of the flutter mode (ω ≈ 61 rad/s)
    # around Ω ≈ 2ω; the non-linear simulation at small amplitude grows or decays at the
    # Floquet exponent
    p = pf.Pipe.lin_tsai_1997()
    v0, mu, dt = 21.0, 0.15, 1e-4
    rate = _floquet_exponent(p, v0, mu, omega)
    assert (rate > 1.0) if inside else (rate < -5.0), rate
    duration = 3.0 if inside else 1.5
    res = pf.Simulation(p, lambda t: v0 * (1 + mu * math.sin(omega * t)), duration, dt=dt,
                        initial_tip_displacement=1e-5, record=["tip"]).run()
    w = np.abs(np.asarray(res.tip)[:, 1])
    i = np.where((w[1:-1] > w[:-2]) & (w[1:-1] >= w[2:]))[0] + 1
    late = res.t[i] > 0.5  # the other modes (Re λ < −20/s) have died out
    slope = np.polyfit(res.t[i][late], np.log(w[i][late]), 1)[0]
    assert abs(slope - rate) <= 0.1 * abs(rate) + 0.2, (slope, rate)


def test_an_unsteady_run_saves_and_loads_with_its_flow_samples(tmp_path):
    p = pf.Pipe.lin_tsai_1997(orientation="hanging", springs=[(0.5, 10.0, 0.0)])
    sim = pf.Simulation(p, lambda t: 20.0 + 5.0 * t, 0.1)
    res = sim.run()
    res.save(tmp_path / "u.npz")
    back = pf.load(tmp_path / "u.npz")
    assert back.inputs == sim
    np.testing.assert_array_equal(back.inputs.flow_speed, 20.0 + 5.0 * 1e-3 * np.arange(101))


def test_energy_balance_closes_under_unsteady_flow():
    # the work of the time-varying fluid terms is in the balance: a ramp closes it at Δt = 1 ms;
    # for fast pulsation (v̇ up to 390 m/s²) the residual is a time-step error that falls with Δt
    ramp = pf.Simulation(pf.Pipe.lin_tsai_1997(), lambda t: 20.0 + 5.0 * t, 0.5).run()
    assert ramp.diagnostics.energy_residual < 1e-3

    def pulsating(dt):
        flow = lambda t: 21.0 * (1 + 0.15 * math.sin(125.0 * t))  # noqa: E731
        return pf.Simulation(pf.Pipe.lin_tsai_1997(), flow, 0.5, dt=dt).run().diagnostics.energy_residual

    coarse, fine = pulsating(1e-3), pulsating(2e-4)
    assert fine < 1e-3 and fine < coarse / 3, (coarse, fine)


@pytest.mark.parametrize("orientation", ["hanging", "standing"])
@pytest.mark.parametrize("factor", [0.97, 1.03])
def test_small_motions_of_a_vertical_nonlinear_pipe_grow_at_the_rate_of_the_linear_model_with_its_weight(
        orientation, factor):
    # the non-linear model carries the weight as a dead load on rotating elements, the linear
    # one as the geometric stiffness ∫T N_xᵀN_x (verified against the Galerkin solution):
    # near v_cr both give the same growth rate (to the O(l²) difference of the two forms and
    # the fit, within 5 % at the paper's 10 elements)
    p = pf.Pipe.lin_tsai_1997(orientation=orientation)
    v = factor * pf.flutter(p).flow_speed
    lam = pf.modes(p, v).bending.eigenvalues
    rate = lam.real.max()
    res = pf.Simulation(p, v, 1.5, dt=5e-4, initial_tip_displacement=1e-4, record=["tip"]).run()
    w = np.abs(np.asarray(res.tip)[:, 1])
    i = np.where((w[1:-1] > w[:-2]) & (w[1:-1] >= w[2:]))[0] + 1
    late = res.t[i] > 0.5
    slope = np.polyfit(res.t[i][late], np.log(w[i][late]), 1)[0]
    assert abs(slope - rate) <= 0.05 * abs(rate), (slope, rate)


def test_the_control_law_follows_an_unsteady_flow_through_the_critical_speed():
    # (21) uses the K̂ of each step, built at v(t_{k+1}): a ramp 20 → 25 m/s through
    # v_cr = 21.6 m/s grows to a large limit-cycle amplitude uncontrolled, and decays under
    # the paper's mid-span control
    p = pf.Pipe.lin_tsai_1997()
    control = pf.Control(actuators=[0.5], q_over_w=6.0)
    tips = {c is None: np.abs(pf.Simulation(p, lambda t: 20.0 + 5.0 * t, 1.0, control=c,
                                            record=["tip"]).run().tip[-200:, 1]).max()
            for c in (None, control)}
    assert tips[True] > 0.05 > 1e3 * tips[False], tips
