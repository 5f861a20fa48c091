"""Many simulations at once: parameter sweeps in Rust over all cores, or on any
:class:`concurrent.futures.Executor` (e.g. ``dask.distributed.Client.get_executor()``).

- :func:`sweep`: a list of simulations (or dicts of their fields), each result in order
  or, with ``reduce=``, what a function of it returns; on an executor in chunks of cases
  (``chunksize=``, default :func:`default_chunksize`), each chunk one task that runs its
  cases in Rust in parallel on the worker; with ``out=PATH`` each value streamed to a
  store on disk as it arrives, and a restart skips the cases the store holds
  (:func:`load_sweep` reads it);
- :func:`grid`: the scalar metrics (:func:`pipeflow._data.metrics`) over flow speed ×
  actuator position × Q*/W, as an :class:`xarray.Dataset` (one :func:`sweep` with
  ``reduce=metrics``, so only scalars travel back).
"""

from __future__ import annotations

import itertools
import math
import os
import secrets
import tempfile
import threading
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from concurrent.futures import Executor, Future
from concurrent.futures import as_completed as _as_completed
from concurrent.futures import wait as _wait_futures
from dataclasses import dataclass, fields
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

import pipeflow._core as _core
from pipeflow import _store
from pipeflow._data import _METRICS, _dumps, _require, _tip, _version, cf_attributes, metrics
from pipeflow._progress import progress as _progress
from pipeflow._store import StoredCase, load_sweep
from pipeflow.model import Control, Pipe
from pipeflow.results import SimulationResult
from pipeflow.simulation import Simulation, error_message, run_all

if TYPE_CHECKING:
    import xarray

__all__ = ["sweep", "FailedCase", "CASE_KEYS", "grid", "GRID_RECORD", "default_chunksize", "tip_only",
           "load_sweep", "StoredCase"]

#: The keys a dict case may hold: the fields of :class:`pipeflow.Simulation`.
CASE_KEYS: tuple[str, ...] = tuple(f.name for f in fields(Simulation) if f.init)


@dataclass(frozen=True)
class FailedCase:
    """A case of :func:`sweep` that did not produce a result.

    Attributes
    ----------
    index : int
        Position of the case in the list given to :func:`sweep`.
    case : Simulation or dict
        The case as given.
    error_type : str
        Name of the exception :meth:`Simulation.run` would have raised
        (``"DivergenceError"``, ``"InvalidParameterError"``, …).
    message : str
        Its message (for a divergence: the step and the time; for bad input: the
        argument, its value and the valid range; for a Python controller that raised:
        its message, then the law's name and the time of the call).
    result : SimulationResult or None
        For a divergence, the samples up to the last finite step (not reduced).
    """

    index: int
    case: Any
    error_type: str
    message: str
    result: SimulationResult | None = None

    @property
    def success(self) -> bool:
        """Always False (a :class:`SimulationResult` has ``success`` True)."""
        return False

    @property
    def status(self) -> int:
        """−1 when the run diverged (``result`` holds its samples, whose ``status`` and
        ``message`` are these), −2 when it did not run to a result (bad input, or a
        Python controller raised): SciPy's negative statuses of a failure."""
        return -1 if self.result is not None else -2


def _failed(index: int, case: Any, err: BaseException) -> FailedCase:
    return FailedCase(index, case, type(err).__name__, error_message(err), getattr(err, "result", None))


def _simulation(case: Any, pipe: Pipe | None) -> Simulation:
    """A case as a Simulation. Structural mistakes raise TypeError at once; a bad value
    raises ValueError (the caller turns it into that case's FailedCase)."""
    if isinstance(case, Simulation):
        return case
    if not isinstance(case, Mapping):
        raise TypeError(f"a case must be a pipeflow.Simulation or a mapping of its fields, not {type(case).__name__}")
    unknown = sorted(set(case) - set(CASE_KEYS))
    if unknown:
        raise TypeError(f"unknown Simulation field(s) {unknown} in a case; expected some of {list(CASE_KEYS)}")
    kw = dict(case)
    if "pipe" not in kw:
        if pipe is None:
            raise TypeError("a dict case needs a `pipe`: give it in the case or as sweep(..., pipe=...)")
        kw["pipe"] = pipe
    missing = [k for k in ("flow_speed", "duration") if k not in kw]
    if missing:
        raise TypeError(f"a case misses the required Simulation field(s) {missing}")
    return Simulation(**kw)


