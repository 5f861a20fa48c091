"""The report of ``pipeflow reproduce``: what it states and how it is written.

:class:`ReportData` holds everything the report states (built by
:func:`pipeflow.paper.reproduce.reproduce` from the runs); :data:`SECTIONS` turns it,
section by section, into a small document model (headings, paragraphs, tables, lists,
images); two renderers write that document: :func:`render_markdown` (``report.md``) and
:func:`render_html` (``report.html``). Nothing here runs a simulation or draws.

The paper's statements are cited by their numbers, ``(1)`` … ``(12)``
(:data:`pipeflow.paper.claims.STATEMENTS`), everywhere in the report.
"""

from __future__ import annotations

import html
import math
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from pipeflow import paper
from pipeflow.analysis import Bifurcation
from pipeflow.model import Pipe
from pipeflow.paper import claims as _claims

__all__ = ["SECTIONS", "Block", "ClosedLoopRow", "ReportData", "Section", "StabilityRow", "Variant",
           "render_html", "render_markdown"]


# --------------------------------------------------------------------------------------
# What the report states
# --------------------------------------------------------------------------------------


class StabilityRow(NamedTuple):
    """Linear stability of the pipe with one choice of area moment of inertia."""

    inertia: str
    second_moment: float  #: I [m⁴]
    critical_speed: float  #: [m/s]
    flutter_frequency: float  #: [Hz]
    bending_frequencies: list[float]  #: the three lowest at v = 0 [Hz]


class Variant(NamedTuple):
    """The claims again with one assumption changed (the report's headline states what changes)."""

    name: str  #: e.g. "initial tip 20 mm" or "thin-wall I"
    claims: dict[str, paper.Claim]  #: claim id -> verdict under the variant


class ClosedLoopRow(NamedTuple):
    """The linearised closed loop (:func:`pipeflow.closed_loop`) of one controlled run of Figs 6–9
    under the paper's scheme: physical modes apart from numerical ones."""

    location: float  #: x/L
    q_over_w: float  #: Q*/W at Δt = 1 ms
    growth_rate: float  #: of the physical modes [1/s] (< 0: decaying)
    stable: bool
    numerical_spectral_radius: float  #: max |μ| of the numerical multipliers per step
    numerical_growth_rate: float  #: ln of it / Δt [1/s]
    numerical_frequency: float  #: frequency of that least-damped numerical multiplier [Hz]
    barely_damped: bool  #: ClosedLoop.numerical_modes_barely_damped


