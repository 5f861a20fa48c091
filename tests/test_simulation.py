"""The Simulation spec: one typed spec from Python to Rust, one home for each default,
one validator, lean records, partial results on divergence, Ctrl-C."""

from __future__ import annotations

import inspect
import math
import pickle
import signal
import subprocess
import sys
import textwrap
import time
from dataclasses import fields

import numpy as np
import pipeflow as pf
import pytest
from pipeflow import _core

PIPE = pf.Pipe.lin_tsai_1997()
CTL = pf.Control(actuators=(0.5,), q_over_w=6.0)


def test_the_core_spec_has_no_defaults_of_its_own():
    """Every keyword of the binding's Simulation is required: the defaults live only in
    the Python dataclass."""
    params = inspect.signature(_core.Simulation).parameters
    assert params, "no signature"
    assert all(p.default is inspect.Parameter.empty for p in params.values())
    py_fields = {f.name for f in fields(pf.Simulation) if f.init}
    # every core keyword is fed from one dataclass field (n_steps from duration)
    assert set(params) - {"n_steps"} <= py_fields


def test_simulate_is_simulation_run():
    a = pf.simulate(PIPE, 22.0, 0.1, control=CTL)
    sim = pf.Simulation(PIPE, 22.0, 0.1, control=CTL)
    b = sim.run()
    assert a == b and a.inputs == sim
    assert a.inputs.run() == a  # the result reruns from its inputs


def test_options_are_keyword_only():
    with pytest.raises(TypeError):
        pf.Simulation(PIPE, 22.0, 0.1, 1e-3)  # dt given positionally
    with pytest.raises(TypeError):
        pf.simulate(PIPE, 22.0, 0.1, 1e-3)
    with pytest.raises(TypeError, match="speed"):
        pf.simulate(PIPE, 22.0, 0.1, speed=3.0)


@pytest.mark.parametrize(
    "kw, name",
    [
        (dict(dt=1e-310), "dt"),  # duration/dt overflows: a ValueError naming dt, not OverflowError
        (dict(dt=1e-300), "dt"),
        (dict(dt=float("nan")), "dt"),
        (dict(iterations=1.5), "iterations"),
        (dict(iterations=True), "iterations"),
        (dict(every=0), "every"),
        (dict(record=("tip", "strain")), "record"),
        (dict(integrator="rk4"), "integrator"),
        (dict(initial_displacement=np.zeros((3, 3))), "initial_displacement"),
        (dict(base_acceleration=np.zeros(101) + 1j), "base_acceleration"),
        (dict(control=pf.Control([0.55])), "actuators"),
    ],
)
def test_bad_values_raise_value_error_naming_the_argument(kw, name):
    with pytest.raises(ValueError, match=f"`{name}`"):
        pf.Simulation(PIPE, 22.0, 0.1, **kw)


def test_huge_request_is_refused_before_allocation():
    """10⁹ steps would record 8 TB: refused at once, naming the limit and the remedy."""
    with pytest.raises(ValueError, match="`duration` = (1e\\+?0?6|1000000) .*max_record_bytes") as exc:
        pf.Simulation(PIPE, 22.0, 1e6)
    assert "every" in str(exc.value)
    # the same run, keeping only the tip every 1000 steps, fits
    sim = pf.Simulation(PIPE, 22.0, 1e6, record=("tip",), every=1000)
    assert sim.n_samples == 1_000_001 // 1000 + 1 or sim.n_samples == 10**9 // 1000 + 1


def test_control_weights_that_overflow_are_named():
    with pytest.raises(ValueError, match="q_over_w"):
        pf.Control(q_over_w=1e10, w=1e300)
    with pytest.raises(ValueError, match="q_over_w"):
        pf.Control(w=5e-324, q_over_w=0.5)


def test_decimated_record_keeps_every_kth_sample_and_full_rate_cost():
    full = pf.simulate(PIPE, 22.0, 0.3, control=CTL)
    thin = pf.simulate(PIPE, 22.0, 0.3, control=CTL, record=("tip",), every=10)
    np.testing.assert_allclose(thin.t, 1e-3 * np.arange(0, 301, 10), rtol=0, atol=1e-15)
    assert thin.displacement is None and thin.velocity is None and thin.control_input is None
    np.testing.assert_array_equal(thin.tip, full.displacement[::10, -1, :])
    np.testing.assert_array_equal(thin.cost_history, full.cost_history[::10])
    # the cost (15) is summed at every step, whatever is kept
    assert thin.cost == full.cost == pytest.approx(full.cost_history[1:].sum(), rel=1e-12)
    assert thin.stats == full.stats


