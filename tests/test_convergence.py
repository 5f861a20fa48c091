"""``pipeflow.convergence.check_convergence`` (reruns at Δt/2, Δt/4, 2n and 4n elements, observed orders, intervals).

The reference numbers come from outside the time stepper:

* Average-acceleration Newmark (β = 1/4, γ = 1/2) on a linear system M ẍ + C ẋ + K x = 0
  is the trapezoidal rule on (x, ẋ), so each eigenvalue λ of the semi-discrete (FE)
  system is mapped exactly to λ̃ = (2/Δt) artanh(λΔt/2) = λ[1 + (λΔt)²/12 + …]: the
  relative period elongation of a lightly damped mode is (ωΔt)²/12 to leading order.
  λ comes from the FE eigenvalue problem (``pf.eigenvalues``), not from a run.
* Generalized-α (Chung & Hulbert 1993) is second-order accurate.
* The Hermite beam element's natural frequencies converge as h⁴ (checked here against
  the FE eigenvalues at 10, 20, 40 and 80 elements): the check observes that order from
  10, 20 and 40 elements.

The linear case: the paper's pipe (10 elements) at 21.6 m/s, just below its flutter
speed (21.63 m/s): the flutter mode λ = −0.259 + 62.97j 1/s (10.02 Hz) decays slowly and
the other modes decay at ≥ 40 1/s, so after 1 s the tip w is that one mode. A 0.1 mm
start keeps the response linear (geometric terms ~ (w/L)² ≈ 2e-8). Measured when this
file was written (Δt = 1 ms): frequency 10.01877 Hz, Δt/2 change +2.48e-4 (trapezoidal
prediction +2.477e-4), observed order 1.99; the crossing-rate frequency sits 2e-5 below
Im λ̃/2π (the window's mean is not the mode's centre while it decays), equally in every
run, so it cancels in the changes.
"""

from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pipeflow as pf
import pytest
from pipeflow.convergence import ConvergenceReport, check_convergence, levels, richardson

#: The paper's lagged scheme gains energy at its step on a limit cycle (uncontrolled): the
#: diagnostics warn (pipeflow.results.ENERGY_IMBALANCE_LIMIT); tests of other properties of such runs
#: leave that warning out.
ENERGY_DRIFT = "ignore:.*the work–energy balance is off:pipeflow.NumericalWarning"


PIPE = pf.Pipe.lin_tsai_1997()
V = 21.6
DT = 1e-3


def linear_case(duration: float = 2.0, **changes) -> pf.Simulation:
    options = dict(dt=DT, initial_tip_displacement=1e-4, scheme="paper")
    options.update(changes)
    return pf.Simulation(PIPE, V, duration, **options)


def flutter_mode(n_elements: int) -> complex:
    """The least damped bending eigenvalue λ [1/s] of the FE model at V."""
    p = PIPE.replace(n_elements=n_elements)
    lam = [x for x, axial in zip(pf.eigenvalues(p, V), pf.axial_flags(p, V), strict=True) if not axial]
    return max(lam, key=lambda x: x.real)


def trapezoidal_hz(lam: complex, dt: float) -> float:
    """Frequency [Hz] of the mode λ under average-acceleration Newmark with step dt."""
    return (2.0 / dt * np.arctanh(lam * dt / 2.0)).imag / (2 * math.pi)


@pytest.fixture(scope="module")
def report() -> ConvergenceReport:
    return check_convergence(linear_case())


def test_dt_change_is_the_newmark_period_error(report):
    lam = flutter_mode(10)
    f = report["frequency"]
    predicted = trapezoidal_hz(lam, DT / 2) / trapezoidal_hz(lam, DT) - 1
    assert f.change_dt == pytest.approx(predicted, rel=0.02)
    # and the leading term (ωΔt)²/12 · (1 − 1/4) of the period elongation
    omega = abs(lam)
    assert f.change_dt == pytest.approx((omega * DT) ** 2 / 12 * 0.75, rel=0.03)


def test_dt_order_is_observed_as_two(report):
    f = report["frequency"]
    assert f.dt_order_observed
    assert f.dt_order == pytest.approx(2.0, abs=0.05)


def test_dt_error_of_the_base_run_is_the_period_elongation(report):
    """Richardson's e_Δt is the base run's frequency minus the Δt → 0 limit, which for
    the trapezoidal map is f̃(Δt) − Im λ/2π."""
    lam = flutter_mode(10)
    f = report["frequency"]
    exact = trapezoidal_hz(lam, DT) - lam.imag / (2 * math.pi)
    assert f.error_dt == pytest.approx(exact, rel=0.02)
    assert f.error_dt / f.base == pytest.approx(-((abs(lam) * DT) ** 2) / 12, rel=0.03)


