"""Verification of the non-linear dynamics (§2, (1)–(9), (A7)): static elastica, energy, convergence
in Δt and elements, linear decay/growth rates, the limit cycle, the bifurcation diagram,
bad input and divergence, save/load.

Everything runs on the paper's pipe (Lin & Tsai 1997 §4, exact annulus I, 10 elements
unless stated). With it the linear flutter speed of the 10-element mesh is ≈ 21.63 m/s at
≈ 10.0 Hz (``pf.flutter``).

Reference values, measured when this file was written (Δt = 1e-3 unless stated):

* elastica, PL²/EI = 1/2/5/10, error in tip w: 10 el. 7.9e-5/3.2e-4/8.5e-4/1.3e-3 L,
  40 el. 6.7e-6/2.9e-5/1.0e-4/2.0e-4 L (shortening ≤ 1.9e-4 L and ≤ 5.4e-5 L);
* energy drift over 2 s at v = 0: tip 0.2 m 1.23e-2 (Δt 1e-3), 6.11e-3 (5e-4), ratio 2.01;
  with iterations=20 2.6e-5; tip 1 mm 2.97e-7, tip 0.1 mm 2.97e-9 (ratio 99.9);
* 18 m/s decay: fitted rate −8.997 1/s vs Re λ = −8.994 1/s (+0.03 %);
* 22 m/s growth: fit over 0–0.3 s +3.155 1/s vs Re λ = +2.918 1/s (+8.1 %, the first
  peak at 0.07 s still carries the decaying modes); over 0.1–0.3 s +2.881 (−1.2 %);
* 22 m/s limit cycle: 0.09393 m at 10.15 Hz (paper), 0.09403 m at 10.16 Hz (consistent),
  the 0.01 m and 0.05 m starts agree to ≈ 1e-5 relative.
"""

from __future__ import annotations

import math
import re
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

import analytic  # noqa: E402
import pipeflow as pf  # noqa: E402

#: The paper's lagged scheme gains energy at its step on a limit cycle (uncontrolled): the
#: diagnostics warn (pipeflow.results.ENERGY_IMBALANCE_LIMIT); tests of other properties of such runs
#: leave that warning out.
ENERGY_DRIFT = "ignore:.*the work–energy balance is off:pipeflow.NumericalWarning"


UNCONVERGED = "ignore:.*did not converge within:RuntimeWarning"


@pytest.fixture(scope="module")
def pipe() -> pf.Pipe:
    return pf.Pipe.lin_tsai_1997()


# ---------------------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------------------
def abs_peaks(t: np.ndarray, w: np.ndarray, t0: float, t1: float) -> tuple[np.ndarray, np.ndarray]:
    """Local maxima of |w| (parabolic interpolation through the three samples) in [t0, t1]."""
    a = np.abs(w)
    i = np.arange(1, len(a) - 1)
    k = i[(a[i] > a[i - 1]) & (a[i] >= a[i + 1])]
    y0, y1, y2 = a[k - 1], a[k], a[k + 1]
    off = 0.5 * (y0 - y2) / (y0 - 2 * y1 + y2)
    tp = t[k] + off * (t[1] - t[0])
    yp = y1 - 0.25 * (y0 - y2) * off
    keep = (tp >= t0) & (tp <= t1)
    return tp[keep], yp[keep]


def peak_rate(t, w, t0, t1) -> tuple[float, int]:
    """Slope of log |w| peaks against time over [t0, t1] and the number of peaks."""
    tp, yp = abs_peaks(t, w, t0, t1)
    assert len(tp) >= 3, f"only {len(tp)} peaks in [{t0}, {t1}] s"
    return float(np.polyfit(tp, np.log(yp), 1)[0]), len(tp)


def frequency(t: np.ndarray, w: np.ndarray) -> float:
    """Mean frequency [Hz] from the upward zero crossings of w (linear interpolation)."""
    s = np.signbit(w)
    k = np.nonzero(s[1:] != s[:-1])[0]
    tc = t[k] - w[k] * (t[k + 1] - t[k]) / (w[k + 1] - w[k])
    up = tc[w[k + 1] > w[k]]
    assert len(up) >= 3, "no oscillation"
    return (len(up) - 1) / (up[-1] - up[0])


