"""Robustness: huge requests, Ctrl-C, derived quantities, argument types, damaged and
crafted files and atomic output (the property-based fuzz of the public API is in
test_fuzz.py).

Requirements checked (each test names its own):

- R-memory: a request whose record, or a dense analysis whose matrices, would not fit
  is refused before anything is allocated, naming the argument and the bytes (or the
  largest mesh); no input reaches a Rust panic or abort.
- R-interrupt: Ctrl-C stops a Rust-only call promptly with KeyboardInterrupt (never a
  PanicException), the first call of a fresh process included; a sweep on a thread or
  process pool cancels its pending cases and stops its running ones, and the process ends,
  within 2 s.
- R-law: a Python controller that raises is its run's error (its own type, with a note
  naming the law) and, in a sweep, that case's FailedCase naming the law; the other cases
  keep their results.
- R-base: the random base-acceleration record is bounded by the record limit of a run, and
  a bad seed is named.
- R-derived: a pipe whose section or element values overflow or underflow (A, I, EI,
  EA, μ, EI/l³ …) is refused with a ValueError naming the input; a thin wall is exact.
- R-types: numpy integers and floats are accepted as Python ones; bools and complex
  numbers are refused for numbers, naming the argument.
- R-counts: the linear analyses return the same number of values at every flow speed,
  and refuse sizes they cannot deliver; the spectrum bounds its FFT.
- R-load: :func:`pipeflow.load` checks a file against the schema (members, dtypes,
  shapes, metadata types, JSON depth, sizes before allocation) and raises one
  ResultFileError (a ValueError) naming the problem; pickles stay refused. A crafted
  compressed file (a small file that decompresses to gigabytes, or whose zip directory
  lies about its sizes) is refused quickly, before it is decompressed, in a process whose
  address space is capped; so is a FIFO, without waiting for a writer.
- R-save: saving follows symbolic links, keeps the file's permissions, and names the
  target, never the hidden temporary file, in errors; it writes only regular files: a
  FIFO or a socket at the target is never replaced.
- R-staging: a staging folder left by a killed run (SIGKILL, or a PID that no longer
  exists, or whose PID another process has now) is removed by the next run; one in use
  stays.
- R-reproduce: ``reproduce`` checks its folder before computing, leaves no temporary
  file and no new figure beside an old report when interrupted (SIGINT, SIGTERM), and
  writes the report last.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import pickle
import re
import signal
import subprocess
import sys
import time
import zipfile

import numpy as np
import pipeflow as pf
import pytest
from _archive import members as _members
from _archive import meta as _meta
from _archive import with_meta as _with_meta
from _archive import write as _write
from pipeflow.results import ResultFileError

PAPER = pf.Pipe.lin_tsai_1997()


def _quiet_sim(*args, **kw):
    kw.setdefault("progress", False)
    return pf.simulate(*args, **kw)


# ======================================================================================
# R-memory: huge requests are refused before allocation
# ======================================================================================


def test_memory_a_record_too_large_is_refused_before_allocation_naming_the_bytes():
    # 1e12 samples of every channel: ~9.2e14 bytes, far above the 4 GiB default
    with pytest.raises(pf.InvalidParameterError,
                       match=r"`duration` = (1e\+?0?9|1000000000) .*dt = 0\.001 s and n_elements = 10 .*9\.2\d*e14 bytes.*max_record_bytes"):
        _quiet_sim(PAPER, 22.0, 1e9)


def test_memory_a_reservation_the_system_refuses_is_a_memory_error():
    # the limit raised past what the process may map (address space capped at 2 GiB in
    # a child process): the fallible reservation fails and surfaces as MemoryError, not
    # an abort
    code = ("import resource; resource.setrlimit(resource.RLIMIT_AS, (2**31, 2**31))\n"
            "import pipeflow as pf\n"
            "try:\n"
            "    pf.simulate(pf.Pipe.lin_tsai_1997(), 22.0, 1e4, progress=False, max_record_bytes=2**62)\n"
            "except MemoryError as e:\n"
            "    print('MemoryError:', e)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("MemoryError: could not reserve") and "`every`" in out.stdout


_DENSE_CALLS = {
    # each would form dense matrices of a 10 000-element mesh (7.2 GB per 30 000² matrix)
    "global_matrices": "pf.global_matrices(p, 0.0)",
    "global_matrices at a displacement": "pf.global_matrices(p, 0.0, displacement=np.zeros(3 * p.n_elements))",
    "state_space": "pf.state_space(p, 22.0, [0.5])",
    "state_space on every DOF": "pf.state_space(p, 22.0, [0.5], dofs='all')",
    # (the designs and loops on the dense model: model="auto" takes the reduced one there)
    "lqr": "pf.lqr(p, 22.0, [0.5], 1.0, 1.0, 1e-3, model='dense')",
    "lqg": "pf.lqg(p, 22.0, [0.5], 1.0, 1.0, 1e-3, noise=1e-3, model='dense')",
    "eigenvalues": "pf.eigenvalues(p, 1.0)",
    "closed_loop": "pf.closed_loop(p, 22.0, control=pf.Control([0.5]), model='dense')",
    "h2_norm": "pf.h2_norm(p, 22.0, pf.Control([0.5]), model='dense')",
}


def test_memory_dense_analyses_of_a_huge_mesh_are_refused_at_once_naming_n_elements():
    """Every dense linear-algebra path goes through the core's one dense-size guard: the
    10 000-element mesh (which the model accepts, and the time stepping handles in band
    storage) is refused as InvalidParameterError naming `n_elements`, its value and the
    largest mesh, before anything is allocated — in a child capped at 2 GiB of address
    space, so that a regression fails here instead of filling the machine."""
    code = ("import resource; resource.setrlimit(resource.RLIMIT_AS, (2 << 30, 2 << 30))\n"
            "import json, time\nimport numpy as np\nimport pipeflow as pf\n"
            "p = pf.Pipe.lin_tsai_1997(n_elements=10000)\n"
            f"calls = {_DENSE_CALLS!r}\n"
            "for name, call in calls.items():\n"
            "    t = time.perf_counter()\n"
            "    try:\n"
            "        eval(call)\n"
            "        out = ('returned', '')\n"
            "    except BaseException as e:\n"
            "        out = (type(e).__name__, str(e))\n"
            "    print(json.dumps([name, time.perf_counter() - t, *out]), flush=True)\n")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    import json

    seen = {name: (elapsed, kind, msg) for name, elapsed, kind, msg in map(json.loads, run.stdout.splitlines())}
    assert set(seen) == set(_DENSE_CALLS)
    for name, (elapsed, kind, msg) in seen.items():
        assert kind == "InvalidParameterError", (name, kind, msg)
        assert re.match(r"`n_elements` = 10000 is invalid: expected at most \d+ elements for ", msg), (name, msg)
        assert elapsed < 0.1, (name, elapsed)
    # the bounds: 128 MiB for the largest dense matrix, and the older time caps kept
    assert "at most 1365 elements for the dense global matrices" in seen["global_matrices"][2]
    assert "7.200e9 bytes, above the bound of 134217728 bytes" in seen["global_matrices"][2]
    assert "at most 1024 elements for a dense state-space plant" in seen["state_space"][2]
    assert "at most 682 elements" in seen["state_space on every DOF"][2]
    assert "at most 400 elements for a (dense) eigen-analysis" in seen["eigenvalues"][2]
    for name in ("lqr", "lqg", "closed_loop", "h2_norm"):
        assert "at most 150 elements for the (dense) closed-loop map" in seen[name][2]


@pytest.mark.parametrize(
    ("duration", "dt"),
    [(2.0**62 * 1e-3, 1e-3), (1e-3, 1e-27), (1.0, 1e-310), (1.0, 1e-300), (1.0, 1e-200)],
)
def test_memory_step_counts_beyond_the_limit_are_a_value_error_naming_dt(duration, dt):
    # never OverflowError / PanicException / an endless run: N ≤ 2⁵³ is checked first
    with pytest.raises(pf.InvalidParameterError, match="`dt`"):
        _quiet_sim(PAPER, 22.0, duration, dt=dt)


def test_memory_a_sweep_keeps_its_good_cases_when_one_case_is_huge_or_overflows():
    cases = [dict(flow_speed=18.0, duration=0.005), dict(flow_speed=22.0, duration=1e9),
             dict(flow_speed=22.0, duration=1.0, dt=1e-310), dict(flow_speed=18.0, duration=0.004)]
    out = pf.sweep(cases, pipe=PAPER)
    assert [type(r).__name__ for r in out] == ["SimulationResult", "FailedCase", "FailedCase", "SimulationResult"]
    assert out[1].error_type == out[2].error_type == "InvalidParameterError"
    assert "`duration`" in out[1].message and "max_record_bytes" in out[1].message and "`dt`" in out[2].message


# ======================================================================================
# R-interrupt: Ctrl-C stops Rust-only calls
# ======================================================================================

_INTERRUPT_CALLS = {
    # each runs for several seconds in Rust if not interrupted (the default scheme: the
    # paper's undamped Newmark lets the 400-element pipe diverge at t = 5.2 s, which a fast
    # machine reaches in 0.25 s, before the signal)
    "simulate without progress": "pf.simulate(pf.Pipe.lin_tsai_1997(n_elements=400), 22.0, 30.0, "
                                 "progress=False, record=['tip'])",
    "sweep": "pf.sweep([dict(flow_speed=22.0, duration=30.0, record=['tip'])] * 2, "
             "pipe=pf.Pipe.lin_tsai_1997(n_elements=400))",
    # the first array-making call of a fresh process: the NumPy C API must already be
    # loaded, or the pending Ctrl-C surfaces as a PanicException while it loads
    # (one dense eigen-solve, ~4 s at 400 elements: it runs on a detached worker, so the
    # call returns at the signal and the worker's result is dropped)
    "first eigen-analysis": "pf.eigenvalues(pf.Pipe.lin_tsai_1997(n_elements=400), 1.0)",
    "closed loop": "pf.closed_loop(pf.Pipe.lin_tsai_1997(n_elements=150), 22.0, control=pf.Control([0.5]), "
                   "model='dense')",
    # (the dense loci: the band ones at 200 elements take milliseconds)
    "eigenvalue loci": "pf.eigenvalue_loci(pf.Pipe.lin_tsai_1997(n_elements=200), [0.0, 10.0, 20.0, 30.0], "
                       "method='dense')",
    # a stability search stops at its next eigen-solve (the band path at a tenth of the
    # default resolution: ~5000 scan points, several seconds)
    "stability search": "pf.stability_boundaries(pf.Pipe.lin_tsai_1997(n_elements=150), v_max=100.0, "
                        "resolution=0.001)",
}


def _default_sigint() -> None:
    """In the child: SIGINT at its default, whatever this process inherited (a job started
    in the background of a non-interactive shell ignores SIGINT, and a Python started with
    SIGINT ignored installs no KeyboardInterrupt handler)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _interrupt(code: str, delay: float) -> tuple[int, str, float]:
    script = "import pipeflow as pf, sys\nsys.stdout.write('ready\\n'); sys.stdout.flush()\n" + code + \
             "\nprint('finished')\n"
    p = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         preexec_fn=_default_sigint)
    try:
        assert p.stdout.readline().strip() == "ready"
        time.sleep(delay)
        t0 = time.monotonic()
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=30)
        return p.returncode, err, time.monotonic() - t0
    finally:
        if p.poll() is None:
            p.kill()
            p.communicate()