@dataclass(frozen=True)
class ReportData:
    """Everything the report states: numbers, claims, tables and files.

    Attributes
    ----------
    version : str
        pipeflow version.
    pipe : Pipe
        The pipe every figure used.
    figures : list of str
        The figures run, in order.
    fmt : {"png", "pdf", "svg"}
        Figure file format.
    wall_time_s : float
        Wall time of the computation [s].
    n_simulations : int
        Distinct simulations computed (each once, in one sweep).
    stability : list of StabilityRow
        Critical speed and frequencies for both inertias.
    cost_locations, cost_22, cost_18 : ndarray
        The cost table of Figs 2–3: x/L and J (eq. 15) at 22 and 18 m/s (NaN: diverged).
    claims : list of (str, Claim)
        (figure, claim) for every claim checked.
    failures : dict
        Figure (or ``"bifurcation"``) -> error, for what could not be built.
    diverged : dict
        Figure -> [(run, message)] for every failed run of its scenarios.
    flagged : dict
        Figure -> [(run, message)] for every run of its scenarios that took every step
        but whose diagnostics flag its numbers (``status`` 1).
    bifurcation : dict
        Formulation -> :class:`~pipeflow.analysis.Bifurcation` (empty without extras).
    assumptions : list of str
        Where the paper is silent.
    files : dict
        Figure name (and ``"bifurcation"``) -> file name written.
    titles : dict
        Figure name -> one-line caption, every value filled in.
    variants : list of Variant
        The claims with the initial disturbance or the area moment of inertia changed.
    closed_loop : list of ClosedLoopRow
        Closed-loop modes of the controlled runs under the paper's scheme.
    extras : dict
        Whatever further sections (:data:`SECTIONS`) need, by section name.
    """

    version: str
    pipe: Pipe
    figures: list[str]
    fmt: str
    wall_time_s: float
    n_simulations: int
    stability: list[StabilityRow]
    cost_locations: np.ndarray
    cost_22: np.ndarray
    cost_18: np.ndarray
    claims: list[tuple[str, paper.Claim]]
    failures: dict[str, str] = field(default_factory=dict)
    diverged: dict[str, list[tuple[str, str]]] = field(default_factory=dict)
    flagged: dict[str, list[tuple[str, str]]] = field(default_factory=dict)
    bifurcation: dict[str, Bifurcation] = field(default_factory=dict)
    assumptions: list[str] = field(default_factory=list)
    files: dict[str, str] = field(default_factory=dict)
    titles: dict[str, str] = field(default_factory=dict)
    variants: list[Variant] = field(default_factory=list)
    closed_loop: list[ClosedLoopRow] = field(default_factory=list)
    extras: dict[str, Any] = field(default_factory=dict)

    @property
    def not_run(self) -> list[str]:
        """Figures of :data:`pipeflow.paper.FIGURES` not run (their claims unchecked)."""
        return [n for n in paper.FIGURES if n not in self.figures]

    @property
    def n_reproduced(self) -> int:
        """Number of claims reproduced."""
        return sum(c.reproduced for _, c in self.claims)

    @property
    def ordered_claims(self) -> list[tuple[str, paper.Claim]]:
        """(figure, claim) in the order of the paper's statements (:data:`pipeflow.paper.claims.STATEMENTS`)."""
        def key(item: tuple[str, paper.Claim]) -> tuple[int, int]:
            st = item[1].statement
            return st.number, st.ids.index(item[1].id)

        return sorted(self.claims, key=key)

    @property
    def statements(self) -> list[tuple[_claims.Statement, list[tuple[str, paper.Claim]]]]:
        """Every statement of §4 with its checks in this run (empty: its figure was not run)."""
        by_id = {c.id: (name, c) for name, c in self.claims}
        return [(st, [by_id[i] for i in st.ids if i in by_id]) for st in _claims.STATEMENTS]

    @property
    def checked_statements(self) -> list[tuple[_claims.Statement, list[tuple[str, paper.Claim]]]]:
        """The statements with at least one check in this run."""
        return [(st, checks) for st, checks in self.statements if checks]

    @property
    def n_statements_reproduced(self) -> int:
        """Statements of §4 whose every check is reproduced."""
        return sum(all(c.reproduced for _, c in checks) for _, checks in self.checked_statements)


# --------------------------------------------------------------------------------------
# A small document model shared by the two renderers
# --------------------------------------------------------------------------------------


class _Bold(str):
    """Inline text set in bold."""


_Spans = tuple[str, ...]  # of str / _Bold


@dataclass(frozen=True)
class _Heading:
    level: int
    text: str


@dataclass(frozen=True)
class _Para:
    spans: _Spans


@dataclass(frozen=True)
class _Table:
    header: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]


@dataclass(frozen=True)
class _Bullets:
    items: tuple[tuple[_Spans, tuple[_Spans, ...]], ...]  # (item, sub-items)


@dataclass(frozen=True)
class _Image:
    name: str
    src: str


@dataclass(frozen=True)
class _Links:
    items: tuple[tuple[str, str, str], ...]  # (name, src, title): embedded documents (PDF)


#: A block of the report's document model.
Block = _Heading | _Para | _Table | _Bullets | _Image | _Links


def _fmt(v: Any) -> str:
    if isinstance(v, bool):
        return str(v)
    if isinstance(v, (float, np.floating)):
        return "NaN" if math.isnan(v) else f"{v:.4g}"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    return str(v)


def _cost_cell(c: float) -> str:
    return _fmt(c) if math.isfinite(c) else "diverged"


def _label(c: paper.Claim) -> str:
    """``(N)``: the number of the paper's statement the claim checks."""
    return f"({c.statement.number})"


def _verdict(c: paper.Claim) -> str:
    return "reproduced" if c.reproduced else "NOT reproduced"


def _flipped(data: ReportData, variant: Variant) -> list[tuple[paper.Claim, paper.Claim]]:
    """(claim of this run, claim under `variant`) for every verdict the variant changes, in the paper's order."""
    main = {c.id: c for _, c in data.ordered_claims}
    return [(m, variant.claims[i]) for i, m in main.items()
            if i in variant.claims and variant.claims[i].reproduced != m.reproduced]


