"""Figs 2–13 assembled: runs (computed once) -> data -> claims and drawing.

:func:`figure_result` builds one :class:`FigureResult` from computed
:class:`~pipeflow.paper.runs.Runs`; the ``figure_N`` functions compute the
runs of one figure and call it; :data:`FIGURES` maps ``"fig2"`` …
``"fig13"`` to them. :func:`pipeflow.paper.reproduce.reproduce` computes the
runs of all selected figures in one :func:`~pipeflow.paper.run_scenarios` call
and builds each figure from the shared runs. The figures beyond the paper are
built from their computed results the same way: :func:`bifurcation_figure`,
:func:`controllers_figure` and :func:`gravity_map_figure`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from pipeflow.analysis import Bifurcation
from pipeflow.linear import flutter
from pipeflow.model import Pipe
from pipeflow.paper import claims as _claims
from pipeflow.paper import data as _data
from pipeflow.paper.claims import Claim, peak_envelope
from pipeflow.paper.controllers import CONTROLLER_Q_OVER_W, CONTROLLER_SPEEDS, CONTROLLERS
from pipeflow.paper.figures import DRAW, draw_controllers
from pipeflow.paper.runs import Runs, ScenarioRuns, run_scenario, run_scenarios
from pipeflow.paper.settings import (
    BASE_SEED,
    BASE_STD,
    COST_Q_OVER_W,
    CYCLE_INSTANTS,
    DT,
    DURATION,
    FIG6_LOCATIONS,
    FIG6_Q_OVER_W,
    FIG8_WEIGHTS,
    FIG11_WEIGHTS,
    FIGURE_DURATIONS,
    FLOW_SPEED,
    FLOW_SPEED_STABLE,
    GRAVITY_GAMMAS,
    INITIAL_TIP,
    LIMIT_CYCLE_DURATION,
    LOCATIONS,
    MID_SPAN,
    SPECTRUM_DURATION,
    cost_scenario,
    paper_pipe,
)
from pipeflow.spectral import peak_frequency, spectrum

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from pipeflow.analysis import StabilityMap
    from pipeflow.paper.controllers import ControllerComparison

__all__ = [
    "CAPTIONS",
    "FIGURES",
    "SPECTRUM_NPERSEG",
    "FigureResult",
    "bifurcation_data",
    "bifurcation_figure",
    "controllers_data",
    "controllers_figure",
    "gravity_map_data",
    "gravity_map_figure",
    "hermite_shapes",
    "peak_envelope",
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
    "cost_sweep",
    "figure_data",
    "figure_result",
]


@dataclass
class FigureResult:
    """What a ``figure_N`` function returns.

    Attributes
    ----------
    figure : matplotlib.figure.Figure
        The drawn figure.
    data : dict
        The data drawn, plus derived quantities (costs, zero crossings, …). Runs are
        keyed by :class:`~pipeflow.paper.settings.Case`.
    claims : list of Claim
        The Section 4 claims this figure supports (possibly empty).
    """

    figure: Figure
    data: dict[str, Any]
    claims: list[Claim] = field(default_factory=list)


def cost_sweep(
    pipe: Pipe | None = None,
    flow_speed: float = FLOW_SPEED,
    *,
    locations: Sequence[float] = LOCATIONS,
    q_over_w: float = COST_Q_OVER_W,
    duration: float = DURATION,
    initial_tip_displacement: float = INITIAL_TIP,
) -> dict[str, Any]:
    """Control cost J (eq. 15) against actuator location (Figs 2, 3), computed in one sweep.

    Returns
    -------
    dict
        :func:`pipeflow.paper.data.cost_curve`: ``locations``, ``cost`` (NaN for a
        diverged case), ``diverged`` (``{x/L: message}``), ``flow_speed``, ``q_over_w``,
        ``dt``, ``duration``. A diverged case is reported, never raised.
    """
    scenario = cost_scenario(paper_pipe(pipe), flow_speed, duration, locations=locations, q_over_w=q_over_w,
                             initial_tip=initial_tip_displacement)
    return _data.cost_curve(run_scenario(scenario, name="cost", duration=duration), duration=duration)


#: Welch segment length of the spectra of Fig 13 [samples]; the FFT has the same length
#: (no zero padding, which only interpolates the spectrum and draws ripples).
SPECTRUM_NPERSEG = 2048
#: Points drawn per element by the Hermite interpolation of Figs 4–5.
_POINTS_PER_ELEMENT = 16

#: One-line captions of the figures, every value filled in (the report's figure titles).
CAPTIONS: dict[str, str] = {
    "fig2": f"Fig 2: control cost J (eq. 15) against actuator location x/L at {FLOW_SPEED:g} m/s, "
            f"Q*/W = {COST_Q_OVER_W:g}, Δt = {DT * 1e3:g} ms, {DURATION:g} s (log axis).",
    "fig3": f"Fig 3: control cost J against actuator location at {FLOW_SPEED_STABLE:g} m/s (Q*/W = "
            f"{COST_Q_OVER_W:g}, Δt = {DT * 1e3:g} ms, {DURATION:g} s), with the {FLOW_SPEED:g} m/s curve of Fig 2 "
            "dashed for comparison (log axis).",
    "fig4": f"Fig 4: w(x) at {CYCLE_INSTANTS} instants of the last limit cycle of a {LIMIT_CYCLE_DURATION:g} s "
            f"uncontrolled run at {FLOW_SPEED:g} m/s, coloured by time (solid: moving down; dotted: up), "
            "Hermite-interpolated between the nodes.",
    "fig5": f"Fig 5: θ(x) at the same {CYCLE_INSTANTS} instants as Fig 4, coloured by time.",
    "fig6": f"Fig 6: tip response for x/L = {', '.join(f'{x:g}' for x in FIG6_LOCATIONS)} at Q*/W = "
            f"{FIG6_Q_OVER_W:g} (Δt = {DT * 1e3:g} ms), {FLOW_SPEED:g} m/s, and uncontrolled; beneath, the peak "
            "|w| of each half cycle (log axis).",
    "fig7": f"Fig 7: control moment for x/L = {', '.join(f'{x:g}' for x in FIG6_LOCATIONS)} at Q*/W = "
            f"{FIG6_Q_OVER_W:g} (Δt = {DT * 1e3:g} ms), {FLOW_SPEED:g} m/s.",
    "fig8": f"Fig 8: tip response for Q*/W = {', '.join(f'{q:g}' for q in FIG8_WEIGHTS)} (Δt = {DT * 1e3:g} ms) "
            f"at x/L = {MID_SPAN:g}, {FLOW_SPEED:g} m/s, and uncontrolled; beneath, the peak |w| of each half cycle "
            "(log axis), where the decay of Q*/W = 4, 5 and 6 can be told apart.",
    "fig9": f"Fig 9: control moment for Q*/W = {', '.join(f'{q:g}' for q in FIG8_WEIGHTS)} (Δt = {DT * 1e3:g} ms) "
            f"at x/L = {MID_SPAN:g}, {FLOW_SPEED:g} m/s.",
    "fig10": f"Fig 10: the random base acceleration: white Gaussian, standard deviation {BASE_STD:g} m/s², "
             f"seed {BASE_SEED}, one sample per {DT * 1e3:g} ms step, {DURATION:g} s.",
    "fig11": f"Fig 11: tip response relative to the base [mm] from rest, uncontrolled and Q*/W = "
             f"{', '.join(f'{q:g}' for q in FIG11_WEIGHTS)} (Δt = {DT * 1e3:g} ms) at x/L = {MID_SPAN:g}, "
             f"{DURATION:g} s.",
    "fig12": f"Fig 12: control moment under base excitation for Q*/W = {', '.join(f'{q:g}' for q in FIG11_WEIGHTS)} "
             f"(Δt = {DT * 1e3:g} ms) at x/L = {MID_SPAN:g}, {DURATION:g} s.",
    "fig13": f"Fig 13: Welch spectra of the base-excited tip response over {SPECTRUM_DURATION:g} s records "
             f"({SPECTRUM_NPERSEG}-sample Hann segments, no zero padding: {1.0 / (SPECTRUM_NPERSEG * DT):.2g} Hz bins).",
    "bifurcation": "Beyond the paper: squared limit-cycle amplitude A² against flow speed for both formulations, "
                   "with least-squares lines; A² linear in v − v_cr is a supercritical Hopf bifurcation.",
    "controllers": f"Beyond the paper: tip response from the {INITIAL_TIP * 1e3:g} mm disturbance at "
                   f"{', '.join(f'{v:g}' for v in CONTROLLER_SPEEDS)} m/s under the paper's law (21) at x/L = "
                   f"{MID_SPAN:g} (Q*/W = {CONTROLLER_Q_OVER_W:g}), a discrete LQR at the same actuator with the same "
                   f"peak moment, and law (21) at the pair of actuators of least cost (15), named in each panel "
                   f"(the accurate default numerics, Δt = {DT * 1e3:g} ms, {DURATION:g} s).",
    "gravity_map": "Beyond the paper: the β–u stability map of a vertical pipe for γ = "
                   f"{', '.join(f'{g:g}'.replace('-', '−') for g in GRAVITY_GAMMAS)} (γ < 0 standing, γ > 0 hanging). Each line is "
                   "u_cr(β), the first loss of stability; filled markers: stability lost, open markers: stability "
                   "regained. Markers off the lines are the further changes of stability at higher u (a higher mode "
                   "losing stability, or the pipe regaining it), and at γ = −10 below the line: the pipe, buckled by "
                   "its weight at rest, restabilised by the flow.",
}


def hermite_shapes(x: np.ndarray, w: np.ndarray, theta: np.ndarray,
                   points_per_element: int = _POINTS_PER_ELEMENT) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The deflected shapes between the nodes, by the element's own cubic Hermite interpolation (A2).

    w(s) = N1 w1 + N2 w1' + N3 w2 + N4 w2' on each element, with the nodal slope
    w' = sin θ along the undeformed arc length s (exact at the nodes for an
    inextensible pipe); θ(s) = arcsin w'(s) of that cubic, which equals the nodal
    rotation at every node.

    Parameters
    ----------
    x : ndarray (n_nodes,)
        Node positions along the undeformed pipe [m].
    w, theta : ndarray (k, n_nodes)
        k snapshots of the nodal transverse displacement [m] and rotation [rad].
    points_per_element : int
        Points drawn per element.

    Returns
    -------
    x_fine : ndarray (m,)
    w_fine, theta_fine : ndarray (k, m)
    """
    x = np.asarray(x, dtype=float)
    w, theta = np.atleast_2d(w), np.atleast_2d(theta)
    slope = np.sin(theta)
    xi = np.linspace(0.0, 1.0, points_per_element + 1)[:-1]
    n1, n2, n3, n4 = 1 - 3 * xi**2 + 2 * xi**3, xi * (xi - 1) ** 2, 3 * xi**2 - 2 * xi**3, xi * (xi**2 - xi)
    d1, d2, d3, d4 = -6 * xi + 6 * xi**2, (xi - 1) * (3 * xi - 1), 6 * xi - 6 * xi**2, 3 * xi**2 - 2 * xi
    xs, ws, ds = [], [], []
    for j in range(x.size - 1):
        h = x[j + 1] - x[j]
        xs.append(x[j] + h * xi)
        ws.append(n1 * w[:, j, None] + h * n2 * slope[:, j, None] + n3 * w[:, j + 1, None]
                  + h * n4 * slope[:, j + 1, None])
        ds.append((d1 * w[:, j, None] + d3 * w[:, j + 1, None]) / h + d2 * slope[:, j, None]
                  + d4 * slope[:, j + 1, None])
    xs.append(x[-1:])
    ws.append(w[:, -1:])
    ds.append(slope[:, -1:])
    return np.concatenate(xs), np.concatenate(ws, axis=1), np.arcsin(np.clip(np.concatenate(ds, axis=1), -1, 1))