#: Seconds from "ready" to the signal: 0.3 s, but less for a call that is shorter than that
#: on a fast machine (the 150-element closed loop, the largest allowed, takes 0.28 s of CPU).
_INTERRUPT_DELAYS = {"closed loop": 0.05}


@pytest.mark.parametrize("name", list(_INTERRUPT_CALLS))
def test_interrupt_ctrl_c_stops_a_rust_only_call_within_two_seconds(name):
    rc, err, elapsed = _interrupt(_INTERRUPT_CALLS[name], delay=_INTERRUPT_DELAYS.get(name, 0.3))
    assert "PanicException" not in err, err[-2000:]
    assert "KeyboardInterrupt" in err, err[-2000:]
    assert rc != 0
    assert elapsed < 2.0, f"{name}: exited {elapsed:.2f} s after SIGINT"


_EXECUTOR_SWEEPS = {
    # four cases of ~5 s each on two workers (the default scheme: the 400-element pipe does
    # not diverge), ~10 s if not interrupted
    "thread pool": ("ThreadPoolExecutor", "dict(flow_speed=22.0, duration=30.0, record=['tip'])"),
    "process pool": ("ProcessPoolExecutor", "dict(flow_speed=22.0, duration=30.0, record=['tip'])"),
    # a Python controller runs with the GIL, on the pool thread
    "thread pool, Python controller": (
        "ThreadPoolExecutor",
        "dict(flow_speed=22.0, duration=30.0, record=['tip'], "
        "control=pf.Control([0.5], law=lambda t, y: [0.0], weighting='nodal'))"),
}