def _changes(data: ReportData, variant: Variant) -> str:
    """What changes under `variant`, in a few words (the reasons are in the sensitivity section)."""
    flipped = _flipped(data, variant)
    if not flipped:
        return f"with {variant.name} no verdict changes"
    groups: dict[str, list[str]] = {}
    for m, v in flipped:
        groups.setdefault(_verdict(v), []).append(_label(m))
    return f"with {variant.name} " + " and ".join(f"{', '.join(ls)} become{'s' if len(ls) == 1 else ''} {verdict}"
                                                  for verdict, ls in groups.items())


def _headline(data: ReportData) -> list[Block]:
    pipe = data.pipe
    checked = data.checked_statements
    scan = next((c for _, c in data.claims if c.id == "d"), None)
    out: list[Block] = [
        _Heading(1, "Lin & Tsai (1997), §4 — reproduced with pipeflow"),
        _Para((_Bold(f"{data.n_statements_reproduced} of {len(checked)} statements of §4 reproduced"),
               f" ({data.n_reproduced} of {len(data.claims)} checks), with the ", _Bold(pipe.inertia),
               f" area moment of inertia and an initial tip displacement of {paper.INITIAL_TIP * 1e3:g} mm.")),
    ]
    sens = [f"the paper gives no initial disturbance: the {paper.INITIAL_TIP * 1e3:g} mm static tip displacement "
            "is an assumption, chosen to reproduce the claims"]
    if scan is not None:
        sens.append(f"the peak moment of {_label(scan)} stays below {paper.PEAK_MOMENT_LIMIT:g} N·m only up to an "
                    f"initial tip of {scan.numbers['holds_up_to_initial_tip_m'] * 1e3:.3g} mm")
    sens += [_changes(data, v) for v in data.variants]
    out.append(_Para(("Sensitivity (details in the section of that name): " + "; ".join(sens) + ".",)))
    shown = [n for n in data.figures if n in data.files]
    extra = [n for n in data.files if n not in shown]  # the "beyond the paper" figures (bifurcation, …)
    regenerated = ", ".join(data.files[n] for n in [*shown, *extra])
    para = (f"Figures regenerated in this run: {regenerated or 'none'}."
            + (f" Figures not run (not regenerated and their claims not checked; files of these names in this "
               f"folder, if any, are from an earlier run): {', '.join(data.not_run)}." if data.not_run else ""))
    out.append(_Para((para, f" pipeflow {data.version}; wall time {data.wall_time_s:.1f} s "
                      f"({data.n_simulations} distinct simulations, each computed once).")))
    return out


def _pipe_section(data: ReportData) -> list[Block]:
    pipe = data.pipe
    return [
        _Heading(2, "Pipe data (paper §4)"),
        _Table(("quantity", "value"), (
            ("Young's modulus E", f"{pipe.youngs_modulus:.5g} Pa"),
            ("length L", f"{pipe.length:.5g} m"),
            ("outer diameter D", f"{pipe.outer_diameter:.5g} m"),
            ("wall thickness", f"{pipe.wall_thickness:.5g} m"),
            ("pipe density", f"{pipe.pipe_density:.5g} kg/m³"),
            ("fluid density", f"{pipe.fluid_density:.5g} kg/m³"),
            ("elements", f"{pipe.n_elements}"),
            (f"I ({pipe.inertia})", f"{pipe.second_moment:.5g} m⁴"),
            ("μp, μf", f"{pipe.pipe_mass_per_length:.5g}, {pipe.fluid_mass_per_length:.5g} kg/m"),
            ("mass ratio β", f"{pipe.mass_ratio:.4f}"),
        )),
    ]


def _stability_section(data: ReportData) -> list[Block]:
    return [
        _Heading(2, "Critical flow speed (linear stability)"),
        _Para((f"The paper gives {_claims.CRITICAL_SPEED_PAPER:g} m/s.",)),
        _Table(("I", "I [m⁴]", "critical speed [m/s]", "flutter frequency [Hz]", "v = 0 bending frequencies [Hz]"),
               tuple((r.inertia, f"{r.second_moment:.5g}", f"{r.critical_speed:.3f}", f"{r.flutter_frequency:.3f}",
                      ", ".join(f"{b:.3f}" for b in r.bending_frequencies)) for r in data.stability)),
    ]


