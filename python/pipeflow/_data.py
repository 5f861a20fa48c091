"""Results as data: labelled arrays, tables, short summaries and scalar metrics.

Pure functions of a :class:`pipeflow.SimulationResult` (the lead wires them as methods):

- :func:`to_xarray`: an :class:`xarray.Dataset` over ``time`` × ``x`` (node positions)
  with units on every variable and the inputs as JSON;
- :func:`to_pandas`: the tip signals as a :class:`pandas.DataFrame` indexed by time;
- :func:`summary_text`, :func:`summary_html`: a few lines for ``repr`` / ``_repr_html_``;
- :func:`settling_time`, :func:`limit_cycle_amplitude`, :func:`metrics`: scalars of a run;
- :func:`grid`: those scalars over flow speed × actuator position × Q*/W, computed with
  :func:`pipeflow.sweep` and ``reduce=metrics`` so that only scalars travel back.

All but :func:`grid` live in :mod:`pipeflow._result_data` (re-exported here), which runs
nothing: :mod:`pipeflow.results` uses them from there, below the run engine that
:func:`grid` calls, so that no import goes back up.

xarray and pandas are optional (``pip install "pipeflow-dynamics[data]"``); they are imported
inside the functions that need them. Units are SI: m, rad, N·m, s.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from concurrent.futures import Executor
from typing import TYPE_CHECKING, Any

import numpy as np

from pipeflow._result_data import (
    _METRICS,
    _dumps,
    _require,
    _version,
    limit_cycle_amplitude,
    metrics,
    settling_time,
    summary_html,
    summary_text,
    to_pandas,
    to_xarray,
)
from pipeflow.model import Control
from pipeflow.sweep import sweep

if TYPE_CHECKING:
    import xarray

    from pipeflow.model import Pipe

__all__ = [
    "to_xarray",
    "to_pandas",
    "summary_text",
    "summary_html",
    "settling_time",
    "limit_cycle_amplitude",
    "metrics",
    "grid",
]

#: Control fields a :func:`grid` option may set (the rest go to the Simulation).
_CONTROL_OPTIONS = ("w", "t_on", "max_moment", "law")

#: Channels :func:`grid` records by default: all that :func:`metrics` reads.
GRID_RECORD = ("tip", "bending_moment", "control_input")


def grid(
    pipe: Pipe,
    flow_speeds: Sequence[float],
    actuators: Sequence[float],
    q_over_w: Sequence[float],
    *,
    duration: float,
    executor: Executor | None = None,
    progress: bool = False,
    **options: Any,
) -> xarray.Dataset:
    """Scalar metrics over flow speed × actuator position × Q*/W, as an :class:`xarray.Dataset`.

    Every combination runs as one case of :func:`pipeflow.sweep` with ``reduce=``
    :func:`metrics`, so only the scalars come back (from a Dask worker, say). Each case
    has one actuator, ``Control(actuators=(a,), q_over_w=q, ...)``.

    Parameters
    ----------
    pipe : Pipe
        The pipe of every case.
    flow_speeds : sequence of float
        Flow speeds v [m/s].
    actuators : sequence of float
        Actuator positions x/L, each in (0, 1] and on a node.
    q_over_w : sequence of float
        Q*/W ≥ 0.
    duration : float
        Simulated time of every case [s].
    executor : concurrent.futures.Executor or None
        Passed to :func:`pipeflow.sweep` (None: all cores in Rust).
    progress : bool
        Progress bar (per case).
    **options
        ``w``, ``t_on``, ``max_moment``, ``law`` go to every :class:`pipeflow.Control`;
        anything else (``dt``, ``initial_tip_displacement``, ``formulation``, ``record``, …)
        to every :class:`pipeflow.Simulation`. ``record`` defaults to
        ``("tip", "bending_moment", "control_input")``.

    Returns
    -------
    xarray.Dataset
        Dims ``flow_speed``, ``actuator``, ``q_over_w``; variables ``cost``,
        ``peak_moment`` [N·m], ``peak_bending_moment`` [N·m], ``settling_time`` [s],
        ``limit_cycle_amplitude`` [m] (see :func:`metrics`), ``failed`` (bool: the case
        raised, e.g. diverged, or did not succeed; its metrics are NaN) and ``error``
        (``"ErrorType: message"``, empty for a successful case).

    Raises
    ------
    ImportError
        xarray is not installed (``pip install "pipeflow-dynamics[data]"``).
    """
    _require("xarray")
    import xarray as xr

    v = np.asarray(flow_speeds, dtype=float).reshape(-1)
    a = np.asarray(actuators, dtype=float).reshape(-1)
    q = np.asarray(q_over_w, dtype=float).reshape(-1)
    control_opts = {k: options.pop(k) for k in _CONTROL_OPTIONS if k in options}
    options.setdefault("record", GRID_RECORD)
    cases = [
        dict(flow_speed=float(vi), duration=duration,
             control=Control(actuators=(float(ai),), q_over_w=float(qi), **control_opts), **options)
        for vi, ai, qi in itertools.product(v, a, q)
    ]
    out = sweep(cases, pipe=pipe, executor=executor, progress=progress, reduce=metrics)
    shape = (v.size, a.size, q.size)
    values = {name: np.full(len(cases), np.nan) for name, _, _ in _METRICS}
    failed = np.zeros(len(cases), dtype=bool)
    errors = [""] * len(cases)
    for i, item in enumerate(out):
        if isinstance(item, dict) and item.get("success", 0.0) == 1.0:
            for name in values:
                values[name][i] = item[name]
        else:
            failed[i] = True
            if isinstance(item, dict):
                errors[i] = "unsuccessful: the run did not report success"
            else:
                errors[i] = f"{getattr(item, 'error_type', type(item).__name__)}: {getattr(item, 'message', item)}"
    dims = ("flow_speed", "actuator", "q_over_w")
    data = {
        name: (dims, values[name].reshape(shape), {"units": units, "long_name": long_name})
        for name, units, long_name in _METRICS
    }
    data["failed"] = (dims, failed.reshape(shape), {"long_name": "case raised or did not succeed (metrics NaN)"})
    data["error"] = (dims, np.array(errors, dtype=str).reshape(shape), {"long_name": "ErrorType: message"})
    coords = {
        "flow_speed": ("flow_speed", v, {"units": "m/s", "long_name": "flow speed v"}),
        "actuator": ("actuator", a, {"units": "1", "long_name": "actuator position x/L"}),
        "q_over_w": ("q_over_w", q, {"units": "1", "long_name": "weighting parameter Q*/W"}),
    }
    attrs = {
        "pipe": _dumps(pipe.to_dict()),
        "duration": float(duration),
        "control_options": _dumps(control_opts),
        "options": _dumps(options),
        "pipeflow_version": _version(),
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)