def _children(pid):
    """The PIDs whose parent is `pid` (Linux /proc)."""
    out = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as fh:
                    fields = fh.read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                out.append(int(entry))
    return out


def _running(pid):
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"  # a zombie has ended
    except OSError:
        return False


@pytest.mark.skipif(not os.path.isdir("/proc"), reason="lists the pool's processes from /proc")
@pytest.mark.parametrize("name", list(_EXECUTOR_SWEEPS))
def test_interrupt_ctrl_c_stops_a_sweep_on_an_executor_and_the_process_ends_within_two_seconds(name):
    pool, case = _EXECUTOR_SWEEPS[name]
    script = (f"import pipeflow as pf, sys\nfrom concurrent.futures import {pool}\n"
              "p = pf.Pipe.lin_tsai_1997(n_elements=400)\n"
              f"ex = {pool}(2)\n"
              "ex.submit(int).result()\n"  # the workers exist before 'ready'
              "sys.stdout.write('ready\\n'); sys.stdout.flush()\n"
              f"pf.sweep([{case}] * 4, pipe=p, executor=ex)\n"
              "print('finished')\n")
    p = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         preexec_fn=_default_sigint)
    try:
        assert p.stdout.readline().strip() == "ready"
        time.sleep(0.5)  # both workers are running a case
        workers = _children(p.pid)
        t0 = time.monotonic()
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=30)
        elapsed = time.monotonic() - t0
        while any(map(_running, workers)) and time.monotonic() - t0 < 2.0:
            time.sleep(0.02)
        left = [w for w in workers if _running(w)]
    finally:
        if p.poll() is None:
            p.kill()
            p.communicate()
    assert "KeyboardInterrupt" in err and "finished" not in out, err[-2000:]
    assert p.returncode != 0
    assert elapsed < 2.0, f"{name}: exited {elapsed:.2f} s after SIGINT"
    assert left == [], f"{name}: pool processes {left} still running 2 s after SIGINT"


# ======================================================================================
# R-law: a Python controller that raises
# ======================================================================================


def _divides_by_zero(t, y):
    return [1.0 / 0.0]


def _fails_at_step_3(t, y):
    if t > 2.5e-3:
        raise KeyError("sensor 7")
    return [0.0]


@pytest.mark.parametrize("executor", [None, "threads"])
def test_law_a_raising_controller_is_its_cases_failed_case_naming_the_law_the_others_intact(executor):
    from concurrent.futures import ThreadPoolExecutor

    law = pf.Control([0.5], law=_divides_by_zero, weighting="nodal")
    cases = [dict(flow_speed=22.0, duration=0.01), dict(flow_speed=22.0, duration=0.01, control=law),
             dict(flow_speed=18.0, duration=0.01, control=pf.Control([0.5], law=_fails_at_step_3, weighting="nodal")),
             dict(flow_speed=18.0, duration=0.01)]
    pool = None if executor is None else ThreadPoolExecutor(2)
    try:
        out = pf.sweep(cases, pipe=PAPER, executor=pool)
    finally:
        if pool is not None:
            pool.shutdown()
    assert [type(r).__name__ for r in out] == ["SimulationResult", "FailedCase", "FailedCase", "SimulationResult"]
    assert out[0] == pf.Simulation(PAPER, 22.0, 0.01).run(progress=False)
    assert out[3] == pf.Simulation(PAPER, 18.0, 0.01).run(progress=False)
    assert out[1].index == 1 and out[1].error_type == "ZeroDivisionError"
    assert "division by zero" in out[1].message and "_divides_by_zero" in out[1].message
    assert out[2].error_type == "KeyError" and "sensor 7" in out[2].message and "_fails_at_step_3" in out[2].message
    assert "t = 0.003 s" in out[2].message


def test_law_a_raising_controller_is_the_runs_error_with_a_note_naming_the_law():
    sim = pf.Simulation(PAPER, 22.0, 0.01, control=pf.Control([0.5], law=_fails_at_step_3, weighting="nodal"))
    with pytest.raises(KeyError, match="sensor 7") as err:
        sim.run(progress=False)
    notes = getattr(err.value, "__notes__", [])
    assert any("_fails_at_step_3" in n and "t = 0.003 s" in n for n in notes), notes


# ======================================================================================
# R-base: the random base-acceleration record
# ======================================================================================


def test_base_a_record_beyond_the_record_limit_is_refused_before_allocation_naming_it():
    from pipeflow.simulation import MAX_RECORD_BYTES

    t0 = time.monotonic()
    with pytest.raises(pf.InvalidParameterError,
                       match=r"`duration` = 4000000\.0 s .*4000000001 samples, 3\.2e\+10 bytes.*`max_record_bytes` = "
                             + str(MAX_RECORD_BYTES)):
        pf.random_base_acceleration(4e6, 1e-3)
    assert time.monotonic() - t0 < 1.0
    assert MAX_RECORD_BYTES == pf.Simulation(PAPER, 22.0, 1.0).max_record_bytes  # the one bound
    with pytest.raises(pf.InvalidParameterError, match="`max_record_bytes` = 800"):
        pf.random_base_acceleration(0.1, 1e-3, max_record_bytes=800)
    assert pf.random_base_acceleration(0.1, 1e-3, seed=1, max_record_bytes=808).shape == (101,)


