"""Results as data (pipeflow._data, pipeflow.sweep.grid): labelled arrays, tables, short summaries, scalar
metrics and grids.

The labelled-data tests use a stand-in result built from closed-form signals (no
simulation), so every expected value below is a formula, not a number the code printed:

    w(x, t) = A (x/L)² e^{-t/τ} cos(ω t)        [m]      transverse displacement
    u(x, t) = -A² (x/L)³ e^{-2t/τ} / L          [m]      axial displacement
    θ(x, t) = 2 A x / L² e^{-t/τ} cos(ω t)      [rad]    rotation (∂w/∂x)
    M(x, t) = EI · 2 A / L² e^{-t/τ} cos(ω t)   [N·m]    bending moment (EI ∂²w/∂x²)
    F(t)    = -k w(L, t)                         [N·m]    control moment

with A = 0.05 m, L = 0.6858 m, τ = 0.3 s, ω = 2π·4 rad/s, EI = 1.2 N·m², k = 2 N·m/m.
"""

from __future__ import annotations

import json
import math
import re
import sys
from concurrent.futures import Executor, Future
from types import SimpleNamespace

import numpy as np
import pipeflow as pf
import pytest
from pipeflow import _data
from pipeflow.sweep import GRID_RECORD, grid
from scipy.optimize import brentq

xr = pytest.importorskip("xarray")
pd = pytest.importorskip("pandas")

A, L, TAU, OMEGA, EI, K = 0.05, 0.6858, 0.3, 2 * math.pi * 4.0, 1.2, 2.0


def _fake_result(*, dt=1e-3, duration=2.0, n_elements=10, actuators=(0.5,), record=None):
    """A SimulationResult stand-in (the fields of the API contract) from the signals above."""
    n = round(duration / dt) + 1
    t = np.arange(n) * dt
    x = np.linspace(0.0, L, n_elements + 1)
    g = np.exp(-t / TAU) * np.cos(OMEGA * t)
    d = np.empty((n, x.size, 3))
    d[:, :, 0] = -(A**2) * (x / L) ** 3 * np.exp(-2 * t / TAU)[:, None] / L
    d[:, :, 1] = A * (x / L) ** 2 * g[:, None]
    d[:, :, 2] = 2 * A * x / L**2 * g[:, None]
    moment = np.repeat((EI * 2 * A / L**2 * g)[:, None], x.size, axis=1)
    control = None if actuators is None else pf.Control(actuators=actuators, q_over_w=6.0, w=1.0)
    f = np.zeros((n, 0)) if control is None else -K * d[:, -1, 1][:, None] * np.ones((1, len(actuators)))
    cost_history = np.exp(-2 * t / TAU)
    channels = dict(displacement=d, velocity=np.gradient(d, dt, axis=0), acceleration=np.zeros_like(d),
                    bending_moment=moment, control_input=f, tip=d[:, -1, :].copy())
    record = tuple(channels) if record is None else record
    spec = dict(flow_speed=22.0, duration=duration, dt=dt, initial_tip_displacement=A,
                control=None if control is None else control.to_dict(), record=list(record))
    inputs = SimpleNamespace(flow_speed=22.0, duration=duration, dt=dt, control=control,
                             pipe=pf.Pipe.lin_tsai_1997(n_elements=n_elements), to_dict=lambda: spec)
    return SimpleNamespace(
        t=t, x=x, dt=dt, n_steps=n - 1, success=True, inputs=inputs, cost_history=cost_history,
        cost=float(cost_history[1:].sum()), stats=dict(steps=n - 1, solves=n - 1),
        **{k: (v if k in record else None) for k, v in channels.items()},
    )