def _with_envelopes(data: dict[str, Any]) -> dict[str, Any]:
    data["envelopes"] = {c: peak_envelope(r.t, r.tip_displacement) for c, r in data["runs"].items()}
    return data


def _cycle_data(runs: Runs, d: float) -> dict[str, Any]:
    cycle = _data.one_cycle(runs["limit_cycle", d], runs.pipe, duration=d)
    x_fine, w_fine, theta_fine = hermite_shapes(cycle["x"], cycle["w"], cycle["theta"])
    return dict(cycle, x_fine=x_fine, w_fine=w_fine, theta_fine=theta_fine)


def bifurcation_data(bif: Mapping[str, Bifurcation]) -> dict[str, Any]:
    """What :func:`~pipeflow.paper.figures.draw_bifurcation` draws: per formulation the
    amplitudes and the least-squares line A² = slope·(v − v_cr) + intercept from its onset
    to the highest speed."""
    curves = {}
    for form, b in bif.items():
        v = np.linspace(min(b.onset, float(np.min(b.flow_speed))), float(np.max(b.flow_speed)), 50)
        curves[form] = dict(flow_speed=np.asarray(b.flow_speed), amplitude=np.asarray(b.amplitude), fit_speed=v,
                            fit_amplitude_squared=b.slope * (v - b.critical_speed) + b.intercept, slope=b.slope,
                            onset=b.onset, r_squared=b.r_squared)
    first = next(iter(bif.values()))
    return dict(curves=curves, critical_speed=first.critical_speed)


