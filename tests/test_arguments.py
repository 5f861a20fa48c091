"""Arguments: every text, number, bool and array option goes through one conversion layer
that names the argument.

Requirements
------------
R-arg-names
    A text option of the wrong type, a number that is a bool, a complex, a string or an
    array, and a count that is not an integer raise ``pipeflow.InvalidParameterError`` (a
    ``ValueError``) naming the argument and its value; a choice lists the names that the
    core declares (``_core.FORMULATIONS``, …).
R-arg-numpy
    NumPy scalars and 0-d arrays are accepted wherever a number is, giving the same
    result as the Python number.
R-arg-gain
    A gain has one row per actuator and at least one column (refused at construction
    otherwise), and a pickle round trip keeps its shape.
R-arg-law
    A Python control law whose return value is NaN, of the wrong length or None raises an
    error naming the law and its return value (not an argument the user never passed).
R-arg-threads
    Two threads calling ``run()`` on one Stepper both complete (one waits for the other):
    no "Already borrowed", no lost steps.
R-arg-memory
    ``Stepper.run(n)`` checks the record of its ``n`` samples against
    ``max_record_bytes`` before allocating (an ``InvalidParameterError`` naming
    ``n_steps`` and the bound), and a run that is allowed stops within 2 s of Ctrl-C.
    These run in a subprocess under an address-space limit, so that a regression fails a
    test instead of filling the machine.
"""

from __future__ import annotations

import pickle
import signal
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pipeflow as pf
import pipeflow._core as _core
import pytest

PAPER = pf.Pipe.lin_tsai_1997()


def _sim(**kw):
    return pf.Simulation(PAPER, 22.0, 0.01, **kw)


# ======================================================================================
# R-arg-names
# ======================================================================================

#: (call, argument name, the names it chooses among or None)
_TEXT_OPTIONS = {
    "Pipe inertia float": (lambda: pf.Pipe.lin_tsai_1997(inertia=1.0), "inertia", _core.INERTIAS),
    "Pipe orientation None": (lambda: pf.Pipe.lin_tsai_1997(orientation=None), "orientation", _core.ORIENTATIONS),
    "Control weighting int": (lambda: pf.Control(weighting=1), "weighting", _core.WEIGHTINGS),
    "Control sensors int": (lambda: pf.Control(law="gain", gain=[[1.0]], sensors=[1]), "sensors", None),
    "Simulation corrector float": (lambda: _sim(scheme="custom", corrector=1.0), "corrector", _core.CORRECTORS),
    "Simulation formulation complex": (lambda: _sim(scheme="custom", formulation=1j), "formulation",
                                       _core.FORMULATIONS),
    "Simulation integrator list": (lambda: _sim(scheme="custom", integrator=["newmark"]), "integrator",
                                   _core.INTEGRATORS),
    "Simulation scheme int": (lambda: _sim(scheme=1), "scheme", None),
    "Simulation scheme array": (lambda: _sim(scheme=np.array(["paper", "accurate"])), "scheme", None),
    "global_matrices formulation complex": (lambda: pf.global_matrices(PAPER, 0.0, formulation=1j), "formulation",
                                            _core.FORMULATIONS),
    "state_space outputs int": (lambda: pf.state_space(PAPER, 0.0, [0.5], outputs=[3]), "outputs", None),
}


@pytest.mark.parametrize("case", list(_TEXT_OPTIONS))
def test_arg_names_a_text_option_of_the_wrong_type_is_refused_naming_it_and_its_choices(case):
    make, name, choices = _TEXT_OPTIONS[case]
    with pytest.raises(pf.InvalidParameterError, match=f"`{name}`") as err:
        make()
    assert isinstance(err.value, ValueError)
    for choice in choices or ():
        assert choice in str(err.value)


_STEPPER = pf.Simulation(PAPER, 22.0, 1.0, record=["tip"])