def test_tip_only_record_is_over_ten_times_smaller():
    """A 10 s run keeping only the tip pickles to ≥ 10× fewer bytes than the default."""
    full = pf.simulate(PIPE, 22.0, 10.0)
    tip = pf.simulate(PIPE, 22.0, 10.0, record=("tip",))
    big, small = len(pickle.dumps(full)), len(pickle.dumps(tip))
    assert big / small >= 10, (big, small)


def test_divergence_keeps_the_partial_result():
    """60 m/s with Δt = 0.05 s diverges within a few seconds: the error carries every
    sample up to the last finite one."""
    with pytest.raises(pf.DivergenceError) as exc:
        pf.simulate(PIPE, 60.0, 5.0, dt=0.05, scheme="paper")
    r = exc.value.result
    assert isinstance(r, pf.SimulationResult) and not r.success
    assert 1 < r.t.size < 101 and r.stats.steps == r.t.size - 1
    for name in ("displacement", "velocity", "acceleration", "bending_moment", "tip"):
        assert np.all(np.isfinite(getattr(r, name))), name
    np.testing.assert_allclose(r.t, 0.05 * np.arange(r.t.size), rtol=0, atol=1e-12)
    # in a sweep, the FailedCase carries it
    (f,) = pf.sweep([pf.Simulation(PIPE, 60.0, 5.0, dt=0.05, scheme="paper")])
    assert isinstance(f, pf.FailedCase) and f.error_type == "DivergenceError"
    assert f.result == r


def test_sweep_reduce_returns_what_the_function_returns():
    sims = [pf.Simulation(PIPE, v, 0.2, record=("tip",)) for v in (18.0, 22.0)]
    peaks = pf.sweep(sims, reduce=lambda r: float(np.abs(r.tip_displacement).max()))
    for sim, p in zip(sims, peaks, strict=True):
        assert p == float(np.abs(sim.run().tip_displacement).max())


def test_sweep_dict_cases_take_the_pipe_argument():
    out = pf.sweep([dict(flow_speed=22.0, duration=0.05), dict(pipe=PIPE, flow_speed=18.0, duration=0.05)],
                   pipe=PIPE)
    assert out[0] == pf.simulate(PIPE, 22.0, 0.05) and out[1] == pf.simulate(PIPE, 18.0, 0.05)
    with pytest.raises(TypeError, match="pipe"):
        pf.sweep([dict(flow_speed=22.0, duration=0.05)])


def test_given_start_shape_equals_the_static_start():
    """A start shape given as an array gives the same run as the static start it came from
    (consistency), and its tip is the requested 0.03 m (independent)."""
    _, d0 = pf.simulate.__globals__["initial_state"](PIPE, 0.03)
    shape = np.vstack([np.zeros((1, 3)), d0.reshape(-1, 3)])
    a = pf.simulate(PIPE, 22.0, 0.05, initial_displacement=shape)
    b = pf.simulate(PIPE, 22.0, 0.05, initial_tip_displacement=0.03)
    np.testing.assert_array_equal(a.displacement, b.displacement)
    assert a.tip_displacement[0] == pytest.approx(0.03, abs=1e-12 * PIPE.length)
    with pytest.raises(ValueError, match="root row"):
        pf.Simulation(PIPE, 22.0, 0.05, initial_displacement=shape + 1.0)


def test_stepper_follows_the_base_record_of_its_simulation():
    ag = pf.random_base_acceleration(0.05, 1e-3, std=1.0, seed=4)
    sim = pf.Simulation(PIPE, 22.0, 0.05, initial_tip_displacement=0.0, base_acceleration=ag)
    s = pf.Stepper(sim)
    for _ in range(50):
        s.step()
    np.testing.assert_array_equal(s.displacement, sim.run().displacement[-1])
    with pytest.raises(ValueError, match="base_acceleration"):
        s.step()  # the record ends at step 50


def test_simulation_pickles_and_compares():
    ag = np.linspace(0.0, 1.0, 101)
    sim = pf.Simulation(PIPE, 22.0, 0.1, control=CTL, base_acceleration=ag, record=("tip", "control_input"), every=5)
    back = pickle.loads(pickle.dumps(sim))
    assert back == sim and back is not sim
    assert back.run() == sim.run()
    assert sim != sim.replace(every=2)
    core = pickle.loads(pickle.dumps(sim._core))
    assert core.n_steps == sim.n_steps == 100


