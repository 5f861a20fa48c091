"""``pipeflow reproduce``: regenerate the figures of Lin & Tsai (1997) §4 and report on its claims.

:func:`reproduce` computes every run the selected figures need in one
parallel sweep (:func:`pipeflow.paper.run_scenarios`), builds and saves each
figure from those shared runs, and gathers everything the report states in
one :class:`ReportData`. Two renderers write it: :func:`render_markdown`
(``report.md``) and :func:`render_html` (``report.html``). Every file is
made in a hidden staging folder and moved into place (atomic renames, the
report last) only when all are complete, so an interrupted run never leaves
a half-written file, a temporary file, or new figures beside an old report.
"""

from __future__ import annotations

import html
import math
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, NamedTuple

import numpy as np

import pipeflow._core as _core
from pipeflow import paper
from pipeflow._progress import progress as _progress
from pipeflow.analysis import Bifurcation, bifurcation_diagram
from pipeflow.errors import InvalidParameterError
from pipeflow.linear import closed_loop, flutter, modes
from pipeflow.model import Control, Pipe
from pipeflow.paper import claims as _claims
from pipeflow.paper.data import cost_curve
from pipeflow.paper.data import failures as _failures
from pipeflow.paper.registry import CAPTIONS, SPECTRUM_NPERSEG, bifurcation_figure, figure_data
from pipeflow.paper.runs import RunSet, run_scenario_sets

__all__ = ["FORMATS", "SECTIONS", "ClosedLoopRow", "ReportData", "Section", "StabilityRow", "Variant",
           "render_html", "render_markdown", "reproduce", "run_sets", "select_figures"]

#: Flow speeds [m/s] of the bifurcation diagram (beyond the paper), all above v_cr.
BIFURCATION_SPEEDS = paper.BIFURCATION_SPEEDS
#: Its run length [s] and corrector passes (converged steps: amplitudes independent of Δt).
BIFURCATION_DURATION = paper.BIFURCATION_DURATION
BIFURCATION_ITERATIONS = paper.BIFURCATION_ITERATIONS

#: Figure file formats accepted by :func:`reproduce`.
FORMATS = ("png", "pdf", "svg")
_INERTIAS = _core.INERTIAS
#: The scenarios of the cost table (Figs 2–3), run whichever figures are selected.
_TABLE_SCENARIOS = ("cost_22", "cost_18")
#: Initial tip displacements [m] of the sensitivity runs (the paper gives none; the figures use
#: :data:`pipeflow.paper.INITIAL_TIP`): the smallest and largest of claim (d)'s scan.
SENSITIVITY_TIPS = (paper.DISTURBANCES[0], paper.DISTURBANCES[-1])
#: Figures whose runs start from the initial disturbance (Figs 10–13 start at rest).
_DISTURBED = ("fig2", "fig3", "fig4", "fig5", "fig6", "fig7", "fig8", "fig9")


def select_figures(only: Any = None) -> list[str]:
    """The figure names to run: all of :data:`pipeflow.paper.FIGURES`, or those in `only`.

    `only` is None, a comma-separated string (``"fig2,fig6"``) or a sequence
    of names. Raises ``ValueError`` naming an unknown figure.
    """
    if only is None:
        return list(paper.FIGURES)
    names = [s.strip() for s in only.split(",")] if isinstance(only, str) else [str(s).strip() for s in only]
    names = [n for n in names if n]
    if not names:
        raise ValueError("`only` is empty: expected figure names such as fig2,fig6")
    unknown = [n for n in names if n not in paper.FIGURES]
    if unknown:
        raise ValueError(f"`only`: unknown figure {', '.join(unknown)}; expected names among {', '.join(paper.FIGURES)}")
    return list(dict.fromkeys(names))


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


def _stability_rows() -> list[StabilityRow]:
    rows = []
    for inertia in _INERTIAS:
        pipe = Pipe.lin_tsai_1997(inertia=inertia)
        fl = flutter(pipe)
        bending = np.sort(modes(pipe, 0.0).bending.frequency)[:3]
        rows.append(StabilityRow(inertia, pipe.second_moment, fl.flow_speed, fl.frequency,
                                 [float(f) for f in bending]))
    return rows