def _cost_section(data: ReportData) -> list[Block]:
    dt_ms = paper.DT * 1e3
    out: list[Block] = [
        _Heading(2, f"Control cost versus actuator location (Figs 2–3; Q*/W = {paper.COST_Q_OVER_W:g}, "
                    f"Δt = {dt_ms:g} ms, {paper.DURATION:g} s)"),
        _Table(("x/L", f"cost at {paper.FLOW_SPEED:g} m/s", f"cost at {paper.FLOW_SPEED_STABLE:g} m/s"),
               tuple((f"{x:.1f}", _cost_cell(a), _cost_cell(b))
                     for x, a, b in zip(data.cost_locations, data.cost_22, data.cost_18, strict=True))),
    ]
    loc, c22, c18 = data.cost_locations, data.cost_22, data.cost_18
    if np.isfinite(c18).any() and np.isfinite(c22).any():
        out.append(_Para((f"Cheapest location: x/L = {loc[np.nanargmin(c22)]:.1f} at {paper.FLOW_SPEED:g} m/s, "
                          f"x/L = {loc[np.nanargmin(c18)]:.1f} at {paper.FLOW_SPEED_STABLE:g} m/s (the paper's "
                          f"statement is made for {paper.FLOW_SPEED:g} m/s only).",)))
    return out


def _claims_section(data: ReportData) -> list[Block]:
    out: list[Block] = [
        _Heading(2, f"Statements of §4, in the paper's order ({data.n_statements_reproduced} of "
                    f"{len(data.checked_statements)} reproduced)"),
        _Para(("Each statement is numbered by its place in §4 and quoted from the paper; beneath it, each check: "
               "its verdict, the sentence that explains it with its numbers, the criterion tested and the "
               "figure it belongs to. The table after the list gives every quantity each check compared.",)),
    ]
    items: list[tuple[_Spans, tuple[_Spans, ...]]] = []
    for st, checks in data.statements:
        head: _Spans = (_Bold(f"({st.number})"), f" {st.figures}: “{st.quote}”")
        if not checks:
            items.append((head, (("not checked: its figure was not run.",),)))
            continue
        subs: list[_Spans] = []
        for name, c in checks:
            subs.append((_Bold(_verdict(c)), f" [{name}]: {c.why} Criterion: {c.text}"))
        items.append((head, tuple(subs)))
    out.append(_Bullets(tuple(items)))
    rows = tuple((_label(c), name, *_quantity(k, v), k) for name, c in data.ordered_claims
                 for k, v in c.numbers.items() if k not in _SETTINGS)
    if rows:
        out += [_Para(("The quantities behind the verdicts, in SI units (the settings of each check are in its "
                       "criterion; the key names the quantity in the check's numbers, pipeflow.paper.Claim.numbers):",)),
                _Table(("statement", "figure", "quantity", "value", "key"), rows)]
    return out


#: Numbers of a check that repeat its settings (quoted in its criterion and the assumptions).
_SETTINGS = frozenset(("dt_s", "q_over_w", "location_x_over_L", "duration_s", "record_s", "flow_speed_m_s",
                       "initial_tip_m", "base_std_m_s2", "base_seed", "criterion", "paper_m_s", "tolerance_m_s",
                       "limit_Nm", "inertia", "last_window_s", "instants"))
#: Unit suffixes of the numbers' keys -> the unit as written.
_UNITS = {"m_s2": "m/s²", "m_s": "m/s", "Nm": "N·m", "hz": "Hz", "m": "m", "s": "s"}
_KEY = re.compile(r"^(?P<base>.*?)(?:_(?P<unit>m_s2|m_s|Nm|hz|m|s))?(?P<tail>_at_[0-9.]+)?$")


def _quantity(key: str, value: Any) -> tuple[str, str]:
    """(quantity in words, value with its unit) of one of a check's numbers, from its key
    (``peak_moment_first_0_1s_Nm_q5`` -> ``peak moment first 0.1 s, Q*/W = 5``, ``0.027 N·m``)."""
    weight = re.search(r"_q([0-9.]+)(?=_|$)", key)
    if weight:
        key = key[:weight.start()] + key[weight.end():]
    m = _KEY.match(key)
    base, unit, tail = (m.group("base"), m.group("unit"), m.group("tail")) if m else (key, None, None)
    words = re.sub(r"(\d)_(\d)", r"\1.\2", base).replace("x_over_L", "x/L").replace("_", " ")
    words = re.sub(r"(\d)s\b", r"\1 s", words)
    if tail:
        words += f" at x/L = {tail[len('_at_'):]}"
    if weight:
        words += f", Q*/W = {weight.group(1)}"
    return words, _fmt(value) + (f" {_UNITS[unit]}" if unit else "")