def bifurcation_figure(bif: Mapping[str, Bifurcation], ax: Axes | None = None) -> FigureResult:
    """The bifurcation diagram (beyond the paper) drawn from computed diagrams, one per formulation."""
    data = bifurcation_data(bif)
    ax = DRAW["bifurcation"](data, ax)
    return FigureResult(_root_figure(ax), data, [])


def controllers_data(comparison: ControllerComparison) -> dict[str, Any]:
    """What :func:`~pipeflow.paper.figures.draw_controllers` draws: the flow speeds, and per
    speed each controller's tip response (t [s], w [m]) and actuator positions x/L."""
    speeds = sorted({v for v, _ in comparison.responses})
    actuators = {(r.flow_speed, r.controller): r.actuators for r in comparison.rows}
    panels = {v: {name: dict(t=comparison.responses[v, name][0], w=comparison.responses[v, name][1],
                             actuators=actuators.get((v, name), ()))
                  for name in CONTROLLERS if (v, name) in comparison.responses} for v in speeds}
    return dict(panels=panels)


def controllers_figure(comparison: ControllerComparison, ax: Sequence[Axes] | None = None) -> FigureResult:
    """The comparison of controllers (beyond the paper) drawn from
    :func:`~pipeflow.paper.controllers.compare_controllers`: one panel per flow speed."""
    data = controllers_data(comparison)
    return FigureResult(_root_figure(draw_controllers(data, ax)), data, [])


