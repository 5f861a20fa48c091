"""A result as data: labelled arrays, tables, short summaries and scalar metrics.

Pure functions of a :class:`pipeflow.SimulationResult` (the lead wires them as methods):

- :func:`to_xarray`: an :class:`xarray.Dataset` over ``time`` × ``x`` (node positions)
  with units on every variable and the inputs as JSON;
- :func:`to_pandas`: every recorded channel as a :class:`pandas.DataFrame` indexed by
  time, the units in ``attrs``;
- :func:`cf_attributes`: the CF global attributes of both and of :func:`pipeflow.grid`;
- :func:`summary_text`, :func:`summary_html`: a few lines for ``repr`` / ``_repr_html_``;
- :func:`settling_time`, :func:`limit_cycle_amplitude`, :func:`metrics`: scalars of a run.

:func:`limit_cycle_amplitude` and :func:`limit_cycle_window` are the one definition of
the limit-cycle amplitude and of its default window in pipeflow
(:func:`pipeflow.analysis.limit_cycle`, the bifurcation diagram, :func:`metrics` and
:func:`pipeflow.grid` use them).

They run nothing, so :mod:`pipeflow.results` and :mod:`pipeflow.simulation` can use them:
this module imports no other part of pipeflow but the compiled core.
:func:`pipeflow.grid`, which runs sweeps of :func:`metrics`, lives in :mod:`pipeflow.sweep`.

xarray and pandas are optional (the ``data`` extra: ``pip install ".[data]"`` from a clone,
``pip install "pipeflow-dynamics[data]"`` once published); they are imported
inside the functions that need them. Units are SI: m, rad, N·m, s.
"""

from __future__ import annotations

import dataclasses
import html
import json
import math
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

import pipeflow._core as _core
from pipeflow._extras import require

if TYPE_CHECKING:
    import pandas
    import xarray

__all__ = [
    "to_xarray",
    "to_pandas",
    "cf_attributes",
    "CF_CONVENTIONS",
    "summary_text",
    "summary_html",
    "settling_time",
    "limit_cycle_amplitude",
    "limit_cycle_window",
    "limit_cycle_tail",
    "metrics",
]

#: (name, component of (u, w, θ), units, long_name) of the nodal displacement variables
_DOF = (
    ("u", 0, "m", "axial displacement u"),
    ("w", 1, "m", "transverse displacement w"),
    ("theta", 2, "rad", "rotation θ"),
)


def _require(module: str) -> Any:
    return require(module, "data")


def _version() -> str:
    import pipeflow._core as _core

    return _core.__version__


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return dataclasses.asdict(obj)
    if hasattr(obj, "to_dict"):
        return obj.to_dict()
    return repr(obj)


def _dumps(obj: Any) -> str:
    return json.dumps(obj, default=_json_default)


def _stats_dict(stats: Any) -> dict[str, Any]:
    if dataclasses.is_dataclass(stats) and not isinstance(stats, type):
        return dataclasses.asdict(stats)
    return dict(stats)


def _tip(result: Any) -> npt.NDArray[np.float64] | None:
    """(n, 3) = (u, w, θ) of the free end: ``result.tip``, or the last node's displacement."""
    tip = getattr(result, "tip", None)
    if tip is None and getattr(result, "displacement", None) is not None:
        tip = result.displacement[:, -1, :]
    return None if tip is None else np.asarray(tip)


def _actuators(result: Any) -> tuple[float, ...]:
    control = getattr(result.inputs, "control", None)
    return () if control is None else tuple(float(a) for a in control.actuators)


def _control_input(result: Any) -> npt.NDArray[np.float64] | None:
    """The control moments (n, r), or None when not recorded or without actuators."""
    f = getattr(result, "control_input", None)
    if f is None:
        return None
    f = np.asarray(f)
    return f if f.ndim == 2 and f.shape[1] > 0 else None


# --------------------------------------------------------------------------------------
# CF global attributes and the per-case inputs
# --------------------------------------------------------------------------------------
#: The CF conventions the labelled outputs follow (global attributes, ``units``, ``long_name``).
CF_CONVENTIONS = "CF-1.10"
_REFERENCES = ("Lin, Y.-H. and Tsai, Y.-K. (1997), Non-linear active vibration control of a cantilever pipe "
               "conveying fluid, Journal of Sound and Vibration 202(4), 477-490")