def _sensitivity_section(data: ReportData) -> list[Block]:
    if not data.variants:
        return []
    items: list[tuple[_Spans, tuple[_Spans, ...]]] = []
    for variant in data.variants:
        flipped = _flipped(data, variant)
        n = sum(v.reproduced for v in variant.claims.values())
        head: _Spans = (_Bold(f"With {variant.name}"), f": {n} of {len(variant.claims)} checks hold"
                        + ("; no verdict changes." if not flipped else "; changed:"))
        items.append((head, tuple((f"{_label(m)} ", _Bold(_verdict(v)), f": {v.why}") for m, v in flipped)))
    return [_Heading(2, "Sensitivity to the initial disturbance and the area moment of inertia"),
            _Para(("The same checks, rerun with one assumption changed; each changed verdict with its reason.",)),
            _Bullets(tuple(items))]


def _closed_loop_section(data: ReportData) -> list[Block]:
    rows = data.closed_loop
    if not rows:
        return []
    barely = [r for r in rows if r.barely_damped]
    worst = max(rows, key=lambda r: r.numerical_spectral_radius)
    physical = [r.growth_rate for r in rows if r.stable]
    out: list[Block] = [
        _Heading(2, "Closed-loop modes under the paper's scheme (linearised about the straight pipe)"),
        _Table(("x/L", f"Q*/W (Δt = {paper.DT * 1e3:g} ms)", "physical growth rate [1/s]", "stable",
                "numerical max |μ| per step", "numerical growth rate [1/s]", "at [Hz]", "barely damped"),
               tuple((f"{r.location:g}", f"{r.q_over_w:g}", f"{r.growth_rate:.4g}", "yes" if r.stable else "no",
                      f"{r.numerical_spectral_radius:.6f}", f"{r.numerical_growth_rate:.3g}",
                      f"{r.numerical_frequency:.0f}", "yes" if r.barely_damped else "no") for r in rows)),
    ]
    if barely:
        out.append(_Para((
            f"Under the paper's scheme the numerical closed-loop modes are barely damped in {len(barely)} of the "
            f"{len(rows)} controlled cases: their multipliers reach |μ| = {worst.numerical_spectral_radius:.5f} per "
            f"{paper.DT * 1e3:g} ms step (a decay of only {-worst.numerical_growth_rate:.2g} /s, near "
            f"{worst.numerical_frequency:.0f} Hz, close to the {0.5 / paper.DT:.0f} Hz Nyquist frequency), while the "
            f"physical modes of the stable cases decay at {-max(physical):.3g} to {-min(physical):.3g} /s; "
            "they show as a high-frequency, sign-flipping control moment once the vibration has decayed, and as "
            "the noise floor of the half-cycle peaks in the lower panels of Figs 6 and 8. "
            "The growth rates and stability above are those of the physical modes.",)))
    else:
        out.append(_Para(("No numerical closed-loop mode is barely damped (every |μ| ≤ 0.999 per step).",)))
    return out


def _failures_section(data: ReportData) -> list[Block]:
    out: list[Block] = []
    if data.failures:
        out += [_Heading(2, "Failed figures"),
                _Bullets(tuple(((f"{k}: {v}",), ()) for k, v in data.failures.items()))]
    out.append(_Heading(2, "Diverged cases"))
    if data.diverged:
        out.append(_Bullets(tuple(((f"{name}: {run}: {msg}",), ()) for name, rows in data.diverged.items()
                                  for run, msg in rows)))
    else:
        out.append(_Para(("No run diverged.",)))
    out.append(_Heading(2, "Runs the diagnostics flag"))
    if data.flagged:
        n = sum(len(rows) for rows in data.flagged.values())
        out.append(_Para((
            f"{n} runs took every step, but their diagnostics say their numbers carry a time-integration error "
            "(status 1). The paper's scheme (average-acceleration Newmark with the frames and fictitious loads "
            "of the step before, one solve per step) is first order in Δt: above the critical speed its "
            "energy imbalance at Δt = 1 ms is about 1 % of the work that flows, and the limit cycle at 22 m/s "
            "is about 10 % above its Δt → 0 value (92.4 mm at 1 ms, 85.3 at 0.25 ms, 84.3 at 0.125 ms over "
            "0.45–0.9 s; docs/numerics.md). The figures reproduce the paper's method with that error; the "
            "accurate scheme (the package's default) has none of it.",)))
        out.append(_Bullets(tuple(((f"{name}: {run}: {msg}",), ()) for name, rows in data.flagged.items()
                                  for run, msg in rows)))
    else:
        out.append(_Para(("No run's diagnostics flag its numbers.",)))
    return out


