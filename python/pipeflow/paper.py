"""The figures and claims of Lin & Tsai (1997), Section 4, regenerated.

Every figure of the paper's Section 4 has one function here,
``figure_2`` … ``figure_13``. Each function builds its inputs from the
captions (the constants below), runs :func:`pipeflow.simulate`, draws with
:mod:`pipeflow.plots`, and returns a :class:`FigureResult` holding the
matplotlib figure, the computed data and the claims of Section 4 that the
figure supports, each marked reproduced or not with its numbers.
:data:`FIGURES` maps ``"fig2"`` … ``"fig13"`` to the functions;
:func:`pipeflow.report.reproduce` runs them and writes a report.

The controlled response depends on the time step at a fixed weighting
parameter Q*/W (the control law (21) contains K̂⁻¹), so every Q*/W quoted
here is quoted with its Δt. All values are SI: m, s, m/s, N·m, Hz.

Where the paper is silent
-------------------------
* Initial disturbance (Figs 2–9): the static tip-loaded shape at v = 0 with
  tip displacement :data:`INITIAL_TIP` = 0.05 m, released at rest
  (:func:`pipeflow.simulate`).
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

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from pipeflow.errors import DivergenceError
from pipeflow.linear import flutter
from pipeflow.model import Control, Pipe
from pipeflow.simulate import simulate
from pipeflow.spectral import peak_frequency, random_base_acceleration, spectrum

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from pipeflow.results import SimulationResult

__all__ = [
    "BASE_SEED",
    "BASE_STD",
    "CLAIM_TEXT",
    "DISTURBANCES",
    "DT",
    "DURATION",
    "FIG6_LOCATIONS",
    "FIG6_Q_OVER_W",
    "FIG8_WEIGHTS",
    "FIG11_WEIGHTS",
    "FIGURES",
    "FLOW_SPEED",
    "FLOW_SPEED_STABLE",
    "FORMULATION",
    "INITIAL_TIP",
    "LIMIT_CYCLE_DURATION",
    "LOCATIONS",
    "MID_SPAN",
    "SPECTRUM_DURATION",
    "Claim",
    "FigureResult",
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
    "limit_cycle_frequency",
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
#: Initial tip displacements [m] scanned for claim (d).
DISTURBANCES = (0.02, 0.03, 0.04, 0.05, 0.06, 0.07, 0.08, 0.09, 0.10)
#: Peak control moment of claim (d) [N·m].
PEAK_MOMENT_LIMIT = 0.04
#: Formulation of the fluid terms under large rotation (an assumption).
FORMULATION = "paper"

#: The claims of Section 4, by id, as tested.
CLAIM_TEXT = {
    "a": "x/L = 0.5 has the lowest control cost at 22 m/s (Fig 2, Q*/W = 1, Δt = 1 ms).",
    "a6": "At Q*/W = 6 (Δt = 1 ms) the actuator at mid-span (x/L = 0.5) gives the smallest "
    "tip response of x/L = 0.2, 0.4, 0.5, 0.7 (Fig 6, RMS of the tip w).",
    "b": "The cost varies more with actuator location at 22 m/s than at 18 m/s "
    "(max/min cost ratio over x/L = 0.1 … 1.0; Figs 2–3, Q*/W = 1, Δt = 1 ms).",
    "c": "With Q*/W = 5 and 6 (Δt = 1 ms) the vibration is virtually eliminated after 0.3 s: "
    "|tip w| < 5 % of its initial value for t ≥ 0.3 s (Fig 8).",
    "d": "With Q*/W = 5 and 6 (Δt = 1 ms) the peak control moment |F| is below 0.04 N·m (Fig 9).",
    "e": "Q*/W = 1 uses less control than Q*/W = 6 at first (max |F| for t ≤ 0.1 s) and more "
    "later (max |F| for t > 0.3 s) (Fig 9, Δt = 1 ms).",
    "f": "The spectra of the tip response under random base excitation peak near 10 Hz, the "
    "fluttering second mode (Fig 13).",
    "g": "Control (Q*/W = 1, 2, 6, Δt = 1 ms, x/L = 0.5) lowers the RMS tip response under random "
    "base excitation (Figs 11, 13).",
    "g10": "As (g), over the long record used for the spectra (Fig 13).",
    "h": "The pipe vibrates as a travelling wave: the zero crossing of w moves along the pipe "
    "during one cycle (Figs 4–5).",
}


# --------------------------------------------------------------------------------------
# Results
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Claim:
    """One claim of the paper's Section 4, checked against a simulation.

    Attributes
    ----------
    id : str
        Short identifier, ``"a"`` … ``"h"`` (see :data:`CLAIM_TEXT`).
    text : str
        The claim, with its settings (flow speed, Q*/W with Δt, x/L).
    reproduced : bool
        True if the explicit criterion holds in pipeflow's simulation.
    numbers : dict
        The quantities the criterion compares (SI units in the keys).
    """

    id: str
    text: str
    reproduced: bool
    numbers: dict[str, Any] = field(default_factory=dict)


@dataclass
class FigureResult:
    """What a ``figure_N`` function returns.

    Attributes
    ----------
    figure : matplotlib.figure.Figure
        The drawn figure.
    data : dict
        The data drawn, plus derived quantities (costs, zero crossings, …).
    claims : list of Claim
        The Section 4 claims this figure supports (possibly empty).
    """

    figure: Figure
    data: dict[str, Any]
    claims: list[Claim] = field(default_factory=list)


def _claim(cid: str, reproduced: bool, **numbers: Any) -> Claim:
    clean = {k: (float(v) if isinstance(v, (np.floating, np.integer)) else v) for k, v in numbers.items()}
    return Claim(cid, CLAIM_TEXT[cid], bool(reproduced), clean)


# --------------------------------------------------------------------------------------
# Helpers
# --------------------------------------------------------------------------------------


def _pipe(pipe: Pipe | None) -> Pipe:
    return Pipe.lin_tsai_1997() if pipe is None else pipe


def _axes(ax: Axes | None) -> Axes:
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(6.4, 4.2), layout="constrained")
    return ax


def _qlabel(q: float) -> str:
    return f"Q*/W = {q:g} (Δt = {DT * 1e3:g} ms)"


def _run(pipe: Pipe, flow_speed: float, duration: float, **kwargs: Any) -> tuple[SimulationResult | None, str]:
    """simulate(), with a divergence reported as (None, message) rather than raised."""
    try:
        return simulate(pipe, flow_speed, duration, dt=DT, formulation=FORMULATION, **kwargs), ""
    except DivergenceError as exc:
        return None, str(exc)


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x)))) if x.size else math.nan


def _max_abs(x: np.ndarray) -> float:
    return float(np.max(np.abs(x))) if x.size else math.nan


def cost_sweep(
    pipe: Pipe | None = None,
    flow_speed: float = FLOW_SPEED,
    *,
    locations: Sequence[float] = LOCATIONS,
    q_over_w: float = COST_Q_OVER_W,
    duration: float = DURATION,
    initial_tip_displacement: float = INITIAL_TIP,
) -> dict[str, Any]:
    """Control cost J (eq. 15) against actuator location (Figs 2, 3).

    Returns a dict with ``locations``, ``cost`` (NaN for a diverged case),
    ``diverged`` (``{x/L: message}``), ``flow_speed``, ``q_over_w``, ``dt``.
    A diverged case is reported, never raised.
    """
    pipe = _pipe(pipe)
    costs, diverged = [], {}
    for x in locations:
        res, msg = _run(pipe, flow_speed, duration, initial_tip_displacement=initial_tip_displacement,
                        control=Control([x], q_over_w))
        costs.append(math.nan if res is None else res.cost)
        if res is None:
            diverged[float(x)] = msg
    return dict(locations=np.asarray(locations, dtype=float), cost=np.asarray(costs), diverged=diverged,
                flow_speed=float(flow_speed), q_over_w=float(q_over_w), dt=DT, duration=float(duration))


def _ratio(costs: np.ndarray) -> float:
    c = costs[np.isfinite(costs)]
    return float(c.max() / c.min()) if c.size and c.min() > 0 else math.nan


def _upward_crossings(t: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Times [s] where w crosses its mean upwards (linear interpolation)."""
    if w.size < 3:
        return np.empty(0)
    w = w - w.mean()
    i = np.flatnonzero((w[:-1] < 0.0) & (w[1:] >= 0.0))
    return t[i] - w[i] * (t[i + 1] - t[i]) / (w[i + 1] - w[i])