# --------------------------------------------------------------------------------------
# to_xarray
# --------------------------------------------------------------------------------------
def test_to_xarray_has_time_and_node_dims_with_the_recorded_fields():
    r = _fake_result()
    ds = _data.to_xarray(r)
    assert dict(ds.sizes) == {"time": r.t.size, "x": 11, "actuator": 1}
    np.testing.assert_array_equal(ds["x"].values, np.linspace(0.0, L, 11))
    np.testing.assert_array_equal(ds["actuator"].values, [0.5])
    t = ds["time"].values
    g = np.exp(-t / TAU) * np.cos(OMEGA * t)
    # tip (x = L) values against the closed forms, to rounding
    np.testing.assert_allclose(ds["w"].sel(x=L).values, A * g, rtol=0, atol=1e-15)
    np.testing.assert_allclose(ds["theta"].sel(x=L).values, 2 * A / L * g, rtol=0, atol=1e-15)
    np.testing.assert_allclose(ds["u"].sel(x=L).values, -(A**2) * np.exp(-2 * t / TAU) / L, rtol=0, atol=1e-15)
    np.testing.assert_allclose(ds["bending_moment"].isel(x=3).values, EI * 2 * A / L**2 * g, rtol=0, atol=1e-15)
    np.testing.assert_allclose(ds["control_input"].sel(actuator=0.5).values, -K * A * g, rtol=0, atol=1e-15)
    np.testing.assert_allclose(ds["tip_w"].values, A * g, rtol=0, atol=1e-15)
    np.testing.assert_allclose(ds["tip_theta"].values, 2 * A / L * g, rtol=0, atol=1e-15)
    np.testing.assert_allclose(ds["cost"].values, np.exp(-2 * t / TAU), rtol=0, atol=1e-15)
    assert ds["w"].dims == ("time", "x")
    assert ds["control_input"].dims == ("time", "actuator")


def test_to_xarray_every_variable_has_units_and_long_name():
    ds = _data.to_xarray(_fake_result())
    expected = dict(u="m", w="m", theta="rad", bending_moment="N·m", control_input="N·m", tip_u="m", tip_w="m",
                    tip_theta="rad", cost="1", time="s", x="m", actuator="1",
                    # the inputs as scalar coordinates (they concatenate along a sweep's case dimension)
                    flow_speed="m/s", dt="s", duration="s", q_over_w="1", control_weight="1", simulation="1")
    assert set(ds.variables) == set(expected)
    for name, units in expected.items():
        assert ds[name].attrs["units"] == units, name
        assert ds[name].attrs["long_name"], name


def test_to_xarray_inputs_and_version_as_json_attributes():
    r = _fake_result()
    ds = _data.to_xarray(r)
    assert json.loads(ds.attrs["inputs"]) == r.inputs.to_dict()
    assert ds.attrs["pipeflow_version"] == pf.__version__
    assert json.loads(ds.attrs["stats"]) == r.stats
    assert ds.attrs["success"] == 1


def test_to_xarray_unrecorded_channels_are_absent():
    r = _fake_result(record=("tip",))
    ds = _data.to_xarray(r)
    assert set(ds.data_vars) == {"tip_u", "tip_w", "tip_theta", "cost"}
    assert "actuator" not in ds.dims
    no_control = _data.to_xarray(_fake_result(actuators=None))
    assert "control_input" not in no_control and "actuator" not in no_control.dims


def test_to_xarray_round_trips_through_netcdf(tmp_path):
    ds = _data.to_xarray(_fake_result(duration=0.2))
    path = tmp_path / "run.nc"
    ds.to_netcdf(path)
    with xr.open_dataset(path) as back:
        xr.testing.assert_identical(back.load(), ds)


def test_missing_xarray_or_pandas_raises_import_error_naming_the_extra(monkeypatch):
    r = _fake_result(duration=0.1)
    monkeypatch.setitem(sys.modules, "xarray", None)
    monkeypatch.setitem(sys.modules, "pandas", None)
    for fn in (_data.to_xarray, _data.to_pandas):
        with pytest.raises(ImportError, match=r'pip install "pipeflow-dynamics\[data\]"'):
            fn(r)
    with pytest.raises(ImportError, match=r'pip install "pipeflow-dynamics\[data\]"'):
        grid(None, [22.0], [0.5], [1.0], duration=0.1)


# --------------------------------------------------------------------------------------
# to_pandas
# --------------------------------------------------------------------------------------
def test_to_pandas_tip_signals_over_time():
    r = _fake_result(actuators=(0.5, 1.0))
    df = _data.to_pandas(r)
    assert df.index.name == "t [s]"
    assert list(df.columns[:6]) == ["tip_u", "tip_w", "tip_theta", "cost",
                                    "control_input[x/L=0.5]", "control_input[x/L=1]"]
    # then every node's u, w, θ, their rates and the bending moment (11 nodes)
    assert len(df.columns) == 6 + 10 * 11 and "w@0.5" in df.columns and "moment@1" in df.columns
    t = df.index.to_numpy()
    np.testing.assert_array_equal(t, r.t)
    g = np.exp(-t / TAU) * np.cos(OMEGA * t)
    np.testing.assert_allclose(df["tip_w"].to_numpy(), A * g, rtol=0, atol=1e-15)
    np.testing.assert_allclose(df["control_input[x/L=1]"].to_numpy(), -K * A * g, rtol=0, atol=1e-15)
    np.testing.assert_allclose(df["cost"].to_numpy(), np.exp(-2 * t / TAU), rtol=0, atol=1e-15)


