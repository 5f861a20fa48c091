"""pipeflow.sweep: results in order, identical to simulate(); failures flagged per case;
any concurrent.futures.Executor (a dask LocalCluster); pickling of inputs and results."""

from __future__ import annotations

import os
import pickle

import numpy as np
import pipeflow as pf
import pytest
from pipeflow.sweep import FailedCase, sweep

PIPE = pf.Pipe.lin_tsai_1997()
CTL = pf.Control(actuators=(0.5,), q_over_w=6.0, w=1.0)


def _cases():
    return [
        dict(flow_speed=22.0, duration=0.2, control=CTL),
        dict(flow_speed=18.0, duration=0.1, scheme="custom", formulation="consistent", iterations=2),
        dict(flow_speed=22.0, duration=0.1, initial_tip_displacement=0.02,
             control=pf.Control(actuators=(0.5, 1.0), q_over_w=3.0, w=2.0, law="lagged")),
        dict(flow_speed=20.0, duration=0.05, base_acceleration=np.sin(np.linspace(0.0, 3.0, 51))),
    ]


def _same(a, b):
    assert isinstance(a, pf.SimulationResult) and isinstance(b, pf.SimulationResult)
    assert a == b
    for k in ("t", "displacement", "velocity", "acceleration", "bending_moment", "control_input", "cost_history"):
        assert np.array_equal(getattr(a, k), getattr(b, k)), k


def test_sweep_equals_simulate_exactly():
    cases = _cases()
    out = sweep(pipe=PIPE, cases=cases)
    assert len(out) == len(cases)
    for case, res in zip(cases, out, strict=False):
        _same(res, pf.simulate(PIPE, **case))


def test_diverging_case_is_flagged_and_others_intact():
    bad = dict(flow_speed=60.0, duration=5.0, dt=0.05, scheme="paper")  # diverges at step 48 (t = 2.4 s)
    with pytest.raises(pf.DivergenceError):
        pf.simulate(PIPE, **bad)
    cases = _cases()
    cases.insert(1, bad)
    out = sweep(pipe=PIPE, cases=cases)
    f = out[1]
    assert isinstance(f, FailedCase) and not f.success
    assert f.index == 1 and f.case is bad and f.error_type == "DivergenceError"
    assert "step" in f.message
    for i in (0, 2, 3, 4):
        _same(out[i], pf.simulate(PIPE, **cases[i]))


@pytest.mark.parametrize(
    "bad, kind",
    [
        (dict(flow_speed=22.0, duration=0.1, dt=0.03), "InvalidParameterError"),  # not a multiple
        (dict(flow_speed=-1.0, duration=0.1), "InvalidParameterError"),
        (dict(flow_speed=22.0, duration=0.1, control=pf.Control(actuators=(0.55,))), "InvalidParameterError"),
        (dict(flow_speed=22.0, duration=0.1, beta=-1.0), "InvalidParameterError"),
        (dict(flow_speed=22.0, duration=0.1, dt=1e-310), "InvalidParameterError"),  # duration/dt overflows
    ],
)
def test_invalid_case_is_flagged(bad, kind):
    good = dict(flow_speed=22.0, duration=0.05, control=CTL)
    out = sweep(pipe=PIPE, cases=[good, bad, good])
    assert isinstance(out[1], FailedCase) and out[1].index == 1
    assert out[1].error_type == kind, out[1]
    _same(out[0], out[2])
    _same(out[0], pf.simulate(PIPE, **good))


@pytest.mark.parametrize(
    "bad, named",
    [(dict(flow_speed=22.0, duration=0.1, speed=3.0), "speed"), (dict(flow_speed=22.0), "duration"),
     ([("flow_speed", 22.0)], "list")],
)
def test_structural_mistake_in_a_case_raises_at_once(bad, named):
    """An unknown key, a missing required field or a case that is not a mapping is a
    programming error: TypeError naming it, before anything runs."""
    with pytest.raises(TypeError, match=named):
        sweep([dict(flow_speed=22.0, duration=0.05), bad], pipe=PIPE)


def test_empty_and_progress(capsys):
    assert sweep(pipe=PIPE, cases=[]) == []
    cases = [dict(flow_speed=v, duration=0.02) for v in (10.0, 20.0, 22.0)]
    out = sweep(pipe=PIPE, cases=cases, progress=True)
    for c, r in zip(cases, out, strict=False):
        _same(r, pf.simulate(PIPE, **c))


def test_pickling_round_trips():
    assert pickle.loads(pickle.dumps(PIPE)) == PIPE
    p2 = pickle.loads(pickle.dumps(PIPE.replace(n_elements=20, inertia="thin_wall")))
    assert p2.n_elements == 20 and p2.bending_stiffness == PIPE.replace(inertia="thin_wall").bending_stiffness
    assert pickle.loads(pickle.dumps(CTL)) == CTL
    res = pf.simulate(PIPE, 22.0, 0.05, control=CTL)
    _same(pickle.loads(pickle.dumps(res)), res)
    f = sweep(pipe=PIPE, cases=[dict(flow_speed=-1.0, duration=0.1)])[0]
    assert pickle.loads(pickle.dumps(f)) == f