def limit_cycle_frequency(result: Any, window: float = 3.0) -> float:
    """Frequency [Hz] of the tip response from its upward zero crossings in the last `window` s.

    NaN if fewer than two crossings lie in the window.
    """
    t = np.asarray(result.t)
    w = np.asarray(result.tip_displacement)
    keep = t >= t[-1] - window
    tc = _upward_crossings(t[keep], w[keep])
    if tc.size < 2:
        return math.nan
    return float((tc.size - 1) / (tc[-1] - tc[0]))


def _zero_crossings(x: np.ndarray, values: np.ndarray) -> list[float]:
    """Interior positions [m] where a nodal quantity changes sign (root excluded)."""
    out = []
    for j in range(1, x.size - 1):
        a, b = values[j], values[j + 1]
        if a == 0.0 and j > 0:
            out.append(float(x[j]))
        elif a * b < 0.0:
            out.append(float(x[j] + a * (x[j + 1] - x[j]) / (a - b)))
    return out


# --------------------------------------------------------------------------------------
# Figs 2 and 3: cost versus actuator location
# --------------------------------------------------------------------------------------


def figure_2(pipe: Pipe | None = None, *, duration: float = DURATION, ax: Axes | None = None) -> FigureResult:
    """Fig 2: control cost J against actuator location x/L at 22 m/s, Q*/W = 1, Δt = 1 ms.

    Claim (a): x/L = 0.5 has the lowest cost.
    """
    pipe = _pipe(pipe)
    from pipeflow.plots import plot_cost_vs_location

    data = cost_sweep(pipe, FLOW_SPEED, duration=duration)
    ax = _axes(ax)
    plot_cost_vs_location(data["locations"], data["cost"], ax=ax, label=f"v = {FLOW_SPEED:g} m/s, {_qlabel(1)}")
    ax.set_title(f"Fig 2: cost vs actuator location, v = {FLOW_SPEED:g} m/s")
    costs = data["cost"]
    finite = np.isfinite(costs)
    best = float(data["locations"][np.nanargmin(costs)]) if finite.any() else math.nan
    claim = _claim(
        "a", finite.all() and best == MID_SPAN, best_location=best,
        cost_at_0_5=float(costs[list(LOCATIONS).index(MID_SPAN)]) if MID_SPAN in LOCATIONS else math.nan,
        min_cost=float(np.nanmin(costs)) if finite.any() else math.nan, dt_s=DT, q_over_w=COST_Q_OVER_W,
        duration_s=float(duration),
    )
    return FigureResult(ax.figure, data, [claim])


