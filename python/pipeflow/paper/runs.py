"""Compute the scenarios of :mod:`pipeflow.paper.settings`, each distinct simulation once.

:func:`run_scenarios` gathers the simulations of every scenario a selection
of figures needs and drops the duplicates: Figs 2 and 3 share the 22 m/s cost
sweep, Figs 4 and 5 their limit-cycle run, Figs 6–7 and 8–9 their runs;
across scenarios, Figs 6 and 8 share the uncontrolled run and Q*/W = 6 at
x/L = 0.5, Figs 2 and 8 the run Q*/W = 1 at x/L = 0.5, statement (9)'s scan its
0.05 m runs with Fig 9, and Figs 11–13 their base-excited runs when their
durations agree. What is left runs in one :func:`pipeflow.sweep` call, in
parallel. A case that fails (a divergence) comes back as a
:class:`pipeflow.FailedCase`, never as an exception.
"""

from __future__ import annotations

import warnings

import dataclasses
import math
from collections.abc import Iterable, Iterator, Mapping
from concurrent.futures import Executor
from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np

import pipeflow as pf
from pipeflow.model import Pipe
from pipeflow.paper.settings import FIGURE_DURATIONS, FIGURE_SCENARIOS, INITIAL_TIP, SCENARIOS, Case, paper_pipe

__all__ = ["RunSet", "Runs", "ScenarioRuns", "identity", "requests_for", "run_scenario", "run_scenario_sets",
           "run_scenarios", "with_initial_tip"]


def _freeze(value: Any) -> Any:
    """A hashable stand-in for `value` that compares equal exactly when the values do."""
    if isinstance(value, np.ndarray):
        return ("ndarray", value.dtype.str, value.shape, value.tobytes())
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        # the compared fields: a Simulation's, Pipe's and Control's core handles are not
        return (type(value).__qualname__, tuple((f.name, _freeze(getattr(value, f.name)))
                                                for f in dataclasses.fields(value) if f.compare))
    if isinstance(value, (list, tuple)):
        return tuple(_freeze(v) for v in value)
    if isinstance(value, dict):
        return tuple(sorted((k, _freeze(v)) for k, v in value.items()))
    return value


def identity(simulation: Any) -> Any:
    """A hashable key equal for two :class:`~pipeflow.Simulation` values exactly when they
    describe the same run (every field equal, arrays bit for bit)."""
    return _freeze(simulation)


@dataclass(frozen=True)
class ScenarioRuns(Mapping[Case, Any]):
    """The runs of one scenario: :class:`~pipeflow.paper.settings.Case` -> result.

    Attributes
    ----------
    name : str
        Scenario name (a key of :data:`~pipeflow.paper.settings.SCENARIOS`).
    duration : float
        Simulated time of its runs [s].
    simulations : dict
        Case -> :class:`~pipeflow.Simulation`, in the scenario's order.
    results : dict
        Case -> :class:`~pipeflow.SimulationResult` or :class:`~pipeflow.FailedCase`.
    """

    name: str
    duration: float
    simulations: dict[Case, Any]
    results: dict[Case, Any]

    def __getitem__(self, case: Case) -> Any:
        return self.results[case]

    def __iter__(self) -> Iterator[Case]:
        return iter(self.results)

    def __len__(self) -> int:
        return len(self.results)

    @property
    def ok(self) -> dict[Case, Any]:
        """The successful runs, Case -> SimulationResult, in order."""
        return {c: r for c, r in self.results.items() if not isinstance(r, pf.FailedCase)}

    @property
    def failed(self) -> dict[Case, Any]:
        """The failed runs, Case -> FailedCase, in order."""
        return {c: r for c, r in self.results.items() if isinstance(r, pf.FailedCase)}


@dataclass(frozen=True)
class Runs:
    """Every scenario requested from :func:`run_scenarios`.

    Attributes
    ----------
    pipe : Pipe
    scenarios : dict
        (scenario name, duration [s]) -> :class:`ScenarioRuns`.
    n_simulations : int
        Number of distinct simulations computed (each once).
    """

    pipe: Pipe
    scenarios: dict[tuple[str, float], ScenarioRuns]
    n_simulations: int

    def __getitem__(self, key: tuple[str, float]) -> ScenarioRuns:
        name, duration = key
        try:
            return self.scenarios[(name, float(duration))]
        except KeyError:
            have = ", ".join(f"{n} ({d:g} s)" for n, d in self.scenarios) or "none"
            raise KeyError(f"scenario {name!r} at {duration!r} s was not run; have: {have}") from None

    def __contains__(self, key: object) -> bool:
        return isinstance(key, tuple) and len(key) == 2 and (key[0], float(key[1])) in self.scenarios


def requests_for(names: Iterable[str], durations: Mapping[str, float] | None = None) -> list[tuple[str, float]]:
    """The (scenario, duration [s]) pairs needed by `names`, without repeats.

    Parameters
    ----------
    names : iterable of str
        Figure names (``"fig2"`` … ``"fig13"``: their scenarios at the figure's
        duration) and/or scenario names (:data:`~pipeflow.paper.settings.SCENARIOS`, at
        their default duration).
    durations : mapping, optional
        Name -> duration [s] overriding the default of that figure or scenario.

    Raises
    ------
    ValueError
        An unknown name.
    """
    durations = dict(durations or {})
    out: list[tuple[str, float]] = []
    for name in names:
        if name in FIGURE_SCENARIOS:
            d = float(durations.get(name, FIGURE_DURATIONS[name]))
            pairs = [(s, d) for s in FIGURE_SCENARIOS[name]]
        elif name in SCENARIOS:
            pairs = [(name, float(durations.get(name, SCENARIOS[name][1])))]
        else:
            raise ValueError(f"`names`: unknown figure or scenario {name!r}; expected one of "
                             f"{', '.join([*FIGURE_SCENARIOS, *SCENARIOS])}")
        out += [p for p in pairs if p not in out]
    return out