def least_damped(pipe: pf.Pipe, v: float) -> complex:
    lam = pf.modes(pipe, v).bending.eigenvalues
    return complex(lam[np.argmax(lam.real)])


def energy_drift(pipe, w0, dt, iterations=0, formulation="paper", duration=2.0) -> float:
    """max_t |E(t)/E(0) − 1| at v = 0 from the static start with tip w = w0."""
    s = pf.Stepper(pf.Simulation(pipe, 0.0, dt, scheme="custom", dt=dt, initial_tip_displacement=w0, formulation=formulation,
                                 iterations=iterations))
    e0 = s.energy
    worst = 0.0
    for _ in range(round(duration / dt)):
        s.step()
        worst = max(worst, abs(s.energy / e0 - 1.0))
    return worst


# ---------------------------------------------------------------------------------------
# 1. static large deflection vs the exact elastica
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("n_el, tol", [(10, 2e-3), (40, 3e-4)])
@pytest.mark.parametrize("alpha", [1.0, 2.0, 5.0, 10.0])
def test_static_elastica(n_el, tol, alpha):
    p = pf.Pipe.lin_tsai_1997(n_elements=n_el)
    L, EI = p.length, p.bending_stiffness
    d = pf.static_deflection(p, alpha * EI / L**2)
    assert d.shape == (n_el + 1, 3)
    assert np.all(d[0] == 0.0)
    assert np.all(np.isfinite(d))
    delta, shortening = analytic.elastica_tip(alpha)
    assert abs(d[-1, 1] / L - delta) <= tol, (d[-1, 1] / L, delta)
    assert abs(-d[-1, 0] / L - shortening) <= tol, (-d[-1, 0] / L, shortening)


def test_elastica_reference_values():
    """The test's own elastica reproduces Bisshopp & Drucker's table."""
    table = {1: (0.30172, 0.05643), 2: (0.49346, 0.16064), 5: (0.71379, 0.38763), 10: (0.81061, 0.55500)}
    for alpha, (delta, short) in table.items():
        d, s = analytic.elastica_tip(alpha)
        assert abs(d - delta) < 1e-5 and abs(s - short) < 1e-5


def test_static_deflection_small_force_is_linear(pipe):
    """A tiny tip force gives the linear cantilever PL³/3EI."""
    P = 1e-6
    d = pf.static_deflection(pipe, P)
    lin = P * pipe.length**3 / (3 * pipe.bending_stiffness)
    assert d[-1, 1] == pytest.approx(lin, rel=1e-9)


# ---------------------------------------------------------------------------------------
# 2. energy at v = 0
# ---------------------------------------------------------------------------------------
def test_energy_drift_first_order_in_dt(pipe):
    """Tip 0.2 m: the paper scheme's drift shrinks in proportion to Δt (lagged R_f)."""
    d1 = energy_drift(pipe, 0.2, 1e-3)
    d2 = energy_drift(pipe, 0.2, 5e-4)
    print(f"energy drift 0.2 m: dt=1e-3 {d1:.4g}, dt=5e-4 {d2:.4g}, ratio {d1 / d2:.4f}")
    assert 1.6 <= d1 / d2 <= 2.5, (d1, d2)


@pytest.mark.parametrize("formulation", ["paper", "consistent"])
def test_energy_with_iterations(pipe, formulation):
    """Tip 0.2 m with iterations=20: the drift stays within 1e-4 over 2 s."""
    d = energy_drift(pipe, 0.2, 1e-3, iterations=20, formulation=formulation)
    print(f"energy drift 0.2 m, iterations=20, {formulation}: {d:.4g}")
    assert d <= 1e-4


