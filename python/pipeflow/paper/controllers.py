"""Beyond the paper: the paper's law (21) against LQR and the best two-actuator placement.

At each of :data:`CONTROLLER_SPEEDS` three controllers act on the non-linear pipe (the
accurate default numerics, Δt = :data:`~pipeflow.paper.settings.DT`):

- **paper (21)**: the instantaneous optimal law at x/L = 0.5 with Q*/W =
  :data:`CONTROLLER_Q_OVER_W` (the weights of Figs 6–7);
- **LQR**: :func:`pipeflow.lqr` at x/L = 0.5 with Q = I on the displacements and R chosen
  (Brent's method on log₁₀ R, to :data:`PEAK_RTOL`) so that its peak moment from the paper's
  0.05 m disturbance equals the paper law's: the two are compared at equal actuator effort
  (where no R in :data:`LOG_R_RANGE` reaches it, the nearest end, with a note);
- **two actuators**: law (21) with the same weights at the pair of nodes with the least
  cost (15) over 0.9 s, every pair tried (:func:`pipeflow.place_actuators`' exhaustive
  search).

Each is reported with the paper's cost (15) (the same weights for all three), the peak
moment and the settling time (2 % band) of the 0.9 s run from the 0.05 m disturbance, and
the RMS of the tip w under the paper's random base excitation
(:func:`~pipeflow.paper.settings.base_acceleration`) over :data:`RMS_DURATION` from rest.
Every number is computed from the runs of :func:`compare_controllers`; the figure
(:func:`pipeflow.paper.figures.draw_controllers`) only draws them.
"""

from __future__ import annotations

import itertools
import math
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from pipeflow.model import Control, Pipe
from pipeflow.paper import settings

__all__ = ["CONTROLLER_SPEEDS", "CONTROLLER_Q_OVER_W", "RMS_DURATION", "PEAK_RTOL", "ControllerRow",
           "ControllerComparison", "compare_controllers"]

#: Flow speeds of the comparison [m/s]: below, at and above the paper's 22 m/s.
CONTROLLER_SPEEDS: tuple[float, ...] = (18.0, 22.0, 24.0)
#: Q*/W of the paper's law (Figs 6–7) and of the cost (15) of every controller.
CONTROLLER_Q_OVER_W = 6.0
#: Length of the random base-excitation runs [s].
RMS_DURATION = 2.0
#: Relative tolerance of the LQR's peak moment against the paper law's.
PEAK_RTOL = 1e-3
#: The range of log₁₀ R searched for the LQR's peak moment.
LOG_R_RANGE = (0.0, 6.0)
#: The names of the controllers, in the order of the report.
CONTROLLERS = ("paper (21)", "LQR", "two actuators")


@dataclass(frozen=True)
class ControllerRow:
    """One controller at one flow speed.

    Attributes
    ----------
    flow_speed : float
        v [m/s].
    controller : str
        ``"paper (21)"``, ``"LQR"`` or ``"two actuators"``.
    actuators : tuple of float
        Positions x/L.
    cost : float
        The paper's cost (15) of the 0.9 s run.
    peak_moment : float
        max |F| of that run [N·m].
    settling_time : float
        When |tip w| stays within 2 % of the 0.05 m disturbance [s] (inf: not within 0.9 s).
    tip_rms : float
        RMS of the tip w under the random base excitation [m].
    """

    flow_speed: float
    controller: str
    actuators: tuple[float, ...]
    cost: float
    peak_moment: float
    settling_time: float
    tip_rms: float


@dataclass(frozen=True)
class ControllerComparison:
    """The comparison's numbers and what its figure draws.

    Attributes
    ----------
    rows : list of ControllerRow
        By flow speed, then controller.
    lqr_r : dict
        Flow speed -> the LQR's R.
    notes : dict
        Flow speed -> why the LQR's peak could not be matched, where it could not.
    responses : dict
        (flow speed, controller) -> (t [s], tip w [m]) of the 0.9 s run.
    """

    rows: list[ControllerRow]
    lqr_r: dict[float, float]
    notes: dict[float, str]
    responses: dict[tuple[float, str], tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]] = field(repr=False)


def _options() -> dict[str, Any]:
    return dict(dt=settings.DT, initial_tip_displacement=settings.INITIAL_TIP, record=("tip", "control_input"))