def run_scenarios(
    pipe: Pipe | None = None,
    names: Iterable[str] | None = None,
    *,
    durations: Mapping[str, float] | None = None,
    executor: Executor | None = None,
    progress: bool = False,
) -> Runs:
    """Run every simulation that the figures or scenarios `names` need, each distinct one once.

    Parameters
    ----------
    pipe : Pipe, optional
        Default: :meth:`pipeflow.Pipe.lin_tsai_1997`.
    names : iterable of str, optional
        Figure and/or scenario names (see :func:`requests_for`); default: every figure.
    durations : mapping, optional
        Name -> simulated time [s], overriding the figure's (or scenario's) default.
    executor : concurrent.futures.Executor, optional
        Passed to :func:`pipeflow.sweep` (default: all cores, in Rust).
    progress : bool
        Progress bar of the sweep on stderr.

    Returns
    -------
    Runs
        Every requested scenario. A failed case (e.g. a divergence) is a
        :class:`~pipeflow.FailedCase` in its scenario, not an exception.
    """
    pipe = paper_pipe(pipe)
    names = list(FIGURE_SCENARIOS) if names is None else list(names)
    built = {(name, d): SCENARIOS[name][0](pipe, d) for name, d in requests_for(names, durations)}
    computed, n = _compute(built, executor=executor, progress=progress)
    return Runs(pipe, computed, n)


#: Scenarios whose cases carry their own initial disturbance (statement (9)'s scan): a changed
#: disturbance leaves them as they are.
_OWN_DISTURBANCE = ("disturbances",)


def with_initial_tip(scenario: Mapping[Case, Any], initial_tip: float) -> dict[Case, Any]:
    """`scenario` with every run that starts from the assumed :data:`INITIAL_TIP` started
    from `initial_tip` [m] instead (keys and simulations alike); runs from rest stay."""
    out: dict[Case, Any] = {}
    for case, sim in scenario.items():
        if case.initial_tip == INITIAL_TIP and sim.initial_tip_displacement == INITIAL_TIP:
            out[case._replace(initial_tip=float(initial_tip))] = dataclasses.replace(
                sim, initial_tip_displacement=float(initial_tip))
        else:
            out[case] = sim
    return out


@dataclass(frozen=True)
class RunSet:
    """One set of runs for :func:`run_scenario_sets`: the figures and scenarios `names` of
    `pipe`, optionally from another initial tip displacement [m] than :data:`INITIAL_TIP`."""

    pipe: Pipe
    names: tuple[str, ...]
    initial_tip: float | None = None
    durations: Mapping[str, float] | None = None


def run_scenario_sets(sets: Mapping[str, RunSet], *, executor: Executor | None = None,
                      progress: bool = False) -> tuple[dict[str, Runs], int]:
    """Several sets of runs (e.g. the paper's pipe and its variants) in one sweep, each
    distinct simulation once across all of them.

    Returns
    -------
    runs : dict
        Set name -> :class:`Runs` (its ``n_simulations`` counts the set's distinct runs).
    n_simulations : int
        Distinct simulations computed for all sets together.
    """
    built: dict[tuple[str, str, float], Mapping[Case, Any]] = {}
    for key, rs in sets.items():
        for name, d in requests_for(rs.names, rs.durations):
            scenario = SCENARIOS[name][0](rs.pipe, d)
            if rs.initial_tip is not None and name not in _OWN_DISTURBANCE:
                scenario = with_initial_tip(scenario, rs.initial_tip)
            built[(key, name, d)] = scenario
    computed, n = _compute(built, executor=executor, progress=progress)
    out = {}
    for key, rs in sets.items():
        mine = {(name, d): sr for (k, name, d), sr in computed.items() if k == key}
        distinct = {identity(sim) for sr in mine.values() for sim in sr.simulations.values()}
        out[key] = Runs(rs.pipe, mine, len(distinct))
    return out, n


def run_scenario(scenario: Mapping[Case, Any], *, name: str = "custom", duration: float = math.nan,
                 executor: Executor | None = None, progress: bool = False) -> ScenarioRuns:
    """Run one scenario (Case -> Simulation) built by hand, each distinct simulation once.

    See :func:`run_scenarios`; `name` and `duration` [s] only label the result.
    """
    computed, _ = _compute({(name, float(duration)): dict(scenario)}, executor=executor, progress=progress)
    return next(iter(computed.values()))


_K = TypeVar("_K", tuple[str, float], tuple[str, str, float])


def _compute(built: Mapping[_K, Mapping[Case, Any]], *, executor: Executor | None,
             progress: bool) -> tuple[dict[_K, ScenarioRuns], int]:
    """One sweep over the distinct simulations of `built`; the results shared back."""
    unique: dict[Any, Any] = {}
    for scenario in built.values():
        for sim in scenario.values():
            unique.setdefault(identity(sim), sim)
    # looked up at call time, so that a test can count the sweeps. What the diagnostics say of
    # a run (a NumericalWarning: the paper's first-order scheme gains energy at Δt = 1 ms
    # above v_cr) stays on the result (status 1 and its message), which the report lists.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", pf.NumericalWarning)
        results = pf.sweep(list(unique.values()), executor=executor, progress=progress) if unique else []
    by_identity = dict(zip(unique, results, strict=True))
    # a key ends with (scenario name, duration); run_scenario_sets puts its set's name before them
    scenarios = {
        key: ScenarioRuns(key[-2], key[-1], dict(sims), {c: by_identity[identity(s)] for c, s in sims.items()})
        for key, sims in built.items()
    }
    return scenarios, len(unique)