def test_energy_drift_quadratic_in_amplitude(pipe):
    """The drift is O(amplitude²): 1 mm / 0.1 mm ≈ 100, and tiny at 0.1 mm."""
    big = energy_drift(pipe, 1e-3, 1e-3)
    small = energy_drift(pipe, 1e-4, 1e-3)
    print(f"energy drift: 1 mm {big:.4g}, 0.1 mm {small:.4g}, ratio {big / small:.2f}")
    assert small < 1e-7
    assert 50 <= big / small <= 200


def test_energy_conserved_1mm(pipe):
    """The issue's claim: v = 0, tip 1 mm, E constant within 1e-6 relative over 2 s.

    From pipeflow's own start (the non-linear static shape) the drift is 2.97e-7: the claim
    holds. (The ≈ 4.6e-6 of the Rust unit test comes from its start in the *linear* tip-load
    shape, u = 0, whose un-equilibrated chord stretch excites axial vibration; the NumPy
    reference gives 4.64e-6 from that shape and 2.97e-7 from this one.)
    """
    d = energy_drift(pipe, 1e-3, 1e-3)
    print(f"energy drift 1 mm: {d:.4g}")
    assert d <= 1e-6


# ---------------------------------------------------------------------------------------
# 3. convergence in Δt and in elements
# ---------------------------------------------------------------------------------------
def _tip_at_end(pipe, dt, formulation, iterations, v=22.0, duration=0.5):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        r = pf.simulate(pipe, v, duration, scheme="custom", dt=dt, formulation=formulation, iterations=iterations)
    return float(r.tip_displacement[-1])


@pytest.mark.parametrize(
    "formulation, iterations, order",
    [("consistent", 20, 2), ("paper", 20, 2), ("paper", 0, 1)],
)
@pytest.mark.filterwarnings(ENERGY_DRIFT)
def test_convergence_in_dt(pipe, formulation, iterations, order):
    """22 m/s, tip w at 0.5 s, Δt = 2e-3 … 2.5e-4: successive differences shrink by ≈ 2^order.

    Second order with converged corrector passes (trapezoidal Newmark), first order in the
    paper's one-solve scheme (the lagged R_f). Measured ratios: consistent/20 4.02, 4.07;
    paper/20 4.02, 4.07; paper/0 2.04, 1.99.
    """
    ws = np.array([_tip_at_end(pipe, dt, formulation, iterations) for dt in (2e-3, 1e-3, 5e-4, 2.5e-4)])
    d = np.abs(np.diff(ws))
    ratios = d[:-1] / d[1:]
    print(f"{formulation}/{iterations}: tip w(0.5 s) = {ws}, ratios {ratios}")
    target = 2.0**order
    assert np.all(np.abs(ratios - target) <= 0.125 * target), ratios


@pytest.mark.filterwarnings(ENERGY_DRIFT)
@pytest.mark.parametrize("formulation, iterations", [("consistent", 20), ("paper", 0)])
def test_convergence_in_elements(pipe, formulation, iterations):
    """22 m/s, Δt = 1e-3, tip w at 0.5 s with 10/20/40 elements: the differences shrink."""
    ws = np.array(
        [_tip_at_end(pipe.replace(n_elements=n), 1e-3, formulation, iterations) for n in (10, 20, 40)]
    )
    d = np.abs(np.diff(ws))
    print(f"{formulation}/{iterations}: tip w(0.5 s) for 10/20/40 el. = {ws}, differences {d}")
    assert d[1] < d[0]


# ---------------------------------------------------------------------------------------
# 4. linear rates: decay at 18 m/s, growth at 22 m/s
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("formulation", ["paper", "consistent"])
def test_decay_at_18_matches_least_damped_mode(pipe, formulation):
    """18 m/s, 1 mm start: log |w| peaks decay at Re λ of the least-damped bending mode (2 %).

    The fit window is 0.2–0.95 s, not 1–4 s: Re λ = −9.0 1/s, so by 1 s the mode is down
    to ~1e-7 m, the level of the neutral axial vibration and round-off, and later peaks
    are noise. From 0.2 s on, the next mode (Re λ = −23.6 1/s) is below 1 %.
    """
    r = pf.simulate(pipe, 18.0, 1.0, scheme="custom", initial_tip_displacement=1e-3, formulation=formulation)
    rate, n = peak_rate(r.t, r.tip_displacement, 0.2, 0.95)
    lam = least_damped(pipe, 18.0)
    print(f"18 m/s {formulation}: fitted {rate:.5g} 1/s over {n} peaks, Re λ = {lam.real:.5g} 1/s "
          f"({rate / lam.real - 1:+.3%})")
    assert lam.real < 0
    assert rate == pytest.approx(lam.real, rel=0.02)