def test_dask_executor_equals_default_path():
    distributed = pytest.importorskip("distributed")
    cases = _cases()
    cases.insert(2, dict(flow_speed=60.0, duration=5.0, dt=0.05, scheme="paper"))
    cases.append(dict(flow_speed=-1.0, duration=0.1))
    default = sweep(pipe=PIPE, cases=cases)
    with distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1,
                                  dashboard_address=":0") as cluster, distributed.Client(cluster) as client:
        remote = sweep(pipe=PIPE, cases=cases, executor=client.get_executor())
    assert len(remote) == len(default)
    for a, b in zip(default, remote, strict=False):
        if isinstance(a, FailedCase):
            assert b == a
        else:
            _same(a, b)


# --- chunks: a task per chunk of cases, run in Rust in parallel on the worker ------------


def _raises_at_high_speed(result):
    if result.inputs.flow_speed > 21.0:
        raise RuntimeError("no metric above 21 m/s")
    return result.cost


def test_a_chunked_sweep_on_an_executor_equals_the_default_path_and_rings_at_euler_bernoulli():
    """Chunks of 3 on a thread pool: every case bit for bit the default path's, a diverging
    and an invalid case their own FailedCase in a chunk whose other cases are intact, and the
    free vibration at rest at the Euler-Bernoulli first frequency (an independent number)."""
    from concurrent.futures import ThreadPoolExecutor

    import _sweep_cases as sc
    import analytic as an

    cases = _cases()
    cases.insert(1, dict(flow_speed=60.0, duration=5.0, dt=0.05, scheme="paper"))  # diverges
    cases.insert(3, dict(flow_speed=-1.0, duration=0.1))  # invalid
    cases.append(dict(flow_speed=0.0, duration=3.0, dt=5e-3, initial_tip_displacement=1e-3, record=("tip",)))
    default = sweep(pipe=PIPE, cases=cases)
    with ThreadPoolExecutor(2) as pool:
        chunked = sweep(pipe=PIPE, cases=cases, executor=pool, chunksize=3)
    assert len(chunked) == len(cases)
    for a, b in zip(default, chunked, strict=True):
        if isinstance(a, FailedCase):
            assert (b.index, b.error_type, b.message) == (a.index, a.error_type, a.message)
        else:
            _same(a, b)
    assert chunked[1].error_type == "DivergenceError" and chunked[1].result is not None
    assert chunked[3].error_type == "InvalidParameterError"
    m = PIPE.pipe_mass_per_length + PIPE.fluid_mass_per_length
    f1 = an.cantilever_bending_frequencies_hz(PIPE.bending_stiffness, m, PIPE.length, 1)[0]
    assert sc.ringing_frequency(chunked[-1].t, chunked[-1].tip[:, 1]) == pytest.approx(f1, rel=5e-3)


def test_a_case_whose_reduce_raises_on_an_executor_is_its_failed_case_and_the_rest_of_its_chunk_is_kept():
    from concurrent.futures import ThreadPoolExecutor

    cases = [dict(flow_speed=v, duration=0.05, control=CTL) for v in (18.0, 22.0, 20.0)]
    with ThreadPoolExecutor(1) as pool:
        out = sweep(pipe=PIPE, cases=cases, executor=pool, chunksize=3, reduce=_raises_at_high_speed)
    assert isinstance(out[1], FailedCase) and out[1].error_type == "RuntimeError" and "21 m/s" in out[1].message
    assert out[0] == pf.simulate(PIPE, **cases[0]).cost and out[2] == pf.simulate(PIPE, **cases[2]).cost


def test_the_default_chunk_is_four_per_worker_thread_at_most_64_cases():
    from concurrent.futures import ThreadPoolExecutor

    from pipeflow.sweep import _workers, default_chunksize

    assert [default_chunksize(n, w) for n, w in ((400, 2), (401, 2), (3, 8), (0, 2), (10**4, 2), (100, 0))] == \
        [50, 51, 1, 1, 64, 25]
    with ThreadPoolExecutor(3) as pool:
        assert _workers(pool) == 3
    assert _workers(None) == os.cpu_count()


@pytest.fixture(scope="module")
def dask_client():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=":0") as cluster, distributed.Client(cluster) as client:
        yield client


def test_dask_chunked_and_streamed_sweeps_equal_the_default_path_and_resume(dask_client, tmp_path):
    """On a LocalCluster: the default chunk comes from the client's threads (2), chunked
    results equal the default path's, a streamed sweep stores every case with its inputs,
    and a second one with the same store runs none."""
    import _sweep_cases as sc
    from pipeflow import _store
    from pipeflow.sweep import _workers

    ex = dask_client.get_executor()
    assert _workers(ex) == 2
    cases = sc.free_cases(6, duration=1.8)
    default = sweep(cases, reduce=lambda r: r.cost)
    assert sweep(cases, executor=ex, reduce=lambda r: r.cost, chunksize=4) == default
    first = sweep(cases, executor=ex, out=tmp_path, reduce=sc.tip_start_and_frequency)
    for sim, v in zip(cases, first, strict=True):
        assert v["w0"] == pytest.approx(sim.initial_tip_displacement, rel=1e-9)  # the start shape's input
    assert sorted(c.key for c in pf.load_sweep(tmp_path)) == sorted(_store.case_key(s) for s in cases)
    sc.CALLS[0] = 0  # the workers are threads of this process (processes=False): their calls count here
    assert sweep(cases, executor=ex, out=tmp_path, reduce=sc.tip_start_and_frequency) == first
    assert sc.CALLS[0] == 0
