"""Is a run converged? Rerun it with Δt/2 and with twice the elements, and compare.

:func:`check_convergence` reruns a :class:`pipeflow.Simulation` at

* Δt/2 and Δt/4 (same mesh): the change in Δt, and the observed order in Δt;
* 2n elements (same Δt): the change in the mesh;
* Δt/2 with 2n elements: whether the two errors add up,

all in one parallel :func:`pipeflow.sweep`, and returns a :class:`ConvergenceReport`
with, for every metric, the values, the relative changes, a Richardson estimate of the
converged value and the estimated error of the base run.

Richardson extrapolation
------------------------
With f(Δt, h) ≈ f* + a Δtᵖ + b h^q (h = L/n), the base run's errors are

    e_Δt = (f(Δt) − f(Δt/2)) / (1 − 2⁻ᵖ),      e_h = (f(n) − f(2n)) / (1 − 2⁻q),

the converged value is f* ≈ f(Δt, n) − e_Δt − e_h, and the error of the base run is
e_Δt + e_h. The orders:

* p, in Δt, is **observed** from Δt, Δt/2, Δt/4: p = log₂[(f(Δt) − f(Δt/2)) / (f(Δt/2) −
  f(Δt/4))] (then f(Δt) − e_Δt is Aitken's extrapolation of the three). If the
  differences do not decrease monotonically, or are at round-off, the nominal p = 2 of the
  integrators is used instead (both are second order: average-acceleration Newmark and
  generalized-α) and the table says so. ``dt_order=2.0`` assumes p and skips the Δt/4 run.
* q, in the mesh, is **assumed** (``mesh_order``, default 2): observing it would take a
  run with 4n elements. Two is the order measured for the static elastica of the
  corotational Hermite element (``tests/test_statics.py``); if the true order is higher
  (linear frequencies of Hermite beam elements converge as h⁴), e_h is overstated by at
  most 4/3 ÷ 16/15 = 1.25: the estimate is conservative.
* the *interaction* f(Δt/2, 2n) − [f(Δt/2) + f(2n) − f(Δt, n)] is what the additive model
  misses, relative to |f*|; :meth:`ConvergenceReport.ok` requires it within ``rtol`` too.

Metrics
-------
``"amplitude"`` [m] and ``"frequency"`` [Hz]
    :func:`pipeflow.analysis.limit_cycle` over the last ``window`` seconds: max |tip w|
    and the upward mean-crossing rate of the tip w (the one definition in pipeflow).
``"cost"`` [cost units · s]
    The time integral of the cost (15), Σ_{k=1..N} J^k Δt (``result.cost_integral``
    where the result has it, else Δt times the sum of ``result.cost_history`` from k = 1,
    which every run here records at every step). ``result.cost`` itself is the paper's
    plain sum over the steps, which doubles when Δt halves; only the integral can
    converge.
``"peak_moment"`` [N·m]
    max |control_input| over the run and the actuators.

Cost and peak moment need a control and are left out (``n/a``) for an uncontrolled run.
A callable ``metric(result) -> float`` may be given as well (named by its ``__name__``).

Caveat for controlled runs: the instantaneous optimal law (21) contains K̂⁻¹, and
K̂ = K + a₀M + a₁C with a₀ = 1/(βΔt²) depends on Δt, so halving Δt at a fixed Q*/W
changes the controller, not only the discretisation: the Δt changes of a controlled run
include that (quote Q*/W with Δt).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np

from pipeflow.analysis import limit_cycle
from pipeflow.results import SimulationResult
from pipeflow.simulation import Simulation
from pipeflow.sweep import FailedCase, sweep

__all__ = ["check_convergence", "ConvergenceReport", "MetricConvergence", "RunFailure", "richardson", "METRICS"]

#: Nominal order in Δt of the integrators (average-acceleration Newmark, generalized-α).
NOMINAL_DT_ORDER = 2.0
#: Differences below this many ulps of the value are round-off (no order is observed).
_ROUNDOFF = 1e3 * np.finfo(float).eps

#: The runs, in the order of the table: label → (Δt divisor, element factor).
RUNS: dict[str, tuple[int, int]] = {
    "base": (1, 1),
    "dt/2": (2, 1),
    "dt/4": (4, 1),
    "2n": (1, 2),
    "dt/2, 2n": (2, 2),
}


def _amplitude(res: SimulationResult, window: float) -> float:
    return limit_cycle(res, window=window).amplitude


def _frequency(res: SimulationResult, window: float) -> float:
    return limit_cycle(res, window=window).frequency


def _cost(res: SimulationResult, window: float) -> float | None:
    if res.inputs.control is None:
        return None
    integral = getattr(res, "cost_integral", None)
    if integral is not None:
        return float(integral)
    return float(np.sum(res.cost_history[1:]) * res.inputs.dt)


def _peak_moment(res: SimulationResult, window: float) -> float | None:
    f = res.control_input
    if res.inputs.control is None or f is None or f.size == 0:
        return None
    return float(np.max(np.abs(f)))


#: The named metrics: name → (unit, function(result, window) → value, or None if n/a).
METRICS: dict[str, tuple[str, Callable[[SimulationResult, float], float | None]]] = {
    "amplitude": ("m", _amplitude),
    "frequency": ("Hz", _frequency),
    "cost": ("cost·s", _cost),
    "peak_moment": ("N·m", _peak_moment),
}


@dataclass(frozen=True)
class RunFailure:
    """A run of the check that produced no result.

    Attributes
    ----------
    run : str
        Which run (a key of :data:`RUNS`).
    error_type : str
        Name of the exception (``"DivergenceError"``, ``"InvalidParameterError"``, …).
    message : str
        Its message.
    """

    run: str
    error_type: str
    message: str


@dataclass(frozen=True)
class MetricConvergence:
    """One metric across the runs of :func:`check_convergence` (None where a run failed,
    the metric does not apply, or it could not be measured; ``note`` says why).

    Attributes
    ----------
    name, unit : str
        The metric and its unit.
    values : Mapping[str, float | None]
        The metric of each run, keyed as :data:`RUNS` ("base", "dt/2", "dt/4", "2n",
        "dt/2, 2n"; "dt/4" only when the order in Δt is observed).
    change_dt, change_elements, change_both : float or None
        (f(run) − f(base)) / |f(base)| for the Δt/2, 2n and (Δt/2, 2n) runs.
    dt_order : float or None
        The order p in Δt used for the extrapolation.
    dt_order_observed : bool
        Whether ``dt_order`` was observed from Δt, Δt/2, Δt/4 (else nominal or given).
    mesh_order : float
        The order q in the mesh (assumed).
    error_dt, error_elements : float or None
        Estimated errors of the base run from Δt and from the mesh (e_Δt, e_h above).
    estimate : float or None
        Richardson estimate of the converged value f*.
    error : float or None
        Estimated error of the base run, f(base) − f*.
    relative_error : float or None
        ``error / |estimate|``.
    interaction : float or None
        [f(Δt/2, 2n) − f(Δt/2) − f(2n) + f(base)] / |f*|: what the additive error
        model misses.
    note : str
        Why a value is missing, or how the order was chosen.
    """

    name: str
    unit: str
    values: Mapping[str, float | None]
    change_dt: float | None
    change_elements: float | None
    change_both: float | None
    dt_order: float | None
    dt_order_observed: bool
    mesh_order: float
    error_dt: float | None
    error_elements: float | None
    estimate: float | None
    error: float | None
    relative_error: float | None
    interaction: float | None
    note: str = ""

    @property
    def base(self) -> float | None:
        """The metric of the base run."""
        return self.values.get("base")

    @property
    def applicable(self) -> bool:
        """False for a metric that does not apply to this run (cost without control)."""
        return not self.note.startswith("n/a")

    def ok(self, rtol: float) -> bool:
        """Whether the estimated relative error of the base run and the interaction are
        within ``rtol``.

        Parameters
        ----------
        rtol : float
            The relative tolerance.

        Returns
        -------
        bool
            True also for an inapplicable metric; False when a value is missing.
        """
        if not self.applicable:
            return True
        if self.relative_error is None or self.interaction is None:
            return False
        return abs(self.relative_error) <= rtol and abs(self.interaction) <= rtol


def richardson(f1: float, f2: float, f4: float | None = None, *, order: float | None = None,
               nominal: float = NOMINAL_DT_ORDER) -> tuple[float, float, bool]:
    """The error of ``f1`` from values at steps h, h/2 (and h/4).

    Parameters
    ----------
    f1, f2, f4 : float
        Values at h, h/2 and (optionally) h/4.
    order : float or None
        The order p to assume; None: observe it from the three values if possible.
    nominal : float
        The order used when it cannot be observed.

    Returns
    -------
    (error, order, observed)
        error = (f1 − f2)/(1 − 2⁻ᵖ), the order p used, and whether it was observed.
        The order is observed when f4 is given, the differences shrink monotonically
        (same sign, |f2 − f4| < |f1 − f2|) and |f1 − f2| is above round-off.
    """
    observed = False
    p = nominal if order is None else float(order)
    d1 = f1 - f2
    if order is None and f4 is not None:
        d2 = f2 - f4
        scale = max(abs(f1), abs(f2), abs(f4))
        if abs(d1) > _ROUNDOFF * scale and d1 * d2 > 0 and abs(d2) < abs(d1):
            p = math.log2(d1 / d2)
            observed = True
    return d1 / (1.0 - 2.0**-p), p, observed


def _rel(x: float | None, ref: float | None) -> float | None:
    if x is None or ref is None or ref == 0.0:
        return None
    return x / abs(ref)


def _metric(name: str, unit: str, values: dict[str, float | None], *, dt_order: float | None,
            mesh_order: float, note: str) -> MetricConvergence:
    b, h, q, m, both = (values.get(k) for k in ("base", "dt/2", "dt/4", "2n", "dt/2, 2n"))

    def change(x: float | None) -> float | None:
        return None if x is None or b is None else _rel(x - b, b)

    e_dt = e_h = est = err = rel = inter = None
    p, observed = None, False
    if b is not None and h is not None and m is not None:
        e_dt, p, observed = richardson(b, h, q, order=dt_order)
        e_h = (b - m) / (1.0 - 2.0**-mesh_order)
        est = b - e_dt - e_h
        err = e_dt + e_h
        rel = _rel(err, est)
        if both is not None:
            inter = _rel(both - (h + m - b), est)
        if not observed and dt_order is None:
            note = note or f"order in Δt not observable from Δt, Δt/2, Δt/4: nominal {NOMINAL_DT_ORDER:g} used"
    elif not note:
        note = "missing runs"
    return MetricConvergence(name, unit, MappingProxyType(dict(values)), change(h), change(m), change(both), p,
                             observed, mesh_order, e_dt, e_h, est, err, rel, inter, note)


@dataclass(frozen=True, repr=False)
class ConvergenceReport:
    """What :func:`check_convergence` found.

    Attributes
    ----------
    simulation : Simulation
        The base run's spec.
    runs : Mapping[str, Simulation]
        The specs of every run made, keyed as :data:`RUNS` (each records only the tip
        and the control moments, at every step).
    metrics : tuple of MetricConvergence
        One entry per metric asked for.
    failures : tuple of RunFailure
        The runs that failed (a metric needing them has no estimate).
    window : float
        The limit-cycle window [s].
    """

    simulation: Simulation
    runs: Mapping[str, Simulation]
    metrics: tuple[MetricConvergence, ...]
    failures: tuple[RunFailure, ...]
    window: float

    def __getitem__(self, name: str) -> MetricConvergence:
        for m in self.metrics:
            if m.name == name:
                return m
        raise KeyError(f"no metric {name!r}; the report has {[m.name for m in self.metrics]}")

    def ok(self, rtol: float) -> bool:
        """Whether every run succeeded and every applicable metric has an estimated
        relative error of the base run, and an interaction, within ``rtol``.

        Parameters
        ----------
        rtol : float
            The relative tolerance, ≥ 0.

        Returns
        -------
        bool
            True when the mesh and the step are fine enough for every metric.
        """
        if not (rtol >= 0):
            raise ValueError(f"`rtol` = {rtol!r} is invalid: expected a number >= 0")
        return not self.failures and all(m.ok(rtol) for m in self.metrics)

    def to_text(self) -> str:
        """The report as a plain-text table.

        Returns
        -------
        str
            The runs made, then one row per metric: its value in every run, the changes
            with Δt/2 and with 2n, the observed order in Δt, the Richardson estimate, the
            base run's (relative) error and the interaction; notes last.
        """
        sim = self.simulation
        n = sim.pipe.n_elements
        lines = [
            f"Convergence of {sim!r}",
            f"runs: base (Δt = {sim.dt:g} s, {n} elements), Δt/2"
            + (", Δt/4" if "dt/4" in self.runs else "")
            + f", 2n ({2 * n} elements), Δt/2 with 2n; limit cycle over the last {self.window:g} s",
        ]
        cols = ["metric", "unit", "base", "Δt/2", "2n", "Δt/2, 2n", "Δ(Δt/2)", "Δ(2n)", "p(Δt)", "estimate",
                "error", "rel.err", "interact."]
        rows = [cols]
        notes = []

        def g(x: float | None, fmt: str = ".6g") -> str:
            return "—" if x is None else format(x, fmt)

        for m in self.metrics:
            if not m.applicable:
                rows.append([m.name, m.unit] + ["n/a"] * (len(cols) - 2))
            else:
                v = m.values
                p = g(m.dt_order, ".2f") + ("" if m.dt_order is None or m.dt_order_observed else "*")
                rows.append([m.name, m.unit, g(v.get("base")), g(v.get("dt/2")), g(v.get("2n")),
                             g(v.get("dt/2, 2n")), g(m.change_dt, ".2e"), g(m.change_elements, ".2e"), p,
                             g(m.estimate), g(m.error, ".2e"), g(m.relative_error, ".2e"),
                             g(m.interaction, ".2e")])
            if m.note:
                notes.append(f"{m.name}: {m.note}")
        widths = [max(len(r[i]) for r in rows) for i in range(len(cols))]
        for r in rows:
            cells = (c.ljust(w) if i < 2 else c.rjust(w) for i, (c, w) in enumerate(zip(r, widths, strict=True)))
            lines.append("  ".join(cells).rstrip())
        mesh_order = self.metrics[0].mesh_order if self.metrics else 2.0
        lines.append(
            f"Δ: change relative to the base run. p(Δt): order in Δt observed from Δt, Δt/2, Δt/4 (* nominal or "
            f"given). Mesh order assumed {mesh_order:g}. estimate: Richardson f* = base − e_Δt − e_h; error: base − f*; "
            f"interact.: [f(Δt/2, 2n) − f(Δt/2) − f(2n) + f(base)]/|f*|."
        )
        if sim.control is not None:
            lines.append(
                "Controlled run: the law (21) contains K̂⁻¹, which depends on Δt, so at a fixed Q*/W halving Δt also "
                "changes the controller; the Δt changes include that."
            )
        lines.extend(notes)
        for f in self.failures:
            lines.append(f"FAILED run {f.run}: {f.error_type}: {f.message}")
        return "\n".join(lines)

    def __repr__(self) -> str:
        return self.to_text()


def _refined(sim: Simulation, dt_div: int, el_factor: int) -> Simulation:
    """``sim`` with Δt/dt_div and el_factor × the elements (base acceleration resampled
    linearly onto the finer steps)."""
    changes: dict[str, Any] = dict(record=("tip", "control_input"), every=1)
    if dt_div != 1:
        changes["dt"] = sim.dt / dt_div
        a = sim.base_acceleration
        if a is not None:
            t = np.arange(a.size) * sim.dt
            t_fine = np.arange((a.size - 1) * dt_div + 1) * (sim.dt / dt_div)
            changes["base_acceleration"] = np.interp(t_fine, t, a)
    if el_factor != 1:
        changes["pipe"] = sim.pipe.replace(n_elements=sim.pipe.n_elements * el_factor)
    return sim.replace(**changes)


def _user_metric(m: Callable[[SimulationResult], Any]) -> Callable[[SimulationResult, float], float | None]:
    """A user's metric ``m(result)`` as the table's ``(result, window) -> float``."""

    def metric(res: SimulationResult, _window: float) -> float | None:
        return float(m(res))

    metric.__name__ = getattr(m, "__name__", repr(m))
    return metric


def check_convergence(
    simulation: Simulation,
    *,
    metrics: Sequence[str | Callable[[SimulationResult], float]] = ("amplitude", "frequency", "cost", "peak_moment"),
    window: float = 1.0,
    executor: Executor | None = None,
    dt_order: float | None = None,
    mesh_order: float = 2.0,
) -> ConvergenceReport:
    """Reruns ``simulation`` with Δt/2 (and Δt/4), with twice the elements, and with
    both, and estimates how far its metrics are from converged.

    Parameters
    ----------
    simulation : Simulation
        The base run. It must start from ``initial_tip_displacement`` (an
        ``initial_displacement`` array belongs to one mesh). A base acceleration record
        is resampled linearly onto the finer steps. Actuators stay on nodes: x/L on the
        n-element mesh is a node of the 2n-element mesh.
    metrics : sequence of str or callable
        Names from :data:`METRICS` (``"amplitude"``, ``"frequency"``, ``"cost"``,
        ``"peak_moment"``), or callables ``metric(result) -> float`` named by their
        ``__name__``.
    window : float
        The final stretch [s] over which the limit cycle is measured.
    executor : concurrent.futures.Executor or None
        Passed to :func:`pipeflow.sweep` (None: all runs in Rust on every core).
    dt_order : float or None
        None: observe the order in Δt from Δt, Δt/2, Δt/4 (one more run, 4× the steps of
        the base run). A number: assume it and skip the Δt/4 run.
    mesh_order : float
        The order in the element length assumed for the mesh extrapolation.

    Returns
    -------
    ConvergenceReport
        Values, relative changes, Richardson estimates and errors per metric, the failed
        runs, ``ok(rtol)`` and a text table (``print(report)``).

    Raises
    ------
    ValueError
        ``simulation`` starts from an ``initial_displacement``, a metric name is
        unknown, or ``window``/``dt_order``/``mesh_order`` is not a positive number.
        (A refined run that cannot be built or run, e.g. 2n above the largest mesh,
        is reported in ``failures``, not raised.)

    Examples
    --------
    >>> import pipeflow as pf                                        # doctest: +SKIP
    >>> from pipeflow.convergence import check_convergence           # doctest: +SKIP
    >>> rep = check_convergence(pf.Simulation(pf.Pipe.lin_tsai_1997(), 22.0, 3.0))  # doctest: +SKIP
    >>> print(rep); rep.ok(1e-2)                                     # doctest: +SKIP
    """
    if not isinstance(simulation, Simulation):
        raise TypeError(f"`simulation` must be a pipeflow.Simulation, not {type(simulation).__name__}")
    if simulation.initial_displacement is not None:
        raise ValueError(
            "`simulation` starts from an `initial_displacement`, which belongs to its mesh and cannot be rerun on "
            "twice the elements; start it from `initial_tip_displacement` to check convergence"
        )
    if not (isinstance(window, (int, float)) and window > 0 and math.isfinite(window)):
        raise ValueError(f"`window` = {window!r} is invalid: expected a finite number of seconds > 0")
    for name, x in (("dt_order", dt_order), ("mesh_order", mesh_order)):
        if x is not None and not (isinstance(x, (int, float)) and x > 0 and math.isfinite(x)):
            raise ValueError(f"`{name}` = {x!r} is invalid: expected a finite order > 0")
    funcs: list[tuple[str, str, Callable[[SimulationResult, float], float | None]]] = []
    for m in metrics:
        if callable(m):
            funcs.append((getattr(m, "__name__", repr(m)), "", _user_metric(m)))
        elif m in METRICS:
            unit, fn = METRICS[m]
            funcs.append((m, unit, fn))
        else:
            raise ValueError(f"`metrics` has {m!r}: expected names among {list(METRICS)} or callables")

    labels = [k for k in RUNS if not (k == "dt/4" and dt_order is not None)]
    runs: dict[str, Simulation] = {}
    failures: list[RunFailure] = []
    for k in labels:
        try:
            # the base run too: every run records the tip and the control moments only
            runs[k] = _refined(simulation, *RUNS[k])
        except (ValueError, OverflowError) as err:
            failures.append(RunFailure(k, type(err).__name__, str(err)))
    todo = list(runs)
    results: dict[str, SimulationResult] = {}
    for k, res in zip(todo, sweep([runs[k] for k in todo], executor=executor), strict=True):
        if isinstance(res, FailedCase):
            failures.append(RunFailure(k, res.error_type, res.message))
        else:
            results[k] = res

    out = []
    for name, unit, fn in funcs:
        values: dict[str, float | None] = {}
        note = ""
        applicable = True
        for k in labels:
            if k not in results:
                values[k] = None
                continue
            try:
                v = fn(results[k], float(window))
            except ValueError as err:  # limit_cycle: no oscillation in the window
                values[k] = None
                note = note or f"{k}: {err}"
                continue
            if v is None:
                applicable = False
            values[k] = None if v is None else float(v)
        if not applicable:
            note = "n/a (no control)"
            out.append(MetricConvergence(name, unit, MappingProxyType(values), None, None, None, None, False,
                                         mesh_order, None, None, None, None, None, None, note))
            continue
        out.append(_metric(name, unit, values, dt_order=dt_order, mesh_order=mesh_order, note=note))
    failures.sort(key=lambda f: labels.index(f.run))
    return ConvergenceReport(simulation, MappingProxyType(runs), tuple(out), tuple(failures), float(window))
