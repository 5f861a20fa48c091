"""Robustness: huge requests, Ctrl-C, derived quantities, argument types, damaged and
crafted files, atomic output, and a property-based fuzz of the public API.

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
- R-fuzz: generated inputs to Pipe, Control, simulate, Stepper, static_deflection, the
  linear analyses, closed_loop, sweep, random_base_acceleration, spectrum and load (of
  mutated files) end in a result that passes shape and finiteness checks or in a
  documented exception that names its argument. The calls run in a long-lived worker
  process under a memory limit, restarted when it dies, so that an abort or a hang
  fails the test instead of killing pytest.
"""

from __future__ import annotations

import collections
import io
import json
import math
import os
import pickle
import select
import signal
import struct
import subprocess
import sys
import tempfile
import time
import warnings
import zipfile

import numpy as np
import pipeflow as pf
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pipeflow.results import ResultFileError

with warnings.catch_warnings():
    # hypothesis loads this when it reports a failing example; its imports (libcst,
    # mypy_extensions, where installed) warn, which `filterwarnings = error` would turn
    # into an internal error of pytest instead of the failure report
    warnings.simplefilter("ignore", DeprecationWarning)
    try:
        import hypothesis.extra._patching  # noqa: F401
    except ImportError:
        pass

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
    # each runs for several seconds in Rust if not interrupted
    "simulate without progress": "pf.simulate(pf.Pipe.lin_tsai_1997(n_elements=400), 22.0, 30.0, "
                                 "progress=False, record=['tip'], scheme='paper')",
    "sweep": "pf.sweep([dict(flow_speed=22.0, duration=30.0, record=['tip'], scheme='paper')] * 2, "
             "pipe=pf.Pipe.lin_tsai_1997(n_elements=400))",
    # the first array-making call of a fresh process: the NumPy C API must already be
    # loaded, or the pending Ctrl-C surfaces as a PanicException while it loads
    "first eigen-analysis": "pf.eigenvalues(pf.Pipe.lin_tsai_1997(n_elements=300), 1.0)",
    # a stability search stops at its next eigen-solve
    "stability search": "pf.stability_boundaries(pf.Pipe.lin_tsai_1997(n_elements=150), v_max=100.0)",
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


@pytest.mark.parametrize("name", list(_INTERRUPT_CALLS))
def test_interrupt_ctrl_c_stops_a_rust_only_call_within_two_seconds(name):
    rc, err, elapsed = _interrupt(_INTERRUPT_CALLS[name], delay=0.3)
    assert "PanicException" not in err, err[-2000:]
    assert "KeyboardInterrupt" in err, err[-2000:]
    assert rc != 0
    if name != "first eigen-analysis":  # a dense eigen-solve is one uninterruptible LAPACK-like call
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


def _members(path):
    with np.load(path) as z:
        return {k: z[k] for k in z.files}


def _write(path, members):
    np.savez(path, **{k: v for k, v in members.items() if v is not None})
    return path


def _meta(members):
    return json.loads(bytes(members["meta"]).decode())


def _with_meta(members, meta):
    return dict(members, meta=np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8))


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

    from pipeflow.report import reproduce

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


# ======================================================================================
# R-fuzz: the worker
# ======================================================================================

_WORKER_MEMORY = 3 * 2**30  # address-space limit of the worker [bytes]
_CALL_TIMEOUT = 30.0  # a call that takes longer is a hang