def figure_3(pipe: Pipe | None = None, *, duration: float = DURATION, ax: Axes | None = None) -> FigureResult:
    """Fig 3: control cost J against actuator location at 18 m/s (Q*/W = 1, Δt = 1 ms).

    The 22 m/s sweep of Fig 2 is recomputed (not drawn) for claim (b): the
    cost varies more with location at 22 than at 18 m/s (max/min ratio).
    """
    pipe = _pipe(pipe)
    from pipeflow.plots import plot_cost_vs_location

    stable = cost_sweep(pipe, FLOW_SPEED_STABLE, duration=duration)
    post = cost_sweep(pipe, FLOW_SPEED, duration=duration)
    ax = _axes(ax)
    plot_cost_vs_location(stable["locations"], stable["cost"], ax=ax,
                          label=f"v = {FLOW_SPEED_STABLE:g} m/s, {_qlabel(1)}")
    ax.set_title(f"Fig 3: cost vs actuator location, v = {FLOW_SPEED_STABLE:g} m/s")
    r18, r22 = _ratio(stable["cost"]), _ratio(post["cost"])
    cheapest = float(stable["locations"][np.nanargmin(stable["cost"])]) if np.isfinite(stable["cost"]).any() else math.nan
    interior = stable["locations"] < 1.0 - 1e-9  # for information: the tip actuator dominates max/min
    claim = _claim("b", r22 > r18, ratio_max_min_22=r22, ratio_max_min_18=r18,
                   ratio_without_tip_22=_ratio(post["cost"][interior]),
                   ratio_without_tip_18=_ratio(stable["cost"][interior]),
                   cheapest_location_18=cheapest, dt_s=DT, q_over_w=COST_Q_OVER_W, duration_s=float(duration))
    data = dict(stable, cost_22=post["cost"], ratio_22=r22, ratio_18=r18)
    return FigureResult(ax.figure, data, [claim])


