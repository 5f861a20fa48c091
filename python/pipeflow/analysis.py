"""Post-processing of simulations: limit cycles and the bifurcation diagram.

Beyond the paper: the post-critical limit cycle of §4 (Fig. 6, uncontrolled) is
characterised by its amplitude and frequency, and followed over flow speed to see
whether the flutter onset is a supercritical Hopf bifurcation (amplitude² growing
linearly with v − v_cr).

:func:`limit_cycle` is the one definition of the limit-cycle frequency in pipeflow
(the report's bifurcation diagram and statement (11) of :mod:`pipeflow.paper.claims` use
it); its amplitude and its default window are those of
:func:`pipeflow._data.limit_cycle_amplitude` and :func:`pipeflow._data.limit_cycle_window`
(the last second of the run, or its last 10 % when that is shorter), which
:func:`pipeflow.grid` and ``SimulationResult`` summaries use too.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from pipeflow._data import limit_cycle_amplitude, limit_cycle_tail
from pipeflow.errors import DivergenceError, InvalidParameterError, SolverError
from pipeflow.linear import critical_flow_speed
from pipeflow.model import Pipe
from pipeflow.simulation import Simulation
from pipeflow.sweep import FailedCase, sweep

if TYPE_CHECKING:
    from concurrent.futures import Executor

    from matplotlib.axes import Axes

__all__ = [
    "LimitCycle",
    "limit_cycle",
    "upward_crossings",
    "Bifurcation",
    "bifurcation",
    "bifurcation_simulations",
    "bifurcation_diagram",
    "StabilityMap",
    "stability_map",
]


def upward_crossings(t: npt.ArrayLike, w: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """Times [s] where `w` crosses its mean upwards, linearly interpolated between samples.

    Parameters
    ----------
    t : ndarray (n,)
        Sample times [s].
    w : ndarray (n,)
        The signal (e.g. the tip w [m]).

    Returns
    -------
    ndarray
        The crossing times, increasing (empty for fewer than 3 samples).
    """
    ts = np.asarray(t, dtype=float)
    ws = np.asarray(w, dtype=float)
    if ws.size < 3:
        return np.empty(0)
    ws = ws - ws.mean()
    i = np.flatnonzero((ws[:-1] < 0.0) & (ws[1:] >= 0.0))
    out: npt.NDArray[np.float64] = ts[i] - ws[i] * (ts[i + 1] - ts[i]) / (ws[i + 1] - ws[i])
    return out


#: A window whose max |tip w| is below this share of the record's is at rest (round-off).
AT_REST = 1e-9
#: |growth rate| × window below this (the cycle peaks change by less than 1 % across the
#: window) is a limit cycle; below −it the response is decaying, above it growing.
STEADY = 0.01

#: The longest repeat, in intervals between upward crossings of the mean, that a periodic
#: response may have (a cycle whose harmonics cross the mean twice or three times a period).
REPEAT = 3

#: The states of :class:`LimitCycle`.
STATES = ("limit cycle", "growing", "decaying", "at rest", "irregular")


@dataclass(frozen=True)
class LimitCycle:
    """A limit cycle, measured over the last ``window`` seconds of a run.

    Attributes
    ----------
    amplitude : float
        Max |tip w| over the window [m] (:func:`pipeflow._data.limit_cycle_amplitude`).
    frequency : float
        From the upward crossings of the window's mean, linearly interpolated [Hz]; NaN
        when the window holds no oscillation (``state`` "at rest", or a decay without
        two crossings; ``reason`` says which).
    window : float
        The final stretch measured [s].
    state : str
        ``"limit cycle"`` (the peaks of the cycles change by less than :data:`STEADY`
        across the window), ``"growing"``, ``"decaying"`` (a sub-critical response: no
        limit cycle, ``amplitude`` is only the size of the decaying transient), or
        ``"at rest"`` (the window's max |tip w| is below :data:`AT_REST` times the
        record's: round-off), or ``"irregular"`` (the peaks, with their exponential trend
        removed, do not repeat to :data:`STEADY` after 1, 2 or 3 crossing intervals: a
        quasi-periodic or chaotic response, of which ``amplitude`` is only the window's max).
    growth_rate : float
        σ [1/s] of the cycles' half peak-to-peak, ∝ exp(σ t), fitted over the window's
        cycles (least squares on the log); NaN with fewer than two cycles.
    reason : str
        Why the state is not ``"limit cycle"`` ("" when it is).
    """

    amplitude: float
    frequency: float
    window: float
    state: str = "limit cycle"
    growth_rate: float = math.nan
    reason: str = ""

    @property
    def decaying(self) -> bool:
        """True for a sub-critical response: ``state`` "decaying" or "at rest"."""
        return self.state in ("decaying", "at rest")


def _cycle_peaks(ts: np.ndarray, ws: np.ndarray, tz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mid-time and half the peak-to-peak of w in each interval between upward crossings
    (independent of the window's mean, so unbiased for an exponential envelope)."""
    idx = np.searchsorted(ts, tz)
    tp, ap = [], []
    for a, b in zip(idx[:-1], idx[1:], strict=True):
        if b > a + 1:
            seg = ws[a:b]
            i, j = a + int(np.argmax(seg)), a + int(np.argmin(seg))
            tp.append(0.5 * (ts[i] + ts[j]))
            ap.append(0.5 * (ws[i] - ws[j]))
    return np.asarray(tp, dtype=float), np.asarray(ap, dtype=float)


def _scatter(r: np.ndarray) -> float:
    """How far the detrended log-peaks `r` are from repeating: min over p = 1 … REPEAT (with at
    least two comparisons) of max_i |r_{i+p} − r_i|; 0 with too few peaks to tell."""
    out = math.inf
    for p in range(1, REPEAT + 1):
        if r.size >= p + 2:
            out = min(out, float(np.max(np.abs(r[p:] - r[:-p]))))
    return 0.0 if math.isinf(out) else out


def _quarter_peaks(w: np.ndarray) -> tuple[float, float]:
    """max |w| over the first and over the last quarter of a window's samples."""
    q = max(1, w.size // 4)
    return float(np.abs(w[:q]).max()), float(np.abs(w[-q:]).max())


def limit_cycle(result: Any, *, window: float | None = None) -> LimitCycle:
    """The limit cycle at the end of `result`: its last `window` seconds.

    Parameters
    ----------
    result : SimulationResult or object
        Anything with ``t`` (n,) [s] and ``tip_displacement`` (n,) [m].
    window : float, optional
        Length of the final stretch analysed [s], 0 < window ≤ the run's duration
        (default: :func:`pipeflow._data.limit_cycle_window`, the last second, or the last
        10 % of a run shorter than 10 s).

    Returns
    -------
    LimitCycle
        Amplitude max |tip w| over the window [m] (:func:`pipeflow._data.limit_cycle_amplitude`),
        frequency [Hz] from the upward crossings of the window's mean
        (:func:`upward_crossings`): (number of crossings − 1) / (time from the first to the
        last), and whether the response holds a cycle or decays (``state``,
        ``growth_rate``, ``reason``). A response decayed to round-off (below v_cr) is
        ``"at rest"`` with frequency NaN, never a frequency of the round-off.

    Raises
    ------
    pipeflow.InvalidParameterError
        `window` outside (0, duration] (a ``ValueError``).
    ValueError
        Fewer than two upward crossings in the window while |tip w| does not decay
        (no oscillation to measure: e.g. a static deflection).
    """
    t, w = np.asarray(result.t, dtype=float), np.asarray(result.tip_displacement, dtype=float)
    sel, window = limit_cycle_tail(t, window)
    ts, ws = t[sel], w[sel]
    amp = limit_cycle_amplitude(t, w, window)
    peak = float(np.max(np.abs(w))) if w.size else 0.0
    if not amp > AT_REST * peak:
        return LimitCycle(amp, math.nan, window, "at rest", math.nan,
                          f"max |tip w| over the last {window:g} s is {amp:.3g} m, below {AT_REST:g} of the "
                          f"record's {peak:.3g} m: the response has decayed to round-off")
    tz = upward_crossings(ts, ws)
    if len(tz) < 2:
        first, last = _quarter_peaks(ws)
        if last < first:
            return LimitCycle(amp, math.nan, window, "decaying", math.nan,
                              f"no oscillation in the last {window:g} s (fewer than two upward crossings of the "
                              f"mean) and |tip w| falls from {first:.3g} m to {last:.3g} m")
        raise ValueError(
            f"no oscillation to measure: fewer than two upward zero crossings of the tip w in the last "
            f"`window` = {window!r} s"
        )
    freq = float((len(tz) - 1) / (tz[-1] - tz[0]))
    tp, ap = _cycle_peaks(ts, ws, tz)
    sigma = math.nan
    state, reason = "limit cycle", ""
    if tp.size >= 2 and np.all(ap > 0):
        slope, icpt = np.polyfit(tp - tp[0], np.log(ap), 1)
        sigma = float(slope)
        change = sigma * window
        scatter = _scatter(np.log(ap) - (slope * (tp - tp[0]) + icpt))
        if scatter > STEADY:
            state = "irregular"
            reason = (f"the cycle peaks do not repeat: with their trend removed they differ by {scatter:.1%} or more "
                      f"after 1 to {REPEAT} crossing intervals over the {window:g} s window (a quasi-periodic or "
                      f"irregular response; the amplitude is the window's max |tip w|)")
        elif change < -STEADY:
            state = "decaying"
            reason = (f"the cycle peaks decay at σ = {sigma:.3g} 1/s (by {-change:.1%} over the {window:g} s window): "
                      f"no limit cycle")
        elif change > STEADY:
            state = "growing"
            reason = (f"the cycle peaks grow at σ = {sigma:.3g} 1/s (by {change:.1%} over the {window:g} s window): "
                      f"not yet on the limit cycle")
    else:
        # fewer than two cycle peaks: no fit, so the window's first and last quarters judge
        # whether the motion holds (a decay must not read as a cycle)
        first, last = _quarter_peaks(ws)
        if abs(last / first - 1.0) > STEADY:
            state = "decaying" if last < first else "growing"
            reason = (f"fewer than two cycle peaks in the {window:g} s window, and |tip w| goes from {first:.3g} m in "
                      f"its first quarter to {last:.3g} m in its last: no limit cycle (a longer window gives the rate)")
        else:
            reason = (f"fewer than two cycle peaks in the {window:g} s window: the cycle is judged steady from its "
                      f"first and last quarters (|tip w| {first:.3g} and {last:.3g} m); a longer window tests it")
    return LimitCycle(amp, freq, window, state, sigma, reason)


@dataclass(frozen=True, eq=False)
class Bifurcation:
    """Limit-cycle amplitude and frequency against flow speed.

    A supercritical Hopf bifurcation has amplitude² ≈ linear in v − v_cr near onset
    (intercept ≈ 0); ``onset`` is where the fitted line reaches zero.

    Attributes
    ----------
    flow_speed : ndarray (m,)
        The flow speeds [m/s].
    amplitude : ndarray (m,)
        Limit-cycle amplitude at each speed [m] (:func:`limit_cycle`); 0 where the
        response decays (``decaying``): no limit cycle.
    frequency : ndarray (m,)
        Limit-cycle frequency at each speed [Hz]; NaN where the response decays.
    critical_speed : float
        v_cr of the linear analysis [m/s].
    formulation : str
        The runs' formulation.
    slope, intercept : float
        The least-squares line amplitude² = slope·(v − v_cr) + intercept [m²/(m/s), m²],
        fitted over the speeds with a cycle, growing or settled (not the decaying or irregular
        ones; NaN with fewer than two: ``states`` says why).
    r_squared : float
        Coefficient of determination of that line (NaN likewise).
    states : tuple of str
        :attr:`LimitCycle.state` at each speed ("limit cycle", "growing", "decaying",
        "at rest", "irregular").
    """

    flow_speed: npt.NDArray[np.float64]
    amplitude: npt.NDArray[np.float64]
    frequency: npt.NDArray[np.float64]
    critical_speed: float
    formulation: str
    slope: float
    intercept: float
    r_squared: float
    states: tuple[str, ...] = ()

    @property
    def decaying(self) -> npt.NDArray[np.bool_]:
        """True at the speeds whose response decays (sub-critical: no limit cycle)."""
        return np.array([st in ("decaying", "at rest") for st in self.states], dtype=bool)

    @property
    def onset(self) -> float:
        """Flow speed where the fitted amplitude² vanishes [m/s] (NaN without a fit)."""
        return self.critical_speed - self.intercept / self.slope

    def plot(self, ax: Axes | None = None, **kwargs: Any) -> Any:
        """Amplitude against flow speed (see :func:`pipeflow.plots.plot_bifurcation`).

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Axes to draw on (default: a new figure).
        **kwargs
            Passed to :func:`pipeflow.plots.plot_bifurcation`.

        Returns
        -------
        matplotlib.axes.Axes
            What :func:`pipeflow.plots.plot_bifurcation` returns.
        """
        from pipeflow.plots import plot_bifurcation

        return plot_bifurcation(self.flow_speed, self.amplitude, ax=ax, **kwargs)


def bifurcation_simulations(
    pipe: Pipe,
    flow_speeds: Sequence[float],
    *,
    duration: float = 10.0,
    **options: Any,
) -> list[Simulation]:
    """The uncontrolled runs of a bifurcation diagram, one per flow speed (nothing is run).

    Parameters
    ----------
    pipe : Pipe
        The pipe.
    flow_speeds : sequence of float
        At least two flow speeds [m/s], increasing; they may span the critical speed
        (the sub-critical ones decay: :func:`bifurcation_diagram` reports them so).
    duration : float
        Length of each run [s].
    **options
        Further :class:`pipeflow.Simulation` arguments (``dt``, ``scheme``,
        ``formulation``, …; their defaults are the Simulation's, the accurate scheme:
        converged steps, so the amplitudes do not depend on Δt).

    Returns
    -------
    list of pipeflow.Simulation
        One spec per flow speed, in order.

    Raises
    ------
    pipeflow.InvalidParameterError
        Not a sequence of at least two speeds, or not increasing (the message names the
        offending speeds); a speed :class:`pipeflow.Simulation` refuses.
    """
    vs = np.asarray(flow_speeds, dtype=float)
    if vs.ndim != 1 or vs.size < 2:
        raise InvalidParameterError(
            f"`flow_speeds` has shape {vs.shape}: expected a sequence of at least two flow speeds [m/s]")
    bad = np.flatnonzero(~(np.diff(vs) > 0))
    if bad.size:
        i = int(bad[0])
        raise InvalidParameterError(
            f"`flow_speeds`[{i + 1}] = {float(vs[i + 1])!r} m/s after `flow_speeds`[{i}] = {float(vs[i])!r} m/s is "
            f"invalid: "
            f"expected increasing speeds")
    return [
        Simulation(pipe, float(v), duration, **options)
        for v in vs
    ]


def bifurcation_diagram(results: Sequence[Any], *, window: float | None = None) -> Bifurcation:
    """The bifurcation diagram of computed runs (see :func:`bifurcation`).

    Parameters
    ----------
    results : sequence of SimulationResult or FailedCase
        Uncontrolled runs of one pipe and formulation at increasing flow speeds, e.g.
        ``pipeflow.sweep(bifurcation_simulations(...))``.
    window : float, optional
        Final stretch [s] over which :func:`limit_cycle` measures each run (default: its
        default window, the last second of a run of 10 s or more).

    Returns
    -------
    Bifurcation
        Amplitude and frequency against flow speed, with the fitted line.

    Raises
    ------
    ValueError
        Fewer than two runs, or a run that neither oscillates nor decays (:func:`limit_cycle`).
    pipeflow.DivergenceError
        A run diverged (a :class:`pipeflow.FailedCase` among `results`).
    pipeflow.SolverError
        A run failed otherwise.
    """
    if len(results) < 2:
        raise ValueError(f"`results` has {len(results)} run(s): expected at least two flow speeds")
    for r in results:
        if isinstance(r, FailedCase):
            error = DivergenceError if r.error_type == "DivergenceError" else SolverError
            raise error(f"bifurcation run at v = {r.case.flow_speed!r} m/s failed: {r.error_type}: {r.message}")
    spec = results[0].inputs
    vs = np.array([r.inputs.flow_speed for r in results], dtype=float)
    vcr = critical_flow_speed(spec.pipe)
    cycles = [limit_cycle(r, window=window) for r in results]
    states = tuple(c.state for c in cycles)
    decaying = np.array([c.decaying for c in cycles], dtype=bool)
    amp = np.array([0.0 if d else c.amplitude for c, d in zip(cycles, decaying, strict=True)])
    freq = np.array([math.nan if d else c.frequency for c, d in zip(cycles, decaying, strict=True)])
    slope = intercept = r2 = math.nan
    fit = ~decaying & np.array([st != "irregular" for st in states], dtype=bool)
    if np.count_nonzero(fit) >= 2:
        x, y = vs[fit] - vcr, amp[fit] ** 2
        slope, intercept = (float(c) for c in np.polyfit(x, y, 1))
        resid = y - (slope * x + intercept)
        ss = float(np.sum((y - y.mean()) ** 2))
        r2 = 1.0 - float(np.sum(resid**2)) / ss if ss > 0 else math.nan
    return Bifurcation(vs, amp, freq, vcr, spec.formulation, slope, intercept, r2, states)


def bifurcation(
    pipe: Pipe,
    flow_speeds: Sequence[float],
    *,
    duration: float = 10.0,
    window: float | None = None,
    executor: Executor | None = None,
    **options: Any,
) -> Bifurcation:
    """Bifurcation diagram: uncontrolled limit cycles at each of `flow_speeds`.

    Parameters
    ----------
    pipe : Pipe
        The pipe.
    flow_speeds : sequence of float
        At least two flow speeds [m/s], increasing; a range spanning the critical speed
        reports the sub-critical points as decaying (amplitude 0, ``decaying``).
    duration : float
        Length of each run [s].
    window : float, optional
        Final stretch [s] measured by :func:`limit_cycle` (default: its default window,
        the last second of a run of 10 s or more, the last 10 % of a shorter one).
    executor : concurrent.futures.Executor, optional
        Passed to :func:`pipeflow.sweep` (default: all cores, in Rust).
    **options
        :class:`pipeflow.Simulation` arguments (defaults: the Simulation's accurate
        scheme; the paper's one solve per step overestimates the amplitude by ~10 % at
        Δt = 1e-3 s and can blow up at large amplitude).

    Returns
    -------
    Bifurcation
        Amplitude and frequency against flow speed, with the fitted line.
    """
    sims = bifurcation_simulations(pipe, flow_speeds, duration=duration, **options)
    return bifurcation_diagram(sweep(sims, executor=executor), window=window)


@dataclass(frozen=True)
class StabilityMap:
    """Stability boundaries u(β) of the dimensionless pipe for several gravity parameters.

    Attributes
    ----------
    gammas : tuple of float
        γ = (μp+μf) g L³/EI of each curve (> 0 hanging, < 0 standing).
    betas : ndarray (m,)
        Mass ratios β.
    boundaries : dict
        γ -> list (one per β) of lists of (u, kind) with kind ``"lost"`` or ``"regained"``,
        in increasing u (a pipe buckled at rest, γ < −7.837, starts with ``"regained"``).
    u_max : float
        Upper end of every search in u.
    n_elements : int
        Mesh of :meth:`pipeflow.Pipe.dimensionless`.
    """

    gammas: tuple[float, ...]
    betas: np.ndarray
    boundaries: dict[float, list[list[tuple[float, str]]]]
    u_max: float
    n_elements: int

    def first_loss(self, gamma: float) -> np.ndarray:
        """u_cr(β): the first ``"lost"`` boundary for each β.

        Parameters
        ----------
        gamma : float
            One of :attr:`gammas`.

        Returns
        -------
        ndarray (m,)
            u_cr at each of :attr:`betas` (NaN where stability is not lost below u_max).
        """
        return np.array([next((u for u, k in b if k == "lost"), np.nan) for b in self.boundaries[gamma]])


#: The default mass ratios of :func:`stability_map`.
_MAP_BETAS = (0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95)


def stability_map(gammas: Sequence[float] = (-10.0, 0.0, 10.0, 100.0), betas: npt.ArrayLike | None = None, *,
                  u_max: float = 40.0, n_elements: int = 12) -> StabilityMap:
    """The β–u stability map of Païdoussis (1998, §3.5.6, Fig. 3.45): every boundary in
    (0, u_max] of :func:`pipeflow.dimensionless_stability_boundaries` on
    ``Pipe.dimensionless(β, gamma=γ, n_elements=n_elements)`` for each γ and β.

    Parameters
    ----------
    gammas : sequence of float
        Gravity parameters γ.
    betas : array_like, optional
        Mass ratios 0 < β < 1 (default 0.05, 0.1, 0.2, …, 0.9, 0.95).
    u_max : float
        Upper end of each search in u.
    n_elements : int
        Elements of each pipe (12 give u_cr to about 1e-4 relative).

    Returns
    -------
    StabilityMap
        Every boundary of every (γ, β), with u_cr(β) by :meth:`StabilityMap.first_loss`.
    """
    from pipeflow.linear import dimensionless_stability_boundaries
    from pipeflow.model import Pipe

    bs = np.array(_MAP_BETAS) if betas is None else np.asarray(betas, dtype=float)
    out: dict[float, list[list[tuple[float, str]]]] = {}
    for g in gammas:
        out[float(g)] = [[(b.flow_speed, b.kind) for b in dimensionless_stability_boundaries(
            Pipe.dimensionless(float(beta), gamma=float(g), n_elements=n_elements), u_max=u_max)] for beta in bs]
    return StabilityMap(tuple(float(g) for g in gammas), bs, out, float(u_max), int(n_elements))