_WORKER_SOURCE = r'''
import os, sys, pickle, struct, warnings, traceback, tempfile
out = os.fdopen(os.dup(1), "wb")
os.dup2(2, 1)  # stray prints go to stderr, never into the protocol
warnings.simplefilter("ignore")
import numpy as np
import pipeflow as pf
from pipeflow.results import ResultFileError

def finite(a):
    return a is None or bool(np.all(np.isfinite(np.asarray(a))))

def check_result(res, sim):
    n = res.t.shape[0]
    problems = []
    if res.success and n != sim.n_samples:
        problems.append(f"{n} samples, expected {sim.n_samples}")
    n_nodes = sim.pipe.n_nodes
    r = 0 if sim.control is None else len(sim.control.actuators)
    shapes = dict(displacement=(n, n_nodes, 3), velocity=(n, n_nodes, 3), acceleration=(n, n_nodes, 3),
                  bending_moment=(n, n_nodes), control_input=(n, r), tip=(n, 3), cost_history=(n,))
    for k, shape in shapes.items():
        a = getattr(res, k)
        if k in sim.record or k == "cost_history":
            if a is None or a.shape != shape:
                problems.append(f"{k} shape {None if a is None else a.shape}, expected {shape}")
            elif not finite(a):
                problems.append(f"{k} has non-finite values")
        elif a is not None:
            problems.append(f"{k} recorded but not asked for")
    if not finite(res.t) or not np.isfinite(res.cost):
        problems.append("t or cost non-finite")
    return problems

def build(kw):
    kw = dict(kw)
    base = kw.get("base_acceleration")
    if isinstance(base, str):  # a record of the right length ("ok"), or a wrong one
        try:
            n = round(float(kw["duration"]) / float(kw.get("dt", 1e-3)))
        except (TypeError, ValueError, OverflowError, ZeroDivisionError):
            n = 2
        n = n if 0 < n < 10**6 else 2
        kw["base_acceleration"] = dict(ok=np.full(n + 1, 0.3), short=np.zeros(n), nan=np.full(n + 1, np.nan),
                                       complex=np.ones(n + 1) * 1j)[base]
    if "pipe" in kw:
        kw["pipe"] = pf.Pipe.lin_tsai_1997(**kw["pipe"])
    if kw.get("control") is not None:
        kw["control"] = pf.Control(**kw["control"])
    return kw

def probe_pipe(kw):
    p = pf.Pipe.lin_tsai_1997(**kw)
    q = [p.area, p.second_moment, p.bending_stiffness, p.axial_stiffness, p.pipe_mass_per_length]
    bad = [x for x in q if not (np.isfinite(x) and x > 0)]
    bad += [] if np.isfinite(p.fluid_mass_per_length) and 0 <= p.mass_ratio <= 1 else ["mu_f/mass ratio"]
    return [f"derived values not finite and positive: {bad}"] if bad else []

def probe_control(kw):
    c = pf.Control(**kw)
    ok = np.isfinite(c.q_star) and c.w > 0 and len(c.actuators) >= 1
    return [] if ok else [f"control accepted with Q* = {c.q_star}"]

def probe_simulate(kw):
    kw = build(kw)
    sim = pf.Simulation(**kw)
    try:
        res = sim.run(progress=False)
    except pf.DivergenceError as e:
        res = getattr(e, "result", None)
        return [] if res is None else check_result(res, sim)
    return check_result(res, sim)

def probe_stepper(kw):
    n = kw.pop("n")
    kw = build(kw)
    s = pf.Stepper(pf.Simulation(**kw))
    for _ in range(n):
        s.step()
    ok = finite(s.displacement) and finite(s.velocity) and s.displacement.shape == (kw["pipe"].n_nodes, 3)
    return [] if ok else ["stepper state non-finite or of the wrong shape"]

def probe_static(kw):
    pipe = pf.Pipe.lin_tsai_1997(**kw["pipe"])
    d = pf.static_deflection(pipe, kw["tip_force"])
    ok = np.asarray(d).size in (pipe.n_nodes * 3, pipe.n_elements * 3) and finite(d)
    return [] if ok else ["static shape non-finite or of the wrong size"]

def probe_linear(kw):
    pipe = pf.Pipe.lin_tsai_1997(**kw["pipe"])
    what, v = kw["what"], kw.get("flow_speed")
    n = 3 * pipe.n_elements
    if what == "eigenvalues":
        lam = pf.eigenvalues(pipe, v)
        return [] if lam.shape == (n,) and finite(lam) else [f"eigenvalues shape {lam.shape}"]
    if what == "modes":
        m = pf.modes(pipe, v)
        ok = m.eigenvalues.shape == (n,) and m.shapes.shape == (n, pipe.n_nodes, 3) and finite(m.shapes)
        return [] if ok else ["modes of the wrong shape or non-finite"]
    if what == "global_matrices":
        mats = pf.global_matrices(pipe, v)
        return [] if all(m.shape == (n, n) and finite(m) for m in mats) else ["matrices"]
    if what == "flutter":
        f = pf.flutter(pipe, v_max=kw["v_max"])
        ok = np.isfinite(f.flow_speed) and 0 < f.flow_speed <= kw["v_max"] * (1 + 1e-9) and np.isfinite(f.frequency)
        return [] if ok else [f"flutter {f}"]
    if what == "loci":
        loci = pf.eigenvalue_loci(pipe, kw["flow_speeds"], n_modes=kw["n_modes"])
        ok = loci.eigenvalues.shape == (len(kw["flow_speeds"]), kw["n_modes"]) and finite(loci.eigenvalues)
        return [] if ok else ["loci"]
    if what == "closed_loop":
        control = None if kw["control"] is None else pf.Control(**kw["control"])
        cl = pf.closed_loop(pipe, v, control=control, dt=kw["dt"])
        ok = np.isfinite(cl.spectral_radius) and finite(cl.multipliers)
        return [] if ok else [f"closed loop radius {cl.spectral_radius}"]
    raise AssertionError(what)

def probe_sweep(kw):
    pipe = pf.Pipe.lin_tsai_1997(**kw["pipe"])
    cases = [build(c) if isinstance(c, dict) else c for c in kw["cases"]]
    out = pf.sweep(cases, pipe=pipe)
    problems = [] if len(out) == len(cases) else ["wrong number of results"]
    for case, r in zip(cases, out):
        if isinstance(r, pf.FailedCase):
            if not r.message:
                problems.append("a FailedCase without a message")
        else:
            problems += check_result(r, r.inputs)
    return problems

def probe_base(kw):
    a = pf.random_base_acceleration(kw["duration"], kw["dt"], std=kw["std"], seed=kw["seed"])
    n = pf.Simulation(pf.Pipe.lin_tsai_1997(), 0.0, kw["duration"], dt=kw["dt"]).n_steps
    return [] if a.shape == (n + 1,) and finite(a) else [f"record shape {a.shape}"]

class Rec:
    pass

def probe_spectrum(kw):
    r = Rec()
    r.t = np.arange(kw["n"]) * kw["dt"]
    r.tip_displacement = np.sin(2 * np.pi * kw["f"] * r.t) * kw["amp"]
    s = pf.spectrum(r, nperseg=kw["nperseg"], nfft=kw["nfft"])
    ok = s.frequency.shape == s.psd.shape == (s.nfft // 2 + 1,) and finite(s.psd) and s.nperseg <= kw["n"]
    return [] if ok else ["spectrum shapes"]

def probe_load(kw):
    with tempfile.NamedTemporaryFile(suffix=".npz", delete=False) as fh:
        fh.write(kw["data"])
    try:
        res = pf.load(fh.name)
    finally:
        os.unlink(fh.name)
    return check_result(res, res.inputs)

PROBES = {k[6:]: v for k, v in globals().items() if k.startswith("probe_")}

def send(obj):
    data = pickle.dumps(obj)
    out.write(struct.pack("<Q", len(data)) + data)
    out.flush()

send("ready")
while True:
    head = sys.stdin.buffer.read(8)
    if len(head) < 8:
        break
    name, kw = pickle.loads(sys.stdin.buffer.read(struct.unpack("<Q", head)[0]))
    try:
        problems = PROBES[name](kw)
        send(("ok", problems))
    except BaseException as e:
        if isinstance(e, KeyboardInterrupt):
            raise
        send(("error", type(e).__module__ + "." + type(e).__qualname__, [c.__name__ for c in type(e).__mro__],
              str(e)[:2000]))
'''


