"""Plotting helpers for the figures of Lin & Tsai (1997).

These functions only draw data they are given. They run no simulation,
eigenvalue solve or FFT. Compute the data first, with
``pipeflow.simulate``, :func:`pipeflow.spectral.spectrum` and so on, and
pass the results in.

Every function

* takes ``ax=None`` and draws on ``ax``, or on a new ``plt.subplots()``
  figure when `ax` is None;
* returns the :class:`matplotlib.axes.Axes` it drew on;
* passes extra keyword arguments to the matplotlib line call, so callers
  can restyle;
* labels both axes with SI units (lengths optionally in mm, ``unit="mm"``);
* takes ``legend=False`` so that the caller can place the legend (for
  example outside the axes), and per-line ``colors`` / ``styles``.

matplotlib is imported inside the functions, so importing this module is
cheap and does not select a backend.

=========================  ===========================================
function                   paper figures
=========================  ===========================================
plot_cost_vs_location      Figs. 2, 3 (cost J of eq. 15 vs x/L)
plot_shapes                Figs. 4, 5 (one vibration cycle)
plot_tip_response          Figs. 6, 8, 11
plot_control_input         Figs. 7, 9, 12
plot_base_acceleration     Fig. 10
plot_spectrum              Fig. 13
plot_argand                eigenvalue loci vs flow speed
plot_bifurcation           limit-cycle amplitude vs flow speed
plot_energy                energy history
=========================  ===========================================
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from matplotlib.axes import Axes

__all__ = [
    "plot_argand",
    "plot_base_acceleration",
    "plot_bifurcation",
    "plot_control_input",
    "plot_cost_vs_location",
    "plot_energy",
    "plot_shapes",
    "plot_spectrum",
    "plot_stability_map",
    "plot_tip_response",
]

_TIME_LABEL = "time t [s]"


def _axes(ax: Axes | None) -> Axes:
    """Return `ax`, or the Axes of a new figure when `ax` is None."""
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots()
    return ax


def _as_list(items: Any) -> list[Any]:
    """Wrap a single object in a list; pass lists and tuples through.

    Only lists and tuples count as collections, because a single result
    object may itself be iterable.
    """
    if isinstance(items, (list, tuple)):
        return list(items)
    return [items]


def _labels(labels: Sequence[str] | None, kwargs: dict[str, Any], n: int) -> list[str | None]:
    """Resolve per-line labels from `labels` or a single ``label=`` keyword."""
    label = kwargs.pop("label", None)
    if labels is not None:
        if label is not None:
            raise TypeError("give either `labels` or `label`, not both.")
        given: list[str | None] = [labels] if isinstance(labels, str) else list(labels)
        if len(given) != n:
            raise ValueError(f"`labels` must have one entry per curve ({n}), got {len(given)}.")
        return given
    if label is not None:
        if n != 1:
            raise ValueError(f"`label` labels a single curve; use `labels` for {n} curves.")
        return [label]
    return [None] * n


def _legend_if_labelled(ax: Axes, labels: Sequence[str | None], legend: bool = True) -> None:
    if legend and any(lab is not None for lab in labels):
        ax.legend()


#: Length units a displacement axis can be drawn in: name -> metres per unit.
LENGTH_UNITS = {"m": 1.0, "mm": 1e-3}


def _length_scale(unit: str) -> float:
    """1 / (metres per `unit`): the factor that turns metres into `unit`."""
    if unit not in LENGTH_UNITS:
        raise ValueError(f"`unit` = {unit!r} is invalid: expected one of {', '.join(LENGTH_UNITS)}.")
    return 1.0 / LENGTH_UNITS[unit]


def _per_line(option: Any, n: int, name: str) -> list[Any]:
    """`option` (one value per line, or None) as a list of n values."""
    if option is None:
        return [None] * n
    values = list(option)
    if len(values) != n:
        raise ValueError(f"`{name}` must have one entry per curve ({n}), got {len(values)}.")
    return values


def _line_kwargs(base: dict[str, Any], color: Any, style: Any) -> dict[str, Any]:
    kw = dict(base)
    if color is not None:
        kw["color"] = color
    if style is not None:
        kw.update(style)
    return kw


def plot_tip_response(
    results: Any,
    *,
    labels: Sequence[str] | None = None,
    ax: Axes | None = None,
    colors: Sequence[Any] | None = None,
    styles: Sequence[dict[str, Any] | None] | None = None,
    unit: str = "m",
    legend: bool = True,
    **kwargs: Any,
) -> Axes:
    """Plot the vertical tip displacement against time (Figs. 6, 8, 11).

    Parameters
    ----------
    results : object or list of objects
        Each has ``t``, shape (n,), the time [s], and ``tip_displacement``,
        shape (n,), the vertical tip displacement w [m]. In the
        base-excitation case of Fig. 11 this displacement is relative to
        the base.
    labels : sequence of str, optional
        One legend entry per result, e.g. ``["uncontrolled", "Q*/W = 6"]``.
        A single result can use ``label=...`` instead.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on. The default creates a new figure.
    colors : sequence, optional
        One matplotlib colour per result (default: the colour cycle).
    styles : sequence of dict or None, optional
        Extra :meth:`~matplotlib.axes.Axes.plot` arguments per result (e.g.
        ``{"linewidth": 2, "zorder": 1}``), on top of `kwargs`.
    unit : {"m", "mm"}, default "m"
        Length unit of the y axis (the data are in metres).
    legend : bool, default True
        Draw a legend inside the axes when lines are labelled. Pass False to
        place the legend yourself (e.g. outside the axes).
    **kwargs
        Passed to :meth:`~matplotlib.axes.Axes.plot` for every line.

    Returns
    -------
    matplotlib.axes.Axes
        One line per result.
    """
    items = _as_list(results)
    labs = _labels(labels, kwargs, len(items))
    cols = _per_line(colors, len(items), "colors")
    sty = _per_line(styles, len(items), "styles")
    scale = _length_scale(unit)
    ax = _axes(ax)
    for res, lab, col, st in zip(items, labs, cols, sty, strict=True):
        ax.plot(np.asarray(res.t), scale * np.asarray(res.tip_displacement), label=lab,
                **_line_kwargs(kwargs, col, st))
    ax.set_xlabel(_TIME_LABEL)
    ax.set_ylabel(f"tip displacement w [{unit}]")
    _legend_if_labelled(ax, labs, legend)
    return ax


def plot_control_input(
    results: Any,
    *,
    labels: Sequence[str] | None = None,
    ax: Axes | None = None,
    actuator: int = 0,
    colors: Sequence[Any] | None = None,
    styles: Sequence[dict[str, Any] | None] | None = None,
    legend: bool = True,
    **kwargs: Any,
) -> Axes:
    """Plot one actuator's control moment against time (Figs. 7, 9, 12).

    Parameters
    ----------
    results : object or list of objects
        Each has ``t``, shape (n,), the time [s], and ``control_input``,
        shape (n, r), the control moments F of eq. (21) [N·m], one column
        per actuator. A 1-D ``control_input`` counts as one actuator.
    labels : sequence of str, optional
        One legend entry per result. A single result can use ``label=``.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on. The default creates a new figure.
    actuator : int, default 0
        Column of ``control_input`` to plot.
    colors : sequence, optional
        One matplotlib colour per line (default: the colour cycle).
    styles : sequence of dict or None, optional
        Extra plot arguments per line, on top of `kwargs`.
    legend : bool, default True
        Draw a legend inside the axes when lines are labelled. Pass False to
        place the legend yourself (e.g. outside the axes).
    **kwargs
        Passed to :meth:`~matplotlib.axes.Axes.plot` for every line.

    Returns
    -------
    matplotlib.axes.Axes
        One line per result.

    Raises
    ------
    ValueError
        If a result has no column `actuator` (for example an uncontrolled
        run with zero actuators).
    """
    items = _as_list(results)
    labs = _labels(labels, kwargs, len(items))
    columns = []
    for i, res in enumerate(items):
        u = np.asarray(res.control_input)
        if u.ndim == 1:
            u = u[:, np.newaxis]
        if u.ndim != 2 or not -u.shape[1] <= actuator < u.shape[1]:
            raise ValueError(
                f"`actuator` must index a column of `control_input` of result {i} "
                f"(shape {u.shape}), got {actuator}."
            )
        columns.append(u[:, actuator])
    cols = _per_line(colors, len(items), "colors")
    sty = _per_line(styles, len(items), "styles")
    ax = _axes(ax)
    for res, column, lab, colour, st in zip(items, columns, labs, cols, sty, strict=True):
        ax.plot(np.asarray(res.t), column, label=lab, **_line_kwargs(kwargs, colour, st))
    ax.set_xlabel(_TIME_LABEL)
    ax.set_ylabel("control moment F [N·m]")
    _legend_if_labelled(ax, labs, legend)
    return ax


def plot_cost_vs_location(
    locations: Any,
    costs: Any,
    *,
    ax: Axes | None = None,
    label: str | None = None,
    log: bool = False,
    legend: bool = True,
    **kwargs: Any,
) -> Axes:
    """Plot control cost against actuator location (Figs. 2, 3).

    Parameters
    ----------
    locations : array_like, shape (m,)
        Actuator positions as a fraction x/L of the pipe length [-].
    costs : array_like, shape (m,)
        Control cost J of eq. (15) for each location. J has no fixed SI
        unit: it carries the units of the weights Q and W, which the paper
        gives as plain numbers (Q*/W = 1). The y label therefore names
        the quantity without a unit.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on. The default creates a new figure.
    label : str, optional
        Legend entry, e.g. ``"v = 22 m/s"``.
    log : bool, default False
        Logarithmic cost axis: equal ratios of J look equal, so a variation of
        a few per cent stays visible next to a cost many times larger.
    legend : bool, default True
        Draw a legend inside the axes when the line is labelled.
    **kwargs
        Passed to :meth:`~matplotlib.axes.Axes.plot`. The default marker is
        ``"o"``.

    Returns
    -------
    matplotlib.axes.Axes
        One line (markers joined by a line).
    """
    kwargs.setdefault("marker", "o")
    ax = _axes(ax)
    ax.plot(np.asarray(locations), np.asarray(costs), label=label, **kwargs)
    if log:
        ax.set_yscale("log")
    ax.set_xlabel("actuator location x/L [-]")
    ax.set_ylabel("control cost J, eq. (15) [-] (W = 1)")
    _legend_if_labelled(ax, [label], legend)
    return ax


def plot_shapes(
    x: Any,
    shapes: Any,
    *,
    direction: Any = None,
    ax: Axes | None = None,
    ylabel: str = "transverse displacement w [m]",
    colors: Sequence[Any] | None = None,
    scale: float = 1.0,
    legend: bool = True,
    **kwargs: Any,
) -> Axes:
    """Plot snapshots of the deflected pipe over one cycle (Figs. 4, 5).

    Parameters
    ----------
    x : array_like, shape (n_nodes,)
        Node positions along the undeformed pipe [m], from the clamp at
        x = 0 to the free end at x = L.
    shapes : array_like, shape (k, n_nodes)
        k snapshots of a nodal quantity: the transverse displacement w [m]
        (Fig. 4) or the rotation θ [rad] (Fig. 5, with
        ``ylabel="rotation θ [rad]"``). A 1-D array is one snapshot.
    direction : array_like of {+1, -1}, shape (k,), optional
        Sign of the tip velocity at each snapshot. Following the captions
        of Figs. 4 and 5 ("——, Downward motion; …, upward motion"),
        -1 (moving downward) is drawn solid and +1 (moving upward) dotted.
        When given, the lines are black unless ``color`` is passed, and
        the legend names the two styles. When omitted, all lines are solid
        and use the colour cycle.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on. The default creates a new figure.
    ylabel : str, default "transverse displacement w [m]"
        y-axis label, with unit.
    colors : sequence, optional
        One colour per snapshot, e.g. from a colormap over the time in the
        cycle so that time order can be read (overrides ``color``).
    scale : float, default 1.0
        Factor applied to `shapes` for display (1e3 with a "[mm]" `ylabel`
        draws metres as millimetres).
    legend : bool, default True
        With `direction`, draw the legend of the two line styles.
    **kwargs
        Passed to :meth:`~matplotlib.axes.Axes.plot` for every line. Do not
        pass ``linestyle`` together with `direction`.

    Returns
    -------
    matplotlib.axes.Axes
        One line per snapshot.

    Raises
    ------
    ValueError
        If the shapes do not match `x` or `direction`, or `direction`
        holds values other than +1 and -1.
    """
    x = np.asarray(x)
    shapes = np.atleast_2d(np.asarray(shapes))
    if x.ndim != 1 or shapes.ndim != 2 or shapes.shape[1] != x.size:
        raise ValueError(
            f"`shapes` must have shape (k, {x.size}) to match `x` of shape {x.shape}, "
            f"got {shapes.shape}."
        )
    cols = _per_line(colors, shapes.shape[0], "colors")
    shapes = scale * shapes
    ax = _axes(ax)
    if direction is None:
        for snapshot, colour in zip(shapes, cols, strict=True):
            ax.plot(x, snapshot, **_line_kwargs(kwargs, colour, None))
    else:
        direction = np.asarray(direction)
        if direction.shape != (shapes.shape[0],):
            raise ValueError(
                f"`direction` must have shape ({shapes.shape[0]},), one sign per "
                f"snapshot, got {direction.shape}."
            )
        if not np.all(np.isin(direction, (-1, 1))):
            raise ValueError("`direction` must contain only +1 (upward) and -1 (downward).")
        if "linestyle" in kwargs or "ls" in kwargs:
            raise TypeError("`linestyle` is set by `direction`; do not pass both.")
        kwargs.pop("label", None)
        kwargs.setdefault("color", "k")
        seen: set[int] = set()
        for snapshot, sign, colour in zip(shapes, direction, cols, strict=True):
            sign = int(sign)
            style, name = ("-", "downward motion") if sign < 0 else (":", "upward motion")
            lab = None if sign in seen else name
            seen.add(sign)
            ax.plot(x, snapshot, linestyle=style, label=lab, **_line_kwargs(kwargs, colour, None))
        if legend:
            ax.legend()
    ax.set_xlabel("position along pipe x [m]")
    ax.set_ylabel(ylabel)
    return ax


def plot_spectrum(
    spectra: Any,
    *,
    labels: Sequence[str] | None = None,
    ax: Axes | None = None,
    fmax: float | None = None,
    colors: Sequence[Any] | None = None,
    styles: Sequence[dict[str, Any] | None] | None = None,
    legend: bool = True,
    **kwargs: Any,
) -> Axes:
    """Plot tip-response PSDs on a logarithmic scale (Fig. 13).

    Parameters
    ----------
    spectra : Spectrum or list of Spectrum
        Each has ``frequency`` [Hz] and ``psd`` [m²/Hz], for example from
        :func:`pipeflow.spectral.spectrum`.
    labels : sequence of str, optional
        One legend entry per spectrum. A single spectrum can use
        ``label=``.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on. The default creates a new figure.
    fmax : float, optional
        Upper frequency limit [Hz]. Only bins with ``frequency <= fmax``
        are drawn, and the x-axis spans [0, fmax]. Fig. 13 shows the
        second-mode peak near 10 Hz.
    colors : sequence, optional
        One matplotlib colour per line (default: the colour cycle).
    styles : sequence of dict or None, optional
        Extra plot arguments per line, on top of `kwargs`.
    legend : bool, default True
        Draw a legend inside the axes when lines are labelled. Pass False to
        place the legend yourself (e.g. outside the axes).
    **kwargs
        Passed to :meth:`~matplotlib.axes.Axes.semilogy` for every line.

    Returns
    -------
    matplotlib.axes.Axes
        One line per spectrum.
    """
    items = _as_list(spectra)
    labs = _labels(labels, kwargs, len(items))
    cols = _per_line(colors, len(items), "colors")
    sty = _per_line(styles, len(items), "styles")
    ax = _axes(ax)
    for spec, lab, colour, st in zip(items, labs, cols, sty, strict=True):
        f = np.asarray(spec.frequency)
        p = np.asarray(spec.psd)
        if fmax is not None:
            keep = f <= fmax
            f, p = f[keep], p[keep]
        ax.semilogy(f, p, label=lab, **_line_kwargs(kwargs, colour, st))
    if fmax is not None:
        ax.set_xlim(0.0, fmax)
    ax.set_xlabel("frequency f [Hz]")
    ax.set_ylabel("PSD of tip displacement [m²/Hz]")
    _legend_if_labelled(ax, labs, legend)
    return ax


def plot_base_acceleration(t: Any, a: Any, *, ax: Axes | None = None, legend: bool = True,
                           **kwargs: Any) -> Axes:
    """Plot a base-acceleration record against time (Fig. 10).

    Parameters
    ----------
    t : array_like, shape (n,)
        Time [s].
    a : array_like, shape (n,)
        Base acceleration [m/s²], e.g. from
        :func:`pipeflow.spectral.random_base_acceleration`.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on. The default creates a new figure.
    legend : bool, default True
        Draw a legend when the line is labelled (``label=``).
    **kwargs
        Passed to :meth:`~matplotlib.axes.Axes.plot`.

    Returns
    -------
    matplotlib.axes.Axes
        One line.
    """
    ax = _axes(ax)
    ax.plot(np.asarray(t), np.asarray(a), **kwargs)
    ax.set_xlabel(_TIME_LABEL)
    ax.set_ylabel("base acceleration [m/s²]")
    _legend_if_labelled(ax, [kwargs.get("label")], legend)
    return ax


def plot_argand(loci: Any, *, ax: Axes | None = None, **kwargs: Any) -> Axes:
    """Plot eigenvalue loci in the complex plane as the flow speed varies.

    Each mode is drawn as Re λ against Im λ, and a vertical line marks
    Re λ = 0. A locus that crosses into Re λ > 0 shows flutter (the
    paper's critical speed is 21.2 m/s). Nothing is computed here. The
    modes must already be tracked by continuity, one column per mode,
    and the crossing is not marked.

    Parameters
    ----------
    loci : object
        Has ``flow_speed``, shape (m,), in m/s, and ``eigenvalues``, shape
        (m, k), complex [1/s], where column j follows mode j across the
        flow speeds. A 1-D ``eigenvalues`` counts as one mode.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on. The default creates a new figure.
    **kwargs
        Passed to :meth:`~matplotlib.axes.Axes.plot` for every mode. A
        ``label`` becomes the prefix of the per-mode legend entries.

    Returns
    -------
    matplotlib.axes.Axes
        k mode lines followed by the Re λ = 0 line (k + 1 lines in all).

    Raises
    ------
    ValueError
        If ``eigenvalues`` does not have one row per flow speed.
    """
    speeds = np.asarray(loci.flow_speed)
    eig = np.asarray(loci.eigenvalues)
    if eig.ndim == 1:
        eig = eig[:, np.newaxis]
    if speeds.ndim != 1 or eig.ndim != 2 or eig.shape[0] != speeds.size:
        raise ValueError(
            f"`loci.eigenvalues` must have shape ({speeds.size}, k) to match "
            f"`loci.flow_speed` of shape {speeds.shape}, got {eig.shape}."
        )
    prefix = kwargs.pop("label", None)
    ax = _axes(ax)
    for j in range(eig.shape[1]):
        name = f"mode {j + 1}" if prefix is None else f"{prefix}, mode {j + 1}"
        ax.plot(eig[:, j].real, eig[:, j].imag, label=name, **kwargs)
    ax.axvline(0.0, color="0.5", linewidth=0.8, linestyle="--")
    ax.set_xlabel("Re λ [1/s]")
    ax.set_ylabel("Im λ [1/s]")
    ax.legend()
    return ax


def plot_bifurcation(
    flow_speeds: Any,
    amplitudes: Any,
    *,
    ax: Axes | None = None,
    label: str | None = None,
    squared: bool = False,
    legend: bool = True,
    **kwargs: Any,
) -> Axes:
    """Plot limit-cycle amplitude (or its square) against flow speed.

    Past the critical flow speed the uncontrolled pipe settles on a limit
    cycle (Fig. 6, "Uncontrolled"). This plot shows the amplitude of that
    cycle against the flow speed. With ``squared=True`` it draws A²
    against v: a supercritical Hopf bifurcation is then a straight line
    through zero at the critical speed (A² ∝ v − v_cr).

    Parameters
    ----------
    flow_speeds : array_like, shape (m,)
        Flow speeds v [m/s].
    amplitudes : array_like, shape (m,)
        Limit-cycle amplitude of the tip displacement [m] at each speed
        (0 where the pipe is stable).
    ax : matplotlib.axes.Axes, optional
        Axes to draw on. The default creates a new figure.
    label : str, optional
        Legend entry.
    squared : bool, default False
        Draw A² [m²] instead of A [m].
    legend : bool, default True
        Draw a legend inside the axes when the line is labelled.
    **kwargs
        Passed to :meth:`~matplotlib.axes.Axes.plot`. The default marker is
        ``"o"``.

    Returns
    -------
    matplotlib.axes.Axes
        One line.
    """
    kwargs.setdefault("marker", "o")
    ax = _axes(ax)
    a = np.asarray(amplitudes)
    ax.plot(np.asarray(flow_speeds), a * a if squared else a, label=label, **kwargs)
    ax.set_xlabel("flow speed v [m/s]")
    ax.set_ylabel("squared limit-cycle amplitude A² [m²]" if squared else "limit-cycle amplitude A [m]")
    _legend_if_labelled(ax, [label], legend)
    return ax


def plot_stability_map(smap: Any, *, ax: Axes | None = None, legend: bool = True) -> Axes:
    """Plot a β–u stability map (:func:`pipeflow.analysis.stability_map`): for each γ the
    speeds u where stability is lost (filled markers) or regained (open markers) against β,
    and u_cr(β), the first loss, as a line.

    Parameters
    ----------
    smap : StabilityMap
        The boundaries to draw.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on. The default creates a new figure.
    legend : bool, default True
        Draw a legend (one entry per γ).

    Returns
    -------
    matplotlib.axes.Axes
        One line of u_cr(β) per γ, with a marker at every boundary.
    """
    ax = _axes(ax)
    for g in smap.gammas:
        (line,) = ax.plot(smap.betas, smap.first_loss(g), label=f"γ = {g:g}")
        for beta, bs in zip(smap.betas, smap.boundaries[g], strict=True):
            for u, kind in bs:
                ax.plot(beta, u, "o", color=line.get_color(), markersize=3,
                        markerfacecolor=line.get_color() if kind == "lost" else "none")
    ax.set_xlabel("mass ratio β")
    ax.set_ylabel("dimensionless flow speed u")
    _legend_if_labelled(ax, [f"γ = {g:g}" for g in smap.gammas], legend)
    return ax


def plot_energy(t: Any, energy: Any, *, ax: Axes | None = None, **kwargs: Any) -> Axes:
    """Plot an energy history.

    Parameters
    ----------
    t : array_like, shape (n,)
        Time [s].
    energy : array_like, shape (n,) or (n, c)
        Energy [J]. A 2-D array draws one line per column (for example
        kinetic, strain and total energy).
    ax : matplotlib.axes.Axes, optional
        Axes to draw on. The default creates a new figure.
    **kwargs
        Passed to :meth:`~matplotlib.axes.Axes.plot`.

    Returns
    -------
    matplotlib.axes.Axes
        One line per energy column.
    """
    ax = _axes(ax)
    ax.plot(np.asarray(t), np.asarray(energy), **kwargs)
    ax.set_xlabel(_TIME_LABEL)
    ax.set_ylabel("energy E [J]")
    _legend_if_labelled(ax, [kwargs.get("label")])
    return ax