def test_mesh_change_is_the_fe_frequency_change(report):
    f = report["frequency"]
    predicted = trapezoidal_hz(flutter_mode(20), DT) / trapezoidal_hz(flutter_mode(10), DT) - 1
    assert f.change_elements == pytest.approx(predicted, rel=0.05)


def test_observed_mesh_order_is_the_hermite_h4_and_gives_the_mesh_error(report):
    hz = [flutter_mode(n).imag / (2 * math.pi) for n in (10, 20, 40, 80)]
    orders = [math.log2((hz[i] - hz[i + 1]) / (hz[i + 1] - hz[i + 2])) for i in range(2)]
    assert orders == pytest.approx([4.0, 4.0], abs=0.1)  # Hermite frequencies: h⁴
    true_mesh_error = hz[0] - hz[3]  # 80 elements: converged to 2e-9 relative
    f = report["frequency"]
    # observed from 10, 20, 40 elements; against the nominal 2 it is flagged, not extrapolated
    assert f.mesh_order == pytest.approx(4.0, abs=0.1)
    assert not f.asymptotic and "not yet asymptotic" in f.note
    assert f.error_elements / true_mesh_error == pytest.approx(1.0, abs=0.05)
    # with the nominal order 4 the levels are asymptotic and the remainder is extrapolated
    f4 = check_convergence(linear_case(), metrics=("frequency",), mesh_order=4.0)["frequency"]
    assert f4.asymptotic and f4.note == ""
    assert f4.error_elements / true_mesh_error == pytest.approx(1.0, abs=0.05)
    assert f4.interval[1] - f4.interval[0] < f.interval[1] - f.interval[0]


def test_errors_add_up_and_ok(report):
    f = report["frequency"]
    assert abs(f.interaction) < 1e-5
    assert f.relative_error == pytest.approx((f.error_dt + f.error_elements) / f.estimate)
    # the frequency is converged to about 2.4e-4 (Δt and mesh errors of opposite sign)
    assert f.ok(1e-3) and not f.ok(1e-4)
    # cost and peak moment do not apply without control and do not count
    assert not report["cost"].applicable and not report["peak_moment"].applicable
    assert report["cost"].ok(0.0)
    # the amplitude is not converged in the mesh (the decay rate changes by 30 % from 10
    # to 20 elements: −0.259 vs −0.178 1/s), so the report as a whole is ok only loosely
    assert report.ok(0.5) and not report.ok(1e-3)


def test_generalized_alpha_is_second_order():
    rep = check_convergence(linear_case(scheme="accurate"), metrics=("frequency",))
    f = rep["frequency"]
    assert f.dt_order_observed and f.dt_order == pytest.approx(2.0, abs=0.1)


def test_richardson_on_known_sequences():
    # first order: the error is exact and the order is observed as 1
    e, p, obs = richardson(1.0 + 0.1, 1.0 + 0.05, 1.0 + 0.025)
    assert obs and p == pytest.approx(1.0) and e == pytest.approx(0.1)
    # second order with an h³ term: the estimate is off by O(h³) only
    f = [3.0 + 0.7 * h**2 + 0.2 * h**3 for h in (0.1, 0.05, 0.025)]
    e, p, obs = richardson(*f)
    assert obs and p == pytest.approx(2.0, abs=0.1) and f[0] - e == pytest.approx(3.0, abs=1e-5)
    # not monotone or at round-off: the nominal order, not observed
    assert richardson(1.0, 1.1, 0.95)[1:] == (2.0, False)
    assert richardson(1.0, 1.0 + 1e-16, 1.0)[1:] == (2.0, False)
    # a given order is used as is
    e, p, obs = richardson(1.0 + 0.1, 1.0 + 0.05, order=1.0)
    assert (p, obs) == (1.0, False) and e == pytest.approx(0.1)


