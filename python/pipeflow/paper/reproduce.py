"""``pipeflow reproduce``: regenerate the figures of Lin & Tsai (1997) §4 and report on its claims.

:func:`reproduce` computes every run the selected figures need in one
parallel sweep (:func:`pipeflow.paper.run_scenarios`), builds and saves each
figure from those shared runs, and gathers everything the report states in
one :class:`~pipeflow.paper.report.ReportData`, which
:mod:`pipeflow.paper.report` writes as ``report.md`` and ``report.html``.
Every file is made in a hidden staging folder and moved into place (atomic
renames, the report last) only when all are complete
(:func:`pipeflow._io.staged_folder`), so an interrupted run never leaves a
half-written file, a temporary file, or new figures beside an old report.

Besides Figs 2–13 (:data:`pipeflow.paper.FIGURES`) it draws the figures beyond
the paper, :data:`EXTRA_FIGURES`: the bifurcation diagram, the comparison of
controllers and the stability map of a vertical pipe.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable, Collection, Sequence
from pathlib import Path
from typing import Any

import numpy as np

import pipeflow._core as _core
from pipeflow import paper
from pipeflow._io import StagedFolder, raise_if_signalled, staged_folder
from pipeflow._progress import progress as _progress
from pipeflow.analysis import Bifurcation, bifurcation_diagram
from pipeflow.errors import InvalidParameterError
from pipeflow.linear import closed_loop, flutter, modes
from pipeflow.model import Control, Pipe
from pipeflow.paper import claims as _claims
from pipeflow.paper.data import cost_curve
from pipeflow.paper.data import failures as _failures
from pipeflow.paper.registry import (
    CAPTIONS,
    SPECTRUM_NPERSEG,
    bifurcation_figure,
    controllers_figure,
    figure_data,
    gravity_map_figure,
)
from pipeflow.paper.report import ClosedLoopRow, ReportData, StabilityRow, Variant, render_html, render_markdown
from pipeflow.paper.runs import RunSet, run_scenario_sets
from pipeflow.paper.settings import GRAVITY_GAMMAS, SENSITIVITY_TIPS

__all__ = ["EXTRA_FIGURES", "FORMATS", "GRAVITY_GAMMAS", "SENSITIVITY_TIPS", "STAGING_PREFIX", "reproduce",
           "run_sets", "select_figures"]

#: Figure file formats accepted by :func:`reproduce`.
FORMATS = ("png", "pdf", "svg")
_INERTIAS: tuple[str, ...] = tuple(_core.INERTIAS)
#: The figures beyond the paper, after Figs 2–13: the bifurcation diagram of the limit cycle,
#: the paper's law against LQR and two actuators, the β–u stability map of a vertical pipe.
EXTRA_FIGURES = ("bifurcation", "controllers", "gravity_map")
#: The scenarios of the cost table (Figs 2–3), run whichever figures are selected.
_TABLE_SCENARIOS = ("cost_22", "cost_18")
#: Figures whose runs start from the initial disturbance (Figs 10–13 start at rest).
_DISTURBED = ("fig2", "fig3", "fig4", "fig5", "fig6", "fig7", "fig8", "fig9")
#: Prefix of the hidden folder inside ``out_dir`` that holds a run's files until they are
#: complete: ``.pipeflow-reproduce-<pid>-<random>``.
STAGING_PREFIX = ".pipeflow-reproduce-"


def select_figures(only: Any = None) -> list[str]:
    """The figure names to run: all that :func:`reproduce` writes, or those in `only`.

    Every name of :data:`pipeflow.paper.FIGURES` (``"fig2"`` … ``"fig13"``) and of
    :data:`EXTRA_FIGURES` (``"bifurcation"``, ``"controllers"``, ``"gravity_map"``).
    `only` is None, a comma-separated string (``"fig2,fig6"``) or a sequence
    of names. Raises ``ValueError`` naming an unknown figure.
    """
    known = (*paper.FIGURES, *EXTRA_FIGURES)
    if only is None:
        return list(known)
    names = [s.strip() for s in only.split(",")] if isinstance(only, str) else [str(s).strip() for s in only]
    names = [n for n in names if n]
    if not names:
        raise ValueError("`only` is empty: expected figure names such as fig2,fig6")
    unknown = [n for n in names if n not in known]
    if unknown:
        raise ValueError(f"`only`: unknown figure {', '.join(unknown)}; expected names among {', '.join(known)}")
    return list(dict.fromkeys(names))


def _extras_of(selected: Sequence[str], only: Any, extras: bool | None) -> tuple[str, ...]:
    """The figures beyond the paper that one :func:`reproduce` makes."""
    named = tuple(n for n in EXTRA_FIGURES if n in selected)
    if extras is None:
        return named
    if extras:
        return EXTRA_FIGURES
    if only is not None and named:
        raise InvalidParameterError(
            f"`extras` = False is invalid with `only` = {only!r}, which names {', '.join(named)}: expected "
            f"extras=None or True, or `only` without {', '.join(EXTRA_FIGURES)}")
    return ()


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


def _by_figure(runs: paper.Runs, names: Sequence[str],
               rows: Callable[[paper.ScenarioRuns], dict[Any, str]]) -> dict[str, list[tuple[str, str]]]:
    """Figure -> [(run, message)] over its scenarios' runs that `rows` picks (case -> message)."""
    out = {}
    for name in names:
        d = paper.FIGURE_DURATIONS[name]
        found = [(f"{scenario}: {_describe(c)}", msg) for scenario in paper.FIGURE_SCENARIOS[name]
                 for c, msg in rows(runs[scenario, d]).items()]
        if found:
            out[name] = found
    return out


