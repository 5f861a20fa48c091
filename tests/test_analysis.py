"""Limit-cycle post-processing against analytic signals, and the bifurcation diagram."""

from types import SimpleNamespace

import numpy as np
import pipeflow as pf
import pytest
from pipeflow.analysis import bifurcation, limit_cycle


def test_limit_cycle_of_a_sinusoid():
    t = np.arange(0, 5.0 + 1e-12, 1e-3)
    w = 0.08 * np.sin(2 * np.pi * 10.1 * t + 0.3)
    disp = np.zeros((t.size, 2, 3))
    disp[:, -1, 1] = w
    res = SimpleNamespace(t=t, tip_displacement=w)
    lc = limit_cycle(res, window=2.0)
    assert lc.amplitude == pytest.approx(0.08, rel=2e-3)  # sampled peak of a 10 Hz wave at 1 kHz
    assert lc.frequency == pytest.approx(10.1, rel=1e-4)
    with pytest.raises(ValueError, match="window"):
        limit_cycle(res, window=10.0)
    static = SimpleNamespace(t=t, tip_displacement=0.01 + 0.0 * t)
    with pytest.raises(ValueError, match="zero crossings"):
        limit_cycle(static, window=1.0)


def test_limit_cycle_of_a_decaying_signal_says_so_and_gives_its_decay_rate():
    t = np.arange(0, 5.0 + 1e-12, 1e-3)
    sigma = -1.3
    decaying = SimpleNamespace(t=t, tip_displacement=0.05 * np.exp(sigma * t) * np.sin(2 * np.pi * 10.1 * t))
    lc = limit_cycle(decaying, window=2.0)
    assert lc.state == "decaying" and lc.decaying and "decay" in lc.reason
    assert lc.growth_rate == pytest.approx(sigma, rel=1e-2)
    assert lc.frequency == pytest.approx(10.1, rel=1e-3)
    growing = SimpleNamespace(t=t, tip_displacement=0.05 * np.exp(-sigma * t) * np.sin(2 * np.pi * 10.1 * t))
    lc = limit_cycle(growing, window=2.0)
    assert lc.state == "growing" and not lc.decaying and lc.growth_rate == pytest.approx(-sigma, rel=1e-2)
    steady = limit_cycle(SimpleNamespace(t=t, tip_displacement=0.05 * np.sin(2 * np.pi * 10.1 * t)), window=2.0)
    assert steady.state == "limit cycle" and steady.reason == "" and abs(steady.growth_rate) < 1e-3
    # a monotone decay: no oscillation, but decaying (no frequency)
    lc = limit_cycle(SimpleNamespace(t=t, tip_displacement=np.exp(-t)), window=1.0)
    assert lc.state == "decaying" and np.isnan(lc.frequency) and "no oscillation" in lc.reason
    # decayed to round-off: at rest, never a frequency of the round-off
    noise = 1e-16 * np.sin(2 * np.pi * 300.0 * t)
    noise[0] = 0.05
    lc = limit_cycle(SimpleNamespace(t=t, tip_displacement=noise), window=1.0)
    assert lc.state == "at rest" and lc.decaying and np.isnan(lc.frequency) and "round-off" in lc.reason


def test_limit_cycle_calls_a_quasi_periodic_signal_irregular_and_a_period_doubled_one_periodic():
    """Two incommensurate tones (10 Hz and 10(√5 − 1) ≈ 12.36 Hz, beating) never repeat: irregular,
    with a reason. A cycle whose second half-wave differs from its first (a 10 Hz wave plus its
    5 Hz subharmonic: the peaks alternate, every second crossing interval repeats) and one with
    strong harmonics stay limit cycles."""
    t = np.arange(0, 5.0 + 1e-12, 1e-3)
    tones = 0.05 * np.sin(2 * np.pi * 10.0 * t) + 0.02 * np.sin(2 * np.pi * 10.0 * (np.sqrt(5) - 1) * t)
    lc = limit_cycle(SimpleNamespace(t=t, tip_displacement=tones), window=2.0)
    assert lc.state == "irregular" and not lc.decaying and "do not repeat" in lc.reason
    doubled = 0.05 * np.sin(2 * np.pi * 10.0 * t) + 0.01 * np.sin(2 * np.pi * 5.0 * t + 0.4)
    assert limit_cycle(SimpleNamespace(t=t, tip_displacement=doubled), window=2.0).state == "limit cycle"
    harmonics = 0.05 * np.sin(2 * np.pi * 10.0 * t) + 0.01 * np.sin(2 * np.pi * 30.0 * t + 0.7)
    assert limit_cycle(SimpleNamespace(t=t, tip_displacement=harmonics), window=2.0).state == "limit cycle"


def least_damped(pipe, v):
    lam = [x for x, axial in zip(pf.eigenvalues(pipe, v), pf.axial_flags(pipe, v), strict=True) if not axial]
    return max(lam, key=lambda x: x.real)