# --------------------------------------------------------------------------------------
# Figs 4 and 5: one vibration cycle
# --------------------------------------------------------------------------------------


def _one_cycle(pipe: Pipe, duration: float) -> dict[str, Any]:
    res, msg = _run(pipe, FLOW_SPEED, duration, initial_tip_displacement=INITIAL_TIP)
    if res is None:
        raise DivergenceError(f"Figs 4-5: the uncontrolled run diverged: {msg}")
    t, w = res.t, res.tip_displacement
    tc = _upward_crossings(t, w)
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
    cross_w = [_zero_crossings(x, s) for s in shape_w]
    cross_theta = [_zero_crossings(x, s) for s in shape_theta]
    return dict(x=x, t=t[k], w=shape_w, theta=shape_theta, direction=direction, zero_crossings_w=cross_w,
                zero_crossings_theta=cross_theta, cycle_start=float(t0), cycle_end=float(t1),
                frequency=float(1.0 / (t1 - t0)), flow_speed=FLOW_SPEED, dt=DT, duration=float(duration),
                amplitude=float(np.max(np.abs(w[t >= t0]))))


def _crossing_range(crossings: list[list[float]], length: float) -> tuple[float, float, int]:
    flat = [c for cs in crossings for c in cs]
    if not flat:
        return math.nan, math.nan, 0
    return min(flat) / length, max(flat) / length, sum(1 for cs in crossings if cs)


def _shapes_figure(pipe: Pipe | None, duration: float, ax: Axes | None, which: str) -> FigureResult:
    pipe = _pipe(pipe)
    from pipeflow.plots import plot_shapes

    data = _one_cycle(pipe, duration)
    ax = _axes(ax)
    if which == "w":
        plot_shapes(data["x"], data["w"], data["direction"], ax=ax)
        ax.set_title(f"Fig 4: one cycle of w(x), v = {FLOW_SPEED:g} m/s")
    else:
        plot_shapes(data["x"], data["theta"], data["direction"], ax=ax, ylabel="rotation θ [rad]")
        ax.set_title(f"Fig 5: one cycle of θ(x), v = {FLOW_SPEED:g} m/s")
    ax.axhline(0.0, color="0.6", linewidth=0.6)
    lo, hi, n_with = _crossing_range(data["zero_crossings_w"], pipe.length)
    tlo, thi, _ = _crossing_range(data["zero_crossings_theta"], pipe.length)
    data.update(w_crossing_range_x_over_L=(lo, hi), theta_crossing_range_x_over_L=(tlo, thi))
    claims = []
    if which == "w":
        travelling = n_with >= 2 and (hi - lo) >= 0.1
        claims.append(_claim(
            "h", travelling, w_zero_crossing_min_x_over_L=lo, w_zero_crossing_max_x_over_L=hi,
            instants_with_a_w_crossing=n_with, instants=len(data["t"]),
            theta_zero_crossing_min_x_over_L=tlo, theta_zero_crossing_max_x_over_L=thi,
            cycle_frequency_hz=data["frequency"], criterion="range of the w zero crossing >= 0.1 L",
        ))
    return FigureResult(ax.figure, data, claims)


def figure_4(pipe: Pipe | None = None, *, duration: float = LIMIT_CYCLE_DURATION, ax: Axes | None = None) -> FigureResult:
    """Fig 4: w(x) at ten instants of the last limit cycle at 22 m/s (uncontrolled).

    Solid: moving downward (tip velocity < 0); dotted: upward. ``data``
    records the interior zero crossings of every snapshot. Claim (h): the
    zero crossing travels (its range over the cycle is at least 0.1 L).
    """
    return _shapes_figure(pipe, duration, ax, "w")