def test_to_pandas_without_control_or_tip_has_fewer_columns():
    r = _fake_result(actuators=None, record=("bending_moment",))
    assert list(_data.to_pandas(r).columns) == ["cost"] + [f"moment@{x:g}" for x in np.linspace(0, 1, 11)]


# --------------------------------------------------------------------------------------
# summaries
# --------------------------------------------------------------------------------------
def test_summary_text_and_html_are_short_and_name_the_key_facts():
    r = _fake_result(duration=2.0)
    text, page = _data.summary_text(r), _data.summary_html(r)
    for s in (text, page):
        assert len(s.encode()) < 2048
        for fact in ("22 m/s", "2 s", "dt = 0.001 s", "2000 steps", "Q*/W = 6", "x/L = (0.5)", "success"):
            assert fact in s, fact
    # peak |F| = K·A (at t = 0, where e^{-t/τ} cos ωt = 1); max |w_tip| = A
    assert re.search(rf"peak \|F\| +: {K * A:.4g} N·m", text)
    assert f"max {A:.4g} m" in text
    assert "displacement, velocity, acceleration, bending_moment, control_input, tip" in text
    assert page.startswith("<table>") and "<script" not in page


def test_summary_lists_only_recorded_channels():
    text = _data.summary_text(_fake_result(record=("tip",), actuators=None))
    assert re.search(r"recorded +: tip\n", text)
    assert re.search(r"peak \|F\| +: n/a", text) and re.search(r"control +: none", text)


# --------------------------------------------------------------------------------------
# settling_time, limit_cycle_amplitude
# --------------------------------------------------------------------------------------
def test_settling_time_of_decaying_exponential_is_tau_ln_50():
    # w = e^{-t/τ}: |w| = 0.02 |w(0)| at t = τ ln 50, monotone after; the crossing is
    # resolved to better than one sample (tolerance dt)
    for tau, dt in ((0.3, 1e-3), (2.0, 1e-2)):
        t = np.arange(0.0, 10 * tau, dt)
        assert _data.settling_time(t, 0.05 * np.exp(-t / tau)) == pytest.approx(tau * math.log(50), abs=dt)


def test_settling_time_threshold_scales_the_band():
    tau, dt = 0.5, 1e-3
    t = np.arange(0.0, 5.0, dt)
    w = -0.03 * np.exp(-t / tau)
    assert _data.settling_time(t, w, threshold=0.1) == pytest.approx(tau * math.log(10), abs=dt)


def test_settling_time_of_damped_cosine_is_the_last_band_crossing():
    # w = e^{-t/τ} cos ωt: reference = the last root of e^{-t/τ}|cos ωt| = 0.02, found by
    # brentq on the closed form (grid of 1e-6 s to bracket the last sign change)
    tau, omega, dt = 0.4, 2 * math.pi * 3.0, 1e-4
    g = lambda s: math.exp(-s / tau) * abs(math.cos(omega * s)) - 0.02
    fine = np.arange(0.0, 3.0, 1e-6)
    vals = np.exp(-fine / tau) * np.abs(np.cos(omega * fine)) - 0.02
    k = np.flatnonzero(np.diff(np.sign(vals)) != 0)[-1]
    expected = brentq(g, fine[k], fine[k + 1], xtol=1e-12)
    assert expected < tau * math.log(50)  # the envelope crosses later than the signal
    t = np.arange(0.0, 3.0, dt)
    assert _data.settling_time(t, np.exp(-t / tau) * np.cos(omega * t)) == pytest.approx(expected, abs=dt)


def test_settling_time_is_nan_when_it_never_settles():
    t = np.arange(0.0, 3.0, 1e-3)
    assert math.isnan(_data.settling_time(t, 0.05 * np.exp(t / 0.5)))  # growing
    assert math.isnan(_data.settling_time(t, 0.05 * np.cos(2 * math.pi * 5.0 * t)))  # ends at a crest
    w = 0.05 * np.cos(2 * math.pi * 5.0 * t + 1.0)
    w[-1] = np.nan  # non-finite counts as outside the band
    assert math.isnan(_data.settling_time(t, w))