class WorkerDied(Exception):
    pass


class _Worker:
    """A long-lived subprocess running probes under an address-space limit."""

    def __init__(self):
        self.proc = None
        self.stderr = None
        self.restarts = -1

    def start(self):
        import resource

        def limit():
            resource.setrlimit(resource.RLIMIT_AS, (_WORKER_MEMORY, _WORKER_MEMORY))

        self.stderr = tempfile.TemporaryFile()
        env = dict(os.environ, RAYON_NUM_THREADS="2", RUST_BACKTRACE="0")
        self.proc = subprocess.Popen([sys.executable, "-c", _WORKER_SOURCE], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, stderr=self.stderr, preexec_fn=limit, env=env)
        self.restarts += 1
        assert self._receive(60.0) == "ready"

    def _receive(self, timeout):
        fd = self.proc.stdout.fileno()
        deadline = time.monotonic() + timeout

        def read(n):
            buf = b""
            while len(buf) < n:
                left = deadline - time.monotonic()
                if left <= 0 or not select.select([fd], [], [], left)[0]:
                    raise TimeoutError
                chunk = os.read(fd, n - len(buf))
                if not chunk:
                    raise EOFError
                buf += chunk
            return buf

        (size,) = struct.unpack("<Q", read(8))
        return pickle.loads(read(size))

    def _tail(self):
        self.stderr.seek(0)
        return self.stderr.read()[-1500:].decode(errors="replace")

    def call(self, name, kw):
        if self.proc is None or self.proc.poll() is not None:
            self.start()
        data = pickle.dumps((name, kw))
        try:
            self.proc.stdin.write(struct.pack("<Q", len(data)) + data)
            self.proc.stdin.flush()
            return self._receive(_CALL_TIMEOUT)
        except (TimeoutError, EOFError, BrokenPipeError) as exc:
            hung = isinstance(exc, TimeoutError)
            self.proc.kill()
            self.proc.wait()
            rc = self.proc.returncode
            tail = self._tail()
            self.proc.stdin.close()
            self.proc.stdout.close()
            self.stderr.close()
            self.proc = self.stderr = None
            what = f"hung for {_CALL_TIMEOUT} s" if hung else f"died (exit status {rc})"
            raise WorkerDied(f"the worker {what} on {name}({kw!r:.600}):\n{tail}") from None

    def close(self):
        if self.proc is not None:
            self.proc.stdin.close()
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
            self.proc.stdout.close()
        if self.stderr is not None:
            self.stderr.close()