def figure_5(pipe: Pipe | None = None, *, duration: float = LIMIT_CYCLE_DURATION, ax: Axes | None = None) -> FigureResult:
    """Fig 5: θ(x) at ten instants of the last limit cycle at 22 m/s (uncontrolled)."""
    return _shapes_figure(pipe, duration, ax, "theta")


# --------------------------------------------------------------------------------------
# Figs 6-9: initial-disturbance response with control
# --------------------------------------------------------------------------------------


def _controlled_runs(pipe: Pipe, duration: float, cases: Sequence[tuple[str, Control | None]],
                     initial_tip: float = INITIAL_TIP) -> tuple[dict[str, SimulationResult], dict[str, str]]:
    runs, diverged = {}, {}
    for label, control in cases:
        res, msg = _run(pipe, FLOW_SPEED, duration, initial_tip_displacement=initial_tip, control=control)
        if res is None:
            diverged[label] = msg
        else:
            runs[label] = res
    return runs, diverged


def _location_cases() -> list[tuple[str, Control | None]]:
    return [("uncontrolled", None)] + [(f"x/L = {x:g}", Control([x], FIG6_Q_OVER_W)) for x in FIG6_LOCATIONS]


def _weight_cases(weights: Sequence[float]) -> list[tuple[str, Control | None]]:
    return [("uncontrolled", None)] + [(_qlabel(q), Control([MID_SPAN], q)) for q in weights]


def _summary(runs: dict[str, SimulationResult]) -> dict[str, dict[str, float]]:
    return {k: dict(tip_rms=_rms(r.tip_displacement), peak_moment=_max_abs(r.control_input), cost=r.cost)
            for k, r in runs.items()}


def figure_6(pipe: Pipe | None = None, *, duration: float = DURATION, ax: Axes | None = None) -> FigureResult:
    """Fig 6: tip response for x/L = 0.2, 0.4, 0.5, 0.7 at Q*/W = 6 (Δt = 1 ms), 22 m/s."""
    pipe = _pipe(pipe)
    from pipeflow.plots import plot_tip_response

    runs, diverged = _controlled_runs(pipe, duration, _location_cases())
    ax = _axes(ax)
    plot_tip_response(list(runs.values()), labels=list(runs), ax=ax)
    ax.set_title(f"Fig 6: tip response, v = {FLOW_SPEED:g} m/s, {_qlabel(FIG6_Q_OVER_W)}")
    summary = _summary(runs)
    rms = {x: summary.get(f"x/L = {x:g}", {}).get("tip_rms", math.nan) for x in FIG6_LOCATIONS}
    finite = {x: v for x, v in rms.items() if math.isfinite(v)}
    best = min(finite, key=finite.get) if finite else math.nan
    claim = _claim("a6", best == MID_SPAN and not diverged, best_location=best,
                   **{f"tip_rms_m_at_{x:g}": v for x, v in rms.items()}, dt_s=DT, q_over_w=FIG6_Q_OVER_W)
    return FigureResult(ax.figure, dict(runs=runs, summary=summary, diverged=diverged), [claim])


def figure_7(pipe: Pipe | None = None, *, duration: float = DURATION, ax: Axes | None = None) -> FigureResult:
    """Fig 7: control moment for x/L = 0.2, 0.4, 0.5, 0.7 at Q*/W = 6 (Δt = 1 ms), 22 m/s."""
    pipe = _pipe(pipe)
    from pipeflow.plots import plot_control_input

    runs, diverged = _controlled_runs(pipe, duration, _location_cases()[1:])
    ax = _axes(ax)
    plot_control_input(list(runs.values()), labels=list(runs), ax=ax)
    ax.set_title(f"Fig 7: control moment, v = {FLOW_SPEED:g} m/s, {_qlabel(FIG6_Q_OVER_W)}")
    return FigureResult(ax.figure, dict(runs=runs, summary=_summary(runs), diverged=diverged), [])