def test_limit_cycle_below_the_critical_speed_is_decaying_at_the_linear_rate():
    """Below v_cr (21.63 m/s) the response decays: at 21 m/s at about the rate of the least
    damped eigenvalue of the linear model, and at 18 and 19.5 m/s down to round-off within 3 s
    (no frequency is reported from the round-off); at 22 m/s from 0.1 mm it grows at the
    flutter mode's rate."""
    pipe = pf.Pipe.lin_tsai_1997()
    lc = limit_cycle(pf.Simulation(pipe, 21.0, 3.0, initial_tip_displacement=1e-3).run(), window=1.0)
    lam = least_damped(pipe, 21.0)
    assert lc.state == "decaying" and lc.growth_rate < 0
    assert lc.growth_rate == pytest.approx(lam.real, rel=0.2)
    assert lc.frequency == pytest.approx(lam.imag / (2 * np.pi), rel=0.03)
    for v in (18.0, 19.5):
        lc = limit_cycle(pf.Simulation(pipe, v, 6.0).run(), window=1.0)
        assert lc.decaying and np.isnan(lc.frequency) and lc.state == "at rest"
    lc = limit_cycle(pf.Simulation(pipe, 22.0, 1.5, initial_tip_displacement=1e-4).run(), window=1.0)
    lam = least_damped(pipe, 22.0)
    assert lc.state == "growing" and lc.growth_rate == pytest.approx(lam.real, rel=0.1)


def test_limit_cycle_of_a_short_window_on_a_decaying_response_is_not_a_cycle():
    """At 18 m/s (stable: the least damped eigenvalue of the linear model has Re λ < 0) the
    response decays through windows that hold fewer than two cycle peaks (0.5 and 1 s of a
    ~5 Hz decay falling 10⁴-fold per second); the state says it decays, never "limit cycle".
    A steady sinusoid in a window of 1.3 periods stays a cycle, a growing one grows."""
    pipe = pf.Pipe.lin_tsai_1997()
    assert least_damped(pipe, 18.0).real < 0
    res = pf.Simulation(pipe, 18.0, 2.0).run()
    for window in (0.5, 1.0):
        lc = limit_cycle(res, window=window)
        assert lc.state == "decaying" and lc.decaying, (window, lc)
        assert "fewer than two cycle peaks" in lc.reason
    t = np.arange(0, 2.0 + 1e-12, 1e-3)
    steady = limit_cycle(SimpleNamespace(t=t, tip_displacement=0.05 * np.sin(2 * np.pi * 10.0 * t)), window=0.13)
    assert steady.state == "limit cycle" and steady.frequency == pytest.approx(10.0, rel=1e-2)
    rising = SimpleNamespace(t=t, tip_displacement=0.05 * np.exp(3.0 * t) * np.sin(2 * np.pi * 10.0 * t))
    assert limit_cycle(rising, window=0.13).state == "growing"


def test_bifurcation_is_supercritical_near_onset():
    """Amplitude grows with v above v_cr; amplitude² is close to linear in v − v_cr and its
    zero lies within 0.2 m/s of the linear critical speed (a supercritical Hopf)."""
    pipe = pf.Pipe.lin_tsai_1997()
    b = bifurcation(pipe, [21.8, 22.0, 22.5, 23.0], duration=6.0)
    assert np.all(np.diff(b.amplitude) > 0)
    assert np.all((b.frequency > 9.5) & (b.frequency < 11.0))
    assert b.r_squared > 0.99
    assert abs(b.onset - b.critical_speed) < 0.2
    assert b.states == ("limit cycle",) * 4 or set(b.states) <= {"limit cycle", "growing"}


def test_bifurcation_across_the_critical_speed_reports_the_subcritical_points_as_decaying():
    pipe = pf.Pipe.lin_tsai_1997()
    b = bifurcation(pipe, [20.0, 21.0, 22.0, 23.0], duration=6.0)
    assert b.critical_speed == pytest.approx(pf.critical_flow_speed(pipe))
    np.testing.assert_array_equal(b.decaying, [True, True, False, False])
    assert np.all(b.amplitude[:2] == 0.0) and np.all(np.isnan(b.frequency[:2]))
    assert np.all(b.amplitude[2:] > 0.05) and np.all((b.frequency[2:] > 9.5) & (b.frequency[2:] < 11.0))
    # the line is fitted over the two post-critical points only: its zero lies near v_cr
    assert abs(b.onset - b.critical_speed) < 0.3


def test_bifurcation_errors_name_the_offending_speeds_without_arrays():
    pipe = pf.Pipe.lin_tsai_1997()
    with pytest.raises(pf.InvalidParameterError, match="at least two"):
        bifurcation(pipe, [22.0])
    speeds = np.linspace(20.0, 26.0, 200)
    speeds[117] = 19.0
    with pytest.raises(pf.InvalidParameterError) as err:
        bifurcation(pipe, speeds)
    msg = str(err.value)
    assert "`flow_speeds`[117] = 19.0" in msg and "increasing" in msg
    assert "array" not in msg and len(msg) < 200


def test_report_has_the_bifurcation_section(tmp_path):
    from pipeflow.paper.reproduce import reproduce

    md = reproduce(tmp_path, only="fig2", progress=False, extras=True).read_text()
    assert "## Beyond the paper: the post-critical bifurcation" in md
    assert "supercritical Hopf" in md
    assert (tmp_path / "bifurcation.png").stat().st_size > 0
    assert not any(p.name.startswith(".") for p in tmp_path.iterdir())  # no temporary files left