def gravity_map_data(smap: StabilityMap) -> dict[str, Any]:
    """What :func:`~pipeflow.paper.figures.draw_gravity_map` draws: per γ the line u_cr(β)
    (the first loss of stability) and every boundary (β, u) where stability is lost or regained."""
    curves = {}
    for g in smap.gammas:
        points = {kind: [(float(b), float(u)) for b, bs in zip(smap.betas, smap.boundaries[g], strict=True)
                         for u, k in bs if k == kind] for kind in ("lost", "regained")}
        curves[float(g)] = dict(beta=np.asarray(smap.betas, dtype=float), u_cr=smap.first_loss(g),
                                **{kind: np.asarray(pts, dtype=float).reshape(-1, 2) for kind, pts in points.items()})
    return dict(curves=curves, u_max=smap.u_max)


def gravity_map_figure(smap: StabilityMap, ax: Axes | None = None) -> FigureResult:
    """The β–u stability map of a vertical pipe (beyond the paper) drawn from
    :func:`pipeflow.analysis.stability_map`."""
    data = gravity_map_data(smap)
    return FigureResult(_root_figure(DRAW["gravity_map"](data, ax)), data, [])


def _root_figure(ax: Axes) -> Figure:
    return ax.get_figure(root=True)  # type: ignore[return-value]