@pytest.mark.parametrize("seed", [-3, 2.5, "abc", True, [-1]])
def test_base_a_bad_seed_is_refused_naming_seed(seed):
    with pytest.raises(pf.InvalidParameterError, match=r"`seed` = .* is invalid: expected an integer >= 0"):
        pf.random_base_acceleration(0.01, 1e-3, seed=seed)


# ======================================================================================
# R-derived: section and element values
# ======================================================================================


@pytest.mark.parametrize(
    ("overrides", "name"),
    [
        (dict(outer_diameter=1e100, wall_thickness=1e99), "outer_diameter"),  # D⁴ overflows: I = NaN
        (dict(outer_diameter=1e-90, wall_thickness=1e-91), "outer_diameter"),  # I underflows to 0
        (dict(outer_diameter=10.0, wall_thickness=1.0, youngs_modulus=1e307), "youngs_modulus"),  # EI = inf
        (dict(pipe_density=5e-324), "pipe_density"),  # ρp A = 0
        (dict(length=1e-110), "length"),  # EI/l³ = inf
    ],
)
def test_derived_values_that_overflow_or_underflow_are_refused_naming_the_input(overrides, name):
    with pytest.raises(pf.InvalidParameterError, match=f"`{name}`") as err:
        pf.Pipe.lin_tsai_1997(**overrides)
    assert len(str(err.value)) < 400  # floats in exponent form, not hundreds of digits


def test_derived_a_thin_wall_is_exact_and_its_analyses_are_finite():
    # D² − Dᵢ² would round to 0 for this wall; A = π t (D − t) does not
    p = pf.Pipe.lin_tsai_1997(outer_diameter=1.0, wall_thickness=1e-17)
    assert p.area == pytest.approx(math.pi * 1e-17, rel=1e-15)
    assert p.second_moment == pytest.approx(math.pi * 1e-17 / 8, rel=1e-15)  # π D³ t / 8
    for q in (p.area, p.second_moment, p.bending_stiffness, p.axial_stiffness, p.pipe_mass_per_length):
        assert math.isfinite(q) and q > 0
    lam = pf.eigenvalues(p, 0.0)
    assert np.all(np.isfinite(lam)) and np.any(lam != 0)


# ======================================================================================
# R-types: argument conversion
# ======================================================================================


def test_types_numpy_integers_and_floats_are_accepted_like_python_ones():
    a = pf.Pipe.lin_tsai_1997(n_elements=np.int64(10), youngs_modulus=np.float32(2.5e8), length=np.float64(0.6858))
    b = pf.Pipe.lin_tsai_1997(n_elements=10, youngs_modulus=float(np.float32(2.5e8)), length=0.6858)
    assert a == b and type(a.n_elements) is int and type(a.youngs_modulus) is float
    c = pf.Control(actuators=np.array([0.5]), q_over_w=np.int32(6), w=np.float64(2.0))
    assert c.actuators == (0.5,) and c.q_over_w == 6.0


@pytest.mark.parametrize(
    ("make", "name"),
    [
        (lambda: pf.Pipe.lin_tsai_1997(youngs_modulus=True), "youngs_modulus"),
        (lambda: pf.Pipe.lin_tsai_1997(youngs_modulus=np.bool_(True)), "youngs_modulus"),
        (lambda: pf.Pipe.lin_tsai_1997(n_elements=True), "n_elements"),
        (lambda: pf.Pipe.lin_tsai_1997(n_elements=np.float64(10.0)), "n_elements"),
        (lambda: pf.Control(actuators=True), "actuators"),
        (lambda: pf.Control(actuators="0.5"), "actuators"),
        (lambda: pf.Control(q_over_w=1 + 0j), "q_over_w"),
        (lambda: pf.Pipe.lin_tsai_1997(length=np.complex128(1.0)), "length"),
        (lambda: pf.Pipe.lin_tsai_1997(length=10**400), "length"),
        (lambda: _quiet_sim(PAPER, 22.0, 0.01, base_acceleration=np.ones(11) * (1 + 1j)), "base_acceleration"),
        (lambda: _quiet_sim(PAPER, 22.0, 0.01, every=True), "every"),
    ],
)
def test_types_bools_complex_and_strings_are_refused_naming_the_argument(make, name):
    with pytest.raises(ValueError, match=f"`{name}`"):
        make()


@pytest.mark.parametrize("x", [5e-324, 1e-300, 0.04])
def test_a_position_that_rounds_to_the_clamped_root_is_refused(x):
    # a positive x/L below half an element rounds to node 0, the root: an actuator or a
    # spring there would index its DOFs at −1 (a Rust panic before this check)
    with pytest.raises(ValueError, match="`actuators`.*clamped root"):
        pf.simulate(PAPER, 22.0, 0.01, control=pf.Control([x]), progress=False)
    with pytest.raises(ValueError, match="`actuators`.*clamped root"):
        pf.state_space(PAPER, 22.0, [x])
    with pytest.raises(ValueError, match="`springs x_over_L`"):
        pf.Pipe.lin_tsai_1997(springs=[(x, 100.0, 1.0)])


def test_types_a_product_of_the_control_weights_that_leaves_the_float_range_is_refused():
    with pytest.raises(ValueError, match="q_over_w"):
        pf.Control(q_over_w=1e10, w=1e300)
    with pytest.raises(ValueError, match="q_over_w"):
        pf.Control(w=5e-324, q_over_w=0.5)


# ======================================================================================
# R-counts: linear analyses and spectra
# ======================================================================================


def test_counts_eigenvalues_have_one_value_per_mode_at_every_speed():
    pipe = pf.Pipe.lin_tsai_1997(n_elements=5)
    for v in (0.0, 21.0, 30.0, 60.0, 200.0):
        lam = pf.eigenvalues(pipe, v)
        assert lam.shape == (15,) and pf.axial_flags(pipe, v).shape == (15,)
        assert pf.modes(pipe, v).shapes.shape == (15, 6, 3)
    # an overdamped mode (two real roots at 30 m/s) keeps its larger root, so the largest
    # growth rate of the full state-space spectrum is kept
    M, C, K = pf.global_matrices(pipe, 30.0)
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    full = np.linalg.eigvals(A)
    assert pf.eigenvalues(pipe, 30.0).real.max() == pytest.approx(full.real.max(), rel=1e-6)