def _assumptions() -> list[str]:
    return [
        f"Initial disturbance (Figs 2–9): the non-linear static shape at v = 0 under a transverse tip force giving "
        f"tip w = {paper.INITIAL_TIP:g} m, released at rest (the paper gives no disturbance).",
        f"Base excitation (Figs 10–13): white Gaussian acceleration, standard deviation {paper.BASE_STD:g} m/s², "
        f"seed {paper.BASE_SEED} (numpy default_rng), one sample per step; the pipe starts straight and at rest "
        f"(the paper gives no level). Figs 10–12 use the paper's {paper.DURATION:g} s; the spectra of Fig 13 use a "
        f"{paper.SPECTRUM_DURATION:g} s record (Welch, {SPECTRUM_NPERSEG}-sample Hann segments overlapping by half, "
        f"an FFT of the segment's own length: no zero padding).",
        "Cost scale: J of eq. (15) carries the units of Q* and W; the paper gives only Q*/W, so W = 1 "
        "(Q* = Q*/W). Absolute costs are therefore not comparable to the paper's axis, only their variation.",
        f"Fluid terms under large rotation: the \"{paper.FORMULATION}\" formulation ((A6) with its boundary terms, "
        "fictitious load (A7) lagged), one solve per step.",
        f"Δt with Q*/W: the controlled response depends on Δt at a fixed Q*/W (the law (21) contains K̂⁻¹); every "
        f"Q*/W here is at Δt = {paper.DT * 1e3:g} ms, as in the paper.",
        f"Figs 4–5: ten instants of the last full cycle of a {paper.LIMIT_CYCLE_DURATION:g} s uncontrolled run at "
        f"{paper.FLOW_SPEED:g} m/s; the direction is the sign of the tip velocity.",
        "Fig 8 adds Q*/W = 6 (discussed in the text) to the caption's 1, 2, 4, 5.",
        f"Statement (6) (the limit cycle of the uncontrolled pipe of Fig 6) is judged on the "
        f"{paper.LIMIT_CYCLE_DURATION:g} s uncontrolled run of Figs 4–5, from the same start: Fig 6's "
        f"{paper.DURATION:g} s end before the amplitude settles.",
        f"Sensitivity runs: the claims are recomputed with the other area moment of inertia and, for the figures "
        f"that start from the disturbance, from initial tips of "
        f"{' and '.join(f'{t * 1e3:g} mm' for t in SENSITIVITY_TIPS)}; the headline says which verdicts change.",
    ]


def _describe(case: paper.Case) -> str:
    parts = [f"v = {case.flow_speed:g} m/s"]
    if case.controlled:
        parts.append(f"x/L = {case.location:g}, Q*/W = {case.q_over_w:g} (Δt = {paper.DT * 1e3:g} ms)")
    else:
        parts.append("uncontrolled")
    parts.append(f"initial tip {case.initial_tip:g} m")
    return ", ".join(parts)


def _diverged(runs: paper.Runs, names: Sequence[str]) -> dict[str, list[tuple[str, str]]]:
    out = {}
    for name in names:
        d = paper.FIGURE_DURATIONS[name]
        rows = [(f"{scenario}: {_describe(c)}", msg) for scenario in paper.FIGURE_SCENARIOS[name]
                for c, msg in _failures(runs[scenario, d]).items()]
        if rows:
            out[name] = rows
    return out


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
               "figure it belongs to.",)),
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
            subs.append(("numbers: " + "; ".join(f"{k} = {_fmt(v)}" for k, v in c.numbers.items()),))
        items.append((head, tuple(subs)))
    out.append(_Bullets(tuple(items)))
    return out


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
    return out


def _assumptions_section(data: ReportData) -> list[Block]:
    return [_Heading(2, "Assumptions where the paper is silent"),
            _Bullets(tuple(((a,), ()) for a in data.assumptions))]


def _figures_section(data: ReportData) -> list[Block]:
    out: list[Block] = [_Heading(2, "Figures")]
    shown = [n for n in [*data.figures, "bifurcation"] if n in data.files]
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