def _runs_data(runs: ScenarioRuns, *, controlled_only: bool = False) -> dict[str, Any]:
    keep = {c: r for c, r in runs.items() if c.controlled or not controlled_only}
    return dict(runs=_data.successes(keep), summary=_data.summary(keep), diverged=_data.failures(keep))


def _fig2(runs: Runs, d: float) -> tuple[dict[str, Any], list[Claim]]:
    c22 = _data.cost_curve(runs["cost_22", d], duration=d)
    return c22, [_claims.claim_a(c22)]


def _fig3(runs: Runs, d: float) -> tuple[dict[str, Any], list[Claim]]:
    c22 = _data.cost_curve(runs["cost_22", d], duration=d)
    c18 = _data.cost_curve(runs["cost_18", d], duration=d)
    b = _claims.claim_b(c18, c22)
    return dict(c18, cost_22=c22["cost"], ratio_22=b.numbers["ratio_max_min_22"],
                ratio_18=b.numbers["ratio_max_min_18"]), [b]


def _fig4(runs: Runs, d: float) -> tuple[dict[str, Any], list[Claim]]:
    cycle = _cycle_data(runs, d)
    return cycle, [_claims.claim_h(cycle), _claims.claim_limit_cycle(runs["limit_cycle", d])]


def _fig5(runs: Runs, d: float) -> tuple[dict[str, Any], list[Claim]]:
    return _cycle_data(runs, d), []


def _fig6(runs: Runs, d: float) -> tuple[dict[str, Any], list[Claim]]:
    scenario = runs["locations", d]
    return _with_envelopes(_runs_data(scenario)), [_claims.claim_a6(scenario)]


def _fig7(runs: Runs, d: float) -> tuple[dict[str, Any], list[Claim]]:
    return _runs_data(runs["locations", d], controlled_only=True), []


def _fig8(runs: Runs, d: float) -> tuple[dict[str, Any], list[Claim]]:
    scenario = runs["weights", d]
    return _with_envelopes(_runs_data(scenario)), [_claims.claim_c(scenario)]


def _fig9(runs: Runs, d: float) -> tuple[dict[str, Any], list[Claim]]:
    scenario = runs["weights", d]
    claims = [_claims.claim_more_control(scenario), _claims.claim_d(scenario, runs["disturbances", d]),
              _claims.claim_e(scenario)]
    return _runs_data(scenario, controlled_only=True), claims


def _fig10(runs: Runs, d: float) -> tuple[dict[str, Any], list[Claim]]:
    return _data.base_record(d), []


def _fig11(runs: Runs, d: float) -> tuple[dict[str, Any], list[Claim]]:
    scenario = runs["base", d]
    return _runs_data(scenario), [_claims.claim_g(scenario, duration=d)]


def _fig12(runs: Runs, d: float) -> tuple[dict[str, Any], list[Claim]]:
    return _runs_data(runs["base", d], controlled_only=True), []


def _fig13(runs: Runs, d: float) -> tuple[dict[str, Any], list[Claim]]:
    scenario = runs["base", d]
    spectra = {c: spectrum(r, nperseg=SPECTRUM_NPERSEG, nfft=None) for c, r in _data.successes(scenario).items()}
    peaks = {c: peak_frequency(s, fmin=1.0) for c, s in spectra.items()}
    lin = flutter(runs.pipe).frequency
    f = _claims.claim_f(scenario, spectra, peaks, flutter_frequency=lin, duration=d)
    resolution = next(iter(spectra.values())).resolution if spectra else 1.0 / (SPECTRUM_NPERSEG * DT)
    data = dict(_runs_data(scenario), spectra=spectra, peaks=peaks, resolution=resolution,
                limit_cycle_frequency=f.numbers["limit_cycle_frequency_hz"], flutter_frequency=lin, duration=d)
    return data, [f, _claims.claim_g(scenario, duration=d, cid="g10")]