@pytest.fixture(scope="module")
def worker():
    w = _Worker()
    yield w
    w.close()


#: Outcomes of the whole fuzz run, by probe (printed at the end with -s, asserted on).
COUNTS: collections.Counter = collections.Counter()
_ERRORS_BY_TYPE: collections.Counter = collections.Counter()

#: Exceptions each probe may raise (besides a result): documented, named classes.
_VALUE = ("ValueError",)
_RUNTIME = ("DivergenceError", "SolverError")
_ALLOWED = {
    "pipe": _VALUE, "control": _VALUE, "simulate": _VALUE + _RUNTIME, "stepper": _VALUE + _RUNTIME,
    "static": _VALUE + ("SolverError",), "linear": _VALUE + ("SolverError",), "sweep": _VALUE,
    "base": _VALUE + ("TypeError",), "spectrum": _VALUE + ("TypeError",), "load": ("ResultFileError",),
}


#: The argument names of the public API that an error may name.
_API_NAMES = (
    {f.name for f in __import__("dataclasses").fields(pf.Pipe)}
    | {f.name for f in __import__("dataclasses").fields(pf.Control)}
    | {f.name for f in __import__("dataclasses").fields(pf.Simulation)}
    | {"n_steps", "tip_force", "v_max", "resolution", "flow_speeds", "n_modes", "std", "seed", "nperseg", "nfft"}
)


def _names(kw):
    """Every argument name in a probe's keyword tree."""
    out = set()
    for k, v in kw.items():
        out.add(k)
        if isinstance(v, dict):
            out |= _names(v)
        elif isinstance(v, list):
            for x in v:
                if isinstance(x, dict):
                    out |= _names(x)
    return out


