"""The captions' settings of Lin & Tsai (1997) §4, and the runs each figure needs.

Everything the figures of §4 simulate is declared here, as
:class:`pipeflow.Simulation` values: nothing in this module runs. A
*scenario* is one family of runs, a dict from a structured key
(:class:`Case`: flow speed, actuator location, Q*/W, initial disturbance)
to the :class:`~pipeflow.Simulation` of that run. :data:`SCENARIOS` names
them; :data:`FIGURE_SCENARIOS` says which scenarios each figure draws or
judges, and :func:`pipeflow.paper.run_scenarios` computes every distinct
simulation of a selection once.

The integration settings are pinned here, not taken from the
:class:`~pipeflow.Simulation` defaults (which may change for accuracy):
Δt = :data:`DT` and the paper's scheme (:data:`SCHEME`: average-acceleration Newmark, α = 1/4,
δ = 1/2, eqs. 5–9, one solve per step) and the
``"paper"`` formulation of the fluid terms (:data:`FORMULATION`).

The controlled response depends on the time step at a fixed weighting
parameter Q*/W (the control law (21) contains K̂⁻¹), so every Q*/W quoted
here is quoted with its Δt. All values are SI: m, s, m/s, N·m, Hz.

Where the paper is silent
-------------------------
* Initial disturbance (Figs 2–9): the static tip-loaded shape at v = 0 with
  tip displacement :data:`INITIAL_TIP` = 0.05 m, released at rest.
* Base excitation (Figs 10–13): white Gaussian acceleration with standard
  deviation :data:`BASE_STD` [m/s²] and seed :data:`BASE_SEED`; the pipe
  starts straight and at rest.
* Cost scale: the cost J of eq. (15) carries the units of Q* and W; only
  Q*/W is given, so W = 1 is used.
* Fluid terms under large rotation: the ``"paper"`` formulation.

References
----------
.. [1] Y.-H. Lin and Y.-K. Tsai (1997), "Non-linear active vibration control
   of a cantilever pipe conveying fluid", J. Sound Vib., Section 4,
   Figs 2–13.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, NamedTuple, cast

import numpy as np

from pipeflow.model import Control, Pipe
from pipeflow.simulation import SCHEMES, Simulation
from pipeflow.spectral import random_base_acceleration

__all__ = [
    "BASE_SEED",
    "BASE_STD",
    "BIFURCATION_DURATION",
    "BIFURCATION_FORMULATIONS",
    "BIFURCATION_ITERATIONS",
    "BIFURCATION_SPEEDS",
    "COST_Q_OVER_W",
    "CYCLE_INSTANTS",
    "DISTURBANCES",
    "DISTURBANCE_WEIGHTS",
    "DT",
    "DURATION",
    "FIG6_LOCATIONS",
    "FIG6_Q_OVER_W",
    "FIG8_WEIGHTS",
    "FIG11_WEIGHTS",
    "FIGURE_DURATIONS",
    "FIGURE_SCENARIOS",
    "FLOW_SPEED",
    "FLOW_SPEED_STABLE",
    "FORMULATION",
    "GRAVITY_GAMMAS",
    "SCHEME",
    "SENSITIVITY_TIPS",
    "WEIGHTING",
    "INITIAL_TIP",
    "LIMIT_CYCLE_DURATION",
    "LIMIT_CYCLE_WINDOW",
    "LOCATIONS",
    "MID_SPAN",
    "PEAK_MOMENT_LIMIT",
    "SCENARIOS",
    "SPECTRUM_DURATION",
    "Case",
    "Scenario",
    "base_acceleration",
    "base_scenario",
    "bifurcation_scenario",
    "cost_scenario",
    "disturbance_scenario",
    "limit_cycle_scenario",
    "location_scenario",
    "paper_pipe",
    "simulation",
    "weight_scenario",
]

# --------------------------------------------------------------------------------------
# The captions' values
# --------------------------------------------------------------------------------------

#: Post-critical flow speed of Figs 2, 4–13 [m/s].
FLOW_SPEED = 22.0
#: Sub-critical flow speed of Fig 3 [m/s].
FLOW_SPEED_STABLE = 18.0
#: Integration time step Δt [s] (all figures).
DT = 1e-3
#: Simulated time [s] (Figs 2, 3, 6–12).
DURATION = 0.9
#: Actuator locations x/L of Figs 2 and 3.
LOCATIONS = (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0)
#: Weighting parameter Q*/W of Figs 2 and 3.
COST_Q_OVER_W = 1.0
#: Actuator locations x/L of Figs 6 and 7.
FIG6_LOCATIONS = (0.2, 0.4, 0.5, 0.7)
#: Weighting parameter Q*/W of Figs 6 and 7.
FIG6_Q_OVER_W = 6.0
#: Weighting parameters Q*/W of Figs 8 and 9 (the caption lists 1, 2, 4, 5; the text
#: adds Q*/W = 6 and discusses 5 and 6 together).
FIG8_WEIGHTS = (1.0, 2.0, 4.0, 5.0, 6.0)
#: Weighting parameters Q*/W of Figs 11–13.
FIG11_WEIGHTS = (1.0, 2.0, 6.0)
#: Actuator location x/L of Figs 8–13.
MID_SPAN = 0.5
#: Initial tip displacement [m] of the static start shape (an assumption).
INITIAL_TIP = 0.05
#: Standard deviation of the white base acceleration [m/s²] (an assumption: the paper
#: gives no level).
BASE_STD = 1.0
#: Seed of :func:`numpy.random.default_rng` for the base acceleration (an assumption).
BASE_SEED = 1997
#: Length of the base-excited records used for the spectra of Fig 13 [s] (the paper's
#: 0.9 s gives too coarse a spectrum; Figs 10–12 keep 0.9 s).
SPECTRUM_DURATION = 10.0
#: Simulated time [s] of the uncontrolled run from which Figs 4–5 take their last cycle.
LIMIT_CYCLE_DURATION = 2.0
#: Number of instants drawn in one cycle (Figs 4–5).
CYCLE_INSTANTS = 10
#: Final stretch [s] of the uncontrolled base-excited record whose zero crossings give
#: the limit-cycle frequency of statement (11) (:func:`pipeflow.analysis.limit_cycle`).
LIMIT_CYCLE_WINDOW = 3.0
#: Weighting parameters Q*/W of statements (8) and (9) ("Q*/W = 5 and 6", text of Figs 8–9).
DISTURBANCE_WEIGHTS = (5.0, 6.0)
#: Initial tip displacements [m] scanned for statement (9).
DISTURBANCES = (0.02, 0.03, 0.04, 0.05, 0.06, 0.07, 0.08, 0.09, 0.10)
#: Initial tip displacements [m] of the report's sensitivity runs (the paper gives none; the
#: figures use :data:`INITIAL_TIP`): the smallest and largest of statement (9)'s scan.
SENSITIVITY_TIPS = (DISTURBANCES[0], DISTURBANCES[-1])
#: Peak control moment of statement (9) [N·m].
PEAK_MOMENT_LIMIT = 0.04
#: The numerical scheme of every reproduction run: the paper's own ("paper"
#: formulation, average-acceleration Newmark, one lagged solve per step), pinned here
#: whatever the defaults of :class:`pipeflow.Simulation` are.
SCHEME = "paper"
#: The paper's state weight of (15): Q*·I over every nodal DOF.
WEIGHTING = "nodal"
#: Formulation of the fluid terms under large rotation (the paper scheme's).
FORMULATION = SCHEMES[SCHEME]["formulation"]

# Beyond the paper: the bifurcation diagram of the post-critical limit cycle.

#: Flow speeds [m/s] of the bifurcation diagram, all above the critical speed.
BIFURCATION_SPEEDS = (21.8, 22.0, 22.5, 23.0, 24.0)
#: Length [s] of each bifurcation run.
BIFURCATION_DURATION = 10.0
#: Scheme of the bifurcation runs (beyond the paper): the accurate default (generalized-α,
#: Newton corrector), with the formulation chosen per curve.
BIFURCATION_SCHEME = "custom"
#: Newton passes per step of the bifurcation runs (the accurate scheme's).
BIFURCATION_ITERATIONS = SCHEMES["accurate"]["iterations"]
#: Formulations compared in the bifurcation diagram.
BIFURCATION_FORMULATIONS = ("paper", "consistent")

# Beyond the paper: gravity.

#: γ of the β–u stability map of a vertical pipe (Païdoussis 1998, Fig. 3.45): standing
#: (γ < 0), horizontal (γ = 0) and hanging (γ > 0).
GRAVITY_GAMMAS = (-10.0, 0.0, 10.0, 100.0)


# --------------------------------------------------------------------------------------
# Runs
# --------------------------------------------------------------------------------------


class Case(NamedTuple):
    """The key of one run within a scenario.

    Attributes
    ----------
    flow_speed : float
        Flow speed v [m/s].
    location : float or None
        Actuator location x/L (None: uncontrolled).
    q_over_w : float or None
        Weighting parameter Q*/W at Δt = :data:`DT` (None: uncontrolled).
    initial_tip : float
        Tip displacement of the static start shape [m] (0: straight, at rest).
    """

    flow_speed: float = FLOW_SPEED
    location: float | None = None
    q_over_w: float | None = None
    initial_tip: float = INITIAL_TIP

    @property
    def controlled(self) -> bool:
        """True if the run has an actuator."""
        return self.location is not None


#: A family of runs: structured key -> simulation.
Scenario = dict[Case, Simulation]


def paper_pipe(pipe: Pipe | None = None) -> Pipe:
    """`pipe`, or the pipe of §4 (:meth:`pipeflow.Pipe.lin_tsai_1997`) when None."""
    return Pipe.lin_tsai_1997() if pipe is None else pipe


def simulation(pipe: Pipe, case: Case, duration: float, *, base_acceleration: np.ndarray | None = None,
               **changes: Any) -> Simulation:
    """The :class:`~pipeflow.Simulation` of `case` with the paper's integration settings.

    Parameters
    ----------
    pipe : Pipe
    case : Case
        Flow speed, actuator (x/L, Q*/W; control law (21) with W = 1) and the
        initial tip displacement.
    duration : float
        Simulated time [s].
    base_acceleration : ndarray (N + 1,), optional
        Transverse base acceleration [m/s²] (Figs 10–13).
    **changes
        Other :class:`~pipeflow.Simulation` arguments (the bifurcation runs change
        ``formulation`` and ``iterations``).

    Returns
    -------
    pipeflow.Simulation
        Δt = :data:`DT`, the paper's scheme (:data:`SCHEME`) and its nodal control weights
        (:data:`WEIGHTING`), unless changed.
    """
    control = None
    if case.location is not None:
        # a controlled case without Q*/W is refused by Control (the core names the value)
        control = Control(actuators=(case.location,), q_over_w=cast(float, case.q_over_w), weighting=WEIGHTING)
    options: dict[str, Any] = dict(dt=DT, initial_tip_displacement=case.initial_tip, scheme=SCHEME, control=control,
                   base_acceleration=base_acceleration)
    options.update(changes)
    return Simulation(pipe, case.flow_speed, duration, **options)


def base_acceleration(duration: float) -> np.ndarray:
    """The random base acceleration of Figs 10–13 [m/s²], one sample per step of `duration` s.

    White Gaussian, standard deviation :data:`BASE_STD`, seed :data:`BASE_SEED`
    (:func:`pipeflow.random_base_acceleration`): the same seed and length give the
    same record, so runs of equal length share it.
    """
    return random_base_acceleration(duration, DT, std=BASE_STD, seed=BASE_SEED)


def cost_scenario(pipe: Pipe, flow_speed: float, duration: float = DURATION, *,
                  locations: Sequence[float] = LOCATIONS, q_over_w: float = COST_Q_OVER_W,
                  initial_tip: float = INITIAL_TIP) -> Scenario:
    """Figs 2–3: one actuator at each of `locations`, Q*/W = `q_over_w`, at `flow_speed`."""
    cases = [Case(float(flow_speed), float(x), float(q_over_w), float(initial_tip)) for x in locations]
    return {c: simulation(pipe, c, duration) for c in cases}


def limit_cycle_scenario(pipe: Pipe, duration: float = LIMIT_CYCLE_DURATION) -> Scenario:
    """Figs 4–5: the uncontrolled run at 22 m/s from which one limit cycle is drawn."""
    case = Case(FLOW_SPEED)
    return {case: simulation(pipe, case, duration)}


def location_scenario(pipe: Pipe, duration: float = DURATION) -> Scenario:
    """Figs 6–7: uncontrolled, and x/L = 0.2, 0.4, 0.5, 0.7 at Q*/W = 6, 22 m/s."""
    cases = [Case(FLOW_SPEED)] + [Case(FLOW_SPEED, x, FIG6_Q_OVER_W) for x in FIG6_LOCATIONS]
    return {c: simulation(pipe, c, duration) for c in cases}


def weight_scenario(pipe: Pipe, duration: float = DURATION) -> Scenario:
    """Figs 8–9: uncontrolled, and Q*/W = 1, 2, 4, 5, 6 at x/L = 0.5, 22 m/s."""
    cases = [Case(FLOW_SPEED)] + [Case(FLOW_SPEED, MID_SPAN, q) for q in FIG8_WEIGHTS]
    return {c: simulation(pipe, c, duration) for c in cases}


def disturbance_scenario(pipe: Pipe, duration: float = DURATION) -> Scenario:
    """Statement (9): Q*/W = 5 and 6 at x/L = 0.5 from each initial tip displacement of
    :data:`DISTURBANCES` (22 m/s)."""
    cases = [Case(FLOW_SPEED, MID_SPAN, q, d) for d in DISTURBANCES for q in DISTURBANCE_WEIGHTS]
    return {c: simulation(pipe, c, duration) for c in cases}


def base_scenario(pipe: Pipe, duration: float = DURATION) -> Scenario:
    """Figs 11–13: from rest under the base acceleration of Fig 10, uncontrolled and
    Q*/W = 1, 2, 6 at x/L = 0.5, 22 m/s."""
    a = base_acceleration(duration)
    cases = [Case(FLOW_SPEED, initial_tip=0.0)] + [Case(FLOW_SPEED, MID_SPAN, q, 0.0) for q in FIG11_WEIGHTS]
    return {c: simulation(pipe, c, duration, base_acceleration=a) for c in cases}


def bifurcation_scenario(pipe: Pipe, duration: float = BIFURCATION_DURATION, *,
                         formulation: str = FORMULATION) -> Scenario:
    """Beyond the paper: uncontrolled limit cycles at :data:`BIFURCATION_SPEEDS`, with
    :data:`BIFURCATION_ITERATIONS` corrector passes (see :func:`pipeflow.analysis.bifurcation`)."""
    from pipeflow.analysis import bifurcation_simulations

    numerics = {**SCHEMES["accurate"], "formulation": formulation}
    sims = bifurcation_simulations(pipe, BIFURCATION_SPEEDS, duration=duration, dt=DT,
                                   initial_tip_displacement=INITIAL_TIP, scheme=BIFURCATION_SCHEME, **numerics)
    return {Case(float(np.asarray(s.flow_speed))): s for s in sims}


def hanging_control_scenario(pipe: Pipe, duration: float = DURATION) -> Scenario:
    """Beyond the paper: `pipe` (the paper's pipe hanging, in :func:`pipeflow.paper.reproduce.reproduce`)
    5 % above its own critical speed, uncontrolled and under the control of Figs 6–7
    (x/L = 0.5, Q*/W = 6, the paper's nodal weights), with the accurate default numerics as
    every "beyond the paper" run; the static start carries the weight."""
    from pipeflow.linear import flutter

    v = round(1.05 * flutter(pipe).flow_speed, 2)
    cases = [Case(v), Case(v, MID_SPAN, FIG6_Q_OVER_W)]
    return {c: simulation(pipe, c, duration, scheme="accurate") for c in cases}


def _bifurcation(formulation: str) -> Callable[[Pipe, float], Scenario]:
    return lambda pipe, duration: bifurcation_scenario(pipe, duration, formulation=formulation)


#: Scenario name -> (builder ``(pipe, duration) -> Scenario``, default duration [s]).
SCENARIOS: dict[str, tuple[Callable[[Pipe, float], Scenario], float]] = {
    "cost_22": (lambda pipe, duration: cost_scenario(pipe, FLOW_SPEED, duration), DURATION),
    "cost_18": (lambda pipe, duration: cost_scenario(pipe, FLOW_SPEED_STABLE, duration), DURATION),
    "limit_cycle": (limit_cycle_scenario, LIMIT_CYCLE_DURATION),
    "locations": (location_scenario, DURATION),
    "weights": (weight_scenario, DURATION),
    "disturbances": (disturbance_scenario, DURATION),
    "base": (base_scenario, DURATION),
    **{f"bifurcation_{f}": (_bifurcation(f), BIFURCATION_DURATION) for f in BIFURCATION_FORMULATIONS},
    "hanging_control": (hanging_control_scenario, DURATION),
}

#: Figure -> the scenarios it draws or judges (run at the figure's duration).
FIGURE_SCENARIOS: dict[str, tuple[str, ...]] = {
    "fig2": ("cost_22",),
    "fig3": ("cost_18", "cost_22"),
    "fig4": ("limit_cycle",),
    "fig5": ("limit_cycle",),
    "fig6": ("locations",),
    "fig7": ("locations",),
    "fig8": ("weights",),
    "fig9": ("weights", "disturbances"),
    "fig10": (),
    "fig11": ("base",),
    "fig12": ("base",),
    "fig13": ("base",),
}

#: Figure -> its default simulated time [s].
FIGURE_DURATIONS: dict[str, float] = {
    **{name: DURATION for name in FIGURE_SCENARIOS},
    "fig4": LIMIT_CYCLE_DURATION,
    "fig5": LIMIT_CYCLE_DURATION,
    "fig13": SPECTRUM_DURATION,
}