def test_levels_on_known_sequences():
    # second order, asymptotic: the remainder beyond h/4 is extrapolated, the interval holds 3
    f = [3.0 + 0.7 * h**2 + 0.2 * h**3 for h in (0.1, 0.05, 0.025)]
    lv = levels(*f, nominal=2.0)
    assert lv.asymptotic and lv.observed and lv.order == pytest.approx(2.0, abs=0.1)
    assert abs(f[0] - lv.error - 3.0) <= lv.half_width == pytest.approx(1.25 * abs(lv.tail))
    # first order against a nominal 2: flagged, nothing extrapolated, U covers the truth
    f = [1.0 + 0.1, 1.0 + 0.05, 1.0 + 0.025]
    lv = levels(*f, nominal=2.0)
    assert not lv.asymptotic and lv.order == pytest.approx(1.0) and lv.tail == 0.0
    assert abs(f[0] - lv.error - 1.0) <= lv.half_width and "not yet asymptotic" in lv.note
    # not monotone: no order, flagged
    lv = levels(1.0, 1.1, 1.05)
    assert lv.order is None and not lv.asymptotic and abs(1.0 - lv.error - 1.05) <= lv.half_width
    # at round-off: converged
    lv = levels(1.0, 1.0 + 1e-16, 1.0)
    assert lv.asymptotic and lv.tail == 0.0 and lv.half_width < 1e-12
    # an assumed order from two levels: Roache's two-grid factor 3
    lv = levels(1.0 + 0.1, 1.0 + 0.025, order=2.0)
    assert lv.error == pytest.approx(0.1) and lv.half_width == pytest.approx(3 * 0.025)


def test_controlled_run_reports_cost_and_peak_moment():
    sim = pf.Simulation(PIPE, 22.0, 0.6, control=pf.Control([0.5], q_over_w=6.0), scheme="paper")
    rep = check_convergence(sim, window=0.5, dt_order=2.0)
    assert "dt/4" not in rep.runs and not rep.failures
    base = sim.run()
    cost, peak = rep["cost"], rep["peak_moment"]
    assert cost.applicable and peak.applicable
    # the metrics' definitions, from a run of the simulation as given
    assert cost.base == pytest.approx(DT * np.sum(base.cost_history[1:]), rel=1e-12)
    assert peak.base == pytest.approx(np.max(np.abs(base.control_input)), rel=1e-12)
    assert cost.dt_order == 2.0 and not cost.dt_order_observed
    text = rep.to_text()
    assert "Controlled run" in text and "peak_moment" in text and repr(rep) == text


@pytest.mark.filterwarnings(ENERGY_DRIFT)
def test_failed_runs_are_reported():
    """2n = 12 000 and 4n = 24 000 elements are above the largest mesh: those runs fail, named."""
    sim = pf.Simulation(PIPE.replace(n_elements=6000), 22.0, 0.004, scheme="paper")
    rep = check_convergence(sim, window=0.004, metrics=("frequency",), dt_order=2.0)
    assert [f.run for f in rep.failures] == ["2n", "4n", "dt/2, 2n"]
    assert all("n_elements" in f.message for f in rep.failures)
    assert not rep.ok(1.0)
    assert "FAILED run 2n" in rep.to_text()
    assert rep["frequency"].estimate is None


def test_executor_gives_the_same_report():
    sim = linear_case(duration=1.5)
    a = check_convergence(sim, metrics=("frequency", "amplitude"))
    with ThreadPoolExecutor(2) as ex:
        b = check_convergence(sim, metrics=("frequency", "amplitude"), executor=ex)
    for name in ("frequency", "amplitude"):
        assert dict(a[name].values) == dict(b[name].values)


def test_callable_metric_and_base_acceleration_resampling():
    n = 1500
    acc = 0.1 * np.sin(np.arange(n + 1) * DT * 2 * math.pi * 3.0)
    sim = linear_case(duration=n * DT, base_acceleration=acc)

    def final_tip(res):
        return float(res.tip_displacement[-1])

    rep = check_convergence(sim, metrics=(final_tip,), dt_order=2.0)
    assert rep["final_tip"].base is not None and not rep.failures
    fine = rep.runs["dt/2"].base_acceleration
    assert fine.shape == (2 * n + 1,)
    np.testing.assert_array_equal(fine[::2], acc)
    np.testing.assert_allclose(fine[1::2], 0.5 * (acc[:-1] + acc[1:]), rtol=0, atol=1e-15)


def test_bad_input():
    sim = linear_case()
    with pytest.raises(ValueError, match="initial_displacement"):
        check_convergence(sim.replace(initial_displacement=np.zeros((PIPE.n_nodes, 3))))
    with pytest.raises(ValueError, match="metrics"):
        check_convergence(sim, metrics=("amplitud",))
    with pytest.raises(ValueError, match="window"):
        check_convergence(sim, window=0.0)
    with pytest.raises(ValueError, match="dt_order"):
        check_convergence(sim, dt_order=-1.0)
    with pytest.raises(ValueError, match="rtol"):
        check_convergence(sim, metrics=("frequency",), dt_order=2.0).ok(float("nan"))