def cf_attributes(title: str, what: str) -> dict[str, str]:
    """The CF global attributes (CF conventions §2.6.2) of a pipeflow dataset.

    Parameters
    ----------
    title : str
        What the dataset is (``"pipeflow simulation at v = 22 m/s"``).
    what : str
        What made it (``"SimulationResult.to_xarray"``), for ``history``.

    Returns
    -------
    dict of str to str
        ``Conventions`` (:data:`CF_CONVENTIONS`), ``title``, ``institution``,
        ``source`` (pipeflow and its version), ``history`` (an ISO 8601 UTC time stamp
        and `what`) and ``references`` (the paper).
    """
    import datetime

    stamp = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    version = _version()
    return {
        "Conventions": CF_CONVENTIONS,
        "title": title,
        "institution": "computed with pipeflow",
        "source": f"pipeflow {version}: finite-element model of a cantilever pipe conveying fluid (Lin & Tsai 1997)",
        "history": f"{stamp}: created by pipeflow {version} {what}",
        "references": _REFERENCES,
    }


def _input_coords(inputs: Any) -> dict[str, Any]:
    """The run's inputs as scalar coordinates, so that ``xr.concat`` of many runs (a
    sweep's results) keeps each case's inputs along the new dimension."""
    out: dict[str, Any] = {}

    def put(name: str, value: Any, units: str, long_name: str) -> None:
        if isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool):
            out[name] = ((), float(value), {"units": units, "long_name": long_name})

    put("flow_speed", getattr(inputs, "flow_speed", None), "m/s", "flow speed v")
    put("dt", getattr(inputs, "dt", None), "s", "time step Δt")
    put("duration", getattr(inputs, "duration", None), "s", "simulated time")
    put("initial_tip_displacement", getattr(inputs, "initial_tip_displacement", None), "m",
        "tip w of the static start shape")
    control = getattr(inputs, "control", None)
    if control is not None:
        put("q_over_w", getattr(control, "q_over_w", None), "1", "weighting parameter Q*/W")
        put("control_weight", getattr(control, "w", None), "1", "control weight W")
    if hasattr(inputs, "to_dict"):
        out["simulation"] = ((), _dumps(inputs.to_dict()),
                             {"units": "1", "long_name": "the Simulation of the run as JSON"})
    return out