#: Figure -> (runs, duration) -> (data, claims).
_BUILD: dict[str, Callable[[Runs, float], tuple[dict[str, Any], list[Claim]]]] = {
    "fig2": _fig2, "fig3": _fig3, "fig4": _fig4, "fig5": _fig5, "fig6": _fig6, "fig7": _fig7, "fig8": _fig8,
    "fig9": _fig9, "fig10": _fig10, "fig11": _fig11, "fig12": _fig12, "fig13": _fig13,
}


def figure_data(name: str, runs: Runs, *, duration: float | None = None) -> tuple[dict[str, Any], list[Claim]]:
    """The data and the claims of figure `name` from computed `runs` (nothing is run or drawn).

    Parameters
    ----------
    name : str
        ``"fig2"`` … ``"fig13"``.
    runs : Runs
        Holding the figure's scenarios at `duration` (:func:`run_scenarios`).
    duration : float, optional
        Simulated time [s]; default: the figure's caption value
        (:data:`~pipeflow.paper.settings.FIGURE_DURATIONS`).

    Returns
    -------
    data : dict
        What :mod:`pipeflow.paper.figures` draws, plus derived quantities.
    claims : list of Claim
        The claims of §4 the figure supports.

    Raises
    ------
    ValueError
        Unknown figure.
    KeyError
        `runs` lacks one of the figure's scenarios at `duration`.
    pipeflow.DivergenceError
        Figs 4–5 when their single run diverged (nothing to draw).
    """
    if name not in _BUILD:
        raise ValueError(f"unknown figure {name!r}; expected one of {', '.join(_BUILD)}")
    return _BUILD[name](runs, float(FIGURE_DURATIONS[name] if duration is None else duration))


def figure_result(name: str, runs: Runs, *, duration: float | None = None, ax: Axes | None = None) -> FigureResult:
    """Figure `name` drawn from computed `runs`, with its data and claims (see :func:`figure_data`)."""
    data, claims = figure_data(name, runs, duration=duration)
    ax = DRAW[name](data, ax)
    return FigureResult(_root_figure(ax), data, claims)


def _figure(name: str, pipe: Pipe | None, duration: float, ax: Axes | None) -> FigureResult:
    runs = run_scenarios(paper_pipe(pipe), [name], durations={name: duration})
    return figure_result(name, runs, duration=duration, ax=ax)


def figure_2(pipe: Pipe | None = None, *, duration: float = DURATION, ax: Axes | None = None) -> FigureResult:
    """Fig 2: control cost J against actuator location x/L at 22 m/s, Q*/W = 1, Δt = 1 ms.

    Statement (2): x/L = 0.5 has the lowest cost.
    """
    return _figure("fig2", pipe, duration, ax)


def figure_3(pipe: Pipe | None = None, *, duration: float = DURATION, ax: Axes | None = None) -> FigureResult:
    """Fig 3: control cost J against actuator location at 18 m/s (Q*/W = 1, Δt = 1 ms).

    The 22 m/s sweep of Fig 2 (shared, not drawn) serves statement (3): the cost varies
    more with location at 22 than at 18 m/s (max/min ratio).
    """
    return _figure("fig3", pipe, duration, ax)


def figure_4(pipe: Pipe | None = None, *, duration: float = LIMIT_CYCLE_DURATION,
             ax: Axes | None = None) -> FigureResult:
    """Fig 4: w(x) at ten instants of the last limit cycle at 22 m/s (uncontrolled).

    Solid: moving downward (tip velocity < 0); dotted: upward. ``data`` records the
    interior zero crossings of every snapshot. Statement (4): the zero crossing travels
    (its range over the cycle is at least 0.1 L).
    """
    return _figure("fig4", pipe, duration, ax)