def run_probe(worker, probe, kw, *, names=None):
    """Run one generated input and check its outcome (see R-fuzz)."""
    COUNTS["inputs"] += 1
    outcome = worker.call(probe, kw)
    COUNTS[f"{probe}: {'results' if outcome[0] == 'ok' else 'errors'}"] += 1
    if outcome[0] == "ok":
        COUNTS["results"] += 1
        assert outcome[1] == [], f"{probe}({kw!r:.500}): result fails its checks: {outcome[1]}"
        return
    _, qualname, mro, message = outcome
    short = qualname.rsplit(".", 1)[-1]
    COUNTS["clean errors"] += 1
    _ERRORS_BY_TYPE[short] += 1
    assert not any(c in mro for c in ("PanicException",)), f"{probe}({kw!r:.500}): panic: {message}"
    allowed = _ALLOWED[probe]
    assert any(c in mro for c in allowed), f"{probe}({kw!r:.500}): {qualname} is not documented: {message}"
    if any(c in mro for c in ("ValueError", "TypeError")) and "ResultFileError" not in mro:
        wanted = (names if names is not None else _names(kw)) | _API_NAMES
        assert any(f"`{n}`" in message for n in wanted), \
            f"{probe}({kw!r:.500}): {short} does not name its argument: {message}"
    elif "ResultFileError" in mro:
        assert message, f"{probe}: empty message"


# ======================================================================================
# R-fuzz: strategies
# ======================================================================================

_SPECIAL = [math.nan, math.inf, -math.inf, 0.0, -0.0, -1.0, 5e-324, 1e-310, 1e-200, 1e200, 1e308, 10**400, True,
            np.bool_(False), 1 + 1j, np.complex128(2.0), "1.0", None, np.float32(1.5), np.int64(3), [1.0]]


def wild(typical):
    """Mostly a typical value (7 in 8), sometimes something hostile."""
    return st.one_of(*([typical] * 7), st.sampled_from(_SPECIAL))


def real(lo, hi):
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


def pipe_fields(max_elements=6):
    return st.fixed_dictionaries({}, optional={
        "youngs_modulus": wild(real(1e5, 1e12)),
        "length": wild(real(0.05, 5.0)),
        "outer_diameter": wild(real(5e-3, 0.1)),
        "wall_thickness": wild(real(1e-5, 2e-3)),
        "pipe_density": wild(real(10.0, 1e4)),
        "fluid_density": wild(real(0.0, 2e3)),
        "n_elements": wild(st.integers(1, max_elements)),
        "inertia": st.sampled_from(["exact", "thin_wall", "exact", "nope"]),
    })


def control_fields():
    return st.fixed_dictionaries({}, optional={
        "actuators": wild(st.lists(st.sampled_from([0.5, 1.0, 0.5, 1.0, 0.3, 0.0, 1.5]), min_size=1, max_size=2,
                                   unique=True) | st.just([])),
        "q_over_w": wild(real(0.0, 50.0)),
        "w": wild(real(1e-3, 10.0)),
        "t_on": wild(real(0.0, 0.01)),
        "max_moment": wild(st.none() | real(1e-3, 10.0)),
        "law": st.sampled_from(["instantaneous", "lagged", "instantaneous", "bogus"]),
    })


def small_pipe():
    return st.fixed_dictionaries({"n_elements": st.sampled_from([1, 2, 4, 10])},
                                 optional={"youngs_modulus": real(1e7, 1e10), "length": real(0.2, 2.0)})


def simulation_fields(pipe=None):
    return st.fixed_dictionaries(
        {"pipe": pipe if pipe is not None else small_pipe(), "flow_speed": wild(real(0.0, 40.0)),
         "duration": wild(st.sampled_from([0.004, 0.01, 0.02, 0.006]))},
        optional={
            "dt": wild(st.sampled_from([1e-3, 5e-4, 1e-3, 2e-3, 3e-3])),
            "initial_tip_displacement": wild(real(-0.1, 0.1)),
            "scheme": st.sampled_from(["accurate", "paper", "accurate", "paper", "custom", "fast"]),
            "control": st.none() | control_fields(),
            "record": st.sampled_from([("tip",), ("displacement", "tip"), (), ("control_input", "bending_moment"),
                                       ("velocity", "acceleration"), ("nope",)]),
            "every": wild(st.integers(1, 5)),
            "base_acceleration": st.sampled_from([None, "ok", None, "ok", "short", "nan", "complex"]),
        },
    )


_FUZZ = dict(deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow,
                                                                     HealthCheck.function_scoped_fixture])


# ======================================================================================
# R-fuzz: the properties
# ======================================================================================


