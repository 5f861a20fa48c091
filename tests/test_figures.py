"""The figures of ``pipeflow reproduce`` read at a glance.

Every figure of Lin & Tsai (1997) §4 (Figs 2–13) and the bifurcation diagram is
drawn from the paper's runs (22 m/s, Δt = 1 ms, 0.9 s; 2 s for Figs 4–5, 10 s
for Fig 13) and checked for what a reader needs:

* labelled axes with units, one figure size for all;
* no data point inside a legend box (the box taken to data coordinates after
  ``fig.canvas.draw()``);
* one colour per run across all figures, the uncontrolled pipe always the
  same neutral colour, different runs of one figure in different colours;
* the cost of Figs 2–3 on a log axis; tip lengths in mm; Figs 4–5 coloured
  by time and interpolated between the nodes; Fig 13 without zero padding;
  the bifurcation diagram as A² against v with its fit.

The helpers that prepare drawn data are checked against closed forms: the
Hermite interpolation reproduces a cubic exactly, and the half-cycle peaks
of a decaying sinusoid A e^(−σt) sin(2π f t) lie on A e^(−σt).
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import re
import warnings

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.colors import to_rgba
from pipeflow import paper
from pipeflow.analysis import bifurcation_diagram
from pipeflow.paper import figures, registry

UNIT = re.compile(r"\[[^\]]+\]")
NAMES = [*paper.FIGURES, "bifurcation"]


@pytest.fixture(scope="module")
def runs():
    names = [*paper.FIGURES, *(f"bifurcation_{f}" for f in paper.BIFURCATION_FORMULATIONS)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the run diagnostics of the paper's scheme are tested elsewhere
        return paper.run_scenarios(None, names)


@pytest.fixture(scope="module")
def drawn(runs):
    out = {}
    for name in paper.FIGURES:
        out[name] = paper.figure_result(name, runs)
    bif = {f: bifurcation_diagram(list(runs[f"bifurcation_{f}", paper.BIFURCATION_DURATION].values()))
           for f in paper.BIFURCATION_FORMULATIONS}
    out["bifurcation"] = registry.bifurcation_figure(bif)
    for res in out.values():
        res.figure.canvas.draw()
    yield out
    plt.close("all")


def _legends(fig):
    return [*fig.legends, *[ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]]


@pytest.mark.parametrize("name", NAMES)
def test_every_axis_is_labelled_with_a_unit(drawn, name):
    fig = drawn[name].figure
    for ax in fig.axes:
        labels = [ax.get_ylabel()] if hasattr(ax, "_colorbar") else [ax.get_xlabel(), ax.get_ylabel()]
        if ax.get_xlabel() == "" and any(other.get_shared_x_axes().joined(ax, other) and other is not ax
                                         for other in fig.axes):
            labels = [ax.get_ylabel()]  # the upper panel shares the time axis labelled beneath
        for label in labels:
            assert label and UNIT.search(label), f"{name}: axis label {label!r} has no [unit]"


@pytest.mark.parametrize("name", NAMES)
def test_no_data_point_lies_inside_a_legend(drawn, name):
    fig = drawn[name].figure
    legends = _legends(fig)
    if name not in ("fig10",):
        assert legends, f"{name} has no legend"
    for legend in legends:
        box = legend.get_window_extent()
        for ax in fig.axes:
            inv = ax.transData.inverted()
            (x0, y0), (x1, y1) = inv.transform([[box.x0, box.y0], [box.x1, box.y1]])
            (vx0, vx1), (vy0, vy1) = sorted(ax.get_xlim()), sorted(ax.get_ylim())
            for line in ax.lines:
                xy = np.asarray(line.get_xydata(), dtype=float)
                if xy.size == 0:
                    continue
                x, y = xy[:, 0], xy[:, 1]
                visible = (x >= vx0) & (x <= vx1) & (y >= vy0) & (y <= vy1)
                inside = visible & (x > min(x0, x1)) & (x < max(x0, x1)) & (y > min(y0, y1)) & (y < max(y0, y1))
                assert not inside.any(), (f"{name}: {inside.sum()} points of {line.get_label()!r} inside the legend "
                                          f"at x = {x[inside][:3]}, y = {y[inside][:3]}")


def test_every_figure_has_one_size(drawn):
    sizes = {name: tuple(np.round(res.figure.get_size_inches(), 3)) for name, res in drawn.items()}
    assert set(sizes.values()) == {figures.FIGSIZE}, sizes


#: Figure -> how its legend names a run.
RUN_FIGURES = {"fig6": figures.location_label, "fig7": figures.location_label, "fig8": figures.weight_label,
               "fig9": figures.weight_label, "fig11": figures.weight_label, "fig12": figures.weight_label,
               "fig13": figures.weight_label}


def _case_lines(name, res):
    """Case -> colour of its line on the main axes, found by its legend label."""
    colour_of = {line.get_label(): to_rgba(line.get_color()) for line in res.figure.axes[0].lines}
    runs = res.data.get("spectra") or res.data["runs"]
    return {case: colour_of[RUN_FIGURES[name](case)] for case in runs if RUN_FIGURES[name](case) in colour_of}


def test_one_colour_per_run_across_figures_and_uncontrolled_neutral(drawn):
    colour: dict = {}
    for name in RUN_FIGURES:
        lines = _case_lines(name, drawn[name])
        runs = drawn[name].data.get("spectra") or drawn[name].data["runs"]
        assert set(lines) == set(runs), name
        assert len(set(lines.values())) == len(lines), f"{name}: two runs share a colour"
        for case, rgba in lines.items():
            key = (case.location, case.q_over_w)  # the same control setting, whatever the start
            assert colour.setdefault(key, rgba) == rgba, f"{name}: {case} changes colour"
            if not case.controlled:
                assert rgba == to_rgba(figures.UNCONTROLLED_COLOUR)
                assert np.ptp(rgba[:3]) == 0.0  # a neutral grey
    # the run x/L = 0.5, Q*/W = 6 is the same in Fig 6 and Fig 8: one colour
    assert colour[(0.5, 6.0)] == to_rgba(figures.WEIGHT_COLOURS[6.0])


def test_cost_figures_use_a_log_axis_and_fig3_shows_both_speeds(drawn):
    for name in ("fig2", "fig3"):
        assert drawn[name].figure.axes[0].get_yscale() == "log"
    labels = [line.get_label() for line in drawn["fig3"].figure.axes[0].lines]
    assert any("18 m/s" in lab for lab in labels) and any("22 m/s" in lab for lab in labels)


@pytest.mark.parametrize("name", ["fig6", "fig8", "fig11"])
def test_tip_responses_are_drawn_in_millimetres(drawn, name):
    res = drawn[name]
    ax = res.figure.axes[0]
    assert "[mm]" in ax.get_ylabel()
    case, result = next(iter(res.data["runs"].items()))
    line = next(ln for ln in ax.lines if ln.get_label() == RUN_FIGURES[name](case))
    np.testing.assert_allclose(line.get_ydata(), 1e3 * result.tip_displacement)


@pytest.mark.parametrize("name", ["fig6", "fig8"])
def test_decay_panel_tells_the_weights_apart(drawn, name):
    """The log panel beneath shows one line per run, starting at the initial 50 mm."""
    fig = drawn[name].figure
    top, bottom = fig.axes[:2]
    assert bottom.get_yscale() == "log"
    assert len([ln for ln in bottom.lines if len(ln.get_xdata())]) == len(drawn[name].data["runs"])
    for line in bottom.lines:
        assert line.get_ydata()[0] == pytest.approx(1e3 * paper.INITIAL_TIP, rel=1e-6)


@pytest.mark.parametrize("name", ["fig4", "fig5"])
def test_cycle_shapes_are_coloured_by_time_and_smooth(drawn, name):
    res = drawn[name]
    ax = res.figure.axes[0]
    shapes = [ln for ln in ax.lines if len(ln.get_xdata()) > 0 and ln.get_label() == "_nolegend_"
              and len(ln.get_xdata()) > res.data["x"].size]
    assert len(shapes) == len(res.data["t"])
    colours = [to_rgba(ln.get_color()) for ln in shapes]
    assert len(set(colours)) == len(colours)  # one colour per instant
    assert any(hasattr(a, "_colorbar") or a.get_label() == "<colorbar>" for a in res.figure.axes[1:])
    n_elements = res.data["x"].size - 1
    assert len(shapes[0].get_xdata()) >= 8 * n_elements  # interpolated between the nodes, not straight segments


def test_fig13_spectra_have_no_zero_padding(drawn):
    fs = 1.0 / paper.DT
    for spec in drawn["fig13"].data["spectra"].values():
        assert spec.nfft == registry.SPECTRUM_NPERSEG
        np.testing.assert_allclose(np.diff(spec.frequency), fs / registry.SPECTRUM_NPERSEG)


def test_bifurcation_figure_plots_squared_amplitude_with_fit_and_labelled_critical_speed(drawn, runs):
    res = drawn["bifurcation"]
    ax = res.figure.axes[0]
    assert "A²" in ax.get_ylabel() and "[m²]" in ax.get_ylabel()
    labels = [t.get_text() for lg in _legends(res.figure) for t in lg.get_texts()]
    assert any("critical speed" in lab for lab in labels)
    assert sum("its line" in lab for lab in labels) == len(paper.BIFURCATION_FORMULATIONS)
    for form, curve in res.data["curves"].items():
        marks = next(ln for ln in ax.lines if ln.get_label() == f"{form} formulation")
        np.testing.assert_allclose(marks.get_ydata(), np.asarray(curve["amplitude"]) ** 2)


# --------------------------------------------------------------------------------------
# the data helpers, against closed forms
# --------------------------------------------------------------------------------------


def test_hermite_interpolation_reproduces_a_cubic_exactly():
    length = 0.6858
    x = np.linspace(0.0, length, 11)

    def w(s):
        return 0.02 * (s / length) ** 2 - 0.05 * (s / length) ** 3

    def dw(s):
        return (0.04 * s / length**2) - 0.15 * s**2 / length**3

    theta = np.arcsin(dw(x))
    x_fine, w_fine, theta_fine = registry.hermite_shapes(x, w(x)[None, :], theta[None, :], points_per_element=7)
    assert x_fine[0] == 0.0 and x_fine[-1] == length and x_fine.size == 7 * 10 + 1
    np.testing.assert_allclose(w_fine[0], w(x_fine), atol=1e-15)
    np.testing.assert_allclose(np.sin(theta_fine[0]), dw(x_fine), atol=1e-14)


def test_peak_envelope_of_a_decaying_sinusoid_follows_its_exponential():
    amplitude, sigma, f = 0.05, 3.0, 10.0
    t = np.arange(0.0, 0.9, 1e-4)
    w = amplitude * np.exp(-sigma * t) * np.cos(2 * np.pi * f * t)
    tp, peak = registry.peak_envelope(t, w)
    # d/dt [e^(−σt) cos ωt] = 0 at ωt = kπ − atan(σ/ω), where |w| = A e^(−σt) cos(atan(σ/ω))
    omega = 2 * np.pi * f
    shift = np.arctan(sigma / omega) / omega
    assert tp.size == pytest.approx(2 * f * 0.9, abs=1)
    np.testing.assert_allclose(tp[1:-1], np.arange(1, tp.size - 1) / (2 * f) - shift, atol=1e-4)
    t_exact = np.arange(1, tp.size - 1) / (2 * f) - shift
    np.testing.assert_allclose(peak[1:-1], amplitude * np.exp(-sigma * t_exact) * np.cos(np.arctan(sigma / omega)),
                               rtol=1e-4)  # sampled every 1e-4 s: within (ω·dt/2)²/2 of the true peak
    assert peak[0] == amplitude  # the start, t = 0


# --------------------------------------------------------------------------------------
# the figures beyond the paper: the stability map of a vertical pipe, the controllers
# --------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def gravity_map():
    from pipeflow.analysis import stability_map

    smap = stability_map((-10.0, 0.0, 100.0), betas=(0.2, 0.5, 0.95))
    res = registry.gravity_map_figure(smap)
    res.figure.canvas.draw()
    yield smap, res
    plt.close(res.figure)


def test_gravity_map_has_a_title_and_a_legend_for_its_markers(gravity_map):
    smap, res = gravity_map
    ax = res.figure.axes[0]
    assert ax.get_title()
    handles = {t.get_text(): h for lg in _legends(res.figure) for t, h in zip(lg.get_texts(), lg.legend_handles)}
    lost = next(h for text, h in handles.items() if "lost" in text)
    regained = next(h for text, h in handles.items() if "regained" in text)
    assert lost.get_marker() == regained.get_marker() == "o"
    assert lost.get_markerfacecolor() != "none" and regained.get_markerfacecolor() == "none"
    assert any("off the lines" in text for text in handles)
    assert sum(text.startswith("γ = ") for text in handles) == len(smap.gammas)


def test_gravity_map_marks_every_boundary_filled_when_lost_and_open_when_regained(gravity_map):
    """Every (β, u) of the map's boundaries is drawn once, filled where stability is lost and
    open where it is regained, in its γ's colour; the lines are u_cr(β), the first loss."""
    smap, res = gravity_map
    ax = res.figure.axes[0]
    drawn: dict = {"lost": [], "regained": []}
    for line in ax.lines:
        if line.get_marker() != "o" or len(line.get_xdata()) == 0:
            continue
        kind = "regained" if line.get_markerfacecolor() == "none" else "lost"
        drawn[kind] += [(to_rgba(line.get_color()), x, y) for x, y in line.get_xydata()]
    for kind in drawn:
        expect = sorted((to_rgba(figures.GRAVITY_COLOURS[g]), float(b), float(u)) for g in smap.gammas
                        for b, bs in zip(smap.betas, smap.boundaries[g], strict=True) for u, k in bs if k == kind)
        assert sorted(drawn[kind]) == expect, kind
    for g in smap.gammas:
        line = next(ln for ln in ax.lines if ln.get_label().startswith(f"γ = {g:g}".replace("-", "−")))
        np.testing.assert_array_equal(line.get_ydata(), smap.first_loss(g))