@dataclass(frozen=True)
class _WorkerFailure:
    error_type: str
    message: str
    result: SimulationResult | None


#: How often a case in another process looks for the cancellation file [s].
_POLL = 0.05
#: After Ctrl-C, how long :func:`sweep` waits for the running cases to stop [s].
_CANCEL_WAIT = 1.5


class _Cancellation:
    """The one cancellation handle of the cases a :func:`sweep` submits to an executor.

    Ctrl-C reaches only the main thread, where the sweep waits for its futures; a case
    running on a pool thread (in Rust, without the GIL) or in a pool process never sees
    it. The sweep sets this handle instead, and each running case asks it (every 50 ms,
    through :func:`pipeflow.simulation.run_all`'s ``cancel``) and stops. In this process
    it is a :class:`threading.Event`; pickled into a worker process, it becomes a look
    (at most every 50 ms) for a file in the temporary folder, which :meth:`set` creates
    and :meth:`close` removes.
    """

    def __init__(self, path: str | None = None) -> None:
        self.path = path or os.path.join(tempfile.gettempdir(),
                                         f".pipeflow-cancel-{os.getpid()}-{secrets.token_hex(8)}")
        self.remote = path is not None
        self.event = threading.Event()
        self._next_look = 0.0

    def __reduce__(self) -> tuple[Any, ...]:
        return (_Cancellation, (self.path,))

    def __dask_tokenize__(self) -> str:
        """The handle's name in a Dask task's key: its file (unique to the sweep)."""
        return self.path

    def __call__(self) -> bool:
        """Whether the sweep was cancelled."""
        if self.event.is_set():
            return True
        if self.remote:
            now = time.monotonic()
            if now >= self._next_look:
                self._next_look = now + _POLL
                if os.path.exists(self.path):
                    self.event.set()
                    return True
        return False

    def set(self) -> None:
        """Cancel: every case asking this handle stops."""
        self.event.set()
        try:
            with open(self.path, "x"):
                pass
        except OSError:
            pass  # exists already, or no temporary folder: the threads still see the event

    def close(self) -> None:
        """Remove the cancellation file, if any."""
        try:
            os.unlink(self.path)
        except OSError:
            pass


def _run_case(sim: Simulation, reduce: Callable[[SimulationResult], Any] | None,
              cancel: Callable[[], bool] | None = None) -> Any:
    """What an executor runs: one simulation, reduced where it ran; KeyboardInterrupt once
    `cancel()` is True (before it starts, or within 50 ms while it runs)."""
    if cancel is not None and cancel():
        raise KeyboardInterrupt("the sweep was cancelled")
    try:
        (res,) = run_all([sim], progress=False, cancel=cancel)
        if isinstance(res, Exception):
            raise res
    except Exception as err:  # noqa: BLE001 -- a failing case is flagged, not raised
        return _WorkerFailure(type(err).__name__, error_message(err), getattr(err, "result", None))
    return res if reduce is None else reduce(res)


class _Chunk:
    """The cases of a chunk (or their values) as one object: Dask serialises a list argument
    item by item, this as one pickle, in which the pipe the cases share is written (and
    rebuilt on the worker) once; and it names the task without pickling it."""

    __slots__ = ("items",)

    def __init__(self, items: list[Any]) -> None:
        self.items = items

    def __reduce__(self) -> tuple[Any, ...]:
        return (_Chunk, (self.items,))

    def __dask_tokenize__(self) -> str:
        """Dask names each task by a hash of its arguments, which for an object it does not
        know means pickling it (twice, and unpickling it: ~1 ms per case). A chunk is never
        the same task twice: a random name."""
        return secrets.token_hex(16)

    def __iter__(self) -> Iterator[Any]:
        return iter(self.items)

    def __len__(self) -> int:
        return len(self.items)


