"""The claims of Lin & Tsai (1997) §4, judged from computed runs.

Every function here is pure: it takes runs (a mapping
:class:`~pipeflow.paper.settings.Case` -> :class:`~pipeflow.SimulationResult`
or :class:`~pipeflow.FailedCase`, as in :class:`~pipeflow.paper.runs.ScenarioRuns`)
or the data derived from them (:mod:`pipeflow.paper.data`), applies an
explicit criterion and returns a :class:`Claim` with the numbers it
compared. Nothing here runs a simulation or draws. A failed run makes the
quantities that need it NaN and the claim not reproduced.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from pipeflow.analysis import limit_cycle
from pipeflow.paper.data import crossing_range, max_abs, rms, successes
from pipeflow.paper.settings import (
    BASE_SEED,
    BASE_STD,
    DISTURBANCE_WEIGHTS,
    DISTURBANCES,
    DT,
    FIG6_LOCATIONS,
    FIG6_Q_OVER_W,
    FIG11_WEIGHTS,
    INITIAL_TIP,
    LIMIT_CYCLE_WINDOW,
    MID_SPAN,
    PEAK_MOMENT_LIMIT,
    Case,
)

__all__ = [
    "CLAIM_TEXT",
    "CRITICAL_SPEED_PAPER",
    "STATEMENTS",
    "Statement",
    "claim_critical_speed",
    "claim_limit_cycle",
    "claim_more_control",
    "peak_envelope",
    "statement_of",
    "ELIMINATED_AFTER",
    "ELIMINATED_RATIO",
    "EARLY_WINDOW",
    "Claim",
    "claim_a",
    "claim_a6",
    "claim_b",
    "claim_c",
    "claim_d",
    "claim_e",
    "claim_f",
    "claim_g",
    "claim_h",
    "limit_cycle_frequency",
]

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
    "g10": "Control (Q*/W = 1, 2, 6, Δt = 1 ms, x/L = 0.5) lowers the RMS tip response under random base "
    "excitation over the long record used for the spectra (Fig 13).",
    "h": "The pipe vibrates as a travelling wave: the zero crossing of w moves along the pipe "
    "during one cycle (Figs 4–5).",
    "vcr": "The linear critical flow speed is 21.2 m/s (to the paper's 3 figures: within 0.05 m/s).",
    "lc": "Without control the vibration grows from the disturbance and settles on a steady amplitude, "
    "a limit cycle: the half-cycle peaks end at least 10 % above the first one after release and steady "
    "within 1 % over the last 0.5 s (the 2 s uncontrolled run of Figs 4–5, from the same start as Fig 6).",
    "m": "A higher Q*/W exerts more control and suppresses the vibration more: the peak |F| of the first "
    "0.1 s rises and the RMS tip w falls with each step Q*/W = 1, 2, 4, 5, 6 (Figs 8–9, Δt = 1 ms; the "
    "first 0.1 s because the paper adds that a small Q*/W needs a larger input afterwards, statement (10)).",
}

#: The paper's critical flow speed [m/s] (§4) and the half-unit of its last digit.
CRITICAL_SPEED_PAPER = 21.2
CRITICAL_SPEED_TOLERANCE = 0.05
#: Statement (6), check ``lc``: least growth of the half-cycle peak over the first one, steadiness over the
#: last stretch, and that stretch [s].
LIMIT_CYCLE_GROWTH = 1.1
LIMIT_CYCLE_STEADY = 0.01
LIMIT_CYCLE_LAST = 0.5


class Statement(NamedTuple):
    """One statement of the paper's §4, in the paper's order, with the checks that judge it.

    Attributes
    ----------
    number : int
        Its place in §4 (1 = first statement checked): the report's label.
    figures : str
        The figures it is about, as the paper names them.
    quote : str
        The paper's own words (verbatim from the text; "…" marks an omission).
    ids : tuple of str
        The :class:`Claim` ids that check it (two for a statement checked on two records).
    """

    number: int
    figures: str
    quote: str
    ids: tuple[str, ...]


#: The statements of §4 that are checked, in the order the paper makes them.
STATEMENTS: tuple[Statement, ...] = (
    Statement(1, "§4 text", "The critical flow speed can be shown to be 21·2 m/s.", ("vcr",)),
    Statement(2, "Figure 2", "As can be seen in Figure 2, the actuator positioned at the beam center performs "
              "better than those located at the other positions.", ("a",)),
    Statement(3, "Figures 2, 3", "The variation of control cost due to the change of actuator location is more "
              "severe in Figure 2 than that in Figure 3.", ("b",)),
    Statement(4, "Figures 4, 5", "the system vibrates as a travelling wave; that is, the zero crossing, or "
              "vibration node, changes with time. … A wide range of change of zero crossing is apparent.", ("h",)),
    Statement(5, "Figure 6", "Consistent with that shown in Figure 2, the actuator located at the mid-point of the "
              "pipe performs better than those located at other places.", ("a6",)),
    Statement(6, "Figure 6", "The system response without control is included for reference, which shows the pipe "
              "vibration, when subjected to disturbance, grows and reaches a steady state amplitude, known as the "
              "limit cycle for non-linear system analysis.", ("lc",)),
    Statement(7, "Figures 8, 9", "For higher weighting parameter … more control input is exerted on the system to "
              "further suppress vibration of the system.", ("m",)),
    Statement(8, "Figure 8", "As denoted by a solid line in Figure 8, the pipe vibration is virtually eliminated "
              "after 0.3 s.", ("c",)),
    Statement(9, "Figure 9", "The corresponding peak control input is less than 0.04 N m.", ("d",)),
    Statement(10, "Figure 9", "Note that for a smaller weighting parameter, such as … a smaller control input is used "
              "in the instantaneous optimal control process initially. However, since the vibration of the system "
              "is not suppressed sufficiently, a larger control input is needed afterwards due to larger feedback "
              "quantities.", ("e",)),
    Statement(11, "Figure 13", "The peak at around 10 Hz corresponds to the second mode of the fluid conveying pipe, "
              "which dominates vibration of the system as the flow speed exceeds the critical value.", ("f",)),
    Statement(12, "Figures 11, 13", "As can be seen, the control scheme is also capable of mitigating excessive "
              "vibration of the pipe when it is subjected to a random base excitation.", ("g", "g10")),
)


def statement_of(cid: str) -> Statement:
    """The statement of §4 that claim `cid` checks."""
    for st in STATEMENTS:
        if cid in st.ids:
            return st
    raise KeyError(f"claim {cid!r} checks no statement of STATEMENTS")

#: Statement (8), check ``c``: time [s] after which the vibration counts as eliminated ("after 0.3 s").
ELIMINATED_AFTER = 0.3
#: Statement (8), check ``c``: |tip w| / initial tip w below which the vibration counts as eliminated.
ELIMINATED_RATIO = 0.05
#: Statement (10), check ``e``: the "at first" window [s] of the control moment.
EARLY_WINDOW = 0.1
#: Statement (4), check ``h``: least range of the w zero crossing over one cycle, as a fraction of L.
TRAVEL_FRACTION = 0.1
#: Statement (11), check ``f``: greatest distance [Hz] of the spectral peak from the linear flutter frequency.
FLUTTER_TOLERANCE = 0.5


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
    why : str
        One sentence that explains the verdict with its numbers.
    """

    id: str
    text: str
    reproduced: bool
    numbers: dict[str, Any] = field(default_factory=dict)
    why: str = ""

    @property
    def statement(self) -> Statement:
        """The statement of the paper this claim checks (:data:`STATEMENTS`)."""
        return statement_of(self.id)