def _claim_c(runs: dict[str, SimulationResult]) -> Claim:
    ratios = {}
    for q in (5.0, 6.0):
        r = runs.get(_qlabel(q))
        if r is None:
            ratios[q] = math.nan
            continue
        late = r.t >= 0.3 - 1e-12
        ratios[q] = _max_abs(r.tip_displacement[late]) / abs(r.tip_displacement[0])
    ok = all(math.isfinite(v) and v < 0.05 for v in ratios.values())
    return _claim("c", ok, **{f"max_tip_after_0_3s_over_initial_q{q:g}": v for q, v in ratios.items()},
                  criterion="< 0.05", dt_s=DT, location_x_over_L=MID_SPAN, initial_tip_m=INITIAL_TIP)


def _claim_d(pipe: Pipe, duration: float, runs: dict[str, SimulationResult]) -> Claim:
    peaks = {q: _max_abs(runs[_qlabel(q)].control_input) if _qlabel(q) in runs else math.nan for q in (5.0, 6.0)}
    holds_up_to = math.nan
    scan = {}
    for d in DISTURBANCES:
        peak_d = []
        for q in (5.0, 6.0):
            res, _ = _run(pipe, FLOW_SPEED, duration, initial_tip_displacement=d, control=Control([MID_SPAN], q))
            peak_d.append(math.nan if res is None else _max_abs(res.control_input))
        scan[d] = max(peak_d)
        if all(math.isfinite(p) and p < PEAK_MOMENT_LIMIT for p in peak_d) and (
            math.isnan(holds_up_to) or d > holds_up_to
        ):
            holds_up_to = d
    ok = all(math.isfinite(v) and v < PEAK_MOMENT_LIMIT for v in peaks.values())
    p6 = peaks[6.0]
    linear = PEAK_MOMENT_LIMIT / (p6 / INITIAL_TIP) if math.isfinite(p6) and p6 > 0 else math.nan
    return _claim(
        "d", ok, **{f"peak_moment_Nm_q{q:g}": v for q, v in peaks.items()}, limit_Nm=PEAK_MOMENT_LIMIT,
        holds_up_to_initial_tip_m=holds_up_to, linear_estimate_limit_initial_tip_m=linear,
        scanned_initial_tip_m=list(DISTURBANCES), scan_peak_moment_Nm=[scan[d] for d in DISTURBANCES],
        dt_s=DT, location_x_over_L=MID_SPAN, initial_tip_m=INITIAL_TIP,
    )


def _claim_e(runs: dict[str, SimulationResult]) -> Claim:
    def window(q: float, early: bool) -> float:
        r = runs.get(_qlabel(q))
        if r is None:
            return math.nan
        keep = r.t <= 0.1 + 1e-12 if early else r.t > 0.3 + 1e-12
        return _max_abs(r.control_input[keep])

    e1, e6, l1, l6 = window(1.0, True), window(6.0, True), window(1.0, False), window(6.0, False)
    return _claim("e", e1 < e6 and l1 > l6, max_F_first_0_1s_q1_Nm=e1, max_F_first_0_1s_q6_Nm=e6,
                  max_F_after_0_3s_q1_Nm=l1, max_F_after_0_3s_q6_Nm=l6, dt_s=DT, location_x_over_L=MID_SPAN)


def figure_8(pipe: Pipe | None = None, *, duration: float = DURATION, ax: Axes | None = None) -> FigureResult:
    """Fig 8: tip response for Q*/W = 1, 2, 4, 5, 6 (Δt = 1 ms) at x/L = 0.5, 22 m/s.

    Claim (c): with Q*/W = 5 and 6, |tip w| < 5 % of its initial value after 0.3 s.
    """
    pipe = _pipe(pipe)
    from pipeflow.plots import plot_tip_response

    runs, diverged = _controlled_runs(pipe, duration, _weight_cases(FIG8_WEIGHTS))
    ax = _axes(ax)
    plot_tip_response(list(runs.values()), labels=list(runs), ax=ax)
    ax.set_title(f"Fig 8: tip response, v = {FLOW_SPEED:g} m/s, x/L = {MID_SPAN:g}")
    return FigureResult(ax.figure, dict(runs=runs, summary=_summary(runs), diverged=diverged), [_claim_c(runs)])


