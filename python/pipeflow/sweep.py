"""Many simulations at once: parameter sweeps in Rust over all cores, or on any
:class:`concurrent.futures.Executor` (e.g. ``dask.distributed.Client.get_executor()``).
"""

from __future__ import annotations

from collections.abc import Sequence
from concurrent.futures import Executor
from dataclasses import dataclass
from typing import Any

from pipeflow import _core
from pipeflow._progress import progress as _progress
from pipeflow.model import Pipe
from pipeflow.results import SimulationResult
from pipeflow.simulate import _prepare, _result, simulate

__all__ = ["sweep", "FailedCase"]

#: Keyword arguments of :func:`pipeflow.simulate` a case may hold (``progress`` excluded).
CASE_KEYS = (
    "flow_speed", "duration", "dt", "initial_tip_displacement", "formulation", "iterations", "control",
    "base_acceleration", "beta", "gamma",
)


@dataclass(frozen=True)
class FailedCase:
    """A case of :func:`sweep` that did not produce a result.

    Attributes
    ----------
    index : int
        Position of the case in the list given to :func:`sweep`.
    case : dict
        The case as given.
    error_type : str
        Name of the exception :func:`pipeflow.simulate` would have raised
        (``"DivergenceError"``, ``"InvalidParameterError"``, ``"TypeError"``, …).
    message : str
        Its message (for a divergence: the step and the time).
    """

    index: int
    case: dict
    error_type: str
    message: str

    @property
    def success(self) -> bool:
        """Always False (a :class:`SimulationResult` has ``success`` True)."""
        return False


def _failed(index: int, case: dict, err: BaseException) -> FailedCase:
    return FailedCase(index, case, type(err).__name__, str(err))


def _check_keys(case: Any) -> dict:
    if not isinstance(case, dict):
        raise TypeError(f"a case must be a dict of simulate() keyword arguments, not {type(case).__name__}")
    unknown = sorted(set(case) - set(CASE_KEYS))
    if unknown:
        raise TypeError(f"unknown simulate() argument(s) {unknown}; expected some of {list(CASE_KEYS)}")
    return case


def sweep(
    pipe: Pipe,
    cases: Sequence[dict],
    executor: Executor | None = None,
    progress: bool = False,
) -> list[SimulationResult | FailedCase]:
    """Runs :func:`pipeflow.simulate` for every case; returns the results in order.

    Parameters
    ----------
    pipe : Pipe
    cases : sequence of dict
        Keyword arguments of :func:`pipeflow.simulate` (``flow_speed``, ``duration``,
        ``dt``, ``initial_tip_displacement``, ``formulation``, ``iterations``,
        ``control``, ``base_acceleration``, ``beta``, ``gamma``).
    executor : concurrent.futures.Executor or None
        None (default): all cases run in Rust on every core (rayon; set
        ``RAYON_NUM_THREADS`` to limit the threads), without the GIL. Otherwise each case
        is submitted to the executor as a :func:`pipeflow.simulate` call (Pipe, Control and
        results pickle), e.g. ``dask.distributed.Client(...).get_executor()``.
    progress : bool
        Progress bar on stderr (per case; the default path then runs in batches).

    Returns
    -------
    list of SimulationResult or FailedCase
        Element i is what ``simulate(pipe, **cases[i])`` returns, bit for bit, or a
        :class:`FailedCase` for a case that raised (invalid input, divergence) — the
        other cases are not affected.
    """
    cases = list(cases)
    out: list[Any] = [None] * len(cases)
    todo: list[int] = []
    prepared: dict[int, tuple[dict, dict, Any]] = {}
    for i, case in enumerate(cases):
        try:
            _check_keys(case)
            if executor is None:
                prepared[i] = _prepare(pipe, **case)
            todo.append(i)
        except (ValueError, TypeError, RuntimeError) as err:
            out[i] = _failed(i, case, err)
    bar = _progress(total=len(cases), desc="sweep", enabled=bool(progress))
    with bar:
        bar.update(len(cases) - len(todo))
        if executor is None:
            # batches only for the bar's sake: one batch of everything is fastest
            size = max(1, len(todo) // 20) if progress else max(1, len(todo))
            for start in range(0, len(todo), size):
                batch = todo[start : start + size]
                raws = _core.simulate_cases(pipe._core_pipe, [prepared[i][0] for i in batch])
                for i, raw in zip(batch, raws, strict=False):
                    _, inputs, base = prepared[i]
                    if isinstance(raw, BaseException):
                        out[i] = _failed(i, cases[i], raw)
                    else:
                        out[i] = _result(pipe, raw, inputs, base, raw["initial_tip_force"])
                bar.update(len(batch))
        else:
            futures = [(i, executor.submit(simulate, pipe, progress=False, **cases[i])) for i in todo]
            for i, fut in futures:
                try:
                    out[i] = fut.result()
                except Exception as err:  # noqa: BLE001 -- a failing case (or worker) is flagged, not raised
                    out[i] = _failed(i, cases[i], err)
                bar.update(1)
    return out