def _run_chunk(chunk: _Chunk, reduce: Callable[[SimulationResult], Any] | None,
               cancel: Callable[[], bool] | None = None) -> _Chunk:
    """What an executor runs for a chunk: its cases through :func:`run_all` (in Rust, in
    parallel on the worker's cores, without the GIL), each reduced where it ran; a case that
    fails (or whose ``reduce`` raises) is its own :class:`_WorkerFailure`, the others of the
    chunk intact. KeyboardInterrupt once `cancel()` is True."""
    return _Chunk(_run_cases(chunk.items, reduce, cancel))


def _run_cases(sims: list[Simulation], reduce: Callable[[SimulationResult], Any] | None,
               cancel: Callable[[], bool] | None) -> list[Any]:
    if cancel is not None and cancel():
        raise KeyboardInterrupt("the sweep was cancelled")
    try:
        results = run_all(sims, progress=False, cancel=cancel)
    except Exception:  # noqa: BLE001 -- not one case's error: run them one by one to tell whose
        return [_run_case(sim, reduce, cancel) for sim in sims]
    out: list[Any] = []
    for res in results:
        if isinstance(res, BaseException):
            out.append(_WorkerFailure(type(res).__name__, error_message(res), getattr(res, "result", None)))
        elif reduce is None:
            out.append(res)
        else:
            try:
                out.append(reduce(res))
            except Exception as err:  # noqa: BLE001 -- a failing reduce flags its case
                out.append(_WorkerFailure(type(err).__name__, error_message(err), None))
    return out


#: Chunks per worker thread that :func:`default_chunksize` aims at (several, so that a
#: slow chunk does not leave the other workers idle at the end).
CHUNKS_PER_WORKER = 4
#: The largest default chunk (cases): its results are held together on the worker, and it
#: is the grain of streaming (``out=``) and of what a restart re-runs.
MAX_CHUNK = 64


def default_chunksize(n_cases: int, workers: int) -> int:
    """The chunk of cases per task when :func:`sweep` is not given ``chunksize``: the one rule.

    ``ceil(n_cases / (CHUNKS_PER_WORKER · workers))`` (4 chunks per worker thread), at most
    :data:`MAX_CHUNK` = 64 and at least 1. A task costs about 3 ms on Dask (a case of 0.9 s
    of simulated time about 2 ms of CPU), so chunks of tens of cases make that overhead small.

    Parameters
    ----------
    n_cases : int
        Cases to run.
    workers : int
        Worker threads of the executor (:func:`sweep` asks a Dask client for the sum of
        its workers' ``nthreads``, a pool for its ``_max_workers``; otherwise the cores
        of this machine).

    Returns
    -------
    int
        The chunk size, ≥ 1.
    """
    return max(1, min(MAX_CHUNK, math.ceil(n_cases / (CHUNKS_PER_WORKER * max(1, workers)))))


def _workers(executor: Executor | None) -> int:
    """Worker threads of `executor`: a Dask client's total ``nthreads``, a pool's
    ``_max_workers``; otherwise (or None: Rust on this machine) the cores here."""
    client = getattr(executor, "_client", None)  # distributed.client.ClientExecutor
    if client is not None and hasattr(client, "nthreads"):
        try:
            total = sum(int(n) for n in client.nthreads().values())
            if total > 0:
                return total
        except Exception:  # noqa: BLE001 -- no answer from the scheduler: the fallback below
            pass
    n = getattr(executor, "_max_workers", None)
    if isinstance(n, int) and n > 0:
        return n
    return os.cpu_count() or 1