def test_counts_eigenvalue_loci_refuses_more_modes_than_the_mesh_has():
    loci = pf.eigenvalue_loci(PAPER, [0.0, 10.0, 20.0], n_modes=20)
    assert loci.eigenvalues.shape == (3, 20)
    for bad in (50, 0, True, 2.5):
        with pytest.raises(ValueError, match=r"`n_modes`.*\[1, 20\]"):
            pf.eigenvalue_loci(PAPER, [0.0, 10.0], n_modes=bad)


class _Record:
    def __init__(self, n):
        self.t = np.arange(n) * 1e-3
        self.tip_displacement = np.sin(2 * np.pi * 10 * self.t)


def test_counts_spectrum_of_a_short_record_uses_it_whole_and_bounds_the_fft():
    # shorter than nperseg: the whole record is one segment, and nfft is checked against it
    s = pf.spectrum(_Record(100), nperseg=4096, nfft=2048)
    assert (s.nperseg, s.nfft, s.frequency.shape) == (100, 2048, (1025,))
    with pytest.raises(ValueError, match="`nfft`"):
        pf.spectrum(_Record(100), nperseg=64, nfft=32)
    t0 = time.monotonic()
    with pytest.raises(ValueError, match="`nfft` must be <= 1048576"):
        pf.spectrum(_Record(4096), nfft=2**26)
    assert time.monotonic() - t0 < 1.0


# ======================================================================================
# R-load: the file schema
# ======================================================================================


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    res = _quiet_sim(PAPER, 22.0, 0.02, control=pf.Control([0.5], q_over_w=6.0))
    path = tmp_path_factory.mktemp("saved") / "run.npz"
    res.save(path)
    return res, path




def test_load_reads_back_what_save_wrote(saved):
    res, path = saved
    back = pf.load(path)
    assert back == res and back.cost_integral == res.cost_integral
    assert back.diagnostics == res.diagnostics


@pytest.mark.parametrize(
    ("change", "match"),
    [
        (lambda m, d: dict(m, t=np.array(["a"] * len(m["t"]))), "`t` has dtype"),
        (lambda m, d: dict(m, displacement=np.zeros(3)), r"`displacement` has shape \(3,\)"),
        (lambda m, d: dict(m, displacement=None), "`displacement` is missing"),
        (lambda m, d: dict(m, tip=m["tip"] * np.nan), "`tip` holds non-finite"),
        (lambda m, d: dict(m, t=m["t"][::-1].copy()), "`t` must start at 0"),
        (lambda m, d: dict(m, extra=np.zeros(2)), "unexpected member 'extra.npy'"),
        (lambda m, d: dict(m, t=np.array([1, None], dtype=object)), "pickled objects are refused"),
        (lambda m, d: _with_meta(m, dict(d, success="yes")), "`success` = 'yes'"),
        (lambda m, d: _with_meta(m, dict(d, stats=dict(d["stats"], steps=True))), "`stats`"),
        (lambda m, d: _with_meta(m, {k: v for k, v in d.items() if k != "stats"}), r"missing \['stats'\]"),
        (lambda m, d: _with_meta(m, dict(d, format=2)), "format 3"),
        (lambda m, d: _with_meta(m, dict(d, inputs=dict(d["inputs"], dt=-1.0))), "inputs.*`dt`"),
        (lambda m, d: _with_meta(m, dict(d, inputs=dict(d["inputs"], pipe=5))), "inputs"),
        (lambda m, d: _with_meta(m, dict(d, inputs=dict(d["inputs"], base_acceleration={"shape": [21]}))),
         "`inputs.base_acceleration` is missing"),
        (lambda m, d: dict(m, meta=np.frombuffer(b"[" * 200_000 + b"]" * 200_000, dtype=np.uint8)),
         "nested 200000 deep"),
        (lambda m, d: dict(m, meta=np.frombuffer(b"{not json", dtype=np.uint8)), "not valid JSON"),
    ],
)
def test_load_refuses_a_file_that_breaks_the_schema_naming_the_problem(saved, tmp_path, change, match):
    members = _members(saved[1])
    path = _write(tmp_path / "bad.npz", change(members, _meta(members)))
    with pytest.raises(ResultFileError, match=match) as err:
        pf.load(path)
    assert isinstance(err.value, ValueError) and str(path) in str(err.value)


@pytest.mark.parametrize("content", [b"", b"PK\x03\x04 truncated", pickle.dumps(np.arange(3.0))])
def test_load_refuses_damaged_and_foreign_files_with_one_error_type(tmp_path, saved, content):
    path = tmp_path / "x.npz"
    path.write_bytes(content)
    with pytest.raises(ResultFileError, match="not a pipeflow result file"):
        pf.load(path)
    trunc = tmp_path / "trunc.npz"
    trunc.write_bytes(saved[1].read_bytes()[:600])
    with pytest.raises(ResultFileError):
        pf.load(trunc)


def test_load_refuses_a_small_file_that_asks_for_a_huge_array_before_allocating(tmp_path):
    # a small crafted archive whose header claims 1e11 float64 (745 GiB)
    path = tmp_path / "bomb.npz"
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(header, {"descr": "<f8", "fortran_order": False, "shape": (10**11,)})
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("t.npy", header.getvalue() + b"\0" * 12_000)
    assert path.stat().st_size < 13_000
    with pytest.raises(ResultFileError, match="more than max_bytes"):
        pf.load(path)
    with pytest.raises(ResultFileError, match=r"the file has \d+ bytes, more than max_bytes = 100"):
        pf.load(path, max_bytes=100)