# --------------------------------------------------------------------------------------
# labelled data
# --------------------------------------------------------------------------------------
def to_xarray(result: Any) -> xarray.Dataset:
    """The result as an :class:`xarray.Dataset`.

    Dimensions ``time`` [s] and ``x`` (node positions along the undeformed pipe [m],
    root first), and ``actuator`` (x/L of each control moment) when there is control.

    Data variables (each with ``units`` and ``long_name``; a variable whose channel was
    not recorded is absent):

    - ``u``, ``w`` [m], ``theta`` [rad] (time, x): global displacements of every node;
    - ``bending_moment`` [N·m] (time, x);
    - ``control_input`` [N·m] (time, actuator): the control moments F;
    - ``tip_u``, ``tip_w`` [m], ``tip_theta`` [rad] (time): the free end;
    - ``cost`` (time): the per-sample cost J^k of eq. (15).

    Scalar coordinates, the run's inputs, so that ``xarray.concat`` of the datasets of
    many runs (a sweep's results, ``dim="case"``) keeps every case's inputs along the new
    dimension: ``flow_speed`` [m/s] (a steady flow), ``dt``, ``duration`` [s],
    ``initial_tip_displacement`` [m], with control ``q_over_w`` and ``control_weight``,
    and ``simulation`` (the Simulation as JSON).

    Attributes: the CF global attributes (:func:`cf_attributes`: ``Conventions``,
    ``title``, ``institution``, ``source``, ``history``, ``references``), ``inputs`` (the
    Simulation as JSON, ``result.inputs.to_dict()``; ``xarray.concat`` keeps the first
    case's, the ``simulation`` coordinate every case's), ``pipeflow_version``, ``stats``
    (JSON), ``total_cost`` (Σ_{k≥1} J^k), ``success`` (1 or 0, so that the dataset
    writes to netCDF), ``status`` and ``message`` (see :class:`pipeflow.SimulationResult`).

    Raises
    ------
    ImportError
        xarray is not installed (the ``data`` extra: ``pip install ".[data]"``).
    """
    _require("xarray")
    import xarray as xr

    t = np.asarray(result.t, dtype=float)
    coords: dict[str, Any] = {
        "time": ("time", t, {"units": "s", "long_name": "time t"}),
        "x": ("x", np.asarray(result.x, dtype=float), {"units": "m", "long_name": "node position x along the pipe"}),
    }
    data: dict[str, Any] = {}
    d = getattr(result, "displacement", None)
    if d is not None:
        for name, j, units, long_name in _DOF:
            data[name] = (("time", "x"), d[:, :, j], {"units": units, "long_name": long_name})
    m = getattr(result, "bending_moment", None)
    if m is not None:
        data["bending_moment"] = (("time", "x"), m, {"units": "N·m", "long_name": "bending moment EI κ"})
    f = _control_input(result)
    if f is not None:
        coords["actuator"] = ("actuator", np.asarray(_actuators(result), dtype=float),
                              {"units": "1", "long_name": "actuator position x/L"})
        data["control_input"] = (("time", "actuator"), f, {"units": "N·m", "long_name": "control moment F"})
    tip = _tip(result)
    if tip is not None:
        for name, j, units, long_name in _DOF:
            data[f"tip_{name}"] = ("time", tip[:, j], {"units": units, "long_name": f"tip {long_name}"})
    cost = getattr(result, "cost_history", None)
    if cost is not None:
        data["cost"] = ("time", cost, {"units": "1", "long_name": "instantaneous control cost J^k, eq. (15)"})
    coords.update(_input_coords(result.inputs))
    attrs: dict[str, Any] = cf_attributes(f"pipeflow simulation at v = {flow_speed_text(result.inputs.flow_speed)}",
                                          "SimulationResult.to_xarray")
    attrs.update({
        "inputs": _dumps(result.inputs.to_dict()),
        "pipeflow_version": _version(),
        "stats": _dumps(_stats_dict(result.stats)),
        "total_cost": float(result.cost),
        "success": int(bool(result.success)),
    })
    for key in ("status", "message"):
        if hasattr(result, key):
            attrs[key] = getattr(result, key)
    return xr.Dataset(data, coords=coords, attrs=attrs)


def _column(a: float) -> str:
    return f"control_input[x/L={a:g}]"


def _node_label(x_over_l: float) -> str:
    return f"{x_over_l:g}"