def _assumptions_section(data: ReportData) -> list[Block]:
    return [_Heading(2, "Assumptions where the paper is silent"),
            _Bullets(tuple(((a,), ()) for a in data.assumptions))]


def _figures_section(data: ReportData) -> list[Block]:
    out: list[Block] = [_Heading(2, "Figures")]
    shown = [n for n in [*data.figures, *(n for n in data.files if n not in data.figures)] if n in data.files]
    if data.fmt == "pdf":
        if shown:
            out.append(_Links(tuple((n, data.files[n], data.titles[n]) for n in shown)))
    else:
        for n in shown:
            out += [_Heading(3, n), _Para((data.titles[n],)), _Image(n, data.files[n])]
    return out


class Section(NamedTuple):
    """One section of the report: a name and a function ReportData -> blocks."""

    name: str
    render: Callable[[ReportData], list[Block]]


#: The report, section by section, in order. A new section is a function
#: ``(ReportData) -> list of blocks`` (headings, paragraphs, tables, bullets, images) inserted
#: here; what it needs beyond the paper's runs goes in ``ReportData.extras[name]``. The
#: "beyond the paper" sections go before "assumptions".
SECTIONS: list[Section] = [
    Section("headline", _headline),
    Section("pipe", _pipe_section),
    Section("stability", _stability_section),
    Section("cost", _cost_section),
    Section("claims", _claims_section),
    Section("sensitivity", _sensitivity_section),
    Section("closed_loop", _closed_loop_section),
    Section("failures", _failures_section),
    Section("bifurcation", lambda data: _bifurcation_blocks(data)),
    Section("controllers", lambda data: _controllers_blocks(data)),
    Section("gravity", lambda data: _gravity_blocks(data)),
    Section("assumptions", _assumptions_section),
    Section("figures", _figures_section),
]


def _document(data: ReportData) -> list[Block]:
    """The report as blocks (headings, paragraphs, tables, lists, images), section by section."""
    return [block for section in SECTIONS for block in section.render(data)]


def _controllers_blocks(data: ReportData) -> list[Block]:
    from pipeflow.paper import controllers as ctl

    comp = data.extras.get("controllers")
    if comp is None:
        return []

    def num(x: float, fmt: str) -> str:
        return "—" if not math.isfinite(x) else format(x, fmt)

    rows = tuple((f"{r.flow_speed:g}", r.controller, ", ".join(f"{x:g}" for x in r.actuators), num(r.cost, ".3f"),
                  num(r.peak_moment, ".5f"), num(r.settling_time, ".3f"), num(1e3 * r.tip_rms, ".4f"))
                 for r in comp.rows)
    notes = [((f"{v:g} m/s: {n} (R = {comp.lqr_r[v]:.3g}).",), ()) for v, n in comp.notes.items()]
    out: list[Block] = [
        _Heading(2, "Beyond the paper: the paper's law, LQR and two actuators"),
        _Para((f"The paper's law (21) at x/L = {paper.MID_SPAN:g} with Q*/W = {ctl.CONTROLLER_Q_OVER_W:g}; a discrete "
               f"LQR on the integrator's map of the exported plant (Q = I on the displacements) at the same actuator "
               f"with R set so that its peak moment equals the paper law's; and law (21) at the pair of nodes with the "
               f"least cost (15), every pair run. The accurate default numerics, Δt = {paper.DT * 1e3:g} ms, "
               f"{paper.DURATION:g} s from the {paper.INITIAL_TIP:g} m disturbance; the cost (15) with the same weights "
               f"for all; settling: |tip w| within 2 % of the disturbance (— : not within the run); tip RMS under the "
               f"paper's random base excitation (std {paper.BASE_STD:g} m/s², seed {paper.BASE_SEED}) over "
               f"{ctl.RMS_DURATION:g} s from rest.",)),
        _Table(("v [m/s]", "controller", "x/L", "cost (15)", "peak |F| [N·m]", "settling [s]", "tip RMS [mm]"), rows),
    ]
    if notes:
        out.append(_Bullets(tuple(notes)))
    if "controllers" in data.files:
        out.append(_Image("controllers", data.files["controllers"]))
    return out


