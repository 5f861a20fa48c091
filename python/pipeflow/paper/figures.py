"""Drawing of Figs 2–13 of Lin & Tsai (1997) and of the figures beyond the paper, from precomputed data.

Each ``draw_figure_N(data, ax=None)`` draws the data of one figure (built
by :mod:`pipeflow.paper.registry` from computed runs) with
:mod:`pipeflow.plots` and returns the main :class:`~matplotlib.axes.Axes`.
Nothing here runs a simulation or derives a quantity: the envelopes, the
Hermite-interpolated shapes, the spectra and the bifurcation fit arrive in
`data`.

One look for all figures
------------------------
* One size (:data:`FIGSIZE`) and one set of fonts and line widths
  (:data:`STYLE`), constrained layout.
* One colour per run across every figure (:func:`case_colour`): the
  uncontrolled pipe is always :data:`UNCONTROLLED_COLOUR` (neutral grey,
  drawn beneath the others); each Q*/W at mid-span has its own colour in
  Figs 8–9 and 11–13, and the run x/L = 0.5, Q*/W = 6 has the same colour in
  Figs 6–7 as in Figs 8–9. Flow speeds (Figs 2–3) and the two formulations
  (bifurcation diagram) have colours of their own.
* The legend sits outside the axes, to the right, so it covers no data; a figure of
  several panels has one legend for all.
* The figures beyond the paper (the bifurcation diagram, the comparison of
  controllers, the stability map of a vertical pipe) follow the same rules.
* Lengths of the tip response and of the pipe shapes in mm.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np

from pipeflow.paper.settings import (
    BASE_SEED,
    BASE_STD,
    DT,
    FIG6_Q_OVER_W,
    FLOW_SPEED,
    FLOW_SPEED_STABLE,
    MID_SPAN,
    Case,
)

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = [
    "DRAW",
    "FIGSIZE",
    "FLOW_SPEED_COLOURS",
    "FORMULATION_COLOURS",
    "LOCATION_COLOURS",
    "STYLE",
    "UNCONTROLLED_COLOUR",
    "WEIGHT_COLOURS",
    "CONTROLLER_COLOURS",
    "GRAVITY_COLOURS",
    "axes",
    "case_colour",
    "draw_bifurcation",
    "draw_controllers",
    "draw_gravity_map",
    "draw_figure_2",
    "draw_figure_3",
    "draw_figure_4",
    "draw_figure_5",
    "draw_figure_6",
    "draw_figure_7",
    "draw_figure_8",
    "draw_figure_9",
    "draw_figure_10",
    "draw_figure_11",
    "draw_figure_12",
    "draw_figure_13",
    "location_label",
    "style",
    "weight_label",
]

#: Size of every figure [in].
FIGSIZE = (7.2, 4.2)
#: matplotlib settings of every figure.
STYLE: dict[str, Any] = {
    "font.size": 9.0,
    "axes.titlesize": 10.0,
    "axes.labelsize": 9.0,
    "legend.fontsize": 8.5,
    "legend.title_fontsize": 8.5,
    "xtick.labelsize": 8.5,
    "ytick.labelsize": 8.5,
    "lines.linewidth": 1.4,
    "axes.grid": True,
    "grid.color": "0.88",
    "grid.linewidth": 0.6,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "savefig.dpi": 120,
}

#: The uncontrolled pipe, in every figure.
UNCONTROLLED_COLOUR = "0.55"
#: Q*/W (x/L = 0.5, Δt = 1 ms) -> colour, Figs 6–9 and 11–13 (Okabe–Ito palette).
WEIGHT_COLOURS: dict[float, str] = {1.0: "#E69F00", 2.0: "#009E73", 4.0: "#56B4E9", 5.0: "#CC79A7",
                                    6.0: "#0072B2"}
#: x/L (Q*/W = 6) -> colour, Figs 6–7; mid-span is the run Q*/W = 6 of Figs 8–9.
LOCATION_COLOURS: dict[float, str] = {0.2: "#D55E00", 0.4: "#882255", MID_SPAN: WEIGHT_COLOURS[6.0],
                                      0.7: "#999933"}
#: Flow speed [m/s] -> colour of the cost curves, Figs 2–3.
FLOW_SPEED_COLOURS: dict[float, str] = {FLOW_SPEED: "#000000", FLOW_SPEED_STABLE: "#44AA99"}
#: Formulation of the fluid terms -> colour, bifurcation diagram (both uncontrolled).
FORMULATION_COLOURS: dict[str, str] = {"paper": UNCONTROLLED_COLOUR, "consistent": "#332288"}
#: Controller -> colour, the comparison of controllers: the paper's law (21) at x/L = 0.5,
#: Q*/W = 6 has the colour of that setting in Figs 6–9.
CONTROLLER_COLOURS: dict[str, str] = {"paper (21)": WEIGHT_COLOURS[6.0], "LQR": "#CC3311", "two actuators": "#117733"}
#: γ (gravity parameter) -> colour, the stability map of a vertical pipe.
GRAVITY_COLOURS: dict[float, str] = {-10.0: "#D55E00", 0.0: "#000000", 10.0: "#56B4E9", 100.0: "#0072B2"}
#: Colour of anything not listed above.
_OTHER = "#AA4499"
#: Colormap of the time within the cycle, Figs 4–5 (viridis without its pale yellow end).
_CYCLE_CMAP = "viridis"
_CYCLE_CMAP_RANGE = (0.0, 0.88)

_F = TypeVar("_F", bound=Callable[..., Any])


@contextmanager
def style() -> Iterator[None]:
    """matplotlib settings :data:`STYLE` for the duration of the block."""
    import matplotlib

    with matplotlib.rc_context(STYLE):  # type: ignore[arg-type]
        yield


def _styled(draw: _F) -> _F:
    @functools.wraps(draw)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        with style():
            return draw(*args, **kwargs)

    return wrapper  # type: ignore[return-value]


def axes(ax: Axes | None) -> Axes:
    """`ax`, or the axes of a new :data:`FIGSIZE` figure with constrained layout."""
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=FIGSIZE, layout="constrained")
    return ax


def _figure(ax: Axes) -> Figure:
    return ax.get_figure(root=True)  # type: ignore[return-value]


def case_colour(case: Case) -> str:
    """The colour of run `case` in every figure (see the module notes)."""
    if not case.controlled:
        return UNCONTROLLED_COLOUR
    if case.location == MID_SPAN and case.q_over_w in WEIGHT_COLOURS:
        return WEIGHT_COLOURS[case.q_over_w]
    if case.q_over_w == FIG6_Q_OVER_W and case.location in LOCATION_COLOURS:
        return LOCATION_COLOURS[case.location]
    return _OTHER


def _case_style(case: Case) -> dict[str, Any]:
    """The uncontrolled line drawn a little wider, beneath the controlled ones."""
    return {"linewidth": 1.8, "zorder": 1} if not case.controlled else {"zorder": 2}


def _qlabel(q: float | None) -> str:
    return f"Q*/W = {q:g} (Δt = {DT * 1e3:g} ms)"


def location_label(case: Case) -> str:
    """Legend entry of a run of Figs 6–7: ``"x/L = 0.5"`` or ``"uncontrolled"``."""
    return f"x/L = {case.location:g}" if case.controlled else "uncontrolled"


def weight_label(case: Case) -> str:
    """Legend entry of a run of Figs 8–13: ``"Q*/W = 6"`` or ``"uncontrolled"`` (Δt in the legend title)."""
    return f"Q*/W = {case.q_over_w:g}" if case.controlled else "uncontrolled"


def _legend(ax: Axes, title: str | None = None) -> None:
    """The legend of `ax`'s labelled artists, outside the axes (right, top): it covers no data.

    On a figure of :func:`axes` (constrained layout) it is a figure legend placed beside
    all axes; on a figure of the caller's it is anchored just right of `ax`.
    """
    from matplotlib.layout_engine import ConstrainedLayoutEngine

    handles, labels = ax.get_legend_handles_labels()
    if not handles:
        return
    fig = _figure(ax)
    kw: dict[str, Any] = dict(title=title, frameon=False, alignment="left")
    if isinstance(fig.get_layout_engine(), ConstrainedLayoutEngine):
        fig.legend(handles, labels, loc="outside right upper", **kw)
    else:
        ax.legend(handles, labels, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, **kw)


def _series(runs: Mapping[Case, Any], label: Callable[[Case], str], *,
            controlled_only: bool = False) -> tuple[list[Any], dict[str, Any]]:
    """The runs to draw (uncontrolled first, beneath) with their labels, colours and styles."""
    cases = [c for c in runs if not c.controlled and not controlled_only] + [c for c in runs if c.controlled]
    return [runs[c] for c in cases], dict(labels=[label(c) for c in cases], colors=[case_colour(c) for c in cases],
                                          styles=[_case_style(c) for c in cases], legend=False)


# --------------------------------------------------------------------------------------
# Figs 2-3: cost against actuator location
# --------------------------------------------------------------------------------------


def _cost_line(ax: Axes, curve: Mapping[str, Any], **kwargs: Any) -> None:
    from pipeflow.plots import plot_cost_vs_location

    v = float(curve["flow_speed"])
    plot_cost_vs_location(curve["locations"], curve["cost"], ax=ax, label=f"v = {v:g} m/s", log=True, legend=False,
                          color=FLOW_SPEED_COLOURS.get(v, _OTHER), **kwargs)


@_styled
def draw_figure_2(data: Mapping[str, Any], ax: Axes | None = None) -> Axes:
    """Fig 2: cost J (eq. 15) against actuator location x/L at 22 m/s, on a log axis."""
    ax = axes(ax)
    _cost_line(ax, data)
    ax.set_title(f"Fig 2: cost vs actuator location, v = {FLOW_SPEED:g} m/s")
    _legend(ax, _qlabel(data["q_over_w"]))
    return ax


@_styled
def draw_figure_3(data: Mapping[str, Any], ax: Axes | None = None) -> Axes:
    """Fig 3: cost J against actuator location at 18 m/s, with the 22 m/s curve of Fig 2 for
    comparison (claim: the cost varies more with location at 22 m/s), on a log axis."""
    ax = axes(ax)
    _cost_line(ax, data)
    if "cost_22" in data:
        _cost_line(ax, dict(data, flow_speed=FLOW_SPEED, cost=data["cost_22"]), linestyle="--", linewidth=1.0,
                   markersize=4, zorder=1)
        ax.lines[-1].set_label(f"v = {FLOW_SPEED:g} m/s (Fig 2)")
    ax.set_title(f"Fig 3: cost vs actuator location, v = {FLOW_SPEED_STABLE:g} m/s")
    _legend(ax, _qlabel(data["q_over_w"]))
    return ax


# --------------------------------------------------------------------------------------
# Figs 4-5: one cycle, coloured by time
# --------------------------------------------------------------------------------------


def _cycle(data: Mapping[str, Any], ax: Axes | None, key: str, ylabel: str, scale: float) -> Axes:
    import matplotlib as mpl
    from matplotlib.colors import Normalize
    from matplotlib.lines import Line2D

    from pipeflow.plots import plot_shapes

    ax = axes(ax)
    period_ms = 1e3 * (data["cycle_end"] - data["cycle_start"])
    phase_ms = 1e3 * (np.asarray(data["t"]) - data["cycle_start"])
    lo, hi = _CYCLE_CMAP_RANGE
    cmap = mpl.colormaps[_CYCLE_CMAP]
    colours = [cmap(lo + (hi - lo) * p / period_ms) for p in phase_ms]
    plot_shapes(data["x_fine"], data[f"{key}_fine"], direction=data["direction"], ax=ax, ylabel=ylabel,
                colors=colours, scale=scale, legend=False)
    ax.axhline(0.0, color="0.3", linewidth=0.6, zorder=0)
    mappable = mpl.cm.ScalarMappable(norm=Normalize(0.0, period_ms),
                                     cmap=mpl.colors.ListedColormap(cmap(np.linspace(lo, hi, 256))))
    bar = _figure(ax).colorbar(mappable, ax=ax, pad=0.02, fraction=0.05)
    bar.set_label(f"time in the cycle t − t₀ [ms] (period {period_ms:.1f} ms)")
    proxies = [Line2D([], [], color="0.2", linestyle="-", label="downward motion"),
               Line2D([], [], color="0.2", linestyle=":", label="upward motion")]
    for line in ax.lines:  # the legend shows neutral proxies of the two styles, not one coloured snapshot
        line.set_label("_nolegend_")
    for p in proxies:
        ax.add_line(p)  # empty lines: they only carry the legend entries of the two styles
    _legend(ax, "tip velocity")
    return ax


@_styled
def draw_figure_4(data: Mapping[str, Any], ax: Axes | None = None) -> Axes:
    """Fig 4: w(x) at the instants of one limit cycle, coloured by time (solid: moving down; dotted: up)."""
    ax = _cycle(data, ax, "w", "transverse displacement w [mm]", 1e3)
    ax.set_title(f"Fig 4: one cycle of w(x), v = {data['flow_speed']:g} m/s (uncontrolled)")
    return ax


@_styled
def draw_figure_5(data: Mapping[str, Any], ax: Axes | None = None) -> Axes:
    """Fig 5: θ(x) at the instants of one limit cycle, coloured by time."""
    ax = _cycle(data, ax, "theta", "rotation θ [rad]", 1.0)
    ax.set_title(f"Fig 5: one cycle of θ(x), v = {data['flow_speed']:g} m/s (uncontrolled)")
    return ax


# --------------------------------------------------------------------------------------
# Figs 6-9: initial-disturbance response
# --------------------------------------------------------------------------------------


def _response_with_envelope(data: Mapping[str, Any], ax: Axes | None, label: Callable[[Case], str]) -> Axes:
    """Tip w [mm] on the main axes and, on a figure of its own, the peak |w| of each half
    cycle on a log axis beneath (where decay rates that overlap above are told apart)."""
    from pipeflow.plots import plot_tip_response

    env_ax = None
    if ax is None:
        import matplotlib.pyplot as plt

        fig, (ax, env_ax) = plt.subplots(2, 1, sharex=True, figsize=FIGSIZE, layout="constrained",
                                         height_ratios=(3, 2))
    results, opts = _series(data["runs"], label)
    plot_tip_response(results, ax=ax, unit="mm", **opts)
    if env_ax is not None:
        env = data["envelopes"]
        cases = [c for c in data["runs"] if not c.controlled] + [c for c in data["runs"] if c.controlled]
        for c in cases:
            t, peak = env[c]
            env_ax.semilogy(t, 1e3 * np.asarray(peak), color=case_colour(c), marker=".", markersize=3,
                            **_case_style(c))
        env_ax.set_xlabel(ax.get_xlabel())
        env_ax.set_ylabel("peak |w| per half cycle [mm]")
        ax.set_xlabel("")
    return ax


@_styled
def draw_figure_6(data: Mapping[str, Any], ax: Axes | None = None) -> Axes:
    """Fig 6: tip response, uncontrolled and for each actuator location at Q*/W = 6."""
    ax = _response_with_envelope(data, ax, location_label)
    ax.set_title(f"Fig 6: tip response, v = {FLOW_SPEED:g} m/s, {_qlabel(FIG6_Q_OVER_W)}")
    _legend(ax, "actuator")
    return ax


@_styled
def draw_figure_7(data: Mapping[str, Any], ax: Axes | None = None) -> Axes:
    """Fig 7: control moment for each actuator location at Q*/W = 6."""
    from pipeflow.plots import plot_control_input

    ax = axes(ax)
    results, opts = _series(data["runs"], location_label, controlled_only=True)
    plot_control_input(results, ax=ax, **opts)
    ax.set_title(f"Fig 7: control moment, v = {FLOW_SPEED:g} m/s, {_qlabel(FIG6_Q_OVER_W)}")
    _legend(ax, "actuator")
    return ax


@_styled
def draw_figure_8(data: Mapping[str, Any], ax: Axes | None = None) -> Axes:
    """Fig 8: tip response, uncontrolled and for each Q*/W at x/L = 0.5 (with the decay of the
    half-cycle peaks on a log axis beneath)."""
    ax = _response_with_envelope(data, ax, weight_label)
    ax.set_title(f"Fig 8: tip response, v = {FLOW_SPEED:g} m/s, x/L = {MID_SPAN:g}")
    _legend(ax, f"Δt = {DT * 1e3:g} ms")
    return ax


@_styled
def draw_figure_9(data: Mapping[str, Any], ax: Axes | None = None) -> Axes:
    """Fig 9: control moment for each Q*/W at x/L = 0.5."""
    from pipeflow.plots import plot_control_input

    ax = axes(ax)
    results, opts = _series(data["runs"], weight_label, controlled_only=True)
    plot_control_input(results, ax=ax, **opts)
    ax.set_title(f"Fig 9: control moment, v = {FLOW_SPEED:g} m/s, x/L = {MID_SPAN:g}")
    _legend(ax, f"Δt = {DT * 1e3:g} ms")
    return ax


# --------------------------------------------------------------------------------------
# Figs 10-13: random base excitation
# --------------------------------------------------------------------------------------


@_styled
def draw_figure_10(data: Mapping[str, Any], ax: Axes | None = None) -> Axes:
    """Fig 10: the random base acceleration record."""
    from pipeflow.plots import plot_base_acceleration

    ax = axes(ax)
    plot_base_acceleration(data["t"], data["base_acceleration"], ax=ax, linewidth=0.6, color="#000000")
    ax.set_title(f"Fig 10: random base acceleration (white Gaussian, std {BASE_STD:g} m/s², seed {BASE_SEED})")
    return ax


@_styled
def draw_figure_11(data: Mapping[str, Any], ax: Axes | None = None) -> Axes:
    """Fig 11: tip response relative to the base [mm], uncontrolled and for each Q*/W."""
    from pipeflow.plots import plot_tip_response

    ax = axes(ax)
    results, opts = _series(data["runs"], weight_label)
    plot_tip_response(results, ax=ax, unit="mm", **opts)
    ax.set_ylabel("tip displacement relative to the base w [mm]")
    ax.set_title(f"Fig 11: tip response under base excitation, v = {FLOW_SPEED:g} m/s, x/L = {MID_SPAN:g}")
    _legend(ax, f"Δt = {DT * 1e3:g} ms")
    return ax


@_styled
def draw_figure_12(data: Mapping[str, Any], ax: Axes | None = None) -> Axes:
    """Fig 12: control moment under base excitation for each Q*/W."""
    from pipeflow.plots import plot_control_input

    ax = axes(ax)
    results, opts = _series(data["runs"], weight_label, controlled_only=True)
    plot_control_input(results, ax=ax, **opts)
    ax.set_title(f"Fig 12: control moment under base excitation, v = {FLOW_SPEED:g} m/s, x/L = {MID_SPAN:g}")
    _legend(ax, f"Δt = {DT * 1e3:g} ms")
    return ax


@_styled
def draw_figure_13(data: Mapping[str, Any], ax: Axes | None = None) -> Axes:
    """Fig 13: Welch spectra of the base-excited tip response."""
    from pipeflow.plots import plot_spectrum

    ax = axes(ax)
    spectra = data["spectra"]
    cases = [c for c in spectra if not c.controlled] + [c for c in spectra if c.controlled]
    plot_spectrum([spectra[c] for c in cases], labels=[weight_label(c) for c in cases], ax=ax, fmax=40.0,
                  colors=[case_colour(c) for c in cases], styles=[_case_style(c) for c in cases], legend=False)
    ax.set_title(f"Fig 13: spectra of the tip response ({data['duration']:g} s records, "
                 f"{data['resolution']:.2g} Hz bins), v = {FLOW_SPEED:g} m/s")
    _legend(ax, f"Δt = {DT * 1e3:g} ms")
    return ax


# --------------------------------------------------------------------------------------
# Beyond the paper: the bifurcation diagram
# --------------------------------------------------------------------------------------


@_styled
def draw_bifurcation(data: Mapping[str, Any], ax: Axes | None = None) -> Axes:
    """Squared limit-cycle amplitude A² against flow speed, with each formulation's
    least-squares line A² = slope·(v − v_cr) + intercept and the linear critical speed.

    `data`: ``critical_speed`` [m/s] and ``curves``, formulation -> dict with
    ``flow_speed``, ``amplitude`` [m], ``fit_speed``, ``fit_amplitude_squared`` [m²],
    ``slope`` [m²/(m/s)], ``onset`` [m/s] and ``r_squared``.
    """
    from pipeflow.plots import plot_bifurcation

    ax = axes(ax)
    markers = {"paper": dict(marker="o", markersize=7), "consistent": dict(marker="s", markersize=5,
                                                                         markerfacecolor="none")}
    for form, c in data["curves"].items():
        colour = FORMULATION_COLOURS.get(form, _OTHER)
        plot_bifurcation(c["flow_speed"], c["amplitude"], ax=ax, squared=True, legend=False, color=colour,
                         linestyle="none", label=f"{form} formulation", **markers.get(form, {}))
        ax.plot(c["fit_speed"], c["fit_amplitude_squared"], color=colour, linewidth=1.0, linestyle="--",
                label=f"its line, onset {c['onset']:.2f} m/s (R² = {c['r_squared']:.3f})")
    vcr = data["critical_speed"]
    ax.axvline(vcr, color="#AA3377", linewidth=0.9, linestyle=":", label=f"linear critical speed {vcr:.2f} m/s")
    ax.set_ylim(bottom=0.0)
    ax.set_title("Uncontrolled limit cycle (supercritical Hopf)")
    _legend(ax, "fits A² = a (v − v₀)")
    return ax


# --------------------------------------------------------------------------------------
# Beyond the paper: the comparison of controllers, the stability map of a vertical pipe
# --------------------------------------------------------------------------------------


def _actuator_text(actuators: Any) -> str:
    return "x/L = " + ", ".join(f"{a:g}" for a in actuators)


@_styled
def draw_controllers(data: Mapping[str, Any], ax: Sequence[Axes] | None = None) -> Axes:
    """The tip responses of the three controllers, one panel per flow speed, one legend for all.

    `data`: ``panels``, flow speed [m/s] -> controller -> dict with ``t`` [s], ``w`` (the
    tip w [m]) and ``actuators`` (x/L), as built by
    :func:`pipeflow.paper.registry.controllers_data`.

    Parameters
    ----------
    data : mapping
        The responses to draw.
    ax : sequence of matplotlib Axes, optional
        One per flow speed (None: a new figure of :data:`FIGSIZE`'s width).

    Returns
    -------
    matplotlib.axes.Axes
        The top panel (its figure holds the others).
    """
    panels = data["panels"]
    speeds = list(panels)
    if ax is None:
        import matplotlib.pyplot as plt

        fig, grid = plt.subplots(len(speeds), 1, sharex=True, squeeze=False, layout="constrained",
                                 figsize=(FIGSIZE[0], 1.6 * len(speeds) + 1.2))
        panel_axes: list[Axes] = list(grid[:, 0])
    else:
        panel_axes = list(ax)
    for a, v in zip(panel_axes, speeds, strict=True):
        for name, r in panels[v].items():
            label = f"{name}, {_actuator_text(r['actuators'])}" if name != "two actuators" else name
            a.plot(r["t"], 1e3 * np.asarray(r["w"]), color=CONTROLLER_COLOURS.get(name, _OTHER), label=label)
        pair = panels[v].get("two actuators")
        a.set_title(f"v = {v:g} m/s" + (f" (two actuators at {_actuator_text(pair['actuators'])})" if pair else ""),
                    loc="left", fontsize=STYLE["font.size"])
        a.set_ylabel("tip w [mm]")
    for a in panel_axes[:-1]:
        a.set_xlabel("")
    panel_axes[-1].set_xlabel("time t [s]")
    top = panel_axes[0]
    fig = _figure(top)
    fig.suptitle("Beyond the paper: the paper's law (21), LQR and two actuators", fontsize=STYLE["axes.titlesize"])
    # one legend for all panels, beneath them (the suptitle holds the top): it covers no data
    handles, labels = top.get_legend_handles_labels()
    from matplotlib.layout_engine import ConstrainedLayoutEngine

    if isinstance(fig.get_layout_engine(), ConstrainedLayoutEngine):
        fig.legend(handles, labels, loc="outside lower center", ncols=len(handles), frameon=False)
    else:
        panel_axes[-1].legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, -0.3), ncols=len(handles),
                              frameon=False)
    return top


@_styled
def draw_gravity_map(data: Mapping[str, Any], ax: Axes | None = None) -> Axes:
    """The β–u stability map of a vertical pipe: for each γ the line u_cr(β) (the first loss
    of stability), a filled marker where stability is lost and an open one where it is
    regained; the markers off the lines are the further changes of stability.

    `data`: ``curves``, γ -> dict with ``beta``, ``u_cr`` (one per β) and ``lost``,
    ``regained`` ((k, 2) arrays of (β, u)), as built by
    :func:`pipeflow.paper.registry.gravity_map_data`.
    """
    from matplotlib.lines import Line2D

    ax = axes(ax)
    marker: dict[str, Any] = dict(linestyle="none", marker="o", markersize=4.5, markeredgewidth=1.1)
    for g, c in data["curves"].items():
        colour = GRAVITY_COLOURS.get(g, _OTHER)
        side = " (standing)" if g < 0 else " (hanging)" if g > 0 else " (horizontal)"
        ax.plot(c["beta"], c["u_cr"], color=colour, label=f"γ = {g:g}{side}".replace("-", "−"))
        lost, regained = np.asarray(c["lost"]).reshape(-1, 2), np.asarray(c["regained"]).reshape(-1, 2)
        ax.plot(lost[:, 0], lost[:, 1], color=colour, markerfacecolor=colour, label="_lost", **marker)
        ax.plot(regained[:, 0], regained[:, 1], color=colour, markerfacecolor="none", label="_regained", **marker)
    proxies = [Line2D([], [], color="0.3", markerfacecolor="0.3", label="stability lost", **marker),
               Line2D([], [], color="0.3", markerfacecolor="none", label="stability regained", **marker),
               Line2D([], [], linestyle="none", marker="none", label="markers off the lines:\nfurther changes at higher u")]
    for p in proxies:
        ax.add_line(p)  # empty lines: they only carry the legend entries of the markers
    ax.set_xlabel("mass ratio β [–]")
    ax.set_ylabel("dimensionless flow speed u [–]")
    ax.set_ylim(bottom=0.0)
    ax.set_title("Beyond the paper: stability of a vertical pipe, u_cr(β) for each γ")
    _legend(ax, "γ = (μp + μf) g L³/EI")
    return ax


#: Figure name -> its drawing function.
DRAW: dict[str, Callable[[Mapping[str, Any], Axes | None], Axes]] = {
    "fig2": draw_figure_2,
    "fig3": draw_figure_3,
    "fig4": draw_figure_4,
    "fig5": draw_figure_5,
    "fig6": draw_figure_6,
    "fig7": draw_figure_7,
    "fig8": draw_figure_8,
    "fig9": draw_figure_9,
    "fig10": draw_figure_10,
    "fig11": draw_figure_11,
    "fig12": draw_figure_12,
    "fig13": draw_figure_13,
    "bifurcation": draw_bifurcation,
    "gravity_map": draw_gravity_map,
}
