"""Cases and reduce functions shared by the sweep-store tests and the sweeps they start in
subprocesses (importable from both: ``tests/`` is on ``sys.path`` for pytest, on
``PYTHONPATH`` for the subprocess). A store records its reduce function by module and
name, so both sides must use the same one."""

from __future__ import annotations

import os
import time

import numpy as np
import pipeflow as pf

PIPE = pf.Pipe.lin_tsai_1997()

#: How many times :func:`tip_start_and_frequency` ran in this process.
CALLS = [0]


def free_cases(n: int, duration: float = 3.0) -> list[pf.Simulation]:
    """`n` free vibrations at rest (v = 0, no control) from small tip displacements of
    0.5 … 1.5 mm (linear: every one rings at the first bending frequency)."""
    return [pf.Simulation(PIPE, 0.0, duration, dt=5e-3, initial_tip_displacement=float(w0), record=("tip",))
            for w0 in np.linspace(0.5e-3, 1.5e-3, n)]


def ringing_frequency(t: np.ndarray, w: np.ndarray) -> float:
    """Frequency [Hz] of a ringing signal from its downward zero crossings (interpolated);
    NaN with fewer than two."""
    i = np.where((w[:-1] > 0.0) & (w[1:] <= 0.0))[0]
    if len(i) < 2:
        return float("nan")
    tc = t[i] + (t[i + 1] - t[i]) * w[i] / (w[i] - w[i + 1])
    return float((len(tc) - 1) / (tc[-1] - tc[0]))


def tip_start_and_frequency(result: pf.SimulationResult) -> dict[str, float]:
    """Reduce: the tip w at t = 0 [m] and the ringing frequency of the tip w [Hz]. With
    ``PIPEFLOW_TEST_REDUCE_DELAY`` set (seconds), it first waits that long: a sweep that a
    test kills mid-way is then still running when it is killed, on any machine."""
    CALLS[0] += 1
    delay = float(os.environ.get("PIPEFLOW_TEST_REDUCE_DELAY", "0") or 0.0)
    if delay > 0.0:
        time.sleep(delay)
    assert result.tip is not None
    w = result.tip[:, 1]
    return {"w0": float(w[0]), "frequency": ringing_frequency(result.t, w)}
