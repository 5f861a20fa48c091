"""pytest configuration shared by the suite.

The tests import the *installed* ``pipeflow`` (``pip install .``), so that they
exercise exactly what a user gets, compiled extension included. ``tests/`` itself
is on ``sys.path`` (pytest's rootdir insertion), which makes the independent
references ``analytic`` and ``reference.numpy_pipe`` importable.
"""

from __future__ import annotations

import os
import time
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


# --- time budget per test file -----------------------------------------------------------
# Tests assert physics, never timings; how long each file takes is *reported* instead. The
# table below is the one list of budgets: wall-clock seconds for a file (importing it, and its
# tests' setup, call and teardown as pytest measures them) in the default run on a 2-core
# machine, about twice what it took on this project's shared 2-core VM. At the end of every run
# pytest prints each file's time against its budget; a file over budget is flagged there
# (the run still passes: set PIPEFLOW_STRICT_BUDGETS=1 to make an overrun fail it). A file
# missing from the table gets DEFAULT_BUDGET and is named, so that it gets its own line.
# The slow physics cases are few and sharp: a file that outgrows its budget should lose or
# shorten cases rather than raise its number.
TIME_BUDGETS: dict[str, float] = {
    "tests/test_robustness.py": 90,  # regression cases, Ctrl-C in subprocesses
    "tests/test_fuzz.py": 30,  # ~1 600 generated inputs in a memory-limited worker
    "tests/test_arguments.py": 10,  # the argument conversion; Stepper.run under RLIMIT_AS and Ctrl-C
    "tests/test_paper.py": 60,  # the paper's claims on short horizons, the report
    "tests/test_numerics.py": 40,
    "tests/test_cli.py": 30,
    "tests/test_flutter_search.py": 30,
    "tests/test_cross_check.py": 20,  # the NumPy reference implementation, 900-step runs
    "tests/test_analytic_reference.py": 15,
    "tests/test_analysis.py": 15,
    "tests/test_linear.py": 15,
    "tests/test_band_eigenvalues.py": 10,  # shift-invert on the band against QZ, the beam and the paper
    "tests/test_band_search.py": 20,  # the searches on the band path: continuum windows, dense, the paper at 1000 el
    "tests/test_dynamics.py": 15,
    "tests/test_sweep.py": 20,  # two LocalClusters (per-case and chunked, streamed)
    "tests/test_sweep_store.py": 20,  # streamed sweeps, a sweep killed in a subprocess and resumed
    "tests/test_simulation.py": 10,
    "tests/test_data.py": 10,
    "tests/test_control.py": 10,
    "tests/test_open_loop.py": 10,  # plant export, explicit laws, checkpoints
    "tests/test_design.py": 25,  # LQR, LQG, placement (10 + 15 linear cases, 10 runs of 0.9 s), H2, the comparison at 22 m/s
    "tests/test_reduced.py": 30,  # reduced against dense designs (30 elements), convergence in m, 100/400-element loops
    "tests/test_convergence.py": 10,
    "tests/test_default_scheme_matrix.py": 45,  # the model-option matrix (tip masses at the 0.25-ms default step), the remedies
    "tests/test_error_estimates.py": 50,  # converge from 10 elements on seven limit cycles (one 10 s with a tip mass)
    "tests/test_plots_spectral.py": 10,
    "tests/test_figures.py": 15,  # every figure of the reproduction drawn and inspected
    "tests/test_report.py": 35,  # the report of one reproduction sweep, md and html, the gravity map
    "tests/test_model_extensions.py": 60,  # continuum Galerkin solutions, 40-element stability maps
    "tests/test_model_nonlinear.py": 15,  # free decays, a ramp and pulsating flow with Floquet
    "tests/test_statics.py": 5,
    "tests/test_readme.py": 10,  # the quick start and the controller example (three 0.9 s runs)
    "tests/test_api.py": 5,
    "tests/test_interop.py": 10,  # install hints, python-control (two short LQR runs), outcomes, labelled data
    "tests/test_layers.py": 5,  # the import graphs of pipe-core, pipe-py and python/pipeflow
    "tests/test_progress.py": 5,
    "tests/test_wheel.py": 600,  # -m wheel only (.ci/run): builds the release wheel, a fresh venv
}
DEFAULT_BUDGET = 10.0


class _TimeBudgets:
    """Adds up each test file's durations and prints them against TIME_BUDGETS."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = {}
        self.tests: dict[str, int] = {}
        self.over: list[str] = []

    @pytest.hookimpl(wrapper=True)
    def pytest_make_collect_report(self, collector: pytest.Collector) -> Any:
        # A module's import (and what it computes at import time) counts towards its file.
        start = time.perf_counter()
        try:
            return (yield)
        finally:
            if isinstance(collector, pytest.Module):
                path = collector.nodeid.split("::", 1)[0]
                self.seconds[path] = self.seconds.get(path, 0.0) + time.perf_counter() - start

    def pytest_runtest_logreport(self, report: pytest.TestReport) -> None:
        path = report.nodeid.split("::", 1)[0]
        self.seconds[path] = self.seconds.get(path, 0.0) + report.duration
        if report.when == "call" or (report.when == "setup" and report.skipped):
            self.tests[path] = self.tests.get(path, 0) + 1

    def pytest_terminal_summary(self, terminalreporter: Any) -> None:
        if not self.seconds:
            return
        tr = terminalreporter
        tr.section("time per test file (budgets: tests/conftest.py TIME_BUDGETS)")
        width = max(len(p) for p in self.seconds)
        tr.write_line(f"{'file':<{width}}  tests     time   budget")
        for path, secs in sorted(self.seconds.items(), key=lambda kv: -kv[1]):
            budget = TIME_BUDGETS.get(path)
            note = ""
            if budget is None:
                budget, note = DEFAULT_BUDGET, "  (no budget listed: default)"
            if secs > budget:
                self.over.append(path)
                note = f"  OVER BUDGET by {secs - budget:.1f} s" + note
            tr.write_line(
                f"{path:<{width}}  {self.tests.get(path, 0):5d}  {secs:6.1f} s  {budget:5g} s{note}",
                **({"yellow": True, "bold": True} if path in self.over else {}),
            )
        tr.write_line(f"{'total':<{width}}  {sum(self.tests.values()):5d}  {sum(self.seconds.values()):6.1f} s")
        if self.over:
            tr.write_line(
                f"{len(self.over)} test file(s) over their time budget: {', '.join(self.over)} "
                "(reported, not failed; PIPEFLOW_STRICT_BUDGETS=1 fails the run)",
                yellow=True,
                bold=True,
            )

    @pytest.hookimpl(trylast=True)
    def pytest_sessionfinish(self, session: pytest.Session, exitstatus: int) -> None:
        # pytest prints the summary after this hook; the run's status is decided here.
        if os.environ.get("PIPEFLOW_STRICT_BUDGETS") == "1" and exitstatus == 0:
            if any(s > TIME_BUDGETS.get(p, DEFAULT_BUDGET) for p, s in self.seconds.items()):
                session.exitstatus = pytest.ExitCode.TESTS_FAILED


def pytest_configure(config: pytest.Config) -> None:
    config.pluginmanager.register(_TimeBudgets(), "pipeflow-time-budgets")