def tip_only(result: SimulationResult) -> dict[str, Any]:
    """What a streamed sweep (``out=``) stores without ``reduce``: the time ``t`` [s], the
    tip ``(u, w, θ)`` [m, m, rad] (n, 3) (if recorded) and the scalar
    :func:`~pipeflow._data.metrics`.

    Parameters
    ----------
    result : SimulationResult
        A run.

    Returns
    -------
    dict
        ``t``, ``tip``, then ``cost``, ``peak_moment``, ``peak_bending_moment``,
        ``settling_time``, ``limit_cycle_amplitude``, ``success``.
    """
    out: dict[str, Any] = {"t": np.asarray(result.t)}
    tip = _tip(result)
    if tip is not None:
        out["tip"] = tip
    out.update(metrics(result))
    return out


def _cancel_all(cancel: _Cancellation, futures: list[Future[Any]]) -> None:
    """After Ctrl-C: cancel the pending futures, stop the running cases, and wait (at most
    :data:`_CANCEL_WAIT`) until they have stopped, so that none outlives the sweep."""
    cancel.set()
    for fut in futures:
        fut.cancel()
    _wait_futures(futures, timeout=_CANCEL_WAIT)


def sweep(
    cases: Iterable[Simulation | Mapping[str, Any]],
    *,
    pipe: Pipe | None = None,
    executor: Executor | None = None,
    progress: bool = False,
    reduce: Callable[[SimulationResult], Any] | None = None,
    chunksize: int | None = None,
    out: str | os.PathLike[str] | None = None,
) -> list[Any]:
    """Runs every case; returns the results in order.

    Parameters
    ----------
    cases : iterable of Simulation or dict
        :class:`pipeflow.Simulation` objects, or dicts of their fields (``pipe`` may come
        from the ``pipe`` argument). An unknown key, a missing required field or a case
        that is neither raises ``TypeError`` at once, naming it; a bad value in one case
        (``dt=1e-310``) becomes that case's :class:`FailedCase`, naming the argument.
    pipe : Pipe or None
        The pipe of dict cases that do not name one.
    executor : concurrent.futures.Executor or None
        None (default): all cases run in Rust on every core (rayon; set
        ``RAYON_NUM_THREADS`` to limit the threads), without the GIL; Ctrl-C stops them.
        Otherwise the cases are submitted to the executor in chunks (see `chunksize`;
        Simulations and results pickle), e.g. ``dask.distributed.Client(...).get_executor()``,
        and collected as they complete. Ctrl-C then cancels the pending chunks and stops
        the running ones within about 0.1 s, on a
        :class:`~concurrent.futures.ThreadPoolExecutor` or a
        :class:`~concurrent.futures.ProcessPoolExecutor` on this machine (a case on
        another machine stops only when it ends), before KeyboardInterrupt is raised.
    progress : bool
        Progress bar on stderr (steps on the default path, cases with an executor,
        `chunksize` or `out`).
    reduce : callable or None
        ``reduce(result)`` is applied to each result where it ran (on the Dask worker
        with an executor), and its value is returned in place of the result, so only what
        you need travels back. Not applied to failed cases. With an executor, a case whose
        ``reduce`` raises is that case's :class:`FailedCase`.
    chunksize : int or None
        Cases per task (≥ 1). A chunk is one task, which runs its cases in Rust in
        parallel on the worker (one call of the batch engine) and sends back their
        results together. None: :func:`default_chunksize` of the cases to run and the
        executor's worker threads (with an executor or `out`); without either, all cases
        at once. Without an executor the chunks run one after the other here.
    out : str, os.PathLike or None
        A store (a folder, made if needed; see :mod:`pipeflow._store`) to which each
        chunk's values are written, atomically, as they arrive: each case's ``reduce``
        value (without `reduce`: :func:`tip_only`, which is then also what is returned)
        or its error, with the case's inputs and their hash. Cases already in the store
        (same inputs, same ``reduce`` function) are not run again: their stored values are
        returned (numbers as float, arrays as float64; a failed case as a
        :class:`FailedCase` with ``result`` None). A store made with another ``reduce``
        raises ``ValueError``. ``reduce`` must return a number, an array, a flat tuple of
        numbers or a mapping of names to them (anything else: ``TypeError``).
        :func:`load_sweep` reads a store. Invalid cases (no Simulation) and cases lost
        with a worker are not stored.

    Returns
    -------
    list
        Element i is the :class:`SimulationResult` of case i (or ``reduce`` of it), bit
        for bit what ``case.run()`` returns, or a :class:`FailedCase` for a case that
        raised (invalid input, divergence, a Python controller that raised: its message
        names the law); the other cases are not affected.

    Raises
    ------
    KeyboardInterrupt
        Ctrl-C: no case runs on (see `executor`). What the store holds stays (a restart
        resumes).
    """
    cases = list(cases)
    if chunksize is not None:
        chunksize = _core._integer("chunksize", chunksize)
        if chunksize < 1:
            raise _core.InvalidParameterError(f"`chunksize` = {chunksize} is invalid: expected an integer >= 1")
    results: list[Any] = [None] * len(cases)
    sims: dict[int, Simulation] = {}
    for i, case in enumerate(cases):
        try:
            sims[i] = _simulation(case, pipe)
        except (ValueError, OverflowError) as err:
            results[i] = _failed(i, case, err)
    todo = list(sims)
    if executor is None and chunksize is None and out is None:
        if todo:
            reducer = reduce
            runs = run_all([sims[i] for i in todo], progress=bool(progress), desc="sweep",
                           on_result=None if reducer is None else (lambda _, r: reducer(r)))
            for i, res in zip(todo, runs, strict=True):
                results[i] = _failed(i, cases[i], res) if isinstance(res, BaseException) else res
        return results
    store: _store.Store | None = None
    inputs: dict[int, tuple[str, str]] = {}
    if out is not None:
        if reduce is None:
            reduce = tip_only
        store = _store.Store(out, _store.reduce_name(reduce), _version())
        left = []
        for i in todo:
            text = _store.inputs_json(sims[i])
            inputs[i] = (_store._key(text), text)
            stored = store.done.get(inputs[i][0])
            if stored is None:
                left.append(i)
            elif stored.error_type:
                results[i] = FailedCase(i, cases[i], stored.error_type, stored.message, None)
            else:
                results[i] = stored.value
        todo = left
    if chunksize is None:
        chunksize = default_chunksize(len(todo), _workers(executor))
    chunks = [todo[k:k + chunksize] for k in range(0, len(todo), chunksize)]

    def collect(chunk: list[int], values: Sequence[Any], keep: bool = True) -> None:
        """Results of a chunk into their places (and, when `keep`, into the store)."""
        entries = []
        for i, res in zip(chunk, values, strict=True):
            if isinstance(res, _WorkerFailure):
                res = FailedCase(i, cases[i], res.error_type, res.message, res.result)
            elif isinstance(res, BaseException):
                res = _failed(i, cases[i], res)
            results[i] = res
            if store is not None and keep:
                key, text = inputs[i]
                if isinstance(res, FailedCase):
                    entries.append((key, text, None, res.error_type, res.message))
                else:
                    entries.append((key, text, res, "", ""))
        if store is not None and entries:
            store.write(entries)

    bar = _progress(total=len(cases), desc="sweep", enabled=bool(progress))
    if executor is None:  # in Rust here, a chunk at a time (Ctrl-C: run_all stops and raises)
        with bar:
            bar.update(len(cases) - len(todo))
            for chunk in chunks:
                collect(chunk, run_all([sims[i] for i in chunk], progress=False,
                                       on_result=None if reduce is None else (lambda _, r: reduce(r))))
                bar.update(len(chunk))
        return results
    cancel = _Cancellation()
    futures: dict[Future[Any], list[int]] = {}
    try:
        with bar:
            bar.update(len(cases) - len(todo))
            for chunk in chunks:
                futures[executor.submit(_run_chunk, _Chunk([sims[i] for i in chunk]), reduce, cancel)] = chunk
            for fut in _as_completed(futures):
                chunk = futures[fut]
                try:
                    values = fut.result().items
                    keep = True
                except Exception as err:  # noqa: BLE001 -- a lost worker is flagged, not raised (nor stored)
                    values = [_WorkerFailure(type(err).__name__, error_message(err), None)] * len(chunk)
                    keep = False
                collect(chunk, values, keep)
                bar.update(len(chunk))
    except BaseException:  # Ctrl-C, SystemExit, a value the store cannot take: no case may run on
        _cancel_all(cancel, list(futures))
        raise
    finally:
        cancel.close()
    return results