def _crafted_files(tmp_path, saved):
    """Small crafted archives that decompress to gigabytes or lie about their sizes, each
    with the words its refusal must contain."""
    from _archive import npy_header, write_crafted

    res, _ = saved
    small = _quiet_sim(PAPER, 22.0, 0.005, record=())  # t and cost_history only
    path = tmp_path / "small.npz"
    small.save(path)
    meta = _meta(_members(path))
    meta["inputs"]["duration"] = 1e5  # 10⁸ steps: t and cost_history 0.8 GB each (< max_bytes)
    n = 10**8 + 1
    text = json.dumps(meta).encode()
    meta_member = (npy_header((len(text),), "|u1") + text, 0)
    head = npy_header((n,))
    first = np.arange(2**16) * 1e-3  # the first chunk of t is right, the rest zeros
    files = {
        "zeros": ({"meta.npy": meta_member, "t.npy": (head, 8 * n), "cost_history.npy": (head, 8 * n)},
                  None, "`t` must start at 0 and increase"),
        "zeros after a right first chunk": (
            {"meta.npy": meta_member, "t.npy": (head + first.tobytes(), 8 * (n - first.size)),
             "cost_history.npy": (head, 8 * n)}, None, "`t` must start at 0 and increase"),
        # the zip directory says 3 GiB for a member of 800 kB: refused before decompression
        "declared larger": ({"meta.npy": meta_member, "t.npy": (npy_header((10**5,)), 8 * 10**5)},
                            {"t.npy": 3 * 2**30}, "declares 3221225472 bytes, but its header"),
        # ... or 100 bytes for what its header makes 0.8 GB (zipfile stops there: damaged)
        "declared smaller": ({"meta.npy": meta_member, "t.npy": (head, 8 * n)}, {"t.npy": 100},
                             "member 't.npy' is not a readable .npy array"),
    }
    out = {}
    for name, (members, declared, words) in files.items():
        out[name] = (str(write_crafted(tmp_path / f"{name}.npz", members, declared)), words)
    # 40 MB of honest zeros, loaded with max_bytes = 10 MB
    out["beyond max_bytes"] = (str(write_crafted(tmp_path / "big.npz", {"t.npy": (npy_header((5 * 10**6,)),
                                                                                   4 * 10**7)})),
                               "would decompress to more than max_bytes = 10000000")
    fifo = tmp_path / "fifo.npz"
    os.mkfifo(fifo)
    out["a FIFO"] = (str(fifo), "is not a regular file")
    return out