#: (call, argument name)
_NUMBERS = {
    "step base_acceleration str": (lambda: _STEPPER.stepper().step("abc"), "base_acceleration"),
    "step base_acceleration 1-element array": (lambda: _STEPPER.stepper().step(np.array([1.0])),
                                               "base_acceleration"),
    "step base_acceleration bool": (lambda: _STEPPER.stepper().step(True), "base_acceleration"),
    "step base_acceleration complex": (lambda: _STEPPER.stepper().step(1j), "base_acceleration"),
    "run n_steps bool": (lambda: _STEPPER.stepper().run(True), "n_steps"),
    "run n_steps float": (lambda: _STEPPER.stepper().run(2.5), "n_steps"),
    "run n_steps str": (lambda: _STEPPER.stepper().run("3"), "n_steps"),
    "run n_steps negative": (lambda: _STEPPER.stepper().run(-1), "n_steps"),
    "run n_steps array": (lambda: _STEPPER.stepper().run(np.array([3])), "n_steps"),
    "grid flow_speeds complex": (lambda: pf.grid(PAPER, [1j], [0.5], [1.0], duration=0.01), "flow_speeds"),
    "grid actuators str": (lambda: pf.grid(PAPER, [22.0], ["a"], [1.0], duration=0.01), "actuators"),
    "grid q_over_w bool": (lambda: pf.grid(PAPER, [22.0], [0.5], [True], duration=0.01), "q_over_w"),
    "critical_flow_speed resolution bool": (lambda: pf.critical_flow_speed(PAPER, resolution=True), "resolution"),
    "critical_flow_speed v_max bool": (lambda: pf.critical_flow_speed(PAPER, v_max=np.bool_(True)), "v_max"),
    "flutter v_max array": (lambda: pf.flutter(PAPER, v_max=np.array([30.0])), "v_max"),
    "stability_boundaries n_scan bool": (lambda: pf.stability_boundaries(PAPER, n_scan=True), "n_scan"),
    "dimensionless beta bool": (lambda: pf.dimensionless_critical_speed(True), "beta"),
    "dimensionless n_elements float": (lambda: pf.dimensionless_critical_speed(0.2, n_elements=20.0), "n_elements"),
    "eigenvalues flow_speed bool": (lambda: pf.eigenvalues(PAPER, True), "flow_speed"),
    "eigenvalues flow_speed array": (lambda: pf.eigenvalues(PAPER, np.array([1.0, 2.0])), "flow_speed"),
    "Pipe.dimensionless beta str": (lambda: pf.Pipe.dimensionless("0.2"), "beta"),
    "Pipe length 1-element array": (lambda: pf.Pipe.lin_tsai_1997(length=np.array([0.7])), "length"),
    "Control w 0-d bool array": (lambda: pf.Control(w=np.array(True)), "w"),
    "simulate progress int": (lambda: pf.simulate(PAPER, 22.0, 0.01, progress=1), "progress"),
    "global_matrices displacement complex": (lambda: pf.global_matrices(PAPER, 0.0, displacement=[1j]),
                                             "displacement"),
}


@pytest.mark.parametrize("case", list(_NUMBERS))
def test_arg_names_a_number_that_is_a_bool_complex_string_or_array_is_refused_naming_it(case):
    make, name = _NUMBERS[case]
    with pytest.raises(pf.InvalidParameterError, match=f"`{name}` = "):
        make()


# ======================================================================================
# R-arg-numpy
# ======================================================================================


@pytest.mark.parametrize("wrap", [np.float64, np.float32, np.array, np.int64], ids=["f8", "f4", "0-d", "i8"])
def test_arg_numpy_scalars_and_zero_d_arrays_are_numbers(wrap):
    v = 2.0 if wrap is not np.int64 else 2
    assert np.array_equal(pf.eigenvalues(PAPER, wrap(v)), pf.eigenvalues(PAPER, float(v)))
    a, b = _STEPPER.stepper(), _STEPPER.stepper()
    a.step(wrap(v))
    b.step(float(v))
    assert np.array_equal(a.displacement, b.displacement)
    assert pf.Pipe.lin_tsai_1997(length=wrap(v)) == pf.Pipe.lin_tsai_1997(length=float(v))
    n = a.run(np.array(3) if wrap is np.array else np.int64(3))["t"].shape
    assert n == (3,)


# ======================================================================================
# R-arg-gain
# ======================================================================================


@pytest.mark.parametrize(("actuators", "shape"), [([0.8], (0, 64)), ([0.8], (1, 0)), ([0.8], (2, 1)),
                                                  ([0.5, 1.0], (1, 1))])
def test_arg_gain_rows_must_equal_the_actuators(actuators, shape):
    with pytest.raises(pf.InvalidParameterError, match="`gain`"):
        pf.Control(actuators, law="gain", gain=np.zeros(shape))


@pytest.mark.parametrize(("actuators", "shape"), [([0.5], (1, 3)), ([0.5, 1.0], (2, 1)), ([1.0], (1, 1))])
def test_arg_gain_a_pickle_round_trip_keeps_its_shape(actuators, shape):
    c = pf.Control(actuators, law="gain", gain=np.arange(np.prod(shape), dtype=float).reshape(shape),
                   sensors=["tip_w"] * shape[1] if shape[1] > 1 else ["tip_w"])
    back = pickle.loads(pickle.dumps(c))
    assert back.gain.shape == shape and back == c