#: γ of the β–u stability map of the gravity section (Païdoussis 1998, Fig. 3.45).
GRAVITY_GAMMAS = (-10.0, 0.0, 10.0, 100.0)
#: β at which the gravity section tabulates u_cr.
_GRAVITY_TABLE_BETAS = (0.1, 0.3, 0.5, 0.7, 0.9)


def _gravity_extras(hanging: paper.Runs) -> dict[str, Any]:
    """The β–u map for :data:`GRAVITY_GAMMAS` and the runs of the paper's pipe hanging,
    5 % above its critical speed, with and without the paper's mid-span control (the
    ``"hanging_control"`` scenario, computed in the sweep)."""
    from pipeflow.analysis import stability_map

    smap = stability_map(GRAVITY_GAMMAS)
    scenario = hanging[("hanging_control", paper.DURATION)]
    free = next(r for c, r in scenario.items() if not c.controlled)
    case, ctrl = next((c, r) for c, r in scenario.items() if c.controlled)
    for r in (free, ctrl):
        if not getattr(r, "success", False):
            raise RuntimeError(f"the hanging-pipe run at v = {case.flow_speed:g} m/s failed")
    last = {name: float(np.abs(r.tip[r.t >= paper.DURATION * 2 / 3, 1]).max())
            for name, r in (("uncontrolled", free), ("controlled", ctrl))}
    return dict(map=smap, pipe=hanging.pipe, v_cr=flutter(hanging.pipe).flow_speed, v=case.flow_speed,
                location=case.location, q_over_w=case.q_over_w, last=last,
                peak_moment=float(np.abs(ctrl.control_input).max()))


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


# --------------------------------------------------------------------------------------
# reproduce
# --------------------------------------------------------------------------------------


def _save(fig: Any, target: Path, fmt: str) -> None:
    import matplotlib.pyplot as plt

    try:
        fig.savefig(target, format=fmt, dpi=120)
    finally:
        plt.close(fig)


#: Prefix of the hidden folder inside ``out_dir`` that holds a run's files until they are
#: complete: ``.pipeflow-reproduce-<pid>-<random>``.
STAGING_PREFIX = ".pipeflow-reproduce-"


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OSError):
        return True
    return True


def _remove_stale_staging(out: Path) -> None:
    """Remove the staging folders that runs killed beyond catching (SIGKILL) left behind."""
    import shutil

    for d in out.glob(f"{STAGING_PREFIX}*"):
        pid = d.name[len(STAGING_PREFIX):].split("-", 1)[0]
        if d.is_dir() and pid.isdigit() and int(pid) != os.getpid() and not _pid_alive(int(pid)):
            shutil.rmtree(d, ignore_errors=True)


def _prepare_output(out_dir: str | os.PathLike[str], names: Sequence[str], fmt: str) -> tuple[Path, Path]:
    """Checks that `out_dir` can take the report before anything is computed: creates it,
    and a hidden staging folder inside it (so a folder that cannot be written fails now,
    naming `out_dir`); every file the run will replace must not be a folder."""
    import errno
    import tempfile

    from pipeflow._io import resolve_target

    if not isinstance(out_dir, (str, os.PathLike)):
        raise TypeError(f"`out_dir` = {out_dir!r} is invalid: expected a folder path")
    raw = os.fsdecode(os.fspath(out_dir))
    if raw == "":
        raise ValueError("`out_dir` = '' is invalid: expected a folder name (\".\" for the current folder)")
    out = Path(raw)
    if out.exists() and not out.is_dir():
        raise NotADirectoryError(errno.ENOTDIR, "exists and is not a folder", raw)
    out.mkdir(parents=True, exist_ok=True)
    _remove_stale_staging(out)
    for name in [*names, "bifurcation"]:
        resolve_target(out / f"{name}.{fmt}", "out_dir")
    resolve_target(out / "report.md", "out_dir")
    resolve_target(out / "report.html", "out_dir")
    try:
        staging = Path(tempfile.mkdtemp(prefix=f"{STAGING_PREFIX}{os.getpid()}-", dir=out))
    except OSError as exc:
        raise type(exc)(exc.errno, f"cannot write in the output folder: {exc.strerror}", raw) from None
    return out, staging