def to_pandas(result: Any) -> pandas.DataFrame:
    """Every recorded channel as a :class:`pandas.DataFrame` over time.

    Index ``t [s]``; columns, those of the unrecorded channels left out:

    - ``tip_u``, ``tip_w`` [m], ``tip_theta`` [rad] (when the tip or the displacements
      were recorded);
    - ``cost`` (J^k of eq. 15);
    - one ``control_input[x/L=…]`` [N·m] column per actuator;
    - per node, named as :func:`pipeflow.state_space`'s outputs by X = x/L (root
      first): ``u@X``, ``w@X`` [m], ``theta@X`` [rad] (displacement), ``u_dot@X``,
      ``w_dot@X`` [m/s], ``theta_dot@X`` [rad/s] (velocity), ``u_ddot@X``, ``w_ddot@X``
      [m/s²], ``theta_ddot@X`` [rad/s²] (acceleration), ``moment@X`` [N·m] (bending
      moment).

    ``df.attrs["units"]`` and ``df.attrs["long_name"]`` map every column (and the index
    ``"t [s]"``) to its SI unit and description; ``df.attrs`` also holds the CF global
    attributes of :func:`cf_attributes` and ``inputs`` (the Simulation as JSON).

    Raises
    ------
    ImportError
        pandas is not installed (the ``data`` extra: ``pip install ".[data]"``).
    """
    _require("pandas")
    import pandas as pd

    cols: dict[str, np.ndarray] = {}
    units: dict[str, str] = {"t [s]": "s"}
    names: dict[str, str] = {"t [s]": "time t"}

    def put(col: str, values: Any, unit: str, long_name: str) -> None:
        cols[col] = np.asarray(values)
        units[col] = unit
        names[col] = long_name

    tip = _tip(result)
    if tip is not None:
        for name, j, unit, long_name in _DOF:
            put(f"tip_{name}", tip[:, j], unit, f"tip {long_name}")
    if getattr(result, "cost_history", None) is not None:
        put("cost", result.cost_history, "1", "instantaneous control cost J^k, eq. (15)")
    f = _control_input(result)
    if f is not None:
        for j, a in enumerate(_actuators(result)):
            put(_column(a), f[:, j], "N·m", f"control moment F at x/L = {a:g}")
    x = np.asarray(result.x, dtype=float)
    xl = [_node_label(v) for v in (x / x[-1] if x.size and x[-1] > 0 else x)]
    for channel, suffix, rate, what in (("displacement", "", "", ""), ("velocity", "_dot", "/s", "rate of "),
                                        ("acceleration", "_ddot", "/s²", "second rate of ")):
        d = getattr(result, channel, None)
        if d is None:
            continue
        for name, j, unit, long_name in _DOF:
            for i, label in enumerate(xl):
                put(f"{name}{suffix}@{label}", d[:, i, j], unit + rate, f"{what}{long_name} at x/L = {label}")
    m = getattr(result, "bending_moment", None)
    if m is not None:
        for i, label in enumerate(xl):
            put(f"moment@{label}", m[:, i], "N·m", f"bending moment EI κ at x/L = {label}")
    index = pd.Index(np.asarray(result.t, dtype=float), name="t [s]")
    df = pd.DataFrame(cols, index=index)
    df.attrs.update(cf_attributes(f"pipeflow simulation at v = {flow_speed_text(result.inputs.flow_speed)}",
                                  "SimulationResult.to_pandas"))
    df.attrs["units"] = units
    df.attrs["long_name"] = names
    if hasattr(result.inputs, "to_dict"):
        df.attrs["inputs"] = _dumps(result.inputs.to_dict())
    return df


# --------------------------------------------------------------------------------------
# summaries
# --------------------------------------------------------------------------------------
_CHANNELS: tuple[str, ...] = tuple(_core.RECORD_CHANNELS)


def _recorded(result: Any) -> list[str]:
    return [c for c in _CHANNELS if getattr(result, c, None) is not None]


def _control_line(result: Any) -> str:
    control = getattr(result.inputs, "control", None)
    if control is None:
        return "none"
    acts = ", ".join(f"{a:g}" for a in control.actuators)
    return f"x/L = ({acts}), Q*/W = {control.q_over_w:g}, W = {control.w:g}"


def _every(inputs: Any) -> str:
    every = getattr(inputs, "every", 1)
    return "" if every == 1 else f" (every {every} steps)"


def _rows(result: Any) -> list[tuple[str, str]]:
    inputs = result.inputs
    f = _control_input(result)
    tip = _tip(result)
    peak_f = "n/a" if f is None else f"{float(np.max(np.abs(f))):.4g} N·m"
    if tip is None:
        amp = "n/a"
    else:
        amp = (f"max {float(np.max(np.abs(tip[:, 1]))):.4g} m, "
               f"last window {limit_cycle_amplitude(result.t, tip[:, 1]):.4g} m")
    return [
        ("flow speed", flow_speed_text(inputs.flow_speed)),
        ("duration", f"{inputs.duration:g} s (dt = {result.dt:g} s, {result.n_steps} steps)"),
        ("elements", f"{inputs.pipe.n_elements}"),
        ("control", _control_line(result)),
        ("recorded", (", ".join(_recorded(result)) or "none") + _every(inputs)),
        ("cost", f"{float(result.cost):.4g}"),
        ("peak |F|", peak_f),
        ("tip |w|", amp),
        ("success", f"{bool(result.success)}"),
    ]


def summary_text(result: Any) -> str:
    """A few lines describing the run (the body of ``repr``), well under 2 KB."""
    rows = _rows(result)
    width = max(len(k) for k, _ in rows)
    return "\n".join(["SimulationResult"] + [f"  {k:<{width}} : {v}" for k, v in rows])