@pytest.mark.xfail(strict=True, reason=(
    "fit over 0-0.3 s: +3.155 1/s vs Re lambda = +2.918 1/s (+8.1 %, paper and consistent): the "
    "first |w| peak (0.07 s) still carries the decaying modes (Re lambda -31 ... -54 1/s)"
))
def test_growth_at_22_over_0_to_0p3s(pipe):
    """Issue's window: log |w| peaks over 0–0.3 s from a 1 mm start, within 5 % of Re λ."""
    r = pf.simulate(pipe, 22.0, 0.3, initial_tip_displacement=1e-3, scheme="paper")
    rate, _ = peak_rate(r.t, r.tip_displacement, 0.0, 0.3)
    lam = least_damped(pipe, 22.0)
    assert rate == pytest.approx(lam.real, rel=0.05), (rate, lam.real)


@pytest.mark.parametrize("formulation", ["paper", "consistent"])
def test_growth_at_22_matches_unstable_mode(pipe, formulation):
    """The same from 0.1 s (first peak at 0.07 s excluded): within 5 % of Re λ (measured −1.2 %)."""
    r = pf.simulate(pipe, 22.0, 0.3, scheme="custom", initial_tip_displacement=1e-3, formulation=formulation)
    rate, n = peak_rate(r.t, r.tip_displacement, 0.1, 0.3)
    lam = least_damped(pipe, 22.0)
    print(f"22 m/s {formulation}: fitted {rate:.5g} 1/s over {n} peaks, Re λ = {lam.real:.5g} 1/s "
          f"({rate / lam.real - 1:+.3%}), f = {lam.imag / (2 * math.pi):.4g} Hz")
    assert lam.real > 0
    assert rate == pytest.approx(lam.real, rel=0.05)


# ---------------------------------------------------------------------------------------
# 5. limit cycle at 22 m/s, bifurcation diagram
# ---------------------------------------------------------------------------------------
@pytest.mark.filterwarnings(ENERGY_DRIFT)
@pytest.mark.parametrize("formulation", ["paper", "consistent"])
def test_limit_cycle_at_22(pipe, formulation):
    """5 s runs from 0.01 m and 0.05 m: the same amplitude (max |tip w| in the last second)
    within 1 %, at a frequency near 10 Hz (the linear flutter frequency at 22 m/s is 10.2 Hz)."""
    amps, freqs = [], []
    for w0 in (0.01, 0.05):
        r = pf.simulate(pipe, 22.0, 5.0, scheme="custom", initial_tip_displacement=w0, formulation=formulation)
        last = r.t >= 4.0
        amps.append(np.abs(r.tip_displacement[last]).max())
        freqs.append(frequency(r.t[last], r.tip_displacement[last]))
    print(f"22 m/s {formulation}: amplitudes {amps}, frequencies {freqs} Hz")
    assert amps[1] == pytest.approx(amps[0], rel=0.01)
    assert amps[0] > 0.05  # a developed limit cycle, far above the 1 mm-scale linear regime
    for f in freqs:
        assert abs(f - 10.0) <= 0.5


SPEEDS = (21.8, 22.0, 22.5, 23.0, 24.0)


