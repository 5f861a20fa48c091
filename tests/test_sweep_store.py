"""pipeflow.sweep(out=PATH): each value streamed to a store on disk as it arrives, with the
case's inputs; a sweep started again with the same store and cases runs only what is not
there, also after the sweep was killed (SIGKILL) mid-way; what comes back from the store is
what was computed (the ringing frequency at rest against Euler-Bernoulli, the start tip w
against the input)."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import _sweep_cases as sc
import analytic as an
import numpy as np
import pipeflow as pf
import pytest
from pipeflow import _store

#: The first bending frequency of the paper pipe at rest [Hz], Euler-Bernoulli (beta_1 L = 1.8751).
F1 = float(an.cantilever_bending_frequencies_hz(
    sc.PIPE.bending_stiffness, sc.PIPE.pipe_mass_per_length + sc.PIPE.fluid_mass_per_length, sc.PIPE.length, 1)[0])


def _check_physics(cases, values):
    """Each value: the tip w at t = 0 is the case's initial tip displacement (the start shape's
    defining input), and the tip rings at the Euler-Bernoulli first frequency (10 elements,
    dt = 5 ms: within 0.5 %)."""
    for sim, v in zip(cases, values, strict=True):
        assert v["w0"] == pytest.approx(sim.initial_tip_displacement, rel=1e-9)
        assert v["frequency"] == pytest.approx(F1, rel=5e-3)


def test_a_streamed_sweep_stores_every_value_with_its_inputs_and_a_restart_runs_only_the_new_cases(tmp_path):
    store = tmp_path / "store"
    cases = sc.free_cases(5)
    sc.CALLS[0] = 0
    first = pf.sweep(cases[:3], reduce=sc.tip_start_and_frequency, out=store, chunksize=2)
    assert sc.CALLS[0] == 3
    _check_physics(cases[:3], first)
    parts = sorted(p.name for p in store.glob("part-*.nc"))
    assert len(parts) == 2  # a part per chunk: 2 + 1 cases
    stored = pf.load_sweep(store)
    assert sorted(c.key for c in stored) == sorted(_store.case_key(s) for s in cases[:3])
    for c in stored:
        sim = pf.Simulation.from_dict(c.inputs)
        assert _store.case_key(sim) == c.key
        (value,) = [v for s, v in zip(cases, first, strict=False) if s == sim]
        assert c.value == value and not c.error_type
    # again, with two more cases: only those run; the stored ones come back as computed
    sc.CALLS[0] = 0
    second = pf.sweep(cases, reduce=sc.tip_start_and_frequency, out=store, chunksize=2)
    assert sc.CALLS[0] == 2
    assert second[:3] == first
    _check_physics(cases, second)
    assert len(pf.load_sweep(store)) == 5
    # and once more: nothing runs, and the order follows the cases given
    sc.CALLS[0] = 0
    assert pf.sweep(cases[::-1], reduce=sc.tip_start_and_frequency, out=store) == second[::-1]
    assert sc.CALLS[0] == 0


def test_a_streamed_sweep_on_an_executor_stores_failed_cases_and_the_others_of_their_chunk(tmp_path):
    cases = sc.free_cases(2) + [dict(pipe=sc.PIPE, flow_speed=60.0, duration=5.0, dt=0.05, scheme="paper")]
    with ThreadPoolExecutor(2) as pool:
        out = pf.sweep(cases, reduce=sc.tip_start_and_frequency, out=tmp_path, executor=pool, chunksize=3)
        again = pf.sweep(cases, reduce=sc.tip_start_and_frequency, out=tmp_path, executor=pool, chunksize=3)
    _check_physics(cases[:2], out[:2])
    assert isinstance(out[2], pf.FailedCase) and out[2].error_type == "DivergenceError" and "step" in out[2].message
    assert again[:2] == out[:2]
    assert isinstance(again[2], pf.FailedCase) and (again[2].error_type, again[2].message) == (
        out[2].error_type, out[2].message) and again[2].index == 2 and again[2].result is None


def test_without_reduce_a_streamed_sweep_stores_and_returns_the_tip_and_the_metrics(tmp_path):
    (sim,) = sc.free_cases(1)
    (value,) = pf.sweep([sim], out=tmp_path)
    assert set(value) == {"t", "tip", "cost", "peak_moment", "peak_bending_moment", "settling_time",
                          "limit_cycle_amplitude", "success"}
    assert value["t"][-1] == pytest.approx(sim.duration) and value["tip"].shape == (sim.n_samples, 3)
    assert value["tip"][0, 1] == pytest.approx(sim.initial_tip_displacement, rel=1e-9)
    assert sc.ringing_frequency(value["t"], value["tip"][:, 1]) == pytest.approx(F1, rel=5e-3)
    (again,) = pf.sweep([sim], out=tmp_path)
    assert list(again) == list(value)
    for k in value:
        np.testing.assert_array_equal(again[k], value[k])  # NaN where not recorded, on both


def test_a_store_made_with_another_reduce_is_refused_naming_it(tmp_path):
    (sim,) = sc.free_cases(1, duration=0.05)
    pf.sweep([sim], out=tmp_path, reduce=sc.tip_start_and_frequency)
    with pytest.raises(ValueError, match="tip_start_and_frequency"):
        pf.sweep([sim], out=tmp_path)


@pytest.mark.parametrize("reduce, named", [(lambda r: "text", "str"), (lambda r: {"a b": 1.0}, "a b"),
                                           (lambda r: {"c": 1j}, "complex")])
def test_a_reduced_value_the_store_cannot_hold_raises_typeerror_naming_it(tmp_path, reduce, named):
    (sim,) = sc.free_cases(1, duration=0.05)
    with pytest.raises(TypeError, match=named):
        pf.sweep([sim], out=tmp_path, reduce=reduce)
    assert not list(tmp_path.glob("part-*.nc"))


def test_store_values_round_trip_numbers_arrays_tuples_and_ragged_mappings(tmp_path):
    """The encoding of the parts, on values of known content (not computed by pipeflow)."""
    values = [1.5, np.arange(6.0).reshape(2, 3), (1.0, 2.5), {"a": 2.0, "b": np.ones(4)},
              {"b": np.zeros((2, 2)), "c": True}, {"a": np.array([])}]
    entries = [(f"{i:032x}", json.dumps({"case": i}), v, "", "") for i, v in enumerate(values)]
    entries.append(("f" * 32, "{}", None, "DivergenceError", "diverged at step 7 (t = 0.35 s) ü"))
    _store.write_part(tmp_path / "part-0000000000000000.nc", entries)
    back = _store.read_part(tmp_path / "part-0000000000000000.nc")
    assert [c.key for c in back] == [e[0] for e in entries]
    assert back[0].value == 1.5 and isinstance(back[0].value, float)
    np.testing.assert_array_equal(back[1].value, values[1])
    assert back[2].value == (1.0, 2.5)
    assert list(back[3].value) == ["a", "b"] and back[3].value["a"] == 2.0
    np.testing.assert_array_equal(back[3].value["b"], np.ones(4))
    assert list(back[4].value) == ["b", "c"] and back[4].value["c"] == 1.0
    np.testing.assert_array_equal(back[4].value["b"], np.zeros((2, 2)))
    assert back[5].value["a"].shape == (0,)
    assert back[6].value is None and back[6].error_type == "DivergenceError" and back[6].message.endswith("ü")
    assert [c.inputs for c in back[:6]] == [{"case": i} for i in range(6)]


def test_chunksize_must_be_a_positive_integer_naming_it():
    for bad in (0, -3, 1.5, "2"):
        with pytest.raises(pf.InvalidParameterError, match="chunksize"):
            pf.sweep(sc.free_cases(1, duration=0.05), chunksize=bad)


_KILLED_SWEEP = """
import sys
import _sweep_cases as sc, pipeflow as pf
pf.sweep(sc.free_cases(int(sys.argv[2])), reduce=sc.tip_start_and_frequency, out=sys.argv[1], chunksize=1)
print("finished")
"""


@pytest.mark.skipif(not hasattr(signal, "SIGKILL"), reason="needs SIGKILL")
def test_a_sweep_killed_mid_way_leaves_a_store_that_resumes_running_only_the_rest(tmp_path):
    store, n = tmp_path / "store", 24
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(Path(__file__).parent), os.environ.get("PYTHONPATH", "")]),
               RAYON_NUM_THREADS="1", PIPEFLOW_TEST_REDUCE_DELAY="0.05")  # 24 x 50 ms: killed mid-way
    p = subprocess.Popen([sys.executable, "-c", _KILLED_SWEEP, str(store), str(n)], env=env,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60.0
        while len(list(store.glob("part-*.nc"))) < 2 and time.monotonic() < deadline and p.poll() is None:
            time.sleep(0.005)
        p.send_signal(signal.SIGKILL)
        out, err = p.communicate(timeout=30)
    finally:
        if p.poll() is None:
            p.kill()
            p.communicate()
    assert p.returncode == -signal.SIGKILL, err[-2000:]
    assert "finished" not in out
    before = pf.load_sweep(store)  # every part there is complete (or the read raises)
    assert 2 <= len(before) < n, f"{len(before)} cases stored before the kill"
    cases = sc.free_cases(n)
    sc.CALLS[0] = 0
    resumed = pf.sweep(cases, reduce=sc.tip_start_and_frequency, out=store)
    assert sc.CALLS[0] == n - len(before)  # only what was not stored ran
    _check_physics(cases, resumed)
    stored = {c.key: c.value for c in pf.load_sweep(store)}
    assert len(stored) == n
    for sim, v in zip(cases, resumed, strict=True):
        assert stored[_store.case_key(sim)] == v
    assert math.isfinite(sum(v["frequency"] for v in resumed))


def test_a_grid_with_a_store_runs_only_the_cells_it_does_not_hold(tmp_path):
    pytest.importorskip("xarray")
    first = pf.grid(sc.PIPE, [18.0, 22.0], [0.5], [0.0], duration=0.2, out=tmp_path)
    assert len(pf.load_sweep(tmp_path)) == 2
    # Q*/W = 0: Q* = 0 in eq. (21), so F = 0 and the cost Σ FᵀWF + YᵀQY = 0
    np.testing.assert_array_equal(first["cost"].values, 0.0)
    more = pf.grid(sc.PIPE, [18.0, 22.0], [0.5], [0.0, 6.0], duration=0.2, out=tmp_path)
    assert len(pf.load_sweep(tmp_path)) == 4
    assert more.sel(q_over_w=[0.0]).identical(first)
    assert (more["cost"].sel(q_over_w=6.0).values > 0.0).all()