def test_short_summaries():
    r = pf.simulate(PIPE, 22.0, 1.0)
    assert len(repr(r)) < 2000 and len(r._repr_html_()) < 4000
    assert len(repr(r.inputs)) < 400


def test_enum_names_come_from_the_core():
    assert _core.FORMULATIONS == ("paper", "consistent")
    assert _core.INERTIAS == ("exact", "thin_wall")
    assert _core.LAWS == ("instantaneous", "lagged", "gain", "external")  # "external": a Python callable
    assert set(pf.simulation.RECORD_CHANNELS) == {"displacement", "velocity", "acceleration", "bending_moment",
                                                  "control_input", "tip"}


def test_ctrl_c_stops_a_long_run_promptly():
    """SIGINT during a 200 000-step run (about a second of work) raises
    KeyboardInterrupt within a fraction of a second, in the same engine as every run."""
    code = textwrap.dedent(
        """
        import sys, time, pipeflow as pf
        sim = pf.Simulation(pf.Pipe.lin_tsai_1997(n_elements=40), 10.0, 400.0, record=("tip",), every=100)
        print("ready", flush=True)
        t0 = time.perf_counter()
        try:
            sim.run(progress=False)
        except KeyboardInterrupt:
            print("interrupted", time.perf_counter() - t0, flush=True)
            sys.exit(0)
        print("finished", time.perf_counter() - t0, flush=True)
        """
    )
    # SIGINT at its default in the child, whatever this process inherited (a background
    # job of a non-interactive shell ignores it, and Python then installs no handler)
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    assert p.stdout.readline().strip() == "ready"
    time.sleep(0.5)
    t_sig = time.perf_counter()
    p.send_signal(signal.SIGINT)
    out, _ = p.communicate(timeout=60)
    elapsed = time.perf_counter() - t_sig
    assert out.startswith("interrupted"), out
    assert elapsed < 2.0, elapsed
    assert p.returncode == 0
    assert math.isfinite(float(out.split()[1]))


def test_the_default_step_resolves_the_first_axial_mode_of_a_pipe_with_a_tip_mass():
    """Without a tip mass the default step is the paper's 1 ms; with one it is the largest
    1 ms/k with ω₁ Δt ≤ 0.25, ω₁ the fixed-free rod's first axial frequency with the tip mass,
    which equals the root of βL tan βL = μL/M solved here by SciPy (and π/2 √(EA/μ)/L without a
    mass) and the first axial eigenvalue of the assembled model at rest; an explicit dt and the
    paper's scheme keep theirs."""
    from scipy.optimize import brentq

    from pipeflow.simulation import AXIAL_OMEGA_DT, default_dt, first_axial_frequency

    p = pf.Pipe.lin_tsai_1997(n_elements=40)
    mu = p.pipe_mass_per_length + p.fluid_mass_per_length
    speed = np.sqrt(p.axial_stiffness / mu)
    assert first_axial_frequency(p) == pytest.approx(0.5 * np.pi * speed / p.length, rel=1e-12)
    assert pf.Simulation(p, 22.0, 1.0).dt == 1e-3
    for share in (0.02, 0.1, 0.3, 3.0):
        q = p.replace(tip_mass=share * mu * p.length)
        beta_l = brentq(lambda x, r=1.0 / share: x * np.tan(x) - r, 1e-9, 0.5 * np.pi - 1e-12, xtol=1e-15)
        omega = first_axial_frequency(q)
        assert omega == pytest.approx(beta_l * speed / p.length, rel=1e-10)
        modes = pf.modes(q, 0.0)
        axial = np.abs(np.asarray(modes.eigenvalues)[np.asarray(modes.is_axial)].imag)
        assert omega == pytest.approx(axial.min(), rel=1e-3)  # 40 linear elements: 4e-5 at 10 %
        dt = pf.Simulation(q, 22.0, 1.0).dt
        assert dt == default_dt(q) and omega * dt <= AXIAL_OMEGA_DT < omega * 2 * dt
        assert pf.Simulation(q, 22.0, 1.0, dt=1e-3).dt == 1e-3
        assert pf.Simulation(q, 22.0, 1.0, scheme="paper").dt == 1e-3