@pytest.fixture(scope="module")
def bifurcation(pipe):
    """Limit cycles for 10 s runs at SPEEDS, both formulations, the accurate scheme's numerics, Δt = 1e-3.

    The paper's one-solve scheme (iterations=0) at Δt = 1e-3 is not used here: it goes
    numerically unstable at large amplitude (see test_paper_scheme_diverges_at_24).
    """
    v_cr = pf.flutter(pipe).flow_speed
    out = {}
    for formulation in ("paper", "consistent"):
        rows = []
        for v in SPEEDS:
            numerics = {**pf.simulation.SCHEMES["accurate"], "formulation": formulation}
            r = pf.simulate(pipe, v, 10.0, scheme="custom", **numerics)
            assert r.stats.unconverged == 0
            w = r.tip_displacement
            last = r.t >= 9.0
            prev = (r.t >= 8.0) & (r.t < 9.0)
            amp = float(np.abs(w[last]).max())
            rows.append((v, amp, frequency(r.t[last], w[last]), float(np.abs(w[prev]).max()) / amp - 1))
        out[formulation] = np.array(rows)
    return v_cr, out


@pytest.mark.slow
@pytest.mark.parametrize("formulation", ["paper", "consistent"])
def test_bifurcation_diagram(bifurcation, formulation, record_property):
    """Amplitude grows with v and the frequency stays in 8–12 Hz. Whether amplitude² is
    linear in v − v_cr (a supercritical Hopf) is reported, not asserted."""
    v_cr, table = bifurcation
    v, amp, freq, settle = table[formulation].T
    x, y = v - v_cr, amp**2
    slope, icpt = np.polyfit(x, y, 1)
    r2 = 1 - np.sum((y - np.polyval([slope, icpt], x)) ** 2) / np.sum((y - y.mean()) ** 2)
    s3, i3 = np.polyfit(x[:3], y[:3], 1)
    print(f"\n{formulation} (iterations=20, dt=1e-3), v_cr = {v_cr:.4f} m/s")
    for row in table[formulation]:
        print("  v = {:5.2f} m/s: amplitude {:.5f} m, f = {:.3f} Hz, last-second change {:+.1e}".format(*tuple(row)))
    print(f"  A² = {slope:.5g}·(v − v_cr) + {icpt:.4g}, R² = {r2:.5f}, onset from fit "
          f"{v_cr - icpt / slope:.3f} m/s (first three speeds: {v_cr - i3 / s3:.3f} m/s)")
    record_property(f"bifurcation_{formulation}", dict(
        v_cr=v_cr, table=table[formulation].tolist(), slope=slope, intercept=icpt, r2=r2))
    assert np.all(np.diff(amp) > 0), amp
    assert np.all((freq >= 8.0) & (freq <= 12.0)), freq
    assert np.all(np.abs(settle) < 1e-3), settle  # the runs have reached their limit cycles


@pytest.mark.filterwarnings(ENERGY_DRIFT)
def test_paper_scheme_diverges_at_24(pipe):
    """The paper's one-solve scheme (R_f and matrices lagged) at Δt = 1e-3 is numerically
    unstable at the large limit-cycle amplitude of 24 m/s: after ≈ 6.7 s it blows up (the
    NumPy reference does the same, to 2e-10, up to the blow-up). With Δt = 5e-4 the same run
    is a clean limit cycle (0.2104 m). The error names the step and the time."""
    with pytest.raises(pf.DivergenceError) as exc:
        pf.simulate(pipe, 24.0, 10.0, scheme="paper")
    msg = str(exc.value)
    print(msg)
    m = re.search(r"step (\d+) \(t = ([0-9.eE+-]+) s\)", msg)
    assert m, msg
    assert 1000 < int(m.group(1)) < 10000
    assert float(m.group(2)) == pytest.approx(int(m.group(1)) * 1e-3, rel=1e-9)
    r = pf.simulate(pipe, 24.0, 10.0, dt=5e-4, scheme="paper")
    assert np.all(np.isfinite(r.displacement))
    assert 0.15 < np.abs(r.tip_displacement[r.t >= 9.0]).max() < 0.3