#: β at which the gravity section tabulates u_cr.
_GRAVITY_TABLE_BETAS = (0.1, 0.3, 0.5, 0.7, 0.9)


def _gravity_blocks(data: ReportData) -> list[Block]:
    g = data.extras.get("gravity")
    if not g:
        return []
    smap = g["map"]
    idx = [int(np.argmin(np.abs(smap.betas - b))) for b in _GRAVITY_TABLE_BETAS]
    rows = tuple((f"{gm:g}", *[("none below " + f"{smap.u_max:g}") if np.isnan(u) else f"{u:.3f}"
                               for u in smap.first_loss(gm)[idx]]) for gm in smap.gammas)
    regained = [u for bs in smap.boundaries.get(-10.0, []) for u, k in bs[:1] if k == "regained"]
    pipe = g["pipe"]
    out: list[Block] = [
        _Heading(2, "Beyond the paper: gravity, a hanging and a standing pipe"),
        _Para((f"The weight (μp + μf) g along a vertical pipe adds −[T(x) w′]′ with the axial force "
               f"T(x) = ±(μp + μf) g (L − x) to the linear model; γ = (μp + μf) g L³/EI > 0 hanging, < 0 "
               f"standing. The β–u stability map below (Pipe.dimensionless, {smap.n_elements} elements, every "
               f"change of stability for u ≤ {smap.u_max:g}) shows the hanging pipe stabilised and the "
               f"standing one destabilised, as in Païdoussis (1998), Fig. 3.45. A standing pipe buckles under "
               f"its own weight beyond γ = −7.837 (Greenhill)"
               + (f"; at γ = −10 it is buckled at rest, the flow restabilises it at u = {min(regained):.3f} "
                  f"and flutter sets in at the speed in the table." if regained else "."),)),
        _Table(("γ", *[f"u_cr at β = {b:g}" for b in _GRAVITY_TABLE_BETAS]), rows),
    ]
    if "gravity_map" in data.files:
        out.append(_Image("stability map", data.files["gravity_map"]))
    out.append(_Para((f"The paper's pipe hanging (γ = {pipe.gamma:.3f}) has v_cr = {g['v_cr']:.2f} m/s (horizontal: "
                      f"{data.stability[0].critical_speed:.2f} m/s). At v = {g['v']:.2f} m/s, "
                      f"{paper.DURATION:g} s from the static start (which carries the weight), the largest tip w "
                      f"over the last third of the run is {g['last']['uncontrolled']:.4f} m uncontrolled and "
                      f"{g['last']['controlled']:.2e} m under the control of eq. (21) at x/L = "
                      f"{g['location']:g}, Q*/W = {g['q_over_w']:g} (the accurate default numerics, the paper's nodal weights; peak moment "
                      f"{g['peak_moment']:.3g} N·m).",)))
    return out


def _bifurcation_blocks(data: ReportData) -> list[Block]:
    bif = data.bifurcation
    if not bif:
        return []
    first = next(iter(bif.values()))
    rows = tuple((f"{v:g}", *[s for b in bif.values() for s in (f"{b.amplitude[i]:.4f}", f"{b.frequency[i]:.2f}")])
                 for i, v in enumerate(first.flow_speed))
    lines: list[tuple[_Spans, tuple[_Spans, ...]]] = []
    for f, b in bif.items():
        hopf = b.r_squared > 0.99 and abs(b.onset - b.critical_speed) < 0.2
        verdict = "close to linear, a supercritical Hopf bifurcation" if hopf else "not linear"
        lines.append(((f"{f}: amplitude² = {b.slope:.4g}·(v − v_cr) + {b.intercept:.3g} m² "
                       f"(R² = {b.r_squared:.4f}), zero at {b.onset:.3f} m/s: {verdict}.",), ()))
    out: list[Block] = [
        _Heading(2, "Beyond the paper: the post-critical bifurcation"),
        _Para((f"Uncontrolled limit cycles ({paper.BIFURCATION_DURATION:g} s runs, Δt = {paper.DT * 1e3:g} ms, "
               f"{paper.BIFURCATION_ITERATIONS} corrector passes per step, amplitude = max |tip w| over the last "
               f"second), for both formulations of the fluid terms under large rotation. Linear critical speed "
               f"v_cr = {first.critical_speed:.3f} m/s.",)),
        _Table(("v [m/s]", *[s for f in bif for s in (f"{f}: amplitude [m]", f"{f}: frequency [Hz]")]), rows),
        _Bullets(tuple(lines)),
    ]
    if "bifurcation" in data.files:
        out.append(_Image("bifurcation", data.files["bifurcation"]))
    return out


