"""What the figures of §4 draw, derived from computed runs (no simulation here).

Each function takes the runs of one scenario (:class:`~pipeflow.paper.runs.ScenarioRuns`
or any mapping Case -> result) and returns plain data: the cost curve of
Figs 2–3, the limit cycle of Figs 4–5, the per-run summaries of Figs 6–13,
the spectra of Fig 13. The figures draw this data and the claims judge it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, cast

import numpy as np

from pipeflow.analysis import upward_crossings
from pipeflow.errors import DivergenceError
from pipeflow.linear import flutter
from pipeflow.model import Pipe
from pipeflow.paper.settings import (
    BASE_SEED,
    BASE_STD,
    CYCLE_INSTANTS,
    DT,
    Case,
    base_acceleration,
)
from pipeflow.spectral import peak_frequency, spectrum
from pipeflow.sweep import FailedCase

__all__ = [
    "base_record",
    "cost_curve",
    "crossing_range",
    "failures",
    "max_abs",
    "one_cycle",
    "rms",
    "spectra",
    "successes",
    "summary",
    "zero_crossings",
]


def rms(x: np.ndarray) -> float:
    """Root mean square of `x` (NaN when empty)."""
    x = np.asarray(x)
    return float(np.sqrt(np.mean(np.square(x)))) if x.size else math.nan


def max_abs(x: np.ndarray) -> float:
    """max |x| (NaN when empty)."""
    x = np.asarray(x)
    return float(np.max(np.abs(x))) if x.size else math.nan


def successes(runs: Mapping[Case, Any]) -> dict[Case, Any]:
    """The successful runs of `runs` (Case -> SimulationResult), in order."""
    return {c: r for c, r in runs.items() if not isinstance(r, FailedCase)}


def failures(runs: Mapping[Case, Any]) -> dict[Case, str]:
    """Case -> message of every failed run of `runs` (``"DivergenceError: …"`` style for
    failures other than a divergence), in order."""
    out = {}
    for c, r in runs.items():
        if isinstance(r, FailedCase):
            out[c] = r.message if r.error_type == "DivergenceError" else f"{r.error_type}: {r.message}"
    return out


def summary(runs: Mapping[Case, Any]) -> dict[Case, dict[str, float]]:
    """Per successful run: RMS tip w [m], peak |F| [N·m] and the cost J of eq. (15)."""
    return {c: dict(tip_rms=rms(r.tip_displacement), peak_moment=max_abs(r.control_input), cost=r.cost)
            for c, r in successes(runs).items()}


def cost_curve(runs: Mapping[Case, Any], *, duration: float) -> dict[str, Any]:
    """Control cost J (eq. 15) against actuator location (Figs 2, 3).

    Parameters
    ----------
    runs : mapping Case -> result
        One actuator location per case, same flow speed and Q*/W
        (:func:`~pipeflow.paper.settings.cost_scenario`).
    duration : float
        Simulated time of the runs [s].

    Returns
    -------
    dict
        ``locations`` (x/L), ``cost`` (NaN for a failed case), ``diverged``
        (``{x/L: message}``), ``flow_speed`` [m/s], ``q_over_w``, ``dt`` [s] and
        ``duration`` [s].
    """
    cases = list(runs)
    failed = failures(runs)
    costs = [math.nan if c in failed else runs[c].cost for c in cases]
    return dict(locations=np.array([c.location for c in cases], dtype=float), cost=np.asarray(costs, dtype=float),
                diverged={float(cast(float, c.location)): m for c, m in failed.items()},  # a cost sweep: all placed
                flow_speed=float(cases[0].flow_speed) if cases else math.nan,
                q_over_w=math.nan if not cases or cases[0].q_over_w is None else float(cases[0].q_over_w),
                dt=DT, duration=float(duration))


def zero_crossings(x: np.ndarray, values: np.ndarray) -> list[float]:
    """Interior positions [m] where a nodal quantity changes sign (root excluded),
    linearly interpolated between nodes."""
    out = []
    for j in range(1, x.size - 1):
        a, b = values[j], values[j + 1]
        if a == 0.0:
            out.append(float(x[j]))
        elif a * b < 0.0:
            out.append(float(x[j] + a * (x[j + 1] - x[j]) / (a - b)))
    return out


def crossing_range(crossings: list[list[float]], length: float) -> tuple[float, float, int]:
    """(min, max) of all zero crossings as x/L, and how many instants have one."""
    flat = [c for cs in crossings for c in cs]
    if not flat:
        return math.nan, math.nan, 0
    return min(flat) / length, max(flat) / length, sum(1 for cs in crossings if cs)


def one_cycle(runs: Mapping[Case, Any], pipe: Pipe, *, duration: float) -> dict[str, Any]:
    """Figs 4–5: the shapes w(x), θ(x) at :data:`CYCLE_INSTANTS` instants of the last cycle.

    The cycle runs between the last two upward crossings of the tip w
    (:func:`pipeflow.analysis.upward_crossings`); a record shorter than a cycle
    uses the linear flutter period at its end. The direction of motion is the sign
    of the tip velocity.

    Parameters
    ----------
    runs : mapping Case -> result
        The uncontrolled run (:func:`~pipeflow.paper.settings.limit_cycle_scenario`).
    pipe : Pipe
    duration : float
        Its simulated time [s].

    Raises
    ------
    pipeflow.DivergenceError
        The run diverged (nothing to draw).
    """
    ((case, res),) = runs.items()
    if isinstance(res, FailedCase):
        raise DivergenceError(f"Figs 4-5: the uncontrolled run diverged: {res.message}")
    t, w = res.t, res.tip_displacement
    tc = upward_crossings(t, w)
    if tc.size >= 2:
        t0, t1 = tc[-2], tc[-1]
    else:  # horizon shorter than a cycle: use the linear flutter period at the end
        period = 1.0 / flutter(pipe).frequency
        t1 = t[-1]
        t0 = max(t[0], t1 - period)
    instants = np.linspace(t0, t1, CYCLE_INSTANTS + 1)[:-1]
    k = np.unique(np.clip(np.searchsorted(t, instants), 0, t.size - 1))
    x = res.x
    shape_w = res.displacement[k, :, 1]
    shape_theta = res.displacement[k, :, 2]
    direction = np.where(res.velocity[k, -1, 1] < 0.0, -1, 1)
    cross_w = [zero_crossings(x, s) for s in shape_w]
    cross_theta = [zero_crossings(x, s) for s in shape_theta]
    lo, hi, _ = crossing_range(cross_w, pipe.length)
    tlo, thi, _ = crossing_range(cross_theta, pipe.length)
    return dict(x=x, t=t[k], w=shape_w, theta=shape_theta, direction=direction, zero_crossings_w=cross_w,
                zero_crossings_theta=cross_theta, cycle_start=float(t0), cycle_end=float(t1),
                frequency=float(1.0 / (t1 - t0)), flow_speed=float(case.flow_speed), dt=DT, duration=float(duration),
                amplitude=float(np.max(np.abs(w[t >= t0]))), w_crossing_range_x_over_L=(lo, hi),
                theta_crossing_range_x_over_L=(tlo, thi))


def base_record(duration: float) -> dict[str, Any]:
    """Fig 10: the base acceleration record of Figs 11–13 and its times."""
    a = base_acceleration(duration)
    return dict(t=DT * np.arange(a.size), base_acceleration=a, std=BASE_STD, seed=BASE_SEED,
                sample_std=float(np.std(a)))


def spectra(runs: Mapping[Case, Any], *, fmin: float = 1.0) -> tuple[dict[Case, Any], dict[Case, float]]:
    """Fig 13: Welch spectrum of the tip w of every successful run and its peak frequency
    [Hz] above `fmin` (:func:`pipeflow.spectrum`, :func:`pipeflow.spectral.peak_frequency`)."""
    specs = {c: spectrum(r) for c, r in successes(runs).items()}
    return specs, {c: peak_frequency(s, fmin=fmin) for c, s in specs.items()}