# ---------------------------------------------------------------------------------------
# 6. formulations share the linear problem
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("v", [0.0, 18.0, 22.0])
def test_formulations_share_the_linear_bending_problem(pipe, v):
    """At θ = 0 the paper's boundary terms telescope: both formulations assemble the same
    M and K, and the same C on the bending DOFs, hence the same bending eigenvalues and
    critical speeds; the consistent C adds the axial Coriolis term on the axial DOFs only
    (pf.modes takes no formulation: it uses the consistent, default scheme's, matrices)."""
    (mp, cp, kp), (mc, cc, kc) = (pf.global_matrices(pipe, v, formulation=f) for f in ("paper", "consistent"))
    axial = np.arange(len(mp)) % 3 == 0
    for a, b in ((mp, mc), (kp, kc), (cp[~axial][:, ~axial], cc[~axial][:, ~axial]), (cp[axial][:, ~axial], cc[axial][:, ~axial])):
        scale = max(np.abs(b).max(), np.finfo(float).tiny)
        assert np.abs(a - b).max() <= 1e-12 * scale


# ---------------------------------------------------------------------------------------
# 7. bad input, divergence, no NaN
# ---------------------------------------------------------------------------------------
BAD = [
    (dict(duration=0.0), "duration"),
    (dict(duration=-0.1), "duration"),
    (dict(dt=0.0), "dt"),
    (dict(dt=-1e-3), "dt"),
    (dict(duration=0.01, dt=0.02), "dt"),
    (dict(duration=0.0105), "duration"),
    (dict(duration=float("nan")), "duration"),
    (dict(dt=float("inf")), "dt"),
    (dict(flow_speed=float("nan")), "flow_speed"),
    (dict(flow_speed=float("inf")), "flow_speed"),
    (dict(initial_tip_displacement=0.6858), "initial_tip_displacement"),
    (dict(initial_tip_displacement=-0.7), "initial_tip_displacement"),
    (dict(initial_tip_displacement=float("nan")), "initial_tip_displacement"),
    (dict(formulation="exact"), "formulation"),
    (dict(iterations=-1), "iterations"),
    (dict(iterations=1.5), "iterations"),
    (dict(beta=float("nan")), "beta"),
    (dict(gamma=0.0), "gamma"),
    (dict(base_acceleration=np.full(11, np.nan)), "base_acceleration"),
    (dict(base_acceleration=np.zeros(5)), "base_acceleration"),
    (dict(control="on"), "control"),
]


@pytest.mark.parametrize("bad, name", BAD, ids=[f"{n}-{i}" for i, (_, n) in enumerate(BAD)])
def test_bad_input_names_argument(pipe, bad, name):
    kw = dict(flow_speed=22.0, duration=0.01, dt=1e-3)
    kw.update(bad)
    with pytest.raises(ValueError, match=f"`{name}`"):
        pf.simulate(pipe, **kw, scheme="paper")


@pytest.mark.parametrize(
    "bad, name",
    [(dict(dt=0.0), "dt"), (dict(flow_speed=float("nan")), "flow_speed"), (dict(formulation="x"), "formulation"),
     (dict(iterations=-2), "iterations"), (dict(initial_tip_displacement=1.0), "initial_tip_displacement")],
)
def test_stepper_bad_input_names_argument(pipe, bad, name):
    kw = dict(flow_speed=22.0, duration=1.0)
    kw.update(bad)
    with pytest.raises(ValueError, match=f"`{name}`"):
        pf.Stepper(pf.Simulation(pipe, **kw, scheme="paper"))


def test_divergence_error_names_step_and_time(pipe):
    """60 m/s with Δt = 0.01: |w| passes 10 L within a few steps."""
    assert issubclass(pf.DivergenceError, RuntimeError)
    with pytest.raises(pf.DivergenceError) as exc:
        pf.simulate(pipe, 60.0, 1.0, dt=0.01, scheme="paper")
    msg = str(exc.value)
    m = re.search(r"step (\d+) \(t = ([0-9.eE+-]+) s\)", msg)
    assert m, msg
    k, t = int(m.group(1)), float(m.group(2))
    assert k >= 1 and t == pytest.approx(0.01 * k, rel=1e-9)


def test_stepper_divergence_leaves_finite_state(pipe):
    s = pf.Stepper(pf.Simulation(pipe, 60.0, 1.0, dt=0.01, scheme="paper"))
    with pytest.raises(pf.DivergenceError):
        for _ in range(100):
            s.step()
    assert np.all(np.isfinite(s.displacement)) and np.all(np.isfinite(s.velocity))
    assert np.isfinite(s.energy)