@settings(max_examples=300, **_FUZZ)
@given(kw=pipe_fields(max_elements=12000))
def test_fuzz_pipe_is_valid_or_refused_naming_a_field(worker, kw):
    run_probe(worker, "pipe", kw)


@settings(max_examples=150, **_FUZZ)
@given(kw=control_fields())
def test_fuzz_control_is_valid_or_refused_naming_a_field(worker, kw):
    run_probe(worker, "control", kw)


@settings(max_examples=300, **_FUZZ)
@given(kw=simulation_fields())
def test_fuzz_simulate_gives_a_checked_result_or_a_documented_error(worker, kw):
    run_probe(worker, "simulate", kw)


@settings(max_examples=60, **_FUZZ)
@given(kw=simulation_fields(), n=st.integers(0, 8))
def test_fuzz_stepper_steps_to_a_finite_state_or_a_documented_error(worker, kw, n):
    run_probe(worker, "stepper", dict(kw, n=n), names=_names(kw))


#: tip_force goes to the binding as a plain f64 (PyO3's conversion, not the core's typed
#: one): a complex, a string or None is a TypeError there and True is 1 N, so only real
#: values are generated here.
_FORCE_SPECIAL = [x for x in _SPECIAL if isinstance(x, (float, np.float32))]


@settings(max_examples=80, **_FUZZ)
@given(pipe=pipe_fields(max_elements=8),
       force=st.one_of(real(-50.0, 50.0), real(-50.0, 50.0), st.sampled_from(_FORCE_SPECIAL)))
def test_fuzz_static_deflection_is_finite_or_a_documented_error(worker, pipe, force):
    run_probe(worker, "static", dict(pipe=pipe, tip_force=force))


@settings(max_examples=200, **_FUZZ)
@given(pipe=pipe_fields(max_elements=6),
       what=st.sampled_from(["eigenvalues", "modes", "global_matrices", "flutter", "loci"]),
       v=wild(real(0.0, 60.0)), v_max=wild(real(1.0, 200.0)), n_modes=wild(st.integers(0, 30)),
       speeds=st.lists(real(0.0, 40.0), min_size=0, max_size=4))
def test_fuzz_linear_analyses_have_fixed_shapes_or_a_documented_error(worker, pipe, what, v, v_max, n_modes, speeds):
    kw = dict(pipe=pipe, what=what, flow_speed=v)
    if what == "flutter":
        kw = dict(pipe=pipe, what=what, v_max=v_max)
    elif what == "loci":
        kw = dict(pipe=pipe, what=what, flow_speeds=speeds, n_modes=n_modes)
    run_probe(worker, "linear", kw, names=_names(kw) | {"flow_speeds", "n_modes"})


@settings(max_examples=60, **_FUZZ)
@given(pipe=small_pipe(), v=wild(real(0.0, 40.0)), control=st.none() | control_fields(),
       dt=wild(st.sampled_from([1e-3, 5e-4, None])))
def test_fuzz_closed_loop_is_finite_or_a_documented_error(worker, pipe, v, control, dt):
    kw = dict(pipe=pipe, what="closed_loop", flow_speed=v, control=control, dt=dt)
    run_probe(worker, "linear", kw)


@settings(max_examples=60, **_FUZZ)
@given(pipe=small_pipe(), cases=st.lists(simulation_fields(pipe=small_pipe()), min_size=1, max_size=3))
def test_fuzz_sweep_returns_one_outcome_per_case(worker, pipe, cases):
    # a bad value in one case becomes its FailedCase; the others still run
    run_probe(worker, "sweep", dict(pipe=pipe, cases=cases))


@settings(max_examples=60, **_FUZZ)
@given(duration=wild(st.sampled_from([0.9, 0.01, 1.0, 0.0031])), dt=wild(st.sampled_from([1e-3, 1e-4, 0.1])),
       std=wild(real(0.0, 10.0)), seed=st.integers(0, 2**32))
def test_fuzz_random_base_acceleration_has_one_sample_per_step(worker, duration, dt, std, seed):
    run_probe(worker, "base", dict(duration=duration, dt=dt, std=std, seed=seed))