class _TerminationSignals:
    """While active (main thread only), SIGTERM and SIGHUP raise SystemExit(128 + signal)
    instead of killing the process, so that ``finally`` blocks remove temporary files."""

    def __enter__(self) -> _TerminationSignals:
        import signal
        import threading

        self.saved: dict[int, Any] = {}
        if threading.current_thread() is not threading.main_thread():
            return self
        for name in ("SIGTERM", "SIGHUP"):
            sig = getattr(signal, name, None)
            if sig is None:
                continue
            try:
                if signal.getsignal(sig) is signal.SIG_DFL:
                    self.saved[sig] = signal.signal(sig, self._raise)
            except (OSError, ValueError):
                pass
        return self

    @staticmethod
    def _raise(signum: int, frame: Any) -> None:
        raise SystemExit(128 + signum)

    def __exit__(self, *exc: object) -> Literal[False]:
        import signal

        for sig, handler in self.saved.items():
            signal.signal(sig, handler)
        return False


def reproduce(
    out_dir: str | os.PathLike[str] = "pipeflow-paper",
    only: Any = None,
    fmt: str = "png",
    inertia: str = "exact",
    progress: bool = True,
    extras: bool | None = None,
) -> Path:
    """Regenerate the figures of Lin & Tsai (1997) §4 and write a report.

    Every run the selected figures, their claims and the cost table need is
    computed once, in one parallel sweep (:func:`pipeflow.paper.run_scenarios`),
    and shared between the figures.

    Parameters
    ----------
    out_dir : path, default "pipeflow-paper"
        Output folder, created if missing. It receives ``figN.<fmt>``,
        ``report.md`` and ``report.html``.
    only : str or sequence of str, optional
        Figures to run, e.g. ``"fig2,fig6"`` (default: all of
        :data:`pipeflow.paper.FIGURES`).
    fmt : {"png", "pdf", "svg"}
        Figure file format.
    inertia : {"exact", "thin_wall"}
        Area moment of inertia of the pipe used for every figure. The
        critical speeds of both are always reported.
    progress : bool, default True
        Show progress bars on standard error.
    extras : bool, optional
        Also compute what goes beyond the paper (the bifurcation diagram of the limit
        cycle for both formulations, and the paper's law against LQR and the best
        two-actuator placement, :mod:`pipeflow.paper.controllers`). Default: only when
        all figures are run.

    Returns
    -------
    pathlib.Path
        The path of ``report.md``.

    Raises
    ------
    ValueError
        Unknown figure, format or inertia, or an empty `out_dir`.
    OSError
        The output folder cannot be created or written (checked before anything is
        computed; the error names `out_dir`).

    Notes
    -----
    Every file is made in a hidden staging folder inside `out_dir`
    (``.pipeflow-reproduce-<pid>-<random>``). Only when all of them are complete are
    the figures moved into `out_dir` (each by an atomic rename that keeps the
    permissions of the file it replaces) and then the report, last: an interrupted
    run (Ctrl-C, an exception, SIGTERM or SIGHUP) removes the staging folder and leaves
    the previous run's files as they were. A folder left by a run killed beyond
    catching (SIGKILL) is removed by the next run. The report lists the figures this
    run regenerated; files of figures not run stay from earlier runs.
    """
    names = select_figures(only)
    if fmt not in FORMATS:
        raise ValueError(f"`fmt` = {fmt!r} is invalid: expected one of {', '.join(FORMATS)}")
    if inertia not in _INERTIAS:
        raise InvalidParameterError(f"`inertia` = {inertia!r} is invalid: expected one of {list(_INERTIAS)}")
    import shutil

    out, staging = _prepare_output(out_dir, names, fmt)
    try:
        with _TerminationSignals():
            return _reproduce_into(out, staging, names, fmt, inertia, progress, extras, only)
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def run_sets(inertia: str, names: Sequence[str], *, extras: bool) -> dict[str, RunSet]:
    """The run sets of one :func:`reproduce`, computed together in one sweep.

    ``"main"``: the selected figures, the cost table and (with `extras`) the bifurcation
    runs, for the pipe with `inertia`; the sensitivity sets: the same figures with the
    other area moment of inertia (``"inertia"``), and the figures that start from the
    initial disturbance from each of :data:`SENSITIVITY_TIPS` (``"tip_<mm>"``).
    """
    other = next(i for i in _INERTIAS if i != inertia)
    bif = [f"bifurcation_{f}" for f in paper.BIFURCATION_FORMULATIONS] if extras else []
    disturbed = tuple(n for n in names if n in _DISTURBED)
    sets = {"main": RunSet(Pipe.lin_tsai_1997(inertia=inertia), (*names, *_TABLE_SCENARIOS, *bif)),
            "inertia": RunSet(Pipe.lin_tsai_1997(inertia=other), tuple(names))}
    if extras:
        sets["hanging"] = RunSet(Pipe.lin_tsai_1997(inertia=inertia, orientation="hanging"), ("hanging_control",))
    if disturbed:
        for tip in SENSITIVITY_TIPS:
            sets[f"tip_{tip * 1e3:g}"] = RunSet(Pipe.lin_tsai_1997(inertia=inertia), disturbed, initial_tip=tip)
    return sets