@pytest.mark.filterwarnings(ENERGY_DRIFT)
def test_results_are_finite(pipe):
    c = pf.Control(actuators=[0.5], q_over_w=6, w=1, weighting="nodal")
    ag = pf.random_base_acceleration(0.3, 1e-3, std=1.0, seed=3)
    for kw in (dict(), dict(control=c), dict(base_acceleration=ag, initial_tip_displacement=0.0),
               dict(scheme="custom", formulation="consistent", iterations=5, flow_speed=24.0),
               dict(scheme="accurate", control=c, base_acceleration=ag, flow_speed=24.0)):
        args = dict(flow_speed=22.0, duration=0.3, scheme="paper")
        args.update(kw)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            r = pf.simulate(pipe, **args)
        for name in ("t", "displacement", "velocity", "acceleration", "bending_moment", "control_input",
                     "cost_history"):
            assert np.all(np.isfinite(getattr(r, name))), name


# ---------------------------------------------------------------------------------------
# 8. result conventions, save/load, inputs
# ---------------------------------------------------------------------------------------
def test_result_conventions(pipe):
    r = pf.simulate(pipe, 22.0, 0.2, dt=1e-3, scheme="paper")
    n = 201
    assert r.t.shape == (n,) and r.n_steps == 200
    np.testing.assert_allclose(r.t, 1e-3 * np.arange(n), rtol=0, atol=1e-12)
    assert r.displacement.shape == (n, pipe.n_nodes, 3) == r.velocity.shape == r.acceleration.shape
    assert np.all(r.displacement[:, 0] == 0) and np.all(r.velocity[:, 0] == 0)
    assert r.bending_moment.shape == (n, pipe.n_nodes)
    assert r.control_input.shape == (n, 0)
    np.testing.assert_array_equal(r.tip_displacement, r.displacement[:, -1, 1])
    assert r.tip_displacement[0] == pytest.approx(0.05, abs=1e-12 * pipe.length)
    assert np.all(r.velocity[0] == 0)
    assert r.stats.steps == 200 and r.stats.solves == 200


def test_stepper_matches_simulate(pipe):
    s = pf.Stepper(pf.Simulation(pipe, 22.0, 0.1, scheme="custom", formulation="consistent", iterations=2))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        r = pf.simulate(pipe, 22.0, 0.1, scheme="custom", formulation="consistent", iterations=2)
    for _ in range(100):
        s.step()
    np.testing.assert_array_equal(s.displacement, r.displacement[-1])
    np.testing.assert_array_equal(s.velocity, r.velocity[-1])
    assert s.t == pytest.approx(0.1, rel=1e-12)
    assert s.stats == r.stats


@pytest.mark.filterwarnings(UNCONVERGED)
def test_save_load_round_trip_and_inputs(pipe, tmp_path):
    c = pf.Control(actuators=[0.5], q_over_w=6.0, w=1.0, max_moment=0.05, weighting="nodal")
    ag = pf.random_base_acceleration(0.2, 1e-3, std=1.0, seed=1)
    kw = dict(flow_speed=22.0, duration=0.2, dt=1e-3, initial_tip_displacement=0.03, scheme="custom",
              formulation="consistent", iterations=2, control=c, beta=0.3, gamma=0.6)
    r = pf.simulate(pipe, base_acceleration=ag, **kw)
    q = pf.load(r.save(tmp_path / "run.npz"))
    assert q == r
    assert q.inputs == r.inputs
    # every input is recorded: `inputs` is the Simulation that produced the run
    sim = r.inputs
    assert isinstance(sim, pf.Simulation) and sim.pipe == pipe and sim.control == c
    for k, v in kw.items():
        assert getattr(sim, k) == v, k
    np.testing.assert_array_equal(r.base_acceleration, ag)
    # … and it reproduces the run, also after a round trip through the file
    again = q.inputs.run()
    assert again == r