def figure_5(pipe: Pipe | None = None, *, duration: float = LIMIT_CYCLE_DURATION,
             ax: Axes | None = None) -> FigureResult:
    """Fig 5: θ(x) at ten instants of the last limit cycle at 22 m/s (uncontrolled)."""
    return _figure("fig5", pipe, duration, ax)


def figure_6(pipe: Pipe | None = None, *, duration: float = DURATION, ax: Axes | None = None) -> FigureResult:
    """Fig 6: tip response for x/L = 0.2, 0.4, 0.5, 0.7 at Q*/W = 6 (Δt = 1 ms), 22 m/s."""
    return _figure("fig6", pipe, duration, ax)


def figure_7(pipe: Pipe | None = None, *, duration: float = DURATION, ax: Axes | None = None) -> FigureResult:
    """Fig 7: control moment for x/L = 0.2, 0.4, 0.5, 0.7 at Q*/W = 6 (Δt = 1 ms), 22 m/s."""
    return _figure("fig7", pipe, duration, ax)


def figure_8(pipe: Pipe | None = None, *, duration: float = DURATION, ax: Axes | None = None) -> FigureResult:
    """Fig 8: tip response for Q*/W = 1, 2, 4, 5, 6 (Δt = 1 ms) at x/L = 0.5, 22 m/s.

    Statement (8): with Q*/W = 5 and 6, |tip w| < 5 % of its initial value after 0.3 s.
    """
    return _figure("fig8", pipe, duration, ax)


def figure_9(pipe: Pipe | None = None, *, duration: float = DURATION, ax: Axes | None = None) -> FigureResult:
    """Fig 9: control moment for Q*/W = 1, 2, 4, 5, 6 (Δt = 1 ms) at x/L = 0.5, 22 m/s.

    Claims (d): peak |F| < 0.04 N·m for Q*/W = 5 and 6, and up to which initial
    disturbance that holds; (e): Q*/W = 1 uses less control than 6 at first and more
    later.
    """
    return _figure("fig9", pipe, duration, ax)


def figure_10(pipe: Pipe | None = None, *, duration: float = DURATION, ax: Axes | None = None) -> FigureResult:
    """Fig 10: the random (white Gaussian) base acceleration record (standard deviation and seed:
    :data:`~pipeflow.paper.settings.BASE_STD`, :data:`~pipeflow.paper.settings.BASE_SEED`)."""
    return _figure("fig10", pipe, duration, ax)


def figure_11(pipe: Pipe | None = None, *, duration: float = DURATION, ax: Axes | None = None) -> FigureResult:
    """Fig 11: tip response relative to the base, uncontrolled and Q*/W = 1, 2, 6 (Δt = 1 ms), x/L = 0.5.

    Starts at rest. Statement (12) over this record: control lowers the tip RMS.
    """
    return _figure("fig11", pipe, duration, ax)


def figure_12(pipe: Pipe | None = None, *, duration: float = DURATION, ax: Axes | None = None) -> FigureResult:
    """Fig 12: control moment under base excitation for Q*/W = 1, 2, 6 (Δt = 1 ms), x/L = 0.5."""
    return _figure("fig12", pipe, duration, ax)


def figure_13(pipe: Pipe | None = None, *, duration: float = SPECTRUM_DURATION, ax: Axes | None = None) -> FigureResult:
    """Fig 13: Welch spectra of the base-excited tip response over records of `duration` s.

    Statement (11): the uncontrolled spectrum peaks within one resolution bin of the run's
    own limit-cycle frequency (:func:`pipeflow.analysis.limit_cycle`, last 3 s) and
    within 0.5 Hz of the linear flutter frequency. Statement (12) is re-checked over this
    longer record.
    """
    return _figure("fig13", pipe, duration, ax)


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