def summary_html(result: Any) -> str:
    """The same as :func:`summary_text` as a small HTML table (``_repr_html_``)."""
    cells = "".join(
        f"<tr><th style='text-align:left'>{html.escape(k)}</th><td style='text-align:left'>{html.escape(v)}</td></tr>"
        for k, v in _rows(result)
    )
    return f"<table><caption style='text-align:left'><b>SimulationResult</b></caption>{cells}</table>"


# --------------------------------------------------------------------------------------
# scalar metrics
# --------------------------------------------------------------------------------------
def _signal(t: Any, w: Any) -> tuple[np.ndarray, np.ndarray]:
    t = np.asarray(t, dtype=float)
    w = np.asarray(w, dtype=float)
    if t.ndim != 1 or w.shape != t.shape:
        raise ValueError(f"`t` and `w_tip` must be 1-D of the same length, got shapes {t.shape} and {w.shape}")
    if t.size == 0:
        raise ValueError("`t` must not be empty")
    return t, w


def settling_time(t: Any, w_tip: Any, threshold: float = 0.02, *, hold: float = 0.0) -> float:
    """The first time after which |w_tip| stays below ``threshold`` × the initial disturbance.

    The initial disturbance is |w_tip[0]|, or the largest finite |w_tip| when that is 0.
    The crossing is interpolated linearly between the last sample at or above the band
    and the next one. Non-finite samples count as outside the band.

    Parameters
    ----------
    t : array_like (n,)
        Times [s], increasing.
    w_tip : array_like (n,)
        The signal, e.g. the tip displacement w [m].
    threshold : float
        Band as a fraction of the initial disturbance, > 0 (default 2 %).
    hold : float
        Minimum time [s] the signal must have stayed in the band before the end of the
        record for the run to count as settled (0: the definition above as it stands; a
        sustained oscillation whose last sample happens to fall near a zero crossing then
        reports a settling time just before the end — pass a hold of at least a period).

    Returns
    -------
    float
        The settling time [s]; ``t[0]`` if the signal never leaves the band (or is
        identically 0); NaN if it does not settle within the record.
    """
    t, w = _signal(t, w_tip)
    threshold = float(threshold)
    if not (math.isfinite(threshold) and threshold > 0):
        raise ValueError(f"`threshold` = {threshold!r} is invalid: expected a finite fraction > 0")
    a = np.abs(w)
    ref = a[0]
    if not (math.isfinite(ref) and ref > 0):
        finite = a[np.isfinite(a)]
        ref = float(finite.max()) if finite.size else 0.0
    if ref == 0.0:
        return float(t[0])
    band = threshold * ref
    outside = ~(a < band)
    if not outside.any():
        return float(t[0])
    k = int(np.flatnonzero(outside)[-1])
    if k == t.size - 1:
        return math.nan
    if math.isfinite(a[k]):
        ts = t[k] + (a[k] - band) / (a[k] - a[k + 1]) * (t[k + 1] - t[k])
    else:
        ts = t[k + 1]
    if t[-1] - ts < hold:
        return math.nan
    return float(ts)


#: The longest default limit-cycle window [s], and the share of a shorter record it takes.
LIMIT_CYCLE_WINDOW_MAX = 1.0
LIMIT_CYCLE_WINDOW_SHARE = 0.1


def limit_cycle_window(t: Any) -> float:
    """The default limit-cycle window of a record: its last second, or its last 10 % when
    that is shorter.

    A 10 s run is measured over its last 1 s, a 2 s run over its last 0.2 s, a 0.9 s run
    over its last 0.09 s: a short record is measured late, away from its start.

    Parameters
    ----------
    t : array_like (n,)
        Sample times [s], increasing.

    Returns
    -------
    float
        min(:data:`LIMIT_CYCLE_WINDOW_MAX`, :data:`LIMIT_CYCLE_WINDOW_SHARE` × duration) [s].
    """
    ts = np.asarray(t, dtype=float).reshape(-1)
    return min(LIMIT_CYCLE_WINDOW_MAX, LIMIT_CYCLE_WINDOW_SHARE * float(ts[-1] - ts[0]))