def _claims_of(names: Sequence[str], runs: paper.Runs) -> dict[str, paper.Claim]:
    """Claim id -> claim of the figures `names` from `runs` (nothing drawn; a figure that
    cannot be built contributes nothing)."""
    out: dict[str, paper.Claim] = {}
    for name in names:
        try:
            _, claims = figure_data(name, runs)
        except Exception:  # noqa: BLE001 -- a variant that fails leaves its claims out
            continue
        out.update({c.id: c for c in claims})
    return out


def _variants(sets: dict[str, RunSet], computed: dict[str, paper.Runs], names: Sequence[str],
              main: dict[str, paper.Claim], speeds: dict[str, float], inertia: str) -> list[Variant]:
    out = []
    other = computed["inertia"].pipe.inertia
    claims = _claims_of(names, computed["inertia"])
    if "vcr" in main:
        claims = {"vcr": _claims.claim_critical_speed(speeds, other), **claims}
    out.append(Variant(f"the {other} I ({speeds[other]:.2f} m/s critical speed)", claims))
    for key, rs in sets.items():
        if rs.initial_tip is None:
            continue
        # the disturbed figures' scenarios from the variant; the runs from rest (and claim (d)'s own
        # scan) as in the main set
        merged = paper.Runs(rs.pipe, {**computed["main"].scenarios, **computed[key].scenarios}, 0)
        changed = _claims_of(rs.names, merged)
        out.append(Variant(f"an initial tip of {rs.initial_tip * 1e3:g} mm", {**main, **changed}))
    return out


def _closed_loop_rows(pipe: Pipe) -> list[ClosedLoopRow]:
    """The linearised closed loops of the controlled runs of Figs 6–9 under the paper's scheme."""
    cases = [(x, paper.FIG6_Q_OVER_W) for x in paper.FIG6_LOCATIONS if x != paper.MID_SPAN]
    cases += [(paper.MID_SPAN, q) for q in paper.FIG8_WEIGHTS]
    rows = []
    for x, q in sorted(cases):
        control = Control(actuators=(x,), q_over_w=q, weighting=paper.settings.WEIGHTING)
        cl = closed_loop(pipe, paper.FLOW_SPEED, control=control, dt=paper.DT, scheme=paper.settings.SCHEME)
        numerical = cl.multipliers[~cl.physical]
        f_num = (float(abs(np.angle(numerical[np.argmax(np.abs(numerical))]))) / (2 * math.pi * cl.dt)
                 if numerical.size else math.nan)
        rows.append(ClosedLoopRow(x, q, cl.growth_rate, cl.stable, cl.numerical_spectral_radius,
                                  cl.numerical_growth_rate, f_num, cl.numerical_modes_barely_damped))
    return rows