def _claim(cid: str, reproduced: bool, why: str, **numbers: Any) -> Claim:
    clean = {k: (float(v) if isinstance(v, (np.floating, np.integer)) else v) for k, v in numbers.items()}
    return Claim(cid, CLAIM_TEXT[cid], bool(reproduced), clean, why)


def _mm(x: float) -> str:
    """A length [m] in mm, three significant figures."""
    return f"{1e3 * x:.3g} mm"


def _list(values: Mapping[Any, float], fmt: Callable[[float], str], key: str) -> str:
    return ", ".join(f"{fmt(v)} ({key} = {k:g})" for k, v in values.items())


def peak_envelope(t: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Time [s] and value of the largest |w| within each half cycle of `w` (between sign changes).

    Parameters
    ----------
    t, w : ndarray (n,)
        Times and a signal, e.g. the tip displacement [m].

    Returns
    -------
    t_peak, peak : ndarray
        One entry per stretch of constant sign (the last one may be incomplete).
    """
    t, w = np.asarray(t, dtype=float), np.asarray(w, dtype=float)
    if w.size == 0:
        return np.empty(0), np.empty(0)
    negative = np.signbit(w)
    bounds = np.r_[0, np.flatnonzero(negative[1:] != negative[:-1]) + 1, w.size]
    idx = np.array([a + int(np.argmax(np.abs(w[a:b]))) for a, b in zip(bounds[:-1], bounds[1:], strict=True)])
    return t[idx], np.abs(w[idx])


def _by_weight(runs: Mapping[Case, Any]) -> dict[float | None, Any]:
    """Q*/W -> successful result (None: uncontrolled), for runs at one location."""
    return {c.q_over_w: r for c, r in successes(runs).items()}


def _ratio(costs: np.ndarray) -> float:
    c = costs[np.isfinite(costs)]
    return float(c.max() / c.min()) if c.size and c.min() > 0 else math.nan


def limit_cycle_frequency(result: Any, window: float = LIMIT_CYCLE_WINDOW) -> float:
    """Limit-cycle frequency [Hz] of `result` over its last `window` s, or NaN.

    :func:`pipeflow.analysis.limit_cycle` (the definition), with its ValueError (a
    record shorter than `window`, or no oscillation in it) reported as NaN.
    """
    if result is None:
        return math.nan
    try:
        return limit_cycle(result, window=window).frequency
    except ValueError:
        return math.nan


# --------------------------------------------------------------------------------------
# Figs 2-3: cost against actuator location
# --------------------------------------------------------------------------------------


def claim_a(cost_22: Mapping[str, Any]) -> Claim:
    """Statement (2) (check ``a``), Fig 2: the actuator at x/L = 0.5 has the lowest cost J (eq. 15) at 22 m/s.

    Parameters
    ----------
    cost_22 : dict
        The cost curve at 22 m/s (:func:`pipeflow.paper.data.cost_curve`).
    """
    locations, costs = list(cost_22["locations"]), np.asarray(cost_22["cost"], dtype=float)
    finite = np.isfinite(costs)
    best = float(locations[np.nanargmin(costs)]) if finite.any() else math.nan
    order = [locations[i] for i in np.argsort(np.where(finite, costs, np.inf))]
    second = float(order[1]) if finite.sum() >= 2 else math.nan
    c_second = float(costs[locations.index(second)]) if math.isfinite(second) else math.nan
    c_min = float(np.nanmin(costs)) if finite.any() else math.nan
    if not finite.all():
        why = f"{int((~finite).sum())} of {len(costs)} locations diverged, so the cheapest is not known."
    else:
        why = (f"At {cost_22['flow_speed']:g} m/s the cheapest actuator is at x/L = {best:g} (J = {c_min:.4g}); "
               f"the next cheapest, x/L = {second:g}, costs {c_second / c_min:.2g} times as much (J = {c_second:.4g}).")
    return _claim(
        "a", finite.all() and best == MID_SPAN, why, best_location=best,
        cost_at_0_5=float(costs[locations.index(MID_SPAN)]) if MID_SPAN in locations else math.nan,
        min_cost=c_min, second_location=second, second_cost=c_second, dt_s=cost_22["dt"],
        q_over_w=cost_22["q_over_w"], duration_s=cost_22["duration"],
    )


def claim_b(cost_18: Mapping[str, Any], cost_22: Mapping[str, Any]) -> Claim:
    """Statement (3) (check ``b``), Figs 2–3: the cost varies more with location at 22 m/s than at 18 m/s (max/min)."""
    c18, c22 = np.asarray(cost_18["cost"], dtype=float), np.asarray(cost_22["cost"], dtype=float)
    r18, r22 = _ratio(c18), _ratio(c22)
    locations = np.asarray(cost_18["locations"])
    cheapest = float(locations[np.nanargmin(c18)]) if np.isfinite(c18).any() else math.nan
    interior = locations < 1.0 - 1e-9  # for information: the tip actuator dominates max/min
    i18, i22 = _ratio(c18[interior]), _ratio(c22[interior])
    tip = ~interior
    reproduced = r22 > r18
    why = (f"The max/min cost ratio over x/L = {locations.min():g}–{locations.max():g} is {r22:.3g} at "
           f"{cost_22['flow_speed']:g} m/s against {r18:.3g} at {cost_18['flow_speed']:g} m/s")
    if tip.any():
        why += (f"; both maxima are at the free end x/L = {float(locations[tip][0]):g} (J = {float(c22[tip][0]):.4g} "
                f"and {float(c18[tip][0]):.4g}), and without it the ratio is {i22:.3g} against {i18:.3g}")
        if (i22 > i18) != reproduced:
            why += (", so the verdict on all locations rests on that single point: the interior locations "
                    + ("do not bear the paper out" if reproduced else "do bear the paper out"))
    why += "."
    return _claim("b", reproduced, why, ratio_max_min_22=r22, ratio_max_min_18=r18,
                  ratio_without_tip_22=i22, ratio_without_tip_18=i18,
                  cheapest_location_18=cheapest, dt_s=cost_18["dt"], q_over_w=cost_18["q_over_w"],
                  duration_s=cost_18["duration"])


# --------------------------------------------------------------------------------------
# §4 text: the critical flow speed
# --------------------------------------------------------------------------------------


def claim_critical_speed(critical_speeds: Mapping[str, float], inertia: str) -> Claim:
    """Statement (1) (check ``vcr``), §4: the critical flow speed is 21.2 m/s, for the pipe with the `inertia` used.

    Parameters
    ----------
    critical_speeds : mapping
        Area moment of inertia (``"exact"``, ``"thin_wall"``) -> linear critical speed
        [m/s] (:func:`pipeflow.flutter`).
    inertia : str
        The one the figures use (the verdict is for it).
    """
    v = float(critical_speeds[inertia])
    ok = abs(v - CRITICAL_SPEED_PAPER) <= CRITICAL_SPEED_TOLERANCE
    others = "; ".join(f"the {k} I gives {float(x):.2f} m/s" for k, x in critical_speeds.items() if k != inertia)
    why = (f"The linear flutter speed of the pipe with the {inertia} I is {v:.2f} m/s, "
           f"{(v / CRITICAL_SPEED_PAPER - 1):+.1%} from the paper's {CRITICAL_SPEED_PAPER:g} m/s"
           + (f"; {others}" if others else "") + ".")
    return _claim("vcr", ok, why, critical_speed_m_s=v, paper_m_s=CRITICAL_SPEED_PAPER,
                  tolerance_m_s=CRITICAL_SPEED_TOLERANCE, inertia=inertia,
                  **{f"critical_speed_{k}_m_s": float(x) for k, x in critical_speeds.items()})


# --------------------------------------------------------------------------------------
# Figs 4-5: one cycle
# --------------------------------------------------------------------------------------


def claim_h(cycle: Mapping[str, Any]) -> Claim:
    """Statement (4) (check ``h``), Figs 4–5: the w zero crossing travels over one cycle (range ≥ 0.1 L).

    Parameters
    ----------
    cycle : dict
        :func:`pipeflow.paper.data.one_cycle`.
    """
    lo, hi = cycle["w_crossing_range_x_over_L"]
    tlo, thi = cycle["theta_crossing_range_x_over_L"]
    n_with = crossing_range(cycle["zero_crossings_w"], 1.0)[2]
    travelling = n_with >= 2 and (hi - lo) >= TRAVEL_FRACTION
    why = (f"Over one {1e3 / cycle['frequency']:.1f} ms cycle the zero crossing of w moves between x/L = {lo:.2f} "
           f"and {hi:.2f} ({hi - lo:.2f} L, against the {TRAVEL_FRACTION:g} L asked), and that of θ between "
           f"{tlo:.2f} and {thi:.2f}; {n_with} of the {len(cycle['t'])} instants have a crossing of w.")
    return _claim(
        "h", travelling, why, w_zero_crossing_min_x_over_L=lo, w_zero_crossing_max_x_over_L=hi,
        instants_with_a_w_crossing=n_with, instants=len(cycle["t"]),
        theta_zero_crossing_min_x_over_L=tlo, theta_zero_crossing_max_x_over_L=thi,
        cycle_frequency_hz=cycle["frequency"], criterion=f"range of the w zero crossing >= {TRAVEL_FRACTION:g} L",
    )


# --------------------------------------------------------------------------------------
# Figs 6-9: initial-disturbance response with control
# --------------------------------------------------------------------------------------


def claim_a6(runs: Mapping[Case, Any]) -> Claim:
    """Statement (5) (check ``a6``), Fig 6: at Q*/W = 6 the mid-span actuator gives the smallest RMS tip w.

    Parameters
    ----------
    runs : mapping Case -> result
        :func:`~pipeflow.paper.settings.location_scenario`.
    """
    ok = successes(runs)
    by_location = {c.location: r for c, r in ok.items() if c.q_over_w == FIG6_Q_OVER_W}
    rms_at = {x: rms(by_location[x].tip_displacement) if x in by_location else math.nan for x in FIG6_LOCATIONS}
    finite = {x: v for x, v in rms_at.items() if math.isfinite(v)}
    best = min(finite, key=lambda x: finite[x]) if finite else math.nan
    t_end = max((float(r.t[-1]) for r in ok.values()), default=math.nan)
    why = (f"RMS tip w over the {t_end:.2g} s at Q*/W = {FIG6_Q_OVER_W:g}: " + _list(rms_at, _mm, "x/L")
           + f"; the smallest is at x/L = {best:g}.")
    if len(ok) != len(runs):
        why = f"{len(runs) - len(ok)} of the {len(runs)} runs diverged. " + why
    return _claim("a6", best == MID_SPAN and len(ok) == len(runs), why, best_location=best,
                  **{f"tip_rms_m_at_{x:g}": v for x, v in rms_at.items()}, dt_s=DT, q_over_w=FIG6_Q_OVER_W)


def claim_c(runs: Mapping[Case, Any]) -> Claim:
    """Statement (8) (check ``c``), Fig 8: with Q*/W = 5 and 6, |tip w| < 5 % of its initial value for t ≥ 0.3 s.

    Parameters
    ----------
    runs : mapping Case -> result
        :func:`~pipeflow.paper.settings.weight_scenario`.
    """
    by_q = _by_weight(runs)
    ratios = {}
    for q in DISTURBANCE_WEIGHTS:
        r = by_q.get(q)
        if r is None:
            ratios[q] = math.nan
            continue
        late = r.t >= ELIMINATED_AFTER - 1e-12
        ratios[q] = max_abs(r.tip_displacement[late]) / abs(r.tip_displacement[0])
    ok = all(math.isfinite(v) and v < ELIMINATED_RATIO for v in ratios.values())
    initial = next((abs(float(r.tip_displacement[0])) for r in by_q.values() if r is not None), math.nan)
    why = (f"After {ELIMINATED_AFTER:g} s the largest |tip w| is " + _list(ratios, lambda v: f"{v:.2%}", "Q*/W")
           + f" of the initial {_mm(initial)}, against the {ELIMINATED_RATIO:.0%} taken as \"virtually eliminated\".")
    return _claim("c", ok, why, **{f"max_tip_after_0_3s_over_initial_q{q:g}": v for q, v in ratios.items()},
                  criterion=f"< {ELIMINATED_RATIO:g}", dt_s=DT, location_x_over_L=MID_SPAN, initial_tip_m=INITIAL_TIP)


def claim_d(runs: Mapping[Case, Any], scan: Mapping[Case, Any]) -> Claim:
    """Statement (9) (check ``d``), Fig 9: with Q*/W = 5 and 6 the peak |F| stays below 0.04 N·m; and up to
    which initial tip displacement that holds.

    Parameters
    ----------
    runs : mapping Case -> result
        :func:`~pipeflow.paper.settings.weight_scenario` (initial tip 0.05 m).
    scan : mapping Case -> result
        :func:`~pipeflow.paper.settings.disturbance_scenario`.
    """
    by_q = _by_weight(runs)
    peaks = {q: max_abs(by_q[q].control_input) if q in by_q else math.nan for q in DISTURBANCE_WEIGHTS}
    done = {(c.initial_tip, c.q_over_w): r for c, r in successes(scan).items()}
    holds_up_to = math.nan
    scan_peak = {}
    for d in DISTURBANCES:
        peak_d = [max_abs(done[(d, q)].control_input) if (d, q) in done else math.nan for q in DISTURBANCE_WEIGHTS]
        scan_peak[d] = max(peak_d)
        if all(math.isfinite(p) and p < PEAK_MOMENT_LIMIT for p in peak_d) and (
            math.isnan(holds_up_to) or d > holds_up_to
        ):
            holds_up_to = d
    ok = all(math.isfinite(v) and v < PEAK_MOMENT_LIMIT for v in peaks.values())
    p6 = peaks[max(DISTURBANCE_WEIGHTS)]
    r6 = by_q.get(max(DISTURBANCE_WEIGHTS))
    initial = abs(float(r6.tip_displacement[0])) if r6 is not None else INITIAL_TIP
    linear = PEAK_MOMENT_LIMIT / (p6 / initial) if math.isfinite(p6) and p6 > 0 else math.nan
    why = ("Peak |F| is " + _list(peaks, lambda v: f"{v:.3g} N·m", "Q*/W")
           + f" from the initial tip displacement of {_mm(initial)} (an assumption: the paper gives none), "
           f"against {PEAK_MOMENT_LIMIT:g} N·m; the peak grows in proportion to that disturbance "
           f"({scan_peak[DISTURBANCES[0]]:.3g} N·m at {_mm(DISTURBANCES[0])}, {scan_peak[DISTURBANCES[-1]]:.3g} N·m "
           f"at {_mm(DISTURBANCES[-1])}), so the bound holds only up to an initial tip of {_mm(holds_up_to)}.")
    return _claim(
        "d", ok, why, **{f"peak_moment_Nm_q{q:g}": v for q, v in peaks.items()}, limit_Nm=PEAK_MOMENT_LIMIT,
        holds_up_to_initial_tip_m=holds_up_to, linear_estimate_limit_initial_tip_m=linear,
        scanned_initial_tip_m=list(DISTURBANCES), scan_peak_moment_Nm=[scan_peak[d] for d in DISTURBANCES],
        dt_s=DT, location_x_over_L=MID_SPAN, initial_tip_m=INITIAL_TIP,
    )


def claim_e(runs: Mapping[Case, Any]) -> Claim:
    """Statement (10) (check ``e``), Fig 9: Q*/W = 1 uses less control than 6 at first (max |F|, t ≤ 0.1 s) and more
    later (t > 0.3 s).

    Parameters
    ----------
    runs : mapping Case -> result
        :func:`~pipeflow.paper.settings.weight_scenario`.
    """
    by_q = _by_weight(runs)

    def window(q: float, early: bool) -> float:
        r = by_q.get(q)
        if r is None:
            return math.nan
        keep = r.t <= EARLY_WINDOW + 1e-12 if early else r.t > ELIMINATED_AFTER + 1e-12
        return max_abs(r.control_input[keep])

    e1, e6, l1, l6 = window(1.0, True), window(6.0, True), window(1.0, False), window(6.0, False)
    why = (f"The largest |F| in the first {EARLY_WINDOW:g} s is {e1:.3g} N·m at Q*/W = 1 against {e6:.3g} N·m at "
           f"Q*/W = 6; after {ELIMINATED_AFTER:g} s it is {l1:.3g} N·m against {l6:.3g} N·m.")
    return _claim("e", e1 < e6 and l1 > l6, why, max_F_first_0_1s_q1_Nm=e1, max_F_first_0_1s_q6_Nm=e6,
                  max_F_after_0_3s_q1_Nm=l1, max_F_after_0_3s_q6_Nm=l6, dt_s=DT, location_x_over_L=MID_SPAN)


def claim_limit_cycle(runs: Mapping[Case, Any]) -> Claim:
    """Statement (6) (check ``lc``), Fig 6 text: without control the vibration grows and reaches a steady amplitude.

    Judged on the uncontrolled run of Figs 4–5 (2 s, the same start as Fig 6, whose 0.9 s
    end before the amplitude settles): the half-cycle peaks (:func:`peak_envelope`) over
    the last :data:`LIMIT_CYCLE_LAST` s vary by less than :data:`LIMIT_CYCLE_STEADY` and are
    at least :data:`LIMIT_CYCLE_GROWTH` times the first peak after release.

    Parameters
    ----------
    runs : mapping Case -> result
        :func:`~pipeflow.paper.settings.limit_cycle_scenario`.
    """
    ((case, res),) = runs.items()
    if res is None or not successes(runs):
        return _claim("lc", False, "The uncontrolled run diverged.", amplitude_m=math.nan)
    tp, peak = peak_envelope(res.t, res.tip_displacement)
    t_end = float(res.t[-1])
    last = tp >= t_end - LIMIT_CYCLE_LAST
    last[-1] = False  # the last stretch may be an incomplete half cycle
    first = float(peak[1]) if peak.size > 1 else math.nan
    final = float(np.mean(peak[last])) if last.any() else math.nan
    spread = float((peak[last].max() - peak[last].min()) / final) if last.any() else math.nan
    ok = final >= LIMIT_CYCLE_GROWTH * first and spread < LIMIT_CYCLE_STEADY
    why = (f"Released from {_mm(abs(float(res.tip_displacement[0])))}, the uncontrolled tip swings to {_mm(first)} "
           f"in its first half cycle, then grows to {_mm(final)} ({final / first:.2g} times) and over the last "
           f"{LIMIT_CYCLE_LAST:g} s of the {t_end:g} s run its half-cycle peaks vary by {spread:.2%} "
           f"(steady if below {LIMIT_CYCLE_STEADY:.0%}).")
    return _claim("lc", ok, why, first_peak_m=first, amplitude_m=final, spread_last=spread,
                  last_window_s=LIMIT_CYCLE_LAST, duration_s=t_end, flow_speed_m_s=float(case.flow_speed))


def claim_more_control(runs: Mapping[Case, Any]) -> Claim:
    """Statement (7) (check ``m``), Figs 8–9: a higher Q*/W exerts more control (peak |F|) and suppresses more (RMS tip w).

    Parameters
    ----------
    runs : mapping Case -> result
        :func:`~pipeflow.paper.settings.weight_scenario`.
    """
    by_q = {q: r for q, r in _by_weight(runs).items() if q is not None}
    qs = sorted(by_q)
    early = {q: max_abs(by_q[q].control_input[by_q[q].t <= EARLY_WINDOW + 1e-12]) for q in qs}
    overall = {q: max_abs(by_q[q].control_input) for q in qs}
    tip = {q: rms(by_q[q].tip_displacement) for q in qs}
    more = all(early[a] < early[b] for a, b in zip(qs[:-1], qs[1:], strict=True))
    less = all(tip[a] > tip[b] for a, b in zip(qs[:-1], qs[1:], strict=True))
    complete = len(qs) == sum(1 for c in runs if c.controlled)
    once = all(overall[q] == early[q] for q in qs)  # then the peaks of the whole record are those of 0.1 s
    why = ("As Q*/W goes " + " → ".join(f"{q:g}" for q in qs) + f", the peak |F| of the first {EARLY_WINDOW:g} s "
           "goes " + " → ".join(f"{early[q]:.3g}" for q in qs) + " N·m and the RMS tip w "
           + " → ".join(f"{1e3 * tip[q]:.3g}" for q in qs) + " mm"
           + ("" if more and less else f" ({'the moments' if not more else 'the tip RMS'} not monotonic)")
           + ("; these are also the peaks over the whole record." if once else
              "; over the whole record the peak |F| goes " + " → ".join(f"{overall[q]:.3g}" for q in qs) + " N·m."))
    return _claim("m", more and less and complete, why,
                  **{f"peak_moment_first_0_1s_Nm_q{q:g}": early[q] for q in qs},
                  **({} if once else {f"peak_moment_Nm_q{q:g}": overall[q] for q in qs}),
                  **{f"tip_rms_m_q{q:g}": tip[q] for q in qs}, dt_s=DT, location_x_over_L=MID_SPAN)


# --------------------------------------------------------------------------------------
# Figs 10-13: random base excitation
# --------------------------------------------------------------------------------------


def claim_f(runs: Mapping[Case, Any], spectra: Mapping[Case, Any], peaks: Mapping[Case, float], *,
            flutter_frequency: float, duration: float) -> Claim:
    """Statement (11) (check ``f``), Fig 13: the uncontrolled spectrum peaks near 10 Hz, the fluttering second mode.

    Criterion: the peak lies within one resolution bin of the run's own limit-cycle
    frequency (:func:`limit_cycle_frequency`, last :data:`LIMIT_CYCLE_WINDOW` s) and
    within 0.5 Hz of the linear flutter frequency.

    Parameters
    ----------
    runs : mapping Case -> result
        :func:`~pipeflow.paper.settings.base_scenario`.
    spectra, peaks : mapping Case -> Spectrum, Case -> float
        :func:`pipeflow.paper.data.spectra` of `runs`.
    flutter_frequency : float
        Linear flutter frequency [Hz] (:func:`pipeflow.flutter`).
    duration : float
        Record length [s].
    """
    unc = next((c for c in runs if not c.controlled), None)
    ok_runs = successes(runs)
    f_lc = limit_cycle_frequency(ok_runs.get(unc)) if unc is not None else math.nan
    peak = peaks.get(unc, math.nan) if unc is not None else math.nan
    resolution = spectra[unc].resolution if unc is not None and unc in spectra else math.nan
    ok = abs(peak - f_lc) <= resolution and abs(peak - flutter_frequency) <= FLUTTER_TOLERANCE
    why = (f"The uncontrolled spectrum ({duration:g} s record, {resolution:.2g} Hz bins) peaks at {peak:.2f} Hz: "
           f"{abs(peak - f_lc):.2f} Hz from the run's own limit-cycle frequency {f_lc:.2f} Hz and "
           f"{abs(peak - flutter_frequency):.2f} Hz from the linear flutter frequency {flutter_frequency:.2f} Hz "
           f"of the fluttering second mode (tolerances: one bin and {FLUTTER_TOLERANCE:g} Hz).")
    return _claim("f", ok, why, peak_uncontrolled_hz=peak, limit_cycle_frequency_hz=f_lc, resolution_hz=resolution,
                  linear_flutter_frequency_hz=flutter_frequency,
                  **{f"peak_q{c.q_over_w:g}_hz": v for c, v in peaks.items() if c.controlled},
                  record_s=float(duration),
                  criterion=f"|peak - f_lc| <= resolution and |peak - f_flutter| <= {FLUTTER_TOLERANCE:g} Hz")


def claim_g(runs: Mapping[Case, Any], *, duration: float, cid: str = "g") -> Claim:
    """Statement (12) (check ``g``), Figs 11, 13: control (Q*/W = 1, 2, 6 at x/L = 0.5) lowers the RMS tip response
    under random base excitation.

    Parameters
    ----------
    runs : mapping Case -> result
        :func:`~pipeflow.paper.settings.base_scenario`.
    duration : float
        Record length [s].
    cid : {"g", "g10"}
        ``"g10"`` for the long record of Fig 13.
    """
    by_q = _by_weight(runs)
    ref = rms(by_q[None].tip_displacement) if None in by_q else math.nan
    ctrl = {q: rms(by_q[q].tip_displacement) if q in by_q else math.nan for q in FIG11_WEIGHTS}
    ok = math.isfinite(ref) and all(math.isfinite(v) and v < ref for v in ctrl.values())
    why = (f"Over the {duration:g} s record the RMS tip w relative to the base is {_mm(ref)} uncontrolled and "
           + _list(ctrl, _mm, "Q*/W") + (f", {max(ctrl.values()) / ref:.1%} of it at most." if ok and ref > 0 else "."))
    return _claim(cid, ok, why, record_s=float(duration), tip_rms_uncontrolled_m=ref,
                  **{f"tip_rms_q{q:g}_m": v for q, v in ctrl.items()}, dt_s=DT, location_x_over_L=MID_SPAN,
                  base_std_m_s2=BASE_STD, base_seed=BASE_SEED)