def test_settling_time_hold_rejects_a_sustained_oscillation_ending_at_a_zero():
    # 5 Hz cosine over [0, 2.95] s: the last sample is a zero crossing (t = 0.05 + 0.1 k)
    t = np.arange(2951) * 1e-3
    w = 0.05 * np.cos(2 * math.pi * 5.0 * t)
    assert abs(w[-1]) < 1e-12
    assert _data.settling_time(t, w) > t[-1] - 1e-3  # the definition as it stands
    assert math.isnan(_data.settling_time(t, w, hold=0.2))  # one period must pass in the band


def test_settling_time_reference_is_max_when_initial_value_is_zero():
    # w = sin(ωt) e^{-t/τ} starts at 0: the band is 2 % of max|w|
    tau, omega, dt = 0.5, 2 * math.pi * 2.0, 1e-4
    t = np.arange(0.0, 4.0, dt)
    w = np.sin(omega * t) * np.exp(-t / tau)
    fine = np.arange(0.0, 4.0, 1e-6)
    env = np.abs(np.sin(omega * fine)) * np.exp(-fine / tau)
    band = 0.02 * env.max()
    k = np.flatnonzero(np.diff(np.sign(env - band)) != 0)[-1]
    expected = brentq(lambda s: abs(math.sin(omega * s)) * math.exp(-s / tau) - band, fine[k], fine[k + 1])
    assert _data.settling_time(t, w) == pytest.approx(expected, abs=dt)
    assert _data.settling_time(t, np.zeros_like(t)) == 0.0  # nothing to settle


def test_settling_time_rejects_bad_input():
    with pytest.raises(ValueError, match="same length"):
        _data.settling_time([0.0, 1.0], [1.0])
    with pytest.raises(ValueError, match="threshold"):
        _data.settling_time([0.0, 1.0], [1.0, 0.0], threshold=0.0)


def test_limit_cycle_amplitude_is_max_over_last_second_or_last_tenth():
    tau = 2.0
    # 10 s record: window 1 s, max |e^{-t/τ}| at its start, t = 9 s
    t = np.arange(10001) * 1e-3
    assert _data.limit_cycle_amplitude(t, np.exp(-t / tau)) == pytest.approx(math.exp(-9.0 / tau), rel=1e-12)
    # 2 s record: window 0.2 s (10 % is shorter than 1 s), starts at t = 1.8 s
    t2 = t[:2001]
    assert _data.limit_cycle_amplitude(t2, np.exp(-t2 / tau)) == pytest.approx(math.exp(-1.8 / tau), rel=1e-12)
    # sustained 5 Hz sine sampled on its crests (t = 0.05 + 0.2 k): the amplitude A
    assert _data.limit_cycle_amplitude(t, -0.03 * np.sin(2 * math.pi * 5.0 * t)) == pytest.approx(0.03, rel=1e-12)


def test_metrics_of_the_analytic_result():
    r = _fake_result(duration=2.0)
    m = _data.metrics(r)
    assert m["cost"] == r.cost
    assert m["peak_moment"] == pytest.approx(K * A, rel=1e-15)  # |F| max at t = 0
    assert m["peak_bending_moment"] == pytest.approx(EI * 2 * A / L**2, rel=1e-15)
    assert m["success"] == 1.0
    # tip w = A e^{-t/τ} cos ωt with τ = 0.3 s: settles well inside the 2 s record
    assert m["settling_time"] < TAU * math.log(50)
    window_start = 2.0 - 0.2
    assert m["limit_cycle_amplitude"] <= A * math.exp(-window_start / TAU)
    assert all(isinstance(v, float) for v in m.values())


# --------------------------------------------------------------------------------------
# real runs (the Simulation API)
# --------------------------------------------------------------------------------------
needs_spec = pytest.mark.skipif(not hasattr(pf, "Simulation"), reason="pipeflow.Simulation not available yet")
PIPE = pf.Pipe.lin_tsai_1997()


@needs_spec
def test_real_result_round_trips_to_xarray_and_pandas():
    sim = pf.Simulation(PIPE, 22.0, 0.2, control=pf.Control(actuators=(0.5, 1.0), q_over_w=6.0))
    r = sim.run()
    ds = _data.to_xarray(r)
    assert dict(ds.sizes) == {"time": r.n_steps + 1, "x": PIPE.n_nodes, "actuator": 2}
    np.testing.assert_array_equal(ds["w"].values, r.displacement[:, :, 1])
    np.testing.assert_array_equal(ds["tip_w"].values, r.tip_displacement)
    np.testing.assert_array_equal(ds["control_input"].values, r.control_input)
    np.testing.assert_array_equal(ds["x"].values, PIPE.node_positions)
    assert json.loads(ds.attrs["inputs"]) == json.loads(json.dumps(sim.to_dict()))
    df = _data.to_pandas(r)
    np.testing.assert_array_equal(df["tip_w"].to_numpy(), r.tip[:, 1])
    np.testing.assert_array_equal(df["control_input[x/L=1]"].to_numpy(), r.control_input[:, 1])
    tip_only = _data.to_xarray(sim.replace(record=("tip",)).run())
    assert set(tip_only.data_vars) == {"tip_u", "tip_w", "tip_theta", "cost"}