def figure_9(pipe: Pipe | None = None, *, duration: float = DURATION, ax: Axes | None = None) -> FigureResult:
    """Fig 9: control moment for Q*/W = 1, 2, 4, 5, 6 (Δt = 1 ms) at x/L = 0.5, 22 m/s.

    Claims (d): peak |F| < 0.04 N·m for Q*/W = 5 and 6, and up to which
    initial disturbance that holds; (e): Q*/W = 1 uses less control than 6
    at first and more later.
    """
    pipe = _pipe(pipe)
    from pipeflow.plots import plot_control_input

    runs, diverged = _controlled_runs(pipe, duration, _weight_cases(FIG8_WEIGHTS)[1:])
    ax = _axes(ax)
    plot_control_input(list(runs.values()), labels=list(runs), ax=ax)
    ax.set_title(f"Fig 9: control moment, v = {FLOW_SPEED:g} m/s, x/L = {MID_SPAN:g}")
    claims = [_claim_d(pipe, duration, runs), _claim_e(runs)]
    return FigureResult(ax.figure, dict(runs=runs, summary=_summary(runs), diverged=diverged), claims)


# --------------------------------------------------------------------------------------
# Figs 10-13: random base excitation
# --------------------------------------------------------------------------------------


def _base_runs(pipe: Pipe, duration: float) -> tuple[np.ndarray, dict[str, SimulationResult], dict[str, str]]:
    a = random_base_acceleration(duration, DT, std=BASE_STD, seed=BASE_SEED)
    runs, diverged = {}, {}
    for label, control in _weight_cases(FIG11_WEIGHTS):
        res, msg = _run(pipe, FLOW_SPEED, duration, initial_tip_displacement=0.0, control=control,
                        base_acceleration=a)
        if res is None:
            diverged[label] = msg
        else:
            runs[label] = res
    return a, runs, diverged


def _claim_g(runs: dict[str, SimulationResult], duration: float, cid: str = "g") -> Claim:
    rms = {k: _rms(r.tip_displacement) for k, r in runs.items()}
    ref = rms.get("uncontrolled", math.nan)
    ctrl = {q: rms.get(_qlabel(q), math.nan) for q in FIG11_WEIGHTS}
    ok = math.isfinite(ref) and all(math.isfinite(v) and v < ref for v in ctrl.values())
    return _claim(cid, ok, record_s=float(duration), tip_rms_uncontrolled_m=ref,
                  **{f"tip_rms_q{q:g}_m": v for q, v in ctrl.items()}, dt_s=DT, location_x_over_L=MID_SPAN,
                  base_std_m_s2=BASE_STD, base_seed=BASE_SEED)


def figure_10(pipe: Pipe | None = None, *, duration: float = DURATION, ax: Axes | None = None) -> FigureResult:
    """Fig 10: the random (white Gaussian) base acceleration record, std BASE_STD, seed BASE_SEED."""
    from pipeflow.plots import plot_base_acceleration

    a = random_base_acceleration(duration, DT, std=BASE_STD, seed=BASE_SEED)
    t = DT * np.arange(a.size)
    ax = _axes(ax)
    plot_base_acceleration(t, a, ax=ax, linewidth=0.6)
    ax.set_title(f"Fig 10: random base acceleration (std {BASE_STD:g} m/s², seed {BASE_SEED})")
    data = dict(t=t, base_acceleration=a, std=BASE_STD, seed=BASE_SEED, sample_std=float(np.std(a)))
    return FigureResult(ax.figure, data, [])


def figure_11(pipe: Pipe | None = None, *, duration: float = DURATION, ax: Axes | None = None) -> FigureResult:
    """Fig 11: tip response relative to the base, uncontrolled and Q*/W = 1, 2, 6 (Δt = 1 ms), x/L = 0.5.

    Starts at rest. Claim (g) over this record: control lowers the tip RMS.
    """
    pipe = _pipe(pipe)
    from pipeflow.plots import plot_tip_response

    _, runs, diverged = _base_runs(pipe, duration)
    ax = _axes(ax)
    plot_tip_response(list(runs.values()), labels=list(runs), ax=ax)
    ax.set_title(f"Fig 11: tip response under base excitation, v = {FLOW_SPEED:g} m/s")
    return FigureResult(ax.figure, dict(runs=runs, summary=_summary(runs), diverged=diverged),
                        [_claim_g(runs, duration)])