def test_load_refuses_crafted_compressed_files_quickly_in_a_capped_address_space(tmp_path, saved):
    files = _crafted_files(tmp_path, saved)
    for path, _ in files.values():
        assert os.stat(path).st_size < 3 * 2**20  # a few MB at most on disk
    # each load in a process whose address space is capped at 2 GiB: a regression that
    # decompresses it all fails there (MemoryError, a slow refusal) instead of filling the
    # machine; a FIFO would block the reading process until a writer came
    code = ("import json, resource, sys, time\n"
            "resource.setrlimit(resource.RLIMIT_AS, (2 << 30, 2 << 30))\n"
            "import pipeflow as pf\n"
            "out = {}\n"
            "for name, path in json.loads(sys.argv[1]).items():\n"
            "    t0 = time.monotonic()\n"
            "    try:\n"
            "        pf.load(path, **({'max_bytes': 10**7} if name == 'beyond max_bytes' else {}))\n"
            "        what = 'loaded'\n"
            "    except BaseException as e:\n"
            "        what = f'{type(e).__name__}: {e}'\n"
            "    out[name] = (what, time.monotonic() - t0)\n"
            "print(json.dumps(out))\n")
    arg = json.dumps({name: path for name, (path, _) in files.items()})
    run = subprocess.run([sys.executable, "-c", code, arg], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr[-2000:]
    outcome = json.loads(run.stdout.splitlines()[-1])
    for name, (_, words) in files.items():
        what, seconds = outcome[name]
        assert what.startswith("ResultFileError: ") and words in what, (name, what)
        assert seconds < 1.0, f"{name}: refused after {seconds:.2f} s"


# ======================================================================================
# R-save: metadata of the target
# ======================================================================================


def test_save_through_a_symlink_writes_its_target_and_keeps_the_mode(saved, tmp_path):
    res, _ = saved
    real = tmp_path / "data" / "run.npz"
    real.parent.mkdir()
    res.save(real)
    os.chmod(real, 0o600)
    link = tmp_path / "latest.npz"
    link.symlink_to(real)
    res.save(link)
    assert link.is_symlink() and os.readlink(link) == str(real)
    assert pf.load(real) == res
    assert (real.stat().st_mode & 0o777) == 0o600
    assert sorted(p.name for p in real.parent.iterdir()) == ["run.npz"]
    dangling = tmp_path / "new.npz"
    dangling.symlink_to(tmp_path / "data" / "created.npz")
    res.save(dangling)
    assert dangling.is_symlink() and (tmp_path / "data" / "created.npz").is_file()


def test_save_errors_name_the_target_not_the_temporary_file(saved, tmp_path, monkeypatch):
    res, _ = saved
    with pytest.raises(FileNotFoundError) as err:
        res.save(tmp_path / "missing" / "run.npz")
    assert err.value.filename == str(tmp_path / "missing" / "run.npz")
    with pytest.raises(IsADirectoryError) as err:
        res.save(tmp_path)
    assert err.value.filename == str(tmp_path)
    with pytest.raises(ValueError, match="`path` = ''"):
        res.save("")
    # a folder the process may not write (simulated: root may write anywhere)
    real_open = os.open

    def refuse_temporary(path, *args, **kw):
        if ".tmp-" in os.fspath(path):
            raise PermissionError(13, "Permission denied", os.fspath(path))
        return real_open(path, *args, **kw)

    monkeypatch.setattr(os, "open", refuse_temporary)
    target = tmp_path / "ro.npz"
    with pytest.raises(PermissionError) as err:
        res.save(target)
    assert err.value.filename == str(target) and ".tmp-" not in str(err.value)
    monkeypatch.undo()
    assert os.listdir(tmp_path) == [] or all(".tmp-" not in n for n in os.listdir(tmp_path))


def test_save_writes_only_regular_files_a_fifo_or_a_socket_is_never_replaced(saved, tmp_path, monkeypatch):
    import socket
    import stat

    from pipeflow._io import atomic_write_text, staged_folder

    res, _ = saved
    monkeypatch.chdir(tmp_path)  # a short socket path (at most 108 bytes)
    fifo = tmp_path / "fifo.npz"
    os.mkfifo(fifo)
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    sock.bind("sock.npz")
    link = tmp_path / "link.npz"
    link.symlink_to(fifo)
    try:
        for target, kind in ((fifo, "a FIFO"), (tmp_path / "sock.npz", "a socket"), (link, "a FIFO")):
            with pytest.raises(FileExistsError, match=f"is {kind}.*not a regular file") as err:
                res.save(target)
            assert err.value.filename == str(target)
            with pytest.raises(FileExistsError):
                atomic_write_text(target, "text")  # figures, reports: the same rule
        with pytest.raises(FileExistsError) as err:  # a report's files, checked before the block
            with staged_folder(tmp_path, ["fifo.npz"], prefix=".pipeflow-test-"):
                raise AssertionError("the block ran")
        assert err.value.filename == str(tmp_path / "fifo.npz")
        assert stat.S_ISFIFO(os.stat(fifo).st_mode) and stat.S_ISSOCK(os.stat(tmp_path / "sock.npz").st_mode)
        assert sorted(os.listdir(tmp_path)) == ["fifo.npz", "link.npz", "sock.npz"]  # no temporary left
    finally:
        sock.close()


# ======================================================================================
# R-staging: stale staging folders
# ======================================================================================

_PREFIX = ".pipeflow-reproduce-"


def _dead_pid():
    pid = 4_000_000  # above any pid_max (2²²)
    while True:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return pid
        except PermissionError:
            pass
        pid += 1


def test_staging_folders_of_dead_or_reused_pids_are_removed_by_the_next_run_live_ones_stay(tmp_path):
    from pipeflow._io import staged_folder

    dead = tmp_path / f"{_PREFIX}{_dead_pid()}-abc"  # a PID that does not exist
    reused = tmp_path / f"{_PREFIX}1-def"  # PID 1 is alive, but its lock is free: not ours
    for d in (dead, reused):
        d.mkdir()
        (d / "fig2.png").write_bytes(b"half")
    old = time.time() - 60
    os.utime(reused, (old, old))
    unrelated = tmp_path / ".pipeflow-reproducer-1-x"
    unrelated.mkdir()
    with staged_folder(tmp_path, ["fig2.png"], prefix=_PREFIX) as live:
        assert not dead.exists() and not reused.exists() and unrelated.exists()
        with staged_folder(tmp_path, ["fig2.png"], prefix=_PREFIX) as other:  # this process's live one stays
            assert live.staging.exists() and other.staging != live.staging
    assert sorted(p.name for p in tmp_path.iterdir()) == [unrelated.name]


def test_staging_a_folder_left_by_a_killed_run_is_removed_by_the_next_run(tmp_path):
    from pipeflow._io import staged_folder

    code = ("import sys, time\nfrom pipeflow._io import staged_folder\n"
            f"with staged_folder(sys.argv[1], ['report.md'], prefix={_PREFIX!r}) as f:\n"
            "    f.path('report.md').write_text('half')\n"
            "    print(f.staging, flush=True)\n"
            "    time.sleep(60)\n")
    p = subprocess.Popen([sys.executable, "-c", code, str(tmp_path)], stdout=subprocess.PIPE, text=True)
    try:
        staging = p.stdout.readline().strip()
        assert os.path.isdir(staging)
        with staged_folder(tmp_path, ["report.md"], prefix=_PREFIX):
            assert os.path.isdir(staging)  # its process is alive and holds it
        p.kill()  # SIGKILL: no finally runs
        p.wait()
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
        p.stdout.close()
    assert os.path.isdir(staging)
    with staged_folder(tmp_path, ["report.md"], prefix=_PREFIX):
        assert not os.path.exists(staging)
    assert list(tmp_path.iterdir()) == []


# ======================================================================================
# R-reproduce: output folder
# ======================================================================================


def _reproduce_cmd(out, only="fig2"):
    cmd = [sys.executable, "-m", "pipeflow.cli", "reproduce", "--out", str(out), "--no-progress"]
    return cmd if only is None else [*cmd, "--only", only]


@pytest.mark.slow
def test_reproduce_interrupted_leaves_the_previous_report_untouched_and_no_temporaries(tmp_path):
    out = tmp_path / "paper"
    assert subprocess.run(_reproduce_cmd(out), capture_output=True).returncode == 0
    before = {p.name: p.stat().st_mtime_ns for p in out.iterdir()}
    assert set(before) == {"fig2.png", "report.md", "report.html"}
    # a staging folder that a SIGKILLed run left behind (its pid no longer exists)
    stale = out / ".pipeflow-reproduce-999999999-abc"
    stale.mkdir()
    (stale / "fig2.png").write_bytes(b"")
    for sig in (signal.SIGTERM, signal.SIGINT):
        # every figure and the bifurcation diagram: minutes of work, interrupted early
        p = subprocess.Popen(_reproduce_cmd(out, None), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                             preexec_fn=_default_sigint)
        try:
            deadline = time.monotonic() + 30
            while not any(f.name.startswith(".pipeflow-reproduce-") and f != stale for f in out.iterdir()):
                assert p.poll() is None and time.monotonic() < deadline, "reproduce did not start"
                time.sleep(0.05)
            time.sleep(0.5)  # the sweep is running
            p.send_signal(sig)
            _, err = p.communicate(timeout=30)
        finally:
            if p.poll() is None:
                p.kill()
                p.communicate()
        assert p.returncode in (130, 143, -signal.SIGINT, -signal.SIGTERM), (sig, p.returncode, err[-500:])
        assert {f.name: f.stat().st_mtime_ns for f in out.iterdir()} == before, sig
    assert not stale.exists()


@pytest.fixture
def _ctrl_c_raises_keyboard_interrupt():
    """SIGINT at Python's default handler (KeyboardInterrupt) for the test, whatever this
    process inherited (a run started in the background ignores SIGINT)."""
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, old)