def _diverged(runs: paper.Runs, names: Sequence[str]) -> dict[str, list[tuple[str, str]]]:
    """Figure -> [(run, message)] for every failed run of its scenarios."""
    return _by_figure(runs, names, _failures)


def _flagged(runs: paper.Runs, names: Sequence[str]) -> dict[str, list[tuple[str, str]]]:
    """Figure -> [(run, message)] for every run of its scenarios that took every step but
    whose diagnostics flag its numbers (status 1: :meth:`pipeflow.SimulationResult.message`)."""
    return _by_figure(runs, names, lambda sr: {c: r.message for c, r in sr.ok.items()
                                               if getattr(r, "status", 0) == 1})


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


def _save(fig: Any, target: Path, fmt: str) -> None:
    import matplotlib.pyplot as plt

    try:
        fig.savefig(target, format=fmt, dpi=120)
    finally:
        plt.close(fig)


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
        Figures to run, e.g. ``"fig2,fig6"`` or ``"fig8,gravity_map"``: names of
        :data:`pipeflow.paper.FIGURES` and :data:`EXTRA_FIGURES` (default: all of them).
    fmt : {"png", "pdf", "svg"}
        Figure file format.
    inertia : {"exact", "thin_wall"}
        Area moment of inertia of the pipe used for every figure. The
        critical speeds of both are always reported.
    progress : bool, default True
        Show progress bars on standard error.
    extras : bool, optional
        Compute every figure beyond the paper (:data:`EXTRA_FIGURES`: the bifurcation
        diagram of the limit cycle for both formulations, the paper's law against LQR and
        the best two-actuator placement, :mod:`pipeflow.paper.controllers`, and the
        stability map of a vertical pipe with the hanging pipe under control) (True), or
        none of them (False). Default: those that `only` names (all when `only` is None).

    Returns
    -------
    pathlib.Path
        The path of ``report.md``.

    Raises
    ------
    ValueError
        Unknown figure, format or inertia, an empty `out_dir`, or ``extras=False`` with an
        `only` that names a figure beyond the paper.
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
    selected = select_figures(only)
    extra = _extras_of(selected, only, extras)
    names = [n for n in selected if n in paper.FIGURES]
    if fmt not in FORMATS:
        raise InvalidParameterError(f"`fmt` = {fmt!r} is invalid: expected one of {', '.join(FORMATS)}")
    if inertia not in _INERTIAS:
        raise InvalidParameterError(f"`inertia` = {inertia!r} is invalid: expected one of {list(_INERTIAS)}")
    files = [*(f"{n}.{fmt}" for n in [*names, *extra]), "report.md", "report.html"]
    with staged_folder(out_dir, files, prefix=STAGING_PREFIX) as folder:
        return _reproduce_into(folder, names, extra, fmt, inertia, progress)