def limit_cycle_tail(t: Any, window: float | None = None) -> tuple[npt.NDArray[np.bool_], float]:
    """Which samples of `t` lie in its last `window` seconds, and that window.

    Parameters
    ----------
    t : array_like (n,)
        Sample times [s], increasing.
    window : float, optional
        Length of the final stretch [s], 0 < window ≤ the record's duration
        (default: :func:`limit_cycle_window`). A sample at the window's start counts
        (to a relative 1e-12, so that a window of a whole number of steps holds them all).

    Returns
    -------
    mask : ndarray of bool (n,)
        True for the samples of the window.
    window : float
        The window [s].

    Raises
    ------
    pipeflow.InvalidParameterError
        `window` is not a number in (0, duration].
    """
    ts = np.asarray(t, dtype=float).reshape(-1)
    duration = float(ts[-1] - ts[0])
    if window is None:
        window = limit_cycle_window(ts)
    elif not (isinstance(window, (int, float, np.floating, np.integer)) and 0 < window <= duration * (1 + 1e-12)):
        import pipeflow._core as _core

        raise _core.InvalidParameterError(
            f"`window` = {window!r} is invalid: expected 0 < window <= the run's duration {duration!r} s")
    window = float(window)
    return ts >= ts[-1] - window * (1 + 1e-12), window


def limit_cycle_amplitude(t: Any, w_tip: Any, window: float | None = None) -> float:
    """The limit-cycle amplitude: max |w_tip| over the last `window` seconds of the record.

    Parameters
    ----------
    t : array_like (n,)
        Sample times [s].
    w_tip : array_like (n,)
        The tip w [m].
    window : float, optional
        Length of the final stretch [s], 0 < window ≤ the record's duration (default:
        :func:`limit_cycle_window`, the last second or the last 10 % of a shorter record).

    Returns
    -------
    float
        max |w_tip| over the window [m]; NaN propagates.

    Raises
    ------
    pipeflow.InvalidParameterError
        `window` outside (0, duration].
    """
    t, w = _signal(t, w_tip)
    tail, _ = limit_cycle_tail(t, window)
    return float(np.max(np.abs(w[tail])))


def metrics(result: Any) -> dict[str, float]:
    """Scalar metrics of a run (a ``reduce=`` function for :func:`pipeflow.sweep`).

    Returns a dict of floats: ``cost`` (Σ J^k), ``peak_moment`` (max |F| over actuators
    and time [N·m]; 0 without control, NaN when not recorded), ``peak_bending_moment``
    (max |EI κ| over nodes and time [N·m]; NaN when not recorded), ``settling_time``
    (:func:`settling_time` of the tip w with a 2 % band, held for the
    :func:`limit_cycle_amplitude` window [s]), ``limit_cycle_amplitude`` [m] and
    ``success`` (1.0 or 0.0).
    """
    t = np.asarray(result.t, dtype=float)
    f = getattr(result, "control_input", None)
    if f is None:
        peak_f = math.nan
    else:
        f = np.asarray(f)
        peak_f = float(np.max(np.abs(f))) if f.size else 0.0
    m = getattr(result, "bending_moment", None)
    peak_m = math.nan if m is None else float(np.max(np.abs(m)))
    tip = _tip(result)
    if tip is None:
        settle = amp = math.nan
    else:
        settle = settling_time(t, tip[:, 1], hold=limit_cycle_window(t))
        amp = limit_cycle_amplitude(t, tip[:, 1])
    return {
        "cost": float(result.cost),
        "peak_moment": peak_f,
        "peak_bending_moment": peak_m,
        "settling_time": settle,
        "limit_cycle_amplitude": amp,
        "success": float(bool(result.success)),
    }


_METRICS = (
    ("cost", "1", "control cost Σ J^k, eq. (15)"),
    ("peak_moment", "N·m", "peak control moment max |F|"),
    ("peak_bending_moment", "N·m", "peak bending moment max |EI κ|"),
    ("settling_time", "s", "settling time of the tip w into 2 % of the initial disturbance"),
    ("limit_cycle_amplitude", "m", "max |tip w| over the last second (or last 10 %)"),
)


def flow_speed_text(v: object) -> str:
    """A flow speed as text: ``"22 m/s"``, or the range of an unsteady flow's samples,
    ``"21…23 m/s (unsteady)"`` (for ``repr``, summaries and progress bars)."""
    fs = np.asarray(v, dtype=float)
    return f"{fs.item():g} m/s" if fs.ndim == 0 else f"{fs[0]:g}…{fs[-1]:g} m/s (unsteady)"