def _lose_ctrl_c_in_matplotlib():
    """A real Ctrl-C handled where matplotlib loses it: in the Python ``__array__`` of a Bbox
    that pybind11 converts for ``_path.affine_transform`` (what fig4's colorbar calls,
    through ``colorbar.make_axes`` and ``Transform.transform_affine``); the conversion fails
    and pybind11 raises its own TypeError instead (or, were it fixed, the KeyboardInterrupt)."""
    from matplotlib._path import affine_transform
    from matplotlib.transforms import Affine2D, Bbox

    class Interrupting(Bbox):
        def __array__(self, *args, **kw):
            signal.raise_signal(signal.SIGINT)  # the handler raises KeyboardInterrupt here
            return super().__array__(*args, **kw)

    affine_transform(Interrupting([[0.0, 0.0], [1.0, 1.0]]), Affine2D().get_matrix())


def _convert_ctrl_c():
    """Native code that turns the KeyboardInterrupt of a callback into its own error."""
    try:
        signal.raise_signal(signal.SIGINT)
    except KeyboardInterrupt:
        raise TypeError("incompatible function arguments") from None


def _swallow_ctrl_c():
    """Native code that clears the KeyboardInterrupt of a callback and goes on."""
    with contextlib.suppress(KeyboardInterrupt):
        signal.raise_signal(signal.SIGINT)


@pytest.mark.parametrize("lose", [_lose_ctrl_c_in_matplotlib, _convert_ctrl_c, _swallow_ctrl_c],
                         ids=["matplotlib-pybind11", "converted", "swallowed"])
def test_reproduce_stops_on_a_ctrl_c_that_the_code_it_interrupted_lost_and_keeps_the_old_report(
        tmp_path, monkeypatch, _ctrl_c_raises_keyboard_interrupt, lose):
    """R-reproduce: a Ctrl-C whose KeyboardInterrupt is raised inside a callback of native code
    that turns it into its own error (or drops it) while a figure is built still stops the run
    with KeyboardInterrupt; the previous report stays as it was and no staging folder is left.
    (Before: the figure was listed as failed, the run went on and replaced the report.)"""
    from pipeflow import paper
    from pipeflow.paper.reproduce import reproduce

    out = tmp_path / "paper"
    reproduce(out, only="fig2", progress=False)
    before = {p.name: p.stat().st_mtime_ns for p in out.iterdir()}
    assert set(before) == {"fig2.png", "report.md", "report.html"}
    built = paper.figure_result

    def figure_result(name, runs, **kw):
        lose()
        return built(name, runs, **kw)

    monkeypatch.setattr(paper, "figure_result", figure_result)
    with pytest.raises(KeyboardInterrupt):
        reproduce(out, only="fig2", progress=False)
    assert {p.name: p.stat().st_mtime_ns for p in out.iterdir()} == before


def test_reproduce_command_exits_130_on_a_ctrl_c_that_became_another_error(tmp_path, monkeypatch, capsys,
                                                                         _ctrl_c_raises_keyboard_interrupt):
    """R-reproduce: a Ctrl-C that native code turned into a ValueError while a figure was saved
    (matplotlib's Agg converter: "Invalid affine transformation matrix") is status 130,
    "interrupted", not status 2 naming that error; the previous report stays."""
    from pipeflow.cli import main
    from pipeflow.paper import reproduce as reproduce_module

    out = tmp_path / "paper"
    assert main(["reproduce", "--only", "fig2", "--no-progress", "--out", str(out)]) == 0
    before = {p.name: p.stat().st_mtime_ns for p in out.iterdir()}

    def save(fig, target, fmt):
        try:
            signal.raise_signal(signal.SIGINT)
        except KeyboardInterrupt:
            raise ValueError("Invalid affine transformation matrix") from None

    monkeypatch.setattr(reproduce_module, "_save", save)
    capsys.readouterr()
    assert main(["reproduce", "--only", "fig2", "--no-progress", "--out", str(out)]) == 130
    assert "interrupted" in capsys.readouterr().err
    assert {p.name: p.stat().st_mtime_ns for p in out.iterdir()} == before


def test_reproduce_checks_its_folder_before_computing(tmp_path, monkeypatch):
    import tempfile as tempfile_module

    from pipeflow.paper.reproduce import reproduce

    # a read-only folder (simulated: root may write anywhere) fails at once, naming it
    def refuse(*args, **kw):
        raise PermissionError(13, "Permission denied", os.path.join(kw.get("dir", ""), ".x"))

    monkeypatch.setattr(tempfile_module, "mkdtemp", refuse)
    t0 = time.monotonic()
    with pytest.raises(PermissionError) as err:
        reproduce(tmp_path / "ro", only="fig2", progress=False)
    assert err.value.filename == str(tmp_path / "ro") and time.monotonic() - t0 < 1.0
    monkeypatch.undo()

    (tmp_path / "fig2.png").mkdir()  # a file it would replace is a folder
    t0 = time.monotonic()
    with pytest.raises(IsADirectoryError):
        reproduce(tmp_path, only="fig2", progress=False)
    with pytest.raises(NotADirectoryError):
        reproduce(_a_file(tmp_path), only="fig2", progress=False)
    with pytest.raises(ValueError, match="`out_dir` = ''"):
        reproduce("", only="fig2", progress=False)
    assert time.monotonic() - t0 < 1.0  # refused before any simulation
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


def test_reproduce_and_simulate_refuse_an_empty_out_and_name_the_file_that_failed(tmp_path, monkeypatch, capsys):
    from pipeflow.cli import main

    monkeypatch.chdir(tmp_path)
    for argv in (["simulate", "--duration", "0.01", "--out", ""], ["reproduce", "--only", "fig2", "--out", ""]):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert "`--out` = ''" in err and "PosixPath" not in err
    assert list(tmp_path.iterdir()) == []  # nothing written into the current folder
    (tmp_path / "paper" / "fig2.png").mkdir(parents=True)
    assert main(["reproduce", "--only", "fig2", "--no-progress", "--out", "paper"]) == 2
    assert "fig2.png" in capsys.readouterr().err


def _a_file(tmp_path):
    f = tmp_path / "plain.txt"
    f.write_text("x")
    return f