def compare_controllers(pipe: Pipe, speeds: tuple[float, ...] = CONTROLLER_SPEEDS, *,
                        progress: bool = False) -> ControllerComparison:
    """Runs the comparison (see the module docs).

    Parameters
    ----------
    pipe : Pipe
        The pipe (the paper's, 10 elements).
    speeds : tuple of float, optional
        Flow speeds [m/s].
    progress : bool, optional
        Progress bars of the sweeps.

    Returns
    -------
    ControllerComparison
        The rows, the LQR weights and the responses.
    """
    from scipy.optimize import brentq

    from pipeflow._data import settling_time
    from pipeflow.design import lqr
    from pipeflow.errors import NumericalWarning
    from pipeflow.simulation import Simulation
    from pipeflow.sweep import FailedCase, sweep

    paper_law = Control((settings.MID_SPAN,), q_over_w=CONTROLLER_Q_OVER_W)
    nodes = [k / pipe.n_elements for k in range(1, pipe.n_elements + 1)]
    pairs = list(itertools.combinations(nodes, 2))
    rows: list[ControllerRow] = []
    lqr_r: dict[float, float] = {}
    notes: dict[float, str] = {}
    responses: dict[tuple[float, str], tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]] = {}
    for v in speeds:
        def run(control: Control, v: float = v) -> Any:
            return Simulation(pipe, v, settings.DURATION, control=control, **_options()).run()

        reference = run(paper_law)
        peak = float(np.abs(reference.control_input).max())

        def lqr_law(log_r: float, v: float = v) -> Control:
            return lqr(pipe, v, (settings.MID_SPAN,), q=1.0, r=10.0**log_r, dt=settings.DT,
                       q_over_w=CONTROLLER_Q_OVER_W)

        def excess(log_r: float, peak: float = peak) -> float:
            return float(np.abs(run(lqr_law(log_r)).control_input).max()) / peak - 1.0

        lo, hi = LOG_R_RANGE
        e_lo, e_hi = excess(lo), excess(hi)
        if e_hi > 0:  # even the least-effort stabilising LQR (R → ∞) needs a larger peak
            log_r, notes[v] = hi, "LQR's least peak (R → ∞) exceeds the paper law's"
        elif e_lo < 0:
            log_r, notes[v] = lo, "no LQR in the range of R reaches the paper law's peak"
        else:
            log_r = brentq(excess, lo, hi, xtol=2 * PEAK_RTOL, rtol=1e-12)
        lqr_r[v] = 10.0**log_r
        best_lqr = lqr_law(log_r)
        lqr_run = run(best_lqr)
        # the best pair by cost (15), every pair in one sweep
        cases = [Simulation(pipe, v, settings.DURATION, control=Control(p, q_over_w=CONTROLLER_Q_OVER_W),
                            **_options()) for p in pairs]
        with warnings.catch_warnings():
            # a poor pair may trip a diagnostic (e.g. at 22 m/s, x/L = 0.1 and 1.0): it is
            # then left out (its result is not a success), not warned about
            warnings.simplefilter("ignore", NumericalWarning)
            warnings.simplefilter("ignore", RuntimeWarning)  # unconverged corrector steps
            pair_runs = sweep(cases, progress=progress)
        costs = [math.inf if isinstance(r, FailedCase) or not r.success else r.cost for r in pair_runs]
        i_best = int(np.argmin(costs))
        two = Control(pairs[i_best], q_over_w=CONTROLLER_Q_OVER_W)
        laws = {"paper (21)": (paper_law, reference), "LQR": (best_lqr, lqr_run), "two actuators": (two, pair_runs[i_best])}
        # the tip RMS under the paper's random base excitation, from rest
        ag = settings.base_acceleration(RMS_DURATION)
        noisy = sweep([Simulation(pipe, v, RMS_DURATION, control=c, dt=settings.DT, initial_tip_displacement=0.0,
                                  base_acceleration=ag, record=("tip",)) for c, _ in laws.values()], progress=progress)
        for (name, (control, res)), rms_run in zip(laws.items(), noisy, strict=True):
            w = res.tip[:, 1]
            rms = math.nan if isinstance(rms_run, FailedCase) else float(np.sqrt(np.mean(rms_run.tip[:, 1] ** 2)))
            rows.append(ControllerRow(v, name, tuple(control.actuators), float(res.cost),
                                      float(np.abs(res.control_input).max()), float(settling_time(res.t, w)), rms))
            responses[v, name] = (res.t, w)
    return ControllerComparison(rows, lqr_r, notes, responses)
