"""Robustness: huge requests, Ctrl-C, derived quantities, argument types, damaged and
crafted files and atomic output (the property-based fuzz of the public API is in
test_fuzz.py).

Requirements checked (each test names its own):

- R-memory: a request whose record would not fit is refused before anything is
  allocated, naming the argument and the bytes; no input reaches a Rust panic or abort.
- R-interrupt: Ctrl-C stops a Rust-only call promptly with KeyboardInterrupt (never a
  PanicException), the first call of a fresh process included.
- R-derived: a pipe whose section or element values overflow or underflow (A, I, EI,
  EA, μ, EI/l³ …) is refused with a ValueError naming the input; a thin wall is exact.
- R-types: numpy integers and floats are accepted as Python ones; bools and complex
  numbers are refused for numbers, naming the argument.
- R-counts: the linear analyses return the same number of values at every flow speed,
  and refuse sizes they cannot deliver; the spectrum bounds its FFT.
- R-load: :func:`pipeflow.load` checks a file against the schema (members, dtypes,
  shapes, metadata types, JSON depth, sizes before allocation) and raises one
  ResultFileError (a ValueError) naming the problem; pickles stay refused.
- R-save: saving follows symbolic links, keeps the file's permissions, and names the
  target, never the hidden temporary file, in errors.
- R-reproduce: ``reproduce`` checks its folder before computing, leaves no temporary
  file and no new figure beside an old report when interrupted (SIGINT, SIGTERM), and
  writes the report last.
"""

from __future__ import annotations

import io
import math
import os
import pickle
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
    "closed loop": "pf.closed_loop(pf.Pipe.lin_tsai_1997(n_elements=150), 22.0, control=pf.Control([0.5]))",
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
