"""Progress bars, as documented: a bar on standard error (never on standard output) when
``progress=True``, whose final count is the run's steps (a sweep on the default path: the
steps of all its cases; on an executor: its cases); none with ``progress=False``; with
``progress=None`` (the default of :func:`pipeflow.simulate`) only for runs of at least
50 000 steps. A run without a bar does not even import tqdm (a cheap first call)."""

from __future__ import annotations

import re
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

import pipeflow as pf
import pytest
from pipeflow import _progress

#: The paper's lagged scheme gains energy at its step on a limit cycle (uncontrolled): the
#: diagnostics warn (pipeflow.results.ENERGY_IMBALANCE_LIMIT); tests of other properties of such runs
#: leave that warning out.
ENERGY_DRIFT = "ignore:.*the work–energy balance is off:pipeflow.NumericalWarning"


PIPE = pf.Pipe.lin_tsai_1997()


def _counts(err: str) -> list[tuple[int, int]]:
    """The (done, total) pairs a tqdm text bar printed, in order ("… 12/200 [...")."""
    return [(int(a), int(b)) for a, b in re.findall(r"(\d+)/(\d+) \[", err)]


@pytest.mark.filterwarnings(ENERGY_DRIFT)
def test_a_run_with_progress_shows_a_bar_on_stderr_that_ends_at_its_steps(capsys):
    res = pf.simulate(PIPE, 22.0, 0.3, scheme="paper", record=("tip",), progress=True)
    out, err = capsys.readouterr()
    assert out == ""  # standard output stays clean for results
    steps = res.inputs.n_steps
    assert steps == 300
    counts = _counts(err)
    assert counts and counts[-1] == (steps, steps), err
    assert all(total == steps for _, total in counts)
    assert "100%" in err


def test_a_python_controller_run_counts_its_steps_too(capsys):
    law = pf.Control([0.5], law=lambda t, y: [0.0], sensors=("tip_w",))
    pf.simulate(PIPE, 22.0, 0.1, scheme="paper", control=law, record=("tip",), progress=True)
    assert _counts(capsys.readouterr().err)[-1] == (100, 100)


@pytest.mark.filterwarnings(ENERGY_DRIFT)
def test_a_run_without_progress_prints_nothing(capsys):
    pf.simulate(PIPE, 22.0, 0.3, scheme="paper", record=("tip",), progress=False)
    assert capsys.readouterr() == ("", "")


@pytest.mark.filterwarnings(ENERGY_DRIFT)
def test_by_default_only_runs_of_50000_steps_or_more_show_a_bar(capsys):
    pf.simulate(PIPE, 22.0, 0.5, scheme="paper", record=("tip",))  # 500 steps
    assert capsys.readouterr().err == ""
    pf.simulate(PIPE, 18.0, 50.0, scheme="paper", record=("tip",), every=1000)  # 50 000 steps (stable)
    assert _counts(capsys.readouterr().err)[-1] == (50_000, 50_000)


@pytest.mark.filterwarnings(ENERGY_DRIFT)
def test_a_sweep_counts_the_steps_of_all_its_cases(capsys):
    cases = [pf.Simulation(PIPE, v, 0.1, scheme="paper", record=("tip",)) for v in (18.0, 22.0, 24.0)]
    pf.sweep(cases, progress=True)
    assert _counts(capsys.readouterr().err)[-1] == (300, 300)
    pf.sweep(cases)  # progress=False by default
    assert capsys.readouterr().err == ""


def test_a_sweep_on_an_executor_counts_its_cases(capsys):
    cases = [pf.Simulation(PIPE, v, 0.05, scheme="paper", record=("tip",)) for v in (18.0, 22.0)]
    with ThreadPoolExecutor(2) as pool:
        pf.sweep(cases, executor=pool, progress=True)
    assert _counts(capsys.readouterr().err)[-1] == (2, 2)


def test_a_run_without_a_bar_does_not_import_tqdm():
    code = ("import sys, pipeflow as pf\n"
            "pf.simulate(pf.Pipe.lin_tsai_1997(), 22.0, 0.01, progress=False)\n"
            "print('tqdm' in sys.modules)\n")
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True).stdout
    assert out.strip() == "False"


@pytest.mark.parametrize("enabled", [False, True])
def test_a_bar_passes_its_items_through(capsys, enabled):
    assert list(_progress.progress(range(3), enabled=enabled)) == [0, 1, 2]
    err = capsys.readouterr().err
    assert (_counts(err)[-1] == (3, 3)) if enabled else err == ""


@pytest.mark.parametrize("enabled", [False, True])
def test_a_bar_updated_by_hand_counts_the_updates(capsys, enabled):
    with _progress.progress(total=5, enabled=enabled) as bar:
        bar.update(2)
        bar.update(3)
        assert bar.n == 5
    err = capsys.readouterr().err
    assert (_counts(err)[-1] == (5, 5)) if enabled else err == ""