#: Control fields a :func:`grid` option may set (the rest go to the Simulation).
_CONTROL_OPTIONS = ("w", "t_on", "max_moment", "law")

#: Channels :func:`grid` records by default: all that :func:`~pipeflow._data.metrics` reads.
GRID_RECORD = ("tip", "bending_moment", "control_input")


def _axis(name: str, values: Any) -> npt.NDArray[np.float64]:
    """A grid axis: real numbers (one, a sequence or an array of any shape, flattened), by
    the binding's one converter (not bools, complex or strings), naming the argument."""
    items: Any = np.ravel(values) if isinstance(values, np.ndarray) or np.isscalar(values) else values
    return np.asarray(_core._reals(name, items), dtype=float)


def grid(
    pipe: Pipe,
    flow_speeds: Sequence[float],
    actuators: Sequence[float],
    q_over_w: Sequence[float],
    *,
    duration: float,
    executor: Executor | None = None,
    progress: bool = False,
    chunksize: int | None = None,
    out: str | os.PathLike[str] | None = None,
    **options: Any,
) -> xarray.Dataset:
    """Scalar metrics over flow speed × actuator position × Q*/W, as an :class:`xarray.Dataset`.

    Every combination runs as one case of :func:`pipeflow.sweep` with ``reduce=``
    :func:`~pipeflow._data.metrics`, so only the scalars come back (from a Dask worker, say). Each case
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
    chunksize : int or None
        Cases per task, passed to :func:`pipeflow.sweep`.
    out : str, os.PathLike or None
        A store for the metrics of each case, passed to :func:`pipeflow.sweep`: a grid
        started again with the same store runs only the cases it does not hold.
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
        ``limit_cycle_amplitude`` [m] (see :func:`~pipeflow._data.metrics`), ``failed`` (bool: the case
        raised, e.g. diverged, or did not succeed; its metrics are NaN) and ``error``
        (``"ErrorType: message"``, empty for a successful case). Attributes: the CF
        global attributes (:func:`pipeflow._data.cf_attributes`), the pipe and the
        options as JSON.

    Raises
    ------
    ImportError
        xarray is not installed (the ``data`` extra: ``pip install ".[data]"``).
    """
    _require("xarray")
    import xarray as xr

    v, a, q = (_axis(name, x) for name, x in (("flow_speeds", flow_speeds), ("actuators", actuators),
                                               ("q_over_w", q_over_w)))
    control_opts = {k: options.pop(k) for k in _CONTROL_OPTIONS if k in options}
    options.setdefault("record", GRID_RECORD)
    cases = [
        dict(flow_speed=float(vi), duration=duration,
             control=Control(actuators=(float(ai),), q_over_w=float(qi), **control_opts), **options)
        for vi, ai, qi in itertools.product(v, a, q)
    ]
    items = sweep(cases, pipe=pipe, executor=executor, progress=progress, reduce=metrics, chunksize=chunksize,
                  out=out)
    shape = (v.size, a.size, q.size)
    values = {name: np.full(len(cases), np.nan) for name, _, _ in _METRICS}
    failed = np.zeros(len(cases), dtype=bool)
    errors = [""] * len(cases)
    for i, item in enumerate(items):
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
        **cf_attributes("pipeflow grid of scalar metrics over flow speed, actuator position and Q*/W", "pipeflow.grid"),
        "pipe": _dumps(pipe.to_dict()),
        "duration": float(duration),
        "control_options": _dumps(control_opts),
        "options": _dumps(options),
        "pipeflow_version": _version(),
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)