def _comparison():
    """A comparison of three controllers at two speeds, with decaying sinusoids as responses."""
    from pipeflow.paper.controllers import ControllerComparison, ControllerRow

    t = np.linspace(0.0, 0.9, 901)
    rows, responses = [], {}
    for v in (18.0, 22.0):
        for k, (name, acts) in enumerate((("paper (21)", (0.5,)), ("LQR", (0.5,)), ("two actuators", (0.3, 0.6)))):
            w = 0.05 * np.exp(-(3.0 + k) * t) * np.cos(2 * np.pi * 10.0 * t)
            rows.append(ControllerRow(v, name, acts, 1.0, 0.03, 0.5, 1e-3))
            responses[v, name] = (t, w)
    return ControllerComparison(rows, {18.0: 1.0, 22.0: 1.0}, {}, responses)


def test_controllers_figure_in_the_papers_style_with_one_legend_for_all_panels():
    comp = _comparison()
    res = registry.controllers_figure(comp)
    fig = res.figure
    fig.canvas.draw()
    try:
        panels = [ax for ax in fig.axes if ax.lines]
        assert len(panels) == 2
        assert fig.get_suptitle()
        legends = _legends(fig)
        assert len(legends) == 1  # once for all panels
        labels = [t.get_text() for t in legends[0].get_texts()]
        assert len(labels) == 3 and all(any(name in lab for lab in labels) for name in figures.CONTROLLER_COLOURS)
        for ax, v in zip(panels, (18.0, 22.0), strict=True):
            assert f"{v:g} m/s" in ax.get_title(loc="left") and "x/L = 0.3, 0.6" in ax.get_title(loc="left")
            for line in ax.lines:
                name = next(n for n in figures.CONTROLLER_COLOURS if line.get_label().startswith(n))
                assert to_rgba(line.get_color()) == to_rgba(figures.CONTROLLER_COLOURS[name])  # the figures' palette
                np.testing.assert_allclose(line.get_ydata(), 1e3 * comp.responses[v, name][1])  # in mm
            assert ax.get_ylabel() and UNIT.search(ax.get_ylabel())
            assert ax.xaxis.get_gridlines()[0].get_visible()  # the style of Figs 2–13: a grid
            assert not ax.spines["top"].get_visible()
        assert UNIT.search(panels[-1].get_xlabel())
        # the paper's law at x/L = 0.5, Q*/W = 6 has the colour of that setting in Figs 6–9
        assert figures.CONTROLLER_COLOURS["paper (21)"] == figures.WEIGHT_COLOURS[6.0]
        box = legends[0].get_window_extent()
        for ax in panels:  # the legend covers no panel
            assert not box.overlaps(ax.get_window_extent())
    finally:
        plt.close(fig)


def test_the_figures_beyond_the_paper_have_captions():
    for name in ("bifurcation", "controllers", "gravity_map"):
        assert registry.CAPTIONS[name].startswith("Beyond the paper")