@settings(max_examples=100, **_FUZZ)
@given(n=st.integers(2, 5000), dt=st.sampled_from([1e-3, 1e-4]), f=real(0.1, 200.0), amp=real(0.0, 1.0),
       nperseg=wild(st.integers(-4, 8192)), nfft=st.none() | wild(st.integers(0, 2**22)))
def test_fuzz_spectrum_has_consistent_shapes_or_a_documented_error(worker, n, dt, f, amp, nperseg, nfft):
    run_probe(worker, "spectrum", dict(n=n, dt=dt, f=f, amp=amp, nperseg=nperseg, nfft=nfft),
              names={"nperseg", "nfft", "result.t", "result.tip_displacement"})


@pytest.fixture(scope="module")
def archive_bytes(tmp_path_factory):
    res = _quiet_sim(pf.Pipe.lin_tsai_1997(), 22.0, 0.005, control=pf.Control([1.0]),
                     record=("tip", "displacement", "control_input"), every=2,
                     base_acceleration=np.linspace(0, 1, 6))
    path = tmp_path_factory.mktemp("fuzz") / "a.npz"
    res.save(path)
    members = _members(path)
    return path.read_bytes(), members


def _json_leaves(obj, path=()):
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _json_leaves(v, (*path, k))
    else:
        yield path


def _set(obj, path, value):
    for k in path[:-1]:
        obj = obj[k]
    obj[path[-1]] = value


_JSON_VALUES = [None, True, "x", -1, 0, 1.5, 1e308, [], {}, [1, 2], {"shape": [2]}, 2**70, "NaN"]


@settings(max_examples=200, **_FUZZ)
@given(data=st.data(), kind=st.sampled_from(["bytes", "truncate", "member", "meta"]))
def test_fuzz_load_of_a_mutated_file_is_a_checked_result_or_a_result_file_error(worker, archive_bytes, data, kind):
    raw, members = archive_bytes
    if kind == "bytes":  # flip a few bytes anywhere
        b = bytearray(raw)
        for _ in range(data.draw(st.integers(1, 4))):
            i = data.draw(st.integers(0, len(b) - 1))
            b[i] = data.draw(st.integers(0, 255))
        blob = bytes(b)
    elif kind == "truncate":
        blob = raw[: data.draw(st.integers(0, len(raw) - 1))]
    else:
        m = dict(members)
        if kind == "member":
            name = data.draw(st.sampled_from(sorted(m) + ["inputs.base_acceleration", "velocity"]))
            dtype = data.draw(st.sampled_from(["f8", "f4", "i8", "u1", ">f8", "c16", "U3"]))
            shape = tuple(data.draw(st.lists(st.integers(0, 12), min_size=0, max_size=3)))
            m[name] = data.draw(st.sampled_from([None, "array"])) and np.zeros(shape, dtype=dtype)
            if m[name] is None:
                del m[name]
        else:
            meta = _meta(m)
            leaf = data.draw(st.sampled_from(list(_json_leaves(meta))))
            _set(meta, leaf, data.draw(st.sampled_from(_JSON_VALUES)))
            m = _with_meta(m, meta)
        buf = io.BytesIO()
        np.savez(buf, **m)
        blob = buf.getvalue()
    run_probe(worker, "load", dict(data=blob))


def test_fuzz_totals_and_no_worker_deaths(worker):
    """The fuzz run as a whole: enough inputs, every outcome classified, no restarts."""
    if COUNTS["inputs"] == 0:
        pytest.skip("the fuzz tests were not run")
    print(f"\nfuzz: {COUNTS['inputs']} inputs, {COUNTS['results']} results, {COUNTS['clean errors']} clean errors "
          f"({dict(_ERRORS_BY_TYPE.most_common())}), worker restarts {worker.restarts}")
    print("by probe:", {k: v for k, v in sorted(COUNTS.items()) if ":" in k})
    assert COUNTS["results"] + COUNTS["clean errors"] == COUNTS["inputs"]
    if COUNTS["inputs"] >= 1500:  # the whole suite ran
        assert COUNTS["results"] > 100 and COUNTS["clean errors"] > 100
    assert worker.restarts == 0