def run_sets(inertia: str, names: Sequence[str], *, extras: bool | Collection[str]) -> dict[str, RunSet]:
    """The run sets of one :func:`reproduce`, computed together in one sweep.

    ``"main"``: the selected figures, the cost table and (with the extra figure
    ``"bifurcation"``) the bifurcation runs, for the pipe with `inertia`; ``"hanging"``
    (with ``"gravity_map"``): the paper's pipe hanging; the sensitivity sets: the same
    figures with the other area moment of inertia (``"inertia"``), and the figures that
    start from the initial disturbance from each of :data:`SENSITIVITY_TIPS`
    (``"tip_<mm>"``).

    Parameters
    ----------
    inertia : {"exact", "thin_wall"}
        The area moment of inertia of the main set.
    names : sequence of str
        Figures of :data:`pipeflow.paper.FIGURES`.
    extras : bool or collection of str
        The figures beyond the paper (:data:`EXTRA_FIGURES`) to run: all (True), none
        (False) or those named.

    Returns
    -------
    dict
        Set name -> :class:`~pipeflow.paper.runs.RunSet`.
    """
    chosen = EXTRA_FIGURES if extras is True else () if extras is False else tuple(extras)
    other = next(i for i in _INERTIAS if i != inertia)
    bif = [f"bifurcation_{f}" for f in paper.BIFURCATION_FORMULATIONS] if "bifurcation" in chosen else []
    disturbed = tuple(n for n in names if n in _DISTURBED)
    sets = {"main": RunSet(Pipe.lin_tsai_1997(inertia=inertia), (*names, *_TABLE_SCENARIOS, *bif)),
            "inertia": RunSet(Pipe.lin_tsai_1997(inertia=other), tuple(names))}
    if "gravity_map" in chosen:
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
            raise_if_signalled()  # unless it failed because of a Ctrl-C (see _reproduce_into)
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
        # the disturbed figures' scenarios from the variant; the runs from rest (and statement (9)'s own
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


def _reproduce_into(folder: StagedFolder, names: list[str], extra: tuple[str, ...], fmt: str, inertia: str,
                    progress: bool) -> Path:
    """The body of :func:`reproduce`: every file is made in the staging folder, then the
    figures are moved into the output folder and the report is written last."""
    from pipeflow._core import __version__

    staging = folder.staging
    sets = run_sets(inertia, names, extras=extra)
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
            # unless it failed because of a Ctrl-C (or SIGTERM) that native code turned into
            # another error (matplotlib's pybind11 argument conversion makes a TypeError of a
            # KeyboardInterrupt raised in a Bbox's __array__): the run stops here
            raise_if_signalled()
            failures[name] = f"{type(exc).__name__}: {exc}"
            continue
        results[name] = res
        file = f"{name}.{fmt}"
        _save(res.figure, staging / file, fmt)
        files[name] = file
    bif: dict[str, Bifurcation] = {}
    if "bifurcation" in extra:
        try:
            for form in paper.BIFURCATION_FORMULATIONS:
                scenario = runs[f"bifurcation_{form}", paper.BIFURCATION_DURATION]
                bif[form] = bifurcation_diagram(list(scenario.values()))
        except (RuntimeError, ValueError) as exc:
            raise_if_signalled()
            failures["bifurcation"] = f"{type(exc).__name__}: {exc}"
            bif = {}
    if bif:
        file = f"bifurcation.{fmt}"
        _save(bifurcation_figure(bif).figure, staging / file, fmt)
        files["bifurcation"] = file
    extras_data: dict[str, Any] = {}
    if "controllers" in extra:
        from pipeflow.paper.controllers import compare_controllers

        try:
            extras_data["controllers"] = compare_controllers(pipe, progress=progress)
        except (RuntimeError, ValueError) as exc:
            raise_if_signalled()
            failures["controllers"] = f"{type(exc).__name__}: {exc}"
        else:
            file = f"controllers.{fmt}"
            _save(controllers_figure(extras_data["controllers"]).figure, staging / file, fmt)
            files["controllers"] = file
    if "gravity_map" in extra:
        try:
            extras_data["gravity"] = _gravity_extras(computed["hanging"])
        except (RuntimeError, ValueError) as exc:
            raise_if_signalled()
            failures["gravity"] = f"{type(exc).__name__}: {exc}"
        else:
            file = f"gravity_map.{fmt}"
            _save(gravity_map_figure(extras_data["gravity"]["map"]).figure, staging / file, fmt)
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
        flagged=_flagged(runs, names),
        bifurcation=bif,
        assumptions=_assumptions(),
        files=files,
        titles={n: CAPTIONS[n] for n in [*names, *EXTRA_FIGURES]},
        variants=_variants(sets, computed, names, {c.id: c for _, c in claims}, speeds, inertia),
        closed_loop=_closed_loop_rows(pipe),
        extras=extras_data,
    )
    (staging / "report.md").write_bytes(render_markdown(data).encode("utf-8"))
    (staging / "report.html").write_bytes(render_html(data).encode("utf-8"))
    # everything is complete: the figures move in, then the report that describes them
    folder.publish(*files.values(), "report.html", "report.md")
    return folder.out / "report.md"
