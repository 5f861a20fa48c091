"""The figures and claims of Lin & Tsai (1997), Section 4, regenerated.

The package keeps apart what is run, what is judged and what is drawn:

:mod:`~pipeflow.paper.settings`
    The captions' constants and the *scenarios*: the runs each figure needs, as
    :class:`pipeflow.Simulation` values keyed by :class:`Case` (flow speed,
    actuator location, Q*/W, initial disturbance).
:mod:`~pipeflow.paper.runs`
    :func:`run_scenarios`: every distinct simulation of a selection computed once,
    in one parallel :func:`pipeflow.sweep`; a diverged case is a
    :class:`pipeflow.FailedCase`, not an exception.
:mod:`~pipeflow.paper.data`, :mod:`~pipeflow.paper.claims`
    Derived quantities, and the claims of §4 as pure functions of the runs.
:mod:`~pipeflow.paper.figures`
    Drawing only, from precomputed data.
:mod:`~pipeflow.paper.report`, :mod:`~pipeflow.paper.reproduce`
    The report (what it states, written as Markdown and HTML) and ``pipeflow
    reproduce`` (the runs of every selected figure, the figures and the report,
    published together).

``figure_2`` … ``figure_13`` (:data:`FIGURES`) compute one figure's runs and
return a :class:`FigureResult` holding the matplotlib figure, the data and the
claims it supports; :func:`pipeflow.paper.reproduce.reproduce` computes the runs
of all selected figures together and writes a report (:mod:`pipeflow.paper.report`).

All values are SI: m, s, m/s, N·m, Hz. Every Q*/W is quoted with its Δt (the
control law (21) contains K̂⁻¹).

References
----------
.. [1] Y.-H. Lin and Y.-K. Tsai (1997), "Non-linear active vibration control
   of a cantilever pipe conveying fluid", J. Sound Vib., Section 4,
   Figs 2–13.
"""

from pipeflow.paper.claims import CLAIM_TEXT, Claim, limit_cycle_frequency
from pipeflow.paper.registry import (
    FIGURES,
    FigureResult,
    cost_sweep,
    figure_2,
    figure_3,
    figure_4,
    figure_5,
    figure_6,
    figure_7,
    figure_8,
    figure_9,
    figure_10,
    figure_11,
    figure_12,
    figure_13,
    figure_data,
    figure_result,
)
from pipeflow.paper.runs import Runs, ScenarioRuns, run_scenario, run_scenarios
from pipeflow.paper.settings import (
    BASE_SEED,
    BASE_STD,
    BIFURCATION_DURATION,
    BIFURCATION_FORMULATIONS,
    BIFURCATION_ITERATIONS,
    BIFURCATION_SPEEDS,
    COST_Q_OVER_W,
    CYCLE_INSTANTS,
    DISTURBANCES,
    DT,
    DURATION,
    FIG6_LOCATIONS,
    FIG6_Q_OVER_W,
    FIG8_WEIGHTS,
    FIG11_WEIGHTS,
    FIGURE_DURATIONS,
    FIGURE_SCENARIOS,
    FLOW_SPEED,
    FLOW_SPEED_STABLE,
    FORMULATION,
    INITIAL_TIP,
    LIMIT_CYCLE_DURATION,
    LIMIT_CYCLE_WINDOW,
    LOCATIONS,
    MID_SPAN,
    PEAK_MOMENT_LIMIT,
    SCENARIOS,
    SPECTRUM_DURATION,
    Case,
)

__all__ = [
    "BASE_SEED",
    "BASE_STD",
    "BIFURCATION_DURATION",
    "BIFURCATION_FORMULATIONS",
    "BIFURCATION_ITERATIONS",
    "BIFURCATION_SPEEDS",
    "CLAIM_TEXT",
    "COST_Q_OVER_W",
    "CYCLE_INSTANTS",
    "DISTURBANCES",
    "DT",
    "DURATION",
    "FIG6_LOCATIONS",
    "FIG6_Q_OVER_W",
    "FIG8_WEIGHTS",
    "FIG11_WEIGHTS",
    "FIGURES",
    "FIGURE_DURATIONS",
    "FIGURE_SCENARIOS",
    "FLOW_SPEED",
    "FLOW_SPEED_STABLE",
    "FORMULATION",
    "INITIAL_TIP",
    "LIMIT_CYCLE_DURATION",
    "LIMIT_CYCLE_WINDOW",
    "LOCATIONS",
    "MID_SPAN",
    "PEAK_MOMENT_LIMIT",
    "SCENARIOS",
    "SPECTRUM_DURATION",
    "Case",
    "Claim",
    "FigureResult",
    "Runs",
    "ScenarioRuns",
    "cost_sweep",
    "figure_2",
    "figure_3",
    "figure_4",
    "figure_5",
    "figure_6",
    "figure_7",
    "figure_8",
    "figure_9",
    "figure_10",
    "figure_11",
    "figure_12",
    "figure_13",
    "figure_data",
    "figure_result",
    "limit_cycle_frequency",
    "run_scenario",
    "run_scenarios",
]