# ======================================================================================
# R-arg-law
# ======================================================================================

_BAD_RETURNS = {"nan": lambda t, y: [float("nan")], "wrong length": lambda t, y: [1.0, 2.0],
                "None": lambda t, y: None, "string": lambda t, y: "0.1"}


@pytest.mark.parametrize("bad", list(_BAD_RETURNS))
def test_arg_law_a_bad_return_value_names_the_law(bad):
    control = pf.Control([0.5], law=_BAD_RETURNS[bad], weighting="nodal")
    sim = pf.Simulation(PAPER, 22.0, 0.01, control=control)
    with pytest.raises(pf.InvalidParameterError, match="`law`.*return value") as err:
        sim.run(progress=False)
    assert "`moment`" not in str(err.value)
    for call in (lambda s: s.step(), lambda s: s.run(2)):
        with pytest.raises(pf.InvalidParameterError, match="`law`.*return value") as err:
            call(sim.stepper())
        assert "`moment`" not in str(err.value)


# ======================================================================================
# R-arg-threads
# ======================================================================================


def test_arg_threads_two_runs_on_one_stepper_both_complete():
    s = pf.Simulation(PAPER, 22.0, 1.0, record=["tip"]).stepper()
    ref = pf.Simulation(PAPER, 22.0, 1.0, record=["tip"]).stepper()
    ref.run(2 * 3000)
    outcomes: list[object] = []

    def work():
        try:
            outcomes.append(s.run(3000)["t"].shape)
        except Exception as e:  # noqa: BLE001 - the failure is the outcome
            outcomes.append(e)

    threads = [threading.Thread(target=work) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=60)
    assert outcomes == [(3000,), (3000,)]
    assert s.stats.steps == 6000 and np.array_equal(s.displacement, ref.displacement)


# ======================================================================================
# R-arg-memory (subprocesses under an address-space limit)
# ======================================================================================

_LIMIT = 2 * 2**30  # address space of the child [bytes]

_PRELUDE = textwrap.dedent(f"""
    import resource, signal, sys
    resource.setrlimit(resource.RLIMIT_AS, ({_LIMIT}, {_LIMIT}))
    signal.signal(signal.SIGINT, signal.default_int_handler)
    import pipeflow as pf
    p = pf.Pipe.lin_tsai_1997()
""")


def _child(code: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-c", _PRELUDE + textwrap.dedent(code)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


@pytest.mark.parametrize(("options", "n"), [("record=['tip']", "4 * 10**9"), ("", "10**9")],
                         ids=["tip", "default record"])
def test_arg_memory_a_run_too_large_for_max_record_bytes_is_refused_before_allocating(options, n):
    p = _child(f"""
        s = pf.Simulation(p, 22.0, 1.0, {options}).stepper()
        try:
            s.run({n})
        except pf.InvalidParameterError as e:
            print(type(e).__name__, e)
    """)
    t0 = time.monotonic()
    out, err = p.communicate(timeout=60)
    assert p.returncode == 0, err[-2000:]
    assert out.startswith("InvalidParameterError `n_steps`") and "max_record_bytes" in out, out
    assert time.monotonic() - t0 < 20


def test_arg_memory_a_record_the_system_cannot_provide_is_a_memory_error():
    # allowed by a raised max_record_bytes, beyond the child's address space: refused by
    # the fallible reservation, not an abort of the interpreter
    p = _child("""
        s = pf.Simulation(p, 22.0, 1.0, record=['tip'], max_record_bytes=2**50).stepper()
        try:
            s.run(10**9)
        except MemoryError as e:
            print("MemoryError", e)
    """)
    out, err = p.communicate(timeout=60)
    assert p.returncode == 0, err[-2000:]
    assert out.startswith("MemoryError"), out


def test_arg_memory_ctrl_c_stops_a_long_stepper_run_within_two_seconds():
    # 10⁷ steps take tens of seconds (a few µs each) and their record, 400 MB, fits in the limit
    p = _child("""
        s = pf.Simulation(p, 22.0, 1.0, record=['tip']).stepper()
        print('ready', flush=True)
        s.run(10**7)
        print('finished', flush=True)
    """)
    try:
        assert p.stdout.readline().strip() == "ready"
        time.sleep(0.5)
        t0 = time.monotonic()
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=30)
        elapsed = time.monotonic() - t0
    finally:
        if p.poll() is None:
            p.kill()
            p.communicate()
    assert "finished" not in out
    assert "KeyboardInterrupt" in err and "PanicException" not in err, err[-2000:]
    assert elapsed < 2.0, f"exited {elapsed:.2f} s after SIGINT"