def _reproduce_into(out: Path, staging: Path, names: list[str], fmt: str, inertia: str, progress: bool,
                    extras: bool | None, only: Any) -> Path:
    """The body of :func:`reproduce`: every file is made in `staging`, then the figures
    are moved into `out` and the report is written last."""
    from pipeflow._core import __version__
    from pipeflow._io import publish

    with_extras = extras if extras is not None else only is None
    sets = run_sets(inertia, names, extras=with_extras)
    start = time.perf_counter()
    computed, n_simulations = run_scenario_sets(sets, progress=progress)
    runs = computed["main"]
    pipe = runs.pipe
    results: dict[str, paper.FigureResult] = {}
    files: dict[str, str] = {}
    failures: dict[str, str] = {}
    bar = _progress(names, desc="pipeflow reproduce", enabled=progress)
    for name in bar:
        bar.set_postfix_str(name)
        try:
            res = paper.figure_result(name, runs)
        except Exception as exc:  # noqa: BLE001 -- one failing figure must not abort the others
            failures[name] = f"{type(exc).__name__}: {exc}"
            continue
        results[name] = res
        file = f"{name}.{fmt}"
        _save(res.figure, staging / file, fmt)
        files[name] = file
    bif: dict[str, Bifurcation] = {}
    if with_extras:
        try:
            for form in paper.BIFURCATION_FORMULATIONS:
                scenario = runs[f"bifurcation_{form}", paper.BIFURCATION_DURATION]
                bif[form] = bifurcation_diagram(list(scenario.values()))
        except (RuntimeError, ValueError) as exc:
            failures["bifurcation"] = f"{type(exc).__name__}: {exc}"
            bif = {}
    if bif:
        file = f"bifurcation.{fmt}"
        _save(bifurcation_figure(bif).figure, staging / file, fmt)
        files["bifurcation"] = file
    extras_data: dict[str, Any] = {}
    if with_extras:
        from pipeflow.paper.controllers import compare_controllers, draw_controllers

        try:
            extras_data["controllers"] = compare_controllers(pipe, progress=progress)
        except (RuntimeError, ValueError) as exc:
            failures["controllers"] = f"{type(exc).__name__}: {exc}"
        else:
            file = f"controllers.{fmt}"
            _save(draw_controllers(extras_data["controllers"]), staging / file, fmt)
            files["controllers"] = file
        try:
            extras_data["gravity"] = _gravity_extras(computed["hanging"])
        except (RuntimeError, ValueError) as exc:
            failures["gravity"] = f"{type(exc).__name__}: {exc}"
    if "gravity" in extras_data:
        import matplotlib.pyplot as plt

        from pipeflow.plots import plot_stability_map

        fig, ax = plt.subplots()
        plot_stability_map(extras_data["gravity"]["map"], ax=ax)
        file = f"gravity_map.{fmt}"
        _save(fig, staging / file, fmt)
        files["gravity_map"] = file
    table = {s: cost_curve(runs[s, paper.DURATION], duration=paper.DURATION) for s in _TABLE_SCENARIOS}
    stability = _stability_rows()
    speeds = {r.inertia: r.critical_speed for r in stability}
    claims = [("§4", _claims.claim_critical_speed(speeds, inertia))]
    claims += [(name, c) for name, r in results.items() for c in r.claims]
    data = ReportData(
        version=__version__,
        pipe=pipe,
        figures=names,
        fmt=fmt,
        wall_time_s=time.perf_counter() - start,
        n_simulations=n_simulations,
        stability=stability,
        cost_locations=table["cost_22"]["locations"],
        cost_22=table["cost_22"]["cost"],
        cost_18=table["cost_18"]["cost"],
        claims=claims,
        failures=failures,
        diverged=_diverged(runs, names),
        bifurcation=bif,
        assumptions=_assumptions(),
        files=files,
        titles={n: CAPTIONS[n] for n in [*names, "bifurcation"]},
        variants=_variants(sets, computed, names, {c.id: c for _, c in claims}, speeds, inertia),
        closed_loop=_closed_loop_rows(pipe),
        extras=extras_data,
    )
    (staging / "report.md").write_bytes(render_markdown(data).encode("utf-8"))
    (staging / "report.html").write_bytes(render_html(data).encode("utf-8"))
    # everything is complete: the figures move in, then the report that describes them
    for file in files.values():
        publish(staging / file, out / file)
    publish(staging / "report.html", out / "report.html")
    report = out / "report.md"
    publish(staging / "report.md", report)
    return report
