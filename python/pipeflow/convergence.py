"""Is a run converged? Rerun it at Δt/2, Δt/4 and on 2n, 4n elements, observe the orders,
and bound the error.

:func:`check_convergence` reruns a :class:`pipeflow.Simulation` at

* Δt/2 and Δt/4 (same mesh): three levels in Δt, the observed order in Δt;
* 2n and 4n elements (same Δt): three levels in the mesh, the observed order in h = L/n;
* Δt/2 with 2n elements: whether the two errors add up (the interaction),

all in one parallel :func:`pipeflow.sweep`, and returns a :class:`ConvergenceReport` with,
for every metric, the values, the observed orders, an estimate of the converged value, an
**interval** for it and for the base run's error, and whether the orders are asymptotic.
:func:`converge` refines the mesh and the step until that interval meets a tolerance.

Three levels in each direction
------------------------------
With f ≈ f* + a hᵖ in one direction (h the element length or Δt) and the values f₁, f₂, f₄
at h, h/2, h/4, the differences d₁ = f₁ − f₂ and d₂ = f₂ − f₄ give the observed order
p = log₂(d₁/d₂) when they shrink monotonically (same sign, |d₂| < |d₁|). The levels are
**asymptotic** when, in addition, p is within :data:`ASYMPTOTIC_BAND` (± 0.5) of the
nominal order p₀ (2 in Δt for both integrators, average-acceleration Newmark and
generalized-α; ``mesh_order``, default 2, in the mesh: the order of the static elastica of
the corotational Hermite element, ``tests/test_statics.py``). Then

    tail = d₂ / (2ᵖ − 1)          (what remains beyond f₄, Richardson with the observed p)
    U = F_s |tail|,  F_s = 1.25   (Roache's safety factor of the grid convergence index
                                   for three grids)

and otherwise (the levels disagree: not monotone, or p far from p₀) nothing is
extrapolated, tail = 0, and U = F_s max(|d₁|, |d₂|, |d₂/(2ᵖ − 1)|) (the last term only
when monotone) — conservative, and flagged (``asymptotic`` False, with a note). Differences
at round-off mean converged: tail = 0 and U is the round-off.

The converged value and the interval
------------------------------------
The base run's error in Δt is e_Δt = (f₁ − f₄)_Δt + tail_Δt (levels on the base mesh),
in the mesh e_h = (f₁ − f₄)_h + tail_h (levels at the base Δt); the estimate is
f* = f(base) − e_Δt − e_h, and

    f* ∈ [f* − U, f* + U],   U = U_Δt + U_h + F_s · (8/3) |I|,

with I = f(Δt/2, 2n) − f(Δt/2) − f(2n) + f(base) the interaction: e_Δt is measured on the
base mesh, and with the mesh it changes by (4/3) I per doubling, (8/3) I at most up to 4n.
The base run's error lies in [f(base) − f* − U, f(base) − f* + U];
:meth:`MetricConvergence.ok` asks its larger end, relative to |f*|, to be within ``rtol``.
No estimator can promise to bracket every case; ``tests/test_convergence.py`` checks that
the interval holds converged references (80 and 160 elements at Δt/4 and Δt/8,
``tests/reference/convergence_refs.json``, written by ``benches/convergence_refs.py``) on
the paper's pipe at 22, 24 and 26 m/s from 10 and from 20 elements, horizontal and standing
under gravity.

``dt_order=p`` assumes the order in Δt and skips the Δt/4 run: then tail_Δt = d₁/(2ᵖ − 1)
from two levels, with Roache's two-grid factor 3 in U_Δt.

Metrics
-------
``"amplitude"`` [m] and ``"frequency"`` [Hz]
    :func:`pipeflow.analysis.limit_cycle` over the last ``window`` seconds: max |tip w|
    and the upward mean-crossing rate of the tip w (the one definition in pipeflow). A
    run whose response has decayed to rest has no frequency (the metric is missing, with
    a note).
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
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np

from pipeflow.analysis import LimitCycle, limit_cycle
from pipeflow.results import SimulationResult
from pipeflow.simulation import Simulation
from pipeflow.sweep import FailedCase, sweep

__all__ = ["check_convergence", "converge", "ConvergenceReport", "Converged", "MetricConvergence", "RunFailure",
           "Levels", "levels", "richardson", "METRICS"]

#: Nominal order in Δt of the integrators (average-acceleration Newmark, generalized-α).
NOMINAL_DT_ORDER = 2.0
#: An observed order within this of the nominal one is asymptotic.
ASYMPTOTIC_BAND = 0.5
#: Roache's safety factors of the grid convergence index: three levels, two levels.
SAFETY_3, SAFETY_2 = 1.25, 3.0
#: Differences below this many ulps of the value are round-off (no order is observed).
_ROUNDOFF = 1e3 * np.finfo(float).eps

#: The runs, in the order of the table: label → (Δt divisor, element factor).
RUNS: dict[str, tuple[int, int]] = {
    "base": (1, 1),
    "dt/2": (2, 1),
    "dt/4": (4, 1),
    "2n": (1, 2),
    "4n": (1, 4),
    "dt/2, 2n": (2, 2),
}


def _cycle(res: SimulationResult, window: float) -> LimitCycle:
    """The limit cycle of a level, or a ValueError when its response has none to converge
    (irregular: its amplitude and frequency are not a cycle's, the level cannot be compared)."""
    lc = limit_cycle(res, window=window)
    if lc.state == "irregular":
        raise ValueError(f"{res.inputs.pipe.n_elements} elements, dt = {res.inputs.dt:g} s: {lc.reason}")
    return lc


def _amplitude(res: SimulationResult, window: float) -> float:
    return _cycle(res, window).amplitude


def _frequency(res: SimulationResult, window: float) -> float:
    lc = _cycle(res, window)
    if not math.isfinite(lc.frequency):
        raise ValueError(lc.reason)
    return lc.frequency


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
class Levels:
    """What three (or two) levels h, h/2, h/4 of one discretisation parameter say.

    Attributes
    ----------
    order : float or None
        The order used: observed (``observed``), assumed, or None (round-off or not
        monotone).
    observed : bool
        Whether ``order`` is log₂(d₁/d₂) of the levels.
    asymptotic : bool
        Whether the levels agree with the nominal order (monotone, observed order within
        :data:`ASYMPTOTIC_BAND` of it), or are converged to round-off, or the order was
        assumed.
    error : float
        The error of the coarsest level: f₁ − f_finest + tail.
    tail : float
        The extrapolated remainder beyond the finest level (0 when not asymptotic).
    half_width : float
        U: the uncertainty of f₁ − error as the converged value.
    note : str
        Why the levels are not asymptotic ("" when they are).
    """

    order: float | None
    observed: bool
    asymptotic: bool
    error: float
    tail: float
    half_width: float
    note: str = ""


def levels(f1: float, f2: float, f4: float | None = None, *, nominal: float = NOMINAL_DT_ORDER,
           order: float | None = None, what: str = "h") -> Levels:
    """The error of ``f1`` and its uncertainty from values at h, h/2 (and h/4).

    Parameters
    ----------
    f1, f2, f4 : float
        Values at h, h/2 and (optionally) h/4.
    nominal : float
        The order expected in the asymptotic range.
    order : float or None
        An order to assume (two levels: ``f4`` is ignored); None: observe it from the
        three levels.
    what : str
        The parameter's name, for the note.

    Returns
    -------
    Levels
        See the module's "Three levels in each direction".
    """
    d1 = f1 - f2
    if order is not None or f4 is None:
        p = nominal if order is None else float(order)
        tail = d1 / (2.0**p - 1.0)
        return Levels(p, False, True, d1 + tail, tail, SAFETY_2 * abs(tail))
    d2 = f2 - f4
    scale = max(abs(f1), abs(f2), abs(f4))
    roundoff = _ROUNDOFF * scale
    if max(abs(d1), abs(d2)) <= roundoff:
        return Levels(None, False, True, f1 - f4, 0.0, roundoff)
    if d1 * d2 > 0 and abs(d2) < abs(d1):
        p = math.log2(d1 / d2)
        tail = d2 / (2.0**p - 1.0)
        if abs(p - nominal) <= ASYMPTOTIC_BAND:
            return Levels(p, True, True, f1 - f4 + tail, tail, SAFETY_3 * abs(tail))
        note = f"observed order in {what} {p:.2f}, not within {ASYMPTOTIC_BAND:g} of {nominal:g}: not yet asymptotic"
        return Levels(p, True, False, f1 - f4, 0.0, SAFETY_3 * max(abs(d1), abs(d2), abs(tail)), note)
    note = (f"the levels in {what} do not converge monotonically (changes {d1:.3g}, {d2:.3g}): "
            f"not yet asymptotic")
    return Levels(None, False, False, f1 - f4, 0.0, SAFETY_3 * max(abs(d1), abs(d2)), note)


def richardson(f1: float, f2: float, f4: float | None = None, *, order: float | None = None,
               nominal: float = NOMINAL_DT_ORDER) -> tuple[float, float, bool]:
    """The Richardson error of ``f1`` from values at steps h, h/2 (and h/4).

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
        "4n", "dt/2, 2n"; "dt/4" only when the order in Δt is observed).
    change_dt, change_elements, change_both : float or None
        (f(run) − f(base)) / |f(base)| for the Δt/2, 2n and (Δt/2, 2n) runs.
    dt_order : float or None
        The order p in Δt used (observed or assumed; None when not observable).
    dt_order_observed : bool
        Whether ``dt_order`` was observed from Δt, Δt/2, Δt/4.
    mesh_order : float or None
        The order q in the mesh observed from n, 2n, 4n (None when not observable).
    error_dt, error_elements : float or None
        Estimated errors of the base run from Δt and from the mesh (e_Δt, e_h).
    estimate : float or None
        The estimated converged value f*.
    error : float or None
        Estimated error of the base run, f(base) − f*.
    relative_error : float or None
        ``error / |estimate|``.
    interaction : float or None
        [f(Δt/2, 2n) − f(Δt/2) − f(2n) + f(base)] / |f*|: what the additive error
        model misses.
    interval : (float, float) or None
        Where the converged value lies: f* ± U.
    error_interval : (float, float) or None
        Where the base run's error lies: f(base) − f* ± U.
    asymptotic : bool
        Whether the levels in Δt and in the mesh agree with their nominal orders (else
        nothing is extrapolated in that direction and U is conservative).
    error_bound_dt, error_bound_elements : float or None
        (|e_Δt| + U_Δt)/|f*| and (|e_h| + U_h)/|f*|: the share of each direction in the
        bound (:func:`converge` refines the direction that exceeds half the tolerance).
    note : str
        Why a value is missing, or why the levels are not asymptotic.
    """

    name: str
    unit: str
    values: Mapping[str, float | None]
    change_dt: float | None
    change_elements: float | None
    change_both: float | None
    dt_order: float | None
    dt_order_observed: bool
    mesh_order: float | None
    error_dt: float | None
    error_elements: float | None
    estimate: float | None
    error: float | None
    relative_error: float | None
    interaction: float | None
    interval: tuple[float, float] | None = None
    error_interval: tuple[float, float] | None = None
    asymptotic: bool = False
    error_bound_dt: float | None = None
    error_bound_elements: float | None = None
    note: str = ""

    @property
    def base(self) -> float | None:
        """The metric of the base run."""
        return self.values.get("base")

    @property
    def applicable(self) -> bool:
        """False for a metric that does not apply to this run (cost without control)."""
        return not self.note.startswith("n/a")

    @property
    def error_bound(self) -> float | None:
        """The largest |error| of the base run in ``error_interval``, relative to |f*|."""
        if self.error_interval is None or self.estimate is None or self.estimate == 0.0:
            return None
        return max(abs(e) for e in self.error_interval) / abs(self.estimate)

    def ok(self, rtol: float) -> bool:
        """Whether the base run's error is within ``rtol`` of |f*| over all of
        ``error_interval``.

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
        bound = self.error_bound
        return bound is not None and bound <= rtol


def _rel(x: float | None, ref: float | None) -> float | None:
    if x is None or ref is None or ref == 0.0:
        return None
    return x / abs(ref)


def _metric(name: str, unit: str, values: dict[str, float | None], *, dt_order: float | None,
            mesh_order: float, note: str) -> MetricConvergence:
    b, h, q, m, m4, both = (values.get(k) for k in ("base", "dt/2", "dt/4", "2n", "4n", "dt/2, 2n"))

    def change(x: float | None) -> float | None:
        return None if x is None or b is None else _rel(x - b, b)

    e_dt = e_h = est = err = rel = inter = None
    interval = error_interval = None
    asymptotic = False
    bound_dt = bound_h = None
    p = q_mesh = None
    observed = False
    have_dt = dt_order is not None or q is not None
    if b is not None and h is not None and m is not None and m4 is not None and have_dt:
        ldt = levels(b, h, q, nominal=NOMINAL_DT_ORDER, order=dt_order, what="Δt")
        lh = levels(b, m, m4, nominal=mesh_order, what="the mesh")
        p, observed, q_mesh = ldt.order, ldt.observed, lh.order
        e_dt, e_h = ldt.error, lh.error
        est = b - e_dt - e_h
        err = e_dt + e_h
        rel = _rel(err, est)
        if both is not None:
            inter_abs = both - (h + m - b)
            inter = _rel(inter_abs, est)
            u = ldt.half_width + lh.half_width + SAFETY_3 * 8.0 / 3.0 * abs(inter_abs)
            interval = (est - u, est + u)
            error_interval = (err - u, err + u)
            asymptotic = ldt.asymptotic and lh.asymptotic
        note = "; ".join(n for n in (note, ldt.note, lh.note) if n)
        if est != 0.0:
            bound_dt = (abs(e_dt) + ldt.half_width) / abs(est)
            bound_h = (abs(e_h) + lh.half_width) / abs(est)
    elif not note:
        note = "missing runs"
    return MetricConvergence(name, unit, MappingProxyType(dict(values)), change(h), change(m), change(both), p,
                             observed, q_mesh, e_dt, e_h, est, err, rel, inter, interval, error_interval,
                             asymptotic, bound_dt, bound_h, note)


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
        """Whether every run succeeded and every applicable metric's base-run error is
        within ``rtol`` over all of its interval.

        Parameters
        ----------
        rtol : float
            The relative tolerance, ≥ 0.

        Returns
        -------
        bool
            True when the mesh and the step are fine enough for every metric.
        """
        _check_rtol(rtol)
        return not self.failures and all(m.ok(rtol) for m in self.metrics)

    @property
    def asymptotic(self) -> bool:
        """Whether the levels of every applicable metric agree with the nominal orders."""
        return all(m.asymptotic for m in self.metrics if m.applicable)

    def to_text(self) -> str:
        """The report as a plain-text table.

        Returns
        -------
        str
            The runs made, then one row per metric: its value in the base, Δt/2, 2n and
            4n runs, the observed orders, the estimate of the converged value, the
            interval's half width, the base run's error and its bound (relative), and
            whether the levels are asymptotic; notes last.
        """
        sim = self.simulation
        n = sim.pipe.n_elements
        lines = [
            f"Convergence of {sim!r}",
            f"runs: base (Δt = {sim.dt:g} s, {n} elements), Δt/2"
            + (", Δt/4" if "dt/4" in self.runs else "")
            + f", 2n ({2 * n}), 4n ({4 * n} elements), Δt/2 with 2n; limit cycle over the last {self.window:g} s",
        ]
        cols = ["metric", "unit", "base", "Δt/2", "2n", "4n", "p(Δt)", "q(h)", "estimate", "± U", "rel.err",
                "bound", "asympt."]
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
                half = None if m.interval is None else 0.5 * (m.interval[1] - m.interval[0])
                rows.append([m.name, m.unit, g(v.get("base")), g(v.get("dt/2")), g(v.get("2n")), g(v.get("4n")),
                             p, g(m.mesh_order, ".2f"), g(m.estimate), g(half, ".2e"), g(m.relative_error, ".2e"),
                             g(m.error_bound, ".2e"), "yes" if m.asymptotic else "no"])
            if m.note:
                notes.append(f"{m.name}: {m.note}")
        widths = [max(len(r[i]) for r in rows) for i in range(len(cols))]
        for r in rows:
            cells = (c.ljust(w) if i < 2 else c.rjust(w) for i, (c, w) in enumerate(zip(r, widths, strict=True)))
            lines.append("  ".join(cells).rstrip())
        lines.append(
            "p(Δt), q(h): orders observed from three levels (* assumed). estimate: f* = base − e_Δt − e_h; the "
            "converged value lies in estimate ± U; bound: the largest |base − f*| in that interval over |f*|. "
            "asympt.: both orders within 0.5 of the nominal ones (else nothing is extrapolated and U is "
            "conservative)."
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


def _check_rtol(rtol: float) -> None:
    if not (isinstance(rtol, (int, float)) and rtol >= 0 and math.isfinite(rtol)):
        raise ValueError(f"`rtol` = {rtol!r} is invalid: expected a finite number >= 0")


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


def _validate(simulation: Simulation, window: float, dt_order: float | None, mesh_order: float,
              metrics: Sequence[str | Callable[[SimulationResult], float]]
              ) -> list[tuple[str, str, Callable[[SimulationResult, float], float | None]]]:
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
    return funcs


#: A cache of runs: (n_elements, Δt) → the result or the failure.
_Cache = dict[tuple[int, float], "SimulationResult | FailedCase"]


def _check(simulation: Simulation, funcs: list[tuple[str, str, Callable[[SimulationResult, float], float | None]]],
           window: float, executor: Executor | None, dt_order: float | None, mesh_order: float,
           cache: _Cache) -> ConvergenceReport:
    labels = [k for k in RUNS if not (k == "dt/4" and dt_order is not None)]
    runs: dict[str, Simulation] = {}
    failures: list[RunFailure] = []
    for k in labels:
        try:
            # the base run too: every run records the tip and the control moments only
            runs[k] = _refined(simulation, *RUNS[k])
        except (ValueError, OverflowError) as err:
            failures.append(RunFailure(k, type(err).__name__, str(err)))

    def key(s: Simulation) -> tuple[int, float]:
        return (s.pipe.n_elements, s.dt)

    todo = [k for k in runs if key(runs[k]) not in cache]
    for k, res in zip(todo, sweep([runs[k] for k in todo], executor=executor), strict=True):
        cache[key(runs[k])] = res
    results: dict[str, SimulationResult] = {}
    for k in runs:
        res = cache[key(runs[k])]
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
                                         None, None, None, None, None, None, None, note=note))
            continue
        out.append(_metric(name, unit, values, dt_order=dt_order, mesh_order=mesh_order, note=note))
    failures.sort(key=lambda f: labels.index(f.run))
    return ConvergenceReport(simulation, MappingProxyType(runs), tuple(out), tuple(failures), float(window))


def check_convergence(
    simulation: Simulation,
    *,
    metrics: Sequence[str | Callable[[SimulationResult], float]] = ("amplitude", "frequency", "cost", "peak_moment"),
    window: float = 1.0,
    executor: Executor | None = None,
    dt_order: float | None = None,
    mesh_order: float = 2.0,
) -> ConvergenceReport:
    """Reruns ``simulation`` at Δt/2 and Δt/4, on 2n and 4n elements, and at Δt/2 on 2n,
    and bounds how far its metrics are from converged.

    Parameters
    ----------
    simulation : Simulation
        The base run. It must start from ``initial_tip_displacement`` (an
        ``initial_displacement`` array belongs to one mesh). A base acceleration record
        is resampled linearly onto the finer steps. Actuators stay on nodes: x/L on the
        n-element mesh is a node of the 2n- and 4n-element meshes.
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
        The nominal order in the element length: observed orders within
        :data:`ASYMPTOTIC_BAND` of it are asymptotic.

    Returns
    -------
    ConvergenceReport
        Values, observed orders, estimates, intervals and error bounds per metric, the
        failed runs, ``ok(rtol)`` and a text table (``print(report)``).

    Raises
    ------
    ValueError
        ``simulation`` starts from an ``initial_displacement``, a metric name is
        unknown, or ``window``/``dt_order``/``mesh_order`` is not a positive number.
        (A refined run that cannot be built or run, e.g. 4n above the largest mesh,
        is reported in ``failures``, not raised.)

    Examples
    --------
    >>> import pipeflow as pf                                        # doctest: +SKIP
    >>> rep = pf.check_convergence(pf.Simulation(pf.Pipe.lin_tsai_1997(), 22.0, 5.0))  # doctest: +SKIP
    >>> print(rep); rep.ok(1e-2)                                     # doctest: +SKIP
    """
    funcs = _validate(simulation, window, dt_order, mesh_order, metrics)
    return _check(simulation, funcs, float(window), executor, dt_order, mesh_order, {})


@dataclass(frozen=True, repr=False)
class Converged:
    """What :func:`converge` chose and what it cost.

    Attributes
    ----------
    simulation : Simulation
        The chosen spec: the given one with the mesh and the step that met ``rtol`` (or
        the finest tried, when ``met`` is False).
    report : ConvergenceReport
        The check of the chosen spec (its intervals and bounds).
    rtol : float
        The tolerance asked for.
    met : bool
        Whether ``report.ok(rtol)``.
    history : tuple of (int, float, float or None)
        Each spec checked: (elements, Δt [s], largest error bound of its metrics).
    reports : tuple of ConvergenceReport
        The check of each spec in ``history`` (the last is ``report``).
    runs : int
        Distinct runs made (refined checks reuse the runs they share).
    element_steps : int
        Their cost: Σ elements × steps.
    seconds : float
        Wall-clock time of all the runs and checks [s].
    """

    simulation: Simulation
    report: ConvergenceReport
    rtol: float
    met: bool
    history: tuple[tuple[int, float, float | None], ...]
    reports: tuple[ConvergenceReport, ...]
    runs: int
    element_steps: int
    seconds: float

    def to_text(self) -> str:
        """What was tried, what was chosen, and the cost, then the chosen check's table.

        Returns
        -------
        str
            The text.
        """
        sim = self.simulation
        tried = ", ".join(f"{n} el/Δt = {dt:g} s" + ("" if b is None else f" ({b:.2e})") for n, dt, b in self.history)
        head = (f"converge to rtol = {self.rtol:g}: {'met' if self.met else 'NOT met'} with {sim.pipe.n_elements} "
                f"elements and Δt = {sim.dt:g} s; tried {tried}; cost {self.runs} runs, "
                f"{self.element_steps:.3g} element-steps, {self.seconds:.3g} s")
        return head + "\n" + self.report.to_text()

    def __repr__(self) -> str:
        return self.to_text()


def converge(
    simulation: Simulation,
    rtol: float = 1e-3,
    *,
    metrics: Sequence[str | Callable[[SimulationResult], float]] = ("amplitude", "frequency"),
    window: float = 1.0,
    executor: Executor | None = None,
    mesh_order: float = 2.0,
    max_refinements: int = 4,
) -> Converged:
    """Refines the mesh and the step of ``simulation`` until :func:`check_convergence`
    bounds the error of every metric within ``rtol``.

    Starting from the given mesh and Δt, each check that misses ``rtol`` doubles the
    elements when the mesh's share of a bound (``error_bound_elements``) exceeds
    rtol/2, halves Δt when the step's share does (``error_bound_dt``), both when neither
    does (the interaction dominates), and checks again; runs shared between checks are
    made once.

    Parameters
    ----------
    simulation : Simulation
        The starting spec (as for :func:`check_convergence`).
    rtol : float
        The relative tolerance on each metric's error, > 0.
    metrics : sequence of str or callable
        As for :func:`check_convergence` (default: the limit cycle's amplitude and
        frequency).
    window : float
        The limit-cycle window [s].
    executor : concurrent.futures.Executor or None
        Passed to :func:`pipeflow.sweep`.
    mesh_order : float
        The nominal order in the mesh (:func:`check_convergence`).
    max_refinements : int
        At most this many refinements after the first check, ≥ 0.

    Returns
    -------
    Converged
        The chosen spec, its check, whether ``rtol`` was met, every spec tried and the
        cost (runs, element-steps, seconds).

    Raises
    ------
    ValueError
        ``rtol`` not > 0, ``max_refinements`` not an integer ≥ 0, or what
        :func:`check_convergence` raises.

    Examples
    --------
    >>> import pipeflow as pf                                        # doctest: +SKIP
    >>> c = pf.converge(pf.Simulation(pf.Pipe.lin_tsai_1997(), 24.0, 5.0), rtol=1e-3)  # doctest: +SKIP
    >>> c.simulation.pipe.n_elements, c.simulation.dt, c.met         # doctest: +SKIP
    """
    _check_rtol(rtol)
    if rtol == 0:
        raise ValueError(f"`rtol` = {rtol!r} is invalid: expected a finite number > 0")
    if not (isinstance(max_refinements, (int, np.integer)) and not isinstance(max_refinements, bool)
            and max_refinements >= 0):
        raise ValueError(f"`max_refinements` = {max_refinements!r} is invalid: expected an integer >= 0")
    funcs = _validate(simulation, window, None, mesh_order, metrics)
    cache: _Cache = {}
    history: list[tuple[int, float, float | None]] = []
    reports: list[ConvergenceReport] = []
    start = time.perf_counter()
    sim = simulation
    while True:
        rep = _check(sim, funcs, float(window), executor, None, mesh_order, cache)
        bounds = [m.error_bound for m in rep.metrics if m.applicable]
        worst = None if any(b is None for b in bounds) or not bounds else max(b for b in bounds if b is not None)
        history.append((sim.pipe.n_elements, sim.dt, worst))
        reports.append(rep)
        met = rep.ok(rtol)
        if met or len(history) > max_refinements or rep.failures:
            break
        finer_mesh = any(m.error_bound_elements is None or m.error_bound_elements > rtol / 2
                         for m in rep.metrics if m.applicable and not m.ok(rtol))
        finer_dt = any(m.error_bound_dt is None or m.error_bound_dt > rtol / 2
                       for m in rep.metrics if m.applicable and not m.ok(rtol))
        if not (finer_mesh or finer_dt):
            finer_mesh = finer_dt = True
        sim = _refined(sim, 2 if finer_dt else 1, 2 if finer_mesh else 1).replace(
            record=simulation.record, every=simulation.every)
    seconds = time.perf_counter() - start
    done = [(n, dt) for (n, dt), r in cache.items() if not isinstance(r, FailedCase)]
    element_steps = sum(n * round(simulation.duration / dt) for n, dt in done)
    return Converged(sim, rep, float(rtol), met, tuple(history), tuple(reports), len(cache), int(element_steps),
                     seconds)