@needs_spec
def test_real_result_summary_is_under_2_kb():
    r = pf.Simulation(PIPE, 22.0, 1.0, control=pf.Control(actuators=(0.5,), q_over_w=6.0)).run()
    for s in (_data.summary_text(r), _data.summary_html(r)):
        assert len(s.encode()) < 2048
        assert "22 m/s" in s and "1000 steps" in s


@needs_spec
def test_grid_dims_coords_and_failed_cases():
    # x/L = 0.55 is not a node of the 10-element mesh: those cases fail validation
    ds = grid(PIPE, [18.0, 22.0], [0.5, 0.55], [0.0, 6.0], duration=0.3)
    assert dict(ds.sizes) == {"flow_speed": 2, "actuator": 2, "q_over_w": 2}
    np.testing.assert_array_equal(ds["actuator"].values, [0.5, 0.55])
    np.testing.assert_array_equal(ds["q_over_w"].values, [0.0, 6.0])
    assert ds["flow_speed"].attrs["units"] == "m/s"
    for name, units in (("cost", "1"), ("peak_moment", "N·m"), ("peak_bending_moment", "N·m"),
                        ("settling_time", "s"), ("limit_cycle_amplitude", "m")):
        assert ds[name].attrs["units"] == units
    assert ds["failed"].dtype == bool
    assert not ds["failed"].sel(actuator=0.5).any()
    assert ds["failed"].sel(actuator=0.55).all()
    bad = ds.sel(actuator=0.55)
    for name in ("cost", "peak_moment", "peak_bending_moment", "settling_time", "limit_cycle_amplitude"):
        assert np.isnan(bad[name].values).all()
    for name in ("cost", "peak_moment", "peak_bending_moment", "limit_cycle_amplitude"):  # settling may be NaN
        assert np.isfinite(ds[name].sel(actuator=0.5).values).all()
    assert all(e.startswith("InvalidParameterError: `actuators` = 0.55") for e in bad["error"].values.ravel())
    assert all(e == "" for e in ds["error"].sel(actuator=0.5).values.ravel())
    # Q*/W = 0: Q* = 0 in eq. (21), so F = 0 and the cost Σ FᵀWF + YᵀQY = 0
    good = ds.sel(actuator=0.5, q_over_w=0.0)
    np.testing.assert_array_equal(good["peak_moment"].values, 0.0)
    np.testing.assert_array_equal(good["cost"].values, 0.0)


@needs_spec
def test_grid_cell_equals_metrics_of_the_same_simulation():
    ds = grid(PIPE, [22.0], [0.5], [6.0], duration=0.9)
    r = pf.Simulation(PIPE, 22.0, 0.9, control=pf.Control(actuators=(0.5,), q_over_w=6.0),
                      record=GRID_RECORD).run()
    m = _data.metrics(r)
    cell = ds.sel(flow_speed=22.0, actuator=0.5, q_over_w=6.0)
    for name in ("cost", "peak_moment", "limit_cycle_amplitude"):
        assert float(cell[name]) == m[name]
    assert not bool(cell["failed"])


class _RecordingExecutor(Executor):
    """Runs each submitted call in-process and keeps what it returns."""

    def __init__(self):
        self.returned = []

    def submit(self, fn, /, *args, **kwargs):
        fut = Future()
        try:
            value = fn(*args, **kwargs)
        except Exception as err:  # noqa: BLE001
            fut.set_exception(err)
        else:
            self.returned.append(value)
            fut.set_result(value)
        return fut


@needs_spec
def test_grid_only_scalars_travel_back_from_the_executor():
    ex = _RecordingExecutor()
    ds = grid(PIPE, [22.0], [0.5, 1.0], [1.0], duration=0.3, executor=ex)
    returned = [value for chunk in ex.returned for value in chunk]  # a task returns its chunk's values
    assert len(returned) == 2
    for value in returned:
        assert isinstance(value, dict) and all(isinstance(v, float) for v in value.values())
    assert not ds["failed"].any()