def figure_12(pipe: Pipe | None = None, *, duration: float = DURATION, ax: Axes | None = None) -> FigureResult:
    """Fig 12: control moment under base excitation for Q*/W = 1, 2, 6 (Δt = 1 ms), x/L = 0.5."""
    pipe = _pipe(pipe)
    from pipeflow.plots import plot_control_input

    _, runs, diverged = _base_runs(pipe, duration)
    runs.pop("uncontrolled", None)
    ax = _axes(ax)
    plot_control_input(list(runs.values()), labels=list(runs), ax=ax)
    ax.set_title(f"Fig 12: control moment under base excitation, v = {FLOW_SPEED:g} m/s")
    return FigureResult(ax.figure, dict(runs=runs, summary=_summary(runs), diverged=diverged), [])


def figure_13(pipe: Pipe | None = None, *, duration: float = SPECTRUM_DURATION, ax: Axes | None = None) -> FigureResult:
    """Fig 13: Welch spectra of the base-excited tip response over a `duration` s record.

    Claim (f): the uncontrolled spectrum peaks within one resolution bin of
    the run's own limit-cycle frequency (zero crossings of the last 3 s) and
    within 0.5 Hz of the linear flutter frequency. Claim (g) is re-checked
    over this longer record.
    """
    pipe = _pipe(pipe)
    from pipeflow.plots import plot_spectrum

    _, runs, diverged = _base_runs(pipe, duration)
    spectra = {k: spectrum(r) for k, r in runs.items()}
    peaks = {k: peak_frequency(s, fmin=1.0) for k, s in spectra.items()}
    ax = _axes(ax)
    plot_spectrum(list(spectra.values()), labels=list(spectra), ax=ax, fmax=40.0)
    ax.set_title(f"Fig 13: spectra of the tip response ({duration:g} s records), v = {FLOW_SPEED:g} m/s")
    lin = flutter(pipe).frequency
    unc = runs.get("uncontrolled")
    f_lc = limit_cycle_frequency(unc) if unc is not None else math.nan
    peak = peaks.get("uncontrolled", math.nan)
    resolution = spectra["uncontrolled"].resolution if "uncontrolled" in spectra else math.nan
    ok = abs(peak - f_lc) <= resolution and abs(peak - lin) <= 0.5
    claim_f = _claim("f", ok, peak_uncontrolled_hz=peak, limit_cycle_frequency_hz=f_lc, resolution_hz=resolution,
                     linear_flutter_frequency_hz=lin, **{f"peak_{_key(k)}_hz": v for k, v in peaks.items()
                                                        if k != "uncontrolled"},
                     record_s=float(duration), criterion="|peak - f_lc| <= resolution and |peak - f_flutter| <= 0.5 Hz")
    data = dict(runs=runs, spectra=spectra, peaks=peaks, limit_cycle_frequency=f_lc, flutter_frequency=lin,
                summary=_summary(runs), diverged=diverged)
    return FigureResult(ax.figure, data, [claim_f, _claim_g(runs, duration, "g10")])


def _key(label: str) -> str:
    """'Q*/W = 6 (Δt = 1 ms)' -> 'q6'."""
    return "q" + label.split("=")[1].split("(")[0].strip() if label.startswith("Q*/W") else label


#: The figure functions by name.
FIGURES: dict[str, Callable[..., FigureResult]] = {
    "fig2": figure_2,
    "fig3": figure_3,
    "fig4": figure_4,
    "fig5": figure_5,
    "fig6": figure_6,
    "fig7": figure_7,
    "fig8": figure_8,
    "fig9": figure_9,
    "fig10": figure_10,
    "fig11": figure_11,
    "fig12": figure_12,
    "fig13": figure_13,
}