# --------------------------------------------------------------------------------------
# Renderers
# --------------------------------------------------------------------------------------


def _md_spans(spans: _Spans) -> str:
    return "".join(f"**{s}**" if isinstance(s, _Bold) else s for s in spans)


def _md_row(cells: Sequence[str]) -> str:
    return "| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |"


def _md_block(block: Any) -> str:
    if isinstance(block, _Heading):
        return "#" * block.level + " " + block.text
    if isinstance(block, _Para):
        return _md_spans(block.spans)
    if isinstance(block, _Table):
        return "\n".join([_md_row(block.header), "|" + "---|" * len(block.header),
                          *[_md_row(r) for r in block.rows]])
    if isinstance(block, _Bullets):
        lines = []
        for item, subs in block.items:
            lines.append("- " + _md_spans(item))
            lines += ["  - " + _md_spans(s) for s in subs]
        return "\n".join(lines)
    if isinstance(block, _Image):
        return f"![{block.name}]({block.src})"
    if isinstance(block, _Links):
        return "\n".join(f"- [{name}]({src}): {title}" for name, src, title in block.items)
    raise TypeError(f"unknown report block {block!r}")


def render_markdown(data: ReportData) -> str:
    """``report.md``: the report as Markdown (GitHub tables, images by relative path)."""
    return "\n\n".join(_md_block(b) for b in _document(data)) + "\n"


def _html_spans(spans: _Spans) -> str:
    return "".join(f"<b>{html.escape(s)}</b>" if isinstance(s, _Bold) else html.escape(s) for s in spans)


def _html_block(block: Any) -> str:
    if isinstance(block, _Heading):
        return f"<h{block.level}>{html.escape(block.text)}</h{block.level}>"
    if isinstance(block, _Para):
        return f"<p>{_html_spans(block.spans)}</p>"
    if isinstance(block, _Table):
        head = "<tr>" + "".join(f"<th>{html.escape(c)}</th>" for c in block.header) + "</tr>"
        rows = ["<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>" for r in block.rows]
        return "\n".join(["<table>", head, *rows, "</table>"])
    if isinstance(block, _Bullets):
        lines = ["<ul>"]
        for item, subs in block.items:
            lines.append(f'<li style="margin-left:0em">{_html_spans(item)}</li>')
            lines += [f'<li style="margin-left:2em">{_html_spans(s)}</li>' for s in subs]
        return "\n".join([*lines, "</ul>"])
    if isinstance(block, _Image):
        return (f'<p><img src="{html.escape(block.src)}" alt="{html.escape(block.name)}" '
                f'style="max-width:100%"></p>')
    if isinstance(block, _Links):
        return "\n".join(f'<p><a href="{html.escape(src)}">{html.escape(name)}</a><br>'
                         f'<embed src="{html.escape(src)}" type="application/pdf" width="640" height="460"></p>'
                         for name, src, _ in block.items)
    raise TypeError(f"unknown report block {block!r}")


def render_html(data: ReportData) -> str:
    """``report.html``: the same report as a standalone HTML page."""
    style = ("body{font-family:sans-serif;max-width:60em;margin:auto}table{border-collapse:collapse}"
             "td,th{border:1px solid #999;padding:2px 6px}")
    body = "\n".join(_html_block(b) for b in _document(data))
    return ("<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>pipeflow: Lin &amp; Tsai (1997) reproduced"
            f"</title><style>{style}</style></head><body>\n" + body + "\n</body></html>\n")


